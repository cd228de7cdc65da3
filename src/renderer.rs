//! The frame: the resources between passes, and the ordered list of passes
//! that fills them. `Renderer::record` is the whole frame, top to bottom.
use crate::domain::{GatherWeights, SplatCoverage, Technique, VplDiscArea};
use crate::formats::{texel_bytes, ALBEDO_FORMAT, DEPTH_FORMAT, FINAL_FORMAT, IRRADIANCE_FORMAT, NORMAL_FORMAT, POSITION_FORMAT};
use crate::frame::Recorder;
use crate::gpu_scene::GpuScene;
use crate::gpu_types::{FrameUniforms, ESTIMATOR_EXHAUSTIVE, ESTIMATOR_GATHER, LIGHT_DIRECTIONAL, LIGHT_POINT, LIGHT_SPOT};
use crate::interleave::{self, Assignment, Layout, LightingDraw};
use crate::passes::blur::{self, BlurPass};
use crate::passes::exhaustive::ExhaustivePass;
use crate::passes::gather;
use crate::passes::rsm::{RsmImages, RsmPass};
use crate::passes::splat::SplatPass;
use crate::passes::split::Rearrange;
use crate::passes::upsample::{UpsampleInputs, UpsamplePass};
use crate::passes::vpl_select::{self, VplSelectPass};
use crate::passes::{self, fullscreen::FullscreenPass, gbuffer::GBufferPass, shadow::ShadowPass, Samplers};
use crate::passes::{merge, split};
use crate::scene::{Camera, Light, Scene};
use crate::timings::{TimingsAccumulator, KEPT_FRAMES};
use crate::view;
use crate::vk::{
    one_shot, write_set, Access, Buffer, DescriptorSets, FrameRing, Gpu, Image, ImageDesc, Profiler, Resource, SetLayout,
    StageSample,
};
use crate::{Error, Result};
use ash::vk as avk;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// Frames recorded ahead of the GPU.
pub const FRAMES_IN_FLIGHT: usize = 2;

/// Everything `render` writes, read back from the GPU; RGB, row 0 at the top.
pub struct Outputs {
    pub width: u32,
    pub height: u32,
    pub final_rgb8: Vec<u8>,
    pub direct: Vec<f32>,
    pub indirect: Vec<f32>,
    pub position: Vec<f32>,
    pub normal: Vec<f32>,
    pub albedo: Vec<f32>,
}

