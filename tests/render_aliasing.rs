//! Aliasing of the frame graph's transients (skin-graph `alias.rs`): a frame whose transient
//! images share device images where their lifetimes allow renders exactly what a frame with one
//! image per transient renders, under validation + synchronization validation (a missing
//! write-after-read wait between two occupants of one image, or a pass reading what an earlier
//! occupant left, would show as a sync-validation message or as a difference). The scene has two
//! lights with translucent shadow maps, seams and stretch on, and d'Eon's six Gaussians, so every
//! pass of the texture-space frame runs.

use skin_render::renderer::{FrameOptions, GraphMemory, Renderer};
use skin_tests::{max_abs_diff, two_light_sphere};

const SIZE: u32 = 96;

fn two_light_scene() -> skin_render::Scene {
    two_light_sphere(
        SIZE,
        "tsm = true\nseams = true\nstretch = true",
        "aliasing.toml",
    )
}

/// Three frames (the pool's transients are reused from the second on); the last one's image and
/// the graph's memory.
fn render(ctx: &skin_vk::Context, aliasing: bool) -> (Vec<f32>, GraphMemory) {
    let mut r = Renderer::new(ctx, &two_light_scene()).expect("Renderer::new");
    r.set_transient_aliasing(aliasing);
    let mut image = Vec::new();
    for f in 0..3 {
        let out = r
            .render(
                ctx,
                f,
                FrameOptions {
                    readback: true,
                    ..Default::default()
                },
            )
            .expect("render");
        image = out.image;
    }
    let memory = r.graph_memory();
    r.destroy(ctx);
    (image, memory)
}

#[test]
fn an_aliased_frame_renders_exactly_what_an_unaliased_one_does_under_sync_validation() {
    let ctx = skin_vk::testing::test_context("render_aliasing");
    let (aliased, with) = render(&ctx, true);
    let (unaliased, without) = render(&ctx, false);
    ctx.finish()
        .expect("no validation message (sync validation on) and no leak");

    assert_eq!(aliased.len(), (SIZE * SIZE * 4) as usize);
    // Same commands on the same inputs in other memory: bit for bit (tolerance 0, measured 0).
    let (diff, at) = max_abs_diff(&aliased, &unaliased);
    assert_eq!(diff, 0.0, "aliased vs unaliased differ by {diff} at {at}");
    assert!(
        aliased.iter().any(|&v| v > 0.0),
        "the frame is black: nothing compared"
    );

    const MIB: f64 = 1024.0 * 1024.0;
    println!(
        "graph images at irradiance 128, shadow 128, {SIZE}x{SIZE}: transient {:.2} MiB aliased, \
         {:.2} MiB unaliased; imported {:.3} MiB",
        with.transient_bytes as f64 / MIB,
        without.transient_bytes as f64 / MIB,
        with.imported_bytes as f64 / MIB
    );
    // Off, every transient has its own image; on, the same transients in fewer.
    assert_eq!(without.transient_bytes, without.unaliased_transient_bytes);
    assert_eq!(with.unaliased_transient_bytes, without.transient_bytes);
    // At least the four blur temporaries after the first take over earlier images: 4 steps x
    // (image + stretch) x 128² RGBA16F = 1 MiB of the unaliased total.
    let blur_temporaries = 4 * 2 * 128 * 128 * 8;
    assert!(
        with.transient_bytes + blur_temporaries <= without.transient_bytes,
        "{with:?} vs {without:?}"
    );
    assert_eq!(with.imported_bytes, u64::from(SIZE * SIZE) * 8);
}
