//! glTF alphaMode MASK (issue 19): a card whose texture is transparent on
//! one half, above a floor and under a sun straight down. The cut half is
//! not surface in the G-buffer (the floor shows through), in the shadow map
//! (the floor under it is lit) and in the RSM (its texels are the floor's);
//! the opaque half is. BLEND is rendered as MASK at 0.5, with a note.
mod common;
use common::render_checked_with;

const CARD_Y: f32 = 0.5;

/// The floor (y = 0, x and z in [-1, 2], opaque) and the card (y = 0.5, x
/// and z in [0, 1], facing up) textured with alpha 0 for u < 0.5 and 1
/// beyond, under material `mode` (and its cutoff).
fn write_scene(dir: &std::path::Path, mode: serde_json::Value) -> std::path::PathBuf {
    let img = image::RgbaImage::from_fn(16, 16, |x, _| image::Rgba([200, 200, 200, if x < 8 { 0 } else { 255 }]));
    write_scene_with(dir, mode, &img)
}

/// `write_scene` with the card's texture `img`.
fn write_scene_with(dir: &std::path::Path, mode: serde_json::Value, img: &image::RgbaImage) -> std::path::PathBuf {
    img.save(dir.join("cut.png")).unwrap();
    let quad = |y: f32, lo: f32, hi: f32| [[lo, y, lo], [hi, y, lo], [hi, y, hi], [lo, y, hi]];
    let positions: Vec<[f32; 3]> = [quad(0.0, -1.0, 2.0), quad(CARD_Y, 0.0, 1.0)].concat();
    let normals = [[0.0f32, 1.0, 0.0]; 8];
    // u follows x across both quads.
    let uvs: Vec<[f32; 2]> = positions.iter().map(|p| [p[0].clamp(0.0, 1.0), p[2].clamp(0.0, 1.0)]).collect();
    let indices: [u16; 12] = [0, 2, 1, 0, 3, 2, 4, 6, 5, 4, 7, 6];
    let bin = common::gltf_files::vertex_bytes(&positions, &normals, &uvs, &indices);
    std::fs::write(dir.join("card.bin"), &bin).unwrap();
    let mut card = serde_json::json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}, "doubleSided": true});
    for (k, v) in mode.as_object().unwrap() {
        card[k] = v.clone();
    }
    let gltf = serde_json::json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}], "scene": 0,
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [
            {"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "indices": 3, "material": 0},
            {"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "indices": 4, "material": 1}
        ]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1.0]}}, card],
        "textures": [{"source": 0}],
        "images": [{"uri": "cut.png"}],
        "buffers": [{"uri": "card.bin", "byteLength": bin.len()}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 96},
            {"buffer": 0, "byteOffset": 96, "byteLength": 96},
            {"buffer": 0, "byteOffset": 192, "byteLength": 64},
            {"buffer": 0, "byteOffset": 256, "byteLength": 12},
            {"buffer": 0, "byteOffset": 268, "byteLength": 12}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 8, "type": "VEC3", "min": [-1, 0, -1], "max": [2, CARD_Y, 2]},
            {"bufferView": 1, "componentType": 5126, "count": 8, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": 8, "type": "VEC2"},
            {"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"},
            {"bufferView": 4, "componentType": 5123, "count": 6, "type": "SCALAR"}
        ]
    });
    let path = dir.join("card.gltf");
    std::fs::write(&path, serde_json::to_vec_pretty(&gltf).unwrap()).unwrap();
    path
}

/// Where the card's cut half (x < 0.5) and opaque half (x > 0.5) lie, with
/// a margin from the edges and the cut.
fn over(p: [f32; 2], cut: bool) -> bool {
    let x = if cut { (0.05..0.42).contains(&p[0]) } else { (0.58..0.95).contains(&p[0]) };
    x && (0.05..0.95).contains(&p[1])
}

