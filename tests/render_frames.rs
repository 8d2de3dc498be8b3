//! Frames recorded into an engine's command buffers and images, with frames in flight, under
//! validation + synchronization validation:
//!
//! - 8 frames with 2 in flight while the camera orbits, the mesh deforms, a light moves and the
//!   environment and material scalars change: after the 2 warm-up frames (one per slot, which
//!   create the slots' transients) the renderer allocates no device memory, makes no blocking
//!   call and creates no object; the last frame's image equals a fresh renderer's readback
//!   render of the same state (same commands on the same inputs: the tolerance is 0, measured 0);
//! - the same through `Renderer::submit` on the library's queue, where reusing a slot may wait
//!   for its previous frame (counted apart from blocking calls);
//! - the slot contract is checked: an unfinished frame in a slot, decreasing frame indices;
//! - the target formats an engine uses render the same radiance (8-bit targets within their
//!   quantisation of it), and unsupported targets are errors that name the problem.

use glam::Vec3;
use skin_render::renderer::{
    FrameOptions, FrameTarget, ImageState, MaterialScalars, RenderError, Renderer, RendererOptions,
};
use skin_render::scene::{Camera, Light};
use skin_render::{Mesh, Scene};
use skin_tests::{head_scan_back_camera, max_abs_diff, two_light_sphere, EngineFrames};
use skin_vk::{vk, BlockingWait, Context};

const SIZE: u32 = 96;
const FRAMES: u64 = 8;
const IN_FLIGHT: usize = 2;

fn sphere_scene() -> Scene {
    two_light_sphere(SIZE, "", "frames.toml")
}

/// The state of frame `f`: every per-frame setter gets a value that depends on `f`.
struct FrameInput {
    camera: Camera,
    lights: Vec<Light>,
    environment: f32,
    scalars: MaterialScalars,
    mesh: Mesh,
}

fn frame_input(base_scene: &Scene, base_mesh: &Mesh, f: u64) -> FrameInput {
    let a = f as f32 * 0.35;
    let mut camera = base_scene.camera.clone();
    camera.position = [160.0 * a.sin(), 20.0 + 5.0 * f as f32, 160.0 * a.cos()];
    let mut lights = base_scene.lights.clone();
    if let Light::Point { position, .. } = &mut lights[0] {
        position[1] = 100.0 - 10.0 * f as f32;
    }
    // A radial wobble along y, different every frame; normals recomputed from the triangles.
    let mut mesh = base_mesh.clone();
    for p in &mut mesh.positions {
        let k = 1.0 + 0.06 * (p[1] * 0.15 + f as f32).sin();
        *p = (Vec3::from(*p) * k).into();
    }
    mesh.compute_normals();
    FrameInput {
        camera,
        lights,
        environment: 1.0 + 0.25 * f as f32,
        scalars: MaterialScalars {
            rho_s: 0.18 + 0.02 * f as f32,
            roughness: 0.3 + 0.01 * f as f32,
            mix: 0.5,
        },
        mesh,
    }
}

fn apply(r: &mut Renderer, i: &FrameInput) {
    r.set_camera(&i.camera).expect("camera");
    r.set_lights(&i.lights).expect("lights");
    r.set_environment_intensity(i.environment)
        .expect("environment");
    r.set_material_scalars(i.scalars).expect("scalars");
    r.update_vertices(&i.mesh.positions, &i.mesh.normals)
        .expect("vertices");
}

/// A fresh renderer's readback render of `input` (or of the scene as it is) at the target's size.
fn fresh_render(ctx: &Context, scene: &Scene, input: Option<&FrameInput>) -> Vec<f32> {
    let mut r = Renderer::with_options(
        ctx,
        scene,
        RendererOptions {
            frames_in_flight: 1,
        },
    )
    .expect("fresh renderer");
    if let Some(input) = input {
        apply(&mut r, input);
    }
    let out = r
        .render(
            ctx,
            0,
            FrameOptions {
                readback: true,
                dump_passes: false,
            },
        )
        .expect("fresh render");
    r.destroy(ctx);
    out.image
}

