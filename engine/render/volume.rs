//! Probe volumes on the GPU: the bakes the renderer did ([`crate::probes::bake()`] with its own
//! forward pass) and the storage buffers of the volumes frames sample.
//!
//! Identity as in [`super::resident`]: a bake is keyed by the address of its
//! `Arc<ProbeBake>`, an uploaded volume by that of its `Arc<ProbeVolume>`, each entry holding
//! a `Weak` so the address cannot be reused while it lives. Entries whose source no scene
//! holds any more are dropped after each frame (buffers through the deletion queue).
#![forbid(unsafe_code)]

use std::collections::HashMap;
use std::sync::{Arc, Weak};

use ash::vk;

use super::deletion::DeletionQueue;
use super::gpu_layout::pack_volume;
use crate::lighting::ProbeVolume;
use crate::probes::bake::{ambient_of, BakeOutput};
use crate::scene::{Ambient, ProbeBake};
use crate::vk::{Buffer, Gpu, UsePoint, VkError};

/// The identity of an uploaded volume, unique over the renderer's lifetime.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct VolumeId(u64);

struct Uploaded {
    source: Weak<ProbeVolume>,
    id: VolumeId,
    buffer: Buffer,
    used: UsePoint,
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

    /// Uploads `volume` (once) and returns its identity and buffer.
    pub fn upload(
        &mut self,
        gpu: &Gpu,
        volume: &Arc<ProbeVolume>,
    ) -> Result<(VolumeId, &Buffer), VkError> {
        let key = Arc::as_ptr(volume);
        if !self.uploaded.contains_key(&key) {
            self.next += 1;
            let buffer = Buffer::with_data(
                gpu,
                "probe volume",
                vk::BufferUsageFlags::STORAGE_BUFFER,
                &pack_volume(volume),
            )?;
            self.uploaded.insert(
                key,
                Uploaded {
                    source: Arc::downgrade(volume),
                    id: VolumeId(self.next),
                    buffer,
                    used: UsePoint::NONE,
                },
            );
        }
        let u = &self.uploaded[&key];
        Ok((u.id, &u.buffer))
    }

    /// Notes that the submission or recording at `point` used `volume`'s buffer.
    pub fn mark_used(&mut self, volume: &Arc<ProbeVolume>, point: UsePoint) {
        if let Some(u) = self.uploaded.get_mut(&Arc::as_ptr(volume)) {
            u.used = u.used.merge(point);
        }
    }

    /// Drops the bakes and buffers no scene holds any more; returns the volumes whose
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
                deletions.retire(u.used, u.buffer);
                u.id
            })
            .collect()
    }
}
