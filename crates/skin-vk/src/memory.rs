//! Device memory: every allocation goes through `gpu-allocator` here, counted (live allocations
//! and bytes, [`Context::memory_usage`]) and held to the device's stated memory.
//!
//! **The heap guard.** An allocation that would take the bytes in use past the sum of the
//! device's memory heaps is refused with [`VkError::DeviceMemoryFull`] before the driver is
//! asked. A GPU's driver refuses it anyway (`VK_ERROR_OUT_OF_DEVICE_MEMORY`); a driver that
//! overcommits does not: lavapipe (Mesa 22.3) reports one 2 GiB heap and granted five 1 GiB
//! `vkAllocateMemory` calls in a row (measured, validation on and silent), host memory that a
//! frame then writes, so a setting too large for the machine ends with the operating system
//! killing the process instead of an error. With the guard every device behaves like its
//! `VkPhysicalDeviceMemoryProperties` say.

use std::sync::atomic::{AtomicU64, Ordering};

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use crate::context::Context;
use crate::error::VkError;
use crate::faults::FaultKind;
use crate::resources::ImageDesc;

/// What the context holds of the device's memory now.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MemoryUsage {
    /// Live allocations (images and buffers not yet destroyed).
    pub allocations: u64,
    /// Their bytes (each allocation's size, alignment padding included).
    pub allocated_bytes: u64,
    /// Bytes of the `vkDeviceMemory` blocks `gpu-allocator` holds (at least `allocated_bytes`;
    /// it keeps blocks to sub-allocate from).
    pub block_bytes: u64,
    /// The device's memory: the sum of its heaps ([`crate::DeviceInfo::memory_heap_bytes`]).
    pub heap_bytes: u64,
}

/// Live allocation count and bytes, updated by [`Context::allocate`] and [`Context::free`].
#[derive(Default)]
pub(crate) struct LiveMemory {
    allocations: AtomicU64,
    bytes: AtomicU64,
}

/// `1.50 GiB`, `12.0 MiB`, `512 B`: byte counts in messages.
pub fn format_bytes(bytes: u64) -> String {
    const KIB: f64 = 1024.0;
    let b = bytes as f64;
    if b >= KIB * KIB * KIB {
        format!("{:.2} GiB", b / (KIB * KIB * KIB))
    } else if b >= KIB * KIB {
        format!("{:.1} MiB", b / (KIB * KIB))
    } else if b >= KIB {
        format!("{:.1} KiB", b / KIB)
    } else {
        format!("{bytes} B")
    }
}

impl Context {
    /// Live allocations, their bytes, the allocator's blocks and the device's memory.
    pub fn memory_usage(&self) -> MemoryUsage {
        MemoryUsage {
            allocations: self.memory.allocations.load(Ordering::Relaxed),
            allocated_bytes: self.memory.bytes.load(Ordering::Relaxed),
            block_bytes: self.allocator().capacity(),
            heap_bytes: self.heap_bytes(),
        }
    }

    fn heap_bytes(&self) -> u64 {
        self.info.memory_heap_bytes.iter().sum()
    }

    /// The memory an image of `desc` would take (`vkGetDeviceImageMemoryRequirements`, Vulkan
    /// 1.3: no image is created), with the optimal tiling [`Context::create_image`] uses.
    pub fn image_memory_bytes(&self, desc: &ImageDesc) -> u64 {
        let info = crate::resources::image_create_info(desc);
        let query = vk::DeviceImageMemoryRequirements::default().create_info(&info);
        let mut req = vk::MemoryRequirements2::default();
        // SAFETY: `info` is a complete 2D image description; the out-struct lives on the stack.
        unsafe {
            self.device
                .get_device_image_memory_requirements(&query, &mut req)
        };
        req.memory_requirements.size
    }

    /// Allocate memory for `name` (see the module docs for the heap guard).
    pub(crate) fn allocate(
        &self,
        name: &str,
        requirements: vk::MemoryRequirements,
        location: MemoryLocation,
        linear: bool,
    ) -> Result<Allocation, VkError> {
        let alloc_error = |source| VkError::Alloc {
            name: name.to_owned(),
            source,
        };
        self.fault_point(FaultKind::Allocation, "vkAllocateMemory", name)
            .map_err(|_| alloc_error(gpu_allocator::AllocationError::OutOfMemory))?;
        let in_use = self.memory.bytes.load(Ordering::Relaxed);
        let heap = self.heap_bytes();
        if in_use.saturating_add(requirements.size) > heap {
            return Err(VkError::DeviceMemoryFull {
                name: name.to_owned(),
                size: requirements.size,
                in_use,
                heap,
            });
        }
        let a = self
            .allocator()
            .allocate(&AllocationCreateDesc {
                name,
                requirements,
                location,
                linear,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            })
            .map_err(alloc_error)?;
        self.allocations.fetch_add(1, Ordering::Relaxed);
        self.memory.allocations.fetch_add(1, Ordering::Relaxed);
        self.memory.bytes.fetch_add(a.size(), Ordering::Relaxed);
        Ok(a)
    }

    pub(crate) fn free(&self, allocation: Option<Allocation>) {
        if let Some(a) = allocation {
            self.memory.allocations.fetch_sub(1, Ordering::Relaxed);
            self.memory.bytes.fetch_sub(a.size(), Ordering::Relaxed);
            // Freeing only fails for a foreign allocation, which cannot happen here.
            let _ = self.allocator().free(a);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::format_bytes;

    #[test]
    fn bytes_read_in_the_largest_unit_that_fits() {
        assert_eq!(format_bytes(512), "512 B");
        assert_eq!(format_bytes(1536), "1.5 KiB");
        assert_eq!(format_bytes(12 << 20), "12.0 MiB");
        assert_eq!(format_bytes(3 << 29), "1.50 GiB");
    }
}
