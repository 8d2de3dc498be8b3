//! A scene from calls renders what the same scene from constants renders: an albedo map from memory
//! (RGBA8 sRGB, every texel 128) against the constant albedo sRGB 128 decodes to, and an
//! equirect environment from memory (RGBA32F, every texel L) against the constant environment L.
//! Both pairs must agree (the texture path samples the map, the environment path projects the
//! texels to SH on the CPU; a constant gives exact SH either way).

mod common;

use std::f64::consts::PI;
use std::ffi::CString;
use std::ptr;

use common::*;
use skin_capi::*;

/// sRGB 128 / 255 decoded (IEC 61966-2-1).
fn srgb_to_linear(v: u8) -> f32 {
    let c = v as f64 / 255.0;
    (if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }) as f32
}

fn render_with(
    ctx: *mut SkinContext,
    material: &SkinMaterialDesc,
    env: &SkinEnvironmentDesc,
    light_count: i32,
) -> Vec<f32> {
    let toml = CString::new(PLANE_SCENE).unwrap();
    let info = SkinRendererCreateInfo {
        scene_toml: toml.as_ptr(),
        material,
        environment: env,
        light_count,
        ..Default::default()
    };
    let mut r = ptr::null_mut();
    // SAFETY: every pointer in `info` is a live local.
    expect_ok(unsafe { skin_renderer_create_with(ctx, &info, &mut r) });
    let (_, _, rgba, _) = render(r, 0);
    // SAFETY: live renderer.
    expect_ok(unsafe { skin_renderer_destroy(r) });
    rgba
}

/// max |a - b| over the peak of `b`, all four channels (the alpha channel's 1.0 is the peak here).
fn max_rel_diff(a: &[f32], b: &[f32]) -> f64 {
    let peak = b.iter().map(|v| v.abs() as f64).fold(0.0, f64::max);
    a.iter()
        .zip(b)
        .map(|(x, y)| (*x as f64 - *y as f64).abs())
        .fold(0.0, f64::max)
        / peak
}

