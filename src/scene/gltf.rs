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
//! TEXCOORD set that the base colour texture uses (zeros when absent),
//! baseColorFactor and baseColorTexture, KHR_lights_punctual lights and the
//! first perspective camera. Triangle strips and fans become triangle lists;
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
use glam::{Mat3, Mat4, Quat, Vec3};
use gltf::accessor::{DataType, Dimensions};
use gltf::json;
use gltf::mesh::{Mode, Semantic};
use std::cell::Cell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Accessors without a buffer view are zero-filled; above this many elements
/// such an accessor is taken as corrupt rather than allocated.
const MAX_ZERO_FILLED_ELEMENTS: usize = 1 << 24;

/// Required extensions that can be honoured (or safely ignored by a
/// Lambertian renderer). Any other required extension is rejected.
fn extension_supported(name: &str) -> bool {
    name == "KHR_lights_punctual" || name == "KHR_mesh_quantization" || name.starts_with("KHR_materials_")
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

/// Splits a binary glTF into its JSON chunk and optional BIN chunk.
fn split_glb(data: &[u8]) -> std::result::Result<(&[u8], Option<&[u8]>), String> {
    let u32_at = |at: usize| u32::from_le_bytes([data[at], data[at + 1], data[at + 2], data[at + 3]]) as usize;
    if data.len() < 12 {
        return Err(format!("truncated binary glTF: the file has {} bytes, fewer than the 12-byte header", data.len()));
    }
    let version = u32_at(4);
    if version != 2 {
        return Err(format!("binary glTF version {version} is not supported (only version 2)"));
    }
    let total = u32_at(8);
    if total > data.len() {
        return Err(format!("truncated binary glTF: the header declares {total} bytes but the file has only {}", data.len()));
    }
    if total < 20 {
        return Err(format!("corrupt binary glTF: the header declares a total length of {total} bytes"));
    }
    let data = &data[..total];
    let mut at = 12;
    let mut json = None;
    let mut bin = None;
    while at < data.len() {
        if data.len() - at < 8 {
            return Err(format!("truncated binary glTF: incomplete chunk header at byte {at}"));
        }
        let len = u32_at(at);
        let kind = &data[at + 4..at + 8];
        let start = at + 8;
        if len > data.len() - start {
            let name = String::from_utf8_lossy(kind).trim_end_matches('\0').to_string();
            return Err(format!(
                "truncated binary glTF: the {name} chunk at byte {at} declares {len} bytes but only {} remain",
                data.len() - start
            ));
        }
        let chunk = &data[start..start + len];
        if json.is_none() {
            if kind != b"JSON" {
                return Err(format!(
                    "corrupt binary glTF: the first chunk has type {:?}, expected JSON",
                    String::from_utf8_lossy(kind)
                ));
            }
            json = Some(chunk);
        } else if kind == b"BIN\0" && bin.is_none() {
            bin = Some(chunk);
        } // Unknown chunk types are skipped, as the specification asks.
        at = start + len;
    }
    match json {
        Some(json) => Ok((json, bin)),
        None => Err("truncated binary glTF: no JSON chunk".to_string()),
    }
}

/// Decodes `%XX` escapes of a relative URI.
fn percent_decode(uri: &str) -> Vec<u8> {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).ok();
            if let Some(v) = hex.and_then(|h| u8::from_str_radix(h, 16).ok()) {
                out.push(v);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    out
}

/// Whether a URI starts with a scheme (`http:`, `https:`, ...). A one-letter
/// "scheme" is taken as a Windows drive letter.
fn has_scheme(uri: &str) -> bool {
    match uri.split_once(':') {
        Some((scheme, _)) => {
            scheme.len() > 1
                && scheme.starts_with(|c: char| c.is_ascii_alphabetic())
                && scheme.chars().all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c))
        }
        None => false,
    }
}

fn lower_first(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_lowercase().chain(c).collect(),
        None => String::new(),
    }
}

fn mode_name(mode: Mode) -> &'static str {
    match mode {
        Mode::Points => "POINTS",
        Mode::Lines => "LINES",
        Mode::LineLoop => "LINE_LOOP",
        Mode::LineStrip => "LINE_STRIP",
        Mode::Triangles => "TRIANGLES",
        Mode::TriangleStrip => "TRIANGLE_STRIP",
        Mode::TriangleFan => "TRIANGLE_FAN",
    }
}

