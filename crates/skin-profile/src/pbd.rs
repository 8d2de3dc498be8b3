//! Photon beam diffusion (Habel, Christensen & Jarosz 2013) on d'Eon's "better dipole" (2012), for
//! a homogeneous half-space under a smooth dielectric boundary, at normal or diffuse incidence.
//!
//! **Better dipole** (d'Eon 2012), for a unit isotropic point source at depth z below a boundary of
//! relative index eta: Grosjean's diffusion coefficient D = (2 sigma_a + sigma_s') / (3 sigma_t'^2),
//! sigma_tr = sqrt(sigma_a / D); the extrapolated boundary z_b = 2 A D with
//! A = (1 + 3 C2) / (1 - 2 C1), where C_n = int_0^1 F(mu) mu^n dmu are the Fresnel moments for light
//! reaching the surface from inside ([`fresnel_moments`]); the image source at -(z + 2 z_b). The
//! fluence phi and the normal flux E at the surface,
//!
//! ```text
//! phi(r) = (1 / 4 pi D) (e^(-sigma_tr d_r) / d_r - e^(-sigma_tr d_v) / d_v)
//! E(r)   = (1 / 4 pi) (z_r (1 + sigma_tr d_r) e^(-sigma_tr d_r) / d_r^3 + z_v' (1 + sigma_tr d_v) e^(-sigma_tr d_v) / d_v^3)
//! ```
//!
//! (d_r = sqrt(r^2 + z^2), d_v = sqrt(r^2 + (z + 2 z_b)^2), z_v' = z + 2 z_b) combine into the
//! radiant exitance that leaves through the boundary: C_phi phi + C_E E with C_phi = (1 - 2 C1)/4,
//! C_E = (1 - 3 C2)/2. [`better_dipole`] puts the source at z = 1/sigma_t' with strength alpha' (as
//! Jensen's dipole does).
//!
//! **Photon beam diffusion.** A collimated beam refracted into the medium along b (cos theta_t =
//! b_z) has first collisions at distance t along it at rate sigma_t' e^(-sigma_t' t), a fraction
//! alpha' of which scatter. Each such scattering is a source whose light diffuses like the better
//! dipole after its next collision, which happens with probability alpha' again: the multiple
//! scattering (`ms`) is the line integral of alpha'^2 sigma_t' e^(-sigma_t' t) times the dipole
//! exitance of a source at depth z = t b_z (the alpha'^2 of pbrt-v3's `BeamDiffusionMS`, Pharr,
//! Jakob & Humphreys, 3rd ed., s. 15.5; with one alpha' the low-albedo channels come out 25 %
//! too bright against the Monte Carlo solver: skin1 blue). The light those sources send straight
//! out (single scattering, `ss`) is computed exactly instead:
//!
//! ```text
//! R_ss(r) = int sigma_s e^(-sigma_t t) p(b.w) e^(-sigma_t d) (1 - F(mu_o)) mu_o / d^2 dt
//! ```
//!
//! with w the unit vector from the scattering point to the exit point, d its length and mu_o =
//! z / d; and the diffusion term is multiplied by kappa = 1 - e^(-sigma_t' (t + d_r)) so that
//! sources close to the surface point, whose light mostly leaves unscattered, are not counted twice.
//! For an oblique beam the profile is averaged over the azimuth of the exit point (the renderer's
//! kernels are radial), and diffuse incidence averages beams over cos theta_i with weight
//! cos theta_i (1 - F_ext(theta_i)) (the entering flux), normalised per entered photon.
//!
//! Quadrature ([`PbdQuadrature::FAST`]): t on 8-point Gauss-Legendre panels in ln t, one per
//! e-fold from 1e-6 to 40 mean free paths (which resolves the 1/r peak of single scattering down
//! to r = 1e-3 mm); azimuth on 8 Gauss-Legendre nodes over [0, pi]; cos theta_i on 4. Against
//! [`PbdQuadrature::FINE`]: totals within 1e-4, points within 7 % (normal incidence, in the 1/r
//! core) and 2 % (diffuse) (tests/models.rs).
//!
//! Measured against the Monte Carlo solver (crate README, `skin profile --compare-presets`): the
//! shape error (light placed at the wrong radius) is 2.2 to 4.3 % for the Jensen presets where the
//! dipole's is 7 to 29 %; totals 0.8 to 3.3 % low under their smooth boundaries and 5 to 6 % high
//! index-matched.
//!
//! Scope: one homogeneous half-space with a smooth boundary (the Jensen presets); stacks and
//! rough boundaries are not modelled here.

