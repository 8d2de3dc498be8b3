//! `compile()`: a declared graph in, a plan out. Pure logic, no Vulkan calls.
//!
//! The steps (after Filament's FrameGraph and Granite's render graph):
//! 1. [`validate`]: handles belong to the graph, versions are current (stale handles are errors),
//!    transients are written before they are read; a resource used more than once in a pass
//!    is only read there, in one layout.
//! 2. [`cull`]: walk passes backwards from the exports (and side-effect passes), keeping the
//!    passes that produce a version someone needs.
//! 3. order: declaration order of the kept passes. It is a valid topological order because a
//!    handle can only name a version that an *earlier* declaration produced.
//! 4. [`merge_uses`]: per pass, one use per resource; several reads of one resource (a uniform
//!    read by the vertex and the fragment stage, a depth image tested read-only and sampled)
//!    become one use with the union of their stages and accesses.
//! 5. [`lifetimes_and_usage`]: first and last use of each resource; usage flags inferred from
//!    the declared uses and export layouts.
//! 6. [`alias_transients`]: transient images of one description whose lifetimes do not overlap
//!    share a device image ([`PhysicalImage`]; `crate::alias`).
//! 7. [`dependencies`]: which earlier passes each pass must wait for (RAW, WAR, WAW, and a
//!    transient taking over an image waits for the passes that used the previous occupant).
//! 8. [`plan_barriers`]: one batched barrier per pass plus a final batch for exports, with exact
//!    stages, accesses and layouts.

use std::collections::{HashMap, HashSet};

use ash::vk;
use skin_vk::{image_aspects, ImageState};

use crate::access::{usage_for_layout, Access, BufferState, UseInfo, WRITE_ACCESSES};
use crate::alias::{alias_transients, PhysicalImage};
use crate::decl::{
    BufferInfo, BufferOrigin, ExportState, GraphDecl, ImageInfo, ImageOrigin, LoadKind, PassData,
    ResourceDecl, Structure,
};
use crate::error::GraphError;
use crate::handle::{Buffer, Handle, Image};

/// One image memory barrier of a batch.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ImageBarrier {
    pub resource: u32,
    pub src_stage: vk::PipelineStageFlags2,
    pub src_access: vk::AccessFlags2,
    pub dst_stage: vk::PipelineStageFlags2,
    pub dst_access: vk::AccessFlags2,
    pub old_layout: vk::ImageLayout,
    pub new_layout: vk::ImageLayout,
    pub aspect: vk::ImageAspectFlags,
    pub mip_levels: u32,
}

/// One buffer memory barrier of a batch (whole buffer).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct BufferBarrier {
    pub resource: u32,
    pub src_stage: vk::PipelineStageFlags2,
    pub src_access: vk::AccessFlags2,
    pub dst_stage: vk::PipelineStageFlags2,
    pub dst_access: vk::AccessFlags2,
}

/// The barriers recorded by one `vkCmdPipelineBarrier2` (one `VkDependencyInfo`).
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash)]
pub struct BarrierBatch {
    pub images: Vec<ImageBarrier>,
    pub buffers: Vec<BufferBarrier>,
}

impl BarrierBatch {
    pub fn is_empty(&self) -> bool {
        self.images.is_empty() && self.buffers.is_empty()
    }
    pub fn len(&self) -> usize {
        self.images.len() + self.buffers.len()
    }
    /// The barrier on `image` in this batch, if any.
    pub fn image(&self, image: Handle<Image>) -> Option<&ImageBarrier> {
        self.images.iter().find(|b| b.resource == image.id)
    }
    /// The barrier on `buffer` in this batch, if any.
    pub fn buffer(&self, buffer: Handle<Buffer>) -> Option<&BufferBarrier> {
        self.buffers.iter().find(|b| b.resource == buffer.id)
    }
}

/// A use as declared: `version` is the version read, or for a write the version before it.
/// A pass that reads a resource in several ways lists each read (the barrier planner merges
/// them).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PlannedUse {
    pub resource: u32,
    pub version: u32,
    pub access: Access,
    /// The layout the image is in during the pass (`UNDEFINED` for buffers): what a
    /// descriptor of it must name.
    pub layout: vk::ImageLayout,
}

