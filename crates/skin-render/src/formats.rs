//! Every image format the renderer uses, what it needs of each, and a check at creation that the
//! device has it ([`check_device_formats`]), so a device that lacks a feature gets an error naming
//! the format, the feature and what needs it, never undefined sampling.
//!
//! The formats are picked so that every feature used is one that Vulkan 1.3 requires of every
//! device ("Required Format Support" in the spec's Formats chapter), except the depth format
//! (either D32_SFLOAT or X8_D24 is required, not both). In particular nothing 32-bit is filtered
//! linearly: `SAMPLED_IMAGE_FILTER_LINEAR` is optional for 32-bit floats. So the lookup tables and
//! the constant textures are 16-bit floats (the tables' precision is measured in
//! `tests/tables.rs`; a constant is within 2^-11 of its value), and the translucent shadow maps
//! and the TSM term are only ever sampled with a nearest filter.
//!
//! The translucent shadow maps and the TSM term ([`TSM_FORMAT`]) are the one format that is
//! optional: RGBA16 UNORM holds their (u, v) to 1/65535 of the map, a map's distance to 1/65535 of
//! the mesh's bounding box along the light's axis, and halves their memory against RGBA32F, but
//! Vulkan requires none of its features. [`tsm_format`] picks it where the device has what it
//! needs and falls back to RGBA32F (the same values: distances and thickness are stored over
//! their ranges either way) with a note saying so.

use skin_vk::{vk, Context};

use crate::passes::{DEPTH, RGBA16F, RGBA32F};

/// Lookup tables (Beckmann, rho_dt), sampled with linear filtering.
pub const TABLE_FORMAT: vk::Format = vk::Format::R16_SFLOAT;
/// The thin-region weights ([`crate::transmission`]), sampled with linear filtering.
pub const TRANSMISSION_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
/// 1x1 textures of a constant (albedo, normal or specular map given as a value; the black
/// stand-in for unused slots), sampled with linear filtering.
pub const CONSTANT_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;

/// The translucent shadow maps ((u, v), distance over `FrameState::light_depth_range`, coverage)
/// and the TSM term (irradiance pass to final pass: thickness / range, far (u, v), weight): 16-bit
/// unsigned normalised, 2^-16 of the map in (u, v) (never half floats: issue 13 item 20).
pub const TSM_FORMAT: vk::Format = vk::Format::R16G16B16A16_UNORM;
/// The TSM term stores thickness / this (mm), clamped to 1 (`irradiance.frag`'s
/// `TSM_TERM_THICKNESS_RANGE_MM`): 0.0015 mm steps in RGBA16 UNORM. The final pass does not read
/// it (each Gaussian takes the blurred thickness of the stretch maps); `--dump-passes` and the
/// display scale it back to mm, so a thickness beyond 100 mm, which transmits nothing, reads 100.
pub const TSM_TERM_THICKNESS_RANGE_MM: f32 = 100.0;
/// What the shadow maps and the TSM term fall back to where the device lacks a feature of [`TSM_FORMAT`].
pub const TSM_FALLBACK: vk::Format = RGBA32F;

/// What the shadow maps and the TSM term need of their format: rendered (the shadow and the
/// irradiance pass), sampled with a nearest filter, copied out by `--dump-passes`.
pub fn tsm_features() -> vk::FormatFeatureFlags {
    use vk::FormatFeatureFlags as F;
    F::COLOR_ATTACHMENT | F::SAMPLED_IMAGE | F::TRANSFER_SRC
}

/// The format of the shadow maps and the TSM term on a device whose optimal-tiling features are `features_of`:
/// [`TSM_FORMAT`], or [`TSM_FALLBACK`] with a note naming what was missing.
pub fn tsm_format(
    features_of: impl Fn(vk::Format) -> vk::FormatFeatureFlags,
) -> (vk::Format, Option<String>) {
    let missing = tsm_features() & !features_of(TSM_FORMAT);
    if missing.is_empty() {
        (TSM_FORMAT, None)
    } else {
        let note = format!(
            "{TSM_FORMAT:?} lacks {missing:?} (optimal tiling): the shadow maps and the TSM term fall back to \
             {TSM_FALLBACK:?} (twice the memory, the same values)"
        );
        (TSM_FALLBACK, Some(note))
    }
}

/// [`tsm_format`] on the context's device.
pub fn device_tsm_format(ctx: &Context) -> (vk::Format, Option<String>) {
    tsm_format(|format| device_features(ctx, format))
}

/// Optimal-tiling features of `format` on the context's device.
fn device_features(ctx: &Context, format: vk::Format) -> vk::FormatFeatureFlags {
    // SAFETY: a format query on the context's own, live physical device.
    unsafe {
        ctx.instance()
            .get_physical_device_format_properties(ctx.physical_device(), format)
    }
    .optimal_tiling_features
}

