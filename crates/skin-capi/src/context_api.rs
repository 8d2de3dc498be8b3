//! Contexts: made on their own instance and device, or on an engine's ([`crate::external`]); the
//! device name, the counters, and destroy.

use std::ffi::c_char;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, RwLock};

use skin_vk::{BlockingWait, Context, ContextDesc, DeviceSelector, Validation};

use crate::args;
use crate::error::CapiError;
use crate::handles::{self, Kind};
use crate::types::{SkinContextCounters, SkinContextDesc, SkinExternalHandles};
use crate::{
    guard, ContextObj, SkinContext, SkinStatus, CONTEXTS, SKIN_VALIDATION_OFF, SKIN_VALIDATION_ON,
    SKIN_VALIDATION_SYNC,
};

fn validation_from(v: u32) -> Result<Validation, CapiError> {
    match v {
        SKIN_VALIDATION_OFF => Ok(Validation::Off),
        SKIN_VALIDATION_ON => Ok(Validation::On),
        SKIN_VALIDATION_SYNC => Ok(Validation::Sync),
        other => Err(CapiError::invalid(
            "skin_context_create",
            "desc->validation",
            format!(
                "= {other} is not SKIN_VALIDATION_OFF (0), SKIN_VALIDATION_ON (1) or \
                 SKIN_VALIDATION_SYNC (2)"
            ),
        )),
    }
}

/// Registers a new context and writes its handle.
fn register(func: &'static str, ctx: Context, out: &mut *mut SkinContext) -> Result<(), CapiError> {
    let obj = Arc::new(ContextObj {
        inner: RwLock::new(Some(ctx)),
        live_renderers: AtomicUsize::new(0),
    });
    let handle = handles::lock(&CONTEXTS).insert(obj.clone());
    match handle {
        Some(h) => {
            *out = h as *mut SkinContext;
            Ok(())
        }
        None => {
            // Not registered: tear it down here (it made nothing yet).
            if let Some(ctx) = obj.inner.write().unwrap_or_else(|e| e.into_inner()).take() {
                let _ = ctx.finish();
            }
            Err(CapiError::Internal {
                func,
                message: "every context handle is in use".into(),
            })
        }
    }
}

/// The live context object a handle names.
pub(crate) fn context_obj(
    func: &'static str,
    arg: &'static str,
    handle: *const SkinContext,
) -> Result<Arc<ContextObj>, CapiError> {
    if handle.is_null() {
        return Err(CapiError::null(func, arg));
    }
    handles::lock(&CONTEXTS)
        .get(handle as usize)
        .ok_or(CapiError::InvalidHandle {
            func,
            arg,
            kind: Kind::Context.c_name(),
            handle: handle as usize,
        })
}

/// Runs `f` on the live context `handle` names (under its read lock: destroy waits for it).
pub(crate) fn with_context<R>(
    func: &'static str,
    arg: &'static str,
    handle: *const SkinContext,
    f: impl FnOnce(&Arc<ContextObj>, &Context) -> Result<R, CapiError>,
) -> Result<R, CapiError> {
    let obj = context_obj(func, arg, handle)?;
    let inner = obj.inner.read().unwrap_or_else(|e| e.into_inner());
    let ctx = inner.as_ref().ok_or(CapiError::InvalidHandle {
        func,
        arg,
        kind: Kind::Context.c_name(),
        handle: handle as usize,
    })?;
    f(&obj, ctx)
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
        let out = unsafe { args::out_slot(F, "out", out) }?;
        // SAFETY: the caller's contract for `desc`.
        let desc = unsafe { args::read(F, "desc", desc) }?;
        // SAFETY: the caller guarantees the strings are NULL or NUL-terminated.
        let app_name = unsafe { args::optional_str(F, "desc->app_name", desc.app_name) }?;
        // SAFETY: as above.
        let device_name = unsafe { args::optional_str(F, "desc->device_name", desc.device_name) }?;
        let validation = validation_from(desc.validation)?;
        let device = match (device_name.filter(|s| !s.is_empty()), desc.device_index) {
            (_, i) if i < -1 => {
                return Err(CapiError::invalid(
                    F,
                    "desc->device_index",
                    format!("= {i} must be -1 (not chosen by index) or >= 0"),
                ))
            }
            (None, -1) => DeviceSelector::Default,
            (Some(name), -1) => DeviceSelector::NameContains(name.to_string()),
            (None, i) => DeviceSelector::Index(i as usize),
            (Some(name), i) => {
                return Err(CapiError::invalid(
                    F,
                    "desc->device_index",
                    format!(
                        "= {i} and desc->device_name = {name:?} are both set; choose one \
                         (device_index = -1 or device_name = NULL)"
                    ),
                ))
            }
        };
        let ctx = Context::new(&ContextDesc {
            app_name: app_name.unwrap_or("skin").to_string(),
            validation,
            device,
        })
        .map_err(|source| CapiError::Vulkan { func: F, source })?;
        register(F, ctx, out)
    })
}

