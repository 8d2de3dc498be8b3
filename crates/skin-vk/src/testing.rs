//! Helpers for tests in this and other crates.

use std::sync::Once;

use crate::context::{Context, ContextDesc, DeviceSelector, Validation};

static XDG: Once = Once::new();

/// Point `XDG_RUNTIME_DIR` at a private folder if it is unset (silences loader/WSI noise).
pub fn ensure_xdg_runtime_dir() {
    XDG.call_once(|| {
        if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
            let dir = std::env::temp_dir().join(format!("skin-vk-xdg-{}", std::process::id()));
            let _ = std::fs::create_dir_all(&dir);
            #[cfg(unix)]
            {
                use std::os::unix::fs::PermissionsExt;
                let _ = std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700));
            }
            // Set once, before any Vulkan call in this process.
            std::env::set_var("XDG_RUNTIME_DIR", &dir);
        }
    });
}

/// A context with `Validation::Sync` on the default device (override with the environment
/// variable `SKIN_VK_DEVICE`: an index, or a substring of the device name). Panics with the
/// error's message if it cannot be created (tests must not run unvalidated).
pub fn test_context(name: &str) -> Context {
    ensure_xdg_runtime_dir();
    let device = match std::env::var("SKIN_VK_DEVICE") {
        Ok(s) if !s.is_empty() => match s.parse::<usize>() {
            Ok(i) => DeviceSelector::Index(i),
            Err(_) => DeviceSelector::NameContains(s),
        },
        _ => DeviceSelector::Default,
    };
    match Context::new(&ContextDesc {
        app_name: name.to_owned(),
        validation: Validation::Sync,
        device,
    }) {
        Ok(ctx) => ctx,
        Err(e) => panic!("test_context({name:?}): {e}"),
    }
}

/// [`Context::submit_and_wait`] whose fence wait fails with `failure` at once, without waiting:
/// the submitted work may still be pending on the GPU, as after a real failed wait. For tests
/// that an error path never destroys what the GPU may still use.
pub fn submit_and_wait_failing<R>(
    ctx: &Context,
    record: impl FnOnce(ash::vk::CommandBuffer) -> R,
    failure: ash::vk::Result,
) -> Result<R, crate::VkError> {
    ctx.submit_and_wait_with("submit_and_wait", record, |_, _| Err(failure))
}
