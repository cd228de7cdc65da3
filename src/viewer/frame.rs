//! The viewer's frame loop: each frame's scripted events, acquire, the
//! renderer's stages plus `display` and `present`, submit and present; and
//! the timings the frames leave (live medians, the exit summary).
use super::controls::Action;
use super::present::record_present;
use super::{ViewSummary, Viewer};
use crate::gpu_types::DisplayPush;
use crate::renderdoc::CaptureRequest;
use crate::renderer::FRAMES_IN_FLIGHT;
use crate::timings::{Accumulator, Summary, Timings, TimingsAccumulator};
use crate::vk::{Access, StageSample, SwapStatus};
use crate::Result;
use ash::vk;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use winit::dpi::PhysicalSize;

/// How many frames the live timings are the median of, at most.
const RECENT_FRAMES: usize = 60;
/// Frames left out of the exit summary (pipelines and caches warming up).
const SUMMARY_WARMUP: usize = 2;

impl Viewer {
    /// Waits for every frame in flight, keeping what they measured.
    pub(super) fn drain(&mut self) -> Result<()> {
        if let Some(s) = self.scenery.as_mut() {
            for m in s.renderer.finish_frames()? {
                self.keep(m.stages);
            }
        }
        self.gpu.wait_idle()
    }

    fn keep(&mut self, stages: Vec<StageSample>) {
        if self.frames_since_reset >= SUMMARY_WARMUP {
            self.summary.push(&stages, None, None);
        }
        self.frames_since_reset += 1;
        if self.recent.len() == RECENT_FRAMES {
            self.recent.pop_front();
        }
        self.recent.push_back(stages);
    }

    /// Timings are per setting and swapchain: frames of another technique
    /// have other stages, and vsync on and off are not one distribution.
    pub(super) fn reset_timings(&mut self) {
        self.recent.clear();
        self.frames_since_reset = 0;
        self.summary = TimingsAccumulator::new(0);
        self.cpu_recent.clear();
        self.cpu_since_reset = 0;
        self.cpu_summary = Accumulator::default();
        self.presents.clear();
    }

    /// Renders and presents one frame; true when `--frames` are done.
    pub(super) fn frame(&mut self) -> Result<bool> {
        // Scripted events are taken once, even if this frame is retried.
        if self.done {
            return Ok(true);
        }
        let presented = self.next_index;
        let (resizes, later): (Vec<_>, Vec<_>) = self.resizes.drain(..).partition(|(f, _)| *f as u64 <= presented);
        self.resizes = later;
        for (f, size) in &resizes {
            let got = self.window.request_inner_size(PhysicalSize::new(size.0, size.1));
            println!(
                "frame {f}: asked for a {}x{} window{}",
                size.0,
                size.1,
                if got.is_some() { " (applied at once)" } else { "" }
            );
        }
        if (self.swapchain_dirty || self.swapchain.is_none()) && !self.recreate_swapchain()? {
            // No area to draw into (minimised): wait instead of spinning.
            std::thread::sleep(Duration::from_millis(16));
            return Ok(false);
        }
        if self.rebuild || self.scenery.is_none() {
            self.build()?;
        }
        let (actions, later): (Vec<_>, Vec<_>) = self.script.drain(..).partition(|(f, _)| *f as u64 <= presented);
        self.script = later;
        for (_, a) in actions {
            if a == Action::Quit {
                return Ok(true);
            }
            self.act(a)?;
        }
        if self.swapchain_dirty && !self.recreate_swapchain()? {
            return Ok(false);
        }
        if self.rebuild {
            self.build()?;
        }
        let now = Instant::now();
        let dt = now.duration_since(self.last_frame).as_secs_f32();
        self.last_frame = now;
        self.fly.fly(&self.held, self.shift, dt);
        let index = self.next_index;
        let slot = index as usize % FRAMES_IN_FLIGHT;
        let s = self.scenery.as_mut().expect("built above");
        s.renderer.set_view(self.fly.camera(), self.lights.clone());
        // The slot's previous frame waited on its acquire semaphore: retire it first.
        if let Some(m) = s.renderer.retire_slot_of(index)? {
            self.keep(m.stages);
        }
        let swapchain = self.swapchain.as_ref().expect("created above");
        let (image_index, status) = swapchain.acquire(self.acquired[slot].raw)?;
        if status == SwapStatus::OutOfDate {
            self.swapchain_dirty = true;
            return Ok(false);
        }
        let s = self.scenery.as_mut().expect("built above");
        // Asked for only now: a frame given up above (out of date) keeps the request.
        if self.capture_at == Some(index) {
            self.capture_at = None;
            let mut template = self.capture_prefix.clone().into_os_string();
            template.push(format!("_frame{index}"));
            let template = PathBuf::from(template);
            s.renderer.capture = Some(CaptureRequest { frame: index as u32, template });
        }
        let (mut frame, _) = s.renderer.begin_frame(index)?;
        s.renderer.begin_tail(&mut frame)?;
        let viewable = s.renderer.viewable();
        let shown = &viewable[self.shown.min(viewable.len() - 1)];
        let bounds = &self.scene.bounds;
        let push = DisplayPush {
            bounds_min: bounds.min.extend(0.0).to_array(),
            bounds_max: bounds.max.extend(0.0).to_array(),
            mode: [shown.mode, 0, self.layer.min(shown.image.desc.layers - 1), 0],
            scale: [s.renderer.settings.exposure / std::f32::consts::PI, 0.0, 0.0, 0.0],
            overlay: [
                self.overlay.text.used.0,
                self.overlay.text.used.1,
                self.show_overlay as u32,
                (s.output.desc.format == vk::Format::R8G8B8A8_UNORM) as u32,
            ],
        };
        let overlay = &mut self.overlay;
        let shown_index = self.shown.min(viewable.len() - 1);
        s.renderer.record_stage(
            &frame,
            "display",
            &[(shown.image, Access::SampledFragment), (&s.output, Access::ColorAttachment)],
            |g, cb| {
                overlay.record_upload(cb, slot);
                s.display.record(g, cb, shown_index, push)
            },
        );
        let target = swapchain.images[image_index as usize];
        s.renderer.record_stage(&frame, "present", &[(&s.output, Access::TransferSrc)], |g, cb| {
            record_present(g, cb, &s.output, target, swapchain.extent)
        });
        drop(viewable);
        s.renderer.submit_frame(
            frame,
            &[(self.acquired[slot].raw, vk::PipelineStageFlags::TRANSFER)],
            &[swapchain.rendered[image_index as usize].raw],
        )?;
        let presented = swapchain.present(image_index)?;
        if status != SwapStatus::Ok || presented != SwapStatus::Ok {
            self.swapchain_dirty = true;
        }
        self.next_index += 1;
        let now = Instant::now();
        if let Some(last) = self.presents.back() {
            let ms = now.duration_since(*last).as_secs_f64() * 1e3;
            if self.cpu_since_reset >= SUMMARY_WARMUP {
                self.cpu_summary.push(ms);
            }
            self.cpu_since_reset += 1;
            if self.cpu_recent.len() == RECENT_FRAMES {
                self.cpu_recent.pop_front();
            }
            self.cpu_recent.push_back(ms);
        }
        self.presents.push_back(now);
        while self.presents.len() > RECENT_FRAMES {
            self.presents.pop_front();
        }
        let captures: Vec<PathBuf> = std::mem::take(&mut s.renderer.captures);
        for c in captures {
            println!("RenderDoc capture of frame {index}: {}", c.display());
        }
        if self.auto_expose {
            self.expose()?;
        }
        if self.screenshot_next {
            self.screenshot_next = false;
            self.screenshot()?;
        }
        if now.duration_since(self.last_print) >= Duration::from_secs(1) {
            self.last_print = now;
            self.report_live();
        }
        self.done = self.frame_limit.is_some_and(|n| self.next_index >= n as u64);
        Ok(self.done)
    }

