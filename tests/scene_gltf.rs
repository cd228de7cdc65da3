//! The glTF loader (src/scene/gltf/): the third-party scenes under
//! ../shared/scenes/, small hand-written files checked against hand-computed
//! values (bad inputs: scene_gltf_refusals.rs).
mod common;
use common::base64;
use common::gltf_files::*;
use glam::Vec3;
use serde_json::json;
use std::path::{Path, PathBuf};
use vplab::scene::{Light, Scene};

// ---------------------------------------------------------------------------
// Helpers

fn shared_scene(rel: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenes")).join(rel)
}

fn close3(a: [f32; 3], b: [f32; 3], eps: f32) -> bool {
    (Vec3::from(a) - Vec3::from(b)).abs().max_element() < eps
}

fn assert_close3(a: impl Into<Vec3>, b: impl Into<Vec3>, eps: f32, what: &str) {
    let (a, b) = (a.into(), b.into());
    assert!((a - b).abs().max_element() < eps, "{what}: {a} != {b}");
}

/// Geometric (winding) normal of triangle `t`.
fn face_normal(scene: &Scene, t: usize) -> Vec3 {
    let p = |k: usize| Vec3::from(scene.positions[scene.indices[3 * t + k] as usize]);
    (p(1) - p(0)).cross(p(2) - p(0)).normalize()
}

// ---------------------------------------------------------------------------
// The third-party scenes

fn load_shared(rel: &str, triangles: usize) -> Scene {
    let path = shared_scene(rel);
    let start = std::time::Instant::now();
    let scene = load_ok(&path);
    eprintln!(
        "{rel}: {} triangles, {} vertices, {} draws, {} materials, {} textures, {} lights, loaded in {:?}",
        scene.triangle_count(),
        scene.positions.len(),
        scene.draws.len(),
        scene.materials.len(),
        scene.textures.len(),
        scene.lights.len(),
        start.elapsed()
    );
    assert_eq!(scene.triangle_count(), triangles, "{rel}");
    assert_eq!(scene.name, path.file_stem().unwrap().to_str().unwrap());
    assert!(scene.bounds.diagonal() > 0.0);
    // The README: none of them has a camera.
    assert!(scene.camera().is_none(), "{rel}");
    scene
}

#[test]
fn bevy_cornell_box() {
    let s = load_shared("bevy_cornell_box/CornellBox.glb", 36);
    assert!(s.lights.is_empty());
    // Its light is an emissive quad: emissiveFactor (1, 1, 1) × strength
    // 100, one emitter of two triangles, 130 × 105 units double-sided;
    // COLOR_0 (white, on the emitter) is read.
    let emitters = vplab::scene::emitters::emitters(&s);
    assert_eq!(emitters.len(), 1, "{emitters:?}");
    let e = &emitters[0];
    assert_eq!((e.name.as_str(), e.triangles.len()), ("Emitter_Light_temp", 2));
    assert_eq!(s.materials[e.material as usize].emissive, [100.0; 3]);
    eprintln!("emitter: area {} m², double-sided {}, flux {:?} W", e.area(), e.double_sided(), e.flux());
    let sides = if e.double_sided() { 2.0 } else { 1.0 };
    assert!((e.flux()[0] - sides * std::f64::consts::PI * e.area() * 100.0).abs() < 1e-6 * e.flux()[0]);
    assert!(!s.notes.iter().any(|n| n.contains("emissi")), "{:?}", s.notes);
    // `vplab info` lists it beside the (no) punctual lights.
    let info = vplab::scene::info::describe("CornellBox.glb", &s);
    assert!(
        info.contains("emitters (1):") && info.contains("'Emitter_Light_temp': 2 triangles, 1.3650e4 m², both sides"),
        "{info}"
    );
    assert!(info.contains("none: the emitters light the scene"), "{info}");
    assert_eq!(s.colors.len(), s.positions.len());
}

#[test]
fn bevy_color_floor() {
    let s = load_shared("bevy_color_floor/IrradianceVolumeExample.glb", 32);
    // Four saturated floor tiles: four materials in use.
    assert_eq!(s.materials.len(), 4);
}

