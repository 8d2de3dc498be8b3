//! CPU references checked against independent numbers: erf tables, kernel moments, Gaussian
//! composition, the analytic edge response, TSM transmittance and flat-plane irradiance.

use skin_render::cpu_reference::*;

#[test]
fn erf_matches_published_values() {
    // Abramowitz & Stegun table 7.1.
    for (x, want) in [
        (0.5, 0.5204998778),
        (1.0, 0.8427007929),
        (2.0, 0.9953222650),
        (3.0, 0.9999779095),
    ] {
        assert!((erf(x) - want).abs() < 1e-9, "erf({x}) = {}", erf(x));
        assert!((erf(-x) + want).abs() < 1e-9);
    }
    assert!((normal_cdf(1.0) - 0.8413447461).abs() < 1e-9);
}

#[test]
fn gaussian_kernel_sums_to_one_with_the_right_variance() {
    for v in [1.0, 2.25, 9.0, 30.0] {
        let k = gaussian_kernel(v);
        let (sum, var) = tap_kernel_moments(&k, 1.0);
        assert!((sum - 1.0).abs() < 1e-12, "v = {v}: sum {sum}");
        assert!(
            (var / v - 1.0).abs() < 3e-5,
            "v = {v}: kernel variance {var}"
        );
    }
    assert_eq!(gaussian_kernel(0.0), vec![1.0]);
}

#[test]
fn seven_tap_kernel_moments() {
    // sum = 0.006 * 2 + 0.061 * 2 + 0.242 * 2 + 0.383 = 1.001;
    // sum w k^2 = 2 (0.006 * 9 + 0.061 * 4 + 0.242) = 1.08, so variance = 1.08 / 1.001 step^2.
    // The weights come from skin_shaders::constants (f32), so to f32 precision.
    let (sum, var) = tap_kernel_moments(&SEVEN_TAP, 2.0);
    assert!((sum - 1.001).abs() < 1e-7, "{sum}");
    assert!((var - 4.0 * 1.08 / 1.001).abs() < 1e-6, "{var}");
}

#[test]
fn bilinear_taps_add_their_filter_spread() {
    // Whole-texel steps reach single texels: no spread.
    let (_, plain) = tap_kernel_moments(&SEVEN_TAP, 2.0);
    assert!((bilinear_taps_variance(&SEVEN_TAP, 2.0) - plain).abs() < 1e-12);
    // Step 1.5: taps at 1.5, 3, 4.5 texels, half-way taps spread by 1/4 texel^2 each:
    // 2 (0.242 (2.25 + 0.25) + 0.061 9 + 0.006 (20.25 + 0.25)) / 1.001.
    let want = 2.0 * (0.242 * 2.5 + 0.061 * 9.0 + 0.006 * 20.5) / 1.001;
    let got = bilinear_taps_variance(&SEVEN_TAP, 1.5);
    assert!((got - want).abs() < 1e-6, "{got} vs {want}");
    // The solved step gives sigma^2, and is shorter than the spread-free step sigma / sqrt(m2).
    for sigma in [1.0, 1.7, 3.0, 9.5] {
        let h = bilinear_taps_step(&SEVEN_TAP, sigma);
        let v = bilinear_taps_variance(&SEVEN_TAP, h);
        assert!(
            (v / (sigma * sigma) - 1.0).abs() < 1e-9,
            "sigma {sigma}: {v}"
        );
        assert!(
            h <= sigma / (1.08f64 / 1.001).sqrt() + 1e-12,
            "sigma {sigma}: step {h}"
        );
    }
}

fn second_moment_about(img: &RgbaImage, cx: f64, cy: f64) -> (f64, f64, f64) {
    let (mut m0, mut mx, mut my) = (0.0, 0.0, 0.0);
    for y in 0..img.height {
        for x in 0..img.width {
            let w = img.get(x, y)[0] as f64;
            m0 += w;
            mx += w * (x as f64 - cx).powi(2);
            my += w * (y as f64 - cy).powi(2);
        }
    }
    (m0, mx / m0, my / m0)
}

