//! The final pass's specular shadows from the irradiance pass's texture-space shadow visibility
//! (issue 12, `Renderer::set_texture_space_shadows`, default on) against the same 3x3 PCF taken
//! per pixel in the final pass (off), under validation + sync validation:
//!
//! 1. A 20 mm plate 20 mm above an 80 mm ground (`skin_tests::write_plate_over_ground`), a
//!    directional light from 45 degrees, seen from above, albedo 0 so that the image is the
//!    specular alone: L = rho_s E0 cos(theta_L) f_r(L, V) (the Kelemen / Szirmay-Kalos lobe,
//!    `skin_render::tables::ks_specular_brdf`) where lit, 0 in the plate's shadow. Both ways the
//!    lit ground matches the analytic lobe with each pixel's own V and the umbra is exactly 0;
//!    the visibility map holds 1 on the lit ground, 0 in the umbra, and everywhere a 9-tap PCF
//!    value k / 9 to within half an 8-bit step; across the shadow's edges the specular summed
//!    over the pixels moves by less than the bound below (the edge is interpolated from texels
//!    instead of filtered at each pixel).
//! 2. The head scan (the default scene: two lights, TSM) at the paper's row: the whole image on
//!    vs off, relative RMS over the lit pixels, within the bound below; the two-light sphere
//!    (convex: nothing shadows its specular) the same image bit for bit.

use glam::Vec3;
use skin_render::renderer::FrameOutput;
use skin_render::tables::{ks_specular_brdf, SKIN_F0};
use skin_render::Scene;
use skin_tests::{
    dump, final_image, head_at_paper_row, pixel_on_plane_z0, project, relative_rms, render_with,
    scene, TwoLightSphere,
};

/// Frame 0 with texture-space shadows on, frame 1 off (every intermediate dumped), on one
/// renderer; validation messages or leaks fail.
fn render_both(label: &str, scene: &Scene) -> (FrameOutput, FrameOutput) {
    let r = render_with(label, scene, &[0, 1], |r, f| {
        r.set_texture_space_shadows(f == 0)
    });
    let [on, off]: [FrameOutput; 2] = r.frames.try_into().expect("two frames");
    (on, off)
}

