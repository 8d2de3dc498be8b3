//! Chandrasekhar's H-function for isotropic scattering: the iterated integral equation against the
//! independent closed-form integral, exact moment identities and tabulated values.

// Per-channel loops read best with an explicit channel index c (as in the library).
#![allow(clippy::needless_range_loop)]

use skin_profile::chandrasekhar::{h_closed_form, HFunction};

#[test]
fn iteration_agrees_with_the_closed_form_integral() {
    for w in [0.1, 0.3, 0.5, 0.7, 0.9, 0.95, 0.99, 0.999] {
        let h = HFunction::new(w);
        for mu in [0.0, 0.01, 0.1, 0.25, 0.5, 0.75, 1.0] {
            let (a, b) = (h.eval(mu), h_closed_form(w, mu));
            assert!((a - b).abs() < 1e-9 * b, "w {w} mu {mu}: {a} vs {b}");
        }
    }
}

#[test]
fn zeroth_moment_is_exact() {
    // Chandrasekhar (1950) eq. V.33: alpha_0 = int H dmu = (2 / w) (1 - sqrt(1 - w)).
    for w in [0.1, 0.5, 0.9, 0.99, 0.999, 1.0] {
        let h = HFunction::new(w);
        let exact = 2.0 / w * (1.0 - (1.0 - w).sqrt());
        // at w = 1 the nodal values come from the closed form, whose log singularity limits it to 1e-6
        let tol = if w == 1.0 { 2e-6 } else { 1e-10 };
        assert!(
            (h.moment(0) - exact).abs() < tol,
            "w {w}: {} vs {exact}",
            h.moment(0)
        );
    }
}

#[test]
fn conservative_values_match_the_literature() {
    // w = 1: H(1) = 2.90781 (Chandrasekhar 1950, ch. V; the exact limb darkening of the Milne
    // problem, I(0)/I(1) = 1/H(1) = 0.3439), and alpha_1 = 2/sqrt(3) exactly (the conservative
    // first-moment relation).
    let h = HFunction::new(1.0);
    assert!(
        (h.eval(1.0) - 2.90781).abs() < 1e-5,
        "H(1) = {}",
        h.eval(1.0)
    );
    assert!((1.0 / h.eval(1.0) - 0.3439).abs() < 5e-5);
    assert!(
        (h.moment(1) - 2.0 / 3f64.sqrt()).abs() < 1e-8,
        "alpha_1 = {}",
        h.moment(1)
    );
    // no absorption: everything is reflected
    assert!((h.plane_albedo(1.0) - 1.0).abs() < 1e-12);
}

#[test]
fn albedos_bound_and_order() {
    // The plane albedo grows with w and with obliquity; the spherical albedo lies between the
    // plane albedos at normal and grazing incidence.
    let mut last = 0.0;
    for w in [0.2, 0.5, 0.8, 0.95] {
        let h = HFunction::new(w);
        let (normal, sph) = (h.plane_albedo(1.0), h.spherical_albedo());
        assert!(
            normal > last && sph > normal && sph < h.plane_albedo(0.05),
            "w {w}"
        );
        last = normal;
    }
}
