//! Shared by the GPU tests: render through the library with the validation
//! layer on where it is installed, and fail on any validation error, leak or
//! non-finite output value.
#![allow(dead_code)]
pub mod gltf_files;
use glam::DVec3;
use vplab::cli::render_job;
use vplab::render::{non_finite, render_with, RenderRun};
use vplab::vk::Validation;

/// Where Debian's vulkan-validationlayers installs the layer.
pub const VALIDATION_MANIFEST: &str = "/usr/share/vulkan/explicit_layer.d/VkLayer_khronos_validation.json";

/// `--validation` where the layer is installed (binary runs fail on its
/// errors), and always under tools/test (VPLAB_EXPECT_VALIDATION), so that a
/// missing layer fails the run instead of passing it unvalidated.
pub fn validation_flag() -> Vec<&'static str> {
    if vplab::vk::device::validation_expected() || std::path::Path::new(VALIDATION_MANIFEST).exists() {
        vec!["--validation"]
    } else {
        vec![]
    }
}

/// Runs `vplab ARGS` (with `validation_flag`) in `dir`, under `xvfb-run -a`
/// when `xvfb` (the viewer's window): (exit code, stdout, stderr).
pub fn run_vplab(args: &[&str], dir: &std::path::Path, xvfb: bool) -> (i32, String, String) {
    let mut cmd = if xvfb {
        let mut c = std::process::Command::new("xvfb-run");
        c.args(["-a", "-s", "-screen 0 1280x1024x24", env!("CARGO_BIN_EXE_vplab")]);
        c
    } else {
        std::process::Command::new(env!("CARGO_BIN_EXE_vplab"))
    };
    let out = cmd
        .args(args)
        .args(validation_flag())
        .current_dir(dir)
        .output()
        .expect("vplab runs (under xvfb-run: apt-get install xvfb xauth; tools/test installs them)");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

pub fn shared_scene(rel: &str) -> String {
    format!("{}/../shared/scenes/{rel}", env!("CARGO_MANIFEST_DIR"))
}

/// Renders `vplab render ARGS` and checks the invariants every GPU test shares.
pub fn render_checked(args: &[&str]) -> RenderRun {
    render_checked_with(args, false)
}

/// `render_checked`, with the RSM read back into `run.rsm` when `keep_rsm`.
pub fn render_checked_with(args: &[&str], keep_rsm: bool) -> RenderRun {
    let args = render_job(args).expect("test arguments parse");
    let run = render_with(&args, Validation::IfAvailable, true, keep_rsm).unwrap_or_else(|e| panic!("render failed: {e}"));
    assert_eq!(run.validation_errors, 0, "validation errors were reported (see stderr)");
    assert_eq!(run.validation_warnings, 0, "validation warnings were reported (see stderr)");
    assert!(run.leaked.is_empty(), "GPU allocations leaked: {:?}", run.leaked);
    assert!(non_finite(&run.outputs).is_empty(), "non-finite outputs: {:?}", non_finite(&run.outputs));
    assert_finite_ray_origins(&run);
    run
}

/// Every ray the render cast (the ground truth's, the VPLs' shadow rays)
/// started from a finite origin: the counts the GPU kept are zero.
pub fn assert_finite_ray_origins(run: &RenderRun) {
    let p = &run.parameters;
    for (what, count) in [
        ("the ground truth's", &p["groundtruth"]["non_finite_ray_origins"]),
        ("the shadow rays'", &p["visibility"]["rays"]["non_finite_origins"]),
    ] {
        if let Some(n) = count.as_u64() {
            assert_eq!(n, 0, "{n} of {what} ray origins were not finite");
        }
    }
    if let Some(n) = p["visibility"]["rays"]["loops_cut"].as_u64() {
        assert_eq!(n, 0, "the driver cut the VPL loops of {n} invocations short");
    }
    if let Some(n) = p["groundtruth"]["loops_cut"].as_u64() {
        assert_eq!(n, 0, "the driver cut the ground truth's loops of {n} invocations short");
    }
}

/// The direct technique over the unit square y = 0 (x and z in [0, 1]),
/// looked at from 3 m above it (tilted a little, so that the up vector is
/// defined) with a vertical field of view of `fov_degrees`, under a sun
/// straight down of irradiance 3, at `size` (WxH).
pub fn render_top_down(scene: &std::path::Path, size: &str, fov_degrees: u32) -> RenderRun {
    let camera = format!("0.5,3,0.55:0.5,0,0.5:{fov_degrees}");
    let scene = scene.to_str().unwrap();
    let args = ["--scene", scene, "--technique", "direct", "--size", size, "--frames", "1", "--warmup", "0"];
    render_checked(&[&args[..], &["--sun", "0,-1,0:3", "--camera", &camera]].concat())
}

/// An 8-bit sRGB-encoded value decoded to linear (the sRGB transfer
/// function), as the GPU's sRGB formats decode it.
pub fn srgb_to_linear(c: u8) -> f64 {
    let c = c as f64 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// A device with the validation layer where it is installed (tests that
/// render many times on one instance, or record by hand).
pub fn validated_gpu() -> std::sync::Arc<vplab::vk::Gpu> {
    let options = vplab::vk::GpuOptions { validation: Validation::IfAvailable, device: None, ..Default::default() };
    vplab::vk::Gpu::new(&options).expect("a Vulkan device (tools/setup.sh installs lavapipe)")
}

/// `render_checked_with` on a device already open (many renders, one
/// instance): the validation counts are this render's own.
pub fn render_on_checked(gpu: &std::sync::Arc<vplab::vk::Gpu>, args: &[&str], keep_rsm: bool) -> RenderRun {
    let parsed = render_job(args).expect("test arguments parse");
    let run = vplab::render::render_on(gpu, &parsed, true, keep_rsm).unwrap_or_else(|e| panic!("render {args:?} failed: {e}"));
    assert_eq!(run.validation_errors, 0, "validation errors were reported (see stderr)");
    assert_eq!(run.validation_warnings, 0, "validation warnings were reported (see stderr)");
    assert!(non_finite(&run.outputs).is_empty(), "non-finite outputs: {:?}", non_finite(&run.outputs));
    assert_finite_ray_origins(&run);
    run
}

/// A pipeline-statistics check's value, or a skip that shows: where the
/// device reports none it says so on stderr, and under tools/test
/// (VPLAB_EXPECT_STATISTICS=1: lavapipe reports them for graphics stages)
/// their absence fails the test instead of passing it silently.
pub fn statistics_or_skip<T>(value: Option<T>, what: &str) -> Option<T> {
    if value.is_none() {
        if std::env::var_os("VPLAB_EXPECT_STATISTICS").is_some() {
            panic!("the device reports no pipeline statistics for {what}, and VPLAB_EXPECT_STATISTICS is set");
        }
        eprintln!("SKIPPED: the device reports no pipeline statistics for {what}");
    }
    value
}

/// SPEC §3's kernel with the renderer's regularisation (k·A in the
/// denominator, d² ≥ d_min²), in double precision: the irradiance at x
/// (normal n) from the VPL of one RSM texel (position with its patch area
/// in w, normal, flux in W); zero for a dark texel or x at the VPL.
pub fn vpl_irradiance_f64(x: DVec3, n: DVec3, texel: ([f32; 4], [f32; 3], [f32; 3]), k: f64, d_min: f64) -> DVec3 {
    let (p, np, flux) = texel;
    let flux = DVec3::new(flux[0] as f64, flux[1] as f64, flux[2] as f64);
    if flux.max_element() <= 0.0 {
        return DVec3::ZERO;
    }
    let v = x - DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64);
    let d2 = v.length_squared();
    if d2 == 0.0 {
        return DVec3::ZERO;
    }
    let np = DVec3::new(np[0] as f64, np[1] as f64, np[2] as f64);
    let cos_p = (np.dot(v) / d2.sqrt()).clamp(0.0, 1.0);
    let cos_x = (-n.dot(v) / d2.sqrt()).clamp(0.0, 1.0);
    flux * (cos_p * cos_x / (std::f64::consts::PI * d2.max(d_min * d_min) + k * p[3] as f64))
}

/// The output pixel (row-major index) under the centre of pixel `i` of a
/// `low`-sized indirect buffer: frame.glsl's indirect_source_pixel.
pub fn indirect_source_pixel(i: usize, low: (usize, usize), full: (usize, usize)) -> usize {
    let (x, y) = (i % low.0, i / low.0);
    let sx = (2 * x + 1) * full.0 / (2 * low.0);
    let sy = (2 * y + 1) * full.1 / (2 * low.1);
    sy * full.0 + sx
}

pub fn px3(v: &[f32], i: usize) -> [f32; 3] {
    [v[3 * i], v[3 * i + 1], v[3 * i + 2]]
}

/// Möller–Trumbore: does the segment from `o` to `o + d` (t in (eps, 1 - eps))
/// hit the triangle?
pub fn segment_hits(o: glam::Vec3, d: glam::Vec3, a: glam::Vec3, b: glam::Vec3, c: glam::Vec3) -> bool {
    let (e1, e2) = (b - a, c - a);
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-12 {
        return false;
    }
    let inv = 1.0 / det;
    let s = o - a;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return false;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    let t = e2.dot(q) * inv;
    t > 1e-4 && t < 1.0 - 1e-4
}

/// Whether `p` sees the point `light` (no triangle of `scene` in between).
pub fn visible(scene: &vplab::scene::Scene, p: glam::Vec3, light: glam::Vec3) -> bool {
    let v = |i: u32| glam::Vec3::from(scene.positions[i as usize]);
    !scene.indices.chunks(3).any(|t| segment_hits(p, light - p, v(t[0]), v(t[1]), v(t[2])))
}

pub fn dvec(v: [f32; 3]) -> DVec3 {
    DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64)
}

