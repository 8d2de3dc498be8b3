//! The Vulkan side of the viewer: a context with what presenting needs, the window's surface and
//! swapchain, a ring of command buffers and fences, and the renderer. A frame is what an engine
//! does (`crates/skin-render/README.md`, "One frame of an engine"): wait for the slot's fence,
//! acquire an image, [`Renderer::record`] into it (the same record-into-an-image path as the C
//! ABI), submit waiting on the acquire semaphore and signalling the present semaphore, present.
//! A resize, an out-of-date or a suboptimal swapchain recreates it before the next frame; a
//! zero-size (minimised) window presents nothing.

use std::ffi::CStr;

use skin_render::renderer::{FrameTarget, ImageState, Renderer, RendererOptions};
use skin_render::Scene;
use skin_vk::{
    vk, Acquired, Context, ContextDesc, DeviceSelector, ExtraExtensions, FrameRing, Presented,
    Surface, Swapchain, SwapchainDesc, Validation,
};
use winit::raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use winit::window::Window;

use crate::screenshot::{borrowed_image, ScreenshotBuffer};
use crate::ViewError;

/// Frames in flight (renderer slots, command buffers, acquire semaphores).
pub const FRAMES_IN_FLIGHT: usize = 2;

/// Why the swapchain is to be made again (any of them may say so before it is).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Recreate {
    /// The window system said the window changed size.
    pub resized: bool,
    /// Acquire or present said the swapchain no longer fits the surface.
    pub out_of_date: bool,
    /// It still works but no longer matches the surface.
    pub suboptimal: bool,
}

impl Recreate {
    fn any(&self) -> bool {
        self.resized || self.out_of_date || self.suboptimal
    }
}

/// What the swapchain went through: how often it was made, and how many recreations each
/// signal asked for (a resize is usually seen twice: the window's notice and a suboptimal or
/// out-of-date swapchain).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SwapchainStats {
    pub created: u32,
    pub recreated: u32,
    pub resized: u32,
    pub out_of_date: u32,
    pub suboptimal: u32,
}

/// What one call of [`Presenter::frame`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameResult {
    /// Frame `index` was presented at `extent`.
    Presented { index: u64, extent: vk::Extent2D },
    /// Nothing was presented: the swapchain was out of date (it is recreated next time).
    Skipped,
    /// The surface has no area (a minimised window): nothing to present to.
    Paused,
}

/// What a frame does before it records.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Setup {
    /// Present nothing this turn: the window or its surface has no area (minimised).
    Pause,
    /// Make the first swapchain.
    Create,
    /// Make the swapchain again ([`Recreate`] says why).
    Recreate,
    /// Render into the swapchain as it is.
    Keep,
}

/// The step before a frame, from the window's size, whether a swapchain exists, what asked for a
/// new one, and (asked only when one is to be made) the surface's extent for the window. A
/// zero-size window or surface is a pause, never an error, and leaves `recreate` pending.
fn setup(
    window: vk::Extent2D,
    has_swapchain: bool,
    recreate: Recreate,
    surface_extent: impl FnOnce() -> Result<vk::Extent2D, skin_vk::VkError>,
) -> Result<Setup, skin_vk::VkError> {
    let no_area = |e: vk::Extent2D| e.width == 0 || e.height == 0;
    if no_area(window) {
        return Ok(Setup::Pause);
    }
    if has_swapchain && !recreate.any() {
        return Ok(Setup::Keep);
    }
    if no_area(surface_extent()?) {
        return Ok(Setup::Pause);
    }
    Ok(if has_swapchain {
        Setup::Recreate
    } else {
        Setup::Create
    })
}

/// Whether `e` is the swapchain refusing a surface of no area (`skin_vk::Swapchain`'s check of
/// the surface's extent when it builds).
fn surface_has_no_area(e: &skin_vk::VkError) -> bool {
    matches!(
        e,
        skin_vk::VkError::InvalidParameter {
            param: "window",
            ..
        }
    )
}

/// How the viewer's device is made.
#[derive(Clone, Debug)]
pub struct DeviceOptions {
    pub validation: Validation,
    pub device: DeviceSelector,
    pub present_modes: Vec<vk::PresentModeKHR>,
}

pub struct Presenter {
    ctx: Context,
    surface: Surface,
    swapchain: Option<Swapchain>,
    desc: SwapchainDesc,
    ring: FrameRing,
    pub renderer: Renderer,
    next_frame: u64,
    recreate: Recreate,
    pub stats: SwapchainStats,
}

