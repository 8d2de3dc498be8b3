//! Presenting to a window: a [`Surface`] that the caller's windowing code made on the context's
//! instance (for example with `ash-window`), and a [`Swapchain`] of it with its images' views and
//! the semaphores of frames in flight. The context must come from [`Context::with_extensions`]
//! with the platform's surface extensions on the instance and
//! [`crate::ExtraExtensions::SWAPCHAIN`] on the device.
//!
//! Semaphores (the scheme of the Khronos validation layer's swapchain semaphore guide): a frame
//! waits on the acquire semaphore of its frame-in-flight slot, which is reused only after the
//! slot's previous frame finished (the caller waited for its fence), and signals the present
//! semaphore of the image it drew, which is reused only when that image is acquired again, by
//! which time its previous presentation has finished. Recreating the swapchain (a resize, an
//! out-of-date or suboptimal swapchain) waits for the queue to be idle first: it is not a
//! steady-state frame.

use ash::vk;

use crate::context::{Context, ObjectKind};
use crate::counters::BlockingWait;
use crate::error::{VkError, VkResultExt};

/// A window's surface, owned by this object from [`Surface::adopt`] to [`Surface::destroy`].
pub struct Surface {
    raw: vk::SurfaceKHR,
    loader: ash::khr::surface::Instance,
}

impl Surface {
    /// Take ownership of `raw` and check that the context's queue family can present to it. On
    /// error the surface is destroyed.
    ///
    /// # Safety
    /// `raw` was created on `ctx.instance()`, nothing else destroys it, and the window it was
    /// made for outlives it.
    pub unsafe fn adopt(ctx: &Context, raw: vk::SurfaceKHR) -> Result<Surface, VkError> {
        let loader = ash::khr::surface::Instance::new(ctx.entry(), ctx.instance());
        ctx.track_unnamed(ObjectKind::Surface, raw, "window surface");
        let surface = Surface { raw, loader };
        // SAFETY: a query on the context's physical device and queue family and a live surface.
        let supported = unsafe {
            surface.loader.get_physical_device_surface_support(
                ctx.physical_device(),
                ctx.queue_family(),
                raw,
            )
        }
        .call("vkGetPhysicalDeviceSurfaceSupportKHR");
        match supported {
            Ok(true) => Ok(surface),
            Ok(false) => {
                let family = ctx.queue_family();
                let device = ctx.device_info().name.clone();
                surface.destroy(ctx);
                Err(VkError::InvalidParameter {
                    param: "surface",
                    reason: format!(
                        "queue family {family} of {device} cannot present to this window \
                         (choose another device)"
                    ),
                })
            }
            Err(e) => {
                surface.destroy(ctx);
                Err(e)
            }
        }
    }

    pub fn raw(&self) -> vk::SurfaceKHR {
        self.raw
    }

    pub fn capabilities(&self, ctx: &Context) -> Result<vk::SurfaceCapabilitiesKHR, VkError> {
        // SAFETY: a query on the context's physical device and a live surface.
        unsafe {
            self.loader
                .get_physical_device_surface_capabilities(ctx.physical_device(), self.raw)
        }
        .call("vkGetPhysicalDeviceSurfaceCapabilitiesKHR")
    }

    /// The extent a swapchain for a window of `window` pixels gets: the surface's current extent
    /// when it fixes one, else `window` clamped to the surface's limits. Zero on a side while the
    /// window is minimised: then there is nothing to present to.
    pub fn extent_for(&self, ctx: &Context, window: vk::Extent2D) -> Result<vk::Extent2D, VkError> {
        Ok(swapchain_extent(&self.capabilities(ctx)?, window))
    }

    /// Destroy the surface (after every swapchain made for it).
    pub fn destroy(self, ctx: &Context) {
        ctx.untrack(ObjectKind::Surface, self.raw);
        // SAFETY: the surface is ours (adopt's contract) and its swapchains are destroyed
        // (caller's contract).
        unsafe { self.loader.destroy_surface(self.raw, None) };
    }
}

