//! A scene from calls: the C descriptions of a mesh, a material, textures, a camera, lights, an
//! environment and render settings, checked and copied into `skin_render`'s types. The checks
//! and ranges are those of a scene file's keys (`skin_render::scene`), and every error names the
//! C field (`info->material->rho_s = 1.5 is out of range 0..=1`).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use skin_render::material::{
    self, AlbedoSource, MapSource, MaterialDesc, ProfileSource, TexelFormat, TexelImage,
};
use skin_render::scene::{
    Camera, Environment, EnvironmentSource, Light, RenderSettings, MAX_LENGTH_MM, MAX_VARIANCE_MM2,
};
use skin_render::Mesh;
use skin_shaders::interface::MAX_LIGHTS;

use crate::args;
use crate::error::CapiError;
use crate::types::*;

/// Most vertices of a mesh given in memory (16 Mi), and indices (3 per triangle, 32 Mi triangles).
pub const MAX_MESH_VERTICES: u32 = 1 << 24;
pub const MAX_MESH_INDICES: u32 = 3 << 25;

/// A field's name under its argument (`info->camera` + `fov_y_deg`).
fn field(arg: &str, name: &str) -> String {
    format!("{arg}->{name}")
}

fn finite(func: &'static str, what: String, v: &[f32]) -> Result<(), CapiError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(CapiError::invalid(
            func,
            what,
            format!("= {v:?} must be finite"),
        ))
    }
}

fn non_negative(func: &'static str, what: String, v: &[f32]) -> Result<(), CapiError> {
    finite(func, what.clone(), v)?;
    if v.iter().all(|x| *x >= 0.0) {
        Ok(())
    } else {
        Err(CapiError::invalid(
            func,
            what,
            format!("= {v:?} must be >= 0"),
        ))
    }
}

fn range_f(func: &'static str, what: String, v: f32, lo: f32, hi: f32) -> Result<(), CapiError> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(CapiError::invalid(
            func,
            what,
            format!("= {v} is out of range {lo}..={hi}"),
        ))
    }
}

fn range_u(func: &'static str, what: String, v: u32, lo: u32, hi: u32) -> Result<(), CapiError> {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(CapiError::invalid(
            func,
            what,
            format!("= {v} is out of range {lo}..={hi}"),
        ))
    }
}

fn boolean(func: &'static str, what: String, v: u32) -> Result<bool, CapiError> {
    match v {
        0 => Ok(false),
        1 => Ok(true),
        _ => Err(CapiError::invalid(
            func,
            what,
            format!("= {v} must be 0 or 1"),
        )),
    }
}

fn length(func: &'static str, what: String, v: &[f32]) -> Result<(), CapiError> {
    finite(func, what.clone(), v)?;
    if v.iter().all(|x| x.abs() <= MAX_LENGTH_MM) {
        Ok(())
    } else {
        Err(CapiError::invalid(
            func,
            what,
            format!("= {v:?} is out of range: lengths are at most {MAX_LENGTH_MM:e} mm (1 km)"),
        ))
    }
}

/// A direction: finite and not zero; returned normalised (in f64).
fn direction(func: &'static str, what: String, v: [f32; 3]) -> Result<[f32; 3], CapiError> {
    finite(func, what.clone(), &v)?;
    let d = glam::DVec3::from(v.map(f64::from));
    if d.length() > 1e-12 {
        Ok(d.normalize().as_vec3().into())
    } else {
        Err(CapiError::invalid(
            func,
            what,
            format!("= {v:?} must not be the zero vector"),
        ))
    }
}

/// An existing regular file.
fn file(func: &'static str, what: String, path: &str) -> Result<PathBuf, CapiError> {
    if path.is_empty() {
        return Err(CapiError::invalid(func, what, "is empty".into()));
    }
    let p = PathBuf::from(path);
    match std::fs::metadata(&p) {
        Ok(m) if m.is_file() => Ok(p),
        Ok(m) => Err(CapiError::invalid(
            func,
            what,
            format!(
                "= {path:?} is {}, not a file",
                skin_io::file_kind(&m.file_type())
            ),
        )),
        Err(e) => Err(CapiError::invalid(
            func,
            what,
            format!("= {path:?} cannot be read: {e}"),
        )),
    }
}