fn dims_name(d: Dimensions) -> &'static str {
    match d {
        Dimensions::Scalar => "SCALAR",
        Dimensions::Vec2 => "VEC2",
        Dimensions::Vec3 => "VEC3",
        Dimensions::Vec4 => "VEC4",
        Dimensions::Mat2 => "MAT2",
        Dimensions::Mat3 => "MAT3",
        Dimensions::Mat4 => "MAT4",
    }
}

fn dims_count(d: Dimensions) -> usize {
    match d {
        Dimensions::Scalar => 1,
        Dimensions::Vec2 => 2,
        Dimensions::Vec3 => 3,
        Dimensions::Vec4 => 4,
        Dimensions::Mat2 => 4,
        Dimensions::Mat3 => 9,
        Dimensions::Mat4 => 16,
    }
}

fn component_size(t: DataType) -> usize {
    match t {
        DataType::I8 | DataType::U8 => 1,
        DataType::I16 | DataType::U16 => 2,
        DataType::U32 | DataType::F32 => 4,
    }
}

/// One component as f64 (exact for every glTF component type), with the
/// glTF normalisation rules applied when `normalized`.
fn read_component(b: &[u8], t: DataType, normalized: bool) -> f64 {
    match t {
        DataType::I8 => {
            let v = b[0] as i8 as f64;
            if normalized {
                (v / 127.0).max(-1.0)
            } else {
                v
            }
        }
        DataType::U8 => {
            let v = b[0] as f64;
            if normalized {
                v / 255.0
            } else {
                v
            }
        }
        DataType::I16 => {
            let v = i16::from_le_bytes([b[0], b[1]]) as f64;
            if normalized {
                (v / 32767.0).max(-1.0)
            } else {
                v
            }
        }
        DataType::U16 => {
            let v = u16::from_le_bytes([b[0], b[1]]) as f64;
            if normalized {
                v / 65535.0
            } else {
                v
            }
        }
        DataType::U32 => {
            let v = u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64;
            if normalized {
                v / u32::MAX as f64
            } else {
                v
            }
        }
        DataType::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
    }
}

/// The per-node (instance) state of a primitive's vertices, so that
/// primitives of one mesh sharing their vertex accessors share vertices.
type VertexKey = (usize, usize, Option<usize>);

struct Loader<'a> {
    path: &'a Path,
    base: PathBuf,
    doc: &'a gltf::Document,
    /// Buffer data, each at least as long as its declared byteLength.
    buffers: Vec<Vec<u8>>,

    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    uvs: Vec<[f32; 2]>,
    /// Triangle indices per scene material.
    triangles: Vec<Vec<u32>>,
    materials: Vec<Material>,
    /// glTF material index (None: the default material) → scene material.
    material_map: HashMap<Option<usize>, u32>,
    textures: Vec<Texture>,
    /// glTF image index → scene texture.
    texture_map: HashMap<usize, u32>,
    lights: Vec<Light>,
    camera: Option<Camera>,
    ignored_ortho: Option<String>,
    /// Primitives whose file normals had non-finite values, and how many.
    repaired_normals: Vec<(String, usize)>,
}

impl<'a> Loader<'a> {
    fn err(&self, msg: impl Into<String>) -> Error {
        Error::scene(self.path, msg)
    }

