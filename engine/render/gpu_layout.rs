//! The GPU-visible data layouts, defined once here and mirrored in
//! `shaders/include/layout.glsl`: the per-draw push constants and the per-frame uniform block
//! (std140). Offsets are checked at compile time here and against the layouts reflected from
//! the SPIR-V in `tests/gpu_layout.rs`.
//!
//! The ambient model is selected by `FrameUniforms::ambient_model` (an [`AmbientKind`] id) and
//! its parameters travel in `FrameUniforms::ambient`; the irradiance cubemap is the sampled
//! image at set 0, binding 1.
#![forbid(unsafe_code)]

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};

use crate::lighting::{AmbientKind, AmbientModel};
use crate::scene::{Camera, Light, Material, Projection, MAX_LIGHTS};

/// `Light::kind` values (`LIGHT_*` in layout.glsl): directional light.
pub const LIGHT_DIRECTIONAL: u32 = 0;
/// Point light.
pub const LIGHT_POINT: u32 = 1;
/// Spot light.
pub const LIGHT_SPOT: u32 = 2;

/// `FrameUniforms::projection_kind` values (`PROJECTION_*` in layout.glsl): perspective.
pub const PROJECTION_PERSPECTIVE: u32 = 0;
/// Orthographic camera.
pub const PROJECTION_ORTHOGRAPHIC: u32 = 1;

/// Per-draw push constants (128 bytes: lavapipe's and the spec's guaranteed minimum).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct DrawPush {
    /// Model → world, column-major.
    pub model: [[f32; 4]; 4],
    /// `cofactor(M) · sign(det M)` of the model's 3×3 part, column-major, columns padded to
    /// 16 bytes (`mat3` in the push-constant layout): transforms normals.
    pub normal_matrix: [[f32; 4]; 3],
    /// Index of the object among the frame's draws (its material is the `object`-th window
    /// of the material buffer, bound per draw).
    pub object: u32,
    /// std430 padding.
    pub _pad: [u32; 3],
}

/// One object's material: the uniform block `ObjectMaterial` (set 0, binding 3, std140,
/// 64 bytes), a window of the material buffer bound per draw with a dynamic offset.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuMaterial {
    /// `m_D` in xyz, `γ` in w.
    pub diffuse_shininess: [f32; 4],
    /// `m_S` in xyz.
    pub specular: [f32; 4],
    /// `m_E` in xyz.
    pub emission: [f32; 4],
    /// `m_A` (already defaulted to `m_D`) in xyz.
    pub ambient: [f32; 4],
}

/// One light in the uniform block (std140, 64 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuLight {
    /// Point/spot position (world).
    pub position: [f32; 3],
    /// `LIGHT_*`.
    pub kind: u32,
    /// Light colour `l`.
    pub color: [f32; 3],
    /// Reference distance `g`.
    pub distance: f32,
    /// Directional: unit vector toward the light; spot: unit axis into the scene.
    pub direction: [f32; 3],
    /// Decay exponent `β`.
    pub decay: f32,
    /// Spot: cosine of the inner cone angle `c_in`.
    pub cos_inner: f32,
    /// Spot: cosine of the outer cone angle `c_out`.
    pub cos_outer: f32,
    /// std140 padding.
    pub _pad: [f32; 2],
}

/// Per-frame uniform block (set 0, binding 0, std140).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct FrameUniforms {
    /// World → Vulkan clip, column-major.
    pub view_proj: [[f32; 4]; 4],
    /// Camera position (world).
    pub camera_position: [f32; 3],
    /// `PROJECTION_*`.
    pub projection_kind: u32,
    /// Unit view direction (used for `ω_r` with an orthographic camera).
    pub camera_forward: [f32; 3],
    /// Lights used of `lights`.
    pub light_count: u32,
    /// [`AmbientKind`] id.
    pub ambient_model: u32,
    /// std140 padding.
    pub _pad0: [u32; 3],
    /// Ambient parameters, `.xyz` of each entry: constant `[0] = l_A`; hemispheric
    /// `[0] = l_U, [1] = l_D, [2] = d`; SH `[0..4]` / `[0..9]` in the lecture's order;
    /// six-direction `[0..6] = +x, −x, +y, −y, +z, −z`.
    pub ambient: [[f32; 4]; 9],
    /// The lights, `light_count` of them used.
    pub lights: [GpuLight; MAX_LIGHTS],
}

