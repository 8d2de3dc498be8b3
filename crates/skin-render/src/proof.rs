//! The proof frame: a small multi-pass chain through the render graph that exercises every piece
//! the skin renderer needs (raster pass with depth into an offscreen float target, sampled and
//! storage images, push descriptors and constants, ping-pong compute passes, per-pass GPU
//! timestamps, graph caching, transient pool reuse, readback).
//!
//! Passes (all RGBA16F, `width`×`height`):
//! 1. `mesh`: a UV sphere textured with a procedural checker, Lambert-lit
//!    (`proof/mesh.vert/.frag`), depth-tested against a transient D32 image → `sharp`;
//! 2. `blur_u`, `blur_v`: the 7-tap separable Gaussian of GPU Gems 3 ch. 14 (`blur.comp`, flags 0,
//!    1 texel per mm so `sigma` is in texels), `sharp` → transient `blur_tmp` → `blurred`;
//! 3. `composite`: `sharp + 0.5 blurred` (`proof/composite.comp`).

use glam::{Mat4, Vec3};
use skin_graph::{
    ColorLoad, DepthLoad, GraphCache, Handle, Image as GImage, ImageInfo, ImageRead, ImageWrite,
    RenderGraph, TransientPool,
};
use skin_shaders::interface::{BlurPush, Pod, ProofMeshPush, BLUR, PROOF_COMPOSITE, PROOF_MESH};
use skin_vk::{vk, Buffer, Context, GpuTimer, Image, ImageDesc, Pipeline, Sampler};

use crate::harness::{
    self, bind, draw_indexed, push_constants, push_descriptors, record_compute, Captures,
    Descriptor, GraphicsTargets, HarnessError, TrackedImage,
};
use crate::mesh::{Mesh, Vertex};

/// Colour format of every proof image.
pub const FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
/// Depth format of the mesh pass.
pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;
/// Background of the mesh pass (linear RGBA).
pub const CLEAR: [f32; 4] = [0.02, 0.02, 0.03, 1.0];
/// The checker's two colours (linear RGB) and its squares across u and v.
pub const CHECKER: [[f32; 3]; 2] = [[0.9, 0.35, 0.2], [0.1, 0.25, 0.8]];
pub const CHECKER_SQUARES: [u32; 2] = [16, 8];
/// Composite weight of the blurred image (`proof/composite.comp`).
pub const COMPOSITE_BLUR_WEIGHT: f32 = 0.5;
/// Name of the captured blur intermediate (U pass output) when capture is on.
pub const INTERMEDIATE: &str = "blur_tmp";
/// Largest accepted frame side, px.
pub const MAX_SIZE: u32 = 4096;

const LOCAL_SIZE: u32 = 8;
const CHECKER_TEXELS: [u32; 2] = [256, 128];

/// What one proof frame produced. Images are RGBA f32, row-major, top row first.
#[derive(Clone, Debug)]
pub struct ProofOutputs {
    pub width: u32,
    pub height: u32,
    pub sharp: Vec<f32>,
    pub blurred: Vec<f32>,
    pub composite: Vec<f32>,
    /// The U-pass output, when [`ProofFrame::set_capture_intermediate`] is on.
    pub intermediate: Option<Vec<f32>>,
    /// GPU time per pass, ms, in execution order.
    pub timings: Vec<(String, f64)>,
    /// The compiled graph's text dump.
    pub dump: String,
    /// The compiled graph as Graphviz DOT.
    pub dot: String,
    /// Whether the plan came from the graph cache.
    pub cache_hit: bool,
}

/// The GPU side of one frame (before readback).
#[derive(Clone, Debug)]
pub struct FrameInfo {
    pub timings: Vec<(String, f64)>,
    pub dump: String,
    pub dot: String,
    pub cache_hit: bool,
}

/// The three persistent outputs at one size.
struct Targets {
    sharp: TrackedImage,
    blurred: TrackedImage,
    composite: TrackedImage,
}

