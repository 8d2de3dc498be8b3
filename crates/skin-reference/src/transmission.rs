//! Light through thin regions for a physical material: the slab law T(rho; d), the transmittance
//! profile of a slab of the material d mm thick (per photon entering its far face, 1/mm^2 per
//! channel), from the profile crate ([`skin_profile::transmission::slab_transmittance`]: the
//! multipole where every layer is more than one transport mean free path thick, else Monte Carlo at
//! the real-time renderer's photon count, whose solves are cached on disk).
//!
//! **Where it applies.** A point x_i of the mesh is on the *far side* of x_o when the two face away
//! from each other through the object: their geometric normals point apart (n_i . n_o < 0) and
//! each lies behind the other's tangent plane ((x_i - x_o) . n_o < 0 and (x_o - x_i) . n_i < 0).
//! Two surfaces facing each other across air (a crease, a nostril) are not: there x_i lies in
//! front of x_o. The scattering sum ([`crate::scatter`]) weights a far-side point by the slab law
//! of the slab tangent to x_o, split along x_o's (interpolated) normal n_o: depth
//! d = -(x_i - x_o) . n_o, lateral offset rho = |(x_i - x_o) + d n_o|, weight T(rho; d) E_i A_i;
//! every other point keeps the half-space profile R(|x_o - x_i|). For a slab lit from behind that
//! is exactly E T_total(d) (tested against the multipole's closed-form total in
//! `tests/analytic.rs`); for a curved thin region (an ear flap) each pair sees the slab of its own
//! depth.
//!
//! **Tabulated.** T(rho; d_j) at the thicknesses [`THICKNESSES_MM`] (those the real-time table
//! solves, so Monte Carlo solves are shared through the cache, and 40 mm), each on [0, r_max] at
//! [`TABLE_INTERVALS`] uniform intervals (r_max: the half-space profile's 99.9 % radius, the reach of
//! the sum). Between two thicknesses, T_total is interpolated in ln T linearly in d (the slab law
//! decays exponentially) and the shape T / T_total linearly; beyond the last tabulated d, T is 0
//! (the pair is farther apart than r_max anyway); below the first (0.25 mm, only at rims), the
//! first's profile.
//!
//! A table of Gaussians (`deon-skin`, `gaussians = [...]`) has no slab to solve: its model of thin
//! regions is the half-space profile at a distance, R(sqrt(rho^2 + d^2)), which is what the sum over
//! the whole mesh gives with 3D distances, so such a material has no [`SlabTransmission`].

use skin_profile::transmission::{slab_transmittance, TransmissionSource};
use skin_profile::{Layer, Rgb};
use skin_render::material::MaterialDesc;

use crate::ReferenceError;

/// Thicknesses at which the slab law is solved, mm: the real-time renderer's 0.25 ... 30 mm, and
/// 40 mm so that a receiver's depth reaches past skin1's r_max of 21 mm and marble's of 34 mm.
pub const THICKNESSES_MM: [f64; 22] = [
    0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0, 12.0, 15.0,
    20.0, 25.0, 30.0, 40.0,
];

/// Intervals of each thickness's lookup table on [0, r_max].
pub const TABLE_INTERVALS: usize = 4096;

/// The slab law, tabulated (module docs).
#[derive(Debug, Clone)]
pub struct SlabTransmission {
    /// What each thickness was solved by, for reports.
    pub source: String,
    /// Tabulated thicknesses, mm, ascending.
    pub thickness_mm: Vec<f64>,
    /// T_total(d_j) per channel, as the profile crate gives it.
    pub total: Vec<Rgb>,
    ln_total: Vec<[f32; 3]>,
    /// T(rho; d_j) / T_total(d_j) on the uniform rho grid.
    shape: Vec<Vec<[f32; 3]>>,
    r_max: f32,
    inv_dr: f32,
}

impl SlabTransmission {
    /// The slab law of `desc`'s material with lateral reach `r_max` (mm), or `None` for a table of
    /// Gaussians (module docs).
    pub fn for_material(
        desc: &MaterialDesc,
        r_max: f64,
    ) -> Result<Option<SlabTransmission>, ReferenceError> {
        let Some((what, layers)) = skin_render::material::slab_law_layers(desc)? else {
            return Ok(None);
        };
        Self::for_layers(&what, &layers, r_max).map(Some)
    }

