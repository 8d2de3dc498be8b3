//! Multipole diffusion for a slab of finite thickness (Donner & Jensen 2005; REFERENCE.md section 1).
//!
//! With extrapolation distances z_b(0) = 2 A_top D and z_b(d) = 2 A_bottom D, L = d + z_b(0) + z_b(d),
//! the sources for i = -n..n are
//!
//! ```text
//! z_r,i = 2 i L + l    (positive, l = 1/sigma_t')      z_v,i = 2 i L - l - 2 z_b(0)    (negative)
//! ```
//!
//! and each source at depth z contributes alpha'/(4 pi) z (1 + sigma_tr d) e^(-sigma_tr d) / d^3 to
//! R(r) (d = sqrt(r^2 + z^2)), and the same with (d - z) in place of z to T(r).
//!
//! **Frequency domain.** The 2D Fourier transform (Hankel transform of order 0) of one source
//! term is alpha'/2 sign(z) e^(-|z| s) with s = sqrt(sigma_tr^2 + k^2), k in rad/mm. Summed over
//! all i the sources form geometric series in q = e^(-2 L s), so R(k) and T(k) have exact closed
//! forms ([`Slab::reflectance_k`], [`Slab::transmittance_k`]); at k = 0 they give the totals Rd, Td.
//!
//! **Convergence rule for R(r), T(r).** Pairs i = +-n are added (n = 1, 2, ...) until the added
//! pair changes the value at that radius by less than [`PAIR_TOLERANCE`] (1e-6) relative to the
//! running sum, and n is at least the slab's minimum [`Slab::pairs`]: the first n at which the
//! added pair changes both the totals Rd + Td and the centre values R(0) + T(0) by less than
//! 1e-6 relative (at most [`MAX_PAIRS`]). The per-radius test matters in the tail, where the
//! images cancel and the slab profile falls much faster than any single image.
//! The totals returned by [`Slab::totals`] are the exact infinite sums, independent of n.

use crate::dipole::source_term;
use crate::{Boundary, Error, Medium, Result, Rgb, CHANNELS};

/// Relative size of the last added dipole pair at which the image series is stopped.
pub const PAIR_TOLERANCE: f64 = 1e-6;
/// Upper bound on dipole pairs (reached only for sigma_a < ~1e-9 / mm).
pub const MAX_PAIRS: usize = 100_000;

/// Smallest s L used in the closed forms, to keep 1/(1 - e^(-2Ls)) finite when sigma_a = 0, k = 0.
const MIN_SL: f64 = 1e-7;

/// A slab of one medium between two boundaries. `thickness` may be `f64::INFINITY`
/// (semi-infinite: the dipole, T = 0). Build with [`Slab::new`].
#[derive(Debug, Clone)]
pub struct Slab {
    pub medium: Medium,
    pub thickness: f64,
    pub top: Boundary,
    pub bottom: Boundary,
    ch: [SlabChannel; 3],
}

#[derive(Debug, Clone, Copy)]
struct SlabChannel {
    alpha: f64,
    sigma_tr: f64,
    /// depth of the real source, 1/sigma_t'
    l: f64,
    zb0: f64,
    zbd: f64,
    /// number of dipole pairs on each side of i = 0 used for R(r), T(r)
    pairs: usize,
}

impl Slab {
    /// Validates the medium and boundaries; `thickness` must be > 0 and more than one transport
    /// mean free path 1/sigma_t' in every channel ([`Error::ThinSlab`] otherwise: at exactly one,
    /// the real source sits on the bottom face and the image series does not converge).
    pub fn new(medium: Medium, thickness: f64, top: Boundary, bottom: Boundary) -> Result<Slab> {
        medium.validate()?;
        top.validate()?;
        bottom.validate()?;
        if thickness.is_nan() || thickness <= 0.0 {
            return Err(Error::BadThickness(thickness));
        }
        let mfp = medium.mean_free_path();
        for c in 0..3 {
            if thickness <= mfp[c] {
                return Err(Error::ThinSlab {
                    thickness,
                    mfp: mfp[c],
                    channel: CHANNELS[c],
                });
            }
        }
        let a_top = top.a()?;
        let a_bottom = if thickness.is_finite() {
            bottom.a()?
        } else {
            1.0
        };
        let mut ch = [SlabChannel {
            alpha: 0.0,
            sigma_tr: 0.0,
            l: 0.0,
            zb0: 0.0,
            zbd: 0.0,
            pairs: 0,
        }; 3];
        for (c, out) in ch.iter_mut().enumerate() {
            let k = medium.channel(c);
            *out = SlabChannel {
                alpha: k.alpha,
                sigma_tr: k.sigma_tr,
                l: 1.0 / k.sigma_t,
                zb0: 2.0 * a_top * k.d,
                zbd: 2.0 * a_bottom * k.d,
                pairs: 0,
            };
            if thickness.is_finite() {
                out.pairs = out.count_pairs(thickness);
            }
        }
        Ok(Slab {
            medium,
            thickness,
            top,
            bottom,
            ch,
        })
    }

