//! Texture and environment maps given as texels in memory rather than as files (an engine's
//! textures, through the C ABI): RGBA8 (sRGB or linear), RGBA16F or RGBA32F, top row first,
//! tightly packed. Every value is checked once, when the image is made, so the renderer never sees
//! a NaN or a short buffer.
//!
//! The values mean what the same map's 8-bit file would: colour in [0, 1] (sRGB-decoded for
//! `Rgba8Srgb`), a tangent-space normal as (n + 1) / 2, a specular intensity in [0, 1]; an
//! environment holds linear radiance (any non-negative value).

use std::path::PathBuf;
use std::sync::Arc;

/// How the texels of a [`TexelImage`] are stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TexelFormat {
    /// 8 bits per channel, sRGB-encoded colour (decoded to linear when sampled).
    Rgba8Srgb,
    /// 8 bits per channel, linear.
    Rgba8Unorm,
    /// IEEE half floats, linear.
    Rgba16F,
    /// IEEE floats, linear.
    Rgba32F,
}

impl TexelFormat {
    /// Bytes of one RGBA texel.
    pub fn texel_bytes(self) -> usize {
        match self {
            TexelFormat::Rgba8Srgb | TexelFormat::Rgba8Unorm => 4,
            TexelFormat::Rgba16F => 8,
            TexelFormat::Rgba32F => 16,
        }
    }

    /// The Vulkan format the texels are uploaded in.
    pub fn vk_format(self) -> skin_vk::vk::Format {
        use skin_vk::vk::Format;
        match self {
            TexelFormat::Rgba8Srgb => Format::R8G8B8A8_SRGB,
            TexelFormat::Rgba8Unorm => Format::R8G8B8A8_UNORM,
            TexelFormat::Rgba16F => Format::R16G16B16A16_SFLOAT,
            TexelFormat::Rgba32F => Format::R32G32B32A32_SFLOAT,
        }
    }
}

/// Why texels were refused; the message names the texel or the size at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct TexelError(pub String);

/// The largest side of a [`TexelImage`] (the device may allow less: its image limit is checked
/// when the image is uploaded).
pub const MAX_TEXEL_IMAGE_SIDE: u32 = 16384;

/// A checked RGBA image in memory: `width x height` texels, top row first.
#[derive(Clone, Debug, PartialEq)]
pub struct TexelImage {
    width: u32,
    height: u32,
    format: TexelFormat,
    bytes: Vec<u8>,
}

impl TexelImage {
    /// Checks the size (1..=[`MAX_TEXEL_IMAGE_SIDE`] per side, exactly `width * height` texels)
    /// and, for float formats, that every value is finite and non-negative.
    pub fn new(
        width: u32,
        height: u32,
        format: TexelFormat,
        bytes: Vec<u8>,
    ) -> Result<TexelImage, TexelError> {
        for (what, side) in [("width", width), ("height", height)] {
            if !(1..=MAX_TEXEL_IMAGE_SIDE).contains(&side) {
                return Err(TexelError(format!(
                    "{what} = {side} is out of range 1..={MAX_TEXEL_IMAGE_SIDE}"
                )));
            }
        }
        let needed = width as u64 * height as u64 * format.texel_bytes() as u64;
        if bytes.len() as u64 != needed {
            return Err(TexelError(format!(
                "{} bytes of texels for a {width} x {height} {format:?} image: exactly {needed} \
                 are needed ({} bytes per texel, rows tightly packed)",
                bytes.len(),
                format.texel_bytes()
            )));
        }
        let image = TexelImage {
            width,
            height,
            format,
            bytes,
        };
        if matches!(format, TexelFormat::Rgba16F | TexelFormat::Rgba32F) {
            let bad = image
                .values()
                .enumerate()
                .find(|(_, v)| !(*v >= 0.0 && v.is_finite()));
            if let Some((i, v)) = bad {
                let texel = i / 4;
                return Err(TexelError(format!(
                    "texel ({}, {}) channel {} = {v} must be finite and >= 0",
                    texel as u32 % width,
                    texel as u32 / width,
                    i % 4
                )));
            }
        }
        Ok(image)
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    pub fn format(&self) -> TexelFormat {
        self.format
    }

    /// The texels as stored (what is uploaded).
    pub fn bytes(&self) -> &[u8] {
        &self.bytes
    }

    /// Every channel value, linear (8-bit sRGB decoded, 8-bit linear / 255).
    fn values(&self) -> Box<dyn Iterator<Item = f32> + '_> {
        match self.format {
            TexelFormat::Rgba8Srgb => Box::new(self.bytes.chunks_exact(4).flat_map(|t| {
                [
                    skin_io::srgb8_to_linear(t[0]),
                    skin_io::srgb8_to_linear(t[1]),
                    skin_io::srgb8_to_linear(t[2]),
                    t[3] as f32 / 255.0,
                ]
            })),
            TexelFormat::Rgba8Unorm => Box::new(self.bytes.iter().map(|&b| b as f32 / 255.0)),
            TexelFormat::Rgba16F => Box::new(
                self.bytes
                    .chunks_exact(2)
                    .map(|b| half::f16::from_le_bytes([b[0], b[1]]).to_f32()),
            ),
            TexelFormat::Rgba32F => Box::new(
                self.bytes
                    .chunks_exact(4)
                    .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            ),
        }
    }

