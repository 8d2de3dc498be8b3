//! Materials: the `[material]` section resolved into a sum of Gaussians (d'Eon, Luebke & Enderton
//! 2007; REFERENCE.md section 2) plus the surface parameters the passes need.
//!
//! * `deon-skin`: the published six-Gaussian table; each channel's weights sum to 1, so the albedo
//!   (map) sets the colour.
//! * a profile preset (`skin1`, `skin2`, `marble`, `apple`, `potato`, `skin3`) or physical
//!   `sigma_a`, `sigma_s_prime`, `eta`: the profile crate computes R(r) with the model that
//!   `[material] profile` names (`dipole`, `multipole`, `better-dipole`, `pbd`, `mc`; default:
//!   [`skin_profile::models::default_model`], i.e. the shipped Monte Carlo result for the presets
//!   and photon beam diffusion for other half-spaces) and fits `gaussian_count` Gaussians whose
//!   weights sum to the profile's total Rd per channel (an energy-constrained fit, so the rendered
//!   flat-surface radiance is Rd E / pi). `fit_rel_error` is the error of exactly the weights the
//!   renderer gets (after their conversion to f32).
//! * `gaussians = [[variance_mm2, r, g, b], ...]`: used as given.
//!
//! The Gaussians are sorted by variance, ascending, and validated.

use std::path::PathBuf;
use std::sync::Arc;

use skin_profile::models::{self, ProfileModel};
use skin_profile::{presets, Gaussian, Layer, Medium};

pub use crate::texels::{MapSource, TexelFormat, TexelImage};

/// Errors while resolving a material. Messages name the key or preset at fault.
#[derive(Debug, thiserror::Error)]
pub enum MaterialError {
    #[error("[material] {what}: {source}")]
    Profile {
        what: String,
        #[source]
        source: skin_profile::Error,
    },
    #[error("[material] {key}: {message}")]
    Invalid { key: &'static str, message: String },
}

/// Where the diffusion profile comes from (validated `[material]` keys).
#[derive(Debug, Clone, PartialEq)]
pub enum ProfileSource {
    /// d'Eon's published six-Gaussian skin table.
    DeonSkin,
    /// A profile-crate preset, fitted with `gaussian_count` Gaussians.
    Preset { name: String, gaussian_count: usize },
    /// A semi-infinite homogeneous medium (1/mm), fitted with `gaussian_count` Gaussians.
    Physical {
        sigma_a: [f32; 3],
        sigma_s_prime: [f32; 3],
        eta: f32,
        gaussian_count: usize,
    },
    /// `(variance_mm2, [w_r, w_g, w_b])` as given.
    Table(Vec<(f32, [f32; 3])>),
}

/// The diffuse colour.
#[derive(Debug, Clone, PartialEq)]
pub enum AlbedoSource {
    /// Linear RGB in [0, 1].
    Constant([f32; 3]),
    /// An sRGB colour map (PNG or JPEG), sampled at (u, 1 - v).
    Map(PathBuf),
    /// [`procedural_skin_albedo`], laid out for the procedural head's UV islands.
    ProceduralSkin,
    /// Colour texels in memory (sampled at (u, 1 - v), as a map file is).
    Memory(Arc<TexelImage>),
}

/// The `[material]` section after validation (see [`crate::scene`]).
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialDesc {
    pub profile: ProfileSource,
    pub albedo: AlbedoSource,
    /// Tangent-space normal map, linear (UNORM), OpenGL convention (+Y = +V).
    pub normal_map: Option<MapSource>,
    /// Specular intensity map, linear; scales rho_s.
    pub specular_map: Option<MapSource>,
    pub rho_s: f32,
    /// Beckmann roughness m.
    pub roughness: f32,
    /// Albedo split: albedo^mix before the blurs, albedo^(1 - mix) after.
    pub mix: f32,
    /// `[material] profile`: the profile model of a physical material (None: the default).
    pub profile_model: Option<ProfileModel>,
}

/// Everything the passes need to render a material.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedMaterial {
    /// `(variance_mm2, [w_r, w_g, w_b])`, sorted by variance ascending.
    pub gaussians: Vec<(f32, [f32; 3])>,
    /// Total diffuse reflectance per channel = sum of the weights.
    pub rd: [f32; 3],
    pub albedo: AlbedoSource,
    pub normal_map: Option<MapSource>,
    pub specular_map: Option<MapSource>,
    pub rho_s: f32,
    /// Beckmann roughness m.
    pub roughness: f32,
    pub mix: f32,
    /// For fitted profiles: the relative error per channel (REFERENCE.md section 2) of these
    /// weights against the profile, over r >= `fit_r_min_mm`.
    pub fit_rel_error: Option<[f32; 3]>,
    /// For fitted profiles: the model the profile came from (`mc`, `pbd`, ...).
    pub profile_model: Option<&'static str>,
    /// Where the fit's error integral starts (0, or 0.05 mm for transport profiles).
    pub fit_r_min_mm: f32,
    /// Cosine-weighted hemispherical mean of the renderer's rho_dt for this material's rho_s and
    /// roughness, 2 int rho_dt(mu) mu dmu: the final pass divides its exit factor rho_dt(N.V) by
    /// it, so that the exit factor shapes the exitance over directions without removing any of
    /// it (Rd already counts only the light that got out; `shaders/final.frag`, crate README of
    /// skin-profile, "From a photon entering to radiance leaving").
    pub rho_dt_mean: f32,
}

