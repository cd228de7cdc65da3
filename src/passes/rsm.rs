//! `rsm`: the scene from the light into a reflective shadow map (SPEC §3):
//! world position (float32: half floats fail on large scenes; w holds the
//! patch area the VPL kernel is regularised with), normal (half floats),
//! flux in units of `FrameUniforms::rsm[1]` (half floats by default, float32
//! as an option) and depth, which is also the direct light's shadow map.
//! Per light one layer, or six cube faces for point lights and wide
//! spots, every light's in one array image (src/lights.rs).
use super::Samplers;
use crate::domain::Precision;
use crate::frame::for_each_layer;
use crate::gpu_scene::GpuScene;
use crate::gpu_types::RsmPush;
use crate::scene::Scene;
use crate::vk::{Blend, DepthTest, Gpu, GraphicsDesc, Image, ImageDesc, Pipeline, RenderTarget, Resource, SetLayout};
use crate::Result;
use ash::vk;
use std::sync::Arc;

pub const RSM_POSITION_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
pub const RSM_NORMAL_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
pub const RSM_DEPTH_FORMAT: vk::Format = crate::formats::DEPTH_FORMAT;

pub struct RsmImages {
    pub position: Image,
    pub normal: Image,
    pub flux: Image,
    pub depth: Image,
}

impl RsmImages {
    pub fn new(gpu: &Arc<Gpu>, width: u32, height: u32, layers: u32, flux: Precision) -> Result<RsmImages> {
        let color = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_SRC;
        let image = |name: &str, format, usage| {
            let mut desc = ImageDesc::new_2d(format, width, height, usage);
            desc.layers = layers;
            desc.array = true;
            Image::new(gpu, name, desc)
        };
        Ok(RsmImages {
            position: image("rsm.position", RSM_POSITION_FORMAT, color)?,
            normal: image("rsm.normal", RSM_NORMAL_FORMAT, color)?,
            flux: image("rsm.flux", flux.rgba(), color)?,
            depth: image(
                "rsm.depth",
                RSM_DEPTH_FORMAT,
                vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::SAMPLED,
            )?,
        })
    }
}

pub struct RsmPass {
    targets: Vec<RenderTarget>,
    pipeline: Pipeline,
}

impl RsmPass {
    pub fn new(gpu: &Arc<Gpu>, images: &RsmImages, frame_layout: &SetLayout, scene: &GpuScene) -> Result<Self> {
        let colors = [&images.position, &images.normal, &images.flux];
        let targets = (0..images.depth.desc.layers)
            .map(|l| RenderTarget::new(gpu, &format!("rsm.layer{l}"), &colors, Some(&images.depth), Some(l)))
            .collect::<Result<Vec<_>>>()?;
        let pipeline = Pipeline::graphics(
            gpu,
            &targets[0],
            &GraphicsDesc {
                name: "rsm",
                vertex: "rsm.vert",
                fragment: Some("rsm.frag"),
                input: scene.attribute_input(),
                sets: &[frame_layout, &scene.material_layout],
                push_bytes: std::mem::size_of::<RsmPush>() as u32,
                depth: DepthTest::NEAREST,
                blend: Blend::Replace,
                // The same bias as the shadow pass: this depth is the shadow map.
                depth_bias: Some(super::shadow::SHADOW_DEPTH_BIAS),
                fragment_constants: &[],
            },
        )?;
        Ok(RsmPass { targets, pipeline })
    }

    /// Records the layers `layers` (one light's: one, or six cube faces).
    pub fn record(
        &self,
        gpu: &Gpu,
        cb: vk::CommandBuffer,
        frame_set: vk::DescriptorSet,
        scene: &Scene,
        gpu_scene: &GpuScene,
        layers: std::ops::Range<u32>,
    ) {
        for_each_layer(gpu, cb, "rsm", layers, |layer| {
            let target = &self.targets[layer as usize];
            target.begin(gpu, cb);
            self.pipeline.bind(gpu, cb, &[frame_set]);
            gpu_scene.draw_by_material(gpu, cb, scene, &self.pipeline, |material| {
                let push = RsmPush {
                    base_color: material.base_color_factor,
                    layer,
                    alpha_cutoff: material.shader_alpha_cutoff(),
                    _pad: [0; 2],
                };
                self.pipeline.push(gpu, cb, &push)
            });
            target.end(gpu, cb);
        });
    }
}

/// What every VPL estimator reads (the gather, the exhaustive sum, SII's
/// splats, the upsample): its receivers (the G-buffer or the split one) and
/// the RSM, as shaders/common/vpl.glsl binds them (set 1, bindings 0–4).
pub fn vpl_inputs(samplers: &Samplers, receivers: [&Image; 2], rsm: &RsmImages) -> [(vk::ImageView, vk::Sampler); 5] {
    let s = samplers.nearest.raw;
    [(receivers[0].view, s), (receivers[1].view, s), (rsm.position.view, s), (rsm.normal.view, s), (rsm.flux.view, s)]
}

/// `vpl_inputs` as descriptor resources (compute passes).
pub fn vpl_resources(samplers: &Samplers, receivers: [&Image; 2], rsm: &RsmImages) -> Vec<(u32, Resource)> {
    vpl_inputs(samplers, receivers, rsm)
        .iter()
        .enumerate()
        .map(|(b, &(view, s))| (b as u32, Resource::Sampled(view, s)))
        .collect()
}
