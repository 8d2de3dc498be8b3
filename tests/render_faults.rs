//! Device faults through the renderer, injected with `skin_vk`'s fault plans (`Context::arm_faults`:
//! the Nth device memory allocation, object creation or queue submission fails as a driver out of
//! memory would), under validation + synchronization validation:
//!
//! - renderer creation: every one of its fault points in turn (each allocation, each
//!   `vkCreate*`, each upload's submission) fails creation with an error that names the object
//!   and the cause, and leaves the context exactly as before: the same live objects, no live
//!   allocation, no validation message;
//! - a steady-state frame whose new settings need new resources (another light, another Gaussian
//!   count, a new target format, a new image size): every fault point of that frame fails it with
//!   a clear error, and the renderer stays usable: the same frame, retried, renders exactly what a
//!   fresh renderer renders, and once its frame slots have settled on the new settings it holds
//!   exactly the objects and memory of a renderer that never failed.

use std::path::Path;

use skin_render::renderer::{FrameOptions, Renderer};
use skin_render::Scene;
use skin_tests::{max_abs_diff, scene, temp_dir, write_png};
use skin_vk::{Context, FaultKind, FaultPlan, FaultPoint};

/// A plane with its own small albedo, normal and specular maps (so that creation uploads each),
/// one point light (a shadow map), seams on.
fn mapped_plane(dir: &Path) -> Scene {
    write_png(&dir.join("albedo.png"), 16, 16, |x, y| {
        [120 + 8 * x as u8, 90 + 4 * y as u8, 80]
    });
    write_png(&dir.join("normal.png"), 16, 16, |x, _| {
        [128 + 2 * x as u8, 128, 255]
    });
    write_png(&dir.join("specular.png"), 16, 16, |_, y| {
        [100 + 8 * y as u8; 3]
    });
    let text = r#"
        [camera]
        position = [0.0, -40.0, 150.0]
        target = [0.0, 0.0, 0.0]
        width = 32
        height = 32
        [[light]]
        kind = "point"
        position = [60.0, 40.0, 300.0]
        intensity = [90000.0, 90000.0, 90000.0]
        [environment]
        constant = [0.05, 0.05, 0.05]
        [mesh]
        primitive = "plane"
        size = [80.0, 80.0]
        segments = 4
        [material]
        preset = "skin1"
        gaussian_count = 4
        albedo_map = "albedo.png"
        normal_map = "normal.png"
        specular_map = "specular.png"
        [render]
        irradiance_size = 64
        shadow_size = 64
    "#;
    scene(text, dir, "faults.toml")
}

const READBACK: FrameOptions = FrameOptions {
    readback: true,
    dump_passes: false,
};

/// What must hold after any failure: the objects and memory of `before`, no validation message.
fn assert_clean(ctx: &Context, before: (usize, u64, u64), what: &str) {
    let usage = ctx.memory_usage();
    assert_eq!(
        (
            ctx.live_object_count(),
            usage.allocations,
            usage.allocated_bytes
        ),
        before,
        "{what}: live objects, allocations and bytes differ from before"
    );
    let messages = ctx.validation_messages();
    assert!(messages.is_empty(), "{what}: {messages:#?}");
}

fn snapshot(ctx: &Context) -> (usize, u64, u64) {
    let usage = ctx.memory_usage();
    (
        ctx.live_object_count(),
        usage.allocations,
        usage.allocated_bytes,
    )
}

/// The error of a failed fault point names the object and says the device ran out of memory.
fn assert_clear(message: &str, point: &FaultPoint) {
    assert!(
        message.contains(&point.object),
        "{point}: the error does not name {:?}: {message}",
        point.object
    );
    let lower = message.to_lowercase();
    assert!(
        lower.contains("out of memory") || lower.contains("out_of_device_memory"),
        "{point}: the error does not say the device ran out of memory: {message}"
    );
}

fn count(points: &[FaultPoint], kind: FaultKind) -> usize {
    points.iter().filter(|p| p.kind == kind).count()
}

