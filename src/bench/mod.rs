//! `vplab bench`: renders every configuration of a preset's grid on one
//! device, measures its stages and its error, and writes the report
//! (SPEC §1, §6, §7). The folder it writes is also its state: each finished
//! configuration is a file of its own, so an interrupted bench resumes where
//! it stopped and never measures a finished configuration again.
//!
//! DIR/bench.json            the plan and device (a resumed bench must match)
//! DIR/reference/            the exhaustive reference: indirect.exr, timings.json
//! DIR/configs/ID.json       one finished configuration (a results row)
//! DIR/images/ID.png         indirect images, as displayed, at the largest VPL count
//! DIR/results.csv|json, report.md, trace.json, charts/*.png, images/side_by_side.png
pub mod charts;
pub mod plan;
pub mod report;
pub mod row;
pub mod trace;

use crate::domain::{BenchJob, RenderParser, Technique};
use crate::metrics::{self, Metrics, NoisyReferenceMetrics};
use crate::output::{read_rgb32f, write_atomic, write_exr, write_json, write_png};
use crate::render::{describe_device, non_finite, open_gpu, render_on, RenderRun};
use crate::vk::{Gpu, Validation};
use crate::{Error, Result};
use indicatif::{ProgressBar, ProgressStyle};
use plan::{Config, Plan};
use row::{hash_f32, Row, Slice, StageRow};
use serde_json::json;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// How a bench ended.
pub struct Outcome {
    pub out: PathBuf,
    pub done: usize,
    pub total: usize,
    /// Stopped (Ctrl-C) before the grid was done; rerunning resumes.
    pub interrupted: bool,
    /// Validation errors over everything this run rendered.
    pub validation_errors: u32,
    /// Configurations measured by this run (the rest were resumed).
    pub measured: usize,
}

/// The ground truth: one bounce with visibility, and its standard error.
pub struct GroundTruth {
    pub indirect: Vec<f32>,
    pub stderr: Vec<f32>,
    pub render_s: f64,
    /// Its samples per pixel and relative standard error (timings.json).
    pub spp: u64,
    /// The ground truth's relative standard error (renderer::relative_stderr).
    pub relative_stderr: f64,
    pub rendered: bool,
    /// The exhaustive reference against it: the cost of ignoring visibility.
    pub exhaustive: NoisyReferenceMetrics,
}

/// The exhaustive reference: the converged value RSM and SII estimate.
pub struct Reference {
    pub width: u32,
    pub height: u32,
    pub indirect: Vec<f32>,
    /// The exposure every displayed metric and image of the bench uses.
    pub exposure: f32,
    pub render_s: f64,
    /// Rendered by this run (not read back from an earlier one's).
    pub rendered: bool,
    /// The scene's lights and their shares of the reflected flux, as the
    /// reference's RSMs measured them (its timings.json's `lights`).
    pub lights: Vec<LightShare>,
    /// The scene's emitters, each as a line for the report: its name,
    /// triangles, flux and the patch lights it became (timings.json's
    /// `emitters`).
    pub emitters: Vec<String>,
}

/// One light of the bench's scene and its share of the reflected flux.
#[derive(Clone, Debug, PartialEq)]
pub struct LightShare {
    pub name: String,
    pub kind: String,
    /// W, RGB.
    pub reflected_flux_w: [f64; 3],
    pub share: f64,
}

/// The emitters of a render's timings.json, a line each.
fn emitter_lines(timings: &serde_json::Value) -> Vec<String> {
    let emitters = timings["parameters"]["emitters"].as_array().cloned().unwrap_or_default();
    emitters
        .iter()
        .map(|e| {
            let flux = |k: usize| e["flux_w"][k].as_f64().unwrap_or(0.0);
            format!(
                "'{}': {} triangles, {:.4e} m², {}, flux ({:.4e}, {:.4e}, {:.4e}) W; modelled as {}",
                e["name"].as_str().unwrap_or(""),
                e["triangles"].as_u64().unwrap_or(0),
                e["area_m2"].as_f64().unwrap_or(0.0),
                if e["double_sided"].as_bool().unwrap_or(false) { "both sides" } else { "one side" },
                flux(0),
                flux(1),
                flux(2),
                e["modelled_as"].as_str().unwrap_or("")
            )
        })
        .collect()
}

