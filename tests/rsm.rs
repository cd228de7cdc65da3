//! Reflective shadow maps, the exhaustive sum and the RSM gather against
//! values computed here, independently of the shaders (SPEC §3, §4): the
//! RSM's flux against the reflected power, the exhaustive sum against a
//! double-precision sum over the RSM read back, the corner scene against
//! the exact one-bounce irradiance, and the gather's convergence.
mod common;
use common::{dvec, form_factor, px3, render_checked, render_checked_with, vpl_irradiance_f64, FLOOR, WALL};
use glam::{DVec3, Vec3};
use std::f64::consts::PI;
use vplab::renderer::RsmReadback;
use vplab::scene::builtin::{CORNER_FLOOR_ALBEDO, CORNER_WALL_ALBEDO};

/// SPEC §3's kernel with the renderer's regularisation (k·A in the
/// denominator, d² ≥ d_min²), in double precision.
fn vpl_sum(rsm: &RsmReadback, x: DVec3, n: DVec3, k: f64, d_min: f64) -> DVec3 {
    let texels = rsm.position.iter().zip(&rsm.normal).zip(&rsm.flux);
    texels.map(|((p, np), flux)| vpl_irradiance_f64(x, n, (*p, *np, *flux), k, d_min)).sum()
}

fn total_flux(rsm: &RsmReadback) -> f64 {
    rsm.flux.iter().map(|f| f[0] as f64).sum()
}

#[test]
fn contour_form_factor_agrees_with_a_quadrature() {
    // The analytic reference itself, against a fine midpoint rule of
    // ∫ cosθ cosθ' / (π d²) dA over the floor, seen from the wall.
    for (y, z) in [(0.3, 0.5), (0.1, 0.2), (0.8, 0.9)] {
        let x = DVec3::new(0.0, y, z);
        let m = 400;
        let mut q = 0.0;
        for i in 0..m {
            for j in 0..m {
                let p = DVec3::new((i as f64 + 0.5) / m as f64, 0.0, (j as f64 + 0.5) / m as f64);
                let v = x - p;
                let d2 = v.length_squared();
                q += (v.y / d2.sqrt()) * (-v.x / d2.sqrt()) / (PI * d2) / (m * m) as f64;
            }
        }
        let f = form_factor(x, DVec3::X, &FLOOR);
        assert!((f - q).abs() < 2e-3 * f, "({y}, {z}): contour {f} vs quadrature {q}");
    }
    // Half of a wall's hemisphere is the infinite floor: F → 1/2 at the corner.
    let big: Vec<DVec3> = FLOOR.iter().map(|v| (*v - DVec3::new(0.0, 0.0, 0.5)) * DVec3::new(1e4, 1.0, 1e4)).collect();
    assert!((form_factor(DVec3::new(0.0, 1e-3, 0.0), DVec3::X, &big) - 0.5).abs() < 1e-3);
}

/// Renders the corner scene with `extra` arguments at equal output and
/// indirect sizes (so the upsample is the identity), RSM kept.
fn corner(technique: &str, extra: &[&str]) -> vplab::render::RenderRun {
    let mut args = vec!["--scene", "corner", "--technique", technique, "--frames", "1", "--warmup", "0"];
    args.extend(extra);
    render_checked_with(&args, true)
}

#[test]
fn rsm_flux_is_the_reflected_power_of_a_sun() {
    let run = corner("exhaustive", &["--size", "16x16", "--indirect-size", "16x16", "--rsm-size", "256x256"]);
    let rsm = run.rsm.as_ref().unwrap();
    // Both unit quads face the sun at 45°: E = 1/√2 on each.
    let expected = (CORNER_FLOOR_ALBEDO + CORNER_WALL_ALBEDO) as f64 / 2f64.sqrt();
    let got = total_flux(rsm);
    assert!((got - expected).abs() < 0.01 * expected, "ΣΦ = {got}, reflected power {expected}");
}

