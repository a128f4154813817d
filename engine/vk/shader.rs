//! Reflection of the SPIR-V modules that `build.rs` compiles: stages, descriptor bindings,
//! push-constant and uniform block layouts, and the words. Plain data, defined at the Vulkan
//! layer so that [`super::Program`] can build layouts from it without knowing any pass.
#![forbid(unsafe_code)]

/// Pipeline stage of a module.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShaderStage {
    /// Vertex shader.
    Vertex,
    /// Fragment shader.
    Fragment,
    /// Compute shader.
    Compute,
}

/// What a descriptor binding holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BindingKind {
    /// `uniform` block (`UNIFORM_BUFFER`).
    UniformBuffer,
    /// `buffer` block (`STORAGE_BUFFER`).
    StorageBuffer,
    /// `texture*` (`SAMPLED_IMAGE`).
    SampledImage,
    /// `image*` (`STORAGE_IMAGE`).
    StorageImage,
    /// `sampler` (`SAMPLER`).
    Sampler,
}

/// One descriptor binding used by a module.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BindingInfo {
    /// Descriptor set index.
    pub set: u32,
    /// Binding index within the set.
    pub binding: u32,
    /// What it holds.
    pub kind: BindingKind,
    /// The GLSL variable's name.
    pub name: &'static str,
}

/// One member of a block, flattened: `path` like `lights[].color`, `offset` from the block
/// start (for array element 0), `stride` non-zero for the array entries (`path` ends in `[]`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MemberLayout {
    /// Member path, e.g. `lights[].color`.
    pub path: &'static str,
    /// Byte offset from the block start.
    pub offset: u32,
    /// Size in bytes.
    pub size: u32,
    /// Array stride in bytes; 0 for a non-array member.
    pub stride: u32,
}

/// A uniform or push-constant block as naga laid it out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BlockLayout {
    /// The block's type name.
    pub type_name: &'static str,
    /// The block's instance name.
    pub instance: &'static str,
    /// Size in bytes.
    pub size: u32,
    /// Every member, flattened.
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
    /// The preprocessor defines this permutation was compiled with, `(name, value)`.
    pub defines: &'static [(&'static str, &'static str)],
    /// The module's stage.
    pub stage: ShaderStage,
    /// `local_size` of a compute module (unused for other stages).
    pub workgroup_size: [u32; 3],
    /// Every descriptor binding the module uses.
    pub bindings: &'static [BindingInfo],
    /// The push-constant block, if any.
    pub push_constants: Option<BlockLayout>,
    /// `(set, binding, layout)` of each uniform block.
    pub uniform_blocks: &'static [(u32, u32, BlockLayout)],
    /// `(set, binding, layout)` of each storage block (std430).
    pub storage_blocks: &'static [(u32, u32, BlockLayout)],
    /// The `SpecId`s of its specialization constants, ascending (each a 4-byte scalar; see
    /// [`super::spirv_spec`]): a pipeline of the module sets them all.
    pub spec_ids: &'static [u32],
    /// The SPIR-V module, native-endian words as bytes.
    pub spirv: &'static SpirvBytes<[u8]>,
}

/// SPIR-V bytes aligned for reading as `u32` words.
#[repr(C, align(4))]
#[derive(Debug)]
pub struct SpirvBytes<T: ?Sized>(pub T);

impl ShaderModuleInfo {
    /// The SPIR-V words.
    pub fn words(&self) -> &'static [u32] {
        bytemuck::cast_slice(&self.spirv.0)
    }

    /// The value of define `name` in this permutation, if defined.
    pub fn define(&self, name: &str) -> Option<&'static str> {
        self.defines
            .iter()
            .find(|(k, _)| *k == name)
            .map(|(_, v)| *v)
    }
}
