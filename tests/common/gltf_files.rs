//! Hand-written glTF files for the loader's tests: a builder of binary
//! data, views and accessors, GLB packing, and the checks every loaded
//! scene must pass.
use super::base64;
use glam::Vec3;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use vplab::scene::{gltf, Scene};

/// Every invariant of `Scene`, checked independently of `Scene::validate`.
pub fn check_scene(scene: &Scene, what: &str) {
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

/// Binary data, buffer views and accessors of one hand-written glTF file.
#[derive(Default)]
pub struct Builder {
    pub bin: Vec<u8>,
    pub views: Vec<Value>,
    pub accessors: Vec<Value>,
}

impl Builder {
    pub fn view(&mut self, bytes: &[u8]) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        self.views.push(json!({"buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len()}));
        self.bin.extend_from_slice(bytes);
        self.views.len() - 1
    }
    pub fn accessor(&mut self, a: Value) -> usize {
        self.accessors.push(a);
        self.accessors.len() - 1
    }
    pub fn floats<const N: usize>(&mut self, v: &[[f32; N]], ty: &str) -> usize {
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
    pub fn vec3(&mut self, v: &[[f32; 3]]) -> usize {
        self.floats(v, "VEC3")
    }
    pub fn vec2(&mut self, v: &[[f32; 2]]) -> usize {
        self.floats(v, "VEC2")
    }
    /// Indices with component type 5121 (u8), 5123 (u16) or 5125 (u32).
    pub fn indices(&mut self, idx: &[u32], component_type: u32) -> usize {
        let bytes: Vec<u8> = match component_type {
            5121 => idx.iter().map(|&i| i as u8).collect(),
            5123 => idx.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect(),
            _ => idx.iter().flat_map(|&i| i.to_le_bytes()).collect(),
        };
        let view = self.view(&bytes);
        self.accessor(json!({"bufferView": view, "componentType": component_type, "count": idx.len(), "type": "SCALAR"}))
    }
    /// The glTF document, with `extra` merged over the top-level fields.
    pub fn doc(&self, buffer_uri: Option<&str>, extra: Value) -> Value {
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
    pub fn data_uri(&self) -> String {
        format!("data:application/octet-stream;base64,{}", base64(&self.bin))
    }
    /// Writes `name` (.gltf) with the buffer embedded as a data URI.
    pub fn write_gltf(&self, dir: &Path, name: &str, extra: Value) -> PathBuf {
        let path = dir.join(name);
        let doc = self.doc(Some(&self.data_uri()), extra);
        std::fs::write(&path, serde_json::to_vec_pretty(&doc).unwrap()).unwrap();
        path
    }
    /// Writes `name` (.glb) with the buffer in the BIN chunk.
    pub fn write_glb(&self, dir: &Path, name: &str, extra: Value) -> PathBuf {
        let path = dir.join(name);
        std::fs::write(&path, glb(&self.doc(None, extra), &self.bin)).unwrap();
        path
    }
}

pub fn glb(doc: &Value, bin: &[u8]) -> Vec<u8> {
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
pub fn one_mesh(primitive: Value) -> Value {
    json!({
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"name": "tri", "primitives": [primitive]}],
    })
}

pub const TRI: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

pub fn load_ok(path: &Path) -> Scene {
    let scene = gltf::load(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    check_scene(&scene, &path.display().to_string());
    scene
}

/// Loading `path` must fail with a message naming the file and containing
/// `keyword`, and not through a caught panic of the glTF crate.
pub fn must_fail(path: &Path, keyword: &str) -> String {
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

/// A valid one-triangle document, to break in one place.
pub fn good_triangle() -> (Builder, Value) {
    let mut b = Builder::default();
    let pos = b.vec3(&TRI);
    let idx = b.indices(&[0, 1, 2], 5123);
    let doc = one_mesh(json!({"attributes": {"POSITION": pos}, "indices": idx}));
    (b, doc)
}

pub fn write_json(dir: &Path, name: &str, doc: &Value) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_vec(doc).unwrap()).unwrap();
    path
}

/// Writes `name` (.gltf): quads of four corners each (two triangles, u32
/// indices), one grey material; returns its path.
pub fn write_quads(dir: &Path, name: &str, quads: &[[[f32; 3]; 4]]) -> String {
    let mut b = Builder::default();
    let positions: Vec<[f32; 3]> = quads.iter().flatten().copied().collect();
    let indices: Vec<u32> = (0..quads.len() as u32).flat_map(|q| [0, 1, 2, 0, 2, 3].map(|i| 4 * q + i)).collect();
    let position = b.vec3(&positions);
    let index = b.indices(&indices, 5125);
    let primitive = json!({"attributes": {"POSITION": position}, "indices": index, "material": 0});
    let extra = json!({
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.8, 0.8, 1.0], "metallicFactor": 0.0}}],
        "meshes": [{"primitives": [primitive]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
        "scene": 0,
    });
    b.write_gltf(dir, name, extra).display().to_string()
}

/// The bytes of a buffer holding `positions`, `normals` and `uvs` one after
/// another (f32), then u16 `indices`: the layout the texture tests'
/// bufferViews describe.
pub fn vertex_bytes(positions: &[[f32; 3]], normals: &[[f32; 3]], uvs: &[[f32; 2]], indices: &[u16]) -> Vec<u8> {
    let mut bin = Vec::new();
    positions
        .iter()
        .flatten()
        .chain(normals.iter().flatten())
        .chain(uvs.iter().flatten())
        .for_each(|f| bin.extend(f.to_le_bytes()));
    indices.iter().for_each(|i| bin.extend(i.to_le_bytes()));
    bin
}

/// Writes quad.bin and quad.gltf: the unit square in z = 0 facing +z, its
/// uvs covering the image `image_uri` once (glTF's uv origin is the
/// image's top-left corner), with baseColorFactor `factor`; returns the
/// .gltf's path.
pub fn write_textured_quad(dir: &Path, image_uri: &str, factor: [f32; 3]) -> PathBuf {
    let positions: [[f32; 3]; 4] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
    let uvs: [[f32; 2]; 4] = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
    let bin = vertex_bytes(&positions, &[[0.0, 0.0, 1.0]; 4], &uvs, &[0, 1, 2, 0, 2, 3]);
    std::fs::write(dir.join("quad.bin"), &bin).unwrap();
    let gltf = serde_json::json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}], "scene": 0,
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "indices": 3, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [factor[0], factor[1], factor[2], 1.0], "baseColorTexture": {"index": 0}}}],
        "textures": [{"source": 0}],
        "images": [{"uri": image_uri}],
        "buffers": [{"uri": "quad.bin", "byteLength": bin.len()}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 48},
            {"buffer": 0, "byteOffset": 48, "byteLength": 48},
            {"buffer": 0, "byteOffset": 96, "byteLength": 32},
            {"buffer": 0, "byteOffset": 128, "byteLength": 12}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"},
            {"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"}
        ]
    });
    let path = dir.join("quad.gltf");
    std::fs::write(&path, serde_json::to_vec_pretty(&gltf).unwrap()).unwrap();
    path
}

