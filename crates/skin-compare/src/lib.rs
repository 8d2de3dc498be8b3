//! skin-compare: how far a render is from a reference, in numbers and as a picture.
//!
//! ```text
//! let reference = LinearImage::load_exr("reference.exr")?;
//! let test = LinearImage::load_exr("test.exr")?;
//! let c = compare(&reference, &test, &CompareOptions::default())?;
//! println!("{}", c.metrics.rmse);
//! write_rgb8_png("diff.png", c.width, c.height, &c.difference_rgb8(None).0)?;
//! ```
//!
//! Every metric is over the pixels of the [`Mask`] and the R, G, B channels of linear values
//! ([`metrics`] has the definitions); FLIP (Andersson et al. 2020, NVIDIA's implementation through
//! the `nv-flip` crate) judges both images after the stated exposure, tone curve and sRGB encoding
//! ([`flip`]). Identical images give exactly zero in every metric. The false-colour difference image
//! is described in [`false_colour`].

use std::path::{Path, PathBuf};

pub mod false_colour;
pub mod flip;
pub mod metrics;
pub mod montage;

pub use false_colour::{magma_rgb8, write_rgb8_png};
pub use flip::FlipSettings;
pub use metrics::{percentile, Mask, Metrics, LIT_FRACTION, RELATIVE_FLOOR_FRACTION};
pub use montage::{side_by_side, Crop, RgbImage};

/// Errors; every message names the image (file) and what is wrong with it.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    #[error(transparent)]
    Io(#[from] skin_io::IoError),
    #[error(
        "size mismatch: the reference {reference} is {rw} x {rh} pixels, the test {test} is {tw} x {th}"
    )]
    SizeMismatch {
        reference: String,
        rw: u32,
        rh: u32,
        test: String,
        tw: u32,
        th: u32,
    },
    #[error(
        "{image}: pixel ({x}, {y}) channel {channel} is {value} ({count} non-finite values in all); \
         metrics need finite linear values"
    )]
    NotFinite {
        image: String,
        x: u32,
        y: u32,
        channel: char,
        value: f32,
        count: usize,
    },
    #[error("{image}: {width} x {height} pixels with {got} floats; expected width * height * 4 = {expected}")]
    BadLength {
        image: String,
        width: u32,
        height: u32,
        got: usize,
        expected: usize,
    },
    #[error("{image}: the image is empty ({width} x {height})")]
    Empty {
        image: String,
        width: u32,
        height: u32,
    },
}

/// A linear RGBA image, row-major, top row first, every value finite.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearImage {
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<f32>,
    /// Names the image in error messages (the file name for loaded images).
    pub label: String,
}

impl LinearImage {
    /// Checks the size and that every value is finite (a NaN or infinity is an error naming the
    /// first such pixel and the count).
    pub fn new(
        width: u32,
        height: u32,
        rgba: Vec<f32>,
        label: impl Into<String>,
    ) -> Result<LinearImage, CompareError> {
        let label = label.into();
        if width == 0 || height == 0 {
            return Err(CompareError::Empty {
                image: label,
                width,
                height,
            });
        }
        let expected = width as usize * height as usize * 4;
        if rgba.len() != expected {
            return Err(CompareError::BadLength {
                image: label,
                width,
                height,
                got: rgba.len(),
                expected,
            });
        }
        let count = rgba.iter().filter(|v| !v.is_finite()).count();
        if let Some(i) = rgba.iter().position(|v| !v.is_finite()) {
            let pixel = (i / 4) as u32;
            return Err(CompareError::NotFinite {
                image: label,
                x: pixel % width,
                y: pixel / width,
                channel: ['R', 'G', 'B', 'A'][i % 4],
                value: rgba[i],
                count,
            });
        }
        Ok(LinearImage {
            width,
            height,
            rgba,
            label,
        })
    }

    /// Reads the first RGBA layer of an EXR file (`skin_io::read_exr_rgba`; a missing alpha reads 1).
    pub fn load_exr(path: impl AsRef<Path>) -> Result<LinearImage, CompareError> {
        let path: PathBuf = path.as_ref().to_path_buf();
        let (w, h, rgba) = skin_io::read_exr_rgba(&path)?;
        LinearImage::new(w, h, rgba, path.display().to_string())
    }

