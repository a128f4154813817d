//! The Rust-side GPU layouts (engine/render/gpu_layout.rs) equal the layouts naga reflected
//! from the compiled SPIR-V, member by member, for every module that uses them.

use std::mem::{offset_of, size_of};

use ambit::render::gpu_layout::{
    ambient_spec_constants, forward_spec_constants, DrawPush, FrameUniforms, GpuLight, GpuMaterial,
    AMBIENT_SPEC_CONSTANTS, DRAW_SPEC_SWITCH, LIGHT_SPEC_FIRST, MATERIAL_SPEC_FIRST,
};
use ambit::render::shaders::generated;
use ambit::scene::MAX_LIGHTS;
use ambit::vk::shader::{BindingKind, BlockLayout};
use bytemuck::Zeroable;

fn frame_members() -> Vec<(&'static str, usize)> {
    vec![
        ("view_proj", offset_of!(FrameUniforms, view_proj)),
        (
            "camera_position",
            offset_of!(FrameUniforms, camera_position),
        ),
        (
            "projection_kind",
            offset_of!(FrameUniforms, projection_kind),
        ),
        ("camera_forward", offset_of!(FrameUniforms, camera_forward)),
        ("light_count", offset_of!(FrameUniforms, light_count)),
        ("ambient_model", offset_of!(FrameUniforms, ambient_model)),
        ("ambient", offset_of!(FrameUniforms, ambient)),
        ("lights", offset_of!(FrameUniforms, lights)),
        (
            "lights[].position",
            offset_of!(FrameUniforms, lights) + offset_of!(GpuLight, position),
        ),
        (
            "lights[].kind",
            offset_of!(FrameUniforms, lights) + offset_of!(GpuLight, kind),
        ),
        (
            "lights[].color",
            offset_of!(FrameUniforms, lights) + offset_of!(GpuLight, color),
        ),
        (
            "lights[].distance",
            offset_of!(FrameUniforms, lights) + offset_of!(GpuLight, distance),
        ),
        (
            "lights[].direction",
            offset_of!(FrameUniforms, lights) + offset_of!(GpuLight, direction),
        ),
        (
            "lights[].decay",
            offset_of!(FrameUniforms, lights) + offset_of!(GpuLight, decay),
        ),
        (
            "lights[].cos_inner",
            offset_of!(FrameUniforms, lights) + offset_of!(GpuLight, cos_inner),
        ),
        (
            "lights[].cos_outer",
            offset_of!(FrameUniforms, lights) + offset_of!(GpuLight, cos_outer),
        ),
    ]
}

fn push_members() -> Vec<(&'static str, usize)> {
    vec![
        ("model", offset_of!(DrawPush, model)),
        ("normal_matrix", offset_of!(DrawPush, normal_matrix)),
        ("object", offset_of!(DrawPush, object)),
    ]
}

fn check(block: &BlockLayout, size: usize, members: &[(&str, usize)], who: &str) {
    assert_eq!(block.size as usize, size, "{who}: block size");
    for (path, offset) in members {
        let m = block
            .member(path)
            .unwrap_or_else(|| panic!("{who}: shader block has no member {path}"));
        assert_eq!(m.offset as usize, *offset, "{who}: offset of {path}");
    }
    // Every top-level shader member is mirrored on the Rust side (padding excluded).
    for m in block
        .members
        .iter()
        .filter(|m| !m.path.contains('.') && !m.path.contains('['))
    {
        assert!(
            m.path.starts_with('_') || members.iter().any(|(p, _)| *p == m.path),
            "{who}: shader member {} has no Rust counterpart",
            m.path
        );
    }
}

#[test]
fn frame_uniforms_match_every_module_that_declares_them() {
    let mut seen = 0;
    for module in generated::ALL {
        for (set, binding, block) in module.uniform_blocks {
            if block.type_name != "FrameUniforms" {
                continue;
            }
            seen += 1;
            assert_eq!((*set, *binding), (0, 0), "{}", module.file);
            let who = format!("{} ({})", module.file, module.variant);
            check(block, size_of::<FrameUniforms>(), &frame_members(), &who);
            let lights = block.member("lights[]").expect("lights array");
            assert_eq!(
                lights.stride as usize,
                size_of::<GpuLight>(),
                "{who}: light stride"
            );
            assert_eq!(
                block.member("lights").unwrap().size as usize,
                MAX_LIGHTS * size_of::<GpuLight>()
            );
            let ambient = block.member("ambient[]").expect("ambient array");
            assert_eq!(ambient.stride, 16, "{who}: std140 vec4 array stride");
        }
    }
    assert!(
        seen >= 2,
        "expected the forward shaders to declare FrameUniforms"
    );
}

