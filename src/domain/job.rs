//! What a command asks for: a render (`RenderJob`), a bench (`BenchJob`),
//! the viewer (`ViewJob`), and the device they run on (`GpuRequest`). The
//! command line maps its arguments onto these (src/cli/); the checks here are
//! those no single argument can make, and name the options they concern.
use super::options::{InterleaveStages, Preset, Technique, VplVisibility};
use super::settings::Settings;
use crate::scene::{Camera, Light};
use crate::{Error, Result};
use std::path::PathBuf;

/// How final.png is exposed (EXR outputs are never affected).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Exposure {
    /// The 95th percentile of directly lit radiance maps to 0.8.
    Auto,
    Fixed(f32),
}

/// The device and the tools loaded with it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GpuRequest {
    /// A substring of the device's name or its index (None: discrete, else
    /// integrated, else CPU).
    pub device: Option<String>,
    /// Load VK_LAYER_KHRONOS_validation (an error if it is not installed).
    pub validation: bool,
    /// Capture this frame (counted from 0, warm-up included) with RenderDoc.
    pub renderdoc_capture: Option<u32>,
    /// The capture's path template.
    pub renderdoc_out: Option<PathBuf>,
    /// A full memory barrier before each stage's first timestamp, so that
    /// each span is the stage's own cost (`Profiler::set_serialize`); off:
    /// critical-path attribution. The images are the same either way.
    pub serialize_stages: bool,
}

impl GpuRequest {
    /// Checks the capture options against a run that renders `rendered`
    /// frames (None: until closed), said as `said(rendered)`; `loaded`
    /// when RenderDoc is loaded anyway (the viewer's --renderdoc).
    pub fn check_capture(&self, rendered: Option<u32>, said: impl FnOnce(u32) -> String, loaded: bool) -> Result<()> {
        if self.renderdoc_out.is_some() && self.renderdoc_capture.is_none() && !loaded {
            return Err(Error::arg(
                "--renderdoc-out",
                "captures nothing without --renderdoc-capture FRAME (or, in the viewer, --renderdoc)",
            ));
        }
        match (self.renderdoc_capture, rendered) {
            (Some(f), Some(n)) if f >= n => Err(Error::arg(
                "--renderdoc-capture",
                format!("frame {f} is not rendered: frames are counted from 0 and {}", said(n)),
            )),
            _ => Ok(()),
        }
    }
}

/// One render: the scene and what replaces its light and camera, the frames
/// to measure, the renderer's settings, and where the outputs go.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderJob {
    /// `cornell`, `corner`, or a .gltf/.glb path.
    pub scene: String,
    /// Lights replacing the scene's (empty: the scene's, `scene_lights`
    /// of them; a scene without any is lit by the default sun).
    pub lights: Vec<Light>,
    /// A camera replacing the scene's (None: its first, else a framing of its bounds).
    pub camera: Option<Camera>,
    /// Which of the scene's lights to use (`--light`: a comma-separated
    /// list of indices and names; None: all).
    pub scene_lights: Option<String>,
    /// Which of the scene's cameras to use (`--gltf-camera`; None: the first).
    pub scene_camera: Option<String>,
    /// Measured frames K (None: 10, 1 for exhaustive).
    pub frames: Option<u32>,
    /// Warm-up frames W (None: 3, 0 for exhaustive).
    pub warmup: Option<u32>,
    /// How final.png is exposed; `settings.exposure` is ignored (see `settings`).
    pub exposure: Exposure,
    pub out: PathBuf,
    pub gpu: GpuRequest,
    pub settings: Settings,
}

impl RenderJob {
    /// K and W: as given, else 10 and 3 (1 and 0 for exhaustive, whose
    /// frames are all alike and expensive).
    pub fn frames_and_warmup(&self) -> (u32, u32) {
        let exhaustive = self.settings.technique == Technique::Exhaustive;
        (self.frames.unwrap_or(if exhaustive { 1 } else { 10 }), self.warmup.unwrap_or(if exhaustive { 0 } else { 3 }))
    }

    /// The renderer's settings, with the exposure the first frames use (a
    /// fixed one, else 1 until the auto exposure is measured).
    pub fn settings(&self) -> Settings {
        let exposure = if let Exposure::Fixed(e) = self.exposure { e } else { 1.0 };
        Settings { exposure, ..self.settings.clone() }
    }

