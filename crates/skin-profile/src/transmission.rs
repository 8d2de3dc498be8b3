//! Light through thin regions: the slab transmittance T(r; d) of a material tabulated over the
//! thickness d and fitted, per thickness, onto the material's own Gaussian variances, so that the
//! renderer's final pass stays a weighted sum of the blurred irradiance textures it already has
//! (texture i at the light-facing (u, v), weighted by w_i(d)). This replaces the translucent
//! shadow map's R(sqrt(r^2 + d^2)) (GPU Gems 3 ch. 14.5), which is the semi-infinite profile at a
//! distance and not a slab law.
//!
//! **The slab.** For a homogeneous material (one semi-infinite layer): a slab of that medium, d
//! thick, with the material's smooth boundary (index eta to air) on both faces. For a layer stack
//! (skin3): the stack mirrored, as an ear or eyelid has skin on both sides: the finite layers,
//! then the last layer cut to fill, then the finite layers in reverse; d must exceed twice the
//! finite layers' thickness.
//!
//! **Sources.** [`TransmissionSource::Multipole`]: Donner & Jensen's slab (homogeneous) or the
//! layered frequency-domain combination; exact totals; needs every layer thicker than one
//! transport mean free path (skin1's red channel: 1.3 mm). [`TransmissionSource::Mc`]: the Monte
//! Carlo solver at diffuse incidence (cached, [`crate::mc_data::solve_cached`]); any thickness.
//! T(r) is per photon entering the light-facing side (the renderer's irradiance there already
//! carries the entry transmittance), like R(r).
//!
//! **Fit.** Per thickness and channel, non-negative weights on the given variances minimising the
//! r-weighted L2 error (as for R), constrained so that sum_i w_i = T_total(d); the error of those
//! weights is reported per thickness ([`TransmissionTable::fit_error`]). [`TransmissionTable::at`]
//! interpolates between tabulated thicknesses: ln T_total linearly (the slab law is exponential in
//! d) and each Gaussian's share of it linearly.

use crate::fit::{fit_curve_weights, FitSpec};
use crate::mc::{Incidence, McConfig, McLayer};
use crate::{combine, mc_data, Boundary, Error, Layer, Profile, Result, Rgb, Slab};

/// Where T(r; d) comes from (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TransmissionSource {
    Multipole,
    /// Monte Carlo with this many photons per channel and thickness.
    Mc {
        photons: u64,
    },
}

/// T(r; d) fitted onto fixed variances, per tabulated thickness (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct TransmissionTable {
    /// Tabulated thicknesses, mm, ascending.
    pub thickness_mm: Vec<f64>,
    /// The material's Gaussian variances, mm^2 (the renderer's blur chain).
    pub variances_mm2: Vec<f64>,
    /// `weights[j][i]`: per-channel weight of Gaussian i at thickness j; sum_i = `total[j]`.
    pub weights: Vec<Vec<Rgb>>,
    /// T_total(d) per thickness: the slab's total transmittance per entered photon.
    pub total: Vec<Rgb>,
    /// Relative r-weighted L2 error of the weights against T(r; d), per thickness.
    pub fit_error: Vec<Rgb>,
    pub source: TransmissionSource,
}

impl TransmissionTable {
    /// Weights (per Gaussian) and T_total at thickness `d`, interpolated (module docs); clamped to
    /// the tabulated range.
    pub fn at(&self, d: f64) -> (Vec<Rgb>, Rgb) {
        let n = self.thickness_mm.len();
        let d = d.clamp(self.thickness_mm[0], self.thickness_mm[n - 1]);
        let j = self
            .thickness_mm
            .partition_point(|&t| t <= d)
            .clamp(1, n.max(2) - 1);
        if n == 1 {
            return (self.weights[0].clone(), self.total[0]);
        }
        let (d0, d1) = (self.thickness_mm[j - 1], self.thickness_mm[j]);
        let f = (d - d0) / (d1 - d0);
        let total: Rgb = std::array::from_fn(|c| {
            let (a, b) = (self.total[j - 1][c], self.total[j][c]);
            if a > 0.0 && b > 0.0 {
                (a.ln() * (1.0 - f) + b.ln() * f).exp()
            } else {
                a * (1.0 - f) + b * f
            }
        });
        let share = |k: usize, i: usize, c: usize| {
            let t = self.total[k][c];
            if t > 0.0 {
                self.weights[k][i][c] / t
            } else {
                0.0
            }
        };
        let weights = (0..self.variances_mm2.len())
            .map(|i| {
                std::array::from_fn(|c| {
                    total[c] * (share(j - 1, i, c) * (1.0 - f) + share(j, i, c) * f)
                })
            })
            .collect();
        (weights, total)
    }
}

