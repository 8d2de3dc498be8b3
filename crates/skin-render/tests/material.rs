//! Material resolution against published numbers (REFERENCE.md sections 1 and 2).

use skin_profile::models::ProfileModel;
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
        profile_model: None,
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

fn with_model(profile: ProfileSource, model: Option<ProfileModel>) -> MaterialDesc {
    MaterialDesc {
        profile_model: model,
        ..desc(profile)
    }
}

fn preset(name: &str, gaussian_count: usize) -> ProfileSource {
    ProfileSource::Preset {
        name: name.into(),
        gaussian_count,
    }
}

#[test]
fn jensen_presets_fit_with_closed_form_rd() {
    // REFERENCE.md section 1, "Rd from the closed form": the dipole model's weights sum to it.
    // Measured fit errors (4 Gaussians, energy-constrained): skin1 1.7 %, 1.0 %, 1.1 %; marble
    // 2.1 %, 1.6 %, 1.5 %.
    for (name, rd, max_err) in [
        ("skin1", [0.436, 0.227, 0.131], 0.035),
        ("marble", [0.830, 0.791, 0.753], 0.045),
    ] {
        let t = Instant::now();
        let m = resolve(&with_model(preset(name, 4), Some(ProfileModel::Dipole))).unwrap();
        eprintln!(
            "{name}: 4-Gaussian dipole fit in {:?}, rel error {:?}",
            t.elapsed(),
            m.fit_rel_error
        );
        assert_eq!(m.gaussians.len(), 4);
        assert_eq!(m.profile_model, Some("dipole"));
        for c in 0..3 {
            assert!(
                (m.rd[c] - rd[c]).abs() < 6e-4,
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
        assert!(err.iter().all(|e| *e < max_err), "fit error {err:?}");
    }
}

#[test]
fn fitted_weights_report_their_own_error() {
    // Issue 13 item 12: the renderer scaled the fitted weights to Rd after the fit and reported the
    // error from before; for skin3 (6 Gaussians) red it said 0.24 % while its weights were 1.88 %
    // off. Now the weights come from an energy-constrained fit and the error is recomputed from
    // the f32 weights the renderer gets.
    let m = resolve(&with_model(
        preset("skin3", 6),
        Some(ProfileModel::Multipole),
    ))
    .unwrap();
    let profile = skin_profile::combine(&skin_profile::presets::skin3_layers()).unwrap();
    let used: Vec<skin_profile::Gaussian> = m
        .gaussians
        .iter()
        .map(|(v, w)| skin_profile::Gaussian {
            variance_mm2: *v as f64,
            weights: w.map(f64::from),
        })
        .collect();
    let actual = skin_profile::fit::rel_error(&profile.r_mm, &profile.r, &used, 0.0);
    let reported = m.fit_rel_error.unwrap();
    eprintln!("skin3, 6 Gaussians: reported {reported:?}, recomputed {actual:?}");
    for c in 0..3 {
        assert!(
            (reported[c] as f64 - actual[c]).abs() < 1e-5,
            "{reported:?} vs {actual:?}"
        );
        assert!(
            (m.rd[c] as f64 / profile.rd[c] - 1.0).abs() < 1e-6,
            "{:?}",
            m.rd
        );
    }
    // measured 0.27 % (the constrained fit); scaling afterwards gave 1.88 %
    assert!(actual[0] < 0.006, "red error {}", actual[0]);
}

#[test]
fn presets_default_to_the_shipped_monte_carlo_profile() {
    let data = skin_profile::mc_data::shipped().unwrap();
    for name in ["skin1", "skin3"] {
        let t = Instant::now();
        let m = resolve(&desc(preset(name, 6))).unwrap();
        let secs = t.elapsed().as_secs_f64();
        let shipped = data.presets.iter().find(|p| p.name == name).unwrap();
        eprintln!(
            "{name}: default model {:?} in {secs:.2} s, rd {:?} (shipped {:?}), fit error {:?} over r >= {} mm",
            m.profile_model, m.rd, shipped.profile.rd, m.fit_rel_error, m.fit_r_min_mm
        );
        assert_eq!(m.profile_model, Some("mc"));
        assert_eq!(m.fit_r_min_mm, 0.05);
        for c in 0..3 {
            assert!((m.rd[c] as f64 / shipped.profile.rd[c] - 1.0).abs() < 1e-6);
        }
    }
    // a half-space without shipped data defaults to photon beam diffusion
    let m = resolve(&desc(ProfileSource::Physical {
        sigma_a: [0.05, 0.2, 0.5],
        sigma_s_prime: [1.0, 1.2, 1.5],
        eta: 1.4,
        gaussian_count: 4,
    }))
    .unwrap();
    assert_eq!(m.profile_model, Some("pbd"));
}

#[test]
fn a_model_for_a_gaussian_table_is_an_error() {
    let e = resolve(&with_model(ProfileSource::DeonSkin, Some(ProfileModel::Mc))).unwrap_err();
    assert!(e.to_string().contains("[material] profile"), "{e}");
    // a half-space-only model for the layered preset names the model and the alternative
    let e = resolve(&with_model(preset("skin3", 6), Some(ProfileModel::Pbd))).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("pbd") && msg.contains("multipole or mc"),
        "{msg}"
    );
}

#[test]
fn thin_region_tables_use_the_materials_own_variances() {
    // skin2 with the multipole model: the table's variances are the material's blur chain and the
    // weights sum to the slab's totals. Its red mean free path is 1/sigma_t' = 0.905 mm: 1 mm is
    // inside the multipole model, 0.8 mm is not and falls back to Monte Carlo.
    let d = with_model(preset("skin2", 6), Some(ProfileModel::Multipole));
    let m = resolve(&d).unwrap();
    let t = transmission_table(&d, &m, &[1.0, 2.0, 4.0]).unwrap();
    assert_eq!(t.variances_mm2.len(), m.gaussians.len());
    for (v, g) in t.variances_mm2.iter().zip(&m.gaussians) {
        assert_eq!(*v, g.0 as f64);
    }
    assert_eq!(
        t.source,
        skin_profile::transmission::TransmissionSource::Multipole
    );
    for j in 0..3 {
        eprintln!(
            "skin2 d = {} mm: T_total {:.4?}, fit error {:.2?} %",
            t.thickness_mm[j],
            t.total[j],
            t.fit_error[j].map(|e| 100.0 * e)
        );
        for c in 0..3 {
            let s: f64 = t.weights[j].iter().map(|w| w[c]).sum();
            assert!((s / t.total[j][c] - 1.0).abs() < 1e-12);
        }
    }
    let thin = transmission_table(&d, &m, &[0.8]).unwrap();
    assert!(matches!(
        thin.source,
        skin_profile::transmission::TransmissionSource::Mc { .. }
    ));
    let deon = resolve(&desc(ProfileSource::DeonSkin)).unwrap();
    let e = transmission_table(&desc(ProfileSource::DeonSkin), &deon, &[1.0]).unwrap_err();
    assert!(e.to_string().contains("slab law"), "{e}");
}

#[test]
fn rho_dt_mean_of_the_specular_model() {
    // no specular: everything goes through; the default skin specular keeps most of it
    assert_eq!(rho_dt_mean(0.0, 0.3), 1.0);
    let m = rho_dt_mean(0.18, 0.3);
    eprintln!("rho_dt mean (rho_s 0.18, m 0.3) = {m}");
    assert!(m > 0.9 && m < 1.0, "{m}");
    // Against 2 int max(0, 1 - rho_s a(mu)) mu dmu by a 400-point midpoint rule in mu itself (not
    // in mu^2 as the renderer's), on a finer albedo grid; rho_s 1 clamps near grazing.
    let a = |mu: f64| skin_render::tables::specular_albedo(mu, 0.3, 0.028, 96, 192);
    for rho_s in [0.18f32, 1.0] {
        let n = 400;
        let direct: f64 = (0..n)
            .map(|i| {
                let mu = (i as f64 + 0.5) / n as f64;
                2.0 * mu * (1.0 - rho_s as f64 * a(mu)).max(0.0) / n as f64
            })
            .sum();
        let got = rho_dt_mean(rho_s, 0.3) as f64;
        eprintln!("rho_dt mean (rho_s {rho_s}, m 0.3): {got:.6} vs {direct:.6} by mu");
        assert!(
            (got / direct - 1.0).abs() < 1e-3,
            "rho_s {rho_s}: {got} vs {direct}"
        );
    }
    // Below rho_s = 1 / pi nothing is clamped and the mean is linear in rho_s.
    let (m18, m30) = (rho_dt_mean(0.18, 0.3), rho_dt_mean(0.3, 0.3));
    assert!(
        ((1.0 - m30) / 0.3 - (1.0 - m18) / 0.18).abs() < 1e-5,
        "{m18} {m30}"
    );
}

#[test]
fn physical_parameters_match_the_preset() {
    // Skin2's measured coefficients entered by hand give the preset's result (same model).
    let multipole = Some(ProfileModel::Multipole);
    let by_hand = resolve(&with_model(
        ProfileSource::Physical {
            sigma_a: [0.013, 0.070, 0.145],
            sigma_s_prime: [1.09, 1.59, 1.79],
            eta: 1.3,
            gaussian_count: 3,
        },
        multipole,
    ))
    .unwrap();
    for (c, want) in [0.623f32, 0.433, 0.344].iter().enumerate() {
        assert!((by_hand.rd[c] - want).abs() < 6e-4, "{:?}", by_hand.rd);
    }
    let preset = resolve(&with_model(preset("skin2", 3), multipole)).unwrap();
    // (The scene's coefficients are f32, the preset's f64: the fits agree to 3.2e-5 relative.)
    for (a, b) in by_hand.gaussians.iter().zip(&preset.gaussians) {
        assert!((a.0 / b.0 - 1.0).abs() < 1e-4, "{a:?} vs {b:?}");
        for c in 0..3 {
            assert!(
                (a.1[c] - b.1[c]).abs() < 1e-4 * b.1[c].max(1e-3),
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
fn scene_profile_key() {
    let scene = |material: &str| {
        skin_render::scene::Scene::from_toml_str(
            &format!(
                "[camera]\nposition = [0.0, 0.0, 500.0]\ntarget = [0.0, 0.0, 0.0]\n\
                 [mesh]\nprimitive = \"plane\"\nsize = [100.0, 100.0]\n[material]\n{material}\n"
            ),
            std::path::Path::new("."),
            "scene.toml",
        )
    };
    let s = scene("preset = \"skin1\"\nprofile = \"multipole\"").unwrap();
    assert_eq!(s.material.profile_model, Some(ProfileModel::Multipole));
    let s = scene("preset = \"skin1\"").unwrap();
    assert_eq!(s.material.profile_model, None);
    let e = scene("preset = \"skin1\"\nprofile = \"diffusion\"")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("scene.toml: [material] profile") && e.contains("dipole, multipole"),
        "{e}"
    );
    let e = scene("preset = \"deon-skin\"\nprofile = \"mc\"")
        .unwrap_err()
        .to_string();
    assert!(e.contains("only applies to physical profiles"), "{e}");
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