#[test]
fn textures_and_environments_from_memory_render_as_their_constants() {
    let ctx = sync_context("capi scene calls");
    let grey = srgb_to_linear(128);
    let base = SkinMaterialDesc {
        profile: SKIN_PROFILE_PHYSICAL,
        sigma_a: [0.032, 0.17, 0.48],
        sigma_s_prime: [0.74, 0.88, 1.01],
        eta: 1.3,
        albedo: [grey; 3],
        roughness: 0.3,
        mix: 0.5,
        ..Default::default()
    };
    let texels = [128u8; 4 * 4 * 4];
    let albedo = SkinTextureDesc {
        texels: texels.as_ptr().cast(),
        texels_size: texels.len(),
        format: SKIN_TEXELS_RGBA8_SRGB,
        width: 4,
        height: 4,
        ..Default::default()
    };
    let mapped = SkinMaterialDesc {
        albedo_map: &albedo,
        ..base
    };
    let env_l = 0.25f32;
    let constant_env = SkinEnvironmentDesc {
        constant: [env_l; 3],
        intensity: 1.0,
        ..Default::default()
    };
    let env_texels: Vec<f32> = (0..16 * 8)
        .flat_map(|_| [env_l, env_l, env_l, 1.0])
        .collect();
    let env_map = SkinTextureDesc {
        texels: env_texels.as_ptr().cast(),
        texels_size: env_texels.len() * 4,
        format: SKIN_TEXELS_RGBA32F,
        width: 16,
        height: 8,
        ..Default::default()
    };
    let mapped_env = SkinEnvironmentDesc {
        map: &env_map,
        ..constant_env
    };
    let constant = render_with(ctx, &base, &constant_env, -1);
    let from_map = render_with(ctx, &mapped, &constant_env, -1);
    let from_env_texels = render_with(ctx, &base, &mapped_env, -1);
    let dark = render_with(
        ctx,
        &base,
        &SkinEnvironmentDesc {
            constant: [0.0; 3],
            ..constant_env
        },
        -1,
    );
    // The environment's share, against an independent number. The plane faces the light (E = pi
    // at normal incidence, so E / pi = 1) and sees the whole sky of the constant environment L = 0.25
    // (irradiance pi L, unoccluded); specular is off (PLANE_SCENE), so neither term loses energy
    // to rho_dt. Every pixel is Rd albedo (E + pi L) / pi, and Rd and the albedo cancel in
    // with / without environment = 1 + pi L / E = 1.25: the environment is 20 % of the total.
    // (The colleague's 2.4e-2 was max |with - without| over the peak of all four channels, and the
    // peak is the alpha channel's 1.0, not the colour: Rd_R albedo L = 0.44 * 0.216 * 0.25 = 0.024.
    // That number was right for what it measured; the renderer has no missing factor.)
    let want = 1.0 + PI * env_l as f64 / PLANE_E;
    let worst_env = (0..64 * 64)
        .flat_map(|p| (0..3).map(move |c| p * 4 + c))
        .map(|i| (constant[i] as f64 / dark[i] as f64 - want).abs() / want)
        .fold(0.0, f64::max);
    let c = (32 * 64 + 32) * 4;
    println!(
        "environment L = {env_l}: centre {:?} with, {:?} without (alpha {}); with / without = {:.5} \
         (want {want}); worst pixel {worst_env:.2e} off",
        &constant[c..c + 3],
        &dark[c..c + 3],
        constant[c + 3],
        constant[c] as f64 / dark[c] as f64,
    );
    // Measured 1.24952 at the centre, worst pixel 3.8e-4 off (half-float readback); limit 1e-3.
    assert!(
        worst_env <= 1e-3,
        "with / without the environment is {worst_env} off {want}"
    );
    let env_effect = max_rel_diff(&dark, &constant);
    // The environment alone on a white plane, no lights: E = pi L from the whole upper hemisphere,
    // so the exitance is Rd E / pi = Rd L (Rd the closed-form total, as `plane_expected` uses).
    // (The dipole, named: a physical medium's default model is photon beam diffusion, whose Rd
    // is not the closed form's.)
    let dipole = CString::new("dipole").unwrap();
    let white = SkinMaterialDesc {
        albedo: [1.0; 3],
        profile_model: dipole.as_ptr(),
        ..base
    };
    let env_only = render_with(ctx, &white, &constant_env, 0);
    let rd_l = plane_expected().map(|v| v / (PLANE_E / PI) * env_l as f64);
    let worst_env_only = (0..64 * 64)
        .flat_map(|p| (0..3).map(move |c| (p, c)))
        .map(|(p, c)| (env_only[p * 4 + c] as f64 - rd_l[c]).abs() / rd_l[c])
        .fold(0.0, f64::max);
    println!(
        "environment only, white: centre {:?} vs Rd L = {rd_l:.5?}; worst pixel {worst_env_only:.2e} off",
        &env_only[c..c + 3]
    );
    // Measured: worst pixel 1.5e-3 off (the Gaussian fit is 0.1-0.2 % off the profile's shape; the
    // weights are scaled to the closed-form Rd); limit 4e-3.
    assert!(
        worst_env_only <= 4e-3,
        "environment only: {worst_env_only} off Rd L"
    );
    let d_albedo = max_rel_diff(&from_map, &constant);
    let d_env = max_rel_diff(&from_env_texels, &constant);
    println!(
        "albedo map from memory vs constant: max diff {d_albedo:.2e} of peak; environment texels vs \
         constant: {d_env:.2e} of peak (the environment itself changes the image by {env_effect:.2e})"
    );
    // Measured: 2.44e-4 (one half-float step of the RGBA16F readback at the peak) and 0 (the SH
    // projection of a constant map is the constant's); limits about 3x one half-float step.
    assert!(d_albedo <= 7e-4, "albedo map from memory: {d_albedo}");
    assert!(d_env <= 7e-4, "environment texels: {d_env}");
    // The map is really used: the centre is grey albedo times the white render.
    let c = (32 * 64 + 32) * 4;
    assert!(from_map[c] > 0.01, "{:?}", &from_map[c..c + 4]);
    // SAFETY: no renderer is left.
    expect_ok(unsafe { skin_context_destroy(ctx) });
}