    /// Checks what no single option can: the capture frame is rendered, the
    /// cosine is one, the pattern's technique is interleaved and has a VPL
    /// for each sub-buffer.
    pub fn check(&self) -> Result<()> {
        let s = &self.settings;
        if s.technique == Technique::Groundtruth {
            if let Some((flag, _)) = [("--frames", self.frames), ("--warmup", self.warmup)].iter().find(|(_, v)| v.is_some()) {
                return Err(Error::arg(
                    *flag,
                    "groundtruth accumulates samples until --spp or --target-error, in frames of its own; it takes no frame counts",
                ));
            }
            let batches = s.spp.div_ceil(crate::trace::SAMPLES_PER_FRAME);
            return self.gpu.check_capture(Some(batches), |n| format!("--spp {} renders {n}", s.spp), false);
        }
        let (frames, warmup) = self.frames_and_warmup();
        self.gpu.check_capture(Some(frames + warmup), |n| format!("{n} are rendered ({warmup} warm-up + {frames})"), false)?;
        for (flag, cos) in [("--upsample-normal-cos", s.upsample_normal_cos), ("--edge-normal-cos", s.edge_normal_cos)] {
            if !(-1.0..=1.0).contains(&cos) {
                return Err(Error::arg(flag, format!("{cos} is not a cosine in [-1, 1]")));
            }
        }
        match (s.vpl_visibility, s.technique) {
            (VplVisibility::None, _) | (VplVisibility::Rays, Technique::Rsm | Technique::Sii | Technique::Exhaustive) => {}
            (VplVisibility::Ism, Technique::Sii) => {
                if let Some(points) = s.ism_points.filter(|&p| s.ism_points_per_vpl > p) {
                    return Err(Error::arg(
                        "--ism-points-per-vpl",
                        format!("{} is more than the {points} points of --ism-points it is taken from", s.ism_points_per_vpl),
                    ));
                }
                // ism.comp finds VPL i's first point as i × points per VPL in 32 bits.
                if s.vpls as u64 * s.ism_points_per_vpl as u64 > u32::MAX as u64 {
                    return Err(Error::arg(
                        "--ism-points-per-vpl",
                        format!(
                            "{} VPLs × {} points per VPL is {} projections a frame, more than the 2^32 the ism stage indexes",
                            s.vpls,
                            s.ism_points_per_vpl,
                            s.vpls as u64 * s.ism_points_per_vpl as u64
                        ),
                    ));
                }
            }
            (VplVisibility::Ism, Technique::Rsm | Technique::Exhaustive) => {
                return Err(Error::arg(
                    "--vpl-visibility",
                    format!(
                        "ism needs one global set of VPLs to render a map for each, which sii has; {}'s VPLs are {} (use rays)",
                        s.technique.name(),
                        if s.technique == Technique::Rsm {
                            "drawn around each receiver's own projection, a different set for every pixel"
                        } else {
                            "every RSM texel, one map each"
                        }
                    ),
                ));
            }
            (v, t) => {
                let why = if t == Technique::Groundtruth { "traces full visibility already" } else { "has no VPLs" };
                return Err(Error::arg(
                    "--vpl-visibility",
                    format!("{} is a visibility of VPLs, and {} {why}", v.name(), t.name()),
                ));
            }
        }
        let interleaved = s.pattern != (1, 1) || s.interleave == InterleaveStages::Always;
        if interleaved && !matches!(s.technique, Technique::Rsm | Technique::Sii) {
            return Err(Error::arg(
                "--pattern",
                format!("{}x{}: only rsm and sii are interleaved, not {}", s.pattern.0, s.pattern.1, s.technique.name()),
            ));
        }
        if interleaved && s.reconstruction == super::Reconstruction::Gaussian {
            let reach = crate::passes::blur::MAX_REACH;
            let (n, (radius, _)) = [s.pattern.0, s.pattern.1]
                .into_iter()
                .map(|n| (n, crate::passes::blur::kernel(n, s.blur_sigma)))
                .max_by_key(|(_, (r, _))| *r)
                .unwrap();
            if radius > reach {
                return Err(Error::arg(
                    "--blur-sigma",
                    format!(
                        "{} × a pattern of {n} is a Gaussian of radius {radius} pixels, beyond the blur's reach of {reach} (at most {})",
                        s.blur_sigma,
                        reach as f32 / (2.0 * n as f32)
                    ),
                ));
            }
        }
        let sub_buffers = s.pattern.0 * s.pattern.1;
        if interleaved && s.vpls < sub_buffers {
            return Err(Error::arg(
                "--vpls",
                format!(
                    "{} VPLs cannot light the {sub_buffers} sub-buffers of a {}x{} pattern (one at least each)",
                    s.vpls, s.pattern.0, s.pattern.1
                ),
            ));
        }
        Ok(())
    }
}

/// How a `vplab render` command line (its arguments after `render`) becomes
/// a job: `cli::render_job_for_bench`. The bench records each configuration
/// as such a line and renders what this parses it to, so that a row's
/// recorded command reproduces the row.
pub type RenderParser = fn(&[String]) -> Result<RenderJob>;

/// A bench: the preset and what overrides it (None: the preset's).
#[derive(Clone, Debug)]
pub struct BenchJob {
    pub preset: Preset,
    pub scene: String,
    /// The report folder (also the bench's state, for resuming).
    pub out: PathBuf,
    pub techniques: Option<Vec<Technique>>,
    pub vpls: Option<Vec<u32>>,
    pub patterns: Option<Vec<(u32, u32)>>,
    /// The grid's VPL visibilities (None: none, plus the preset's rows with visibility).
    pub visibilities: Option<Vec<VplVisibility>>,
    pub size: Option<(u32, u32)>,
    pub indirect_size: Option<(u32, u32)>,
    pub rsm_size: Option<(u32, u32)>,
    pub frames: Option<u32>,
    pub warmup: Option<u32>,
    pub seed: u64,
    pub gpu: GpuRequest,
    /// `vplab render` options for every configuration and the reference, as given.
    pub render_options: Vec<String>,
    /// Turns each configuration's command line into its job.
    pub parse: RenderParser,
    /// Also render the ground truth and measure every row against it.
    pub groundtruth: bool,
}

/// The viewer: the render it starts with (`render.settings`' size is the
/// window's), and its own options.
#[derive(Clone, Debug)]
pub struct ViewJob {
    pub render: RenderJob,
    /// Wait for vertical blank (FIFO), else present as fast as possible.
    pub vsync: bool,
    /// Load RenderDoc so that a key captures the next frame.
    pub renderdoc: bool,
    /// Scripted key presses: at frame FRAME, the key named KEY.
    pub press: Vec<(u32, String)>,
    /// Scripted window resizes: at frame FRAME, to WxH.
    pub resize: Vec<(u32, (u32, u32))>,
    /// Print the viewer's keys and exit.
    pub help_keys: bool,
}
