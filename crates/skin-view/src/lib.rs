//! skin-view: the skin renderer in a window (`skin view`). winit opens the window, ash-window
//! makes its Vulkan surface, and every frame is recorded into an acquired swapchain image by
//! `skin_render::renderer::Renderer::record`, the same path an engine or the C ABI uses, with a
//! display pass (exposure, tone curve, the image shown) in the frame graph. See `README.md`.
//!
//! - [`presenter`]: context, surface, swapchain, frames in flight, recreation.
//! - [`app`]: the window, its events, the frame loop, the title.
//! - [`controls`]: what the mouse and keys change (unit-tested, no window).
//! - [`script`]: scripted runs (`--script`), through the same calls as the mouse and keys.
//! - [`screenshot`]: the last presented image read back and written (`--screenshot`).
//! - [`title`]: fps and per-pass GPU times.

use std::path::PathBuf;

use skin_render::Scene;
use winit::event_loop::EventLoop;

mod app;
pub mod controls;
pub mod presenter;
pub mod screenshot;
pub mod script;
pub mod title;

pub use presenter::{DeviceOptions, SwapchainStats};
pub use script::Script;

/// What can stop the viewer; each names its cause.
#[derive(Debug, thiserror::Error)]
pub enum ViewError {
    #[error("{0}")]
    Window(String),
    #[error(transparent)]
    Vk(#[from] skin_vk::VkError),
    #[error(transparent)]
    Render(#[from] skin_render::renderer::RenderError),
    #[error(transparent)]
    Graph(#[from] skin_graph::GraphError),
    #[error(transparent)]
    Exec(#[from] skin_graph::ExecError),
    #[error(transparent)]
    Io(#[from] skin_io::IoError),
    #[error("screenshot: {0}")]
    Screenshot(String),
    #[error("script: {0}")]
    Script(String),
}

/// A viewer run.
pub struct ViewOptions {
    /// The scene; the window opens at its camera's width x height.
    pub scene: Scene,
    pub device: DeviceOptions,
    /// Present this many frames, then exit (a scripted run); `None`: until the window closes.
    pub frames: Option<u64>,
    /// Write the last presented frame here (`.exr` or `.png`; needs `frames`).
    pub screenshot: Option<PathBuf>,
    pub script: Option<Script>,
}

/// What a run did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ViewReport {
    pub presented: u64,
    /// Frames not presented because the swapchain was out of date.
    pub skipped: u64,
    /// Loop turns with nothing to present to (a minimised window).
    pub paused_turns: u64,
    pub swapchain: SwapchainStats,
    /// The size of the last presented frame.
    pub final_extent: Option<(u32, u32)>,
}

/// Open the window and run until it closes (or `frames` were presented); then destroy
/// everything, checking that the device saw no validation message and nothing leaked.
pub fn run(options: ViewOptions) -> Result<ViewReport, ViewError> {
    if options.screenshot.is_some() && options.frames.is_none() {
        return Err(ViewError::Screenshot(
            "--screenshot needs --frames N (the screenshot is of the last frame)".into(),
        ));
    }
    if let Some(path) = &options.screenshot {
        screenshot::check_path(path)?;
    }
    if let (Some(script), Some(n)) = (&options.script, options.frames) {
        if let Some(last) = script.last_frame().filter(|&l| l >= n) {
            return Err(ViewError::Script(format!(
                "a step at frame {last} never runs: --frames {n} presents frames 0..={}",
                n.saturating_sub(1)
            )));
        }
    }
    if std::env::var_os("DISPLAY").is_none_or(|d| d.is_empty()) {
        return Err(ViewError::Window(
            "cannot open a window: DISPLAY is not set (no X11 display; run under a desktop \
             session or `xvfb-run`)"
                .into(),
        ));
    }
    let event_loop = EventLoop::new()
        .map_err(|e| ViewError::Window(format!("cannot connect to the display: {e}")))?;
    let screenshot_path = options.screenshot.clone();
    let mut app = app::App::new(options);
    let ran = event_loop.run_app(&mut app);
    // Write what was captured before tearing down (a teardown failure still fails the run).
    let written = match (&screenshot_path, app.screenshot.take(), app.error.is_none()) {
        (Some(path), Some((w, h, rgba)), true) => {
            screenshot::write(path, w, h, &rgba).map(|()| println!("wrote {}", path.display()))
        }
        (Some(_), None, true) => Err(ViewError::Screenshot(
            "the run ended before its last frame was presented".into(),
        )),
        _ => Ok(()),
    };
    let finished = app.finish();
    if let Some(e) = app.error.take() {
        return Err(e);
    }
    ran.map_err(|e| ViewError::Window(format!("event loop: {e}")))?;
    written?;
    finished?;
    Ok(app.report)
}
