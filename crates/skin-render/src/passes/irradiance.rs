//! `irradiance`: the light arriving at the skin, rasterised into texture space
//! (`uv_space.vert` + `irradiance.frag`): every light with its shadow, the environment (order-2
//! SH), the normal map, the energy the specular lobe leaves (rho_dt) and albedo^mix before
//! scattering (REFERENCE.md s. 3). The same raster writes two more targets:
//! - the stretch map (texels per mm along U and V, from the derivatives of the world position,
//!   recomputed every frame so it follows a deforming mesh), with the thickness through the
//!   object and its weight beside it, for the blur chain to blur along with the irradiance;
//! - the translucent-shadow-map term for the final pass: the thickness to the nearest
//!   light-facing surface, that surface's (u, v), and how far this surface faces away from the
//!   light, in [`crate::formats::TSM_FORMAT`] (RGBA16 UNORM: the (u, v) to 2^-16 of the map,
//!   where half floats rounded it by up to two texels at 4096; the thickness over
//!   [`crate::formats::TSM_TERM_THICKNESS_RANGE_MM`]), or RGBA32F where the device lacks it;
//! - each light's shadow visibility, the very `shadow_factor` (3x3 PCF) its irradiance took, in
//!   [`super::VISIBILITY`] (RGBA8 UNORM, light i in component i, 1 past the frame's lights), so
//!   that the final pass's specular reads its shadows with one bilinear fetch (issue 12).

use skin_graph::{ColorLoad, Handle, Image as GraphImage, ImageInfo, ImageRead, RenderGraph};
use skin_shaders::interface::{self as si, MAX_LIGHTS};
use skin_vk::{Context, Pipeline};

use skin_vk::vk;

use super::{uv_targets, FrameInputs, RGBA16F, VISIBILITY};
use crate::harness::{self, Descriptor, HarnessError};

/// The pass's pipeline, its TSM term rendered in `tsm_format`.
/// The pass's pipeline for `seams` (conservative raster), a TSM term in `tsm_format` and
/// `lights` lights (`irradiance.frag`'s `LIGHTS`: a loop of fixed length over them; with the count
/// from the uniform block the pass took 1.46x as long on lavapipe, issue 12).
pub(crate) fn pipeline(
    ctx: &Context,
    seams: bool,
    tsm_format: vk::Format,
    lights: u32,
) -> Result<Pipeline, HarnessError> {
    let targets = uv_targets(&[RGBA16F, RGBA16F, tsm_format, VISIBILITY], seams);
    harness::graphics_pipeline(
        ctx,
        &si::IRRADIANCE,
        &targets.with_specialization(&[lights]),
    )
}

/// What the pass writes.
pub(crate) struct Irradiance {
    /// rgb: E albedo^mix; a: coverage (0 outside every UV island).
    pub irradiance: Handle<GraphImage>,
    /// xy: texels per mm along U and V; z: thickness mm; w: its weight (0 = no transmission).
    pub stretch: Handle<GraphImage>,
    /// x: thickness / [`crate::formats::TSM_TERM_THICKNESS_RANGE_MM`], yz: (u, v) where the light
    /// entered, w: weight (0 = no transmission).
    pub tsm_term: Handle<GraphImage>,
    /// Component i: light i's shadow visibility (`shadow_factor`, 1 = lit); written every
    /// frame, read by the final pass only with [`FrameInputs::texture_shadows`] (otherwise it
    /// lives for this pass alone and aliases other transients).
    pub visibility: Handle<GraphImage>,
}

/// The `irradiance` pass into four `n`² images, reading the lights' shadow maps `tsm`.
pub(crate) fn declare<'r>(
    rg: &mut RenderGraph<'r>,
    f: FrameInputs<'r>,
    n: u32,
    tsm: &[Handle<GraphImage>],
) -> Irradiance {
    let mut irradiance = rg.create_image(ImageInfo::new("irradiance", n, n, RGBA16F));
    let mut stretch = rg.create_image(ImageInfo::new("stretch", n, n, RGBA16F));
    let format = f.pipelines.tsm_format;
    let mut tsm_term = rg.create_image(ImageInfo::new("tsm_term", n, n, format));
    let mut visibility = rg.create_image(ImageInfo::new("shadow_visibility", n, n, VISIBILITY));
    let mut pass = rg.add_pass("irradiance");
    for map in tsm {
        pass.read(map, ImageRead::SampledFragment);
    }
    pass.color_attachment(&mut irradiance, ColorLoad::Clear([0.0; 4]))
        .color_attachment(&mut stretch, ColorLoad::Clear([0.0; 4]))
        .color_attachment(&mut tsm_term, ColorLoad::Clear([0.0; 4]))
        .color_attachment(&mut visibility, ColorLoad::Clear([1.0; 4]));
    let tsm = tsm.to_vec();
    pass.record(move |pc| {
        let pipeline = f.pipelines.irradiance;
        pc.begin_rendering();
        let tsm_views: Vec<_> = tsm.iter().map(|h| pc.image(*h).view).collect();
        let tsm_views = f.padded_views(&tsm_views, MAX_LIGHTS, f.nearest);
        harness::bind(pc.ctx, pc.cmd, pipeline);
        harness::push_descriptors(
            pc.ctx,
            pc.cmd,
            pipeline,
            &lighting_descriptors(&f, &tsm_views),
        );
        f.draw_mesh(pc.ctx, pc.cmd);
        pc.end_rendering();
    });
    Irradiance {
        irradiance,
        stretch,
        tsm_term,
        visibility,
    }
}

/// Bindings 0 to 5 of `irradiance.frag`, which `screen_lit.frag` shares (the interface's lit
/// inputs: they feed the same `lighting.glsl` functions): the frame block, the lights' shadow
/// maps (`tsm_views`, padded to [`MAX_LIGHTS`]), the albedo, normal and specular maps and the
/// rho_dt table.
pub(super) fn lighting_descriptors<'a>(
    f: &FrameInputs<'a>,
    tsm_views: &'a [(vk::ImageView, vk::Sampler)],
) -> [Descriptor<'a>; 6] {
    let t = f.textures;
    [
        Descriptor::Uniform(f.uniforms),
        Descriptor::SampledArray(tsm_views),
        Descriptor::Sampled(t.albedo.view, f.linear),
        Descriptor::Sampled(t.normal.view, f.linear),
        Descriptor::Sampled(t.specular.view, f.linear),
        Descriptor::Sampled(t.rho_dt.view, f.linear),
    ]
}