    /// The texels as linear RGBA f32 (what sampling the uploaded image gives, before filtering).
    pub fn to_rgba_f32(&self) -> Vec<f32> {
        self.values().collect()
    }
}

/// Where a texture map comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum MapSource {
    /// An image file (PNG or JPEG), decoded when the material is loaded.
    File(PathBuf),
    /// Texels in memory.
    Memory(Arc<TexelImage>),
}

impl MapSource {
    /// The file, if the map is one.
    pub fn path(&self) -> Option<&std::path::Path> {
        match self {
            MapSource::File(p) => Some(p),
            MapSource::Memory(_) => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_and_values_are_checked_and_name_the_texel() {
        let ok = TexelImage::new(2, 1, TexelFormat::Rgba8Unorm, vec![0; 8]).unwrap();
        assert_eq!(ok.to_rgba_f32(), vec![0.0; 8]);
        let short = TexelImage::new(2, 2, TexelFormat::Rgba16F, vec![0; 31]).unwrap_err();
        assert!(
            short.0.contains("31 bytes") && short.0.contains("exactly 32"),
            "{short}"
        );
        let zero = TexelImage::new(0, 2, TexelFormat::Rgba8Srgb, vec![]).unwrap_err();
        assert!(zero.0.contains("width = 0"), "{zero}");
        let mut floats: Vec<u8> = [0.5f32, 0.25, 1.0, 1.0, 0.0, f32::NAN, 0.0, 1.0]
            .iter()
            .flat_map(|f| f.to_le_bytes())
            .collect();
        let nan = TexelImage::new(2, 1, TexelFormat::Rgba32F, floats.clone()).unwrap_err();
        assert!(nan.0.contains("texel (1, 0) channel 1 = NaN"), "{nan}");
        floats[20..24].copy_from_slice(&(-1.0f32).to_le_bytes());
        let negative = TexelImage::new(2, 1, TexelFormat::Rgba32F, floats).unwrap_err();
        assert!(negative.0.contains("= -1"), "{negative}");
        // Half floats: +inf is 0x7c00.
        let inf = TexelImage::new(1, 1, TexelFormat::Rgba16F, vec![0, 0, 0, 0x7c, 0, 0, 0, 0])
            .unwrap_err();
        assert!(inf.0.contains("channel 1 = inf"), "{inf}");
    }

    #[test]
    fn srgb_texels_decode_to_linear() {
        let img = TexelImage::new(1, 1, TexelFormat::Rgba8Srgb, vec![255, 188, 0, 255]).unwrap();
        let v = img.to_rgba_f32();
        assert_eq!(v[0], 1.0);
        // sRGB 188/255 = 0.737 decodes to ((0.737 + 0.055) / 1.055)^2.4 = 0.5029.
        assert!((v[1] - 0.5029).abs() < 2e-3, "{}", v[1]);
        assert_eq!((v[2], v[3]), (0.0, 1.0));
    }
}
