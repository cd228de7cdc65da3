//! The binary: outputs of `render`, and one clear sentence with a non-zero
//! exit (never a panic) for every user error.
mod common;
use common::validation_flag;
use std::process::Command;

fn vplab(args: &[&str], dir: &std::path::Path) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_vplab")).args(args).current_dir(dir).output().expect("run vplab");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn render_writes_every_output_atomically() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = vec!["render", "--size", "96x64", "--frames", "3", "--warmup", "1", "--shadow-size", "256", "--out", "o"];
    args.extend(validation_flag());
    let (code, stdout, stderr) = vplab(&args, dir.path());
    assert_eq!(code, 0, "stdout:\n{stdout}\nstderr:\n{stderr}");
    assert!(!stdout.contains("validation error") && !stderr.contains("validation error"), "{stderr}");
    let out = dir.path().join("o");
    for name in ["position", "normal", "albedo", "direct", "indirect"] {
        let img = image::open(out.join(format!("{name}.exr"))).unwrap_or_else(|e| panic!("{name}.exr: {e}"));
        assert_eq!((img.width(), img.height()), (96, 64), "{name}.exr");
        assert!(img.to_rgb32f().iter().all(|v| v.is_finite()), "{name}.exr has non-finite values");
    }
    let png = image::open(out.join("final.png")).unwrap();
    assert_eq!((png.width(), png.height()), (96, 64));
    // No temporary file is left behind.
    let leftovers: Vec<_> =
        std::fs::read_dir(&out).unwrap().flatten().filter(|e| e.file_name().to_string_lossy().starts_with('.')).collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");

    let t: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("timings.json")).unwrap()).unwrap();
    assert_eq!(t["frames"], 3);
    assert_eq!(t["warmup"], 1);
    assert!(t["device"]["name"].as_str().is_some_and(|n| !n.is_empty()));
    assert!(t["device"]["vulkan_version"].as_str().is_some());
    assert_eq!(t["parameters"]["size"], serde_json::json!([96, 64]));
    let names: Vec<_> = t["stages"].as_array().unwrap().iter().map(|s| s["name"].as_str().unwrap().to_string()).collect();
    assert_eq!(names, ["shadow", "gbuffer", "direct", "composite"]);
    for s in t["stages"].as_array().unwrap() {
        let ms = &s["ms"];
        let (lo, med, hi) = (ms["min"].as_f64().unwrap(), ms["median"].as_f64().unwrap(), ms["max"].as_f64().unwrap());
        assert!(0.0 <= lo && lo <= med && med <= hi, "{s}");
    }
    // Every pixel is shaded once by the full-screen passes.
    let direct = t["stages"].as_array().unwrap().iter().find(|s| s["name"] == "direct").unwrap();
    if let Some(f) = common::statistics_or_skip(direct["statistics"]["fragment_shader_invocations"].as_u64(), "direct") {
        assert!(f >= 96 * 64, "direct shaded {f} fragments");
    }
    assert!(t["indirect_ms"].is_null(), "direct has no indirect span");
}

/// Sizes, VPLs and frames of the small indirect renders below.
const SMALL_INDIRECT: [&str; 12] =
    ["--size", "80x48", "--indirect-size", "40x24", "--rsm-size", "64x32", "--vpls", "32", "--frames", "2", "--warmup", "1"];

