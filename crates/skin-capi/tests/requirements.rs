//! An engine's device that lacks what skin needs is refused at `skin_context_create_external` with
//! SKIN_ERROR_VULKAN naming every missing piece, instead of SKIN_OK followed by an abort at the
//! first frame (issue 13 item 1: before the checks, a device without VK_KHR_push_descriptor
//! returned SKIN_OK and the first render aborted in ash's "Unable to load
//! cmd_push_descriptor_set_khr" stub, exit 134; an apiVersion 1.2 instance aborted on
//! cmd_pipeline_barrier2). Here on lavapipe, with a real engine device (skin_vk's test context):
//! what the engine declares, and a loader whose vkGetDeviceProcAddr returns NULL for functions
//! skin calls. And the queue model (item 2): contexts sharing the engine's queue, with skin's
//! per-queue lock or the engine's own.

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

    let sync2_only = vk::PhysicalDeviceVulkan13Features::default().synchronization2(true);
    // What the world's context was made with: everything skin needs.
    let good = world.handles();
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

// ---------------------------------------------------------------------------------------------
// Issue 13 item 2: one engine queue, several submitters.

use std::ffi::c_void;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

static ENGINE_QUEUE_LOCKED: AtomicBool = AtomicBool::new(false);
static LOCKS: AtomicUsize = AtomicUsize::new(0);
static UNLOCKS: AtomicUsize = AtomicUsize::new(0);

fn engine_lock() {
    while ENGINE_QUEUE_LOCKED
        .compare_exchange(false, true, Ordering::Acquire, Ordering::Relaxed)
        .is_err()
    {
        std::hint::spin_loop();
    }
}

unsafe extern "C" fn lock_queue(_user: *mut c_void, _queue: vk::Queue) {
    engine_lock();
    LOCKS.fetch_add(1, Ordering::Relaxed);
}

unsafe extern "C" fn unlock_queue(_user: *mut c_void, _queue: vk::Queue) {
    UNLOCKS.fetch_add(1, Ordering::Relaxed);
    ENGINE_QUEUE_LOCKED.store(false, Ordering::Release);
}

/// Renders `frames` frames on a renderer handle passed as an integer (raw pointers are not Send).
fn render_frames(r: usize, frames: u32) -> Vec<f32> {
    let r = r as *mut SkinRenderer;
    let mut last = Vec::new();
    for f in 0..frames {
        let (_, _, rgba, _) = render(r, f);
        last = rgba;
    }
    last
}

/// Two skin contexts on the engine's one queue render from two threads at once (skin's lock is
/// per VkQueue, shared by both); then a context given the engine's own lock renders while an engine
/// thread submits to the same queue under that lock. The engine's validation (which reports
/// "THREADING ERROR ... simultaneously used" for unsynchronised queue use) sees nothing, and
/// destroying the contexts never waits for the engine's device.
#[test]
fn contexts_sharing_the_engines_queue_submit_under_one_lock() {
    let world = world::World::new("capi shared queue");
    let mut second = ptr::null_mut();
    // SAFETY: the world's live handles; `second` is destroyed before the world.
    expect_ok(unsafe { skin_context_create_external(&world.handles(), &mut second) });
    let (ra, rb) = (
        world.renderer() as usize,
        renderer_from_toml(second, &world::SMALL_SCENE) as usize,
    );
    let a = std::thread::spawn(move || render_frames(ra, 4));
    let b = std::thread::spawn(move || render_frames(rb, 4));
    let (ia, ib) = (a.join().unwrap(), b.join().unwrap());
    assert_eq!(ia, ib, "the same scene on two contexts of one device");

    let mut third = ptr::null_mut();
    let h = SkinExternalHandles {
        lock_queue: Some(lock_queue),
        unlock_queue: Some(unlock_queue),
        ..world.handles()
    };
    // SAFETY: as above.
    expect_ok(unsafe { skin_context_create_external(&h, &mut third) });
    let rc = renderer_from_toml(third, &world::SMALL_SCENE) as usize;
    let locks_before = LOCKS.load(Ordering::Relaxed);
    let done = std::sync::Arc::new(AtomicBool::new(false));
    let device = world.owner.device().clone();
    let queue = world.owner.queue();
    let stop = done.clone();
    let engine = std::thread::spawn(move || {
        let mut submits = 0;
        while !stop.load(Ordering::Acquire) || submits < 20 {
            engine_lock();
            // SAFETY: an empty batch on the engine's queue, under the engine's lock.
            unsafe { device.queue_submit2(queue, &[], vk::Fence::null()) }.unwrap();
            ENGINE_QUEUE_LOCKED.store(false, Ordering::Release);
            submits += 1;
            std::thread::sleep(std::time::Duration::from_micros(200));
        }
        submits
    });
    let ic = render_frames(rc, 4);
    done.store(true, Ordering::Release);
    let submits = engine.join().unwrap();
    assert_eq!(ic, ia, "the engine-locked context renders the same");
    let locks = LOCKS.load(Ordering::Relaxed) - locks_before;
    assert!(
        locks >= 4,
        "skin took the engine's lock {locks} times for 4 frames"
    );
    assert_eq!(
        LOCKS.load(Ordering::Relaxed),
        UNLOCKS.load(Ordering::Relaxed)
    );
    println!("engine submitted {submits} times while skin took its lock {locks} times");
    // SAFETY: live handles, destroyed renderers first.
    unsafe {
        for r in [ra, rb, rc] {
            expect_ok(skin_renderer_destroy(r as *mut SkinRenderer));
        }
        expect_ok(skin_context_destroy(second));
        expect_ok(skin_context_destroy(third));
    }
    world.finish();
}
