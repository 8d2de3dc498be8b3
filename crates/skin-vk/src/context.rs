//! Instance/device creation, validation capture, object bookkeeping and teardown.

use std::collections::HashMap;
use std::ffi::{c_void, CStr, CString};
use std::mem::ManuallyDrop;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};

use crate::error::{VkError, VkResultExt};
use crate::queue_lock::{shared_queue_lock, QueueGuard, QueueLock};

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// Which validation to enable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Validation {
    /// No layer (debug-utils names and labels are still set when the extension exists).
    #[default]
    Off,
    /// `VK_LAYER_KHRONOS_validation` (core checks).
    On,
    /// The layer plus synchronization validation (`VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT`).
    Sync,
}

/// How to choose the physical device.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub enum DeviceSelector {
    /// The first suitable device, preferring discrete over integrated over virtual over CPU.
    #[default]
    Default,
    /// Index into `vkEnumeratePhysicalDevices`' list.
    Index(usize),
    /// The first suitable device whose name contains this (case-insensitive).
    NameContains(String),
}

#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct ContextDesc {
    pub app_name: String,
    pub validation: Validation,
    pub device: DeviceSelector,
}

/// Extensions beyond the ones the renderer needs, for [`Context::with_extensions`]: what a
/// window needs to present (the surface extensions its platform asks for on the instance,
/// `VK_KHR_swapchain` on the device). A device that lacks one of `device` is unsuitable.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ExtraExtensions<'a> {
    pub instance: &'a [&'a CStr],
    pub device: &'a [&'a CStr],
}

impl ExtraExtensions<'_> {
    /// What presenting to a window needs besides the platform's surface extensions.
    pub const SWAPCHAIN: &'static [&'static CStr] = &[ash::khr::swapchain::NAME];
}

/// Who destroys the instance and device.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ownership {
    /// Created by [`Context::new`]; destroyed by `finish`/`Drop`.
    Owned,
    /// Given to [`Context::from_external`]; never destroyed by the context.
    External,
}

/// Handles an engine created. The engine must have created the device with Vulkan 1.3,
/// `synchronization2`, `dynamicRendering` and `VK_KHR_push_descriptor` enabled.
#[derive(Clone)]
pub struct ExternalHandles {
    pub entry: ash::Entry,
    pub instance: ash::Instance,
    pub physical_device: vk::PhysicalDevice,
    pub device: ash::Device,
    pub queue: vk::Queue,
    pub queue_family: u32,
    /// Whether the instance was created with `VK_EXT_debug_utils` (then objects get names).
    pub debug_utils_enabled: bool,
}

/// What the chosen device is and the limits the renderer relies on.
#[derive(Clone, Debug)]
pub struct DeviceInfo {
    pub name: String,
    pub device_type: vk::PhysicalDeviceType,
    pub vendor_id: u32,
    pub device_id: u32,
    pub driver_name: String,
    pub driver_info: String,
    /// Packed `VK_MAKE_API_VERSION` of the device.
    pub api_version: u32,
    /// Nanoseconds per timestamp tick.
    pub timestamp_period_ns: f64,
    pub timestamp_valid_bits: u32,
    pub max_push_constants_size: u32,
    pub max_push_descriptors: u32,
    pub max_image_dimension_2d: u32,
    pub max_color_attachments: u32,
    pub max_compute_work_group_invocations: u32,
    pub max_compute_work_group_size: [u32; 3],
    pub max_sampler_anisotropy: f32,
    /// `VK_EXT_conservative_rasterization` is enabled (pipelines may ask for it).
    pub conservative_raster: bool,
    /// Size of each memory heap (`VkPhysicalDeviceMemoryProperties`), bytes.
    pub memory_heap_bytes: Vec<u64>,
    /// `pipelineCacheUUID`: what a pipeline cache's header names the driver build by.
    pub pipeline_cache_uuid: [u8; 16],
}

impl DeviceInfo {
    /// `"major.minor.patch"`.
    pub fn api_version_string(&self) -> String {
        version_string(self.api_version)
    }
}

fn version_string(v: u32) -> String {
    format!(
        "{}.{}.{}",
        vk::api_version_major(v),
        vk::api_version_minor(v),
        vk::api_version_patch(v)
    )
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Severity {
    Error,
    Warning,
}

/// One captured debug-utils message.
#[derive(Clone, Debug)]
pub struct ValidationMessage {
    pub severity: Severity,
    /// e.g. `SYNC-HAZARD-READ-AFTER-WRITE` or a VUID.
    pub id: String,
    pub message: String,
}

impl std::fmt::Display for ValidationMessage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "[{:?}] {}: {}", self.severity, self.id, self.message)
    }
}

/// Kinds of objects the context tracks for leak reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) enum ObjectKind {
    // Destroy order on teardown: dependants first.
    Pipeline,
    PipelineLayout,
    DescriptorSetLayout,
    ImageView,
    Image,
    Buffer,
    Sampler,
    QueryPool,
    CommandPool,
    Fence,
    Event,
    Semaphore,
    /// After the image views of its images.
    Swapchain,
    /// After the swapchains made for it.
    Surface,
}

