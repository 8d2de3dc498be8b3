//! Thin regions (GPU Gems 3 ch. 14.5; REFERENCE.md s. 3; issue 10 "Light through thin regions"): a
//! slab lit only from behind by a directional light, seen from the front. The front face gets no
//! direct light, so all its radiance comes through the translucent shadow map: (E / pi) T(d), the
//! back face being uniformly lit.
//! - A physical material (skin2) transmits by the slab law: T(d) = T_total(d) of a slab of the
//!   material d mm thick (the profile crate's multipole slab), at 1 to 6 mm. The ratio between
//!   thicknesses follows it and not the semi-infinite R(sqrt(r^2 + d^2)).
//! - A table of Gaussians (deon-skin) keeps the translucent shadow map's own model,
//!   T(d) = sum_i w_i e^(-d^2 / 2 v_i) (`cpu_reference::tsm_transmittance`).
//! - With TSM off the front is black.
//! - The procedural head's ear flap (a curved 3 mm flap, not a slab) lit from behind shows the
//!   slab law's colour at the thickness the translucent shadow map measured.
//! - The thickness is the slab's, along the normal, not the light's oblique path through it: a
//!   slab lit from behind at 0 and 50 degrees reads its own thickness and shows E cos T_total(d) / pi.
//! - The shadow maps and the TSM term in RGBA16 UNORM (issue 12, memory) against RGBA32F, their
//!   format before: the back-lit slab and the head lit from the front and from behind render the
//!   same to well under 0.5 % RMS, with 8 bytes less per shadow map and irradiance texel.

use std::f64::consts::PI;
use std::path::Path;

use skin_profile::{Boundary, Medium, Slab};
use skin_render::cpu_reference::{tsm_transmittance, RgbaImage};
use skin_render::formats::{TSM_FALLBACK, TSM_FORMAT};
use skin_render::renderer::{FrameOptions, GraphMemory, Renderer};
use skin_tests::{back_lit_slab_toml, dump, final_image, project, render, scene};

const E0: f64 = 10.0;

/// Mean front-face radiance over the central quarter of the image, and the material's Gaussians.
fn front_radiance(preset: &str, thickness: f32, tsm: bool) -> ([f64; 3], Vec<(f32, [f32; 3])>) {
    let label = format!("tsm_{preset}_d{thickness}_{tsm}");
    let render_settings = format!("irradiance_size = 256\ntsm = {tsm}");
    let text = back_lit_slab_toml(preset, thickness, E0, &render_settings);
    let s = scene(&text, Path::new("."), &label);
    let r = render(&label, &s, &[0]);
    (
        central_mean(&final_image(&r.frames[0])),
        r.material.gaussians,
    )
}

/// Mean radiance over the central quarter (pixels 48..80 on both axes) of the back-lit slab's 128²
/// image (skin_tests::back_lit_slab_toml): its front face, away from the edges.
fn central_mean(img: &RgbaImage) -> [f64; 3] {
    let (mut sum, mut n) = ([0.0f64; 3], 0.0);
    for y in 48..80 {
        for x in 48..80 {
            let c = img.get(x, y);
            for k in 0..3 {
                sum[k] += c[k] as f64;
            }
            n += 1.0;
        }
    }
    sum.map(|s| s / n)
}

#[test]
fn back_lit_slab_transmits_through_the_tsm_only() {
    let (d1, d2) = (1.0f32, 2.0f32);
    let (l1, g) = front_radiance("deon-skin", d1, true);
    let (l2, _) = front_radiance("deon-skin", d2, true);
    let (off, _) = front_radiance("deon-skin", d1, false);
    let (t1, t2) = (
        tsm_transmittance(d1 as f64, &g),
        tsm_transmittance(d2 as f64, &g),
    );
    eprintln!(
        "tsm: front radiance d = {d1} mm: {l1:.5?} (E T / pi = {:.5?}); d = {d2} mm: {l2:.5?} (E T / pi = {:.5?}); TSM off: {off:?}",
        t1.map(|t| E0 * t / PI),
        t2.map(|t| E0 * t / PI)
    );
    for c in 0..3 {
        let (ratio, want) = (l1[c] / l2[c], t1[c] / t2[c]);
        eprintln!(
            "tsm: channel {c}: L(1 mm) / L(2 mm) = {ratio:.4}, T(1) / T(2) = {want:.4} ({:+.2} %)",
            100.0 * (ratio / want - 1.0)
        );
        // Measured at most 0.06 % in the ratio, 0.09 % per thickness (f16 weights, the f16 target).
        assert!(
            (ratio / want - 1.0).abs() < 3e-3,
            "channel {c}: ratio {ratio} vs {want}"
        );
        for (l, t) in [(l1[c], t1[c]), (l2[c], t2[c])] {
            let want = E0 * t / PI;
            assert!(
                (l / want - 1.0).abs() < 3e-3,
                "channel {c}: {l} vs E T / pi = {want}"
            );
        }
        assert!(
            off[c].abs() < 1e-6,
            "TSM off: channel {c} = {} (no light may arrive)",
            off[c]
        );
    }
}

