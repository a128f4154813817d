//! Programs: shader modules, the descriptor-set and pipeline layouts reflected from them, and
//! the graphics (dynamic rendering) or compute pipeline.

use std::sync::Arc;

use ash::vk;

use super::device::{Counters, Gpu, Shared};
use super::error::{Check, VkError};
use super::shader::{BindingKind, ShaderModuleInfo, ShaderStage};

/// Interleaved vertex attributes at binding 0: `(location, format, offset)`.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct VertexLayout {
    /// Bytes from one vertex to the next.
    pub stride: u32,
    /// `(location, format, byte offset)` of each attribute.
    pub attributes: Vec<(u32, vk::Format, u32)>,
}

/// A graphics pipeline description.
#[derive(Clone, Debug)]
pub struct GraphicsDesc<'s> {
    /// Debug name of the pipeline and its layouts.
    pub name: &'s str,
    /// The vertex module.
    pub vertex: &'static ShaderModuleInfo,
    /// The fragment module.
    pub fragment: &'static ShaderModuleInfo,
    /// The vertex input.
    pub vertex_layout: VertexLayout,
    /// The colour attachment's format (dynamic rendering).
    pub color_format: vk::Format,
    /// The depth attachment's format, if the pipeline tests depth (`LESS`, writes on).
    pub depth_format: Option<vk::Format>,
    /// Uniform-block bindings declared `UNIFORM_BUFFER_DYNAMIC`: a window whose start is
    /// given per bind ([`super::Recorder::bind_set_at`]), read at constant offsets.
    pub dynamic_uniforms: &'static [u32],
    /// The fragment module's specialization constants, the 4-byte value (bits) of each of its
    /// `spec_ids` in order ([`super::spirv_spec`]); empty when it has none.
    pub fragment_constants: &'s [u32],
}

/// One descriptor binding of set 0: `(binding, type, stages)`.
pub type SetBinding = (u32, vk::DescriptorType, vk::ShaderStageFlags);

/// What [`Program::layouts`] builds: the partial objects, the bindings and the push stages.
type Layouts<'s> = (Partial<'s>, Vec<SetBinding>, vk::ShaderStageFlags);

/// A pipeline with the layouts it was built from. Descriptor set 0 only.
pub struct Program {
    shared: Arc<Shared>,
    pub(crate) pipeline: vk::Pipeline,
    pub(crate) layout: vk::PipelineLayout,
    pub(crate) set_layout: vk::DescriptorSetLayout,
    pub(crate) bind_point: vk::PipelineBindPoint,
    pub(crate) push_stages: vk::ShaderStageFlags,
    /// `(binding, type, stages)` of set 0, sorted by binding.
    pub(crate) bindings: Vec<SetBinding>,
}

/// Maps a reflected binding kind to its descriptor type (pure).
pub fn descriptor_type(kind: BindingKind) -> vk::DescriptorType {
    match kind {
        BindingKind::UniformBuffer => vk::DescriptorType::UNIFORM_BUFFER,
        BindingKind::StorageBuffer => vk::DescriptorType::STORAGE_BUFFER,
        BindingKind::SampledImage => vk::DescriptorType::SAMPLED_IMAGE,
        BindingKind::StorageImage => vk::DescriptorType::STORAGE_IMAGE,
        BindingKind::Sampler => vk::DescriptorType::SAMPLER,
    }
}

/// Maps a reflected stage to Vulkan's (pure).
pub fn stage_flags(stage: ShaderStage) -> vk::ShaderStageFlags {
    match stage {
        ShaderStage::Vertex => vk::ShaderStageFlags::VERTEX,
        ShaderStage::Fragment => vk::ShaderStageFlags::FRAGMENT,
        ShaderStage::Compute => vk::ShaderStageFlags::COMPUTE,
    }
}

