//! `discontinuity` and `blur`: the lit sub-buffers hold, in each NxM block
//! of the image, one estimate per VPL subset; the blur averages them into
//! one, stopping at depth and normal edges so that no surface takes light
//! from another. Two reconstructions (`--reconstruction`), each one pass
//! per axis (`blur.horizontal`, `blur.vertical`):
//!
//! - `box` (shaders/blur_box.comp): an edge-aware box over exactly the
//!   pattern's size along the axis, so that every pixel of a surface gets
//!   every sub-buffer's estimate with equal weight (no blocks). Its
//!   horizontal pass reads the lit sub-buffers in place (no merge pass)
//!   and both test edges themselves on the G-buffer (no discontinuity
//!   pass); each invocation walks a run of pixels with a running sum, so a
//!   pixel costs the same whatever the pattern.
//! - `gaussian`, the thesis': after `merge`, `discontinuity`
//!   (shaders/discontinuity.frag) marks, per indirect pixel, an edge to its
//!   right and below (R8_UINT), and shaders/blur.comp walks out from each
//!   pixel until an edge or its radius. One wider kernel per axis, not
//!   repeated small ones: σ = blur_sigma × the pattern's size along the
//!   axis, truncated at 2σ (and never below ⌊N/2⌋, the least radius whose
//!   window holds all N columns of a block); an axis of one (1xM) is not
//!   blurred.
use super::compute::ComputePass;
use super::fullscreen::FullscreenPass;
use super::Samplers;
use crate::frame::{begin_label, end_label};
use crate::gpu_types::{BlurPush, BoxPush};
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

/// The box's window along an axis of `n` pattern cells: its radius r (the
/// window is [t − r, t + r]) and whether its two ends weigh 1/2 (even n: the
/// n + 1 pixels within n/2 hold every residue once, the ends' twice).
pub fn box_window(n: u32) -> (u32, bool) {
    (n / 2, n.is_multiple_of(2) && n > 1)
}

/// Pixels of a line each box invocation walks: enough that starting a run
/// (up to 2r + 1 reads) costs under one read per pixel.
fn box_chunk(radius: u32) -> u32 {
    16u32.max(4 * radius)
}

/// One dispatch of the blur: its pipeline and push constants, and where it
/// reads and writes (`None`: the blur's input, or its output).
struct Step {
    pass: ComputePass,
    label: &'static str,
    push: Push,
    source: Option<usize>,
    target: Option<usize>,
}

enum Push {
    Gaussian(BlurPush),
    Box(BoxPush),
}

/// The reconstruction's dispatches in order: the Gaussian's one per axis;
/// the box's two per axis, the block's box twice (a tent of 2n − 1
/// pixels). The second keeps each residue's total weight exactly 1 (any
/// kernel convolved with the block's box spreads every weight evenly over
/// the residues) and turns into ramps the steps of the block's size that
/// one box leaves wherever one subset's estimate is steep. Measured on the
/// Cornell box (640x384, indirect 256², RSM 320x192, 1024 VPLs, 8x8)
/// against exhaustive, RMSE / mean FLIP: one box rsm 0.02113 / 0.0720, sii
/// 0.01832 / 0.0328; then a half box rsm 0.02099 / 0.0703, sii 0.01803 /
/// 0.0351; then the whole box again rsm 0.02140 / 0.0697, sii 0.01809 /
/// 0.0413. Only the last leaves less pattern-periodic error than the
/// Gaussian on a small object lit by nearby VPLs (tests/reconstruction.rs:
/// residue classes 0.031 apart against the Gaussian's 0.047; a half box
/// 0.045), so it is the one: the others trade blocks for sharpness.
pub struct BlurPass {
    steps: Vec<Step>,
    /// The images between the dispatches.
    temporaries: Vec<Image>,
}

/// The images the blur reads.
pub enum BlurInputs<'a> {
    /// The Gaussian: the merged lit buffer and the discontinuity edges.
    Gaussian { merged: &'a Image, edges: &'a Image },
    /// The box: the lit sub-buffers and the G-buffer (position, normal).
    Box { lit: &'a Image, gbuffer: [&'a Image; 2] },
}

