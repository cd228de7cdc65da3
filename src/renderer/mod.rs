//! The frame: the resources between passes, and the ordered list of passes
//! that fills them. `Renderer` owns them; its parts each have a file:
//!
//! - `indirect.rs`: the passes and images of each indirect technique
//!   (RSM gather, exhaustive sum, SII) and of interleaving, wired once;
//! - `screen.rs`: what every technique renders at output resolution (the
//!   G-buffer, the direct light and its shadow map, the composite);
//! - `record.rs`: `Renderer::record`, the whole frame, stage by stage;
//! - `frames.rs`: frames in flight (`FrameSlots`: each one's uniforms, command
//!   buffers and queries; begin, submit, retire) and RenderDoc captures;
//! - `uniforms.rs`: the frame's uniform block from the scene and settings;
//! - `exposure.rs`: final.png's exposure (fixed or measured);
//! - `readback.rs`: images back to the host (outputs, RSM, VPLs, interleaving).
mod exposure;
mod frames;
mod groundtruth;
mod indirect;
mod readback;
mod record;
mod screen;
mod uniforms;

pub use crate::domain::Settings;
pub use frames::{FrameInFlight, Measured};
pub use groundtruth::{relative_stderr, GroundTruthRun};
pub use indirect::Interleave;
pub use readback::{InterleaveReadback, Outputs, RsmReadback, VplReadback};
pub use uniforms::frame_uniforms;

use crate::domain::Technique;
use crate::formats::IRRADIANCE_FORMAT;
use crate::gpu_scene::GpuScene;
use crate::gpu_types::FrameUniforms;
use crate::lights::{Budget, FrameLights};
use crate::passes::rsm::{RsmImages, RsmPass};
use crate::passes::Samplers;
use crate::scene::{Camera, Light, Scene};
use crate::vk::{one_shot, Access, Gpu, Image, ImageDesc};
use crate::{Error, Result};
use ash::vk as avk;
use frames::FrameSlots;
use groundtruth::GroundTruth;
use indirect::{Estimator, Indirect};
use screen::{Composite, DirectLight, GBuffer, Shadow};
use std::sync::Arc;

/// Frames recorded ahead of the GPU.
pub const FRAMES_IN_FLIGHT: usize = 2;

pub struct Renderer {
    pub gpu: Arc<Gpu>,
    pub scene: Scene,
    /// Every light of the frame (one at least).
    pub lights: Vec<Light>,
    pub camera: Camera,
    pub settings: Settings,
    pub uniforms: FrameUniforms,
    /// The lights as the frame's buffers hold them (set 0, bindings 1–2).
    pub frame_lights: FrameLights,
    /// How the lights share the VPLs, from their RSMs' flux (None without an RSM).
    pub budget: Option<Budget>,
    gpu_scene: GpuScene,
    frames: FrameSlots,
    _samplers: Samplers,
    gbuffer: GBuffer,
    /// The direct technique's shadow map (the others use the RSM's depth).
    shadow: Option<Shadow>,
    /// The indirect techniques' passes and images.
    indirect_passes: Option<Indirect>,
    /// The ground truth's traced scene and sums.
    groundtruth: Option<GroundTruth>,
    direct: DirectLight,
    /// The indirect irradiance at output resolution (zero for direct).
    indirect: Image,
    composite: Composite,
    /// `--renderdoc-capture`: the frame index to capture (counted from 0 by
    /// `begin_frame`, warm-up included) and the path template.
    pub capture: Option<crate::renderdoc::CaptureRequest>,
    /// The capture files written.
    pub captures: Vec<std::path::PathBuf>,
}

/// A buffer of the frame the viewer can show.
pub struct Viewable<'a> {
    /// What it is, for the window title and the terminal.
    pub what: &'static str,
    pub image: &'a Image,
    /// How shaders/display.frag shows it (`gpu_types::DISPLAY_*`).
    pub mode: u32,
}

/// The depth image the direct pass shadows with: the direct technique's
/// shadow map, else the RSM's depth.
/// None for the ground truth, whose shadows are rays.
fn shadow_depth<'a>(shadow: &'a Option<Shadow>, indirect: &'a Option<Indirect>) -> Option<&'a Image> {
    match (shadow, indirect) {
        (Some(shadow), _) => Some(&shadow.map),
        (None, Some(ind)) => Some(&ind.rsm.depth),
        (None, None) => None,
    }
}

pub(crate) fn target(
    gpu: &Arc<Gpu>,
    name: &str,
    format: avk::Format,
    w: u32,
    h: u32,
    extra: avk::ImageUsageFlags,
) -> Result<Image> {
    let usage =
        avk::ImageUsageFlags::COLOR_ATTACHMENT | avk::ImageUsageFlags::SAMPLED | avk::ImageUsageFlags::TRANSFER_SRC | extra;
    Image::new(gpu, name, ImageDesc::new_2d(format, w, h, usage))
}

