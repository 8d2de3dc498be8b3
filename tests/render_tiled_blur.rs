//! The blur chain's passes from workgroup-shared tiles (`shaders/include/blur_tiled.glsl`,
//! `Renderer::set_tiled_blur(true)`) against the same passes with every tap a sampler fetch
//! (`blur_pass.glsl`, the default): the same frame both ways, under validation + sync
//! validation, on
//! - the head scan (the default scene: key and back light, translucent shadow maps, stretch and
//!   seams on) at the paper's row: camera 1024², irradiance 1024, shadow maps 1024, with
//!   `[render] reduced_blur` off and on (on, blur5's two passes halve: the tiled halving path);
//! - the procedural head (`assets/procedural-head.toml`) at the same row;
//! - the two-light sphere at irradiance 256 with `reduced_blur` (about 2 texels/mm: the widest
//!   Gaussian halves).
//!
//! Both evaluate the same kernels at the same tap positions; what may differ is the bilinear
//! weight: the tile mixes its two texels with the f32 fraction, the sampler with its own subtexel
//! rounding (lavapipe: 8 bits, so up to 1/512 of the two texels' difference per tap), and the tap
//! position itself, which the sampler derives from a uv rounded to f32. Each chain texture
//! blur{i} and stretch{i} (the stretch along U and V) is compared as the RMS of the difference over
//! the RMS of the untiled texture, over the texels inside the islands' blurred coverage (alpha >
//! 0); the final image over its lit pixels (luminance > 1e-3). Bounds next to the measured values
//! at the end.
//!
//! The tile holds `BLUR_TILE_TEXELS` input texels; a tap beyond it falls back to the sampler. The
//! stretch of every chain texture is a weighted mean of the rendered stretch map's (halved per
//! halving), so no tap can leave the tile where 3.5 sigma times the rendered map's largest stretch
//! (the dense kernel's reach; the seven taps reach 2.9 sigma) fits the apron: asserted per step.

use skin_render::cpu_reference::RgbaImage;
use skin_render::renderer::FrameOutput;
use skin_render::Scene;
use skin_shaders::constants::{BLUR_TILE, BLUR_TILE_TEXELS};
use skin_tests::{
    dump, final_image, head_at_paper_row, luminance, paper_row, render_with, TwoLightSphere,
};

/// One scene rendered both ways, and what the fallback bound needs.
struct Both {
    tiled: FrameOutput,
    untiled: FrameOutput,
    /// sqrt(v_(i+1) - v_i) mm per chain step.
    step_sigma_mm: Vec<f32>,
    mean_texels_per_mm: f32,
}

fn render_both(label: &str, scene: &Scene) -> Both {
    let r = render_with(label, scene, &[0, 1], |r, f| r.set_tiled_blur(f == 1));
    let step_sigma_mm = r
        .material
        .blur_increments()
        .iter()
        .map(|v| v.max(0.0).sqrt())
        .collect();
    let [untiled, tiled]: [FrameOutput; 2] = r.frames.try_into().expect("two frames");
    Both {
        tiled,
        untiled,
        step_sigma_mm,
        mean_texels_per_mm: r.mean_texels_per_mm,
    }
}

/// RMS of `test - reference` over the RMS of `reference`, in `channels`, over the texels where
/// `keep(reference texel)`; and how many texels that is.
fn rel_rms(
    test: &RgbaImage,
    reference: &RgbaImage,
    channels: std::ops::Range<usize>,
    keep: impl Fn([f32; 4]) -> bool,
) -> (f64, usize) {
    assert_eq!(
        (test.width, test.height),
        (reference.width, reference.height)
    );
    let (mut se, mut s2, mut count) = (0.0f64, 0.0f64, 0);
    for (a, b) in test.data.iter().zip(&reference.data) {
        if !keep(*b) {
            continue;
        }
        count += 1;
        for ch in channels.clone() {
            let d = f64::from(a[ch]) - f64::from(b[ch]);
            se += d * d;
            s2 += f64::from(b[ch]).powi(2);
        }
    }
    ((se / s2.max(1e-300)).sqrt(), count)
}