/// T_total(d) of a skin2 slab d mm thick with the material's smooth boundary on both faces (the
/// profile crate's multipole slab, independent of the renderer's table and its interpolation).
fn skin2_slab_total(d: f64) -> [f64; 3] {
    let (_, s, a, eta) = skin_profile::presets::JENSEN_MEASURED[1];
    let m = Medium::new(a, s, eta).unwrap();
    let slab = Slab::new(m, d, Boundary::Smooth { eta }, Boundary::Smooth { eta }).unwrap();
    slab.totals().1
}

#[test]
fn back_lit_slab_follows_the_slab_law() {
    // 4.5 mm lies between the thicknesses the table solves (interpolated in d).
    let thicknesses = [1.0f32, 2.0, 3.0, 4.5, 6.0];
    let mut rendered = Vec::new();
    let mut gaussians = Vec::new();
    for d in thicknesses {
        let (l, g) = front_radiance("skin2", d, true);
        rendered.push(l);
        gaussians = g;
    }
    let (mut worst, mut worst_ratio) = (0.0f64, 0.0f64);
    for (k, &d) in thicknesses.iter().enumerate() {
        let want = skin2_slab_total(d as f64).map(|t| E0 * t / PI);
        let semi = tsm_transmittance(d as f64, &gaussians).map(|t| E0 * t / PI);
        eprintln!(
            "slab law, skin2, d = {d} mm: front radiance {:.5?}, E T_total / pi {want:.5?} \
             (semi-infinite model: {semi:.5?})",
            rendered[k]
        );
        for c in 0..3 {
            let e = rendered[k][c] / want[c] - 1.0;
            worst = worst.max(e.abs());
            // Measured at most 0.94 % (blue, 6 mm): the table's f16 weights and interpolation in
            // d, the blur's edge, the f16 target.
            assert!(
                e.abs() < 0.02,
                "d = {d} mm, channel {c}: {} vs E T_total / pi = {} ({:+.2} %)",
                rendered[k][c],
                want[c],
                100.0 * e
            );
            // The semi-infinite model is 22 to 77 % off here, so this tells the laws apart.
            assert!(
                (semi[c] / want[c] - 1.0).abs() > 0.15,
                "d = {d} mm, channel {c}"
            );
        }
    }
    // Ratios to 1 mm: the slab law's against the semi-infinite model's.
    let (t1, s1) = (skin2_slab_total(1.0), tsm_transmittance(1.0, &gaussians));
    for (k, &d) in thicknesses.iter().enumerate().skip(1) {
        let (td, sd) = (
            skin2_slab_total(d as f64),
            tsm_transmittance(d as f64, &gaussians),
        );
        for c in 0..3 {
            let got = rendered[k][c] / rendered[0][c];
            let (slab, semi) = (td[c] / t1[c], sd[c] / s1[c]);
            eprintln!(
                "slab law, skin2, channel {c}: L({d}) / L(1) = {got:.4e}; slab law {slab:.4e} \
                 ({:+.2} %), semi-infinite {semi:.4e} ({:+.1} %)",
                100.0 * (got / slab - 1.0),
                100.0 * (semi / slab - 1.0)
            );
            worst_ratio = worst_ratio.max((got / slab - 1.0).abs());
            // Measured at most 1.4 % (blue, 6 mm).
            assert!((got / slab - 1.0).abs() < 0.03, "channel {c}, d = {d} mm");
        }
    }
    // The two laws are told apart: over 1 to 6 mm the semi-infinite ratio is off by 43 % (red), 39 %
    // (green) and 3.5x (blue).
    let (t6, s6) = (skin2_slab_total(6.0), tsm_transmittance(6.0, &gaussians));
    for c in 0..3 {
        let (slab, semi) = (t6[c] / t1[c], s6[c] / s1[c]);
        assert!(
            (semi / slab - 1.0).abs() > 0.3,
            "channel {c}: semi-infinite T(6)/T(1) {semi} vs slab {slab}"
        );
    }
    eprintln!(
        "slab law, skin2, 1 to 6 mm: worst {:.2} % per channel, {:.2} % in the ratios to 1 mm",
        100.0 * worst,
        100.0 * worst_ratio
    );
}

