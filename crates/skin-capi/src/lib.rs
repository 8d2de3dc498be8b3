//! skin-capi: the C ABI engines use to drive the skin renderer (`include/skin.h`, `README.md`).
//!
//! Opaque handles (`skin_context`, `skin_renderer`), `skin_status` codes and a thread-local last
//! error message. No Rust type crosses the boundary, no panic unwinds out of it (every entry point
//! runs under [`std::panic::catch_unwind`] and reports `SKIN_ERROR_PANIC`), and every pointer is
//! checked for NULL (`SKIN_ERROR_NULL_POINTER`, the message names the argument) before use.
//!
//! A context wraps [`skin_vk::Context`] (its own device, or the engine's handles through
//! [`skin_vk::Context::from_external`]); a renderer wraps [`skin_render::renderer::Renderer`] and
//! borrows its context, which therefore refuses to be destroyed while renderers are alive.

use std::cell::RefCell;
use std::ffi::{c_char, c_void, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::ptr::NonNull;
use std::sync::atomic::{AtomicUsize, Ordering};

use ash::vk::{self, Handle};
use skin_render::renderer::{FrameOptions, RenderError, Renderer, RendererOptions};
use skin_render::{Scene, SceneError};
use skin_vk::{Context, ContextDesc, DeviceSelector, ExternalHandles, Validation, VkError};

/// `skin_status`: 0 on success, one of the `SKIN_ERROR_*` codes otherwise.
pub type SkinStatus = i32;
pub const SKIN_OK: SkinStatus = 0;
pub const SKIN_ERROR_NULL_POINTER: SkinStatus = 1;
pub const SKIN_ERROR_INVALID_ARGUMENT: SkinStatus = 2;
pub const SKIN_ERROR_SCENE: SkinStatus = 3;
pub const SKIN_ERROR_VULKAN: SkinStatus = 4;
pub const SKIN_ERROR_RENDER: SkinStatus = 5;
pub const SKIN_ERROR_BUFFER_TOO_SMALL: SkinStatus = 6;
pub const SKIN_ERROR_LIVE_RENDERERS: SkinStatus = 7;
pub const SKIN_ERROR_TEARDOWN: SkinStatus = 8;
pub const SKIN_ERROR_PANIC: SkinStatus = 9;

/// Every status with its name in `skin.h` (the tests check the header against this table).
pub const STATUS_NAMES: [(SkinStatus, &str); 10] = [
    (SKIN_OK, "SKIN_OK"),
    (SKIN_ERROR_NULL_POINTER, "SKIN_ERROR_NULL_POINTER"),
    (SKIN_ERROR_INVALID_ARGUMENT, "SKIN_ERROR_INVALID_ARGUMENT"),
    (SKIN_ERROR_SCENE, "SKIN_ERROR_SCENE"),
    (SKIN_ERROR_VULKAN, "SKIN_ERROR_VULKAN"),
    (SKIN_ERROR_RENDER, "SKIN_ERROR_RENDER"),
    (SKIN_ERROR_BUFFER_TOO_SMALL, "SKIN_ERROR_BUFFER_TOO_SMALL"),
    (SKIN_ERROR_LIVE_RENDERERS, "SKIN_ERROR_LIVE_RENDERERS"),
    (SKIN_ERROR_TEARDOWN, "SKIN_ERROR_TEARDOWN"),
    (SKIN_ERROR_PANIC, "SKIN_ERROR_PANIC"),
];

/// `skin_context_desc.validation` values.
pub const SKIN_VALIDATION_OFF: u32 = 0;
pub const SKIN_VALIDATION_ON: u32 = 1;
pub const SKIN_VALIDATION_SYNC: u32 = 2;

/// Bumped whenever a struct layout or a signature in `skin.h` changes.
pub const SKIN_ABI_VERSION: u32 = 1;

/// `skin_context_desc`: how [`skin_context_create`] makes its own instance and device.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct SkinContextDesc {
    /// Application name for `VkApplicationInfo`; NULL = "skin".
    pub app_name: *const c_char,
    /// NULL or "" = not chosen by name; otherwise a case-insensitive substring of the device name.
    pub device_name: *const c_char,
    /// -1 = not chosen by index; otherwise an index into `vkEnumeratePhysicalDevices`.
    pub device_index: i32,
    /// `SKIN_VALIDATION_OFF`, `_ON` or `_SYNC`.
    pub validation: u32,
}

