//! The per-frame API between frames, under validation + synchronization validation:
//!
//! - bad input to every setter is a typed error that names the value at fault, and changes
//!   nothing (the scene and the mesh read back as before, and the next frame renders as before);
//! - changes of structure (light count, toggles, Gaussian count, a new albedo) render exactly what
//!   a fresh renderer made for the changed scene renders (tolerance 0: the same commands on the
//!   same inputs), and going back to the first state renders the first image again;
//! - they rebuild only what changed: returning to the first state leaves exactly the objects of
//!   the first frames plus the seams-off pipeline variant, and finish() finds no leak.

use std::path::Path;

use skin_render::material::{AlbedoSource, MaterialDesc};
use skin_render::renderer::{
    FrameOptions, MaterialScalars, RenderError, RenderToggles, Renderer, RendererOptions,
};
use skin_render::scene::Light;
use skin_render::Scene;
use skin_tests::{max_abs_diff, scene};
use skin_vk::Context;

fn base_scene() -> Scene {
    let text = r#"
        [camera]
        position = [40.0, 30.0, 150.0]
        target = [0.0, 0.0, 0.0]
        width = 64
        height = 64
        [[light]]
        kind = "point"
        position = [150.0, 100.0, 200.0]
        intensity = [40000.0, 40000.0, 40000.0]
        [[light]]
        kind = "directional"
        direction = [0.3, -0.2, 1.0]
        irradiance = [0.4, 0.35, 0.3]
        [mesh]
        primitive = "sphere"
        radius = 30.0
        segments = 24
        [material]
        preset = "skin1"
        [render]
        irradiance_size = 128
        shadow_size = 128
    "#;
    scene(text, Path::new("."), "updates.toml")
}

const READBACK: FrameOptions = FrameOptions {
    readback: true,
    dump_passes: false,
};

fn render(ctx: &Context, r: &mut Renderer) -> Vec<f32> {
    r.render(ctx, 0, READBACK).expect("render").image
}

fn fresh(ctx: &Context, s: &Scene) -> Vec<f32> {
    let mut r = Renderer::with_options(
        ctx,
        s,
        RendererOptions {
            frames_in_flight: 1,
        },
    )
    .expect("fresh renderer");
    let img = render(ctx, &mut r);
    r.destroy(ctx);
    img
}

#[test]
fn bad_input_is_a_typed_error_and_changes_nothing() {
    let ctx = skin_vk::testing::test_context("render_updates_errors");
    let s = base_scene();
    let mut r = Renderer::new(&ctx, &s).expect("renderer");
    let before = render(&ctx, &mut r);
    let (scene_before, mesh_before) = (r.scene().clone(), r.mesh().clone());
    let n = mesh_before.positions.len();

    let mut nan_normals = mesh_before.normals.clone();
    nan_normals[3][1] = f32::NAN;
    let mut cam_nan = s.camera.clone();
    cam_nan.position[2] = f32::INFINITY;
    let mut cam_parallel = s.camera.clone();
    cam_parallel.up = [-40.0, -30.0, -150.0];
    let five: Vec<Light> = (0..5).map(|_| s.lights[0].clone()).collect();
    let negative = vec![Light::Point {
        position: [0.0, 0.0, 100.0],
        intensity: [1.0, -1.0, 1.0],
    }];
    let no_direction = vec![Light::Directional {
        direction: [0.0; 3],
        irradiance: [1.0; 3],
    }];
    let scalars = |rho_s, roughness| MaterialScalars {
        rho_s,
        roughness,
        mix: 0.5,
    };
    let p = &mesh_before.positions;
    let cases: Vec<(&str, Result<(), RenderError>, String)> = vec![
        (
            "one vertex short",
            r.update_vertices(&p[1..], &mesh_before.normals[1..]),
            format!(
                "{} positions and {} normals for a mesh of {n} vertices",
                n - 1,
                n - 1
            ),
        ),
        (
            "NaN normal",
            r.update_vertices(p, &nan_normals),
            "normals[3] = [".into(),
        ),
        (
            "five lights",
            r.set_lights(&five),
            "5 lights; at most 4".into(),
        ),
        (
            "negative intensity",
            r.set_lights(&negative),
            "lights[0]: intensity [1.0, -1.0, 1.0] is negative".into(),
        ),
        (
            "directional light without direction",
            r.set_lights(&no_direction),
            "lights[0]: direction is zero".into(),
        ),
        (
            "camera at infinity",
            r.set_camera(&cam_nan),
            "camera.position = [40.0, 30.0, inf] is not finite".into(),
        ),
        (
            "up along the view",
            r.set_camera(&cam_parallel),
            "parallel to the view direction".into(),
        ),
        (
            "rho_s 1.5",
            r.set_material_scalars(scalars(1.5, 0.3)),
            "rho_s = 1.5 is out of range 0..=1".into(),
        ),
        (
            "NaN roughness",
            r.set_material_scalars(scalars(0.2, f32::NAN)),
            "roughness = NaN is out of range 0.01..=1".into(),
        ),
        (
            "negative environment",
            r.set_environment_intensity(-1.0),
            "environment intensity = -1 is out of range >= 0".into(),
        ),
        (
            "infinite environment",
            r.set_environment_intensity(f32::INFINITY),
            "environment intensity = inf is not finite".into(),
        ),
        (
            "nine Gaussians",
            r.set_gaussian_count(&ctx, 9),
            "Gaussian count = 9 is out of range 2..=8".into(),
        ),
    ];
    for (what, result, needle) in cases {
        let e = result.expect_err(what).to_string();
        eprintln!("{what}: {e}");
        assert!(e.contains(&needle), "{what}: {e:?} lacks {needle:?}");
    }
    // A fixed table cannot be refitted.
    let mut deon = Renderer::new(&ctx, &{
        let mut d = s.clone();
        d.material.profile = skin_render::material::ProfileSource::DeonSkin;
        d
    })
    .expect("deon-skin renderer");
    let e = deon
        .set_gaussian_count(&ctx, 4)
        .expect_err("deon-skin is fixed");
    eprintln!("refit deon-skin: {e}");
    assert!(matches!(e, RenderError::FixedProfile("deon-skin")));
    deon.destroy(&ctx);

    assert_eq!(
        r.scene(),
        &scene_before,
        "a failed setter changed the scene"
    );
    assert_eq!(r.mesh(), &mesh_before, "a failed setter changed the mesh");
    let after = render(&ctx, &mut r);
    assert_eq!(max_abs_diff(&before, &after).0, 0.0);
    r.destroy(&ctx);
    ctx.finish().expect("validation messages or leaks");
}

