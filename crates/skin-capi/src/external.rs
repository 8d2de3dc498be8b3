//! A context on an engine's Vulkan objects, and everything checked before it is made.
//!
//! `ash` fills an entry point the driver or loader does not provide with a stub that panics
//! without unwinding (the process aborts: no `catch_unwind` can help). So every entry point is
//! loaded through a closure that records the names that came back NULL, and the context is made
//! only when none of those skin may call is missing. Then the requirements that Vulkan gives no
//! way to query on a created device (the instance's apiVersion, the extensions and features the
//! device was created with) are read from what the engine declares, and checked with those the
//! physical device reports (its version, its extensions, the queue family's flags and timestamp
//! bits). Every missing piece is named, together, in one `SKIN_ERROR_VULKAN`.

use std::ffi::{c_char, c_void, CStr};
use std::sync::Arc;

use ash::vk;
use skin_vk::{Context, ExternalHandles, QueueLock, VkError};

use crate::args;
use crate::error::CapiError;
use crate::types::SkinExternalHandles;

const F: &str = "skin_context_create_external";

/// The device extensions the renderer uses.
pub(crate) const REQUIRED_DEVICE_EXTENSIONS: [&CStr; 1] = [ash::khr::push_descriptor::NAME];

/// Extension entry points the renderer calls (core 1.0 to 1.3 ones are all required).
const EXTENSION_ENTRY_POINTS: [&CStr; 1] = [c"vkCmdPushDescriptorSetKHR"];
/// `VK_EXT_debug_utils` entry points called when the engine says the instance enabled it.
const DEBUG_UTILS_ENTRY_POINTS: [&CStr; 3] = [
    c"vkSetDebugUtilsObjectNameEXT",
    c"vkCmdBeginDebugUtilsLabelEXT",
    c"vkCmdEndDebugUtilsLabelEXT",
];

/// Longest feature chain walked (a longer one is taken for a cycle).
const MAX_CHAIN: usize = 64;

/// What the engine declares it enabled at `vkCreateDevice`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub(crate) struct Enabled {
    pub extensions: Vec<String>,
    pub synchronization2: bool,
    pub dynamic_rendering: bool,
}

/// Everything the requirements are decided on (gathered from Vulkan and the engine).
#[derive(Clone, Debug, Default)]
pub(crate) struct Facts {
    pub instance_api_version: u32,
    pub device_name: String,
    pub device_api_version: u32,
    pub supported_extensions: Vec<String>,
    pub enabled: Enabled,
    pub queue_family: u32,
    pub families: Vec<vk::QueueFamilyProperties>,
    /// Entry points skin calls that came back NULL.
    pub missing_entry_points: Vec<String>,
}

fn version(v: u32) -> String {
    format!(
        "{}.{}.{}",
        vk::api_version_major(v),
        vk::api_version_minor(v),
        vk::api_version_patch(v)
    )
}

fn entry_point_list(names: &[String]) -> String {
    const SHOWN: usize = 8;
    let mut s = names[..names.len().min(SHOWN)].join(", ");
    if names.len() > SHOWN {
        s += &format!(" and {} more", names.len() - SHOWN);
    }
    s
}

