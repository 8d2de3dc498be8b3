//! The device side: a graph with record closures and imported `skin-vk` resources, the
//! transient pool, and `execute()`, which records one `vkCmdPipelineBarrier2` per pass.

use std::fmt;
use std::ops::{Deref, DerefMut};
use std::sync::Arc;

use ash::vk;
use skin_vk::{has_stencil, Context, GpuTimer, ImageState, VkError};

use crate::access::{depth_layout, BufferState};
use crate::cache::GraphCache;
use crate::compile::{compile, BarrierBatch, Plan, PlannedKind, PlannedPass};
use crate::decl::{BufferInfo, GraphDecl, ImageInfo, LoadKind, PassClears, PassDecl};
use crate::error::GraphError;
use crate::handle::{Buffer, Handle, Image};
use crate::pool::{Transient, TransientPool};

/// Errors while executing a compiled graph.
#[derive(Debug, thiserror::Error)]
pub enum ExecError {
    #[error("render graph: creating transient `{resource}`: {source}")]
    Transient {
        resource: String,
        #[source]
        source: VkError,
    },
}

/// What a pass records: called once, during [`execute`], if the pass is not culled.
pub type RecordFn<'r> = Box<dyn FnOnce(&mut PassContext<'_>) + 'r>;

/// A device resource bound to a graph resource.
enum Bound<'r> {
    Transient,
    Image(&'r skin_vk::Image),
    Buffer(&'r skin_vk::Buffer),
}

/// A frame's graph: [`GraphDecl`] plus record closures and the imported resources they use.
/// `'r` is the frame: imported resources and whatever the closures borrow must outlive it.
pub struct RenderGraph<'r> {
    decl: GraphDecl,
    records: Vec<Option<RecordFn<'r>>>,
    bound: Vec<Bound<'r>>,
}

impl Default for RenderGraph<'_> {
    fn default() -> Self {
        Self::new()
    }
}

impl<'r> RenderGraph<'r> {
    pub fn new() -> Self {
        RenderGraph {
            decl: GraphDecl::new(),
            records: Vec::new(),
            bound: Vec::new(),
        }
    }

    /// A transient image: created by the graph (from the pool), usage inferred.
    pub fn create_image(&mut self, info: ImageInfo) -> Handle<Image> {
        self.bound.push(Bound::Transient);
        self.decl.create_image(info)
    }

    /// A transient device-local buffer.
    pub fn create_buffer(&mut self, info: BufferInfo) -> Handle<Buffer> {
        self.bound.push(Bound::Transient);
        self.decl.create_buffer(info)
    }

    /// An image owned by the caller, in `state` now. Compile checks its usage covers the uses.
    pub fn import_image(&mut self, image: &'r skin_vk::Image, state: ImageState) -> Handle<Image> {
        let d = &image.desc;
        let info = ImageInfo {
            name: d.name.clone(),
            width: d.width,
            height: d.height,
            format: d.format,
            mip_levels: d.mip_levels,
        };
        self.bound.push(Bound::Image(image));
        self.decl.import_image(info, d.usage, state)
    }

    /// A buffer owned by the caller, in `state` now.
    pub fn import_buffer(
        &mut self,
        buffer: &'r skin_vk::Buffer,
        state: BufferState,
    ) -> Handle<Buffer> {
        let info = BufferInfo::new(buffer.desc.name.clone(), buffer.desc.size);
        self.bound.push(Bound::Buffer(buffer));
        self.decl.import_buffer(info, buffer.desc.usage, state)
    }

    /// Keep this version; after the last pass the image is moved into `state`.
    pub fn export_image(&mut self, handle: Handle<Image>, state: ImageState) {
        self.decl.export_image(handle, state);
    }

    pub fn export_buffer(&mut self, handle: Handle<Buffer>, state: BufferState) {
        self.decl.export_buffer(handle, state);
    }

