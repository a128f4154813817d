//! `pareto.png`: error (log) against GPU frame time, one panel per environment, one point per
//! setting with its 95% interval, and the Pareto front (the settings no other beats on both
//! time and error). Drawn with `plotters` (feature `study`; the points and the front are
//! computed without it); text needs a TrueType font (`font`).
#![forbid(unsafe_code)]

#[cfg(feature = "study")]
use std::path::{Path, PathBuf};

#[cfg(feature = "study")]
use plotters::prelude::*;
#[cfg(feature = "study")]
use plotters::style::{register_font, FontStyle};

use super::StudyResult;
use crate::lighting::auto::Setting;
use crate::render::TargetFormat;

/// Where [`font`] looks for a font, after `$AMBIT_FONT`.
#[cfg(feature = "study")]
pub const FONT_PATHS: [&str; 2] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
];

/// Registers a TrueType font as plotters' `sans-serif` (once per process).
#[cfg(feature = "study")]
pub fn font() -> Result<(), String> {
    static REGISTERED: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            let candidates: Vec<PathBuf> = std::env::var_os("AMBIT_FONT")
                .map(PathBuf::from)
                .into_iter()
                .chain(FONT_PATHS.iter().map(PathBuf::from))
                .collect();
            let Some((path, bytes)) = candidates
                .iter()
                .find_map(|p| std::fs::read(p).ok().map(|b| (p, b)))
            else {
                return Err(format!(
                    "no TrueType font for the chart (looked at $AMBIT_FONT and {}; install \
                     Debian's fonts-dejavu-core)",
                    FONT_PATHS.join(", ")
                ));
            };
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            register_font("sans-serif", FontStyle::Normal, bytes)
                .map_err(|_| format!("{}: not a usable TrueType font", path.display()))
        })
        .clone()
}

/// One point of a panel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    pub setting: Setting,
    pub ms: f64,
    pub ms_ci: (f64, f64),
    pub error: f64,
}

/// The indices of the Pareto-optimal points: no other point is at most as slow and at most as
/// wrong, and strictly better in one. Sorted by time.
pub fn pareto_front(points: &[Point]) -> Vec<usize> {
    let mut front: Vec<usize> = (0..points.len())
        .filter(|&i| {
            let p = points[i];
            !points
                .iter()
                .any(|q| q.ms <= p.ms && q.error <= p.error && (q.ms < p.ms || q.error < p.error))
        })
        .collect();
    front.sort_by(|&a, &b| points[a].ms.total_cmp(&points[b].ms));
    front
}

/// Smallest error drawn on the log axis.
const ERROR_FLOOR: f64 = 1e-5;

/// The chart's points for environment `env` at the first timing size, `rgba16f` target.
pub fn points(study: &StudyResult, env: usize) -> Vec<Point> {
    let Some(first) = study.timings.first() else {
        return Vec::new();
    };
    study.environments[env]
        .settings
        .iter()
        .filter_map(|s| {
            let t = study.timings.iter().find(|t| {
                t.setting == s.setting
                    && (t.width, t.height) == (first.width, first.height)
                    && t.format == TargetFormat::Rgba16F
            })?;
            Some(Point {
                setting: s.setting,
                ms: t.forward.median,
                ms_ci: t.forward.ci95,
                error: s.report.relative_rmse.max(ERROR_FLOOR),
            })
        })
        .collect()
}

#[cfg(feature = "study")]
fn colour(i: usize) -> RGBColor {
    const PALETTE: [RGBColor; 13] = [
        RGBColor(0, 0, 0),
        RGBColor(230, 159, 0),
        RGBColor(86, 180, 233),
        RGBColor(0, 158, 115),
        RGBColor(213, 94, 0),
        RGBColor(204, 121, 167),
        RGBColor(0, 114, 178),
        RGBColor(120, 120, 120),
        RGBColor(170, 60, 60),
        RGBColor(60, 140, 60),
        RGBColor(60, 60, 170),
        RGBColor(150, 110, 40),
        RGBColor(200, 40, 200),
    ];
    PALETTE[i % PALETTE.len()]
}

