//! Buffers and images: RAII owners of a handle and its named gpu-allocator
//! allocation. Drop queues both on the GPU's deferred-deletion list.
use super::sync::{Access, ImageState};
use super::Gpu;
use crate::Result;
use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;
use std::cell::Cell;
use std::sync::Arc;

/// A named allocation (the name shows in leak reports).
fn allocate(
    gpu: &Gpu,
    name: &str,
    requirements: vk::MemoryRequirements,
    location: MemoryLocation,
    linear: bool,
) -> Result<Allocation> {
    let desc =
        AllocationCreateDesc { name, requirements, location, linear, allocation_scheme: AllocationScheme::GpuAllocatorManaged };
    gpu.allocator().allocate(&desc).map_err(|e| match e {
        // A CPU device's memory is this process's: say what it may use.
        gpu_allocator::AllocationError::OutOfMemory if gpu.info.is_cpu() => crate::Error::Memory(format!(
            "GPU memory allocation failed: Out of memory ({name}, {}); this CPU device's memory is this process's, and {}",
            crate::memory::size(requirements.size),
            crate::memory::Limits::read().may_use()
        )),
        e => e.into(),
    })
}

pub struct Buffer {
    gpu: Arc<Gpu>,
    pub handle: vk::Buffer,
    allocation: Option<Allocation>,
    pub size: u64,
    pub name: String,
}

impl Buffer {
    pub fn new(gpu: &Arc<Gpu>, name: &str, size: u64, usage: vk::BufferUsageFlags, location: MemoryLocation) -> Result<Buffer> {
        let info = vk::BufferCreateInfo::default().size(size.max(4)).usage(usage).sharing_mode(vk::SharingMode::EXCLUSIVE);
        let handle = unsafe { gpu.device.create_buffer(&info, None) }?;
        let requirements = unsafe { gpu.device.get_buffer_memory_requirements(handle) };
        let allocation = allocate(gpu, name, requirements, location, true).inspect_err(|_| unsafe {
            gpu.device.destroy_buffer(handle, None);
        })?;
        unsafe { gpu.device.bind_buffer_memory(handle, allocation.memory(), allocation.offset()) }?;
        gpu.set_name(handle, name);
        Ok(Buffer { gpu: gpu.clone(), handle, allocation: Some(allocation), size, name: name.into() })
    }

    /// A host-visible buffer filled with `data`.
    pub fn with_data<T: bytemuck::Pod>(gpu: &Arc<Gpu>, name: &str, usage: vk::BufferUsageFlags, data: &[T]) -> Result<Buffer> {
        let bytes = std::mem::size_of_val(data) as u64;
        let buffer = Buffer::new(gpu, name, bytes, usage, MemoryLocation::CpuToGpu)?;
        buffer.write(0, data);
        Ok(buffer)
    }

    /// Copies `data` into a host-visible buffer at byte `offset`.
    pub fn write<T: bytemuck::Pod>(&self, offset: u64, data: &[T]) {
        let bytes: &[u8] = bytemuck::cast_slice(data);
        let alloc = self.allocation.as_ref().expect("live buffer");
        let ptr = alloc.mapped_ptr().expect("write to a host-visible buffer").as_ptr() as *mut u8;
        assert!(offset + bytes.len() as u64 <= self.size, "write past the end of {}", self.name);
        // SAFETY: the mapping covers `size` bytes and the range was checked.
        unsafe { std::ptr::copy_nonoverlapping(bytes.as_ptr(), ptr.add(offset as usize), bytes.len()) };
    }

    /// The contents of a host-visible buffer.
    pub fn read_bytes(&self) -> &[u8] {
        let alloc = self.allocation.as_ref().expect("live buffer");
        &alloc.mapped_slice().expect("read of a host-visible buffer")[..self.size as usize]
    }
}

impl Buffer {
    /// Frees the buffer now rather than after the current frame, for a
    /// buffer no submitted work uses any more (an upload's staging or a
    /// readback after `one_shot`, which waits): a large scene's staging
    /// buffers otherwise pile up until the first frame retires.
    pub fn free_now(mut self) {
        let allocation = self.allocation.take();
        // SAFETY: the caller's promise above; the handle is not used again.
        unsafe { self.gpu.device.destroy_buffer(self.handle, None) };
        if let Some(a) = allocation {
            let _ = self.gpu.allocator().free(a);
        }
        self.handle = vk::Buffer::null();
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        if self.handle == vk::Buffer::null() {
            return; // freed by free_now
        }
        let (handle, allocation) = (self.handle, self.allocation.take());
        self.gpu.defer(move |device, allocator| unsafe {
            device.destroy_buffer(handle, None);
            if let Some(a) = allocation {
                let _ = allocator.free(a);
            }
        });
    }
}

#[derive(Clone, Debug)]
pub struct ImageDesc {
    pub format: vk::Format,
    pub width: u32,
    pub height: u32,
    pub layers: u32,
    pub mip_levels: u32,
    pub usage: vk::ImageUsageFlags,
    /// View the whole image as a 2D array even with one layer (shaders
    /// that sample `sampler2DArray*`).
    pub array: bool,
    /// A 1D image (`height` 1; shaders sample `sampler1D`).
    pub one_d: bool,
}

