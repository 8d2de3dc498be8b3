//! The passes of one skin frame (d'Eon, Luebke & Enderton 2007; GPU Gems 3 ch. 14), one file per
//! pass of the paper. Each file makes its pipeline and declares its graph resources and commands:
//!
//! | file | passes | what (REFERENCE.md s. 3) |
//! |---|---|---|
//! | [`shadow`] | `tsm{i}` | shadow / translucent shadow map per light: depth and (u, v) of the light-facing surface |
//! | [`irradiance`] | `irradiance` | lights, shadows, environment, rho_dt, albedo^mix into UV space; the stretch map with the thickness; the TSM term; each light's shadow visibility for the specular |
//! | [`seams`] | `dilate` (the first frame at an irradiance size also `gutter_tiles_reset`, `gutter_tiles`) | fill the empty texels around UV islands (irradiance and shadow visibility, in place) so the blurs and the final pass's lookups do not read black, over the 8x8 tiles with a gutter, listed once per mesh and irradiance size |
//! | [`blur_chain`] | `blur{i}_{u,v}` | the stretch-corrected separable Gaussian chain, blurring the stretch map and thickness along (the wide Gaussians on n/2, n/4 textures with `[render] reduced_blur`; from workgroup-shared tiles with `Renderer::set_tiled_blur`; with `[render] lean_chain`, the stretch-and-thickness texture at fewer taps: none with TSM off, the taps spaced by the rendered stretch map, three of seven with TSM on) |
//! | [`accumulate`] | `accumulate{i}` | after each chain texture: its share of the weighted sum and of the TSM transmission added into one texture-space image (issue 12), so the chain's textures die early; with `Renderer::set_fold_accumulate` (off by default) folded into the next step's U pass where that runs on the sum's grid (`blur_chain_acc.comp`), so at full resolution only the last texture's pass remains |
//! | [`final_pass`] | `final` | weighted sum (or the accumulated one), TSM transmission, albedo^(1-mix), specular (its shadows from the texture-space visibility, or per pixel) |
//! | [`dump`] | `dump {name}` | copies of intermediates for `--dump-passes` (tools, not the paper) |
//! | [`display`] | `display` | an image of the frame through exposure and a tone curve into the target (the viewer, not the paper) |
//!
//! The screen-space method (`[render] method = "screen"`, Jimenez et al. 2015) shares `shadow` and
//! has its own passes: [`screen`] (its pipelines and frame), [`screen_lit`], [`screen_blur`],
//! [`screen_final`].
//!
//! [`FrameInputs`] is everything a pass reads that is not a graph resource: pipelines, samplers,
//! textures, the mesh buffers and the frame's uniforms.

pub(crate) mod accumulate;
pub(crate) mod blur_chain;
pub(crate) mod display;
pub(crate) mod dump;
pub(crate) mod final_pass;
pub(crate) mod irradiance;
pub(crate) mod screen;
pub(crate) mod screen_blur;
pub(crate) mod screen_final;
pub(crate) mod screen_lit;
pub mod seams;
pub(crate) mod shadow;

use accumulate::{AccumulateKey, AccumulatePipelines};
use blur_chain::{BlurPipelines, BLUR_KERNELS};
use skin_shaders::interface::{self as si, FinalVariant};
use skin_vk::{vk, Buffer, Context, Pipeline};

use crate::harness::{self, GraphicsTargets, HarnessError};
use crate::material_textures::Textures;

/// Colour format of every texture-space image and of the final image.
pub(crate) const RGBA16F: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
/// The translucent shadow maps' and the TSM term's fallback format ([`crate::formats::TSM_FALLBACK`]).
pub(crate) const RGBA32F: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
/// The lights' shadow visibility in texture space (irradiance pass to final pass, issue 12): one
/// light's 3x3 PCF value k / 9 per component, [`skin_shaders::interface::MAX_LIGHTS`] = 4 of
/// them. 8 bits hold each to within 1/510, far below the lookup's own error (the map is sampled
/// bilinearly at the irradiance's resolution instead of filtered per pixel); every feature used
/// (rendered, stored by the dilation, sampled linearly, copied out) is required by Vulkan.
pub(crate) const VISIBILITY: vk::Format = vk::Format::R8G8B8A8_UNORM;
/// Depth format of the camera and light passes.
pub(crate) const DEPTH: vk::Format = vk::Format::D32_SFLOAT;

