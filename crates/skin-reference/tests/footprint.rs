//! The reference's output samples the final pass's maps at the mip level the camera pixel's
//! footprint selects, as the GPU does (issue 9: on the head scan's grazing rim the footprint spans
//! 10 to 40 texels, and the normal and specular maps at mip 0 there put the back light's specular
//! 1.4 (at 128²) to 3.3 (at 256²) off the real-time frame's).
//!
//! - `mip_chain_box_filters_and_blends_levels`: a 1-texel checkerboard's level 1 is 0.5 exactly,
//!   and halfway between levels 0 and 1 a white texel reads 0.75.
//! - `camera_footprint_is_the_projection_of_a_pixel`: the texture-coordinate derivatives of a
//!   camera hit on a plane seen at 80 degrees from its normal are the pixel's projection by the law
//!   of sines, s(delta) = D sin(delta) / cos(theta + delta).
//! - `grazing_highlight_on_a_fine_normal_map_matches_real_time`: a plane whose normal map tilts
//!   every other texel column by +-25 degrees, seen at 80 degrees with a directional light at the
//!   mirror direction. Its footprint is about 4.5 texels (mip 2.2), where the map averages flat:
//!   the GPU shades with the flat normal, whose specular is written out below in closed form. The
//!   reference with footprint mips gives that number and the real-time frame within a few %; at
//!   mip 0 it gives the tilted texels' weaker highlight (the old behaviour, shown to be far off).

use std::path::Path;

use glam::{Vec2, Vec3};
use skin_reference::shading::{MipChain, Texture};
use skin_reference::{Reference, ReferenceSettings};
use skin_render::material::{TexelFormat, TexelImage};
use skin_render::renderer::{FrameOptions, Renderer};
use skin_render::Scene;

#[test]
fn mip_chain_box_filters_and_blends_levels() {
    let n = 8u32;
    let texels: Vec<f32> = (0..n * n)
        .flat_map(|i| {
            let v = if (i % n + i / n) % 2 == 0 { 1.0 } else { 0.0 };
            [v, v, v, 1.0]
        })
        .collect();
    let image = TexelImage::new(n, n, TexelFormat::Rgba32F, bytemuck_f32(&texels)).unwrap();
    let chain = MipChain::new(&Texture::from_texels(&image));
    // Texel (2, 2) is white (x + y even); its centre.
    let tex = Vec2::splat(2.5 / n as f32);
    // A footprint of 2 texels: lambda = 1; of sqrt(2) texels: lambda = 0.5.
    let level = |texels: f32| Vec2::new(texels / n as f32, 0.0);
    assert_eq!(chain.sample(tex, Vec2::ZERO, Vec2::ZERO)[0], 1.0);
    assert!((chain.lambda(level(2.0), Vec2::ZERO) - 1.0).abs() < 1e-6);
    assert!((chain.sample(tex, level(2.0), Vec2::ZERO)[0] - 0.5).abs() < 1e-6);
    let half = chain.sample(tex, level(2f32.sqrt()), Vec2::ZERO)[0];
    assert!((half - 0.75).abs() < 1e-5, "{half}");
    // Past the last level (1 x 1, the mean): clamped there.
    assert!((chain.sample(tex, level(1e6), Vec2::ZERO)[0] - 0.5).abs() < 1e-6);
}

