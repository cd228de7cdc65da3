//! `vplab view`: the frame of `Renderer`, live in a window. Each frame the
//! renderer records its stages, then, in a second batch that alone waits
//! for the swapchain image, two more: `display` shows the chosen buffer
//! (and the timings overlay) in the offscreen `display.output`, and
//! `present` blits that into the acquired image. Frames in flight share the
//! renderer's ring: slot k's fence is waited for before slot k's acquire
//! semaphore is reused; each swapchain image has its own render-finished
//! semaphore.
//! A setting that changes images (technique, pattern, VPLs, split, the
//! window's size) rebuilds the renderer once the device is idle.
pub mod controls;
pub mod overlay;

use crate::domain::{Exposure, RenderJob, SplitMethod, Technique, ViewJob};
use crate::gpu_types::DisplayPush;
use crate::output::{write_json, write_png};
use crate::passes::display::DisplayPass;
use crate::render::{describe_device, gpu_options, prepare_scene};
use crate::renderdoc::CaptureRequest;
use crate::renderer::{Renderer, FRAMES_IN_FLIGHT};
use crate::scene::{Light, Scene};
use crate::timings::{Accumulator, Summary, Timings, TimingsAccumulator};
use crate::vk::{semaphore, Access, Gpu, Image, ImageDesc, Owned, StageSample, Surface, SwapStatus, Swapchain, Validation};
use crate::{Error, Result};
use ash::vk;
use controls::{Action, FlyCamera};
use raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, MouseButton, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{Window, WindowId};

/// The interleaving patterns P steps through.
const PATTERNS: [(u32, u32); 5] = [(1, 1), (2, 2), (2, 4), (4, 4), (8, 8)];
/// How many frames the live timings are the median of, at most.
const RECENT_FRAMES: usize = 60;
/// Frames left out of the exit summary (pipelines and caches warming up).
const SUMMARY_WARMUP: usize = 2;

/// What `run` reports when the window closes or `--frames` are done.
pub struct ViewSummary {
    pub frames: u64,
    pub validation_errors: u32,
}

/// Runs the viewer until the window closes, Escape, or `--frames`.
pub fn run(args: &ViewJob, validation: Validation) -> Result<ViewSummary> {
    if args.help_keys {
        print!("{}", controls::help());
        return Ok(ViewSummary { frames: 0, validation_errors: 0 });
    }
    if args.render.warmup.is_some() {
        return Err(Error::arg("--warmup", "vplab view has no warm-up frames (its live timings are medians of the last frames)"));
    }
    let mut render = args.render.clone();
    // The viewer has no warm-up, and runs until closed without --frames:
    // its capture frame is checked here, then left out of `render`'s check.
    render.gpu.check_capture(render.frames, |n| format!("--frames {n} are rendered"), args.renderdoc)?;
    render.gpu.renderdoc_capture = None;
    let capture_prefix = render.gpu.renderdoc_out.take().unwrap_or_else(|| render.out.join("view"));
    render.check()?;
    let script = args
        .press
        .iter()
        .map(|(f, k)| {
            controls::action_named(k)
                .map(|a| (*f, a))
                .ok_or_else(|| Error::arg("--press", format!("no key named '{k}' (vplab view --help-keys lists them)")))
        })
        .collect::<Result<Vec<_>>>()?;
    let (scene, light, camera) = prepare_scene(&args.render, false)?;
    let event_loop = EventLoop::new().map_err(|e| {
        Error::Unsupported(format!(
            "vplab view needs a display, and none could be opened ({e}); set DISPLAY or WAYLAND_DISPLAY, or run it under xvfb-run"
        ))
    })?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let mut app = App {
        args: ViewJob { render, ..args.clone() },
        capture_at: args.render.gpu.renderdoc_capture,
        capture_prefix,
        validation,
        script,
        start: Some((scene, light, camera)),
        viewer: None,
        error: None,
    };
    event_loop.run_app(&mut app).map_err(|e| Error::Device(format!("the window's event loop failed: {e}")))?;
    if let Some(e) = app.error {
        return Err(e);
    }
    let viewer = app.viewer.ok_or_else(|| Error::Device("the window system never let the viewer start".into()))?;
    viewer.finish()
}

