//! [`FramePlan::explain`]: what a frame simulates and what it skips, in words (the text of
//! `ambit render --explain`).
#![forbid(unsafe_code)]

use std::fmt::Write as _;

use super::{FramePlan, TargetFormat};

impl FramePlan {
    /// The plan in words, one fact per line: the feature set, the fragment variant chosen and
    /// why, the colour target and why, depth, culling, and the terms compiled out. The target's
    /// reason reads [`FramePlan::features`]' outputs: set them to what the caller writes.
    pub fn explain(&self) -> String {
        let f = &self.features;
        let mut s = String::from("feature set:\n");
        for l in f.to_string().lines() {
            let _ = writeln!(s, "  {l}");
        }
        let _ = writeln!(
            s,
            "fragment variant: {} ({})",
            self.variant.module.variant,
            self.variant.selection.name()
        );
        for r in &self.variant.reasons {
            let _ = writeln!(s, "  - {r}");
        }
        let constants = self.variant.module.spec_ids.len();
        if constants > 0 {
            let _ = writeln!(
                s,
                "  - {constants} specialization constants: the ambient's parameters, and the \
                 materials and lights of a scene with few materials (a pipeline per ambient \
                 and material)"
            );
        }
        let _ = writeln!(s, "colour target: {}", self.target_reason());
        s.push_str(if self.depth {
            "depth: D32_SFLOAT, cleared, tested and never stored\n"
        } else {
            "depth: none (every object is one-sided and convex, and their screen rectangles \
             are disjoint: no pixel is covered twice)\n"
        });
        let _ = writeln!(
            s,
            "back faces culled on {} of {} objects",
            f.one_sided_objects,
            f.one_sided_objects + f.two_sided_objects
        );
        if self.variant.skipped.is_empty() {
            s.push_str("skipped: nothing\n");
        } else {
            s.push_str("skipped:\n");
            for k in &self.variant.skipped {
                let _ = writeln!(s, "  - {k}");
            }
        }
        s
    }

    /// The colour target and why it serves the outputs.
    fn target_reason(&self) -> &'static str {
        match self.format {
            TargetFormat::Rgba8Srgb => "rgba8 (R8G8B8A8_SRGB), as requested",
            TargetFormat::Rgba16F => {
                "rgba16f (R16G16B16A16_SFLOAT): PNG only, half floats encoded to sRGB through a \
                 table on readback (faster on lavapipe than sRGB on write)"
            }
            TargetFormat::Rgba32F if self.features.outputs.float => {
                "rgba32f (R32G32B32A32_SFLOAT): the EXR keeps linear, unclamped f32 values"
            }
            TargetFormat::Rgba32F => "rgba32f (R32G32B32A32_SFLOAT), as requested",
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::lighting::AmbientKind;
    use crate::render::features::choose_variant;
    use crate::render::{FeatureSet, FramePlan, OutputNeeds, ShaderSelection, TargetFormat};

    fn features(one_sided: usize, two_sided: usize, outputs: OutputNeeds) -> FeatureSet {
        FeatureSet {
            directional_lights: 1,
            point_lights: 2,
            spot_lights: 0,
            specular: true,
            emission: false,
            ambient: AmbientKind::Sh9,
            scene_ambient: AmbientKind::Sh9,
            volume_probes: 0,
            orthographic: false,
            one_sided_objects: one_sided,
            two_sided_objects: two_sided,
            outputs,
        }
    }

    fn plan(selection: ShaderSelection, format: TargetFormat, depth: bool) -> FramePlan {
        let features = features(3, 2, OutputNeeds::DISPLAY);
        FramePlan {
            variant: choose_variant(&features, selection),
            features,
            format,
            depth,
        }
    }

    #[test]
    fn the_uber_plan_reads_line_by_line() {
        let text = plan(ShaderSelection::Uber, TargetFormat::Rgba16F, true).explain();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "feature set:");
        assert_eq!(lines[1], "  lights: 1 directional, 2 point, 0 spot");
        assert!(lines.contains(&"  ambient model: sh9"), "{text}");
        assert!(
            lines.contains(&"fragment variant: default (uber)"),
            "{text}"
        );
        assert!(
            lines.contains(&"  - uber variant requested: every feature decided at run time"),
            "{text}"
        );
        assert!(
            lines.contains(&"depth: D32_SFLOAT, cleared, tested and never stored"),
            "{text}"
        );
        assert!(
            lines.contains(&"back faces culled on 3 of 5 objects"),
            "{text}"
        );
        assert_eq!(lines.last(), Some(&"skipped: nothing"));
        assert!(!text.contains("specialization constants"), "{text}");
        assert!(text.ends_with('\n'));
        let target = lines
            .iter()
            .find(|l| l.starts_with("colour target: "))
            .unwrap();
        assert!(
            target.contains("rgba16f (R16G16B16A16_SFLOAT): PNG only"),
            "{target}"
        );
    }

    #[test]
    fn a_specialized_plan_says_its_ambient_is_compiled_in() {
        let text = plan(ShaderSelection::Specialized, TargetFormat::Rgba16F, false).explain();
        assert!(
            text.lines().any(|l| l
                == "  - 44 specialization constants: the ambient's parameters, and the \
                    materials and lights of a scene with few materials (a pipeline per \
                    ambient and material)"),
            "{text}"
        );
    }

    #[test]
    fn the_floor_plan_lists_what_it_skips_and_no_depth() {
        let text = plan(ShaderSelection::Floor, TargetFormat::Rgba8Srgb, false).explain();
        assert!(text.contains("fragment variant: floor (floor)\n"), "{text}");
        assert!(
            text.contains("\nskipped:\n  - all shading (benchmark floor)\n"),
            "{text}"
        );
        assert!(
            text.contains("\ndepth: none (every object is one-sided"),
            "{text}"
        );
        assert!(
            text.contains("\ncolour target: rgba8 (R8G8B8A8_SRGB), as requested\n"),
            "{text}"
        );
    }

    #[test]
    fn a_float_target_says_why_from_the_outputs() {
        let mut p = plan(ShaderSelection::Uber, TargetFormat::Rgba32F, true);
        assert!(p
            .explain()
            .contains("colour target: rgba32f (R32G32B32A32_SFLOAT), as requested\n"));
        p.features.outputs = OutputNeeds {
            display: true,
            float: true,
        };
        assert!(p
            .explain()
            .contains("colour target: rgba32f (R32G32B32A32_SFLOAT): the EXR keeps linear"));
    }
}
