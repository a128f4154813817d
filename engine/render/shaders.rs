//! The shader modules compiled by `build.rs` (the generated table), and lookup by file,
//! variant name or define set. The types of the table (modules, bindings, block layouts)
//! are [`crate::vk::shader`]'s.
#![forbid(unsafe_code)]

use crate::vk::shader::ShaderModuleInfo;

/// The generated table of modules: one `static` per module, named `FILE__VARIANT`, and
/// `ALL`, every module sorted by file then variant.
#[allow(missing_docs)]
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

/// The permutation of `file` compiled with exactly `defines` (in any order), if there is one.
pub fn find_by_defines(file: &str, defines: &[(&str, &str)]) -> Option<&'static ShaderModuleInfo> {
    generated::ALL.iter().copied().find(|m| {
        m.file == file
            && m.defines.len() == defines.len()
            && defines.iter().all(|(k, v)| m.define(k) == Some(*v))
    })
}

/// Every compiled permutation of `file`.
pub fn variants_of(file: &str) -> impl Iterator<Item = &'static ShaderModuleInfo> + '_ {
    generated::ALL
        .iter()
        .copied()
        .filter(move |m| m.file == file)
}

#[cold]
fn missing_module(file: &str, variant: &str) -> ! {
    panic!("shader {file} variant {variant} was not compiled by build.rs")
}
