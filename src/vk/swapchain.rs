//! The window's surface and swapchain (the viewer's only tie to a window
//! system). Frames are rendered offscreen and copied into a swapchain image
//! by a transfer, so the swapchain needs TRANSFER_DST only and no render
//! pass of its own — and RenderDoc captures replay on offscreen targets
//! (replaying swapchain images crashes lavapipe).
use super::Gpu;
use crate::{Error, Result};
use ash::vk;
use raw_window_handle::{RawDisplayHandle, RawWindowHandle};
use std::sync::Arc;

/// A VkSurfaceKHR, destroyed on drop (before the instance: it holds the Gpu).
pub struct Surface {
    /// Keeps the instance alive until the surface is destroyed.
    _gpu: Arc<Gpu>,
    pub loader: ash::khr::surface::Instance,
    pub raw: vk::SurfaceKHR,
}

impl Surface {
    pub fn new(gpu: &Arc<Gpu>, display: RawDisplayHandle, window: RawWindowHandle) -> Result<Surface> {
        // SAFETY: the handles come from a live winit window that outlives
        // the surface (the viewer drops the surface first).
        let raw = unsafe { ash_window::create_surface(&gpu.entry, &gpu.instance, display, window, None) }?;
        let loader = ash::khr::surface::Instance::new(&gpu.entry, &gpu.instance);
        let surface = Surface { _gpu: gpu.clone(), loader, raw };
        // SAFETY: a query of the live surface and physical device.
        let supported =
            unsafe { surface.loader.get_physical_device_surface_support(gpu.physical_device, gpu.queue_family, raw) }?;
        if !supported {
            return Err(Error::Device(format!("device {} cannot present to this window from its graphics queue", gpu.info.name)));
        }
        // Not named: the surface is an instance object, and naming it
        // through the device crashes lavapipe 22.3 (it frees a bad pointer).
        Ok(surface)
    }
}

impl Drop for Surface {
    fn drop(&mut self) {
        // SAFETY: the swapchain, which is created from the surface, is dropped first.
        unsafe { self.loader.destroy_surface(self.raw, None) };
    }
}

/// Present mode for `vsync` (FIFO), else the fastest offered: MAILBOX,
/// IMMEDIATE, or FIFO when nothing else is (FIFO is always supported).
fn pick_present_mode(modes: &[vk::PresentModeKHR], vsync: bool) -> vk::PresentModeKHR {
    if vsync {
        return vk::PresentModeKHR::FIFO;
    }
    [vk::PresentModeKHR::MAILBOX, vk::PresentModeKHR::IMMEDIATE]
        .into_iter()
        .find(|m| modes.contains(m))
        .unwrap_or(vk::PresentModeKHR::FIFO)
}

pub struct Swapchain {
    gpu: Arc<Gpu>,
    loader: ash::khr::swapchain::Device,
    pub raw: vk::SwapchainKHR,
    pub images: Vec<vk::Image>,
    pub format: vk::Format,
    pub extent: vk::Extent2D,
    pub present_mode: vk::PresentModeKHR,
    /// Signalled when image i's frame is rendered; waited on by its present.
    /// One per image: a present's wait has finished once its image is
    /// acquired again, so its semaphore is free then.
    pub rendered: Vec<super::Owned<vk::Semaphore>>,
}

/// What acquiring or presenting found.
#[derive(Debug, PartialEq, Eq)]
pub enum SwapStatus {
    Ok,
    /// Still usable, but no longer matches the surface: recreate soon.
    Suboptimal,
    /// Unusable: recreate before the next frame.
    OutOfDate,
}