/// `skin_external_handles`: an engine's Vulkan objects for [`skin_context_create_external`].
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct SkinExternalHandles {
    /// The engine's `vkGetInstanceProcAddr`; NULL = load `libvulkan.so.1` (`ash::Entry::load`).
    pub get_instance_proc_addr: Option<vk::PFN_vkGetInstanceProcAddr>,
    /// `VkInstance`.
    pub instance: *mut c_void,
    /// `VkPhysicalDevice`.
    pub physical_device: *mut c_void,
    /// `VkDevice`.
    pub device: *mut c_void,
    /// `VkQueue` (graphics + compute + transfer) of `queue_family`.
    pub queue: *mut c_void,
    pub queue_family: u32,
    /// Non-zero if the instance has `VK_EXT_debug_utils` enabled (objects then get debug names).
    pub debug_utils_enabled: u32,
}

/// `skin_frame_info`: what [`skin_renderer_render`] reports about the frame.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SkinFrameInfo {
    pub width: u32,
    pub height: u32,
    /// Sum of the per-pass GPU times (timestamp queries), ms.
    pub gpu_ms: f64,
    /// CPU time to build, compile (cached) and record the frame graph, ms.
    pub cpu_record_ms: f64,
    /// Wall time from submit to the fence, ms.
    pub submit_wait_ms: f64,
    /// Number of timed passes.
    pub pass_count: u32,
    /// 1 if the compiled frame graph came from the cache.
    pub graph_cache_hit: u32,
}

/// `skin_context`: a Vulkan context plus the count of renderers that borrow it.
pub struct SkinContext {
    ctx: Context,
    live_renderers: AtomicUsize,
}

/// `skin_renderer`: one scene's renderer and the context it was made on.
pub struct SkinRenderer {
    renderer: Renderer,
    ctx: NonNull<SkinContext>,
    width: u32,
    height: u32,
}

/// What an entry point can fail with; each maps to one status, and the message names the function
/// and the argument, file or key at fault.
#[derive(Debug, thiserror::Error)]
enum CapiError {
    #[error("{func}: argument `{arg}` is NULL")]
    Null {
        func: &'static str,
        arg: &'static str,
    },
    #[error("{func}: argument `{arg}` is not valid UTF-8: {source}")]
    NotUtf8 {
        func: &'static str,
        arg: &'static str,
        #[source]
        source: std::str::Utf8Error,
    },
    #[error("{func}: argument `{arg}` {reason}")]
    Invalid {
        func: &'static str,
        arg: &'static str,
        reason: String,
    },
    #[error("{func}: {source}")]
    Scene {
        func: &'static str,
        #[source]
        source: SceneError,
    },
    #[error("{func}: {source}")]
    Vulkan {
        func: &'static str,
        #[source]
        source: VkError,
    },
    #[error("{func}: {source}")]
    Render {
        func: &'static str,
        #[source]
        source: RenderError,
    },
    #[error("{func}: {message}")]
    Internal { func: &'static str, message: String },
    #[error(
        "{func}: argument `{arg}` = {given} is too small: {needed} {unit} are needed ({what})"
    )]
    BufferTooSmall {
        func: &'static str,
        arg: &'static str,
        given: usize,
        needed: usize,
        unit: &'static str,
        what: String,
    },
    #[error(
        "skin_context_destroy: {count} renderer(s) made on this context are still alive; \
         destroy them first (the context was not destroyed and stays valid)"
    )]
    LiveRenderers { count: usize },
    #[error(
        "skin_context_destroy: the context is destroyed, but teardown found problems: {source}"
    )]
    Teardown {
        #[source]
        source: VkError,
    },
    #[error("{func}: panic inside the skin library: {message}")]
    Panic { func: &'static str, message: String },
}

impl CapiError {
    fn status(&self) -> SkinStatus {
        match self {
            CapiError::Null { .. } => SKIN_ERROR_NULL_POINTER,
            CapiError::NotUtf8 { .. } | CapiError::Invalid { .. } => SKIN_ERROR_INVALID_ARGUMENT,
            CapiError::Scene { .. } => SKIN_ERROR_SCENE,
            CapiError::Vulkan { .. } => SKIN_ERROR_VULKAN,
            CapiError::Render { .. } | CapiError::Internal { .. } => SKIN_ERROR_RENDER,
            CapiError::BufferTooSmall { .. } => SKIN_ERROR_BUFFER_TOO_SMALL,
            CapiError::LiveRenderers { .. } => SKIN_ERROR_LIVE_RENDERERS,
            CapiError::Teardown { .. } => SKIN_ERROR_TEARDOWN,
            CapiError::Panic { .. } => SKIN_ERROR_PANIC,
        }
    }
}