/// Which fault points to fail, by index. Each retried point costs a renderer (and, for frames, a
/// warm-up and a dozen frames): the suite fails the first point of every (kind, object) pair,
/// which covers every distinct allocation, object and submission; SKIN_FAULTS_ALL=1 fails every
/// point.
fn points_to_fail(points: &[FaultPoint]) -> Vec<usize> {
    let all = std::env::var_os("SKIN_FAULTS_ALL").is_some_and(|v| v == "1");
    let mut seen = std::collections::HashSet::new();
    let chosen: Vec<usize> = (0..points.len())
        .filter(|&i| all || seen.insert((points[i].kind, points[i].object.clone())))
        .collect();
    eprintln!(
        "failing {} of the {} fault points ({})",
        chosen.len(),
        points.len(),
        if all {
            "all: SKIN_FAULTS_ALL=1"
        } else {
            "the first of each kind and object; SKIN_FAULTS_ALL=1 fails every one"
        }
    );
    chosen
}

#[test]
fn every_failed_step_of_renderer_creation_is_a_clear_error_and_frees_what_it_made() {
    let dir = temp_dir("faults-creation");
    let s = mapped_plane(&dir);
    let ctx = skin_vk::testing::test_context("render_faults_creation");
    let before = snapshot(&ctx);

    ctx.arm_faults(FaultPlan::record());
    let started = std::time::Instant::now();
    let mut r = Renderer::new(&ctx, &s).expect("creation without faults");
    let creation_s = started.elapsed().as_secs_f64();
    let points = ctx.disarm_faults().points;
    let reference = r.render(&ctx, 0, READBACK).expect("frame").image;
    r.destroy(&ctx);
    assert_clean(&ctx, before, "a renderer made and destroyed");
    eprintln!(
        "creation passes {} fault points ({} allocations, {} object creations, {} submissions) \
         in {creation_s:.2} s",
        points.len(),
        count(&points, FaultKind::Allocation),
        count(&points, FaultKind::Object),
        count(&points, FaultKind::Submit)
    );
    // Pipelines, samplers, three maps, two tables, the index buffer, two frame slots and the
    // readback image: dozens of each kind.
    assert!(count(&points, FaultKind::Allocation) >= 20, "{points:#?}");
    assert!(count(&points, FaultKind::Object) >= 40, "{points:#?}");
    assert!(count(&points, FaultKind::Submit) >= 5, "{points:#?}");

    let chosen = points_to_fail(&points);
    let started = std::time::Instant::now();
    for &i in &chosen {
        let point = &points[i];
        let n = i + 1;
        ctx.arm_faults(FaultPlan::fail_nth(n));
        let result = Renderer::new(&ctx, &s);
        let log = ctx.disarm_faults();
        let message = match result {
            Ok(r) => {
                r.destroy(&ctx);
                panic!("fault point {n} ({point}) failed but creation succeeded");
            }
            Err(e) => e.to_string(),
        };
        assert_eq!(
            log.failed,
            Some((n, point.clone())),
            "fault point {n}: another call failed (creation is not deterministic?)"
        );
        if n == 1 || point.kind != points[i - 1].kind {
            eprintln!("fault point {n} ({point}): {message}");
        }
        assert_clear(&message, point);
        assert_clean(&ctx, before, &format!("fault point {n} ({point})"));
    }
    eprintln!(
        "{} failed creations in {:.1} s",
        points.len(),
        started.elapsed().as_secs_f64()
    );

    // The context is as good as new: a renderer renders the same frame.
    let mut r = Renderer::new(&ctx, &s).expect("creation after the faults");
    let again = r.render(&ctx, 0, READBACK).expect("frame").image;
    r.destroy(&ctx);
    assert_eq!(max_abs_diff(&reference, &again).0, 0.0);
    ctx.finish()
        .expect("failed creations leaked objects or raised validation messages");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The settings of the frame after the change, and the target it renders into.
struct Change {
    material: skin_render::material::MaterialDesc,
    lights: Vec<skin_render::scene::Light>,
    /// For `Renderer::render` (the readback image is remade at this size).
    camera: skin_render::scene::Camera,
}

fn change_of(s: &Scene, dir: &Path) -> Change {
    let mut material = s.material.clone();
    material.albedo = skin_render::material::AlbedoSource::Map(dir.join("albedo2.png"));
    if let skin_render::material::ProfileSource::Preset { gaussian_count, .. } =
        &mut material.profile
    {
        *gaussian_count = 6;
    }
    let mut second = s.lights[0].clone();
    if let skin_render::scene::Light::Point { position, .. } = &mut second {
        *position = [-80.0, -20.0, 250.0];
    }
    let mut camera = s.camera.clone();
    (camera.width, camera.height) = (40, 24);
    Change {
        material,
        lights: vec![s.lights[0].clone(), second],
        camera,
    }
}

/// A target of the engine's: another format and size than the renderer's own image.
fn engine_target(ctx: &Context) -> skin_vk::Image {
    let desc = skin_vk::ImageDesc::new(
        "engine target",
        48,
        40,
        skin_vk::vk::Format::R8G8B8A8_UNORM,
        skin_vk::vk::ImageUsageFlags::COLOR_ATTACHMENT | skin_vk::vk::ImageUsageFlags::TRANSFER_SRC,
    );
    ctx.create_image(&desc).expect("engine target")
}

/// The frame after the change: new material (a new albedo map to upload, 6 Gaussians instead of
/// 4: more blur transients), a second light (its shadow map), submitted into the engine's RGBA8
/// target (the final pass's pipeline for that format, transients at its size) and read back; then
/// a readback render at a new camera size (a new readback image).
fn changed_frame(
    ctx: &Context,
    r: &mut Renderer,
    change: &Change,
    target: &skin_vk::Image,
) -> Result<(Vec<f32>, Vec<f32>), String> {
    use skin_render::renderer::{FrameTarget, ImageState};
    let e = |e: skin_render::renderer::RenderError| e.to_string();
    r.set_material(ctx, &change.material).map_err(e)?;
    r.set_lights(&change.lights).map_err(e)?;
    let frame_target = FrameTarget::new(
        target.raw,
        target.view,
        target.desc.format,
        target.extent(),
        target.desc.usage,
        ImageState::UNDEFINED,
        ImageState::TRANSFER_SRC,
    );
    let frame = r.next_frame_index();
    let submitted = r.submit(ctx, &frame_target, frame, &[], &[]).map_err(e);
    // Whatever happened, the frames this renderer submitted finish before the target is read.
    r.wait_submitted(ctx).map_err(e)?;
    submitted?;
    let engine = ctx
        .read_image_rgba_f32(target, ImageState::TRANSFER_SRC)
        .map_err(|e| e.to_string())?;
    r.set_camera(&change.camera).map_err(e)?;
    let own = r.render(ctx, 0, READBACK).map_err(e)?.image;
    Ok((engine, own))
}

/// Readback frames of the changed settings until each slot's transient pool holds only what
/// they use: a pool destroys what went unused for 3 of its executions, and a failed submission
/// moves the later frames to the other slot (a frame index is never reused), so the pools of a
/// renderer that failed once hold other sizes until then.
fn settle(ctx: &Context, r: &mut Renderer) {
    let unused = skin_graph::TransientPool::DEFAULT_MAX_UNUSED_FRAMES as usize;
    let frames = r.frames_in_flight() * (unused + 1);
    for _ in 0..frames {
        r.render(ctx, 0, READBACK).expect("settling frame");
    }
}

#[test]
fn a_failed_frame_that_needed_new_resources_leaves_the_renderer_usable() {
    let dir = temp_dir("faults-frames");
    let s = mapped_plane(&dir);
    write_png(&dir.join("albedo2.png"), 8, 8, |x, y| {
        [200 - 10 * x as u8, 150, 100 + 10 * y as u8]
    });
    let change = change_of(&s, &dir);
    let ctx = skin_vk::testing::test_context("render_faults_frames");
    let target = engine_target(&ctx);
    let before = snapshot(&ctx);
    // Two frames (one per slot) in the first settings, as an engine's first frames.
    let warmed = |ctx: &Context| {
        let mut r = Renderer::new(ctx, &s).expect("renderer");
        for _ in 0..2 {
            r.render(ctx, 0, READBACK).expect("warm-up frame");
        }
        r
    };

    // The reference: a fresh renderer of the changed scene renders the same two images.
    let mut changed_scene = s.clone();
    changed_scene.material = change.material.clone();
    changed_scene.lights = change.lights.clone();
    let reference = {
        let mut r = Renderer::new(&ctx, &changed_scene).expect("renderer of the changed scene");
        let images = changed_frame(&ctx, &mut r, &change, &target).expect("changed frame");
        r.destroy(&ctx);
        images
    };

    // The fault points of the change, and what a renderer holds after it.
    let mut r = warmed(&ctx);
    ctx.arm_faults(FaultPlan::record());
    let images = changed_frame(&ctx, &mut r, &change, &target).expect("changed frame");
    let points = ctx.disarm_faults().points;
    settle(&ctx, &mut r);
    let after = snapshot(&ctx);
    r.destroy(&ctx);
    assert_eq!(max_abs_diff(&images.0, &reference.0).0, 0.0);
    assert_eq!(max_abs_diff(&images.1, &reference.1).0, 0.0);
    eprintln!(
        "the changed frame passes {} fault points ({} allocations, {} object creations, {} \
         submissions)",
        points.len(),
        count(&points, FaultKind::Allocation),
        count(&points, FaultKind::Object),
        count(&points, FaultKind::Submit)
    );
    // The second light needs one more RGBA16 UNORM image (the shadow maps and the TSM term share
    // that description): the pool hands out the ones it holds by description, so the new one is
    // created for the last transient to ask (tsm_term). Its depth image is not new (skin-graph
    // aliases it onto the first light's, whose last use is before). Nor are the longer chain's
    // textures: with the final sum accumulated during the chain (passes/accumulate.rs) each dies
    // one step after it is made, so six Gaussians need no more images than fewer did.
    for object in ["albedo", "tsm_term", "final_depth", "final", "final vs"] {
        assert!(
            points.iter().any(|p| p.object == object),
            "no fault point creates {object:?}: {points:#?}"
        );
    }

    let chosen = points_to_fail(&points);
    let started = std::time::Instant::now();
    for &i in &chosen {
        let point = &points[i];
        let n = i + 1;
        let mut r = warmed(&ctx);
        ctx.arm_faults(FaultPlan::fail_nth(n));
        let result = changed_frame(&ctx, &mut r, &change, &target);
        let log = ctx.disarm_faults();
        let what = format!("fault point {n} ({point})");
        let message = result
            .err()
            .unwrap_or_else(|| panic!("{what}: the frame succeeded"));
        assert_eq!(log.failed, Some((n, point.clone())), "{what}");
        if n == 1 || point.kind != points[i - 1].kind {
            eprintln!("{what}: {message}");
        }
        assert_clear(&message, point);
        // The same change again, without the fault: the same images, and the same objects and
        // memory as a renderer that never failed.
        let images = changed_frame(&ctx, &mut r, &change, &target)
            .unwrap_or_else(|e| panic!("{what}: retry: {e}"));
        assert_eq!(max_abs_diff(&images.0, &reference.0).0, 0.0, "{what}");
        assert_eq!(max_abs_diff(&images.1, &reference.1).0, 0.0, "{what}");
        settle(&ctx, &mut r);
        assert_clean(&ctx, after, &what);
        r.destroy(&ctx);
        assert_clean(&ctx, before, &what);
    }
    eprintln!(
        "{} failed frames retried in {:.1} s",
        chosen.len(),
        started.elapsed().as_secs_f64()
    );
    ctx.destroy_image(target);
    ctx.finish()
        .expect("failed frames leaked objects or raised validation messages");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The largest settings in range on a device too small for them: irradiance 8192² (each
/// texture-space image 512 MiB in RGBA16F, the TSM term 1 GiB in RGBA32F) with 8 Gaussians (8 blurred copies and their
/// temporaries) and 4 lights. The frame's texture-space images (irradiance, stretch, TSM term,
/// each Gaussian's blur and its temporary) need several times what lavapipe reports (one 2 GiB
/// heap); lavapipe would hand out host memory past it (it overcommits), skin-vk's heap guard
/// refuses the first allocation past the heap instead. The
/// frame fails with an error naming the image, the size asked and the device's memory; the
/// renderer keeps none of the frame's images (each later frame fails the same way, nothing
/// accumulates), and once it is destroyed no object, allocation or validation message remains.
#[test]
fn settings_too_large_for_the_device_memory_are_a_clear_error() {
    let dir = temp_dir("faults-exhaustion");
    let lights: String = (0..4)
        .map(|i| {
            format!(
                "[[light]]\nkind = \"point\"\nposition = [{}.0, 40.0, 300.0]\nintensity = [20000.0, 20000.0, 20000.0]\n",
                -90 + 60 * i
            )
        })
        .collect();
    let text = format!(
        "[camera]\nposition = [0.0, 0.0, 150.0]\ntarget = [0.0, 0.0, 0.0]\nwidth = 32\nheight = 32\n\
         {lights}[mesh]\nprimitive = \"plane\"\nsize = [80.0, 80.0]\nsegments = 2\n\
         [material]\npreset = \"skin1\"\ngaussian_count = 8\n\
         [render]\nirradiance_size = 8192\nshadow_size = 64\n"
    );
    let s = scene(&text, &dir, "exhaustion.toml");
    let ctx = skin_vk::testing::test_context("render_faults_exhaustion");
    let heap = ctx.memory_usage().heap_bytes;
    eprintln!(
        "device heaps: {:?} (sum {})",
        ctx.device_info().memory_heap_bytes,
        skin_vk::format_bytes(heap)
    );
    let texel_image = skin_vk::ImageDesc::new(
        "probe",
        8192,
        8192,
        skin_vk::vk::Format::R16G16B16A16_SFLOAT,
        skin_vk::vk::ImageUsageFlags::SAMPLED | skin_vk::vk::ImageUsageFlags::STORAGE,
    );
    let per_image = ctx.image_memory_bytes(&texel_image);
    assert_eq!(per_image, 8192 * 8192 * 8, "an RGBA16F 8192² image");
    let before = snapshot(&ctx);
    let mut r = Renderer::new(&ctx, &s).expect("creation (texture-space images are per frame)");
    let created = snapshot(&ctx);
    let message = match r.render(&ctx, 0, READBACK) {
        Ok(_) => panic!("a frame needing more than {heap} bytes succeeded"),
        Err(e) => e.to_string(),
    };
    eprintln!("8192² irradiance, 8 Gaussians, 4 lights: {message}");
    // The image that fails first is 512 MiB (RGBA16F) or 1 GiB (the TSM term, RGBA32F).
    assert!(
        ["512.0 MiB asked, ", "1.00 GiB asked, "]
            .iter()
            .any(|a| message.contains(a)),
        "{message:?} lacks the size asked"
    );
    for needle in ["out of device memory", "of the device's 2.00 GiB in use"] {
        assert!(message.contains(needle), "{message:?} lacks {needle:?}");
    }
    assert!(
        message.contains("creating transient `"),
        "the error names the image: {message}"
    );
    // The failed frame destroyed the transients it had made: the renderer holds what it held
    // after creation, and the next frame (the other slot) fails the same way, at the same image.
    assert_clean(&ctx, created, "after the failed frame");
    for frame in 1..3 {
        let again = match r.render(&ctx, frame, READBACK) {
            Ok(_) => panic!("frame {frame} succeeded"),
            Err(e) => e.to_string(),
        };
        assert_eq!(again, message, "frame {frame}");
        assert_clean(&ctx, created, &format!("after failed frame {frame}"));
    }
    r.destroy(&ctx);
    assert_clean(&ctx, before, "after destroying the renderer");
    ctx.finish()
        .expect("the exhausted frame leaked objects or raised validation messages");
    let _ = std::fs::remove_dir_all(&dir);
}