/// The lights of a render's timings.json.
fn light_shares(timings: &serde_json::Value) -> Vec<LightShare> {
    let lights = timings["parameters"]["lights"].as_array().cloned().unwrap_or_default();
    lights
        .iter()
        .map(|l| {
            let flux = |k: usize| l["reflected_flux_w"][k].as_f64().unwrap_or(0.0);
            LightShare {
                name: l["name"].as_str().unwrap_or("").to_string(),
                kind: l["type"].as_str().unwrap_or("").to_string(),
                reflected_flux_w: [flux(0), flux(1), flux(2)],
                share: l["flux_share"].as_f64().unwrap_or(0.0),
            }
        })
        .collect()
}

/// Runs (or resumes) the bench `args` describes. `stop` is polled between
/// configurations; `progress` draws a progress bar on a terminal.
pub fn run(args: &BenchJob, validation: Validation, stop: &AtomicBool, progress: bool) -> Result<Outcome> {
    let plan = Plan::new(args)?;
    let dir = args.out.clone();
    let started = Instant::now();
    let previous = read_manifest(&dir)?;
    if let Some(m) = &previous {
        if m.plan != plan {
            return Err(Error::arg(
                "--out",
                format!(
                    "{} holds a bench of other settings ({}); give another --out, or remove the folder to start again",
                    dir.display(),
                    plan_difference(&m.plan, &plan)
                ),
            ));
        }
    }
    // A scene that does not load is said now, before the folder becomes a bench's.
    if let Some(first) = plan.configs().first() {
        crate::render::prepare_scene(&plan.render_job(first, plan.frames, plan.warmup, args.parse)?, true)?;
    }
    // Before anything is written; a bench that started meanwhile holds it.
    let _lock = lock_folder(&dir)?;
    let gpu = open_gpu(&args.gpu, validation)?;
    println!("{}", describe_device(&gpu.info));
    let device = format!("{} ({} {})", gpu.info.name, gpu.info.driver_name, gpu.info.driver_info);
    if let Some(m) = &previous {
        if m.device != device {
            return Err(Error::arg(
                "--out",
                format!(
                    "{} holds a bench measured on {}, not this device ({device}); times from two devices are not comparable, so give another --out",
                    dir.display(),
                    m.device
                ),
            ));
        }
    }
    let configs = plan.configs();
    let done: Vec<bool> = configs.iter().map(|c| config_path(&dir, c).exists()).collect();
    let remaining = done.iter().filter(|d| !**d).count();
    println!(
        "bench: preset {}, scene {}, size {}x{}, indirect {}x{}, RSM {}x{}, {} frames after {} warm-up; {} configurations{}, into {}",
        plan.preset.name(),
        plan.scene,
        plan.size.0,
        plan.size.1,
        plan.indirect_size.0,
        plan.indirect_size.1,
        plan.rsm_size.0,
        plan.rsm_size.1,
        plan.frames,
        plan.warmup,
        configs.len(),
        if remaining < configs.len() { format!(" ({} finished earlier, {remaining} to go)", configs.len() - remaining) } else { String::new() },
        dir.display()
    );
    // Every run's wall time and count, so that a resumed bench's report can
    // say what the whole took; this run's entry is completed at the end.
    let mut runs: Vec<serde_json::Value> = previous.as_ref().map(|m| m.runs.clone()).unwrap_or_default();
    let manifest = |runs: &[serde_json::Value]| json!({ "vplab_version": env!("CARGO_PKG_VERSION"), "plan": plan, "device": device, "device_info": gpu.info, "runs": runs });
    write_json(&dir.join("bench.json"), &manifest(&runs))?;

    let reference = reference(&gpu, &plan, args.parse, &dir, stop)?;
    let truth = if plan.groundtruth { Some(groundtruth(&gpu, &plan, args.parse, &dir, stop, &reference)?) } else { None };
    let total_cost: u64 = configs.iter().zip(&done).filter(|(_, d)| !**d).map(|(c, _)| c.cost()).sum();
    let bar = if progress && remaining > 0 { ProgressBar::new(total_cost) } else { ProgressBar::hidden() };
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {percent:>3}% {msg}, ETA {eta}")
            .expect("progress template parses")
            .progress_chars("=> "),
    );
    let max_vpls = plan.vpls.iter().copied().max().unwrap_or(0);
    let mut baseline: Option<(Config, Vec<f32>)> = None;
    let (mut measured, mut interrupted) = (0, false);
    for (c, finished) in configs.iter().zip(&done) {
        if *finished {
            continue;
        }
        if stop.load(Ordering::SeqCst) {
            interrupted = true;
            break;
        }
        bar.set_message(c.id());
        let t = Instant::now();
        let mut job = plan.render_job(c, plan.frames, plan.warmup, args.parse)?;
        if let Some(frame) = args.gpu.renderdoc_capture {
            job.gpu.renderdoc_capture = Some(frame);
            let folder = args.gpu.renderdoc_out.clone().unwrap_or_else(|| dir.join("captures"));
            job.gpu.renderdoc_out = Some(folder.join(c.id()));
        }
        let run = render_on(&gpu, &job, true, false)?;
        let render_s = t.elapsed().as_secs_f64();
        for path in &run.captures {
            bar.suspend(|| {
                println!(
                    "{}: RenderDoc capture of frame {}: {}",
                    c.id(),
                    args.gpu.renderdoc_capture.unwrap_or_default(),
                    path.display()
                )
            });
        }
        check_run(&run, c)?;
        let image = &run.outputs.indirect;
        if !c.interleaved() {
            baseline = Some((*c, image.clone()));
        } else if baseline.as_ref().is_none_or(|(b, _)| *b != c.baseline()) {
            // A grid without 1x1 renders its baselines (one untimed frame);
            // a visibility row whose 1x1 the plan leaves out has no SSD
            // (its 1x1 is the slowest of renders: PRESET_VISIBILITY_ROWS).
            baseline = if !c.has_visibility() || configs.contains(&c.baseline()) {
                Some((c.baseline(), baseline_image(&gpu, &plan, args.parse, &dir, c)?))
            } else {
                None
            };
        }
        let base = baseline.as_ref().filter(|(b, _)| *b == c.baseline()).map(|(_, image)| image);
        let (w, h) = (run.outputs.width, run.outputs.height);
        let row = Row {
            id: c.id(),
            config: *c,
            command: format!("vplab render {}", plan.render_argv(c, plan.frames, plan.warmup).join(" ")),
            device: gpu.info.name.clone(),
            driver: format!("{} {}", gpu.info.driver_name, gpu.info.driver_info),
            frames: run.timings.frames,
            warmup: run.timings.warmup,
            indirect_ms: run.timings.indirect_ms.ok_or_else(|| internal(c, "no indirect stages were timed"))?,
            thesis_ms: run.timings.thesis_ms.ok_or_else(|| internal(c, "none of the thesis' stages were timed"))?,
            frame_ms: run.timings.frame_ms.ok_or_else(|| internal(c, "no stages were timed"))?,
            stages: run
                .timings
                .stages
                .iter()
                .map(|s| StageRow { name: s.name.clone(), ms: s.ms, statistics: s.statistics })
                .collect(),
            vs_not_interleaved: base.map(|base| metrics::compare(image, base, w, h, reference.exposure)),
            vs_exhaustive: metrics::compare(image, &reference.indirect, w, h, reference.exposure),
            vs_groundtruth: truth
                .as_ref()
                .map(|g| metrics::compare_noisy(image, &g.indirect, &g.stderr, w, h, reference.exposure)),
            upsample_recomputed_pixels: run.timings.upsample_recomputed_pixels.map(|s| s.median),
            evaluations_per_pixel: evaluations_per_pixel(c, &run, plan.indirect_size),
            visibility_rays: row::VisibilityRays::from_parameters(&run.parameters),
            indirect_hash: hash_f32(image),
            validation_errors: run.validation_errors,
            validation_warnings: run.validation_warnings,
            render_s,
            trace: median_frame(&run),
        };
        if c.vpls == max_vpls {
            write_png(&image_path(&dir, &c.id()), w, h, &metrics::display_srgb8(image, reference.exposure))?;
        }
        if !c.interleaved() && configs.iter().any(|o| o.baseline() == *c && o != c) {
            // Kept until the bench is done: a resumed bench needs it for the
            // SSD of this group's interleaved rows.
            write_exr(&cache_path(&dir, c), w, h, image)?;
        }
        write_json(&config_path(&dir, c), &serde_json::to_value(&row).expect("rows serialise"))?;
        measured += 1;
        bar.inc(c.cost());
        bar.suspend(|| {
            println!(
                "{:<16} thesis {:>9.2} ms, indirect {:>9.2} ms (min {:.2}, max {:.2})  RMSE {:.4e}  FLIP {:.4}  SSD vs 1x1 {}",
                row.id,
                row.thesis_ms.median,
                row.indirect_ms.median,
                row.indirect_ms.min,
                row.indirect_ms.max,
                row.vs_exhaustive.rmse,
                row.vs_exhaustive.flip_mean,
                row.vs_not_interleaved.map_or("– (its 1x1 is not measured)".to_string(), |m| format!("{:.1}", m.ssd))
            );
        });
    }
    bar.finish_and_clear();
    if !interrupted && stop.load(Ordering::SeqCst) {
        interrupted = measured < remaining;
    }
    let rows = load_rows(&dir, &configs)?;
    let complete = rows.len() == configs.len();
    let wall_s = started.elapsed().as_secs_f64();
    runs.push(json!({ "wall_s": wall_s, "measured": measured, "reference_rendered": reference.rendered }));
    write_json(&dir.join("bench.json"), &manifest(&runs))?;
    let info = report::BenchInfo {
        plan: &plan,
        device: &gpu.info,
        reference: &reference,
        groundtruth: truth.as_ref(),
        complete,
        // Runs that measured something: a rerun of a finished bench only rewrites the report.
        runs: runs.iter().filter(|r| r["measured"].as_u64() != Some(0) || r["reference_rendered"] == true).count(),
        total_wall_s: runs.iter().filter_map(|r| r["wall_s"].as_f64()).sum(),
    };
    write_results(&dir, &info, &rows)?;
    if complete {
        let _ = std::fs::remove_dir_all(dir.join(".cache"));
    }
    // Everything this run rendered on the device: configurations, the
    // reference and any baseline re-rendered for a resumed group.
    let validation_errors = gpu.validation_errors();
    drop(gpu);
    Ok(Outcome { out: dir, done: rows.len(), total: configs.len(), interrupted, validation_errors, measured })
}

