//! Image files for the skin renderer.
//!
//! * [`write_exr_rgba`] / [`read_exr_rgba`]: linear RGBA OpenEXR, half or float samples.
//! * [`write_png_preview`]: an 8-bit sRGB PNG for eyeballing a linear image (exposure, Reinhard
//!   tonemap, sRGB encode; see [`Tonemap`] for the alternatives).
//! * [`load_texture_rgba8`] / [`decode_texture_rgba8`]: any PNG/JPEG (file or bytes) as tightly
//!   packed RGBA8 texels.
//! * [`read_input_file`]: the bytes of a user's input file, refusing folders, devices, FIFOs and
//!   oversized files with an error naming the file.
//! * [`write_atomic`] / [`write_atomic_with`] / [`StagedWrites`]: the one way every tool writes a file.
//!
//! # Writes are atomic
//!
//! Every writer goes through [`write_atomic_with`]: the file is written to a temporary sibling in
//! the same folder and then renamed over the target, so a reader never sees a half-written file, a
//! failed write leaves nothing behind, and an existing file of that name stays untouched unless the
//! new one is complete. [`StagedWrites`] extends this to several files: all are written to
//! temporaries first and renamed only when every one succeeded.
//!
//! # Reads are bounded
//!
//! Decoders refuse an image larger than [`MAX_IMAGE_SIDE`] per side or [`MAX_IMAGE_PIXELS`] in all
//! from its header, before allocating for it (a PNG whose header claims 100000 x 100000 costs
//! nothing), and [`read_input_file`] refuses files over the caller's byte limit.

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
    #[error("{path} does not exist")]
    MissingFile { path: PathBuf },
    #[error("{path} is {kind}, not a file")]
    NotAFile { path: PathBuf, kind: &'static str },
    #[error("{path} is {size} bytes; at most {limit} are accepted here")]
    FileTooLarge {
        path: PathBuf,
        size: u64,
        limit: u64,
    },
    #[error("cannot read {path}: {source}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("image {path}: texel ({x}, {y}) channel {channel} = {value}: {expected}")]
    BadTexel {
        path: PathBuf,
        x: u32,
        y: u32,
        channel: char,
        value: f32,
        expected: &'static str,
    },
    #[error(
        "image {path} is {width}x{height}; at most {MAX_IMAGE_SIDE} per side and {MAX_IMAGE_PIXELS} \
         pixels in all are accepted (refused from the header, before decoding)"
    )]
    ImageTooLarge {
        path: PathBuf,
        width: u64,
        height: u64,
    },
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

/// Largest image side any decoder here accepts (texels). Larger images are refused from the header.
pub const MAX_IMAGE_SIDE: u32 = 16384;
/// Largest image any decoder here accepts, in pixels (8192 x 8192): 256 MiB of RGBA8, 1 GiB of
/// RGBA f32. Larger images are refused from the header, before the decoder allocates.
pub const MAX_IMAGE_PIXELS: u64 = 1 << 26;
/// Largest PNG or JPEG file [`load_texture_rgba8`] reads.
pub const MAX_TEXTURE_FILE_BYTES: u64 = 1 << 29;
/// Largest EXR file [`read_exr_rgba`] reads.
pub const MAX_EXR_FILE_BYTES: u64 = 1 << 30;

fn check_image_size(path: &Path, width: u64, height: u64) -> Result<(), IoError> {
    let side = MAX_IMAGE_SIDE as u64;
    if width == 0 || height == 0 {
        return Err(IoError::EmptyImage {
            path: path.to_path_buf(),
            width: width.min(u32::MAX as u64) as u32,
            height: height.min(u32::MAX as u64) as u32,
        });
    }
    if width > side || height > side || width.saturating_mul(height) > MAX_IMAGE_PIXELS {
        return Err(IoError::ImageTooLarge {
            path: path.to_path_buf(),
            width,
            height,
        });
    }
    Ok(())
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

/// The bytes of a file the user named as input. Refuses, with an error naming the file, what is
/// missing, a folder, a device, a FIFO or a socket (reading those could block or never end), and a
/// file over `max_bytes`.
pub fn read_input_file(path: impl AsRef<Path>, max_bytes: u64) -> Result<Vec<u8>, IoError> {
    use std::io::Read;
    let path = path.as_ref();
    let meta = match fs::metadata(path) {
        Ok(meta) => meta,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(match fs::symlink_metadata(path) {
                Ok(_) => IoError::NotAFile {
                    path: path.to_path_buf(),
                    kind: "a broken symbolic link",
                },
                Err(_) => IoError::MissingFile {
                    path: path.to_path_buf(),
                },
            });
        }
        Err(source) => {
            return Err(IoError::Read {
                path: path.to_path_buf(),
                source,
            })
        }
    };
    if !meta.is_file() {
        return Err(IoError::NotAFile {
            path: path.to_path_buf(),
            kind: file_kind(&meta.file_type()),
        });
    }
    if meta.len() > max_bytes {
        return Err(IoError::FileTooLarge {
            path: path.to_path_buf(),
            size: meta.len(),
            limit: max_bytes,
        });
    }
    let read_err = |source| IoError::Read {
        path: path.to_path_buf(),
        source,
    };
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    // `take`: a file that grows after the size check still cannot exceed the limit.
    fs::File::open(path)
        .map_err(read_err)?
        .take(max_bytes + 1)
        .read_to_end(&mut bytes)
        .map_err(read_err)?;
    if bytes.len() as u64 > max_bytes {
        return Err(IoError::FileTooLarge {
            path: path.to_path_buf(),
            size: bytes.len() as u64,
            limit: max_bytes,
        });
    }
    Ok(bytes)
}

