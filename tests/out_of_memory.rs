//! Issue 29: out of memory is a sentence, never an abort. Scenes that once
//! aborted under an 8 GB address-space limit (`ulimit -v`) are generated
//! here and rendered in a child process under a 3 GB one: each is refused
//! in one sentence with exit status 1, while a scene that fits still
//! renders under the same limit. (The limits read from a cgroup are tested
//! on fake cgroup trees in src/memory.rs.)
mod common;
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Command, Output};

/// This test binary has the binary's allocator, so that the backstop can be
/// tested in a child of it.
#[global_allocator]
static ALLOCATOR: vplab::memory::Backstop = vplab::memory::Backstop;

/// The address-space limit of the children: enough for lavapipe with the
/// validation layer (a render maps about 1 GB), far less than the scenes.
const LIMIT: u64 = 3_000_000_000;

/// Runs `cmd` with RLIMIT_AS = `limit` in the child.
fn limited(mut cmd: Command, limit: u64) -> Output {
    // SAFETY: setrlimit is async-signal-safe and touches no parent state.
    unsafe {
        cmd.pre_exec(move || {
            let l = libc::rlimit { rlim_cur: limit, rlim_max: limit };
            if libc::setrlimit(libc::RLIMIT_AS, &l) == 0 {
                Ok(())
            } else {
                Err(std::io::Error::last_os_error())
            }
        });
    }
    cmd.output().expect("the child runs")
}

/// `vplab ARGS` under LIMIT (a render with the validation layer where
/// installed: it takes more memory).
fn vplab(args: &[&str], dir: &Path) -> (i32, String, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_vplab"));
    cmd.args(args).current_dir(dir);
    if args[0] == "render" {
        cmd.args(common::validation_flag());
    }
    let out = limited(cmd, LIMIT);
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

/// A grid of `n`×`n` quads (2n² triangles), written as NAME.bin, and the
/// document with `nodes` (each node index in `roots` a scene root).
fn grid_scene(dir: &Path, name: &str, n: u32, nodes: serde_json::Value, roots: serde_json::Value) {
    let mut bin = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            for c in [i as f32 / n as f32, j as f32 / n as f32, 0.0] {
                bin.extend_from_slice(&c.to_le_bytes());
            }
        }
    }
    let positions = bin.len();
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            for v in [a, a + 1, a + n + 2, a, a + n + 2, a + n + 1] {
                bin.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
    std::fs::write(dir.join(format!("{name}.bin")), &bin).unwrap();
    let vertices = (n + 1) * (n + 1);
    let doc = serde_json::json!({
        "asset": {"version": "2.0"},
        "buffers": [{"uri": format!("{name}.bin"), "byteLength": bin.len()}],
        "bufferViews": [
            {"buffer": 0, "byteLength": positions},
            {"buffer": 0, "byteOffset": positions, "byteLength": bin.len() - positions},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": vertices, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5125, "count": 6 * n * n, "type": "SCALAR"},
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "nodes": nodes,
        "scenes": [{"nodes": roots}],
        "scene": 0,
    });
    std::fs::write(dir.join(format!("{name}.gltf")), serde_json::to_vec(&doc).unwrap()).unwrap();
}

/// Exit status 1, and the last line of stderr is the one sentence, with no
/// abort or allocator message anywhere.
fn refused(dir: &Path, scene: &str) -> String {
    let (code, _, stderr) = vplab(&["render", "--scene", scene, "--out", "out"], dir);
    assert!(!stderr.contains("memory allocation of") && !stderr.contains("panicked"), "{stderr}");
    assert_eq!(code, 1, "{stderr}");
    let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("vplab: ")).collect();
    assert_eq!(errors.len(), 1, "{stderr}");
    assert_eq!(stderr.lines().last(), Some(errors[0]), "{stderr}");
    assert!(errors[0].contains(&format!("scene file {scene}: ")), "{stderr}");
    errors[0].to_string()
}

#[test]
fn scenes_too_large_for_the_limit_are_one_sentence() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // A 60,000-triangle mesh instanced 2,000 times by nodes: 1.2e8 triangles.
    let nodes: Vec<_> = (0..2000).map(|k| serde_json::json!({"mesh": 0, "translation": [k, 0, 0]})).collect();
    grid_scene(d, "instanced", 173, nodes.into(), (0..2000).collect::<Vec<_>>().into());
    let m = refused(d, "instanced.gltf");
    assert!(m.contains("flattened to 60552000 vertices and 359148000 indices in 2000 mesh instances"), "{m}");
    assert!(m.contains("needs about 8.19 GB; this process may use"), "{m}");
    // The least limit binds: here the address space, unless the machine
    // has less than 3 GB available.
    assert!(
        m.contains("(its 3.00 GB address-space limit (ulimit -v), less") || m.contains("(the memory available on this machine)"),
        "{m}"
    );

    // A hierarchy instancing one 338-triangle mesh 200,000 times: 400
    // parents of 500 leaves each.
    let mut nodes: Vec<_> =
        (0..400).map(|p| serde_json::json!({"children": (0..500).map(|c| 400 + 500 * p + c).collect::<Vec<_>>()})).collect();
    nodes.extend((0..200_000).map(|k| serde_json::json!({"mesh": 0, "translation": [k % 1000, k / 1000, 0]})));
    grid_scene(d, "hierarchy", 13, nodes.into(), (0..400).collect::<Vec<_>>().into());
    let m = refused(d, "hierarchy.gltf");
    assert!(m.contains("flattened to 39200000 vertices and 202800000 indices in 200000 mesh instances"), "{m}");
    assert!(m.contains("needs about 4.94 GB"), "{m}");

    // 2^31 VEC3 positions without a buffer view (zeros) under
    // KHR_mesh_quantization: refused by the check that needs no memory,
    // before 8.6 GB of indices are made for it.
    let doc = serde_json::json!({
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_mesh_quantization"], "extensionsRequired": ["KHR_mesh_quantization"],
        "accessors": [{"componentType": 5122, "count": 1u64 << 31, "type": "VEC3", "min": [0, 0, 0], "max": [0, 0, 0]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}], "scene": 0,
    });
    std::fs::write(d.join("quantized.gltf"), serde_json::to_vec(&doc).unwrap()).unwrap();
    let m = refused(d, "quantized.gltf");
    assert!(m.ends_with("mesh 0 has 2147483648 vertices (no indices), which is not a multiple of 3 for TRIANGLES"), "{m}");
}

