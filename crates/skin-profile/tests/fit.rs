//! Sum-of-Gaussians fits.

// Per-channel loops read best with an explicit channel index c (as in the library).
#![allow(clippy::needless_range_loop)]

use skin_profile::fit::{fit_curves, rel_error};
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
    // the fit conserves energy: the weights sum to Rd
    for c in 0..3 {
        let sum: f64 = fit.gaussians.iter().map(|g| g.weights[c]).sum();
        assert!(
            (sum - p.rd[c]).abs() < 1e-12 * p.rd[c],
            "c={c}: {sum} vs {}",
            p.rd[c]
        );
    }
}

#[test]
fn energy_constrained_fit_beats_scaling_afterwards() {
    // Issue 13 item 12. Scaling an unconstrained fit's weights to Rd (what the renderer did) moves
    // the missing tail energy into every Gaussian; fitting under sum w = Rd does not. Measured
    // (red, % error of the weights returned): skin1 6 G: scaled 0.66, constrained 0.21; skin3 6 G:
    // 1.88 vs 0.27 (0.39 with the unconstrained fit's variances, as the issue measured);
    // skin3 4 G: 8.89 vs 1.72.
    for (name, k, constrained_max) in [("skin1", 6, 4e-3), ("skin3", 6, 5e-3), ("skin3", 4, 3e-2)] {
        let Material::Physical(layers) = material(name).unwrap() else {
            unreachable!()
        };
        let p = combine(&layers).unwrap();
        let free = fit_curves(&p.r_mm, &p.r, k).unwrap();
        let mut scaled = free.gaussians.clone();
        for c in 0..3 {
            let sum: f64 = scaled.iter().map(|g| g.weights[c]).sum();
            scaled
                .iter_mut()
                .for_each(|g| g.weights[c] *= p.rd[c] / sum);
        }
        let after = rel_error(&p.r_mm, &p.r, &scaled, 0.0);
        let fit = fit_gaussians(&p, k).unwrap();
        let same_v: Vec<f64> = free.gaussians.iter().map(|g| g.variance_mm2).collect();
        let same = fit_weights_with_variances(&p, &same_v).unwrap();
        println!(
            "{name}, {k} G (%): unconstrained {:.3?}, scaled to Rd {:.3?}, constrained {:.3?} \
             (same variances {:.3?})",
            free.rel_error.map(|e| 100.0 * e),
            after.map(|e| 100.0 * e),
            fit.rel_error.map(|e| 100.0 * e),
            same.rel_error.map(|e| 100.0 * e)
        );
        // the reported error is that of the returned weights
        let recomputed = rel_error(&p.r_mm, &p.r, &fit.gaussians, 0.0);
        for c in 0..3 {
            assert!(
                (recomputed[c] - fit.rel_error[c]).abs() < 1e-12,
                "{recomputed:?}"
            );
            let sum: f64 = fit.gaussians.iter().map(|g| g.weights[c]).sum();
            assert!((sum / p.rd[c] - 1.0).abs() < 1e-12, "{name} c={c}: {sum}");
            assert!(
                fit.rel_error[c] < constrained_max,
                "{name} c={c}: {:?}",
                fit.rel_error
            );
        }
        // the search minimises the sum over channels of squared errors: never worse than scaling
        let sq = |e: [f64; 3]| e.iter().map(|e| e * e).sum::<f64>();
        assert!(sq(fit.rel_error) <= sq(after), "{name}");
        // red is where the tail lives: the constrained fit is several times better there
        assert!(
            fit.rel_error[0] < after[0] / 3.0,
            "{name}: {:?} vs {after:?}",
            fit.rel_error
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
