//! The declared graph: resources, passes and their uses, exports. Pure data, no Vulkan calls.
//!
//! [`GraphDecl`] is the device-free core of [`crate::RenderGraph`]: it can be built, compiled,
//! hashed and dumped on a machine without a GPU (which is how the planner is unit-tested).

use std::collections::hash_map::DefaultHasher;
use std::hash::{Hash, Hasher};

use ash::vk;
use skin_vk::ImageState;

use crate::access::{Access, BufferState, ImageRead, ImageWrite};
use crate::handle::{Buffer, Handle, Image, ResourceKind};

/// An image without usage flags (the graph infers them): what a transient is created from, and
/// what the graph knows about an imported image.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct ImageInfo {
    pub name: String,
    pub width: u32,
    pub height: u32,
    pub format: vk::Format,
    pub mip_levels: u32,
}

impl ImageInfo {
    /// A single-mip 2D image.
    pub fn new(name: impl Into<String>, width: u32, height: u32, format: vk::Format) -> Self {
        ImageInfo {
            name: name.into(),
            width,
            height,
            format,
            mip_levels: 1,
        }
    }
}

/// A buffer without usage flags. Transient buffers are device-local.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct BufferInfo {
    pub name: String,
    pub size: u64,
}

impl BufferInfo {
    pub fn new(name: impl Into<String>, size: u64) -> Self {
        BufferInfo {
            name: name.into(),
            size,
        }
    }
}

/// How a colour attachment starts a pass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ColorLoad {
    Clear([f32; 4]),
    /// Keep (and blend onto) the previous version.
    Load,
    /// Every texel is overwritten; previous contents are not needed.
    DontCare,
}

/// How a depth attachment starts a pass. For a depth/stencil format the stencil aspect
/// follows: cleared to 0 with `Clear`, loaded with `Load`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DepthLoad {
    Clear(f32),
    Load,
}

/// The structural part of an attachment (no clear value, so that an animated clear colour does
/// not change the graph's hash).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LoadKind {
    Clear,
    Load,
    DontCare,
    /// Read-only depth: loaded, not stored.
    ReadOnly,
}

impl LoadKind {
    pub fn vk(self) -> vk::AttachmentLoadOp {
        match self {
            LoadKind::Clear => vk::AttachmentLoadOp::CLEAR,
            LoadKind::Load | LoadKind::ReadOnly => vk::AttachmentLoadOp::LOAD,
            LoadKind::DontCare => vk::AttachmentLoadOp::DONT_CARE,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub(crate) enum ImageOrigin {
    Transient,
    Imported {
        usage: vk::ImageUsageFlags,
        state: ImageState,
    },
}

#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub(crate) enum BufferOrigin {
    Transient,
    Imported {
        usage: vk::BufferUsageFlags,
        state: BufferState,
    },
}

#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub(crate) enum ResourceDecl {
    Image {
        info: ImageInfo,
        origin: ImageOrigin,
    },
    Buffer {
        info: BufferInfo,
        origin: BufferOrigin,
    },
}

impl ResourceDecl {
    pub(crate) fn name(&self) -> &str {
        match self {
            ResourceDecl::Image { info, .. } => &info.name,
            ResourceDecl::Buffer { info, .. } => &info.name,
        }
    }
    pub(crate) fn is_imported(&self) -> bool {
        matches!(
            self,
            ResourceDecl::Image {
                origin: ImageOrigin::Imported { .. },
                ..
            } | ResourceDecl::Buffer {
                origin: BufferOrigin::Imported { .. },
                ..
            }
        )
    }
    pub(crate) fn format(&self) -> vk::Format {
        match self {
            ResourceDecl::Image { info, .. } => info.format,
            ResourceDecl::Buffer { .. } => vk::Format::UNDEFINED,
        }
    }
}

/// One declared use. For a write, `version` is the version the handle had before the write;
/// the write produces `version + 1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct UseDecl {
    pub resource: u32,
    pub version: u32,
    pub access: Access,
}