/// Draws the chart to `path` (PNG).
#[cfg(feature = "study")]
pub fn draw(study: &StudyResult, path: &Path) -> Result<(), String> {
    font()?;
    let panels = study.environments.len() + 1; // + the legend
    let columns = panels.clamp(1, 3);
    let rows = panels.div_ceil(columns);
    let (pw, ph) = (520u32, 400u32);
    let size = (pw * columns as u32, ph * rows as u32);
    let settings: Vec<Setting> = study
        .environments
        .first()
        .map(|e| e.settings.iter().map(|s| s.setting).collect())
        .unwrap_or_default();
    let first = study
        .timings
        .first()
        .map_or((0, 0), |t| (t.width, t.height));
    let err = |e: DrawingAreaErrorKind<_>| format!("{}: {e}", path.display());
    // Drawn into memory and encoded by the crate's own PNG writer (plotters' encoder would
    // build a second, older `image`).
    let mut rgb = vec![0u8; 3 * size.0 as usize * size.1 as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let cells = root.split_evenly((rows, columns));
        for (env_index, cell) in cells.iter().enumerate().take(study.environments.len()) {
            let pts = points(study, env_index);
            if pts.is_empty() {
                continue;
            }
            let x_max = pts.iter().map(|p| p.ms_ci.1.max(p.ms)).fold(0.0, f64::max) * 1.08;
            let x_min = pts
                .iter()
                .map(|p| p.ms_ci.0.min(p.ms))
                .fold(f64::INFINITY, f64::min)
                * 0.92;
            let y_min = pts.iter().map(|p| p.error).fold(1.0, f64::min) / 2.0;
            let env = &study.environments[env_index];
            let mut chart = ChartBuilder::on(cell)
                .caption(
                    format!("{} ({} samples)", env.name, env.samples),
                    ("sans-serif", 18),
                )
                .margin(8)
                .x_label_area_size(36)
                .y_label_area_size(56)
                .build_cartesian_2d(x_min..x_max, (y_min..2.0).log_scale())
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc(format!(
                    "forward pass GPU ms ({}x{}, rgba16f)",
                    first.0, first.1
                ))
                .y_desc("relative RMSE of l_A vs E/pi")
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .label_style(("sans-serif", 12))
                .draw()
                .map_err(err)?;
            let front = pareto_front(&pts);
            chart
                .draw_series(LineSeries::new(
                    front.iter().map(|&i| (pts[i].ms, pts[i].error)),
                    ShapeStyle::from(&RGBColor(200, 0, 0)).stroke_width(2),
                ))
                .map_err(err)?
                .label("Pareto front")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], RGBColor(200, 0, 0)));
            for p in &pts {
                let c = colour(settings.iter().position(|s| *s == p.setting).unwrap_or(0));
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(p.ms_ci.0, p.error), (p.ms_ci.1, p.error)],
                        c.stroke_width(2),
                    )))
                    .map_err(err)?;
                chart
                    .draw_series(std::iter::once(Circle::new((p.ms, p.error), 4, c.filled())))
                    .map_err(err)?;
            }
            chart
                .configure_series_labels()
                .label_font(("sans-serif", 12))
                .border_style(BLACK)
                .background_style(WHITE.mix(0.8))
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(err)?;
        }
        // The legend: one colour per setting.
        if let Some(cell) = cells.get(study.environments.len()) {
            cell.draw(&Text::new(
                "settings (points: median, bars: 95% interval)",
                (12, 16),
                ("sans-serif", 15),
            ))
            .map_err(err)?;
            for (i, s) in settings.iter().enumerate() {
                let y = 44 + 24 * i as i32;
                cell.draw(&Circle::new((24, y), 5, colour(i).filled()))
                    .map_err(err)?;
                cell.draw(&Text::new(s.name(), (40, y - 8), ("sans-serif", 15)))
                    .map_err(err)?;
            }
        }
        root.present().map_err(err)?;
    }
    let image = crate::frame::DisplayImage {
        width: size.0,
        height: size.1,
        rgb,
    };
    let png = image
        .encode_png(crate::frame::PngCompression::Default)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    std::fs::write(path, png).map_err(|e| format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(setting: Setting, ms: f64, error: f64) -> Point {
        Point {
            setting,
            ms,
            ms_ci: (ms, ms),
            error,
        }
    }

    #[test]
    fn pareto_front_keeps_exactly_the_undominated_points() {
        let pts = [
            p(Setting::Constant, 1.0, 0.5),
            p(Setting::Hemispheric, 1.2, 0.6), // dominated by constant
            p(Setting::Sh9, 2.0, 0.05),
            p(Setting::Cubemap(4), 1.5, 0.05), // dominates sh9 (faster, as accurate)
            p(Setting::Cubemap(64), 3.0, 0.001),
        ];
        assert_eq!(pareto_front(&pts), vec![0, 3, 4]);
    }
}