/// Issue 9: the slab law T(rho; d) wants the thickness along the normal; the translucent shadow map
/// measures the light's path through the object, d / cos(alpha) for a slab lit at alpha. A 2 mm
/// skin2 slab lit only from behind at alpha = 0 and 50 degrees (the path 2 and 3.11 mm) reads
/// 2 mm at the front face's centre (tsm_term), and its front shows the far face's irradiance
/// E cos(alpha) times T_total(2 mm) / pi, the multipole slab's closed form.
#[test]
fn oblique_back_light_reads_the_slab_thickness() {
    let d = 2.0f64;
    for alpha_deg in [0.0f64, 50.0] {
        let a = alpha_deg.to_radians();
        let label = format!("tsm_oblique_{alpha_deg}");
        let text = back_lit_slab_toml("skin2", d as f32, E0, "irradiance_size = 256").replace(
            "direction = [0.0, 0.0, 1.0]",
            &format!("direction = [{:.6}, 0.0, {:.6}]", a.sin(), a.cos()),
        );
        let s = scene(&text, Path::new("."), &label);
        let r = render(&label, &s, &[0]);
        let out = &r.frames[0];
        // The front face's centre: uv (0.24, 0.56) (`Mesh::slab`), texture row 1 - v.
        let term = dump(out, "tsm_term");
        let (tx, ty) = (
            (0.24 * term.width as f64) as usize,
            ((1.0 - 0.56) * term.height as f64) as usize,
        );
        let read = term.get(tx, ty)[0] as f64;
        let radiance = central_mean(&final_image(out));
        let want = skin2_slab_total(d).map(|t| E0 * a.cos() * t / PI);
        let path = skin2_slab_total(d / a.cos()).map(|t| E0 * a.cos() * t / PI);
        eprintln!(
            "oblique, {alpha_deg} degrees: thickness read {read:.4} mm (slab {d}, path {:.3}); front \
             {radiance:.5?}, E cos T_total(d) / pi {want:.5?}, at the path's length {path:.5?}",
            d / a.cos()
        );
        // Measured 2.0005 mm at 0 and 2.0447 at 50 degrees (the path read 3.11 mm before issue 9's
        // fix): bound 2.7x.
        assert!(
            (read - d).abs() < 0.12,
            "{alpha_deg} degrees: thickness {read} mm, slab {d} mm"
        );
        for c in 0..3 {
            let e = radiance[c] / want[c] - 1.0;
            eprintln!(
                "oblique, {alpha_deg} degrees, channel {c}: {:+.2} %",
                100.0 * e
            );
            // Measured at most 0.52 % (0 degrees) and 0.29 % (50 degrees); at the path's length the
            // slab law would give 24 to 64 % less at 50 degrees.
            assert!(
                e.abs() < 0.015,
                "{alpha_deg} degrees, channel {c}: {} vs {} ({:+.2} %)",
                radiance[c],
                want[c],
                100.0 * e
            );
            if alpha_deg > 0.0 {
                // The path's length is told apart: T_total(3.11 mm) is far below T_total(2 mm).
                assert!((path[c] / want[c] - 1.0).abs() > 0.1, "channel {c}");
            }
        }
    }
}