type MessageSink = Mutex<Vec<ValidationMessage>>;

/// The device layer. See the crate docs and `docs/skin-vk-api.md`.
pub struct Context {
    pub(crate) entry: ash::Entry,
    pub(crate) instance: ash::Instance,
    pub(crate) physical_device: vk::PhysicalDevice,
    pub(crate) device: ash::Device,
    pub(crate) queue: vk::Queue,
    pub(crate) queue_family: u32,
    pub(crate) ownership: Ownership,
    pub(crate) info: DeviceInfo,
    pub(crate) push_descriptor: ash::khr::push_descriptor::Device,
    debug_utils_instance: Option<ash::ext::debug_utils::Instance>,
    pub(crate) debug_utils: Option<ash::ext::debug_utils::Device>,
    messenger: vk::DebugUtilsMessengerEXT,
    /// Shared with the messenger callback through its user-data pointer; must outlive the
    /// messenger and the instance.
    messages: Arc<MessageSink>,
    pub(crate) allocator: ManuallyDrop<Mutex<Allocator>>,
    pub(crate) allocations: AtomicU64,
    /// Live allocations and their bytes (`memory.rs`).
    pub(crate) memory: crate::memory::LiveMemory,
    pub(crate) faults: crate::faults::Faults,
    pub(crate) wait_counters: crate::counters::WaitCounters,
    live: Mutex<HashMap<(ObjectKind, u64), String>>,
    /// Serialises `vkQueueSubmit2` and `vkQueueWaitIdle` (the queue must be externally
    /// synchronised): shared by every context on this `VkQueue`, or the engine's own.
    queue_lock: Arc<dyn QueueLock>,
    /// The one `VkPipelineCache` every pipeline of this context is created with (`pipeline.rs`);
    /// null if its creation failed (pipelines are then created without one, to the same result).
    pub(crate) pipeline_cache: vk::PipelineCache,
    /// Pipelines created and the nanoseconds spent in `vkCreate*Pipelines` (`pipeline.rs`).
    pub(crate) pipeline_stats: crate::pipeline::PipelineStats,
    torn_down: bool,
}

/// Messenger callback: store ERROR/WARNING messages and echo them to stderr.
unsafe extern "system" fn debug_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    let severity = if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
        Severity::Error
    } else if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING) {
        Severity::Warning
    } else {
        return vk::FALSE;
    };
    // SAFETY: the layer passes a valid callback-data struct whose strings are NUL-terminated or
    // null for the duration of the call.
    let (id, message) = unsafe {
        let d = &*data;
        let cstr = |p: *const std::ffi::c_char| {
            if p.is_null() {
                String::new()
            } else {
                CStr::from_ptr(p).to_string_lossy().into_owned()
            }
        };
        (cstr(d.p_message_id_name), cstr(d.p_message))
    };
    eprintln!("[vulkan {severity:?}] {id}: {message}");
    if !user.is_null() {
        // SAFETY: `user` is `Arc::as_ptr` of the context's sink, which outlives the messenger
        // and the instance (see `Context::teardown`).
        let sink = unsafe { &*(user as *const MessageSink) };
        if let Ok(mut v) = sink.lock() {
            v.push(ValidationMessage {
                severity,
                id,
                message,
            });
        }
    }
    vk::FALSE
}

fn messenger_info(sink: &Arc<MessageSink>) -> vk::DebugUtilsMessengerCreateInfoEXT<'static> {
    vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(
            vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
                | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING,
        )
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        )
        .pfn_user_callback(Some(debug_callback))
        .user_data(Arc::as_ptr(sink) as *mut c_void)
}

struct Candidate {
    index: usize,
    pd: vk::PhysicalDevice,
    name: String,
    device_type: vk::PhysicalDeviceType,
    family: u32,
    conservative: bool,
}

fn type_rank(t: vk::PhysicalDeviceType) -> u32 {
    match t {
        vk::PhysicalDeviceType::DISCRETE_GPU => 0,
        vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
        vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
        vk::PhysicalDeviceType::CPU => 3,
        _ => 4,
    }
}

fn c_name(raw: &[std::ffi::c_char]) -> String {
    // Vulkan name arrays are NUL-terminated within their fixed size.
    let bytes: Vec<u8> = raw
        .iter()
        .take_while(|&&c| c != 0)
        .map(|&c| c as u8)
        .collect();
    String::from_utf8_lossy(&bytes).into_owned()
}

