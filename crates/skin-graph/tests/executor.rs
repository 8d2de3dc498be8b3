//! Executor tests on the Vulkan device (lavapipe here) with validation + synchronization
//! validation: every test ends with `ctx.finish()`, which fails on any validation message or
//! leaked object.

use std::cell::Cell;

mod common;

use skin_graph::*;
use skin_vk::testing::test_context;
use skin_vk::{BufferDesc, Context, GpuTimer, ImageDesc, MemoryLocation};

const RGBA32F: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
const N: u32 = 64;

fn clear(pc: &PassContext<'_>, img: Handle<Image>, color: [f32; 4]) {
    // SAFETY: recording outside a render pass; the image is in TRANSFER_DST_OPTIMAL (its use).
    unsafe {
        pc.ctx.device().cmd_clear_color_image(
            pc.cmd,
            pc.image(img).raw,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            &vk::ClearColorValue { float32: color },
            &[common::color_range()],
        )
    };
}

fn readback_image(ctx: &Context, name: &str, usage: vk::ImageUsageFlags) -> skin_vk::Image {
    ctx.create_image(&ImageDesc::new(
        name,
        N,
        N,
        RGBA32F,
        usage | vk::ImageUsageFlags::TRANSFER_SRC,
    ))
    .unwrap()
}

/// clear A (transfer) -> copy A to B -> copy B to an imported image, read back, over three
/// frames with a pooled A and B; an extra pass whose output nobody exports is culled.
#[test]
fn transfer_chain_over_frames_allocates_once_and_culls() {
    let ctx = test_context("graph_transfer_chain");
    let out = readback_image(&ctx, "out", vk::ImageUsageFlags::TRANSFER_DST);
    let mut pool = TransientPool::new();
    let mut cache = GraphCache::new();
    let mut out_state = ImageState::UNDEFINED;
    let mut per_frame_allocations = Vec::new();
    for frame in 0..3u32 {
        // Distinct per frame, so a skipped pass would leave last frame's value behind.
        let color = [
            0.25 * (frame + 1) as f32,
            0.5,
            -1.5,
            1.0 / (frame + 2) as f32,
        ];
        let extra_ran = Cell::new(false);
        let mut rg = RenderGraph::new();
        let mut a = rg.create_image(ImageInfo::new("A", N, N, RGBA32F));
        let mut b = rg.create_image(ImageInfo::new("B", N, N, RGBA32F));
        let mut c = rg.create_image(ImageInfo::new("C", N, N, RGBA32F));
        let mut r = rg.import_image(&out, out_state);

        let mut pass = rg.add_pass("clear_a");
        pass.write(&mut a, ImageWrite::TransferDst);
        let a1 = a;
        pass.record(move |pc| clear(pc, a1, color));

        let mut pass = rg.add_pass("copy_a_b");
        pass.read(&a, ImageRead::TransferSrc)
            .write(&mut b, ImageWrite::TransferDst);
        pass.record(move |pc| common::copy_color(pc, a, b));

        let mut pass = rg.add_pass("copy_b_out");
        pass.read(&b, ImageRead::TransferSrc)
            .write(&mut r, ImageWrite::TransferDst);
        pass.record(move |pc| common::copy_color(pc, b, r));

        let mut pass = rg.add_pass("extra");
        pass.write(&mut c, ImageWrite::TransferDst);
        let extra_ran = &extra_ran;
        pass.record(move |_| extra_ran.set(true));

        rg.export_image(r, ImageState::TRANSFER_SRC);
        let compiled = rg.compile_cached(&mut cache).unwrap();
        // Frame 0 imports `out` in UNDEFINED, later frames in TRANSFER_SRC: one change of
        // structure, then identical graphs.
        assert_eq!(cache.last_was_hit(), frame == 2, "frame {frame}");
        assert!(compiled.plan().is_culled("extra"));
        assert_eq!(compiled.plan().passes.len(), 3);

        let before = ctx.allocation_count();
        ctx.submit_and_wait(|cmd| execute(compiled, &ctx, cmd, &mut pool, None))
            .unwrap()
            .unwrap();
        per_frame_allocations.push(ctx.allocation_count() - before);
        assert!(!extra_ran.get(), "culled pass was recorded");
        out_state = ImageState::TRANSFER_SRC;

        let texels = ctx.read_image_rgba_f32(&out, out_state).unwrap();
        assert_eq!(texels.len(), (N * N * 4) as usize);
        for (i, t) in texels.chunks(4).enumerate() {
            assert_eq!(t, color, "frame {frame}, texel {i}");
        }
    }
    // A and B on the first frame (C is culled, never allocated), nothing after.
    assert_eq!(per_frame_allocations, vec![2, 0, 0]);
    assert_eq!(pool.created(), 2);
    assert_eq!(cache.hits(), 1);
    pool.destroy(&ctx);
    ctx.destroy_image(out);
    ctx.finish().unwrap();
}

