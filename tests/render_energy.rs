//! Energy: a flat, uniformly lit plane of a physical material, specular off, must leave with radiance
//! Rd E / pi (REFERENCE.md s. 1: a diffusing half-space returns the fraction Rd of the irradiance,
//! spread as a Lambertian). Rd comes from the profile crate's closed form (Jensen et al. 2001), not
//! from the renderer's Gaussian weights: the scenes select the dipole model (`profile = "dipole"`),
//! whose energy-constrained fit (material.rs) makes the weights sum to exactly that Rd.

use skin_profile::{dipole, Medium};
use skin_render::cpu_reference::{point_irradiance, RgbaImage};
use skin_tests::{final_image, pixel_on_plane_z0, render, scene};
use std::path::Path;

/// Jensen et al. 2001's skin1 (REFERENCE.md s. 1), 1/mm.
const SIGMA_A: [f64; 3] = [0.032, 0.17, 0.48];
const SIGMA_S_PRIME: [f64; 3] = [0.74, 0.88, 1.01];
const ETA: f64 = 1.3;

fn closed_form_rd() -> [f64; 3] {
    dipole::total_reflectance(&Medium::new(SIGMA_A, SIGMA_S_PRIME, ETA).expect("skin1 is valid"))
}

/// A plane scene lit only by `light` (`[[light]]`, or `light = []` plus an `[environment]`): every
/// section is given, so nothing comes from the default scene.
fn plane_toml(light: &str, material: &str) -> String {
    let environment = if light.contains("[environment]") {
        ""
    } else {
        "[environment]\nconstant = [0.0, 0.0, 0.0]"
    };
    format!(
        r#"
        {light}
        {environment}
        [camera]
        position = [0.0, 0.0, 150.0]
        target = [0.0, 0.0, 0.0]
        fov_y_deg = 30.0
        width = 128
        height = 128
        [mesh]
        primitive = "plane"
        size = [100.0, 100.0]
        segments = 4
        [material]
        {material}
        albedo = [1.0, 1.0, 1.0]
        mix = 0.5
        [render]
        irradiance_size = 256
        shadow_size = 256
        specular = false
        "#
    )
}

/// Max relative deviation of `img` from `expected(px, py)` over the pixels 16 or more from the border
/// (the camera sees only the plane's interior: +-40 mm of its +-50 mm).
fn max_rel_error(img: &RgbaImage, expected: impl Fn(usize, usize) -> [f64; 3]) -> [f64; 3] {
    let mut worst = [0.0f64; 3];
    for y in 16..img.height - 16 {
        for x in 16..img.width - 16 {
            let (got, want) = (img.get(x, y), expected(x, y));
            for c in 0..3 {
                worst[c] = worst[c].max((got[c] as f64 / want[c] - 1.0).abs());
            }
        }
    }
    worst
}

#[test]
fn uniformly_lit_plane_returns_rd_e_over_pi() {
    let rd = closed_form_rd();
    // REFERENCE.md's table rounds the same closed form to 0.436, 0.227, 0.131.
    for (c, published) in [0.436, 0.227, 0.131].iter().enumerate() {
        assert!((rd[c] - published).abs() < 6e-4, "Rd[{c}] = {}", rd[c]);
    }
    let e0 = 2.0f32;
    let text = plane_toml(
        &format!(
            "[[light]]\nkind = \"directional\"\ndirection = [0.0, 0.0, -1.0]\nirradiance = [{e0}, {e0}, {e0}]"
        ),
        "sigma_a = [0.032, 0.17, 0.48]\nsigma_s_prime = [0.74, 0.88, 1.01]\neta = 1.3\nprofile = \"dipole\"",
    );
    let s = scene(&text, Path::new("."), "energy-directional");
    let r = render("energy_directional", &s, &[0]);
    let img = final_image(&r.frames[0]);
    let want = rd.map(|rd| rd * e0 as f64 / std::f64::consts::PI);
    let err = max_rel_error(&img, |_, _| want);
    let centre = img.get(64, 64);
    eprintln!(
        "energy (directional, E = {e0}): closed-form Rd = {rd:.5?}, renderer's weight sum = {:.5?}, \
         fit error of these weights {:?}; centre radiance {:.5?} vs Rd E / pi = {want:.5?}; max rel. error {err:.3?}",
        r.material.rd, r.material.fit_rel_error, &centre[..3]
    );
    for (c, e) in err.iter().enumerate() {
        assert!(*e < 0.01, "channel {c}: max rel. error {e} >= 1 %");
    }
}