#[test]
fn rsm_timings_name_every_stage_and_parameter() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = [&["render", "--technique", "rsm"][..], &SMALL_INDIRECT, &["--out", "o"]].concat();
    args.extend(validation_flag());
    let (code, stdout, stderr) = vplab(&args, dir.path());
    assert_eq!(code, 0, "stdout:\n{stdout}\nstderr:\n{stderr}");
    assert!(stdout.contains("upsample recomputed"), "{stdout}");
    let t: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.path().join("o/timings.json")).unwrap()).unwrap();
    let names: Vec<_> = t["stages"].as_array().unwrap().iter().map(|s| s["name"].as_str().unwrap().to_string()).collect();
    assert_eq!(names, ["rsm", "gbuffer", "direct", "gather", "upsample", "composite"]);
    // The indirect span is gather → upsample, no longer than the frame; the
    // thesis' span is the gather alone (no upsample).
    let (indirect, frame) = (t["indirect_ms"]["median"].as_f64().unwrap(), t["frame_ms"]["median"].as_f64().unwrap());
    assert!(indirect > 0.0 && indirect <= frame, "indirect {indirect} frame {frame}");
    let thesis = t["thesis_ms"]["median"].as_f64().unwrap();
    assert!(thesis > 0.0 && thesis < indirect, "thesis {thesis} indirect {indirect}");
    assert_eq!(t["parameters"]["serialize_stages"], false, "critical-path attribution by default");
    assert!(t["upsample_recomputed_pixels"]["median"].as_f64().is_some());
    // Every clamp and offset of the indirect light is recorded.
    let p = &t["parameters"]["indirect"];
    for key in [
        "rsm_flux_unit_w",
        "gather_samples_evaluated_per_pixel",
        "vpl_disc_scale_k",
        "vpl_min_distance_m",
        "upsample_normal_cos",
        "upsample_plane_tolerance_fraction_of_camera_distance",
    ] {
        assert!(p[key].as_f64().is_some_and(f64::is_finite), "parameters.indirect.{key}: {}", p[key]);
    }
    assert_eq!(p["gather_samples"], 32);
    // … and each light's own: its texel's measure and the gather's radius in its map.
    for key in ["rsm_texel_measure", "gather_radius", "gather_weight_scale", "flux_share"] {
        let v = &t["parameters"]["lights"][0][key];
        assert!(v.as_f64().is_some_and(f64::is_finite), "parameters.lights[0].{key}: {v}");
    }
    // The gather shades each indirect pixel once.
    let gather = t["stages"].as_array().unwrap().iter().find(|s| s["name"] == "gather").unwrap();
    if let Some(f) = common::statistics_or_skip(gather["statistics"]["fragment_shader_invocations"].as_u64(), "gather") {
        assert!(f >= 40 * 24, "gather shaded {f} fragments");
    }
}