/// The slab of thickness `d` that stands for a thin region of a material with these layers
/// (module docs).
pub fn slab_layers(layers: &[Layer], d: f64) -> Result<Vec<Layer>> {
    if !(d.is_finite() && d > 0.0) {
        return Err(Error::BadThickness(d));
    }
    let Some((last, finite)) = layers.split_last() else {
        return Err(Error::BadLayers("no layer".into()));
    };
    if !last.thickness_mm.is_infinite() {
        return Err(Error::BadLayers(
            "a thin-region slab is made from a material whose last layer is semi-infinite".into(),
        ));
    }
    let outer: f64 = finite.iter().map(|l| l.thickness_mm).sum();
    let middle = d - 2.0 * outer;
    if middle <= 0.0 {
        return Err(Error::BadLayers(format!(
            "thickness {d} mm is not more than twice the material's outer layers ({outer} mm)"
        )));
    }
    let mut out: Vec<Layer> = finite.to_vec();
    out.push(Layer {
        thickness_mm: middle,
        roughness: None,
        ..*last
    });
    for l in finite.iter().rev() {
        out.push(Layer {
            roughness: None,
            ..*l
        });
    }
    Ok(out)
}

/// T(r; d) of the slab standing for thickness `d` (module docs).
pub fn slab_transmittance(layers: &[Layer], d: f64, source: TransmissionSource) -> Result<Profile> {
    let slab = slab_layers(layers, d)?;
    match source {
        TransmissionSource::Multipole => {
            if let [l] = slab.as_slice() {
                let eta = l.medium.eta;
                let s = Slab::new(
                    l.medium,
                    d,
                    Boundary::Smooth { eta },
                    Boundary::Smooth { eta },
                )?;
                Ok(Profile::from_slab(&s))
            } else {
                combine(&slab)
            }
        }
        TransmissionSource::Mc { photons } => {
            let stack: Vec<McLayer> = slab.iter().map(McLayer::from_layer).collect();
            let cfg = McConfig::new(photons, Incidence::Diffuse);
            Ok(mc_data::solve_cached(&stack, &cfg)?.0.to_profile())
        }
    }
}

/// Tabulates T(r; d) over `thicknesses` (mm, ascending, each > 0) for a material with `layers`,
/// fitted onto `variances` (mm^2) with sum w = T_total(d) (module docs).
pub fn transmission_table(
    layers: &[Layer],
    variances: &[f64],
    thicknesses: &[f64],
    source: TransmissionSource,
) -> Result<TransmissionTable> {
    if thicknesses.is_empty() || thicknesses.windows(2).any(|w| w[1] <= w[0]) {
        return Err(Error::BadLayers(
            "thicknesses must be non-empty and strictly ascending".into(),
        ));
    }
    let r_min = match source {
        TransmissionSource::Multipole => 0.0,
        TransmissionSource::Mc { .. } => crate::fit::TRANSPORT_FIT_R_MIN_MM,
    };
    let mut table = TransmissionTable {
        thickness_mm: thicknesses.to_vec(),
        variances_mm2: variances.to_vec(),
        weights: Vec::new(),
        total: Vec::new(),
        fit_error: Vec::new(),
        source,
    };
    for &d in thicknesses {
        let p = slab_transmittance(layers, d, source)?;
        let fit = fit_curve_weights(
            &p.r_mm,
            &p.t,
            variances,
            FitSpec {
                totals: Some(p.td),
                r_min_mm: r_min,
            },
        )?;
        // the fit sorts by variance; report in the caller's order
        let weights = variances
            .iter()
            .map(|v| {
                fit.gaussians
                    .iter()
                    .find(|g| g.variance_mm2 == *v)
                    .map_or([0.0; 3], |g| g.weights)
            })
            .collect();
        table.weights.push(weights);
        table.total.push(p.td);
        table.fit_error.push(fit.rel_error);
    }
    Ok(table)
}