fn swapchain_extent(caps: &vk::SurfaceCapabilitiesKHR, window: vk::Extent2D) -> vk::Extent2D {
    if caps.current_extent.width != u32::MAX {
        return caps.current_extent;
    }
    vk::Extent2D {
        width: window
            .width
            .clamp(caps.min_image_extent.width, caps.max_image_extent.width),
        height: window
            .height
            .clamp(caps.min_image_extent.height, caps.max_image_extent.height),
    }
}

/// What a swapchain should be like; each choice falls back to what the surface supports.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SwapchainDesc {
    /// Colour formats in order of preference (with the sRGB non-linear colour space); the
    /// surface's first format when it supports none of them.
    pub formats: Vec<vk::Format>,
    /// Present modes in order of preference; FIFO (always supported) when none is.
    pub present_modes: Vec<vk::PresentModeKHR>,
    /// Usage besides `COLOR_ATTACHMENT`, added where the surface supports it (for example
    /// `TRANSFER_SRC` to read presented images back); [`Swapchain::usage`] says what was.
    pub optional_usage: vk::ImageUsageFlags,
    /// Frames in flight: one acquire semaphore each.
    pub frames_in_flight: usize,
}

/// An image acquired for a frame: draw into it waiting on `acquired` (at
/// `COLOR_ATTACHMENT_OUTPUT`), signal `rendered`, then [`Swapchain::present`] it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SwapchainImage {
    pub index: u32,
    pub image: vk::Image,
    pub view: vk::ImageView,
    pub acquired: vk::Semaphore,
    pub rendered: vk::Semaphore,
    /// The swapchain still works but no longer matches the surface: recreate it after this frame.
    pub suboptimal: bool,
}

/// What [`Swapchain::acquire`] got.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Acquired {
    Image(SwapchainImage),
    /// The surface changed (a resize): recreate the swapchain; nothing was acquired.
    OutOfDate,
}

/// What [`Swapchain::present`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Presented {
    Done,
    /// Presented, but the swapchain no longer matches the surface: recreate it.
    Suboptimal,
    /// Not presented: the swapchain no longer fits the surface; recreate it.
    OutOfDate,
}

/// A swapchain, its images' views and its semaphores (see the module docs).
pub struct Swapchain {
    loader: ash::khr::swapchain::Device,
    raw: vk::SwapchainKHR,
    desc: SwapchainDesc,
    format: vk::Format,
    extent: vk::Extent2D,
    usage: vk::ImageUsageFlags,
    present_mode: vk::PresentModeKHR,
    images: Vec<vk::Image>,
    views: Vec<vk::ImageView>,
    /// One per frame-in-flight slot, signalled by the acquire.
    acquire: Vec<vk::Semaphore>,
    /// One per image, signalled by the frame that drew it, waited on by its presentation.
    present: Vec<vk::Semaphore>,
}

impl Swapchain {
    /// A swapchain for a window of `window` pixels. The surface's extent must not be zero (a
    /// minimised window): [`Surface::extent_for`] says.
    pub fn new(
        ctx: &Context,
        surface: &Surface,
        window: vk::Extent2D,
        desc: &SwapchainDesc,
    ) -> Result<Swapchain, VkError> {
        if desc.frames_in_flight == 0 {
            return Err(VkError::InvalidParameter {
                param: "frames_in_flight",
                reason: "a swapchain needs at least one frame in flight".into(),
            });
        }
        let mut chain = Swapchain {
            loader: ash::khr::swapchain::Device::new(ctx.instance(), ctx.device()),
            raw: vk::SwapchainKHR::null(),
            desc: desc.clone(),
            format: vk::Format::UNDEFINED,
            extent: vk::Extent2D::default(),
            usage: vk::ImageUsageFlags::empty(),
            present_mode: vk::PresentModeKHR::FIFO,
            images: Vec::new(),
            views: Vec::new(),
            acquire: Vec::new(),
            present: Vec::new(),
        };
        match chain.build(ctx, surface, window) {
            Ok(()) => Ok(chain),
            Err(e) => {
                chain.destroy(ctx);
                Err(e)
            }
        }
    }