impl PlannedUse {
    /// The version this use produces (writes only).
    pub fn produces(&self) -> Option<u32> {
        matches!(self.access, Access::ImageWrite(_) | Access::BufferWrite(_))
            .then_some(self.version + 1)
    }
}

/// A pass that survived culling, in execution order.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct PlannedPass {
    /// Index in declaration order (also counts culled passes).
    pub decl_index: usize,
    pub name: String,
    pub side_effect: bool,
    pub uses: Vec<PlannedUse>,
    /// Positions (in [`Plan::passes`]) of the passes this one must wait for.
    pub depends_on: Vec<usize>,
    /// Recorded just before the pass.
    pub barriers: BarrierBatch,
    pub color_attachments: Vec<(u32, LoadKind)>,
    pub depth_attachment: Option<(u32, LoadKind)>,
}

/// What a resource is, with the usage the graph inferred for it.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum PlannedKind {
    Image {
        info: ImageInfo,
        usage: vk::ImageUsageFlags,
        aspect: vk::ImageAspectFlags,
    },
    Buffer {
        info: BufferInfo,
        usage: vk::BufferUsageFlags,
    },
}

/// The state a resource is left in after the graph (and its final barriers).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FinalState {
    Image(ImageState),
    Buffer(BufferState),
    /// Transient and not exported: contents are dropped.
    Discarded,
}

#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct PlannedResource {
    pub name: String,
    pub imported: bool,
    /// Named by an export (kept, and moved into the export's state at the end).
    pub exported: bool,
    pub kind: PlannedKind,
    /// Number of writes declared (the last version).
    pub last_version: u32,
    /// Positions in [`Plan::passes`] of the first and last live pass using it (`None`: unused).
    pub first_use: Option<usize>,
    pub last_use: Option<usize>,
    pub final_state: FinalState,
    /// Allocated transient images: the index in [`Plan::images`] of the device image it lives in.
    pub physical: Option<u32>,
    /// The transient whose device image this one takes over (its contents are discarded).
    pub alias_of: Option<u32>,
}

impl PlannedResource {
    /// Transients that no live pass uses are not allocated.
    pub fn needs_allocation(&self) -> bool {
        !self.imported && self.first_use.is_some()
    }
}

/// A declared pass that was culled.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct CulledPass {
    pub decl_index: usize,
    pub name: String,
    pub uses: Vec<PlannedUse>,
}

/// The compiled plan: everything the executor needs except record closures and device handles.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Plan {
    /// [`GraphDecl::structural_hash`] of the graph this was compiled from.
    pub hash: u64,
    pub resources: Vec<PlannedResource>,
    pub passes: Vec<PlannedPass>,
    pub culled: Vec<CulledPass>,
    /// Recorded after the last pass: moves exports into their requested states.
    pub final_barriers: BarrierBatch,
    /// The device images behind the transient images (fewer than them where lifetimes allow).
    pub images: Vec<PhysicalImage>,
}