impl Targets {
    fn new(ctx: &Context, width: u32, height: u32) -> Result<Self, HarnessError> {
        use vk::ImageUsageFlags as U;
        let make = |name: &str, usage| {
            TrackedImage::new(
                ctx,
                &ImageDesc::new(name, width, height, FORMAT, usage | U::TRANSFER_SRC),
            )
        };
        let sharp = make("proof_sharp", U::COLOR_ATTACHMENT | U::SAMPLED)?;
        let blurred = match make("proof_blurred", U::STORAGE | U::SAMPLED) {
            Ok(b) => b,
            Err(e) => {
                sharp.destroy(ctx);
                return Err(e);
            }
        };
        let composite = match make("proof_composite", U::STORAGE) {
            Ok(c) => c,
            Err(e) => {
                sharp.destroy(ctx);
                blurred.destroy(ctx);
                return Err(e);
            }
        };
        Ok(Targets {
            sharp,
            blurred,
            composite,
        })
    }
    fn destroy(self, ctx: &Context) {
        self.sharp.destroy(ctx);
        self.blurred.destroy(ctx);
        self.composite.destroy(ctx);
    }
}

/// Pipelines, mesh, texture and per-frame state of the proof frame; reuse it across frames so
/// that a steady-state frame allocates nothing. Destroy with [`ProofFrame::destroy`].
pub struct ProofFrame {
    mesh_pipeline: Pipeline,
    blur_pipeline: Pipeline,
    composite_pipeline: Pipeline,
    vertices: Buffer,
    indices: Buffer,
    index_count: u32,
    checker: Image,
    sampler: Sampler,
    targets: Option<Targets>,
    captures: Captures,
    capture_intermediate: bool,
    pool: TransientPool,
    cache: GraphCache,
    timer: GpuTimer,
}

/// Linear RGBA8 checker texels, `CHECKER_SQUARES` squares, top row first.
pub fn checker_texels() -> (u32, u32, Vec<u8>) {
    let [w, h] = CHECKER_TEXELS;
    let mut out = Vec::with_capacity((w * h * 4) as usize);
    for y in 0..h {
        for x in 0..w {
            let parity = (x * CHECKER_SQUARES[0] / w + y * CHECKER_SQUARES[1] / h) % 2;
            let c = CHECKER[parity as usize];
            out.extend(c.iter().map(|v| (v * 255.0).round() as u8));
            out.push(255);
        }
    }
    (w, h, out)
}

/// Camera: the unit sphere seen from +z at distance 3, 40° vertical field of view, Vulkan clip
/// space (y down, depth 0..1).
pub fn view_proj(aspect: f32) -> Mat4 {
    let mut proj = Mat4::perspective_rh(40f32.to_radians(), aspect, 0.1, 10.0);
    proj.y_axis.y = -proj.y_axis.y;
    let view = Mat4::look_at_rh(Vec3::new(0.0, 0.4, 3.0), Vec3::ZERO, Vec3::Y);
    proj * view
}

impl ProofFrame {
    pub fn new(ctx: &Context) -> Result<Self, HarnessError> {
        // Objects are created in order; on failure the ones already made are destroyed.
        let mut made = Partial::default();
        match Self::create(ctx, &mut made) {
            Ok(f) => Ok(f),
            Err(e) => {
                made.destroy(ctx);
                Err(e)
            }
        }
    }

