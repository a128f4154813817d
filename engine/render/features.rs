//! Feature analysis: what a scene calls for, and the pipeline variant that simulates only that.
//!
//! [`FeatureSet::of`] reads a scene (and what its outputs need) and counts what the frame must
//! compute: lights by kind, whether any material has a specular or emission term, the ambient
//! model, the projection, one- and two-sided meshes. [`choose_variant`] maps it onto the
//! fragment shader permutations that `build.rs` compiled (`// @variants` in
//! `shaders/forward.frag`), falling back to the uber variant where no specialised one exists,
//! and [`TargetFormat::for_outputs`] picks the colour target. Everything here is pure.
#![forbid(unsafe_code)]

use std::fmt;

use crate::lighting::AmbientKind;
use crate::render::shaders::{self, ShaderModuleInfo};
use crate::scene::{Ambient, Light, Projection, Scene};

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

    /// The cheapest format that serves `needs`: 8-bit sRGB when only a display image is
    /// wanted, 32-bit float as soon as float output is (half floats would round EXR values
    /// to 11 significant bits and overflow above 65504).
    pub fn for_outputs(needs: OutputNeeds) -> TargetFormat {
        if needs.float {
            TargetFormat::Rgba32F
        } else {
            TargetFormat::Rgba8Srgb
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

    /// Parses [`TargetFormat::name`].
    pub fn parse(name: &str) -> Option<TargetFormat> {
        TargetFormat::ALL.into_iter().find(|f| f.name() == name)
    }

    /// Whether the format keeps linear, unclamped values.
    pub fn is_float(self) -> bool {
        !matches!(self, TargetFormat::Rgba8Srgb)
    }
}

/// How the forward pass picks its fragment shader.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ShaderSelection {
    /// The specialised variant for the scene's feature set (uber where none exists).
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

    /// Parses [`ShaderSelection::name`].
    pub fn parse(name: &str) -> Option<ShaderSelection> {
        ShaderSelection::ALL.into_iter().find(|s| s.name() == name)
    }
}

/// What a scene's frame must compute.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FeatureSet {
    pub directional_lights: usize,
    pub point_lights: usize,
    pub spot_lights: usize,
    /// Some material has `m_S > 0` and there is a light to reflect.
    pub specular: bool,
    /// Some material has `m_E > 0`.
    pub emission: bool,
    /// The ambient model that contributes (`None` also when every material has `m_A = 0`).
    pub ambient: AmbientKind,
    /// The scene's ambient model, whether or not it contributes.
    pub scene_ambient: AmbientKind,
    pub orthographic: bool,
    /// Objects drawn with back faces culled (closed meshes, single-sided glTF).
    pub one_sided_objects: usize,
    /// Objects shaded on both sides.
    pub two_sided_objects: usize,
    pub outputs: OutputNeeds,
}

fn ambient_kind(ambient: &Ambient) -> AmbientKind {
    match ambient {
        Ambient::Model(m) => m.kind(),
        Ambient::FilteredCubemap { .. } => AmbientKind::Cubemap,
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

/// The fragment shader chosen for a frame, and why.
#[derive(Clone, Debug)]
pub struct VariantChoice {
    pub selection: ShaderSelection,
    pub module: &'static ShaderModuleInfo,
    /// One line per decision: what was fixed at compile time, what fell back and why.
    pub reasons: Vec<String>,
    /// Terms of the lecture's equation compiled out because the scene does not use them.
    pub skipped: Vec<String>,
}

/// The defines of the specialised variant that fits `f` exactly (`LIGHT_SET` omitted when
/// `light_set` is false).
pub fn specialised_defines(f: &FeatureSet, light_set: bool) -> Vec<(&'static str, String)> {
    let bit = |b: bool| if b { "1" } else { "0" }.to_string();
    let mut d = vec![("AMBIENT_MODEL", (f.ambient as u32).to_string())];
    if let (true, Some(code)) = (light_set, f.light_set()) {
        d.push(("LIGHT_SET", code.to_string()));
    }
    d.push(("SPECULAR", bit(f.specular)));
    d.push(("EMISSION", bit(f.emission)));
    d.push(("ORTHOGRAPHIC", bit(f.orthographic)));
    d
}

fn lookup(defines: &[(&'static str, String)]) -> Option<&'static ShaderModuleInfo> {
    let pairs: Vec<(&str, &str)> = defines.iter().map(|(k, v)| (*k, v.as_str())).collect();
    shaders::find_by_defines(FORWARD_FRAGMENT, &pairs)
}

/// Picks the fragment shader for `f` under `selection`.
pub fn choose_variant(f: &FeatureSet, selection: ShaderSelection) -> VariantChoice {
    let uber = || shaders::module(FORWARD_FRAGMENT, "default");
    match selection {
        ShaderSelection::Uber => VariantChoice {
            selection,
            module: uber(),
            reasons: vec!["uber variant requested: every feature decided at run time".into()],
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
            let exact = lookup(&specialised_defines(f, true));
            let module = match exact {
                Some(m) => {
                    reasons.push(format!(
                        "light loop unrolled for {} directional, {} point, {} spot",
                        f.directional_lights, f.point_lights, f.spot_lights
                    ));
                    Some(m)
                }
                None => {
                    reasons.push(format!(
                        "no unrolled light loop for {} directional, {} point, {} spot \
                         (variants exist for at most 2 lights): generic light loop",
                        f.directional_lights, f.point_lights, f.spot_lights
                    ));
                    lookup(&specialised_defines(f, false))
                }
            };
            let Some(module) = module else {
                reasons.push("no specialised variant for this feature set: uber variant".into());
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
            reasons.push(format!(
                "projection fixed: {}",
                if f.orthographic {
                    "orthographic (ω_r = −view direction)"
                } else {
                    "perspective"
                }
            ));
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