    /// Number of pixels.
    pub fn pixel_count(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// RGB of pixel `i` (row-major index).
    pub fn rgb(&self, i: usize) -> [f32; 3] {
        [self.rgba[4 * i], self.rgba[4 * i + 1], self.rgba[4 * i + 2]]
    }

    /// Rec. 709 / sRGB luminance of pixel `i`.
    pub fn luminance(&self, i: usize) -> f64 {
        let [r, g, b] = self.rgb(i);
        0.2126 * r as f64 + 0.7152 * g as f64 + 0.0722 * b as f64
    }
}

/// What to measure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompareOptions {
    pub mask: Mask,
    pub flip: FlipSettings,
}

impl Default for CompareOptions {
    fn default() -> Self {
        CompareOptions {
            mask: Mask::All,
            flip: FlipSettings::default(),
        }
    }
}

/// The result of [`compare`]: the metrics and the per-pixel maps they came from.
#[derive(Debug, Clone)]
pub struct Comparison {
    pub width: u32,
    pub height: u32,
    pub metrics: Metrics,
    /// Which pixels the metrics cover, row-major.
    pub mask: Vec<bool>,
    /// Signed luminance difference, test minus reference, per pixel (linear).
    pub luminance_difference: Vec<f64>,
    /// FLIP error in [0, 1] per pixel.
    pub flip_map: Vec<f32>,
}

impl Comparison {
    /// The false-colour difference image (see [`false_colour`]) and the |difference| that shows at
    /// full brightness (`scale`, or by default the 99th percentile of |difference| over the mask).
    pub fn difference_rgb8(&self, scale: Option<f64>) -> (Vec<u8>, f64) {
        false_colour::difference_rgb8(&self.luminance_difference, &self.mask, scale)
    }

    /// reference | test | difference side by side (4 grey pixels apart): the images through
    /// `flip`'s exposure and tone curve, the difference as [`Comparison::difference_rgb8`] with
    /// `scale`; each panel cropped to `crop` (None: whole) and enlarged `zoom` times. The images must
    /// be the ones compared; an error names a crop outside them or a zoom of 0.
    pub fn montage(
        &self,
        reference: &LinearImage,
        test: &LinearImage,
        flip: &FlipSettings,
        scale: Option<f64>,
        crop: Option<Crop>,
        zoom: u32,
    ) -> Result<RgbImage, String> {
        let (w, h) = (self.width, self.height);
        let crop = crop.unwrap_or(Crop {
            x: 0,
            y: 0,
            width: w,
            height: h,
        });
        let panels = [
            RgbImage::new(w, h, flip::display_rgb8(reference, flip)),
            RgbImage::new(w, h, flip::display_rgb8(test, flip)),
            RgbImage::new(w, h, self.difference_rgb8(scale).0),
        ]
        .iter()
        .map(|p| p.crop_zoom(crop, zoom))
        .collect::<Result<Vec<_>, _>>()?;
        Ok(side_by_side(&panels.iter().collect::<Vec<_>>(), 4))
    }

    /// The FLIP error map through the magma colour map (FLIP's own visualisation).
    pub fn flip_rgb8(&self) -> Vec<u8> {
        magma_rgb8(&self.flip_map)
    }
}

/// Compares `test` with `reference` (same size); see [`metrics`] and [`flip`] for the definitions.
pub fn compare(
    reference: &LinearImage,
    test: &LinearImage,
    options: &CompareOptions,
) -> Result<Comparison, CompareError> {
    if (reference.width, reference.height) != (test.width, test.height) {
        return Err(CompareError::SizeMismatch {
            reference: reference.label.clone(),
            rw: reference.width,
            rh: reference.height,
            test: test.label.clone(),
            tw: test.width,
            th: test.height,
        });
    }
    let mask = metrics::mask(reference, test, options.mask);
    let flip_map = flip::flip_map(reference, test, &options.flip);
    let mut metrics = metrics::pixel_metrics(reference, test, &mask);
    let (flip_mean, flip_p99) = metrics::masked_mean_p99(&flip_map, &mask);
    metrics.flip_mean = flip_mean;
    metrics.flip_p99 = flip_p99;
    let luminance_difference = (0..reference.pixel_count())
        .map(|i| test.luminance(i) - reference.luminance(i))
        .collect();
    Ok(Comparison {
        width: reference.width,
        height: reference.height,
        metrics,
        mask,
        luminance_difference,
        flip_map,
    })
}
