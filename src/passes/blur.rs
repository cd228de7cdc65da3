//! `discontinuity` and `blur`: the merged indirect buffer holds, in each
//! NxM block, one estimate per VPL subset; a separable Gaussian whose
//! support covers the pattern averages them into one, stopping at depth
//! and normal edges so that no surface takes light from another.
//!
//! `discontinuity` (shaders/discontinuity.frag) marks, per indirect pixel,
//! an edge to its right and below (R8_UINT). `blur` (shaders/blur.comp)
//! runs one pass per axis, each walking out from the pixel until an edge
//! or its radius. One wider kernel per axis, not repeated small ones: σ =
//! blur_sigma × the pattern's size along the axis, truncated at 2σ (and
//! never below ⌊N/2⌋, the least radius whose window holds all N columns of
//! a block); an axis of one (1xM) is not blurred.
use super::compute::ComputePass;
use super::fullscreen::FullscreenPass;
use super::Samplers;
use crate::frame::{begin_label, end_label};
use crate::gpu_types::BlurPush;
use crate::vk::{Access, Gpu, Image, ImageDesc, Resource, SetLayout};
use crate::Result;
use ash::vk;
use std::sync::Arc;

/// The edges image's format: two flags per pixel.
pub const EDGES_FORMAT: vk::Format = vk::Format::R8_UINT;

/// The discontinuity pass, writing `edges` from the G-buffer.
pub fn discontinuity(
    gpu: &Arc<Gpu>,
    frame_layout: &SetLayout,
    samplers: &Samplers,
    gbuffer: [&Image; 2],
    edges: &Image,
) -> Result<FullscreenPass> {
    let s = samplers.nearest.raw;
    FullscreenPass::new(
        gpu,
        "discontinuity",
        "discontinuity.frag",
        &[edges],
        frame_layout,
        &[(gbuffer[0].view, s), (gbuffer[1].view, s)],
    )
}

/// Radius and σ of the blur along an axis of `n` pattern cells.
pub fn kernel(n: u32, sigma_scale: f32) -> (u32, f32) {
    if n <= 1 {
        return (0, 0.0);
    }
    let sigma = sigma_scale * n as f32;
    ((2.0 * sigma).ceil().max((n / 2) as f32) as u32, sigma)
}

pub struct BlurPass {
    horizontal: ComputePass,
    vertical: ComputePass,
    /// After the horizontal pass.
    pub between: Image,
    pushes: [BlurPush; 2],
}

impl BlurPass {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        gpu: &Arc<Gpu>,
        frame_layout: &SetLayout,
        samplers: &Samplers,
        pattern: (u32, u32),
        sigma_scale: f32,
        merged: &Image,
        edges: &Image,
        output: &Image,
    ) -> Result<BlurPass> {
        let (w, h) = (merged.desc.width, merged.desc.height);
        let usage = vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC;
        let between = Image::new(gpu, "blur.horizontal", ImageDesc::new_2d(merged.desc.format, w, h, usage))?;
        let s = samplers.nearest.raw;
        let pass = |name: &str, src: &Image, dst: &Image| {
            ComputePass::new(
                gpu,
                name,
                "blur.comp",
                frame_layout,
                &[
                    (0, Resource::Sampled(src.view, s)),
                    (1, Resource::Sampled(edges.view, s)),
                    (2, Resource::StorageImage(dst.view)),
                ],
                std::mem::size_of::<BlurPush>() as u32,
            )
        };
        let horizontal = pass("blur.horizontal", merged, &between)?;
        let vertical = pass("blur.vertical", &between, output)?;
        let push = |step: [i32; 2], n: u32| {
            let (radius, sigma) = kernel(n, sigma_scale);
            BlurPush { step, radius: radius as i32, sigma }
        };
        Ok(BlurPass { horizontal, vertical, between, pushes: [push([1, 0], pattern.0), push([0, 1], pattern.1)] })
    }

    /// (radius, σ) along x and y.
    pub fn kernels(&self) -> [(u32, f32); 2] {
        self.pushes.map(|p| (p.radius as u32, p.sigma))
    }

    pub fn accesses<'a>(&'a self, merged: &'a Image, edges: &'a Image) -> Vec<(&'a Image, Access)> {
        vec![(merged, Access::SampledCompute), (edges, Access::SampledCompute), (&self.between, Access::StorageCompute)]
    }

    pub fn record(&self, gpu: &Gpu, cb: vk::CommandBuffer, frame_set: vk::DescriptorSet, output: &Image) {
        let (w, h) = (output.desc.width, output.desc.height);
        begin_label(gpu, cb, "blur.horizontal");
        self.horizontal.bind(gpu, cb, frame_set);
        self.horizontal.pipeline.push(gpu, cb, &self.pushes[0]);
        self.horizontal.dispatch_2d(gpu, cb, w, h);
        end_label(gpu, cb);
        begin_label(gpu, cb, "blur.vertical");
        self.between.transition(cb, Access::SampledCompute);
        output.transition(cb, Access::StorageCompute);
        self.vertical.bind(gpu, cb, frame_set);
        self.vertical.pipeline.push(gpu, cb, &self.pushes[1]);
        self.vertical.dispatch_2d(gpu, cb, w, h);
        end_label(gpu, cb);
    }
}
