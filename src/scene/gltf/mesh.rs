//! Meshes and primitives: triangle lists (strips and fans unrolled, winding
//! flipped under mirroring), world-space vertices and generated normals.
use super::Loader;
use crate::memory;
use crate::Result;
use glam::{Mat3, Mat4, Vec3};
use gltf::accessor::Dimensions;
use gltf::mesh::{Mode, Semantic};
use std::collections::HashMap;

/// A primitive's size as its accessors declare it.
#[derive(Clone, Copy)]
pub(super) struct PrimitiveShape {
    /// Vertices it adds (none when it has no triangles).
    pub vertices: usize,
    /// Indices of its triangle list (strips and fans unrolled).
    pub indices: usize,
    pub colored: bool,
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

/// What a primitive's vertices are made of, so that primitives of one mesh
/// instance made of the same share their vertices.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
struct VertexKey {
    position: usize,
    normal: usize,
    uv: Option<usize>,
    /// The bits of the texture transform baked into the uvs.
    uv_transform: Option<[u32; 6]>,
    color: Option<usize>,
}

/// The accessors a primitive's vertices are read from.
struct VertexSources<'a, 'b> {
    position: &'a gltf::Accessor<'b>,
    normal: Option<&'a gltf::Accessor<'b>>,
    /// The base colour texture's set, and its index.
    uv: Option<(&'a gltf::Accessor<'b>, u32)>,
    /// KHR_texture_transform as (a, b, c, d, e, f): u' = a·u + b·v + e,
    /// v' = c·u + d·v + f.
    uv_transform: Option<[f32; 6]>,
    color: Option<&'a gltf::Accessor<'b>>,
}

impl Loader<'_> {
    pub(super) fn add_mesh(&mut self, mesh: &gltf::Mesh, world: &Mat4) -> Result<()> {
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

    /// What a primitive holds, from its accessors' declarations and
    /// checked without reading anything (check_memory sums it over every
    /// instance before any buffer is read, so these checks come first).
    pub(super) fn primitive_shape(&self, prim: &gltf::Primitive, label: &str) -> Result<PrimitiveShape> {
        let mode = prim.mode();
        if matches!(mode, Mode::Points | Mode::Lines | Mode::LineLoop | Mode::LineStrip) {
            return Err(
                self.err(format!("unsupported primitive mode {} in {label} (only triangles are rendered)", mode_name(mode)))
            );
        }
        let pos_acc = prim.get(&Semantic::Positions).ok_or_else(|| self.err(format!("{label} has no POSITION attribute")))?;
        let n = pos_acc.count();
        let listed = prim.indices().map_or(n, |a| a.count());
        let indices = match mode {
            Mode::Triangles => {
                if !listed.is_multiple_of(3) {
                    let what = if prim.indices().is_some() { "indices" } else { "vertices (no indices)" };
                    return Err(self.err(format!("{label} has {listed} {what}, which is not a multiple of 3 for TRIANGLES")));
                }
                listed
            }
            _ => 3 * listed.saturating_sub(2),
        };
        if let Some(acc) = prim.indices() {
            self.index_layout(&acc, &format!("indices of {label}"))?;
        }
        self.accessor_layout(&pos_acc, &format!("POSITION of {label}"), &[Dimensions::Vec3])?;
        let (uv_set, _) = self.base_color_coordinates(&prim.material())?;
        let color = prim.get(&Semantic::Colors(0));
        let others = [
            (prim.get(&Semantic::Normals), "NORMAL".to_string(), &[Dimensions::Vec3][..]),
            (prim.get(&Semantic::TexCoords(uv_set)), format!("TEXCOORD_{uv_set}"), &[Dimensions::Vec2][..]),
            (color.clone(), "COLOR_0".to_string(), &[Dimensions::Vec3, Dimensions::Vec4][..]),
        ];
        for (acc, name, dims) in others {
            let Some(acc) = acc else { continue };
            if name == "COLOR_0" {
                self.check_color(&acc, &format!("COLOR_0 of {label}"))?;
            }
            let layout = self.accessor_layout(&acc, &format!("{name} of {label}"), dims)?;
            if layout.count != n {
                return Err(self.err(format!("{name} of {label} has {} elements but POSITION has {n}", layout.count)));
            }
        }
        Ok(PrimitiveShape { vertices: if indices == 0 { 0 } else { n }, indices, colored: color.is_some() })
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
        let shape = self.primitive_shape(prim, label)?;
        if shape.indices == 0 {
            return Ok(());
        }
        let mode = prim.mode();
        let pos_acc = prim.get(&Semantic::Positions).expect("primitive_shape checked POSITION");
        let material = prim.material();
        let (uv_set, uv_transform) = self.base_color_coordinates(&material)?;
        let normal_acc = prim.get(&Semantic::Normals);
        let uv_acc = prim.get(&Semantic::TexCoords(uv_set));
        let color_acc = prim.get(&Semantic::Colors(0));
        if prim.morph_targets().len() > 0 {
            self.note_once("morph targets ignored: the base shape is rendered, without the mesh's default weights".to_string());
        }

        let n = pos_acc.count();
        let what = format!("indices of {label}");
        let raw = match prim.indices() {
            Some(acc) => self.read_indices(&acc, &what)?,
            None => memory::try_collect(n, 0..n as u32, &what).map_err(self.refused())?,
        };
        if let Some(&bad) = raw.iter().find(|&&v| v as usize >= n) {
            return Err(self.err(format!("index {bad} is out of range for {n} vertices in {label}")));
        }
        let triangles = 0..raw.len().saturating_sub(2);
        let mut tris: Vec<u32> = match mode {
            Mode::Triangles => Ok(raw),
            Mode::TriangleStrip => {
                let strip = |i: usize| {
                    if i.is_multiple_of(2) {
                        [raw[i], raw[i + 1], raw[i + 2]]
                    } else {
                        [raw[i], raw[i + 2], raw[i + 1]]
                    }
                };
                memory::try_collect(shape.indices, triangles.flat_map(strip), &what)
            }
            Mode::TriangleFan => {
                memory::try_collect(shape.indices, triangles.flat_map(|i| [raw[i + 1], raw[i + 2], raw[0]]), &what)
            }
            _ => unreachable!("primitive_shape rejects non-triangle modes"),
        }
        .map_err(self.refused())?;
        if tris.is_empty() {
            return Ok(());
        }
        if flip {
            for t in tris.chunks_exact_mut(3) {
                t.swap(1, 2);
            }
        }

        // Vertices: shared with an earlier primitive of this instance when it
        // reads the same accessors with the same texture transform (its
        // normals do not depend on triangles).
        let key = normal_acc.as_ref().map(|na| VertexKey {
            position: pos_acc.index(),
            normal: na.index(),
            uv: uv_acc.as_ref().map(|a| a.index()),
            uv_transform: uv_transform.map(|t| t.map(f32::to_bits)),
            color: color_acc.as_ref().map(|a| a.index()),
        });
        let base = match key.and_then(|k| shared.get(&k).copied()) {
            Some((base, count)) => {
                debug_assert_eq!(count, n);
                base
            }
            None => {
                let sources = VertexSources {
                    position: &pos_acc,
                    normal: normal_acc.as_ref(),
                    uv: uv_acc.as_ref().map(|a| (a, uv_set)),
                    uv_transform,
                    color: color_acc.as_ref(),
                };
                let base = self.add_vertices(&sources, label, world, normal_matrix, &tris)?;
                if let Some(k) = key {
                    shared.insert(k, (base, n));
                }
                base
            }
        };
        let m = self.material_index(&material)? as usize;
        if self.triangles[m].capacity() == 0 {
            // All of this material's indices, as check_memory counted them.
            let expected = self.expected_indices.get(&material.index()).copied().unwrap_or(0).max(tris.len());
            self.triangles[m] = memory::try_vec(expected, "the scene's triangles").map_err(self.refused())?;
        }
        memory::try_reserve(&mut self.triangles[m], tris.len(), "the scene's triangles").map_err(self.refused())?;
        self.triangles[m].extend(tris.iter().map(|&i| i + base));
        Ok(())
    }

    /// Appends a primitive's vertices in world space and returns the index
    /// of the first. `tris` (local indices, final winding) are used to
    /// generate normals where the file has none or a degenerate one.
    fn add_vertices(
        &mut self,
        sources: &VertexSources,
        label: &str,
        world: &Mat4,
        normal_matrix: &Mat3,
        tris: &[u32],
    ) -> Result<u32> {
        let local = self.read_vec::<3>(sources.position, &format!("POSITION of {label}"), Dimensions::Vec3, false)?;
        let n = local.len();
        let refused = self.refused();
        let positions = memory::try_collect(n, local.iter().map(|p| world.transform_point3(Vec3::from(*p))), label);
        let positions: Vec<Vec3> = positions.map_err(refused)?;
        if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
            return Err(self.err(format!("vertex {i} of {label} is not finite once transformed to world space")));
        }
        if let Some(i) = positions.iter().position(|p| p.abs().max_element() > crate::scene::MAX_COORDINATE) {
            return Err(self.err(format!(
                "vertex {i} of {label} lies at {} once its nodes' transforms (scale, translation or matrix) are applied, \
                 beyond the ±{:e} m vplab holds (squared distances and areas would overflow)",
                positions[i],
                crate::scene::MAX_COORDINATE
            )));
        }
        let mut normals: Vec<Vec3> = match sources.normal {
            Some(acc) => {
                let file = self.read_vec::<3>(acc, &format!("NORMAL of {label}"), Dimensions::Vec3, true)?;
                let bad = file.iter().filter(|v| !v.iter().all(|c| c.is_finite())).count();
                if bad > 0 {
                    self.repaired_normals.push((label.to_string(), bad));
                }
                memory::try_collect(n, file.iter().map(|v| (*normal_matrix * Vec3::from(*v)).normalize_or_zero()), label)
                    .map_err(refused)?
            }
            None => memory::try_filled(n, Vec3::ZERO, label).map_err(refused)?,
        };
        if normals.iter().any(|v| !v.is_finite() || *v == Vec3::ZERO) {
            let generated = generate_normals(&positions, tris).map_err(refused)?;
            for (v, g) in normals.iter_mut().zip(generated) {
                if !v.is_finite() || *v == Vec3::ZERO {
                    *v = g;
                }
            }
        }
        let mut uvs: Vec<[f32; 2]> = match sources.uv {
            Some((acc, set)) => {
                let name = format!("TEXCOORD_{set} of {label}");
                self.read_vec::<2>(acc, &name, Dimensions::Vec2, false)?
            }
            None => memory::try_filled(n, [0.0; 2], label).map_err(refused)?,
        };
        if let Some([a, b, c, d, e, f]) = sources.uv_transform {
            for uv in &mut uvs {
                let [u, v] = *uv;
                *uv = [a * u + b * v + e, c * u + d * v + f];
            }
            if let Some(i) = uvs.iter().position(|uv| !(uv[0].is_finite() && uv[1].is_finite())) {
                return Err(self.err(format!(
                    "texture coordinate {i} of {label} overflows once its material's KHR_texture_transform is applied"
                )));
            }
        }
        let colors = match sources.color {
            Some(acc) => Some(self.read_colors(acc, label)?),
            None => None,
        };
        let base = self.positions.len();
        if base + n > u32::MAX as usize {
            return Err(self.err("the scene has more than 2^32 vertices"));
        }
        const WHITE: [u16; 4] = [u16::MAX; 4];
        let vertices = "the scene's vertices";
        match colors {
            Some(colors) => {
                // The first coloured primitive: the vertices before it are white.
                if self.colors.is_empty() {
                    self.colors = memory::try_vec(self.expected_vertices.max(base + n), vertices).map_err(refused)?;
                    self.colors.resize(base, WHITE);
                }
                memory::try_reserve(&mut self.colors, n, vertices).map_err(refused)?;
                self.colors.extend(colors);
            }
            None if !self.colors.is_empty() => {
                memory::try_reserve(&mut self.colors, n, vertices).map_err(refused)?;
                self.colors.resize(base + n, WHITE)
            }
            None => {}
        }
        memory::try_reserve(&mut self.positions, n, vertices).map_err(refused)?;
        memory::try_reserve(&mut self.normals, n, vertices).map_err(refused)?;
        memory::try_reserve(&mut self.uvs, n, vertices).map_err(refused)?;
        self.positions.extend(positions.iter().map(|p| p.to_array()));
        self.normals.extend(normals.iter().map(|v| v.to_array()));
        self.uvs.extend(uvs);
        Ok(base as u32)
    }