struct App {
    args: ViewJob,
    capture_at: Option<u32>,
    capture_prefix: PathBuf,
    validation: Validation,
    script: Vec<(u32, Action)>,
    start: Option<(Scene, Light, crate::scene::Camera)>,
    viewer: Option<Viewer>,
    error: Option<Error>,
}

impl App {
    fn fail(&mut self, event_loop: &ActiveEventLoop, e: Error) {
        self.error.get_or_insert(e);
        event_loop.exit();
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        let Some(start) = self.start.take() else { return };
        let capture = (self.capture_at, self.capture_prefix.clone());
        match Viewer::new(event_loop, &self.args, self.validation, std::mem::take(&mut self.script), start, capture) {
            Ok(v) => self.viewer = Some(v),
            Err(e) => self.fail(event_loop, e),
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(v) = self.viewer.as_mut() else { return };
        let result = match event {
            WindowEvent::CloseRequested => {
                event_loop.exit();
                Ok(())
            }
            WindowEvent::Resized(size) => {
                v.swapchain_dirty = true;
                println!("window resized to {}x{}", size.width, size.height);
                Ok(())
            }
            WindowEvent::ModifiersChanged(m) => {
                v.shift = m.state().shift_key();
                Ok(())
            }
            WindowEvent::KeyboardInput { event, .. } => {
                let PhysicalKey::Code(code) = event.physical_key else { return };
                if matches!(code, KeyCode::KeyW | KeyCode::KeyA | KeyCode::KeyS | KeyCode::KeyD | KeyCode::KeyQ | KeyCode::KeyE) {
                    v.held.retain(|k| *k != code);
                    if event.state == ElementState::Pressed {
                        v.held.push(code);
                    }
                    Ok(())
                } else if event.state == ElementState::Pressed && !event.repeat {
                    match controls::action_for(code, v.shift) {
                        Some(Action::Quit) => {
                            event_loop.exit();
                            Ok(())
                        }
                        Some(a) => v.act(a),
                        None => Ok(()),
                    }
                } else {
                    Ok(())
                }
            }
            WindowEvent::MouseInput { state, button: MouseButton::Left | MouseButton::Right, .. } => {
                v.dragging = state == ElementState::Pressed;
                Ok(())
            }
            WindowEvent::CursorMoved { position, .. } => {
                if let (true, Some((x, y))) = (v.dragging, v.cursor) {
                    v.fly.look(position.x - x, position.y - y);
                }
                v.cursor = Some((position.x, position.y));
                Ok(())
            }
            WindowEvent::RedrawRequested => v.frame().map(|done| {
                if done {
                    event_loop.exit();
                }
            }),
            _ => Ok(()),
        };
        if let Err(e) = result {
            self.fail(event_loop, e);
        }
    }

    fn about_to_wait(&mut self, _event_loop: &ActiveEventLoop) {
        if let Some(v) = &self.viewer {
            v.window.request_redraw();
        }
    }
}

impl Drop for Viewer {
    fn drop(&mut self) {
        // On every way out (an error included) nothing may still use the
        // swapchain, its semaphores or the images when they are destroyed.
        let _ = self.gpu.wait_idle();
    }
}

/// The renderer and what shows its buffers; rebuilt together.
struct Scenery {
    display: DisplayPass,
    output: Image,
    renderer: Renderer,
}

struct Viewer {
    scenery: Option<Scenery>,
    swapchain: Option<Swapchain>,
    /// Signalled by the acquire of each frame slot's image.
    acquired: Vec<Owned<vk::Semaphore>>,
    overlay: overlay::Overlay,
    show_overlay: bool,
    surface: Surface,
    gpu: Arc<Gpu>,
    /// The render options as the keys have changed them.
    args: RenderJob,
    /// The pattern rsm and sii use (direct is never interleaved).
    pattern: (u32, u32),
    out: PathBuf,
    vsync: bool,
    scene: Scene,
    light: Light,
    fly: FlyCamera,
    exposure: Option<f32>,
    auto_expose: bool,
    shown: usize,
    shown_what: &'static str,
    layer: u32,
    held: Vec<KeyCode>,
    shift: bool,
    dragging: bool,
    cursor: Option<(f64, f64)>,
    /// Frames presented so far: the next frame's index.
    next_index: u64,
    /// Set once `--frames` are presented: later redraws render nothing.
    done: bool,
    frame_limit: Option<u32>,
    script: Vec<(u32, Action)>,
    resizes: Vec<(u32, (u32, u32))>,
    /// The last `RECENT_FRAMES` frames' stages and CPU frame times (the
    /// live timings), and every frame's since the last reset but the first
    /// `SUMMARY_WARMUP` (the exit summary), accumulated in bounded memory
    /// however long the window stays open.
    recent: VecDeque<Vec<StageSample>>,
    frames_since_reset: usize,
    summary: TimingsAccumulator,
    presents: VecDeque<Instant>,
    cpu_recent: VecDeque<f64>,
    cpu_since_reset: usize,
    cpu_summary: Accumulator,
    last_frame: Instant,
    last_print: Instant,
    started: Instant,
    swapchain_dirty: bool,
    rebuild: bool,
    /// The frame index RenderDoc captures next.
    capture_at: Option<u64>,
    /// Captures are PREFIX_frameN_capture.rdc (`--renderdoc-out`, else OUT/view).
    capture_prefix: PathBuf,
    screenshot_next: bool,
    screenshots: u32,
    // Last: the surface and swapchain above are destroyed before the window.
    window: Arc<Window>,
}

impl Viewer {
    fn new(
        event_loop: &ActiveEventLoop,
        args: &ViewJob,
        validation: Validation,
        script: Vec<(u32, Action)>,
        (scene, light, camera): (Scene, Light, crate::scene::Camera),
        (capture_at, capture_prefix): (Option<u32>, PathBuf),
    ) -> Result<Viewer> {
        let r = &args.render;
        let attributes = Window::default_attributes()
            .with_title("vplab view")
            .with_inner_size(PhysicalSize::new(r.settings.width, r.settings.height));
        let window =
            Arc::new(event_loop.create_window(attributes).map_err(|e| Error::Device(format!("cannot open a window: {e}")))?);
        let display = event_loop.display_handle().map_err(|e| Error::Device(format!("no display handle: {e}")))?.as_raw();
        let surface_extensions = ash_window::enumerate_required_extensions(display)?;
        let mut options = gpu_options(&r.gpu, validation);
        options.surface_extensions = surface_extensions;
        options.renderdoc = args.renderdoc || capture_at.is_some();
        let gpu = Gpu::new(&options)?;
        println!("{}", describe_device(&gpu.info));
        if let Some(rd) = &gpu.renderdoc {
            let (a, b, c) = rd.version;
            println!("RenderDoc {a}.{b}.{c} loaded from {}: C captures the next frame", rd.library);
        }
        let handle = window.window_handle().map_err(|e| Error::Device(format!("no window handle: {e}")))?.as_raw();
        let surface = Surface::new(&gpu, display, handle)?;
        let acquired =
            (0..FRAMES_IN_FLIGHT).map(|i| semaphore(&gpu, &format!("window.acquired[{i}]"))).collect::<Result<Vec<_>>>()?;
        let fly = FlyCamera::new(&camera, &scene.bounds);
        println!("{}", controls::help());
        let now = Instant::now();
        let mut overlay = overlay::Overlay::new(&gpu, FRAMES_IN_FLIGHT)?;
        overlay.set("vplab view", "(timings after the first second)", &Timings::from_frames(&[], 0));
        Ok(Viewer {
            overlay,
            show_overlay: true,
            scenery: None,
            swapchain: None,
            acquired,
            surface,
            gpu,
            args: r.clone(),
            pattern: r.settings.pattern,
            out: r.out.clone(),
            vsync: args.vsync,
            scene,
            light,
            fly,
            exposure: if let Exposure::Fixed(e) = r.exposure { Some(e) } else { None },
            auto_expose: r.exposure == Exposure::Auto,
            shown: 0,
            shown_what: "final image",
            layer: 0,
            held: Vec::new(),
            shift: false,
            dragging: false,
            cursor: None,
            next_index: 0,
            done: false,
            frame_limit: r.frames,
            script,
            resizes: args.resize.clone(),
            recent: VecDeque::new(),
            frames_since_reset: 0,
            summary: TimingsAccumulator::new(0),
            presents: VecDeque::new(),
            cpu_recent: VecDeque::new(),
            cpu_since_reset: 0,
            cpu_summary: Accumulator::default(),
            last_frame: now,
            last_print: now,
            started: now,
            swapchain_dirty: true,
            rebuild: true,
            capture_at: capture_at.map(u64::from),
            capture_prefix,
            screenshot_next: false,
            screenshots: 0,
            window,
        })
    }

