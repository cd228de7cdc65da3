//! The command line (SPEC §1): clap's definitions, and their mapping onto
//! the domain's jobs (`crate::domain`), which is all the rest of vplab sees.
//! Every flag lists its default in --help.
use crate::domain::{
    BenchJob, Choice, Exposure, GatherWeights, GpuRequest, InterleaveStages, LightBudget, OffsetFormat, PositionFormat,
    Precision, Preset, Reconstruction, RenderJob, Settings, SplatCoverage, SplatDraws, SplitMethod, SubsetWeights, Technique,
    ViewJob, VplAssign, VplDiscArea, VplSampling, VplVisibility,
};
use crate::scene;
use crate::{Error, Result};
use clap::builder::PossibleValue;
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

mod manual;
mod parse;
pub use manual::manual_markdown;
use parse::*;
pub use parse::{parse_pattern, parse_size};

/// clap's view of the domain's choices: their names and help come from
/// `crate::domain` (one definition), clap only lists them.
macro_rules! value_enums {
    ($($ty:ty),+ $(,)?) => {$(
        impl ValueEnum for $ty {
            fn value_variants<'a>() -> &'a [Self] {
                <$ty as Choice>::ALL
            }
            fn to_possible_value(&self) -> Option<PossibleValue> {
                let value = PossibleValue::new(Choice::name(*self));
                Some(match Choice::help(*self) {
                    Some(help) => value.help(help),
                    None => value,
                })
            }
        }
    )+};
}

value_enums!(
    Technique,
    Preset,
    Precision,
    GatherWeights,
    OffsetFormat,
    VplSampling,
    LightBudget,
    VplDiscArea,
    PositionFormat,
    SplatDraws,
    SplatCoverage,
    VplVisibility,
    SplitMethod,
    Reconstruction,
    VplAssign,
    SubsetWeights,
    InterleaveStages,
);

/// What `vplab --help` opens with: the README's first paragraph.
const ABOUT: &str = "vplab: a Vulkan research renderer for one-bounce indirect light from virtual point lights \
(reflective shadow maps, splatting indirect illumination, and interleaved sampling of both), with every stage \
timed on the GPU and every image measured against an exhaustive sum and a ray-traced ground truth.

With no command, vplab runs the quick bench on the built-in Cornell box and writes ./vplab-report/report.md.";

/// Where `vplab --help` sends a reader next.
const MANUAL: &str = "`vplab COMMAND --help` lists a command's flags with their defaults. \
The manual is docs/ in vplab's source tree: docs/cli.md (every command, flag, output file), \
docs/timings.md (every timings.json key), docs/techniques.md, docs/bench.md.";

#[derive(Parser, Debug)]
#[command(name = "vplab", version, about = ABOUT, after_help = MANUAL)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Subcommand, Debug)]
// Parsed once per run: the size of the render variant does not matter.
#[allow(clippy::large_enum_variant)]
pub enum Command {
    /// Render one configuration: final.png, the irradiance and G-buffer EXRs, timings.json with every stage's GPU time.
    Render(RenderArgs),
    /// Sweep techniques × VPL counts × patterns × visibilities; report speed against error (report.md, results.csv, charts).
    Bench(BenchArgs),
    /// Compare two EXR images: SSD, RMSE, relMSE, PSNR and mean FLIP (SPEC §6).
    Compare(CompareArgs),
    /// Open a window on any configuration: fly, switch technique, pattern and buffer, watch the stage times.
    View(ViewArgs),
    /// Describe a scene: triangles, bounds, materials, textures, lights, cameras, and what is approximated or ignored; and the memory this process may use.
    Info(InfoArgs),
}

#[derive(Args, Debug)]
pub struct InfoArgs {
    /// `cornell`, `corner`, `cornell-lights`, or a .gltf/.glb path.
    pub scene: String,
    /// Also write the scene as loaded into DIR, for another renderer: one PLY per draw (world-space positions and normals; an emitter's normals its triangles' winding, the side that emits) and scene.json (each file's base colour and emission, the lights, the cameras; textures are not written).
    #[arg(long, value_name = "DIR")]
    pub export: Option<std::path::PathBuf>,
}

