//! Resources imported in a read state (issue 13 item 5), on the device under synchronization
//! validation, in one command buffer: the write that produced the contents and the barrier
//! that made them visible to the import state's stages are recorded just before the graph.
//! A pass reading from another stage needs its own barrier; without one, synchronization
//! validation reports SYNC-HAZARD-READ-AFTER-WRITE.

mod common;

use skin_graph::*;
use skin_vk::testing::test_context;
use skin_vk::{BufferDesc, ImageDesc, MemoryLocation};

type S = vk::PipelineStageFlags2;
type A = vk::AccessFlags2;

/// A storage buffer filled by a transfer and made visible to compute storage reads (what a
/// compute producer hands on), then copied by a graph pass (a transfer read).
#[test]
fn buffer_imported_for_compute_reads_then_copied() {
    let ctx = test_context("graph_imported_buffer");
    let size = 4096u64;
    let word = 0x4049_0fdbu32; // pi as f32
    let src = ctx
        .create_buffer(&BufferDesc {
            name: "src".into(),
            size,
            usage: vk::BufferUsageFlags::STORAGE_BUFFER
                | vk::BufferUsageFlags::TRANSFER_SRC
                | vk::BufferUsageFlags::TRANSFER_DST,
            location: MemoryLocation::GpuOnly,
        })
        .unwrap();
    let host = ctx
        .create_buffer(&BufferDesc {
            name: "host".into(),
            size,
            usage: vk::BufferUsageFlags::TRANSFER_DST,
            location: MemoryLocation::GpuToCpu,
        })
        .unwrap();
    let compute_read = BufferState {
        stage: S::COMPUTE_SHADER,
        access: A::SHADER_STORAGE_READ,
    };
    let mut pool = TransientPool::new();

    let mut rg = RenderGraph::new();
    let s = rg.import_buffer(&src, compute_read);
    let mut h = rg.import_buffer(&host, BufferState::NONE);
    let mut pass = rg.add_pass("copy");
    pass.read(&s, BufferRead::TransferSrc)
        .write(&mut h, BufferWrite::TransferDst);
    pass.record(move |pc| {
        let region = [vk::BufferCopy::default().size(size)];
        // SAFETY: outside rendering; both buffers are `size` bytes with transfer usage.
        unsafe {
            pc.ctx
                .device()
                .cmd_copy_buffer(pc.cmd, pc.buffer(s).raw, pc.buffer(h).raw, &region)
        };
    });
    rg.export_buffer(
        h,
        BufferState {
            stage: S::HOST,
            access: A::HOST_READ,
        },
    );
    let compiled = rg.compile().unwrap();

    ctx.submit_and_wait(|cmd| {
        let visible = [vk::BufferMemoryBarrier2::default()
            .src_stage_mask(S::TRANSFER)
            .src_access_mask(A::TRANSFER_WRITE)
            .dst_stage_mask(compute_read.stage)
            .dst_access_mask(compute_read.access)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .buffer(src.raw)
            .size(vk::WHOLE_SIZE)];
        // SAFETY: `cmd` is recording outside rendering; `src` has TRANSFER_DST usage.
        unsafe {
            let d = ctx.device();
            d.cmd_fill_buffer(cmd, src.raw, 0, vk::WHOLE_SIZE, word);
            d.cmd_pipeline_barrier2(
                cmd,
                &vk::DependencyInfo::default().buffer_memory_barriers(&visible),
            );
        }
        execute(compiled, &ctx, cmd, &mut pool, None)
    })
    .unwrap()
    .unwrap();

    let bytes = host.mapped_slice().unwrap();
    let words: Vec<u32> = bytes
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    assert_eq!(words.len(), (size / 4) as usize);
    assert!(words.iter().all(|&w| w == word), "{:#x}", words[0]);
    pool.destroy(&ctx);
    ctx.destroy_buffer(src);
    ctx.destroy_buffer(host);
    ctx.finish().unwrap();
}

