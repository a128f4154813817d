//! Sample 2, ambient only: fit SH9 to an environment with ambit's fitting code, then shade a
//! mesh with the host's *own* pipeline (plain `ash`, its own GLSL compiled at run time with
//! naga) that pastes `shaders/include/ambient.glsl` (`ambit::render::AMBIENT_GLSL`), pointing
//! `AMBIENT_PARAMS` at its own uniform block filled by `pack_ambient`, and calls
//! `ambient_radiance(model, n)`. The image is checked
//! against ambit's CPU reference renderer of the same scene and, at the centre pixel, against
//! the model evaluated on the CPU.
//!
//! The environment is Grace Cathedral from the shared data (`AMBIT_TEST_DATA`, default
//! `../shared/data`: `probulator/probes/grace.hdr`) when present, else a procedural sky.
//!
//! `AMBIT_VALIDATION=require cargo run --example ambient_only -- [SIZE]`

// The host, relative to this file: the example's own module, or this sample's when
// tests/samples.rs includes the file.
#[path = "host/mod.rs"]
mod host;

use std::path::PathBuf;

use ambit::compare::{compare, Tolerance};
use ambit::frame::Frame;
use ambit::lighting::fit::{fit_model, FitOptions};
use ambit::lighting::io;
use ambit::lighting::irradiance::irradiance_cubemap;
use ambit::lighting::{AmbientKind, AmbientModel};
use ambit::lighting::{Environment, Procedural};
use ambit::reference::{render as reference_render, ReferenceOptions};
use ambit::render::gpu_layout::pack_ambient;
use ambit::render::irradiance::IrradianceFilter;
use ambit::render::AMBIENT_GLSL;
use ambit::scene::{Ambient, Camera, Material, Mesh, Object, Projection, Scene};
use ambit::vk::raw as vk;
use ambit::vk::{ExternalImage, ExternalState, Gpu};
use anyhow::{ensure, Context};
use glam::{Mat4, Vec3};

use self::host::Host;

const VERTEX: &str = r#"#version 450
layout(push_constant) uniform Push { mat4 view_proj; } push;
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 0) out vec3 v_normal;
void main() {
    gl_Position = push.view_proj * vec4(a_position, 1.0);
    v_normal = a_normal;
}
"#;

/// The host's fragment shader; `AMBIENT_GLSL` is pasted after its `AMBIENT_PARAMS`.
const FRAGMENT: &str = r#"#version 450
layout(std140, set = 0, binding = 0) uniform AmbientBlock { uint model; vec4 p[9]; } ambient;
#define AMBIENT_PARAMS ambient.p
//AMBIENT
layout(location = 0) in vec3 v_normal;
layout(location = 0) out vec4 out_color;
void main() {
    vec3 n = normalize(v_normal);
    out_color = vec4(ambient_radiance(ambient.model, n), 1.0);
}
"#;

/// GLSL → SPIR-V words with naga (Vulkan conventions: no y flip).
fn compile(stage: naga::ShaderStage, source: &str) -> anyhow::Result<Vec<u32>> {
    let module = naga::front::glsl::Frontend::default()
        .parse(&naga::front::glsl::Options::from(stage), source)
        .map_err(|e| anyhow::anyhow!("GLSL: {e:?}"))?;
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::IMMEDIATES,
    )
    .validate(&module)
    .context("naga validation")?;
    let mut options = naga::back::spv::Options {
        lang_version: (1, 3),
        ..Default::default()
    };
    options
        .flags
        .remove(naga::back::spv::WriterFlags::ADJUST_COORDINATE_SPACE);
    Ok(naga::back::spv::write_vec(&module, &info, &options, None)?)
}

