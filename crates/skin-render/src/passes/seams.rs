//! `dilate` (seams on): fills the texels outside every UV island with the mean of the covered
//! texels in a 5x5 window, keeping their coverage at 0 (`dilate.comp`), so that bilinear lookups
//! at island borders do not fetch black and the coverage-aware blurs see no dark rim
//! (REFERENCE.md s. 3, "Seams"). The lights' shadow visibility is filled the same way in the
//! same pass, over the texels the irradiance covers, for the final pass's bilinear lookup.
//!
//! Both images are filled in place, and only in the 8x8 tiles that have work: an empty texel of
//! their own and a covered one within 2 texels. Which tiles those are depends only on the UV
//! islands' coverage, which the UV-space raster gives the same every frame for a mesh whose UVs
//! and triangles do not change (deforming it moves positions only), so `gutter_tiles` lists them
//! once per irradiance size ([`GutterTiles`], issue 12's "seam dilation precomputed once per
//! mesh"): the first frame at a size clears the list (`gutter_tiles_reset`) and builds it from
//! that frame's irradiance coverage (and so does every frame until one that did is known to have
//! finished), and every frame's `dilate` runs one workgroup per listed tile through an indirect
//! dispatch. Every texel outside them already holds what the pass would
//! write: a covered texel its own value, an empty one with nothing covered within 2 texels the
//! irradiance pass's clear values (colour 0, visibility 1), which [`irradiance::declare`] must keep.
//!
//! [`irradiance::declare`]: super::irradiance::declare

use skin_graph::{
    Buffer as GraphBuffer, BufferRead, BufferState, BufferWrite, Handle, Image as GraphImage,
    ImageRead, ImageWrite, RenderGraph,
};
use skin_shaders::constants::{GUTTER_ENTRY_WORDS, GUTTER_HEADER_WORDS, GUTTER_TILE};
use skin_shaders::interface as si;
use skin_vk::{vk, Buffer, BufferDesc, Context, MemoryLocation, Pipeline, VkError};

use super::FrameInputs;
use crate::harness::{self, Descriptor, HarnessError};

pub(crate) fn pipeline(ctx: &Context) -> Result<Pipeline, HarnessError> {
    harness::compute_pipeline(ctx, &si::DILATE)
}

pub(crate) fn gutter_tiles_pipeline(ctx: &Context) -> Result<Pipeline, HarnessError> {
    harness::compute_pipeline(ctx, &si::GUTTER_TILES)
}

/// The state the gutter tiles are in once listed, in which every later frame imports them: read
/// as `dilate`'s indirect dispatch and by its shader.
const TILES_READ: BufferState = BufferState {
    stage: vk::PipelineStageFlags2::from_raw(
        vk::PipelineStageFlags2::DRAW_INDIRECT.as_raw()
            | vk::PipelineStageFlags2::COMPUTE_SHADER.as_raw(),
    ),
    access: vk::AccessFlags2::from_raw(
        vk::AccessFlags2::INDIRECT_COMMAND_READ.as_raw()
            | vk::AccessFlags2::SHADER_STORAGE_READ.as_raw(),
    ),
};

/// The list of the tiles `dilate` fills at one irradiance size `n` (layout in
/// `include/gutter.glsl`), kept by the renderer for its life: the mesh's UVs never change.
///
/// Every frame lists the tiles again until a frame that listed them is known to have finished
/// on the GPU ([`GutterTiles::frame_lists`]): with frames in flight, a frame recorded before
/// that cannot rely on an earlier one, which may yet be discarded unsubmitted. Frames run in
/// submission order on one queue, so each listing follows the previous frame's reads.
pub struct GutterTiles {
    pub n: u32,
    pub buffer: Buffer,
    /// A frame that listed them has finished: every later frame only reads them.
    listed: bool,
    /// Recorded frames that list them, not known to have finished nor discarded.
    listers: Vec<u64>,
    /// A frame was recorded with them (its graph leaves them in [`TILES_READ`]).
    used: bool,
}

impl GutterTiles {
    /// Bytes of the list at irradiance size `n`: the header and room for every tile.
    pub fn bytes(n: u32) -> u64 {
        let tiles = u64::from(n.div_ceil(GUTTER_TILE)).pow(2);
        4 * (u64::from(GUTTER_HEADER_WORDS) + u64::from(GUTTER_ENTRY_WORDS) * tiles)
    }

    /// An empty (not yet listed) list for irradiance size `n`.
    pub fn new(ctx: &Context, n: u32) -> Result<GutterTiles, VkError> {
        let buffer = ctx.create_buffer(&BufferDesc {
            name: format!("gutter_tiles {n}"),
            size: Self::bytes(n),
            usage: vk::BufferUsageFlags::STORAGE_BUFFER
                | vk::BufferUsageFlags::INDIRECT_BUFFER
                | vk::BufferUsageFlags::TRANSFER_DST,
            location: MemoryLocation::GpuOnly,
        })?;
        Ok(GutterTiles {
            n,
            buffer,
            listed: false,
            listers: Vec::new(),
            used: false,
        })
    }

    /// Whether the next frame must list the tiles, `completed` being the newest frame known to
    /// have finished.
    pub fn frame_lists(&mut self, completed: Option<u64>) -> bool {
        if !self.listed
            && self
                .listers
                .iter()
                .any(|&f| completed.is_some_and(|c| f <= c))
        {
            self.listed = true;
            self.listers.clear();
        }
        !self.listed
    }

