//! The blur chain (`blur.comp`): texture i of the chain is texture i-1 blurred by a separable
//! Gaussian of variance v_(i+1) - v_i (Gaussians compose by adding variances), so that texture i
//! holds the irradiance convolved with G(v_(i+1) - v_1); texture 0 is the irradiance itself
//! (REFERENCE.md s. 2-3). Each step is a U pass then a V pass (`blur{i}_u`, `blur{i}_v`) through
//! a transient, with taps spaced by sigma mm times the stretch map's texels per mm. The stretch
//! map is first blurred once (`stretch_blur_u/v`, coverage-aware, at the second Gaussian's width)
//! and that blurred map corrects every step.

use skin_graph::{Handle, Image as GraphImage, ImageInfo, ImageRead, ImageWrite, RenderGraph};
use skin_shaders::interface::{self as si, BlurPush};
use skin_vk::{Context, Pipeline};

use super::{FrameInputs, RGBA16F};
use crate::harness::{self, Descriptor, HarnessError};

pub(crate) fn pipeline(ctx: &Context) -> Result<Pipeline, HarnessError> {
    harness::compute_pipeline(ctx, &si::BLUR)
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
    /// The stretch map every step used (the blurred one with stretch on and two or more
    /// Gaussians, else the map as rendered).
    pub stretch: Handle<GraphImage>,
}

/// The U then V direction of a separable step.
fn axis(d: usize) -> [f32; 2] {
    if d == 0 {
        [1.0, 0.0]
    } else {
        [0.0, 1.0]
    }
}

/// One blur pass `src` -> `dst` (a new version), optionally stretch-corrected by `stretch`.
#[allow(clippy::too_many_arguments)]
fn blur_pass<'r>(
    rg: &mut RenderGraph<'r>,
    f: FrameInputs<'r>,
    n: u32,
    name: String,
    src: Handle<GraphImage>,
    stretch: Option<Handle<GraphImage>>,
    dst: &mut Handle<GraphImage>,
    push: BlurPush,
) {
    let mut pass = rg.add_pass(name);
    pass.read(&src, ImageRead::SampledCompute);
    if let Some(st) = &stretch {
        pass.read(st, ImageRead::SampledCompute);
    }
    pass.write(dst, ImageWrite::StorageCompute);
    let dst = *dst;
    pass.record(move |pc| {
        let pipeline = f.pipelines.blur;
        let st_view = stretch.map_or(f.textures.black.view, |h| pc.image(h).view);
        harness::bind(pc.ctx, pc.cmd, pipeline);
        harness::push_descriptors(
            pc.ctx,
            pc.cmd,
            pipeline,
            &[
                Descriptor::Sampled(pc.image(src).view, f.linear),
                Descriptor::Sampled(st_view, f.linear),
                Descriptor::Storage(pc.image(dst).view),
            ],
        );
        harness::push_constants(pc.ctx, pc.cmd, pipeline, &push);
        harness::dispatch_2d(pc.ctx, pc.cmd, n, n, 8);
    });
}

/// Names of one separable step: passes `{pass}_u` and `{pass}_v`, through the transient `tmp`
/// into the new image `out`.
struct StepNames {
    pass: String,
    tmp: String,
    out: String,
}

/// A separable step `src` -> a new image (U pass, then V pass).
fn separable<'r>(
    rg: &mut RenderGraph<'r>,
    f: FrameInputs<'r>,
    n: u32,
    names: StepNames,
    src: Handle<GraphImage>,
    stretch: Option<Handle<GraphImage>>,
    push: impl Fn(usize) -> BlurPush,
) -> Handle<GraphImage> {
    let mut tmp = rg.create_image(ImageInfo::new(names.tmp, n, n, RGBA16F));
    let mut out = rg.create_image(ImageInfo::new(names.out, n, n, RGBA16F));
    let StepNames { pass, .. } = names;
    blur_pass(
        rg,
        f,
        n,
        format!("{pass}_u"),
        src,
        stretch,
        &mut tmp,
        push(0),
    );
    blur_pass(
        rg,
        f,
        n,
        format!("{pass}_v"),
        tmp,
        stretch,
        &mut out,
        push(1),
    );
    out
}

/// The stretch blur (with stretch on) and one separable step per Gaussian after the first.
pub(crate) fn declare<'r>(
    rg: &mut RenderGraph<'r>,
    f: FrameInputs<'r>,
    s: &Settings<'_>,
    irradiance: Handle<GraphImage>,
    stretch: Handle<GraphImage>,
) -> BlurChain {
    let n = s.n;
    let coverage = if s.seams { si::BLUR_COVERAGE } else { 0 };
    let stretch_flags = if s.stretch { si::BLUR_USE_STRETCH } else { 0 } | coverage;
    let sigma = |i: usize| (s.gaussians[i + 1].0 - s.gaussians[i].0).max(0.0).sqrt();

    let mut blurred_stretch = stretch;
    if s.stretch && s.gaussians.len() > 1 {
        let push = |d| BlurPush {
            direction: axis(d),
            sigma_mm: sigma(0),
            texels_per_mm: s.mean_texels_per_mm,
            flags: coverage,
        };
        let names = StepNames {
            pass: "stretch_blur".into(),
            tmp: "stretch_tmp".into(),
            out: "stretch_blurred".into(),
        };
        let out = separable(rg, f, n, names, stretch, None, push);
        blurred_stretch = out;
    }

    let mut textures = vec![irradiance];
    for i in 0..s.gaussians.len().saturating_sub(1) {
        // The first step reads the unblurred irradiance, sharp at the texel level (BLUR_DENSE).
        let dense = if i == 0 { si::BLUR_DENSE } else { 0 };
        let push = |d| BlurPush {
            direction: axis(d),
            sigma_mm: sigma(i),
            texels_per_mm: s.mean_texels_per_mm,
            flags: stretch_flags | dense,
        };
        let names = StepNames {
            pass: format!("blur{}", i + 1),
            tmp: format!("blur{}_tmp", i + 1),
            out: format!("blur{}", i + 1),
        };
        let out = separable(rg, f, n, names, textures[i], Some(blurred_stretch), push);
        textures.push(out);
    }
    BlurChain {
        textures,
        stretch: blurred_stretch,
    }
}