/// UV-space raster state: no culling (islands may be mirrored), conservative raster with seams on
/// (so that every texel a triangle touches is lit).
pub(crate) fn uv_targets(formats: &[vk::Format], seams: bool) -> GraphicsTargets {
    GraphicsTargets {
        conservative_raster: seams,
        ..GraphicsTargets::color(formats)
    }
}

/// Camera-space raster state: colour plus a depth test.
pub(crate) fn camera_targets(formats: &[vk::Format]) -> GraphicsTargets {
    GraphicsTargets::color(formats).with_depth(DEPTH)
}

/// The texture-space raster pipelines (the irradiance pass) for one conservative-raster setting,
/// TSM term format and light count.
pub(crate) struct UvPipelines {
    pub seams: bool,
    pub tsm_format: vk::Format,
    pub lights: u32,
    pub irradiance: Pipeline,
}

/// The final pass's variant a new renderer draws with for `lights` lights: the sum accumulated
/// during the chain and the specular's shadows from texture space
/// (`Renderer::set_accumulated_final`, `Renderer::set_texture_space_shadows`).
pub(crate) fn default_final(lights: usize) -> FinalVariant {
    FinalVariant {
        accumulated: true,
        texture_shadows: true,
        lights: lights as u32,
    }
}

/// What selects a frame's pipelines: the seams setting (conservative raster), the TSM term's
/// format, the target's colour format, whether a display pass draws into the target (the final
/// pass then renders RGBA16F), the final pass's variant (whose light count also selects the
/// irradiance pipeline) and the accumulation's key.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct PipelineKey {
    pub seams: bool,
    pub tsm_format: vk::Format,
    pub target_format: vk::Format,
    pub with_display: bool,
    pub final_variant: FinalVariant,
    /// With the final pass's sum accumulated during the chain.
    pub accumulate: Option<AccumulateKey>,
}

impl PipelineKey {
    /// The colour format the final pass renders.
    fn final_format(&self) -> vk::Format {
        if self.with_display {
            RGBA16F
        } else {
            self.target_format
        }
    }
}

/// Every pipeline the frame may use. The texture-space raster passes exist once per
/// conservative-raster setting (seams on / off) and TSM term format, the final pass once per
/// target colour format and [`FinalVariant`], the display pass once per target colour format;
/// each variant is built when first needed and kept, so toggling back costs nothing.
pub(crate) struct Pipelines {
    /// Per translucent-shadow-map format.
    shadow: Vec<(vk::Format, Pipeline)>,
    blur: BlurPipelines,
    /// The blur chain's passes from workgroup-shared tiles ([`blur_chain`]).
    blur_tiled: BlurPipelines,
    /// The lean chain's passes (`blur.comp` without TSM, `blur_chain_lean.comp` with it;
    /// [`blur_chain`]).
    blur_lean: BlurPipelines,
    blur_sparse: BlurPipelines,
    /// The accumulation's, per [`AccumulateKey`] ([`accumulate`]).
    accumulate: Vec<AccumulatePipelines>,
    gutter_tiles: Pipeline,
    dilate: Pipeline,
    /// Per seams setting (conservative raster) and TSM term format.
    uv: Vec<UvPipelines>,
    final_: Vec<((vk::Format, FinalVariant), Pipeline)>,
    display: Vec<(vk::Format, Pipeline)>,
    /// The screen method's, built when a frame first uses it.
    pub screen: screen::ScreenPipelines,
}

