//! What a regression run leaves for people and machines: the HTML report (`index.html`,
//! golden / new / difference heat-map side by side, failures first), JUnit XML and JSON.
//!
//! Every file is written atomically ([`crate::atomic`]). The HTML report refers
//! to its images by relative paths (`images/NAME.new.png`) and needs no server: open
//! `index.html` from the file system. A small script in the page checks, once it has loaded,
//! that every image decoded (`naturalWidth > 0`) and says so at the top of the page; its
//! verdict is also in `#selfcheck`'s `data-*` attributes for headless checks.
#![forbid(unsafe_code)]

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::{metrics_line, SceneResult, Status, Update};
use crate::atomic::WriteError;
use crate::compare::Report;

/// Counts of one run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Summary {
    pub total: usize,
    pub passed: usize,
    pub failed: usize,
    pub errors: usize,
    pub added: usize,
    pub updated: usize,
}

impl Summary {
    pub fn of(results: &[SceneResult]) -> Summary {
        let count = |f: &dyn Fn(&SceneResult) -> bool| results.iter().filter(|r| f(r)).count();
        Summary {
            total: results.len(),
            passed: count(&|r: &SceneResult| r.status == Status::Pass),
            failed: count(&|r: &SceneResult| r.status == Status::Fail),
            errors: count(&|r: &SceneResult| r.status == Status::Error),
            added: count(&|r: &SceneResult| r.update == Some(Update::Added)),
            updated: count(&|r: &SceneResult| r.update == Some(Update::Updated)),
        }
    }
}

/// A whole run: what the JSON file holds, and what the HTML and JUnit files are made from.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Run {
    pub suite: PathBuf,
    pub device: String,
    pub filter: Option<String>,
    /// `I/N`, 1-based, when sharded.
    pub shard: Option<String>,
    pub update: bool,
    pub reference: bool,
    /// Wall time of the whole run, seconds.
    pub seconds: f64,
    pub summary: Summary,
    /// Sorted failures first: errors, failures, passes; by name within each.
    pub scenes: Vec<SceneResult>,
}

impl Run {
    /// Sorts `scenes` by name (the order of the JSON and the JUnit XML, run after run) and
    /// counts them.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        suite: PathBuf,
        device: String,
        filter: Option<String>,
        shard: Option<String>,
        update: bool,
        reference: bool,
        seconds: f64,
        mut scenes: Vec<SceneResult>,
    ) -> Run {
        scenes.sort_by(|a, b| a.name.cmp(&b.name));
        Run {
            summary: Summary::of(&scenes),
            suite,
            device,
            filter,
            shard,
            update,
            reference,
            seconds,
            scenes,
        }
    }

    /// The JSON text (`--json`).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("the run serializes")
    }
}

/// Escapes text for HTML and XML (attributes too), dropping characters XML 1.0 forbids.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            '\t' | '\n' | '\r' => out.push(c),
            c if (c as u32) < 0x20 || c == '\u{FFFE}' || c == '\u{FFFF}' => {}
            c => out.push(c),
        }
    }
    out
}

fn codes(r: &Report) -> String {
    let m = r.max_abs_error.map(|v| (v * 255.0).round() as i64);
    format!("[{}, {}, {}]", m[0], m[1], m[2])
}

fn psnr(r: &Report) -> String {
    if r.psnr_db.is_finite() {
        format!("{:.2} dB", r.psnr_db)
    } else {
        "∞ (identical)".into()
    }
}

fn metrics_html(what: &str, r: &Report) -> String {
    format!(
        "<tr><th>{what}</th><td>{}</td><td>{}</td><td>{} of {}</td><td>{}</td></tr>",
        codes(r),
        psnr(r),
        r.pixels_over,
        r.interior_pixels,
        if r.passed { "pass" } else { "fail" }
    )
}