fn render(path: &std::path::Path, technique: &str) -> vplab::render::RenderRun {
    render_checked_with(
        &[
            "--scene",
            path.to_str().unwrap(),
            "--technique",
            technique,
            "--size",
            "160x160",
            "--indirect-size",
            "80x80",
            "--rsm-size",
            "128x128",
            "--vpls",
            "64",
            "--frames",
            "1",
            "--warmup",
            "0",
            "--sun",
            "0,-1,0:3",
            "--camera",
            "0.5,3,0.55:0.5,0,0.5:35",
        ],
        true,
    )
}

#[test]
fn masked_texels_are_not_surface_in_the_gbuffer_the_shadow_map_and_the_rsm() {
    let dir = tempfile::tempdir().unwrap();
    for (mode, masked) in [
        (serde_json::json!({"alphaMode": "MASK", "alphaCutoff": 0.5}), true),
        (serde_json::json!({"alphaMode": "OPAQUE"}), false),
    ] {
        let path = write_scene(dir.path(), mode.clone());
        // Direct: the G-buffer and the shadow map.
        let o = render(&path, "direct").outputs;
        let (mut floor_under_cut, mut floor_under_opaque, mut card_over_cut) = (0, 0, 0);
        for i in 0..(o.width * o.height) as usize {
            let p = [o.position[3 * i], o.position[3 * i + 1], o.position[3 * i + 2]];
            if o.normal[3 * i + 1] == 0.0 && o.normal[3 * i] == 0.0 && o.normal[3 * i + 2] == 0.0 {
                continue; // background
            }
            let xz = [p[0], p[2]];
            if p[1].abs() < 1e-3 && over(xz, true) {
                floor_under_cut += 1;
                // Lit: the cut half casts no shadow (E = 3, cos 1).
                assert!(
                    (o.direct[3 * i + 1] - 3.0).abs() < 0.03,
                    "{mode}: floor under the cut at {p:?} has E {}",
                    o.direct[3 * i + 1]
                );
            }
            floor_under_opaque += (p[1].abs() < 1e-3 && over(xz, false)) as usize;
            card_over_cut += ((p[1] - CARD_Y).abs() < 1e-3 && over(xz, true)) as usize;
        }
        assert_eq!(floor_under_opaque, 0, "{mode}: the opaque half hides the floor");
        if masked {
            assert!(floor_under_cut > 500, "{mode}: {floor_under_cut} floor pixels seen through the cut");
            assert_eq!(card_over_cut, 0, "{mode}: the cut half is not surface");
        } else {
            assert_eq!(floor_under_cut, 0, "{mode}: the floor under an opaque card is hidden");
            assert!(card_over_cut > 500, "{mode}: {card_over_cut}");
        }
        // The RSM: its texels over the cut half are the floor's.
        let rsm = render(&path, "rsm").rsm.expect("the RSM is read back");
        let (mut rsm_floor_cut, mut rsm_card_cut, mut rsm_card_opaque) = (0, 0, 0);
        for t in &rsm.position {
            let xz = [t[0], t[2]];
            rsm_floor_cut += (t[1].abs() < 1e-3 && over(xz, true)) as usize;
            rsm_card_cut += ((t[1] - CARD_Y).abs() < 1e-3 && over(xz, true)) as usize;
            rsm_card_opaque += ((t[1] - CARD_Y).abs() < 1e-3 && over(xz, false)) as usize;
        }
        assert!(rsm_card_opaque > 100, "{mode}: {rsm_card_opaque} RSM texels on the opaque half");
        if masked {
            assert!(
                rsm_floor_cut > 100 && rsm_card_cut == 0,
                "{mode}: RSM floor {rsm_floor_cut}, card {rsm_card_cut} under the cut"
            );
        } else {
            assert!(
                rsm_floor_cut == 0 && rsm_card_cut > 100,
                "{mode}: RSM floor {rsm_floor_cut}, card {rsm_card_cut} under the cut"
            );
        }
    }
    // BLEND: as MASK at 0.5, said once.
    let path = write_scene(dir.path(), serde_json::json!({"alphaMode": "BLEND"}));
    let scene = vplab::scene::gltf::load(&path).unwrap();
    assert_eq!(scene.materials[1].alpha_cutoff, Some(0.5));
    assert!(scene.notes.iter().any(|n| n.contains("BLEND, rendered as MASK with alphaCutoff 0.5")), "{:?}", scene.notes);
}

