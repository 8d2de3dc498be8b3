//! Frames in flight: what each of the renderer's `frames_in_flight` slots owns (uniforms, vertex
//! buffer, transient images, timestamp queries and the [`FrameEnd`] marker), which slot a frame
//! uses (`frame % frames_in_flight`) and the check that the slot's previous frame has finished on
//! the GPU before it is reused. A frame's last commands copy its timestamps to host memory and set
//! an event; the check reads that event (`vkGetEventStatus`, never blocking), and the copied
//! timestamps are the per-pass GPU times of the last completed frame. Device objects replaced
//! while frames may still use them (textures, the readback image) are destroyed once those frames
//! are known to have finished.

use skin_graph::TransientPool;
use skin_shaders::interface::{FrameUniforms, Pod, ScreenUniforms};
use skin_vk::{vk, Buffer, BufferDesc, Context, FrameEnd, GpuTimer, Image, MemoryLocation};

use crate::mesh::{Mesh, Vertex};
use crate::renderer::RenderError;

/// Timestamp scopes per frame: one for the frame plus one per pass (at most 4 lights, 8
/// Gaussians and the dump copies need about 45).
const TIMER_SCOPES: u32 = 64;
/// Name of the scope around a whole frame.
pub(crate) const FRAME_SCOPE: &str = "frame";

/// GPU times of one completed frame, from its timestamp queries.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameTimings {
    /// The frame index it was recorded with.
    pub frame: u64,
    /// From the frame's first command to its last, ms.
    pub gpu_ms: f64,
    /// `(pass, ms)` in execution order.
    pub passes: Vec<(String, f64)>,
}

/// The device objects one frame in flight uses.
pub(crate) struct FrameSlot {
    pub uniforms: Buffer,
    /// The screen method's block (`screen.glsl`), written every frame like `uniforms`.
    pub screen_uniforms: Buffer,
    pub vertices: Buffer,
    /// [`crate::frame_state::FrameState::mesh_generation`] of the vertices in `vertices`.
    mesh_generation: u64,
    pub pool: TransientPool,
    pub timer: GpuTimer,
    /// Set by the GPU when the slot's last frame finished; holds its timestamps.
    end: FrameEnd,
    /// The frame recorded into this slot whose completion has not been seen yet.
    pending: Option<u64>,
}

impl FrameSlot {
    fn new(ctx: &Context, index: usize, vertex_count: usize) -> Result<FrameSlot, RenderError> {
        let buffer = |name: String, size: usize, usage| BufferDesc {
            name,
            size: size as u64,
            usage,
            location: MemoryLocation::CpuToGpu,
        };
        let uniforms = ctx.create_buffer(&buffer(
            format!("frame-uniforms {index}"),
            std::mem::size_of::<FrameUniforms>(),
            vk::BufferUsageFlags::UNIFORM_BUFFER,
        ))?;
        let screen_uniforms = ctx.create_buffer(&buffer(
            format!("screen-uniforms {index}"),
            std::mem::size_of::<ScreenUniforms>(),
            vk::BufferUsageFlags::UNIFORM_BUFFER,
        ));
        let screen_uniforms = match screen_uniforms {
            Ok(b) => b,
            Err(e) => {
                ctx.destroy_buffer(uniforms);
                return Err(e.into());
            }
        };
        let vertices = ctx.create_buffer(&buffer(
            format!("vertices {index}"),
            vertex_count * std::mem::size_of::<Vertex>(),
            vk::BufferUsageFlags::VERTEX_BUFFER,
        ));
        let vertices = match vertices {
            Ok(v) => v,
            Err(e) => {
                ctx.destroy_buffer(uniforms);
                ctx.destroy_buffer(screen_uniforms);
                return Err(e.into());
            }
        };
        let timer = GpuTimer::new(ctx, TIMER_SCOPES).and_then(|timer| {
            match FrameEnd::new(ctx, &format!("frame slot {index}"), timer.query_capacity()) {
                Ok(end) => Ok((timer, end)),
                Err(e) => {
                    timer.destroy(ctx);
                    Err(e)
                }
            }
        });
        match timer {
            Ok((timer, end)) => Ok(FrameSlot {
                uniforms,
                screen_uniforms,
                vertices,
                mesh_generation: 0,
                pool: TransientPool::new(),
                timer,
                end,
                pending: None,
            }),
            Err(e) => {
                ctx.destroy_buffer(uniforms);
                ctx.destroy_buffer(screen_uniforms);
                ctx.destroy_buffer(vertices);
                Err(e.into())
            }
        }
    }

