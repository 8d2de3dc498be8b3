//! Deforming mesh: the stretch map is recomputed every frame (GPU Gems 3 ch. 14.4.2), so stretching
//! a plane by k = 1 + a along x must divide the texels per mm along U by k and leave V alone. The
//! `[animation]` stretch reaches t = 1 at frame frames / 2 (scene.rs), i.e. k = 1 + a there.

use std::path::Path;

use skin_render::cpu_reference::RgbaImage;
use skin_tests::{dump, render, scene};

const SIZE_MM: f32 = 50.0;
const TEX: u32 = 256;
const AMPLITUDE: f32 = 0.5;

fn interior_mean(img: &RgbaImage) -> [f64; 2] {
    let m = img.width / 8;
    let (mut s, mut n) = ([0.0f64; 2], 0.0);
    for y in m..img.height - m {
        for x in m..img.width - m {
            let c = img.get(x, y);
            s[0] += c[0] as f64;
            s[1] += c[1] as f64;
            n += 1.0;
        }
    }
    s.map(|v| v / n)
}

#[test]
fn stretch_map_follows_a_stretching_plane() {
    let text = format!(
        r#"
        [camera]
        position = [0.0, 0.0, 150.0]
        target = [0.0, 0.0, 0.0]
        width = 128
        height = 128
        [[light]]
        kind = "directional"
        direction = [0.0, 0.0, -1.0]
        irradiance = [1.0, 1.0, 1.0]
        [environment]
        constant = [0.0, 0.0, 0.0]
        [mesh]
        primitive = "plane"
        size = [{SIZE_MM}, {SIZE_MM}]
        segments = 8
        [material]
        preset = "deon-skin"
        [render]
        irradiance_size = {TEX}
        shadow_size = 256
        specular = false
        [animation]
        kind = "stretch"
        amplitude = {AMPLITUDE}
        frames = 4
        "#
    );
    let s = scene(&text, Path::new("."), "deform");
    let r = render("deform", &s, &[0, 2, 0]);
    let [rest, stretched, back] = [0, 1, 2].map(|i| interior_mean(&dump(&r.frames[i], "stretch")));
    let t = (TEX as f32 / SIZE_MM) as f64;
    let k = 1.0 + AMPLITUDE as f64;
    eprintln!(
        "deform: texels/mm (U, V) at rest {rest:.4?}, stretched x{k} {stretched:.4?} (expected {:.4}, {t:.4}), \
         back at rest {back:.4?}; U ratio {:.4} (expected {:.4})",
        t / k,
        stretched[0] / rest[0],
        1.0 / k
    );
    for (got, want) in [
        (rest[0], t),
        (rest[1], t),
        (stretched[0], t / k),
        (stretched[1], t),
        (back[0], t),
    ] {
        // Measured at most 5.5e-4 (5.1172 vs 5.12 texels/mm): bound 2.7x (was 2 %).
        assert!(
            (got / want - 1.0).abs() < 1.5e-3,
            "{got} texels/mm vs {want}"
        );
    }
    // Measured 1.8e-4: bound 2.8x (was 2 %).
    let ratio_err = stretched[0] / rest[0] * k - 1.0;
    assert!(ratio_err.abs() < 5e-4, "U ratio off by {ratio_err}");
}
