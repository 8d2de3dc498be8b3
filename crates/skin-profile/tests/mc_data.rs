//! The shipped Monte Carlo data: it is what the solver gives for the presets' current layers.
//! skin1 and skin3 are regenerated with 1/128 of the photons and compared within the error bars.

use skin_profile::mc::{solve, McConfig, McProfile, DEFAULT_SEED};
use skin_profile::mc_data::{self, shipped, RENDER_INCIDENCE, SHIPPED_PHOTONS};

/// Energy (fraction of entered photons) leaving in radial bands, with one standard error (bins
/// treated as independent).
fn bands(p: &McProfile, c: usize) -> Vec<(f64, f64)> {
    let edges = [0.0, 0.05, 0.2, 0.5, 1.0, 2.0, 4.0, 8.0, 64.0];
    edges
        .windows(2)
        .map(|b| {
            let (mut e, mut v) = (0.0, 0.0);
            for k in 0..p.r_mm.len() {
                if p.r_mm[k] >= b[0] && p.r_mm[k] < b[1] {
                    let area =
                        std::f64::consts::PI * (p.edges_mm[k + 1].powi(2) - p.edges_mm[k].powi(2));
                    e += p.r[c][k] * area;
                    v += (p.r_err[c][k] * area).powi(2);
                }
            }
            (e, v.sqrt())
        })
        .collect()
}

#[test]
fn shipped_data_is_current_and_complete() {
    let data = shipped().unwrap();
    assert_eq!(data.cache_version, mc_data::CACHE_VERSION);
    assert_eq!(data.batch, skin_profile::mc::BATCH);
    let presets = mc_data::preset_layers();
    assert_eq!(data.presets.len(), presets.len());
    for (name, layers) in presets {
        let p = data
            .presets
            .iter()
            .find(|p| p.name == name)
            .expect("every physical preset");
        assert_eq!(
            p.layers, layers,
            "{name}: the preset changed; regenerate the data (README)"
        );
        assert_eq!(p.profile.incidence, RENDER_INCIDENCE);
        assert_eq!(
            (p.profile.photons, p.profile.seed),
            (SHIPPED_PHOTONS, DEFAULT_SEED)
        );
        for c in 0..3 {
            // per photon that entered: R + T + A = 1, and 4.2e6 photons give < 0.5 % on Rd
            let sum = p.profile.rd[c] + p.profile.td[c] + p.profile.absorbed[c];
            assert!((sum - 1.0).abs() < 1e-5, "{name}: {sum}");
            assert!(p.profile.rd_err[c] < 5e-3 * p.profile.rd[c], "{name}");
            assert_eq!(p.profile.lost[c], 0);
        }
        println!(
            "{name}: Rd {:.5?} +- {:.5?} (relative {:.5?}); reflected at entry {:.4?}",
            p.profile.rd,
            p.profile.rd_err,
            std::array::from_fn::<f64, 3, _>(|c| p.profile.rd_err[c] / p.profile.rd[c]),
            p.profile.specular
        );
    }
}

#[test]
fn regenerating_a_subset_agrees_within_the_error_bars() {
    let data = shipped().unwrap();
    for name in ["skin1", "skin3"] {
        let ship = data.presets.iter().find(|p| p.name == name).unwrap();
        let cfg = McConfig::new(SHIPPED_PHOTONS / 128, RENDER_INCIDENCE);
        let mut cfg = cfg;
        cfg.seed = 12345; // independent of the shipped run
        let fresh = solve(&ship.layers, &cfg).unwrap();
        let mut worst: f64 = 0.0;
        for c in 0..3 {
            let s = (fresh.rd_err[c].powi(2) + ship.profile.rd_err[c].powi(2)).sqrt();
            let z = (fresh.rd[c] - ship.profile.rd[c]) / s;
            worst = worst.max(z.abs());
            assert!(
                z.abs() < 3.5,
                "{name} c {c}: Rd {} vs {} ({z:.2} sigma)",
                fresh.rd[c],
                ship.profile.rd[c]
            );
            for ((a, sa), (b, sb)) in bands(&fresh, c).into_iter().zip(bands(&ship.profile, c)) {
                let s = (sa * sa + sb * sb).sqrt();
                // bands the small run expects fewer than 25 photons in have no normal statistics
                if b * fresh.photons as f64 >= 25.0 {
                    let z = (a - b) / s;
                    worst = worst.max(z.abs());
                    assert!(
                        z.abs() < 3.5,
                        "{name} c {c}: band {a} vs {b} ({z:.2} sigma)"
                    );
                }
            }
        }
        println!(
            "{name}: worst deviation {worst:.2} sigma over Rd and 8 radial bands x 3 channels"
        );
    }
}