use crate::boundary::fresnel;
use crate::hankel::gauss_legendre;
use crate::mc::Incidence;
use crate::{plane_integral, radius_grid, Medium, Profile, Rgb};

/// Fresnel moments (C1, C2) = int_0^1 F(mu) mu^n dmu for light inside a medium of relative index
/// `eta` reaching its surface (so relative index 1/eta across it; total internal reflection
/// included), by Gauss-Legendre split at the critical angle.
pub fn fresnel_moments(eta: f64) -> (f64, f64) {
    let (x, w) = gauss_legendre(16);
    let mu_c = if eta > 1.0 {
        (1.0 - 1.0 / (eta * eta)).sqrt()
    } else {
        0.0
    };
    let mut edges = vec![0.0];
    if mu_c > 0.0 {
        edges.push(mu_c);
        // the transmitted part rises steeply just above the critical angle
        for k in 1..=6 {
            edges.push(mu_c + (1.0 - mu_c) * 2f64.powi(k - 7));
        }
    } else {
        edges.extend([0.01, 0.05, 0.2, 0.5]);
    }
    edges.push(1.0);
    let (mut c1, mut c2) = (0.0, 0.0);
    for p in edges.windows(2) {
        for (xi, wi) in x.iter().zip(&w) {
            let mu = p[0] + 0.5 * (p[1] - p[0]) * (xi + 1.0);
            let f = fresnel(mu, 1.0 / eta);
            let h = 0.5 * (p[1] - p[0]) * wi;
            c1 += h * f * mu;
            c2 += h * f * mu * mu;
        }
    }
    (c1, c2)
}

/// Constants of the better dipole for one channel.
#[derive(Debug, Clone, Copy)]
struct Diffusion {
    sigma_s: f64,
    sigma_t: f64,
    d: f64,
    sigma_tr: f64,
    zb: f64,
    c_phi: f64,
    c_e: f64,
    eta: f64,
    albedo: f64,
}

impl Diffusion {
    fn new(m: &Medium, c: usize) -> Diffusion {
        let (sa, ss) = (m.sigma_a[c], m.sigma_s_prime[c]);
        let st = sa + ss;
        let d = (2.0 * sa + ss) / (3.0 * st * st);
        let (c1, c2) = fresnel_moments(m.eta);
        let a = (1.0 + 3.0 * c2) / (1.0 - 2.0 * c1);
        Diffusion {
            sigma_s: ss,
            sigma_t: st,
            d,
            sigma_tr: (sa / d).sqrt(),
            zb: 2.0 * a * d,
            c_phi: 0.25 * (1.0 - 2.0 * c1),
            c_e: 0.5 * (1.0 - 3.0 * c2),
            eta: m.eta,
            albedo: ss / st,
        }
    }

    /// Exitance C_phi phi + C_E E at lateral distance `rho` from a unit point source at depth `z`.
    fn exitance(&self, rho: f64, z: f64) -> f64 {
        let zv = z + 2.0 * self.zb;
        let dr = (rho * rho + z * z).sqrt();
        let dv = (rho * rho + zv * zv).sqrt();
        let (er, ev) = ((-self.sigma_tr * dr).exp(), (-self.sigma_tr * dv).exp());
        let phi = (er / dr - ev / dv) / (4.0 * std::f64::consts::PI * self.d);
        let e = (z * (1.0 + self.sigma_tr * dr) * er / (dr * dr * dr)
            + zv * (1.0 + self.sigma_tr * dv) * ev / (dv * dv * dv))
            / (4.0 * std::f64::consts::PI);
        self.c_phi * phi + self.c_e * e
    }

