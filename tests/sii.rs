//! Splatting indirect illumination against the exhaustive sum and the
//! exact corner irradiance, and the properties of its VPL selection
//! (hierarchical warping) and of its bounded splats (SPEC §4).
mod common;
use common::{corner_exact, dvec, px3, render_checked, render_checked_with};
use vplab::render::RenderRun;

fn render(scene: &str, technique: &str, args: &[&str], keep: bool) -> RenderRun {
    let mut all = vec!["--scene", scene, "--technique", technique, "--frames", "1", "--warmup", "0"];
    all.extend(args);
    render_checked_with(&all, keep)
}

/// Largest per-pixel difference of `a` from `b`, relative to b's pixel
/// (floored at 1e-4 of b's largest value).
fn worst_relative(a: &[f32], b: &[f32]) -> f64 {
    let largest = b.iter().cloned().fold(0.0f32, f32::max) as f64;
    assert!(largest > 0.0, "no indirect light at all");
    a.chunks(3)
        .zip(b.chunks(3))
        .map(|(x, y)| {
            let scale = y.iter().cloned().fold(0.0f32, f32::max) as f64 + 1e-4 * largest;
            x.iter().zip(y).map(|(p, q)| (*p as f64 - *q as f64).abs()).fold(0.0, f64::max) / scale
        })
        .fold(0.0, f64::max)
}

#[test]
fn sii_with_every_texel_selected_equals_exhaustive() {
    // Scatter and gather compute the same sum: a sun, the Cornell box's
    // spot, and a point light's six cube faces (stacked in the atlas).
    let cases: [(&str, &str, &[&str]); 3] =
        [("corner", "32x24", &[]), ("cornell", "24x24", &[]), ("corner", "12x12", &["--point", "0.5,0.3,0.5:1"])];
    for (scene, rsm, extra) in cases {
        let (w, h): (u32, u32) = rsm.split_once('x').map(|(a, b)| (a.parse().unwrap(), b.parse().unwrap())).unwrap();
        let sizes = [&["--size", "40x32", "--indirect-size", "40x32", "--rsm-size", rsm][..], extra].concat();
        let exhaustive = render(scene, "exhaustive", &sizes, false);
        let layers = exhaustive.parameters["indirect"]["rsm_layers"].as_u64().unwrap() as u32;
        let count = (w * h * layers).to_string();
        let grid = [&sizes[..], &["--vpls", &count, "--vpl-sampling", "grid", "--splat-threshold", "0"]].concat();
        let sii = render(scene, "sii", &grid, true);
        let worst = worst_relative(&sii.outputs.indirect, &exhaustive.outputs.indirect);
        assert!(worst < 2e-5, "{scene} {rsm}×{layers}: SII differs from exhaustive by {worst:e} (relative)");
        // Every texel once, in order, with weight 1.
        let vpls = sii.vpls.as_ref().unwrap();
        for (i, (texel, weight)) in vpls.texels.iter().zip(&vpls.weights).enumerate() {
            let i = i as u32;
            let row = i / w;
            assert_eq!(*texel, [i % w, row % h, row / h], "{scene}: VPL {i}");
            assert!((weight - 1.0).abs() < 1e-6, "{scene}: VPL {i} weighs {weight}");
        }
    }
}