impl BlurPass {
    /// `sigma_scale`: the Gaussian's σ as a fraction of the pattern (unused by the box).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        gpu: &Arc<Gpu>,
        frame_layout: &SetLayout,
        samplers: &Samplers,
        pattern: (u32, u32),
        sigma_scale: f32,
        inputs: &BlurInputs,
        output: &Image,
    ) -> Result<BlurPass> {
        let (w, h) = (output.desc.width, output.desc.height);
        let usage = vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC;
        let temporary = |name: &str| Image::new(gpu, name, ImageDesc::new_2d(output.desc.format, w, h, usage));
        let s = samplers.nearest.raw;
        let (shader, push_bytes, reads, input): (&str, usize, Vec<&Image>, &Image) = match inputs {
            BlurInputs::Gaussian { edges, merged } => ("blur.comp", std::mem::size_of::<BlurPush>(), vec![edges], merged),
            BlurInputs::Box { gbuffer, lit } => ("blur_box.comp", std::mem::size_of::<BoxPush>(), gbuffer.to_vec(), lit),
        };
        // (label, push, source, target) of each dispatch.
        let plan: Vec<(&'static str, Push, Option<usize>, Option<usize>)> = match inputs {
            BlurInputs::Gaussian { .. } => {
                let push = |step: [i32; 2], n: u32| {
                    let (radius, sigma) = kernel(n, sigma_scale);
                    Push::Gaussian(BlurPush { step, radius: radius as i32, sigma })
                };
                vec![
                    ("blur.horizontal", push([1, 0], pattern.0), None, Some(0)),
                    ("blur.vertical", push([0, 1], pattern.1), Some(0), None),
                ]
            }
            BlurInputs::Box { .. } => {
                let push = |step: [i32; 2], n: u32, first: bool, last: bool| {
                    let (radius, half) = box_window(n);
                    Push::Box(BoxPush {
                        step,
                        radius,
                        half_ends: half as u32,
                        chunk: box_chunk(radius),
                        source_split: first as u32,
                        edges_from_source: !first as u32,
                        write_edges: !last as u32,
                    })
                };
                // Per axis the block's box twice (once for an axis of one:
                // nothing to average), the last dispatch writing the output;
                // the first reads the lit sub-buffers (and always runs: it
                // is also the merge).
                let mut boxes = vec![([1, 0], pattern.0)];
                boxes.extend((pattern.0 >= 2).then_some(([1, 0], pattern.0)));
                boxes.extend((pattern.1 >= 2).then_some(([0, 1], pattern.1)));
                boxes.extend((pattern.1 >= 2).then_some(([0, 1], pattern.1)));
                let last = boxes.len() - 1;
                boxes
                    .into_iter()
                    .enumerate()
                    .map(|(i, (step, n))| {
                        let label = if step[0] != 0 { "blur.horizontal" } else { "blur.vertical" };
                        let source = (i > 0).then_some((i + 1) % 2);
                        let target = (i < last).then_some(i % 2);
                        (label, push(step, n, i == 0, i == last), source, target)
                    })
                    .collect()
            }
        };
        let count = plan.iter().filter_map(|p| p.3).max().map_or(0, |m| m + 1);
        let temporaries = (0..count).map(|i| temporary(&format!("blur.between{i}"))).collect::<Result<Vec<_>>>()?;
        let mut steps = Vec::new();
        for (i, (label, push, source, target)) in plan.into_iter().enumerate() {
            let src = source.map_or(input, |k| &temporaries[k]);
            let dst = target.map_or(output, |k| &temporaries[k]);
            let mut resources = vec![(0, Resource::Sampled(src.view, s))];
            resources.extend(reads.iter().enumerate().map(|(i, r)| (1 + i as u32, Resource::Sampled(r.view, s))));
            resources.push((1 + reads.len() as u32, Resource::StorageImage(dst.view)));
            let pass = ComputePass::new(gpu, &format!("{label}.{i}"), shader, frame_layout, &resources, push_bytes as u32)?;
            steps.push(Step { pass, label, push, source, target });
        }
        Ok(BlurPass { steps, temporaries })
    }

    /// The reconstruction's dispatches, for timings.json.
    pub fn describe(&self) -> serde_json::Value {
        let steps: Vec<_> = self
            .steps
            .iter()
            .map(|s| match &s.push {
                Push::Gaussian(p) => serde_json::json!({
                    "axis": if p.step[0] != 0 { "x" } else { "y" },
                    "kernel": "gaussian",
                    "radius": p.radius,
                    "sigma": p.sigma,
                }),
                Push::Box(p) => serde_json::json!({
                    "axis": if p.step[0] != 0 { "x" } else { "y" },
                    "kernel": "box",
                    "radius": p.radius,
                    "half_ends": p.half_ends != 0,
                    "pixels_per_invocation": p.chunk,
                    "reads_sub_buffers": p.source_split != 0,
                }),
            })
            .collect();
        serde_json::json!(steps)
    }

    /// What the first dispatch reads (the blur's own images are
    /// transitioned as its dispatches go).
    pub fn accesses<'a>(&'a self, inputs: &BlurInputs<'a>) -> Vec<(&'a Image, Access)> {
        match inputs {
            BlurInputs::Gaussian { merged, edges } => vec![(*merged, Access::SampledCompute), (*edges, Access::SampledCompute)],
            BlurInputs::Box { lit, gbuffer } => {
                vec![(*lit, Access::SampledCompute), (gbuffer[0], Access::SampledCompute), (gbuffer[1], Access::SampledCompute)]
            }
        }
    }

    pub fn record(&self, gpu: &Gpu, cb: vk::CommandBuffer, frame_set: vk::DescriptorSet, output: &Image) {
        let (w, h) = (output.desc.width, output.desc.height);
        let mut open: Option<&str> = None;
        for step in &self.steps {
            if open != Some(step.label) {
                if open.is_some() {
                    end_label(gpu, cb);
                }
                begin_label(gpu, cb, step.label);
                open = Some(step.label);
            }
            if let Some(k) = step.source {
                self.temporaries[k].transition(cb, Access::SampledCompute);
            }
            step.target.map_or(output, |k| &self.temporaries[k]).transition(cb, Access::StorageCompute);
            step.pass.bind(gpu, cb, frame_set);
            match &step.push {
                Push::Gaussian(p) => {
                    step.pass.pipeline.push(gpu, cb, p);
                    step.pass.dispatch_2d(gpu, cb, w, h);
                }
                Push::Box(p) => {
                    step.pass.pipeline.push(gpu, cb, p);
                    let (along, lines) = if p.step[0] != 0 { (w, h) } else { (h, w) };
                    let invocations = along.div_ceil(p.chunk) * lines;
                    // SAFETY: `cb` is recording outside a render pass with the pass's pipeline and sets bound.
                    unsafe { gpu.device.cmd_dispatch(cb, invocations.div_ceil(64), 1, 1) };
                }
            }
        }
        if open.is_some() {
            end_label(gpu, cb);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_windows_hold_every_residue_with_equal_weight() {
        // For any pattern size n, the window centred on any pixel t weighs
        // each residue mod n exactly 1 (ends of an even window 1/2 each).
        for n in 1..=17u32 {
            let (r, half) = box_window(n);
            for t in 40..60i64 {
                let mut weight = vec![0.0f64; n as usize];
                for u in t - r as i64..=t + r as i64 {
                    let end = u == t - r as i64 || u == t + r as i64;
                    weight[u.rem_euclid(n as i64) as usize] += if half && end { 0.5 } else { 1.0 };
                }
                assert!(weight.iter().all(|&w| w == 1.0), "n = {n}, t = {t}: {weight:?}");
            }
            assert!(box_chunk(r) >= 4 * r && box_chunk(r) >= 16);
        }
    }
}
