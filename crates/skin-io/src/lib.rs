//! Image files for the skin renderer.
//!
//! * [`write_exr_rgba`] / [`read_exr_rgba`]: linear RGBA OpenEXR, half or float samples.
//! * [`write_png_preview`]: an 8-bit sRGB PNG for eyeballing a linear image (exposure, Reinhard
//!   tonemap, sRGB encode; see [`Tonemap`] for the alternatives).
//! * [`load_texture_rgba8`]: any PNG/JPEG as tightly packed RGBA8 texels.
//!
//! Every writer is atomic: the file is written to a temporary sibling in the same folder and then
//! renamed over the target, so a reader never sees a half-written file, and a failed write leaves
//! nothing behind.

use std::fs;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use exr::prelude::{self as exrp, f16, WritableImage};

/// Errors from this crate. Every message names the file (and the parameter, where one is bad).
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    #[error("image {path}: rgba has {got} floats, expected width*height*4 = {expected} ({width}x{height})")]
    SizeMismatch {
        path: PathBuf,
        width: u32,
        height: u32,
        expected: usize,
        got: usize,
    },
    #[error("image {path}: width and height must be non-zero (got {width}x{height})")]
    EmptyImage {
        path: PathBuf,
        width: u32,
        height: u32,
    },
    #[error("cannot write {path}: {source}")]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot write EXR {path}: {source}")]
    ExrWrite {
        path: PathBuf,
        #[source]
        source: exr::error::Error,
    },
    #[error("cannot read EXR {path}: {source}")]
    ExrRead {
        path: PathBuf,
        #[source]
        source: exr::error::Error,
    },
    #[error("cannot encode PNG {path}: {source}")]
    PngWrite {
        path: PathBuf,
        #[source]
        source: image::ImageError,
    },
    #[error("texture file {path} does not exist")]
    MissingFile { path: PathBuf },
    #[error("cannot read texture file {path}: {source}")]
    TextureRead {
        path: PathBuf,
        #[source]
        source: image::ImageError,
    },
}

/// Sample precision of an EXR file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Precision {
    /// 16-bit IEEE half floats (what most viewers expect; 11 significant bits).
    Half,
    /// 32-bit floats (exact).
    Float,
}

/// An 8-bit RGBA texture as loaded from disk.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Texture {
    pub width: u32,
    pub height: u32,
    /// Tightly packed RGBA8 texels, row-major, top row first.
    pub rgba8: Vec<u8>,
    /// Whether the texels are sRGB-encoded colour (upload as `R8G8B8A8_SRGB`) rather than linear
    /// data such as normals or masks (`R8G8B8A8_UNORM`). Copied from the caller's `srgb` flag.
    pub srgb: bool,
}

/// Tone curve applied by [`write_png_preview_with`] after exposure and before sRGB encoding.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tonemap {
    /// Clamp to [0, 1]: exact for images already in display range.
    Clamp,
    /// Per-channel Reinhard, `x / (1 + x)` (Reinhard et al. 2002, eq. 3). The default.
    Reinhard,
    /// Narkowicz's fit of the ACES filmic curve,
    /// `x(2.51x + 0.03) / (x(2.43x + 0.59) + 0.14)`, clamped to [0, 1].
    AcesFitted,
}

