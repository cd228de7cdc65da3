//! glTF 2.0 loader (.gltf with external or embedded base64 buffers, and .glb).
//!
//! The default scene (else scene 0, else every root node) is walked through
//! its node hierarchy and every triangle is baked into world space: positions
//! by the node's world matrix, normals by its inverse transpose (winding is
//! flipped under a mirroring transform so that triangles keep their
//! orientation). A mesh referenced by several nodes is duplicated per instance.
//! Triangles are grouped by material, one [`Draw`] per material.
//!
//! Kept: POSITION, NORMAL (generated when absent: smooth, area-weighted; a
//! zero or non-finite file normal, which real exporters write for degenerate
//! triangles, is replaced by a generated one with a note on stderr), the
//! TEXCOORD set that the base colour texture uses (zeros when absent) with
//! its KHR_texture_transform baked in (an affine map, exact under the
//! rasteriser's linear interpolation), COLOR_0, baseColorFactor,
//! baseColorTexture and its sampler, alphaMode and alphaCutoff,
//! KHR_lights_punctual lights, KHR_node_visibility (nodes.rs) and the
//! perspective cameras. Triangle strips and fans become triangle lists;
//! points and lines are rejected. Sparse accessors, accessors without a
//! buffer view (zeros) and KHR_mesh_quantization's integer attributes are
//! read. Skins, morph targets and animations are ignored (the bind pose is
//! drawn); an orthographic camera is ignored with a note on stderr.
//!
//! Every byte range is checked before it is read, and every bad input gives
//! one [`Error::Scene`] sentence naming the problem; a panic inside the glTF
//! crate is caught and reported the same way.
use super::{Aabb, Camera, Draw, Light, Material, Scene, Texture};
use crate::{Error, Result};
use gltf::json;
use std::cell::Cell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

mod accessor;
mod container;
mod material;
mod mesh;
mod nodes;

use container::split_glb;

/// Required extensions that can be honoured (or safely ignored by a
/// Lambertian renderer). Any other required extension is rejected.
fn extension_supported(name: &str) -> bool {
    name == "KHR_lights_punctual"
        || name == "KHR_mesh_quantization"
        || name == "KHR_texture_transform"
        || name == "KHR_node_visibility"
        || name.starts_with("KHR_materials_")
}

/// Loads a .gltf or .glb file into a world-space [`Scene`].
pub fn load(path: &Path) -> Result<Scene> {
    match catch_unwind_silently(|| Loader::load(path)) {
        Ok(result) => result,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown failure".to_string());
            Err(Error::scene(path, format!("malformed glTF: the glTF reader failed ({what})")))
        }
    }
}

thread_local! {
    static SILENCE_PANICS: Cell<bool> = const { Cell::new(false) };
}

/// `catch_unwind` without the panic message on stderr. The hook is installed
/// once and wraps the previous one; it only stays quiet on a thread that is
/// inside this function, so other threads' panics still print.
fn catch_unwind_silently<R>(f: impl FnOnce() -> R) -> std::thread::Result<R> {
    static HOOK: std::sync::Once = std::sync::Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !SILENCE_PANICS.with(Cell::get) {
                previous(info)
            }
        }));
    });
    let was = SILENCE_PANICS.with(|s| s.replace(true));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    SILENCE_PANICS.with(|s| s.set(was));
    result
}

/// A number for a message: plain where that is short, else in exponent
/// form (f32's Display writes -1e38 with 38 digits).
fn number(v: f32) -> String {
    if v == 0.0 || (1e-4..1e6).contains(&v.abs()) || !v.is_finite() {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

fn lower_first(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_lowercase().chain(c).collect(),
        None => String::new(),
    }
}

struct Loader<'a> {
    path: &'a Path,
    base: PathBuf,
    doc: &'a gltf::Document,
    /// Buffer data, each at least as long as its declared byteLength.
    buffers: Vec<Vec<u8>>,

    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    uvs: Vec<[f32; 2]>,
    /// Empty until a primitive has COLOR_0; from then on one per vertex
    /// (white for the vertices of primitives without).
    colors: Vec<[u16; 4]>,
    /// Triangle indices per scene material.
    triangles: Vec<Vec<u32>>,
    materials: Vec<Material>,
    /// glTF material index (None: the default material) → scene material.
    material_map: HashMap<Option<usize>, u32>,
    textures: Vec<Texture>,
    /// glTF image index → scene texture.
    texture_map: HashMap<usize, Option<u32>>,
    lights: Vec<Light>,
    light_names: Vec<String>,
    cameras: Vec<(String, Camera)>,
    ignored_ortho: Option<String>,
    /// Nodes with a mesh or a light that KHR_node_visibility hides.
    hidden_nodes: usize,
    /// Primitives whose file normals had non-finite values, and how many.
    repaired_normals: Vec<(String, usize)>,
    /// What was approximated or ignored (Scene::notes).
    notes: Vec<String>,
    /// Vertices and, per glTF material, indices that check_memory counted,
    /// so that the lists are reserved once (a doubling vector would need
    /// half as much again while it grows).
    expected_vertices: usize,
    expected_indices: HashMap<Option<usize>, usize>,
}

