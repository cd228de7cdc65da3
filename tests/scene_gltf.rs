//! The glTF loader (src/scene/gltf/): the third-party scenes under
//! ../shared/scenes/, small hand-written files checked against hand-computed
//! values, and bad inputs that must give one clear error naming the file.
mod common;
use common::base64;
use glam::Vec3;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use vplab::scene::{gltf, Light, Scene};

// ---------------------------------------------------------------------------
// Helpers

/// Every invariant of `Scene`, checked independently of `Scene::validate`.
fn check_scene(scene: &Scene, what: &str) {
    scene.validate().unwrap_or_else(|e| panic!("{what}: {e}"));
    let n = scene.positions.len();
    assert_eq!(scene.normals.len(), n, "{what}");
    assert_eq!(scene.uvs.len(), n, "{what}");
    assert_eq!(scene.indices.len() % 3, 0, "{what}");
    for p in &scene.positions {
        assert!(p.iter().all(|v| v.is_finite()), "{what}: position {p:?}");
    }
    for t in &scene.uvs {
        assert!(t.iter().all(|v| v.is_finite()), "{what}: uv {t:?}");
    }
    for v in &scene.normals {
        let len = Vec3::from(*v).length();
        assert!((len - 1.0).abs() < 1e-3, "{what}: normal {v:?} has length {len}");
    }
    assert!(scene.indices.iter().all(|&i| (i as usize) < n), "{what}: index out of range");
    let mut next = 0u32;
    for d in &scene.draws {
        assert_eq!(d.first_index, next, "{what}: draws must be contiguous");
        assert!((d.material as usize) < scene.materials.len(), "{what}");
        assert!(d.index_count > 0 && d.index_count.is_multiple_of(3), "{what}");
        next += d.index_count;
    }
    assert_eq!(next as usize, scene.indices.len(), "{what}: draws must cover the indices");
    for m in &scene.materials {
        if let Some(t) = m.base_color_texture {
            assert!((t as usize) < scene.textures.len(), "{what}");
        }
    }
    for t in &scene.textures {
        assert_eq!(t.rgba8.len(), (t.width * t.height * 4) as usize, "{what}");
    }
    let b = scene.bounds;
    assert!(b.min.is_finite() && b.max.is_finite() && b.min.cmple(b.max).all(), "{what}: bounds {b:?}");
}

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