    fn create(ctx: &Context, made: &mut Partial) -> Result<Self, HarnessError> {
        let targets = GraphicsTargets::color(&[FORMAT]).with_depth(DEPTH_FORMAT);
        made.pipelines
            .push(harness::graphics_pipeline(ctx, &PROOF_MESH, &targets)?);
        made.pipelines.push(harness::compute_pipeline(ctx, &BLUR)?);
        made.pipelines
            .push(harness::compute_pipeline(ctx, &PROOF_COMPOSITE)?);

        let mesh = Mesh::sphere(1.0, 48, 24).map_err(|e| HarnessError::InvalidParameter {
            param: "proof mesh",
            reason: e.to_string(),
        })?;
        let vertex_bytes = Vertex::slice_as_bytes(&mesh.vertices());
        made.buffers.push(ctx.upload_buffer(
            "proof_vertices",
            vk::BufferUsageFlags::VERTEX_BUFFER,
            &vertex_bytes,
        )?);
        let index_bytes: Vec<u8> = mesh.indices.iter().flat_map(|i| i.to_le_bytes()).collect();
        made.buffers.push(ctx.upload_buffer(
            "proof_indices",
            vk::BufferUsageFlags::INDEX_BUFFER,
            &index_bytes,
        )?);

        let (w, h, texels) = checker_texels();
        made.images.push(ctx.upload_image(
            &ImageDesc::new(
                "proof_checker",
                w,
                h,
                vk::Format::R8G8B8A8_UNORM,
                vk::ImageUsageFlags::SAMPLED,
            ),
            &texels,
        )?);
        made.samplers
            .push(harness::linear_clamp_sampler(ctx, "proof_linear_clamp")?);
        let timer = GpuTimer::new(ctx, 16)?;

        let sampler = made.samplers.pop().expect("pushed above");
        let checker = made.images.pop().expect("pushed above");
        let indices = made.buffers.pop().expect("pushed above");
        let vertices = made.buffers.pop().expect("pushed above");
        let composite_pipeline = made.pipelines.pop().expect("pushed above");
        let blur_pipeline = made.pipelines.pop().expect("pushed above");
        let mesh_pipeline = made.pipelines.pop().expect("pushed above");
        Ok(ProofFrame {
            mesh_pipeline,
            blur_pipeline,
            composite_pipeline,
            vertices,
            indices,
            index_count: mesh.indices.len() as u32,
            checker,
            sampler,
            targets: None,
            captures: Captures::new(),
            capture_intermediate: false,
            pool: TransientPool::new(),
            cache: GraphCache::new(),
            timer,
        })
    }

    /// Also copy the U-pass output (a transient) out for readback ([`ProofOutputs::intermediate`]).
    pub fn set_capture_intermediate(&mut self, on: bool) {
        self.capture_intermediate = on;
    }

    /// The graph cache (hit/miss counters).
    pub fn cache(&self) -> &GraphCache {
        &self.cache
    }

    /// Transient images created by the frame's pool so far.
    pub fn transients_created(&self) -> u64 {
        self.pool.created()
    }

    /// Render one frame and read its images back.
    pub fn render(
        &mut self,
        ctx: &Context,
        width: u32,
        height: u32,
        sigma: f32,
    ) -> Result<ProofOutputs, HarnessError> {
        let info = self.draw(ctx, width, height, sigma)?;
        let t = self.targets.as_ref().expect("draw made the targets");
        let intermediate = if self.capture_intermediate {
            Some(self.captures.read(ctx, INTERMEDIATE)?)
        } else {
            None
        };
        Ok(ProofOutputs {
            width,
            height,
            sharp: t.sharp.read(ctx)?,
            blurred: t.blurred.read(ctx)?,
            composite: t.composite.read(ctx)?,
            intermediate,
            timings: info.timings,
            dump: info.dump,
            dot: info.dot,
            cache_hit: info.cache_hit,
        })
    }