impl ImageDesc {
    pub fn new_2d(format: vk::Format, width: u32, height: u32, usage: vk::ImageUsageFlags) -> Self {
        ImageDesc { format, width, height, layers: 1, mip_levels: 1, usage, array: false, one_d: false }
    }

    pub fn new_1d(format: vk::Format, width: u32, usage: vk::ImageUsageFlags) -> Self {
        ImageDesc { one_d: true, ..Self::new_2d(format, width, 1, usage) }
    }
}

pub fn is_depth_format(format: vk::Format) -> bool {
    matches!(
        format,
        vk::Format::D16_UNORM | vk::Format::D32_SFLOAT | vk::Format::D24_UNORM_S8_UINT | vk::Format::D32_SFLOAT_S8_UINT
    )
}

/// A 2D image (optionally layered and mipmapped) with one view over all of
/// it and one view per layer (for rendering into a layer). Its current layout
/// and last access live in `state`, so barriers are derived, not hand-written.
pub struct Image {
    gpu: Arc<Gpu>,
    pub handle: vk::Image,
    pub view: vk::ImageView,
    pub layer_views: Vec<vk::ImageView>,
    allocation: Option<Allocation>,
    pub desc: ImageDesc,
    pub aspect: vk::ImageAspectFlags,
    pub name: String,
    state: Cell<ImageState>,
}

/// Refuses an image beyond what the device allows for its format, type,
/// tiling and usage (vkCreateImage of one is invalid usage: a
/// 16384x16384 RGBA32F image exceeds lavapipe's 4 GiB maxResourceSize).
fn check_format_limits(gpu: &Gpu, name: &str, desc: &ImageDesc, image_type: vk::ImageType) -> Result<()> {
    // SAFETY: a query on the device's own physical device; no handles are created.
    let props = unsafe {
        gpu.instance.get_physical_device_image_format_properties(
            gpu.physical_device,
            desc.format,
            image_type,
            vk::ImageTiling::OPTIMAL,
            desc.usage,
            vk::ImageCreateFlags::empty(),
        )
    }?;
    let texel = crate::formats::texel_bytes_of(desc.format).unwrap_or(1);
    let bytes = desc.width as u64 * desc.height as u64 * desc.layers as u64 * texel;
    let extent = props.max_extent;
    if desc.width > extent.width || desc.height > extent.height || desc.layers > props.max_array_layers {
        return Err(crate::Error::Device(format!(
            "image {name} would be {}x{} with {} layers, beyond the device's {}x{} with {} layers for {:?}",
            desc.width, desc.height, desc.layers, extent.width, extent.height, props.max_array_layers, desc.format
        )));
    }
    if bytes > props.max_resource_size {
        return Err(crate::Error::Device(format!(
            "image {name} ({}x{}, {:?}) would take {bytes} bytes ({}), more than the {} bytes the device allows for one image of its format",
            desc.width,
            desc.height,
            desc.format,
            crate::memory::size(bytes),
            props.max_resource_size
        )));
    }
    Ok(())
}

impl Image {
    pub fn new(gpu: &Arc<Gpu>, name: &str, desc: ImageDesc) -> Result<Image> {
        let info = vk::ImageCreateInfo::default()
            .image_type(if desc.one_d { vk::ImageType::TYPE_1D } else { vk::ImageType::TYPE_2D })
            .format(desc.format)
            .extent(vk::Extent3D { width: desc.width, height: desc.height, depth: 1 })
            .mip_levels(desc.mip_levels)
            .array_layers(desc.layers)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        check_format_limits(gpu, name, &desc, info.image_type)?;
        let handle = unsafe { gpu.device.create_image(&info, None) }?;
        let requirements = unsafe { gpu.device.get_image_memory_requirements(handle) };
        let allocation = allocate(gpu, name, requirements, MemoryLocation::GpuOnly, false).inspect_err(|_| unsafe {
            gpu.device.destroy_image(handle, None);
        })?;
        unsafe { gpu.device.bind_image_memory(handle, allocation.memory(), allocation.offset()) }?;
        gpu.set_name(handle, name);
        let aspect = if is_depth_format(desc.format) { vk::ImageAspectFlags::DEPTH } else { vk::ImageAspectFlags::COLOR };
        // Owned from here on: if a view fails, Drop frees what exists.
        let mut image = Image {
            gpu: gpu.clone(),
            handle,
            view: vk::ImageView::null(),
            layer_views: Vec::new(),
            allocation: Some(allocation),
            desc,
            aspect,
            name: name.into(),
            state: Cell::new(ImageState::UNDEFINED),
        };
        image.view = image.make_view(0, image.desc.layers, &format!("{name}.view"))?;
        if image.desc.layers > 1 {
            for l in 0..image.desc.layers {
                let view = image.make_view(l, 1, &format!("{name}.layer{l}"))?;
                image.layer_views.push(view);
            }
        }
        Ok(image)
    }