#[test]
fn rsm_flux_is_the_reflected_power_of_a_spot() {
    // A 30° spot 0.3 above the floor's centre, pointing down: its cone lands
    // wholly on the floor, so ΣΦ = ρ·I·∫cone falloff dω.
    let run = corner(
        "exhaustive",
        &["--spot", "0.5,0.3,0.5:0,-1,0:30:2", "--size", "16x16", "--indirect-size", "16x16", "--rsm-size", "256x256"],
    );
    let rsm = run.rsm.as_ref().unwrap();
    // The parser's inner cone; the falloff is KHR_lights_punctual's.
    let (inner, outer) = match run.lights[0] {
        vplab::scene::Light::Spot { inner_cone, outer_cone, .. } => (inner_cone as f64, outer_cone as f64),
        _ => unreachable!(),
    };
    let steps = 20000;
    let mut cone = 0.0;
    for i in 0..steps {
        let theta = (i as f64 + 0.5) / steps as f64 * outer;
        let t = ((theta.cos() - outer.cos()) / (inner.cos() - outer.cos())).clamp(0.0, 1.0);
        cone += 2.0 * PI * t * t * theta.sin() * outer / steps as f64;
    }
    let expected = CORNER_FLOOR_ALBEDO as f64 * 2.0 * cone;
    let got = total_flux(rsm);
    assert!((got - expected).abs() < 0.01 * expected, "ΣΦ = {got}, reflected power {expected}");
}

/// Solid angle of the rectangle [x0,x1]×[z0,z1] at height h below a point.
fn rectangle_solid_angle(x0: f64, x1: f64, z0: f64, z1: f64, h: f64) -> f64 {
    let f = |x: f64, z: f64| (x * z / (h * (x * x + z * z + h * h).sqrt())).atan();
    f(x1, z1) - f(x0, z1) - f(x1, z0) + f(x0, z0)
}

#[test]
fn rsm_cube_faces_count_every_surface_once() {
    // A point light at (0.5, 0.3, 0.5) sees the floor from 0.3 above and
    // the wall from 0.5 in front: ΣΦ = I(ρ_floor Ω_floor + ρ_wall Ω_wall).
    let run = corner(
        "exhaustive",
        &["--point", "0.5,0.3,0.5:1", "--size", "16x16", "--indirect-size", "16x16", "--rsm-size", "192x192"],
    );
    let rsm = run.rsm.as_ref().unwrap();
    assert_eq!(rsm.layers, 6);
    let floor = rectangle_solid_angle(-0.5, 0.5, -0.5, 0.5, 0.3);
    let wall = rectangle_solid_angle(-0.3, 0.7, -0.5, 0.5, 0.5);
    let expected = CORNER_FLOOR_ALBEDO as f64 * floor + CORNER_WALL_ALBEDO as f64 * wall;
    let got = total_flux(rsm);
    assert!((got - expected).abs() < 0.01 * expected, "ΣΦ = {got}, reflected power {expected}");
}

/// Every covered pixel of `run` against the double-precision sum over its
/// RSM; returns the number of pixels compared.
fn check_exhaustive_exact(run: &vplab::render::RenderRun) -> usize {
    let rsm = run.rsm.as_ref().unwrap();
    let o = &run.outputs;
    let p = &run.parameters["indirect"];
    let (k, d_min) = (p["vpl_disc_scale_k"].as_f64().unwrap(), p["vpl_min_distance_m"].as_f64().unwrap());
    let mut compared = 0;
    let mut largest = 0.0f64;
    let mut worst = 0.0f64;
    let pixels: Vec<usize> = (0..(o.width * o.height) as usize).filter(|&i| dvec(px3(&o.normal, i)).length() > 0.5).collect();
    let expected: Vec<DVec3> =
        pixels.iter().map(|&i| vpl_sum(rsm, dvec(px3(&o.position, i)), dvec(px3(&o.normal, i)).normalize(), k, d_min)).collect();
    for e in &expected {
        largest = largest.max(e.max_element());
    }
    for (&i, e) in pixels.iter().zip(&expected) {
        let got = dvec(px3(&o.indirect, i));
        let err = (got - *e).abs().max_element() / (e.max_element() + 1e-4 * largest);
        worst = worst.max(err);
        compared += 1;
    }
    assert!(largest > 0.0, "no indirect light at all");
    assert!(worst < 1e-4, "exhaustive differs from the f64 sum over its RSM by {worst:e} (relative)");
    compared
}

