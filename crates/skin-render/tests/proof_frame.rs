//! The proof frame on lavapipe under synchronization validation: the blur chain against a CPU
//! replica of `blur.comp`, the composite against `sharp + 0.5 blurred`, steady-state frames
//! allocating nothing and hitting the graph cache, zero validation messages and zero leaks.

use half::f16;
use skin_render::cpu_reference::{
    bilinear_taps_step, bilinear_taps_variance, gaussian_blur, tap_blur, Axis, RgbaImage, SEVEN_TAP,
};
use skin_render::harness::HarnessError;
use skin_render::proof::{ProofFrame, CLEAR, COMPOSITE_BLUR_WEIGHT};
use skin_vk::testing::test_context;

const SIZE: u32 = 128;
const SIGMA: f32 = 3.0;
/// Replica tolerance, relative to the image maximum: f16 storage of both passes (2^-11
/// relative each) plus the GPU's filtering arithmetic (bilinear weights at 8 sub-texel bits on
/// some implementations: < 1/512 of a texel step's contrast per tap).
const REPLICA_TOL: f32 = 2e-3;

fn to_image(w: u32, h: u32, rgba: &[f32]) -> RgbaImage {
    RgbaImage::from_fn(w as usize, h as usize, |x, y| {
        let i = (y * w as usize + x) * 4;
        [rgba[i], rgba[i + 1], rgba[i + 2], rgba[i + 3]]
    })
}

fn quantise_f16(img: &RgbaImage) -> RgbaImage {
    RgbaImage {
        data: img
            .data
            .iter()
            .map(|c| c.map(|v| f16::from_f32(v).to_f32()))
            .collect(),
        ..img.clone()
    }
}

/// CPU replica of one `blur.comp` pass (flags 0, sigma >= 1 texel): the seven taps `blur.comp` is
/// compiled with, bilinear, clamp-to-edge, weights normalised by their sum (1.001), at the step
/// where their variance, the bilinear filter's spread included, is sigma^2 (derived here by
/// bisection from that definition, not copied from the shader); alpha is the centre's.
fn replica_pass(img: &RgbaImage, axis: Axis, sigma: f32) -> RgbaImage {
    let sum: f64 = SEVEN_TAP.iter().sum();
    let w: Vec<f64> = SEVEN_TAP.iter().map(|x| x / sum).collect();
    let step = bilinear_taps_step(&w, sigma as f64);
    assert!((bilinear_taps_variance(&w, step) / (sigma as f64).powi(2) - 1.0).abs() < 1e-9);
    let mut out = tap_blur(img, axis, &w, |_, _| step as f32);
    for (o, c) in out.data.iter_mut().zip(&img.data) {
        o[3] = c[3];
    }
    out
}

/// Root-mean-square of a - b over RGB.
fn rms_rgb_diff(a: &RgbaImage, b: &[f32]) -> f32 {
    let (sum, n) = a
        .data
        .iter()
        .zip(b.chunks_exact(4))
        .flat_map(|(x, y)| (0..3).map(move |c| (x[c] - y[c]) as f64))
        .fold((0.0, 0usize), |(s, n), d| (s + d * d, n + 1));
    (sum / n as f64).sqrt() as f32
}

/// Max |a - b| over RGB.
fn max_rgb_diff(a: &RgbaImage, b: &[f32]) -> f32 {
    a.data
        .iter()
        .zip(b.chunks_exact(4))
        .flat_map(|(x, y)| (0..3).map(move |c| (x[c] - y[c]).abs()))
        .fold(0.0, f32::max)
}

fn max_rgb(a: &[f32]) -> f32 {
    a.chunks_exact(4)
        .flat_map(|p| p[..3].iter().copied())
        .fold(0.0, f32::max)
}

fn min_rgb(a: &[f32]) -> f32 {
    a.chunks_exact(4)
        .flat_map(|p| p[..3].iter().copied())
        .fold(f32::INFINITY, f32::min)
}

/// Spacing of f16 values at |v| (one unit in the last place).
fn ulp16(v: f32) -> f32 {
    let v = v.abs().max(f32::from(f16::MIN_POSITIVE));
    2f32.powi(v.log2().floor() as i32 - 10)
}

