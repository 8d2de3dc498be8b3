//! `submit_and_wait` when the fence wait fails (issue 13 item 8). The submitted command buffer
//! first waits for an event the host sets 300 ms later, so it is certainly still pending when
//! the injected failure returns. The fence and the command pool must outlive the work: the
//! call waits for the queue to go idle (under the queue lock) before destroying them, and
//! validation (VUID-vkDestroyFence-fence-01120, VUID-vkDestroyCommandPool-commandPool-00041)
//! stays silent.

mod common;

use std::time::{Duration, Instant};

use skin_vk::testing::{submit_and_wait_failing, test_context};
use skin_vk::{vk, BufferDesc, MemoryLocation, VkError};

#[test]
fn a_failed_fence_wait_destroys_nothing_still_pending() {
    let ctx = test_context("submit_failed_wait");
    let d = ctx.device();
    // SAFETY: a plain event of this device, destroyed below after the queue is idle.
    let event = unsafe { d.create_event(&vk::EventCreateInfo::default(), None) }.unwrap();
    let buffer = ctx
        .create_buffer(&BufferDesc {
            name: "filled after the event".into(),
            size: 256,
            usage: vk::BufferUsageFlags::TRANSFER_DST,
            location: MemoryLocation::GpuOnly,
        })
        .unwrap();
    let delay = Duration::from_millis(300);
    let start = Instant::now();
    let result = std::thread::scope(|scope| {
        scope.spawn(|| {
            std::thread::sleep(delay);
            // SAFETY: the event is live until after this scope; setting it from the host is
            // how the waiting command buffer is released.
            unsafe { d.set_event(event) }.unwrap();
        });
        submit_and_wait_failing(
            &ctx,
            |cmd| {
                // A host-signalled event: the wait's first scope is host operations only.
                let host_write = [vk::MemoryBarrier2::default()
                    .src_stage_mask(vk::PipelineStageFlags2::HOST)
                    .src_access_mask(vk::AccessFlags2::HOST_WRITE)
                    .dst_stage_mask(vk::PipelineStageFlags2::CLEAR)
                    .dst_access_mask(vk::AccessFlags2::TRANSFER_WRITE)];
                let dep = [vk::DependencyInfo::default().memory_barriers(&host_write)];
                // SAFETY: `cmd` is recording outside rendering; the buffer has TRANSFER_DST.
                unsafe {
                    d.cmd_wait_events2(cmd, &[event], &dep);
                    d.cmd_fill_buffer(cmd, buffer.raw, 0, vk::WHOLE_SIZE, 1);
                }
            },
            vk::Result::ERROR_DEVICE_LOST,
        )
    });
    let elapsed = start.elapsed();
    match result {
        Err(VkError::Vk { call, result }) => {
            assert_eq!(
                (call, result),
                ("vkWaitForFences", vk::Result::ERROR_DEVICE_LOST)
            )
        }
        other => panic!("expected the injected wait failure, got {other:?}"),
    }
    // It returned only after the GPU finished (the event was set `delay` after the start).
    assert!(elapsed >= delay, "returned after {elapsed:?}");
    println!("returned after {elapsed:?} (event set after {delay:?})");
    // SAFETY: the queue is idle (the call waited for it); nothing uses the event.
    unsafe { d.destroy_event(event, None) };
    ctx.destroy_buffer(buffer);
    common::finish(ctx);
}
