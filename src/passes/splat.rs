//! `splat_depth` and `splat`: SII's scatter into the indirect buffer
//! (shaders/splat.vert, splat.frag, splat_depth.frag).
//!
//! Each VPL is one screen-space rectangle over its lobe (see splat.vert);
//! the fragment shader evaluates it at the G-buffer pixel each indirect
//! pixel stands for, and the blend stage adds it in. One instanced draw for
//! all VPLs, or one draw per VPL as the thesis did (`--splat-draws`): the
//! same shader either way (gl_InstanceIndex counts from `firstInstance`),
//! so the two differ in draw calls only, and blend in the same order.
//! With the depth test on, `splat_depth` first writes each indirect pixel's
//! receiver depth, and each rectangle, drawn at its lobe's farthest depth,
//! passes only where the receiver is not behind the lobe.
use super::rsm::RsmImages;
use super::visibility::Visibility;
use super::Samplers;
use crate::domain::SplatDraws;
use crate::gpu_types::SubsetPush;
use crate::interleave::LightingDraw;
use crate::vk::{
    write_set, Access, Blend, Buffer, DepthTest, DescriptorSets, Gpu, GraphicsDesc, Image, ImageDesc, Pipeline, RenderTarget,
    Resource, SetLayout, VertexInput,
};
use crate::{Error, Result};
use ash::vk;
use std::sync::Arc;

/// Vertices of one splat: a rectangle as a two-triangle strip. Every vertex
/// reads its VPL and projects the lobe's box (splat.vert), so 4 rather than
/// a list's 6 is a third less vertex work, for the same two triangles.
const SPLAT_VERTICES: u32 = 4;

pub struct SplatPass {
    target: RenderTarget,
    pipeline: Pipeline,
    /// The receivers' depths at indirect resolution, when depth-testing.
    depth: Option<(Image, RenderTarget, Pipeline)>,
    _layout: SetLayout,
    set: DescriptorSets,
    draws: SplatDraws,
    /// Set 2, where the splats read VPL visibility (passes/visibility.rs).
    visibility: Option<vk::DescriptorSet>,
}

