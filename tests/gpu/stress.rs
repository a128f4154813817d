//! The named stress suite: one case per hard situation, each rendered on the GPU (validation
//! required) and by the CPU reference, checked against a closed form or a limit written here
//! from conventions.md, and never a NaN or an Inf in any output (frame, PNG bytes, EXR, probe,
//! fit). Every case prints `| name | expected | GPU deviation | CPU deviation |`; the table is in
//! the README.
//!
//! Most render cases look straight down (orthographic, `ω_r = +Y`) at the built-in plane
//! (`n = +Y`), so pixel `(i, j)` of a `W × H` image shows the world point
//! `x = ((2(i+½)/W − 1)·hw, 0, (2(j+½)/H − 1)·hh)` and for a directional light
//! `ω_r·r = d_y`: the closed forms below need nothing else.

use crate::common;

use std::f64::consts::PI;
use std::sync::Arc;

use ambit::frame::Frame;
use ambit::lighting::fit::{fit, FitOptions};
use ambit::lighting::image::cubemap::{self, Cubemap};
use ambit::lighting::{AmbientKind, AmbientModel};
use ambit::lighting::{Environment, Procedural};
use ambit::render::irradiance::{read_cube, FilterMode, IrradianceFilter};
use ambit::render::probe::AmbientProbe;
use ambit::render::{FrameOptions, Renderer, ShaderSelection, TargetFormat};
use ambit::scene::parse_scene;
use ambit::scene::{Ambient, Scene};
use glam::{DVec3, Vec3};

const W: u32 = 32;
const H: u32 = 32;
const HALF: f64 = 1.0;

/// A top-down orthographic view of a 4 m plane with `material`, plus `extra` (lights, ambient).
fn top_down(material: &str, extra: &str) -> String {
    format!(
        r#"
[output]
width = {W}
height = {H}
background = [0.1, 0.2, 0.3]
[camera]
projection = "orthographic"
position = [0.0, 5.0, 0.0]
target = [0.0, 0.0, 0.0]
up = [0.0, 0.0, -1.0]
half_height = {HALF:?}
[[objects]]
mesh = "plane"
scale = 2.0
[objects.material]
{material}
{extra}
"#
    )
}

/// World point of pixel `(i, j)` of [`top_down`].
fn plane_point(i: u32, j: u32) -> DVec3 {
    let hw = HALF * W as f64 / H as f64;
    DVec3::new(
        (2.0 * (i as f64 + 0.5) / W as f64 - 1.0) * hw,
        0.0,
        (2.0 * (j as f64 + 0.5) / H as f64 - 1.0) * HALF,
    )
}

fn scene(text: &str) -> Scene {
    parse_scene(text, "stress.toml".as_ref(), ".".as_ref())
        .and_then(|d| d.resolve())
        .unwrap_or_else(|e| panic!("{e}"))
}

/// One row of the README table.
struct Row {
    name: &'static str,
    expected: String,
    gpu: f64,
    cpu: f64,
}

fn print_row(r: &Row) {
    eprintln!(
        "| {} | {} | {:.1e} | {:.1e} |",
        r.name, r.expected, r.gpu, r.cpu
    );
}

/// Every channel of every pixel finite, and the PNG bytes and EXR of the frame written and
/// read back finite.
fn assert_finite(name: &str, what: &str, frame: &Frame) {
    let bad = frame
        .pixels
        .iter()
        .position(|p| !p.is_finite())
        .map(|k| (k as u32 % frame.width, k as u32 / frame.width));
    assert!(
        bad.is_none(),
        "{name}: {what} has a non-finite pixel at {bad:?}"
    );
    let _ = frame.to_srgb8();
    // A folder per call: the tests calling this run in parallel threads.
    let dir = ambit::testdata::Scratch::new(&format!("stress-{name}-{what}"));
    let exr = dir.join("frame.exr");
    frame.save_exr(&exr).unwrap();
    let back = Frame::load(&exr).unwrap();
    assert!(
        back.pixels.iter().all(|p| p.is_finite()),
        "{name}: {what} EXR"
    );
}

type Expect = Box<dyn Fn(u32, u32) -> Option<DVec3>>;

/// Renders `scene` on both renderers and returns the largest deviation of each from
/// `expected` (relative to `max(|expected|, floor)`) over the pixels where it is `Some`.
fn check_render(
    renderer: &mut Renderer,
    name: &'static str,
    scene: &Scene,
    expected: &Expect,
    floor: f64,
) -> (f64, f64) {
    let gpu = renderer
        .render(scene)
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    let cpu = ambit::reference::render(scene, &Default::default())
        .unwrap_or_else(|e| panic!("{name}: {e}"))
        .frame;
    assert_finite(name, "gpu", &gpu);
    assert_finite(name, "cpu", &cpu);
    let (mut dg, mut dc, mut checked) = (0.0f64, 0.0f64, 0);
    for j in 0..scene.height {
        for i in 0..scene.width {
            let Some(e) = expected(i, j) else { continue };
            let scale = e.abs().max(DVec3::splat(floor));
            let dev =
                |f: &Frame| ((f.at(i, j).truncate().as_dvec3() - e).abs() / scale).max_element();
            dg = dg.max(dev(&gpu));
            dc = dc.max(dev(&cpu));
            checked += 1;
        }
    }
    assert!(checked > 0, "{name}: nothing checked");
    (dg, dc)
}

