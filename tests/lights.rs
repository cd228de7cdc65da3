//! Every light of a scene in one frame: `cornell-lights` (the Cornell box
//! with its ceiling spot, a weak point light and a narrow spot on the tall
//! block) and lights given on the command line. Direct light and the
//! exhaustive sum are linear in the lights (all together equal the sum of
//! each alone); so is the ground truth, within its noise; the VPL budget
//! shares the N VPLs by each light's measured flux, every lit light one at
//! least, and that budget beats the equal split at 1024 VPLs.
mod common;
use common::{render_on_checked, validated_gpu};
use vplab::render::RenderRun;

const SMALL: [&str; 6] = ["--size", "160x96", "--indirect-size", "80x48", "--frames", "1"];

/// `cornell-lights` at a small size (an RSM of 64² unless `extra` gives one).
fn lights_scene(gpu: &std::sync::Arc<vplab::vk::Gpu>, extra: &[&str]) -> RenderRun {
    let rsm: &[&str] = if extra.contains(&"--rsm-size") { &[] } else { &["--rsm-size", "64x64"] };
    let args = [&["--scene", "cornell-lights", "--warmup", "0", "--exposure", "1"][..], &SMALL[..], rsm, extra].concat();
    render_on_checked(gpu, &args, false)
}

fn sum(images: &[&[f32]]) -> Vec<f64> {
    (0..images[0].len()).map(|i| images.iter().map(|im| im[i] as f64).sum()).collect()
}

/// (relative energy difference, relative RMS per pixel) of `got` against `want`.
fn compare(got: &[f32], want: &[f64]) -> (f64, f64) {
    let energy_got: f64 = got.iter().map(|&v| v as f64).sum();
    let energy_want: f64 = want.iter().sum();
    let (mut squares, mut level, mut n) = (0.0, 0.0, 0);
    for (g, w) in got.chunks_exact(3).zip(want.chunks_exact(3)) {
        let lw = w.iter().sum::<f64>();
        if lw > 0.0 {
            squares += g.iter().zip(w).map(|(&a, b)| (a as f64 - b).powi(2)).sum::<f64>();
            level += w.iter().map(|b| b * b).sum::<f64>();
            n += 1;
        }
    }
    assert!(n > 100, "{n} lit pixels");
    (energy_got / energy_want - 1.0, (squares / level).sqrt())
}

#[test]
fn direct_and_exhaustive_with_every_light_equal_the_sum_of_each_alone() {
    let gpu = validated_gpu();
    let all = lights_scene(&gpu, &["--technique", "exhaustive"]);
    let alone: Vec<RenderRun> =
        (0..3).map(|i| lights_scene(&gpu, &["--technique", "exhaustive", "--light", &i.to_string()])).collect();
    let direct = sum(&alone.iter().map(|r| &r.outputs.direct[..]).collect::<Vec<_>>());
    let indirect = sum(&alone.iter().map(|r| &r.outputs.indirect[..]).collect::<Vec<_>>());
    let (de, dr) = compare(&all.outputs.direct, &direct);
    let (ie, ir) = compare(&all.outputs.indirect, &indirect);
    eprintln!("direct: energy {de:+.2e}, RMS {dr:.2e}; indirect: energy {ie:+.2e}, RMS {ir:.2e}");
    assert!(de.abs() < 0.005 && dr < 0.01, "direct: energy {de:+.4}, relative RMS {dr:.4}");
    assert!(ie.abs() < 0.005 && ir < 0.03, "indirect: energy {ie:+.4}, relative RMS {ir:.4}");
    // Each light alone lights something: the sum is not one light's image.
    for (i, r) in alone.iter().enumerate() {
        let e: f64 = r.outputs.indirect.iter().map(|&v| v as f64).sum();
        assert!(e > 0.01 * indirect.iter().sum::<f64>(), "light {i} alone gives {e}");
    }
    // The frame's stages name each light's RSM; timings.json lists the lights.
    let names: Vec<&str> = all.timings.stages.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(&names[..3], ["rsm.light0", "rsm.light1", "rsm.light2"]);
    let lights = all.parameters["lights"].as_array().unwrap();
    assert_eq!(lights.len(), 3);
    assert_eq!(lights[1]["name"], "weak point");
    assert_eq!(lights[1]["layers"], serde_json::json!([1, 6]));
}

