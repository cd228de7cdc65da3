//! The ground truth's resources (the traced scene, its running sums and
//! standard error) and its run: frames of `trace::SAMPLES_PER_FRAME`
//! samples until `--spp`, or until the relative standard error over lit
//! pixels (`relative_stderr`) reaches `--target-error`; pixels whose samples
//! were all zero are given a stated bound (`one_hit_bound`).
use super::{target, Renderer};
use crate::domain::Settings;
use crate::formats::IRRADIANCE_FORMAT;
use crate::passes::trace::{ray_count_buffer, read_ray_counts, TraceImages, TracePass, RAY_KINDS, TRACE_GROUPS};
use crate::passes::Samplers;
use crate::timings::{TimingsAccumulator, KEPT_FRAMES};
use crate::trace::TraceScene;
use crate::vk::{Buffer, Gpu, Image, ImageDesc, SetLayout};
use crate::Result;
use ash::vk as avk;
use std::sync::Arc;

pub(super) struct GroundTruth {
    pub(super) scene: TraceScene,
    pub(super) sum: Image,
    pub(super) peak: Image,
    pub(super) stderr: Image,
    /// The emitters' direct light summed over samples (rgb; w: samples):
    /// at output size where the scene has emitters, else 1x1 and unread.
    pub(super) direct_sum: Image,
    /// Σ of each sample group's values (passes::trace::TRACE_GROUPS layers).
    pub(super) group_sum: Image,
    /// The rays cast, by kind, counted on the GPU (passes::trace::RAY_KINDS).
    pub(super) ray_counts: Buffer,
    /// The standard error written for a pixel with geometry whose samples
    /// were all zero (set at the end of a run; `one_hit_bound`).
    pub(super) zero_pixel_stderr: Option<f32>,
    /// The largest value one sample can take (`largest_sample`).
    pub(super) largest_sample: f32,
    pub(super) pass: TracePass,
}