impl ResolvedMaterial {
    /// `(1 - rho_dt_mean) / rho_s` (0 without specular): the share of diffuse light the specular
    /// lobe turns back, per unit rho_s, the final pass's `frame.environment.w`. A texel whose
    /// specular map scales rho_s to s normalises its exit factor by `1 - s * this`: exact at
    /// s = 0 and s = rho_s, and for every s where rho_dt is not clamped (rho_s <= 1 / pi).
    pub fn exit_lobe_albedo(&self) -> f32 {
        if self.rho_s > 0.0 {
            (1.0 - self.rho_dt_mean) / self.rho_s
        } else {
            0.0
        }
    }

    /// Variance increments of the blur chain, mm^2: texture i is blurred from texture i-1 with
    /// `v_i - v_(i-1)` (Gaussians compose by adding variances); the first texture is the irradiance
    /// itself, so the list has `gaussians.len() - 1` entries.
    pub fn blur_increments(&self) -> Vec<f32> {
        self.gaussians.windows(2).map(|w| w[1].0 - w[0].0).collect()
    }
}

/// Names accepted by `[material] preset` (the profile crate's presets).
pub fn preset_names() -> &'static [&'static str] {
    &presets::NAMES
}

/// Whether `name` is a profile-crate preset (case-insensitive).
pub fn is_known_preset(name: &str) -> bool {
    presets::NAMES.iter().any(|n| n.eq_ignore_ascii_case(name))
}