fn lit_fraction(img: &[f32]) -> f64 {
    let lit = img.chunks_exact(4).filter(|p| p[0] > 1e-4).count();
    lit as f64 / (img.len() / 4) as f64
}

#[test]
fn engine_records_frames_in_flight_without_allocating_or_waiting() {
    let ctx = skin_vk::testing::test_context("render_frames_record");
    let scene = sphere_scene();
    let options = RendererOptions {
        frames_in_flight: IN_FLIGHT,
    };
    let mut renderer = Renderer::with_options(&ctx, &scene, options).expect("renderer");
    let base_mesh = renderer.mesh().clone();
    let mut engine =
        EngineFrames::new(&ctx, IN_FLIGHT, SIZE, SIZE, vk::Format::R16G16B16A16_SFLOAT);

    let mut warm = None;
    let mut cpu_ms = Vec::new();
    let mut last_input = None;
    for f in 0..FRAMES {
        let slot = f as usize % IN_FLIGHT;
        if f == IN_FLIGHT as u64 {
            warm = Some((ctx.counters(), ctx.live_object_count()));
        }
        let cmd = engine.begin(&ctx, slot);
        let input = frame_input(&scene, &base_mesh, f);
        apply(&mut renderer, &input);
        let rec = renderer
            .record(&ctx, cmd, &engine.target(slot), f)
            .unwrap_or_else(|e| panic!("frame {f}: {e}"));
        assert_eq!(rec.slot, slot);
        cpu_ms.push(rec.cpu_record_ms);
        engine.submit(&ctx, slot);
        last_input = Some(input);
    }
    let (before, objects_before) = warm.expect("warm-up counters");
    let steady = ctx.counters().since(&before);
    let objects_after = ctx.live_object_count();
    eprintln!(
        "frames {IN_FLIGHT}..{FRAMES} ({} steady-state frames): {steady}; live objects {objects_before} -> {objects_after}; record CPU ms {cpu_ms:.2?}",
        FRAMES - IN_FLIGHT as u64
    );
    assert_eq!(
        steady.allocations, 0,
        "steady-state frames allocated device memory"
    );
    assert_eq!(
        steady.blocking_calls(),
        0,
        "steady-state frames made blocking calls: {steady}"
    );
    assert_eq!(
        steady.waits(BlockingWait::SlotReuseFence),
        0,
        "record() never waits: the engine owns the fences"
    );
    assert_eq!(
        objects_after, objects_before,
        "steady-state frames created objects"
    );

    // The GPU times of the last completed frame, read without waiting.
    engine.wait_all(&ctx);
    assert_eq!(renderer.poll(&ctx).expect("poll"), Some(FRAMES - 1));
    let t = renderer.last_completed_timings().expect("timings").clone();
    assert_eq!(t.frame, FRAMES - 1);
    let sum: f64 = t.passes.iter().map(|(_, ms)| ms).sum();
    eprintln!(
        "frame {}: GPU {:.3} ms over {} passes (sum {sum:.3} ms)",
        t.frame,
        t.gpu_ms,
        t.passes.len()
    );
    assert!(
        t.passes.iter().any(|(n, _)| n == "final") && t.passes.iter().any(|(n, _)| n == "blur5_v")
    );
    assert!(t.gpu_ms >= sum * 0.999, "the frame scope spans its passes");

    let last = engine.read(&ctx, (FRAMES - 1) as usize % IN_FLIGHT);
    let fresh = fresh_render(&ctx, &scene, Some(last_input.as_ref().expect("frames ran")));
    let (max, at) = max_abs_diff(&last, &fresh);
    let lit = lit_fraction(&last);
    eprintln!(
        "last recorded frame vs fresh readback render of the same state: max |diff| {max:.3e} (pixel {at}); lit fraction {lit:.3}"
    );
    assert!(lit > 0.2, "the sphere covers the frame ({lit:.3} lit)");
    assert_eq!(
        max, 0.0,
        "the recorded frame differs from a fresh render of its state"
    );

    engine.destroy(&ctx);
    renderer.destroy(&ctx);
    ctx.finish().expect("validation messages or leaks");
}

