//! Deferred deletion: GPU objects the renderer no longer needs (evicted from its caches or
//! replaced), kept until the GPU is past the last submission or recording that used them
//! ([`UsePoint`], [`Gpu::is_complete`]), then destroyed, descriptor sets before the buffers,
//! images and pipelines they point at or were laid out for.
//!
//! What is safe to free when: an object used only by ambit's own submissions is free once
//! they have completed, which every [`Gpu::submit`] waits for before returning, so at the
//! next [`DeletionQueue::collect`]. An object used by a recording into a caller's command
//! buffer (`Renderer::record`) waits until the caller declares that recording complete
//! ([`Gpu::recordings_completed`]); without that, until the renderer is dropped, which the
//! caller promised to do only after its command buffers completed
//! ([`crate::vk::ExternalCommandBuffer::new`]).
#![forbid(unsafe_code)]

use crate::vk::{Buffer, DescriptorSet, Gpu, Image, Program, UsePoint};

/// One retired object.
pub(crate) enum Retired {
    Set(DescriptorSet),
    Buffer(Buffer),
    Image(Image),
    Program(Program),
}

impl From<DescriptorSet> for Retired {
    fn from(s: DescriptorSet) -> Retired {
        Retired::Set(s)
    }
}

impl From<Buffer> for Retired {
    fn from(b: Buffer) -> Retired {
        Retired::Buffer(b)
    }
}

impl From<Image> for Retired {
    fn from(i: Image) -> Retired {
        Retired::Image(i)
    }
}

impl From<Program> for Retired {
    fn from(p: Program) -> Retired {
        Retired::Program(p)
    }
}

/// Retired objects with the point each waits for.
#[derive(Default)]
pub(crate) struct DeletionQueue {
    pending: Vec<(UsePoint, Retired)>,
}

impl DeletionQueue {
    /// Keeps `object` until the GPU is past `last_use`.
    pub fn retire(&mut self, last_use: UsePoint, object: impl Into<Retired>) {
        self.pending.push((last_use, object.into()));
    }

    /// Destroys every object the GPU is past: descriptor sets first, then buffers and
    /// images. Returns how many were destroyed.
    pub fn collect(&mut self, gpu: &Gpu) -> usize {
        if self.pending.is_empty() {
            return 0;
        }
        let (done, pending): (Vec<_>, Vec<_>) = std::mem::take(&mut self.pending)
            .into_iter()
            .partition(|(point, _)| gpu.is_complete(*point));
        self.pending = pending;
        let count = done.len();
        let mut later = Vec::with_capacity(count);
        for (_, object) in done {
            match object {
                Retired::Set(set) => drop(set),
                other => later.push(other),
            }
        }
        for object in later {
            match object {
                Retired::Buffer(buffer) => drop(buffer),
                Retired::Image(image) => drop(image),
                Retired::Program(program) => drop(program),
                Retired::Set(set) => drop(set),
            }
        }
        count
    }

    /// Objects still waiting.
    pub fn len(&self) -> usize {
        self.pending.len()
    }
}