/// Resolves a validated material description: Gaussians (published, fitted or given), rd, maps.
pub fn resolve(desc: &MaterialDesc) -> Result<ResolvedMaterial, MaterialError> {
    let table = |g: Vec<(f32, [f32; 3])>| {
        let rd = sum_weights(&g);
        Fitted {
            gaussians: g,
            rd,
            fit_rel_error: None,
            model: None,
            r_min: 0.0,
        }
    };
    if desc.profile_model.is_some()
        && matches!(
            desc.profile,
            ProfileSource::DeonSkin | ProfileSource::Table(_)
        )
    {
        return Err(MaterialError::Invalid {
            key: "profile",
            message:
                "selects the model of a physical profile (a preset such as skin1, or sigma_a, \
                      sigma_s_prime, eta), not of a table of Gaussians"
                    .into(),
        });
    }
    let model = desc.profile_model;
    let fitted = match &desc.profile {
        ProfileSource::DeonSkin => table(to_f32(&presets::deon_skin())),
        ProfileSource::Preset {
            name,
            gaussian_count,
        } => {
            let what = format!("preset = \"{name}\"");
            let material = presets::material(name).map_err(|source| MaterialError::Profile {
                what: what.clone(),
                source,
            })?;
            match material {
                presets::Material::Gaussians(g) => {
                    if model.is_some() {
                        return Err(MaterialError::Invalid {
                            key: "profile",
                            message: format!("{what} is a table of Gaussians: no model to choose"),
                        });
                    }
                    table(to_f32(&g))
                }
                presets::Material::Physical(layers) => {
                    fit_layers(&what, &layers, *gaussian_count, model)?
                }
            }
        }
        ProfileSource::Physical {
            sigma_a,
            sigma_s_prime,
            eta,
            gaussian_count,
        } => {
            let what = "sigma_a, sigma_s_prime, eta".to_string();
            let medium = Medium::new(
                sigma_a.map(f64::from),
                sigma_s_prime.map(f64::from),
                *eta as f64,
            )
            .map_err(|source| MaterialError::Profile {
                what: what.clone(),
                source,
            })?;
            fit_layers(
                &what,
                &[Layer::new(medium, f64::INFINITY)],
                *gaussian_count,
                model,
            )?
        }
        ProfileSource::Table(t) => {
            let mut g = t.clone();
            g.sort_by(|a, b| a.0.total_cmp(&b.0));
            table(g)
        }
    };
    validate_gaussians(&fitted.gaussians)?;
    for (key, map) in [
        ("normal_map", &desc.normal_map),
        ("specular_map", &desc.specular_map),
    ] {
        if let Some(MapSource::Memory(t)) = map {
            if t.format() == TexelFormat::Rgba8Srgb {
                return Err(MaterialError::Invalid {
                    key,
                    message: "sRGB texels are for colour; this map is linear (use RGBA8 UNORM, \
                              RGBA16F or RGBA32F)"
                        .into(),
                });
            }
        }
    }
    Ok(ResolvedMaterial {
        gaussians: fitted.gaussians,
        rd: fitted.rd,
        albedo: desc.albedo.clone(),
        normal_map: desc.normal_map.clone(),
        specular_map: desc.specular_map.clone(),
        rho_s: desc.rho_s,
        roughness: desc.roughness,
        mix: desc.mix,
        fit_rel_error: fitted.fit_rel_error,
        profile_model: fitted.model,
        fit_r_min_mm: fitted.r_min,
        rho_dt_mean: rho_dt_mean(desc.rho_s, desc.roughness),
    })
}

/// Gaussians and what the fit reports.
struct Fitted {
    gaussians: Vec<(f32, [f32; 3])>,
    rd: [f32; 3],
    fit_rel_error: Option<[f32; 3]>,
    model: Option<&'static str>,
    r_min: f32,
}

/// Profile of a layer stack under `model` (default: [`models::default_model`]), fitted with `k`
/// Gaussians whose weights sum to the profile's Rd; the error is that of the f32 weights returned.
fn fit_layers(
    what: &str,
    layers: &[Layer],
    k: usize,
    model: Option<ProfileModel>,
) -> Result<Fitted, MaterialError> {
    let err = |source| MaterialError::Profile {
        what: what.to_string(),
        source,
    };
    let model = match model {
        Some(m) => m,
        None => models::default_model(layers).map_err(err)?,
    };
    let opts = models::ModelOptions {
        progress: true,
        ..Default::default()
    };
    let profile = models::profile_with(model, layers, opts)
        .map_err(err)?
        .profile;
    let r_min = model.fit_r_min_mm();
    let fit = skin_profile::fit::fit_gaussians_from(&profile, k, r_min).map_err(err)?;
    let mut g = to_f32(&fit.gaussians);
    g.sort_by(|a, b| a.0.total_cmp(&b.0));
    let used: Vec<Gaussian> = g
        .iter()
        .map(|(v, w)| Gaussian {
            variance_mm2: *v as f64,
            weights: w.map(f64::from),
        })
        .collect();
    let error = skin_profile::fit::rel_error(&profile.r_mm, &profile.r, &used, r_min);
    Ok(Fitted {
        rd: sum_weights(&g),
        gaussians: g,
        fit_rel_error: Some(error.map(|e| e as f32)),
        model: Some(model.name()),
        r_min: r_min as f32,
    })
}

/// Photons per channel and thickness when [`transmission_table`] uses Monte Carlo.
pub const TRANSMISSION_MC_PHOTONS: u64 = 1 << 18;

