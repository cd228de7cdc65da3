//! A pass that shades every pixel of its targets with one fragment shader
//! over a full-screen triangle, reading sampled inputs from set 1.
use super::visibility::Visibility;
use crate::interleave::LightingDraw;
use crate::vk::{
    write_set, Blend, DescriptorSets, Gpu, GraphicsDesc, Image, Pipeline, RenderTarget, Resource, SetLayout, VertexInput,
};
use crate::Result;
use ash::vk;
use std::sync::Arc;

pub struct FullscreenPass {
    pub target: RenderTarget,
    pub pipeline: Pipeline,
    _inputs_layout: SetLayout,
    inputs: DescriptorSets,
    /// Set 2, where the pass reads VPL visibility (passes/visibility.rs).
    visibility: Option<vk::DescriptorSet>,
}

impl FullscreenPass {
    /// `inputs[i]` is bound at set 1, binding i.
    pub fn new(
        gpu: &Arc<Gpu>,
        name: &str,
        fragment: &str,
        outputs: &[&Image],
        frame_layout: &SetLayout,
        inputs: &[(vk::ImageView, vk::Sampler)],
    ) -> Result<FullscreenPass> {
        Self::with_push(gpu, name, fragment, outputs, frame_layout, inputs, 0)
    }

    /// `new`, with `push_bytes` of push constants (`record_draws`).
    pub fn with_push(
        gpu: &Arc<Gpu>,
        name: &str,
        fragment: &str,
        outputs: &[&Image],
        frame_layout: &SetLayout,
        inputs: &[(vk::ImageView, vk::Sampler)],
        push_bytes: u32,
    ) -> Result<FullscreenPass> {
        Self::with_visibility(gpu, name, fragment, outputs, frame_layout, inputs, push_bytes, None)
    }

    /// `with_push`, with `visibility`'s set 2, its variant of `fragment` and
    /// its specialization constants (none: `with_push`).
    #[allow(clippy::too_many_arguments)]
    pub fn with_visibility(
        gpu: &Arc<Gpu>,
        name: &str,
        fragment: &str,
        outputs: &[&Image],
        frame_layout: &SetLayout,
        inputs: &[(vk::ImageView, vk::Sampler)],
        push_bytes: u32,
        visibility: Option<&Visibility>,
    ) -> Result<FullscreenPass> {
        let target = RenderTarget::new(gpu, name, outputs, None, None)?;
        let bindings: Vec<_> = (0..inputs.len() as u32)
            .map(|b| (b, vk::DescriptorType::COMBINED_IMAGE_SAMPLER, vk::ShaderStageFlags::FRAGMENT))
            .collect();
        let inputs_layout = SetLayout::new(gpu, &format!("{name}.inputs_layout"), &bindings)?;
        let sets = DescriptorSets::new(gpu, &format!("{name}.inputs"), &inputs_layout, 1)?;
        let writes: Vec<_> = inputs.iter().enumerate().map(|(b, &(view, s))| (b as u32, Resource::Sampled(view, s))).collect();
        write_set(gpu, sets.sets[0], &writes);
        let fragment = visibility.map_or(fragment.to_string(), |v| v.shader(fragment));
        let mut layouts = vec![frame_layout, &inputs_layout];
        layouts.extend(visibility.map(|v| v.layout()));
        let pipeline = Pipeline::graphics(
            gpu,
            &target,
            &GraphicsDesc {
                name,
                vertex: "fullscreen.vert",
                fragment: Some(&fragment),
                input: VertexInput::None,
                sets: &layouts,
                push_bytes,
                depth: None,
                blend: Blend::Replace,
                depth_bias: None,
                fragment_constants: visibility.map_or(&[], |v| v.constants()),
            },
        )?;
        Ok(FullscreenPass {
            target,
            pipeline,
            _inputs_layout: inputs_layout,
            inputs: sets,
            visibility: visibility.map(|v| v.set()),
        })
    }

    pub fn record(&self, gpu: &Gpu, cb: vk::CommandBuffer, frame_set: vk::DescriptorSet) {
        self.target.begin(gpu, cb);
        self.pipeline.bind(gpu, cb, &[frame_set, self.inputs.sets[0]]);
        unsafe { gpu.device.cmd_draw(cb, 3, 1, 0, 0) };
        self.target.end(gpu, cb);
    }

    /// Records one full-viewport triangle per draw, each with its viewport,
    /// scissor and subset (a lighting pass; see `interleave::lighting_draws`).
    pub fn record_draws(&self, gpu: &Gpu, cb: vk::CommandBuffer, frame_set: vk::DescriptorSet, draws: &[LightingDraw]) {
        self.target.begin(gpu, cb);
        let mut sets = vec![frame_set, self.inputs.sets[0]];
        sets.extend(self.visibility);
        self.pipeline.bind(gpu, cb, &sets);
        for d in draws {
            d.set(gpu, cb, &self.pipeline);
            // SAFETY: inside the render pass `target.begin` opened.
            unsafe { gpu.device.cmd_draw(cb, 3, 1, 0, 0) };
        }
        self.target.end(gpu, cb);
    }
}
