//! `upsample`: the indirect buffer to output resolution with normal- and
//! depth-aware bilinear interpolation; pixels with no valid neighbour are
//! recomputed at full resolution with the frame's estimator and counted
//! (shaders/upsample.comp). One counter per frame in flight, in device
//! memory (the shader's atomics stay on the GPU), copied after the stage to
//! a host-visible buffer read after the frame's fence. The RSM gather and
//! the exhaustive sum recompute with shaders/upsample.comp (binding 5: the
//! gather's offsets), SII with shaders/upsample_sii.comp (binding 5: the VPL
//! positions; 9: their weights).
use super::compute::ComputePass;
use super::rsm::RsmImages;
use super::Samplers;
use crate::gpu_types::UpsamplePush;
use crate::vk::{memory_barrier, Buffer, Gpu, Image, Resource, SetLayout};
use crate::Result;
use ash::vk;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// What the recomputation of an estimator reads besides the G-buffer and RSM.
pub enum UpsampleInputs<'a> {
    /// The gather's disc offsets (the RSM gather).
    Rsm { offsets: &'a Image },
    /// The exhaustive sum: the same shader (the offsets bound, unused),
    /// recomputing in bands of RSM rows.
    Exhaustive { offsets: &'a Image, dispatch_evaluations: u64 },
    /// SII's VPL positions and weights.
    Sii { positions: &'a Image, weights: &'a Buffer },
}

pub struct UpsamplePass {
    pass: ComputePass,
    counters: Buffer,
    readback: Buffer,
    width: u32,
    height: u32,
    /// (layer, first row, end row) per dispatch: one band covering nothing
    /// but the first dispatch's interpolation, except for the exhaustive sum.
    bands: Vec<(u32, u32, u32)>,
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
    ) -> Result<Self> {
        let counters = Buffer::new(
            gpu,
            "upsample.recomputed",
            4 * slots as u64,
            vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_DST | vk::BufferUsageFlags::TRANSFER_SRC,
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
        let pixels = output.desc.width as u64 * output.desc.height as u64;
        let mut bands = vec![(0, 0, 0)];
        let shader = match estimator {
            UpsampleInputs::Rsm { offsets } => {
                resources.push((5, Resource::Sampled(offsets.view, samplers.nearest.raw)));
                "upsample.comp"
            }
            UpsampleInputs::Exhaustive { offsets, dispatch_evaluations } => {
                resources.push((5, Resource::Sampled(offsets.view, samplers.nearest.raw)));
                // Every pixel might recompute the whole sum: the exhaustive
                // pass's bands, so that no dispatch trips a GPU watchdog.
                bands = super::exhaustive::row_bands(pixels, rsm, dispatch_evaluations);
                "upsample.comp"
            }
            UpsampleInputs::Sii { positions, weights } => {
                resources.push((5, Resource::Sampled(positions.view, samplers.nearest.raw)));
                resources.push((9, Resource::Storage(weights.handle)));
                "upsample_sii.comp"
            }
        };
        resources.push((6, Resource::Sampled(lowres.view, samplers.nearest.raw)));
        resources.push((7, Resource::StorageImage(output.view)));
        resources.push((8, Resource::Storage(counters.handle)));
        let pass =
            ComputePass::new(gpu, "upsample", shader, frame_layout, &resources, std::mem::size_of::<UpsamplePush>() as u32)?;
        Ok(UpsamplePass { pass, counters, readback, width: output.desc.width, height: output.desc.height, bands })
    }

    /// Records the pass for frame slot `slot`: zeroes its counter and upsamples.
    pub fn record(&self, gpu: &Gpu, cb: vk::CommandBuffer, frame_set: vk::DescriptorSet, slot: usize) {
        use vk::{AccessFlags as A, PipelineStageFlags as S};
        // The counter was last read by the copy of two frames ago.
        memory_barrier(&gpu.device, cb, (S::TRANSFER, A::TRANSFER_READ), (S::TRANSFER, A::TRANSFER_WRITE));
        unsafe { gpu.device.cmd_fill_buffer(cb, self.counters.handle, 4 * slot as u64, 4, 0) };
        memory_barrier(&gpu.device, cb, (S::TRANSFER, A::TRANSFER_WRITE), (S::COMPUTE_SHADER, A::SHADER_READ | A::SHADER_WRITE));
        self.pass.bind(gpu, cb, frame_set);
        for (band, &(layer, row_begin, row_end)) in self.bands.iter().enumerate() {
            if band > 0 {
                // Each band adds to what the one before wrote.
                let write = (S::COMPUTE_SHADER, A::SHADER_WRITE);
                memory_barrier(&gpu.device, cb, write, (S::COMPUTE_SHADER, A::SHADER_READ | A::SHADER_WRITE));
            }
            let push = UpsamplePush { slot: slot as u32, layer, row_begin, row_end, band: band as u32, _pad: [0; 3] };
            self.pass.pipeline.push(gpu, cb, &push);
            self.pass.dispatch_2d(gpu, cb, self.width, self.height);
        }
    }

    /// Dispatches per frame (bands of the exhaustive recomputation).
    pub fn dispatches(&self) -> usize {
        self.bands.len()
    }

    /// Copies slot `slot`'s counter to the host-visible buffer; recorded
    /// after the stage, outside its timing.
    pub fn record_readback(&self, gpu: &Gpu, cb: vk::CommandBuffer, slot: usize) {
        use vk::{AccessFlags as A, PipelineStageFlags as S};
        memory_barrier(&gpu.device, cb, (S::COMPUTE_SHADER, A::SHADER_WRITE), (S::TRANSFER, A::TRANSFER_READ));
        let region = vk::BufferCopy { src_offset: 4 * slot as u64, dst_offset: 4 * slot as u64, size: 4 };
        unsafe { gpu.device.cmd_copy_buffer(cb, self.counters.handle, self.readback.handle, &[region]) };
        memory_barrier(&gpu.device, cb, (S::TRANSFER, A::TRANSFER_WRITE), (S::HOST, A::HOST_READ));
    }

    /// Pixels recomputed in the frame last recorded in `slot`; read only
    /// after that frame's fence.
    pub fn recomputed(&self, slot: usize) -> u32 {
        let b = &self.readback.read_bytes()[4 * slot..4 * slot + 4];
        u32::from_le_bytes([b[0], b[1], b[2], b[3]])
    }
}
