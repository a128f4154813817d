//! Environments at real size: the GPU filter sums every sample past every limit the driver has
//! (65,535 loop iterations per invocation on llvmpipe, 2²¹ nodes per node image), the
//! pyramid's exact walk equals the brute-force sum, and the pyramid cut (the fast path) stays
//! within its stated bound and within 1e-3 of the brute force. Sizes: sample counts around
//! 65,536, a 2048×1024 equirect and a 512²-face KTX 2 cube, checked against the CPU filter and
//! against closed forms (constant sky, sky/ground, a disc sun).

use crate::common;

use std::f64::consts::PI;
use std::path::PathBuf;

use ambit::lighting::image::cubemap::{self, Cubemap};
use ambit::lighting::image::equirect::Equirect;
use ambit::lighting::io;
use ambit::lighting::irradiance::{self, brute_force_many, cube_texel_dirs};
use ambit::lighting::pyramid::{Pyramid, CUT_TOLERANCE, WALK_RESOLUTION};
use ambit::lighting::{Environment, Sample};
use ambit::render::irradiance::{
    read_cube, EnvNode, FilterMode, IrradianceFilter, CHUNK, NODES_PER_IMAGE,
};
use glam::{DVec3, Vec3};

/// The cube's texels as `E/π` values in `cube_texel_dirs` order.
fn values(cube: &Cubemap) -> Vec<DVec3> {
    cube.faces
        .iter()
        .flat_map(|f| f.iter().map(|v| v.as_dvec3()))
        .collect()
}

fn gpu_filter(env: &Environment, resolution: u32, mode: FilterMode) -> Vec<DVec3> {
    common::with_gpu(|gpu| {
        let filter = IrradianceFilter::new(gpu).unwrap();
        let cube = filter.run_mode(gpu, env, resolution, mode).unwrap();
        values(&read_cube(gpu, &cube).unwrap())
    })
}

/// Largest `|a − b|` per channel relative to `|b|` (at least `floor`), over all entries.
fn max_relative(a: &[DVec3], b: &[DVec3], floor: f64) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| ((*x - *y).abs() / y.abs().max(DVec3::splat(floor))).max_element())
        .fold(0.0, f64::max)
}

/// `n` samples on a Fibonacci sphere (each `4π/n` sr), radiance varying with direction and
/// brightest at the end of the list, so a filter that drops the tail is far off.
fn fibonacci_env(n: usize) -> Environment {
    let samples = ambit::lighting::util::fibonacci_sphere(n)
        .into_iter()
        .enumerate()
        .map(|(k, dir)| Sample {
            dir,
            solid_angle: 4.0 * PI / n as f64,
            radiance: DVec3::new(0.2, 0.5, 0.3) + DVec3::new(3.0, 1.0, 2.0) * (k as f64 / n as f64),
        })
        .collect();
    Environment::from_samples(samples)
}

#[test]
fn gpu_filter_sums_every_sample_around_the_loop_limit() {
    let dirs = cube_texel_dirs(3);
    // Past the loop limit, past one chunk, and past one node image (two images, one of
    // them partial).
    let sizes = [
        65_535usize,
        65_536,
        65_537,
        131_072,
        3 * CHUNK as usize + 7,
        NODES_PER_IMAGE + 4_099,
    ];
    let envs: Vec<Environment> = sizes.iter().map(|&n| fibonacci_env(n)).collect();
    let cpu: Vec<Vec<DVec3>> = envs.iter().map(|e| brute_force_many(e, &dirs)).collect();
    let gpu: Vec<Vec<DVec3>> = common::with_gpu(|gpu| {
        let filter = IrradianceFilter::new(gpu).unwrap();
        envs.iter()
            .map(|e| {
                let cube = filter.run_mode(gpu, e, 3, FilterMode::Exact).unwrap();
                values(&read_cube(gpu, &cube).unwrap())
            })
            .collect()
    });
    for ((n, g), c) in sizes.iter().zip(&gpu).zip(&cpu) {
        let err = max_relative(g, c, 1e-6);
        eprintln!("{n} samples: GPU vs CPU max relative error {err:.2e}");
        // f32 moments summed in f32 over chunks of 16 k against f64 (measured ≤ 3e-6).
        assert!(err < 2e-5, "{n} samples: {err:e}");
    }
}