    fn load(path: &Path) -> Result<Scene> {
        let bytes = std::fs::read(path).map_err(|e| match e.kind() {
            std::io::ErrorKind::NotFound => Error::scene(path, "file not found"),
            _ => Error::scene(path, format!("the file cannot be read: {e}")),
        })?;
        if bytes.is_empty() {
            return Err(Error::scene(path, "the file is empty"));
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
        let root: json::Root = json::deserialize::from_slice(json_bytes).map_err(|e| {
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
        })?;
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
            triangles: Vec::new(),
            materials: Vec::new(),
            material_map: HashMap::new(),
            textures: Vec::new(),
            texture_map: HashMap::new(),
            lights: Vec::new(),
            camera: None,
            ignored_ortho: None,
            repaired_normals: Vec::new(),
        };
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

    /// Reads a relative (or data:) URI's bytes.
    fn read_uri(&self, uri: &str, what: &str) -> Result<Vec<u8>> {
        if uri.starts_with("data:") {
            return match gltf::buffer::Data::from_source(gltf::buffer::Source::Uri(uri), None) {
                Ok(data) => Ok(data.0),
                Err(e) => Err(self.err(format!("{what} has an invalid base64 data URI ({e})"))),
            };
        }
        let rel = if let Some(rest) = uri.strip_prefix("file://").or_else(|| uri.strip_prefix("file:")) {
            rest
        } else if has_scheme(uri) {
            return Err(
                self.err(format!("{what} has URI '{uri}', whose scheme is not supported (only relative files and data: URIs)"))
            );
        } else {
            uri
        };
        let decoded = percent_decode(rel);
        let rel = String::from_utf8_lossy(&decoded).to_string();
        let file = self.base.join(&rel);
        std::fs::read(&file).map_err(|e| match e.kind() {
            std::io::ErrorKind::NotFound => self.err(format!("{what} file '{uri}' not found (looked for {})", file.display())),
            _ => self.err(format!("{what} file '{}' cannot be read: {e}", file.display())),
        })
    }

    fn load_buffers(&mut self, mut blob: Option<&[u8]>) -> Result<()> {
        let mut buffers = Vec::new();
        for buffer in self.doc.buffers() {
            let i = buffer.index();
            let what = format!("buffer {i}");
            let data = match buffer.source() {
                gltf::buffer::Source::Bin => match blob.take() {
                    Some(b) => b.to_vec(),
                    None => return Err(self.err(format!("{what} refers to the binary chunk, but the file has none"))),
                },
                gltf::buffer::Source::Uri(uri) => self.read_uri(uri, &what)?,
            };
            if data.len() < buffer.length() {
                return Err(self.err(format!(
                    "{what} holds {} bytes but declares byteLength {} (truncated data?)",
                    data.len(),
                    buffer.length()
                )));
            }
            buffers.push(data);
        }
        self.buffers = buffers;
        Ok(())
    }

    /// The bytes of a buffer view, after checking it lies inside its buffer.
    fn view_bytes(&self, view: &gltf::buffer::View) -> Result<&[u8]> {
        let buffer = view.buffer();
        let (offset, length) = (view.offset() as u128, view.length() as u128);
        let size = buffer.length() as u128;
        if offset + length > size {
            return Err(self.err(format!(
                "buffer view {} (bytes {offset}..{}) is out of range of buffer {}, which has {size} bytes",
                view.index(),
                offset + length,
                buffer.index()
            )));
        }
        Ok(&self.buffers[buffer.index()][view.offset()..view.offset() + view.length()])
    }

    /// Reads an accessor as f64 components (count × components), checking
    /// every range first. `what` names its use, e.g. "POSITION of mesh 'box'".
    fn read_accessor(&self, acc: &gltf::Accessor, what: &str, dims: &[Dimensions]) -> Result<(Vec<f64>, usize)> {
        let label = format!("accessor {} ({what})", acc.index());
        let d = acc.dimensions();
        if !dims.contains(&d) {
            let expected: Vec<_> = dims.iter().map(|d| dims_name(*d)).collect();
            return Err(self.err(format!("{label} has type {}, expected {}", dims_name(d), expected.join(" or "))));
        }
        let ncomp = dims_count(d);
        let ty = acc.data_type();
        let csize = component_size(ty);
        let elem = csize * ncomp;
        let count = acc.count();
        let normalized = acc.normalized();
        let mut out;
        if let Some(view) = acc.view() {
            let bytes = self.view_bytes(&view)?;
            let stride = match view.stride() {
                Some(s) if s != 0 => s,
                _ => elem,
            };
            if stride < elem {
                return Err(self.err(format!(
                    "{label} has {elem}-byte elements but buffer view {} has a byteStride of {stride}",
                    view.index()
                )));
            }
            let offset = acc.offset();
            if count > 0 {
                let end = offset as u128 + stride as u128 * (count as u128 - 1) + elem as u128;
                if end > bytes.len() as u128 {
                    return Err(self.err(format!(
                        "{label} reads past the end of buffer view {} (it needs bytes {offset}..{end}, the view has {})",
                        view.index(),
                        bytes.len()
                    )));
                }
            }
            out = Vec::with_capacity(count * ncomp);
            for i in 0..count {
                let e = &bytes[offset + i * stride..offset + i * stride + elem];
                for c in 0..ncomp {
                    out.push(read_component(&e[c * csize..], ty, normalized));
                }
            }
        } else {
            if count > MAX_ZERO_FILLED_ELEMENTS {
                return Err(self.err(format!("{label} has no buffer view and an implausible count of {count}")));
            }
            out = vec![0.0; count * ncomp];
        }
        if let Some(sparse) = acc.sparse() {
            let n = sparse.count();
            let idx = sparse.indices();
            let itype = match idx.index_type() {
                gltf::accessor::sparse::IndexType::U8 => DataType::U8,
                gltf::accessor::sparse::IndexType::U16 => DataType::U16,
                gltf::accessor::sparse::IndexType::U32 => DataType::U32,
            };
            let isize = component_size(itype);
            let ibytes = self.view_bytes(&idx.view())?;
            let iend = idx.offset() as u128 + n as u128 * isize as u128;
            if iend > ibytes.len() as u128 {
                return Err(
                    self.err(format!("the sparse indices of {label} read past the end of buffer view {}", idx.view().index()))
                );
            }
            let vals = sparse.values();
            let vbytes = self.view_bytes(&vals.view())?;
            let vend = vals.offset() as u128 + n as u128 * elem as u128;
            if vend > vbytes.len() as u128 {
                return Err(
                    self.err(format!("the sparse values of {label} read past the end of buffer view {}", vals.view().index()))
                );
            }
            for k in 0..n {
                let at = idx.offset() + k * isize;
                let target = read_component(&ibytes[at..at + isize], itype, false) as usize;
                if target >= count {
                    return Err(self.err(format!("sparse index {target} of {label} is out of range for its {count} elements")));
                }
                let v = &vbytes[vals.offset() + k * elem..vals.offset() + (k + 1) * elem];
                for c in 0..ncomp {
                    out[target * ncomp + c] = read_component(&v[c * csize..], ty, normalized);
                }
            }
        }
        Ok((out, ncomp))
    }

    /// Reads a float vector attribute; non-finite values are an error unless
    /// `allow_non_finite`.
    fn read_vec<const N: usize>(
        &self,
        acc: &gltf::Accessor,
        what: &str,
        dims: Dimensions,
        allow_non_finite: bool,
    ) -> Result<Vec<[f32; N]>> {
        let (flat, ncomp) = self.read_accessor(acc, what, &[dims])?;
        debug_assert_eq!(ncomp, N);
        let mut out = Vec::with_capacity(flat.len() / N);
        for (i, chunk) in flat.chunks_exact(N).enumerate() {
            let mut v = [0f32; N];
            for c in 0..N {
                v[c] = chunk[c] as f32;
                if !allow_non_finite && !v[c].is_finite() {
                    return Err(self.err(format!(
                        "accessor {} ({what}) contains a non-finite value (NaN or infinity) at element {i}",
                        acc.index()
                    )));
                }
            }
            out.push(v);
        }
        Ok(out)
    }

    fn read_indices(&self, acc: &gltf::Accessor, what: &str) -> Result<Vec<u32>> {
        match acc.data_type() {
            DataType::U8 | DataType::U16 | DataType::U32 => {}
            t => {
                return Err(self.err(format!(
                    "accessor {} ({what}) has component type {t:?}; indices must be unsigned integers",
                    acc.index()
                )))
            }
        }
        let (flat, _) = self.read_accessor(acc, what, &[Dimensions::Scalar])?;
        Ok(flat.into_iter().map(|v| v as u32).collect())
    }

    fn roots(&self) -> Vec<gltf::Node<'a>> {
        if let Some(scene) = self.doc.default_scene().or_else(|| self.doc.scenes().next()) {
            return scene.nodes().collect();
        }
        let mut is_child = vec![false; self.doc.nodes().len()];
        for node in self.doc.nodes() {
            for child in node.children() {
                is_child[child.index()] = true;
            }
        }
        self.doc.nodes().filter(|n| !is_child[n.index()]).collect()
    }

