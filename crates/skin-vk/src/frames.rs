//! Frames in flight.
//!
//! - [`FrameRing`]: frames submitted on the context's queue, one command pool, command buffer
//!   and fence per slot. Slot `i` is reused only after the fence of its previous submission
//!   signalled ([`BlockingWait::SlotReuseFence`] when the CPU had to wait for it), so with `n`
//!   slots the CPU records frame `f` while the GPU may still run frames `f - n + 1 ..= f - 1`.
//! - [`FrameEnd`]: the last commands of a frame recorded into any command buffer (an engine's
//!   included): its timestamps copied to host memory, then an event set, so the CPU can tell
//!   without waiting whether the frame has finished and read its GPU times.

use ash::vk;
use gpu_allocator::MemoryLocation;

use crate::context::{Context, ObjectKind};
use crate::counters::BlockingWait;
use crate::error::{VkError, VkResultExt};
use crate::faults::FaultKind;
use crate::resources::{Buffer, BufferDesc};
use crate::timer::GpuTimer;

/// The end of a frame: where its [`GpuTimer`]'s results land and the event that says it finished.
/// Per frame: [`FrameEnd::reset`] before recording (the previous frame it marked has finished or
/// was never submitted), the frame's commands, [`FrameEnd::record`] last; later
/// [`FrameEnd::is_done`] (never blocks) and, once done, [`FrameEnd::timings`].
pub struct FrameEnd {
    event: vk::Event,
    /// 64-bit ticks, one per query of the timer (host-visible, persistently mapped).
    results: Buffer,
}

impl FrameEnd {
    /// For frames timed by a timer of `query_capacity` queries ([`GpuTimer::query_capacity`]).
    pub fn new(ctx: &Context, name: &str, query_capacity: u32) -> Result<FrameEnd, VkError> {
        let results = ctx.create_buffer(&BufferDesc {
            name: format!("{name} timestamps"),
            size: u64::from(query_capacity.max(1)) * 8,
            usage: vk::BufferUsageFlags::TRANSFER_DST,
            location: MemoryLocation::GpuToCpu,
        })?;
        let event_name = format!("{name} done");
        let event = ctx.create("vkCreateEvent", &event_name, || {
            // SAFETY: a default (unsignalled, host-visible state) event on the live device.
            unsafe {
                ctx.device()
                    .create_event(&vk::EventCreateInfo::default(), None)
            }
        });
        match event {
            Ok(event) => {
                ctx.track(ObjectKind::Event, event, &event_name);
                Ok(FrameEnd { event, results })
            }
            Err(e) => {
                ctx.destroy_buffer(results);
                Err(e)
            }
        }
    }

    /// Unset the event from the host. The GPU must not have a pending set of it: the frame it
    /// marked finished ([`FrameEnd::is_done`]) or was never submitted.
    pub fn reset(&self, ctx: &Context) -> Result<(), VkError> {
        // SAFETY: no pending command uses the event (caller's contract).
        unsafe { ctx.device().reset_event(self.event) }.call("vkResetEvent")
    }

    /// The frame's last commands (outside a render pass, after the timer's last scope closed):
    /// copy the timer's results here, make them visible to the host, then set the event once
    /// every earlier command of the frame has completed.
    pub fn record(&self, ctx: &Context, cmd: vk::CommandBuffer, timer: &GpuTimer) {
        timer.copy_results(ctx, cmd, &self.results);
        let to_host = [vk::BufferMemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::COPY)
            .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::HOST)
            .dst_access_mask(vk::AccessFlags2::HOST_READ)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .buffer(self.results.raw)
            .size(vk::WHOLE_SIZE)];
        let done = [vk::MemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)
            .dst_stage_mask(vk::PipelineStageFlags2::HOST)];
        let d = ctx.device();
        // SAFETY: `cmd` is recording outside a render pass; the buffer and event are live; the
        // event was reset from the host before this frame was recorded.
        unsafe {
            d.cmd_pipeline_barrier2(
                cmd,
                &vk::DependencyInfo::default().buffer_memory_barriers(&to_host),
            );
            d.cmd_set_event2(
                cmd,
                self.event,
                &vk::DependencyInfo::default().memory_barriers(&done),
            );
        }
    }

    /// Whether the marked frame has finished (`vkGetEventStatus`: never blocks).
    pub fn is_done(&self, ctx: &Context) -> Result<bool, VkError> {
        // SAFETY: a status query of a live event.
        match unsafe { ctx.device().get_event_status(self.event) } {
            Ok(set) => Ok(set),
            Err(result) => Err(VkError::Vk {
                call: "vkGetEventStatus",
                result,
            }),
        }
    }

    /// The marked frame's GPU times (after [`FrameEnd::is_done`] said so), from `timer`, which
    /// still holds that frame's scopes.
    pub fn timings(&self, ctx: &Context, timer: &GpuTimer) -> Vec<(String, f64)> {
        let ticks: Vec<u64> = self
            .results
            .mapped_slice()
            .unwrap_or_default()
            .chunks_exact(8)
            .map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")))
            .collect();
        timer.timings_from(ctx, &ticks)
    }

    pub fn destroy(self, ctx: &Context) {
        ctx.untrack(ObjectKind::Event, self.event);
        // SAFETY: no pending GPU use (caller's contract).
        unsafe { ctx.device().destroy_event(self.event, None) };
        ctx.destroy_buffer(self.results);
    }
}