    /// Render one frame on the GPU and wait for it, without reading images back (readback
    /// allocates staging memory; a steady-state `draw` allocates nothing).
    /// `sigma` is the blur's standard deviation in texels (>= 0, finite).
    pub fn draw(
        &mut self,
        ctx: &Context,
        width: u32,
        height: u32,
        sigma: f32,
    ) -> Result<FrameInfo, HarnessError> {
        for (param, v) in [("width", width), ("height", height)] {
            if v == 0 || v > MAX_SIZE {
                return Err(HarnessError::InvalidParameter {
                    param,
                    reason: format!("{v} px is outside 1..={MAX_SIZE}"),
                });
            }
        }
        if !(sigma.is_finite() && sigma >= 0.0) {
            return Err(HarnessError::InvalidParameter {
                param: "sigma",
                reason: format!("{sigma} texels: must be finite and >= 0"),
            });
        }
        if self
            .targets
            .as_ref()
            .is_none_or(|t| (t.sharp.width(), t.sharp.height()) != (width, height))
        {
            // Every frame waits for its fence, so the old targets are idle.
            if let Some(old) = self.targets.take() {
                old.destroy(ctx);
            }
            self.targets = Some(Targets::new(ctx, width, height)?);
        }
        if self.capture_intermediate {
            self.captures
                .prepare(ctx, INTERMEDIATE, width, height, FORMAT)?;
        }

        let ProofFrame {
            mesh_pipeline,
            blur_pipeline,
            composite_pipeline,
            vertices,
            indices,
            index_count,
            checker,
            sampler,
            targets,
            captures,
            capture_intermediate,
            pool,
            cache,
            timer,
        } = self;
        let t = targets.as_ref().expect("made above");
        let (mesh_pipeline, blur_pipeline, composite_pipeline) =
            (&*mesh_pipeline, &*blur_pipeline, &*composite_pipeline);
        let (vertices, indices, index_count) = (&*vertices, &*indices, *index_count);
        let sampler = sampler.raw;

        let mut rg = RenderGraph::new();
        let checker_h = rg.import_image(&*checker, skin_graph::ImageState::SHADER_READ);
        let mut sharp = t.sharp.import(&mut rg);
        let mut blurred = t.blurred.import(&mut rg);
        let mut composite = t.composite.import(&mut rg);
        let mut depth = rg.create_image(ImageInfo::new("proof_depth", width, height, DEPTH_FORMAT));
        let mut tmp = rg.create_image(ImageInfo::new(INTERMEDIATE, width, height, FORMAT));

        let push = ProofMeshPush {
            view_proj: view_proj(width as f32 / height as f32).to_cols_array_2d(),
            light_dir: [0.5, 0.6, 0.8, 0.0],
        };
        let mut pass = rg.add_pass("mesh");
        pass.read(&checker_h, ImageRead::SampledFragment)
            .color_attachment(&mut sharp, ColorLoad::Clear(CLEAR))
            .depth_attachment(&mut depth, DepthLoad::Clear(1.0));
        pass.record(move |pc| {
            let checker_view = pc.image(checker_h).view;
            pc.begin_rendering();
            let (ctx, cmd) = (pc.ctx, pc.cmd);
            bind(ctx, cmd, mesh_pipeline);
            push_descriptors(
                ctx,
                cmd,
                mesh_pipeline,
                &[Descriptor::Sampled(checker_view, sampler)],
            );
            push_constants(ctx, cmd, mesh_pipeline, &push);
            draw_indexed(ctx, cmd, vertices, indices, index_count);
            pc.end_rendering();
        });

        // blur.comp binds a stretch map at binding 1 even when flags = 0 (unused): the checker
        // stands in, declared as read so the graph knows every image the pass binds.
        let blur_push = |direction| BlurPush {
            direction,
            sigma_mm: sigma,
            texels_per_mm: 1.0,
            flags: 0,
        };
        let size = (width, height);
        let blur = (blur_pipeline, sampler, checker_h);
        blur_pass(
            &mut rg,
            "blur_u",
            blur,
            sharp,
            &mut tmp,
            blur_push([1.0, 0.0]),
            size,
        );
        if *capture_intermediate {
            captures.capture(&mut rg, &tmp, INTERMEDIATE)?;
        }
        blur_pass(
            &mut rg,
            "blur_v",
            blur,
            tmp,
            &mut blurred,
            blur_push([0.0, 1.0]),
            size,
        );

        let mut pass = rg.add_pass("composite");
        pass.read(&sharp, ImageRead::SampledCompute)
            .read(&blurred, ImageRead::SampledCompute)
            .write(&mut composite, ImageWrite::StorageCompute);
        let (s, b, c) = (sharp, blurred, composite);
        pass.record(move |pc| {
            let descriptors = [
                Descriptor::Sampled(pc.image(s).view, sampler),
                Descriptor::Sampled(pc.image(b).view, sampler),
                Descriptor::Storage(pc.image(c).view),
            ];
            let size = (width, height);
            record_compute(pc, composite_pipeline, &descriptors, None, size, LOCAL_SIZE);
        });

        t.sharp.export(&mut rg, sharp);
        t.blurred.export(&mut rg, blurred);
        t.composite.export(&mut rg, composite);

        let compiled = rg.compile_cached(cache)?;
        let cache_hit = cache.last_was_hit();
        let dump = compiled.to_string();
        let dot = compiled.to_dot();
        let timings = harness::run_graph(ctx, compiled, pool, Some(timer))?;
        Ok(FrameInfo {
            timings,
            dump,
            dot,
            cache_hit,
        })
    }

