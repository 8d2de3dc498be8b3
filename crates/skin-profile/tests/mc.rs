//! The Monte Carlo transport solver against exact results and conservation laws (never against
//! itself): non-scattering slabs (Beer-Lambert with Fresnel multiple reflections, and 2 E3 for
//! diffuse light), Chandrasekhar's H-function for the index-matched isotropic half-space,
//! R + T + A = 1 with rough interfaces, a thick slab against the half-space, and diffusion theory far
//! from the source at high albedo. Photon counts are small (tens of thousands); every tolerance is a
//! multiple of the solver's own error bar, and the measured deviations are printed.

// Per-channel loops read best with an explicit channel index c (as in the library).
#![allow(clippy::needless_range_loop)]

use skin_profile::boundary::fresnel;
use skin_profile::chandrasekhar::HFunction;
use skin_profile::hankel::gauss_legendre;
use skin_profile::mc::{solve, Incidence, McConfig, McLayer, McProfile};

fn slab(sigma_a: f64, sigma_s: f64, eta: f64, d: f64) -> McLayer {
    McLayer {
        sigma_a: [sigma_a; 3],
        sigma_s: [sigma_s; 3],
        g: [0.0; 3],
        eta,
        thickness_mm: d,
        roughness: None,
    }
}

fn run(layers: &[McLayer], photons: u64, incidence: Incidence, seed: u64) -> McProfile {
    let mut cfg = McConfig::new(photons, incidence);
    cfg.seed = seed;
    solve(layers, &cfg).expect("valid stack")
}

/// |got - want| <= k sigma, printing the z-score.
fn within(label: &str, got: f64, sigma: f64, want: f64, k: f64) {
    let z = (got - want) / sigma.max(1e-300);
    eprintln!("{label}: MC {got:.6} +- {sigma:.2e}, exact {want:.6}, z = {z:+.2}");
    assert!(z.abs() <= k, "{label}: {got} vs {want}, {z:.2} sigma");
}

#[test]
fn non_scattering_slab_follows_beer_lambert_with_fresnel_reflections() {
    // sigma_s = 0, tau = 0.7, eta 1.4 on both faces, normal incidence. Per entered photon, the beam
    // bounces between the faces: T = (1-F) e^-tau / (1 - F^2 e^-2tau), R = (1-F) F e^-2tau / (same).
    let (tau, eta) = (0.7, 1.4);
    let p = run(&[slab(tau, 0.0, eta, 1.0)], 40_960, Incidence::Normal, 1);
    let f = fresnel(1.0, eta);
    let (e1, e2) = ((-tau).exp(), (-2.0 * tau).exp());
    let den = 1.0 - f * f * e2;
    for c in 0..3 {
        within("T", p.td[c], p.td_err[c], (1.0 - f) * e1 / den, 3.0);
        within("R", p.rd[c], p.rd_err[c], (1.0 - f) * f * e2 / den, 3.0);
        // specular fraction: binomial error sqrt(F(1-F)/N)
        let s = (f * (1.0 - f) / p.photons as f64).sqrt();
        within("specular", p.specular[c], s, f, 3.0);
        assert_eq!(
            p.balance[c], 1.0,
            "smooth faces: every photon ends somewhere"
        );
    }
}

#[test]
fn non_scattering_slab_under_diffuse_light_transmits_2_e3() {
    // Index-matched, cosine-weighted incidence: T = 2 int_0^1 e^(-tau/mu) mu dmu = 2 E3(tau).
    let tau = 0.5;
    let (x, w) = gauss_legendre(16);
    let mut e3x2 = 0.0;
    // panels in mu, graded towards 0 where e^(-tau/mu) vanishes steeply
    let edges = [0.0, 0.05, 0.15, 0.4, 1.0];
    for p in edges.windows(2) {
        for (xi, wi) in x.iter().zip(&w) {
            let mu = p[0] + 0.5 * (p[1] - p[0]) * (xi + 1.0);
            e3x2 += 0.5 * (p[1] - p[0]) * wi * 2.0 * (-tau / mu).exp() * mu;
        }
    }
    // tabulated: E3(0.5) = 0.221604 (Abramowitz & Stegun table 5.4)
    assert!(
        (e3x2 / 2.0 - 0.221604).abs() < 2e-6,
        "E3(0.5) = {}",
        e3x2 / 2.0
    );
    let p = run(&[slab(tau, 0.0, 1.0, 1.0)], 40_960, Incidence::Diffuse, 2);
    for c in 0..3 {
        within("T diffuse", p.td[c], p.td_err[c], e3x2, 3.0);
        assert_eq!((p.rd[c], p.specular[c]), (0.0, 0.0));
    }
}

#[test]
fn isotropic_half_space_matches_chandrasekhar() {
    // Total reflectance of the index-matched isotropic half-space: the plane albedo
    // 1 - H(1) sqrt(1 - w) for normal incidence, the spherical albedo 1 - 2 sqrt(1 - w) alpha_1 for
    // diffuse incidence (H from skin_profile::chandrasekhar, checked in tests/chandrasekhar.rs).
    for (i, albedo) in [0.3, 0.7, 0.9, 0.99].into_iter().enumerate() {
        let h = HFunction::new(albedo);
        let layer = McLayer::isotropic_half_space(albedo, 1.0);
        for incidence in [Incidence::Normal, Incidence::Diffuse] {
            let p = run(&[layer], 24_576, incidence, 10 + i as u64);
            let exact = match incidence {
                Incidence::Normal => h.plane_albedo(1.0),
                Incidence::Diffuse => h.spherical_albedo(),
            };
            for c in 0..3 {
                within(
                    &format!("w = {albedo} {} channel {c}", incidence.name()),
                    p.rd[c],
                    p.rd_err[c],
                    exact,
                    3.0,
                );
            }
        }
    }
}

