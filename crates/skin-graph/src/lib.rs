//! skin-graph: a render graph over `skin-vk`.
//!
//! Passes declare what they read and write through typed, versioned handles
//! ([`Handle<Image>`], [`Handle<Buffer>`]); a write needs `&mut` to the handle and moves it to a
//! new version. [`compile`] is pure logic (no Vulkan calls): cull, order, first/last use, usage
//! inference, aliasing of transient images with disjoint lifetimes, one barrier batch per pass. [`GraphCache`] reuses a plan while the structure is
//! unchanged. [`RenderGraph`] adds record closures and imported `skin_vk` resources to the
//! device-free [`GraphDecl`]; [`execute`] records a compiled graph (one `vkCmdPipelineBarrier2`
//! per pass) with transients from a [`TransientPool`]. See `docs/render-graph.md`.

mod access;
mod alias;
mod cache;
mod compile;
mod decl;
mod dump;
mod error;
mod exec;
mod handle;
mod pool;

pub use access::{
    Access, BufferRead, BufferState, BufferWrite, ImageRead, ImageWrite, WRITE_ACCESSES,
};
pub use alias::{image_bytes, PhysicalImage};
pub use ash::vk;
pub use cache::GraphCache;
pub use compile::{
    compile, BarrierBatch, BufferBarrier, CulledPass, FinalState, ImageBarrier, Plan, PlannedKind,
    PlannedPass, PlannedResource, PlannedUse,
};
pub use decl::{BufferInfo, ColorLoad, DepthLoad, GraphDecl, ImageInfo, LoadKind, PassDecl};
pub use error::GraphError;
pub use exec::{
    execute, CompiledGraph, ExecError, PassBuilder, PassContext, RecordFn, RenderGraph,
};
pub use handle::{Buffer, Handle, Image, ResourceKind};
pub use pool::TransientPool;
/// The one image state of the device layer and the graph (imports, exports, readbacks).
pub use skin_vk::ImageState;

#[cfg(test)]
mod tests;