    /// COLOR_0 as linear RGBA in 16-bit unorm (alpha 1 for VEC3). glTF
    /// allows floats and normalized unsigned bytes or shorts; floats
    /// outside [0, 1] are clamped, with a note.
    fn read_colors(&mut self, acc: &gltf::Accessor, label: &str) -> Result<Vec<[u16; 4]>> {
        let name = format!("COLOR_0 of {label}");
        self.check_color(acc, &name)?;
        let rgba: Vec<[f32; 4]> = match acc.dimensions() {
            Dimensions::Vec3 => {
                let rgb = self.read_vec::<3>(acc, &name, Dimensions::Vec3, false)?;
                memory::try_collect(rgb.len(), rgb.into_iter().map(|[r, g, b]| [r, g, b, 1.0]), &name).map_err(self.refused())?
            }
            _ => self.read_vec::<4>(acc, &name, Dimensions::Vec4, false)?,
        };
        let outside = rgba.iter().flatten().filter(|c| !(0.0..=1.0).contains(*c)).count();
        if outside > 0 {
            self.notes.push(format!("{outside} components of {name} lie outside [0, 1] and were clamped"));
        }
        let unorm = rgba.iter().map(|c| c.map(|v| (v.clamp(0.0, 1.0) * 65535.0).round() as u16));
        memory::try_collect(rgba.len(), unorm, &name).map_err(self.refused())
    }

