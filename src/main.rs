//! The `vplab` binary: parses the command line and reports errors as one
//! sentence with a non-zero exit.
use clap::Parser;
use std::process::ExitCode;
use vplab::cli::{Cli, Command, RenderArgs};
use vplab::render;
use vplab::vk::Validation;

fn run_render(args: &RenderArgs) -> anyhow::Result<()> {
    let run = render::render(args, Validation::Off, false)?;
    render::print_timings(&run.timings);
    render::write_outputs(&args.out, &run)?;
    if run.validation_errors > 0 {
        anyhow::bail!("{} validation error(s) were reported (messages above)", run.validation_errors);
    }
    println!(
        "wrote final.png, direct.exr, indirect.exr, position.exr, normal.exr, albedo.exr, timings.json to {}",
        args.out.display()
    );
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Some(Command::Render(args)) => run_render(args),
        None => {
            // Until `bench` exists (issue 6), the main job renders the
            // built-in Cornell box with the RSM gather into ./vplab-report/.
            println!("vplab: the bench (the main job) is not implemented yet; rendering the Cornell box with the RSM gather (--technique rsm) into ./vplab-report/ instead");
            let args = RenderArgs::parse_args(&["--technique", "rsm", "--out", "vplab-report"]).expect("default arguments parse");
            run_render(&args)
        }
        Some(Command::Bench(_)) => Err(anyhow::anyhow!("vplab bench is not implemented yet (issue 6)")),
        Some(Command::Compare(_)) => Err(anyhow::anyhow!("vplab compare is not implemented yet (issue 6)")),
        Some(Command::View(_)) => Err(anyhow::anyhow!("vplab view is not implemented yet (issue 7)")),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("vplab: {e}");
            ExitCode::FAILURE
        }
    }
}
