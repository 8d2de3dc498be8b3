//! Sum-of-Gaussians fits (d'Eon, Luebke & Enderton 2007; REFERENCE.md section 2).
//!
//! G(v, r) = e^(-r^2 / 2v) / (2 pi v). For k variances shared by R, G and B, each channel's
//! non-negative weights minimise int_0^inf r (R(r) - sum_i w_i G(v_i, r))^2 dr, discretised with the
//! quadrature of [`crate::r_weights`] on the profile's radius grid. For fixed variances this is a
//! non-negative least-squares problem, solved by Lawson & Hanson's active-set algorithm (1974,
//! ch. 23) with Householder QR for the inner least squares. The variances are found by
//! Nelder-Mead over ln v (deterministic: fixed geometric starting points, fixed iteration
//! budget), minimising the sum over channels of the squared relative errors.
//!
//! **Energy.** A profile's fit is constrained to conserve energy: each channel's weights sum to the
//! profile's exact total (`Profile::rd`), sum_i w_i = Rd, since the renderer's flat-surface
//! radiance is (sum w) E / pi. The constraint is Lawson & Hanson's weighting method (1974, ch. 22):
//! one extra least-squares row lambda (sum_i w_i - Rd) with lambda = 10^3 ||R|| / Rd, inside the
//! variance search as well as for the final weights, which are then rescaled by the remaining
//! ~1e-6 so that the sum is exact. (Scaling an unconstrained fit to Rd afterwards, as the
//! renderer once did, moves the tail's missing energy into every Gaussian: skin3 red went from
//! 0.24 % to 1.88 % error with 6 Gaussians. The constrained fit measures 0.3x % there; see the
//! crate README.)
//!
//! Relative error per channel: sqrt(int r (R - fit)^2 dr / int r R^2 dr), always of the weights
//! returned (after the rescaling).

use crate::{r_weights, Error, Profile, Result, Rgb};

/// One Gaussian of the sum: variance in mm^2 and per-channel weight.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Gaussian {
    pub variance_mm2: f64,
    pub weights: Rgb,
}

/// A fit: Gaussians sorted by variance, and the relative error per channel.
#[derive(Debug, Clone, PartialEq)]
pub struct GaussianFit {
    pub gaussians: Vec<Gaussian>,
    pub rel_error: Rgb,
}

/// Normalised 2D Gaussian G(v, r) = e^(-r^2/2v) / (2 pi v).
#[inline]
pub fn gaussian(v: f64, r: f64) -> f64 {
    (-r * r / (2.0 * v)).exp() / (2.0 * std::f64::consts::PI * v)
}

/// Evaluates sum_i w_i G(v_i, r) per channel.
pub fn eval_sum(gaussians: &[Gaussian], r: f64) -> Rgb {
    let mut out = [0.0; 3];
    for g in gaussians {
        let b = gaussian(g.variance_mm2, r);
        for c in 0..3 {
            out[c] += g.weights[c] * b;
        }
    }
    out
}

/// What a fit minimises and conserves.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FitSpec {
    /// Each channel's weights sum to this (None: unconstrained).
    pub totals: Option<Rgb>,
    /// The error integral starts here (mm); 0 = the whole grid. Transport solutions (Monte Carlo,
    /// photon beam diffusion) have a single-scattering core growing like 1/r, on which the
    /// r-weighted error would otherwise spend every Gaussian (each decade of r weighs the same);
    /// no texture resolves it, and with `totals` its energy still goes into the sum.
    pub r_min_mm: f64,
}

/// The radius from which transport profiles are fitted ([`FitSpec::r_min_mm`]): 0.05 mm, below
/// the smallest blur of d'Eon's table (sigma 0.08 mm) and of a 4096^2 face texture (~0.1 mm/texel).
pub const TRANSPORT_FIT_R_MIN_MM: f64 = 0.05;

/// Fits k Gaussians (1..=16) to the reflectance profile R(r) of `profile`, with each channel's
/// weights summing to `profile.rd` (module docs).
pub fn fit_gaussians(profile: &Profile, k: usize) -> Result<GaussianFit> {
    fit_curves_with(
        &profile.r_mm,
        &profile.r,
        k,
        FitSpec {
            totals: Some(profile.rd),
            r_min_mm: 0.0,
        },
    )
}

/// [`fit_gaussians`] with the error integral from `r_min_mm` ([`FitSpec::r_min_mm`]).
pub fn fit_gaussians_from(profile: &Profile, k: usize, r_min_mm: f64) -> Result<GaussianFit> {
    fit_curves_with(
        &profile.r_mm,
        &profile.r,
        k,
        FitSpec {
            totals: Some(profile.rd),
            r_min_mm,
        },
    )
}