    pub fn format(&self) -> vk::Format {
        self.format
    }
    pub fn extent(&self) -> vk::Extent2D {
        self.extent
    }
    /// The images' usage (`COLOR_ATTACHMENT` plus the supported part of the optional usage).
    pub fn usage(&self) -> vk::ImageUsageFlags {
        self.usage
    }
    pub fn present_mode(&self) -> vk::PresentModeKHR {
        self.present_mode
    }
    pub fn image_count(&self) -> usize {
        self.images.len()
    }

    /// Replace the swapchain with one for the surface as it is now (a window of `window`
    /// pixels). Waits for the queue to be idle first, so no frame or presentation still uses
    /// the old images or semaphores. On error the swapchain is left empty: recreate it again or
    /// destroy it.
    pub fn recreate(
        &mut self,
        ctx: &Context,
        surface: &Surface,
        window: vk::Extent2D,
    ) -> Result<(), VkError> {
        let _queue = ctx.lock_queue();
        ctx.count_wait(BlockingWait::QueueWaitIdle);
        // SAFETY: the queue is externally synchronised by the context's queue lock.
        unsafe { ctx.device().queue_wait_idle(ctx.queue()) }.call("vkQueueWaitIdle")?;
        drop(_queue);
        let old = self.raw;
        self.destroy_children(ctx);
        let built = self.build(ctx, surface, window);
        if old != vk::SwapchainKHR::null() {
            ctx.untrack(ObjectKind::Swapchain, old);
            // SAFETY: the queue is idle and the new swapchain (if any) was created from it, so
            // the old one is retired and unused.
            unsafe { self.loader.destroy_swapchain(old, None) };
            if self.raw == old {
                // `build` failed before it made a new one.
                self.raw = vk::SwapchainKHR::null();
            }
        }
        built
    }

    /// Acquire the next image for a frame in slot `slot` (`< frames_in_flight`). The slot's
    /// previous frame must have finished (its acquire semaphore is free again). Blocks until an
    /// image is available.
    pub fn acquire(&self, slot: usize) -> Result<Acquired, VkError> {
        let semaphore = *self
            .acquire
            .get(slot)
            .ok_or_else(|| VkError::InvalidParameter {
                param: "slot",
                reason: format!(
                    "slot {slot} of a swapchain for {} frames in flight",
                    self.acquire.len()
                ),
            })?;
        if self.raw == vk::SwapchainKHR::null() {
            return Ok(Acquired::OutOfDate);
        }
        // SAFETY: a live swapchain; the semaphore is unsignalled with no pending operation (the
        // slot's previous frame, which waited on it, finished: caller's contract).
        let result = unsafe {
            self.loader
                .acquire_next_image(self.raw, u64::MAX, semaphore, vk::Fence::null())
        };
        match result {
            Ok((index, suboptimal)) => Ok(Acquired::Image(SwapchainImage {
                index,
                image: self.images[index as usize],
                view: self.views[index as usize],
                acquired: semaphore,
                rendered: self.present[index as usize],
                suboptimal,
            })),
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(Acquired::OutOfDate),
            Err(result) => Err(VkError::Vk {
                call: "vkAcquireNextImageKHR",
                result,
            }),
        }
    }

    /// Present `image` once its `rendered` semaphore is signalled (the frame was submitted).
    pub fn present(&self, ctx: &Context, image: &SwapchainImage) -> Result<Presented, VkError> {
        let waits = [image.rendered];
        let chains = [self.raw];
        let indices = [image.index];
        let info = vk::PresentInfoKHR::default()
            .wait_semaphores(&waits)
            .swapchains(&chains)
            .image_indices(&indices);
        let _queue = ctx.lock_queue();
        // SAFETY: the queue is externally synchronised by the context's queue lock; the image
        // was acquired from this swapchain and a submitted frame signals `rendered`.
        match unsafe { self.loader.queue_present(ctx.queue(), &info) } {
            Ok(false) => Ok(Presented::Done),
            Ok(true) => Ok(Presented::Suboptimal),
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(Presented::OutOfDate),
            Err(result) => Err(VkError::Vk {
                call: "vkQueuePresentKHR",
                result,
            }),
        }
    }

