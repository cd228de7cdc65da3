//! `ism`: imperfect shadow maps (Ritschel et al. 2008) for SII's VPLs
//! (shaders/ism.comp). Points are spread uniformly over the scene's area
//! once, on the CPU, in random order; each frame one invocation per VPL
//! renders the VPL's paraboloid map from its own subset of them into the
//! buffer of maps, and fills its holes by pull-push.
use super::compute::ComputePass;
use super::rsm::RsmImages;
use super::Samplers;
use crate::gpu_scene::device_buffer;
use crate::gpu_types::IsmPush;
use crate::sampling::SplitMix64;
use crate::scene::{Scene, Wrap};
use crate::vk::{memory_barrier, Access, Buffer, Gpu, Image, Resource, SetLayout};
use crate::{Error, Result};
use ash::vk;
use glam::Vec3;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// Invocations per workgroup (ism.comp's local size), one per VPL.
const GROUP: u32 = 64;

/// Floats of one VPL's map with its pull-push pyramid: size² + (size/2)²
/// + … + 1 = (4 size² − 1)/3 (shaders/common/ism.glsl's ism_map_texels).
pub fn map_texels(size: u32) -> u32 {
    (4 * size * size - 1) / 3
}

/// `count` points uniform over the scene's surface area, in random order
/// (from `seed`): a triangle chosen in proportion to its area, a point
/// uniform in it. Where an alpha-masked material's alpha (factor × vertex
/// colour × the texture's nearest texel) is below its cutoff there is no
/// surface, and the point is drawn again.
pub fn scene_points(scene: &Scene, count: u32, seed: u64) -> Result<Vec<[f32; 3]>> {
    let p = |i: u32| Vec3::from(scene.positions[i as usize]);
    let triangles = scene.indices.len() / 3;
    let what = "the imperfect shadow maps' point sampling";
    let mut cumulative = crate::memory::try_vec(triangles, what)?;
    let mut total = 0.0f64;
    for t in scene.indices.chunks_exact(3) {
        total += 0.5 * (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0])).length() as f64;
        cumulative.push(total);
    }
    if total <= 0.0 || !total.is_finite() {
        return Err(Error::scene(&scene.name, "it has no surface area to spread imperfect shadow maps' points over".to_string()));
    }
    let mut material_of = crate::memory::try_filled(triangles, 0u32, what)?;
    for d in &scene.draws {
        for t in d.first_index / 3..(d.first_index + d.index_count) / 3 {
            material_of[t as usize] = d.material;
        }
    }
    let mut rng = SplitMix64(seed ^ 0x15A7_0000_0000_0001);
    let mut points = crate::memory::try_vec(count as usize, what)?;
    // A scene cut away almost everywhere could reject forever: after this
    // many draws per point the mask is not honoured for the rest.
    let mut tries_left = 64 * count as u64;
    while points.len() < count as usize {
        let target = rng.next_f64() * total;
        let t = cumulative.partition_point(|&c| c <= target).min(triangles - 1);
        let (mut u, mut v) = (rng.next_f64() as f32, rng.next_f64() as f32);
        if u + v > 1.0 {
            (u, v) = (1.0 - u, 1.0 - v);
        }
        let idx = &scene.indices[3 * t..3 * t + 3];
        if tries_left > 0 && !is_surface(scene, material_of[t], idx, u, v) {
            tries_left -= 1;
            continue;
        }
        let q = p(idx[0]) * (1.0 - u - v) + p(idx[1]) * u + p(idx[2]) * v;
        points.push(q.to_array());
    }
    Ok(points)
}