/// The far (u, v) the irradiance pass hands the final pass is the TSM texel's own value to the
/// TSM term's RGBA16 UNORM step: the nearest multiple of 1/65535, 1/128 of a texel at 512 and 1/16
/// at 4096 (issue 13 item 20: RGBA16F rounded it by 2^-11, half a texel at 1024 and two at 4096).
#[test]
fn tsm_term_keeps_the_far_uv_to_its_unorm_step() {
    let text = r#"
        [camera]
        position = [0.0, 0.0, 60.0]
        target = [0.0, 0.0, 0.0]
        width = 64
        height = 64
        [[light]]
        kind = "directional"
        direction = [0.0, 0.0, 1.0]
        irradiance = [1.0, 1.0, 1.0]
        [mesh]
        primitive = "slab"
        size = [40.0, 40.0]
        thickness = 2.0
        segments = 4
        [material]
        preset = "deon-skin"
        [render]
        irradiance_size = 512
        shadow_size = 512
        specular = false
        "#;
    let s = scene(text, Path::new("."), "tsm_uv_exact");
    let r = render("tsm_uv_exact", &s, &[0]);
    let out = &r.frames[0];
    let (tsm, term) = (
        skin_tests::dump(out, "tsm0"),
        skin_tests::dump(out, "tsm_term"),
    );
    // A (u, v) as RGBA16 UNORM stores it: round(65535 u).
    let step = |u: f32| (u as f64 * 65535.0).round() as u32;
    let stored: std::collections::HashSet<(u32, u32)> = tsm
        .data
        .iter()
        .filter(|t| t[3] > 0.5)
        .map(|t| (step(t[0]), step(t[1])))
        .collect();
    let (mut weighted, mut rounded, mut worst) = (0, 0, 0.0f32);
    let (mut off_step, mut exact_misses) = (0.0f64, 0);
    for t in term.data.iter().filter(|t| t[3] > 0.0) {
        weighted += 1;
        for u in [t[1], t[2]] {
            off_step = off_step.max((u as f64 * 65535.0 - step(u) as f64).abs());
        }
        let (ku, kv) = (step(t[1]) as i64, step(t[2]) as i64);
        if !stored.contains(&(ku as u32, kv as u32)) {
            exact_misses += 1;
        }
        let near = (-1..=1).any(|du| {
            (-1..=1).any(|dv| stored.contains(&((ku + du).max(0) as u32, (kv + dv).max(0) as u32)))
        });
        if !near {
            rounded += 1;
            if rounded > 50 {
                continue; // enough for the worst-case figure
            }
            let nearest = tsm
                .data
                .iter()
                .filter(|s| s[3] > 0.5)
                .map(|s| (s[0] - t[1]).abs().max((s[1] - t[2]).abs()))
                .fold(f32::INFINITY, f32::min);
            worst = worst.max(nearest);
        }
    }
    eprintln!(
        "tsm_term: {weighted} texels with a far (u, v); {rounded} not among the TSM's values to \
         1/65535 (of the first 50, worst {:.3} irradiance texels from the nearest); {exact_misses} \
         one step from the TSM's value rounded to nearest; stored values at most {off_step:.2e} \
         steps off a multiple of 1/65535",
        worst * 512.0
    );
    // The term's format is RGBA16 UNORM here (lavapipe has it): every value is k / 65535 to the
    // f32 the readback returns (half an f32 ulp below 1: 2^-25, 65535 * 2^-25 steps).
    assert!(
        off_step <= 65535.0 * 2f64.powi(-25) * 1.001,
        "{off_step} steps off 1/65535"
    );
    assert!(
        weighted > 1000,
        "only {weighted} texels receive transmission"
    );
    // Vulkan lets a float-to-unorm conversion round either way: one step (1/65535) at most.
    assert_eq!(
        rounded, 0,
        "far (u, v) more than one RGBA16 UNORM step from the TSM's on the way to the final pass"
    );
}

/// T_total(d) of a skin1 slab (the procedural head's ear flap material here).
fn skin1_slab_total(d: f64) -> [f64; 3] {
    let (_, s, a, eta) = skin_profile::presets::JENSEN_MEASURED[0];
    let m = Medium::new(a, s, eta).unwrap();
    let slab = Slab::new(m, d, Boundary::Smooth { eta }, Boundary::Smooth { eta }).unwrap();
    slab.totals().1
}

