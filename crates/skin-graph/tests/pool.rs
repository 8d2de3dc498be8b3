//! The transient pool across frames (issue 13 item 11): what a changed graph no longer uses is
//! destroyed after a few frames unused, so changing a size keeps the live set bounded; a
//! steady graph, or one alternating between two shapes, allocates nothing after warm-up.

use skin_graph::*;
use skin_vk::testing::test_context;
use skin_vk::Context;

/// One frame: a transient image and a transient buffer of edge `size`, each written by a
/// transfer pass (side effects, so nothing is culled). Returns the GPU allocations it made.
fn frame(ctx: &Context, pool: &mut TransientPool, size: u32) -> u64 {
    let mut rg = RenderGraph::new();
    let mut img = rg.create_image(ImageInfo::new(
        format!("img{size}"),
        size,
        size,
        vk::Format::R8G8B8A8_UNORM,
    ));
    let mut buf = rg.create_buffer(BufferInfo::new(format!("buf{size}"), 256 * size as u64));
    let mut pass = rg.add_pass("clear_image");
    pass.write(&mut img, ImageWrite::TransferDst).side_effect();
    let h = img;
    pass.record(move |pc| {
        let range = vk::ImageSubresourceRange {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            base_mip_level: 0,
            level_count: 1,
            base_array_layer: 0,
            layer_count: 1,
        };
        // SAFETY: outside rendering; the image is in TRANSFER_DST_OPTIMAL (its declared use).
        unsafe {
            pc.ctx.device().cmd_clear_color_image(
                pc.cmd,
                pc.image(h).raw,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &vk::ClearColorValue { float32: [0.5; 4] },
                &[range],
            )
        };
    });
    let mut pass = rg.add_pass("fill_buffer");
    pass.write(&mut buf, BufferWrite::TransferDst).side_effect();
    let b = buf;
    pass.record(move |pc| {
        // SAFETY: outside rendering; the buffer has TRANSFER_DST usage.
        unsafe {
            pc.ctx
                .device()
                .cmd_fill_buffer(pc.cmd, pc.buffer(b).raw, 0, vk::WHOLE_SIZE, 7)
        };
    });
    let compiled = rg.compile().unwrap();
    let before = ctx.allocation_count();
    ctx.submit_and_wait(|cmd| execute(compiled, ctx, cmd, pool, None))
        .unwrap()
        .unwrap();
    ctx.allocation_count() - before
}

/// Eight sizes, four frames each. Each size's pair is created on its first frame and reused
/// on the next three; the previous size's pair is destroyed once it has been unused for
/// `TransientPool::DEFAULT_MAX_UNUSED_FRAMES` frames. So the pool never holds more than two
/// pairs (before eviction it held every pair ever made: 16 objects at the end).
#[test]
fn changing_a_size_keeps_the_live_set_bounded() {
    let ctx = test_context("graph_pool_eviction");
    let mut pool = TransientPool::new();
    let mut allocations = Vec::new();
    let mut held = Vec::new();
    for size in [16u32, 24, 32, 40, 48, 56, 64, 72] {
        for _ in 0..4 {
            allocations.push(frame(&ctx, &mut pool, size));
            held.push(pool.len());
        }
    }
    println!("allocations per frame: {allocations:?}");
    println!("pooled objects after each frame: {held:?}");
    // Two allocations on each size's first frame, none in its steady state.
    let want: Vec<u64> = (0..32).map(|f| if f % 4 == 0 { 2 } else { 0 }).collect();
    assert_eq!(allocations, want);
    assert!(held.iter().all(|&n| n <= 4), "{held:?}");
    // The last size has run for four frames: only its pair is left.
    assert_eq!(pool.len(), 2);
    assert_eq!(pool.created(), 16);
    // The image (transfer-only usage: no view) and the buffer.
    assert_eq!(ctx.live_object_count(), 2);
    pool.destroy(&ctx);
    ctx.finish().unwrap();
}

/// A graph alternating between two shapes every frame (e.g. `--dump-passes` toggled on every
/// other frame): both sets stay pooled, nothing is destroyed and re-created.
#[test]
fn alternating_between_two_graphs_does_not_thrash() {
    let ctx = test_context("graph_pool_alternate");
    let mut pool = TransientPool::new();
    let allocations: Vec<u64> = (0..10)
        .map(|f| frame(&ctx, &mut pool, if f % 2 == 0 { 16 } else { 32 }))
        .collect();
    assert_eq!(allocations, vec![2, 2, 0, 0, 0, 0, 0, 0, 0, 0]);
    assert_eq!(pool.len(), 4);
    pool.destroy(&ctx);
    ctx.finish().unwrap();
}
