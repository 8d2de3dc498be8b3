//! `screen_final`: the last pass of the screen method (`camera.vert` + `screen_final.frag`): as the
//! texture-space final pass, but the scattered light is Rd times the blurred screen-space diffuse
//! at this pixel; then albedo^(1-mix), the energy the specular lobe leaves on the way out and the
//! Kelemen / Szirmay-Kalos specular. Linear radiance into the frame's target, depth-tested against
//! a transient depth image.

use skin_graph::{
    ColorLoad, DepthLoad, Handle, Image as GraphImage, ImageInfo, ImageRead, RenderGraph,
};
use skin_shaders::interface::MAX_LIGHTS;

use super::screen::ScreenInputs;
use super::{FrameInputs, DEPTH};
use crate::harness::{self, Descriptor};

/// The `screen_final` pass into `target` (`width` x `height`), cleared to `clear` first or drawn
/// over its contents.
#[allow(clippy::too_many_arguments)]
pub(crate) fn declare<'r>(
    rg: &mut RenderGraph<'r>,
    f: FrameInputs<'r>,
    s: ScreenInputs<'r>,
    blurred: Handle<GraphImage>,
    tsm: &[Handle<GraphImage>],
    target: &mut Handle<GraphImage>,
    (width, height): (u32, u32),
    clear: Option<[f32; 4]>,
) {
    let mut depth = rg.create_image(ImageInfo::new("screen_final_depth", width, height, DEPTH));
    let mut pass = rg.add_pass("screen_final");
    pass.read(&blurred, ImageRead::SampledFragment);
    for h in tsm {
        pass.read(h, ImageRead::SampledFragment);
    }
    let load = clear.map_or(ColorLoad::Load, ColorLoad::Clear);
    pass.color_attachment(target, load)
        .depth_attachment(&mut depth, DepthLoad::Clear(1.0));
    let tsm = tsm.to_vec();
    pass.record(move |pc| {
        let (t, pipeline) = (f.textures, s.pipelines.final_);
        pc.begin_rendering();
        let tsm_views: Vec<_> = tsm.iter().map(|h| pc.image(*h).view).collect();
        let tsm_views = f.padded_views(&tsm_views, MAX_LIGHTS, f.nearest);
        harness::bind(pc.ctx, pc.cmd, pipeline);
        harness::push_descriptors(
            pc.ctx,
            pc.cmd,
            pipeline,
            &[
                Descriptor::Uniform(f.uniforms),
                Descriptor::Sampled(pc.image(blurred).view, f.nearest),
                Descriptor::Sampled(t.albedo.view, f.linear),
                Descriptor::Sampled(t.normal.view, f.linear),
                Descriptor::Sampled(t.specular.view, f.linear),
                Descriptor::Sampled(t.beckmann.view, f.linear),
                Descriptor::Sampled(t.rho_dt.view, f.linear),
                Descriptor::SampledArray(&tsm_views),
                Descriptor::Uniform(s.uniforms),
            ],
        );
        f.draw_mesh(pc.ctx, pc.cmd);
        pc.end_rendering();
    });
}