/// A graphics pass that only clears its colour and depth attachments through
/// `begin_rendering`, timed by a GpuTimer; then the values are read back.
#[test]
fn begin_rendering_clears_declared_attachments() {
    let ctx = test_context("graph_begin_rendering");
    let color_img = readback_image(&ctx, "color", vk::ImageUsageFlags::COLOR_ATTACHMENT);
    let depth_img = ctx
        .create_image(&ImageDesc::new(
            "depth",
            N,
            N,
            vk::Format::D32_SFLOAT,
            vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
        ))
        .unwrap();
    let mut timer = GpuTimer::new(&ctx, 4).unwrap();
    let mut pool = TransientPool::new();
    let clear_color = [0.125, 0.25, 0.75, 1.0];
    let clear_depth = 0.375;

    let mut rg = RenderGraph::new();
    let mut color = rg.import_image(&color_img, ImageState::UNDEFINED);
    let mut depth = rg.import_image(&depth_img, ImageState::UNDEFINED);
    let extent = Cell::new(None);
    let mut pass = rg.add_pass("draw");
    pass.color_attachment(&mut color, ColorLoad::Clear(clear_color))
        .depth_attachment(&mut depth, DepthLoad::Clear(clear_depth));
    let extent_ref = &extent;
    pass.record(move |pc| {
        extent_ref.set(pc.begin_rendering());
        pc.end_rendering();
    });
    rg.export_image(color, ImageState::TRANSFER_SRC);
    rg.export_image(depth, ImageState::TRANSFER_SRC);
    let compiled = rg.compile().unwrap();
    let b = compiled
        .plan()
        .pass("draw")
        .unwrap()
        .barriers
        .image(depth)
        .unwrap();
    assert_eq!(b.aspect, vk::ImageAspectFlags::DEPTH);
    assert_eq!(compiled.plan().final_barriers.images.len(), 2);

    ctx.submit_and_wait(|cmd| {
        timer.reset(&ctx, cmd);
        execute(compiled, &ctx, cmd, &mut pool, Some(&mut timer))
    })
    .unwrap()
    .unwrap();
    assert_eq!(
        extent.get(),
        Some(vk::Extent2D {
            width: N,
            height: N
        })
    );
    let scopes = timer.resolve(&ctx).unwrap();
    assert_eq!(scopes.len(), 1);
    assert_eq!(scopes[0].0, "draw");
    assert!(scopes[0].1 >= 0.0);

    let c = ctx
        .read_image_rgba_f32(&color_img, ImageState::TRANSFER_SRC)
        .unwrap();
    assert!(c.chunks(4).all(|t| t == clear_color));
    let d = ctx
        .read_image_rgba_f32(&depth_img, ImageState::TRANSFER_SRC)
        .unwrap();
    // D32_SFLOAT stores the clear value exactly; depth is returned in R.
    assert!(d.chunks(4).all(|t| t[0] == clear_depth), "{:?}", &d[..4]);

    // No transients: the pool stayed empty.
    assert!(pool.is_empty());
    pool.destroy(&ctx);
    timer.destroy(&ctx);
    ctx.destroy_image(color_img);
    ctx.destroy_image(depth_img);
    ctx.finish().unwrap();
}