#[test]
fn bevy_fog_room_has_its_sun() {
    let s = load_shared("bevy_fog_room/VolumetricFogExample.glb", 360);
    assert_eq!(s.lights.len(), 1);
    let Light::Directional { direction, irradiance } = s.lights[0] else {
        panic!("expected the directional 'Sun', got {:?}", s.lights[0]);
    };
    assert!((direction.length() - 1.0).abs() < 1e-5);
    // The sun shines down into the open-topped room.
    assert!(direction.y < 0.0, "{direction}");
    // intensity 68300 × colour (1, 0.9895, 0.8705).
    assert_close3(irradiance, Vec3::new(68300.0, 68300.0 * 0.9895, 68300.0 * 0.870_525_5), 0.5, "sun irradiance");
    // Its only image is a normal map: not a base colour texture, not kept.
    assert!(s.textures.is_empty());
    assert_eq!(s.materials.len(), 1);
    assert_eq!(s.materials[0].base_color_texture, None);
    assert_eq!(s.materials[0].base_color_factor, [0.8, 0.8, 0.8, 1.0]);
}

#[test]
fn godot_living_room() {
    load_shared("godot_living_room/living_room.glb", 5088);
}

#[test]
fn godot_occlusion_room() {
    let s = load_shared("godot_occlusion_room/room.glb", 63_720);
    assert_eq!(s.materials.len(), 2);
}

#[test]
fn godot_zdm2() {
    let s = load_shared("godot_zdm2/zdm2.glb", 58_772);
    // No materials in the file: everything uses the default white one.
    assert_eq!(s.materials.len(), 1);
    assert_eq!(s.materials[0].base_color_factor, [1.0; 4]);
    assert_eq!(s.draws.len(), 1);
}

#[test]
fn vk_sample_building_instanced() {
    // 11,132 distinct triangles in its 12 meshes; 72 nodes instance them
    // into 23,388 triangles, the count of the README. Its mesh 'Circle.003'
    // has 112 NaN normals, which the loader replaces by generated ones
    // (check_scene verifies every normal is finite and unit length).
    let s = load_shared("vk_sample_building/subpass_scene_opaque.gltf", 23_388);
    // Its five materials, plus the default one for the primitives that have none.
    assert_eq!(s.materials.len(), 6);
    assert!(s.materials.iter().any(|m| m.name == "default"));
}

// ---------------------------------------------------------------------------
// Hand-written files

#[test]
fn generated_normals_equal_the_face_normal() {
    let dir = tempfile::tempdir().unwrap();
    // A tilted quad in the plane y = z: face normal (0,-1,1)/√2 (counter-clockwise).
    let mut b = Builder::default();
    let pos = b.vec3(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 1.0], [0.0, 1.0, 1.0]]);
    let idx = b.indices(&[0, 1, 2, 0, 2, 3], 5123);
    let path = b.write_gltf(dir.path(), "quad.gltf", one_mesh(json!({"attributes": {"POSITION": pos}, "indices": idx})));
    let s = load_ok(&path);
    assert_eq!(s.triangle_count(), 2);
    let expected = [0.0, -1.0 / 2f32.sqrt(), 1.0 / 2f32.sqrt()];
    for n in &s.normals {
        assert!(close3(*n, expected, 1e-6), "{n:?}");
    }
    // Absent TEXCOORD_0: zeros. No material: the default white one.
    assert!(s.uvs.iter().all(|t| *t == [0.0, 0.0]));
    assert_eq!(s.materials.len(), 1);
    assert_eq!(s.materials[0].base_color_factor, [1.0, 1.0, 1.0, 1.0]);
    assert_eq!(s.materials[0].base_color_texture, None);

    // A single triangle, and a degenerate one sharing no vertex: +Z, then +Y.
    let mut b = Builder::default();
    let pos = b.vec3(&[[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 3.0, 0.0], [5.0, 5.0, 5.0], [6.0, 6.0, 6.0], [7.0, 7.0, 7.0]]);
    let path = b.write_gltf(dir.path(), "tri.gltf", one_mesh(json!({"attributes": {"POSITION": pos}})));
    let s = load_ok(&path);
    for n in &s.normals[..3] {
        assert_eq!(*n, [0.0, 0.0, 1.0]);
    }
    for n in &s.normals[3..] {
        assert_eq!(*n, [0.0, 1.0, 0.0]);
    }
}

