//! The screen-space method (`[render] method = "screen"`, Jimenez et al. 2015) through the real
//! renderer, against numbers known without it:
//!
//! - a flat plane facing the camera, uniformly lit, returns Rd E / pi (Rd from the profile crate's
//!   closed form; the kernel is normalised and the final pass multiplies by the weights' sum);
//! - across an albedo edge (mix = 1), the radiance follows the profile's edge response
//!   (E / pi) sum_i w_i Phi(x / sqrt v_i), which one x pass and one y pass of the separable kernel
//!   give exactly at their cell borders (`screen_kernel`), here smoothed by the one-texel bilinear
//!   ramp of the albedo map;
//! - at twice the camera distance the same edge, in mm, is unchanged (the kernel's width is in mm),
//!   and the variance of its derivative is the profile's sum_i w_i v_i / Rd;
//! - the GPU blur matches a CPU replica of `screen_blur.comp` along the line (the code does what it
//!   says), and how far that is from the exact edge response is printed and bounded (the 25-tap
//!   kernel's discretisation);
//! - a slab lit only from behind shows (E / pi) T(d) on its front face, T(d) = sum_i w_i
//!   e^(-d^2 / 2 v_i) (the thin-slab model of texture space), and 0 with `tsm = false`;
//! - on a plane seen 60 degrees off its normal the edge, in mm along the surface, is still the
//!   profile's (the depth-aware width: a width fixed in view mm would make its variance 4x);
//! - across a 20 mm depth step (a plate above a ground) no light crosses from the lit plate into the
//!   shadowed ground beside its silhouette (the follow-surface term).

use std::f64::consts::PI;
use std::path::Path;

use skin_profile::{dipole, Boundary, Medium, Slab};
use skin_render::cpu_reference::{edge_response, tsm_transmittance, RgbaImage};
use skin_render::screen_kernel::{focal_length_px, ScreenKernel};
use skin_shaders::interface::SCREEN_SIDE_TAPS;
use skin_tests::{
    albedo_edge_toml, back_lit_slab_toml, edge_ramp, final_image, middle_row_on_plane,
    pixel_on_plane_z0, render, scene, temp_dir, write_edge_png, EdgeView,
};

/// Max relative deviation from `want` over the pixels 16 or more from the border.
fn max_rel_error(img: &RgbaImage, want: [f64; 3]) -> [f64; 3] {
    let mut worst = [0.0f64; 3];
    for y in 16..img.height - 16 {
        for x in 16..img.width - 16 {
            let got = img.get(x, y);
            for c in 0..3 {
                worst[c] = worst[c].max((got[c] as f64 / want[c] - 1.0).abs());
            }
        }
    }
    worst
}

#[test]
fn flat_plane_returns_rd_e_over_pi() {
    let medium = Medium::new([0.032, 0.17, 0.48], [0.74, 0.88, 1.01], 1.3).expect("skin1");
    let rd = dipole::total_reflectance(&medium);
    let e0 = 2.0f64;
    let text = format!(
        r#"
        [camera]
        position = [0.0, 0.0, 150.0]
        target = [0.0, 0.0, 0.0]
        fov_y_deg = 30.0
        width = 128
        height = 128
        [[light]]
        kind = "directional"
        direction = [0.0, 0.0, -1.0]
        irradiance = [{e0}, {e0}, {e0}]
        [environment]
        constant = [0.0, 0.0, 0.0]
        [mesh]
        primitive = "plane"
        size = [100.0, 100.0]
        segments = 4
        [material]
        sigma_a = [0.032, 0.17, 0.48]
        sigma_s_prime = [0.74, 0.88, 1.01]
        eta = 1.3
        profile = "dipole"
        albedo = [1.0, 1.0, 1.0]
        mix = 0.5
        [render]
        method = "screen"
        shadow_size = 256
        specular = false
        "#
    );
    let s = scene(&text, Path::new("."), "screen-plane");
    let r = render("screen_plane", &s, &[0]);
    let img = final_image(&r.frames[0]);
    let want = rd.map(|rd| rd * e0 / PI);
    let err = max_rel_error(&img, want);
    eprintln!(
        "screen plane (E = {e0}): closed-form Rd {rd:.5?}, weights' sum {:.5?}; centre {:.5?} vs \
         Rd E / pi {want:.5?}; max rel. error {:.2e} {:.2e} {:.2e}",
        r.material.rd,
        &img.get(64, 64)[..3],
        err[0],
        err[1],
        err[2]
    );
    for (c, e) in err.iter().enumerate() {
        assert!(*e < 0.002, "channel {c}: max rel. error {e}");
    }
}

