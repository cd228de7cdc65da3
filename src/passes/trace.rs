//! `trace`: the ground truth (shaders/trace.comp) at the G-buffer's pixels:
//! per sample a cosine-weighted bounce ray and a ray from the light,
//! combined by multiple importance sampling, through the BVH, with shadow
//! and visibility rays; accumulated over frames into running sums, with the
//! mean (the indirect irradiance), its standard error and the ray-traced
//! direct light written as it goes. Each frame adds up to `SAMPLES_PER_FRAME` samples per pixel,
//! in dispatches of bands of rows of at most `RAYS_PER_DISPATCH` rays.
use super::compute::ComputePass;
use super::Samplers;
use crate::gpu_types::TracePush;
use crate::trace::{TraceScene, RAYS_PER_DISPATCH, SAMPLES_PER_FRAME};
use crate::vk::{memory_barrier, Access, Buffer, Gpu, Image, Resource, SetLayout};
use crate::Result;
use ash::vk;
use std::sync::Arc;

/// The images the trace writes, all at output resolution, RGBA32F.
pub struct TraceImages<'a> {
    /// rgb: Σ samples, w: their count; w: the largest channel of any sample.
    pub sum: &'a Image,
    pub peak: &'a Image,
    pub direct: &'a Image,
    pub indirect: &'a Image,
    pub stderr: &'a Image,
    /// rgb: Σ the emitters' direct light, w: its samples.
    pub direct_sum: &'a Image,
    /// rgb: Σ of each sample group's values, one layer per group
    /// (`TRACE_GROUPS`): the standard error is their means' spread.
    pub group_sum: &'a Image,
}

/// The independent groups a pixel's samples fall in (shaders/trace.comp's
/// TRACE_GROUPS), each its own randomised Halton sequence.
pub const TRACE_GROUPS: u32 = 4;

pub struct TracePass {
    pass: ComputePass,
    /// (first row, end row) of each dispatch.
    bands: Vec<(u32, u32)>,
    width: u32,
    spp: u32,
    seed: u32,
    /// Emissive triangles (`TracePush::emitters`).
    emitters: u32,
}

/// Rays per sample and pixel, at most: a bounce ray and its hit's shadow
/// ray, a ray from the light and its connection to the pixel (the pixel's
/// own shadow ray is cast once, in the first frame). What was cast is
/// counted on the GPU (`RAY_KINDS`).
pub const RAYS_PER_SAMPLE: u64 = 4;

/// Rays per sample a scene with emitters adds: a shadow ray to an emitter
/// from the pixel and from the bounce's hit, and the hit's cosine ray.
pub const EMITTER_RAYS_PER_SAMPLE: u64 = 3;

/// The kinds of ray shaders/trace.comp counts (`RAY_*` there, in order).
pub const RAY_KINDS: [&str; 5] = ["bounce", "light", "shadow", "connection", "direct"];

/// The buffer the trace counts its rays into: a 64-bit count per kind, as
/// (low, high) 32-bit words, then one of the ray origins that were not
/// finite (shaders/common/ray_offset.glsl) and one of the invocations whose
/// loops lavapipe cut short (shaders/common/loop_limit.glsl); zero at
/// creation; host-visible, read once the run's last frame has retired.
pub fn ray_count_buffer(gpu: &Arc<Gpu>) -> Result<Buffer> {
    let words = [0u32; 2 * (RAY_KINDS.len() + 2)];
    let buffer = Buffer::new(
        gpu,
        "trace.ray_counts",
        std::mem::size_of_val(&words) as u64,
        vk::BufferUsageFlags::STORAGE_BUFFER,
        gpu_allocator::MemoryLocation::GpuToCpu,
    )?;
    buffer.write(0, &words);
    Ok(buffer)
}

/// The counts of `ray_count_buffer`.
pub struct RayCounts {
    pub by_kind: [u64; RAY_KINDS.len()],
    pub non_finite_origins: u64,
    pub loops_cut: u64,
}