/// The environment: Grace Cathedral when the shared data is there, else a sky over ground.
pub fn environment() -> anyhow::Result<(String, Environment)> {
    let data = std::env::var_os("AMBIT_TEST_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data"));
    let grace = data.join("probulator/probes/grace.hdr");
    if grace.is_file() {
        let image = io::load(&grace)?;
        return Ok((grace.display().to_string(), image.environment()));
    }
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        anyhow::bail!(
            "{} not found (set AMBIT_TEST_DATA); required when CI=true",
            grace.display()
        );
    }
    let sky = Procedural::Sun {
        sky: Vec3::new(0.3, 0.4, 0.6),
        sun: Vec3::new(40.0, 36.0, 30.0),
        direction: Vec3::new(0.4, 0.8, 0.3),
        angular_radius: 0.1,
    };
    Ok(("procedural sun and sky".into(), sky.environment(32)))
}

/// The scene the host draws, for ambit's CPU reference: a unit sphere of albedo 1 (so the
/// pixel is `l_A(n)`), no lights, seen from +Z.
pub fn scene(model: AmbientModel, size: u32) -> Scene {
    Scene {
        width: size,
        height: size,
        camera: Camera {
            position: Vec3::new(0.0, 0.0, 3.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            projection: Projection::Perspective {
                fov_y: 50f32.to_radians(),
            },
            near: 0.1,
            far: 10.0,
        },
        objects: vec![Object {
            name: "sphere".into(),
            mesh: std::sync::Arc::new(Mesh::sphere(64, 32)),
            transform: Mat4::IDENTITY,
            material: Material {
                diffuse: Vec3::ONE,
                specular: Vec3::ZERO,
                ..Material::default()
            },
            two_sided: false,
        }],
        lights: vec![],
        ambient: Ambient::Model(model),
        background: Vec3::ZERO,
        ambient_auto: None,
    }
}

/// Filters `env` into a cube image of the host (`IrradianceFilter::filter_into`) and checks
/// every texel against ambit's CPU convolution of the same environment; returns the largest
/// relative difference.
pub fn filter_cube(env: &Environment, size: u32) -> anyhow::Result<f64> {
    let host = Host::new()?;
    let format = vk::Format::R32G32B32A32_SFLOAT;
    let cube = host.cube_image(
        size,
        format,
        vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC,
    )?;
    let readback = host.buffer(
        6 * size as u64 * size as u64 * 16,
        vk::BufferUsageFlags::TRANSFER_DST,
    )?;
    {
        let gpu = Gpu::from_raw(host.raw_gpu())?;
        let filter = IrradianceFilter::new(&gpu)?;
        // SAFETY: the host's cube and its 2D-array view of all six layers, alive until the
        // filter's submission has completed (it waits).
        let target = unsafe { ExternalImage::new_cube(cube.image, cube.view, format, size) };
        filter.filter_into(
            &gpu,
            env,
            &target,
            ExternalState::layout(vk::ImageLayout::UNDEFINED)?,
            ExternalState::layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)?,
        )?;
    }
    let cb = host.begin()?;
    host.record_copy_to_buffer(cb, &cube, 16, &readback);
    host.submit_and_wait(&[cb])?;
    let texels: &[[f32; 4]] = bytemuck::cast_slice(readback.bytes());
    let expected = irradiance_cubemap(env, size);
    let mut worst = 0.0f64;
    for (f, face) in expected.faces.iter().enumerate() {
        for (i, e) in face.iter().enumerate() {
            let got = texels[f * (size * size) as usize + i];
            for c in 0..3 {
                let rel = (got[c] as f64 - e[c] as f64).abs() / (e[c] as f64).abs().max(1e-3);
                worst = worst.max(rel);
            }
        }
    }
    host.destroy_image(cube);
    host.destroy_buffer(readback);
    host.finish()?;
    println!("irradiance cube {size}² filtered into the host's image: max relative difference {worst:.2e}");
    ensure!(
        worst < 1e-3,
        "the filtered cube differs from the CPU convolution by {worst}"
    );
    Ok(worst)
}