/// Each chain texture and its stretch within `chain_bound`, the final image within `final_bound`.
fn check(tag: &str, both: &Both, chain_bound: f64, final_bound: f64) {
    write_images(tag, both);
    let chain: Vec<String> = both
        .untiled
        .dumps
        .iter()
        .filter(|(n, ..)| {
            n.strip_prefix("blur")
                .is_some_and(|i| i.parse::<u32>().is_ok())
        })
        .map(|(n, ..)| n.clone())
        .collect();
    assert!(chain.len() >= 5, "{tag}: chain dumps {chain:?}");
    let mut worst = 0.0f64;
    for name in &chain {
        let i = name.strip_prefix("blur").expect("filtered");
        let (image, texels) = rel_rms(
            &dump(&both.tiled, name),
            &dump(&both.untiled, name),
            0..3,
            |t| t[3] > 0.0,
        );
        let stretch = format!("stretch{i}");
        let (st, _) = rel_rms(
            &dump(&both.tiled, &stretch),
            &dump(&both.untiled, &stretch),
            0..2,
            |t| t[0] > 0.0 || t[1] > 0.0,
        );
        eprintln!(
            "{tag}: {name} tiled vs untiled {:.2e} RMS ({texels} texels), {stretch} {:.2e}",
            image, st
        );
        assert!(texels > 1000, "{tag}: {name}: only {texels} covered texels");
        worst = worst.max(image).max(st);
    }
    let (fin, pixels) = rel_rms(
        &final_image(&both.tiled),
        &final_image(&both.untiled),
        0..3,
        |p| luminance(p) > 1e-3,
    );
    eprintln!(
        "{tag}: final tiled vs untiled {fin:.2e} RMS over {pixels} px; worst chain texture {worst:.2e}"
    );
    assert!(pixels > 5000, "{tag}: only {pixels} lit pixels");
    assert!(
        worst <= chain_bound,
        "{tag}: a chain texture is {:.4} % RMS from the untiled one (bound {:.3} %)",
        100.0 * worst,
        100.0 * chain_bound
    );
    assert!(
        fin <= final_bound,
        "{tag}: final image {:.4} % RMS from the untiled one (bound {:.3} %)",
        100.0 * fin,
        100.0 * final_bound
    );
}

/// With `SKIN_TILED_BLUR_IMAGES=DIR`, `blur5` and the final image both ways as EXR files in DIR,
/// for `skin compare A B --montage`.
fn write_images(tag: &str, both: &Both) {
    let Some(dir) = std::env::var_os("SKIN_TILED_BLUR_IMAGES") else {
        return;
    };
    let dir = std::path::PathBuf::from(dir);
    let stem: String = tag.chars().filter(|c| c.is_alphanumeric()).collect();
    for (way, out) in [("tiled", &both.tiled), ("untiled", &both.untiled)] {
        let mut images: Vec<(String, u32, u32, &[f32])> = out
            .dumps
            .iter()
            .filter(|(n, ..)| n == "blur5")
            .map(|(n, w, h, d)| (n.clone(), *w, *h, &d[..]))
            .collect();
        images.push(("final".into(), out.width, out.height, &out.image));
        for (name, w, h, data) in images {
            let path = dir.join(format!("{stem}-{name}-{way}.exr"));
            skin_io::write_exr_rgba(&path, w, h, data, skin_io::Precision::Float)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            eprintln!("{tag}: wrote {}", path.display());
        }
    }
}

