//! `vplab bench` end to end at tiny sizes, its resume after Ctrl-C, and
//! `vplab compare`'s metrics on images with known answers.
mod common;

use std::path::Path;
use std::process::Command;
use vplab::output::write_exr;

/// The quick preset's grid at a size where all 60 configurations take seconds.
const TINY: [&str; 10] = ["--size", "96x64", "--indirect-size", "32x32", "--rsm-size", "48x32", "--frames", "2", "--warmup", "0"];

fn vplab(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_vplab"));
    c.args(args);
    if Path::new(common::VALIDATION_MANIFEST).exists() {
        c.arg("--validation");
    }
    c
}

use common::csv_fields as fields;

fn rows_json(dir: &Path) -> Vec<serde_json::Value> {
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("results.json")).unwrap()).unwrap();
    v["rows"].as_array().expect("rows").clone()
}

#[test]
fn quick_preset_at_tiny_sizes_runs_end_to_end() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let mut args = vec!["bench", "--preset", "quick", "--out", out.to_str().unwrap()];
    args.extend(TINY);
    let o = vplab(&args).output().unwrap();
    let (stdout, stderr) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "stdout:\n{stdout}\nstderr:\n{stderr}");

    // One row per configuration, in plan order, every numeric cell finite:
    // the grid, then the preset's rows with VPL visibility and its coherent twin.
    let rows = rows_json(&out);
    let extra = vplab::bench::plan::PRESET_VISIBILITY_ROWS.len() + vplab::bench::plan::PRESET_COHERENT_ROWS.len();
    assert_eq!(rows.len(), 2 * 6 * 5 + extra);
    // Past the grid: the rows with visibility, and the coherent twin of the interleaved gather.
    let coherent =
        |r: &serde_json::Value| r["technique"] == "rsm" && r["vpls"] == 16 && r["pattern"] == serde_json::json!([1, 1]);
    assert!(rows[..60].iter().all(|r| r["visibility"] == "none"));
    assert!(rows[60..].iter().all(|r| r["visibility"] != "none" || coherent(r)));
    assert_eq!(rows[60..].iter().filter(|r| coherent(r)).count(), 1);
    let text = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert_eq!(text.lines().count(), 61 + extra);
    let header = fields(text.lines().next().unwrap());
    for r in &rows {
        let id = r["id"].as_str().unwrap();
        assert_eq!(r["validation_errors"], 0, "{id}");
        let stages: Vec<&str> = r["stages"].as_array().unwrap().iter().map(|s| s["name"].as_str().unwrap()).collect();
        // A visibility row whose 1x1 is not in the plan has no SSD against it.
        let baseline_measured = rows.iter().any(|b| {
            b["technique"] == r["technique"]
                && b["vpls"] == r["vpls"]
                && b["visibility"] == r["visibility"]
                && b["pattern"] == serde_json::json!([1, 1])
        });
        assert_eq!(r["vs_not_interleaved"].is_null(), !baseline_measured, "{id}");
        for key in ["vs_exhaustive", "vs_not_interleaved"].into_iter().filter(|k| !r[*k].is_null()) {
            for m in ["ssd", "rmse", "rel_mse", "flip_mean"] {
                let v = r[key][m].as_f64().unwrap_or_else(|| panic!("{id} {key}.{m}"));
                assert!(v.is_finite() && v >= 0.0, "{id} {key}.{m} = {v}");
            }
        }
        let not_interleaved = r["pattern"] == serde_json::json!([1, 1]);
        // Against itself: zero error, infinite PSNR (null in JSON).
        if baseline_measured {
            assert_eq!(r["vs_not_interleaved"]["rmse"].as_f64() == Some(0.0), not_interleaved, "{id}");
            assert_eq!(r["vs_not_interleaved"]["psnr_db"].is_null(), not_interleaved, "{id}");
        }
        // Shadow rays are counted, and only with rays.
        let rays = r["visibility_rays"]["lighting"].as_u64();
        assert_eq!(rays.is_some_and(|n| n > 0), r["visibility"] == "rays", "{id}: {}", r["visibility_rays"]);
        assert_eq!(stages.contains(&"ism"), r["visibility"] == "ism", "{id}: {stages:?}");
        let psnr = r["vs_exhaustive"]["psnr_db"].as_f64().unwrap_or_else(|| panic!("{id}: PSNR against exhaustive"));
        assert!(psnr.is_finite() && psnr > 0.0, "{id}");
        assert!(r["vs_exhaustive"]["rmse"].as_f64().unwrap() > 0.0, "{id}: a sampled estimate equals the reference");
        let ms = r["indirect_ms"]["median"].as_f64().unwrap();
        assert!(ms.is_finite() && ms > 0.0 && r["indirect_ms"]["min"].as_f64().unwrap() <= ms, "{id}");
        let lighting = if r["technique"] == "rsm" { "gather" } else { "splat" };
        assert!(stages.contains(&lighting) && stages.contains(&"upsample"), "{id}: {stages:?}");
        assert_eq!(stages.contains(&"blur"), !not_interleaved, "{id}: {stages:?}");
        assert!(!r["trace"].as_array().unwrap().is_empty(), "{id}");
    }
    let col = |name: &str| header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name}"));
    for line in text.lines().skip(1) {
        let cells = fields(line);
        assert_eq!(cells.len(), header.len(), "{line}");
        // Rows with visibility whose 1x1 the preset leaves out have no SSD or speed-up.
        let no_baseline = line.starts_with("rsm-256-8x8-rays");
        for name in [
            "indirect_ms_median",
            "speedup",
            "ssd_vs_1x1",
            "rmse_vs_exhaustive",
            "psnr_db_vs_exhaustive",
            "flip_mean_vs_exhaustive",
            "rmse_vs_groundtruth",
            "flip_mean_vs_groundtruth",
            "mse_vs_groundtruth",
            "groundtruth_noise_mse",
            "rmse_vs_groundtruth_corrected",
            "gather_ms_median",
        ] {
            let cell = cells[col(name)].as_str();
            if name == "gather_ms_median" && line.starts_with("sii") {
                assert_eq!(cell, "", "SII has no gather: {line}");
                continue;
            }
            if no_baseline && ["speedup", "ssd_vs_1x1"].contains(&name) {
                assert_eq!(cell, "", "{name} without a 1x1: {line}");
                continue;
            }
            let v: f64 = cell.parse().unwrap_or_else(|_| panic!("{name} = '{cell}' in {line}"));
            assert!(v.is_finite(), "{name} in {line}");
        }
    }

    // The charts and images are PNGs with something drawn on them.
    // Against the ground truth: its noise is taken out of the MSE, and what
    // remains is at least the bias every VPL technique shares (exhaustive's).
    let results: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("results.json")).unwrap()).unwrap();
    let truth = &results["groundtruth"];
    let bias = truth["exhaustive_vs_groundtruth"]["rmse_corrected"].as_f64().unwrap();
    assert!(bias > 0.0 && truth["spp"].as_u64().unwrap() > 0, "{truth}");
    for r in &rows {
        let g = &r["vs_groundtruth"];
        let (mse, noise, corrected) =
            (g["mse"].as_f64().unwrap(), g["noise_mse"].as_f64().unwrap(), g["rmse_corrected"].as_f64().unwrap());
        assert!(
            noise > 0.0 && mse >= 0.0 && (corrected * corrected - (mse - noise).max(0.0)).abs() < 1e-9 * mse.max(1e-30),
            "{g}"
        );
    }
    for file in ["indirect.exr", "indirect_stderr.exr", "timings.json"] {
        assert!(out.join("groundtruth").join(file).exists(), "groundtruth/{file}");
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("## Against the ground truth") && report.contains("The cost of ignoring visibility"), "{report}");
    // The preset's visibility rows, each beside its row without visibility.
    for (group, mode, vpls) in [("sii 8x8", "ism", 1024), ("sii 1x1", "rays", 256), ("rsm 8x8", "rays", 256)] {
        let ratio = visibility_ratio(&report, group, mode, vpls);
        assert!(ratio.is_finite() && ratio > 0.0, "{group} {mode} {vpls}: {ratio}");
    }
    for chart in ["time_vs_vpls", "rmse_vs_vpls", "flip_vs_vpls", "ssd_vs_vpls", "speed_vs_error", "speed_vs_groundtruth_error"] {
        let img =
            image::open(out.join("charts").join(format!("{chart}.png"))).unwrap_or_else(|e| panic!("{chart}: {e}")).to_rgb8();
        let drawn = img.pixels().filter(|p| p.0 != [255, 255, 255]).count();
        assert!(img.width() >= 400 && drawn > 1000, "{chart}: {}x{}, {drawn} drawn pixels", img.width(), img.height());
        // Lines in every colour of the palette's first entries: more than axes.
        let coloured = img.pixels().filter(|p| p.0.iter().max().unwrap() - p.0.iter().min().unwrap() > 60).count();
        assert!(coloured > 100, "{chart}: {coloured} coloured pixels");
    }
    let montage = image::open(out.join("images/side_by_side.png")).unwrap().to_rgb8();
    assert_eq!(montage.width(), 6 * (96 + 4) + 4, "exhaustive and five patterns side by side");
    for id in ["exhaustive", "rsm-1024-8x8", "sii-1024-1x1"] {
        let img = image::open(out.join("images").join(format!("{id}.png"))).unwrap();
        assert_eq!((img.width(), img.height()), (96, 64), "{id}");
    }

    // The trace: one track per configuration, its stages as complete events.
    let trace: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("trace.json")).unwrap()).unwrap();
    let events = trace["traceEvents"].as_array().unwrap();
    let tracks = events.iter().filter(|e| e["name"] == "thread_name").count();
    assert_eq!(tracks, rows.len());
    let gathers = events.iter().filter(|e| e["ph"] == "X" && e["name"] == "gather").count();
    assert_eq!(gathers, rows.iter().filter(|r| r["technique"] == "rsm").count(), "one gather per RSM configuration");
    assert!(events.iter().filter(|e| e["ph"] == "X").all(|e| e["dur"].as_f64().is_some_and(|d| d >= 0.0)));

    // The report names every pattern at the largest count, the thesis' figures and a fastest configuration.
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for needle in [
        "| rsm | 8x8 |",
        "| sii | 2x4 |",
        "0.077",
        "235,973",
        "Fastest configuration",
        "Pareto front",
        "charts/speed_vs_error.png",
    ] {
        assert!(report.contains(needle), "report.md lacks '{needle}'");
    }
    assert!(!report.contains("Partial"), "a finished bench is not partial");

    // A row's command reproduces its image (the same hash), on its own.
    let row = rows.iter().find(|r| r["id"] == "sii-512-4x4").unwrap();
    let command = row["command"].as_str().unwrap();
    let args: Vec<&str> = command.strip_prefix("vplab render ").unwrap().split(' ').collect();
    let run = common::render_checked(&args);
    assert_eq!(vplab::bench::row::hash_f32(&run.outputs.indirect), row["indirect_hash"].as_str().unwrap());
}

