//! The C ABI on a device (lavapipe here), synchronization validation on: a plane's radiance against
//! the dipole's closed-form Rd, every argument error on a live context and renderer, the engine-handle
//! path, and teardown that reports leaks and validation messages as a status.

mod common;

use std::ffi::{c_char, CString};
use std::ptr;

use common::*;
use skin_capi::*;

#[test]
fn rd_closed_form_matches_the_published_skin1_values() {
    // Jensen et al. 2001 via REFERENCE.md s. 1: Skin1 Rd = 0.436, 0.227, 0.131 (3 digits).
    let rd = [0, 1, 2].map(|c| rd_closed_form(SKIN1_SIGMA_A[c], SKIN1_SIGMA_S_PRIME[c], SKIN1_ETA));
    for (got, want) in rd.iter().zip([0.436, 0.227, 0.131]) {
        assert!((got - want).abs() < 6e-4, "Rd {got} vs published {want}");
    }
}

#[test]
fn plane_under_a_directional_light_reflects_rd_e_over_pi() {
    let ctx = sync_context("capi plane");
    let mut name = [0 as c_char; 256];
    // SAFETY: ctx is live and name has 256 writable bytes.
    expect_ok(unsafe { skin_context_device_name(ctx, name.as_mut_ptr(), name.len()) });
    let r = renderer_from_toml(ctx, PLANE_SCENE);

    let (w, h, rgba, info) = render(r, 0);
    assert_eq!((w, h), (64, 64));
    assert_eq!((info.width, info.height), (64, 64));
    assert!(info.pass_count > 0 && info.gpu_ms > 0.0, "{info:?}");
    assert_eq!(
        info.graph_cache_hit, 0,
        "the first frame compiles its graph"
    );
    let (centre, worst) = check_plane(w, h, &rgba, PLANE_TOL);
    eprintln!(
        "plane centre {centre:?}, Rd E/pi {:?}, worst {:.3} %",
        plane_expected(),
        worst * 100.0
    );

    // Later frames give the same image; from the third on (the output's initial layout is known
    // by then) the compiled graph comes from the cache.
    let (_, _, second, _) = render(r, 1);
    let (_, _, third, info3) = render(r, 2);
    assert_eq!(
        info3.graph_cache_hit, 1,
        "steady-state frames reuse the compiled graph"
    );
    for other in [&second, &third] {
        let max_diff = rgba
            .iter()
            .zip(other)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max);
        assert!(max_diff < 1e-5, "frames differ by {max_diff}");
    }

    // The context refuses to go while its renderer lives, and stays usable.
    // SAFETY: ctx is live; the refusal leaves it so.
    let status = unsafe { skin_context_destroy(ctx) };
    expect_error(
        status,
        SKIN_ERROR_LIVE_RENDERERS,
        &["1 renderer(s)", "not destroyed"],
    );
    let _ = render(r, 3);

    // SAFETY: r and ctx are live and destroyed once, renderer first.
    unsafe {
        expect_ok(skin_renderer_destroy(r));
        // SKIN_OK here means no leaked object and no validation message over the whole run.
        expect_ok(skin_context_destroy(ctx));
    }
}