/// The forward specialization constants (`shaders/include/ambient_spec.glsl`,
/// `draw_spec.glsl`): every specialized forward variant declares exactly the `SpecId`s of
/// the ambient slots its model reads (3·slot + channel, the `.xyz` of `PackedAmbient`; none
/// for a probe volume's variant), of the switch, of the material's 16 floats and of each
/// light of its light set (a `GpuLight`'s words but its kind and padding); no placeholder is
/// left as a plain constant, and no other module (uber, floor, compute) declares any.
#[test]
fn specialized_variants_take_exactly_their_models_slots_as_spec_constants() {
    use ambit::vk::spirv_spec::{placeholder_id, spec_ids};
    // Slots read per AmbientKind id: none, constant, hemispheric, SH4, SH9, cubemap, six.
    const SLOTS: [u32; 7] = [0, 1, 3, 4, 9, 0, 6];
    let mut specialized = 0;
    for module in generated::ALL {
        let who = format!("{} ({})", module.file, module.variant);
        let global_model = module.file == "forward.frag"
            && module.define("AMBIENT_VOLUME").is_none()
            && module.define("AMBIENT_MODEL").is_some();
        let lights = match module.define("LIGHT_SET") {
            // The digits' sum: directional, point and spot lights.
            Some(set) => set.bytes().map(|d| u32::from(d - b'0')).sum(),
            None => 0,
        };
        let draw = (DRAW_SPEC_SWITCH..LIGHT_SPEC_FIRST).chain(
            (0..16 * lights)
                .filter(|i| ![3, 14, 15].contains(&(i % 16)))
                .map(|i| LIGHT_SPEC_FIRST + i),
        );
        let expected: Vec<u32> = match module.define("AMBIENT_MODEL") {
            Some(m) if global_model => (0..3 * SLOTS[m.parse::<usize>().unwrap()])
                .chain(draw)
                .collect(),
            Some(_) if module.file == "forward.frag" => draw.collect(),
            _ => Vec::new(),
        };
        specialized += usize::from(!expected.is_empty());
        assert_eq!(module.spec_ids, expected.as_slice(), "{who}");
        assert_eq!(spec_ids(module.words()), expected, "{who}: decorations");
        // No OpConstant (opcode 43) of a 32-bit float still holds a placeholder.
        let words = module.words();
        let mut i = 5;
        while i < words.len() {
            let count = (words[i] >> 16) as usize;
            if words[i] & 0xffff == 43 && count == 4 {
                assert_eq!(placeholder_id(words[i + 3]), None, "{who}: word {i}");
            }
            i += count;
        }
    }
    // 7 models × 11 light sets × specular × emission × projection, and the 80 volume
    // variants.
    assert_eq!(specialized, 7 * 11 * 8 + 80);
    let mut slots = [[0.0f32; 4]; 9];
    for (s, slot) in slots.iter_mut().enumerate() {
        *slot = [s as f32, s as f32 + 0.25, s as f32 + 0.5, -1.0];
    }
    let c = ambient_spec_constants(&slots);
    assert_eq!(c.len(), AMBIENT_SPEC_CONSTANTS);
    for (k, bits) in c.iter().enumerate() {
        assert_eq!(
            f32::from_bits(*bits),
            (k / 3) as f32 + (k % 3) as f32 * 0.25
        );
    }
    let m = GpuMaterial {
        diffuse_shininess: [0.1, 0.2, 0.3, 32.0],
        specular: [0.4, 0.5, 0.6, 0.0],
        emission: [0.7, 0.8, 0.9, 0.0],
        ambient: [1.0, 1.5, 2.0, 0.0],
    };
    let mut light = GpuLight::zeroed();
    light.color = [2.0, 3.0, 4.0];
    light.cos_outer = 0.5;
    let baked = forward_spec_constants(&slots, Some((&m, &[light, light, light])));
    let window = forward_spec_constants(&slots, None);
    assert_eq!(baked[..AMBIENT_SPEC_CONSTANTS], c[..]);
    assert_eq!(window[..AMBIENT_SPEC_CONSTANTS], c[..]);
    let s = DRAW_SPEC_SWITCH as usize;
    assert_eq!(
        (f32::from_bits(baked[s]), f32::from_bits(window[s])),
        (1.0, 0.0)
    );
    let floats: Vec<f32> = baked[MATERIAL_SPEC_FIRST as usize..]
        .iter()
        .map(|b| f32::from_bits(*b))
        .collect();
    assert_eq!(floats[..4], m.diffuse_shininess);
    assert_eq!(floats[12..16], m.ambient);
    // Two lights of the three: colour at words 4-6, cos_outer at 13; nothing after them.
    for l in 0..2 {
        assert_eq!(floats[16 + 16 * l + 4..16 + 16 * l + 7], [2.0, 3.0, 4.0]);
        assert_eq!(floats[16 + 16 * l + 13], 0.5);
    }
    assert_eq!(baked.len(), LIGHT_SPEC_FIRST as usize + 32);
    assert!(window[s..].iter().all(|&b| b == 0));
}

