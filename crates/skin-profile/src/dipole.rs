//! Dipole diffusion profile of a semi-infinite medium (Jensen et al. 2001; REFERENCE.md section 1).

use crate::{Boundary, Medium, Result, Rgb};

/// Contribution alpha'/(4 pi) z (1 + sigma_tr d) e^(-sigma_tr d) / d^3 of one point source at
/// signed depth `z` to the flux through a plane at distance |z|, at lateral distance `r`.
/// Its plane integral is alpha'/2 sign(z) e^(-sigma_tr |z|).
#[inline]
pub(crate) fn source_term(alpha: f64, sigma_tr: f64, z: f64, r: f64) -> f64 {
    let d = (r * r + z * z).sqrt();
    alpha / (4.0 * std::f64::consts::PI) * z * (1.0 + sigma_tr * d) * (-sigma_tr * d).exp()
        / (d * d * d)
}

/// Depths of the real and virtual sources (z_r = 1/sigma_t', z_v = z_r + 4AD) for channel `c`
/// with the given A.
fn depths(m: &Medium, c: usize, a: f64) -> (f64, f64) {
    let ch = m.channel(c);
    let zr = 1.0 / ch.sigma_t;
    (zr, zr + 4.0 * a * ch.d)
}

/// R(r) in 1/mm^2 for a smooth boundary of relative index `m.eta`.
/// Panics never; call [`Medium::validate`] first for user input (NaN in gives NaN out).
pub fn profile(m: &Medium, r: f64) -> Rgb {
    profile_with_boundary_a(m, boundary::a_smooth(m.eta), r)
}

/// R(r) with an explicit A (e.g. from a rough [`Boundary`]).
pub fn profile_with_boundary_a(m: &Medium, a: f64, r: f64) -> Rgb {
    std::array::from_fn(|c| {
        let ch = m.channel(c);
        let (zr, zv) = depths(m, c, a);
        source_term(ch.alpha, ch.sigma_tr, zr, r) + source_term(ch.alpha, ch.sigma_tr, zv, r)
    })
}

/// Closed-form total diffuse reflectance
/// Rd = (alpha'/2) (1 + e^(-(4/3) A sqrt(3(1 - alpha')))) e^(-sqrt(3(1 - alpha'))).
pub fn total_reflectance(m: &Medium) -> Rgb {
    let a = boundary::a_smooth(m.eta);
    std::array::from_fn(|c| {
        let alpha = m.channel(c).alpha;
        let s = (3.0 * (1.0 - alpha)).sqrt();
        0.5 * alpha * (1.0 + (-(4.0 / 3.0) * a * s).exp()) * (-s).exp()
    })
}

/// Validating wrapper: R(r) for user-supplied media and any boundary.
pub fn profile_checked(m: &Medium, top: &Boundary, r: f64) -> Result<Rgb> {
    m.validate()?;
    Ok(profile_with_boundary_a(m, top.a()?, r))
}

mod boundary {
    pub(super) fn a_smooth(eta: f64) -> f64 {
        let f = crate::boundary::fdr(eta);
        (1.0 + f) / (1.0 - f)
    }
}
