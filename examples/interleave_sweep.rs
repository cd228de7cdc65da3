//! The interleaving benchmark of issue 5 (a benchmark, not a test): RSM and
//! SII at 1024 VPLs (and SII at 64, where the thesis found interleaving
//! slower), patterns 1x1 … 8x8, both split implementations, per-stage
//! times, the speed-up of the whole indirect span and of the lighting
//! stage, and the error against `exhaustive` and against the same
//! technique not interleaved; then the four VPL assignments and the
//! thesis' unscaled SII subsets. Prints markdown tables.
//!
//!     cargo run --release --example interleave_sweep              # thesis sizes
//!     cargo run --release --example interleave_sweep -- --quick   # small, to try it
//!     … -- --reference ref.exr   # reuse (or write) the exhaustive image
use vplab::cli::render_job;
use vplab::metrics::{rmse, thesis_ssd};
use vplab::render::{render, RenderRun};
use vplab::vk::Validation;

fn run(args: &[String]) -> RenderRun {
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let parsed = render_job(&args).unwrap_or_else(|e| panic!("{args:?}: {e}"));
    let t = std::time::Instant::now();
    let r = render(&parsed, Validation::Off, true).unwrap_or_else(|e| panic!("{args:?}: {e}"));
    eprintln!("{:>7.1} s  {}", t.elapsed().as_secs_f64(), args.join(" "));
    r
}

fn stage(r: &RenderRun, name: &str) -> f64 {
    r.timings.stage(name).map(|s| s.ms.median).unwrap_or(0.0)
}

fn indirect_ms(r: &RenderRun) -> f64 {
    r.timings.indirect_ms.map(|s| s.median).unwrap_or(f64::NAN)
}

/// The lighting stage's time: the gather, or SII's splats with their depth pass.
fn lighting_ms(r: &RenderRun, technique: &str) -> f64 {
    if technique == "rsm" {
        stage(r, "gather")
    } else {
        stage(r, "splat_depth") + stage(r, "splat")
    }
}

fn main() {
    let argv: Vec<String> = std::env::args().collect();
    let quick = argv.iter().any(|a| a == "--quick");
    let (size, indirect, rsm) = if quick { ("320x192", "128x128", "320x192") } else { ("1280x768", "512x512", "1280x768") };
    let common: Vec<String> =
        ["--scene", "cornell", "--size", size, "--indirect-size", indirect, "--rsm-size", rsm, "--exposure", "1"]
            .iter()
            .map(|s| s.to_string())
            .collect();
    let go = |extra: &[&str]| run(&[&common[..], &extra.iter().map(|s| s.to_string()).collect::<Vec<_>>()].concat());

    // `--reference FILE.exr`: the exhaustive indirect image of an earlier run
    // at the same sizes (minutes on a CPU); written there otherwise.
    let cache = argv.iter().position(|a| a == "--reference").map(|i| std::path::PathBuf::from(&argv[i + 1]));
    let cached = cache.as_ref().filter(|p| p.exists()).map(|p| image::open(p).expect("reference EXR").to_rgb32f().into_raw());
    let reference = match cached {
        Some(r) => r,
        None => {
            let r = go(&["--technique", "exhaustive", "--frames", "1", "--warmup", "0"]);
            if let Some(p) = &cache {
                vplab::output::write_exr(p, r.outputs.width, r.outputs.height, &r.outputs.indirect).expect("write the reference");
            }
            r.outputs.indirect.clone()
        }
    };
    // The SSD's display exposure: the one that maps the reference's 99th
    // percentile to 1 (the thesis' images are not calibrated).
    let exposure = {
        let mut v: Vec<f32> =
            reference.chunks(3).map(|p| 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2]).filter(|&y| y > 0.0).collect();
        v.sort_by(f32::total_cmp);
        1.0 / v[(v.len() - 1) * 99 / 100]
    };
    let frames = ["--frames", "10", "--warmup", "3"];

    println!("## Interleaving: time and error (cornell, {size}, indirect {indirect}, RSM {rsm}; medians of 10 frames after 3)\n");
    println!("Speed-up = indirect_ms at 1x1 / indirect_ms; lighting = gather (RSM) or splat_depth + splat (SII).");
    println!("SSD (thesis, exposure {exposure:.3}) and RMSE against the same technique at 1x1; RMSE against exhaustive.\n");
    println!("| technique | VPLs | pattern | split | split ms | lighting ms | merge ms | discontinuity ms | blur ms | upsample ms | indirect_ms | speed-up | lighting speed-up | SSD vs 1x1 | RMSE vs 1x1 | RMSE vs exhaustive |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (technique, vpls) in [("rsm", "1024"), ("sii", "1024"), ("sii", "64")] {
        let base = go(&[&["--technique", technique, "--vpls", vpls][..], &frames].concat());
        let row = |pattern: &str, split: &str, r: &RenderRun| {
            println!(
                "| {technique} | {vpls} | {pattern} | {split} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2}× | {:.2}× | {:.1} | {:.4e} | {:.4e} |",
                stage(r, "split"),
                lighting_ms(r, technique),
                stage(r, "merge"),
                stage(r, "discontinuity"),
                stage(r, "blur"),
                stage(r, "upsample"),
                indirect_ms(r),
                indirect_ms(&base) / indirect_ms(r),
                lighting_ms(&base, technique) / lighting_ms(r, technique),
                thesis_ssd(&r.outputs.indirect, &base.outputs.indirect, exposure),
                rmse(&r.outputs.indirect, &base.outputs.indirect),
                rmse(&r.outputs.indirect, &reference),
            );
        };
        row("1x1", "–", &base);
        for split in ["direct", "remap"] {
            let r =
                go(&[&["--technique", technique, "--vpls", vpls, "--interleave", "always", "--split", split][..], &frames]
                    .concat());
            row("1x1 (stages on)", split, &r);
        }
        for pattern in ["2x2", "2x4", "4x4", "8x8"] {
            for split in ["direct", "remap"] {
                let r =
                    go(&[&["--technique", technique, "--vpls", vpls, "--pattern", pattern, "--split", split][..], &frames]
                        .concat());
                row(pattern, split, &r);
            }
        }
    }

    println!("\n## VPL assignment (1024 VPLs, one frame each): RMSE against exhaustive, and against the same technique at 1x1\n");
    println!("| technique | pattern | contiguous | strided | random | coherent | unscaled (strided) |");
    println!("|---|---|---|---|---|---|---|");
    for technique in ["rsm", "sii"] {
        let one = ["--frames", "1", "--warmup", "0"];
        let base = go(&[&["--technique", technique, "--vpls", "1024"][..], &one].concat());
        for pattern in ["2x2", "4x4", "8x8"] {
            let mut cells = Vec::new();
            for (assign, weights) in [
                ("contiguous", "scaled"),
                ("strided", "scaled"),
                ("random", "scaled"),
                ("coherent", "scaled"),
                ("strided", "unscaled"),
            ] {
                let r = go(&[
                    &["--technique", technique, "--vpls", "1024", "--pattern", pattern, "--vpl-assign", assign][..],
                    &["--subset-weights", weights],
                    &one,
                ]
                .concat());
                cells.push(format!(
                    "{:.4e} / {:.4e}",
                    rmse(&r.outputs.indirect, &reference),
                    rmse(&r.outputs.indirect, &base.outputs.indirect)
                ));
            }
            println!("| {technique} | {pattern} | {} |", cells.join(" | "));
        }
    }
}
