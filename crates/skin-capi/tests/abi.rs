//! The C ABI without a device: header vs library, status strings, the last-error protocol, NULL
//! arguments that are caught before any Vulkan call, NULL destroys.

mod common;

use std::ffi::{c_char, CStr, CString};
use std::ptr;

use common::*;
use skin_capi::*;

/// Every source file of the crate that can hold an entry point (a new module must be added here:
/// the test below fails if an exported function's module is missing).
const SOURCES: &[(&str, &str)] = &[
    ("lib.rs", include_str!("../src/lib.rs")),
    ("context_api.rs", include_str!("../src/context_api.rs")),
    ("renderer_api.rs", include_str!("../src/renderer_api.rs")),
    ("frame_api.rs", include_str!("../src/frame_api.rs")),
];
const HEADER: &str = include_str!("../include/skin.h");

/// Names of the `extern "C"` functions exported by the crate's sources.
fn exported_fns() -> Vec<String> {
    SOURCES
        .iter()
        .flat_map(|(_, src)| src.lines())
        .filter_map(|l| {
            let rest = l.trim().split_once("extern \"C\" fn ")?.1;
            Some(rest.split('(').next()?.trim().to_string())
        })
        .collect()
}

fn all_sources() -> String {
    SOURCES
        .iter()
        .map(|(_, s)| *s)
        .collect::<Vec<_>>()
        .join("\n")
}

/// `#define NAME VALUE` lines of the header.
fn header_define(name: &str) -> Option<String> {
    HEADER.lines().find_map(|l| {
        let mut it = l.split_whitespace();
        (it.next() == Some("#define") && it.next() == Some(name))
            .then(|| it.next().map(str::to_string))
            .flatten()
    })
}