const EDGE_PLANE_MM: f32 = 100.0;
const EDGE_TEX: u32 = 512;
const EDGE_E: f64 = 3.0;
const EDGE_WIDTH: u32 = 512;
const EDGE_HEIGHT: u32 = 128;
const FOV_Y_DEG: f32 = 30.0;

/// One rendered line across the edge: `(x mm, radiance rgb)` per pixel, and the material's
/// Gaussians.
struct EdgeLine {
    samples: Vec<(f64, [f64; 3])>,
    gaussians: Vec<(f32, [f32; 3])>,
}

/// The edge scene (a black | white albedo edge at x = 0, mix = 1, `material` its profile) seen
/// from `distance` mm.
fn edge_line(distance: f32, material: &str, dir: &Path) -> EdgeLine {
    let view = EdgeView {
        eye: [0.0, 0.0, distance],
        fov_y_deg: FOV_Y_DEG,
        width: EDGE_WIDTH,
        height: EDGE_HEIGHT,
    };
    edge_line_from(&view, material, dir, &format!("screen-edge-{distance}"))
}

/// The edge scene seen from `view`: the middle row, each pixel with the x (mm) on the plane its
/// centre sees.
fn edge_line_from(view: &EdgeView, material: &str, dir: &Path, label: &str) -> EdgeLine {
    let text = albedo_edge_toml(view, EDGE_PLANE_MM, EDGE_E, material, "method = \"screen\"");
    let s = scene(&text, dir, label);
    let r = render(label, &s, &[0]);
    let img = final_image(&r.frames[0]);
    EdgeLine {
        samples: middle_row_on_plane(&img, &s.camera),
        gaussians: r.material.gaussians,
    }
}

/// The albedo map's bilinear ramp across the edge.
fn albedo_ramp(x: f64) -> f64 {
    edge_ramp(x, (EDGE_PLANE_MM / EDGE_TEX as f32) as f64)
}

/// A CPU replica of `screen_blur.comp` along the line (the image is constant along y, so the y
/// pass is the identity): the diffuse E albedo(x) at each pixel centre, read by the 25 taps at
/// +-o_k f / z pixels with linear interpolation, clamp to edge; taps off the image give their
/// weight to the centre. Times Rd / pi (the final pass; albedo^(1 - mix) = 1).
fn replica(line: &EdgeLine, distance: f64) -> Vec<[f64; 3]> {
    let kernel = ScreenKernel::new(&line.gaussians);
    let diffuse: Vec<f64> = line.samples.iter().map(|(x, _)| albedo_ramp(*x)).collect();
    let n = diffuse.len();
    let read = |q: f64| {
        // q in pixel units, pixel centres at i + 0.5.
        let t = (q - 0.5).clamp(0.0, (n - 1) as f64);
        let i = (t.floor() as usize).min(n - 2);
        let f = t - i as f64;
        diffuse[i] * (1.0 - f) + diffuse[i + 1] * f
    };
    let px_per_mm = focal_length_px(FOV_Y_DEG, EDGE_HEIGHT) as f64 / distance;
    (0..n)
        .map(|p| {
            let here = p as f64 + 0.5;
            [0, 1, 2].map(|c| {
                let mut sum = kernel.weights[0][c] * diffuse[p];
                for k in 1..=SCREEN_SIDE_TAPS {
                    for side in [-1.0, 1.0] {
                        let q = here + side * kernel.offsets_mm[k] * px_per_mm;
                        let w = kernel.weights[k][c];
                        sum += w * if (0.0..=n as f64).contains(&q) {
                            read(q)
                        } else {
                            diffuse[p]
                        };
                    }
                }
                EDGE_E / PI * kernel.rd[c] * sum
            })
        })
        .collect()
}

