//! `[render] reduced_blur` against the full-resolution chain (issue 12): the wide Gaussians of the
//! blur chain kept on n/2 and n/4 textures (`crates/skin-render/src/passes/blur_chain.rs`) must
//! leave the lit image within 0.5 % RMS of the frame whose every chain texture is n x n (the
//! issue's bound); the tolerances below are tighter, about 2.6x what is measured.
//!
//! The default scene (the head scan, two lights, translucent shadow maps, stretch and seams on) at
//! the paper's row (irradiance 1024, shadow 1024), rendered twice, reduced and full. Measured over
//! the head (pixels whose full-resolution luminance is above 1e-3): the RMS of the RGB difference
//! over the RMS of the full-resolution image, once with specular off (the diffuse the chain makes,
//! nothing else to hide the error behind) and once with specular on (the lit image of the issue's
//! bound). The reduced frame must actually reduce: its widest texture is at most n/2 a side (the
//! head's mean density at 1024 is 1.53 texels/mm, so only blur5, sqrt(7.41 - 0.0064) = 2.72 mm,
//! spans the 1.5 texels of a 512² grid that a halving needs).
//!
//! Measured (2026-12-24, with the final sum accumulated in texture space and the TSM's thickness
//! along the normal): chain sizes 1024, 1024, 1024, 1024, 512; relative RMS 0.1176 % with specular
//! off, 0.0378 % with it on (limits 0.3 % and 0.1 %). The difference image is brightest at the ear
//! and along the eyelids and the nose: the light through thin regions, which the thickness along the
//! normal (thinner than the light's path) made 2.5x larger there and which the widest Gaussians,
//! the reduced ones, carry most. Before (accumulated, thickness along the path) 0.0457 % and
//! 0.0154 %; before the accumulation 0.0364 % and 0.0123 %.
//! On failure the reference, the test and their difference (x50) are written as PNGs.

use skin_render::Scene;
use skin_tests::{assert_relative_rms_within, final_image, relative_rms, render, Rendered};

const N: u32 = 1024;

fn head(reduced: bool, specular: bool) -> Scene {
    let mut s = Scene::default_scene().expect("the default scene (the head scan)");
    s.render.irradiance_size = N;
    s.render.shadow_size = 1024;
    s.render.specular = specular;
    s.render.reduced_blur = reduced;
    s
}

/// The side of each dumped chain texture `blur1`, `blur2`, ... of the frame.
fn chain_sizes(r: &Rendered) -> Vec<u32> {
    let mut sizes: Vec<(usize, u32)> = r.frames[0]
        .dumps
        .iter()
        .filter_map(|(name, w, h, _)| {
            let i = name.strip_prefix("blur")?.parse::<usize>().ok()?;
            assert_eq!(w, h, "{name} is {w}x{h}");
            Some((i, *w))
        })
        .collect();
    sizes.sort();
    sizes.into_iter().map(|(_, w)| w).collect()
}

fn check(specular: bool, bound: f64) {
    let tag = if specular {
        "specular_on"
    } else {
        "specular_off"
    };
    let full = render(
        &format!("reduced_blur_full_{tag}"),
        &head(false, specular),
        &[0],
    );
    let reduced = render(&format!("reduced_blur_{tag}"), &head(true, specular), &[0]);
    let (full_sizes, reduced_sizes) = (chain_sizes(&full), chain_sizes(&reduced));
    assert!(
        full_sizes.iter().all(|&s| s == N),
        "full chain sizes {full_sizes:?}"
    );
    assert!(
        reduced_sizes.last().is_some_and(|&s| s <= N / 2),
        "reduced_blur left the widest texture at full size: {reduced_sizes:?} (mean {} texels/mm)",
        reduced.mean_texels_per_mm
    );
    let (test, reference) = (
        final_image(&reduced.frames[0]),
        final_image(&full.frames[0]),
    );
    let (rel, pixels) = relative_rms(&test, &reference);
    eprintln!(
        "reduced_blur, {tag}: chain sizes {reduced_sizes:?} (full {N}; mean {:.3} texels/mm); \
         relative RMS {:.4} % over {pixels} px",
        reduced.mean_texels_per_mm,
        100.0 * rel
    );
    let what = "the reduced chain against the full-resolution chain";
    let images = (&test, &reference);
    assert_relative_rms_within(
        &format!("reduced_blur_{tag}"),
        what,
        images,
        (rel, pixels),
        (bound, 20_000),
    );
}

#[test]
fn reduced_chain_diffuse_within_bound_of_full_resolution() {
    check(false, 0.003);
}

#[test]
fn reduced_chain_lit_image_within_bound_of_full_resolution() {
    check(true, 0.001);
}
