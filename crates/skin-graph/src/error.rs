//! Typed errors. Messages name the pass and resource involved.

/// Errors found while compiling a declared graph.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum GraphError {
    #[error("pass `{pass}` uses resource #{resource}, which is not an {kind} of this graph (handle from another graph?)")]
    UnknownResource {
        pass: String,
        resource: u32,
        kind: &'static str,
    },
    #[error("pass `{pass}` reads `{resource}` at version {version}, but version {current} has been written since (stale handle)")]
    StaleRead {
        pass: String,
        resource: String,
        version: u32,
        current: u32,
    },
    #[error("pass `{pass}` writes `{resource}` through a stale handle at version {version} (current version is {current})")]
    StaleWrite {
        pass: String,
        resource: String,
        version: u32,
        current: u32,
    },
    #[error("export of `{resource}` names version {version}, but the last version is {current} (stale handle)")]
    StaleExport {
        resource: String,
        version: u32,
        current: u32,
    },
    #[error("pass `{pass}` reads transient `{resource}` before any pass wrote it")]
    ReadBeforeWrite { pass: String, resource: String },
    #[error("transient `{resource}` is exported but no pass writes it")]
    ExportUnwritten { resource: String },
    #[error("pass `{pass}` writes `{resource}` and declares another use of it (a write must be the pass's only use of a resource; a Load / ReadWrite write reads the previous version)")]
    DuplicateUse { pass: String, resource: String },
    #[error("pass `{pass}` reads `{resource}` in layout {first:?} and in layout {second:?}: the reads of one resource in one pass must share a layout")]
    ConflictingLayouts {
        pass: String,
        resource: String,
        first: ash::vk::ImageLayout,
        second: ash::vk::ImageLayout,
    },
    #[error("`{resource}` is exported more than once")]
    DuplicateExport { resource: String },
    #[error("export of resource #{resource}: not an {kind} of this graph")]
    UnknownExport { resource: u32, kind: &'static str },
    #[error("imported `{resource}` needs usage {needed} but was created with {has}")]
    MissingUsage {
        resource: String,
        needed: String,
        has: String,
    },
    #[error("pass `{pass}`: attachment `{resource}` is {width}x{height} but the pass's first attachment is {expected_width}x{expected_height}")]
    AttachmentSizeMismatch {
        pass: String,
        resource: String,
        width: u32,
        height: u32,
        expected_width: u32,
        expected_height: u32,
    },
    #[error("image `{resource}` has width {width}, height {height}, mip_levels {mip_levels}: all must be at least 1")]
    InvalidImageInfo {
        resource: String,
        width: u32,
        height: u32,
        mip_levels: u32,
    },
    #[error("buffer `{resource}` has size 0")]
    InvalidBufferInfo { resource: String },
}