    /// Wait for the queue to be idle, then destroy the views, semaphores and the swapchain
    /// (before the surface).
    pub fn destroy(mut self, ctx: &Context) {
        {
            let _queue = ctx.lock_queue();
            ctx.count_wait(BlockingWait::QueueWaitIdle);
            // SAFETY: the queue is externally synchronised by the context's queue lock.
            let _ = unsafe { ctx.device().queue_wait_idle(ctx.queue()) };
        }
        self.destroy_children(ctx);
        if self.raw != vk::SwapchainKHR::null() {
            ctx.untrack(ObjectKind::Swapchain, self.raw);
            // SAFETY: the queue is idle: no frame or presentation uses the swapchain.
            unsafe { self.loader.destroy_swapchain(self.raw, None) };
        }
    }

    /// The swapchain (from `self.raw` as its old one), its views and its semaphores.
    fn build(
        &mut self,
        ctx: &Context,
        surface: &Surface,
        window: vk::Extent2D,
    ) -> Result<(), VkError> {
        let caps = surface.capabilities(ctx)?;
        let extent = swapchain_extent(&caps, window);
        if extent.width == 0 || extent.height == 0 {
            return Err(VkError::InvalidParameter {
                param: "window",
                reason: format!(
                    "the surface is {}x{} (a minimised window): nothing to present to",
                    extent.width, extent.height
                ),
            });
        }
        let pd = ctx.physical_device();
        // SAFETY: queries on the context's physical device and a live surface.
        let (formats, modes) = unsafe {
            (
                surface
                    .loader
                    .get_physical_device_surface_formats(pd, surface.raw)
                    .call("vkGetPhysicalDeviceSurfaceFormatsKHR")?,
                surface
                    .loader
                    .get_physical_device_surface_present_modes(pd, surface.raw)
                    .call("vkGetPhysicalDeviceSurfacePresentModesKHR")?,
            )
        };
        let format = self
            .desc
            .formats
            .iter()
            .find_map(|want| {
                formats.iter().find(|f| {
                    f.format == *want && f.color_space == vk::ColorSpaceKHR::SRGB_NONLINEAR
                })
            })
            .or(formats.first())
            .copied()
            .ok_or_else(|| VkError::InvalidParameter {
                param: "surface",
                reason: "the surface reports no formats".into(),
            })?;
        let present_mode = self
            .desc
            .present_modes
            .iter()
            .copied()
            .find(|m| modes.contains(m))
            .unwrap_or(vk::PresentModeKHR::FIFO);
        let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT
            | (self.desc.optional_usage & caps.supported_usage_flags);
        let mut min_images = caps.min_image_count + 1;
        if caps.max_image_count > 0 {
            min_images = min_images.min(caps.max_image_count);
        }
        let alpha = [
            vk::CompositeAlphaFlagsKHR::OPAQUE,
            vk::CompositeAlphaFlagsKHR::INHERIT,
            vk::CompositeAlphaFlagsKHR::PRE_MULTIPLIED,
            vk::CompositeAlphaFlagsKHR::POST_MULTIPLIED,
        ]
        .into_iter()
        .find(|a| caps.supported_composite_alpha.contains(*a))
        .unwrap_or(vk::CompositeAlphaFlagsKHR::OPAQUE);
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(surface.raw)
            .min_image_count(min_images)
            .image_format(format.format)
            .image_color_space(format.color_space)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(usage)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(alpha)
            .present_mode(present_mode)
            .clipped(true)
            .old_swapchain(self.raw);
        // SAFETY: the create info refers to locals and a live surface; the old swapchain (if
        // any) is idle (recreate waited for the queue).
        let raw =
            unsafe { self.loader.create_swapchain(&info, None) }.call("vkCreateSwapchainKHR")?;
        ctx.track(ObjectKind::Swapchain, raw, "swapchain");
        // The old swapchain is retired now; `recreate` destroys it.
        self.raw = raw;
        (self.format, self.extent, self.usage, self.present_mode) =
            (format.format, extent, usage, present_mode);
        // SAFETY: a live swapchain.
        self.images =
            unsafe { self.loader.get_swapchain_images(raw) }.call("vkGetSwapchainImagesKHR")?;
        let d = ctx.device();
        for (i, &image) in self.images.iter().enumerate() {
            let view_info = vk::ImageViewCreateInfo::default()
                .image(image)
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(format.format)
                .subresource_range(vk::ImageSubresourceRange {
                    aspect_mask: vk::ImageAspectFlags::COLOR,
                    base_mip_level: 0,
                    level_count: 1,
                    base_array_layer: 0,
                    layer_count: 1,
                });
            // SAFETY: a colour view of a live swapchain image in its own format.
            let view =
                unsafe { d.create_image_view(&view_info, None) }.call("vkCreateImageView")?;
            ctx.track(ObjectKind::ImageView, view, &format!("swapchain image {i}"));
            self.views.push(view);
        }
        for i in 0..self.desc.frames_in_flight {
            let s = semaphore(ctx, &format!("swapchain acquire {i}"))?;
            self.acquire.push(s);
        }
        for i in 0..self.images.len() {
            let s = semaphore(ctx, &format!("swapchain present {i}"))?;
            self.present.push(s);
        }
        Ok(())
    }

