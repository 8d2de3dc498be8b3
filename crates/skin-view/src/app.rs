//! The window and its events (winit): mouse and keys go to [`Controls`], a script's steps go
//! through the same calls, every redraw is a frame of the [`Presenter`], the title shows fps and
//! per-pass GPU times. A minimised, zero-size or hidden window presents nothing and waits for
//! events (the loop stays alive).

use std::time::{Duration, Instant};

use glam::Vec3;
use skin_render::scene::{Camera, Light};
use skin_vk::vk;
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, KeyEvent, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

use crate::controls::{action_for_key, Controls};
use crate::presenter::{FrameResult, Presenter};
use crate::script::Step;
use crate::title::{timings_text, title, FpsCounter};
use crate::{ViewError, ViewOptions, ViewReport};

/// How often the title is rewritten.
const TITLE_INTERVAL: Duration = Duration::from_millis(250);
/// Loop turns of a scripted minimise are this far apart.
const PAUSED_TURN: Duration = Duration::from_millis(20);

#[derive(Default)]
struct Mouse {
    left: bool,
    right: bool,
    last: Option<(f64, f64)>,
}

pub(crate) struct App {
    options: ViewOptions,
    window: Option<Window>,
    presenter: Option<Presenter>,
    controls: Option<Controls>,
    pub error: Option<ViewError>,
    fps: FpsCounter,
    last_title: Option<Instant>,
    mouse: Mouse,
    /// The window system says the window is hidden.
    occluded: bool,
    /// Loop turns left of a script's minimise.
    minimised_turns: u32,
    /// A script's unannounced resize: ignore the window's resize notices until it has this size.
    unannounced: Option<PhysicalSize<u32>>,
    /// The frame index whose script steps were applied.
    steps_applied: Option<u64>,
    /// The last status message printed.
    printed_status: Option<String>,
    pub report: ViewReport,
    pub screenshot: Option<(u32, u32, Vec<f32>)>,
}

impl App {
    pub fn new(options: ViewOptions) -> App {
        App {
            options,
            window: None,
            presenter: None,
            controls: None,
            error: None,
            fps: FpsCounter::default(),
            last_title: None,
            mouse: Mouse::default(),
            occluded: false,
            minimised_turns: 0,
            unannounced: None,
            steps_applied: None,
            printed_status: None,
            report: ViewReport::default(),
            screenshot: None,
        }
    }

    /// Destroy the Vulkan side (checking it), then the window.
    pub fn finish(&mut self) -> Result<(), ViewError> {
        let result = match self.presenter.take() {
            Some(p) => {
                self.report.swapchain = p.stats;
                p.finish()
            }
            None => Ok(()),
        };
        self.window = None;
        result
    }

    fn fail(&mut self, event_loop: &ActiveEventLoop, e: ViewError) {
        if self.error.is_none() {
            self.error = Some(e);
        }
        event_loop.exit();
    }

    fn start(&mut self, event_loop: &ActiveEventLoop) -> Result<(), ViewError> {
        let cam = &self.options.scene.camera;
        let attributes = Window::default_attributes()
            .with_title("skin view: loading")
            .with_inner_size(PhysicalSize::new(cam.width, cam.height));
        let window = event_loop
            .create_window(attributes)
            .map_err(|e| ViewError::Window(format!("cannot open a window: {e}")))?;
        let presenter = Presenter::new(&window, &self.options.scene, &self.options.device)?;
        println!("{}", presenter.describe());
        self.controls = Some(Controls::new(&presenter.renderer));
        self.presenter = Some(presenter);
        self.window = Some(window);
        Ok(())
    }

    /// The window's size as the presenter sees it: zero while minimised, hidden or scripted so.
    fn window_extent(&self) -> vk::Extent2D {
        let Some(window) = &self.window else {
            return vk::Extent2D::default();
        };
        let hidden =
            self.occluded || self.minimised_turns > 0 || window.is_minimized() == Some(true);
        if hidden {
            return vk::Extent2D::default();
        }
        let size = window.inner_size();
        vk::Extent2D {
            width: size.width,
            height: size.height,
        }
    }

