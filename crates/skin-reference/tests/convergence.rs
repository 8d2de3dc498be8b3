//! Convergence of the reference:
//!
//! - its adaptive sum against the plain brute-force sum sum_i R(|x_o - x_i|) E(x_i) h^2 on a square
//!   lattice around x_o (spacing 0.005 mm within 1 mm of x_o, 0.02 mm beyond, E from the same
//!   irradiance function, R the exact sum of Gaussians), at points across an albedo edge on a plane
//!   with d'Eon's profile, whose narrowest Gaussian (sigma 0.08 mm) is the hard case; the lattice
//!   sum is itself checked against one twice as fine;
//! - doubling the point density (quality x sqrt 2: every length / sqrt 2) changes a rendered image
//!   (a sphere with a shadow terminator, procedural albedo, specular) by less than a stated amount.

mod common;

use common::{point_below, reference, scene, temp_dir, write_edge_map};
use glam::Vec3;
use skin_compare::{compare, CompareOptions, LinearImage, Mask};
use skin_profile::presets;
use skin_reference::{Reference, ReferenceSettings};

const EDGE_PLANE: &str = r#"
    [camera]
    position = [0.0, 0.0, 100.0]
    target = [0.0, 0.0, 0.0]
    width = 16
    height = 16
    [[light]]
    kind = "directional"
    direction = [0.0, 0.0, -1.0]
    irradiance = [1.0, 1.0, 1.0]
    [environment]   # black: nothing inherited from the default scene's ambient
    constant = [0.0, 0.0, 0.0]
    [mesh]
    primitive = "plane"
    size = [24.0, 24.0]
    segments = 4
    [material]
    preset = "deon-skin"
    albedo_map = "edge.png"
    mix = 1.0
    [render]
    specular = false
"#;

/// sum R(|d|) E(x_o + d) h^2 over a square lattice of cells `coarse` wide centred on x_o, keeping
/// cells whose centre is within r_max; a cell whose centre is within 1 mm is split into `split` x
/// `split` finer cells (so the fine and coarse parts tile the plane exactly).
fn lattice_sum(r: &Reference, x: f32, y: f32, coarse: f32, split: i32) -> Vec3 {
    let r_max = r.profile.r_max as f32;
    let gaussians = presets::deon_skin();
    let mut sum = [0.0f64; 3];
    let mut cell = |dx: f32, dy: f32, h: f32| {
        let d = (dx * dx + dy * dy).sqrt();
        let p = point_below(r, x + dx, y + dy, 10.0);
        let e = r.shading.irradiance(&r.surface, &p);
        let rr = skin_profile::fit::eval_sum(&gaussians, d as f64);
        for c in 0..3 {
            sum[c] += rr[c] * e[c] as f64 * (h * h) as f64;
        }
    };
    let n = (r_max / coarse).ceil() as i32;
    let fine = coarse / split as f32;
    for j in -n..n {
        for i in -n..n {
            let (cx, cy) = ((i as f32 + 0.5) * coarse, (j as f32 + 0.5) * coarse);
            let d = (cx * cx + cy * cy).sqrt();
            if d >= r_max {
                continue;
            }
            if d >= 1.0 {
                cell(cx, cy, coarse);
                continue;
            }
            for b in 0..split {
                for a in 0..split {
                    let (fx, fy) = (
                        i as f32 * coarse + (a as f32 + 0.5) * fine,
                        j as f32 * coarse + (b as f32 + 0.5) * fine,
                    );
                    cell(fx, fy, fine);
                }
            }
        }
    }
    Vec3::new(sum[0] as f32, sum[1] as f32, sum[2] as f32)
}