/// Point-to-polygon form factor by Lambert's contour integral: the exact
/// fraction of a Lambertian polygon's radiosity B that reaches x as
/// irradiance, E = B·F (the polygon wholly above x's tangent plane).
pub fn form_factor(x: DVec3, n: DVec3, polygon: &[DVec3]) -> f64 {
    let mut sum = 0.0;
    for i in 0..polygon.len() {
        let (a, b) = (polygon[i] - x, polygon[(i + 1) % polygon.len()] - x);
        let c = a.cross(b);
        if c.length() < 1e-300 {
            continue;
        }
        let angle = a.angle_between(b);
        sum += angle * n.dot(c.normalize());
    }
    (sum / (2.0 * std::f64::consts::PI)).abs()
}

/// The corner scene's two unit quads.
pub const FLOOR: [DVec3; 4] =
    [DVec3::new(0.0, 0.0, 0.0), DVec3::new(1.0, 0.0, 0.0), DVec3::new(1.0, 0.0, 1.0), DVec3::new(0.0, 0.0, 1.0)];
pub const WALL: [DVec3; 4] =
    [DVec3::new(0.0, 0.0, 0.0), DVec3::new(0.0, 1.0, 0.0), DVec3::new(0.0, 1.0, 1.0), DVec3::new(0.0, 0.0, 1.0)];

