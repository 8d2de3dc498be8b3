//! Pixel metrics on linear values. With M the masked pixels, c in {R, G, B}, r the reference and t
//! the test:
//!
//! - RMSE = sqrt( sum_(p in M, c) (t - r)^2 / (3 |M|) );
//! - mean relative error = sum_(p in M, c) |t - r| / max(|r|, eps) / (3 |M|), with the floor
//!   eps = [`RELATIVE_FLOOR_FRACTION`] x the mean reference luminance over M (so black reference
//!   pixels do not divide by zero; where |r| > eps it is the plain |t - r| / |r|);
//! - per-pixel error e_p = max_c |t - r|; the max error is max_p e_p (with its pixel), the 99th
//!   percentile is the nearest-rank [`percentile`] of e_p over M.
//!
//! An empty mask gives zero for every metric (and `pixels = 0`).

use serde::Serialize;

use crate::LinearImage;

/// Fraction of the mean reference luminance used as the floor of the relative error's denominator.
pub const RELATIVE_FLOOR_FRACTION: f64 = 0.01;

/// [`Mask::Lit`] keeps a pixel whose reference or test luminance exceeds this fraction of the
/// reference's 99th-percentile luminance (over its non-black pixels).
pub const LIT_FRACTION: f64 = 1e-3;

/// Which pixels the metrics cover.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Mask {
    /// Every pixel.
    All,
    /// Pixels that are not black in the reference or in the test: luminance above [`LIT_FRACTION`]
    /// of the reference's 99th-percentile luminance. Drops the background and unlit surface (where
    /// both images are black) but keeps light the test adds where the reference has none.
    Lit,
}

impl std::fmt::Display for Mask {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Mask::All => "all",
            Mask::Lit => "lit",
        })
    }
}

impl std::str::FromStr for Mask {
    type Err = String;
    fn from_str(s: &str) -> Result<Mask, String> {
        match s {
            "all" => Ok(Mask::All),
            "lit" => Ok(Mask::Lit),
            other => Err(format!("mask \"{other}\" is not one of \"lit\", \"all\"")),
        }
    }
}

/// The numbers [`crate::compare`] reports.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Metrics {
    /// Pixels in the mask, and in the image.
    pub pixels: usize,
    pub total_pixels: usize,
    pub rmse: f64,
    pub mean_relative_error: f64,
    /// The eps of the relative error's denominator max(|r|, eps).
    pub relative_floor: f64,
    pub max_error: f64,
    /// (x, y) of the pixel with the max error.
    pub max_error_at: (u32, u32),
    pub p99_error: f64,
    /// Mean FLIP error over the mask, and its 99th percentile (see [`crate::flip`]).
    pub flip_mean: f64,
    pub flip_p99: f64,
}

/// Nearest-rank percentile: the smallest value v of `values` with at least a fraction `q` of them
/// <= v, i.e. `sorted[ceil(q n) - 1]`; 0 for no values. `q` in (0, 1].
pub fn percentile(values: &mut [f64], q: f64) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    values.sort_by(f64::total_cmp);
    let rank = ((q * values.len() as f64).ceil() as usize).clamp(1, values.len());
    values[rank - 1]
}

/// The pixels `mask` selects (see [`Mask`]).
pub fn mask(reference: &LinearImage, test: &LinearImage, mask: Mask) -> Vec<bool> {
    let n = reference.pixel_count();
    match mask {
        Mask::All => vec![true; n],
        Mask::Lit => {
            let mut lum: Vec<f64> = (0..n)
                .map(|i| reference.luminance(i))
                .filter(|&y| y > 0.0)
                .collect();
            let threshold = LIT_FRACTION * percentile(&mut lum, 0.99);
            (0..n)
                .map(|i| reference.luminance(i).max(test.luminance(i)) > threshold)
                .collect()
        }
    }
}

/// RMSE, mean relative error, max and 99th-percentile error over the masked pixels (FLIP fields 0).
pub fn pixel_metrics(reference: &LinearImage, test: &LinearImage, mask: &[bool]) -> Metrics {
    let selected: Vec<usize> = (0..reference.pixel_count()).filter(|&i| mask[i]).collect();
    let mut m = Metrics {
        pixels: selected.len(),
        total_pixels: reference.pixel_count(),
        rmse: 0.0,
        mean_relative_error: 0.0,
        relative_floor: 0.0,
        max_error: 0.0,
        max_error_at: (0, 0),
        p99_error: 0.0,
        flip_mean: 0.0,
        flip_p99: 0.0,
    };
    if selected.is_empty() {
        return m;
    }
    let count = selected.len() as f64;
    let mean_luminance = selected
        .iter()
        .map(|&i| reference.luminance(i))
        .sum::<f64>()
        / count;
    // A black reference has no scale; 1e-6 keeps the ratio finite (and large, as it should be).
    let eps = (RELATIVE_FLOOR_FRACTION * mean_luminance).max(1e-6);
    let (mut squared, mut relative) = (0.0, 0.0);
    let mut per_pixel = Vec::with_capacity(selected.len());
    for &i in &selected {
        let (r, t) = (reference.rgb(i), test.rgb(i));
        let mut worst = 0.0f64;
        for c in 0..3 {
            let e = (t[c] as f64 - r[c] as f64).abs();
            squared += e * e;
            relative += e / (r[c] as f64).abs().max(eps);
            worst = worst.max(e);
        }
        if worst > m.max_error {
            m.max_error = worst;
            m.max_error_at = ((i as u32) % reference.width, (i as u32) / reference.width);
        }
        per_pixel.push(worst);
    }
    m.rmse = (squared / (3.0 * count)).sqrt();
    m.mean_relative_error = relative / (3.0 * count);
    m.relative_floor = eps;
    m.p99_error = percentile(&mut per_pixel, 0.99);
    m
}

/// Mean and 99th percentile of a per-pixel map over the mask (0, 0 for an empty mask).
pub fn masked_mean_p99(map: &[f32], mask: &[bool]) -> (f64, f64) {
    let mut v: Vec<f64> = map
        .iter()
        .zip(mask)
        .filter(|(_, &m)| m)
        .map(|(&x, _)| x as f64)
        .collect();
    if v.is_empty() {
        return (0.0, 0.0);
    }
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    (mean, percentile(&mut v, 0.99))
}