/// The mesh of a `skin_mesh_desc`: every array copied and checked (finite, in range, indices
/// naming vertices, normals and tangents not zero); tangents computed from the UVs if NULL.
///
/// # Safety
/// The arrays of `d` are NULL or hold the counts it states.
pub(crate) unsafe fn mesh(
    func: &'static str,
    arg: &str,
    d: &SkinMeshDesc,
) -> Result<Mesh, CapiError> {
    range_u(
        func,
        field(arg, "vertex_count"),
        d.vertex_count,
        3,
        MAX_MESH_VERTICES,
    )?;
    range_u(
        func,
        field(arg, "index_count"),
        d.index_count,
        3,
        MAX_MESH_INDICES,
    )?;
    if d.index_count % 3 != 0 {
        return Err(CapiError::invalid(
            func,
            field(arg, "index_count"),
            format!(
                "= {} is not a multiple of 3 (3 per triangle)",
                d.index_count
            ),
        ));
    }
    let n = d.vertex_count as usize;
    let required = |name: &str, null: bool| {
        if null {
            Err(CapiError::null(func, field(arg, name)))
        } else {
            Ok(())
        }
    };
    required("positions", d.positions.is_null())?;
    required("normals", d.normals.is_null())?;
    required("uvs", d.uvs.is_null())?;
    required("indices", d.indices.is_null())?;
    // SAFETY: the arrays hold the stated counts (caller's contract).
    let (positions, normals, uvs, indices) = unsafe {
        (
            args::vectors::<3>(func, &field(arg, "positions"), d.positions, n)?,
            args::vectors::<3>(func, &field(arg, "normals"), d.normals, n)?,
            args::vectors::<2>(func, &field(arg, "uvs"), d.uvs, n)?,
            args::slice(
                func,
                &field(arg, "indices"),
                d.indices,
                d.index_count as usize,
            )?,
        )
    };
    let bad = |name: &str, i: usize, v: &[f32], why: &str| {
        CapiError::invalid(
            func,
            format!("{arg}->{name}[{i}]"),
            format!("= {v:?} {why}"),
        )
    };
    for (i, v) in normals.iter().enumerate() {
        if !v.iter().all(|c| c.is_finite()) {
            return Err(bad("normals", i, v, "is not finite"));
        }
        if glam::Vec3::from(*v).length() < 1e-6 {
            return Err(bad("normals", i, v, "has zero length"));
        }
    }
    // Before anything indexes with them (tangents are computed from the triangles).
    if let Some((i, v)) = indices.iter().enumerate().find(|(_, v)| **v as usize >= n) {
        return Err(CapiError::invalid(
            func,
            format!("{arg}->indices[{i}]"),
            format!("= {v} is out of range: the mesh has {n} vertices"),
        ));
    }
    let mut mesh = Mesh {
        positions: positions.to_vec(),
        normals: normals.to_vec(),
        uvs: uvs.to_vec(),
        tangents: Vec::new(),
        indices: indices.to_vec(),
    };
    if d.tangents.is_null() {
        mesh.compute_tangents();
    } else {
        // SAFETY: as above.
        let tangents = unsafe { args::vectors::<4>(func, &field(arg, "tangents"), d.tangents, n) }?;
        for (i, t) in tangents.iter().enumerate() {
            if !t.iter().all(|c| c.is_finite()) {
                return Err(bad("tangents", i, t, "is not finite"));
            }
            if glam::Vec3::new(t[0], t[1], t[2]).length() < 1e-6 {
                return Err(bad("tangents", i, t, "has a zero xyz"));
            }
            if (t[3].abs() - 1.0).abs() > 1e-3 {
                return Err(bad("tangents", i, t, "has w (the handedness) not +1 or -1"));
            }
        }
        mesh.tangents = tangents.to_vec();
    }
    if let Err(e) = mesh.validate(Path::new(arg)) {
        let message = match e {
            skin_render::MeshError::Invalid { message, .. } => message,
            other => other.to_string(),
        };
        return Err(CapiError::invalid(
            func,
            arg,
            format!("is invalid: {message}"),
        ));
    }
    Ok(mesh)
}