    /// Declare a pass: declare its uses on the builder, then give it a closure with `record`.
    pub fn add_pass(&mut self, name: impl Into<String>) -> PassBuilder<'_, 'r> {
        self.records.push(None);
        let slot = self.records.last_mut().expect("just pushed");
        PassBuilder {
            decl: self.decl.add_pass(name),
            slot,
        }
    }

    /// Whether transient images with disjoint lifetimes may share a device image (default: yes).
    pub fn set_aliasing(&mut self, on: bool) {
        self.decl.set_aliasing(on);
    }

    /// The device-free declaration (for hashing, dumping, or compiling without a device).
    pub fn decl(&self) -> &GraphDecl {
        &self.decl
    }

    /// Compile (no Vulkan calls).
    pub fn compile(self) -> Result<CompiledGraph<'r>, GraphError> {
        let plan = Arc::new(compile(&self.decl)?);
        Ok(self.with_plan(plan))
    }

    /// Compile, reusing the cached plan when the structure is unchanged.
    pub fn compile_cached(self, cache: &mut GraphCache) -> Result<CompiledGraph<'r>, GraphError> {
        let plan = cache.compile(&self.decl)?;
        Ok(self.with_plan(plan))
    }

    fn with_plan(self, plan: Arc<Plan>) -> CompiledGraph<'r> {
        CompiledGraph {
            plan,
            records: self.records,
            bound: self.bound,
            clears: self.decl.clears,
        }
    }
}

/// A pass being declared. Derefs to [`PassDecl`] (`read`, `write`, `color_attachment`, ...).
pub struct PassBuilder<'g, 'r> {
    decl: PassDecl<'g>,
    slot: &'g mut Option<RecordFn<'r>>,
}

impl<'g, 'r> PassBuilder<'g, 'r> {
    /// What the pass records. Without one the pass only has its barriers recorded.
    pub fn record(self, f: impl FnOnce(&mut PassContext<'_>) + 'r) {
        *self.slot = Some(Box::new(f));
    }
}

impl<'g> Deref for PassBuilder<'g, '_> {
    type Target = PassDecl<'g>;
    fn deref(&self) -> &PassDecl<'g> {
        &self.decl
    }
}

impl<'g> DerefMut for PassBuilder<'g, '_> {
    fn deref_mut(&mut self) -> &mut PassDecl<'g> {
        &mut self.decl
    }
}

/// A compiled graph, ready for [`execute`] (which consumes it: the closures are `FnOnce`).
pub struct CompiledGraph<'r> {
    plan: Arc<Plan>,
    records: Vec<Option<RecordFn<'r>>>,
    bound: Vec<Bound<'r>>,
    clears: Vec<PassClears>,
}

impl CompiledGraph<'_> {
    pub fn plan(&self) -> &Plan {
        &self.plan
    }
    /// Graphviz dump of the plan.
    pub fn to_dot(&self) -> String {
        self.plan.to_dot()
    }
}

impl fmt::Display for CompiledGraph<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.plan.fmt(f)
    }
}

/// What a record closure gets: the command buffer, the context, and the device resources
/// behind the graph's handles.
pub struct PassContext<'a> {
    pub cmd: vk::CommandBuffer,
    pub ctx: &'a Context,
    images: &'a [Option<&'a skin_vk::Image>],
    buffers: &'a [Option<&'a skin_vk::Buffer>],
    pass: &'a PlannedPass,
    clears: &'a PassClears,
}