/// Fits SH9, shades the sphere with the host's pipeline, checks it; filters the irradiance
/// cube into the host's image and checks it; returns the frame.
pub fn run(size: u32) -> anyhow::Result<Frame> {
    let (name, env) = environment()?;
    filter_cube(&env, 8)?;
    let model = fit_model(&env, AmbientKind::Sh9, &FitOptions::default())?;
    println!("SH9 fitted to {name}");
    let scene = scene(model.clone(), size);
    let frame = draw(&scene, &model)?;

    let reference = reference_render(&scene, &ReferenceOptions::default())?;
    let report = compare(
        &frame,
        &reference.frame,
        &Tolerance::default(),
        Some(&reference.edge_mask),
    )?;
    print!("{report}");
    ensure!(
        report.passed,
        "the host's ambient.glsl frame differs from the CPU reference"
    );
    // The centre pixel, checked against the CPU model at the normal it sees: the ray through
    // the pixel's centre (conventions: centre at (i + ½, j + ½), row 0 on top) from the
    // camera at (0, 0, 3) meets the unit sphere where the normal is the hit point (up to the
    // tessellation: measured 4·10⁻⁵ relative on lavapipe at 64², tolerance 10⁻³).
    let (i, j) = (size / 2, size / 2);
    let half = (25f32.to_radians()).tan();
    let ndc = |k: u32| (k as f32 + 0.5) / size as f32 * 2.0 - 1.0;
    let dir = Vec3::new(ndc(i) * half, -ndc(j) * half, -1.0).normalize();
    let eye = Vec3::new(0.0, 0.0, 3.0);
    let b = eye.dot(dir);
    let t = -b - (b * b - (eye.length_squared() - 1.0)).sqrt();
    let normal = (eye + t * dir).normalize();
    let centre = frame.at(i, j).truncate();
    let expected = model.eval(normal);
    let rel = (centre - expected).abs().max_element() / expected.max_element().max(1e-6);
    println!(
        "pixel ({i}, {j}) {centre} vs l_A({normal}) = {expected} (relative difference {rel:.2e})"
    );
    ensure!(
        rel < 1e-3,
        "pixel ({i}, {j}) {centre} is not l_A({normal}) = {expected}"
    );
    Ok(frame)
}

