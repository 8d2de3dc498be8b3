//! `skin profile` end to end.

mod common;

use common::{arg, fails, ok, ok_json, ok_with_env, read_json, temp_dir};

/// `skin args` with its Monte Carlo cache in `cache`, asserted to succeed; its stdout.
fn ok_cached(args: &[&str], cache: &std::path::Path) -> String {
    ok_with_env(args, &[("SKIN_MC_CACHE", cache.as_os_str())]).stdout
}

#[test]
fn material_json_has_the_keys_and_jensen_rd() {
    let v = ok_json(&[
        "profile",
        "--material",
        "skin1",
        "--model",
        "dipole",
        "--json",
    ]);
    for key in [
        "rd",
        "td",
        "r_mm",
        "R",
        "T",
        "gaussians",
        "fit_error",
        "model",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    // Jensen et al. 2001 closed-form Rd for skin1 (REFERENCE.md)
    let want = [0.436, 0.227, 0.131];
    for c in 0..3 {
        let rd = v["rd"][c].as_f64().unwrap();
        assert!((rd - want[c]).abs() < 1e-3, "rd[{c}] = {rd}");
        assert_eq!(v["td"][c].as_f64().unwrap(), 0.0);
        let fit = v["fit_error"][c].as_f64().unwrap();
        eprintln!(
            "skin1 channel {c}: rd {rd:.5} (published {}), fit error {fit:.2e}",
            want[c]
        );
        // Measured 2.1e-3, 1.3e-3, 1.4e-3: bound 2.3x the largest (was 0.01). (Rd is held to the
        // published 3 digits: their rounding, up to 5e-4, is what the 1e-3 above allows.)
        assert!(fit < 5e-3, "channel {c}: fit error {fit}");
    }
    let n = v["r_mm"].as_array().unwrap().len();
    assert!(n > 100);
    for key in ["R", "T"] {
        let a = v[key].as_array().unwrap();
        assert_eq!(a.len(), 3);
        assert!(a.iter().all(|ch| ch.as_array().unwrap().len() == n));
    }
    let g = v["gaussians"].as_array().unwrap();
    assert_eq!(g.len(), 6);
    assert!(g[0]["variance_mm2"].as_f64().unwrap() > 0.0);
    assert_eq!(g[0]["weights"].as_array().unwrap().len(), 3);
}

#[test]
fn negative_sigma_a_fails_naming_the_parameter() {
    let err = fails(&[
        "profile",
        "--sigma-a",
        "-1,0.17,0.48",
        "--sigma-s-prime",
        "0.74,0.88,1.01",
        "--eta",
        "1.3",
    ]);
    assert!(err.contains("sigma_a"), "{err}");
}

#[test]
fn bad_counts_and_eta_fail_with_messages() {
    let err = fails(&["profile", "--material", "skin1", "--gaussians", "17"]);
    assert!(err.contains("gaussians"), "{err}");
    let err = fails(&[
        "profile",
        "--sigma-a",
        "0.03,0.17,0.48",
        "--sigma-s-prime",
        "0.74,0.88,1.01",
        "--eta",
        "0",
    ]);
    assert!(err.contains("eta"), "{err}");
    // 0.5 mm is thinner than 1/sigma_t' = 1.3 mm.
    let err = fails(&[
        "profile",
        "--sigma-a",
        "0.032,0.17,0.48",
        "--sigma-s-prime",
        "0.74,0.88,1.01",
        "--eta",
        "1.3",
        "--thickness",
        "0.5",
    ]);
    assert!(err.contains("mean free path"), "{err}");
    let err = fails(&["profile", "--material", "nope"]);
    assert!(err.contains("unknown material"), "{err}");
}

#[test]
fn slab_from_coefficients_has_transmittance() {
    let v = ok_json(&[
        "profile",
        "--sigma-a",
        "0.032,0.17,0.48",
        "--sigma-s-prime",
        "0.74,0.88,1.01",
        "--eta",
        "1.3",
        "--thickness",
        "3",
        "--json",
    ]);
    let (rd, td) = (v["rd"][0].as_f64().unwrap(), v["td"][0].as_f64().unwrap());
    assert!(td > 0.0 && rd + td < 1.0, "rd {rd} td {td}");
}

#[test]
fn layers_file_plot_and_time() {
    let dir = temp_dir("profile-layers");
    let toml = dir.join("layers.toml");
    std::fs::write(
        &toml,
        "[[layer]]\nthickness_mm = 0.25\nsigma_a = [0.6, 1.0, 2.0]\nsigma_s_prime = [5.6, 6.2, 7.2]\neta = 1.4\n\n\
         [[layer]]\nsigma_a = [0.03, 0.5, 0.8]\nsigma_s_prime = [3.0, 3.8, 5.0]\neta = 1.4\n",
    )
    .unwrap();
    let svg = dir.join("fit.svg");
    let text = ok(&[
        "profile",
        "--layers",
        arg(&toml),
        "--plot",
        arg(&svg),
        "--time",
    ])
    .stdout;
    assert!(
        text.contains("Rd") && text.contains("time: profile"),
        "{text}"
    );
    let plot = std::fs::read_to_string(&svg).unwrap();
    assert!(plot.starts_with("<svg") && plot.matches("<polyline").count() == 6);
    // a bad key in the file names the file
    std::fs::write(
        &toml,
        "[[layer]]\nsigma_a = [0.1, 0.1, 0.1]\nsigma_s_prime = [1, 1, 1]\neta = 1.4\nthick = 2\n",
    )
    .unwrap();
    let err = fails(&["profile", "--layers", arg(&toml)]);
    assert!(
        err.contains("layers.toml") && err.contains("thick"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn default_model_is_the_shipped_monte_carlo_profile() {
    let v = ok_json(&["profile", "--material", "skin1", "--json"]);
    assert_eq!(v["model"], "mc");
    assert_eq!(v["fit_r_min_mm"].as_f64().unwrap(), 0.05);
    assert_eq!(v["mc"]["source"], "from the shipped data");
    let shipped = skin_profile::mc_data::shipped().unwrap();
    let skin1 = shipped.presets.iter().find(|p| p.name == "skin1").unwrap();
    for c in 0..3 {
        assert_eq!(v["rd"][c].as_f64().unwrap(), skin1.profile.rd[c]);
        let w: f64 = v["gaussians"]
            .as_array()
            .unwrap()
            .iter()
            .map(|g| g["weights"][c].as_f64().unwrap())
            .sum();
        assert!(
            (w / skin1.profile.rd[c] - 1.0).abs() < 1e-12,
            "weights sum to Rd"
        );
    }
}

#[test]
fn several_models_are_compared_and_plotted_on_one_chart() {
    let dir = temp_dir("profile-models");
    let svg = dir.join("models.svg");
    let stdout = ok_cached(
        &[
            "profile",
            "--material",
            "skin2",
            "--model",
            "pbd,dipole,mc",
            "--json",
            "--plot",
            arg(&svg),
        ],
        &dir,
    );
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["model"], "pbd");
    let errs = &v["errors_vs_mc"];
    for m in ["pbd", "dipole"] {
        for key in ["total", "shape"] {
            assert_eq!(errs[m][key].as_array().unwrap().len(), 3, "{m} {key}");
        }
    }
    // photon beam diffusion's shape is closer to the transport solution than the dipole's
    for c in 0..3 {
        let s = |m: &str| errs[m]["shape"][c].as_f64().unwrap();
        assert!(
            s("pbd") < s("dipole"),
            "channel {c}: {} vs {}",
            s("pbd"),
            s("dipole")
        );
    }
    let plot = std::fs::read_to_string(&svg).unwrap();
    // 3 models x 3 channels, plus the fit's 3 channels; no temporary file left behind
    assert!(plot.starts_with("<svg") && plot.matches("<polyline").count() == 12);
    assert!(plot.contains("pbd") && plot.contains("dipole") && plot.contains("mc"));
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
    // bad names and scopes are errors naming the model
    let err = fails(&["profile", "--material", "skin1", "--model", "diffusion"]);
    assert!(
        err.contains("profile model 'diffusion' is unknown"),
        "{err}"
    );
    let err = fails(&["profile", "--material", "skin3", "--model", "pbd"]);
    assert!(err.contains("multipole or mc"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn compare_presets_and_generate_mc_data() {
    let dir = temp_dir("profile-compare");
    let table = ok_cached(&["profile", "--compare-presets", "--photons", "4096"], &dir);
    for preset in ["skin1", "skin2", "marble", "apple", "potato", "skin3"] {
        assert!(
            table.contains(&format!("| {preset} | index-matched |")),
            "{preset}\n{table}"
        );
        assert!(
            table.contains(&format!("| {preset} | rough m = 0.3 |")),
            "{preset}"
        );
    }
    assert!(table.contains("| pbd |") && table.contains("| multipole |"));
    let file = dir.join("mc.json");
    ok_cached(
        &[
            "profile",
            "--generate-mc-data",
            arg(&file),
            "--photons",
            "4096",
        ],
        &dir,
    );
    let data = read_json(&file);
    assert_eq!(data["presets"].as_array().unwrap().len(), 6);
    assert_eq!(data["presets"][0]["profile"]["photons"], 4096);
    std::fs::remove_dir_all(&dir).ok();
}