/// A directional light's closed form on the top-down plane: `l (m_D d_y⁺ + m_S lobe(d_y))`
/// plus `ambient`, with `lobe(s) = s^γ` for `s > 0`, 0 otherwise.
fn directional_closed_form(l: f64, d: DVec3, m_d: f64, m_s: f64, gamma: f64, ambient: f64) -> f64 {
    let d = d.normalize();
    let s = d.y.clamp(0.0, 1.0);
    let lobe = if s > 0.0 { s.powf(gamma) } else { 0.0 };
    l * (m_d * d.y.max(0.0) + m_s * lobe) + ambient
}

/// Point/spot closed form on the plane at `x` (n = ω_r = +Y): `l (g/|p−x|)^β cone (m_D d_y⁺ +
/// m_S lobe(d_y))` with `cone` the spot ramp (or 1).
#[allow(clippy::too_many_arguments)]
fn local_closed_form(
    x: DVec3,
    p: DVec3,
    l: f64,
    g: f64,
    beta: f64,
    spot: Option<(DVec3, f64, f64)>,
    m_d: f64,
    m_s: f64,
    gamma: f64,
) -> f64 {
    let to = p - x;
    let dist = to.length();
    let d = to / dist;
    let mut li = l * (g / dist).powf(beta);
    if let Some((axis, c_in, c_out)) = spot {
        li *= (((-d).dot(axis.normalize()) - c_out) / (c_in - c_out)).clamp(0.0, 1.0);
    }
    let s = d.y.clamp(0.0, 1.0);
    let lobe = if s > 0.0 { s.powf(gamma) } else { 0.0 };
    li * (m_d * d.y.max(0.0) + m_s * lobe)
}

const MAT: &str = "diffuse = [0.8, 0.8, 0.8]\nspecular = [0.5, 0.5, 0.5]\nshininess = 8.0";
const AMB: &str = "[ambient]\nmodel = \"constant\"\ncolor = [0.1, 0.1, 0.1]";

fn point_light(p: DVec3, color: f64, g: f64, beta: f64) -> String {
    format!(
        "[[lights]]\ntype = \"point\"\ncolor = [{color:?}, {color:?}, {color:?}]\nposition = [{:?}, {:?}, {:?}]\ndistance = {g:?}\ndecay = {beta:?}\n",
        p.x, p.y, p.z
    )
}

fn spot_light(p: DVec3, axis: DVec3, inner: f64, outer: f64) -> String {
    format!(
        "[[lights]]\ntype = \"spot\"\ncolor = [2.0, 2.0, 2.0]\nposition = [{:?}, {:?}, {:?}]\ndirection = [{:?}, {:?}, {:?}]\ndistance = 1.0\ndecay = 2.0\ncone_inner = {inner:?}\ncone_outer = {outer:?}\n",
        p.x, p.y, p.z, axis.x, axis.y, axis.z
    )
}

fn directional(d: [f64; 3], color: f64) -> String {
    format!(
        "[[lights]]\ntype = \"directional\"\ncolor = [{color:?}, {color:?}, {color:?}]\ndirection = [{:?}, {:?}, {:?}]\n",
        d[0], d[1], d[2]
    )
}