impl Plan {
    /// The live pass named `name`.
    pub fn pass(&self, name: &str) -> Option<&PlannedPass> {
        self.passes.iter().find(|p| p.name == name)
    }
    /// Was the pass named `name` culled?
    pub fn is_culled(&self, name: &str) -> bool {
        self.culled.iter().any(|p| p.name == name)
    }
    /// Usage inferred for an image (imported: what it needs, checked against what it has).
    pub fn image_usage(&self, image: Handle<Image>) -> vk::ImageUsageFlags {
        match self.resources.get(image.id as usize).map(|r| &r.kind) {
            Some(PlannedKind::Image { usage, .. }) => *usage,
            _ => vk::ImageUsageFlags::empty(),
        }
    }
    /// Usage inferred for a buffer.
    pub fn buffer_usage(&self, buffer: Handle<Buffer>) -> vk::BufferUsageFlags {
        match self.resources.get(buffer.id as usize).map(|r| &r.kind) {
            Some(PlannedKind::Buffer { usage, .. }) => *usage,
            _ => vk::BufferUsageFlags::empty(),
        }
    }
    /// The resource behind a handle.
    pub fn resource<K>(&self, handle: Handle<K>) -> Option<&PlannedResource> {
        self.resources.get(handle.id as usize)
    }
    /// Texel bytes of the transient images as allocated (aliased).
    pub fn transient_image_bytes(&self) -> u64 {
        self.images.iter().map(PhysicalImage::bytes).sum()
    }
    /// Texel bytes the transient images would take with one device image each.
    pub fn unaliased_transient_image_bytes(&self) -> u64 {
        self.resources
            .iter()
            .filter(|r| r.needs_allocation())
            .map(|r| match &r.kind {
                PlannedKind::Image { info, .. } => crate::alias::image_bytes(info),
                PlannedKind::Buffer { .. } => 0,
            })
            .sum()
    }
    /// Texel bytes of the imported images the live passes use.
    pub fn imported_image_bytes(&self) -> u64 {
        self.resources
            .iter()
            .filter(|r| r.imported && r.first_use.is_some())
            .map(|r| match &r.kind {
                PlannedKind::Image { info, .. } => crate::alias::image_bytes(info),
                PlannedKind::Buffer { .. } => 0,
            })
            .sum()
    }
    /// Total number of barriers (all batches).
    pub fn barrier_count(&self) -> usize {
        self.passes.iter().map(|p| p.barriers.len()).sum::<usize>() + self.final_barriers.len()
    }
}

/// Compile a declared graph. See the module docs for the steps.
pub fn compile(decl: &GraphDecl) -> Result<Plan, GraphError> {
    let s = &decl.structure;
    validate(s)?;
    let live = cull(s);
    let order: Vec<usize> = (0..s.passes.len()).filter(|&i| live[i]).collect();
    let merged = merge_uses(s, &order);
    let mut resources = lifetimes_and_usage(s, &order)?;
    let images = alias_transients(&mut resources, !s.no_aliasing);
    let depends_on = dependencies(&merged, &resources);
    let (barriers, final_barriers) = plan_barriers(s, &merged, &mut resources);

    let passes = order
        .iter()
        .zip(depends_on)
        .zip(barriers)
        .map(|((&i, depends_on), barriers)| {
            let p = &s.passes[i];
            PlannedPass {
                decl_index: i,
                name: p.name.clone(),
                side_effect: p.side_effect,
                uses: planned_uses(s, p),
                depends_on,
                barriers,
                color_attachments: p.color_attachments.clone(),
                depth_attachment: p.depth_attachment,
            }
        })
        .collect();
    let culled = (0..s.passes.len())
        .filter(|&i| !live[i])
        .map(|i| CulledPass {
            decl_index: i,
            name: s.passes[i].name.clone(),
            uses: planned_uses(s, &s.passes[i]),
        })
        .collect();
    Ok(Plan {
        hash: decl.structural_hash(),
        resources,
        passes,
        culled,
        final_barriers,
        images,
    })
}

fn planned_uses(s: &Structure, p: &PassData) -> Vec<PlannedUse> {
    p.uses
        .iter()
        .map(|u| PlannedUse {
            resource: u.resource,
            version: u.version,
            access: u.access,
            layout: use_info(s, u.resource, u.access).layout,
        })
        .collect()
}