#[test]
fn library_queue_submission_waits_only_to_reuse_a_slot() {
    let ctx = skin_vk::testing::test_context("render_frames_submit");
    let scene = sphere_scene();
    let mut renderer = Renderer::new(&ctx, &scene).expect("renderer");
    assert_eq!(renderer.frames_in_flight(), IN_FLIGHT);
    let base_mesh = renderer.mesh().clone();
    let engine = EngineFrames::new(&ctx, IN_FLIGHT, SIZE, SIZE, vk::Format::R16G16B16A16_SFLOAT);
    let mut targets: Vec<FrameTarget> = (0..IN_FLIGHT).map(|s| engine.target(s)).collect();
    let mut warm = None;
    let mut last_input = None;
    for f in 0..FRAMES {
        let slot = f as usize % IN_FLIGHT;
        if f == IN_FLIGHT as u64 {
            warm = Some(ctx.counters());
        }
        let input = frame_input(&scene, &base_mesh, f);
        apply(&mut renderer, &input);
        renderer
            .submit(&ctx, &targets[slot], f, &[], &[])
            .unwrap_or_else(|e| panic!("frame {f}: {e}"));
        targets[slot].initial = ImageState::TRANSFER_SRC;
        last_input = Some(input);
    }
    let steady = ctx.counters().since(&warm.expect("warm-up"));
    eprintln!("submit, steady state: {steady}");
    assert_eq!(steady.allocations, 0);
    assert_eq!(steady.blocking_calls(), 0, "{steady}");
    assert!(steady.waits(BlockingWait::SlotReuseFence) <= FRAMES - IN_FLIGHT as u64);
    renderer.wait_submitted(&ctx).expect("wait");
    assert_eq!(
        renderer.last_completed_timings().map(|t| t.frame),
        Some(FRAMES - 1)
    );
    // `engine`'s states were not updated by `submit`; read in the state the frames left.
    let last_slot = (FRAMES - 1) as usize % IN_FLIGHT;
    let last = ctx
        .read_image_rgba_f32(&engine.targets[last_slot], ImageState::TRANSFER_SRC)
        .expect("read");
    let fresh = fresh_render(&ctx, &scene, Some(last_input.as_ref().expect("frames ran")));
    let (max, _) = max_abs_diff(&last, &fresh);
    eprintln!("submit: last frame vs fresh render: max |diff| {max:.3e}");
    assert_eq!(max, 0.0);
    engine.destroy(&ctx);
    renderer.destroy(&ctx);
    ctx.finish().expect("validation messages or leaks");
}

#[test]
fn the_slot_contract_is_checked() {
    let ctx = skin_vk::testing::test_context("render_frames_contract");
    let scene = sphere_scene();
    let mut renderer = Renderer::new(&ctx, &scene).expect("renderer");
    let mut engine = EngineFrames::new(&ctx, 2, SIZE, SIZE, vk::Format::R16G16B16A16_SFLOAT);

    // Frame 0 recorded but never submitted: frame 2 (slot 0 again) must be refused.
    let cmd = engine.begin(&ctx, 0);
    renderer
        .record(&ctx, cmd, &engine.target(0), 0)
        .expect("frame 0");
    engine.end_unsubmitted(&ctx, 0);
    let cmd = engine.begin(&ctx, 0);
    let e = renderer
        .record(&ctx, cmd, &engine.target(0), 2)
        .expect_err("slot 0 still holds frame 0");
    eprintln!("reusing a busy slot: {e}");
    assert!(matches!(
        e,
        RenderError::FrameInFlight {
            frame: 2,
            slot: 0,
            pending: 0,
            frames_in_flight: 2
        }
    ));
    assert!(e.to_string().contains("discard_frame(0)"));
    assert!(renderer.discard_frame(0));
    renderer
        .record(&ctx, cmd, &engine.target(0), 2)
        .expect("frame 2 after discarding frame 0");
    engine.submit(&ctx, 0);

    // Frame indices must increase.
    let cmd = engine.begin(&ctx, 1);
    let e = renderer
        .record(&ctx, cmd, &engine.target(1), 1)
        .expect_err("frame 1 after frame 2");
    eprintln!("decreasing index: {e}");
    assert!(matches!(e, RenderError::FrameOrder { frame: 1, last: 2 }));
    renderer
        .record(&ctx, cmd, &engine.target(1), 3)
        .expect("frame 3");
    engine.submit(&ctx, 1);
    engine.wait_all(&ctx);
    assert_eq!(renderer.poll(&ctx).expect("poll"), Some(3));

    // Frame 0, the first, was to list the seams' gutter tiles (passes/seams.rs) and never ran:
    // frame 2 must have listed them instead, so its image is a fresh renderer's first frame.
    let (max, at) = max_abs_diff(&engine.read(&ctx, 0), &fresh_render(&ctx, &scene, None));
    eprintln!(
        "frame 2 after discarding frame 0 vs a fresh render: max |diff| {max:.3e} (pixel {at})"
    );
    assert_eq!(
        max, 0.0,
        "frame 2 differs from a fresh render of the same state"
    );

    engine.destroy(&ctx);
    renderer.destroy(&ctx);
    ctx.finish().expect("validation messages or leaks");
}

