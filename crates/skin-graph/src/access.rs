//! What a pass does with a resource, and the exact synchronization2 stage / access / layout /
//! usage each use implies (Vulkan 1.3 spec §7.1 "Pipeline stages", §7.1.3 "Access types"; the
//! pairs follow the Khronos "Synchronization Examples" wiki).

use ash::vk;
use skin_vk::image_aspects;

/// Ways a pass reads an image.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ImageRead {
    /// Sampled (combined image sampler) in a vertex shader.
    SampledVertex,
    /// Sampled in a fragment shader.
    SampledFragment,
    /// Sampled in a compute shader.
    SampledCompute,
    /// `imageLoad` in a fragment shader (GENERAL layout).
    StorageFragment,
    /// `imageLoad` in a compute shader (GENERAL layout).
    StorageCompute,
    /// Depth attachment used for a read-only depth test.
    DepthAttachment,
    /// Source of a copy or blit.
    TransferSrc,
}

/// Ways a pass writes an image. Every write produces a new version of the image.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ImageWrite {
    /// Colour attachment, cleared or don't-care (previous contents not read).
    ColorAttachment,
    /// Colour attachment loaded or blended onto: reads the previous version.
    ColorAttachmentLoad,
    /// Depth attachment, cleared (depth test reads what the clear wrote).
    DepthAttachment,
    /// Depth attachment loaded: reads the previous version.
    DepthAttachmentLoad,
    /// `imageStore` only, in a compute shader; the pass must write every texel it needs later.
    StorageCompute,
    /// `imageLoad` + `imageStore` in a compute shader: reads the previous version.
    StorageReadWriteCompute,
    /// `imageStore` only, in a fragment shader.
    StorageFragment,
    /// `imageLoad` + `imageStore` in a fragment shader: reads the previous version.
    StorageReadWriteFragment,
    /// Destination of a clear, copy or blit covering the whole image.
    TransferDst,
}

/// Ways a pass reads a buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BufferRead {
    Vertex,
    Index,
    IndirectArgs,
    UniformVertex,
    UniformFragment,
    UniformCompute,
    StorageVertex,
    StorageFragment,
    StorageCompute,
    TransferSrc,
}

/// Ways a pass writes a buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BufferWrite {
    /// Storage buffer written (not read) in a compute shader.
    StorageCompute,
    /// Storage buffer read and written in a compute shader: reads the previous version.
    StorageReadWriteCompute,
    /// Storage buffer written in a fragment shader.
    StorageFragment,
    /// Destination of a copy or fill covering the whole buffer.
    TransferDst,
}

/// One declared use, image or buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Access {
    ImageRead(ImageRead),
    ImageWrite(ImageWrite),
    BufferRead(BufferRead),
    BufferWrite(BufferWrite),
}

/// The stage and access a buffer is in (imports) or must end in (exports).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct BufferState {
    pub stage: vk::PipelineStageFlags2,
    pub access: vk::AccessFlags2,
}

impl BufferState {
    /// No prior access.
    pub const NONE: BufferState = BufferState {
        stage: vk::PipelineStageFlags2::NONE,
        access: vk::AccessFlags2::NONE,
    };
}

/// Every access bit that writes memory: these (and only these) need an availability operation
/// in a later barrier's source scope (spec §7.1.3; reads never do).
pub const WRITE_ACCESSES: vk::AccessFlags2 = vk::AccessFlags2::from_raw(
    vk::AccessFlags2::SHADER_WRITE.as_raw()
        | vk::AccessFlags2::SHADER_STORAGE_WRITE.as_raw()
        | vk::AccessFlags2::COLOR_ATTACHMENT_WRITE.as_raw()
        | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE.as_raw()
        | vk::AccessFlags2::TRANSFER_WRITE.as_raw()
        | vk::AccessFlags2::HOST_WRITE.as_raw()
        | vk::AccessFlags2::MEMORY_WRITE.as_raw(),
);

