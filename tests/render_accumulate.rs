//! The final pass's diffuse sum accumulated in texture space during the blur chain
//! (`crates/skin-render/src/passes/accumulate.rs`, issue 12) against the same sum taken in the
//! final pass from every chain texture (`Renderer::set_accumulated_final(false)`): the same frame
//! both ways, under validation + sync validation, on
//! - the head scan (the default scene: key and back light, translucent shadow maps, stretch and
//!   seams on) at the paper's row: camera 1024², irradiance 1024, shadow maps 1024;
//! - the two-light sphere (`skin_tests::TwoLightSphere`, TSM, seams and stretch on) at
//!   irradiance 256 (about 2 texels/mm, so that `reduced_blur` halves the widest Gaussian),
//!
//! each with `[render] reduced_blur` off and on (its reduced textures are added at the
//! full-resolution texels' centres, bilinearly, which the final pass then interpolates again).
//!
//! What may differ: the final pass interpolates the finished sum bilinearly where it interpolated
//! each factor (exactly the same for the weighted sum, which is linear in the textures; for the
//! light through thin regions a product of factors, which differ where they change within a
//! texel, at the edges of the TSM term), and the sum's rounding in its RGBA32F image. Measured as
//! the RMS of the RGB difference over the RMS of the unaccumulated image, over the pixels whose
//! luminance is above 1e-3; the bounds are next to the measured values below.
//!
//! Why RGBA32F: the same frames with the accumulation image in RGBA16F (rounded once per pass, six
//! passes) measured 0.0462 % on the head (reduced_blur on: 0.0466 %) and 0.0853 % (0.0860 %) on the
//! sphere, and the lit plate edge of `render_screen`'s depth-step test came out 0.2 % darker
//! (0.9967 of the lit value, 0.9988 without accumulation, that test's bound 0.997).
//!
//! The graph's memory at the paper's row is asserted too, from the images' sizes (with the
//! default texture-space specular shadows, `Renderer::set_texture_space_shadows`).
//!
//! Each scene also renders with the shares folded into the blur chain's U passes (off by default,
//! `Renderer::set_fold_accumulate`) and with a pass `accumulate{i}` for each: the same sums in
//! the same order, so the `accumulated` images may differ only by the compiler's float
//! association (bound: 1e-5 of the image's largest value, 30x the rounding of six f32 adds,
//! 6 x 6e-8) and the final images by a flipped RGBA16F rounding (bound: 1e-4 relative RMS, a
//! fifth of one half-float ulp, 2^-11). The number of `accumulate{i}` passes left is asserted
//! from the chain's sizes.

use skin_render::cpu_reference::RgbaImage;
use skin_render::renderer::{FrameOptions, GraphMemory, Renderer};
use skin_render::Scene;
use skin_tests::{head_at_paper_row, luminance, TwoLightSphere};

const MIB: u64 = 1024 * 1024;

/// What one scene renders both ways.
struct Both {
    summed: RgbaImage,
    accumulated: RgbaImage,
    summed_memory: GraphMemory,
    accumulated_memory: GraphMemory,
    /// Sides of the chain textures `blur1`, `blur2`, ... (from a third frame's dumps).
    chain_sizes: Vec<u32>,
    tsm_texel_bytes: u64,
    /// The frame with a pass `accumulate{i}` for every share (`set_fold_accumulate(false)`).
    unfolded: RgbaImage,
    /// `accumulated` (RGBA32F, rgba per texel) folded and unfolded.
    folded_sum: Vec<f32>,
    unfolded_sum: Vec<f32>,
    /// How many `accumulate{i}` passes ran, folded and unfolded.
    folded_passes: usize,
    unfolded_passes: usize,
}