    /// Write the frame's uniforms, and the vertices when the mesh changed since this slot last
    /// held them. The slot's previous frame must have finished (see [`FrameSlots::claim`]).
    pub fn write(
        &mut self,
        uniforms: &FrameUniforms,
        screen: &ScreenUniforms,
        mesh: &Mesh,
        generation: u64,
    ) {
        mapped(&mut self.uniforms).copy_from_slice(uniforms.as_bytes());
        mapped(&mut self.screen_uniforms).copy_from_slice(screen.as_bytes());
        if self.mesh_generation != generation {
            let bytes = Vertex::slice_as_bytes(&mesh.vertices());
            mapped(&mut self.vertices)[..bytes.len()].copy_from_slice(&bytes);
            self.mesh_generation = generation;
        }
    }

    /// The frame's first commands: unset the end marker (from the host: the slot's previous
    /// frame has finished or was discarded), reset the timer and open the frame's scope.
    pub fn begin_frame(
        &mut self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
    ) -> Result<(), RenderError> {
        self.end.reset(ctx)?;
        self.timer.reset(ctx, cmd);
        self.timer.begin(ctx, cmd, FRAME_SCOPE);
        Ok(())
    }

    /// The frame's last commands: close its scope, copy the timestamps out, set the marker.
    pub fn end_frame(&mut self, ctx: &Context, cmd: vk::CommandBuffer) {
        self.timer.end(ctx, cmd);
        self.end.record(ctx, cmd, &self.timer);
    }

    fn destroy(self, ctx: &Context) {
        ctx.destroy_buffer(self.uniforms);
        ctx.destroy_buffer(self.screen_uniforms);
        ctx.destroy_buffer(self.vertices);
        self.pool.destroy(ctx);
        self.timer.destroy(ctx);
        self.end.destroy(ctx);
    }
}

fn mapped(buffer: &mut Buffer) -> &mut [u8] {
    buffer
        .mapped_slice_mut()
        .expect("CpuToGpu buffers are persistently mapped")
}

/// The slots and what is known about the frames recorded into them.
pub(crate) struct FrameSlots {
    slots: Vec<FrameSlot>,
    /// The last frame index recorded (frame indices must increase).
    last_recorded: Option<u64>,
    /// Every frame up to this one has finished on the GPU.
    completed: Option<u64>,
    last_timings: Option<FrameTimings>,
    /// Objects to destroy once the frame they are tagged with has finished.
    retired: Vec<(u64, Image)>,
}

impl FrameSlots {
    /// `count` slots for a mesh of `vertex_count` vertices; on failure destroys those made.
    pub fn new(ctx: &Context, count: usize, vertex_count: usize) -> Result<Self, RenderError> {
        let mut slots = FrameSlots {
            slots: Vec::with_capacity(count),
            last_recorded: None,
            completed: None,
            last_timings: None,
            retired: Vec::new(),
        };
        for i in 0..count {
            match FrameSlot::new(ctx, i, vertex_count) {
                Ok(s) => slots.slots.push(s),
                Err(e) => {
                    slots.destroy(ctx);
                    return Err(e);
                }
            }
        }
        Ok(slots)
    }

    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// The slot a frame index uses.
    pub fn slot_of(&self, frame: u64) -> usize {
        (frame % self.slots.len() as u64) as usize
    }

    pub fn last_recorded(&self) -> Option<u64> {
        self.last_recorded
    }

    /// The index after the last recorded one (0 at first).
    pub fn next_frame(&self) -> u64 {
        self.last_recorded.map_or(0, |f| f + 1)
    }

    pub fn last_timings(&self) -> Option<&FrameTimings> {
        self.last_timings.as_ref()
    }

    pub fn get_mut(&mut self, slot: usize) -> &mut FrameSlot {
        &mut self.slots[slot]
    }