/// What a texture is used for: decides the formats it may have and how a file is read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum TextureUse {
    /// Colour: a PNG/JPEG file is sRGB.
    Albedo,
    /// A linear map (normal, specular): a file is UNORM; sRGB texels are refused.
    Linear,
    /// An equirect environment: a file is an EXR.
    Environment,
}

/// Where a texture's texels come from.
pub(crate) enum TextureSource {
    File(PathBuf),
    Memory(Arc<TexelImage>),
}

/// A `skin_texture_desc` (NULL = `None`): a file that exists, or texels copied and checked.
///
/// # Safety
/// `p` is NULL or a valid struct whose path is NULL or NUL-terminated and whose texels hold
/// `texels_size` bytes.
pub(crate) unsafe fn texture(
    func: &'static str,
    arg: &str,
    p: *const SkinTextureDesc,
    usage: TextureUse,
) -> Result<Option<TextureSource>, CapiError> {
    // SAFETY: caller's contract.
    let Some(t) = unsafe { args::read_optional(func, arg, p) }? else {
        return Ok(None);
    };
    // SAFETY: caller's contract.
    let path = unsafe { args::optional_str(func, &field(arg, "path"), t.path) }?;
    match (path, t.texels.is_null()) {
        (Some(_), false) => Err(CapiError::invalid(
            func,
            field(arg, "path"),
            "and texels are both set: give one (a file, or texels in memory)".into(),
        )),
        (Some(path), true) => Ok(Some(TextureSource::File(file(
            func,
            field(arg, "path"),
            path,
        )?))),
        (None, true) => Err(CapiError::null(
            func,
            format!("{arg}->texels (and {arg}->path)"),
        )),
        (None, false) => {
            let format = match t.format {
                SKIN_TEXELS_RGBA8_SRGB => TexelFormat::Rgba8Srgb,
                SKIN_TEXELS_RGBA8_UNORM => TexelFormat::Rgba8Unorm,
                SKIN_TEXELS_RGBA16F => TexelFormat::Rgba16F,
                SKIN_TEXELS_RGBA32F => TexelFormat::Rgba32F,
                other => {
                    return Err(CapiError::invalid(
                        func,
                        field(arg, "format"),
                        format!(
                            "= {other} is not SKIN_TEXELS_RGBA8_SRGB (1), _RGBA8_UNORM (2), \
                             _RGBA16F (3) or _RGBA32F (4)"
                        ),
                    ))
                }
            };
            if usage == TextureUse::Linear && format == TexelFormat::Rgba8Srgb {
                return Err(CapiError::invalid(
                    func,
                    field(arg, "format"),
                    "= SKIN_TEXELS_RGBA8_SRGB, but this map is linear data, not colour: use \
                     SKIN_TEXELS_RGBA8_UNORM, _RGBA16F or _RGBA32F"
                        .into(),
                ));
            }
            for (name, side) in [("width", t.width), ("height", t.height)] {
                range_u(
                    func,
                    field(arg, name),
                    side,
                    1,
                    skin_render::texels::MAX_TEXEL_IMAGE_SIDE,
                )?;
            }
            let needed = t.width as u64 * t.height as u64 * format.texel_bytes() as u64;
            if t.texels_size as u64 != needed {
                return Err(CapiError::invalid(
                    func,
                    field(arg, "texels_size"),
                    format!(
                        "= {} bytes, but a {} x {} {format:?} image is exactly {needed} bytes",
                        t.texels_size, t.width, t.height
                    ),
                ));
            }
            // SAFETY: `texels` holds `texels_size` bytes (caller's contract); u8 needs no
            // alignment.
            let bytes = unsafe {
                args::slice(
                    func,
                    &field(arg, "texels"),
                    t.texels.cast::<u8>(),
                    t.texels_size,
                )
            }?;
            let image = TexelImage::new(t.width, t.height, format, bytes.to_vec())
                .map_err(|e| CapiError::invalid(func, field(arg, "texels"), e.0))?;
            Ok(Some(TextureSource::Memory(Arc::new(image))))
        }
    }
}

