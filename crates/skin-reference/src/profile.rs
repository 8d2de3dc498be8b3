//! The material's exact radial diffusion profile R(r) (1/mm^2 per channel), not the renderer's
//! Gaussian fit:
//!
//! - a Gaussian table (`deon-skin`, `gaussians = [...]`, a Gaussian preset): the sum of Gaussians
//!   itself, sum_i w_i e^(-r^2 / 2 v_i) / (2 pi v_i), which is then exact;
//! - a physical material (`skin1` ... `potato`, `skin3`, or sigma_a / sigma_s_prime / eta): the
//!   profile of the same model the real-time renderer fits (`[material] profile`, default
//!   [`skin_profile::models::default_model`]: the shipped Monte Carlo solve for the presets), so the
//!   two renderers differ only by their rendering, never by their physics. The `dipole` of one smooth
//!   half-space is evaluated in closed form (`skin_profile::dipole::profile`); every other model is
//!   sampled on its radius grid and interpolated linearly in (ln r, ln R). Unlike the real-time fit
//!   (which starts at the model's `fit_r_min_mm`), the reference keeps a transport solution's
//!   single-scattering core.
//!
//! The sum runs out to `r_max`, the smallest radius holding 99.9 % of the energy in every channel,
//! so the truncated profile carries 0.999 of the total (the last 0.1 % is dropped, not rescaled).
//! For speed R is tabulated on [0, r_max] at 16 384 uniform intervals and interpolated linearly.

use skin_profile::models::{self, ProfileModel};
use skin_profile::{presets, Gaussian, Layer, Medium, Rgb};
use skin_render::material::{MaterialDesc, ProfileSource};

use crate::ReferenceError;

/// Fraction of each channel's energy inside `r_max`.
pub const ENERGY_FRACTION: f64 = 0.999;
/// The core radius holds this fraction of the energy in its channel: small enough that the near
/// field resolves a transport profile's 1/r single-scattering core (crate README).
pub const CORE_FRACTION: f64 = 0.1;
/// Intervals of the lookup table on [0, r_max].
const TABLE_INTERVALS: usize = 16_384;

/// A radially symmetric profile, tabulated for the scattering sum.
#[derive(Debug, Clone)]
pub struct RadialProfile {
    /// Where R(r) comes from, for reports.
    pub source: String,
    /// The exact total diffuse reflectance where it is known in closed form (else the numerical plane
    /// integral), per channel.
    pub rd: Rgb,
    /// Radius holding [`ENERGY_FRACTION`] of the energy in every channel, mm.
    pub r_max: f64,
    /// Smallest radius holding [`CORE_FRACTION`] (10 %) of the energy in some channel, mm: the width of the profile's
    /// peak, which sets the finest cells of the near field.
    pub core_radius: f64,
    /// The plane integral of R over [0, r_max] per channel (about 0.999 rd).
    pub truncated_rd: Rgb,
    inv_dr: f32,
    table: Vec<[f32; 3]>,
}

impl RadialProfile {
    /// The exact profile of the material a scene resolves to (see the module docs).
    pub fn for_material(desc: &MaterialDesc) -> Result<RadialProfile, ReferenceError> {
        let err = |what: &str| {
            let what = what.to_string();
            move |source| ReferenceError::Profile { what, source }
        };
        match &desc.profile {
            ProfileSource::DeonSkin => Ok(Self::gaussians(
                "d'Eon et al. 2007 six Gaussians",
                presets::deon_skin(),
            )),
            ProfileSource::Table(t) => Ok(Self::gaussians(
                "[material] gaussians",
                t.iter()
                    .map(|&(v, w)| Gaussian {
                        variance_mm2: v as f64,
                        weights: w.map(f64::from),
                    })
                    .collect(),
            )),
            ProfileSource::Preset { name, .. } => {
                let what = format!("preset = \"{name}\"");
                match presets::material(name).map_err(err(&what))? {
                    presets::Material::Gaussians(g) => Ok(Self::gaussians(&what, g)),
                    presets::Material::Physical(layers) => {
                        Self::layers(&what, &layers, desc.profile_model)
                    }
                }
            }
            ProfileSource::Physical {
                sigma_a,
                sigma_s_prime,
                eta,
                ..
            } => {
                let what = "sigma_a, sigma_s_prime, eta";
                let medium = Medium::new(
                    sigma_a.map(f64::from),
                    sigma_s_prime.map(f64::from),
                    *eta as f64,
                )
                .map_err(err(what))?;
                Self::layers(
                    what,
                    &[Layer::new(medium, f64::INFINITY)],
                    desc.profile_model,
                )
            }
        }
    }