/// Step 1: every handle is known and current, in declaration order.
fn validate(s: &Structure) -> Result<(), GraphError> {
    for r in &s.resources {
        match r {
            ResourceDecl::Image { info, .. } => {
                if info.width == 0 || info.height == 0 || info.mip_levels == 0 {
                    return Err(GraphError::InvalidImageInfo {
                        resource: info.name.clone(),
                        width: info.width,
                        height: info.height,
                        mip_levels: info.mip_levels,
                    });
                }
            }
            ResourceDecl::Buffer { info, .. } => {
                if info.size == 0 {
                    return Err(GraphError::InvalidBufferInfo {
                        resource: info.name.clone(),
                    });
                }
            }
        }
    }
    let mut current = vec![0u32; s.resources.len()];
    for p in &s.passes {
        // Per resource used so far in this pass: (written?, layout).
        let mut seen: HashMap<u32, (bool, vk::ImageLayout)> = HashMap::new();
        for u in &p.uses {
            let r = resource_of(s, u.resource, u.access.is_image()).ok_or_else(|| {
                GraphError::UnknownResource {
                    pass: p.name.clone(),
                    resource: u.resource,
                    kind: kind_name(u.access.is_image()),
                }
            })?;
            let info = u.access.info(r.format());
            if let Some(&(written, layout)) = seen.get(&u.resource) {
                if written || info.is_write {
                    return Err(GraphError::DuplicateUse {
                        pass: p.name.clone(),
                        resource: r.name().to_owned(),
                    });
                }
                if layout != info.layout {
                    return Err(GraphError::ConflictingLayouts {
                        pass: p.name.clone(),
                        resource: r.name().to_owned(),
                        first: layout,
                        second: info.layout,
                    });
                }
            }
            seen.insert(u.resource, (info.is_write, info.layout));
            let cur = current[u.resource as usize];
            if u.version != cur {
                let (pass, resource) = (p.name.clone(), r.name().to_owned());
                return Err(if info.is_write {
                    GraphError::StaleWrite {
                        pass,
                        resource,
                        version: u.version,
                        current: cur,
                    }
                } else {
                    GraphError::StaleRead {
                        pass,
                        resource,
                        version: u.version,
                        current: cur,
                    }
                });
            }
            let reads = !info.is_write || info.reads_previous;
            if reads && cur == 0 && !r.is_imported() {
                return Err(GraphError::ReadBeforeWrite {
                    pass: p.name.clone(),
                    resource: r.name().to_owned(),
                });
            }
            if info.is_write {
                current[u.resource as usize] += 1;
            }
        }
    }
    let mut exported = HashSet::new();
    for e in &s.exports {
        let is_image = matches!(e.state, ExportState::Image(_));
        let r = resource_of(s, e.resource, is_image).ok_or(GraphError::UnknownExport {
            resource: e.resource,
            kind: kind_name(is_image),
        })?;
        if !exported.insert(e.resource) {
            return Err(GraphError::DuplicateExport {
                resource: r.name().to_owned(),
            });
        }
        let cur = current[e.resource as usize];
        if e.version != cur {
            return Err(GraphError::StaleExport {
                resource: r.name().to_owned(),
                version: e.version,
                current: cur,
            });
        }
        if cur == 0 && !r.is_imported() {
            return Err(GraphError::ExportUnwritten {
                resource: r.name().to_owned(),
            });
        }
    }
    Ok(())
}

fn resource_of(s: &Structure, id: u32, is_image: bool) -> Option<&ResourceDecl> {
    match s.resources.get(id as usize)? {
        r @ ResourceDecl::Image { .. } if is_image => Some(r),
        r @ ResourceDecl::Buffer { .. } if !is_image => Some(r),
        _ => None,
    }
}

fn kind_name(is_image: bool) -> &'static str {
    if is_image {
        "image"
    } else {
        "buffer"
    }
}

fn use_info(s: &Structure, resource: u32, access: Access) -> UseInfo {
    access.info(s.resources[resource as usize].format())
}

/// Step 2: backwards from the exports, keep a pass if it has side effects or produces a
/// `(resource, version)` that a kept pass or an export needs; a kept pass needs what it reads.
fn cull(s: &Structure) -> Vec<bool> {
    let mut needed: HashSet<(u32, u32)> =
        s.exports.iter().map(|e| (e.resource, e.version)).collect();
    let mut live = vec![false; s.passes.len()];
    for (i, p) in s.passes.iter().enumerate().rev() {
        let produces_needed = p.uses.iter().any(|u| {
            use_info(s, u.resource, u.access).is_write
                && needed.contains(&(u.resource, u.version + 1))
        });
        if !(p.side_effect || produces_needed) {
            continue;
        }
        live[i] = true;
        for u in &p.uses {
            let info = use_info(s, u.resource, u.access);
            if !info.is_write || info.reads_previous {
                needed.insert((u.resource, u.version));
            }
        }
    }
    live
}

