//! Texel sizes, aspects and CPU decoding of the formats the readback supports.

use ash::vk;
use half::f16;

/// How one channel is stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Component {
    Unorm8,
    Srgb8,
    Unorm16,
    /// 24-bit unsigned normalized depth in the low bits of a 32-bit word (the buffer layout of
    /// the depth aspect of `X8_D24_UNORM_PACK32` and `D24_UNORM_S8_UINT`, Vulkan spec
    /// "Depth/stencil buffer-image copies").
    Unorm24,
    F16,
    F32,
}

impl Component {
    fn bytes(self) -> usize {
        match self {
            Component::Unorm8 | Component::Srgb8 => 1,
            Component::Unorm16 | Component::F16 => 2,
            Component::Unorm24 | Component::F32 => 4,
        }
    }
}

/// Channel count and storage of mip 0's copied aspect ([`view_aspect`]: the colour, or the
/// depth of a depth format) as a buffer copy lays it out, for the formats readback
/// understands; `None` for the rest. BGRA formats report 4 channels and are swizzled back to
/// RGBA by [`decode_rgba_f32`].
pub(crate) fn layout(format: vk::Format) -> Option<(usize, Component)> {
    use vk::Format as F;
    Some(match format {
        F::R8_UNORM => (1, Component::Unorm8),
        F::R8G8_UNORM => (2, Component::Unorm8),
        F::R8G8B8A8_UNORM | F::B8G8R8A8_UNORM => (4, Component::Unorm8),
        F::R8G8B8A8_SRGB | F::B8G8R8A8_SRGB => (4, Component::Srgb8),
        F::R16_UNORM | F::D16_UNORM => (1, Component::Unorm16),
        F::R16G16_UNORM => (2, Component::Unorm16),
        F::R16G16B16A16_UNORM => (4, Component::Unorm16),
        F::R16_SFLOAT => (1, Component::F16),
        F::R16G16_SFLOAT => (2, Component::F16),
        F::R16G16B16A16_SFLOAT => (4, Component::F16),
        F::R32_SFLOAT | F::D32_SFLOAT | F::D32_SFLOAT_S8_UINT => (1, Component::F32),
        F::X8_D24_UNORM_PACK32 | F::D24_UNORM_S8_UINT => (1, Component::Unorm24),
        F::R32G32_SFLOAT => (2, Component::F32),
        F::R32G32B32A32_SFLOAT => (4, Component::F32),
        _ => return None,
    })
}

/// Bytes per texel of mip 0's copied aspect, as [`layout`] describes it.
pub(crate) fn copy_texel_bytes(format: vk::Format) -> Option<u32> {
    layout(format).map(|(n, c)| (n * c.bytes()) as u32)
}

/// Bytes per texel of a format `upload_image` can fill from tightly packed texels (`None`
/// otherwise, including depth/stencil formats: a buffer copy fills one aspect only).
pub fn format_texel_bytes(format: vk::Format) -> Option<u32> {
    copy_texel_bytes(format).filter(|_| !has_stencil(format))
}

/// Whether a format has a depth component.
pub fn is_depth_format(format: vk::Format) -> bool {
    image_aspects(format).contains(vk::ImageAspectFlags::DEPTH)
}

/// Whether a format has a stencil component.
pub fn has_stencil(format: vk::Format) -> bool {
    image_aspects(format).contains(vk::ImageAspectFlags::STENCIL)
}

/// Every aspect a format has: COLOR, DEPTH, DEPTH | STENCIL or STENCIL. This is the aspect of
/// a barrier on the whole image (a layout transition of a depth/stencil format must name both
/// aspects unless `separateDepthStencilLayouts` is enabled, which this crate never relies
/// on: VUID-VkImageMemoryBarrier2-image-03320). The render graph's barriers, uploads and
/// readbacks all take it from here.
pub fn image_aspects(format: vk::Format) -> vk::ImageAspectFlags {
    use vk::Format as F;
    use vk::ImageAspectFlags as X;
    match format {
        F::D16_UNORM | F::X8_D24_UNORM_PACK32 | F::D32_SFLOAT => X::DEPTH,
        F::D16_UNORM_S8_UINT | F::D24_UNORM_S8_UINT | F::D32_SFLOAT_S8_UINT => {
            X::DEPTH | X::STENCIL
        }
        F::S8_UINT => X::STENCIL,
        _ => X::COLOR,
    }
}

/// The one aspect of an image's view and of its buffer copies: DEPTH for every format with
/// depth (a sampled view of a depth/stencil format must select exactly one aspect; used as an
/// attachment, a view's aspect is ignored and both aspects are attached: Vulkan spec, "Image
/// Views"), otherwise the format's only aspect.
pub fn view_aspect(format: vk::Format) -> vk::ImageAspectFlags {
    let all = image_aspects(format);
    if all.contains(vk::ImageAspectFlags::DEPTH) {
        vk::ImageAspectFlags::DEPTH
    } else {
        all
    }
}