/// Whether an alpha-masked material has surface at barycentrics (u, v).
fn is_surface(scene: &Scene, material: u32, idx: &[u32], u: f32, v: f32) -> bool {
    let m = &scene.materials[material as usize];
    let Some(cutoff) = m.alpha_cutoff else { return true };
    let w = [1.0 - u - v, u, v];
    let mut alpha = m.base_color_factor[3];
    if !scene.colors.is_empty() {
        alpha *= idx.iter().zip(w).map(|(&i, w)| w * scene.colors[i as usize][3] as f32 / 65535.0).sum::<f32>();
    }
    if let Some(texture) = m.base_color_texture.and_then(|t| scene.textures.get(t as usize)) {
        let uv = idx.iter().zip(w).fold([0.0f32; 2], |a, (&i, w)| {
            let t = scene.uvs[i as usize];
            [a[0] + w * t[0], a[1] + w * t[1]]
        });
        let texel = |c: f32, n: u32, wrap: Wrap| -> u32 {
            let t = (c * n as f32).floor();
            let n = n as f32;
            let r = match wrap {
                Wrap::Repeat => t.rem_euclid(n),
                Wrap::MirroredRepeat => {
                    let r = t.rem_euclid(2.0 * n);
                    if r < n {
                        r
                    } else {
                        2.0 * n - 1.0 - r
                    }
                }
                Wrap::ClampToEdge => t.clamp(0.0, n - 1.0),
            };
            (r.max(0.0) as u32).min(n as u32 - 1)
        };
        let x = texel(uv[0], texture.width, m.sampler.wrap_s);
        let y = texel(uv[1], texture.height, m.sampler.wrap_t);
        alpha *= texture.rgba8[4 * (y * texture.width + x) as usize + 3] as f32 / 255.0;
    }
    alpha >= cutoff
}

/// The most points the set holds: `--ism-points`' range, and the default's cap.
pub const MAX_POINTS: u32 = 1 << 24;

/// Point projections one dispatch of the stage does at most: a frame's maps
/// are split into dispatches of whole workgroups under this, so that none
/// runs long enough for a GPU's watchdog (2^24 projections: milliseconds
/// on a GPU).
const PROJECTIONS_PER_DISPATCH: u64 = 1 << 24;

/// Invocations that render one VPL's map (ism.comp's ISM_THREADS): on a
/// CPU device one, a workgroup's 64 invocations taking 64 VPLs (lavapipe
/// runs atomics and barriers one lane at a time, and they cost more there
/// than the projection); on a GPU a workgroup per VPL, so that 1024 VPLs
/// are 1024 workgroups, not 16.
///
/// On a CPU device a VPL's loops (its points, then its map's texels:
/// clear, gaps, pull, and the push with its four parents each, under 8
/// iterations a texel of the pyramid) iterate in one invocation, and lavapipe
/// ends all of an invocation's loops after 65535 iterations
/// (`DeviceInfo::loop_iteration_limit`): past half that, a workgroup per
/// VPL there too.
pub fn threads_per_vpl(device: &crate::vk::device::DeviceInfo, points_per_vpl: u32, size: u32) -> u32 {
    match device.loop_iteration_limit() {
        Some(limit) if loop_iterations(points_per_vpl, size) <= limit / 2 => 1,
        _ => GROUP,
    }
}

/// At most how many times one invocation rendering a whole map loops.
fn loop_iterations(points_per_vpl: u32, size: u32) -> u64 {
    points_per_vpl as u64 + 8 * map_texels(size) as u64
}

/// The points the set holds: `--ism-points` where given; else N ×
/// points per VPL (every VPL a disjoint subset), at most `MAX_POINTS` and
/// what one storage buffer of 16 bytes a point may hold on this device.
pub fn point_count(explicit: Option<u32>, vpls: u32, points_per_vpl: u32, max_storage_range: u64) -> u32 {
    explicit.unwrap_or_else(|| {
        let wanted = vpls as u64 * points_per_vpl as u64;
        wanted.min(MAX_POINTS as u64).min(max_storage_range / 16).max(points_per_vpl as u64) as u32
    })
}

/// How the stage is laid out: the counts it renders from and how its work
/// is spread (timings.json's `parameters.visibility.ism`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IsmLayout {
    pub vpls: u32,
    pub points: u32,
    pub points_per_vpl: u32,
    pub threads_per_vpl: u32,
    /// VPLs per dispatch (a multiple of the VPLs a workgroup takes).
    pub vpls_per_dispatch: u32,
}