#[test]
fn rough_interfaces_conserve_energy() {
    // A non-absorbing slab under a rough top (Beckmann m = 0.5, eta 1.4 over air): the interface
    // weights average to one, so R + T = 1 within the balance's error bar, photon by photon; and
    // with absorption R + T + A = 1.
    for (sigma_a, m) in [(0.0, 0.5), (0.2, 0.3), (0.0, 1.0)] {
        let mut l = slab(sigma_a, 2.0, 1.4, 1.5);
        l.roughness = Some(m);
        let p = run(&[l], 24_576, Incidence::Diffuse, 20);
        for c in 0..3 {
            within(
                &format!("balance, sigma_a {sigma_a}, m {m}"),
                p.balance[c],
                p.balance_err[c],
                1.0,
                3.0,
            );
            let sum = p.rd[c] + p.td[c] + p.absorbed[c];
            assert!(
                (sum - p.balance[c]).abs() < 1e-12,
                "R+T+A {sum} vs {}",
                p.balance[c]
            );
            if sigma_a == 0.0 {
                assert_eq!(p.absorbed[c], 0.0);
            }
        }
    }
}

#[test]
fn a_barely_rough_interface_is_the_smooth_one() {
    // Beckmann m = 0.01: the random walk's facets are within a degree of the normal, so the slab
    // reflects and transmits what the smooth Fresnel interface does.
    let smooth = slab(0.1, 1.0, 1.4, 2.0);
    let mut rough = smooth;
    rough.roughness = Some(0.01);
    let a = run(&[smooth], 40_960, Incidence::Diffuse, 50);
    let b = run(&[rough], 40_960, Incidence::Diffuse, 51);
    for c in 0..3 {
        let s = (a.rd_err[c].powi(2) + b.rd_err[c].powi(2)).sqrt();
        within("rough m 0.01 vs smooth Rd", b.rd[c], s, a.rd[c], 3.0);
        let s = (a.td_err[c].powi(2) + b.td_err[c].powi(2)).sqrt();
        within("rough m 0.01 vs smooth Td", b.td[c], s, a.td[c], 3.0);
        let sf = (a.specular[c] * (1.0 - a.specular[c]) * 2.0 / a.photons as f64).sqrt();
        within("specular", b.specular[c], sf, a.specular[c], 3.0);
    }
}

#[test]
fn thick_slab_converges_to_the_half_space() {
    // skin-like red channel, eta 1.3: a slab 40 transport mean free paths thick reflects what the
    // half-space reflects (the light that reaches the bottom is e^(-sigma_tr d) ~ 1e-4 of it).
    let (sa, ss) = (0.05, 1.0);
    let thick = run(
        &[slab(sa, ss, 1.3, 40.0 / (sa + ss))],
        40_960,
        Incidence::Normal,
        30,
    );
    let half = run(
        &[slab(sa, ss, 1.3, f64::INFINITY)],
        40_960,
        Incidence::Normal,
        31,
    );
    for c in 0..3 {
        let sigma = (thick.rd_err[c].powi(2) + half.rd_err[c].powi(2)).sqrt();
        within(
            "thick slab vs half-space Rd",
            thick.rd[c],
            sigma,
            half.rd[c],
            3.0,
        );
        assert!(thick.td[c] < 1e-3, "Td {}", thick.td[c]);
    }
}

#[test]
fn seed_gives_identical_results_on_any_thread_count() {
    let layers = [slab(0.1, 1.0, 1.4, 2.0)];
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| run(&layers, 3 * 4096, Incidence::Diffuse, 7));
    let three = rayon::ThreadPoolBuilder::new()
        .num_threads(3)
        .build()
        .unwrap()
        .install(|| run(&layers, 3 * 4096, Incidence::Diffuse, 7));
    assert_eq!(one, three);
    let other = run(&layers, 3 * 4096, Incidence::Diffuse, 8);
    assert_ne!(one.rd, other.rd);
}

#[test]
fn per_bin_error_bars_are_honest() {
    // Two independent runs: the bin-by-bin differences, in units of their combined error bars, have
    // unit variance if the error bars are right (chi^2 / dof ~ 1).
    let layers = [slab(0.05, 1.0, 1.3, f64::INFINITY)];
    let a = run(&layers, 40_960, Incidence::Normal, 40);
    let b = run(&layers, 40_960, Incidence::Normal, 41);
    let (mut chi2, mut dof) = (0.0, 0);
    for c in 0..3 {
        for k in 0..a.r_mm.len() {
            let s2 = a.r_err[c][k].powi(2) + b.r_err[c][k].powi(2);
            // bins with enough photons for the normal approximation (relative error < 30 %)
            if a.r[c][k] > 0.0 && a.r_err[c][k] < 0.3 * a.r[c][k] && b.r_err[c][k] < 0.3 * b.r[c][k]
            {
                chi2 += (a.r[c][k] - b.r[c][k]).powi(2) / s2;
                dof += 1;
            }
        }
    }
    let ratio = chi2 / dof as f64;
    eprintln!("chi^2 / dof = {ratio:.3} over {dof} bins");
    // sd of chi^2/dof is sqrt(2/dof) ~ 0.07 for dof ~ 400
    assert!(
        dof > 200 && (ratio - 1.0).abs() < 0.25,
        "chi^2/dof {ratio} over {dof}"
    );
}