/// The right ear flap of the procedural head (`Mesh::procedural_head`: a flattened ellipsoid 3 mm
/// thick, tilted 30 degrees back), lit only from behind (light travelling +z, so only the flap's
/// inner face is lit), seen face-on from outside, white albedo, skin1. At the outer face's pole
/// the light crossed the chord of the ellipsoid along +z, 5.83 mm (analytic: the flap's semi-axes
/// 15 and 1.5 mm and the 30 degree tilt), which the pole's normal meets at cos = sin 30 degrees: the
/// thickness along the normal, the slab law's d, is 5.83 / 2 = 2.915 mm (issue 9; the flap is 3 mm
/// at its middle), and the pole shows the colour of the slab law at the thickness the translucent
/// shadow map measured there.
#[test]
fn ear_flap_shows_the_slab_law_colour() {
    let tilt = 30f64.to_radians();
    let thin = [tilt.cos(), 0.0, tilt.sin()];
    let across = [tilt.sin(), 0.0, -tilt.cos()];
    let center: [f64; 3] = std::array::from_fn(|k| [72.0, -5.0, -10.0][k] + 13.0 * across[k]);
    let pole: [f64; 3] = std::array::from_fn(|k| center[k] + 1.5 * thin[k]);
    let eye: [f64; 3] = std::array::from_fn(|k| pole[k] + 100.0 * thin[k]);
    let text = format!(
        r#"
        [camera]
        position = {eye:?}
        target = {pole:?}
        fov_y_deg = 24.0
        width = 128
        height = 128
        [[light]]
        kind = "directional"
        direction = [0.0, 0.0, 1.0]
        irradiance = [{E0}, {E0}, {E0}]
        [environment]
        constant = [0.0, 0.0, 0.0]
        [mesh]
        primitive = "head"
        [material]
        preset = "skin1"
        albedo = [1.0, 1.0, 1.0]
        [render]
        irradiance_size = 1024
        shadow_size = 1024
        specular = false
        "#
    );
    let s = scene(&text, Path::new("."), "tsm_ear");
    let r = render("tsm_ear", &s, &[0]);
    let out = &r.frames[0];
    let img = final_image(out);
    let dir = skin_tests::temp_dir("tsm_ear");
    let peak = img
        .data
        .iter()
        .map(|c| c[0])
        .fold(0.0f32, f32::max)
        .max(1e-6);
    skin_tests::write_png(
        &dir.join("ear_final.png"),
        img.width as u32,
        img.height as u32,
        |x, y| {
            let c = img.get(x as usize, y as usize);
            c.map(|v| (255.0 * (v / peak).clamp(0.0, 1.0).powf(1.0 / 2.2)) as u8)[..3]
                .try_into()
                .unwrap()
        },
    );
    eprintln!(
        "ear: final image in {}",
        dir.join("ear_final.png").display()
    );

    // The thickness the TSM measured at the outer pole's texel: (u, v) = (0.02 + 0.115, 0.875),
    // row 0 at v = 1.
    let term = dump(out, "tsm_term");
    let (tx, ty) = (
        (0.135 * term.width as f64) as usize,
        ((1.0 - 0.875) * term.height as f64) as usize,
    );
    let d = term.get(tx, ty)[0] as f64;
    eprintln!("ear: thickness at the outer pole {d:.3} mm (chord 5.83 mm x cos 60 = 2.915 mm)");
    // Measured 2.898 mm (0.017 off): bound 2.9x. Along the light ray it read 5.801 (the chord).
    assert!((d - 2.915).abs() < 0.05, "TSM thickness {d} mm at the pole");

    let cam = &s.camera;
    let p = project(cam, glam::Vec3::from(pole.map(|x| x as f32))).unwrap();
    let (px, py) = (p[0] as usize, p[1] as usize);
    let (mut sum, mut n) = ([0.0f64; 3], 0.0);
    for y in py - 2..=py + 2 {
        for x in px - 2..=px + 2 {
            let c = img.get(x, y);
            for k in 0..3 {
                sum[k] += c[k] as f64;
            }
            n += 1.0;
        }
    }
    let semi = tsm_transmittance(d, &r.material.gaussians);
    // The irradiance where that light entered (the inner face, white albedo: grey), for the
    // radiance the slab law predicts, E T_total(d) / pi. The far (u, v) is in texture
    // coordinates (row = v N).
    let t = term.get(tx, ty);
    let irr = dump(out, "irradiance");
    // The chord from the pole along -z leaves the flap 5.04 mm across and 1.41 mm deep, where the
    // inner face's normal makes cos = 0.5306 with the light.
    const ENTRY_E: f64 = E0 * 0.5306;
    let e_in = irr.get(
        (t[1] as f64 * irr.width as f64) as usize,
        (t[2] as f64 * irr.height as f64) as usize,
    )[0] as f64;
    let radiance = sum.map(|s| s / n);
    let predicted = skin1_slab_total(d).map(|t| e_in * t / PI);
    eprintln!(
        "ear: irradiance where the light entered {e_in:.3} (E cos = {ENTRY_E:.3} at the chord's \
         entry point); radiance at the pole {radiance:.4?}, E T_total(d) / pi {predicted:.4?}"
    );
    // Measured +0.26 %: the far (u, v) is where the light entered.
    assert!(
        (e_in / ENTRY_E - 1.0).abs() < 0.01,
        "irradiance {e_in} where the light entered"
    );
    // The colour as ratios to red: green / red and blue / red, rendered against the slab law
    // (measured +0.7 % and +2.3 %: the thickness is blurred per Gaussian over a curved flap, not a
    // slab; +6.6 % and +10 % when the thickness was the light's path) and the semi-infinite model
    // (-43 % and +4.6 %).
    for (c, limit) in [(1, 0.02), (2, 0.06)] {
        let (got, slab, semi) = (
            radiance[c] / radiance[0],
            predicted[c] / predicted[0],
            semi[c] / semi[0],
        );
        eprintln!(
            "ear: channel {c} / red: rendered {got:.4e}, slab law {slab:.4e} ({:+.1} %), \
             semi-infinite {semi:.4e} ({:+.1} %)",
            100.0 * (got / slab - 1.0),
            100.0 * (semi / slab - 1.0)
        );
        assert!(
            (got / slab - 1.0).abs() < limit,
            "channel {c} / red: {got} vs {slab}"
        );
        // The laws are told apart in green (semi-infinite -43 %); in blue they agree to 4.6 % at
        // this thickness.
        if c == 1 {
            assert!(
                (semi / slab - 1.0).abs() > 0.3,
                "the laws differ: {semi} vs {slab}"
            );
        }
    }
    // The red radiance against E T_total(d) / pi with the irradiance where the light entered:
    // measured -2.1 % (+4.5 % with the path's length).
    let e = radiance[0] / predicted[0] - 1.0;
    assert!(
        e.abs() < 0.05,
        "red: {} vs {} ({:+.1} %)",
        radiance[0],
        predicted[0],
        100.0 * e
    );
}