    /// Plane integral of [`Self::exitance`] for a source at depth z (closed form).
    fn exitance_total(&self, z: f64) -> f64 {
        let zv = z + 2.0 * self.zb;
        let (er, ev) = ((-self.sigma_tr * z).exp(), (-self.sigma_tr * zv).exp());
        let phi = if self.sigma_tr > 0.0 {
            (er - ev) / (2.0 * self.d * self.sigma_tr)
        } else {
            (zv - z) / (2.0 * self.d)
        };
        self.c_phi * phi + self.c_e * 0.5 * (er + ev)
    }
}

/// d'Eon's better dipole R(r), 1/mm^2: source of strength alpha' at 1/sigma_t'.
pub fn better_dipole(m: &Medium, r: f64) -> Rgb {
    std::array::from_fn(|c| {
        let k = Diffusion::new(m, c);
        k.sigma_s / k.sigma_t * k.exitance(r, 1.0 / k.sigma_t)
    })
}

/// Closed-form total of [`better_dipole`].
pub fn better_dipole_total(m: &Medium) -> Rgb {
    std::array::from_fn(|c| {
        let k = Diffusion::new(m, c);
        k.sigma_s / k.sigma_t * k.exitance_total(1.0 / k.sigma_t)
    })
}

/// Quadrature sizes of [`pbd_profile_with`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PbdQuadrature {
    /// Gauss-Legendre panels per e-fold of t (8 nodes each), from 1e-6 to 40 mean free paths.
    pub t_panels_per_efold: f64,
    /// Gauss-Legendre nodes in the azimuth over [0, pi].
    pub phi_nodes: usize,
    /// Gauss-Legendre nodes in cos theta_i (diffuse incidence).
    pub beam_nodes: usize,
}

impl PbdQuadrature {
    /// What [`pbd_profile`] uses (agreement with [`PbdQuadrature::FINE`]: module docs).
    pub const FAST: PbdQuadrature = PbdQuadrature {
        t_panels_per_efold: 1.0,
        phi_nodes: 8,
        beam_nodes: 4,
    };
    /// A reference rule: 2x in t and azimuth, 2x the beams.
    pub const FINE: PbdQuadrature = PbdQuadrature {
        t_panels_per_efold: 2.0,
        phi_nodes: 16,
        beam_nodes: 8,
    };
}

/// Nodes and weights in t (mm) for int_0^inf f(t) dt with f decaying like e^(-sigma t), on
/// Gauss-Legendre panels in ln t.
fn t_rule(sigma: f64, per_efold: f64) -> Vec<(f64, f64)> {
    let (x, w) = gauss_legendre(8);
    let (lo, hi) = ((1e-6 / sigma).ln(), (40.0 / sigma).ln());
    let panels = (per_efold * (hi - lo)).ceil() as usize;
    let h = (hi - lo) / panels as f64;
    let mut out = Vec::with_capacity(panels * 8);
    for p in 0..panels {
        let a = lo + p as f64 * h;
        for (xi, wi) in x.iter().zip(&w) {
            let t = (a + 0.5 * h * (xi + 1.0)).exp();
            out.push((t, 0.5 * h * wi * t));
        }
    }
    out
}

/// One refracted beam: direction in the medium (sin theta_t, 0, cos theta_t).
#[derive(Clone, Copy)]
struct Beam {
    sin: f64,
    cos: f64,
}

