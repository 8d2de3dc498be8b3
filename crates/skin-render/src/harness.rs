//! Helpers every headless frame uses (the proof frame, the skin renderer, `--dump-passes`):
//!
//! - pipelines from a [`Program`] of `skin_shaders::interface` ([`compute_pipeline`],
//!   [`graphics_pipeline`] with [`GraphicsTargets`]; vertex input from [`mesh::Vertex`]);
//! - one-line command helpers: [`bind`], [`push_descriptors`] (binding = slice index),
//!   [`push_constants`], [`dispatch_2d`], [`draw_indexed`], and [`record_compute`], the four a
//!   compute pass records (bind, descriptors, push constants, dispatch) in one call;
//! - persistent images a graph imports and exports every frame ([`TrackedImage`]) and copies
//!   of any graph image, transient or not, for readback ([`Captures`]);
//! - [`run_graph`]: submit a compiled graph with GPU timestamps per pass, wait, resolve;
//! - [`write_outputs`] / [`write_exr_png`]: EXR (float) and tonemapped PNG through `skin-io`.

use std::cell::Cell;
use std::path::{Path, PathBuf};

use skin_graph::{
    execute, CompiledGraph, ExecError, GraphError, Handle, Image as GImage, ImageRead, ImageWrite,
    PassContext, RenderGraph, TransientPool,
};
use skin_io::{IoError, Precision};
use skin_shaders::interface::{self, Pod, Program};
use skin_shaders::{ShaderError, Stage};
use skin_vk::{
    vk, Buffer, ComputePipelineDesc, Context, DescriptorBinding, DescriptorKind, GpuTimer,
    GraphicsPipelineDesc, Image, ImageDesc, ImageState, Pipeline, Sampler, SamplerDesc, VkError,
};

use crate::mesh::Vertex;