#[test]
fn plate_shadow_on_the_specular_from_texture_space_matches_the_lobe_and_the_per_pixel_pcf() {
    let dir = skin_tests::temp_dir("texture-shadows");
    skin_tests::write_plate_over_ground(&dir);
    let (e0, rho_s, m) = (2.0f64, 1.0f64, 0.4f64);
    let toml = skin_tests::plate_over_ground_toml(
        384,
        e0,
        &format!("albedo = [0.0, 0.0, 0.0]\nmix = 0.5\nrho_s = {rho_s}\nroughness = {m}"),
        "specular = true\ntsm = false",
    );
    let s = scene(&toml, &dir, "texture_shadows_plate");
    let (on_frame, off_frame) = render_both("texture_shadows_plate", &s);
    let (on, off) = (final_image(&on_frame), final_image(&off_frame));
    let cam = &s.camera;
    let to_light = [-0.5f64.sqrt(), 0.0, 0.5f64.sqrt()];
    let eye = glam::DVec3::new(0.0, 0.0, 160.0);
    // The lobe at the ground point seen through pixel (x, y): rho_s E0 cos(theta_L) f_r(L, V).
    let lobe = |x: usize, y: usize| -> f64 {
        let p = pixel_on_plane_z0(cam, x, y)
            .expect("on the ground")
            .as_dvec3();
        let v = (eye - p).normalize().to_array();
        rho_s * e0 * to_light[2] * ks_specular_brdf(to_light, v, m, SKIN_F0)
    };
    let pixel = |p: [f32; 3]| {
        let [px, py] = project(cam, Vec3::from(p)).expect("in view");
        (px as usize, py as usize)
    };

    // Lit ground (left of the plate's shadow and beside it) and the umbra (the shadow's middle,
    // 10 mm from its edges; the shadow of the plate at z = 20 falls 20 mm along +x).
    let mut worst_lit = 0.0f64;
    for p in [[-25.0f32, 0.0, 0.0], [20.0, 25.0, 0.0], [-20.0, -25.0, 0.0]] {
        let (cx, cy) = pixel(p);
        for y in cy - 2..=cy + 2 {
            for x in cx - 2..=cx + 2 {
                let want = lobe(x, y);
                for (tag, img) in [("on", &on), ("off", &off)] {
                    let got = f64::from(img.get(x, y)[0]);
                    let e = got / want - 1.0;
                    worst_lit = worst_lit.max(e.abs());
                    assert!(
                        e.abs() < 3.5e-2,
                        "{tag}: lit ground at pixel ({x}, {y}): {got} vs the lobe {want} ({e:+.4})"
                    );
                }
                assert_eq!(on.get(x, y), off.get(x, y), "lit pixel ({x}, {y})");
            }
        }
    }
    let (cx, cy) = pixel([20.0, 0.0, 0.0]);
    for y in cy - 2..=cy + 2 {
        for x in cx - 2..=cx + 2 {
            for (tag, img) in [("on", &on), ("off", &off)] {
                assert_eq!(
                    img.get(x, y)[..3],
                    [0.0; 3],
                    "{tag}: umbra pixel ({x}, {y})"
                );
            }
        }
    }

    // The visibility map: light 0's PCF value in red, 1 (no light) in the others.
    let vis = dump(&on_frame, "shadow_visibility");
    let coverage = dump(&on_frame, "irradiance");
    let n = vis.width;
    let texel = |p: [f32; 2]| {
        // The ground's UV island is [0, 0.45]^2 over x, y in [-40, 40] mm; the texture's top
        // row is v = 1.
        let uv = p.map(|c| (c + 40.0) / 80.0 * 0.45);
        (
            (uv[0] * n as f32) as usize,
            ((1.0 - uv[1]) * n as f32) as usize,
        )
    };
    let (mut covered, mut fractional, mut worst_step) = (0usize, 0usize, 0.0f64);
    for (t, c) in vis.data.iter().zip(&coverage.data) {
        if c[3] <= 0.0 {
            continue;
        }
        covered += 1;
        let k = (f64::from(t[0]) * 9.0).round();
        worst_step = worst_step.max((f64::from(t[0]) - k / 9.0).abs() * 255.0);
        fractional += usize::from(k > 0.0 && k < 9.0);
        assert_eq!(t[1..], [1.0; 3], "unused lights' visibility");
    }
    for (p, want) in [([-25.0, 0.0], 1.0), ([20.0, 25.0], 1.0), ([20.0, 0.0], 0.0)] {
        let (tx, ty) = texel(p);
        for y in ty - 3..=ty + 3 {
            for x in tx - 3..=tx + 3 {
                assert_eq!(
                    vis.get(x, y)[0],
                    want,
                    "visibility at texel ({x}, {y}) near {p:?}"
                );
            }
        }
    }

    // Across the shadow's edges: the specular summed over the ground x in [0, 40], y in
    // [-20, 20] mm (both edges along y and along x, lit, penumbra and umbra).
    let (x0, y1) = pixel([0.0, -20.0, 0.0]);
    let (x1, y0) = pixel([40.0, 20.0, 0.0]);
    let (ymin, ymax) = (y0.min(y1), y0.max(y1));
    let (mut sum_on, mut sum_off, mut sum_lobe, mut edge_pixels) = (0.0, 0.0, 0.0, 0);
    for y in ymin..=ymax {
        for x in x0..=x1 {
            let (a, b) = (f64::from(on.get(x, y)[0]), f64::from(off.get(x, y)[0]));
            sum_on += a;
            sum_off += b;
            sum_lobe += lobe(x, y);
            edge_pixels += usize::from(a != b);
        }
    }
    let moved = sum_on / sum_off - 1.0;
    eprintln!(
        "plate: lit ground within {:.3} % of the lobe (both ways); visibility map: {covered} \
         covered texels, {fractional} between 0 and 1, within {worst_step:.3} of an 8-bit step \
         of k / 9; shadow edges (x 0..40, y -20..20 mm): specular summed {sum_on:.4} on, \
         {sum_off:.4} off ({:+.3} %), unshadowed {sum_lobe:.4}; {edge_pixels} pixels differ",
        100.0 * worst_lit,
        100.0 * moved
    );
    assert!(
        covered > 50_000 && fractional > 100,
        "{covered}, {fractional}"
    );
    assert!(
        worst_step <= 0.5 + 1e-3,
        "{worst_step} 8-bit steps from k / 9"
    );
    assert!(sum_off < 0.9 * sum_lobe, "the region holds the shadow");
    assert!(edge_pixels > 0, "the edges are interpolated differently");
    assert!(moved.abs() < PLATE_EDGE_SUM, "{moved}");
    std::fs::remove_dir_all(&dir).ok();
}

