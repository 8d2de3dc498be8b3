//! Uploads and readbacks: buffers through a host buffer, images in every supported format.

mod common;

use half::f16;
use skin_vk::testing::test_context;
use skin_vk::*;

/// Deterministic pseudo-random bytes (xorshift32).
fn bytes(n: usize, seed: u32) -> Vec<u8> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 17;
            s ^= s << 5;
            (s >> 24) as u8
        })
        .collect()
}

#[test]
fn buffer_upload_and_readback_round_trip() {
    let ctx = test_context("buffer_round_trip");
    let data = bytes(4099, 7);
    let before = ctx.allocation_count();
    let buf = ctx
        .upload_buffer(
            "ssbo",
            vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_SRC,
            &data,
        )
        .unwrap();
    // The device buffer plus its staging buffer.
    assert_eq!(ctx.allocation_count() - before, 2);
    let back = ctx
        .read_buffer(
            &buf,
            vk::PipelineStageFlags2::COPY,
            vk::AccessFlags2::TRANSFER_WRITE,
        )
        .unwrap();
    assert_eq!(back, data);

    // GPU copy into a host-visible (GpuToCpu) buffer, read through its mapping.
    let host = ctx
        .create_buffer(&BufferDesc {
            name: "host-readback".into(),
            size: data.len() as u64,
            usage: vk::BufferUsageFlags::TRANSFER_DST,
            location: MemoryLocation::GpuToCpu,
        })
        .unwrap();
    ctx.submit_and_wait(|cmd| {
        ctx.cmd_begin_label(cmd, "copy to host buffer");
        let region = [vk::BufferCopy::default().size(data.len() as u64)];
        // SAFETY: both buffers are live with matching usages; upload made `buf` readable by COPY.
        unsafe {
            ctx.device()
                .cmd_copy_buffer(cmd, buf.raw, host.raw, &region)
        };
        ctx.cmd_end_label(cmd);
    })
    .unwrap();
    let mapped = ctx
        .read_buffer(
            &host,
            vk::PipelineStageFlags2::COPY,
            vk::AccessFlags2::TRANSFER_WRITE,
        )
        .unwrap();
    assert_eq!(mapped, data);
    assert_eq!(host.mapped_slice().unwrap(), &data[..]);
    ctx.destroy_buffer(host);
    ctx.destroy_buffer(buf);
    assert_eq!(ctx.live_object_count(), 0);
    common::finish(ctx);
}

/// Upload `texels` as `format`, read back, compare with `expected` RGBA bit for bit.
fn round_trip(ctx: &Context, format: vk::Format, w: u32, h: u32, texels: &[u8], expected: &[f32]) {
    let desc = ImageDesc::new(
        format!("{format:?}"),
        w,
        h,
        format,
        vk::ImageUsageFlags::TRANSFER_SRC,
    );
    let img = ctx.upload_image(&desc, texels).unwrap();
    let back = ctx
        .read_image_rgba_f32(&img, ImageState::SHADER_READ)
        .unwrap();
    assert_eq!(back.len(), (w * h * 4) as usize, "{format:?}");
    for (i, (a, b)) in expected.iter().zip(&back).enumerate() {
        assert!(
            a.to_bits() == b.to_bits(),
            "{format:?} texel {} channel {}: expected {a}, read {b}",
            i / 4,
            i % 4
        );
    }
    // Reading twice works: the image was returned to SHADER_READ.
    let again = ctx
        .read_image_rgba_f32(&img, ImageState::SHADER_READ)
        .unwrap();
    assert_eq!(again, back);
    ctx.destroy_image(img);
}

/// Expand `n`-channel values to RGBA with the Vulkan defaults (0, 0, 1).
fn expand(values: &[f32], n: usize) -> Vec<f32> {
    values
        .chunks(n)
        .flat_map(|c| {
            let mut p = [0.0, 0.0, 0.0, 1.0];
            p[..n].copy_from_slice(c);
            p
        })
        .collect()
}