/// Errors of the headless harness; each names the program, image or file involved.
#[derive(Debug, thiserror::Error)]
pub enum HarnessError {
    #[error(transparent)]
    Vk(#[from] VkError),
    #[error(transparent)]
    Shader(#[from] ShaderError),
    #[error(transparent)]
    Graph(#[from] GraphError),
    #[error(transparent)]
    Exec(#[from] ExecError),
    #[error(transparent)]
    Io(#[from] IoError),
    #[error("program {program:?}: {reason}")]
    Program {
        program: &'static str,
        reason: String,
    },
    #[error("invalid parameter {param}: {reason}")]
    InvalidParameter { param: &'static str, reason: String },
    #[error("no captured image named {0:?} (capture it with Captures::prepare + capture)")]
    NoCapture(String),
    #[error("creating output folder {path}: {source}")]
    CreateDir {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

// ---------------------------------------------------------------------------------------------
// Pipelines from programs

/// Shader stages of a program's modules (`.vert` / `.frag` / `.comp`).
pub fn program_stages(program: &Program) -> Result<vk::ShaderStageFlags, HarnessError> {
    let mut stages = vk::ShaderStageFlags::empty();
    for m in program.modules {
        stages |= match skin_shaders::shader(m)?.stage {
            Stage::Vertex => vk::ShaderStageFlags::VERTEX,
            Stage::Fragment => vk::ShaderStageFlags::FRAGMENT,
            Stage::Compute => vk::ShaderStageFlags::COMPUTE,
        };
    }
    Ok(stages)
}

/// The program's set-0 interface as `skin_vk` bindings (arrays keep their count), visible to
/// every stage of the program.
pub fn descriptor_bindings(program: &Program) -> Result<Vec<DescriptorBinding>, HarnessError> {
    let stages = program_stages(program)?;
    program
        .bindings
        .iter()
        .map(|b| {
            let kind = match b.kind {
                interface::DescriptorKind::SampledImage => DescriptorKind::SampledImage,
                interface::DescriptorKind::StorageImage => DescriptorKind::StorageImage,
                interface::DescriptorKind::UniformBuffer => DescriptorKind::UniformBuffer,
                interface::DescriptorKind::StorageBuffer => DescriptorKind::StorageBuffer,
            };
            Ok(DescriptorBinding {
                binding: b.binding,
                kind,
                count: b.count,
                stages,
            })
        })
        .collect()
}

/// `(location, format, offset)` of [`Vertex`]'s attributes (all `f32` vectors).
pub fn vertex_attributes() -> Vec<(u32, vk::Format, u32)> {
    Vertex::ATTRIBUTES
        .iter()
        .map(|a| {
            let format = match a.components {
                1 => vk::Format::R32_SFLOAT,
                2 => vk::Format::R32G32_SFLOAT,
                3 => vk::Format::R32G32B32_SFLOAT,
                _ => vk::Format::R32G32B32A32_SFLOAT,
            };
            (a.location, format, a.offset)
        })
        .collect()
}

/// What a graphics pipeline renders into and how (the non-shader part of its state).
#[derive(Clone, Debug, PartialEq)]
pub struct GraphicsTargets {
    pub color_formats: Vec<vk::Format>,
    pub depth_format: Option<vk::Format>,
    pub cull: vk::CullModeFlags,
    pub depth_test: bool,
    pub depth_write: bool,
    pub blend_additive: bool,
    pub conservative_raster: bool,
    /// Read [`Vertex`] buffers at binding 0 (false: no vertex input, e.g. a full-screen triangle).
    pub mesh_vertices: bool,
    /// The program's specialization constants, `constant_id = i` being `specialization[i]`.
    pub specialization: Vec<u32>,
}

impl GraphicsTargets {
    /// Colour attachments only: no depth, no culling, no blending, mesh vertex input.
    pub fn color(formats: &[vk::Format]) -> Self {
        GraphicsTargets {
            color_formats: formats.to_vec(),
            depth_format: None,
            cull: vk::CullModeFlags::NONE,
            depth_test: false,
            depth_write: false,
            blend_additive: false,
            conservative_raster: false,
            mesh_vertices: true,
            specialization: Vec::new(),
        }
    }
    /// Add a depth attachment with depth test and write on.
    pub fn with_depth(mut self, format: vk::Format) -> Self {
        self.depth_format = Some(format);
        self.depth_test = true;
        self.depth_write = true;
        self
    }
    pub fn with_cull(mut self, cull: vk::CullModeFlags) -> Self {
        self.cull = cull;
        self
    }
    /// Set the specialization constants (`constant_id = i` is `values[i]`).
    pub fn with_specialization(mut self, values: &[u32]) -> Self {
        self.specialization = values.to_vec();
        self
    }
}

fn program_name(program: &Program) -> &'static str {
    program.name
}

/// A compute pipeline for a program with one `.comp` module.
pub fn compute_pipeline(ctx: &Context, program: &Program) -> Result<Pipeline, HarnessError> {
    specialized_compute_pipeline(ctx, program, &[])
}

/// [`compute_pipeline`] with specialization constants, `constant_id = i` being `values[i]`.
pub fn specialized_compute_pipeline(
    ctx: &Context,
    program: &Program,
    values: &[u32],
) -> Result<Pipeline, HarnessError> {
    let [module] = program.modules else {
        return Err(HarnessError::Program {
            program: program.name,
            reason: format!(
                "a compute program has one module, not {:?}",
                program.modules
            ),
        });
    };
    let shader = skin_shaders::shader(module)?;
    if shader.stage != Stage::Compute {
        return Err(HarnessError::Program {
            program: program.name,
            reason: format!("{module} is not a compute shader"),
        });
    }
    let bindings = descriptor_bindings(program)?;
    Ok(ctx.create_compute_pipeline(&ComputePipelineDesc {
        name: program_name(program),
        spirv: shader.spirv,
        bindings: &bindings,
        push_constant_bytes: program.push_constant_bytes,
        specialization: values,
    })?)
}

/// A graphics pipeline for a program with a `.vert` and a `.frag` module.
pub fn graphics_pipeline(
    ctx: &Context,
    program: &Program,
    targets: &GraphicsTargets,
) -> Result<Pipeline, HarnessError> {
    let mut vs = None;
    let mut fs = None;
    for m in program.modules {
        let s = skin_shaders::shader(m)?;
        match s.stage {
            Stage::Vertex => vs = Some(s),
            Stage::Fragment => fs = Some(s),
            Stage::Compute => {}
        }
    }
    let (Some(vs), Some(fs), 2) = (vs, fs, program.modules.len()) else {
        return Err(HarnessError::Program {
            program: program.name,
            reason: format!(
                "a graphics program has one .vert and one .frag module, not {:?}",
                program.modules
            ),
        });
    };
    let bindings = descriptor_bindings(program)?;
    let attributes = if targets.mesh_vertices {
        vertex_attributes()
    } else {
        Vec::new()
    };
    Ok(ctx.create_graphics_pipeline(&GraphicsPipelineDesc {
        name: program_name(program),
        vertex_spirv: vs.spirv,
        fragment_spirv: fs.spirv,
        bindings: &bindings,
        push_constant_bytes: program.push_constant_bytes,
        vertex_stride: if targets.mesh_vertices {
            Vertex::STRIDE
        } else {
            0
        },
        vertex_attributes: &attributes,
        color_formats: &targets.color_formats,
        depth_format: targets.depth_format,
        cull: targets.cull,
        depth_test: targets.depth_test,
        depth_write: targets.depth_write,
        blend_additive: targets.blend_additive,
        conservative_raster: targets.conservative_raster,
        specialization: &targets.specialization,
    })?)
}

/// Makes `N` objects in order with `makers`; if one fails, destroys those already made (last
/// first) with `destroy` and returns its error. For constructors that must not leak on failure.
pub fn create_all<T, E, const N: usize>(
    ctx: &Context,
    makers: [&dyn Fn() -> Result<T, E>; N],
    destroy: impl Fn(&Context, T),
) -> Result<[T; N], E> {
    let mut made = Vec::with_capacity(N);
    for make in makers {
        match make() {
            Ok(v) => made.push(v),
            Err(e) => {
                for v in made.into_iter().rev() {
                    destroy(ctx, v);
                }
                return Err(e);
            }
        }
    }
    match made.try_into() {
        Ok(all) => Ok(all),
        Err(_) => unreachable!("exactly N objects were made"),
    }
}

/// A bilinear, clamp-to-edge sampler (what the blur and composite passes sample with).
pub fn linear_clamp_sampler(ctx: &Context, name: &str) -> Result<Sampler, HarnessError> {
    Ok(ctx.create_sampler(&SamplerDesc {
        name: name.to_owned(),
        filter: vk::Filter::LINEAR,
        address_mode: vk::SamplerAddressMode::CLAMP_TO_EDGE,
        compare: None,
    })?)
}

// ---------------------------------------------------------------------------------------------
// Recording helpers

/// One descriptor to push. Image layouts are the ones the render graph puts images in for the
/// matching access: sampled = `SHADER_READ_ONLY_OPTIMAL`, storage = `GENERAL`.
#[derive(Clone, Copy, Debug)]
pub enum Descriptor<'a> {
    /// Combined image sampler.
    Sampled(vk::ImageView, vk::Sampler),
    /// Array of combined image samplers (`sampler2D tsm[4]`), elements 0.. of the binding.
    SampledArray(&'a [(vk::ImageView, vk::Sampler)]),
    /// Storage image.
    Storage(vk::ImageView),
    /// Whole uniform buffer.
    Uniform(&'a Buffer),
    /// Whole storage buffer.
    StorageBuffer(&'a Buffer),
}

/// Bind `pipeline` at its bind point.
pub fn bind(ctx: &Context, cmd: vk::CommandBuffer, pipeline: &Pipeline) {
    // SAFETY: `cmd` is recording; `pipeline` is a live pipeline of this device.
    unsafe {
        ctx.device()
            .cmd_bind_pipeline(cmd, pipeline.bind_point, pipeline.raw)
    };
}

/// Push `descriptors` into set 0 of `pipeline`; descriptor `i` goes to binding `i`.
pub fn push_descriptors(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    pipeline: &Pipeline,
    descriptors: &[Descriptor<'_>],
) {
    let at: Vec<(u32, Descriptor<'_>)> = descriptors
        .iter()
        .enumerate()
        .map(|(i, d)| (i as u32, *d))
        .collect();
    push_descriptors_at(ctx, cmd, pipeline, &at);
}

/// Push `(binding, descriptor)` pairs into set 0 of `pipeline` (for sparse bindings).
pub fn push_descriptors_at(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    pipeline: &Pipeline,
    descriptors: &[(u32, Descriptor<'_>)],
) {
    // The infos must stay in place while the writes point at them: build them all first.
    let sampled = |(view, sampler): (vk::ImageView, vk::Sampler)| vk::DescriptorImageInfo {
        sampler,
        image_view: view,
        image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
    };
    let images: Vec<Vec<vk::DescriptorImageInfo>> = descriptors
        .iter()
        .map(|(_, d)| match *d {
            Descriptor::Sampled(view, sampler) => vec![sampled((view, sampler))],
            Descriptor::SampledArray(items) => items.iter().copied().map(sampled).collect(),
            Descriptor::Storage(view) => vec![vk::DescriptorImageInfo {
                sampler: vk::Sampler::null(),
                image_view: view,
                image_layout: vk::ImageLayout::GENERAL,
            }],
            _ => Vec::new(),
        })
        .collect();
    let buffers: Vec<vk::DescriptorBufferInfo> = descriptors
        .iter()
        .map(|(_, d)| match *d {
            Descriptor::Uniform(b) | Descriptor::StorageBuffer(b) => vk::DescriptorBufferInfo {
                buffer: b.raw,
                offset: 0,
                range: vk::WHOLE_SIZE,
            },
            _ => vk::DescriptorBufferInfo::default(),
        })
        .collect();
    let writes: Vec<vk::WriteDescriptorSet> = descriptors
        .iter()
        .enumerate()
        .filter(|(i, (_, d))| !matches!(d, Descriptor::SampledArray(_)) || !images[*i].is_empty())
        .map(|(i, (binding, d))| {
            let w = vk::WriteDescriptorSet::default().dst_binding(*binding);
            match d {
                Descriptor::Sampled(..) | Descriptor::SampledArray(_) => w
                    .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                    .image_info(&images[i]),
                Descriptor::Storage(_) => w
                    .descriptor_type(vk::DescriptorType::STORAGE_IMAGE)
                    .image_info(&images[i]),
                Descriptor::Uniform(_) => w
                    .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                    .buffer_info(std::slice::from_ref(&buffers[i])),
                Descriptor::StorageBuffer(_) => w
                    .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                    .buffer_info(std::slice::from_ref(&buffers[i])),
            }
        })
        .collect();
    // SAFETY: `cmd` is recording with `pipeline` bound at its bind point; `pipeline.layout`'s
    // set 0 is a push-descriptor set; every write points into `images`/`buffers`, alive here.
    unsafe {
        ctx.push_descriptor().cmd_push_descriptor_set(
            cmd,
            pipeline.bind_point,
            pipeline.layout,
            0,
            &writes,
        )
    };
}

/// Push a `Pod` value as the pipeline's push constants (offset 0, the pipeline's stages).
pub fn push_constants<T: Pod>(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    pipeline: &Pipeline,
    value: &T,
) {
    push_constant_bytes(ctx, cmd, pipeline, value.as_bytes());
}

/// Push `bytes` (a program's push struct as [`Pod::as_bytes`] gives it) as the pipeline's push
/// constants (offset 0, the pipeline's stages).
fn push_constant_bytes(ctx: &Context, cmd: vk::CommandBuffer, pipeline: &Pipeline, bytes: &[u8]) {
    // SAFETY: `cmd` is recording; the layout has one push-constant range at offset 0 over
    // `push_constant_stages` sized by the program's push struct (checked by reflection), and
    // `bytes` is that struct's bytes.
    unsafe {
        ctx.device().cmd_push_constants(
            cmd,
            pipeline.layout,
            pipeline.push_constant_stages,
            0,
            bytes,
        )
    };
}

/// Record one compute pass's commands, the sequence every compute pass of the frame repeats: bind
/// `pipeline`, push `descriptors` (descriptor `i` to binding `i`, as [`push_descriptors`]), push
/// `push` as the push constants when given (a [`Pod`] value's [`Pod::as_bytes`]; `None` for a
/// program without them), and dispatch `local`×`local` work groups over `width`×`height`
/// invocations ([`dispatch_2d`]).
pub fn record_compute(
    pc: &PassContext<'_>,
    pipeline: &Pipeline,
    descriptors: &[Descriptor<'_>],
    push: Option<&[u8]>,
    (width, height): (u32, u32),
    local: u32,
) {
    let groups = (width.div_ceil(local), height.div_ceil(local));
    record_compute_groups(pc, pipeline, descriptors, push, groups);
}

/// [`record_compute`] with the work groups counted by the caller: `x`×`y` of them (a pass
/// whose groups are not square tiles of its image, like the tiled blur's lines).
pub fn record_compute_groups(
    pc: &PassContext<'_>,
    pipeline: &Pipeline,
    descriptors: &[Descriptor<'_>],
    push: Option<&[u8]>,
    (x, y): (u32, u32),
) {
    bind(pc.ctx, pc.cmd, pipeline);
    push_descriptors(pc.ctx, pc.cmd, pipeline, descriptors);
    if let Some(bytes) = push {
        push_constant_bytes(pc.ctx, pc.cmd, pipeline, bytes);
    }
    // SAFETY: `cmd` is recording with `pipeline` (compute) bound and its descriptors pushed.
    unsafe { pc.ctx.device().cmd_dispatch(pc.cmd, x, y, 1) };
}

/// Dispatch enough `local`×`local` work groups to cover `width`×`height` invocations.
pub fn dispatch_2d(ctx: &Context, cmd: vk::CommandBuffer, width: u32, height: u32, local: u32) {
    // SAFETY: `cmd` is recording with a compute pipeline bound and its descriptors pushed.
    unsafe {
        ctx.device()
            .cmd_dispatch(cmd, width.div_ceil(local), height.div_ceil(local), 1)
    };
}

/// Bind a vertex buffer of [`Vertex`] and a `u32` index buffer and draw `index_count` indices.
pub fn draw_indexed(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    vertices: &Buffer,
    indices: &Buffer,
    index_count: u32,
) {
    let d = ctx.device();
    // SAFETY: `cmd` is inside dynamic rendering with a graphics pipeline bound; the buffers are
    // live with VERTEX_BUFFER / INDEX_BUFFER usage and hold at least `index_count` indices.
    unsafe {
        d.cmd_bind_vertex_buffers(cmd, 0, &[vertices.raw], &[0]);
        d.cmd_bind_index_buffer(cmd, indices.raw, 0, vk::IndexType::UINT32);
        d.cmd_draw_indexed(cmd, index_count, 1, 0, 0, 0);
    }
}

// ---------------------------------------------------------------------------------------------
// Persistent images and readback

/// An image that outlives frames. It is moved to [`ImageState::TRANSFER_SRC`] when created, so every frame's
/// graph imports it in the same state (and the graph cache hits from the second frame on, the
/// first time the same structure is declared); each frame exports it back to `TRANSFER_SRC`.
pub struct TrackedImage {
    pub image: Image,
    state: Cell<ImageState>,
}

impl TrackedImage {
    /// Create the image (`desc.usage` must include `TRANSFER_SRC`) and move it from
    /// `UNDEFINED` to [`ImageState::TRANSFER_SRC`] (contents stay undefined until a frame writes
    /// them).
    pub fn new(ctx: &Context, desc: &ImageDesc) -> Result<Self, HarnessError> {
        if !desc.usage.contains(vk::ImageUsageFlags::TRANSFER_SRC) {
            return Err(HarnessError::InvalidParameter {
                param: "desc.usage",
                reason: format!("tracked image {:?} needs TRANSFER_SRC", desc.name),
            });
        }
        let image = ctx.create_image(desc)?;
        let barrier = vk::ImageMemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::NONE)
            .src_access_mask(vk::AccessFlags2::NONE)
            .dst_stage_mask(ImageState::TRANSFER_SRC.stage)
            .dst_access_mask(ImageState::TRANSFER_SRC.access)
            .old_layout(vk::ImageLayout::UNDEFINED)
            .new_layout(ImageState::TRANSFER_SRC.layout)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .image(image.raw)
            .subresource_range(image.full_range());
        let label = format!("{} initial layout", desc.name);
        let moved = ctx.submit_and_wait_labelled(&label, |cmd| {
            let barriers = [barrier];
            let dep = vk::DependencyInfo::default().image_memory_barriers(&barriers);
            // SAFETY: `cmd` is recording; the image is new and unused (layout UNDEFINED).
            unsafe { ctx.device().cmd_pipeline_barrier2(cmd, &dep) };
        });
        match moved {
            Ok(()) => Ok(TrackedImage {
                image,
                state: Cell::new(ImageState::TRANSFER_SRC),
            }),
            Err(e) => {
                ctx.destroy_image(image);
                Err(e.into())
            }
        }
    }
    /// The state the image is in (after the last frame that exported it finished).
    pub fn state(&self) -> ImageState {
        self.state.get()
    }
    /// Import into `rg` in the current state.
    pub fn import<'r>(&'r self, rg: &mut RenderGraph<'r>) -> Handle<GImage> {
        rg.import_image(&self.image, self.state.get())
    }
    /// Export `handle` (this image's latest version) to `TRANSFER_SRC` and remember that state
    /// for the next import and for [`TrackedImage::read`]. Execute the graph before reading.
    pub fn export(&self, rg: &mut RenderGraph<'_>, handle: Handle<GImage>) {
        rg.export_image(handle, ImageState::TRANSFER_SRC);
        self.state.set(ImageState::TRANSFER_SRC);
    }
    /// Read mip 0 back as RGBA f32 (allocates a staging buffer for the copy).
    pub fn read(&self, ctx: &Context) -> Result<Vec<f32>, HarnessError> {
        Ok(ctx.read_image_rgba_f32(&self.image, self.state.get())?)
    }
    pub fn width(&self) -> u32 {
        self.image.desc.width
    }
    pub fn height(&self) -> u32 {
        self.image.desc.height
    }
    pub fn destroy(self, ctx: &Context) {
        ctx.destroy_image(self.image);
    }
}

/// Record a copy of mip 0 of `src` (in `TRANSFER_SRC_OPTIMAL`) into `dst` (in
/// `TRANSFER_DST_OPTIMAL`, same format), over the size both have.
pub fn copy_image(ctx: &Context, cmd: vk::CommandBuffer, src: &Image, dst: &Image) {
    let layers = vk::ImageSubresourceLayers {
        aspect_mask: skin_vk::view_aspect(src.desc.format),
        mip_level: 0,
        base_array_layer: 0,
        layer_count: 1,
    };
    let region = vk::ImageCopy {
        src_subresource: layers,
        src_offset: vk::Offset3D::default(),
        dst_subresource: layers,
        dst_offset: vk::Offset3D::default(),
        extent: vk::Extent3D {
            width: dst.desc.width.min(src.desc.width),
            height: dst.desc.height.min(src.desc.height),
            depth: 1,
        },
    };
    // SAFETY: `cmd` is recording outside a render pass; both images are live, of the same
    // format, and in the layouts named (the caller's graph barriers put them there).
    unsafe {
        ctx.device().cmd_copy_image(
            cmd,
            src.raw,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            dst.raw,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            &[region],
        )
    };
}

/// Copies of graph images (transient or imported) taken mid-frame, for readback after it:
/// `--dump-passes`, tests of intermediate passes. Per frame: [`Captures::prepare`] each name
/// before building the graph (creates the copy target once per size/format), then
/// [`Captures::capture`] while declaring passes, execute, then [`Captures::read`].
#[derive(Default)]
pub struct Captures {
    images: Vec<TrackedImage>,
}

impl Captures {
    pub fn new() -> Self {
        Self::default()
    }

    /// Make sure a copy target `name` of this size and format exists.
    pub fn prepare(
        &mut self,
        ctx: &Context,
        name: &str,
        width: u32,
        height: u32,
        format: vk::Format,
    ) -> Result<(), HarnessError> {
        if let Some(i) = self.images.iter().position(|t| t.image.desc.name == name) {
            let d = &self.images[i].image.desc;
            if (d.width, d.height, d.format) == (width, height, format) {
                return Ok(());
            }
            ctx.destroy_image(self.images.swap_remove(i).image);
        }
        let usage = vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::TRANSFER_SRC;
        let desc = ImageDesc::new(name, width, height, format, usage);
        self.images.push(TrackedImage::new(ctx, &desc)?);
        Ok(())
    }

    /// Add a pass `capture:<name>` that copies `src` (its current version) into the copy
    /// target `name`, exported to `TRANSFER_SRC`. `src` must match the target's size and format.
    pub fn capture<'r>(
        &'r self,
        rg: &mut RenderGraph<'r>,
        src: &Handle<GImage>,
        name: &str,
    ) -> Result<(), HarnessError> {
        let target = self.get(name)?;
        let mut dst = target.import(rg);
        let mut pass = rg.add_pass(format!("capture:{name}"));
        pass.read(src, ImageRead::TransferSrc)
            .write(&mut dst, ImageWrite::TransferDst);
        let (s, d) = (*src, dst);
        pass.record(move |pc| copy_image(pc.ctx, pc.cmd, pc.image(s), pc.image(d)));
        target.export(rg, dst);
        Ok(())
    }

    /// Read the copy of `name` back as RGBA f32 (after the frame that captured it ran).
    pub fn read(&self, ctx: &Context, name: &str) -> Result<Vec<f32>, HarnessError> {
        self.get(name)?.read(ctx)
    }

    /// The names prepared so far.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.images.iter().map(|t| t.image.desc.name.as_str())
    }

    fn get(&self, name: &str) -> Result<&TrackedImage, HarnessError> {
        self.images
            .iter()
            .find(|t| t.image.desc.name == name)
            .ok_or_else(|| HarnessError::NoCapture(name.to_owned()))
    }

    pub fn destroy(self, ctx: &Context) {
        for t in self.images {
            t.destroy(ctx);
        }
    }
}

/// Submit a compiled graph, wait for it, and return the GPU time of each pass in ms (empty
/// without a timer). The timer is reset at the start of the command buffer.
pub fn run_graph(
    ctx: &Context,
    graph: CompiledGraph<'_>,
    pool: &mut TransientPool,
    mut timer: Option<&mut GpuTimer>,
) -> Result<Vec<(String, f64)>, HarnessError> {
    ctx.submit_and_wait(|cmd| {
        if let Some(t) = timer.as_deref_mut() {
            t.reset(ctx, cmd);
        }
        execute(graph, ctx, cmd, pool, timer.as_deref_mut())
    })??;
    match timer {
        Some(t) => Ok(t.resolve(ctx)?),
        None => Ok(Vec::new()),
    }
}

/// Per-pass median over frames (passes in the first frame's order; a pass missing from some
/// frames takes the median of those it appears in).
pub fn median_timings(frames: &[Vec<(String, f64)>]) -> Vec<(String, f64)> {
    let Some(first) = frames.first() else {
        return Vec::new();
    };
    first
        .iter()
        .map(|(name, _)| {
            let mut v: Vec<f64> = frames
                .iter()
                .flat_map(|f| f.iter().filter(|(n, _)| n == name).map(|(_, t)| *t))
                .collect();
            v.sort_by(f64::total_cmp);
            let n = v.len();
            let m = if n % 2 == 1 {
                v[n / 2]
            } else {
                0.5 * (v[n / 2 - 1] + v[n / 2])
            };
            (name.clone(), m)
        })
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Files

/// Write `rgba` (linear, row-major, top row first) as a float EXR at `exr` and, if `png` is
/// given, a Reinhard-tonemapped sRGB preview (exposure 0) there.
pub fn write_exr_png(
    exr: &Path,
    png: Option<&Path>,
    width: u32,
    height: u32,
    rgba: &[f32],
) -> Result<(), HarnessError> {
    // Both files or neither (skin_io::StagedWrites).
    let mut files = skin_io::StagedWrites::new();
    files.exr(exr, width, height, rgba, Precision::Float)?;
    if let Some(png) = png {
        files.png_preview(png, width, height, rgba, 0.0, skin_io::Tonemap::Reinhard)?;
    }
    files.commit()?;
    Ok(())
}

/// Write `dir/name.exr` (and `dir/name.png` when `png`), creating `dir`; returns the paths.
pub fn write_outputs(
    dir: &Path,
    name: &str,
    width: u32,
    height: u32,
    rgba: &[f32],
    png: bool,
) -> Result<Vec<PathBuf>, HarnessError> {
    std::fs::create_dir_all(dir).map_err(|source| HarnessError::CreateDir {
        path: dir.to_path_buf(),
        source,
    })?;
    // Pass names like "capture:blur_u" or "blur/u" become safe file names.
    let stem: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect();
    let exr = dir.join(format!("{stem}.exr"));
    let png_path = png.then(|| dir.join(format!("{stem}.png")));
    write_exr_png(&exr, png_path.as_deref(), width, height, rgba)?;
    Ok(std::iter::once(exr).chain(png_path).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use skin_shaders::interface::{BLUR, IRRADIANCE, PROOF_MESH};

    #[test]
    fn bindings_carry_kind_and_the_programs_stages() {
        let b = descriptor_bindings(&BLUR).unwrap();
        let kinds: Vec<_> = b.iter().map(|b| (b.binding, b.kind)).collect();
        assert_eq!(
            kinds,
            [
                (0, DescriptorKind::SampledImage),
                (1, DescriptorKind::SampledImage),
                (2, DescriptorKind::StorageImage)
            ]
        );
        assert!(b.iter().all(|b| b.stages == vk::ShaderStageFlags::COMPUTE));
        let m = descriptor_bindings(&PROOF_MESH).unwrap();
        assert_eq!(
            m[0].stages,
            vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT
        );
    }

    #[test]
    fn array_bindings_keep_their_count() {
        let b = descriptor_bindings(&IRRADIANCE).unwrap();
        assert_eq!(b.len(), IRRADIANCE.bindings.len());
        assert_eq!((b[1].binding, b[1].count), (1, 4));
        assert!(b
            .iter()
            .all(|b| b.stages == vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT));
    }

    #[test]
    fn vertex_attributes_follow_the_vertex_struct() {
        let a = vertex_attributes();
        assert_eq!(
            a,
            [
                (0, vk::Format::R32G32B32_SFLOAT, 0),
                (1, vk::Format::R32G32B32_SFLOAT, 12),
                (2, vk::Format::R32G32_SFLOAT, 24),
                (3, vk::Format::R32G32B32A32_SFLOAT, 32)
            ]
        );
        assert_eq!(Vertex::STRIDE, 48);
    }

    #[test]
    fn median_of_odd_and_even_counts() {
        let f = |a: f64, b: f64| vec![("a".to_string(), a), ("b".to_string(), b)];
        let m = median_timings(&[f(3.0, 1.0), f(1.0, 4.0), f(2.0, 2.0)]);
        assert_eq!(m, [("a".to_string(), 2.0), ("b".to_string(), 2.0)]);
        let m = median_timings(&[f(1.0, 0.0), f(4.0, 0.0)]);
        assert_eq!(m[0].1, 2.5);
        assert!(median_timings(&[]).is_empty());
    }
}
