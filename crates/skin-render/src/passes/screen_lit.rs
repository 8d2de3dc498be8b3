//! `screen_lit`: the first pass of the screen method (`camera.vert` + `screen_lit.frag`): the lit
//! diffuse as the camera sees it, before scattering, with the texture-space irradiance pass's
//! lighting (every light with its shadow, the environment as order-2 SH, the normal map, rho_dt,
//! albedo^mix), plus the light through thin regions found from the shadow maps (Jimenez et al.
//! 2010; the thin-region weights of [`crate::transmission`], as texture space), and the view depth in mm that the blur sizes its kernel by.

use skin_graph::{
    ColorLoad, DepthLoad, Handle, Image as GraphImage, ImageInfo, ImageRead, RenderGraph,
};
use skin_shaders::interface::MAX_LIGHTS;

use super::irradiance::lighting_descriptors;
use super::screen::{ScreenInputs, SCREEN_DEPTH};
use super::{FrameInputs, DEPTH, RGBA16F};
use crate::harness::{self, Descriptor};

/// What the pass writes, at the target's size.
pub(crate) struct ScreenLit {
    /// rgb: (E + E_through T(d) / Rd) albedo^mix; a: 1 on the skin, 0 elsewhere.
    pub diffuse: Handle<GraphImage>,
    /// View depth in mm, 0 where no skin was drawn.
    pub depth: Handle<GraphImage>,
}

/// The `screen_lit` pass at `width` x `height`, reading the lights' shadow maps `tsm`.
pub(crate) fn declare<'r>(
    rg: &mut RenderGraph<'r>,
    f: FrameInputs<'r>,
    s: ScreenInputs<'r>,
    (width, height): (u32, u32),
    tsm: &[Handle<GraphImage>],
) -> ScreenLit {
    let mut diffuse = rg.create_image(ImageInfo::new("screen_diffuse", width, height, RGBA16F));
    let mut depth = rg.create_image(ImageInfo::new("screen_depth", width, height, SCREEN_DEPTH));
    let mut zbuffer = rg.create_image(ImageInfo::new("screen_zbuffer", width, height, DEPTH));
    let mut pass = rg.add_pass("screen_lit");
    for map in tsm {
        pass.read(map, ImageRead::SampledFragment);
    }
    pass.color_attachment(&mut diffuse, ColorLoad::Clear([0.0; 4]))
        .color_attachment(&mut depth, ColorLoad::Clear([0.0; 4]))
        .depth_attachment(&mut zbuffer, DepthLoad::Clear(1.0));
    let tsm = tsm.to_vec();
    pass.record(move |pc| {
        let (t, pipeline) = (f.textures, s.pipelines.lit);
        pc.begin_rendering();
        let tsm_views: Vec<_> = tsm.iter().map(|h| pc.image(*h).view).collect();
        let tsm_views = f.padded_views(&tsm_views, MAX_LIGHTS, f.nearest);
        harness::bind(pc.ctx, pc.cmd, pipeline);
        // The irradiance pass's lighting inputs, then the screen block and the thin-region table.
        let lit = lighting_descriptors(&f, &tsm_views);
        let screen = [
            Descriptor::Uniform(s.uniforms),
            Descriptor::Sampled(t.transmission.view, f.linear),
        ];
        harness::push_descriptors(pc.ctx, pc.cmd, pipeline, &[&lit[..], &screen[..]].concat());
        f.draw_mesh(pc.ctx, pc.cmd);
        pc.end_rendering();
    });
    ScreenLit { diffuse, depth }
}