thread_local! {
    /// The message of the last call on this thread that did not return `SKIN_OK`.
    static LAST_ERROR: RefCell<String> = const { RefCell::new(String::new()) };
}

fn set_last_error(message: String) {
    // `try_with`: during thread teardown the slot may be gone; the status still tells the caller.
    let _ = LAST_ERROR.try_with(|slot| *slot.borrow_mut() = message);
}

fn fail(e: CapiError) -> SkinStatus {
    let status = e.status();
    set_last_error(e.to_string());
    status
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(a panic payload that is not a string)".to_string()
    }
}

/// Runs an entry point's body: its error becomes the status and the last error; a panic is caught
/// here and becomes `SKIN_ERROR_PANIC`, so no unwind ever crosses the C boundary.
fn guard(func: &'static str, body: impl FnOnce() -> Result<(), CapiError>) -> SkinStatus {
    // AssertUnwindSafe: after a panic the objects the body touched may be inconsistent; the
    // header documents that the only safe thing to do with them is to destroy them.
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(())) => SKIN_OK,
        Ok(Err(e)) => fail(e),
        Err(payload) => {
            let message = panic_message(&*payload);
            // Dropping a payload can itself panic (a Drop impl in it); keep that inside too.
            let _ = catch_unwind(AssertUnwindSafe(move || drop(payload)));
            fail(CapiError::Panic { func, message })
        }
    }
}

/// A required NUL-terminated UTF-8 string argument.
///
/// # Safety
/// `p` is NULL or points to a NUL-terminated string that stays valid for `'a`.
unsafe fn required_str<'a>(
    func: &'static str,
    arg: &'static str,
    p: *const c_char,
) -> Result<&'a str, CapiError> {
    // SAFETY: forwarded from the caller's contract.
    unsafe { optional_str(func, arg, p) }?.ok_or(CapiError::Null { func, arg })
}

/// An optional NUL-terminated UTF-8 string argument (NULL = `None`).
///
/// # Safety
/// `p` is NULL or points to a NUL-terminated string that stays valid for `'a`.
unsafe fn optional_str<'a>(
    func: &'static str,
    arg: &'static str,
    p: *const c_char,
) -> Result<Option<&'a str>, CapiError> {
    if p.is_null() {
        return Ok(None);
    }
    // SAFETY: non-null, and the caller guarantees a NUL-terminated string living for 'a.
    let bytes = unsafe { CStr::from_ptr(p) };
    bytes
        .to_str()
        .map(Some)
        .map_err(|source| CapiError::NotUtf8 { func, arg, source })
}

/// Checks an output-handle argument and sets `*out = NULL`, so the caller never sees a stale
/// handle after a failure.
///
/// # Safety
/// `out` is NULL or valid for a pointer-sized write.
unsafe fn out_slot<'a, T>(
    func: &'static str,
    arg: &'static str,
    out: *mut *mut T,
) -> Result<&'a mut *mut T, CapiError> {
    if !out.is_aligned() {
        return Err(CapiError::Invalid {
            func,
            arg,
            reason: format!("= {out:p} is not aligned for a pointer"),
        });
    }
    // SAFETY: aligned; non-null is checked by `as_mut`; validity for writes is the caller's contract.
    let slot = unsafe { out.as_mut() }.ok_or(CapiError::Null { func, arg })?;
    *slot = std::ptr::null_mut();
    Ok(slot)
}

/// Copies `s` into `buf[..len]` as a NUL-terminated string, cut at a UTF-8 character boundary
/// when it does not fit. Returns whether all of it fit.
///
/// # Safety
/// `buf` is valid for `len` byte writes (it may be NULL only when `len == 0`).
unsafe fn write_c_string(s: &str, buf: *mut c_char, len: usize) -> bool {
    if buf.is_null() || len == 0 {
        return false;
    }
    let mut n = s.len().min(len - 1);
    while !s.is_char_boundary(n) {
        n -= 1;
    }
    // SAFETY: n + 1 <= len bytes, which the caller guarantees are writable; `s` does not overlap
    // a buffer the caller owns.
    unsafe {
        std::ptr::copy_nonoverlapping(s.as_ptr(), buf.cast::<u8>(), n);
        *buf.add(n) = 0;
    }
    n == s.len()
}