/// The visibility section's ratio (corrected RMSE against the ground truth
/// with visibility over without) for `mode` at `vpls` in the table of
/// `group` ("sii 8x8"); NaN where it says none.
fn visibility_ratio(report: &str, group: &str, mode: &str, vpls: u32) -> f64 {
    let section = report.split("## VPL visibility").nth(1).expect("report.md has the visibility section");
    let table = section.split(&format!("### {group}\n")).nth(1).unwrap_or_else(|| panic!("no table for {group}:\n{section}"));
    let line = table
        .lines()
        .take_while(|l| !l.starts_with("###"))
        .find(|l| l.starts_with(&format!("| {mode} | {vpls} |")))
        .unwrap_or_else(|| panic!("no {mode} row at {vpls} VPLs in {group}:\n{table}"));
    let header = table.lines().find(|l| l.starts_with('|')).unwrap();
    let at = header.split('|').position(|c| c.trim() == "ratio").expect("a ratio column");
    line.split('|').nth(at).unwrap().trim().parse().unwrap_or(f64::NAN)
}

#[test]
fn a_visibility_axis_is_planned_measured_and_reported() {
    // The plan: the grid at each visibility, the rays rows' render commands with it.
    let job = vplab::cli::BenchArgs::parse_args(&["--visibilities", "none,rays", "--vpls", "64", "--patterns", "1x1,2x2"])
        .unwrap()
        .job();
    let plan = vplab::bench::plan::Plan::new(&job).unwrap();
    let ids: Vec<String> = plan.configs().iter().map(|c| c.id()).collect();
    let expected = ["64-1x1", "64-2x2", "64-1x1-rays", "64-2x2-rays"];
    let want: Vec<String> = ["rsm", "sii"].iter().flat_map(|t| expected.iter().map(move |e| format!("{t}-{e}"))).collect();
    assert_eq!(ids, want);
    for c in plan.configs() {
        let argv = plan.render_argv(&c, 2, 0).join(" ");
        assert_eq!(argv.contains("--vpl-visibility rays"), c.id().ends_with("-rays"), "{}: {argv}", c.id());
    }

    // A tiny real bench: sii at 64 VPLs, with and without shadow rays.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let mut args = vec!["bench", "--out", out.to_str().unwrap(), "--techniques", "sii", "--vpls", "64"];
    args.extend(["--patterns", "1x1,2x2", "--visibilities", "none,rays"]);
    args.extend(TINY);
    let o = vplab(&args).output().unwrap();
    assert!(o.status.success(), "{}\n{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    let rows = rows_json(&out);
    let ids: Vec<&str> = rows.iter().map(|r| r["id"].as_str().unwrap()).collect();
    assert_eq!(ids, ["sii-64-1x1", "sii-64-2x2", "sii-64-1x1-rays", "sii-64-2x2-rays"]);
    let row = |id: &str| rows.iter().find(|r| r["id"] == id).unwrap();
    for id in ["sii-64-1x1-rays", "sii-64-2x2-rays"] {
        let r = row(id);
        assert_eq!(r["visibility"], "rays", "{id}");
        assert!(r["command"].as_str().unwrap().contains("--vpl-visibility rays"), "{id}");
        assert!(r["visibility_rays"]["lighting"].as_u64().unwrap() > 0, "{id}: {}", r["visibility_rays"]);
        // Shadow rays change the image.
        assert_ne!(r["indirect_hash"], row(id.trim_end_matches("-rays"))["indirect_hash"], "{id}");
    }
    // The 2x2 with rays is compared with the 1x1 with rays: the same SSD
    // as a render of that 1x1 would give, not zero and not the none row's.
    let ssd = |id: &str| row(id)["vs_not_interleaved"]["ssd"].as_f64().unwrap();
    assert!(ssd("sii-64-2x2-rays") > 0.0 && ssd("sii-64-2x2-rays") != ssd("sii-64-2x2"));
    assert_eq!(ssd("sii-64-1x1-rays"), 0.0);
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let header = fields(csv.lines().next().unwrap());
    let col = header.iter().position(|h| h == "visibility").unwrap();
    let column: Vec<String> = csv.lines().skip(1).map(|l| fields(l)[col].clone()).collect();
    assert_eq!(column, ["none", "none", "rays", "rays"]);

    // report.md's visibility section: each rays row against the same
    // configuration without, against the ground truth.
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for pattern in ["1x1", "2x2"] {
        let ratio = visibility_ratio(&report, &format!("sii {pattern}"), "rays", 64);
        assert!(ratio.is_finite() && ratio > 0.0, "{pattern}: {ratio}\n{report}");
    }
    // The thesis' tables hold the rows without visibility only.
    assert!(!report.split("## VPL visibility").next().unwrap().contains("VPLs 2x2 rays"), "{report}");
}

#[test]
fn an_interrupted_bench_resumes_without_measuring_again() {
    let dir = tempfile::tempdir().unwrap();
    let (resumed, straight) = (dir.path().join("resumed"), dir.path().join("straight"));
    let grid = ["--vpls", "64,256", "--patterns", "1x1,2x2,8x8", "--frames", "4", "--warmup", "0"];
    let args = |out: &Path| {
        let mut a: Vec<String> = ["bench", "--out", out.to_str().unwrap()].map(String::from).to_vec();
        a.extend(TINY[..6].iter().map(|s| s.to_string()));
        a.extend(grid.map(String::from));
        a
    };
    let argv = |out: &Path| args(out);
    let r_args = argv(&resumed);
    let r_args: Vec<&str> = r_args.iter().map(String::as_str).collect();

    // Ctrl-C (SIGINT) once three configurations are done.
    let mut child = vplab(&r_args).stdout(std::process::Stdio::piped()).stderr(std::process::Stdio::piped()).spawn().unwrap();
    let configs = resumed.join("configs");
    let start = std::time::Instant::now();
    while std::fs::read_dir(&configs).map(|d| d.count()).unwrap_or(0) < 3 {
        assert!(start.elapsed().as_secs() < 120, "no configuration finished in 2 minutes");
        assert!(child.try_wait().unwrap().is_none(), "the bench ended before it was interrupted");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    // A second bench into the folder while the first runs is refused.
    let o = vplab(&r_args).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && stderr.contains("in use by another vplab bench"), "{stderr}");
    assert!(child.try_wait().unwrap().is_none(), "the first bench ended while the second was refused");
    let killed = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(killed.success());
    let o = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "an interrupted bench exits 130:\n{stderr}");
    assert!(stderr.contains("run the same command again to resume"), "{stderr}");
    let partial = rows_json(&resumed);
    assert!(partial.len() >= 3 && partial.len() < 12, "{} rows after the interrupt", partial.len());
    assert!(std::fs::read_to_string(resumed.join("report.md")).unwrap().contains("Partial"));
    let kept: Vec<(std::path::PathBuf, Vec<u8>, std::time::SystemTime)> = std::fs::read_dir(&configs)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            let m = std::fs::metadata(&p).unwrap().modified().unwrap();
            (p.clone(), std::fs::read(&p).unwrap(), m)
        })
        .collect();

    // A finished 1x1 image whose group is not done is kept, exactly, for
    // the SSD of the group's remaining patterns.
    for (path, _, _) in &kept {
        let id = path.file_stem().unwrap().to_str().unwrap();
        let Some(group) = id.strip_suffix("-1x1") else { continue };
        let pending = ["2x2", "8x8"].iter().any(|p| !configs.join(format!("{group}-{p}.json")).exists());
        let cached = resumed.join(".cache").join(format!("{id}.exr"));
        if pending {
            assert!(cached.exists(), "{}", cached.display());
            let row: serde_json::Value = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
            let (_, _, pixels) = vplab::output::read_rgb32f(&cached).unwrap();
            assert_eq!(vplab::bench::row::hash_f32(&pixels), row["indirect_hash"].as_str().unwrap(), "{id}");
        }
    }

    // Resume: the rest is measured, nothing finished is written again.
    let o = vplab(&r_args).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains(&format!("{} finished earlier", kept.len())), "{stdout}");
    for (p, bytes, modified) in &kept {
        assert_eq!(&std::fs::read(p).unwrap(), bytes, "{} was rewritten", p.display());
        assert_eq!(std::fs::metadata(p).unwrap().modified().unwrap(), *modified, "{} was touched", p.display());
    }
    assert!(!resumed.join(".cache").exists(), "the baselines' cache outlives a finished bench");

    // The same rows as a bench that was never interrupted: every
    // configuration, the same images (hashes) and errors.
    let s_args = argv(&straight);
    let s_args: Vec<&str> = s_args.iter().map(String::as_str).collect();
    assert!(vplab(&s_args).status().unwrap().success());
    let (a, b) = (rows_json(&resumed), rows_json(&straight));
    assert_eq!(a.len(), 12);
    let key = |r: &serde_json::Value| {
        (r["id"].clone(), r["indirect_hash"].clone(), r["vs_not_interleaved"].clone(), r["vs_exhaustive"].clone())
    };
    assert_eq!(a.iter().map(key).collect::<Vec<_>>(), b.iter().map(key).collect::<Vec<_>>());

    // Other settings in the same folder are refused, not mixed in.
    let mut other = r_args.clone();
    other.extend(["--seed", "2"]);
    let o = vplab(&other).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && stderr.contains("holds a bench of other settings") && stderr.contains("seed"), "{stderr}");
}