/// One resource's use in one live pass: the pass's declared uses of it merged.
struct MergedUse {
    resource: u32,
    is_image: bool,
    info: UseInfo,
}

/// Step 4: per live pass, one use per resource (in first-declaration order). `validate` let
/// through several uses of a resource only if all are reads in one layout; their stages,
/// accesses and usages are united, so one barrier makes the data visible to all of them and
/// a later writer waits for all of them.
fn merge_uses(s: &Structure, order: &[usize]) -> Vec<Vec<MergedUse>> {
    order
        .iter()
        .map(|&i| {
            let mut merged: Vec<MergedUse> = Vec::new();
            for u in &s.passes[i].uses {
                let info = use_info(s, u.resource, u.access);
                match merged.iter_mut().find(|m| m.resource == u.resource) {
                    Some(m) => {
                        m.info.stage |= info.stage;
                        m.info.access |= info.access;
                        m.info.image_usage |= info.image_usage;
                        m.info.buffer_usage |= info.buffer_usage;
                    }
                    None => merged.push(MergedUse {
                        resource: u.resource,
                        is_image: u.access.is_image(),
                        info,
                    }),
                }
            }
            merged
        })
        .collect()
}

/// Step 7: for each live pass, the earlier live passes it waits for: the writer of what it reads
/// (RAW), the previous writer of what it writes (WAW) and the readers of the version it
/// overwrites (WAR); at the first use of a transient that takes over an image, every pass that
/// used the previous occupant (the same hazards on the same memory).
fn dependencies(merged: &[Vec<MergedUse>], resources: &[PlannedResource]) -> Vec<Vec<usize>> {
    let resource_count = resources.len();
    let mut last_writer: Vec<Option<usize>> = vec![None; resource_count];
    let mut readers: Vec<Vec<usize>> = vec![Vec::new(); resource_count];
    let mut users: Vec<Vec<usize>> = vec![Vec::new(); resource_count];
    let mut deps = Vec::with_capacity(merged.len());
    for (pos, uses) in merged.iter().enumerate() {
        let mut d = Vec::new();
        for u in uses {
            let r = u.resource as usize;
            if resources[r].first_use == Some(pos) {
                if let Some(previous) = resources[r].alias_of {
                    d.extend_from_slice(&users[previous as usize]);
                }
            }
            users[r].push(pos);
            d.extend(last_writer[r]);
            if u.info.is_write {
                d.append(&mut readers[r]);
                last_writer[r] = Some(pos);
            } else {
                readers[r].push(pos);
            }
        }
        d.sort_unstable();
        d.dedup();
        deps.push(d);
    }
    deps
}