/// Device and validation options shared by every GPU command.
#[derive(Args, Debug, Clone)]
pub struct GpuArgs {
    /// Vulkan device: a substring of its name or its index (default: discrete, else integrated, else CPU).
    #[arg(long)]
    pub device: Option<String>,
    /// Load VK_LAYER_KHRONOS_validation (an error if it is not installed); off by default.
    #[arg(long)]
    pub validation: bool,
    /// Capture frame FRAME (counted from 0, warm-up frames included) with RenderDoc's in-app API; needs librenderdoc.so.
    #[arg(long, value_name = "FRAME")]
    pub renderdoc_capture: Option<u32>,
    /// Capture path template; RenderDoc appends _capture.rdc (render: PATH, default OUT/TECHNIQUE_frameN; bench: PATH/ID, default OUT/captures/ID; view: PATH_frameN, default OUT/view_frameN).
    #[arg(long, value_name = "PATH")]
    pub renderdoc_out: Option<PathBuf>,
    /// Time each stage on its own: a full memory barrier before its first timestamp, so that no stage overlaps the one before it (default: off, critical-path attribution; the images are the same). Bench: every configuration's render.
    #[arg(long)]
    pub serialize_stages: bool,
}

impl GpuArgs {
    pub fn request(&self) -> GpuRequest {
        GpuRequest {
            device: self.device.clone(),
            validation: self.validation,
            renderdoc_capture: self.renderdoc_capture,
            renderdoc_out: self.renderdoc_out.clone(),
            serialize_stages: self.serialize_stages,
        }
    }
}

