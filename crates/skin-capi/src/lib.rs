//! skin-capi: the C ABI engines use to drive the skin renderer (`include/skin.h`, `README.md`).
//!
//! - Opaque handles (`skin_context`, `skin_renderer`) that are registry keys, not pointers
//!   ([`handles`]): a destroyed or foreign handle is an error, `SKIN_ERROR_INVALID_HANDLE`.
//! - `skin_status` codes and a thread-local last error naming the function and the argument,
//!   field, file or key at fault.
//! - No panic unwinds out: every entry point runs under [`std::panic::catch_unwind`]
//!   (`SKIN_ERROR_PANIC`). No Vulkan entry point is called before it was checked to exist
//!   ([`external`]), so no `ash` stub can abort the process either.
//! - Every pointer is checked (NULL, alignment), every tagged struct (type and size), every array
//!   length, before anything is read ([`args`]); nothing the caller passed is kept after a call.
//!
//! A context wraps [`skin_vk::Context`] (its own device, or the engine's handles); a renderer
//! wraps [`skin_render::renderer::Renderer`] and borrows its context, which therefore refuses to
//! be destroyed while renderers are alive. The entry points are in [`context_api`] (contexts),
//! [`renderer_api`] (renderers, scenes and per-frame state) and [`frame_api`] (frames).

use std::cell::RefCell;
use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::AtomicUsize;
use std::sync::{Arc, Mutex, RwLock};

use skin_render::renderer::Renderer;
use skin_vk::Context;

mod args;
mod context_api;
mod error;
mod external;
mod frame_api;
pub mod handles;
mod renderer_api;
mod scene_desc;
mod types;

pub use context_api::*;
pub use frame_api::*;
pub use renderer_api::*;
pub use types::*;

use error::CapiError;
use handles::{Kind, Registry};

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
pub const SKIN_ERROR_INVALID_HANDLE: SkinStatus = 10;
pub const SKIN_ERROR_CALL_ORDER: SkinStatus = 11;
pub const SKIN_ERROR_UNSUPPORTED: SkinStatus = 12;

/// Every status with its name in `skin.h` (the tests check the header against this table).
pub const STATUS_NAMES: [(SkinStatus, &str); 13] = [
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
    (SKIN_ERROR_INVALID_HANDLE, "SKIN_ERROR_INVALID_HANDLE"),
    (SKIN_ERROR_CALL_ORDER, "SKIN_ERROR_CALL_ORDER"),
    (SKIN_ERROR_UNSUPPORTED, "SKIN_ERROR_UNSUPPORTED"),
];

/// `skin_context_desc.validation` values.
pub const SKIN_VALIDATION_OFF: u32 = 0;
pub const SKIN_VALIDATION_ON: u32 = 1;
pub const SKIN_VALIDATION_SYNC: u32 = 2;

/// Bumped whenever a struct layout or a signature in `skin.h` changes incompatibly.
pub const SKIN_ABI_VERSION: u32 = 2;

/// `skin_context`: never dereferenced; the pointer's value is a registry key ([`handles`]).
pub struct SkinContext {
    _opaque: [u8; 0],
}

/// `skin_renderer`: as [`SkinContext`].
pub struct SkinRenderer {
    _opaque: [u8; 0],
}

/// A live context: the device layer (taken out at destroy) and the renderers that borrow it.
pub(crate) struct ContextObj {
    /// Read-locked by every call that uses the device; write-locked by destroy, which therefore
    /// waits for calls in progress.
    pub(crate) inner: RwLock<Option<Context>>,
    pub(crate) live_renderers: AtomicUsize,
}

/// A live renderer and the context it was made on.
pub(crate) struct RendererObj {
    pub(crate) ctx: Arc<ContextObj>,
    /// Locked by every call on the renderer (so calls on one renderer never overlap); `None`
    /// once destroyed.
    pub(crate) inner: Mutex<Option<Renderer>>,
}

pub(crate) static CONTEXTS: Mutex<Registry<ContextObj>> = Mutex::new(Registry::new(Kind::Context));
pub(crate) static RENDERERS: Mutex<Registry<RendererObj>> =
    Mutex::new(Registry::new(Kind::Renderer));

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
pub(crate) fn guard(
    func: &'static str,
    body: impl FnOnce() -> Result<(), CapiError>,
) -> SkinStatus {
    // AssertUnwindSafe: a renderer whose call panicked is marked (its mutex is poisoned) and
    // refuses every call but destroy; the registries are consistent after any panic.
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

#[cfg(test)]
thread_local! {
    /// Test-only fault injection: the entry point named here panics at its fault point.
    pub(crate) static PANIC_AT: RefCell<Option<&'static str>> = const { RefCell::new(None) };
}

/// Panics if a test asked for a panic at `point` (compiled out of the library).
pub(crate) fn fault_point(_point: &'static str) {
    #[cfg(test)]
    if PANIC_AT.with(|p| *p.borrow() == Some(_point)) {
        panic!("injected panic at {_point}");
    }
}

/// The ABI version this library was built with (`SKIN_ABI_VERSION` in the header it came with).
#[no_mangle]
pub extern "C" fn skin_abi_version() -> u32 {
    SKIN_ABI_VERSION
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
                unsafe { args::write_c_string(&message, buf, len) };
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
            c"SKIN_ERROR_INVALID_ARGUMENT: an argument or struct field is out of range, misaligned, mistyped or not UTF-8"
        }
        SKIN_ERROR_SCENE => {
            c"SKIN_ERROR_SCENE: the scene (file, text, mesh, material or texture) is invalid"
        }
        SKIN_ERROR_VULKAN => {
            c"SKIN_ERROR_VULKAN: Vulkan setup failed or the device lacks what skin needs"
        }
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
        SKIN_ERROR_INVALID_HANDLE => {
            c"SKIN_ERROR_INVALID_HANDLE: the handle was destroyed or is not this library's"
        }
        SKIN_ERROR_CALL_ORDER => {
            c"SKIN_ERROR_CALL_ORDER: calls in the wrong order (frame indices, frames in flight)"
        }
        SKIN_ERROR_UNSUPPORTED => {
            c"SKIN_ERROR_UNSUPPORTED: valid, but not supported by skin or the device (e.g. a target format)"
        }
        _ => c"unknown skin_status",
    };
    s.as_ptr()
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn last_error() -> String {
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
}