/// An image cleared by a transfer and made visible to fragment-shader sampling (what a
/// graphics producer hands on), then sampled by a compute pass (blur.comp with a zero
/// direction: a copy into a transient storage image), copied out and read back.
#[test]
fn image_imported_for_fragment_sampling_then_sampled_by_compute() {
    const W: u32 = 24;
    const H: u32 = 16;
    const RGBA32F: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
    let ctx = test_context("graph_imported_image");
    let color = [0.75f32, -2.5, 1.0 / 8.0, 3.0];
    let input = ctx
        .create_image(&ImageDesc::new(
            "input",
            W,
            H,
            RGBA32F,
            vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
        ))
        .unwrap();
    let out = ctx
        .create_image(&ImageDesc::new(
            "out",
            W,
            H,
            RGBA32F,
            vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::TRANSFER_SRC,
        ))
        .unwrap();
    let sampler = common::nearest_sampler(&ctx);
    let comp = common::blur_compute_pipeline(&ctx);
    let fragment_sampled = ImageState {
        layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        stage: S::FRAGMENT_SHADER,
        access: A::SHADER_SAMPLED_READ,
    };
    let mut pool = TransientPool::new();

    let mut rg = RenderGraph::new();
    let src = rg.import_image(&input, fragment_sampled);
    let mut tmp = rg.create_image(ImageInfo::new("tmp", W, H, RGBA32F));
    let mut dst = rg.import_image(&out, ImageState::UNDEFINED);
    let mut pass = rg.add_pass("sample_in_compute");
    pass.read(&src, ImageRead::SampledCompute)
        .write(&mut tmp, ImageWrite::StorageCompute);
    let (t, p, smp) = (tmp, &comp, &sampler);
    pass.record(move |pc| common::blur_compute(pc, p, smp, src, t, (0, 0)));
    let mut pass = rg.add_pass("copy_out");
    pass.read(&tmp, ImageRead::TransferSrc)
        .write(&mut dst, ImageWrite::TransferDst);
    let (t, o) = (tmp, dst);
    pass.record(move |pc| common::copy_color(pc, t, o));
    rg.export_image(dst, ImageState::TRANSFER_SRC);
    let compiled = rg.compile().unwrap();

    ctx.submit_and_wait(|cmd| {
        let to_clear = [vk::ImageMemoryBarrier2::default()
            .dst_stage_mask(S::TRANSFER)
            .dst_access_mask(A::TRANSFER_WRITE)
            .old_layout(vk::ImageLayout::UNDEFINED)
            .new_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .image(input.raw)
            .subresource_range(common::color_range())];
        let visible = [vk::ImageMemoryBarrier2::default()
            .src_stage_mask(S::TRANSFER)
            .src_access_mask(A::TRANSFER_WRITE)
            .dst_stage_mask(fragment_sampled.stage)
            .dst_access_mask(fragment_sampled.access)
            .old_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
            .new_layout(fragment_sampled.layout)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .image(input.raw)
            .subresource_range(common::color_range())];
        // SAFETY: `cmd` is recording outside rendering; `input` is live with TRANSFER_DST.
        unsafe {
            let d = ctx.device();
            d.cmd_pipeline_barrier2(
                cmd,
                &vk::DependencyInfo::default().image_memory_barriers(&to_clear),
            );
            d.cmd_clear_color_image(
                cmd,
                input.raw,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &vk::ClearColorValue { float32: color },
                &[common::color_range()],
            );
            d.cmd_pipeline_barrier2(
                cmd,
                &vk::DependencyInfo::default().image_memory_barriers(&visible),
            );
        }
        execute(compiled, &ctx, cmd, &mut pool, None)
    })
    .unwrap()
    .unwrap();

    let texels = ctx
        .read_image_rgba_f32(&out, ImageState::TRANSFER_SRC)
        .unwrap();
    assert_eq!(texels.len(), (W * H * 4) as usize);
    for (i, t) in texels.chunks(4).enumerate() {
        assert_eq!(t, color, "texel ({}, {})", i as u32 % W, i as u32 / W);
    }
    pool.destroy(&ctx);
    ctx.destroy_pipeline(comp);
    ctx.destroy_sampler(sampler);
    ctx.destroy_image(input);
    ctx.destroy_image(out);
    ctx.finish().unwrap();
}