/// Light through thin regions of this material ([`skin_profile::transmission`]): the slab
/// transmittance T(r; d) over `thicknesses_mm` (ascending), fitted per thickness onto the
/// material's own Gaussian variances (`resolved.gaussians`), with T_total(d). From Monte Carlo
/// when the material's profile is `mc` or when a thickness is not more than one transport mean
/// free path of some layer (outside the multipole model), else from the multipole. Needs a
/// physical material: a table of Gaussians has no slab law.
pub fn transmission_table(
    desc: &MaterialDesc,
    resolved: &ResolvedMaterial,
    thicknesses_mm: &[f64],
) -> Result<skin_profile::transmission::TransmissionTable, MaterialError> {
    use skin_profile::transmission::{self, TransmissionSource};
    let Some((what, layers)) = slab_law_layers(desc)? else {
        return Err(no_slab_law());
    };
    let err = |source| MaterialError::Profile {
        what: what.clone(),
        source,
    };
    let variances: Vec<f64> = resolved.gaussians.iter().map(|g| g.0 as f64).collect();
    let mc = TransmissionSource::Mc {
        photons: TRANSMISSION_MC_PHOTONS,
    };
    if resolved.profile_model == Some("mc") {
        return transmission::transmission_table(&layers, &variances, thicknesses_mm, mc)
            .map_err(err);
    }
    match transmission::transmission_table(
        &layers,
        &variances,
        thicknesses_mm,
        TransmissionSource::Multipole,
    ) {
        Err(skin_profile::Error::ThinSlab { .. }) => {
            transmission::transmission_table(&layers, &variances, thicknesses_mm, mc).map_err(err)
        }
        other => other.map_err(err),
    }
}

/// The layers whose slab stands for a thin region of this material, with the keys that named
/// them (for errors); `None` for a table of Gaussians, which has no slab law.
pub fn slab_law_layers(desc: &MaterialDesc) -> Result<Option<(String, Vec<Layer>)>, MaterialError> {
    Ok(Some(match &desc.profile {
        ProfileSource::Preset { name, .. } => match presets::material(name) {
            Ok(presets::Material::Physical(layers)) => (format!("preset = \"{name}\""), layers),
            _ => return Ok(None),
        },
        ProfileSource::Physical {
            sigma_a,
            sigma_s_prime,
            eta,
            ..
        } => {
            let what = "sigma_a, sigma_s_prime, eta".to_string();
            let m = Medium::new(
                sigma_a.map(f64::from),
                sigma_s_prime.map(f64::from),
                *eta as f64,
            )
            .map_err(|source| MaterialError::Profile {
                what: what.clone(),
                source,
            })?;
            (what, vec![Layer::new(m, f64::INFINITY)])
        }
        ProfileSource::DeonSkin | ProfileSource::Table(_) => return Ok(None),
    }))
}

fn no_slab_law() -> MaterialError {
    MaterialError::Invalid {
        key: "preset",
        message: "light through thin regions needs a physical material (a profile preset such as \
                  skin1, or sigma_a, sigma_s_prime, eta); a table of Gaussians has no slab law"
            .into(),
    }
}

/// 2 int_0^1 rho_dt(mu) mu dmu for the renderer's specular model (Kelemen / Szirmay-Kalos, F0 =
/// 0.028, Beckmann m, weight rho_s), with the shaders' clamp: 2 int max(0, 1 - rho_s a(mu)) mu dmu,
/// a the lobe's albedo ([`crate::tables::specular_albedo`]). With t = mu^2 (2 mu dmu = dt) this is
/// the plain mean over t, by the midpoint rule at 64 points (a is smooth in t; where rho_s > 1 / pi
/// the clamp puts a kink in it near grazing).
pub fn rho_dt_mean(rho_s: f32, roughness: f32) -> f32 {
    const N: usize = 64;
    let mut sum = 0.0;
    for i in 0..N {
        let mu = ((i as f64 + 0.5) / N as f64).sqrt();
        let albedo =
            crate::tables::specular_albedo(mu, roughness as f64, crate::tables::SKIN_F0, 64, 64);
        sum += (1.0 - rho_s as f64 * albedo).max(0.0);
    }
    (sum / N as f64) as f32
}

fn to_f32(g: &[Gaussian]) -> Vec<(f32, [f32; 3])> {
    g.iter()
        .map(|g| (g.variance_mm2 as f32, g.weights.map(|w| w as f32)))
        .collect()
}

fn sum_weights(g: &[(f32, [f32; 3])]) -> [f32; 3] {
    let mut s = [0.0; 3];
    for (_, w) in g {
        for c in 0..3 {
            s[c] += w[c];
        }
    }
    s
}