const _: () = {
    use std::mem::{offset_of, size_of};
    assert!(size_of::<DrawPush>() == 128);
    assert!(DRAW_SPEC_SWITCH as usize == AMBIENT_SPEC_CONSTANTS);
    assert!(
        MATERIAL_SPEC_FIRST as usize + size_of::<GpuMaterial>() / 4 == LIGHT_SPEC_FIRST as usize
    );
    assert!(
        LIGHT_SPEC_FIRST as usize + SPEC_LIGHTS * size_of::<GpuLight>() / 4
            == FORWARD_SPEC_CONSTANTS
    );
    assert!(offset_of!(DrawPush, normal_matrix) == 64);
    assert!(offset_of!(DrawPush, object) == 112);
    assert!(size_of::<GpuMaterial>() == 64);
    assert!(offset_of!(GpuMaterial, specular) == 16);
    assert!(offset_of!(GpuMaterial, ambient) == 48);
    assert!(size_of::<GpuLight>() == 64);
    assert!(offset_of!(GpuLight, color) == 16);
    assert!(offset_of!(GpuLight, direction) == 32);
    assert!(offset_of!(GpuLight, cos_inner) == 48);
    assert!(offset_of!(FrameUniforms, camera_position) == 64);
    assert!(offset_of!(FrameUniforms, projection_kind) == 76);
    assert!(offset_of!(FrameUniforms, camera_forward) == 80);
    assert!(offset_of!(FrameUniforms, light_count) == 92);
    assert!(offset_of!(FrameUniforms, ambient_model) == 96);
    assert!(offset_of!(FrameUniforms, ambient) == 112);
    assert!(offset_of!(FrameUniforms, lights) == 256);
    assert!(size_of::<FrameUniforms>() == 256 + 64 * MAX_LIGHTS);
};

fn v4(v: Vec3, w: f32) -> [f32; 4] {
    [v.x, v.y, v.z, w]
}

impl DrawPush {
    /// Packs one object's transform and its index among the frame's draws.
    pub fn new(model: Mat4, object: u32) -> DrawPush {
        let m = glam::Mat3::from_mat4(model);
        let cofactor = [
            m.y_axis.cross(m.z_axis),
            m.z_axis.cross(m.x_axis),
            m.x_axis.cross(m.y_axis),
        ];
        // det M = x · (y × z); its sign keeps normals outward under mirroring, and as GLSL's
        // sign(0) = 0 a singular matrix gives zero normals, like the CPU reference.
        let det = m.x_axis.dot(cofactor[0]);
        let sign = if det > 0.0 {
            1.0
        } else if det < 0.0 {
            -1.0
        } else {
            0.0
        };
        DrawPush {
            model: model.to_cols_array_2d(),
            normal_matrix: cofactor.map(|c| v4(c * sign, 0.0)),
            object,
            _pad: [0; 3],
        }
    }
}

impl GpuMaterial {
    /// Packs one material.
    pub fn new(material: &Material) -> GpuMaterial {
        GpuMaterial {
            diffuse_shininess: v4(material.diffuse, material.shininess),
            specular: v4(material.specular, 0.0),
            emission: v4(material.emission, 0.0),
            ambient: v4(material.ambient_color(), 0.0),
        }
    }
}

impl GpuLight {
    /// Packs one light of the course's models.
    pub fn new(light: &Light) -> GpuLight {
        let mut g = GpuLight::zeroed();
        match *light {
            Light::Directional { color, direction } => {
                g.kind = LIGHT_DIRECTIONAL;
                g.color = color.to_array();
                g.direction = direction.to_array();
            }
            Light::Point {
                color,
                position,
                distance,
                decay,
            } => {
                g.kind = LIGHT_POINT;
                g.color = color.to_array();
                g.position = position.to_array();
                g.distance = distance;
                g.decay = decay;
            }
            Light::Spot {
                color,
                position,
                direction,
                distance,
                decay,
                cos_inner,
                cos_outer,
            } => {
                g.kind = LIGHT_SPOT;
                g.color = color.to_array();
                g.position = position.to_array();
                g.direction = direction.to_array();
                g.distance = distance;
                g.decay = decay;
                g.cos_inner = cos_inner;
                g.cos_outer = cos_outer;
            }
        }
        g
    }
}