impl<'a> PassContext<'a> {
    /// The image behind `handle` (any version).
    ///
    /// # Panics
    /// If `handle` is not an image of this graph (a handle from another graph).
    pub fn image(&self, handle: Handle<Image>) -> &'a skin_vk::Image {
        self.try_image(handle)
            .unwrap_or_else(|| panic!("{handle:?} is not an allocated image of this graph"))
    }

    /// The image behind `handle`, `None` for a foreign handle or an unallocated transient.
    pub fn try_image(&self, handle: Handle<Image>) -> Option<&'a skin_vk::Image> {
        self.images.get(handle.id as usize).copied().flatten()
    }

    /// The buffer behind `handle` (any version).
    ///
    /// # Panics
    /// If `handle` is not a buffer of this graph.
    pub fn buffer(&self, handle: Handle<Buffer>) -> &'a skin_vk::Buffer {
        self.try_buffer(handle)
            .unwrap_or_else(|| panic!("{handle:?} is not an allocated buffer of this graph"))
    }

    pub fn try_buffer(&self, handle: Handle<Buffer>) -> Option<&'a skin_vk::Buffer> {
        self.buffers.get(handle.id as usize).copied().flatten()
    }

    /// The layout this pass's declared use of `handle` puts the image in: what a descriptor
    /// of it must name. (Every read-only use of a depth image is `READ_ONLY_OPTIMAL`, so a
    /// depth image tested read-only can be sampled in the same pass.)
    ///
    /// # Panics
    /// If this pass declared no use of `handle`.
    pub fn layout(&self, handle: Handle<Image>) -> vk::ImageLayout {
        self.pass
            .uses
            .iter()
            .find(|u| u.resource == handle.id && u.access.is_image())
            .map(|u| u.layout)
            .unwrap_or_else(|| panic!("pass `{}` declared no use of {handle:?}", self.pass.name))
    }

    /// Name of the pass being recorded.
    pub fn pass_name(&self) -> &str {
        &self.pass.name
    }

    /// Size of the pass's attachments (`None` without attachments).
    pub fn extent(&self) -> Option<vk::Extent2D> {
        let first = self
            .pass
            .color_attachments
            .first()
            .or(self.pass.depth_attachment.as_ref())?;
        self.images
            .get(first.0 as usize)
            .copied()
            .flatten()
            .map(|i| i.extent())
    }

    /// `vkCmdBeginRendering` on the attachments declared with `color_attachment` /
    /// `depth_attachment*` (in declaration order, with their load ops and clear values; a
    /// depth/stencil format is also the stencil attachment, stencil cleared to 0), and a
    /// full-size viewport and scissor. Returns the render extent; `None` (and records nothing)
    /// when the pass declared no attachments.
    pub fn begin_rendering(&mut self) -> Option<vk::Extent2D> {
        let extent = self.extent()?;
        let view = |id: u32| self.images[id as usize].map(|i| i.view).unwrap_or_default();
        let colors: Vec<vk::RenderingAttachmentInfo> = self
            .pass
            .color_attachments
            .iter()
            .zip(&self.clears.colors)
            .map(|(&(id, load), clear)| {
                vk::RenderingAttachmentInfo::default()
                    .image_view(view(id))
                    .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
                    .load_op(load.vk())
                    .store_op(vk::AttachmentStoreOp::STORE)
                    .clear_value(vk::ClearValue {
                        color: vk::ClearColorValue { float32: *clear },
                    })
            })
            .collect();
        let depth = self.pass.depth_attachment.map(|(id, load)| {
            let read_only = load == LoadKind::ReadOnly;
            vk::RenderingAttachmentInfo::default()
                .image_view(view(id))
                .image_layout(depth_layout(read_only))
                .load_op(load.vk())
                // A read-only attachment must not be stored (that would be a write).
                .store_op(if read_only {
                    vk::AttachmentStoreOp::NONE
                } else {
                    vk::AttachmentStoreOp::STORE
                })
                .clear_value(vk::ClearValue {
                    depth_stencil: vk::ClearDepthStencilValue {
                        depth: self.clears.depth,
                        stencil: 0,
                    },
                })
        });
        let area = vk::Rect2D {
            offset: vk::Offset2D { x: 0, y: 0 },
            extent,
        };
        // A depth/stencil format's stencil aspect is attached too (same view, layout and
        // load/store; cleared to 0 with the depth), so that the whole image is what the plan
        // says: cleared, loaded or kept.
        let stencil = self.pass.depth_attachment.and_then(|(id, _)| {
            let format = self.images[id as usize]?.desc.format;
            has_stencil(format).then_some(depth?)
        });
        let mut info = vk::RenderingInfo::default()
            .render_area(area)
            .layer_count(1)
            .color_attachments(&colors);
        if let Some(d) = depth.as_ref() {
            info = info.depth_attachment(d);
        }
        if let Some(st) = stencil.as_ref() {
            info = info.stencil_attachment(st);
        }
        let viewport = vk::Viewport {
            x: 0.0,
            y: 0.0,
            width: extent.width as f32,
            height: extent.height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        };
        let d = self.ctx.device();
        // SAFETY: `cmd` is recording outside a render pass; the views are live images in the
        // layouts this pass's barrier batch just moved them to.
        unsafe {
            d.cmd_begin_rendering(self.cmd, &info);
            d.cmd_set_viewport(self.cmd, 0, &[viewport]);
            d.cmd_set_scissor(self.cmd, 0, &[area]);
        }
        Some(extent)
    }

    /// `vkCmdEndRendering` (after `begin_rendering` returned `Some`).
    pub fn end_rendering(&mut self) {
        // SAFETY: `cmd` is inside the dynamic render pass begun by `begin_rendering`.
        unsafe { self.ctx.device().cmd_end_rendering(self.cmd) };
    }
}

