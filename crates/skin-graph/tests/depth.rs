//! Depth images on the device under synchronization validation (issue 13 items 6, 7, 10):
//! - a combined depth/stencil format (D24S8 / D32S8, whichever the device supports) drawn
//!   through `begin_rendering`, which must attach its stencil aspect too (cleared with the
//!   depth), with barriers over both aspects; depth and stencil read back exactly;
//! - a depth image tested read-only and sampled in the same pass, with a uniform buffer read
//!   by the vertex and the fragment stage of that pass.

mod common;

use std::cell::Cell;

use skin_graph::*;
use skin_vk::testing::test_context;
use skin_vk::{
    BufferDesc, Context, DescriptorBinding, DescriptorKind, GraphicsPipelineDesc, ImageDesc,
    MemoryLocation, Pipeline,
};

type S = vk::PipelineStageFlags2;
type A = vk::AccessFlags2;

const W: u32 = 32;
const H: u32 = 16;
const RGBA32F: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

/// The combined depth/stencil formats the device can render to and copy from.
fn combined_formats(ctx: &Context) -> Vec<vk::Format> {
    let need = vk::FormatFeatureFlags::DEPTH_STENCIL_ATTACHMENT
        | vk::FormatFeatureFlags::TRANSFER_SRC
        | vk::FormatFeatureFlags::TRANSFER_DST;
    [
        vk::Format::D24_UNORM_S8_UINT,
        vk::Format::D32_SFLOAT_S8_UINT,
    ]
    .into_iter()
    .filter(|&f| {
        // SAFETY: a format query on the context's physical device.
        let props = unsafe {
            ctx.instance()
                .get_physical_device_format_properties(ctx.physical_device(), f)
        };
        props.optimal_tiling_features.contains(need)
    })
    .collect()
}

fn depth_pipeline(ctx: &Context, format: vk::Format) -> Pipeline {
    let (vs, fs) = (
        common::spirv("depth_z.vert.spv"),
        common::spirv("empty.frag.spv"),
    );
    ctx.create_graphics_pipeline(&GraphicsPipelineDesc {
        name: "depth_z",
        vertex_spirv: &vs,
        fragment_spirv: &fs,
        bindings: &[],
        push_constant_bytes: 4,
        vertex_stride: 0,
        vertex_attributes: &[],
        color_formats: &[],
        depth_format: Some(format),
        cull: vk::CullModeFlags::NONE,
        depth_test: true,
        depth_write: true,
        blend_additive: false,
        conservative_raster: false,
        specialization: &[],
    })
    .unwrap()
}

/// Inside `begin_rendering`: a full-screen triangle at depth `z`, scissored to the left half.
fn draw_left_half_at(pc: &mut PassContext<'_>, pipe: &Pipeline, z: f32) {
    let left = vk::Rect2D {
        offset: vk::Offset2D::default(),
        extent: vk::Extent2D {
            width: W / 2,
            height: H,
        },
    };
    // SAFETY: inside the pass's dynamic rendering (begun by the caller) with a matching
    // depth format; 4 push-constant bytes.
    unsafe {
        let d = pc.ctx.device();
        d.cmd_bind_pipeline(pc.cmd, pipe.bind_point, pipe.raw);
        d.cmd_set_scissor(pc.cmd, 0, &[left]);
        d.cmd_push_constants(
            pc.cmd,
            pipe.layout,
            pipe.push_constant_stages,
            0,
            &z.to_le_bytes(),
        );
        d.cmd_draw(pc.cmd, 3, 1, 0, 0);
    }
}

