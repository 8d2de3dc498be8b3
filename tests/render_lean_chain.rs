//! `[render] lean_chain` against the chapter's chain (issue 12). With translucent shadow maps off,
//! the lean chain blurs the irradiance alone, its taps spaced by the rendered stretch map instead
//! of by the stretch blurred along with it (`crates/skin-render/src/passes/blur_chain.rs`,
//! `declare_lean`); with TSM on it blurs the stretch and the thickness from three of each pass's
//! seven taps (`blur_chain_lean.comp`). Each must leave the lit image within 0.5 % RMS of the
//! chapter's chain (the bound for an approximated step); the tolerances below are about
//! 2.5x what is measured where that stays under 0.5 %.
//!
//! The default scene (the head scan, two lights, stretch and seams on) at the paper's row
//! (irradiance 1024, shadow 1024), rendered lean and not, with specular on (the lit image of the
//! issue's bound) and off (the diffuse the chain makes, nothing to hide the error behind).
//! Measured over the head (pixels whose reference luminance is above 1e-3): the RMS of the RGB
//! difference over the RMS of the reference. The lean frame without TSM must be lean: no
//! `stretch{i}` among its dumps.
//!
//! Measured (2026-12-25, head at 1.53 texels/mm on average): TSM off 0.0703 % lit, 0.2220 %
//! diffuse, 0.0626 % lit with `reduced_blur` on both sides (bounds 0.18 %, 0.5 % and 0.18 %),
//! at the ear's rim and around the eyes, where the stretch changes fastest; TSM on 0.1276 % lit
//! and 0.4000 % diffuse (bounds 0.5 %), in the ear's transmitted light.
//! On failure the reference, the test and their difference (x50) are written as PNGs.

use skin_render::Scene;
use skin_tests::{assert_relative_rms_within, dump, final_image, relative_rms, render, Rendered};

const N: u32 = 1024;

fn head(lean: bool, tsm: bool, specular: bool) -> Scene {
    head_reduced(lean, tsm, specular, false)
}

fn head_reduced(lean: bool, tsm: bool, specular: bool, reduced: bool) -> Scene {
    let mut s = Scene::default_scene().expect("the default scene (the head scan)");
    s.render.reduced_blur = reduced;
    s.render.irradiance_size = N;
    s.render.shadow_size = 1024;
    s.render.tsm = tsm;
    s.render.specular = specular;
    s.render.lean_chain = lean;
    s
}

/// The side of each dumped texture `{prefix}1`, `{prefix}2`, ... of the frame.
fn sizes(r: &Rendered, prefix: &str) -> Vec<u32> {
    let mut sizes: Vec<(usize, u32)> = r.frames[0]
        .dumps
        .iter()
        .filter_map(|(name, w, h, _)| {
            let i = name.strip_prefix(prefix)?.parse::<usize>().ok()?;
            assert_eq!(w, h, "{name} is {w}x{h}");
            Some((i, *w))
        })
        .collect();
    sizes.sort();
    sizes.into_iter().map(|(_, w)| w).collect()
}

/// `reduced`: both chains with `reduced_blur`, whose widest texture halves to 512² on the head.
fn check(tsm: bool, specular: bool, reduced: bool, bound: f64) {
    let tag = format!(
        "tsm_{}_specular_{}{}",
        if tsm { "on" } else { "off" },
        if specular { "on" } else { "off" },
        if reduced { "_reduced" } else { "" }
    );
    let scene = |lean| head_reduced(lean, tsm, specular, reduced);
    let chapter = render(&format!("chapter_chain_{tag}"), &scene(false), &[0]);
    let lean = render(&format!("lean_chain_{tag}"), &scene(true), &[0]);
    let blurs: &[u32] = if reduced {
        &[N, N, N, N, N / 2]
    } else {
        &[N; 5]
    };
    assert_eq!(
        sizes(&chapter, "stretch"),
        blurs,
        "the chapter's chain blurs the stretch"
    );
    // With TSM the lean chain still blurs the stretch and thickness, from three taps of seven.
    let lean_stretch: &[u32] = if tsm { blurs } else { &[] };
    assert_eq!(
        sizes(&lean, "stretch"),
        lean_stretch,
        "the lean chain's stretch"
    );
    assert_eq!(sizes(&lean, "blur"), blurs, "the lean chain's irradiance");

    let (test, reference) = (
        final_image(&lean.frames[0]),
        final_image(&chapter.frames[0]),
    );
    let (rel, pixels) = relative_rms(&test, &reference);
    eprintln!(
        "lean_chain, {tag}: relative RMS {:.4} % over {pixels} px (mean {:.3} texels/mm)",
        100.0 * rel,
        lean.mean_texels_per_mm
    );
    let what = "the lean chain against the chapter's chain";
    let images = (&test, &reference);
    assert_relative_rms_within(
        &format!("lean_chain_{tag}"),
        what,
        images,
        (rel, pixels),
        (bound, 20_000),
    );
}

#[test]
fn lean_chain_lit_image_within_bound_of_the_chapters_chain() {
    check(false, true, false, 0.0018);
}

#[test]
fn lean_chain_diffuse_within_bound_of_the_chapters_chain() {
    check(false, false, false, 0.005);
}

/// The lean chain's halving passes (`reduced_blur`): their taps around the output texel's
/// centre, their sigma in input texels from the rendered map of the full grid.
#[test]
fn lean_chain_on_reduced_textures_within_bound_of_the_chapters_chain() {
    check(false, true, true, 0.0018);
}

/// With TSM, the stretch and the thickness from three of the seven taps.
#[test]
fn lean_chain_with_tsm_lit_image_within_bound_of_the_chapters_chain() {
    check(true, true, false, 0.005);
}

#[test]
fn lean_chain_with_tsm_diffuse_within_bound_of_the_chapters_chain() {
    check(true, false, false, 0.005);
}

/// With stretch correction off, both chains space their taps by the mesh's mean density, so the
/// lean chain's `blur.comp` passes must sum what the chapter's passes sum for the irradiance: the
/// same frame to the bit (the irradiance's sums do not read the stretch texture they skip).
#[test]
fn lean_chain_without_stretch_is_the_chapters_chain() {
    let scene = |lean| {
        let mut s = head(lean, false, true);
        s.render.stretch = false;
        s
    };
    let chapter = render("lean_chain_no_stretch_chapter", &scene(false), &[0]);
    let lean = render("lean_chain_no_stretch_lean", &scene(true), &[0]);
    assert_eq!(
        sizes(&lean, "stretch"),
        [0u32; 0],
        "the lean chain blurs no stretch"
    );
    for i in 1..=5 {
        let name = format!("blur{i}");
        let (a, b) = (
            dump(&lean.frames[0], &name),
            dump(&chapter.frames[0], &name),
        );
        let differing = a.data.iter().zip(&b.data).filter(|(x, y)| x != y).count();
        assert_eq!(
            differing, 0,
            "{name}: {differing} texels differ between the chains"
        );
    }
    let (a, b) = (
        final_image(&lean.frames[0]),
        final_image(&chapter.frames[0]),
    );
    let differing = a.data.iter().zip(&b.data).filter(|(x, y)| x != y).count();
    assert_eq!(
        differing, 0,
        "{differing} pixels differ without stretch correction"
    );
}
