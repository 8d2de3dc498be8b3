//! The reference against numbers computed independently from the closed-form profiles (1D
//! quadrature in this file, nothing from the reference's point sums):
//!
//! - a flat plane under uniform light shows Rd E / pi, Rd the closed-form total (dipole for skin1,
//!   sum of weights for d'Eon's table);
//! - an albedo edge on a plane (mix = 1) shows the edge response of the exact R(r): the energy
//!   beyond a line at distance x, B(x) = int_x^r_max 2 r R(r) arccos(x / r) dr (the radial CDF
//!   weighted by the share of each ring beyond the line), at several distances on both sides;
//! - a slab of a physical material lit only from behind shows, on its front face, the slab law:
//!   E T_total(d) / pi, T_total the multipole slab's closed-form total transmittance (skin1 at 2 to
//!   8 mm, one thickness between the tabulated ones; marble at 1 mm); a slab of a Gaussian table
//!   (d'Eon's) shows its own 3D-distance model, T_3D(d) = sum_i w_i e^(-d^2 / 2 v_i).
//!
//! Each sum is truncated at the profile's 99.9 % radius r_max, and so are the expected values
//! (the flat plane's expectation is the untruncated Rd: the 0.1 % shows there on purpose).

mod common;

use std::f64::consts::PI;

use common::{integrate, point_below, reference, scene, temp_dir, write_edge_map};
use skin_profile::{presets, Boundary, Medium, Rgb, Slab};

fn skin1() -> Medium {
    let (_, s, a, eta) = presets::JENSEN_MEASURED[0];
    Medium::new(a, s, eta).unwrap()
}

/// R(r) of a material by name, closed form: "skin1" (dipole) or "deon-skin" (Gaussians).
fn exact_profile(material: &str) -> Box<dyn Fn(f64) -> Rgb> {
    match material {
        "skin1" => {
            let m = skin1();
            Box::new(move |r| skin_profile::dipole::profile(&m, r))
        }
        "deon-skin" => Box::new(|r| skin_profile::fit::eval_sum(&presets::deon_skin(), r)),
        other => panic!("no closed form for {other}"),
    }
}

/// The `[material] profile` line that makes the reference use the closed form this file integrates:
/// the dipole for one half-space, the multipole for the stack (the renderer's default for the
/// presets is the Monte Carlo solve, checked on its own in `flat_plane_shows_rd_e_over_pi`).
fn closed_form_model(material: &str) -> &'static str {
    match material {
        "skin1" | "marble" => "profile = \"dipole\"",
        "skin3" => "profile = \"multipole\"",
        _ => "",
    }
}

/// int_a^b 2 pi r R(r) dr per channel.
fn ring_energy(r: &dyn Fn(f64) -> Rgb, a: f64, b: f64) -> Rgb {
    std::array::from_fn(|c| integrate(|x| 2.0 * PI * x * r(x)[c], a, b, 4000))
}

fn plane_toml(material: &str, size: f32, albedo: &str, mix: f32, e0: f32) -> String {
    plane_toml_with(material, closed_form_model(material), size, albedo, mix, e0)
}

fn plane_toml_with(
    material: &str,
    model: &str,
    size: f32,
    albedo: &str,
    mix: f32,
    e0: f32,
) -> String {
    format!(
        r#"
        [camera]
        position = [0.0, 0.0, 100.0]
        target = [0.0, 0.0, 0.0]
        width = 16
        height = 16
        [[light]]
        kind = "directional"
        direction = [0.0, 0.0, -1.0]
        irradiance = [{e0}, {e0}, {e0}]
        [environment]   # black: nothing inherited from the default scene's ambient
        constant = [0.0, 0.0, 0.0]
        [mesh]
        primitive = "plane"
        size = [{size}, {size}]
        segments = 8
        [material]
        preset = "{material}"
        {model}
        {albedo}
        mix = {mix}
        [render]
        specular = false
        "#
    )
}

