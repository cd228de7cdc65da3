//! RenderDoc captures through the in-app API (tools/test installs
//! renderdoccmd and librenderdoc): a headless render, a bench and the
//! viewer each write an .rdc, and `renderdoccmd convert -c xml` of it holds
//! every stage's debug label and the images' names. Only offscreen targets
//! are read (replaying swapchain images crashes lavapipe). Where RenderDoc
//! is not installed, each test checks the one-sentence refusal instead.
mod common;
use std::path::{Path, PathBuf};
use std::process::Command;

fn renderdoc_installed() -> bool {
    let tool = Command::new("renderdoccmd").arg("version").output().is_ok_and(|o| o.status.success());
    tool && ["/usr/lib/librenderdoc.so", "/usr/lib/x86_64-linux-gnu/librenderdoc.so"].iter().any(|p| Path::new(p).exists())
}

fn vplab(args: &[&str], dir: &Path, xvfb: bool) -> (i32, String, String) {
    common::run_vplab(args, dir, xvfb)
}

/// Where RenderDoc is missing the run must fail saying so; true if it did.
fn refused_without_renderdoc(code: i32, stderr: &str) -> bool {
    if renderdoc_installed() {
        return false;
    }
    // tools/test installs RenderDoc: there, its absence is a failure.
    assert!(std::env::var_os("VPLAB_EXPECT_RENDERDOC").is_none(), "RenderDoc is not installed although tools/test installs it");
    assert_ne!(code, 0);
    assert!(stderr.lines().last().unwrap_or_default().contains("--renderdoc-capture needs RenderDoc"), "{stderr}");
    eprintln!("RenderDoc is not installed: checked the refusal only");
    true
}

/// The capture files a run printed ("... capture ...: PATH").
fn captures(stdout: &str, dir: &Path) -> Vec<PathBuf> {
    stdout
        .lines()
        .filter(|l| l.contains("RenderDoc capture of frame") && l.ends_with(".rdc"))
        .filter_map(|l| l.rsplit(": ").next())
        .map(|p| dir.join(p))
        .collect()
}

/// `renderdoccmd convert` of `rdc` to XML: (every debug label, the whole text).
fn labels_of(rdc: &Path) -> (Vec<String>, String) {
    assert!(std::fs::metadata(rdc).is_ok_and(|m| m.len() > 1000), "{} is missing or empty", rdc.display());
    let xml_path = rdc.with_extension("xml");
    let status = Command::new("renderdoccmd")
        .args(["convert", "-f"])
        .arg(rdc)
        .arg("-o")
        .arg(&xml_path)
        .args(["-c", "xml"])
        .output()
        .unwrap();
    assert!(status.status.success(), "renderdoccmd convert failed: {}", String::from_utf8_lossy(&status.stderr));
    let xml = std::fs::read_to_string(&xml_path).unwrap();
    let labels = xml
        .split("name=\"pLabelName\"")
        .skip(1)
        .filter_map(|rest| Some(rest.split_once('>')?.1.split_once('<')?.0.to_string()))
        .collect();
    (labels, xml)
}

fn has_name(xml: &str, name: &str) -> bool {
    xml.contains(&format!(">{name}<"))
}

#[test]
fn a_headless_render_capture_holds_every_stage_label_and_the_rsm_images() {
    let dir = tempfile::tempdir().unwrap();
    let configs = [
        ["--technique", "sii", "--split", "direct", "--reconstruction", "gaussian"],
        ["--technique", "rsm", "--split", "remap", "--reconstruction", "box"],
        ["--technique", "rsm", "--split", "none", "--reconstruction", "box"],
    ];
    for (i, extra) in configs.iter().enumerate() {
        let out = format!("o{i}");
        let mut args = vec![
            "render",
            "--pattern",
            "2x2",
            "--vpls",
            "64",
            "--size",
            "160x96",
            "--indirect-size",
            "64x64",
            "--rsm-size",
            "128x96",
            "--frames",
            "2",
            "--warmup",
            "1",
            "--renderdoc-capture",
            "2",
            "--out",
            &out,
        ];
        args.extend(extra);
        let (code, stdout, stderr) = vplab(&args, dir.path(), false);
        if refused_without_renderdoc(code, &stderr) {
            assert!(!dir.path().join(&out).exists(), "outputs were written without RenderDoc");
            return;
        }
        assert_eq!(code, 0, "{stdout}\n{stderr}");
        let files = captures(&stdout, dir.path());
        assert_eq!(files.len(), 1, "{stdout}");
        assert_eq!(files[0], dir.path().join(&out).join(format!("{}_frame2_capture.rdc", extra[1])));
        let timings: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.path().join(&out).join("timings.json")).unwrap()).unwrap();
        assert_eq!(timings["parameters"]["renderdoc"]["capture_frame"], 2);
        let (labels, xml) = labels_of(&files[0]);
        let stages: Vec<&str> = timings["stages"].as_array().unwrap().iter().map(|s| s["name"].as_str().unwrap()).collect();
        assert!(stages.len() >= 7, "{stages:?}");
        for stage in &stages {
            // One frame's labels: each stage exactly once.
            assert_eq!(labels.iter().filter(|l| l == stage).count(), 1, "{extra:?}: label {stage} in {labels:?}");
        }
        let mut names = vec!["rsm.position", "rsm.normal", "rsm.flux", "rsm.depth", "gbuffer.position", "interleave.lit"];
        names.extend((extra[3] != "none").then_some("split.position"));
        names.extend(["discontinuity.edges", "blur.between"]);
        for name in names {
            assert!(has_name(&xml, name), "{extra:?}: no object named {name}");
        }
        for (stage, present) in [("split", extra[3] != "none"), ("merge", extra[5] == "gaussian"), ("discontinuity", true)] {
            assert_eq!(stages.contains(&stage), present, "{extra:?}: stage {stage} in {stages:?}");
        }
    }
}