#[test]
fn image_upload_and_readback_is_exact_for_every_format() {
    let ctx = test_context("image_round_trip");
    let (w, h) = (19, 13);
    let n = (w * h) as usize;

    // 8-bit UNORM: value = byte / 255.
    let raw = bytes(n * 4, 1);
    let want: Vec<f32> = raw.iter().map(|&b| b as f32 / 255.0).collect();
    round_trip(&ctx, vk::Format::R8G8B8A8_UNORM, w, h, &raw, &want);

    // 8-bit sRGB: colour channels decoded with IEC 61966-2-1, alpha linear.
    let want: Vec<f32> = raw
        .iter()
        .enumerate()
        .map(|(i, &b)| {
            let c = b as f32 / 255.0;
            if i % 4 == 3 {
                c
            } else if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            }
        })
        .collect();
    round_trip(&ctx, vk::Format::R8G8B8A8_SRGB, w, h, &raw, &want);

    // Floats: random finite values; halves built from random bit patterns (NaN/Inf excluded).
    let floats: Vec<f32> = (0..n * 4)
        .map(|i| ((i as f32) * 0.618_034).sin() * 1000.0 / (1.0 + i as f32))
        .collect();
    let halves: Vec<f16> = bytes(n * 8, 3)
        .chunks(2)
        .map(|b| {
            let h = f16::from_le_bytes([b[0], b[1]]);
            if h.is_finite() {
                h
            } else {
                f16::from_f32(0.5)
            }
        })
        .collect();
    for channels in [1usize, 2, 4] {
        let (f32fmt, f16fmt) = match channels {
            1 => (vk::Format::R32_SFLOAT, vk::Format::R16_SFLOAT),
            2 => (vk::Format::R32G32_SFLOAT, vk::Format::R16G16_SFLOAT),
            _ => (
                vk::Format::R32G32B32A32_SFLOAT,
                vk::Format::R16G16B16A16_SFLOAT,
            ),
        };
        let vals = &floats[..n * channels];
        let raw: Vec<u8> = vals.iter().flat_map(|v| v.to_le_bytes()).collect();
        round_trip(&ctx, f32fmt, w, h, &raw, &expand(vals, channels));

        let hv = &halves[..n * channels];
        let raw: Vec<u8> = hv.iter().flat_map(|v| v.to_le_bytes()).collect();
        let widened: Vec<f32> = hv.iter().map(|v| v.to_f32()).collect();
        round_trip(&ctx, f16fmt, w, h, &raw, &expand(&widened, channels));
    }

    // Depth: D32_SFLOAT values in [0, 1] (the only range a depth copy accepts).
    let depth: Vec<f32> = (0..n).map(|i| i as f32 / n as f32).collect();
    let raw: Vec<u8> = depth.iter().flat_map(|v| v.to_le_bytes()).collect();
    round_trip(&ctx, vk::Format::D32_SFLOAT, w, h, &raw, &expand(&depth, 1));
    common::finish(ctx);
}