    /// Semi-infinite medium below `top` (the dipole).
    pub fn semi_infinite(medium: Medium, top: Boundary) -> Result<Slab> {
        Slab::new(medium, f64::INFINITY, top, Boundary::MATCHED)
    }

    /// The same slab seen from below (top and bottom swapped): gives R^- and T^-.
    pub fn flipped(&self) -> Result<Slab> {
        Slab::new(self.medium, self.thickness, self.bottom, self.top)
    }

    pub fn is_semi_infinite(&self) -> bool {
        self.thickness.is_infinite()
    }

    /// Minimum dipole pairs per channel for the spatial profiles (0 for semi-infinite).
    pub fn pairs(&self) -> [usize; 3] {
        std::array::from_fn(|c| self.ch[c].pairs)
    }

    /// Reflectance profile R(r), 1/mm^2.
    pub fn reflectance(&self, r: f64) -> Rgb {
        std::array::from_fn(|c| self.ch[c].reflectance(self.thickness, r))
    }

    /// Transmittance profile T(r) at the bottom surface, 1/mm^2 (0 for semi-infinite).
    pub fn transmittance(&self, r: f64) -> Rgb {
        std::array::from_fn(|c| self.ch[c].transmittance(self.thickness, r))
    }

    /// 2D Fourier transform R(k) of the reflectance (k in rad/mm); R(0) = Rd.
    pub fn reflectance_k(&self, k: f64) -> Rgb {
        std::array::from_fn(|c| self.ch[c].reflectance_k(self.thickness, k))
    }

    /// 2D Fourier transform T(k) of the transmittance; T(0) = Td.
    pub fn transmittance_k(&self, k: f64) -> Rgb {
        std::array::from_fn(|c| self.ch[c].transmittance_k(self.thickness, k))
    }

    /// Exact totals (Rd, Td) = (R(k=0), T(k=0)).
    pub fn totals(&self) -> (Rgb, Rgb) {
        (self.reflectance_k(0.0), self.transmittance_k(0.0))
    }
}

/// sign(z) e^(-|z| s): the transform of one source term without the alpha'/2 factor.
#[inline]
fn s_term(z: f64, s: f64) -> f64 {
    z.signum() * (-z.abs() * s).exp()
}

impl SlabChannel {
    fn big_l(&self, d: f64) -> f64 {
        d + self.zb0 + self.zbd
    }
    fn zr(&self, d: f64, i: i64) -> f64 {
        2.0 * i as f64 * self.big_l(d) + self.l
    }
    fn zv(&self, d: f64, i: i64) -> f64 {
        2.0 * i as f64 * self.big_l(d) - self.l - 2.0 * self.zb0
    }

    /// The convergence rule of the module docs.
    fn count_pairs(&self, d: f64) -> usize {
        let s = self.sigma_tr.max(MIN_SL / self.big_l(d));
        let (mut tot, mut centre) = (self.pair_total(d, 0, s), self.pair_centre(d, 0));
        for n in 1..=MAX_PAIRS as i64 {
            let dt = self.pair_total(d, n, s) + self.pair_total(d, -n, s);
            let dc = self.pair_centre(d, n) + self.pair_centre(d, -n);
            tot += dt;
            centre += dc;
            if dt.abs() <= PAIR_TOLERANCE * tot.abs() && dc.abs() <= PAIR_TOLERANCE * centre.abs() {
                return n as usize;
            }
        }
        MAX_PAIRS
    }