impl Presenter {
    /// The context, surface, ring and renderer for `window` and `scene` (the swapchain waits
    /// for the first frame, when the window has its size).
    pub fn new(window: &Window, scene: &Scene, options: &DeviceOptions) -> Result<Self, ViewError> {
        let display = window
            .display_handle()
            .map_err(|e| ViewError::Window(format!("no display handle: {e}")))?
            .as_raw();
        let handle = window
            .window_handle()
            .map_err(|e| ViewError::Window(format!("no window handle: {e}")))?
            .as_raw();
        let names = ash_window::enumerate_required_extensions(display)
            .map_err(|e| ViewError::Window(format!("no Vulkan surface for this display: {e}")))?;
        // SAFETY: ash-window returns pointers to static NUL-terminated extension names.
        let instance_exts: Vec<&CStr> = names
            .iter()
            .map(|&p| unsafe { CStr::from_ptr(p) })
            .collect();
        let ctx = Context::with_extensions(
            &ContextDesc {
                app_name: "skin view".into(),
                validation: options.validation,
                device: options.device.clone(),
            },
            &ExtraExtensions {
                instance: &instance_exts,
                device: ExtraExtensions::SWAPCHAIN,
            },
        )?;
        // SAFETY: the handles come from a live window that outlives the presenter (the viewer
        // destroys the presenter first); the instance has the extensions ash-window asked for.
        let raw = unsafe {
            ash_window::create_surface(ctx.entry(), ctx.instance(), display, handle, None)
        };
        let raw = match raw {
            Ok(raw) => raw,
            Err(result) => {
                let _ = ctx.finish();
                return Err(ViewError::Vk(skin_vk::VkError::Vk {
                    call: "vkCreate*SurfaceKHR",
                    result,
                }));
            }
        };
        // SAFETY: `raw` was just made on the context's instance for `window`, and only the
        // presenter destroys it.
        let surface = match unsafe { Surface::adopt(&ctx, raw) } {
            Ok(s) => s,
            Err(e) => {
                let _ = ctx.finish();
                return Err(e.into());
            }
        };
        let ring = match FrameRing::new(&ctx, FRAMES_IN_FLIGHT, "viewer") {
            Ok(r) => r,
            Err(e) => {
                surface.destroy(&ctx);
                let _ = ctx.finish();
                return Err(e.into());
            }
        };
        let renderer = Renderer::with_options(
            &ctx,
            scene,
            RendererOptions {
                frames_in_flight: FRAMES_IN_FLIGHT,
            },
        );
        let renderer = match renderer {
            Ok(r) => r,
            Err(e) => {
                ring.destroy(&ctx);
                surface.destroy(&ctx);
                let _ = ctx.finish();
                return Err(e.into());
            }
        };
        Ok(Presenter {
            ctx,
            surface,
            swapchain: None,
            desc: SwapchainDesc {
                formats: vec![vk::Format::B8G8R8A8_SRGB, vk::Format::R8G8B8A8_SRGB],
                present_modes: options.present_modes.clone(),
                optional_usage: vk::ImageUsageFlags::TRANSFER_SRC,
                frames_in_flight: FRAMES_IN_FLIGHT,
            },
            ring,
            renderer,
            next_frame: 0,
            recreate: Recreate::default(),
            stats: SwapchainStats::default(),
        })
    }

    pub fn ctx(&self) -> &Context {
        &self.ctx
    }

    /// The context and the renderer, for setting the renderer's state between frames.
    pub fn renderer_mut(&mut self) -> (&Context, &mut Renderer) {
        (&self.ctx, &mut self.renderer)
    }

    /// The device and the swapchain, in words.
    pub fn describe(&self) -> String {
        let info = self.ctx.device_info();
        let mut s = format!("device: {} ({})", info.name, info.driver_info);
        if let Some(sc) = &self.swapchain {
            s += &format!(
                "; swapchain {}x{} {:?} {:?}, {} images",
                sc.extent().width,
                sc.extent().height,
                sc.format(),
                sc.present_mode(),
                sc.image_count()
            );
        }
        s
    }

    /// The window changed size: recreate the swapchain before the next frame.
    pub fn resized(&mut self) {
        self.recreate.resized = true;
    }

