//! Profile models by name, their scope, the error metric, photon beam diffusion's quadrature, and
//! diffusion theory against the transport solution where diffusion is valid.

// Per-channel loops read best with an explicit channel index c (as in the library).
#![allow(clippy::needless_range_loop)]

use skin_profile::mc::{solve, Incidence, McConfig, McLayer, McProfile};
use skin_profile::models::{compare, default_model, profile, ProfileModel};
use skin_profile::pbd::{pbd_profile, pbd_profile_with, PbdQuadrature};
use skin_profile::presets::{skin3_layers, JENSEN_MEASURED};
use skin_profile::{dipole, Error, Layer, Medium};

fn jensen(i: usize) -> Vec<Layer> {
    let (_, s, a, eta) = JENSEN_MEASURED[i];
    vec![Layer::new(Medium::new(a, s, eta).unwrap(), f64::INFINITY)]
}

#[test]
fn names_scope_and_defaults() {
    for m in ProfileModel::ALL {
        assert_eq!(ProfileModel::parse(m.name()).unwrap(), m);
    }
    assert_eq!(ProfileModel::parse("MC").unwrap(), ProfileModel::Mc);
    let e = ProfileModel::parse("diffusion").unwrap_err();
    assert!(
        matches!(e, Error::UnknownModel { .. }) && e.to_string().contains("pbd"),
        "{e}"
    );
    // half-space-only models refuse a stack and a slab, naming what to use instead
    let e = profile(ProfileModel::Pbd, &skin3_layers())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("pbd") && e.contains("3 layers") && e.contains("multipole or mc"),
        "{e}"
    );
    let mut slab = jensen(0);
    slab[0].thickness_mm = 5.0;
    let e = profile(ProfileModel::BetterDipole, &slab)
        .unwrap_err()
        .to_string();
    assert!(e.contains("slab"), "{e}");
    // defaults: the shipped Monte Carlo for presets, pbd for other half-spaces, multipole else
    assert_eq!(default_model(&jensen(0)).unwrap(), ProfileModel::Mc);
    assert_eq!(default_model(&skin3_layers()).unwrap(), ProfileModel::Mc);
    let other = vec![Layer::new(
        Medium::new([0.1; 3], [1.0; 3], 1.4).unwrap(),
        f64::INFINITY,
    )];
    assert_eq!(default_model(&other).unwrap(), ProfileModel::Pbd);
    assert_eq!(default_model(&slab).unwrap(), ProfileModel::Multipole);
}

#[test]
fn the_dipole_model_is_jensens() {
    let p = profile(ProfileModel::Dipole, &jensen(0)).unwrap().profile;
    let m = jensen(0)[0].medium;
    let rd = dipole::total_reflectance(&m);
    for c in 0..3 {
        assert!((p.rd[c] - rd[c]).abs() < 1e-12);
        for (i, &r) in p.r_mm.iter().enumerate() {
            assert!((p.r[c][i] / dipole::profile(&m, r)[c] - 1.0).abs() < 1e-9);
        }
    }
}

#[test]
fn shape_metric_bounds() {
    let layers = [McLayer::isotropic_half_space(0.9, 1.0)];
    let mc = solve(&layers, &McConfig::new(4096, Incidence::Normal)).unwrap();
    let same = compare(&mc.to_profile(), &mc);
    assert_eq!((same.total, same.shape), ([0.0; 3], [0.0; 3]));
    // all the light at the wrong radius: disjoint supports give 1
    let mut moved = mc.to_profile();
    for c in 0..3 {
        let n = moved.r[c].len();
        let energy: f64 = (0..n).map(|k| mc.r[c][k] * area(&mc, k)).sum();
        moved.r[c] = vec![0.0; n];
        moved.r[c][n - 1] = energy / area(&mc, n - 1);
    }
    let far = compare(&moved, &mc);
    for c in 0..3 {
        assert!(
            (far.shape[c] - 1.0).abs() < 1e-9 && far.total[c].abs() < 1e-12,
            "{far:?}"
        );
    }
}