    /// The renderer, once the first frame has built it.
    fn renderer(&self) -> Option<&Renderer> {
        self.scenery.as_ref().map(|s| &s.renderer)
    }

    /// Waits for every frame in flight, keeping what they measured.
    fn drain(&mut self) -> Result<()> {
        if let Some(s) = self.scenery.as_mut() {
            for m in s.renderer.finish_frames()? {
                self.keep(m.stages);
            }
        }
        self.gpu.wait_idle()
    }

    fn keep(&mut self, stages: Vec<StageSample>) {
        if self.frames_since_reset >= SUMMARY_WARMUP {
            self.summary.push(&stages, None);
        }
        self.frames_since_reset += 1;
        if self.recent.len() == RECENT_FRAMES {
            self.recent.pop_front();
        }
        self.recent.push_back(stages);
    }

    /// Recreates the swapchain for the window's size; false while the
    /// window has no area (minimised).
    fn recreate_swapchain(&mut self) -> Result<bool> {
        let size = self.window.inner_size();
        if size.width == 0 || size.height == 0 {
            return Ok(false);
        }
        self.drain()?;
        let wanted = vk::Extent2D { width: size.width, height: size.height };
        let old = self.swapchain.take();
        let swapchain = Swapchain::new(&self.gpu, &self.surface, wanted, self.vsync, old.as_ref())?;
        drop(old);
        println!(
            "swapchain {}x{}, {} images, {:?}, {:?} (vsync {})",
            swapchain.extent.width,
            swapchain.extent.height,
            swapchain.images.len(),
            swapchain.format,
            swapchain.present_mode,
            if self.vsync { "on" } else { "off" }
        );
        if (swapchain.extent.width, swapchain.extent.height) != (self.args.settings.width, self.args.settings.height) {
            (self.args.settings.width, self.args.settings.height) = (swapchain.extent.width, swapchain.extent.height);
            self.rebuild = true;
        }
        self.swapchain = Some(swapchain);
        self.swapchain_dirty = false;
        self.reset_timings();
        Ok(true)
    }