/// Buffers: fill a transient (transfer), copy into an imported host-visible buffer, export it
/// for host reads, check the bytes.
#[test]
fn buffer_fill_copy_and_host_export() {
    let ctx = test_context("graph_buffers");
    let size = 1024u64;
    let host = ctx
        .create_buffer(&BufferDesc {
            name: "host".into(),
            size,
            usage: vk::BufferUsageFlags::TRANSFER_DST,
            location: MemoryLocation::GpuToCpu,
        })
        .unwrap();
    let mut pool = TransientPool::new();
    let word = 0x3fc0_0000u32; // 1.5f32
    {
        let mut rg = RenderGraph::new();
        let mut tmp = rg.create_buffer(BufferInfo::new("tmp", size));
        let mut dst = rg.import_buffer(&host, BufferState::NONE);
        let mut pass = rg.add_pass("fill");
        pass.write(&mut tmp, BufferWrite::TransferDst);
        let t = tmp;
        pass.record(move |pc| {
            // SAFETY: recording outside a render pass; `tmp` has TRANSFER_DST usage.
            unsafe {
                pc.ctx
                    .device()
                    .cmd_fill_buffer(pc.cmd, pc.buffer(t).raw, 0, vk::WHOLE_SIZE, word)
            }
        });
        let mut pass = rg.add_pass("copy");
        pass.read(&tmp, BufferRead::TransferSrc)
            .write(&mut dst, BufferWrite::TransferDst);
        pass.record(move |pc| {
            let region = vk::BufferCopy::default().size(size);
            // SAFETY: both buffers are `size` bytes with the declared transfer usages.
            unsafe {
                pc.ctx.device().cmd_copy_buffer(
                    pc.cmd,
                    pc.buffer(tmp).raw,
                    pc.buffer(dst).raw,
                    &[region],
                )
            }
        });
        rg.export_buffer(
            dst,
            BufferState {
                stage: vk::PipelineStageFlags2::HOST,
                access: vk::AccessFlags2::HOST_READ,
            },
        );
        let compiled = rg.compile().unwrap();
        let p = compiled.plan();
        assert_eq!(
            p.buffer_usage(tmp),
            vk::BufferUsageFlags::TRANSFER_SRC | vk::BufferUsageFlags::TRANSFER_DST
        );
        let fb = p.final_barriers.buffer(dst).unwrap();
        assert_eq!(
            (fb.src_stage, fb.src_access, fb.dst_stage, fb.dst_access),
            (
                vk::PipelineStageFlags2::TRANSFER,
                vk::AccessFlags2::TRANSFER_WRITE,
                vk::PipelineStageFlags2::HOST,
                vk::AccessFlags2::HOST_READ
            )
        );
        ctx.submit_and_wait(|cmd| execute(compiled, &ctx, cmd, &mut pool, None))
            .unwrap()
            .unwrap();
    }
    let bytes = host.mapped_slice().unwrap();
    let words: Vec<u32> = bytes
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    assert_eq!(words.len(), (size / 4) as usize);
    assert!(words.iter().all(|&w| w == word));
    assert_eq!(pool.len(), 1);
    pool.destroy(&ctx);
    ctx.destroy_buffer(host);
    ctx.finish().unwrap();
}

