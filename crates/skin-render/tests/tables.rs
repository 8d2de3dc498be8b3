//! Specular lookup tables against closed forms and an independent quadrature.

use skin_render::tables::*;
use std::f64::consts::PI;

/// int PH(h) (N.h) dw_h over the hemisphere on a fine midpoint grid in theta. The book's PH has no
/// 1/pi, and the substitution s = tan^2 a turns the integral into pi int e^(-s/m^2)/m^2 ds = pi exactly.
fn ph_cos_integral(m: f64) -> f64 {
    let n = 200_000;
    let dt = 0.5 * PI / n as f64;
    (0..n)
        .map(|i| {
            let t = (i as f64 + 0.5) * dt;
            2.0 * PI * beckmann_ph(t.cos(), m) * t.cos() * t.sin() * dt
        })
        .sum()
}

#[test]
fn beckmann_integrates_to_pi() {
    for m in [0.2, 0.35, 0.6, 1.0] {
        let i = ph_cos_integral(m);
        assert!(
            (i / PI - 1.0).abs() < 1e-3,
            "m = {m}: int PH cos = {i}, expected pi"
        );
    }
}

#[test]
fn beckmann_values_and_table() {
    // Hand-computed: PH(1, 0.3) = 1 / 0.09; PH(cos 30deg, 0.3) = e^(-(1/3)/0.09) / (0.09 * 0.5625).
    assert!((beckmann_ph(1.0, 0.3) - 11.111111).abs() < 1e-5);
    assert!((beckmann_ph(30f64.to_radians().cos(), 0.3) - 0.486561).abs() < 1e-5);
    let t = beckmann_table(32, 16).unwrap();
    assert_eq!((t.width, t.height, t.data.len()), (32, 16, 512));
    // Texels sit on both ends: texel (i, j) holds 0.5 PH^0.1 at N.H = i / 31, m = j / 15.
    let (i, j) = (20u32, 9u32);
    let (x, m) = (i as f64 / 31.0, j as f64 / 15.0);
    let decoded = decode_beckmann(t.at(i, j)) as f64;
    assert!(
        (decoded / beckmann_ph(x, m) - 1.0).abs() < 1e-5,
        "{decoded}"
    );
    assert!(
        (t.at(31, 15) as f64 - 0.5).abs() < 1e-7,
        "PH(1, 1) = 1 stores 0.5"
    );
    assert!(t.data.iter().all(|v| v.is_finite() && *v >= 0.0));
    assert_eq!(t.to_f16_bytes().len(), 1024);
    assert!(beckmann_table(1, 16).is_err() && beckmann_table(32, 5000).is_err());
}

#[test]
fn specular_albedo_mirror_limit() {
    // As m -> 0 the lobe becomes a mirror: int f (N.V) dw = pi F(N.L) (the book's PH lacks 1/pi).
    for x in [1.0, 0.7, 0.4] {
        let got = specular_albedo(x, 0.01, SKIN_F0, 64, 128);
        let want = PI * schlick(x, SKIN_F0);
        assert!(
            (got / want - 1.0).abs() < 1e-3,
            "N.L = {x}: {got} vs {want}"
        );
    }
}

#[test]
fn specular_albedo_matches_brute_force_hemisphere() {
    // Independent check: a plain midpoint grid over the outgoing hemisphere (theta_v, phi_v).
    for (x, m) in [(0.7, 0.5), (0.3, 0.3), (1.0, 0.8)] {
        let l = [(1.0f64 - x * x).sqrt(), 0.0, x];
        let (nt, np) = (1500, 1500);
        let mut sum = 0.0;
        for it in 0..nt {
            let th = (it as f64 + 0.5) * 0.5 * PI / nt as f64;
            for ip in 0..np {
                let ph = (ip as f64 + 0.5) * 2.0 * PI / np as f64;
                let v = [th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()];
                sum += ks_specular_brdf(l, v, m, SKIN_F0) * th.cos() * th.sin();
            }
        }
        let brute = sum * (0.5 * PI / nt as f64) * (2.0 * PI / np as f64);
        let fast = specular_albedo(x, m, SKIN_F0, 64, 128);
        assert!(
            (fast / brute - 1.0).abs() < 1e-3,
            "N.L = {x}, m = {m}: importance grid {fast} vs brute force {brute}"
        );
    }
}