#[test]
fn flat_plane_shows_rd_e_over_pi() {
    let e0 = 2.0f32;
    // (material, closed-form Rd, tolerance on |L / (Rd E / pi) - 1|, whether R(r) has a closed form
    // to integrate over [0, r_max] independently).
    let skin3_rd = skin_profile::combine(&presets::skin3_layers()).unwrap().rd;
    // The renderer's default model for skin1 (the shipped Monte Carlo solve). The sum gives the
    // energy of its sampled table to quadrature accuracy (measured within 5.6e-4; 6.8e-3 in blue
    // when the near field stopped at a quarter of the 25 % radius); the table holds the solve's Rd
    // less the 0.1 % truncation and what linear interpolation between bin centres loses in the
    // 1/r core (measured 0.2 to 0.3 %).
    let mc = skin_profile::models::profile(
        skin_profile::models::ProfileModel::Mc,
        &[skin_profile::Layer::new(skin1(), f64::INFINITY)],
    )
    .unwrap();
    let text = plane_toml_with("skin1", "", 60.0, "albedo = [1.0, 1.0, 1.0]", 0.5, e0);
    let r = reference(&scene(&text, ".".as_ref(), "skin1-mc"), 1.0);
    eprintln!("skin1 (mc): {}", r.describe());
    assert!(r.profile.source.contains("mc"), "{}", r.profile.source);
    let (l, _) = r.radiance_at(&point_below(&r, 0.0, 0.0, 10.0));
    for c in 0..3 {
        let ratio = l[c] as f64 / (mc.profile.rd[c] * e0 as f64 / PI);
        let table = l[c] as f64 / (r.profile.truncated_rd[c] * e0 as f64 / PI);
        eprintln!(
            "plane skin1 (mc) channel {c}: L / (Rd_mc E / pi) = {ratio:.5}, L / (table E / pi) = {table:.6}"
        );
        assert!((table - 1.0).abs() < 1e-3, "skin1 mc channel {c}: {table}");
        assert!(
            ratio > 0.995 && ratio < 1.0,
            "skin1 mc channel {c}: {ratio}"
        );
    }
    for (material, rd, tolerance, closed_form) in [
        (
            "skin1",
            skin_profile::dipole::total_reflectance(&skin1()),
            1.2e-3,
            true,
        ),
        ("deon-skin", [1.0, 1.0, 1.0], 1.2e-3, true),
        // The layer stack's exact total (k = 0 of the frequency-domain combination); its spatial
        // profile integrates to it within 2e-3 (skin-profile's own bound), plus the 0.1 % truncation.
        ("skin3", skin3_rd, 3e-3, false),
    ] {
        let text = plane_toml(material, 60.0, "albedo = [1.0, 1.0, 1.0]", 0.5, e0);
        let r = reference(&scene(&text, ".".as_ref(), material), 1.0);
        eprintln!("{material}: {}", r.describe());
        // What the truncated sum should give: the energy within r_max (quadrature of the closed form).
        let within =
            closed_form.then(|| ring_energy(&*exact_profile(material), 0.0, r.profile.r_max));
        let (mut worst, mut worst_truncated) = (0.0f64, 0.0f64);
        for (x, y) in [(0.0, 0.0), (3.3, -1.7), (-4.1, 2.9)] {
            let (l, stats) = r.radiance_at(&point_below(&r, x, y, 10.0));
            for c in 0..3 {
                let want = rd[c] * e0 as f64 / PI;
                let ratio = l[c] as f64 / want;
                worst = worst.max((ratio - 1.0).abs());
                let truncated = within.map(|w| l[c] as f64 / (w[c] * e0 as f64 / PI));
                if let Some(t) = truncated {
                    worst_truncated = worst_truncated.max((t - 1.0).abs());
                }
                eprintln!(
                    "plane {material} ({x}, {y}) channel {c}: L {:.6} vs Rd E / pi {want:.6}: ratio {ratio:.6}; vs the energy within r_max: {truncated:.6?} ({} points, {} refined pieces)",
                    l[c], stats.points, stats.refined_pieces
                );
            }
        }
        eprintln!("plane {material}: worst |L / (Rd E / pi) - 1| = {worst:.2e}, worst |L / (E C(r_max) / pi) - 1| = {worst_truncated:.2e}");
        // Rd E / pi less the 0.1 % beyond r_max (in the channel that sets r_max); after the
        // truncation, the sum's own quadrature error (measured 2.3e-5 for skin1, 8.6e-5 for d'Eon).
        assert!(worst < tolerance, "{material}: worst |ratio - 1| = {worst}");
        assert!(worst_truncated < 2e-4, "{material}: {worst_truncated}");
    }
}

