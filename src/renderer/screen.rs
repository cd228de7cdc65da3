//! What every technique renders at output resolution: the G-buffer, the
//! direct light (with the direct technique's own shadow map; the others
//! shadow with the RSM's depth), and the composite into the final image.
use super::target;
use crate::domain::Settings;
use crate::formats::{
    ALBEDO_FORMAT, DEPTH_FORMAT, EMISSION_FORMAT, FINAL_FORMAT, IRRADIANCE_FORMAT, NORMAL_FORMAT, POSITION_FORMAT,
};
use crate::gpu_scene::GpuScene;
use crate::passes::{self, fullscreen::FullscreenPass, gbuffer::GBufferPass, shadow::ShadowPass, Samplers};
use crate::vk::{Gpu, Image, ImageDesc, SetLayout};
use crate::Result;
use ash::vk as avk;
use std::sync::Arc;

/// The receivers of every technique: world position (w: camera distance),
/// normal, albedo, and the depth they were tested with.
pub(super) struct GBuffer {
    pub(super) position: Image,
    pub(super) normal: Image,
    pub(super) albedo: Image,
    /// The radiance each pixel's surface emits towards the camera, over
    /// `FrameUniforms::emission_unit`.
    pub(super) emission: Image,
    pub(super) depth: Image,
    pub(super) pass: GBufferPass,
}

impl GBuffer {
    pub(super) fn new(gpu: &Arc<Gpu>, s: &Settings, frame_layout: &SetLayout, gpu_scene: &GpuScene) -> Result<GBuffer> {
        let (w, h) = (s.width, s.height);
        let none = avk::ImageUsageFlags::empty();
        let position = target(gpu, "gbuffer.position", POSITION_FORMAT, w, h, none)?;
        let normal = target(gpu, "gbuffer.normal", NORMAL_FORMAT, w, h, none)?;
        let albedo = target(gpu, "gbuffer.albedo", ALBEDO_FORMAT, w, h, none)?;
        let emission = target(gpu, "gbuffer.emission", EMISSION_FORMAT, w, h, none)?;
        let depth = Image::new(
            gpu,
            "gbuffer.depth",
            ImageDesc::new_2d(DEPTH_FORMAT, w, h, avk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT),
        )?;
        let pass = GBufferPass::new(gpu, [&position, &normal, &albedo, &emission], &depth, frame_layout, gpu_scene)?;
        Ok(GBuffer { position, normal, albedo, emission, depth, pass })
    }
}

/// The direct technique's shadow map (`shadow.map`, one layer or six cube
/// faces) and the pass that renders it.
pub(super) struct Shadow {
    pub(super) map: Image,
    pub(super) pass: ShadowPass,
}

impl Shadow {
    pub(super) fn new(
        gpu: &Arc<Gpu>,
        s: &Settings,
        layers: u32,
        frame_layout: &SetLayout,
        scene: &crate::scene::Scene,
        gpu_scene: &crate::gpu_scene::GpuScene,
    ) -> Result<Shadow> {
        let mut desc = ImageDesc::new_2d(
            DEPTH_FORMAT,
            s.shadow_size,
            s.shadow_size,
            avk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | avk::ImageUsageFlags::SAMPLED,
        );
        desc.layers = layers;
        desc.array = true;
        let map = Image::new(gpu, "shadow.map", desc)?;
        let pass = ShadowPass::new(gpu, &map, frame_layout, scene, gpu_scene)?;
        Ok(Shadow { map, pass })
    }
}

/// The direct light's irradiance at the G-buffer's pixels, shadowed: by
/// the `direct` pass with a shadow map, or (ground truth, no pass) by the
/// trace's shadow rays.
pub(super) struct DirectLight {
    pub(super) irradiance: Image,
    pub(super) pass: Option<FullscreenPass>,
}

impl DirectLight {
    pub(super) fn new(
        gpu: &Arc<Gpu>,
        s: &Settings,
        frame_layout: &SetLayout,
        samplers: &Samplers,
        gbuffer: &GBuffer,
        shadow_depth: Option<&Image>,
    ) -> Result<DirectLight> {
        let usage = if shadow_depth.is_some() { avk::ImageUsageFlags::empty() } else { avk::ImageUsageFlags::STORAGE };
        let irradiance = target(gpu, "direct.irradiance", IRRADIANCE_FORMAT, s.width, s.height, usage)?;
        let pass = shadow_depth
            .map(|depth| {
                passes::direct::new(gpu, frame_layout, samplers, &irradiance, [&gbuffer.position, &gbuffer.normal, depth])
            })
            .transpose()?;
        Ok(DirectLight { irradiance, pass })
    }
}

/// The final image: albedo × (direct + indirect) / π, tone-mapped.
pub(super) struct Composite {
    pub(super) final_color: Image,
    pub(super) pass: FullscreenPass,
}

impl Composite {
    pub(super) fn new(
        gpu: &Arc<Gpu>,
        s: &Settings,
        frame_layout: &SetLayout,
        samplers: &Samplers,
        inputs: [&Image; 5],
    ) -> Result<Composite> {
        let none = avk::ImageUsageFlags::empty();
        let final_color = target(gpu, "composite.final", FINAL_FORMAT, s.width, s.height, none)?;
        let pass = passes::composite::new(gpu, frame_layout, samplers, &final_color, inputs)?;
        Ok(Composite { final_color, pass })
    }
}
