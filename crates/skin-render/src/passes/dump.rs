//! `dump {name}`: copies of the frame's intermediates into images that outlive the frame, for
//! `--dump-passes` and the image tests (not a pass of the paper). The targets are made before the
//! graph is declared, and matched to the frame's images by name.

use skin_graph::{Handle, Image as GraphImage, ImageRead, ImageState, ImageWrite, RenderGraph};
use skin_vk::{vk, Context, Image, ImageDesc, VkError};

use super::{RGBA16F, RGBA32F};
use crate::formats::TSM_TERM_THICKNESS_RANGE_MM;
use crate::harness;

/// Sizes of what a frame can dump.
pub(crate) struct Layout {
    pub lights: usize,
    pub shadow_size: u32,
    pub irradiance_size: u32,
    /// Texels per side of each texture of the blur chain (texture 0, the irradiance, first).
    pub chain_sizes: Vec<u32>,
    /// The sides of the chain's stretch textures i >= 1, `None` where the chain blurs no
    /// stretch ([`super::blur_chain::stretch_sizes`]).
    pub chain_stretch: Option<Vec<u32>>,
    /// The frame's format of the shadow maps and the TSM term (`Renderer::tsm_format`).
    pub tsm_format: vk::Format,
    /// A screen-method frame at this target size: its images instead of the texture-space ones.
    pub screen: Option<(u32, u32)>,
    /// The final pass's sum is accumulated during the chain (`Renderer::set_accumulated_final`):
    /// dump `accumulated` too (texture-space frames only).
    pub accumulated: bool,
}

/// One copy target per intermediate, in the order the frame declares them: `tsm{i}`,
/// `stretch`, `irradiance`, `tsm_term`, `shadow_visibility`, `blur{i}`, `stretch{i}` (none for the
/// lean chain), then
/// `accumulated` (RGBA32F, as [`super::accumulate`] makes it) when the frame accumulates its sum
/// (a screen frame: `tsm{i}` and [`super::screen::DUMPS`]). On failure destroys those already
/// made.
pub(crate) fn create_targets(ctx: &Context, l: &Layout) -> Result<Vec<(String, Image)>, VkError> {
    let (n, s) = (l.irradiance_size, l.shadow_size);
    let mut names: Vec<(String, (u32, u32), vk::Format)> = Vec::new();
    for i in 0..l.lights {
        names.push((format!("tsm{i}"), (s, s), l.tsm_format));
    }
    if let Some(size) = l.screen {
        for (name, format) in super::screen::DUMPS {
            names.push((name.into(), size, format));
        }
    } else {
        names.push(("stretch".into(), (n, n), RGBA16F));
        names.push(("irradiance".into(), (n, n), RGBA16F));
        names.push(("tsm_term".into(), (n, n), l.tsm_format));
        names.push(("shadow_visibility".into(), (n, n), super::VISIBILITY));
        for (i, &m) in l.chain_sizes.iter().enumerate().skip(1) {
            names.push((format!("blur{i}"), (m, m), RGBA16F));
        }
        for (i, &m) in l.chain_stretch.iter().flatten().enumerate().skip(1) {
            names.push((format!("stretch{i}"), (m, m), RGBA16F));
        }
        if l.accumulated {
            names.push(("accumulated".into(), (n, n), RGBA32F));
        }
    }
    let usage = vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::TRANSFER_SRC;
    let mut out = Vec::new();
    for (name, (width, height), format) in names {
        let desc = ImageDesc::new(format!("dump {name}"), width, height, format, usage);
        match ctx.create_image(&desc) {
            Ok(image) => out.push((name, image)),
            Err(e) => {
                for (_, image) in out {
                    ctx.destroy_image(image);
                }
                return Err(e);
            }
        }
    }
    Ok(out)
}

/// A `dump {name}` copy pass for every target whose name is in `frame` (the frame's images by
/// name); each target is exported in `TRANSFER_SRC` for readback.
pub(crate) fn declare<'r>(
    rg: &mut RenderGraph<'r>,
    targets: &'r [(String, Image)],
    frame: &[(String, Handle<GraphImage>)],
) {
    for (name, image) in targets {
        let Some(&(_, src)) = frame.iter().find(|(n, _)| n == name) else {
            continue;
        };
        let mut dst = rg.import_image(image, ImageState::UNDEFINED);
        let mut pass = rg.add_pass(format!("dump {name}"));
        pass.read(&src, ImageRead::TransferSrc)
            .write(&mut dst, ImageWrite::TransferDst);
        // The pass's barriers put `src` in TRANSFER_SRC and the target in TRANSFER_DST.
        pass.record(move |pc| harness::copy_image(pc.ctx, pc.cmd, pc.image(src), pc.image(dst)));
        rg.export_image(dst, ImageState::TRANSFER_SRC);
    }
}

/// A dump's texels read back as RGBA f32, in the units the frame's docs give them: the TSM term's
/// thickness back to mm from its stored fraction of [`TSM_TERM_THICKNESS_RANGE_MM`], a shadow
/// map's distance back to mm from its fraction of `depth_range(light)` (near, far).
pub(crate) fn decode(name: &str, texels: &mut [f32], depth_range: impl Fn(usize) -> (f32, f32)) {
    if name == "tsm_term" {
        for t in texels.chunks_exact_mut(4) {
            t[0] *= TSM_TERM_THICKNESS_RANGE_MM;
        }
    } else if let Some(light) = name.strip_prefix("tsm").and_then(|i| i.parse().ok()) {
        let (near, far) = depth_range(light);
        for t in texels.chunks_exact_mut(4) {
            t[2] = near + t[2] * (far - near);
        }
    }
}