#[test]
fn structural_changes_render_like_a_fresh_renderer_and_rebuild_only_what_changed() {
    let ctx = skin_vk::testing::test_context("render_updates_structure");
    let s = base_scene();
    let mut r = Renderer::new(&ctx, &s).expect("renderer");
    // One frame per slot, so both slots hold their transients.
    let first = render(&ctx, &mut r);
    let again = render(&ctx, &mut r);
    assert_eq!(max_abs_diff(&first, &again).0, 0.0);
    let objects = ctx.live_object_count();

    let mut expected = s.clone();
    let check = |r: &mut Renderer, expected: &Scene, what: &str| {
        let got = render(&ctx, r);
        let want = fresh(&ctx, expected);
        let (max, _) = max_abs_diff(&got, &want);
        let lit = got.chunks_exact(4).filter(|p| p[0] > 1e-4).count();
        eprintln!("{what}: max |diff| vs a fresh renderer {max:.3e} ({lit} lit pixels)");
        assert!(lit > 500, "{what}: the sphere is visible");
        assert_eq!(
            max, 0.0,
            "{what}: differs from a fresh renderer of the same scene"
        );
        got
    };

    r.set_lights(&s.lights[..1]).expect("one light");
    expected.lights.truncate(1);
    let one_light = check(&mut r, &expected, "one light");
    assert!(
        max_abs_diff(&one_light, &first).0 > 0.01,
        "dropping a light shows"
    );

    let off = RenderToggles {
        tsm: false,
        stretch: false,
        seams: false,
        specular: false,
    };
    r.set_toggles(off).expect("toggles");
    (expected.render.tsm, expected.render.stretch) = (false, false);
    (expected.render.seams, expected.render.specular) = (false, false);
    check(&mut r, &expected, "tsm, stretch, seams and specular off");

    r.set_gaussian_count(&ctx, 4)
        .expect("refit with 4 Gaussians");
    assert_eq!(r.material().gaussians.len(), 4);
    if let skin_render::material::ProfileSource::Preset { gaussian_count, .. } =
        &mut expected.material.profile
    {
        *gaussian_count = 4;
    }
    check(&mut r, &expected, "4 Gaussians");

    let mut green: MaterialDesc = expected.material.clone();
    green.albedo = AlbedoSource::Constant([0.3, 0.8, 0.4]);
    r.set_material(&ctx, &green).expect("new albedo");
    expected.material = green;
    check(&mut r, &expected, "a new albedo");

    // Back to the first state: the first image, and only the one-light, seams-off and TSM-off pipelines
    // are extra.
    r.set_lights(&s.lights).expect("lights");
    r.set_toggles(RenderToggles {
        tsm: true,
        stretch: true,
        seams: true,
        specular: true,
    })
    .expect("toggles");
    r.set_material(&ctx, &s.material).expect("material");
    let back = render(&ctx, &mut r);
    let (max, _) = max_abs_diff(&back, &first);
    eprintln!("back to the first state: max |diff| vs the first frame {max:.3e}");
    assert_eq!(max, 0.0);
    let extra = ctx.live_object_count() as i64 - objects as i64;
    eprintln!(
        "live objects: {objects} after the first frames, {} now",
        ctx.live_object_count()
    );
    // Each pipeline with its layout and set layout (3 objects): the one-light irradiance and
    // final pipelines (the light count is a specialization constant of both: skin-render
    // passes/irradiance.rs, FinalVariant::lights), the seams-off irradiance pipeline (which also
    // writes the stretch map; one light), the TSM-off accumulation's four (one per share variant:
    // passes/accumulate.rs, AccumulatePipelines); and in each of the 2 slots' transient pools the
    // seams-off frame's shadow visibility, image and view: without the dilation, which fills it
    // in place as a storage image, its usage differs from the seams-on frames' (passes/seams.rs),
    // so it is an image of its own until the pool evicts it.
    assert_eq!(
        extra,
        3 * 3 + 4 * 3 + 2 * 2,
        "objects beyond the one-light, seams-off and TSM-off pipeline variants"
    );
    r.destroy(&ctx);
    ctx.finish().expect("validation messages or leaks");
}
