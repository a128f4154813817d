//! The command line's shared pieces: one `clap::ValueEnum` per closed set of values (each
//! command's accepted set spelled out: `render --variant` has no `floor`, `bench --variant`
//! has), the option groups several subcommands flatten in (GPU, frame size, PNG, environment,
//! cubemap resolution), and the one-line form of a rejected value.

use std::path::PathBuf;

use clap::error::{ContextKind, ContextValue, ErrorKind};
use clap::{Args, ValueEnum};

use ambit::frame::PngCompression;
use ambit::lighting::AmbientKind;
use ambit::render::{ShaderSelection, TargetFormat};
use ambit::vk::{GpuOptions, ValidationMode};

/// `--validation`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Validation {
    /// Never enable the layer (the default: it costs 50-100 ms per process).
    Off,
    /// Enable it when installed.
    Auto,
    /// Fail when it is not installed (`on` and `1` are accepted too).
    #[value(alias = "on", alias = "1")]
    Require,
}

/// The device options every subcommand shares (global flags).
#[derive(Args, Clone, Debug, Default)]
pub struct GpuArgs {
    /// Validation layer (default off). Overrides AMBIT_VALIDATION.
    #[arg(long, global = true, value_enum)]
    pub validation: Option<Validation>,
    /// Use the Vulkan device whose name contains this text. Overrides AMBIT_DEVICE.
    #[arg(long, global = true)]
    pub device: Option<String>,
}

impl GpuArgs {
    /// The environment's options (AMBIT_VALIDATION, AMBIT_DEVICE), overridden by the flags.
    /// `AMBIT_VALIDATION` is read as the same closed set as `--validation` (empty: unset); any
    /// other value is an error, not a silent `off`.
    pub fn options(&self) -> anyhow::Result<GpuOptions> {
        let mut options = GpuOptions::from_env();
        let from_env = match std::env::var("AMBIT_VALIDATION") {
            Ok(v) if !v.is_empty() => Some(Validation::from_str(&v, false).map_err(|_| {
                let names: Vec<String> = Validation::value_variants()
                    .iter()
                    .filter_map(|v| v.to_possible_value().map(|p| p.get_name().to_string()))
                    .collect();
                anyhow::anyhow!(
                    "AMBIT_VALIDATION={v}: expected {} (or unset)",
                    one_of(&names)
                )
            })?),
            _ => None,
        };
        if let Some(v) = self.validation.or(from_env) {
            options.validation = match v {
                Validation::Off => ValidationMode::Disable,
                Validation::Auto => ValidationMode::Auto,
                Validation::Require => ValidationMode::Require,
            };
        }
        if let Some(d) = &self.device {
            options.device_name = Some(d.clone());
        }
        Ok(options)
    }
}

/// `--format`: the colour target.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// What the outputs need: rgba16f for a PNG alone, rgba32f with an EXR.
    Auto,
    /// R8G8B8A8_SRGB: sRGB encoded on write.
    Rgba8,
    /// R16G16B16A16_SFLOAT: half floats, encoded to sRGB on readback.
    Rgba16f,
    /// R32G32B32A32_SFLOAT: linear floats.
    Rgba32f,
}

impl Format {
    /// The format asked for; `None` for `auto`.
    pub fn target(self) -> Option<TargetFormat> {
        match self {
            Format::Auto => None,
            Format::Rgba8 => Some(TargetFormat::Rgba8Srgb),
            Format::Rgba16f => Some(TargetFormat::Rgba16F),
            Format::Rgba32f => Some(TargetFormat::Rgba32F),
        }
    }
}

/// `render --variant`: the fragment shaders an image may be rendered with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum RenderVariant {
    /// The variant specialized for the scene's features.
    #[value(name = "specialized")]
    Specialized,
    /// Everything decided at run time.
    Uber,
}

impl From<RenderVariant> for ShaderSelection {
    fn from(v: RenderVariant) -> ShaderSelection {
        match v {
            RenderVariant::Specialized => ShaderSelection::Specialized,
            RenderVariant::Uber => ShaderSelection::Uber,
        }
    }
}

