//! Feature analysis: what a scene calls for, and the pipeline variant that simulates only that.
//!
//! [`FeatureSet::of`] reads a scene (and what its outputs need) and counts what the frame must
//! compute: lights by kind, whether any material has a specular or emission term, the ambient
//! model, the projection, one- and two-sided meshes. [`choose_variant`] maps it onto the
//! fragment shader permutations that `build.rs` compiled (`// @variants` in
//! `shaders/forward.frag`), falling back to the uber variant where no specialized one exists,
//! and [`TargetFormat::for_outputs`] picks the colour target. Everything here is pure.
#![forbid(unsafe_code)]

use std::fmt;

use crate::lighting::AmbientKind;
use crate::render::shaders;
use crate::scene::{Ambient, Light, Projection, Scene};
use crate::vk::shader::ShaderModuleInfo;

/// The forward pass's fragment shader file.
pub const FORWARD_FRAGMENT: &str = "forward.frag";

/// What the frame's outputs need from the colour target.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OutputNeeds {
    /// An 8-bit display image (PNG): clamped sRGB, 8 bits per channel suffice.
    pub display: bool,
    /// A float image (EXR, or float pixels for the library caller): linear, unclamped.
    pub float: bool,
}

impl OutputNeeds {
    /// A PNG only.
    pub const DISPLAY: OutputNeeds = OutputNeeds {
        display: true,
        float: false,
    };
    /// Float pixels (EXR, or [`crate::frame::Frame`] for a library caller).
    pub const FLOAT: OutputNeeds = OutputNeeds {
        display: false,
        float: true,
    };
}

/// The colour target formats the forward pass renders to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TargetFormat {
    /// `R8G8B8A8_SRGB`: the display encoding done on write (clamped, sRGB, 8 bits).
    Rgba8Srgb,
    /// `R16G16B16A16_SFLOAT`: linear half floats (HDR up to 65504, ~3 decimal digits).
    Rgba16F,
    /// `R32G32B32A32_SFLOAT`: linear floats, as exact as the shading.
    Rgba32F,
}

impl TargetFormat {
    /// Every format, cheapest first.
    pub const ALL: [TargetFormat; 3] = [
        TargetFormat::Rgba8Srgb,
        TargetFormat::Rgba16F,
        TargetFormat::Rgba32F,
    ];

    /// The fastest format that serves `needs` (measured on lavapipe, README "Fast frames"):
    /// half floats when only a display image is wanted (llvmpipe's sRGB encoding on write
    /// costs more than writing halves and encoding them on readback through a table), 32-bit
    /// float as soon as float output is (halves would round EXR values to 11 significant bits
    /// and overflow above 65504).
    pub fn for_outputs(needs: OutputNeeds) -> TargetFormat {
        if needs.float {
            TargetFormat::Rgba32F
        } else {
            TargetFormat::Rgba16F
        }
    }

    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            TargetFormat::Rgba8Srgb => "rgba8",
            TargetFormat::Rgba16F => "rgba16f",
            TargetFormat::Rgba32F => "rgba32f",
        }
    }

    /// Whether the format keeps linear, unclamped values.
    pub fn is_float(self) -> bool {
        !matches!(self, TargetFormat::Rgba8Srgb)
    }
}

/// How the forward pass picks its fragment shader.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ShaderSelection {
    /// The specialized variant for the scene's feature set (uber where none exists).
    Specialized,
    /// The uber variant: everything decided at run time from the uniform block.
    Uber,
    /// Same geometry and targets, a fragment shader that writes a constant: the cost of
    /// rasterization alone (benchmarks only; the image is not the scene's).
    Floor,
}

impl ShaderSelection {
    /// Every selection.
    pub const ALL: [ShaderSelection; 3] = [
        ShaderSelection::Specialized,
        ShaderSelection::Uber,
        ShaderSelection::Floor,
    ];

    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            ShaderSelection::Specialized => "specialized",
            ShaderSelection::Uber => "uber",
            ShaderSelection::Floor => "floor",
        }
    }
}

/// A name that is none of a closed set's ([`TargetFormat`], [`ShaderSelection`]).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} \"{name}\" (expected {expected})")]
pub struct UnknownName {
    /// What was named (`target format`, `shader selection`).
    pub what: &'static str,
    /// The name given.
    pub name: String,
    /// The names there are, comma-separated.
    pub expected: String,
}

macro_rules! named {
    ($t:ty, $what:literal) => {
        impl std::str::FromStr for $t {
            type Err = UnknownName;

            /// Parses [`Self::name`].
            fn from_str(name: &str) -> Result<Self, UnknownName> {
                <$t>::ALL
                    .into_iter()
                    .find(|v| v.name() == name)
                    .ok_or_else(|| UnknownName {
                        what: $what,
                        name: name.to_owned(),
                        expected: <$t>::ALL.map(|v| v.name()).join(", "),
                    })
            }
        }

        impl std::fmt::Display for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }
    };
}

named!(TargetFormat, "target format");
named!(ShaderSelection, "shader selection");

/// What a scene's frame must compute.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FeatureSet {
    /// Directional lights.
    pub directional_lights: usize,
    /// Point lights.
    pub point_lights: usize,
    /// Spot lights.
    pub spot_lights: usize,
    /// Some material has `m_S > 0` and there is a light to reflect.
    pub specular: bool,
    /// Some material has `m_E > 0`.
    pub emission: bool,
    /// The ambient model that contributes (`None` also when every material has `m_A = 0`).
    pub ambient: AmbientKind,
    /// The scene's ambient model, whether or not it contributes.
    pub scene_ambient: AmbientKind,
    /// Probes of the scene's probe volume when `l_A` varies in space and contributes (a
    /// volume of more than one probe); 0 otherwise (a one-probe volume is its global model).
    pub volume_probes: usize,
    /// The camera is orthographic.
    pub orthographic: bool,
    /// Objects drawn with back faces culled (closed meshes, single-sided glTF).
    pub one_sided_objects: usize,
    /// Objects shaded on both sides.
    pub two_sided_objects: usize,
    /// What the frame's outputs need of the target.
    pub outputs: OutputNeeds,
}