fn validation_from(v: u32) -> Result<Validation, CapiError> {
    match v {
        SKIN_VALIDATION_OFF => Ok(Validation::Off),
        SKIN_VALIDATION_ON => Ok(Validation::On),
        SKIN_VALIDATION_SYNC => Ok(Validation::Sync),
        other => Err(CapiError::Invalid {
            func: "skin_context_create",
            arg: "desc->validation",
            reason: format!(
                "= {other} is not SKIN_VALIDATION_OFF (0), SKIN_VALIDATION_ON (1) or \
                 SKIN_VALIDATION_SYNC (2)"
            ),
        }),
    }
}

/// The ABI version this library was built with (`SKIN_ABI_VERSION` in the header it came with).
#[no_mangle]
pub extern "C" fn skin_abi_version() -> u32 {
    SKIN_ABI_VERSION
}

/// Creates a context with its own Vulkan instance and device.
///
/// # Safety
/// `desc` is NULL or points to a valid `skin_context_desc` whose strings are NULL or
/// NUL-terminated; `out` is NULL or valid for a pointer write.
#[no_mangle]
pub unsafe extern "C" fn skin_context_create(
    desc: *const SkinContextDesc,
    out: *mut *mut SkinContext,
) -> SkinStatus {
    const F: &str = "skin_context_create";
    guard(F, || {
        // SAFETY: the caller's contract for `out`.
        let out = unsafe { out_slot(F, "out", out) }?;
        // SAFETY: non-null is checked by `as_ref`; the caller guarantees a valid struct.
        let desc = unsafe { desc.as_ref() }.ok_or(CapiError::Null {
            func: F,
            arg: "desc",
        })?;
        // SAFETY: the caller guarantees the strings are NULL or NUL-terminated.
        let app_name = unsafe { optional_str(F, "desc->app_name", desc.app_name) }?;
        // SAFETY: as above.
        let device_name = unsafe { optional_str(F, "desc->device_name", desc.device_name) }?;
        let validation = validation_from(desc.validation)?;
        let device = match (device_name.filter(|s| !s.is_empty()), desc.device_index) {
            (_, i) if i < -1 => {
                return Err(CapiError::Invalid {
                    func: F,
                    arg: "desc->device_index",
                    reason: format!("= {i} must be -1 (not chosen by index) or >= 0"),
                })
            }
            (None, -1) => DeviceSelector::Default,
            (Some(name), -1) => DeviceSelector::NameContains(name.to_string()),
            (None, i) => DeviceSelector::Index(i as usize),
            (Some(name), i) => {
                return Err(CapiError::Invalid {
                    func: F,
                    arg: "desc->device_index",
                    reason: format!(
                        "= {i} and desc->device_name = {name:?} are both set; choose one \
                         (device_index = -1 or device_name = NULL)"
                    ),
                })
            }
        };
        let ctx = Context::new(&ContextDesc {
            app_name: app_name.unwrap_or("skin").to_string(),
            validation,
            device,
        })
        .map_err(|source| CapiError::Vulkan { func: F, source })?;
        *out = Box::into_raw(Box::new(SkinContext {
            ctx,
            live_renderers: AtomicUsize::new(0),
        }));
        Ok(())
    })
}

