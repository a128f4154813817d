//! The irradiance walk's GPU layouts (`WalkPush` in engine/render/irradiance.rs, the tree
//! image and the storage buffers) equal those naga reflected from `irradiance_walk.comp`, in
//! every variant, member by member; likewise the probe reduction's (`probe_reduce.comp`).

use std::mem::{offset_of, size_of};

use ambit::render::irradiance::WalkPush;
use ambit::render::shaders::generated;
use ambit::vk::shader::BindingKind;

#[test]
fn the_walk_layouts_match_the_shader() {
    let mut seen = 0;
    for module in generated::ALL
        .iter()
        .filter(|m| m.file == "irradiance_walk.comp")
    {
        seen += 1;
        let who = format!("{} ({})", module.file, module.variant);
        let push = module.push_constants.as_ref().expect("push constants");
        assert_eq!(push.type_name, "WalkPush", "{who}");
        assert_eq!(push.size as usize, size_of::<WalkPush>(), "{who}");
        for (path, offset) in [
            ("resolution", offset_of!(WalkPush, resolution)),
            ("count", offset_of!(WalkPush, count)),
            ("steps", offset_of!(WalkPush, steps)),
            ("flags", offset_of!(WalkPush, flags)),
        ] {
            let m = push
                .member(path)
                .unwrap_or_else(|| panic!("{who}: no {path}"));
            assert_eq!(m.offset as usize, offset, "{who}: {path}");
        }
        // The tree is a storage image (`GpuWalkNode`, four texels a node: its addressing is
        // `tree_texel`, checked on the GPU against the brute force in tests/gpu); progress and
        // pending are storage buffers.
        let tree = module
            .bindings
            .iter()
            .find(|b| (b.set, b.binding) == (0, 0))
            .unwrap_or_else(|| panic!("{who}: no binding 0"));
        assert_eq!(tree.kind, BindingKind::StorageImage, "{who}: {}", tree.name);
        let bindings: Vec<(u32, u32)> = module
            .storage_blocks
            .iter()
            .map(|(s, b, _)| (*s, *b))
            .collect();
        assert_eq!(bindings.len(), 2, "{who}: progress, pending");
        for expected in [(0, 1), (0, 2)] {
            assert!(bindings.contains(&expected), "{who}: {expected:?}");
        }
    }
    // The one-texel default, the 4 × 2 `wide` and the 4 × 4 `wider` variants, each also for
    // environments without negative radiance (`positive`).
    assert_eq!(seen, 6);
}

/// The probe reduction's layouts (`ReducePush`, `GpuWeights` in
/// engine/render/probe_reduce.rs) equal those naga reflected from `probe_reduce.comp`.
#[test]
fn the_probe_reduction_layouts_match_the_shader() {
    use ambit::lighting::fit::moments::MOMENT_ROWS;
    use ambit::render::probe_reduce::{GpuWeights, ReducePush};
    let module = ambit::render::shaders::module("probe_reduce.comp", "default");
    let push = module.push_constants.as_ref().expect("push constants");
    assert_eq!(push.type_name, "ReducePush");
    assert_eq!(push.size as usize, size_of::<ReducePush>());
    for (path, offset) in [
        ("resolution", offset_of!(ReducePush, resolution)),
        ("texels", offset_of!(ReducePush, texels)),
        ("flags", offset_of!(ReducePush, flags)),
        ("first_probe", offset_of!(ReducePush, first_probe)),
    ] {
        let m = push.member(path).unwrap_or_else(|| panic!("no {path}"));
        assert_eq!(m.offset as usize, offset, "{path}");
    }
    // Each storage block at its binding with a vec4 array: the weights four vec4 per texel.
    for (binding, name, member) in [
        (0, "Captures", "texels[]"),
        (1, "Weights", "w[]"),
        (2, "Behind", "texels[]"),
        (3, "Moments", "rows[]"),
    ] {
        let (set, b, block) = module
            .storage_blocks
            .iter()
            .find(|(_, _, b)| b.type_name == name)
            .unwrap_or_else(|| panic!("no {name} block"));
        assert_eq!((*set, *b), (0, binding), "{name}");
        let m = block
            .member(member)
            .unwrap_or_else(|| panic!("{name}: no {member}"));
        assert_eq!((m.offset, m.stride), (0, 16), "{name}");
    }
    // ROWS in the shader; the weights of a texel are `weights.w[4t .. 4t + 3]`.
    assert_eq!(MOMENT_ROWS, 16);
    assert_eq!(size_of::<GpuWeights>(), 4 * 16);
    assert_eq!(module.storage_blocks.len(), 4);
}