/// One use of a format: the optimal-tiling features it needs, and by whom.
#[derive(Debug, Clone, Copy)]
pub struct FormatUse {
    pub format: vk::Format,
    pub features: vk::FormatFeatureFlags,
    pub what: &'static str,
}

/// Every format the renderer creates images in, with what it needs of it.
pub fn renderer_format_uses() -> Vec<FormatUse> {
    use vk::FormatFeatureFlags as F;
    let transfer = F::TRANSFER_SRC | F::TRANSFER_DST;
    let u = |format, features, what| FormatUse {
        format,
        features,
        what,
    };
    vec![
        u(
            RGBA16F,
            F::COLOR_ATTACHMENT | F::SAMPLED_IMAGE | F::SAMPLED_IMAGE_FILTER_LINEAR | transfer,
            "the irradiance, the stretch map and the final image (rendered, then sampled linearly)",
        ),
        u(
            RGBA16F,
            F::STORAGE_IMAGE | F::SAMPLED_IMAGE | F::SAMPLED_IMAGE_FILTER_LINEAR,
            "the blur chain (written by compute, sampled linearly)",
        ),
        u(
            RGBA32F,
            F::COLOR_ATTACHMENT | F::SAMPLED_IMAGE | transfer,
            "the fallback of the translucent shadow maps and the TSM term (sampled with a nearest filter)",
        ),
        u(
            DEPTH,
            F::DEPTH_STENCIL_ATTACHMENT,
            "the depth buffers of the shadow and camera passes",
        ),
        u(
            TABLE_FORMAT,
            F::SAMPLED_IMAGE | F::SAMPLED_IMAGE_FILTER_LINEAR | F::TRANSFER_DST,
            "the Beckmann and rho_dt lookup tables (sampled linearly)",
        ),
        u(
            TRANSMISSION_FORMAT,
            F::SAMPLED_IMAGE | F::SAMPLED_IMAGE_FILTER_LINEAR | F::TRANSFER_DST,
            "the thin-region weights of each Gaussian over thickness (sampled linearly)",
        ),
        u(
            CONSTANT_FORMAT,
            F::SAMPLED_IMAGE | F::SAMPLED_IMAGE_FILTER_LINEAR | F::TRANSFER_DST,
            "constant material maps and the black stand-in (sampled linearly)",
        ),
        u(
            vk::Format::R8G8B8A8_SRGB,
            F::SAMPLED_IMAGE | F::SAMPLED_IMAGE_FILTER_LINEAR | F::BLIT_SRC | F::BLIT_DST,
            "albedo maps (mipmapped by linear blits, sampled linearly)",
        ),
        u(
            vk::Format::R8G8B8A8_UNORM,
            F::SAMPLED_IMAGE | F::SAMPLED_IMAGE_FILTER_LINEAR | F::BLIT_SRC | F::BLIT_DST,
            "normal and specular maps (mipmapped by linear blits, sampled linearly)",
        ),
        u(
            crate::passes::VISIBILITY,
            F::COLOR_ATTACHMENT
                | F::STORAGE_IMAGE
                | F::SAMPLED_IMAGE
                | F::SAMPLED_IMAGE_FILTER_LINEAR
                | F::TRANSFER_SRC,
            "the lights' shadow visibility in texture space (rendered, dilated by compute, sampled linearly)",
        ),
    ]
}

/// The uses whose features `features_of(format)` lacks, as one message per use naming the
/// format, the missing features and what needs them (empty when every use is supported).
pub fn missing_features(
    uses: &[FormatUse],
    features_of: impl Fn(vk::Format) -> vk::FormatFeatureFlags,
) -> Vec<String> {
    uses.iter()
        .filter_map(|u| {
            let missing = u.features & !features_of(u.format);
            (!missing.is_empty()).then(|| {
                format!(
                    "{:?} lacks {missing:?} (optimal tiling), needed by {}",
                    u.format, u.what
                )
            })
        })
        .collect()
}