    /// Frame `frame` was recorded with the list, listing it if `listed`.
    pub fn recorded(&mut self, frame: u64, listed: bool) {
        self.used = true;
        if listed {
            self.listers.push(frame);
        }
    }

    /// Frame `frame` will never run (discarded, or its submission failed).
    pub fn forget(&mut self, frame: u64) {
        self.listers.retain(|&f| f != frame);
    }

    pub fn destroy(self, ctx: &Context) {
        ctx.destroy_buffer(self.buffer);
    }
}

/// The gutter tiles a frame dilates over, and whether it lists them first.
#[derive(Clone, Copy)]
pub(crate) struct FrameGutter<'r> {
    pub tiles: &'r GutterTiles,
    pub list: bool,
}

/// The `irradiance`'s gutter tiles (listed by this frame's passes if `gutter.list`), then the
/// `dilate` pass over them, in place on the `irradiance` and the shadow `visibility`; returns
/// both images' new versions.
pub(crate) fn declare<'r>(
    rg: &mut RenderGraph<'r>,
    f: FrameInputs<'r>,
    gutter: FrameGutter<'r>,
    mut irradiance: Handle<GraphImage>,
    mut visibility: Handle<GraphImage>,
) -> (Handle<GraphImage>, Handle<GraphImage>) {
    let g = gutter.tiles;
    let state = if g.used {
        TILES_READ
    } else {
        BufferState::NONE
    };
    let mut tiles = rg.import_buffer(&g.buffer, state);
    let p = f.pipelines;
    if gutter.list {
        declare_listing(rg, p.gutter_tiles, f.nearest, irradiance, &mut tiles);
    }
    declare_dilate(rg, p.dilate, tiles, &mut irradiance, &mut visibility);
    if gutter.list {
        // Leaves the list readable by the frames after this one (a barrier after the last pass).
        rg.export_buffer(tiles, TILES_READ);
    }
    (irradiance, visibility)
}

/// `gutter_tiles_reset` (the whole `tiles` buffer to zero) and `gutter_tiles` (`pipeline`, from
/// [`si::GUTTER_TILES`]: the tiles listed from the coverage of the square `irradiance`, read with
/// the `nearest` sampler), the list's layout in `include/gutter.glsl`; `tiles` must hold
/// [`GutterTiles::bytes`] of the irradiance's size.
pub fn declare_listing<'r>(
    rg: &mut RenderGraph<'r>,
    pipeline: &'r Pipeline,
    nearest: vk::Sampler,
    irradiance: Handle<GraphImage>,
    tiles: &mut Handle<GraphBuffer>,
) {
    let mut reset = rg.add_pass("gutter_tiles_reset");
    reset.write(tiles, BufferWrite::TransferDst);
    let cleared = *tiles;
    reset.record(move |pc| {
        // SAFETY: `cmd` is recording outside a render pass; the buffer has TRANSFER_DST usage
        // and the graph's barrier orders this fill after every earlier use.
        unsafe {
            pc.ctx
                .device()
                .cmd_fill_buffer(pc.cmd, pc.buffer(cleared).raw, 0, vk::WHOLE_SIZE, 0)
        };
    });
    let mut build = rg.add_pass("gutter_tiles");
    build
        .read(&irradiance, ImageRead::SampledCompute)
        .write(tiles, BufferWrite::StorageReadWriteCompute);
    let listed = *tiles;
    build.record(move |pc| {
        let image = pc.image(irradiance);
        let descriptors = [
            Descriptor::Sampled(image.view, nearest),
            Descriptor::StorageBuffer(pc.buffer(listed)),
        ];
        let (w, h) = (image.desc.width, image.desc.height);
        harness::record_compute(pc, pipeline, &descriptors, None, (w, h), GUTTER_TILE);
    });
}

/// The `dilate` pass (`pipeline`, from [`si::DILATE`]) over the tiles `tiles` lists (by an
/// indirect dispatch), in place on the `irradiance` and the shadow `visibility`.
pub fn declare_dilate<'r>(
    rg: &mut RenderGraph<'r>,
    pipeline: &'r Pipeline,
    tiles: Handle<GraphBuffer>,
    irradiance: &mut Handle<GraphImage>,
    visibility: &mut Handle<GraphImage>,
) {
    let mut pass = rg.add_pass("dilate");
    pass.read(&tiles, BufferRead::IndirectArgs)
        .read(&tiles, BufferRead::StorageCompute)
        .write(irradiance, ImageWrite::StorageReadWriteCompute)
        .write(visibility, ImageWrite::StorageReadWriteCompute);
    let (irradiance, visibility) = (*irradiance, *visibility);
    pass.record(move |pc| {
        let descriptors = [
            Descriptor::Storage(pc.image(irradiance).view),
            Descriptor::Storage(pc.image(visibility).view),
            Descriptor::StorageBuffer(pc.buffer(tiles)),
        ];
        harness::bind(pc.ctx, pc.cmd, pipeline);
        harness::push_descriptors(pc.ctx, pc.cmd, pipeline, &descriptors);
        // SAFETY: `cmd` is recording with the compute pipeline bound and its descriptors pushed;
        // the buffer has INDIRECT_BUFFER usage and begins with a VkDispatchIndirectCommand
        // (offset 0, 4-byte aligned), made visible to the indirect stage by the graph's barrier.
        unsafe {
            pc.ctx
                .device()
                .cmd_dispatch_indirect(pc.cmd, pc.buffer(tiles).raw, 0)
        };
    });
}