#[test]
fn rho_dt_table_in_unit_range_and_consistent() {
    let t = rho_dt_table(16).unwrap();
    // With rho_s = 1 and the book's PH (no 1/pi) the specular albedo reaches pi F at grazing angles,
    // so rho_dt = 1 - int f cos lies in [1 - pi, 1]; with skin's rho_s = 0.18 the diffuse
    // transmission 1 - rho_s (1 - rho_dt) must lie in [0, 1] everywhere.
    assert!(
        t.data.iter().all(|v| (1.0 - PI as f32..=1.0).contains(v)),
        "rho_dt outside [1 - pi, 1]"
    );
    for j in 0..16 {
        for i in 0..16 {
            let d = 1.0 - 0.18 * (1.0 - t.at(i, j));
            assert!((0.0..=1.0).contains(&d), "transmission {d} at ({i}, {j})");
        }
    }
    let (i, j) = (15u32, 4u32);
    let want = 1.0 - specular_albedo(i as f64 / 15.0, j as f64 / 15.0, SKIN_F0, 64, 128);
    assert!((t.at(i, j) as f64 - want).abs() < 1e-6);
    // Normal incidence on a mirror (m = 0, the first row): 1 - pi F0 exactly.
    assert!((t.at(15, 0) as f64 - (1.0 - PI * SKIN_F0)).abs() < 1e-6);
    // Any rho_s up to 1 (the head scan's 0.72 under its specular map): the factor never goes
    // negative, though the lobe's albedo (pi F at grazing) exceeds 1 / rho_s there.
    assert!(t.data.iter().any(|v| 1.0 - 0.72 * (1.0 - v) < 0.0));
    for k in 0..=64 {
        let x = k as f32 / 64.0;
        assert!(diffuse_transmission(&t, x, 0.3, 1.0) >= 0.0, "N.V = {x}");
    }
    // Diffuse transmission with rho_s = 0.18: 1 - 0.18 (1 - rho_dt), looked up at the texel.
    let d = diffuse_transmission(&t, 1.0, 0.0, 0.18);
    assert!((d - (1.0 - 0.18 * (1.0 - t.at(15, 0)))).abs() < 1e-6);
}

#[test]
fn bilinear_sample_reproduces_linear_data() {
    let t = Table2D {
        width: 4,
        height: 3,
        data: (0..12)
            .map(|k| (k % 4) as f32 + 10.0 * (k / 4) as f32)
            .collect(),
    };
    // value(i, j) = i + 10 j, texel centres at (i + 0.5)/4, (j + 0.5)/3.
    let v = t.sample(1.25 / 4.0 + 0.125, 1.5 / 3.0);
    assert!((v - (1.25 + 10.0)).abs() < 1e-5, "{v}");
    // lookup(x, m) reads value x (m) at texel x * 3 (m * 2): both ends exact, linear between.
    for (x, m, want) in [(0.0, 0.0, 0.0), (1.0, 1.0, 23.0), (0.5, 0.25, 1.5 + 5.0)] {
        let got = t.lookup(x, m);
        assert!(
            (got - want).abs() < 1e-5,
            "lookup({x}, {m}) = {got}, want {want}"
        );
    }
}

/// The f16 copy the device holds keeps rho_dt within half an f16 ulp of its largest magnitude
/// (|rho_dt| < 4, so 2^-10 = 9.8e-4), and the energy factor 1 - rho_s (1 - rho_dt) within
/// rho_s times that (1.8e-4 for skin's rho_s = 0.18).
#[test]
fn rho_dt_table_survives_f16() {
    let t = rho_dt_table(RHO_DT_SIZE).unwrap();
    let h = t.rounded_to_f16();
    let worst = t
        .data
        .iter()
        .zip(&h.data)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    eprintln!("rho_dt: max |f32 - f16| = {worst:.2e}");
    assert!(worst <= 2f32.powi(-10), "{worst}");
}

/// Worst relative error of the Beckmann lookup (as the final pass reads it: f16 texels, bilinear
/// at `table_coord`, decoded) against the analytic PH over the peak N.H in [0.996, 1] and
/// m in [0.1, 1], with where it occurs.
fn peak_error(t: &Table2D) -> (f64, f64, f64) {
    let h = t.rounded_to_f16();
    let mut worst = (0.0f64, 0.0, 0.0);
    for mi in 0..=180 {
        let m = 0.1 + 0.005 * mi as f64;
        for k in 0..=200 {
            let x = 0.996 + 0.004 * k as f64 / 200.0;
            let got = decode_beckmann(h.lookup(x as f32, m as f32)) as f64;
            let e = (got / beckmann_ph(x, m) - 1.0).abs();
            if e > worst.0 {
                worst = (e, x, m);
            }
        }
    }
    worst
}

/// Issue 13 item 19: the table the renderer uploads keeps the specular peak within 1 % down to
/// m = 0.1. Before (128^2 of plain PH, texel centres at (i + 0.5) / N) it was 54 % low at
/// N.H = 1, m = 0.1.
#[test]
fn beckmann_peak_within_one_percent_down_to_m_0_1() {
    let table = beckmann_table(BECKMANN_WIDTH, BECKMANN_HEIGHT).unwrap();
    let (e, x, m) = peak_error(&table);
    eprintln!(
        "beckmann {BECKMANN_WIDTH}x{BECKMANN_HEIGHT}: worst peak error {:.3} % at N.H = {x:.5}, m = {m:.3}",
        100.0 * e
    );
    // For the record: the old size misses even with the encoding, and at 512 texels along N.H
    // the f16 rounding (half an ulp is 2^-11 of the stored value, 10x that once decoded) is all
    // that is left.
    for (w, h) in [(128, 128), (256, 128), (1024, 256)] {
        let (e2, x2, m2) = peak_error(&beckmann_table(w, h).unwrap());
        eprintln!(
            "beckmann {w}x{h}: worst peak error {:.3} % at N.H = {x2:.5}, m = {m2:.3}",
            100.0 * e2
        );
    }
    assert!(e < 0.01, "peak error {e} at N.H = {x}, m = {m}");
}