/// What a file that is not a regular file is, for error messages: "a folder", "a FIFO",
/// "a device", "a socket".
pub fn file_kind(t: &fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_char_device() || t.is_block_device() {
            return "a device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if t.is_dir() {
        "a folder"
    } else {
        "not a regular file"
    }
}

/// Files written to temporary siblings (same folder, so the final rename cannot cross devices) and
/// renamed over their targets only by [`StagedWrites::commit`], once every one of them was written.
/// Dropping it uncommitted, or a failed stage, removes the temporaries: no target is touched.
///
/// ```no_run
/// let mut out = skin_io::StagedWrites::new();
/// out.exr("frame.exr", 1, 1, &[0.0, 0.0, 0.0, 1.0], skin_io::Precision::Half)?;
/// out.bytes("frame.json", b"{}")?;
/// out.commit()?; // both appear, or (on an error above) neither changes
/// # Ok::<(), skin_io::IoError>(())
/// ```
#[derive(Debug, Default)]
pub struct StagedWrites {
    /// (temporary, target), in staging order.
    staged: Vec<(PathBuf, PathBuf)>,
}

impl StagedWrites {
    pub fn new() -> StagedWrites {
        StagedWrites::default()
    }

    /// Writes a file through `write(temporary_path)`, then flushes it to disk. On failure the
    /// temporary is removed and the error returned; the target is untouched either way.
    pub fn with(
        &mut self,
        path: impl AsRef<Path>,
        write: impl FnOnce(&Path) -> Result<(), IoError>,
    ) -> Result<(), IoError> {
        let path = path.as_ref();
        let tmp = temp_sibling(path);
        let result = write(&tmp).and_then(|()| {
            fs::File::open(&tmp)
                .and_then(|f| f.sync_all())
                .map_err(|source| IoError::Write {
                    path: path.to_path_buf(),
                    source,
                })
        });
        match result {
            Ok(()) => {
                self.staged.push((tmp, path.to_path_buf()));
                Ok(())
            }
            Err(e) => {
                // Best effort: the temporary may not exist (e.g. the folder is missing).
                let _ = fs::remove_file(&tmp);
                Err(e)
            }
        }
    }

    /// Stages `bytes` as the whole content of `path`.
    pub fn bytes(&mut self, path: impl AsRef<Path>, bytes: &[u8]) -> Result<(), IoError> {
        let path = path.as_ref();
        self.with(path, |tmp| {
            fs::write(tmp, bytes).map_err(|source| IoError::Write {
                path: path.to_path_buf(),
                source,
            })
        })
    }

    /// Stages a linear RGBA OpenEXR (see [`write_exr_rgba`]).
    pub fn exr(
        &mut self,
        path: impl AsRef<Path>,
        width: u32,
        height: u32,
        rgba: &[f32],
        precision: Precision,
    ) -> Result<(), IoError> {
        let path = path.as_ref();
        check_size(path, width, height, rgba)?;
        self.with(path, |tmp| {
            encode_exr(path, tmp, width, height, rgba, precision)
        })
    }

    /// Stages an 8-bit sRGB PNG preview (see [`write_png_preview_with`]).
    pub fn png_preview(
        &mut self,
        path: impl AsRef<Path>,
        width: u32,
        height: u32,
        rgba: &[f32],
        exposure: f32,
        tonemap: Tonemap,
    ) -> Result<(), IoError> {
        let path = path.as_ref();
        check_size(path, width, height, rgba)?;
        let bytes = preview_srgb8(rgba, exposure, tonemap);
        self.with(path, |tmp| encode_png(path, tmp, width, height, &bytes))
    }

    /// Renames every staged file over its target, in staging order. A failed rename (the target is
    /// a folder, say) stops there and removes the temporaries not yet renamed.
    pub fn commit(mut self) -> Result<(), IoError> {
        let staged = std::mem::take(&mut self.staged);
        let mut rest = staged.into_iter();
        while let Some((tmp, path)) = rest.next() {
            if let Err(source) = fs::rename(&tmp, &path) {
                let _ = fs::remove_file(&tmp);
                for (tmp, _) in rest {
                    let _ = fs::remove_file(tmp);
                }
                return Err(IoError::Write { path, source });
            }
        }
        Ok(())
    }
}