#[test]
fn argument_errors_on_a_live_context_name_the_argument() {
    let ctx = sync_context("capi errors");
    let toml = CString::new(PLANE_SCENE).unwrap();
    let stale = ptr::dangling_mut::<SkinRenderer>();
    let mut r: *mut SkinRenderer = stale;
    // SAFETY: every call passes valid pointers except where NULL or bad data is what is tested;
    // ctx stays live throughout.
    unsafe {
        // Null arguments, one at a time.
        expect_error(
            skin_renderer_create(ctx, ptr::null(), ptr::null_mut()),
            SKIN_ERROR_NULL_POINTER,
            &["skin_renderer_create", "`out`"],
        );
        expect_error(
            skin_renderer_create_from_toml(ctx, ptr::null(), ptr::null(), &mut r),
            SKIN_ERROR_NULL_POINTER,
            &["skin_renderer_create_from_toml", "`toml_text`"],
        );
        assert!(r.is_null(), "out is cleared on failure");
        expect_error(
            skin_renderer_create_from_toml(ctx, toml.as_ptr(), ptr::null(), ptr::null_mut()),
            SKIN_ERROR_NULL_POINTER,
            &["`out`"],
        );
        expect_error(
            skin_context_device_name(ctx, ptr::null_mut(), 16),
            SKIN_ERROR_NULL_POINTER,
            &["`buf`"],
        );
        // A short name buffer gets a truncated, NUL-terminated name and the needed size.
        let mut full = [0 as c_char; 256];
        expect_ok(skin_context_device_name(ctx, full.as_mut_ptr(), full.len()));
        let name = std::ffi::CStr::from_ptr(full.as_ptr())
            .to_str()
            .unwrap()
            .to_owned();
        let mut short = [0x7f as c_char; 4];
        let needed = format!("{} bytes are needed", name.len() + 1);
        expect_error(
            skin_context_device_name(ctx, short.as_mut_ptr(), 3),
            SKIN_ERROR_BUFFER_TOO_SMALL,
            &["`len` = 3", &needed],
        );
        assert_eq!(
            short.map(|c| c as u8)[..3],
            [name.as_bytes()[0], name.as_bytes()[1], 0]
        );

        // Strings that are not UTF-8, a scene file that does not exist, bad scene text.
        let not_utf8 = b"/tmp/\xff\xfe.toml\0";
        expect_error(
            skin_renderer_create(ctx, not_utf8.as_ptr().cast(), &mut r),
            SKIN_ERROR_INVALID_ARGUMENT,
            &["`scene_toml_path`", "UTF-8"],
        );
        expect_error(
            skin_renderer_create_from_toml(ctx, not_utf8.as_ptr().cast(), ptr::null(), &mut r),
            SKIN_ERROR_INVALID_ARGUMENT,
            &["`toml_text`", "UTF-8"],
        );
        expect_error(
            skin_renderer_create_from_toml(ctx, toml.as_ptr(), not_utf8.as_ptr().cast(), &mut r),
            SKIN_ERROR_INVALID_ARGUMENT,
            &["`base_dir`", "UTF-8"],
        );
        expect_error(
            skin_renderer_create(ctx, c"".as_ptr(), &mut r),
            SKIN_ERROR_INVALID_ARGUMENT,
            &["`scene_toml_path`", "empty"],
        );
        let missing = c"/nonexistent-skin-dir/missing-scene.toml";
        expect_error(
            skin_renderer_create(ctx, missing.as_ptr(), &mut r),
            SKIN_ERROR_SCENE,
            &["/nonexistent-skin-dir/missing-scene.toml", "cannot read"],
        );
        let bad_key =
            CString::new(PLANE_SCENE.replace("irradiance_size = 128", "irradiance_size = 100000"))
                .unwrap();
        expect_error(
            skin_renderer_create_from_toml(ctx, bad_key.as_ptr(), ptr::null(), &mut r),
            SKIN_ERROR_SCENE,
            &["toml_text", "[render] irradiance_size", "100000"],
        );
        let missing_map = CString::new(
            PLANE_SCENE.replace("albedo = [1.0, 1.0, 1.0]", "albedo_map = \"nope.png\""),
        )
        .unwrap();
        expect_error(
            skin_renderer_create_from_toml(ctx, missing_map.as_ptr(), c"/tmp".as_ptr(), &mut r),
            SKIN_ERROR_SCENE,
            &["albedo_map", "/tmp/nope.png"],
        );
        assert!(r.is_null());

        // A live renderer: its own argument errors.
        let r = renderer_from_toml(ctx, PLANE_SCENE);
        let (mut w, mut h) = (0u32, 0u32);
        expect_error(
            skin_renderer_size(r, ptr::null_mut(), &mut h),
            SKIN_ERROR_NULL_POINTER,
            &["`width`"],
        );
        expect_error(
            skin_renderer_size(r, &mut w, ptr::null_mut()),
            SKIN_ERROR_NULL_POINTER,
            &["`height`"],
        );
        expect_ok(skin_renderer_size(r, &mut w, &mut h));
        assert_eq!((w, h), (64, 64));
        let mut info = SkinFrameInfo::default();
        expect_error(
            skin_renderer_render(r, 0, ptr::null_mut(), 64 * 64 * 4, &mut info),
            SKIN_ERROR_NULL_POINTER,
            &["skin_renderer_render", "`out_rgba`"],
        );
        let mut short = vec![-1.0f32; 64 * 64 * 4 - 1];
        expect_error(
            skin_renderer_render(r, 0, short.as_mut_ptr(), short.len(), &mut info),
            SKIN_ERROR_BUFFER_TOO_SMALL,
            &[
                "`out_len_floats` = 16383",
                "16384 floats are needed",
                "64 x 64",
            ],
        );
        assert!(
            short.iter().all(|&v| v == -1.0),
            "nothing is written to a short buffer"
        );
        assert!(
            info.width == 0 && info.pass_count == 0 && info.gpu_ms == 0.0,
            "info is written only on success: {info:?}"
        );
        let mut rgba = vec![0.0f32; 64 * 64 * 4 + 3]; // a larger buffer is fine
        expect_ok(skin_renderer_render(
            r,
            0,
            rgba.as_mut_ptr(),
            rgba.len(),
            ptr::null_mut(),
        ));
        assert_eq!(
            rgba[64 * 64 * 4..],
            [0.0; 3],
            "nothing past the frame is written"
        );
        check_plane(64, 64, &rgba, PLANE_TOL);

        expect_ok(skin_renderer_destroy(r));
        expect_ok(skin_context_destroy(ctx));
    }
}