fn render_both(label: &str, scene: &Scene) -> Both {
    let ctx = skin_vk::testing::test_context(label);
    let mut r = Renderer::new(&ctx, scene).unwrap_or_else(|e| panic!("{label}: {e}"));
    let frame = |r: &mut Renderer, f: u32, accumulate: bool, dump_passes: bool| {
        r.set_accumulated_final(accumulate);
        r.set_fold_accumulate(f != 3);
        let out = r
            .render(
                &ctx,
                f,
                FrameOptions {
                    readback: true,
                    dump_passes,
                },
            )
            .unwrap_or_else(|e| panic!("{label}: frame {f}: {e}"));
        (out, r.graph_memory())
    };
    let (summed, summed_memory) = frame(&mut r, 0, false, false);
    let (accumulated, accumulated_memory) = frame(&mut r, 1, true, false);
    let (dumped, _) = frame(&mut r, 2, true, true);
    let (unfolded, _) = frame(&mut r, 3, true, true);
    let sum = |out: &skin_render::renderer::FrameOutput| {
        out.dumps
            .iter()
            .find(|d| d.0 == "accumulated")
            .map(|d| d.3.clone())
            .unwrap_or_else(|| panic!("{label}: no `accumulated` dump"))
    };
    let passes = |out: &skin_render::renderer::FrameOutput| {
        let names = out.pass_ms.iter().map(|p| p.0.as_str());
        names.filter(|n| n.starts_with("accumulate")).count()
    };
    let (folded_sum, unfolded_sum) = (sum(&dumped), sum(&unfolded));
    let (folded_passes, unfolded_passes) = (passes(&dumped), passes(&unfolded));
    let mut chain_sizes: Vec<(usize, u32)> = dumped
        .dumps
        .iter()
        .filter_map(|(name, w, _, _)| Some((name.strip_prefix("blur")?.parse().ok()?, *w)))
        .collect();
    chain_sizes.sort();
    let tsm_texel_bytes = skin_vk::format_texel_bytes(r.tsm_format()).expect("a sized format");
    r.destroy(&ctx);
    ctx.finish()
        .unwrap_or_else(|e| panic!("{label}: validation messages or leaks: {e}"));
    Both {
        summed: skin_tests::final_image(&summed),
        accumulated: skin_tests::final_image(&accumulated),
        summed_memory,
        accumulated_memory,
        chain_sizes: chain_sizes.into_iter().map(|(_, w)| w).collect(),
        tsm_texel_bytes: u64::from(tsm_texel_bytes),
        unfolded: skin_tests::final_image(&unfolded),
        folded_sum,
        unfolded_sum,
        folded_passes,
        unfolded_passes,
    }
}

/// The folded frame against the unfolded one (see the module docs for the bounds); `separate`:
/// how many shares keep a pass of their own when folded (the last texture's, and those whose next
/// U pass does not run on the sum's grid).
fn check_fold(tag: &str, both: &Both, separate: usize) {
    assert_eq!(both.folded_sum.len(), both.unfolded_sum.len(), "{tag}");
    let (mut max_d, mut max_v) = (0.0f64, 0.0f64);
    for (a, b) in both.folded_sum.chunks(4).zip(both.unfolded_sum.chunks(4)) {
        for ch in 0..3 {
            max_d = max_d.max((a[ch] as f64 - b[ch] as f64).abs());
            max_v = max_v.max((b[ch] as f64).abs());
        }
    }
    let (rel, _, pixels) = compare(&both.accumulated, &both.unfolded);
    eprintln!(
        "{tag}: folded vs unfolded: accumulated largest difference {:.3e} of the largest value \
         {max_v:.4}, final image relative RMS {:.3e} over {pixels} px; accumulate passes {} \
         folded, {} unfolded",
        max_d / max_v,
        rel,
        both.folded_passes,
        both.unfolded_passes
    );
    assert!(max_v > 0.0, "{tag}: the accumulated sum is black");
    assert!(
        max_d <= 1e-5 * max_v,
        "{tag}: folded sum differs by {:.3e} of its largest value (bound 1e-5)",
        max_d / max_v
    );
    assert!(
        rel <= 1e-4,
        "{tag}: folded frame {rel:.3e} RMS from unfolded (bound 1e-4)"
    );
    assert_eq!(both.unfolded_passes, both.chain_sizes.len() + 1, "{tag}");
    assert_eq!(both.folded_passes, separate, "{tag}");
}

