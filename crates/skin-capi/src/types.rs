//! The structs of `include/skin.h`, `#[repr(C)]`, field for field. Each is declared through
//! [`c_structs!`], which also records its C name, size and field offsets in [`LAYOUTS`]; the header
//! test compiles a C program printing `sizeof` / `offsetof` of every one of them and compares.
//!
//! Create-info and output structs start with `struct_type` (a `SKIN_STRUCT_*` tag) and
//! `struct_size` (`sizeof` of the struct as the caller's header declares it), so they can grow:
//! a caller built against an older, smaller struct gets zero (the documented default) for the
//! fields it does not have, and an output struct is written only up to the caller's size.

use std::ffi::{c_char, c_void};

use ash::vk;

/// One struct of the header: its C name, `sizeof`, and `(field, offsetof)` in order.
#[derive(Debug)]
pub struct StructLayout {
    pub name: &'static str,
    pub size: usize,
    pub fields: &'static [(&'static str, usize)],
}

/// A struct that starts with `struct_type` and `struct_size`.
pub(crate) trait Tagged: Copy {
    /// The `SKIN_STRUCT_*` value of `struct_type`.
    const TYPE: u32;
    /// The C name, for messages.
    const NAME: &'static str;
}

macro_rules! c_structs {
    ($(
        $(#[$meta:meta])*
        pub struct $name:ident = $c:literal $(tag $tag:ident)? {
            $( $(#[$fmeta:meta])* pub $field:ident : $ty:ty ),* $(,)?
        }
    )*) => {
        $(
            $(#[$meta])*
            #[repr(C)]
            #[derive(Clone, Copy, Debug)]
            pub struct $name { $( $(#[$fmeta])* pub $field: $ty ),* }
            $(
                impl Tagged for $name {
                    const TYPE: u32 = $tag;
                    const NAME: &'static str = $c;
                }
            )?
        )*
        /// Every struct of `skin.h` with its layout (the header test checks them against C).
        pub const LAYOUTS: &[StructLayout] = &[$(
            StructLayout {
                name: $c,
                size: std::mem::size_of::<$name>(),
                fields: &[$((stringify!($field), std::mem::offset_of!($name, $field))),*],
            }
        ),*];
    };
}

/// `SKIN_STRUCT_*`: the `struct_type` of each tagged struct ("SK" in the high half, so that stray
/// memory rarely passes for one).
pub const SKIN_STRUCT_CONTEXT_DESC: u32 = 0x534B_0001;
pub const SKIN_STRUCT_EXTERNAL_HANDLES: u32 = 0x534B_0002;
pub const SKIN_STRUCT_RENDERER_CREATE_INFO: u32 = 0x534B_0003;
pub const SKIN_STRUCT_MESH_DESC: u32 = 0x534B_0004;
pub const SKIN_STRUCT_MATERIAL_DESC: u32 = 0x534B_0005;
pub const SKIN_STRUCT_TEXTURE_DESC: u32 = 0x534B_0006;
pub const SKIN_STRUCT_CAMERA: u32 = 0x534B_0007;
pub const SKIN_STRUCT_LIGHT: u32 = 0x534B_0008;
pub const SKIN_STRUCT_ENVIRONMENT_DESC: u32 = 0x534B_0009;
pub const SKIN_STRUCT_RENDER_SETTINGS: u32 = 0x534B_000A;
pub const SKIN_STRUCT_FRAME_TARGET: u32 = 0x534B_000B;
pub const SKIN_STRUCT_SUBMIT_INFO: u32 = 0x534B_000C;
pub const SKIN_STRUCT_FRAME_INFO: u32 = 0x534B_000D;
pub const SKIN_STRUCT_RECORDED_FRAME: u32 = 0x534B_000E;
pub const SKIN_STRUCT_FRAME_TIMINGS: u32 = 0x534B_000F;
pub const SKIN_STRUCT_CONTEXT_COUNTERS: u32 = 0x534B_0010;

/// `skin_material_desc.profile`.
pub const SKIN_PROFILE_DEON_SKIN: u32 = 0;
pub const SKIN_PROFILE_PRESET: u32 = 1;
pub const SKIN_PROFILE_PHYSICAL: u32 = 2;
pub const SKIN_PROFILE_GAUSSIANS: u32 = 3;

/// `skin_texture_desc.format`.
pub const SKIN_TEXELS_RGBA8_SRGB: u32 = 1;
pub const SKIN_TEXELS_RGBA8_UNORM: u32 = 2;
pub const SKIN_TEXELS_RGBA16F: u32 = 3;
pub const SKIN_TEXELS_RGBA32F: u32 = 4;

/// `skin_light.kind`.
pub const SKIN_LIGHT_POINT: u32 = 1;
pub const SKIN_LIGHT_DIRECTIONAL: u32 = 2;

/// Bytes of `skin_pass_time.name` (NUL included).
pub const SKIN_PASS_NAME_BYTES: usize = 48;

/// An engine callback that locks or unlocks its queue.
pub type SkinQueueLockFn = Option<unsafe extern "C" fn(user_data: *mut c_void, queue: vk::Queue)>;

c_structs! {
    /// `skin_context_desc`: how [`crate::skin_context_create`] makes its own instance and device.
    pub struct SkinContextDesc = "skin_context_desc" tag SKIN_STRUCT_CONTEXT_DESC {
        pub struct_type: u32,
        pub struct_size: u32,
        /// Application name for `VkApplicationInfo`; NULL = "skin".
        pub app_name: *const c_char,
        /// NULL or "" = not chosen by name; otherwise a case-insensitive substring of the name.
        pub device_name: *const c_char,
        /// -1 = not chosen by index; otherwise an index into `vkEnumeratePhysicalDevices`.
        pub device_index: i32,
        /// `SKIN_VALIDATION_OFF`, `_ON` or `_SYNC`.
        pub validation: u32,
    }

    /// `skin_external_handles`: an engine's Vulkan objects and what it enabled on them.
    pub struct SkinExternalHandles = "skin_external_handles" tag SKIN_STRUCT_EXTERNAL_HANDLES {
        pub struct_type: u32,
        pub struct_size: u32,
        /// The engine's `vkGetInstanceProcAddr`; NULL = load `libvulkan.so.1`.
        pub get_instance_proc_addr: Option<vk::PFN_vkGetInstanceProcAddr>,
        pub instance: vk::Instance,
        /// `VkApplicationInfo::apiVersion` the instance was created with.
        pub instance_api_version: u32,
        pub queue_family: u32,
        pub physical_device: vk::PhysicalDevice,
        pub device: vk::Device,
        pub queue: vk::Queue,
        /// `ppEnabledExtensionNames` of `vkCreateDevice`.
        pub enabled_device_extensions: *const *const c_char,
        pub enabled_device_extension_count: u32,
        /// Non-zero if the instance has `VK_EXT_debug_utils` enabled.
        pub debug_utils_enabled: u32,
        /// The `pNext` chain of feature structs `vkCreateDevice` was given.
        pub enabled_features: *const c_void,
        pub lock_queue: SkinQueueLockFn,
        pub unlock_queue: SkinQueueLockFn,
        pub queue_lock_user_data: *mut c_void,
    }

    /// `skin_texture_desc`: a texture from a file or from texels in memory.
    pub struct SkinTextureDesc = "skin_texture_desc" tag SKIN_STRUCT_TEXTURE_DESC {
        pub struct_type: u32,
        pub struct_size: u32,
        /// A file (PNG/JPEG map, EXR environment); NULL = the texels below.
        pub path: *const c_char,
        pub texels: *const c_void,
        /// Bytes at `texels`.
        pub texels_size: usize,
        /// `SKIN_TEXELS_*`.
        pub format: u32,
        pub width: u32,
        pub height: u32,
    }

    /// `skin_mesh_desc`: an indexed triangle mesh in memory.
    pub struct SkinMeshDesc = "skin_mesh_desc" tag SKIN_STRUCT_MESH_DESC {
        pub struct_type: u32,
        pub struct_size: u32,
        pub vertex_count: u32,
        pub index_count: u32,
        pub positions: *const f32,
        pub normals: *const f32,
        pub uvs: *const f32,
        /// May be NULL (computed from the UVs).
        pub tangents: *const f32,
        pub indices: *const u32,
    }

    /// `skin_material_desc`: the diffusion profile and the surface.
    pub struct SkinMaterialDesc = "skin_material_desc" tag SKIN_STRUCT_MATERIAL_DESC {
        pub struct_type: u32,
        pub struct_size: u32,
        /// `SKIN_PROFILE_*`.
        pub profile: u32,
        pub gaussian_count: u32,
        pub preset: *const c_char,
        pub sigma_a: [f32; 3],
        pub sigma_s_prime: [f32; 3],
        pub eta: f32,
        pub albedo: [f32; 3],
        pub gaussians: *const f32,
        pub albedo_map: *const SkinTextureDesc,
        pub normal_map: *const SkinTextureDesc,
        pub specular_map: *const SkinTextureDesc,
        pub rho_s: f32,
        pub roughness: f32,
        pub mix: f32,
        /// PRESET / PHYSICAL: the profile model by name (`mc`, `pbd`, `dipole`, ...); NULL = the
        /// default.
        pub profile_model: *const c_char,
    }

    /// `skin_camera`.
    pub struct SkinCamera = "skin_camera" tag SKIN_STRUCT_CAMERA {
        pub struct_type: u32,
        pub struct_size: u32,
        pub position: [f32; 3],
        pub target: [f32; 3],
        pub up: [f32; 3],
        pub fov_y_deg: f32,
        pub width: u32,
        pub height: u32,
    }

    /// `skin_light`.
    pub struct SkinLight = "skin_light" tag SKIN_STRUCT_LIGHT {
        pub struct_type: u32,
        pub struct_size: u32,
        /// `SKIN_LIGHT_*`.
        pub kind: u32,
        pub position: [f32; 3],
        pub direction: [f32; 3],
        pub radiance: [f32; 3],
    }

    /// `skin_environment_desc`.
    pub struct SkinEnvironmentDesc = "skin_environment_desc" tag SKIN_STRUCT_ENVIRONMENT_DESC {
        pub struct_type: u32,
        pub struct_size: u32,
        pub constant: [f32; 3],
        pub intensity: f32,
        /// May be NULL (the constant).
        pub map: *const SkinTextureDesc,
    }

    /// `skin_render_settings`.
    pub struct SkinRenderSettings = "skin_render_settings" tag SKIN_STRUCT_RENDER_SETTINGS {
        pub struct_type: u32,
        pub struct_size: u32,
        pub irradiance_size: u32,
        pub shadow_size: u32,
        pub tsm: u32,
        pub stretch: u32,
        pub seams: u32,
        pub specular: u32,
    }

    /// `skin_renderer_create_info`: a scene as a base (file, TOML text or the default) with
    /// pieces given by calls replacing its sections.
    pub struct SkinRendererCreateInfo = "skin_renderer_create_info" tag SKIN_STRUCT_RENDERER_CREATE_INFO {
        pub struct_type: u32,
        pub struct_size: u32,
        pub scene_path: *const c_char,
        pub scene_toml: *const c_char,
        pub base_dir: *const c_char,
        pub mesh: *const SkinMeshDesc,
        pub material: *const SkinMaterialDesc,
        pub camera: *const SkinCamera,
        pub lights: *const SkinLight,
        /// -1 = the base scene's lights.
        pub light_count: i32,
        /// 0 = 2.
        pub frames_in_flight: u32,
        pub environment: *const SkinEnvironmentDesc,
        pub settings: *const SkinRenderSettings,
    }

    /// `skin_image_state`: a layout and the stage and access of its last (or first) use.
    pub struct SkinImageState = "skin_image_state" {
        /// `VkImageLayout`.
        pub layout: i32,
        /// Ignored.
        pub reserved: u32,
        /// `VkPipelineStageFlags2`.
        pub stage_mask: u64,
        /// `VkAccessFlags2`.
        pub access_mask: u64,
    }

    /// `skin_frame_target`: the engine's image a frame renders into.
    pub struct SkinFrameTarget = "skin_frame_target" tag SKIN_STRUCT_FRAME_TARGET {
        pub struct_type: u32,
        pub struct_size: u32,
        pub image: vk::Image,
        pub view: vk::ImageView,
        /// `VkFormat`.
        pub format: i32,
        /// `VkImageUsageFlags` the image was created with.
        pub usage: u32,
        pub width: u32,
        pub height: u32,
        pub initial: SkinImageState,
        pub final_state: SkinImageState,
        /// Non-zero: clear to `clear_color` first.
        pub clear: u32,
        pub clear_color: [f32; 4],
    }

    /// `skin_semaphore_submit`: one wait or signal of [`SkinSubmitInfo`].
    pub struct SkinSemaphoreSubmit = "skin_semaphore_submit" {
        pub semaphore: vk::Semaphore,
        /// Timeline value (ignored for binary semaphores).
        pub value: u64,
        /// `VkPipelineStageFlags2`.
        pub stage_mask: u64,
    }

    /// `skin_submit_info`.
    pub struct SkinSubmitInfo = "skin_submit_info" tag SKIN_STRUCT_SUBMIT_INFO {
        pub struct_type: u32,
        pub struct_size: u32,
        pub wait_count: u32,
        pub signal_count: u32,
        pub waits: *const SkinSemaphoreSubmit,
        pub signals: *const SkinSemaphoreSubmit,
    }

    /// `skin_frame_info`: what [`crate::skin_renderer_render`] reports.
    pub struct SkinFrameInfo = "skin_frame_info" tag SKIN_STRUCT_FRAME_INFO {
        pub struct_type: u32,
        pub struct_size: u32,
        pub width: u32,
        pub height: u32,
        pub gpu_ms: f64,
        pub cpu_record_ms: f64,
        pub submit_wait_ms: f64,
        pub pass_count: u32,
        pub graph_cache_hit: u32,
    }

    /// `skin_recorded_frame`: what recording or submitting a frame did.
    pub struct SkinRecordedFrame = "skin_recorded_frame" tag SKIN_STRUCT_RECORDED_FRAME {
        pub struct_type: u32,
        pub struct_size: u32,
        pub frame: u64,
        pub slot: u32,
        pub graph_cache_hit: u32,
        pub cpu_record_ms: f64,
    }

    /// `skin_frame_timings`: GPU times of the last completed frame.
    pub struct SkinFrameTimings = "skin_frame_timings" tag SKIN_STRUCT_FRAME_TIMINGS {
        pub struct_type: u32,
        pub struct_size: u32,
        /// 0 until a frame has completed.
        pub available: u32,
        pub pass_count: u32,
        pub frame: u64,
        pub gpu_ms: f64,
    }

    /// `skin_pass_time`.
    pub struct SkinPassTime = "skin_pass_time" {
        pub name: [c_char; SKIN_PASS_NAME_BYTES],
        pub ms: f64,
    }

    /// `skin_context_counters`.
    pub struct SkinContextCounters = "skin_context_counters" tag SKIN_STRUCT_CONTEXT_COUNTERS {
        pub struct_type: u32,
        pub struct_size: u32,
        /// Device objects made through the context and alive now.
        pub live_objects: u64,
        /// Device memory allocations made so far.
        pub allocations: u64,
        /// Calls that blocked until the GPU finished something (uploads, readbacks, waits), slot
        /// reuse waits not included.
        pub blocking_calls: u64,
        /// Waits for a frame slot's previous frame before reusing the slot.
        pub slot_reuse_waits: u64,
        pub device_wait_idles: u64,
        pub queue_wait_idles: u64,
    }
}

/// A zeroed value: every field of these structs is an integer, a float, a raw pointer, a Vulkan
/// handle or an optional function pointer, for all of which all-zero bytes are valid (0, 0.0, NULL,
/// VK_NULL_HANDLE, None).
pub(crate) fn zeroed<T: Tagged>() -> T {
    // SAFETY: see above; `Tagged` is implemented only by the structs of this file.
    unsafe { std::mem::MaybeUninit::<T>::zeroed().assume_init() }
}

macro_rules! tagged_default {
    ($($t:ty),*) => {$(
        impl Default for $t {
            /// Zeroed with `struct_type` and `struct_size` set, as C callers are asked to fill them.
            fn default() -> Self {
                let mut v: $t = zeroed();
                v.struct_type = <$t as Tagged>::TYPE;
                v.struct_size = std::mem::size_of::<$t>() as u32;
                v
            }
        }
    )*};
}

tagged_default!(
    SkinContextDesc,
    SkinExternalHandles,
    SkinTextureDesc,
    SkinMeshDesc,
    SkinMaterialDesc,
    SkinCamera,
    SkinLight,
    SkinEnvironmentDesc,
    SkinRenderSettings,
    SkinRendererCreateInfo,
    SkinFrameTarget,
    SkinSubmitInfo,
    SkinFrameInfo,
    SkinRecordedFrame,
    SkinFrameTimings,
    SkinContextCounters
);