/// Wraps an engine's instance, physical device, device and queue; the engine keeps ownership.
///
/// # Safety
/// `handles` is NULL or points to a valid struct whose handles are valid, belong together,
/// outlive the context and meet the requirements in `skin.h`; `out` is NULL or valid for a
/// pointer write.
#[no_mangle]
pub unsafe extern "C" fn skin_context_create_external(
    handles: *const SkinExternalHandles,
    out: *mut *mut SkinContext,
) -> SkinStatus {
    const F: &str = "skin_context_create_external";
    guard(F, || {
        // SAFETY: the caller's contract for `out`.
        let out = unsafe { out_slot(F, "out", out) }?;
        // SAFETY: non-null is checked by `as_ref`; the caller guarantees a valid struct.
        let h = unsafe { handles.as_ref() }.ok_or(CapiError::Null {
            func: F,
            arg: "handles",
        })?;
        for (arg, p) in [
            ("handles->instance", h.instance),
            ("handles->physical_device", h.physical_device),
            ("handles->device", h.device),
            ("handles->queue", h.queue),
        ] {
            if p.is_null() {
                return Err(CapiError::Null { func: F, arg });
            }
        }
        let entry = match h.get_instance_proc_addr {
            // SAFETY: the caller guarantees this is the loader's (or layer chain's)
            // vkGetInstanceProcAddr for the given instance.
            Some(gipa) => unsafe {
                ash::Entry::from_static_fn(ash::StaticFn {
                    get_instance_proc_addr: gipa,
                })
            },
            // SAFETY: loads the system Vulkan loader; its global functions have no preconditions.
            None => unsafe { ash::Entry::load() }.map_err(|e| CapiError::Vulkan {
                func: F,
                source: VkError::Loader(e),
            })?,
        };
        let raw_instance = vk::Instance::from_raw(h.instance as usize as u64);
        let raw_device = vk::Device::from_raw(h.device as usize as u64);
        // SAFETY: the caller guarantees `instance` is a live VkInstance reachable through `entry`.
        let instance = unsafe { ash::Instance::load(entry.static_fn(), raw_instance) };
        // SAFETY: the caller guarantees `device` is a live VkDevice created from `instance`.
        let device = unsafe { ash::Device::load(instance.fp_v1_0(), raw_device) };
        let ext = ExternalHandles {
            entry,
            instance,
            physical_device: vk::PhysicalDevice::from_raw(h.physical_device as usize as u64),
            device,
            queue: vk::Queue::from_raw(h.queue as usize as u64),
            queue_family: h.queue_family,
            debug_utils_enabled: h.debug_utils_enabled != 0,
        };
        // SAFETY: the handles' validity, compatibility and lifetime are the caller's contract
        // (stated in skin.h), which is what `from_external` requires.
        let ctx = unsafe { Context::from_external(ext) }
            .map_err(|source| CapiError::Vulkan { func: F, source })?;
        *out = Box::into_raw(Box::new(SkinContext {
            ctx,
            live_renderers: AtomicUsize::new(0),
        }));
        Ok(())
    })
}

/// Copies the context's device name (NUL-terminated) into `buf[..len]`.
///
/// # Safety
/// `ctx` is NULL or a live context; `buf` is NULL or valid for `len` byte writes.
#[no_mangle]
pub unsafe extern "C" fn skin_context_device_name(
    ctx: *const SkinContext,
    buf: *mut c_char,
    len: usize,
) -> SkinStatus {
    const F: &str = "skin_context_device_name";
    guard(F, || {
        // SAFETY: non-null is checked by `as_ref`; the caller guarantees a live context.
        let ctx = unsafe { ctx.as_ref() }.ok_or(CapiError::Null {
            func: F,
            arg: "ctx",
        })?;
        if buf.is_null() && len > 0 {
            return Err(CapiError::Null {
                func: F,
                arg: "buf",
            });
        }
        let name = &ctx.ctx.device_info().name;
        // SAFETY: `buf` is valid for `len` bytes (caller) or NULL with len == 0.
        if unsafe { write_c_string(name, buf, len) } {
            Ok(())
        } else {
            Err(CapiError::BufferTooSmall {
                func: F,
                arg: "len",
                given: len,
                needed: name.len() + 1,
                unit: "bytes",
                what: format!("the device name {name:?} and its NUL"),
            })
        }
    })
}

/// Destroys a context (NULL is a no-op). Refuses while renderers made on it are alive.
///
/// # Safety
/// `ctx` is NULL or a live context not used by another thread during the call; after
/// `SKIN_OK` or `SKIN_ERROR_TEARDOWN` it is freed and must not be used again.
#[no_mangle]
pub unsafe extern "C" fn skin_context_destroy(ctx: *mut SkinContext) -> SkinStatus {
    const F: &str = "skin_context_destroy";
    guard(F, || {
        if ctx.is_null() {
            return Ok(());
        }
        // SAFETY: non-null; the caller guarantees it is a live context from this library.
        let count = unsafe { &*ctx }.live_renderers.load(Ordering::Acquire);
        if count > 0 {
            return Err(CapiError::LiveRenderers { count });
        }
        // SAFETY: made by Box::into_raw in a create function and, by the caller's contract, not
        // freed yet; no renderer borrows it (count is 0).
        let owned = unsafe { Box::from_raw(ctx) };
        owned
            .ctx
            .finish()
            .map_err(|source| CapiError::Teardown { source })
    })
}

