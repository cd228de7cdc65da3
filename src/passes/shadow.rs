//! `shadow`: depth-only rendering of the scene from each light into its
//! layers of the shadow map (one, or six cube faces for a point light), with slope-scaled
//! depth bias. Alpha-masked materials (glTF MASK) are drawn by a second
//! pipeline whose fragment shader cuts them (shadow_masked.frag).
use crate::frame::for_each_layer;
use crate::gpu_scene::GpuScene;
use crate::gpu_types::{RsmPush, ShadowPush};
use crate::scene::Scene;
use crate::vk::{Blend, DepthTest, Gpu, GraphicsDesc, Image, Pipeline, RenderTarget, SetLayout, VertexInput};
use crate::Result;
use ash::vk;
use std::sync::Arc;

/// Rasteriser depth bias (constant, slope) of the shadow pass; recorded in
/// timings.json. The lookup's normal offset does most of the work.
pub const SHADOW_DEPTH_BIAS: (f32, f32) = (1.0, 1.5);

pub struct ShadowPass {
    targets: Vec<RenderTarget>,
    pipeline: Pipeline,
    /// For the masked materials' draws, when the scene has any.
    masked: Option<Pipeline>,
}

impl ShadowPass {
    pub fn new(
        gpu: &Arc<Gpu>,
        shadow_map: &Image,
        frame_layout: &SetLayout,
        scene: &Scene,
        gpu_scene: &GpuScene,
    ) -> Result<Self> {
        let layers = shadow_map.desc.layers;
        let targets = (0..layers)
            .map(|l| RenderTarget::new(gpu, &format!("shadow.layer{l}"), &[], Some(shadow_map), Some(l)))
            .collect::<Result<Vec<_>>>()?;
        let pipeline = Pipeline::graphics(
            gpu,
            &targets[0],
            &GraphicsDesc {
                name: "shadow",
                vertex: "shadow.vert",
                fragment: None,
                input: VertexInput::Positions,
                sets: &[frame_layout],
                push_bytes: std::mem::size_of::<ShadowPush>() as u32,
                depth: DepthTest::NEAREST,
                blend: Blend::Replace,
                depth_bias: Some(SHADOW_DEPTH_BIAS),
                fragment_constants: &[],
            },
        )?;
        let masked = scene
            .materials
            .iter()
            .any(|m| m.alpha_cutoff.is_some())
            .then(|| {
                Pipeline::graphics(
                    gpu,
                    &targets[0],
                    &GraphicsDesc {
                        name: "shadow.masked",
                        vertex: "rsm.vert",
                        fragment: Some("shadow_masked.frag"),
                        input: gpu_scene.attribute_input(),
                        sets: &[frame_layout, &gpu_scene.material_layout],
                        push_bytes: std::mem::size_of::<RsmPush>() as u32,
                        depth: DepthTest::NEAREST,
                        blend: Blend::Replace,
                        depth_bias: Some(SHADOW_DEPTH_BIAS),
                        fragment_constants: &[],
                    },
                )
            })
            .transpose()?;
        Ok(ShadowPass { targets, pipeline, masked })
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
        for_each_layer(gpu, cb, "shadow", layers, |layer| {
            let target = &self.targets[layer as usize];
            target.begin(gpu, cb);
            self.pipeline.bind(gpu, cb, &[frame_set]);
            self.pipeline.push(gpu, cb, &ShadowPush { layer });
            unsafe {
                gpu.device.cmd_bind_vertex_buffers(cb, 0, &[gpu_scene.positions.handle], &[0]);
                gpu.device.cmd_bind_index_buffer(cb, gpu_scene.indices.handle, 0, vk::IndexType::UINT32);
            }
            match &self.masked {
                // Material does not matter to opaque depth: one draw for the scene.
                None => unsafe { gpu.device.cmd_draw_indexed(cb, scene.indices.len() as u32, 1, 0, 0, 0) },
                Some(masked) => {
                    for d in scene.draws.iter().filter(|d| scene.materials[d.material as usize].alpha_cutoff.is_none()) {
                        // SAFETY: inside the render pass, the pipeline and buffers bound.
                        unsafe { gpu.device.cmd_draw_indexed(cb, d.index_count, 1, d.first_index, 0, 0) };
                    }
                    masked.bind(gpu, cb, &[frame_set]);
                    let is_masked = |m: &crate::scene::Material| m.alpha_cutoff.is_some();
                    gpu_scene.draw_materials(gpu, cb, scene, masked, is_masked, |m| {
                        let push = RsmPush {
                            base_color: m.base_color_factor,
                            layer,
                            alpha_cutoff: m.shader_alpha_cutoff(),
                            _pad: [0; 2],
                        };
                        masked.push(gpu, cb, &push)
                    });
                }
            }
            target.end(gpu, cb);
        });
    }
}