/// Check one physical device; `Err(reason)` if unsuitable.
fn evaluate(
    instance: &ash::Instance,
    index: usize,
    pd: vk::PhysicalDevice,
    extra_device_extensions: &[&CStr],
) -> Result<Candidate, String> {
    // SAFETY: `pd` came from this instance's enumeration; the out-structs live on the stack.
    unsafe {
        let props = instance.get_physical_device_properties(pd);
        let name = c_name(&props.device_name);
        if props.api_version < vk::API_VERSION_1_3 {
            return Err(format!(
                "{name}: Vulkan {} < 1.3",
                version_string(props.api_version)
            ));
        }
        let exts = instance
            .enumerate_device_extension_properties(pd)
            .map_err(|e| format!("{name}: enumerating extensions failed: {e}"))?;
        let has = |want: &CStr| {
            exts.iter()
                .any(|e| e.extension_name_as_c_str().is_ok_and(|n| n == want))
        };
        if !has(ash::khr::push_descriptor::NAME) {
            return Err(format!("{name}: no VK_KHR_push_descriptor"));
        }
        if let Some(missing) = extra_device_extensions.iter().find(|e| !has(e)) {
            return Err(format!("{name}: no {}", missing.to_string_lossy()));
        }
        let mut f13 = vk::PhysicalDeviceVulkan13Features::default();
        let mut f2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut f13);
        instance.get_physical_device_features2(pd, &mut f2);
        if f13.synchronization2 == vk::FALSE || f13.dynamic_rendering == vk::FALSE {
            return Err(format!("{name}: no synchronization2/dynamicRendering"));
        }
        let families = instance.get_physical_device_queue_family_properties(pd);
        let want = vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE;
        let family = families
            .iter()
            .enumerate()
            .filter(|(_, f)| f.queue_flags.contains(want) && f.queue_count > 0)
            // Prefer a family that can write timestamps.
            .min_by_key(|(_, f)| (f.timestamp_valid_bits == 0) as u32)
            .map(|(i, _)| i as u32)
            .ok_or_else(|| format!("{name}: no graphics+compute queue family"))?;
        Ok(Candidate {
            index,
            pd,
            name,
            device_type: props.device_type,
            family,
            conservative: has(ash::ext::conservative_rasterization::NAME),
        })
    }
}

fn query_info(
    instance: &ash::Instance,
    pd: vk::PhysicalDevice,
    family: u32,
    conservative_raster: bool,
) -> DeviceInfo {
    // SAFETY: `pd` belongs to `instance`; the chained out-structs live on the stack.
    unsafe {
        let mut p12 = vk::PhysicalDeviceVulkan12Properties::default();
        let mut push = vk::PhysicalDevicePushDescriptorPropertiesKHR::default();
        let mut p2 = vk::PhysicalDeviceProperties2::default()
            .push_next(&mut p12)
            .push_next(&mut push);
        instance.get_physical_device_properties2(pd, &mut p2);
        let props = p2.properties;
        let families = instance.get_physical_device_queue_family_properties(pd);
        let memory = instance.get_physical_device_memory_properties(pd);
        let limits = props.limits;
        DeviceInfo {
            name: c_name(&props.device_name),
            device_type: props.device_type,
            vendor_id: props.vendor_id,
            device_id: props.device_id,
            driver_name: c_name(&p12.driver_name),
            driver_info: c_name(&p12.driver_info),
            api_version: props.api_version,
            timestamp_period_ns: limits.timestamp_period as f64,
            timestamp_valid_bits: families
                .get(family as usize)
                .map_or(0, |f| f.timestamp_valid_bits),
            max_push_constants_size: limits.max_push_constants_size,
            max_push_descriptors: push.max_push_descriptors,
            max_image_dimension_2d: limits.max_image_dimension2_d,
            max_color_attachments: limits.max_color_attachments,
            max_compute_work_group_invocations: limits.max_compute_work_group_invocations,
            max_compute_work_group_size: limits.max_compute_work_group_size,
            max_sampler_anisotropy: limits.max_sampler_anisotropy,
            conservative_raster,
            memory_heap_bytes: memory
                .memory_heaps_as_slice()
                .iter()
                .map(|h| h.size)
                .collect(),
            pipeline_cache_uuid: props.pipeline_cache_uuid,
        }
    }
}

impl Context {
    /// Create an instance and device. With `Validation::On`/`Sync` the Khronos layer must be
    /// installed ([`VkError::LayerMissing`] otherwise: tests never run silently unvalidated).
    pub fn new(desc: &ContextDesc) -> Result<Context, VkError> {
        Self::with_extensions(desc, &ExtraExtensions::default())
    }

