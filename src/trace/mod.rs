//! The ground truth's scene on the GPU: the BVH (bvh.rs), the triangles in
//! BVH order with what a hit needs (shading normals, texture coordinates,
//! material, vertex colours), the materials and the base-colour texels:
//! set 1, bindings 2-7 of shaders/common/bvh.glsl, the nodes and vertices as
//! uniform texel buffers (what a traversal reads at every step), the rest
//! storage buffers.
pub mod bvh;

use crate::gpu_scene::device_buffer;
use crate::scene::emitters::EmissiveTriangle;
use crate::scene::Scene;
use crate::vk::{Buffer, Gpu, Owned, Resource};
use crate::{Error, Result};
use ash::vk;
use bvh::{Bvh, BvhNode};
use std::sync::Arc;

/// Samples per pixel one frame of the ground truth adds (a frame is one
/// submission: the stopping rule is checked between frames).
pub const SAMPLES_PER_FRAME: u32 = 8;

/// Most rays one dispatch may cast (bounce and shadow rays), so that no
/// dispatch runs long enough to trip a GPU watchdog: about 10 ms on a
/// desktop GPU, seconds on lavapipe.
pub const RAYS_PER_DISPATCH: u64 = 1 << 24;

/// `TraceMaterial` of shaders/common/bvh.glsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct TraceMaterial {
    pub base_color_factor: [f32; 4],
    pub texel_offset: u32,
    pub width: u32,
    pub height: u32,
    /// Wrap s (bits 0-1), wrap t (bits 2-3), nearest magnification (bit 4).
    pub sampler_bits: u32,
    /// `Material::shader_alpha_cutoff`.
    pub alpha_cutoff: f32,
    /// The emissive texture's first texel and size (width 0: none).
    pub emissive_texel_offset: u32,
    pub emissive_width: u32,
    pub emissive_height: u32,
    /// Emitted radiance (W/(m²·sr)), × the emissive texture.
    pub emissive: [f32; 3],
    /// The sides that emit: 0 (none), 1 (the winding's front) or 2.
    pub emissive_sides: u32,
}

impl TraceMaterial {
    /// The `sampler_bits` of `sampler` (TRACE_WRAP_*, TRACE_NEAREST).
    pub fn sampler_bits(sampler: &crate::scene::Sampler) -> u32 {
        use crate::scene::Wrap;
        let wrap = |w: Wrap| match w {
            Wrap::Repeat => 0,
            Wrap::MirroredRepeat => 1,
            Wrap::ClampToEdge => 2,
        };
        wrap(sampler.wrap_s) | wrap(sampler.wrap_t) << 2 | (sampler.mag_nearest as u32) << 4
    }
}

/// `TraceEmitter` of shaders/trace.comp: one emissive triangle, an entry
/// of the alias table that chooses them by flux (`scene::emitters`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct TraceEmitter {
    /// The alias table's entry: below `threshold` this triangle, else `alias`'s.
    pub threshold: f32,
    pub alias: u32,
    /// The triangle's BVH slot (its vertices, shading and material).
    pub slot: u32,
    /// The density of a point it chooses, per m²: P(triangle) / area.
    pub area_pdf: f32,
}

/// The emissive triangles of `scene` for the trace: the alias table over
/// their fluxes, and per BVH slot the density of its points (0 for a
/// triangle that emits nothing), which a ray meeting it by the BSDF's
/// direction weighs by (multiple importance).
fn emitter_data(scene: &Scene, bvh: &Bvh) -> (Vec<TraceEmitter>, Vec<f32>, Vec<EmissiveTriangle>) {
    let triangles: Vec<_> = crate::scene::emitters::emitters(scene).into_iter().flat_map(|e| e.triangles).collect();
    let mut slot_of = vec![u32::MAX; scene.triangle_count()];
    for (slot, &t) in bvh.triangles.iter().enumerate() {
        // A triangle split over several slots: its first (each holds all of it).
        if slot_of[t as usize] == u32::MAX {
            slot_of[t as usize] = slot as u32;
        }
    }
    let weights: Vec<f64> = triangles.iter().map(|t| t.weight()).collect();
    let table = crate::scene::emitters::AliasTable::new(&weights);
    let mut emitter_of = vec![u32::MAX; scene.triangle_count()];
    for (i, t) in triangles.iter().enumerate() {
        emitter_of[t.triangle as usize] = i as u32;
    }
    let emitters = triangles
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let area_pdf = (table.probability[i] / t.area) as f32;
            TraceEmitter { threshold: table.threshold[i], alias: table.alias[i], slot: slot_of[t.triangle as usize], area_pdf }
        })
        .collect::<Vec<_>>();
    let slot_pdf =
        bvh.triangles.iter().map(|&t| emitters.get(emitter_of[t as usize] as usize).map_or(0.0, |e| e.area_pdf)).collect();
    (emitters, slot_pdf, triangles)
}