fn area(p: &McProfile, k: usize) -> f64 {
    std::f64::consts::PI * (p.edges_mm[k + 1].powi(2) - p.edges_mm[k].powi(2))
}

#[test]
fn pbd_quadrature_is_converged() {
    // FAST (what pbd_profile uses) against a rule twice as fine in t and 3x in azimuth and beams.
    for i in [0] {
        let m = jensen(i)[0].medium;
        for inc in [Incidence::Normal, Incidence::Diffuse] {
            let fast = pbd_profile(&m, inc);
            let fine = pbd_profile_with(&m, inc, PbdQuadrature::FINE);
            let mut worst: f64 = 0.0;
            for c in 0..3 {
                // measured 1.4e-4 (skin1 green, normal incidence)
                assert!(
                    (fast.rd[c] / fine.rd[c] - 1.0).abs() < 4e-4,
                    "{:?} {:?}",
                    fast.rd,
                    fine.rd
                );
                for k in 0..fast.r_mm.len() {
                    if fast.r_mm[k] >= 1e-3 && fine.r[c][k] > 1e-12 * fine.r[c][1] {
                        worst = worst.max((fast.r[c][k] / fine.r[c][k] - 1.0).abs());
                    }
                }
            }
            println!(
                "{} {}: worst point {worst:.2e}",
                JENSEN_MEASURED[i].0,
                inc.name()
            );
            // measured 3.2e-2 (normal, near the 1/r core) and 6e-3 (diffuse)
            assert!(worst < 0.07, "{worst}");
        }
    }
}

/// Fraction of the entered light leaving between radii a and b (mm) on the MC bins, and its error.
fn band_mc(p: &McProfile, c: usize, a: f64, b: f64) -> (f64, f64) {
    let (mut e, mut v) = (0.0, 0.0);
    for k in 0..p.r_mm.len() {
        if p.r_mm[k] >= a && p.r_mm[k] < b {
            e += p.r[c][k] * area(p, k);
            v += (p.r_err[c][k] * area(p, k)).powi(2);
        }
    }
    (e, v.sqrt())
}

fn band(f: impl Fn(f64) -> f64, mc: &McProfile, a: f64, b: f64) -> f64 {
    (0..mc.r_mm.len())
        .filter(|&k| mc.r_mm[k] >= a && mc.r_mm[k] < b)
        .map(|k| f(mc.r_mm[k]) * area(mc, k))
        .sum()
}

#[test]
fn diffusion_converges_to_transport_far_from_the_source_at_high_albedo() {
    // alpha' = 0.998, normal incidence (the dipole's source sits on the axis), index-matched and
    // eta 1.4: 10 to 40 transport mean free paths from the source the diffusion models carry the
    // light the transport solution carries; within half a mean free path the dipole misses the
    // single-scattering core (-46 % and -64 %). Measured (400k photons; sigma_MC 0.6 to 1.2 %):
    // matched: 10-20 mm dipole +3.3 %, pbd -0.1 %; 20-40 mm dipole +0.2 %, pbd -1.1 %;
    // eta 1.4:  10-20 mm dipole +1.8 %, pbd +0.6 %; 20-40 mm dipole +3.7 %, pbd -1.0 %.
    let sa = 0.002;
    for eta in [1.0, 1.4] {
        let m = Medium::new([sa; 3], [1.0; 3], eta).unwrap();
        let layer = McLayer {
            sigma_a: [sa; 3],
            sigma_s: [1.0; 3],
            g: [0.0; 3],
            eta,
            thickness_mm: f64::INFINITY,
            roughness: None,
        };
        let mc = solve(&[layer], &McConfig::new(1 << 17, Incidence::Normal)).unwrap();
        let pbd = pbd_profile(&m, Incidence::Normal);
        for (a, b) in [(10.0, 20.0), (20.0, 40.0), (0.0, 0.5)] {
            let (e, s) = band_mc(&mc, 0, a, b);
            let dip = band(|r| dipole::profile(&m, r)[0], &mc, a, b);
            let k0 = mc.r_mm.iter().position(|&r| r >= a).unwrap();
            let p: f64 = (k0..mc.r_mm.len())
                .filter(|&k| mc.r_mm[k] < b)
                .map(|k| pbd.r[0][k] * area(&mc, k))
                .sum();
            let (rd, rp) = (dip / e - 1.0, p / e - 1.0);
            println!(
                "eta {eta}, {a}..{b} mm: MC {e:.4e} +- {:.1} %; dipole {:+.1} %, pbd {:+.1} %",
                100.0 * s / e,
                100.0 * rd,
                100.0 * rp
            );
            if a >= 10.0 {
                assert!(
                    rd.abs() < 3.0 * s / e + 0.05,
                    "dipole eta {eta} {a}..{b}: {rd}"
                );
                assert!(
                    rp.abs() < 3.0 * s / e + 0.02,
                    "pbd eta {eta} {a}..{b}: {rp}"
                );
            } else {
                assert!(
                    rd < -0.3,
                    "near the source the dipole misses the core: {rd}"
                );
                assert!(rp.abs() < 0.15, "pbd near the source: {rp}");
            }
        }
    }
}