/// An ambient model as the uniform block carries it: its id and its nine parameter slots.
pub type PackedAmbient = (AmbientKind, [[f32; 4]; 9]);

/// Packs an ambient model's parameters into the uniform block's `ambient` array.
/// The cubemap model carries no parameters here (its map is a bound image).
pub fn pack_ambient(model: &AmbientModel) -> PackedAmbient {
    let mut a = [[0.0; 4]; 9];
    let mut put = |values: &[Vec3]| {
        for (slot, v) in a.iter_mut().zip(values) {
            *slot = v4(*v, 0.0);
        }
    };
    match model {
        AmbientModel::None | AmbientModel::Cubemap(_) => {}
        AmbientModel::Constant { color } => put(&[*color]),
        AmbientModel::Hemispheric {
            sky,
            ground,
            direction,
        } => put(&[*sky, *ground, *direction]),
        AmbientModel::Sh4(c) => put(c),
        AmbientModel::Sh9(c) => put(c),
        AmbientModel::SixDirection(c) => put(c),
    }
    (model.kind(), a)
}

/// Specialization constants of the ambient slots (`shaders/include/ambient_spec.glsl`): the
/// `.xyz` of each of the nine slots, `SpecId` 3·slot + channel.
pub const AMBIENT_SPEC_CONSTANTS: usize = 27;
/// `SpecId` of the switch of the material and lights (`shaders/include/draw_spec.glsl`):
/// 1.0, they are the constants from [`MATERIAL_SPEC_FIRST`] and [`LIGHT_SPEC_FIRST`]; 0.0,
/// the material window and the uniform block.
pub const DRAW_SPEC_SWITCH: u32 = 27;
/// `SpecId` of the first of a [`GpuMaterial`]'s 16 floats, in memory order.
pub const MATERIAL_SPEC_FIRST: u32 = 28;
/// `SpecId` of word 0 of the first light's [`GpuLight`]; light `l`'s word `i` is at
/// `LIGHT_SPEC_FIRST + 16·l + i` (its kind and padding are not constants of the shader).
pub const LIGHT_SPEC_FIRST: u32 = 44;
/// Lights compiled in at most: those of the specialized light sets (`LIGHT_SET`).
pub const SPEC_LIGHTS: usize = 2;
/// Specialization constants of the forward variants: the ambient slots, the switch, the
/// material and the lights.
pub const FORWARD_SPEC_CONSTANTS: usize = 76;

/// The ambient slots as the specialized forward variants take them: the bits of
/// `slots[k / 3][k % 3]` at `SpecId` k (the `.w` of each slot is never read).
pub fn ambient_spec_constants(slots: &[[f32; 4]; 9]) -> [u32; AMBIENT_SPEC_CONSTANTS] {
    std::array::from_fn(|k| slots[k / 3][k % 3].to_bits())
}

/// Every forward specialization constant, by `SpecId`: the ambient slots, then the switch,
/// the material and the first [`SPEC_LIGHTS`] of `lights` (`Some`: compiled in) or 0.0 and
/// zeros (`None`: read from the material window and the uniform block).
pub fn forward_spec_constants(
    slots: &[[f32; 4]; 9],
    baked: Option<(&GpuMaterial, &[GpuLight])>,
) -> [u32; FORWARD_SPEC_CONSTANTS] {
    let mut c = [0; FORWARD_SPEC_CONSTANTS];
    c[..AMBIENT_SPEC_CONSTANTS].copy_from_slice(&ambient_spec_constants(slots));
    if let Some((material, lights)) = baked {
        c[DRAW_SPEC_SWITCH as usize] = 1.0f32.to_bits();
        let words: &[u32] = bytemuck::cast_slice(std::slice::from_ref(material));
        let m = MATERIAL_SPEC_FIRST as usize;
        c[m..m + words.len()].copy_from_slice(words);
        let words: &[u32] = bytemuck::cast_slice(&lights[..lights.len().min(SPEC_LIGHTS)]);
        let l = LIGHT_SPEC_FIRST as usize;
        c[l..l + words.len()].copy_from_slice(words);
    }
    c
}