/// What the driver's loop limit does to one long loop, and to nested loops (measurement; run
/// with `--ignored`). On llvmpipe (Mesa 22.3.6) both stop after 65,535 iterations in all: the
/// limiter is one counter per invocation, shared by every loop.
#[test]
#[ignore = "measures driver behaviour; prints the result"]
fn measure_the_loop_limit() {
    let env = fibonacci_env(131_072);
    let nodes: Vec<EnvNode> = env.iter().map(|s| EnvNode::sample(&s)).collect();
    let dirs = cube_texel_dirs(2);
    let exact = brute_force_many(&env, &dirs);
    let first = Environment::from_samples(env.range(0..65_535).collect());
    let truncated = brute_force_many(&first, &dirs);
    common::with_gpu(|gpu| {
        for variant in ["default", "flat"] {
            let filter = IrradianceFilter::with_variant(gpu, variant).unwrap();
            let one = values(
                &read_cube(gpu, &filter.run_nodes(gpu, &nodes, 2, u32::MAX).unwrap()).unwrap(),
            );
            eprintln!(
                "{variant}: one dispatch of 131072: error vs all {:.3e}, vs first 65535 {:.3e}",
                max_relative(&one, &exact, 1e-6),
                max_relative(&one, &truncated, 1e-6)
            );
        }
    });
}

/// A disc of angular radius `alpha` about `axis` with radiance `excess` added on `base`,
/// as an equirect: pixels near the rim get their covered fraction from 8 × 8 sub-pixels.
fn equirect_with_disc(
    width: u32,
    height: u32,
    base: impl Fn(DVec3) -> DVec3,
    axis: DVec3,
    alpha: f64,
    excess: DVec3,
) -> Equirect {
    let pixel = PI / height as f64;
    let mut img = Equirect::from_fn(width, height, |d| base(d).as_vec3());
    for j in 0..height {
        for i in 0..width {
            let d = img.pixel_dir(i, j);
            let angle = d.dot(axis).clamp(-1.0, 1.0).acos();
            if angle > alpha + 2.0 * pixel {
                continue;
            }
            let coverage = if angle < alpha - 2.0 * pixel {
                1.0
            } else {
                let mut inside = 0.0;
                let mut total = 0.0;
                for b in 0..8 {
                    for a in 0..8 {
                        let u = (i as f64 + (a as f64 + 0.5) / 8.0) / width as f64;
                        let v = (j as f64 + (b as f64 + 0.5) / 8.0) / height as f64;
                        let w = (PI * v).sin();
                        total += w;
                        if ambit::lighting::image::equirect::uv_to_dir(u, v).dot(axis)
                            >= alpha.cos()
                        {
                            inside += w;
                        }
                    }
                }
                inside / total
            };
            img.pixels[(j * width + i) as usize] += (excess * coverage).as_vec3();
        }
    }
    img
}

/// Sky/ground `E/π` (up = +Y): `ground + (sky − ground)(1 + n_y)/2`.
fn sky_ground_exact(sky: DVec3, ground: DVec3, n: DVec3) -> DVec3 {
    ground + (sky - ground) * (0.5 * (1.0 + n.y))
}

/// A uniform disc of radiance `l`, angular radius `alpha`, at angle θ from the normal and
/// wholly above its horizon: `E/π = l sin²α cos θ`.
fn disc_exact(l: DVec3, alpha: f64, axis: DVec3, n: DVec3) -> Option<DVec3> {
    let cos_theta = n.dot(axis);
    (cos_theta.clamp(-1.0, 1.0).acos() + alpha < 0.5 * PI - 1e-9)
        .then(|| l * (alpha.sin().powi(2) * cos_theta))
}