/// What a traced scene holds on the GPU, and how it was built.
pub struct TraceScene {
    pub bvh_nodes: Buffer,
    pub positions: Buffer,
    /// The nodes (two RGBA32UI texels each) and the vertices (one RGBA32F
    /// texel each) as uniform texel buffers: what bvh.glsl's traversal reads.
    pub bvh_node_texels: Owned<vk::BufferView>,
    pub position_texels: Owned<vk::BufferView>,
    pub shading: Buffer,
    pub materials: Buffer,
    pub texels: Buffer,
    pub colors: Buffer,
    /// The emissive triangles (`TraceEmitter`; one unread element where
    /// there are none) and how many there are.
    pub emitters: Buffer,
    pub emitter_count: u32,
    /// The emissive triangles the table chooses among, in its order.
    pub emissive_triangles: Vec<EmissiveTriangle>,
    /// Whether a material is alpha-masked, and whether the scene has
    /// vertex colours (`specialization`).
    pub alpha_masks: bool,
    pub vertex_colors: bool,
    pub stats: TraceStats,
    /// The scene triangle of each BVH slot.
    pub slots: Vec<u32>,
    /// The root node's box: the bounds of what the rays can hit (a sun's
    /// light rays start on a rectangle over it).
    pub root_bounds: crate::scene::Aabb,
}

#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct TraceStats {
    pub triangles: usize,
    pub triangle_slots: usize,
    pub nodes: usize,
    pub depth: usize,
    pub build_ms: f64,
    pub bytes: u64,
}