fn map_source(t: TextureSource) -> MapSource {
    match t {
        TextureSource::File(p) => MapSource::File(p),
        TextureSource::Memory(m) => MapSource::Memory(m),
    }
}

/// The material of a `skin_material_desc`.
///
/// # Safety
/// Its pointers are NULL or valid (header contract).
pub(crate) unsafe fn material(
    func: &'static str,
    arg: &str,
    d: &SkinMaterialDesc,
) -> Result<MaterialDesc, CapiError> {
    let fitted_count = || -> Result<usize, CapiError> {
        match d.gaussian_count {
            0 => Ok(6),
            n => {
                range_u(func, field(arg, "gaussian_count"), n, 2, 8)?;
                Ok(n as usize)
            }
        }
    };
    let profile = match d.profile {
        SKIN_PROFILE_DEON_SKIN => ProfileSource::DeonSkin,
        SKIN_PROFILE_PRESET => {
            // SAFETY: caller's contract.
            let name = unsafe { args::required_str(func, &field(arg, "preset"), d.preset) }?;
            if name == "deon-skin" {
                ProfileSource::DeonSkin
            } else if material::is_known_preset(name) {
                ProfileSource::Preset {
                    name: name.to_string(),
                    gaussian_count: fitted_count()?,
                }
            } else {
                return Err(CapiError::invalid(
                    func,
                    field(arg, "preset"),
                    format!(
                        "= {name:?} is not a known preset (known: deon-skin, {})",
                        material::preset_names().join(", ")
                    ),
                ));
            }
        }
        SKIN_PROFILE_PHYSICAL => {
            non_negative(func, field(arg, "sigma_a"), &d.sigma_a)?;
            finite(func, field(arg, "sigma_s_prime"), &d.sigma_s_prime)?;
            if !d.sigma_s_prime.iter().all(|s| *s > 0.0) {
                return Err(CapiError::invalid(
                    func,
                    field(arg, "sigma_s_prime"),
                    format!("= {:?} must be > 0", d.sigma_s_prime),
                ));
            }
            range_f(func, field(arg, "eta"), d.eta, 1.0, 3.0)?;
            ProfileSource::Physical {
                sigma_a: d.sigma_a,
                sigma_s_prime: d.sigma_s_prime,
                eta: d.eta,
                gaussian_count: fitted_count()?,
            }
        }
        SKIN_PROFILE_GAUSSIANS => {
            range_u(func, field(arg, "gaussian_count"), d.gaussian_count, 2, 8)?;
            // SAFETY: `gaussians` holds gaussian_count rows of 4 floats (caller's contract).
            let rows = unsafe {
                args::vectors::<4>(
                    func,
                    &field(arg, "gaussians"),
                    d.gaussians,
                    d.gaussian_count as usize,
                )
            }?;
            let mut table = Vec::with_capacity(rows.len());
            for (i, row) in rows.iter().enumerate() {
                let what = format!("{arg}->gaussians[{i}]");
                non_negative(func, what.clone(), row)?;
                if row[0] <= 0.0 || row[0] > MAX_VARIANCE_MM2 {
                    return Err(CapiError::invalid(
                        func,
                        what,
                        format!(
                            "= {row:?}: the variance must be in (0, {MAX_VARIANCE_MM2:e}] mm^2"
                        ),
                    ));
                }
                table.push((row[0], [row[1], row[2], row[3]]));
            }
            ProfileSource::Table(table)
        }
        other => {
            return Err(CapiError::invalid(
                func,
                field(arg, "profile"),
                format!(
                    "= {other} is not SKIN_PROFILE_DEON_SKIN (0), _PRESET (1), _PHYSICAL (2) or \
                     _GAUSSIANS (3)"
                ),
            ))
        }
    };
    // SAFETY: caller's contract for the three texture pointers.
    let (albedo_map, normal_map, specular_map) = unsafe {
        (
            texture(
                func,
                &field(arg, "albedo_map"),
                d.albedo_map,
                TextureUse::Albedo,
            )?,
            texture(
                func,
                &field(arg, "normal_map"),
                d.normal_map,
                TextureUse::Linear,
            )?,
            texture(
                func,
                &field(arg, "specular_map"),
                d.specular_map,
                TextureUse::Linear,
            )?,
        )
    };
    let albedo = match albedo_map {
        Some(TextureSource::File(p)) => AlbedoSource::Map(p),
        Some(TextureSource::Memory(m)) => AlbedoSource::Memory(m),
        None => {
            for (i, c) in d.albedo.iter().enumerate() {
                range_f(func, format!("{arg}->albedo[{i}]"), *c, 0.0, 1.0)?;
            }
            AlbedoSource::Constant(d.albedo)
        }
    };
    range_f(func, field(arg, "rho_s"), d.rho_s, 0.0, 1.0)?;
    range_f(func, field(arg, "roughness"), d.roughness, 0.01, 1.0)?;
    range_f(func, field(arg, "mix"), d.mix, 0.0, 1.0)?;
    // SAFETY: caller's contract.
    let profile_model =
        match unsafe { args::optional_str(func, &field(arg, "profile_model"), d.profile_model) }? {
            None => None,
            Some(name) => Some(
                skin_profile::models::ProfileModel::parse(name).map_err(|e| {
                    CapiError::invalid(
                        func,
                        field(arg, "profile_model"),
                        format!("= {name:?}: {e}"),
                    )
                })?,
            ),
        };
    Ok(MaterialDesc {
        profile_model,
        profile,
        albedo,
        normal_map: normal_map.map(map_source),
        specular_map: specular_map.map(map_source),
        rho_s: d.rho_s,
        roughness: d.roughness,
        mix: d.mix,
    })
}