/// The bench.json of an earlier run in `dir`, if any. A folder that holds
/// files but no bench.json is not ours to write into.
struct Manifest {
    plan: Plan,
    device: String,
    /// Earlier runs: wall time, configurations measured.
    runs: Vec<serde_json::Value>,
}

/// The bench folder's lock file (kept: a process killed while holding it
/// releases the lock with it, so a resume is never refused).
const LOCK_FILE: &str = ".bench.lock";

/// Takes the folder for this run: two benches writing into one folder would
/// mix their rows (the last writer's files winning), so the second is
/// refused while the first runs. An advisory lock (flock), released by the
/// kernel however the holder ends.
fn lock_folder(dir: &Path) -> Result<std::fs::File> {
    let io = |e: std::io::Error| Error::arg("--out", format!("{} cannot be used as the bench's folder: {e}", dir.display()));
    std::fs::create_dir_all(dir).map_err(io)?;
    let file = std::fs::File::options().create(true).truncate(false).write(true).open(dir.join(LOCK_FILE)).map_err(io)?;
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(std::fs::TryLockError::WouldBlock) => Err(Error::arg(
            "--out",
            format!(
                "{} is in use by another vplab bench, which is still running; wait for it, or give another --out",
                dir.display()
            ),
        )),
        Err(std::fs::TryLockError::Error(e)) => Err(io(e)),
    }
}