/// Merges the reflected set-0 bindings of `modules` (pure).
///
/// # Panics
/// If a module uses a set other than 0, or two modules disagree on a binding's kind.
pub fn merged_bindings(modules: &[&ShaderModuleInfo]) -> Vec<SetBinding> {
    let mut out: Vec<SetBinding> = Vec::new();
    for m in modules {
        for b in m.bindings {
            assert_eq!(b.set, 0, "{}: only descriptor set 0 is supported", m.file);
            let ty = descriptor_type(b.kind);
            match out.iter_mut().find(|(binding, _, _)| *binding == b.binding) {
                Some(entry) => {
                    assert_eq!(
                        entry.1, ty,
                        "{}: binding {} kind mismatch",
                        m.file, b.binding
                    );
                    entry.2 |= stage_flags(m.stage);
                }
                None => out.push((b.binding, ty, stage_flags(m.stage))),
            }
        }
    }
    out.sort_by_key(|b| b.0);
    out
}

/// The push-constant range used by `modules`: size of the largest block, all their stages.
fn push_range(modules: &[&ShaderModuleInfo]) -> Option<vk::PushConstantRange> {
    let mut size = 0;
    let mut stages = vk::ShaderStageFlags::empty();
    for m in modules {
        if let Some(p) = &m.push_constants {
            size = size.max(p.size);
            stages |= stage_flags(m.stage);
        }
    }
    (size > 0).then(|| {
        vk::PushConstantRange::default()
            .stage_flags(stages)
            .offset(0)
            .size(size)
    })
}

struct Partial<'a> {
    shared: &'a Shared,
    modules: Vec<vk::ShaderModule>,
    set_layout: vk::DescriptorSetLayout,
    layout: vk::PipelineLayout,
}

impl Drop for Partial<'_> {
    fn drop(&mut self) {
        // SAFETY: these objects are only used to create the pipeline, which has completed (or
        // failed) by now; the modules are no longer needed either way. Layouts are handed on
        // (set to null) when the program is built successfully.
        unsafe {
            for m in self.modules.drain(..) {
                self.shared.device.destroy_shader_module(m, None);
            }
            if self.layout != vk::PipelineLayout::null() {
                self.shared
                    .device
                    .destroy_pipeline_layout(self.layout, None);
            }
            if self.set_layout != vk::DescriptorSetLayout::null() {
                self.shared
                    .device
                    .destroy_descriptor_set_layout(self.set_layout, None);
            }
        }
    }
}