/// Normals where the closed form holds: the output texel centres with the disc wholly above.
fn check_closed_form(
    name: &str,
    got: &[DVec3],
    dirs: &[DVec3],
    exact: impl Fn(DVec3) -> Option<DVec3>,
    tolerance: f64,
) {
    let mut worst = 0.0f64;
    let mut checked = 0;
    for (g, &n) in got.iter().zip(dirs) {
        if let Some(e) = exact(n) {
            worst = worst.max(((*g - e).abs() / e.abs().max(DVec3::splat(1e-3))).max_element());
            checked += 1;
        }
    }
    eprintln!("{name}: {checked} normals, max relative error vs closed form {worst:.2e}");
    assert!(checked > 0, "{name}: no normal to check");
    assert!(worst <= tolerance, "{name}: {worst:e} > {tolerance:e}");
}

#[test]
fn equirect_2048x1024_filters_exactly_on_the_gpu_and_matches_closed_forms() {
    let (sky, ground) = (DVec3::new(0.3, 0.45, 0.8), DVec3::new(0.25, 0.2, 0.1));
    let axis = DVec3::new(0.3, 0.9, -0.3).normalize();
    let (alpha, sun) = (0.1, DVec3::new(30.0, 27.0, 20.0));
    let img = equirect_with_disc(
        2048,
        1024,
        |d| if d.y > 0.0 { sky } else { ground },
        axis,
        alpha,
        sun,
    );
    let env = Environment::from_equirect(&img);
    assert_eq!(env.len(), 2048 * 1024);
    let res = 3;
    let dirs = cube_texel_dirs(res);
    let gpu = gpu_filter(&env, res, FilterMode::Exact);
    let cpu = brute_force_many(&env, &dirs);
    let pyramid = Pyramid::new(&env).irradiance_many(&dirs);
    let err_gpu = max_relative(&gpu, &cpu, 1e-6);
    let err_pyr = max_relative(&pyramid, &cpu, 1e-12);
    eprintln!("2048x1024: GPU vs CPU {err_gpu:.2e}, pyramid walk vs brute force {err_pyr:.2e}");
    assert!(err_gpu < 2e-5, "{err_gpu:e}");
    // f64 sums of 2 M terms in different orders.
    assert!(err_pyr < 1e-9, "{err_pyr:e}");
    // Closed form: sky/ground plus the disc where it is wholly above the horizon. The disc's
    // rim pixels are 8×8 supersampled, so its power and first moment are off by ~1e-4.
    check_closed_form(
        "2048x1024 sky/ground + disc sun (GPU)",
        &gpu,
        &dirs,
        |n| disc_exact(sun, alpha, axis, n).map(|d| d + sky_ground_exact(sky, ground, n)),
        1e-3,
    );
    // Sky/ground alone where the disc is wholly below the horizon.
    check_closed_form(
        "2048x1024 sky/ground, disc below the horizon (GPU)",
        &gpu,
        &dirs,
        |n| (n.dot(axis).acos() > 0.5 * PI + alpha).then(|| sky_ground_exact(sky, ground, n)),
        1e-5,
    );
}

#[test]
fn constant_2048x1024_equirect_filters_to_the_constant_both_ways() {
    let l = Vec3::new(0.7, 0.5, 0.25);
    let img = Equirect::from_fn(2048, 1024, |_| l);
    let env = Environment::from_equirect(&img);
    let res = 4;
    let dirs = cube_texel_dirs(res);
    for mode in [FilterMode::Exact, FilterMode::Pyramid] {
        let got = gpu_filter(&env, res, mode);
        check_closed_form(
            &format!("2048x1024 constant ({mode:?})"),
            &got,
            &dirs,
            |_| Some(l.as_dvec3()),
            // Exact: the equirect's own quadrature and f32 (measured 6.8e-7). Pyramid: the
            // clamped cosine's Jensen gap on the cells the horizon cuts, within the cut's bound
            // of 1e-3 of the mean (measured 5.7e-5).
            match mode {
                FilterMode::Exact => 1e-5,
                _ => CUT_TOLERANCE,
            },
        );
    }
}

