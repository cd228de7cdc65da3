//! What changes the viewer's state on a key: a new setting (technique,
//! pattern, VPLs, split) rebuilds the renderer; the shown buffer and layer,
//! the light, overlay, vsync, RenderDoc captures, auto exposure and
//! screenshots are applied without a rebuild.
use super::controls::{self, Action};
use super::{Scenery, Viewer};
use crate::domain::{Choice, SplitMethod, Technique};
use crate::output::{write_json, write_png};
use crate::passes::display::DisplayPass;
use crate::renderer::Renderer;
use crate::vk::{Image, ImageDesc};
use crate::{Error, Result};
use ash::vk;

/// The interleaving patterns P steps through.
const PATTERNS: [(u32, u32); 5] = [(1, 1), (2, 2), (2, 4), (4, 4), (8, 8)];

impl Viewer {
    /// The renderer, once the first frame has built it.
    fn renderer(&self) -> Option<&Renderer> {
        self.scenery.as_ref().map(|s| &s.renderer)
    }

    /// Builds the renderer and display for the current options.
    pub(super) fn build(&mut self) -> Result<()> {
        self.drain()?;
        self.scenery = None;
        let mut settings = self.args.settings();
        settings.exposure = self.exposure.unwrap_or(1.0);
        let mut renderer = Renderer::new(&self.gpu, self.scene.clone(), self.lights.clone(), self.fly.camera(), settings)?;
        renderer.set_serialize_stages(self.args.gpu.serialize_stages);
        let (w, h) = (self.args.settings.width, self.args.settings.height);
        let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
        // sRGB-encoded bytes either way: by the attachment, or by the shader
        // when the swapchain is UNORM (the blit then copies the bytes).
        let srgb = self.swapchain.as_ref().is_none_or(|s| s.srgb());
        let format = if srgb { vk::Format::R8G8B8A8_SRGB } else { vk::Format::R8G8B8A8_UNORM };
        let output = Image::new(&self.gpu, "display.output", ImageDesc::new_2d(format, w, h, usage))?;
        let viewable = renderer.viewable();
        let images: Vec<&Image> = viewable.iter().map(|b| b.image).collect();
        let display = DisplayPass::new(&self.gpu, &output, &images, &self.overlay.image)?;
        self.shown = viewable.iter().position(|b| b.what == self.shown_what).unwrap_or(0);
        self.shown_what = viewable[self.shown].what;
        drop(viewable);
        let a = &self.args.settings;
        println!(
            "renderer: {} at {w}x{h}{}",
            a.technique.name(),
            if a.technique == Technique::Direct {
                String::new()
            } else {
                format!(", {} VPLs, pattern {}x{}, {:?} split", a.vpls, a.pattern.0, a.pattern.1, a.split)
            }
        );
        self.scenery = Some(Scenery { display, output, renderer });
        self.rebuild = false;
        self.reset_timings();
        Ok(())
    }

    /// Applies a key's action.
    pub(super) fn act(&mut self, action: Action) -> Result<()> {
        let mut next = self.args.clone();
        match action {
            Action::Direct | Action::Rsm | Action::Sii => {
                next.settings.technique = match action {
                    Action::Direct => Technique::Direct,
                    Action::Rsm => Technique::Rsm,
                    _ => Technique::Sii,
                };
                next.settings.pattern = if next.settings.technique == Technique::Direct { (1, 1) } else { self.pattern };
            }
            Action::NextPattern | Action::PrevPattern => {
                if next.settings.technique == Technique::Direct {
                    println!("the direct technique is not interleaved: press 2 (rsm) or 3 (sii) first");
                    return Ok(());
                }
                let i = PATTERNS.iter().position(|p| *p == next.settings.pattern).unwrap_or(0);
                let n = PATTERNS.len();
                next.settings.pattern = PATTERNS[if action == Action::NextPattern { (i + 1) % n } else { (i + n - 1) % n }];
            }
            Action::MoreVpls => next.settings.vpls = (next.settings.vpls * 2).min(16384),
            Action::FewerVpls => next.settings.vpls = (next.settings.vpls / 2).max(1),
            Action::NextSplit => {
                let all = SplitMethod::ALL;
                let i = all.iter().position(|&m| m == next.settings.split).unwrap_or(0);
                next.settings.split = all[(i + 1) % all.len()];
            }
            Action::NextBuffer | Action::PrevBuffer => {
                let Some(r) = self.renderer() else { return Ok(()) };
                let viewable = r.viewable();
                let n = viewable.len();
                let shown = if action == Action::NextBuffer { (self.shown + 1) % n } else { (self.shown + n - 1) % n };
                let (what, name) = (viewable[shown].what, viewable[shown].image.name.clone());
                drop(viewable);
                (self.shown, self.shown_what) = (shown, what);
                println!("showing {what} ({name})");
                return Ok(());
            }
            Action::NextLayer => {
                let Some(r) = self.renderer() else { return Ok(()) };
                let layers = r.uniforms.light_layers;
                self.layer = (self.layer + 1) % layers.max(1);
                println!("RSM layer {} of {layers}", self.layer);
                return Ok(());
            }
            Action::LightLeft | Action::LightRight | Action::LightUp | Action::LightDown => {
                const STEP: f32 = 0.05;
                let (yaw, pitch) = match action {
                    Action::LightLeft => (STEP, 0.0),
                    Action::LightRight => (-STEP, 0.0),
                    Action::LightUp => (0.0, STEP),
                    _ => (0.0, -STEP),
                };
                self.lights[0] = controls::turn_light(&self.lights[0], &self.scene.bounds, yaw, pitch);
                println!("light {}", controls::describe_light(&self.lights[0]));
                return Ok(());
            }
            Action::ToggleOverlay => {
                self.show_overlay = !self.show_overlay;
                return Ok(());
            }
            Action::ToggleVsync => {
                self.vsync = !self.vsync;
                self.swapchain_dirty = true;
                return Ok(());
            }
            Action::Capture => {
                if self.gpu.renderdoc.is_none() {
                    println!("RenderDoc is not loaded: start vplab view with --renderdoc to capture frames");
                } else {
                    self.capture_at = Some(self.next_index);
                }
                return Ok(());
            }
            Action::Screenshot => {
                self.screenshot_next = true;
                return Ok(());
            }
            Action::AutoExpose => {
                self.auto_expose = true;
                return Ok(());
            }
            Action::Help => {
                print!("{}", controls::help());
                return Ok(());
            }
            Action::Quit => return Ok(()),
        }
        // Refused settings (more sub-buffers than VPLs) are said and not applied.
        match next.check() {
            Ok(()) => {
                if next.settings.technique != Technique::Direct {
                    self.pattern = next.settings.pattern;
                }
                self.args = next;
                self.rebuild = true;
            }
            Err(e) => println!("not applied: {e}"),
        }
        Ok(())
    }