impl Outputs {
    /// The float buffers by output name, for writing and checking.
    pub fn float_buffers(&self) -> [(&'static str, &[f32]); 5] {
        [
            ("direct", &self.direct),
            ("indirect", &self.indirect),
            ("position", &self.position),
            ("normal", &self.normal),
            ("albedo", &self.albedo),
        ]
    }
}

/// The passes and images of the indirect techniques.
struct Indirect {
    rsm: RsmImages,
    rsm_pass: RsmPass,
    /// The gather's disc offsets (the RSM gather and the exhaustive sum,
    /// whose upsample recomputes with the gather's code).
    offsets: Option<Image>,
    /// The indirect buffer at indirect resolution.
    lowres: Image,
    estimator: Estimator,
    /// The estimator's draws: one, or one per sub-buffer.
    draws: Vec<LightingDraw>,
    interleave: Option<Interleave>,
    upsample: UpsamplePass,
}

/// The interleaving stages and the images between them, all at indirect
/// resolution: split → (lighting into `lit`) → merge → discontinuity →
/// blur (into `indirect.lowres`).
pub struct Interleave {
    pub layout: Layout,
    /// The split G-buffer (position, normal) the lighting reads.
    pub receivers: [Image; 2],
    split: Rearrange,
    /// The lighting's output, in sub-buffers.
    pub lit: Image,
    merge: Rearrange,
    /// The lit buffer in pixel order, before the blur.
    pub merged: Image,
    /// Per pixel, an edge to the right (bit 0) and below (bit 1).
    pub edges: Image,
    discontinuity: FullscreenPass,
    pub blur: BlurPass,
}

impl Interleave {
    /// Bytes of the split's and merge's lookup tables, and of their intermediate images.
    pub fn remap_memory(&self) -> (u64, u64) {
        let (a, b) = (self.split.memory(), self.merge.memory());
        (a.0 + b.0, a.1 + b.1)
    }
}

enum Estimator {
    Gather(FullscreenPass),
    Exhaustive(ExhaustivePass),
    Splat(Box<Sii>),
}

/// SII's two passes: the VPL selection and the splats.
struct Sii {
    select: VplSelectPass,
    splat: SplatPass,
}

/// SII's VPLs read back: per VPL its RSM texel and weight.
pub struct VplReadback {
    /// (s, t, layer) of each VPL's texel, decoded from the positions texture.
    pub texels: Vec<[u32; 3]>,
    pub weights: Vec<f32>,
    /// S: Σ over the RSM of each texel's largest flux channel, in W.
    pub total_flux: f64,
    /// τ: the irradiance below which a bounded splat cuts its VPL off (W/m²;
    /// 0 for unbounded splats).
    pub cut_irradiance: f64,
}

/// The interleaving stages' images read back (RGBA; edges one byte per
/// pixel), all at indirect resolution, row 0 first.
pub struct InterleaveReadback {
    pub width: u32,
    pub height: u32,
    pub split_position: Vec<f32>,
    pub split_normal: Vec<f32>,
    pub lit: Vec<f32>,
    pub merged: Vec<f32>,
    pub edges: Vec<u8>,
    /// After the blur.
    pub blurred: Vec<f32>,
}

/// The RSM read back: per texel of every layer (layer-major, row 0 first).
pub struct RsmReadback {
    pub width: u32,
    pub height: u32,
    pub layers: u32,
    /// xyz: world position; w: patch area (m²).
    pub position: Vec<[f32; 4]>,
    pub normal: Vec<[f32; 3]>,
    /// Flux Φ in W (the stored value times the flux unit).
    pub flux: Vec<[f32; 3]>,
}

pub use crate::domain::Settings;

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

/// One frame being recorded: its index, slot and command buffer.
pub struct FrameInFlight {
    pub index: u64,
    pub slot: usize,
    pub cb: avk::CommandBuffer,
    /// The slot's tail command buffer, once `begin_tail` started it.
    tail: Option<avk::CommandBuffer>,
    capturing: bool,
}

/// What one retired frame measured.
pub struct Measured {
    pub index: u64,
    pub stages: Vec<StageSample>,
    /// Pixels the upsample recomputed (None without an upsample).
    pub recomputed: Option<u32>,
}

fn mat(m: glam::Mat4) -> [[f32; 4]; 4] {
    m.to_cols_array_2d()
}

/// The uniforms of a frame: camera, light and its frustum, parameters.
pub fn frame_uniforms(scene: &Scene, light: &Light, camera: &Camera, s: &Settings) -> FrameUniforms {
    let bounds = &scene.bounds;
    let (map_w, map_h) = s.light_map_size();
    let frustum = view::light_frustum(light, bounds, map_w, map_h);
    let mut light_view_proj = [[[0.0; 4]; 4]; 6];
    for (dst, m) in light_view_proj.iter_mut().zip(&frustum.view_proj) {
        *dst = mat(*m);
    }
    let (position, direction, color) = match *light {
        Light::Directional { direction, irradiance } => {
            ([0.0, 0.0, 0.0, LIGHT_DIRECTIONAL], direction.extend(-1.0).to_array(), irradiance.extend(1.0).to_array())
        }
        Light::Spot { position, direction, intensity, inner_cone, outer_cone } => (
            position.extend(LIGHT_SPOT).to_array(),
            direction.normalize().extend(outer_cone.cos()).to_array(),
            intensity.extend(inner_cone.min(outer_cone).cos()).to_array(),
        ),
        Light::Point { position, intensity } => {
            (position.extend(LIGHT_POINT).to_array(), [0.0, -1.0, 0.0, -1.0], intensity.extend(1.0).to_array())
        }
    };
    let diagonal = bounds.diagonal();
    let strength = color[0].max(color[1]).max(color[2]);
    let estimator = if s.technique == Technique::Exhaustive { ESTIMATOR_EXHAUSTIVE } else { ESTIMATOR_GATHER };
    let weights = if s.gather_weights == GatherWeights::Paper { 1.0 } else { 0.0 };
    let min_distance = s.vpl_min_distance * diagonal;
    FrameUniforms {
        view_proj: mat(view::camera_view_proj(camera, s.width as f32 / s.height as f32, bounds)),
        light_view_proj,
        camera_position: camera.eye.extend(1.0).to_array(),
        light_position: position,
        light_direction: direction,
        light_color: color,
        shadow: [s.shadow_normal_offset, frustum.texel_size, s.direct_min_distance * diagonal, frustum.view_proj.len() as f32],
        params: [s.exposure, diagonal, 0.0, 0.0],
        sizes: [s.width, s.height, map_w, map_h],
        rsm: [frustum.texel_measure, strength * frustum.texel_measure, s.vpl_disc_scale, min_distance * min_distance],
        gather: [s.vpls as f32, s.gather_radius(frustum.view_proj.len() as u32), weights, estimator],
        upsample: [s.upsample_normal_cos, s.upsample_plane_tolerance, 0.0, 0.0],
        indirect_sizes: [s.indirect_width, s.indirect_height, s.rsm_width, s.rsm_height],
        splat: [
            s.splat_threshold,
            scene.surface_area() as f32,
            (s.vpl_disc_area == VplDiscArea::Texel) as u32 as f32,
            (s.splat_coverage == SplatCoverage::Screen) as u32 as f32,
        ],
        interleave: [s.pattern.0, s.pattern.1, s.interleaved() as u32, 0],
    }
}

/// The RGBA channels of tightly packed texels of `format`, as f32.
fn decode_rgba(format: avk::Format, bytes: &[u8]) -> Vec<f32> {
    let texels = bytes.chunks_exact(texel_bytes(format) as usize);
    match format {
        avk::Format::R32G32B32A32_SFLOAT => {
            texels.flat_map(|p| [0, 4, 8, 12].map(|o| f32::from_le_bytes([p[o], p[o + 1], p[o + 2], p[o + 3]]))).collect()
        }
        avk::Format::R16G16B16A16_SFLOAT => {
            texels.flat_map(|p| [0, 2, 4, 6].map(|o| half::f16::from_le_bytes([p[o], p[o + 1]]).to_f32())).collect()
        }
        avk::Format::R8G8B8A8_UNORM => texels.flat_map(|p| [p[0], p[1], p[2], p[3]].map(|c| c as f32 / 255.0)).collect(),
        f => unreachable!("no float decoding for {f:?}"),
    }
}

/// The RGB channels of tightly packed RGBA texels of `format`, as f32.
fn decode_rgb(format: avk::Format, bytes: &[u8]) -> Vec<f32> {
    decode_rgba(format, bytes).chunks_exact(4).flat_map(|c| [c[0], c[1], c[2]]).collect()
}

/// What every estimator reads: its receivers (position, normal) and the RSM.
fn vpl_reads<'a>(receivers: [&'a Image; 2], r: &'a RsmImages, access: Access) -> [(&'a Image, Access); 5] {
    [(receivers[0], access), (receivers[1], access), (&r.position, access), (&r.normal, access), (&r.flux, access)]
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

fn target(gpu: &Arc<Gpu>, name: &str, format: avk::Format, w: u32, h: u32, extra: avk::ImageUsageFlags) -> Result<Image> {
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

    /// Records one frame into `cb` (frame slot `slot`): every stage, in order.
    fn record(&self, cb: avk::CommandBuffer, slot: usize) {
        let set = self.frame_sets.sets[slot];
        let (scene, gs) = (&self.scene, &self.gpu_scene);
        let shadow_depth = shadow_depth(&self.shadow_map, &self.indirect_passes);
        let mut profiler = self.profiler.borrow_mut();
        let mut rec = Recorder::new(&self.gpu, cb, &mut profiler);
        use Access::*;
        if let Some(shadow) = &self.shadow_pass {
            rec.pass("shadow", &[(shadow_depth, DepthAttachment)], |g, cb| shadow.record(g, cb, set, scene, gs));
        }
        if let Some(ind) = &self.indirect_passes {
            let r = &ind.rsm;
            rec.pass(
                "rsm",
                &[
                    (&r.position, ColorAttachment),
                    (&r.normal, ColorAttachment),
                    (&r.flux, ColorAttachment),
                    (&r.depth, DepthAttachment),
                ],
                |g, cb| ind.rsm_pass.record(g, cb, set, scene, gs),
            );
        }
        rec.pass(
            "gbuffer",
            &[
                (&self.position, ColorAttachment),
                (&self.normal, ColorAttachment),
                (&self.albedo, ColorAttachment),
                (&self.depth, DepthAttachment),
            ],
            |g, cb| self.gbuffer_pass.record(g, cb, set, scene, gs),
        );
        rec.pass(
            "direct",
            &[
                (&self.position, SampledFragment),
                (&self.normal, SampledFragment),
                (shadow_depth, SampledFragment),
                (&self.direct, ColorAttachment),
            ],
            |g, cb| self.direct_pass.record(g, cb, set),
        );
        if let Some(ind) = &self.indirect_passes {
            let r = &ind.rsm;
            let gbuffer = [&self.position, &self.normal];
            // What the lighting reads its receivers from, and writes.
            let (receivers, lit) = match &ind.interleave {
                Some(il) => ([&il.receivers[0], &il.receivers[1]], &il.lit),
                None => (gbuffer, &ind.lowres),
            };
            // What every estimator reads: its receivers and the RSM.
            let vpl_reads = |receivers, access| vpl_reads(receivers, r, access);
            if let Estimator::Splat(sii) = &ind.estimator {
                rec.compute_pass("vpl_select", &sii.select.accesses(r), |g, cb| sii.select.record(g, cb, set));
            }
            if let Some(il) = &ind.interleave {
                let split = &il.split;
                rec.stage("split", split.kind(), &split.accesses(&gbuffer, &receivers), |g, cb| {
                    split.record(g, cb, set, &receivers)
                });
            }
            // The estimator's own inputs, which the upsample reads again.
            let mut estimator_reads = Vec::new();
            match &ind.estimator {
                Estimator::Gather(pass) => {
                    let offsets = ind.offsets.as_ref().expect("the gather has offsets");
                    rec.pass(
                        "gather",
                        &[&vpl_reads(receivers, SampledFragment)[..], &[(offsets, SampledFragment), (lit, ColorAttachment)]]
                            .concat(),
                        |g, cb| pass.record_draws(g, cb, set, &ind.draws),
                    );
                }
                Estimator::Splat(sii) => {
                    let (select, splat) = (&sii.select, &sii.splat);
                    if let Some(depth) = splat.depth_image() {
                        rec.pass(
                            "splat_depth",
                            &[(receivers[0], SampledGraphics), (receivers[1], SampledGraphics), (depth, DepthAttachment)],
                            |g, cb| splat.record_depth(g, cb, set),
                        );
                    }
                    rec.pass(
                        "splat",
                        &[
                            &vpl_reads(receivers, SampledGraphics)[..],
                            &[(&select.positions, SampledGraphics)],
                            &splat.accesses(lit)[..],
                        ]
                        .concat(),
                        |g, cb| splat.record(g, cb, set, &ind.draws),
                    );
                    estimator_reads.push(&select.positions);
                }
                Estimator::Exhaustive(pass) => rec.compute_pass(
                    "exhaustive",
                    &[&vpl_reads(gbuffer, SampledCompute)[..], &[(&ind.lowres, StorageCompute)]].concat(),
                    |g, cb| pass.record(g, cb, set, &ind.lowres),
                ),
            }
            if let Some(il) = &ind.interleave {
                let merge = &il.merge;
                rec.stage("merge", merge.kind(), &merge.accesses(&[lit], &[&il.merged]), |g, cb| {
                    merge.record(g, cb, set, &[&il.merged])
                });
                rec.pass(
                    "discontinuity",
                    &[(gbuffer[0], SampledFragment), (gbuffer[1], SampledFragment), (&il.edges, ColorAttachment)],
                    |g, cb| il.discontinuity.record(g, cb, set),
                );
                rec.compute_pass("blur", &il.blur.accesses(&il.merged, &il.edges), |g, cb| {
                    il.blur.record(g, cb, set, &ind.lowres)
                });
            }
            estimator_reads.extend(&ind.offsets);
            let estimator_reads: Vec<_> = estimator_reads.into_iter().map(|i| (i, SampledCompute)).collect();
            rec.compute_pass(
                "upsample",
                &[
                    &vpl_reads(gbuffer, SampledCompute)[..],
                    &estimator_reads[..],
                    &[(&ind.lowres, SampledCompute), (&self.indirect, StorageCompute)],
                ]
                .concat(),
                |g, cb| ind.upsample.record(g, cb, set, slot),
            );
            ind.upsample.record_readback(&self.gpu, cb, slot);
        }
        rec.pass(
            "composite",
            &[
                (&self.direct, SampledFragment),
                (&self.indirect, SampledFragment),
                (&self.albedo, SampledFragment),
                (&self.normal, SampledFragment),
                (&self.final_color, ColorAttachment),
            ],
            |g, cb| self.composite_pass.record(g, cb, set),
        );
    }

    /// Renders `warmup + frames` frames with `FRAMES_IN_FLIGHT` in flight and
    /// accumulates what the last `frames` measured, in frame order, as they
    /// retire (in memory that does not grow with `frames`).
    pub fn render(&mut self, frames: u32, warmup: u32) -> Result<TimingsAccumulator> {
        let mut measured = TimingsAccumulator::new(KEPT_FRAMES);
        let mut keep = |m: Measured| {
            if m.index >= warmup as u64 {
                measured.push(&m.stages, m.recomputed);
            }
        };
        for i in 0..(warmup + frames) as u64 {
            // Frame i retires frame i − FRAMES_IN_FLIGHT: in order.
            let (frame, retired) = self.begin_frame(i)?;
            retired.into_iter().for_each(&mut keep);
            self.submit_frame(frame, &[], &[])?;
        }
        let mut last = self.finish_frames()?;
        last.sort_by_key(|m| m.index);
        last.into_iter().for_each(keep);
        Ok(measured)
    }

    /// Waits for the frame that last used frame `index`'s slot, if any, and
    /// returns what it measured (the viewer does this before acquiring a
    /// swapchain image with the slot's semaphore).
    pub fn retire_slot_of(&mut self, index: u64) -> Result<Option<Measured>> {
        self.retire(index as usize % self.ring.slots())
    }

    /// Waits for `slot`'s frame, if any, and returns what it measured.
    fn retire(&mut self, slot: usize) -> Result<Option<Measured>> {
        if self.ring.wait(slot)?.is_none() {
            return Ok(None);
        }
        let stages = self.profiler.borrow().resolve(slot)?;
        let recomputed = self.indirect_passes.as_ref().map(|ind| ind.upsample.recomputed(slot));
        let index = self.in_slot[slot].take().expect("slot had a frame");
        Ok(Some(Measured { index, stages, recomputed }))
    }

    /// Starts frame `index` in slot `index mod FRAMES_IN_FLIGHT`: waits for
    /// the frame that slot had (returned, measured), writes the slot's
    /// uniforms, and records every stage. More stages may follow (the
    /// viewer's `display`) before `submit_frame`.
    pub fn begin_frame(&mut self, index: u64) -> Result<(FrameInFlight, Option<Measured>)> {
        let slot = index as usize % self.ring.slots();
        let retired = self.retire(slot)?;
        self.frame_ubos[slot].write(0, &[self.uniforms]);
        let capturing = self.capture.as_ref().is_some_and(|c| c.frame as u64 == index);
        if capturing {
            let (Some(rd), Some(c)) = (&self.gpu.renderdoc, &self.capture) else {
                return Err(Error::Device("a RenderDoc capture was asked for but RenderDoc is not loaded".into()));
            };
            rd.set_path_template(&c.template)?;
            rd.start(&self.gpu.instance, &format!("vplab {} frame {index}", self.settings.technique.name()));
        }
        let _frame = self.gpu.advance_frame();
        let cb = self.ring.begin(slot)?;
        self.profiler.get_mut().begin_frame(cb, slot);
        self.record(cb, slot);
        Ok((FrameInFlight { index, slot, cb, tail: None, capturing }, retired))
    }

    /// Starts `frame`'s tail: stages recorded from now on go into a second
    /// batch, which alone waits on `submit_frame`'s semaphores (the viewer's
    /// `display` and `present` wait for the swapchain image; the renderer's
    /// stages, transfers included, do not).
    pub fn begin_tail(&self, frame: &mut FrameInFlight) -> Result<()> {
        frame.tail = Some(self.ring.begin_tail(frame.slot)?);
        Ok(())
    }

    /// Records one more stage into `frame` after the renderer's own (the
    /// viewer's display), timed and labelled like them.
    pub fn record_stage(
        &self,
        frame: &FrameInFlight,
        name: &str,
        images: &[(&Image, Access)],
        body: impl FnOnce(&Gpu, avk::CommandBuffer),
    ) {
        let cb = frame.tail.unwrap_or(frame.cb);
        Recorder::new(&self.gpu, cb, &mut self.profiler.borrow_mut()).pass(name, images, body);
    }

    /// Submits `frame`, waiting on `waits` and signalling `signals` (in its
    /// tail's batch, if it has one); ends a RenderDoc capture begun with it.
    pub fn submit_frame(
        &mut self,
        frame: FrameInFlight,
        waits: &[(avk::Semaphore, avk::PipelineStageFlags)],
        signals: &[avk::Semaphore],
    ) -> Result<()> {
        self.ring.submit_with(frame.slot, self.gpu.current_frame(), frame.tail.is_some(), waits, signals)?;
        self.in_slot[frame.slot] = Some(frame.index);
        if frame.capturing {
            let rd = self.gpu.renderdoc.as_ref().expect("checked in begin_frame");
            let path = rd.end(&self.gpu.instance)?;
            self.captures.push(path);
        }
        Ok(())
    }

    /// Waits for every frame in flight and returns what they measured.
    pub fn finish_frames(&mut self) -> Result<Vec<Measured>> {
        let mut out = Vec::new();
        for slot in 0..self.ring.slots() {
            out.extend(self.retire(slot)?);
        }
        Ok(out)
    }

    /// Sets the exposure of final.png from the next frame on. Call between
    /// `render` calls only: no frame may be in flight.
    pub fn set_exposure(&mut self, exposure: f32) {
        self.settings.exposure = exposure;
        self.uniforms.params[0] = exposure;
        for ubo in &self.frame_ubos {
            ubo.write(0, &[self.uniforms]);
        }
    }

    /// After `render`: sets the exposure that maps the 95th percentile of
    /// directly lit outgoing radiance (luminance) to 0.8 (1 when nothing is
    /// lit), and composites the last frame again with it; returns it.
    pub fn auto_expose(&mut self) -> Result<f32> {
        let o = self.read_back()?;
        let mut lum: Vec<f32> = (0..(o.width * o.height) as usize)
            .map(|i| {
                let c = |k: usize| o.albedo[3 * i + k] * o.direct[3 * i + k] / std::f32::consts::PI;
                0.2126 * c(0) + 0.7152 * c(1) + 0.0722 * c(2)
            })
            .filter(|&l| l > 0.0 && l.is_finite())
            .collect();
        let exposure = if lum.is_empty() {
            1.0
        } else {
            lum.sort_by(f32::total_cmp);
            0.8 / lum[(lum.len() - 1) * 95 / 100]
        };
        self.set_exposure(exposure);
        self.recomposite()?;
        Ok(exposure)
    }

    /// Runs the composite pass alone on the images of the last frame.
    fn recomposite(&self) -> Result<()> {
        let gpu = &self.gpu;
        one_shot(gpu, "recomposite", |cb| {
            crate::frame::begin_label(gpu, cb, "composite");
            for image in [&self.direct, &self.indirect, &self.albedo, &self.normal] {
                image.transition(cb, Access::SampledFragment);
            }
            self.final_color.transition(cb, Access::ColorAttachment);
            self.composite_pass.record(gpu, cb, self.frame_sets.sets[0]);
            crate::frame::end_label(gpu, cb);
        })
    }

    /// Copies every layer of `images` to the host: tightly packed texels,
    /// layer after layer, row 0 first.
    pub fn download(&self, images: &[&Image]) -> Result<Vec<Vec<u8>>> {
        let gpu = &self.gpu;
        let buffers = images
            .iter()
            .map(|img| {
                let d = &img.desc;
                Buffer::new(
                    gpu,
                    &format!("readback.{}", img.name),
                    d.width as u64 * d.height as u64 * d.layers as u64 * texel_bytes(d.format),
                    avk::BufferUsageFlags::TRANSFER_DST,
                    MemoryLocation::GpuToCpu,
                )
            })
            .collect::<Result<Vec<_>>>()?;
        one_shot(gpu, "readback", |cb| {
            crate::frame::begin_label(gpu, cb, "readback");
            for (img, buf) in images.iter().zip(&buffers) {
                img.transition(cb, Access::TransferSrc);
                let copy = avk::BufferImageCopy::default()
                    .image_subresource(avk::ImageSubresourceLayers {
                        aspect_mask: avk::ImageAspectFlags::COLOR,
                        mip_level: 0,
                        base_array_layer: 0,
                        layer_count: img.desc.layers,
                    })
                    .image_extent(avk::Extent3D { width: img.desc.width, height: img.desc.height, depth: 1 });
                unsafe {
                    gpu.device.cmd_copy_image_to_buffer(
                        cb,
                        img.handle,
                        avk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                        buf.handle,
                        &[copy],
                    )
                };
            }
            // Make the copies visible to the host (a fence alone does not).
            let to_host = avk::MemoryBarrier::default()
                .src_access_mask(avk::AccessFlags::TRANSFER_WRITE)
                .dst_access_mask(avk::AccessFlags::HOST_READ);
            unsafe {
                gpu.device.cmd_pipeline_barrier(
                    cb,
                    avk::PipelineStageFlags::TRANSFER,
                    avk::PipelineStageFlags::HOST,
                    avk::DependencyFlags::empty(),
                    &[to_host],
                    &[],
                    &[],
                )
            };
            crate::frame::end_label(gpu, cb);
        })?;
        Ok(buffers.iter().map(|b| b.read_bytes().to_vec()).collect())
    }

    /// Copies the output images to the host and converts them to RGB.
    pub fn read_back(&self) -> Result<Outputs> {
        let (w, h) = (self.settings.width, self.settings.height);
        let images = [&self.final_color, &self.direct, &self.indirect, &self.position, &self.normal, &self.albedo];
        let bytes = self.download(&images)?;
        let rgb = |i: usize| decode_rgb(images[i].desc.format, &bytes[i]);
        let final_rgb8 = bytes[0].chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
        Ok(Outputs {
            width: w,
            height: h,
            final_rgb8,
            direct: rgb(1),
            indirect: rgb(2),
            position: rgb(3),
            normal: rgb(4),
            albedo: rgb(5),
        })
    }

    /// Copies the RSM to the host (None for the direct technique), flux in W.
    pub fn read_rsm(&self) -> Result<Option<RsmReadback>> {
        let Some(ind) = &self.indirect_passes else { return Ok(None) };
        let r = &ind.rsm;
        let bytes = self.download(&[&r.position, &r.normal, &r.flux])?;
        let rgba = |format: avk::Format, b: &[u8]| -> Vec<[f32; 4]> {
            decode_rgba(format, b).chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect()
        };
        let unit = self.uniforms.rsm[1];
        let d = &r.position.desc;
        Ok(Some(RsmReadback {
            width: d.width,
            height: d.height,
            layers: d.layers,
            position: rgba(r.position.desc.format, &bytes[0]),
            normal: rgba(r.normal.desc.format, &bytes[1]).iter().map(|c| [c[0], c[1], c[2]]).collect(),
            flux: rgba(r.flux.desc.format, &bytes[2]).iter().map(|c| [c[0] * unit, c[1] * unit, c[2] * unit]).collect(),
        }))
    }

    /// The interleaving stages' images as the last frame left them (None
    /// when they do not run).
    pub fn read_interleave(&self) -> Result<Option<InterleaveReadback>> {
        let (Some(il), Some(ind)) = (self.interleave(), &self.indirect_passes) else { return Ok(None) };
        let images = [&il.receivers[0], &il.receivers[1], &il.lit, &il.merged, &il.edges, &ind.lowres];
        let mut bytes = self.download(&images)?;
        let rgba = |i: usize| decode_rgba(images[i].desc.format, &bytes[i]);
        let (split_position, split_normal, lit, merged, blurred) = (rgba(0), rgba(1), rgba(2), rgba(3), rgba(5));
        Ok(Some(InterleaveReadback {
            width: il.lit.desc.width,
            height: il.lit.desc.height,
            split_position,
            split_normal,
            lit,
            merged,
            edges: std::mem::take(&mut bytes[4]),
            blurred,
        }))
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

    /// Replaces the camera and light (same kind of light: the RSM's layers
    /// depend on it); frames begun from now on use them.
    pub fn set_view(&mut self, camera: Camera, light: Light) {
        let exposure = self.settings.exposure;
        self.camera = camera;
        self.light = light;
        self.uniforms = frame_uniforms(&self.scene, &self.light, &self.camera, &self.settings);
        self.uniforms.params[0] = exposure;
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

    /// Whether SII's VPL positions are half floats (false for other techniques).
    /// Dispatches of the upsample per frame (bands of the exhaustive
    /// recomputation; None without an upsample).
    pub fn upsample_dispatches(&self) -> Option<usize> {
        self.indirect_passes.as_ref().map(|i| i.upsample.dispatches())
    }

    /// The format of the gather's offsets (None without them).
    pub fn offsets_format(&self) -> Option<avk::Format> {
        self.indirect_passes.as_ref().and_then(|i| i.offsets.as_ref()).map(|o| o.desc.format)
    }

    pub fn vpl_half_positions(&self) -> bool {
        matches!(&self.indirect_passes, Some(Indirect { estimator: Estimator::Splat(sii), .. }) if sii.select.half_positions())
    }

    /// SII's VPLs as the last frame chose them (None for other techniques).
    pub fn read_vpls(&self) -> Result<Option<VplReadback>> {
        let Some(Indirect { estimator: Estimator::Splat(sii), .. }) = &self.indirect_passes else { return Ok(None) };
        let select = &sii.select;
        let gpu = &self.gpu;
        let positions = &self.download(&[&select.positions])?[0];
        let weights = &select.weights;
        let readback = Buffer::new(
            gpu,
            "readback.vpl.weights",
            weights.size,
            avk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        one_shot(gpu, "readback.vpl", |cb| {
            use avk::{AccessFlags as A, PipelineStageFlags as S};
            crate::vk::memory_barrier(&gpu.device, cb, (S::ALL_COMMANDS, A::SHADER_WRITE), (S::TRANSFER, A::TRANSFER_READ));
            let region = avk::BufferCopy { src_offset: 0, dst_offset: 0, size: weights.size };
            // SAFETY: `cb` is recording outside a render pass; both buffers hold `weights.size` bytes.
            unsafe { gpu.device.cmd_copy_buffer(cb, weights.handle, readback.handle, &[region]) };
            crate::vk::memory_barrier(&gpu.device, cb, (S::TRANSFER, A::TRANSFER_WRITE), (S::HOST, A::HOST_READ));
        })?;
        let words: Vec<f32> =
            readback.read_bytes().chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
        let (w, h, layers) = (self.settings.rsm_width, self.settings.rsm_height, self.uniforms.shadow[3] as u32);
        let uv: Vec<[f32; 2]> = match select.positions.desc.format {
            avk::Format::R16G16_SFLOAT => positions
                .chunks_exact(4)
                .map(|p| [half::f16::from_le_bytes([p[0], p[1]]).to_f32(), half::f16::from_le_bytes([p[2], p[3]]).to_f32()])
                .collect(),
            _ => positions
                .chunks_exact(8)
                .map(|p| [f32::from_le_bytes([p[0], p[1], p[2], p[3]]), f32::from_le_bytes([p[4], p[5], p[6], p[7]])])
                .collect(),
        };
        // As shaders/common/sii.glsl decodes them.
        let texels = uv
            .iter()
            .map(|&[u, v]| {
                let s = ((u * w as f32) as u32).min(w - 1);
                let row = ((v * (h * layers) as f32) as u32).min(h * layers - 1);
                [s, row % h, row / h]
            })
            .collect();
        let unit = self.uniforms.rsm[1] as f64;
        let total_flux = words[0] as f64 * unit;
        let (t, area, n) = (self.uniforms.splat[0] as f64, self.uniforms.splat[1] as f64, self.settings.vpls as f64);
        Ok(Some(VplReadback {
            texels,
            weights: words[1..].to_vec(),
            total_flux,
            cut_irradiance: if area > 0.0 { t * total_flux / (n * area) } else { 0.0 },
        }))
    }
}

impl Indirect {
    #[allow(clippy::too_many_arguments)]
    fn new(
        gpu: &Arc<Gpu>,
        s: &Settings,
        layers: u32,
        frame_layout: &SetLayout,
        samplers: &Samplers,
        gpu_scene: &GpuScene,
        gbuffer: [&Image; 2],
        indirect: &Image,
    ) -> Result<Indirect> {
        let rsm = RsmImages::new(gpu, s.rsm_width, s.rsm_height, layers, s.flux_precision)?;
        let rsm_pass = RsmPass::new(gpu, &rsm, frame_layout, gpu_scene)?;
        let (w, h) = (s.indirect_width, s.indirect_height);
        let layout = Layout::new(s.pattern, w, h);
        // The points the VPLs stand at, in [0,1]² (for the coherent
        // assignment), and their measures (for the subsets' scales): the
        // gather's disc offsets, equally weighted, or SII's grid cells.
        let disc = matches!(s.technique, Technique::Rsm | Technique::Exhaustive).then(|| gather::disc_offsets(s.vpls, s.seed));
        let (points, measures): (Vec<[f32; 2]>, Vec<f32>) = match &disc {
            Some(d) => d.iter().map(|o| ([0.5 * (o[0] + 1.0), 0.5 * (o[1] + 1.0)], 1.0)).unzip(),
            None => vpl_select::grid_points(s.vpls, (s.rsm_width, s.rsm_height * layers), None)
                .iter()
                .map(|p| ([p[0], p[1]], p[2]))
                .unzip(),
        };
        let assignment = if s.interleaved() {
            interleave::assign(s.pattern, s.vpl_assign, s.seed, &points, &measures)?
        } else {
            Assignment::whole(s.vpls)
        };
        let offsets = match &disc {
            Some(d) => {
                let ordered: Vec<[f32; 2]> = assignment.order.iter().map(|&v| d[v as usize]).collect();
                let half_error = gather::half_offset_error_texels(s.gather_radius(layers), layers, (s.rsm_width, s.rsm_height));
                Some(gather::upload_offsets(gpu, &ordered, s.offsets_format.precision_for(half_error)?)?)
            }
            None => None,
        };
        let lowres = target(gpu, "indirect.lowres", IRRADIANCE_FORMAT, w, h, avk::ImageUsageFlags::STORAGE)?;
        let interleave = if s.interleaved() {
            let storage = avk::ImageUsageFlags::STORAGE;
            let receivers = [
                target(gpu, "split.position", POSITION_FORMAT, w, h, storage)?,
                target(gpu, "split.normal", NORMAL_FORMAT, w, h, storage)?,
            ];
            let split = split::split(gpu, frame_layout, samplers, s.split, &layout, gbuffer, [&receivers[0], &receivers[1]])?;
            let lit = target(gpu, "interleave.lit", IRRADIANCE_FORMAT, w, h, avk::ImageUsageFlags::empty())?;
            let merged = target(gpu, "interleave.merged", IRRADIANCE_FORMAT, w, h, storage)?;
            let merge = merge::merge(gpu, frame_layout, samplers, s.split, &layout, &lit, &merged)?;
            let edges = target(gpu, "discontinuity.edges", blur::EDGES_FORMAT, w, h, avk::ImageUsageFlags::empty())?;
            let discontinuity = blur::discontinuity(gpu, frame_layout, samplers, gbuffer, &edges)?;
            let blur = BlurPass::new(gpu, frame_layout, samplers, s.pattern, s.blur_sigma, &merged, &edges, &lowres)?;
            Some(Interleave { layout, receivers, split, lit, merge, merged, edges, discontinuity, blur })
        } else {
            None
        };
        let draws = interleave::lighting_draws(interleave.as_ref().map(|i| &i.layout), &assignment, s.subset_weights, w, h);
        // What the lighting reads and writes: the split buffers when interleaving.
        let (receivers, output) = match &interleave {
            Some(i) => ([&i.receivers[0], &i.receivers[1]], &i.lit),
            None => (gbuffer, &lowres),
        };
        let estimator = match (s.technique, &offsets) {
            (Technique::Rsm, Some(offsets)) => {
                Estimator::Gather(gather::new(gpu, frame_layout, samplers, output, receivers, &rsm, offsets)?)
            }
            (Technique::Exhaustive, _) => Estimator::Exhaustive(ExhaustivePass::new(
                gpu,
                frame_layout,
                samplers,
                &lowres,
                gbuffer,
                &rsm,
                s.dispatch_evaluations,
            )?),
            (Technique::Sii, _) => {
                let select = VplSelectPass::new(
                    gpu,
                    frame_layout,
                    samplers,
                    &rsm,
                    &assignment.order,
                    s.vpl_sampling,
                    s.vpl_positions,
                    s.vpl_jitter.then_some(s.seed),
                )?;
                let splat = SplatPass::new(
                    gpu,
                    frame_layout,
                    samplers,
                    output,
                    receivers,
                    &rsm,
                    &select.positions,
                    &select.weights,
                    s.splat_draws,
                    s.splat_depth_tested(),
                )?;
                Estimator::Splat(Box::new(Sii { select, splat }))
            }
            (t, _) => return Err(Error::Unsupported(format!("--technique {} is not implemented yet", t.name()))),
        };
        let inputs = match (&estimator, &offsets) {
            (Estimator::Splat(sii), _) => UpsampleInputs::Sii { positions: &sii.select.positions, weights: &sii.select.weights },
            (Estimator::Exhaustive(_), Some(offsets)) => {
                UpsampleInputs::Exhaustive { offsets, dispatch_evaluations: s.dispatch_evaluations }
            }
            (_, Some(offsets)) => UpsampleInputs::Rsm { offsets },
            _ => unreachable!("the gather and the exhaustive sum have offsets"),
        };
        let upsample =
            UpsamplePass::new(gpu, frame_layout, samplers, &lowres, indirect, gbuffer, &rsm, inputs, FRAMES_IN_FLIGHT)?;
        Ok(Indirect { rsm, rsm_pass, offsets, lowres, estimator, draws, interleave, upsample })
    }
}
