//! Light through thin regions: T(r; d) tabulated over thickness and fitted onto a material's own
//! Gaussian variances, against the multipole's exact totals and the slab law.

// Per-channel loops read best with an explicit channel index c (as in the library).
#![allow(clippy::needless_range_loop)]

use skin_profile::presets::{deon_skin, skin3_layers, JENSEN_MEASURED};
use skin_profile::transmission::{
    slab_layers, transmission_table, TransmissionSource, TransmissionTable,
};
use skin_profile::{Boundary, Layer, Medium, Slab};

fn skin2() -> Vec<Layer> {
    let (_, s, a, eta) = JENSEN_MEASURED[1];
    vec![Layer::new(Medium::new(a, s, eta).unwrap(), f64::INFINITY)]
}

fn deon_variances() -> Vec<f64> {
    deon_skin().iter().map(|g| g.variance_mm2).collect()
}

fn print(label: &str, t: &TransmissionTable) {
    for (j, d) in t.thickness_mm.iter().enumerate() {
        println!(
            "{label} d = {d} mm: T_total {:.4?}, fit error {:.2?} %",
            t.total[j],
            t.fit_error[j].map(|e| 100.0 * e)
        );
    }
}

#[test]
fn multipole_table_keeps_the_slab_totals() {
    let layers = skin2();
    let d = [2.0, 3.0, 4.0, 6.0];
    let t = transmission_table(
        &layers,
        &deon_variances(),
        &d,
        TransmissionSource::Multipole,
    )
    .unwrap();
    print("skin2 multipole", &t);
    let m = layers[0].medium;
    for (j, &dj) in d.iter().enumerate() {
        let eta = m.eta;
        let slab = Slab::new(m, dj, Boundary::Smooth { eta }, Boundary::Smooth { eta }).unwrap();
        let td = slab.totals().1;
        for c in 0..3 {
            assert_eq!(
                t.total[j][c], td[c],
                "T_total is the multipole's exact total"
            );
            let sum: f64 = t.weights[j].iter().map(|w| w[c]).sum();
            assert!(
                (sum / td[c] - 1.0).abs() < 1e-12,
                "d {dj} c {c}: {sum} vs {}",
                td[c]
            );
            assert!(t.weights[j].iter().all(|w| w[c] >= 0.0));
        }
    }
    // The error is that of the returned weights, and it grows with d: T(r) widens beyond the
    // widest Gaussian of d'Eon's table (sigma 2.7 mm). Measured (R, G, B): 2 mm 0.7, 0.5, 0.7 %;
    // 3 mm 3.9, 1.3, 1.2 %; 4 mm 10.6, 2.8, 4.0 %; 6 mm 48, 6.3, 5.2 %.
    let v = deon_variances();
    for j in 0..d.len() {
        let p = skin_profile::transmission::slab_transmittance(
            &layers,
            d[j],
            TransmissionSource::Multipole,
        )
        .unwrap();
        let g: Vec<skin_profile::Gaussian> = v
            .iter()
            .zip(&t.weights[j])
            .map(|(&variance_mm2, &weights)| skin_profile::Gaussian {
                variance_mm2,
                weights,
            })
            .collect();
        let e = skin_profile::fit::rel_error(&p.r_mm, &p.t, &g, 0.0);
        for c in 0..3 {
            assert!(
                (e[c] - t.fit_error[j][c]).abs() < 1e-12,
                "{e:?} vs {:?}",
                t.fit_error[j]
            );
        }
    }
    assert!(
        t.fit_error[0].iter().all(|e| *e < 0.015),
        "{:?}",
        t.fit_error[0]
    );
    assert!(
        t.fit_error.windows(2).all(|w| w[1][0] > w[0][0]),
        "red error grows with d"
    );
}