/// The whole image on vs off within `bound` (relative RMS over the lit pixels); `None`: equal
/// bit for bit.
fn check_whole_image(label: &str, scene: &Scene, bound: Option<f64>, min_pixels: usize) {
    let (on, off) = render_both(label, scene);
    let (rel, pixels) = relative_rms(&final_image(&on), &final_image(&off));
    eprintln!(
        "{label}: texture-space vs per-pixel specular shadows: relative RMS {:.6} % over {pixels} px \
         (bound {bound:?})",
        100.0 * rel,
    );
    assert!(pixels >= min_pixels, "{label}: only {pixels} lit pixels");
    match bound {
        Some(bound) => {
            assert!(rel > 0.0, "{label}: the switch changed nothing");
            assert!(rel <= bound, "{label}: {:.4} % RMS", 100.0 * rel);
        }
        None => assert_eq!(rel, 0.0, "{label}: not the same image"),
    }
}

#[test]
fn head_scan_texture_space_shadows_match_the_per_pixel_pcf() {
    check_whole_image(
        "texture_shadows_head",
        &head_at_paper_row(false),
        Some(HEAD_RMS),
        200_000,
    );
}

/// A convex sphere shadows none of itself where the specular lobe reaches (N.L > 0 at the
/// shading normal, the shadow test's bias covers the terminator): every texel there holds 9 lit
/// taps of 9, which 8 bits store exactly, so both ways give the same image bit for bit.
#[test]
fn two_light_sphere_texture_space_shadows_are_the_per_pixel_pcf_exactly() {
    let s = TwoLightSphere {
        size: 192,
        map_size: 256,
        render: "tsm = true\nseams = true\nstretch = true",
        ..Default::default()
    }
    .scene("texture_shadows.toml");
    check_whole_image("texture_shadows_sphere", &s, None, 5_000);
}

// Bounds, measured on lavapipe (2026-12-24).
// - The plate: the specular summed across the shadow's edges moved +0.004 % (825 of the 384²
//   pixels differ). Bound 0.1 %: the sum there changes by about 28 x the edges' shift in mm
//   (60 mm of visible edge, 0.02 of radiance per 0.043 mm² pixel, of a sum of 702), so 0.1 %
//   is an edge displaced by 0.025 mm, a fourteenth of a 0.35 mm irradiance texel.
// - The head scan at the paper's row: 0.3130 % RMS of the lit image, nearly all of it in one
//   patch above the left ear where the key light grazes the skin and the shadow map's 3x3 PCF
//   bands (stripes in both images, interpolated in texture space instead of per pixel); the
//   ear, eyelids and lips differ by little. Bound: issue 12's 0.5 % RMS of the lit image for an
//   approximated step (1.6x the measured).
const PLATE_EDGE_SUM: f64 = 1e-3;
const HEAD_RMS: f64 = 0.005;