impl FrameUniforms {
    /// Packs the camera, lights and ambient model of a frame of size `width × height`.
    /// Lights are packed grouped by kind: directional, point, then spot.
    ///
    /// # Panics
    /// If there are more than [`MAX_LIGHTS`] lights (scene loading rejects that earlier).
    pub fn new(
        camera: &Camera,
        width: u32,
        height: u32,
        lights: &[Light],
        ambient: &AmbientModel,
    ) -> FrameUniforms {
        Self::with_packed_ambient(camera, width, height, lights, pack_ambient(ambient))
    }

    /// As [`FrameUniforms::new`] with the ambient model already packed (e.g. a cubemap model
    /// whose map exists only on the GPU).
    pub fn with_packed_ambient(
        camera: &Camera,
        width: u32,
        height: u32,
        lights: &[Light],
        ambient: PackedAmbient,
    ) -> FrameUniforms {
        assert!(lights.len() <= MAX_LIGHTS, "too many lights");
        let mut u = FrameUniforms::zeroed();
        u.view_proj = camera
            .view_projection(width as f32 / height as f32)
            .to_cols_array_2d();
        u.camera_position = camera.position.to_array();
        u.projection_kind = match camera.projection {
            Projection::Perspective { .. } => PROJECTION_PERSPECTIVE,
            Projection::Orthographic { .. } => PROJECTION_ORTHOGRAPHIC,
        };
        u.camera_forward = camera.forward().to_array();
        u.light_count = lights.len() as u32;
        // Packed by kind (directional, point, spot; scene order within a kind): the
        // specialized shaders loop over each kind with a constant count (`LIGHT_SET`).
        let mut packed: Vec<GpuLight> = lights.iter().map(GpuLight::new).collect();
        packed.sort_by_key(|g| g.kind);
        for (slot, g) in u.lights.iter_mut().zip(packed) {
            *slot = g;
        }
        let (kind, params) = ambient;
        u.ambient_model = kind as u32;
        u.ambient = params;
        u
    }
}

/// The probe volume's uniform block (set 0, binding 4, std140; `ProbeVolume` in
/// `shaders/include/volume.glsl`): how a world point becomes a coordinate in the volume's
/// 3D texture (binding 5, [`pack_volume`]), which the sampler (binding 6, linear,
/// clamp-to-edge) filters trilinearly.
///
/// The texture holds each probe's [`crate::lighting::volume::linear_slots`] packed without
/// gaps, RGB after RGB, into [`texels_per_probe`] RGBA32F texels (slot `s`'s channel `c` is
/// float `3s + c`, texel `⌊(3s + c)/4⌋`, component `(3s + c) mod 4`; the tail is 0): probe
/// `(i, j, k)` at texel `(i, j, k)` of each texel's block, block `t` `t·N_a` texels further
/// along the stacking axis `a` (the axis with the fewest probes, so the texture stays
/// within the device's 3D size limit longest). Packing saves fetches (SH9 7 instead of 9,
/// six-direction 5 instead of 6, SH4 3 instead of 4), and a filtered fetch is what a volume
/// frame pays for on llvmpipe. In texel units of one slot's
/// block the probe centres sit at `i + ½` (the texel-centre rule), so the shader clamps the
/// coordinate to `[½, N − ½]` per axis, which is the clamp to the box of the outermost probe
/// centres (conventions.md), and the filter never reaches a neighbouring slot's block.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuVolumeHeader {
    /// xyz: the volume box's low corner `min` (world); w: slots per probe.
    pub box_min: [f32; 4],
    /// xyz: `counts / (max − min)`, world metres to texels of one slot's block; w: 0.
    pub scale: [f32; 4],
    /// xyz: `counts − ½`, the upper clamp of the texel coordinate (the lower is ½); w: 0.
    pub upper: [f32; 4],
    /// xyz: `1 / extent`, texels to normalized texture coordinates; w: 0.
    pub inv_extent: [f32; 4],
    /// xyz: the normalized coordinate step from one texel's block to the next
    /// (`N_a / extent_a` on the stacking axis, 0 on the others); w: 0.
    pub slot_step: [f32; 4],
}

