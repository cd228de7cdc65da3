//! The viewer's overlay: the live per-stage timings as text and bars,
//! rasterised on the CPU with ab_glyph (DejaVu Sans, the font the bench's
//! charts embed) into a coverage image that shaders/display.frag blends
//! over the shown buffer. The text changes once a second; each change is
//! uploaded inside the `display` stage of the next frame.
use crate::timings::Timings;
use crate::vk::{Access, Buffer, Gpu, Image, ImageDesc};
use crate::Result;
use ab_glyph::{Font, FontRef, PxScale, ScaleFont};
use ash::vk;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

const FONT: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/chart_font.ttf"));
pub const WIDTH: u32 = 480;
pub const HEIGHT: u32 = 360;
const LINE: f32 = 16.0;
const SIZE: f32 = 13.0;
const MARGIN: f32 = 6.0;
/// Where stage times end (right-aligned) and their bars start.
const TIME_COLUMN: f32 = 190.0;
const BAR_START: f32 = 200.0;
const BAR_WIDTH: f32 = WIDTH as f32 - BAR_START - MARGIN;

pub struct Overlay {
    /// Coverage, R8_UNORM; row 0 at the top of the window.
    pub image: Image,
    /// One staging buffer per frame slot: a slot's is written only after
    /// its previous frame retired.
    staging: Vec<Buffer>,
    pub text: Raster,
    pending: bool,
}

/// The overlay's pixels, laid out on the CPU.
pub struct Raster {
    pub pixels: Vec<u8>,
    /// The box the text covers (the shader darkens the buffer behind it).
    pub used: (u32, u32),
    font: FontRef<'static>,
}

impl Default for Raster {
    fn default() -> Self {
        let font = FontRef::try_from_slice(FONT).expect("build.rs embeds a valid TrueType font");
        Raster { pixels: vec![0; (WIDTH * HEIGHT) as usize], used: (0, 0), font }
    }
}

impl Overlay {
    pub fn new(gpu: &Arc<Gpu>, slots: usize) -> Result<Overlay> {
        let usage = vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST;
        let image = Image::new(gpu, "overlay.text", ImageDesc::new_2d(vk::Format::R8_UNORM, WIDTH, HEIGHT, usage))?;
        let staging = (0..slots)
            .map(|i| {
                let name = format!("overlay.staging[{i}]");
                Buffer::new(gpu, &name, (WIDTH * HEIGHT) as u64, vk::BufferUsageFlags::TRANSFER_SRC, MemoryLocation::CpuToGpu)
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Overlay { image, staging, text: Raster::default(), pending: true })
    }

    /// New text, uploaded with the next frame.
    pub fn set(&mut self, heading: &str, summary: &str, timings: &Timings) {
        self.text.set(heading, summary, timings);
        self.pending = true;
    }

    /// Inside a stage, before the display pass: uploads the text if it
    /// changed, and leaves the image ready to be sampled.
    pub fn record_upload(&mut self, cb: vk::CommandBuffer, slot: usize) {
        if self.pending {
            self.pending = false;
            let staging = &self.staging[slot];
            staging.write(0, &self.text.pixels);
            self.image.transition(cb, Access::TransferDst);
            self.image.copy_from(cb, staging);
        }
        self.image.transition(cb, Access::SampledFragment);
    }
}

impl Raster {
    /// Lays out a heading, a summary line and one row per stage: its median
    /// time and a bar of its share of the frame.
    pub fn set(&mut self, heading: &str, summary: &str, timings: &Timings) {
        self.pixels.fill(0);
        let mut y = MARGIN + LINE;
        let mut widest: f32 = 0.0;
        for line in [heading, summary] {
            widest = widest.max(self.draw(line, MARGIN, y));
            y += LINE;
        }
        let frame = timings.frame_ms.map_or(0.0, |f| f.median);
        for stage in &timings.stages {
            if y + 4.0 > HEIGHT as f32 {
                break;
            }
            self.draw(&stage.name, MARGIN, y);
            let text = format!("{:.2} ms", stage.ms.median);
            let w = self.width(&text);
            self.draw(&text, TIME_COLUMN - w, y);
            if frame > 0.0 {
                let share = (stage.ms.median / frame).clamp(0.0, 1.0) as f32;
                self.bar(BAR_START, y - SIZE + 3.0, (share * BAR_WIDTH).max(1.0), SIZE - 4.0);
            }
            widest = widest.max(WIDTH as f32 - MARGIN);
            y += LINE;
        }
        self.used = (((widest + MARGIN).ceil() as u32).min(WIDTH), ((y - LINE + 5.0).ceil() as u32).min(HEIGHT));
    }