#[test]
fn smooth_normals_are_area_weighted() {
    // Two triangles sharing the edge 0-1: one in the plane z = 0 (area 2,
    // normal +Z), one in the plane x = 0 (area 1, normal +X). The shared
    // vertices get (2·Z + 1·X) normalised; the others their face's normal.
    let dir = tempfile::tempdir().unwrap();
    let mut b = Builder::default();
    let pos = b.vec3(&[[0.0, 0.0, 0.0], [0.0, 2.0, 0.0], [-2.0, 0.0, 0.0], [0.0, 0.0, 1.0]]);
    let idx = b.indices(&[0, 1, 2, 0, 1, 3], 5121);
    let path = b.write_gltf(dir.path(), "hinge.gltf", one_mesh(json!({"attributes": {"POSITION": pos}, "indices": idx})));
    let s = load_ok(&path);
    assert_eq!(face_normal(&s, 0), Vec3::Z);
    assert_eq!(face_normal(&s, 1), Vec3::X);
    let shared = Vec3::new(1.0, 0.0, 2.0).normalize().to_array();
    assert!(close3(s.normals[0], shared, 1e-6));
    assert!(close3(s.normals[1], shared, 1e-6));
    assert!(close3(s.normals[2], [0.0, 0.0, 1.0], 1e-6));
    assert!(close3(s.normals[3], [1.0, 0.0, 0.0], 1e-6));
}

#[test]
fn node_hierarchy_world_positions() {
    // Parent: translation (1,2,3), rotation 90° about +Z, scale 2.
    // Child: translation (1,0,0), holding the mesh.
    // By hand, p → child T → ×2 → rotate (x,y) → (−y,x) → + (1,2,3):
    //   (0,0,0) → (1,0,0) → (2,0,0) → (0,2,0) → (1,4,3)
    //   (1,0,0) → (2,0,0) → (4,0,0) → (0,4,0) → (1,6,3)
    //   (0,1,0) → (1,1,0) → (2,2,0) → (−2,2,0) → (−1,4,3)
    let dir = tempfile::tempdir().unwrap();
    let mut b = Builder::default();
    let pos = b.vec3(&TRI);
    let nrm = b.vec3(&[[0.0, 0.0, 1.0]; 3]);
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let doc = json!({
        "scenes": [{"nodes": [0]}],
        "nodes": [
            {"name": "parent", "translation": [1, 2, 3], "rotation": [0, 0, h, h], "scale": [2, 2, 2], "children": [1]},
            {"name": "child", "translation": [1, 0, 0], "mesh": 0},
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": pos, "NORMAL": nrm}}]}],
    });
    let s = load_ok(&b.write_gltf(dir.path(), "hierarchy.gltf", doc));
    let expected = [[1.0, 4.0, 3.0], [1.0, 6.0, 3.0], [-1.0, 4.0, 3.0]];
    for (p, e) in s.positions.iter().zip(expected) {
        assert!(close3(*p, e, 1e-5), "{p:?} != {e:?}");
    }
    // A rotation about Z and a uniform scale keep the normal +Z.
    for n in &s.normals {
        assert!(close3(*n, [0.0, 0.0, 1.0], 1e-5), "{n:?}");
    }
    assert!(close3(s.bounds.min.to_array(), [-1.0, 4.0, 3.0], 1e-5));
    assert!(close3(s.bounds.max.to_array(), [1.0, 6.0, 3.0], 1e-5));
}

#[test]
fn matrix_transform_and_nonuniform_scale_normals() {
    // A triangle in the plane x + y = 1 (normal (1,1,0)/√2) under a node
    // matrix scaling x by 2 and translating by (0,0,5): the plane becomes
    // x/2 + y = 1, whose normal is (1/2, 1, 0) normalised = (1,2,0)/√5.
    let dir = tempfile::tempdir().unwrap();
    let mut b = Builder::default();
    let pos = b.vec3(&[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 1.0]]);
    let r = std::f32::consts::FRAC_1_SQRT_2;
    let nrm = b.vec3(&[[r, r, 0.0]; 3]);
    let doc = json!({
        "scenes": [{"nodes": [0]}],
        "nodes": [{"matrix": [2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 5, 1], "mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": pos, "NORMAL": nrm}}]}],
    });
    let s = load_ok(&b.write_gltf(dir.path(), "matrix.gltf", doc));
    assert!(close3(s.positions[0], [2.0, 0.0, 5.0], 1e-6));
    assert!(close3(s.positions[1], [0.0, 1.0, 5.0], 1e-6));
    assert!(close3(s.positions[2], [0.0, 1.0, 6.0], 1e-6));
    let expected = [1.0 / 5f32.sqrt(), 2.0 / 5f32.sqrt(), 0.0];
    for n in &s.normals {
        assert!(close3(*n, expected, 1e-5), "{n:?}");
    }
    // The transformed normal agrees with the triangle's winding.
    assert!(face_normal(&s, 0).dot(Vec3::from(expected)) > 0.999);
}