#[test]
fn the_budget_shares_the_vpls_by_measured_flux_every_lit_light_one_at_least() {
    let gpu = validated_gpu();
    let run = lights_scene(&gpu, &["--technique", "sii", "--vpls", "1024", "--rsm-size", "128x128"]);
    let lights = run.parameters["lights"].as_array().unwrap();
    let shares: Vec<f64> = lights.iter().map(|l| l["flux_share"].as_f64().unwrap()).collect();
    let vpls: Vec<u64> = lights.iter().map(|l| l["vpls"].as_u64().unwrap()).collect();
    eprintln!("flux shares {shares:?}, VPLs {vpls:?}");
    assert!((shares.iter().sum::<f64>() - 1.0).abs() < 1e-9);
    assert_eq!(vpls.iter().sum::<u64>(), 1024);
    // About 20 : 5 : 1, as the scene's lights were chosen.
    let ratio = |a: usize, b: usize| shares[a] / shares[b];
    assert!((12.0..32.0).contains(&ratio(0, 2)) && (2.5..8.0).contains(&ratio(1, 2)), "{shares:?}");
    for (s, &n) in shares.iter().zip(&vpls) {
        assert!((n as f64 - s * 1024.0).abs() <= 1.0, "{n} VPLs for a share of {s}");
    }
    // The reflected flux is the shares' quantity: its channels are positive.
    for l in lights {
        assert!(l["reflected_flux_w"].as_array().unwrap().iter().all(|c| c.as_f64().unwrap() > 0.0), "{l}");
    }
    // Equal: a third each.
    let equal = lights_scene(&gpu, &["--technique", "rsm", "--vpls", "1024", "--light-budget", "equal"]);
    let vpls: Vec<u64> = equal.parameters["lights"].as_array().unwrap().iter().map(|l| l["vpls"].as_u64().unwrap()).collect();
    assert_eq!(vpls, [342, 341, 341]);
    // A light whose share is far below one VPL still gets one.
    let tiny = lights_scene(
        &gpu,
        &["--technique", "rsm", "--vpls", "16", "--spot", "0.278,0.5478,0.2795:0,-1,0:26:1", "--point", "0.12,0.45,0.12:1e-6"],
    );
    let vpls: Vec<u64> = tiny.parameters["lights"].as_array().unwrap().iter().map(|l| l["vpls"].as_u64().unwrap()).collect();
    assert_eq!(vpls, [15, 1]);
}

/// RMSE of `got` against `want` over every channel.
fn rmse(got: &[f32], want: &[f32]) -> f64 {
    (got.iter().zip(want).map(|(&a, &b)| (a as f64 - b as f64).powi(2)).sum::<f64>() / got.len() as f64).sqrt()
}

/// The gather uses one set of offsets for every pixel, so one image's
/// error is one draw of a correlated error (seed to seed its RMSE varies by
/// ±25 % here): each budget's error is the RMS over six seeds.
#[test]
fn the_flux_budget_beats_the_equal_split_at_1024_vpls() {
    let gpu = validated_gpu();
    let rsm = ["--rsm-size", "128x128"];
    let reference = lights_scene(&gpu, &[&["--technique", "exhaustive"][..], &rsm].concat());
    for technique in ["sii", "rsm"] {
        let error = |budget: &str| {
            let squares: f64 = (1..=6)
                .map(|seed| {
                    let seed = seed.to_string();
                    let args = ["--technique", technique, "--vpls", "1024", "--light-budget", budget, "--seed", &seed];
                    let run = lights_scene(&gpu, &[&args[..], &rsm].concat());
                    rmse(&run.outputs.indirect, &reference.outputs.indirect).powi(2)
                })
                .sum();
            (squares / 6.0).sqrt()
        };
        let (flux, equal) = (error("flux"), error("equal"));
        eprintln!("{technique}: RMSE flux {flux:.4e}, equal {equal:.4e} ({:.3}×)", flux / equal);
        assert!(flux <= 0.9 * equal, "{technique}: the flux budget's RMSE {flux:.4e} against the equal split's {equal:.4e}");
    }
}