const _: () = {
    assert!(std::mem::offset_of!(GpuVolumeHeader, box_min) == 0);
    assert!(std::mem::offset_of!(GpuVolumeHeader, scale) == 16);
    assert!(std::mem::offset_of!(GpuVolumeHeader, upper) == 32);
    assert!(std::mem::offset_of!(GpuVolumeHeader, inv_extent) == 48);
    assert!(std::mem::offset_of!(GpuVolumeHeader, slot_step) == 64);
    assert!(std::mem::size_of::<GpuVolumeHeader>() == 80);
};

/// A probe volume packed for the GPU ([`pack_volume`]).
#[derive(Clone, Debug, PartialEq)]
pub struct PackedVolume {
    /// The uniform block.
    pub header: GpuVolumeHeader,
    /// The 3D texture's size in texels, `(Nx, Ny, Nz)` with the stacking axis times
    /// [`texels_per_probe`].
    pub extent: [u32; 3],
    /// The stacking axis (0, 1, 2 for x, y, z).
    pub axis: usize,
    /// The texels, x fastest, then y, then z (the layout `vkCmdCopyBufferToImage` reads
    /// with a tight row pitch).
    pub texels: Vec<[f32; 4]>,
}

/// RGBA texels per probe for `slots` RGB slots: `⌈3·slots / 4⌉` (constant 1, hemispheric
/// and SH4 3, six-direction 5, SH9 7).
pub fn texels_per_probe(slots: usize) -> usize {
    (3 * slots).div_ceil(4)
}

/// The stacking axis of a volume with `counts` probes per axis: the one with the fewest
/// probes (z, then y, then x on ties).
pub fn stacking_axis(counts: [u32; 3]) -> usize {
    [2, 1, 0]
        .into_iter()
        .min_by_key(|&a| counts[a])
        .expect("three axes")
}

/// The uniform block and the 3D texture of `volume` ([`GpuVolumeHeader`]).
pub fn pack_volume(volume: &crate::lighting::ProbeVolume) -> PackedVolume {
    use crate::lighting::volume::{linear_slots, slot_count};
    let g = volume.grid;
    let n = glam::UVec3::from(g.counts).as_vec3();
    let slots = slot_count(volume.kind()).max(1);
    let axis = stacking_axis(g.counts);
    let per_probe = texels_per_probe(slots);
    let mut extent = g.counts;
    extent[axis] *= per_probe as u32;
    let mut step = [0.0f32; 4];
    step[axis] = g.counts[axis] as f32 / extent[axis] as f32;
    let header = GpuVolumeHeader {
        box_min: v4(g.min, slots as f32),
        scale: v4(n / (g.max - g.min), 0.0),
        upper: v4(n - 0.5, 0.0),
        inv_extent: v4(Vec3::ONE / glam::UVec3::from(extent).as_vec3(), 0.0),
        slot_step: step,
    };
    let [ex, ey, ez] = extent.map(|e| e as usize);
    let mut texels = vec![[0.0f32; 4]; ex * ey * ez];
    for (p, model) in volume.probes.iter().enumerate() {
        let cell = g.cell(p);
        let floats: Vec<f32> = linear_slots(model)[..slots]
            .iter()
            .flat_map(|s| s.to_array())
            .collect();
        for (k, chunk) in floats.chunks(4).enumerate() {
            let mut t = cell.map(|c| c as usize);
            t[axis] += k * g.counts[axis] as usize;
            let texel = &mut texels[t[0] + ex * (t[1] + ey * t[2])];
            texel[..chunk.len()].copy_from_slice(chunk);
        }
    }
    PackedVolume {
        header,
        extent,
        axis,
        texels,
    }
}