#[test]
fn negative_scale_keeps_orientation() {
    // The triangle TRI with normal +Z, counter-clockwise seen from +Z, under
    // scale (−1,1,1): mirrored to (0,0,0), (−1,0,0), (0,1,0). The normal's
    // inverse transpose keeps +Z, and the winding must be flipped so that the
    // triangle still faces +Z. Without file normals the generated normal
    // must be +Z as well.
    let dir = tempfile::tempdir().unwrap();
    for with_normals in [true, false] {
        let mut b = Builder::default();
        let pos = b.vec3(&TRI);
        let mut attributes = json!({"POSITION": pos});
        if with_normals {
            attributes["NORMAL"] = json!(b.vec3(&[[0.0, 0.0, 1.0]; 3]));
        }
        let doc = json!({
            "scenes": [{"nodes": [0]}],
            "nodes": [{"scale": [-1, 1, 1], "mesh": 0}],
            "meshes": [{"primitives": [{"attributes": attributes}]}],
        });
        let s = load_ok(&b.write_gltf(dir.path(), "mirror.gltf", doc));
        let mut xs: Vec<f32> = s.positions.iter().map(|p| p[0]).collect();
        xs.sort_by(f32::total_cmp);
        assert_eq!(xs, [-1.0, 0.0, 0.0]);
        assert!(close3(face_normal(&s, 0).to_array(), [0.0, 0.0, 1.0], 1e-6), "winding not flipped");
        for n in &s.normals {
            assert!(close3(*n, [0.0, 0.0, 1.0], 1e-6), "{n:?} (file normals: {with_normals})");
        }
    }
}

#[test]
fn instanced_mesh_is_duplicated() {
    let dir = tempfile::tempdir().unwrap();
    let mut b = Builder::default();
    let pos = b.vec3(&TRI);
    let doc = json!({
        "scenes": [{"nodes": [0, 1, 2]}],
        "nodes": [{"mesh": 0}, {"mesh": 0, "translation": [10, 0, 0]}, {"mesh": 0, "translation": [0, 0, -10]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": pos}}]}],
    });
    let s = load_ok(&b.write_gltf(dir.path(), "instances.gltf", doc));
    assert_eq!(s.triangle_count(), 3);
    assert_eq!(s.positions.len(), 9);
    assert!(close3(s.positions[3], [10.0, 0.0, 0.0], 1e-6));
    assert!(close3(s.positions[6], [0.0, 0.0, -10.0], 1e-6));
}

#[test]
fn non_indexed_triangles() {
    let dir = tempfile::tempdir().unwrap();
    let mut b = Builder::default();
    let pts = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 2.0], [1.0, 0.0, 2.0], [0.0, 1.0, 2.0]];
    let pos = b.vec3(&pts);
    let uv = b.vec2(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.5, 0.5], [0.25, 0.75], [1.0, 1.0]]);
    let path = b.write_gltf(dir.path(), "soup.gltf", one_mesh(json!({"attributes": {"POSITION": pos, "TEXCOORD_0": uv}})));
    let s = load_ok(&path);
    assert_eq!(s.triangle_count(), 2);
    assert_eq!(s.positions, pts);
    assert_eq!(s.indices, [0, 1, 2, 3, 4, 5]);
    assert_eq!(s.uvs[4], [0.25, 0.75]);
}