#[test]
fn importance_warping_shares_samples_as_the_flux() {
    // The sun from behind the wall's top: the floor and the wall's back
    // share the RSM unevenly. 64² texels, so the hierarchy's halves are the
    // map's halves; 1024 = 32 × 32 grid cells.
    let run = render(
        "corner",
        "sii",
        &["--sun", "0.3,-1,0.2:1", "--size", "16x16", "--indirect-size", "16x16", "--rsm-size", "64x64", "--vpls", "1024"],
        true,
    );
    let rsm = run.rsm.as_ref().unwrap();
    let vpls = run.vpls.as_ref().unwrap();
    let flux = |s: u32, t: u32| rsm.flux[(t * 64 + s) as usize].iter().cloned().fold(0.0f32, f32::max) as f64;
    let total: f64 = (0..64).flat_map(|t| (0..64).map(move |s| (s, t))).map(|(s, t)| flux(s, t)).sum();
    assert!((vpls.total_flux - total).abs() < 1e-4 * total, "GPU total {} vs {total}", vpls.total_flux);
    let region = |s0: u32, s1: u32, t0: u32, t1: u32| -> (f64, f64) {
        let f: f64 = (t0..t1).flat_map(|t| (s0..s1).map(move |s| (s, t))).map(|(s, t)| flux(s, t)).sum();
        let n = vpls.texels.iter().filter(|p| (s0..s1).contains(&p[0]) && (t0..t1).contains(&p[1])).count();
        (f / total, n as f64 / 1024.0)
    };
    // Vertically first: the upper and lower halves get their share of the
    // grid's 32 rows.
    let (f_upper, n_upper) = region(0, 64, 0, 32);
    assert!(f_upper > 0.05 && f_upper < 0.95, "the test needs flux in both halves ({f_upper})");
    assert!((f_upper - n_upper).abs() <= 1.0 / 32.0, "upper half: flux {f_upper}, samples {n_upper}");
    // Then within each half, its left and right parts, to a column of 32.
    for (t0, t1, f_half, n_half) in [(0, 32, f_upper, n_upper), (32, 64, 1.0 - f_upper, 1.0 - n_upper)] {
        let (f_left, n_left) = region(0, 32, t0, t1);
        let expected = f_left / f_half * n_half;
        assert!((n_left - expected).abs() <= n_half / 32.0 + 1e-9, "rows {t0}..{t1}: left {n_left} vs {expected}");
    }
    // Each sample is the texel's flux over its probability: with equal
    // cells every VPL carries S/N, and the weights sum to S over the flux
    // (this catches a weight computed from another texel than the one
    // stored, or from a hierarchy that disagrees with the RSM).
    let mut sum = 0.0;
    for (p, w) in vpls.texels.iter().zip(&vpls.weights) {
        let l = flux(p[0], p[1]);
        assert!(l > 0.0, "a texel without flux was chosen: {p:?}");
        let carried = *w as f64 * l;
        assert!((carried - total / 1024.0).abs() < 1e-3 * total / 1024.0, "{p:?} carries {carried}");
        sum += carried;
    }
    assert!((sum - total).abs() < 1e-4 * total, "Σ w·L = {sum}, S = {total}");
}

#[test]
fn importance_with_uniform_flux_is_the_grid() {
    // The sun straight down on the floor: every floor texel reflects alike,
    // and the wall (edge-on) nothing. Warping the grid over the floor's
    // texels then chooses them as evenly as the grid does over the map.
    // Cell centres first (each its own texel), then the default jittered
    // points (which may share a texel), whose weights are the same.
    for jitter in ["false", "true"] {
        let args = [
            "--sun",
            "0,-1,0:1",
            "--size",
            "16x16",
            "--indirect-size",
            "16x16",
            "--rsm-size",
            "32x32",
            "--vpls",
            "256",
            "--vpl-jitter",
            jitter,
        ];
        let run = render("corner", "sii", &args, true);
        let vpls = run.vpls.as_ref().unwrap();
        let rsm = run.rsm.as_ref().unwrap();
        let lit: Vec<f32> = rsm.flux.iter().map(|f| f.iter().cloned().fold(0.0f32, f32::max)).filter(|&l| l > 0.0).collect();
        let spread = lit.iter().cloned().fold(0.0f32, f32::max) / lit.iter().cloned().fold(f32::MAX, f32::min);
        assert!(spread < 1.01, "the floor's texels differ by {spread}");
        let expected = lit.len() as f64 / 256.0;
        for w in &vpls.weights {
            assert!(
                (*w as f64 - expected).abs() < 0.01 * expected,
                "jitter {jitter}: weight {w}, expected the cell's {expected} texels"
            );
        }
        if jitter == "false" {
            let mut distinct = vpls.texels.clone();
            distinct.sort();
            distinct.dedup();
            assert_eq!(distinct.len(), 256, "grid cells of equal flux share texels");
        }
    }
}

#[test]
fn corner_importance_1024_within_5_percent_of_the_exact_irradiance() {
    let run = render(
        "corner",
        "sii",
        &["--size", "96x72", "--indirect-size", "96x72", "--rsm-size", "160x160", "--vpls", "1024"],
        false,
    );
    let o = &run.outputs;
    let mut rel = Vec::new();
    for i in 0..(o.width * o.height) as usize {
        let got = px3(&o.indirect, i)[0] as f64;
        // Away from the corner line, where both quads are at least 0.05 apart.
        let Some(exact) = corner_exact(dvec(px3(&o.position, i)), dvec(px3(&o.normal, i)), 0.05) else { continue };
        rel.push((got - exact).abs() / exact);
    }
    assert!(rel.len() > 1000, "{} pixels compared", rel.len());
    rel.sort_by(f64::total_cmp);
    let median = rel[rel.len() / 2];
    assert!(median < 0.05, "median relative error {median} over {} pixels", rel.len());
}