/// Everything the planner needs to know about one use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct UseInfo {
    pub stage: vk::PipelineStageFlags2,
    /// Destination access of a barrier before this use.
    pub access: vk::AccessFlags2,
    /// Image layout this use needs (UNDEFINED for buffers).
    pub layout: vk::ImageLayout,
    /// Produces a new version.
    pub is_write: bool,
    /// Reads the version before the write (load / blend / read-modify-write).
    pub reads_previous: bool,
    pub image_usage: vk::ImageUsageFlags,
    pub buffer_usage: vk::BufferUsageFlags,
}

type S = vk::PipelineStageFlags2;
type A = vk::AccessFlags2;

fn image(stage: S, access: A, layout: vk::ImageLayout, usage: vk::ImageUsageFlags) -> UseInfo {
    UseInfo {
        stage,
        access,
        layout,
        is_write: access.intersects(WRITE_ACCESSES),
        reads_previous: false,
        image_usage: usage,
        buffer_usage: vk::BufferUsageFlags::empty(),
    }
}

fn buffer(stage: S, access: A, usage: vk::BufferUsageFlags) -> UseInfo {
    UseInfo {
        stage,
        access,
        layout: vk::ImageLayout::UNDEFINED,
        is_write: access.intersects(WRITE_ACCESSES),
        reads_previous: false,
        image_usage: vk::ImageUsageFlags::empty(),
        buffer_usage: usage,
    }
}

/// Is this a depth and/or stencil format (its read-only uses then share one layout)?
fn is_depth_stencil(format: vk::Format) -> bool {
    image_aspects(format).intersects(vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL)
}

/// The layout of a depth/stencil attachment: synchronization2's `ATTACHMENT_OPTIMAL` /
/// `READ_ONLY_OPTIMAL`, which apply to the depth and the stencil aspect alike. The
/// `DEPTH_*_OPTIMAL` layouts would need `separateDepthStencilLayouts`, which engine devices
/// need not have enabled; synchronization2 is required anyway.
pub(crate) fn depth_layout(read_only: bool) -> vk::ImageLayout {
    if read_only {
        vk::ImageLayout::READ_ONLY_OPTIMAL
    } else {
        vk::ImageLayout::ATTACHMENT_OPTIMAL
    }
}

/// The layout a sampled read needs: `SHADER_READ_ONLY_OPTIMAL` for colour, and for depth
/// formats the one read-only layout every read-only use of a depth image shares, so that a
/// pass may test against a depth image read-only and sample it at once.
fn sampled_layout(format: vk::Format) -> vk::ImageLayout {
    if is_depth_stencil(format) {
        depth_layout(true)
    } else {
        vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL
    }
}