/// The host's own pipeline: everything below is plain `ash`.
fn draw(scene: &Scene, model: &AmbientModel) -> anyhow::Result<Frame> {
    let host = Host::new()?;
    let d = &host.device;
    let size = scene.width;
    let format = vk::Format::R32G32B32A32_SFLOAT;
    let fragment = FRAGMENT.replace("//AMBIENT", AMBIENT_GLSL);
    let vs = compile(naga::ShaderStage::Vertex, VERTEX)?;
    let fs = compile(naga::ShaderStage::Fragment, &fragment)?;

    // The uniform block: std140 `uint model; vec4 p[9];` (p at offset 16).
    let (kind, params) = pack_ambient(model);
    let mut block = vec![0u8; 16 + 9 * 16];
    block[..4].copy_from_slice(&(kind as u32).to_le_bytes());
    block[16..].copy_from_slice(bytemuck::cast_slice(&params));
    let mut ubo = host.buffer(block.len() as u64, vk::BufferUsageFlags::UNIFORM_BUFFER)?;
    ubo.write(&block);

    let mesh = &scene.objects[0].mesh;
    let vertices: Vec<[f32; 6]> = mesh
        .positions
        .iter()
        .zip(&mesh.normals)
        .map(|(p, n)| [p.x, p.y, p.z, n.x, n.y, n.z])
        .collect();
    let mut vb = host.buffer(
        (vertices.len() * 24) as u64,
        vk::BufferUsageFlags::VERTEX_BUFFER,
    )?;
    vb.write(bytemuck::cast_slice(&vertices));
    let mut ib = host.buffer(
        (mesh.indices.len() * 4) as u64,
        vk::BufferUsageFlags::INDEX_BUFFER,
    )?;
    ib.write(bytemuck::cast_slice(&mesh.indices));
    let color = host.image(
        size,
        size,
        format,
        vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
    )?;
    let readback = host.buffer(
        size as u64 * size as u64 * 16,
        vk::BufferUsageFlags::TRANSFER_DST,
    )?;
    let view_proj = scene.camera.view_projection(1.0).to_cols_array();

    // SAFETY: plain Vulkan object creation and recording on the host's live device; every
    // create info lives through its call; everything is destroyed after the wait below.
    unsafe {
        let vsm = d.create_shader_module(&vk::ShaderModuleCreateInfo::default().code(&vs), None)?;
        let fsm = d.create_shader_module(&vk::ShaderModuleCreateInfo::default().code(&fs), None)?;
        let binding = [vk::DescriptorSetLayoutBinding::default()
            .binding(0)
            .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
            .descriptor_count(1)
            .stage_flags(vk::ShaderStageFlags::FRAGMENT)];
        let set_layout = d.create_descriptor_set_layout(
            &vk::DescriptorSetLayoutCreateInfo::default().bindings(&binding),
            None,
        )?;
        let push = [vk::PushConstantRange::default()
            .stage_flags(vk::ShaderStageFlags::VERTEX)
            .size(64)];
        let set_layouts = [set_layout];
        let layout = d.create_pipeline_layout(
            &vk::PipelineLayoutCreateInfo::default()
                .set_layouts(&set_layouts)
                .push_constant_ranges(&push),
            None,
        )?;
        let stages = [
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::VERTEX)
                .module(vsm)
                .name(c"main"),
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::FRAGMENT)
                .module(fsm)
                .name(c"main"),
        ];
        let vb_desc = [vk::VertexInputBindingDescription::default().stride(24)];
        let attrs = [
            vk::VertexInputAttributeDescription::default()
                .location(0)
                .format(vk::Format::R32G32B32_SFLOAT),
            vk::VertexInputAttributeDescription::default()
                .location(1)
                .format(vk::Format::R32G32B32_SFLOAT)
                .offset(12),
        ];
        let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(&vb_desc)
            .vertex_attribute_descriptions(&attrs);
        let assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
            .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
        let viewport = vk::PipelineViewportStateCreateInfo::default()
            .viewport_count(1)
            .scissor_count(1);
        let raster = vk::PipelineRasterizationStateCreateInfo::default()
            .cull_mode(vk::CullModeFlags::BACK)
            .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
            .line_width(1.0);
        let multisample = vk::PipelineMultisampleStateCreateInfo::default()
            .rasterization_samples(vk::SampleCountFlags::TYPE_1);
        let blend_att = [vk::PipelineColorBlendAttachmentState::default()
            .color_write_mask(vk::ColorComponentFlags::RGBA)];
        let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_att);
        let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
        let formats = [format];
        let mut rendering =
            vk::PipelineRenderingCreateInfo::default().color_attachment_formats(&formats);
        let info = vk::GraphicsPipelineCreateInfo::default()
            .stages(&stages)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&assembly)
            .viewport_state(&viewport)
            .rasterization_state(&raster)
            .multisample_state(&multisample)
            .color_blend_state(&blend)
            .dynamic_state(&dynamic)
            .layout(layout)
            .push_next(&mut rendering);
        let pipeline = d
            .create_graphics_pipelines(vk::PipelineCache::null(), &[info], None)
            .map_err(|(_, e)| e)?[0];
        let pool_sizes = [vk::DescriptorPoolSize::default()
            .ty(vk::DescriptorType::UNIFORM_BUFFER)
            .descriptor_count(1)];
        let pool = d.create_descriptor_pool(
            &vk::DescriptorPoolCreateInfo::default()
                .max_sets(1)
                .pool_sizes(&pool_sizes),
            None,
        )?;
        let set = d.allocate_descriptor_sets(
            &vk::DescriptorSetAllocateInfo::default()
                .descriptor_pool(pool)
                .set_layouts(&set_layouts),
        )?[0];
        let buffer_info = [vk::DescriptorBufferInfo::default()
            .buffer(ubo.buffer)
            .range(vk::WHOLE_SIZE)];
        d.update_descriptor_sets(
            &[vk::WriteDescriptorSet::default()
                .dst_set(set)
                .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                .buffer_info(&buffer_info)],
            &[],
        );

        let cb = host.begin()?;
        let range = vk::ImageSubresourceRange::default()
            .aspect_mask(vk::ImageAspectFlags::COLOR)
            .level_count(1)
            .layer_count(1);
        let to_attachment = [vk::ImageMemoryBarrier2::default()
            .dst_stage_mask(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)
            .dst_access_mask(vk::AccessFlags2::COLOR_ATTACHMENT_WRITE)
            .old_layout(vk::ImageLayout::UNDEFINED)
            .new_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .image(color.image)
            .subresource_range(range)];
        d.cmd_pipeline_barrier2(
            cb,
            &vk::DependencyInfo::default().image_memory_barriers(&to_attachment),
        );
        let extent = vk::Extent2D {
            width: size,
            height: size,
        };
        let attachments = [vk::RenderingAttachmentInfo::default()
            .image_view(color.view)
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)];
        d.cmd_begin_rendering(
            cb,
            &vk::RenderingInfo::default()
                .render_area(extent.into())
                .layer_count(1)
                .color_attachments(&attachments),
        );
        d.cmd_set_viewport(
            cb,
            0,
            &[vk::Viewport {
                x: 0.0,
                y: 0.0,
                width: size as f32,
                height: size as f32,
                min_depth: 0.0,
                max_depth: 1.0,
            }],
        );
        d.cmd_set_scissor(cb, 0, &[extent.into()]);
        d.cmd_bind_pipeline(cb, vk::PipelineBindPoint::GRAPHICS, pipeline);
        d.cmd_bind_descriptor_sets(cb, vk::PipelineBindPoint::GRAPHICS, layout, 0, &[set], &[]);
        d.cmd_push_constants(
            cb,
            layout,
            vk::ShaderStageFlags::VERTEX,
            0,
            bytemuck::cast_slice(&view_proj),
        );
        d.cmd_bind_vertex_buffers(cb, 0, &[vb.buffer], &[0]);
        d.cmd_bind_index_buffer(cb, ib.buffer, 0, vk::IndexType::UINT32);
        d.cmd_draw_indexed(cb, mesh.indices.len() as u32, 1, 0, 0, 0);
        d.cmd_end_rendering(cb);
        let to_copy = [vk::ImageMemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)
            .src_access_mask(vk::AccessFlags2::COLOR_ATTACHMENT_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::COPY)
            .dst_access_mask(vk::AccessFlags2::TRANSFER_READ)
            .old_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .new_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
            .image(color.image)
            .subresource_range(range)];
        d.cmd_pipeline_barrier2(
            cb,
            &vk::DependencyInfo::default().image_memory_barriers(&to_copy),
        );
        host.record_copy_to_buffer(cb, &color, 16, &readback);
        host.submit_and_wait(&[cb])?;

        d.destroy_descriptor_pool(pool, None);
        d.destroy_pipeline(pipeline, None);
        d.destroy_pipeline_layout(layout, None);
        d.destroy_descriptor_set_layout(set_layout, None);
        d.destroy_shader_module(vsm, None);
        d.destroy_shader_module(fsm, None);
    }
    let texels: &[[f32; 4]] = bytemuck::cast_slice(readback.bytes());
    let frame = Frame {
        width: size,
        height: size,
        pixels: texels.iter().map(|t| glam::Vec4::from_array(*t)).collect(),
    };
    for b in [ubo, vb, ib, readback] {
        host.destroy_buffer(b);
    }
    host.destroy_image(color);
    host.finish()?;
    Ok(frame)
}

#[allow(dead_code)]
fn main() -> anyhow::Result<()> {
    env_logger::init();
    let size = std::env::args()
        .nth(1)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(128);
    run(size)?;
    println!("ambient_only: the host's pipeline with ambient.glsl matches the CPU reference");
    Ok(())
}