impl Renderer {
    pub fn new(gpu: &Arc<Gpu>, scene: Scene, lights: Vec<Light>, camera: Camera, settings: Settings) -> Result<Renderer> {
        if lights.is_empty() {
            return Err(Error::arg("--light", "a frame needs one light at least"));
        }
        let (w, h) = (settings.width, settings.height);
        let max = gpu.limits.max_image_dimension2_d;
        let s = &settings;
        for (flag, (a, b)) in [
            ("--size", (w, h)),
            ("--shadow-size", (s.shadow_size, s.shadow_size)),
            ("--indirect-size", (s.indirect_width, s.indirect_height)),
            ("--rsm-size", (s.rsm_width, s.rsm_height)),
        ] {
            if a > max || b > max {
                return Err(Error::arg(flag, format!("{a}x{b} exceeds the device's 2D image limit of {max}")));
            }
        }
        if s.technique.uses_rsm() && s.vpls > gpu.limits.max_image_dimension1_d {
            let limit = gpu.limits.max_image_dimension1_d;
            return Err(Error::arg("--vpls", format!("{} exceeds the device's 1D image limit of {limit}", s.vpls)));
        }
        let gpu_scene = GpuScene::new(gpu, &scene)?;
        let mut frame_lights = FrameLights::new(&lights, &scene.bounds, &settings);
        let uniforms = frame_uniforms(&scene, &frame_lights, &camera, &settings);
        let frames = FrameSlots::new(gpu, &uniforms, &frame_lights)?;
        let frame_layout = &frames.layout;
        let gbuffer = GBuffer::new(gpu, s, frame_layout, &gpu_scene)?;
        let indirect = target(
            gpu,
            "indirect.irradiance",
            IRRADIANCE_FORMAT,
            w,
            h,
            avk::ImageUsageFlags::TRANSFER_DST | avk::ImageUsageFlags::STORAGE,
        )?;
        let samplers = Samplers::new(gpu)?;
        let layers = frame_lights.layer_count();
        if matches!(s.technique, Technique::Rsm | Technique::Exhaustive) {
            indirect::offsets_precision(s, &frame_lights)?;
        }
        check_light_maps(gpu, s, &frame_lights)?;
        let mut budget = None;
        let (shadow, indirect_passes) = if s.technique.uses_rsm() {
            let receivers = [&gbuffer.position, &gbuffer.normal];
            let rsm = RsmImages::new(gpu, s.rsm_width, s.rsm_height, layers, s.flux_precision)?;
            let rsm_pass = RsmPass::new(gpu, &rsm, frame_layout, &gpu_scene)?;
            let measured = measure_budget(gpu, &frames, (&rsm, &rsm_pass), (&scene, &gpu_scene), &frame_lights, s)?;
            frame_lights.apply(&measured);
            frames.write_all(&uniforms, &frame_lights);
            let rsm = (rsm, rsm_pass);
            let ind =
                Indirect::new(gpu, s, rsm, &measured, &frame_lights, frame_layout, &samplers, &scene, receivers, &indirect)?;
            budget = Some(measured);
            (None, Some(ind))
        } else if s.technique == Technique::Groundtruth {
            (None, None)
        } else {
            // The direct technique has no indirect light: the buffer stays zero.
            one_shot(gpu, "indirect.clear", |cb| unsafe {
                indirect.transition(cb, Access::TransferDst);
                gpu.device.cmd_clear_color_image(
                    cb,
                    indirect.handle,
                    avk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    &avk::ClearColorValue { float32: [0.0; 4] },
                    &[indirect.full_range()],
                );
            })?;
            (Some(Shadow::new(gpu, s, layers, frame_layout, &scene, &gpu_scene)?), None)
        };
        let shadow_view = shadow_depth(&shadow, &indirect_passes);
        let direct = DirectLight::new(gpu, s, frame_layout, &samplers, &gbuffer, shadow_view)?;
        let groundtruth = (s.technique == Technique::Groundtruth)
            .then(|| {
                let receivers = [&gbuffer.position, &gbuffer.normal];
                GroundTruth::new(gpu, s, &scene, &frame_lights, frame_layout, &samplers, receivers, &direct.irradiance, &indirect)
            })
            .transpose()?;
        if let Some(gt) = &groundtruth {
            // The suns' rectangles around the traced scene (its BVH's root).
            frame_lights.fit_suns(&gt.scene.root_bounds);
            frames.write_all(&uniforms, &frame_lights);
        }
        let composite = Composite::new(
            gpu,
            s,
            frame_layout,
            &samplers,
            [&direct.irradiance, &indirect, &gbuffer.albedo, &gbuffer.normal, &gbuffer.emission],
        )?;
        Ok(Renderer {
            gpu: gpu.clone(),
            scene,
            lights,
            camera,
            settings,
            uniforms,
            frame_lights,
            budget,
            gpu_scene,
            frames,
            _samplers: samplers,
            gbuffer,
            shadow,
            indirect_passes,
            groundtruth,
            direct,
            indirect,
            composite,
            capture: None,
            captures: Vec::new(),
        })
    }