    /// As [`Context::new`], also enabling `extra` (for example what presenting to a window
    /// needs). A missing instance extension is [`VkError::ExtensionMissing`]; a device without
    /// one of `extra.device` is not chosen ([`VkError::NoSuitableDevice`] names it).
    pub fn with_extensions(
        desc: &ContextDesc,
        extra: &ExtraExtensions<'_>,
    ) -> Result<Context, VkError> {
        // SAFETY: loading libvulkan runs its initialisers; the loader is trusted system code.
        let entry = unsafe { ash::Entry::load()? };
        // SAFETY: plain global queries on a loaded entry.
        let (version, layers, exts) = unsafe {
            (
                entry
                    .try_enumerate_instance_version()
                    .call("vkEnumerateInstanceVersion")?
                    .unwrap_or(vk::API_VERSION_1_0),
                entry
                    .enumerate_instance_layer_properties()
                    .call("vkEnumerateInstanceLayerProperties")?,
                entry
                    .enumerate_instance_extension_properties(None)
                    .call("vkEnumerateInstanceExtensionProperties")?,
            )
        };
        if version < vk::API_VERSION_1_3 {
            return Err(VkError::InstanceTooOld(version_string(version)));
        }
        let validate = desc.validation != Validation::Off;
        if validate
            && !layers
                .iter()
                .any(|l| l.layer_name_as_c_str().is_ok_and(|n| n == VALIDATION_LAYER))
        {
            return Err(VkError::LayerMissing {
                layer: "VK_LAYER_KHRONOS_validation",
            });
        }
        let has_debug_utils = exts.iter().any(|e| {
            e.extension_name_as_c_str()
                .is_ok_and(|n| n == ash::ext::debug_utils::NAME)
        });
        if validate && !has_debug_utils {
            return Err(VkError::InstanceExtensionMissing("VK_EXT_debug_utils"));
        }
        let available = |want: &CStr| {
            exts.iter()
                .any(|e| e.extension_name_as_c_str().is_ok_and(|n| n == want))
        };
        if let Some(missing) = extra.instance.iter().find(|e| !available(e)) {
            return Err(VkError::ExtensionMissing {
                scope: "instance",
                name: missing.to_string_lossy().into_owned(),
            });
        }

        let messages: Arc<MessageSink> = Arc::new(Mutex::new(Vec::new()));
        let app_name = CString::new(desc.app_name.replace('\0', "")).unwrap_or_default();
        let app = vk::ApplicationInfo::default()
            .application_name(&app_name)
            .engine_name(c"skin-vk")
            .api_version(vk::API_VERSION_1_3);
        let layer_ptrs = if validate {
            vec![VALIDATION_LAYER.as_ptr()]
        } else {
            vec![]
        };
        let mut ext_ptrs = if has_debug_utils {
            vec![ash::ext::debug_utils::NAME.as_ptr()]
        } else {
            vec![]
        };
        ext_ptrs.extend(extra.instance.iter().map(|e| e.as_ptr()));
        let enabled_features = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut features = vk::ValidationFeaturesEXT::default().enabled_validation_features(
            if desc.validation == Validation::Sync {
                &enabled_features
            } else {
                &[]
            },
        );
        // Chained so that messages from vkCreateInstance/vkDestroyInstance are captured too.
        let mut instance_messenger = messenger_info(&messages);
        let mut create = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layer_ptrs)
            .enabled_extension_names(&ext_ptrs);
        if validate {
            create = create
                .push_next(&mut features)
                .push_next(&mut instance_messenger);
        }
        // SAFETY: every pointer in `create` refers to locals alive across the call.
        let instance = unsafe { entry.create_instance(&create, None) }.call("vkCreateInstance")?;