fn ambient_kind(ambient: &Ambient) -> AmbientKind {
    match ambient {
        Ambient::Model(m) => m.kind(),
        Ambient::FilteredCubemap { .. } => AmbientKind::Cubemap,
        Ambient::Volume(v) => v.kind(),
        Ambient::Bake(b) => b.kind,
    }
}

/// Probes of `ambient`'s volume when it has more than one, else 0.
fn volume_probes(ambient: &Ambient) -> usize {
    let n = match ambient {
        Ambient::Volume(v) => v.probes.len(),
        Ambient::Bake(b) => b.grid.len(),
        Ambient::Model(_) | Ambient::FilteredCubemap { .. } => 0,
    };
    if n > 1 {
        n
    } else {
        0
    }
}

impl FeatureSet {
    /// The features of `scene` rendered for `outputs`.
    pub fn of(scene: &Scene, outputs: OutputNeeds) -> FeatureSet {
        let count = |f: fn(&Light) -> bool| scene.lights.iter().filter(|l| f(l)).count();
        let positive = |v: glam::Vec3| v.max_element() > 0.0;
        let materials = || scene.objects.iter().map(|o| &o.material);
        let scene_ambient = ambient_kind(&scene.ambient);
        let ambient_used = materials().any(|m| positive(m.ambient_color()));
        let two_sided = scene.objects.iter().filter(|o| o.two_sided).count();
        FeatureSet {
            directional_lights: count(|l| matches!(l, Light::Directional { .. })),
            point_lights: count(|l| matches!(l, Light::Point { .. })),
            spot_lights: count(|l| matches!(l, Light::Spot { .. })),
            specular: !scene.lights.is_empty() && materials().any(|m| positive(m.specular)),
            emission: materials().any(|m| positive(m.emission)),
            ambient: if ambient_used {
                scene_ambient
            } else {
                AmbientKind::None
            },
            scene_ambient,
            volume_probes: if ambient_used {
                volume_probes(&scene.ambient)
            } else {
                0
            },
            orthographic: matches!(scene.camera.projection, Projection::Orthographic { .. }),
            one_sided_objects: scene.objects.len() - two_sided,
            two_sided_objects: two_sided,
            outputs,
        }
    }

    /// The `LIGHT_SET` code of the light counts (`DPS` as decimal digits), when every count
    /// fits in one digit.
    pub fn light_set(&self) -> Option<u32> {
        let (d, p, s) = (self.directional_lights, self.point_lights, self.spot_lights);
        (d < 10 && p < 10 && s < 10).then(|| (d * 100 + p * 10 + s) as u32)
    }

    /// The number of lights of all kinds.
    pub fn lights(&self) -> usize {
        self.directional_lights + self.point_lights + self.spot_lights
    }
}

impl fmt::Display for FeatureSet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let yes = |b: bool| if b { "yes" } else { "no" };
        writeln!(
            f,
            "lights: {} directional, {} point, {} spot",
            self.directional_lights, self.point_lights, self.spot_lights
        )?;
        writeln!(f, "specular (m_S > 0, lit): {}", yes(self.specular))?;
        writeln!(f, "emission (m_E > 0): {}", yes(self.emission))?;
        if self.ambient == self.scene_ambient {
            writeln!(f, "ambient model: {}", self.ambient.name())?;
        } else {
            writeln!(
                f,
                "ambient model: {} (contributes nothing: every material has m_A = 0)",
                self.scene_ambient.name()
            )?;
        }
        if self.volume_probes > 0 {
            writeln!(
                f,
                "ambient probe volume: {} probes, l_A(x) interpolated trilinearly",
                self.volume_probes
            )?;
        }
        writeln!(
            f,
            "projection: {}",
            if self.orthographic {
                "orthographic"
            } else {
                "perspective"
            }
        )?;
        writeln!(
            f,
            "objects: {} one-sided (back faces culled), {} two-sided",
            self.one_sided_objects, self.two_sided_objects
        )?;
        write!(
            f,
            "outputs: {}",
            match (self.outputs.display, self.outputs.float) {
                (true, true) => "display (PNG) and float (EXR)",
                (true, false) => "display (PNG) only",
                (false, true) => "float only",
                (false, false) => "none",
            }
        )
    }
}

/// Whether the frame needs a depth buffer at all. It does not when every object is one-sided
/// with a convex mesh (`convex(i)` for object `i`) and the screen rectangles that bound the
/// objects' bounding spheres (exact tangent bounds, a pixel of margin, every sphere wholly in
/// front of the camera) are pairwise disjoint: then no pixel is covered twice, and the depth
/// test could never reject a fragment. The CPU reference keeps its depth test; the images
/// agree exactly.
pub fn depth_needed(scene: &Scene, convex: impl Fn(usize) -> bool) -> bool {
    if scene.objects.len() > 256 {
        return true;
    }
    let aspect = scene.width as f32 / scene.height as f32;
    let view = scene.camera.view();
    let proj = scene.camera.projection(aspect);
    let (w, h) = (scene.width as f32, scene.height as f32);
    let mut rects = Vec::with_capacity(scene.objects.len());
    let mut local_spheres = std::collections::HashMap::new();
    for (i, o) in scene.objects.iter().enumerate() {
        if o.two_sided || !convex(i) || o.mesh.positions.is_empty() {
            return true;
        }
        // Bounding sphere in view space: the mesh's own (about its box centre, found once per
        // mesh), scaled by the model matrix's largest stretch.
        let (centre, radius) = *local_spheres
            .entry(std::sync::Arc::as_ptr(&o.mesh))
            .or_insert_with(|| local_bounding_sphere(&o.mesh));
        let to_view = view * o.transform;
        let c = to_view.transform_point3(centre);
        let r = radius * largest_stretch(glam::Mat3::from_mat4(o.transform)) * (1.0 + 1e-5);
        let Some(ndc) = sphere_ndc_bounds(c, r, &scene.camera.projection, proj) else {
            return true;
        };
        let px = |x: f32| (x * 0.5 + 0.5) * w;
        let py = |y: f32| (y * 0.5 + 0.5) * h;
        let (x0, x1) = (px(ndc[0]).min(px(ndc[2])), px(ndc[0]).max(px(ndc[2])));
        let (y0, y1) = (py(ndc[1]).min(py(ndc[3])), py(ndc[1]).max(py(ndc[3])));
        if ![x0, x1, y0, y1].iter().all(|v| v.is_finite()) {
            return true;
        }
        rects.push([x0 - 1.0, y0 - 1.0, x1 + 1.0, y1 + 1.0]);
    }
    rects.iter().enumerate().any(|(i, a)| {
        rects[i + 1..]
            .iter()
            .any(|b| a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3])
    })
}