/// Max |a - b| over the line and channels, relative to the step E Rd / pi, and where.
fn max_line_error(line: &EdgeLine, want: impl Fn(usize) -> [f64; 3]) -> (f64, f64) {
    let rd: Vec<f64> = (0..3)
        .map(|c| line.gaussians.iter().map(|g| g.1[c] as f64).sum())
        .collect();
    let (mut worst, mut worst_x) = (0.0f64, 0.0);
    for (i, &(x, got)) in line.samples.iter().enumerate() {
        let w = want(i);
        for c in 0..3 {
            let err = (got[c] - w[c]).abs() / (EDGE_E / PI * rd[c]);
            if err > worst {
                (worst, worst_x) = (err, x);
            }
        }
    }
    (worst, worst_x)
}

/// (E Rd / pi) sum_i w_i Phi(x / sqrt v_i) / Rd, convolved with the albedo map's one-texel ramp.
fn analytic_edge(x: f64, g: &[(f32, [f32; 3])]) -> [f64; 3] {
    let texel = (EDGE_PLANE_MM / EDGE_TEX as f32) as f64;
    let n = 64;
    let mut sum = [0.0; 3];
    for i in 0..n {
        let s = ((i as f64 + 0.5) / n as f64 - 0.5) * texel;
        let e = edge_response(x - s, g);
        for c in 0..3 {
            sum[c] += e[c] / n as f64;
        }
    }
    sum.map(|v| EDGE_E / PI * v)
}

/// Variance (mm²) of the derivative of channel 0 of an edge line rising by `step`, over |x| < 10 mm.
fn edge_variance(samples: &[(f64, [f64; 3])], step: f64) -> f64 {
    let (mut m0, mut m1, mut m2) = (0.0, 0.0, 0.0);
    for w in samples.windows(2).filter(|w| w[0].0.abs() < 10.0) {
        let x = 0.5 * (w[0].0 + w[1].0);
        let d = (w[1].1[0] - w[0].1[0]) / step;
        (m0, m1, m2) = (m0 + d, m1 + d * x, m2 + d * x * x);
    }
    m2 / m0 - (m1 / m0).powi(2)
}

fn edge_dir() -> std::path::PathBuf {
    let dir = temp_dir("screen-edge");
    write_edge_png(&dir, EDGE_TEX);
    dir
}