/// Best non-negative weights for the given variances (mm^2, each finite and > 0), summing to
/// `profile.rd` per channel.
pub fn fit_weights_with_variances(profile: &Profile, variances: &[f64]) -> Result<GaussianFit> {
    let spec = FitSpec {
        totals: Some(profile.rd),
        r_min_mm: 0.0,
    };
    fit_curve_weights(&profile.r_mm, &profile.r, variances, spec)
}

/// Best non-negative weights of Gaussians with the given variances for three sampled curves, with
/// each channel's weights summing to `totals` where given (module docs).
pub fn fit_curve_weights(
    r_mm: &[f64],
    curves: &[Vec<f64>; 3],
    variances: &[f64],
    spec: FitSpec,
) -> Result<GaussianFit> {
    if variances.is_empty() || variances.len() > 16 {
        return Err(Error::BadGaussianCount(variances.len()));
    }
    if let Some(v) = variances.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
        return Err(Error::BadVariances(format!(
            "variance {v} mm^2 must be finite and > 0"
        )));
    }
    let problem = Problem::new(r_mm, curves, spec)?;
    Ok(problem.solve(variances))
}

/// Fits k Gaussians to three sampled curves on the radius grid `r_mm` (no energy constraint; see
/// [`fit_curves_with`]).
pub fn fit_curves(r_mm: &[f64], curves: &[Vec<f64>; 3], k: usize) -> Result<GaussianFit> {
    fit_curves_with(r_mm, curves, k, FitSpec::default())
}

/// Fits k Gaussians to three sampled curves as `spec` says.
pub fn fit_curves_with(
    r_mm: &[f64],
    curves: &[Vec<f64>; 3],
    k: usize,
    spec: FitSpec,
) -> Result<GaussianFit> {
    if !(1..=16).contains(&k) {
        return Err(Error::BadGaussianCount(k));
    }
    let problem = Problem::new(r_mm, curves, spec)?;
    let (lo, hi) = problem.variance_range();
    let mut best: Option<(f64, Vec<f64>)> = None;
    // A few geometric starting spacings, each refined by Nelder-Mead.
    for (a, b) in [(1.0, 1.0), (0.25, 1.0), (1.0, 4.0)] {
        let (vlo, vhi) = (lo * a, hi * b);
        let y0: Vec<f64> = (0..k)
            .map(|i| {
                let t = if k == 1 {
                    0.5
                } else {
                    i as f64 / (k - 1) as f64
                };
                (vlo.ln() * (1.0 - t) + vhi.ln() * t).clamp(LN_V_MIN, LN_V_MAX)
            })
            .collect();
        let f = |y: &[f64]| problem.objective(y);
        let y = nelder_mead(&f, &y0, 0.7, 250 * k);
        let y = nelder_mead(&f, &y, 0.1, 100 * k);
        let val = f(&y);
        if best.as_ref().is_none_or(|(bv, _)| val < *bv) {
            best = Some((val, y));
        }
    }
    let (_, y) = best.expect("at least one start");
    let v: Vec<f64> = y.iter().map(|y| y.exp()).collect();
    Ok(problem.solve(&v))
}

/// Relative error per channel of the given Gaussians against sampled curves (module docs), over
/// r >= `r_min_mm`.
pub fn rel_error(
    r_mm: &[f64],
    curves: &[Vec<f64>; 3],
    gaussians: &[Gaussian],
    r_min_mm: f64,
) -> Rgb {
    let q = fit_weights(r_mm, r_min_mm);
    std::array::from_fn(|c| {
        let (mut num, mut den) = (0.0, 0.0);
        for (j, &r) in r_mm.iter().enumerate() {
            let f = eval_sum(gaussians, r)[c];
            num += q[j] * (curves[c][j] - f).powi(2);
            den += q[j] * curves[c][j].powi(2);
        }
        if den > 0.0 {
            (num / den).sqrt()
        } else {
            0.0
        }
    })
}

/// Quadrature weights of the error integral: [`r_weights`], zero below `r_min_mm`.
fn fit_weights(r_mm: &[f64], r_min_mm: f64) -> Vec<f64> {
    let mut q = r_weights(r_mm);
    for (q, r) in q.iter_mut().zip(r_mm) {
        if *r < r_min_mm {
            *q = 0.0;
        }
    }
    q
}

