//! An "engine" for the misuse table and the call-sequence fuzzer: a skin_vk context (sync
//! validation, its messenger sees everything) whose raw handles make a skin context, a target image
//! and a command buffer of its own, and teardown that checks nothing leaked and nothing was reported.

use std::ptr;

use ash::vk;
use skin_capi::*;
use skin_vk::{Context, Image, ImageDesc};

use super::expect_ok;

pub struct World {
    /// What the owner enabled, kept alive for [`World::handles`].
    features: Box<vk::PhysicalDeviceVulkan13Features<'static>>,
    extensions: Box<[*const std::ffi::c_char; 1]>,
    pub owner: Context,
    pub ctx: *mut SkinContext,
    pub image: Image,
    pub pool: vk::CommandPool,
    pub cmd: vk::CommandBuffer,
}

pub const TARGET_SIZE: u32 = 32;

/// A 32 x 32 plane scene that renders quickly: [`super::PLANE_SCENE`] at half the size, with
/// 64-texel maps and the default profile.
pub static SMALL_SCENE: std::sync::LazyLock<String> = std::sync::LazyLock::new(|| {
    let small = super::PLANE_SCENE
        .replace("width = 64\nheight = 64", "width = 32\nheight = 32")
        .replace(
            "irradiance_size = 128\nshadow_size = 128",
            "irradiance_size = 64\nshadow_size = 64",
        )
        .replace("profile = \"dipole\"\n", "");
    assert!(
        small.contains("width = 32")
            && small.contains("shadow_size = 64")
            && !small.contains("profile"),
        "PLANE_SCENE changed: update SMALL_SCENE's edits"
    );
    small
});

/// The handles of `owner`'s instance, device and queue, with what it enabled.
fn external_handles(
    owner: &Context,
    features: &vk::PhysicalDeviceVulkan13Features<'static>,
    extensions: &[*const std::ffi::c_char; 1],
) -> SkinExternalHandles {
    SkinExternalHandles {
        get_instance_proc_addr: Some(owner.entry().static_fn().get_instance_proc_addr),
        instance: owner.instance().handle(),
        instance_api_version: vk::API_VERSION_1_3,
        physical_device: owner.physical_device(),
        device: owner.device().handle(),
        queue: owner.queue(),
        queue_family: owner.queue_family(),
        enabled_device_extensions: extensions.as_ptr(),
        enabled_device_extension_count: extensions.len() as u32,
        debug_utils_enabled: 1,
        enabled_features: (features as *const vk::PhysicalDeviceVulkan13Features).cast(),
        ..Default::default()
    }
}

impl World {
    pub fn new(name: &str) -> World {
        let owner = skin_vk::testing::test_context(name);
        let features = Box::new(
            vk::PhysicalDeviceVulkan13Features::default()
                .synchronization2(true)
                .dynamic_rendering(true),
        );
        let extensions = Box::new([ash::khr::push_descriptor::NAME.as_ptr()]);
        let handles = external_handles(&owner, &features, &extensions);
        let mut ctx = ptr::null_mut();
        // SAFETY: the handles come from `owner`, which outlives the context (World::finish).
        expect_ok(unsafe { skin_context_create_external(&handles, &mut ctx) });
        let image = owner
            .create_image(&ImageDesc::new(
                "world target",
                TARGET_SIZE,
                TARGET_SIZE,
                vk::Format::R16G16B16A16_SFLOAT,
                vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
            ))
            .expect("target image");
        // SAFETY: plain object creation on the owner's live device.
        let (pool, cmd) = unsafe {
            let pool = owner
                .device()
                .create_command_pool(
                    &vk::CommandPoolCreateInfo::default()
                        .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER)
                        .queue_family_index(owner.queue_family()),
                    None,
                )
                .expect("command pool");
            let cmd = owner
                .device()
                .allocate_command_buffers(
                    &vk::CommandBufferAllocateInfo::default()
                        .command_pool(pool)
                        .command_buffer_count(1),
                )
                .expect("command buffer")[0];
            (pool, cmd)
        };
        World {
            features,
            extensions,
            owner,
            ctx,
            image,
            pool,
            cmd,
        }
    }

    /// The engine's handles and what it enabled, as the world's context was made with.
    pub fn handles(&self) -> SkinExternalHandles {
        external_handles(&self.owner, &self.features, &self.extensions)
    }

    /// A renderer for [`SMALL_SCENE`].
    pub fn renderer(&self) -> *mut SkinRenderer {
        super::renderer_from_toml(self.ctx, &SMALL_SCENE)
    }

    /// A valid target: the world's image, discarded and cleared each frame; its previous (and
    /// next) use is a colour attachment write, so frames into it are ordered on the queue.
    pub fn target(&self) -> SkinFrameTarget {
        let colour = SkinImageState {
            layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL.as_raw(),
            reserved: 0,
            stage_mask: vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT.as_raw(),
            access_mask: vk::AccessFlags2::COLOR_ATTACHMENT_WRITE.as_raw(),
        };
        SkinFrameTarget {
            image: self.image.raw,
            view: self.image.view,
            format: vk::Format::R16G16B16A16_SFLOAT.as_raw(),
            usage: (vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC)
                .as_raw(),
            width: TARGET_SIZE,
            height: TARGET_SIZE,
            initial: SkinImageState {
                layout: vk::ImageLayout::UNDEFINED.as_raw(),
                ..colour
            },
            final_state: colour,
            clear: 1,
            ..Default::default()
        }
    }

    /// Begins the world's command buffer (reset first).
    pub fn begin(&self) {
        // SAFETY: the command buffer is not in use by the GPU (every recorded frame is discarded,
        // never submitted).
        unsafe {
            let d = self.owner.device();
            d.reset_command_buffer(self.cmd, vk::CommandBufferResetFlags::empty())
                .unwrap();
            d.begin_command_buffer(self.cmd, &vk::CommandBufferBeginInfo::default())
                .unwrap();
        }
    }

    /// Ends and resets the command buffer (its frame was discarded).
    pub fn abandon(&self) {
        // SAFETY: as in `begin`.
        unsafe {
            let d = self.owner.device();
            let _ = d.end_command_buffer(self.cmd);
            d.reset_command_buffer(self.cmd, vk::CommandBufferResetFlags::empty())
                .unwrap();
        }
    }

    /// Destroys the skin context (which must succeed: nothing leaked), then the engine's objects,
    /// then the engine, whose messenger must have reported nothing.
    pub fn finish(self) {
        // SAFETY: the context handle is the world's; destroying it is checked.
        expect_ok(unsafe { skin_context_destroy(self.ctx) });
        // SAFETY: the pool's only command buffer is not pending.
        unsafe { self.owner.device().destroy_command_pool(self.pool, None) };
        self.owner.destroy_image(self.image);
        self.owner
            .finish()
            .expect("the engine's device: no validation message, no leak");
    }
}
