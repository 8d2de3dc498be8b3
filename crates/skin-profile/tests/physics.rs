//! Dipole, multipole, boundaries: analytic integrals, published values, limits.

// Per-channel loops read best with an explicit channel index c (as in the library).
#![allow(clippy::needless_range_loop)]

use rand::{Rng, SeedableRng};
use skin_profile::boundary::fresnel;
use skin_profile::presets::JENSEN_MEASURED;
use skin_profile::{dipole, Boundary, Error, Medium, Slab};

/// int_0^inf 2 pi r f(r) dr by Gauss-Legendre panels on a geometric partition of [0, 400 mm].
fn plane_integral(f: impl Fn(f64) -> f64) -> f64 {
    let (x, w) = skin_profile::hankel::gauss_legendre(16);
    let mut edges = vec![0.0];
    let mut e = 1e-4;
    while e < 400.0 {
        edges.push(e);
        e *= 1.25;
    }
    edges.push(400.0);
    let mut s = 0.0;
    for p in edges.windows(2) {
        let (a, b) = (p[0], p[1]);
        for (xi, wi) in x.iter().zip(&w) {
            let r = a + 0.5 * (b - a) * (xi + 1.0);
            s += 0.5 * (b - a) * wi * 2.0 * std::f64::consts::PI * r * f(r);
        }
    }
    s
}

fn measured(i: usize) -> Medium {
    let (_, s, a, eta) = JENSEN_MEASURED[i];
    Medium::new(a, s, eta).unwrap()
}

#[test]
fn dipole_integral_equals_closed_form_for_materials() {
    for i in 0..JENSEN_MEASURED.len() {
        let m = measured(i);
        let rd = dipole::total_reflectance(&m);
        for c in 0..3 {
            let num = plane_integral(|r| dipole::profile(&m, r)[c]);
            let rel = (num - rd[c]).abs() / rd[c];
            assert!(
                rel < 1e-4,
                "{} channel {c}: {num} vs {}",
                JENSEN_MEASURED[i].0,
                rd[c]
            );
        }
    }
}

#[test]
fn dipole_integral_equals_closed_form_randomised() {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
    for _ in 0..40 {
        let a: [f64; 3] = std::array::from_fn(|_| 10f64.powf(rng.gen_range(-3.0..0.5)));
        let s: [f64; 3] = std::array::from_fn(|_| 10f64.powf(rng.gen_range(-0.5..1.3)));
        let eta = rng.gen_range(0.8..1.8);
        let m = Medium::new(a, s, eta).unwrap();
        let rd = dipole::total_reflectance(&m);
        for c in 0..3 {
            let num = plane_integral(|r| dipole::profile(&m, r)[c]);
            assert!(
                (num - rd[c]).abs() / rd[c] < 1e-4,
                "{m:?} c={c}: {num} vs {}",
                rd[c]
            );
        }
    }
}

#[test]
fn dipole_rd_matches_jensen_table() {
    // REFERENCE.md section 1, "Rd from the closed form", printed to 3 digits.
    let table: [[f64; 3]; 5] = [
        [0.436, 0.227, 0.131],
        [0.623, 0.433, 0.344],
        [0.830, 0.791, 0.753],
        [0.846, 0.841, 0.528],
        [0.764, 0.613, 0.213],
    ];
    for (i, want) in table.iter().enumerate() {
        let rd = dipole::total_reflectance(&measured(i));
        for c in 0..3 {
            // Half a unit of the printed third digit, except skin2 blue: the formula gives
            // 0.34346, the table prints 0.344 (one unit off in the last digit; see README).
            let tol = if (i, c) == (1, 2) {
                0.001
            } else {
                0.0005 + 1e-9
            };
            assert!(
                (rd[c] - want[c]).abs() <= tol,
                "{} c={c}: {} vs {}",
                JENSEN_MEASURED[i].0,
                rd[c],
                want[c]
            );
        }
    }
}