impl IsmLayout {
    pub fn new(vpls: u32, points: u32, points_per_vpl: u32, threads_per_vpl: u32) -> IsmLayout {
        let per_group = GROUP / threads_per_vpl;
        let groups = (PROJECTIONS_PER_DISPATCH / (points_per_vpl as u64 * per_group as u64)).max(1);
        let vpls_per_dispatch = (groups * per_group as u64).min(vpls.next_multiple_of(per_group) as u64) as u32;
        IsmLayout { vpls, points, points_per_vpl, threads_per_vpl, vpls_per_dispatch }
    }

    /// Whether every VPL's points are its own (no two subsets share one).
    pub fn disjoint(&self) -> bool {
        self.vpls as u64 * self.points_per_vpl as u64 <= self.points as u64
    }

    /// Distinct points each VPL's map is rendered from: its run of the set,
    /// at most the set.
    pub fn distinct_points_per_vpl(&self) -> u32 {
        self.points_per_vpl.min(self.points)
    }

    /// timings.json's `parameters.visibility.ism`: the counts the maps are
    /// rendered from, how, and how the work is spread.
    pub fn parameters_json(&self, s: &crate::domain::Settings) -> serde_json::Value {
        serde_json::json!({
            "points": self.points,
            "points_auto": s.ism_points.is_none(),
            "points_per_vpl": self.points_per_vpl,
            "distinct_points_per_vpl": self.distinct_points_per_vpl(),
            "points_disjoint": self.disjoint(),
            "subsets": "VPL i renders the points (i × points_per_vpl + j) mod points, j < points_per_vpl: disjoint runs of the set, which is in random order, while it holds N × points_per_vpl (points auto: N × points_per_vpl, at most 2^24 and the device's storage-buffer range over 16 B)",
            "map_size": s.ism_size,
            "maps_bytes": 4 * map_texels(s.ism_size) as u64 * s.vpls as u64,
            "maps_format": "one f32 distance per texel, its 3 lowest mantissa bits the pyramid level it came from; each map followed by its pull-push pyramid",
            "bias_fraction_of_diagonal": s.ism_bias,
            "own_plane": "points within 1/512 of their distance (plus 2 ulps of both points, weighted by the normal as the rays' offset) of the VPL's tangent plane are not rendered into its map",
            "gaps": "a point whose three siblings in its 2x2 block are all points nearer by more than 25% and the bias is dropped (background through a hole in an occluder)",
            "hole_filling": "pull-push: each coarser level the mean of its valid children, then each empty texel the bilinear interpolation (9, 3, 3, 1) of the valid texels of the level above; the lookup's footprint term grows with 2^level of the value it reads",
            "threads_per_vpl": self.threads_per_vpl,
            "threads_per_vpl_auto": s.ism_threads_per_vpl.is_none(),
            "dispatches": self.dispatches().len(),
            "vpls_per_dispatch": self.vpls_per_dispatch,
        })
    }

    /// The dispatches of a frame: (first VPL, workgroups).
    pub fn dispatches(&self) -> Vec<(u32, u32)> {
        let per_group = GROUP / self.threads_per_vpl;
        (0..self.vpls)
            .step_by(self.vpls_per_dispatch as usize)
            .map(|first| (first, (self.vpls - first).min(self.vpls_per_dispatch).div_ceil(per_group)))
            .collect()
    }
}

pub struct IsmPass {
    pass: ComputePass,
    /// Every VPL's map with its pyramid, `map_texels` floats each (named `ism.maps`).
    pub maps: Buffer,
    _points: Buffer,
    pub layout: IsmLayout,
}

