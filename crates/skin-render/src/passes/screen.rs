//! The screen-space method (`[render] method = "screen"`; Jimenez et al. 2015, "Separable Subsurface
//! Scattering", with the depth-aware width of Jimenez et al. 2009 and thin-region transmission from
//! the shadow map of Jimenez et al. 2010): its pipelines and its frame, a short sequence of passes,
//! each in its own file:
//!
//! 1. `tsm{i}` ([`super::shadow`], shared with texture space): the shadow maps;
//! 2. `screen_lit` ([`super::screen_lit`]): the lit diffuse before scattering and the view depth;
//! 3. `screen_blur_x`, `screen_blur_y` ([`super::screen_blur`]): the separable kernel
//!    ([`crate::screen_kernel`]) with the depth-aware width and the follow-surface term;
//! 4. `screen_final` ([`super::screen_final`]): Rd times the blurred diffuse, albedo^(1-mix), exit
//!    rho_dt and the specular, into the frame's target.
//!
//! Same lights, shadows, environment, maps, uniforms and target rules as texture space.

use skin_graph::{Handle, Image as GraphImage, RenderGraph};
use skin_shaders::interface as si;
use skin_vk::{vk, Buffer, Context, Pipeline};

use super::{camera_targets, dump, screen_blur, screen_final, screen_lit, shadow, FrameInputs};
use crate::frame_state::FrameState;
use crate::harness::{self, HarnessError};
use crate::target::FrameTarget;
use skin_vk::Image;

/// Format of the view-depth image (mm, 0 where no skin was drawn).
pub(crate) const SCREEN_DEPTH: vk::Format = vk::Format::R32_SFLOAT;

/// The screen method's pipelines, built when a frame first uses the method and kept: the blur once,
/// the lit pass per light count, the final pass per target format and light count. The light count
/// is both shaders' `LIGHTS` specialization constant, so that their loops over the lights have a
/// fixed length (as the irradiance and final passes of texture space, issue 12).
#[derive(Default)]
pub(crate) struct ScreenPipelines {
    blur: Option<Pipeline>,
    lit: Vec<(u32, Pipeline)>,
    final_: Vec<((vk::Format, u32), Pipeline)>,
}

/// The pipelines of one screen frame.
#[derive(Clone, Copy)]
pub(crate) struct ScreenFramePipelines<'r> {
    pub lit: &'r Pipeline,
    pub blur: &'r Pipeline,
    pub final_: &'r Pipeline,
}

/// The pipeline kept under `key`, if any.
fn find<K: PartialEq>(list: &[(K, Pipeline)], key: K) -> Option<&Pipeline> {
    list.iter().find(|(k, _)| *k == key).map(|(_, p)| p)
}

impl ScreenPipelines {
    /// Build what a frame with `lights` lights into a `format` target needs, unless it exists.
    pub fn ensure(
        &mut self,
        ctx: &Context,
        format: vk::Format,
        lights: u32,
    ) -> Result<(), HarnessError> {
        if self.blur.is_none() {
            self.blur = Some(harness::compute_pipeline(ctx, &si::SCREEN_BLUR)?);
        }
        if find(&self.lit, lights).is_none() {
            let targets = camera_targets(&[super::RGBA16F, SCREEN_DEPTH]);
            let p = harness::graphics_pipeline(
                ctx,
                &si::SCREEN_LIT,
                &targets.with_specialization(&[lights]),
            )?;
            self.lit.push((lights, p));
        }
        if find(&self.final_, (format, lights)).is_none() {
            let targets = camera_targets(&[format]).with_specialization(&[lights]);
            let p = harness::graphics_pipeline(ctx, &si::SCREEN_FINAL, &targets)?;
            self.final_.push(((format, lights), p));
        }
        Ok(())
    }

    /// The pipelines for `lights` lights and a `format` target, `None` unless
    /// [`ScreenPipelines::ensure`] made them.
    pub fn for_frame(&self, format: vk::Format, lights: u32) -> Option<ScreenFramePipelines<'_>> {
        Some(ScreenFramePipelines {
            lit: find(&self.lit, lights)?,
            blur: self.blur.as_ref()?,
            final_: find(&self.final_, (format, lights))?,
        })
    }

    pub fn destroy(self, ctx: &Context) {
        let lit = self.lit.into_iter().map(|(_, p)| p);
        let final_ = self.final_.into_iter().map(|(_, p)| p);
        for p in self.blur.into_iter().chain(lit).chain(final_) {
            ctx.destroy_pipeline(p);
        }
    }
}

/// What the screen passes read besides [`FrameInputs`]: their pipelines and the frame's screen
/// block ([`si::ScreenUniforms`]).
#[derive(Clone, Copy)]
pub(crate) struct ScreenInputs<'r> {
    pub pipelines: ScreenFramePipelines<'r>,
    pub uniforms: &'r Buffer,
}

/// Names (and formats) of what a screen frame can dump for `--dump-passes`, at the target's size.
pub(crate) const DUMPS: [(&str, vk::Format); 4] = [
    ("screen_diffuse", super::RGBA16F),
    ("screen_depth", SCREEN_DEPTH),
    ("screen_blur_x", super::RGBA16F),
    ("screen_blurred", super::RGBA16F),
];

/// Declares one screen frame (see the module docs) into `target`, then the dump copies.
pub(crate) fn declare_frame<'r>(
    rg: &mut RenderGraph<'r>,
    f: FrameInputs<'r>,
    s: ScreenInputs<'r>,
    state: &FrameState,
    target_image: &'r Image,
    target: &FrameTarget,
    dumps: &'r [(String, Image)],
) {
    let scene = &state.scene;
    let size = (target.extent.width, target.extent.height);
    let tsm = shadow::declare(rg, f, scene.lights.len(), scene.render.shadow_size);
    let lit = screen_lit::declare(rg, f, s, size, &tsm);
    let blurred = screen_blur::declare(rg, f, s, size, lit.diffuse, lit.depth);
    let mut out = rg.import_image(target_image, target.initial);
    screen_final::declare(rg, f, s, blurred.y, &tsm, &mut out, size, target.clear);
    rg.export_image(out, target.final_state);

    let mut named: Vec<(String, Handle<GraphImage>)> = Vec::new();
    named.extend(tsm.iter().enumerate().map(|(i, h)| (format!("tsm{i}"), *h)));
    named.push(("screen_diffuse".into(), lit.diffuse));
    named.push(("screen_depth".into(), lit.depth));
    named.push(("screen_blur_x".into(), blurred.x));
    named.push(("screen_blurred".into(), blurred.y));
    dump::declare(rg, dumps, &named);
}