fn read_manifest(dir: &Path) -> Result<Option<Manifest>> {
    let path = dir.join("bench.json");
    if !path.exists() {
        let occupied = std::fs::read_dir(dir)
            .map(|d| d.flatten().any(|e| e.file_name() != std::ffi::OsStr::new(LOCK_FILE)))
            .unwrap_or(false);
        if occupied {
            return Err(Error::arg(
                "--out",
                format!("{} holds files but no bench.json, so it is not a bench's folder; give another --out", dir.display()),
            ));
        }
        return Ok(None);
    }
    let bad = |msg: String| Error::Read { path: path.clone(), msg };
    let text = std::fs::read_to_string(&path).map_err(|e| bad(e.to_string()))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| bad(format!("not JSON ({e})")))?;
    let plan = serde_json::from_value(v["plan"].clone()).map_err(|e| bad(format!("no bench plan in it ({e})")))?;
    let device = v["device"].as_str().ok_or_else(|| bad("no device in it".into()))?.to_string();
    let runs = v["runs"].as_array().cloned().unwrap_or_default();
    Ok(Some(Manifest { plan, device, runs }))
}

/// The first setting in which two plans differ, for the resume error.
fn plan_difference(old: &Plan, new: &Plan) -> String {
    let (a, b) = (serde_json::to_value(old).expect("plans serialise"), serde_json::to_value(new).expect("plans serialise"));
    let (Some(a), Some(b)) = (a.as_object(), b.as_object()) else { return String::new() };
    a.iter()
        .filter(|(k, v)| b.get(*k) != Some(v))
        .map(|(k, v)| format!("{k} {v} there, {} here", b.get(k).unwrap_or(&serde_json::Value::Null)))
        .collect::<Vec<_>>()
        .join("; ")
}

