//! The ground truth (`--technique groundtruth`, src/trace/, shaders/trace.comp)
//! against values computed here: the corner's exact one-bounce irradiance
//! (no occluder: it must agree within its own stated standard error), and,
//! with occluders, an independent CPU estimate by brute-force ray casting.
mod common;
use common::{dvec, form_factor, px3, render_checked, FLOOR, WALL};
use glam::DVec3;
use vplab::scene::builtin::{CORNER_FLOOR_ALBEDO, CORNER_WALL_ALBEDO};

/// Per pixel of a corner render: (exact E, traced E, its standard error).
fn corner_pixels(run: &vplab::render::RenderRun) -> Vec<(f64, f64, f64)> {
    let o = &run.outputs;
    let stderr = o.indirect_stderr.as_ref().expect("groundtruth writes indirect_stderr");
    let e_sun = 1.0 / 2f64.sqrt();
    let (b_floor, b_wall) = (CORNER_FLOOR_ALBEDO as f64 * e_sun, CORNER_WALL_ALBEDO as f64 * e_sun);
    let mut out = Vec::new();
    for i in 0..(o.width * o.height) as usize {
        let n = dvec(px3(&o.normal, i));
        let x = dvec(px3(&o.position, i));
        // Away from the seam, where a pixel's footprint straddles both quads.
        let exact = if (n - DVec3::X).length() < 1e-2 && x.y > 0.02 {
            b_floor * form_factor(x, DVec3::X, &FLOOR)
        } else if (n - DVec3::Y).length() < 1e-2 && x.x > 0.02 {
            b_wall * form_factor(x, DVec3::Y, &WALL)
        } else {
            continue;
        };
        out.push((exact, px3(&o.indirect, i)[0] as f64, px3(stderr, i)[0] as f64));
    }
    out
}

#[test]
fn corner_ground_truth_matches_the_exact_irradiance_within_its_standard_error() {
    let run = render_checked(&[
        "--scene",
        "corner",
        "--technique",
        "groundtruth",
        "--size",
        "96x72",
        "--spp",
        "256",
        "--target-error",
        "0",
    ]);
    let px = corner_pixels(&run);
    eprintln!("{} pixels", px.len());
    assert!(px.len() > 1500, "{} pixels", px.len());
    // z-scores: unbiased with a right standard error, they are about N(0, 1).
    let z: Vec<f64> = px.iter().map(|&(exact, got, se)| (got - exact) / se.max(1e-12)).collect();
    let mean_z = z.iter().sum::<f64>() / z.len() as f64;
    let within_3 = z.iter().filter(|z| z.abs() < 3.0).count() as f64 / z.len() as f64;
    let rms_z = (z.iter().map(|z| z * z).sum::<f64>() / z.len() as f64).sqrt();
    eprintln!("mean z {mean_z}, within 3 s.e. {within_3}, rms z {rms_z}");
    // The mean of n z-scores has a standard error of 1/√n (a bias of 1% of a
    // pixel's standard error over 2000 pixels is 0.45 of that).
    assert!(mean_z.abs() < 4.0 / (z.len() as f64).sqrt() + 0.05, "mean z {mean_z}");
    assert!(within_3 > 0.98, "{within_3} of the pixels within 3 standard errors");
    assert!((0.8..1.25).contains(&rms_z), "rms z {rms_z}: the stated standard error is off");
    // And the energy: the image's sum within 0.5% of the exact.
    let (got, exact): (f64, f64) = px.iter().fold((0.0, 0.0), |(a, b), p| (a + p.1, b + p.0));
    assert!((got / exact - 1.0).abs() < 5e-3, "energy {got} vs exact {exact}");
    let gt = &run.parameters["groundtruth"];
    assert_eq!(gt["spp"], 256, "{gt}");
}