/// A sky/ground cube with a disc: texels near the rim covered from 8 × 8 sub-texels weighted
/// by their exact solid angles.
fn cube_with_disc(
    size: u32,
    sky: DVec3,
    ground: DVec3,
    axis: DVec3,
    alpha: f64,
    sun: DVec3,
) -> Cubemap {
    let texel = 2.0 / size as f64;
    let mut cube = Cubemap::from_fn(size, |d| if d.y > 0.0 { sky } else { ground }.as_vec3());
    for face in 0..6 {
        for j in 0..size {
            for i in 0..size {
                let d = cubemap::texel_dir(size, face, i, j);
                let angle = d.dot(axis).clamp(-1.0, 1.0).acos();
                if angle > alpha + 2.0 * texel {
                    continue;
                }
                let (mut inside, mut total) = (0.0, 0.0);
                for b in 0..8 {
                    for a in 0..8 {
                        let x0 = -1.0 + texel * (i as f64 + a as f64 / 8.0);
                        let y0 = -1.0 + texel * (j as f64 + b as f64 / 8.0);
                        let h = texel / 8.0;
                        let sa = cubemap::rect_solid_angle(x0, y0, x0 + h, y0 + h);
                        let sub = cubemap::face_dir(face, x0 + h / 2.0, y0 + h / 2.0).normalize();
                        total += sa;
                        if sub.dot(axis) >= alpha.cos() {
                            inside += sa;
                        }
                    }
                }
                cube.faces[face][(j * size + i) as usize] += (sun * (inside / total)).as_vec3();
            }
        }
    }
    cube
}

#[test]
fn ktx2_cube_of_512_faces_filters_exactly_on_the_gpu_and_matches_the_cpu_filter() {
    let (sky, ground) = (DVec3::new(0.4, 0.5, 0.9), DVec3::new(0.2, 0.15, 0.1));
    let axis = DVec3::new(-0.5, 0.7, 0.4).normalize();
    let (alpha, sun) = (0.08, DVec3::new(50.0, 45.0, 40.0));
    let cube = cube_with_disc(512, sky, ground, axis, alpha, sun);
    let path: PathBuf = std::env::temp_dir().join(format!("ambit-512-{}.ktx2", std::process::id()));
    std::fs::write(&path, ambit::lighting::io::ktx::encode_ktx2_rgba32f(&cube)).unwrap();
    let loaded = io::load(&path);
    std::fs::remove_file(&path).unwrap();
    let env = loaded.unwrap().environment();
    assert_eq!(env.len(), 6 * 512 * 512);
    let res = 3;
    let dirs = cube_texel_dirs(res);
    let gpu = gpu_filter(&env, res, FilterMode::Exact);
    let cpu_filter = values(&irradiance::irradiance_cubemap(&env, res));
    let brute = brute_force_many(&env, &dirs);
    let err_gpu = max_relative(&gpu, &brute, 1e-6);
    let err_cpu = max_relative(&cpu_filter, &brute, 1e-12);
    eprintln!(
        "512² cube: GPU vs brute force {err_gpu:.2e}, CPU filter vs brute force {err_cpu:.2e}"
    );
    assert!(err_gpu < 2e-5, "{err_gpu:e}");
    // The CPU filter stores f32 texels.
    assert!(err_cpu < 1e-6, "{err_cpu:e}");
    check_closed_form(
        "512² cube sky/ground + disc sun (GPU)",
        &gpu,
        &dirs,
        |n| disc_exact(sun, alpha, axis, n).map(|d| d + sky_ground_exact(sky, ground, n)),
        1e-3,
    );
}