/// The pipelines of one frame (seams setting and target format chosen).
#[derive(Clone, Copy)]
pub(crate) struct FramePipelines<'r> {
    pub shadow: &'r Pipeline,
    pub irradiance: &'r Pipeline,
    /// The format `shadow` renders the translucent shadow maps in and `irradiance` the TSM term.
    pub tsm_format: vk::Format,
    pub blur: &'r BlurPipelines,
    pub blur_tiled: &'r BlurPipelines,
    pub blur_lean: &'r BlurPipelines,
    pub blur_sparse: &'r BlurPipelines,
    /// With the sum accumulated during the chain.
    pub accumulate: Option<&'r AccumulatePipelines>,
    pub gutter_tiles: &'r Pipeline,
    pub dilate: &'r Pipeline,
    pub final_: &'r Pipeline,
    /// With a display: the display pass's (the final pass then renders RGBA16F).
    pub display: Option<&'r Pipeline>,
}

impl Pipelines {
    /// The pipelines for `seams`, a TSM term in `tsm_format`, an RGBA16F target drawn by the
    /// final pass's `final_variant` and the accumulation of `accumulate`; on failure destroys
    /// those already built.
    pub fn new(
        ctx: &Context,
        seams: bool,
        tsm_format: vk::Format,
        final_variant: FinalVariant,
        accumulate: AccumulateKey,
    ) -> Result<Pipelines, HarnessError> {
        let makers: [&dyn Fn() -> Result<Pipeline, HarnessError>; 14] = [
            // Each blur program's pipelines in blur_chain::BLUR_KERNELS order (BlurPipelines).
            &|| blur_chain::pipeline(ctx, &si::BLUR_CHAIN, BLUR_KERNELS[0]),
            &|| blur_chain::pipeline(ctx, &si::BLUR_CHAIN, BLUR_KERNELS[1]),
            &|| blur_chain::pipeline(ctx, &si::BLUR_CHAIN, BLUR_KERNELS[2]),
            &|| blur_chain::pipeline(ctx, &si::BLUR_CHAIN_TILED, BLUR_KERNELS[0]),
            &|| blur_chain::pipeline(ctx, &si::BLUR_CHAIN_TILED, BLUR_KERNELS[1]),
            &|| blur_chain::pipeline(ctx, &si::BLUR_CHAIN_TILED, BLUR_KERNELS[2]),
            &|| blur_chain::pipeline(ctx, &si::BLUR, BLUR_KERNELS[0]),
            &|| blur_chain::pipeline(ctx, &si::BLUR, BLUR_KERNELS[1]),
            &|| blur_chain::pipeline(ctx, &si::BLUR, BLUR_KERNELS[2]),
            &|| blur_chain::pipeline(ctx, &si::BLUR_CHAIN_LEAN, BLUR_KERNELS[0]),
            &|| blur_chain::pipeline(ctx, &si::BLUR_CHAIN_LEAN, BLUR_KERNELS[1]),
            &|| blur_chain::pipeline(ctx, &si::BLUR_CHAIN_LEAN, BLUR_KERNELS[2]),
            &|| seams::gutter_tiles_pipeline(ctx),
            &|| seams::pipeline(ctx),
        ];
        let [b0, b1, b2, t0, t1, t2, l0, l1, l2, s0, s1, s2, gutter_tiles, dilate] =
            harness::create_all(ctx, makers, Context::destroy_pipeline)?;
        let (mut blur, mut tiled) = ([b0, b1, b2].into_iter(), [t0, t1, t2].into_iter());
        let (mut lean, mut sparse) = ([l0, l1, l2].into_iter(), [s0, s1, s2].into_iter());
        let mut p = Pipelines {
            shadow: Vec::new(),
            blur: BlurPipelines::from_built(|| blur.next().expect("three built")),
            blur_tiled: BlurPipelines::from_built(|| tiled.next().expect("three built")),
            blur_lean: BlurPipelines::from_built(|| lean.next().expect("three built")),
            blur_sparse: BlurPipelines::from_built(|| sparse.next().expect("three built")),
            accumulate: Vec::new(),
            gutter_tiles,
            dilate,
            uv: Vec::new(),
            final_: Vec::new(),
            display: Vec::new(),
            screen: Default::default(),
        };
        let more = p
            .ensure_uv(ctx, seams, tsm_format, final_variant.lights)
            .and_then(|()| p.ensure_final(ctx, RGBA16F, final_variant))
            .and_then(|()| p.ensure_accumulate(ctx, accumulate));
        match more {
            Ok(()) => Ok(p),
            Err(e) => {
                p.destroy(ctx);
                Err(e)
            }
        }
    }

