//! Descriptor sets: one pool per set, sized exactly from the program's reflected bindings.

use std::sync::Arc;

use ash::vk;

use super::device::{Gpu, Shared};
use super::error::{Check, VkError};
use super::pipeline::Program;
use super::resources::{Buffer, Image, Sampler};

/// What to bind at one binding of set 0.
pub enum DescriptorWrite<'r> {
    UniformBuffer(&'r Buffer),
    StorageBuffer(&'r Buffer),
    /// Sampled image in `ShaderRead` (its default view: 2D or cube).
    SampledImage(&'r Image),
    /// Storage image in `ComputeWrite`; a cubemap binds its 2D-array view.
    StorageImage(&'r Image),
    Sampler(&'r Sampler),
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
        let layouts = [program.set_layout];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(pool)
            .set_layouts(&layouts);
        // SAFETY: the pool was sized for exactly this layout.
        set.raw = unsafe { set.shared.device.allocate_descriptor_sets(&alloc) }
            .check("vkAllocateDescriptorSets")?[0];
        assert_eq!(
            writes.len(),
            program.bindings.len(),
            "every binding of the program must be written"
        );
        let mut buffer_infos = Vec::new();
        let mut image_infos = Vec::new();
        for (binding, write) in writes {
            let ty = program
                .bindings
                .iter()
                .find(|b| b.0 == *binding)
                .unwrap_or_else(|| panic!("program has no binding {binding}"))
                .1;
            let expected = match write {
                DescriptorWrite::UniformBuffer(b) | DescriptorWrite::StorageBuffer(b) => {
                    buffer_infos.push((
                        *binding,
                        vk::DescriptorBufferInfo::default()
                            .buffer(b.raw)
                            .range(vk::WHOLE_SIZE),
                    ));
                    if matches!(write, DescriptorWrite::UniformBuffer(_)) {
                        vk::DescriptorType::UNIFORM_BUFFER
                    } else {
                        vk::DescriptorType::STORAGE_BUFFER
                    }
                }
                DescriptorWrite::SampledImage(i) => {
                    image_infos.push((
                        *binding,
                        vk::DescriptorImageInfo::default()
                            .image_view(i.view)
                            .image_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL),
                    ));
                    vk::DescriptorType::SAMPLED_IMAGE
                }
                DescriptorWrite::StorageImage(i) => {
                    let view = i.array_view.unwrap_or(i.view);
                    image_infos.push((
                        *binding,
                        vk::DescriptorImageInfo::default()
                            .image_view(view)
                            .image_layout(vk::ImageLayout::GENERAL),
                    ));
                    vk::DescriptorType::STORAGE_IMAGE
                }
                DescriptorWrite::Sampler(s) => {
                    image_infos.push((*binding, vk::DescriptorImageInfo::default().sampler(s.raw)));
                    vk::DescriptorType::SAMPLER
                }
            };
            assert_eq!(ty, expected, "binding {binding}: wrong descriptor kind");
        }
        let mut vk_writes = Vec::new();
        for (binding, info) in &buffer_infos {
            let ty = program.bindings.iter().find(|b| b.0 == *binding).unwrap().1;
            vk_writes.push(
                vk::WriteDescriptorSet::default()
                    .dst_set(set.raw)
                    .dst_binding(*binding)
                    .descriptor_type(ty)
                    .buffer_info(std::slice::from_ref(info)),
            );
        }
        for (binding, info) in &image_infos {
            let ty = program.bindings.iter().find(|b| b.0 == *binding).unwrap().1;
            vk_writes.push(
                vk::WriteDescriptorSet::default()
                    .dst_set(set.raw)
                    .dst_binding(*binding)
                    .descriptor_type(ty)
                    .image_info(std::slice::from_ref(info)),
            );
        }
        // SAFETY: the set is not in use; every info refers to live objects of this device.
        unsafe { set.shared.device.update_descriptor_sets(&vk_writes, &[]) };
        Ok(set)
    }
}

impl Drop for DescriptorSet {
    fn drop(&mut self) {
        // SAFETY: no GPU work is pending (module invariant); destroying the pool frees the set.
        unsafe { self.shared.device.destroy_descriptor_pool(self.pool, None) };
    }
}
