//! `vplab view` in a real window: under Xvfb (tools/test installs xvfb) on
//! lavapipe, with the validation layer where it is installed. Keys are
//! scripted with `--press FRAME:KEY` and go through the same table as the
//! keyboard; `--resize` asks the X server for another window size.
mod common;
use common::run_vplab;
use std::path::Path;
use std::process::Command;

fn under_xvfb(args: &[&str], dir: &Path) -> (i32, String, String) {
    run_vplab(args, dir, true)
}

fn assert_clean(code: i32, stdout: &str, stderr: &str) {
    assert_eq!(code, 0, "vplab view failed:\nstdout:\n{stdout}\nstderr:\n{stderr}");
    assert!(!stderr.contains("vulkan validation") && !stderr.contains("panicked"), "{stderr}");
    assert!(!stderr.contains("leaked"), "{stderr}");
}

#[test]
fn thirty_frames_with_a_resize_in_the_middle_are_validation_clean() {
    let dir = tempfile::tempdir().unwrap();
    let (code, stdout, stderr) =
        under_xvfb(&["view", "--frames", "30", "--size", "320x192", "--resize", "12:256x160", "--out", "v"], dir.path());
    assert_clean(code, &stdout, &stderr);
    assert!(stdout.contains("swapchain 320x192"), "{stdout}");
    // The resize reached the window, the swapchain and the renderer.
    assert!(stdout.contains("window resized to 256x160"), "{stdout}");
    assert!(stdout.contains("swapchain 256x160"), "{stdout}");
    assert!(stdout.contains("renderer: direct at 256x160"), "{stdout}");
    assert!(stdout.contains("view: 30 frames"), "{stdout}");
    // The exit summary times the viewer's own stages too.
    for stage in ["shadow", "gbuffer", "direct", "composite", "display", "present"] {
        assert!(stdout.lines().any(|l| l.starts_with(stage)), "no {stage} row:\n{stdout}");
    }
}

#[test]
fn keys_switch_technique_pattern_vpls_split_vsync_and_show_every_buffer() {
    let dir = tempfile::tempdir().unwrap();
    // sii 2x2 shows 15 buffers: b at frames 3..=17 visits each and returns to the final image.
    let mut press = vec!["1:p".to_string(), "9:f2".to_string()];
    press.extend((3..=17).map(|f| format!("{f}:b")));
    press.extend(
        [
            "18:2", "19:m", "20:minus", "21:plus", "22:P", "23:B", "24:B", "25:l", "26:left", "26:up", "27:v", "28:o", "29:f2",
            "30:1", "31:x", "32:h",
        ]
        .map(String::from),
    );
    let press = press.join(",");
    let args = [
        "view",
        "--technique",
        "sii",
        "--split",
        "direct",
        "--reconstruction",
        "gaussian",
        "--vpls",
        "64",
        "--size",
        "320x192",
        "--indirect-size",
        "64x64",
        "--rsm-size",
        "128x96",
        "--frames",
        "34",
        "--press",
        &press,
        "--out",
        "v",
    ];
    let (code, stdout, stderr) = under_xvfb(&args, dir.path());
    assert_clean(code, &stdout, &stderr);
    for line in [
        "renderer: sii at 320x192, 64 VPLs, pattern 1x1",
        "renderer: sii at 320x192, 64 VPLs, pattern 2x2",
        "showing G-buffer position (gbuffer.position)",
        "showing RSM flux (rsm.flux)",
        "showing split position (sub-buffers) (split.position)",
        "showing lit sub-buffers (interleave.lit)",
        "showing indirect before blur (merged) (interleave.merged)",
        "showing discontinuity edges (discontinuity.edges)",
        "showing indirect after blur (indirect.lowres)",
        "showing indirect irradiance (upsampled) (indirect.irradiance)",
        "showing final image (composite.final)",
        "renderer: rsm at 320x192, 64 VPLs, pattern 2x2, Direct split",
        "renderer: rsm at 320x192, 64 VPLs, pattern 2x2, Remap split",
        "renderer: rsm at 320x192, 32 VPLs, pattern 2x2, Remap split",
        "renderer: rsm at 320x192, 64 VPLs, pattern 2x2, Remap split",
        "renderer: rsm at 320x192, 64 VPLs, pattern 1x1, Remap split",
        "showing indirect buffer (before upsample) (indirect.lowres)",
        "RSM layer 0 of 1",
        "(vsync off)",
        "renderer: direct at 320x192",
        "exposure ",
        "vplab view keys:",
    ] {
        assert!(stdout.contains(line), "no '{line}' in:\n{stdout}\nstderr:\n{stderr}");
    }
    // The arrows turned the light: two different directions were printed.
    let lights: Vec<&str> = stdout.lines().filter(|l| l.starts_with("light direction (")).collect();
    assert!(lights.len() == 2 && lights[0] != lights[1], "{lights:?}");
    // Screenshots are what the window showed, with the live timings beside
    // them; O hid the overlay before the second.
    for (n, stage, overlay) in [(1, "splat", true), (2, "gather", false)] {
        let png = image::open(dir.path().join(format!("v/screenshot-{n}.png"))).unwrap().to_rgb8();
        assert_eq!(png.dimensions(), (320, 192));
        assert!(png.pixels().filter(|p| p.0.iter().any(|&c| c > 16)).count() > 1000, "screenshot {n} is black");
        // The timings overlay's text, white, in the top-left corner (left of the box: background).
        let white =
            (0..60).flat_map(|x| (0..40).map(move |y| (x, y))).filter(|&(x, y)| png.get_pixel(x, y).0.iter().all(|&c| c > 200));
        assert_eq!(white.count() > 20, overlay, "screenshot {n}: is the overlay shown? expected {overlay}");
        let json: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.path().join(format!("v/screenshot-{n}.timings.json"))).unwrap()).unwrap();
        let stages: Vec<&str> = json["stages"].as_array().unwrap().iter().map(|s| s["name"].as_str().unwrap()).collect();
        for want in [stage, "display", "present"] {
            assert!(stages.contains(&want), "screenshot {n}: no {want} in {stages:?}");
        }
        assert!(json["frame_ms"]["median"].as_f64().unwrap() > 0.0);
        assert_eq!(json["validation"]["errors"], 0);
    }
}

#[test]
fn without_a_display_the_viewer_says_so_in_one_sentence() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_vplab"))
        .args(["view", "--frames", "1"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .current_dir(dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_ne!(out.status.code(), Some(0));
    assert!(!stderr.contains("panicked"), "{stderr}");
    let last = stderr.lines().last().unwrap_or_default();
    assert!(last.starts_with("vplab: vplab view needs a display") && last.contains("xvfb-run"), "{stderr}");
}