impl Diffusion {
    /// Azimuth-averaged R(r) of one beam (ms + ss), per photon entering along it.
    fn beam_profile(&self, beam: Beam, r: f64, ts: &[(f64, f64)], phis: &[(f64, f64)]) -> f64 {
        let mut sum = 0.0;
        for &(t, wt) in ts {
            let z = t * beam.cos;
            let x = t * beam.sin;
            let source = self.sigma_s * (-self.sigma_t * t).exp();
            let mut acc = 0.0;
            let azimuth = |cos_phi: f64, sin_phi: f64| -> f64 {
                // exit point (r cos phi, r sin phi, 0) relative to the source (x, 0, z)
                let (dx, dy) = (r * cos_phi - x, r * sin_phi);
                let rho2 = dx * dx + dy * dy;
                let rho = rho2.sqrt();
                let d = (rho2 + z * z).sqrt();
                let dr = d;
                let kappa = -(-self.sigma_t * (t + dr)).exp_m1();
                let ms = self.albedo * kappa * self.exitance(rho, z);
                // single scattering: direction to the exit w = (dx, dy, -z)/d, cos to the beam
                let mu_o = z / d;
                let ss = if mu_o > 0.0 {
                    let trans = 1.0 - fresnel(mu_o, 1.0 / self.eta);
                    (-self.sigma_t * d).exp() * trans * mu_o / (d * d * 4.0 * std::f64::consts::PI)
                } else {
                    0.0
                };
                ms + ss
            };
            if beam.sin == 0.0 {
                acc = azimuth(1.0, 0.0);
            } else {
                for &(phi, wp) in phis {
                    acc += wp * azimuth(phi.cos(), phi.sin());
                }
            }
            sum += wt * source * acc;
        }
        sum
    }
}

/// Photon beam diffusion R(r) sampled on [`radius_grid`] for normal or diffuse incidence (module
/// docs), per photon entering the medium; `rd` is its plane integral over the grid. Isotropic
/// scattering with sigma_s = sigma_s' (as the Monte Carlo presets use). Radii run in parallel.
pub fn pbd_profile(m: &Medium, incidence: Incidence) -> Profile {
    pbd_profile_with(m, incidence, PbdQuadrature::FAST)
}

/// [`pbd_profile`] with explicit quadrature sizes.
pub fn pbd_profile_with(m: &Medium, incidence: Incidence, q: PbdQuadrature) -> Profile {
    use rayon::prelude::*;
    let r_mm = radius_grid();
    let (px, pw) = gauss_legendre(q.phi_nodes);
    // (1/2pi) int_0^2pi = (1/pi) int_0^pi by symmetry: the weights sum to 1
    let phis: Vec<(f64, f64)> = px
        .iter()
        .zip(&pw)
        .map(|(x, w)| (0.5 * std::f64::consts::PI * (x + 1.0), 0.5 * w))
        .collect();
    let beams: Vec<(Beam, f64)> = match incidence {
        Incidence::Normal => vec![(Beam { sin: 0.0, cos: 1.0 }, 1.0)],
        Incidence::Diffuse => {
            let (x, w) = gauss_legendre(q.beam_nodes);
            let mut b: Vec<(Beam, f64)> = x
                .iter()
                .zip(&w)
                .map(|(xi, wi)| {
                    let mu_i = 0.5 * (xi + 1.0);
                    // entering flux per d(cos theta_i): 2 mu_i (1 - F_ext)
                    let weight = 0.5 * wi * 2.0 * mu_i * (1.0 - fresnel(mu_i, m.eta));
                    let sin_t = (1.0 - mu_i * mu_i).sqrt() / m.eta;
                    let cos_t = (1.0 - sin_t * sin_t).sqrt();
                    (
                        Beam {
                            sin: sin_t,
                            cos: cos_t,
                        },
                        weight,
                    )
                })
                .collect();
            let total: f64 = b.iter().map(|(_, w)| w).sum();
            b.iter_mut().for_each(|(_, w)| *w /= total);
            b
        }
    };
    let mut r: [Vec<f64>; 3] = Default::default();
    for c in 0..3 {
        let k = Diffusion::new(m, c);
        let ts = t_rule(k.sigma_t, q.t_panels_per_efold);
        r[c] = r_mm
            .par_iter()
            .map(|&x| {
                beams
                    .iter()
                    .map(|&(b, w)| w * k.beam_profile(b, x, &ts, &phis))
                    .sum()
            })
            .collect();
    }
    let rd = std::array::from_fn(|c| plane_integral(&r_mm, &r[c]));
    let t = std::array::from_fn(|_| vec![0.0; r_mm.len()]);
    Profile {
        r_mm,
        r,
        t,
        rd,
        td: [0.0; 3],
    }
}
