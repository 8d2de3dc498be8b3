//! The image a frame is rendered into: an engine's render target or swapchain image, or the
//! renderer's own readback image. It is imported into the frame graph in its `initial` state and
//! exported in its `final_state`, so the graph plans the barriers at the boundary like any other.
//!
//! The final pass renders into the target directly, with a pipeline built for the target's
//! format (once per format, then kept). That costs no extra image and no copy, and the format
//! conversion on the way out is the hardware's attachment write: a float target keeps the linear
//! radiance, a UNORM target clamps it to [0, 1], an SRGB target also encodes it. No tone mapping
//! is applied: a display target shows radiance 1 as white. Formats outside
//! [`FrameTarget::SUPPORTED_FORMATS`], or ones the device cannot render to, are an error.

use skin_graph::ImageState;
use skin_vk::{vk, Context, Image, ImageDesc};

use crate::renderer::RenderError;

/// Where a frame draws, in the frame graph's terms: an imported image with an initial and a
/// final state. Plain handles, so a caller's frame loop holds no borrow of the renderer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameTarget {
    pub image: vk::Image,
    /// A 2D colour view of mip 0, layer 0, in `format`.
    pub view: vk::ImageView,
    pub format: vk::Format,
    pub extent: vk::Extent2D,
    /// The usage the image was created with; must include `COLOR_ATTACHMENT`.
    pub usage: vk::ImageUsageFlags,
    /// The state the image is in when the frame's commands run: its layout and the stage and
    /// access of its last use (or of a semaphore wait). `UNDEFINED` layout discards it.
    pub initial: ImageState,
    /// The state to leave it in (e.g. [`FrameTarget::PRESENT`] or `ImageState::TRANSFER_SRC`).
    pub final_state: ImageState,
    /// Clear to this colour before drawing; `None` draws the skin over what the image holds
    /// (then `initial` must not be `UNDEFINED`).
    pub clear: Option<[f32; 4]>,
}

impl FrameTarget {
    /// The colour formats a target may have.
    pub const SUPPORTED_FORMATS: [vk::Format; 6] = [
        vk::Format::R16G16B16A16_SFLOAT,
        vk::Format::R32G32B32A32_SFLOAT,
        vk::Format::R8G8B8A8_UNORM,
        vk::Format::R8G8B8A8_SRGB,
        vk::Format::B8G8R8A8_UNORM,
        vk::Format::B8G8R8A8_SRGB,
    ];

    /// A swapchain image just acquired: contents discarded, and the first write waits for the
    /// acquire semaphore, which the caller waits on at `COLOR_ATTACHMENT_OUTPUT`.
    pub const ACQUIRED: ImageState = ImageState {
        layout: vk::ImageLayout::UNDEFINED,
        stage: vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
        access: vk::AccessFlags2::NONE,
    };

    /// Ready to present (the present waits on a semaphore the caller signals after the frame).
    pub const PRESENT: ImageState = ImageState {
        layout: vk::ImageLayout::PRESENT_SRC_KHR,
        stage: vk::PipelineStageFlags2::NONE,
        access: vk::AccessFlags2::NONE,
    };

    /// A target cleared to transparent black.
    pub fn new(
        image: vk::Image,
        view: vk::ImageView,
        format: vk::Format,
        extent: vk::Extent2D,
        usage: vk::ImageUsageFlags,
        initial: ImageState,
        final_state: ImageState,
    ) -> FrameTarget {
        FrameTarget {
            image,
            view,
            format,
            extent,
            usage,
            initial,
            final_state,
            clear: Some([0.0; 4]),
        }
    }

    /// The renderer's view of the target as a graph-importable image (owned by the caller).
    pub(crate) fn as_image(&self) -> Image {
        Image::borrowed(
            self.image,
            self.view,
            ImageDesc::new(
                "target",
                self.extent.width,
                self.extent.height,
                self.format,
                self.usage,
            ),
        )
    }

    /// Handles, extent (against the device's limit), usage, states and format.
    pub(crate) fn check(&self, ctx: &Context) -> Result<(), RenderError> {
        let bad = |reason: String| RenderError::UnsupportedTarget {
            format: self.format,
            reason,
        };
        if self.image == vk::Image::null() || self.view == vk::ImageView::null() {
            return Err(bad("the image or its view is VK_NULL_HANDLE".into()));
        }
        let max = ctx.device_info().max_image_dimension_2d;
        let vk::Extent2D { width, height } = self.extent;
        if width == 0 || height == 0 || width > max || height > max {
            return Err(bad(format!(
                "extent {width}x{height} is outside 1..={max} per side"
            )));
        }
        if !self.usage.contains(vk::ImageUsageFlags::COLOR_ATTACHMENT) {
            return Err(bad(format!(
                "usage {:?} lacks COLOR_ATTACHMENT (the final pass renders into the target)",
                self.usage
            )));
        }
        if matches!(
            self.final_state.layout,
            vk::ImageLayout::UNDEFINED | vk::ImageLayout::PREINITIALIZED
        ) {
            return Err(bad(format!(
                "final layout {:?}: an image cannot be left in it",
                self.final_state.layout
            )));
        }
        if self.clear.is_none() && self.initial.layout == vk::ImageLayout::UNDEFINED {
            return Err(bad(
                "clear is None (draw over the contents) but the initial layout is UNDEFINED \
                 (contents discarded)"
                    .into(),
            ));
        }
        if !Self::SUPPORTED_FORMATS.contains(&self.format) {
            return Err(bad(format!(
                "not one of the supported target formats {:?}",
                Self::SUPPORTED_FORMATS
            )));
        }
        Ok(())
    }

    /// Whether the device can render to the target's format (checked once per format, before
    /// the final pass's pipeline for it is built).
    pub(crate) fn check_device_support(&self, ctx: &Context) -> Result<(), RenderError> {
        // SAFETY: a format query on the context's physical device.
        let props = unsafe {
            ctx.instance()
                .get_physical_device_format_properties(ctx.physical_device(), self.format)
        };
        if !props
            .optimal_tiling_features
            .contains(vk::FormatFeatureFlags::COLOR_ATTACHMENT)
        {
            return Err(RenderError::UnsupportedTarget {
                format: self.format,
                reason: "the device cannot render to it (no COLOR_ATTACHMENT format feature)"
                    .into(),
            });
        }
        Ok(())
    }
}
