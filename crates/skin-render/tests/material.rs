//! Material resolution against published numbers (REFERENCE.md sections 1 and 2).

use skin_render::material::*;
use std::time::Instant;

fn desc(profile: ProfileSource) -> MaterialDesc {
    MaterialDesc {
        profile,
        albedo: AlbedoSource::Constant([1.0; 3]),
        normal_map: None,
        specular_map: None,
        rho_s: 0.18,
        roughness: 0.3,
        mix: 0.5,
    }
}

#[test]
fn deon_skin_table_and_blur_chain() {
    let m = resolve(&desc(ProfileSource::DeonSkin)).unwrap();
    assert_eq!(m.gaussians.len(), 6);
    assert_eq!(m.gaussians[0], (0.0064, [0.233, 0.455, 0.649]));
    assert_eq!(m.gaussians[5], (7.41, [0.078, 0.0, 0.0]));
    // The published weights sum to 1 per channel.
    for c in 0..3 {
        assert!((m.rd[c] - 1.0).abs() < 1e-5, "rd {:?}", m.rd);
    }
    // REFERENCE.md section 2: per-pass sigma sqrt(v_i - v_(i-1)) = 0.2049, 0.3723, 0.6164, 1.1929, 2.3281 mm.
    let sigmas: Vec<f32> = m.blur_increments().iter().map(|v| v.sqrt()).collect();
    for (got, want) in sigmas.iter().zip([0.2049, 0.3723, 0.6164, 1.1929, 2.3281]) {
        assert!((got - want).abs() < 1e-4, "{sigmas:?}");
    }
    assert_eq!(m.fit_rel_error, None);
}

#[test]
fn jensen_presets_fit_with_closed_form_rd() {
    // REFERENCE.md section 1, "Rd from the closed form".
    for (name, rd) in [
        ("skin1", [0.436, 0.227, 0.131]),
        ("marble", [0.830, 0.791, 0.753]),
    ] {
        let t = Instant::now();
        let m = resolve(&desc(ProfileSource::Preset {
            name: name.into(),
            gaussian_count: 4,
        }))
        .unwrap();
        eprintln!(
            "{name}: 4-Gaussian fit in {:?}, rel error {:?}",
            t.elapsed(),
            m.fit_rel_error
        );
        assert_eq!(m.gaussians.len(), 4);
        for c in 0..3 {
            assert!(
                (m.rd[c] - rd[c]).abs() < 1.5e-3,
                "{name} rd {:?} vs {rd:?}",
                m.rd
            );
        }
        let sum: Vec<f32> = (0..3)
            .map(|c| m.gaussians.iter().map(|g| g.1[c]).sum())
            .collect();
        assert_eq!(sum, m.rd.to_vec());
        assert!(
            m.gaussians.windows(2).all(|w| w[0].0 < w[1].0),
            "not sorted"
        );
        let err = m.fit_rel_error.unwrap();
        assert!(err.iter().all(|e| *e < 0.2), "fit error {err:?}");
    }
}

#[test]
fn physical_parameters_match_the_preset() {
    // Skin2's measured coefficients entered by hand give the preset's result.
    let by_hand = resolve(&desc(ProfileSource::Physical {
        sigma_a: [0.013, 0.070, 0.145],
        sigma_s_prime: [1.09, 1.59, 1.79],
        eta: 1.3,
        gaussian_count: 3,
    }))
    .unwrap();
    for (c, want) in [0.623f32, 0.433, 0.344].iter().enumerate() {
        assert!((by_hand.rd[c] - want).abs() < 1.5e-3, "{:?}", by_hand.rd);
    }
    let preset = resolve(&desc(ProfileSource::Preset {
        name: "skin2".into(),
        gaussian_count: 3,
    }))
    .unwrap();
    // (The scene's coefficients are f32, the preset's f64: equal to 1e-5 relative.)
    for (a, b) in by_hand.gaussians.iter().zip(&preset.gaussians) {
        assert!((a.0 / b.0 - 1.0).abs() < 1e-5, "{a:?} vs {b:?}");
        for c in 0..3 {
            assert!(
                (a.1[c] - b.1[c]).abs() < 1e-5 * b.1[c].max(1e-3),
                "{a:?} vs {b:?}"
            );
        }
    }
    let bad = resolve(&desc(ProfileSource::Physical {
        sigma_a: [0.0; 3],
        sigma_s_prime: [0.0, 1.0, 1.0],
        eta: 1.3,
        gaussian_count: 3,
    }));
    assert!(bad.unwrap_err().to_string().contains("sigma"));
}

#[test]
fn user_tables_are_sorted_and_validated() {
    let m = resolve(&desc(ProfileSource::Table(vec![
        (2.0, [0.5, 0.25, 0.0]),
        (0.5, [0.25, 0.5, 1.0]),
    ])))
    .unwrap();
    assert_eq!(
        m.gaussians,
        vec![(0.5, [0.25, 0.5, 1.0]), (2.0, [0.5, 0.25, 0.0])]
    );
    assert_eq!(m.rd, [0.75, 0.75, 1.0]);
    assert_eq!(m.blur_increments(), vec![1.5]);
    let dup = resolve(&desc(ProfileSource::Table(vec![
        (1.0, [0.5; 3]),
        (1.0, [0.5; 3]),
    ])));
    assert!(dup.unwrap_err().to_string().contains("distinct"));
    let nan = resolve(&desc(ProfileSource::Table(vec![
        (1.0, [f32::NAN; 3]),
        (2.0, [0.5; 3]),
    ])));
    assert!(nan.unwrap_err().to_string().contains("weights"));
    assert!(is_known_preset("Skin1") && !is_known_preset("jade"));
}

#[test]
fn procedural_albedo_is_deterministic_skin_coloured() {
    let a = procedural_skin_albedo(256).unwrap();
    assert_eq!(
        (a.width, a.height, a.rgba8.len(), a.srgb),
        (256, 256, 256 * 256 * 4, true)
    );
    assert_eq!(a, procedural_skin_albedo(256).unwrap());
    // Mean linear colour within 6 % of the base (0.60, 0.38, 0.30), with visible variation.
    let decode = |c: u8| skin_io::srgb8_to_linear(c) as f64;
    let n = (a.width * a.height) as f64;
    for (ch, base) in [0.60, 0.38, 0.30].iter().enumerate() {
        let vals: Vec<f64> = a.rgba8.chunks_exact(4).map(|p| decode(p[ch])).collect();
        let mean = vals.iter().sum::<f64>() / n;
        let sd = (vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
        assert!(
            (mean / base - 1.0).abs() < 0.06,
            "channel {ch}: mean {mean}"
        );
        assert!(sd > 0.005, "channel {ch}: no variation");
    }
    assert!(procedural_skin_albedo(2).is_err());
}