fn config_path(dir: &Path, c: &Config) -> PathBuf {
    dir.join("configs").join(format!("{}.json", c.id()))
}

fn cache_path(dir: &Path, c: &Config) -> PathBuf {
    dir.join(".cache").join(format!("{}.exr", c.id()))
}

pub fn image_path(dir: &Path, id: &str) -> PathBuf {
    dir.join("images").join(format!("{id}.png"))
}

fn internal(c: &Config, msg: &str) -> Error {
    Error::Device(format!("internal error in configuration {}: {msg}", c.id()))
}

/// Every output value finite and no allocation leaked.
fn check_run(run: &RenderRun, c: &Config) -> Result<()> {
    let bad = non_finite(&run.outputs);
    if !bad.is_empty() {
        return Err(internal(c, &format!("non-finite values in the outputs {bad:?}")));
    }
    if !run.leaked.is_empty() {
        return Err(internal(c, &format!("GPU allocations leaked: {:?}", run.leaked)));
    }
    Ok(())
}

/// The not-interleaved image of `c`'s technique and VPL count: kept from
/// an earlier run of this bench, else rendered now (one frame, not timed).
fn baseline_image(gpu: &Arc<Gpu>, plan: &Plan, parse: RenderParser, dir: &Path, c: &Config) -> Result<Vec<f32>> {
    let b = c.baseline();
    let cached = cache_path(dir, &b);
    if cached.exists() {
        let (w, h, v) = read_rgb32f(&cached)?;
        if (w, h) == plan.size {
            return Ok(v);
        }
    }
    let run = render_on(gpu, &plan.render_job(&b, 1, 0, parse)?, true, false)?;
    check_run(&run, &b)?;
    Ok(run.outputs.indirect)
}

/// A cached timings.json (null where it is missing or not JSON).
fn read_timings(path: &Path) -> serde_json::Value {
    std::fs::read_to_string(path).ok().and_then(|t| serde_json::from_str(&t).ok()).unwrap_or_default()
}

/// Renders a bench's once-per-scene image (`what`, the configuration `c`
/// for messages) with a spinner turning, checks it, and writes its
/// timings.json with its wall time and `argv` as its command: its outputs,
/// that timings.json and the seconds it took.
fn render_once(
    gpu: &Arc<Gpu>,
    job: &crate::domain::RenderJob,
    c: &Config,
    what: &str,
    argv: &[String],
    timings_path: &Path,
) -> Result<(crate::renderer::Outputs, serde_json::Value, f64)> {
    let spinner = ProgressBar::new_spinner();
    spinner.set_message(format!("rendering {what}"));
    spinner.enable_steady_tick(std::time::Duration::from_millis(250));
    let t = Instant::now();
    let run = render_on(gpu, job, true, false)?;
    let render_s = t.elapsed().as_secs_f64();
    spinner.finish_and_clear();
    check_run(&run, c)?;
    let mut timings = run.timings.to_json(&run.device, run.parameters, (run.validation_errors, run.validation_warnings));
    timings["render_s"] = json!(render_s);
    timings["command"] = json!(format!("vplab render {}", argv.join(" ")));
    write_json(timings_path, &timings)?;
    Ok((run.outputs, timings, render_s))
}

