use ash::vk;

use crate::context::ValidationMessage;
use crate::memory::format_bytes;

/// Errors from the device layer. Messages name the object, parameter or layer involved.
#[derive(Debug, thiserror::Error)]
pub enum VkError {
    #[error("cannot load the Vulkan loader (libvulkan.so.1): {0}")]
    Loader(#[from] ash::LoadingError),
    #[error("Vulkan 1.3 is required but the loader/instance only supports {0}")]
    InstanceTooOld(String),
    #[error(
        "validation was requested but the layer {layer} is not installed \
         (install the Khronos validation layer, e.g. `apt install vulkan-validationlayers`)"
    )]
    LayerMissing { layer: &'static str },
    #[error("instance extension {0} is not available")]
    InstanceExtensionMissing(&'static str),
    #[error("{scope} extension {name} is not available")]
    ExtensionMissing { scope: &'static str, name: String },
    #[error("no suitable Vulkan device for selector {selector}: {reasons}")]
    NoSuitableDevice { selector: String, reasons: String },
    #[error("{call} failed: {result:?} ({result})")]
    Vk {
        call: &'static str,
        result: vk::Result,
    },
    #[error("{call} for {object:?} failed: {result:?} ({result})")]
    Call {
        call: &'static str,
        /// The debug name of the object being created, or of the work submitted.
        object: String,
        result: vk::Result,
    },
    #[error("GPU memory allocation for {name:?} failed: {source}")]
    Alloc {
        name: String,
        #[source]
        source: gpu_allocator::AllocationError,
    },
    #[error(
        "GPU memory allocation for {name:?} failed: out of device memory: {} asked, {} of the \
         device's {} in use",
        format_bytes(*size),
        format_bytes(*in_use),
        format_bytes(*heap)
    )]
    DeviceMemoryFull {
        name: String,
        size: u64,
        /// Bytes of live allocations before this one.
        in_use: u64,
        /// The device's memory (the sum of its heaps).
        heap: u64,
    },
    #[error("invalid parameter {param}: {reason}")]
    InvalidParameter { param: &'static str, reason: String },
    #[error("{what} {name:?}: format {format:?} is not supported ({reason})")]
    UnsupportedFormat {
        what: &'static str,
        name: String,
        format: vk::Format,
        reason: String,
    },
    #[error("the device's queue family has no timestamp support (timestampValidBits = 0)")]
    TimestampsUnsupported,
    #[error("{}", finish_message(leaked, messages))]
    Finish {
        /// `"<kind> <debug name>"` of each object still alive at `finish`.
        leaked: Vec<String>,
        /// Validation errors and warnings captured during the context's life.
        messages: Vec<ValidationMessage>,
    },
}

fn finish_message(leaked: &[String], messages: &[ValidationMessage]) -> String {
    let mut s = String::from("context finish failed:");
    if !leaked.is_empty() {
        s += &format!(" {} leaked object(s): {}", leaked.len(), leaked.join(", "));
        if !messages.is_empty() {
            s += ";";
        }
    }
    if !messages.is_empty() {
        s += &format!(" {} validation message(s):", messages.len());
        for m in messages {
            s += &format!("\n  {m}");
        }
    }
    s
}

/// Attach the name of the failing call (and of the object it was creating) to a `vk::Result`.
pub(crate) trait VkResultExt<T> {
    fn call(self, call: &'static str) -> Result<T, VkError>;
    fn for_object(self, call: &'static str, object: &str) -> Result<T, VkError>;
}

impl<T> VkResultExt<T> for Result<T, vk::Result> {
    fn call(self, call: &'static str) -> Result<T, VkError> {
        self.map_err(|result| VkError::Vk { call, result })
    }
    fn for_object(self, call: &'static str, object: &str) -> Result<T, VkError> {
        self.map_err(|result| VkError::Call {
            call,
            object: object.to_owned(),
            result,
        })
    }
}