    /// Contribution of the two sources of index i to Rd + Td.
    fn pair_total(&self, d: f64, i: i64, s: f64) -> f64 {
        let (zr, zv) = (self.zr(d, i), self.zv(d, i));
        0.5 * self.alpha * (s_term(zr, s) - s_term(zv, s) + s_term(d - zr, s) - s_term(d - zv, s))
    }

    /// Contribution of the two sources of index i to R(0) + T(0).
    fn pair_centre(&self, d: f64, i: i64) -> f64 {
        let (zr, zv) = (self.zr(d, i), self.zv(d, i));
        let f = |z: f64| source_term(self.alpha, self.sigma_tr, z, 0.0);
        f(zr) - f(zv) + f(d - zr) - f(d - zv)
    }

    fn reflectance(&self, d: f64, r: f64) -> f64 {
        let f = |z: f64| source_term(self.alpha, self.sigma_tr, z, r);
        if d.is_infinite() {
            return f(self.l) - f(-self.l - 2.0 * self.zb0);
        }
        self.image_sum(|i| f(self.zr(d, i)) - f(self.zv(d, i)))
    }

    fn transmittance(&self, d: f64, r: f64) -> f64 {
        if d.is_infinite() {
            return 0.0;
        }
        let f = |z: f64| source_term(self.alpha, self.sigma_tr, z, r);
        self.image_sum(|i| f(d - self.zr(d, i)) - f(d - self.zv(d, i)))
    }

    /// sum over i of `pair(i)`: i = 0, then +-n for n = 1.. until n >= `self.pairs` and the added
    /// pair is below PAIR_TOLERANCE of the running sum at this radius (module docs).
    fn image_sum(&self, pair: impl Fn(i64) -> f64) -> f64 {
        let mut sum = pair(0);
        let floor = 1e-300;
        for n in 1..=MAX_PAIRS as i64 {
            let add = pair(n) + pair(-n);
            sum += add;
            if n as usize >= self.pairs
                && (add.abs() <= PAIR_TOLERANCE * sum.abs() || add.abs() < floor)
            {
                break;
            }
        }
        sum
    }

    fn s(&self, d: f64, k: f64) -> f64 {
        let s = (self.sigma_tr * self.sigma_tr + k * k).sqrt();
        if d.is_finite() {
            s.max(MIN_SL / self.big_l(d))
        } else {
            s
        }
    }

    /// Closed-form sum over all i of alpha'/2 [S(z_r,i) - S(z_v,i)] (module docs).
    fn reflectance_k(&self, d: f64, k: f64) -> f64 {
        let s = self.s(d, k);
        let (l, zb0) = (self.l, self.zb0);
        let e = |x: f64| (-x * s).exp();
        let centre = e(l) + e(l + 2.0 * zb0);
        if d.is_infinite() {
            return 0.5 * self.alpha * centre;
        }
        let l2 = 2.0 * self.big_l(d);
        // i >= 1: +e(2iL + l) - e(2iL - l - 2zb0); i <= -1: -e(2jL - l) + e(2jL + l + 2zb0)
        let tail = (e(l2 + l) - e(l2 - l - 2.0 * zb0) - e(l2 - l) + e(l2 + l + 2.0 * zb0))
            / -(-l2 * s).exp_m1();
        0.5 * self.alpha * (centre + tail)
    }

    /// Closed-form sum over all i of alpha'/2 [S(d - z_r,i) - S(d - z_v,i)].
    fn transmittance_k(&self, d: f64, k: f64) -> f64 {
        if d.is_infinite() {
            return 0.0;
        }
        let s = self.s(d, k);
        let (l, zb0) = (self.l, self.zb0);
        let e = |x: f64| (-x * s).exp();
        let l2 = 2.0 * self.big_l(d);
        let centre = e(d - l) - e(d + l + 2.0 * zb0);
        // i >= 1: -e(2iL + l - d) + e(2iL - d - l - 2zb0); i <= -1: +e(2jL + d - l) - e(2jL + d + l + 2zb0)
        let tail = (-e(l2 + l - d) + e(l2 - d - l - 2.0 * zb0) + e(l2 + d - l)
            - e(l2 + d + l + 2.0 * zb0))
            / -(-l2 * s).exp_m1();
        0.5 * self.alpha * (centre + tail)
    }
}
