//! Context creation/destruction, device info, engine-owned handles.

mod common;

use skin_vk::testing::test_context;
use skin_vk::*;

#[test]
fn create_and_finish_a_validated_context() {
    let ctx = test_context("create_and_finish");
    let info = ctx.device_info();
    eprintln!(
        "device {:?} driver {:?} ({:?}) api {} timestamp period {} ns",
        info.name,
        info.driver_name,
        info.driver_info,
        info.api_version_string(),
        info.timestamp_period_ns
    );
    assert!(info.api_version >= vk::API_VERSION_1_3);
    // Vulkan 1.3 guarantees at least 128 bytes of push constants and 32 push descriptors
    // (VK_KHR_push_descriptor: maxPushDescriptors >= 32).
    assert!(info.max_push_constants_size >= 128);
    assert!(info.max_push_descriptors >= 32);
    assert!(ctx.debug_utils().is_some());
    assert_eq!(ctx.ownership(), Ownership::Owned);
    assert_eq!(ctx.allocation_count(), 0);
    assert_eq!(ctx.live_object_count(), 0);
    common::finish(ctx);
}

#[test]
fn device_selection_by_name_and_index() {
    skin_vk::testing::ensure_xdg_runtime_dir();
    let first = test_context("select_default");
    let name = first.device_info().name.clone();
    common::finish(first);
    // A case-changed substring of the default device's name selects it.
    let needle = name[..name.len().min(6)].to_uppercase();
    let by_name = Context::new(&ContextDesc {
        app_name: "select_name".into(),
        validation: Validation::Sync,
        device: DeviceSelector::NameContains(needle),
    })
    .unwrap();
    assert_eq!(by_name.device_info().name, name);
    common::finish(by_name);
    // A name no device has is a typed error that names the selector.
    let err = Context::new(&ContextDesc {
        app_name: "select_none".into(),
        validation: Validation::Sync,
        device: DeviceSelector::NameContains("no-such-gpu-xyz".into()),
    })
    .err()
    .expect("no device matches");
    assert!(matches!(err, VkError::NoSuitableDevice { .. }));
    assert!(err.to_string().contains("no-such-gpu-xyz"), "{err}");
    let err = Context::new(&ContextDesc {
        app_name: "select_index".into(),
        validation: Validation::Sync,
        device: DeviceSelector::Index(999),
    })
    .err()
    .expect("index out of range");
    assert!(err.to_string().contains("999"), "{err}");
}

#[test]
fn external_handles_are_never_destroyed_by_the_wrapper() {
    let owner = test_context("external_owner");
    let ext = ExternalHandles {
        entry: owner.entry().clone(),
        instance: owner.instance().clone(),
        physical_device: owner.physical_device(),
        device: owner.device().clone(),
        queue: owner.queue(),
        queue_family: owner.queue_family(),
        debug_utils_enabled: true,
    };
    // SAFETY: the handles come from a live context that outlives the wrapper.
    let wrapped = unsafe { Context::from_external(ext) }.unwrap();
    assert_eq!(wrapped.ownership(), Ownership::External);
    let texels: Vec<u8> = (0..16 * 8 * 4).map(|i| (i * 7 % 256) as u8).collect();
    let img = wrapped
        .upload_image(
            &ImageDesc::new(
                "external-img",
                16,
                8,
                vk::Format::R8G8B8A8_UNORM,
                vk::ImageUsageFlags::TRANSFER_SRC,
            ),
            &texels,
        )
        .unwrap();
    let back = wrapped
        .read_image_rgba_f32(&img, ImageState::SHADER_READ)
        .unwrap();
    let want: Vec<f32> = texels.iter().map(|&b| b as f32 / 255.0).collect();
    assert_eq!(back, want);
    wrapped.destroy_image(img);
    common::finish(wrapped);
    // The device and instance still work: the wrapper did not destroy them. (Any misuse would
    // be reported by the owner's validation messenger and fail its finish.)
    let buf = owner
        .upload_buffer(
            "after-wrapper",
            vk::BufferUsageFlags::TRANSFER_SRC,
            &[1, 2, 3, 4],
        )
        .unwrap();
    let bytes = owner
        .read_buffer(
            &buf,
            vk::PipelineStageFlags2::COPY,
            vk::AccessFlags2::TRANSFER_WRITE,
        )
        .unwrap();
    assert_eq!(bytes, vec![1, 2, 3, 4]);
    owner.destroy_buffer(buf);
    common::finish(owner);
}

#[test]
fn core_validation_only_and_drop_without_finish_are_clean() {
    skin_vk::testing::ensure_xdg_runtime_dir();
    let ctx = Context::new(&ContextDesc {
        app_name: "validation_on".into(),
        validation: Validation::On,
        device: DeviceSelector::Default,
    })
    .unwrap();
    common::finish(ctx);
    // Dropping a context that still owns a buffer must destroy both without crashing
    // (it prints a loud warning instead of checking).
    let ctx = test_context("dropped");
    let buf = ctx
        .upload_buffer(
            "dropped-buffer",
            vk::BufferUsageFlags::VERTEX_BUFFER,
            &[0u8; 64],
        )
        .unwrap();
    assert_eq!(ctx.live_object_count(), 1);
    std::mem::forget(buf);
    drop(ctx);
}
