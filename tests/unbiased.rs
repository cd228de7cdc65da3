//! Every sampled estimator estimates the sum `exhaustive` computes, for
//! every kind of light (SPEC §4): the image energy averaged over 16 seeds
//! equals the exhaustive image's within 2.5% (3 standard errors at most),
//! with a standard error over the seeds small enough (≤ 0.83%) that a 5%
//! bias lies 3 standard errors or more beyond the tolerance. The paper's ξ1² weights are biased by design: their mean is
//! checked against their own expectation, Σ_t 1.5 ξ1(t) E_t(x), computed
//! here in double precision from the RSM read back.
//!
//! Interleaved estimators are checked on the merged image, before the blur
//! (the estimate each pixel gets from its sub-buffer; the blur is a
//! reconstruction, not an estimator).
mod common;
use common::{dvec, px3, render_on_checked, validated_gpu, vpl_irradiance_f64};
use glam::{DVec3, Vec3};
use std::f64::consts::PI;
use std::sync::Arc;
use vplab::render::RenderRun;
use vplab::scene::{Aabb, Light};
use vplab::vk::Gpu;

const SEEDS: u64 = 16;
const TOLERANCE: f64 = 0.025;
/// (5% − TOLERANCE) / 3.
const MAX_STANDARD_ERROR: f64 = (0.05 - TOLERANCE) / 3.0;
const SIZES: [&str; 10] =
    ["--size", "48x40", "--indirect-size", "48x40", "--rsm-size", "32x32", "--frames", "1", "--warmup", "0"];

/// (name, scene and light): a sun (one orthographic layer), a narrow spot
/// (one perspective layer), a wide spot and a point light (six cube faces).
const LIGHTS: [(&str, &[&str]); 4] = [
    ("sun", &["--scene", "corner"]),
    ("narrow spot", &["--scene", "cornell"]),
    ("wide spot", &["--scene", "cornell", "--spot", "0.278,0.5,0.2795:0,-1,0:80:1"]),
    ("point", &["--scene", "corner", "--point", "0.5,0.3,0.5:1"]),
];

fn render(gpu: &Arc<Gpu>, light: &[&str], extra: &[&str], keep: bool) -> RenderRun {
    let args: Vec<&str> = light.iter().chain(&SIZES).chain(extra).copied().collect();
    render_on_checked(gpu, &args, keep)
}

fn energy_rgb(v: &[f32]) -> f64 {
    v.iter().map(|&x| x as f64).sum()
}

/// The estimate's energy: the output's, or the merged image's (RGBA) when interleaved.
fn estimate_energy(run: &RenderRun) -> f64 {
    match &run.interleave {
        Some(il) => il.merged.chunks(4).map(|p| (p[0] + p[1] + p[2]) as f64).sum(),
        None => energy_rgb(&run.outputs.indirect),
    }
}

