//! Probe volumes on the GPU: the bakes the renderer did ([`crate::probes::bake()`] with its own
//! forward pass) and the volumes frames sample: each one uniform block and one RGBA32F 3D
//! texture of its probes' slots ([`super::gpu_layout::pack_volume`]), sampled with
//! hardware trilinear filtering.
//!
//! Identity as in [`super::resident`]: a bake is keyed by the address of its
//! `Arc<ProbeBake>`, an uploaded volume by that of its `Arc<ProbeVolume>`, each entry holding
//! a `Weak` so the address cannot be reused while it lives. Entries whose source no scene
//! holds any more are dropped after each frame (buffers and images through the deletion
//! queue).
#![forbid(unsafe_code)]

use std::collections::HashMap;
use std::sync::{Arc, Weak};

use ash::vk;

use super::deletion::DeletionQueue;
use super::gpu_layout::pack_volume;
use crate::lighting::ProbeVolume;
use crate::probes::bake::{ambient_of, BakeOutput};
use crate::scene::{Ambient, ProbeBake};
use crate::vk::sync::ImageState;
use crate::vk::{Buffer, Gpu, Image, ImageDesc, RowPitch, UsePoint, VkError};

/// The identity of an uploaded volume, unique over the renderer's lifetime.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct VolumeId(u64);

struct Uploaded {
    source: Weak<ProbeVolume>,
    id: VolumeId,
    gpu: GpuVolume,
    used: UsePoint,
}

/// A volume on the GPU: its uniform block and its 3D texture (in `ShaderRead`).
pub(crate) struct GpuVolume {
    /// The uniform block (`GpuVolumeHeader`).
    pub header: Buffer,
    /// The probes' slots.
    pub slots: Image,
}

impl GpuVolume {
    /// Packs and uploads `volume` (one submission: staging copy into the 3D image).
    fn new(gpu: &Gpu, volume: &ProbeVolume) -> Result<GpuVolume, VkError> {
        if !gpu.info().linear_filter_rgba32f {
            return Err(VkError::Requirement {
                what: "linear filtering of R32G32B32A32_SFLOAT images (probe volumes)".into(),
                reason: "the device does not offer SAMPLED_IMAGE_FILTER_LINEAR for that format"
                    .into(),
            });
        }
        let packed = pack_volume(volume);
        let header = Buffer::with_data(
            gpu,
            "probe volume block",
            vk::BufferUsageFlags::UNIFORM_BUFFER,
            bytemuck::bytes_of(&packed.header),
        )?;
        let slots = Image::new(
            gpu,
            &ImageDesc::new_3d(
                "probe volume slots",
                vk::Format::R32G32B32A32_SFLOAT,
                packed.extent,
                vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
            ),
        )?;
        let staging = Buffer::with_data(
            gpu,
            "probe volume staging",
            vk::BufferUsageFlags::TRANSFER_SRC,
            bytemuck::cast_slice(&packed.texels),
        )?;
        let pitch = RowPitch {
            bytes: packed.extent[0] * 16,
        };
        gpu.submit("upload probe volume", |rec| {
            rec.barrier(
                &[(&slots, ImageState::Undefined, ImageState::TransferDst)],
                &[],
            );
            rec.copy_buffer_to_image(&staging, &slots, pitch);
            rec.barrier(
                &[(&slots, ImageState::TransferDst, ImageState::ShaderRead)],
                &[],
            );
            Ok(())
        })?;
        Ok(GpuVolume { header, slots })
    }
}

/// A bake the renderer did, with its volume behind one `Arc` (so its buffer is uploaded once).
struct Baked {
    source: Weak<ProbeBake>,
    output: Arc<BakeOutput>,
    volume: Arc<ProbeVolume>,
}

/// Bakes done and volumes uploaded (module docs).
#[derive(Default)]
pub(crate) struct Volumes {
    baked: HashMap<*const ProbeBake, Baked>,
    uploaded: HashMap<*const ProbeVolume, Uploaded>,
    next: u64,
}

impl Volumes {
    /// The bake of `bake`, if the renderer has done it.
    pub fn baked(&self, bake: &Arc<ProbeBake>) -> Option<&Arc<BakeOutput>> {
        self.baked
            .get(&Arc::as_ptr(bake))
            .filter(|b| b.source.strong_count() > 0)
            .map(|b| &b.output)
    }

    /// Keeps the bake of `bake`.
    pub fn keep_bake(&mut self, bake: &Arc<ProbeBake>, out: Arc<BakeOutput>) {
        let volume = Arc::new(out.baked.volume.clone());
        self.baked.insert(
            Arc::as_ptr(bake),
            Baked {
                source: Arc::downgrade(bake),
                output: out,
                volume,
            },
        );
    }

    /// The ambient a frame shades with for scene ambient `ambient`: a bake's volume (baked
    /// before), a one-probe volume's model, anything else as it is. `None` for a bake not
    /// done yet.
    pub fn effective(&self, ambient: &Ambient) -> Option<Ambient> {
        match ambient {
            Ambient::Bake(b) => self
                .baked
                .get(&Arc::as_ptr(b))
                .filter(|b| b.source.strong_count() > 0)
                .map(|b| match &b.volume.probes[..] {
                    [_] => ambient_of(&b.volume),
                    _ => Ambient::Volume(b.volume.clone()),
                }),
            Ambient::Volume(v) if v.probes.len() == 1 => Some(ambient_of(v)),
            other => Some(other.clone()),
        }
    }

    /// Uploads `volume` (once) and returns its identity, uniform block and texture.
    pub fn upload(
        &mut self,
        gpu: &Gpu,
        volume: &Arc<ProbeVolume>,
    ) -> Result<(VolumeId, &GpuVolume), VkError> {
        let key = Arc::as_ptr(volume);
        if !self.uploaded.contains_key(&key) {
            self.next += 1;
            let uploaded = GpuVolume::new(gpu, volume)?;
            self.uploaded.insert(
                key,
                Uploaded {
                    source: Arc::downgrade(volume),
                    id: VolumeId(self.next),
                    gpu: uploaded,
                    used: UsePoint::NONE,
                },
            );
        }
        let u = &self.uploaded[&key];
        Ok((u.id, &u.gpu))
    }

    /// Notes that the submission or recording at `point` used `volume`'s block and texture.
    pub fn mark_used(&mut self, volume: &Arc<ProbeVolume>, point: UsePoint) {
        if let Some(u) = self.uploaded.get_mut(&Arc::as_ptr(volume)) {
            u.used = u.used.merge(point);
        }
    }

    /// Drops the bakes and volumes no scene holds any more; returns the volumes whose
    /// descriptor sets must go too.
    pub fn evict(&mut self, deletions: &mut DeletionQueue) -> Vec<VolumeId> {
        self.baked.retain(|_, b| b.source.strong_count() > 0);
        let gone: Vec<*const ProbeVolume> = self
            .uploaded
            .iter()
            .filter(|(_, u)| u.source.strong_count() == 0)
            .map(|(k, _)| *k)
            .collect();
        gone.into_iter()
            .filter_map(|k| self.uploaded.remove(&k))
            .map(|u| {
                deletions.retire(u.used, u.gpu.header);
                deletions.retire(u.used, u.gpu.slots);
                u.id
            })
            .collect()
    }
}