#[test]
fn draw_push_constants_match_every_module_that_declares_them() {
    let mut seen = 0;
    for module in generated::ALL {
        let Some(block) = &module.push_constants else {
            continue;
        };
        if block.type_name != "DrawPush" {
            continue;
        }
        seen += 1;
        let who = format!("{} ({})", module.file, module.variant);
        check(block, size_of::<DrawPush>(), &push_members(), &who);
    }
    assert!(seen >= 2);
}

#[test]
fn the_material_window_matches_every_module_that_declares_it() {
    let members = [
        ("material", 0),
        (
            "material.diffuse_shininess",
            offset_of!(GpuMaterial, diffuse_shininess),
        ),
        ("material.specular", offset_of!(GpuMaterial, specular)),
        ("material.emission", offset_of!(GpuMaterial, emission)),
        ("material.ambient", offset_of!(GpuMaterial, ambient)),
    ];
    let mut seen = 0;
    for module in generated::ALL {
        assert!(
            module
                .storage_blocks
                .iter()
                .all(|(_, _, b)| b.type_name != "Materials"),
            "{} ({}): the per-object materials are a uniform window now",
            module.file,
            module.variant
        );
        for (set, binding, block) in module.uniform_blocks {
            if block.type_name != "ObjectMaterial" {
                continue;
            }
            seen += 1;
            let who = format!("{} ({})", module.file, module.variant);
            // Binding 3 is bound as a dynamic window of exactly one GpuMaterial.
            assert_eq!((*set, *binding), (0, 3), "{who}");
            check(block, size_of::<GpuMaterial>(), &members, &who);
        }
    }
    // The vertex shader and every fragment variant.
    assert!(seen >= 600, "{seen}");
}

#[test]
fn the_cpu_normal_matrix_is_the_signed_cofactor() {
    use glam::{Mat4, Quat, Vec3};
    // Mirrored and non-uniformly scaled: the normal of the plane x = 1 stays outward.
    let m = Mat4::from_scale_rotation_translation(
        Vec3::new(-2.0, 3.0, 0.5),
        Quat::from_rotation_y(0.7),
        Vec3::new(1.0, 2.0, 3.0),
    );
    let push = DrawPush::new(m, 7);
    assert_eq!(push.object, 7);
    let n = |c: usize| {
        Vec3::new(
            push.normal_matrix[c][0],
            push.normal_matrix[c][1],
            push.normal_matrix[c][2],
        )
    };
    let normal_matrix = glam::Mat3::from_cols(n(0), n(1), n(2));
    // cofactor(M)·sign(det M) = |det M| · M^-T.
    let m3 = glam::Mat3::from_mat4(m);
    let expected = m3.inverse().transpose() * m3.determinant().abs();
    assert!((normal_matrix - expected)
        .abs()
        .to_cols_array()
        .iter()
        .all(|e| *e < 1e-5));
    // Any tangent t of a surface stays perpendicular to the transformed normal.
    let (t, normal) = (Vec3::new(0.3, -0.2, 0.9), Vec3::new(0.9, 0.3, 0.0));
    let t = t - normal * t.dot(normal) / normal.length_squared();
    assert!((m3 * t).dot(normal_matrix * normal).abs() < 1e-5);
}

#[test]
fn forward_fragment_bindings_are_the_uniforms_the_irradiance_cube_and_the_material() {
    let m = ambit::render::shaders::module("forward.frag", "default");
    let kinds: Vec<_> = m
        .bindings
        .iter()
        .map(|b| (b.set, b.binding, b.kind))
        .collect();
    assert!(kinds.contains(&(0, 0, BindingKind::UniformBuffer)));
    assert!(kinds.contains(&(0, 1, BindingKind::SampledImage)));
    assert!(kinds.contains(&(0, 2, BindingKind::Sampler)));
    assert!(kinds.contains(&(0, 3, BindingKind::UniformBuffer)));
}

#[test]
fn every_module_is_valid_spirv_with_the_magic_number() {
    for m in generated::ALL {
        assert_eq!(m.words()[0], 0x0723_0203, "{} ({})", m.file, m.variant);
        // SPIR-V 1.3 as asked of naga's writer.
        assert_eq!(m.words()[1], 0x0001_0300, "{} ({})", m.file, m.variant);
    }
}