/// The counts of `ray_count_buffer`.
pub fn read_ray_counts(buffer: &Buffer) -> RayCounts {
    let words: Vec<u32> = buffer.read_bytes().chunks_exact(4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
    let count = |k: usize| words[2 * k] as u64 | (words[2 * k + 1] as u64) << 32;
    RayCounts {
        by_kind: std::array::from_fn(count),
        non_finite_origins: count(RAY_KINDS.len()),
        loops_cut: count(RAY_KINDS.len() + 1),
    }
}

impl TracePass {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        gpu: &Arc<Gpu>,
        frame_layout: &SetLayout,
        samplers: &Samplers,
        gbuffer: [&Image; 2],
        scene: &TraceScene,
        images: &TraceImages,
        ray_counts: &Buffer,
        spp: u32,
        seed: u64,
    ) -> Result<TracePass> {
        let s = samplers.nearest.raw;
        let mut resources = vec![(0, Resource::Sampled(gbuffer[0].view, s)), (1, Resource::Sampled(gbuffer[1].view, s))];
        resources.extend(scene.resources());
        for (b, image) in [(8, images.sum), (9, images.peak), (10, images.direct), (11, images.indirect), (12, images.stderr)]
            .into_iter()
            .chain([(14, images.direct_sum), (16, images.group_sum)])
        {
            resources.push((b, Resource::StorageImage(image.view)));
        }
        resources.push((13, Resource::Storage(ray_counts.handle)));
        resources.push((15, Resource::Storage(scene.emitters.handle)));
        let push = std::mem::size_of::<TracePush>() as u32;
        let pass = ComputePass::specialized(gpu, "trace", "trace.comp", frame_layout, &resources, push, &scene.specialization())?;
        let (width, height) = (images.indirect.desc.width, images.indirect.desc.height);
        let rays = RAYS_PER_SAMPLE + if scene.emitter_count > 0 { EMITTER_RAYS_PER_SAMPLE } else { 0 };
        let per_row = width as u64 * SAMPLES_PER_FRAME as u64 * rays;
        let rows = (RAYS_PER_DISPATCH / per_row.max(1)).clamp(1, height as u64) as u32;
        let bands = (0..height).step_by(rows as usize).map(|r| (r, (r + rows).min(height))).collect();
        // The seed's two halves folded: the shader hashes 32 bits.
        let seed = (seed ^ (seed >> 32)) as u32;
        Ok(TracePass { pass, bands, width, spp, seed, emitters: scene.emitter_count })
    }

    /// Samples frame `index` (counted from 0) adds: SAMPLES_PER_FRAME, fewer
    /// in the last, none once `spp` are in.
    pub fn samples_in_frame(&self, index: u64) -> u32 {
        let base = index.saturating_mul(SAMPLES_PER_FRAME as u64);
        (self.spp as u64).saturating_sub(base).min(SAMPLES_PER_FRAME as u64) as u32
    }

    /// Frames until `spp` samples are in.
    pub fn frames(&self) -> u64 {
        self.spp.div_ceil(SAMPLES_PER_FRAME) as u64
    }

    /// Dispatches per frame.
    pub fn dispatches(&self) -> usize {
        self.bands.len()
    }

    /// Records frame `index`'s samples; the images must be in
    /// `StorageCompute` already. A frame past `spp` records nothing.
    pub fn record(&self, gpu: &Gpu, cb: vk::CommandBuffer, frame_set: vk::DescriptorSet, index: u64, images: &[&Image]) {
        let samples = self.samples_in_frame(index);
        if samples == 0 {
            return;
        }
        self.pass.bind(gpu, cb, frame_set);
        let sample_base = (index * SAMPLES_PER_FRAME as u64) as u32;
        use vk::{AccessFlags as A, PipelineStageFlags as S};
        let rw = A::SHADER_READ | A::SHADER_WRITE;
        for (i, &(row_begin, row_end)) in self.bands.iter().enumerate() {
            // Every dispatch adds to the ray counts (atomics: read and write),
            // after the frame before and the band before.
            memory_barrier(&gpu.device, cb, (S::COMPUTE_SHADER, rw), (S::COMPUTE_SHADER, rw));
            if i > 0 {
                // Bands write disjoint rows; the barrier orders them for tools.
                for image in images {
                    image.transition(cb, Access::StorageCompute);
                }
            }
            let push =
                TracePush { sample_base, samples, row_begin, row_end, seed: self.seed, emitters: self.emitters, _pad: [0; 2] };
            self.pass.pipeline.push(gpu, cb, &push);
            self.pass.dispatch_2d(gpu, cb, self.width, row_end - row_begin);
        }
        // The counts are read on the host after the run's last fence.
        memory_barrier(&gpu.device, cb, (S::COMPUTE_SHADER, A::SHADER_WRITE), (S::HOST, A::HOST_READ));
    }
}