/// The exhaustive reference at the plan's sizes: read from `dir` when an
/// earlier run computed it, else rendered (the longest part of a bench).
fn reference(gpu: &Arc<Gpu>, plan: &Plan, parse: RenderParser, dir: &Path, stop: &AtomicBool) -> Result<Reference> {
    let path = dir.join("reference").join("indirect.exr");
    let timings_path = dir.join("reference").join("timings.json");
    if path.exists() && timings_path.exists() {
        let (width, height, indirect) = read_rgb32f(&path)?;
        if (width, height) != plan.size {
            return Err(Error::Read {
                path,
                msg: format!("{width}x{height}, not the bench's {}x{}; remove it to recompute", plan.size.0, plan.size.1),
            });
        }
        let timings = read_timings(&timings_path);
        let render_s = timings["render_s"].as_f64().unwrap_or(f64::NAN);
        let exposure = metrics::display_exposure(&indirect);
        let (lights, emitters) = (light_shares(&timings), emitter_lines(&timings));
        return Ok(Reference { width, height, indirect, exposure, render_s, rendered: false, lights, emitters });
    }
    if stop.load(Ordering::SeqCst) {
        return Err(Error::Unsupported("interrupted before the exhaustive reference was computed".into()));
    }
    let argv = plan.reference_argv();
    println!(
        "bench: the exhaustive reference (every texel of every light's {}x{} RSM a VPL, once per scene): vplab render {}",
        plan.rsm_size.0,
        plan.rsm_size.1,
        argv.join(" ")
    );
    let (o, timings, render_s) =
        render_once(gpu, &plan.reference_job(parse)?, &Plan::REFERENCE, "the exhaustive reference", &argv, &timings_path)?;
    println!("bench: the exhaustive reference took {render_s:.1} s");
    write_exr(&path, o.width, o.height, &o.indirect)?;
    let exposure = metrics::display_exposure(&o.indirect);
    write_png(&image_path(dir, "exhaustive"), o.width, o.height, &metrics::display_srgb8(&o.indirect, exposure))?;
    let (lights, emitters) = (light_shares(&timings), emitter_lines(&timings));
    Ok(Reference { width: o.width, height: o.height, indirect: o.indirect, exposure, render_s, rendered: true, lights, emitters })
}

/// The ground truth at the plan's size: read from `dir` when an earlier run
/// computed it, else rendered (`vplab render --technique groundtruth`).
fn groundtruth(
    gpu: &Arc<Gpu>,
    plan: &Plan,
    parse: RenderParser,
    dir: &Path,
    stop: &AtomicBool,
    reference: &Reference,
) -> Result<GroundTruth> {
    let folder = dir.join("groundtruth");
    let (path, stderr_path, timings_path) =
        (folder.join("indirect.exr"), folder.join("indirect_stderr.exr"), folder.join("timings.json"));
    let finish = |indirect: Vec<f32>, mut stderr: Vec<f32>, timings: &serde_json::Value, rendered: bool| {
        let (w, h) = plan.size;
        // A pixel whose samples were all zero carries a bound on its error
        // in indirect_stderr.exr, not an estimate of its noise: the noise
        // correction takes none from it (its samples estimate a variance of 0).
        for (e, m) in stderr.chunks_exact_mut(3).zip(indirect.chunks_exact(3)) {
            if m == [0.0; 3] {
                e.fill(0.0);
            }
        }
        let exhaustive = metrics::compare_noisy(&reference.indirect, &indirect, &stderr, w, h, reference.exposure);
        let gt = &timings["parameters"]["groundtruth"];
        GroundTruth {
            render_s: timings["render_s"].as_f64().unwrap_or(f64::NAN),
            spp: gt["spp"].as_u64().unwrap_or(0),
            relative_stderr: gt["relative_stderr"].as_f64().unwrap_or(f64::NAN),
            indirect,
            stderr,
            rendered,
            exhaustive,
        }
    };
    if path.exists() && stderr_path.exists() && timings_path.exists() {
        let (w, h, indirect) = read_rgb32f(&path)?;
        let (_, _, stderr) = read_rgb32f(&stderr_path)?;
        if (w, h) != plan.size || stderr.len() != indirect.len() {
            return Err(Error::Read {
                path,
                msg: format!("{w}x{h}, not the bench's {}x{}; remove it to recompute", plan.size.0, plan.size.1),
            });
        }
        return Ok(finish(indirect, stderr, &read_timings(&timings_path), false));
    }
    if stop.load(Ordering::SeqCst) {
        return Err(Error::Unsupported("interrupted before the ground truth was computed".into()));
    }
    let argv = plan.groundtruth_argv();
    println!("bench: the ground truth (one bounce with visibility, once per scene): vplab render {}", argv.join(" "));
    let (o, timings, render_s) =
        render_once(gpu, &plan.groundtruth_job(parse)?, &Plan::GROUNDTRUTH, "the ground truth", &argv, &timings_path)?;
    let stderr = o.indirect_stderr.clone().ok_or_else(|| internal(&Plan::GROUNDTRUTH, "no standard error"))?;
    write_exr(&path, o.width, o.height, &o.indirect)?;
    write_exr(&stderr_path, o.width, o.height, &stderr)?;
    write_png(&image_path(dir, "groundtruth"), o.width, o.height, &metrics::display_srgb8(&o.indirect, reference.exposure))?;
    let gt = finish(o.indirect, stderr, &timings, true);
    println!(
        "bench: the ground truth took {render_s:.1} s ({} samples per pixel, relative standard error {:.3}); exhaustive against it: RMSE {:.4e}",
        gt.spp, gt.relative_stderr, gt.exhaustive.rmse_corrected
    );
    Ok(gt)
}

