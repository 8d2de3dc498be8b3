//! Boundary conditions: Fresnel diffuse reflectance, A = (1 + Fdr)/(1 - Fdr) (REFERENCE.md section 1),
//! and the rough-surface variant of Donner & Jensen 2005 (seed slide "Accounting for Rough
//! Surfaces"): Cook-Torrance BRDF with a Beckmann distribution, integrated by Monte Carlo.

use crate::{check_eta, Error, Result};
use rand::{Rng, SeedableRng};

/// The surface of a slab, seen from inside. `eta` = (index inside) / (index outside).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Boundary {
    /// Smooth dielectric interface; A from the Egan-Hilgeman polynomial Fdr(eta).
    Smooth { eta: f64 },
    /// Rough dielectric interface with Beckmann RMS slope `roughness` (m); rho_dt and the diffuse
    /// reflectance that sets A are Monte Carlo integrals of a Cook-Torrance BRDF.
    Rough { eta: f64, roughness: f64 },
}

/// Fixed seed of the Monte Carlo integrals, so results are reproducible.
pub const MC_SEED: u64 = 0x5eed_d1ff_0510_2005;
/// Strata over cos(theta) for the diffuse reflectance; each stratum takes [`MC_PER_STRATUM`] samples.
const MC_STRATA: usize = 256;
const MC_PER_STRATUM: usize = 256;
/// Samples of the microfacet normal for one rho_dt(cos theta).
const MC_RHO_DT: usize = 16384;

impl Boundary {
    /// Index-matched boundary (eta = 1).
    pub const MATCHED: Boundary = Boundary::Smooth { eta: 1.0 };

    pub fn eta(&self) -> f64 {
        match *self {
            Boundary::Smooth { eta } | Boundary::Rough { eta, .. } => eta,
        }
    }

    pub fn validate(&self) -> Result<()> {
        check_eta(self.eta())?;
        if let Boundary::Rough { roughness, .. } = *self {
            if !roughness.is_finite() || roughness <= 0.0 {
                return Err(Error::BadRoughness(roughness));
            }
        }
        Ok(())
    }

    /// Average diffuse reflectance of the boundary for light arriving from inside:
    /// Fdr(eta) for a smooth surface, the Monte Carlo hemispherical average of the Cook-Torrance
    /// reflectance (relative index 1/eta seen from inside) for a rough one.
    pub fn diffuse_reflectance(&self) -> Result<f64> {
        self.validate()?;
        Ok(match *self {
            Boundary::Smooth { eta } => fdr(eta),
            Boundary::Rough { eta, roughness } => {
                // rho_d = 2 int_0^1 R_h(mu) mu dmu, mu stratified with cosine-weighted density.
                let mut rng = rand_pcg::Pcg64::seed_from_u64(MC_SEED);
                let mut sum = 0.0;
                for s in 0..MC_STRATA {
                    for _ in 0..MC_PER_STRATUM {
                        let u = (s as f64 + rng.gen::<f64>()) / MC_STRATA as f64;
                        let mu = u.sqrt().max(1e-6);
                        sum += microfacet_reflectance_sample(mu, 1.0 / eta, roughness, &mut rng);
                    }
                }
                sum / (MC_STRATA * MC_PER_STRATUM) as f64
            }
        })
    }

    /// A = (1 + rho_d) / (1 - rho_d), the boundary-mismatch factor of the extrapolated boundary.
    pub fn a(&self) -> Result<f64> {
        let rho = self.diffuse_reflectance()?;
        Ok((1.0 + rho) / (1.0 - rho))
    }

