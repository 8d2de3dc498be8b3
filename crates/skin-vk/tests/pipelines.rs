//! Compute and graphics pipelines with push descriptors, push constants and specialization
//! constants, timed with GpuTimer.

mod common;

use skin_vk::testing::test_context;
use skin_vk::*;

/// `fill.comp`'s one binding: the storage image it writes.
const FILL_BINDINGS: [DescriptorBinding; 1] = [DescriptorBinding {
    binding: 0,
    kind: DescriptorKind::StorageImage,
    count: 1,
    stages: vk::ShaderStageFlags::COMPUTE,
}];

/// The fill pattern's size: not a multiple of the 8x8 work group, so the shader's bounds check
/// matters; and its scale, a power of two, so that x * scale is exact in f32.
const FILL: (u32, u32, f32) = (37, 21, 0.125);

/// Runs `fill.comp` over a `FILL`-sized RGBA32F image with `specialization`, timed; returns the
/// image read back and the timer's scopes.
fn run_fill(ctx: &Context, specialization: &[u32]) -> (Vec<f32>, Vec<(String, f64)>) {
    let (w, h, scale) = FILL;
    let img = ctx
        .create_image(&ImageDesc::new(
            "fill-target",
            w,
            h,
            vk::Format::R32G32B32A32_SFLOAT,
            vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC,
        ))
        .unwrap();
    let spirv = common::spirv("fill.comp.spv");
    let bindings = FILL_BINDINGS;
    let pipe = ctx
        .create_compute_pipeline(&ComputePipelineDesc {
            name: "fill",
            spirv: &spirv,
            bindings: &bindings,
            push_constant_bytes: 4,
            specialization,
        })
        .unwrap();
    let mut timer = GpuTimer::new(ctx, 4).unwrap();
    ctx.submit_and_wait(|cmd| {
        timer.reset(ctx, cmd);
        timer.begin(ctx, cmd, "fill");
        ctx.cmd_begin_label(cmd, "fill");
        common::barrier(
            ctx,
            cmd,
            &img,
            ImageState::UNDEFINED,
            ImageState::COMPUTE_STORAGE_WRITE,
        );
        let image_info = [vk::DescriptorImageInfo::default()
            .image_view(img.view)
            .image_layout(vk::ImageLayout::GENERAL)];
        let writes = [vk::WriteDescriptorSet::default()
            .dst_binding(0)
            .descriptor_type(vk::DescriptorType::STORAGE_IMAGE)
            .image_info(&image_info)];
        // SAFETY: `cmd` is recording; the pipeline, layout and image view are live; the push
        // constant range is 4 bytes for COMPUTE.
        unsafe {
            ctx.device()
                .cmd_bind_pipeline(cmd, pipe.bind_point, pipe.raw);
            ctx.push_descriptor().cmd_push_descriptor_set(
                cmd,
                pipe.bind_point,
                pipe.layout,
                0,
                &writes,
            );
            ctx.device().cmd_push_constants(
                cmd,
                pipe.layout,
                pipe.push_constant_stages,
                0,
                &scale.to_le_bytes(),
            );
            ctx.device()
                .cmd_dispatch(cmd, w.div_ceil(8), h.div_ceil(8), 1);
        }
        ctx.cmd_end_label(cmd);
        timer.end(ctx, cmd);
    })
    .unwrap();
    let times = timer.resolve(ctx).unwrap();
    let back = ctx
        .read_image_rgba_f32(&img, ImageState::COMPUTE_STORAGE_WRITE)
        .unwrap();
    timer.destroy(ctx);
    ctx.destroy_pipeline(pipe);
    ctx.destroy_image(img);
    (back, times)
}

/// `fill.comp`'s texel (x, y) with its constants OFFSET and CHECKER.
fn fill_texel(x: u32, y: u32, offset: i32, checker: bool) -> [f32; 4] {
    let scale = FILL.2;
    let check = if checker { ((x + y) % 2) as f32 } else { 1.0 };
    [
        x as f32 * scale + offset as f32,
        y as f32 * scale,
        check,
        scale,
    ]
}

fn assert_fill(back: &[f32], offset: i32, checker: bool) {
    let (w, h, _) = FILL;
    for y in 0..h {
        for x in 0..w {
            let i = ((y * w + x) * 4) as usize;
            let want = fill_texel(x, y, offset, checker);
            assert_eq!(&back[i..i + 4], &want, "texel ({x}, {y})");
        }
    }
}