#[derive(Args, Debug, Clone)]
pub struct RenderArgs {
    /// cornell, corner, cornell-lights (the box lit by three lights), or a .gltf/.glb path.
    #[arg(long, default_value = "cornell")]
    pub scene: String,
    /// What lights the scene: direct light only, or one of the indirect techniques (docs/techniques.md).
    #[arg(long, value_enum, default_value = "direct")]
    pub technique: Technique,
    /// Number of VPLs: samples per pixel of the RSM gather, splats of SII.
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub vpls: u32,
    /// RSM gather disc radius r_max as a fraction of the RSM's diagonal (1 covers the whole map from any texel).
    #[arg(long, default_value_t = 1.0, value_parser = parse_positive_f32, allow_negative_numbers = true)]
    pub rsm_radius: f32,
    /// RSM gather weights: consistent (2π r_max² ξ1 / N, SPEC §4) or the paper's ξ1².
    #[arg(long, value_enum, default_value = "consistent")]
    pub rsm_weights: GatherWeights,
    /// Precision of the stored gather offsets, a 1D texture (auto: R16G16_SFLOAT where rounding moves no sample by more than half a texel, else R32G32_SFLOAT; f16 beyond that is refused).
    #[arg(long, value_enum, default_value = "auto")]
    pub rsm_offsets: OffsetFormat,
    /// Precision of the RSM's flux image (RGBA16F or RGBA32F).
    #[arg(long, value_enum, default_value = "f16")]
    pub rsm_flux: Precision,
    /// k of the regularised VPL kernel Φ cosθp cosθ / (π d² + k·A), A the area of the VPL's patch; 0 is the point kernel.
    #[arg(long, default_value_t = 2.0, value_parser = parse_nonneg_f32, allow_negative_numbers = true)]
    pub vpl_disc_scale: f32,
    /// Smallest VPL-to-receiver distance the kernel's d² sees, as a fraction of the scene's bounding-box diagonal.
    #[arg(long, default_value_t = 1e-5, value_parser = parse_positive_f32, allow_negative_numbers = true)]
    pub vpl_min_distance: f32,
    /// Upsampling: least cosine between the normals of a pixel and a low-resolution sample it interpolates.
    #[arg(long, default_value_t = 0.9, allow_negative_numbers = true)]
    pub upsample_normal_cos: f32,
    /// Upsampling: largest distance of a sample from the pixel's tangent plane, as a fraction of the pixel's camera distance.
    #[arg(long, default_value_t = 0.02, value_parser = parse_nonneg_f32, allow_negative_numbers = true)]
    pub upsample_plane_tolerance: f32,
    /// Interleaving's reconstruction: least cosine between the normals of neighbouring pixels on one surface (its discontinuity test; a curved surface turns up to this much per pixel and stays one surface).
    #[arg(long, default_value_t = 0.5, allow_negative_numbers = true)]
    pub edge_normal_cos: f32,
    /// SII: how the VPLs are chosen from the RSM: a regular grid, or importance sampling of the flux by hierarchical warping.
    #[arg(long, value_enum, default_value = "importance")]
    pub vpl_sampling: VplSampling,
    /// SII: format of the VPL positions texture (auto: R16G16_SFLOAT where it addresses every RSM texel, else R32G32_SFLOAT).
    #[arg(long, value_enum, default_value = "auto")]
    pub vpl_positions: PositionFormat,
    /// SII: the kernel's disc k·area for a VPL carrying w texels' flux: represented (w·A_p: physically bounded, biased low at finite N, e.g. −4…−16% of exhaustive at 64 VPLs, −0.1…−2.6% at 1024) or texel (A_p: unbiased, brighter near receivers).
    #[arg(long, value_enum, default_value = "represented")]
    pub vpl_disc_area: VplDiscArea,
    /// SII: each grid cell's point uniform in the cell, from --seed (true: unbiased over seeds), or the cell's centre (false: a fixed quadrature, the thesis' regular grid).
    #[arg(long, default_value_t = true, action = clap::ArgAction::Set)]
    pub vpl_jitter: bool,
    /// SII: one instanced draw for all splats, or one draw call per VPL.
    #[arg(long, value_enum, default_value = "instanced")]
    pub splat_draws: SplatDraws,
    /// SII: t, where a splat stops: its VPL adds less than t × its 1/N share of the bounce's mean irradiance over the scene's surface (0: unbounded splats).
    #[arg(long, default_value_t = 0.1, value_parser = parse_nonneg_f32, allow_negative_numbers = true)]
    pub splat_threshold: f32,
    /// SII: depth-test bounded splats against the receivers (true or false; unbounded splats never are).
    #[arg(long, default_value_t = true, action = clap::ArgAction::Set)]
    pub splat_depth_test: bool,
    /// SII: what a bounded splat covers: its lobe's screen rectangle, or the whole buffer (the same image; for measuring what the bound saves).
    #[arg(long, value_enum, default_value = "lobe")]
    pub splat_coverage: SplatCoverage,
    /// Interleaving pattern NxM (N columns by M rows); 1x1 is not interleaved (rsm, sii).
    #[arg(long, default_value = "1x1", value_parser = parse_pattern)]
    pub pattern: (u32, u32),
    /// Interleaving: how the lighting reads the G-buffer in sub-buffers: in place (none: no split pass), or split first by remap (two lookup-texture passes, as the thesis) or direct (one compute pass); the Gaussian reconstruction's merge uses the same method (direct for none).
    #[arg(long, value_enum, default_value = "none")]
    pub split: SplitMethod,
    /// Interleaving: how the lit sub-buffers become one image: an edge-aware box over the NxM block read in place (box), or the thesis' merge, discontinuity and Gaussian blur (gaussian).
    #[arg(long, value_enum, default_value = "box")]
    pub reconstruction: Reconstruction,
    /// Interleaving: which VPLs (SII) or gather samples (RSM) light each sub-buffer.
    #[arg(long, value_enum, default_value = "strided")]
    pub vpl_assign: VplAssign,
    /// Interleaving: a subset's VPLs weigh (measure of all VPLs)/(measure of the subset's) times their full-estimate weight (scaled; N_vpl/|subset| for equal measures), or the same (unscaled, the thesis' SII).
    #[arg(long, value_enum, default_value = "scaled")]
    pub subset_weights: SubsetWeights,
    /// Interleaving: run its stages for patterns other than 1x1 (auto), or always (1x1 too: their fixed cost; the same image).
    #[arg(long, value_enum, default_value = "auto")]
    pub interleave: InterleaveStages,
    /// Interleaving, --reconstruction gaussian: σ of the geometry-aware blur, as a fraction of the pattern's size along each axis (truncated at 2σ).
    #[arg(long, default_value_t = 0.5, value_parser = parse_positive_f32, allow_negative_numbers = true)]
    pub blur_sigma: f32,
    /// VPL-to-receiver visibility (rsm, sii, exhaustive, and the upsample's recomputation): none (the thesis: no cost; light leaks through occluders, the bias the ground truth measures), rays (a shadow ray through the ground truth's BVH for every receiver-VPL pair evaluated: exact, one ray per gather sample or splat fragment, interleaving divides them by N·M like the lighting; leaves only the RSM's discretisation), or ism (sii only: imperfect shadow maps, one paraboloid map per VPL from --ism-points-per-vpl points, a stage `ism` costing VPLs × points; leaks near contact within --ism-bias and through thin or sparsely sampled geometry).
    #[arg(long, value_enum, default_value = "none")]
    pub vpl_visibility: VplVisibility,
    /// ISM: points spread uniformly over the scene's area once per scene, from which each VPL takes its own run (VPL i the points i·P + j, P = --ism-points-per-vpl, modulo the set's size: disjoint while the set holds N·P). auto: N·P, at most 2^24 and what the device's storage-buffer range holds.
    #[arg(long, default_value = "auto", value_parser = parse_ism_points)]
    pub ism_points: AutoCount,
    /// ISM: points each VPL's map is rendered from (its own run of --ism-points).
    #[arg(long, default_value_t = 4096, value_parser = clap::value_parser!(u32).range(1..=1 << 20))]
    pub ism_points_per_vpl: u32,
    /// ISM: side of each VPL's paraboloid depth map in texels (a power of two, 4 to 64), each kept with its pull-push pyramid in the buffer ism.maps.
    #[arg(long, default_value_t = 32, value_parser = parse_ism_size)]
    pub ism_size: u32,
    /// ISM: invocations that render one VPL's map: 1 (a workgroup renders 64 VPLs), 64 (a workgroup per VPL, atomics and barriers), or auto (1 on a CPU device, 64 on a GPU). The maps are the same bits either way.
    #[arg(long, default_value = "auto", value_parser = parse_ism_threads)]
    pub ism_threads_per_vpl: AutoCount,
    /// ISM: depth-test bias, as a fraction of the scene's bounding-box diagonal (larger: fewer false shadows from sparse points, more light leaking near contact).
    #[arg(long, default_value_t = 0.01, value_parser = parse_nonneg_f32, allow_negative_numbers = true)]
    pub ism_bias: f32,
    /// Output resolution.
    #[arg(long, default_value = "1280x768", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Indirect buffer resolution (rsm, sii).
    #[arg(long, default_value = "512x512", value_parser = parse_size)]
    pub indirect_size: (u32, u32),
    /// Reflective shadow map resolution (rsm, sii, exhaustive).
    #[arg(long, default_value = "1280x768", value_parser = parse_size)]
    pub rsm_size: (u32, u32),
    /// Shadow map resolution (square).
    #[arg(long, default_value_t = 2048, value_parser = clap::value_parser!(u32).range(16..=16384))]
    pub shadow_size: u32,
    /// Measured frames K (default 10; 1 for exhaustive).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=100000))]
    pub frames: Option<u32>,
    /// Warm-up frames W, rendered but not measured (default 3; 0 for exhaustive).
    #[arg(long, value_parser = clap::value_parser!(u32).range(0..=100000))]
    pub warmup: Option<u32>,
    /// Output folder.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Random seed (sampling patterns).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Directional light DIR[:E]: x,y,z is the direction the light travels, E the irradiance (scalar or r,g,b; default 3). May be repeated; the --sun, --spot and --point lights together replace the scene's (suns first, then spots, then points).
    #[arg(long, allow_hyphen_values = true, action = clap::ArgAction::Append)]
    pub sun: Vec<String>,
    /// Spot light POS:DIR:ANGLE[:I]: outer half-angle in degrees, I the intensity (scalar or r,g,b; default 1). May be repeated, as --sun.
    #[arg(long, allow_hyphen_values = true, action = clap::ArgAction::Append)]
    pub spot: Vec<String>,
    /// With --spot: the inner cone's half-angle in degrees, where the falloff begins (default 0.8 × the outer; equal to it: a hard edge); once for every spot, or once per --spot in order.
    #[arg(long, requires = "spot", value_parser = parse_nonneg_f32, action = clap::ArgAction::Append)]
    pub spot_inner: Vec<f32>,
    /// Point light POS[:I]: I the radiant intensity (scalar or r,g,b; default 1). May be repeated, as --sun.
    #[arg(long, allow_hyphen_values = true, action = clap::ArgAction::Append)]
    pub point: Vec<String>,
    /// Camera EYE:TARGET[:FOV] replacing the scene's: vertical field of view in degrees (default 45).
    #[arg(long, allow_hyphen_values = true)]
    pub camera: Option<String>,
    /// The scene's lights to use: all, or a comma-separated list of indices (from 0, in node order) and names (`vplab info SCENE` lists them). A scene without lights is lit by a default sun.
    #[arg(long, value_name = "all|LIST", default_value = "all", conflicts_with_all = ["sun", "spot", "point"])]
    pub light: String,
    /// How the lights share the VPLs (sii) or gather samples (rsm): flux (in proportion to each one's reflected flux, measured in its own RSM; one each at least) or equal.
    #[arg(long, default_value = "flux")]
    pub light_budget: LightBudget,
    /// Lights each emissive surface of the scene becomes for rsm, sii, exhaustive and their direct light: points stratified by flux over its triangles, each a cosine lobe on the surface with its own cube of maps, sharing the VPL budget by flux with the other lights (the ground truth samples the surfaces themselves).
    #[arg(long, value_name = "K", default_value_t = crate::domain::settings::DEFAULT_EMITTER_SAMPLES, value_parser = clap::value_parser!(u32).range(1..=1024))]
    pub emitter_samples: u32,
    /// The scene's perspective camera to use, by index (from 0, in node order) or name (default: its first; `vplab info SCENE` lists them).
    #[arg(long, value_name = "INDEX|NAME", conflicts_with = "camera")]
    pub gltf_camera: Option<String>,
    /// Multiplier on radiance before the tone map, or auto: the 95th percentile of directly lit radiance maps to 0.8.
    #[arg(long, default_value = "auto", value_parser = parse_exposure, allow_negative_numbers = true)]
    pub exposure: Exposure,
    /// Shadow lookup offset along the surface normal, in shadow-map texels.
    #[arg(long, default_value_t = 1.5, value_parser = parse_nonneg_f32, allow_negative_numbers = true)]
    pub shadow_normal_offset: f32,
    /// Most VPL kernel evaluations one dispatch of the exhaustive sum (and of its upsample's recomputation) may do: lower it for GPUs with short watchdogs.
    #[arg(long, default_value_t = 1 << 30, value_parser = clap::value_parser!(u64).range(1..))]
    pub dispatch_evaluations: u64,
    /// Ground truth: most samples per pixel (each a cosine-weighted bounce ray and a ray from the light, combined by MIS); it stops earlier at --target-error.
    #[arg(long, default_value_t = 512, value_parser = parse_spp)]
    pub spp: u32,
    /// Ground truth: stop once the relative standard error over lit pixels, √mean(se²) / mean(E) of their luminance, is at most E (0: always --spp samples).
    #[arg(long, default_value_t = 0.01, value_parser = parse_nonneg_f32, allow_negative_numbers = true)]
    pub target_error: f32,
    #[command(flatten)]
    pub gpu: GpuArgs,
}