/// The render cases: (name, expected as text, scene, expected per pixel, floor, tolerance).
fn render_cases() -> Vec<(&'static str, String, Scene, Expect, f64, f64)> {
    let mut cases: Vec<(&'static str, String, Scene, Expect, f64, f64)> = Vec::new();
    let uniform = |v: f64| -> Expect { Box::new(move |_, _| Some(DVec3::splat(v))) };
    // Off the pixel grid, so no pixel centre is exactly at the light.
    let p0 = DVec3::new(0.3125 + 1.0 / 96.0, 0.0, 0.1875 + 1.0 / 96.0);

    // Lights on the surface, 1e-8 above it, and 1e6 away.
    cases.push((
        "point light on the surface",
        "m_A·l_A = 0.08 (d·n = ω_r·r = 0)".into(),
        scene(&top_down(
            MAT,
            &format!("{}{AMB}", point_light(p0, 5.0, 1.0, 2.0)),
        )),
        uniform(0.08),
        1e-3,
        1e-5,
    ));
    let p1 = p0 + DVec3::new(0.0, 1e-8, 0.0);
    cases.push((
        "point light 1e-8 above the surface",
        "l (g/r)^β m_D d_y + m_A l_A".into(),
        scene(&top_down(
            MAT,
            &format!("{}{AMB}", point_light(p1, 5.0, 1.0, 2.0)),
        )),
        Box::new(move |i, j| {
            let x = plane_point(i, j);
            Some(DVec3::splat(
                local_closed_form(x, p1, 5.0, 1.0, 2.0, None, 0.8, 0.5, 8.0) + 0.08,
            ))
        }),
        1e-3,
        1e-4,
    ));
    let far = DVec3::new(0.2, 1e6, -0.1);
    cases.push((
        "point light 1e6 away (l = 1e12)",
        "≈ m_D + m_S = 1.3".into(),
        scene(&top_down(MAT, &point_light(far, 1e12, 1.0, 2.0))),
        Box::new(move |i, j| {
            Some(DVec3::splat(local_closed_form(
                plane_point(i, j),
                far,
                1e12,
                1.0,
                2.0,
                None,
                0.8,
                0.5,
                8.0,
            )))
        }),
        1e-3,
        1e-5,
    ));
    cases.push((
        "spot light on the surface",
        "m_A·l_A = 0.08 (outside the cone)".into(),
        scene(&top_down(
            MAT,
            &format!(
                "{}{AMB}",
                spot_light(p0, DVec3::new(0.0, -1.0, 0.0), 20.0, 40.0)
            ),
        )),
        uniform(0.08),
        1e-3,
        1e-5,
    ));
    let s1 = DVec3::new(-0.6, 1e-8, 0.1);
    let axis1 = DVec3::new(1.0, -1e-7, 0.3);
    let (ci1, co1) = ((20f64).to_radians().cos(), (45f64).to_radians().cos());
    cases.push((
        "spot light 1e-8 above the surface, grazing axis",
        "l (g/r)^β cone m_D d_y".into(),
        scene(&top_down(MAT, &spot_light(s1, axis1, 20.0, 45.0))),
        Box::new(move |i, j| {
            let x = plane_point(i, j);
            // Skip the pixels where the ramp is within f32 rounding of an end.
            Some(DVec3::splat(local_closed_form(
                x,
                s1,
                2.0,
                1.0,
                2.0,
                Some((axis1, ci1 as f32 as f64, co1 as f32 as f64)),
                0.8,
                0.5,
                8.0,
            )))
        }),
        1e-3,
        1e-3,
    ));
    // g and β extremes.
    let lamp = DVec3::new(0.1, 1.0, -0.2);
    for (name, color, g, beta, note) in [
        ("β = 0 (no decay)", 1.0, 1.0, 0.0, "l (m_D d_y + m_S d_y^γ)"),
        (
            "g = 1e-3, β = 8, l = 1e22",
            1e22,
            1e-3,
            8.0,
            "l (g/r)^8 (…) ≈ 1e-2/r^8",
        ),
        ("g = 1e3, β = 0.25", 1.0, 1e3, 0.25, "l (1e3/r)^0.25 (…)"),
        (
            "β = 40, g = 0.5, l = 1e12",
            1e12,
            0.5,
            40.0,
            "l (0.5/r)^40 (…)",
        ),
    ] {
        cases.push((
            name,
            note.into(),
            scene(&top_down(MAT, &point_light(lamp, color, g, beta))),
            Box::new(move |i, j| {
                Some(DVec3::splat(local_closed_form(
                    plane_point(i, j),
                    lamp,
                    color,
                    g,
                    beta,
                    None,
                    0.8,
                    0.5,
                    8.0,
                )))
            }),
            1e-3,
            // (g/r)^40 amplifies f32 error in r forty times.
            if beta > 10.0 { 2e-5 * beta } else { 1e-5 },
        ));
    }
    // Spot cones: inner ≈ outer (1e-6° apart) is a hard edge at 30°; outer near 90°.
    let top = DVec3::new(0.0, 1.0, 0.0);
    let edge = 30f64.to_radians();
    cases.push((
        "spot inner = 30°, outer = 30.000001°",
        "hard edge: 2 (g/r)^2 m_D d_y inside 30°, 0 outside".into(),
        scene(&top_down(
            "diffuse = [0.8, 0.8, 0.8]",
            &spot_light(top, DVec3::NEG_Y, 30.0, 30.000001),
        )),
        Box::new(move |i, j| {
            let x = plane_point(i, j);
            let angle = (x - top).normalize().dot(DVec3::NEG_Y).acos();
            if (angle - edge).abs() < 1e-3 {
                return None;
            }
            let inside = if angle < edge { 1.0 } else { 0.0 };
            Some(DVec3::splat(
                inside * local_closed_form(x, top, 2.0, 1.0, 2.0, None, 0.8, 0.0, 1.0),
            ))
        }),
        1e-3,
        1e-5,
    ));
    let low = DVec3::new(0.0, 0.05, 0.0);
    let (ci2, co2) = (60f64.to_radians().cos(), 89.9999f64.to_radians().cos());
    cases.push((
        "spot inner = 60°, outer = 89.9999°",
        "l (g/r)^2 ramp m_D d_y".into(),
        scene(&top_down(
            "diffuse = [0.8, 0.8, 0.8]",
            &spot_light(low, DVec3::NEG_Y, 60.0, 89.9999),
        )),
        Box::new(move |i, j| {
            Some(DVec3::splat(local_closed_form(
                plane_point(i, j),
                low,
                2.0,
                1.0,
                2.0,
                Some((DVec3::NEG_Y, ci2 as f32 as f64, co2 as f32 as f64)),
                0.8,
                0.0,
                1.0,
            )))
        }),
        1e-3,
        1e-4,
    ));
    // Phong exponents.
    let d = [0.3, 1.0, 0.2];
    for (name, gamma, dir, note) in [
        (
            "Phong γ = 0",
            0.0,
            d,
            "l (m_D d_y + m_S) (lobe = 1 where ω_r·r > 0)",
        ),
        (
            "Phong γ = 0, light below",
            0.0,
            [0.3, -1.0, 0.2],
            "m_A l_A (lobe = 0 where ω_r·r < 0)",
        ),
        ("Phong γ = 1e-6", 1e-6, d, "l (m_D d_y + m_S d_y^1e-6)"),
        (
            "Phong γ = 1e6, mirror direction",
            1e6,
            [0.0, 1.0, 0.0],
            "l (m_D + m_S): 1^γ = 1",
        ),
        (
            "Phong γ = 1e6, off mirror",
            1e6,
            d,
            "l m_D d_y: 0.95^1e6 = 0",
        ),
        (
            "grazing light (d_y = 1e-6)",
            32.0,
            [1.0, 1e-6, 0.0],
            "l m_D 1e-6 + m_A l_A",
        ),
        (
            "tiny direction [0, 1e-30, 0]",
            8.0,
            [0.0, 1e-30, 0.0],
            "l (m_D + m_S)",
        ),
        (
            "huge direction [1e30, 1e30, 0]",
            8.0,
            [1e30, 1e30, 0.0],
            "l (m_D + m_S/16)/√2…",
        ),
    ] {
        let mat =
            format!("diffuse = [0.8, 0.8, 0.8]\nspecular = [0.5, 0.5, 0.5]\nshininess = {gamma:?}");
        let v = directional_closed_form(2.0, DVec3::from_array(dir), 0.8, 0.5, gamma, 0.08);
        cases.push((
            name,
            format!("{note} = {v:.6}"),
            scene(&top_down(&mat, &format!("{}{AMB}", directional(dir, 2.0)))),
            uniform(v),
            1e-3,
            1e-5,
        ));
    }
    // Grazing view: the camera looks along the plane at 1e-3 rad (ortho, ω_r = −forward).
    let grazing_view = format!(
        r#"
[output]
width = {W}
height = {H}
[camera]
projection = "orthographic"
position = [0.0, 0.02, 10.0]
target = [0.0, 0.0, -10.0]
half_height = 0.01
[[objects]]
mesh = "plane"
scale = 25.0
[objects.material]
diffuse = [0.8, 0.8, 0.8]
specular = [0.5, 0.5, 0.5]
shininess = 1.0
{}
"#,
        directional([0.0, 1.0, 0.0], 1.0)
    );
    let w_r = DVec3::new(0.0, 0.02, 20.0).normalize();
    let v = 0.8 + 0.5 * w_r.y;
    cases.push((
        "grazing view (1e-3 rad)",
        format!("m_D + m_S ω_r·y = {v:.6}"),
        scene(&grazing_view),
        uniform(v),
        1e-3,
        1e-5,
    ));
    // HDR extremes.
    let v = directional_closed_form(1e6, DVec3::from_array(d), 0.8, 0.5, 8.0, 0.0);
    cases.push((
        "light colour 1e6",
        format!("{v:.6e}"),
        scene(&top_down(MAT, &directional(d, 1e6))),
        uniform(v),
        1e-3,
        1e-5,
    ));
    let v = 1e38 * 0.8 + 1e38 * 0.5;
    cases.push((
        "near the RGBA32F limit (1.3e38)",
        format!("{v:.3e} (f32 max 3.4e38)"),
        scene(&top_down(MAT, &directional([0.0, 1.0, 0.0], 1e38))),
        uniform(v),
        1e-3,
        1e-5,
    ));
    // SH ringing: l_A = 0.1 + 0.5 (3z² − 1) is −0.4 at the plane's normal (z = 0): clamps to 0.
    let sh = "[ambient]\nmodel = \"sh9\"\ncoefficients = [[0.1, 0.1, 0.1], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.5, 0.5, 0.5]]";
    cases.push((
        "SH9 ringing negative (−0.4) clamps",
        "0 (emission 0)".into(),
        scene(&top_down("diffuse = [0.8, 0.8, 0.8]", sh)),
        uniform(0.0),
        1e-3,
        1e-6,
    ));
    cases
}

#[test]
fn stress_renders_match_closed_forms_on_gpu_and_reference() {
    let cases = render_cases();
    let mut rows = Vec::new();
    common::with_gpu(|gpu| {
        let mut renderer = Renderer::new(gpu).unwrap();
        for (name, expected, scene, f, floor, tol) in &cases {
            let (g, c) = check_render(&mut renderer, name, scene, f, *floor);
            let row = Row {
                name,
                expected: expected.clone(),
                gpu: g,
                cpu: c,
            };
            print_row(&row);
            rows.push((row, *tol));
        }
    });
    let failed: Vec<String> = rows
        .iter()
        .filter(|(r, tol)| !(r.gpu <= *tol && r.cpu <= *tol))
        .map(|(r, tol)| format!("{}: GPU {:e}, CPU {:e} > {tol:e}", r.name, r.gpu, r.cpu))
        .collect();
    assert!(failed.is_empty(), "{}", failed.join("\n"));
}

/// Two lights of 3e38 sum past f32's range: the frame must saturate at f32::MAX, not Inf.
/// Needs the forward pass to clamp (see the README: "HDR range"); the reference already does.
#[test]
fn radiance_past_f32_saturates_instead_of_inf() {
    let text = top_down(
        "diffuse = [1.0, 1.0, 1.0]",
        &format!(
            "{}{}",
            directional([0.0, 1.0, 0.0], 3e38),
            directional([0.0, 1.0, 0.0], 3e38)
        ),
    );
    let s = scene(&text);
    let expected: Expect = Box::new(|_, _| Some(DVec3::splat(f32::MAX as f64)));
    common::with_gpu(|gpu| {
        let mut renderer = Renderer::new(gpu).unwrap();
        let (g, c) = check_render(&mut renderer, "saturation", &s, &expected, 1.0);
        assert!(g < 1e-6 && c < 1e-6, "{g} {c}");
    });
}

/// The six-direction model on a cube whose faces are exactly on the axes (and, rotated by
/// 180°, with ±0 and 1e-8 components): every visible face shows exactly its axis colour × m_A.
#[test]
fn six_direction_on_axis_normals_and_signed_zeros() {
    let lecture = AmbientModel::lecture_six_direction();
    let AmbientModel::SixDirection(c) = lecture else {
        unreachable!()
    };
    let mut worst = (0.0f64, 0.0f64);
    common::with_gpu(|gpu| {
        let mut renderer = Renderer::new(gpu).unwrap();
        for rotation in [
            "[0.0, 0.0, 0.0]",
            "[0.0, 180.0, 0.0]",
            "[180.0, 0.0, 180.0]",
        ] {
            let text = format!(
                r#"
[output]
width = 48
height = 48
[camera]
projection = "orthographic"
position = [4.0, 4.0, 4.0]
target = [0.0, 0.0, 0.0]
half_height = 1.2
[[objects]]
mesh = "cube"
rotation_degrees = {rotation}
[objects.material]
diffuse = [0.5, 0.5, 0.5]
[ambient]
model = "six_direction"
preset = "lecture"
"#
            );
            let s = scene(&text);
            let gpu_frame = renderer.render(&s).unwrap();
            let cpu = ambit::reference::render(&s, &Default::default())
                .unwrap()
                .frame;
            assert_finite("six", "gpu", &gpu_frame);
            assert_finite("six", "cpu", &cpu);
            // Visible faces: +X, +Y, +Z. Each covered pixel is one of their colours × 0.5.
            let allowed = [c[0], c[2], c[4]].map(|v| v.as_dvec3() * 0.5);
            let mut seen = [false; 3];
            for (k, (g, r)) in gpu_frame.pixels.iter().zip(&cpu.pixels).enumerate() {
                if r.w == 0.0 || g.w == 0.0 {
                    continue;
                }
                // Silhouette pixels between two faces may be either; take the nearest colour.
                let nearest = |p: DVec3| {
                    (0..3)
                        .map(|f| ((p - allowed[f]).abs().max_element(), f))
                        .min_by(|a, b| a.0.total_cmp(&b.0))
                        .unwrap()
                };
                let (eg, fg) = nearest(g.truncate().as_dvec3());
                let (ec, fc) = nearest(r.truncate().as_dvec3());
                assert_eq!(fg, fc, "pixel {k}: GPU and reference see different faces");
                seen[fg] = true;
                worst.0 = worst.0.max(eg / allowed[fg].max_element());
                worst.1 = worst.1.max(ec / allowed[fc].max_element());
            }
            assert_eq!(seen, [true; 3], "rotation {rotation}");
        }
    });
    print_row(&Row {
        name: "six-direction on axis normals, ±0, 1e-8",
        expected: "c_axis · m_A per face".into(),
        gpu: worst.0,
        cpu: worst.1,
    });
    assert!(worst.0 < 1e-6 && worst.1 < 1e-6, "{worst:?}");
}

/// Unit normal of probe pixel (i, j) of a `w × w/2` equirect.
fn probe_dir(i: u32, j: u32, w: u32) -> DVec3 {
    ambit::lighting::image::equirect::Equirect::pixel_dir_of(w, w / 2, i, j)
}

/// SH ringing over the whole sphere, and the cubemap model across seams and near corners,
/// in the probe pass (GPU) and the CPU evaluation, against closed forms.
#[test]
fn probes_clamp_sh_ringing_and_stay_continuous_across_cube_seams() {
    // SH9: l_A = 0.1 + 0.5 (3z² − 1) + 0.3 x: negative on a wide band around z = 0.
    let mut coeffs = [Vec3::ZERO; 9];
    coeffs[0] = Vec3::splat(0.1);
    coeffs[1] = Vec3::splat(0.3);
    coeffs[8] = Vec3::splat(0.5);
    let sh = AmbientModel::Sh9(coeffs);
    let sh_exact = |n: DVec3| (0.1 + 0.5 * (3.0 * n.z * n.z - 1.0) + 0.3 * n.x).max(0.0);
    // Cubemap: the exact irradiance of a sky/ground split (closed form g + (s−g)(1+y)/2),
    // resolution 32, probed at W = 36 so that columns 4, 13, 22 and 31 lie on the vertical
    // seams (u = 1/8, 3/8, 5/8, 7/8).
    let (sky, ground) = (DVec3::new(0.9, 0.7, 0.5), DVec3::new(0.1, 0.2, 0.3));
    let env = Procedural::SkyGround {
        sky: sky.as_vec3(),
        ground: ground.as_vec3(),
        up: Vec3::Y,
    }
    .environment(32);
    let cube = ambit::lighting::irradiance::irradiance_cubemap(&env, 32);
    let cube_model = AmbientModel::Cubemap(Arc::new(cube.clone()));
    let w = 36;
    let (sh_frame, cube_frame) = common::with_gpu(|gpu| {
        let probe = AmbientProbe::new(gpu).unwrap();
        (
            probe.render(gpu, &sh, w).unwrap(),
            probe.render(gpu, &cube_model, w).unwrap(),
        )
    });
    assert_finite("probe", "sh", &sh_frame);
    assert_finite("probe", "cube", &cube_frame);
    let (mut sh_g, mut sh_c, mut negative) = (0.0f64, 0.0f64, 0);
    let (mut cu_g, mut cu_c, mut seam_jump) = (0.0f64, 0.0f64, 0.0f64);
    for j in 0..w / 2 {
        for i in 0..w {
            let n = probe_dir(i, j, w);
            let e = sh_exact(n);
            if 0.1 + 0.5 * (3.0 * n.z * n.z - 1.0) + 0.3 * n.x < 0.0 {
                negative += 1;
            }
            sh_g = sh_g.max((sh_frame.at(i, j).x as f64 - e).abs());
            sh_c = sh_c.max((sh.eval(n.as_vec3()).x as f64 - e).abs());
            let exact = ground + (sky - ground) * (0.5 * (1.0 + n.y));
            let rel = |v: DVec3| ((v - exact).abs() / exact).max_element();
            cu_g = cu_g.max(rel(cube_frame.at(i, j).truncate().as_dvec3()));
            cu_c = cu_c.max(rel(cube.sample_f64(n)));
            if i % 9 == 4 {
                // Continuity across the seam: the seam pixel lies between its neighbours.
                let (a, b, c) = (
                    cube_frame.at(i - 1, j).y,
                    cube_frame.at(i, j).y,
                    cube_frame.at(i + 1, j).y,
                );
                seam_jump = seam_jump.max((b - 0.5 * (a + c)).abs() as f64);
            }
        }
    }
    assert!(negative > 50, "the SH case must ring negative somewhere");
    print_row(&Row {
        name: "SH9 ringing over the sphere (probe)",
        expected: "max(0, 0.1 + 0.5(3z²−1) + 0.3x), abs. error".into(),
        gpu: sh_g,
        cpu: sh_c,
    });
    print_row(&Row {
        name: "cubemap 32² seams and corners (probe)",
        expected: "g + (s−g)(1+y)/2, rel. error (bilinear)".into(),
        gpu: cu_g,
        cpu: cu_c,
    });
    assert!(sh_g < 1e-6 && sh_c < 1e-6, "{sh_g} {sh_c}");
    // Bilinear interpolation of E/π between texel centres 1/16 rad apart (4.4e-2 at 8²,
    // shrinking as the texel size squared).
    assert!(cu_g < 1e-2 && cu_c < 1e-2, "{cu_g} {cu_c}");
    assert!(seam_jump < 5e-3, "seam discontinuity {seam_jump}");
}

/// An environment that is black but one texel: the filter's output is that single sample's
/// term `L ΔΩ max(0, n·ω)/π` exactly, on the GPU (exact and pyramid paths) and on the CPU;
/// every model fits to finite values; a frame lit by it matches the reference.
#[test]
fn black_environment_but_one_texel() {
    let size = 8;
    let mut cube = Cubemap::filled(size, Vec3::ZERO);
    let (face, ti, tj) = (2usize, 3u32, 4u32);
    cube.faces[face][(tj * size + ti) as usize] = Vec3::new(100.0, 50.0, 25.0);
    let env = Environment::from_cubemap(&cube);
    let omega = cubemap::texel_dir(size, face, ti, tj);
    let sa = cubemap::texel_solid_angle(size, ti, tj);
    let closed = |n: DVec3| DVec3::new(100.0, 50.0, 25.0) * (sa * n.dot(omega).max(0.0) / PI);
    let res = 5;
    let dirs = ambit::lighting::irradiance::cube_texel_dirs(res);
    let (exact, pyramid) = common::with_gpu(|gpu| {
        let filter = IrradianceFilter::new(gpu).unwrap();
        let run = |mode| {
            let c = read_cube(gpu, &filter.run_mode(gpu, &env, res, mode).unwrap()).unwrap();
            c.faces.concat()
        };
        (run(FilterMode::Exact), run(FilterMode::Pyramid))
    });
    let cpu = ambit::lighting::irradiance::irradiance_cubemap(&env, res)
        .faces
        .concat();
    let dev = |got: &[Vec3]| {
        got.iter()
            .zip(&dirs)
            .map(|(g, &n)| {
                let e = closed(n);
                ((g.as_dvec3() - e).abs().max_element()) / closed(omega).max_element()
            })
            .fold(0.0, f64::max)
    };
    let (dg, dp, dc) = (dev(&exact), dev(&pyramid), dev(&cpu));
    print_row(&Row {
        name: "black environment but one texel (filter)",
        expected: "L ΔΩ max(0, n·ω)/π (GPU: exact path; pyramid path below)".into(),
        gpu: dg.max(dp),
        cpu: dc,
    });
    assert!(dg < 1e-6 && dp < 1e-6 && dc < 1e-6, "{dg} {dp} {dc}");
    for kind in [
        AmbientKind::Constant,
        AmbientKind::Hemispheric,
        AmbientKind::Sh4,
        AmbientKind::Sh9,
        AmbientKind::SixDirection,
        AmbientKind::Cubemap,
    ] {
        let r = fit(&env, kind, &FitOptions::default()).unwrap();
        let json = serde_json::to_string(&r).unwrap();
        assert!(
            r.report.relative_rmse.is_finite()
                && r.report.max_error.is_finite()
                && !json.contains("null")
                && !json.contains("NaN"),
            "{kind:?}: {json}"
        );
    }
}

/// A sun of 1e5 radiance in an environment: the filtered irradiance at the zenith is the disc's
/// closed form `L sin²α cos θ` plus the sky, and a plane lit by it renders it.
#[test]
fn sun_of_1e5_in_an_environment() {
    let (sky, sun, alpha) = (Vec3::splat(0.2), Vec3::splat(1e5), 0.01f64);
    let env = Arc::new(
        Procedural::Sun {
            sky,
            sun,
            direction: Vec3::Y,
            angular_radius: alpha,
        }
        .environment(32),
    );
    // The +Y probe direction is the corner of four +Y face texels of an even-sized cube, all at
    // the same angle θ_c from the zenith: the seamless bilinear sample is their common value.
    let res = 8u32;
    let theta_c = cubemap::texel_dir(res, 2, 3, 3).dot(DVec3::Y).acos();
    let expect = 0.2 + (1e5 - 0.2) * alpha.sin().powi(2) * theta_c.cos();
    let text = top_down("diffuse = [0.5, 0.5, 0.5]", "");
    let mut s = scene(&text);
    s.ambient = Ambient::FilteredCubemap {
        environment: env.clone(),
        resolution: res,
    };
    let expected: Expect = Box::new(move |_, _| Some(DVec3::splat(0.5 * expect)));
    let (g, c) = common::with_gpu(|gpu| {
        let mut renderer = Renderer::new(gpu).unwrap();
        check_render(&mut renderer, "sun 1e5", &s, &expected, 1e-3)
    });
    print_row(&Row {
        name: "sun of 1e5 radiance in the environment",
        expected: format!("m_D (sky + L sin²α cos θ_c) = {:.5}", 0.5 * expect),
        gpu: g,
        cpu: c,
    });
    // The sky's own quadrature (a 32² cube: Σ max(0, n·ω)ΔΩ = π within 1.5e-3) dominates.
    assert!(g < 2e-3 && c < 2e-3, "{g} {c}");
}

/// Degenerate glTF geometry: a quad whose second triangle has zero area, with zero and NaN
/// normals: flat normals replace the broken ones and the quad shades as the plane does.
#[test]
fn degenerate_gltf_triangles_and_broken_normals() {
    let positions: [[f32; 3]; 6] = [
        [-2.0, 0.0, -2.0],
        [-2.0, 0.0, 2.0],
        [2.0, 0.0, 2.0],
        [2.0, 0.0, -2.0],
        [2.0, 0.0, -2.0],
        [-2.0, 0.0, -2.0],
    ];
    let normals: [[f32; 3]; 6] = [
        [0.0, 0.0, 0.0],
        [f32::NAN, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0],
    ];
    // Triangles: (0 1 2), (0 2 3), and a zero-area one (3 4 5) with two equal corners.
    let indices: [u16; 9] = [0, 1, 2, 0, 2, 3, 3, 4, 5];
    let mut buf = Vec::new();
    for p in positions {
        for v in p {
            buf.extend(v.to_le_bytes());
        }
    }
    for n in normals {
        for v in n {
            buf.extend(v.to_le_bytes());
        }
    }
    for i in indices {
        buf.extend(i.to_le_bytes());
    }
    let b64 = common::base64(&buf);
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],
  "nodes":[{{"mesh":0}}],
  "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"NORMAL":1}},"indices":2,
    "material":0}}]}}],
  "materials":[{{"doubleSided":true,"pbrMetallicRoughness":{{"baseColorFactor":[0.8,0.8,0.8,1],
    "metallicFactor":0.0,"roughnessFactor":1.0}}}}],
  "buffers":[{{"byteLength":{},"uri":"data:application/octet-stream;base64,{b64}"}}],
  "bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":72}},
                 {{"buffer":0,"byteOffset":72,"byteLength":72}},
                 {{"buffer":0,"byteOffset":144,"byteLength":18}}],
  "accessors":[
    {{"bufferView":0,"componentType":5126,"count":6,"type":"VEC3","min":[-2,0,-2],"max":[2,0,2]}},
    {{"bufferView":1,"componentType":5126,"count":6,"type":"VEC3"}},
    {{"bufferView":2,"componentType":5123,"count":9,"type":"SCALAR"}}]}}"#,
        buf.len()
    );
    let dir = ambit::testdata::Scratch::new("stress-gltf");
    std::fs::write(dir.join("quad.gltf"), json).unwrap();
    let d = [0.3, 1.0, 0.2];
    let text = top_down("", &directional(d, 2.0)).replace(
        "mesh = \"plane\"\nscale = 2.0\n[objects.material]\n",
        "mesh = \"quad.gltf\"\n",
    );
    let s = parse_scene(&text, &dir.join("s.toml"), &dir)
        .and_then(|d| d.resolve())
        .unwrap_or_else(|e| panic!("{e}"));
    // glTF material: m_D = 0.8, m_S = 0.04, γ = clamp((2/α² − 2)/4, 1, 1e4) = 1 (α = 1).
    let v = directional_closed_form(2.0, DVec3::from_array(d), 0.8, 0.04, 1.0, 0.0);
    let expected: Expect = Box::new(move |_, _| Some(DVec3::splat(v)));
    let (g, c) = common::with_gpu(|gpu| {
        let mut renderer = Renderer::new(gpu).unwrap();
        check_render(&mut renderer, "degenerate glTF", &s, &expected, 1e-3)
    });
    print_row(&Row {
        name: "glTF zero-area triangle, zero and NaN normals",
        expected: format!("flat normal +Y: {v:.6}"),
        gpu: g,
        cpu: c,
    });
    assert!(g < 1e-5 && c < 1e-5, "{g} {c}");
}