/// RMS of the RGB difference over the RMS of `reference`, over the pixels whose reference
/// luminance is above 1e-3, the largest difference over the largest reference channel there,
/// and how many pixels that is.
fn compare(test: &RgbaImage, reference: &RgbaImage) -> (f64, f64, usize) {
    let (mut se, mut s2, mut max_d, mut max_v, mut count) = (0.0, 0.0, 0.0f64, 0.0f64, 0);
    for (a, b) in test.data.iter().zip(&reference.data) {
        if luminance(*b) <= 1e-3 {
            continue;
        }
        count += 1;
        for ch in 0..3 {
            let d = a[ch] as f64 - b[ch] as f64;
            se += d * d;
            s2 += (b[ch] as f64).powi(2);
            max_d = max_d.max(d.abs());
            max_v = max_v.max(b[ch] as f64);
        }
    }
    ((se / s2).sqrt(), max_d / max_v, count)
}

fn check(tag: &str, both: &Both, rms_bound: f64, min_pixels: usize) {
    let (rel, max_rel, pixels) = compare(&both.accumulated, &both.summed);
    eprintln!(
        "{tag}: chain sizes {:?}; accumulated vs summed in the final pass: relative RMS {:.4} %, \
         largest difference {:.3} % of the largest value, over {pixels} px; graph transients \
         {:.1} MiB summed, {:.1} MiB accumulated (unaliased {:.1} / {:.1})",
        both.chain_sizes,
        100.0 * rel,
        100.0 * max_rel,
        both.summed_memory.transient_bytes as f64 / MIB as f64,
        both.accumulated_memory.transient_bytes as f64 / MIB as f64,
        both.summed_memory.unaliased_transient_bytes as f64 / MIB as f64,
        both.accumulated_memory.unaliased_transient_bytes as f64 / MIB as f64,
    );
    assert!(pixels >= min_pixels, "{tag}: only {pixels} lit pixels");
    assert!(
        rel <= rms_bound,
        "{tag}: accumulated sum is {:.4} % RMS from the final pass's (bound {:.3} %)",
        100.0 * rel,
        100.0 * rms_bound
    );
    assert!(
        both.accumulated_memory.transient_bytes < both.summed_memory.transient_bytes,
        "{tag}: accumulation saved no memory: {:?} vs {:?}",
        both.accumulated_memory,
        both.summed_memory
    );
}

fn sphere(reduced: bool) -> Scene {
    let mut s = TwoLightSphere {
        size: 192,
        map_size: 256,
        render: "tsm = true\nseams = true\nstretch = true",
        ..Default::default()
    }
    .scene("accumulate.toml");
    s.render.reduced_blur = reduced;
    s
}

