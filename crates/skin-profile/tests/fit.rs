//! Sum-of-Gaussians fits.

// Per-channel loops read best with an explicit channel index c (as in the library).
#![allow(clippy::needless_range_loop)]

use skin_profile::presets::{deon_skin, DEON_SKIN};
use skin_profile::{
    combine, fit_gaussians, fit_weights_with_variances, material, Error, Material, Profile,
};
use std::time::Instant;

fn skin1() -> Profile {
    match material("skin1").unwrap() {
        Material::Physical(layers) => combine(&layers).unwrap(),
        Material::Gaussians(_) => unreachable!("skin1 is physical"),
    }
}

#[test]
fn six_gaussian_fit_of_skin1_is_within_one_percent() {
    let p = skin1();
    let t0 = Instant::now();
    let fit = fit_gaussians(&p, 6).unwrap();
    let dt = t0.elapsed().as_secs_f64();
    println!("skin1, 6 Gaussians in {dt:.3} s: error {:?}", fit.rel_error);
    for g in &fit.gaussians {
        println!("  v = {:9.5} mm^2  w = {:?}", g.variance_mm2, g.weights);
        assert!(g.weights.iter().all(|w| *w >= 0.0));
    }
    assert_eq!(fit.gaussians.len(), 6);
    for c in 0..3 {
        assert!(fit.rel_error[c] < 0.01, "channel {c}: {}", fit.rel_error[c]);
    }
    // weights sum to about Rd (the fit conserves energy to within its error)
    for c in 0..3 {
        let sum: f64 = fit.gaussians.iter().map(|g| g.weights[c]).sum();
        assert!(
            (sum - p.rd[c]).abs() < 0.02 * p.rd[c],
            "c={c}: {sum} vs {}",
            p.rd[c]
        );
    }
}

#[test]
fn refitting_the_published_table_returns_its_weights() {
    let table = deon_skin();
    let p = Profile::from_gaussians(&table);
    let v: Vec<f64> = DEON_SKIN.iter().map(|g| g.0).collect();
    let fit = fit_weights_with_variances(&p, &v).unwrap();
    for (g, (var, w)) in fit.gaussians.iter().zip(DEON_SKIN) {
        assert_eq!(g.variance_mm2, var);
        for c in 0..3 {
            assert!(
                (g.weights[c] - w[c]).abs() < 1e-3,
                "v={var} c={c}: {} vs {}",
                g.weights[c],
                w[c]
            );
        }
    }
    assert!(
        fit.rel_error.iter().all(|e| *e < 1e-6),
        "{:?}",
        fit.rel_error
    );
}

#[test]
fn error_falls_as_the_count_grows() {
    let p = skin1();
    println!(" k   err R      err G      err B      time");
    let mut last = [f64::INFINITY; 3];
    for k in 2..=8 {
        let t0 = Instant::now();
        let fit = fit_gaussians(&p, k).unwrap();
        let e = fit.rel_error;
        println!(
            "{k:2}   {:.3e}  {:.3e}  {:.3e}  {:.3} s",
            e[0],
            e[1],
            e[2],
            t0.elapsed().as_secs_f64()
        );
        for c in 0..3 {
            assert!(
                e[c] <= last[c] * (1.0 + 1e-9),
                "k={k} channel {c}: {} > {}",
                e[c],
                last[c]
            );
        }
        last = e;
    }
}

#[test]
fn bad_counts_and_variances_are_typed_errors() {
    let p = skin1();
    for k in [0, 17] {
        let e = fit_gaussians(&p, k).unwrap_err();
        assert!(matches!(e, Error::BadGaussianCount(_)));
        assert!(e.to_string().contains("gaussians"), "{e}");
    }
    let e = fit_weights_with_variances(&p, &[0.1, -1.0]).unwrap_err();
    assert!(e.to_string().contains("variance"), "{e}");
}

#[test]
fn fit_is_deterministic() {
    let p = skin1();
    assert_eq!(fit_gaussians(&p, 4).unwrap(), fit_gaussians(&p, 4).unwrap());
}
