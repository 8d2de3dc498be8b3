//! `display`: one image of the frame (the final radiance or an intermediate) drawn into the
//! target through the exposure, a tone curve and the sRGB encoding (`display.vert` +
//! `display.frag`). A tool of the viewer, not a pass of the paper: with a display set
//! ([`crate::display::Display`]) the final pass renders into a transient RGBA16F image and this
//! pass maps the chosen image to the screen; without one the final pass writes the target itself.

use skin_graph::{ColorLoad, Handle, Image as GraphImage, ImageRead, RenderGraph};
use skin_shaders::interface::{self as si, DisplayPush};
use skin_vk::{vk, Context, Pipeline};

use super::FrameInputs;
use crate::harness::{self, Descriptor, GraphicsTargets, HarnessError};

/// The display pipeline for a colour target of `format` (a full-screen triangle, no vertices).
pub(crate) fn pipeline(ctx: &Context, format: vk::Format) -> Result<Pipeline, HarnessError> {
    let targets = GraphicsTargets {
        mesh_vertices: false,
        ..GraphicsTargets::color(&[format])
    };
    harness::graphics_pipeline(ctx, &si::DISPLAY, &targets)
}

/// What the pass draws: its push constants and whether the source is filtered.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Plan {
    pub push: DisplayPush,
    /// Bilinear (an image of another size than the target); nearest for a 1:1 image and for
    /// RGBA32F images (whose linear filtering is optional).
    pub linear: bool,
}

/// The `display` pass: `source` into `target` (every pixel written).
pub(crate) fn declare<'r>(
    rg: &mut RenderGraph<'r>,
    f: FrameInputs<'r>,
    source: Handle<GraphImage>,
    target: &mut Handle<GraphImage>,
    plan: Plan,
) {
    let mut pass = rg.add_pass("display");
    pass.read(&source, ImageRead::SampledFragment)
        .color_attachment(target, ColorLoad::DontCare);
    pass.record(move |pc| {
        let Some(pipeline) = f.pipelines.display else {
            return;
        };
        let sampler = if plan.linear { f.linear } else { f.nearest };
        pc.begin_rendering();
        harness::bind(pc.ctx, pc.cmd, pipeline);
        harness::push_descriptors(
            pc.ctx,
            pc.cmd,
            pipeline,
            &[Descriptor::Sampled(pc.image(source).view, sampler)],
        );
        harness::push_constants(pc.ctx, pc.cmd, pipeline, &plan.push);
        // SAFETY: inside the pass's dynamic rendering with the display pipeline bound; it has
        // no vertex input, so three vertices need no buffer.
        unsafe { pc.ctx.device().cmd_draw(pc.cmd, 3, 1, 0, 0) };
        pc.end_rendering();
    });
}
