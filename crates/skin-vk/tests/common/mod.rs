//! Shared helpers for skin-vk's integration tests.
#![allow(dead_code)]

use skin_vk::{vk, Context};

/// Load a SPIR-V file from `tests/data/` (generated from the GLSL next to it; see README).
pub fn spirv(name: &str) -> Vec<u32> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name);
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(bytes.len() % 4, 0, "{name} is not whole words");
    bytes
        .chunks_exact(4)
        .map(|w| u32::from_le_bytes([w[0], w[1], w[2], w[3]]))
        .collect()
}

/// Finish the context, failing the test on leaks or any validation message.
pub fn finish(ctx: Context) {
    if let Err(e) = ctx.finish() {
        panic!("{e}");
    }
}

/// Record a single image barrier.
pub fn barrier(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    image: &skin_vk::Image,
    from: skin_vk::ImageState,
    to: skin_vk::ImageState,
) {
    let b = [vk::ImageMemoryBarrier2::default()
        .src_stage_mask(from.stage)
        .src_access_mask(from.access)
        .dst_stage_mask(to.stage)
        .dst_access_mask(to.access)
        .old_layout(from.layout)
        .new_layout(to.layout)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(image.raw)
        .subresource_range(image.full_range())];
    // SAFETY: `cmd` is recording and `image` is live.
    unsafe {
        ctx.device().cmd_pipeline_barrier2(
            cmd,
            &vk::DependencyInfo::default().image_memory_barriers(&b),
        )
    };
}