    /// The slot for recording `frame`: checks that frame indices increase and that the slot's
    /// previous frame has finished (collecting its timings).
    pub fn claim(&mut self, ctx: &Context, frame: u64) -> Result<usize, RenderError> {
        if let Some(last) = self.last_recorded {
            if frame <= last {
                return Err(RenderError::FrameOrder { frame, last });
            }
        }
        let slot = self.slot_of(frame);
        if let Some(pending) = self.slots[slot].pending {
            if !self.collect(ctx, slot)? {
                return Err(RenderError::FrameInFlight {
                    frame,
                    slot,
                    pending,
                    frames_in_flight: self.slots.len(),
                });
            }
        }
        Ok(slot)
    }

    /// `frame` was recorded into `slot` (its commands end with the slot's timer scopes).
    pub fn recorded(&mut self, slot: usize, frame: u64) {
        self.slots[slot].pending = Some(frame);
        self.last_recorded = Some(frame);
    }

    /// If the slot's pending frame has finished, take its timings and return true (also when
    /// nothing is pending); false while it runs. Never blocks.
    pub fn collect(&mut self, ctx: &Context, slot: usize) -> Result<bool, RenderError> {
        let s = &mut self.slots[slot];
        let Some(frame) = s.pending else {
            return Ok(true);
        };
        if !s.end.is_done(ctx)? {
            return Ok(false);
        }
        let scopes = s.end.timings(ctx, &s.timer);
        s.pending = None;
        let gpu_ms = scopes
            .iter()
            .find(|(n, _)| n == FRAME_SCOPE)
            .map_or(0.0, |(_, ms)| *ms);
        let passes = scopes.into_iter().filter(|(n, _)| n != FRAME_SCOPE);
        if self.last_timings.as_ref().is_none_or(|t| t.frame < frame) {
            self.last_timings = Some(FrameTimings {
                frame,
                gpu_ms,
                passes: passes.collect(),
            });
        }
        // Frames run in submission order, so every frame up to this one has finished.
        self.completed = Some(self.completed.map_or(frame, |c| c.max(frame)));
        self.destroy_retired(ctx);
        Ok(true)
    }

    /// Collect every slot whose frame has finished; returns the newest completed frame.
    pub fn poll(&mut self, ctx: &Context) -> Result<Option<u64>, RenderError> {
        for slot in 0..self.slots.len() {
            self.collect(ctx, slot)?;
        }
        Ok(self.completed)
    }

    /// The newest frame seen to have finished (every earlier one submitted has too), as of the
    /// last collect; without polling.
    pub fn completed(&self) -> Option<u64> {
        self.completed
    }

    /// The oldest frame recorded whose completion has not been seen (call [`FrameSlots::poll`]
    /// first to see the latest).
    pub fn oldest_pending(&self) -> Option<u64> {
        self.slots.iter().filter_map(|s| s.pending).min()
    }

    /// Forget a frame that was recorded but will never be submitted.
    pub fn discard(&mut self, frame: u64) -> bool {
        let slot = self.slot_of(frame);
        let s = &mut self.slots[slot];
        if s.pending == Some(frame) {
            s.pending = None;
            true
        } else {
            false
        }
    }

    /// Destroy `image` once every frame recorded so far has finished (now, if none is pending).
    pub fn retire(&mut self, ctx: &Context, image: Image) {
        let in_flight = self.slots.iter().any(|s| s.pending.is_some());
        match self.last_recorded {
            Some(last) if in_flight => self.retired.push((last, image)),
            _ => ctx.destroy_image(image),
        }
    }

    fn destroy_retired(&mut self, ctx: &Context) {
        let Some(done) = self.completed else { return };
        if self.retired.is_empty() {
            return;
        }
        let (ready, keep): (Vec<_>, Vec<_>) = self
            .retired
            .drain(..)
            .partition(|(frame, _)| *frame <= done);
        self.retired = keep;
        for (_, image) in ready {
            ctx.destroy_image(image);
        }
    }

    /// Destroy everything. The GPU must have finished every recorded frame.
    pub fn destroy(self, ctx: &Context) {
        for s in self.slots {
            s.destroy(ctx);
        }
        for (_, image) in self.retired {
            ctx.destroy_image(image);
        }
    }
}
