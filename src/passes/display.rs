//! `display` (viewer only): shows one of the frame's buffers — the final
//! image, a G-buffer or RSM attribute, an interleaving stage's image —
//! in the offscreen `display.output` (shaders/display.frag), which the
//! `present` stage then copies into the swapchain image. The viewer's
//! overlay (its live timings) is blended over the top-left corner.
use crate::gpu_types::DisplayPush;
use crate::vk::{
    self, one_shot, write_set, Access, Blend, DescriptorSets, Gpu, GraphicsDesc, Image, ImageDesc, Owned, Pipeline, RenderTarget,
    Resource, SetLayout, VertexInput,
};
use crate::Result;
use ash::vk as avk;
use std::sync::Arc;

/// Which of the shader's bindings an image is read through.
fn binding_of(image: &Image) -> u32 {
    if image.desc.format == avk::Format::R8_UINT {
        2
    } else if image.desc.array {
        1
    } else {
        0
    }
}

pub struct DisplayPass {
    target: RenderTarget,
    pipeline: Pipeline,
    _layout: SetLayout,
    /// One set per buffer shown: the buffer at its binding, 1x1 stand-ins at the others.
    sets: DescriptorSets,
    bindings: Vec<u32>,
    _sampler: Owned<avk::Sampler>,
    _stand_ins: [Image; 3],
}

impl DisplayPass {
    /// A pass showing any of `buffers` in `output`, with `overlay` (R8
    /// coverage) over its top-left corner.
    pub fn new(gpu: &Arc<Gpu>, output: &Image, buffers: &[&Image], overlay: &Image) -> Result<DisplayPass> {
        let stage = avk::ShaderStageFlags::FRAGMENT;
        let sampled = avk::DescriptorType::COMBINED_IMAGE_SAMPLER;
        let layout = SetLayout::new(
            gpu,
            "display.inputs_layout",
            &[(0, sampled, stage), (1, sampled, stage), (2, sampled, stage), (3, sampled, stage)],
        )?;
        let sampler = vk::sampler(gpu, "display.sampler", avk::Filter::NEAREST, avk::SamplerAddressMode::CLAMP_TO_EDGE, false)?;
        let stand_in = |name: &str, format, array| {
            let mut desc = ImageDesc::new_2d(format, 1, 1, avk::ImageUsageFlags::SAMPLED);
            desc.array = array;
            Image::new(gpu, name, desc)
        };
        let stand_ins = [
            stand_in("display.stand_in_2d", avk::Format::R8G8B8A8_UNORM, false)?,
            stand_in("display.stand_in_array", avk::Format::R8G8B8A8_UNORM, true)?,
            stand_in("display.stand_in_uint", avk::Format::R8_UINT, false)?,
        ];
        one_shot(gpu, "display.stand_ins", |cb| {
            for image in &stand_ins {
                image.transition(cb, Access::SampledFragment);
            }
        })?;
        let sets = DescriptorSets::new(gpu, "display.inputs", &layout, buffers.len() as u32)?;
        let bindings: Vec<u32> = buffers.iter().map(|b| binding_of(b)).collect();
        for ((set, image), &binding) in sets.sets.iter().zip(buffers).zip(&bindings) {
            let mut writes: Vec<_> = (0..3u32)
                .map(|b| {
                    let view = if b == binding { image.view } else { stand_ins[b as usize].view };
                    (b, Resource::Sampled(view, sampler.raw))
                })
                .collect();
            writes.push((3, Resource::Sampled(overlay.view, sampler.raw)));
            write_set(gpu, *set, &writes);
        }
        let target = RenderTarget::new(gpu, "display", &[output], None, None)?;
        let pipeline = Pipeline::graphics(
            gpu,
            &target,
            &GraphicsDesc {
                name: "display",
                vertex: "fullscreen.vert",
                fragment: Some("display.frag"),
                input: VertexInput::None,
                sets: &[&layout],
                push_bytes: std::mem::size_of::<DisplayPush>() as u32,
                depth: None,
                blend: Blend::Replace,
                depth_bias: None,
                fragment_constants: &[],
            },
        )?;
        Ok(DisplayPass { target, pipeline, _layout: layout, sets, bindings, _sampler: sampler, _stand_ins: stand_ins })
    }

    /// Draws buffer `index` (of those given to `new`) with `push` (its mode
    /// and binding are filled in here).
    pub fn record(&self, gpu: &Gpu, cb: avk::CommandBuffer, index: usize, mut push: DisplayPush) {
        push.mode[1] = self.bindings[index];
        self.target.begin(gpu, cb);
        self.pipeline.bind(gpu, cb, &[self.sets.sets[index]]);
        self.pipeline.push(gpu, cb, &push);
        // SAFETY: inside the render pass `target.begin` opened.
        unsafe { gpu.device.cmd_draw(cb, 3, 1, 0, 0) };
        self.target.end(gpu, cb);
    }
}
