//! The CPU reference renderer: the oracle that every GPU frame is checked against.
//!
//! It reproduces the GPU pipeline's *semantics* with independent code (no shader code, no
//! `ash`), one stage per file: the vertex stage (`vertex.rs`), homogeneous clipping
//! (`clip.rs`), Vulkan rasterization with a snapped sub-pixel grid, exact edge functions and
//! the top-left rule (`raster.rs`), and the lecture's shading equation in `f64` (`shade.rs`);
//! each file's header states the rules it implements.
//!
//! Pipeline state it mirrors: one sample per pixel at the pixel centre, back faces culled on
//! one-sided objects and shaded with the normal turned toward the viewer on two-sided ones
//! (conventions.md "Faces"), depth test LESS against 1.0, objects drawn in scene order and triangles in
//! index order, depth clipped to [0, 1]. The output is the unclamped linear radiance with
//! alpha 1 where something was drawn and `(background, 0)` elsewhere.
//!
//! Work is split into horizontal bands of rows, one per thread; each band sees every
//! triangle in the same order, so the result does not depend on the thread count.
#![forbid(unsafe_code)]

mod clip;
mod raster;
mod shade;
mod vertex;

use glam::{DVec3, Vec4};

use crate::frame::Frame;
use crate::lighting::irradiance::irradiance_cubemap;
use crate::lighting::AmbientModel;
use crate::scene::{Ambient, Object, Scene};
use raster::{Band, Fragment, Viewport, NO_OBJECT};
pub use shade::radiance;
use shade::{Shading, ShadingAmbient};
pub(crate) use vertex::normal_matrix;
use vertex::VertexOut;

/// `object_id` of pixels that no object covers.
pub const BACKGROUND: u32 = u32::MAX;

/// The most sub-pixel bits accepted (Vulkan implementations report 4 to 8).
pub const MAX_SUBPIXEL_BITS: u32 = 16;

/// Largest fixed-point coordinate magnitude; keeps every edge-function product inside `i64`.
const MAX_FIXED: f64 = (1u64 << 29) as f64;

/// How the reference renders.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReferenceOptions {
    /// Bits of sub-pixel precision of the snapped vertex coordinates (Vulkan's
    /// `subPixelPrecisionBits`; lavapipe reports 8).
    pub subpixel_bits: u32,
    /// Worker threads; 0 = all available cores.
    pub threads: usize,
}

impl Default for ReferenceOptions {
    fn default() -> Self {
        ReferenceOptions {
            subpixel_bits: 8,
            threads: 0,
        }
    }
}

/// A reference image with the per-pixel data tests need to judge a GPU image.
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceFrame {
    /// Unclamped linear radiance, alpha = coverage.
    pub frame: Frame,
    /// Index into `scene.objects` of the object seen in each pixel, or [`BACKGROUND`].
    pub object_id: Vec<u32>,
    /// Pixels whose 3×3 neighbourhood (clipped to the image) holds more than one object id
    /// (the background counts as an id): the silhouettes and object boundaries, where
    /// coverage may legitimately differ between GPU and CPU.
    pub edge_mask: Vec<bool>,
}

/// Why the reference cannot render a scene.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReferenceError {
    #[error("cannot filter an irradiance cubemap from an environment without samples")]
    EmptyEnvironment,
    #[error("probe bake: {0}")]
    Bake(String),
    #[error("framebuffer size {width}x{height} is empty")]
    EmptyFramebuffer { width: u32, height: u32 },
    #[error("framebuffer size {width}x{height} is too large for {subpixel_bits} sub-pixel bits (fixed-point coordinates would overflow)")]
    FramebufferTooLarge {
        width: u32,
        height: u32,
        subpixel_bits: u32,
    },
    #[error("subpixel_bits = {requested} is out of range (at most {MAX_SUBPIXEL_BITS})")]
    SubpixelBits { requested: u32 },
    #[error("object {index} ({name:?}): invalid mesh: {reason}")]
    InvalidMesh {
        index: usize,
        name: String,
        reason: String,
    },
}

/// Renders `scene` on the CPU.
pub fn render(scene: &Scene, options: &ReferenceOptions) -> Result<ReferenceFrame, ReferenceError> {
    let ambient = ambient_model(scene, options)?;
    let ambient = match &ambient {
        RefAmbient::Model(m) => ShadingAmbient::Model(m),
        RefAmbient::Volume(v) => ShadingAmbient::Volume(v),
    };
    let raster = rasterize_scene(scene, options)?;
    let shading = Shading {
        camera: &scene.camera,
        lights: &scene.lights,
        ambient,
    };
    let pixels = shade_parallel(
        scene,
        &shading,
        &raster.vertices,
        &raster.fragments,
        raster.threads,
    );
    let object_id: Vec<u32> = raster.fragments.iter().map(|f| f.object).collect();
    let edge_mask = edge_mask(&object_id, raster.vp.width, raster.vp.height);
    Ok(ReferenceFrame {
        frame: Frame {
            width: raster.vp.width,
            height: raster.vp.height,
            pixels,
        },
        object_id,
        edge_mask,
    })
}

