//! `discontinuity` and `blur`: the lit sub-buffers hold, in each NxM block
//! of the image, one estimate per VPL subset; the blur averages them into
//! one, stopping at depth and normal edges so that no surface takes light
//! from another. Two reconstructions (`--reconstruction`), each one pass
//! per axis (`blur.horizontal`, `blur.vertical`):
//!
//! `discontinuity` (shaders/discontinuity.frag) marks, per indirect pixel,
//! an edge to its right and below (R8_UINT; shaders/common/surface.glsl's
//! test, which keeps a curved surface one surface); shaders/blur.comp
//! reads from each pixel as far as its surface runs, up to a radius.
//!
//! - `box`: per residue mod the pattern's size along the axis: each
//!   residue present on the surface is interpolated linearly between its
//!   own nearest pixels (or, where the surface ends on one side, is its
//!   nearest on the other), and the
//!   residues present are averaged, so that every pixel of a surface weighs
//!   every sub-buffer's estimate alike, at edges too (no blocks); in the
//!   open, the tent n − |k|. Its horizontal pass reads the lit sub-buffers
//!   in place: no merge pass.
//! - `gaussian`, the thesis': after `merge`, one wider kernel per axis, not
//!   repeated small ones: σ = blur_sigma × the pattern's size along the
//!   axis, truncated at 2σ (and never below ⌊N/2⌋, the least radius whose
//!   window holds all N columns of a block); an axis of one (1xM) is not
//!   blurred.
//!
//! Both run as shaders/blur.comp: each invocation walks a run of pixels
//! along one line with the 2R + 1 around the one it writes in registers
//! and the edges among them as bit masks, so that each pixel loads one
//! value and one edge (the vertical pass: one texel, the horizontal's
//! output carrying the edges in its alpha) whatever the pattern; the
//! weights are arithmetic on registers. On lavapipe, which runs every
//! branch and loads shared memory one lane at a time, the walk costs 2.8×
//! the composite per pixel at the thesis' sizes at 8x8; the per-pixel
//! search it replaced (2n − 1 values and up to 2n − 2 edges loaded by each
//! pixel) 26×, and running sums in shared memory (a workgroup's tile
//! loaded once, summed by one invocation per line) 20×
//! (docs/measurements.md).
use super::compute::ComputePass;
use super::fullscreen::FullscreenPass;
use super::Samplers;
use crate::frame::{begin_label, end_label};
use crate::gpu_types::BlurPush;
use crate::vk::{Access, Gpu, Image, ImageDesc, Resource, SetLayout};
use crate::{Error, Result};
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

/// How far the box reads along an axis of `n` pattern cells: a residue's
/// nearest pixel on a side is at most n − 1 away.
pub fn box_reach(n: u32) -> u32 {
    n.saturating_sub(1)
}

/// Lines per workgroup of shaders/blur.comp (local_size_x).
const LINES: u32 = 32;

/// Pixels each invocation of shaders/blur.comp walks along its line (RUN).
/// A walk starts by loading 2·reach + 1 pixels: on a CPU, which runs few
/// invocations at a time, that is the overhead to amortise (lavapipe at
/// the thesis' sizes, 8x8: 2.8× the composite per pixel at 128, 3.0× at
/// 64, 3.2× at 32); a GPU needs the invocations (512² at 32: 8192).
pub fn run_length(device: &crate::vk::device::DeviceInfo) -> u32 {
    if device.is_cpu() {
        128
    } else {
        32
    }
}

/// shaders/blur.comp's builds (build.rs VARIANTS): (shader, the window's
/// reach each way), the least that holds a radius is used.
const BUILDS: [(&str, u32); 6] = [
    ("blur.reach1.comp", 1),
    ("blur.reach3.comp", 3),
    ("blur.comp", 7),
    ("blur.reach15.comp", 15),
    ("blur.reach31.comp", 31),
    ("blur.reach63.comp", 63),
];

/// The largest radius of the blur, in pixels: a box for patterns up to 64
/// along an axis, a Gaussian of radius up to 63.
pub const MAX_REACH: u32 = BUILDS[BUILDS.len() - 1].1;

/// A build's reach.
fn build_reach(shader: &str) -> u32 {
    BUILDS.iter().find(|b| b.0 == shader).map_or(0, |b| b.1)
}

/// The build for a radius (None beyond MAX_REACH).
fn build_for(radius: u32) -> Option<&'static str> {
    BUILDS.iter().find(|b| radius <= b.1).map(|&(shader, _)| shader)
}