/// Step 6: first/last use and inferred usage; imported resources must already have that usage.
fn lifetimes_and_usage(s: &Structure, order: &[usize]) -> Result<Vec<PlannedResource>, GraphError> {
    let n = s.resources.len();
    let mut first = vec![None; n];
    let mut last = vec![None; n];
    let mut image_usage = vec![vk::ImageUsageFlags::empty(); n];
    let mut buffer_usage = vec![vk::BufferUsageFlags::empty(); n];
    let mut versions = vec![0u32; n];
    for (pos, &i) in order.iter().enumerate() {
        for u in &s.passes[i].uses {
            let r = u.resource as usize;
            let info = use_info(s, u.resource, u.access);
            first[r].get_or_insert(pos);
            last[r] = Some(pos);
            image_usage[r] |= info.image_usage;
            buffer_usage[r] |= info.buffer_usage;
        }
    }
    for p in &s.passes {
        for u in &p.uses {
            if use_info(s, u.resource, u.access).is_write {
                versions[u.resource as usize] += 1;
            }
        }
    }
    for e in &s.exports {
        if let ExportState::Image(st) = e.state {
            let format = s.resources[e.resource as usize].format();
            image_usage[e.resource as usize] |= usage_for_layout(st.layout, format);
        }
    }
    s.resources
        .iter()
        .enumerate()
        .map(|(r, decl)| {
            let kind = match decl {
                ResourceDecl::Image { info, origin } => {
                    if let ImageOrigin::Imported { usage, .. } = origin {
                        if !usage.contains(image_usage[r]) {
                            return Err(GraphError::MissingUsage {
                                resource: info.name.clone(),
                                needed: format!("{:?}", image_usage[r]),
                                has: format!("{usage:?}"),
                            });
                        }
                    }
                    PlannedKind::Image {
                        info: info.clone(),
                        usage: image_usage[r],
                        aspect: image_aspects(info.format),
                    }
                }
                ResourceDecl::Buffer { info, origin } => {
                    if let BufferOrigin::Imported { usage, .. } = origin {
                        if !usage.contains(buffer_usage[r]) {
                            return Err(GraphError::MissingUsage {
                                resource: info.name.clone(),
                                needed: format!("{:?}", buffer_usage[r]),
                                has: format!("{usage:?}"),
                            });
                        }
                    }
                    PlannedKind::Buffer {
                        info: info.clone(),
                        usage: buffer_usage[r],
                    }
                }
            };
            Ok(PlannedResource {
                name: decl.name().to_owned(),
                imported: decl.is_imported(),
                exported: s.exports.iter().any(|e| e.resource as usize == r),
                kind,
                last_version: versions[r],
                first_use: first[r],
                last_use: last[r],
                final_state: FinalState::Discarded,
                physical: None,
                alias_of: None,
            })
        })
        .collect::<Result<Vec<_>, _>>()
        .and_then(|res| check_attachments(s, order, res))
}

fn check_attachments(
    s: &Structure,
    order: &[usize],
    res: Vec<PlannedResource>,
) -> Result<Vec<PlannedResource>, GraphError> {
    for &i in order {
        let p: &PassData = &s.passes[i];
        let mut expected: Option<(u32, u32)> = None;
        let ids = p
            .color_attachments
            .iter()
            .map(|a| a.0)
            .chain(p.depth_attachment.map(|a| a.0));
        for id in ids {
            if let ResourceDecl::Image { info, .. } = &s.resources[id as usize] {
                let (ew, eh) = *expected.get_or_insert((info.width, info.height));
                if (info.width, info.height) != (ew, eh) {
                    return Err(GraphError::AttachmentSizeMismatch {
                        pass: p.name.clone(),
                        resource: info.name.clone(),
                        width: info.width,
                        height: info.height,
                        expected_width: ew,
                        expected_height: eh,
                    });
                }
            }
        }
    }
    Ok(res)
}

/// What the planner knows about one resource between passes.
#[derive(Clone, Debug)]
struct Track {
    layout: vk::ImageLayout,
    /// The last write, if no barrier has made it available yet: (stage, write accesses).
    pending_write: Option<(vk::PipelineStageFlags2, vk::AccessFlags2)>,
    /// Stages ordered after the last write was made available (destination scopes of the
    /// barriers since). A later barrier whose source scope is these stages chains after it.
    chain: vk::PipelineStageFlags2,
    /// (stage, access) pairs the last write is already visible to.
    visible: Vec<(vk::PipelineStageFlags2, vk::AccessFlags2)>,
    /// Stages that read since the last write or layout transition; a write waits for all of them.
    readers: vk::PipelineStageFlags2,
    read_access: vk::AccessFlags2,
}

impl Track {
    fn transient() -> Track {
        Track {
            layout: vk::ImageLayout::UNDEFINED,
            pending_write: None,
            chain: vk::PipelineStageFlags2::NONE,
            visible: Vec::new(),
            readers: vk::PipelineStageFlags2::NONE,
            read_access: vk::AccessFlags2::NONE,
        }
    }