#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub(crate) struct PassData {
    pub name: String,
    pub uses: Vec<UseDecl>,
    pub side_effect: bool,
    pub color_attachments: Vec<(u32, LoadKind)>,
    pub depth_attachment: Option<(u32, LoadKind)>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum ExportState {
    Image(ImageState),
    Buffer(BufferState),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct ExportDecl {
    pub resource: u32,
    pub version: u32,
    pub state: ExportState,
}

/// Everything that decides the compiled plan; its hash keys [`crate::GraphCache`].
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash)]
pub(crate) struct Structure {
    pub resources: Vec<ResourceDecl>,
    pub passes: Vec<PassData>,
    pub exports: Vec<ExportDecl>,
    /// Give every transient image its own device image (`GraphDecl::set_aliasing(false)`).
    pub no_aliasing: bool,
}

/// Per-frame values that do not change the plan.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct PassClears {
    pub colors: Vec<[f32; 4]>,
    pub depth: f32,
}

/// A declared graph without record closures or device resources.
#[derive(Clone, Debug, Default)]
pub struct GraphDecl {
    pub(crate) structure: Structure,
    pub(crate) clears: Vec<PassClears>,
}

impl GraphDecl {
    pub fn new() -> Self {
        Self::default()
    }

    fn push_resource(&mut self, r: ResourceDecl) -> u32 {
        self.structure.resources.push(r);
        (self.structure.resources.len() - 1) as u32
    }

    /// A transient image, created (or taken from the pool) by the graph; contents start undefined.
    pub fn create_image(&mut self, info: ImageInfo) -> Handle<Image> {
        Handle::new(self.push_resource(ResourceDecl::Image {
            info,
            origin: ImageOrigin::Transient,
        }))
    }

    /// A transient device-local buffer.
    pub fn create_buffer(&mut self, info: BufferInfo) -> Handle<Buffer> {
        Handle::new(self.push_resource(ResourceDecl::Buffer {
            info,
            origin: BufferOrigin::Transient,
        }))
    }

    /// An image owned elsewhere, with the usage it was created with and the state it is in now.
    pub fn import_image(
        &mut self,
        info: ImageInfo,
        usage: vk::ImageUsageFlags,
        state: ImageState,
    ) -> Handle<Image> {
        Handle::new(self.push_resource(ResourceDecl::Image {
            info,
            origin: ImageOrigin::Imported { usage, state },
        }))
    }

    /// A buffer owned elsewhere, with its usage and the state it is in now.
    pub fn import_buffer(
        &mut self,
        info: BufferInfo,
        usage: vk::BufferUsageFlags,
        state: BufferState,
    ) -> Handle<Buffer> {
        Handle::new(self.push_resource(ResourceDecl::Buffer {
            info,
            origin: BufferOrigin::Imported { usage, state },
        }))
    }

    /// Keep this version: passes it depends on are not culled, and after the last pass the image
    /// is moved into `state` (a final barrier batch).
    pub fn export_image(&mut self, handle: Handle<Image>, state: ImageState) {
        self.structure.exports.push(ExportDecl {
            resource: handle.id,
            version: handle.version,
            state: ExportState::Image(state),
        });
    }

    /// Keep this version of a buffer and make it available to `state` after the last pass.
    pub fn export_buffer(&mut self, handle: Handle<Buffer>, state: BufferState) {
        self.structure.exports.push(ExportDecl {
            resource: handle.id,
            version: handle.version,
            state: ExportState::Buffer(state),
        });
    }

    /// Declare a pass; its uses are declared on the returned builder, in any order.
    pub fn add_pass(&mut self, name: impl Into<String>) -> PassDecl<'_> {
        self.structure.passes.push(PassData {
            name: name.into(),
            uses: Vec::new(),
            side_effect: false,
            color_attachments: Vec::new(),
            depth_attachment: None,
        });
        self.clears.push(PassClears::default());
        let index = self.structure.passes.len() - 1;
        PassDecl { graph: self, index }
    }

    /// Whether transient images with disjoint lifetimes may share a device image (default: yes;
    /// see `crate::alias`). Off, every transient gets its own: for comparing the two.
    pub fn set_aliasing(&mut self, on: bool) {
        self.structure.no_aliasing = !on;
    }

    /// Hash of everything that decides the plan: passes, their uses (with versions), resource
    /// descriptions and import/export states. Clear values are not part of it.
    pub fn structural_hash(&self) -> u64 {
        let mut h = DefaultHasher::new();
        self.structure.hash(&mut h);
        h.finish()
    }

    /// Number of declared passes (live and culled).
    pub fn pass_count(&self) -> usize {
        self.structure.passes.len()
    }
}

