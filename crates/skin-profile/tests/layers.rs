//! Layer combination in the frequency domain, and the Gaussian-domain "Hack 1".

// Per-channel loops read best with an explicit channel index c (as in the library).
#![allow(clippy::needless_range_loop)]

use skin_profile::gauss_layers::combine_gaussian;
use skin_profile::hankel::{inverse, Quadrature};
use skin_profile::presets::skin3_layers;
use skin_profile::{
    combine, plane_integral, radius_grid, Boundary, Error, Layer, Medium, Profile, Slab,
};
use std::time::Instant;

fn skin1() -> Medium {
    Medium::new([0.032, 0.17, 0.48], [0.74, 0.88, 1.01], 1.3).unwrap()
}

#[test]
fn zero_thickness_layer_is_the_identity() {
    let m = skin1();
    let slab = Layer::new(m, 3.0);
    let other = Medium::new([0.5; 3], [2.0; 3], 1.7).unwrap();
    let alone = combine(&[slab]).unwrap();
    let with_zero = combine(&[slab, Layer::new(other, 0.0)]).unwrap();
    let zero_first = combine(&[Layer::new(other, 0.0), slab]).unwrap();
    assert_eq!(alone, with_zero);
    assert_eq!(alone, zero_first);
    // and it is the multipole itself (air above and below)
    let direct = Slab::new(
        m,
        3.0,
        Boundary::Smooth { eta: 1.3 },
        Boundary::Smooth { eta: 1.3 },
    )
    .unwrap();
    assert_eq!(alone, Profile::from_slab(&direct));
}

#[test]
fn hankel_quadrature_inverts_the_closed_form_transform() {
    // The inverse Hankel transform of the slab's closed-form R(k), T(k) reproduces the spatial
    // image sums wherever the profile is above 1e-7 of its peak (1e-4 relative).
    let m = skin1();
    let slab = Slab::new(
        m,
        2.0,
        Boundary::Smooth { eta: 1.3 },
        Boundary::Smooth { eta: 1.0 },
    )
    .unwrap();
    let q = Quadrature::new(400.0, 1.0 / 64.0);
    let mut vals = vec![Vec::new(); 2];
    for &k in &q.k {
        vals[0].push(slab.reflectance_k(k)[0]);
        vals[1].push(slab.transmittance_k(k)[0]);
    }
    let radii: Vec<f64> = radius_grid()
        .into_iter()
        .filter(|&r| (0.01..=30.0).contains(&r))
        .collect();
    let out = inverse(&q, &vals, &radii);
    let peak = [slab.reflectance(0.0)[0], slab.transmittance(0.0)[0]];
    let mut worst: f64 = 0.0;
    for (i, &r) in radii.iter().enumerate() {
        for (j, exact) in [slab.reflectance(r)[0], slab.transmittance(r)[0]]
            .into_iter()
            .enumerate()
        {
            if exact > 1e-7 * peak[j] {
                let e = (out[j][i] - exact).abs() / exact;
                worst = worst.max(e);
            }
        }
    }
    println!(
        "Hankel round trip, worst relative error {worst:.2e} on {} nodes",
        q.len()
    );
    assert!(worst < 1e-6);
}

#[test]
fn two_halves_agree_with_the_whole_slab() {
    // Index-matched interface (eta = 1 between halves), air above and below.
    let m = skin1();
    let mfp_red = 1.0 / (0.032 + 0.74);
    let mut last = f64::INFINITY;
    println!("halves (mfp)  Rd whole      Rd halves     rel diff (worst channel)");
    for n_mfp in [4.0, 6.0, 10.0] {
        let h = n_mfp * mfp_red;
        let whole = combine(&[Layer::new(m, 2.0 * h)]).unwrap();
        let halves = combine(&[Layer::new(m, h), Layer::new(m, h)]).unwrap();
        let diff = (0..3)
            .map(|c| (halves.rd[c] - whole.rd[c]).abs() / whole.rd[c])
            .fold(0.0, f64::max);
        println!("{n_mfp:>6}  {:?}  {:?}  {diff:.4}", whole.rd, halves.rd);
        // Measured 3.0e-3, 7e-4, 3e-5 (4, 6, 10 mfp halves): bound 2.7x the largest (was 0.05).
        assert!(diff < 8e-3, "{n_mfp} mfp: {diff}");
        assert!(diff <= last);
        last = diff;
        // the combined spatial profile integrates to its total (checks the transform)
        for c in 0..3 {
            let num = plane_integral(&halves.r_mm, &halves.r[c]);
            assert!(
                (num - halves.rd[c]).abs() < 2e-3 * halves.rd[c],
                "{num} vs {}",
                halves.rd[c]
            );
        }
    }
}