/// Weight of the energy row relative to the profile's norm (module docs).
const LAMBDA_REL: f64 = 1e3;

/// Bounds of ln v during the search (v from ~4.5e-9 to ~2.4e4 mm^2).
const LN_V_MIN: f64 = -19.0;
const LN_V_MAX: f64 = 10.0;

struct Problem<'a> {
    r_mm: &'a [f64],
    sqrt_q: Vec<f64>,
    /// sqrt(q_j) R_c(r_j)
    b: [Vec<f64>; 3],
    /// sum_j q_j R_c(r_j)^2
    norm2: Rgb,
    /// per channel: the total the weights must sum to, and the weight lambda of its row
    totals: Option<Rgb>,
    lambda: Rgb,
}

impl<'a> Problem<'a> {
    fn new(r_mm: &'a [f64], curves: &[Vec<f64>; 3], spec: FitSpec) -> Result<Problem<'a>> {
        let totals = spec.totals;
        if !(spec.r_min_mm.is_finite() && spec.r_min_mm >= 0.0) {
            return Err(Error::BadVariances(format!(
                "r_min = {} mm must be finite and >= 0",
                spec.r_min_mm
            )));
        }
        if let Some(t) = totals {
            if let Some(bad) = t.iter().find(|t| !(t.is_finite() && **t >= 0.0)) {
                return Err(Error::BadVariances(format!(
                    "total {bad} must be finite and >= 0"
                )));
            }
        }
        if curves.iter().any(|c| c.len() != r_mm.len()) || r_mm.len() < 2 {
            return Err(Error::BadVariances(
                "profile arrays must match the radius grid".into(),
            ));
        }
        let sqrt_q: Vec<f64> = fit_weights(r_mm, spec.r_min_mm)
            .iter()
            .map(|q| q.sqrt())
            .collect();
        let b: [Vec<f64>; 3] =
            std::array::from_fn(|c| curves[c].iter().zip(&sqrt_q).map(|(x, s)| x * s).collect());
        let norm2: Rgb = std::array::from_fn(|c| b[c].iter().map(|x| x * x).sum::<f64>());
        let lambda = std::array::from_fn(|c| match totals {
            Some(t) if t[c] > 0.0 => LAMBDA_REL * norm2[c].sqrt() / t[c],
            _ => 0.0,
        });
        Ok(Problem {
            r_mm,
            sqrt_q,
            b,
            norm2,
            totals,
            lambda,
        })
    }

    /// Starting variance range from the radii enclosing 2 % and 98 % of the (r-weighted) mass.
    fn variance_range(&self) -> (f64, f64) {
        let q: Vec<f64> = self.sqrt_q.iter().map(|s| s * s).collect();
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for c in 0..3 {
            let w: Vec<f64> = self.b[c]
                .iter()
                .zip(&self.sqrt_q)
                .zip(&q)
                .map(|((b, s), q)| if *s > 0.0 { b / s * q } else { 0.0 })
                .collect();
            let total: f64 = w.iter().map(|x| x.abs()).sum();
            if total <= 0.0 {
                continue;
            }
            let mut acc = 0.0;
            let mut r02 = None;
            for (x, r) in w.iter().zip(self.r_mm) {
                acc += x.abs();
                if r02.is_none() && acc >= 0.02 * total {
                    r02 = Some(*r);
                }
                if acc >= 0.98 * total {
                    hi = hi.max(r * r / 2.0);
                    break;
                }
            }
            if let Some(r) = r02 {
                lo = lo.min((r * r).max(1e-8));
            }
        }
        if !lo.is_finite() || hi <= lo {
            (1e-3, 1.0)
        } else {
            (lo, hi)
        }
    }

    /// Sum over channels of squared relative error for variances e^y.
    fn objective(&self, y: &[f64]) -> f64 {
        if y.iter().any(|y| !(LN_V_MIN..=LN_V_MAX).contains(y)) {
            return f64::INFINITY;
        }
        let v: Vec<f64> = y.iter().map(|y| y.exp()).collect();
        let (cols, scale) = self.design(&v);
        let n = v.len();
        // Normal equations: G = A^T A, c = A^T b; ||b - Ax||^2 = b.b - 2 x.c + x.G x. The energy row
        // lambda (s.x - Rd), s_i = 1/scale_i, adds lambda^2 s s^T to G and lambda^2 Rd s to c.
        let mut g0 = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..=i {
                let d = dot(&cols[i], &cols[j]);
                g0[i * n + j] = d;
                g0[j * n + i] = d;
            }
        }
        let mut total = 0.0;
        for c in 0..3 {
            if self.norm2[c] <= 0.0 {
                continue;
            }
            let mut g = g0.clone();
            let mut rhs: Vec<f64> = cols.iter().map(|col| dot(col, &self.b[c])).collect();
            let mut norm2 = self.norm2[c];
            if let (Some(t), l) = (self.totals, self.lambda[c]) {
                let l2 = l * l;
                for i in 0..n {
                    for j in 0..n {
                        g[i * n + j] += l2 / (scale[i] * scale[j]);
                    }
                    rhs[i] += l2 * t[c] / scale[i];
                }
                norm2 += l2 * t[c] * t[c];
            }
            let x = nnls_gram(&g, &rhs);
            let gx: Vec<f64> = (0..n).map(|i| dot(&g[i * n..(i + 1) * n], &x)).collect();
            let resid = (norm2 - 2.0 * dot(&x, &rhs) + dot(&x, &gx)).max(0.0);
            total += resid / self.norm2[c];
        }
        total
    }

