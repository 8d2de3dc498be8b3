//! The transient pool: images and buffers kept across frames, so that a steady-state frame
//! allocates nothing, and destroyed once no frame has used them for a while, so that a graph
//! that changes (a size, a toggled debug pass) does not keep every old set alive.

use std::collections::HashMap;

use ash::vk;
use skin_vk::{Context, MemoryLocation};

use crate::decl::{BufferInfo, ImageInfo};
use crate::exec::ExecError;

#[derive(Clone, Debug, PartialEq, Eq, Hash)]
struct ImageKey {
    width: u32,
    height: u32,
    format: vk::Format,
    mip_levels: u32,
    usage: vk::ImageUsageFlags,
}

impl ImageKey {
    fn of(d: &skin_vk::ImageDesc) -> Self {
        ImageKey {
            width: d.width,
            height: d.height,
            format: d.format,
            mip_levels: d.mip_levels,
            usage: d.usage,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Eq, Hash)]
struct BufferKey {
    size: u64,
    usage: vk::BufferUsageFlags,
}

/// A free pooled object and the execution that last used it.
struct Pooled<T> {
    item: T,
    last_used: u64,
}

/// A transient taken from the pool for one execution.
pub(crate) enum Transient {
    Image(skin_vk::Image),
    Buffer(skin_vk::Buffer),
}

/// Transient images and buffers kept across frames, keyed by description + inferred usage, so
/// a steady-state frame allocates nothing.
///
/// **Eviction**: at the end of each [`crate::execute`], whatever no execution used in the last
/// [`TransientPool::max_unused_frames`] executions (default
/// [`TransientPool::DEFAULT_MAX_UNUSED_FRAMES`]) is destroyed. A graph alternating between a
/// few shapes keeps them all; a changed size frees the old set a few frames later.
///
/// **GPU lifetime**: images are free again when `execute` returns, so the next execution's
/// GPU work must start after this one's finished, and by the time `execute` is called the
/// executions whose transients it may destroy must have finished: wait for each frame's
/// fence before the next execution with this pool, or keep one pool per frame in flight.
/// Destroy with [`TransientPool::destroy`].
pub struct TransientPool {
    images: HashMap<ImageKey, Vec<Pooled<skin_vk::Image>>>,
    buffers: HashMap<BufferKey, Vec<Pooled<skin_vk::Buffer>>>,
    created: u64,
    destroyed: u64,
    /// Executions begun so far.
    frame: u64,
    max_unused_frames: u64,
}

impl Default for TransientPool {
    fn default() -> Self {
        Self::new()
    }
}

impl TransientPool {
    /// Pooled objects unused for this many consecutive executions are destroyed. Three keeps
    /// a graph alternating between two or three shapes (e.g. a debug dump every other frame)
    /// free of re-creation.
    pub const DEFAULT_MAX_UNUSED_FRAMES: u64 = 3;

    pub fn new() -> Self {
        Self::with_max_unused_frames(Self::DEFAULT_MAX_UNUSED_FRAMES)
    }

    /// A pool that destroys what went unused for `frames` consecutive executions (at least 1:
    /// whatever the execution that just ended did not use).
    pub fn with_max_unused_frames(frames: u64) -> Self {
        TransientPool {
            images: HashMap::new(),
            buffers: HashMap::new(),
            created: 0,
            destroyed: 0,
            frame: 0,
            max_unused_frames: frames.max(1),
        }
    }

    pub fn max_unused_frames(&self) -> u64 {
        self.max_unused_frames
    }

    /// Images and buffers created by this pool so far.
    pub fn created(&self) -> u64 {
        self.created
    }

    /// Images and buffers evicted (destroyed) by this pool so far.
    pub fn destroyed(&self) -> u64 {
        self.destroyed
    }

