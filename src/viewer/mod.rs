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
//!
//! This file: `run`, the winit event loop (`App`) and the `Viewer` it
//! drives, opened with its window and device. `frame.rs`: each frame
//! (acquire, record, submit, present) and its timings. `actions.rs`: what a
//! key changes (settings, then the renderer is rebuilt; buffer, layer,
//! light, exposure, screenshots, captures). `present.rs`: the swapchain
//! and the `present` stage. `controls.rs`: keys and the fly camera.
//! `overlay.rs`: the timings overlay.
mod actions;
pub mod controls;
mod frame;
pub mod overlay;
mod present;

use crate::domain::{Exposure, RenderJob, ViewJob};
use crate::passes::display::DisplayPass;
use crate::render::{describe_device, gpu_options, prepare_scene};
use crate::renderer::{Renderer, FRAMES_IN_FLIGHT};
use crate::scene::{Light, Scene};
use crate::timings::{Accumulator, Timings, TimingsAccumulator};
use crate::vk::{semaphore, Gpu, Image, Owned, StageSample, Surface, Swapchain, Validation};
use crate::{Error, Result};
use ash::vk;
use controls::{Action, FlyCamera};
use raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, MouseButton, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{Window, WindowId};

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
    if args.render.settings.technique == crate::domain::Technique::Groundtruth {
        return Err(Error::Unsupported(
            "vplab view does not show the ground truth (its samples accumulate for one fixed view): render it with vplab render --technique groundtruth".into(),
        ));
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
    let staged = prepare_scene(&args.render, false)?;
    let (scene, lights, camera) = (staged.scene, staged.lights, staged.camera);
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
        start: Some((scene, lights, camera)),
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
    start: Option<(Scene, Vec<Light>, crate::scene::Camera)>,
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
    /// The frame's lights; the light keys turn the first.
    lights: Vec<Light>,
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
        (scene, lights, camera): (Scene, Vec<Light>, crate::scene::Camera),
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
            lights,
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
}
