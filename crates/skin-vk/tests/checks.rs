//! The safety nets work: leaks are named by `finish`, wrong barriers are captured.

mod common;

use skin_vk::testing::test_context;
use skin_vk::*;

#[test]
fn a_leaked_image_makes_finish_fail_naming_it() {
    let ctx = test_context("leak");
    let kept = ctx
        .create_image(&ImageDesc::new(
            "kept-image",
            8,
            8,
            vk::Format::R8G8B8A8_UNORM,
            vk::ImageUsageFlags::SAMPLED,
        ))
        .unwrap();
    let leaked = ctx
        .create_image(&ImageDesc::new(
            "leaky-image",
            8,
            8,
            vk::Format::R8G8B8A8_UNORM,
            vk::ImageUsageFlags::SAMPLED,
        ))
        .unwrap();
    drop(leaked); // handles forgotten without destroy_image
    ctx.destroy_image(kept);
    match ctx.finish() {
        Err(VkError::Finish { leaked, messages }) => {
            assert_eq!(leaked.len(), 2, "image and its view: {leaked:?}");
            assert!(
                leaked.iter().all(|l| l.contains("leaky-image")),
                "{leaked:?}"
            );
            assert!(
                !leaked.iter().any(|l| l.contains("kept-image")),
                "{leaked:?}"
            );
            // finish destroyed the leaked objects itself, so teardown was clean.
            assert!(messages.is_empty(), "{messages:?}");
        }
        other => panic!("finish must report the leak, got {other:?}"),
    }
}

#[test]
fn reading_an_image_in_the_wrong_layout_is_captured() {
    let ctx = test_context("wrong_layout");
    let img = ctx
        .upload_image(
            &ImageDesc::new(
                "lied-about",
                4,
                4,
                vk::Format::R8G8B8A8_UNORM,
                vk::ImageUsageFlags::TRANSFER_SRC,
            ),
            &[7u8; 64],
        )
        .unwrap();
    // The image is in SHADER_READ_ONLY_OPTIMAL; claim it is in GENERAL.
    let lie = ImageState {
        layout: vk::ImageLayout::GENERAL,
        ..ImageState::SHADER_READ
    };
    let _ = ctx.read_image_rgba_f32(&img, lie);
    let messages = ctx.take_validation_messages();
    assert!(!messages.is_empty(), "the layout mismatch must be reported");
    assert!(
        messages.iter().any(|m| m.severity == Severity::Error
            && m.message
                .contains("VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL")),
        "{messages:#?}"
    );
    ctx.destroy_image(img);
    common::finish(ctx);
}

#[test]
fn a_missing_barrier_is_a_captured_sync_hazard() {
    let ctx = test_context("missing_barrier");
    let size = 256u64;
    let src = ctx
        .create_buffer(&BufferDesc {
            name: "hazard-src".into(),
            size,
            usage: vk::BufferUsageFlags::TRANSFER_DST | vk::BufferUsageFlags::TRANSFER_SRC,
            location: MemoryLocation::GpuOnly,
        })
        .unwrap();
    let dst = ctx
        .create_buffer(&BufferDesc {
            name: "hazard-dst".into(),
            size,
            usage: vk::BufferUsageFlags::TRANSFER_DST,
            location: MemoryLocation::GpuToCpu,
        })
        .unwrap();
    ctx.submit_and_wait(|cmd| {
        let region = [vk::BufferCopy::default().size(size)];
        // SAFETY: valid commands; the missing fill->copy barrier is the point of the test.
        unsafe {
            ctx.device()
                .cmd_fill_buffer(cmd, src.raw, 0, vk::WHOLE_SIZE, 0x1234_5678);
            ctx.device().cmd_copy_buffer(cmd, src.raw, dst.raw, &region);
        }
    })
    .unwrap();
    let messages = ctx.take_validation_messages();
    assert!(
        !messages.is_empty(),
        "synchronization validation must flag the fill->copy hazard"
    );
    for m in &messages {
        assert!(
            m.id.contains("SYNC-HAZARD-READ-AFTER-WRITE"),
            "unexpected message {m}"
        );
        assert!(
            m.message.contains("hazard-src"),
            "messages name objects: {m}"
        );
    }
    ctx.destroy_buffer(dst);
    ctx.destroy_buffer(src);
    common::finish(ctx);
}

#[test]
fn finish_fails_on_an_uncleared_validation_message() {
    let ctx = test_context("uncleared_message");
    let buf = ctx
        .create_buffer(&BufferDesc {
            name: "twice-written".into(),
            size: 64,
            usage: vk::BufferUsageFlags::TRANSFER_DST,
            location: MemoryLocation::GpuOnly,
        })
        .unwrap();
    ctx.submit_and_wait(|cmd| {
        // SAFETY: valid commands; the missing barrier between the two writes is deliberate.
        unsafe {
            ctx.device()
                .cmd_fill_buffer(cmd, buf.raw, 0, vk::WHOLE_SIZE, 1);
            ctx.device()
                .cmd_fill_buffer(cmd, buf.raw, 0, vk::WHOLE_SIZE, 2);
        }
    })
    .unwrap();
    ctx.destroy_buffer(buf);
    match ctx.finish() {
        Err(VkError::Finish { leaked, messages }) => {
            assert!(leaked.is_empty(), "{leaked:?}");
            assert!(
                messages
                    .iter()
                    .any(|m| m.id.contains("SYNC-HAZARD-WRITE-AFTER-WRITE")),
                "{messages:#?}"
            );
        }
        other => panic!("finish must fail on a captured message, got {other:?}"),
    }
}