impl RenderArgs {
    /// Parses `vplab render ARGS…` (for the default job and tests).
    pub fn parse_args(args: &[&str]) -> std::result::Result<RenderArgs, clap::Error> {
        let argv = ["vplab", "render"].iter().chain(args.iter());
        match Cli::try_parse_from(argv)?.command {
            Some(Command::Render(r)) => Ok(r),
            _ => unreachable!("the render subcommand was given"),
        }
    }

    /// The job these arguments ask for (the lights and camera parsed).
    pub fn job(&self) -> Result<RenderJob> {
        let inner = |i: usize| match self.spot_inner.len() {
            0 => Ok(None),
            1 => Ok(Some(self.spot_inner[0])),
            n if n == self.spot.len() => Ok(Some(self.spot_inner[i])),
            n => {
                Err(Error::arg("--spot-inner", format!("{n} values for {} spots: give one, or one per --spot", self.spot.len())))
            }
        };
        let mut lights = Vec::new();
        for s in &self.sun {
            lights.push(scene::parse_sun(s)?);
        }
        for (i, s) in self.spot.iter().enumerate() {
            lights.push(scene::parse_spot(s, inner(i)?)?);
        }
        for s in &self.point {
            lights.push(scene::parse_point(s)?);
        }
        Ok(RenderJob {
            scene: self.scene.clone(),
            lights,
            camera: self.camera.as_deref().map(scene::parse_camera).transpose()?,
            scene_lights: (self.light != "all").then(|| self.light.clone()),
            scene_camera: self.gltf_camera.clone(),
            frames: self.frames,
            warmup: self.warmup,
            exposure: self.exposure,
            out: self.out.clone(),
            gpu: self.gpu.request(),
            settings: self.settings(),
        })
    }