#[test]
fn blurs_compose_by_adding_variances() {
    let n = 65;
    let delta = RgbaImage::from_fn(n, n, |x, y| {
        if x == 32 && y == 32 {
            [1.0; 4]
        } else {
            [0.0; 4]
        }
    });
    let once = gaussian_blur(&delta, 4.0);
    let twice = gaussian_blur(&once, 5.0);
    let (mass, vx, vy) = second_moment_about(&twice, 32.0, 32.0);
    assert!((mass - 1.0).abs() < 1e-5, "mass {mass}");
    assert!(
        (vx - 9.0).abs() < 1e-3 && (vy - 9.0).abs() < 1e-3,
        "variances {vx} {vy}"
    );
    // Same via the coverage-aware chain with full coverage.
    let cov = coverage_blur(&coverage_blur(&delta_with_alpha(&delta), 4.0), 5.0);
    let (_, cx, _) = second_moment_about(&cov, 32.0, 32.0);
    assert!((cx - 9.0).abs() < 1e-3, "{cx}");
}

fn delta_with_alpha(img: &RgbaImage) -> RgbaImage {
    let mut out = img.clone();
    for c in &mut out.data {
        c[3] = 1.0;
    }
    out
}

#[test]
fn blurred_step_matches_the_analytic_edge_response() {
    // A sum of two Gaussians in texels^2; the edge sits at x = 48 (between texels 47 and 48).
    let profile = [(4.0f32, [0.6f32, 0.3, 0.1]), (25.0, [0.4, 0.7, 0.9])];
    let step = RgbaImage::from_fn(96, 4, |x, _| if x >= 48 { [1.0; 4] } else { [0.0; 4] });
    for x in 20..76 {
        let d = x as f64 + 0.5 - 48.0;
        let want = edge_response(d, &profile);
        let mut got = [0.0f64; 3];
        for &(v, w) in &profile {
            let b = gaussian_blur(&step, v as f64).get(x, 2);
            for c in 0..3 {
                got[c] += w[c] as f64 * b[c] as f64;
            }
        }
        for c in 0..3 {
            // A texel-sampled step is not the continuous step: the discrete blur is the midpoint rule
            // of the continuous convolution, error (h^2 / 24) |g'| <= phi(1) / (24 v) per Gaussian
            // (h = 1 texel, max |g'| = phi(1) / sigma^2 at x = sigma), plus higher-order terms.
            let bound: f64 = profile
                .iter()
                .map(|&(v, w)| w[c] as f64 * 0.2419707245 / (24.0 * v as f64))
                .sum::<f64>()
                + 1e-5;
            assert!(
                (got[c] - want[c]).abs() < bound,
                "x = {x}, channel {c}: {} vs {} (bound {bound})",
                got[c],
                want[c]
            );
        }
    }
    // Far side: sum of weights; at the edge: half of it.
    let e = edge_response(0.0, &profile);
    assert!((e[1] - 0.5).abs() < 1e-12);
}

#[test]
fn coverage_blur_does_not_bleed_and_equals_normalised_convolution() {
    // Left half covered with a constant colour, right half empty with garbage colour.
    let img = RgbaImage::from_fn(40, 8, |x, _| {
        if x < 20 {
            [0.3, 0.5, 0.7, 1.0]
        } else {
            [100.0, 100.0, 100.0, 0.0]
        }
    });
    let out = coverage_blur(&img, 9.0);
    for x in 0..20 {
        let c = out.get(x, 4);
        assert!(
            (c[0] - 0.3).abs() < 1e-5 && (c[2] - 0.7).abs() < 1e-5,
            "x = {x}: {c:?}"
        );
    }
    assert!(out.get(39, 4)[3] < 1e-6 && out.get(39, 4)[0] == 0.0);
    // The plain blur bleeds the garbage in.
    assert!(gaussian_blur(&img, 9.0).get(18, 4)[0] > 1.0);

    // Per-pass renormalisation with carried coverage == 2D normalised convolution, computed directly.
    let (w, h) = (13usize, 11usize);
    let hash = |k: usize| ((k as u64 * 2654435761) % 1000) as f32 / 1000.0;
    let img = RgbaImage::from_fn(w, h, |x, y| {
        let k = y * w + x;
        let a = if hash(k + 7) > 0.4 { hash(k + 3) } else { 0.0 };
        [hash(k), hash(k + 1), hash(k + 2), a]
    });
    let v = 2.0;
    let out = coverage_blur(&img, v);
    let k1 = gaussian_kernel(v);
    let r = (k1.len() / 2) as isize;
    for y in 0..h {
        for x in 0..w {
            let (mut num, mut den) = (0.0f64, 0.0f64);
            for dy in -r..=r {
                for dx in -r..=r {
                    let sx = (x as isize + dx).clamp(0, w as isize - 1) as usize;
                    let sy = (y as isize + dy).clamp(0, h as isize - 1) as usize;
                    let c = img.get(sx, sy);
                    let wgt = k1[(dx + r) as usize] * k1[(dy + r) as usize];
                    num += wgt * c[0] as f64 * c[3] as f64;
                    den += wgt * c[3] as f64;
                }
            }
            let o = out.get(x, y);
            assert!((o[3] as f64 - den).abs() < 1e-5);
            if den > 1e-6 {
                assert!(
                    (o[0] as f64 - num / den).abs() < 1e-4,
                    "({x}, {y}): {} vs {}",
                    o[0],
                    num / den
                );
            }
        }
    }
    // masked_blur is coverage_blur with alpha replaced by the mask.
    let mask: Vec<f32> = img.data.iter().map(|c| c[3]).collect();
    assert_eq!(masked_blur(&img, &mask, v), out);
}