/// Builder for one pass's uses. A write takes `&mut` to the handle and moves it to the version
/// the write produces.
pub struct PassDecl<'g> {
    graph: &'g mut GraphDecl,
    index: usize,
}

impl PassDecl<'_> {
    fn data(&mut self) -> &mut PassData {
        &mut self.graph.structure.passes[self.index]
    }

    fn push(&mut self, resource: u32, version: u32, access: Access) {
        self.data().uses.push(UseDecl {
            resource,
            version,
            access,
        });
    }

    /// Index of this pass in declaration order.
    pub fn index(&self) -> usize {
        self.index
    }

    /// This pass reads `handle` (at the version the handle names). A resource may be read in
    /// several ways by one pass (a uniform buffer by the vertex and the fragment stage, a depth
    /// image tested read-only and sampled): declare each; the barrier before the pass covers
    /// the union of their stages and accesses. The reads must share a layout
    /// ([`crate::GraphError::ConflictingLayouts`]), and a written resource has no other use
    /// in the pass ([`crate::GraphError::DuplicateUse`]).
    pub fn read<K: ResourceKind>(&mut self, handle: &Handle<K>, access: K::Read) -> &mut Self {
        self.push(handle.id, handle.version, K::read_access(access));
        self
    }

    /// This pass writes `handle`; afterwards `handle` names the new version.
    pub fn write<K: ResourceKind>(
        &mut self,
        handle: &mut Handle<K>,
        access: K::Write,
    ) -> &mut Self {
        self.push(handle.id, handle.version, K::write_access(access));
        handle.version += 1;
        self
    }

    /// A colour attachment for [`crate::PassContext::begin_rendering`], at the next location.
    /// `Load` reads the previous version (blending); `Clear` / `DontCare` do not.
    pub fn color_attachment(&mut self, handle: &mut Handle<Image>, load: ColorLoad) -> &mut Self {
        let (kind, access, clear) = match load {
            ColorLoad::Clear(c) => (LoadKind::Clear, ImageWrite::ColorAttachment, c),
            ColorLoad::Load => (LoadKind::Load, ImageWrite::ColorAttachmentLoad, [0.0; 4]),
            ColorLoad::DontCare => (LoadKind::DontCare, ImageWrite::ColorAttachment, [0.0; 4]),
        };
        let id = handle.id;
        self.write(handle, access);
        self.data().color_attachments.push((id, kind));
        self.graph.clears[self.index].colors.push(clear);
        self
    }

    /// The depth attachment, written (depth test and write).
    pub fn depth_attachment(&mut self, handle: &mut Handle<Image>, load: DepthLoad) -> &mut Self {
        let (kind, access, clear) = match load {
            DepthLoad::Clear(d) => (LoadKind::Clear, ImageWrite::DepthAttachment, d),
            DepthLoad::Load => (LoadKind::Load, ImageWrite::DepthAttachmentLoad, 0.0),
        };
        let id = handle.id;
        self.write(handle, access);
        self.data().depth_attachment = Some((id, kind));
        self.graph.clears[self.index].depth = clear;
        self
    }

    /// The depth attachment, tested but not written (read-only layout).
    pub fn depth_attachment_read_only(&mut self, handle: &Handle<Image>) -> &mut Self {
        self.read(handle, ImageRead::DepthAttachment);
        self.data().depth_attachment = Some((handle.id, LoadKind::ReadOnly));
        self
    }

    /// Never cull this pass (it has effects outside the graph, e.g. host-visible writes).
    pub fn side_effect(&mut self) -> &mut Self {
        self.data().side_effect = true;
        self
    }
}