    /// Timings are per setting and swapchain: frames of another technique
    /// have other stages, and vsync on and off are not one distribution.
    fn reset_timings(&mut self) {
        self.recent.clear();
        self.frames_since_reset = 0;
        self.summary = TimingsAccumulator::new(0);
        self.cpu_recent.clear();
        self.cpu_since_reset = 0;
        self.cpu_summary = Accumulator::default();
        self.presents.clear();
    }

    /// Builds the renderer and display for the current options.
    fn build(&mut self) -> Result<()> {
        self.drain()?;
        self.scenery = None;
        let mut settings = self.args.settings();
        settings.exposure = self.exposure.unwrap_or(1.0);
        let renderer = Renderer::new(&self.gpu, self.scene.clone(), self.light, self.fly.camera(), settings)?;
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
    fn act(&mut self, action: Action) -> Result<()> {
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
                next.settings.split =
                    if next.settings.split == SplitMethod::Direct { SplitMethod::Remap } else { SplitMethod::Direct }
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
                self.light = controls::turn_light(&self.light, &self.scene.bounds, yaw, pitch);
                println!("light {}", controls::describe_light(&self.light));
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

    /// Renders and presents one frame; true when `--frames` are done.
    fn frame(&mut self) -> Result<bool> {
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
        s.renderer.set_view(self.fly.camera(), self.light);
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

    /// Auto exposure from the last frame (as `vplab render --exposure auto`).
    fn expose(&mut self) -> Result<()> {
        self.auto_expose = false;
        self.drain()?;
        let s = self.scenery.as_mut().expect("a frame was rendered");
        let e = s.renderer.auto_expose()?;
        self.exposure = Some(e);
        println!("exposure {e:.4} (95th percentile of direct radiance → 0.8)");
        Ok(())
    }

    /// Medians of each stage over the last frames, and the CPU frame rate.
    fn live(&self) -> (Timings, Option<Summary>) {
        let frames: Vec<Vec<StageSample>> = self.recent.iter().cloned().collect();
        let cpu: Vec<f64> = self.cpu_recent.iter().copied().collect();
        (Timings::from_frames(&frames, 0), Summary::of(&cpu))
    }

    fn describe(&self) -> String {
        let a = &self.args.settings;
        match a.technique {
            Technique::Direct => "direct".into(),
            t => {
                let split = format!("{:?}", a.split).to_lowercase();
                format!("{} {} VPLs {}x{} {split} split", t.name(), a.vpls, a.pattern.0, a.pattern.1)
            }
        }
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
            t.indirect_ms.map(|i| format!(", indirect {:.2} ms", i.median)).unwrap_or_default(),
            stages.join(", ")
        );
        let heading = format!("{} — {}", self.describe(), self.shown_what);
        let summary = format!(
            "{fps:.2} fps, GPU frame {:.2} ms{} (medians of {})",
            frame.median,
            t.indirect_ms.map(|i| format!(", indirect {:.2} ms", i.median)).unwrap_or_default(),
            t.frames
        );
        self.overlay.set(&heading, &summary, &t);
        self.window.set_title(&format!(
            "vplab view — {} — {} — {fps:.1} fps, GPU {:.1} ms{} — {}",
            self.describe(),
            self.shown_what,
            frame.median,
            t.indirect_ms.map(|i| format!(" (indirect {:.1})", i.median)).unwrap_or_default(),
            stages.join(" ")
        ));
    }

    /// Writes what the window shows as screenshot-N.png, and the live
    /// timings as screenshot-N.timings.json, into `--out`.
    fn screenshot(&mut self) -> Result<()> {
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

    /// Waits for the last frames and prints the run's summary.
    fn finish(mut self) -> Result<ViewSummary> {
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

/// The `present` stage: the swapchain image to TRANSFER_DST (its old
/// contents discarded), the display output blitted into it (the blit
/// converts RGBA to the swapchain's BGRA), then to PRESENT_SRC.
fn record_present(gpu: &Gpu, cb: vk::CommandBuffer, output: &Image, target: vk::Image, extent: vk::Extent2D) {
    use vk::{AccessFlags as A, ImageLayout as L, PipelineStageFlags as S};
    let range = vk::ImageSubresourceRange {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        base_mip_level: 0,
        level_count: 1,
        base_array_layer: 0,
        layer_count: 1,
    };
    let barrier = |from: L, to: L, src: A, dst: A| {
        vk::ImageMemoryBarrier::default()
            .image(target)
            .subresource_range(range)
            .old_layout(from)
            .new_layout(to)
            .src_access_mask(src)
            .dst_access_mask(dst)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
    };
    let layers = vk::ImageSubresourceLayers {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        mip_level: 0,
        base_array_layer: 0,
        layer_count: 1,
    };
    let (w, h) = (output.desc.width.min(extent.width) as i32, output.desc.height.min(extent.height) as i32);
    let corners = [vk::Offset3D { x: 0, y: 0, z: 0 }, vk::Offset3D { x: w, y: h, z: 1 }];
    let blit = vk::ImageBlit::default().src_subresource(layers).src_offsets(corners).dst_subresource(layers).dst_offsets(corners);
    // SAFETY: `cb` is recording outside a render pass; the acquire
    // semaphore is waited for at TRANSFER, the first barrier's source stage.
    unsafe {
        let to_dst = [barrier(L::UNDEFINED, L::TRANSFER_DST_OPTIMAL, A::empty(), A::TRANSFER_WRITE)];
        gpu.device.cmd_pipeline_barrier(cb, S::TRANSFER, S::TRANSFER, vk::DependencyFlags::empty(), &[], &[], &to_dst);
        gpu.device.cmd_blit_image(
            cb,
            output.handle,
            L::TRANSFER_SRC_OPTIMAL,
            target,
            L::TRANSFER_DST_OPTIMAL,
            &[blit],
            vk::Filter::NEAREST,
        );
        let to_present = [barrier(L::TRANSFER_DST_OPTIMAL, L::PRESENT_SRC_KHR, A::TRANSFER_WRITE, A::empty())];
        gpu.device.cmd_pipeline_barrier(cb, S::TRANSFER, S::BOTTOM_OF_PIPE, vk::DependencyFlags::empty(), &[], &[], &to_present);
    }
}