/// The surface point a pixel sees: what the shading stage starts from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// Index into `scene.objects`.
    pub object: u32,
    /// Index of the triangle in the object's index buffer (`indices[3t..3t+3]`).
    pub triangle: u32,
    /// World position (the vertices' world positions interpolated), metres.
    pub position: DVec3,
    /// Unit world normal: the interpolated vertex normals, renormalized, turned toward the
    /// viewer on the back face of a two-sided object (the normal the pixel is shaded with).
    pub normal: DVec3,
}

/// What each pixel of `scene`'s frame sees (row-major, `None` for background pixels): the
/// reference's own raster, without shading (no ambient is evaluated, no volume baked).
pub fn surfaces(
    scene: &Scene,
    options: &ReferenceOptions,
) -> Result<Vec<Option<SurfacePoint>>, ReferenceError> {
    let raster = rasterize_scene(scene, options)?;
    Ok(raster
        .fragments
        .iter()
        .map(|f| {
            (f.object != NO_OBJECT).then(|| {
                let (position, normal) = interpolate(scene, &raster.vertices, f);
                SurfacePoint {
                    object: f.object,
                    triangle: f.triangle,
                    position,
                    normal: normal.normalize(),
                }
            })
        })
        .collect())
}

/// The reference pixel of surface point `s` with the ambient radiance `l_a` in place of the
/// scene's `l_A(x, n)`: the shading equation seen from `scene`'s camera, saturated at the
/// largest `f32` like every reference pixel, alpha 1.
pub fn shade_surface(scene: &Scene, s: &SurfacePoint, l_a: DVec3) -> Vec4 {
    let material = &scene.objects[s.object as usize].material;
    let eye = shade::to_eye(&scene.camera, s.position);
    let v = radiance(&scene.lights, material, s.position, s.normal, eye, l_a);
    v.min(DVec3::splat(f32::MAX as f64)).as_vec3().extend(1.0)
}

/// The rasterized frame: every object's vertices and each pixel's winning fragment.
struct Raster {
    vp: Viewport,
    vertices: Vec<Vec<VertexOut>>,
    fragments: Vec<Fragment>,
    threads: usize,
}

/// Validates the framebuffer and the meshes and rasterizes every object in scene order.
fn rasterize_scene(scene: &Scene, options: &ReferenceOptions) -> Result<Raster, ReferenceError> {
    let vp = viewport(scene, options)?;
    let guard = guard_band(&vp)?;
    for (index, object) in scene.objects.iter().enumerate() {
        validate_mesh(index, object)?;
    }
    let threads = thread_count(options, vp.height);
    let view_proj = scene
        .camera
        .view_projection(scene.width as f32 / scene.height as f32);
    let mut fragments = vec![Fragment::CLEAR; vp.width as usize * vp.height as usize];
    let mut vertices = Vec::with_capacity(scene.objects.len());
    for (index, object) in scene.objects.iter().enumerate() {
        let verts = vertex::transform_vertices(&object.mesh, &object.transform, &view_proj);
        let tris = raster::setup_object(
            &vp,
            guard,
            index as u32,
            &object.mesh.indices,
            &verts,
            !object.two_sided,
        );
        rasterize_parallel(&vp, &tris, &mut fragments, threads);
        vertices.push(verts);
    }
    Ok(Raster {
        vp,
        vertices,
        fragments,
        threads,
    })
}

/// The checked framebuffer geometry.
fn viewport(scene: &Scene, options: &ReferenceOptions) -> Result<Viewport, ReferenceError> {
    if scene.width == 0 || scene.height == 0 {
        return Err(ReferenceError::EmptyFramebuffer {
            width: scene.width,
            height: scene.height,
        });
    }
    if options.subpixel_bits > MAX_SUBPIXEL_BITS {
        return Err(ReferenceError::SubpixelBits {
            requested: options.subpixel_bits,
        });
    }
    Ok(Viewport {
        width: scene.width,
        height: scene.height,
        subpixel_bits: options.subpixel_bits,
    })
}