impl Drop for StagedWrites {
    fn drop(&mut self) {
        for (tmp, _) in self.staged.drain(..) {
            let _ = fs::remove_file(tmp);
        }
    }
}

/// A unique temporary sibling of `path`: `.NAME.tmp-PID-N` in the same folder.
fn temp_sibling(path: &Path) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let file_name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".to_owned());
    let tmp_name = format!(".{file_name}.tmp-{}-{n}", std::process::id());
    match path.parent() {
        Some(parent) => parent.join(tmp_name),
        None => PathBuf::from(tmp_name),
    }
}

/// Writes `path` atomically through `write(temporary_path)`: see [`StagedWrites`].
pub fn write_atomic_with(
    path: impl AsRef<Path>,
    write: impl FnOnce(&Path) -> Result<(), IoError>,
) -> Result<(), IoError> {
    let mut out = StagedWrites::new();
    out.with(path, write)?;
    out.commit()
}

/// Writes `bytes` to `path` atomically (temporary sibling, flush, rename; removed on failure).
pub fn write_atomic(path: impl AsRef<Path>, bytes: &[u8]) -> Result<(), IoError> {
    let mut out = StagedWrites::new();
    out.bytes(path, bytes)?;
    out.commit()
}

/// Encodes an EXR into `tmp`; errors name `path`, the file the user asked for.
fn encode_exr(
    path: &Path,
    tmp: &Path,
    width: u32,
    height: u32,
    rgba: &[f32],
    precision: Precision,
) -> Result<(), IoError> {
    let (w, h) = (width as usize, height as usize);
    let px = |x: usize, y: usize| {
        let i = (y * w + x) * 4;
        (rgba[i], rgba[i + 1], rgba[i + 2], rgba[i + 3])
    };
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
    result.map_err(|source| IoError::ExrWrite {
        path: path.to_path_buf(),
        source,
    })
}

/// Write a linear RGBA image (row-major, top row first, `width*height*4` floats) as OpenEXR,
/// atomically.
pub fn write_exr_rgba(
    path: impl AsRef<Path>,
    width: u32,
    height: u32,
    rgba: &[f32],
    precision: Precision,
) -> Result<(), IoError> {
    let mut out = StagedWrites::new();
    out.exr(path, width, height, rgba, precision)?;
    out.commit()
}

/// Read the first RGBA layer of an EXR file as `(width, height, rgba)` with f32 samples
/// (half files are widened exactly). A missing alpha channel reads as 1. Samples are returned as
/// stored (NaN and infinities included: callers that need finite values check them).
pub fn read_exr_rgba(path: impl AsRef<Path>) -> Result<(u32, u32, Vec<f32>), IoError> {
    let path = path.as_ref();
    let bytes = read_input_file(path, MAX_EXR_FILE_BYTES)?;
    decode_exr_rgba(&bytes, path)
}

/// [`read_exr_rgba`] from the bytes of an EXR file; `label` names it in errors. The header's data
/// window is checked against [`MAX_IMAGE_SIDE`] and [`MAX_IMAGE_PIXELS`] before any pixel storage
/// is allocated.
pub fn decode_exr_rgba(bytes: &[u8], label: &Path) -> Result<(u32, u32, Vec<f32>), IoError> {
    use exrp::{ReadChannels, ReadLayers};
    let exr_err = |source| IoError::ExrRead {
        path: label.to_path_buf(),
        source,
    };
    let meta = exr::meta::MetaData::read_from_buffered(std::io::Cursor::new(bytes), false)
        .map_err(exr_err)?;
    for header in &meta.headers {
        let size = header.layer_size;
        check_image_size(label, size.width() as u64, size.height() as u64)?;
    }
    struct Pixels {
        width: usize,
        data: Vec<f32>,
    }
    let image = exrp::read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |resolution, _channels: &exrp::RgbaChannels| Pixels {
                width: resolution.width(),
                data: vec![0.0; resolution.width() * resolution.height() * 4],
            },
            |pixels: &mut Pixels, pos, (r, g, b, a): (f32, f32, f32, f32)| {
                let i = (pos.y() * pixels.width + pos.x()) * 4;
                pixels.data[i..i + 4].copy_from_slice(&[r, g, b, a]);
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_buffered(std::io::Cursor::new(bytes))
        .map_err(exr_err)?;
    let size = image.layer_data.size;
    Ok((
        size.width() as u32,
        size.height() as u32,
        image.layer_data.channel_data.pixels.data,
    ))
}

/// Checks that every R, G and B sample of a radiance image (an environment map) is finite and
/// non-negative; the error names the first texel that is not. Alpha is not radiance and not checked.
pub fn check_radiance(
    path: impl AsRef<Path>,
    width: u32,
    height: u32,
    rgba: &[f32],
) -> Result<(), IoError> {
    let path = path.as_ref();
    check_size(path, width, height, rgba)?;
    for (i, px) in rgba.chunks_exact(4).enumerate() {
        for (c, &value) in px[..3].iter().enumerate() {
            let expected = if value.is_nan() {
                "NaN; radiance must be a finite number >= 0"
            } else if value.is_infinite() {
                "infinite; radiance must be a finite number >= 0"
            } else if value < 0.0 {
                "negative; radiance must be >= 0"
            } else {
                continue;
            };
            return Err(IoError::BadTexel {
                path: path.to_path_buf(),
                x: i as u32 % width,
                y: i as u32 / width,
                channel: ['R', 'G', 'B'][c],
                value,
                expected,
            });
        }
    }
    Ok(())
}

/// Write an 8-bit sRGB PNG preview of a linear RGBA image: each colour channel is multiplied by
/// `2^exposure` (exposure in stops), tonemapped with per-channel Reinhard `x/(1+x)`, then
/// sRGB-encoded. Alpha is written as 255 (previews are opaque). Atomic.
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
    let mut out = StagedWrites::new();
    out.png_preview(path, width, height, rgba, exposure, tonemap)?;
    out.commit()
}