#[test]
fn compare_gives_hand_computed_metrics() {
    let dir = tempfile::tempdir().unwrap();
    let p = |name: &str| dir.path().join(name);
    // Two pixels: grey 0.5 and black, against grey 0.25 and black.
    write_exr(&p("a.exr"), 2, 1, &[0.5, 0.5, 0.5, 0.0, 0.0, 0.0]).unwrap();
    write_exr(&p("b.exr"), 2, 1, &[0.25, 0.25, 0.25, 0.0, 0.0, 0.0]).unwrap();
    let (m, exposure, size) = vplab::bench::compare_files(&p("a.exr"), &p("b.exr"), Some(1.0)).unwrap();
    assert_eq!((exposure, size), (1.0, (2, 1)));
    // SSD: one pixel's luminance off by 0.25 (0.299 + 0.587 + 0.114 = 1).
    assert!((m.ssd - 0.0625).abs() < 1e-9, "{}", m.ssd);
    // RMSE: three of six values off by 0.25: sqrt(3 · 0.0625 / 6).
    assert!((m.rmse - 0.03125f64.sqrt()).abs() < 1e-9, "{}", m.rmse);
    // PSNR: 10·log10(1 / 0.03125) = 15.051 dB.
    assert!((m.psnr_db - 10.0 * 32f64.log10()).abs() < 1e-9, "{}", m.psnr_db);
    // relMSE: ε = (0.01 · mean b)², mean b = 0.125; three values (0.25²)/(0.25² + ε).
    let eps = (0.01f64 * 0.125).powi(2);
    assert!((m.rel_mse - 0.5 * 0.0625 / (0.0625 + eps)).abs() < 1e-9, "{}", m.rel_mse);
    assert!(m.flip_mean > 0.0 && m.flip_mean < 1.0);
    // The default exposure maps the reference's 99th-percentile luminance (0.25) to 1.
    assert_eq!(vplab::bench::compare_files(&p("a.exr"), &p("b.exr"), None).unwrap().1, 4.0);

    // An image against itself, through the binary: zero error, infinite PSNR.
    let o =
        Command::new(env!("CARGO_BIN_EXE_vplab")).args(["compare", "a.exr", "a.exr"]).current_dir(dir.path()).output().unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for line in ["thesis SSD  0.000000", "RMSE        0.000000e0", "PSNR        inf dB", "mean FLIP   0.000000"] {
        assert!(stdout.contains(line), "'{line}' not in:\n{stdout}");
    }
    // A larger, varied image against itself.
    let rgb: Vec<f32> = (0..64 * 48 * 3).map(|i| ((i * 7919) % 101) as f32 / 50.0).collect();
    write_exr(&p("noise.exr"), 64, 48, &rgb).unwrap();
    let (m, _, _) = vplab::bench::compare_files(&p("noise.exr"), &p("noise.exr"), None).unwrap();
    assert_eq!((m.ssd, m.rmse, m.rel_mse, m.flip_mean), (0.0, 0.0, 0.0, 0.0));
    assert!(m.psnr_db.is_infinite());
}
