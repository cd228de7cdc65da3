//! `vpl_select`: the N VPLs of SII, chosen on the GPU each frame from the
//! RSM (shaders/vpl_hierarchy.comp, shaders/vpl_select.comp).
//!
//! The RSM is seen as one atlas, its layers stacked one under the other
//! (W × H·L texels). The input is a regular grid of N cells over [0,1)²
//! (`grid_points`, constant, uploaded once, in the order interleaving's
//! subsets need; the identity otherwise). `grid` takes the atlas texel
//! under each cell's centre; `importance` warps the centre through a
//! hierarchy of the flux (largest channel), built on the GPU, so that each
//! texel is chosen with probability proportional to its flux. Each VPL
//! carries the weight that makes Σ w_i E_{p_i} a consistent estimate of the
//! exhaustive sum (`grid`: the cell's area in texels; `importance`: m_i / pmf).
//! The chosen texels' atlas coordinates go to a 1D texture (`vpl.positions`,
//! R16G16_SFLOAT as the thesis does, or R32G32_SFLOAT), the weights and the
//! total flux to a storage buffer (`vpl.weights`).
use super::compute::ComputePass;
use super::rsm::RsmImages;
use super::Samplers;
use crate::domain::{PositionFormat, VplSampling};
use crate::gpu_types::{HierarchyPush, SelectPush};
use crate::vk::{memory_barrier, Access, Buffer, Gpu, Image, ImageDesc, Resource, SetLayout};
use crate::Result;
use ash::vk;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// The regular grid of `count` cells over [0,1)² for an atlas of aspect
/// `atlas`: rows of nearly equal counts (the row count chosen so cells are
/// nearly square in texels), each cell as (u, v, measure, 0) with a point
/// of it and its area. The measures sum to 1. Without `jitter` the point is
/// the cell's centre (with one cell per texel, the texel's centre); with a
/// seed it is uniform in the cell (stratified sampling), so that a VPL's
/// texel is a random variable whose mean weighted irradiance is its cell's
/// share of the exhaustive sum: the estimate is unbiased over seeds, which
/// the centres (a fixed quadrature) are not.
pub fn grid_points(count: u32, atlas: (u32, u32), jitter: Option<u64>) -> Vec<[f32; 4]> {
    let mut rng = jitter.map(|seed| crate::sampling::SplitMix64(seed ^ 0x6A17_7E12_5EED_0000));
    let mut offset = move || rng.as_mut().map_or(0.5, |r| r.next_f64());
    let n = count.max(1) as u64;
    let rows = ((n as f64 * atlas.1 as f64 / atlas.0 as f64).sqrt().round() as u64).clamp(1, n);
    let mut points = Vec::with_capacity(n as usize);
    for r in 0..rows {
        let (begin, end) = (r * n / rows, (r + 1) * n / rows);
        let columns = end - begin;
        for c in 0..columns {
            // Below 1 in f32 too (a point on the far edge would leave the cell).
            let u = ((c as f64 + offset()) / columns as f64).min(1.0 - f32::EPSILON as f64 / 2.0);
            let v = ((r as f64 + offset()) / rows as f64).min(1.0 - f32::EPSILON as f64 / 2.0);
            points.push([u as f32, v as f32, (1.0 / (rows * columns) as f64) as f32, 0.0]);
        }
    }
    points
}

/// SII's N grid cells (as `grid_points`) for lights sharing the VPLs by
/// `counts` (`labels`: each slot's light, `lights::deal`) whose layers
/// are `layers` (first, count) of an RSM of `rsm` = (width, height, every
/// layer). Importance sampling (or one light) warps one grid over the
/// whole atlas; grid sampling lays light i's n_i cells over its own
/// layers (its band of the atlas), each cell's measure its area in the
/// whole atlas, so that each VPL's weight (measure × texels) is its own
/// light's texels over n_i.
pub fn grid_cells(
    sampling: VplSampling,
    counts: &[u32],
    labels: &[u32],
    layers: &[(u32, u32)],
    rsm: (u32, u32, u32),
    jitter: Option<u64>,
) -> Vec<[f32; 4]> {
    let (w, h, total) = rsm;
    let n: u32 = counts.iter().sum();
    if counts.len() == 1 || sampling == VplSampling::Importance {
        return grid_points(n, (w, h * total), jitter);
    }
    let mut grids: Vec<std::vec::IntoIter<[f32; 4]>> = counts
        .iter()
        .zip(layers)
        .enumerate()
        .map(|(i, (&c, &(first, count)))| {
            let own = grid_points(c, (w, h * count), jitter.map(|s| s ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)));
            let band = count as f64 / total as f64;
            let cells: Vec<[f32; 4]> = own
                .iter()
                .take(c as usize)
                .map(|p| {
                    let v = ((first as f64 + p[1] as f64 * count as f64) / total as f64).min(1.0 - f32::EPSILON as f64 / 2.0);
                    [p[0], v as f32, (p[2] as f64 * band) as f32, 0.0]
                })
                .collect();
            cells.into_iter()
        })
        .collect();
    labels.iter().map(|&l| grids[l as usize].next().expect("a cell per slot of its light")).collect()
}

