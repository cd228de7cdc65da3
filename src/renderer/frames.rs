//! Frames in flight: begin (wait for the slot, write its uniforms, record),
//! optional tail stages (the viewer's), submit, retire (the profiler's
//! timestamps and the upsample's counts), and RenderDoc captures.
use super::{Renderer, FRAMES_IN_FLIGHT};
use crate::frame::Recorder;
use crate::gpu_types::FrameUniforms;
use crate::lights::FrameLights;
use crate::timings::{TimingsAccumulator, KEPT_FRAMES};
use crate::vk::{write_set, Access, Buffer, DescriptorSets, FrameRing, Gpu, Image, Profiler, Resource, SetLayout, StageSample};
use crate::{Error, Result};
use ash::vk as avk;
use std::cell::RefCell;
use std::sync::Arc;

/// What each frame in flight has of its own: a uniform buffer, its lights'
/// buffers and a set (so that the viewer can move the camera and a light
/// while the previous frame still reads its own), command buffers and a
/// fence (the ring), the profiler's queries, and the index of the frame it
/// holds.
pub(super) struct FrameSlots {
    /// Set 0 of every pass: the frame's uniforms (binding 0), its lights
    /// (1: `GpuLight`s) and their maps' layers (2: `GpuLightLayer`s).
    pub(super) layout: SetLayout,
    sets: DescriptorSets,
    ubos: Vec<Buffer>,
    lights: Vec<(Buffer, Buffer)>,
    ring: FrameRing,
    in_slot: Vec<Option<u64>>,
    /// In a cell so that stages can be recorded (`record_stage`) while
    /// the renderer's images are borrowed for them.
    pub(super) profiler: RefCell<Profiler>,
}

impl FrameSlots {
    pub(super) fn new(gpu: &Arc<Gpu>, uniforms: &FrameUniforms, lights: &FrameLights) -> Result<FrameSlots> {
        let stages = avk::ShaderStageFlags::ALL_GRAPHICS | avk::ShaderStageFlags::COMPUTE;
        let layout = SetLayout::new(
            gpu,
            "frame.set_layout",
            &[
                (0, avk::DescriptorType::UNIFORM_BUFFER, stages),
                (1, avk::DescriptorType::STORAGE_BUFFER, stages),
                (2, avk::DescriptorType::STORAGE_BUFFER, stages),
            ],
        )?;
        let ubos = (0..FRAMES_IN_FLIGHT)
            .map(|i| Buffer::with_data(gpu, &format!("frame.uniforms[{i}]"), avk::BufferUsageFlags::UNIFORM_BUFFER, &[*uniforms]))
            .collect::<Result<Vec<_>>>()?;
        let storage = avk::BufferUsageFlags::STORAGE_BUFFER;
        let light_buffers = (0..FRAMES_IN_FLIGHT)
            .map(|i| {
                Ok((
                    Buffer::with_data(gpu, &format!("frame.lights[{i}]"), storage, &lights.lights)?,
                    Buffer::with_data(gpu, &format!("frame.light_layers[{i}]"), storage, &lights.layers)?,
                ))
            })
            .collect::<Result<Vec<_>>>()?;
        let sets = DescriptorSets::new(gpu, "frame.set", &layout, FRAMES_IN_FLIGHT as u32)?;
        for ((set, ubo), (l, layers)) in sets.sets.iter().zip(&ubos).zip(&light_buffers) {
            write_set(
                gpu,
                *set,
                &[(0, Resource::Uniform(ubo.handle)), (1, Resource::Storage(l.handle)), (2, Resource::Storage(layers.handle))],
            );
        }
        // Every stage, and per light its shadow and RSM stages.
        let max_stages = crate::vk::query::MAX_STAGES + 2 * lights.lights.len() as u32;
        let profiler = RefCell::new(Profiler::new(gpu, FRAMES_IN_FLIGHT, max_stages)?);
        let ring = FrameRing::new(gpu, "frame", FRAMES_IN_FLIGHT)?;
        Ok(FrameSlots { layout, sets, ubos, lights: light_buffers, ring, in_slot: vec![None; FRAMES_IN_FLIGHT], profiler })
    }

    /// Writes slot `slot`'s uniforms and lights.
    pub(super) fn write(&self, slot: usize, uniforms: &FrameUniforms, lights: &FrameLights) {
        self.ubos[slot].write(0, &[*uniforms]);
        self.lights[slot].0.write(0, &lights.lights);
        self.lights[slot].1.write(0, &lights.layers);
    }

    /// Slot `slot`'s uniform set.
    pub(super) fn set(&self, slot: usize) -> avk::DescriptorSet {
        self.sets.sets[slot]
    }