/// Writes `name` (.gltf): one triangle list with vertex normals (u32
/// indices), one grey material; returns its path.
pub fn write_mesh(dir: &Path, name: &str, positions: &[[f32; 3]], normals: &[[f32; 3]], indices: &[u32]) -> String {
    let mut b = Builder::default();
    let position = b.vec3(positions);
    let normal = b.vec3(normals);
    let index = b.indices(indices, 5125);
    let extra = json!({
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.8, 0.8, 1.0], "metallicFactor": 0.0}}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": position, "NORMAL": normal}, "indices": index, "material": 0}]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
        "scene": 0,
    });
    b.write_gltf(dir, name, extra).display().to_string()
}

/// A triangle mesh under construction: positions, their normals, indices.
#[derive(Default)]
pub struct Mesh {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub indices: Vec<u32>,
}

impl Mesh {
    /// A quad of four corners (counter-clockwise seen from `normal`'s side).
    pub fn quad(&mut self, corners: [[f32; 3]; 4], normal: [f32; 3]) -> &mut Mesh {
        let base = self.positions.len() as u32;
        self.positions.extend(corners);
        self.normals.extend([normal; 4]);
        self.indices.extend([0, 1, 2, 0, 2, 3].map(|i| base + i));
        self
    }

    /// A UV sphere with smooth (radial) normals, facing outwards.
    pub fn sphere(&mut self, centre: [f32; 3], radius: f32, rings: u32, segments: u32) -> &mut Mesh {
        let base = self.positions.len() as u32;
        for i in 0..=rings {
            let theta = std::f32::consts::PI * i as f32 / rings as f32;
            for j in 0..=segments {
                let phi = std::f32::consts::TAU * j as f32 / segments as f32;
                let n = [theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin()];
                self.positions.push([0, 1, 2].map(|k| centre[k] + radius * n[k]));
                self.normals.push(n);
            }
        }
        for i in 0..rings {
            for j in 0..segments {
                let a = base + i * (segments + 1) + j;
                let b = a + segments + 1;
                self.indices.extend([a, a + 1, b, a + 1, b + 1, b]);
            }
        }
        self
    }

    pub fn write(&self, dir: &Path, name: &str) -> String {
        write_mesh(dir, name, &self.positions, &self.normals, &self.indices)
    }
}

/// Writes `scene`'s geometry translated by `offset` as `name` (.gltf): one
/// primitive per draw, each with its material's base colour (textures,
/// lights and cameras are not written); returns its path.
pub fn write_scene_at(dir: &Path, name: &str, scene: &Scene, offset: [f32; 3]) -> String {
    let mut b = Builder::default();
    let positions: Vec<[f32; 3]> = scene.positions.iter().map(|p| [0, 1, 2].map(|k| p[k] + offset[k])).collect();
    let position = b.vec3(&positions);
    let normal = b.vec3(&scene.normals);
    let primitives: Vec<Value> = scene
        .draws
        .iter()
        .map(|d| {
            let range = d.first_index as usize..(d.first_index + d.index_count) as usize;
            let index = b.indices(&scene.indices[range], 5125);
            json!({"attributes": {"POSITION": position, "NORMAL": normal}, "indices": index, "material": d.material})
        })
        .collect();
    let materials: Vec<Value> = scene
        .materials
        .iter()
        .map(|m| json!({"pbrMetallicRoughness": {"baseColorFactor": m.base_color_factor, "metallicFactor": 0.0}}))
        .collect();
    let extra = json!({
        "materials": materials,
        "meshes": [{"primitives": primitives}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
        "scene": 0,
    });
    b.write_gltf(dir, name, extra).display().to_string()
}