/// Binary data, buffer views and accessors of one hand-written glTF file.
#[derive(Default)]
struct Builder {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Builder {
    fn view(&mut self, bytes: &[u8]) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        self.views.push(json!({"buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len()}));
        self.bin.extend_from_slice(bytes);
        self.views.len() - 1
    }
    fn accessor(&mut self, a: Value) -> usize {
        self.accessors.push(a);
        self.accessors.len() - 1
    }
    fn floats<const N: usize>(&mut self, v: &[[f32; N]], ty: &str) -> usize {
        let bytes: Vec<u8> = v.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
        let view = self.view(&bytes);
        let mut a = json!({"bufferView": view, "componentType": 5126, "count": v.len(), "type": ty});
        if N == 3 && !v.is_empty() {
            let mut min = [f32::INFINITY; 3];
            let mut max = [f32::NEG_INFINITY; 3];
            for p in v {
                for c in 0..3 {
                    min[c] = min[c].min(p[c]);
                    max[c] = max[c].max(p[c]);
                }
            }
            if min.iter().chain(&max).all(|x| x.is_finite()) {
                a["min"] = json!(min);
                a["max"] = json!(max);
            }
        }
        self.accessor(a)
    }
    fn vec3(&mut self, v: &[[f32; 3]]) -> usize {
        self.floats(v, "VEC3")
    }
    fn vec2(&mut self, v: &[[f32; 2]]) -> usize {
        self.floats(v, "VEC2")
    }
    /// Indices with component type 5121 (u8), 5123 (u16) or 5125 (u32).
    fn indices(&mut self, idx: &[u32], component_type: u32) -> usize {
        let bytes: Vec<u8> = match component_type {
            5121 => idx.iter().map(|&i| i as u8).collect(),
            5123 => idx.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect(),
            _ => idx.iter().flat_map(|&i| i.to_le_bytes()).collect(),
        };
        let view = self.view(&bytes);
        self.accessor(json!({"bufferView": view, "componentType": component_type, "count": idx.len(), "type": "SCALAR"}))
    }
    /// The glTF document, with `extra` merged over the top-level fields.
    fn doc(&self, buffer_uri: Option<&str>, extra: Value) -> Value {
        let mut buffer = json!({"byteLength": self.bin.len()});
        if let Some(uri) = buffer_uri {
            buffer["uri"] = json!(uri);
        }
        let mut doc = json!({
            "asset": {"version": "2.0"},
            "buffers": [buffer],
            "bufferViews": self.views,
            "accessors": self.accessors,
        });
        for (k, v) in extra.as_object().unwrap() {
            doc[k] = v.clone();
        }
        doc
    }
    fn data_uri(&self) -> String {
        format!("data:application/octet-stream;base64,{}", base64(&self.bin))
    }
    /// Writes `name` (.gltf) with the buffer embedded as a data URI.
    fn write_gltf(&self, dir: &Path, name: &str, extra: Value) -> PathBuf {
        let path = dir.join(name);
        let doc = self.doc(Some(&self.data_uri()), extra);
        std::fs::write(&path, serde_json::to_vec_pretty(&doc).unwrap()).unwrap();
        path
    }
    /// Writes `name` (.glb) with the buffer in the BIN chunk.
    fn write_glb(&self, dir: &Path, name: &str, extra: Value) -> PathBuf {
        let path = dir.join(name);
        std::fs::write(&path, glb(&self.doc(None, extra), &self.bin)).unwrap();
        path
    }
}

fn glb(doc: &Value, bin: &[u8]) -> Vec<u8> {
    let mut json = serde_json::to_vec(doc).unwrap();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let mut bin = bin.to_vec();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::new();
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}

/// One mesh (named "tri") with one primitive, on one node.
fn one_mesh(primitive: Value) -> Value {
    json!({
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"name": "tri", "primitives": [primitive]}],
    })
}

const TRI: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

fn load_ok(path: &Path) -> Scene {
    let scene = gltf::load(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    check_scene(&scene, &path.display().to_string());
    scene
}

/// Loading `path` must fail with a message naming the file and containing
/// `keyword`, and not through a caught panic of the glTF crate.
fn must_fail(path: &Path, keyword: &str) -> String {
    let result = std::panic::catch_unwind(|| gltf::load(path));
    let err = match result {
        Ok(Ok(_)) => panic!("{} loaded, but should have failed with '{keyword}'", path.display()),
        Ok(Err(e)) => e,
        Err(_) => panic!("{} panicked", path.display()),
    };
    let msg = format!("{err}");
    assert!(msg.contains(&path.display().to_string()), "message does not name the file: {msg}");
    assert!(msg.contains(keyword), "message lacks '{keyword}': {msg}");
    assert!(!msg.contains("reader failed"), "the loader relied on catching a panic: {msg}");
    assert!(!msg.contains('\n'), "the message must be one line: {msg}");
    msg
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
    assert!(scene.camera.is_none(), "{rel}");
    scene
}

#[test]
fn bevy_cornell_box() {
    let s = load_shared("bevy_cornell_box/CornellBox.glb", 36);
    assert!(s.lights.is_empty());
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

    let c = s.camera.expect("the perspective camera");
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
    assert!(s.camera.is_none());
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

// ---------------------------------------------------------------------------
// Bad input

/// A valid one-triangle document, to break in one place.
fn good_triangle() -> (Builder, Value) {
    let mut b = Builder::default();
    let pos = b.vec3(&TRI);
    let idx = b.indices(&[0, 1, 2], 5123);
    let doc = one_mesh(json!({"attributes": {"POSITION": pos}, "indices": idx}));
    (b, doc)
}

fn write_json(dir: &Path, name: &str, doc: &Value) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_vec(doc).unwrap()).unwrap();
    path
}

#[test]
fn bad_files_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (b, good) = good_triangle();
    let good_path = b.write_gltf(d, "good.gltf", good.clone());
    load_ok(&good_path);
    let good_text = std::fs::read(&good_path).unwrap();
    let good_glb = glb(&b.doc(None, good.clone()), &b.bin);