    /// Medians of each stage over the last frames, and the CPU frame rate.
    pub(super) fn live(&self) -> (Timings, Option<Summary>) {
        let frames: Vec<Vec<StageSample>> = self.recent.iter().cloned().collect();
        let cpu: Vec<f64> = self.cpu_recent.iter().copied().collect();
        (Timings::from_frames(&frames, 0), Summary::of(&cpu))
    }

    /// Once a second: the live timings in the title and on the terminal.
    fn report_live(&mut self) {
        let (t, cpu) = self.live();
        let Some(frame) = t.frame_ms else { return };
        let stages: Vec<String> = t.stages.iter().map(|s| format!("{} {:.2}", s.name, s.ms.median)).collect();
        let fps = cpu.map_or(0.0, |c| 1e3 / c.median);
        println!(
            "view {:.1} s, {}: {fps:.2} fps, GPU frame {:.2} ms (median of {}){} | {}",
            self.started.elapsed().as_secs_f64(),
            self.describe(),
            frame.median,
            t.frames,
            spans(&t, 2),
            stages.join(", ")
        );
        let heading = format!("{} — {}", self.describe(), self.shown_what);
        let summary = format!("{fps:.2} fps, GPU frame {:.2} ms{} (medians of {})", frame.median, spans(&t, 2), t.frames);
        self.overlay.set(&heading, &summary, &t);
        self.window.set_title(&format!(
            "vplab view — {} — {} — {fps:.1} fps, GPU {:.1} ms{} — {}",
            self.describe(),
            self.shown_what,
            frame.median,
            spans(&t, 1),
            stages.join(" ")
        ));
    }

    /// Waits for the last frames and prints the run's summary.
    pub(super) fn finish(mut self) -> Result<ViewSummary> {
        self.drain()?;
        println!(
            "view: {} frames in {:.1} s; last setting {}",
            self.next_index,
            self.started.elapsed().as_secs_f64(),
            self.describe()
        );
        if self.summary.frames() == 0 {
            println!("(fewer than {} frames since the last change of setting or swapchain: no timings)", SUMMARY_WARMUP + 1);
        } else {
            let t = self.summary.timings(SUMMARY_WARMUP as u32);
            let cpu = self.cpu_summary.summary();
            println!(
                "median over {} frames since the last change of setting or swapchain (after {SUMMARY_WARMUP}): CPU frame {} ms, GPU frame {} ms",
                t.frames,
                cpu.map_or("-".into(), |c| format!("{:.2}", c.median)),
                t.frame_ms.map_or("-".into(), |f| format!("{:.2}", f.median)),
            );
            crate::render::print_timings(&t);
        }
        self.scenery = None;
        self.swapchain = None;
        self.gpu.wait_idle()?;
        Ok(ViewSummary { frames: self.next_index, validation_errors: self.gpu.validation_errors() })
    }
}

/// ", thesis X ms, indirect Y ms" (SPEC §5: the thesis' span, without the
/// upsample, and the whole indirect cost), empty for `direct`.
fn spans(t: &Timings, digits: usize) -> String {
    let ms = |name: &str, s: Option<Summary>| s.map(|s| format!(", {name} {:.digits$} ms", s.median));
    [ms("thesis", t.thesis_ms), ms("indirect", t.indirect_ms)].into_iter().flatten().collect()
}