fn rmse(a: &[f32], b: &[f32]) -> f64 {
    (a.iter().zip(b).map(|(x, y)| ((x - y) as f64).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
}

#[test]
fn sii_converges_to_exhaustive() {
    let sizes = ["--size", "48x40", "--indirect-size", "48x40", "--rsm-size", "64x48"];
    let reference = render("cornell", "exhaustive", &sizes, false).outputs.indirect;
    for sampling in ["grid", "importance"] {
        let e: Vec<f64> = ["64", "256", "1024"]
            .iter()
            .map(|n| {
                let args = [&sizes[..], &["--vpls", n, "--vpl-sampling", sampling]].concat();
                rmse(&render("cornell", "sii", &args, false).outputs.indirect, &reference)
            })
            .collect();
        assert!(e[0] > e[1] && e[1] > e[2], "{sampling}: errors do not fall with N: {e:?}");
        assert!(e[2] < 0.5 * e[0], "{sampling}: error at 1024 VPLs is not well below 64's: {e:?}");
    }
}

#[test]
fn bounded_splats_lose_at_most_their_cut() {
    // One VPL carrying the whole bounce: where it adds at least τ the
    // bounded splat is exactly the unbounded one; elsewhere it loses < τ.
    // The point kernel (k = 0): a VPL standing for the whole map would
    // otherwise be spread over all of its area, and light nothing above τ.
    // The VPL at the centre of the map (its one cell's centre), then
    // anywhere in it (the default jittered point).
    for (scene, extra, jitter) in [
        ("corner", &[][..], "false"),
        ("cornell", &["--vpl-sampling", "grid"][..], "false"),
        ("corner", &[][..], "true"),
        ("cornell", &["--vpl-sampling", "grid"][..], "true"),
    ] {
        let one = [
            "--size",
            "64x48",
            "--indirect-size",
            "64x48",
            "--rsm-size",
            "64x64",
            "--vpls",
            "1",
            "--vpl-disc-scale",
            "0",
            "--vpl-jitter",
            jitter,
        ];
        let sizes = [&one[..], extra].concat();
        let bounded = render(scene, "sii", &[&sizes[..], &["--splat-threshold", "1"]].concat(), false);
        let unbounded = render(scene, "sii", &[&sizes[..], &["--splat-threshold", "0"]].concat(), false);
        let tau = bounded.parameters["indirect"]["splat_cut_irradiance_w_m2"].as_f64().unwrap();
        assert!(tau > 0.0);
        let (mut exact, mut cut) = (0, 0);
        for (b, u) in bounded.outputs.indirect.iter().zip(&unbounded.outputs.indirect) {
            let (b, u) = (*b as f64, *u as f64);
            assert!(b <= u && u - b <= tau * (1.0 + 1e-5), "{scene}: bounded {b}, unbounded {u}, τ {tau}");
            if u >= tau * (1.0 + 1e-3) {
                assert_eq!(b, u, "{scene}: a pixel the VPL lights above τ was cut");
                exact += 1;
            } else if b < u {
                cut += 1;
            }
        }
        assert!(exact > 50 && cut > 50, "{scene}, jitter {jitter}: {exact} pixels kept and {cut} cut (the test needs both)");
    }
}

#[test]
fn bounded_splats_lose_little_energy_at_the_default_threshold() {
    // The energy cut off at the default t, at most what the README states:
    // 0.1% in the closed Cornell box, 1% in the open corner (most of whose
    // bounce escapes, so that τ, set by the reflected power, is high there).
    for (scene, stated) in [("cornell", 0.001), ("corner", 0.01)] {
        let sizes = ["--size", "80x64", "--indirect-size", "80x64", "--rsm-size", "64x48", "--vpls", "256"];
        let run = |extra: &[&str]| render(scene, "sii", &[&sizes[..], extra].concat(), false);
        let energy = |r: &RenderRun| r.outputs.indirect.iter().map(|&v| v as f64).sum::<f64>();
        let lost = 1.0 - energy(&run(&[])) / energy(&run(&["--splat-threshold", "0"]));
        assert!((0.0..=stated).contains(&lost), "{scene}: bounded splats lose {lost} of the energy (README: at most {stated})");
    }
}

fn splat_fragments(r: &RenderRun) -> Option<u64> {
    r.timings.stages.iter().find(|s| s.name == "splat").unwrap().statistics.map(|st| st.fragment_shader_invocations)
}

#[test]
fn draw_modes_and_the_depth_test_change_the_work_not_the_image() {
    // A high threshold, so that splats are small and the depth test culls.
    let sizes = ["--size", "64x48", "--indirect-size", "32x24", "--rsm-size", "48x32", "--vpls", "128"];
    let with = |threshold: &str, extra: &[&str]| {
        render("cornell", "sii", &[&sizes[..], &["--splat-threshold", threshold], extra].concat(), false)
    };
    let run = |extra: &[&str]| with("10", extra);
    let instanced = run(&[]);
    for extra in [&["--splat-draws", "per-vpl"][..], &["--splat-depth-test", "false"]] {
        let other = run(extra);
        assert!(other.outputs.indirect == instanced.outputs.indirect, "{extra:?} changes the image");
    }
    let unbounded = with("0", &[]);
    let counted = (splat_fragments(&instanced), splat_fragments(&unbounded));
    if let (Some(b), Some(u)) = (common::statistics_or_skip(counted.0, "splat"), common::statistics_or_skip(counted.1, "splat")) {
        assert!(b < u / 2, "bounded splats shade {b} fragments, unbounded {u}");
    }
    let no_depth = run(&["--splat-depth-test", "false"]);
    let stages = |r: &RenderRun| r.timings.stages.iter().map(|s| s.name.clone()).collect::<Vec<_>>();
    assert!(stages(&instanced).contains(&"splat_depth".to_string()));
    assert!(!stages(&no_depth).contains(&"splat_depth".to_string()));
}

#[test]
fn bounded_splats_cover_their_lobes() {
    // The rectangles give the image that full-buffer splats give (the
    // fragment shader tests each lobe either way): bit for bit, at several
    // thresholds, indirect sizes, with and without the depth test, from a
    // camera inside the Cornell box and from one close to the corner line.
    let cases: [(&str, &[&str]); 6] = [
        ("cornell", &["--splat-threshold", "1", "--indirect-size", "64x48"]),
        ("cornell", &["--splat-threshold", "10", "--indirect-size", "21x16"]),
        ("cornell", &["--splat-threshold", "100", "--indirect-size", "37x23", "--splat-depth-test", "false"]),
        ("cornell", &["--splat-threshold", "10", "--indirect-size", "64x48", "--camera", "0.28,0.27,0.2:0.1,0.05,0.5:80"]),
        ("corner", &["--splat-threshold", "10", "--indirect-size", "32x24", "--camera", "0.1,0.04,0.3:0,0,0.6:70"]),
        ("corner", &["--splat-threshold", "3", "--indirect-size", "64x48", "--point", "0.5,0.3,0.5:1"]),
    ];
    for (scene, extra) in cases {
        let run = |coverage: &str| {
            let args = [&["--size", "64x48", "--rsm-size", "48x32", "--vpls", "256", "--splat-coverage", coverage][..], extra];
            render(scene, "sii", &args.concat(), false)
        };
        let (lobe, screen) = (run("lobe"), run("screen"));
        let lit = screen.outputs.indirect.iter().filter(|&&v| v > 0.0).count();
        assert!(lit > 150, "{scene} {extra:?}: only {lit} lit values");
        assert!(lobe.outputs.indirect == screen.outputs.indirect, "{scene} {extra:?}: the rectangles miss lit pixels");
        if let (Some(l), Some(s)) = (splat_fragments(&lobe), splat_fragments(&screen)) {
            assert!(l < s, "{scene} {extra:?}: rectangles shade {l} fragments, the whole buffer {s}");
        }
    }
}

#[test]
fn half_float_positions_address_every_texel_of_2048_wide_and_tall_atlases() {
    // Every texel as its own VPL, positions in R16G16_SFLOAT: a 2048×4 RSM,
    // and a point light's six 4×341 faces stacked into 2046 atlas rows.
    for (rsm, (w, h), light) in [("2048x4", (2048, 4), &[][..]), ("4x341", (4, 341), &["--point", "0.5,0.3,0.5:1"][..])] {
        let count = (w * h * if light.is_empty() { 1 } else { 6 }).to_string();
        let args = [
            &["--size", "16x16", "--indirect-size", "16x16", "--rsm-size", rsm, "--vpls", &count][..],
            &["--vpl-sampling", "grid", "--vpl-positions", "f16"],
            light,
        ];
        let run = render("corner", "sii", &args.concat(), true);
        assert_eq!(run.parameters["indirect"]["vpl_positions_format"], "R16G16_SFLOAT");
        for (i, texel) in run.vpls.as_ref().unwrap().texels.iter().enumerate() {
            let (s, row) = (i as u32 % w, i as u32 / w);
            assert_eq!(*texel, [s, row % h, row / h], "{rsm}: VPL {i}");
        }
    }
}

#[test]
fn sii_upsample_recomputes_with_the_same_vpls() {
    // One indirect sample: every pixel off its surface is recomputed, and
    // equals the full-resolution splats there.
    let sizes = |indirect: &'static str| ["--size", "48x36", "--indirect-size", indirect, "--rsm-size", "48x48", "--vpls", "64"];
    let one = render("corner", "sii", &sizes("1x1"), false);
    let full = render("corner", "sii", &sizes("48x36"), false).outputs.indirect;
    let o = &one.outputs;
    let centre_n = px3(&o.normal, 18 * 48 + 24);
    let mut others = 0;
    for i in 0..(o.width * o.height) as usize {
        let n = px3(&o.normal, i);
        if n == [0.0; 3] || n == centre_n {
            continue;
        }
        others += 1;
        let (e, f) = (px3(&o.indirect, i)[0], px3(&full, i)[0]);
        assert!((e - f).abs() <= 1e-5 * f.abs() + 1e-9, "pixel {i}: recomputed {e} vs splatted {f}");
    }
    assert!(others > 100);
    assert_eq!(one.timings.upsample_recomputed_pixels.unwrap().median, others as f64);
}

#[test]
fn sii_stages_are_timed_in_order() {
    let run = render_checked(&[
        "--technique",
        "sii",
        "--size",
        "32x24",
        "--indirect-size",
        "16x16",
        "--rsm-size",
        "32x24",
        "--vpls",
        "16",
        "--frames",
        "2",
        "--warmup",
        "1",
    ]);
    let names: Vec<_> = run.timings.stages.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["rsm", "gbuffer", "direct", "vpl_select", "splat_depth", "splat", "upsample", "composite"]);
    let p = &run.parameters["indirect"];
    assert_eq!(p["vpl_sampling"], "importance");
    assert_eq!(p["splat_draws"], "instanced");
    assert!(p["vpl_total_flux_w"].as_f64().unwrap() > 0.0);
}

#[test]
fn the_represented_disc_is_bounded_and_the_texel_disc_unbiased() {
    // Energy against exhaustive (importance, 64 VPLs, unbounded splats):
    // the texel disc is the exhaustive kernel, so only sampling noise
    // remains (measured −0.2%); the represented disc spreads a VPL over the
    // w texels it stands for, and is biased low near VPLs (measured −3.3%).
    let sizes = ["--size", "80x64", "--indirect-size", "80x64", "--rsm-size", "80x48"];
    let energy = |r: &RenderRun| r.outputs.indirect.iter().map(|&v| v as f64).sum::<f64>();
    let reference = energy(&render("cornell", "exhaustive", &sizes, false));
    let ratio = |disc: &str| {
        let args = [&sizes[..], &["--vpls", "64", "--splat-threshold", "0", "--vpl-disc-area", disc]].concat();
        energy(&render("cornell", "sii", &args, false)) / reference - 1.0
    };
    let (texel, represented) = (ratio("texel"), ratio("represented"));
    eprintln!("energy bias: texel {texel:+e}, represented {represented:+e}");
    assert!(texel.abs() < 0.01, "texel disc: energy off by {texel}");
    assert!((-0.05..-0.01).contains(&represented), "represented disc: energy off by {represented}");
    // The grazing sun on the corner with 64 grid VPLs: the represented disc
    // stays under the physical bound ρE/2 = 0.4 that the texel disc breaks.
    let grazing = ["--sun=-1,-0.01,0:1", "--size", "48x32", "--indirect-size", "24x16", "--rsm-size", "48x48", "--vpls", "64"];
    let max = |disc: &str| {
        // Cell centres: the grid's nearest VPLs sit where the texel disc is brightest.
        let args = [&grazing[..], &["--vpl-sampling", "grid", "--vpl-jitter", "false", "--vpl-disc-area", disc]].concat();
        render("corner", "sii", &args, false).outputs.indirect.iter().cloned().fold(0.0f32, f32::max)
    };
    let (texel, represented) = (max("texel"), max("represented"));
    eprintln!("grazing sun maximum: texel {texel}, represented {represented}");
    assert!(represented <= 0.4 && texel > 0.4, "represented {represented}, texel {texel} (bound 0.4)");
}