/// `bench --variant`: the render variants and the floor.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum BenchVariant {
    /// The variant specialized for the scene's features.
    #[value(name = "specialized")]
    Specialized,
    /// Everything decided at run time.
    Uber,
    /// A constant colour: the price of rasterization alone.
    Floor,
}

impl From<BenchVariant> for ShaderSelection {
    fn from(v: BenchVariant) -> ShaderSelection {
        match v {
            BenchVariant::Specialized => ShaderSelection::Specialized,
            BenchVariant::Uber => ShaderSelection::Uber,
            BenchVariant::Floor => ShaderSelection::Floor,
        }
    }
}

/// `--png-compression`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Compression {
    /// Fastest encoding, larger files.
    Fast,
    /// zlib's default level.
    Default,
    /// Smallest files, slowest.
    Best,
}

impl From<Compression> for PngCompression {
    fn from(c: Compression) -> PngCompression {
        match c {
            Compression::Fast => PngCompression::Fast,
            Compression::Default => PngCompression::Default,
            Compression::Best => PngCompression::Best,
        }
    }
}

/// `ambient fit --model`: the models, and `auto`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum FitModel {
    Constant,
    Hemispheric,
    Sh4,
    Sh9,
    Cubemap,
    #[value(name = "six_direction")]
    SixDirection,
    /// The cheapest setting whose relative RMSE is within --max-error.
    Auto,
}

impl FitModel {
    /// The model; `None` for `auto`.
    pub fn kind(self) -> Option<AmbientKind> {
        Some(match self {
            FitModel::Constant => AmbientKind::Constant,
            FitModel::Hemispheric => AmbientKind::Hemispheric,
            FitModel::Sh4 => AmbientKind::Sh4,
            FitModel::Sh9 => AmbientKind::Sh9,
            FitModel::Cubemap => AmbientKind::Cubemap,
            FitModel::SixDirection => AmbientKind::SixDirection,
            FitModel::Auto => return None,
        })
    }
}

/// `ambient probe --model`: the models.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ProbeModel {
    Constant,
    Hemispheric,
    Sh4,
    Sh9,
    Cubemap,
    #[value(name = "six_direction")]
    SixDirection,
}

impl From<ProbeModel> for AmbientKind {
    fn from(m: ProbeModel) -> AmbientKind {
        match m {
            ProbeModel::Constant => AmbientKind::Constant,
            ProbeModel::Hemispheric => AmbientKind::Hemispheric,
            ProbeModel::Sh4 => AmbientKind::Sh4,
            ProbeModel::Sh9 => AmbientKind::Sh9,
            ProbeModel::Cubemap => AmbientKind::Cubemap,
            ProbeModel::SixDirection => AmbientKind::SixDirection,
        }
    }
}

/// `--width` / `--height` overrides of a scene's size.
#[derive(Args, Clone, Copy, Debug, Default)]
pub struct SizeArgs {
    /// Override the scene's width in pixels.
    #[arg(long, allow_negative_numbers = true, value_parser = whole_u32)]
    pub width: Option<u32>,
    /// Override the scene's height in pixels.
    #[arg(long, allow_negative_numbers = true, value_parser = whole_u32)]
    pub height: Option<u32>,
}

impl SizeArgs {
    /// Refuses a zero size.
    pub fn check(&self) -> anyhow::Result<()> {
        for (flag, v) in [("--width", self.width), ("--height", self.height)] {
            if v == Some(0) {
                anyhow::bail!("{flag} must be at least 1");
            }
        }
        Ok(())
    }

    /// Applies the overrides to `scene`.
    pub fn apply(&self, scene: &mut ambit::scene::Scene) {
        scene.width = self.width.unwrap_or(scene.width);
        scene.height = self.height.unwrap_or(scene.height);
    }
}

/// `--png-compression`.
#[derive(Args, Clone, Copy, Debug)]
pub struct PngArgs {
    /// PNG compression effort.
    #[arg(long, value_enum, default_value_t = Compression::Fast)]
    pub png_compression: Compression,
}

/// `--env FILE`.
#[derive(Args, Clone, Debug)]
pub struct EnvArgs {
    /// Environment: equirect .hdr/.exr or a .ktx/.ktx2 cubemap.
    #[arg(long)]
    pub env: PathBuf,
}