/// The stencil aspect of mip 0, one byte per texel. `image` is in TRANSFER_SRC_OPTIMAL with
/// earlier writes visible to transfer reads.
fn read_stencil(ctx: &Context, image: &skin_vk::Image) -> Vec<u8> {
    let host = ctx
        .create_buffer(&BufferDesc {
            name: "stencil readback".into(),
            size: (W * H) as u64,
            usage: vk::BufferUsageFlags::TRANSFER_DST,
            location: MemoryLocation::GpuToCpu,
        })
        .unwrap();
    ctx.submit_and_wait(|cmd| {
        let region = vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::STENCIL,
                mip_level: 0,
                base_array_layer: 0,
                layer_count: 1,
            })
            .image_extent(vk::Extent3D {
                width: W,
                height: H,
                depth: 1,
            });
        let to_host = [vk::BufferMemoryBarrier2::default()
            .src_stage_mask(S::COPY)
            .src_access_mask(A::TRANSFER_WRITE)
            .dst_stage_mask(S::HOST)
            .dst_access_mask(A::HOST_READ)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .buffer(host.raw)
            .size(vk::WHOLE_SIZE)];
        // SAFETY: `cmd` is recording; the image is in TRANSFER_SRC_OPTIMAL with TRANSFER_SRC
        // usage; the buffer holds W x H stencil bytes.
        unsafe {
            let d = ctx.device();
            d.cmd_copy_image_to_buffer(
                cmd,
                image.raw,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                host.raw,
                &[region],
            );
            d.cmd_pipeline_barrier2(
                cmd,
                &vk::DependencyInfo::default().buffer_memory_barriers(&to_host),
            );
        }
    })
    .unwrap();
    let bytes = host.mapped_slice().unwrap().to_vec();
    ctx.destroy_buffer(host);
    bytes
}

/// The image is first filled by a transfer clear (depth 0, stencil 0x5A) and imported in that
/// (pending-write) state; the pass clears depth to 1 and stencil to 0 through its attachments
/// and draws the left half at depth 0.25. Depth reads back 0.25 | 1.0 per half, stencil 0
/// everywhere (0x5A would mean the stencil aspect was never attached).
#[test]
fn combined_depth_stencil_attachment_clears_and_draws() {
    let ctx = test_context("graph_depth_stencil");
    let formats = combined_formats(&ctx);
    if formats.is_empty() {
        println!(
            "SKIPPED: combined_depth_stencil_attachment_clears_and_draws: the device ({}) \
             supports neither D24_UNORM_S8_UINT nor D32_SFLOAT_S8_UINT as a depth/stencil \
             attachment with transfers",
            ctx.device_info().name
        );
        ctx.finish().unwrap();
        return;
    }
    println!("combined depth/stencil formats tested: {formats:?}");
    for format in formats {
        let ds = ctx
            .create_image(&ImageDesc::new(
                "depth_stencil",
                W,
                H,
                format,
                vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT
                    | vk::ImageUsageFlags::TRANSFER_SRC
                    | vk::ImageUsageFlags::TRANSFER_DST,
            ))
            .unwrap();
        let pipe = depth_pipeline(&ctx, format);
        let both = vk::ImageSubresourceRange {
            aspect_mask: vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL,
            base_mip_level: 0,
            level_count: 1,
            base_array_layer: 0,
            layer_count: 1,
        };
        ctx.submit_and_wait(|cmd| {
            let to_dst = [vk::ImageMemoryBarrier2::default()
                .dst_stage_mask(S::CLEAR)
                .dst_access_mask(A::TRANSFER_WRITE)
                .old_layout(vk::ImageLayout::UNDEFINED)
                .new_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
                .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .image(ds.raw)
                .subresource_range(both)];
            // SAFETY: `cmd` is recording; `ds` is new, with TRANSFER_DST usage.
            unsafe {
                let d = ctx.device();
                d.cmd_pipeline_barrier2(
                    cmd,
                    &vk::DependencyInfo::default().image_memory_barriers(&to_dst),
                );
                d.cmd_clear_depth_stencil_image(
                    cmd,
                    ds.raw,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    &vk::ClearDepthStencilValue {
                        depth: 0.0,
                        stencil: 0x5a,
                    },
                    &[both],
                );
            }
        })
        .unwrap();

        let mut pool = TransientPool::new();
        let mut rg = RenderGraph::new();
        let cleared = ImageState {
            layout: vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            stage: S::CLEAR,
            access: A::TRANSFER_WRITE,
        };
        let mut h = rg.import_image(&ds, cleared);
        let mut pass = rg.add_pass("draw");
        pass.depth_attachment(&mut h, DepthLoad::Clear(1.0));
        let p = &pipe;
        pass.record(move |pc| {
            pc.begin_rendering();
            draw_left_half_at(pc, p, 0.25);
            pc.end_rendering();
        });
        rg.export_image(h, ImageState::TRANSFER_SRC);
        let compiled = rg.compile().unwrap();
        let b = compiled
            .plan()
            .pass("draw")
            .unwrap()
            .barriers
            .image(h)
            .unwrap();
        assert_eq!(b.aspect, both.aspect_mask, "{format:?}");
        ctx.submit_and_wait(|cmd| execute(compiled, &ctx, cmd, &mut pool, None))
            .unwrap()
            .unwrap();

        let depth = ctx
            .read_image_rgba_f32(&ds, ImageState::TRANSFER_SRC)
            .unwrap();
        // D24: 0.25 is not a multiple of 1 / (2^24 - 1); the nearest code is within one step.
        let step = if format == vk::Format::D24_UNORM_S8_UINT {
            1.0 / 16_777_215.0
        } else {
            0.0
        };
        for (i, t) in depth.chunks(4).enumerate() {
            let x = i as u32 % W;
            let want = if x < W / 2 { 0.25 } else { 1.0 };
            assert!(
                (t[0] - want).abs() <= step,
                "{format:?} depth at ({x}, {}): {} != {want}",
                i as u32 / W,
                t[0]
            );
        }
        let stencil = read_stencil(&ctx, &ds);
        assert_eq!(stencil.len(), (W * H) as usize);
        assert!(
            stencil.iter().all(|&s| s == 0),
            "{format:?}: stencil not cleared by the attachment: {:#x}",
            stencil[0]
        );
        pool.destroy(&ctx);
        ctx.destroy_pipeline(pipe);
        ctx.destroy_image(ds);
    }
    ctx.finish().unwrap();
}