fn record_batch(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    batch: &BarrierBatch,
    images: &[Option<&skin_vk::Image>],
    buffers: &[Option<&skin_vk::Buffer>],
) {
    if batch.is_empty() {
        return;
    }
    let image_barriers: Vec<vk::ImageMemoryBarrier2> = batch
        .images
        .iter()
        .filter_map(|b| {
            let img = images[b.resource as usize]?;
            Some(
                vk::ImageMemoryBarrier2::default()
                    .src_stage_mask(b.src_stage)
                    .src_access_mask(b.src_access)
                    .dst_stage_mask(b.dst_stage)
                    .dst_access_mask(b.dst_access)
                    .old_layout(b.old_layout)
                    .new_layout(b.new_layout)
                    .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                    .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                    .image(img.raw)
                    .subresource_range(vk::ImageSubresourceRange {
                        aspect_mask: b.aspect,
                        base_mip_level: 0,
                        level_count: b.mip_levels,
                        base_array_layer: 0,
                        layer_count: 1,
                    }),
            )
        })
        .collect();
    let buffer_barriers: Vec<vk::BufferMemoryBarrier2> = batch
        .buffers
        .iter()
        .filter_map(|b| {
            let buf = buffers[b.resource as usize]?;
            Some(
                vk::BufferMemoryBarrier2::default()
                    .src_stage_mask(b.src_stage)
                    .src_access_mask(b.src_access)
                    .dst_stage_mask(b.dst_stage)
                    .dst_access_mask(b.dst_access)
                    .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                    .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                    .buffer(buf.raw)
                    .offset(0)
                    .size(vk::WHOLE_SIZE),
            )
        })
        .collect();
    let dep = vk::DependencyInfo::default()
        .image_memory_barriers(&image_barriers)
        .buffer_memory_barriers(&buffer_barriers);
    // SAFETY: `cmd` is recording outside a render pass; every handle is a live resource of
    // this device (imports outlive the graph, transients are held by `execute`).
    unsafe { ctx.device().cmd_pipeline_barrier2(cmd, &dep) };
}

