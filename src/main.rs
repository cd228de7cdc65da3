//! The `vplab` binary: parses the command line and reports errors as one
//! sentence with a non-zero exit.
use clap::Parser;
use std::io::IsTerminal;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use vplab::bench;
use vplab::cli::{BenchArgs, Cli, Command, CompareArgs, InfoArgs, RenderArgs, ViewArgs};
use vplab::render;
use vplab::viewer;
use vplab::vk::Validation;

/// A failed allocation is a sentence and exit status 1, not an abort
/// (memory.rs); the estimates and fallible allocations before it say more.
#[global_allocator]
static ALLOCATOR: vplab::memory::Backstop = vplab::memory::Backstop;

fn run_render(args: &RenderArgs) -> anyhow::Result<ExitCode> {
    let job = args.job()?;
    eprintln!("vplab render: {} on {} ...", job.settings.technique.name(), job.scene);
    let run = render::render(&job, Validation::Off, false)?;
    // The result first, then the per-stage table, then the parameters.
    println!("{}\n", render::result_line(&job, &run));
    render::print_timings(&run.timings);
    println!();
    for line in &run.summary {
        println!("{line}");
    }
    render::write_outputs(&job.out, &run)?;
    for c in &run.captures {
        println!("RenderDoc capture of frame {}: {}", job.gpu.renderdoc_capture.unwrap_or_default(), c.display());
    }
    if run.validation_errors > 0 {
        anyhow::bail!("{} validation error(s) were reported (messages above)", run.validation_errors);
    }
    let exrs: Vec<String> = run.outputs.float_buffers().iter().map(|(name, _)| format!("{name}.exr")).collect();
    println!("wrote final.png, {}, timings.json to {}", exrs.join(", "), job.out.display());
    Ok(ExitCode::SUCCESS)
}

/// Set by the first Ctrl-C: the bench stops after the configuration it is
/// measuring and writes its report; a second Ctrl-C exits at once.
static STOP: AtomicBool = AtomicBool::new(false);

fn run_bench(args: &BenchArgs) -> anyhow::Result<ExitCode> {
    ctrlc::set_handler(|| {
        if STOP.swap(true, Ordering::SeqCst) {
            eprintln!("\nvplab bench: stopped at once; finished configurations are kept");
            std::process::exit(130);
        }
        eprintln!(
            "\nvplab bench: stopping after the configuration (or the reference) being rendered; Ctrl-C again to stop at once"
        );
    })?;
    let outcome = bench::run(&args.job(), Validation::Off, &STOP, std::io::stderr().is_terminal())?;
    println!(
        "wrote report.md, results.csv, results.json, trace.json, charts/ and images/ ({} of {} configurations, {} measured now) to {}",
        outcome.done,
        outcome.total,
        outcome.measured,
        outcome.out.display()
    );
    if outcome.validation_errors > 0 {
        anyhow::bail!("{} validation error(s) were reported (messages above)", outcome.validation_errors);
    }
    if outcome.interrupted {
        eprintln!(
            "vplab bench: interrupted with {} of {} configurations done; run the same command again to resume",
            outcome.done, outcome.total
        );
        return Ok(ExitCode::from(130));
    }
    Ok(ExitCode::SUCCESS)
}

fn run_info(args: &InfoArgs) -> anyhow::Result<ExitCode> {
    let scene = vplab::scene::Scene::load(&args.scene)?;
    print!("{}", vplab::scene::info::describe(&args.scene, &scene));
    if scene.lights.len() > 1 {
        // Each light's share of the reflected flux, as a render measures it.
        let measure =
            ["--technique", "sii", "--vpls", "1024", "--size", "64x64", "--indirect-size", "32x32", "--rsm-size", "256x256"];
        let job = RenderArgs::parse_args(&[&["--scene", args.scene.as_str()][..], &measure].concat())?.job()?;
        match vplab::render::light_shares(&job) {
            Ok(lines) => lines.iter().for_each(|l| println!("{l}")),
            Err(e) => println!("light shares: not measured ({e})"),
        }
    }
    println!("{}", vplab::memory::Limits::read().describe());
    if let Some(dir) = &args.export {
        vplab::scene::export::export(&scene, dir)?;
        println!("exported to {}: {} PLY files and scene.json", dir.display(), scene.draws.len());
    }
    Ok(ExitCode::SUCCESS)
}

fn run_compare(args: &CompareArgs) -> anyhow::Result<ExitCode> {
    let (m, exposure, (w, h)) = bench::compare_files(&args.a, &args.b, args.exposure)?;
    let psnr = if m.psnr_db.is_infinite() { "inf".to_string() } else { format!("{:.4}", m.psnr_db) };
    // The result first, then what it was measured on.
    println!(
        "{} against {}: RMSE {:.4e}, PSNR {psnr} dB, mean FLIP {:.4}",
        args.a.display(),
        args.b.display(),
        m.rmse,
        m.flip_mean
    );
    println!();
    println!("thesis SSD  {:.6}", m.ssd);
    println!("RMSE        {:.6e}", m.rmse);
    println!("relMSE      {:.6e}", m.rel_mse);
    println!("PSNR        {psnr} dB");
    println!("mean FLIP   {:.6}", m.flip_mean);
    println!();
    println!("{w}x{h} pixels; {} is the reference", args.b.display());
    println!(
        "display exposure {exposure} ({}); SSD, PSNR and FLIP are on the displayed image, RMSE and relMSE on linear irradiance",
        if args.exposure.is_some() { "--exposure" } else { "maps the reference's 99th-percentile luminance to 1" }
    );
    Ok(ExitCode::SUCCESS)
}

fn run_view(args: &ViewArgs) -> anyhow::Result<ExitCode> {
    let summary = viewer::run(&args.job()?, Validation::Off)?;
    if summary.validation_errors > 0 {
        anyhow::bail!("{} validation error(s) were reported (messages above)", summary.validation_errors);
    }
    Ok(ExitCode::SUCCESS)
}

fn main() -> ExitCode {
    // Rust ignores SIGPIPE, so a closed pipe (`vplab info x | head -1`)
    // made println! panic; with the default disposition the process ends
    // as any Unix tool does.
    #[cfg(unix)]
    // SAFETY: called first, before any thread exists; SIG_DFL is a valid disposition.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    let result = match &cli.command {
        Some(Command::Render(args)) => run_render(args),
        // The main job: the quick bench on the built-in Cornell box into ./vplab-report/.
        None => run_bench(&BenchArgs::parse_args(&[]).expect("the default bench arguments parse")),
        Some(Command::Bench(args)) => run_bench(args),
        Some(Command::Compare(args)) => run_compare(args),
        Some(Command::View(args)) => run_view(args),
        Some(Command::Info(args)) => run_info(args),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("vplab: {e}");
            ExitCode::FAILURE
        }
    }
}
