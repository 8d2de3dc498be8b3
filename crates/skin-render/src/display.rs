//! What a display shows: the final radiance, or any intermediate by the name `--dump-passes`
//! writes it under (all but the RGBA32F `accumulated`), through an exposure and a tone curve, as a pass of the frame graph
//! (`passes/display.rs`), so a viewer or an engine's debug view gets display-ready pixels from
//! the same recorded frame. Set with [`crate::renderer::Renderer::set_display`]; without a
//! display the final pass writes linear radiance into the target as before.
//!
//! Each source is mapped to a displayable value per channel first, `scale * texel + offset`,
//! then multiplied by 2^exposure and tonemapped:
//!
//! | source | channels shown | map | curve |
//! |---|---|---|---|
//! | `final`, `irradiance`, `blur{i}` | rgb radiance (irradiance: E albedo^mix) | 1 | the display's |
//! | `stretch`, `stretch{i}` | texels per mm along U, V; the thickness | densities divided by twice the mesh's mean density (the mean shows 0.5); thickness / 10 mm | clamp |
//! | `tsm{i}` | light-facing (u, v), its distance from the light | u, v as is; distance from the near to the far side of the mesh's bounds onto [0, 1] | clamp |
//! | `tsm_term` | thickness, light-facing (u, v) | thickness / 10 mm; u, v as is | clamp |
//!
//! The output is display-referred: an SRGB target encodes it on write, a UNORM target gets the
//! encoding from the shader, a float target holds the tonemapped values linearly. Square
//! intermediates are drawn as large as the target allows, centred, black around them.

use skin_io::Tonemap;
use skin_shaders::interface::{
    DisplayPush, DISPLAY_TONEMAP_ACES, DISPLAY_TONEMAP_CLAMP, DISPLAY_TONEMAP_REINHARD,
};
use skin_vk::vk;

use crate::frame_state::FrameState;
use crate::passes::display::Plan;
use crate::passes::{RGBA16F, RGBA32F};
use crate::renderer::RenderError;
use crate::target::FrameTarget;

/// Thickness shown as 1 in the `tsm_term` and stretch views (mm).
pub const TSM_TERM_THICKNESS_MM: f32 = 10.0;

/// How a frame is shown (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct Display {
    /// `"final"` or an intermediate's `--dump-passes` name ([`display_sources`]).
    pub source: String,
    /// Exposure in stops: values are multiplied by 2^exposure before the curve.
    pub exposure_stops: f32,
    /// The curve for radiance sources (data sources are clamped).
    pub tonemap: Tonemap,
}

impl Default for Display {
    /// The final image, exposure 0, Reinhard: what `skin render --png` writes.
    fn default() -> Self {
        Display {
            source: "final".into(),
            exposure_stops: 0.0,
            tonemap: Tonemap::Reinhard,
        }
    }
}

/// The images a frame with `lights` lights and `gaussians` Gaussians can show, in the order the
/// viewer steps through them: `irradiance`, `stretch`, `blur1` .. `blur{gaussians-1}`, the
/// stretch maps blurred along them `stretch1` .., `tsm0` .., `tsm_term`, `final`.
pub fn display_sources(lights: usize, gaussians: usize) -> Vec<String> {
    let mut names = vec!["irradiance".to_string(), "stretch".to_string()];
    names.extend((1..gaussians).map(|i| format!("blur{i}")));
    names.extend((1..gaussians).map(|i| format!("stretch{i}")));
    names.extend((0..lights).map(|i| format!("tsm{i}")));
    names.push("tsm_term".into());
    names.push("final".into());
    names
}

/// Checks a display's exposure (finite, within ±64 stops). The source is checked against the
/// frame when it is recorded: one the frame no longer has (after a light or a Gaussian was
/// removed) shows `final`.
pub(crate) fn check(display: &Display) -> Result<(), RenderError> {
    let e = display.exposure_stops;
    if !e.is_finite() {
        return Err(RenderError::NotFinite {
            what: format!("display exposure = {e}"),
        });
    }
    if e.abs() > 64.0 {
        return Err(RenderError::OutOfRange {
            what: "display exposure (stops)",
            value: e,
            range: "-64..=64".into(),
        });
    }
    Ok(())
}

