//! Subsurface-scattering profiles for translucent layered materials (skin): diffusion after Jensen
//! et al. 2001 (dipole), Donner & Jensen 2005 (multipole, layers, rough boundaries), d'Eon 2012
//! (better dipole) and Habel et al. 2013 (photon beam diffusion); a Monte Carlo transport solve they
//! are measured against; and the sum-of-Gaussians fits of d'Eon, Luebke & Enderton 2007 (GPU Gems 3
//! ch. 14). Formulas: `shared/REFERENCE.md` sections 1 and 2 and the module docs.
//!
//! Units: lengths in mm, coefficients in 1/mm, profiles R(r), T(r) in 1/mm^2 (their plane integral
//! is the dimensionless total reflectance / transmittance).
//!
//! Entry points:
//! - [`dipole::profile`], [`dipole::total_reflectance`]: semi-infinite medium.
//! - [`multipole::Slab`]: slab of finite thickness with its own top/bottom [`Boundary`].
//! - [`layers::combine`]: any stack of [`layers::Layer`]s, combined in the frequency domain.
//! - [`mc::solve`]: Monte Carlo radiative transfer in planar stacks; [`mc_data`]: its results for
//!   the presets (shipped) and a cache; [`chandrasekhar`]: the exact half-space it is checked on.
//! - [`pbd::pbd_profile`]: photon beam diffusion; [`models`]: every model by name, the default,
//!   and the error against Monte Carlo.
//! - [`fit::fit_gaussians`]: k Gaussians with shared variances, per-channel weights summing to Rd.
//! - [`transmission::transmission_table`]: light through thin regions, on a material's variances.
//! - [`gauss_layers::combine_gaussian`]: the seed's "Hack 1" (layers combined as Gaussian sums).
//! - [`presets::material`]: Jensen's measured table, a three-layer skin, d'Eon's six Gaussians.

// Per-channel formulas read best with an explicit channel index c.
#![allow(clippy::needless_range_loop)]

pub mod boundary;
pub mod chandrasekhar;
pub mod dipole;
pub mod fit;
pub mod gauss_layers;
pub mod hankel;
pub mod layers;
pub mod mc;
pub mod mc_data;
pub mod models;
pub mod multipole;
pub mod pbd;
pub mod presets;
pub mod transmission;

pub use boundary::Boundary;
pub use fit::{fit_gaussians, fit_weights_with_variances, Gaussian, GaussianFit};
pub use layers::{combine, Layer, Profile};
pub use multipole::Slab;
pub use presets::{material, Material};

/// One value per colour channel (R, G, B).
pub type Rgb = [f64; 3];

/// Channel names, for error messages and tables.
pub const CHANNELS: [&str; 3] = ["r", "g", "b"];

/// Errors for bad input. Every message names the offending parameter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    #[error("{name}[{channel}] = {value} is invalid: must be finite and >= 0 (1/mm)")]
    BadCoefficient {
        name: &'static str,
        channel: &'static str,
        value: f64,
    },
    #[error("sigma_t' = sigma_a + sigma_s_prime must be > 0 in channel {channel}")]
    ZeroExtinction { channel: &'static str },
    #[error("eta = {0} is invalid: the relative index of refraction must be finite and > 0")]
    BadEta(f64),
    #[error("roughness = {0} is invalid: the Beckmann slope must be finite and > 0")]
    BadRoughness(f64),
    #[error("thickness = {0} mm is invalid: must be finite and > 0")]
    BadThickness(f64),
    #[error(
        "thickness = {thickness} mm is not thicker than one transport mean free path 1/sigma_t' = \
         {mfp:.4} mm in channel {channel}: outside the multipole model (the real source would lie \
         on or below the bottom face); use the Monte Carlo solver (mc) for thinner layers"
    )]
    ThinSlab {
        thickness: f64,
        mfp: f64,
        channel: &'static str,
    },
    #[error("gaussians = {0} is invalid: the number of Gaussians must be in 1..=16")]
    BadGaussianCount(usize),
    #[error("variances: {0}")]
    BadVariances(String),
    #[error("layers: {0}")]
    BadLayers(String),
    #[error(
        "unknown material '{0}' (known: skin1, skin2, marble, apple, potato, skin3, deon-skin)"
    )]
    UnknownMaterial(String),
    #[error("layers file {file}: {message}")]
    LayersFile { file: String, message: String },
    #[error("Monte Carlo data {what}: {message}")]
    McData { what: String, message: String },
    #[error("profile model '{name}' is unknown (known: {known})")]
    UnknownModel { name: String, known: String },
    #[error("profile model {model}: {message}")]
    ModelScope {
        model: &'static str,
        message: String,
    },
}

pub type Result<T> = std::result::Result<T, Error>;

