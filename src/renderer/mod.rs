//! The frame: the resources between passes, and the ordered list of passes
//! that fills them. `Renderer` owns them; its parts each have a file:
//!
//! - `indirect.rs`: the passes and images of each indirect technique
//!   (RSM gather, exhaustive sum, SII) and of interleaving, wired once;
//! - `record.rs`: `Renderer::record`, the whole frame, stage by stage;
//! - `frames.rs`: frames in flight (begin, record, submit, retire), the
//!   profiler's results and RenderDoc captures;
//! - `uniforms.rs`: the frame's uniform block from the scene and settings;
//! - `exposure.rs`: final.png's exposure (fixed or measured);
//! - `readback.rs`: images back to the host (outputs, RSM, VPLs, interleaving).
mod exposure;
mod frames;
mod indirect;
mod readback;
mod record;
mod uniforms;

pub use crate::domain::Settings;
pub use frames::{FrameInFlight, Measured};
pub use indirect::Interleave;
pub use readback::{InterleaveReadback, Outputs, RsmReadback, VplReadback};
pub use uniforms::frame_uniforms;

use crate::formats::{ALBEDO_FORMAT, DEPTH_FORMAT, FINAL_FORMAT, IRRADIANCE_FORMAT, NORMAL_FORMAT, POSITION_FORMAT};
use crate::gpu_scene::GpuScene;
use crate::gpu_types::FrameUniforms;
use crate::passes::{self, fullscreen::FullscreenPass, gbuffer::GBufferPass, shadow::ShadowPass, Samplers};
use crate::scene::{Camera, Light, Scene};
use crate::view;
use crate::vk::{
    one_shot, write_set, Access, Buffer, DescriptorSets, FrameRing, Gpu, Image, ImageDesc, Profiler, Resource, SetLayout,
};
use crate::{Error, Result};
use ash::vk as avk;
use indirect::{Estimator, Indirect};
use std::sync::Arc;

/// Frames recorded ahead of the GPU.
pub const FRAMES_IN_FLIGHT: usize = 2;

