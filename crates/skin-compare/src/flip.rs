//! FLIP (Andersson, Nilsson, Akenine-Möller et al. 2020, "FLIP: A Difference Evaluator for
//! Alternating Images"), through the `nv-flip` crate: NVIDIA's C++ implementation, maintained by the
//! wgpu developers for wgpu's image tests. It is LDR-FLIP (the crate does not expose HDR-FLIP), so
//! both linear images first go through the same display transform as `skin render --png`:
//!
//! ```text
//! display = sRGB8( tonemap( 2^exposure x linear ) )     per channel, alpha ignored
//! ```
//!
//! with [`skin_io::Tonemap`] (default Reinhard x / (1 + x), exposure 0 stops) and the sRGB encode of
//! `skin_io::linear_to_srgb8`. FLIP's viewing condition is `pixels_per_degree` (default 67: a 0.7 m
//! wide 4K monitor seen from 0.7 m, FLIP's own default). The per-pixel FLIP error lies in [0, 1];
//! identical inputs give exactly 0.

use skin_io::Tonemap;

use crate::LinearImage;

/// The display transform and viewing condition under which FLIP judges the images.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlipSettings {
    pub exposure_stops: f32,
    pub tonemap: Tonemap,
    pub pixels_per_degree: f32,
}

impl Default for FlipSettings {
    fn default() -> Self {
        FlipSettings {
            exposure_stops: 0.0,
            tonemap: Tonemap::Reinhard,
            pixels_per_degree: nv_flip::DEFAULT_PIXELS_PER_DEGREE,
        }
    }
}

impl FlipSettings {
    /// A one-line statement of the transform, for reports.
    pub fn describe(&self) -> String {
        format!(
            "LDR-FLIP of sRGB8({}(2^{} x linear)), {} px/degree",
            tonemap_name(self.tonemap),
            self.exposure_stops,
            self.pixels_per_degree
        )
    }
}

/// The name of a tone curve as the CLI spells it.
pub fn tonemap_name(t: Tonemap) -> &'static str {
    match t {
        Tonemap::Clamp => "clamp",
        Tonemap::Reinhard => "reinhard",
        Tonemap::AcesFitted => "aces",
    }
}

/// The tone curve a CLI name stands for.
pub fn parse_tonemap(name: &str) -> Result<Tonemap, String> {
    match name {
        "clamp" => Ok(Tonemap::Clamp),
        "reinhard" => Ok(Tonemap::Reinhard),
        "aces" => Ok(Tonemap::AcesFitted),
        other => Err(format!(
            "tonemap \"{other}\" is not one of \"reinhard\", \"aces\", \"clamp\""
        )),
    }
}

/// The display image FLIP sees: tightly packed sRGB8 RGB.
pub fn display_rgb8(image: &LinearImage, settings: &FlipSettings) -> Vec<u8> {
    let scale = settings.exposure_stops.exp2();
    image
        .rgba
        .chunks_exact(4)
        .flat_map(|px| {
            [0, 1, 2].map(|c| skin_io::linear_to_srgb8(settings.tonemap.apply(px[c] * scale)))
        })
        .collect()
}

/// The FLIP error per pixel (row-major), in [0, 1]. The images must have the same size.
pub fn flip_map(reference: &LinearImage, test: &LinearImage, settings: &FlipSettings) -> Vec<f32> {
    let (w, h) = (reference.width, reference.height);
    let r = nv_flip::FlipImageRgb8::with_data(w, h, &display_rgb8(reference, settings));
    let t = nv_flip::FlipImageRgb8::with_data(w, h, &display_rgb8(test, settings));
    nv_flip::flip(r, t, settings.pixels_per_degree).to_vec()
}