/// The RSM texels (s, t, layer) of VPL positions read back from the
/// positions texture (`format`: R16G16_SFLOAT or R32G32_SFLOAT atlas
/// coordinates) for an RSM of `rsm` = (width, height, layers): the CPU twin
/// of shaders/common/sii.glsl's `vpl_atlas_texel`, beside the pass that
/// writes the texture.
pub fn decode_positions(bytes: &[u8], format: vk::Format, rsm: (u32, u32, u32)) -> Vec<[u32; 3]> {
    let (w, h, layers) = rsm;
    let uv: Vec<[f32; 2]> = match format {
        vk::Format::R16G16_SFLOAT => bytes
            .chunks_exact(4)
            .map(|p| [half::f16::from_le_bytes([p[0], p[1]]).to_f32(), half::f16::from_le_bytes([p[2], p[3]]).to_f32()])
            .collect(),
        _ => bytes
            .chunks_exact(8)
            .map(|p| [f32::from_le_bytes([p[0], p[1], p[2], p[3]]), f32::from_le_bytes([p[4], p[5], p[6], p[7]])])
            .collect(),
    };
    uv.iter()
        .map(|&[u, v]| {
            let s = ((u * w as f32) as u32).min(w - 1);
            let row = ((v * (h * layers) as f32) as u32).min(h * layers - 1);
            [s, row % h, row / h]
        })
        .collect()
}

/// Levels of the flux hierarchy of an atlas (level 0 to the 1×1 root).
pub fn hierarchy_levels(atlas: (u32, u32)) -> Vec<(u32, u32)> {
    let mut levels = vec![atlas];
    while *levels.last().unwrap() != (1, 1) {
        let (w, h) = *levels.last().unwrap();
        levels.push((w.div_ceil(2), h.div_ceil(2)));
    }
    levels
}

pub struct VplSelectPass {
    hierarchy_pass: ComputePass,
    select_pass: ComputePass,
    _hierarchy: Buffer,
    _grid: Buffer,
    /// Header (total flux) and one weight per VPL, read by `splat` and the upsample.
    pub weights: Buffer,
    staging: Buffer,
    /// Atlas coordinates of each VPL's texel (`vpl.positions`).
    pub positions: Image,
    levels: Vec<(u32, u32)>,
    atlas: (u32, u32),
    layer_height: u32,
    push: SelectPush,
}