#[test]
fn proof_frame_matches_cpu_replica_and_reaches_steady_state() {
    let ctx = test_context("proof_frame");
    println!("device: {}", ctx.device_info().name);
    let mut frame = ProofFrame::new(&ctx).expect("proof frame");
    frame.set_capture_intermediate(true);

    // Frame 1 with readback: correctness.
    let out = frame.render(&ctx, SIZE, SIZE, SIGMA).expect("frame 1");
    assert!(!out.cache_hit, "first compile cannot hit the cache");
    let n = (SIZE * SIZE * 4) as usize;
    assert_eq!(out.sharp.len(), n);

    let sharp = to_image(SIZE, SIZE, &out.sharp);
    // The sphere covers the centre and the clear colour the corners (the mesh pass ran).
    let centre = sharp.get(SIZE as usize / 2, SIZE as usize / 2);
    let corner = sharp.get(0, 0);
    for c in 0..3 {
        assert!((corner[c] - CLEAR[c]).abs() < 1e-3, "corner {corner:?}");
    }
    assert!(centre[..3].iter().any(|v| *v > 0.1), "centre {centre:?}");
    let peak = max_rgb(&out.sharp);
    assert!(peak > 0.3, "sharp image max {peak}");

    // U pass alone, read back through a capture copy of the transient.
    let u_cpu = replica_pass(&sharp, Axis::U, SIGMA);
    let u_gpu = out.intermediate.as_ref().expect("captured");
    let u_err = max_rgb_diff(&u_cpu, u_gpu) / peak;
    // Both passes, the intermediate stored as RGBA16F like the GPU's.
    let v_cpu = replica_pass(&quantise_f16(&u_cpu), Axis::V, SIGMA);
    let v_err = max_rgb_diff(&v_cpu, &out.blurred) / peak;
    // A true Gaussian of variance sigma^2 per axis (what the 7-tap chain approximates).
    // Its errors relative to the image's contrast (max - min over RGB), not its level.
    let g_cpu = gaussian_blur(&sharp, (SIGMA * SIGMA) as f64);
    let contrast = peak - min_rgb(&out.sharp);
    let g_err = max_rgb_diff(&g_cpu, &out.blurred) / contrast;
    let g_rms = rms_rgb_diff(&g_cpu, &out.blurred) / contrast;
    let sharp_rms = rms_rgb_diff(&g_cpu, &out.sharp) / contrast;
    println!(
        "blur {SIZE}x{SIZE}, sigma {SIGMA} texels: max |GPU - replica| / max = U {u_err:.2e}, \
         U+V {v_err:.2e}; GPU vs true Gaussian / contrast ({contrast:.3}): max {g_err:.2e}, rms \
         {g_rms:.2e} (unblurred image vs true Gaussian: rms {sharp_rms:.2e})"
    );
    assert!(u_err < REPLICA_TOL, "U pass vs replica: {u_err}");
    assert!(v_err < REPLICA_TOL, "U+V vs replica: {v_err}");
    // Against the true Gaussian, relative to the image's contrast (0.88), measured on lavapipe:
    // rms 1.06e-2 (the unblurred image: 9.27e-2), max 0.161. Seven taps 0.96 sigma apart
    // undersample hard edges (checker squares, the sphere's rim): at an edge the 7-tap response is
    // a staircase of steps up to w_0 = 0.38 wide, smoothed only by the bilinear footprint, so
    // single pixels differ from the true Gaussian by ~0.16 of the contrast whatever the
    // implementation; that bound stays at 0.25 (1.55x), the rms at 2.4x.
    assert!(
        g_rms < 0.025,
        "7-tap chain vs true Gaussian: rms {g_rms} of the contrast"
    );
    assert!(
        g_rms < 0.25 * sharp_rms,
        "7-tap chain vs true Gaussian: rms {g_rms}, not far below the unblurred image's {sharp_rms}"
    );
    assert!(
        g_err < 0.25,
        "7-tap chain vs true Gaussian: max {g_err} of the contrast"
    );
    assert!(out.blurred.chunks_exact(4).all(|p| p[3] == 1.0), "alpha");

    // Composite: one f32 multiply-add of f16 inputs, rounded once to f16.
    let mut worst = 0.0f32;
    for ((c, s), b) in out.composite.iter().zip(&out.sharp).zip(&out.blurred) {
        let want = s + COMPOSITE_BLUR_WEIGHT * b;
        let err = (c - want).abs() / ulp16(want);
        worst = worst.max(err);
    }
    println!("composite: max |GPU - (sharp + 0.5 blurred)| = {worst:.2} f16 ulp");
    assert!(worst <= 1.0, "composite off by {worst} ulp");

    // The graph dump names every pass and the DOT is a digraph.
    for pass in ["mesh", "blur_u", "capture:blur_tmp", "blur_v", "composite"] {
        assert!(out.dump.contains(pass), "dump lacks {pass}:\n{}", out.dump);
        assert!(
            out.timings.iter().any(|(n, _)| n == pass),
            "no timing for {pass}"
        );
    }
    assert!(out.dot.starts_with("digraph"), "{}", out.dot);
    assert!(out.timings.iter().all(|(_, t)| *t >= 0.0 && t.is_finite()));

    // Frames 2 and 3: same structure, so the plan is cached and nothing is allocated.
    let before = ctx.allocation_count();
    let transients = frame.transients_created();
    for k in 2..=3 {
        let info = frame.draw(&ctx, SIZE, SIZE, SIGMA).expect("steady frame");
        assert!(info.cache_hit, "frame {k} missed the graph cache");
        assert_eq!(ctx.allocation_count(), before, "frame {k} allocated");
    }
    assert_eq!(frame.transients_created(), transients);
    assert_eq!(frame.cache().hits(), 2);
    assert_eq!(frame.cache().misses(), 1);
    // The steady frames produce the same image as frame 1.
    let again = frame.render(&ctx, SIZE, SIZE, SIGMA).expect("frame 4");
    assert_eq!(again.composite, out.composite);

    // Bad input is a typed error naming the parameter.
    for (w, h, s, param) in [(0, SIZE, SIGMA, "width"), (SIZE, SIZE, -1.0, "sigma")] {
        match frame.draw(&ctx, w, h, s) {
            Err(HarnessError::InvalidParameter { param: p, .. }) => assert_eq!(p, param),
            other => panic!(
                "expected InvalidParameter({param}), got {:?}",
                other.map(|_| ())
            ),
        }
    }

    frame.destroy(&ctx);
    ctx.finish().expect("no validation messages, no leaks");
}
