//! The RSM benchmark of issue 3 (a benchmark, not a test): `vplab render
//! --technique rsm` at N = 64 … 1024 against `exhaustive` on the same RSM,
//! the truncation bias of r_max, the paper's weights, and what half-float
//! offsets cost at RSM sizes 512 … 4096. Prints markdown tables.
//!
//!     cargo run --release --example rsm_sweep            # thesis sizes
//!     cargo run --release --example rsm_sweep -- --quick # small, to try it
//!     … -- --reference ref.exr   # reuse (or write) the exhaustive image
//!     … -- --no-offsets          # skip the half-float offsets table
use vplab::cli::render_job;
use vplab::metrics::{rel_mse, rmse};
use vplab::render::{render, RenderRun};
use vplab::vk::Validation;

fn run(args: &[&str]) -> RenderRun {
    let parsed = render_job(args).unwrap_or_else(|e| panic!("{args:?}: {e}"));
    let t = std::time::Instant::now();
    let r = render(&parsed, Validation::Off, true).unwrap_or_else(|e| panic!("{args:?}: {e}"));
    eprintln!("{:>7.1} s  {}", t.elapsed().as_secs_f64(), args.join(" "));
    r
}

fn stage(r: &RenderRun, name: &str) -> f64 {
    r.timings.stage(name).map(|s| s.ms.median).unwrap_or(f64::NAN)
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let (size, indirect, rsm) = if quick { ("320x192", "128x128", "320x192") } else { ("1280x768", "512x512", "1280x768") };
    let common = ["--scene", "cornell", "--size", size, "--indirect-size", indirect, "--exposure", "1"];
    let with = |extra: &[&str]| -> Vec<String> { common.iter().chain(extra).map(|s| s.to_string()).collect() };
    let strs = |v: &Vec<String>| v.iter().map(String::as_str).collect::<Vec<_>>().join("\u{0}");
    let go = |v: Vec<String>| {
        let joined = strs(&v);
        let args: Vec<&str> = joined.split('\u{0}').collect();
        run(&args)
    };

    // `--reference FILE.exr`: the exhaustive indirect image of an earlier run
    // at the same sizes (it takes minutes on a CPU); written there otherwise.
    let argv: Vec<String> = std::env::args().collect();
    let cache = argv.iter().position(|a| a == "--reference").map(|i| std::path::PathBuf::from(&argv[i + 1]));
    let cached = cache.as_ref().filter(|p| p.exists()).map(|p| image::open(p).expect("reference EXR").to_rgb32f().into_raw());
    let (reference, exhaustive_ms) = match cached {
        Some(r) => (r, f64::NAN),
        None => {
            let r = go(with(&["--technique", "exhaustive", "--rsm-size", rsm, "--frames", "1", "--warmup", "0"]));
            let (w, h) = (r.outputs.width, r.outputs.height);
            if let Some(p) = &cache {
                vplab::output::write_exr(p, w, h, &r.outputs.indirect).expect("write the reference");
            }
            (r.outputs.indirect.clone(), stage(&r, "exhaustive"))
        }
    };
    println!("## RSM gather against exhaustive (Cornell box, {size}, indirect {indirect}, RSM {rsm})\n");
    println!("exhaustive: {exhaustive_ms:.0} ms for its one frame (a reference, not a timing)\n");
    println!("| N | r_max | weights | gather ms | upsample ms | indirect_ms | recomputed px | RMSE | relMSE |");
    println!("|---|---|---|---|---|---|---|---|---|");
    let row = |vpls: &str, radius: &str, weights: &str, frames: &str| {
        let r = go(with(&[
            "--technique",
            "rsm",
            "--rsm-size",
            rsm,
            "--vpls",
            vpls,
            "--rsm-radius",
            radius,
            "--rsm-weights",
            weights,
            "--frames",
            frames,
            "--warmup",
            "2",
        ]));
        let t = &r.timings;
        println!(
            "| {vpls} | {radius} | {weights} | {:.1} | {:.1} | {:.1} | {} | {:.4e} | {:.4e} |",
            stage(&r, "gather"),
            stage(&r, "upsample"),
            t.indirect_ms.map(|s| s.median).unwrap_or(f64::NAN),
            t.upsample_recomputed_pixels.map(|s| s.median).unwrap_or(f64::NAN),
            rmse(&r.outputs.indirect, &reference),
            rel_mse(&r.outputs.indirect, &reference),
        );
    };
    // The whole map (the default) and the paper's smaller disc, whose
    // truncation bias many samples expose.
    for radius in ["1", "0.25"] {
        for n in ["64", "128", "256", "512", "768", "1024"] {
            row(n, radius, "consistent", "10");
        }
        row("4096", radius, "consistent", "3");
    }
    row("1024", "1", "paper", "3");
    row("1024", "0.25", "paper", "3");

    println!("\n## Half-float offsets against float32 (N = 256, r_max 0.25, indirect {indirect})\n");
    println!("| RSM | r_max texels | max offset error (texels) | RMSE f16 vs f32 | relMSE f16 vs f32 | RMSE f32 vs exhaustive at this RSM |");
    println!("|---|---|---|---|---|---|");
    let offsets = vplab::passes::gather::disc_offsets(256, 1);
    let sizes: &[u32] = if quick { &[128, 256] } else { &[512, 1024, 2048, 4096] };
    if std::env::args().any(|a| a == "--no-offsets") {
        return;
    }
    for &s in sizes {
        let rsm = format!("{s}x{s}");
        let radius_texels = 0.25 * (2.0f64).sqrt() * s as f64;
        let max_err = offsets
            .iter()
            .flatten()
            .map(|&v| (half::f16::from_f32(v).to_f32() - v).abs() as f64 * radius_texels)
            .fold(0.0, f64::max);
        let g = |precision: &str| {
            go(with(&[
                "--technique",
                "rsm",
                "--rsm-size",
                &rsm,
                "--vpls",
                "256",
                "--rsm-offsets",
                precision,
                "--frames",
                "1",
                "--warmup",
                "0",
            ]))
            .outputs
            .indirect
        };
        let (f16, f32) = (g("f16"), g("f32"));
        // The exhaustive sum beyond 512² takes tens of minutes on a CPU: only where cheap.
        let vs_exhaustive = if s <= 512 || quick {
            let e =
                go(with(&["--technique", "exhaustive", "--rsm-size", &rsm, "--frames", "1", "--warmup", "0"])).outputs.indirect;
            format!("{:.4e}", rmse(&f32, &e))
        } else {
            "–".into()
        };
        println!(
            "| {s}² | {radius_texels:.0} | {max_err:.3} | {:.4e} | {:.4e} | {vs_exhaustive} |",
            rmse(&f16, &f32),
            rel_mse(&f16, &f32)
        );
    }
}