/// The stages of the kept frame whose span is the median, as slices from its
/// first timestamp (among every measured frame up to `timings::KEPT_FRAMES`,
/// else among the first and last of them the run kept).
fn median_frame(run: &RenderRun) -> Vec<Slice> {
    let span = |f: &Vec<crate::vk::StageSample>| {
        let b = f.iter().map(|s| s.begin_ns).fold(f64::INFINITY, f64::min);
        let e = f.iter().map(|s| s.end_ns).fold(f64::NEG_INFINITY, f64::max);
        e - b
    };
    let mut order: Vec<&Vec<crate::vk::StageSample>> = run.samples.iter().filter(|f| !f.is_empty()).collect();
    order.sort_by(|a, b| span(a).total_cmp(&span(b)));
    let Some(frame) = order.get(order.len() / 2) else { return Vec::new() };
    let start = frame.iter().map(|s| s.begin_ns).fold(f64::INFINITY, f64::min);
    frame.iter().map(|s| Slice { name: s.name.clone(), begin_ms: (s.begin_ns - start) * 1e-6, dur_ms: s.ms() }).collect()
}

/// The finished rows of `configs`, in plan order.
fn load_rows(dir: &Path, configs: &[Config]) -> Result<Vec<Row>> {
    let mut rows = Vec::new();
    for c in configs {
        let path = config_path(dir, c);
        if !path.exists() {
            continue;
        }
        let bad = |msg: String| Error::Read { path: path.clone(), msg };
        let text = std::fs::read_to_string(&path).map_err(|e| bad(e.to_string()))?;
        let row: Row = serde_json::from_str(&text)
            .map_err(|e| bad(format!("not a bench row ({e}); remove it to measure the configuration again")))?;
        if row.config != *c {
            return Err(bad(format!("holds configuration {}, not {}", row.id, c.id())));
        }
        rows.push(row);
    }
    Ok(rows)
}