impl Tonemap {
    /// Apply the curve to one linear channel value (negative and NaN inputs map to 0).
    pub fn apply(self, x: f32) -> f32 {
        let x = if x.is_nan() { 0.0 } else { x.max(0.0) };
        match self {
            Tonemap::Clamp => x.min(1.0),
            Tonemap::Reinhard => {
                if x.is_infinite() {
                    1.0
                } else {
                    x / (1.0 + x)
                }
            }
            Tonemap::AcesFitted => {
                if x.is_infinite() {
                    return 1.0;
                }
                ((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0)
            }
        }
    }
}

/// The sRGB transfer function (IEC 61966-2-1) applied to a linear value in [0, 1], rounded to 8 bits.
pub fn linear_to_srgb8(linear: f32) -> u8 {
    let c = if linear.is_nan() {
        0.0
    } else {
        linear.clamp(0.0, 1.0)
    };
    let encoded = if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (encoded * 255.0).round().clamp(0.0, 255.0) as u8
}

/// Inverse of the sRGB transfer function for an 8-bit code value, giving linear [0, 1].
pub fn srgb8_to_linear(code: u8) -> f32 {
    let c = code as f32 / 255.0;
    if c <= 0.040_45 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn check_size(path: &Path, width: u32, height: u32, rgba: &[f32]) -> Result<(), IoError> {
    if width == 0 || height == 0 {
        return Err(IoError::EmptyImage {
            path: path.to_path_buf(),
            width,
            height,
        });
    }
    let expected = width as usize * height as usize * 4;
    if rgba.len() != expected {
        return Err(IoError::SizeMismatch {
            path: path.to_path_buf(),
            width,
            height,
            expected,
            got: rgba.len(),
        });
    }
    Ok(())
}

/// A unique temporary sibling of `path` (same folder, so the final rename cannot cross devices).
fn temp_sibling(path: &Path) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let file_name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "image".to_owned());
    let tmp_name = format!(".{file_name}.tmp-{}-{n}", std::process::id());
    match path.parent() {
        Some(parent) => parent.join(tmp_name),
        None => PathBuf::from(tmp_name),
    }
}