#[test]
fn three_layer_skin_profile_is_consistent() {
    let t0 = Instant::now();
    let p = combine(&skin3_layers()).unwrap();
    println!(
        "three-layer skin: combine {:.3} s, rd {:?}",
        t0.elapsed().as_secs_f64(),
        p.rd
    );
    for c in 0..3 {
        assert!(p.rd[c] > 0.0 && p.rd[c] < 1.0);
        assert_eq!(p.td[c], 0.0);
        let num = plane_integral(&p.r_mm, &p.r[c]);
        assert!(
            (num - p.rd[c]).abs() < 2e-3 * p.rd[c],
            "c={c}: {num} vs {}",
            p.rd[c]
        );
        // physical: reflectance is non-negative and decreases outward on the whole grid. (Issue 13
        // item 15: beyond ~11 mm in blue the Hankel quadrature left noise of either sign, ~1e-19;
        // it is now cut at ten times the sum's rounding.)
        for i in 1..p.r_mm.len() {
            assert!(p.r[c][i] >= 0.0, "c={c} r={}: {}", p.r_mm[i], p.r[c][i]);
            assert!(
                p.r[c][i] <= p.r[c][i - 1] * (1.0 + 1e-9),
                "c={c} r={}: {} > {}",
                p.r_mm[i],
                p.r[c][i],
                p.r[c][i - 1]
            );
        }
        let last = p
            .r_mm
            .iter()
            .zip(&p.r[c])
            .rfind(|(_, v)| **v > 0.0)
            .unwrap();
        println!(
            "channel {c}: profile > 0 out to r = {:.1} mm ({:.2e} / mm^2)",
            last.0, last.1
        );
    }
    // Red light goes deeper and comes back further out than blue.
    let mean_r = |c: usize| {
        let w: Vec<f64> = p.r_mm.iter().zip(&p.r[c]).map(|(r, v)| r * v).collect();
        plane_integral(&p.r_mm, &w) / p.rd[c]
    };
    assert!(mean_r(0) > mean_r(1) && mean_r(1) > mean_r(2));
}

#[test]
fn thin_layer_in_a_stack_names_the_layer() {
    let epi = Medium::new([0.5; 3], [1.0; 3], 1.4).unwrap(); // 1/sigma_t' = 0.667 mm
    let err = combine(&[Layer::new(skin1(), 3.0), Layer::new(epi, 0.3)]).unwrap_err();
    assert!(matches!(err, Error::BadLayers(_)));
    let msg = err.to_string();
    assert!(
        msg.contains("layer 1") && msg.contains("transport mean free path"),
        "{msg}"
    );
    let err = combine(&[Layer::new(skin1(), f64::INFINITY), Layer::new(epi, 1.0)]).unwrap_err();
    assert!(err.to_string().contains("semi-infinite"));
    let err = combine(&[Layer::new(skin1(), -1.0)]).unwrap_err();
    assert!(err.to_string().contains("thickness"));
}

