//! `exhaustive`: every RSM texel is a VPL (shaders/exhaustive.comp). The
//! sum is split into bands of RSM rows, one dispatch each, accumulated in
//! the indirect buffer in a fixed order (so the result is deterministic).
use super::compute::ComputePass;
use super::rsm::RsmImages;
use super::Samplers;
use crate::gpu_types::ExhaustivePush;
use crate::vk::{Access, Gpu, Image, Resource, SetLayout};
use crate::Result;
use ash::vk;
use std::sync::Arc;

/// The (layer, first row, end row) bands of the RSM that `receivers`
/// pixels sum in dispatches of at most `evaluations` kernel evaluations
/// each (`--dispatch-evaluations`; the default 2³⁰ is about 0.1 s on a
/// laptop GPU, far below the usual 2 s watchdogs). Used by this pass and by
/// the upsample's exhaustive recomputation, which sizes its bands for the
/// worst case of every pixel recomputing.
pub fn row_bands(receivers: u64, rsm: &RsmImages, evaluations: u64) -> Vec<(u32, u32, u32)> {
    let d = &rsm.position.desc;
    let per_row = receivers * d.width as u64;
    let rows_per_band = (evaluations / per_row.max(1)).clamp(1, d.height as u64) as u32;
    (0..d.layers)
        .flat_map(|layer| {
            (0..d.height).step_by(rows_per_band as usize).map(move |r| (layer, r, (r + rows_per_band).min(d.height)))
        })
        .collect()
}

pub struct ExhaustivePass {
    pass: ComputePass,
    /// (layer, first row, end row) of each dispatch.
    bands: Vec<(u32, u32, u32)>,
    width: u32,
    height: u32,
}

impl ExhaustivePass {
    pub fn new(
        gpu: &Arc<Gpu>,
        frame_layout: &SetLayout,
        samplers: &Samplers,
        output: &Image,
        gbuffer: [&Image; 2],
        rsm: &RsmImages,
        evaluations: u64,
    ) -> Result<Self> {
        let mut resources: Vec<(u32, Resource)> = super::rsm::vpl_resources(samplers, gbuffer, rsm);
        resources.push((7, Resource::StorageImage(output.view)));
        let pass = ComputePass::new(
            gpu,
            "exhaustive",
            "exhaustive.comp",
            frame_layout,
            &resources,
            std::mem::size_of::<ExhaustivePush>() as u32,
        )?;
        let (width, height) = (output.desc.width, output.desc.height);
        let bands = row_bands(width as u64 * height as u64, rsm, evaluations);
        Ok(ExhaustivePass { pass, bands, width, height })
    }

    /// Records every band; `output` must be in `StorageCompute` already.
    pub fn record(&self, gpu: &Gpu, cb: vk::CommandBuffer, frame_set: vk::DescriptorSet, output: &Image) {
        self.pass.bind(gpu, cb, frame_set);
        for (i, &(layer, row_begin, row_end)) in self.bands.iter().enumerate() {
            if i > 0 {
                // Each band adds to what the one before wrote.
                output.transition(cb, Access::StorageCompute);
            }
            let push = ExhaustivePush { layer, row_begin, row_end, accumulate: (i > 0) as u32 };
            self.pass.pipeline.push(gpu, cb, &push);
            self.pass.dispatch_2d(gpu, cb, self.width, self.height);
        }
    }
}