#[test]
fn mip_chain_upload_averages_a_checkerboard() {
    // A 2x2-texel checkerboard of 0 and 1: every texel of mip 1 is the box-filtered average,
    // exactly 0.5, for a linear blit that halves each dimension.
    let ctx = test_context("mip_chain");
    let (w, h) = (16u32, 8u32);
    let mut texels = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let v = if (x + y) % 2 == 0 { 1.0f32 } else { 0.0 };
            for c in [v, v, v, 1.0] {
                texels.extend_from_slice(&c.to_le_bytes());
            }
        }
    }
    let mut desc = ImageDesc::new(
        "mips",
        w,
        h,
        vk::Format::R32G32B32A32_SFLOAT,
        vk::ImageUsageFlags::TRANSFER_SRC,
    );
    desc.mip_levels = 4;
    let props = unsafe {
        // SAFETY: format query on the context's physical device.
        ctx.instance()
            .get_physical_device_format_properties(ctx.physical_device(), desc.format)
    };
    if !props
        .optimal_tiling_features
        .contains(vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR)
    {
        // Then upload must refuse with a typed error rather than produce garbage.
        assert!(ctx.upload_image(&desc, &texels).is_err());
        common::finish(ctx);
        return;
    }
    let img = ctx.upload_image(&desc, &texels).unwrap();
    // readback reads mip 0 only: copy mip 1 1:1 into a one-mip image and read that.
    let mip1 = ctx
        .create_image(&ImageDesc::new(
            "mip1",
            w / 2,
            h / 2,
            desc.format,
            vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::TRANSFER_SRC,
        ))
        .unwrap();
    ctx.submit_and_wait(|cmd| {
        let src_state = ImageState::SHADER_READ;
        let to_src = ImageState {
            layout: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            stage: vk::PipelineStageFlags2::COPY,
            access: vk::AccessFlags2::TRANSFER_READ,
        };
        let to_dst = ImageState {
            layout: vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            stage: vk::PipelineStageFlags2::COPY,
            access: vk::AccessFlags2::TRANSFER_WRITE,
        };
        common::barrier(&ctx, cmd, &img, src_state, to_src);
        common::barrier(&ctx, cmd, &mip1, ImageState::UNDEFINED, to_dst);
        let layers = |m| vk::ImageSubresourceLayers {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            mip_level: m,
            base_array_layer: 0,
            layer_count: 1,
        };
        let region = [vk::ImageCopy {
            src_subresource: layers(1),
            src_offset: vk::Offset3D::default(),
            dst_subresource: layers(0),
            dst_offset: vk::Offset3D::default(),
            extent: vk::Extent3D {
                width: w / 2,
                height: h / 2,
                depth: 1,
            },
        }];
        // SAFETY: layouts set by the barriers above; extents match mip 1.
        unsafe {
            ctx.device().cmd_copy_image(
                cmd,
                img.raw,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                mip1.raw,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &region,
            )
        };
        common::barrier(&ctx, cmd, &mip1, to_dst, to_src);
    })
    .unwrap();
    let back = ctx
        .read_image_rgba_f32(
            &mip1,
            ImageState {
                layout: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                stage: vk::PipelineStageFlags2::COPY,
                access: vk::AccessFlags2::NONE,
            },
        )
        .unwrap();
    for px in back.chunks(4) {
        for c in &px[..3] {
            assert!((c - 0.5).abs() < 1e-6, "mip 1 texel {px:?}");
        }
        assert_eq!(px[3], 1.0);
    }
    ctx.destroy_image(mip1);
    ctx.destroy_image(img);
    common::finish(ctx);
}

#[test]
fn bad_inputs_are_typed_errors() {
    let ctx = test_context("bad_inputs");
    let err = ctx
        .upload_image(
            &ImageDesc::new(
                "short",
                4,
                4,
                vk::Format::R8G8B8A8_UNORM,
                vk::ImageUsageFlags::SAMPLED,
            ),
            &[0u8; 10],
        )
        .unwrap_err();
    assert!(
        err.to_string().contains("texels") && err.to_string().contains("short"),
        "{err}"
    );
    let err = ctx
        .create_image(&ImageDesc::new(
            "empty",
            0,
            4,
            vk::Format::R8G8B8A8_UNORM,
            vk::ImageUsageFlags::SAMPLED,
        ))
        .unwrap_err();
    assert!(err.to_string().contains("width"), "{err}");
    let err = ctx
        .create_buffer(&BufferDesc {
            name: "zero".into(),
            size: 0,
            usage: vk::BufferUsageFlags::STORAGE_BUFFER,
            location: MemoryLocation::GpuOnly,
        })
        .unwrap_err();
    assert!(err.to_string().contains("size"), "{err}");
    let img = ctx
        .upload_image(
            &ImageDesc::new(
                "no-transfer-src",
                2,
                2,
                vk::Format::R8G8B8A8_UNORM,
                vk::ImageUsageFlags::SAMPLED,
            ),
            &[0u8; 16],
        )
        .unwrap();
    let err = ctx
        .read_image_rgba_f32(&img, ImageState::SHADER_READ)
        .unwrap_err();
    assert!(err.to_string().contains("TRANSFER_SRC"), "{err}");
    ctx.destroy_image(img);
    common::finish(ctx);
}
