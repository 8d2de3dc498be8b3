//! The Lee Perry-Smith head scan (assets/lpshead, CC BY 3.0; see its SOURCE.md), the default scene,
//! renders with its colour, normal and specular maps, and its main UV seam, which runs down the back
//! midline of the head, does not show as a dark line. Measured from behind: the mean luminance of the pixels
//! on the seam over that of the pixels 4 px to either side, with seams on (coverage-aware blurs and
//! dilation) and off. On a smooth, evenly lit back of the head the ratio is ~1 unless the seam bleeds
//! empty texture space into the blurs.

use std::collections::BTreeSet;

use glam::Vec3;
use skin_render::scene::{Camera, Light};
use skin_render::Scene;
use skin_tests::{all_finite, final_image, luminance, project, render};

fn back_view(seams: bool) -> Scene {
    let mut s = Scene::default_scene().expect("the default scene (the head scan)");
    s.camera = Camera {
        position: [0.0, 20.0, -650.0],
        target: [0.0, -20.0, -80.0],
        up: [0.0, 1.0, 0.0],
        fov_y_deg: 30.0,
        width: 256,
        height: 256,
    };
    // Two lights from behind, either side of the midline, so the seam is evenly lit.
    s.lights = vec![
        Light::Point {
            position: [-300.0, 150.0, -550.0],
            intensity: [250000.0, 245000.0, 240000.0],
        },
        Light::Point {
            position: [300.0, 150.0, -550.0],
            intensity: [250000.0, 245000.0, 240000.0],
        },
    ];
    s.render.irradiance_size = 512;
    s.render.shadow_size = 512;
    s.render.seams = seams;
    s
}

/// Pixels on the back-midline seam: index-space boundary edges of the closed mesh (UV seams) with
/// both ends near x = 0 on the back of the head, sampled along their length and projected.
fn seam_pixels(scene: &Scene) -> Vec<[usize; 2]> {
    let mesh = scene.mesh.build().expect("head.obj");
    let mut count = std::collections::HashMap::new();
    for t in mesh.indices.chunks_exact(3) {
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            *count.entry((a.min(b), a.max(b))).or_insert(0u32) += 1;
        }
    }
    let cam = &scene.camera;
    let mut pixels = BTreeSet::new();
    for (&(a, b), &n) in &count {
        if n != 1 {
            continue;
        }
        let (pa, pb) = (
            Vec3::from(mesh.positions[a as usize]),
            Vec3::from(mesh.positions[b as usize]),
        );
        let on_back_midline =
            |p: Vec3| p.x.abs() < 15.0 && p.z < -60.0 && (-40.0..90.0).contains(&p.y);
        if !(on_back_midline(pa) && on_back_midline(pb)) {
            continue;
        }
        for k in 0..=8 {
            let p = pa.lerp(pb, k as f32 / 8.0);
            if let Some([x, y]) = project(cam, p) {
                let (x, y) = (x.floor() as i64, y.floor() as i64);
                if (8..cam.width as i64 - 8).contains(&x) && (8..cam.height as i64 - 8).contains(&y)
                {
                    pixels.insert([x as usize, y as usize]);
                }
            }
        }
    }
    pixels.into_iter().collect()
}

/// Mean seam luminance over the mean luminance 4 px left and right of it (the seam runs vertically
/// in this view).
fn seam_ratio(img: &skin_render::cpu_reference::RgbaImage, pixels: &[[usize; 2]]) -> f64 {
    let (mut on, mut side) = (0.0, 0.0);
    for &[x, y] in pixels {
        on += luminance(img.get(x, y));
        side += 0.5 * (luminance(img.get(x - 4, y)) + luminance(img.get(x + 4, y)));
    }
    on / side
}

#[test]
fn head_scan_renders_with_its_maps_and_no_dark_seam() {
    let on = back_view(true);
    assert!(
        on.material.normal_map.is_some() && on.material.specular_map.is_some(),
        "the head-scan scene uses the normal and specular maps"
    );
    let pixels = seam_pixels(&on);
    assert!(
        pixels.len() > 40,
        "only {} seam pixels in view",
        pixels.len()
    );

    let r_on = render("head_scan_seams_on", &on, &[0]);
    let r_off = render("head_scan_seams_off", &back_view(false), &[0]);
    let (img_on, img_off) = (final_image(&r_on.frames[0]), final_image(&r_off.frames[0]));
    assert!(
        all_finite(&img_on) && all_finite(&img_off),
        "NaN or inf in the frame"
    );

    // Skin colour from Map-COL.jpg: over the lit pixels, red > green > blue.
    let lit: Vec<_> = img_on
        .data
        .iter()
        .filter(|c| luminance(**c) > 0.02)
        .collect();
    let mean = [0, 1, 2].map(|k| lit.iter().map(|c| c[k] as f64).sum::<f64>() / lit.len() as f64);
    assert!(lit.len() > 5000, "only {} lit pixels", lit.len());
    assert!(
        mean[0] > mean[1] && mean[1] > mean[2],
        "mean colour {mean:?} is not skin-like"
    );

    let (ratio_on, ratio_off) = (seam_ratio(&img_on, &pixels), seam_ratio(&img_off, &pixels));
    eprintln!(
        "head scan: {} seam pixels; seam / neighbour luminance: seams on {ratio_on:.4}, seams off \
         {ratio_off:.4}; mean lit colour {mean:.4?} over {} px",
        pixels.len(),
        lit.len()
    );
    // The measurement sees a seam when there is one: without the coverage-aware blurs and the
    // dilation the empty texels around the island bleed in.
    assert!(
        ratio_off < 0.9,
        "seams off: ratio {ratio_off:.4}; expected a visibly dark seam"
    );
    assert!(
        (ratio_on - 1.0).abs() < 0.03,
        "seams on: the seam differs from its neighbours by {:.2} %",
        100.0 * (ratio_on - 1.0)
    );
}
