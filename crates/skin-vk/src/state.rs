//! Where an image is in the pipeline: the one `ImageState` of the device layer and the render
//! graph (imports, exports, uploads, readbacks).
//!
//! A state names the layout and the stages and accesses that earlier writes are visible to
//! (or, with write bits, the last write, not yet made available). The accesses are exact,
//! as the render graph's planner compares them with its own uses: a sampled read is
//! `SHADER_SAMPLED_READ`, a storage read `SHADER_STORAGE_READ`, never the broader
//! `SHADER_READ` (which would claim visibility to reads that never got it).

use ash::vk;

type S = vk::PipelineStageFlags2;
type A = vk::AccessFlags2;

/// Layout + stage + access of an image (Vulkan 1.3, synchronization2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ImageState {
    pub layout: vk::ImageLayout,
    pub stage: vk::PipelineStageFlags2,
    pub access: vk::AccessFlags2,
}

const DEPTH_TESTS: S =
    S::from_raw(S::EARLY_FRAGMENT_TESTS.as_raw() | S::LATE_FRAGMENT_TESTS.as_raw());

impl ImageState {
    /// Freshly created: contents undefined, no prior access.
    pub const UNDEFINED: ImageState = ImageState {
        layout: vk::ImageLayout::UNDEFINED,
        stage: S::NONE,
        access: A::NONE,
    };
    /// Sampled by fragment and compute shaders: what [`crate::Context::upload_image`] leaves.
    pub const SHADER_READ: ImageState = ImageState {
        layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        stage: S::from_raw(S::FRAGMENT_SHADER.as_raw() | S::COMPUTE_SHADER.as_raw()),
        access: A::SHADER_SAMPLED_READ,
    };
    /// Ready for a copy out: what an export for readback asks for, and what
    /// [`crate::Context::read_image_rgba_f32`] reads from without a layout change.
    pub const TRANSFER_SRC: ImageState = ImageState {
        layout: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
        stage: S::TRANSFER,
        access: A::TRANSFER_READ,
    };
    /// Written as a colour attachment.
    pub const COLOR_ATTACHMENT: ImageState = ImageState {
        layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
        stage: S::COLOR_ATTACHMENT_OUTPUT,
        access: A::COLOR_ATTACHMENT_WRITE,
    };
    /// Written as a depth (and stencil) attachment. `ATTACHMENT_OPTIMAL` (synchronization2)
    /// rather than `DEPTH_ATTACHMENT_OPTIMAL`, which needs `separateDepthStencilLayouts`.
    pub const DEPTH_ATTACHMENT: ImageState = ImageState {
        layout: vk::ImageLayout::ATTACHMENT_OPTIMAL,
        stage: DEPTH_TESTS,
        access: A::DEPTH_STENCIL_ATTACHMENT_WRITE,
    };
    /// Written as a storage image by a compute shader.
    pub const COMPUTE_STORAGE_WRITE: ImageState = ImageState {
        layout: vk::ImageLayout::GENERAL,
        stage: S::COMPUTE_SHADER,
        access: A::SHADER_STORAGE_WRITE,
    };
    /// Read as a storage image (`imageLoad`) by a compute shader.
    pub const COMPUTE_STORAGE_READ: ImageState = ImageState {
        layout: vk::ImageLayout::GENERAL,
        stage: S::COMPUTE_SHADER,
        access: A::SHADER_STORAGE_READ,
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each named state carries the exact access of its use, and no layout that needs
    /// `separateDepthStencilLayouts`.
    #[test]
    fn named_states_carry_exact_accesses() {
        use vk::ImageLayout as L;
        assert_eq!(ImageState::SHADER_READ.access, A::SHADER_SAMPLED_READ);
        assert_eq!(
            ImageState::COMPUTE_STORAGE_READ.access,
            A::SHADER_STORAGE_READ
        );
        assert_eq!(
            ImageState::COMPUTE_STORAGE_WRITE.access,
            A::SHADER_STORAGE_WRITE
        );
        assert_eq!(ImageState::TRANSFER_SRC.access, A::TRANSFER_READ);
        assert_eq!(ImageState::DEPTH_ATTACHMENT.layout, L::ATTACHMENT_OPTIMAL);
        for s in [
            ImageState::UNDEFINED,
            ImageState::SHADER_READ,
            ImageState::TRANSFER_SRC,
            ImageState::COLOR_ATTACHMENT,
            ImageState::DEPTH_ATTACHMENT,
            ImageState::COMPUTE_STORAGE_WRITE,
            ImageState::COMPUTE_STORAGE_READ,
        ] {
            assert!(
                !s.access
                    .intersects(A::SHADER_READ | A::MEMORY_READ | A::MEMORY_WRITE),
                "{s:?}"
            );
        }
    }
}