/// Checks an engine's instance, physical device, device and queue against what skin needs and
/// wraps them; the engine keeps ownership.
///
/// # Safety
/// `handles` is NULL or points to a valid struct whose handles are valid, belong together and
/// outlive the context, whose pointers are NULL or valid; `out` is NULL or valid for a pointer
/// write.
#[no_mangle]
pub unsafe extern "C" fn skin_context_create_external(
    handles: *const SkinExternalHandles,
    out: *mut *mut SkinContext,
) -> SkinStatus {
    const F: &str = "skin_context_create_external";
    guard(F, || {
        // SAFETY: the caller's contract for `out`.
        let out = unsafe { args::out_slot(F, "out", out) }?;
        // SAFETY: the caller's contract for `handles`.
        let h = unsafe { args::read(F, "handles", handles) }?;
        // SAFETY: the caller's contract for what the handles and pointers are.
        let ctx = unsafe { crate::external::create(&h) }?;
        register(F, ctx, out)
    })
}

/// Copies the context's device name (NUL-terminated) into `buf[..len]`.
///
/// # Safety
/// `ctx` is NULL or a handle; `buf` is NULL or valid for `len` byte writes.
#[no_mangle]
pub unsafe extern "C" fn skin_context_device_name(
    ctx: *const SkinContext,
    buf: *mut c_char,
    len: usize,
) -> SkinStatus {
    const F: &str = "skin_context_device_name";
    guard(F, || {
        with_context(F, "ctx", ctx, |_, ctx| {
            if buf.is_null() && len > 0 {
                return Err(CapiError::null(F, "buf"));
            }
            let name = &ctx.device_info().name;
            // SAFETY: `buf` is valid for `len` bytes (caller) or NULL with len == 0.
            if unsafe { args::write_c_string(name, buf, len) } {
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
    })
}

/// The context's counters: live device objects, allocations and blocking calls so far.
///
/// # Safety
/// `ctx` is NULL or a handle; `out` is NULL or a writable `skin_context_counters` whose
/// `struct_type` and `struct_size` are set.
#[no_mangle]
pub unsafe extern "C" fn skin_context_get_counters(
    ctx: *const SkinContext,
    out: *mut SkinContextCounters,
) -> SkinStatus {
    const F: &str = "skin_context_get_counters";
    guard(F, || {
        with_context(F, "ctx", ctx, |_, ctx| {
            if out.is_null() {
                return Err(CapiError::null(F, "out"));
            }
            let c = ctx.counters();
            let value = SkinContextCounters {
                live_objects: ctx.live_object_count() as u64,
                allocations: c.allocations,
                blocking_calls: c.blocking_calls(),
                slot_reuse_waits: c.waits(BlockingWait::SlotReuseFence),
                device_wait_idles: c.waits(BlockingWait::DeviceWaitIdle),
                queue_wait_idles: c.waits(BlockingWait::QueueWaitIdle),
                ..Default::default()
            };
            // SAFETY: the caller's contract for `out`.
            unsafe { args::write(F, "out", out, value) }
        })
    })
}

/// Destroys a context (NULL is a no-op). Refuses while renderers made on it are alive.
///
/// # Safety
/// `ctx` is NULL or a handle.
#[no_mangle]
pub unsafe extern "C" fn skin_context_destroy(ctx: *mut SkinContext) -> SkinStatus {
    const F: &str = "skin_context_destroy";
    guard(F, || {
        if ctx.is_null() {
            return Ok(());
        }
        let obj = context_obj(F, "ctx", ctx)?;
        // Waits for every call in progress on the context (they hold the read lock).
        let mut inner = obj.inner.write().unwrap_or_else(|e| e.into_inner());
        let count = obj.live_renderers.load(Ordering::Acquire);
        if count > 0 {
            return Err(CapiError::LiveRenderers { count });
        }
        let context = inner.take().ok_or(CapiError::InvalidHandle {
            func: F,
            arg: "ctx",
            kind: Kind::Context.c_name(),
            handle: ctx as usize,
        })?;
        handles::lock(&CONTEXTS).remove(ctx as usize);
        drop(inner);
        context
            .finish()
            .map_err(|source| CapiError::Teardown { source })
    })
}