    /// Replaces the camera and the lights (as many, each of the same kind:
    /// the RSM's layers depend on them; the VPL budget stays the one
    /// measured when the renderer was made); frames begun from now on use them.
    pub fn set_view(&mut self, camera: Camera, lights: Vec<Light>) {
        assert_eq!(lights.len(), self.lights.len(), "set_view keeps the number of lights");
        let exposure = self.settings.exposure;
        self.camera = camera;
        self.lights = lights;
        let mut frame_lights = FrameLights::new(&self.lights, &self.scene.bounds, &self.settings);
        if let Some(b) = &self.budget {
            frame_lights.apply(b);
        }
        if let Some(gt) = &self.groundtruth {
            frame_lights.fit_suns(&gt.scene.root_bounds);
        }
        self.frame_lights = frame_lights;
        self.uniforms = frame_uniforms(&self.scene, &self.frame_lights, &self.camera, &self.settings);
        self.uniforms.exposure = exposure;
    }

    /// The interleaving stages' images (None when they do not run).
    pub fn interleave(&self) -> Option<&Interleave> {
        self.indirect_passes.as_ref().and_then(|ind| ind.interleave.as_ref())
    }

    /// The lighting's VPL slot ranges, one per draw (one when not interleaved).
    pub fn subsets(&self) -> Vec<std::ops::Range<u32>> {
        let Some(ind) = &self.indirect_passes else { return vec![] };
        ind.draws.iter().map(|d| d.subset.first..d.subset.first + d.subset.count).collect()
    }

    /// Dispatches of the upsample per frame (bands of the exhaustive
    /// recomputation; None without an upsample).
    pub fn upsample_dispatches(&self) -> Option<usize> {
        self.indirect_passes.as_ref().map(|i| i.upsample.dispatches())
    }

    /// The ground truth's BVH and buffers (None for other techniques).
    pub fn trace_stats(&self) -> Option<crate::trace::TraceStats> {
        self.groundtruth.as_ref().map(|gt| gt.scene.stats)
    }

    /// The format of the gather's offsets (None without them).
    pub fn offsets_format(&self) -> Option<avk::Format> {
        self.indirect_passes.as_ref().and_then(|i| i.samples.as_ref()).map(|o| o.offsets.desc.format)
    }

    /// Whether SII's VPL positions are half floats (false for other techniques).
    pub fn vpl_half_positions(&self) -> bool {
        matches!(&self.indirect_passes, Some(Indirect { estimator: Estimator::Splat(sii), .. }) if sii.select.half_positions())
    }

    /// How the imperfect shadow maps are rendered (None without them).
    pub fn ism_layout(&self) -> Option<crate::passes::ism::IsmLayout> {
        match &self.indirect_passes {
            Some(Indirect { estimator: Estimator::Splat(sii), .. }) => sii.ism.as_ref().map(|i| i.layout),
            _ => None,
        }
    }

    /// Every buffer of the frame worth looking at, in stage order: the final
    /// image first, then the G-buffer, the RSM, the interleaving stages'
    /// images, the indirect buffer before and after the upsample.
    pub fn viewable(&self) -> Vec<Viewable<'_>> {
        use crate::gpu_types::{
            DISPLAY_COLOR, DISPLAY_EDGES, DISPLAY_FLUX, DISPLAY_IRRADIANCE, DISPLAY_NORMAL, DISPLAY_POSITION,
        };
        let v = |what, image, mode| Viewable { what, image, mode };
        let mut out = vec![
            v("final image", &self.composite.final_color, DISPLAY_COLOR),
            v("G-buffer position", &self.gbuffer.position, DISPLAY_POSITION),
            v("G-buffer normal", &self.gbuffer.normal, DISPLAY_NORMAL),
            v("G-buffer albedo", &self.gbuffer.albedo, DISPLAY_COLOR),
            v("direct irradiance", &self.direct.irradiance, DISPLAY_IRRADIANCE),
        ];
        if let Some(ind) = &self.indirect_passes {
            out.push(v("RSM position", &ind.rsm.position, DISPLAY_POSITION));
            out.push(v("RSM normal", &ind.rsm.normal, DISPLAY_NORMAL));
            out.push(v("RSM flux", &ind.rsm.flux, DISPLAY_FLUX));
            match &ind.interleave {
                Some(il) => {
                    if let Some(split) = &il.split {
                        out.push(v("split position (sub-buffers)", &split.receivers[0], DISPLAY_POSITION));
                        out.push(v("split normal (sub-buffers)", &split.receivers[1], DISPLAY_NORMAL));
                    }
                    out.push(v("lit sub-buffers", &il.lit, DISPLAY_IRRADIANCE));
                    if let Some(m) = &il.merge {
                        out.push(v("indirect before blur (merged)", &m.merged, DISPLAY_IRRADIANCE));
                    }
                    out.push(v("discontinuity edges", &il.edges, DISPLAY_EDGES));
                    out.push(v("indirect after blur", &ind.lowres, DISPLAY_IRRADIANCE));
                }
                None => out.push(v("indirect buffer (before upsample)", &ind.lowres, DISPLAY_IRRADIANCE)),
            }
            out.push(v("indirect irradiance (upsampled)", &self.indirect, DISPLAY_IRRADIANCE));
        }
        out
    }
}