impl Access {
    /// Stage, access, layout and usage of this use on a resource of `format` (images only).
    pub(crate) fn info(self, format: vk::Format) -> UseInfo {
        use vk::ImageLayout as L;
        use vk::ImageUsageFlags as U;
        let depth_tests = S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS;
        let mut info = match self {
            Access::ImageRead(r) => match r {
                ImageRead::SampledVertex => image(
                    S::VERTEX_SHADER,
                    A::SHADER_SAMPLED_READ,
                    sampled_layout(format),
                    U::SAMPLED,
                ),
                ImageRead::SampledFragment => image(
                    S::FRAGMENT_SHADER,
                    A::SHADER_SAMPLED_READ,
                    sampled_layout(format),
                    U::SAMPLED,
                ),
                ImageRead::SampledCompute => image(
                    S::COMPUTE_SHADER,
                    A::SHADER_SAMPLED_READ,
                    sampled_layout(format),
                    U::SAMPLED,
                ),
                ImageRead::StorageFragment => image(
                    S::FRAGMENT_SHADER,
                    A::SHADER_STORAGE_READ,
                    L::GENERAL,
                    U::STORAGE,
                ),
                ImageRead::StorageCompute => image(
                    S::COMPUTE_SHADER,
                    A::SHADER_STORAGE_READ,
                    L::GENERAL,
                    U::STORAGE,
                ),
                ImageRead::DepthAttachment => image(
                    depth_tests,
                    A::DEPTH_STENCIL_ATTACHMENT_READ,
                    depth_layout(true),
                    U::DEPTH_STENCIL_ATTACHMENT,
                ),
                ImageRead::TransferSrc => image(
                    S::TRANSFER,
                    A::TRANSFER_READ,
                    L::TRANSFER_SRC_OPTIMAL,
                    U::TRANSFER_SRC,
                ),
            },
            Access::ImageWrite(w) => {
                let (info, reads_previous) = match w {
                    ImageWrite::ColorAttachment => (
                        image(
                            S::COLOR_ATTACHMENT_OUTPUT,
                            A::COLOR_ATTACHMENT_WRITE,
                            L::COLOR_ATTACHMENT_OPTIMAL,
                            U::COLOR_ATTACHMENT,
                        ),
                        false,
                    ),
                    ImageWrite::ColorAttachmentLoad => (
                        image(
                            S::COLOR_ATTACHMENT_OUTPUT,
                            A::COLOR_ATTACHMENT_READ | A::COLOR_ATTACHMENT_WRITE,
                            L::COLOR_ATTACHMENT_OPTIMAL,
                            U::COLOR_ATTACHMENT,
                        ),
                        true,
                    ),
                    // The depth test reads what the clear (or load) wrote: READ | WRITE either way.
                    ImageWrite::DepthAttachment | ImageWrite::DepthAttachmentLoad => (
                        image(
                            depth_tests,
                            A::DEPTH_STENCIL_ATTACHMENT_READ | A::DEPTH_STENCIL_ATTACHMENT_WRITE,
                            depth_layout(false),
                            U::DEPTH_STENCIL_ATTACHMENT,
                        ),
                        w == ImageWrite::DepthAttachmentLoad,
                    ),
                    ImageWrite::StorageCompute => (
                        image(
                            S::COMPUTE_SHADER,
                            A::SHADER_STORAGE_WRITE,
                            L::GENERAL,
                            U::STORAGE,
                        ),
                        false,
                    ),
                    ImageWrite::StorageReadWriteCompute => (
                        image(
                            S::COMPUTE_SHADER,
                            A::SHADER_STORAGE_READ | A::SHADER_STORAGE_WRITE,
                            L::GENERAL,
                            U::STORAGE,
                        ),
                        true,
                    ),
                    ImageWrite::StorageFragment => (
                        image(
                            S::FRAGMENT_SHADER,
                            A::SHADER_STORAGE_WRITE,
                            L::GENERAL,
                            U::STORAGE,
                        ),
                        false,
                    ),
                    ImageWrite::StorageReadWriteFragment => (
                        image(
                            S::FRAGMENT_SHADER,
                            A::SHADER_STORAGE_READ | A::SHADER_STORAGE_WRITE,
                            L::GENERAL,
                            U::STORAGE,
                        ),
                        true,
                    ),
                    ImageWrite::TransferDst => (
                        image(
                            S::TRANSFER,
                            A::TRANSFER_WRITE,
                            L::TRANSFER_DST_OPTIMAL,
                            U::TRANSFER_DST,
                        ),
                        false,
                    ),
                };
                UseInfo {
                    reads_previous,
                    ..info
                }
            }
            Access::BufferRead(r) => {
                use vk::BufferUsageFlags as B;
                match r {
                    BufferRead::Vertex => buffer(
                        S::VERTEX_ATTRIBUTE_INPUT,
                        A::VERTEX_ATTRIBUTE_READ,
                        B::VERTEX_BUFFER,
                    ),
                    BufferRead::Index => buffer(S::INDEX_INPUT, A::INDEX_READ, B::INDEX_BUFFER),
                    BufferRead::IndirectArgs => buffer(
                        S::DRAW_INDIRECT,
                        A::INDIRECT_COMMAND_READ,
                        B::INDIRECT_BUFFER,
                    ),
                    BufferRead::UniformVertex => {
                        buffer(S::VERTEX_SHADER, A::UNIFORM_READ, B::UNIFORM_BUFFER)
                    }
                    BufferRead::UniformFragment => {
                        buffer(S::FRAGMENT_SHADER, A::UNIFORM_READ, B::UNIFORM_BUFFER)
                    }
                    BufferRead::UniformCompute => {
                        buffer(S::COMPUTE_SHADER, A::UNIFORM_READ, B::UNIFORM_BUFFER)
                    }
                    BufferRead::StorageVertex => {
                        buffer(S::VERTEX_SHADER, A::SHADER_STORAGE_READ, B::STORAGE_BUFFER)
                    }
                    BufferRead::StorageFragment => buffer(
                        S::FRAGMENT_SHADER,
                        A::SHADER_STORAGE_READ,
                        B::STORAGE_BUFFER,
                    ),
                    BufferRead::StorageCompute => {
                        buffer(S::COMPUTE_SHADER, A::SHADER_STORAGE_READ, B::STORAGE_BUFFER)
                    }
                    BufferRead::TransferSrc => {
                        buffer(S::TRANSFER, A::TRANSFER_READ, B::TRANSFER_SRC)
                    }
                }
            }
            Access::BufferWrite(w) => {
                use vk::BufferUsageFlags as B;
                let (info, reads_previous) = match w {
                    BufferWrite::StorageCompute => (
                        buffer(
                            S::COMPUTE_SHADER,
                            A::SHADER_STORAGE_WRITE,
                            B::STORAGE_BUFFER,
                        ),
                        false,
                    ),
                    BufferWrite::StorageReadWriteCompute => (
                        buffer(
                            S::COMPUTE_SHADER,
                            A::SHADER_STORAGE_READ | A::SHADER_STORAGE_WRITE,
                            B::STORAGE_BUFFER,
                        ),
                        true,
                    ),
                    BufferWrite::StorageFragment => (
                        buffer(
                            S::FRAGMENT_SHADER,
                            A::SHADER_STORAGE_WRITE,
                            B::STORAGE_BUFFER,
                        ),
                        false,
                    ),
                    BufferWrite::TransferDst => (
                        buffer(S::TRANSFER, A::TRANSFER_WRITE, B::TRANSFER_DST),
                        false,
                    ),
                };
                UseInfo {
                    reads_previous,
                    ..info
                }
            }
        };
        debug_assert_eq!(
            info.is_write,
            matches!(self, Access::ImageWrite(_) | Access::BufferWrite(_))
        );
        info.is_write = matches!(self, Access::ImageWrite(_) | Access::BufferWrite(_));
        info
    }