    /// Columns sqrt(q) G(v_i, r), scaled to unit norm for conditioning, and their scales.
    fn design(&self, v: &[f64]) -> (Vec<Vec<f64>>, Vec<f64>) {
        let mut cols: Vec<Vec<f64>> = v
            .iter()
            .map(|&v| {
                self.r_mm
                    .iter()
                    .zip(&self.sqrt_q)
                    .map(|(&r, s)| s * gaussian(v, r))
                    .collect()
            })
            .collect();
        let scale: Vec<f64> = cols
            .iter_mut()
            .map(|c| {
                let n = dot(c, c).sqrt();
                let n = if n > 0.0 { n } else { 1.0 };
                c.iter_mut().for_each(|x| *x /= n);
                n
            })
            .collect();
        (cols, scale)
    }

    /// NNLS weights per channel for fixed variances (QR-based Lawson-Hanson, with the energy row
    /// where there are totals, then rescaled to the exact total); the error is of these weights.
    fn solve(&self, v: &[f64]) -> GaussianFit {
        let m = self.r_mm.len();
        let (cols, scale) = self.design(v);
        let mut weights = vec![[0.0; 3]; v.len()];
        for c in 0..3 {
            let x = match self.totals {
                Some(t) if t[c] > 0.0 => {
                    let l = self.lambda[c];
                    let ext: Vec<Vec<f64>> = cols
                        .iter()
                        .zip(&scale)
                        .map(|(col, s)| {
                            let mut e = col.clone();
                            e.push(l / s);
                            e
                        })
                        .collect();
                    let mut b = self.b[c].clone();
                    b.push(l * t[c]);
                    nnls(&ext, &b, m + 1)
                }
                Some(_) => vec![0.0; v.len()],
                None => nnls(&cols, &self.b[c], m),
            };
            for i in 0..v.len() {
                weights[i][c] = x[i] / scale[i];
            }
            if let Some(t) = self.totals {
                let sum: f64 = weights.iter().map(|w| w[c]).sum();
                if sum > 0.0 {
                    weights.iter_mut().for_each(|w| w[c] *= t[c] / sum);
                }
            }
        }
        let mut gaussians: Vec<Gaussian> = v
            .iter()
            .zip(&weights)
            .map(|(&variance_mm2, &weights)| Gaussian {
                variance_mm2,
                weights,
            })
            .collect();
        gaussians.sort_by(|a, b| a.variance_mm2.total_cmp(&b.variance_mm2));
        // relative error of the returned weights, from the residual vector
        let rel_error = std::array::from_fn(|c| {
            if self.norm2[c] <= 0.0 {
                return 0.0;
            }
            let resid: f64 = (0..m)
                .map(|j| {
                    let fit: f64 = gaussians
                        .iter()
                        .map(|g| {
                            self.sqrt_q[j] * g.weights[c] * gaussian(g.variance_mm2, self.r_mm[j])
                        })
                        .sum();
                    (self.b[c][j] - fit).powi(2)
                })
                .sum();
            (resid / self.norm2[c]).sqrt()
        });
        GaussianFit {
            gaussians,
            rel_error,
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(a, b)| a * b).sum()
}

/// Lawson-Hanson NNLS on the normal equations (the "fast NNLS" form of Bro & de Jong 1997):
/// min x.G x - 2 x.c subject to x >= 0, G (n x n, row-major) positive semi-definite. Used inside
/// the variance search; the final weights use the QR form [`nnls`].
pub fn nnls_gram(g: &[f64], c: &[f64]) -> Vec<f64> {
    let n = c.len();
    let tol = 1e-12 * c.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
    lawson_hanson(
        n,
        tol,
        |x| {
            (0..n)
                .map(|i| c[i] - dot(&g[i * n..(i + 1) * n], x))
                .collect()
        },
        |idx| cholesky_solve(g, n, idx, c),
    )
}

/// The Lawson-Hanson active-set iteration (Lawson & Hanson 1974, ch. 23) shared by both NNLS forms:
/// `gradient(x)` is the negative gradient of the objective (A^T (b - A x)), `solve(idx)` the
/// unconstrained minimiser over the passive variables `idx`. Variables whose gradient exceeds `tol`
/// enter the passive set one at a time; infeasible steps are cut back to the boundary.
fn lawson_hanson(
    n: usize,
    tol: f64,
    gradient: impl Fn(&[f64]) -> Vec<f64>,
    solve: impl Fn(&[usize]) -> Vec<f64>,
) -> Vec<f64> {
    let mut x = vec![0.0; n];
    let mut passive = vec![false; n];
    for _outer in 0..3 * n + 3 {
        let w = gradient(&x);
        let cand = (0..n)
            .filter(|&i| !passive[i] && w[i] > tol)
            .max_by(|&a, &b| w[a].total_cmp(&w[b]));
        let Some(t) = cand else { break };
        passive[t] = true;
        for _inner in 0..3 * n + 3 {
            let idx: Vec<usize> = (0..n).filter(|&i| passive[i]).collect();
            let zs = solve(&idx);
            let mut z = vec![0.0; n];
            for (k, &i) in idx.iter().enumerate() {
                z[i] = zs[k];
            }
            if idx.iter().all(|&i| z[i] > 0.0) {
                x = z;
                break;
            }
            let alpha = idx
                .iter()
                .filter(|&&i| z[i] <= 0.0)
                .map(|&i| x[i] / (x[i] - z[i]))
                .fold(1.0f64, f64::min);
            for i in 0..n {
                x[i] += alpha * (z[i] - x[i]);
                if passive[i] && x[i] <= 1e-15 * (1.0 + x[i].abs()) {
                    passive[i] = false;
                    x[i] = 0.0;
                }
            }
        }
    }
    x
}

/// Solves G[idx, idx] z = c[idx] by Cholesky with a 1e-12 ridge (unit-diagonal G).
fn cholesky_solve(g: &[f64], n: usize, idx: &[usize], c: &[f64]) -> Vec<f64> {
    let p = idx.len();
    let mut l = vec![0.0; p * p];
    for i in 0..p {
        for j in 0..=i {
            let mut s = g[idx[i] * n + idx[j]];
            if i == j {
                s += 1e-12;
            }
            for k in 0..j {
                s -= l[i * p + k] * l[j * p + k];
            }
            l[i * p + j] = if i == j {
                s.max(1e-300).sqrt()
            } else {
                s / l[j * p + j]
            };
        }
    }
    let mut y = vec![0.0; p];
    for i in 0..p {
        let mut s = c[idx[i]];
        for k in 0..i {
            s -= l[i * p + k] * y[k];
        }
        y[i] = s / l[i * p + i];
    }
    for i in (0..p).rev() {
        let mut s = y[i];
        for k in i + 1..p {
            s -= l[k * p + i] * y[k];
        }
        y[i] = s / l[i * p + i];
    }
    y
}

/// Lawson-Hanson NNLS: min ||A x - b|| subject to x >= 0, A given by columns (each of length m).
pub fn nnls(cols: &[Vec<f64>], b: &[f64], m: usize) -> Vec<f64> {
    let tol = 1e-12 * dot(b, b).sqrt().max(1e-300);
    let gradient = |x: &[f64]| -> Vec<f64> {
        let mut r = b.to_vec();
        for (i, c) in cols.iter().enumerate() {
            if x[i] != 0.0 {
                for j in 0..m {
                    r[j] -= c[j] * x[i];
                }
            }
        }
        cols.iter().map(|c| dot(c, &r)).collect()
    };
    let solve = |idx: &[usize]| {
        let sub: Vec<&[f64]> = idx.iter().map(|&i| cols[i].as_slice()).collect();
        least_squares(&sub, b, m)
    };
    lawson_hanson(cols.len(), tol, gradient, solve)
}

/// Unconstrained least squares by Householder QR (columns of length m).
fn least_squares(cols: &[&[f64]], b: &[f64], m: usize) -> Vec<f64> {
    let p = cols.len();
    let mut a: Vec<Vec<f64>> = cols.iter().map(|c| c.to_vec()).collect();
    let mut y = b.to_vec();
    let mut diag = vec![0.0; p];
    for k in 0..p {
        let norm = a[k][k..m].iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm == 0.0 {
            continue;
        }
        let alpha = if a[k][k] > 0.0 { -norm } else { norm };
        // v = a_k[k..] - alpha e_1, reflector H = I - 2 v v^T / v^T v
        a[k][k] -= alpha;
        let vnorm2: f64 = a[k][k..m].iter().map(|x| x * x).sum();
        diag[k] = alpha;
        if vnorm2 == 0.0 {
            continue;
        }
        let (head, tail) = a.split_at_mut(k + 1);
        let v = &head[k][k..m];
        for col in tail.iter_mut() {
            let f = 2.0 * v.iter().zip(&col[k..m]).map(|(a, b)| a * b).sum::<f64>() / vnorm2;
            for (c, vi) in col[k..m].iter_mut().zip(v) {
                *c -= f * vi;
            }
        }
        let f = 2.0 * v.iter().zip(&y[k..m]).map(|(a, b)| a * b).sum::<f64>() / vnorm2;
        for (c, vi) in y[k..m].iter_mut().zip(v) {
            *c -= f * vi;
        }
    }
    // back substitution with R: diag on the diagonal, a[j][i] above it
    let mut x = vec![0.0; p];
    for i in (0..p).rev() {
        let mut s = y[i];
        for j in i + 1..p {
            s -= a[j][i] * x[j];
        }
        x[i] = if diag[i].abs() > 1e-14 {
            s / diag[i]
        } else {
            0.0
        };
    }
    x
}

/// Nelder-Mead simplex minimisation (standard coefficients 1, 2, 1/2, 1/2) from `x0` with initial
/// step `step` along each axis, at most `max_evals` evaluations. Deterministic.
pub fn nelder_mead(
    f: &impl Fn(&[f64]) -> f64,
    x0: &[f64],
    step: f64,
    max_evals: usize,
) -> Vec<f64> {
    let n = x0.len();
    let mut pts: Vec<Vec<f64>> = vec![x0.to_vec()];
    for i in 0..n {
        let mut p = x0.to_vec();
        p[i] += step;
        pts.push(p);
    }
    let mut vals: Vec<f64> = pts.iter().map(|p| f(p)).collect();
    let mut evals = n + 1;
    while evals < max_evals {
        let mut order: Vec<usize> = (0..=n).collect();
        order.sort_by(|&a, &b| vals[a].total_cmp(&vals[b]));
        pts = order.iter().map(|&i| pts[i].clone()).collect();
        vals = order.iter().map(|&i| vals[i]).collect();
        if (vals[n] - vals[0]).abs() <= 1e-12 * vals[0].abs() + 1e-300 {
            break;
        }
        let centroid: Vec<f64> = (0..n)
            .map(|j| pts[..n].iter().map(|p| p[j]).sum::<f64>() / n as f64)
            .collect();
        let along = |t: f64| -> Vec<f64> {
            (0..n)
                .map(|j| centroid[j] + t * (pts[n][j] - centroid[j]))
                .collect()
        };
        let xr = along(-1.0);
        let fr = f(&xr);
        evals += 1;
        if fr < vals[0] {
            let xe = along(-2.0);
            let fe = f(&xe);
            evals += 1;
            if fe < fr {
                (pts[n], vals[n]) = (xe, fe);
            } else {
                (pts[n], vals[n]) = (xr, fr);
            }
        } else if fr < vals[n - 1] {
            (pts[n], vals[n]) = (xr, fr);
        } else {
            let xc = if fr < vals[n] {
                along(-0.5)
            } else {
                along(0.5)
            };
            let fc = f(&xc);
            evals += 1;
            if fc < vals[n].min(fr) {
                (pts[n], vals[n]) = (xc, fc);
            } else {
                // shrink towards the best point
                for i in 1..=n {
                    pts[i] = (0..n)
                        .map(|j| pts[0][j] + 0.5 * (pts[i][j] - pts[0][j]))
                        .collect();
                    vals[i] = f(&pts[i]);
                }
                evals += n;
            }
        }
    }
    let best = (0..=n)
        .min_by(|&a, &b| vals[a].total_cmp(&vals[b]))
        .unwrap_or(0);
    pts[best].clone()
}