/// Extensions a file may use that change what vplab renders but which it
/// does not implement: each is said as a note when a file uses it.
const IGNORED_EXTENSIONS: [&str; 3] = ["KHR_materials_transmission", "KHR_materials_volume", "KHR_materials_variants"];

impl<'a> Loader<'a> {
    fn err(&self, msg: impl Into<String>) -> Error {
        Error::scene(self.path, msg)
    }

    /// A refused allocation as this file's error; a function of the path
    /// alone, so that it serves while `self` is borrowed mutably.
    fn refused(&self) -> impl Fn(crate::memory::Refused) -> Error + Copy + 'a {
        let path = self.path;
        move |r| Error::scene(path, r.0)
    }

    fn load(path: &Path) -> Result<Scene> {
        let bytes = crate::input::read_regular(path, crate::input::MAX_FILE_BYTES).map_err(|e| match e.kind() {
            std::io::ErrorKind::NotFound => Error::scene(path, "file not found"),
            _ => Error::scene(path, format!("the file cannot be read: {e}")),
        })?;
        if bytes.is_empty() {
            return Err(Error::scene(path, "the file is empty"));
        }
        if bytes.len() as u64 >= crate::input::MAX_FILE_BYTES {
            return Err(Error::scene(path, "the file is 4 GiB or larger, more than a glTF file can hold"));
        }
        let is_glb_ext = path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("glb"));
        let (json_bytes, blob) = if bytes.starts_with(b"glTF") {
            split_glb(&bytes).map_err(|m| Error::scene(path, m))?
        } else if is_glb_ext {
            let head: String = bytes.iter().take(4).map(|b| format!("{b:02x}")).collect();
            return Err(Error::scene(path, format!("not a binary glTF file: bad magic bytes 0x{head} (expected \"glTF\")")));
        } else {
            (&bytes[..], None)
        };
        let mut json_bytes = json_bytes;
        if let Some(rest) = json_bytes.strip_prefix(b"\xEF\xBB\xBF") {
            json_bytes = rest;
        }
        while let Some((b'\0', rest)) = json_bytes.split_last() {
            json_bytes = rest;
        }
        let json_error = |e: serde_json::Error| {
            Error::scene(
                path,
                if e.is_eof() {
                    format!("malformed glTF JSON: the text ends unexpectedly, the file may be truncated ({e})")
                } else if e.is_data() {
                    format!("not a valid glTF 2.0 document: {e}")
                } else {
                    format!("malformed glTF JSON: {e}")
                },
            )
        };
        let mut value: serde_json::Value = serde_json::from_slice(json_bytes).map_err(json_error)?;
        // Animations are not rendered, and one without a target node (valid
        // with KHR_animation_pointer) would not deserialize: they are
        // dropped before the document is read.
        let mut notes = Vec::new();
        if let Some(animations) = value.as_object_mut().and_then(|o| o.remove("animations")) {
            let n = animations.as_array().map_or(0, Vec::len);
            if n > 0 {
                notes.push(format!(
                    "{n} animation{} ignored (the scene is rendered as it stands, unanimated)",
                    if n == 1 { "" } else { "s" }
                ));
            }
        }
        let root: json::Root = serde_json::from_value(value).map_err(json_error)?;
        for ext in root.extensions_used.iter().filter(|e| IGNORED_EXTENSIONS.contains(&e.as_str())) {
            notes.push(format!("the extension {ext} is ignored"));
        }
        let doc = Loader::validate(path, root)?;
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let mut loader = Loader {
            path,
            base,
            doc: &doc,
            buffers: Vec::new(),
            positions: Vec::new(),
            normals: Vec::new(),
            uvs: Vec::new(),
            colors: Vec::new(),
            triangles: Vec::new(),
            materials: Vec::new(),
            material_map: HashMap::new(),
            textures: Vec::new(),
            texture_map: HashMap::new(),
            lights: Vec::new(),
            light_names: Vec::new(),
            cameras: Vec::new(),
            ignored_ortho: None,
            hidden_nodes: 0,
            repaired_normals: Vec::new(),
            notes,
            expected_vertices: 0,
            expected_indices: HashMap::new(),
        };
        loader.check_memory()?;
        loader.load_buffers(blob)?;
        loader.walk()?;
        loader.finish()
    }

    /// Checks the version, the required extensions and the references
    /// between objects (the glTF crate's own validation, made lenient where
    /// the specification allows more, or where this loader checks better).
    fn validate(path: &Path, root: json::Root) -> Result<gltf::Document> {
        use json::validation::Validate;
        let version = root.asset.version.as_str();
        if !version.starts_with("2.") && version != "2" {
            return Err(Error::scene(path, format!("glTF version '{version}' is not supported (only 2.0)")));
        }
        for ext in &root.extensions_required {
            if !extension_supported(ext) {
                return Err(Error::scene(
                    path,
                    format!("the file requires the glTF extension {ext}, which vplab does not support"),
                ));
            }
        }
        // The validation hook of a primitive indexes the POSITION accessor
        // without a bounds check: check it first.
        for (m, mesh) in root.meshes.iter().enumerate() {
            for (p, prim) in mesh.primitives.iter().enumerate() {
                for (semantic, index) in &prim.attributes {
                    if index.value() >= root.accessors.len() {
                        let name = match semantic {
                            json::validation::Checked::Valid(s) => s.to_string(),
                            json::validation::Checked::Invalid => "?".to_string(),
                        };
                        return Err(Error::scene(
                            path,
                            format!(
                                "attribute {name} of primitive {p} of mesh {m} refers to accessor {}, but the file has {} accessors",
                                index.value(),
                                root.accessors.len()
                            ),
                        ));
                    }
                }
            }
        }
        let mut problems: Vec<String> = Vec::new();
        root.validate(&root, json::Path::new, &mut |p, e| {
            let p = p();
            let s = p.as_str();
            let lenient = (e == json::validation::Error::Unsupported && s.starts_with("extensionsRequired"))
                || s.ends_with("[\"POSITION\"].min")
                || s.ends_with("[\"POSITION\"].max")
                || (e == json::validation::Error::Missing && s.ends_with("[\"POSITION\"]"))
                || (e == json::validation::Error::Missing && s.starts_with("accessors") && s.ends_with("bufferView"));
            if !lenient {
                problems.push(format!("{s}: {}", lower_first(&e.to_string())));
            }
        });
        if let Some(first) = problems.first() {
            let more = match problems.len() {
                1 => String::new(),
                n => format!(" (and {} more problems)", n - 1),
            };
            return Err(Error::scene(path, format!("invalid glTF: {first}{more}")));
        }
        Ok(gltf::Document::from_json_without_validation(root))
    }

    fn finish(mut self) -> Result<Scene> {
        if let Some(name) = &self.ignored_ortho {
            let then = if self.cameras.is_empty() {
                "the scene will be framed automatically"
            } else {
                "the perspective ones can be chosen"
            };
            self.notes.push(format!("orthographic camera {name} ignored (only perspective cameras are used); {then}"));
        }
        let skins = self.doc.skins().len();
        if skins > 0 {
            self.notes.push(format!(
                "{skins} skin{} ignored: meshes are rendered in their bind pose",
                if skins == 1 { "" } else { "s" }
            ));
        }
        if let Some((first, _)) = self.repaired_normals.first() {
            let count: usize = self.repaired_normals.iter().map(|r| r.1).sum();
            self.notes
                .push(format!("{count} non-finite normals (first in {first}) replaced by normals generated from the triangles"));
        }
        for note in &self.notes {
            eprintln!("note: {}: {note}", self.path.display());
        }
        let total: usize = self.triangles.iter().map(Vec::len).sum();
        if total == 0 {
            let count = |n: usize, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
            let hidden = match self.hidden_nodes {
                0 => String::new(),
                n => format!("; {} hidden by KHR_node_visibility", count(n, "node is", "nodes are")),
            };
            return Err(self.err(format!(
                "the scene contains no triangles (the file has {} and {}{hidden})",
                count(self.doc.meshes().len(), "mesh", "meshes"),
                count(self.doc.nodes().len(), "node", "nodes")
            )));
        }
        if total > u32::MAX as usize {
            return Err(self.err("the scene has more than 2^32 indices"));
        }
        let mut indices = crate::memory::try_vec(total, "the scene's indices").map_err(self.refused())?;
        let mut draws = Vec::new();
        for (m, tris) in self.triangles.iter_mut().enumerate() {
            if tris.is_empty() {
                continue;
            }
            draws.push(Draw { first_index: indices.len() as u32, index_count: tris.len() as u32, material: m as u32 });
            indices.extend_from_slice(tris);
            *tris = Vec::new(); // freed as it is joined
        }
        let bounds = Aabb::from_points(&self.positions);
        let name = self.path.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
        Ok(Scene {
            name,
            positions: self.positions,
            normals: self.normals,
            uvs: self.uvs,
            colors: self.colors,
            indices,
            draws,
            materials: self.materials,
            textures: self.textures,
            lights: self.lights,
            light_names: self.light_names,
            cameras: self.cameras,
            bounds,
            notes: self.notes,
        })
    }
}
