//! Materials: the `[material]` section resolved into a sum of Gaussians (d'Eon, Luebke & Enderton
//! 2007; REFERENCE.md section 2) plus the surface parameters the passes need.
//!
//! * `deon-skin`: the published six-Gaussian table; each channel's weights sum to 1, so the albedo
//!   (map) sets the colour.
//! * a profile preset (`skin1`, `skin2`, `marble`, `apple`, `potato`, `skin3`) or physical
//!   `sigma_a`, `sigma_s_prime`, `eta`: the profile crate computes R(r) (dipole, or layers for `skin3`) and
//!   fits `gaussian_count` Gaussians; the weights are then scaled per channel so that they sum to
//!   the closed-form Rd (Jensen et al. 2001; the layer stack's exact total for `skin3`), keeping the
//!   rendered flat-surface radiance equal to Rd E / pi. The fit's relative error is kept.
//! * `gaussians = [[variance_mm2, r, g, b], ...]`: used as given.
//!
//! The Gaussians are sorted by variance, ascending, and validated.

use std::path::PathBuf;

use skin_profile::{presets, Gaussian, Layer, Medium};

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
}

/// The `[material]` section after validation (see [`crate::scene`]).
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialDesc {
    pub profile: ProfileSource,
    pub albedo: AlbedoSource,
    /// Tangent-space normal map, linear (UNORM), OpenGL convention (+Y = +V).
    pub normal_map: Option<PathBuf>,
    /// Specular intensity map, linear; scales rho_s.
    pub specular_map: Option<PathBuf>,
    pub rho_s: f32,
    /// Beckmann roughness m.
    pub roughness: f32,
    /// Albedo split: albedo^mix before the blurs, albedo^(1 - mix) after.
    pub mix: f32,
}

/// Everything the passes need to render a material.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedMaterial {
    /// `(variance_mm2, [w_r, w_g, w_b])`, sorted by variance ascending.
    pub gaussians: Vec<(f32, [f32; 3])>,
    /// Total diffuse reflectance per channel = sum of the weights.
    pub rd: [f32; 3],
    pub albedo: AlbedoSource,
    pub normal_map: Option<PathBuf>,
    pub specular_map: Option<PathBuf>,
    pub rho_s: f32,
    /// Beckmann roughness m.
    pub roughness: f32,
    pub mix: f32,
    /// For fitted profiles: the fit's relative error per channel (REFERENCE.md section 2).
    pub fit_rel_error: Option<[f32; 3]>,
}

impl ResolvedMaterial {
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
    let (gaussians, rd, fit_rel_error) = match &desc.profile {
        ProfileSource::DeonSkin => {
            let g = to_f32(&presets::deon_skin());
            let rd = sum_weights(&g);
            (g, rd, None)
        }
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
                    let g = to_f32(&g);
                    let rd = sum_weights(&g);
                    (g, rd, None)
                }
                presets::Material::Physical(layers) => fit_layers(&what, &layers, *gaussian_count)?,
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
            fit_layers(&what, &[Layer::new(medium, f64::INFINITY)], *gaussian_count)?
        }
        ProfileSource::Table(t) => {
            let mut g = t.clone();
            g.sort_by(|a, b| a.0.total_cmp(&b.0));
            let rd = sum_weights(&g);
            (g, rd, None)
        }
    };
    validate_gaussians(&gaussians)?;
    Ok(ResolvedMaterial {
        gaussians,
        rd,
        albedo: desc.albedo.clone(),
        normal_map: desc.normal_map.clone(),
        specular_map: desc.specular_map.clone(),
        rho_s: desc.rho_s,
        roughness: desc.roughness,
        mix: desc.mix,
        fit_rel_error,
    })
}

type Resolved = (Vec<(f32, [f32; 3])>, [f32; 3], Option<[f32; 3]>);

/// Profile of a layer stack, fitted with `k` Gaussians, weights scaled to the exact Rd.
fn fit_layers(what: &str, layers: &[Layer], k: usize) -> Result<Resolved, MaterialError> {
    let err = |source| MaterialError::Profile {
        what: what.to_string(),
        source,
    };
    let profile = skin_profile::combine(layers).map_err(err)?;
    // A single semi-infinite layer: Jensen et al. 2001's closed-form Rd; otherwise the stack's total.
    let rd = match layers {
        [only] if only.thickness_mm.is_infinite() => {
            skin_profile::dipole::total_reflectance(&only.medium)
        }
        _ => profile.rd,
    };
    let fit = skin_profile::fit_gaussians(&profile, k).map_err(err)?;
    let mut g = to_f32(&fit.gaussians);
    let fitted = sum_weights(&g);
    for (_, w) in &mut g {
        for c in 0..3 {
            if fitted[c] > 0.0 {
                w[c] *= rd[c] as f32 / fitted[c];
            }
        }
    }
    g.sort_by(|a, b| a.0.total_cmp(&b.0));
    let rd = sum_weights(&g);
    Ok((g, rd, Some(fit.rel_error.map(|e| e as f32))))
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