/// The preview's RGBA8 bytes: exposure, tone curve, sRGB encode, opaque alpha.
fn preview_srgb8(rgba: &[f32], exposure: f32, tonemap: Tonemap) -> Vec<u8> {
    let scale = exposure.exp2();
    let mut bytes = Vec::with_capacity(rgba.len());
    for px in rgba.chunks_exact(4) {
        for &c in &px[..3] {
            bytes.push(linear_to_srgb8(tonemap.apply(c * scale)));
        }
        bytes.push(255);
    }
    bytes
}

/// Encodes RGBA8 bytes as a PNG into `tmp`; errors name `path`.
fn encode_png(
    path: &Path,
    tmp: &Path,
    width: u32,
    height: u32,
    bytes: &[u8],
) -> Result<(), IoError> {
    let io_err = |source| IoError::Write {
        path: path.to_path_buf(),
        source,
    };
    let file = fs::File::create(tmp).map_err(io_err)?;
    let mut writer = BufWriter::new(file);
    image::write_buffer_with_format(
        &mut writer,
        bytes,
        width,
        height,
        image::ExtendedColorType::Rgba8,
        image::ImageFormat::Png,
    )
    .map_err(|source| IoError::PngWrite {
        path: path.to_path_buf(),
        source,
    })?;
    writer.into_inner().map_err(|e| io_err(e.into_error()))?;
    Ok(())
}

/// Load a PNG or JPEG file as RGBA8 (grey and RGB files gain alpha 255, 16-bit files are reduced
/// to 8 bits). `srgb` records how the texels should be interpreted on upload (see
/// [`Texture::srgb`]); the bytes are not converted.
pub fn load_texture_rgba8(path: impl AsRef<Path>, srgb: bool) -> Result<Texture, IoError> {
    let path = path.as_ref();
    let bytes = read_input_file(path, MAX_TEXTURE_FILE_BYTES)?;
    decode_texture_rgba8(&bytes, path, srgb)
}

/// [`load_texture_rgba8`] from the bytes of a PNG or JPEG file; `label` names it in errors. The
/// size in the header is checked against [`MAX_IMAGE_SIDE`] and [`MAX_IMAGE_PIXELS`] before
/// decoding, and the decoder runs under the matching `image::Limits`.
pub fn decode_texture_rgba8(bytes: &[u8], label: &Path, srgb: bool) -> Result<Texture, IoError> {
    let read_err = |source| IoError::TextureRead {
        path: label.to_path_buf(),
        source,
    };
    let reader = || {
        image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| read_err(image::ImageError::IoError(e)))
    };
    let (width, height) = reader()?.into_dimensions().map_err(read_err)?;
    check_image_size(label, width as u64, height as u64)?;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_IMAGE_SIDE);
    limits.max_image_height = Some(MAX_IMAGE_SIDE);
    // The decoded image (up to 8 bytes per pixel for 16-bit RGBA) plus the decoder's own buffers.
    limits.max_alloc = Some(MAX_IMAGE_PIXELS * 8 + (64 << 20));
    let mut reader = reader()?;
    reader.limits(limits);
    let img = reader.decode().map_err(read_err)?;
    let rgba = img.to_rgba8();
    Ok(Texture {
        width: rgba.width(),
        height: rgba.height(),
        rgba8: rgba.into_raw(),
        srgb,
    })
}