/// A homogeneous scattering medium. `eta` is its index of refraction relative to what lies above
/// (for a single medium in air: its own index).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Medium {
    pub sigma_a: Rgb,
    pub sigma_s_prime: Rgb,
    pub eta: f64,
}

impl Medium {
    pub fn new(sigma_a: Rgb, sigma_s_prime: Rgb, eta: f64) -> Result<Medium> {
        let m = Medium {
            sigma_a,
            sigma_s_prime,
            eta,
        };
        m.validate()?;
        Ok(m)
    }

    /// Checks coefficients (finite, >= 0, sigma_t' > 0) and eta (finite, > 0).
    pub fn validate(&self) -> Result<()> {
        for c in 0..3 {
            for (name, v) in [
                ("sigma_a", self.sigma_a[c]),
                ("sigma_s_prime", self.sigma_s_prime[c]),
            ] {
                if !v.is_finite() || v < 0.0 {
                    return Err(Error::BadCoefficient {
                        name,
                        channel: CHANNELS[c],
                        value: v,
                    });
                }
            }
            if self.sigma_a[c] + self.sigma_s_prime[c] <= 0.0 {
                return Err(Error::ZeroExtinction {
                    channel: CHANNELS[c],
                });
            }
        }
        check_eta(self.eta)
    }

    /// Per-channel derived constants of the diffusion approximation (REFERENCE.md section 1).
    pub fn channel(&self, c: usize) -> Channel {
        let sigma_t = self.sigma_a[c] + self.sigma_s_prime[c];
        Channel {
            alpha: self.sigma_s_prime[c] / sigma_t,
            sigma_t,
            sigma_tr: (3.0 * self.sigma_a[c] * sigma_t).sqrt(),
            d: 1.0 / (3.0 * sigma_t),
        }
    }

    /// Transport mean free path 1/sigma_t' per channel, mm.
    pub fn mean_free_path(&self) -> Rgb {
        std::array::from_fn(|c| 1.0 / (self.sigma_a[c] + self.sigma_s_prime[c]))
    }
}

pub(crate) fn check_eta(eta: f64) -> Result<()> {
    if !eta.is_finite() || eta <= 0.0 {
        return Err(Error::BadEta(eta));
    }
    Ok(())
}

/// Diffusion constants of one channel: alpha' (reduced albedo), sigma_t', sigma_tr, D.
#[derive(Debug, Clone, Copy)]
pub struct Channel {
    pub alpha: f64,
    pub sigma_t: f64,
    pub sigma_tr: f64,
    pub d: f64,
}

/// The radius grid every sampled [`Profile`] uses: r = 0, then geometric spacing from
/// [`GRID_R_MIN`] to [`GRID_R_MAX`] mm with [`GRID_PER_DECADE`] points per decade.
pub const GRID_R_MIN: f64 = 1e-4;
/// Last radius of the grid, mm.
pub const GRID_R_MAX: f64 = 64.0;
/// Points per decade of the geometric part of the grid.
pub const GRID_PER_DECADE: usize = 32;

/// The radius grid (mm): 0 followed by geometric spacing 1e-4 .. 64 mm, 32 points per decade
/// (ratio 1.0746 between neighbours, 188 radii in all).
pub fn radius_grid() -> Vec<f64> {
    let decades = (GRID_R_MAX / GRID_R_MIN).log10();
    let n = (decades * GRID_PER_DECADE as f64).round() as usize;
    let mut r = Vec::with_capacity(n + 2);
    r.push(0.0);
    for i in 0..=n {
        r.push(GRID_R_MIN * (GRID_R_MAX / GRID_R_MIN).powf(i as f64 / n as f64));
    }
    r
}

/// Plane integral int 2 pi r f(r) dr of a function sampled on a [`radius_grid`]-like grid:
/// trapezoid rule in ln r on the geometric part (accurate for profiles smooth in log r) plus the
/// trapezoid on [0, r_1].
pub fn plane_integral(r_mm: &[f64], f: &[f64]) -> f64 {
    let q = r_weights(r_mm);
    2.0 * std::f64::consts::PI * q.iter().zip(f).map(|(q, f)| q * f).sum::<f64>()
}

/// Quadrature weights q_j with int_0^rmax r f(r) dr ~= sum_j q_j f(r_j) (see [`plane_integral`]).
pub fn r_weights(r_mm: &[f64]) -> Vec<f64> {
    let n = r_mm.len();
    let mut q = vec![0.0; n];
    for j in 0..n.saturating_sub(1) {
        let (a, b) = (r_mm[j], r_mm[j + 1]);
        if a <= 0.0 {
            // [0, b]: trapezoid on r f(r), r f(r) = 0 at r = 0.
            q[j + 1] += 0.5 * b * b;
        } else {
            // trapezoid on r^2 f(r) in ln r
            let h = (b / a).ln();
            q[j] += 0.5 * h * a * a;
            q[j + 1] += 0.5 * h * b * b;
        }
    }
    q
}