/// Σ of every channel of `image`, and its standard error from the ground
/// truth's per-pixel standard errors (pixels are independent).
fn energy_and_error(run: &RenderRun) -> (f64, f64) {
    let se = run.outputs.indirect_stderr.as_ref().expect("the ground truth's standard error");
    (run.outputs.indirect.iter().map(|&v| v as f64).sum(), se.iter().map(|&s| (s as f64).powi(2)).sum::<f64>().sqrt())
}

fn ground_truth(gpu: &std::sync::Arc<vplab::vk::Gpu>, extra: &[&str]) -> RenderRun {
    let args =
        [&["--technique", "groundtruth", "--size", "96x64", "--spp", "256", "--target-error", "0", "--exposure", "1"][..], extra];
    render_on_checked(gpu, &args.concat(), false)
}

#[test]
fn the_ground_truth_with_every_light_is_the_sum_of_each_alone_within_its_noise() {
    let gpu = validated_gpu();
    let scene = ["--scene", "cornell-lights"];
    let all = ground_truth(&gpu, &scene);
    let alone: Vec<RenderRun> =
        (0..3).map(|i| ground_truth(&gpu, &[&scene[..], &["--light", &i.to_string()]].concat())).collect();
    // Direct light: one shadow ray per light and pixel, the same rays.
    let direct = sum(&alone.iter().map(|r| &r.outputs.direct[..]).collect::<Vec<_>>());
    let (de, dr) = compare(&all.outputs.direct, &direct);
    assert!(de.abs() < 1e-5 && dr < 1e-5, "direct: energy {de:+.3e}, RMS {dr:.3e}");
    let (e, se) = energy_and_error(&all);
    let parts: Vec<(f64, f64)> = alone.iter().map(energy_and_error).collect();
    let (sum_e, sum_var) = parts.iter().fold((0.0, 0.0), |(a, v), &(e, s)| (a + e, v + s * s));
    let z = (e - sum_e) / (se * se + sum_var).sqrt();
    eprintln!("ground truth: all {e:.4} ± {se:.4}, sum of each alone {sum_e:.4} ± {:.4} (z = {z:+.2})", sum_var.sqrt());
    assert!(z.abs() < 4.0, "z = {z}");
    assert!(se < 0.02 * e, "the test has the precision it claims: {se} of {e}");
    // Every light was traced: a shadow ray to each per bounce.
    assert_eq!(all.parameters["lights"][2]["name"], "block spot");
}

/// Beyond `lights::TRACE_EVERY_LIGHT_MAX` lights the ground truth chooses
/// one per surface by power: 33 point lights at one place, of intensities
/// k·I/561 (k = 1…33: unequal choices), light the box as one light of I
/// does. (Before each strategy's density was that of choosing, a light's
/// term was counted 3.2 times.)
#[test]
fn lights_chosen_by_power_light_as_the_one_light_they_add_up_to() {
    let gpu = validated_gpu();
    let (position, intensity) = ("0.278,0.45,0.28", 0.4f32);
    let one = ground_truth(&gpu, &["--point", &format!("{position}:{intensity}")]);
    let parts: Vec<String> = (1..=33).map(|k| format!("{position}:{}", intensity * k as f32 / 561.0)).collect();
    let many: Vec<&str> = parts.iter().flat_map(|p| ["--point", p.as_str()]).collect();
    let chosen = ground_truth(&gpu, &many);
    let (de, dr) = compare(&chosen.outputs.direct, &one.outputs.direct.iter().map(|&v| v as f64).collect::<Vec<_>>());
    assert!(de.abs() < 1e-4 && dr < 1e-4, "direct: energy {de:+.3e}, RMS {dr:.3e}");
    let ((a, sa), (b, sb)) = (energy_and_error(&one), energy_and_error(&chosen));
    let z = (b - a) / (sa * sa + sb * sb).sqrt();
    eprintln!("one light {a:.4} ± {sa:.4}, 33 chosen by power {b:.4} ± {sb:.4} (z = {z:+.2})");
    assert!(z.abs() < 4.0, "z = {z}");
    let p = chosen.parameters["lights"][32]["select_probability"].as_f64().unwrap();
    assert!((p - 33.0 / 561.0).abs() < 1e-6, "{p}");
}