impl SplatPass {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        gpu: &Arc<Gpu>,
        frame_layout: &SetLayout,
        samplers: &Samplers,
        output: &Image,
        receivers: [&Image; 2],
        rsm: &RsmImages,
        positions: &Image,
        weights: &Buffer,
        draws: SplatDraws,
        depth_test: bool,
        visibility: Option<&Visibility>,
    ) -> Result<Self> {
        let props = unsafe { gpu.instance.get_physical_device_format_properties(gpu.physical_device, output.desc.format) };
        if !props.optimal_tiling_features.contains(vk::FormatFeatureFlags::COLOR_ATTACHMENT_BLEND) {
            return Err(Error::Unsupported(format!(
                "the device cannot blend into {:?}, which SII accumulates its splats in",
                output.desc.format
            )));
        }
        let mut resources = super::rsm::vpl_resources(samplers, receivers, rsm);
        resources.push((5, Resource::Sampled(positions.view, samplers.nearest.raw)));
        resources.push((9, Resource::Storage(weights.handle)));
        let stages = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
        let bindings: Vec<_> = resources.iter().map(|(b, r)| (*b, r.descriptor_type(), stages)).collect();
        let layout = SetLayout::new(gpu, "splat.inputs_layout", &bindings)?;
        let set = DescriptorSets::new(gpu, "splat.inputs", &layout, 1)?;
        write_set(gpu, set.sets[0], &resources);
        let sets = [frame_layout, &layout];
        let depth = if depth_test {
            let (w, h) = (output.desc.width, output.desc.height);
            let usage = vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT;
            let image = Image::new(gpu, "splat.depth", ImageDesc::new_2d(crate::formats::DEPTH_FORMAT, w, h, usage))?;
            let target = RenderTarget::new(gpu, "splat_depth", &[], Some(&image), None)?;
            let pipeline = Pipeline::graphics(
                gpu,
                &target,
                &GraphicsDesc {
                    name: "splat_depth",
                    vertex: "fullscreen.vert",
                    fragment: Some("splat_depth.frag"),
                    input: VertexInput::None,
                    sets: &sets,
                    push_bytes: std::mem::size_of::<SubsetPush>() as u32,
                    depth: Some(DepthTest { compare: vk::CompareOp::ALWAYS, write: true }),
                    blend: Blend::NoColor,
                    depth_bias: None,
                    fragment_constants: &[],
                },
            )?;
            Some((image, target, pipeline))
        } else {
            None
        };
        let target = match &depth {
            Some((image, ..)) => RenderTarget::with_loaded_depth(gpu, "splat", &[output], image)?,
            None => RenderTarget::new(gpu, "splat", &[output], None, None)?,
        };
        let fragment = visibility.map_or("splat.frag".to_string(), |v| v.shader("splat.frag"));
        let mut splat_sets = sets.to_vec();
        splat_sets.extend(visibility.map(|v| v.layout()));
        let pipeline = Pipeline::graphics_with_topology(
            gpu,
            &target,
            &GraphicsDesc {
                name: "splat",
                vertex: "splat.vert",
                fragment: Some(&fragment),
                input: VertexInput::None,
                sets: &splat_sets,
                push_bytes: std::mem::size_of::<SubsetPush>() as u32,
                // Receivers inside the lobe are no farther than its far depth.
                depth: depth_test.then_some(DepthTest { compare: vk::CompareOp::GREATER_OR_EQUAL, write: false }),
                blend: Blend::Additive,
                depth_bias: None,
                fragment_constants: visibility.map_or(&[], |v| v.constants()),
            },
            vk::PrimitiveTopology::TRIANGLE_STRIP,
        )?;
        Ok(SplatPass { target, pipeline, depth, _layout: layout, set, draws, visibility: visibility.map(|v| v.set()) })
    }

    /// The receivers' depth image, when the splats are depth-tested.
    pub fn depth_image(&self) -> Option<&Image> {
        self.depth.as_ref().map(|d| &d.0)
    }

    /// Records `splat_depth` (only with the depth test), one triangle per
    /// lighting draw over its tile; its depth image must be a
    /// `DepthAttachment` and the G-buffer `SampledGraphics`.
    pub fn record_depth(&self, gpu: &Gpu, cb: vk::CommandBuffer, frame_set: vk::DescriptorSet, draws: &[LightingDraw]) {
        if let Some((_, target, pipeline)) = &self.depth {
            target.begin(gpu, cb);
            pipeline.bind(gpu, cb, &[frame_set, self.set.sets[0]]);
            for d in draws {
                d.set(gpu, cb, pipeline);
                // SAFETY: inside the render pass `target.begin` opened.
                unsafe { gpu.device.cmd_draw(cb, 3, 1, 0, 0) };
            }
            target.end(gpu, cb);
        }
    }

    /// Records the splats, additively, into the cleared indirect buffer:
    /// per lighting draw (one, or one per sub-buffer) its subset's VPLs.
    pub fn record(&self, gpu: &Gpu, cb: vk::CommandBuffer, frame_set: vk::DescriptorSet, draws: &[LightingDraw]) {
        self.target.begin(gpu, cb);
        let mut sets = vec![frame_set, self.set.sets[0]];
        sets.extend(self.visibility);
        self.pipeline.bind(gpu, cb, &sets);
        for d in draws {
            let SubsetPush { first, count, .. } = d.subset;
            d.set(gpu, cb, &self.pipeline);
            // SAFETY: inside the render pass `target.begin` opened.
            unsafe {
                match self.draws {
                    SplatDraws::Instanced => gpu.device.cmd_draw(cb, SPLAT_VERTICES, count, 0, first),
                    SplatDraws::PerVpl => {
                        for i in first..first + count {
                            gpu.device.cmd_draw(cb, SPLAT_VERTICES, 1, 0, i);
                        }
                    }
                }
            }
        }
        self.target.end(gpu, cb);
    }

    /// The image accesses of `splat` besides its inputs.
    pub fn accesses<'a>(&'a self, output: &'a Image) -> Vec<(&'a Image, Access)> {
        let mut a = vec![(output, Access::ColorAttachment)];
        if let Some((depth, ..)) = &self.depth {
            a.push((depth, Access::DepthAttachment));
        }
        a
    }
}
