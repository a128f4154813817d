//! The renderer's probe bake ([`Renderer::bake`]): the captures rendered by its forward pass
//! into one buffer per batch and reduced to their moments on the GPU
//! ([`crate::render::probe_reduce`]), the fits finished from the moments; `auto`'s search and
//! the cubemap model fit whole captures on the CPU ([`crate::probes::bake()`]).
#![forbid(unsafe_code)]

use std::sync::Arc;
use std::time::Instant;

use super::super::probe_reduce::{batch_probes, CaptureBuffer, ProbeReduction};
use super::Renderer;
use crate::frame::Frame;
use crate::lighting::fit::moments::fit_moments;
use crate::lighting::AmbientKind;
use crate::probes::bake::{cube_of_faces, Bounce, BounceOutput};
use crate::probes::{BakeError, BakeOutput};
use crate::render::{FrameOptions, RenderError, ShaderSelection, TargetFormat};
use crate::scene::{Ambient, Scene};
use crate::vk::VkError;

impl Renderer {
    /// Bakes `scene`'s probe volume when it has one to bake ([`Ambient::Bake`]; once: later
    /// calls and frames reuse it while a scene holds the same `Arc<ProbeBake>`): each probe's
    /// six faces rendered by this renderer's forward pass (specialized variant, RGBA32F,
    /// unclamped) and copied into one storage buffer, the environment put behind them and
    /// each capture reduced to its moments by a compute pass, all probes of a batch in one
    /// dispatch ([`crate::render::probe_reduce`]); only the moments are read back and the fits
    /// finished from them on the CPU ([`crate::lighting::fit::moments::fit_moments`]). The
    /// cubemap model (one probe) needs the whole capture: its faces are read back and fitted
    /// on the CPU ([`crate::probes::bake()`]). `None` when the scene has nothing to bake.
    pub fn bake(&mut self, scene: &Scene) -> Result<Option<Arc<BakeOutput>>, RenderError> {
        let Ambient::Bake(bake) = &scene.ambient else {
            return Ok(None);
        };
        if let Some(done) = self.volumes.baked(bake) {
            return Ok(Some(done.clone()));
        }
        let _t = crate::timings::phase("bake probes");
        let options = FrameOptions {
            selection: ShaderSelection::Specialized,
            format: TargetFormat::Rgba32F,
        };
        // The cubemap model and `auto`'s search fit whole captures on the CPU.
        let out = if bake.kind == AmbientKind::Cubemap || bake.search.is_some() {
            crate::probes::bake(scene, bake, |face| {
                self.render_with(face, &options)?;
                self.frame()
            })
        } else {
            let mut reduction = None;
            crate::probes::bake::bake_with(scene, bake, |b| {
                self.gpu_bounce(b, &options, &mut reduction)
            })
        }
        .map_err(|e| RenderError::Bake(Box::new(e)))?;
        let out = Arc::new(out);
        self.volumes.keep_bake(bake, out.clone());
        Ok(Some(out))
    }

    /// Whether [`Renderer::bake`] also reads its captures back ([`BakeOutput::captures`]),
    /// e.g. to check the GPU reduction against the CPU's; off by default (the bake reads back
    /// only the moments).
    pub fn keep_bake_captures(&mut self, keep: bool) {
        self.keep_captures = keep;
    }

    /// One bounce of the GPU bake ([`Renderer::bake`]): the faces rendered into the batch's
    /// capture buffer, reduced on the GPU, fitted from the moments.
    fn gpu_bounce(
        &mut self,
        b: &Bounce<'_>,
        options: &FrameOptions,
        reduction: &mut Option<ProbeReduction>,
    ) -> Result<BounceOutput, BakeError<RenderError>> {
        let start = Instant::now();
        let n = b.positions.len();
        let failed = |probe: usize| {
            move |e: VkError| BakeError::Capture {
                probe,
                bounce: b.number,
                source: RenderError::Vk(e),
            }
        };
        if reduction.is_none() {
            *reduction = Some(
                ProbeReduction::new(
                    &self.gpu,
                    b.resolution,
                    n,
                    b.environment,
                    b.scene.background,
                )
                .map_err(failed(0))?,
            );
        }
        let reduction = reduction.as_ref().expect("made above");
        let per_batch = batch_probes(b.resolution, n);
        let batch = CaptureBuffer::new(&self.gpu, b.resolution, per_batch, self.keep_captures)
            .map_err(failed(0))?;
        let mut captures = Vec::new();
        for first in (0..n).step_by(per_batch) {
            let count = per_batch.min(n - first);
            for k in 0..count {
                for face in 0..6 {
                    let offset = batch.offset(k, face);
                    self.render_into(
                        &b.face_scene(first + k, face),
                        options,
                        &batch.buffer,
                        offset,
                    )
                    .map_err(|source| BakeError::Capture {
                        probe: first + k,
                        bounce: b.number,
                        source,
                    })?;
                }
            }
            reduction
                .reduce(&self.gpu, &batch, first, count)
                .map_err(failed(first))?;
            if self.keep_captures {
                for k in 0..count {
                    let frames = batch.faces(k).map(|pixels| Frame {
                        width: b.resolution,
                        height: b.resolution,
                        pixels,
                    });
                    captures.push(Arc::new(cube_of_faces(&frames, b)));
                }
            }
        }
        let moments = reduction.moments();
        let capture_ms = start.elapsed().as_secs_f64() * 1e3;
        let start = Instant::now();
        let probes = moments
            .iter()
            .enumerate()
            .map(|(probe, m)| {
                fit_moments(b.kind, m).map_err(|source| BakeError::Fit { probe, source })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(BounceOutput {
            probes,
            captures,
            moments,
            capture_ms,
            fit_ms: start.elapsed().as_secs_f64() * 1e3,
        })
    }
}