/// `--resolution N`: the cubemap model's face size.
#[derive(Args, Clone, Copy, Debug)]
pub struct ResolutionArgs {
    /// Face size of the cubemap model (1 to 256).
    #[arg(long, default_value_t = 16, allow_negative_numbers = true, value_parser = whole_u32)]
    pub resolution: u32,
}

impl ResolutionArgs {
    /// Refuses a face size outside 1..=256.
    pub fn check(&self) -> anyhow::Result<()> {
        if !(1..=256).contains(&self.resolution) {
            anyhow::bail!("--resolution {}: must be in 1..=256", self.resolution);
        }
        Ok(())
    }
}

/// A count or a size: a whole number, never negative. Negative numbers reach this parser
/// (`allow_negative_numbers`) so that `--width -5` is refused by this rule in one line, not by
/// clap's "unexpected argument '-5'".
pub fn whole_u32(s: &str) -> Result<u32, String> {
    s.parse()
        .map_err(|_| format!("must be a whole number from 0 to {} (got {s})", u32::MAX))
}

/// [`whole_u32`] for counts of frames and threads.
pub fn whole_usize(s: &str) -> Result<usize, String> {
    s.parse()
        .map_err(|_| format!("must be a whole number from 0 to {} (got {s})", usize::MAX))
}

/// A rejected value, as every other error of the command line is: one line, `--flag VALUE:
/// expected a, b or c` for a closed set, `--flag VALUE: REASON` for a value its parser
/// refused. `None` for any other parse error (clap reports those).
pub fn rejected_value(e: &clap::Error) -> Option<String> {
    if e.kind() == ErrorKind::ValueValidation {
        let Some(ContextValue::String(arg)) = e.get(ContextKind::InvalidArg) else {
            return None;
        };
        let Some(ContextValue::String(value)) = e.get(ContextKind::InvalidValue) else {
            return None;
        };
        let reason = std::error::Error::source(e)?.to_string();
        let flag = arg.split_whitespace().next()?;
        return Some(format!("{flag} {value}: {reason}"));
    }
    if e.kind() != ErrorKind::InvalidValue {
        return None;
    }
    let Some(ContextValue::String(arg)) = e.get(ContextKind::InvalidArg) else {
        return None;
    };
    let Some(ContextValue::String(value)) = e.get(ContextKind::InvalidValue) else {
        return None;
    };
    let Some(ContextValue::Strings(valid)) = e.get(ContextKind::ValidValue) else {
        return None;
    };
    // `--variant <VARIANT>` → `--variant`.
    let flag = arg.split_whitespace().next()?;
    Some(format!("{flag} {value}: expected {}", one_of(valid)))
}