/// One frame of `scene` with the shadow maps and the TSM term in `TSM_FORMAT` and one with them
/// in RGBA32F (same
/// renderer): the RMS of their difference over the RMS of the RGBA32F image, and each frame's
/// graph memory. `None` (after a SKIPPED line) where the device lacks the smaller format.
///
/// The final pass filters the shadow maps per pixel here (`set_texture_space_shadows(false)`), so
/// that every map lives until the final pass: with the specular's shadows in texture space (the
/// default) the maps die after the irradiance pass, and in RGBA32F the accumulated sum (RGBA32F
/// too) takes over one map's device image, which hides part of the saving in the aliased bytes.
fn term_format_change(label: &str, text: &str) -> Option<(f64, GraphMemory, GraphMemory)> {
    let s = scene(text, Path::new("."), label);
    let ctx = skin_vk::testing::test_context(label);
    let mut r = Renderer::new(&ctx, &s).expect("renderer");
    r.set_texture_space_shadows(false);
    let frame = |r: &mut Renderer| {
        let options = FrameOptions {
            readback: true,
            dump_passes: false,
        };
        let out = r.render(&ctx, 0, options).expect("frame");
        (out.image, r.graph_memory())
    };
    let skipped = r.tsm_note().map(str::to_owned);
    let small = frame(&mut r);
    assert_eq!(r.tsm_format(), TSM_FORMAT);
    r.set_full_precision_tsm(true);
    assert_eq!(r.tsm_format(), TSM_FALLBACK);
    let full = frame(&mut r);
    r.destroy(&ctx);
    ctx.finish().expect("validation messages or leaks");
    if let Some(why) = skipped {
        eprintln!("SKIPPED: {label}: {why}");
        return None;
    }
    let (mut diff2, mut full2) = (0.0f64, 0.0f64);
    for (a, b) in small.0.chunks_exact(4).zip(full.0.chunks_exact(4)) {
        for k in 0..3 {
            diff2 += ((a[k] - b[k]) as f64).powi(2);
            full2 += (b[k] as f64).powi(2);
        }
    }
    assert!(full2 > 0.0, "{label}: a black image");
    Some(((diff2 / full2).sqrt(), small.1, full.1))
}

