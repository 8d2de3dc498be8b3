//! The seed's "Hack 1": combine layers as sums of Gaussians instead of in the frequency domain.
//!
//! Each slab's R+, T+, R-, T- is fitted with k Gaussians ([`crate::fit::fit_curves_with`], weights summing to the slab's exact totals). Since
//! G(v1) * G(v2) = G(v1 + v2), convolutions of sums are sums over all pairs, and the Kubelka-Munk
//! combination of [`crate::layers`] becomes, with X = R1- * R2+ and S = sum_n X^n,
//!
//! ```text
//! R12+ = R1+ + T1+ * R2+ * T1- * S      T12+ = T1+ * T2+ * S
//! R12- = R2- + T2- * R1- * T2+ * S      T12- = T2- * T1- * S
//! ```
//!
//! The series S is truncated when the next term's total weight (its plane integral) falls below
//! `tol` times the running total in every channel. After every product, Gaussians whose variances
//! are within a factor [`MERGE_RATIO`] are merged preserving weight and second moment (weighted
//! mean variance), and Gaussians whose weight is below 1e-12 of the sum's are dropped, so the
//! count stays bounded.

use crate::fit::{fit_curves_with, FitSpec, Gaussian};
use crate::layers::{build_slabs, Layer, Profile};
use crate::{Result, Rgb};

/// Variances within this ratio are merged.
pub const MERGE_RATIO: f64 = 1.08;

/// Result of [`combine_gaussian`].
#[derive(Debug, Clone)]
pub struct GaussianCombination {
    /// Combined reflectance R+ of the stack.
    pub r: Vec<Gaussian>,
    /// Combined transmittance T+ (empty when the last layer is semi-infinite).
    pub t: Vec<Gaussian>,
    /// Totals: sums of the weights.
    pub rd: Rgb,
    pub td: Rgb,
    /// Largest number of Kubelka-Munk series terms used at any interface.
    pub series_terms: usize,
}

/// The delta function (variance 0, weight 1): the identity of convolution.
fn delta() -> Vec<Gaussian> {
    vec![Gaussian {
        variance_mm2: 0.0,
        weights: [1.0; 3],
    }]
}

/// Total weight per channel (plane integral of the sum).
pub fn total(a: &[Gaussian]) -> Rgb {
    let mut s = [0.0; 3];
    for g in a {
        for c in 0..3 {
            s[c] += g.weights[c];
        }
    }
    s
}

/// Convolution of two Gaussian sums.
pub fn convolve(a: &[Gaussian], b: &[Gaussian]) -> Vec<Gaussian> {
    let mut out = Vec::with_capacity(a.len() * b.len());
    for x in a {
        for y in b {
            out.push(Gaussian {
                variance_mm2: x.variance_mm2 + y.variance_mm2,
                weights: std::array::from_fn(|c| x.weights[c] * y.weights[c]),
            });
        }
    }
    merge(out)
}

/// Merges near-equal variances and drops negligible terms (module docs).
pub fn merge(mut a: Vec<Gaussian>) -> Vec<Gaussian> {
    a.sort_by(|x, y| x.variance_mm2.total_cmp(&y.variance_mm2));
    let tot = total(&a);
    let keep = |g: &Gaussian| (0..3).any(|c| g.weights[c].abs() > 1e-12 * tot[c].abs());
    let mut out: Vec<Gaussian> = Vec::new();
    let mut group_start = f64::NAN;
    for g in a.into_iter().filter(keep) {
        match out.last_mut() {
            Some(last) if g.variance_mm2 <= group_start * MERGE_RATIO => {
                let wl: f64 = last.weights.iter().map(|w| w.abs()).sum();
                let wg: f64 = g.weights.iter().map(|w| w.abs()).sum();
                if wl + wg > 0.0 {
                    last.variance_mm2 = (wl * last.variance_mm2 + wg * g.variance_mm2) / (wl + wg);
                }
                for c in 0..3 {
                    last.weights[c] += g.weights[c];
                }
            }
            _ => {
                group_start = g.variance_mm2;
                out.push(g);
            }
        }
    }
    out
}

fn add(a: &[Gaussian], b: &[Gaussian]) -> Vec<Gaussian> {
    merge(a.iter().chain(b).copied().collect())
}

/// Fitted (R+, T+, R-, T-) of one slab.
struct Fitted {
    rp: Vec<Gaussian>,
    tp: Vec<Gaussian>,
    rm: Vec<Gaussian>,
    tm: Vec<Gaussian>,
}

fn totals(t: crate::Rgb) -> FitSpec {
    FitSpec {
        totals: Some(t),
        r_min_mm: 0.0,
    }
}

fn fit_profile(p: &Profile, k: usize, with_t: bool) -> Result<(Vec<Gaussian>, Vec<Gaussian>)> {
    // each fit keeps its slab's exact total, so the series conserves the slabs' energy
    let r = fit_curves_with(&p.r_mm, &p.r, k, totals(p.rd))?.gaussians;
    let t = if with_t {
        fit_curves_with(&p.r_mm, &p.t, k, totals(p.td))?.gaussians
    } else {
        Vec::new()
    };
    Ok((r, t))
}

/// Combines `layers` with `k` Gaussians per fitted profile and series tolerance `tol`.
pub fn combine_gaussian(layers: &[Layer], k: usize, tol: f64) -> Result<GaussianCombination> {
    let slabs = build_slabs(layers)?;
    let mut fitted = Vec::with_capacity(slabs.len());
    for s in &slabs {
        let finite = !s.is_semi_infinite();
        let (rp, tp) = fit_profile(&Profile::from_slab(s), k, finite)?;
        let (rm, tm) = if finite {
            fit_profile(&Profile::from_slab(&s.flipped()?), k, true)?
        } else {
            (Vec::new(), Vec::new())
        };
        fitted.push(Fitted { rp, tp, rm, tm });
    }
    let mut it = fitted.into_iter();
    let mut acc = it.next().expect("build_slabs returns at least one slab");
    let mut series_terms = 0;
    for l2 in it {
        let x = convolve(&acc.rm, &l2.rp);
        // S = sum_n X^n, truncated (module docs)
        let mut s = delta();
        let mut term = delta();
        let mut n = 1;
        loop {
            term = convolve(&term, &x);
            let (tt, ts) = (total(&term), total(&s));
            s = add(&s, &term);
            n += 1;
            if (0..3).all(|c| tt[c].abs() <= tol * ts[c].abs()) || n > 10_000 {
                break;
            }
        }
        series_terms = series_terms.max(n);
        let rp = add(
            &acc.rp,
            &convolve(&convolve(&convolve(&acc.tp, &l2.rp), &acc.tm), &s),
        );
        let tp = convolve(&convolve(&acc.tp, &l2.tp), &s);
        let rm = add(
            &l2.rm,
            &convolve(&convolve(&convolve(&l2.tm, &acc.rm), &l2.tp), &s),
        );
        let tm = convolve(&convolve(&l2.tm, &acc.tm), &s);
        acc = Fitted { rp, tp, rm, tm };
    }
    Ok(GaussianCombination {
        rd: total(&acc.rp),
        td: total(&acc.tp),
        r: acc.rp,
        t: acc.tp,
        series_terms,
    })
}