#[test]
fn thick_slab_reproduces_dipole() {
    for i in 0..JENSEN_MEASURED.len() {
        let m = measured(i);
        let top = Boundary::Smooth { eta: m.eta };
        let slab = Slab::new(m, 200.0, top, Boundary::Smooth { eta: m.eta }).unwrap();
        let mut worst: f64 = 0.0;
        for r in skin_profile::radius_grid() {
            let (a, b) = (slab.reflectance(r), dipole::profile(&m, r));
            for c in 0..3 {
                worst = worst.max((a[c] - b[c]).abs() / b[c]);
            }
        }
        println!(
            "{}: thick slab vs dipole, worst relative difference {worst:.2e}",
            JENSEN_MEASURED[i].0
        );
        assert!(worst < 1e-3);
        let (rd, _) = slab.totals();
        let want = dipole::total_reflectance(&m);
        for c in 0..3 {
            assert!((rd[c] - want[c]).abs() < 1e-6 * want[c]);
        }
    }
}

#[test]
fn multipole_spatial_integral_matches_closed_form_totals() {
    // The spatial image sum, integrated numerically, equals the geometric-series totals.
    let m = measured(0);
    for d in [1.5, 3.0, 10.0] {
        let slab = Slab::new(
            m,
            d,
            Boundary::Smooth { eta: 1.3 },
            Boundary::Smooth { eta: 1.1 },
        )
        .unwrap();
        let (rd, td) = slab.totals();
        for c in 0..3 {
            let nr = plane_integral(|r| slab.reflectance(r)[c]);
            let nt = plane_integral(|r| slab.transmittance(r)[c]);
            println!(
                "d={d} c={c}: Rd {nr:.6} vs {:.6}, Td {nt:.6} vs {:.6}, pairs {:?}",
                rd[c],
                td[c],
                slab.pairs()
            );
            assert!((nr - rd[c]).abs() < 1e-4 * rd[c]);
            assert!((nt - td[c]).abs() < 1e-4 * td[c].max(1e-3));
        }
    }
}

#[test]
fn non_absorbing_thin_slab_conserves_energy() {
    // With sigma_a -> 0 the diffusion flux leaving through both faces equals the source
    // strength alpha' -> 1, for any boundary (the extrapolated-boundary images keep the
    // flux balance): Rd + Td -> 1. Absorbed = alpha' - Rd - Td stays >= 0 and grows with sigma_a.
    for (top, bottom) in [(1.0, 1.0), (1.4, 1.4), (1.3, 1.0)] {
        let mut last_absorbed = -1.0;
        for sa in [1e-1, 1e-2, 1e-4, 1e-6] {
            let m = Medium::new([sa; 3], [1.0; 3], top).unwrap();
            let slab = Slab::new(
                m,
                2.0,
                Boundary::Smooth { eta: top },
                Boundary::Smooth { eta: bottom },
            )
            .unwrap();
            let (rd, td) = slab.totals();
            let alpha = 1.0 / (1.0 + sa);
            let absorbed = alpha - rd[0] - td[0];
            println!(
                "eta {top}/{bottom} sigma_a {sa:e}: Rd {:.6} Td {:.6} absorbed {absorbed:.2e}",
                rd[0], td[0]
            );
            assert!(absorbed >= -1e-9);
            if last_absorbed >= 0.0 {
                assert!(absorbed < last_absorbed);
            }
            last_absorbed = absorbed;
            if sa <= 1e-6 {
                assert!((rd[0] + td[0] - 1.0).abs() < 1e-4, "{}", rd[0] + td[0]);
            }
        }
    }
}

#[test]
fn transmittance_is_non_negative() {
    let m = measured(0);
    let slab = Slab::new(
        m,
        1.5,
        Boundary::Smooth { eta: 1.3 },
        Boundary::Smooth { eta: 1.3 },
    )
    .unwrap();
    for r in skin_profile::radius_grid() {
        let t = slab.transmittance(r);
        let rr = slab.reflectance(r);
        for c in 0..3 {
            assert!(t[c] >= -1e-12 && rr[c] >= -1e-12, "r={r} {t:?} {rr:?}");
        }
    }
}