/// Issue 12 (memory): the shadow maps and the TSM term in RGBA16 UNORM instead of RGBA32F. The
/// image is the same to well under the issue's 0.5 % RMS ((u, v) to 2^-16 of the map, a map's
/// distance to 2^-16 of the mesh's box along the light, the term's weight to 2^-16), and the
/// graph holds exactly 8 bytes less per shadow map texel and per irradiance texel (16 to 8 bytes
/// a texel; these images share no device image with another description).
#[test]
fn tsm_images_in_unorm16_render_as_rgba32f_with_half_their_memory() {
    let slab = back_lit_slab_toml("skin2", 2.0, E0, "irradiance_size = 256");
    // The procedural head from the front-left, a key light in front and a back light whose
    // light reaches the ears and nose through the TSM (the paper's two lights).
    let head = r#"
        [camera]
        position = [120.0, 20.0, 420.0]
        target = [0.0, 0.0, 0.0]
        fov_y_deg = 35.0
        width = 160
        height = 160
        [[light]]
        kind = "directional"
        direction = [-0.3, -0.2, -1.0]
        irradiance = [3.0, 3.0, 3.0]
        [[light]]
        kind = "directional"
        direction = [0.2, 0.0, 1.0]
        irradiance = [6.0, 6.0, 6.0]
        [mesh]
        primitive = "head"
        [material]
        preset = "skin1"
        [render]
        irradiance_size = 512
        shadow_size = 512
        "#;
    // Bounds: the issue's 0.5 %, and near 3x what lavapipe measured (head 1.79e-4; slab 1.56e-5
    // since the blur's closed-form tap step of 2026-12-24, exactly 0 with the fixed-point step
    // before it: the slab's (u, v), distances and weights quantise to the same values either way,
    // so what is left is how the blurred irradiance varies between the two lookups' positions).
    let mut worst = 0.0f64;
    // (label, scene, irradiance texels, shadow map texels, bound)
    for (label, text, n, maps, bound) in [
        (
            "term_format_slab",
            slab.as_str(),
            256u64 * 256,
            256u64 * 256,
            5e-5,
        ),
        ("term_format_head", head, 512 * 512, 2 * 512 * 512, 5e-4),
    ] {
        let Some((rms, small, full)) = term_format_change(label, text) else {
            continue;
        };
        eprintln!(
            "{label}: RGBA16 UNORM vs RGBA32F shadow maps and term: {:.2e} RMS of the image; graph transients \
             {:.2} MiB vs {:.2} MiB ({:.2} vs {:.2} MiB unaliased)",
            rms,
            small.transient_bytes as f64 / 1048576.0,
            full.transient_bytes as f64 / 1048576.0,
            small.unaliased_transient_bytes as f64 / 1048576.0,
            full.unaliased_transient_bytes as f64 / 1048576.0,
        );
        assert_eq!(
            full.transient_bytes - small.transient_bytes,
            8 * (n + maps),
            "{label}"
        );
        assert_eq!(
            full.unaliased_transient_bytes - small.unaliased_transient_bytes,
            8 * (n + maps),
            "{label}"
        );
        assert!(rms < bound, "{label}: {rms:.2e} RMS");
        worst = worst.max(rms);
    }
    assert!(
        worst < 0.005,
        "the smaller term moves the image by {worst:.2e} RMS"
    );
}