    fn walk(&mut self) -> Result<()> {
        let doc = self.doc;
        let roots = self.roots();
        let mut visited = vec![false; doc.nodes().len()];
        let mut stack: Vec<(gltf::Node, Mat4)> = roots.into_iter().rev().map(|n| (n, Mat4::IDENTITY)).collect();
        while let Some((node, parent)) = stack.pop() {
            let i = node.index();
            if visited[i] {
                return Err(self.err(format!(
                    "node {i} is reached twice in the node hierarchy (a node may have only one parent, and no cycles)"
                )));
            }
            visited[i] = true;
            let local = match node.transform() {
                gltf::scene::Transform::Matrix { matrix } => Mat4::from_cols_array_2d(&matrix),
                gltf::scene::Transform::Decomposed { translation, rotation, scale } => {
                    let q = Quat::from_array(rotation);
                    let q = if q.length_squared() > 0.0 { q.normalize() } else { Quat::IDENTITY };
                    Mat4::from_scale_rotation_translation(scale.into(), q, translation.into())
                }
            };
            let world = parent * local;
            if !world.is_finite() {
                return Err(self.err(format!("node {} has a non-finite transform", node_label(&node))));
            }
            if let Some(camera) = node.camera() {
                self.add_camera(&node, &camera, &world)?;
            }
            if let Some(light) = node.light() {
                self.add_light(&node, &light, &world)?;
            }
            if let Some(mesh) = node.mesh() {
                self.add_mesh(&mesh, &world)?;
            }
            let children: Vec<_> = node.children().collect();
            for child in children.into_iter().rev() {
                stack.push((child, world));
            }
        }
        Ok(())
    }

