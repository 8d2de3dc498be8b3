//! `tsm{i}`: the shadow / translucent shadow map of light `i`, rendered from the light's camera
//! (`shadow.vert/.frag`): the light-space depth test plus, per texel, the distance from the light
//! and the (u, v) of the light-facing surface, which the irradiance and final passes read to find
//! the thickness light travels through and where it entered (REFERENCE.md s. 3).

use skin_graph::{ColorLoad, DepthLoad, Handle, Image as GraphImage, ImageInfo, RenderGraph};
use skin_shaders::interface::{self as si, ShadowPush};
use skin_vk::{Context, Pipeline};

use super::{camera_targets, FrameInputs, DEPTH, RGBA32F};
use crate::harness::{self, Descriptor, HarnessError};

pub(crate) fn pipeline(ctx: &Context) -> Result<Pipeline, HarnessError> {
    harness::graphics_pipeline(ctx, &si::SHADOW, &camera_targets(&[RGBA32F]))
}

/// One `tsm{i}` pass per light into a `size`² map; returns the maps (light order).
pub(crate) fn declare<'r>(
    rg: &mut RenderGraph<'r>,
    f: FrameInputs<'r>,
    lights: usize,
    size: u32,
) -> Vec<Handle<GraphImage>> {
    let mut maps = Vec::with_capacity(lights);
    for i in 0..lights {
        let mut map = rg.create_image(ImageInfo::new(format!("tsm{i}"), size, size, RGBA32F));
        let mut depth = rg.create_image(ImageInfo::new(format!("tsm{i}_depth"), size, size, DEPTH));
        let mut pass = rg.add_pass(format!("tsm{i}"));
        pass.color_attachment(&mut map, ColorLoad::Clear([0.0; 4]))
            .depth_attachment(&mut depth, DepthLoad::Clear(1.0));
        pass.record(move |pc| {
            let pipeline = f.pipelines.shadow;
            pc.begin_rendering();
            harness::bind(pc.ctx, pc.cmd, pipeline);
            harness::push_descriptors(pc.ctx, pc.cmd, pipeline, &[Descriptor::Uniform(f.uniforms)]);
            harness::push_constants(pc.ctx, pc.cmd, pipeline, &ShadowPush { light: i as u32 });
            f.draw_mesh(pc.ctx, pc.cmd);
            pc.end_rendering();
        });
        maps.push(map);
    }
    maps
}
