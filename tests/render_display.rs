//! The display pass (`skin_render::display`, what `skin view` shows) against its CPU replica, under
//! validation + synchronization validation: frames recorded into an engine's RGBA32F target with
//! a display set hold, per pixel, the documented map of the image shown (the module docs' table)
//! through the exposure and the tone curve of `skin_io::Tonemap`, computed here on the CPU from
//! a headless render's radiance and `--dump-passes` intermediates of the same state:
//!
//! - `final` at +1 stop through Reinhard and at -0.5 stop through the ACES fit;
//! - `irradiance` clamped; `blur2` through Reinhard;
//! - `stretch` and `stretch2` (blurred along the chain): texels per mm over twice the mesh's
//!   mean density and the thickness / 10 mm, clamped;
//! - `tsm0`: the light-facing (u, v) and the distance from the light from the near to the far
//!   side of the mesh's bounding box onto [0, 1];
//! - `tsm_term`: thickness / 10 mm and (u, v);
//! - with a display set, `Renderer::render` still reads back the radiance (equal to the headless
//!   render's), and an unknown source is refused.
//!
//! The intermediates are as large as the target (96²), so the display samples each texel at its
//! centre and the replica needs no filtering. A float target holds the curve's output without
//! any encoding, so the only difference left is f32 arithmetic: measured 0 for the radiance
//! images, at most 1.8e-7 for the maps (a division on one side, a multiplication by the
//! reciprocal on the other); tolerance 5e-7.

use glam::Vec3;
use skin_io::Tonemap;
use skin_render::renderer::{Display, FrameOptions, Renderer, RendererOptions};
use skin_render::scene::Light;
use skin_render::Scene;
use skin_tests::{EngineFrames, TwoLightSphere};
use skin_vk::vk;

const SIZE: u32 = 96;
/// f32 arithmetic of the same formulas on the GPU and here (measured at most 1.8e-7).
const TOLERANCE: f32 = 5e-7;

/// The two-light sphere closer (110 mm) and brighter, with 4 Gaussians and maps as large as the
/// target.
fn sphere_scene() -> Scene {
    TwoLightSphere {
        size: SIZE,
        distance_mm: 110.0,
        key_intensity: [90000.0, 80000.0, 70000.0],
        map_size: SIZE,
        material: "gaussian_count = 4",
        render: "",
    }
    .scene("display.toml")
}

/// One case: what is shown, and the CPU replica of a pixel from the source's texel.
struct Case {
    display: Display,
    expected: Box<dyn Fn([f32; 4]) -> [f32; 3]>,
}

fn display(source: &str, exposure_stops: f32, tonemap: Tonemap) -> Display {
    Display {
        source: source.into(),
        exposure_stops,
        tonemap,
    }
}

