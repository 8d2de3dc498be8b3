//! What an entry point can fail with. Each error maps to one `skin_status`, and its message names
//! the function and the argument, field, file or key at fault (it becomes the thread's last error).

use skin_render::renderer::RenderError;
use skin_render::SceneError;
use skin_vk::VkError;

use crate::{
    SkinStatus, SKIN_ERROR_BUFFER_TOO_SMALL, SKIN_ERROR_CALL_ORDER, SKIN_ERROR_INVALID_ARGUMENT,
    SKIN_ERROR_INVALID_HANDLE, SKIN_ERROR_LIVE_RENDERERS, SKIN_ERROR_NULL_POINTER,
    SKIN_ERROR_PANIC, SKIN_ERROR_RENDER, SKIN_ERROR_SCENE, SKIN_ERROR_TEARDOWN,
    SKIN_ERROR_UNSUPPORTED, SKIN_ERROR_VULKAN,
};

#[derive(Debug, thiserror::Error)]
pub(crate) enum CapiError {
    #[error("{func}: argument `{arg}` is NULL")]
    Null { func: &'static str, arg: String },
    #[error("{func}: argument `{arg}` is not valid UTF-8: {source}")]
    NotUtf8 {
        func: &'static str,
        arg: String,
        #[source]
        source: std::str::Utf8Error,
    },
    #[error("{func}: argument `{arg}` {reason}")]
    Invalid {
        func: &'static str,
        arg: String,
        reason: String,
    },
    #[error(
        "{func}: argument `{arg}` = {handle:#x} is not a live {kind}: it was destroyed, or was \
         not made by this library's {kind}_create functions"
    )]
    InvalidHandle {
        func: &'static str,
        arg: &'static str,
        kind: &'static str,
        handle: usize,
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
    #[error(
        "{func}: the engine's Vulkan objects lack what skin needs: {}",
        missing.join("; ")
    )]
    Requirements {
        func: &'static str,
        missing: Vec<String>,
    },
    #[error("{func}: {source}")]
    Render {
        func: &'static str,
        #[source]
        source: RenderError,
    },
    #[error("{func}: {message}")]
    Order { func: &'static str, message: String },
    #[error("{func}: {message}")]
    Unsupported { func: &'static str, message: String },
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
    #[error(
        "{func}: an earlier call on this {kind} panicked, so its state is unknown: the only call \
         it still takes is {kind}_destroy"
    )]
    Poisoned {
        func: &'static str,
        kind: &'static str,
    },
}

impl CapiError {
    pub(crate) fn status(&self) -> SkinStatus {
        match self {
            CapiError::Null { .. } => SKIN_ERROR_NULL_POINTER,
            CapiError::NotUtf8 { .. } | CapiError::Invalid { .. } => SKIN_ERROR_INVALID_ARGUMENT,
            CapiError::InvalidHandle { .. } => SKIN_ERROR_INVALID_HANDLE,
            CapiError::Scene { .. } => SKIN_ERROR_SCENE,
            CapiError::Vulkan { .. } | CapiError::Requirements { .. } => SKIN_ERROR_VULKAN,
            CapiError::Render { source, .. } => render_status(source),
            CapiError::Order { .. } => SKIN_ERROR_CALL_ORDER,
            CapiError::Unsupported { .. } => SKIN_ERROR_UNSUPPORTED,
            CapiError::Internal { .. } => SKIN_ERROR_RENDER,
            CapiError::BufferTooSmall { .. } => SKIN_ERROR_BUFFER_TOO_SMALL,
            CapiError::LiveRenderers { .. } => SKIN_ERROR_LIVE_RENDERERS,
            CapiError::Teardown { .. } => SKIN_ERROR_TEARDOWN,
            CapiError::Panic { .. } | CapiError::Poisoned { .. } => SKIN_ERROR_PANIC,
        }
    }

    /// `Invalid` with the reason formatted by the caller.
    pub(crate) fn invalid(func: &'static str, arg: impl Into<String>, reason: String) -> Self {
        CapiError::Invalid {
            func,
            arg: arg.into(),
            reason,
        }
    }

    pub(crate) fn null(func: &'static str, arg: impl Into<String>) -> Self {
        CapiError::Null {
            func,
            arg: arg.into(),
        }
    }
}

/// The status of a renderer error: the caller's input (`INVALID_ARGUMENT`), the scene's data
/// (`SCENE`), the order of calls (`CALL_ORDER`), or the device (`RENDER`).
fn render_status(e: &RenderError) -> SkinStatus {
    use RenderError as E;
    match e {
        E::FrameOrder { .. } | E::FrameInFlight { .. } => SKIN_ERROR_CALL_ORDER,
        E::TooManyLights { .. }
        | E::TooManyGaussians { .. }
        | E::NotFinite { .. }
        | E::OutOfRange { .. }
        | E::InvalidCamera(_)
        | E::InvalidLight { .. }
        | E::VertexCount { .. }
        | E::FixedProfile(_)
        | E::UnsupportedTarget { .. }
        | E::FramesInFlight(_) => SKIN_ERROR_INVALID_ARGUMENT,
        E::Mesh(_) | E::Material(_) | E::Io(_) => SKIN_ERROR_SCENE,
        _ => SKIN_ERROR_RENDER,
    }
}