struct Slot {
    /// `{ring name} slot {i}`: names its objects and its submission's errors.
    name: String,
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    /// Signalled by the slot's last submission; created signalled.
    fence: vk::Fence,
    /// Between `begin` and `submit`.
    recording: bool,
}

/// Command buffers and fences for `len()` frames in flight.
pub struct FrameRing {
    slots: Vec<Slot>,
}

impl FrameRing {
    /// `count` slots (at least 1), named `{name} slot {i}`.
    pub fn new(ctx: &Context, count: usize, name: &str) -> Result<FrameRing, VkError> {
        if count == 0 {
            return Err(VkError::InvalidParameter {
                param: "count",
                reason: "a frame ring needs at least one slot".into(),
            });
        }
        let mut ring = FrameRing { slots: Vec::new() };
        for i in 0..count {
            match Self::make_slot(ctx, &format!("{name} slot {i}")) {
                Ok(slot) => ring.slots.push(slot),
                Err(e) => {
                    ring.destroy(ctx);
                    return Err(e);
                }
            }
        }
        Ok(ring)
    }

    fn make_slot(ctx: &Context, name: &str) -> Result<Slot, VkError> {
        let d = ctx.device();
        let info = vk::CommandPoolCreateInfo::default()
            .flags(vk::CommandPoolCreateFlags::TRANSIENT)
            .queue_family_index(ctx.queue_family());
        let pool_name = format!("{name} pool");
        let pool = ctx.create("vkCreateCommandPool", &pool_name, || {
            // SAFETY: valid create info for the context's queue family.
            unsafe { d.create_command_pool(&info, None) }
        })?;
        ctx.track(ObjectKind::CommandPool, pool, &pool_name);
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        let fence_info = vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED);
        let fence_name = format!("{name} fence");
        let made = ctx
            .create("vkAllocateCommandBuffers", &format!("{name} cmd"), || {
                // SAFETY: `pool` is live and used by this slot only.
                unsafe { d.allocate_command_buffers(&alloc) }
            })
            .and_then(|cmds| {
                let fence = ctx.create("vkCreateFence", &fence_name, || {
                    // SAFETY: valid fence create info.
                    unsafe { d.create_fence(&fence_info, None) }
                })?;
                Ok((cmds[0], fence))
            });
        match made {
            Ok((cmd, fence)) => {
                ctx.set_name(cmd, &format!("{name} cmd"));
                ctx.track(ObjectKind::Fence, fence, &fence_name);
                Ok(Slot {
                    name: name.to_owned(),
                    pool,
                    cmd,
                    fence,
                    recording: false,
                })
            }
            Err(e) => {
                ctx.untrack(ObjectKind::CommandPool, pool);
                // SAFETY: the pool and its command buffer were never used.
                unsafe { d.destroy_command_pool(pool, None) };
                Err(e)
            }
        }
    }

    /// Number of slots (frames in flight).
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    fn slot(&self, slot: usize) -> Result<&Slot, VkError> {
        self.slots
            .get(slot)
            .ok_or_else(|| VkError::InvalidParameter {
                param: "slot",
                reason: format!("slot {slot} of a ring of {}", self.slots.len()),
            })
    }

    /// Whether the slot's last submission has finished (never blocks).
    pub fn is_idle(&self, ctx: &Context, slot: usize) -> Result<bool, VkError> {
        let s = self.slot(slot)?;
        // SAFETY: the fence is a live fence of this device.
        unsafe { ctx.device().get_fence_status(s.fence) }.call("vkGetFenceStatus")
    }

    /// Wait for the slot's previous submission if it is still running (counted as
    /// [`BlockingWait::SlotReuseFence`] only when it was), then reset the slot's command pool and
    /// begin its command buffer (one-time submit).
    pub fn begin(&mut self, ctx: &Context, slot: usize) -> Result<vk::CommandBuffer, VkError> {
        if self.slot(slot)?.recording {
            return Err(VkError::InvalidParameter {
                param: "slot",
                reason: format!("slot {slot} is already recording (submit it first)"),
            });
        }
        self.wait_slot(ctx, slot, BlockingWait::SlotReuseFence)?;
        let s = &mut self.slots[slot];
        let d = ctx.device();
        // SAFETY: the fence is signalled, so the pool's command buffer is not pending; the pool
        // is used by this ring only.
        unsafe {
            d.reset_command_pool(s.pool, vk::CommandPoolResetFlags::empty())
                .call("vkResetCommandPool")?;
            let begin = vk::CommandBufferBeginInfo::default()
                .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
            d.begin_command_buffer(s.cmd, &begin)
                .call("vkBeginCommandBuffer")?;
        }
        s.recording = true;
        Ok(s.cmd)
    }

    /// End the slot's command buffer and submit it on the context's queue, waiting on `waits` and
    /// signalling `signals` and the slot's fence. On failure the slot is idle again.
    pub fn submit(
        &mut self,
        ctx: &Context,
        slot: usize,
        waits: &[vk::SemaphoreSubmitInfo<'_>],
        signals: &[vk::SemaphoreSubmitInfo<'_>],
    ) -> Result<(), VkError> {
        let s = self.slot(slot)?;
        if !s.recording {
            return Err(VkError::InvalidParameter {
                param: "slot",
                reason: format!("slot {slot} is not recording (begin it first)"),
            });
        }
        self.slots[slot].recording = false;
        let s = &self.slots[slot];
        let (cmd, fence, name) = (s.cmd, s.fence, s.name.as_str());
        let d = ctx.device();
        let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(cmd)];
        let submit = [vk::SubmitInfo2::default()
            .wait_semaphore_infos(waits)
            .command_buffer_infos(&cmds)
            .signal_semaphore_infos(signals)];
        // SAFETY: `cmd` is recording; the fence is signalled (waited for in `begin`) and no
        // submission is pending on it, so it may be reset.
        unsafe { d.end_command_buffer(cmd) }.call("vkEndCommandBuffer")?;
        unsafe { d.reset_fences(&[fence]) }.call("vkResetFences")?;
        let submitted = ctx
            .fault_point(FaultKind::Submit, "vkQueueSubmit2", name)
            .and_then(|()| {
                let _queue = ctx.lock_queue();
                // SAFETY: the queue is externally synchronised by the context's queue lock; `cmd`
                // is executable; the fence is unsignalled.
                unsafe { d.queue_submit2(ctx.queue(), &submit, fence) }
            })
            .for_object("vkQueueSubmit2", name);
        if submitted.is_err() {
            // Nothing will signal the fence: signal it with an empty submission so that the next
            // `begin` does not wait forever.
            let _queue = ctx.lock_queue();
            // SAFETY: an empty submission that only signals the unsignalled fence.
            let _ = unsafe { d.queue_submit2(ctx.queue(), &[], fence) };
        }
        submitted
    }

    /// Give up a slot begun but not to be submitted (its recording failed): end its command
    /// buffer and make the slot idle (its fence is still signalled).
    pub fn abandon(&mut self, ctx: &Context, slot: usize) {
        let Some(s) = self.slots.get_mut(slot) else {
            return;
        };
        if s.recording {
            // SAFETY: `cmd` is recording; ending it (even with errors) leaves it unsubmitted.
            let _ = unsafe { ctx.device().end_command_buffer(s.cmd) };
            s.recording = false;
        }
    }

    /// Block until the slot's last submission finished (a [`BlockingWait::FrameFence`] if it had
    /// not yet).
    pub fn wait(&self, ctx: &Context, slot: usize) -> Result<(), VkError> {
        self.wait_slot(ctx, slot, BlockingWait::FrameFence)
    }

    fn wait_slot(&self, ctx: &Context, slot: usize, kind: BlockingWait) -> Result<(), VkError> {
        if self.is_idle(ctx, slot)? {
            return Ok(());
        }
        ctx.count_wait(kind);
        let fence = self.slots[slot].fence;
        // SAFETY: waiting on a live fence of this device that a submission will signal.
        unsafe { ctx.device().wait_for_fences(&[fence], true, u64::MAX) }.call("vkWaitForFences")
    }

    /// Wait for every slot, then destroy the command pools and fences.
    pub fn destroy(self, ctx: &Context) {
        let d = ctx.device();
        for (i, s) in self.slots.iter().enumerate() {
            if !s.recording {
                let _ = self.wait(ctx, i);
            }
        }
        for s in self.slots {
            ctx.untrack(ObjectKind::Fence, s.fence);
            ctx.untrack(ObjectKind::CommandPool, s.pool);
            // SAFETY: every submission of the ring finished (waited above); a slot still
            // recording was never submitted.
            unsafe {
                d.destroy_fence(s.fence, None);
                d.destroy_command_pool(s.pool, None);
            }
        }
    }
}