/// A sphere about the centre of `mesh`'s bounding box that holds every vertex.
fn local_bounding_sphere(mesh: &crate::scene::Mesh) -> (glam::Vec3, f32) {
    let (lo, hi) = mesh.positions.iter().fold(
        (
            glam::Vec3::splat(f32::INFINITY),
            glam::Vec3::splat(f32::NEG_INFINITY),
        ),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let centre = (lo + hi) * 0.5;
    let radius = mesh
        .positions
        .iter()
        .map(|p| p.distance(centre))
        .fold(0.0f32, f32::max);
    (centre, radius)
}

/// An upper bound of how much `m` lengthens any vector (its spectral norm): exactly the
/// longest column when the columns are orthogonal (rotation and scale, no shear), else the
/// Frobenius norm.
fn largest_stretch(m: glam::Mat3) -> f32 {
    let cols = [m.x_axis, m.y_axis, m.z_axis];
    let longest = cols.iter().map(|c| c.length()).fold(0.0f32, f32::max);
    let orthogonal = [(0, 1), (1, 2), (2, 0)]
        .iter()
        .all(|&(a, b)| cols[a].dot(cols[b]).abs() <= 1e-6 * longest * longest);
    if orthogonal {
        longest
    } else {
        cols.iter().map(|c| c.length_squared()).sum::<f32>().sqrt()
    }
}

/// NDC bounds `[x0, y0, x1, y1]` of a view-space sphere (centre `c`, radius `r`, camera
/// looking down −Z); `None` unless the sphere lies wholly in front of the camera.
fn sphere_ndc_bounds(
    c: glam::Vec3,
    r: f32,
    projection: &Projection,
    proj: glam::Mat4,
) -> Option<[f32; 4]> {
    let d = -c.z;
    match projection {
        Projection::Orthographic { .. } => {
            let a = proj.project_point3(c - glam::Vec3::new(r, r, 0.0));
            let b = proj.project_point3(c + glam::Vec3::new(r, r, 0.0));
            Some([a.x, a.y, b.x, b.y])
        }
        Projection::Perspective { .. } => {
            if d - r <= 0.0 {
                return None;
            }
            // Slopes m = x/d of the two tangent lines in the plane of the axis and the centre:
            // m = (c·d ± r·sqrt(c² + d² − r²)) / (d² − r²).
            let slopes = |cx: f32| {
                let root = r * (cx * cx + d * d - r * r).sqrt();
                let den = d * d - r * r;
                ((cx * d - root) / den, (cx * d + root) / den)
            };
            let (mx0, mx1) = slopes(c.x);
            let (my0, my1) = slopes(c.y);
            // Clip x = P00·x + P20·z (P20 = 0), w = −z = d: ndc = P00·m (likewise y).
            let (sx, sy) = (proj.x_axis.x, proj.y_axis.y);
            Some([sx * mx0, sy * my0, sx * mx1, sy * my1])
        }
    }
}

/// The fragment shader chosen for a frame, and why.
#[derive(Clone, Debug)]
pub struct VariantChoice {
    /// Specialized or uber, as asked.
    pub selection: ShaderSelection,
    /// The fragment module.
    pub module: &'static ShaderModuleInfo,
    /// One line per decision: what was fixed at compile time, what fell back and why.
    pub reasons: Vec<String>,
    /// Terms of the lecture's equation compiled out because the scene does not use them.
    pub skipped: Vec<String>,
}

/// The defines of the specialized variant that fits `f` exactly (`LIGHT_SET` omitted when
/// `light_set` is false). Probe-volume variants leave the projection to run time (a uniform
/// branch), which halves their count.
pub fn specialized_defines(f: &FeatureSet, light_set: bool) -> Vec<(&'static str, String)> {
    let bit = |b: bool| if b { "1" } else { "0" }.to_string();
    let mut d = vec![("AMBIENT_MODEL", (f.ambient as u32).to_string())];
    if f.volume_probes > 0 {
        d.push(("AMBIENT_VOLUME", "1".to_string()));
    }
    if let (true, Some(code)) = (light_set, f.light_set()) {
        d.push(("LIGHT_SET", code.to_string()));
    }
    d.push(("SPECULAR", bit(f.specular)));
    d.push(("EMISSION", bit(f.emission)));
    if f.volume_probes == 0 {
        d.push(("ORTHOGRAPHIC", bit(f.orthographic)));
    }
    d
}

fn lookup(defines: &[(&'static str, String)]) -> Option<&'static ShaderModuleInfo> {
    let pairs: Vec<(&str, &str)> = defines.iter().map(|(k, v)| (*k, v.as_str())).collect();
    shaders::find_by_defines(FORWARD_FRAGMENT, &pairs)
}

/// Picks the fragment shader for `f` under `selection`.
pub fn choose_variant(f: &FeatureSet, selection: ShaderSelection) -> VariantChoice {
    let uber = || {
        let name = if f.volume_probes > 0 {
            "uber_volume"
        } else {
            "default"
        };
        shaders::module(FORWARD_FRAGMENT, name)
    };
    match selection {
        ShaderSelection::Uber => VariantChoice {
            selection,
            module: uber(),
            reasons: vec![if f.volume_probes > 0 {
                "uber variant requested (its probe-volume form): every feature decided at run time"
                    .into()
            } else {
                "uber variant requested: every feature decided at run time".into()
            }],
            skipped: Vec::new(),
        },
        ShaderSelection::Floor => VariantChoice {
            selection,
            module: shaders::module(FORWARD_FRAGMENT, "floor"),
            reasons: vec!["floor variant requested: constant colour, rasterization only".into()],
            skipped: vec!["all shading (benchmark floor)".into()],
        },
        ShaderSelection::Specialized => {
            let mut reasons = Vec::new();
            let exact = lookup(&specialized_defines(f, true));
            let module = match exact {
                Some(m) => {
                    reasons.push(format!(
                        "light loop unrolled for {} directional, {} point, {} spot",
                        f.directional_lights, f.point_lights, f.spot_lights
                    ));
                    Some(m)
                }
                None if f.volume_probes > 0 => {
                    reasons.push(format!(
                        "no unrolled light loop for {} directional, {} point, {} spot \
                         (probe-volume variants exist for no light or one directional or \
                         point light): generic light loop",
                        f.directional_lights, f.point_lights, f.spot_lights
                    ));
                    lookup(&specialized_defines(f, false))
                }
                None => {
                    reasons.push(format!(
                        "no unrolled light loop for {} directional, {} point, {} spot \
                         (variants exist for at most 2 lights): generic light loop",
                        f.directional_lights, f.point_lights, f.spot_lights
                    ));
                    lookup(&specialized_defines(f, false))
                }
            };
            let Some(module) = module else {
                reasons.push("no specialized variant for this feature set: uber variant".into());
                return VariantChoice {
                    selection,
                    module: uber(),
                    reasons,
                    skipped: Vec::new(),
                };
            };
            reasons.push(format!(
                "ambient model fixed at compile time: {}",
                f.ambient.name()
            ));
            if f.volume_probes > 0 {
                reasons.push(format!(
                    "probe volume variant: l_A(x) blended from the 8 nearest of {} probes",
                    f.volume_probes
                ));
            }
            if f.volume_probes > 0 {
                reasons.push("projection decided at run time (probe-volume variant)".into());
            } else {
                reasons.push(format!(
                    "projection fixed: {}",
                    if f.orthographic {
                        "orthographic (ω_r = −view direction)"
                    } else {
                        "perspective"
                    }
                ));
            }
            let mut skipped = Vec::new();
            if !f.specular {
                skipped.push(if f.lights() == 0 {
                    "Phong specular (no lights)".to_string()
                } else {
                    "Phong specular (every material has m_S = 0)".to_string()
                });
            }
            if !f.emission {
                skipped.push("emission (every material has m_E = 0)".into());
            }
            if f.ambient == AmbientKind::None {
                skipped.push(if f.scene_ambient == AmbientKind::None {
                    "ambient term (model none)".to_string()
                } else {
                    format!(
                        "ambient term ({} model, but every material has m_A = 0)",
                        f.scene_ambient.name()
                    )
                });
            }
            if f.lights() == 0 {
                skipped.push("direct light (no lights)".into());
            }
            VariantChoice {
                selection,
                module,
                reasons,
                skipped,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::render::convexity::is_convex;
    use crate::scene::parse_scene;

    const CAMERA: &str =
        "[camera]\nprojection = \"perspective\"\nposition = [0.0, 0.0, 5.0]\ntarget = [0.0, 0.0, 0.0]\nfov_y_degrees = 45.0\n";

    fn scene(body: &str) -> Scene {
        let text = format!("{CAMERA}\n{body}");
        parse_scene(&text, Path::new("t.toml"), Path::new("."))
            .and_then(|d| d.resolve())
            .unwrap()
    }

    fn light(kind: &str) -> String {
        match kind {
            "d" => "[[lights]]\ntype = \"directional\"\ncolor = [1.0, 1.0, 1.0]\ndirection = [0.0, 1.0, 0.0]\n".into(),
            "p" => "[[lights]]\ntype = \"point\"\ncolor = [1.0, 1.0, 1.0]\nposition = [0.0, 2.0, 0.0]\n".into(),
            _ => "[[lights]]\ntype = \"spot\"\ncolor = [1.0, 1.0, 1.0]\nposition = [0.0, 2.0, 0.0]\ndirection = [0.0, -1.0, 0.0]\ncone_inner = 10.0\ncone_outer = 20.0\n".into(),
        }
    }

    const MATTE_SPHERE: &str =
        "[[objects]]\nmesh = \"sphere\"\n[objects.material]\ndiffuse = [0.5, 0.5, 0.5]\n";

    #[test]
    fn the_default_scene_has_every_term() {
        let f = FeatureSet::of(&crate::scene::default_scene(), OutputNeeds::DISPLAY);
        assert_eq!(
            (f.directional_lights, f.point_lights, f.spot_lights),
            (1, 1, 0)
        );
        assert!(f.specular && f.emission && !f.orthographic);
        assert_eq!(f.ambient, AmbientKind::Hemispheric);
        // Three closed spheres and the two-sided floor.
        assert_eq!((f.one_sided_objects, f.two_sided_objects), (3, 1));
        assert_eq!(f.light_set(), Some(110));
        let v = choose_variant(&f, ShaderSelection::Specialized);
        assert_eq!(
            v.module.variant,
            "AMBIENT_MODEL=2,LIGHT_SET=110,SPECULAR=1,EMISSION=1,ORTHOGRAPHIC=0"
        );
        assert!(v.skipped.is_empty(), "{:?}", v.skipped);
    }

    #[test]
    fn unused_terms_are_compiled_out() {
        let s = scene(&format!(
            "{}{MATTE_SPHERE}[ambient]\nmodel = \"sh4\"\ncoefficients = [[0.1, 0.1, 0.1], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]\n",
            light("d")
        ));
        let f = FeatureSet::of(&s, OutputNeeds::DISPLAY);
        assert!(!f.specular && !f.emission);
        let v = choose_variant(&f, ShaderSelection::Specialized);
        assert_eq!(v.module.define("SPECULAR"), Some("0"));
        assert_eq!(v.module.define("EMISSION"), Some("0"));
        assert_eq!(v.module.define("AMBIENT_MODEL"), Some("3"));
        assert_eq!(v.module.define("LIGHT_SET"), Some("100"));
        assert_eq!(v.skipped.len(), 2, "{:?}", v.skipped);
    }

    #[test]
    fn specular_without_lights_and_ambient_without_m_a_are_skipped() {
        let s = scene(
            "[[objects]]\nmesh = \"cube\"\n[objects.material]\ndiffuse = [0.5, 0.5, 0.5]\nspecular = [1.0, 1.0, 1.0]\nambient = [0.0, 0.0, 0.0]\n[ambient]\nmodel = \"constant\"\ncolor = [1.0, 1.0, 1.0]\n",
        );
        let f = FeatureSet::of(&s, OutputNeeds::DISPLAY);
        assert!(!f.specular, "no light to reflect");
        assert_eq!(f.ambient, AmbientKind::None);
        assert_eq!(f.scene_ambient, AmbientKind::Constant);
        let v = choose_variant(&f, ShaderSelection::Specialized);
        assert_eq!(v.module.define("AMBIENT_MODEL"), Some("0"));
        assert_eq!(v.module.define("LIGHT_SET"), Some("0"));
        assert!(
            v.skipped.iter().any(|s| s.contains("m_A = 0")),
            "{:?}",
            v.skipped
        );
    }

    #[test]
    fn light_sets_beyond_the_unrolled_ones_use_the_generic_loop() {
        for (kinds, unrolled) in [
            ("dd", true),
            ("dp", true),
            ("ps", true),
            ("ss", true),
            ("ddd", false),
            ("dps", false),
        ] {
            let lights: String = kinds.chars().map(|k| light(&k.to_string())).collect();
            let f = FeatureSet::of(
                &scene(&format!("{lights}{MATTE_SPHERE}")),
                OutputNeeds::FLOAT,
            );
            let v = choose_variant(&f, ShaderSelection::Specialized);
            assert_eq!(v.module.define("LIGHT_SET").is_some(), unrolled, "{kinds}");
            // Still specialized on everything else.
            assert_eq!(v.module.define("AMBIENT_MODEL"), Some("0"), "{kinds}");
            assert_eq!(v.module.file, FORWARD_FRAGMENT);
        }
    }

    #[test]
    fn uber_and_floor_are_what_they_say() {
        let f = FeatureSet::of(&crate::scene::default_scene(), OutputNeeds::DISPLAY);
        let uber = choose_variant(&f, ShaderSelection::Uber).module;
        assert_eq!((uber.variant, uber.defines.len()), ("default", 0));
        let floor = choose_variant(&f, ShaderSelection::Floor).module;
        assert_eq!(floor.define("FLOOR"), Some("1"));
    }

    #[test]
    fn orthographic_and_two_sided_are_counted() {
        let s = parse_scene(
            "[camera]\nprojection = \"orthographic\"\nposition = [0.0, 5.0, 0.0]\ntarget = [0.0, 0.0, 0.0]\nup = [0.0, 0.0, -1.0]\nhalf_height = 2.0\n[[objects]]\nmesh = \"plane\"\n[[objects]]\nmesh = \"plane\"\ntwo_sided = false\n[[objects]]\nmesh = \"sphere\"\ntwo_sided = true\n",
            Path::new("t.toml"),
            Path::new("."),
        )
        .and_then(|d| d.resolve())
        .unwrap();
        let f = FeatureSet::of(&s, OutputNeeds::DISPLAY);
        assert!(f.orthographic);
        assert_eq!((f.one_sided_objects, f.two_sided_objects), (1, 2));
        let v = choose_variant(&f, ShaderSelection::Specialized);
        assert_eq!(v.module.define("ORTHOGRAPHIC"), Some("1"));
    }

    fn spheres(centres: &[[f32; 3]]) -> Scene {
        let objects: String = centres
            .iter()
            .map(|c| {
                format!(
                    "[[objects]]\nmesh = \"sphere\"\nsegments = 16\nrings = 8\nscale = 0.8\ntranslation = [{}, {}, {}]\n",
                    c[0], c[1], c[2]
                )
            })
            .collect();
        scene(&objects)
    }

    #[test]
    fn depth_is_dropped_only_when_nothing_can_overlap() {
        fn convex(s: &Scene) -> impl Fn(usize) -> bool + '_ {
            move |i| is_convex(&s.objects[i].mesh)
        }
        let apart = spheres(&[[-2.0, 0.0, 0.0], [2.0, 0.0, 0.0]]);
        assert!(!depth_needed(&apart, convex(&apart)));
        // One behind the other on the view axis.
        let behind = spheres(&[[0.0, 0.0, 0.0], [0.0, 0.0, -3.0]]);
        assert!(depth_needed(&behind, convex(&behind)));
        // Side by side but touching on screen.
        let close = spheres(&[[-0.75, 0.0, 0.0], [0.75, 0.0, 0.0]]);
        assert!(depth_needed(&close, convex(&close)));
        // Behind the camera: not projectable, keep depth.
        let back = spheres(&[[0.0, 0.0, 8.0]]);
        assert!(depth_needed(&back, convex(&back)));
        // A two-sided object always needs it, and so does the default scene's floor.
        let default = crate::scene::default_scene();
        assert!(depth_needed(&default, convex(&default)));
        // A single convex object never does.
        let one = spheres(&[[0.0, 0.0, 0.0]]);
        assert!(!depth_needed(&one, convex(&one)));
        assert!(depth_needed(&one, |_| false));
    }

    /// The regular octahedron of vertices ±e_i: its bounding box is centred on the origin and
    /// its bounding sphere has radius exactly 1.
    fn octahedron() -> crate::scene::Mesh {
        use glam::Vec3;
        let positions = vec![Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
        let mut indices = Vec::new();
        for (x, y, z) in [(0, 2, 4), (1, 2, 4), (0, 3, 4), (1, 3, 4)] {
            for (zz, flip) in [(z, false), (z + 1, true)] {
                // Counter-clockwise from outside: (+X, +Y, +Z) is; each sign change flips it.
                let odd = (x == 1) ^ (y == 3) ^ flip;
                indices.extend(if odd { [x, zz, y] } else { [x, y, zz] });
            }
        }
        crate::scene::Mesh {
            normals: positions.clone(),
            positions,
            indices,
        }
    }

    /// An orthographic frame of 256 × 128 pixels, half height 2 (32 pixels per unit on both
    /// axes: pixel x = 32·x + 128, pixel y = 64 − 32·y), with one-sided octahedra at the given
    /// (translation, scale) placements.
    fn ortho_octahedra(placements: &[(glam::Vec3, glam::Vec3)]) -> Scene {
        let mut s = parse_scene(
            "[output]\nwidth = 256\nheight = 128\n[camera]\nprojection = \"orthographic\"\nposition = [0.0, 0.0, 5.0]\ntarget = [0.0, 0.0, 0.0]\nup = [0.0, 1.0, 0.0]\nhalf_height = 2.0\n[[objects]]\nmesh = \"cube\"\n",
            Path::new("t.toml"),
            Path::new("."),
        )
        .and_then(|d| d.resolve())
        .unwrap();
        let template = s.objects.pop().unwrap();
        let mesh = std::sync::Arc::new(octahedron());
        s.objects = placements
            .iter()
            .map(|&(t, scale)| crate::scene::Object {
                mesh: mesh.clone(),
                transform: glam::Mat4::from_scale_rotation_translation(
                    scale,
                    glam::Quat::IDENTITY,
                    t,
                ),
                two_sided: false,
                ..template.clone()
            })
            .collect();
        s
    }

    #[test]
    fn the_octahedron_is_convex_and_its_sphere_is_the_unit_one() {
        let m = octahedron();
        assert!(is_convex(&m));
        assert_eq!(local_bounding_sphere(&m), (glam::Vec3::ZERO, 1.0));
        // Each face's normal points away from the origin (wound counter-clockwise outside).
        for t in m.indices.chunks_exact(3) {
            let [a, b, c] = [0, 1, 2].map(|k| m.positions[t[k] as usize]);
            assert!((b - a).cross(c - a).dot(a) > 0.0, "{t:?}");
        }
    }

    /// Two octahedra of scale `s` mirrored about the origin along `axis` at ±`a`: their screen
    /// rectangles (bounding sphere of radius `s·(1 + 1e-5)`, a pixel of margin each) overlap
    /// exactly when the gap 2·32·(a − r) is under 2 pixels, i.e. `a < s·(1 + 1e-5) + 1/32`.
    #[test]
    fn depth_is_kept_exactly_when_the_screen_rectangles_come_within_two_pixels() {
        use glam::Vec3;
        for axis in [Vec3::X, Vec3::Y] {
            for (scale, stretch) in [
                (Vec3::splat(1.0), 1.0),
                // Non-uniform: the largest stretch (1.5 along x) bounds the sphere.
                (Vec3::new(1.5, 0.5, 0.5), 1.5),
                (Vec3::new(0.25, 1.25, 0.75), 1.25),
            ] {
                let without_margin = stretch + 1.0 / 32.0;
                let threshold = stretch * (1.0 + 1e-5) + 1.0 / 32.0;
                // The sphere's relative margin 1e-5 moves the threshold by stretch·1e-5:
                // halfway between is still an overlap; beyond it, not.
                let between = 0.5 * (without_margin + threshold);
                for (a, overlap) in [
                    (without_margin - 1e-4, true),
                    (between, true),
                    (threshold + 1e-5, false),
                    (threshold + 1e-3, false),
                ] {
                    let a = a as f32;
                    for flip in [1.0, -1.0] {
                        let s =
                            ortho_octahedra(&[(-a * flip * axis, scale), (a * flip * axis, scale)]);
                        assert_eq!(
                            depth_needed(&s, |_| true),
                            overlap,
                            "axis {axis}, scale {scale}, a = {a}, flip {flip}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn rectangles_must_overlap_on_both_axes() {
        use glam::Vec3;
        let s = Vec3::splat(0.5);
        // Overlap on x needs |dx| < 2·0.531255; 0.6 apart is an overlap on screen, 1.4 is not.
        for (dx, dy, overlap) in [
            (0.6, 0.6, true),
            (0.6, 1.4, false),
            (1.4, 0.6, false),
            (1.4, 1.4, false),
            (0.0, 0.6, true),
            (0.6, 0.0, true),
        ] {
            for (sx, sy) in [(1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)] {
                let half = Vec3::new(sx * dx / 2.0, sy * dy / 2.0, 0.0);
                let scene = ortho_octahedra(&[(-half, s), (half, s)]);
                assert_eq!(
                    depth_needed(&scene, |_| true),
                    overlap,
                    "dx {dx}, dy {dy}, signs {sx} {sy}"
                );
            }
        }
        // Depth along the view axis changes nothing on an orthographic screen.
        let stacked = ortho_octahedra(&[(Vec3::new(0.0, 0.0, 1.0), s), (Vec3::ZERO, s)]);
        assert!(depth_needed(&stacked, |_| true));
        let side = ortho_octahedra(&[
            (Vec3::new(-1.0, 0.0, 1.0), s),
            (Vec3::new(1.0, 0.0, -1.0), s),
        ]);
        assert!(!depth_needed(&side, |_| true));
        // Of three objects, only the last two overlap: every pair is examined.
        let three = ortho_octahedra(&[
            (Vec3::new(-3.0, 0.0, 0.0), s),
            (Vec3::new(0.0, 0.0, 0.0), s),
            (Vec3::new(0.9, 0.0, 0.0), s),
        ]);
        assert!(depth_needed(&three, |_| true));
        let three_apart = ortho_octahedra(&[
            (Vec3::new(-3.0, 0.0, 0.0), s),
            (Vec3::new(0.0, 0.0, 0.0), s),
            (Vec3::new(3.0, 0.0, 0.0), s),
        ]);
        assert!(!depth_needed(&three_apart, |_| true));
    }

    #[test]
    fn any_object_that_is_two_sided_non_convex_or_empty_keeps_depth() {
        use glam::Vec3;
        let apart = || {
            ortho_octahedra(&[
                (Vec3::new(-2.0, 0.0, 0.0), Vec3::splat(0.5)),
                (Vec3::new(2.0, 0.0, 0.0), Vec3::splat(0.5)),
            ])
        };
        assert!(!depth_needed(&apart(), |_| true));
        for i in 0..2 {
            let mut s = apart();
            s.objects[i].two_sided = true;
            assert!(depth_needed(&s, |_| true), "two-sided {i}");
            let s = apart();
            assert!(depth_needed(&s, |j| j != i), "non-convex {i}");
            let mut s = apart();
            s.objects[i].mesh = std::sync::Arc::new(crate::scene::Mesh {
                positions: Vec::new(),
                normals: Vec::new(),
                indices: Vec::new(),
            });
            assert!(depth_needed(&s, |_| true), "empty {i}");
        }
    }

    #[test]
    fn depth_elision_examines_at_most_256_objects() {
        use glam::Vec3;
        // A 16 × 16 grid 8 pixels apart, each octahedron 2·1.6 + 2 pixels wide: disjoint.
        let mut placements: Vec<(Vec3, Vec3)> = (0..256)
            .map(|k| {
                let (i, j) = ((k % 16) as f32, (k / 16) as f32);
                (
                    Vec3::new(-2.0 + 0.25 * i, -2.0 + 0.25 * j, 0.0),
                    Vec3::splat(0.05),
                )
            })
            .collect();
        assert!(!depth_needed(&ortho_octahedra(&placements), |_| true));
        placements.push((Vec3::new(3.0, 0.0, 0.0), Vec3::splat(0.05)));
        assert!(depth_needed(&ortho_octahedra(&placements), |_| true));
    }

    #[test]
    fn the_largest_stretch_is_the_longest_orthogonal_column_else_the_frobenius_norm() {
        use glam::{Mat3, Quat, Vec3};
        assert_eq!(
            largest_stretch(Mat3::from_diagonal(Vec3::new(1.0, 2.0, 3.0))),
            3.0
        );
        assert_eq!(
            largest_stretch(Mat3::from_diagonal(Vec3::new(4.0, 2.0, 3.0))),
            4.0
        );
        assert_eq!(
            largest_stretch(Mat3::from_diagonal(Vec3::new(1.0, 5.0, 3.0))),
            5.0
        );
        let r = Mat3::from_quat(Quat::from_euler(glam::EulerRot::XYZ, 0.3, -0.7, 1.1));
        let rs = r * Mat3::from_diagonal(Vec3::new(0.5, 2.5, 1.5));
        assert!((largest_stretch(rs) - 2.5).abs() < 1e-5);
        // A shear: columns (1,0,0), (1,1,0), (0,0,1), Frobenius norm √4 = 2 (the spectral
        // norm is the golden ratio, under it).
        let shear = Mat3::from_cols(Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Z);
        assert_eq!(largest_stretch(shear), 2.0);
        // Columns 1e-6·|longest|² from orthogonal count as orthogonal; 1e-5 do not. Columns
        // (2, 0, 0) and (t, 1, 0): dot 2t against the limit 4e-6.
        for (t, orthogonal) in [
            (1.5e-6, true),
            (-1.5e-6, true),
            (4e-6, false),
            (-4e-6, false),
        ] {
            let m = Mat3::from_cols(Vec3::new(2.0, 0.0, 0.0), Vec3::new(t, 1.0, 0.0), Vec3::Z);
            let frobenius = (4.0f32 + t * t + 1.0 + 1.0).sqrt();
            let expected = if orthogonal { 2.0 } else { frobenius };
            assert_eq!(largest_stretch(m), expected, "t = {t}");
        }
        // The other two pairs of columns are examined as well.
        let m = Mat3::from_cols(
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 0.5, 1.0),
        );
        assert_eq!(largest_stretch(m), (1.0f32 + 4.0 + 1.25).sqrt());
        let m = Mat3::from_cols(
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 2.0, 0.0),
            Vec3::new(0.0, 1.0, 1.0),
        );
        assert_eq!(largest_stretch(m), 7.0f32.sqrt());
    }

    #[test]
    fn the_local_bounding_sphere_is_centred_on_the_box() {
        use glam::Vec3;
        let mesh = crate::scene::Mesh {
            positions: vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(4.0, 0.0, 0.0),
                Vec3::new(0.0, 2.0, 0.0),
                Vec3::new(1.0, 1.0, 1.0),
            ],
            normals: vec![Vec3::Y; 4],
            indices: vec![0, 1, 2],
        };
        // Box [0, 4] × [0, 2] × [0, 1]: centre (2, 1, 0.5); the farthest vertices √5.25 away.
        let (c, r) = local_bounding_sphere(&mesh);
        assert_eq!(c, Vec3::new(2.0, 1.0, 0.5));
        assert!((r - 5.25f32.sqrt()).abs() < 1e-6, "{r}");
    }

    #[test]
    fn sphere_bounds_are_the_tangent_lines_of_the_projection() {
        use glam::{Mat4, Vec3};
        // Orthographic, half height 2, aspect 2: x/4 and −y/2, exactly.
        let ortho = Projection::Orthographic { half_height: 2.0 };
        let proj = Mat4::from_cols(
            glam::Vec4::new(0.25, 0.0, 0.0, 0.0),
            glam::Vec4::new(0.0, -0.5, 0.0, 0.0),
            glam::Vec4::new(0.0, 0.0, -0.01, 0.0),
            glam::Vec4::new(0.0, 0.0, 0.001, 1.0),
        );
        let b = sphere_ndc_bounds(Vec3::new(1.0, 0.5, -5.0), 0.25, &ortho, proj).unwrap();
        assert_eq!(b, [0.1875, -0.125, 0.3125, -0.375]);
        // Behind an orthographic camera is still on screen.
        assert!(sphere_ndc_bounds(Vec3::new(1.0, 0.5, 5.0), 0.25, &ortho, proj).is_some());

        // Perspective: the tangents from the eye to the circle of the sphere's projection onto
        // the plane of each axis and the view direction, at angles atan(c/d) ± asin(r/ρ).
        let persp = Projection::Perspective { fov_y: 0.8 };
        let g = 1.0 / (0.4f32).tan();
        let aspect = 1.6;
        let proj = Mat4::from_cols(
            glam::Vec4::new(g / aspect, 0.0, 0.0, 0.0),
            glam::Vec4::new(0.0, -g, 0.0, 0.0),
            glam::Vec4::new(0.0, 0.0, -1.0, -1.0),
            glam::Vec4::new(0.0, 0.0, -0.1, 0.0),
        );
        for (c, r) in [
            (Vec3::new(0.7, -0.4, -5.0), 1.0),
            (Vec3::new(-2.0, 1.5, -3.0), 0.5),
            (Vec3::new(0.0, 0.0, -2.0), 1.9),
        ] {
            let b = sphere_ndc_bounds(c, r, &persp, proj).unwrap();
            let (d, r64) = (-c.z as f64, r as f64);
            let tangents = |x: f64| {
                let (theta, alpha) = (x.atan2(d), (r64 / x.hypot(d)).asin());
                ((theta - alpha).tan(), (theta + alpha).tan())
            };
            let (x0, x1) = tangents(c.x as f64);
            let (y0, y1) = tangents(c.y as f64);
            let (sx, sy) = ((g / aspect) as f64, -g as f64);
            let expected = [sx * x0, sy * y0, sx * x1, sy * y1];
            for k in 0..4 {
                assert!(
                    (b[k] as f64 - expected[k]).abs() < 1e-4 * expected[k].abs().max(1.0),
                    "{c} {r}: {b:?} against {expected:?}"
                );
            }
        }
        // A sphere that reaches the eye's plane has no bounds; one just in front of it has.
        assert!(sphere_ndc_bounds(Vec3::new(0.0, 0.0, -1.0), 1.0, &persp, proj).is_none());
        assert!(sphere_ndc_bounds(Vec3::new(0.3, 0.0, -1.0), 1.5, &persp, proj).is_none());
        assert!(sphere_ndc_bounds(Vec3::new(0.0, 0.0, -1.0), 0.99, &persp, proj).is_some());
    }

    #[test]
    fn the_light_set_code_needs_every_count_under_ten() {
        let base = FeatureSet::of(&crate::scene::default_scene(), OutputNeeds::DISPLAY);
        let with = |d, p, s| FeatureSet {
            directional_lights: d,
            point_lights: p,
            spot_lights: s,
            ..base
        };
        for ((d, p, s), code) in [
            ((0, 0, 0), Some(0)),
            ((1, 2, 3), Some(123)),
            ((3, 0, 7), Some(307)),
            ((9, 9, 9), Some(999)),
            ((10, 0, 0), None),
            ((0, 10, 0), None),
            ((0, 0, 10), None),
            ((9, 10, 9), None),
        ] {
            let f = with(d, p, s);
            assert_eq!(f.light_set(), code, "{d} {p} {s}");
            assert_eq!(f.lights(), d + p + s);
        }
    }

    #[test]
    fn a_probe_volume_counts_from_two_probes_and_only_when_it_contributes() {
        use crate::lighting::{AmbientModel, ProbeGrid, ProbeVolume};
        let volume = |n: u32, m_a: f32| {
            let mut s = scene(&format!(
                "{}[[objects]]\nmesh = \"sphere\"\n[objects.material]\ndiffuse = [0.5, 0.5, 0.5]\nambient = [{m_a}, {m_a}, {m_a}]\n",
                light("d")
            ));
            let model = AmbientModel::Constant {
                color: glam::Vec3::splat(0.3),
            };
            s.ambient = Ambient::Volume(std::sync::Arc::new(ProbeVolume {
                grid: ProbeGrid {
                    min: glam::Vec3::splat(-1.0),
                    max: glam::Vec3::splat(1.0),
                    counts: [n, 1, 1],
                },
                probes: vec![model; n as usize],
            }));
            FeatureSet::of(&s, OutputNeeds::DISPLAY)
        };
        assert_eq!(
            volume(1, 0.5).volume_probes,
            0,
            "one probe is its global model"
        );
        assert_eq!(volume(2, 0.5).volume_probes, 2);
        assert_eq!(volume(3, 0.5).volume_probes, 3);
        assert_eq!(volume(3, 0.0).volume_probes, 0, "m_A = 0 everywhere");
        assert_eq!(volume(3, 0.0).ambient, AmbientKind::None);
        assert_eq!(volume(3, 0.0).scene_ambient, AmbientKind::Constant);
        assert_eq!(volume(3, 0.5).ambient, AmbientKind::Constant);
    }

    #[test]
    fn the_target_format_follows_the_outputs() {
        assert_eq!(
            TargetFormat::for_outputs(OutputNeeds::DISPLAY),
            TargetFormat::Rgba16F
        );
        assert_eq!(
            TargetFormat::for_outputs(OutputNeeds {
                display: true,
                float: true
            }),
            TargetFormat::Rgba32F
        );
        for f in TargetFormat::ALL {
            assert_eq!(f.to_string().parse::<TargetFormat>(), Ok(f));
        }
    }

    #[test]
    fn names_round_trip_and_unknown_names_list_the_known_ones() {
        for s in ShaderSelection::ALL {
            assert_eq!(s.name().parse::<ShaderSelection>(), Ok(s));
        }
        assert_eq!(
            "specialised"
                .parse::<ShaderSelection>()
                .unwrap_err()
                .to_string(),
            "unknown shader selection \"specialised\" (expected specialized, uber, floor)"
        );
        assert_eq!(
            "rgba8srgb".parse::<TargetFormat>().unwrap_err().to_string(),
            "unknown target format \"rgba8srgb\" (expected rgba8, rgba16f, rgba32f)"
        );
    }
}
