//! The blur chain (`blur_chain.comp`): texture i of the chain is texture i-1 blurred by a
//! separable Gaussian of variance v_(i+1) - v_i (Gaussians compose by adding variances), so that
//! texture i holds the irradiance convolved with G(v_(i+1) - v_1); texture 0 is the irradiance
//! itself (REFERENCE.md s. 2-3). Each step is a U pass then a V pass (`blur{i}_u`, `blur{i}_v`)
//! through a transient, with taps spaced by sigma mm times the stretch map's texels per mm.
//!
//! As the chapter does, the stretch map is blurred along with the irradiance, in the same passes
//! and with the same taps: step i reads its tap spacing from stretch texture i-1 (the stretch
//! blurred as far as the step's input) and writes stretch texture i. The stretch map carries the
//! thickness through the object in its other two channels, so each Gaussian also gets the
//! thickness averaged over its own footprint, for the light through thin regions.

use skin_graph::{Handle, Image as GraphImage, ImageInfo, ImageRead, ImageWrite, RenderGraph};
use skin_shaders::interface::{self as si, BlurPush};
use skin_vk::{Context, Pipeline};

use super::{FrameInputs, RGBA16F};
use crate::harness::{self, Descriptor, HarnessError};

pub(crate) fn pipeline(ctx: &Context) -> Result<Pipeline, HarnessError> {
    harness::compute_pipeline(ctx, &si::BLUR_CHAIN)
}

/// How the chain runs this frame.
pub(crate) struct Settings<'a> {
    /// Texture size (texels per side).
    pub n: u32,
    /// `(variance mm², weights)` ascending, as resolved by the material.
    pub gaussians: &'a [(f32, [f32; 3])],
    /// Stretch-corrected taps (else `mean_texels_per_mm` everywhere).
    pub stretch: bool,
    /// Coverage-aware taps (seams on).
    pub seams: bool,
    /// Texel density averaged over the mesh, used where stretch correction is off.
    pub mean_texels_per_mm: f32,
}

/// What the chain produced.
pub(crate) struct BlurChain {
    /// Texture 0 (the irradiance) followed by one texture per Gaussian after the first.
    pub textures: Vec<Handle<GraphImage>>,
    /// The stretch-and-thickness texture of each of `textures`: 0 as rendered, i blurred like
    /// texture i.
    pub stretch: Vec<Handle<GraphImage>>,
}

impl BlurChain {
    /// The chain's images by the names `--dump-passes` writes: `blur{i}` and `stretch{i}` for
    /// i >= 1 (texture 0 and stretch 0 are the irradiance pass's own).
    pub fn named(&self) -> Vec<(String, Handle<GraphImage>)> {
        let blurred = self.textures.iter().enumerate().skip(1);
        let stretch = self.stretch.iter().enumerate().skip(1);
        blurred
            .map(|(i, h)| (format!("blur{i}"), *h))
            .chain(stretch.map(|(i, h)| (format!("stretch{i}"), *h)))
            .collect()
    }
}

/// The U then V direction of a separable step.
fn axis(d: usize) -> [f32; 2] {
    if d == 0 {
        [1.0, 0.0]
    } else {
        [0.0, 1.0]
    }
}

/// An image and its stretch-and-thickness texture, which every pass reads and writes together.
#[derive(Clone, Copy)]
struct Pair {
    image: Handle<GraphImage>,
    stretch: Handle<GraphImage>,
}

/// One blur pass `src` -> `dst` (new versions of both images of the pair).
fn blur_pass<'r>(
    rg: &mut RenderGraph<'r>,
    f: FrameInputs<'r>,
    n: u32,
    name: String,
    src: Pair,
    dst: &mut Pair,
    push: BlurPush,
) {
    let mut pass = rg.add_pass(name);
    pass.read(&src.image, ImageRead::SampledCompute)
        .read(&src.stretch, ImageRead::SampledCompute)
        .write(&mut dst.image, ImageWrite::StorageCompute)
        .write(&mut dst.stretch, ImageWrite::StorageCompute);
    let dst = *dst;
    pass.record(move |pc| {
        let pipeline = f.pipelines.blur;
        harness::bind(pc.ctx, pc.cmd, pipeline);
        harness::push_descriptors(
            pc.ctx,
            pc.cmd,
            pipeline,
            &[
                Descriptor::Sampled(pc.image(src.image).view, f.linear),
                Descriptor::Sampled(pc.image(src.stretch).view, f.linear),
                Descriptor::Storage(pc.image(dst.image).view),
                Descriptor::Storage(pc.image(dst.stretch).view),
            ],
        );
        harness::push_constants(pc.ctx, pc.cmd, pipeline, &push);
        harness::dispatch_2d(pc.ctx, pc.cmd, n, n, 8);
    });
}

/// A pair of new `n`² images named `{image}` and `{stretch}`.
fn new_pair(rg: &mut RenderGraph<'_>, n: u32, image: String, stretch: String) -> Pair {
    Pair {
        image: rg.create_image(ImageInfo::new(image, n, n, RGBA16F)),
        stretch: rg.create_image(ImageInfo::new(stretch, n, n, RGBA16F)),
    }
}

/// One separable step per Gaussian after the first, each a U pass then a V pass through
/// transients.
pub(crate) fn declare<'r>(
    rg: &mut RenderGraph<'r>,
    f: FrameInputs<'r>,
    s: &Settings<'_>,
    irradiance: Handle<GraphImage>,
    stretch: Handle<GraphImage>,
) -> BlurChain {
    let n = s.n;
    let coverage = if s.seams { si::BLUR_COVERAGE } else { 0 };
    let use_stretch = if s.stretch { si::BLUR_USE_STRETCH } else { 0 };
    let sigma = |i: usize| (s.gaussians[i + 1].0 - s.gaussians[i].0).max(0.0).sqrt();

    let mut last = Pair {
        image: irradiance,
        stretch,
    };
    let mut chain = BlurChain {
        textures: vec![irradiance],
        stretch: vec![stretch],
    };
    for i in 0..s.gaussians.len().saturating_sub(1) {
        // The first step reads the unblurred irradiance, sharp at the texel level (BLUR_DENSE).
        let dense = if i == 0 { si::BLUR_DENSE } else { 0 };
        let push = |d| BlurPush {
            direction: axis(d),
            sigma_mm: sigma(i),
            texels_per_mm: s.mean_texels_per_mm,
            flags: use_stretch | coverage | dense,
        };
        let k = i + 1;
        let mut tmp = new_pair(rg, n, format!("blur{k}_tmp"), format!("stretch{k}_tmp"));
        let mut out = new_pair(rg, n, format!("blur{k}"), format!("stretch{k}"));
        blur_pass(rg, f, n, format!("blur{k}_u"), last, &mut tmp, push(0));
        blur_pass(rg, f, n, format!("blur{k}_v"), tmp, &mut out, push(1));
        chain.textures.push(out.image);
        chain.stretch.push(out.stretch);
        last = out;
    }
    chain
}
