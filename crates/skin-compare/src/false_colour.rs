//! False-colour pictures of a comparison, as tightly packed sRGB8 RGB.
//!
//! The difference image shows the signed luminance difference d = Y(test) - Y(reference) per pixel:
//! orange where the test is brighter, blue where it is darker, black where they agree, brightness
//! min(|d| / scale, 1) (linear in |d|). `scale` defaults to the 99th percentile of |d| over the mask,
//! so a few outliers saturate instead of hiding everything else; pixels outside the mask are grey.
//! The FLIP map uses FLIP's own magma colour map (0 black, 1 light yellow).

use std::path::Path;

use crate::metrics::percentile;

/// sRGB colour at full brightness where the test is brighter than the reference.
pub const BRIGHTER: [f32; 3] = [1.0, 0.45, 0.1];
/// sRGB colour at full brightness where the test is darker.
pub const DARKER: [f32; 3] = [0.15, 0.55, 1.0];
/// sRGB grey for pixels outside the mask.
pub const OUTSIDE_MASK: u8 = 48;

/// The difference image of a signed per-pixel luminance difference, and the |d| shown at full
/// brightness (`scale`, else the masked 99th percentile of |d|, else the max, else 1).
pub fn difference_rgb8(difference: &[f64], mask: &[bool], scale: Option<f64>) -> (Vec<u8>, f64) {
    let scale = scale.filter(|s| *s > 0.0).unwrap_or_else(|| {
        let mut abs: Vec<f64> = difference
            .iter()
            .zip(mask)
            .filter(|(_, &m)| m)
            .map(|(d, _)| d.abs())
            .collect();
        let max = abs.iter().cloned().fold(0.0, f64::max);
        let p99 = percentile(&mut abs, 0.99);
        [p99, max, 1.0]
            .into_iter()
            .find(|s| *s > 0.0)
            .unwrap_or(1.0)
    });
    let mut rgb = Vec::with_capacity(difference.len() * 3);
    for (&d, &inside) in difference.iter().zip(mask) {
        if !inside {
            rgb.extend_from_slice(&[OUTSIDE_MASK; 3]);
            continue;
        }
        let v = (d.abs() / scale).min(1.0) as f32;
        let hue = if d > 0.0 { BRIGHTER } else { DARKER };
        rgb.extend(hue.map(|c| (c * v * 255.0).round() as u8));
    }
    (rgb, scale)
}

/// A per-pixel error in [0, 1] through FLIP's magma colour map.
pub fn magma_rgb8(map: &[f32]) -> Vec<u8> {
    let lut = nv_flip::magma_lut().to_vec();
    map.iter()
        .flat_map(|&e| {
            let i = ((e.clamp(0.0, 1.0) * 255.0).round() as usize).min(255);
            [lut[3 * i], lut[3 * i + 1], lut[3 * i + 2]]
        })
        .collect()
}

/// Writes tightly packed sRGB8 RGB as a PNG, atomically (skin-io's writer: a temporary sibling,
/// then a rename). The codes go through `srgb8_to_linear` and back through the clamp curve, which
/// reproduces every 8-bit code exactly (tested).
pub fn write_rgb8_png(
    path: impl AsRef<Path>,
    width: u32,
    height: u32,
    rgb: &[u8],
) -> Result<(), skin_io::IoError> {
    let linear: Vec<f32> = rgb
        .chunks_exact(3)
        .flat_map(|c| {
            [
                skin_io::srgb8_to_linear(c[0]),
                skin_io::srgb8_to_linear(c[1]),
                skin_io::srgb8_to_linear(c[2]),
                1.0,
            ]
        })
        .collect();
    skin_io::write_png_preview_with(path, width, height, &linear, 0.0, skin_io::Tonemap::Clamp)
}
