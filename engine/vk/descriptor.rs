//! Descriptor sets: one pool per set, sized exactly from the program's reflected bindings.

use std::sync::Arc;

use ash::vk;

use super::device::{Counters, Gpu, Shared};
use super::error::{Check, VkError};
use super::external::ExternalImage;
use super::pipeline::Program;
use super::resources::{Buffer, Image, Sampler};

/// What to bind at one binding of set 0.
pub enum DescriptorWrite<'r> {
    /// A uniform buffer, whole.
    UniformBuffer(&'r Buffer),
    /// A window of `range` bytes of a uniform buffer whose start is given at bind time
    /// (`UNIFORM_BUFFER_DYNAMIC`, [`super::Recorder::bind_set_at`]): the binding must be one of
    /// the program's dynamic uniforms ([`super::GraphicsDesc::dynamic_uniforms`]).
    DynamicUniformBuffer(&'r Buffer, u64),
    /// A storage buffer, whole.
    StorageBuffer(&'r Buffer),
    /// Sampled image in `ShaderRead` (its default view: 2D or cube).
    SampledImage(&'r Image),
    /// Storage image in `ComputeWrite`; a cubemap binds its 2D-array view.
    StorageImage(&'r Image),
    /// A caller's image as a storage image in `GENERAL` (a cube through its 2D-array view).
    ExternalStorageImage(&'r ExternalImage),
    /// A sampler.
    Sampler(&'r Sampler),
}

/// The info a descriptor write points to.
enum Info {
    Buffer(vk::DescriptorBufferInfo),
    Image(vk::DescriptorImageInfo),
}

/// The descriptor type and info of a write (pure).
fn describe(write: &DescriptorWrite<'_>) -> (vk::DescriptorType, Info) {
    let buffer = |b: &Buffer| {
        Info::Buffer(
            vk::DescriptorBufferInfo::default()
                .buffer(b.raw)
                .range(vk::WHOLE_SIZE),
        )
    };
    let image = |view, layout| {
        Info::Image(
            vk::DescriptorImageInfo::default()
                .image_view(view)
                .image_layout(layout),
        )
    };
    match write {
        DescriptorWrite::UniformBuffer(b) => (vk::DescriptorType::UNIFORM_BUFFER, buffer(b)),
        DescriptorWrite::DynamicUniformBuffer(b, range) => (
            vk::DescriptorType::UNIFORM_BUFFER_DYNAMIC,
            Info::Buffer(
                vk::DescriptorBufferInfo::default()
                    .buffer(b.raw)
                    .range(*range),
            ),
        ),
        DescriptorWrite::StorageBuffer(b) => (vk::DescriptorType::STORAGE_BUFFER, buffer(b)),
        DescriptorWrite::SampledImage(i) => (
            vk::DescriptorType::SAMPLED_IMAGE,
            image(i.view, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL),
        ),
        // A cubemap is written through its 2D-array view.
        DescriptorWrite::StorageImage(i) => (
            vk::DescriptorType::STORAGE_IMAGE,
            image(i.array_view.unwrap_or(i.view), vk::ImageLayout::GENERAL),
        ),
        DescriptorWrite::ExternalStorageImage(e) => (
            vk::DescriptorType::STORAGE_IMAGE,
            image(e.view, vk::ImageLayout::GENERAL),
        ),
        DescriptorWrite::Sampler(s) => (
            vk::DescriptorType::SAMPLER,
            Info::Image(vk::DescriptorImageInfo::default().sampler(s.raw)),
        ),
    }
}

/// A descriptor set for a program's set 0, with its own pool.
pub struct DescriptorSet {
    shared: Arc<Shared>,
    pool: vk::DescriptorPool,
    pub(crate) raw: vk::DescriptorSet,
}

impl DescriptorSet {
    /// Allocates a set for `program` and writes `writes` (`(binding, what)`).
    ///
    /// # Panics
    /// If a write's kind does not match the program's binding, or a binding is missing
    /// (programming errors: bindings are fixed by the shaders).
    pub fn new(
        gpu: &Gpu,
        program: &Program,
        writes: &[(u32, DescriptorWrite<'_>)],
    ) -> Result<DescriptorSet, VkError> {
        let shared = gpu.shared.clone();
        let sizes: Vec<_> = program
            .bindings
            .iter()
            .map(|(_, ty, _)| {
                vk::DescriptorPoolSize::default()
                    .ty(*ty)
                    .descriptor_count(1)
            })
            .collect();
        let pool_info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(1)
            .pool_sizes(&sizes);
        // SAFETY: valid device and create info.
        let pool = unsafe { shared.device.create_descriptor_pool(&pool_info, None) }
            .check("vkCreateDescriptorPool")?;
        let mut set = DescriptorSet {
            shared,
            pool,
            raw: vk::DescriptorSet::null(),
        };
        Counters::bump(&set.shared.counters.live_descriptor_sets);
        let layouts = [program.set_layout];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(pool)
            .set_layouts(&layouts);
        Counters::bump(&set.shared.counters.descriptor_sets);
        // SAFETY: the pool was sized for exactly this layout.
        set.raw = unsafe { set.shared.device.allocate_descriptor_sets(&alloc) }
            .check("vkAllocateDescriptorSets")?[0];
        assert_eq!(
            writes.len(),
            program.bindings.len(),
            "every binding of the program must be written"
        );
        // The infos first (the writes point into them), each with its binding and type.
        let infos: Vec<(u32, vk::DescriptorType, Info)> = writes
            .iter()
            .map(|(binding, write)| {
                let (ty, info) = describe(write);
                let declared = program
                    .bindings
                    .iter()
                    .find(|b| b.0 == *binding)
                    .unwrap_or_else(|| panic!("program has no binding {binding}"))
                    .1;
                assert_eq!(declared, ty, "binding {binding}: wrong descriptor kind");
                (*binding, ty, info)
            })
            .collect();
        let vk_writes: Vec<_> = infos
            .iter()
            .map(|(binding, ty, info)| {
                let w = vk::WriteDescriptorSet::default()
                    .dst_set(set.raw)
                    .dst_binding(*binding)
                    .descriptor_type(*ty);
                match info {
                    Info::Buffer(b) => w.buffer_info(std::slice::from_ref(b)),
                    Info::Image(i) => w.image_info(std::slice::from_ref(i)),
                }
            })
            .collect();
        // SAFETY: the set is not in use; every info refers to live objects of this device.
        unsafe { set.shared.device.update_descriptor_sets(&vk_writes, &[]) };
        Ok(set)
    }
}

impl Drop for DescriptorSet {
    fn drop(&mut self) {
        // SAFETY: no GPU work is pending (module invariant); destroying the pool frees the set.
        unsafe { self.shared.device.destroy_descriptor_pool(self.pool, None) };
        Counters::drop_one(&self.shared.counters.live_descriptor_sets);
    }
}