/// The camera of a `skin_camera` (the checks of a scene file's `[camera]`).
pub(crate) fn camera(func: &'static str, arg: &str, c: &SkinCamera) -> Result<Camera, CapiError> {
    length(func, field(arg, "position"), &c.position)?;
    length(func, field(arg, "target"), &c.target)?;
    let up = direction(func, field(arg, "up"), c.up)?;
    let view = glam::Vec3::from(c.target) - glam::Vec3::from(c.position);
    if view.length() < 1e-6 {
        return Err(CapiError::invalid(
            func,
            field(arg, "target"),
            format!("= {:?} must differ from position", c.target),
        ));
    }
    if view.normalize().cross(glam::Vec3::from(up)).length() < 1e-4 {
        return Err(CapiError::invalid(
            func,
            field(arg, "up"),
            format!("= {:?} is parallel to the view direction", c.up),
        ));
    }
    range_f(func, field(arg, "fov_y_deg"), c.fov_y_deg, 1.0, 170.0)?;
    range_u(func, field(arg, "width"), c.width, 1, 16384)?;
    range_u(func, field(arg, "height"), c.height, 1, 16384)?;
    Ok(Camera {
        position: c.position,
        target: c.target,
        up,
        fov_y_deg: c.fov_y_deg,
        width: c.width,
        height: c.height,
    })
}