/// results.csv, results.json, trace.json, the charts, the side-by-side
/// image and report.md, from the rows finished so far.
fn write_results(dir: &Path, info: &report::BenchInfo, rows: &[Row]) -> Result<()> {
    let text = |path: PathBuf, s: String| write_atomic(&path, |w| w.write_all(s.as_bytes()));
    text(dir.join("results.csv"), row::to_csv(rows))?;
    write_json(
        &dir.join("results.json"),
        &json!({
            "vplab_version": env!("CARGO_PKG_VERSION"),
            "plan": info.plan,
            "device": info.device,
            "complete": info.complete,
            "display_exposure": info.reference.exposure,
            "reference": { "image": "reference/indirect.exr", "timings": "reference/timings.json", "render_s": info.reference.render_s },
            "groundtruth": info.groundtruth.map(|g| json!({
                "image": "groundtruth/indirect.exr", "stderr": "groundtruth/indirect_stderr.exr", "timings": "groundtruth/timings.json",
                "render_s": g.render_s, "spp": g.spp, "relative_stderr": g.relative_stderr, "exhaustive_vs_groundtruth": g.exhaustive,
            })),
            "metrics": metrics_json(),
            "rows": rows,
        }),
    )?;
    write_json(&dir.join("trace.json"), &trace::chrome_trace(rows))?;
    let charts = charts::write_all(dir, rows)?;
    let montage = charts::side_by_side(dir, info.plan, rows)?;
    text(dir.join("report.md"), report::markdown(info, rows, &charts, montage.as_deref()))
}

/// What each metric column means, for readers of results.json.
fn metrics_json() -> serde_json::Value {
    json!({
        "ssd": "the thesis' SSD: Σ over pixels of (Y_a − Y_b)², Y = 0.299R + 0.587G + 0.114B of the displayed images",
        "rmse": "root-mean-square error of the linear indirect irradiance over every channel",
        "rel_mse": "mean of (a−b)²/(b²+ε), ε = (0.01·mean b)², linear",
        "psnr_db": "10·log10(1/MSE) of the displayed RGB (peak 1); null (inf in results.csv) for identical images",
        "flip_mean": "mean LDR-FLIP of the displayed images, sRGB, 67 pixels per degree",
        "displayed": "times display_exposure (mapping the exhaustive reference's 99th-percentile luminance to 1), clamped to [0, 1]",
        "vs_not_interleaved": "against the same technique, VPL count and visibility at 1x1; null for a visibility row whose 1x1 the plan does not measure",
        "visibility": "VPL-to-receiver visibility (vplab render --vpl-visibility): none (the thesis), rays or ism; the exhaustive reference has none, so a visibility row's error against it mixes sampling error with the bias removed, and the ground truth is the measure",
        "visibility_rays": "rays: the shadow rays cast in the last measured frame, by the lighting stage and by the upsample's recomputation, and the lighting's rays per second: every measured frame's lighting rays over the same frames' lighting time (timings.json parameters.visibility.rays)",
        "vs_exhaustive": "against the exhaustive reference",
        "vs_groundtruth": "against the ground truth (one bounce with visibility, groundtruth/): the metrics, mse, noise_mse (what the ground truth's own noise adds to mse in expectation: the mean of its squared standard error), noise_bar (two standard deviations of mse − noise_mse) and rmse_corrected = √max(mse − noise_mse, 0)",
    })
}

/// Metrics of a test image against a reference; `vplab compare`.
pub fn compare_files(a: &Path, b: &Path, exposure: Option<f32>) -> Result<(Metrics, f32, (u32, u32))> {
    let (wa, ha, va) = read_rgb32f(a)?;
    let (wb, hb, vb) = read_rgb32f(b)?;
    if (wa, ha) != (wb, hb) {
        return Err(Error::Read { path: a.to_path_buf(), msg: format!("{wa}x{ha}, but {} is {wb}x{hb}", b.display()) });
    }
    for (path, v) in [(a, &va), (b, &vb)] {
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(Error::Read { path: path.to_path_buf(), msg: format!("pixel {} holds a non-finite value", i / 3) });
        }
    }
    let exposure = exposure.unwrap_or_else(|| metrics::display_exposure(&vb));
    Ok((metrics::compare(&va, &vb, wa, ha, exposure), exposure, (wa, ha)))
}

/// VPL kernel evaluations per indirect-buffer pixel (Row::evaluations_per_pixel).
fn evaluations_per_pixel(c: &Config, run: &crate::render::RenderRun, indirect: (u32, u32)) -> Option<f64> {
    match c.technique {
        // Every gather sample lands on a texel (shaders/common/vpl.glsl).
        Technique::Rsm => Some(c.vpls as f64),
        _ => {
            let splat = run.timings.stage("splat")?.statistics?;
            Some(splat.fragment_shader_invocations as f64 / (indirect.0 as f64 * indirect.1 as f64))
        }
    }
}