    must_fail(&d.join("does-not-exist.gltf"), "not found");

    let p = d.join("empty.gltf");
    std::fs::write(&p, b"").unwrap();
    must_fail(&p, "empty");

    let p = d.join("truncated.gltf");
    std::fs::write(&p, &good_text[..good_text.len() / 2]).unwrap();
    must_fail(&p, "truncated");

    let p = d.join("garbage.gltf");
    std::fs::write(&p, b"this is not json").unwrap();
    must_fail(&p, "malformed glTF JSON");

    let p = write_json(d, "foo.gltf", &json!({"foo": 1}));
    must_fail(&p, "asset");

    let p = write_json(d, "v1.gltf", &json!({"asset": {"version": "1.0"}}));
    must_fail(&p, "version '1.0'");

    let p = d.join("cut.glb");
    std::fs::write(&p, &good_glb[..good_glb.len() / 2]).unwrap();
    must_fail(&p, "truncated");

    let p = d.join("header.glb");
    std::fs::write(&p, &good_glb[..7]).unwrap();
    must_fail(&p, "truncated");

    // The header's length is right but the BIN chunk claims more.
    let mut bad = good_glb.clone();
    let json_len = u32::from_le_bytes(bad[12..16].try_into().unwrap()) as usize;
    let bin_at = 20 + json_len;
    bad[bin_at..bin_at + 4].copy_from_slice(&1000u32.to_le_bytes());
    let p = d.join("chunk.glb");
    std::fs::write(&p, &bad).unwrap();
    must_fail(&p, "BIN chunk");

    let mut bad = good_glb.clone();
    bad[..4].copy_from_slice(b"gLTF");
    let p = d.join("magic.glb");
    std::fs::write(&p, &bad).unwrap();
    must_fail(&p, "magic");

    let mut bad = good_glb.clone();
    bad[4] = 1;
    let p = d.join("version.glb");
    std::fs::write(&p, &bad).unwrap();
    must_fail(&p, "version 1");

    let p = d.join("nobin.gltf");
    std::fs::write(&p, serde_json::to_vec(&b.doc(Some("missing.bin"), good.clone())).unwrap()).unwrap();
    let m = must_fail(&p, "not found");
    assert!(m.contains("missing.bin"), "{m}");

    let p = d.join("nobinchunk.glb");
    // A GLB whose JSON refers to the BIN chunk, but which has none.
    let mut only_json = Vec::new();
    let mut js = serde_json::to_vec(&b.doc(None, good.clone())).unwrap();
    while !js.len().is_multiple_of(4) {
        js.push(b' ');
    }
    only_json.extend_from_slice(b"glTF");
    only_json.extend_from_slice(&2u32.to_le_bytes());
    only_json.extend_from_slice(&((20 + js.len()) as u32).to_le_bytes());
    only_json.extend_from_slice(&(js.len() as u32).to_le_bytes());
    only_json.extend_from_slice(b"JSON");
    only_json.extend_from_slice(&js);
    std::fs::write(&p, &only_json).unwrap();
    must_fail(&p, "binary chunk");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["buffers"][0]["uri"] = json!("data:application/octet-stream;base64,@@@@");
    must_fail(&write_json(d, "base64.gltf", &doc), "base64");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["buffers"][0]["byteLength"] = json!(b.bin.len() + 100);
    must_fail(&write_json(d, "buflen.gltf", &doc), "byteLength");

    // Accessor 0 (POSITION) reads past the end of its view.
    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["accessors"][0]["count"] = json!(4);
    let m = must_fail(
        &write_json(d, "accessor.gltf", &doc),
        "accessor 0 (POSITION of mesh 'tri') reads past the end of buffer view 0",
    );
    assert!(m.contains("needs bytes 0..48"), "{m}");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["accessors"][0]["byteOffset"] = json!(4);
    must_fail(&write_json(d, "offset.gltf", &doc), "reads past the end of buffer view 0");

    // An accessor count near 2^63 must not overflow.
    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["accessors"][1]["count"] = json!(1u64 << 62);
    must_fail(&write_json(d, "hugecount.gltf", &doc), "reads past the end of buffer view 1");

