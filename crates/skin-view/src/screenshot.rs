//! The last presented image, read back: a `screenshot` pass (its own small graph, after the
//! renderer's, in the same command buffer) copies the swapchain image into a host buffer before
//! it is presented, and the viewer writes it as an EXR or a PNG.
//!
//! The image holds display-referred sRGB codes (the display pass's output: tonemapped, then
//! sRGB-encoded by the target format or the shader). A `.png` screenshot holds those codes as
//! they are; an `.exr` screenshot holds them decoded to linear display values in [0, 1]
//! (`skin_io::srgb8_to_linear`, float samples), so `linear_to_srgb8` of an EXR texel gives back
//! the exact code.

use std::path::Path;

use skin_graph::{execute, BufferState, BufferWrite, ImageRead, RenderGraph, TransientPool};
use skin_io::{srgb8_to_linear, Precision, StagedWrites, Tonemap};
use skin_render::renderer::{FrameTarget, ImageState};
use skin_vk::{
    mip0_copy_region, vk, Buffer, BufferDesc, Context, Image, ImageDesc, MemoryLocation,
};

use crate::ViewError;

/// A host buffer for one screenshot of a `width` x `height` swapchain image.
pub(crate) struct ScreenshotBuffer {
    buffer: Buffer,
    pub width: u32,
    pub height: u32,
    format: vk::Format,
}

impl ScreenshotBuffer {
    pub fn new(ctx: &Context, extent: vk::Extent2D, format: vk::Format) -> Result<Self, ViewError> {
        if !matches!(
            format,
            vk::Format::B8G8R8A8_SRGB
                | vk::Format::B8G8R8A8_UNORM
                | vk::Format::R8G8B8A8_SRGB
                | vk::Format::R8G8B8A8_UNORM
        ) {
            return Err(ViewError::Screenshot(format!(
                "the swapchain's format {format:?} is not one a screenshot can decode"
            )));
        }
        let buffer = ctx.create_buffer(&BufferDesc {
            name: "screenshot".into(),
            size: u64::from(extent.width) * u64::from(extent.height) * 4,
            usage: vk::BufferUsageFlags::TRANSFER_DST,
            location: MemoryLocation::GpuToCpu,
        })?;
        Ok(ScreenshotBuffer {
            buffer,
            width: extent.width,
            height: extent.height,
            format,
        })
    }

    /// After the renderer's frame left `image` in `TRANSFER_SRC`: copy it here and leave it
    /// ready to present (every barrier from the graph).
    pub fn record_copy(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        image: &Image,
    ) -> Result<(), ViewError> {
        let mut rg = RenderGraph::new();
        let src = rg.import_image(image, ImageState::TRANSFER_SRC);
        let mut dst = rg.import_buffer(&self.buffer, BufferState::NONE);
        let mut pass = rg.add_pass("screenshot");
        pass.read(&src, ImageRead::TransferSrc)
            .write(&mut dst, BufferWrite::TransferDst);
        let (width, height) = (self.width, self.height);
        pass.record(move |pc| {
            let region = mip0_copy_region(vk::ImageAspectFlags::COLOR, width, height);
            // SAFETY: the pass's barrier put the image in TRANSFER_SRC_OPTIMAL and the buffer
            // holds exactly its 4-byte texels.
            unsafe {
                pc.ctx.device().cmd_copy_image_to_buffer(
                    pc.cmd,
                    pc.image(src).raw,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    pc.buffer(dst).raw,
                    &[region],
                )
            };
        });
        rg.export_image(src, FrameTarget::PRESENT);
        rg.export_buffer(
            dst,
            BufferState {
                stage: vk::PipelineStageFlags2::HOST,
                access: vk::AccessFlags2::HOST_READ,
            },
        );
        let mut pool = TransientPool::new();
        let result = rg
            .compile()
            .map_err(ViewError::from)
            .and_then(|g| execute(g, ctx, cmd, &mut pool, None).map_err(ViewError::from));
        pool.destroy(ctx);
        result
    }