impl IsmPass {
    /// The maps of `vpls` VPLs (SII's `positions` and `weights`) from
    /// `points` points over `scene` (None: `point_count`'s default),
    /// `points_per_vpl` each, `size`² texels each, `threads` invocations
    /// per VPL (None: `threads_per_vpl`).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        gpu: &Arc<Gpu>,
        frame_layout: &SetLayout,
        samplers: &Samplers,
        scene: &Scene,
        rsm: &RsmImages,
        positions: &Image,
        weights: &Buffer,
        vpls: u32,
        (points, points_per_vpl, size, threads): (Option<u32>, u32, u32, Option<u32>),
        seed: u64,
    ) -> Result<IsmPass> {
        let range = gpu.limits.max_storage_buffer_range as u64;
        let bytes = 4 * map_texels(size) as u64 * vpls as u64;
        if bytes > range {
            return Err(Error::arg(
                "--ism-size",
                format!("{vpls} maps of {size}² texels need {bytes} bytes, beyond the device's storage-buffer range of {range}"),
            ));
        }
        let points = point_count(points, vpls, points_per_vpl, range);
        let point_bytes = 16 * points as u64;
        if point_bytes > range {
            return Err(Error::arg(
                "--ism-points",
                format!(
                    "{points} points need {point_bytes} bytes (16 each), beyond the device's storage-buffer range of {range}"
                ),
            ));
        }
        // The points on the CPU (12 B), their upload (16 B) and its staging (16 B).
        crate::memory::check("the imperfect shadow maps' points", 44 * points as u64)?;
        let iterations = loop_iterations(points_per_vpl, size);
        if let Some(limit) = gpu.info.loop_iteration_limit().filter(|&l| threads == Some(1) && iterations > l / 2) {
            return Err(Error::arg(
                "--ism-threads-per-vpl",
                format!(
                    "1 invocation per VPL would loop {iterations} times over {points_per_vpl} points and the map's texels, and this CPU driver ends an invocation's loops after {limit} iterations: use 64 or auto"
                ),
            ));
        }
        let layout = IsmLayout::new(
            vpls,
            points,
            points_per_vpl,
            threads.unwrap_or_else(|| threads_per_vpl(&gpu.info, points_per_vpl, size)),
        );
        let cloud = scene_points(scene, points, seed)?;
        let mut flat = crate::memory::try_vec(cloud.len(), "the imperfect shadow maps' points")?;
        flat.extend(cloud.iter().map(|p| [p[0], p[1], p[2], 0.0]));
        drop(cloud);
        let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let buffer = device_buffer(gpu, "ism.points", storage, &flat)?;
        drop(flat);
        let maps = Buffer::new(gpu, "ism.maps", bytes, storage | vk::BufferUsageFlags::TRANSFER_SRC, MemoryLocation::GpuOnly)?;
        let mut resources = super::rsm::vpl_resources(samplers, [&rsm.position, &rsm.normal], rsm);
        // The G-buffer bindings are not read: only the RSM's (2-4).
        resources.drain(0..2);
        resources.push((5, Resource::Sampled(positions.view, samplers.nearest.raw)));
        resources.push((9, Resource::Storage(weights.handle)));
        resources.push((10, Resource::Storage(buffer.handle)));
        resources.push((11, Resource::Storage(maps.handle)));
        let push = std::mem::size_of::<IsmPush>() as u32;
        let pass = ComputePass::specialized(gpu, "ism", "ism.comp", frame_layout, &resources, push, &[layout.threads_per_vpl])?;
        Ok(IsmPass { pass, maps, _points: buffer, layout })
    }

    /// Records every VPL's map, after the last frame's lighting and
    /// upsample read them, and before this frame's; SII's VPLs and the RSM
    /// must be `SampledCompute`. One dispatch per `IsmLayout::dispatches`
    /// (each VPL's map is its own: no barrier between them).
    pub fn record(&self, gpu: &Gpu, cb: vk::CommandBuffer, frame_set: vk::DescriptorSet) {
        use vk::{AccessFlags as A, PipelineStageFlags as S};
        let readers = S::FRAGMENT_SHADER | S::COMPUTE_SHADER;
        memory_barrier(&gpu.device, cb, (readers, A::SHADER_READ), (S::COMPUTE_SHADER, A::SHADER_WRITE));
        self.pass.bind(gpu, cb, frame_set);
        for (first_vpl, groups) in self.layout.dispatches() {
            let l = &self.layout;
            let push = IsmPush { points: l.points, points_per_vpl: l.points_per_vpl, first_vpl, _pad: 0 };
            self.pass.pipeline.push(gpu, cb, &push);
            // SAFETY: `cb` is recording outside a render pass; the pipeline and its sets are bound.
            unsafe { gpu.device.cmd_dispatch(cb, groups, 1, 1) };
        }
        memory_barrier(&gpu.device, cb, (S::COMPUTE_SHADER, A::SHADER_WRITE), (readers, A::SHADER_READ));
    }

    /// What the stage reads besides its own buffers.
    pub fn accesses<'a>(&'a self, rsm: &'a RsmImages, positions: &'a Image) -> Vec<(&'a Image, Access)> {
        vec![
            (&rsm.position, Access::SampledCompute),
            (&rsm.normal, Access::SampledCompute),
            (&rsm.flux, Access::SampledCompute),
            (positions, Access::SampledCompute),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subsets_are_disjoint_by_default_and_dispatches_cover_every_vpl() {
        for (vpls, ppv, threads) in
            [(1024, 512, 1), (4096, 512, 64), (16384, 512, 1), (16384, 4096, 64), (3, 7, 1), (100, 1 << 20, 64)]
        {
            let points = point_count(None, vpls, ppv, 1 << 32);
            let l = IsmLayout::new(vpls, points, ppv, threads);
            assert_eq!(l.disjoint(), vpls as u64 * ppv as u64 <= MAX_POINTS as u64, "{vpls} x {ppv}");
            assert!(points >= ppv && points <= MAX_POINTS.max(ppv));
            // Every VPL in exactly one dispatch, each under the bound of work
            // unless one workgroup alone is over it.
            let per_group = GROUP / threads;
            let mut next = 0;
            for (first, groups) in l.dispatches() {
                assert_eq!(first, next);
                let work = groups as u64 * per_group as u64 * ppv as u64;
                assert!(work <= PROJECTIONS_PER_DISPATCH || groups == 1, "{vpls} x {ppv}: {groups} groups");
                next = (first + groups * per_group).min(vpls);
            }
            assert_eq!(next, vpls, "{vpls} x {ppv} x {threads}");
        }
        // An explicit count is kept; the device's range caps the default.
        assert_eq!(point_count(Some(1000), 4096, 512, 1 << 32), 1000);
        assert_eq!(point_count(None, 16384, 512, 1 << 27), 1 << 23);
        assert_eq!(point_count(None, 16384, 512, 1 << 20), 1 << 16);
    }

    #[test]
    fn a_map_holds_its_pyramid() {
        for (size, texels) in [(4, 16 + 4 + 1), (8, 64 + 16 + 4 + 1), (16, 341), (64, 5461)] {
            assert_eq!(map_texels(size), texels, "{size}");
        }
    }

    #[test]
    fn points_are_uniform_over_the_area() {
        // The corner: a floor and a wall of equal area, so half the points
        // on each (within 4 standard deviations), every one on one of them.
        let scene = crate::scene::builtin::corner();
        let points = scene_points(&scene, 4096, 1).unwrap();
        assert_eq!(points.len(), 4096);
        assert!(points.iter().all(|p| p[0].abs() < 1e-6 || p[1].abs() < 1e-6), "a point off both quads");
        let floor = points.iter().filter(|p| p[1].abs() < 1e-6 && p[0] > 1e-6).count() as f64 / 4096.0;
        assert!((floor - 0.5).abs() < 4.0 * (0.25f64 / 4096.0).sqrt(), "{floor}");
        // Another seed, other points; the same seed, the same points.
        assert_ne!(scene_points(&scene, 16, 2).unwrap(), points[..16]);
        assert_eq!(scene_points(&scene, 16, 1).unwrap(), points[..16]);
    }
}