#[test]
fn header_declares_every_exported_function_and_constant() {
    let fns = exported_fns();
    // The API the brief and the README name; a missing one here means lib.rs lost it.
    for must in [
        "skin_abi_version",
        "skin_context_create",
        "skin_context_create_external",
        "skin_context_device_name",
        "skin_context_destroy",
        "skin_renderer_create",
        "skin_renderer_create_from_toml",
        "skin_renderer_size",
        "skin_renderer_render",
        "skin_renderer_destroy",
        "skin_renderer_create_with",
        "skin_renderer_set_camera",
        "skin_renderer_set_lights",
        "skin_renderer_set_environment",
        "skin_renderer_set_material",
        "skin_renderer_set_material_scalars",
        "skin_renderer_set_gaussian_count",
        "skin_renderer_set_settings",
        "skin_renderer_update_vertices",
        "skin_renderer_record",
        "skin_renderer_submit",
        "skin_renderer_discard_frame",
        "skin_renderer_wait_submitted",
        "skin_renderer_frame_timings",
        "skin_context_get_counters",
        "skin_last_error",
        "skin_status_string",
    ] {
        assert!(
            fns.iter().any(|f| f == must),
            "lib.rs does not export {must}"
        );
    }
    let sources = all_sources();
    // Every `extern "C"` item of src/ is in a listed source (a module not listed would hide one).
    let everywhere: usize = [
        include_str!("../src/args.rs"),
        include_str!("../src/error.rs"),
        include_str!("../src/external.rs"),
        include_str!("../src/handles.rs"),
        include_str!("../src/scene_desc.rs"),
        include_str!("../src/types.rs"),
    ]
    .iter()
    .map(|s| s.matches("extern \"C\" fn skin_").count())
    .sum();
    assert_eq!(everywhere, 0, "an entry point outside the listed sources");
    for f in &fns {
        // `<type> name(` or `<type> *name(`: the name must not be the tail of a longer one.
        let declared = [" ", "*"]
            .iter()
            .any(|before| HEADER.contains(&format!("{before}{f}(")));
        assert!(declared, "skin.h does not declare {f}");
        assert!(
            sources.contains(&format!("#[no_mangle]\npub unsafe extern \"C\" fn {f}("))
                || sources.contains(&format!("#[no_mangle]\npub extern \"C\" fn {f}(")),
            "{f} is not #[no_mangle]"
        );
    }
    // Every status code has the same value on both sides, and the header has no extra one.
    for (code, name) in STATUS_NAMES {
        assert_eq!(header_define(name), Some(code.to_string()), "{name}");
    }
    let header_codes = HEADER
        .lines()
        .filter(|l| l.starts_with("#define SKIN_OK") || l.starts_with("#define SKIN_ERROR_"))
        .count();
    assert_eq!(header_codes, STATUS_NAMES.len());
    for (v, name) in [
        (SKIN_VALIDATION_OFF, "SKIN_VALIDATION_OFF"),
        (SKIN_VALIDATION_ON, "SKIN_VALIDATION_ON"),
        (SKIN_VALIDATION_SYNC, "SKIN_VALIDATION_SYNC"),
        (SKIN_ABI_VERSION, "SKIN_ABI_VERSION"),
        (SKIN_PROFILE_DEON_SKIN, "SKIN_PROFILE_DEON_SKIN"),
        (SKIN_PROFILE_PRESET, "SKIN_PROFILE_PRESET"),
        (SKIN_PROFILE_PHYSICAL, "SKIN_PROFILE_PHYSICAL"),
        (SKIN_PROFILE_GAUSSIANS, "SKIN_PROFILE_GAUSSIANS"),
        (SKIN_TEXELS_RGBA8_SRGB, "SKIN_TEXELS_RGBA8_SRGB"),
        (SKIN_TEXELS_RGBA8_UNORM, "SKIN_TEXELS_RGBA8_UNORM"),
        (SKIN_TEXELS_RGBA16F, "SKIN_TEXELS_RGBA16F"),
        (SKIN_TEXELS_RGBA32F, "SKIN_TEXELS_RGBA32F"),
        (SKIN_LIGHT_POINT, "SKIN_LIGHT_POINT"),
        (SKIN_LIGHT_DIRECTIONAL, "SKIN_LIGHT_DIRECTIONAL"),
    ] {
        assert_eq!(header_define(name), Some(format!("{v}u")), "{name}");
    }
    for (v, name) in [
        (SKIN_STRUCT_CONTEXT_DESC, "SKIN_STRUCT_CONTEXT_DESC"),
        (SKIN_STRUCT_EXTERNAL_HANDLES, "SKIN_STRUCT_EXTERNAL_HANDLES"),
        (
            SKIN_STRUCT_RENDERER_CREATE_INFO,
            "SKIN_STRUCT_RENDERER_CREATE_INFO",
        ),
        (SKIN_STRUCT_MESH_DESC, "SKIN_STRUCT_MESH_DESC"),
        (SKIN_STRUCT_MATERIAL_DESC, "SKIN_STRUCT_MATERIAL_DESC"),
        (SKIN_STRUCT_TEXTURE_DESC, "SKIN_STRUCT_TEXTURE_DESC"),
        (SKIN_STRUCT_CAMERA, "SKIN_STRUCT_CAMERA"),
        (SKIN_STRUCT_LIGHT, "SKIN_STRUCT_LIGHT"),
        (SKIN_STRUCT_ENVIRONMENT_DESC, "SKIN_STRUCT_ENVIRONMENT_DESC"),
        (SKIN_STRUCT_RENDER_SETTINGS, "SKIN_STRUCT_RENDER_SETTINGS"),
        (SKIN_STRUCT_FRAME_TARGET, "SKIN_STRUCT_FRAME_TARGET"),
        (SKIN_STRUCT_SUBMIT_INFO, "SKIN_STRUCT_SUBMIT_INFO"),
        (SKIN_STRUCT_FRAME_INFO, "SKIN_STRUCT_FRAME_INFO"),
        (SKIN_STRUCT_RECORDED_FRAME, "SKIN_STRUCT_RECORDED_FRAME"),
        (SKIN_STRUCT_FRAME_TIMINGS, "SKIN_STRUCT_FRAME_TIMINGS"),
        (SKIN_STRUCT_CONTEXT_COUNTERS, "SKIN_STRUCT_CONTEXT_COUNTERS"),
    ] {
        assert_eq!(
            header_define(name),
            Some(format!("{v:#010X}u").replace("0X", "0x")),
            "{name}"
        );
    }
    assert_eq!(
        header_define("SKIN_PASS_NAME_BYTES"),
        Some(SKIN_PASS_NAME_BYTES.to_string())
    );
    assert_eq!(skin_abi_version(), SKIN_ABI_VERSION);
}