/// A transient `execute` takes from the pool.
enum Wanted<'a> {
    Image(&'a ImageInfo, vk::ImageUsageFlags),
    Buffer(&'a BufferInfo, vk::BufferUsageFlags),
}

/// Record a compiled graph into `cmd`: transients from `pool`, then for each live pass (in a
/// debug label and, with `timer`, a timestamp scope named by the pass) its barrier batch and its
/// closure; then the exports' final batch. Culled passes' closures are dropped unrun. Last,
/// the pool destroys what it has held unused for too long ([`TransientPool`]).
/// With a timer, the caller resets it (`timer.reset`) before and resolves it after the fence.
pub fn execute(
    graph: CompiledGraph<'_>,
    ctx: &Context,
    cmd: vk::CommandBuffer,
    pool: &mut TransientPool,
    mut timer: Option<&mut GpuTimer>,
) -> Result<(), ExecError> {
    let CompiledGraph {
        plan,
        mut records,
        bound,
        clears,
    } = graph;

    // Transients for this frame, taken from (or created into) the pool: one image per physical
    // image of the plan (shared by the transients aliased to it), one buffer per transient buffer.
    pool.begin_frame();
    let buffers_needed = plan
        .resources
        .iter()
        .enumerate()
        .filter(|(_, r)| r.needs_allocation() && matches!(r.kind, PlannedKind::Buffer { .. }));
    let wanted: Vec<(Option<usize>, Wanted<'_>)> = plan
        .images
        .iter()
        .map(|p| (None, Wanted::Image(&p.info, p.usage)))
        .chain(buffers_needed.map(|(r, res)| match &res.kind {
            PlannedKind::Buffer { info, usage } => (Some(r), Wanted::Buffer(info, *usage)),
            PlannedKind::Image { .. } => unreachable!("filtered to buffers"),
        }))
        .collect();
    let mut transients: Vec<Transient> = Vec::with_capacity(wanted.len());
    // Which of them this execution created (not taken from the pool).
    let mut fresh: Vec<bool> = Vec::with_capacity(wanted.len());
    for (_, w) in &wanted {
        let created_before = pool.created();
        let t = match w {
            Wanted::Image(info, usage) => pool.take_image(ctx, info, *usage).map(Transient::Image),
            Wanted::Buffer(info, usage) => {
                pool.take_buffer(ctx, info, *usage).map(Transient::Buffer)
            }
        };
        match t {
            Ok(t) => {
                transients.push(t);
                fresh.push(pool.created() > created_before);
            }
            Err(e) => {
                // The frame fails before recording anything: the pool returns to its state before
                // it (what it created is destroyed, so that a frame too large for the device's
                // memory does not keep the part it got; what it took goes back).
                for (t, fresh) in transients.into_iter().zip(fresh) {
                    if fresh {
                        pool.destroy_unused(ctx, t);
                    } else {
                        pool.give_back(t);
                    }
                }
                return Err(e);
            }
        }
    }
    // Per resource: the transient behind it (images through their physical image).
    let mut slot_of: Vec<Option<usize>> = plan
        .resources
        .iter()
        .map(|r| r.physical.map(|p| p as usize))
        .collect();
    for (i, (r, _)) in wanted.iter().enumerate() {
        if let Some(r) = r {
            slot_of[*r] = Some(i);
        }
    }

    {
        let images: Vec<Option<&skin_vk::Image>> = slot_of
            .iter()
            .zip(&bound)
            .map(|(slot, b)| match (slot.map(|i| &transients[i]), b) {
                (Some(Transient::Image(i)), _) => Some(i),
                (_, Bound::Image(i)) => Some(*i),
                _ => None,
            })
            .collect();
        let buffers: Vec<Option<&skin_vk::Buffer>> = slot_of
            .iter()
            .zip(&bound)
            .map(|(slot, b)| match (slot.map(|i| &transients[i]), b) {
                (Some(Transient::Buffer(x)), _) => Some(x),
                (_, Bound::Buffer(x)) => Some(*x),
                _ => None,
            })
            .collect();

        for pass in &plan.passes {
            ctx.cmd_begin_label(cmd, &pass.name);
            if let Some(t) = timer.as_deref_mut() {
                t.begin(ctx, cmd, &pass.name);
            }
            record_batch(ctx, cmd, &pass.barriers, &images, &buffers);
            if let Some(record) = records[pass.decl_index].take() {
                let mut pc = PassContext {
                    cmd,
                    ctx,
                    images: &images,
                    buffers: &buffers,
                    pass,
                    clears: &clears[pass.decl_index],
                };
                record(&mut pc);
            }
            if let Some(t) = timer.as_deref_mut() {
                t.end(ctx, cmd);
            }
            ctx.cmd_end_label(cmd);
        }
        record_batch(ctx, cmd, &plan.final_barriers, &images, &buffers);
    }

    for t in transients {
        pool.give_back(t);
    }
    pool.evict_unused(ctx);
    Ok(())
}