        // From here on, failures must destroy the instance.
        let result = Self::with_instance(
            entry.clone(),
            instance.clone(),
            desc,
            extra.device,
            messages.clone(),
            has_debug_utils,
        );
        match result {
            Ok(ctx) => Ok(ctx),
            Err((e, messenger)) => {
                // SAFETY: nothing else uses the instance; children were destroyed by the callee.
                unsafe {
                    if messenger != vk::DebugUtilsMessengerEXT::null() {
                        ash::ext::debug_utils::Instance::new(&entry, &instance)
                            .destroy_debug_utils_messenger(messenger, None);
                    }
                    instance.destroy_instance(None);
                }
                Err(e)
            }
        }
    }

    fn with_instance(
        entry: ash::Entry,
        instance: ash::Instance,
        desc: &ContextDesc,
        extra_device_extensions: &[&CStr],
        messages: Arc<MessageSink>,
        has_debug_utils: bool,
    ) -> Result<Context, (VkError, vk::DebugUtilsMessengerEXT)> {
        let validate = desc.validation != Validation::Off;
        let debug_instance =
            has_debug_utils.then(|| ash::ext::debug_utils::Instance::new(&entry, &instance));
        let messenger = match (&debug_instance, validate) {
            (Some(du), true) => {
                // SAFETY: the sink pointer outlives the messenger (destroyed in teardown first).
                unsafe { du.create_debug_utils_messenger(&messenger_info(&messages), None) }
                    .map_err(|r| {
                        (
                            VkError::Vk {
                                call: "vkCreateDebugUtilsMessengerEXT",
                                result: r,
                            },
                            vk::DebugUtilsMessengerEXT::null(),
                        )
                    })?
            }
            _ => vk::DebugUtilsMessengerEXT::null(),
        };
        let fail = |e: VkError| (e, messenger);

        // SAFETY: enumeration on the live instance.
        let pds = unsafe { instance.enumerate_physical_devices() }
            .call("vkEnumeratePhysicalDevices")
            .map_err(fail)?;
        let mut reasons = Vec::new();
        let mut candidates = Vec::new();
        for (i, &pd) in pds.iter().enumerate() {
            match evaluate(&instance, i, pd, extra_device_extensions) {
                Ok(c) => candidates.push(c),
                Err(r) => reasons.push(format!("[{i}] {r}")),
            }
        }
        let chosen = match &desc.device {
            DeviceSelector::Default => candidates
                .into_iter()
                .min_by_key(|c| (type_rank(c.device_type), c.index)),
            DeviceSelector::Index(i) => {
                if *i >= pds.len() {
                    reasons.push(format!("index {i} out of range ({} devices)", pds.len()));
                }
                candidates.into_iter().find(|c| c.index == *i)
            }
            DeviceSelector::NameContains(s) => {
                let s = s.to_lowercase();
                for c in &candidates {
                    reasons.push(format!("[{}] {} (suitable)", c.index, c.name));
                }
                candidates
                    .into_iter()
                    .find(|c| c.name.to_lowercase().contains(&s))
            }
        };
        let chosen = chosen.ok_or_else(|| {
            fail(VkError::NoSuitableDevice {
                selector: format!("{:?}", desc.device),
                reasons: if reasons.is_empty() {
                    "no Vulkan devices".to_owned()
                } else {
                    reasons.join("; ")
                },
            })
        })?;

        // Features: required sync2 + dynamic rendering; a few cheap optional ones when present.
        // SAFETY: queries on the chosen physical device.
        let (supported, s12) = unsafe {
            let mut s12 = vk::PhysicalDeviceVulkan12Features::default();
            let mut f2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut s12);
            instance.get_physical_device_features2(chosen.pd, &mut f2);
            (f2.features, s12)
        };
        let core = vk::PhysicalDeviceFeatures::default()
            .sampler_anisotropy(supported.sampler_anisotropy == vk::TRUE)
            .shader_storage_image_write_without_format(
                supported.shader_storage_image_write_without_format == vk::TRUE,
            )
            .shader_storage_image_read_without_format(
                supported.shader_storage_image_read_without_format == vk::TRUE,
            )
            .independent_blend(supported.independent_blend == vk::TRUE)
            .depth_clamp(supported.depth_clamp == vk::TRUE);
        let mut f12 = vk::PhysicalDeviceVulkan12Features::default()
            .scalar_block_layout(s12.scalar_block_layout == vk::TRUE)
            .host_query_reset(s12.host_query_reset == vk::TRUE)
            // For engines' timeline semaphores in submits (the C ABI's tests signal and wait on them).
            .timeline_semaphore(s12.timeline_semaphore == vk::TRUE);
        let mut f13 = vk::PhysicalDeviceVulkan13Features::default()
            .synchronization2(true)
            .dynamic_rendering(true);
        let mut ext_ptrs = vec![ash::khr::push_descriptor::NAME.as_ptr()];
        if chosen.conservative {
            ext_ptrs.push(ash::ext::conservative_rasterization::NAME.as_ptr());
        }
        ext_ptrs.extend(extra_device_extensions.iter().map(|e| e.as_ptr()));
        let priorities = [1.0f32];
        let queue_info = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(chosen.family)
            .queue_priorities(&priorities)];
        let mut features2 = vk::PhysicalDeviceFeatures2::default()
            .features(core)
            .push_next(&mut f12)
            .push_next(&mut f13);
        let device_info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queue_info)
            .enabled_extension_names(&ext_ptrs)
            .push_next(&mut features2);
        // SAFETY: all pointers reference locals; features were checked as supported.
        let device = unsafe { instance.create_device(chosen.pd, &device_info, None) }
            .call("vkCreateDevice")
            .map_err(fail)?;
        // SAFETY: family/index 0 were requested above.
        let queue = unsafe { device.get_device_queue(chosen.family, 0) };
        let info = query_info(&instance, chosen.pd, chosen.family, chosen.conservative);
        let handles = ExternalHandles {
            entry,
            instance,
            physical_device: chosen.pd,
            device: device.clone(),
            queue,
            queue_family: chosen.family,
            debug_utils_enabled: debug_instance.is_some(),
        };
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: handles.instance.clone(),
            device: device.clone(),
            physical_device: chosen.pd,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        });
        let allocator = match allocator {
            Ok(a) => a,
            Err(source) => {
                // SAFETY: the device has no children yet.
                unsafe { device.destroy_device(None) };
                return Err(fail(VkError::Alloc {
                    name: "allocator".into(),
                    source,
                }));
            }
        };
        let queue_lock = shared_queue_lock(queue);
        let ctx = Self::assemble(
            handles,
            Ownership::Owned,
            info,
            allocator,
            debug_instance,
            messenger,
            messages,
            queue_lock,
        );
        ctx.set_name(ctx.device.handle(), &format!("{} device", desc.app_name));
        ctx.set_name(ctx.queue, &format!("{} queue", desc.app_name));
        Ok(ctx)
    }

    // The parts of a context, gathered by its two constructors (own device, engine's device).
    #[allow(clippy::too_many_arguments)]
    fn assemble(
        h: ExternalHandles,
        ownership: Ownership,
        info: DeviceInfo,
        allocator: Allocator,
        debug_utils_instance: Option<ash::ext::debug_utils::Instance>,
        messenger: vk::DebugUtilsMessengerEXT,
        messages: Arc<MessageSink>,
        queue_lock: Arc<dyn QueueLock>,
    ) -> Context {
        let push_descriptor = ash::khr::push_descriptor::Device::new(&h.instance, &h.device);
        let debug_utils = debug_utils_instance
            .as_ref()
            .map(|_| ash::ext::debug_utils::Device::new(&h.instance, &h.device));
        let pipeline_cache = crate::pipeline::create_pipeline_cache(&h.device);
        Context {
            entry: h.entry,
            instance: h.instance,
            physical_device: h.physical_device,
            device: h.device,
            queue: h.queue,
            queue_family: h.queue_family,
            ownership,
            info,
            push_descriptor,
            debug_utils_instance,
            debug_utils,
            messenger,
            messages,
            allocator: ManuallyDrop::new(Mutex::new(allocator)),
            allocations: AtomicU64::new(0),
            memory: Default::default(),
            faults: Default::default(),
            wait_counters: Default::default(),
            live: Mutex::new(HashMap::new()),
            queue_lock,
            pipeline_cache,
            pipeline_stats: Default::default(),
            torn_down: false,
        }
    }

    /// Wrap handles an engine created. The engine keeps ownership: `finish`/`Drop` destroy only
    /// what the context itself made (allocator memory, leaked tracked objects), never the
    /// instance, device or queue, and never wait for the engine's work (no `vkDeviceWaitIdle`).
    /// No messenger is installed (validation is the engine's). The queue is locked with the lock
    /// every context on this `VkQueue` shares ([`crate::shared_queue_lock`]); an engine that
    /// submits to it too gives its own with [`Context::from_external_with_queue_lock`].
    ///
    /// # Safety
    /// The handles must be valid, belong together, and outlive the context; the device must
    /// have Vulkan 1.3 `synchronization2` + `dynamicRendering` and `VK_KHR_push_descriptor`.
    pub unsafe fn from_external(ext: ExternalHandles) -> Result<Context, VkError> {
        let lock = shared_queue_lock(ext.queue);
        // SAFETY: forwarded from the caller's contract.
        unsafe { Self::from_external_with_queue_lock(ext, lock) }
    }

    /// [`Context::from_external`] with the engine's lock of the queue: the context takes it around
    /// each `vkQueueSubmit2` and `vkQueueWaitIdle` and nowhere else.
    ///
    /// # Safety
    /// As [`Context::from_external`]; `queue_lock` must exclude every other use of the queue.
    pub unsafe fn from_external_with_queue_lock(
        ext: ExternalHandles,
        queue_lock: Arc<dyn QueueLock>,
    ) -> Result<Context, VkError> {
        // Whether the engine enabled VK_EXT_conservative_rasterization is unknown: report it off.
        let info = query_info(&ext.instance, ext.physical_device, ext.queue_family, false);
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: ext.instance.clone(),
            device: ext.device.clone(),
            physical_device: ext.physical_device,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        })
        .map_err(|source| VkError::Alloc {
            name: "allocator".into(),
            source,
        })?;
        let debug_instance = ext
            .debug_utils_enabled
            .then(|| ash::ext::debug_utils::Instance::new(&ext.entry, &ext.instance));
        Ok(Self::assemble(
            ext,
            Ownership::External,
            info,
            allocator,
            debug_instance,
            vk::DebugUtilsMessengerEXT::null(),
            Arc::new(Mutex::new(Vec::new())),
            queue_lock,
        ))
    }

    pub fn entry(&self) -> &ash::Entry {
        &self.entry
    }
    pub fn device(&self) -> &ash::Device {
        &self.device
    }
    pub fn instance(&self) -> &ash::Instance {
        &self.instance
    }
    pub fn physical_device(&self) -> vk::PhysicalDevice {
        self.physical_device
    }
    pub fn queue(&self) -> vk::Queue {
        self.queue
    }
    pub fn queue_family(&self) -> u32 {
        self.queue_family
    }
    pub fn ownership(&self) -> Ownership {
        self.ownership
    }
    pub fn device_info(&self) -> &DeviceInfo {
        &self.info
    }
    pub fn push_descriptor(&self) -> &ash::khr::push_descriptor::Device {
        &self.push_descriptor
    }
    pub fn debug_utils(&self) -> Option<&ash::ext::debug_utils::Device> {
        self.debug_utils.as_ref()
    }

    /// Give `handle` a debug-utils name (no-op without the extension).
    pub fn set_name<H: vk::Handle>(&self, handle: H, name: &str) {
        let Some(du) = &self.debug_utils else { return };
        let raw = handle.as_raw();
        if raw == 0 {
            // Naming VK_NULL_HANDLE is invalid (and crashes some drivers).
            return;
        }
        let handle = H::from_raw(raw);
        let name = CString::new(name.replace('\0', "")).unwrap_or_default();
        let info = vk::DebugUtilsObjectNameInfoEXT::default()
            .object_handle(handle)
            .object_name(&name);
        // SAFETY: `handle` is an object of this device (caller's contract); `info` is local.
        // Naming failures are not actionable and are ignored.
        let _ = unsafe { du.set_debug_utils_object_name(&info) };
    }

    pub fn cmd_begin_label(&self, cmd: vk::CommandBuffer, name: &str) {
        let Some(du) = &self.debug_utils else { return };
        let name = CString::new(name.replace('\0', "")).unwrap_or_default();
        let label = vk::DebugUtilsLabelEXT::default().label_name(&name);
        // SAFETY: `cmd` is in the recording state (caller's contract).
        unsafe { du.cmd_begin_debug_utils_label(cmd, &label) };
    }

    pub fn cmd_end_label(&self, cmd: vk::CommandBuffer) {
        let Some(du) = &self.debug_utils else { return };
        // SAFETY: `cmd` is recording and has an open label (caller's contract).
        unsafe { du.cmd_end_debug_utils_label(cmd) };
    }

    /// Total GPU memory allocations ever made through this context.
    pub fn allocation_count(&self) -> u64 {
        self.allocations.load(Ordering::Relaxed)
    }

    /// Device memory held through this context's allocator now: bytes of the live allocations
    /// and of the memory blocks they are carved from (gpu-allocator's report).
    pub fn device_memory(&self) -> DeviceMemory {
        let report = self.allocator().generate_report();
        DeviceMemory {
            allocated_bytes: report.total_allocated_bytes,
            reserved_bytes: report.total_capacity_bytes,
        }
    }

    /// Number of tracked objects (images, views, buffers, samplers, pipelines, layouts, query
    /// pools) currently alive.
    pub fn live_object_count(&self) -> usize {
        self.live_lock().len()
    }

    /// Take (and clear) the errors and warnings captured so far.
    pub fn take_validation_messages(&self) -> Vec<ValidationMessage> {
        std::mem::take(&mut *self.messages.lock().unwrap_or_else(|e| e.into_inner()))
    }

    /// Copy of the captured messages without clearing them.
    pub fn validation_messages(&self) -> Vec<ValidationMessage> {
        self.messages
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    fn live_lock(&self) -> MutexGuard<'_, HashMap<(ObjectKind, u64), String>> {
        self.live.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Record a created object and give it its debug name.
    pub(crate) fn track<H: vk::Handle + Copy>(&self, kind: ObjectKind, handle: H, name: &str) {
        self.set_name(handle, name);
        self.live_lock()
            .insert((kind, handle.as_raw()), name.to_owned());
    }

    /// Record a created object under `name` without a debug-utils name (instance objects such
    /// as surfaces: naming one through the device crashes some drivers, lavapipe's included).
    pub(crate) fn track_unnamed<H: vk::Handle + Copy>(
        &self,
        kind: ObjectKind,
        handle: H,
        name: &str,
    ) {
        self.live_lock()
            .insert((kind, handle.as_raw()), name.to_owned());
    }

    pub(crate) fn untrack<H: vk::Handle>(&self, kind: ObjectKind, handle: H) {
        self.live_lock().remove(&(kind, handle.as_raw()));
    }

    /// Holds the queue's lock until the guard drops: around `vkQueueSubmit2` and
    /// `vkQueueWaitIdle` only.
    pub(crate) fn lock_queue(&self) -> QueueGuard<'_> {
        QueueGuard::new(&*self.queue_lock)
    }

    pub(crate) fn allocator(&self) -> MutexGuard<'_, Allocator> {
        self.allocator.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Wait idle (an owned device; an engine's only for the queue, and only when objects leaked),
    /// destroy leaked tracked objects, free the allocator, and (when owned) destroy the device,
    /// messenger and instance. Returns the leaked objects' descriptions.
    fn teardown(&mut self) -> Vec<String> {
        if self.torn_down {
            return Vec::new();
        }
        self.torn_down = true;
        let mut leaked: Vec<((ObjectKind, u64), String)> = self.live_lock().drain().collect();
        if self.ownership == Ownership::Owned {
            // SAFETY: the device is ours and valid until destroyed below.
            let _ = unsafe { self.device.device_wait_idle() };
            self.count_wait(crate::counters::BlockingWait::DeviceWaitIdle);
        } else if !leaked.is_empty() {
            // An engine's device: our own finished work needs no wait (every owner waited for
            // its submissions), and the engine's is not ours to wait for. Leaked objects may
            // still be in use by work we submitted: wait for the queue, under its lock.
            let _queue = self.lock_queue();
            // SAFETY: the queue is externally synchronised by its lock; failure (device lost)
            // leaves nothing to wait for.
            let _ = unsafe { self.device.queue_wait_idle(self.queue) };
            self.count_wait(crate::counters::BlockingWait::QueueWaitIdle);
        }
        leaked.sort_by_key(|l| l.0);
        let d = &self.device;
        for ((kind, raw), _) in &leaked {
            use vk::Handle;
            // SAFETY: each handle was created by this device, is tracked until destroyed, and
            // the device is idle; leaked owners can no longer use them (they are dropped or
            // forgotten by contract of `finish`).
            unsafe {
                match kind {
                    ObjectKind::Pipeline => d.destroy_pipeline(vk::Pipeline::from_raw(*raw), None),
                    ObjectKind::PipelineLayout => {
                        d.destroy_pipeline_layout(vk::PipelineLayout::from_raw(*raw), None)
                    }
                    ObjectKind::DescriptorSetLayout => d.destroy_descriptor_set_layout(
                        vk::DescriptorSetLayout::from_raw(*raw),
                        None,
                    ),
                    ObjectKind::ImageView => {
                        d.destroy_image_view(vk::ImageView::from_raw(*raw), None)
                    }
                    ObjectKind::Image => d.destroy_image(vk::Image::from_raw(*raw), None),
                    ObjectKind::Buffer => d.destroy_buffer(vk::Buffer::from_raw(*raw), None),
                    ObjectKind::Sampler => d.destroy_sampler(vk::Sampler::from_raw(*raw), None),
                    ObjectKind::QueryPool => {
                        d.destroy_query_pool(vk::QueryPool::from_raw(*raw), None)
                    }
                    ObjectKind::CommandPool => {
                        d.destroy_command_pool(vk::CommandPool::from_raw(*raw), None)
                    }
                    ObjectKind::Fence => d.destroy_fence(vk::Fence::from_raw(*raw), None),
                    ObjectKind::Event => d.destroy_event(vk::Event::from_raw(*raw), None),
                    ObjectKind::Semaphore => {
                        d.destroy_semaphore(vk::Semaphore::from_raw(*raw), None)
                    }
                    ObjectKind::Swapchain => ash::khr::swapchain::Device::new(&self.instance, d)
                        .destroy_swapchain(vk::SwapchainKHR::from_raw(*raw), None),
                    ObjectKind::Surface => {
                        ash::khr::surface::Instance::new(&self.entry, &self.instance)
                            .destroy_surface(vk::SurfaceKHR::from_raw(*raw), None)
                    }
                }
            }
        }
        if self.pipeline_cache != vk::PipelineCache::null() {
            // SAFETY: the cache was created by this context on this device; pipeline creation
            // (its only use) is synchronous, so nothing uses it now.
            unsafe { d.destroy_pipeline_cache(self.pipeline_cache, None) };
            self.pipeline_cache = vk::PipelineCache::null();
        }
        // SAFETY: the allocator is dropped exactly once, here, before the device is destroyed;
        // dropping it frees every memory block (including those of leaked allocations).
        unsafe { ManuallyDrop::drop(&mut self.allocator) };
        if self.ownership == Ownership::Owned {
            // SAFETY: all children are destroyed; the messenger is destroyed before the
            // instance; the sink `Arc` is still held by `self`.
            unsafe {
                self.device.destroy_device(None);
                if let Some(du) = &self.debug_utils_instance {
                    if self.messenger != vk::DebugUtilsMessengerEXT::null() {
                        du.destroy_debug_utils_messenger(self.messenger, None);
                    }
                }
                self.instance.destroy_instance(None);
            }
        }
        leaked
            .into_iter()
            .map(|((kind, _), name)| format!("{kind:?} {name:?}"))
            .collect()
    }

    /// Wait idle (see `teardown`: never for an engine's work), check that no
    /// image/buffer/sampler/pipeline/query pool made through this context is alive and no validation message was captured, then destroy what the
    /// context owns. Leaked objects are destroyed too, and named in the error.
    pub fn finish(mut self) -> Result<(), VkError> {
        let leaked = self.teardown();
        let messages = self.take_validation_messages();
        if leaked.is_empty() && messages.is_empty() {
            Ok(())
        } else {
            Err(VkError::Finish { leaked, messages })
        }
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        if self.torn_down {
            return;
        }
        eprintln!(
            "\n!!!!!!!! skin-vk: Context dropped without finish(): destroying it now; \
             leaks and validation messages are NOT being checked !!!!!!!!"
        );
        let leaked = self.teardown();
        if !leaked.is_empty() {
            eprintln!("!!!!!!!! skin-vk: leaked objects: {}", leaked.join(", "));
        }
        for m in self.take_validation_messages() {
            eprintln!("!!!!!!!! skin-vk: unchecked validation message: {m}");
        }
    }
}

/// What [`Context::device_memory`] reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct DeviceMemory {
    /// Sum of the sizes of the live allocations (images, buffers), bytes.
    pub allocated_bytes: u64,
    /// Sum of the sizes of the `vkAllocateMemory` blocks held (allocated plus free space), bytes.
    pub reserved_bytes: u64,
}