    /// The renderer's settings these arguments ask for.
    fn settings(&self) -> Settings {
        Settings {
            technique: self.technique,
            width: self.size.0,
            height: self.size.1,
            shadow_size: self.shadow_size,
            indirect_width: self.indirect_size.0,
            indirect_height: self.indirect_size.1,
            rsm_width: self.rsm_size.0,
            rsm_height: self.rsm_size.1,
            vpls: self.vpls,
            rsm_radius: self.rsm_radius,
            gather_weights: self.rsm_weights,
            offsets_format: self.rsm_offsets,
            flux_precision: self.rsm_flux,
            seed: self.seed,
            vpl_disc_scale: self.vpl_disc_scale,
            vpl_min_distance: self.vpl_min_distance,
            upsample_normal_cos: self.upsample_normal_cos,
            upsample_plane_tolerance: self.upsample_plane_tolerance,
            edge_normal_cos: self.edge_normal_cos,
            vpl_sampling: self.vpl_sampling,
            light_budget: self.light_budget,
            emitter_samples: self.emitter_samples,
            vpl_positions: self.vpl_positions,
            vpl_disc_area: self.vpl_disc_area,
            splat_draws: self.splat_draws,
            splat_threshold: self.splat_threshold,
            splat_depth_test: self.splat_depth_test,
            splat_coverage: self.splat_coverage,
            pattern: self.pattern,
            interleave: self.interleave,
            split: self.split,
            reconstruction: self.reconstruction,
            vpl_assign: self.vpl_assign,
            subset_weights: self.subset_weights,
            blur_sigma: self.blur_sigma,
            shadow_normal_offset: self.shadow_normal_offset,
            vpl_jitter: self.vpl_jitter,
            dispatch_evaluations: self.dispatch_evaluations,
            vpl_visibility: self.vpl_visibility,
            ism_points: self.ism_points.0,
            ism_threads_per_vpl: self.ism_threads_per_vpl.0,
            ism_points_per_vpl: self.ism_points_per_vpl,
            ism_size: self.ism_size,
            ism_bias: self.ism_bias,
            spp: self.spp,
            target_error: self.target_error,
            // Set from the job's exposure (RenderJob::settings).
            exposure: 1.0,
            ..Settings::default()
        }
    }
}