#[test]
fn thin_slab_is_a_typed_error() {
    let m = measured(0); // 1/sigma_t' = 1.295 mm in red
    let err = Slab::new(m, 1.0, Boundary::Smooth { eta: 1.3 }, Boundary::MATCHED).unwrap_err();
    assert!(matches!(err, Error::ThinSlab { channel: "r", .. }), "{err}");
    assert!(err.to_string().contains("thickness"));
}

#[test]
fn slab_exactly_one_mean_free_path_thick_is_rejected() {
    // Issue 13 item 13: at d = 1/sigma_t' the real source sits on the bottom face; the image series
    // then never converges (100 000 pairs) and the profile is NaN. It must be an error instead.
    let m = Medium::new([0.25; 3], [0.75; 3], 1.0).unwrap(); // 1/sigma_t' = 1 mm exactly
    let err = Slab::new(m, 1.0, Boundary::MATCHED, Boundary::MATCHED).unwrap_err();
    assert!(matches!(err, Error::ThinSlab { channel: "r", .. }), "{err}");
    assert!(err.to_string().contains("not thicker than"), "{err}");
    // one ulp thicker is accepted and finite
    let d = 1.0f64.next_up();
    let s = Slab::new(m, d, Boundary::MATCHED, Boundary::MATCHED).unwrap();
    assert!(s.reflectance(0.5).iter().all(|v| v.is_finite()));
}

#[test]
fn bad_input_is_a_typed_error() {
    let e = Medium::new([-1.0, 0.1, 0.1], [1.0; 3], 1.3).unwrap_err();
    assert!(e.to_string().contains("sigma_a"), "{e}");
    let e = Medium::new([0.1; 3], [1.0, f64::NAN, 1.0], 1.3).unwrap_err();
    assert!(e.to_string().contains("sigma_s_prime"), "{e}");
    let e = Medium::new([0.1; 3], [1.0; 3], 0.0).unwrap_err();
    assert!(e.to_string().contains("eta"), "{e}");
    let e = Medium::new([0.1; 3], [1.0; 3], -1.3).unwrap_err();
    assert!(matches!(e, Error::BadEta(_)));
    let m = measured(0);
    let e = Slab::new(m, 0.0, Boundary::MATCHED, Boundary::MATCHED).unwrap_err();
    assert!(e.to_string().contains("thickness"), "{e}");
    let e = Slab::new(
        m,
        5.0,
        Boundary::Smooth { eta: f64::NAN },
        Boundary::MATCHED,
    )
    .unwrap_err();
    assert!(e.to_string().contains("eta"), "{e}");
    let e = Boundary::Rough {
        eta: 1.3,
        roughness: -0.1,
    }
    .a()
    .unwrap_err();
    assert!(e.to_string().contains("roughness"), "{e}");
}

#[test]
fn rough_boundary_approaches_smooth_as_roughness_vanishes() {
    for eta in [1.3, 1.4, 1.5] {
        let smooth = Boundary::Smooth { eta };
        let mut last = f64::NAN;
        for m in [0.5, 0.2, 0.05, 0.01] {
            let rough = Boundary::Rough { eta, roughness: m };
            let a = rough.a().unwrap();
            println!(
                "eta {eta} m {m}: A rough {a:.4} smooth {:.4}",
                smooth.a().unwrap()
            );
            for mu in [1.0, 0.7, 0.3, 0.1] {
                let t = rough.rho_dt(mu).unwrap();
                assert!((0.0..=1.0).contains(&t));
                if m <= 0.01 {
                    // smooth limit: 1 - Fresnel, within Monte Carlo noise
                    assert!((t - (1.0 - fresnel(mu, eta))).abs() < 5e-3, "mu {mu}: {t}");
                }
            }
            last = a;
        }
        // The exact hemispherical internal Fresnel reflectance differs from the Egan-Hilgeman
        // polynomial Fdr by under 1 % for these eta, so A agrees within 2 %.
        let a_smooth = smooth.a().unwrap();
        assert!(
            (last - a_smooth).abs() < 0.02 * a_smooth,
            "{last} vs {a_smooth}"
        );
    }
}