#[test]
fn compute_fills_an_image_with_the_expected_pattern_and_is_timed() {
    let ctx = test_context("compute_fill");
    let (back, times) = run_fill(&ctx, &[]);
    eprintln!("GPU times: {times:?}");
    assert_eq!(times.len(), 1);
    assert_eq!(times[0].0, "fill");
    assert!(times[0].1 > 0.0, "dispatch took {} ms", times[0].1);
    assert!(times[0].1 < 10_000.0, "dispatch took {} ms", times[0].1);
    // Without specialization the constants keep their defaults (OFFSET 0, CHECKER true).
    assert_fill(&back, 0, true);
    common::finish(ctx);
}

/// Specialization constants reach the shader: `constant_id = i` is `specialization[i]`, an int
/// as its two's complement bits (-5) and a bool as 0 / nonzero.
#[test]
fn specialization_constants_set_the_shader_constants() {
    let ctx = test_context("compute_specialized");
    let (back, _) = run_fill(&ctx, &[(-5i32) as u32, 0]);
    assert_fill(&back, -5, false);
    let (back, _) = run_fill(&ctx, &[7, 1]);
    assert_fill(&back, 7, true);
    common::finish(ctx);
}

#[test]
fn additive_draws_with_depth_accumulate_exactly() {
    let ctx = test_context("graphics_additive");
    let (w, h) = (48u32, 32u32);
    let color_format = vk::Format::R16G16B16A16_SFLOAT;
    let depth_format = vk::Format::D32_SFLOAT;
    let color = ctx
        .create_image(&ImageDesc::new(
            "hdr-target",
            w,
            h,
            color_format,
            vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
        ))
        .unwrap();
    let depth = ctx
        .create_image(&ImageDesc::new(
            "depth-target",
            w,
            h,
            depth_format,
            vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
        ))
        .unwrap();
    let vs = common::spirv("fullscreen.vert.spv");
    let fs = common::spirv("color.frag.spv");
    let pipe = ctx
        .create_graphics_pipeline(&GraphicsPipelineDesc {
            name: "additive",
            vertex_spirv: &vs,
            fragment_spirv: &fs,
            bindings: &[],
            push_constant_bytes: 16,
            vertex_stride: 0,
            vertex_attributes: &[],
            color_formats: &[color_format],
            depth_format: Some(depth_format),
            // The gl_VertexIndex triangle is clockwise in framebuffer space (back-facing).
            cull: vk::CullModeFlags::NONE,
            depth_test: true,
            depth_write: true,
            blend_additive: true,
            conservative_raster: true,
            specialization: &[],
        })
        .unwrap();
    // Dyadic values: every sum below is exact in half precision.
    let clear = [0.25f32, 0.5, 0.0, 1.0];
    let add = [0.5f32, 0.25, 0.125, 1.0];
    let color_rw = ImageState {
        access: vk::AccessFlags2::COLOR_ATTACHMENT_READ | vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
        ..ImageState::COLOR_ATTACHMENT
    };
    let depth_rw = ImageState {
        access: vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ
            | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE,
        ..ImageState::DEPTH_ATTACHMENT
    };
    ctx.submit_and_wait(|cmd| {
        common::barrier(&ctx, cmd, &color, ImageState::UNDEFINED, color_rw);
        common::barrier(&ctx, cmd, &depth, ImageState::UNDEFINED, depth_rw);
        let color_att = [vk::RenderingAttachmentInfo::default()
            .image_view(color.view)
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .clear_value(vk::ClearValue {
                color: vk::ClearColorValue { float32: clear },
            })];
        let depth_att = vk::RenderingAttachmentInfo::default()
            .image_view(depth.view)
            .image_layout(ImageState::DEPTH_ATTACHMENT.layout)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .clear_value(vk::ClearValue {
                depth_stencil: vk::ClearDepthStencilValue {
                    depth: 1.0,
                    stencil: 0,
                },
            });
        let area = vk::Rect2D {
            offset: vk::Offset2D::default(),
            extent: color.extent(),
        };
        let rendering = vk::RenderingInfo::default()
            .render_area(area)
            .layer_count(1)
            .color_attachments(&color_att)
            .depth_attachment(&depth_att);
        let push: Vec<u8> = add.iter().flat_map(|v| v.to_le_bytes()).collect();
        ctx.cmd_begin_label(cmd, "two additive triangles");
        // SAFETY: `cmd` is recording; attachments are in the layouts named; viewport/scissor
        // are dynamic state set before drawing.
        unsafe {
            let d = ctx.device();
            d.cmd_begin_rendering(cmd, &rendering);
            d.cmd_bind_pipeline(cmd, pipe.bind_point, pipe.raw);
            d.cmd_set_viewport(
                cmd,
                0,
                &[vk::Viewport {
                    x: 0.0,
                    y: 0.0,
                    width: w as f32,
                    height: h as f32,
                    min_depth: 0.0,
                    max_depth: 1.0,
                }],
            );
            d.cmd_set_scissor(cmd, 0, &[area]);
            d.cmd_push_constants(cmd, pipe.layout, pipe.push_constant_stages, 0, &push);
            d.cmd_draw(cmd, 3, 1, 0, 0);
            // Same depth (0.25): passes LESS_OR_EQUAL, blends again.
            d.cmd_draw(cmd, 3, 1, 0, 0);
            d.cmd_end_rendering(cmd);
        }
        ctx.cmd_end_label(cmd);
    })
    .unwrap();
    let rgba = ctx
        .read_image_rgba_f32(&color, ImageState::COLOR_ATTACHMENT)
        .unwrap();
    let want: Vec<f32> = (0..4).map(|c| clear[c] + 2.0 * add[c]).collect();
    assert_eq!(want, vec![1.25, 1.0, 0.25, 3.0]);
    for (i, px) in rgba.chunks(4).enumerate() {
        assert_eq!(px, &want[..], "pixel {i}");
    }
    let z = ctx
        .read_image_rgba_f32(&depth, ImageState::DEPTH_ATTACHMENT)
        .unwrap();
    for (i, px) in z.chunks(4).enumerate() {
        assert_eq!(px, &[0.25, 0.0, 0.0, 1.0], "depth pixel {i}");
    }
    ctx.destroy_pipeline(pipe);
    ctx.destroy_image(depth);
    ctx.destroy_image(color);
    common::finish(ctx);
}