/// `vplab render ARGS…` as a job (tests, examples): a clap error is the
/// usage message clap prints.
pub fn render_job(args: &[&str]) -> std::result::Result<RenderJob, String> {
    RenderArgs::parse_args(args).map_err(|e| e.to_string())?.job().map_err(|e| e.to_string())
}

/// The bench's `RenderParser`: one configuration's `vplab render`
/// arguments (the bench's own and those given after `--`) as a job; a
/// clash with the options the bench sets is said as such.
pub fn render_job_for_bench(argv: &[String]) -> Result<RenderJob> {
    let argv: Vec<&str> = argv.iter().map(String::as_str).collect();
    let args = RenderArgs::parse_args(&argv).map_err(|e| {
        let first = e.to_string().lines().next().unwrap_or("").trim_start_matches("error: ").to_string();
        Error::arg("-- (render options)", format!("{first} (the bench sets --scene, --technique, --vpls, --pattern, the sizes, --frames, --warmup, --seed and --exposure itself)"))
    })?;
    args.job()
}

#[derive(Args, Debug, Clone)]
pub struct BenchArgs {
    /// Sizes, grid and frame counts (SPEC §7); the options below override parts of it.
    #[arg(long, value_enum, default_value = "quick")]
    pub preset: Preset,
    /// cornell, corner, cornell-lights, or a .gltf/.glb path (its lights and first camera, else the defaults of `render`).
    #[arg(long, default_value = "cornell")]
    pub scene: String,
    /// Report folder; a bench already there with the same settings is resumed (finished configurations are kept).
    #[arg(long, default_value = "vplab-report")]
    pub out: PathBuf,
    /// Techniques, comma-separated (default: the preset's, rsm,sii).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub techniques: Option<Vec<Technique>>,
    /// VPL counts, comma-separated (default: the preset's, 64,128,256,512,768,1024).
    #[arg(long, value_delimiter = ',', value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub vpls: Option<Vec<u32>>,
    /// Patterns NxM, comma-separated (default: the preset's, 1x1,2x2,2x4,4x4,8x8).
    #[arg(long, value_delimiter = ',', value_parser = parse_pattern)]
    pub patterns: Option<Vec<(u32, u32)>>,
    /// VPL visibilities of the grid, comma-separated (none, rays, ism; ism applies to sii only); default: none, plus the preset's few rows with visibility.
    #[arg(long, value_enum, value_delimiter = ',')]
    pub visibilities: Option<Vec<VplVisibility>>,
    /// Output resolution (default: the preset's).
    #[arg(long, value_parser = parse_size)]
    pub size: Option<(u32, u32)>,
    /// Indirect buffer resolution (default: the preset's).
    #[arg(long, value_parser = parse_size)]
    pub indirect_size: Option<(u32, u32)>,
    /// RSM resolution (default: the preset's).
    #[arg(long, value_parser = parse_size)]
    pub rsm_size: Option<(u32, u32)>,
    /// Measured frames K per configuration (default: the preset's; 2 at least, SPEC §5).
    #[arg(long, value_parser = clap::value_parser!(u32).range(2..=100000))]
    pub frames: Option<u32>,
    /// Warm-up frames W per configuration (default: the preset's).
    #[arg(long, value_parser = clap::value_parser!(u32).range(0..=100000))]
    pub warmup: Option<u32>,
    /// Random seed of every configuration's sampling.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Also render the ground truth (one bounce with visibility, `--technique groundtruth`) once and measure every configuration against it (true or false).
    #[arg(long, default_value_t = true, action = clap::ArgAction::Set)]
    pub groundtruth: bool,
    #[command(flatten)]
    pub gpu: GpuArgs,
    /// `vplab render` options for every configuration and the reference, after `--`: e.g. `-- --split remap --vpl-assign coherent` or `-- --sun 0,-1,0:3` (not the ones the bench sets).
    #[arg(last = true)]
    pub render: Vec<String>,
}