/// Mean and standard error of `ratios`.
fn mean_and_error(ratios: &[f64]) -> (f64, f64) {
    let n = ratios.len() as f64;
    let mean = ratios.iter().sum::<f64>() / n;
    let var = ratios.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// For every light: the estimator's energy over SEEDS seeds against
/// `expected(gpu, light)`, within TOLERANCE.
fn check(estimator: &str, extra: &[&str], expected: impl Fn(&Arc<Gpu>, &[&str]) -> f64) {
    let gpu = validated_gpu();
    let interleaved = extra.contains(&"--pattern");
    let mut failures = Vec::new();
    for (light, scene) in LIGHTS {
        let reference = expected(&gpu, scene);
        assert!(reference > 0.0, "{light}: no indirect light to compare");
        let ratios: Vec<f64> = (1..=SEEDS)
            .map(|seed| {
                let s = seed.to_string();
                let args: Vec<&str> = extra.iter().copied().chain(["--seed", &s]).collect();
                estimate_energy(&render(&gpu, scene, &args, interleaved)) / reference
            })
            .collect();
        let (mean, error) = mean_and_error(&ratios);
        eprintln!("{estimator}, {light}: energy {mean:.4} ± {error:.4} of the expected");
        assert!(error <= MAX_STANDARD_ERROR, "{estimator}, {light}: standard error {error:.4} too large to see a 5% bias");
        if (mean - 1.0).abs() > TOLERANCE {
            failures.push(format!("{light}: {mean:.4} ± {error:.4}"));
        }
    }
    assert!(failures.is_empty(), "{estimator} is biased against its expectation: {failures:?}");
}

/// The exhaustive image's energy: what every consistent estimator estimates.
fn exhaustive(gpu: &Arc<Gpu>, scene: &[&str]) -> f64 {
    energy_rgb(&render(gpu, scene, &["--technique", "exhaustive"], false).outputs.indirect)
}

#[test]
fn rsm_gather_consistent_weights() {
    check("rsm", &["--technique", "rsm", "--vpls", "4096"], exhaustive);
}

#[test]
fn rsm_gather_interleaved_2x2() {
    check("rsm 2x2", &["--technique", "rsm", "--vpls", "4096", "--pattern", "2x2"], exhaustive);
}

#[test]
fn rsm_gather_interleaved_8x8() {
    check("rsm 8x8", &["--technique", "rsm", "--vpls", "4096", "--pattern", "8x8"], exhaustive);
}

#[test]
fn sii_grid() {
    check(
        "sii grid",
        &["--technique", "sii", "--vpls", "1024", "--vpl-sampling", "grid", "--vpl-disc-area", "texel"],
        exhaustive,
    );
}

#[test]
fn sii_importance() {
    check("sii importance", &["--technique", "sii", "--vpls", "1024", "--vpl-disc-area", "texel"], exhaustive);
}

#[test]
fn sii_interleaved_2x2() {
    check("sii 2x2", &["--technique", "sii", "--vpls", "1024", "--vpl-disc-area", "texel", "--pattern", "2x2"], exhaustive);
}

/// Strided subsets (the default) are fixed sets of grid cells, so each
/// sub-buffer's estimate carries a small fixed bias (measured on the merged
/// image: +2.1% on the narrow spot, −2.0% under the sun, within the
/// tolerance); `--vpl-assign random` removes it (sun: 1.002 ± 0.015, too
/// noisy at 16 seeds for this check).
#[test]
fn sii_interleaved_8x8() {
    check("sii 8x8", &["--technique", "sii", "--vpls", "1024", "--vpl-disc-area", "texel", "--pattern", "8x8"], exhaustive);
}

/// Where the ray from `c` along unit `d` leaves [0,w]×[0,h].
fn edge_distance(c: [f64; 2], d: [f64; 2], size: [f64; 2]) -> f64 {
    (0..2)
        .map(|a| {
            if d[a] > 0.0 {
                (size[a] - c[a]) / d[a]
            } else if d[a] < 0.0 {
                -c[a] / d[a]
            } else {
                f64::INFINITY
            }
        })
        .fold(f64::INFINITY, f64::min)
}

/// Σ over pixels of Σ_t 1.5 ξ1(t) E_t(x): the expectation of the gather
/// with the paper's weights (shaders/common/vpl.glsl), r_max the RSM's
/// diagonal (α_max = π on a cube RSM). ξ1(t) is texel t's distance from
/// the disc's centre over the disc's reach in its direction (one layer),
/// or its angle from the receiver's direction over π (cube).
fn paper_expectation(gpu: &Arc<Gpu>, scene: &[&str]) -> f64 {
    let run = render(gpu, scene, &["--technique", "exhaustive"], true);
    let rsm = run.rsm.as_ref().unwrap();
    let p = &run.parameters;
    let (k, d_min) = (p["indirect"]["vpl_disc_scale_k"].as_f64().unwrap(), p["indirect"]["vpl_min_distance_m"].as_f64().unwrap());
    let corner = |key: &str| Vec3::from_slice(&serde_json::from_value::<Vec<f32>>(p["scene_bounds"][key].clone()).unwrap());
    let bounds = Aabb { min: corner("min"), max: corner("max") };
    let frustum = vplab::view::light_frustum(&run.light, &bounds, rsm.width, rsm.height);
    let light_position = match run.light {
        Light::Spot { position, .. } | Light::Point { position, .. } => Some(dvec(position.to_array())),
        Light::Directional { .. } => None,
    };
    let (w, h) = (rsm.width as usize, rsm.height as usize);
    let size = [w as f64, h as f64];
    let o = &run.outputs;
    let mut total = 0.0;
    for i in 0..(o.width * o.height) as usize {
        let n = dvec(px3(&o.normal, i));
        if n.length() < 0.5 {
            continue;
        }
        let (x, n) = (dvec(px3(&o.position, i)), n.normalize());
        // The disc's centre (one layer) or the receiver's direction (cube).
        let centre = {
            let clip = frustum.view_proj[0] * Vec3::from(px3(&o.position, i)).extend(1.0);
            if clip.w <= 0.0 {
                [0.5 * size[0], 0.5 * size[1]]
            } else {
                let u = |v: f32, s: f64| ((v / clip.w * 0.5 + 0.5) as f64 * s).clamp(0.0, s);
                [u(clip.x, size[0]), u(clip.y, size[1])]
            }
        };
        let axis = light_position.map(|l| (x - l).normalize());
        for (t, ((pos, np), flux)) in rsm.position.iter().zip(&rsm.normal).zip(&rsm.flux).enumerate() {
            let e = vpl_irradiance_f64(x, n, (*pos, *np, *flux), k, d_min);
            if e == DVec3::ZERO {
                continue;
            }
            let xp = DVec3::new(pos[0] as f64, pos[1] as f64, pos[2] as f64);
            let xi1 = match (rsm.layers, axis, light_position) {
                (6, Some(a), Some(l)) => a.dot((xp - l).normalize()).clamp(-1.0, 1.0).acos() / PI,
                _ => {
                    let texel = [(t % w) as f64 + 0.5, ((t / w) % h) as f64 + 0.5];
                    let v = [texel[0] - centre[0], texel[1] - centre[1]];
                    let r = v[0].hypot(v[1]);
                    if r == 0.0 {
                        0.0
                    } else {
                        let reach = edge_distance(centre, [v[0] / r, v[1] / r], size).min(size[0].hypot(size[1]));
                        (r / reach).min(1.0)
                    }
                }
            };
            total += 1.5 * xi1 * (e.x + e.y + e.z);
        }
    }
    total
}

#[test]
fn rsm_gather_paper_weights_against_their_expectation() {
    check("rsm paper", &["--technique", "rsm", "--vpls", "4096", "--rsm-weights", "paper"], paper_expectation);
}

#[test]
fn the_paper_weights_are_biased_and_the_check_sees_it() {
    // The paper's weights against exhaustive: off by far more than the
    // tolerance (their expectation is not the exhaustive sum), so the
    // checks above, which hold within it, would see a bias of this kind.
    let gpu = validated_gpu();
    for (light, scene) in LIGHTS {
        let expected = paper_expectation(&gpu, scene) / exhaustive(&gpu, scene);
        eprintln!("paper weights, {light}: expectation {expected:.4} of exhaustive");
        assert!((expected - 1.0).abs() > 4.0 * TOLERANCE, "{light}: the paper's expectation is {expected} of exhaustive");
    }
}