    /// Does this use read the version it names (reads, and load / read-modify-write writes)?
    pub fn reads_version(self) -> bool {
        let info = self.info(vk::Format::UNDEFINED);
        !info.is_write || info.reads_previous
    }

    pub(crate) fn is_image(self) -> bool {
        matches!(self, Access::ImageRead(_) | Access::ImageWrite(_))
    }
}

/// Usage an image of `format` needs to be in `layout` (for exports: the next user's layout).
/// `READ_ONLY_OPTIMAL` says nothing (sampled or depth-tested), so it adds none.
pub(crate) fn usage_for_layout(layout: vk::ImageLayout, format: vk::Format) -> vk::ImageUsageFlags {
    use vk::ImageLayout as L;
    use vk::ImageUsageFlags as U;
    match layout {
        L::TRANSFER_SRC_OPTIMAL => U::TRANSFER_SRC,
        L::TRANSFER_DST_OPTIMAL => U::TRANSFER_DST,
        L::SHADER_READ_ONLY_OPTIMAL => U::SAMPLED,
        L::COLOR_ATTACHMENT_OPTIMAL => U::COLOR_ATTACHMENT,
        L::ATTACHMENT_OPTIMAL if is_depth_stencil(format) => U::DEPTH_STENCIL_ATTACHMENT,
        L::ATTACHMENT_OPTIMAL => U::COLOR_ATTACHMENT,
        L::DEPTH_ATTACHMENT_OPTIMAL
        | L::DEPTH_READ_ONLY_OPTIMAL
        | L::DEPTH_STENCIL_ATTACHMENT_OPTIMAL
        | L::DEPTH_STENCIL_READ_ONLY_OPTIMAL => U::DEPTH_STENCIL_ATTACHMENT,
        _ => U::empty(),
    }
}