impl BenchArgs {
    /// Parses `vplab bench ARGS…` (for the default job and tests).
    pub fn parse_args(args: &[&str]) -> std::result::Result<BenchArgs, clap::Error> {
        let argv = ["vplab", "bench"].iter().chain(args.iter());
        match Cli::try_parse_from(argv)?.command {
            Some(Command::Bench(b)) => Ok(b),
            _ => unreachable!("the bench subcommand was given"),
        }
    }

    /// The bench these arguments ask for; each configuration's render
    /// arguments are parsed by `render_job_for_bench`.
    pub fn job(&self) -> BenchJob {
        BenchJob {
            preset: self.preset,
            scene: self.scene.clone(),
            out: self.out.clone(),
            techniques: self.techniques.clone(),
            vpls: self.vpls.clone(),
            patterns: self.patterns.clone(),
            visibilities: self.visibilities.clone(),
            size: self.size,
            indirect_size: self.indirect_size,
            rsm_size: self.rsm_size,
            frames: self.frames,
            warmup: self.warmup,
            seed: self.seed,
            gpu: self.gpu.request(),
            render_options: self.render.clone(),
            parse: render_job_for_bench,
            groundtruth: self.groundtruth,
        }
    }
}

#[derive(Args, Debug, Clone)]
pub struct CompareArgs {
    /// The image under test (an RGB EXR, e.g. a render's indirect.exr).
    pub a: PathBuf,
    /// The reference (e.g. the exhaustive technique's indirect.exr), of the same size.
    pub b: PathBuf,
    /// Display exposure for SSD, PSNR and FLIP (default: the one mapping B's 99th-percentile luminance to 1, as the bench does).
    #[arg(long, value_parser = parse_positive_f32, allow_negative_numbers = true)]
    pub exposure: Option<f32>,
}

/// `vplab view`: the render options set where the viewer starts (`--size`
/// is the window's; `--frames N` renders N frames and exits; `--out` is
/// where screenshots and captures go).
#[derive(Args, Debug, Clone)]
pub struct ViewArgs {
    #[command(flatten)]
    pub render: RenderArgs,
    /// Wait for vertical blank (FIFO); false presents as fast as possible (MAILBOX, else IMMEDIATE). V toggles it.
    #[arg(long, default_value_t = true, action = clap::ArgAction::Set)]
    pub vsync: bool,
    /// Load RenderDoc so that the C key captures the next frame (--renderdoc-capture FRAME also loads it).
    #[arg(long)]
    pub renderdoc: bool,
    /// Scripted key presses FRAME:KEY, comma-separated (the key names `vplab view --help-keys` lists), e.g. 5:3,10:p.
    #[arg(long, value_delimiter = ',', value_parser = parse_press)]
    pub press: Vec<(u32, String)>,
    /// Scripted window resizes FRAME:WxH, comma-separated (tests; a window manager may refuse them).
    #[arg(long, value_delimiter = ',', value_parser = parse_resize)]
    pub resize: Vec<(u32, (u32, u32))>,
    /// Print the viewer's keys and exit.
    #[arg(long)]
    pub help_keys: bool,
}