    // Buffer view 1 (the indices) lies outside the buffer.
    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["bufferViews"][1]["byteOffset"] = json!(b.bin.len());
    must_fail(&write_json(d, "view.gltf", &doc), "buffer view 1 (bytes 42..48) is out of range of buffer 0, which has 42 bytes");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["bufferViews"][0]["byteStride"] = json!(8);
    must_fail(&write_json(d, "stride.gltf", &doc), "byteStride");

    // Index out of range of the vertices.
    let mut bb = Builder::default();
    let pos = bb.vec3(&TRI);
    let idx = bb.indices(&[0, 1, 57], 5123);
    let p = bb.write_gltf(d, "index.gltf", one_mesh(json!({"attributes": {"POSITION": pos}, "indices": idx})));
    must_fail(&p, "index 57 is out of range for 3 vertices in mesh 'tri'");

    for (mode, name) in [(0, "POINTS"), (1, "LINES"), (2, "LINE_LOOP"), (3, "LINE_STRIP")] {
        let mut doc = b.doc(Some(&b.data_uri()), good.clone());
        doc["meshes"][0]["primitives"][0]["mode"] = json!(mode);
        let m = must_fail(
            &write_json(d, &format!("mode{mode}.gltf"), &doc),
            &format!("unsupported primitive mode {name} in mesh 'tri'"),
        );
        assert!(m.contains("only triangles"), "{m}");
    }

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["meshes"][0]["primitives"][0]["mode"] = json!(9);
    must_fail(&write_json(d, "mode9.gltf", &doc), "invalid glTF: meshes[0].primitives[0].mode");

    // NaN (and infinity) in positions, normals and texture coordinates.
    // (NaN normals are repaired instead: see nan_normals_are_regenerated.)
    for (attr, value, name) in
        [("POSITION", f32::NAN, "nan_pos"), ("POSITION", f32::INFINITY, "inf_pos"), ("TEXCOORD_0", f32::NAN, "nan_uv")]
    {
        let mut bb = Builder::default();
        let mut pts = TRI;
        let nrm = [[0.0, 0.0, 1.0]; 3];
        let mut uv = [[0.0, 0.0]; 3];
        match attr {
            "POSITION" => pts[1][1] = value,
            _ => uv[0][1] = value,
        }
        let pos = bb.vec3(&pts);
        let nrm = bb.vec3(&nrm);
        let uv = bb.vec2(&uv);
        let doc = one_mesh(json!({"attributes": {"POSITION": pos, "NORMAL": nrm, "TEXCOORD_0": uv}}));
        let p = bb.write_gltf(d, &format!("{name}.gltf"), doc);
        let m = must_fail(&p, "non-finite");
        assert!(m.contains(attr), "{m}");
    }

    let mut bb = Builder::default();
    let nrm = bb.vec3(&[[0.0, 0.0, 1.0]; 3]);
    let p = bb.write_gltf(d, "nopos.gltf", one_mesh(json!({"attributes": {"NORMAL": nrm}})));
    must_fail(&p, "mesh 'tri' has no POSITION attribute");

    let mut bb = Builder::default();
    let pos = bb.vec3(&TRI);
    let idx = bb.indices(&[0, 1, 2, 0], 5121);
    let p = bb.write_gltf(d, "four.gltf", one_mesh(json!({"attributes": {"POSITION": pos}, "indices": idx})));
    must_fail(&p, "4 indices, which is not a multiple of 3");

    let mut bb = Builder::default();
    let pos = bb.vec3(&[[0.0; 3]; 4]);
    let p = bb.write_gltf(d, "fourverts.gltf", one_mesh(json!({"attributes": {"POSITION": pos}})));
    must_fail(&p, "not a multiple of 3");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["accessors"][1]["componentType"] = json!(5126);
    must_fail(&write_json(d, "floatidx.gltf", &doc), "indices must be unsigned integers");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["accessors"][0]["type"] = json!("VEC2");
    must_fail(&write_json(d, "vec2pos.gltf", &doc), "has type VEC2, expected VEC3");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(7);
    must_fail(&write_json(d, "posindex.gltf", &doc), "refers to accessor 7");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["meshes"][0]["primitives"][0]["indices"] = json!(9);
    must_fail(&write_json(d, "idxindex.gltf", &doc), "invalid glTF: meshes[0].primitives[0].indices");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
    doc["extensionsUsed"] = json!(["KHR_draco_mesh_compression"]);
    must_fail(&write_json(d, "draco.gltf", &doc), "KHR_draco_mesh_compression");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["scenes"][0]["nodes"] = json!([]);
    must_fail(&write_json(d, "nothing.gltf", &doc), "no triangles");

