//! `skin-vk`: the device layer over `ash` 0.38 (contract: `docs/skin-vk-api.md`).
//!
//! * [`Context`]: instance + device (Vulkan 1.3 with `synchronization2`, `dynamicRendering` and
//!   `VK_KHR_push_descriptor`), or wrapped engine handles ([`Context::from_external`]).
//! * Validation ([`Validation::Sync`]: Khronos layer + synchronization validation). Every ERROR and
//!   WARNING message is captured; [`Context::finish`] fails if any was, or if any object made
//!   through the context is still alive (named by its debug name).
//! * Memory through `gpu-allocator`; images, buffers, samplers from descriptor values; staging
//!   upload and readback; pipelines with push descriptors; timestamp queries ([`GpuTimer`]).
//! * Device memory held to the device's heaps, live allocations and bytes
//!   ([`Context::memory_usage`]); fault injection for tests of error paths
//!   ([`Context::arm_faults`]: fail the Nth allocation, object creation or submission).
//! * Presenting to a window ([`Surface`], [`Swapchain`]), with the extensions it needs enabled
//!   through [`Context::with_extensions`].

pub use ash;
pub use ash::vk;
pub use gpu_allocator::MemoryLocation;

mod context;
mod counters;
mod error;
mod faults;
mod format;
mod frames;
mod memory;
mod pipeline;
mod present;
mod queue_lock;
mod resources;
mod state;
pub mod testing;
mod timer;
mod transfer;

pub use context::{
    Context, ContextDesc, DeviceInfo, DeviceMemory, DeviceSelector, ExternalHandles,
    ExtraExtensions, Ownership, Severity, Validation, ValidationMessage,
};
pub use counters::{BlockingWait, Counters};
pub use error::VkError;
pub use faults::{FaultKind, FaultLog, FaultPlan, FaultPoint};
pub use format::{format_texel_bytes, has_stencil, image_aspects, is_depth_format, view_aspect};
pub use frames::{FrameEnd, FrameRing};
pub use memory::{format_bytes, MemoryUsage};
pub use pipeline::{
    ComputePipelineDesc, DescriptorBinding, DescriptorKind, GraphicsPipelineDesc, Pipeline,
    PipelineCreation,
};
pub use present::{Acquired, Presented, Surface, Swapchain, SwapchainDesc, SwapchainImage};
pub use queue_lock::{shared_queue_lock, QueueLock};
pub use resources::{Buffer, BufferDesc, Image, ImageDesc, Sampler, SamplerDesc};
pub use state::ImageState;
pub use timer::GpuTimer;
pub use transfer::mip0_copy_region;

#[cfg(test)]
mod send_sync {
    fn assert_send_sync<T: Send + Sync>() {}
    #[test]
    fn context_and_resources_can_be_shared_across_threads() {
        assert_send_sync::<crate::Context>();
        assert_send_sync::<crate::Image>();
        assert_send_sync::<crate::Buffer>();
        assert_send_sync::<crate::Pipeline>();
    }
}