fn make_renderer(
    func: &'static str,
    ctx: NonNull<SkinContext>,
    scene: Scene,
    out: &mut *mut SkinRenderer,
) -> Result<(), CapiError> {
    // SAFETY: `ctx` was checked non-null and is live by the caller's contract.
    let sctx = unsafe { ctx.as_ref() };
    // skin_renderer_render waits for every frame, so one slot of per-frame resources is enough.
    let options = RendererOptions {
        frames_in_flight: 1,
    };
    let renderer = Renderer::with_options(&sctx.ctx, &scene, options)
        .map_err(|source| CapiError::Render { func, source })?;
    sctx.live_renderers.fetch_add(1, Ordering::AcqRel);
    *out = Box::into_raw(Box::new(SkinRenderer {
        renderer,
        ctx,
        width: scene.camera.width,
        height: scene.camera.height,
    }));
    Ok(())
}

/// Creates a renderer for a scene file (NULL = the embedded default scene).
///
/// # Safety
/// `ctx` is NULL or a live context; `scene_toml_path` is NULL or NUL-terminated; `out` is NULL
/// or valid for a pointer write.
#[no_mangle]
pub unsafe extern "C" fn skin_renderer_create(
    ctx: *mut SkinContext,
    scene_toml_path: *const c_char,
    out: *mut *mut SkinRenderer,
) -> SkinStatus {
    const F: &str = "skin_renderer_create";
    guard(F, || {
        // SAFETY: the caller's contract for `out`.
        let out = unsafe { out_slot(F, "out", out) }?;
        let ctx = NonNull::new(ctx).ok_or(CapiError::Null {
            func: F,
            arg: "ctx",
        })?;
        // SAFETY: the caller guarantees NULL or a NUL-terminated string.
        let scene = match unsafe { optional_str(F, "scene_toml_path", scene_toml_path) }? {
            None => {
                Scene::default_scene().map_err(|source| CapiError::Scene { func: F, source })?
            }
            Some("") => {
                return Err(CapiError::Invalid {
                    func: F,
                    arg: "scene_toml_path",
                    reason: "is empty (pass NULL for the default scene)".into(),
                })
            }
            Some(path) => {
                Scene::load(path).map_err(|source| CapiError::Scene { func: F, source })?
            }
        };
        make_renderer(F, ctx, scene, out)
    })
}

/// Creates a renderer for scene TOML text; relative paths in it resolve against `base_dir`
/// (NULL = the current directory). Error messages call the text `toml_text`.
///
/// # Safety
/// `ctx` is NULL or a live context; `toml_text` and `base_dir` are NULL or NUL-terminated;
/// `out` is NULL or valid for a pointer write.
#[no_mangle]
pub unsafe extern "C" fn skin_renderer_create_from_toml(
    ctx: *mut SkinContext,
    toml_text: *const c_char,
    base_dir: *const c_char,
    out: *mut *mut SkinRenderer,
) -> SkinStatus {
    const F: &str = "skin_renderer_create_from_toml";
    guard(F, || {
        // SAFETY: the caller's contract for `out`.
        let out = unsafe { out_slot(F, "out", out) }?;
        let ctx = NonNull::new(ctx).ok_or(CapiError::Null {
            func: F,
            arg: "ctx",
        })?;
        // SAFETY: the caller guarantees NULL or NUL-terminated strings.
        let text = unsafe { required_str(F, "toml_text", toml_text) }?;
        // SAFETY: as above.
        let base = unsafe { optional_str(F, "base_dir", base_dir) }?.unwrap_or(".");
        let scene = Scene::from_toml_str(text, Path::new(base), "toml_text")
            .map_err(|source| CapiError::Scene { func: F, source })?;
        make_renderer(F, ctx, scene, out)
    })
}

/// The renderer's output size in pixels (the scene camera's width and height).
///
/// # Safety
/// `renderer` is NULL or a live renderer; `width` and `height` are NULL or valid for a write.
#[no_mangle]
pub unsafe extern "C" fn skin_renderer_size(
    renderer: *const SkinRenderer,
    width: *mut u32,
    height: *mut u32,
) -> SkinStatus {
    const F: &str = "skin_renderer_size";
    guard(F, || {
        // SAFETY: non-null is checked by `as_ref`; the caller guarantees a live renderer.
        let r = unsafe { renderer.as_ref() }.ok_or(CapiError::Null {
            func: F,
            arg: "renderer",
        })?;
        // SAFETY: non-null is checked by `as_mut`; the caller guarantees writable u32s.
        let w = unsafe { width.as_mut() }.ok_or(CapiError::Null {
            func: F,
            arg: "width",
        })?;
        // SAFETY: as above.
        let h = unsafe { height.as_mut() }.ok_or(CapiError::Null {
            func: F,
            arg: "height",
        })?;
        *w = r.width;
        *h = r.height;
        Ok(())
    })
}