#[test]
fn u8_u16_u32_indices_agree() {
    let dir = tempfile::tempdir().unwrap();
    let pts = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
    let idx = [0, 1, 2, 0, 2, 3];
    let mut scenes = Vec::new();
    for ct in [5121, 5123, 5125] {
        let mut b = Builder::default();
        let pos = b.vec3(&pts);
        let i = b.indices(&idx, ct);
        let path =
            b.write_gltf(dir.path(), &format!("idx{ct}.gltf"), one_mesh(json!({"attributes": {"POSITION": pos}, "indices": i})));
        scenes.push(load_ok(&path));
    }
    for s in &scenes {
        assert_eq!(s.indices, idx);
        assert_eq!(s.positions, pts);
        assert_eq!(s.triangle_count(), 2);
    }
}

#[test]
fn strips_and_fans_become_lists() {
    let dir = tempfile::tempdir().unwrap();
    let strip = [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [2.0, 0.0, 0.0]];
    let fan = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 1.0, 0.0]];
    // Strip 0,1,2,3,4 (clockwise seen from +Z; every triangle must face the
    // same way): the glTF rule, triangle i = (i, i+1, i+2) for even i and
    // (i, i+2, i+1) for odd i. Fan around vertex 0: (i+1, i+2, 0).
    for (mode, expected) in [(5, vec![0, 1, 2, 1, 3, 2, 2, 3, 4]), (6, vec![1, 2, 0, 2, 3, 0, 3, 4, 0])] {
        let mut b = Builder::default();
        let pos = b.vec3(if mode == 5 { &strip } else { &fan });
        let path = b.write_gltf(
            dir.path(),
            &format!("mode{mode}.gltf"),
            one_mesh(json!({"attributes": {"POSITION": pos}, "mode": mode})),
        );
        let s = load_ok(&path);
        assert_eq!(s.indices, expected, "mode {mode}");
        let first = face_normal(&s, 0);
        for t in 0..s.triangle_count() {
            let n = face_normal(&s, t);
            assert!(n.dot(first) > 0.999, "mode {mode}: triangle {t} is flipped");
        }
    }
}

#[test]
fn materials_group_draws() {
    let dir = tempfile::tempdir().unwrap();
    let mut b = Builder::default();
    let pos = b.vec3(&TRI);
    let doc = json!({
        "scenes": [{"nodes": [0, 1]}],
        "nodes": [{"mesh": 0}, {"mesh": 1}],
        "materials": [
            {"name": "red", "pbrMetallicRoughness": {"baseColorFactor": [1, 0, 0, 1]}},
            {"name": "unused"},
            {"name": "blue", "pbrMetallicRoughness": {"baseColorFactor": [0, 0, 1, 0.5]}},
        ],
        "meshes": [
            {"primitives": [
                {"attributes": {"POSITION": pos}, "material": 0},
                {"attributes": {"POSITION": pos}, "material": 2},
                {"attributes": {"POSITION": pos}},
            ]},
            {"primitives": [{"attributes": {"POSITION": pos}, "material": 0}]},
        ],
    });
    let s = load_ok(&b.write_gltf(dir.path(), "materials.gltf", doc));
    assert_eq!(s.triangle_count(), 4);
    assert_eq!(s.draws.len(), 3);
    let by_name = |n: &str| s.draws.iter().find(|d| s.materials[d.material as usize].name == n).unwrap();
    assert_eq!(by_name("red").index_count, 6);
    assert_eq!(by_name("blue").index_count, 3);
    assert_eq!(by_name("default").index_count, 3);
    assert_eq!(s.materials[by_name("blue").material as usize].base_color_factor, [0.0, 0.0, 1.0, 0.5]);
    assert!(s.materials.iter().all(|m| m.name != "unused"));
}