#[test]
fn tap_blur_matches_discrete_convolution_and_preserves_linear_ramps() {
    let img = RgbaImage::from_fn(32, 6, |x, y| {
        [((x * 7 + y * 3) % 11) as f32, 1.0, x as f32, 1.0]
    });
    let k = gaussian_kernel(2.0);
    let taps = tap_blur(&img, Axis::U, &k, |_, _| 1.0);
    let reference = gaussian_blur(&img, 0.0); // identity
    let conv = {
        // U-only discrete convolution: blur rows by hand.
        let r = (k.len() / 2) as isize;
        RgbaImage::from_fn(32, 6, |x, y| {
            let mut s = [0.0f32; 4];
            for (i, w) in k.iter().enumerate() {
                let c = reference.get((x as isize + i as isize - r).clamp(0, 31) as usize, y);
                for ch in 0..4 {
                    s[ch] += *w as f32 * c[ch];
                }
            }
            s
        })
    };
    for (a, b) in taps.data.iter().zip(&conv.data) {
        assert!((a[0] - b[0]).abs() < 1e-5);
    }
    // A symmetric kernel leaves a linear ramp unchanged (away from the clamped edges), for any step.
    let out = tap_blur(&img, Axis::U, &SEVEN_TAP, |_, _| 1.7);
    for x in 8..24 {
        let want = x as f64 * 1.001; // the seven-tap weights sum to 1.001
        assert!((out.get(x, 2)[2] as f64 - want).abs() < 1e-4, "x = {x}");
    }
}

#[test]
fn tsm_transmittance_values() {
    // One Gaussian of variance 1 mm^2 at d = sqrt 2 mm: e^-1.
    let t = tsm_transmittance(2f64.sqrt(), &[(1.0, [1.0, 0.5, 0.0])]);
    assert!((t[0] - (-1f64).exp()).abs() < 1e-12 && (t[1] - 0.5 * (-1f64).exp()).abs() < 1e-12);
    assert_eq!(t[2], 0.0);
    // d = 0: the weights' sum.
    let t0 = tsm_transmittance(0.0, &[(0.1, [0.25, 0.5, 1.0]), (2.0, [0.75, 0.5, 0.0])]);
    assert_eq!(t0, [1.0, 1.0, 1.0]);
}

#[test]
fn flat_plane_irradiance_and_radiance() {
    let n = [0.0, 0.0, 1.0];
    // 250000 W/sr at 500 mm straight above: E = 1 / mm^2.
    let e = point_irradiance([250000.0; 3], [0.0, 0.0, 500.0], [0.0, 0.0, 0.0], n);
    assert!((e[0] - 1.0).abs() < 1e-12);
    // 300 mm to the side: d^2 = 340000, cos = 500 / 583.0952 = 0.8574929 -> E = 0.6305095.
    let e = point_irradiance([250000.0; 3], [0.0, 0.0, 500.0], [300.0, 0.0, 0.0], n);
    assert!((e[1] - 0.6305095).abs() < 1e-6, "{e:?}");
    // Directional light at 45 degrees: E0 cos 45.
    let e = directional_irradiance([2.0, 1.0, 0.0], [0.0, -1.0, -1.0], n);
    assert!((e[0] - 2f64.sqrt()).abs() < 1e-6 && (e[1] - 0.5f64.sqrt()).abs() < 1e-6);
    // Light from below the surface: no irradiance.
    assert_eq!(
        directional_irradiance([1.0; 3], [0.0, 0.0, 1.0], n),
        [0.0; 3]
    );
    // L = albedo rd E / pi.
    let l = plane_radiance(
        [0.5, 1.0, 1.0],
        [1.0, 0.436, 1.0],
        [std::f64::consts::PI; 3],
    );
    assert!((l[0] - 0.5).abs() < 1e-7 && (l[1] - 0.436).abs() < 1e-6);
}
