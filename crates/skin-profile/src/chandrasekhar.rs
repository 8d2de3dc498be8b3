//! Chandrasekhar's H-function for isotropic scattering, and the exact total reflectance of an
//! index-matched, isotropically scattering half-space (Chandrasekhar, *Radiative Transfer*, 1950,
//! ch. V; van de Hulst, *Multiple Light Scattering*, 1980, vol. 1).
//!
//! H(mu) for single-scattering albedo w solves
//!
//! ```text
//! 1 / H(mu) = sqrt(1 - w) + (w / 2) int_0^1 mu' H(mu') / (mu + mu') dmu'        (Chandrasekhar eq. V.17)
//! ```
//!
//! which [`HFunction::new`] iterates to a fixed point on a composite Gauss-Legendre rule graded towards
//! mu = 0 (where the kernel varies on the scale mu). An independent, closed-form representation
//! ([`h_closed_form`], Chandrasekhar eq. V.56 / Fock):
//!
//! ```text
//! ln H(mu) = -(mu / pi) int_0^(pi/2) ln(1 - w theta cot theta) / (cos^2 theta + mu^2 sin^2 theta) dtheta
//! ```
//!
//! checks it. With H, the half-space's plane albedo (total reflectance for a collimated beam at
//! cos theta_0 = mu_0) is r(mu_0) = 1 - H(mu_0) sqrt(1 - w), and its spherical (diffuse-incidence)
//! albedo is 1 - 2 sqrt(1 - w) int_0^1 H(mu) mu dmu.

use crate::hankel::gauss_legendre;

/// H(mu) for one albedo, as converged nodal values of the integral equation.
#[derive(Debug, Clone)]
pub struct HFunction {
    pub albedo: f64,
    nodes: Vec<f64>,
    weights: Vec<f64>,
    h: Vec<f64>,
    /// Fixed-point iterations used.
    pub iterations: usize,
}

/// Largest albedo solved by iteration (see [`HFunction::new`]).
pub const MAX_ITERATED_ALBEDO: f64 = 0.9999;

/// Panel edges of the graded rule on [0, 1].
const EDGES: [f64; 9] = [
    0.0,
    1.0 / 4096.0,
    1.0 / 1024.0,
    1.0 / 256.0,
    1.0 / 64.0,
    1.0 / 16.0,
    0.25,
    0.5,
    1.0,
];

fn graded_rule() -> (Vec<f64>, Vec<f64>) {
    let (x, w) = gauss_legendre(16);
    let mut nodes = Vec::new();
    let mut weights = Vec::new();
    for p in EDGES.windows(2) {
        let (a, b) = (p[0], p[1]);
        for (xi, wi) in x.iter().zip(&w) {
            nodes.push(a + 0.5 * (b - a) * (xi + 1.0));
            weights.push(0.5 * (b - a) * wi);
        }
    }
    (nodes, weights)
}

impl HFunction {
    /// Solves the integral equation for albedo `w` in [0, 1]: iterates until the nodal values change
    /// by less than 1e-14 relative (14 steps at w = 0.3, 451 at w = 0.999). Above
    /// [`MAX_ITERATED_ALBEDO`] the nodal values come from [`h_closed_form`].
    pub fn new(albedo: f64) -> HFunction {
        assert!(
            (0.0..=1.0).contains(&albedo),
            "albedo {albedo} outside [0, 1]"
        );
        let (nodes, weights) = graded_rule();
        let n = nodes.len();
        let s = (1.0 - albedo).max(0.0).sqrt();
        let mut h = vec![1.0; n];
        let mut iterations = 0;
        if albedo > MAX_ITERATED_ALBEDO {
            // The 1/H form loses its contraction as sqrt(1 - w) -> 0 (about 10^5 slow steps at
            // w = 1): take the nodal values from the closed form instead.
            h = nodes.iter().map(|&mu| h_closed_form(albedo, mu)).collect();
        } else {
            for it in 0..100_000 {
                iterations = it + 1;
                let next: Vec<f64> = (0..n)
                    .map(|i| {
                        let mu = nodes[i];
                        let integral: f64 = (0..n)
                            .map(|j| weights[j] * nodes[j] * h[j] / (mu + nodes[j]))
                            .sum();
                        1.0 / (s + 0.5 * albedo * integral)
                    })
                    .collect();
                let change = next
                    .iter()
                    .zip(&h)
                    .map(|(a, b)| ((a - b) / a).abs())
                    .fold(0.0, f64::max);
                h = next;
                if change < 1e-14 {
                    break;
                }
            }
        }
        HFunction {
            albedo,
            nodes,
            weights,
            h,
            iterations,
        }
    }