#[test]
fn glb_with_textures_and_sparse_positions() {
    let dir = tempfile::tempdir().unwrap();
    let mut b = Builder::default();
    // Positions: TRI with vertex 2 replaced by (0,0,1)... through a sparse
    // accessor on top of the dense one.
    let dense = b.vec3(&TRI);
    let sparse_idx = b.view(&[2u8]);
    let sparse_val = b.view(&[0f32, 5.0, 0.0].iter().flat_map(|f| f.to_le_bytes()).collect::<Vec<_>>());
    let mut pos = b.accessors[dense].clone();
    pos["sparse"] =
        json!({"count": 1, "indices": {"bufferView": sparse_idx, "componentType": 5121}, "values": {"bufferView": sparse_val}});
    pos["max"] = json!([1, 5, 0]);
    let pos = b.accessor(pos);
    let uv = b.vec2(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]);
    // A 2x1 RGB PNG and a 1x1 16-bit grey PNG.
    let rgb = image::RgbImage::from_raw(2, 1, vec![255, 0, 0, 0, 128, 255]).unwrap();
    let grey = image::ImageBuffer::<image::Luma<u16>, _>::from_raw(1, 1, vec![0x8040u16]).unwrap();
    let mut png = std::io::Cursor::new(Vec::new());
    rgb.write_to(&mut png, image::ImageFormat::Png).unwrap();
    let png_view = b.view(png.get_ref());
    let mut png16 = std::io::Cursor::new(Vec::new());
    grey.write_to(&mut png16, image::ImageFormat::Png).unwrap();
    let png16_uri = format!("data:image/png;base64,{}", base64(png16.get_ref()));
    let doc = json!({
        "scenes": [{"nodes": [0, 1]}],
        "nodes": [{"mesh": 0}, {"mesh": 1}],
        "images": [{"bufferView": png_view, "mimeType": "image/png", "name": "rgb"}, {"uri": png16_uri}, {"uri": "never-loaded.png"}],
        "textures": [{"source": 2}, {"source": 0}, {"source": 1}],
        "materials": [
            {"pbrMetallicRoughness": {"baseColorTexture": {"index": 1}}},
            {"pbrMetallicRoughness": {"baseColorTexture": {"index": 2}, "baseColorFactor": [0.5, 0.5, 0.5, 1]}},
            {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}},
        ],
        "meshes": [
            {"primitives": [{"attributes": {"POSITION": pos, "TEXCOORD_0": uv}, "material": 0}]},
            {"primitives": [{"attributes": {"POSITION": pos, "TEXCOORD_0": uv}, "material": 1}]},
        ],
    });
    let s = load_ok(&b.write_glb(dir.path(), "textured.glb", doc));
    assert_eq!(s.name, "textured");
    assert_eq!(s.positions[2], [0.0, 5.0, 0.0]);
    assert_eq!(s.positions[1], [1.0, 0.0, 0.0]);
    // Only the two referenced images are decoded, in order of first use.
    assert_eq!(s.textures.len(), 2);
    assert_eq!(s.materials.len(), 2);
    let t0 = &s.textures[s.materials[0].base_color_texture.unwrap() as usize];
    assert_eq!((t0.width, t0.height), (2, 1));
    assert_eq!(t0.rgba8, [255, 0, 0, 255, 0, 128, 255, 255]);
    assert_eq!(t0.name, "rgb");
    let t1 = &s.textures[s.materials[1].base_color_texture.unwrap() as usize];
    assert_eq!((t1.width, t1.height), (1, 1));
    // 16-bit grey 0x8040 → high byte 0x80 (±1 for rounding), replicated, opaque.
    for c in &t1.rgba8[..3] {
        assert!((*c as i32 - 0x80).abs() <= 1, "{:?}", t1.rgba8);
    }
    assert_eq!(t1.rgba8[3], 255);
    assert_eq!(s.materials[1].base_color_factor, [0.5, 0.5, 0.5, 1.0]);
    assert_eq!(s.uvs[1], [1.0, 0.0]);
}