#[test]
fn user_errors_are_one_sentence_and_a_non_zero_exit() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.gltf");
    std::fs::create_dir(dir.path().join("occupied")).unwrap();
    std::fs::write(dir.path().join("occupied/notes.txt"), "not a bench").unwrap();
    vplab::output::write_exr(&dir.path().join("small.exr"), 2, 1, &[0.0; 6]).unwrap();
    vplab::output::write_exr(&dir.path().join("big.exr"), 3, 1, &[0.0; 9]).unwrap();
    vplab::output::write_png(&dir.path().join("small.png"), 2, 1, &[0; 6]).unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["render".into(), "--scene".into(), missing.display().to_string()], "missing.gltf"),
        (vec!["render".into(), "--size".into(), "0x10".into()], "WxH"),
        (
            ["render", "--technique", "sii", "--point", "0,1,0", "--vpl-positions", "f16"].map(String::from).to_vec(),
            "--vpl-positions",
        ),
        (vec!["render".into(), "--splat-draws".into(), "some".into()], "--splat-draws"),
        (vec!["render".into(), "--splat-threshold".into(), "inf".into()], "--splat-threshold"),
        (vec!["render".into(), "--vpls".into(), "0".into()], "--vpls"),
        (vec!["render".into(), "--pattern".into(), "2x2".into()], "only rsm and sii are interleaved"),
        (["render", "--technique", "exhaustive", "--interleave", "always"].map(String::from).to_vec(), "--pattern"),
        (["render", "--technique", "sii", "--pattern", "8x8", "--vpls", "63"].map(String::from).to_vec(), "--vpls"),
        (["render", "--technique", "rsm", "--pattern", "2x0"].map(String::from).to_vec(), "--pattern"),
        (["render", "--technique", "rsm", "--split", "lookup"].map(String::from).to_vec(), "--split"),
        (["render", "--technique", "rsm", "--blur-sigma", "0"].map(String::from).to_vec(), "--blur-sigma"),
        // A Gaussian wider than the blur's window: radius ⌈2 · 5 · 8⌉ = 80 > 63.
        (
            [
                "render",
                "--technique",
                "rsm",
                "--pattern",
                "8x8",
                "--vpls",
                "64",
                "--reconstruction",
                "gaussian",
                "--blur-sigma",
                "5",
            ]
            .map(String::from)
            .to_vec(),
            "radius 80 pixels, beyond the blur's reach of 63 (at most 3.9375)",
        ),
        (vec!["render".into(), "--rsm-radius".into(), "0".into()], "--rsm-radius"),
        // f16 offsets that leave their texel are refused before any map's memory is checked …
        (
            ["render", "--technique", "rsm", "--rsm-offsets", "f16", "--rsm-size", "8192x8192", "--size", "16x16"]
                .map(String::from)
                .to_vec(),
            "--rsm-offsets: f16 offsets would move a gather sample by up to 2.83 texels",
        ),
        // … and maps no device holds are refused before allocation, saying how many lights fit.
        (
            [
                "render",
                "--technique",
                "rsm",
                "--rsm-size",
                "16384x16384",
                "--size",
                "16x16",
                "--point",
                "0.2,0.3,0.2",
                "--point",
                "0.3,0.3,0.3",
            ]
            .map(String::from)
            .to_vec(),
            "the 2 lights' RSMs need 12 layers of 9.66 GB (116 GB in all), beyond ",
        ),
        (vec!["render".into(), "--upsample-normal-cos".into(), "2".into()], "cosine"),
        (vec!["render".into(), "--rsm-weights".into(), "fancy".into()], "--rsm-weights"),
        (vec!["render".into(), "--device".into(), "no-such-gpu".into()], "no-such-gpu"),
        (vec!["render".into(), "--sun".into(), "0,0,0".into()], "--sun"),
        // Issue 19: a negative number is a value (refused by its parser), not a flag.
        (["render", "--exposure", "-1"].map(String::from).to_vec(), "expected a positive finite number, got '-1'"),
        (["render", "--rsm-radius", "-0.5"].map(String::from).to_vec(), "got '-0.5'"),
        // Issue 19: a light whose outputs could overflow f32 is refused up front, named.
        (["render", "--point", "0,1,0:1e35"].map(String::from).to_vec(), "--point: a light of intensity (W/sr) 1.000e35"),
        (["render", "--sun", "0,-1,0:1e30"].map(String::from).to_vec(), "--sun: a light of irradiance"),
        (vec!["render".into(), "--frames".into(), "0".into()], "frames"),
        (["render", "--technique", "groundtruth", "--frames", "3"].map(String::from).to_vec(), "--spp"),
        (["render", "--technique", "groundtruth", "--spp", "0"].map(String::from).to_vec(), "--spp"),
        (
            ["render", "--technique", "groundtruth", "--spp", "1"].map(String::from).to_vec(),
            "gives no estimate of the ground truth's own error",
        ),
        (["view", "--technique", "groundtruth"].map(String::from).to_vec(), "vplab render --technique groundtruth"),
        (["bench", "--techniques", "direct"].map(String::from).to_vec(), "--techniques"),
        (["bench", "--vpls", "32", "--patterns", "1x1,8x8"].map(String::from).to_vec(), "--vpls"),
        (["bench", "--preset", "fast"].map(String::from).to_vec(), "--preset"),
        (["bench", "--patterns", "2x"].map(String::from).to_vec(), "--patterns"),
        (["bench", "--frames", "1"].map(String::from).to_vec(), "frames"),
        (["bench", "--out", "occupied"].map(String::from).to_vec(), "no bench.json"),
        (["bench", "--", "--pattern", "2x2"].map(String::from).to_vec(), "render options"),
        (["bench", "--", "--interleave", "always"].map(String::from).to_vec(), "only rsm and sii are interleaved"),
        (vec!["bench".into(), "--scene".into(), missing.display().to_string(), "--out".into(), "never".into()], "missing.gltf"),
        (["compare", "a.exr", "b.exr"].map(String::from).to_vec(), "a.exr: no such file"),
        (["compare", "occupied/notes.txt", "b.exr"].map(String::from).to_vec(), "notes.txt"),
        (["compare", "small.exr", "big.exr"].map(String::from).to_vec(), "small.exr: 2x1, but big.exr is 3x1"),
        (["compare", "small.exr", "small.exr", "--exposure", "0"].map(String::from).to_vec(), "--exposure"),
        (["compare", "small.png", "small.exr"].map(String::from).to_vec(), "small.png: a Rgb8 image, not linear float RGB"),
        (["view", "--warmup", "2"].map(String::from).to_vec(), "--warmup"),
        (["view", "--press", "3:nokey"].map(String::from).to_vec(), "no key named 'nokey'"),
        (["view", "--press", "x"].map(String::from).to_vec(), "FRAME:KEY"),
        (["view", "--resize", "3:0x10"].map(String::from).to_vec(), "WxH"),
        (["view", "--frames", "5", "--renderdoc-capture", "5"].map(String::from).to_vec(), "--frames 5 are rendered"),
        (["render", "--renderdoc-capture", "13"].map(String::from).to_vec(), "13 are rendered (3 warm-up + 10)"),
        (["render", "--renderdoc-out", "x"].map(String::from).to_vec(), "--renderdoc-capture"),
        (["bench", "--", "--renderdoc-capture", "1"].map(String::from).to_vec(), "--renderdoc-capture is a bench option"),
        (["bench", "--renderdoc-capture", "7"].map(String::from).to_vec(), "each configuration renders 7"),
        (["bench", "--", "--serialize-stages"].map(String::from).to_vec(), "--serialize-stages is a bench option"),
    ];
    for (args, needle) in cases {
        let argv: Vec<&str> = args.iter().map(String::as_str).collect();
        let (code, stdout, stderr) = vplab(&argv, dir.path());
        assert_ne!(code, 0, "{args:?} succeeded");
        assert!(!stderr.contains("panicked") && !stderr.contains("RUST_BACKTRACE"), "{args:?} panicked: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: stderr does not mention '{needle}':\n{stderr}\nstdout:\n{stdout}");
    }
    // A bench whose scene does not load leaves no folder that would then refuse the fixed command.
    assert!(!dir.path().join("never").exists());
}