/// Renders animation frame `frame`, waits for it and reads the final linear radiance back into
/// `out_rgba` (RGBA f32, top row first, `width * height * 4` floats).
///
/// # Safety
/// `renderer` is NULL or a live renderer not used by another thread during the call (nor is
/// its context); `out_rgba` is NULL or valid for `out_len_floats` float writes; `info` is NULL
/// or valid for a `skin_frame_info` write.
#[no_mangle]
pub unsafe extern "C" fn skin_renderer_render(
    renderer: *mut SkinRenderer,
    frame: u32,
    out_rgba: *mut f32,
    out_len_floats: usize,
    info: *mut SkinFrameInfo,
) -> SkinStatus {
    const F: &str = "skin_renderer_render";
    guard(F, || {
        // SAFETY: non-null is checked by `as_mut`; the caller guarantees a live renderer that no
        // other thread uses during the call.
        let r = unsafe { renderer.as_mut() }.ok_or(CapiError::Null {
            func: F,
            arg: "renderer",
        })?;
        if out_rgba.is_null() {
            return Err(CapiError::Null {
                func: F,
                arg: "out_rgba",
            });
        }
        if !out_rgba.is_aligned() {
            return Err(CapiError::Invalid {
                func: F,
                arg: "out_rgba",
                reason: format!("= {out_rgba:p} is not aligned for float"),
            });
        }
        let needed = (r.width as usize) * (r.height as usize) * 4;
        if out_len_floats < needed {
            return Err(CapiError::BufferTooSmall {
                func: F,
                arg: "out_len_floats",
                given: out_len_floats,
                needed,
                unit: "floats",
                what: format!("{} x {} pixels x 4 channels", r.width, r.height),
            });
        }
        // SAFETY: the context outlives its renderers: skin_context_destroy refuses while any is
        // alive, so the pointer stored at creation is still live.
        let sctx = unsafe { r.ctx.as_ref() };
        let frame_out = r
            .renderer
            .render(
                &sctx.ctx,
                frame,
                FrameOptions {
                    readback: true,
                    dump_passes: false,
                },
            )
            .map_err(|source| CapiError::Render { func: F, source })?;
        if frame_out.image.len() != needed {
            return Err(CapiError::Internal {
                func: F,
                message: format!(
                    "the renderer returned {} floats for a {} x {} frame, expected {needed}",
                    frame_out.image.len(),
                    r.width,
                    r.height
                ),
            });
        }
        // SAFETY: non-null, aligned, and the caller guarantees `out_len_floats >= needed` floats
        // are writable; the slice does not alias `frame_out.image` (a fresh Vec).
        let dst = unsafe { std::slice::from_raw_parts_mut(out_rgba, needed) };
        dst.copy_from_slice(&frame_out.image);
        // SAFETY: NULL is allowed (no info wanted); otherwise the caller guarantees a writable struct.
        if let Some(info) = unsafe { info.as_mut() } {
            *info = SkinFrameInfo {
                width: frame_out.width,
                height: frame_out.height,
                gpu_ms: frame_out.pass_ms.iter().map(|(_, ms)| ms).sum(),
                cpu_record_ms: frame_out.cpu_record_ms,
                submit_wait_ms: frame_out.submit_wait_ms,
                pass_count: frame_out.pass_ms.len() as u32,
                graph_cache_hit: frame_out.graph_cache_hit as u32,
            };
        }
        Ok(())
    })
}

/// Destroys a renderer and its device objects (NULL is a no-op).
///
/// # Safety
/// `renderer` is NULL or a live renderer; afterwards it must not be used again (destroying it
/// twice is the caller's bug, as with `free`).
#[no_mangle]
pub unsafe extern "C" fn skin_renderer_destroy(renderer: *mut SkinRenderer) -> SkinStatus {
    const F: &str = "skin_renderer_destroy";
    guard(F, || {
        if renderer.is_null() {
            return Ok(());
        }
        // SAFETY: made by Box::into_raw in make_renderer and, by the caller's contract, not freed yet.
        let owned = unsafe { Box::from_raw(renderer) };
        // SAFETY: the context outlives its renderers (skin_context_destroy refuses while any is alive).
        let sctx = unsafe { owned.ctx.as_ref() };
        owned.renderer.destroy(&sctx.ctx);
        sctx.live_renderers.fetch_sub(1, Ordering::AcqRel);
        Ok(())
    })
}

