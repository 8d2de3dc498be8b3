//! Translucent shadow maps on the Lee Perry-Smith head scan (issue 13 item 16; issue 9): with TSM on,
//! light through the object may only add to thin regions. It must not put specks on the shadow
//! terminators of thick regions (eyelids, the side of the nose, the lips, the jaw line).
//!
//! The specks came from a thickness clamped to zero. Where the nearest TSM texel holds a surface
//! *farther* from the light than the point (a depth jump in light space, such as the cheek seen
//! past the nose, or a grazing self-hit), `max(d, 0)` gave d = 0. That is a weight of 1 for every
//! Gaussian, at a far (u, v) that the fade does not suppress. So the point received the whole
//! diffuse sum of another, brightly lit surface. Measured here on the scan's default scene
//! (`Scene::head_scan`: two point lights, one from behind, camera 512², irradiance and shadow maps
//! 1024²):
//! - `tsm_term` texels with a transmission weight, a thickness of exactly 0, and a far (u, v) more
//!   than 1 mm away on the surface (texture distance over the stretch map). Such a texel cannot
//!   be a real thin region: light that crossed zero thickness enters where it leaves.
//! - final pixels more than 2x brighter (luminance, above 1e-4) with TSM on than with TSM off. In
//!   this view light through the head crosses 25 mm or more of it everywhere (the ears too, along
//!   the back light's rays), which transmits a negligible fraction, so it never doubles a pixel
//!   that the direct light or the environment already lights.
//!
//! Both counts must be 0; before the fix they were 1913 texels and 268 pixels. (Light through
//! thin regions is checked where it is large: `render_tsm.rs`, the back-lit slab and the ear flap
//! of the procedural head.)
//!
//! Without the asset folder the test prints SKIPPED and returns.

use skin_render::cpu_reference::RgbaImage;
use skin_render::Scene;
use skin_tests::{dump, final_image, lpshead_dir, luminance, render};

fn scene(dir: &std::path::Path, tsm: bool) -> Scene {
    let mut s = Scene::head_scan(dir).expect("head-scan scene");
    s.render.tsm = tsm;
    s
}

/// `tsm_term` texels that carry a transmission weight, have thickness exactly 0, and whose far
/// (u, v) lies more than 1 mm away on the surface. Also returns how many have a weight at all.
fn zero_thickness_far(term: &RgbaImage, stretch: &RgbaImage) -> (usize, usize) {
    let n = term.width as f64;
    let (mut bad, mut weighted) = (0, 0);
    for y in 0..term.height {
        for x in 0..term.width {
            let t = term.get(x, y);
            if t[3] <= 0.0 {
                continue;
            }
            weighted += 1;
            let s = stretch.get(x, y);
            if t[0] != 0.0 || s[0] <= 0.0 || s[1] <= 0.0 {
                continue;
            }
            let here = [(x as f64 + 0.5) / n, (y as f64 + 0.5) / n];
            let du = (t[1] as f64 - here[0]) * n / s[0] as f64;
            let dv = (t[2] as f64 - here[1]) * n / s[1] as f64;
            if (du * du + dv * dv).sqrt() > 1.0 {
                bad += 1;
            }
        }
    }
    (bad, weighted)
}

#[test]
fn tsm_adds_no_specks_to_thick_regions_of_the_head_scan() {
    let Some(dir) = lpshead_dir() else {
        eprintln!(
            "SKIPPED: head-scan TSM test: shared/assets/lpshead/head.obj not found \
             (set SKIN_SHARED_DIR to the folder that holds assets/lpshead)"
        );
        return;
    };
    let on = render("head_tsm_on", &scene(&dir, true), &[0]);
    let off = render("head_tsm_off", &scene(&dir, false), &[0]);
    let (frame_on, frame_off) = (&on.frames[0], &off.frames[0]);

    let (bad_texels, weighted) =
        zero_thickness_far(&dump(frame_on, "tsm_term"), &dump(frame_on, "stretch"));

    let (img_on, img_off) = (final_image(frame_on), final_image(frame_off));
    let (mut specks, mut brighter, mut added) = (0usize, 0usize, 0.0f64);
    let mut worst = (0.0f64, 0usize, 0usize);
    for y in 0..img_on.height {
        for x in 0..img_on.width {
            let (a, b) = (luminance(img_on.get(x, y)), luminance(img_off.get(x, y)));
            added += a - b;
            if a > b * 1.001 {
                brighter += 1;
            }
            if a > 2.0 * b && a > 1e-4 {
                specks += 1;
                if a - b > worst.0 {
                    worst = (a - b, x, y);
                }
            }
        }
    }
    eprintln!(
        "head TSM: {weighted} tsm_term texels with a transmission weight, {bad_texels} of them with \
         thickness exactly 0 and far (u, v) > 1 mm away; final pixels > 2x brighter with TSM on: \
         {specks} (worst +{:.4} at ({}, {})); pixels brighter at all: {brighter}; luminance added \
         over the image: {added:.3}",
        worst.0, worst.1, worst.2
    );
    assert_eq!(bad_texels, 0, "zero-thickness texels with a far (u, v)");
    assert_eq!(specks, 0, "pixels more than 2x brighter with TSM on");
}