/// A "real" sky at 2048×1024: a gradient, high-frequency structure, and a small sun of 2·10⁴.
fn realistic_sky(width: u32, height: u32) -> Equirect {
    let axis = DVec3::new(0.6, 0.35, -0.7).normalize();
    equirect_with_disc(
        width,
        height,
        |d| {
            let stripes = 0.5 + 0.5 * (40.0 * d.x).sin() * (23.0 * d.z).cos();
            if d.y > 0.0 {
                DVec3::new(0.3, 0.5, 1.0) * (0.4 + 0.6 * d.y) + DVec3::splat(0.2 * stripes)
            } else {
                DVec3::new(0.25, 0.2, 0.12) * (1.0 + stripes)
            }
        },
        axis,
        0.0047,
        DVec3::new(2.0e4, 1.9e4, 1.7e4),
    )
}

#[test]
fn pyramid_fast_path_stays_within_its_bound_and_1e3_of_the_brute_force() {
    let env = Environment::from_equirect(&realistic_sky(2048, 1024));
    let pyramid = Pyramid::new(&env);
    let res = 16;
    let dirs = cube_texel_dirs(res);
    let exact = pyramid.irradiance_many(&dirs);
    // The exact walk against the brute force on a subset of the normals.
    let subset: Vec<DVec3> = dirs.iter().step_by(97).copied().collect();
    let walk: Vec<DVec3> = subset.iter().map(|&n| pyramid.irradiance(n)).collect();
    let err_walk = max_relative(&walk, &brute_force_many(&env, &subset), 1e-12);
    assert!(err_walk < 1e-12, "pyramid walk vs brute force {err_walk:e}");

    let cut = pyramid.cut(res);
    let mean = cut.mean;
    let (mut worst_bound, mut worst_err, mut worst_rel) = (0.0f64, 0.0f64, 0.0f64);
    for (&n, e) in dirs.iter().zip(&exact) {
        let got = cut.irradiance(n);
        let bound = cut.bound_at(n);
        for c in 0..3 {
            let err = (got[c] - e[c]).abs();
            // Rigorous: the error never exceeds the bound (f64 rounding aside).
            assert!(
                err <= bound[c] * (1.0 + 1e-9) + 1e-12 * e[c].abs(),
                "{n}: {err} > {}",
                bound[c]
            );
            worst_bound = worst_bound.max(bound[c] / mean[c]);
            worst_err = worst_err.max(err / mean[c]);
            worst_rel = worst_rel.max(err / e[c].abs());
        }
    }
    eprintln!(
        "cut from face size {}: {} nodes for {} samples; bound ≤ {worst_bound:.2e}·mean, \
         error ≤ {worst_err:.2e}·mean, ≤ {worst_rel:.2e}·exact",
        cut.level,
        cut.nodes.len(),
        env.len()
    );
    assert!(worst_bound <= CUT_TOLERANCE, "bound {worst_bound:e}");
    assert!(worst_rel <= 1e-3, "relative error {worst_rel:e}");
    assert!(
        cut.nodes.len() < env.len() / 20,
        "the cut must be much smaller"
    );

    // The bounded walk (fit reports and the CPU filter above EXACT_WALK_LIMIT samples) gives
    // the cut of WALK_RESOLUTION and its bound without building it.
    assert_eq!(res, WALK_RESOLUTION);
    let mut worst_walk = 0.0f64;
    for (&n, e) in dirs.iter().zip(&exact) {
        let (got, bound) = pyramid.irradiance_bounded(n);
        let (want, want_bound) = (cut.irradiance(n), cut.bound_at(n));
        for c in 0..3 {
            assert!(
                (got[c] - want[c]).abs() <= 1e-10 * want[c].abs(),
                "{n}: {got} vs {want}"
            );
            assert!((bound[c] - want_bound[c]).abs() <= 1e-10 * want_bound[c] + 1e-300);
            let err = (got[c] - e[c]).abs();
            assert!(err <= bound[c] * (1.0 + 1e-9) + 1e-12 * e[c].abs());
            worst_walk = worst_walk.max(err / e[c].abs());
        }
    }
    eprintln!("bounded walk vs exact: max relative error {worst_walk:.2e}");
    assert!(worst_walk <= 1e-3, "{worst_walk:e}");

    // The GPU fast path (run's default for this size) sums the same cut.
    let gpu = gpu_filter(&env, res, FilterMode::Auto);
    let err_gpu = max_relative(&gpu, &exact, 1e-6);
    eprintln!("GPU fast path vs exact: max relative error {err_gpu:.2e}");
    assert!(err_gpu <= 1e-3, "{err_gpu:e}");
}

