//! The thin-region weights the final pass reads (`skin_render::transmission`), as the device holds
//! them (f16, linear along t = d / (d + d0)), against the profile crate's slab (the multipole's
//! exact totals) and, for a table of Gaussians, against the translucent shadow map's own model.

// Per-channel loops read best with an explicit channel index c.
#![allow(clippy::needless_range_loop)]

use std::time::Instant;

use skin_profile::models::ProfileModel;
use skin_profile::{Boundary, Medium, Slab};
use skin_render::cpu_reference::tsm_transmittance;
use skin_render::material::*;
use skin_render::transmission::{transmission_texels, ThinRegionLaw, TransmissionTexels};

fn desc(profile: ProfileSource, profile_model: Option<ProfileModel>) -> MaterialDesc {
    MaterialDesc {
        profile,
        albedo: AlbedoSource::Constant([1.0; 3]),
        normal_map: None,
        specular_map: None,
        rho_s: 0.18,
        roughness: 0.3,
        mix: 0.5,
        profile_model,
    }
}

/// skin2 (Jensen et al. 2001), whose red transport mean free path, 0.905 mm, keeps every slab of
/// 1 mm or more inside the multipole model.
fn skin2_slab(d: f64) -> [f64; 3] {
    let (_, s, a, eta) = skin_profile::presets::JENSEN_MEASURED[1];
    let m = Medium::new(a, s, eta).unwrap();
    let slab = Slab::new(m, d, Boundary::Smooth { eta }, Boundary::Smooth { eta }).unwrap();
    slab.totals().1
}

#[test]
fn slab_law_weights_sum_to_the_slab_totals() {
    let d = desc(
        ProfileSource::Preset {
            name: "skin2".into(),
            gaussian_count: 6,
        },
        Some(ProfileModel::Multipole),
    );
    let m = resolve(&d).unwrap();
    let started = Instant::now();
    let t = transmission_texels(&d, &m).unwrap();
    let secs = started.elapsed().as_secs_f64();
    let ThinRegionLaw::Slab { table, sources } = &t.law else {
        panic!("skin2 has a slab law")
    };
    let mc = sources
        .iter()
        .filter(|s| !matches!(s, skin_profile::transmission::TransmissionSource::Multipole))
        .count();
    eprintln!(
        "skin2: {} thicknesses ({mc} by Monte Carlo) in {secs:.2} s; fit errors at 1, 3, 6 mm: \
         {:.2?}, {:.2?}, {:.2?}",
        table.thickness_mm.len(),
        table.fit_error[3],
        table.fit_error[8],
        table.fit_error[12],
    );
    let mut worst = 0.0f64;
    for d_mm in [1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0] {
        let (got, want) = (t.total(d_mm), skin2_slab(d_mm));
        for c in 0..3 {
            let e = (got[c] / want[c] - 1.0).abs();
            worst = worst.max(e);
            // Measured 5.1e-4: f16 and the interpolation between texels.
            assert!(
                e < 1.5e-3,
                "d = {d_mm} mm, channel {c}: {} vs {}",
                got[c],
                want[c]
            );
        }
    }
    eprintln!("skin2: sum_i w_i(d) as read against the slab's T_total(d): worst {worst:.2e}");
    // Beyond the table the slab law keeps decaying exponentially, and infinite thickness is dark.
    let (t30, t40) = (t.total(30.0), t.total(40.0));
    for c in 0..3 {
        assert!(t40[c] < t30[c] || t30[c] == 0.0, "channel {c}");
    }
    assert_eq!(t.total(1e9), [0.0; 3]);
    let rows_used = m.gaussians.len();
    for i in rows_used..t.height as usize {
        assert_eq!(t.weight(i, 2.0), [0.0; 3], "row {i} has no Gaussian");
    }
}

#[test]
fn a_table_of_gaussians_keeps_the_semi_infinite_model() {
    let d = desc(ProfileSource::DeonSkin, None);
    let m = resolve(&d).unwrap();
    let t = transmission_texels(&d, &m).unwrap();
    assert_eq!(t.law, ThinRegionLaw::SemiInfinite);
    let mut worst = 0.0f64;
    for k in 1..=60 {
        let d_mm = 0.1 * k as f64;
        let (got, want) = (t.total(d_mm), tsm_transmittance(d_mm, &m.gaussians));
        for c in 0..3 {
            if want[c] > 1e-3 {
                worst = worst.max((got[c] / want[c] - 1.0).abs());
            }
        }
    }
    eprintln!("deon-skin: sum_i w_i(d) as read against sum_i w_i e^(-d^2/2v_i): worst {worst:.2e}");
    // Measured 3.2e-3: the steep e^(-d^2/2v) of the narrow Gaussians between texels, and f16.
    assert!(worst < 8e-3, "{worst}");
    assert_eq!(TransmissionTexels::thickness_at(0), 0.0);
}