/// Checks every format of [`renderer_format_uses`] on the context's device; the error names the
/// device and each missing feature.
pub fn check_device_formats(ctx: &Context) -> Result<(), String> {
    let missing = missing_features(&renderer_format_uses(), |f| device_features(ctx, f));
    if missing.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "device {:?} cannot run the renderer: {}",
            ctx.device_info().name,
            missing.join("; ")
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vk::Format as Fmt;
    use vk::FormatFeatureFlags as F;

    /// Optimal-tiling features Vulkan 1.3 requires of every device for the formats used here
    /// ("Required Format Support", tables for 8-, 16- and 32-bit components; the TRANSFER bits
    /// follow from SAMPLED_IMAGE / attachment support since Vulkan 1.1). D32_SFLOAT is absent: the
    /// spec requires D32_SFLOAT or X8_D24_UNORM_PACK32 as a depth attachment, not both.
    fn required_by_vulkan(format: Fmt) -> F {
        let transfer = F::TRANSFER_SRC | F::TRANSFER_DST;
        let blit = F::BLIT_SRC | F::BLIT_DST;
        match format {
            Fmt::R16G16B16A16_SFLOAT => {
                F::SAMPLED_IMAGE
                    | F::SAMPLED_IMAGE_FILTER_LINEAR
                    | F::STORAGE_IMAGE
                    | F::COLOR_ATTACHMENT
                    | F::COLOR_ATTACHMENT_BLEND
                    | blit
                    | transfer
            }
            Fmt::R16_SFLOAT => {
                F::SAMPLED_IMAGE
                    | F::SAMPLED_IMAGE_FILTER_LINEAR
                    | F::COLOR_ATTACHMENT
                    | F::COLOR_ATTACHMENT_BLEND
                    | blit
                    | transfer
            }
            Fmt::R32G32B32A32_SFLOAT | Fmt::R32_SFLOAT => {
                F::SAMPLED_IMAGE | F::STORAGE_IMAGE | F::COLOR_ATTACHMENT | blit | transfer
            }
            Fmt::R8G8B8A8_UNORM => {
                F::SAMPLED_IMAGE
                    | F::SAMPLED_IMAGE_FILTER_LINEAR
                    | F::STORAGE_IMAGE
                    | F::COLOR_ATTACHMENT
                    | F::COLOR_ATTACHMENT_BLEND
                    | blit
                    | transfer
            }
            Fmt::R8G8B8A8_SRGB => {
                F::SAMPLED_IMAGE
                    | F::SAMPLED_IMAGE_FILTER_LINEAR
                    | F::COLOR_ATTACHMENT
                    | F::COLOR_ATTACHMENT_BLEND
                    | blit
                    | transfer
            }
            _ => F::empty(),
        }
    }

    /// Issue 13 item 9: before, the tables were R32_SFLOAT and the constants RGBA32F, sampled
    /// linearly, a feature no device is required to have for 32-bit floats.
    #[test]
    fn every_use_but_depth_is_required_of_every_vulkan_device() {
        let uses: Vec<_> = renderer_format_uses()
            .into_iter()
            .filter(|u| u.format != DEPTH)
            .collect();
        let missing = missing_features(&uses, required_by_vulkan);
        assert!(missing.is_empty(), "{}", missing.join("\n"));
        // What needs linear filtering is never a 32-bit float.
        for u in renderer_format_uses() {
            if u.features.contains(F::SAMPLED_IMAGE_FILTER_LINEAR) {
                assert!(
                    !matches!(u.format, Fmt::R32_SFLOAT | Fmt::R32G32B32A32_SFLOAT),
                    "{u:?}"
                );
            }
        }
    }

    /// The shadow maps and the TSM term take RGBA16 UNORM where the device renders, samples and
    /// copies it, and otherwise RGBA32F, which every device renders and samples, with a note
    /// naming the missing feature.
    #[test]
    fn the_tsm_images_fall_back_to_rgba32f_with_a_note() {
        let all = |_| F::from_raw(u32::MAX);
        assert_eq!(tsm_format(all), (TSM_FORMAT, None));
        assert_eq!(
            missing_features(
                &[FormatUse {
                    format: TSM_FALLBACK,
                    features: tsm_features(),
                    what: "the TSM term's fallback",
                }],
                required_by_vulkan
            ),
            Vec::<String>::new()
        );
        let no_attachment = |f| {
            if f == TSM_FORMAT {
                F::SAMPLED_IMAGE | F::TRANSFER_SRC
            } else {
                F::from_raw(u32::MAX)
            }
        };
        let (format, note) = tsm_format(no_attachment);
        assert_eq!(format, TSM_FALLBACK);
        let note = note.expect("a note");
        assert!(
            note.contains("R16G16B16A16_UNORM")
                && note.contains("COLOR_ATTACHMENT")
                && note.contains("R32G32B32A32_SFLOAT"),
            "{note}"
        );
    }

    /// `irradiance.frag` stores the thickness over the same range the dumps and the display
    /// scale it back by.
    #[test]
    fn the_shader_stores_the_thickness_over_the_same_range() {
        let shader = include_str!("../../../shaders/irradiance.frag");
        let line =
            format!("const float TSM_TERM_THICKNESS_RANGE_MM = {TSM_TERM_THICKNESS_RANGE_MM:.1};");
        assert!(shader.contains(&line), "irradiance.frag lacks {line:?}");
    }

    #[test]
    fn a_missing_feature_is_named_with_its_format_and_user() {
        let no_linear_r16 = |f| {
            if f == TABLE_FORMAT {
                F::SAMPLED_IMAGE | F::TRANSFER_DST
            } else {
                F::from_raw(u32::MAX)
            }
        };
        let missing = missing_features(&renderer_format_uses(), no_linear_r16);
        assert_eq!(missing.len(), 1, "{missing:?}");
        let m = &missing[0];
        assert!(
            m.contains("R16_SFLOAT")
                && m.contains("SAMPLED_IMAGE_FILTER_LINEAR")
                && m.contains("Beckmann"),
            "{m}"
        );
    }
}