#[test]
fn adaptive_sum_converges_to_the_brute_force_sum() {
    let dir = temp_dir("brute");
    write_edge_map(&dir.join("edge.png"), 4096);
    let s = scene(EDGE_PLANE, &dir, "edge-plane");
    let xs = [-0.2f32, -0.05, 0.0, 0.05, 0.3];
    let y = 0.37f32;
    // The adaptive sum at quality 2 (every resolution length halved) is the yardstick.
    let sums = |q: f32| {
        let r = reference(&s, q);
        let (mut values, mut pieces) = (Vec::new(), 0);
        for &x in &xs {
            let (m, stats) = r.exitance_at(&point_below(&r, x, y, 10.0));
            values.push(m);
            pieces += stats.refined_pieces;
        }
        (r, values, pieces / xs.len() as u64)
    };
    let (best_reference, best, _) = sums(2.0);
    let step = 1.0f32; // the white side's exitance: d'Eon's weights sum to 1, E = 1
    let gap = |a: &[Vec3]| {
        a.iter()
            .zip(&best)
            .map(|(a, b)| (*a - *b).abs().max_element() / step)
            .fold(0.0f32, f32::max)
    };
    // The plain brute force at three lattice spacings (a quarter of that within 1 mm).
    let mut lattice_gaps = Vec::new();
    for coarse in [0.08f32, 0.04, 0.02] {
        let brute: Vec<Vec3> = xs
            .iter()
            .map(|&x| lattice_sum(&best_reference, x, y, coarse, 4))
            .collect();
        let g = gap(&brute);
        eprintln!(
            "brute-force lattice {coarse} mm ({} mm within 1 mm): max |brute force - adaptive (quality 2)| = {:.4} % of the step",
            coarse / 4.0,
            100.0 * g
        );
        lattice_gaps.push(g);
    }
    assert!(
        lattice_gaps.windows(2).all(|w| w[1] < w[0]),
        "the brute force does not converge towards the adaptive sum: {lattice_gaps:?}"
    );
    // Measured 0.028 % of the step (halving with the lattice spacing: 0.21, 0.057, 0.028 %).
    assert!(
        lattice_gaps[2] < 5e-4,
        "finest lattice vs adaptive: {}",
        lattice_gaps[2]
    );

    // The adaptive sum at lower qualities.
    let mut quality_gaps = Vec::new();
    for q in [0.5f32, 0.71, 1.0, 1.41] {
        let (r, values, pieces) = sums(q);
        let g = gap(&values);
        eprintln!(
            "quality {q:4.2}: spacing {:.3} mm, ratio {:.3}, finest {:.4} mm, {} points, {pieces} refined pieces per sum: max |quality q - quality 2| = {:.4} % of the step",
            r.resolution.spacing,
            r.resolution.ratio,
            r.resolution.min_cell,
            r.points.points.len(),
            100.0 * g
        );
        quality_gaps.push(g);
    }
    // Measured 0.011 % at quality 1, at most 0.04 % from quality 0.5 on.
    assert!(quality_gaps[2] < 3e-4, "quality 1: {quality_gaps:?}");
    assert!(quality_gaps.iter().all(|&g| g < 1e-3), "{quality_gaps:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn doubling_the_point_density_changes_the_image_little() {
    let text = r#"
        [camera]
        position = [0.0, 10.0, 70.0]
        target = [0.0, 0.0, 0.0]
        fov_y_deg = 30.0
        width = 40
        height = 40
        [[light]]
        kind = "point"
        position = [300.0, 150.0, -60.0]
        intensity = [60000.0, 58000.0, 56000.0]
        [environment]
        constant = [0.02, 0.02, 0.025]
        [mesh]
        primitive = "sphere"
        radius = 15.0
        segments = 64
        [material]
        preset = "deon-skin"
        albedo_procedural = true
    "#;
    let s = scene(text, ".".as_ref(), "sphere");
    let render = |q: f32| {
        let r = reference(&s, q);
        let f = r.render(false);
        eprintln!(
            "sphere quality {q}: {} points, {:.0} refined pieces per pixel, sums {:.2} s",
            r.points.points.len(),
            f.stats.refined_pieces as f64 / f.covered_pixels as f64,
            f.render_seconds
        );
        LinearImage::new(f.width, f.height, f.rgba, format!("quality {q}")).unwrap()
    };
    let (a, b) = (render(1.0), render(std::f32::consts::SQRT_2));
    let c = compare(
        &b,
        &a,
        &CompareOptions {
            mask: Mask::Lit,
            ..Default::default()
        },
    )
    .unwrap();
    let mean: f64 = (0..b.pixel_count())
        .filter(|&i| c.mask[i])
        .map(|i| b.rgb(i).iter().map(|&v| v as f64).sum::<f64>() / 3.0)
        .sum::<f64>()
        / c.metrics.pixels as f64;
    let m = c.metrics;
    eprintln!(
        "sphere, quality 1 vs sqrt 2: RMSE {:.3e} ({:.3} % of the mean {mean:.4}), mean relative {:.3} %, max {:.3e}, FLIP {:.4}",
        m.rmse,
        100.0 * m.rmse / mean,
        100.0 * m.mean_relative_error,
        m.max_error,
        m.flip_mean
    );
    // Measured 0.038 %.
    assert!(m.rmse / mean < 1e-3, "RMSE / mean = {}", m.rmse / mean);
}

/// Building points only near what the camera sees changes no pixel (beyond summation order).
#[test]
fn view_culling_is_exact() {
    let text = r#"
        [camera]
        position = [0.0, 0.0, 80.0]
        target = [0.0, 0.0, 0.0]
        fov_y_deg = 12.0
        width = 24
        height = 24
        [[light]]
        kind = "point"
        position = [200.0, 100.0, 100.0]
        intensity = [60000.0, 60000.0, 60000.0]
        [environment]   # black: nothing inherited from the default scene's ambient
        constant = [0.0, 0.0, 0.0]
        [mesh]
        primitive = "sphere"
        radius = 15.0
        segments = 48
        [material]
        preset = "deon-skin"
    "#;
    let s = scene(text, ".".as_ref(), "cull");
    let render = |view_only: bool| {
        let r = Reference::new(
            &s,
            0,
            &ReferenceSettings {
                progress: false,
                view_only,
                ..Default::default()
            },
        )
        .unwrap();
        (r.points.points.len(), r.render(false))
    };
    let ((n_all, all), (n_view, view)) = (render(false), render(true));
    let worst = all
        .rgba
        .iter()
        .zip(&view.rgba)
        .map(|(a, b)| (a - b).abs() / a.abs().max(1e-6))
        .fold(0.0f32, f32::max);
    eprintln!(
        "view culling: {n_view} of {n_all} points, worst relative pixel difference {worst:.2e}"
    );
    assert!(n_view < n_all * 3 / 4, "{n_view} of {n_all}");
    assert!(worst < 1e-5, "{worst}");
}