/// A white skin1 plane (dipole) with no lights under a constant environment of radiance L: the sky
/// above it gives E = int L cos dw = pi L everywhere (unoccluded: a plane sees only the upper
/// hemisphere), so with specular off (no entry or exit rho_dt) it shows Rd E / pi = Rd L, less the
/// 0.1 % of the profile beyond r_max (the same bound as under a directional light).
#[test]
fn constant_environment_alone_shows_rd_l() {
    let l_env = 0.25f32;
    let text = format!(
        r#"
        light = []
        [camera]
        position = [0.0, 0.0, 100.0]
        target = [0.0, 0.0, 0.0]
        width = 16
        height = 16
        [environment]
        constant = [{l_env}, {l_env}, {l_env}]
        [mesh]
        primitive = "plane"
        size = [60.0, 60.0]
        segments = 8
        [material]
        preset = "skin1"
        profile = "dipole"
        albedo = [1.0, 1.0, 1.0]
        mix = 0.5
        [render]
        specular = false
        "#
    );
    let r = reference(&scene(&text, ".".as_ref(), "skin1-env"), 1.0);
    let rd = skin_profile::dipole::total_reflectance(&skin1());
    let within = ring_energy(&*exact_profile("skin1"), 0.0, r.profile.r_max);
    let (mut worst, mut worst_truncated) = (0.0f64, 0.0f64);
    for (x, y) in [(0.0, 0.0), (3.3, -1.7), (-4.1, 2.9)] {
        let (l, _) = r.radiance_at(&point_below(&r, x, y, 10.0));
        for c in 0..3 {
            let want = rd[c] * l_env as f64;
            let ratio = l[c] as f64 / want;
            let truncated = l[c] as f64 / (within[c] * l_env as f64);
            eprintln!(
                "environment only ({x}, {y}) channel {c}: L {:.6} vs Rd L_env {want:.6}: ratio {ratio:.6}; vs the energy within r_max: {truncated:.6}",
                l[c]
            );
            worst = worst.max((ratio - 1.0).abs());
            worst_truncated = worst_truncated.max((truncated - 1.0).abs());
        }
    }
    eprintln!("environment only: worst |L / (Rd L_env) - 1| = {worst:.2e}, against the energy within r_max {worst_truncated:.2e}");
    // The limits of the directional plane above: a missing pi (or SH band-0 constant) would be a
    // factor of 3 off, the cos = 2/3 rho_dt applied with specular off 3 to 8 %.
    assert!(worst < 1.2e-3, "worst |ratio - 1| = {worst}");
    assert!(worst_truncated < 2e-4, "{worst_truncated}");
}

/// Energy of R beyond a line at distance x >= 0, truncated at r_max:
/// int_0^theta_max 2 theta r R(r) (x sin(theta) / cos^2(theta)) d theta with r = x / cos(theta).
fn beyond_line(r: &dyn Fn(f64) -> Rgb, x: f64, r_max: f64) -> Rgb {
    if x == 0.0 {
        return ring_energy(r, 0.0, r_max).map(|e| 0.5 * e);
    }
    let theta_max = (x / r_max).min(1.0).acos();
    std::array::from_fn(|c| {
        integrate(
            |t| {
                let rr = x / t.cos();
                2.0 * t * rr * r(rr)[c] * x * t.sin() / (t.cos() * t.cos())
            },
            0.0,
            theta_max,
            4000,
        )
    })
}