#[test]
fn a_missing_vulkan_driver_is_one_sentence() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_vplab"))
        .args(["render", "--size", "8x8", "--out", "o"])
        .env("VK_DRIVER_FILES", dir.path().join("no-such-icd.json"))
        .env("VK_ICD_FILENAMES", dir.path().join("no-such-icd.json"))
        .current_dir(dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_ne!(out.status.code(), Some(0));
    assert!(!stderr.contains("panicked"), "{stderr}");
    let last = stderr.lines().last().unwrap_or_default();
    assert!(last.starts_with("vplab: ") && last.contains("Vulkan"), "{stderr}");
    assert!(!dir.path().join("o").exists(), "outputs were written without a device");
}

/// `--serialize-stages` puts a full barrier before each stage's first
/// timestamp: the images are bit-identical to a run without it (it only
/// orders work), timings.json says which attribution it used, and the spans
/// keep their order (thesis ≤ indirect ≤ frame). Interleaved RSM and SII, so
/// that every indirect stage is recorded both ways; under validation.
#[test]
fn serialized_stages_change_no_image_and_are_recorded() {
    let dir = tempfile::tempdir().unwrap();
    for technique in ["rsm", "sii"] {
        let run = |out: &str, serialize: bool| {
            let mut args =
                [&["render", "--technique", technique, "--pattern", "2x2"][..], &SMALL_INDIRECT, &["--out", out]].concat();
            if serialize {
                args.push("--serialize-stages");
            }
            args.extend(validation_flag());
            let (code, stdout, stderr) = vplab(&args, dir.path());
            assert_eq!(code, 0, "{args:?}\nstdout:\n{stdout}\nstderr:\n{stderr}");
            assert!(!stderr.contains("validation error"), "{stderr}");
            assert!(stdout.contains("thesis") && stdout.contains("indirect"), "the printed table shows both spans:\n{stdout}");
            let out = dir.path().join(out);
            let t: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("timings.json")).unwrap()).unwrap();
            assert_eq!(t["parameters"]["serialize_stages"], serialize, "{technique}");
            let timing = t["parameters"]["stage_timing"].as_str().unwrap();
            assert!(timing.starts_with(if serialize { "serialized" } else { "critical path" }), "{timing}");
            assert_eq!(t["validation"]["errors"], 0);
            let span = |k: &str| t[k]["median"].as_f64().unwrap_or_else(|| panic!("{technique}: no {k}"));
            let (thesis, indirect, frame) = (span("thesis_ms"), span("indirect_ms"), span("frame_ms"));
            assert!(0.0 < thesis && thesis < indirect && indirect <= frame, "{technique}: {thesis} {indirect} {frame}");
            let indirect_exr = image::open(out.join("indirect.exr")).unwrap().to_rgb32f().into_raw();
            let final_png = image::open(out.join("final.png")).unwrap().to_rgb8().into_raw();
            let bits: Vec<u32> = indirect_exr.iter().map(|v| v.to_bits()).collect();
            (bits, final_png)
        };
        let plain = run(&format!("{technique}-plain"), false);
        let serialized = run(&format!("{technique}-serialized"), true);
        assert!(plain.0.iter().any(|&b| f32::from_bits(b) > 0.0), "{technique}: an indirect image with light in it");
        assert!(plain.0 == serialized.0, "{technique}: indirect.exr differs with --serialize-stages");
        assert!(plain.1 == serialized.1, "{technique}: final.png differs with --serialize-stages");
    }
}