    /// Auto exposure from the last frame (as `vplab render --exposure auto`).
    pub(super) fn expose(&mut self) -> Result<()> {
        self.auto_expose = false;
        self.drain()?;
        let s = self.scenery.as_mut().expect("a frame was rendered");
        let e = s.renderer.auto_expose()?;
        self.exposure = Some(e);
        println!("exposure {e:.4} (95th percentile of direct radiance → 0.8)");
        Ok(())
    }

    pub(super) fn describe(&self) -> String {
        let a = &self.args.settings;
        match a.technique {
            Technique::Direct => "direct".into(),
            t => {
                let split = format!("{:?}", a.split).to_lowercase();
                format!("{} {} VPLs {}x{} {split} split", t.name(), a.vpls, a.pattern.0, a.pattern.1)
            }
        }
    }

    /// Writes what the window shows as screenshot-N.png, and the live
    /// timings as screenshot-N.timings.json, into `--out`.
    pub(super) fn screenshot(&mut self) -> Result<()> {
        self.drain()?;
        let s = self.scenery.as_ref().expect("a frame was rendered");
        let (w, h) = (s.output.desc.width, s.output.desc.height);
        let rgba = s.renderer.download(&[&s.output])?.remove(0);
        let rgb: Vec<u8> = rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
        std::fs::create_dir_all(&self.out).map_err(|source| Error::Write { path: self.out.clone(), source })?;
        let mut n = self.screenshots + 1;
        while self.out.join(format!("screenshot-{n}.png")).exists() {
            n += 1;
        }
        self.screenshots = n;
        let png = self.out.join(format!("screenshot-{n}.png"));
        write_png(&png, w, h, &rgb)?;
        let (t, cpu) = self.live();
        let r = &s.renderer;
        let cam = r.camera;
        let parameters = serde_json::json!({
            "source": "vplab view: medians over the last frames the viewer rendered",
            "technique": r.settings.technique.name(),
            "size": [r.settings.width, r.settings.height],
            "indirect_size": [r.settings.indirect_width, r.settings.indirect_height],
            "rsm_size": [r.settings.rsm_width, r.settings.rsm_height],
            "vpls": r.settings.vpls,
            "pattern": format!("{}x{}", r.settings.pattern.0, r.settings.pattern.1),
            "split": r.settings.split,
            "shown": { "buffer": self.shown_what, "image": r.viewable()[self.shown].image.name },
            "camera": { "eye": cam.eye.to_array(), "target": cam.target.to_array(), "yfov_deg": cam.yfov.to_degrees() },
            "exposure": r.settings.exposure,
            "vsync": self.vsync,
            "serialize_stages": r.serializes_stages(),
            "stage_timing": crate::render::stage_timing(r.serializes_stages()),
            "cpu_frame_ms": cpu,
        });
        let json = self.out.join(format!("screenshot-{n}.timings.json"));
        write_json(
            &json,
            &t.to_json(&self.gpu.info, parameters, (self.gpu.validation_errors(), self.gpu.validation_warnings())),
        )?;
        println!("wrote {} and {}", png.display(), json.display());
        Ok(())
    }
}