    /// A table the fragment stage samples: an image of `desc` (SAMPLED and
    /// TRANSFER_DST added to its usage) filled with `texels`, tightly packed
    /// texels of its format, through `{name}.staging` in `{name}.upload`.
    pub fn sampled_from<T: bytemuck::Pod>(gpu: &Arc<Gpu>, name: &str, mut desc: ImageDesc, texels: &[T]) -> Result<Image> {
        desc.usage |= vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST;
        let image = Image::new(gpu, name, desc)?;
        let staging = Buffer::with_data(gpu, &format!("{name}.staging"), vk::BufferUsageFlags::TRANSFER_SRC, texels)?;
        super::one_shot(gpu, &format!("{name}.upload"), |cb| {
            image.transition(cb, Access::TransferDst);
            image.copy_from(cb, &staging);
            image.transition(cb, Access::SampledFragment);
        })?;
        Ok(image)
    }

    fn make_view(&self, base_layer: u32, layers: u32, label: &str) -> Result<vk::ImageView> {
        let desc = &self.desc;
        let view_type = if desc.one_d {
            vk::ImageViewType::TYPE_1D
        } else if layers > 1 || (desc.array && layers == desc.layers) {
            vk::ImageViewType::TYPE_2D_ARRAY
        } else {
            vk::ImageViewType::TYPE_2D
        };
        let info =
            vk::ImageViewCreateInfo::default().image(self.handle).view_type(view_type).format(desc.format).subresource_range(
                vk::ImageSubresourceRange {
                    aspect_mask: self.aspect,
                    base_mip_level: 0,
                    level_count: desc.mip_levels,
                    base_array_layer: base_layer,
                    layer_count: layers,
                },
            );
        let view = unsafe { self.gpu.device.create_image_view(&info, None) }?;
        self.gpu.set_name(view, label);
        Ok(view)
    }

    pub fn extent(&self) -> vk::Extent2D {
        vk::Extent2D { width: self.desc.width, height: self.desc.height }
    }

    pub fn full_range(&self) -> vk::ImageSubresourceRange {
        vk::ImageSubresourceRange {
            aspect_mask: self.aspect,
            base_mip_level: 0,
            level_count: self.desc.mip_levels,
            base_array_layer: 0,
            layer_count: self.desc.layers,
        }
    }

    /// Records the barrier that makes the image ready for `access`, from
    /// whatever it was last used for. A read after a read in the same layout
    /// records none when the new reader's stage already waited, and otherwise
    /// only chains the new stage after the earlier readers (the barrier after
    /// the last write made it visible to those stages only; nothing to flush).
    pub fn transition(&self, cb: vk::CommandBuffer, access: Access) {
        let from = self.state.get();
        let to = access.state();
        let read_after_read = from.layout == to.layout && from.is_read() && to.is_read();
        let src_access = if read_after_read {
            // Merge the stages so that a later write waits for every reader.
            self.state.set(ImageState { stage: from.stage | to.stage, access: from.access | to.access, ..to });
            if from.stage.contains(to.stage) {
                return;
            }
            vk::AccessFlags::empty()
        } else {
            self.state.set(to);
            from.access
        };
        let barrier = vk::ImageMemoryBarrier::default()
            .src_access_mask(src_access)
            .dst_access_mask(to.access)
            .old_layout(from.layout)
            .new_layout(to.layout)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .image(self.handle)
            .subresource_range(self.full_range());
        // SAFETY: `cb` is recording, outside a render pass.
        unsafe {
            self.gpu.device.cmd_pipeline_barrier(cb, from.stage, to.stage, vk::DependencyFlags::empty(), &[], &[], &[barrier])
        };
    }

    /// Records a copy of tightly packed texels from `buffer` into mip 0,
    /// layer 0 of the whole image, which must be in `TransferDst` already.
    pub fn copy_from(&self, cb: vk::CommandBuffer, buffer: &Buffer) {
        let copy = vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers {
                aspect_mask: self.aspect,
                mip_level: 0,
                base_array_layer: 0,
                layer_count: 1,
            })
            .image_extent(vk::Extent3D { width: self.desc.width, height: self.desc.height, depth: 1 });
        // SAFETY: `cb` is recording outside a render pass; the caller put
        // the image in TRANSFER_DST_OPTIMAL.
        unsafe {
            self.gpu.device.cmd_copy_buffer_to_image(
                cb,
                buffer.handle,
                self.handle,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[copy],
            )
        };
    }

    /// Declares the state the image was left in by commands recorded outside
    /// `transition` (the mip chain blits of a texture upload).
    pub fn assume_state(&self, access: Access) {
        self.state.set(access.state());
    }
}

impl Drop for Image {
    fn drop(&mut self) {
        let (handle, view, layer_views, allocation) =
            (self.handle, self.view, std::mem::take(&mut self.layer_views), self.allocation.take());
        self.gpu.defer(move |device, allocator| unsafe {
            for v in layer_views {
                device.destroy_image_view(v, None);
            }
            if view != vk::ImageView::null() {
                device.destroy_image_view(view, None);
            }
            device.destroy_image(handle, None);
            if let Some(a) = allocation {
                let _ = allocator.free(a);
            }
        });
    }
}