impl ViewArgs {
    /// The viewer these arguments ask for.
    pub fn job(&self) -> Result<ViewJob> {
        Ok(ViewJob {
            render: self.render.job()?,
            vsync: self.vsync,
            renderdoc: self.renderdoc,
            press: self.press.clone(),
            resize: self.resize.clone(),
            help_keys: self.help_keys,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_and_patterns() {
        assert_eq!(parse_size("1280x768"), Ok((1280, 768)));
        assert!(parse_size("0x5").is_err() && parse_size("12").is_err() && parse_size("20000x1").is_err());
        assert_eq!(parse_pattern("3x5"), Ok((3, 5)));
        assert!(parse_pattern("0x1").is_err());
    }

    #[test]
    fn cli_definition_is_consistent() {
        use clap::CommandFactory;
        Cli::command().debug_assert();
    }

    #[test]
    fn render_defaults_are_the_domain_defaults() {
        // Two places state a default (clap's default_value, Settings::default):
        // a render without options must get exactly the domain's.
        let job = render_job(&[]).unwrap();
        assert_eq!(job.settings, Settings::default());
        assert_eq!((job.lights.is_empty(), job.camera, job.exposure), (true, None, Exposure::Auto));
        assert_eq!(job.frames_and_warmup(), (10, 3));
    }

    #[test]
    fn groundtruth_takes_no_frame_counts() {
        let job = |args: &[&str]| render_job(&[&["--technique", "groundtruth"], args].concat()).unwrap();
        assert!(job(&[]).check().is_ok());
        for flag in ["--frames", "--warmup"] {
            let e = job(&[flag, "2"]).check().unwrap_err().to_string();
            assert!(e.contains(flag) && e.contains("--spp"), "{e}");
        }
        // A capture must fall among the frames --spp renders (8 samples each).
        assert!(job(&["--spp", "16", "--renderdoc-capture", "1"]).check().is_ok());
        assert!(job(&["--spp", "16", "--renderdoc-capture", "2"]).check().is_err());
    }

    #[test]
    fn serialize_stages_parses_for_render_bench_and_view() {
        assert!(!render_job(&[]).unwrap().gpu.serialize_stages, "off by default");
        assert!(render_job(&["--serialize-stages"]).unwrap().gpu.serialize_stages);
        let view = |args: &[&str]| match Cli::try_parse_from(["vplab", "view"].iter().chain(args)).unwrap().command {
            Some(Command::View(v)) => v.job().unwrap(),
            _ => unreachable!("the view subcommand was given"),
        };
        assert!(view(&["--serialize-stages"]).render.gpu.serialize_stages);
        assert!(!view(&[]).render.gpu.serialize_stages);
        // The bench passes it on to every configuration's render, in its recorded command.
        let plan = plan_of(&["--serialize-stages", "--vpls", "64", "--patterns", "1x1,8x8"]).unwrap();
        assert!(plan.serialize_stages);
        let parse = crate::cli::render_job_for_bench;
        for c in plan.configs() {
            assert!(plan.render_argv(&c, 5, 2).contains(&"--serialize-stages".to_string()), "{}", c.id());
            assert!(plan.render_job(&c, 5, 2, parse).unwrap().gpu.serialize_stages, "{}", c.id());
        }
        assert!(plan.reference_job(parse).unwrap().gpu.serialize_stages);
        let plain = plan_of(&["--vpls", "64"]).unwrap();
        assert!(
            !plain.serialize_stages && !plain.render_argv(&plain.configs()[0], 5, 2).iter().any(|a| a == "--serialize-stages")
        );
    }

    fn plan_of(args: &[&str]) -> Result<crate::bench::plan::Plan> {
        crate::bench::plan::Plan::new(&BenchArgs::parse_args(args).unwrap().job())
    }

    #[test]
    fn bench_arguments_map_onto_plans() {
        let plan = plan_of(&["--patterns", "4x4,1x1", "--vpls", "64,64,1024"]).unwrap();
        let ids: Vec<String> = plan.configs().iter().map(crate::bench::plan::Config::id).collect();
        assert_eq!(
            ids,
            [
                "rsm-64-1x1",
                "rsm-64-4x4",
                "rsm-1024-1x1",
                "rsm-1024-4x4",
                "sii-64-1x1",
                "sii-64-4x4",
                "sii-1024-1x1",
                "sii-1024-4x4"
            ]
        );
        let thesis = plan_of(&["--preset", "thesis"]).unwrap();
        let extra = crate::bench::plan::PRESET_VISIBILITY_ROWS.len() + crate::bench::plan::PRESET_COHERENT_ROWS.len();
        assert_eq!(thesis.configs().len(), 2 * 6 * 5 + extra);
        assert_eq!((thesis.size, thesis.indirect_size, thesis.rsm_size), ((1280, 768), (512, 512), (1280, 768)));
        // A pattern with more sub-buffers than VPLs is refused before any work.
        assert!(plan_of(&["--vpls", "32", "--patterns", "8x8"]).is_err());
        assert!(plan_of(&["--techniques", "direct"]).is_err());
        // Render options after `--` go to every configuration and the reference.
        let parse = crate::cli::render_job_for_bench;
        let plan = plan_of(&["--", "--split", "remap", "--rsm-flux", "f32"]).unwrap();
        let argv = plan.render_argv(&plan.configs()[7], 5, 2);
        assert_eq!(argv[argv.len() - 4..], ["--split", "remap", "--rsm-flux", "f32"]);
        assert_eq!(plan.render_job(&plan.configs()[7], 5, 2, parse).unwrap().settings.split, crate::domain::SplitMethod::Remap);
        assert!(plan.reference_argv().ends_with(&["--rsm-flux".into(), "f32".into()]));
        // Those the bench sets itself, and unknown ones, are refused up front.
        for bad in [&["--", "--vpls", "8"][..], &["--", "--no-such-option"]] {
            let e = plan_of(bad).expect_err("refused").to_string();
            assert!(e.contains("render options"), "{e}");
        }
    }
}