    /// One frame for a window of `window` pixels; with `screenshot`, also read back the
    /// presented image (waiting for the frame: not a steady-state frame).
    pub fn frame(
        &mut self,
        window: vk::Extent2D,
        screenshot: Option<&mut Option<(u32, u32, Vec<f32>)>>,
    ) -> Result<FrameResult, ViewError> {
        let (ctx, surface) = (&self.ctx, &self.surface);
        let step = setup(window, self.swapchain.is_some(), self.recreate, || {
            surface.extent_for(ctx, window)
        })?;
        match step {
            Setup::Pause => return Ok(FrameResult::Paused),
            Setup::Keep => {}
            Setup::Create | Setup::Recreate => match self.make_swapchain(window) {
                // Minimised between the query above and the swapchain's own: the same pause (a
                // recreation still pending happens when the window has an area again).
                Err(ViewError::Vk(e)) if surface_has_no_area(&e) => return Ok(FrameResult::Paused),
                made => made?,
            },
        }
        let Some(sc) = self.swapchain.as_ref() else {
            return Ok(FrameResult::Paused);
        };
        let ctx = &self.ctx;
        let frame = self.next_frame;
        let slot = (frame % FRAMES_IN_FLIGHT as u64) as usize;
        // Waits for this slot's previous frame if it still runs (the renderer's contract).
        let cmd = self.ring.begin(ctx, slot)?;
        let image = match sc.acquire(slot) {
            Ok(Acquired::Image(image)) => image,
            Ok(Acquired::OutOfDate) => {
                self.ring.abandon(ctx, slot);
                self.recreate.out_of_date = true;
                return Ok(FrameResult::Skipped);
            }
            Err(e) => {
                self.ring.abandon(ctx, slot);
                return Err(e.into());
            }
        };
        let (extent, format, usage) = (sc.extent(), sc.format(), sc.usage());
        let shot = match &screenshot {
            Some(_) if !usage.contains(vk::ImageUsageFlags::TRANSFER_SRC) => {
                self.ring.abandon(ctx, slot);
                return Err(ViewError::Screenshot(
                    "the surface's images cannot be read back (no TRANSFER_SRC usage)".into(),
                ));
            }
            Some(_) => Some(ScreenshotBuffer::new(ctx, extent, format)?),
            None => None,
        };
        let target = FrameTarget::new(
            image.image,
            image.view,
            format,
            extent,
            usage,
            FrameTarget::ACQUIRED,
            if shot.is_some() {
                ImageState::TRANSFER_SRC
            } else {
                FrameTarget::PRESENT
            },
        );
        let recorded = self
            .renderer
            .record(ctx, cmd, &target, frame)
            .map_err(ViewError::from)
            .and_then(|_| match &shot {
                Some(buffer) => {
                    let wrapped = borrowed_image(image.image, image.view, format, extent, usage);
                    buffer.record_copy(ctx, cmd, &wrapped)
                }
                None => Ok(()),
            });
        if let Err(e) = recorded {
            self.ring.abandon(ctx, slot);
            self.renderer.discard_frame(frame);
            if let Some(b) = shot {
                b.destroy(ctx);
            }
            return Err(e);
        }
        let waits = [vk::SemaphoreSubmitInfo::default()
            .semaphore(image.acquired)
            .stage_mask(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)];
        let signals = [vk::SemaphoreSubmitInfo::default()
            .semaphore(image.rendered)
            .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)];
        if let Err(e) = self.ring.submit(ctx, slot, &waits, &signals) {
            self.renderer.discard_frame(frame);
            if let Some(b) = shot {
                b.destroy(ctx);
            }
            return Err(e.into());
        }
        self.next_frame += 1;
        let presented = sc.present(ctx, &image);
        match presented {
            Ok(Presented::Done) => self.recreate.suboptimal |= image.suboptimal,
            Ok(Presented::Suboptimal) => self.recreate.suboptimal = true,
            Ok(Presented::OutOfDate) => self.recreate.out_of_date = true,
            Err(_) => {}
        }
        if let (Some(buffer), Some(out)) = (shot, screenshot) {
            let waited = self.ring.wait(ctx, slot);
            if waited.is_ok() {
                *out = Some((buffer.width, buffer.height, buffer.read()));
            }
            buffer.destroy(ctx);
            waited?;
        }
        presented?;
        // Timings of finished frames, without waiting.
        self.renderer.poll(ctx)?;
        Ok(FrameResult::Presented {
            index: frame,
            extent,
        })
    }

    fn make_swapchain(&mut self, window: vk::Extent2D) -> Result<(), ViewError> {
        let why = match &mut self.swapchain {
            None => {
                self.swapchain = Some(Swapchain::new(
                    &self.ctx,
                    &self.surface,
                    window,
                    &self.desc,
                )?);
                self.stats.created += 1;
                "created".to_string()
            }
            Some(sc) => {
                sc.recreate(&self.ctx, &self.surface, window)?;
                let r = std::mem::take(&mut self.recreate);
                let s = &mut self.stats;
                s.recreated += 1;
                s.resized += u32::from(r.resized);
                s.out_of_date += u32::from(r.out_of_date);
                s.suboptimal += u32::from(r.suboptimal);
                let reasons: Vec<&str> = [
                    (r.resized, "resized"),
                    (r.out_of_date, "out of date"),
                    (r.suboptimal, "suboptimal"),
                ]
                .iter()
                .filter(|(b, _)| *b)
                .map(|(_, n)| *n)
                .collect();
                format!("recreated ({})", reasons.join(", "))
            }
        };
        self.recreate = Recreate::default();
        if let Some(sc) = &self.swapchain {
            println!(
                "swapchain {why}: {}x{} {:?} {:?}",
                sc.extent().width,
                sc.extent().height,
                sc.format(),
                sc.present_mode()
            );
        }
        Ok(())
    }

    /// Wait for every frame, destroy everything, and check the context: no validation message
    /// and no leaked object (with validation on, any message fails).
    pub fn finish(self) -> Result<(), ViewError> {
        let Presenter {
            ctx,
            surface,
            swapchain,
            ring,
            renderer,
            ..
        } = self;
        // The ring waits for every frame it submitted; only then may the renderer go.
        ring.destroy(&ctx);
        renderer.destroy(&ctx);
        if let Some(sc) = swapchain {
            sc.destroy(&ctx);
        }
        surface.destroy(&ctx);
        ctx.finish()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const WINDOW: vk::Extent2D = vk::Extent2D {
        width: 320,
        height: 240,
    };
    const NONE: vk::Extent2D = vk::Extent2D {
        width: 0,
        height: 0,
    };

    fn resized() -> Recreate {
        Recreate {
            resized: true,
            ..Default::default()
        }
    }

    #[test]
    fn a_minimised_window_pauses_without_asking_the_surface() {
        for has_swapchain in [false, true] {
            for recreate in [Recreate::default(), resized()] {
                let step = setup(NONE, has_swapchain, recreate, || {
                    panic!("the surface was asked for a zero-size window")
                });
                assert_eq!(step.unwrap(), Setup::Pause);
            }
        }
        let half = vk::Extent2D {
            width: 320,
            height: 0,
        };
        assert_eq!(
            setup(half, true, resized(), || panic!("asked")).unwrap(),
            Setup::Pause
        );
    }

    #[test]
    fn a_surface_of_no_area_pauses_a_recreation_instead_of_failing() {
        // The window system still reports a size, the surface already 0x0 (X11 and Win32
        // report a minimised window's surface so).
        assert_eq!(
            setup(WINDOW, true, resized(), || Ok(NONE)).unwrap(),
            Setup::Pause
        );
        assert_eq!(
            setup(WINDOW, false, Recreate::default(), || Ok(NONE)).unwrap(),
            Setup::Pause
        );
        // The swapchain's own check of the same thing, met between the query and the build.
        let refused = skin_vk::VkError::InvalidParameter {
            param: "window",
            reason: "the surface is 0x0 (a minimised window): nothing to present to".into(),
        };
        assert!(surface_has_no_area(&refused));
        let other = skin_vk::VkError::InvalidParameter {
            param: "frames_in_flight",
            reason: String::new(),
        };
        assert!(!surface_has_no_area(&other));
    }

    #[test]
    fn a_resize_or_a_stale_swapchain_recreates_and_nothing_else_does() {
        let area = || Ok(WINDOW);
        assert_eq!(
            setup(WINDOW, false, Recreate::default(), area).unwrap(),
            Setup::Create
        );
        assert_eq!(
            setup(WINDOW, true, Recreate::default(), || panic!("asked")).unwrap(),
            Setup::Keep
        );
        for why in [
            resized(),
            Recreate {
                out_of_date: true,
                ..Default::default()
            },
            Recreate {
                suboptimal: true,
                ..Default::default()
            },
        ] {
            assert_eq!(
                setup(WINDOW, true, why, area).unwrap(),
                Setup::Recreate,
                "{why:?}"
            );
        }
    }

    #[test]
    fn a_failing_surface_query_is_an_error() {
        let lost = || {
            Err(skin_vk::VkError::Vk {
                call: "vkGetPhysicalDeviceSurfaceCapabilitiesKHR",
                result: vk::Result::ERROR_SURFACE_LOST_KHR,
            })
        };
        assert!(setup(WINDOW, true, resized(), lost).is_err());
    }
}