#[test]
fn a_device_name_no_device_has_is_a_vulkan_error_naming_it() {
    skin_vk::testing::ensure_xdg_runtime_dir();
    let name = c"no-such-gpu-xyz";
    let desc = SkinContextDesc {
        device_name: name.as_ptr(),
        device_index: -1,
        validation: SKIN_VALIDATION_SYNC,
        ..Default::default()
    };
    let mut ctx = ptr::null_mut();
    // SAFETY: desc and name live across the call; ctx is a valid out slot.
    let status = unsafe { skin_context_create(&desc, &mut ctx) };
    expect_error(status, SKIN_ERROR_VULKAN, &["no-such-gpu-xyz"]);
    assert!(ctx.is_null());
    let index = SkinContextDesc {
        device_name: ptr::null(),
        device_index: 999,
        ..desc
    };
    // SAFETY: as above.
    let status = unsafe { skin_context_create(&index, &mut ctx) };
    expect_error(status, SKIN_ERROR_VULKAN, &["999"]);
}

#[test]
fn an_engines_handles_render_the_same_and_are_left_alive() {
    // The "engine": a skin_vk context whose messenger (sync validation) sees everything done on
    // its device, including what the C ABI's renderer does.
    let owner = skin_vk::testing::test_context("capi engine");
    // What skin_vk enabled on the "engine's" device (skin_vk::Context::new).
    let features = ash::vk::PhysicalDeviceVulkan13Features::default()
        .synchronization2(true)
        .dynamic_rendering(true);
    let extensions = [ash::khr::push_descriptor::NAME.as_ptr()];
    let handles = SkinExternalHandles {
        get_instance_proc_addr: Some(owner.entry().static_fn().get_instance_proc_addr),
        instance: owner.instance().handle(),
        instance_api_version: ash::vk::API_VERSION_1_3,
        physical_device: owner.physical_device(),
        device: owner.device().handle(),
        queue: owner.queue(),
        queue_family: owner.queue_family(),
        enabled_device_extensions: extensions.as_ptr(),
        enabled_device_extension_count: 1,
        debug_utils_enabled: 1,
        enabled_features: (&features as *const ash::vk::PhysicalDeviceVulkan13Features).cast(),
        ..Default::default()
    };
    for gipa in [handles.get_instance_proc_addr, None] {
        let h = SkinExternalHandles {
            get_instance_proc_addr: gipa,
            ..handles
        };
        let mut ctx = ptr::null_mut();
        // SAFETY: the handles come from `owner`, which outlives this context.
        expect_ok(unsafe { skin_context_create_external(&h, &mut ctx) });
        let r = renderer_from_toml(ctx, PLANE_SCENE);
        let (w, h, rgba, _) = render(r, 0);
        check_plane(w, h, &rgba, PLANE_TOL);
        // SAFETY: live, destroyed once, renderer first.
        unsafe {
            expect_ok(skin_renderer_destroy(r));
            expect_ok(skin_context_destroy(ctx));
        }
    }
    // The engine's device still works and nothing the wrapper did left a validation message.
    let buf = owner
        .upload_buffer(
            "after-capi",
            ash::vk::BufferUsageFlags::TRANSFER_SRC,
            &[9, 8, 7, 6],
        )
        .unwrap();
    let back = owner
        .read_buffer(
            &buf,
            ash::vk::PipelineStageFlags2::COPY,
            ash::vk::AccessFlags2::TRANSFER_WRITE,
        )
        .unwrap();
    assert_eq!(back, vec![9, 8, 7, 6]);
    owner.destroy_buffer(buf);
    owner
        .finish()
        .expect("no leaks, no validation messages on the engine's device");
}

#[test]
fn a_null_scene_path_renders_the_default_scene() {
    let ctx = sync_context("capi default scene");
    let mut r = ptr::null_mut();
    // SAFETY: ctx is live; NULL selects the default scene; r is a valid out slot.
    expect_ok(unsafe { skin_renderer_create(ctx, ptr::null(), &mut r) });
    let started = std::time::Instant::now();
    let (w, h, rgba, info) = render(r, 0);
    eprintln!(
        "default scene {w} x {h}: {:.1} s",
        started.elapsed().as_secs_f64()
    );
    // assets/default-scene.toml: a 512 x 512 camera on the head scan.
    assert_eq!((w, h), (512, 512));
    assert_eq!((info.width, info.height), (512, 512));
    assert!(
        rgba.iter().all(|v| v.is_finite() && *v >= 0.0),
        "radiance is finite and >= 0"
    );
    // The head fills the middle of the frame: the centre pixel is lit skin, not background.
    let centre = &rgba[((256 * 512 + 256) * 4) as usize..][..3];
    assert!(centre.iter().all(|&v| v > 0.0), "centre {centre:?}");
    // SAFETY: live, destroyed once, renderer first.
    unsafe {
        expect_ok(skin_renderer_destroy(r));
        expect_ok(skin_context_destroy(ctx));
    }
}
