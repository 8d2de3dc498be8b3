//! The specular path against numbers known without the renderer (issue 13 item 22): the Kelemen /
//! Szirmay-Kalos lobe (GPU Gems 3 ch. 14.3) with the Beckmann table, Schlick's Fresnel and the
//! shadow test, and the energy it takes from the diffuse light on the way in and on the way out.
//! The references are `skin_render::tables`' analytic BRDF (`ks_specular_brdf`) and its specular
//! albedo (`specular_albedo`, checked against a brute-force hemisphere integral in
//! `crates/skin-render/tests/tables.rs`), never the lookup tables the shaders read.
//!
//! 1. The lobe's total reflectance. A plane of albedo 0 (so no diffuse light), a point light h mm
//!    above it, the camera far overhead. A pixel at x shows rho_s E(x) f_r(L(x), V) with
//!    E = I cos(theta_L) / d^2; since the solid angle of the light's direction moves by
//!    d(omega) = cos(theta_L) dA / d^2 across the plane, sum L(x) cos(theta_L) dA / (rho_s I) is
//!    int f_r cos(theta_L) d(omega_L): the specular albedo at V, 1 - rho_dt(N.V), by reciprocity.
//!    V turns across the image too, by h / D of L's turn (camera D mm away), which narrows the
//!    lobe by that much along each axis (0.6 % in all here). So the GPU's image is checked per
//!    pixel and in total against the analytic BRDF with each pixel's own V, and the same sum with
//!    V held at N against the albedo, which shows the image holds the whole lobe. For m = 0.1
//!    (the table's hardest peak), 0.2 and 0.3.
//! 2. Both rho_dt factors. A white plane of d'Eon's skin (weights summing to 1, so Rd = 1) under
//!    a directional light at 60 degrees, seen at 70 degrees, rho_s = 1 so the factors are large:
//!    L = E cos(theta_L) [t(L) t(V) / <t> Rd / pi + rho_s f_r(L, V)], with t(mu) =
//!    max(0, 1 - rho_s a(mu)), a the specular albedo, and <t> = 2 int t(mu) mu dmu its
//!    cosine-weighted mean: the exit factor is the angular shape only, since Rd already counts only
//!    the light that left (`shaders/final.frag`). Without the exit factor the image is <t> / t(V)
//!    off; with it unnormalised (the chapter's form, the renderer before), 1 / <t> too dark.

use std::f64::consts::PI;
use std::path::Path;

use glam::DVec3;
use skin_render::tables::{ks_specular_brdf, specular_albedo, SKIN_F0};
use skin_tests::{exit_factor_mean, final_image, pixel_on_plane_z0, render, scene};

fn normalise(v: DVec3) -> [f64; 3] {
    v.normalize().to_array()
}

/// Camera straight above the origin at height `dist` mm (up = +y), square image of `size` px:
/// the point of z = 0 at the centre of pixel (x, y), in f64, and the area of a pixel there.
fn overhead_pixel(dist: f64, fov_y_deg: f64, size: usize, x: usize, y: usize) -> (DVec3, f64) {
    let half = (0.5 * fov_y_deg).to_radians().tan() * dist;
    let ndc = |i: usize| (i as f64 + 0.5) / size as f64 * 2.0 - 1.0;
    // Vulkan: the top row (y = 0) shows +up.
    let p = DVec3::new(ndc(x) * half, -ndc(y) * half, 0.0);
    (p, (2.0 * half / size as f64).powi(2))
}

/// Measured: totals within 0.22 % of the analytic BRDF's, pixels above 1 % of the peak within
/// 1.42 % (m = 0.1: the Beckmann table's interpolation in the lobe's tail, its f16, and the
/// image's f16).
const TOTAL_TOL: f64 = 6e-3;
const PIXEL_TOL: f64 = 3.5e-2;

