//! The texture-space diffusion renderer (d'Eon, Luebke & Enderton 2007; GPU Gems 3 ch. 14), one frame
//! as a render graph. Each pass of the paper has its own file in [`crate::passes`]; a frame is:
//!
//! 1. `shadow`: `tsm{i}`, a shadow / translucent shadow map per light;
//! 2. `irradiance`: lights with shadows, environment, normal map, rho_dt, albedo^mix; the
//!    stretch map (every frame, so it follows a deforming mesh) with the thickness; the TSM term;
//!    each light's shadow visibility for the final pass's specular;
//! 3. `seams` (seams on): `dilate` the irradiance and the shadow visibility, in place, into the
//!    empty texels around the UV islands, over the tiles `gutter_tiles` listed once for the
//!    irradiance size (the first frame at that size lists them);
//! 4. `blur_chain`: per Gaussian after the first `blur{i}_u/v`, the stretch map blurred along;
//!    after each chain texture i, `accumulate{i}` adds its share of the final pass's weighted sum
//!    and TSM transmission into one texture-space image ([`Renderer::set_accumulated_final`],
//!    default on), so each chain texture dies once the next step has read it;
//! 5. `final_pass`: the accumulated sum (or, without accumulation, the weighted sum and TSM
//!    transmission from every chain texture), albedo^(1-mix), specular (shadowed by the
//!    texture-space visibility, [`Renderer::set_texture_space_shadows`], default on, or by each
//!    light's shadow map per pixel); linear radiance, into the frame's [`FrameTarget`];
//! 6. with a display set ([`Renderer::set_display`], for viewers): the final pass renders into a
//!    transient image and `display` draws it, or an intermediate, into the target through an
//!    exposure and a tone curve.
//!
//! With `[render] method = "screen"` a frame is instead the screen-space method of Jimenez et al.
//! 2015 ([`crate::passes::screen`]: `tsm{i}`, `screen_lit`, `screen_blur_x/y`, `screen_final`),
//! with the same per-frame state, record path and targets.
//!
//! Every barrier comes from `skin_graph`, the target's included. Per-frame state (camera, lights,
//! environment, material, toggles, vertices) is set between frames; frames are recorded into a
//! caller's command buffer ([`Renderer::record`]), submitted on the library's queue
//! ([`Renderer::submit`]) or rendered and read back ([`Renderer::render`], for tools and tests).
//! With `frames_in_flight` slots of per-frame resources, no frame waits on the previous one;
//! see `README.md` for the contract.
//!
//! One frame of an engine (2 frames in flight; the engine waited for its fence of frame `n - 2`,
//! acquired a swapchain image and began `cmd`):
//!
//! ```no_run
//! use skin_render::renderer::{FrameTarget, RenderError, Renderer};
//! use skin_render::scene::Camera;
//! use skin_vk::{vk, Context};
//!
//! #[allow(clippy::too_many_arguments)]
//! fn frame(
//!     ctx: &Context,
//!     renderer: &mut Renderer,
//!     cmd: vk::CommandBuffer,
//!     (image, view, extent): (vk::Image, vk::ImageView, vk::Extent2D),
//!     n: u64,
//!     camera: &Camera,
//!     positions: &[[f32; 3]],
//!     normals: &[[f32; 3]],
//! ) -> Result<(), RenderError> {
//!     renderer.set_camera(camera)?;
//!     renderer.update_vertices(positions, normals)?;
//!     let target = FrameTarget::new(
//!         image,
//!         view,
//!         vk::Format::B8G8R8A8_SRGB,
//!         extent,
//!         vk::ImageUsageFlags::COLOR_ATTACHMENT,
//!         FrameTarget::ACQUIRED, // waits for the acquire semaphore's stage
//!         FrameTarget::PRESENT,
//!     );
//!     renderer.record(ctx, cmd, &target, n)?;
//!     // The engine ends `cmd` and submits it: wait on the acquire semaphore at
//!     // COLOR_ATTACHMENT_OUTPUT, signal its fence for slot n % 2 and the present semaphore.
//!     if let Some(t) = renderer.last_completed_timings() {
//!         println!("frame {}: {:.2} ms on the GPU", t.frame, t.gpu_ms);
//!     }
//!     Ok(())
//! }
//! ```

use std::time::Instant;

use skin_graph::{execute, GraphCache, Handle, Image as GraphImage, ImageInfo, RenderGraph};
use skin_shaders::interface::{FinalVariant, ScreenUniforms, MAX_GAUSSIANS};
use skin_vk::{vk, Buffer, Context, FrameRing, Image, ImageDesc, Pipeline, Sampler, SamplerDesc};

use crate::display::FrameDisplay;
pub use crate::display::{display_sources, Display};
pub use crate::frame_slots::FrameTimings;
pub use crate::frame_state::{MaterialScalars, RenderToggles};
pub use crate::target::FrameTarget;
pub use skin_graph::ImageState;

use crate::frame_slots::FrameSlots;
use crate::frame_state::{check_camera, check_lights, check_scalars, check_vertices, FrameState};
use crate::harness::TrackedImage;
use crate::material::{MaterialDesc, ProfileSource, ResolvedMaterial};
use crate::material_textures::{self, MapTexels, TextureTexels, Textures};
use crate::mesh::Mesh;
use crate::passes::screen::{self, ScreenInputs};
use crate::passes::{
    accumulate::{AccumulateKey, Accumulator},
    blur_chain, display, dump, final_pass, irradiance, seams,
    seams::FrameGutter,
    shadow, FrameInputs, PipelineKey, Pipelines, RGBA16F,
};
use crate::scene::{Camera, Environment, EnvironmentSource, Light, RenderMethod, Scene};
use crate::screen_kernel::{focal_length_px, ScreenKernel};

/// The most frames in flight a renderer keeps resources for.
pub const MAX_FRAMES_IN_FLIGHT: usize = 3;