impl TraceScene {
    pub fn new(gpu: &Arc<Gpu>, scene: &Scene) -> Result<TraceScene> {
        // What needs no memory first: every triangle's shading data (64
        // bytes; a split triangle has more slots) must fit one storage
        // buffer, and the build fit what this process may use.
        let triangles = scene.triangle_count() as u64;
        let range = gpu.limits.max_storage_buffer_range as u64;
        fits(&scene.name, &[48 * triangles, 64 * triangles], range, gpu.device_local_bytes())?;
        texels_fit(&scene.name, 3 * triangles, gpu.limits.max_texel_buffer_elements as u64)?;
        crate::memory::check(
            &format!("building the ground truth's BVH over {triangles} triangles"),
            BVH_BUILD_BYTES * triangles,
        )?;
        let bvh = Bvh::build(scene)?;
        let (mut positions, mut shading, colors) = triangle_data(scene, &bvh)?;
        let (materials, texels) = material_data(scene);
        let (emitters, slot_pdf, emissive_triangles) = emitter_data(scene, &bvh);
        // The second vertex's w: the slot's emission density (bvh.glsl).
        for (slot, pdf) in slot_pdf.iter().enumerate() {
            positions[3 * slot + 1][3] = *pdf;
        }
        // A scene without triangles: one leaf of one all-zero triangle, which
        // no ray hits (its determinant is 0).
        let empty = [BvhNode { min: [0.0; 3], count: 1, max: [0.0; 3], first: 0 }];
        let nodes: &[BvhNode] = if bvh.nodes.is_empty() { &empty } else { &bvh.nodes };
        if bvh.nodes.is_empty() {
            positions = vec![[0.0; 4]; 3];
            shading = vec![[0.0; 4]; 4];
        }
        let sizes = [
            std::mem::size_of_val(nodes),
            std::mem::size_of_val(positions.as_slice()),
            std::mem::size_of_val(shading.as_slice()),
            std::mem::size_of_val(materials.as_slice()),
            std::mem::size_of_val(texels.as_slice()),
            std::mem::size_of_val(colors.as_slice()),
            std::mem::size_of_val(emitters.as_slice()),
        ];
        let sizes = sizes.map(|b| b as u64);
        let bytes = fits(&scene.name, &sizes, gpu.limits.max_storage_buffer_range as u64, gpu.device_local_bytes())?;
        let texel_limit = gpu.limits.max_texel_buffer_elements as u64;
        texels_fit(&scene.name, (positions.len() as u64).max(2 * nodes.len() as u64), texel_limit)?;
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let stats = TraceStats {
            triangles: scene.triangle_count(),
            triangle_slots: bvh.triangles.len(),
            nodes: bvh.nodes.len(),
            depth: bvh.depth(),
            build_ms: bvh.build_ms,
            bytes,
        };
        let texel_usage = usage | vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER;
        let bvh_nodes = device_buffer(gpu, "trace.bvh_nodes", texel_usage, nodes)?;
        let positions = device_buffer(gpu, "trace.triangle_positions", texel_usage, &non_empty(&positions))?;
        Ok(TraceScene {
            bvh_node_texels: texel_view(gpu, &bvh_nodes, vk::Format::R32G32B32A32_UINT, "trace.bvh_nodes.texels")?,
            position_texels: texel_view(gpu, &positions, vk::Format::R32G32B32A32_SFLOAT, "trace.triangle_positions.texels")?,
            bvh_nodes,
            positions,
            shading: device_buffer(gpu, "trace.triangle_shading", usage, &non_empty(&shading))?,
            materials: device_buffer(gpu, "trace.materials", usage, &non_empty(&materials))?,
            texels: device_buffer(gpu, "trace.texels", usage, &non_empty(&texels))?,
            // A buffer may not be empty: one element, which the shader does
            // not read (TRACE_VERTEX_COLORS is false).
            colors: device_buffer(
                gpu,
                "trace.triangle_colors",
                usage,
                if colors.is_empty() { &[[u32::MAX; 2]] } else { &colors },
            )?,
            emitter_count: emitters.len() as u32,
            emissive_triangles,
            emitters: device_buffer(gpu, "trace.emitters", usage, &non_empty(&emitters))?,
            alpha_masks: scene.materials.iter().any(|m| m.alpha_cutoff.is_some()),
            vertex_colors: !scene.colors.is_empty(),
            stats,
            slots: bvh.triangles,
            root_bounds: crate::scene::Aabb { min: glam::Vec3::from(nodes[0].min), max: glam::Vec3::from(nodes[0].max) },
        })
    }

    /// The specialization constants of shaders/common/bvh.glsl:
    /// TRACE_ALPHA_MASKS (some material is alpha-masked) and
    /// TRACE_VERTEX_COLORS (the scene has COLOR_0). A scene without either
    /// compiles their code out: on lavapipe the mask test alone, inside
    /// the traversal loop, made an opaque scene's ground truth 2.6× slower.
    pub fn specialization(&self) -> [u32; 2] {
        [self.alpha_masks as u32, self.vertex_colors as u32]
    }

    /// Bindings 2-7 of shaders/common/bvh.glsl.
    pub fn resources(&self) -> [(u32, Resource); 6] {
        [
            (2, Resource::TexelBuffer(self.bvh_node_texels.raw)),
            (3, Resource::TexelBuffer(self.position_texels.raw)),
            (4, Resource::Storage(self.shading.handle)),
            (5, Resource::Storage(self.materials.handle)),
            (6, Resource::Storage(self.texels.handle)),
            (7, Resource::Storage(self.colors.handle)),
        ]
    }
}

/// Host memory the ground truth's scene takes per triangle at its peak: the
/// BVH build (obvhs's PLOC: measured 260 bytes, 3.11 GB for 12.0M triangles
/// on lavapipe), or after it the BVH (22), the triangle data (140) and its
/// device copy (host memory on a CPU device) with one buffer's staging.
const BVH_BUILD_BYTES: u64 = 400;

