//! `screen_blur_x`, `screen_blur_y`: the separable subsurface-scattering blur of the screen method
//! (`screen_blur.comp`; Jimenez et al. 2015): the lit diffuse convolved along x, then along y, with
//! the 1D kernel of the material's sum of Gaussians ([`crate::screen_kernel`]), its taps placed in
//! mm along the surface (depth-aware width) and reweighted where the surface leaves the centre's
//! tangent plane (follow-surface term).

use skin_graph::{Handle, Image as GraphImage, ImageInfo, ImageRead, ImageWrite, RenderGraph};
use skin_shaders::interface::{Pod, ScreenBlurPush};

use super::screen::ScreenInputs;
use super::{FrameInputs, RGBA16F};
use crate::harness::{self, Descriptor};

/// The two passes' outputs.
pub(crate) struct ScreenBlurred {
    /// After the pass along x.
    pub x: Handle<GraphImage>,
    /// After both passes: the scattered diffuse, normalised (the final pass multiplies by Rd).
    pub y: Handle<GraphImage>,
}

/// Both passes at `width` x `height`, from `diffuse` with its view `depth`.
pub(crate) fn declare<'r>(
    rg: &mut RenderGraph<'r>,
    f: FrameInputs<'r>,
    s: ScreenInputs<'r>,
    size: (u32, u32),
    diffuse: Handle<GraphImage>,
    depth: Handle<GraphImage>,
) -> ScreenBlurred {
    let (width, height) = size;
    let mut x = rg.create_image(ImageInfo::new("screen_blur_x", width, height, RGBA16F));
    let mut y = rg.create_image(ImageInfo::new("screen_blurred", width, height, RGBA16F));
    blur_pass(rg, f, s, size, 0, (diffuse, depth), &mut x);
    blur_pass(rg, f, s, size, 1, (x, depth), &mut y);
    ScreenBlurred { x, y }
}

/// One pass along `axis` (0: x, 1: y) from `src` (with its view `depth`) into `dst`.
fn blur_pass<'r>(
    rg: &mut RenderGraph<'r>,
    f: FrameInputs<'r>,
    s: ScreenInputs<'r>,
    (width, height): (u32, u32),
    axis: u32,
    (src, depth): (Handle<GraphImage>, Handle<GraphImage>),
    dst: &mut Handle<GraphImage>,
) {
    let mut pass = rg.add_pass(if axis == 0 {
        "screen_blur_x"
    } else {
        "screen_blur_y"
    });
    pass.read(&src, ImageRead::SampledCompute)
        .read(&depth, ImageRead::SampledCompute)
        .write(dst, ImageWrite::StorageCompute);
    let dst = *dst;
    pass.record(move |pc| {
        let pipeline = s.pipelines.blur;
        let descriptors = [
            Descriptor::Sampled(pc.image(src).view, f.linear),
            Descriptor::Sampled(pc.image(depth).view, f.nearest),
            Descriptor::Storage(pc.image(dst).view),
            Descriptor::Uniform(s.uniforms),
        ];
        let push = ScreenBlurPush { axis };
        let size = (width, height);
        harness::record_compute(pc, pipeline, &descriptors, Some(push.as_bytes()), size, 8);
    });
}