/// The box's weight, in the open, at offset k < n: the tent n − k (the box
/// over the pixels [0, n) convolved with the box over (−n, 0]), which is
/// n × the mean over the residues of each one's linear interpolation
/// between its nearest pixels either side. Near an edge the shader weighs
/// each residue present by 1 instead (shaders/blur.comp).
pub fn tent_weight(n: u32, k: u32) -> f64 {
    n as f64 - k as f64
}

/// The reconstruction: one pass per axis, horizontal then vertical. The
/// box weighs each residue 1 at every pixel (per residue, shaders/blur.comp;
/// before, a tent normalised by the weights it kept, which at an edge
/// weighed residues up to 2n − 1 : 1; docs/measurements.md compares them).
/// In the open it is a tent, chosen as follows (measured when, for even n,
/// the box was n + 1 pixels with halved ends). The tent (the block's box
/// convolved with itself) keeps each residue's total
/// weight exactly 1 — any kernel convolved with the block's box spreads
/// every weight evenly over the residues — and, where one box would leave
/// steps of the block's size wherever one subset's estimate is steep,
/// ramps. Measured on the Cornell box (640x384, indirect 256², RSM 320x192,
/// 1024 VPLs, 8x8) against exhaustive, RMSE / mean FLIP: one box pass per
/// axis rsm 0.02113 / 0.0720, sii 0.01832 / 0.0328; a box then a half box
/// rsm 0.02099 / 0.0703, sii 0.01803 / 0.0351; the box twice (each pass
/// clipped at edges) rsm 0.02140 / 0.0697, sii 0.01809 / 0.0413; this tent
/// in one pass rsm 0.02091 / 0.0690, sii 0.01806 / 0.0410; the Gaussian
/// rsm 0.02131 / 0.0695, sii 0.01840 / 0.0440. Only the tent leaves less
/// pattern-periodic error than the Gaussian on a small object lit by nearby
/// VPLs (tests/reconstruction.rs: residue classes 0.031 apart as two box
/// passes, 0.039 as this one tent pass, against the Gaussian's 0.047; a box
/// and a half box 0.045), so it is the one. One pass of the tent's 2n + 1
/// taps per axis costs what the Gaussian's 2·2σ + 1 = 2n + 1 do (σ = n/2).
pub struct BlurPass {
    horizontal: ComputePass,
    vertical: ComputePass,
    /// After the horizontal pass.
    pub between: Image,
    pushes: [BlurPush; 2],
    /// Per axis, the workgroups to dispatch: groups of lines by runs along them.
    groups: [[u32; 3]; 2],
    /// Per axis, the shader's build (its window's reach) and the run each invocation walks.
    builds: [(&'static str, u32); 2],
}

/// The images the blur reads: the lit buffer (merged in pixel order for the
/// Gaussian; the sub-buffers themselves for the box) and the edges.
pub enum BlurInputs<'a> {
    Gaussian { merged: &'a Image, edges: &'a Image },
    Box { lit: &'a Image, edges: &'a Image },
}

impl<'a> BlurInputs<'a> {
    /// (the lit buffer, the edges).
    fn images(&self) -> (&'a Image, &'a Image) {
        match *self {
            BlurInputs::Gaussian { merged, edges } => (merged, edges),
            BlurInputs::Box { lit, edges } => (lit, edges),
        }
    }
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
        let between = Image::new(gpu, "blur.between", ImageDesc::new_2d(output.desc.format, w, h, usage))?;
        let (input, edges) = inputs.images();
        let s = samplers.nearest.raw;
        let push = |step: [i32; 2], n: u32| match inputs {
            BlurInputs::Gaussian { .. } => {
                let (radius, sigma) = kernel(n, sigma_scale);
                BlurPush { step, radius: radius as i32, sigma, ..Default::default() }
            }
            BlurInputs::Box { .. } => BlurPush {
                step,
                radius: box_reach(n) as i32,
                box_weights: 1,
                box_size: n,
                // The horizontal pass reads the sub-buffers in place.
                source_split: (step[0] != 0) as u32,
                ..Default::default()
            },
        };
        let pushes = [push([1, 0], pattern.0), push([0, 1], pattern.1)];
        let build = |p: &BlurPush| {
            build_for(p.radius as u32).ok_or_else(|| {
                let msg = format!("the blur's radius of {} pixels is beyond its reach of {MAX_REACH}", p.radius);
                Error::arg("--blur-sigma", msg)
            })
        };
        let (h_shader, v_shader) = (build(&pushes[0])?, build(&pushes[1])?);
        let run = run_length(&gpu.info);
        let pass = |name: &str, shader: &str, src: &Image, dst: &Image| {
            let resources = [
                (0, Resource::Sampled(src.view, s)),
                (1, Resource::Sampled(edges.view, s)),
                (2, Resource::StorageImage(dst.view)),
            ];
            let push_bytes = std::mem::size_of::<BlurPush>() as u32;
            let p = if name == "blur.horizontal" { &pushes[0] } else { &pushes[1] };
            // shaders/blur.comp's HORIZONTAL, SOURCE_SPLIT, BOX, RUN.
            let constants = [(p.step[0] != 0) as u32, p.source_split, p.box_weights, run];
            ComputePass::specialized(gpu, name, shader, frame_layout, &resources, push_bytes, &constants)
        };
        let horizontal = pass("blur.horizontal", h_shader, input, &between)?;
        let vertical = pass("blur.vertical", v_shader, &between, output)?;
        // x: groups of lines; y: runs along them.
        let groups = [[h.div_ceil(LINES), w.div_ceil(run), 1], [w.div_ceil(LINES), h.div_ceil(run), 1]];
        Ok(BlurPass { horizontal, vertical, between, pushes, groups, builds: [(h_shader, run), (v_shader, run)] })
    }

