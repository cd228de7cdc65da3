//! The ground truth's resources (the traced scene, its running sums and
//! standard error) and its run: frames of `trace::SAMPLES_PER_FRAME`
//! samples until `--spp`, or until the mean relative standard error over lit
//! pixels reaches `--target-error`.
use super::{target, Renderer};
use crate::domain::Settings;
use crate::formats::IRRADIANCE_FORMAT;
use crate::passes::trace::{sun_rectangle, TraceImages, TracePass, RAYS_PER_SAMPLE};
use crate::passes::Samplers;
use crate::timings::{TimingsAccumulator, KEPT_FRAMES};
use crate::trace::TraceScene;
use crate::vk::{Gpu, Image, SetLayout};
use crate::Result;
use ash::vk as avk;
use std::sync::Arc;

pub(super) struct GroundTruth {
    pub(super) scene: TraceScene,
    pub(super) sum: Image,
    pub(super) sum_squares: Image,
    pub(super) stderr: Image,
    pub(super) pass: TracePass,
}

impl GroundTruth {
    #[allow(clippy::too_many_arguments)]
    pub(super) fn new(
        gpu: &Arc<Gpu>,
        s: &Settings,
        scene: &crate::scene::Scene,
        light: &crate::scene::Light,
        frame_layout: &SetLayout,
        samplers: &Samplers,
        gbuffer: [&Image; 2],
        direct: &Image,
        indirect: &Image,
    ) -> Result<GroundTruth> {
        let traced = TraceScene::new(gpu, scene)?;
        let storage = avk::ImageUsageFlags::STORAGE;
        let (w, h) = (s.width, s.height);
        let sum = target(gpu, "trace.sum", IRRADIANCE_FORMAT, w, h, storage)?;
        let sum_squares = target(gpu, "trace.sum_squares", IRRADIANCE_FORMAT, w, h, storage)?;
        let stderr = target(gpu, "trace.stderr", IRRADIANCE_FORMAT, w, h, storage)?;
        let images = TraceImages { sum: &sum, sum_squares: &sum_squares, direct, indirect, stderr: &stderr };
        let sun = match *light {
            crate::scene::Light::Directional { direction, .. } => sun_rectangle(direction, &scene.bounds),
            _ => [[0.0; 4]; 3],
        };
        let pass = TracePass::new(gpu, frame_layout, samplers, gbuffer, &traced, &images, s.spp, s.seed, sun)?;
        Ok(GroundTruth { scene: traced, sum, sum_squares, stderr, pass })
    }
}

/// Samples per pixel before `--target-error` may stop a run: the standard
/// error it reads is itself estimated, and poorly from a few samples.
pub const MIN_SAMPLES_TO_STOP: u32 = 64;

/// How a ground-truth run went.
#[derive(Clone, Debug, serde::Serialize)]
pub struct GroundTruthRun {
    /// Samples per pixel accumulated.
    pub spp: u32,
    pub frames: u64,
    /// Bounce and shadow rays cast, at most (misses cast no shadow ray).
    pub rays: u64,
    /// Σ of the `trace` stage's GPU time over every frame, ms.
    pub trace_ms: f64,
    /// Over pixels whose indirect irradiance is above zero: the mean of the
    /// luminance of the standard error over the luminance of the mean.
    pub mean_relative_stderr: f64,
    pub lit_pixels: usize,
    /// Whether `--target-error` stopped it before `--spp`.
    pub reached_target: bool,
}

/// The luminance of linear RGB.
fn luminance(c: &[f32]) -> f64 {
    0.2126 * c[0] as f64 + 0.7152 * c[1] as f64 + 0.0722 * c[2] as f64
}

/// (mean relative standard error, lit pixels) of RGB `mean` and `stderr`.
pub fn relative_stderr(mean: &[f32], stderr: &[f32]) -> (f64, usize) {
    let (mut sum, mut lit) = (0.0, 0usize);
    for (m, e) in mean.chunks_exact(3).zip(stderr.chunks_exact(3)) {
        let l = luminance(m);
        if l > 0.0 {
            sum += luminance(e) / l;
            lit += 1;
        }
    }
    (if lit > 0 { sum / lit as f64 } else { 0.0 }, lit)
}

impl Renderer {
    /// Renders the ground truth: frames until `--spp` samples, or until the
    /// mean relative standard error over lit pixels is at most
    /// `--target-error` (checked after every frame); one frame in flight, so
    /// that the check sees the frame it follows.
    pub fn render_groundtruth(&mut self) -> Result<(TimingsAccumulator, GroundTruthRun)> {
        let gt = self.groundtruth.as_ref().expect("render_groundtruth is for the groundtruth technique");
        let (frames, target_error) = (gt.pass.frames(), self.settings.target_error);
        let pixels = self.settings.width as u64 * self.settings.height as u64;
        let mut measured = TimingsAccumulator::new(KEPT_FRAMES);
        let mut run = GroundTruthRun {
            spp: 0,
            frames: 0,
            rays: 0,
            trace_ms: 0.0,
            mean_relative_stderr: f64::INFINITY,
            lit_pixels: 0,
            reached_target: false,
        };
        for i in 0..frames {
            let (frame, _) = self.begin_frame(i)?;
            self.submit_frame(frame, &[], &[])?;
            for m in self.finish_frames()? {
                run.trace_ms += m.stages.iter().filter(|s| s.name == "trace").map(|s| s.ms()).sum::<f64>();
                measured.push(&m.stages, m.recomputed);
            }
            let gt = self.groundtruth.as_ref().expect("checked above");
            let samples = gt.pass.samples_in_frame(i);
            run.spp += samples;
            run.frames += 1;
            run.rays += pixels * samples as u64 * RAYS_PER_SAMPLE + if i == 0 { pixels } else { 0 };
            let last = i + 1 == frames;
            if target_error > 0.0 || last {
                let bytes = self.download(&[&self.indirect, &gt.stderr])?;
                let rgb = |b: &[u8]| super::readback::decode_rgb(IRRADIANCE_FORMAT, b);
                (run.mean_relative_stderr, run.lit_pixels) = relative_stderr(&rgb(&bytes[0]), &rgb(&bytes[1]));
                let settled = run.spp >= MIN_SAMPLES_TO_STOP;
                if settled && target_error > 0.0 && run.lit_pixels > 0 && run.mean_relative_stderr <= target_error as f64 {
                    run.reached_target = !last;
                    break;
                }
            }
        }
        Ok((measured, run))
    }
}
