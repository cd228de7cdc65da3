//! How a pass uses an image, and the layout/stage/access each use implies.
//! Passes declare their accesses; `Image::transition` derives the barriers.
use ash::vk;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ImageState {
    pub layout: vk::ImageLayout,
    pub stage: vk::PipelineStageFlags,
    pub access: vk::AccessFlags,
}

impl ImageState {
    pub const UNDEFINED: ImageState = ImageState {
        layout: vk::ImageLayout::UNDEFINED,
        stage: vk::PipelineStageFlags::TOP_OF_PIPE,
        access: vk::AccessFlags::empty(),
    };

    pub fn is_read(&self) -> bool {
        let writes = vk::AccessFlags::SHADER_WRITE
            | vk::AccessFlags::COLOR_ATTACHMENT_WRITE
            | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE
            | vk::AccessFlags::TRANSFER_WRITE;
        self.layout != vk::ImageLayout::UNDEFINED && !self.access.intersects(writes)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Access {
    /// Written as a colour attachment.
    ColorAttachment,
    /// Written (and tested) as a depth attachment.
    DepthAttachment,
    /// Sampled by a fragment shader.
    SampledFragment,
    /// Sampled by a compute shader.
    SampledCompute,
    /// Sampled by vertex and fragment shaders.
    SampledGraphics,
    /// Read and written as a storage image by a compute shader.
    StorageCompute,
    TransferSrc,
    TransferDst,
}

impl Access {
    pub fn state(self) -> ImageState {
        use vk::{AccessFlags as A, ImageLayout as L, PipelineStageFlags as S};
        let (layout, stage, access) = match self {
            Access::ColorAttachment => {
                (L::COLOR_ATTACHMENT_OPTIMAL, S::COLOR_ATTACHMENT_OUTPUT, A::COLOR_ATTACHMENT_WRITE | A::COLOR_ATTACHMENT_READ)
            }
            Access::DepthAttachment => (
                L::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
                S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS,
                A::DEPTH_STENCIL_ATTACHMENT_WRITE | A::DEPTH_STENCIL_ATTACHMENT_READ,
            ),
            Access::SampledFragment => (L::SHADER_READ_ONLY_OPTIMAL, S::FRAGMENT_SHADER, A::SHADER_READ),
            Access::SampledCompute => (L::SHADER_READ_ONLY_OPTIMAL, S::COMPUTE_SHADER, A::SHADER_READ),
            Access::SampledGraphics => (L::SHADER_READ_ONLY_OPTIMAL, S::VERTEX_SHADER | S::FRAGMENT_SHADER, A::SHADER_READ),
            Access::StorageCompute => (L::GENERAL, S::COMPUTE_SHADER, A::SHADER_READ | A::SHADER_WRITE),
            Access::TransferSrc => (L::TRANSFER_SRC_OPTIMAL, S::TRANSFER, A::TRANSFER_READ),
            Access::TransferDst => (L::TRANSFER_DST_OPTIMAL, S::TRANSFER, A::TRANSFER_WRITE),
        };
        ImageState { layout, stage, access }
    }
}

/// A global memory barrier from (stages, accesses) to (stages, accesses),
/// for buffers (images use `Image::transition`).
pub fn memory_barrier(
    device: &ash::Device,
    cb: vk::CommandBuffer,
    src: (vk::PipelineStageFlags, vk::AccessFlags),
    dst: (vk::PipelineStageFlags, vk::AccessFlags),
) {
    let b = vk::MemoryBarrier::default().src_access_mask(src.1).dst_access_mask(dst.1);
    // SAFETY: `cb` is recording, outside a render pass.
    unsafe { device.cmd_pipeline_barrier(cb, src.0, dst.0, vk::DependencyFlags::empty(), &[b], &[], &[]) };
}