/// Issue 19: inside a closed box the default sun reaches no visible
/// surface; the render says so (and records the fraction lit), where the
/// Cornell box's spot lights 13% of what the camera sees.
#[test]
fn a_light_that_reaches_nothing_visible_is_warned_about() {
    let dir = tempfile::tempdir().unwrap();
    let c = |x: f32, y: f32, z: f32| [x, y, z];
    // The six faces of the cube [-1, 1]³.
    let faces = [
        [c(-1., -1., -1.), c(1., -1., -1.), c(1., -1., 1.), c(-1., -1., 1.)],
        [c(-1., 1., -1.), c(1., 1., -1.), c(1., 1., 1.), c(-1., 1., 1.)],
        [c(-1., -1., -1.), c(-1., 1., -1.), c(-1., 1., 1.), c(-1., -1., 1.)],
        [c(1., -1., -1.), c(1., 1., -1.), c(1., 1., 1.), c(1., -1., 1.)],
        [c(-1., -1., -1.), c(1., -1., -1.), c(1., 1., -1.), c(-1., 1., -1.)],
        [c(-1., -1., 1.), c(1., -1., 1.), c(1., 1., 1.), c(-1., 1., 1.)],
    ];
    let scene = common::gltf_files::write_quads(dir.path(), "box.gltf", &faces);
    let lit_fraction = |out: &str| -> f64 {
        let t: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.path().join(out).join("timings.json")).unwrap()).unwrap();
        t["parameters"]["direct_lit_fraction"].as_f64().unwrap()
    };
    let args = ["render", "--technique", "direct", "--size", "64x48", "--frames", "1", "--warmup", "0"];
    let (code, _, stderr) =
        vplab(&[&args[..], &["--scene", &scene, "--camera", "0,0,0:0,0,-1:60", "--out", "inside"]].concat(), dir.path());
    assert_eq!(code, 0, "{stderr}");
    assert!(stderr.contains("warning: the light reaches 0.00% of the visible surfaces directly"), "{stderr}");
    assert_eq!(lit_fraction("inside"), 0.0);
    let (code, _, stderr) = vplab(&[&args[..], &["--out", "cornell"]].concat(), dir.path());
    assert_eq!(code, 0, "{stderr}");
    assert!(!stderr.contains("warning: the light reaches"), "{stderr}");
    assert!(lit_fraction("cornell") > 0.05, "{}", lit_fraction("cornell"));
}

