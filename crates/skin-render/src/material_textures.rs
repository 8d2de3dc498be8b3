//! The material's textures on the device: albedo, normal and specular maps (with full mip chains,
//! since the final pass minifies them), the Beckmann and rho_dt lookup tables ([`crate::tables`])
//! and a black texture for unused slots. Files are read into [`TextureTexels`] first, so that a
//! bad file is reported before any device object exists. Maps read from files have their gutters
//! (texels outside every UV triangle of the mesh) filled from the islands next to them
//! ([`crate::texture_gutter`]); texels given in memory and the procedural albedo are used as given.

use std::sync::Arc;

use skin_vk::{vk, Context, Image, ImageDesc, VkError};

use crate::formats::{CONSTANT_FORMAT, TABLE_FORMAT, TRANSMISSION_FORMAT};
use crate::harness;
use crate::material::{
    AlbedoSource, MapSource, MaterialDesc, ResolvedMaterial, TexelFormat, TexelImage,
};
use crate::mesh::Mesh;
use crate::renderer::RenderError;
use crate::tables::{self, Table2D};
use crate::transmission::{transmission_texels, TransmissionTexels};
/// Side of the procedural skin albedo.
const PROCEDURAL_ALBEDO_SIZE: u32 = 1024;

/// An albedo, normal or specular map as loaded, before upload.
pub(crate) enum MapTexels {
    /// A 1x1 RGBA16F texture of this value (within 2^-11 relative: `formats`' tests).
    Constant([f32; 4]),
    Image(skin_io::Texture),
    /// Texels given in memory (checked when they were made).
    Memory(Arc<TexelImage>),
}

/// Everything [`Textures::new`] uploads, read from files and computed on the CPU.
pub(crate) struct TextureTexels {
    pub albedo: MapTexels,
    pub normal: MapTexels,
    pub specular: MapTexels,
    pub beckmann: Table2D,
    pub rho_dt: Table2D,
    pub transmission: TransmissionTexels,
}

impl TextureTexels {
    /// Reads the material's maps (errors name the file; gutters dilated over `mesh`'s UV
    /// triangles) and computes the tables, the thin-region weights from `desc` resolved as
    /// `material`.
    pub fn load(
        desc: &MaterialDesc,
        material: &ResolvedMaterial,
        mesh: &Mesh,
    ) -> Result<TextureTexels, RenderError> {
        Ok(TextureTexels {
            albedo: albedo_texels(&material.albedo, mesh)?,
            normal: normal_texels(&material.normal_map, mesh)?,
            specular: specular_texels(&material.specular_map, mesh)?,
            beckmann: tables::beckmann_table(tables::BECKMANN_WIDTH, tables::BECKMANN_HEIGHT)?,
            rho_dt: tables::rho_dt_table(tables::RHO_DT_SIZE)?,
            transmission: transmission_texels(desc, material)?,
        })
    }
}

/// A map file, its gutters dilated over `mesh`'s UV triangles.
fn map_file(path: &std::path::Path, srgb: bool, mesh: &Mesh) -> Result<MapTexels, RenderError> {
    let mut texture = skin_io::load_texture_rgba8(path, srgb)?;
    crate::texture_gutter::dilate_gutters(&mut texture, mesh);
    Ok(MapTexels::Image(texture))
}

/// The albedo: an sRGB colour map (gutters dilated over `mesh`), the procedural skin, or a
/// constant.
pub(crate) fn albedo_texels(albedo: &AlbedoSource, mesh: &Mesh) -> Result<MapTexels, RenderError> {
    Ok(match albedo {
        AlbedoSource::Constant(c) => MapTexels::Constant([c[0], c[1], c[2], 1.0]),
        AlbedoSource::Map(path) => map_file(path, true, mesh)?,
        AlbedoSource::ProceduralSkin => MapTexels::Image(crate::material::procedural_skin_albedo(
            PROCEDURAL_ALBEDO_SIZE,
        )?),
        AlbedoSource::Memory(texels) => MapTexels::Memory(texels.clone()),
    })
}

/// A linear map (a UNORM file, gutters dilated over `mesh`, or texels in memory), or `default`
/// without one.
fn linear_texels(
    map: &Option<MapSource>,
    default: [f32; 4],
    mesh: &Mesh,
) -> Result<MapTexels, RenderError> {
    Ok(match map {
        Some(MapSource::File(p)) => map_file(p, false, mesh)?,
        Some(MapSource::Memory(texels)) => MapTexels::Memory(texels.clone()),
        None => MapTexels::Constant(default),
    })
}

/// The tangent-space normal map; without one the flat normal (0, 0, 1).
pub(crate) fn normal_texels(
    map: &Option<MapSource>,
    mesh: &Mesh,
) -> Result<MapTexels, RenderError> {
    linear_texels(map, [0.5, 0.5, 1.0, 1.0], mesh)
}