fn validate_gaussians(g: &[(f32, [f32; 3])]) -> Result<(), MaterialError> {
    let bad = |message: String| MaterialError::Invalid {
        key: "gaussians",
        message,
    };
    if !(2..=8).contains(&g.len()) {
        return Err(bad(format!(
            "{} Gaussians; the renderer needs 2..=8",
            g.len()
        )));
    }
    for (i, (v, w)) in g.iter().enumerate() {
        if !(v.is_finite() && *v > 0.0) {
            return Err(bad(format!(
                "variance #{i} = {v} mm^2 must be finite and > 0"
            )));
        }
        if !w.iter().all(|x| x.is_finite() && *x >= 0.0) {
            return Err(bad(format!("weights #{i} = {w:?} must be finite and >= 0")));
        }
    }
    if let Some(w) = g.windows(2).find(|w| w[1].0 <= w[0].0) {
        return Err(bad(format!(
            "variances must be distinct; {} mm^2 appears twice",
            w[0].0
        )));
    }
    Ok(())
}

/// Procedural skin albedo, `size x size` RGBA8, sRGB-encoded, top row first (sample at (u, 1 - v)).
/// A linear base colour (0.60, 0.38, 0.30) modulated by two octaves of value noise (blotches, +-8 %)
/// and sparse darker freckles; the procedural head's ear islands (v > 0.74) are slightly redder,
/// as thin, well-perfused skin is. Deterministic (integer hash, no RNG state).
pub fn procedural_skin_albedo(size: u32) -> Result<skin_io::Texture, MaterialError> {
    if !(4..=8192).contains(&size) {
        return Err(MaterialError::Invalid {
            key: "albedo_procedural",
            message: format!("texture size {size} is out of range 4..=8192"),
        });
    }
    let mut rgba8 = Vec::with_capacity((size * size * 4) as usize);
    for row in 0..size {
        let v = 1.0 - (row as f32 + 0.5) / size as f32;
        for col in 0..size {
            let u = (col as f32 + 0.5) / size as f32;
            let blotch = 0.65 * value_noise(u * 12.0, v * 12.0, 1)
                + 0.35 * value_noise(u * 40.0, v * 40.0, 2);
            let freckle = (value_noise(u * 160.0, v * 160.0, 3) - 0.82).max(0.0) / 0.18;
            let mut c = [0.60f32, 0.38, 0.30];
            if v > 0.74 {
                c = [0.62, 0.34, 0.28];
            }
            let k = 1.0 + 0.16 * (blotch - 0.5);
            let dark = [
                1.0 - 0.35 * freckle,
                1.0 - 0.45 * freckle,
                1.0 - 0.5 * freckle,
            ];
            for ch in 0..3 {
                rgba8.push(skin_io::linear_to_srgb8(
                    (c[ch] * k * dark[ch]).clamp(0.0, 1.0),
                ));
            }
            rgba8.push(255);
        }
    }
    Ok(skin_io::Texture {
        width: size,
        height: size,
        rgba8,
        srgb: true,
    })
}

/// Smooth value noise in [0, 1] on an integer lattice (bilinear with smoothstep weights).
fn value_noise(x: f32, y: f32, seed: u32) -> f32 {
    let (xi, yi) = (x.floor(), y.floor());
    let (fx, fy) = (x - xi, y - yi);
    let (sx, sy) = (fx * fx * (3.0 - 2.0 * fx), fy * fy * (3.0 - 2.0 * fy));
    let h = |i: f32, j: f32| lattice_hash(i as i32, j as i32, seed);
    let a = h(xi, yi) * (1.0 - sx) + h(xi + 1.0, yi) * sx;
    let b = h(xi, yi + 1.0) * (1.0 - sx) + h(xi + 1.0, yi + 1.0) * sx;
    a * (1.0 - sy) + b * sy
}

/// Integer hash of a lattice point to [0, 1) (a 32-bit avalanche mix, as in Wang / murmur finalisers).
fn lattice_hash(i: i32, j: i32, seed: u32) -> f32 {
    let mut h = (i as u32).wrapping_mul(0x8da6_b343)
        ^ (j as u32).wrapping_mul(0xd816_3841)
        ^ seed.wrapping_mul(0xcb1a_b31f);
    h ^= h >> 16;
    h = h.wrapping_mul(0x7feb_352d);
    h ^= h >> 15;
    h = h.wrapping_mul(0x846c_a68b);
    h ^= h >> 16;
    (h >> 8) as f32 / (1u32 << 24) as f32
}