    let p = write_json(d, "minimal.gltf", &json!({"asset": {"version": "2.0"}}));
    must_fail(&p, "no triangles");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["nodes"] = json!([{"mesh": 0, "children": [1]}, {"children": [0]}]);
    must_fail(&write_json(d, "cycle.gltf", &doc), "reached twice");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["nodes"] = json!([{"scale": [1e30, 1e30, 1e30], "children": [1]}, {"scale": [1e30, 1e30, 1e30], "mesh": 0}]);
    must_fail(&write_json(d, "overflow.gltf", &doc), "non-finite transform");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["images"] = json!([{"uri": "missing.png"}]);
    doc["textures"] = json!([{"source": 0}]);
    doc["materials"] = json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]);
    doc["meshes"][0]["primitives"][0]["material"] = json!(0);
    let m = must_fail(&write_json(d, "noimage.gltf", &doc), "not found");
    assert!(m.contains("missing.png"), "{m}");

    let p = d.join("notpng.png");
    std::fs::write(&p, b"not an image").unwrap();
    doc["images"] = json!([{"uri": "notpng.png"}]);
    must_fail(&write_json(d, "badimage.gltf", &doc), "cannot be decoded");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["extensions"] = json!({"KHR_lights_punctual": {"lights": [{"type": "spot"}]}});
    doc["nodes"][0]["extensions"] = json!({"KHR_lights_punctual": {"light": 0}});
    must_fail(&write_json(d, "spot.gltf", &doc), "invalid glTF");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["extensions"] = json!({"KHR_lights_punctual": {"lights": [{"type": "spot", "spot": {"outerConeAngle": 2.0}}]}});
    doc["nodes"][0]["extensions"] = json!({"KHR_lights_punctual": {"light": 0}});
    must_fail(&write_json(d, "cone.gltf", &doc), "cone angles");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["buffers"][0]["uri"] = json!("http://example.invalid/x.bin");
    must_fail(&write_json(d, "http.gltf", &doc), "scheme");

    // A directory is not a file.
    must_fail(d, "cannot be read");
}

/// Every prefix and many single-byte corruptions of a valid .glb and .gltf
/// either load or fail with an error naming the file: never a panic.
#[test]
fn corrupted_files_never_panic() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (mut b, mut doc) = good_triangle();
    let nrm = b.vec3(&[[0.0, 0.0, 1.0]; 3]);
    doc["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = json!(nrm);
    let glb_bytes = glb(&b.doc(None, doc.clone()), &b.bin);
    let text = serde_json::to_vec(&b.doc(Some(&b.data_uri()), doc)).unwrap();
    for (name, bytes) in [("c.glb", &glb_bytes), ("c.gltf", &text)] {
        let path = d.join(name);
        let mut variants: Vec<Vec<u8>> = (0..bytes.len()).step_by(3).map(|n| bytes[..n].to_vec()).collect();
        for i in (0..bytes.len()).step_by(3) {
            for v in [0u8, b'9', b'"'] {
                let mut c = bytes.clone();
                c[i] = v;
                variants.push(c);
            }
        }
        for v in variants {
            std::fs::write(&path, &v).unwrap();
            let r = std::panic::catch_unwind(|| gltf::load(&path));
            match r {
                Ok(Ok(s)) => check_scene(&s, name),
                Ok(Err(e)) => {
                    let m = format!("{e}");
                    assert!(m.contains(&path.display().to_string()), "{m}");
                    assert!(!m.contains("reader failed"), "relied on catching a panic: {m}");
                }
                Err(_) => panic!("{name}: loading a corrupted file panicked: {:?}", String::from_utf8_lossy(&v)),
            }
        }
    }
}