    /// The slab law of a layer stack whose last layer is semi-infinite (module docs).
    pub fn for_layers(
        what: &str,
        layers: &[Layer],
        r_max: f64,
    ) -> Result<SlabTransmission, ReferenceError> {
        let err = |source| ReferenceError::Profile {
            what: format!("{what} (thin-region slab law)"),
            source,
        };
        let dr = r_max / TABLE_INTERVALS as f64;
        let (mut thickness_mm, mut total, mut shape) = (Vec::new(), Vec::new(), Vec::new());
        let (mut multipole, mut mc) = (0, 0);
        for d in THICKNESSES_MM {
            let profile = match slab_transmittance(layers, d, TransmissionSource::Multipole) {
                Ok(p) => {
                    multipole += 1;
                    p
                }
                Err(skin_profile::Error::ThinSlab { .. }) => {
                    let source = TransmissionSource::Mc {
                        photons: skin_render::material::TRANSMISSION_MC_PHOTONS,
                    };
                    mc += 1;
                    slab_transmittance(layers, d, source).map_err(err)?
                }
                // A stack thinner than twice its outer layers has no slab of this thickness.
                Err(skin_profile::Error::BadLayers(_)) => continue,
                Err(e) => return Err(err(e)),
            };
            let td = profile.td;
            let table: Vec<[f32; 3]> = (0..=TABLE_INTERVALS)
                .map(|i| {
                    let t =
                        crate::profile::interpolate_log(&profile.r_mm, &profile.t, i as f64 * dr);
                    std::array::from_fn(|c| {
                        if td[c] > 0.0 {
                            (t[c].max(0.0) / td[c]) as f32
                        } else {
                            0.0
                        }
                    })
                })
                .collect();
            thickness_mm.push(d);
            total.push(td);
            shape.push(table);
        }
        if thickness_mm.is_empty() {
            return Err(err(skin_profile::Error::BadLayers(format!(
                "no slab of up to {} mm to solve",
                THICKNESSES_MM[THICKNESSES_MM.len() - 1]
            ))));
        }
        let ln_total = total
            .iter()
            .map(|t| {
                t.map(|v| {
                    if v > 0.0 {
                        v.ln() as f32
                    } else {
                        f32::NEG_INFINITY
                    }
                })
            })
            .collect();
        Ok(SlabTransmission {
            source: format!(
                "{what}: slab law T(rho; d) at {} thicknesses ({multipole} multipole, {mc} Monte Carlo)",
                thickness_mm.len()
            ),
            thickness_mm,
            total,
            ln_total,
            shape,
            r_max: r_max as f32,
            inv_dr: (1.0 / dr) as f32,
        })
    }

    /// T(rho; d) per channel, 1/mm^2 (module docs: interpolated between thicknesses).
    #[inline]
    pub fn eval(&self, rho: f32, d: f32) -> [f32; 3] {
        let x = rho * self.inv_dr;
        let i = x as usize;
        if i >= TABLE_INTERVALS || rho >= self.r_max {
            return [0.0; 3];
        }
        let ds = &self.thickness_mm;
        let n = ds.len();
        let d64 = d as f64;
        if d64 > ds[n - 1] {
            return [0.0; 3];
        }
        let fx = x - i as f32;
        let shape = |j: usize| {
            let (a, b) = (self.shape[j][i], self.shape[j][i + 1]);
            [0, 1, 2].map(|c| a[c] + fx * (b[c] - a[c]))
        };
        let k = ds.partition_point(|&t| t <= d64);
        if k == 0 || n == 1 {
            let (s, t) = (shape(0), self.total[0]);
            return [0, 1, 2].map(|c| s[c] * t[c] as f32);
        }
        let k = k.min(n - 1);
        let f = ((d64 - ds[k - 1]) / (ds[k] - ds[k - 1])).clamp(0.0, 1.0) as f32;
        let (s0, s1) = (shape(k - 1), shape(k));
        let (l0, l1) = (self.ln_total[k - 1], self.ln_total[k]);
        [0, 1, 2].map(|c| {
            let total = if l0[c].is_finite() && l1[c].is_finite() {
                (l0[c] + f * (l1[c] - l0[c])).exp()
            } else {
                0.0
            };
            total * (s0[c] + f * (s1[c] - s0[c]))
        })
    }

    /// T_total(d) as [`SlabTransmission::eval`] interpolates it (for reports and tests).
    pub fn total_at(&self, d: f64) -> Rgb {
        let ds = &self.thickness_mm;
        let n = ds.len();
        if d > ds[n - 1] {
            return [0.0; 3];
        }
        let k = ds.partition_point(|&t| t <= d);
        if k == 0 || n == 1 {
            return self.total[0];
        }
        let k = k.min(n - 1);
        let f = ((d - ds[k - 1]) / (ds[k] - ds[k - 1])).clamp(0.0, 1.0);
        std::array::from_fn(|c| {
            let (a, b) = (self.total[k - 1][c], self.total[k][c]);
            if a > 0.0 && b > 0.0 {
                (a.ln() * (1.0 - f) + b.ln() * f).exp()
            } else {
                0.0
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use skin_profile::{presets, Boundary, Medium, Slab};

    /// At a tabulated thickness the table's plane integral over [0, r_max] is the multipole's
    /// closed-form T_total (k = 0 of the image series, not the spatial profile it samples), less
    /// what lies beyond r_max; between thicknesses it follows ln T_total.
    #[test]
    fn table_integrates_to_the_multipole_total() {
        let (_, s, a, eta) = presets::JENSEN_MEASURED[0];
        let m = Medium::new(a, s, eta).unwrap();
        let t =
            SlabTransmission::for_layers("skin1", &[Layer::new(m, f64::INFINITY)], 21.0).unwrap();
        for d in [2.0f64, 4.0, 8.0] {
            let td = Slab::new(m, d, Boundary::Smooth { eta }, Boundary::Smooth { eta })
                .unwrap()
                .totals()
                .1;
            let dr = 21.0 / TABLE_INTERVALS as f64;
            let plane: [f64; 3] = std::array::from_fn(|c| {
                (0..TABLE_INTERVALS)
                    .map(|i| {
                        let g = |r: f64| {
                            2.0 * std::f64::consts::PI * r * t.eval(r as f32, d as f32)[c] as f64
                        };
                        0.5 * dr * (g(i as f64 * dr) + g((i + 1) as f64 * dr))
                    })
                    .sum()
            });
            for c in 0..3 {
                let ratio = plane[c] / td[c];
                eprintln!(
                    "skin1 slab d = {d} mm channel {c}: table plane integral / Td = {ratio:.5}"
                );
                // Measured 0.05 to 0.43 % short (the most at 8 mm in red: the tail beyond 21 mm).
                assert!((ratio - 1.0).abs() < 1e-2, "d {d} c {c}: {ratio}");
            }
        }
    }
}