#[test]
fn without_renderdoc_a_capture_is_refused_in_one_sentence() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_vplab"))
        .args(["render", "--size", "16x16", "--renderdoc-capture", "1", "--out", "o"])
        .env("VPLAB_RENDERDOC_LIB", dir.path().join("no-librenderdoc.so"))
        .current_dir(dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_ne!(out.status.code(), Some(0));
    let last = stderr.lines().last().unwrap_or_default();
    assert!(last.starts_with("vplab: --renderdoc-capture needs RenderDoc") && last.contains("no-librenderdoc.so"), "{stderr}");
    assert!(!dir.path().join("o").exists(), "outputs were written");
}

#[test]
fn a_bench_captures_each_configuration_it_measures() {
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "bench",
        "--techniques",
        "rsm",
        "--vpls",
        "16",
        "--patterns",
        "1x1,2x2",
        "--size",
        "64x48",
        "--indirect-size",
        "32x32",
        "--rsm-size",
        "32x24",
        "--frames",
        "2",
        "--warmup",
        "1",
        "--renderdoc-capture",
        "1",
        "--out",
        "b",
    ];
    let (code, stdout, stderr) = vplab(&args, dir.path(), false);
    if refused_without_renderdoc(code, &stderr) {
        return;
    }
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    let files = captures(&stdout, dir.path());
    let want: Vec<PathBuf> =
        ["rsm-16-1x1", "rsm-16-2x2"].iter().map(|id| dir.path().join(format!("b/captures/{id}_capture.rdc"))).collect();
    assert_eq!(files, want, "{stdout}");
    let (labels, _) = labels_of(&files[1]);
    // The default interleaving: no split, the box reconstruction.
    for stage in ["rsm", "gather", "discontinuity", "blur", "blur.horizontal", "blur.vertical", "upsample", "composite"] {
        assert!(labels.iter().any(|l| l == stage), "no {stage} in {labels:?}");
    }
    // Its times were taken under RenderDoc: the report says so, and the
    // folder cannot be resumed without it (rows would mix).
    let report = std::fs::read_to_string(dir.path().join("b/report.md")).unwrap();
    assert!(report.contains("RenderDoc was loaded"), "{report}");
    // The same bench without its last four arguments (--renderdoc-capture 1 --out b), into b.
    let without: Vec<&str> = args[..args.len() - 4].iter().copied().chain(["--out", "b"]).collect();
    let (code, _, stderr) = vplab(&without, dir.path(), false);
    assert_ne!(code, 0);
    assert!(stderr.contains("renderdoc true there, false here"), "{stderr}");
}

#[test]
fn the_viewer_captures_the_next_frame_when_c_is_pressed() {
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "view",
        "--technique",
        "rsm",
        "--vpls",
        "16",
        "--size",
        "160x96",
        "--renderdoc",
        "--press",
        "2:c",
        "--frames",
        "4",
        "--out",
        "v",
    ];
    let (code, stdout, stderr) = vplab(&args, dir.path(), true);
    if refused_without_renderdoc(code, &stderr) {
        return;
    }
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    assert!(!stderr.contains("vulkan validation"), "{stderr}");
    let files = captures(&stdout, dir.path());
    assert_eq!(files, vec![dir.path().join("v/view_frame2_capture.rdc")], "{stdout}");
    let (labels, xml) = labels_of(&files[0]);
    for stage in ["rsm", "gbuffer", "direct", "gather", "upsample", "composite", "display", "present"] {
        assert_eq!(labels.iter().filter(|l| *l == stage).count(), 1, "{stage} in {labels:?}");
    }
    assert!(has_name(&xml, "display.output") && has_name(&xml, "rsm.flux"));
}
