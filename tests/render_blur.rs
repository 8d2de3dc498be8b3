//! Blur chain correctness (GPU Gems 3 ch. 14.4.3; REFERENCE.md s. 2-3): texture i of the chain is the
//! irradiance convolved with a Gaussian of variance v_(i+1) - v_1 (variances add; the first Gaussian is
//! the irradiance itself), which on a flat plane is, in texels^2, (v_(i+1) - v_1) t_u^2 along U and
//! (v_(i+1) - v_1) t_v^2 along V, with t the plane's texels per mm. The plane carries a checker albedo
//! with mix = 1, so the irradiance texture is the sharp checker and every blur is visible; each
//! dumped `blur{i}` is compared with that CPU convolution of the dumped irradiance, over the interior
//! (3 sigma of the widest blur from the border, where clamp-to-edge sampling differs).
//!
//! Tolerance: the RMS error over the image's contrast (the reference's standard deviation: the
//! mean would hide errors as the widest blurs flatten the checker), per step about 2.5x what is
//! measured (0.03 to 1.2 %). The GPU pass matches each step's variance exactly (issue 13 item 17;
//! tests/blur_kernel.rs) but not the Gaussian's shape.
//! On a plane mapped 2:1 (uv_scale = [2, 1]) the same must hold with stretch correction on, and fail
//! by a wide margin with it off (the blur then uses one mean texel density for both axes).
//! With `[render] reduced_blur` the chain's textures 3 to 5 are kept at 256² and 128²: each is compared
//! with the same CPU convolution sampled (bilinearly) at its own texel centres, and its stretch map
//! must hold the texel density of its own resolution (halved per halving).

use skin_render::cpu_reference::RgbaImage;
use skin_tests::{blur_aniso, diff_interior, dump, render, scene, temp_dir, write_png, Diff};

const SIZE_MM: f32 = 100.0;
const TEX: u32 = 512;
/// Checker squares of 64 texels (12.5 mm along V; 6.25 mm along U on the 2:1 plane), wide enough
/// that the widest blur (sigma 2.7 mm) leaves contrast to measure.
const SQUARE: u32 = 64;

struct Case {
    /// Per blur{i}: the comparison with the CPU convolution.
    diffs: Vec<Diff>,
    /// Interior mean of the stretch map (U, V) in texels per mm.
    stretch: [f64; 2],
    /// Per blur{i}: its side in texels and the interior mean of its stretch map (U, V).
    chain: Vec<(usize, [f64; 2])>,
    mean_tpm: f32,
}

fn run(label: &str, uv_scale: [f32; 2], stretch: bool, reduced: bool) -> Case {
    let dir = temp_dir(label);
    write_png(&dir.join("checker.png"), TEX, TEX, |x, y| {
        if ((x / SQUARE) + (y / SQUARE)) % 2 == 0 {
            [255, 255, 255]
        } else {
            [64, 64, 64]
        }
    });
    let text = format!(
        r#"
        [camera]
        position = [0.0, 0.0, 200.0]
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
        uv_scale = {uv_scale:?}
        segments = 4
        [material]
        preset = "deon-skin"
        albedo_map = "checker.png"
        mix = 1.0
        [render]
        irradiance_size = {TEX}
        shadow_size = 256
        specular = false
        tsm = false
        stretch = {stretch}
        reduced_blur = {reduced}
        "#
    );
    let s = scene(&text, &dir, label);
    let r = render(label, &s, &[0]);
    let out = &r.frames[0];
    let irradiance = dump(out, "irradiance");
    let g = &r.material.gaussians;
    // The plane's texel density, analytically: u = 0.5 + su x / w, so t_u = TEX su / w.
    let (tu, tv) = (
        (TEX as f32 * uv_scale[0] / SIZE_MM) as f64,
        (TEX as f32 * uv_scale[1] / SIZE_MM) as f64,
    );
    let widest = ((g.last().unwrap().0 - g[0].0) as f64).sqrt() * tu.max(tv);
    let margin = (3.0 * widest).ceil() as usize + 4;
    let mut diffs = Vec::new();
    let mut chain = Vec::new();
    for i in 1..g.len() {
        let v = (g[i].0 - g[0].0) as f64;
        let reference = blur_aniso(&irradiance, v * tu * tu, v * tv * tv);
        let blurred = dump(out, &format!("blur{i}"));
        let m = blurred.width;
        let reference = at_texel_centres(&reference, m);
        diffs.push(diff_interior(
            &blurred,
            &reference,
            margin * m / TEX as usize,
        ));
        let st = dump(out, &format!("stretch{i}"));
        chain.push((m, mean_xy(&st, margin * m / TEX as usize)));
    }
    let st = dump(out, "stretch");
    let stretch = mean_xy(&st, margin);
    let _ = std::fs::remove_dir_all(&dir);
    Case {
        diffs,
        stretch,
        chain,
        mean_tpm: r.mean_texels_per_mm,
    }
}

