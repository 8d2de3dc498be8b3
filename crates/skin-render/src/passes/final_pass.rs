//! `final`: the skin as the camera sees it (`camera.vert` + `final.frag`): the weighted sum of
//! the blur chain, sum_i w_i texture_i (each Gaussian's weights per channel), plus light through
//! thin regions from the translucent shadow maps (the blurred texture i read at the far side's
//! (u, v), weighted by w_i(d) of [`crate::transmission`], d the thickness blurred like texture
//! i), times albedo^(1-mix) and the exit factor, the energy the specular lobe leaves
//! 1 - rho_s (1 - rho_dt(N.V)) over its cosine-weighted mean (the angular shape only: the sum is
//! already the exitance, [`crate::tables::exit_transmission`]), plus the Kelemen / Szirmay-Kalos specular (REFERENCE.md s. 3).
//! Linear radiance, depth-tested against a transient depth image. By default the sum (everything
//! before albedo) was accumulated in texture space during the chain ([`super::accumulate`]) and
//! this pass reads it from one texture; without, it sums the chain's textures itself.
//! By default too, the specular's shadows are the irradiance pass's shadow visibility, read at
//! this pixel's (u, v) with one bilinear fetch for all lights
//! ([`crate::renderer::Renderer::set_texture_space_shadows`], issue 12), so this pass does not
//! read the shadow maps; without, it filters each light's shadow map itself (3x3 PCF a light).

use skin_graph::{
    ColorLoad, DepthLoad, Handle, Image as GraphImage, ImageInfo, ImageRead, RenderGraph,
};
use skin_shaders::interface::{self as si, FinalVariant, MAX_GAUSSIANS, MAX_LIGHTS};
use skin_vk::{vk, Context, Pipeline};

use super::{camera_targets, FrameInputs, DEPTH};
use crate::harness::{self, Descriptor, HarnessError};

/// The final pass's pipeline for a colour target of `format`, taking the paths `variant` names.
pub(crate) fn pipeline(
    ctx: &Context,
    format: vk::Format,
    variant: FinalVariant,
) -> Result<Pipeline, HarnessError> {
    let targets = camera_targets(&[format]).with_specialization(&variant.constants());
    harness::graphics_pipeline(ctx, &si::FINAL, &targets)
}

/// The graph images the final pass samples.
pub(crate) struct Inputs<'a> {
    /// The blur chain: texture 0 (irradiance) then one per Gaussian after the first.
    pub chain: &'a [Handle<GraphImage>],
    /// Shadow / translucent shadow map per light (read only without `visibility`).
    pub tsm: &'a [Handle<GraphImage>],
    /// The lights' shadow visibility in texture space (dilated with seams on): when given, the
    /// specular's shadows are read from it instead of filtering `tsm` per pixel.
    pub visibility: Option<Handle<GraphImage>>,
    /// The irradiance pass's TSM term.
    pub tsm_term: Handle<GraphImage>,
    /// The stretch-and-thickness texture of each chain texture (thickness per Gaussian; the
    /// rendered stretch for the TSM fade, in mm).
    pub stretch: &'a [Handle<GraphImage>],
    /// The diffuse sum accumulated during the chain ([`super::accumulate`]): when given, the
    /// pass reads it instead of `chain`, `stretch` and `tsm_term`.
    pub accumulated: Option<Handle<GraphImage>>,
}

/// The `final` pass into `target` (`width` x `height`; its colour format is the one
/// `f.pipelines.final_` was built for), cleared to `clear` first or drawn over its contents.
/// `inputs.accumulated` and `inputs.visibility` are given exactly where that pipeline's
/// [`FinalVariant`] reads them (`f.accumulate`, `f.texture_shadows`).
pub(crate) fn declare<'r>(
    rg: &mut RenderGraph<'r>,
    f: FrameInputs<'r>,
    inputs: &Inputs<'_>,
    target: &mut Handle<GraphImage>,
    (width, height): (u32, u32),
    clear: Option<[f32; 4]>,
) {
    let mut depth = rg.create_image(ImageInfo::new("final_depth", width, height, DEPTH));
    let mut pass = rg.add_pass("final");
    // With the sum accumulated, the chain's textures and the TSM term are not read here (and are
    // bound to the black texture), so they need not live until this pass.
    let accumulated = inputs.accumulated;
    let (chain, stretch, tsm_term) = match accumulated {
        Some(_) => (Vec::new(), Vec::new(), None),
        None => (
            inputs.chain.to_vec(),
            inputs.stretch.to_vec(),
            Some(inputs.tsm_term),
        ),
    };
    // With the shadows in texture space the shadow maps are not read here either, so they die
    // after the irradiance pass.
    let visibility = inputs.visibility;
    let tsm = match visibility {
        Some(_) => Vec::new(),
        None => inputs.tsm.to_vec(),
    };
    for h in chain.iter().chain(&tsm).chain(&stretch).chain(&tsm_term) {
        pass.read(h, ImageRead::SampledFragment);
    }
    for h in accumulated.iter().chain(&visibility) {
        pass.read(h, ImageRead::SampledFragment);
    }
    let load = clear.map_or(ColorLoad::Load, ColorLoad::Clear);
    pass.color_attachment(target, load)
        .depth_attachment(&mut depth, DepthLoad::Clear(1.0));
    pass.record(move |pc| {
        let (t, pipeline) = (f.textures, f.pipelines.final_);
        pc.begin_rendering();
        let views = |hs: &[Handle<GraphImage>]| -> Vec<_> {
            hs.iter().map(|h| pc.image(*h).view).collect()
        };
        let chain_views = f.padded_views(&views(&chain), MAX_GAUSSIANS, f.linear);
        let tsm_views = f.padded_views(&views(&tsm), MAX_LIGHTS, f.nearest);
        let stretch_views = f.padded_views(&views(&stretch), MAX_GAUSSIANS, f.linear);
        let black = f.textures.black.view;
        let view_or_black = |h: Option<Handle<GraphImage>>| h.map_or(black, |h| pc.image(h).view);
        harness::bind(pc.ctx, pc.cmd, pipeline);
        harness::push_descriptors(
            pc.ctx,
            pc.cmd,
            pipeline,
            &[
                Descriptor::Uniform(f.uniforms),
                Descriptor::SampledArray(&chain_views),
                Descriptor::Sampled(view_or_black(tsm_term), f.nearest),
                Descriptor::Sampled(t.albedo.view, f.linear),
                Descriptor::Sampled(t.normal.view, f.linear),
                Descriptor::Sampled(t.specular.view, f.linear),
                Descriptor::Sampled(t.beckmann.view, f.linear),
                Descriptor::Sampled(t.rho_dt.view, f.linear),
                Descriptor::SampledArray(&tsm_views),
                Descriptor::SampledArray(&stretch_views),
                Descriptor::Sampled(t.transmission.view, f.linear),
                Descriptor::Sampled(view_or_black(accumulated), f.linear),
                Descriptor::Sampled(view_or_black(visibility), f.linear),
            ],
        );
        f.draw_mesh(pc.ctx, pc.cmd);
        pc.end_rendering();
    });
}