/// The total of the buffers' `sizes` (bytes), or the sentence that says why
/// the scene `name` does not fit a device of storage-buffer `range` and
/// device-local `heap` (half of it at most: the frame's images need the rest).
pub fn fits(name: &str, sizes: &[u64], range: u64, heap: u64) -> Result<u64> {
    let bytes: u64 = sizes.iter().sum();
    if let Some(&largest) = sizes.iter().max().filter(|&&b| b > range) {
        return Err(Error::scene(
            name,
            format!("its ground-truth buffers need {largest} bytes in one buffer, more than the device's storage-buffer range of {range}"),
        ));
    }
    if bytes > heap / 2 {
        return Err(Error::scene(
            name,
            format!("its ground-truth scene needs {bytes} bytes of GPU memory, more than half of the device's {heap}"),
        ));
    }
    Ok(bytes)
}

/// Whether `texels` (the vertices, three per triangle slot, or the nodes,
/// two each) fit one texel buffer of the device's `limit`, or the sentence
/// that says why the scene `name` does not.
pub fn texels_fit(name: &str, texels: u64, limit: u64) -> Result<()> {
    if texels > limit {
        return Err(Error::scene(
            name,
            format!("its ground-truth BVH needs {texels} texels in one texel buffer, more than the device's limit of {limit}"),
        ));
    }
    Ok(())
}

/// What `probe` found along one ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProbeHit {
    /// The scene triangle.
    pub triangle: u32,
    pub t: f32,
    /// Linear RGBA: factor × texture (level 0) × vertex colour, unclamped.
    pub base_color: [f32; 4],
}

/// The nearest hit of each ray (origin, unit direction) through the GPU's
/// traversal (shaders/bvh_probe.comp), alpha masks included, or None. For
/// tests, which compare it with `bvh::Bvh::intersect` and with the
/// rasterised passes' albedo.
pub fn probe(gpu: &Arc<Gpu>, scene: &TraceScene, rays: &[(glam::Vec3, glam::Vec3)]) -> Result<Vec<Option<ProbeHit>>> {
    let data: Vec<u32> =
        rays.iter().flat_map(|(o, d)| [o.extend(0.0).to_array(), d.extend(0.0).to_array()]).flatten().map(f32::to_bits).collect();
    let resources: Vec<(u32, Resource)> = scene.resources().into_iter().collect();
    let n = rays.len();
    let constants = scene.specialization();
    let words = crate::passes::compute::probe(gpu, "bvh_probe", &resources, &constants, (8, 9), &data, 8 * n, n as u32)?;
    Ok(words
        .chunks_exact(8)
        .map(|h| {
            (h[0] != u32::MAX).then(|| ProbeHit {
                triangle: scene.slots[h[0] as usize],
                t: f32::from_bits(h[1]),
                base_color: [h[4], h[5], h[6], h[7]].map(f32::from_bits),
            })
        })
        .collect())
}

/// A view of the whole of `buffer` as texels of `format` (16 bytes each).
fn texel_view(gpu: &Arc<Gpu>, buffer: &Buffer, format: vk::Format, name: &str) -> Result<Owned<vk::BufferView>> {
    let info = vk::BufferViewCreateInfo::default().buffer(buffer.handle).format(format).offset(0).range(vk::WHOLE_SIZE);
    // SAFETY: the buffer was created with UNIFORM_TEXEL_BUFFER usage, its size a
    // multiple of the texel (`texels_fit` checked the count against the limit).
    let view = unsafe { gpu.device.create_buffer_view(&info, None) }?;
    Ok(Owned::new(gpu, view, name, crate::vk::owned::destroy_buffer_view))
}

/// A buffer may not be empty: one zeroed element stands in.
fn non_empty<T: bytemuck::Pod + bytemuck::Zeroable>(v: &[T]) -> std::borrow::Cow<'_, [T]> {
    if v.is_empty() {
        std::borrow::Cow::Owned(vec![T::zeroed()])
    } else {
        std::borrow::Cow::Borrowed(v)
    }
}

/// Per BVH slot: the three vertices (vec4 each; the first's w is 1 for an
/// alpha-masked material), the shading data (normal + u at each vertex,
/// then v0, v1, v2 and the material's bits), and the vertex colours (two
/// words each; none where the scene has none).
type TriangleData = (Vec<[f32; 4]>, Vec<[f32; 4]>, Vec<[u32; 2]>);