#[test]
fn the_struct_layouts_are_the_c_ones() {
    // Every struct of the header is in LAYOUTS (c_example.rs compares them with the C compiler's
    // sizeof / offsetof); a struct added to skin.h but not to types.rs fails here.
    let in_header: Vec<&str> = HEADER
        .lines()
        .filter_map(|l| l.strip_prefix("typedef struct ")?.split_whitespace().next())
        .filter(|n| !n.ends_with(';') && *n != "skin_context" && *n != "skin_renderer")
        .collect();
    let in_rust: Vec<&str> = LAYOUTS.iter().map(|l| l.name).collect();
    for n in &in_header {
        assert!(in_rust.contains(n), "{n} is in skin.h but not in LAYOUTS");
    }
    assert_eq!(
        in_header.len(),
        in_rust.len(),
        "{in_header:?} vs {in_rust:?}"
    );
    // x86-64 / aarch64 System V spot checks.
    assert_eq!(std::mem::size_of::<SkinContextDesc>(), 32);
    assert_eq!(std::mem::offset_of!(SkinFrameInfo, gpu_ms), 16);
}

#[test]
fn every_status_has_its_own_string_and_unknown_ones_say_so() {
    let mut seen = Vec::new();
    for (code, name) in STATUS_NAMES {
        // SAFETY: skin_status_string returns a static NUL-terminated string.
        let s = unsafe { CStr::from_ptr(skin_status_string(code)) }
            .to_str()
            .unwrap();
        assert!(s.starts_with(name), "{code}: {s}");
        assert!(!seen.contains(&s), "{s} is used twice");
        seen.push(s);
    }
    for bad in [-1, 13, i32::MAX, i32::MIN] {
        // SAFETY: as above.
        let s = unsafe { CStr::from_ptr(skin_status_string(bad)) };
        assert_eq!(s.to_str().unwrap(), "unknown skin_status");
    }
}

#[test]
fn last_error_truncates_returns_the_full_length_and_is_per_thread() {
    let mut out: *mut SkinContext = ptr::dangling_mut(); // a stale value the call must clear
                                                         // SAFETY: desc NULL is what is tested; out is a valid slot.
    let status = unsafe { skin_context_create(ptr::null(), &mut out) };
    assert!(out.is_null(), "out must be set to NULL on failure");
    let msg = expect_error(
        status,
        SKIN_ERROR_NULL_POINTER,
        &["skin_context_create", "`desc`"],
    );
    assert_eq!(msg, "skin_context_create: argument `desc` is NULL");
    // A 5-byte buffer gets 4 bytes and a NUL; the return value is still the full length.
    let mut buf = [0x7f as c_char; 8];
    // SAFETY: buf has 8 writable bytes and we pass 5.
    let n = unsafe { skin_last_error(buf.as_mut_ptr(), 5) };
    assert_eq!(n, msg.len());
    // SAFETY: NUL-terminated by the call.
    let got = unsafe { CStr::from_ptr(buf.as_ptr()) }.to_str().unwrap();
    assert_eq!(got, &msg[..4]);
    assert_eq!(buf[5], 0x7f, "nothing past len is written");
    // Reading does not clear it; a successful call does not change it either.
    assert_eq!(last_error(), msg);
    // SAFETY: NULL destroy is a documented no-op.
    assert_eq!(unsafe { skin_renderer_destroy(ptr::null_mut()) }, SKIN_OK);
    assert_eq!(last_error(), msg);
    // Another thread has its own (empty) last error.
    let other = std::thread::spawn(last_error).join().unwrap();
    assert_eq!(other, "");
}

#[test]
fn null_destroys_are_no_ops() {
    // SAFETY: NULL is documented as a no-op for both.
    unsafe {
        assert_eq!(skin_context_destroy(ptr::null_mut()), SKIN_OK);
        assert_eq!(skin_renderer_destroy(ptr::null_mut()), SKIN_OK);
    }
}