/// `[render] tsm = false` turns off only the light through thin regions, not shadowing: the shadow
/// map is drawn and read either way. A 20 mm plate 20 mm above an 80 mm ground, both facing up, a
/// directional light from 45 degrees (travelling +x), seen from above, d'Eon's table, white albedo,
/// no environment, both methods:
/// - with TSM off, the ground beside the plate shows E cos 45 Rd / pi (Rd = the sum of the table's
///   weights) and the middle of the plate's shadow (10 mm from its edges, 3.7 sigma of the widest
///   Gaussian, whose light beyond that is 1e-4) is dark;
/// - every surface here faces the light, so nothing receives light through the object, and TSM on
///   renders the same image bit for bit (what it adds is only for surfaces facing away from a light,
///   `back_lit_slab_transmits_through_the_tsm_only`).
#[test]
fn tsm_off_still_shadows_and_changes_only_transmission() {
    let dir = skin_tests::temp_dir("tsm-shadow");
    skin_tests::write_plate_over_ground(&dir);
    let e0 = 2.0f64;
    let toml = |method: &str, tsm: bool| {
        skin_tests::plate_over_ground_toml(
            96,
            e0,
            "albedo = [1.0, 1.0, 1.0]",
            &format!("method = \"{method}\"\nspecular = false\ntsm = {tsm}"),
        )
    };
    let rd: [f64; 3] = std::array::from_fn(|c| {
        skin_profile::presets::DEON_SKIN
            .iter()
            .map(|(_, w)| w[c])
            .sum()
    });
    for method in ["texture", "screen"] {
        let label = format!("tsm_shadow_{method}");
        let images: Vec<_> = [false, true]
            .iter()
            .map(|&tsm| {
                let s = scene(&toml(method, tsm), &dir, &label);
                let r = render(&label, &s, &[0]);
                (s, final_image(&r.frames[0]))
            })
            .collect();
        let (s, off) = (&images[0].0, &images[0].1);
        // Mean radiance over the 5 x 5 pixels around a ground point.
        let around = |p: [f32; 3]| -> [f64; 3] {
            let [px, py] = project(&s.camera, glam::Vec3::from(p)).expect("in view");
            let (cx, cy) = (px as usize, py as usize);
            let mut m = [0.0f64; 3];
            for y in cy - 2..=cy + 2 {
                for x in cx - 2..=cx + 2 {
                    let v = off.get(x, y);
                    for c in 0..3 {
                        m[c] += v[c] as f64 / 25.0;
                    }
                }
            }
            m
        };
        let lit_want: [f64; 3] = std::array::from_fn(|c| e0 * 0.5f64.sqrt() * rd[c] / PI);
        let umbra = around([20.0, 0.0, 0.0]);
        for p in [[-25.0f32, 0.0, 0.0], [20.0, 25.0, 0.0]] {
            let lit = around(p);
            for c in 0..3 {
                let e = lit[c] / lit_want[c] - 1.0;
                eprintln!(
                    "{method}, TSM off: lit ground at {p:?}, channel {c}: {:.5} vs E cos45 Rd / pi = {:.5} ({:+.3} %)",
                    lit[c],
                    lit_want[c],
                    100.0 * e
                );
                // Measured -0.10 % at most (the f16 target).
                assert!(
                    e.abs() < 3e-3,
                    "{method}: lit ground {p:?} channel {c}: {e}"
                );
            }
        }
        for c in 0..3 {
            eprintln!(
                "{method}, TSM off: middle of the plate's shadow, channel {c}: {:.3e} ({:.4} of the lit value)",
                umbra[c],
                umbra[c] / lit_want[c]
            );
            // Measured 1.1e-4 of the lit value in red (the widest Gaussians' light from the
            // shadow's edges), 0 in green and blue.
            assert!(
                umbra[c] < 3e-4 * lit_want[c],
                "{method}: TSM off must still shadow: channel {c} = {} in the umbra",
                umbra[c]
            );
        }
        let on = &images[1].1;
        let differ = on
            .data
            .iter()
            .zip(&off.data)
            .filter(|(a, b)| a != b)
            .count();
        eprintln!(
            "{method}: TSM on vs off: {differ} of {} pixels differ",
            on.data.len()
        );
        assert_eq!(differ, 0, "{method}: TSM on changed light-facing surfaces");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