    fn add_camera(&mut self, node: &gltf::Node, camera: &gltf::Camera, world: &Mat4) -> Result<()> {
        if self.camera.is_some() {
            return Ok(());
        }
        let name = camera.name().map(|n| format!("'{n}'")).unwrap_or_else(|| format!("{}", camera.index()));
        match camera.projection() {
            gltf::camera::Projection::Orthographic(_) => {
                if self.ignored_ortho.is_none() {
                    self.ignored_ortho = Some(name);
                }
            }
            gltf::camera::Projection::Perspective(p) => {
                let yfov = p.yfov();
                if !(yfov > 0.0 && yfov < std::f32::consts::PI) {
                    return Err(
                        self.err(format!("camera {name} has a vertical field of view of {yfov} radians (it must lie in (0, π))"))
                    );
                }
                let eye = world.transform_point3(Vec3::ZERO);
                let forward = world.transform_vector3(Vec3::NEG_Z).normalize_or_zero();
                let mut up = world.transform_vector3(Vec3::Y).normalize_or_zero();
                if forward == Vec3::ZERO {
                    return Err(self.err(format!(
                        "camera {name} on node {} has a degenerate transform (no view direction)",
                        node_label(node)
                    )));
                }
                if up == Vec3::ZERO || up.cross(forward).length() < 1e-4 {
                    up = if forward.y.abs() < 0.99 { Vec3::Y } else { Vec3::Z };
                }
                self.camera = Some(Camera { eye, target: eye + forward, up, yfov });
            }
        }
        Ok(())
    }

    fn add_light(&mut self, node: &gltf::Node, light: &gltf::khr_lights_punctual::Light, world: &Mat4) -> Result<()> {
        use gltf::khr_lights_punctual::Kind;
        let name = light.name().map(|n| format!("'{n}'")).unwrap_or_else(|| format!("{}", light.index()));
        let power = Vec3::from(light.color()) * light.intensity();
        if !power.is_finite() || power.min_element() < 0.0 {
            return Err(self.err(format!("light {name} has a negative or non-finite colour × intensity {power}")));
        }
        let position = world.transform_point3(Vec3::ZERO);
        let direction = world.transform_vector3(Vec3::NEG_Z).normalize_or_zero();
        let needs_direction = !matches!(light.kind(), Kind::Point);
        if needs_direction && direction == Vec3::ZERO {
            return Err(self.err(format!("light {name} on node {} has a degenerate transform (no direction)", node_label(node))));
        }
        self.lights.push(match light.kind() {
            Kind::Directional => Light::Directional { direction, irradiance: power },
            Kind::Point => Light::Point { position, intensity: power },
            Kind::Spot { inner_cone_angle, outer_cone_angle } => {
                let (inner, outer) = (inner_cone_angle, outer_cone_angle);
                if !(outer > 0.0 && outer <= std::f32::consts::FRAC_PI_2 + 1e-6 && inner >= 0.0 && inner <= outer) {
                    return Err(self.err(format!(
                        "spot light {name} has cone angles inner {inner} and outer {outer} radians (need 0 ≤ inner ≤ outer ≤ π/2, outer > 0)"
                    )));
                }
                Light::Spot { position, direction, intensity: power, inner_cone: inner, outer_cone: outer }
            }
        });
        Ok(())
    }

