//! The passes of one skin frame (d'Eon, Luebke & Enderton 2007; GPU Gems 3 ch. 14), one file per
//! pass of the paper. Each file makes its pipeline and declares its graph resources and commands:
//!
//! | file | passes | what (REFERENCE.md s. 3) |
//! |---|---|---|
//! | [`shadow`] | `tsm{i}` | shadow / translucent shadow map per light: depth and (u, v) of the light-facing surface |
//! | [`stretch`] | `stretch` | texels per mm along U and V, from derivatives in texture space |
//! | [`irradiance`] | `irradiance` | lights, shadows, environment, rho_dt, albedo^mix into UV space; the TSM term |
//! | [`seams`] | `dilate` | fill the empty texels around UV islands so the blurs do not bleed black |
//! | [`blur_chain`] | `stretch_blur_{u,v}`, `blur{i}_{u,v}` | the stretch-corrected separable Gaussian chain |
//! | [`final_pass`] | `final` | weighted sum, TSM transmission, albedo^(1-mix), specular |
//! | [`dump`] | `dump {name}` | copies of intermediates for `--dump-passes` (tools, not the paper) |
//!
//! [`FrameInputs`] is everything a pass reads that is not a graph resource: pipelines, samplers,
//! textures, the mesh buffers and the frame's uniforms.

pub(crate) mod blur_chain;
pub(crate) mod dump;
pub(crate) mod final_pass;
pub(crate) mod irradiance;
pub(crate) mod seams;
pub(crate) mod shadow;
pub(crate) mod stretch;

use skin_vk::{vk, Buffer, Context, Pipeline};

use crate::harness::{self, GraphicsTargets, HarnessError};
use crate::material_textures::Textures;

/// Colour format of every texture-space image and of the final image.
pub(crate) const RGBA16F: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
/// Format of a translucent shadow map (depth, u, v of the light-facing surface).
pub(crate) const RGBA32F: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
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

/// Every pipeline of the frame.
pub(crate) struct Pipelines {
    pub shadow: Pipeline,
    pub stretch: Pipeline,
    pub irradiance: Pipeline,
    pub blur: Pipeline,
    pub dilate: Pipeline,
    pub final_: Pipeline,
}

impl Pipelines {
    /// Builds them in frame order; on failure destroys those already built.
    pub fn new(ctx: &Context, seams: bool) -> Result<Pipelines, HarnessError> {
        let makers: [&dyn Fn() -> Result<Pipeline, HarnessError>; 6] = [
            &|| shadow::pipeline(ctx),
            &|| stretch::pipeline(ctx, seams),
            &|| irradiance::pipeline(ctx, seams),
            &|| blur_chain::pipeline(ctx),
            &|| seams::pipeline(ctx),
            &|| final_pass::pipeline(ctx),
        ];
        let [shadow, stretch, irradiance, blur, dilate, final_] =
            harness::create_all(ctx, makers, Context::destroy_pipeline)?;
        Ok(Pipelines {
            shadow,
            stretch,
            irradiance,
            blur,
            dilate,
            final_,
        })
    }

    pub fn destroy(self, ctx: &Context) {
        for p in [
            self.shadow,
            self.stretch,
            self.irradiance,
            self.blur,
            self.dilate,
            self.final_,
        ] {
            ctx.destroy_pipeline(p);
        }
    }
}

/// What the passes of one frame read besides graph resources. `Copy`, so that every record
/// closure can take its own.
#[derive(Clone, Copy)]
pub(crate) struct FrameInputs<'r> {
    pub pipelines: &'r Pipelines,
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
