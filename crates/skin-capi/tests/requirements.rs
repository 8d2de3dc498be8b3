//! An engine's device that lacks what skin needs is refused at `skin_context_create_external` with
//! SKIN_ERROR_VULKAN naming every missing piece, instead of SKIN_OK followed by an abort at the
//! first frame (issue 13 item 1: before the checks, a device without VK_KHR_push_descriptor
//! returned SKIN_OK and the first render aborted in ash's "Unable to load
//! cmd_push_descriptor_set_khr" stub, exit 134; an apiVersion 1.2 instance aborted on
//! cmd_pipeline_barrier2). Here on lavapipe, with a real engine device (skin_vk's test context):
//! what the engine declares, and a loader whose vkGetDeviceProcAddr returns NULL for functions
//! skin calls.

mod common;

use std::ffi::{c_char, CStr};
use std::ptr;
use std::sync::OnceLock;

use ash::vk;
use common::*;
use skin_capi::*;

/// The engine's real loader functions, for the filtering ones below.
static REAL_GIPA: OnceLock<vk::PFN_vkGetInstanceProcAddr> = OnceLock::new();
static REAL_GDPA: OnceLock<vk::PFN_vkGetDeviceProcAddr> = OnceLock::new();

const DROPPED: [&CStr; 2] = [c"vkCmdPushDescriptorSetKHR", c"vkCmdPipelineBarrier2"];

unsafe extern "system" fn filtering_gdpa(
    device: vk::Device,
    name: *const c_char,
) -> vk::PFN_vkVoidFunction {
    // SAFETY: `name` is a NUL-terminated string (Vulkan's contract for callers).
    let n = unsafe { CStr::from_ptr(name) };
    if DROPPED.contains(&n) {
        return None;
    }
    // SAFETY: forwarding to the real function with the caller's arguments.
    unsafe { (REAL_GDPA.get().unwrap())(device, name) }
}

unsafe extern "system" fn filtering_gipa(
    instance: vk::Instance,
    name: *const c_char,
) -> vk::PFN_vkVoidFunction {
    // SAFETY: as above.
    let n = unsafe { CStr::from_ptr(name) };
    if n == c"vkGetDeviceProcAddr" {
        // SAFETY: a function pointer of the right signature, returned as Vulkan does.
        return Some(unsafe {
            std::mem::transmute::<vk::PFN_vkGetDeviceProcAddr, unsafe extern "system" fn()>(
                filtering_gdpa,
            )
        });
    }
    // SAFETY: forwarding.
    unsafe { (REAL_GIPA.get().unwrap())(instance, name) }
}

#[test]
fn a_device_without_what_skin_needs_is_refused_naming_each_missing_piece() {
    let world = world::World::new("capi requirements");
    let owner = &world.owner;
    let gipa = owner.entry().static_fn().get_instance_proc_addr;
    let _ = REAL_GIPA.set(gipa);
    // SAFETY: the owner's live instance; the name is NUL-terminated.
    let gdpa = unsafe { gipa(owner.instance().handle(), c"vkGetDeviceProcAddr".as_ptr()) }
        .expect("vkGetDeviceProcAddr");
    // SAFETY: this is vkGetDeviceProcAddr, returned for that name.
    let _ = REAL_GDPA.set(unsafe {
        std::mem::transmute::<unsafe extern "system" fn(), vk::PFN_vkGetDeviceProcAddr>(gdpa)
    });

    let full = vk::PhysicalDeviceVulkan13Features::default()
        .synchronization2(true)
        .dynamic_rendering(true);
    let sync2_only = vk::PhysicalDeviceVulkan13Features::default().synchronization2(true);
    let push = [ash::khr::push_descriptor::NAME.as_ptr()];
    let good = SkinExternalHandles {
        get_instance_proc_addr: Some(gipa),
        instance: owner.instance().handle(),
        instance_api_version: vk::API_VERSION_1_3,
        physical_device: owner.physical_device(),
        device: owner.device().handle(),
        queue: owner.queue(),
        queue_family: owner.queue_family(),
        enabled_device_extensions: push.as_ptr(),
        enabled_device_extension_count: 1,
        debug_utils_enabled: 1,
        enabled_features: (&full as *const vk::PhysicalDeviceVulkan13Features).cast(),
        ..Default::default()
    };
    let cases: Vec<(&str, SkinExternalHandles, Vec<&str>)> = vec![
        (
            "enabled_features NULL",
            SkinExternalHandles {
                enabled_device_extensions: ptr::null(),
                enabled_device_extension_count: 0,
                enabled_features: ptr::null(),
                ..good
            },
            vec!["handles->enabled_features"],
        ),
        (
            "extension not enabled",
            SkinExternalHandles {
                enabled_device_extension_count: 0,
                enabled_device_extensions: [].as_ptr(),
                ..good
            },
            vec!["VK_KHR_push_descriptor is not among the device's enabled extensions"],
        ),
        (
            "apiVersion 1.2, no dynamic rendering, queue family 9",
            SkinExternalHandles {
                instance_api_version: vk::API_VERSION_1_2,
                enabled_features: (&sync2_only as *const vk::PhysicalDeviceVulkan13Features).cast(),
                queue_family: 9,
                ..good
            },
            vec![
                "instance_api_version = 4202496 (1.2.0)",
                "dynamicRendering is not enabled",
                "queue_family = 9 is not a queue family",
            ],
        ),
        (
            "NULL entry points",
            SkinExternalHandles {
                get_instance_proc_addr: Some(filtering_gipa),
                ..good
            },
            vec![
                "2 entry point(s) skin calls are NULL",
                "vkCmdPipelineBarrier2",
                "vkCmdPushDescriptorSetKHR",
            ],
        ),
    ];
    for (name, handles, needles) in cases {
        let mut ctx = ptr::null_mut();
        // SAFETY: the owner's live handles (or NULLs, which is what is tested).
        let status = unsafe { skin_context_create_external(&handles, &mut ctx) };
        let want = if name == "enabled_features NULL" {
            SKIN_ERROR_NULL_POINTER
        } else {
            SKIN_ERROR_VULKAN
        };
        let msg = expect_error(status, want, &needles);
        assert!(ctx.is_null(), "{name}");
        println!("{name}: {msg}");
    }
    // The same engine objects with the truth declared work, and the engine saw nothing.
    let mut ctx = ptr::null_mut();
    // SAFETY: as above.
    expect_ok(unsafe { skin_context_create_external(&good, &mut ctx) });
    // SAFETY: a live context with no renderers.
    expect_ok(unsafe { skin_context_destroy(ctx) });
    world.finish();
}