#[test]
fn external_bin_and_default_root_nodes() {
    // A .gltf with an external .bin (name needing percent-decoding) and no
    // "scenes": every root node is drawn.
    let dir = tempfile::tempdir().unwrap();
    let mut b = Builder::default();
    let pos = b.vec3(&TRI);
    std::fs::write(dir.path().join("my data.bin"), &b.bin).unwrap();
    let doc = b.doc(
        Some("my%20data.bin"),
        json!({
            "nodes": [{"mesh": 0, "children": [1]}, {"mesh": 0, "translation": [0, 0, 1]}, {"mesh": 0, "translation": [0, 0, 2]}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": pos}}]}],
        }),
    );
    let path = dir.path().join("external.gltf");
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    let s = load_ok(&path);
    assert_eq!(s.triangle_count(), 3);
}

#[test]
fn lights_and_camera() {
    let dir = tempfile::tempdir().unwrap();
    let mut b = Builder::default();
    let pos = b.vec3(&TRI);
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let doc = json!({
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [
            {"type": "spot", "color": [1, 0.5, 0.25], "intensity": 10, "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.5}, "range": 3},
            {"type": "directional", "intensity": 2},
            {"type": "point", "color": [0, 1, 0]},
            {"type": "spot", "spot": {}},
        ]}},
        "cameras": [
            {"type": "orthographic", "orthographic": {"xmag": 1, "ymag": 1, "znear": 0.1, "zfar": 10}},
            {"type": "perspective", "name": "main", "perspective": {"yfov": 0.8, "znear": 0.1}},
        ],
        "scenes": [{"nodes": [0, 1, 2, 3, 4, 5, 6]}],
        "nodes": [
            {"mesh": 0},
            // Rotated 90° about +X: local −Z → (0,1,0). Translated to (0,5,0).
            {"translation": [0, 5, 0], "rotation": [h, 0, 0, h], "extensions": {"KHR_lights_punctual": {"light": 0}}},
            // Default orientation: −Z.
            {"extensions": {"KHR_lights_punctual": {"light": 1}}},
            // A point light under a translated parent: at (1,2,3) + (0,0,−1).
            {"translation": [1, 2, 3], "children": [7]},
            // The orthographic camera comes first and is skipped.
            {"camera": 0},
            // Rotated 90° about +Y: local −Z → (−1,0,0), +Y stays +Y.
            {"translation": [0, 1, 10], "rotation": [0, h, 0, h], "camera": 1},
            {"extensions": {"KHR_lights_punctual": {"light": 3}}},
            {"translation": [0, 0, -1], "extensions": {"KHR_lights_punctual": {"light": 2}}},
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": pos}}]}],
    });
    let s = load_ok(&b.write_gltf(dir.path(), "lights.gltf", doc));
    assert_eq!(s.lights.len(), 4);
    // Traversal order: node 1 (spot), 2 (directional), 7 (point, child of 3), 6 (spot).
    let Light::Spot { position, direction, intensity, inner_cone, outer_cone } = s.lights[0] else { panic!("{:?}", s.lights[0]) };
    assert_close3(position, Vec3::new(0.0, 5.0, 0.0), 1e-5, "spot position");
    assert_close3(direction, Vec3::new(0.0, 1.0, 0.0), 1e-5, "spot direction");
    assert_close3(intensity, Vec3::new(10.0, 5.0, 2.5), 1e-5, "spot intensity");
    assert_eq!((inner_cone, outer_cone), (0.2, 0.5));
    let Light::Directional { direction, irradiance } = s.lights[1] else { panic!("{:?}", s.lights[1]) };
    assert_close3(direction, Vec3::NEG_Z, 1e-6, "directional");
    assert_close3(irradiance, Vec3::splat(2.0), 1e-6, "irradiance");
    let Light::Point { position, intensity } = s.lights[2] else { panic!("{:?}", s.lights[2]) };
    assert_close3(position, Vec3::new(1.0, 2.0, 2.0), 1e-6, "point position");
    assert_close3(intensity, Vec3::new(0.0, 1.0, 0.0), 1e-6, "point intensity");
    let Light::Spot { inner_cone, outer_cone, .. } = s.lights[3] else { panic!("{:?}", s.lights[3]) };
    assert_eq!((inner_cone, outer_cone), (0.0, std::f32::consts::FRAC_PI_4));

    let c = s.camera().expect("the perspective camera");
    assert_close3(c.eye, Vec3::new(0.0, 1.0, 10.0), 1e-5, "eye");
    assert_close3(c.target, Vec3::new(-1.0, 1.0, 10.0), 1e-5, "target");
    assert_close3(c.up, Vec3::Y, 1e-5, "up");
    assert_eq!(c.yfov, 0.8);
}

#[test]
fn orthographic_camera_alone_is_ignored() {
    let dir = tempfile::tempdir().unwrap();
    let mut b = Builder::default();
    let pos = b.vec3(&TRI);
    let doc = json!({
        "cameras": [{"type": "orthographic", "orthographic": {"xmag": 1, "ymag": 1, "znear": 0.1, "zfar": 10}}],
        "scenes": [{"nodes": [0, 1]}],
        "nodes": [{"mesh": 0}, {"camera": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": pos}}]}],
    });
    let s = load_ok(&b.write_gltf(dir.path(), "ortho.gltf", doc));
    assert!(s.camera().is_none());
}

#[test]
fn default_scene_is_used() {
    let dir = tempfile::tempdir().unwrap();
    let mut b = Builder::default();
    let pos = b.vec3(&TRI);
    let doc = json!({
        "scene": 1,
        "scenes": [{"nodes": [0]}, {"nodes": [1, 2]}],
        "nodes": [{"mesh": 0}, {"mesh": 0, "translation": [0, 0, 1]}, {"mesh": 0, "translation": [0, 0, 2]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": pos}}]}],
    });
    let s = load_ok(&b.write_gltf(dir.path(), "scenes.gltf", doc));
    assert_eq!(s.triangle_count(), 2);
    assert!(s.positions.iter().all(|p| p[2] >= 1.0));
}

#[test]
fn nan_normals_are_regenerated() {
    // Real exporters write NaN normals for degenerate triangles (the
    // vk_sample_building scene has 112): they are replaced by generated
    // normals rather than rejected. A NaN position is an error (below).
    let dir = tempfile::tempdir().unwrap();
    let mut b = Builder::default();
    let pos = b.vec3(&TRI);
    let nrm = b.vec3(&[[0.0, 1.0, 0.0], [f32::NAN, 0.0, 0.0], [0.0, 0.0, 0.0]]);
    let path = b.write_gltf(dir.path(), "nan_normal.gltf", one_mesh(json!({"attributes": {"POSITION": pos, "NORMAL": nrm}})));
    let s = load_ok(&path);
    assert_eq!(s.normals, [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0]]);
}

/// KHR_node_visibility: `visible: false` hides a node's mesh and light and
/// those of every node below it, even one marked visible; cameras stay. A
/// non-boolean is refused, and a scene whose every mesh is hidden says so.
#[test]
fn hidden_nodes_are_not_rendered() {
    let dir = tempfile::tempdir().unwrap();
    let mut b = Builder::default();
    let pos = b.vec3(&TRI);
    let hide = |visible: serde_json::Value| json!({"KHR_node_visibility": {"visible": visible}});
    let doc = |root_visible: serde_json::Value| {
        json!({
            "extensionsUsed": ["KHR_lights_punctual", "KHR_node_visibility"],
            "extensionsRequired": ["KHR_node_visibility"],
            "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point"}, {"type": "directional"}]}},
            "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}],
            "scenes": [{"nodes": [0, 1]}],
            "nodes": [
                {"mesh": 0, "translation": [5, 0, 0]},
                {"extensions": hide(root_visible), "children": [2, 3, 4]},
                {"mesh": 0, "extensions": hide(json!(true))},
                {"extensions": {"KHR_lights_punctual": {"light": 0}}},
                {"camera": 0, "translation": [0, 0, 4]},
            ],
            "meshes": [{"primitives": [{"attributes": {"POSITION": pos}}]}],
        })
    };
    let s = load_ok(&b.write_gltf(dir.path(), "hidden.gltf", doc(json!(false))));
    assert_eq!(s.triangle_count(), 1, "the visible mesh alone");
    assert!(s.positions.iter().all(|p| p[0] >= 5.0), "{:?}", s.positions);
    assert!(s.lights.is_empty(), "the hidden node's light is not rendered: {:?}", s.lights);
    assert_eq!(s.cameras.len(), 1, "cameras are not hidden");
    assert!(
        s.notes.iter().any(|n| n.contains("2 nodes with a mesh or a light are hidden by KHR_node_visibility")),
        "{:?}",
        s.notes
    );
    let shown = load_ok(&b.write_gltf(dir.path(), "shown.gltf", doc(json!(true))));
    assert_eq!((shown.triangle_count(), shown.lights.len()), (2, 1));

    must_fail(
        &b.write_gltf(dir.path(), "number.gltf", doc(json!(0))),
        "node 1's KHR_node_visibility.visible is 0, not a boolean",
    );
    let mut all_hidden = doc(json!(false));
    all_hidden["scenes"] = json!([{"nodes": [1]}]);
    must_fail(
        &b.write_gltf(dir.path(), "all.gltf", all_hidden),
        "the scene contains no triangles (the file has 1 mesh and 5 nodes; 2 nodes are hidden by KHR_node_visibility)",
    );
}