/// Run `write(tmp)` then rename `tmp` over `path`; on any failure remove `tmp` and return the error.
fn write_atomically<E>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), E>,
    rename_err: impl FnOnce(std::io::Error) -> E,
) -> Result<(), E> {
    let tmp = temp_sibling(path);
    let result = write(&tmp).and_then(|()| fs::rename(&tmp, path).map_err(rename_err));
    if result.is_err() {
        // Best effort: the temporary may not exist (e.g. the folder is missing).
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// Write a linear RGBA image (row-major, top row first, `width*height*4` floats) as OpenEXR.
pub fn write_exr_rgba(
    path: impl AsRef<Path>,
    width: u32,
    height: u32,
    rgba: &[f32],
    precision: Precision,
) -> Result<(), IoError> {
    let path = path.as_ref();
    check_size(path, width, height, rgba)?;
    let (w, h) = (width as usize, height as usize);
    let px = |x: usize, y: usize| {
        let i = (y * w + x) * 4;
        (rgba[i], rgba[i + 1], rgba[i + 2], rgba[i + 3])
    };
    let exr_err = |source| IoError::ExrWrite {
        path: path.to_path_buf(),
        source,
    };
    write_atomically(
        path,
        |tmp| {
            let result = match precision {
                Precision::Float => {
                    let channels = exrp::SpecificChannels::rgba(|exrp::Vec2(x, y)| px(x, y));
                    exrp::Image::from_channels((w, h), channels)
                        .write()
                        .to_file(tmp)
                }
                Precision::Half => {
                    let channels = exrp::SpecificChannels::rgba(|exrp::Vec2(x, y)| {
                        let (r, g, b, a) = px(x, y);
                        (
                            f16::from_f32(r),
                            f16::from_f32(g),
                            f16::from_f32(b),
                            f16::from_f32(a),
                        )
                    });
                    exrp::Image::from_channels((w, h), channels)
                        .write()
                        .to_file(tmp)
                }
            };
            result.map_err(exr_err)
        },
        |source| IoError::Write {
            path: path.to_path_buf(),
            source,
        },
    )
}

/// Read the first RGBA layer of an EXR file as `(width, height, rgba)` with f32 samples
/// (half files are widened exactly). A missing alpha channel reads as 1.
pub fn read_exr_rgba(path: impl AsRef<Path>) -> Result<(u32, u32, Vec<f32>), IoError> {
    let path = path.as_ref();
    struct Pixels {
        width: usize,
        data: Vec<f32>,
    }
    let image = exrp::read_first_rgba_layer_from_file(
        path,
        |resolution, _channels| Pixels {
            width: resolution.width(),
            data: vec![0.0; resolution.width() * resolution.height() * 4],
        },
        |pixels: &mut Pixels, pos, (r, g, b, a): (f32, f32, f32, f32)| {
            let i = (pos.y() * pixels.width + pos.x()) * 4;
            pixels.data[i..i + 4].copy_from_slice(&[r, g, b, a]);
        },
    )
    .map_err(|source| IoError::ExrRead {
        path: path.to_path_buf(),
        source,
    })?;
    let size = image.layer_data.size;
    Ok((
        size.width() as u32,
        size.height() as u32,
        image.layer_data.channel_data.pixels.data,
    ))
}

/// Write an 8-bit sRGB PNG preview of a linear RGBA image: each colour channel is multiplied by
/// `2^exposure` (exposure in stops), tonemapped with per-channel Reinhard `x/(1+x)`, then
/// sRGB-encoded. Alpha is written as 255 (previews are opaque).
pub fn write_png_preview(
    path: impl AsRef<Path>,
    width: u32,
    height: u32,
    rgba: &[f32],
    exposure: f32,
) -> Result<(), IoError> {
    write_png_preview_with(path, width, height, rgba, exposure, Tonemap::Reinhard)
}

/// [`write_png_preview`] with an explicit tone curve.
pub fn write_png_preview_with(
    path: impl AsRef<Path>,
    width: u32,
    height: u32,
    rgba: &[f32],
    exposure: f32,
    tonemap: Tonemap,
) -> Result<(), IoError> {
    let path = path.as_ref();
    check_size(path, width, height, rgba)?;
    let scale = exposure.exp2();
    let mut bytes = Vec::with_capacity(rgba.len());
    for px in rgba.chunks_exact(4) {
        for &c in &px[..3] {
            bytes.push(linear_to_srgb8(tonemap.apply(c * scale)));
        }
        bytes.push(255);
    }
    let png_err = |source| IoError::PngWrite {
        path: path.to_path_buf(),
        source,
    };
    let io_err = |source| IoError::Write {
        path: path.to_path_buf(),
        source,
    };
    write_atomically(
        path,
        |tmp| {
            let file = fs::File::create(tmp).map_err(io_err)?;
            let mut writer = BufWriter::new(file);
            image::write_buffer_with_format(
                &mut writer,
                &bytes,
                width,
                height,
                image::ExtendedColorType::Rgba8,
                image::ImageFormat::Png,
            )
            .map_err(png_err)?;
            let file = writer.into_inner().map_err(|e| io_err(e.into_error()))?;
            file.sync_all().map_err(io_err)?;
            Ok(())
        },
        io_err,
    )?;
    Ok(())
}

/// Load a PNG or JPEG file as RGBA8 (grey and RGB files gain alpha 255). `srgb` records how the
/// texels should be interpreted on upload (see [`Texture::srgb`]); the bytes are not converted.
pub fn load_texture_rgba8(path: impl AsRef<Path>, srgb: bool) -> Result<Texture, IoError> {
    let path = path.as_ref();
    if !path.exists() {
        return Err(IoError::MissingFile {
            path: path.to_path_buf(),
        });
    }
    let img = image::ImageReader::open(path)
        .map_err(|e| IoError::TextureRead {
            path: path.to_path_buf(),
            source: image::ImageError::IoError(e),
        })?
        .with_guessed_format()
        .map_err(|e| IoError::TextureRead {
            path: path.to_path_buf(),
            source: image::ImageError::IoError(e),
        })?
        .decode()
        .map_err(|source| IoError::TextureRead {
            path: path.to_path_buf(),
            source,
        })?;
    let rgba = img.to_rgba8();
    Ok(Texture {
        width: rgba.width(),
        height: rgba.height(),
        rgba8: rgba.into_raw(),
        srgb,
    })
}
