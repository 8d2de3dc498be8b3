//! The separable screen-space kernel of the screen method (`[render] method = "screen"`, Jimenez et
//! al. 2015, "Separable Subsurface Scattering"), built from the material's sum of Gaussians (the same
//! fit the texture-space chain blurs with; not the exact profile).
//!
//! The 2D profile is R(r) = sum_i w_i G(v_i, r) with Rd = sum_i w_i per channel. Each pass of the
//! separable blur uses its 1D projection, normalised,
//!
//!   a(x) = sum_i w_i g(v_i, x) / Rd,    g(v, x) = e^(-x^2 / 2v) / sqrt(2 pi v),
//!
//! so that a step edge along x, blurred along x and then along y (where the image is constant, and a
//! integrates to 1), has exactly the profile's edge response sum_i w_i Phi(x / sqrt v_i) / Rd. (For
//! a sum of Gaussians the product a(x) a(y) is not R(r) / Rd, which is the method's separability
//! approximation; edges and flat regions do not see it.) The final pass multiplies by Rd.
//!
//! The kernel is `2 N + 1` taps, [`SCREEN_SIDE_TAPS`] = N a side, at offsets o_k = range (k / N)^2
//! (denser near the centre, where a(x) is peaked; Jimenez et al. 2015 space theirs the same way),
//! range = 3 sqrt(v_max). Tap k's weight is the integral of a(x) over its cell, the interval between
//! the midpoints to its neighbours, the outermost cell running to infinity. So the weights sum to
//! exactly 1 per channel, and one pass reproduces the edge response at every cell border. Each tap
//! also carries the share s_ki of Gaussian i in a(o_k), for the follow-surface term:
//! a(sqrt(o_k^2 + dz^2)) / a(o_k) = sum_i s_ki e^(-dz^2 / 2 v_i).

use skin_shaders::interface::{ScreenUniforms, MAX_GAUSSIANS, SCREEN_SIDE_TAPS};

use crate::cpu_reference::normal_cdf;

/// The kernel's reach in standard deviations of its widest Gaussian.
pub const RANGE_SIGMAS: f64 = 3.0;

/// One pass's taps, per channel.
#[derive(Clone, Debug, PartialEq)]
pub struct ScreenKernel {
    /// Offset of tap k along the surface in mm (tap 0 is the centre, 0; taps k >= 1 are used at +-o_k).
    pub offsets_mm: [f64; SCREEN_SIDE_TAPS + 1],
    /// Weight of tap k per channel (each of the two side taps has this weight): centre + 2 sum = 1.
    pub weights: [[f64; 3]; SCREEN_SIDE_TAPS + 1],
    /// `shares[k][i][c]`: the share of Gaussian i in a(o_k) for channel c (sums to 1 over i).
    pub shares: [[[f64; 3]; MAX_GAUSSIANS]; SCREEN_SIDE_TAPS + 1],
    /// Rd = sum_i w_i per channel.
    pub rd: [f64; 3],
    /// `(variance mm², weights)` of the material, as given.
    pub gaussians: Vec<(f32, [f32; 3])>,
}

/// 1D Gaussian of variance `v` at `x` (a zero variance is 0 off the centre).
fn gauss_1d(v: f64, x: f64) -> f64 {
    if v <= 0.0 {
        return if x == 0.0 { f64::INFINITY } else { 0.0 };
    }
    (-x * x / (2.0 * v)).exp() / (2.0 * std::f64::consts::PI * v).sqrt()
}

/// Phi(x / sqrt v), a step for a zero variance.
fn cdf(v: f64, x: f64) -> f64 {
    if v > 0.0 {
        normal_cdf(x / v.sqrt())
    } else if x > 0.0 {
        1.0
    } else if x < 0.0 {
        0.0
    } else {
        0.5
    }
}

impl ScreenKernel {
    /// The kernel of `gaussians` (`(variance mm², weights)`, at most [`MAX_GAUSSIANS`]; more are
    /// ignored). A channel whose weights sum to zero gets the identity kernel (centre weight 1).
    pub fn new(gaussians: &[(f32, [f32; 3])]) -> ScreenKernel {
        let gaussians: Vec<(f32, [f32; 3])> =
            gaussians.iter().take(MAX_GAUSSIANS).copied().collect();
        let mut rd = [0.0; 3];
        for (_, w) in &gaussians {
            for c in 0..3 {
                rd[c] += w[c] as f64;
            }
        }
        let v_max = gaussians.iter().map(|g| g.0 as f64).fold(0.0, f64::max);
        let range = RANGE_SIGMAS * v_max.sqrt();
        let n = SCREEN_SIDE_TAPS;
        let offsets_mm: [f64; SCREEN_SIDE_TAPS + 1] =
            std::array::from_fn(|k| range * (k as f64 / n as f64).powi(2));
        // Cell borders: b_k between taps k and k+1; the last cell runs to infinity.
        let border = |k: usize| {
            if k >= n {
                f64::INFINITY
            } else {
                0.5 * (offsets_mm[k] + offsets_mm[k + 1])
            }
        };
        // A(a, b) = integral of a(x) over [a, b], per channel.
        let integral = |a: f64, b: f64| -> [f64; 3] {
            let mut s = [0.0; 3];
            for &(v, w) in &gaussians {
                let share = cdf(v as f64, b) - cdf(v as f64, a);
                for c in 0..3 {
                    s[c] += w[c] as f64 * share;
                }
            }
            [0, 1, 2].map(|c| if rd[c] > 0.0 { s[c] / rd[c] } else { 0.0 })
        };
        let mut weights = [[0.0; 3]; SCREEN_SIDE_TAPS + 1];
        let centre = integral(-border(0), border(0));
        weights[0] = [0, 1, 2].map(|c| if rd[c] > 0.0 { centre[c] } else { 1.0 });
        for (k, w) in weights.iter_mut().enumerate().skip(1) {
            *w = integral(border(k - 1), border(k));
        }

        let mut shares = [[[0.0; 3]; MAX_GAUSSIANS]; SCREEN_SIDE_TAPS + 1];
        for (k, tap_shares) in shares.iter_mut().enumerate().skip(1) {
            let o = offsets_mm[k];
            for c in 0..3 {
                let values: Vec<f64> = gaussians
                    .iter()
                    .map(|&(v, w)| w[c] as f64 * gauss_1d(v as f64, o))
                    .collect();
                let total: f64 = values.iter().sum();
                if total > 0.0 && total.is_finite() {
                    for (i, value) in values.iter().enumerate() {
                        tap_shares[i][c] = value / total;
                    }
                } else if let Some(widest) =
                    (0..gaussians.len()).max_by(|&a, &b| gaussians[a].0.total_cmp(&gaussians[b].0))
                {
                    // Far out where every term underflows, the widest Gaussian dominates.
                    tap_shares[widest][c] = 1.0;
                }
            }
        }
        ScreenKernel {
            offsets_mm,
            weights,
            shares,
            rd,
            gaussians,
        }
    }