/// Every requirement `facts` does not meet, each a sentence naming it (empty: all met).
pub(crate) fn missing_requirements(facts: &Facts) -> Vec<String> {
    let mut missing = Vec::new();
    if facts.instance_api_version < vk::API_VERSION_1_3 {
        missing.push(format!(
            "handles->instance_api_version = {} ({}): the instance must be created with \
             VkApplicationInfo::apiVersion >= 1.3",
            facts.instance_api_version,
            version(facts.instance_api_version)
        ));
    }
    if facts.device_api_version < vk::API_VERSION_1_3 {
        missing.push(format!(
            "the physical device {:?} is Vulkan {}, 1.3 is needed",
            facts.device_name,
            version(facts.device_api_version)
        ));
    }
    for ext in REQUIRED_DEVICE_EXTENSIONS {
        let name = ext.to_string_lossy();
        if !facts.supported_extensions.iter().any(|e| *e == name) {
            missing.push(format!("the device does not support {name}"));
        } else if !facts.enabled.extensions.iter().any(|e| *e == name) {
            missing.push(format!(
                "{name} is not among the device's enabled extensions \
                 (handles->enabled_device_extensions)"
            ));
        }
    }
    for (on, feature) in [
        (facts.enabled.synchronization2, "synchronization2"),
        (facts.enabled.dynamic_rendering, "dynamicRendering"),
    ] {
        if !on {
            missing.push(format!(
                "the feature {feature} is not enabled in handles->enabled_features (enable it \
                 with VkPhysicalDeviceVulkan13Features at vkCreateDevice)"
            ));
        }
    }
    match facts.families.get(facts.queue_family as usize) {
        None => missing.push(format!(
            "handles->queue_family = {} is not a queue family of the device (it has {})",
            facts.queue_family,
            facts.families.len()
        )),
        Some(family) => {
            let want = vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE;
            if !family.queue_flags.contains(want) {
                missing.push(format!(
                    "queue family {} has flags {:?}; graphics and compute are needed",
                    facts.queue_family, family.queue_flags
                ));
            }
            if family.timestamp_valid_bits == 0 {
                missing.push(format!(
                    "queue family {} has no timestamp support (timestampValidBits = 0); \
                     per-pass GPU times need it",
                    facts.queue_family
                ));
            }
        }
    }
    if !facts.missing_entry_points.is_empty() {
        missing.push(format!(
            "{} entry point(s) skin calls are NULL: {}",
            facts.missing_entry_points.len(),
            entry_point_list(&facts.missing_entry_points)
        ));
    }
    missing
}

/// Walks the feature structs of `chain` (a `VkDeviceCreateInfo` or the first struct of its
/// `pNext` chain). Returns whether synchronization2 and dynamicRendering are on, and the
/// extensions of a `VkDeviceCreateInfo` met on the way.
///
/// # Safety
/// `chain` is a valid Vulkan structure chain (each node starts with sType and pNext).
unsafe fn read_feature_chain(
    chain: *const c_void,
) -> Result<(bool, bool, Option<Vec<String>>), CapiError> {
    let (mut sync2, mut dynamic, mut create_info_exts) = (false, false, None);
    let mut node = chain.cast::<vk::BaseInStructure<'_>>();
    for _ in 0..MAX_CHAIN {
        if node.is_null() {
            return Ok((sync2, dynamic, create_info_exts));
        }
        if !node.is_aligned() {
            return Err(CapiError::invalid(
                F,
                "handles->enabled_features",
                format!("has a structure at {node:p} that is not aligned"),
            ));
        }
        // SAFETY: a node of a valid chain (caller's contract); each branch reads the struct its
        // sType says it is.
        unsafe {
            match (*node).s_type {
                vk::StructureType::PHYSICAL_DEVICE_VULKAN_1_3_FEATURES => {
                    let f = &*node.cast::<vk::PhysicalDeviceVulkan13Features<'_>>();
                    sync2 |= f.synchronization2 == vk::TRUE;
                    dynamic |= f.dynamic_rendering == vk::TRUE;
                }
                vk::StructureType::PHYSICAL_DEVICE_SYNCHRONIZATION_2_FEATURES => {
                    let f = &*node.cast::<vk::PhysicalDeviceSynchronization2Features<'_>>();
                    sync2 |= f.synchronization2 == vk::TRUE;
                }
                vk::StructureType::PHYSICAL_DEVICE_DYNAMIC_RENDERING_FEATURES => {
                    let f = &*node.cast::<vk::PhysicalDeviceDynamicRenderingFeatures<'_>>();
                    dynamic |= f.dynamic_rendering == vk::TRUE;
                }
                vk::StructureType::DEVICE_CREATE_INFO => {
                    let ci = &*node.cast::<vk::DeviceCreateInfo<'_>>();
                    let names = args::slice(
                        F,
                        "handles->enabled_features->ppEnabledExtensionNames",
                        ci.pp_enabled_extension_names,
                        ci.enabled_extension_count as usize,
                    )?;
                    create_info_exts = Some(extension_names(
                        "handles->enabled_features->ppEnabledExtensionNames",
                        names,
                    )?);
                }
                _ => {}
            }
            node = (*node).p_next;
        }
    }
    Err(CapiError::invalid(
        F,
        "handles->enabled_features",
        format!("is a chain of more than {MAX_CHAIN} structures (a cycle?)"),
    ))
}