fn triangle_data(scene: &Scene, bvh: &Bvh) -> Result<TriangleData> {
    let what = "the ground truth's triangle data";
    let mut material_of = crate::memory::try_filled(scene.triangle_count(), 0u32, what)?;
    for d in &scene.draws {
        for t in d.first_index / 3..(d.first_index + d.index_count) / 3 {
            material_of[t as usize] = d.material;
        }
    }
    let slots = bvh.triangles.len();
    let mut positions = crate::memory::try_vec(3 * slots, what)?;
    let mut shading = crate::memory::try_vec(4 * slots, what)?;
    let mut colors = crate::memory::try_vec(if scene.colors.is_empty() { 0 } else { 3 * slots }, what)?;
    for &tri in &bvh.triangles {
        let idx = &scene.indices[3 * tri as usize..3 * tri as usize + 3];
        let material = material_of[tri as usize];
        let masked = scene.materials[material as usize].alpha_cutoff.is_some();
        let mut vs = [0.0f32; 3];
        for (k, &i) in idx.iter().enumerate() {
            let [x, y, z] = scene.positions[i as usize];
            positions.push([x, y, z, if k == 0 && masked { 1.0 } else { 0.0 }]);
            if let Some(&[r, g, b, a]) = scene.colors.get(i as usize) {
                // packUnorm2x16's layout: the first component in the low half.
                colors.push([r as u32 | (g as u32) << 16, b as u32 | (a as u32) << 16]);
            }
            let [nx, ny, nz] = scene.normals[i as usize];
            let [u, v] = scene.uvs[i as usize];
            shading.push([nx, ny, nz, u]);
            vs[k] = v;
        }
        shading.push([vs[0], vs[1], vs[2], f32::from_bits(material)]);
    }
    Ok((positions, shading, colors))
}

/// The materials, and every texture's RGBA8 texels one after another.
fn material_data(scene: &Scene) -> (Vec<TraceMaterial>, Vec<u32>) {
    let mut offsets = Vec::with_capacity(scene.textures.len());
    let mut texels: Vec<u32> = Vec::new();
    for t in &scene.textures {
        offsets.push(texels.len() as u32);
        texels.extend(t.rgba8.chunks_exact(4).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])));
    }
    let materials = scene
        .materials
        .iter()
        .map(|m| {
            let texture = m.base_color_texture.map(|i| (offsets[i as usize], &scene.textures[i as usize]));
            let emissive = m.emissive_texture.map(|i| (offsets[i as usize], &scene.textures[i as usize]));
            TraceMaterial {
                base_color_factor: m.base_color_factor,
                texel_offset: texture.map_or(0, |(o, _)| o),
                width: texture.map_or(0, |(_, t)| t.width),
                height: texture.map_or(0, |(_, t)| t.height),
                sampler_bits: TraceMaterial::sampler_bits(&m.sampler),
                alpha_cutoff: m.shader_alpha_cutoff(),
                emissive_texel_offset: emissive.map_or(0, |(o, _)| o),
                emissive_width: emissive.map_or(0, |(_, t)| t.width),
                emissive_height: emissive.map_or(0, |(_, t)| t.height),
                emissive: m.emissive,
                emissive_sides: if m.is_emissive() { m.emitting_sides() } else { 0 },
            }
        })
        .collect();
    (materials, texels)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scene_too_large_for_the_device_is_one_sentence() {
        assert_eq!(fits("s.gltf", &[10, 20], 100, 1000).unwrap(), 30);
        let range = fits("big.gltf", &[200, 20], 100, 10_000).unwrap_err().to_string();
        assert!(range.contains("big.gltf") && range.contains("200 bytes") && range.contains("range of 100"), "{range}");
        let texels = texels_fit("big.gltf", 301, 300).unwrap_err().to_string();
        assert!(texels.contains("big.gltf") && texels.contains("301 texels") && texels.contains("limit of 300"), "{texels}");
        assert!(texels_fit("s.gltf", 300, 300).is_ok());
        let heap = fits("big.gltf", &[90, 90, 90], 100, 500).unwrap_err().to_string();
        assert!(heap.contains("big.gltf") && heap.contains("270 bytes") && !heap.contains('\n'), "{heap}");
    }
}