/// The seams' gutter tiles are listed by the first frame at an irradiance size (passes/seams.rs)
/// and by every frame recorded before one that listed them is known to have finished: frame 1,
/// recorded while frame 0 is pending, lists them too, so discarding frame 0 afterwards and
/// submitting frame 1 alone still gives a fresh renderer's image. The head scan from behind at
/// irradiance 256, whose back-midline UV seam shows the dilation (`render_head_scan.rs`).
#[test]
fn a_frame_recorded_before_the_first_finished_does_not_rely_on_it() {
    let ctx = skin_vk::testing::test_context("render_frames_discard_first");
    let mut scene = Scene::default_scene().expect("the default scene (the head scan)");
    scene.camera = head_scan_back_camera(SIZE, SIZE);
    (scene.render.irradiance_size, scene.render.shadow_size) = (256, 256);
    let mut renderer = Renderer::new(&ctx, &scene).expect("renderer");
    let mut engine = EngineFrames::new(&ctx, 2, SIZE, SIZE, vk::Format::R16G16B16A16_SFLOAT);
    for f in 0..2 {
        let cmd = engine.begin(&ctx, f);
        renderer
            .record(&ctx, cmd, &engine.target(f), f as u64)
            .unwrap_or_else(|e| panic!("frame {f}: {e}"));
        if f == 0 {
            engine.end_unsubmitted(&ctx, 0);
        }
    }
    assert!(renderer.discard_frame(0));
    engine.submit(&ctx, 1);
    engine.wait_all(&ctx);
    assert_eq!(renderer.poll(&ctx).expect("poll"), Some(1));
    let (max, at) = max_abs_diff(&engine.read(&ctx, 1), &fresh_render(&ctx, &scene, None));
    eprintln!(
        "frame 1 with frame 0 discarded vs a fresh render: max |diff| {max:.3e} (pixel {at})"
    );
    assert_eq!(
        max, 0.0,
        "frame 1 differs from a fresh render of the same state"
    );
    engine.destroy(&ctx);
    renderer.destroy(&ctx);
    ctx.finish().expect("validation messages or leaks");
}