/// `count` lights at `p`, each a tagged `skin_light`; the array's stride is the first one's
/// `struct_size` (so a caller with a larger, newer `skin_light` works), and every element must
/// have that size.
///
/// # Safety
/// `p` is NULL or points to `count` lights of the stated size.
pub(crate) unsafe fn lights(
    func: &'static str,
    arg: &str,
    p: *const SkinLight,
    count: usize,
) -> Result<Vec<Light>, CapiError> {
    if count > MAX_LIGHTS {
        return Err(CapiError::invalid(
            func,
            format!("{arg} count"),
            format!("= {count}: at most {MAX_LIGHTS} lights are supported"),
        ));
    }
    if count == 0 {
        return Ok(Vec::new());
    }
    // SAFETY: caller's contract (the first element).
    let first = unsafe { args::read(func, &format!("{arg}[0]"), p) }?;
    let stride = first.struct_size as usize;
    let mut out = Vec::with_capacity(count);
    for i in 0..count {
        let what = format!("{arg}[{i}]");
        // SAFETY: element i is at i * stride bytes (caller's contract: `count` elements of
        // that size).
        let l = unsafe {
            args::read(
                func,
                &what,
                p.cast::<u8>().add(i * stride).cast::<SkinLight>(),
            )
        }?;
        if l.struct_size as usize != stride {
            return Err(CapiError::invalid(
                func,
                format!("{what}.struct_size"),
                format!(
                    "= {}, but {arg}[0].struct_size = {stride}: every element of the array has \
                     the same size",
                    l.struct_size
                ),
            ));
        }
        let radiance = format!("{what}.radiance");
        non_negative(func, radiance, &l.radiance)?;
        out.push(match l.kind {
            SKIN_LIGHT_POINT => {
                length(func, format!("{what}.position"), &l.position)?;
                Light::Point {
                    position: l.position,
                    intensity: l.radiance,
                }
            }
            SKIN_LIGHT_DIRECTIONAL => Light::Directional {
                direction: direction(func, format!("{what}.direction"), l.direction)?,
                irradiance: l.radiance,
            },
            other => {
                return Err(CapiError::invalid(
                    func,
                    format!("{what}.kind"),
                    format!("= {other} is not SKIN_LIGHT_POINT (1) or SKIN_LIGHT_DIRECTIONAL (2)"),
                ))
            }
        });
    }
    Ok(out)
}

/// The environment of a `skin_environment_desc`.
///
/// # Safety
/// Its map pointer is NULL or valid.
pub(crate) unsafe fn environment(
    func: &'static str,
    arg: &str,
    d: &SkinEnvironmentDesc,
) -> Result<Environment, CapiError> {
    range_f(func, field(arg, "intensity"), d.intensity, 0.0, f32::MAX)?;
    // SAFETY: caller's contract.
    let map = unsafe { texture(func, &field(arg, "map"), d.map, TextureUse::Environment) }?;
    let source = match map {
        Some(TextureSource::File(p)) => EnvironmentSource::Map(p),
        Some(TextureSource::Memory(m)) => EnvironmentSource::Texels(m),
        None => {
            non_negative(func, field(arg, "constant"), &d.constant)?;
            EnvironmentSource::Constant(d.constant)
        }
    };
    Ok(Environment {
        source,
        intensity: d.intensity,
    })
}

/// Render settings of a `skin_render_settings` (`method` stays the base scene's).
pub(crate) fn settings(
    func: &'static str,
    arg: &str,
    s: &SkinRenderSettings,
    base: &RenderSettings,
) -> Result<RenderSettings, CapiError> {
    range_u(
        func,
        field(arg, "irradiance_size"),
        s.irradiance_size,
        16,
        8192,
    )?;
    range_u(func, field(arg, "shadow_size"), s.shadow_size, 16, 8192)?;
    Ok(RenderSettings {
        method: base.method,
        irradiance_size: s.irradiance_size,
        shadow_size: s.shadow_size,
        tsm: boolean(func, field(arg, "tsm"), s.tsm)?,
        stretch: boolean(func, field(arg, "stretch"), s.stretch)?,
        seams: boolean(func, field(arg, "seams"), s.seams)?,
        specular: boolean(func, field(arg, "specular"), s.specular)?,
        reduced_blur: base.reduced_blur,
        lean_chain: base.lean_chain,
    })
}