    /// An imported resource in `(layout, stage, access)`. Write bits are a pending write (not
    /// yet available). A read-only state says that earlier writes are visible to exactly
    /// those stages and accesses, and ordered before them: a read by another stage or with
    /// another access needs a barrier that chains after them (source = `stage`, access
    /// NONE), and a write waits for them (WAR).
    fn imported(
        layout: vk::ImageLayout,
        stage: vk::PipelineStageFlags2,
        access: vk::AccessFlags2,
    ) -> Track {
        let writes = access & WRITE_ACCESSES;
        let mut t = Track::transient();
        t.layout = layout;
        if writes.is_empty() {
            t.chain = stage;
            t.visible = vec![(stage, access)];
            t.readers = stage;
            t.read_access = access;
        } else {
            t.pending_write = Some((stage, writes));
        }
        t
    }

    /// A transient taking over the image of `previous` after its last use: the contents are
    /// discarded (`UNDEFINED`), and the first use waits for the previous occupant's unread write
    /// (WAW) or for its readers (WAR).
    fn taking_over(previous: &Track) -> Track {
        let mut t = Track::transient();
        t.pending_write = previous.pending_write;
        t.readers = previous.readers;
        t
    }

    fn state(&self) -> (vk::ImageLayout, vk::PipelineStageFlags2, vk::AccessFlags2) {
        match self.pending_write {
            Some((st, acc)) => (self.layout, st, acc),
            None => (self.layout, self.readers, self.read_access),
        }
    }
}

/// A barrier before a use, without the resource identity.
struct Dep {
    src_stage: vk::PipelineStageFlags2,
    src_access: vk::AccessFlags2,
    dst_stage: vk::PipelineStageFlags2,
    dst_access: vk::AccessFlags2,
    old_layout: vk::ImageLayout,
    new_layout: vk::ImageLayout,
}

/// The barrier (if any) needed before a use `u`, updating the track. The hazard rules:
/// - read, same layout, write pending (RAW): src = writer's stage/access, dst = reader's.
/// - read, same layout, write already visible to this stage/access (read after read): none;
///   the reader's stage joins `readers` so a later write waits for it.
/// - read, same layout, write available but not visible here: src = `chain` (execution
///   dependency chaining, spec §7.1), access NONE; dst = reader's.
/// - write (WAW / WAR) or layout transition: src = pending writer's stage/access if any, else
///   all readers' stages with access NONE (WAR is an execution dependency only); a transient's
///   first use transitions from UNDEFINED with src NONE.
fn plan_use(t: &mut Track, u: &UseInfo, is_image: bool) -> Option<Dep> {
    use vk::AccessFlags2 as A;
    use vk::PipelineStageFlags2 as S;
    let new_layout = if is_image {
        u.layout
    } else {
        vk::ImageLayout::UNDEFINED
    };
    let transition = is_image && new_layout != t.layout;
    let dep = |src_stage, src_access, old_layout| Dep {
        src_stage,
        src_access,
        dst_stage: u.stage,
        dst_access: u.access,
        old_layout,
        new_layout,
    };
    if !u.is_write && !transition {
        if let Some((ws, wa)) = t.pending_write.take() {
            t.chain = u.stage;
            t.visible = vec![(u.stage, u.access)];
            t.readers = u.stage;
            t.read_access = u.access;
            return Some(dep(ws, wa, t.layout));
        }
        let covered = t
            .visible
            .iter()
            .any(|&(s, a)| s.contains(u.stage) && a.contains(u.access));
        t.readers |= u.stage;
        t.read_access |= u.access;
        if covered || t.chain.is_empty() {
            return None;
        }
        let d = dep(t.chain, A::NONE, t.layout);
        t.chain |= u.stage;
        t.visible.push((u.stage, u.access));
        return Some(d);
    }
    let (src_stage, src_access) = match t.pending_write {
        Some(w) => w,
        None => (t.readers, A::NONE),
    };
    let d = dep(src_stage, src_access, t.layout);
    if u.is_write {
        t.pending_write = Some((u.stage, u.access & WRITE_ACCESSES));
        t.chain = S::NONE;
        t.visible.clear();
        t.readers = S::NONE;
        t.read_access = A::NONE;
    } else {
        t.pending_write = None;
        t.chain = u.stage;
        t.visible = vec![(u.stage, u.access)];
        t.readers = u.stage;
        t.read_access = u.access;
    }
    t.layout = new_layout;
    // Nothing to wait for and no layout to change (e.g. a buffer's first use): no barrier.
    (transition || !src_stage.is_empty()).then_some(d)
}