#[test]
fn rough_boundaries_overstate_rd_in_the_single_bounce_model() {
    // Issue 13 item 14. Donner & Jensen's rough boundary (Cook-Torrance, single bounce, V-cavity
    // shadowing) loses the light that a microfacet shadows or sends back into the surface, so
    // less is reflected back inside, A falls and the diffusion Rd rises with roughness. The
    // transport solve's rough interface keeps every photon (a microsurface random walk, see
    // skin_profile::mc) and changes Rd far less.
    let smooth = jensen(0);
    let mut rows = Vec::new();
    for m in [0.3, 0.5] {
        let mut rough = smooth.clone();
        rough[0].roughness = Some(m);
        let d_smooth = profile(ProfileModel::Dipole, &smooth).unwrap().profile.rd;
        let d_rough = profile(ProfileModel::Dipole, &rough).unwrap().profile.rd;
        let stack = |l: &[Layer]| -> Vec<McLayer> { l.iter().map(McLayer::from_layer).collect() };
        let cfg = McConfig::new(65_536, Incidence::Diffuse);
        let mc_smooth = solve(&stack(&smooth), &cfg).unwrap();
        let mc_rough = solve(&stack(&rough), &cfg).unwrap();
        let dj: [f64; 3] = std::array::from_fn(|c| d_rough[c] / d_smooth[c] - 1.0);
        let tr: [f64; 3] = std::array::from_fn(|c| mc_rough.rd[c] / mc_smooth.rd[c] - 1.0);
        let vs: [f64; 3] = std::array::from_fn(|c| d_rough[c] / mc_rough.rd[c] - 1.0);
        println!(
            "skin1, m = {m}: Rd rough / smooth - 1: single-bounce diffusion {:+.2?} %, transport {:+.2?} % \
             (+- {:.2} %); diffusion rough vs transport rough {:+.2?} %",
            dj.map(|x| 100.0 * x),
            tr.map(|x| 100.0 * x),
            100.0 * (2f64).sqrt() * mc_rough.rd_err[0] / mc_rough.rd[0],
            vs.map(|x| 100.0 * x)
        );
        rows.push((m, dj, tr));
    }
    // the issue measured +4 % (m 0.3) and +9 % (m 0.5) in red for the single-bounce model
    let (dj3, dj5) = (rows[0].1[0], rows[1].1[0]);
    assert!(
        (dj3 - 0.044).abs() < 0.01 && (dj5 - 0.091).abs() < 0.015,
        "{dj3} {dj5}"
    );
    // The transport solve rises too (rough interfaces let more light out at grazing angles), by
    // measured +3.2/+2.7/+5.6 % (m 0.3) and +7.1/+8.7/+13.4 % (m 0.5), +-0.8 to 1 %: the
    // single-bounce model is off by up to 8 points, in blue most, and in either direction.
    for (m, dj, tr) in &rows {
        assert!(tr[0] > 0.0 && tr[2] > 0.0, "m {m}: {tr:?}");
        assert!(
            (tr[2] - dj[2]).abs() > 0.025,
            "m {m}: blue {} vs {}",
            tr[2],
            dj[2]
        );
    }
}