/// The ground truth's rays pass through the cut half as the rasterised
/// passes do: straight down, they meet the floor (t = 1) under the cut and
/// the card (t = 0.5) under the opaque half; an opaque card stops both.
#[test]
fn the_ground_truths_rays_pass_through_masked_texels() {
    let dir = tempfile::tempdir().unwrap();
    let gpu = common::validated_gpu();
    for (mode, masked) in [
        (serde_json::json!({"alphaMode": "MASK", "alphaCutoff": 0.5}), true),
        (serde_json::json!({"alphaMode": "OPAQUE"}), false),
    ] {
        let scene = vplab::scene::gltf::load(&write_scene(dir.path(), mode.clone())).unwrap();
        let traced = vplab::trace::TraceScene::new(&gpu, &scene).unwrap();
        let points: Vec<[f32; 2]> = (0..400).map(|k| [(k % 20) as f32 / 20.0 + 0.025, (k / 20) as f32 / 20.0 + 0.025]).collect();
        let rays: Vec<_> = points.iter().map(|p| (glam::Vec3::new(p[0], 1.0, p[1]), glam::Vec3::NEG_Y)).collect();
        let hits = vplab::trace::probe(&gpu, &traced, &rays).unwrap();
        let (mut cut, mut opaque) = (0, 0);
        for (p, hit) in points.iter().zip(&hits) {
            let t = hit.expect("every ray meets the card or the floor").t;
            if over(*p, true) {
                cut += 1;
                let want = if masked { 1.0 } else { 1.0 - CARD_Y };
                assert!((t - want).abs() < 1e-5, "{mode}: the ray at {p:?} stops at t {t}, want {want}");
            } else if over(*p, false) {
                opaque += 1;
                assert!((t - (1.0 - CARD_Y)).abs() < 1e-5, "{mode}: the ray at {p:?} stops at t {t}");
            }
        }
        assert!(cut > 100 && opaque > 100, "{cut} rays over the cut, {opaque} over the opaque half");
    }
    assert_eq!(gpu.validation_errors(), 0);
}

/// The cutoff tests the texture's alpha at level 0, as the rays do: a card
/// whose texels are opaque at random, one in four, seen from afar (about
/// five texels to a pixel), still covers a share of its pixels. Filtered
/// through the mip chain, its alpha would average to about 0.25 and every
/// pixel would be cut: foliage thins out with distance and light leaks
/// through the shadow map and the RSM that see it from the light.
#[test]
fn the_cutoff_reads_level_zero_so_distance_keeps_the_coverage() {
    let dir = tempfile::tempdir().unwrap();
    let mut rng = vplab::sampling::SplitMix64(5);
    let img =
        image::RgbaImage::from_fn(256, 256, |_, _| image::Rgba([200, 200, 200, if rng.next_f64() < 0.25 { 255 } else { 0 }]));
    let path = write_scene_with(dir.path(), serde_json::json!({"alphaMode": "MASK", "alphaCutoff": 0.5}), &img);
    let o = common::render_top_down(&path, "64x64", 25).outputs;
    let (mut card, mut floor) = (0, 0);
    for i in 0..(o.width * o.height) as usize {
        let p = common::px3(&o.position, i);
        if common::px3(&o.normal, i) == [0.0; 3] || !over([p[0], p[2]], true) && !over([p[0], p[2]], false) {
            continue;
        }
        card += ((p[1] - CARD_Y).abs() < 1e-3) as usize;
        floor += (p[1].abs() < 1e-3) as usize;
    }
    let coverage = card as f64 / (card + floor) as f64;
    assert!(card + floor > 1000, "{card} + {floor} pixels over the card");
    assert!((0.1..0.4).contains(&coverage), "the card covers {coverage:.3} of its pixels ({card} of {})", card + floor);
}
