//! Render passes and framebuffers, owned by the project. Attachments stay in
//! their attachment layout across the pass (barriers outside the pass, from
//! `Image::transition`, do the layout changes), are cleared on load and
//! stored.
use super::owned::{destroy_framebuffer, destroy_render_pass, Owned};
use super::{Gpu, Image};
use crate::Result;
use ash::vk;
use std::sync::Arc;

/// An attachment cleared (or loaded) on load, stored, and kept in `layout` throughout.
fn attachment(format: vk::Format, layout: vk::ImageLayout, load: vk::AttachmentLoadOp) -> vk::AttachmentDescription {
    vk::AttachmentDescription::default()
        .format(format)
        .samples(vk::SampleCountFlags::TYPE_1)
        .load_op(load)
        .store_op(vk::AttachmentStoreOp::STORE)
        .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
        .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
        .initial_layout(layout)
        .final_layout(layout)
}

pub struct RenderTarget {
    pub render_pass: Owned<vk::RenderPass>,
    pub framebuffer: Owned<vk::Framebuffer>,
    pub extent: vk::Extent2D,
    pub color_count: u32,
    pub has_depth: bool,
    clear: Vec<vk::ClearValue>,
}

impl RenderTarget {
    /// A single-subpass render pass writing `colors` (cleared to zero) and an
    /// optional `depth` (cleared to 1). `layer` picks one layer of layered
    /// attachments.
    pub fn new(gpu: &Arc<Gpu>, name: &str, colors: &[&Image], depth: Option<&Image>, layer: Option<u32>) -> Result<RenderTarget> {
        Self::build(gpu, name, colors, depth, layer, vk::AttachmentLoadOp::CLEAR)
    }

    /// Like `new`, but the depth attachment keeps what an earlier pass wrote
    /// (colours are still cleared).
    pub fn with_loaded_depth(gpu: &Arc<Gpu>, name: &str, colors: &[&Image], depth: &Image) -> Result<RenderTarget> {
        Self::build(gpu, name, colors, Some(depth), None, vk::AttachmentLoadOp::LOAD)
    }

    fn build(
        gpu: &Arc<Gpu>,
        name: &str,
        colors: &[&Image],
        depth: Option<&Image>,
        layer: Option<u32>,
        depth_load: vk::AttachmentLoadOp,
    ) -> Result<RenderTarget> {
        let mut attachments = Vec::new();
        let mut views = Vec::new();
        let mut clear = Vec::new();
        let view_of = |img: &Image| match layer {
            Some(l) if !img.layer_views.is_empty() => img.layer_views[l as usize],
            _ => img.view,
        };
        for img in colors {
            attachments.push(attachment(img.desc.format, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL, vk::AttachmentLoadOp::CLEAR));
            views.push(view_of(img));
            clear.push(vk::ClearValue { color: vk::ClearColorValue { float32: [0.0; 4] } });
        }
        let color_refs: Vec<_> = (0..colors.len() as u32)
            .map(|i| vk::AttachmentReference { attachment: i, layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL })
            .collect();
        let depth_ref = vk::AttachmentReference {
            attachment: colors.len() as u32,
            layout: vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
        };
        if let Some(img) = depth {
            attachments.push(attachment(img.desc.format, vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL, depth_load));
            views.push(view_of(img));
            clear.push(vk::ClearValue { depth_stencil: vk::ClearDepthStencilValue { depth: 1.0, stencil: 0 } });
        }
        let mut subpass =
            vk::SubpassDescription::default().pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS).color_attachments(&color_refs);
        if depth.is_some() {
            subpass = subpass.depth_stencil_attachment(&depth_ref);
        }
        let subpasses = [subpass];
        let info = vk::RenderPassCreateInfo::default().attachments(&attachments).subpasses(&subpasses);
        let render_pass =
            Owned::new(gpu, unsafe { gpu.device.create_render_pass(&info, None) }?, &format!("{name}.pass"), destroy_render_pass);
        let extent = colors.first().copied().or(depth).map(|i| i.extent()).expect("a render target needs an attachment");
        let fb_info = vk::FramebufferCreateInfo::default()
            .render_pass(render_pass.raw)
            .attachments(&views)
            .width(extent.width)
            .height(extent.height)
            .layers(1);
        let framebuffer = Owned::new(
            gpu,
            unsafe { gpu.device.create_framebuffer(&fb_info, None) }?,
            &format!("{name}.framebuffer"),
            destroy_framebuffer,
        );
        Ok(RenderTarget { render_pass, framebuffer, extent, color_count: colors.len() as u32, has_depth: depth.is_some(), clear })
    }

    /// Begins the pass and sets a full-target viewport and scissor.
    pub fn begin(&self, gpu: &Gpu, cb: vk::CommandBuffer) {
        let area = vk::Rect2D { offset: vk::Offset2D::default(), extent: self.extent };
        let info = vk::RenderPassBeginInfo::default()
            .render_pass(self.render_pass.raw)
            .framebuffer(self.framebuffer.raw)
            .render_area(area)
            .clear_values(&self.clear);
        let viewport = vk::Viewport {
            x: 0.0,
            y: 0.0,
            width: self.extent.width as f32,
            height: self.extent.height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        };
        unsafe {
            gpu.device.cmd_begin_render_pass(cb, &info, vk::SubpassContents::INLINE);
            gpu.device.cmd_set_viewport(cb, 0, &[viewport]);
            gpu.device.cmd_set_scissor(cb, 0, &[area]);
        }
    }

    pub fn end(&self, gpu: &Gpu, cb: vk::CommandBuffer) {
        unsafe { gpu.device.cmd_end_render_pass(cb) };
    }
}