#[test]
fn point_light_plane_follows_cos_over_d2() {
    let rd = closed_form_rd();
    // Far away (400 mm) relative to the profile (sigma < 3 mm): the blur of the smooth E(x) changes
    // it by ~ v |laplacian E| / 2 ~ 1e-5 relative, so radiance = Rd E(x) / pi pixel by pixel.
    let (light, intensity) = ([30.0f32, -20.0, 400.0], [160000.0f32, 150000.0, 140000.0]);
    let text = plane_toml(
        &format!("[[light]]\nkind = \"point\"\nposition = {light:?}\nintensity = {intensity:?}"),
        "preset = \"skin1\"\nprofile = \"dipole\"",
    );
    let s = scene(&text, Path::new("."), "energy-point");
    let r = render("energy_point", &s, &[0]);
    let img = final_image(&r.frames[0]);
    let cam = &s.camera;
    let expected = |x: usize, y: usize| {
        let p = pixel_on_plane_z0(cam, x, y).expect("pixel sees the plane");
        let e = point_irradiance(intensity, light, p.into(), [0.0, 0.0, 1.0]);
        [0, 1, 2].map(|c| rd[c] * e[c] / std::f64::consts::PI)
    };
    let err = max_rel_error(&img, expected);
    eprintln!(
        "energy (point light, preset skin1): weight sum {:.5?} vs closed-form Rd {rd:.5?}; \
         max rel. error vs Rd I cos / (pi d^2) per pixel {err:.3?}",
        r.material.rd
    );
    for (c, e) in err.iter().enumerate() {
        assert!(*e < 0.01, "channel {c}: max rel. error {e} >= 1 %");
    }
}