    /// Destroy the views and semaphores (the queue must be idle).
    fn destroy_children(&mut self, ctx: &Context) {
        let d = ctx.device();
        for view in self.views.drain(..) {
            ctx.untrack(ObjectKind::ImageView, view);
            // SAFETY: the queue is idle (caller's contract): no frame uses the view.
            unsafe { d.destroy_image_view(view, None) };
        }
        for s in self.acquire.drain(..).chain(self.present.drain(..)) {
            ctx.untrack(ObjectKind::Semaphore, s);
            // SAFETY: the queue is idle (caller's contract): no pending wait or signal.
            unsafe { d.destroy_semaphore(s, None) };
        }
        self.images.clear();
    }
}

fn semaphore(ctx: &Context, name: &str) -> Result<vk::Semaphore, VkError> {
    // SAFETY: a binary semaphore on the live device.
    let s = unsafe {
        ctx.device()
            .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
    }
    .call("vkCreateSemaphore")?;
    ctx.track(ObjectKind::Semaphore, s, name);
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn caps(current: (u32, u32)) -> vk::SurfaceCapabilitiesKHR {
        vk::SurfaceCapabilitiesKHR {
            current_extent: vk::Extent2D {
                width: current.0,
                height: current.1,
            },
            min_image_extent: vk::Extent2D {
                width: 1,
                height: 1,
            },
            max_image_extent: vk::Extent2D {
                width: 4096,
                height: 4096,
            },
            ..Default::default()
        }
    }

    #[test]
    fn the_surface_extent_wins_unless_it_is_left_to_the_swapchain() {
        let window = vk::Extent2D {
            width: 640,
            height: 480,
        };
        assert_eq!(
            swapchain_extent(&caps((320, 240)), window),
            vk::Extent2D {
                width: 320,
                height: 240
            }
        );
        // 0xFFFFFFFF: the window's size, clamped to the surface's limits.
        assert_eq!(
            swapchain_extent(&caps((u32::MAX, u32::MAX)), window),
            window
        );
        let huge = vk::Extent2D {
            width: 10_000,
            height: 0,
        };
        assert_eq!(
            swapchain_extent(&caps((u32::MAX, u32::MAX)), huge),
            vk::Extent2D {
                width: 4096,
                height: 1
            }
        );
        // A minimised window's surface reports 0x0.
        assert_eq!(swapchain_extent(&caps((0, 0)), window).width, 0);
    }
}