#[test]
fn specular_lobe_reflects_its_albedo() {
    let (h, intensity, rho_s) = (20.0f64, 4000.0f64, 1.0f64);
    let (dist, fov) = (6875.0f64, 1.0f64);
    for m in [0.1f64, 0.2, 0.3] {
        let text = format!(
            r#"
            [camera]
            position = [0.0, 0.0, {dist}]
            target = [0.0, 0.0, 0.0]
            fov_y_deg = {fov}
            width = 512
            height = 512
            [[light]]
            kind = "point"
            position = [0.0, 0.0, {h}]
            intensity = [{intensity}, {intensity}, {intensity}]
            [environment]
            constant = [0.0, 0.0, 0.0]
            [mesh]
            primitive = "plane"
            size = [240.0, 240.0]
            segments = 4
            [material]
            preset = "deon-skin"
            albedo = [0.0, 0.0, 0.0]
            mix = 0.5
            rho_s = {rho_s}
            roughness = {m}
            [render]
            irradiance_size = 256
            shadow_size = 1024
            tsm = false
            specular = true
            "#
        );
        let label = format!("specular_lobe_m{m}");
        let s = scene(&text, Path::new("."), &label);
        let r = render(&label, &s, &[0]);
        let img = final_image(&r.frames[0]);
        let (light, eye) = (DVec3::new(0.0, 0.0, h), DVec3::new(0.0, 0.0, dist));
        // The f64 pixel positions agree with the tests' f32 unprojection where it is exact.
        let q = pixel_on_plane_z0(&s.camera, 40, 300).unwrap().as_dvec3();
        assert!(
            (overhead_pixel(dist, fov, 512, 40, 300).0 - q).length() < 0.05,
            "{q}"
        );

        let (mut gpu, mut analytic, mut fixed_v, mut peak) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        let mut pixels = Vec::new();
        for y in 0..img.height {
            for x in 0..img.width {
                let (p, area) = overhead_pixel(dist, fov, img.width, x, y);
                let (to_light, to_eye) = (light - p, eye - p);
                let (l, v) = (normalise(to_light), normalise(to_eye));
                let e = intensity * l[2] / to_light.length_squared();
                let want = rho_s * e * ks_specular_brdf(l, v, m, SKIN_F0);
                let got = img.get(x, y)[0] as f64;
                let weight = l[2] * area / (rho_s * intensity);
                gpu += got * weight;
                analytic += want * weight;
                fixed_v += rho_s * e * ks_specular_brdf(l, [0.0, 0.0, 1.0], m, SKIN_F0) * weight;
                peak = peak.max(want);
                pixels.push((got, want));
            }
        }
        let worst = pixels
            .iter()
            .filter(|(_, want)| *want > 0.01 * peak)
            .map(|(got, want)| (got / want - 1.0).abs())
            .fold(0.0f64, f64::max);
        let albedo = specular_albedo(1.0, m, SKIN_F0, 256, 512);
        eprintln!(
            "specular lobe m = {m}: sum L cos dA / (rho_s I) = {gpu:.5} (GPU), {analytic:.5} \
             (analytic BRDF, each pixel's V), {fixed_v:.5} (V = N); specular albedo at N.V = 1: \
             {albedo:.5}; GPU vs analytic {:+.3} %; V = N vs albedo {:+.3} %; GPU vs albedo \
             {:+.3} %; worst pixel above 1 % of the peak {:.3} %",
            100.0 * (gpu / analytic - 1.0),
            100.0 * (fixed_v / albedo - 1.0),
            100.0 * (gpu / albedo - 1.0),
            100.0 * worst
        );
        // The image holds the lobe (measured within 0.104 %).
        assert!(
            (fixed_v / albedo - 1.0).abs() < 2.5e-3,
            "m = {m}: {fixed_v} vs {albedo}"
        );
        assert!(
            (gpu / analytic - 1.0).abs() < TOTAL_TOL,
            "m = {m}: {gpu} vs {analytic}"
        );
        assert!(worst < PIXEL_TOL, "m = {m}: worst pixel {worst}");
    }
}