    fn material_index(&mut self, material: &gltf::Material) -> Result<u32> {
        if let Some(&m) = self.material_map.get(&material.index()) {
            return Ok(m);
        }
        let m = match material.index() {
            None => Material { name: "default".to_string(), base_color_factor: [1.0; 4], base_color_texture: None },
            Some(i) => {
                let pbr = material.pbr_metallic_roughness();
                let factor = pbr.base_color_factor();
                if factor.iter().any(|v| !v.is_finite()) {
                    return Err(self.err(format!("material {i} has a non-finite baseColorFactor")));
                }
                let texture = match pbr.base_color_texture() {
                    Some(info) => Some(self.texture_index(&info.texture().source())?),
                    None => None,
                };
                Material {
                    name: material.name().map(str::to_string).unwrap_or_else(|| format!("material {i}")),
                    base_color_factor: factor,
                    base_color_texture: texture,
                }
            }
        };
        let index = self.materials.len() as u32;
        self.materials.push(m);
        self.triangles.push(Vec::new());
        self.material_map.insert(material.index(), index);
        Ok(index)
    }

    fn texture_index(&mut self, image: &gltf::Image) -> Result<u32> {
        let i = image.index();
        if let Some(&t) = self.texture_map.get(&i) {
            return Ok(t);
        }
        let what = match image.name() {
            Some(n) => format!("image {i} ('{n}')"),
            None => format!("image {i}"),
        };
        let (bytes, uri_name) = match image.source() {
            gltf::image::Source::View { view, .. } => (self.view_bytes(&view)?.to_vec(), None),
            gltf::image::Source::Uri { uri, .. } => {
                let short = if uri.starts_with("data:") { None } else { Some(uri.to_string()) };
                (self.read_uri(uri, &what)?, short)
            }
        };
        let decoded = image::load_from_memory(&bytes)
            .map_err(|e| self.err(format!("{what} cannot be decoded as a PNG or JPEG image: {e}")))?;
        let rgba = decoded.to_rgba8();
        let texture = Texture {
            name: image.name().map(str::to_string).or(uri_name).unwrap_or_else(|| format!("image {i}")),
            width: rgba.width(),
            height: rgba.height(),
            rgba8: rgba.into_raw(),
        };
        let index = self.textures.len() as u32;
        self.textures.push(texture);
        self.texture_map.insert(i, index);
        Ok(index)
    }

    fn add_mesh(&mut self, mesh: &gltf::Mesh, world: &Mat4) -> Result<()> {
        let m3 = Mat3::from_mat4(*world);
        let det = m3.determinant();
        // Cofactor matrix = det · inverse transpose; finite even when the
        // transform is singular. The sign keeps the inverse-transpose direction.
        let cofactor = Mat3::from_cols(m3.y_axis.cross(m3.z_axis), m3.z_axis.cross(m3.x_axis), m3.x_axis.cross(m3.y_axis));
        let normal_matrix = if det < 0.0 { -cofactor } else { cofactor };
        let flip = det < 0.0;
        let nprims = mesh.primitives().len();
        let mut shared: HashMap<VertexKey, (u32, usize)> = HashMap::new();
        for prim in mesh.primitives() {
            let label = mesh_label(mesh, prim.index(), nprims);
            self.add_primitive(&prim, &label, world, &normal_matrix, flip, &mut shared)?;
        }
        Ok(())
    }