pub struct Renderer {
    pub gpu: Arc<Gpu>,
    pub scene: Scene,
    pub light: Light,
    pub camera: Camera,
    pub settings: Settings,
    pub uniforms: FrameUniforms,
    gpu_scene: GpuScene,
    _frame_layout: SetLayout,
    /// One uniform buffer and set per frame in flight, so that the viewer
    /// can move the camera while the previous frame still reads its own.
    frame_sets: DescriptorSets,
    frame_ubos: Vec<Buffer>,
    pub position: Image,
    pub normal: Image,
    pub albedo: Image,
    pub depth: Image,
    /// The direct technique's shadow map (the others use the RSM's depth).
    shadow_map: Option<Image>,
    pub direct: Image,
    pub indirect: Image,
    pub final_color: Image,
    _samplers: Samplers,
    shadow_pass: Option<ShadowPass>,
    indirect_passes: Option<Indirect>,
    gbuffer_pass: GBufferPass,
    direct_pass: FullscreenPass,
    composite_pass: FullscreenPass,
    /// In a cell so that stages can be recorded (`record_stage`) while
    /// the renderer's images are borrowed for them.
    profiler: std::cell::RefCell<Profiler>,
    ring: FrameRing,
    /// The frame index each slot has in flight.
    in_slot: Vec<Option<u64>>,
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
fn shadow_depth<'a>(shadow_map: &'a Option<Image>, indirect: &'a Option<Indirect>) -> &'a Image {
    match (shadow_map, indirect) {
        (Some(map), _) => map,
        (None, Some(ind)) => &ind.rsm.depth,
        (None, None) => unreachable!("a shadow map or an RSM"),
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
    pub fn new(gpu: &Arc<Gpu>, scene: Scene, light: Light, camera: Camera, settings: Settings) -> Result<Renderer> {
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
        let uniforms = frame_uniforms(&scene, &light, &camera, &settings);
        let frame_layout = SetLayout::new(
            gpu,
            "frame.set_layout",
            &[(0, avk::DescriptorType::UNIFORM_BUFFER, avk::ShaderStageFlags::ALL_GRAPHICS | avk::ShaderStageFlags::COMPUTE)],
        )?;
        let frame_ubos = (0..FRAMES_IN_FLIGHT)
            .map(|i| Buffer::with_data(gpu, &format!("frame.uniforms[{i}]"), avk::BufferUsageFlags::UNIFORM_BUFFER, &[uniforms]))
            .collect::<Result<Vec<_>>>()?;
        let frame_sets = DescriptorSets::new(gpu, "frame.set", &frame_layout, FRAMES_IN_FLIGHT as u32)?;
        for (set, ubo) in frame_sets.sets.iter().zip(&frame_ubos) {
            write_set(gpu, *set, &[(0, Resource::Uniform(ubo.handle))]);
        }

        let none = avk::ImageUsageFlags::empty();
        let position = target(gpu, "gbuffer.position", POSITION_FORMAT, w, h, none)?;
        let normal = target(gpu, "gbuffer.normal", NORMAL_FORMAT, w, h, none)?;
        let albedo = target(gpu, "gbuffer.albedo", ALBEDO_FORMAT, w, h, none)?;
        let depth = Image::new(
            gpu,
            "gbuffer.depth",
            ImageDesc::new_2d(DEPTH_FORMAT, w, h, avk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT),
        )?;
        let direct = target(gpu, "direct.irradiance", IRRADIANCE_FORMAT, w, h, none)?;
        let indirect = target(
            gpu,
            "indirect.irradiance",
            IRRADIANCE_FORMAT,
            w,
            h,
            avk::ImageUsageFlags::TRANSFER_DST | avk::ImageUsageFlags::STORAGE,
        )?;
        let final_color = target(gpu, "composite.final", FINAL_FORMAT, w, h, none)?;

        let samplers = Samplers::new(gpu)?;

        let gbuffer_pass = GBufferPass::new(gpu, [&position, &normal, &albedo], &depth, &frame_layout, &gpu_scene)?;
        let layers = view::shadow_layers(&light);
        let (shadow_map, shadow_pass, indirect_passes) = if settings.technique.uses_rsm() {
            let ind =
                Indirect::new(gpu, &settings, layers, &frame_layout, &samplers, &gpu_scene, [&position, &normal], &indirect)?;
            (None, None, Some(ind))
        } else {
            let mut desc = ImageDesc::new_2d(
                DEPTH_FORMAT,
                settings.shadow_size,
                settings.shadow_size,
                avk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | avk::ImageUsageFlags::SAMPLED,
            );
            desc.layers = layers;
            desc.array = true;
            let map = Image::new(gpu, "shadow.map", desc)?;
            let pass = ShadowPass::new(gpu, &map, &frame_layout)?;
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
            (Some(map), Some(pass), None)
        };
        let shadow_view = shadow_depth(&shadow_map, &indirect_passes);
        let direct_pass = passes::direct::new(gpu, &frame_layout, &samplers, &direct, [&position, &normal, shadow_view])?;
        let composite_pass =
            passes::composite::new(gpu, &frame_layout, &samplers, &final_color, [&direct, &indirect, &albedo, &normal])?;

        let profiler = Profiler::new(gpu, FRAMES_IN_FLIGHT)?;
        let ring = FrameRing::new(gpu, "frame", FRAMES_IN_FLIGHT)?;
        Ok(Renderer {
            gpu: gpu.clone(),
            scene,
            light,
            camera,
            settings,
            uniforms,
            gpu_scene,
            _frame_layout: frame_layout,
            frame_sets,
            frame_ubos,
            position,
            normal,
            albedo,
            depth,
            shadow_map,
            direct,
            indirect,
            final_color,
            _samplers: samplers,
            shadow_pass,
            indirect_passes,
            gbuffer_pass,
            direct_pass,
            composite_pass,
            profiler: std::cell::RefCell::new(profiler),
            ring,
            in_slot: vec![None; FRAMES_IN_FLIGHT],
            capture: None,
            captures: Vec::new(),
        })
    }

    /// Replaces the camera and light (same kind of light: the RSM's layers
    /// depend on it); frames begun from now on use them.
    pub fn set_view(&mut self, camera: Camera, light: Light) {
        let exposure = self.settings.exposure;
        self.camera = camera;
        self.light = light;
        self.uniforms = frame_uniforms(&self.scene, &self.light, &self.camera, &self.settings);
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

    /// The format of the gather's offsets (None without them).
    pub fn offsets_format(&self) -> Option<avk::Format> {
        self.indirect_passes.as_ref().and_then(|i| i.offsets.as_ref()).map(|o| o.desc.format)
    }

    /// Whether SII's VPL positions are half floats (false for other techniques).
    pub fn vpl_half_positions(&self) -> bool {
        matches!(&self.indirect_passes, Some(Indirect { estimator: Estimator::Splat(sii), .. }) if sii.select.half_positions())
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
            v("final image", &self.final_color, DISPLAY_COLOR),
            v("G-buffer position", &self.position, DISPLAY_POSITION),
            v("G-buffer normal", &self.normal, DISPLAY_NORMAL),
            v("G-buffer albedo", &self.albedo, DISPLAY_COLOR),
            v("direct irradiance", &self.direct, DISPLAY_IRRADIANCE),
        ];
        if let Some(ind) = &self.indirect_passes {
            out.push(v("RSM position", &ind.rsm.position, DISPLAY_POSITION));
            out.push(v("RSM normal", &ind.rsm.normal, DISPLAY_NORMAL));
            out.push(v("RSM flux", &ind.rsm.flux, DISPLAY_FLUX));
            match &ind.interleave {
                Some(il) => {
                    out.push(v("split position (sub-buffers)", &il.receivers[0], DISPLAY_POSITION));
                    out.push(v("split normal (sub-buffers)", &il.receivers[1], DISPLAY_NORMAL));
                    out.push(v("lit sub-buffers", &il.lit, DISPLAY_IRRADIANCE));
                    out.push(v("indirect before blur (merged)", &il.merged, DISPLAY_IRRADIANCE));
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
