//! The shader modules compiled by `build.rs`, with the layouts reflected from naga.
#![forbid(unsafe_code)]

/// Pipeline stage of a module.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShaderStage {
    Vertex,
    Fragment,
    Compute,
}

/// What a descriptor binding holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BindingKind {
    UniformBuffer,
    StorageBuffer,
    SampledImage,
    StorageImage,
    Sampler,
}

/// One descriptor binding used by a module.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BindingInfo {
    pub set: u32,
    pub binding: u32,
    pub kind: BindingKind,
    pub name: &'static str,
}

/// One member of a block, flattened: `path` like `lights[].color`, `offset` from the block
/// start (for array element 0), `stride` non-zero for the array entries (`path` ends in `[]`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MemberLayout {
    pub path: &'static str,
    pub offset: u32,
    pub size: u32,
    pub stride: u32,
}

/// A uniform or push-constant block as naga laid it out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BlockLayout {
    pub type_name: &'static str,
    pub instance: &'static str,
    pub size: u32,
    pub members: &'static [MemberLayout],
}

impl BlockLayout {
    /// The member at `path`, if any.
    pub fn member(&self, path: &str) -> Option<&MemberLayout> {
        self.members.iter().find(|m| m.path == path)
    }
}

/// A compiled SPIR-V module with its reflection.
#[derive(Debug)]
pub struct ShaderModuleInfo {
    /// Path under `shaders/`, e.g. `forward.frag`.
    pub file: &'static str,
    /// Permutation name (`default` or a `// @variant` name).
    pub variant: &'static str,
    pub stage: ShaderStage,
    pub workgroup_size: [u32; 3],
    pub bindings: &'static [BindingInfo],
    pub push_constants: Option<BlockLayout>,
    /// `(set, binding, layout)` of each uniform block.
    pub uniform_blocks: &'static [(u32, u32, BlockLayout)],
    pub words: &'static [u32],
}

/// The generated table of modules.
pub mod generated {
    include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
}

/// Looks up a compiled module by file and variant.
///
/// # Panics
/// If no such module was compiled: a programming error (the set is fixed at build time).
pub fn module(file: &str, variant: &str) -> &'static ShaderModuleInfo {
    generated::ALL
        .iter()
        .copied()
        .find(|m| m.file == file && m.variant == variant)
        .unwrap_or_else(|| missing_module(file, variant))
}

#[cold]
fn missing_module(file: &str, variant: &str) -> ! {
    panic!("shader {file} variant {variant} was not compiled by build.rs")
}