/// The specular intensity map; without one 1 (rho_s as given).
pub(crate) fn specular_texels(
    map: &Option<MapSource>,
    mesh: &Mesh,
) -> Result<MapTexels, RenderError> {
    linear_texels(map, [1.0; 4], mesh)
}

/// The material's textures and lookup tables (sampled by the irradiance and final passes).
pub(crate) struct Textures {
    pub albedo: Image,
    pub normal: Image,
    pub specular: Image,
    pub beckmann: Image,
    pub rho_dt: Image,
    /// The thin-region weights w_i(d) ([`crate::transmission`]).
    pub transmission: Image,
    /// 1x1 zero texture for unused array slots (no light, fewer Gaussians) and absent inputs.
    pub black: Image,
}

impl Textures {
    /// Uploads everything; on failure destroys what was already made.
    pub fn new(ctx: &Context, t: &TextureTexels) -> Result<Textures, VkError> {
        let makers: [&dyn Fn() -> Result<Image, VkError>; 7] = [
            &|| upload_map(ctx, "albedo", &t.albedo),
            &|| upload_map(ctx, "normal-map", &t.normal),
            &|| upload_map(ctx, "specular-map", &t.specular),
            &|| upload_table(ctx, "beckmann", &t.beckmann),
            &|| upload_table(ctx, "rho_dt", &t.rho_dt),
            &|| upload_transmission(ctx, &t.transmission),
            &|| constant_texture(ctx, "black", [0.0; 4]),
        ];
        let [albedo, normal, specular, beckmann, rho_dt, transmission, black] =
            harness::create_all(ctx, makers, Context::destroy_image)?;
        Ok(Textures {
            albedo,
            normal,
            specular,
            beckmann,
            rho_dt,
            transmission,
            black,
        })
    }

    pub fn destroy(self, ctx: &Context) {
        for image in [
            self.albedo,
            self.normal,
            self.specular,
            self.beckmann,
            self.rho_dt,
            self.transmission,
            self.black,
        ] {
            ctx.destroy_image(image);
        }
    }
}

/// A map: an image with a full mip chain (an RGBA8 file, sRGB when the texture says so, or texels
/// in memory in their own format), or a constant.
pub(crate) fn upload_map(ctx: &Context, name: &str, map: &MapTexels) -> Result<Image, VkError> {
    let half_bytes: Vec<u8>;
    let (width, height, format, bytes) = match map {
        MapTexels::Constant(c) => return constant_texture(ctx, name, *c),
        MapTexels::Image(tex) => {
            let format = if tex.srgb {
                vk::Format::R8G8B8A8_SRGB
            } else {
                vk::Format::R8G8B8A8_UNORM
            };
            (tex.width, tex.height, format, &tex.rgba8[..])
        }
        // 32-bit floats are converted to half floats: maps are filtered linearly, which not every
        // device supports for 32-bit formats (issue 13 item 9).
        MapTexels::Memory(t) if t.format() == TexelFormat::Rgba32F => {
            half_bytes = t
                .bytes()
                .chunks_exact(4)
                .flat_map(|b| {
                    half::f16::from_f32(f32::from_le_bytes([b[0], b[1], b[2], b[3]])).to_le_bytes()
                })
                .collect::<Vec<u8>>();
            (
                t.width(),
                t.height(),
                vk::Format::R16G16B16A16_SFLOAT,
                &half_bytes[..],
            )
        }
        MapTexels::Memory(t) => (t.width(), t.height(), t.format().vk_format(), t.bytes()),
    };
    let mut desc = ImageDesc::new(name, width, height, format, vk::ImageUsageFlags::SAMPLED);
    desc.mip_levels = 32 - width.max(height).leading_zeros();
    ctx.upload_image(&desc, bytes)
}

fn constant_texture(ctx: &Context, name: &str, rgba: [f32; 4]) -> Result<Image, VkError> {
    let bytes: Vec<u8> = rgba
        .iter()
        .flat_map(|c| half::f16::from_f32(*c).to_le_bytes())
        .collect();
    ctx.upload_image(
        &ImageDesc::new(name, 1, 1, CONSTANT_FORMAT, vk::ImageUsageFlags::SAMPLED),
        &bytes,
    )
}

/// The thin-region weights as an RGBA16F texture (one row per Gaussian).
pub(crate) fn upload_transmission(ctx: &Context, t: &TransmissionTexels) -> Result<Image, VkError> {
    let desc = ImageDesc::new(
        "transmission",
        t.width,
        t.height,
        TRANSMISSION_FORMAT,
        vk::ImageUsageFlags::SAMPLED,
    );
    ctx.upload_image(&desc, &t.to_f16_bytes())
}

fn upload_table(ctx: &Context, name: &str, table: &Table2D) -> Result<Image, VkError> {
    let desc = ImageDesc::new(
        name,
        table.width,
        table.height,
        TABLE_FORMAT,
        vk::ImageUsageFlags::SAMPLED,
    );
    ctx.upload_image(&desc, &table.to_f16_bytes())
}