#[test]
fn null_and_invalid_arguments_caught_before_any_vulkan_call() {
    let mut ctx: *mut SkinContext = ptr::null_mut();
    let mut r: *mut SkinRenderer = ptr::null_mut();
    let desc = SkinContextDesc {
        device_index: -1,
        validation: SKIN_VALIDATION_SYNC,
        ..Default::default()
    };
    let toml = CString::new(PLANE_SCENE).unwrap();
    let (mut w, mut h) = (0u32, 0u32);
    let mut rgba = [0f32; 4];
    // SAFETY: every call passes NULL (or an invalid value) where the test says, and otherwise
    // valid pointers; none of them reaches Vulkan.
    unsafe {
        expect_error(
            skin_context_create(&desc, ptr::null_mut()),
            SKIN_ERROR_NULL_POINTER,
            &["skin_context_create", "`out`"],
        );
        let bad_validation = SkinContextDesc {
            validation: 7,
            ..desc
        };
        expect_error(
            skin_context_create(&bad_validation, &mut ctx),
            SKIN_ERROR_INVALID_ARGUMENT,
            &["desc->validation", "= 7"],
        );
        let bad_index = SkinContextDesc {
            device_index: -5,
            ..desc
        };
        expect_error(
            skin_context_create(&bad_index, &mut ctx),
            SKIN_ERROR_INVALID_ARGUMENT,
            &["desc->device_index", "-5"],
        );
        let name = CString::new("llvmpipe").unwrap();
        let both = SkinContextDesc {
            device_index: 0,
            device_name: name.as_ptr(),
            ..desc
        };
        expect_error(
            skin_context_create(&both, &mut ctx),
            SKIN_ERROR_INVALID_ARGUMENT,
            &["desc->device_index", "desc->device_name", "choose one"],
        );
        let bad_utf8 = b"app\xff\0";
        let bad_app = SkinContextDesc {
            app_name: bad_utf8.as_ptr().cast(),
            ..desc
        };
        expect_error(
            skin_context_create(&bad_app, &mut ctx),
            SKIN_ERROR_INVALID_ARGUMENT,
            &["desc->app_name", "UTF-8"],
        );

        expect_error(
            skin_context_create_external(ptr::null(), &mut ctx),
            SKIN_ERROR_NULL_POINTER,
            &["skin_context_create_external", "`handles`"],
        );
        use ash::vk::Handle;
        // Never used: a NULL is found first.
        let features = ash::vk::PhysicalDeviceVulkan13Features::default();
        let full = SkinExternalHandles {
            instance: ash::vk::Instance::from_raw(16),
            physical_device: ash::vk::PhysicalDevice::from_raw(16),
            device: ash::vk::Device::from_raw(16),
            queue: ash::vk::Queue::from_raw(16),
            enabled_features: (&features as *const ash::vk::PhysicalDeviceVulkan13Features).cast(),
            ..Default::default()
        };
        expect_error(
            skin_context_create_external(&full, ptr::null_mut()),
            SKIN_ERROR_NULL_POINTER,
            &["`out`"],
        );
        for (field, handles) in [
            (
                "handles->instance",
                SkinExternalHandles {
                    instance: ash::vk::Instance::null(),
                    ..full
                },
            ),
            (
                "handles->physical_device",
                SkinExternalHandles {
                    physical_device: ash::vk::PhysicalDevice::null(),
                    ..full
                },
            ),
            (
                "handles->device",
                SkinExternalHandles {
                    device: ash::vk::Device::null(),
                    ..full
                },
            ),
            (
                "handles->queue",
                SkinExternalHandles {
                    queue: ash::vk::Queue::null(),
                    ..full
                },
            ),
        ] {
            expect_error(
                skin_context_create_external(&handles, &mut ctx),
                SKIN_ERROR_NULL_POINTER,
                &[field],
            );
        }
        expect_error(
            skin_context_device_name(ptr::null(), ptr::null_mut(), 0),
            SKIN_ERROR_NULL_POINTER,
            &["skin_context_device_name", "`ctx`"],
        );

        expect_error(
            skin_renderer_create(ptr::null_mut(), ptr::null(), &mut r),
            SKIN_ERROR_NULL_POINTER,
            &["skin_renderer_create", "`ctx`"],
        );
        expect_error(
            skin_renderer_create_from_toml(ptr::null_mut(), toml.as_ptr(), ptr::null(), &mut r),
            SKIN_ERROR_NULL_POINTER,
            &["skin_renderer_create_from_toml", "`ctx`"],
        );
        expect_error(
            skin_renderer_size(ptr::null(), &mut w, &mut h),
            SKIN_ERROR_NULL_POINTER,
            &["skin_renderer_size", "`renderer`"],
        );
        expect_error(
            skin_renderer_render(ptr::null_mut(), 0, rgba.as_mut_ptr(), 4, ptr::null_mut()),
            SKIN_ERROR_NULL_POINTER,
            &["skin_renderer_render", "`renderer`"],
        );
    }
    assert!(ctx.is_null() && r.is_null());
}