    /// Destroy everything the frame made (the GPU must be idle: every frame waits for itself).
    pub fn destroy(self, ctx: &Context) {
        if let Some(t) = self.targets {
            t.destroy(ctx);
        }
        self.captures.destroy(ctx);
        self.pool.destroy(ctx);
        self.timer.destroy(ctx);
        Partial {
            pipelines: vec![
                self.mesh_pipeline,
                self.blur_pipeline,
                self.composite_pipeline,
            ],
            buffers: vec![self.vertices, self.indices],
            images: vec![self.checker],
            samplers: vec![self.sampler],
        }
        .destroy(ctx);
    }
}

/// One separable blur pass `src` -> `dst` (`blur.comp`). `blur.comp` binds a stretch map at
/// binding 1 even when flags = 0 (then unused): the checker stands in, declared as read so the
/// graph knows every image the pass binds.
fn blur_pass<'r>(
    rg: &mut RenderGraph<'r>,
    name: &str,
    (pipeline, sampler, stand_in): (&'r Pipeline, vk::Sampler, Handle<GImage>),
    src: Handle<GImage>,
    dst: &mut Handle<GImage>,
    push: BlurPush,
    (width, height): (u32, u32),
) {
    let mut pass = rg.add_pass(name);
    pass.read(&src, ImageRead::SampledCompute)
        .read(&stand_in, ImageRead::SampledCompute)
        .write(dst, ImageWrite::StorageCompute);
    let dst = *dst;
    pass.record(move |pc| {
        let descriptors = [
            Descriptor::Sampled(pc.image(src).view, sampler),
            Descriptor::Sampled(pc.image(stand_in).view, sampler),
            Descriptor::Storage(pc.image(dst).view),
        ];
        let push = Some(push.as_bytes());
        record_compute(
            pc,
            pipeline,
            &descriptors,
            push,
            (width, height),
            LOCAL_SIZE,
        );
    });
}

/// Objects made so far by [`ProofFrame::new`] (destroyed if a later step fails).
#[derive(Default)]
struct Partial {
    pipelines: Vec<Pipeline>,
    buffers: Vec<Buffer>,
    images: Vec<Image>,
    samplers: Vec<Sampler>,
}

impl Partial {
    fn destroy(self, ctx: &Context) {
        self.pipelines
            .into_iter()
            .for_each(|p| ctx.destroy_pipeline(p));
        self.buffers.into_iter().for_each(|b| ctx.destroy_buffer(b));
        self.images.into_iter().for_each(|i| ctx.destroy_image(i));
        self.samplers
            .into_iter()
            .for_each(|s| ctx.destroy_sampler(s));
    }
}