    /// The reconstruction's two passes, for timings.json.
    pub fn describe(&self) -> serde_json::Value {
        let passes: Vec<_> = self
            .pushes
            .iter()
            .zip(["x", "y"])
            .zip(self.builds)
            .map(|((p, axis), (shader, run))| {
                let walk = serde_json::json!({"shader": shader, "window_reach": build_reach(shader), "run": run});
                if p.box_weights != 0 {
                    serde_json::json!({"axis": axis, "kernel": "box: each residue mod the pattern's size interpolated linearly on the surface, the residues present averaged", "pattern_size": p.box_size, "radius": p.radius, "reads_sub_buffers": p.source_split != 0, "walk": walk})
                } else {
                    serde_json::json!({"axis": axis, "kernel": "gaussian", "radius": p.radius, "sigma": p.sigma, "walk": walk})
                }
            })
            .collect();
        serde_json::json!(passes)
    }

    pub fn accesses<'a>(&'a self, inputs: &BlurInputs<'a>) -> Vec<(&'a Image, Access)> {
        let (input, edges) = inputs.images();
        vec![(input, Access::SampledCompute), (edges, Access::SampledCompute), (&self.between, Access::StorageCompute)]
    }

    pub fn record(&self, gpu: &Gpu, cb: vk::CommandBuffer, frame_set: vk::DescriptorSet, output: &Image) {
        begin_label(gpu, cb, "blur.horizontal");
        self.horizontal.bind(gpu, cb, frame_set);
        self.horizontal.pipeline.push(gpu, cb, &self.pushes[0]);
        self.horizontal.dispatch(gpu, cb, self.groups[0]);
        end_label(gpu, cb);
        begin_label(gpu, cb, "blur.vertical");
        self.between.transition(cb, Access::SampledCompute);
        output.transition(cb, Access::StorageCompute);
        self.vertical.bind(gpu, cb, frame_set);
        self.vertical.pipeline.push(gpu, cb, &self.pushes[1]);
        self.vertical.dispatch(gpu, cb, self.groups[1]);
        end_label(gpu, cb);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tents_weigh_every_residue_alike_and_are_two_boxes_convolved() {
        for n in 1..=17u32 {
            let n64 = n as i64;
            // The box over [0, n) convolved with the box over (−n, 0].
            let radius = n as i64 - 1;
            for k in -radius - 2..=radius + 2 {
                let convolved = (0..n64).filter(|&j| (-n64 + 1..=0).contains(&(k - j))).count() as f64;
                let tent = if k.abs() > radius { 0.0 } else { tent_weight(n, k.unsigned_abs() as u32) };
                assert_eq!(tent, convolved, "n = {n}, k = {k}");
            }
            // Every residue mod n: the same total weight, n.
            let mut residues = vec![0.0f64; n as usize];
            for k in -radius..=radius {
                residues[k.rem_euclid(n64) as usize] += tent_weight(n, k.unsigned_abs() as u32);
            }
            assert!(residues.iter().all(|&w| w == n as f64), "n = {n}: {residues:?}");
        }
    }
}