    /// Writes every slot's uniforms and lights (no frame may be in flight).
    pub(super) fn write_all(&self, uniforms: &FrameUniforms, lights: &FrameLights) {
        for slot in 0..self.ubos.len() {
            self.write(slot, uniforms, lights);
        }
    }
}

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
    /// Shadow rays, counted on the GPU (None without `--vpl-visibility rays`).
    pub rays: Option<crate::timings::FrameRays>,
}

impl Renderer {
    /// Renders `warmup + frames` frames with `FRAMES_IN_FLIGHT` in flight and
    /// accumulates what the last `frames` measured, in frame order, as they
    /// retire (in memory that does not grow with `frames`).
    pub fn render(&mut self, frames: u32, warmup: u32) -> Result<TimingsAccumulator> {
        let mut measured = TimingsAccumulator::new(KEPT_FRAMES);
        let mut keep = |m: Measured| {
            if m.index >= warmup as u64 {
                measured.push(&m.stages, m.recomputed, m.rays);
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
        self.retire(index as usize % self.frames.ring.slots())
    }

    /// Waits for `slot`'s frame, if any, and returns what it measured.
    fn retire(&mut self, slot: usize) -> Result<Option<Measured>> {
        if self.frames.ring.wait(slot)?.is_none() {
            return Ok(None);
        }
        let stages = self.frames.profiler.borrow().resolve(slot)?;
        let recomputed = self.indirect_passes.as_ref().map(|ind| ind.upsample.recomputed(slot));
        let rays = self.indirect_passes.as_ref().and_then(|ind| ind.visibility.as_ref()).and_then(|v| v.rays_cast(slot));
        let index = self.frames.in_slot[slot].take().expect("slot had a frame");
        Ok(Some(Measured { index, stages, recomputed, rays }))
    }

    /// Starts frame `index` in slot `index mod FRAMES_IN_FLIGHT`: waits for
    /// the frame that slot had (returned, measured), writes the slot's
    /// uniforms, and records every stage. More stages may follow (the
    /// viewer's `display`) before `submit_frame`.
    pub fn begin_frame(&mut self, index: u64) -> Result<(FrameInFlight, Option<Measured>)> {
        let slot = index as usize % self.frames.ring.slots();
        let retired = self.retire(slot)?;
        self.frames.write(slot, &self.uniforms, &self.frame_lights);
        let capturing = self.capture.as_ref().is_some_and(|c| c.frame as u64 == index);
        if capturing {
            let (Some(rd), Some(c)) = (&self.gpu.renderdoc, &self.capture) else {
                return Err(Error::Device("a RenderDoc capture was asked for but RenderDoc is not loaded".into()));
            };
            rd.set_path_template(&c.template)?;
            rd.start(&self.gpu.instance, &format!("vplab {} frame {index}", self.settings.technique.name()));
        }
        let _frame = self.gpu.advance_frame();
        let cb = self.frames.ring.begin(slot)?;
        self.frames.profiler.get_mut().begin_frame(cb, slot);
        self.record(cb, slot, index);
        Ok((FrameInFlight { index, slot, cb, tail: None, capturing }, retired))
    }

    /// Starts `frame`'s tail: stages recorded from now on go into a second
    /// batch, which alone waits on `submit_frame`'s semaphores (the viewer's
    /// `display` and `present` wait for the swapchain image; the renderer's
    /// stages, transfers included, do not).
    pub fn begin_tail(&self, frame: &mut FrameInFlight) -> Result<()> {
        frame.tail = Some(self.frames.ring.begin_tail(frame.slot)?);
        Ok(())
    }

    /// `--serialize-stages`: from the next frame on, a full memory barrier
    /// before each stage's first timestamp, so that each span is the stage's
    /// own cost (`Profiler::set_serialize`); off, critical-path attribution.
    pub fn set_serialize_stages(&mut self, on: bool) {
        self.frames.profiler.get_mut().set_serialize(on);
    }

    pub fn serializes_stages(&self) -> bool {
        self.frames.profiler.borrow().serializes()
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
        Recorder::new(&self.gpu, cb, &mut self.frames.profiler.borrow_mut()).pass(name, images, body);
    }

    /// Submits `frame`, waiting on `waits` and signalling `signals` (in its
    /// tail's batch, if it has one); ends a RenderDoc capture begun with it.
    pub fn submit_frame(
        &mut self,
        frame: FrameInFlight,
        waits: &[(avk::Semaphore, avk::PipelineStageFlags)],
        signals: &[avk::Semaphore],
    ) -> Result<()> {
        self.frames.ring.submit_with(frame.slot, self.gpu.current_frame(), frame.tail.is_some(), waits, signals)?;
        self.frames.in_slot[frame.slot] = Some(frame.index);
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
        for slot in 0..self.frames.ring.slots() {
            out.extend(self.retire(slot)?);
        }
        Ok(out)
    }
}