    /// A sum of Gaussians, exact.
    pub fn gaussians(what: &str, g: Vec<Gaussian>) -> RadialProfile {
        let rd = std::array::from_fn(|c| g.iter().map(|g| g.weights[c]).sum());
        let v_max = g.iter().map(|g| g.variance_mm2).fold(0.0, f64::max);
        Self::from_fn(
            format!("{what}: sum of {} Gaussians (exact)", g.len()),
            move |r| skin_profile::fit::eval_sum(&g, r),
            12.0 * v_max.sqrt(),
            Some(rd),
        )
    }

    /// A layer stack under `model` (None: the renderer's default for the stack): the dipole in closed
    /// form for one smooth semi-infinite layer, else the model's sampled profile.
    pub fn layers(
        what: &str,
        layers: &[Layer],
        model: Option<ProfileModel>,
    ) -> Result<RadialProfile, ReferenceError> {
        let err = |source| ReferenceError::Profile {
            what: what.to_string(),
            source,
        };
        let model = match model {
            Some(m) => m,
            None => models::default_model(layers).map_err(err)?,
        };
        if let (ProfileModel::Dipole, [only]) = (model, layers) {
            if only.thickness_mm.is_infinite() && only.roughness.is_none() {
                let medium = only.medium;
                return Ok(Self::from_fn(
                    format!("{what}: dipole, Jensen et al. 2001 (closed form)"),
                    move |r| skin_profile::dipole::profile(&medium, r),
                    1000.0,
                    Some(skin_profile::dipole::total_reflectance(&medium)),
                ));
            }
        }
        let opts = models::ModelOptions {
            progress: true,
            ..Default::default()
        };
        let profile = models::profile_with(model, layers, opts)
            .map_err(err)?
            .profile;
        let r_hi = *profile.r_mm.last().unwrap_or(&1.0);
        let rd = profile.rd;
        Ok(Self::from_fn(
            format!(
                "{what}: {} ({} layer(s), sampled to {r_hi} mm)",
                model.name(),
                layers.len()
            ),
            move |r| interpolate_log(&profile.r_mm, &profile.r, r),
            r_hi,
            Some(rd),
        ))
    }

    /// Tabulates `f` (R per channel, 1/mm^2) after finding `r_max` and the core radius from its
    /// plane integral over [0, r_hi] (`rd_exact`: the closed-form total, if there is one).
    pub fn from_fn(
        source: String,
        f: impl Fn(f64) -> Rgb,
        r_hi: f64,
        rd_exact: Option<Rgb>,
    ) -> RadialProfile {
        let (radii, cumulative) = cumulative_energy(&f, r_hi);
        let total = *cumulative.last().expect("the grid has points");
        let radius_at = |c: usize, fraction: f64| {
            let target = fraction * total[c];
            let k = cumulative
                .iter()
                .position(|e| e[c] >= target)
                .unwrap_or(radii.len() - 1);
            if k == 0 {
                return radii[0];
            }
            // Linear between the bracketing grid radii.
            let (e0, e1) = (cumulative[k - 1][c], cumulative[k][c]);
            let s = if e1 > e0 {
                (target - e0) / (e1 - e0)
            } else {
                1.0
            };
            radii[k - 1] + s * (radii[k] - radii[k - 1])
        };
        let live: Vec<usize> = (0..3).filter(|&c| total[c] > 0.0).collect();
        let r_max = live
            .iter()
            .map(|&c| radius_at(c, ENERGY_FRACTION))
            .fold(0.0, f64::max)
            .max(1e-6);
        let core_radius = live
            .iter()
            .map(|&c| radius_at(c, CORE_FRACTION))
            .fold(f64::INFINITY, f64::min)
            .min(r_max);
        let dr = r_max / TABLE_INTERVALS as f64;
        let table: Vec<[f32; 3]> = (0..=TABLE_INTERVALS)
            .map(|i| f(i as f64 * dr).map(|v| v.max(0.0) as f32))
            .collect();
        // Plane integral of the table itself (trapezoid on 2 pi r R(r)), what the sum actually uses.
        let truncated_rd = std::array::from_fn(|c| {
            let g = |i: usize| 2.0 * std::f64::consts::PI * (i as f64 * dr) * table[i][c] as f64;
            (0..TABLE_INTERVALS)
                .map(|i| 0.5 * dr * (g(i) + g(i + 1)))
                .sum()
        });
        RadialProfile {
            source,
            rd: rd_exact.unwrap_or(total),
            r_max,
            core_radius,
            truncated_rd,
            inv_dr: (1.0 / dr) as f32,
            table,
        }
    }