#[test]
fn diffuse_light_pays_for_the_specular_on_the_way_in_and_out() {
    let (theta_l, theta_v) = (60f64.to_radians(), 70f64.to_radians());
    let (m, rho_s, e0, dist) = (0.3f64, 1.0f64, 1.0f64, 3000.0f64);
    let travel = [-theta_l.sin(), 0.0, -theta_l.cos()];
    let eye = [0.0, -dist * theta_v.sin(), dist * theta_v.cos()];
    let text = format!(
        r#"
        [camera]
        position = {eye:?}
        target = [0.0, 0.0, 0.0]
        up = [0.0, 0.0, 1.0]
        fov_y_deg = 1.0
        width = 96
        height = 96
        [[light]]
        kind = "directional"
        direction = {travel:?}
        irradiance = [{e0}, {e0}, {e0}]
        [environment]
        constant = [0.0, 0.0, 0.0]
        [mesh]
        primitive = "plane"
        size = [200.0, 200.0]
        segments = 4
        [material]
        preset = "deon-skin"
        albedo = [1.0, 1.0, 1.0]
        mix = 0.5
        rho_s = {rho_s}
        roughness = {m}
        [render]
        irradiance_size = 256
        shadow_size = 1024
        tsm = false
        specular = true
        "#
    );
    let s = scene(&text, Path::new("."), "specular_rho_dt");
    let r = render("specular_rho_dt", &s, &[0]);
    let img = final_image(&r.frames[0]);
    let rd: Vec<f64> = (0..3)
        .map(|c| r.material.gaussians.iter().map(|g| g.1[c] as f64).sum())
        .collect();
    let a = |mu: f64| specular_albedo(mu, m, SKIN_F0, 256, 512);
    let factor = |mu: f64| (1.0 - rho_s * a(mu)).max(0.0);
    let mean = exit_factor_mean(rho_s, m);
    let (cam, l) = (&s.camera, [theta_l.sin(), 0.0, theta_l.cos()]);
    let eye = DVec3::from(eye);
    let (mut worst, mut worst_without_exit, mut worst_unnormalised) =
        (0.0f64, f64::INFINITY, f64::INFINITY);
    let (mut sum_got, mut sum_want, mut n) = (0.0, 0.0, 0.0);
    for y in 8..img.height - 8 {
        for x in 8..img.width - 8 {
            let p = pixel_on_plane_z0(cam, x, y).unwrap().as_dvec3();
            let v = normalise(eye - p);
            let e = e0 * l[2];
            let specular = e * rho_s * ks_specular_brdf(l, v, m, SKIN_F0);
            let diffuse = e * factor(l[2]) * factor(v[2]) / mean / PI;
            let texel = img.get(x, y);
            for (c, &rd_c) in rd.iter().enumerate() {
                let want = diffuse * rd_c + specular;
                let got = texel[c] as f64;
                worst = worst.max((got / want - 1.0).abs());
                let without = e * factor(l[2]) * rd_c / PI + specular;
                worst_without_exit = worst_without_exit.min((got / without - 1.0).abs());
                let unnormalised = diffuse * mean * rd_c + specular;
                worst_unnormalised = worst_unnormalised.min((got / unnormalised - 1.0).abs());
                sum_got += got;
                sum_want += want;
                n += 1.0;
            }
        }
    }
    eprintln!(
        "rho_dt both ways: N.L = {:.3}, N.V = {:.3}: factors {:.4} in, {:.4} out over its mean \
         {mean:.4} (rho_s = {rho_s}, m = {m}); mean radiance {:.5} vs {:.5}; worst pixel {:.3} %; \
         an image without the exit factor would be off by at least {:.1} %, with it unnormalised \
         by at least {:.1} %",
        l[2],
        theta_v.cos(),
        factor(l[2]),
        factor(theta_v.cos()),
        sum_got / n,
        sum_want / n,
        100.0 * worst,
        100.0 * worst_without_exit,
        100.0 * worst_unnormalised
    );
    assert!(
        factor(theta_v.cos()) < 0.9,
        "the exit factor must be large enough to see"
    );
    // Measured 0.42 %: the rho_dt table (32^2 texels, f16) against the exact albedo; the
    // unnormalised exit factor is at least 16.9 % off, none at all 13.1 %.
    assert!(worst < 1e-2, "worst pixel {worst}");
    assert!(worst_without_exit > 10.0 * worst);
    assert!(worst_unnormalised > 10.0 * worst);
}
