//! `exhaustive`: every RSM texel is a VPL (shaders/exhaustive.comp). The
//! sum is split into bands of RSM rows, one dispatch each, accumulated in
//! the indirect buffer in a fixed order (so the result is deterministic).
use super::compute::ComputePass;
use super::rsm::RsmImages;
use super::visibility::Visibility;
use super::Samplers;
use crate::gpu_types::ExhaustivePush;
use crate::vk::{Access, Gpu, Image, Resource, SetLayout};
use crate::Result;
use ash::vk;
use std::sync::Arc;

/// The (layer, first row, end row) bands of the RSM that `receivers`
/// pixels sum in dispatches of at most `evaluations` kernel evaluations
/// each (`--dispatch-evaluations`; the default 2³⁰ is about 0.1 s on a
/// laptop GPU, far below the usual 2 s watchdogs), and of at most
/// `texels_per_invocation` texels per pixel (`texels_per_invocation`: the
/// loop limit of a CPU driver). Used by this pass and by the upsample's
/// exhaustive recomputation, which sizes its bands for the worst case of
/// every pixel recomputing.
pub fn row_bands(receivers: u64, rsm: &RsmImages, evaluations: u64, texels_per_invocation: u64) -> Vec<(u32, u32, u32)> {
    let d = &rsm.position.desc;
    let per_row = receivers * d.width as u64;
    let by_dispatch = evaluations / per_row.max(1);
    let by_invocation = texels_per_invocation / d.width as u64;
    let rows_per_band = by_dispatch.min(by_invocation).clamp(1, d.height as u64) as u32;
    (0..d.layers)
        .flat_map(|layer| {
            (0..d.height).step_by(rows_per_band as usize).map(move |r| (layer, r, (r + rows_per_band).min(d.height)))
        })
        .collect()
}

/// RSM texels one invocation of the exhaustive sum (or the upsample's
/// recomputation of it) may visit: unbounded on a GPU; on a CPU device,
/// half of its loop limit (`DeviceInfo::loop_iteration_limit`) over a
/// texel's iterations: one, and with
/// rays its shadow ray's traversal too, bounded by four stack pops per
/// level of the BVH and a leaf's four triangles (a SIMD loop runs as long
/// as its slowest lane).
pub fn texels_per_invocation(device: &crate::vk::device::DeviceInfo, visibility: Option<&Visibility>) -> u64 {
    let Some(limit) = device.loop_iteration_limit() else { return u64::MAX };
    let per_texel = match visibility.and_then(|v| v.trace_scene()) {
        Some(t) => 1 + 4 * (t.stats.depth as u64 + 1) + 4,
        None => 1,
    };
    (limit / 2 / per_texel).max(1)
}

/// About how many kernel evaluations a shadow ray costs on lavapipe (a
/// BVH traversal against a multiply-add): with rays, a dispatch holds that
/// many times fewer evaluations, so that it runs about as long.
pub const RAY_EVALUATION_COST: u64 = 16;

/// The evaluations one dispatch may do, `--dispatch-evaluations` divided
/// by a shadow ray's cost where each evaluation casts one.
pub fn evaluations_per_dispatch(evaluations: u64, visibility: Option<&Visibility>) -> u64 {
    match visibility {
        Some(v) if v.mode == crate::domain::VplVisibility::Rays => (evaluations / RAY_EVALUATION_COST).max(1),
        _ => evaluations,
    }
}

pub struct ExhaustivePass {
    pass: ComputePass,
    /// (layer, first row, end row) of each dispatch.
    bands: Vec<(u32, u32, u32)>,
    width: u32,
    height: u32,
}

impl ExhaustivePass {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        gpu: &Arc<Gpu>,
        frame_layout: &SetLayout,
        samplers: &Samplers,
        output: &Image,
        gbuffer: [&Image; 2],
        rsm: &RsmImages,
        evaluations: u64,
        visibility: Option<&Visibility>,
    ) -> Result<Self> {
        let mut resources: Vec<(u32, Resource)> = super::rsm::vpl_resources(samplers, gbuffer, rsm);
        resources.push((7, Resource::StorageImage(output.view)));
        let push = std::mem::size_of::<ExhaustivePush>() as u32;
        let pass =
            ComputePass::with_visibility(gpu, "exhaustive", "exhaustive.comp", frame_layout, &resources, push, visibility)?;
        let (width, height) = (output.desc.width, output.desc.height);
        let bands = row_bands(
            width as u64 * height as u64,
            rsm,
            evaluations_per_dispatch(evaluations, visibility),
            texels_per_invocation(&gpu.info, visibility),
        );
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