/// The guard-band half-extent in NDC units: the largest that keeps snapped coordinates below
/// [`MAX_FIXED`] (`|x_f| ≤ (guard + 1)/2 · size` px, `2^(bits+1)` units per px). At least 2,
/// so the guard band always lies well outside the viewport.
fn guard_band(vp: &Viewport) -> Result<f64, ReferenceError> {
    let size = vp.width.max(vp.height) as f64;
    let units_per_px = (1u64 << (vp.subpixel_bits + 1)) as f64;
    let guard = MAX_FIXED / (size * units_per_px) * 2.0 - 2.0;
    if guard < 2.0 {
        return Err(ReferenceError::FramebufferTooLarge {
            width: vp.width,
            height: vp.height,
            subpixel_bits: vp.subpixel_bits,
        });
    }
    Ok(guard)
}

/// Checks what the rasterizer indexes: matching normals, whole triangles, indices in range.
fn validate_mesh(index: usize, object: &Object) -> Result<(), ReferenceError> {
    let mesh = &object.mesh;
    let fail = |reason: String| ReferenceError::InvalidMesh {
        index,
        name: object.name.clone(),
        reason,
    };
    if mesh.normals.len() != mesh.positions.len() {
        return Err(fail(format!(
            "{} normals for {} positions",
            mesh.normals.len(),
            mesh.positions.len()
        )));
    }
    if mesh.indices.len() % 3 != 0 {
        return Err(fail(format!(
            "{} indices is not a whole number of triangles",
            mesh.indices.len()
        )));
    }
    if let Some(&bad) = mesh
        .indices
        .iter()
        .find(|&&i| i as usize >= mesh.positions.len())
    {
        return Err(fail(format!(
            "index {bad} out of range ({} vertices)",
            mesh.positions.len()
        )));
    }
    Ok(())
}

/// Threads to use: the option, or the available cores, never more than there are rows.
fn thread_count(options: &ReferenceOptions, rows: u32) -> usize {
    let wanted = match options.threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    };
    wanted.clamp(1, rows as usize)
}

/// Rows per band for `threads` bands over `height` rows.
fn band_rows(height: u32, threads: usize) -> usize {
    (height as usize).div_ceil(threads)
}

/// Rasterizes one object's triangles, each band of rows on its own thread.
fn rasterize_parallel(
    vp: &Viewport,
    tris: &[raster::ScreenTriangle],
    fragments: &mut [Fragment],
    threads: usize,
) {
    let rows = band_rows(vp.height, threads);
    let chunk = rows * vp.width as usize;
    let run = |(i, fragments): (usize, &mut [Fragment])| {
        let mut band = Band {
            first_row: (i * rows) as u32,
            fragments,
        };
        for t in tris {
            raster::rasterize(vp, t, &mut band);
        }
    };
    if threads == 1 || tris.len() < 64 {
        fragments.chunks_mut(chunk).enumerate().for_each(run);
        return;
    }
    std::thread::scope(|s| {
        for item in fragments.chunks_mut(chunk).enumerate() {
            s.spawn(move || run(item));
        }
    });
}

/// Shades every pixel, each band of rows on its own thread.
fn shade_parallel(
    scene: &Scene,
    shading: &Shading<'_>,
    vertices: &[Vec<VertexOut>],
    fragments: &[Fragment],
    threads: usize,
) -> Vec<Vec4> {
    let mut pixels = vec![Vec4::ZERO; fragments.len()];
    let chunk = band_rows(scene.height, threads) * scene.width as usize;
    let run = |(out, frags): (&mut [Vec4], &[Fragment])| {
        for (p, f) in out.iter_mut().zip(frags) {
            *p = shade_pixel(scene, shading, vertices, f);
        }
    };
    if threads == 1 {
        run((&mut pixels, fragments));
        return pixels;
    }
    std::thread::scope(|s| {
        for item in pixels.chunks_mut(chunk).zip(fragments.chunks(chunk)) {
            s.spawn(move || run(item));
        }
    });
    pixels
}

/// The colour of one pixel from its winning fragment.
fn shade_pixel(
    scene: &Scene,
    shading: &Shading<'_>,
    vertices: &[Vec<VertexOut>],
    f: &Fragment,
) -> Vec4 {
    if f.object == NO_OBJECT {
        return scene.background.extend(0.0);
    }
    let object = &scene.objects[f.object as usize];
    let (x, n) = interpolate(scene, vertices, f);
    // Radiance past the largest f32 saturates there instead of becoming Inf in the frame
    // (README, stress suite: the frame is RGBA32F).
    let v = shading.shade(&object.material, x, n);
    v.min(DVec3::splat(f32::MAX as f64)).as_vec3().extend(1.0)
}