    /// The copied image (its frame finished) as display-referred linear RGBA, top row first.
    pub fn read(&self) -> Vec<f32> {
        let bytes = self.buffer.mapped_slice().unwrap_or_default();
        let bgra = matches!(
            self.format,
            vk::Format::B8G8R8A8_SRGB | vk::Format::B8G8R8A8_UNORM
        );
        decode_srgb8(bytes, bgra)
    }

    pub fn destroy(self, ctx: &Context) {
        ctx.destroy_buffer(self.buffer);
    }
}

/// 8-bit sRGB texels (RGBA or BGRA order) as linear RGBA; alpha stays linear.
pub(crate) fn decode_srgb8(bytes: &[u8], bgra: bool) -> Vec<f32> {
    let mut out = Vec::with_capacity(bytes.len());
    for t in bytes.chunks_exact(4) {
        let (r, b) = if bgra { (t[2], t[0]) } else { (t[0], t[2]) };
        out.extend_from_slice(&[
            srgb8_to_linear(r),
            srgb8_to_linear(t[1]),
            srgb8_to_linear(b),
            t[3] as f32 / 255.0,
        ]);
    }
    out
}

/// A swapchain image wrapped for a graph import (the swapchain owns it).
pub(crate) fn borrowed_image(
    image: vk::Image,
    view: vk::ImageView,
    format: vk::Format,
    extent: vk::Extent2D,
    usage: vk::ImageUsageFlags,
) -> Image {
    Image::borrowed(
        image,
        view,
        ImageDesc::new(
            "swapchain image",
            extent.width,
            extent.height,
            format,
            usage,
        ),
    )
}

/// Write a screenshot: `.exr` (linear display values, float) or `.png` (the sRGB codes),
/// atomically.
pub fn write(path: &Path, width: u32, height: u32, rgba: &[f32]) -> Result<(), ViewError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let mut files = StagedWrites::new();
    match ext.as_deref() {
        Some("exr") => files.exr(path, width, height, rgba, Precision::Float)?,
        // Clamp + sRGB encode gives back each texel's code (checked in the tests below).
        Some("png") => files.png_preview(path, width, height, rgba, 0.0, Tonemap::Clamp)?,
        _ => {
            return Err(ViewError::Screenshot(format!(
                "{}: a screenshot is .exr or .png",
                path.display()
            )))
        }
    }
    files.commit()?;
    Ok(())
}

/// Checks a screenshot path before any window opens.
pub fn check_path(path: &Path) -> Result<(), ViewError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("exr" | "png")) {
        return Err(ViewError::Screenshot(format!(
            "{}: a screenshot is .exr or .png",
            path.display()
        )));
    }
    if path.is_dir() {
        return Err(ViewError::Screenshot(format!(
            "{} is a folder: give a file path",
            path.display()
        )));
    }
    let parent = path.parent().filter(|p| !p.as_os_str().is_empty());
    if let Some(parent) = parent {
        if !parent.is_dir() {
            return Err(ViewError::Screenshot(format!(
                "{}: folder {} does not exist",
                path.display(),
                parent.display()
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decoding_then_encoding_gives_back_every_code() {
        let bytes: Vec<u8> = (0..=255u8).flat_map(|c| [c, c, c, 255]).collect();
        let rgba = decode_srgb8(&bytes, false);
        for (c, px) in rgba.chunks_exact(4).enumerate() {
            assert_eq!(skin_io::linear_to_srgb8(px[0]), c as u8);
            assert_eq!(
                skin_io::linear_to_srgb8(Tonemap::Clamp.apply(px[0])),
                c as u8
            );
        }
    }

    #[test]
    fn bgra_is_swapped_to_rgba() {
        let rgba = decode_srgb8(&[255, 0, 0, 255], true);
        assert_eq!(rgba, [0.0, 0.0, 1.0, 1.0]);
    }

    #[test]
    fn a_screenshot_path_is_checked_before_the_window_opens() {
        assert!(check_path(Path::new("shot.exr")).is_ok());
        assert!(check_path(Path::new("shot.PNG")).is_ok());
        let e = check_path(Path::new("shot.jpg")).unwrap_err().to_string();
        assert!(e.contains(".exr or .png"), "{e}");
        let e = check_path(Path::new("/no/such/folder/shot.exr"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("does not exist"), "{e}");
    }
}