#[test]
fn albedo_edge_follows_the_kernel_and_the_profile_edge_response() {
    let dir = edge_dir();
    let distance = 20.0;
    let line = edge_line(distance, "preset = \"deon-skin\"", &dir);
    let want = replica(&line, distance as f64);
    let (vs_replica, at_r) = max_line_error(&line, |i| want[i]);
    let g = line.gaussians.clone();
    let (vs_profile, at_p) = max_line_error(&line, |i| analytic_edge(line.samples[i].0, &g));
    let (replica_vs_profile, _) = {
        let pseudo = EdgeLine {
            samples: line
                .samples
                .iter()
                .zip(&want)
                .map(|((x, _), w)| (*x, *w))
                .collect(),
            gaussians: g.clone(),
        };
        max_line_error(&pseudo, |i| analytic_edge(line.samples[i].0, &g))
    };
    eprintln!(
        "screen edge (deon-skin, {distance} mm, {:.4} mm/px): max |GPU - CPU replica of the blur| \
         {:.3} % of the step (x = {at_r:+.3} mm); max |GPU - (E / pi) sum w_i Phi(x / sqrt v_i)| \
         {:.3} % (x = {at_p:+.3} mm); replica vs that {:.3} %",
        line.samples[1].0 - line.samples[0].0,
        100.0 * vs_replica,
        100.0 * vs_profile,
        100.0 * replica_vs_profile
    );
    assert!(vs_replica < 0.003, "GPU vs replica {vs_replica}");
    assert!(
        vs_profile < 0.03,
        "GPU vs the profile's edge response {vs_profile}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn kernel_width_in_mm_does_not_change_with_distance() {
    // Two Gaussians of sigma 1 and 2 mm, wide against the pixels at both distances (0.084 and
    // 0.167 mm), so that what is left is the kernel's width in mm: the edge, in mm, must be the
    // same at both distances, each the CPU replica's, and near the profile's own.
    let dir = edge_dir();
    let material = "gaussians = [[1.0, 0.5, 0.5, 0.5], [4.0, 0.5, 0.5, 0.5]]";
    let step = EDGE_E / PI;
    let mut lines = Vec::new();
    for distance in [20.0f32, 40.0] {
        let line = edge_line(distance, material, &dir);
        let want = replica(&line, distance as f64);
        let (vs_replica, _) = max_line_error(&line, |i| want[i]);
        let g = line.gaussians.clone();
        let (vs_profile, at) = max_line_error(&line, |i| analytic_edge(line.samples[i].0, &g));
        let variance = edge_variance(&line.samples, step);
        eprintln!(
            "screen edge (sigma 1 + 2 mm) at {distance} mm: max |GPU - replica| {:.3} % of the \
             step, max |GPU - profile edge response| {:.3} % (x = {at:+.3} mm); variance of the \
             edge's derivative {variance:.4} mm^2",
            100.0 * vs_replica,
            100.0 * vs_profile
        );
        assert!(
            vs_replica < 0.003,
            "at {distance} mm: GPU vs replica {vs_replica}"
        );
        assert!(
            vs_profile < 0.04,
            "at {distance} mm: GPU vs profile {vs_profile}"
        );
        let mm_per_px = line.samples[1].0 - line.samples[0].0;
        lines.push((line, variance, mm_per_px));
    }
    // The same x (mm) in both lines: the far line, interpolated at the near line's pixels.
    let (near, far) = (&lines[0].0.samples, &lines[1].0.samples);
    let mut worst = 0.0f64;
    for &(x, got) in near.iter().filter(|(x, _)| x.abs() < 8.0) {
        let j = far
            .partition_point(|(xf, _)| *xf < x)
            .clamp(1, far.len() - 1);
        let ((x0, a), (x1, b)) = (far[j - 1], far[j]);
        let t = (x - x0) / (x1 - x0);
        for c in 0..3 {
            worst = worst.max((got[c] - (a[c] + t * (b[c] - a[c]))).abs() / step);
        }
    }
    // The derivative of the edge is the kernel's 1D profile, so its variance is the profile's
    // sum w_i v_i / Rd = 2.5 mm^2, plus the albedo ramp's texel^2 / 12 and the blur's bilinear
    // reads, px^2 / 6 (the kernel's own second moment is 0.3 % below the profile's, see
    // tests/screen_kernel.rs).
    let texel = (EDGE_PLANE_MM / EDGE_TEX as f32) as f64;
    let mut worst_variance = 0.0f64;
    for (_, variance, mm_per_px) in &lines {
        let want = 2.5 + texel * texel / 12.0 + mm_per_px * mm_per_px / 6.0;
        let rel = variance / want - 1.0;
        eprintln!("screen edge: variance {variance:.4} mm^2 vs {want:.4} mm^2: {rel:+.4}");
        worst_variance = worst_variance.max(rel.abs());
    }
    eprintln!(
        "screen edge: max |20 mm line - 40 mm line| at the same x {:.3} % of the step",
        100.0 * worst
    );
    assert!(worst < 0.015, "lines differ by {worst}");
    assert!(worst_variance < 0.01, "variance off by {worst_variance}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The depth-aware width on a slope: the edge of `kernel_width_in_mm_does_not_change_with_distance`
/// (sigma 1 and 2 mm) seen 60 degrees off the plane's normal from 60 mm. On the screen the surface
/// is foreshortened by cos 60 = 0.5, so a kernel of fixed width in pixels per mm of view depth
/// would span twice the profile along the surface (variance 4x); the depth slope makes the taps
/// o_k f cos(theta) / z pixels apart, and in mm along the surface the edge must be the profile's:
/// the variance of its derivative sum w_i v_i / Rd = 2.5 mm^2 (plus the albedo ramp's texel^2 / 12
/// and the bilinear reads' (surface mm per px)^2 / 6), and the radiance at each surface x the edge
/// response (E / pi) sum_i w_i Phi(x / sqrt v_i) / Rd.
#[test]
fn kernel_width_in_mm_holds_on_a_tilted_plane() {
    let dir = edge_dir();
    let material = "gaussians = [[1.0, 0.5, 0.5, 0.5], [4.0, 0.5, 0.5, 0.5]]";
    let tilt = 60f32.to_radians();
    let view = EdgeView {
        eye: [60.0 * tilt.sin(), 0.0, 60.0 * tilt.cos()],
        fov_y_deg: 12.0,
        width: 256,
        height: 128,
    };
    let line = edge_line_from(&view, material, &dir, "screen-edge-tilted");
    let step = EDGE_E / PI;
    let g = line.gaussians.clone();
    // Over |x| < 10 mm along the surface (the view covers about -40 to +18 mm).
    let near: Vec<(f64, [f64; 3])> = line
        .samples
        .iter()
        .copied()
        .filter(|(x, _)| x.abs() < 10.0)
        .collect();
    assert!(near.len() > 50, "{} samples within 10 mm", near.len());
    let (mut worst, mut worst_x) = (0.0f64, 0.0);
    for &(x, got) in &near {
        let want = analytic_edge(x, &g);
        for c in 0..3 {
            let e = (got[c] - want[c]).abs() / step;
            if e > worst {
                (worst, worst_x) = (e, x);
            }
        }
    }
    let mm_per_px = near
        .windows(2)
        .map(|w| (w[1].0 - w[0].0).abs())
        .fold(0.0, f64::max);
    let variance = edge_variance(&line.samples, step);
    let texel = (EDGE_PLANE_MM / EDGE_TEX as f32) as f64;
    let want_variance = 2.5 + texel * texel / 12.0 + mm_per_px * mm_per_px / 6.0;
    let rel = variance / want_variance - 1.0;
    eprintln!(
        "screen edge on a plane tilted 60 degrees: up to {mm_per_px:.4} mm of surface per px; \
         max |GPU - profile edge response| {:.3} % of the step (x = {worst_x:+.3} mm); variance \
         of the edge's derivative along the surface {variance:.4} mm^2 vs {want_variance:.4} \
         ({:+.3} %; a width fixed in view mm would give 4x)",
        100.0 * worst,
        100.0 * rel
    );
    assert!(
        worst < 0.04,
        "tilted: GPU vs profile {worst} at x = {worst_x}"
    );
    assert!(rel.abs() < 0.02, "tilted: variance off by {rel}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The follow-surface term across a depth step: the plate 20 mm above the ground
/// (`write_plate_over_ground`), lit at 45 degrees (light travelling -x, so the plate's shadow
/// covers ground x in [-30, -10]), seen from (60, 0, 160) so that the plate's left edge (x = -10,
/// z = 20) hides the ground up to x = -20: in the image, the lit plate's edge borders the middle of
/// the ground's shadow. The step is 20 mm, 7.3 sigma of d'Eon's widest Gaussian (e^(-dz^2 / 2 v) =
/// 2e-12), so no light may cross it: ground pixels beside the plate's silhouette (ground x in
/// [-22, -20.5], 8 mm or more from the shadow's edges, where the ground's own scattering brings
/// sum_i w_i Q(8 mm / sigma_i) / Rd = 1.3e-4 of the lit value in red) must stay dark, while the
/// plate's pixels beside them stay lit (E cos 45 Rd / pi: the edge keeps its own light, the taps
/// across the step going back to the centre). The texture-space method, which cannot bleed across it, is measured alongside.
#[test]
fn follow_surface_keeps_light_from_crossing_a_depth_step() {
    let dir = temp_dir("screen-step");
    skin_tests::write_plate_over_ground(&dir);
    let e0 = 2.0f64;
    let rd: [f64; 3] = std::array::from_fn(|c| {
        skin_profile::presets::DEON_SKIN
            .iter()
            .map(|(_, w)| w[c])
            .sum()
    });
    let lit: [f64; 3] = std::array::from_fn(|c| e0 * 0.5f64.sqrt() * rd[c] / PI);
    for method in ["screen", "texture"] {
        let text = format!(
            r#"
            [camera]
            position = [60.0, 0.0, 160.0]
            target = [-20.0, 0.0, 0.0]
            up = [0.0, 1.0, 0.0]
            fov_y_deg = 12.0
            width = 128
            height = 128
            [[light]]
            kind = "directional"
            direction = [-0.70710678, 0.0, -0.70710678]
            irradiance = [{e0}, {e0}, {e0}]
            [environment]
            constant = [0.0, 0.0, 0.0]
            [mesh]
            obj = "plate.obj"
            scale = 1.0
            [material]
            preset = "deon-skin"
            albedo = [1.0, 1.0, 1.0]
            [render]
            method = "{method}"
            irradiance_size = 512
            shadow_size = 1024
            specular = false
            tsm = false
            "#
        );
        let label = format!("screen_step_{method}");
        let s = scene(&text, &dir, &label);
        let r = render(&label, &s, &[0]);
        let img = final_image(&r.frames[0]);
        // Walk the middle row: the plate's pixels end where the ground (z = 0) begins.
        let row = img.height / 2;
        let eye = glam::Vec3::from(s.camera.position);
        let (mut ground_max, mut ground_n) = ([0.0f64; 3], 0);
        let (mut plate_min, mut plate_n) = ([f64::INFINITY; 3], 0);
        for px in 0..img.width {
            let Some(g) = pixel_on_plane_z0(&s.camera, px, row) else {
                continue;
            };
            // The ray's point at z = 20 tells whether it crosses the plate first.
            let at_plate = eye + (g - eye) * ((eye.z - 20.0) / (eye.z - g.z));
            let on_plate = at_plate.x.abs() < 10.0 && at_plate.y.abs() < 10.0;
            let v = img.get(px, row);
            if std::env::var("SKIN_DEBUG_STEP").is_ok() && (-30.0..-5.0).contains(&g.x) {
                eprintln!(
                    "px {px} ground x {:.2} plate {on_plate} at_plate.x {:.2}: {:?}",
                    g.x, at_plate.x, v
                );
            }
            if on_plate && at_plate.x < -8.0 {
                plate_n += 1;
                for c in 0..3 {
                    plate_min[c] = plate_min[c].min(v[c] as f64);
                }
            } else if !on_plate && (-22.0..-20.5).contains(&g.x) {
                ground_n += 1;
                for c in 0..3 {
                    ground_max[c] = ground_max[c].max(v[c] as f64);
                }
            }
        }
        eprintln!(
            "{method}: {ground_n} ground pixels beside the plate's edge, brightest {:?} \
             (lit value {lit:.4?}); {plate_n} plate pixels within 2 mm of its edge, darkest \
             {plate_min:.4?}",
            ground_max.map(|v| format!("{v:.3e}"))
        );
        assert!(
            ground_n >= 3 && plate_n >= 3,
            "{method}: {ground_n} / {plate_n} pixels"
        );
        // Measured: ground 2.0e-4 of the lit value (screen; 1.3e-4 texture space), plate edge 0.9988
        // of it. Before the blur read each pixel of a tap's blend on its own depth: 1.4e-2 and 0.974
        // (the far surface's colour under the near one's depth).
        for c in 0..3 {
            assert!(
                ground_max[c] < 5e-4 * lit[c],
                "{method}: light crossed the 20 mm step: channel {c} = {} beside the plate",
                ground_max[c]
            );
            assert!(
                plate_min[c] > 0.997 * lit[c],
                "{method}: the plate's edge lost its light: channel {c} = {}",
                plate_min[c]
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Mean front-face radiance of a `thickness` mm slab lit only from behind, central quarter.
fn slab_front(preset: &str, thickness: f32, tsm: bool) -> ([f64; 3], Vec<(f32, [f32; 3])>) {
    let e0 = 10.0;
    let render_settings = format!("method = \"screen\"\ntsm = {tsm}");
    let text = back_lit_slab_toml(preset, thickness, e0, &render_settings);
    let label = format!("screen_slab_{preset}_d{thickness}_{tsm}");
    let s = scene(&text, Path::new("."), &label);
    let r = render(&label, &s, &[0]);
    let img = final_image(&r.frames[0]);
    let (mut sum, mut n) = ([0.0f64; 3], 0.0);
    for y in 48..80 {
        for x in 48..80 {
            let c = img.get(x, y);
            for k in 0..3 {
                sum[k] += c[k] as f64 / e0;
            }
            n += 1.0;
        }
    }
    (sum.map(|s| s / n), r.material.gaussians)
}

#[test]
fn back_lit_slab_transmits_e_t_over_pi() {
    for d in [1.0f32, 2.0] {
        let (got, g) = slab_front("deon-skin", d, true);
        let t = tsm_transmittance(d as f64, &g);
        let want = t.map(|t| t / PI);
        let rel: Vec<f64> = (0..3).map(|c| got[c] / want[c] - 1.0).collect();
        eprintln!("screen slab d = {d} mm: front radiance / E {got:.5?} vs T(d) / pi {want:.5?}: {rel:+.4?}");
        for r in &rel {
            assert!(r.abs() < 0.005, "d = {d}: {rel:?}");
        }
    }
    let (off, _) = slab_front("deon-skin", 1.0, false);
    eprintln!("screen slab, tsm off: {off:?}");
    assert_eq!(off, [0.0; 3], "no light may cross with tsm off");
}

#[test]
fn back_lit_physical_slab_follows_the_slab_law() {
    // A physical material transmits by texture space's slab law (skin_render::transmission): T(d) =
    // T_total(d) of a skin2 slab with its smooth boundary on both faces, from the profile crate's
    // multipole (independent of the renderer's table), where the semi-infinite model is 22-77 % off.
    let (_, sigma_s, sigma_a, eta) = skin_profile::presets::JENSEN_MEASURED[1];
    let medium = Medium::new(sigma_a, sigma_s, eta).expect("skin2");
    let mut worst = 0.0f64;
    for d in [1.0f32, 3.0] {
        let slab = Slab::new(
            medium,
            d as f64,
            Boundary::Smooth { eta },
            Boundary::Smooth { eta },
        )
        .expect("slab");
        let want = slab.totals().1.map(|t| t / PI);
        let (got, _) = slab_front("skin2", d, true);
        let rel: Vec<f64> = (0..3).map(|c| got[c] / want[c] - 1.0).collect();
        eprintln!("screen slab skin2 d = {d} mm: front radiance / E {got:.5?} vs T_total(d) / pi {want:.5?}: {rel:+.4?}");
        worst = rel.iter().fold(worst, |w, r| w.max(r.abs()));
    }
    assert!(worst < 0.006, "max relative error {worst}");
}