#[test]
fn exhaustive_is_the_exact_sum_over_its_rsm() {
    // Sun, and the Cornell box's spot (the flux's solid-angle path).
    let sun = corner("exhaustive", &["--size", "40x32", "--indirect-size", "40x32", "--rsm-size", "48x40"]);
    assert!(check_exhaustive_exact(&sun) > 300);
    // Equal sizes: every pixel interpolates its own sample, none is recomputed.
    assert_eq!(sun.timings.upsample_recomputed_pixels.unwrap().max, 0.0);
    let spot = render_checked_with(
        &[
            "--scene",
            "cornell",
            "--technique",
            "exhaustive",
            "--size",
            "40x32",
            "--indirect-size",
            "40x32",
            "--rsm-size",
            "40x40",
        ],
        true,
    );
    assert!(check_exhaustive_exact(&spot) > 300);
}

#[test]
fn corner_exhaustive_matches_the_exact_one_bounce_irradiance() {
    let run = corner("exhaustive", &["--size", "96x72", "--indirect-size", "96x72", "--rsm-size", "160x160"]);
    let o = &run.outputs;
    let e_sun = 1.0 / 2f64.sqrt();
    let (b_floor, b_wall) = (CORNER_FLOOR_ALBEDO as f64 * e_sun, CORNER_WALL_ALBEDO as f64 * e_sun);
    let (mut rel, mut wall_px, mut floor_px) = (Vec::new(), 0, 0);
    for i in 0..(o.width * o.height) as usize {
        let n = dvec(px3(&o.normal, i));
        let x = dvec(px3(&o.position, i));
        let got = px3(&o.indirect, i)[0] as f64;
        // The physical bound: the other quad fills at most half the hemisphere.
        let (exact, bound, away) = if (n - DVec3::X).length() < 1e-2 {
            wall_px += 1;
            (b_floor * form_factor(x, DVec3::X, &FLOOR), b_floor / 2.0, x.y > 0.05)
        } else if (n - DVec3::Y).length() < 1e-2 {
            floor_px += 1;
            (b_wall * form_factor(x, DVec3::Y, &WALL), b_wall / 2.0, x.x > 0.05)
        } else {
            continue;
        };
        assert!(got <= bound, "pixel {i} at {x}: {got} above the bound {bound}");
        if away {
            rel.push((got - exact).abs() / exact);
        }
    }
    assert!(wall_px > 500 && floor_px > 500, "{wall_px} wall and {floor_px} floor pixels");
    rel.sort_by(f64::total_cmp);
    let median = rel[rel.len() / 2];
    assert!(median < 0.02, "median relative error {median} over {} pixels", rel.len());
}

#[test]
fn floor_receives_nothing_from_the_floor() {
    // The sun from behind the wall: the RSM sees the floor (coplanar with
    // every floor receiver) and the wall's back (facing away from the floor).
    for technique in ["exhaustive", "rsm", "sii"] {
        let run = corner(
            technique,
            &["--sun", "0.3,-1,0:1", "--size", "64x48", "--indirect-size", "64x48", "--rsm-size", "96x96", "--rsm-radius", "1"],
        );
        let o = &run.outputs;
        let (mut floor_max, mut wall_max) = (0.0f32, 0.0f32);
        for i in 0..(o.width * o.height) as usize {
            let n = Vec3::from(px3(&o.normal, i));
            let e = px3(&o.indirect, i)[0];
            if (n - Vec3::Y).length() < 1e-2 {
                floor_max = floor_max.max(e);
            } else if (n - Vec3::X).length() < 1e-2 {
                wall_max = wall_max.max(e);
            }
        }
        assert!(wall_max > 1e-3, "{technique}: the wall is lit by the floor ({wall_max})");
        assert!(floor_max <= 1e-6 * wall_max, "{technique}: the floor receives {floor_max} (wall {wall_max})");
    }
}

