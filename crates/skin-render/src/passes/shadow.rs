//! `tsm{i}`: the shadow / translucent shadow map of light `i`, rendered from the light's camera
//! (`shadow.vert/.frag`): the light-space depth test plus, per texel, the distance from the light
//! (over the light's depth range, `tsm_encode_distance` in `frame.glsl`) and the (u, v) of the
//! light-facing surface, in [`crate::formats::TSM_FORMAT`] (RGBA16 UNORM) or RGBA32F, which the irradiance and final passes read to find
//! the thickness light travels through and where it entered (REFERENCE.md s. 3).

use skin_graph::{ColorLoad, DepthLoad, Handle, Image as GraphImage, ImageInfo, RenderGraph};
use skin_shaders::interface::{self as si, ShadowPush};
use skin_vk::{Context, Pipeline};

use skin_vk::vk;

use super::{camera_targets, FrameInputs, DEPTH};
use crate::harness::{self, Descriptor, HarnessError};

/// What a map texel that no surface covers holds: (u, v) 0, the far side of the light's depth
/// range, so that `shadow_factor` (`lighting.glsl`) lights every point in range against it without
/// reading w, and w = 0: no surface, so no light through it.
const EMPTY_TSM_TEXEL: [f32; 4] = [0.0, 0.0, 1.0, 0.0];

/// The pass's pipeline into a map of `format` ([`crate::formats::TSM_FORMAT`] or its fallback).
pub(crate) fn pipeline(ctx: &Context, format: vk::Format) -> Result<Pipeline, HarnessError> {
    harness::graphics_pipeline(ctx, &si::SHADOW, &camera_targets(&[format]))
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
        let format = f.pipelines.tsm_format;
        let mut map = rg.create_image(ImageInfo::new(format!("tsm{i}"), size, size, format));
        let mut depth = rg.create_image(ImageInfo::new(format!("tsm{i}_depth"), size, size, DEPTH));
        let mut pass = rg.add_pass(format!("tsm{i}"));
        pass.color_attachment(&mut map, ColorLoad::Clear(EMPTY_TSM_TEXEL))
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