impl VplSelectPass {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        gpu: &Arc<Gpu>,
        frame_layout: &SetLayout,
        samplers: &Samplers,
        rsm: &RsmImages,
        grid: &[[f32; 4]],
        sampling: VplSampling,
        format: PositionFormat,
    ) -> Result<Self> {
        let count = grid.len() as u32;
        let d = &rsm.flux.desc;
        let atlas = (d.width, d.height * d.layers);
        let half = format.half_for(atlas)?;
        let levels = hierarchy_levels(atlas);
        let nodes: u64 = levels.iter().map(|&(w, h)| w as u64 * h as u64).sum();
        let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let hierarchy = Buffer::new(gpu, "vpl.flux_hierarchy", 4 * nodes, storage, MemoryLocation::GpuOnly)?;
        let grid = Buffer::with_data(gpu, "vpl.grid", storage, grid)?;
        let weights = Buffer::new(
            gpu,
            "vpl.weights",
            4 * (count as u64 + 1),
            storage | vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::GpuOnly,
        )?;
        let texel_bytes = if half { 4 } else { 8 };
        let staging = Buffer::new(
            gpu,
            "vpl.positions_staging",
            texel_bytes * count as u64,
            storage | vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::GpuOnly,
        )?;
        let precision = if half { super::Precision::F16 } else { super::Precision::F32 };
        let positions = Image::new(
            gpu,
            "vpl.positions",
            ImageDesc::new_1d(
                precision.rg(),
                count,
                vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::TRANSFER_SRC,
            ),
        )?;
        let hierarchy_pass = ComputePass::new(
            gpu,
            "vpl_hierarchy",
            "vpl_hierarchy.comp",
            frame_layout,
            &[(4, Resource::Sampled(rsm.flux.view, samplers.nearest.raw)), (10, Resource::Storage(hierarchy.handle))],
            std::mem::size_of::<HierarchyPush>() as u32,
        )?;
        let select_pass = ComputePass::new(
            gpu,
            "vpl_select",
            "vpl_select.comp",
            frame_layout,
            &[
                (9, Resource::Storage(weights.handle)),
                (10, Resource::Storage(hierarchy.handle)),
                (11, Resource::Storage(grid.handle)),
                (12, Resource::Storage(staging.handle)),
            ],
            std::mem::size_of::<SelectPush>() as u32,
        )?;
        let push = SelectPush {
            atlas: [atlas.0, atlas.1],
            count,
            top: levels.len() as u32 - 1,
            importance: (sampling == VplSampling::Importance) as u32,
            half_positions: half as u32,
            _pad: [0; 2],
        };
        Ok(VplSelectPass {
            hierarchy_pass,
            select_pass,
            _hierarchy: hierarchy,
            _grid: grid,
            weights,
            staging,
            positions,
            levels,
            atlas,
            layer_height: d.height,
            push,
        })
    }

    /// Whether the positions are R16G16_SFLOAT.
    pub fn half_positions(&self) -> bool {
        self.push.half_positions != 0
    }

    /// Records the hierarchy, the selection and the copy into the positions
    /// texture; the RSM's flux must be `SampledCompute` and the positions
    /// `TransferDst` already.
    pub fn record(&self, gpu: &Gpu, cb: vk::CommandBuffer, frame_set: vk::DescriptorSet) {
        use vk::{AccessFlags as A, PipelineStageFlags as S};
        let dev = &gpu.device;
        // The previous frame's splats, upsample and copy read what this overwrites.
        memory_barrier(
            dev,
            cb,
            (S::VERTEX_SHADER | S::COMPUTE_SHADER | S::TRANSFER, A::SHADER_READ | A::TRANSFER_READ),
            (S::COMPUTE_SHADER, A::SHADER_WRITE),
        );
        let compute_raw = (S::COMPUTE_SHADER, A::SHADER_WRITE);
        let compute_read = (S::COMPUTE_SHADER, A::SHADER_READ | A::SHADER_WRITE);
        self.hierarchy_pass.bind(gpu, cb, frame_set);
        for (level, &(w, h)) in self.levels.iter().enumerate() {
            if level > 0 {
                memory_barrier(dev, cb, compute_raw, compute_read);
            }
            let push =
                HierarchyPush { atlas: [self.atlas.0, self.atlas.1], layer_height: self.layer_height, level: level as u32 };
            self.hierarchy_pass.pipeline.push(gpu, cb, &push);
            self.hierarchy_pass.dispatch_2d(gpu, cb, w, h);
        }
        memory_barrier(dev, cb, compute_raw, compute_read);
        self.select_pass.bind(gpu, cb, frame_set);
        self.select_pass.pipeline.push(gpu, cb, &self.push);
        // SAFETY: `cb` is recording outside a render pass; one invocation per VPL.
        unsafe { dev.cmd_dispatch(cb, self.push.count.div_ceil(64), 1, 1) };
        memory_barrier(
            dev,
            cb,
            compute_raw,
            (S::TRANSFER | S::VERTEX_SHADER | S::COMPUTE_SHADER, A::TRANSFER_READ | A::SHADER_READ),
        );
        // The positions texture is in TRANSFER_DST_OPTIMAL (the stage's declared access).
        self.positions.copy_from(cb, &self.staging);
    }

    /// The image accesses `record` needs.
    pub fn accesses<'a>(&'a self, rsm: &'a RsmImages) -> [(&'a Image, Access); 2] {
        [(&rsm.flux, Access::SampledCompute), (&self.positions, Access::TransferDst)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_cells_partition_the_square() {
        for (count, atlas) in [(1, (8, 8)), (7, (16, 4)), (768, (1280, 768)), (1000, (64, 384)), (4096, (64, 64))] {
            let g = grid_points(count, atlas, None);
            assert_eq!(g.len(), count as usize);
            let total: f64 = g.iter().map(|p| p[2] as f64).sum();
            assert!((total - 1.0).abs() < 1e-5, "{count} {atlas:?}: measures sum to {total}");
            assert!(g.iter().all(|p| (0.0..1.0).contains(&p[0]) && (0.0..1.0).contains(&p[1]) && p[2] > 0.0));
        }
        // One cell per texel: the cells are the texels, centre on centre.
        let g = grid_points(64 * 48, (64, 48), None);
        for (i, p) in g.iter().enumerate() {
            let (s, t) = ((i % 64) as f32, (i / 64) as f32);
            assert_eq!([p[0], p[1]], [(s + 0.5) / 64.0, (t + 0.5) / 48.0]);
        }
    }

    #[test]
    fn jittered_points_stay_in_their_cells_and_cover_them() {
        // 1000 points in 1000 cells of a 64x384 atlas, for 64 seeds: each
        // seed's point lies in the cell of its centre, and over the seeds the
        // points spread over the cell (mean near the centre, both halves hit).
        let (count, atlas) = (1000, (64, 384));
        let centres = grid_points(count, atlas, None);
        let rows = (count as f64 * atlas.1 as f64 / atlas.0 as f64).sqrt().round();
        let mut mean = vec![[0.0f64; 2]; count as usize];
        let mut upper = vec![0u32; count as usize];
        for seed in 0..64 {
            let g = grid_points(count, atlas, Some(seed));
            for (i, (p, c)) in g.iter().zip(&centres).enumerate() {
                assert_eq!(p[2], c[2]);
                assert!((p[1] - c[1]).abs() as f64 <= 0.5 / rows + 1e-6, "seed {seed} cell {i}: {p:?} vs {c:?}");
                assert!((0.0..1.0).contains(&p[0]) && (0.0..1.0).contains(&p[1]));
                mean[i][0] += (p[0] - c[0]) as f64 / 64.0;
                mean[i][1] += (p[1] - c[1]) as f64 / 64.0;
                upper[i] += (p[1] > c[1]) as u32;
            }
        }
        assert!(mean.iter().all(|m| m[0].abs() < 0.25 / 10.0 && m[1].abs() < 0.25 / rows), "jitter is off-centre");
        assert!(upper.iter().all(|&u| (8..=56).contains(&u)), "jitter does not spread over the cell");
        assert_ne!(grid_points(count, atlas, Some(1)), grid_points(count, atlas, Some(2)));
    }

    #[test]
    fn hierarchy_halves_to_a_root() {
        assert_eq!(hierarchy_levels((5, 3)), vec![(5, 3), (3, 2), (2, 1), (1, 1)]);
        assert_eq!(hierarchy_levels((1, 1)), vec![(1, 1)]);
        assert_eq!(hierarchy_levels((1280, 4608)).len(), 14);
    }

    #[test]
    fn half_positions_only_where_they_address_every_texel() {
        assert!(PositionFormat::Auto.half_for((1280, 768)).unwrap());
        assert!(!PositionFormat::Auto.half_for((1280, 4608)).unwrap());
        assert!(PositionFormat::F16.half_for((1280, 4608)).is_err());
        assert!(!PositionFormat::F32.half_for((16, 16)).unwrap());
        // Every texel of a 2048-texel side holds a half float that decodes
        // to it (the shader picks the nearest such value to the centre).
        for n in [2048u32, 1280, 1000, 3] {
            for i in 0..n {
                let lo = i as f32 / n as f32;
                let hi = (i + 1) as f32 / n as f32;
                let c = half::f16::from_f32((i as f32 + 0.5) / n as f32);
                let found = [c, half::f16::from_bits(c.to_bits() - 1), half::f16::from_bits(c.to_bits() + 1)]
                    .iter()
                    .any(|h| (h.to_f32() * n as f32).floor() as u32 == i && h.to_f32() >= lo && h.to_f32() < hi);
                assert!(found, "texel {i} of {n}");
            }
        }
    }

    #[test]
    fn decoded_positions_are_the_texels_they_centre_on() {
        // An RSM of 5x3 texels in 2 layers: atlas rows 0-2 are layer 0, 3-5 layer 1.
        let (w, h, layers) = (5u32, 3u32, 2u32);
        let mut texels = Vec::new();
        let mut f32_bytes = Vec::new();
        let mut f16_bytes = Vec::new();
        for layer in 0..layers {
            for t in 0..h {
                for s in 0..w {
                    let uv = [(s as f32 + 0.5) / w as f32, ((layer * h + t) as f32 + 0.5) / (h * layers) as f32];
                    texels.push([s, t, layer]);
                    f32_bytes.extend(uv.iter().flat_map(|c| c.to_le_bytes()));
                    f16_bytes.extend(uv.iter().flat_map(|&c| half::f16::from_f32(c).to_le_bytes()));
                }
            }
        }
        assert_eq!(decode_positions(&f32_bytes, vk::Format::R32G32_SFLOAT, (w, h, layers)), texels);
        assert_eq!(decode_positions(&f16_bytes, vk::Format::R16G16_SFLOAT, (w, h, layers)), texels);
    }
}