    /// Images and buffers held (all free between executions).
    pub fn len(&self) -> usize {
        self.images.values().map(Vec::len).sum::<usize>()
            + self.buffers.values().map(Vec::len).sum::<usize>()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Start an execution: what it takes or gives back is marked as used by it.
    pub(crate) fn begin_frame(&mut self) {
        self.frame += 1;
    }

    pub(crate) fn take_image(
        &mut self,
        ctx: &Context,
        info: &ImageInfo,
        usage: vk::ImageUsageFlags,
    ) -> Result<skin_vk::Image, ExecError> {
        let desc = skin_vk::ImageDesc {
            name: info.name.clone(),
            width: info.width,
            height: info.height,
            format: info.format,
            usage,
            mip_levels: info.mip_levels,
        };
        if let Some(p) = self.images.get_mut(&ImageKey::of(&desc)).and_then(Vec::pop) {
            return Ok(p.item);
        }
        self.created += 1;
        ctx.create_image(&desc)
            .map_err(|source| ExecError::Transient {
                resource: info.name.clone(),
                source,
            })
    }

    pub(crate) fn take_buffer(
        &mut self,
        ctx: &Context,
        info: &BufferInfo,
        usage: vk::BufferUsageFlags,
    ) -> Result<skin_vk::Buffer, ExecError> {
        let key = BufferKey {
            size: info.size,
            usage,
        };
        if let Some(p) = self.buffers.get_mut(&key).and_then(Vec::pop) {
            return Ok(p.item);
        }
        let desc = skin_vk::BufferDesc {
            name: info.name.clone(),
            size: info.size,
            usage,
            location: MemoryLocation::GpuOnly,
        };
        self.created += 1;
        ctx.create_buffer(&desc)
            .map_err(|source| ExecError::Transient {
                resource: info.name.clone(),
                source,
            })
    }

    pub(crate) fn give_back(&mut self, t: Transient) {
        let last_used = self.frame;
        match t {
            Transient::Image(item) => {
                let key = ImageKey::of(&item.desc);
                self.images
                    .entry(key)
                    .or_default()
                    .push(Pooled { item, last_used });
            }
            Transient::Buffer(item) => {
                let key = BufferKey {
                    size: item.desc.size,
                    usage: item.desc.usage,
                };
                self.buffers
                    .entry(key)
                    .or_default()
                    .push(Pooled { item, last_used });
            }
        }
    }

    /// Destroy a transient no GPU work has used (created by an execution that failed before
    /// recording).
    pub(crate) fn destroy_unused(&mut self, ctx: &Context, t: Transient) {
        match t {
            Transient::Image(i) => ctx.destroy_image(i),
            Transient::Buffer(b) => ctx.destroy_buffer(b),
        }
        self.destroyed += 1;
    }

    /// Destroy what the last `max_unused_frames` executions did not use. Called at the end of
    /// `execute`: those objects were last used by earlier executions, finished by the
    /// pool's contract. Allocates nothing (empty keys keep their vectors for the next use).
    pub(crate) fn evict_unused(&mut self, ctx: &Context) {
        let (frame, keep) = (self.frame, self.max_unused_frames);
        let stale = |last_used: u64| frame - last_used >= keep;
        let mut destroyed = 0;
        for list in self.images.values_mut() {
            while let Some(i) = list.iter().position(|p| stale(p.last_used)) {
                ctx.destroy_image(list.swap_remove(i).item);
                destroyed += 1;
            }
        }
        for list in self.buffers.values_mut() {
            while let Some(i) = list.iter().position(|p| stale(p.last_used)) {
                ctx.destroy_buffer(list.swap_remove(i).item);
                destroyed += 1;
            }
        }
        self.destroyed += destroyed;
    }

    /// Destroy everything held. The GPU must be done with it.
    pub fn destroy(self, ctx: &Context) {
        for p in self.images.into_values().flatten() {
            ctx.destroy_image(p.item);
        }
        for p in self.buffers.into_values().flatten() {
            ctx.destroy_buffer(p.item);
        }
    }
}
