//! The Lee Perry-Smith head scan (assets/lpshead, CC BY 3.0; see its SOURCE.md), the default scene,
//! renders with its colour, normal and specular maps, and its main UV seam, which runs down the back
//! midline of the head, does not show as a dark line. Measured from behind: the mean luminance of the pixels
//! on the seam over that of the pixels 4 px to either side, with seams on (coverage-aware blurs and
//! dilation) and off, and with seams on but the maps uploaded as loaded (without the gutter
//! dilation of `skin_render::texture_gutter`). On a smooth, evenly lit back of the head the ratio
//! is ~1 unless the seam bleeds empty texture space into the blurs or the maps' background into
//! their samples.

use std::collections::BTreeSet;

use glam::Vec3;
use skin_render::scene::Light;
use skin_render::Scene;
use skin_tests::{all_finite, final_image, head_scan_back_camera, luminance, project, render};

fn back_view(seams: bool) -> Scene {
    let mut s = Scene::default_scene().expect("the default scene (the head scan)");
    s.camera = head_scan_back_camera(256, 256);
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
    let r_raw = render("head_scan_seams_on_undilated", &undilated(&on), &[0]);
    let mesh = on.mesh.build().expect("head.obj");
    for (name, path, srgb) in map_files(&on) {
        let mut t = skin_io::load_texture_rgba8(&path, srgb).expect("map");
        let stats = skin_render::texture_gutter::dilate_gutters(&mut t, &mesh);
        eprintln!("head scan {name} map gutter: {stats:?}");
    }
    let (img_on, img_off) = (final_image(&r_on.frames[0]), final_image(&r_off.frames[0]));
    let img_raw = final_image(&r_raw.frames[0]);
    assert!(
        all_finite(&img_on) && all_finite(&img_off) && all_finite(&img_raw),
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
    let ratio_raw = seam_ratio(&img_raw, &pixels);
    let crops = write_seam_crops(&pixels, &img_raw, &img_on);
    eprintln!(
        "head scan: {} seam pixels; seam / neighbour luminance: seams on {ratio_on:.4}, seams off \
         {ratio_off:.4}, seams on without the maps' gutter dilation {ratio_raw:.4}; mean lit colour \
         {mean:.4?} over {} px; seam crops (undilated | dilated | 8x difference) in {}",
        pixels.len(),
        lit.len(),
        crops.display()
    );
    // The measurement sees a seam when there is one: without the coverage-aware blurs and the
    // dilation the empty texels around the island bleed in.
    assert!(
        ratio_off < 0.9,
        "seams off: ratio {ratio_off:.4}; expected a visibly dark seam"
    );
    // Measured 0.9990: bound 3x the measured 0.1 %.
    assert!(
        (ratio_on - 1.0).abs() < 3e-3,
        "seams on: the seam differs from its neighbours by {:.2} %",
        100.0 * (ratio_on - 1.0)
    );
    // The scan's maps are padded past their seams (the colour map continues the skin, the normal
    // map the flat normal), so the gutter dilation keeps most of that padding (the stats above:
    // 26622, 27421 and 20846 ring texels kept; 799, 0 and 6575 replaced, the specular map's
    // black patches) and the seam hardly changes: measured 0.9992 undilated, 0.9990 dilated.
    assert!(
        (ratio_on - ratio_raw).abs() < 6e-4,
        "gutter dilation changed the seam: {ratio_raw:.4} -> {ratio_on:.4}"
    );
}

/// The scene's map files: (name, path, sRGB).
fn map_files(scene: &Scene) -> Vec<(&'static str, std::path::PathBuf, bool)> {
    use skin_render::material::{AlbedoSource, MapSource};
    let m = &scene.material;
    let mut maps = Vec::new();
    if let AlbedoSource::Map(p) = &m.albedo {
        maps.push(("albedo", p.clone(), true));
    }
    for (name, map) in [("normal", &m.normal_map), ("specular", &m.specular_map)] {
        if let Some(MapSource::File(p)) = map {
            maps.push((name, p.clone(), false));
        }
    }
    maps
}

/// `scene` with its three maps given as texels in memory, exactly as the files decode: maps from
/// memory are used as given, so this is the renderer without gutter dilation.
fn undilated(scene: &Scene) -> Scene {
    use skin_render::material::{AlbedoSource, MapSource};
    use skin_render::texels::{TexelFormat, TexelImage};
    use std::sync::Arc;
    let memory = |path: &std::path::Path, srgb: bool| {
        let t = skin_io::load_texture_rgba8(path, srgb).expect("map");
        let format = if srgb {
            TexelFormat::Rgba8Srgb
        } else {
            TexelFormat::Rgba8Unorm
        };
        Arc::new(TexelImage::new(t.width, t.height, format, t.rgba8).expect("texels"))
    };
    let mut s = scene.clone();
    let m = &mut s.material;
    let AlbedoSource::Map(path) = &m.albedo else {
        panic!("the head scan has an albedo map");
    };
    m.albedo = AlbedoSource::Memory(memory(path, true));
    for map in [&mut m.normal_map, &mut m.specular_map] {
        let Some(MapSource::File(path)) = map else {
            panic!("the head scan has normal and specular maps");
        };
        *map = Some(MapSource::Memory(memory(path, false)));
    }
    s
}

/// Writes the seam region (its pixels' bounding box plus 12 px) of `before` and `after` side by
/// side with their 8x difference, 3x enlarged, as `seam_crops.png`; returns the folder.
fn write_seam_crops(
    pixels: &[[usize; 2]],
    before: &skin_render::cpu_reference::RgbaImage,
    after: &skin_render::cpu_reference::RgbaImage,
) -> std::path::PathBuf {
    let lo = |k: usize| {
        pixels
            .iter()
            .map(|p| p[k])
            .min()
            .unwrap()
            .saturating_sub(12)
    };
    let hi = |k: usize, n: usize| (pixels.iter().map(|p| p[k]).max().unwrap() + 12).min(n - 1);
    let (x0, y0, x1, y1) = (lo(0), lo(1), hi(0, before.width), hi(1, before.height));
    let (cw, ch) = (x1 - x0 + 1, y1 - y0 + 1);
    const ZOOM: usize = 3;
    let tone = |v: f32| skin_io::linear_to_srgb8(4.0 * v / (1.0 + 4.0 * v));
    let dir = skin_tests::temp_dir("head_scan_seam");
    skin_tests::write_png(
        &dir.join("seam_crops.png"),
        (3 * cw * ZOOM) as u32,
        (ch * ZOOM) as u32,
        |x, y| {
            let (panel, x, y) = (
                x as usize / (cw * ZOOM),
                x as usize % (cw * ZOOM) / ZOOM,
                y as usize / ZOOM,
            );
            let (b, a) = (before.get(x0 + x, y0 + y), after.get(x0 + x, y0 + y));
            [0, 1, 2].map(|c| match panel {
                0 => tone(b[c]),
                1 => tone(a[c]),
                _ => tone(8.0 * (a[c] - b[c]).abs()),
            })
        },
    );
    dir
}