#[test]
fn totals_follow_the_slab_law_not_the_semi_infinite_profile() {
    // Deep in a thick slab the diffuse light decays like e^(-sigma_tr d): the ratio of T_total
    // between 4 and 6 mm is e^(-2 sigma_tr) to within the boundary terms. The translucent shadow
    // map's model, the semi-infinite profile at distance d (sum w_i e^(-d^2 / 2 v_i) with the
    // Gaussians fitted to R), decays like a Gaussian in d instead.
    let layers = skin2();
    let m = layers[0].medium;
    let t = transmission_table(
        &layers,
        &deon_variances(),
        &[4.0, 6.0],
        TransmissionSource::Multipole,
    )
    .unwrap();
    let r = skin_profile::combine(&layers).unwrap();
    let fit = skin_profile::fit_gaussians(&r, 6).unwrap();
    let tsm = |d: f64, c: usize| -> f64 {
        fit.gaussians
            .iter()
            .map(|g| g.weights[c] * (-d * d / (2.0 * g.variance_mm2)).exp())
            .sum()
    };
    for c in 0..3 {
        let slab_ratio = t.total[1][c] / t.total[0][c];
        let law = (-2.0 * m.channel(c).sigma_tr).exp();
        let tsm_ratio = tsm(6.0, c) / tsm(4.0, c);
        println!(
            "channel {c}: T(6)/T(4) = {slab_ratio:.4e}, e^(-2 sigma_tr) = {law:.4e}, TSM model {tsm_ratio:.4e}"
        );
        // measured 3.0 % off the asymptote in red (1/sigma_tr = 4.8 mm: not yet deep), the TSM
        // model 20 % (red) and more in green and blue
        assert!(
            (slab_ratio / law - 1.0).abs() < 0.06,
            "c {c}: {slab_ratio} vs {law}"
        );
        assert!(
            (tsm_ratio / law - 1.0).abs() > 0.15,
            "c {c}: the TSM model is not the slab law"
        );
    }
}

#[test]
fn interpolation_between_thicknesses() {
    let layers = skin2();
    let t = transmission_table(
        &layers,
        &deon_variances(),
        &[2.0, 3.0, 4.0],
        TransmissionSource::Multipole,
    )
    .unwrap();
    let (w, tot) = t.at(3.0);
    for c in 0..3 {
        assert!((tot[c] / t.total[1][c] - 1.0).abs() < 1e-14);
        for i in 0..w.len() {
            assert!((w[i][c] - t.weights[1][i][c]).abs() < 1e-15);
        }
        // ln T linear in d: halfway is the geometric mean
        let (_, mid) = t.at(2.5);
        let geo = (t.total[0][c] * t.total[1][c]).sqrt();
        assert!((mid[c] / geo - 1.0).abs() < 1e-12);
    }
    // the weights at any d sum to the interpolated total
    let (w, tot) = t.at(3.7);
    for c in 0..3 {
        let s: f64 = w.iter().map(|w| w[c]).sum();
        assert!((s / tot[c] - 1.0).abs() < 1e-12);
    }
    // out of range: clamped
    let (_, far) = t.at(10.0);
    for c in 0..3 {
        assert!((far[c] / t.total[2][c] - 1.0).abs() < 1e-14);
    }
}

#[test]
fn monte_carlo_table_covers_thin_slabs() {
    // skin1's red mean free path is 1.3 mm: a 1 mm slab is outside the multipole model, inside the
    // Monte Carlo's. Its totals are the solver's; the weights still sum to them.
    let (_, s, a, eta) = JENSEN_MEASURED[0];
    let layers = vec![Layer::new(Medium::new(a, s, eta).unwrap(), f64::INFINITY)];
    let src = TransmissionSource::Mc { photons: 16_384 };
    assert!(transmission_table(
        &layers,
        &deon_variances(),
        &[1.0],
        TransmissionSource::Multipole
    )
    .is_err());
    let t = transmission_table(&layers, &deon_variances(), &[1.0, 2.0], src).unwrap();
    print("skin1 mc", &t);
    for j in 0..2 {
        for c in 0..3 {
            let sum: f64 = t.weights[j].iter().map(|w| w[c]).sum();
            assert!((sum / t.total[j][c] - 1.0).abs() < 1e-12);
        }
    }
    // thinner transmits more, red more than blue
    for c in 0..3 {
        assert!(t.total[0][c] > t.total[1][c]);
    }
    assert!(t.total[1][0] > t.total[1][2]);
}

#[test]
fn layered_material_makes_a_mirrored_slab() {
    let skin3 = skin3_layers();
    let slab = slab_layers(&skin3, 3.0).unwrap();
    let thick: Vec<f64> = slab.iter().map(|l| l.thickness_mm).collect();
    assert_eq!(thick.len(), 5);
    assert!((thick.iter().sum::<f64>() - 3.0).abs() < 1e-12, "{thick:?}");
    assert_eq!(
        (thick[0], thick[1], thick[3], thick[4]),
        (0.25, 0.5, 0.5, 0.25)
    );
    assert_eq!(slab[0].medium, slab[4].medium);
    let e = slab_layers(&skin3, 1.5).unwrap_err().to_string();
    assert!(e.contains("twice"), "{e}");
    let t = transmission_table(
        &skin3,
        &deon_variances(),
        &[2.0, 4.0],
        TransmissionSource::Multipole,
    )
    .unwrap();
    print("skin3 multipole", &t);
    for c in 0..3 {
        assert!(t.total[0][c] > t.total[1][c] && t.total[1][c] > 0.0);
    }
}