    /// COLOR_0's component type and type, as glTF allows them.
    fn check_color(&self, acc: &gltf::Accessor, name: &str) -> Result<()> {
        use gltf::accessor::DataType;
        let integer = matches!(acc.data_type(), DataType::U8 | DataType::U16);
        if !(acc.data_type() == DataType::F32 || integer && acc.normalized()) {
            return Err(self.err(format!(
                "accessor {} ({name}) has component type {:?}{}; glTF allows floats or normalized unsigned bytes or shorts",
                acc.index(),
                acc.data_type(),
                if acc.normalized() { " (normalized)" } else { "" }
            )));
        }
        match acc.dimensions() {
            Dimensions::Vec3 | Dimensions::Vec4 => Ok(()),
            d => {
                let d = super::accessor::dims_name(d);
                Err(self.err(format!("accessor {} ({name}) has type {d}; glTF allows VEC3 or VEC4", acc.index())))
            }
        }
    }
}

pub(super) fn mesh_label(mesh: &gltf::Mesh, prim: usize, nprims: usize) -> String {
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
fn generate_normals(positions: &[Vec3], tris: &[u32]) -> Result<Vec<Vec3>, memory::Refused> {
    let what = "generated normals";
    let mut sum = memory::try_filled(positions.len(), Vec3::ZERO, what)?;
    let mut first_face: Vec<Option<Vec3>> = memory::try_filled(positions.len(), None, what)?;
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
    let normals = sum.iter().zip(first_face).map(|(s, f)| {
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
    });
    memory::try_collect(positions.len(), normals, what)
}