/// CRC-32 (PNG's, ISO 3309) of `bytes`.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    !crc
}

/// A texture whose PNG header says 30000x30000 (its pixels are a 16x16
/// image's: it is refused from the header, before decoding), and a render
/// size from the command line too large to read back, are refused in one
/// sentence each under the limit.
#[test]
fn sizes_from_headers_and_the_command_line_are_checked_before_allocating() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut png = Vec::new();
    image::RgbImage::new(16, 16).write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).unwrap();
    // IHDR: 8 bytes of signature, length, "IHDR", width, height, ..., CRC.
    assert_eq!(&png[12..16], b"IHDR");
    png[16..20].copy_from_slice(&30000u32.to_be_bytes());
    png[20..24].copy_from_slice(&30000u32.to_be_bytes());
    let crc = crc32(&png[12..29]);
    png[29..33].copy_from_slice(&crc.to_be_bytes());
    std::fs::write(d.join("huge.png"), &png).unwrap();
    common::gltf_files::write_textured_quad(d, "huge.png", [1.0; 3]);
    let m = refused(d, "quad.gltf");
    assert!(m.contains("scene file quad.gltf: image 0, 30000x30000 pixels, needs about 19.8 GB; this process may use"), "{m}");

    // 8192x8192 outputs: refused before the first frame, by a GPU
    // allocation (on a CPU device, this process's memory) or the read-back,
    // both of which say what this process may use.
    let (code, _, stderr) = vplab(&["render", "--size", "8192x8192", "--out", "out"], d);
    assert_eq!(code, 1, "{stderr}");
    let last = stderr.lines().last().unwrap_or_default();
    assert!(last.starts_with("vplab: ") && last.contains("this process may use "), "{stderr}");
    assert!(!d.join("out/final.png").exists());

    // 16384x16384: a 4 GiB RGBA32F G-buffer image, beyond lavapipe's
    // largest image (maxResourceSize 2^32 - 1): refused before
    // vkCreateImage, which the validation layer flags as invalid usage.
    let (code, _, stderr) = vplab(&["render", "--size", "16384x16384", "--out", "out"], d);
    assert_eq!(code, 1, "{stderr}");
    assert!(!stderr.contains("InvalidFormatLimitsViolation"), "{stderr}");
    let last = stderr.lines().last().unwrap_or_default();
    assert!(last.starts_with("vplab: "), "{stderr}");
}

/// Under the same limit a scene that fits renders, and `vplab info` states
/// the limit it runs under.
#[test]
fn a_scene_that_fits_renders_under_the_same_limit() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::shared_scene("bevy_cornell_box/CornellBox.glb");
    let args = ["render", "--scene", &scene, "--size", "320x240", "--frames", "1", "--warmup", "0", "--out", "out"];
    let (code, _, stderr) = vplab(&args, dir.path());
    assert_eq!(code, 0, "{stderr}");
    assert!(dir.path().join("out/final.png").is_file());
    let (code, stdout, stderr) = vplab(&["info", &scene], dir.path());
    assert_eq!(code, 0, "{stderr}");
    let line = stdout.lines().find(|l| l.starts_with("memory: ")).unwrap_or_else(|| panic!("{stdout}"));
    assert!(line.starts_with("memory: this process may use "), "{line}");
    assert!(line.contains("address-space limit 3.00 GB (ulimit -v), "), "{line}");
}

/// An allocation that no estimate foresaw, and that is not fallible, ends
/// the process with the backstop's sentence and exit status 1, not Rust's
/// abort (SIGABRT). The child is this test binary, running the ignored
/// helper below under a 1 GB limit.
#[test]
fn the_backstop_turns_a_failed_allocation_into_a_sentence() {
    let mut cmd = Command::new(std::env::current_exe().unwrap());
    cmd.args(["--exact", "allocates_16_gb_infallibly", "--ignored", "--nocapture", "--test-threads", "1"]);
    let out = limited(cmd, 1_000_000_000);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    let line = stderr.lines().last().unwrap_or_default();
    assert_eq!(
        line,
        "vplab: out of memory: allocating 16000 MB failed under this process's 1000 MB address-space limit (ulimit -v); a smaller scene, image or VPL count needs less"
    );
    assert!(!stderr.contains("memory allocation of"), "{stderr}");
}

#[test]
#[ignore = "a helper: the_backstop_turns_a_failed_allocation_into_a_sentence runs it under a limit"]
fn allocates_16_gb_infallibly() {
    let v = vec![1u8; 16_000_000_000];
    panic!("16 GB were allocated under the limit ({} bytes)", v.len());
}