/// No tap of any pass leaves the tile: per step, 3.5 sigma times the largest texels per mm any
/// chain texture can carry (the rendered stretch map's largest, or the mean that empty texels
/// take; halved per halving) is within the apron, with a texel to spare for the bilinear pair
/// and the centre's half-texel phase. Returns the largest reach over the apron.
fn assert_no_fallback(tag: &str, both: &Both) -> f64 {
    let stretch = dump(&both.untiled, "stretch");
    let largest = stretch
        .data
        .iter()
        .map(|t| t[0].max(t[1]))
        .fold(both.mean_texels_per_mm, f32::max);
    let n = stretch.width as f32;
    let mut worst = 0.0f64;
    for (i, sigma) in both.step_sigma_mm.iter().enumerate() {
        // Step i reads chain texture i (blur{i}, or the irradiance for i = 0) and writes i + 1.
        let input = if i == 0 {
            stretch.width
        } else {
            dump(&both.untiled, &format!("blur{i}")).width
        } as f32;
        let output = dump(&both.untiled, &format!("blur{}", i + 1)).width as f32;
        let core = BLUR_TILE as f32 * input / output;
        let apron = (BLUR_TILE_TEXELS as f32 - core) / 2.0;
        let reach = 3.5 * sigma * largest * input / n + 2.0;
        eprintln!(
            "{tag}: step {} (sigma {sigma:.3} mm, {input} -> {output}): largest stretch {largest:.2} \
             texels/mm at {n}, reach <= {reach:.1} input texels, apron {apron}",
            i + 1
        );
        worst = worst.max(f64::from(reach / apron));
        assert!(
            reach <= apron,
            "{tag}: step {}: taps may reach {reach:.1} texels, beyond the tile's apron {apron}",
            i + 1
        );
    }
    worst
}

#[test]
fn head_scan_tiled_matches_untiled_at_the_paper_row() {
    let both = render_both("tiled_head", &head_at_paper_row(false));
    check("head", &both, HEAD_CHAIN, HEAD_FINAL);
    assert_no_fallback("head", &both);
}

#[test]
fn head_scan_tiled_matches_untiled_with_reduced_blur() {
    let both = render_both("tiled_head_reduced", &head_at_paper_row(true));
    assert!(
        both.tiled
            .dumps
            .iter()
            .any(|(n, w, ..)| n == "blur5" && *w == 512),
        "blur5 did not halve"
    );
    check("head, reduced_blur", &both, HEAD_CHAIN, HEAD_FINAL);
    assert_no_fallback("head, reduced_blur", &both);
}

#[test]
fn procedural_head_tiled_matches_untiled_at_the_paper_row() {
    let path = skin_render::scene::default_scene_dir().join("procedural-head.toml");
    let s = Scene::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let both = render_both("tiled_procedural", &paper_row(s, false));
    check("procedural head", &both, PROCEDURAL_CHAIN, PROCEDURAL_FINAL);
    assert_no_fallback("procedural head", &both);
}

#[test]
fn two_light_sphere_tiled_matches_untiled_with_reduced_blur() {
    let mut s = TwoLightSphere {
        size: 192,
        map_size: 256,
        render: "tsm = true\nseams = true\nstretch = true",
        ..Default::default()
    }
    .scene("tiled_sphere.toml");
    s.render.reduced_blur = true;
    let both = render_both("tiled_sphere", &s);
    assert!(
        both.tiled
            .dumps
            .iter()
            .any(|(n, w, ..)| n == "blur5" && *w < 256),
        "nothing was reduced"
    );
    check("sphere, reduced_blur", &both, SPHERE_CHAIN, SPHERE_FINAL);
    assert_no_fallback("sphere, reduced_blur", &both);
}

// Bounds (relative RMS), 2.5x the worst measured (lavapipe, 2026-12-24), chain texture and final:
// head 1.77e-5 and 8.90e-7 (reduced_blur on: 1.80e-5, 7.85e-7); procedural head 2.02e-5 and
// 1.11e-5; sphere 8.15e-5 and 2.79e-6. For scale: the sampler's 8-bit subtexel weights alone may
// move a tap by 1/512 of its two texels' difference; render_accumulate's bounds are 1.75e-3 and
// 5e-3.
const HEAD_CHAIN: f64 = 4.5e-5;
const HEAD_FINAL: f64 = 2.5e-6;
const PROCEDURAL_CHAIN: f64 = 5.0e-5;
const PROCEDURAL_FINAL: f64 = 2.8e-5;
const SPHERE_CHAIN: f64 = 2.0e-4;
const SPHERE_FINAL: f64 = 7.0e-6;
