//! Frames in flight: begin (wait for the slot, write its uniforms, record),
//! optional tail stages (the viewer's), submit, retire (the profiler's
//! timestamps and the upsample's counts), and RenderDoc captures.
use super::Renderer;
use crate::frame::Recorder;
use crate::timings::{TimingsAccumulator, KEPT_FRAMES};
use crate::vk::{Access, Gpu, Image, StageSample};
use crate::{Error, Result};
use ash::vk as avk;

/// One frame being recorded: its index, slot and command buffer.
pub struct FrameInFlight {
    pub index: u64,
    pub slot: usize,
    pub cb: avk::CommandBuffer,
    /// The slot's tail command buffer, once `begin_tail` started it.
    tail: Option<avk::CommandBuffer>,
    capturing: bool,
}

/// What one retired frame measured.
pub struct Measured {
    pub index: u64,
    pub stages: Vec<StageSample>,
    /// Pixels the upsample recomputed (None without an upsample).
    pub recomputed: Option<u32>,
}

impl Renderer {
    /// Renders `warmup + frames` frames with `FRAMES_IN_FLIGHT` in flight and
    /// accumulates what the last `frames` measured, in frame order, as they
    /// retire (in memory that does not grow with `frames`).
    pub fn render(&mut self, frames: u32, warmup: u32) -> Result<TimingsAccumulator> {
        let mut measured = TimingsAccumulator::new(KEPT_FRAMES);
        let mut keep = |m: Measured| {
            if m.index >= warmup as u64 {
                measured.push(&m.stages, m.recomputed);
            }
        };
        for i in 0..(warmup + frames) as u64 {
            // Frame i retires frame i − FRAMES_IN_FLIGHT: in order.
            let (frame, retired) = self.begin_frame(i)?;
            retired.into_iter().for_each(&mut keep);
            self.submit_frame(frame, &[], &[])?;
        }
        let mut last = self.finish_frames()?;
        last.sort_by_key(|m| m.index);
        last.into_iter().for_each(keep);
        Ok(measured)
    }

    /// Waits for the frame that last used frame `index`'s slot, if any, and
    /// returns what it measured (the viewer does this before acquiring a
    /// swapchain image with the slot's semaphore).
    pub fn retire_slot_of(&mut self, index: u64) -> Result<Option<Measured>> {
        self.retire(index as usize % self.ring.slots())
    }

    /// Waits for `slot`'s frame, if any, and returns what it measured.
    fn retire(&mut self, slot: usize) -> Result<Option<Measured>> {
        if self.ring.wait(slot)?.is_none() {
            return Ok(None);
        }
        let stages = self.profiler.borrow().resolve(slot)?;
        let recomputed = self.indirect_passes.as_ref().map(|ind| ind.upsample.recomputed(slot));
        let index = self.in_slot[slot].take().expect("slot had a frame");
        Ok(Some(Measured { index, stages, recomputed }))
    }

    /// Starts frame `index` in slot `index mod FRAMES_IN_FLIGHT`: waits for
    /// the frame that slot had (returned, measured), writes the slot's
    /// uniforms, and records every stage. More stages may follow (the
    /// viewer's `display`) before `submit_frame`.
    pub fn begin_frame(&mut self, index: u64) -> Result<(FrameInFlight, Option<Measured>)> {
        let slot = index as usize % self.ring.slots();
        let retired = self.retire(slot)?;
        self.frame_ubos[slot].write(0, &[self.uniforms]);
        let capturing = self.capture.as_ref().is_some_and(|c| c.frame as u64 == index);
        if capturing {
            let (Some(rd), Some(c)) = (&self.gpu.renderdoc, &self.capture) else {
                return Err(Error::Device("a RenderDoc capture was asked for but RenderDoc is not loaded".into()));
            };
            rd.set_path_template(&c.template)?;
            rd.start(&self.gpu.instance, &format!("vplab {} frame {index}", self.settings.technique.name()));
        }
        let _frame = self.gpu.advance_frame();
        let cb = self.ring.begin(slot)?;
        self.profiler.get_mut().begin_frame(cb, slot);
        self.record(cb, slot);
        Ok((FrameInFlight { index, slot, cb, tail: None, capturing }, retired))
    }

    /// Starts `frame`'s tail: stages recorded from now on go into a second
    /// batch, which alone waits on `submit_frame`'s semaphores (the viewer's
    /// `display` and `present` wait for the swapchain image; the renderer's
    /// stages, transfers included, do not).
    pub fn begin_tail(&self, frame: &mut FrameInFlight) -> Result<()> {
        frame.tail = Some(self.ring.begin_tail(frame.slot)?);
        Ok(())
    }

    /// Records one more stage into `frame` after the renderer's own (the
    /// viewer's display), timed and labelled like them.
    pub fn record_stage(
        &self,
        frame: &FrameInFlight,
        name: &str,
        images: &[(&Image, Access)],
        body: impl FnOnce(&Gpu, avk::CommandBuffer),
    ) {
        let cb = frame.tail.unwrap_or(frame.cb);
        Recorder::new(&self.gpu, cb, &mut self.profiler.borrow_mut()).pass(name, images, body);
    }

    /// Submits `frame`, waiting on `waits` and signalling `signals` (in its
    /// tail's batch, if it has one); ends a RenderDoc capture begun with it.
    pub fn submit_frame(
        &mut self,
        frame: FrameInFlight,
        waits: &[(avk::Semaphore, avk::PipelineStageFlags)],
        signals: &[avk::Semaphore],
    ) -> Result<()> {
        self.ring.submit_with(frame.slot, self.gpu.current_frame(), frame.tail.is_some(), waits, signals)?;
        self.in_slot[frame.slot] = Some(frame.index);
        if frame.capturing {
            let rd = self.gpu.renderdoc.as_ref().expect("checked in begin_frame");
            let path = rd.end(&self.gpu.instance)?;
            self.captures.push(path);
        }
        Ok(())
    }

    /// Waits for every frame in flight and returns what they measured.
    pub fn finish_frames(&mut self) -> Result<Vec<Measured>> {
        let mut out = Vec::new();
        for slot in 0..self.ring.slots() {
            out.extend(self.retire(slot)?);
        }
        Ok(out)
    }
}
