//! `gbuffer`: rasterises the scene from the camera into world position
//! (RGBA32F: xyz, distance to camera), normal (RGBA16F: xyz; w: 1 on
//! geometry, 0.5 where the light is behind the side seen, 0 on background)
//! and albedo (RGBA8), the radiance it emits towards the camera (RGBA16F,
//! over the frame's emission unit), with a D32 depth buffer.
use crate::gpu_scene::GpuScene;
use crate::gpu_types::MaterialPush;
use crate::scene::Scene;
use crate::vk::{Blend, DepthTest, Gpu, GraphicsDesc, Image, Pipeline, RenderTarget, SetLayout};
use crate::Result;
use ash::vk;
use std::sync::Arc;

pub struct GBufferPass {
    pub target: RenderTarget,
    pub pipeline: Pipeline,
}

impl GBufferPass {
    pub fn new(gpu: &Arc<Gpu>, outputs: [&Image; 4], depth: &Image, frame_layout: &SetLayout, scene: &GpuScene) -> Result<Self> {
        let target = RenderTarget::new(gpu, "gbuffer", &outputs, Some(depth), None)?;
        let pipeline = Pipeline::graphics(
            gpu,
            &target,
            &GraphicsDesc {
                name: "gbuffer",
                vertex: "gbuffer.vert",
                fragment: Some("gbuffer.frag"),
                input: scene.attribute_input(),
                sets: &[frame_layout, &scene.material_layout],
                push_bytes: std::mem::size_of::<MaterialPush>() as u32,
                depth: DepthTest::NEAREST,
                blend: Blend::Replace,
                depth_bias: None,
                fragment_constants: &[],
            },
        )?;
        Ok(GBufferPass { target, pipeline })
    }

    pub fn record(&self, gpu: &Gpu, cb: vk::CommandBuffer, frame_set: vk::DescriptorSet, scene: &Scene, gpu_scene: &GpuScene) {
        self.target.begin(gpu, cb);
        self.pipeline.bind(gpu, cb, &[frame_set]);
        let unit = scene.emission_unit();
        gpu_scene.draw_by_material(gpu, cb, scene, &self.pipeline, |material| {
            self.pipeline.push(
                gpu,
                cb,
                &MaterialPush {
                    base_color: material.base_color_factor,
                    emissive: {
                        let [r, g, b] = material.emissive.map(|c| c / unit);
                        let sides = if material.is_emissive() { material.emitting_sides() as f32 } else { 0.0 };
                        [r, g, b, sides]
                    },
                    alpha_cutoff: material.shader_alpha_cutoff(),
                    _pad: [0; 3],
                },
            )
        });
        self.target.end(gpu, cb);
    }
}