/// Every pipeline is created with the context's one pipeline cache: after two compute pipelines
/// its data is a `VkPipelineCacheHeaderVersionOne` for this device (header size at least 32,
/// version 1, the device's vendor and device ids and `pipelineCacheUUID`; Vulkan spec
/// "Pipeline Cache Header"), and `pipeline_creation` counts the two creation calls.
#[test]
fn pipelines_share_the_context_cache_and_are_counted() {
    let ctx = test_context("pipeline_cache");
    assert_eq!(ctx.pipeline_creation().pipelines, 0);
    let spirv = common::spirv("fill.comp.spv");
    let bindings = FILL_BINDINGS;
    let desc = ComputePipelineDesc {
        name: "fill",
        spirv: &spirv,
        bindings: &bindings,
        push_constant_bytes: 4,
        specialization: &[],
    };
    let a = ctx.create_compute_pipeline(&desc).unwrap();
    let b = ctx.create_compute_pipeline(&desc).unwrap();
    let made = ctx.pipeline_creation();
    assert_eq!(made.pipelines, 2);
    assert!(made.time > std::time::Duration::ZERO, "{made:?}");
    let data = ctx.pipeline_cache_data().unwrap();
    let word = |i: usize| u32::from_le_bytes(data[4 * i..4 * i + 4].try_into().unwrap());
    assert!(data.len() >= 32, "{} bytes", data.len());
    let info = ctx.device_info();
    assert!(
        word(0) >= 32 && word(0) as usize <= data.len(),
        "header size {}",
        word(0)
    );
    assert_eq!(word(1), 1, "VK_PIPELINE_CACHE_HEADER_VERSION_ONE");
    assert_eq!((word(2), word(3)), (info.vendor_id, info.device_id));
    assert_eq!(data[16..32], info.pipeline_cache_uuid);
    eprintln!(
        "pipeline cache: {} bytes after 2 pipelines created in {:?} ({})",
        data.len(),
        made.time,
        info.name
    );
    ctx.destroy_pipeline(a);
    ctx.destroy_pipeline(b);
    common::finish(ctx);
}