    fn add_primitive(
        &mut self,
        prim: &gltf::Primitive,
        label: &str,
        world: &Mat4,
        normal_matrix: &Mat3,
        flip: bool,
        shared: &mut HashMap<VertexKey, (u32, usize)>,
    ) -> Result<()> {
        let mode = prim.mode();
        if matches!(mode, Mode::Points | Mode::Lines | Mode::LineLoop | Mode::LineStrip) {
            return Err(
                self.err(format!("unsupported primitive mode {} in {label} (only triangles are rendered)", mode_name(mode)))
            );
        }
        let pos_acc = prim.get(&Semantic::Positions).ok_or_else(|| self.err(format!("{label} has no POSITION attribute")))?;
        let material = prim.material();
        let uv_set = material.pbr_metallic_roughness().base_color_texture().map(|t| t.tex_coord()).unwrap_or(0);
        let normal_acc = prim.get(&Semantic::Normals);
        let uv_acc = prim.get(&Semantic::TexCoords(uv_set));

        let n = pos_acc.count();
        let raw = match prim.indices() {
            Some(acc) => self.read_indices(&acc, &format!("indices of {label}"))?,
            None => (0..n as u32).collect(),
        };
        if let Some(&bad) = raw.iter().find(|&&v| v as usize >= n) {
            return Err(self.err(format!("index {bad} is out of range for {n} vertices in {label}")));
        }
        let mut tris: Vec<u32> = match mode {
            Mode::Triangles => {
                if !raw.len().is_multiple_of(3) {
                    let what = if prim.indices().is_some() { "indices" } else { "vertices (no indices)" };
                    return Err(self.err(format!("{label} has {} {what}, which is not a multiple of 3 for TRIANGLES", raw.len())));
                }
                raw
            }
            Mode::TriangleStrip => (0..raw.len().saturating_sub(2))
                .flat_map(|i| if i % 2 == 0 { [raw[i], raw[i + 1], raw[i + 2]] } else { [raw[i], raw[i + 2], raw[i + 1]] })
                .collect(),
            Mode::TriangleFan => (0..raw.len().saturating_sub(2)).flat_map(|i| [raw[i + 1], raw[i + 2], raw[0]]).collect(),
            _ => unreachable!("non-triangle modes are rejected above"),
        };
        if tris.is_empty() {
            return Ok(());
        }
        if flip {
            for t in tris.chunks_exact_mut(3) {
                t.swap(1, 2);
            }
        }

        // Vertices: shared with an earlier primitive of this instance when it
        // reads the same accessors (its normals do not depend on triangles).
        let key = normal_acc.as_ref().map(|na| (pos_acc.index(), na.index(), uv_acc.as_ref().map(|a| a.index())));
        let base = match key.and_then(|k| shared.get(&k).copied()) {
            Some((base, count)) => {
                debug_assert_eq!(count, n);
                base
            }
            None => {
                let base = self.add_vertices(
                    &pos_acc,
                    normal_acc.as_ref(),
                    uv_acc.as_ref().map(|a| (a, uv_set)),
                    label,
                    world,
                    normal_matrix,
                    &tris,
                )?;
                if let Some(k) = key {
                    shared.insert(k, (base, n));
                }
                base
            }
        };
        let material = self.material_index(&material)?;
        let out = &mut self.triangles[material as usize];
        out.extend(tris.iter().map(|&i| i + base));
        Ok(())
    }

