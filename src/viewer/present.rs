//! The viewer's swapchain: recreated for the window's size and vsync, and
//! the `present` stage that blits the display output into its image.
use super::Viewer;
use crate::vk::{Gpu, Image, Swapchain};
use crate::Result;
use ash::vk;

impl Viewer {
    /// Recreates the swapchain for the window's size; false while the
    /// window has no area (minimised).
    pub(super) fn recreate_swapchain(&mut self) -> Result<bool> {
        let size = self.window.inner_size();
        if size.width == 0 || size.height == 0 {
            return Ok(false);
        }
        self.drain()?;
        let wanted = vk::Extent2D { width: size.width, height: size.height };
        let old = self.swapchain.take();
        let swapchain = Swapchain::new(&self.gpu, &self.surface, wanted, self.vsync, old.as_ref())?;
        drop(old);
        println!(
            "swapchain {}x{}, {} images, {:?}, {:?} (vsync {})",
            swapchain.extent.width,
            swapchain.extent.height,
            swapchain.images.len(),
            swapchain.format,
            swapchain.present_mode,
            if self.vsync { "on" } else { "off" }
        );
        if (swapchain.extent.width, swapchain.extent.height) != (self.args.settings.width, self.args.settings.height) {
            (self.args.settings.width, self.args.settings.height) = (swapchain.extent.width, swapchain.extent.height);
            self.rebuild = true;
        }
        self.swapchain = Some(swapchain);
        self.swapchain_dirty = false;
        self.reset_timings();
        Ok(true)
    }
}

/// The `present` stage: the swapchain image to TRANSFER_DST (its old
/// contents discarded), the display output blitted into it (the blit
/// converts RGBA to the swapchain's BGRA), then to PRESENT_SRC.
pub(super) fn record_present(gpu: &Gpu, cb: vk::CommandBuffer, output: &Image, target: vk::Image, extent: vk::Extent2D) {
    use vk::{AccessFlags as A, ImageLayout as L, PipelineStageFlags as S};
    let range = vk::ImageSubresourceRange {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        base_mip_level: 0,
        level_count: 1,
        base_array_layer: 0,
        layer_count: 1,
    };
    let barrier = |from: L, to: L, src: A, dst: A| {
        vk::ImageMemoryBarrier::default()
            .image(target)
            .subresource_range(range)
            .old_layout(from)
            .new_layout(to)
            .src_access_mask(src)
            .dst_access_mask(dst)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
    };
    let layers = vk::ImageSubresourceLayers {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        mip_level: 0,
        base_array_layer: 0,
        layer_count: 1,
    };
    let (w, h) = (output.desc.width.min(extent.width) as i32, output.desc.height.min(extent.height) as i32);
    let corners = [vk::Offset3D { x: 0, y: 0, z: 0 }, vk::Offset3D { x: w, y: h, z: 1 }];
    let blit = vk::ImageBlit::default().src_subresource(layers).src_offsets(corners).dst_subresource(layers).dst_offsets(corners);
    // SAFETY: `cb` is recording outside a render pass; the acquire
    // semaphore is waited for at TRANSFER, the first barrier's source stage.
    unsafe {
        let to_dst = [barrier(L::UNDEFINED, L::TRANSFER_DST_OPTIMAL, A::empty(), A::TRANSFER_WRITE)];
        gpu.device.cmd_pipeline_barrier(cb, S::TRANSFER, S::TRANSFER, vk::DependencyFlags::empty(), &[], &[], &to_dst);
        gpu.device.cmd_blit_image(
            cb,
            output.handle,
            L::TRANSFER_SRC_OPTIMAL,
            target,
            L::TRANSFER_DST_OPTIMAL,
            &[blit],
            vk::Filter::NEAREST,
        );
        let to_present = [barrier(L::TRANSFER_DST_OPTIMAL, L::PRESENT_SRC_KHR, A::TRANSFER_WRITE, A::empty())];
        gpu.device.cmd_pipeline_barrier(cb, S::TRANSFER, S::BOTTOM_OF_PIPE, vk::DependencyFlags::empty(), &[], &[], &to_present);
    }
}