/// Attachment and transfer hand-offs on one transient: clear as a colour attachment, two copies
/// out (the second needs no barrier: read after read), load it again as an attachment (WAR with
/// a layout change) and clear a rectangle inside rendering, copy out again.
#[test]
fn attachment_load_after_transfer_reads() {
    let ctx = test_context("graph_attachment_round_trip");
    let outs: Vec<skin_vk::Image> = (0..3)
        .map(|i| readback_image(&ctx, &format!("out{i}"), vk::ImageUsageFlags::TRANSFER_DST))
        .collect();
    let mut pool = TransientPool::new();
    let c1 = [0.5, 0.25, 0.125, 1.0];
    let c2 = [2.0, 3.0, 4.0, 5.0];
    let rect = vk::Rect2D {
        offset: vk::Offset2D { x: 8, y: 16 },
        extent: vk::Extent2D {
            width: 20,
            height: 10,
        },
    };

    let mut rg = RenderGraph::new();
    let mut a = rg.create_image(ImageInfo::new("A", N, N, RGBA32F));
    let mut o: Vec<Handle<Image>> = outs
        .iter()
        .map(|img| rg.import_image(img, ImageState::UNDEFINED))
        .collect();
    let mut pass = rg.add_pass("clear_attachment");
    pass.color_attachment(&mut a, ColorLoad::Clear(c1));
    pass.record(|pc| {
        pc.begin_rendering();
        pc.end_rendering();
    });
    for (i, out) in o.iter_mut().take(2).enumerate() {
        let mut pass = rg.add_pass(format!("copy{i}"));
        pass.read(&a, ImageRead::TransferSrc)
            .write(out, ImageWrite::TransferDst);
        let (src, dst) = (a, *out);
        pass.record(move |pc| common::copy_color(pc, src, dst));
    }
    let mut pass = rg.add_pass("load_and_clear_rect");
    pass.color_attachment(&mut a, ColorLoad::Load);
    pass.record(move |pc| {
        pc.begin_rendering();
        let att = vk::ClearAttachment {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            color_attachment: 0,
            clear_value: vk::ClearValue {
                color: vk::ClearColorValue { float32: c2 },
            },
        };
        let r = vk::ClearRect {
            rect,
            base_array_layer: 0,
            layer_count: 1,
        };
        // SAFETY: inside the dynamic render pass begun above, attachment 0 is `a`.
        unsafe { pc.ctx.device().cmd_clear_attachments(pc.cmd, &[att], &[r]) };
        pc.end_rendering();
    });
    let mut pass = rg.add_pass("copy2");
    pass.read(&a, ImageRead::TransferSrc)
        .write(&mut o[2], ImageWrite::TransferDst);
    let (src, dst) = (a, o[2]);
    pass.record(move |pc| common::copy_color(pc, src, dst));
    for h in &o {
        rg.export_image(*h, ImageState::TRANSFER_SRC);
    }
    let compiled = rg.compile().unwrap();
    let plan = compiled.plan();
    // Read after read in TRANSFER_SRC_OPTIMAL: no barrier on A before copy1.
    assert!(plan.pass("copy1").unwrap().barriers.image(a).is_none());
    let war = plan
        .pass("load_and_clear_rect")
        .unwrap()
        .barriers
        .image(a)
        .unwrap();
    assert_eq!(
        (war.src_stage, war.src_access, war.old_layout),
        (
            vk::PipelineStageFlags2::TRANSFER,
            vk::AccessFlags2::NONE,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL
        )
    );
    ctx.submit_and_wait(|cmd| execute(compiled, &ctx, cmd, &mut pool, None))
        .unwrap()
        .unwrap();

    for (i, img) in outs.iter().enumerate() {
        let t = ctx
            .read_image_rgba_f32(img, ImageState::TRANSFER_SRC)
            .unwrap();
        for y in 0..N as i32 {
            for x in 0..N as i32 {
                let inside = i == 2
                    && (rect.offset.x..rect.offset.x + rect.extent.width as i32).contains(&x)
                    && (rect.offset.y..rect.offset.y + rect.extent.height as i32).contains(&y);
                let want = if inside { c2 } else { c1 };
                let k = ((y * N as i32 + x) * 4) as usize;
                assert_eq!(&t[k..k + 4], want, "out{i} at ({x}, {y})");
            }
        }
    }
    pool.destroy(&ctx);
    for img in outs {
        ctx.destroy_image(img);
    }
    ctx.finish().unwrap();
}