impl GroundTruth {
    #[allow(clippy::too_many_arguments)]
    pub(super) fn new(
        gpu: &Arc<Gpu>,
        s: &Settings,
        scene: &crate::scene::Scene,
        lights: &crate::lights::FrameLights,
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
        let peak = target(gpu, "trace.peak", IRRADIANCE_FORMAT, w, h, storage)?;
        let stderr = target(gpu, "trace.stderr", IRRADIANCE_FORMAT, w, h, storage)?;
        let (dw, dh) = if traced.emitter_count > 0 { (w, h) } else { (1, 1) };
        let direct_sum = target(gpu, "trace.direct_sum", IRRADIANCE_FORMAT, dw, dh, storage)?;
        let groups = ImageDesc { layers: TRACE_GROUPS, array: true, ..ImageDesc::new_2d(IRRADIANCE_FORMAT, w, h, storage) };
        let group_sum = Image::new(gpu, "trace.group_sum", groups)?;
        let images = TraceImages {
            sum: &sum,
            peak: &peak,
            direct,
            indirect,
            stderr: &stderr,
            direct_sum: &direct_sum,
            group_sum: &group_sum,
        };
        let ray_counts = ray_count_buffer(gpu)?;
        let pass = TracePass::new(gpu, frame_layout, samplers, gbuffer, &traced, &images, &ray_counts, s.spp, s.seed)?;
        let min_distance = s.direct_min_distance * scene.bounds.diagonal();
        let emitted = emitted_bound(&traced.emissive_triangles, &scene.materials, min_distance);
        let largest_sample = largest_sample(&lights.lights, min_distance, emitted);
        Ok(GroundTruth {
            scene: traced,
            sum,
            peak,
            stderr,
            direct_sum,
            group_sum,
            ray_counts,
            zero_pixel_stderr: None,
            largest_sample,
            pass,
        })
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
    /// Rays cast, counted on the GPU where each was traced: no ray for a
    /// background pixel, a light ray's hit facing away from the pixel, or a
    /// surface the light cannot reach (outside a spot's cone, facing away).
    pub rays: u64,
    /// `rays` by kind, in the order of `passes::trace::RAY_KINDS`.
    pub rays_by_kind: [u64; RAY_KINDS.len()],
    /// Ray origins that were not finite (shaders/common/ray_offset.glsl):
    /// 0 unless a point or normal was; the tests fail on any.
    pub non_finite_ray_origins: u64,
    /// Invocations whose loops lavapipe cut short (its loop limiter,
    /// shaders/common/loop_limit.glsl): 0 unless a pixel's samples and
    /// their traversals passed it; the tests fail on any.
    pub loops_cut: u64,
    /// Σ of the `trace` stage's GPU time over every frame, ms.
    pub trace_ms: f64,
    /// Over pixels whose indirect irradiance is above zero (lit): the
    /// relative standard error of the image, √mean(se²) / mean(E) of their
    /// luminance (`relative_stderr`).
    pub relative_stderr: f64,
    pub lit_pixels: usize,
    /// Pixels with geometry whose every sample was zero, and the standard
    /// error written for them (`one_hit_bound`; 0 when there are none).
    pub zero_pixels: usize,
    pub zero_pixel_stderr: f32,
    /// Whether `--target-error` stopped it before `--spp`.
    pub reached_target: bool,
}

impl GroundTruthRun {
    /// Rays cast per second of the `trace` stage's GPU time.
    pub fn rays_per_second(&self) -> f64 {
        self.rays as f64 / (self.trace_ms * 1e-3).max(1e-9)
    }
}

/// The luminance of linear RGB.
fn luminance(c: &[f32]) -> f64 {
    0.2126 * c[0] as f64 + 0.7152 * c[1] as f64 + 0.0722 * c[2] as f64
}

/// (relative standard error, lit pixels) of RGB `mean` and `stderr`: over
/// the pixels whose mean's luminance is above zero, √mean(L(se)²) /
/// mean(L(E)): the RMS of the standard error relative to the image's mean
/// level, which dim pixels (whose own relative error is large) cannot
/// dominate, unlike the mean of each pixel's se / E. Infinite with no lit
/// pixel.
pub fn relative_stderr(mean: &[f32], stderr: &[f32]) -> (f64, usize) {
    let (mut squares, mut level, mut lit) = (0.0, 0.0, 0usize);
    for (m, e) in mean.chunks_exact(3).zip(stderr.chunks_exact(3)) {
        let l = luminance(m);
        if l > 0.0 {
            squares += luminance(e).powi(2);
            level += l;
            lit += 1;
        }
    }
    if lit == 0 {
        return (f64::INFINITY, 0);
    }
    ((squares / lit as f64).sqrt() / (level / lit as f64), lit)
}

/// The standard error given to a pixel whose n samples were all zero: the
/// standard error of its mean had one of them been `peak` (one nonzero
/// sample v among n has mean v/n and standard error v/n). `peak` is the
/// largest channel of any sample of the image, or, when every sample of
/// the image was zero, the largest a sample can take (`largest_sample`). A
/// bound in that sense, not an estimate: the pixel's own samples say
/// nothing of its error.
pub fn one_hit_bound(peak: f32, samples: u32) -> f32 {
    peak / samples.max(1) as f32
}

/// The largest value one sample of shaders/trace.comp can take: each of its
/// two strategies adds f/(p_a + p_b) ≤ f/p_a = ρ(y)·E(y) (balance
/// heuristic, p_a = cosθ/π), with ρ ≤ 1 and E(y) at most the sum of the
/// lights' irradiance at the distance clamp `min_distance` (a sun's
/// irradiance); a light chosen by power (beyond
/// `lights::TRACE_EVERY_LIGHT_MAX`) divides its term by its probability.
/// Emitters add `emitted` (`emitted_bound`); their patch lights are not traced.
pub fn largest_sample(lights: &[crate::gpu_types::GpuLight], min_distance: f32, emitted: f32) -> f32 {
    let lights: Vec<_> = lights.iter().filter(|l| l.kind != crate::gpu_types::LIGHT_PATCH).collect();
    let e = |l: &&crate::gpu_types::GpuLight| {
        let strength = l.color.iter().copied().fold(0.0f32, f32::max);
        if l.kind == crate::gpu_types::LIGHT_DIRECTIONAL {
            strength
        } else {
            strength / (min_distance * min_distance).max(f32::MIN_POSITIVE)
        }
    };
    if lights.len() <= crate::lights::TRACE_EVERY_LIGHT_MAX {
        return 2.0 * lights.iter().map(e).sum::<f32>() + emitted;
    }
    let chosen = lights.iter().map(|l| e(l) as f64 / (l.select_probability as f64).max(1e-300)).fold(0.0, f64::max);
    (2.0 * chosen + emitted as f64).min(f32::MAX as f64) as f32
}

/// The largest irradiance one sample of the emitters' can give a surface
/// (shaders/trace.comp's `emitted_irradiance`): each half adds at most
/// L·cosθ/p_light, p_light = (P_t/A_t)·d²/cosθ_z with d at least
/// `min_distance`, L at most the brightest triangle's radiance (its
/// texture's texels at most 1).
pub fn emitted_bound(
    triangles: &[crate::scene::emitters::EmissiveTriangle],
    materials: &[crate::scene::Material],
    min_distance: f32,
) -> f32 {
    let total: f64 = triangles.iter().map(|t| t.weight()).sum();
    let d2 = (min_distance as f64 * min_distance as f64).max(f64::MIN_POSITIVE);
    let bound = triangles
        .iter()
        .map(|t| {
            let m = &materials[t.material as usize];
            let l = m.emissive.iter().copied().fold(0.0f32, f32::max) as f64;
            let area_pdf = t.weight() / total / t.area;
            2.0 * l / (area_pdf * d2)
        })
        .fold(0.0, f64::max);
    bound.min(f32::MAX as f64) as f32
}

impl Renderer {
    /// Renders the ground truth: frames until `--spp` samples, or until the
    /// relative standard error over lit pixels (`relative_stderr`) is at most
    /// `--target-error` (checked after every frame); one frame in flight, so
    /// that the check sees the frame it follows.
    pub fn render_groundtruth(&mut self) -> Result<(TimingsAccumulator, GroundTruthRun)> {
        let gt = self.groundtruth.as_ref().expect("render_groundtruth is for the groundtruth technique");
        let (frames, target_error) = (gt.pass.frames(), self.settings.target_error);
        let mut measured = TimingsAccumulator::new(KEPT_FRAMES);
        let mut run = GroundTruthRun {
            spp: 0,
            frames: 0,
            rays: 0,
            rays_by_kind: [0; RAY_KINDS.len()],
            non_finite_ray_origins: 0,
            loops_cut: 0,
            trace_ms: 0.0,
            relative_stderr: f64::INFINITY,
            lit_pixels: 0,
            zero_pixels: 0,
            zero_pixel_stderr: 0.0,
            reached_target: false,
        };
        for i in 0..frames {
            let (frame, _) = self.begin_frame(i)?;
            self.submit_frame(frame, &[], &[])?;
            for m in self.finish_frames()? {
                run.trace_ms += m.stages.iter().filter(|s| s.name == "trace").map(|s| s.ms()).sum::<f64>();
                measured.push(&m.stages, m.recomputed, m.rays);
            }
            let gt = self.groundtruth.as_ref().expect("checked above");
            let samples = gt.pass.samples_in_frame(i);
            run.spp += samples;
            run.frames += 1;
            let last = i + 1 == frames;
            if target_error > 0.0 || last {
                let bytes = self.download(&[&self.indirect, &gt.stderr])?;
                let rgb = |b: &[u8]| super::readback::decode_rgb(IRRADIANCE_FORMAT, b);
                (run.relative_stderr, run.lit_pixels) = relative_stderr(&rgb(&bytes[0])?, &rgb(&bytes[1])?);
                let settled = run.spp >= MIN_SAMPLES_TO_STOP;
                if settled && target_error > 0.0 && run.lit_pixels > 0 && run.relative_stderr <= target_error as f64 {
                    run.reached_target = !last;
                    break;
                }
            }
        }
        // Every frame has retired (one in flight, each finished above).
        let gt = self.groundtruth.as_ref().expect("checked above");
        let counts = read_ray_counts(&gt.ray_counts);
        (run.rays_by_kind, run.non_finite_ray_origins, run.loops_cut) =
            (counts.by_kind, counts.non_finite_origins, counts.loops_cut);
        run.rays = run.rays_by_kind.iter().sum();
        // Pixels with geometry and no nonzero sample get the one-hit bound.
        let bytes = self.download(&[&gt.sum, &gt.peak, &self.gbuffer.normal])?;
        let rgba = |i: usize| super::readback::decode_rgba(IRRADIANCE_FORMAT, &bytes[i]);
        let (sum, peaks) = (rgba(0)?, rgba(1)?);
        let normal = super::readback::decode_rgba(self.gbuffer.normal.desc.format, &bytes[2])?;
        let peak = peaks.chunks_exact(4).map(|c| c[3]).fold(0.0f32, f32::max);
        run.zero_pixels =
            sum.chunks_exact(4).zip(normal.chunks_exact(4)).filter(|(s, n)| n[3] != 0.0 && s[..3] == [0.0; 3]).count();
        if run.zero_pixels > 0 {
            run.zero_pixel_stderr = one_hit_bound(if peak > 0.0 { peak } else { gt.largest_sample }, run.spp);
        }
        let stderr = run.zero_pixel_stderr;
        self.groundtruth.as_mut().expect("checked above").zero_pixel_stderr = Some(stderr);
        Ok((measured, run))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The relative standard error is the RMS standard error over the mean
    /// level: a dim pixel with a large relative error does not dominate it,
    /// as it did the mean of each pixel's se / E.
    #[test]
    fn relative_stderr_is_rms_over_the_mean_level() {
        // Grey pixels (luminance = the value): three at 1 ± 0.01, one at
        // 0.001 ± 0.001 (100% relative), one dark (not lit).
        let mean = [1.0f32, 1.0, 1.0, 0.001, 0.0].iter().flat_map(|&v| [v; 3]).collect::<Vec<_>>();
        let stderr = [0.01f32, 0.01, 0.01, 0.001, 0.0].iter().flat_map(|&v| [v; 3]).collect::<Vec<_>>();
        let (e, lit) = relative_stderr(&mean, &stderr);
        assert_eq!(lit, 4);
        let want = ((3.0 * 1e-4 + 1e-6) / 4.0f64).sqrt() / ((3.0 + 0.001) / 4.0);
        assert!((e - want).abs() < 1e-6 * want, "{e} vs {want}");
        // The old measure, mean(se / E), was 0.2575 here: the dim pixel's 1.
        assert!(e < 0.012, "{e}");
        // No lit pixel: no error can be stated.
        assert_eq!(relative_stderr(&[0.0; 3], &[0.0; 3]), (f64::INFINITY, 0));
        // One sample v among n: the mean v/n has standard error v/n.
        assert_eq!(one_hit_bound(6.4, 64), 0.1);
    }
}