/// Everything that can go wrong building or rendering a frame; messages name the cause.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(transparent)]
    Vk(#[from] skin_vk::VkError),
    #[error(transparent)]
    Graph(#[from] skin_graph::GraphError),
    #[error(transparent)]
    Exec(#[from] skin_graph::ExecError),
    #[error(transparent)]
    Mesh(#[from] crate::mesh::MeshError),
    #[error(transparent)]
    Material(#[from] crate::material::MaterialError),
    #[error(transparent)]
    Table(#[from] crate::tables::TableError),
    #[error(transparent)]
    Io(#[from] skin_io::IoError),
    #[error(transparent)]
    Harness(#[from] crate::harness::HarnessError),
    #[error("{0}")]
    Unsupported(String),
    #[error("{count} lights; at most {max} are supported")]
    TooManyLights { count: usize, max: usize },
    #[error("{count} Gaussians; the blur chain supports at most {max}")]
    TooManyGaussians { count: usize, max: usize },
    #[error("{what} is not finite")]
    NotFinite { what: String },
    #[error("{what} = {value} is out of range {range}")]
    OutOfRange {
        what: &'static str,
        value: f32,
        range: String,
    },
    #[error("camera: {0}")]
    InvalidCamera(String),
    #[error("lights[{index}]: {reason}")]
    InvalidLight { index: usize, reason: String },
    #[error(
        "{positions} positions and {normals} normals for a mesh of {expected} vertices \
         (vertex updates keep the topology: one position and one normal per vertex)"
    )]
    VertexCount {
        positions: usize,
        normals: usize,
        expected: usize,
    },
    #[error("the material's profile is a fixed table ({0}); its Gaussian count cannot change")]
    FixedProfile(&'static str),
    #[error("frame target {format:?}: {reason}")]
    UnsupportedTarget { format: vk::Format, reason: String },
    #[error("frame {frame} after frame {last}: frame indices must increase")]
    FrameOrder { frame: u64, last: u64 },
    #[error(
        "frame {frame} uses slot {slot}, but frame {pending} recorded into that slot has not \
         finished on the GPU: wait for it (its fence) before recording frame {frame} \
         (frames_in_flight = {frames_in_flight}), or call discard_frame({pending}) if it was \
         never submitted"
    )]
    FrameInFlight {
        frame: u64,
        slot: usize,
        pending: u64,
        frames_in_flight: usize,
    },
    #[error("frames_in_flight = {0}: must be 1..={MAX_FRAMES_IN_FLIGHT}")]
    FramesInFlight(usize),
}

/// What one frame produced.
#[derive(Debug, Default)]
pub struct FrameOutput {
    /// Final linear radiance, RGBA, `width x height`, top row first (empty unless read back).
    pub image: Vec<f32>,
    pub width: u32,
    pub height: u32,
    /// `(name, width, height, rgba)` of every intermediate, when dumps were asked for.
    pub dumps: Vec<(String, u32, u32, Vec<f32>)>,
    /// GPU time per pass in ms (timestamp queries), in execution order.
    pub pass_ms: Vec<(String, f64)>,
    /// CPU time to build, compile (cached) and record the graph, ms.
    pub cpu_record_ms: f64,
    /// Wall time from submit to the fence, ms.
    pub submit_wait_ms: f64,
    /// Whether the compiled graph came from the cache.
    pub graph_cache_hit: bool,
}

/// Per-frame options of [`Renderer::render`].
#[derive(Clone, Copy, Debug, Default)]
pub struct FrameOptions {
    /// Read the final image back into [`FrameOutput::image`].
    pub readback: bool,
    /// Copy out every intermediate ([`FrameOutput::dumps`]).
    pub dump_passes: bool,
}

/// Image memory of a compiled frame graph: texel bytes over all mip levels, without the
/// driver's alignment (the device memory the renderer holds is `Context::device_memory`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GraphMemory {
    /// Transient images as allocated (aliased where lifetimes allow).
    pub transient_bytes: u64,
    /// The same transients with a device image each.
    pub unaliased_transient_bytes: u64,
    /// Imported images the frame uses (the target).
    pub imported_bytes: u64,
}

/// How a renderer is built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RendererOptions {
    /// Slots of per-frame resources (uniforms, vertex buffer, transient images, timestamp
    /// queries), 1..=[`MAX_FRAMES_IN_FLIGHT`]: frame `f` uses slot `f % frames_in_flight`.
    pub frames_in_flight: usize,
}

impl Default for RendererOptions {
    fn default() -> Self {
        RendererOptions {
            frames_in_flight: 2,
        }
    }
}

/// What recording a frame did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RecordedFrame {
    pub frame: u64,
    /// The slot of per-frame resources it used (`frame % frames_in_flight`).
    pub slot: usize,
    /// CPU time to check, update the slot, build, compile (cached) and record the graph, ms.
    pub cpu_record_ms: f64,
    /// Whether the compiled graph came from the cache.
    pub graph_cache_hit: bool,
}

/// Device objects shared by every frame (the graph's closures borrow them).
struct Resources {
    pipelines: Pipelines,
    linear: Sampler,
    nearest: Sampler,
    textures: Textures,
    indices: Buffer,
    index_count: u32,
}

impl Resources {
    fn destroy(self, ctx: &Context) {
        self.pipelines.destroy(ctx);
        ctx.destroy_sampler(self.linear);
        ctx.destroy_sampler(self.nearest);
        self.textures.destroy(ctx);
        ctx.destroy_buffer(self.indices);
    }
}

/// `expr?`, but on error first destroys the parts already built (each has `destroy(self, ctx)`).
macro_rules! or_destroy {
    ($ctx:expr, $e:expr, $($built:expr),*) => {
        match $e {
            Ok(v) => v,
            Err(err) => {
                $( $built.destroy($ctx); )*
                return Err(err.into());
            }
        }
    };
}

/// The skin renderer for one scene.
pub struct Renderer {
    state: FrameState,
    base_mesh: Mesh,
    res: Resources,
    slots: FrameSlots,
    /// Command buffers and fences for frames this renderer submits itself.
    ring: FrameRing,
    /// The image [`Renderer::render`] draws into and reads back (the camera's size).
    output: TrackedImage,
    cache: GraphCache,
    last_graph: String,
    /// Image memory of the last compiled frame graph.
    graph_memory: GraphMemory,
    /// Transient images with disjoint lifetimes share device images (the default).
    aliasing: bool,
    /// The final pass's diffuse sum accumulated during the blur chain (the default;
    /// [`Renderer::set_accumulated_final`]).
    accumulate: bool,
    /// Each share of that sum added by the U pass that reads its chain texture where possible
    /// (off by default: slower on lavapipe; [`Renderer::set_fold_accumulate`]).
    fold_accumulate: bool,
    /// The blur chain's passes read their taps from workgroup-shared tiles (off by default;
    /// [`Renderer::set_tiled_blur`]).
    tiled_blur: bool,
    /// The final pass's specular shadows from the irradiance pass's texture-space visibility
    /// (the default; [`Renderer::set_texture_space_shadows`]).
    texture_shadows: bool,
    /// The format of the shadow maps and the TSM term on this device
    /// ([`crate::formats::device_tsm_format`]) and the note when it had to fall back.
    device_tsm: (vk::Format, Option<String>),
    /// The shadow maps and the TSM term keep RGBA32F whatever the device has
    /// ([`Renderer::set_full_precision_tsm`]).
    full_precision_tsm: bool,
    /// Frames are the bench's raster floor instead ([`Renderer::set_raster_floor`]).
    raster_floor: bool,
    /// Its pipelines, per target format, built when first used.
    raster_floor_pipelines: Vec<(vk::Format, Pipeline)>,
    /// How recorded frames reach their target (`None`: linear radiance, no display pass).
    display: Option<Display>,
    /// The seams' gutter tiles per irradiance size, listed by the first frame at that size and
    /// kept (the mesh's UVs never change; [`seams`]).
    gutter_tiles: Vec<seams::GutterTiles>,
}

impl Renderer {
    /// Loads the scene's mesh, material and textures and builds the pipelines, with 2 frames in
    /// flight.
    pub fn new(ctx: &Context, scene: &Scene) -> Result<Renderer, RenderError> {
        Self::with_options(ctx, scene, RendererOptions::default())
    }

    /// As [`Renderer::new`], with `options`. On any error every device object made so far is
    /// destroyed.
    pub fn with_options(
        ctx: &Context,
        scene: &Scene,
        options: RendererOptions,
    ) -> Result<Renderer, RenderError> {
        let n = options.frames_in_flight;
        if !(1..=MAX_FRAMES_IN_FLIGHT).contains(&n) {
            return Err(RenderError::FramesInFlight(n));
        }
        check_lights(&scene.lights)?;
        check_camera(&scene.camera)?;
        crate::formats::check_device_formats(ctx).map_err(RenderError::Unsupported)?;
        let material = scene.resolve_material()?;
        check_gaussians(&material)?;
        let base_mesh = scene.mesh.build()?;
        let mesh = scene.mesh_for_frame(&base_mesh, 0)?;
        // Everything that reads user files runs before any device object exists, so a bad file
        // returns its error without leaking pipelines or images.
        let texels = TextureTexels::load(&scene.material, &material, &base_mesh)?;
        let state = FrameState::new(scene, material, mesh)?;

        let device_tsm = crate::formats::device_tsm_format(ctx);
        let accumulate = AccumulateKey {
            tsm: scene.render.tsm,
            folded: false,
        };
        let final_variant = crate::passes::default_final(scene.lights.len());
        let pipelines = Pipelines::new(
            ctx,
            scene.render.seams,
            device_tsm.0,
            final_variant,
            accumulate,
        )?;
        let sampler = |name: &str, filter| SamplerDesc {
            name: name.into(),
            filter,
            address_mode: vk::SamplerAddressMode::CLAMP_TO_EDGE,
            compare: None,
        };
        let linear = or_destroy!(
            ctx,
            ctx.create_sampler(&sampler("linear-clamp", vk::Filter::LINEAR)),
            pipelines
        );
        let nearest = or_destroy!(
            ctx,
            ctx.create_sampler(&sampler("nearest-clamp", vk::Filter::NEAREST)),
            pipelines,
            Sampled(linear)
        );
        let textures = or_destroy!(
            ctx,
            Textures::new(ctx, &texels),
            pipelines,
            Sampled(linear),
            Sampled(nearest)
        );
        let index_bytes: Vec<u8> = state
            .mesh
            .indices
            .iter()
            .flat_map(|i| i.to_le_bytes())
            .collect();
        let indices = or_destroy!(
            ctx,
            ctx.upload_buffer("indices", vk::BufferUsageFlags::INDEX_BUFFER, &index_bytes),
            pipelines,
            Sampled(linear),
            Sampled(nearest),
            textures
        );
        let res = Resources {
            pipelines,
            linear,
            nearest,
            textures,
            indices,
            index_count: state.mesh.indices.len() as u32,
        };
        let slots = or_destroy!(
            ctx,
            FrameSlots::new(ctx, n, state.mesh.positions.len()),
            res
        );
        let ring = or_destroy!(ctx, FrameRing::new(ctx, n, "renderer"), slots, res);
        let output = or_destroy!(ctx, output_image(ctx, &scene.camera), ring, slots, res);
        Ok(Renderer {
            state,
            base_mesh,
            res,
            slots,
            ring,
            output,
            cache: GraphCache::new(),
            last_graph: String::new(),
            graph_memory: GraphMemory::default(),
            aliasing: true,
            accumulate: true,
            fold_accumulate: false,
            tiled_blur: false,
            texture_shadows: true,
            device_tsm,
            full_precision_tsm: false,
            raster_floor: false,
            raster_floor_pipelines: Vec::new(),
            gutter_tiles: Vec::new(),
            display: None,
        })
    }

    /// The scene as currently set (camera, lights, environment, material, render settings).
    pub fn scene(&self) -> &Scene {
        &self.state.scene
    }

    pub fn material(&self) -> &ResolvedMaterial {
        &self.state.material
    }

    /// The mesh with its current vertices.
    pub fn mesh(&self) -> &Mesh {
        &self.state.mesh
    }

    pub fn frames_in_flight(&self) -> usize {
        self.slots.len()
    }

    /// Texel density of the irradiance texture averaged over the mesh (used when stretch is off).
    pub fn mean_texels_per_mm(&self) -> f32 {
        self.state.mean_texels_per_mm()
    }

    /// Text dump of the last compiled frame graph (passes, resources, barriers).
    pub fn graph_dump(&self) -> &str {
        &self.last_graph
    }

    /// Texel bytes of the images of the last compiled frame graph.
    pub fn graph_memory(&self) -> GraphMemory {
        self.graph_memory
    }

    /// Whether the frame graph's transient images with disjoint lifetimes share device images
    /// (default on; `skin_graph::RenderGraph::set_aliasing`). Off, every transient has its own:
    /// the same pictures with more memory, for comparing the two.
    pub fn set_transient_aliasing(&mut self, on: bool) {
        self.aliasing = on;
    }

    /// Whether the final pass's diffuse sum (the weighted sum of the blur chain and the light
    /// through thin regions) is accumulated in texture space while the chain runs
    /// (`passes/accumulate.rs`; default on), so that each chain texture dies one step after it is
    /// made. Off, the final pass samples every chain texture itself, as the paper does: nearly
    /// the same picture (`tests/render_accumulate.rs`) with more memory.
    pub fn set_accumulated_final(&mut self, on: bool) {
        self.accumulate = on;
    }

    /// With the sum accumulated, whether chain texture i's share is added by step i + 1's U pass
    /// (`blur_chain_acc.comp`), which reads texture i around every texel anyway, wherever that
    /// pass's output grid is the sum's (full resolution, not halving; untiled passes), instead of
    /// by a pass `accumulate{i}` of its own. The last texture, and those the fold cannot take,
    /// keep their pass. The same sums (`tests/render_accumulate.rs`). Default off: on lavapipe,
    /// idle, the folded frame's texture-space passes took 1.11x as long (BENCHMARKS.md, "Issue 12:
    /// the final sum accumulated during the chain"); measure it on a GPU before turning it on.
    pub fn set_fold_accumulate(&mut self, on: bool) {
        self.fold_accumulate = on;
    }

    /// Whether the blur chain's passes read their taps from a workgroup-shared tile of the input
    /// line (`blur_chain_tiled.comp`, one texelFetch per input texel and texture) or each tap
    /// from the sampler (`blur_chain.comp`, two bilinear fetches per tap; the default). The same
    /// kernels and the same picture up to the bilinear weights' rounding
    /// (`tests/render_tiled_blur.rs`). Off by default: on lavapipe (Mesa 22.3) the tiled passes
    /// take about twice as long (`BENCHMARKS.md`), since llvmpipe reads workgroup memory lane by
    /// lane; on a GPU, where shared memory is the cheap path, measure before turning it on.
    pub fn set_tiled_blur(&mut self, on: bool) {
        self.tiled_blur = on;
    }

    /// Whether the final pass's specular takes each light's shadow from the irradiance pass's
    /// shadow visibility in texture space (default on, issue 12): the same 3x3 PCF
    /// (`shadow_factor`) the diffuse light took, at the irradiance's resolution (dilated with
    /// seams on), one bilinear fetch at the pixel's (u, v) for all lights, and the shadow maps
    /// die after the irradiance pass. Off, the final pass filters each light's shadow map at
    /// the pixel's own position (9 fetches a light): sharper shadow edges in the specular at
    /// more cost and memory (`tests/render_texture_shadows.rs` bounds the difference). The
    /// screen-space method always filters per pixel.
    pub fn set_texture_space_shadows(&mut self, on: bool) {
        self.texture_shadows = on;
    }

    /// The format of the translucent shadow maps and of the TSM term the irradiance pass hands
    /// the final pass: [`crate::formats::TSM_FORMAT`] (RGBA16 UNORM), or RGBA32F where the
    /// device lacks it or [`Renderer::set_full_precision_tsm`] asks for it.
    pub fn tsm_format(&self) -> vk::Format {
        if self.full_precision_tsm {
            crate::formats::TSM_FALLBACK
        } else {
            self.device_tsm.0
        }
    }

    /// Why the shadow maps and the TSM term fell back to RGBA32F on this device (`None`: they
    /// did not).
    pub fn tsm_note(&self) -> Option<&str> {
        self.device_tsm.1.as_deref()
    }

    /// Keep the shadow maps and the TSM term in RGBA32F, their format before issue 12, instead of
    /// RGBA16 UNORM (the same values to 2^-16 of their ranges at twice the memory): for measuring
    /// what the smaller format costs.
    pub fn set_full_precision_tsm(&mut self, on: bool) {
        self.full_precision_tsm = on;
    }

    /// Record the bench's raster floor instead of the frame (`skin bench`; see
    /// [`crate::bench::declare_raster_floor`]): the mesh drawn from the camera into the same
    /// target with a depth test, one texture fetch per fragment, timed as the pass
    /// `raster_floor`. Off again, frames are the scene's.
    pub fn set_raster_floor(&mut self, on: bool) {
        self.raster_floor = on;
    }

    /// Show frames through a display ([`Display`]: the final image or an intermediate, an
    /// exposure, a tone curve) instead of writing linear radiance into the target; `None` goes
    /// back to radiance. Applies to recorded and submitted frames; [`Renderer::render`] always
    /// reads back radiance. A display's own pipeline is built for each target format when first
    /// used. An unknown source is an error; a source the frame loses later (a light or a
    /// Gaussian removed) shows `final`.
    pub fn set_display(&mut self, display: Option<Display>) -> Result<(), RenderError> {
        if let Some(d) = &display {
            crate::display::check(d)?;
            let sources = self.display_sources();
            if !sources.contains(&d.source) {
                return Err(RenderError::Unsupported(format!(
                    "display source {:?}: the frame's images are {}",
                    d.source,
                    sources.join(", ")
                )));
            }
        }
        self.display = display;
        Ok(())
    }

    /// The display as set ([`Renderer::set_display`]).
    pub fn display(&self) -> Option<&Display> {
        self.display.as_ref()
    }

    /// What a display can show now ([`display_sources`] for the current lights and Gaussians).
    pub fn display_sources(&self) -> Vec<String> {
        display_sources(
            self.state.scene.lights.len(),
            self.state.material.gaussians.len(),
        )
    }

    /// The render toggles as currently set.
    pub fn toggles(&self) -> RenderToggles {
        let r = &self.state.scene.render;
        RenderToggles {
            tsm: r.tsm,
            stretch: r.stretch,
            seams: r.seams,
            specular: r.specular,
        }
    }

    // -----------------------------------------------------------------------------------------
    // Per-frame state. Each setter checks its input and changes nothing on error; what it
    // changes reaches the GPU with the next recorded frame.

    /// The camera (position, target, up, field of view; width and height size the image of
    /// [`Renderer::render`], while a recorded frame takes its aspect from its target).
    pub fn set_camera(&mut self, camera: &Camera) -> Result<(), RenderError> {
        check_camera(camera)?;
        self.state.scene.camera = camera.clone();
        Ok(())
    }

    /// The lights, at most [`skin_shaders::interface::MAX_LIGHTS`]. A different count changes the frame's passes (one
    /// shadow map per light): the first frame with a new count takes its transients from the
    /// slot's pool, or creates them.
    pub fn set_lights(&mut self, lights: &[Light]) -> Result<(), RenderError> {
        check_lights(lights)?;
        self.state.scene.lights = lights.to_vec();
        Ok(())
    }

    /// Scale of the environment's radiance (the scene's `[environment] intensity`), >= 0.
    pub fn set_environment_intensity(&mut self, intensity: f32) -> Result<(), RenderError> {
        check_environment_intensity(intensity)?;
        self.state.set_environment_intensity(intensity);
        Ok(())
    }

    /// The environment: constant radiance, an EXR map or texels in memory (projected to SH on
    /// the CPU), and its intensity. Uniforms only; on error nothing changes.
    pub fn set_environment(&mut self, environment: &Environment) -> Result<(), RenderError> {
        check_environment_intensity(environment.intensity)?;
        if let EnvironmentSource::Constant(c) = environment.source {
            if !c.iter().all(|v| v.is_finite() && *v >= 0.0) {
                return Err(RenderError::NotFinite {
                    what: format!("environment constant = {c:?} (finite and >= 0 is needed)"),
                });
            }
        }
        self.state.set_environment(environment)
    }

    /// rho_s, roughness and mix (uniforms only; a new rho_s or roughness recomputes the exit
    /// factor's mean, `ResolvedMaterial::rho_dt_mean`, about 64 x 2048 BRDF evaluations).
    pub fn set_material_scalars(&mut self, s: MaterialScalars) -> Result<(), RenderError> {
        check_scalars(&s)?;
        let (m, d) = (&mut self.state.material, &mut self.state.scene.material);
        if (m.rho_s, m.roughness) != (s.rho_s, s.roughness) {
            m.rho_dt_mean = crate::material::rho_dt_mean(s.rho_s, s.roughness);
        }
        (m.rho_s, m.roughness, m.mix) = (s.rho_s, s.roughness, s.mix);
        (d.rho_s, d.roughness, d.mix) = (s.rho_s, s.roughness, s.mix);
        Ok(())
    }

    /// The material's current scalars.
    pub fn material_scalars(&self) -> MaterialScalars {
        let m = &self.state.material;
        MaterialScalars {
            rho_s: m.rho_s,
            roughness: m.roughness,
            mix: m.mix,
        }
    }

    /// Which parts of the technique run. Seams change the texture-space pipelines (built once per
    /// setting and kept); stretch and seams change the frame's passes.
    pub fn set_toggles(&mut self, t: RenderToggles) -> Result<(), RenderError> {
        let r = &mut self.state.scene.render;
        (r.tsm, r.stretch, r.seams, r.specular) = (t.tsm, t.stretch, t.seams, t.specular);
        Ok(())
    }

    /// A new material: the profile is resolved (refitted) again, and only the maps whose source
    /// changed are loaded and uploaded; the textures they replace are destroyed once no frame in
    /// flight can use them. On error nothing changes.
    pub fn set_material(&mut self, ctx: &Context, desc: &MaterialDesc) -> Result<(), RenderError> {
        let material = crate::material::resolve(desc)?;
        check_gaussians(&material)?;
        let old = &self.state.material;
        // Files first (no device object yet), then uploads (undone on failure), then the swap.
        let albedo = (material.albedo != old.albedo)
            .then(|| material_textures::albedo_texels(&material.albedo, &self.base_mesh))
            .transpose()?;
        let normal = (material.normal_map != old.normal_map)
            .then(|| material_textures::normal_texels(&material.normal_map, &self.base_mesh))
            .transpose()?;
        let specular = (material.specular_map != old.specular_map)
            .then(|| material_textures::specular_texels(&material.specular_map, &self.base_mesh))
            .transpose()?;
        // The thin-region weights follow the profile and its Gaussians.
        let profile_changed = desc.profile != self.state.scene.material.profile
            || desc.profile_model != self.state.scene.material.profile_model
            || material.gaussians != old.gaussians;
        let transmission = profile_changed
            .then(|| crate::transmission::transmission_texels(desc, &material))
            .transpose()?;
        let mut uploaded: Vec<(usize, Image)> = Vec::new();
        let maps: [(&str, &Option<MapTexels>); 3] = [
            ("albedo", &albedo),
            ("normal-map", &normal),
            ("specular-map", &specular),
        ];
        type Upload<'a> = Box<dyn Fn() -> Result<Image, skin_vk::VkError> + 'a>;
        let mut uploads: Vec<(usize, Upload)> = Vec::new();
        for (i, (name, texels)) in maps.into_iter().enumerate() {
            if let Some(texels) = texels {
                uploads.push((
                    i,
                    Box::new(move || material_textures::upload_map(ctx, name, texels)),
                ));
            }
        }
        if let Some(t) = &transmission {
            uploads.push((
                3,
                Box::new(move || material_textures::upload_transmission(ctx, t)),
            ));
        }
        for (i, upload) in uploads {
            match upload() {
                Ok(image) => uploaded.push((i, image)),
                Err(e) => {
                    for (_, image) in uploaded {
                        ctx.destroy_image(image);
                    }
                    return Err(e.into());
                }
            }
        }
        for (i, image) in uploaded {
            let t = &mut self.res.textures;
            let slot = match i {
                0 => &mut t.albedo,
                1 => &mut t.normal,
                2 => &mut t.specular,
                _ => &mut t.transmission,
            };
            let old = std::mem::replace(slot, image);
            self.slots.retire(ctx, old);
        }
        self.state.material = material;
        self.state.scene.material = desc.clone();
        Ok(())
    }

    /// Refit the material's profile with `count` Gaussians (2..=[`MAX_GAUSSIANS`]); only for
    /// presets and physical parameters (a published or given table is fixed).
    pub fn set_gaussian_count(&mut self, ctx: &Context, count: usize) -> Result<(), RenderError> {
        if !(2..=MAX_GAUSSIANS).contains(&count) {
            return Err(RenderError::OutOfRange {
                what: "Gaussian count",
                value: count as f32,
                range: format!("2..={MAX_GAUSSIANS}"),
            });
        }
        let mut desc = self.state.scene.material.clone();
        match &mut desc.profile {
            ProfileSource::Preset { gaussian_count, .. }
            | ProfileSource::Physical { gaussian_count, .. } => *gaussian_count = count,
            ProfileSource::DeonSkin => return Err(RenderError::FixedProfile("deon-skin")),
            ProfileSource::Table(_) => return Err(RenderError::FixedProfile("gaussians = [...]")),
        }
        self.set_material(ctx, &desc)
    }

    /// New positions and normals for the mesh's vertices (same count and order; tangents are
    /// recomputed from the UVs). Each slot rewrites its vertex buffer when it is next used.
    pub fn update_vertices(
        &mut self,
        positions: &[[f32; 3]],
        normals: &[[f32; 3]],
    ) -> Result<(), RenderError> {
        check_vertices(positions, normals, None, self.state.mesh.positions.len())?;
        self.state.set_vertices(positions, normals, None);
        Ok(())
    }

    /// [`Renderer::update_vertices`] with the tangents given (xyz along +u, w the handedness)
    /// instead of recomputed from the UVs.
    pub fn update_vertices_with_tangents(
        &mut self,
        positions: &[[f32; 3]],
        normals: &[[f32; 3]],
        tangents: &[[f32; 4]],
    ) -> Result<(), RenderError> {
        let n = self.state.mesh.positions.len();
        check_vertices(positions, normals, Some(tangents), n)?;
        self.state.set_vertices(positions, normals, Some(tangents));
        Ok(())
    }

    // -----------------------------------------------------------------------------------------
    // Frames

    /// Records frame `frame` into `cmd` (a primary command buffer in the recording state,
    /// outside a render pass), rendering into `target`.
    ///
    /// Contract: frame indices increase; frame `f` uses slot `f % frames_in_flight`, so before
    /// recording it the GPU must have finished the frame last recorded into that slot (frame
    /// `f - frames_in_flight` with consecutive indices: wait for its fence). That is checked
    /// without waiting ([`RenderError::FrameInFlight`]): exactly where the device has
    /// `hostQueryReset`, else only once the old frame has started. Every recorded frame must be
    /// submitted (or [`Renderer::discard_frame`]ed), in order, on one queue; the target must stay
    /// alive until the frame finished. On error the command buffer's contents are undefined:
    /// reset it.
    pub fn record(
        &mut self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        target: &FrameTarget,
        frame: u64,
    ) -> Result<RecordedFrame, RenderError> {
        self.record_frame(ctx, cmd, target, frame, &[])
    }

    /// Records frame `frame` into the renderer's own command buffer for its slot and submits it
    /// on the context's queue, waiting on `waits` and signalling `signals` (for example a
    /// swapchain's acquire and render-finished semaphores). Before reusing the slot it waits for
    /// the slot's previous submission if that is still running (counted as
    /// [`skin_vk::BlockingWait::SlotReuseFence`]); it never waits for the frame it submits.
    pub fn submit(
        &mut self,
        ctx: &Context,
        target: &FrameTarget,
        frame: u64,
        waits: &[vk::SemaphoreSubmitInfo<'_>],
        signals: &[vk::SemaphoreSubmitInfo<'_>],
    ) -> Result<RecordedFrame, RenderError> {
        self.submit_frame(ctx, target, frame, waits, signals, &[])
    }

    /// Renders animation frame `frame` of the scene into the renderer's own RGBA16F image (the
    /// camera's size), submits it, waits for it and returns its GPU times, and the image and
    /// intermediates when asked. Built on [`Renderer::submit`]; for tools and tests.
    pub fn render(
        &mut self,
        ctx: &Context,
        frame: u32,
        options: FrameOptions,
    ) -> Result<FrameOutput, RenderError> {
        if self.state.scene.animation.is_some() {
            let mesh = self.state.scene.mesh_for_frame(&self.base_mesh, frame)?;
            self.state.set_mesh(mesh);
        }
        self.ensure_output_size(ctx)?;
        let dump_targets = if options.dump_passes {
            let scene = &self.state.scene;
            let chain = chain_settings(&self.state);
            let layout = dump::Layout {
                lights: scene.lights.len(),
                shadow_size: scene.render.shadow_size,
                irradiance_size: scene.render.irradiance_size,
                chain_sizes: blur_chain::texture_sizes(&chain),
                chain_stretch: blur_chain::stretch_sizes(&chain),
                tsm_format: self.tsm_format(),
                screen: (scene.render.method == RenderMethod::Screen)
                    .then_some((scene.camera.width, scene.camera.height)),
                accumulated: self.accumulate,
            };
            dump::create_targets(ctx, &layout)?
        } else {
            Vec::new()
        };
        let result = self.render_into_output(ctx, &dump_targets);
        // Read the dump copies back if the frame ran, and destroy them either way (the frame
        // finished, or failed before or at submission).
        let mut out = FrameOutput {
            width: self.output.width(),
            height: self.output.height(),
            ..Default::default()
        };
        let mut read_error = None;
        for (name, image) in dump_targets {
            if result.is_ok() && read_error.is_none() {
                match ctx.read_image_rgba_f32(&image, ImageState::TRANSFER_SRC) {
                    Ok(mut data) => {
                        dump::decode(&name, &mut data, |i| self.state.light_depth_range(i));
                        out.dumps
                            .push((name, image.desc.width, image.desc.height, data))
                    }
                    Err(e) => read_error = Some(e),
                }
            }
            ctx.destroy_image(image);
        }
        let (recorded, submit_wait_ms, timings) = result?;
        if let Some(e) = read_error {
            return Err(e.into());
        }
        out.cpu_record_ms = recorded.cpu_record_ms;
        out.graph_cache_hit = recorded.graph_cache_hit;
        out.submit_wait_ms = submit_wait_ms;
        out.pass_ms = timings.passes;
        if options.readback || options.dump_passes {
            out.image = self.output.read(ctx)?;
            if options.dump_passes {
                out.dumps
                    .push(("final".into(), out.width, out.height, out.image.clone()));
            }
        }
        Ok(out)
    }

    /// GPU times of the newest frame known to have finished (read without waiting, when a slot
    /// is reused or by [`Renderer::poll`]).
    pub fn last_completed_timings(&self) -> Option<&FrameTimings> {
        self.slots.last_timings()
    }

    /// Collect the GPU times of every finished frame without waiting; returns the newest frame
    /// index known to have finished.
    pub fn poll(&mut self, ctx: &Context) -> Result<Option<u64>, RenderError> {
        self.slots.poll(ctx)
    }

    /// The oldest recorded frame not known to have finished on the GPU (after collecting, without
    /// waiting, every frame that has), or `None` when all have. Lets a caller check that
    /// [`Renderer::destroy`] is safe instead of trusting it.
    pub fn oldest_unfinished_frame(&mut self, ctx: &Context) -> Result<Option<u64>, RenderError> {
        self.slots.poll(ctx)?;
        Ok(self.slots.oldest_pending())
    }

    /// Forget frame `frame`, recorded but never submitted (so its slot can be reused). Returns
    /// whether it was the slot's pending frame.
    pub fn discard_frame(&mut self, frame: u64) -> bool {
        self.unlist_gutter_tiles(frame);
        self.slots.discard(frame)
    }

    /// Frame `frame` will not run: gutter tiles it was to list are listed by later frames.
    fn unlist_gutter_tiles(&mut self, frame: u64) {
        for g in &mut self.gutter_tiles {
            g.forget(frame);
        }
    }

    /// The index after the last recorded frame (0 before the first).
    pub fn next_frame_index(&self) -> u64 {
        self.slots.next_frame()
    }

    /// Wait for every frame this renderer submitted itself ([`Renderer::submit`]) and collect
    /// their timings. Frames recorded into a caller's command buffers are the caller's to wait for.
    pub fn wait_submitted(&mut self, ctx: &Context) -> Result<(), RenderError> {
        for slot in 0..self.ring.len() {
            self.ring.wait(ctx, slot)?;
        }
        self.slots.poll(ctx)?;
        Ok(())
    }

    /// Destroys every device object the renderer made. Frames it submitted are waited for;
    /// frames recorded into a caller's command buffers must have finished.
    pub fn destroy(self, ctx: &Context) {
        self.ring.destroy(ctx);
        for (_, p) in self.raster_floor_pipelines {
            ctx.destroy_pipeline(p);
        }
        for g in self.gutter_tiles {
            g.destroy(ctx);
        }
        self.slots.destroy(ctx);
        self.output.destroy(ctx);
        self.res.destroy(ctx);
    }

    // -----------------------------------------------------------------------------------------
    // Internals

    /// Render into the own output image with the next frame index; wait; return the timings.
    fn render_into_output(
        &mut self,
        ctx: &Context,
        dumps: &[(String, Image)],
    ) -> Result<(RecordedFrame, f64, FrameTimings), RenderError> {
        let frame = self.slots.next_frame();
        let target = FrameTarget::new(
            self.output.image.raw,
            self.output.image.view,
            RGBA16F,
            self.output.image.extent(),
            self.output.image.desc.usage,
            ImageState::TRANSFER_SRC,
            ImageState::TRANSFER_SRC,
        );
        // The readback is radiance whatever a viewer shows (set_display's contract).
        let display = self.display.take();
        let recorded = self.submit_frame(ctx, &target, frame, &[], &[], dumps);
        self.display = display;
        let recorded = recorded?;
        let submitted = Instant::now();
        self.ring.wait(ctx, recorded.slot)?;
        let submit_wait_ms = submitted.elapsed().as_secs_f64() * 1e3;
        if !self.slots.collect(ctx, recorded.slot)? {
            return Err(RenderError::Unsupported(format!(
                "frame {frame}: its fence signalled but its end-of-frame event is not set"
            )));
        }
        let timings = self
            .slots
            .last_timings()
            .filter(|t| t.frame == frame)
            .cloned()
            .unwrap_or_default();
        Ok((recorded, submit_wait_ms, timings))
    }

    fn submit_frame(
        &mut self,
        ctx: &Context,
        target: &FrameTarget,
        frame: u64,
        waits: &[vk::SemaphoreSubmitInfo<'_>],
        signals: &[vk::SemaphoreSubmitInfo<'_>],
        dumps: &[(String, Image)],
    ) -> Result<RecordedFrame, RenderError> {
        // Checked before the ring slot is touched (and maybe waited for).
        if let Some(last) = self.slots.last_recorded() {
            if frame <= last {
                return Err(RenderError::FrameOrder { frame, last });
            }
        }
        let slot = self.slots.slot_of(frame);
        let cmd = self.ring.begin(ctx, slot)?;
        let recorded = match self.record_frame(ctx, cmd, target, frame, dumps) {
            Ok(r) => r,
            Err(e) => {
                self.ring.abandon(ctx, slot);
                return Err(e);
            }
        };
        if let Err(e) = self.ring.submit(ctx, slot, waits, signals) {
            self.unlist_gutter_tiles(frame);
            self.slots.discard(frame);
            return Err(e.into());
        }
        Ok(recorded)
    }

    /// Replace the readback image when the camera's size changed.
    fn ensure_output_size(&mut self, ctx: &Context) -> Result<(), RenderError> {
        let cam = &self.state.scene.camera;
        if (self.output.width(), self.output.height()) == (cam.width, cam.height) {
            return Ok(());
        }
        let new = output_image(ctx, cam)?;
        let old = std::mem::replace(&mut self.output, new);
        self.slots.retire(ctx, old.image);
        Ok(())
    }

    /// The final pass's paths this frame takes: the accumulated sum, the texture-space shadows.
    fn final_variant(&self) -> FinalVariant {
        FinalVariant {
            accumulated: self.accumulate,
            texture_shadows: self.texture_shadows,
            lights: self.state.scene.lights.len() as u32,
        }
    }

    /// Whether this frame dilates the seams (a texture-space frame with seams on), over the
    /// gutter tiles of its irradiance size.
    fn dilates(&self) -> bool {
        let r = &self.state.scene.render;
        r.seams && r.method != RenderMethod::Screen && !self.raster_floor
    }

    /// [`Renderer::record_frame_with`], with the gutter tiles of the frame's irradiance size
    /// created first where it dilates and they are new; a frame that fails keeps none it made.
    fn record_frame(
        &mut self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        target: &FrameTarget,
        frame: u64,
        dumps: &[(String, Image)],
    ) -> Result<RecordedFrame, RenderError> {
        let n = self.state.scene.render.irradiance_size;
        let mut new_gutter = false;
        let gutter = match self.gutter_tiles.iter().position(|g| g.n == n) {
            _ if !self.dilates() => None,
            Some(i) => Some(i),
            None => {
                self.gutter_tiles.push(seams::GutterTiles::new(ctx, n)?);
                new_gutter = true;
                Some(self.gutter_tiles.len() - 1)
            }
        };
        let recorded = self.record_frame_with(ctx, cmd, target, frame, dumps, gutter);
        if recorded.is_err() && new_gutter {
            // Recorded into no submitted command buffer: no GPU use to wait for.
            if let Some(g) = self.gutter_tiles.pop() {
                g.destroy(ctx);
            }
        }
        recorded
    }

    /// Records the frame; `gutter_index`: the gutter tiles it dilates over (where it dilates).
    fn record_frame_with(
        &mut self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        target: &FrameTarget,
        frame: u64,
        dumps: &[(String, Image)],
        gutter_index: Option<usize>,
    ) -> Result<RecordedFrame, RenderError> {
        let started = Instant::now();
        target.check(ctx)?;
        let seams = self.state.scene.render.seams;
        let with_display = self.display.is_some();
        let screen = self.state.scene.render.method == RenderMethod::Screen;
        let key = PipelineKey {
            seams,
            tsm_format: self.tsm_format(),
            target_format: target.format,
            with_display,
            final_variant: self.final_variant(),
            accumulate: self.accumulate.then_some(AccumulateKey {
                tsm: self.state.scene.render.tsm,
                folded: self.fold_accumulate,
            }),
        };
        let pipelines = &mut self.res.pipelines;
        if pipelines.for_frame(&key).is_none() {
            target.check_device_support(ctx)?;
            pipelines.ensure_for(ctx, &key)?;
        }
        let lights = self.state.scene.lights.len() as u32;
        if screen {
            pipelines.screen.ensure(ctx, target.format, lights)?;
        }
        if self.raster_floor
            && !self
                .raster_floor_pipelines
                .iter()
                .any(|(f, _)| *f == target.format)
        {
            let p = crate::bench::raster_floor_pipeline(ctx, target.format)?;
            self.raster_floor_pipelines.push((target.format, p));
        }
        let slot_index = self.slots.claim(ctx, frame)?;
        let completed = self.slots.completed();
        let gutter = gutter_index.map(|i| {
            let list = self.gutter_tiles[i].frame_lists(completed);
            FrameGutter {
                list,
                tiles: &self.gutter_tiles[i],
            }
        });

        let state = &self.state;
        let slot = self.slots.get_mut(slot_index);
        slot.write(
            &state.uniforms(target.extent),
            &screen_uniforms(state, target.extent),
            &state.mesh,
            state.mesh_generation,
        );
        let res = &self.res;
        let pipelines = res.pipelines.for_frame(&key).ok_or_else(|| {
            RenderError::Unsupported(format!(
                "no pipelines for seams = {seams} and a {:?} target",
                target.format
            ))
        })?;
        slot.begin_frame(ctx, cmd)?;
        let inputs = FrameInputs {
            pipelines,
            textures: &res.textures,
            linear: res.linear.raw,
            nearest: res.nearest.raw,
            uniforms: &slot.uniforms,
            vertices: &slot.vertices,
            indices: &res.indices,
            index_count: res.index_count,
            gutter,
            accumulate: self.accumulate,
            fold_accumulate: self.fold_accumulate,
            tiled_blur: self.tiled_blur,
            texture_shadows: self.texture_shadows,
        };
        let target_image = target.as_image();
        let mut rg = RenderGraph::new();
        rg.set_aliasing(self.aliasing);
        let display = self
            .display
            .as_ref()
            .map(|d| FrameDisplay::new(d, state, target));
        // A display (the viewer's tone-mapped view) applies to texture-space frames; a screen
        // frame writes its radiance straight into the target.
        let raster_floor = self
            .raster_floor_pipelines
            .iter()
            .find(|(f, _)| self.raster_floor && *f == target.format);
        match res.pipelines.screen.for_frame(target.format, lights) {
            _ if raster_floor.is_some() => {
                let (_, pipeline) = raster_floor.expect("checked");
                crate::bench::declare_raster_floor(
                    &mut rg,
                    inputs,
                    pipeline,
                    &target_image,
                    target,
                );
            }
            Some(pipelines) if screen => {
                let s = ScreenInputs {
                    pipelines,
                    uniforms: &slot.screen_uniforms,
                };
                screen::declare_frame(&mut rg, inputs, s, state, &target_image, target, dumps);
            }
            _ => declare_frame(
                &mut rg,
                inputs,
                state,
                &target_image,
                target,
                display.as_ref(),
                dumps,
            ),
        }
        // A compile error is a bug in declare_frame, not bad input.
        let compiled = rg.compile_cached(&mut self.cache)?;
        let graph_cache_hit = self.cache.last_was_hit();
        if !graph_cache_hit || self.last_graph.is_empty() {
            self.last_graph = compiled.to_string();
        }
        let plan = compiled.plan();
        self.graph_memory = GraphMemory {
            transient_bytes: plan.transient_image_bytes(),
            unaliased_transient_bytes: plan.unaliased_transient_image_bytes(),
            imported_bytes: plan.imported_image_bytes(),
        };
        execute(compiled, ctx, cmd, &mut slot.pool, Some(&mut slot.timer))?;
        let listed = gutter.map(|g| g.list);
        if let (Some(i), Some(listed)) = (gutter_index, listed) {
            // (The listing's export keeps its passes whatever else the graph culls.)
            self.gutter_tiles[i].recorded(frame, listed);
        }
        slot.end_frame(ctx, cmd);
        self.slots.recorded(slot_index, frame);
        Ok(RecordedFrame {
            frame,
            slot: slot_index,
            cpu_record_ms: started.elapsed().as_secs_f64() * 1e3,
            graph_cache_hit,
        })
    }
}

/// A sampler to destroy through [`or_destroy!`].
struct Sampled(Sampler);

impl Sampled {
    fn destroy(self, ctx: &Context) {
        ctx.destroy_sampler(self.0);
    }
}

fn check_environment_intensity(intensity: f32) -> Result<(), RenderError> {
    if !intensity.is_finite() {
        return Err(RenderError::NotFinite {
            what: format!("environment intensity = {intensity}"),
        });
    }
    if intensity < 0.0 {
        return Err(RenderError::OutOfRange {
            what: "environment intensity",
            value: intensity,
            range: ">= 0".into(),
        });
    }
    Ok(())
}

fn check_gaussians(material: &ResolvedMaterial) -> Result<(), RenderError> {
    if material.gaussians.len() > MAX_GAUSSIANS {
        return Err(RenderError::TooManyGaussians {
            count: material.gaussians.len(),
            max: MAX_GAUSSIANS,
        });
    }
    Ok(())
}

/// The screen method's block for a target of `extent` (written every frame, whichever the method:
/// it is small).
fn screen_uniforms(state: &FrameState, extent: vk::Extent2D) -> ScreenUniforms {
    let scene = &state.scene;
    ScreenKernel::new(&state.material.gaussians).uniforms(
        focal_length_px(scene.camera.fov_y_deg, extent.height),
        scene.render.tsm,
    )
}

/// The readback image: RGBA16F at the camera's size, created in `TRANSFER_SRC` (the state every
/// readback frame leaves it in, so even the second frame's graph comes from the cache).
fn output_image(ctx: &Context, camera: &Camera) -> Result<TrackedImage, RenderError> {
    Ok(TrackedImage::new(
        ctx,
        &ImageDesc::new(
            "final",
            camera.width,
            camera.height,
            RGBA16F,
            vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
        ),
    )?)
}

/// How the blur chain runs for `state`'s scene and material.
fn chain_settings(state: &FrameState) -> blur_chain::Settings<'_> {
    let r = &state.scene.render;
    blur_chain::Settings {
        n: r.irradiance_size,
        gaussians: &state.material.gaussians,
        stretch: r.stretch,
        seams: r.seams,
        mean_texels_per_mm: state.mean_texels_per_mm(),
        max_texels_per_mm: state.max_texels_per_mm(),
        reduced: r.reduced_blur,
        lean: r.lean_chain,
        tsm: r.tsm,
    }
}

/// Declares one frame: the passes of the paper in order (see the module docs), the target
/// imported in its initial state and exported in its final one (written by the final pass, or
/// with a display by the display pass), then the copies for `--dump-passes`.
fn declare_frame<'r>(
    rg: &mut RenderGraph<'r>,
    f: FrameInputs<'r>,
    state: &FrameState,
    target_image: &'r Image,
    target: &FrameTarget,
    display: Option<&FrameDisplay>,
    dumps: &'r [(String, Image)],
) {
    let scene = &state.scene;
    let r = &scene.render;
    let n = r.irradiance_size;

    let tsm = shadow::declare(rg, f, scene.lights.len(), r.shadow_size);
    let lit = irradiance::declare(rg, f, n, &tsm);
    let (irradiance, visibility) = match f.gutter {
        Some(gutter) if r.seams => seams::declare(rg, f, gutter, lit.irradiance, lit.visibility),
        _ => (lit.irradiance, lit.visibility),
    };
    let pipelines = f.pipelines.accumulate.filter(|_| f.accumulate);
    let mut acc = pipelines.map(|pipelines| Accumulator {
        pipelines,
        n,
        gaussians: &state.material.gaussians,
        stretch0: lit.stretch,
        tsm_term: lit.tsm_term,
        accumulated: None,
    });
    let settings = chain_settings(state);
    let chain = blur_chain::declare(rg, f, &settings, irradiance, lit.stretch, acc.as_mut());

    // The intermediates by the names `--dump-passes` writes them under.
    let mut named: Vec<(String, Handle<GraphImage>)> = Vec::new();
    named.extend(tsm.iter().enumerate().map(|(i, h)| (format!("tsm{i}"), *h)));
    named.push(("stretch".into(), lit.stretch));
    named.push(("irradiance".into(), irradiance));
    named.push(("tsm_term".into(), lit.tsm_term));
    named.push(("shadow_visibility".into(), visibility));
    named.extend(chain.named());

    let mut out = rg.import_image(target_image, target.initial);
    let accumulated = acc.and_then(|a| a.accumulated);
    let final_inputs = final_pass::Inputs {
        chain: &chain.textures,
        tsm: &tsm,
        visibility: f.texture_shadows.then_some(visibility),
        tsm_term: lit.tsm_term,
        stretch: &chain.stretch,
        accumulated,
    };
    let size = (target.extent.width, target.extent.height);
    match display {
        None => final_pass::declare(rg, f, &final_inputs, &mut out, size, target.clear),
        Some(d) => {
            // The final image as a transient; when another image is shown, nothing reads it
            // and the graph culls the final pass.
            let info = ImageInfo::new("radiance", size.0, size.1, RGBA16F);
            let mut radiance = rg.create_image(info);
            final_pass::declare(rg, f, &final_inputs, &mut radiance, size, Some([0.0; 4]));
            let shown = named.iter().find(|(name, _)| *name == d.source);
            let (source, plan) = match shown {
                Some((name, h)) => (*h, d.plan_for(Some(name))),
                None => (radiance, d.plan_for(None)),
            };
            display::declare(rg, f, source, &mut out, plan);
        }
    }
    rg.export_image(out, target.final_state);
    // `accumulated` is dumped but not a display source (an RGBA32F image: the display's
    // plans sample RGBA16F or the TSM formats).
    named.extend(accumulated.map(|h| ("accumulated".to_string(), h)));
    dump::declare(rg, dumps, &named);
}