fn rmse(a: &[f32], b: &[f32]) -> f64 {
    (a.iter().zip(b).map(|(x, y)| ((x - y) as f64).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
}

#[test]
fn gather_converges_to_exhaustive() {
    // The corner under its sun, and the Cornell box under its spot, whose
    // walls lie outside the light's frustum (their discs start at the RSM's edge).
    let scenes: [(&str, [&str; 6]); 2] = [
        ("corner", ["--size", "48x40", "--indirect-size", "48x40", "--rsm-size", "64x64"]),
        ("cornell", ["--size", "48x40", "--indirect-size", "48x40", "--rsm-size", "64x48"]),
    ];
    for (scene, sizes) in scenes {
        let run = |technique: &str, extra: &[&str]| {
            let mut args = vec!["--scene", scene, "--technique", technique, "--frames", "1", "--warmup", "0"];
            args.extend(sizes);
            args.extend(extra);
            render_checked(&args).outputs.indirect
        };
        let reference = run("exhaustive", &[]);
        let gather = |vpls: &str, weights: &str| {
            rmse(&run("rsm", &["--vpls", vpls, "--rsm-weights", weights, "--rsm-radius", "1"]), &reference)
        };
        // r_max covering the whole RSM: the consistent estimator is unbiased,
        // its error falls as 1/√N (÷4 from 64 to 1024 samples).
        let e: Vec<f64> = ["64", "256", "1024"].iter().map(|n| gather(n, "consistent")).collect();
        assert!(e[0] > e[1] && e[1] > e[2], "{scene}: errors do not fall with N: {e:?}");
        assert!(e[2] < 0.5 * e[0], "{scene}: error at 1024 samples is not well below 64's: {e:?}");
        // The paper's ξ1² weights over-weight the rim: a bias more samples do not remove.
        let paper = gather("1024", "paper");
        assert!(paper > 2.0 * e[2], "{scene}: paper weights {paper} vs consistent {}", e[2]);
    }
}

#[test]
fn half_float_flux_costs_at_most_a_tenth_of_a_percent() {
    let sizes = ["--size", "32x32", "--indirect-size", "32x32", "--rsm-size", "64x64"];
    let f32_flux = corner("exhaustive", &[&sizes[..], &["--rsm-flux", "f32"]].concat()).outputs.indirect;
    let f16_flux = corner("exhaustive", &[&sizes[..], &["--rsm-flux", "f16"]].concat()).outputs.indirect;
    let worst = f32_flux.iter().zip(&f16_flux).filter(|(a, _)| **a > 1e-4).map(|(a, b)| ((a - b) / a).abs()).fold(0.0, f32::max);
    assert!(worst < 1e-3, "f16 flux changes the exhaustive sum by {worst} (relative)");
}

#[test]
fn hard_cases_stay_finite_and_bounded() {
    let small = ["--size", "48x32", "--indirect-size", "24x16", "--rsm-size", "48x48", "--vpls", "64"];
    let cases: &[&[&str]] = &[
        // Grazing sun, nearly parallel to the floor.
        &["--sun=-1,-0.01,0:1"],
        // A point light right in the corner, and one on the floor.
        &["--point", "0.001,0.001,0.5:1"],
        &["--point", "0.5,0,0.5:1"],
        // A spot grazing the wall.
        &["--spot", "0.001,0.9,0.5:0,-1,0:40:1"],
        // The point kernel, unregularised.
        &["--vpl-disc-scale", "0"],
    ];
    let techniques: [&[&str]; 4] = [&["rsm"], &["exhaustive"], &["sii"], &["sii", "--vpl-sampling", "grid"]];
    for technique in techniques {
        for extra in cases {
            let mut args = vec!["--scene", "corner", "--frames", "1", "--warmup", "0", "--technique"];
            args.extend(technique);
            args.extend(small);
            args.extend(*extra);
            // render_checked fails on any NaN or Inf.
            let run = render_checked(&args);
            if extra[0].starts_with("--sun") {
                // Radiosity is at most ρ·E_L = 0.8; half a hemisphere of it.
                let max = run.outputs.indirect.iter().cloned().fold(0.0, f32::max);
                assert!(max <= 0.4, "{technique:?} {extra:?}: indirect {max} above the bound 0.4");
            }
        }
    }
}

#[test]
fn upsampling_keeps_surfaces_apart() {
    // Away from the corner line the upsampled image follows the full-resolution one.
    let sizes = |indirect: &'static str| ["--size", "96x72", "--indirect-size", indirect, "--rsm-size", "96x96"];
    let full = corner("exhaustive", &sizes("96x72")).outputs.indirect;
    let up = corner("exhaustive", &sizes("32x24")).outputs;
    let mut rel: Vec<f32> = (0..(up.width * up.height) as usize)
        // Within 0.02 (two RSM texels) of the corner line the full-resolution
        // sum itself is off (the nearest VPLs sit on the other plane at cos θ → 0).
        .filter(|&i| px3(&up.normal, i) != [0.0; 3] && px3(&up.position, i)[0].max(px3(&up.position, i)[1]) > 0.02)
        .map(|i| ((up.indirect[3 * i] - full[3 * i]) / full[3 * i]).abs())
        .collect();
    rel.sort_by(f32::total_cmp);
    assert!(rel[rel.len() / 2] < 0.02, "median relative error of the upsampled image {}", rel[rel.len() / 2]);
    // With the sun behind the wall the floor receives nothing and the wall
    // plenty (see floor_receives_nothing_from_the_floor): plain bilinear
    // interpolation bleeds the wall into the floor along the corner line,
    // the geometry test keeps the floor dark.
    let behind = ["--sun", "0.3,-1,0:1", "--rsm-radius", "1", "--vpls", "64"];
    let floor_and_wall = |extra: &[&str]| {
        let run = corner("rsm", &[&sizes("32x24")[..], &behind, extra].concat());
        let o = &run.outputs;
        let (mut floor, mut wall) = (0.0f32, 0.0f32);
        for i in 0..(o.width * o.height) as usize {
            let n = Vec3::from(px3(&o.normal, i));
            if (n - Vec3::Y).length() < 1e-2 {
                floor = floor.max(o.indirect[3 * i]);
            } else if (n - Vec3::X).length() < 1e-2 {
                wall = wall.max(o.indirect[3 * i]);
            }
        }
        (floor, wall)
    };
    let (floor, wall) = floor_and_wall(&[]);
    assert!(wall > 1e-3 && floor <= 1e-6 * wall, "geometry-aware: floor {floor}, wall {wall}");
    let (floor, wall) = floor_and_wall(&["--upsample-normal-cos", "-1", "--upsample-plane-tolerance", "1000"]);
    assert!(floor > 0.1 * wall, "plain bilinear: floor {floor}, wall {wall} (expected bleeding)");
}

#[test]
fn upsample_recomputes_pixels_with_no_valid_neighbour() {
    // One indirect sample, at the pixel under the image's centre: pixels on
    // its surface interpolate it, every other pixel has no valid neighbour.
    let sizes = |indirect: &'static str| ["--size", "48x36", "--indirect-size", indirect, "--rsm-size", "48x48"];
    let one = corner("exhaustive", &sizes("1x1"));
    let full = corner("exhaustive", &sizes("48x36")).outputs.indirect;
    let o = &one.outputs;
    let centre = 18 * 48 + 24;
    let centre_n = Vec3::from(px3(&o.normal, centre));
    let centre_e = px3(&o.indirect, centre);
    let mut others = 0;
    for i in 0..(o.width * o.height) as usize {
        let n = Vec3::from(px3(&o.normal, i));
        if n == Vec3::ZERO {
            continue;
        }
        let e = px3(&o.indirect, i);
        if (n - centre_n).length() < 1e-3 {
            // Bilinear weights of one sample sum to it, up to rounding.
            assert!((e[0] - centre_e[0]).abs() <= 1e-6 * centre_e[0], "pixel {i} on the sample's surface: {e:?} vs {centre_e:?}");
        } else {
            others += 1;
            let f = px3(&full, i);
            assert!(
                (e[0] - f[0]).abs() <= 1e-5 * f[0].abs() + 1e-9,
                "pixel {i}: recomputed {} vs full resolution {}",
                e[0],
                f[0]
            );
        }
    }
    assert!(others > 100);
    assert_eq!(one.timings.upsample_recomputed_pixels.unwrap().median, others as f64);
    assert_eq!(one.parameters["indirect"]["upsample_dispatches"], 1);
    // In bands of RSM rows (a few kernel evaluations per dispatch, as a GPU
    // with a short watchdog needs): the same recomputed sums, up to the
    // order of the additions.
    let banded = corner("exhaustive", &[&sizes("1x1")[..], &["--dispatch-evaluations", "20000"]].concat());
    let bands = banded.parameters["indirect"]["upsample_dispatches"].as_u64().unwrap();
    assert!(bands >= 48, "{bands} bands");
    for (i, (a, b)) in banded.outputs.indirect.iter().zip(&o.indirect).enumerate() {
        assert!((a - b).abs() <= 1e-5 * b.abs() + 1e-9, "value {i}: banded {a}, one dispatch {b}");
    }
    assert_eq!(banded.timings.upsample_recomputed_pixels.unwrap().median, others as f64);
}