    fn redraw(&mut self, event_loop: &ActiveEventLoop) -> Result<(), ViewError> {
        let frame = self.report.presented;
        if self.steps_applied != Some(frame) {
            self.steps_applied = Some(frame);
            let steps: Vec<Step> = match &self.options.script {
                Some(s) => s.at(frame).cloned().collect(),
                None => Vec::new(),
            };
            for step in &steps {
                self.apply_step(step)?;
            }
        }
        let (Some(presenter), Some(controls)) = (self.presenter.as_mut(), self.controls.as_mut())
        else {
            return Ok(());
        };
        if controls.quit {
            event_loop.exit();
            return Ok(());
        }
        // Copy the fields the frame needs before `window_extent` borrows `self` again.
        let last = self.options.frames.is_some_and(|n| frame + 1 == n);
        let want_shot = last && self.options.screenshot.is_some();
        let (ctx, renderer) = presenter.renderer_mut();
        controls.apply(ctx, renderer)?;
        let extent = self.window_extent();
        let (Some(presenter), Some(controls)) = (self.presenter.as_mut(), self.controls.as_ref())
        else {
            return Ok(());
        };
        let mut shot = None;
        let result = presenter.frame(extent, want_shot.then_some(&mut shot))?;
        match result {
            FrameResult::Presented { index, extent } => {
                let now = Instant::now();
                self.fps.presented(now);
                self.report.presented += 1;
                self.report.final_extent = Some((extent.width, extent.height));
                if self.options.frames.is_some() {
                    let timings = presenter
                        .renderer
                        .last_completed_timings()
                        .map(timings_text)
                        .unwrap_or_else(|| "GPU times not yet available".into());
                    println!(
                        "frame {index}: {}x{} {}; {timings}",
                        extent.width,
                        extent.height,
                        controls.display().source
                    );
                }
                if shot.is_some() {
                    self.screenshot = shot;
                }
                if last {
                    event_loop.exit();
                }
            }
            FrameResult::Skipped => self.report.skipped += 1,
            FrameResult::Paused => {
                self.report.paused_turns += 1;
                self.minimised_turns = self.minimised_turns.saturating_sub(1);
            }
        }
        if controls.status != self.printed_status {
            if let Some(status) = &controls.status {
                println!("{status}");
            }
            self.printed_status = controls.status.clone();
        }
        let due = self
            .last_title
            .is_none_or(|t| t.elapsed() >= TITLE_INTERVAL);
        if let (true, Some(window)) = (due, &self.window) {
            window.set_title(&title(controls, &presenter.renderer, self.fps.fps()));
            self.last_title = Some(Instant::now());
        }
        Ok(())
    }

    /// A script step, through the same calls as the mouse and keys.
    fn apply_step(&mut self, step: &Step) -> Result<(), ViewError> {
        let (Some(presenter), Some(controls), Some(window)) = (
            self.presenter.as_ref(),
            self.controls.as_mut(),
            self.window.as_ref(),
        ) else {
            return Ok(());
        };
        if let Some([dx, dy]) = step.drag {
            controls.drag_camera(dx, dy);
        }
        if let Some(z) = step.zoom {
            controls.zoom(z);
        }
        if let Some([dx, dy]) = step.light_drag {
            controls.drag_light(dx, dy);
        }
        for &action in &step.actions {
            controls.act(action, &presenter.renderer);
        }
        if let Some(c) = &step.camera {
            let base = controls.camera().clone();
            controls.set_camera(Camera {
                position: c.position,
                target: c.target,
                up: c.up.unwrap_or(base.up),
                fov_y_deg: c.fov_y_deg.unwrap_or(base.fov_y_deg),
                ..base
            });
        }
        if let Some(l) = &step.key_light {
            let light = match (controls.lights().first(), l.position, l.direction) {
                (Some(Light::Point { intensity, .. }), Some(p), None) => Light::Point {
                    position: p,
                    intensity: *intensity,
                },
                (Some(Light::Directional { irradiance, .. }), None, Some(d)) => {
                    Light::Directional {
                        direction: Vec3::from(d).normalize_or(Vec3::NEG_Y).into(),
                        irradiance: *irradiance,
                    }
                }
                (first, ..) => {
                    return Err(ViewError::Script(format!(
                        "frame {}: key_light gives a {} but the key light is {}",
                        step.frame,
                        if l.position.is_some() {
                            "position"
                        } else {
                            "direction"
                        },
                        match first {
                            Some(Light::Point { .. }) => "a point light",
                            Some(Light::Directional { .. }) => "a directional light",
                            None => "missing (the scene has no lights)",
                        }
                    )))
                }
            };
            controls.set_key_light(light);
        }
        for (size, unannounced) in [(step.resize, false), (step.resize_unannounced, true)] {
            let Some([w, h]) = size else { continue };
            let size = PhysicalSize::new(w, h);
            if unannounced {
                self.unannounced = Some(size);
            }
            let _ = window.request_inner_size(size);
            println!(
                "script: frame {}: resize to {w}x{h}{}",
                step.frame,
                if unannounced { " (unannounced)" } else { "" }
            );
        }
        if let Some(turns) = step.minimise {
            self.minimised_turns = turns;
            println!(
                "script: frame {}: minimised for {turns} loop turns",
                step.frame
            );
        }
        Ok(())
    }