impl Program {
    fn layouts<'s>(
        shared: &'s Shared,
        modules: &[&'static ShaderModuleInfo],
        dynamic_uniforms: &[u32],
    ) -> Result<Layouts<'s>, VkError> {
        let mut partial = Partial {
            shared,
            modules: Vec::new(),
            set_layout: vk::DescriptorSetLayout::null(),
            layout: vk::PipelineLayout::null(),
        };
        for m in modules {
            let info = vk::ShaderModuleCreateInfo::default().code(m.words());
            // SAFETY: the words are SPIR-V validated by naga at build time.
            let module = unsafe { shared.device.create_shader_module(&info, None) }
                .check("vkCreateShaderModule")?;
            partial.modules.push(module);
        }
        let mut bindings = merged_bindings(modules);
        for (binding, ty, _) in &mut bindings {
            if dynamic_uniforms.contains(binding) {
                assert_eq!(
                    *ty,
                    vk::DescriptorType::UNIFORM_BUFFER,
                    "binding {binding}: only uniform blocks can be dynamic"
                );
                *ty = vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC;
            }
        }
        let vk_bindings: Vec<_> = bindings
            .iter()
            .map(|(b, ty, stages)| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(*b)
                    .descriptor_type(*ty)
                    .descriptor_count(1)
                    .stage_flags(*stages)
            })
            .collect();
        let set_info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&vk_bindings);
        // SAFETY: valid device and create info.
        partial.set_layout = unsafe { shared.device.create_descriptor_set_layout(&set_info, None) }
            .check("vkCreateDescriptorSetLayout")?;
        let push = push_range(modules);
        let set_layouts = [partial.set_layout];
        let ranges: Vec<_> = push.into_iter().collect();
        let layout_info = vk::PipelineLayoutCreateInfo::default()
            .set_layouts(&set_layouts)
            .push_constant_ranges(&ranges);
        // SAFETY: valid device and create info.
        partial.layout = unsafe { shared.device.create_pipeline_layout(&layout_info, None) }
            .check("vkCreatePipelineLayout")?;
        let push_stages = push.map(|p| p.stage_flags).unwrap_or_default();
        Ok((partial, bindings, push_stages))
    }

    fn finish(
        gpu: &Gpu,
        mut partial: Partial<'_>,
        pipeline: vk::Pipeline,
        bind_point: vk::PipelineBindPoint,
        bindings: Vec<SetBinding>,
        push_stages: vk::ShaderStageFlags,
        name: &str,
    ) -> Program {
        let program = Program {
            shared: gpu.shared.clone(),
            pipeline,
            layout: std::mem::take(&mut partial.layout),
            set_layout: std::mem::take(&mut partial.set_layout),
            bind_point,
            push_stages,
            bindings,
        };
        Counters::bump(&gpu.shared.counters.live_pipelines);
        gpu.shared.set_name(pipeline, name);
        program
    }

    /// Builds a graphics pipeline for dynamic rendering: triangle lists, counter-clockwise front
    /// faces, depth test `LESS` with writes when a depth format is given, one colour attachment
    /// without blending. Viewport, scissor and cull mode are dynamic state
    /// ([`super::Recorder::set_cull_back`]; the cull mode is core dynamic state in Vulkan 1.3).
    pub fn graphics(gpu: &Gpu, desc: &GraphicsDesc<'_>) -> Result<Program, VkError> {
        assert_eq!(
            desc.vertex.stage,
            ShaderStage::Vertex,
            "{}: not a vertex shader",
            desc.vertex.file
        );
        assert_eq!(
            desc.fragment.stage,
            ShaderStage::Fragment,
            "{}: not a fragment shader",
            desc.fragment.file
        );
        assert!(
            desc.vertex.spec_ids.is_empty(),
            "{}: vertex specialization constants are not supported",
            desc.vertex.file
        );
        assert_eq!(
            desc.fragment_constants.len(),
            desc.fragment.spec_ids.len(),
            "{} {}: one value per specialization constant",
            desc.fragment.file,
            desc.fragment.variant
        );
        let shared = &*gpu.shared;
        let (partial, bindings, push_stages) =
            Self::layouts(shared, &[desc.vertex, desc.fragment], desc.dynamic_uniforms)?;
        let map: Vec<vk::SpecializationMapEntry> = (desc.fragment.spec_ids.iter())
            .enumerate()
            .map(|(k, &id)| {
                vk::SpecializationMapEntry::default()
                    .constant_id(id)
                    .offset(4 * k as u32)
                    .size(4)
            })
            .collect();
        let specialization = vk::SpecializationInfo::default()
            .map_entries(&map)
            .data(bytemuck::cast_slice(desc.fragment_constants));
        let mut fragment_stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::FRAGMENT)
            .module(partial.modules[1])
            .name(c"main");
        if !map.is_empty() {
            fragment_stage = fragment_stage.specialization_info(&specialization);
        }
        let stages = [
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::VERTEX)
                .module(partial.modules[0])
                .name(c"main"),
            fragment_stage,
        ];
        let vb = [vk::VertexInputBindingDescription::default()
            .binding(0)
            .stride(desc.vertex_layout.stride)
            .input_rate(vk::VertexInputRate::VERTEX)];
        let attrs: Vec<_> = desc
            .vertex_layout
            .attributes
            .iter()
            .map(|(loc, fmt, off)| {
                vk::VertexInputAttributeDescription::default()
                    .location(*loc)
                    .binding(0)
                    .format(*fmt)
                    .offset(*off)
            })
            .collect();
        let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(&vb)
            .vertex_attribute_descriptions(&attrs);
        let assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
            .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
        let viewport = vk::PipelineViewportStateCreateInfo::default()
            .viewport_count(1)
            .scissor_count(1);
        let raster = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            .cull_mode(vk::CullModeFlags::NONE)
            .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
            .line_width(1.0);
        let multisample = vk::PipelineMultisampleStateCreateInfo::default()
            .rasterization_samples(vk::SampleCountFlags::TYPE_1);
        let depth = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(desc.depth_format.is_some())
            .depth_write_enable(desc.depth_format.is_some())
            .depth_compare_op(vk::CompareOp::LESS);
        let blend_att = [vk::PipelineColorBlendAttachmentState::default()
            .color_write_mask(vk::ColorComponentFlags::RGBA)];
        let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_att);
        let dynamic_states = [
            vk::DynamicState::VIEWPORT,
            vk::DynamicState::SCISSOR,
            vk::DynamicState::CULL_MODE,
        ];
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
        let color_formats = [desc.color_format];
        let mut rendering = vk::PipelineRenderingCreateInfo::default()
            .color_attachment_formats(&color_formats)
            .depth_attachment_format(desc.depth_format.unwrap_or(vk::Format::UNDEFINED));
        let info = vk::GraphicsPipelineCreateInfo::default()
            .stages(&stages)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&assembly)
            .viewport_state(&viewport)
            .rasterization_state(&raster)
            .multisample_state(&multisample)
            .depth_stencil_state(&depth)
            .color_blend_state(&blend)
            .dynamic_state(&dynamic)
            .layout(partial.layout)
            .push_next(&mut rendering);
        // SAFETY: every pointer in `info` refers to locals that outlive the call.
        let pipelines = unsafe {
            shared
                .device
                .create_graphics_pipelines(vk::PipelineCache::null(), &[info], None)
        }
        .map_err(|(_, e)| VkError::from_result("vkCreateGraphicsPipelines", e))?;
        Counters::bump(&shared.counters.pipelines);
        Ok(Self::finish(
            gpu,
            partial,
            pipelines[0],
            vk::PipelineBindPoint::GRAPHICS,
            bindings,
            push_stages,
            desc.name,
        ))
    }

    /// Builds a compute pipeline.
    pub fn compute(
        gpu: &Gpu,
        name: &str,
        module: &'static ShaderModuleInfo,
    ) -> Result<Program, VkError> {
        assert_eq!(
            module.stage,
            ShaderStage::Compute,
            "{}: not a compute shader",
            module.file
        );
        assert!(
            module.spec_ids.is_empty(),
            "{}: compute specialization constants are not supported",
            module.file
        );
        let shared = &*gpu.shared;
        let (partial, bindings, push_stages) = Self::layouts(shared, &[module], &[])?;
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(partial.modules[0])
            .name(c"main");
        let info = vk::ComputePipelineCreateInfo::default()
            .stage(stage)
            .layout(partial.layout);
        // SAFETY: every pointer in `info` refers to locals that outlive the call.
        let pipelines = unsafe {
            shared
                .device
                .create_compute_pipelines(vk::PipelineCache::null(), &[info], None)
        }
        .map_err(|(_, e)| VkError::from_result("vkCreateComputePipelines", e))?;
        Counters::bump(&shared.counters.pipelines);
        Ok(Self::finish(
            gpu,
            partial,
            pipelines[0],
            vk::PipelineBindPoint::COMPUTE,
            bindings,
            push_stages,
            name,
        ))
    }
}

impl Drop for Program {
    fn drop(&mut self) {
        // SAFETY: no GPU work is pending (module invariant); destroyed once.
        unsafe {
            self.shared.device.destroy_pipeline(self.pipeline, None);
            self.shared
                .device
                .destroy_pipeline_layout(self.layout, None);
            self.shared
                .device
                .destroy_descriptor_set_layout(self.set_layout, None);
        }
        Counters::drop_one(&self.shared.counters.live_pipelines);
    }
}