impl Swapchain {
    /// A swapchain for `surface` at `wanted` (the window's size; the surface
    /// may dictate another), replacing `old` if given.
    pub fn new(
        gpu: &Arc<Gpu>,
        surface: &Surface,
        wanted: vk::Extent2D,
        vsync: bool,
        old: Option<&Swapchain>,
    ) -> Result<Swapchain> {
        let pd = gpu.physical_device;
        // SAFETY: queries of the live surface and physical device.
        let (caps, formats, modes) = unsafe {
            (
                surface.loader.get_physical_device_surface_capabilities(pd, surface.raw)?,
                surface.loader.get_physical_device_surface_formats(pd, surface.raw)?,
                surface.loader.get_physical_device_surface_present_modes(pd, surface.raw)?,
            )
        };
        if !caps.supported_usage_flags.contains(vk::ImageUsageFlags::TRANSFER_DST) {
            return Err(Error::Device("the window's swapchain images cannot be transfer destinations".into()));
        }
        // The frame is blitted in, so the format must take blits. sRGB ones
        // first (the blit decodes display.output's sRGB and re-encodes it);
        // with a UNORM one the viewer makes display.output UNORM and its
        // shader encodes sRGB (`Swapchain::srgb`), so the blit copies bytes.
        let blit_dst = |f: vk::Format| {
            // SAFETY: a query of the physical device.
            let props = unsafe { gpu.instance.get_physical_device_format_properties(pd, f) };
            props.optimal_tiling_features.contains(vk::FormatFeatureFlags::BLIT_DST)
        };
        let preferred =
            [vk::Format::B8G8R8A8_SRGB, vk::Format::R8G8B8A8_SRGB, vk::Format::B8G8R8A8_UNORM, vk::Format::R8G8B8A8_UNORM];
        let format =
            preferred.iter().find_map(|f| formats.iter().find(|s| s.format == *f && blit_dst(*f))).copied().ok_or_else(|| {
                let offered: Vec<_> = formats.iter().map(|f| format!("{:?}", f.format)).collect();
                Error::Device(format!(
                    "the window's surface offers no 8-bit RGBA/BGRA format that takes blits (it offers {})",
                    offered.join(", ")
                ))
            })?;
        // Opaque where offered, else whatever the surface supports (its lowest bit).
        let supported_alpha = caps.supported_composite_alpha.as_raw();
        let alpha = if caps.supported_composite_alpha.contains(vk::CompositeAlphaFlagsKHR::OPAQUE) {
            vk::CompositeAlphaFlagsKHR::OPAQUE
        } else {
            vk::CompositeAlphaFlagsKHR::from_raw(supported_alpha & supported_alpha.wrapping_neg())
        };
        let extent = if caps.current_extent.width != u32::MAX {
            caps.current_extent
        } else {
            vk::Extent2D {
                width: wanted.width.clamp(caps.min_image_extent.width, caps.max_image_extent.width),
                height: wanted.height.clamp(caps.min_image_extent.height, caps.max_image_extent.height),
            }
        };
        let mut count = caps.min_image_count + 1;
        if caps.max_image_count > 0 {
            count = count.min(caps.max_image_count);
        }
        let present_mode = pick_present_mode(&modes, vsync);
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(surface.raw)
            .min_image_count(count)
            .image_format(format.format)
            .image_color_space(format.color_space)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(vk::ImageUsageFlags::TRANSFER_DST)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(alpha)
            .present_mode(present_mode)
            .clipped(true)
            .old_swapchain(old.map_or(vk::SwapchainKHR::null(), |o| o.raw));
        let loader = ash::khr::swapchain::Device::new(&gpu.instance, &gpu.device);
        // SAFETY: `info` names the live surface and, if any, the swapchain it replaces.
        let raw = unsafe { loader.create_swapchain(&info, None) }?;
        gpu.set_name(raw, "window.swapchain");
        // SAFETY: `raw` was just created.
        let images = unsafe { loader.get_swapchain_images(raw) }?;
        let mut rendered = Vec::new();
        for (i, &image) in images.iter().enumerate() {
            gpu.set_name(image, &format!("window.swapchain.image[{i}]"));
            rendered.push(semaphore(gpu, &format!("window.rendered[{i}]"))?);
        }
        Ok(Swapchain { gpu: gpu.clone(), loader, raw, images, format: format.format, extent, present_mode, rendered })
    }

    /// Whether the images encode sRGB themselves (else the display shader does).
    pub fn srgb(&self) -> bool {
        matches!(self.format, vk::Format::B8G8R8A8_SRGB | vk::Format::R8G8B8A8_SRGB)
    }

    /// Acquires the next image, signalling `acquired` when it is free.
    pub fn acquire(&self, acquired: vk::Semaphore) -> Result<(u32, SwapStatus)> {
        // SAFETY: `acquired` is unsignalled with no wait pending (the viewer
        // retires the slot's previous frame before reusing it).
        match unsafe { self.loader.acquire_next_image(self.raw, u64::MAX, acquired, vk::Fence::null()) } {
            Ok((i, false)) => Ok((i, SwapStatus::Ok)),
            Ok((i, true)) => Ok((i, SwapStatus::Suboptimal)),
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok((0, SwapStatus::OutOfDate)),
            Err(e) => Err(e.into()),
        }
    }

    /// Presents image `index` once its frame has signalled `rendered[index]`.
    pub fn present(&self, index: u32) -> Result<SwapStatus> {
        let (swapchains, indices, waits) = ([self.raw], [index], [self.rendered[index as usize].raw]);
        let info = vk::PresentInfoKHR::default().wait_semaphores(&waits).swapchains(&swapchains).image_indices(&indices);
        // SAFETY: image `index` was acquired and its frame submitted to signal `waits`.
        match unsafe { self.loader.queue_present(self.gpu.queue, &info) } {
            Ok(false) => Ok(SwapStatus::Ok),
            Ok(true) => Ok(SwapStatus::Suboptimal),
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(SwapStatus::OutOfDate),
            Err(e) => Err(e.into()),
        }
    }
}

impl Drop for Swapchain {
    fn drop(&mut self) {
        // SAFETY: the viewer waits for the device to be idle before it drops
        // or replaces a swapchain (on every exit too: `Viewer`'s Drop), so no
        // frame or present uses it; its semaphores go on the deferred list.
        unsafe { self.loader.destroy_swapchain(self.raw, None) };
    }
}

/// A binary semaphore, destroyed (deferred past the frames using it) on drop.
pub fn semaphore(gpu: &Arc<Gpu>, name: &str) -> Result<super::Owned<vk::Semaphore>> {
    // SAFETY: creates an object on the live device.
    let raw = unsafe { gpu.device.create_semaphore(&vk::SemaphoreCreateInfo::default(), None) }?;
    Ok(super::Owned::new(gpu, raw, name, super::owned::destroy_semaphore))
}
