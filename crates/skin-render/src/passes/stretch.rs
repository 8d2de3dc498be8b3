//! `stretch`: the stretch map, rasterised into texture space (`stretch.vert/.frag`). Texel (u, v)
//! holds how many irradiance texels one mm of surface spans along U and along V there,
//! s / |dFdx(world position)| and s / |dFdy(world position)| (REFERENCE.md s. 3). The blur chain
//! scales its tap spacing by it, so that a blur of sigma mm is sigma mm wide on the surface
//! everywhere. It is recomputed every frame, so it follows a deforming mesh.

use skin_graph::{ColorLoad, Handle, Image as GraphImage, ImageInfo, RenderGraph};
use skin_shaders::interface as si;
use skin_vk::{Context, Pipeline};

use super::{uv_targets, FrameInputs, RGBA16F};
use crate::harness::{self, HarnessError};

pub(crate) fn pipeline(ctx: &Context, seams: bool) -> Result<Pipeline, HarnessError> {
    harness::graphics_pipeline(ctx, &si::STRETCH, &uv_targets(&[RGBA16F], seams))
}

/// The `stretch` pass into an `n`² map; returns the map.
pub(crate) fn declare<'r>(
    rg: &mut RenderGraph<'r>,
    f: FrameInputs<'r>,
    n: u32,
) -> Handle<GraphImage> {
    let mut stretch = rg.create_image(ImageInfo::new("stretch", n, n, RGBA16F));
    let mut pass = rg.add_pass("stretch");
    pass.color_attachment(&mut stretch, ColorLoad::Clear([0.0; 4]));
    pass.record(move |pc| {
        pc.begin_rendering();
        harness::bind(pc.ctx, pc.cmd, f.pipelines.stretch);
        f.draw_mesh(pc.ctx, pc.cmd);
        pc.end_rendering();
    });
    stretch
}