/// The world position and the (unnormalized) normal of fragment `f`, the normal turned
/// toward the viewer on a back face.
fn interpolate(scene: &Scene, vertices: &[Vec<VertexOut>], f: &Fragment) -> (DVec3, DVec3) {
    let object = &scene.objects[f.object as usize];
    let verts = &vertices[f.object as usize];
    let base = 3 * f.triangle as usize;
    let corner = |k: usize| verts[object.mesh.indices[base + k] as usize];
    let b = [1.0 - f.bary[0] - f.bary[1], f.bary[0], f.bary[1]];
    let (mut x, mut n) = (DVec3::ZERO, DVec3::ZERO);
    for (k, &bk) in b.iter().enumerate() {
        x += corner(k).world * bk;
        n += corner(k).normal * bk;
    }
    if !f.front {
        n = -n;
    }
    (x, n)
}

/// Pixels whose 3×3 neighbourhood (clipped to the image) holds more than one object id.
pub fn edge_mask(object_id: &[u32], width: u32, height: u32) -> Vec<bool> {
    let (w, h) = (width as usize, height as usize);
    let mut mask = vec![false; object_id.len()];
    for y in 0..h {
        for x in 0..w {
            let id = object_id[y * w + x];
            let rows = y.saturating_sub(1)..(y + 2).min(h);
            mask[y * w + x] = rows.into_iter().any(|yy| {
                let cols = x.saturating_sub(1)..(x + 2).min(w);
                object_id[yy * w + cols.start..yy * w + cols.end]
                    .iter()
                    .any(|&o| o != id)
            });
        }
    }
    mask
}

/// The ambient term of a frame: a model, or a probe volume.
enum RefAmbient<'s> {
    Model(std::borrow::Cow<'s, AmbientModel>),
    Volume(std::sync::Arc<crate::lighting::ProbeVolume>),
}

/// Bakes `scene`'s probe volume when it has one to bake ([`Ambient::Bake`]) with the
/// reference's own raster and shading as the capture ([`crate::probes::bake()`]: the same
/// cameras and the same CPU fits as the GPU bake); `None` when there is nothing to bake.
pub fn bake(
    scene: &Scene,
    options: &ReferenceOptions,
) -> Result<Option<crate::probes::BakeOutput>, ReferenceError> {
    let Ambient::Bake(b) = &scene.ambient else {
        return Ok(None);
    };
    crate::probes::bake(scene, b, |face| render(face, options).map(|r| r.frame))
        .map(Some)
        .map_err(|e| ReferenceError::Bake(e.to_string()))
}

/// The ambient term of a scene. An irradiance cubemap still to be filtered is filtered here
/// by the CPU implementation of the filter ([`irradiance_cubemap`], f64), independently of
/// the GPU's compute shader; a probe volume still to bake is baked ([`bake`]).
fn ambient_model<'s>(
    scene: &'s Scene,
    options: &ReferenceOptions,
) -> Result<RefAmbient<'s>, ReferenceError> {
    use std::borrow::Cow;
    let model = |m| Ok(RefAmbient::Model(m));
    match &scene.ambient {
        Ambient::Model(m) => model(Cow::Borrowed(m)),
        Ambient::Volume(v) => Ok(RefAmbient::Volume(v.clone())),
        Ambient::Bake(_) => {
            let out = bake(scene, options)?.expect("the scene has a bake");
            Ok(RefAmbient::Volume(std::sync::Arc::new(out.baked.volume)))
        }
        Ambient::FilteredCubemap {
            environment,
            resolution,
        } => {
            if environment.is_empty() {
                return Err(ReferenceError::EmptyEnvironment);
            }
            let map = irradiance_cubemap(environment, *resolution);
            model(Cow::Owned(AmbientModel::Cubemap(std::sync::Arc::new(map))))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edge_mask_marks_both_sides_of_a_boundary() {
        // 4x1: [0 0 | 1 1]
        let ids = [0, 0, 1, 1];
        assert_eq!(edge_mask(&ids, 4, 1), vec![false, true, true, false]);
        let single = [BACKGROUND; 9];
        assert!(edge_mask(&single, 3, 3).iter().all(|&m| !m));
    }

    #[test]
    fn guard_band_is_large_at_full_hd_and_refuses_absurd_sizes() {
        let vp = Viewport {
            width: 1920,
            height: 1080,
            subpixel_bits: 8,
        };
        assert!(guard_band(&vp).unwrap() > 1000.0);
        let huge = Viewport {
            width: 1 << 20,
            ..vp
        };
        assert!(guard_band(&huge).is_err());
    }
}