fn image_cell(src: Option<&str>, caption: &str) -> String {
    match src {
        Some(s) => format!(
            "<td class=\"img\"><figure><a href=\"{0}\"><img src=\"{0}\" alt=\"{1}\"></a><figcaption>{1}</figcaption></figure></td>",
            escape(s),
            escape(caption)
        ),
        None => format!(
            "<td class=\"img none\"><figure><div class=\"missing\">none</div><figcaption>{}</figcaption></figure></td>",
            escape(caption)
        ),
    }
}

const STYLE: &str = "
body { font: 14px/1.4 system-ui, sans-serif; margin: 1.5em; color: #222; background: #fafafa; }
h1 { font-size: 1.4em; margin: 0 0 .3em; }
.meta { color: #555; margin: 0 0 1em; }
#summary span { display: inline-block; margin-right: 1.2em; font-weight: 600; }
#selfcheck { margin: .5em 0 1em; color: #555; }
#selfcheck.bad { color: #b00; font-weight: 600; }
table.scenes { border-collapse: collapse; width: 100%; }
table.scenes > tbody > tr { border-top: 1px solid #ccc; vertical-align: top; }
table.scenes > thead th { text-align: left; padding: .4em; background: #eee; }
td { padding: .4em; }
.status { font-weight: 700; width: 4.5em; }
tr.pass .status { color: #2a7a2a; }
tr.fail .status { color: #b00; }
tr.error .status { color: #fff; background: #b00; }
.name { font-weight: 600; font-size: 1.05em; }
.file { color: #666; font-size: .9em; word-break: break-all; }
ul.msgs { margin: .3em 0; padding-left: 1.2em; color: #b00; }
table.metrics { border-collapse: collapse; margin-top: .3em; font-size: .9em; }
table.metrics th, table.metrics td { border: 1px solid #ddd; padding: .1em .4em; text-align: left; }
figure { margin: 0; }
img { width: 240px; image-rendering: pixelated; border: 1px solid #999; background: #000; display: block; }
.missing { width: 240px; height: 60px; border: 1px dashed #999; color: #999; display: flex; align-items: center; justify-content: center; }
figcaption { font-size: .85em; color: #555; text-align: center; }
td.broken img { outline: 3px solid magenta; }
";

const SELF_CHECK: &str = "
window.addEventListener('load', function () {
  var imgs = Array.prototype.slice.call(document.images);
  var broken = imgs.filter(function (i) { return !(i.complete && i.naturalWidth > 0); });
  broken.forEach(function (i) { i.parentNode.parentNode.parentNode.classList.add('broken'); });
  var out = document.getElementById('selfcheck');
  out.textContent = broken.length
    ? broken.length + ' of ' + imgs.length + ' images failed to load'
    : 'all ' + imgs.length + ' images loaded';
  if (broken.length) { out.className = 'bad'; }
  out.setAttribute('data-images', imgs.length);
  out.setAttribute('data-broken', broken.length);
  out.setAttribute('data-done', '1');
});
";

/// The HTML text of `index.html`.
pub fn html(run: &Run) -> String {
    let s = &run.summary;
    let mut h = String::new();
    let title = format!("ambit regress: {}", run.suite.display());
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<h1>{}</h1>\n",
        escape(&title),
        escape(&title)
    );
    let mut meta = vec![
        format!("device {}", run.device),
        format!("{:.1} s", run.seconds),
    ];
    if let Some(f) = &run.filter {
        meta.push(format!("filter {f}"));
    }
    if let Some(sh) = &run.shard {
        meta.push(format!("shard {sh}"));
    }
    if run.update {
        meta.push("--update".into());
    }
    if run.reference {
        meta.push("--reference".into());
    }
    let _ = writeln!(h, "<p class=\"meta\">{}</p>", escape(&meta.join(" · ")));
    let _ = writeln!(
        h,
        "<p id=\"summary\" data-total=\"{}\" data-passed=\"{}\" data-failed=\"{}\" data-errors=\"{}\" data-added=\"{}\" data-updated=\"{}\">\
<span class=\"total\">{} scenes</span><span class=\"passed\">{} passed</span><span class=\"failed\">{} failed</span><span class=\"errors\">{} errors</span>{}</p>",
        s.total, s.passed, s.failed, s.errors, s.added, s.updated,
        s.total, s.passed, s.failed, s.errors,
        if run.update {
            format!("<span class=\"updated\">{} goldens added, {} updated</span>", s.added, s.updated)
        } else {
            String::new()
        }
    );
    h.push_str("<p id=\"selfcheck\">checking images…</p>\n");
    h.push_str("<table class=\"scenes\">\n<thead><tr><th>status</th><th>scene</th><th>golden</th><th>new</th><th>difference</th>");
    if run.reference {
        h.push_str("<th>CPU reference</th><th>vs reference</th>");
    }
    h.push_str("</tr></thead>\n<tbody>\n");
    // Failures first: errors, failures, passes, each by name.
    let mut rows: Vec<&SceneResult> = run.scenes.iter().collect();
    rows.sort_by(|a, b| (a.status, &a.name).cmp(&(b.status, &b.name)));
    for r in rows {
        let class = match r.status {
            Status::Pass => "pass",
            Status::Fail => "fail",
            Status::Error => "error",
        };
        let _ = write!(
            h,
            "<tr class=\"{class}\" id=\"scene-{}\"><td class=\"status\">{}</td><td class=\"info\"><div class=\"name\">{}</div><div class=\"file\">{}</div>",
            escape(&r.name),
            r.status.label(),
            escape(&r.name),
            escape(&r.scene.display().to_string())
        );
        if r.width > 0 {
            let _ = write!(
                h,
                "<div>{}×{}, {:.1} ms, tolerance {}/255, max fraction {}, min PSNR {} dB</div>",
                r.width,
                r.height,
                r.render_ms,
                r.policy.tolerance,
                r.policy.max_fraction,
                r.policy.min_psnr
            );
        }
        match r.update {
            Some(Update::Added) => h.push_str("<div>golden added</div>"),
            Some(Update::Updated) => h.push_str("<div>golden updated</div>"),
            None => {}
        }
        if !r.messages.is_empty() {
            h.push_str("<ul class=\"msgs\">");
            for m in &r.messages {
                let _ = write!(h, "<li>{}</li>", escape(m));
            }
            h.push_str("</ul>");
        }
        let rows: Vec<String> = [
            ("PNG", &r.golden),
            ("EXR", &r.exr),
            ("reference", &r.reference),
        ]
        .iter()
        .filter_map(|(w, m)| m.as_ref().map(|m| metrics_html(w, m)))
        .collect();
        if !rows.is_empty() {
            let _ = write!(
                h,
                "<table class=\"metrics\"><tr><th></th><th>max error (codes)</th><th>PSNR</th><th>pixels over</th><th></th></tr>{}</table>",
                rows.concat()
            );
        }
        h.push_str("</td>");
        let i = &r.images;
        h.push_str(&image_cell(i.golden.as_deref(), "golden"));
        h.push_str(&image_cell(i.new.as_deref(), "new"));
        h.push_str(&image_cell(i.diff.as_deref(), "difference"));
        if run.reference {
            h.push_str(&image_cell(i.reference.as_deref(), "CPU reference"));
            h.push_str(&image_cell(i.reference_diff.as_deref(), "new vs reference"));
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</tbody>\n</table>\n<p class=\"meta\">Difference heat-map: largest channel error in 8-bit sRGB codes, black 0 → blue 2 → green 4 → yellow 6 → red ≥ 8; magenta = non-finite or missing.</p>\n");
    let _ = write!(h, "<script>{SELF_CHECK}</script>\n</body>\n</html>\n");
    h
}

/// Writes `DIR/index.html` (the images must already be in `DIR/images/`).
pub fn write_html(dir: &Path, run: &Run) -> Result<(), WriteError> {
    crate::atomic::write(&dir.join("index.html"), html(run).as_bytes())
}

/// The JUnit XML text (`--junit`): one `testcase` per scene; failures as `<failure>`,
/// scenes that could not be loaded or rendered as `<error>`.
pub fn junit(run: &Run) -> String {
    let s = &run.summary;
    let suite_name = run
        .suite
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| run.suite.display().to_string());
    let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        x,
        "<testsuites name=\"ambit regress\" tests=\"{}\" failures=\"{}\" errors=\"{}\" time=\"{:.3}\">",
        s.total, s.failed, s.errors, run.seconds
    );
    let _ = writeln!(
        x,
        "  <testsuite name=\"{}\" tests=\"{}\" failures=\"{}\" errors=\"{}\" skipped=\"0\" time=\"{:.3}\">",
        escape(&suite_name),
        s.total,
        s.failed,
        s.errors,
        run.seconds
    );
    for r in &run.scenes {
        let _ = write!(
            x,
            "    <testcase classname=\"ambit.regress.{}\" name=\"{}\" file=\"{}\" time=\"{:.3}\">",
            escape(&suite_name),
            escape(&r.name),
            escape(&r.scene.display().to_string()),
            r.render_ms / 1e3
        );
        let body = r.messages.join("\n");
        let first = r.messages.first().cloned().unwrap_or_default();
        match r.status {
            Status::Pass => {}
            Status::Fail => {
                let _ = write!(
                    x,
                    "\n      <failure message=\"{}\" type=\"regression\">{}</failure>",
                    escape(&first),
                    escape(&body)
                );
            }
            Status::Error => {
                let _ = write!(
                    x,
                    "\n      <error message=\"{}\" type=\"broken\">{}</error>",
                    escape(&first),
                    escape(&body)
                );
            }
        }
        if let Some(g) = &r.golden {
            let _ = write!(
                x,
                "\n      <system-out>{}</system-out>",
                escape(&metrics_line(g))
            );
        }
        x.push_str(if r.status == Status::Pass && r.golden.is_none() {
            "</testcase>\n"
        } else {
            "\n    </testcase>\n"
        });
    }
    x.push_str("  </testsuite>\n</testsuites>\n");
    x
}

/// Where the images of scene `name` go inside a report folder, relative to it.
pub fn image_path(name: &str, kind: &str) -> String {
    format!("images/{name}.{kind}.png")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_metrics_row_shows_the_psnr_to_two_decimals_or_identical() {
        use crate::compare::{compare, Tolerance};
        use crate::frame::Frame;
        use glam::Vec4;
        let expected = Frame::filled(4, 2, Vec4::new(0.5, 0.5, 0.5, 1.0));
        let same = compare(&expected, &expected, &Tolerance::default(), None).unwrap();
        assert!(metrics_html("golden", &same).contains("<td>∞ (identical)</td>"));
        // One pixel's red 51 codes off (0.2 of the peak) in 8 pixels × 3 channels: mean
        // squared error 0.04 / 24, PSNR 10·log10(24 / 0.04) = 27.78 dB.
        let mut actual = expected.clone();
        let codes = |v: f32| crate::color::encode_srgb8(v) as f64;
        let mut red = 0.5f32;
        while codes(red) < codes(0.5) + 51.0 {
            red += 1e-4;
        }
        actual.pixels[3].x = red;
        let r = compare(&actual, &expected, &Tolerance::default(), None).unwrap();
        assert_eq!(codes(red) - codes(0.5), 51.0);
        let want = 10.0 * (24.0f64 / 0.04).log10();
        assert!((r.psnr_db - want).abs() < 1e-9, "{} vs {want}", r.psnr_db);
        assert!(
            metrics_html("golden", &r).contains("<td>27.78 dB</td>"),
            "{}",
            metrics_html("golden", &r)
        );
    }

    #[test]
    fn escapes_markup_and_drops_control_characters() {
        assert_eq!(escape("a<b>&\"c'\u{1}"), "a&lt;b&gt;&amp;&quot;c&#39;");
    }
}