#[test]
fn pyramid_walk_is_exact_for_signed_and_overlapping_samples() {
    // The procedural sun adds `sun − sky` on top of the sky: negative here.
    let env = ambit::lighting::Procedural::Sun {
        sky: Vec3::new(2.0, 1.0, 0.5),
        sun: Vec3::new(0.5, 3.0, 0.0),
        direction: Vec3::new(0.1, -0.2, 1.0),
        angular_radius: 0.3,
    }
    .environment(48);
    let normals = ambit::lighting::util::fibonacci_sphere(300);
    let walk = Pyramid::new(&env).irradiance_many(&normals);
    let brute = brute_force_many(&env, &normals);
    let err = max_relative(&walk, &brute, 1e-9);
    assert!(err < 1e-12, "{err:e}");
    // The cut keeps signs apart, so it stays within its bound too.
    let pyramid = Pyramid::new(&env);
    let cut = pyramid.cut(4);
    for (n, e) in normals.iter().zip(&brute) {
        let (got, bound) = (cut.irradiance(*n), cut.bound_at(*n));
        for c in 0..3 {
            assert!((got[c] - e[c]).abs() <= bound[c] + 1e-12, "{n} channel {c}");
        }
    }
}

/// Whole-process timings at real size (run in release: `scripts/bench-real-size.sh`): a
/// procedural 4096×2048 HDR sky written to a temporary folder, `ambit ambient fit` of every
/// model, `ambit render` of a cubemap scene lit by it on the GPU and with `--reference`, and
/// `ambit compare` of the two under the README's policy. Each process must finish in 2 s
/// (`AMBIT_BENCH_LIMIT_S` overrides; 2 cores, lavapipe). `AMBIT_BENCH_KEEP=DIR` writes the
/// files to `DIR` and keeps them (to profile one command by hand).
#[test]
#[ignore = "timing benchmark; run in release with scripts/bench-real-size.sh"]
fn real_size_whole_process_timings() {
    let limit: f64 = std::env::var("AMBIT_BENCH_LIMIT_S")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2.0);
    let keep = std::env::var_os("AMBIT_BENCH_KEEP").map(PathBuf::from);
    let dir = keep.clone().unwrap_or_else(|| {
        std::env::temp_dir().join(format!("ambit-bench-{}", std::process::id()))
    });
    std::fs::create_dir_all(&dir).unwrap();
    let hdr = dir.join("sky4096.hdr");
    let img = realistic_sky(4096, 2048);
    let pixels: Vec<image::Rgb<f32>> = img
        .pixels
        .iter()
        .map(|p| image::Rgb(p.to_array()))
        .collect();
    let file = std::io::BufWriter::new(std::fs::File::create(&hdr).unwrap());
    image::codecs::hdr::HdrEncoder::new(file)
        .encode(&pixels, 4096, 2048)
        .unwrap();
    std::fs::write(
        dir.join("scene.toml"),
        r#"
[output]
width = 640
height = 360
[camera]
projection = "perspective"
fov_y_degrees = 45.0
position = [0.0, 1.0, 4.0]
target = [0.0, 0.6, 0.0]
[[objects]]
mesh = "sphere"
translation = [0.0, 0.8, 0.0]
scale = 0.8
[[objects]]
mesh = "plane"
scale = 3.0
[ambient]
model = "cubemap"
environment = "sky4096.hdr"
resolution = 16
"#,
    )
    .unwrap();
    let exe = env!("CARGO_BIN_EXE_ambit");
    let run = |args: &[&str]| {
        let start = std::time::Instant::now();
        let out = std::process::Command::new(exe)
            .args(args)
            .current_dir(&dir)
            .output()
            .unwrap();
        let secs = start.elapsed().as_secs_f64();
        let text = String::from_utf8_lossy(&out.stdout).to_string();
        assert!(
            out.status.success(),
            "{args:?}: {}{}",
            text,
            String::from_utf8_lossy(&out.stderr)
        );
        eprintln!("{secs:6.2} s  ambit {}", args.join(" "));
        (secs, text)
    };
    let mut slow = Vec::new();
    for model in [
        "constant",
        "hemispheric",
        "sh4",
        "sh9",
        "six_direction",
        "cubemap",
    ] {
        let (t, text) = run(&["ambient", "fit", "--env", "sky4096.hdr", "--model", model]);
        eprintln!("         {}", text.lines().last().unwrap_or(""));
        if t > limit {
            slow.push(format!("fit {model}: {t:.2} s"));
        }
    }
    let (t, _) = run(&[
        "render",
        "scene.toml",
        "--out",
        "gpu.png",
        "--exr",
        "gpu.exr",
    ]);
    if t > limit {
        slow.push(format!("render: {t:.2} s"));
    }
    let (t, _) = run(&[
        "render",
        "scene.toml",
        "--reference",
        "--out",
        "cpu.png",
        "--exr",
        "cpu.exr",
    ]);
    if t > limit {
        slow.push(format!("render --reference: {t:.2} s"));
    }
    let (_, report) = run(&["compare", "gpu.exr", "cpu.exr"]);
    eprintln!("{report}");
    if keep.is_none() {
        std::fs::remove_dir_all(&dir).unwrap();
    }
    assert!(slow.is_empty(), "over {limit} s: {}", slow.join(", "));
}

