//! Shadowed direct light at scene scales from 1 mm to 10 km: every offset
//! and range is scaled to the scene's bounds, so the same scene at any scale
//! gives the same irradiance and the same shadow, and nothing non-finite.
mod common;
use common::{px3, render_checked};

/// A unit floor (y = 0) with a 0.2-wide occluder hovering at y = 0.5 over
/// its centre, everything multiplied by `scale`.
fn write_scene(dir: &std::path::Path, scale: f32) -> std::path::PathBuf {
    let quad = |y: f32, lo: f32, hi: f32| [[lo, y, lo], [hi, y, lo], [hi, y, hi], [lo, y, hi]];
    let vertices: Vec<[f32; 3]> =
        quad(0.0, 0.0, 1.0).into_iter().chain(quad(0.5, 0.4, 0.6)).map(|v| v.map(|c| c * scale)).collect();
    let indices: [u16; 12] = [0, 2, 1, 0, 3, 2, 4, 6, 5, 4, 7, 6];
    let mut bin = Vec::new();
    vertices.iter().flatten().for_each(|f| bin.extend(f.to_le_bytes()));
    indices.iter().for_each(|i| bin.extend(i.to_le_bytes()));
    let (min, max) = ([0.0, 0.0, 0.0], [scale, 0.5 * scale, scale]);
    let gltf = serde_json::json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}], "scene": 0,
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "buffers": [{"uri": "scene.bin", "byteLength": bin.len()}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 96},
            {"buffer": 0, "byteOffset": 96, "byteLength": 24}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 8, "type": "VEC3", "min": min, "max": max},
            {"bufferView": 1, "componentType": 5123, "count": 12, "type": "SCALAR"}
        ]
    });
    std::fs::write(dir.join("scene.bin"), &bin).unwrap();
    let path = dir.join("scene.gltf");
    std::fs::write(&path, serde_json::to_vec(&gltf).unwrap()).unwrap();
    path
}

fn check(scale: f32) {
    let dir = tempfile::tempdir().unwrap();
    let path = write_scene(dir.path(), scale);
    // Looking down onto the floor from above, slightly off-axis so the view
    // is not degenerate. The sun travels along (0.4, -1, 0): the occluder's
    // shadow is its square moved by 0.2 along +x, centred on (0.7, 0.5),
    // where the camera sees it.
    let camera = format!("{},{},{}:{},0,{}:40", 0.5 * scale, 2.5 * scale, 0.45 * scale, 0.5 * scale, 0.5 * scale);
    let run = render_checked(&[
        "--scene",
        path.to_str().unwrap(),
        "--size",
        "160x160",
        "--frames",
        "1",
        "--warmup",
        "0",
        "--shadow-size",
        "512",
        "--sun",
        "0.4,-1,0:1",
        "--camera",
        &camera,
    ]);
    let o = &run.outputs;
    let expected = 1.0 / 1.16f32.sqrt(); // E_L · cos θ
    let (mut lit, mut shadowed) = (0, 0);
    for i in 0..(o.width * o.height) as usize {
        let [x, y, z] = px3(&o.position, i).map(|c| c / scale);
        let n = px3(&o.normal, i);
        if n == [0.0; 3] || y.abs() > 1e-3 {
            continue; // background or the occluder
        }
        let e = px3(&o.direct, i)[0];
        let d = (x - 0.7).abs().max((z - 0.5).abs());
        if d < 0.08 {
            assert!(e < 1e-3, "scale {scale}: floor under the occluder at ({x}, {z}) has irradiance {e}");
            shadowed += 1;
        } else if d > 0.12 && x > 0.02 && x < 0.98 && z > 0.02 && z < 0.98 {
            assert!(
                (e - expected).abs() < 0.01 * expected,
                "scale {scale}: lit floor at ({x}, {z}) has irradiance {e}, expected {expected}"
            );
            lit += 1;
        }
    }
    assert!(lit > 3000 && shadowed > 150, "scale {scale}: lit {lit}, shadowed {shadowed}");
}

#[test]
fn one_millimetre() {
    check(1e-3);
}

#[test]
fn one_metre() {
    check(1.0);
}

#[test]
fn ten_kilometres() {
    check(1e4);
}

/// The indirect irradiance of the corner at `scale`, by `technique` with
/// `--vpl-visibility visibility`.
fn corner_indirect(scale: f32, technique: &str, visibility: &str) -> Vec<f32> {
    let dir = tempfile::tempdir().unwrap();
    let path = common::write_corner(dir.path(), scale);
    let camera = format!("{},{},{}:{},{},{}:45", 1.9 * scale, 1.3 * scale, -1.1 * scale, 0.35 * scale, 0.3 * scale, 0.5 * scale);
    let run = render_checked(&[
        "--scene",
        path.to_str().unwrap(),
        "--technique",
        technique,
        "--size",
        "64x48",
        "--indirect-size",
        "32x24",
        "--rsm-size",
        "64x64",
        "--vpls",
        "128",
        "--frames",
        "1",
        "--warmup",
        "0",
        "--sun",
        "-1,-1,0:1",
        "--camera",
        &camera,
        "--vpl-visibility",
        visibility,
    ]);
    run.outputs.indirect
}

#[test]
fn indirect_light_is_the_same_from_one_millimetre_to_ten_kilometres() {
    // Irradiance under a unit sun does not depend on the scene's scale: the
    // light frustum, the VPL regularisation and the upsampling tolerances
    // all scale with the scene, as do SII's splat bounds, the shadow rays'
    // offsets (at 1 mm the diagonal's 1e-6 carries them, at 10 km the
    // ulps) and the imperfect shadow maps' bias.
    for (technique, visibility) in
        [("exhaustive", "none"), ("rsm", "none"), ("sii", "none"), ("exhaustive", "rays"), ("sii", "ism")]
    {
        let what = format!("{technique} with visibility {visibility}");
        let reference = corner_indirect(1.0, technique, visibility);
        let lit = reference.iter().filter(|&&e| e > 1e-3).count();
        assert!(lit > 1000, "{what}: only {lit} lit values");
        for scale in [1e-3, 1e4] {
            let e = corner_indirect(scale, technique, visibility);
            let mut rel: Vec<f32> =
                reference.iter().zip(&e).filter(|(r, _)| **r > 1e-3).map(|(r, x)| ((x - r) / r).abs()).collect();
            rel.sort_by(f32::total_cmp);
            let median = rel[rel.len() / 2];
            assert!(median < 1e-3, "{what} at scale {scale}: median relative difference {median} from 1 m");
        }
    }
}