    /// Directional transmittance rho_dt = 1 - int f_r (w.n) dw for light arriving from outside at
    /// cos(theta) = `cos_theta` (smooth: 1 - Fresnel). Always in [0, 1].
    pub fn rho_dt(&self, cos_theta: f64) -> Result<f64> {
        self.validate()?;
        if !(cos_theta.is_finite() && cos_theta > 0.0 && cos_theta <= 1.0) {
            return Err(Error::BadLayers(format!(
                "cos_theta = {cos_theta} must be in (0, 1]"
            )));
        }
        Ok(match *self {
            Boundary::Smooth { eta } => 1.0 - fresnel(cos_theta, eta),
            Boundary::Rough { eta, roughness } => {
                let mut rng = rand_pcg::Pcg64::seed_from_u64(MC_SEED);
                let sum: f64 = (0..MC_RHO_DT)
                    .map(|_| microfacet_reflectance_sample(cos_theta, eta, roughness, &mut rng))
                    .sum();
                (1.0 - sum / MC_RHO_DT as f64).clamp(0.0, 1.0)
            }
        })
    }
}

/// Fresnel diffuse reflectance, Egan-Hilgeman polynomial fit (REFERENCE.md section 1).
pub fn fdr(eta: f64) -> f64 {
    if eta >= 1.0 {
        -1.440 / (eta * eta) + 0.710 / eta + 0.668 + 0.0636 * eta
    } else {
        -0.4399 + 0.7099 / eta - 0.3319 / (eta * eta) + 0.0636 / (eta * eta * eta)
    }
}

/// Unpolarised Fresnel reflectance of a dielectric interface for incidence cosine `cos_i`,
/// relative index `n` = n_transmitted / n_incident (1 under total internal reflection).
pub fn fresnel(cos_i: f64, n: f64) -> f64 {
    let cos_i = cos_i.clamp(0.0, 1.0);
    let sin_t2 = (1.0 - cos_i * cos_i) / (n * n);
    if sin_t2 >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin_t2).sqrt();
    let rs = (cos_i - n * cos_t) / (cos_i + n * cos_t);
    let rp = (n * cos_i - cos_t) / (n * cos_i + cos_t);
    0.5 * (rs * rs + rp * rp)
}

/// One importance-sampled estimate of int f_r (w_i.n) dw_i for the Cook-Torrance BRDF
/// f_r = D G F / (4 (w_i.n)(w_o.n)) with Beckmann D (slope m), the V-cavity G of Cook & Torrance
/// 1982 and Fresnel F at the microfacet (relative index `n`). The microfacet normal h is drawn
/// with density D(h)(h.n), so the estimate is F G (o.h) / ((o.n)(h.n)).
fn microfacet_reflectance_sample(mu_o: f64, n: f64, m: f64, rng: &mut impl Rng) -> f64 {
    let o = [(1.0 - mu_o * mu_o).max(0.0).sqrt(), 0.0, mu_o];
    // Beckmann sampling: tan^2(theta_h) = -m^2 ln(1 - u)
    let tan2 = -m * m * (1.0 - rng.gen::<f64>()).ln();
    let cos_h = 1.0 / (1.0 + tan2).sqrt();
    let sin_h = (1.0 - cos_h * cos_h).max(0.0).sqrt();
    let phi = 2.0 * std::f64::consts::PI * rng.gen::<f64>();
    let h = [sin_h * phi.cos(), sin_h * phi.sin(), cos_h];
    let oh = o[0] * h[0] + o[1] * h[1] + o[2] * h[2];
    if oh <= 0.0 {
        return 0.0;
    }
    let mu_i = 2.0 * oh * h[2] - o[2];
    if mu_i <= 0.0 {
        return 0.0;
    }
    let g = (2.0 * cos_h * mu_o / oh)
        .min(2.0 * cos_h * mu_i / oh)
        .min(1.0);
    fresnel(oh, n) * g * oh / (mu_o * cos_h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fresnel_normal_incidence() {
        // ((n-1)/(n+1))^2
        assert!((fresnel(1.0, 1.5) - 0.04).abs() < 1e-12);
        assert_eq!(fresnel(0.1, 1.0 / 1.5), 1.0); // total internal reflection
    }
}