/// `img` (n x n) at the texel centres of an m x m grid over the same square, by bilinear
/// interpolation: centre j lies at (j + 0.5) n / m - 0.5 in `img`'s texels. `img` itself for m = n.
fn at_texel_centres(img: &RgbaImage, m: usize) -> RgbaImage {
    let n = img.width;
    if m == n {
        return img.clone();
    }
    let at = |j: usize| {
        let x = ((j as f64 + 0.5) * n as f64 / m as f64 - 0.5).max(0.0);
        let i = (x.floor() as usize).min(n - 2);
        (i, (x - i as f64) as f32)
    };
    let mut data = Vec::with_capacity(m * m);
    for y in 0..m {
        let (iy, fy) = at(y);
        for x in 0..m {
            let (ix, fx) = at(x);
            let lerp =
                |a: [f32; 4], b: [f32; 4], f: f32| [0, 1, 2, 3].map(|c| a[c] + f * (b[c] - a[c]));
            let top = lerp(img.get(ix, iy), img.get(ix + 1, iy), fx);
            let bottom = lerp(img.get(ix, iy + 1), img.get(ix + 1, iy + 1), fx);
            data.push(lerp(top, bottom, fy));
        }
    }
    RgbaImage {
        width: m,
        height: m,
        data,
    }
}

fn mean_xy(img: &RgbaImage, margin: usize) -> [f64; 2] {
    let (mut s, mut n) = ([0.0; 2], 0.0);
    for y in margin..img.height - margin {
        for x in margin..img.width - margin {
            let c = img.get(x, y);
            s[0] += c[0] as f64;
            s[1] += c[1] as f64;
            n += 1.0;
        }
    }
    s.map(|v| v / n)
}

fn report(label: &str, c: &Case) {
    for (i, d) in c.diffs.iter().enumerate() {
        eprintln!(
            "{label}: blur{}: RMS {:.3} % of mean, {:.3} % of contrast, max |err| {:.4} (mean {:.4})",
            i + 1,
            100.0 * d.rel_mean(),
            100.0 * d.rel_contrast(),
            d.max_abs,
            d.mean
        );
    }
    eprintln!(
        "{label}: stretch map interior mean (U, V) = ({:.4}, {:.4}) texels/mm; mean density {:.4}",
        c.stretch[0], c.stretch[1], c.mean_tpm
    );
}

#[test]
fn blur_chain_matches_cpu_gaussians_on_a_square_plane() {
    let c = run("blur_square", [1.0, 1.0], true, false);
    report("blur_square", &c);
    let t = (TEX as f32 / SIZE_MM) as f64;
    for k in 0..2 {
        assert!(
            (c.stretch[k] / t - 1.0).abs() < 0.01,
            "stretch {k} = {}",
            c.stretch[k]
        );
    }
    // RMS error over the image's contrast, per step: measured 0.029, 0.300, 0.211, 0.289 and
    // 0.549 % (limits about 2.5x).
    let limits = [0.075e-2, 0.75e-2, 0.55e-2, 0.75e-2, 1.4e-2];
    for (i, (d, limit)) in c.diffs.iter().zip(limits).enumerate() {
        assert!(
            d.rel_contrast() < limit,
            "blur{}: RMS {:.4} % of the contrast (limit {:.3} %)",
            i + 1,
            100.0 * d.rel_contrast(),
            100.0 * limit
        );
    }
}