#[test]
fn gaussian_domain_combination_matches_frequency_domain() {
    let layers = skin3_layers();
    let t0 = Instant::now();
    let freq = combine(&layers).unwrap();
    let t_freq = t0.elapsed().as_secs_f64();
    let t0 = Instant::now();
    let gauss = combine_gaussian(&layers, 6, 1e-6).unwrap();
    let t_gauss = t0.elapsed().as_secs_f64();
    println!("frequency domain: rd {:?} in {t_freq:.3} s", freq.rd);
    println!(
        "Gaussian domain:  rd {:?} in {t_gauss:.3} s ({} Gaussians, {} series terms)",
        gauss.rd,
        gauss.r.len(),
        gauss.series_terms
    );
    for c in 0..3 {
        let rel = (gauss.rd[c] - freq.rd[c]).abs() / freq.rd[c];
        println!("channel {c}: total reflectance differs by {rel:.2e} (relative)");
        // every fitted slab keeps its exact totals, so only the series' truncation (tol) remains
        assert!(rel < 4e-7, "{rel}");
    }
    // Profiles agree in the r-weighted L2 sense of the fits.
    let g = Profile::from_gaussians(&gauss.r);
    for c in 0..3 {
        let diff: Vec<f64> = freq.r[c]
            .iter()
            .zip(&g.r[c])
            .map(|(a, b)| (a - b) * (a - b))
            .collect();
        let sq: Vec<f64> = freq.r[c].iter().map(|a| a * a).collect();
        let rel = (plane_integral(&freq.r_mm, &diff) / plane_integral(&freq.r_mm, &sq)).sqrt();
        println!(
            "channel {c}: relative L2 profile difference {:.3} %",
            100.0 * rel
        );
        assert!(rel < 1e-3, "{rel}");
    }
}

#[test]
fn rough_top_surface_in_a_stack() {
    let m = skin1();
    let smooth = combine(&[Layer::new(m, 5.0)]).unwrap();
    let nearly = combine(&[Layer {
        roughness: Some(0.005),
        ..Layer::new(m, 5.0)
    }])
    .unwrap();
    let rough = combine(&[Layer {
        roughness: Some(0.5),
        ..Layer::new(m, 5.0)
    }])
    .unwrap();
    for c in 0..3 {
        // smooth limit within the 1 % Fdr-polynomial vs exact-Fresnel difference
        assert!((nearly.rd[c] - smooth.rd[c]).abs() < 0.01 * smooth.rd[c]);
        // the Cook-Torrance surface at m = 0.5 reflects less light back inside than the smooth
        // one (A 1.88 vs 2.60 for eta 1.3, see the physics tests), and Rd falls monotonically
        // with A (dipole closed form), so more light leaves: Rd rises
        assert!(rough.rd[c] > smooth.rd[c]);
    }
}

#[test]
fn layers_toml_format() {
    let text = r#"
        [[layer]]
        thickness_mm = 0.25
        sigma_a = [0.6, 1.0, 2.0]
        sigma_s_prime = [5.6, 6.2, 7.2]
        eta = 1.4
        roughness = 0.3

        [[layer]]              # no thickness: semi-infinite
        sigma_a = [0.03, 0.5, 0.8]
        sigma_s_prime = [3.0, 3.8, 5.0]
        eta = 1.4
    "#;
    let layers = skin_profile::layers::parse_layers_toml(text, "inline.toml").unwrap();
    assert_eq!(layers.len(), 2);
    assert_eq!(layers[0].thickness_mm, 0.25);
    assert_eq!(layers[0].roughness, Some(0.3));
    assert!(layers[1].thickness_mm.is_infinite());
    let bad = text.replace(
        "eta = 1.4\n        roughness",
        "eta = -2\n        roughness",
    );
    let e = skin_profile::layers::parse_layers_toml(&bad, "inline.toml").unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("inline.toml") && msg.contains("layer 0") && msg.contains("eta"),
        "{msg}"
    );
    let bad = text.replace("[0.6, 1.0, 2.0]", "[0.6, 1.0]");
    let msg = skin_profile::layers::parse_layers_toml(&bad, "inline.toml")
        .unwrap_err()
        .to_string();
    assert!(msg.contains("sigma_a"), "{msg}");
}

#[test]
fn every_preset_loads() {
    use skin_profile::presets::{material, Material, NAMES};
    for name in NAMES {
        match material(name).unwrap() {
            Material::Physical(layers) => {
                let p = combine(&layers).unwrap();
                assert!(p.rd.iter().all(|r| *r > 0.0 && *r < 1.0), "{name}");
            }
            Material::Gaussians(g) => {
                // d'Eon's table: each channel's weights sum to 1 (to its printed digits)
                let t = skin_profile::gauss_layers::total(&g);
                assert!(t.iter().all(|s| (s - 1.0).abs() < 2e-3), "{name}: {t:?}");
            }
        }
    }
    assert!(matches!(material("velvet"), Err(Error::UnknownMaterial(_))));
}