/// # Safety
/// Each name is NULL or a NUL-terminated string.
unsafe fn extension_names(arg: &str, names: &[*const c_char]) -> Result<Vec<String>, CapiError> {
    names
        .iter()
        .enumerate()
        .map(|(i, &p)| {
            // SAFETY: caller's contract.
            unsafe { args::required_str(F, &format!("{arg}[{i}]"), p) }.map(str::to_string)
        })
        .collect()
}

/// The engine's queue lock callbacks as a [`QueueLock`].
struct EngineQueueLock {
    lock: unsafe extern "C" fn(*mut c_void, vk::Queue),
    unlock: unsafe extern "C" fn(*mut c_void, vk::Queue),
    user_data: *mut c_void,
    queue: vk::Queue,
}

// SAFETY: the header requires the callbacks to be callable from any thread, with this user data.
unsafe impl Send for EngineQueueLock {}
// SAFETY: as above.
unsafe impl Sync for EngineQueueLock {}

impl QueueLock for EngineQueueLock {
    fn lock(&self) {
        // SAFETY: the engine's callback with its own user data (header contract).
        unsafe { (self.lock)(self.user_data, self.queue) }
    }
    fn unlock(&self) {
        // SAFETY: as above.
        unsafe { (self.unlock)(self.user_data, self.queue) }
    }
}

/// Loads a function table through `get`, recording the names that came back NULL.
fn recording<'a>(
    missing: &'a mut Vec<String>,
    mut get: impl FnMut(&CStr) -> vk::PFN_vkVoidFunction + 'a,
) -> impl FnMut(&CStr) -> *const c_void + 'a {
    move |name| match get(name) {
        Some(f) => f as *const c_void,
        None => {
            missing.push(name.to_string_lossy().into_owned());
            std::ptr::null()
        }
    }
}

