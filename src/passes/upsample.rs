//! `upsample`: the indirect buffer to output resolution with normal- and
//! depth-aware bilinear interpolation (shaders/upsample_interpolate.comp,
//! label `upsample.interpolate`); the pixels with no valid neighbour are
//! listed, and one invocation each recomputes them at full resolution with
//! the frame's estimator (`upsample.recompute`, an indirect dispatch the
//! interpolation sizes). The list and its count are per frame in flight,
//! in device memory (the atomics stay on the GPU); the count is copied
//! after the stage to a host-visible buffer read after the frame's fence.
//! The RSM gather and the exhaustive sum recompute with
//! shaders/upsample.comp (binding 5: the gather's offsets), SII with
//! shaders/upsample_sii.comp (binding 5: the VPL positions; 9: their
//! weights).
use super::compute::ComputePass;
use super::gather::GatherSamples;
use super::rsm::RsmImages;
use super::visibility::Visibility;
use super::Samplers;
use crate::frame::{begin_label, end_label};
use crate::gpu_types::UpsamplePush;
use crate::vk::{memory_barrier, Buffer, Gpu, Image, Resource, SetLayout};
use crate::Result;
use ash::vk;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// What the recomputation of an estimator reads besides the G-buffer and RSM.
pub enum UpsampleInputs<'a> {
    /// The gather's disc offsets and their lights (the RSM gather).
    Rsm { samples: &'a GatherSamples },
    /// The exhaustive sum: the same shader (the offsets bound, unused),
    /// recomputing in bands of RSM rows.
    Exhaustive { samples: &'a GatherSamples, dispatch_evaluations: u64 },
    /// SII's VPL positions and weights.
    Sii { positions: &'a Image, weights: &'a Buffer },
}

pub struct UpsamplePass {
    interpolate: ComputePass,
    recompute: ComputePass,
    /// Per frame slot: the recomputed pixels' count, their dispatch
    /// (VkDispatchIndirectCommand), then the pixels (`list_words`).
    lists: Buffer,
    readback: Buffer,
    width: u32,
    height: u32,
    /// (layer, first row, end row) per recomputation dispatch: one band
    /// (the estimator's whole sum), except for the exhaustive sum.
    bands: Vec<(u32, u32, u32)>,
    pixels: u64,
}

/// Words of one frame slot's list: the count, the indirect dispatch
/// (groups, 1, 1), and room for every pixel.
fn list_words(pixels: u64) -> u64 {
    4 + pixels
}

impl UpsamplePass {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        gpu: &Arc<Gpu>,
        frame_layout: &SetLayout,
        samplers: &Samplers,
        lowres: &Image,
        output: &Image,
        gbuffer: [&Image; 2],
        rsm: &RsmImages,
        estimator: UpsampleInputs,
        slots: usize,
        visibility: Option<&Visibility>,
    ) -> Result<Self> {
        let pixels = output.desc.width as u64 * output.desc.height as u64;
        let range = gpu.limits.max_storage_buffer_range as u64;
        let list_bytes = 4 * list_words(pixels) * slots as u64;
        if list_bytes > range {
            return Err(crate::Error::Unsupported(format!(
                "--size {}x{}: the upsample's list of pixels to recompute needs {} MiB, more than this device's largest storage buffer ({} MiB)",
                output.desc.width,
                output.desc.height,
                list_bytes >> 20,
                range >> 20
            )));
        }
        let lists = Buffer::new(
            gpu,
            "upsample.recompute",
            4 * list_words(pixels) * slots as u64,
            vk::BufferUsageFlags::STORAGE_BUFFER
                | vk::BufferUsageFlags::INDIRECT_BUFFER
                | vk::BufferUsageFlags::TRANSFER_DST
                | vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::GpuOnly,
        )?;
        let readback = Buffer::new(
            gpu,
            "upsample.recomputed.readback",
            4 * slots as u64,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        let mut resources: Vec<(u32, Resource)> = super::rsm::vpl_resources(samplers, gbuffer, rsm);
        let mut bands = vec![(0, 0, 0)];
        let shader = match estimator {
            UpsampleInputs::Rsm { samples } => {
                resources.extend(samples.resources(samplers));
                "upsample.comp"
            }
            UpsampleInputs::Exhaustive { samples, dispatch_evaluations } => {
                resources.extend(samples.resources(samplers));
                // Every pixel might recompute the whole sum: the exhaustive
                // pass's bands, so that no dispatch trips a GPU watchdog.
                let evaluations = super::exhaustive::evaluations_per_dispatch(dispatch_evaluations, visibility);
                let per_invocation = super::exhaustive::texels_per_invocation(&gpu.info, visibility);
                bands = super::exhaustive::row_bands(pixels, rsm, evaluations, per_invocation);
                "upsample.comp"
            }
            UpsampleInputs::Sii { positions, weights } => {
                resources.push((5, Resource::Sampled(positions.view, samplers.nearest.raw)));
                resources.push((9, Resource::Storage(weights.handle)));
                "upsample_sii.comp"
            }
        };
        resources.push((7, Resource::StorageImage(output.view)));
        resources.push((8, Resource::Storage(lists.handle)));
        let push = std::mem::size_of::<UpsamplePush>() as u32;
        let recompute =
            ComputePass::with_visibility(gpu, "upsample.recompute", shader, frame_layout, &resources, push, visibility)?;
        let s = samplers.nearest.raw;
        let interpolate = ComputePass::new(
            gpu,
            "upsample.interpolate",
            "upsample_interpolate.comp",
            frame_layout,
            &[
                (0, Resource::Sampled(gbuffer[0].view, s)),
                (1, Resource::Sampled(gbuffer[1].view, s)),
                (6, Resource::Sampled(lowres.view, s)),
                (7, Resource::StorageImage(output.view)),
                (8, Resource::Storage(lists.handle)),
            ],
            push,
        )?;
        let (width, height) = (output.desc.width, output.desc.height);
        Ok(UpsamplePass { interpolate, recompute, lists, readback, width, height, bands, pixels })
    }

    /// Records the pass for frame slot `slot`: resets its list, interpolates
    /// (listing the pixels it cannot), and recomputes the listed pixels.
    pub fn record(&self, gpu: &Gpu, cb: vk::CommandBuffer, frame_set: vk::DescriptorSet, slot: usize) {
        use vk::{AccessFlags as A, PipelineStageFlags as S};
        let list = self.list_offset(slot);
        // The count was last read by the copy of two frames ago, the
        // dispatch by that frame's recomputation.
        let last_use = (S::TRANSFER | S::DRAW_INDIRECT, A::TRANSFER_READ | A::INDIRECT_COMMAND_READ);
        memory_barrier(&gpu.device, cb, last_use, (S::TRANSFER, A::TRANSFER_WRITE));
        let header: [u32; 4] = [0, 0, 1, 1];
        // SAFETY: `cb` is recording outside a render pass; the slot's list starts with these 16 bytes.
        unsafe { gpu.device.cmd_update_buffer(cb, self.lists.handle, list, bytemuck::bytes_of(&header)) };
        memory_barrier(&gpu.device, cb, (S::TRANSFER, A::TRANSFER_WRITE), (S::COMPUTE_SHADER, A::SHADER_READ | A::SHADER_WRITE));
        begin_label(gpu, cb, "upsample.interpolate");
        self.interpolate.bind(gpu, cb, frame_set);
        let push = UpsamplePush { slot: slot as u32, ..Default::default() };
        self.interpolate.pipeline.push(gpu, cb, &push);
        self.interpolate.dispatch_2d(gpu, cb, self.width, self.height);
        end_label(gpu, cb);
        begin_label(gpu, cb, "upsample.recompute");
        let written = (S::COMPUTE_SHADER, A::SHADER_WRITE);
        let reads = (S::COMPUTE_SHADER | S::DRAW_INDIRECT, A::SHADER_READ | A::SHADER_WRITE | A::INDIRECT_COMMAND_READ);
        self.recompute.bind(gpu, cb, frame_set);
        for (band, &(layer, row_begin, row_end)) in self.bands.iter().enumerate() {
            // The list, its dispatch and (a later band) what the band before wrote.
            memory_barrier(&gpu.device, cb, written, reads);
            let push = UpsamplePush { slot: slot as u32, layer, row_begin, row_end, band: band as u32, _pad: [0; 3] };
            self.recompute.pipeline.push(gpu, cb, &push);
            // SAFETY: the slot's list holds a VkDispatchIndirectCommand at word 1.
            unsafe { gpu.device.cmd_dispatch_indirect(cb, self.lists.handle, list + 4) };
        }
        end_label(gpu, cb);
    }

    /// Byte offset of frame slot `slot`'s list.
    fn list_offset(&self, slot: usize) -> u64 {
        4 * list_words(self.pixels) * slot as u64
    }

    /// Recomputation dispatches per frame (bands of the exhaustive sum).
    pub fn dispatches(&self) -> usize {
        self.bands.len()
    }

    /// Copies slot `slot`'s counter to the host-visible buffer; recorded
    /// after the stage, outside its timing.
    pub fn record_readback(&self, gpu: &Gpu, cb: vk::CommandBuffer, slot: usize) {
        use vk::{AccessFlags as A, PipelineStageFlags as S};
        memory_barrier(&gpu.device, cb, (S::COMPUTE_SHADER, A::SHADER_WRITE), (S::TRANSFER, A::TRANSFER_READ));
        let list = self.list_offset(slot);
        let region = vk::BufferCopy { src_offset: list, dst_offset: 4 * slot as u64, size: 4 };
        // SAFETY: `cb` is recording outside a render pass; both ranges lie in their buffers.
        unsafe { gpu.device.cmd_copy_buffer(cb, self.lists.handle, self.readback.handle, &[region]) };
        memory_barrier(&gpu.device, cb, (S::TRANSFER, A::TRANSFER_WRITE), (S::HOST, A::HOST_READ));
    }

    /// Pixels recomputed in the frame last recorded in `slot`; read only
    /// after that frame's fence.
    pub fn recomputed(&self, slot: usize) -> u32 {
        let b = &self.readback.read_bytes()[4 * slot..4 * slot + 4];
        u32::from_le_bytes([b[0], b[1], b[2], b[3]])
    }
}