#[test]
fn display_pass_matches_its_cpu_replica_for_every_kind_of_image() {
    let ctx = skin_vk::testing::test_context("render_display");
    let scene = sphere_scene();

    // The headless render of the same state: radiance and every intermediate.
    let mut headless = Renderer::new(&ctx, &scene).expect("renderer");
    let mean_density = headless.mean_texels_per_mm();
    let bounds = headless.mesh().bounds();
    let out = headless
        .render(
            &ctx,
            0,
            FrameOptions {
                readback: true,
                dump_passes: true,
            },
        )
        .expect("headless render");
    headless.destroy(&ctx);
    let image = |name: &str| -> Vec<f32> {
        if name == "final" {
            return out.image.clone();
        }
        let (_, w, h, data) = out
            .dumps
            .iter()
            .find(|(n, ..)| n == name)
            .unwrap_or_else(|| panic!("no dump {name}"));
        assert_eq!((*w, *h), (SIZE, SIZE), "{name} is not {SIZE}²");
        data.clone()
    };

    // The distance range of light 0 (a point light) over the mesh's bounding box: its nearest
    // point and its farthest corner.
    let Light::Point { position, .. } = scene.lights[0] else {
        panic!("light 0 is a point light");
    };
    let p = Vec3::from(position);
    let (lo, hi) = (Vec3::from(bounds.min), Vec3::from(bounds.max));
    let corners = (0..8).map(|i| {
        Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        )
    });
    let near = p.distance(p.clamp(lo, hi));
    let far = corners.map(|c| p.distance(c)).fold(0.0, f32::max);
    let stretch_scale = 0.5 / mean_density;
    let clamp01 = |x: f32| x.clamp(0.0, 1.0);
    let curve = |t: Tonemap, stops: f32| move |px: [f32; 4]| px.map(|c| t.apply(c * stops.exp2()));
    let rgb = |px: [f32; 4]| [px[0], px[1], px[2]];
    let stretch_map = move |px: [f32; 4]| {
        [
            clamp01(px[0] * stretch_scale),
            clamp01(px[1] * stretch_scale),
            clamp01(px[2] / skin_render::display::TSM_TERM_THICKNESS_MM),
        ]
    };

    let cases: Vec<Case> = vec![
        Case {
            display: display("final", 1.0, Tonemap::Reinhard),
            expected: Box::new(move |px| rgb(curve(Tonemap::Reinhard, 1.0)(px))),
        },
        Case {
            display: display("final", -0.5, Tonemap::AcesFitted),
            expected: Box::new(move |px| rgb(curve(Tonemap::AcesFitted, -0.5)(px))),
        },
        Case {
            display: display("irradiance", 0.0, Tonemap::Clamp),
            expected: Box::new(move |px| rgb(curve(Tonemap::Clamp, 0.0)(px))),
        },
        Case {
            display: display("blur2", 0.0, Tonemap::Reinhard),
            expected: Box::new(move |px| rgb(curve(Tonemap::Reinhard, 0.0)(px))),
        },
        Case {
            // Data images are clamped whatever the curve.
            display: display("stretch", 0.0, Tonemap::Reinhard),
            expected: Box::new(stretch_map),
        },
        Case {
            display: display("stretch2", 0.0, Tonemap::AcesFitted),
            expected: Box::new(stretch_map),
        },
        Case {
            display: display("tsm0", 0.0, Tonemap::Reinhard),
            expected: Box::new(move |px| {
                [
                    clamp01(px[0]),
                    clamp01(px[1]),
                    clamp01((px[2] - near) / (far - near)),
                ]
            }),
        },
        Case {
            display: display("tsm_term", 0.0, Tonemap::Reinhard),
            expected: Box::new(move |px| {
                [
                    clamp01(px[0] / skin_render::display::TSM_TERM_THICKNESS_MM),
                    clamp01(px[1]),
                    clamp01(px[2]),
                ]
            }),
        },
    ];

    // The display path: frames recorded into an engine's float target, one per case.
    let mut viewer = Renderer::with_options(
        &ctx,
        &scene,
        RendererOptions {
            frames_in_flight: 1,
        },
    )
    .expect("renderer");
    let mut engine = EngineFrames::new(&ctx, 1, SIZE, SIZE, vk::Format::R32G32B32A32_SFLOAT);
    for (frame, case) in cases.iter().enumerate() {
        let source = &case.display.source;
        viewer
            .set_display(Some(case.display.clone()))
            .unwrap_or_else(|e| panic!("{source}: {e}"));
        let cmd = engine.begin(&ctx, 0);
        viewer
            .record(&ctx, cmd, &engine.target(0), frame as u64)
            .unwrap_or_else(|e| panic!("{source}: {e}"));
        engine.submit(&ctx, 0);
        engine.wait_all(&ctx);
        let shown = engine.read(&ctx, 0);
        let texels = image(source);
        let (mut max_err, mut worst, mut lit) = (0.0f32, 0, 0usize);
        for (i, (s, t)) in shown
            .chunks_exact(4)
            .zip(texels.chunks_exact(4))
            .enumerate()
        {
            let want = (case.expected)([t[0], t[1], t[2], t[3]]);
            lit += usize::from(want.iter().any(|&v| v > 0.0));
            for c in 0..3 {
                let err = (s[c] - want[c]).abs();
                if err > max_err {
                    (max_err, worst) = (err, i);
                }
            }
            assert_eq!(s[3], 1.0, "{source}: alpha at pixel {i}");
        }
        let lit = lit as f64 / (SIZE * SIZE) as f64;
        println!(
            "{source} (exposure {:+}, {:?}): max |display - replica| {max_err:.2e} (pixel {worst}); \
             {:.1} % of pixels non-zero",
            case.display.exposure_stops,
            case.display.tonemap,
            100.0 * lit
        );
        assert!(lit > 0.05, "{source}: the image shown is (nearly) black");
        assert!(
            max_err <= TOLERANCE,
            "{source}: max error {max_err:e} at pixel {worst} (tolerance {TOLERANCE:e})"
        );
    }
    // With a display set, `render` still reads back radiance: the headless image, exactly
    // (same state, same commands).
    let radiance = viewer
        .render(
            &ctx,
            0,
            FrameOptions {
                readback: true,
                dump_passes: false,
            },
        )
        .expect("render with a display set");
    let (diff, at) = skin_tests::max_abs_diff(&radiance.image, &out.image);
    assert_eq!(diff, 0.0, "render() with a display set: pixel {at} differs");
    // An unknown source is refused and changes nothing.
    let before = viewer.display().cloned();
    let err = viewer
        .set_display(Some(display("blur9", 0.0, Tonemap::Clamp)))
        .unwrap_err()
        .to_string();
    assert!(err.contains("blur9") && err.contains("tsm_term"), "{err}");
    assert_eq!(viewer.display().cloned(), before);
    engine.destroy(&ctx);
    viewer.destroy(&ctx);
    ctx.finish().expect("no validation message, no leak");
}