    /// Build what a frame of `key` needs unless it exists: the shadow map and irradiance
    /// pipelines, the display pass's with a display, the final pass's.
    pub fn ensure_for(&mut self, ctx: &Context, key: &PipelineKey) -> Result<(), HarnessError> {
        self.ensure_uv(ctx, key.seams, key.tsm_format, key.final_variant.lights)?;
        if key.with_display {
            self.ensure_display(ctx, key.target_format)?;
        }
        if let Some(a) = key.accumulate {
            self.ensure_accumulate(ctx, a)?;
        }
        self.ensure_final(ctx, key.final_format(), key.final_variant)
    }

    /// Build the shadow map pipeline for `tsm_format` and the irradiance pipeline for `seams`,
    /// `tsm_format` and `lights` lights unless they exist.
    pub fn ensure_uv(
        &mut self,
        ctx: &Context,
        seams: bool,
        tsm_format: vk::Format,
        lights: u32,
    ) -> Result<(), HarnessError> {
        if !self.shadow.iter().any(|(f, _)| *f == tsm_format) {
            let shadow = shadow::pipeline(ctx, tsm_format)?;
            self.shadow.push((tsm_format, shadow));
        }
        if self.uv_for(seams, tsm_format, lights).is_none() {
            let irradiance = irradiance::pipeline(ctx, seams, tsm_format, lights)?;
            self.uv.push(UvPipelines {
                seams,
                tsm_format,
                lights,
                irradiance,
            });
        }
        Ok(())
    }

    fn uv_for(&self, seams: bool, tsm_format: vk::Format, lights: u32) -> Option<&UvPipelines> {
        self.uv
            .iter()
            .find(|p| p.seams == seams && p.tsm_format == tsm_format && p.lights == lights)
    }

    /// Build the final pass's pipeline for a `format` target and `variant` unless it exists.
    pub fn ensure_final(
        &mut self,
        ctx: &Context,
        format: vk::Format,
        variant: FinalVariant,
    ) -> Result<(), HarnessError> {
        if !self.final_.iter().any(|(k, _)| *k == (format, variant)) {
            let pipeline = final_pass::pipeline(ctx, format, variant)?;
            self.final_.push(((format, variant), pipeline));
        }
        Ok(())
    }

    /// Build the accumulation's pipelines for `key` unless they exist.
    pub fn ensure_accumulate(
        &mut self,
        ctx: &Context,
        key: AccumulateKey,
    ) -> Result<(), HarnessError> {
        if !self.accumulate.iter().any(|p| p.key == key) {
            let pipelines = AccumulatePipelines::new(ctx, key)?;
            self.accumulate.push(pipelines);
        }
        Ok(())
    }

    /// Build the display pass's pipeline for a `format` target unless it exists.
    pub fn ensure_display(
        &mut self,
        ctx: &Context,
        format: vk::Format,
    ) -> Result<(), HarnessError> {
        if !self.display.iter().any(|(f, _)| *f == format) {
            let pipeline = display::pipeline(ctx, format)?;
            self.display.push((format, pipeline));
        }
        Ok(())
    }