    /// The kernel's reach in mm (the outermost tap's offset).
    pub fn range_mm(&self) -> f64 {
        self.offsets_mm[SCREEN_SIDE_TAPS]
    }

    /// Sum of the weights of all `2 N + 1` taps per channel (1 by construction).
    pub fn total_weight(&self) -> [f64; 3] {
        [0, 1, 2]
            .map(|c| self.weights[0][c] + 2.0 * self.weights[1..].iter().map(|w| w[c]).sum::<f64>())
    }

    /// Second moment sum_k w_k o_k^2 of one pass (mm²), to compare with the profile's
    /// sum_i w_i v_i / Rd.
    pub fn second_moment(&self) -> [f64; 3] {
        [0, 1, 2].map(|c| {
            2.0 * self.weights[1..]
                .iter()
                .zip(&self.offsets_mm[1..])
                .map(|(w, o)| w[c] * o * o)
                .sum::<f64>()
        })
    }

    /// The normalised profile's second moment along one axis, sum_i w_i v_i / Rd (mm²).
    pub fn profile_second_moment(&self) -> [f64; 3] {
        [0, 1, 2].map(|c| {
            let s: f64 = self
                .gaussians
                .iter()
                .map(|&(v, w)| w[c] as f64 * v as f64)
                .sum();
            if self.rd[c] > 0.0 {
                s / self.rd[c]
            } else {
                0.0
            }
        })
    }

    /// What one pass of the discrete kernel makes of a unit step (1 for x > 0) at `x` mm from the
    /// edge, with point samples: the weights of the taps that land on the lit side (a tap exactly on
    /// the edge counts half).
    pub fn discrete_edge_response(&self, x: f64) -> [f64; 3] {
        let step = |p: f64| {
            if p > 0.0 {
                1.0
            } else if p < 0.0 {
                0.0
            } else {
                0.5
            }
        };
        [0, 1, 2].map(|c| {
            let sides: f64 = (1..=SCREEN_SIDE_TAPS)
                .map(|k| {
                    let o = self.offsets_mm[k];
                    self.weights[k][c] * (step(x + o) + step(x - o))
                })
                .sum();
            self.weights[0][c] * step(x) + sides
        })
    }

    /// The profile's own edge response, sum_i w_i Phi(x / sqrt v_i) / Rd per channel.
    pub fn edge_response(&self, x: f64) -> [f64; 3] {
        let mut r = [0.0; 3];
        for &(v, w) in &self.gaussians {
            let p = cdf(v as f64, x);
            for c in 0..3 {
                r[c] += w[c] as f64 * p;
            }
        }
        [0, 1, 2].map(|c| {
            if self.rd[c] > 0.0 {
                r[c] / self.rd[c]
            } else {
                0.0
            }
        })
    }

    /// The uniform block for a target whose focal length is `focal_px` pixels (`height / (2
    /// tan(fov_y / 2))`), with thin-region transmission on or off.
    pub fn uniforms(&self, focal_px: f32, transmission: bool) -> ScreenUniforms {
        let mut u = ScreenUniforms {
            params: [
                focal_px,
                self.gaussians.len() as f32,
                if transmission { 1.0 } else { 0.0 },
                0.0,
            ],
            ..Default::default()
        };
        u.rd = [self.rd[0] as f32, self.rd[1] as f32, self.rd[2] as f32, 0.0];
        for (i, &(v, _)) in self.gaussians.iter().enumerate() {
            u.inv_two_variance[i / 4][i % 4] = if v > 0.0 { 1.0 / (2.0 * v) } else { 1e30 };
        }
        for k in 0..=SCREEN_SIDE_TAPS {
            let w = self.weights[k];
            u.taps[k] = [
                w[0] as f32,
                w[1] as f32,
                w[2] as f32,
                self.offsets_mm[k] as f32,
            ];
            for i in 0..MAX_GAUSSIANS {
                let s = self.shares[k][i];
                u.shares[k * MAX_GAUSSIANS + i] = [s[0] as f32, s[1] as f32, s[2] as f32, 0.0];
            }
        }
        u
    }
}

/// Focal length in pixels of a camera with vertical field of view `fov_y_deg` on a target `height`
/// pixels tall: a length of L mm at view depth z mm spans L f / z pixels.
pub fn focal_length_px(fov_y_deg: f32, height: u32) -> f32 {
    height as f32 / (2.0 * (0.5 * fov_y_deg.to_radians()).tan())
}