/// Renders every light's RSM once and measures, per light, the flux its
/// layers reflect (W, RGB) and the importance SII samples by (Σ of each
/// texel's largest channel, W): the budget `--light-budget` shares the N
/// VPLs or gather samples by. Before the first frame, outside every stage.
fn measure_budget(
    gpu: &Arc<Gpu>,
    frames: &FrameSlots,
    (rsm, pass): (&RsmImages, &RsmPass),
    (scene, gpu_scene): (&Scene, &GpuScene),
    lights: &FrameLights,
    s: &Settings,
) -> Result<Budget> {
    let set = frames.set(0);
    one_shot(gpu, "light_budget.rsm", |cb| {
        crate::frame::begin_label(gpu, cb, "light_budget.rsm");
        for image in [&rsm.position, &rsm.normal, &rsm.flux] {
            image.transition(cb, Access::ColorAttachment);
        }
        rsm.depth.transition(cb, Access::DepthAttachment);
        for l in &lights.lights {
            pass.record(gpu, cb, set, scene, gpu_scene, l.first_layer..l.first_layer + l.layers);
        }
        crate::frame::end_label(gpu, cb);
    })?;
    let bytes = readback::download(gpu, &[&rsm.flux])?;
    let flux = readback::decode_rgb(rsm.flux.desc.format, &bytes[0])?;
    let texels = rsm.flux.desc.width as usize * rsm.flux.desc.height as usize;
    let unit = lights.flux_unit as f64;
    let (mut rgb, mut importance) = (vec![[0.0f64; 3]; lights.lights.len()], vec![0.0f64; lights.lights.len()]);
    for (layer, texel) in flux.chunks_exact(3 * texels).enumerate() {
        let light = lights.layers[layer].light as usize;
        for c in texel.chunks_exact(3) {
            for k in 0..3 {
                rgb[light][k] += c[k].max(0.0) as f64 * unit;
            }
            importance[light] += c[0].max(c[1]).max(c[2]).max(0.0) as f64 * unit;
        }
    }
    Budget::new(s.light_budget, rgb, importance, s.vpls)
}

/// Refuses, before allocating them, RSMs or shadow maps of every light
/// that the device cannot hold: their bytes against its largest
/// device-local heap (and, on a CPU device, what this process may use),
/// their layers against its array layers.
fn check_light_maps(gpu: &Gpu, s: &Settings, lights: &FrameLights) -> Result<()> {
    let (what, flag, texels, bytes_per_texel) = if s.technique.uses_rsm() {
        let flux = crate::formats::texel_bytes(s.flux_precision.rgba());
        let position = crate::formats::texel_bytes(crate::passes::rsm::RSM_POSITION_FORMAT);
        let normal = crate::formats::texel_bytes(crate::passes::rsm::RSM_NORMAL_FORMAT);
        ("RSMs", "--rsm-size", s.rsm_width as u64 * s.rsm_height as u64, position + normal + flux + 4)
    } else if s.technique == Technique::Direct {
        ("shadow maps", "--shadow-size", s.shadow_size as u64 * s.shadow_size as u64, 4)
    } else {
        return Ok(());
    };
    // A CPU device's memory is the process's: the tighter of the two names the refusal.
    let device = gpu.device_local_bytes();
    let process = if gpu.info.is_cpu() { crate::memory::Limits::read().allowance() } else { None };
    let limit = match process {
        Some(bytes) if bytes < device => (bytes, "what this process may use"),
        _ => (device, "the device's memory"),
    };
    let layers: Vec<u32> = lights.lights.iter().map(|l| l.layers).collect();
    crate::lights::check_maps(what, &layers, texels * bytes_per_texel, limit, gpu.limits.max_image_array_layers)
        .map_err(|e| Error::arg(if lights.lights.len() == 1 { flag } else { "--light" }, e))
}
