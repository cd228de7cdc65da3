//! Estimator bias per light kind (issue 15; a measurement, not a test):
//! every sampled estimator's image energy, averaged over seeds, against
//! `exhaustive` on the same RSM, for a sun, a narrow spot, a wide spot (cube
//! RSM) and a point light. Prints a markdown table: mean ratio ± its standard
//! error over the seeds, and the RMSE against exhaustive.
//!
//!     cargo run --release --example bias_sweep                 # 16 seeds
//!     cargo run --release --example bias_sweep -- --seeds 4   # quicker
//!     … -- --vpls 1024 --rsm-size 64x64 --only sii
//!     … -- --scene PATH.glb --light "--point 0,2.5,0:20"   # one scene instead of the four lights
use vplab::cli::render_job;
use vplab::render::{open_gpu, render_on};
use vplab::vk::Validation;

/// (label, scene arguments): one per light kind.
pub const LIGHTS: [(&str, &[&str]); 4] = [
    ("sun (corner)", &["--scene", "corner"]),
    ("narrow spot 26° (cornell)", &["--scene", "cornell"]),
    ("wide spot 80° (cornell)", &["--scene", "cornell", "--spot", "0.278,0.5,0.2795:0,-1,0:80:1"]),
    ("point (corner)", &["--scene", "corner", "--point", "0.5,0.3,0.5:1"]),
];

pub const ESTIMATORS: [(&str, &[&str]); 12] = [
    ("rsm consistent", &["--technique", "rsm"]),
    ("rsm paper", &["--technique", "rsm", "--rsm-weights", "paper"]),
    ("sii grid", &["--technique", "sii", "--vpl-sampling", "grid"]),
    ("sii importance", &["--technique", "sii"]),
    ("sii importance, texel disc", &["--technique", "sii", "--vpl-disc-area", "texel"]),
    ("sii grid, texel disc", &["--technique", "sii", "--vpl-sampling", "grid", "--vpl-disc-area", "texel"]),
    ("sii 8x8, unbounded", &["--technique", "sii", "--pattern", "8x8", "--splat-threshold", "0"]),
    ("sii importance, unbounded", &["--technique", "sii", "--splat-threshold", "0"]),
    ("rsm 2x2", &["--technique", "rsm", "--pattern", "2x2"]),
    ("rsm 8x8", &["--technique", "rsm", "--pattern", "8x8"]),
    ("sii 2x2", &["--technique", "sii", "--pattern", "2x2"]),
    ("sii 8x8", &["--technique", "sii", "--pattern", "8x8"]),
];

fn energy(v: &[f32]) -> f64 {
    v.iter().map(|&x| x as f64).sum()
}

fn main() {
    let argv: Vec<String> = std::env::args().collect();
    let opt = |name: &str, default: &str| -> String {
        argv.iter().position(|a| a == name).map(|i| argv[i + 1].clone()).unwrap_or_else(|| default.to_string())
    };
    let seeds: u64 = opt("--seeds", "16").parse().unwrap();
    let vpls = opt("--vpls", "256");
    let rsm = opt("--rsm-size", "32x32");
    let size = opt("--size", "64x48");
    // `--only PREFIX`: the estimators whose name starts with it.
    let only = opt("--only", "");
    // `--scene PATH --light "ARGS"`: that scene under that light instead.
    let custom: Vec<String> = match argv.iter().position(|a| a == "--scene") {
        Some(i) => {
            let mut v = vec!["--scene".to_string(), argv[i + 1].clone()];
            v.extend(opt("--light", "").split_whitespace().map(String::from));
            v
        }
        None => Vec::new(),
    };
    let custom_refs: Vec<&str> = custom.iter().map(String::as_str).collect();
    let custom_label = custom.join(" ");
    let lights: Vec<(&str, &[&str])> =
        if custom.is_empty() { LIGHTS.to_vec() } else { vec![(custom_label.as_str(), &custom_refs[..])] };
    let gpu_args = vplab::domain::GpuRequest::default();
    let gpu = open_gpu(&gpu_args, Validation::Off).expect("a Vulkan device");
    let sizes = ["--size", &size, "--indirect-size", &size, "--rsm-size", &rsm, "--frames", "1", "--warmup", "0"];
    println!("## Image energy against exhaustive ({seeds} seeds, {vpls} VPLs, {size}, RSM {rsm})\n");
    println!("| light | estimator | energy / exhaustive | ± s.e. | RMSE / mean |");
    println!("|---|---|---|---|---|");
    for (light, scene) in lights {
        let render = |extra: &[&str]| {
            let args: Vec<&str> = scene.iter().chain(&sizes).chain(extra).copied().collect();
            let parsed = render_job(&args).unwrap_or_else(|e| panic!("{args:?}: {e}"));
            render_on(&gpu, &parsed, true, false).unwrap_or_else(|e| panic!("{args:?}: {e}")).outputs.indirect
        };
        let reference = render(&["--technique", "exhaustive"]);
        let (e_ref, n) = (energy(&reference), reference.len() as f64);
        for (name, estimator) in ESTIMATORS.iter().filter(|(name, _)| name.starts_with(only.as_str())) {
            let (mut ratios, mut mse) = (Vec::new(), 0.0);
            for seed in 1..=seeds {
                let s = seed.to_string();
                let extra: Vec<&str> = estimator.iter().copied().chain(["--vpls", vpls.as_str(), "--seed", &s]).collect();
                let image = render(&extra);
                ratios.push(energy(&image) / e_ref);
                mse += image.iter().zip(&reference).map(|(a, b)| ((a - b) as f64).powi(2)).sum::<f64>() / n;
            }
            let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
            let var = ratios.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (ratios.len() as f64 - 1.0).max(1.0);
            let rmse = (mse / seeds as f64).sqrt() / (e_ref / n);
            println!("| {light} | {name} | {mean:.4} | {:.4} | {rmse:.3} |", (var / ratios.len() as f64).sqrt());
        }
    }
}