#[test]
fn stretch_correction_makes_a_2to1_plane_blur_anisotropically() {
    let on = run("blur_stretch_on", [2.0, 1.0], true, false);
    report("blur_stretch_on", &on);
    let off = run("blur_stretch_off", [2.0, 1.0], false, false);
    report("blur_stretch_off", &off);
    let t = (TEX as f32 / SIZE_MM) as f64;
    assert!(
        (on.stretch[0] / (2.0 * t) - 1.0).abs() < 0.01,
        "stretch U {}",
        on.stretch[0]
    );
    assert!(
        (on.stretch[1] / t - 1.0).abs() < 0.01,
        "stretch V {}",
        on.stretch[1]
    );
    // RMS error over the contrast with stretch on: measured 0.034, 0.246, 0.229, 0.379 and 1.182 %.
    let limits = [0.085e-2, 0.6e-2, 0.6e-2, 0.95e-2, 3.0e-2];
    for (i, ((a, b), limit)) in on.diffs.iter().zip(&off.diffs).zip(limits).enumerate() {
        assert!(
            a.rel_contrast() < limit,
            "stretch on, blur{}: RMS {:.4} % of the contrast (limit {:.3} %)",
            i + 1,
            100.0 * a.rel_contrast(),
            100.0 * limit
        );
        // Stretch off blurs U with variance (7.24 / 10.24)^2 = 0.5x and V with 2x the right one.
        assert!(
            b.rms > 5.0 * a.rms,
            "stretch off, blur{}: RMS {:.4} is not much larger than with stretch on ({:.4})",
            i + 1,
            b.rms,
            a.rms
        );
    }
}

/// `[render] reduced_blur` on the square plane (5.12 texels/mm): blur3 is kept at 256², blur4 and
/// blur5 at 128² (sqrt(v_i - v_0) = 0.75 mm spans 1.92 texels at 256², 1.41 mm 1.80 at 128²) and
/// still match the CPU Gaussians of the full-resolution chain at their texel centres; their
/// stretch maps hold 2.56 and 1.28 texels/mm, the density of their own grids.
#[test]
fn reduced_chain_matches_cpu_gaussians_at_its_texel_centres() {
    let c = run("blur_reduced", [1.0, 1.0], true, true);
    report("blur_reduced", &c);
    let t = (TEX as f32 / SIZE_MM) as f64;
    eprintln!(
        "blur_reduced: (side, stretch U, V) per blur{{i}}: {:.4?}",
        c.chain
    );
    let sides: Vec<usize> = c.chain.iter().map(|(m, _)| *m).collect();
    assert_eq!(sides, [512, 512, 256, 128, 128], "chain texture sides");
    for (i, (m, st)) in c.chain.iter().enumerate() {
        let expected = t * *m as f64 / TEX as f64;
        for (k, v) in st.iter().enumerate() {
            assert!(
                (v / expected - 1.0).abs() < 0.01,
                "stretch{} axis {k}: {v:.4} texels/mm, expected {expected:.4} ({m}²)",
                i + 1
            );
        }
    }
    // RMS error over the image's contrast, per step: measured 0.029, 0.300, 0.291, 0.288 and
    // 0.628 % (the full chain's 0.029, 0.300, 0.211, 0.289 and 0.549 %: the reduced grids add
    // 0.08 % at most); limits about 2.4x.
    let limits = [0.075e-2, 0.75e-2, 0.7e-2, 0.7e-2, 1.5e-2];
    for (i, (d, limit)) in c.diffs.iter().zip(limits).enumerate() {
        assert!(
            d.rel_contrast() < limit,
            "blur{}: RMS {:.4} % of the contrast (limit {:.3} %)",
            i + 1,
            100.0 * d.rel_contrast(),
            100.0 * limit
        );
    }
}
