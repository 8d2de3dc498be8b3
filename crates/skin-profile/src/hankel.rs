//! Hankel transform of order 0 by direct quadrature.
//!
//! A radially symmetric f(r) has the 2D Fourier transform F(k) = 2 pi int_0^inf f(r) J0(k r) r dr,
//! and f(r) = 1/(2 pi) int_0^inf F(k) J0(k r) k dk. We evaluate the inverse with composite
//! 8-point Gauss-Legendre panels on [0, K]: the panel width is chosen so that J0(k r_max)
//! advances at most 4 radians per panel and F is resolved; K is where F has decayed
//! (see `layers::combine`).
//! J0 is `libm::j0` (a port of the FreeBSD/musl implementation), checked in the tests against
//! tabulated values.

/// Bessel function of the first kind, order 0.
#[inline]
pub fn j0(x: f64) -> f64 {
    libm::j0(x)
}

/// Nodes and weights of an n-point Gauss-Legendre rule on [-1, 1] (Newton iteration on P_n).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            // P_n(z) by recurrence, and its derivative
            let (mut p0, mut p1) = (1.0, z);
            for j in 2..=n {
                let p2 = ((2 * j - 1) as f64 * z * p1 - (j - 1) as f64 * p0) / j as f64;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 0 { 1.0 } else { p1 };
            let pm = if n == 1 { 1.0 } else { p0 };
            dp = n as f64 * (z * pn - pm) / (z * z - 1.0);
            let dz = pn / dp;
            z -= dz;
            if dz.abs() < 1e-15 {
                break;
            }
        }
        x[i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
    (x, w)
}

/// Quadrature nodes k_j and weights w_j on [0, k_max] so that int_0^K g(k) dk ~= sum w_j g(k_j).
#[derive(Debug, Clone)]
pub struct Quadrature {
    pub k: Vec<f64>,
    pub w: Vec<f64>,
}

impl Quadrature {
    /// Composite 8-point Gauss-Legendre with panels no wider than `h`.
    pub fn new(k_max: f64, h: f64) -> Quadrature {
        let panels = (k_max / h).ceil().max(1.0) as usize;
        let h = k_max / panels as f64;
        let (x, w) = gauss_legendre(8);
        let mut q = Quadrature {
            k: Vec::with_capacity(panels * 8),
            w: Vec::with_capacity(panels * 8),
        };
        for p in 0..panels {
            let a = p as f64 * h;
            for (xi, wi) in x.iter().zip(&w) {
                q.k.push(a + 0.5 * h * (xi + 1.0));
                q.w.push(0.5 * h * wi);
            }
        }
        q
    }

    pub fn len(&self) -> usize {
        self.k.len()
    }

    pub fn is_empty(&self) -> bool {
        self.k.is_empty()
    }
}

/// Inverse Hankel transform of several functions at once: `values[q][j]` = F_q(k_j) on the nodes
/// of `quad`; returns `out[q][i]` = 1/(2 pi) int F_q(k) J0(k r_i) k dk.
pub fn inverse(quad: &Quadrature, values: &[Vec<f64>], radii: &[f64]) -> Vec<Vec<f64>> {
    let mut out = vec![vec![0.0; radii.len()]; values.len()];
    // weights times k / (2 pi), shared by every radius
    let wk: Vec<f64> = quad
        .k
        .iter()
        .zip(&quad.w)
        .map(|(k, w)| k * w / (2.0 * std::f64::consts::PI))
        .collect();
    let mut acc = vec![0.0; values.len()];
    for (i, &r) in radii.iter().enumerate() {
        acc.iter_mut().for_each(|a| *a = 0.0);
        for (j, (&k, &wk)) in quad.k.iter().zip(&wk).enumerate() {
            let b = wk * j0(k * r);
            for (a, v) in acc.iter_mut().zip(values) {
                *a += b * v[j];
            }
        }
        for (o, a) in out.iter_mut().zip(&acc) {
            o[i] = *a;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn j0_known_values() {
        // Abramowitz & Stegun table 9.1 and the first zero j_{0,1}
        assert!((j0(0.0) - 1.0).abs() < 1e-15);
        assert!((j0(1.0) - 0.765_197_686_557_966_6).abs() < 1e-14);
        assert!((j0(10.0) + 0.245_935_764_451_348_3).abs() < 1e-14);
        assert!(j0(2.404_825_557_695_773).abs() < 1e-14);
        assert!((j0(100.0) - 0.019_985_850_304_223_12).abs() < 1e-14);
    }

    #[test]
    fn gauss_legendre_integrates_polynomials() {
        let (x, w) = gauss_legendre(8);
        // exact for degree <= 15: int_-1^1 x^14 = 2/15
        let s: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(14)).sum();
        assert!((s - 2.0 / 15.0).abs() < 1e-14);
        assert!((w.iter().sum::<f64>() - 2.0).abs() < 1e-14);
    }

    #[test]
    fn inverse_of_gaussian_transform() {
        // G(v, r) = e^(-r^2/2v)/(2 pi v) has F(k) = e^(-v k^2 / 2).
        let v = 0.3;
        let q = Quadrature::new(30.0, 0.05);
        let f = vec![q.k.iter().map(|k| (-v * k * k / 2.0).exp()).collect()];
        let radii = [0.0, 0.1, 0.5, 1.0, 2.0];
        let out = inverse(&q, &f, &radii);
        for (i, r) in radii.iter().enumerate() {
            let exact = (-r * r / (2.0 * v)).exp() / (2.0 * std::f64::consts::PI * v);
            assert!((out[0][i] - exact).abs() < 1e-10, "r={r}");
        }
    }
}
