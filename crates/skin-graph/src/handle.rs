//! Typed, versioned resource handles.
//!
//! A handle names one resource of a graph and one *version* of its contents. Declaring a write
//! (`pass.write(&mut h, ..)`) needs `&mut` to the handle and bumps its version, so the handle the
//! caller holds afterwards names the new contents. A copy taken before the write still names the
//! old version; using it later is reported by `compile()` as a stale handle.

use std::fmt;
use std::hash::{Hash, Hasher};
use std::marker::PhantomData;

use crate::access::{Access, BufferRead, BufferWrite, ImageRead, ImageWrite};

/// Marker type: `Handle<Image>` names an image resource of a graph (not a `skin_vk::Image`).
#[derive(Debug)]
pub enum Image {}

/// Marker type: `Handle<Buffer>` names a buffer resource of a graph (not a `skin_vk::Buffer`).
#[derive(Debug)]
pub enum Buffer {}

/// A resource of a graph at one version of its contents.
pub struct Handle<K> {
    pub(crate) id: u32,
    pub(crate) version: u32,
    _kind: PhantomData<fn() -> K>,
}

impl<K> Handle<K> {
    pub(crate) fn new(id: u32) -> Self {
        Handle {
            id,
            version: 0,
            _kind: PhantomData,
        }
    }
    /// Index of the resource in its graph.
    pub fn id(&self) -> u32 {
        self.id
    }
    /// Version of the contents this handle names (0 = as created or imported).
    pub fn version(&self) -> u32 {
        self.version
    }
}

// Manual impls: derives would require `K: Clone` etc. although `K` is only a marker.
impl<K> Clone for Handle<K> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<K> Copy for Handle<K> {}
impl<K> PartialEq for Handle<K> {
    fn eq(&self, other: &Self) -> bool {
        self.id == other.id && self.version == other.version
    }
}
impl<K> Eq for Handle<K> {}
impl<K> Hash for Handle<K> {
    fn hash<H: Hasher>(&self, state: &mut H) {
        self.id.hash(state);
        self.version.hash(state);
    }
}
impl<K> fmt::Debug for Handle<K> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Handle(#{} v{})", self.id, self.version)
    }
}

mod sealed {
    pub trait Sealed {}
    impl Sealed for super::Image {}
    impl Sealed for super::Buffer {}
}

/// The two kinds of graph resources, each with its own read and write access enums, so that
/// `pass.read(&image, BufferRead::Vertex)` does not compile.
pub trait ResourceKind: sealed::Sealed {
    /// Ways a pass may read this kind of resource.
    type Read: Copy;
    /// Ways a pass may write this kind of resource.
    type Write: Copy;
    #[doc(hidden)]
    fn read_access(a: Self::Read) -> Access;
    #[doc(hidden)]
    fn write_access(a: Self::Write) -> Access;
}

impl ResourceKind for Image {
    type Read = ImageRead;
    type Write = ImageWrite;
    fn read_access(a: ImageRead) -> Access {
        Access::ImageRead(a)
    }
    fn write_access(a: ImageWrite) -> Access {
        Access::ImageWrite(a)
    }
}

impl ResourceKind for Buffer {
    type Read = BufferRead;
    type Write = BufferWrite;
    fn read_access(a: BufferRead) -> Access {
        Access::BufferRead(a)
    }
    fn write_access(a: BufferWrite) -> Access {
        Access::BufferWrite(a)
    }
}