    /// The pipelines of a frame of `key`, `None` unless [`Pipelines::ensure_for`] made them.
    pub fn for_frame(&self, key: &PipelineKey) -> Option<FramePipelines<'_>> {
        let uv = self.uv_for(key.seams, key.tsm_format, key.final_variant.lights)?;
        let shadow = self.shadow.iter().find(|(f, _)| *f == key.tsm_format)?;
        let display = match key.with_display {
            true => Some(
                &self
                    .display
                    .iter()
                    .find(|(f, _)| *f == key.target_format)?
                    .1,
            ),
            false => None,
        };
        let final_key = (key.final_format(), key.final_variant);
        let final_ = self.final_.iter().find(|(k, _)| *k == final_key)?;
        let accumulate = match key.accumulate {
            Some(a) => Some(self.accumulate.iter().find(|p| p.key == a)?),
            None => None,
        };
        Some(FramePipelines {
            shadow: &shadow.1,
            irradiance: &uv.irradiance,
            tsm_format: key.tsm_format,
            blur: &self.blur,
            blur_tiled: &self.blur_tiled,
            blur_lean: &self.blur_lean,
            blur_sparse: &self.blur_sparse,
            accumulate,
            gutter_tiles: &self.gutter_tiles,
            dilate: &self.dilate,
            final_: &final_.1,
            display,
        })
    }

    pub fn destroy(self, ctx: &Context) {
        for blur in [self.blur, self.blur_tiled, self.blur_lean, self.blur_sparse] {
            blur.destroy(ctx);
        }
        for acc in self.accumulate {
            acc.destroy(ctx);
        }
        for p in [self.gutter_tiles, self.dilate] {
            ctx.destroy_pipeline(p);
        }
        for uv in self.uv {
            ctx.destroy_pipeline(uv.irradiance);
        }
        let per_format = self.display.into_iter().chain(self.shadow);
        for p in self
            .final_
            .into_iter()
            .map(|(_, p)| p)
            .chain(per_format.map(|(_, p)| p))
        {
            ctx.destroy_pipeline(p);
        }
        self.screen.destroy(ctx);
    }
}

/// What the passes of one frame read besides graph resources. `Copy`, so that every record
/// closure can take its own.
#[derive(Clone, Copy)]
pub(crate) struct FrameInputs<'r> {
    pub pipelines: FramePipelines<'r>,
    pub textures: &'r Textures,
    /// Bilinear, clamp to edge.
    pub linear: vk::Sampler,
    /// Nearest, clamp to edge (shadow maps, the TSM term, dilation).
    pub nearest: vk::Sampler,
    /// The frame's uniform block (`frame.glsl`).
    pub uniforms: &'r Buffer,
    pub vertices: &'r Buffer,
    pub indices: &'r Buffer,
    pub index_count: u32,
    /// With seams on: the gutter tiles of the frame's irradiance size ([`seams`]) and whether
    /// this frame lists them.
    pub gutter: Option<seams::FrameGutter<'r>>,
    /// The final pass's diffuse sum accumulated during the chain ([`accumulate`]).
    pub accumulate: bool,
    /// With `accumulate`, each share added by the U pass that reads its chain texture where
    /// that pass runs on the sum's grid, not by a pass of its own ([`blur_chain::declare`]).
    pub fold_accumulate: bool,
    /// The blur chain's passes from workgroup-shared tiles ([`blur_chain`]).
    pub tiled_blur: bool,
    /// The final pass's specular shadows read from the irradiance pass's shadow visibility
    /// ([`irradiance::Irradiance::visibility`]) instead of each light's shadow map per pixel.
    pub texture_shadows: bool,
}

impl FrameInputs<'_> {
    /// Draw the mesh (inside a pass's dynamic rendering, pipeline bound).
    pub fn draw_mesh(&self, ctx: &Context, cmd: vk::CommandBuffer) {
        harness::draw_indexed(ctx, cmd, self.vertices, self.indices, self.index_count);
    }

    /// `views` followed by the black texture up to `len` entries (unused array slots), all
    /// sampled with `sampler`.
    pub fn padded_views(
        &self,
        views: &[vk::ImageView],
        len: usize,
        sampler: vk::Sampler,
    ) -> Vec<(vk::ImageView, vk::Sampler)> {
        let mut v: Vec<_> = views.iter().map(|&view| (view, sampler)).collect();
        v.resize(len, (self.textures.black.view, sampler));
        v
    }
}
