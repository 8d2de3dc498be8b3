//! Translucent shadow maps on the Lee Perry-Smith head scan (issue 13 item 16; issue 9): with TSM on,
//! light through the object may only add to thin regions. It must not put specks on the shadow
//! terminators of thick regions (eyelids, the side of the nose, the lips, the jaw line).
//!
//! The specks came from a thickness clamped to zero. Where the nearest TSM texel holds a surface
//! *farther* from the light than the point (a depth jump in light space, such as the cheek seen
//! past the nose, or a grazing self-hit), `max(d, 0)` gave d = 0. That is a weight of 1 for every
//! Gaussian, at a far (u, v) that the fade does not suppress. So the point received the whole
//! diffuse sum of another, brightly lit surface. Measured here on the default scene (the head
//! scan: a key light in front, a strong back light behind the right ear; camera 512², irradiance
//! 1024²) with 1024² shadow maps, which show more of the depth jumps than the default 2048²:
//! - `tsm_term` texels with a transmission weight, a thickness of exactly 0, and a far (u, v) more
//!   than 1 mm away on the surface (texture distance over the stretch map). Such a texel cannot
//!   be a real thin region: light that crossed zero thickness enters where it leaves.
//! - final pixels more than 2x brighter (luminance, above 1e-4) with TSM on than with TSM off
//!   that TSM moves away from the brute-force reference (crates/skin-reference: light through thin
//!   regions from the surface sum with the slab law, exact shadows): farther from it with TSM on
//!   than off. Since the thickness is taken along the normal (issue 9), the back light doubles
//!   150 pixels of the right ear, 149 of which the reference doubles too; over them the summed
//!   |error| against it is 0.706 with TSM on and 3.562 with TSM off, and none is farther from it.
//!   (With the thickness along the light's path none was doubled, and the test asserted that.)
//!
//! Both counts must be 0. With the clamp they were 2104 texels and 92 pixels (the worst 0.45
//! brighter, counted then as any doubled pixel), and 1913 texels and 268 pixels on the head scan's
//! earlier scene (a back light at 1/8 the power). Light through thin regions is measured against the slab law in
//! `render_tsm.rs` (the back-lit slab, the ear flap of the procedural head).
//!
//! Without the asset folder the test prints SKIPPED and returns.

use skin_render::cpu_reference::RgbaImage;
use skin_render::Scene;
use skin_tests::{dump, final_image, luminance, render};

fn scene(tsm: bool) -> Scene {
    let mut s = Scene::default_scene().expect("the default scene (the head scan)");
    s.render.tsm = tsm;
    // The default's 2048 hides some of the depth jumps that 1024 shows (more specks before).
    s.render.shadow_size = 1024;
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
    let on = render("head_tsm_on", &scene(true), &[0]);
    let off = render("head_tsm_off", &scene(false), &[0]);
    let (frame_on, frame_off) = (&on.frames[0], &off.frames[0]);

    let (bad_texels, weighted) =
        zero_thickness_far(&dump(frame_on, "tsm_term"), &dump(frame_on, "stretch"));

    let (img_on, img_off) = (final_image(frame_on), final_image(frame_off));
    let (mut doubled, mut brighter, mut added) = (Vec::new(), 0usize, 0.0f64);
    for y in 0..img_on.height {
        for x in 0..img_on.width {
            let (a, b) = (luminance(img_on.get(x, y)), luminance(img_off.get(x, y)));
            added += a - b;
            if a > b * 1.001 {
                brighter += 1;
            }
            if a > 2.0 * b && a > 1e-4 {
                doubled.push((x, y, a, b));
            }
        }
    }
    // A pixel TSM doubles is a speck when TSM on is farther from the brute-force reference (light
    // through thin regions from the surface sum, exact shadows; crates/skin-reference) than TSM off
    // is. Since the thickness is taken along the normal (issue 9) the ear's rim and flap, which the
    // back light shines through, are doubled and right to be: at (15, 247) the reference is 13x the
    // TSM-off radiance in red (0.163 against 0.0125; TSM on 0.211).
    let reference = skin_reference::Reference::new(
        &scene(true),
        0,
        &skin_reference::ReferenceSettings {
            progress: false,
            ..Default::default()
        },
    )
    .expect("the reference of the default scene");
    let (mut specks, mut confirmed) = (Vec::new(), 0usize);
    let (mut err_on, mut err_off) = (0.0f64, 0.0f64);
    for &(x, y, a, b) in &doubled {
        let want = reference
            .camera_hit(x as u32, y as u32)
            .map(|p| reference.radiance_at(&p).0)
            .map_or(0.0, |c| luminance([c.x, c.y, c.z, 1.0]));
        err_on += (a - want).abs();
        err_off += (b - want).abs();
        if want > 2.0 * b {
            confirmed += 1;
        }
        if (a - want).abs() > (b - want).abs() {
            specks.push((x, y, a, b, want));
        }
    }
    eprintln!(
        "head TSM: {weighted} tsm_term texels with a transmission weight, {bad_texels} of them with \
         thickness exactly 0 and far (u, v) > 1 mm away; final pixels > 2x brighter with TSM on: \
         {} ({confirmed} of them over 2x in the reference too; summed |error| against the reference \
         there {err_on:.4} with TSM on, {err_off:.4} off; specks, farther from it with TSM on: \
         {specks:?}); pixels brighter at all: {brighter}; luminance added over the image: {added:.3}",
        doubled.len()
    );
    assert_eq!(bad_texels, 0, "zero-thickness texels with a far (u, v)");
    assert!(
        specks.is_empty(),
        "pixels more than 2x brighter with TSM on, not in the reference (x, y, on, off, reference): {specks:?}"
    );
}