#[test]
fn albedo_edge_follows_the_edge_response_of_the_exact_profile() {
    let dir = temp_dir("edge");
    write_edge_map(&dir.join("edge.png"), 4096);
    let e0 = 1.0f32;
    for (material, size) in [("deon-skin", 40.0f32), ("skin1", 60.0)] {
        let text = plane_toml(material, size, "albedo_map = \"edge.png\"", 1.0, e0);
        let r = reference(&scene(&text, &dir, material), 1.0);
        let profile = exact_profile(material);
        let r_max = r.profile.r_max;
        let total = ring_energy(&*profile, 0.0, r_max);
        let mut worst = 0.0f64;
        for x in [
            -2.0, -0.5, -0.2, -0.08, -0.03, 0.0, 0.03, 0.08, 0.2, 0.5, 2.0,
        ] {
            let (l, _) = r.radiance_at(&point_below(&r, x as f32, 0.7, 10.0));
            let b = beyond_line(&*profile, f64::abs(x), r_max);
            for c in 0..3 {
                let white = if x >= 0.0 { total[c] - b[c] } else { b[c] };
                let want = e0 as f64 * white / PI;
                let step = e0 as f64 * total[c] / PI;
                let err = (l[c] as f64 - want) / step;
                worst = worst.max(err.abs());
                if c != 1 {
                    continue;
                }
                eprintln!(
                    "edge {material} x = {x:+.2} mm G: L {:.5} vs edge response {want:.5} ({:+.3} % of the step)",
                    l[c],
                    100.0 * err
                );
            }
        }
        eprintln!(
            "edge {material}: worst error {:.3} % of the step",
            100.0 * worst
        );
        // Measured 0.022 % (d'Eon) and 0.001 % (skin1) of the step.
        assert!(worst < 6e-4, "{material}: worst {worst}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn slab_toml(material: &str, size: f32, d: f64, e0: f32) -> String {
    let model = closed_form_model(material);
    format!(
        r#"
        [camera]
        position = [0.0, 0.0, 100.0]
        target = [0.0, 0.0, 0.0]
        width = 16
        height = 16
        [[light]]
        kind = "directional"
        direction = [0.0, 0.0, 1.0]
        irradiance = [{e0}, {e0}, {e0}]
        [environment]   # black: nothing inherited from the default scene's ambient
        constant = [0.0, 0.0, 0.0]
        [mesh]
        primitive = "slab"
        size = [{size}, {size}]
        thickness = {d}
        segments = 8
        [material]
        preset = "{material}"
        {model}
        albedo = [1.0, 1.0, 1.0]
        [render]
        specular = false
        "#
    )
}

/// The multipole slab's total transmittance Td (smooth boundaries of the medium's eta both sides).
fn multipole_td(medium: Medium, d: f64) -> Rgb {
    let b = Boundary::Smooth { eta: medium.eta };
    Slab::new(medium, d, b, b).unwrap().totals().1
}

/// T(r) of that slab, the image series in space (not its k = 0 total).
fn multipole_t(medium: Medium, d: f64) -> impl Fn(f64) -> Rgb {
    let b = Boundary::Smooth { eta: medium.eta };
    let slab = Slab::new(medium, d, b, b).unwrap();
    move |r| slab.transmittance(r)
}

/// A physical material carries light through a thin region by the slab law: a slab lit only from
/// behind shows E T_total(d) / pi on its front face, T_total the multipole slab's closed-form total
/// transmittance (the image series at k = 0, independent of the spatial profile the reference
/// tabulates and sums over the back face's points). 2.7 mm lies between the tabulated thicknesses
/// (2.5 and 3). Expected also after truncation: the sum reaches the far face's points within r_max
/// (3D), i.e. lateral offsets up to sqrt(r_max^2 - d^2), so int_0^that 2 pi rho T(rho; d) d rho
/// (1D quadrature of the closed-form T(rho)).
#[test]
fn back_lit_slab_transmits_by_the_slab_law() {
    let e0 = 10.0f32;
    let (_, s, a, eta) = presets::JENSEN_MEASURED[2];
    let marble = Medium::new(a, s, eta).unwrap();
    let mut worst_td = 0.0f64;
    let mut worst_truncated = 0.0f64;
    for (material, medium, size, d) in [
        ("skin1", skin1(), 60.0, 2.0f64),
        ("skin1", skin1(), 60.0, 2.7),
        ("skin1", skin1(), 60.0, 4.0),
        ("skin1", skin1(), 60.0, 8.0),
        ("marble", marble, 80.0, 1.0),
    ] {
        let r = reference(
            &scene(&slab_toml(material, size, d, e0), ".".as_ref(), "slab"),
            1.0,
        );
        assert!(r.transmission.is_some(), "{material} has a slab law");
        let (l, _) = r.radiance_at(&point_below(&r, 0.4, -0.3, 20.0));
        let td = multipole_td(medium, d);
        let reach = (r.profile.r_max.powi(2) - d * d).sqrt();
        let t = multipole_t(medium, d);
        let truncated = ring_energy(&t, 0.0, reach);
        let semi = ring_energy(&*exact_profile("skin1"), d, r.profile.r_max);
        for c in 0..3 {
            let measured = l[c] as f64 * PI / e0 as f64;
            let (e_td, e_tr) = (measured / td[c] - 1.0, measured / truncated[c] - 1.0);
            worst_td = worst_td.max(e_td.abs());
            worst_truncated = worst_truncated.max(e_tr.abs());
            eprintln!(
                "slab {material} d = {d} mm channel {c}: front L pi / E = {measured:.5e}; multipole \
                 T_total {:.5e} ({:+.3} %); within reach {:.5e} ({:+.3} %){}",
                td[c],
                100.0 * e_td,
                truncated[c],
                100.0 * e_tr,
                if material == "skin1" {
                    format!("; the 3D-distance model gave {:.3} of T_total", semi[c] / td[c])
                } else {
                    String::new()
                }
            );
        }
    }
    eprintln!(
        "slab law: worst {:.3} % off T_total, {:.3} % off the truncated integral",
        100.0 * worst_td,
        100.0 * worst_truncated
    );
    // Measured: 0.63 % off T_total (skin1, 8 mm, red: the light beyond r_max = 21 mm), 0.15 % off the
    // truncated integral (blue, 8 mm: the table's linear interpolation in rho and d).
    assert!(
        worst_td < 0.015,
        "worst |L pi / E / T_total - 1| = {worst_td}"
    );
    assert!(
        worst_truncated < 0.004,
        "worst vs truncated = {worst_truncated}"
    );
}

/// A table of Gaussians has no slab law: its thin-region model is the half-space profile at a
/// distance (the translucent shadow map's, GPU Gems 3 ch. 14.5), which the sum over the whole mesh
/// with 3D distances gives: behind a slab, T_3D(d) = int_d^r_max 2 pi rho R(rho) d rho =
/// sum_i w_i (e^(-d^2 / 2 v_i) - e^(-r_max^2 / 2 v_i)) for d'Eon's six Gaussians.
#[test]
fn gaussian_table_slab_transmits_by_the_3d_distance_model() {
    let e0 = 10.0f32;
    let mut worst = 0.0f64;
    for d in [0.5f64, 1.0, 2.0] {
        let r = reference(
            &scene(&slab_toml("deon-skin", 40.0, d, e0), ".".as_ref(), "slab"),
            1.0,
        );
        assert!(r.transmission.is_none(), "a Gaussian table has no slab law");
        let (l, _) = r.radiance_at(&point_below(&r, 0.4, -0.3, 20.0));
        let r_max = r.profile.r_max;
        for c in 0..3 {
            let t3d: f64 = presets::DEON_SKIN
                .iter()
                .map(|(v, w)| {
                    w[c] * ((-d * d / (2.0 * v)).exp() - (-r_max * r_max / (2.0 * v)).exp())
                })
                .sum();
            let measured = l[c] as f64 * PI / e0 as f64;
            let err = measured / t3d - 1.0;
            worst = worst.max(err.abs());
            eprintln!(
                "slab deon-skin d = {d} mm channel {c}: front L pi / E = {measured:.5e}, T_3D(d) = {t3d:.5e} ({:+.4} %)",
                100.0 * err
            );
        }
    }
    // Measured 2.0e-5 at most (blue, 0.5 mm).
    assert!(worst < 6e-5, "worst {worst}");
}