    /// R(r) per channel (1/mm^2); 0 at r >= r_max.
    #[inline]
    pub fn eval(&self, r: f32) -> [f32; 3] {
        let x = r * self.inv_dr;
        let i = x as usize;
        if i >= TABLE_INTERVALS {
            return [0.0; 3];
        }
        let f = x - i as f32;
        let (a, b) = (self.table[i], self.table[i + 1]);
        [
            a[0] + f * (b[0] - a[0]),
            a[1] + f * (b[1] - a[1]),
            a[2] + f * (b[2] - a[2]),
        ]
    }
}

/// Cumulative plane integral int_0^r 2 pi r' f(r') dr' on a geometric grid from 1e-5 mm to `r_hi`
/// (200 points per decade; trapezoid in ln r on 2 pi r^2 f, plus the trapezoid on [0, 1e-5]).
fn cumulative_energy(f: &impl Fn(f64) -> Rgb, r_hi: f64) -> (Vec<f64>, Vec<Rgb>) {
    let r_lo = 1e-5f64;
    let n = ((r_hi / r_lo).log10() * 200.0).ceil().max(1.0) as usize;
    let radii: Vec<f64> = (0..=n)
        .map(|i| r_lo * (r_hi / r_lo).powf(i as f64 / n as f64))
        .collect();
    let two_pi = 2.0 * std::f64::consts::PI;
    let values: Vec<Rgb> = radii.iter().map(|&r| f(r)).collect();
    let mut acc: Rgb = values[0].map(|v| 0.5 * two_pi * r_lo * r_lo * v.max(0.0));
    let mut cumulative = vec![acc];
    for i in 1..radii.len() {
        let h = (radii[i] / radii[i - 1]).ln();
        for c in 0..3 {
            let a = radii[i - 1].powi(2) * values[i - 1][c].max(0.0);
            let b = radii[i].powi(2) * values[i][c].max(0.0);
            acc[c] += two_pi * 0.5 * h * (a + b);
        }
        cumulative.push(acc);
    }
    (radii, cumulative)
}

