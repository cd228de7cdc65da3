//! The SII benchmark of issue 4 (a benchmark, not a test): `vplab render
//! --technique sii` at N = 64 … 1024, grid and importance sampling,
//! instanced and per-VPL draws, against `exhaustive` on the same RSM; then
//! what the splat bound cuts off (energy, fragments) against unbounded
//! splats, with and without the depth test. Prints markdown tables.
//!
//!     cargo run --release --example sii_sweep            # thesis sizes
//!     cargo run --release --example sii_sweep -- --quick # small, to try it
//!     … -- --reference ref.exr   # reuse (or write) the exhaustive image
//!     … -- --cut-only            # only the threshold table
use vplab::cli::render_job;
use vplab::metrics::{rel_mse, rmse};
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
    r.timings.stage(name).map(|s| s.ms.median).unwrap_or(f64::NAN)
}

/// Fragment invocations of a stage ("–" where the device counts none).
fn fragments(r: &RenderRun, name: &str) -> String {
    r.timings
        .stage(name)
        .and_then(|s| s.statistics)
        .map(|s| s.fragment_shader_invocations.to_string())
        .unwrap_or_else(|| "–".into())
}

fn energy(r: &RenderRun) -> f64 {
    r.outputs.indirect.iter().map(|&v| v as f64).sum()
}

fn main() {
    let argv: Vec<String> = std::env::args().collect();
    let quick = argv.iter().any(|a| a == "--quick");
    let (size, indirect, rsm) = if quick { ("320x192", "128x128", "320x192") } else { ("1280x768", "512x512", "1280x768") };
    let scene = argv.iter().position(|a| a == "--scene").map(|i| argv[i + 1].clone()).unwrap_or_else(|| "cornell".into());
    let common: Vec<String> =
        ["--scene", &scene, "--size", size, "--indirect-size", indirect, "--rsm-size", rsm, "--exposure", "1"]
            .iter()
            .map(|s| s.to_string())
            .collect();
    let go = |extra: &[&str]| run(&[&common[..], &extra.iter().map(|s| s.to_string()).collect::<Vec<_>>()].concat());

    println!("## Splat bound against unbounded splats ({scene}, {size}, indirect {indirect}, RSM {rsm}, importance)\n");
    println!("τ = t·S/(N·A_scene); energy lost = 1 − Σ bounded / Σ unbounded over the indirect image.\n");
    println!("| N | t | depth test | τ (W/m²) | splat_depth ms | splat ms | splat fragments | energy lost |");
    println!("|---|---|---|---|---|---|---|---|");
    let frames = ["--frames", "5", "--warmup", "2"];
    for n in ["256", "1024"] {
        let unbounded = go(&[&["--technique", "sii", "--vpls", n, "--splat-threshold", "0"][..], &frames].concat());
        let e0 = energy(&unbounded);
        let row = |t: &str, depth: &str, r: &RenderRun| {
            println!(
                "| {n} | {t} | {depth} | {:.3e} | {:.2} | {:.2} | {} | {:.3e} |",
                r.parameters["indirect"]["splat_cut_irradiance_w_m2"].as_f64().unwrap_or(f64::NAN),
                stage(r, "splat_depth"),
                stage(r, "splat"),
                fragments(r, "splat"),
                1.0 - energy(r) / e0
            );
        };
        row("0", "on", &unbounded);
        for t in ["0.01", "0.1", "0.3", "1", "10"] {
            for depth in ["true", "false"] {
                let r =
                    go(&[&["--technique", "sii", "--vpls", n, "--splat-threshold", t, "--splat-depth-test", depth][..], &frames]
                        .concat());
                row(t, if depth == "true" { "on" } else { "off" }, &r);
            }
        }
    }
    if argv.iter().any(|a| a == "--cut-only") {
        return;
    }

    // `--reference FILE.exr`: the exhaustive indirect image of an earlier run
    // at the same sizes (it takes minutes on a CPU); written there otherwise.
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
    println!("\n## SII against exhaustive ({scene}, {size}, indirect {indirect}, RSM {rsm}, default bound and depth test)\n");
    println!("| N | sampling | draws | vpl_select ms | splat_depth ms | splat ms | upsample ms | indirect_ms | splat fragments | RMSE | relMSE |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for sampling in ["grid", "importance"] {
        for n in ["64", "128", "256", "512", "768", "1024"] {
            for draws in ["instanced", "per-vpl"] {
                let r = go(&[
                    &["--technique", "sii", "--vpls", n, "--vpl-sampling", sampling, "--splat-draws", draws][..],
                    &["--frames", "10", "--warmup", "3"],
                ]
                .concat());
                println!(
                    "| {n} | {sampling} | {draws} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {} | {:.4e} | {:.4e} |",
                    stage(&r, "vpl_select"),
                    stage(&r, "splat_depth"),
                    stage(&r, "splat"),
                    stage(&r, "upsample"),
                    r.timings.indirect_ms.map(|s| s.median).unwrap_or(f64::NAN),
                    fragments(&r, "splat"),
                    rmse(&r.outputs.indirect, &reference),
                    rel_mse(&r.outputs.indirect, &reference),
                );
            }
        }
    }
}
