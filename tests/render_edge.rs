//! Edge response: across a sharp albedo edge (black | white, mix = 1 so the edge is in the irradiance
//! before the blurs), the final diffuse radiance along a line is (E / pi) sum_i w_i S_i(x), the
//! response of the sum of Gaussians to a unit step (REFERENCE.md s. 2; cpu_reference::edge_response).
//!
//! What is compared, and why: the chain's texture 0 is the irradiance itself and texture i is blurred
//! by v_(i+1) - v_1, so the renderer's profile is sum w_i G(v_i - v_1) (the first, 0.08 mm Gaussian is
//! below a texel and treated as a delta). The reference is therefore `edge_response` with variances
//! v_i - v_1, in which the first term is a sharp step; that step is a texel-sampled edge that the
//! final pass reads through a bilinear filter, i.e. a linear ramp one texel wide, and the reference
//! uses that ramp for it. The difference from the ideal sum w_i Phi(x / sqrt v_i) is printed too.
//! Tolerance: 1 % of the step height at every pixel on the line (measured 0.39 %).

use std::f64::consts::PI;

use skin_render::cpu_reference::edge_response;
use skin_tests::{
    albedo_edge_toml, edge_ramp, final_image, middle_row_on_plane, render, scene, temp_dir,
    write_edge_png, EdgeView,
};

const SIZE_MM: f32 = 100.0;
const TEX: u32 = 512;

#[test]
fn albedo_edge_follows_the_sum_of_gaussians_step_response() {
    let dir = temp_dir("edge");
    write_edge_png(&dir, TEX);
    let e0 = 3.0f64;
    let view = EdgeView {
        eye: [0.0, 0.0, 20.0],
        fov_y_deg: 30.0,
        width: 256,
        height: 64,
    };
    let render_keys = format!("irradiance_size = {TEX}");
    let text = albedo_edge_toml(&view, SIZE_MM, e0, "preset = \"deon-skin\"", &render_keys);
    let s = scene(&text, &dir, "edge");
    let r = render("edge", &s, &[0]);
    let img = final_image(&r.frames[0]);
    let g = &r.material.gaussians;
    let texel_mm = (SIZE_MM / TEX as f32) as f64;
    let chain: Vec<(f32, [f32; 3])> = g.iter().map(|&(v, w)| (v - g[0].0, w)).collect();
    let (w0, rest) = (g[0].1, &chain[1..]);
    let reference = |x: f64| {
        let smooth = edge_response(x, rest);
        let ramp = edge_ramp(x, texel_mm);
        [0, 1, 2].map(|c| e0 / PI * (smooth[c] + w0[c] as f64 * ramp))
    };
    let (mut worst, mut worst_ideal, mut worst_x) = (0.0f64, 0.0f64, 0.0);
    let mut samples = Vec::new();
    for (px, (x, got)) in middle_row_on_plane(&img, &s.camera).into_iter().enumerate() {
        let want = reference(x);
        let ideal = edge_response(x, g);
        for c in 0..3 {
            let step = e0 / PI * g.iter().map(|gi| gi.1[c] as f64).sum::<f64>();
            let err = (got[c] - want[c]).abs() / step;
            if err > worst {
                (worst, worst_x) = (err, x);
            }
            worst_ideal = worst_ideal.max((got[c] - e0 / PI * ideal[c]).abs() / step);
        }
        if px % 32 == 0 {
            samples.push(format!("x={x:+.2}mm R {:.4}/{:.4}", got[0], want[0]));
        }
    }
    eprintln!("edge: samples (got/reference): {}", samples.join(", "));
    eprintln!(
        "edge: max |error| {:.3} % of the step (at x = {worst_x:+.3} mm) vs the chain's response; \
         {:.3} % vs the ideal sum w_i Phi(x / sqrt v_i)",
        100.0 * worst,
        100.0 * worst_ideal
    );
    let _ = std::fs::remove_dir_all(&dir);
    // Measured 0.387 % of the step: bound 2.6x (was 1.5 %).
    assert!(worst < 0.01, "max error {worst} of the step height");
}