/// sRGB decode (IEC 61966-2-1) of an 8-bit code value.
fn srgb_to_linear(code: u8) -> f32 {
    let c = code as f32 / 255.0;
    if c <= 0.040_45 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Decode tightly packed texels to RGBA f32. Missing channels read as G = B = 0, A = 1 (the
/// Vulkan "conversion to RGBA" rule); sRGB texels are decoded to linear, as a sampler would.
pub(crate) fn decode_rgba_f32(format: vk::Format, bytes: &[u8]) -> Option<Vec<f32>> {
    let (channels, comp) = layout(format)?;
    let texel = channels * comp.bytes();
    let bgra = matches!(
        format,
        vk::Format::B8G8R8A8_UNORM | vk::Format::B8G8R8A8_SRGB
    );
    let mut out = Vec::with_capacity(bytes.len() / texel * 4);
    for t in bytes.chunks_exact(texel) {
        let mut px = [0.0, 0.0, 0.0, 1.0];
        for (c, v) in px.iter_mut().enumerate().take(channels) {
            let b = &t[c * comp.bytes()..(c + 1) * comp.bytes()];
            *v = match comp {
                Component::Unorm8 => b[0] as f32 / 255.0,
                // sRGB formats keep alpha linear.
                Component::Srgb8 if c == 3 => b[0] as f32 / 255.0,
                Component::Srgb8 => srgb_to_linear(b[0]),
                Component::Unorm16 => u16::from_le_bytes([b[0], b[1]]) as f32 / 65535.0,
                Component::Unorm24 => {
                    let word = u32::from_le_bytes([b[0], b[1], b[2], b[3]]);
                    ((word & 0x00ff_ffff) as f64 / 16_777_215.0) as f32
                }
                Component::F16 => f16::from_le_bytes([b[0], b[1]]).to_f32(),
                Component::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
            };
        }
        if bgra {
            px.swap(0, 2);
        }
        out.extend_from_slice(&px);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decodes_known_texels() {
        let v = decode_rgba_f32(vk::Format::R8G8B8A8_UNORM, &[0, 51, 255, 102]).unwrap();
        assert_eq!(v, vec![0.0, 0.2, 1.0, 0.4]);
        let v = decode_rgba_f32(vk::Format::R16G16_SFLOAT, &[0x00, 0x3c, 0x00, 0xc0]).unwrap();
        assert_eq!(v, vec![1.0, -2.0, 0.0, 1.0]);
        // sRGB 188 decodes to 0.5029 (IEC 61966-2-1).
        let v = decode_rgba_f32(vk::Format::R8G8B8A8_SRGB, &[188, 0, 255, 255]).unwrap();
        assert!((v[0] - 0.502_886).abs() < 1e-5, "{}", v[0]);
        assert_eq!(&v[1..], &[0.0, 1.0, 1.0]);
        let v = decode_rgba_f32(vk::Format::B8G8R8A8_UNORM, &[255, 0, 0, 255]).unwrap();
        assert_eq!(v, vec![0.0, 0.0, 1.0, 1.0]);
        assert_eq!(format_texel_bytes(vk::Format::R16G16B16A16_SFLOAT), Some(8));
        assert_eq!(format_texel_bytes(vk::Format::D32_SFLOAT), Some(4));
        assert_eq!(format_texel_bytes(vk::Format::BC1_RGB_UNORM_BLOCK), None);
        // The depth aspect of D24S8 is copied as 32-bit words, depth in the low 24 bits (the
        // high byte is undefined): 0x00ffffff is 1.0, 0x00400000 is 2^22 / (2^24 - 1).
        let v = decode_rgba_f32(
            vk::Format::D24_UNORM_S8_UINT,
            &[0xff, 0xff, 0xff, 0xab, 0x00, 0x00, 0x40, 0xcd],
        )
        .unwrap();
        assert_eq!(v[0], 1.0);
        assert_eq!(v[4], (4_194_304.0f64 / 16_777_215.0) as f32);
        assert_eq!(copy_texel_bytes(vk::Format::D32_SFLOAT_S8_UINT), Some(4));
        assert_eq!(format_texel_bytes(vk::Format::D32_SFLOAT_S8_UINT), None);
    }

    #[test]
    fn one_definition_of_aspects() {
        use vk::Format as F;
        use vk::ImageAspectFlags as X;
        for (format, all, view) in [
            (F::R16G16B16A16_SFLOAT, X::COLOR, X::COLOR),
            (F::D16_UNORM, X::DEPTH, X::DEPTH),
            (F::X8_D24_UNORM_PACK32, X::DEPTH, X::DEPTH),
            (F::D32_SFLOAT, X::DEPTH, X::DEPTH),
            (F::D16_UNORM_S8_UINT, X::DEPTH | X::STENCIL, X::DEPTH),
            (F::D24_UNORM_S8_UINT, X::DEPTH | X::STENCIL, X::DEPTH),
            (F::D32_SFLOAT_S8_UINT, X::DEPTH | X::STENCIL, X::DEPTH),
            (F::S8_UINT, X::STENCIL, X::STENCIL),
        ] {
            assert_eq!(image_aspects(format), all, "{format:?}");
            assert_eq!(view_aspect(format), view, "{format:?}");
            assert_eq!(
                is_depth_format(format),
                all.contains(X::DEPTH),
                "{format:?}"
            );
            assert_eq!(has_stencil(format), all.contains(X::STENCIL), "{format:?}");
        }
    }
}