/// What the display pass does for `display` on a frame of `state` into a `target_format` target of
/// `target` pixels, from a source of `source_size` texels (square intermediates) or the target's
/// own size (`None`: the final image). `source` must be one of the frame's sources.
pub(crate) fn plan(
    display: &Display,
    state: &FrameState,
    target_format: vk::Format,
    target: vk::Extent2D,
    source_size: Option<(u32, vk::Format)>,
) -> Plan {
    let (scale, offset, curve) = channel_map(&display.source, display.tonemap, state);
    let exposure = display.exposure_stops.exp2();
    let (w, h) = (target.width as f32, target.height as f32);
    let (rect, linear) = match source_size {
        None => ([0.0, 0.0, w, h], false),
        Some((_, format)) => {
            let side = w.min(h);
            let rect = [(w - side) * 0.5, (h - side) * 0.5, side, side];
            (rect, format != RGBA32F)
        }
    };
    Plan {
        push: DisplayPush {
            scale: scale.map(|s| s * exposure),
            offset: offset.map(|o| o * exposure),
            rect,
            tonemap: match curve {
                Tonemap::Clamp => DISPLAY_TONEMAP_CLAMP,
                Tonemap::Reinhard => DISPLAY_TONEMAP_REINHARD,
                Tonemap::AcesFitted => DISPLAY_TONEMAP_ACES,
            },
            encode_srgb: u32::from(is_unorm(target_format)),
            pad: [0; 2],
        },
        linear,
    }
}

/// The display of one recorded frame: what it shows and the display pass's plan for each kind
/// of image that can be (the final image at the target's size, a square RGBA16F intermediate:
/// irradiance, blurs, stretch maps; a square RGBA32F one: translucent shadow maps, tsm_term).
pub(crate) struct FrameDisplay {
    pub source: String,
    final_: Plan,
    half: Plan,
    float: Plan,
}

impl FrameDisplay {
    pub fn new(display: &Display, state: &FrameState, target: &FrameTarget) -> FrameDisplay {
        let r = &state.scene.render;
        let plan = |size| plan(display, state, target.format, target.extent, size);
        FrameDisplay {
            source: display.source.clone(),
            final_: plan(None),
            half: plan(Some((r.irradiance_size, RGBA16F))),
            float: plan(Some((r.shadow_size, RGBA32F))),
        }
    }

    /// The plan for the intermediate `name` (`None`: the final image).
    pub fn plan_for(&self, name: Option<&str>) -> Plan {
        match name {
            None => self.final_,
            // tsm{i} and tsm_term are RGBA16 UNORM (or RGBA32F): sampled nearest.
            Some(n) if n.starts_with("tsm") => self.float,
            Some(_) => self.half,
        }
    }
}

fn is_unorm(format: vk::Format) -> bool {
    matches!(
        format,
        vk::Format::R8G8B8A8_UNORM | vk::Format::B8G8R8A8_UNORM
    )
}

type ChannelMap = ([f32; 4], [f32; 4], Tonemap);

/// `(scale, offset, curve)` of a source (the module docs' table).
fn channel_map(source: &str, tonemap: Tonemap, state: &FrameState) -> ChannelMap {
    let ones = [1.0; 4];
    let zeros = [0.0; 4];
    if source.starts_with("stretch") {
        let s = 0.5 / state.mean_texels_per_mm().max(1e-6);
        let thickness = 1.0 / TSM_TERM_THICKNESS_MM;
        return ([s, s, thickness, 0.0], zeros, Tonemap::Clamp);
    }
    if source == "tsm_term" {
        // The term stores thickness / TSM_TERM_THICKNESS_RANGE_MM.
        let thickness = crate::formats::TSM_TERM_THICKNESS_RANGE_MM / TSM_TERM_THICKNESS_MM;
        let s = [thickness, 1.0, 1.0, 0.0];
        return (s, zeros, Tonemap::Clamp);
    }
    if source
        .strip_prefix("tsm")
        .is_some_and(|i| i.parse::<usize>().is_ok())
    {
        // The map stores its distance from the near to the far side of the mesh's bounds
        // (`FrameState::light_depth_range`) as [0, 1] already.
        return ([1.0, 1.0, 1.0, 0.0], zeros, Tonemap::Clamp);
    }
    (ones, zeros, tonemap)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sources_follow_the_dump_names_in_viewing_order() {
        assert_eq!(
            display_sources(2, 3),
            [
                "irradiance",
                "stretch",
                "blur1",
                "blur2",
                "stretch1",
                "stretch2",
                "tsm0",
                "tsm1",
                "tsm_term",
                "final"
            ]
        );
    }

    #[test]
    fn exposure_must_be_finite_and_within_64_stops() {
        let with = |e: f32| Display {
            exposure_stops: e,
            ..Display::default()
        };
        assert!(check(&with(3.5)).is_ok());
        assert!(check(&with(f32::NAN)).is_err());
        let err = check(&with(65.0)).unwrap_err().to_string();
        assert!(err.contains("65") && err.contains("-64..=64"), "{err}");
    }
}