/// Headers that claim absurd sizes are refused before anything is decoded, naming the file,
/// the size and the limit.
#[test]
fn absurd_sizes_are_refused_from_the_header() {
    let dir = ambit::testdata::Scratch::new("huge");
    // Radiance HDR: a valid header for 1,000,000 × 500,000 pixels and no pixel data.
    let hdr = dir.join("huge.hdr");
    std::fs::write(
        &hdr,
        b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 500000 +X 1000000\n",
    )
    .unwrap();
    // KTX 2: a header for a cube of 100,000² faces, nothing after it.
    let mut ktx = ambit::lighting::io::ktx::encode_ktx2_rgba32f(&Cubemap::filled(1, Vec3::ONE));
    for k in [2usize, 3] {
        ktx[12 + 4 * k..16 + 4 * k].copy_from_slice(&100_000u32.to_le_bytes());
    }
    let ktx_path = dir.join("huge.ktx2");
    std::fs::write(&ktx_path, &ktx).unwrap();
    for (path, what) in [
        (&hdr, "a 1000000x500000 image is 500000000000 samples"),
        (
            &ktx_path,
            "a cube of 6 faces of 100000x100000 is 60000000000 samples",
        ),
    ] {
        let start = std::time::Instant::now();
        let e = io::load(path).expect_err("too large").to_string();
        eprintln!("{e}");
        assert!(e.starts_with(&path.display().to_string()), "{e}");
        assert!(
            e.contains("environment too large") && e.contains(what),
            "{e}"
        );
        assert!(
            e.contains(&format!("limit is {} samples", io::MAX_SAMPLES)),
            "{e}"
        );
        assert!(!e.contains('\n'));
        assert!(
            start.elapsed().as_secs_f64() < 1.0,
            "refused from the header"
        );
    }
    // A small claimed size with its data missing fails in the decoder instead.
    std::fs::write(
        &hdr,
        b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 100 +X 200\n",
    )
    .unwrap();
    let e = io::load(&hdr).expect_err("truncated").to_string();
    assert!(
        e.starts_with(&hdr.display().to_string()) && !e.contains("too large"),
        "{e}"
    );
    assert_eq!(io::MAX_SAMPLES, (24u64 << 30) / 112);
}