/// Standard base64 with padding (data URIs of hand-written glTF files).
pub fn base64(data: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for c in data.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let v = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for k in 0..4 {
            if k <= c.len() {
                out.push(A[(v >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// The `corner` scene (floor y = 0 and wall x = 0, unit quads) multiplied by
/// `scale`, as glTF.
pub fn write_corner(dir: &std::path::Path, scale: f32) -> std::path::PathBuf {
    write_corner_at(dir, scale, [0.0; 3])
}

/// `write_corner`, translated by `offset` (after the scale).
pub fn write_corner_at(dir: &std::path::Path, scale: f32, offset: [f32; 3]) -> std::path::PathBuf {
    let vertices: Vec<[f32; 3]> = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 0.0, 1.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 1.0, 1.0],
        [0.0, 0.0, 1.0],
    ]
    .into_iter()
    .map(|v: [f32; 3]| [v[0] * scale + offset[0], v[1] * scale + offset[1], v[2] * scale + offset[2]])
    .collect();
    let indices: [u16; 12] = [0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7];
    let mut bin = Vec::new();
    vertices.iter().flatten().for_each(|f| bin.extend(f.to_le_bytes()));
    indices.iter().for_each(|i| bin.extend(i.to_le_bytes()));
    let gltf = serde_json::json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}], "scene": 0,
        "nodes": [{"mesh": 0}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.7, 0.7, 0.7, 1.0]}}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}],
        "buffers": [{"uri": "corner.bin", "byteLength": bin.len()}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 96},
            {"buffer": 0, "byteOffset": 96, "byteLength": 24}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 8, "type": "VEC3", "min": [0.0, 0.0, 0.0], "max": [scale, scale, scale]},
            {"bufferView": 1, "componentType": 5123, "count": 12, "type": "SCALAR"}
        ]
    });
    std::fs::write(dir.join("corner.bin"), &bin).unwrap();
    let path = dir.join("corner.gltf");
    std::fs::write(&path, serde_json::to_vec(&gltf).unwrap()).unwrap();
    path
}