    /// Appends a primitive's vertices in world space and returns the index
    /// of the first. `tris` (local indices, final winding) are used to
    /// generate normals where the file has none or a degenerate one.
    #[allow(clippy::too_many_arguments)]
    fn add_vertices(
        &mut self,
        pos_acc: &gltf::Accessor,
        normal_acc: Option<&gltf::Accessor>,
        uv_acc: Option<(&gltf::Accessor, u32)>,
        label: &str,
        world: &Mat4,
        normal_matrix: &Mat3,
        tris: &[u32],
    ) -> Result<u32> {
        let local = self.read_vec::<3>(pos_acc, &format!("POSITION of {label}"), Dimensions::Vec3, false)?;
        let n = local.len();
        let positions: Vec<Vec3> = local.iter().map(|p| world.transform_point3(Vec3::from(*p))).collect();
        if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
            return Err(self.err(format!("vertex {i} of {label} is not finite once transformed to world space")));
        }
        let mut normals: Vec<Vec3> = match normal_acc {
            Some(acc) => {
                let file = self.read_vec::<3>(acc, &format!("NORMAL of {label}"), Dimensions::Vec3, true)?;
                if file.len() != n {
                    return Err(self.err(format!("NORMAL of {label} has {} elements but POSITION has {n}", file.len())));
                }
                let bad = file.iter().filter(|v| !v.iter().all(|c| c.is_finite())).count();
                if bad > 0 {
                    self.repaired_normals.push((label.to_string(), bad));
                }
                file.iter().map(|v| (*normal_matrix * Vec3::from(*v)).normalize_or_zero()).collect()
            }
            None => vec![Vec3::ZERO; n],
        };
        if normals.iter().any(|v| !v.is_finite() || *v == Vec3::ZERO) {
            let generated = generate_normals(&positions, tris);
            for (v, g) in normals.iter_mut().zip(generated) {
                if !v.is_finite() || *v == Vec3::ZERO {
                    *v = g;
                }
            }
        }
        let uvs: Vec<[f32; 2]> = match uv_acc {
            Some((acc, set)) => {
                let name = format!("TEXCOORD_{set} of {label}");
                let uv = self.read_vec::<2>(acc, &name, Dimensions::Vec2, false)?;
                if uv.len() != n {
                    return Err(self.err(format!("{name} has {} elements but POSITION has {n}", uv.len())));
                }
                uv
            }
            None => vec![[0.0; 2]; n],
        };
        let base = self.positions.len();
        if base + n > u32::MAX as usize {
            return Err(self.err("the scene has more than 2^32 vertices"));
        }
        self.positions.extend(positions.iter().map(|p| p.to_array()));
        self.normals.extend(normals.iter().map(|v| v.to_array()));
        self.uvs.extend(uvs);
        Ok(base as u32)
    }

    fn finish(self) -> Result<Scene> {
        if let (Some(name), None) = (&self.ignored_ortho, &self.camera) {
            eprintln!(
                "note: {}: orthographic camera {name} ignored (only perspective cameras are used); the scene will be framed automatically",
                self.path.display()
            );
        }
        if let Some((first, _)) = self.repaired_normals.first() {
            let count: usize = self.repaired_normals.iter().map(|r| r.1).sum();
            eprintln!(
                "note: {}: {count} non-finite normals (first in {first}) replaced by normals generated from the triangles",
                self.path.display()
            );
        }
        let total: usize = self.triangles.iter().map(Vec::len).sum();
        if total == 0 {
            let count = |n: usize, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
            return Err(self.err(format!(
                "the scene contains no triangles (the file has {} and {})",
                count(self.doc.meshes().len(), "mesh", "meshes"),
                count(self.doc.nodes().len(), "node", "nodes")
            )));
        }
        if total > u32::MAX as usize {
            return Err(self.err("the scene has more than 2^32 indices"));
        }
        let mut indices = Vec::with_capacity(total);
        let mut draws = Vec::new();
        for (m, tris) in self.triangles.iter().enumerate() {
            if tris.is_empty() {
                continue;
            }
            draws.push(Draw { first_index: indices.len() as u32, index_count: tris.len() as u32, material: m as u32 });
            indices.extend_from_slice(tris);
        }
        let bounds = Aabb::from_points(&self.positions);
        let name = self.path.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
        Ok(Scene {
            name,
            positions: self.positions,
            normals: self.normals,
            uvs: self.uvs,
            indices,
            draws,
            materials: self.materials,
            textures: self.textures,
            lights: self.lights,
            camera: self.camera,
            bounds,
        })
    }
}

fn node_label(node: &gltf::Node) -> String {
    match node.name() {
        Some(n) => format!("{} ('{n}')", node.index()),
        None => node.index().to_string(),
    }
}

fn mesh_label(mesh: &gltf::Mesh, prim: usize, nprims: usize) -> String {
    let m = match mesh.name() {
        Some(n) => format!("mesh '{n}'"),
        None => format!("mesh {}", mesh.index()),
    };
    if nprims > 1 {
        format!("primitive {prim} of {m}")
    } else {
        m
    }
}

/// Smooth per-vertex normals: the sum of the (area-weighted) face normals of
/// the triangles sharing a vertex. A vertex whose sum is zero gets the face
/// normal of the first triangle using it, else +Y.
fn generate_normals(positions: &[Vec3], tris: &[u32]) -> Vec<Vec3> {
    let mut sum = vec![Vec3::ZERO; positions.len()];
    let mut first_face: Vec<Option<Vec3>> = vec![None; positions.len()];
    for t in tris.chunks_exact(3) {
        let (a, b, c) = (t[0] as usize, t[1] as usize, t[2] as usize);
        let face = (positions[b] - positions[a]).cross(positions[c] - positions[a]);
        for &v in &[a, b, c] {
            sum[v] += face;
            if first_face[v].is_none() {
                first_face[v] = Some(face);
            }
        }
    }
    sum.iter()
        .zip(first_face)
        .map(|(s, f)| {
            let n = s.normalize_or_zero();
            if n != Vec3::ZERO && n.is_finite() {
                return n;
            }
            let f = f.unwrap_or(Vec3::ZERO).normalize_or_zero();
            if f != Vec3::ZERO && f.is_finite() {
                f
            } else {
                Vec3::Y
            }
        })
        .collect()
}