/// The head at the paper's row, full-resolution chain; and the graph's images there.
#[test]
fn head_scan_accumulated_matches_the_final_pass_sum_and_fits_90_mib() {
    let both = render_both("accumulate_head", &head_at_paper_row(false));
    check("head, reduced_blur off", &both, HEAD_RMS, 200_000);
    assert_eq!(both.chain_sizes, [1024; 5]);
    check_fold("head, reduced_blur off", &both, 1);

    // Graph images at the paper's row with accumulation (lavapipe's RGBA16 UNORM TSM format, 8
    // bytes a texel; 16 where a device falls back to RGBA32F): at most four 1024² RGBA16F images
    // live at once (a chain texture and its stretch, the blur step's temporary pair: 32 MiB), the
    // accumulated sum (RGBA32F, 16 MiB), the two translucent shadow maps and the TSM term (3 x 8
    // MiB), one 1024² D32 depth image that the two shadow passes and the final pass share (4
    // MiB) and the lights' shadow visibility for the final pass's specular (RGBA8, 4 MiB,
    // dilated in place; issue 12): 80 MiB, against 144 MiB when the final pass sums the chain.
    // The 8 MiB RGBA16F target is imported.
    let texels = 1024 * 1024;
    let expected =
        4 * texels * 8 + texels * 16 + 3 * texels * both.tsm_texel_bytes + texels * 4 + texels * 4;
    assert_eq!(
        both.accumulated_memory.transient_bytes,
        expected,
        "{} MiB",
        both.accumulated_memory.transient_bytes / MIB
    );
    assert_eq!(both.accumulated_memory.imported_bytes, texels * 8);
    let total = both.accumulated_memory.transient_bytes + both.accumulated_memory.imported_bytes;
    if both.tsm_texel_bytes == 8 {
        assert!(total <= 90 * MIB, "{} MiB", total / MIB);
    }
}

#[test]
fn head_scan_accumulated_matches_with_reduced_blur() {
    let both = render_both("accumulate_head_reduced", &head_at_paper_row(true));
    check("head, reduced_blur on", &both, HEAD_REDUCED_RMS, 200_000);
    assert_eq!(both.chain_sizes, [1024, 1024, 1024, 1024, 512]);
    // Textures 0 to 3 fold; 4 (its next step halves) and 5 (the last) keep their passes.
    check_fold("head, reduced_blur on", &both, 2);
}

#[test]
fn two_light_sphere_accumulated_matches_the_final_pass_sum() {
    let both = render_both("accumulate_sphere", &sphere(false));
    check("sphere, reduced_blur off", &both, SPHERE_RMS, 5_000);
    assert_eq!(both.chain_sizes, [256; 5]);
    check_fold("sphere, reduced_blur off", &both, 1);
}

#[test]
fn two_light_sphere_accumulated_matches_with_reduced_blur() {
    let both = render_both("accumulate_sphere_reduced", &sphere(true));
    check("sphere, reduced_blur on", &both, SPHERE_REDUCED_RMS, 5_000);
    assert!(
        both.chain_sizes.last().is_some_and(|&s| s < 256),
        "nothing was reduced: {:?}",
        both.chain_sizes
    );
    // The m full-resolution textures (texture 0, the irradiance, and blur{i} at 256) come first;
    // all but the last of them fold (the next step of the last halves), so m - 1 of the
    // 1 + chain_sizes.len() shares lose their pass.
    let m = 1 + both.chain_sizes.iter().filter(|&&s| s == 256).count();
    check_fold(
        "sphere, reduced_blur on",
        &both,
        1 + both.chain_sizes.len() - (m - 1),
    );
}

// Bounds (relative RMS). Measured with the TSM's thickness along the normal (issue 9, 2026-12-24):
// head 0.0701 %, reduced 0.0694 %; sphere 0.3231 %, reduced 0.3178 %. Before it (the thickness
// along the light's path, thicker, so much less light through thin regions): 0.0054 %, 0.0091 %,
// 0.0639 %, 0.0637 %. The difference is the thin-region light's interpolation (see the module
// docs), so it grew with that light, 5x to 13x. Which of the two is nearer the truth: with the
// accumulation the ordering tests' skin1 head scan with TSM on measures RMSE 0.016783 against the
// reference at 6 Gaussians, with the final pass's own sum 0.018909 (crates/skin-accuracy
// tests/ordering.rs). The head's bounds are 2.5x the measured; the sphere's are the issue's
// 0.5 % (1.55x the measured: 2.5x would exceed what issue 12 allows an approximated step).
const HEAD_RMS: f64 = 0.00175;
const HEAD_REDUCED_RMS: f64 = 0.00175;
const SPHERE_RMS: f64 = 0.005;
const SPHERE_REDUCED_RMS: f64 = 0.005;