/// Back faces: a plane mirrored by a non-uniform negative scale (its front now faces down, the
/// camera sees its back, whose normal must turn toward the viewer) and a camera inside a
/// closed sphere (back faces culled). Both renderers of this branch draw every facing with the
/// stored normal (measured: 0.68 and 7.0 relative deviation, GPU and reference alike).
#[test]
fn back_faces_follow_the_face_rules() {
    let uniform = |v: f64| -> Expect { Box::new(move |_, _| Some(DVec3::splat(v))) };
    let d = [0.3, 1.0, 0.2];
    let mut cases: Vec<(&'static str, String, Scene, Expect, f64, f64)> = Vec::new();
    // Degenerate geometry: non-uniform, negative scale; a camera inside a closed object.
    let mut mirrored = top_down(MAT, &format!("{}{AMB}", directional(d, 2.0)));
    mirrored = mirrored.replace("scale = 2.0", "scale = [2.0, -1.0, -3.0]");
    let v = directional_closed_form(2.0, DVec3::from_array(d), 0.8, 0.5, 8.0, 0.08);
    cases.push((
        "non-uniform negative scale [2, −1, −3]",
        format!("as unscaled: {v:.6}"),
        scene(&mirrored),
        uniform(v),
        1e-3,
        1e-5,
    ));
    let inside = r#"
[output]
width = 32
height = 32
background = [0.1, 0.2, 0.3]
[camera]
projection = "perspective"
fov_y_degrees = 60.0
position = [0.0, 0.0, 0.0]
target = [0.0, 0.0, -1.0]
[[objects]]
mesh = "sphere"
scale = 2.0
[ambient]
model = "constant"
color = [1.0, 1.0, 1.0]
"#;
    cases.push((
        "camera inside a closed sphere",
        "background (back faces culled)".into(),
        scene(inside),
        Box::new(|_, _| Some(DVec3::new(0.1, 0.2, 0.3))),
        1e-3,
        1e-6,
    ));
    common::with_gpu(|gpu| {
        let mut renderer = Renderer::new(gpu).unwrap();
        for (name, _, scene, f, floor, tol) in &cases {
            let (g, c) = check_render(&mut renderer, name, scene, f, *floor);
            assert!(g <= *tol && c <= *tol, "{name}: GPU {g:e}, CPU {c:e}");
        }
    });
}

/// An RGBA16F target (what `render` picks when only a PNG is wanted) holds at most 65504:
/// lavapipe saturates there on write, and readback maps any Inf a driver writes to ±65504
/// (`half_table`, unit-tested), so the frame never holds Inf (README, "Stress suite"). A light of 1e6 (pixel 1.06e6) gives 65504 and a white PNG; a
/// light of 1e4 (pixel 1.06e4) stays within half precision (2⁻¹¹) of its closed form.
#[test]
fn values_past_the_half_float_range_saturate_in_an_rgba16f_target() {
    let d = [0.3, 1.0, 0.2];
    common::with_gpu(|gpu| {
        let mut renderer = Renderer::new(gpu).unwrap();
        let options = FrameOptions {
            selection: ShaderSelection::Specialized,
            format: TargetFormat::Rgba16F,
        };
        for (l, expected) in [
            (1e6, 65504.0),
            (
                1e4,
                directional_closed_form(1e4, DVec3::from_array(d), 0.8, 0.5, 8.0, 0.0),
            ),
        ] {
            let s = scene(&top_down(MAT, &directional(d, l)));
            renderer.render_with(&s, &options).unwrap();
            let frame = renderer.frame().unwrap();
            assert_finite("rgba16f", &format!("light {l:e}"), &frame);
            let mut worst = 0.0f64;
            for j in 0..s.height {
                for i in 0..s.width {
                    let p = frame.at(i, j).truncate().as_dvec3();
                    worst =
                        worst.max(((p - DVec3::splat(expected)).abs() / expected).max_element());
                }
            }
            eprintln!("rgba16f, light {l:e}: expected {expected:.6e}, max deviation {worst:.1e}");
            assert!(worst <= 2f64.powi(-11) + 1e-6, "light {l:e}: {worst:e}");
            let png = renderer.display_image().unwrap();
            assert!(
                png.rgb.iter().all(|&c| c == 255),
                "light {l:e}: PNG not white"
            );
        }
    });
}
