//! The irradiance walk's GPU layouts (`WalkPush`, `GpuWalkNode` in
//! engine/render/irradiance.rs) equal those naga reflected from `irradiance_walk.comp`, in
//! every variant, member by member.

use std::mem::{offset_of, size_of};

use ambit::render::irradiance::{GpuWalkNode, WalkPush};
use ambit::render::shaders::generated;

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
        let (set, binding, tree) = module
            .storage_blocks
            .iter()
            .find(|(_, _, b)| b.type_name == "Tree")
            .unwrap_or_else(|| panic!("{who}: no Tree block"));
        assert_eq!((*set, *binding), (0, 0), "{who}");
        let nodes = tree.member("nodes[]").expect("nodes array");
        assert_eq!(nodes.stride as usize, size_of::<GpuWalkNode>(), "{who}");
        for (path, offset) in [
            ("nodes[].cone", offset_of!(GpuWalkNode, cone)),
            ("nodes[].r", offset_of!(GpuWalkNode, r)),
            ("nodes[].g", offset_of!(GpuWalkNode, g)),
            ("nodes[].b", offset_of!(GpuWalkNode, b)),
            ("nodes[].link", offset_of!(GpuWalkNode, link)),
        ] {
            let m = tree
                .member(path)
                .unwrap_or_else(|| panic!("{who}: no {path}"));
            assert_eq!(m.offset as usize, offset, "{who}: {path}");
        }
        let bindings: Vec<(u32, u32)> = module
            .storage_blocks
            .iter()
            .map(|(s, b, _)| (*s, *b))
            .collect();
        assert_eq!(bindings.len(), 3, "{who}: tree, progress, pending");
        for expected in [(0, 0), (0, 1), (0, 2)] {
            assert!(bindings.contains(&expected), "{who}: {expected:?}");
        }
    }
    // The one-texel default and the 4 × 2 `wide` variant.
    assert_eq!(seen, 2);
}
