//! `upsample`: the indirect buffer to output resolution with normal- and
//! depth-aware bilinear interpolation; pixels with no valid neighbour are
//! recomputed at full resolution with the frame's estimator and counted
//! (shaders/upsample.comp). One counter per frame in flight, read by the
//! host after the frame's fence.
use super::compute::ComputePass;
use super::rsm::RsmImages;
use super::Samplers;
use crate::gpu_types::UpsamplePush;
use crate::vk::{Buffer, Gpu, Image, Resource, SetLayout};
use crate::Result;
use ash::vk;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

pub struct UpsamplePass {
    pass: ComputePass,
    counters: Buffer,
    width: u32,
    height: u32,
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
        offsets: &Image,
        slots: usize,
    ) -> Result<Self> {
        let counters = Buffer::new(
            gpu,
            "upsample.recomputed",
            4 * slots as u64,
            vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        let mut resources: Vec<(u32, Resource)> = super::gather::vpl_inputs(samplers, gbuffer, rsm, offsets)
            .iter()
            .enumerate()
            .map(|(b, &(view, s))| (b as u32, Resource::Sampled(view, s)))
            .collect();
        resources.push((6, Resource::Sampled(lowres.view, samplers.nearest.raw)));
        resources.push((7, Resource::StorageImage(output.view)));
        resources.push((8, Resource::Storage(counters.handle)));
        let pass = ComputePass::new(
            gpu,
            "upsample",
            "upsample.comp",
            frame_layout,
            &resources,
            std::mem::size_of::<UpsamplePush>() as u32,
        )?;
        Ok(UpsamplePass { pass, counters, width: output.desc.width, height: output.desc.height })
    }

    /// Records the pass for frame slot `slot`: zeroes its counter, upsamples,
    /// and makes the counter visible to the host.
    pub fn record(&self, gpu: &Gpu, cb: vk::CommandBuffer, frame_set: vk::DescriptorSet, slot: usize) {
        let barrier = |src_stage, dst_stage, src, dst| {
            let b = vk::MemoryBarrier::default().src_access_mask(src).dst_access_mask(dst);
            unsafe { gpu.device.cmd_pipeline_barrier(cb, src_stage, dst_stage, vk::DependencyFlags::empty(), &[b], &[], &[]) };
        };
        use vk::{AccessFlags as A, PipelineStageFlags as S};
        // The counter was last written by this pass two frames ago.
        barrier(S::COMPUTE_SHADER, S::TRANSFER, A::SHADER_READ | A::SHADER_WRITE, A::TRANSFER_WRITE);
        unsafe { gpu.device.cmd_fill_buffer(cb, self.counters.handle, 4 * slot as u64, 4, 0) };
        barrier(S::TRANSFER, S::COMPUTE_SHADER, A::TRANSFER_WRITE, A::SHADER_READ | A::SHADER_WRITE);
        self.pass.bind(gpu, cb, frame_set);
        self.pass.pipeline.push(gpu, cb, &UpsamplePush { slot: slot as u32 });
        self.pass.dispatch_2d(gpu, cb, self.width, self.height);
        barrier(S::COMPUTE_SHADER, S::HOST, A::SHADER_WRITE, A::HOST_READ);
    }

    /// Pixels recomputed in the frame last recorded in `slot`; read only
    /// after that frame's fence.
    pub fn recomputed(&self, slot: usize) -> u32 {
        let b = &self.counters.read_bytes()[4 * slot..4 * slot + 4];
        u32::from_le_bytes([b[0], b[1], b[2], b[3]])
    }
}
