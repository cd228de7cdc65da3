//! Command buffers: the ring of frames in flight (one command buffer and
//! fence per slot) and one-shot submissions for uploads and readbacks.
use super::owned::{destroy_command_pool, destroy_fence, Owned};
use super::Gpu;
use crate::Result;
use ash::vk;
use std::sync::Arc;

pub struct FrameRing {
    gpu: Arc<Gpu>,
    _pool: Owned<vk::CommandPool>,
    pub cbs: Vec<vk::CommandBuffer>,
    /// A second command buffer per slot, submitted after the first as its
    /// own batch: work that must wait on a semaphore (the viewer's present,
    /// on the swapchain image's acquire) without holding up the frame.
    tails: Vec<vk::CommandBuffer>,
    fences: Vec<Owned<vk::Fence>>,
    /// Which frame (Gpu frame counter) each slot last submitted, if any.
    in_flight: Vec<Option<u64>>,
}

impl FrameRing {
    pub fn new(gpu: &Arc<Gpu>, name: &str, slots: usize) -> Result<FrameRing> {
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(gpu.queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        let pool = Owned::new(
            gpu,
            unsafe { gpu.device.create_command_pool(&info, None) }?,
            &format!("{name}.pool"),
            destroy_command_pool,
        );
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(pool.raw)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(2 * slots as u32);
        let mut cbs = unsafe { gpu.device.allocate_command_buffers(&alloc) }?;
        let tails = cbs.split_off(slots);
        for (i, &cb) in tails.iter().enumerate() {
            gpu.set_name(cb, &format!("{name}.tail_cb[{i}]"));
        }
        let mut fences = Vec::new();
        for (i, &cb) in cbs.iter().enumerate() {
            gpu.set_name(cb, &format!("{name}.cb[{i}]"));
            let info = vk::FenceCreateInfo::default();
            fences.push(Owned::new(
                gpu,
                unsafe { gpu.device.create_fence(&info, None) }?,
                &format!("{name}.fence[{i}]"),
                destroy_fence,
            ));
        }
        Ok(FrameRing { gpu: gpu.clone(), _pool: pool, cbs, tails, fences, in_flight: vec![None; slots] })
    }

    pub fn slots(&self) -> usize {
        self.cbs.len()
    }

    /// Waits until `slot` is free; returns the frame it had in flight, whose
    /// results may now be read. Frees objects deferred up to that frame.
    pub fn wait(&mut self, slot: usize) -> Result<Option<u64>> {
        let Some(frame) = self.in_flight[slot].take() else { return Ok(None) };
        let fence = self.fences[slot].raw;
        unsafe {
            self.gpu.device.wait_for_fences(&[fence], true, u64::MAX)?;
            self.gpu.device.reset_fences(&[fence])?;
        }
        // One queue retires submissions in order: everything up to `frame` is done.
        self.gpu.collect(frame);
        Ok(Some(frame))
    }

    /// Begins `slot`'s command buffer.
    pub fn begin(&self, slot: usize) -> Result<vk::CommandBuffer> {
        self.reset_and_begin(self.cbs[slot])
    }

    /// Begins `slot`'s tail command buffer (see `submit_with`).
    pub fn begin_tail(&self, slot: usize) -> Result<vk::CommandBuffer> {
        self.reset_and_begin(self.tails[slot])
    }

    fn reset_and_begin(&self, cb: vk::CommandBuffer) -> Result<vk::CommandBuffer> {
        // SAFETY: callers wait for the slot's fence first (`wait`), so `cb` is not pending.
        unsafe {
            self.gpu.device.reset_command_buffer(cb, vk::CommandBufferResetFlags::empty())?;
            self.gpu.device.begin_command_buffer(
                cb,
                &vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
            )?;
        }
        Ok(cb)
    }

    /// Ends and submits `slot`'s command buffer as frame `frame`.
    pub fn submit(&mut self, slot: usize, frame: u64) -> Result<()> {
        self.submit_with(slot, frame, false, &[], &[])
    }

    /// `submit`; with `tail`, the tail command buffer follows as a second
    /// batch that alone waits on `waits` (each at its stage) and signals
    /// `signals` (without a tail the one batch does).
    pub fn submit_with(
        &mut self,
        slot: usize,
        frame: u64,
        tail: bool,
        waits: &[(vk::Semaphore, vk::PipelineStageFlags)],
        signals: &[vk::Semaphore],
    ) -> Result<()> {
        let (wait_semaphores, wait_stages): (Vec<_>, Vec<_>) = waits.iter().copied().unzip();
        let (main, second) = ([self.cbs[slot]], [self.tails[slot]]);
        // SAFETY: both command buffers were begun on this slot and recorded;
        // the semaphores and the fence are live and unsignalled.
        unsafe {
            self.gpu.device.end_command_buffer(main[0])?;
            if tail {
                self.gpu.device.end_command_buffer(second[0])?;
            }
            let last = if tail { &second } else { &main };
            let waited = vk::SubmitInfo::default()
                .command_buffers(last)
                .wait_semaphores(&wait_semaphores)
                .wait_dst_stage_mask(&wait_stages)
                .signal_semaphores(signals);
            let batches = if tail { vec![vk::SubmitInfo::default().command_buffers(&main), waited] } else { vec![waited] };
            self.gpu.device.queue_submit(self.gpu.queue, &batches, self.fences[slot].raw)?;
        }
        self.in_flight[slot] = Some(frame);
        Ok(())
    }
}

/// Records `f` into a fresh command buffer, submits it and waits.
pub fn one_shot(gpu: &Arc<Gpu>, name: &str, f: impl FnOnce(vk::CommandBuffer)) -> Result<()> {
    let mut ring = FrameRing::new(gpu, name, 1)?;
    let cb = ring.begin(0)?;
    f(cb);
    ring.submit(0, gpu.current_frame())?;
    ring.wait(0)?;
    Ok(())
}
