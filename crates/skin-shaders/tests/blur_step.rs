//! The seven taps' closed-form step (`blur_pass.glsl` `seven_tap_step`, replicated in f32 by
//! `constants::seven_tap_step`) against the definition it replaces the fixed-point iteration of:
//! the taps' variance, bilinear spread included (`constants::seven_tap_variance`, f64), must be
//! sigma^2, so that variances add along the blur chain (GPU Gems 3 ch. 14.4.3).

use skin_shaders::constants::{
    seven_tap_m2, seven_tap_step, seven_tap_step_pieces, seven_tap_variance, sparse_outer,
    sparse_weight, SEVEN_STEP_PIECES,
};

/// The pieces are the variance itself, not a fit: var(J + t) = m2 J^2 + c_p + (2 m2 J + b_p) t on
/// the piece holding t, for every h (here 0 to 40 texels in steps of 1/1024 plus an offset that
/// avoids landing on the crossings only).
#[test]
fn the_pieces_are_the_variance_piecewise_linear_in_h() {
    let m2 = seven_tap_m2();
    for phase in [0.0, 0.5] {
        let pieces = seven_tap_step_pieces(phase);
        assert_eq!(pieces.len(), SEVEN_STEP_PIECES);
        let mut worst = 0.0f64;
        for i in 0..40 * 1024 {
            let h = i as f64 / 1024.0 + 1e-4;
            let (j, t) = (h.floor(), h - h.floor());
            let p = pieces
                .iter()
                .rev()
                .find(|p| p[0] <= t)
                .expect("piece 0 starts at 0");
            let var = m2 * j * j + p[2] + (2.0 * m2 * j + p[1]) * t;
            worst = worst.max((var - seven_tap_variance(h, phase)).abs());
        }
        eprintln!("phase {phase}: pieces vs the variance's definition, worst {worst:.2e} texel^2");
        // Measured 6.8e-13 at both phases (f64 rounding of the ~1700 texel^2 variances at h = 40).
        assert!(worst < 2e-12, "phase {phase}: {worst}");
    }
}

/// The f32 closed form gives sigma^2 over every sigma the chain can ask for (1 to 200 texels at
/// phase 0, where sigma < 1 takes the whole-texel kernel; 0.5 to 200 at phase 0.5, whose least
/// variance is 0.25), and h = 0 below that least variance.
#[test]
fn the_closed_form_step_gives_sigma_squared() {
    for (phase, lo) in [(0.0f32, 1.0f32), (0.5, 0.5)] {
        let mut worst = (0.0f64, 0.0f32);
        let n = 200_000;
        for i in 0..=n {
            // Log-spaced: as many samples per octave at 1 texel as at 100.
            let sigma = lo * (200.0 / lo).powf(i as f32 / n as f32);
            let h = seven_tap_step(sigma, phase);
            let want = (sigma as f64).powi(2);
            let rel = (seven_tap_variance(h as f64, phase as f64) / want - 1.0).abs();
            if rel > worst.0 {
                worst = (rel, sigma);
            }
        }
        eprintln!(
            "phase {phase}: closed-form step, worst relative variance error {:.2e} at sigma {}",
            worst.0, worst.1
        );
        // Measured 2.6e-7 (phase 0, at sigma 71) and 2.8e-7 (phase 0.5, at sigma 0.63): f32 rounding
        // only. The six fixed-point steps this replaces left up to 2.7e-5 and 1.3e-3 (f64).
        assert!(worst.0 < 1e-6, "phase {phase}: {worst:?}");
    }
    for sigma in [0.0f32, 0.1, 0.3, 0.49] {
        assert_eq!(seven_tap_step(sigma, 0.5), 0.0, "sigma {sigma}");
    }
}

/// The lean chain's three taps of the stretch-and-thickness texture (`blur_pass.glsl`
/// BLUR_CHAIN_SPARSE: weights 1 - 2 w, w, w at 0 and +-m h (m = 2, 3 when halving), w from
/// `sparse_weight`, h the
/// seven taps' step) have variance sigma^2 about the output texel's centre, so the stretch's and
/// the thickness's variances add along the chain as the irradiance's do. Checked independently of
/// the formula: each tap is expanded into the two texels the sampler mixes, with weights 1 - f and
/// f, and the second moment is summed over texels (f64), over sigma 1 to 200 at phase 0 and 0.5 to
/// 200 at phase 0.5 (as above), and sigma 0.05 to 1 on the whole-texel taps (h = 1) at phase 0.
#[test]
fn the_sparse_taps_have_variance_sigma_squared() {
    let texel_variance = |taps: &[(f64, f64)], phase: f64| {
        // (position in texels from the centre of texel 0, weight); the centre sits at `phase`.
        let (mut m0, mut m2) = (0.0, 0.0);
        for &(x, w) in taps {
            let j = x.floor();
            let f = x - j;
            for (t, wt) in [(j, 1.0 - f), (j + 1.0, f)] {
                m0 += w * wt;
                m2 += w * wt * (t - phase) * (t - phase);
            }
        }
        m2 / m0
    };
    let cases: [(f32, f32, f32, Option<f32>); 3] = [
        (0.0, 1.0, 200.0, None),
        (0.5, 0.5, 200.0, None),
        (0.0, 0.05, 0.999, Some(1.0)),
    ];
    for (phase, lo, hi, fixed_h) in cases {
        let mut worst = (0.0f64, 0.0f32);
        let n = 20_000;
        for i in 0..=n {
            let sigma = lo * (hi / lo).powf(i as f32 / n as f32);
            let h = fixed_h.unwrap_or_else(|| seven_tap_step(sigma, phase));
            let w2 = sparse_weight(sigma, h, phase);
            assert!((0.0..=0.5).contains(&w2), "sigma {sigma}: w2 {w2}");
            let (p, x) = (phase as f64, sparse_outer(phase) as f64 * h as f64);
            let taps = [
                (p - x, w2 as f64),
                (p, 1.0 - 2.0 * w2 as f64),
                (p + x, w2 as f64),
            ];
            let want = (sigma as f64).powi(2);
            let rel = (texel_variance(&taps, p) / want - 1.0).abs();
            if rel > worst.0 {
                worst = (rel, sigma);
            }
        }
        eprintln!(
            "phase {phase}, sigma {lo}..{hi}: sparse taps, worst relative variance error {:.2e} at \
             sigma {}",
            worst.0, worst.1
        );
        // Measured 2.0e-7 (phase 0), 2.8e-7 (phase 0.5), 5.9e-8 (whole-texel taps): f32 rounding.
        assert!(worst.0 < 2e-6, "phase {phase}: {:?}", worst);
    }
}