fn push_dep(batch: &mut BarrierBatch, resource: u32, r: &PlannedResource, d: Dep) {
    match &r.kind {
        PlannedKind::Image { info, aspect, .. } => batch.images.push(ImageBarrier {
            resource,
            src_stage: d.src_stage,
            src_access: d.src_access,
            dst_stage: d.dst_stage,
            dst_access: d.dst_access,
            old_layout: d.old_layout,
            new_layout: d.new_layout,
            aspect: *aspect,
            mip_levels: info.mip_levels,
        }),
        PlannedKind::Buffer { .. } => batch.buffers.push(BufferBarrier {
            resource,
            src_stage: d.src_stage,
            src_access: d.src_access,
            dst_stage: d.dst_stage,
            dst_access: d.dst_access,
        }),
    }
}

/// Step 8: one barrier batch per live pass, then the exports' final batch.
fn plan_barriers(
    s: &Structure,
    merged: &[Vec<MergedUse>],
    resources: &mut [PlannedResource],
) -> (Vec<BarrierBatch>, BarrierBatch) {
    let mut tracks: Vec<Track> = s
        .resources
        .iter()
        .map(|r| match r {
            ResourceDecl::Image {
                origin: ImageOrigin::Imported { state, .. },
                ..
            } => Track::imported(state.layout, state.stage, state.access),
            ResourceDecl::Buffer {
                origin: BufferOrigin::Imported { state, .. },
                ..
            } => Track::imported(vk::ImageLayout::UNDEFINED, state.stage, state.access),
            _ => Track::transient(),
        })
        .collect();
    let mut batches = Vec::with_capacity(merged.len());
    for (pos, uses) in merged.iter().enumerate() {
        let mut batch = BarrierBatch::default();
        for u in uses {
            let r = u.resource as usize;
            if resources[r].first_use == Some(pos) {
                if let Some(previous) = resources[r].alias_of {
                    tracks[r] = Track::taking_over(&tracks[previous as usize]);
                }
            }
            if let Some(d) = plan_use(&mut tracks[r], &u.info, u.is_image) {
                push_dep(&mut batch, u.resource, &resources[r], d);
            }
        }
        batches.push(batch);
    }
    let mut final_batch = BarrierBatch::default();
    for e in &s.exports {
        let r = e.resource as usize;
        let (is_image, layout, stage, access) = match e.state {
            ExportState::Image(st) => (true, st.layout, st.stage, st.access),
            ExportState::Buffer(st) => (false, vk::ImageLayout::UNDEFINED, st.stage, st.access),
        };
        let u = UseInfo {
            stage,
            access,
            layout,
            is_write: access.intersects(WRITE_ACCESSES),
            reads_previous: true,
            image_usage: vk::ImageUsageFlags::empty(),
            buffer_usage: vk::BufferUsageFlags::empty(),
        };
        if let Some(d) = plan_use(&mut tracks[r], &u, is_image) {
            push_dep(&mut final_batch, e.resource, &resources[r], d);
        }
    }
    for (r, res) in resources.iter_mut().enumerate() {
        if let Some(e) = s.exports.iter().find(|e| e.resource as usize == r) {
            res.final_state = match e.state {
                ExportState::Image(st) => FinalState::Image(st),
                ExportState::Buffer(st) => FinalState::Buffer(st),
            };
            continue;
        }
        if !res.imported {
            continue;
        }
        let (layout, stage, access) = tracks[r].state();
        res.final_state = match res.kind {
            PlannedKind::Image { .. } => FinalState::Image(ImageState {
                layout,
                stage,
                access,
            }),
            PlannedKind::Buffer { .. } => FinalState::Buffer(BufferState { stage, access }),
        };
    }
    (batches, final_batch)
}