/// Issue 19: `vplab info` lists a scene's lights and cameras (and what is
/// ignored); `--light` and `--gltf-camera` choose among them by index or
/// name, a render says which lights it did not use, and a choice that is
/// not there is refused with the list.
#[test]
fn scene_lights_and_cameras_are_listed_and_chosen() {
    use common::gltf_files::{Builder, TRI};
    let dir = tempfile::tempdir().unwrap();
    let mut b = Builder::default();
    let pos = b.vec3(&TRI);
    let doc = serde_json::json!({
        "extensionsUsed": ["KHR_lights_punctual", "KHR_materials_transmission"],
        "extensions": {"KHR_lights_punctual": {"lights": [
            {"type": "directional", "name": "key", "intensity": 2},
            {"type": "point", "name": "fill", "intensity": 5},
        ]}},
        "cameras": [
            {"type": "perspective", "name": "rig", "perspective": {"yfov": 0.8, "znear": 0.1}},
            {"type": "perspective", "name": "front", "perspective": {"yfov": 0.6, "znear": 0.1}},
        ],
        "scenes": [{"nodes": [0, 1, 2, 3, 4]}],
        "nodes": [
            {"mesh": 0},
            {"extensions": {"KHR_lights_punctual": {"light": 0}}},
            {"translation": [0.2, 0.2, 1], "extensions": {"KHR_lights_punctual": {"light": 1}}},
            {"translation": [0.3, 0.3, 3], "camera": 0},
            {"translation": [0.1, 0.4, 2], "camera": 1},
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": pos}}]}],
    });
    let scene = b.write_gltf(dir.path(), "two.gltf", doc);
    let scene = scene.to_str().unwrap();
    let (code, stdout, stderr) = vplab(&["info", scene], dir.path());
    assert_eq!(code, 0, "{stderr}");
    for needle in [
        "1 triangles",
        "lights (2):",
        "  0 'key': directional",
        "  1 'fill': point at (0.2000, 0.2000, 1.0000), intensity (5.0000, 5.0000, 5.0000) W/sr",
        "cameras (2):",
        "  0 'rig': eye (0.3000, 0.3000, 3.0000)",
        "  1 'front': eye (0.1000, 0.4000, 2.0000)",
        "  - the extension KHR_materials_transmission is ignored",
    ] {
        assert!(stdout.contains(needle), "info lacks '{needle}':\n{stdout}");
    }
    let timings = |out: &str| -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(dir.path().join(out).join("timings.json")).unwrap()).unwrap()
    };
    let render = ["render", "--scene", scene, "--technique", "direct", "--size", "32x24", "--frames", "1", "--warmup", "0"];
    let (code, _, stderr) = vplab(&[&render[..], &["--out", "first"]].concat(), dir.path());
    assert_eq!(code, 0, "{stderr}");
    // Every light of the scene, by default.
    let t = timings("first");
    assert_eq!(t["parameters"]["lights"][0]["type"], "directional");
    assert_eq!(t["parameters"]["lights"][1]["type"], "point");
    assert_eq!(t["parameters"]["lights"][1]["name"], "fill");
    assert_eq!(t["parameters"]["camera"]["eye"], serde_json::json!([0.3, 0.3, 3.0].map(|v: f32| v as f64)));
    for pick in ["fill", "1"] {
        let (code, _, stderr) =
            vplab(&[&render[..], &["--light", pick, "--gltf-camera", "front", "--out", pick]].concat(), dir.path());
        assert_eq!(code, 0, "{stderr}");
        let t = timings(pick);
        assert_eq!(t["parameters"]["lights"][0]["type"], "point", "--light {pick}");
        assert_eq!(t["parameters"]["lights"].as_array().unwrap().len(), 1, "--light {pick}");
        assert_eq!(t["parameters"]["camera"]["eye"], serde_json::json!([0.1, 0.4, 2.0].map(|v: f32| v as f64)));
    }
    let (code, _, stderr) = vplab(&[&render[..], &["--light", "5"]].concat(), dir.path());
    assert_ne!(code, 0);
    assert!(stderr.contains("--light: scene ") && stderr.contains("has the lights 0 'key', 1 'fill'; none is '5'"), "{stderr}");
    let (code, _, stderr) = vplab(&[&render[..], &["--gltf-camera", "side"]].concat(), dir.path());
    assert_ne!(code, 0);
    assert!(stderr.contains("has the cameras 0 'rig', 1 'front'; none is 'side'"), "{stderr}");
}

/// `vplab info SCENE --export DIR`: one PLY per draw holding that draw's
/// triangles and vertices as loaded (every triangle once), and scene.json
/// naming each with its base colour, the light and the camera.
#[test]
fn info_exports_the_scene_as_loaded() {
    let dir = tempfile::tempdir().unwrap();
    let (code, stdout, stderr) = vplab(&["info", "cornell", "--export", "out"], dir.path());
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("exported to out: 3 PLY files"), "{stdout}");
    let scene = vplab::scene::Scene::load("cornell").unwrap();
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.path().join("out/scene.json")).unwrap()).unwrap();
    let meshes = doc["meshes"].as_array().unwrap();
    assert_eq!(meshes.len(), scene.draws.len());
    let mut triangles = 0;
    for (m, draw) in meshes.iter().zip(&scene.draws) {
        let bytes = std::fs::read(dir.path().join("out").join(m["file"].as_str().unwrap())).unwrap();
        let end = bytes.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
        let header = std::str::from_utf8(&bytes[..end]).unwrap();
        let count = |element: &str| -> usize {
            header.lines().find_map(|l| l.strip_prefix(&format!("element {element} "))).unwrap().parse().unwrap()
        };
        let (vertices, faces) = (count("vertex"), count("face"));
        assert_eq!(faces, draw.index_count as usize / 3);
        // 6 floats per vertex, then per face a count byte and 3 u32 indices.
        assert_eq!(bytes.len() - end, vertices * 24 + faces * 13, "{}", m["file"]);
        let material = &scene.materials[draw.material as usize];
        let colour: Vec<f32> = m["base_color"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap() as f32).collect();
        assert_eq!(colour, material.base_color_factor.to_vec());
        triangles += faces;
    }
    assert_eq!(triangles, scene.indices.len() / 3);
    assert_eq!(doc["lights"][0]["type"], "spot");
    assert_eq!(doc["lights"][0]["outer_cone_deg"].as_f64().unwrap().round(), 26.0);
    assert_eq!(doc["cameras"].as_array().unwrap().len(), 1);
}