/// Copies this thread's last error message (NUL-terminated, truncated to `len - 1` bytes) into
/// `buf` and returns its full length in bytes, without the NUL. `buf` may be NULL when `len` is 0.
/// The message is not cleared.
///
/// # Safety
/// `buf` is NULL or valid for `len` byte writes.
#[no_mangle]
pub unsafe extern "C" fn skin_last_error(buf: *mut c_char, len: usize) -> usize {
    let result = catch_unwind(AssertUnwindSafe(|| {
        LAST_ERROR
            .try_with(|slot| {
                let message = slot.borrow();
                // SAFETY: `buf` is valid for `len` bytes (caller) and write_c_string handles NULL.
                unsafe { write_c_string(&message, buf, len) };
                message.len()
            })
            .unwrap_or(0)
    }));
    result.unwrap_or(0)
}

/// A static, NUL-terminated name for a status ("unknown skin_status" for other values).
#[no_mangle]
pub extern "C" fn skin_status_string(status: SkinStatus) -> *const c_char {
    let s: &'static CStr = match status {
        SKIN_OK => c"SKIN_OK: success",
        SKIN_ERROR_NULL_POINTER => c"SKIN_ERROR_NULL_POINTER: a required pointer argument is NULL",
        SKIN_ERROR_INVALID_ARGUMENT => {
            c"SKIN_ERROR_INVALID_ARGUMENT: an argument is out of range or not valid UTF-8"
        }
        SKIN_ERROR_SCENE => c"SKIN_ERROR_SCENE: the scene file or text is invalid",
        SKIN_ERROR_VULKAN => c"SKIN_ERROR_VULKAN: Vulkan instance/device setup failed",
        SKIN_ERROR_RENDER => c"SKIN_ERROR_RENDER: creating the renderer or a frame failed",
        SKIN_ERROR_BUFFER_TOO_SMALL => {
            c"SKIN_ERROR_BUFFER_TOO_SMALL: the output buffer is too small"
        }
        SKIN_ERROR_LIVE_RENDERERS => {
            c"SKIN_ERROR_LIVE_RENDERERS: the context still has live renderers"
        }
        SKIN_ERROR_TEARDOWN => {
            c"SKIN_ERROR_TEARDOWN: leaked objects or validation messages at context teardown"
        }
        SKIN_ERROR_PANIC => c"SKIN_ERROR_PANIC: internal panic caught at the C boundary",
        _ => c"unknown skin_status",
    };
    s.as_ptr()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn last_error() -> String {
        LAST_ERROR.with(|s| s.borrow().clone())
    }

    #[test]
    fn a_panic_becomes_a_status_and_the_last_error() {
        let status = guard("skin_test_entry", || panic!("boom {}", 42));
        assert_eq!(status, SKIN_ERROR_PANIC);
        let msg = last_error();
        assert!(
            msg.contains("skin_test_entry") && msg.contains("boom 42"),
            "{msg}"
        );
        // A non-string payload still gives a message.
        let status = guard("skin_test_entry", || std::panic::panic_any(7_u8));
        assert_eq!(status, SKIN_ERROR_PANIC);
        assert!(last_error().contains("not a string"), "{}", last_error());
    }

    #[test]
    fn write_c_string_cuts_at_a_char_boundary() {
        let mut buf = [0x55 as c_char; 4];
        // "aé" is 3 bytes; with 3 bytes of room only "a" + NUL fit, not half of 'é'.
        // SAFETY: buf has 3 writable bytes (we pass len 3 of 4).
        let fit = unsafe { write_c_string("aé", buf.as_mut_ptr(), 3) };
        assert!(!fit);
        assert_eq!(buf[0] as u8, b'a');
        assert_eq!(buf[1], 0);
        // SAFETY: buf has 4 writable bytes.
        let fit = unsafe { write_c_string("aé", buf.as_mut_ptr(), 4) };
        assert!(fit);
        assert_eq!(&buf.map(|c| c as u8), &[b'a', 0xC3, 0xA9, 0]);
    }
}