/// The exact one-bounce irradiance (red channel) at a corner pixel x with
/// normal n under the corner's default sun (1/√2 on both quads), for wall
/// and floor pixels at least `margin` from the seam (where a pixel's
/// footprint straddles both quads); None elsewhere.
pub fn corner_exact(x: DVec3, n: DVec3, margin: f64) -> Option<f64> {
    use vplab::scene::builtin::{CORNER_FLOOR_ALBEDO, CORNER_WALL_ALBEDO};
    let e_sun = 1.0 / 2f64.sqrt();
    if (n - DVec3::X).length() < 1e-2 && x.y > margin {
        Some(CORNER_FLOOR_ALBEDO as f64 * e_sun * form_factor(x, DVec3::X, &FLOOR))
    } else if (n - DVec3::Y).length() < 1e-2 && x.x > margin {
        Some(CORNER_WALL_ALBEDO as f64 * e_sun * form_factor(x, DVec3::Y, &WALL))
    } else {
        None
    }
}

/// The fields of one CSV line (RFC 4180 quoting; no field holds a newline):
/// results.csv, read by the bench's and the documentation's tests.
pub fn csv_fields(line: &str) -> Vec<String> {
    let (mut out, mut cur, mut quoted, mut chars) = (Vec::new(), String::new(), false, line.chars().peekable());
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// How far estimates are from what they estimate, against the standard
/// errors stated with them (pairs of error and standard error). The ground
/// truth states a pixel's standard error from the spread of four
/// independent groups' means (shaders/trace.comp): three degrees of
/// freedom, so error / standard error follows Student's t with 3, whose
/// tails are heavy (its variance is 3), and one pixel's z says little. The
/// checks pool instead: `bias` is the mean error over the RMS standard error
/// (about N(0, 1/n) when unbiased), `ratio` the RMS error over the RMS
/// standard error (about 1 when the stated errors are right, whatever
/// their degrees of freedom), `within` the share of errors within t₃'s
/// two-sided 99 % point (5.84) of their own standard error.
pub struct StatedErrors {
    pub n: usize,
    pub bias: f64,
    pub ratio: f64,
    pub within: f64,
}

pub fn stated_errors(pairs: &[(f64, f64)]) -> StatedErrors {
    let n = pairs.len();
    let mean = |f: &dyn Fn(&(f64, f64)) -> f64| pairs.iter().map(f).sum::<f64>() / n.max(1) as f64;
    let rms_se = mean(&|&(_, se)| se * se).sqrt().max(1e-300);
    StatedErrors {
        n,
        bias: mean(&|&(e, _)| e) / rms_se,
        ratio: mean(&|&(e, _)| e * e).sqrt() / rms_se,
        within: mean(&|&(e, se)| if e.abs() <= 5.84 * se { 1.0 } else { 0.0 }),
    }
}