/// Pass 1 (prepass) clears depth to 1 and draws the left half at 0.5. Pass 2 (decals) tests
/// against it read-only (LESS_OR_EQUAL at z = 0.75: only the right half passes) while its
/// fragment shader samples the same depth image, and reads one uniform buffer (written by a
/// transfer pass) in both the vertex stage (z) and the fragment stage (colour). Expected
/// colour: right half = colour + (1, 0, 0, 0) (stored depth 1), left half = the clear (0).
#[test]
fn depth_tested_read_only_and_sampled_with_a_two_stage_uniform() {
    let ctx = test_context("graph_depth_read_only_sampled");
    let depth_format = vk::Format::D32_SFLOAT;
    let color = [0.5f32, 0.25, -1.0, 2.0];
    let z = 0.75f32;
    let out = ctx
        .create_image(&ImageDesc::new(
            "out",
            W,
            H,
            RGBA32F,
            vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::TRANSFER_SRC,
        ))
        .unwrap();
    let prepass = depth_pipeline(&ctx, depth_format);
    let (vs, fs) = (
        common::spirv("ubo_depth.vert.spv"),
        common::spirv("sample_depth.frag.spv"),
    );
    let decal = ctx
        .create_graphics_pipeline(&GraphicsPipelineDesc {
            name: "decal",
            vertex_spirv: &vs,
            fragment_spirv: &fs,
            bindings: &[
                DescriptorBinding {
                    binding: 0,
                    kind: DescriptorKind::UniformBuffer,
                    count: 1,
                    stages: vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
                },
                DescriptorBinding {
                    binding: 1,
                    kind: DescriptorKind::SampledImage,
                    count: 1,
                    stages: vk::ShaderStageFlags::FRAGMENT,
                },
            ],
            push_constant_bytes: 0,
            vertex_stride: 0,
            vertex_attributes: &[],
            color_formats: &[RGBA32F],
            depth_format: Some(depth_format),
            cull: vk::CullModeFlags::NONE,
            depth_test: true,
            depth_write: false,
            blend_additive: false,
            conservative_raster: false,
            specialization: &[],
        })
        .unwrap();
    let sampler = common::nearest_sampler(&ctx);
    let params: Vec<u8> = color
        .iter()
        .chain(&[z, 0.0, 0.0, 0.0])
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let mut pool = TransientPool::new();

    let mut rg = RenderGraph::new();
    let mut ubo = rg.create_buffer(BufferInfo::new("params", params.len() as u64));
    let mut depth = rg.create_image(ImageInfo::new("depth", W, H, depth_format));
    let mut target = rg.create_image(ImageInfo::new("target", W, H, RGBA32F));
    let mut dst = rg.import_image(&out, ImageState::UNDEFINED);

    let mut pass = rg.add_pass("params");
    pass.write(&mut ubo, BufferWrite::TransferDst);
    let (u, bytes) = (ubo, &params);
    pass.record(move |pc| {
        // SAFETY: outside rendering; the buffer has TRANSFER_DST usage and `bytes.len()` bytes
        // (a multiple of 4, under 65536).
        unsafe {
            pc.ctx
                .device()
                .cmd_update_buffer(pc.cmd, pc.buffer(u).raw, 0, bytes)
        };
    });

    let mut pass = rg.add_pass("prepass");
    pass.depth_attachment(&mut depth, DepthLoad::Clear(1.0));
    let p = &prepass;
    pass.record(move |pc| {
        pc.begin_rendering();
        draw_left_half_at(pc, p, 0.5);
        pc.end_rendering();
    });

    let mut pass = rg.add_pass("decals");
    pass.read(&ubo, BufferRead::UniformVertex)
        .read(&ubo, BufferRead::UniformFragment)
        .depth_attachment_read_only(&depth)
        .read(&depth, ImageRead::SampledFragment)
        .color_attachment(&mut target, ColorLoad::Clear([0.0; 4]));
    let (u, dh, p, smp) = (ubo, depth, &decal, &sampler);
    let sampled_layout = Cell::new(vk::ImageLayout::UNDEFINED);
    let seen = &sampled_layout;
    pass.record(move |pc| {
        pc.begin_rendering();
        seen.set(pc.layout(dh));
        let buffer_info = [vk::DescriptorBufferInfo {
            buffer: pc.buffer(u).raw,
            offset: 0,
            range: vk::WHOLE_SIZE,
        }];
        let image_info = [vk::DescriptorImageInfo::default()
            .sampler(smp.raw)
            .image_view(pc.image(dh).view)
            .image_layout(pc.layout(dh))];
        let writes = [
            vk::WriteDescriptorSet::default()
                .dst_binding(0)
                .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                .buffer_info(&buffer_info),
            vk::WriteDescriptorSet::default()
                .dst_binding(1)
                .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                .image_info(&image_info),
        ];
        common::bind(pc, p, &writes);
        // SAFETY: inside the pass's dynamic rendering with `p` bound; the depth image is
        // attached read-only and sampled in the layout the graph put it in.
        unsafe { pc.ctx.device().cmd_draw(pc.cmd, 3, 1, 0, 0) };
        pc.end_rendering();
    });

    let mut pass = rg.add_pass("copy_out");
    pass.read(&target, ImageRead::TransferSrc)
        .write(&mut dst, ImageWrite::TransferDst);
    let (t, o) = (target, dst);
    pass.record(move |pc| common::copy_color(pc, t, o));
    rg.export_image(dst, ImageState::TRANSFER_SRC);
    let compiled = rg.compile().unwrap();
    let plan = compiled.plan();
    let ub = plan.pass("decals").unwrap().barriers.buffer(ubo).unwrap();
    assert_eq!(
        (ub.src_stage, ub.dst_stage, ub.dst_access),
        (
            S::TRANSFER,
            S::VERTEX_SHADER | S::FRAGMENT_SHADER,
            A::UNIFORM_READ
        )
    );
    let db = plan.pass("decals").unwrap().barriers.image(depth).unwrap();
    assert_eq!(
        (db.dst_stage, db.dst_access, db.new_layout),
        (
            S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS | S::FRAGMENT_SHADER,
            A::DEPTH_STENCIL_ATTACHMENT_READ | A::SHADER_SAMPLED_READ,
            vk::ImageLayout::READ_ONLY_OPTIMAL
        )
    );
    ctx.submit_and_wait(|cmd| execute(compiled, &ctx, cmd, &mut pool, None))
        .unwrap()
        .unwrap();
    assert_eq!(sampled_layout.get(), vk::ImageLayout::READ_ONLY_OPTIMAL);

    let texels = ctx
        .read_image_rgba_f32(&out, ImageState::TRANSFER_SRC)
        .unwrap();
    let right = [color[0] + 1.0, color[1], color[2], color[3]];
    for (i, t) in texels.chunks(4).enumerate() {
        let x = i as u32 % W;
        let want = if x < W / 2 { [0.0; 4] } else { right };
        assert_eq!(t, want, "texel ({x}, {})", i as u32 / W);
    }
    pool.destroy(&ctx);
    ctx.destroy_pipeline(prepass);
    ctx.destroy_pipeline(decal);
    ctx.destroy_sampler(sampler);
    ctx.destroy_image(out);
    ctx.finish().unwrap();
}