/// Linear interpolation in (ln r, ln R) on a sampled profile (linear in R where a value is <= 0,
/// R(0) below the first positive radius); 0 beyond the last radius.
pub(crate) fn interpolate_log(r_mm: &[f64], values: &[Vec<f64>; 3], r: f64) -> Rgb {
    let k = r_mm.partition_point(|&x| x <= r);
    if k == 0 || k >= r_mm.len() {
        return if k == 0 {
            std::array::from_fn(|c| values[c][0])
        } else {
            [0.0; 3]
        };
    }
    let (r0, r1) = (r_mm[k - 1], r_mm[k]);
    std::array::from_fn(|c| {
        let (a, b) = (values[c][k - 1], values[c][k]);
        if r0 > 0.0 && a > 0.0 && b > 0.0 {
            let s = (r / r0).ln() / (r1 / r0).ln();
            (a.ln() + s * (b.ln() - a.ln())).exp()
        } else {
            a + (r - r0) / (r1 - r0) * (b - a)
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// d'Eon's table: the 99.9 % radius solves sum w_i e^(-r^2 / 2 v_i) = 0.001 sum w_i (the
    /// energy outside radius r of a 2D Gaussian is e^(-r^2 / 2v)); the table integrates to 0.999.
    #[test]
    fn gaussian_radius_and_truncated_energy() {
        let p = RadialProfile::gaussians("deon", presets::deon_skin());
        let outside = |c: usize, r: f64| -> f64 {
            presets::DEON_SKIN
                .iter()
                .map(|(v, w)| w[c] * (-r * r / (2.0 * v)).exp())
                .sum::<f64>()
                / presets::DEON_SKIN.iter().map(|(_, w)| w[c]).sum::<f64>()
        };
        let worst = (0..3).map(|c| outside(c, p.r_max)).fold(0.0, f64::max);
        assert!(
            (worst - 1e-3).abs() < 2e-6,
            "outside r_max = {} mm: {worst}",
            p.r_max
        );
        for c in 0..3 {
            let want = p.rd[c] * (1.0 - outside(c, p.r_max));
            assert!(
                (p.truncated_rd[c] - want).abs() < 1e-5 * p.rd[c],
                "{c}: {:?}",
                p.truncated_rd
            );
        }
        // The table reproduces the exact sum to interpolation accuracy at the peak and beyond.
        for r in [0.0, 0.013, 0.08, 0.5, 3.0] {
            let exact = skin_profile::fit::eval_sum(&presets::deon_skin(), r);
            let got = p.eval(r as f32);
            for c in 0..3 {
                assert!(
                    (got[c] as f64 - exact[c]).abs() <= 1e-4 * exact[c] + 1e-7,
                    "r {r}: {got:?} vs {exact:?}"
                );
            }
        }
    }

    /// The dipole's plane integral (numerical, over the table) is its closed-form Rd less 0.1 % in
    /// the widest channel (red, which sets r_max), less still in the others.
    #[test]
    fn dipole_energy_matches_closed_form() {
        let (_, s, a, eta) = presets::JENSEN_MEASURED[0];
        let m = Medium::new(a, s, eta).unwrap();
        let p = RadialProfile::layers(
            "skin1",
            &[Layer::new(m, f64::INFINITY)],
            Some(ProfileModel::Dipole),
        )
        .unwrap();
        let rd = skin_profile::dipole::total_reflectance(&m);
        let ratio: [f64; 3] = std::array::from_fn(|c| p.truncated_rd[c] / rd[c]);
        eprintln!("skin1 truncated / closed-form Rd: {ratio:?}");
        assert!((ratio[0] - ENERGY_FRACTION).abs() < 1e-4, "{ratio:?}");
        assert!(
            ratio[1..]
                .iter()
                .all(|&x| x > ENERGY_FRACTION && x < 1.0 + 1e-4),
            "{ratio:?}"
        );
        eprintln!(
            "skin1 dipole: r_max {:.2} mm, core radius {:.3} mm",
            p.r_max, p.core_radius
        );
    }

    /// A preset with no `[material] profile` uses the model the real-time renderer fits (the shipped
    /// Monte Carlo solve for skin1), not the dipole: the Rd of the two is the same to f32 rounding
    /// (the fit's weights sum to the profile's Rd), while the dipole's differs by several percent.
    #[test]
    #[allow(clippy::needless_range_loop)] // channel c indexes three arrays
    fn preset_profile_is_the_renderers_model() {
        let desc = skin_render::material::MaterialDesc {
            profile: ProfileSource::Preset {
                name: "skin1".into(),
                gaussian_count: 6,
            },
            albedo: skin_render::material::AlbedoSource::Constant([1.0; 3]),
            normal_map: None,
            specular_map: None,
            rho_s: 0.18,
            roughness: 0.3,
            mix: 0.5,
            profile_model: None,
        };
        let p = RadialProfile::for_material(&desc).unwrap();
        assert!(p.source.contains("mc"), "{}", p.source);
        let resolved = skin_render::material::resolve(&desc).unwrap();
        assert_eq!(resolved.profile_model, Some("mc"));
        let (_, s, a, eta) = presets::JENSEN_MEASURED[0];
        let dipole = skin_profile::dipole::total_reflectance(&Medium::new(a, s, eta).unwrap());
        for c in 0..3 {
            let fit = resolved.rd[c] as f64;
            assert!(
                (p.rd[c] / fit - 1.0).abs() < 1e-4,
                "{:?} vs {:?}",
                p.rd,
                resolved.rd
            );
            // The truncated table keeps the energy to 0.1 % plus the binning of the solve.
            assert!(
                (p.truncated_rd[c] / p.rd[c] - 1.0).abs() < 0.01,
                "{:?}",
                p.truncated_rd
            );
            eprintln!(
                "skin1 channel {c}: mc Rd {:.4}, dipole Rd {:.4}",
                p.rd[c], dipole[c]
            );
        }
        assert!(
            (0..3).any(|c| (dipole[c] / p.rd[c] - 1.0).abs() > 0.02),
            "the dipole should differ from the transport solve"
        );
    }
}