    fn width(&self, text: &str) -> f32 {
        let font = self.font.as_scaled(PxScale::from(SIZE));
        text.chars().map(|c| font.h_advance(font.glyph_id(c))).sum()
    }

    /// Draws `text` with its baseline at `y`; returns where it ends.
    fn draw(&mut self, text: &str, x: f32, y: f32) -> f32 {
        let scale = PxScale::from(SIZE);
        let font = self.font.as_scaled(scale);
        let mut pen = x;
        for c in text.chars() {
            let id = font.glyph_id(c);
            let glyph = id.with_scale_and_position(scale, ab_glyph::point(pen, y));
            pen += font.h_advance(id);
            let Some(outline) = self.font.outline_glyph(glyph) else { continue };
            let bounds = outline.px_bounds();
            outline.draw(|gx, gy, coverage| {
                let (px, py) = (bounds.min.x as i32 + gx as i32, bounds.min.y as i32 + gy as i32);
                if (0..WIDTH as i32).contains(&px) && (0..HEIGHT as i32).contains(&py) {
                    let p = &mut self.pixels[(py as u32 * WIDTH + px as u32) as usize];
                    *p = (*p).max((coverage.clamp(0.0, 1.0) * 255.0) as u8);
                }
            });
        }
        pen
    }

    fn bar(&mut self, x: f32, y: f32, w: f32, h: f32) {
        for py in (y.max(0.0) as u32)..((y + h) as u32).min(HEIGHT) {
            for px in (x.max(0.0) as u32)..((x + w) as u32).min(WIDTH) {
                self.pixels[(py * WIDTH + px) as usize] = 150;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(name: &str, begin: f64, end: f64) -> crate::vk::StageSample {
        crate::vk::StageSample { name: name.into(), begin_ns: begin * 1e6, end_ns: end * 1e6, stats: None }
    }

    /// Lit pixels of row band `rows`, in columns `cols`.
    fn lit(r: &Raster, rows: std::ops::Range<u32>, cols: std::ops::Range<u32>) -> usize {
        rows.flat_map(|y| cols.clone().map(move |x| (x, y))).filter(|&(x, y)| r.pixels[(y * WIDTH + x) as usize] > 0).count()
    }

    #[test]
    fn text_stays_in_its_box_and_bars_scale_with_each_stage_share() {
        // A 40 ms frame: gbuffer 20 ms (half), upsample 10 ms (a quarter).
        let frames = vec![vec![sample("gbuffer", 0.0, 20.0), sample("upsample", 20.0, 30.0), sample("composite", 30.0, 40.0)]];
        let t = Timings::from_frames(&frames, 0);
        let mut r = Raster::default();
        r.set("sii 256 VPLs 4x4 — final image", "4.0 fps, GPU frame 40.00 ms", &t);
        let (w, h) = r.used;
        assert!(w <= WIDTH && h <= HEIGHT && h >= (5.0 * LINE) as u32, "{:?}", r.used);
        assert!(lit(&r, 0..h, 0..w) > 500, "no text drawn");
        assert_eq!(lit(&r, h..HEIGHT, 0..WIDTH), 0, "pixels below the box");
        // Rows of stages 1 and 2 (after two lines of heading): bar lengths ∝ share.
        let row = |i: u32| {
            let base = (MARGIN + LINE * (3 + i) as f32) as u32;
            base - SIZE as u32 + 3..base - 1
        };
        let bar = |i| lit(&r, row(i), BAR_START as u32..WIDTH) as f64;
        let ratio = bar(0) / bar(1);
        assert!((ratio - 2.0).abs() < 0.1, "gbuffer's bar is {ratio}× upsample's, not 2×");
    }
}