fn bytemuck_f32(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// View angle from the plane's normal, camera distance (mm), plane side (mm), image size.
const THETA_DEG: f32 = 80.0;
const D: f32 = 150.0;
const SIDE: f32 = 40.0;
const FOV_DEG: f32 = 6.0;
const W: u32 = 33;
const H: u32 = 32;
/// The normal map: 64 x 64, every other column tilted by +-TILT_DEG about the v axis.
const MAP: u32 = 64;
const TILT_DEG: f32 = 25.0;

fn scene(dir: &Path) -> Scene {
    let theta = THETA_DEG.to_radians();
    // The plane z = 0 (normal +z, u along +x, v along +y); the camera in the y-z plane, looking at
    // the origin, theta from the normal; the light at the mirror direction.
    let (s, c) = theta.sin_cos();
    let map = image::RgbaImage::from_fn(MAP, MAP, |x, _| {
        let t = TILT_DEG.to_radians() * if x % 2 == 0 { 1.0 } else { -1.0 };
        let enc = |v: f32| (((v + 1.0) * 0.5) * 255.0).round() as u8;
        image::Rgba([enc(t.sin()), enc(0.0), enc(t.cos()), 255])
    });
    map.save(dir.join("normals.png")).unwrap();
    let text = format!(
        r#"
        [camera]
        position = [0.0, {py}, {pz}]
        target = [0.0, 0.0, 0.0]
        up = [0.0, 1.0, 0.0]
        fov_y_deg = {FOV_DEG}
        width = {W}
        height = {H}
        [[light]]
        kind = "directional"
        direction = [0.0, {dy}, {dz}]
        irradiance = [1.0, 1.0, 1.0]
        [environment]
        constant = [0.0, 0.0, 0.0]
        intensity = 1.0
        [mesh]
        primitive = "plane"
        size = [{SIDE}, {SIDE}]
        segments = 4
        [material]
        preset = "deon-skin"
        albedo = [0.01, 0.01, 0.01]
        normal_map = "normals.png"
        rho_s = 0.18
        roughness = 0.3
        mix = 0.5
        [render]
        irradiance_size = 64
        shadow_size = 256
        tsm = false
        stretch = false
        seams = false
        specular = true
        "#,
        py = -D * s,
        pz = D * c,
        dy = -s,
        dz = -c,
    );
    Scene::from_toml_str(&text, dir, "grazing plane").unwrap_or_else(|e| panic!("{e}"))
}

fn temp_dir(tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("skin-reference-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn reference(scene: &Scene, footprint_mips: bool) -> Reference {
    Reference::new(
        scene,
        0,
        &ReferenceSettings {
            quality: 0.25,
            progress: false,
            footprint_mips,
            ..Default::default()
        },
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// Where the ray at angle delta (towards +y) from the view axis meets the plane, along y (mm):
/// the law of sines in the triangle camera, origin, hit (angles delta at the camera, 90 + theta
/// at the origin).
fn along(delta: f64) -> f64 {
    let theta = (THETA_DEG as f64).to_radians();
    D as f64 * delta.sin() / (theta + delta).cos()
}

#[test]
fn camera_footprint_is_the_projection_of_a_pixel() {
    let dir = temp_dir("footprint");
    let r = reference(&scene(&dir), true);
    // Column W / 2 (odd W: its centre is on the view axis, ndc x = 0), the pixel just below the
    // middle row: its quad's rows are H/2 and H/2 + 1.
    let (px, py) = (W / 2, H / 2);
    let p = r.camera_hit(px, py).expect("the plane is in view");
    let tan = (0.5 * FOV_DEG as f64).to_radians().tan();
    // Image row y (pixels, centres at i + 0.5) looks down by atan(ndc_y tan(fov / 2)).
    let delta = |y: f64| -((y / H as f64 * 2.0 - 1.0) * tan).atan();
    let y0 = (py & !1) as f64 + 0.5;
    // v = 0.5 + y / SIDE and tex.y = 1 - v.
    let expected_dy = -(along(delta(y0 + 1.0)) - along(delta(y0))) / SIDE as f64;
    eprintln!(
        "d tex / dy {:?} (expected y {expected_dy:.6}), d tex / dx {:?}",
        p.tex_dy, p.tex_dx
    );
    assert!(
        ((p.tex_dy.y as f64 - expected_dy) / expected_dy).abs() < 1e-3,
        "{} vs {expected_dy}",
        p.tex_dy.y
    );
    assert!(p.tex_dy.x.abs() < 1e-6 * expected_dy.abs() as f32 + 1e-7);
    // Across: the pixel's width at the hit's distance, D / cos(delta) x ... to first order the
    // view-facing width 2 D tan(fov / 2) / H: 5.8x smaller than along the slope at 80 degrees.
    let across = 2.0 * D as f64 * tan / H as f64 / SIDE as f64;
    assert!(
        ((p.tex_dx.x as f64 - across) / across).abs() < 0.02,
        "{} vs {across}",
        p.tex_dx.x
    );
    let lambda = r.shading.normal_mips.lambda(p.tex_dx, p.tex_dy) as f64;
    let expected = (expected_dy.abs() * MAP as f64).log2();
    eprintln!("mip level {lambda:.4} (expected {expected:.4})");
    assert!((lambda - expected).abs() < 2e-3);
    assert!(
        lambda > 2.0,
        "the test needs a footprint past mip 2: {lambda}"
    );
}

/// The Kelemen / Szirmay-Kalos specular times N.L in f64 (GPU Gems 3 ch. 14.3): N.L PH(N.H)
/// F(H.V) / |L + V|^2, PH = exp(-tan^2 / m^2) / (m^2 cos^4), Schlick's F with F0 = 0.028.
fn kelemen(n: Vec3, l: Vec3, v: Vec3, m: f64) -> f64 {
    let (n, l, v) = (n.as_dvec3(), l.as_dvec3(), v.as_dvec3());
    let h = l + v;
    let c = n.dot(h.normalize());
    let ph = (-(1.0 - c * c) / (c * c * m * m)).exp() / (m * m * c.powi(4));
    let f = 0.028 + 0.972 * (1.0 - h.normalize().dot(v)).powi(5);
    n.dot(l) * ph * f / h.length_squared()
}

#[test]
fn grazing_highlight_on_a_fine_normal_map_matches_real_time() {
    let dir = temp_dir("footprint-grazing");
    let scene = scene(&dir);
    let ctx = skin_vk::testing::test_context("reference footprint");
    let mut renderer = Renderer::new(&ctx, &scene).unwrap();
    let out = renderer
        .render(
            &ctx,
            0,
            FrameOptions {
                readback: true,
                dump_passes: false,
            },
        )
        .unwrap();
    renderer.destroy(&ctx);
    ctx.finish()
        .unwrap_or_else(|e| panic!("validation messages or leaks: {e}"));
    assert_eq!((out.width, out.height), (W, H));

    let with = reference(&scene, true).render(false);
    let without = reference(&scene, false).render(false);
    let eye = Vec3::from(scene.camera.position);
    let theta = THETA_DEG.to_radians();
    let l = Vec3::new(0.0, theta.sin(), theta.cos());
    let r = reference(&scene, true);
    // Over the covered pixels: the GPU against the closed-form flat-normal specular (rho_s E
    // Kelemen; the diffuse, albedo 0.01, is below 0.2 % of it), and the reference both ways.
    let (mut n, mut gpu_vs_flat, mut with_vs_gpu, mut without_vs_gpu) = (0, 0.0, 0.0, 0.0);
    for y in 0..H {
        for x in 0..W {
            let i = 4 * (y * W + x) as usize;
            let Some(p) = r.camera_hit(x, y) else {
                continue;
            };
            if with.rgba[i + 3] == 0.0 || out.image[i + 3] == 0.0 {
                continue;
            }
            let v = (eye - p.position).normalize();
            let flat = 0.18 * kelemen(Vec3::Z, l, v, 0.3);
            let gpu = out.image[i] as f64;
            n += 1;
            gpu_vs_flat += (gpu / flat - 1.0).abs();
            with_vs_gpu += (with.rgba[i] as f64 / gpu - 1.0).abs();
            without_vs_gpu += (without.rgba[i] as f64 / gpu - 1.0).abs();
        }
    }
    assert!(n >= 100, "too few covered pixels: {n}");
    let (gpu_vs_flat, with_vs_gpu, without_vs_gpu) = (
        gpu_vs_flat / n as f64,
        with_vs_gpu / n as f64,
        without_vs_gpu / n as f64,
    );
    eprintln!(
        "{n} pixels: mean |GPU / flat-normal closed form - 1| {gpu_vs_flat:.4}; mean |reference / \
         GPU - 1| with footprint mips {with_vs_gpu:.4}, at mip 0 {without_vs_gpu:.4}"
    );
    assert!(gpu_vs_flat < 0.05, "{gpu_vs_flat}");
    assert!(with_vs_gpu < 0.05, "{with_vs_gpu}");
    assert!(without_vs_gpu > 0.2, "{without_vs_gpu}");
}