    fn key(&mut self, event: &KeyEvent) {
        if event.state != ElementState::Pressed {
            return;
        }
        let name = match &event.logical_key {
            Key::Character(s) => s.to_string(),
            Key::Named(n) => match n {
                NamedKey::ArrowLeft => "arrowleft".into(),
                NamedKey::ArrowRight => "arrowright".into(),
                NamedKey::ArrowUp => "arrowup".into(),
                NamedKey::ArrowDown => "arrowdown".into(),
                NamedKey::Escape => "escape".into(),
                _ => return,
            },
            _ => return,
        };
        let (Some(action), Some(presenter), Some(controls)) = (
            action_for_key(&name),
            self.presenter.as_ref(),
            self.controls.as_mut(),
        ) else {
            return;
        };
        controls.act(action, &presenter.renderer);
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_some() || self.error.is_some() {
            return;
        }
        if let Err(e) = self.start(event_loop) {
            self.fail(event_loop, e);
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                if let Some(want) = self.unannounced {
                    // The script wants the swapchain, not this notice, to find the new size.
                    if size == want {
                        self.unannounced = None;
                    }
                    return;
                }
                if let Some(p) = self.presenter.as_mut() {
                    p.resized();
                }
            }
            WindowEvent::Occluded(hidden) => self.occluded = hidden,
            WindowEvent::KeyboardInput { event, .. } => self.key(&event),
            WindowEvent::MouseInput { state, button, .. } => {
                let down = state == ElementState::Pressed;
                match button {
                    MouseButton::Left => self.mouse.left = down,
                    MouseButton::Right => self.mouse.right = down,
                    _ => {}
                }
            }
            WindowEvent::CursorMoved { position, .. } => {
                let (x, y) = (position.x, position.y);
                if let (Some((lx, ly)), Some(c)) = (self.mouse.last, self.controls.as_mut()) {
                    let (dx, dy) = ((x - lx) as f32, (y - ly) as f32);
                    if self.mouse.left {
                        c.drag_camera(dx, dy);
                    } else if self.mouse.right {
                        c.drag_light(dx, dy);
                    }
                }
                self.mouse.last = Some((x, y));
            }
            WindowEvent::CursorLeft { .. } => self.mouse.last = None,
            WindowEvent::MouseWheel { delta, .. } => {
                let notches = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => (p.y / 40.0) as f32,
                };
                if let Some(c) = self.controls.as_mut() {
                    c.zoom(notches);
                }
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.redraw(event_loop) {
                    self.fail(event_loop, e);
                }
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        let Some(window) = &self.window else { return };
        if self.minimised_turns > 0 {
            // A scripted minimise: keep turning the loop, slowly, without presenting.
            event_loop.set_control_flow(ControlFlow::WaitUntil(Instant::now() + PAUSED_TURN));
            window.request_redraw();
        } else if self.window_extent().width == 0 {
            // Really minimised or hidden: sleep until the window system says something.
            event_loop.set_control_flow(ControlFlow::Wait);
        } else {
            event_loop.set_control_flow(ControlFlow::Poll);
            window.request_redraw();
        }
    }
}