/// The probe volume (shaders/include/volume.glsl): the `ProbeVolume` uniform block at set 0,
/// binding 4 equal to `GpuVolumeHeader` member by member, its 3D texture at binding 5 and
/// sampler at 6, in every volume variant and no other.
#[test]
fn the_probe_volume_block_matches_every_module_that_declares_it() {
    use ambit::render::gpu_layout::GpuVolumeHeader;
    let members = [
        ("box_min", offset_of!(GpuVolumeHeader, box_min)),
        ("scale", offset_of!(GpuVolumeHeader, scale)),
        ("upper", offset_of!(GpuVolumeHeader, upper)),
        ("inv_extent", offset_of!(GpuVolumeHeader, inv_extent)),
        ("slot_step", offset_of!(GpuVolumeHeader, slot_step)),
    ];
    let mut seen = 0;
    for module in generated::ALL {
        let volume = module.define("AMBIENT_VOLUME").is_some();
        let who = format!("{} ({})", module.file, module.variant);
        let block = module
            .uniform_blocks
            .iter()
            .find(|(_, _, b)| b.type_name == "ProbeVolume");
        assert_eq!(block.is_some(), volume, "{who}");
        let Some((set, binding, block)) = block else {
            continue;
        };
        seen += 1;
        assert_eq!((*set, *binding), (0, 4), "{who}");
        check(block, size_of::<GpuVolumeHeader>(), &members, &who);
        let kinds: Vec<_> = module
            .bindings
            .iter()
            .map(|b| (b.set, b.binding, b.kind))
            .collect();
        assert!(kinds.contains(&(0, 5, BindingKind::SampledImage)), "{who}");
        assert!(kinds.contains(&(0, 6, BindingKind::Sampler)), "{who}");
    }
    // 5 grid models × 4 light sets (generic, none, one directional, one point) × specular ×
    // emission (the projection decided at run time), and uber_volume.
    assert_eq!(seen, 5 * 4 * 2 * 2 + 1);
}

/// `pack_volume` writes the block the shader reads (worked by hand for this grid) and each
/// probe's linear slots packed RGB after RGB into its texel of each texel's block, stacked
/// along the axis with the fewest probes.
#[test]
fn pack_volume_writes_the_block_and_the_slot_texture() {
    use ambit::lighting::volume::linear_slots;
    use ambit::lighting::{AmbientModel, ProbeGrid, ProbeVolume};
    use ambit::render::gpu_layout::{pack_volume, stacking_axis, texels_per_probe};
    use glam::Vec3;
    let grid = ProbeGrid {
        min: Vec3::new(-1.0, 0.0, 2.0),
        max: Vec3::new(1.0, 3.0, 4.0),
        counts: [2, 3, 1],
    };
    let probes: Vec<AmbientModel> = (0..6)
        .map(|p| AmbientModel::Hemispheric {
            sky: Vec3::splat(p as f32),
            ground: Vec3::new(0.5, 0.25, 0.0),
            direction: Vec3::Y,
        })
        .collect();
    let volume = ProbeVolume { grid, probes };
    let packed = pack_volume(&volume);
    let h = packed.header;
    assert_eq!(h.box_min, [-1.0, 0.0, 2.0, 4.0]); // slots (SH4 form) in w
    assert_eq!(h.scale, [1.0, 1.0, 0.5, 0.0]); // counts / (max - min)
    assert_eq!(h.upper, [1.5, 2.5, 0.5, 0.0]);
    // Four RGB slots in three texels, stacked along z (one probe): a 2 × 3 × 3 texture.
    assert_eq!(packed.axis, 2);
    assert_eq!(packed.extent, [2, 3, 3]);
    assert_eq!(h.inv_extent, [0.5, 1.0 / 3.0, 1.0 / 3.0, 0.0]);
    assert_eq!(h.slot_step, [0.0, 0.0, 1.0 / 3.0, 0.0]);
    assert_eq!(packed.texels.len(), 2 * 3 * 3);
    for (p, model) in volume.probes.iter().enumerate() {
        let [i, j, _] = grid.cell(p).map(|c| c as usize);
        let texel = |t: usize| packed.texels[i + 2 * (j + 3 * t)];
        let s = linear_slots(model);
        // Slot s channel c is float 3s + c: (s0 s0 s0 s1) (s1 s1 s2 s2) (s2 s3 s3 s3).
        assert_eq!(texel(0), [s[0].x, s[0].y, s[0].z, s[1].x], "probe {p}");
        assert_eq!(texel(1), [s[1].y, s[1].z, s[2].x, s[2].y], "probe {p}");
        assert_eq!(texel(2), [s[2].z, s[3].x, s[3].y, s[3].z], "probe {p}");
    }
    let per_model = [1, 4, 6, 9].map(texels_per_probe);
    assert_eq!(per_model, [1, 3, 5, 7]);
    // The axis with the fewest probes, z before y before x on ties.
    assert_eq!(stacking_axis([4, 4, 4]), 2);
    assert_eq!(stacking_axis([1, 3, 3]), 0);
    assert_eq!(stacking_axis([3, 2, 2]), 2);
    assert_eq!(stacking_axis([5, 2, 9]), 1);
}