/// An equirectangular environment map whose radiance is L(w) = a + b w_z (order 1, so its order-2 SH
/// irradiance is exact) lights a plane facing +z: E = pi a + (2 pi / 3) b (the cosine-weighted
/// hemisphere integrals of 1 and of w_z), so the plane shows Rd E / pi. The map's directions follow
/// `skin_render::environment`'s documented lat-long convention (row 0 = +Y, u = 0 along -Z towards +X).
#[test]
fn environment_map_lights_the_plane_with_its_analytic_irradiance() {
    let (a, b) = (0.4f64, 0.3f64);
    let (w, h) = (128u32, 64u32);
    let mut rgba = Vec::with_capacity((w * h * 4) as usize);
    for row in 0..h {
        let theta = std::f64::consts::PI * (row as f64 + 0.5) / h as f64;
        for col in 0..w {
            let phi = 2.0 * std::f64::consts::PI * (col as f64 + 0.5) / w as f64;
            let wz = -theta.sin() * phi.cos();
            let l = (a + b * wz) as f32;
            rgba.extend_from_slice(&[l, l, l, 1.0]);
        }
    }
    let dir = skin_tests::temp_dir("env-map");
    skin_io::write_exr_rgba(dir.join("env.exr"), w, h, &rgba, skin_io::Precision::Float).unwrap();
    let text = plane_toml(
        "light = []\n[environment]\nmap = \"env.exr\"\nintensity = 1.0",
        "sigma_a = [0.032, 0.17, 0.48]\nsigma_s_prime = [0.74, 0.88, 1.01]\neta = 1.3\nprofile = \"dipole\"",
    );
    let s = scene(&text, &dir, "energy-environment");
    let r = render("energy_environment", &s, &[0]);
    let img = final_image(&r.frames[0]);
    let e = std::f64::consts::PI * a + 2.0 * std::f64::consts::PI / 3.0 * b;
    let rd = closed_form_rd();
    let want = rd.map(|rd| rd * e / std::f64::consts::PI);
    let err = max_rel_error(&img, |_, _| want);
    eprintln!("environment map a + b w_z: E = {e:.5}, want {want:.5?}, max rel. error {err:.4?}");
    for (c, e) in err.iter().enumerate() {
        assert!(*e < 0.01, "channel {c}: max rel. error {e} >= 1 %");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// The exit factor sends all of the exitance out (`shaders/final.frag`): a white skin1 plane
/// (closed-form dipole Rd), specular on (rho_s 0.3, below 1 / pi, so rho_dt is never clamped;
/// m 0.3), under a uniform environment of radiance L_env and nothing else (so the image holds no
/// specular). The light that entered is E_in = pi L_env t(2/3) (the irradiance pass's entry factor
/// t(mu) = 1 - rho_s a(mu) for an environment, a the lobe's albedo), so the plane's exitance is
/// M = Rd E_in. Seen from direction mu it shows L(mu) = M t(mu) / (pi <t>), <t> = 2 int t mu dmu,
/// and its outgoing flux pi int_0^1 L(sqrt(s)) ds (s = mu^2) is M: checked per view, and in total
/// by Gauss-Legendre in s over the rendered views (the rule's own error on the exact integrand is
/// printed). The chapter's unnormalised exit factor sends <t> M out.
#[test]
fn exit_factor_sends_all_of_the_exitance_out() {
    use skin_render::renderer::{FrameOptions, Renderer};
    use skin_render::tables::{specular_albedo, SKIN_F0};
    use std::f64::consts::PI;
    let (rho_s, m, l_env, dist) = (0.3f64, 0.3f64, 1.0f64, 1000.0f64);
    // The scene's camera (at 60 degrees; up = +z must not be the view direction), moved per view.
    let (y0, z0) = (-dist * 0.75f64.sqrt(), dist * 0.5);
    let text = format!(
        r#"
        light = []
        [environment]
        constant = [{l_env}, {l_env}, {l_env}]
        [camera]
        position = [0.0, {y0}, {z0}]
        target = [0.0, 0.0, 0.0]
        up = [0.0, 0.0, 1.0]
        fov_y_deg = 1.0
        width = 32
        height = 32
        [mesh]
        primitive = "plane"
        size = [200.0, 200.0]
        segments = 4
        [material]
        sigma_a = [0.032, 0.17, 0.48]
        sigma_s_prime = [0.74, 0.88, 1.01]
        eta = 1.3
        profile = "dipole"
        albedo = [1.0, 1.0, 1.0]
        mix = 0.5
        rho_s = {rho_s}
        roughness = {m}
        [render]
        irradiance_size = 256
        shadow_size = 256
        tsm = false
        specular = true
        "#
    );
    let s = scene(&text, Path::new("."), "energy-exit");
    let t = |mu: f64| (1.0 - rho_s * specular_albedo(mu, m, SKIN_F0, 96, 192)).max(0.0);
    let mean = skin_tests::exit_factor_mean(rho_s, m);
    let rd = closed_form_rd();
    let exitance = rd.map(|rd| rd * PI * l_env * t(2.0 / 3.0));

    // Views at the Gauss-Legendre nodes of s = mu^2 on [0, 1]; one renderer, the camera moved.
    let (nodes, weights) = skin_profile::hankel::gauss_legendre(6);
    let ctx = skin_vk::testing::test_context("energy_exit");
    let mut renderer = Renderer::new(&ctx, &s).expect("Renderer::new");
    let (mut flux, mut rule, mut worst_view) = ([0.0f64; 3], 0.0f64, 0.0f64);
    for (k, (x, w)) in nodes.iter().zip(&weights).enumerate() {
        let (s_k, w_k) = (0.5 * (x + 1.0), 0.5 * w);
        let mu = s_k.sqrt();
        let sin = (1.0 - mu * mu).sqrt();
        let mut cam = s.camera.clone();
        cam.position = [0.0, (-dist * sin) as f32, (dist * mu) as f32];
        renderer.set_camera(&cam).expect("camera");
        let out = renderer
            .render(
                &ctx,
                k as u32,
                FrameOptions {
                    readback: true,
                    dump_passes: false,
                },
            )
            .expect("render");
        let img = final_image(&out);
        let mut got = [0.0f64; 3];
        for y in 8..24 {
            for x in 8..24 {
                for (c, g) in got.iter_mut().enumerate() {
                    *g += img.get(x, y)[c] as f64 / 256.0;
                }
            }
        }
        let shape = t(mu) / mean;
        for c in 0..3 {
            let want = exitance[c] * shape / PI;
            worst_view = worst_view.max((got[c] / want - 1.0).abs());
            flux[c] += PI * w_k * got[c];
        }
        rule += w_k * shape;
        eprintln!(
            "exit factor: N.V = {mu:.3}: radiance {got:.5?} vs M t(mu) / (pi <t>) = {:.5?}",
            exitance.map(|e| e * shape / PI)
        );
    }
    let renderer_mean = renderer.material().rho_dt_mean;
    renderer.destroy(&ctx);
    ctx.finish().expect("validation messages or leaks");
    let ratio = [0, 1, 2].map(|c| flux[c] / exitance[c]);
    eprintln!(
        "exit factor: <t> = {mean:.5} (renderer's rho_dt_mean {:.5}); outgoing flux / (Rd E_in) = \
         {ratio:.5?} (the 6-point rule on the exact integrand: {rule:.5}); worst view {:.3} %",
        renderer_mean,
        100.0 * worst_view
    );
    // Measured 0.999 06, 0.999 45, 0.999 92 (the rule's own +0.08 % and the f16 image) and 0.244 %;
    // the unnormalised factor sent <t> = 95.5 % out.
    for (c, r) in ratio.iter().enumerate() {
        assert!(
            (r - 1.0).abs() < 3e-3,
            "channel {c}: flux / (Rd E_in) = {r}"
        );
    }
    assert!(worst_view < 6e-3, "worst view {worst_view}");
    assert!(
        1.0 - mean > 0.03,
        "<t> = {mean}: the test must see the difference"
    );
}