/// Checks the engine's handles and wraps them.
///
/// # Safety
/// `h`'s handles are valid, belong together and outlive the context; its pointers are NULL or
/// valid (header contract).
pub(crate) unsafe fn create(h: &SkinExternalHandles) -> Result<Context, CapiError> {
    for (arg, null) in [
        ("handles->instance", h.instance == vk::Instance::null()),
        (
            "handles->physical_device",
            h.physical_device == vk::PhysicalDevice::null(),
        ),
        ("handles->device", h.device == vk::Device::null()),
        ("handles->queue", h.queue == vk::Queue::null()),
        ("handles->enabled_features", h.enabled_features.is_null()),
    ] {
        if null {
            return Err(CapiError::null(F, arg));
        }
    }
    let lock: Option<Arc<dyn QueueLock>> = match (h.lock_queue, h.unlock_queue) {
        (Some(lock), Some(unlock)) => Some(Arc::new(EngineQueueLock {
            lock,
            unlock,
            user_data: h.queue_lock_user_data,
            queue: h.queue,
        })),
        (None, None) => None,
        _ => {
            return Err(CapiError::invalid(
                F,
                "handles->lock_queue",
                "and handles->unlock_queue must both be set or both be NULL".into(),
            ))
        }
    };
    // SAFETY: the chain is valid (header contract).
    let (sync2, dynamic, create_info_exts) = unsafe { read_feature_chain(h.enabled_features) }?;
    let declared = if h.enabled_device_extensions.is_null() && h.enabled_device_extension_count == 0
    {
        create_info_exts.ok_or_else(|| {
            CapiError::null(
                F,
                "handles->enabled_device_extensions (it may be NULL only when \
                 handles->enabled_features points to the VkDeviceCreateInfo)",
            )
        })?
    } else {
        // SAFETY: an array of `count` string pointers (header contract).
        let names = unsafe {
            args::slice(
                F,
                "handles->enabled_device_extensions",
                h.enabled_device_extensions,
                h.enabled_device_extension_count as usize,
            )
        }?;
        // SAFETY: as above.
        unsafe { extension_names("handles->enabled_device_extensions", names) }?
    };

    let entry = match h.get_instance_proc_addr {
        // SAFETY: the engine's vkGetInstanceProcAddr (header contract).
        Some(gipa) => unsafe {
            ash::Entry::from_static_fn(ash::StaticFn {
                get_instance_proc_addr: gipa,
            })
        },
        // SAFETY: loads the system Vulkan loader; its global functions have no preconditions.
        None => unsafe { ash::Entry::load() }.map_err(|e| CapiError::Vulkan {
            func: F,
            source: VkError::Loader(e),
        })?,
    };
    let gipa = entry.static_fn().get_instance_proc_addr;
    let mut missing = Vec::new();
    // SAFETY: `instance` is the engine's live instance; every name is asked of its gipa.
    let instance = unsafe {
        ash::Instance::load_with(
            recording(&mut missing, |name| gipa(h.instance, name.as_ptr())),
            h.instance,
        )
    };
    if !missing.is_empty() {
        // Nothing else may be called: even the queries below could be stubs.
        return Err(CapiError::Requirements {
            func: F,
            missing: vec![format!(
                "{} instance entry point(s) are NULL: {} (is handles->instance a Vulkan 1.3 \
                 instance of this get_instance_proc_addr?)",
                missing.len(),
                entry_point_list(&missing)
            )],
        });
    }
    let gdpa = instance.fp_v1_0().get_device_proc_addr;
    // SAFETY: `device` is the engine's live device of this instance.
    let device = unsafe {
        ash::Device::load_with(
            recording(&mut missing, |name| gdpa(h.device, name.as_ptr())),
            h.device,
        )
    };
    let mut extension_fns: Vec<&CStr> = EXTENSION_ENTRY_POINTS.to_vec();
    if h.debug_utils_enabled != 0 {
        extension_fns.extend(DEBUG_UTILS_ENTRY_POINTS);
    }
    for name in extension_fns {
        // SAFETY: as above.
        if unsafe { gdpa(h.device, name.as_ptr()) }.is_none() {
            missing.push(name.to_string_lossy().into_owned());
        }
    }

    let pd = h.physical_device;
    // SAFETY: queries of the engine's physical device through checked instance functions.
    let (props, families, exts) = unsafe {
        (
            instance.get_physical_device_properties(pd),
            instance.get_physical_device_queue_family_properties(pd),
            instance
                .enumerate_device_extension_properties(pd)
                .map_err(|result| CapiError::Vulkan {
                    func: F,
                    source: VkError::Vk {
                        call: "vkEnumerateDeviceExtensionProperties",
                        result,
                    },
                })?,
        )
    };
    let facts = Facts {
        instance_api_version: h.instance_api_version,
        device_name: props
            .device_name_as_c_str()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        device_api_version: props.api_version,
        supported_extensions: exts
            .iter()
            .filter_map(|e| e.extension_name_as_c_str().ok())
            .map(|n| n.to_string_lossy().into_owned())
            .collect(),
        enabled: Enabled {
            extensions: declared,
            synchronization2: sync2,
            dynamic_rendering: dynamic,
        },
        queue_family: h.queue_family,
        families,
        missing_entry_points: missing,
    };
    let problems = missing_requirements(&facts);
    if !problems.is_empty() {
        return Err(CapiError::Requirements {
            func: F,
            missing: problems,
        });
    }
    let ext = ExternalHandles {
        entry,
        instance,
        physical_device: pd,
        device,
        queue: h.queue,
        queue_family: h.queue_family,
        debug_utils_enabled: h.debug_utils_enabled != 0,
    };
    // SAFETY: the handles' validity and lifetime are the caller's contract; the requirements
    // `from_external` states were checked above.
    let ctx = unsafe {
        match lock {
            Some(lock) => Context::from_external_with_queue_lock(ext, lock),
            None => Context::from_external(ext),
        }
    };
    ctx.map_err(|source| CapiError::Vulkan { func: F, source })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn good() -> Facts {
        Facts {
            instance_api_version: vk::API_VERSION_1_3,
            device_name: "test gpu".into(),
            device_api_version: vk::make_api_version(0, 1, 3, 250),
            supported_extensions: vec!["VK_KHR_push_descriptor".into()],
            enabled: Enabled {
                extensions: vec!["VK_KHR_push_descriptor".into()],
                synchronization2: true,
                dynamic_rendering: true,
            },
            queue_family: 0,
            families: vec![vk::QueueFamilyProperties {
                queue_flags: vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE,
                queue_count: 1,
                timestamp_valid_bits: 64,
                ..Default::default()
            }],
            missing_entry_points: vec![],
        }
    }

    #[test]
    fn a_device_with_everything_meets_the_requirements() {
        assert_eq!(missing_requirements(&good()), Vec::<String>::new());
    }

    #[test]
    fn each_missing_requirement_is_named() {
        let cases: Vec<(Facts, &str)> = vec![
            (
                Facts {
                    instance_api_version: vk::API_VERSION_1_2,
                    ..good()
                },
                "instance_api_version = 4202496 (1.2.0)",
            ),
            (
                Facts {
                    device_api_version: vk::API_VERSION_1_1,
                    ..good()
                },
                "\"test gpu\" is Vulkan 1.1.0",
            ),
            (
                Facts {
                    supported_extensions: vec![],
                    ..good()
                },
                "does not support VK_KHR_push_descriptor",
            ),
            (
                Facts {
                    enabled: Enabled {
                        extensions: vec![],
                        ..good().enabled
                    },
                    ..good()
                },
                "VK_KHR_push_descriptor is not among the device's enabled extensions",
            ),
            (
                Facts {
                    enabled: Enabled {
                        synchronization2: false,
                        ..good().enabled
                    },
                    ..good()
                },
                "synchronization2 is not enabled",
            ),
            (
                Facts {
                    enabled: Enabled {
                        dynamic_rendering: false,
                        ..good().enabled
                    },
                    ..good()
                },
                "dynamicRendering is not enabled",
            ),
            (
                Facts {
                    queue_family: 3,
                    ..good()
                },
                "queue_family = 3 is not a queue family of the device (it has 1)",
            ),
            (
                Facts {
                    families: vec![vk::QueueFamilyProperties {
                        queue_flags: vk::QueueFlags::COMPUTE | vk::QueueFlags::TRANSFER,
                        timestamp_valid_bits: 64,
                        ..Default::default()
                    }],
                    ..good()
                },
                "graphics and compute are needed",
            ),
            (
                Facts {
                    families: vec![vk::QueueFamilyProperties {
                        queue_flags: vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE,
                        timestamp_valid_bits: 0,
                        ..Default::default()
                    }],
                    ..good()
                },
                "no timestamp support",
            ),
            (
                Facts {
                    missing_entry_points: (0..10).map(|i| format!("vkFn{i}")).collect(),
                    ..good()
                },
                "10 entry point(s) skin calls are NULL: vkFn0, vkFn1, vkFn2, vkFn3, vkFn4, vkFn5, \
                 vkFn6, vkFn7 and 2 more",
            ),
        ];
        for (facts, needle) in cases {
            let missing = missing_requirements(&facts);
            assert_eq!(missing.len(), 1, "{missing:?}");
            assert!(
                missing[0].contains(needle),
                "{:?} lacks {needle:?}",
                missing[0]
            );
        }
    }
}