/// `a`, `a or b`, `a, b or c`.
fn one_of(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [one] => one.clone(),
        [rest @ .., last] => format!("{} or {last}", rest.join(", ")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Probe {
        #[command(flatten)]
        gpu: GpuArgs,
        #[arg(long, value_enum)]
        format: Option<Format>,
        #[arg(long, value_enum, value_delimiter = ',')]
        variant: Vec<BenchVariant>,
        #[arg(long, value_enum)]
        render_variant: Option<RenderVariant>,
        #[arg(long, value_enum)]
        model: Option<FitModel>,
        #[command(flatten)]
        png: PngArgs,
    }

    fn parse(args: &[&str]) -> Result<Probe, clap::Error> {
        Probe::try_parse_from(std::iter::once("probe").chain(args.iter().copied()))
    }

    fn rejected(args: &[&str]) -> String {
        rejected_value(&parse(args).err().expect("rejected")).expect("a closed set")
    }

    #[test]
    fn each_closed_set_accepts_its_names_and_maps_them() {
        let p = parse(&[
            "--format",
            "rgba16f",
            "--variant",
            "specialized,floor",
            "--variant",
            "uber",
            "--render-variant",
            "specialized",
            "--validation",
            "require",
            "--model",
            "six_direction",
            "--png-compression",
            "best",
        ])
        .unwrap();
        assert_eq!(p.format.unwrap().target(), Some(TargetFormat::Rgba16F));
        let sel: Vec<ShaderSelection> = p.variant.into_iter().map(Into::into).collect();
        assert_eq!(
            sel,
            [
                ShaderSelection::Specialized,
                ShaderSelection::Floor,
                ShaderSelection::Uber
            ]
        );
        assert_eq!(
            ShaderSelection::from(p.render_variant.unwrap()),
            ShaderSelection::Specialized
        );
        assert_eq!(p.gpu.options().unwrap().validation, ValidationMode::Require);
        assert_eq!(p.model.unwrap().kind(), Some(AmbientKind::SixDirection));
        assert_eq!(
            PngCompression::from(p.png.png_compression),
            PngCompression::Best
        );
        assert_eq!(Format::Auto.target(), None);
        assert_eq!(FitModel::Auto.kind(), None);
        // The defaults.
        let p = parse(&[]).unwrap();
        assert_eq!(p.png.png_compression, Compression::Fast);
    }

    #[test]
    fn the_value_names_are_the_library_names() {
        for f in [Format::Rgba8, Format::Rgba16f, Format::Rgba32f] {
            let name = f.to_possible_value().unwrap().get_name().to_string();
            assert_eq!(f.target().unwrap().name(), name);
        }
        for v in BenchVariant::value_variants() {
            let name = v.to_possible_value().unwrap().get_name().to_string();
            assert_eq!(ShaderSelection::from(*v).name(), name);
        }
        for m in ProbeModel::value_variants() {
            let name = m.to_possible_value().unwrap().get_name().to_string();
            assert_eq!(AmbientKind::from(*m).name(), name);
        }
    }

    #[test]
    fn rejected_values_read_as_one_line_listing_the_set() {
        assert_eq!(
            rejected(&["--render-variant", "floor"]),
            "--render-variant floor: expected specialized or uber"
        );
        assert_eq!(
            rejected(&["--variant", "fastest"]),
            "--variant fastest: expected specialized, uber or floor"
        );
        assert_eq!(
            rejected(&["--format", "rgb9"]),
            "--format rgb9: expected auto, rgba8, rgba16f or rgba32f"
        );
        assert_eq!(
            rejected(&["--png-compression", "max"]),
            "--png-compression max: expected fast, default or best"
        );
        assert_eq!(
            rejected(&["--validation", "yes"]),
            "--validation yes: expected off, auto or require"
        );
        assert_eq!(
            rejected(&["--model", "none"]),
            "--model none: expected constant, hemispheric, sh4, sh9, cubemap, six_direction or auto"
        );
        // A value its parser refused, a negative size among them.
        #[derive(Parser)]
        struct SizeOnly {
            #[command(flatten)]
            size: SizeArgs,
        }
        let e = SizeOnly::try_parse_from(["x", "--width", "-5"])
            .err()
            .unwrap();
        assert_eq!(
            rejected_value(&e).unwrap(),
            format!(
                "--width -5: must be a whole number from 0 to {} (got -5)",
                u32::MAX
            )
        );
        // Other parse errors stay clap's.
        let e = parse(&["--no-such-flag"]).err().unwrap();
        assert_eq!(rejected_value(&e), None);
    }

    #[test]
    fn lists_read_as_english() {
        let s = |v: &[&str]| one_of(&v.iter().map(|x| x.to_string()).collect::<Vec<_>>());
        assert_eq!(s(&["a"]), "a");
        assert_eq!(s(&["a", "b"]), "a or b");
        assert_eq!(s(&["a", "b", "c"]), "a, b or c");
    }

    #[test]
    fn sizes_of_zero_are_refused_and_overrides_apply() {
        let zero = SizeArgs {
            width: Some(0),
            height: None,
        };
        assert_eq!(
            zero.check().unwrap_err().to_string(),
            "--width must be at least 1"
        );
        let mut scene = ambit::scene::default_scene();
        let w = scene.width;
        SizeArgs {
            width: None,
            height: Some(7),
        }
        .apply(&mut scene);
        assert_eq!((scene.width, scene.height), (w, 7));
        assert!(ResolutionArgs { resolution: 0 }.check().is_err());
        assert!(ResolutionArgs { resolution: 256 }.check().is_ok());
    }
}