    /// H(mu) for any mu in [0, 1] (Nystrom interpolation through the integral equation).
    pub fn eval(&self, mu: f64) -> f64 {
        let s = (1.0 - self.albedo).max(0.0).sqrt();
        let integral: f64 = (0..self.nodes.len())
            .map(|j| self.weights[j] * self.nodes[j] * self.h[j] / (mu + self.nodes[j]))
            .sum();
        1.0 / (s + 0.5 * self.albedo * integral)
    }

    /// Moment alpha_n = int_0^1 H(mu) mu^n dmu.
    pub fn moment(&self, n: i32) -> f64 {
        (0..self.nodes.len())
            .map(|j| self.weights[j] * self.h[j] * self.nodes[j].powi(n))
            .sum()
    }

    /// Total reflectance of the index-matched half-space for a collimated beam at cos theta = mu0:
    /// the plane albedo 1 - H(mu0) sqrt(1 - w).
    pub fn plane_albedo(&self, mu0: f64) -> f64 {
        1.0 - self.eval(mu0) * (1.0 - self.albedo).max(0.0).sqrt()
    }

    /// Total reflectance for diffuse (cosine-weighted) incidence: the spherical albedo
    /// 2 int r(mu) mu dmu = 1 - 2 sqrt(1 - w) alpha_1.
    pub fn spherical_albedo(&self) -> f64 {
        1.0 - 2.0 * (1.0 - self.albedo).max(0.0).sqrt() * self.moment(1)
    }
}

/// H(mu) from the closed-form integral (module docs), by 16-point Gauss-Legendre panels that halve
/// towards theta = 0 and theta = pi/2.
pub fn h_closed_form(albedo: f64, mu: f64) -> f64 {
    let (x, w) = gauss_legendre(16);
    let half_pi = std::f64::consts::FRAC_PI_2;
    // Panels halve towards 0 (the log singularity at w = 1) and towards pi/2 (where the denominator
    // is mu^2 and the integrand peaks with width ~ mu).
    let quarter = 0.5 * half_pi;
    let mut edges: Vec<f64> = (0..=40).map(|k| quarter * 2f64.powi(-k)).collect();
    edges.extend((1..=40).map(|k| half_pi - quarter * 2f64.powi(-k)));
    edges.push(0.0);
    edges.push(half_pi);
    edges.sort_by(f64::total_cmp);
    let mut integral = 0.0;
    for p in edges.windows(2) {
        let (a, b) = (p[0], p[1]);
        for (xi, wi) in x.iter().zip(&w) {
            let t = a + 0.5 * (b - a) * (xi + 1.0);
            let (c, s) = (t.cos(), t.sin());
            // 1 - w theta cot theta, with the series 1 - theta cot theta = theta^2/3 + theta^4/45
            // + 2 theta^6/945 where rounding would cancel it (w = 1, small theta).
            let t2 = t * t;
            let one_minus_tcot = if t < 1e-2 {
                t2 / 3.0 + t2 * t2 / 45.0 + 2.0 * t2 * t2 * t2 / 945.0
            } else {
                1.0 - t * c / s
            };
            let f = (1.0 - albedo) + albedo * one_minus_tcot;
            integral += 0.5 * (b - a) * wi * f.ln() / (c * c + mu * mu * s * s);
        }
    }
    (-mu / std::f64::consts::PI * integral).exp()
}
