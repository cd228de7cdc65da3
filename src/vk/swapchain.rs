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
    pub rendered: Vec<vk::Semaphore>,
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
        // sRGB-encoding formats first: the rendered image is sRGB and the
        // copy (a blit) converts between any two of these exactly enough.
        let preferred =
            [vk::Format::B8G8R8A8_SRGB, vk::Format::R8G8B8A8_SRGB, vk::Format::B8G8R8A8_UNORM, vk::Format::R8G8B8A8_UNORM];
        let format = preferred
            .iter()
            .find_map(|f| formats.iter().find(|s| s.format == *f))
            .or(formats.first())
            .copied()
            .ok_or_else(|| Error::Device("the window's surface offers no formats".into()))?;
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
            .composite_alpha(vk::CompositeAlphaFlagsKHR::OPAQUE)
            .present_mode(present_mode)
            .clipped(true)
            .old_swapchain(old.map_or(vk::SwapchainKHR::null(), |o| o.raw));
        let loader = ash::khr::swapchain::Device::new(&gpu.instance, &gpu.device);
        let raw = unsafe { loader.create_swapchain(&info, None) }?;
        gpu.set_name(raw, "window.swapchain");
        let images = unsafe { loader.get_swapchain_images(raw) }?;
        let mut rendered = Vec::new();
        for (i, &image) in images.iter().enumerate() {
            gpu.set_name(image, &format!("window.swapchain.image[{i}]"));
            let s = unsafe { gpu.device.create_semaphore(&vk::SemaphoreCreateInfo::default(), None) }?;
            gpu.set_name(s, &format!("window.rendered[{i}]"));
            rendered.push(s);
        }
        Ok(Swapchain { gpu: gpu.clone(), loader, raw, images, format: format.format, extent, present_mode, rendered })
    }

    /// Acquires the next image, signalling `acquired` when it is free.
    pub fn acquire(&self, acquired: vk::Semaphore) -> Result<(u32, SwapStatus)> {
        match unsafe { self.loader.acquire_next_image(self.raw, u64::MAX, acquired, vk::Fence::null()) } {
            Ok((i, false)) => Ok((i, SwapStatus::Ok)),
            Ok((i, true)) => Ok((i, SwapStatus::Suboptimal)),
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok((0, SwapStatus::OutOfDate)),
            Err(e) => Err(e.into()),
        }
    }

    /// Presents image `index` once its frame has signalled `rendered[index]`.
    pub fn present(&self, index: u32) -> Result<SwapStatus> {
        let (swapchains, indices, waits) = ([self.raw], [index], [self.rendered[index as usize]]);
        let info = vk::PresentInfoKHR::default().wait_semaphores(&waits).swapchains(&swapchains).image_indices(&indices);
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
        // or replaces a swapchain, so no frame or present uses these.
        unsafe {
            for &s in &self.rendered {
                self.gpu.device.destroy_semaphore(s, None);
            }
            self.loader.destroy_swapchain(self.raw, None);
        }
    }
}

/// A binary semaphore, destroyed (deferred past the frames using it) on drop.
pub fn semaphore(gpu: &Arc<Gpu>, name: &str) -> Result<super::Owned<vk::Semaphore>> {
    let raw = unsafe { gpu.device.create_semaphore(&vk::SemaphoreCreateInfo::default(), None) }?;
    Ok(super::Owned::new(gpu, raw, name, super::owned::destroy_semaphore))
}