/// sRGB encoding of linear `x` in [0, 1] (IEC 61966-2-1).
fn srgb_encode(x: f64) -> f64 {
    if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

#[test]
fn engine_target_formats_render_the_same_radiance() {
    let ctx = skin_vk::testing::test_context("render_frames_formats");
    let mut s = sphere_scene();
    // Dim enough that most radiance is inside [0, 1], where UNORM does not clamp.
    s.lights.truncate(1);
    let mut renderer = Renderer::new(&ctx, &s).expect("renderer");
    let reference = {
        let mut e = EngineFrames::new(&ctx, 1, SIZE, SIZE, vk::Format::R16G16B16A16_SFLOAT);
        let cmd = e.begin(&ctx, 0);
        let f = renderer.next_frame_index();
        renderer
            .record(&ctx, cmd, &e.target(0), f)
            .expect("rgba16f");
        e.submit(&ctx, 0);
        e.wait_all(&ctx);
        let img = e.read(&ctx, 0);
        e.destroy(&ctx);
        img
    };
    let formats = [
        (vk::Format::R32G32B32A32_SFLOAT, false, false),
        (vk::Format::R8G8B8A8_UNORM, true, false),
        (vk::Format::R8G8B8A8_SRGB, true, true),
        (vk::Format::B8G8R8A8_UNORM, true, false),
        (vk::Format::B8G8R8A8_SRGB, true, true),
    ];
    for (format, eight_bit, srgb) in formats {
        let mut e = EngineFrames::new(&ctx, 1, SIZE, SIZE, format);
        let cmd = e.begin(&ctx, 0);
        let f = renderer.next_frame_index();
        renderer
            .record(&ctx, cmd, &e.target(0), f)
            .unwrap_or_else(|err| panic!("{format:?}: {err}"));
        e.submit(&ctx, 0);
        e.wait_all(&ctx);
        let img = e.read(&ctx, 0);
        e.destroy(&ctx);
        // Compare in the target's encoding: 8-bit codes of clamp(linear), sRGB-encoded for SRGB.
        let mut worst = 0.0f64;
        for (got, want) in img.iter().zip(&reference) {
            let want = *want as f64;
            let err = if eight_bit {
                let enc = |v: f64| {
                    let v = v.clamp(0.0, 1.0);
                    if srgb {
                        srgb_encode(v)
                    } else {
                        v
                    }
                };
                (enc(*got as f64) - enc(want)).abs() * 255.0
            } else {
                (*got as f64 - want).abs() / want.abs().max(1e-3)
            };
            worst = worst.max(err);
        }
        eprintln!(
            "{format:?}: worst difference from RGBA16F {worst:.3e} {}",
            if eight_bit { "codes" } else { "(relative)" }
        );
        if eight_bit {
            // One code of rounding plus the f16 reference's own rounding.
            assert!(worst <= 1.0, "{format:?}: {worst} codes");
        } else {
            // RGBA32F keeps what RGBA16F rounds away: within one f16 ulp (2^-10 relative), as
            // Vulkan lets attachment writes to f16 round toward zero (lavapipe does).
            assert!(worst <= 9.8e-4, "{format:?}: relative {worst}");
        }
    }

    // Unsupported targets: errors that name the problem; nothing is recorded.
    let e = EngineFrames::new(&ctx, 1, SIZE, SIZE, vk::Format::R16G16B16A16_SFLOAT);
    let good = e.target(0);
    let cases: Vec<(&str, FrameTarget, &str)> = vec![
        (
            "R8_UNORM",
            FrameTarget {
                format: vk::Format::R8_UNORM,
                ..good
            },
            "not one of the supported target formats",
        ),
        (
            "no colour attachment usage",
            FrameTarget {
                usage: vk::ImageUsageFlags::TRANSFER_SRC,
                ..good
            },
            "lacks COLOR_ATTACHMENT",
        ),
        (
            "zero extent",
            FrameTarget {
                extent: vk::Extent2D {
                    width: 0,
                    height: SIZE,
                },
                ..good
            },
            "extent 0x96",
        ),
        (
            "left undefined",
            FrameTarget {
                final_state: ImageState::UNDEFINED,
                ..good
            },
            "cannot be left in it",
        ),
        (
            "load from undefined",
            FrameTarget {
                clear: None,
                ..good
            },
            "initial layout is UNDEFINED",
        ),
        (
            "null view",
            FrameTarget {
                view: vk::ImageView::null(),
                ..good
            },
            "VK_NULL_HANDLE",
        ),
    ];
    let next = renderer.next_frame_index();
    let mut e = e;
    let cmd = e.begin(&ctx, 0);
    for (what, target, needle) in cases {
        let err = renderer
            .record(&ctx, cmd, &target, next)
            .expect_err(what)
            .to_string();
        eprintln!("{what}: {err}");
        assert!(err.contains(needle), "{what}: {err:?} lacks {needle:?}");
    }
    assert_eq!(
        renderer.next_frame_index(),
        next,
        "a refused frame is not recorded"
    );
    e.end_unsubmitted(&ctx, 0);
    e.destroy(&ctx);
    renderer.destroy(&ctx);
    ctx.finish().expect("validation messages or leaks");
}
