//! The texture-space diffusion renderer (d'Eon, Luebke & Enderton 2007; GPU Gems 3 ch. 14), one frame
//! as a render graph. Each pass of the paper has its own file in [`crate::passes`]; a frame is:
//!
//! 1. [`shadow`]: `tsm{i}`, a shadow / translucent shadow map per light;
//! 2. [`stretch`]: texels per mm along U and V (every frame, so it follows a deforming mesh);
//! 3. [`irradiance`]: lights with shadows, environment, normal map, rho_dt, albedo^mix; the TSM term;
//! 4. [`seams`] (seams on): `dilate` the irradiance into the empty texels around the UV islands;
//! 5. [`blur_chain`]: `stretch_blur_u/v`, then per Gaussian after the first `blur{i}_u/v`;
//! 6. [`final_pass`]: weighted sum, TSM transmission, albedo^(1-mix), specular; linear radiance.
//!
//! Every barrier comes from `skin_graph`; images are transients pooled across frames, except the
//! output (owned here) and, when asked, copies of each intermediate for `--dump-passes` ([`dump`]).

use std::time::Instant;

use glam::{Mat4, Vec3};
use skin_graph::{
    execute, GraphCache, Handle, Image as GraphImage, ImageState, RenderGraph, TransientPool,
};
use skin_shaders::interface::{FrameUniforms, LightUniform, Pod, MAX_GAUSSIANS, MAX_LIGHTS};
use skin_vk::{
    vk, Buffer, BufferDesc, Context, GpuTimer, Image, ImageDesc, MemoryLocation, Sampler,
    SamplerDesc,
};

use crate::environment::{sh9_constant, sh9_from_exr, Sh9};
use crate::harness::TrackedImage;
use crate::material::ResolvedMaterial;
use crate::material_textures::{TextureTexels, Textures};
use crate::mesh::{Mesh, Vertex};
use crate::passes::{
    blur_chain, dump, final_pass, irradiance, seams, shadow, stretch, FrameInputs, Pipelines,
    RGBA16F,
};
use crate::scene::{EnvironmentSource, Light, Scene};

/// Fresnel reflectance at normal incidence for skin, eta = 1.4 (REFERENCE.md s. 3).
const SKIN_F0: f32 = 0.028;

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

/// Per-frame options.
#[derive(Clone, Copy, Debug, Default)]
pub struct FrameOptions {
    /// Read the final image back into [`FrameOutput::image`].
    pub readback: bool,
    /// Copy out every intermediate ([`FrameOutput::dumps`]).
    pub dump_passes: bool,
}

/// The skin renderer for one scene.
pub struct Renderer {
    scene: Scene,
    material: ResolvedMaterial,
    base_mesh: Mesh,
    res: Resources,
    pool: TransientPool,
    cache: GraphCache,
    timer: GpuTimer,
    last_graph: String,
    mean_texels_per_mm: f32,
    /// The environment radiance as order-2 SH (constant or projected from the equirect map).
    environment_sh: Sh9,
}

impl Renderer {
    /// Loads the scene's mesh, material and textures and builds the pipelines.
    pub fn new(ctx: &Context, scene: &Scene) -> Result<Renderer, RenderError> {
        if scene.lights.len() > MAX_LIGHTS {
            return Err(RenderError::Unsupported(format!(
                "{}: {} lights; at most {MAX_LIGHTS} are supported",
                scene.label,
                scene.lights.len()
            )));
        }
        let material = scene.resolve_material()?;
        if material.gaussians.len() > MAX_GAUSSIANS {
            return Err(RenderError::Unsupported(format!(
                "{}: {} Gaussians; the blur chain supports at most {MAX_GAUSSIANS}",
                scene.label,
                material.gaussians.len()
            )));
        }
        let k = scene.environment.intensity;
        let environment_sh = match &scene.environment.source {
            EnvironmentSource::Constant(c) => sh9_constant(c.map(|v| v * k)),
            EnvironmentSource::Map(path) => sh9_from_exr(path, k)?,
        };
        let base_mesh = scene.mesh.build()?;
        let mesh = scene.mesh_for_frame(&base_mesh, 0)?;
        // Everything that reads user files runs before any device object exists, so a bad file
        // returns its error without leaking pipelines or images.
        let texels = TextureTexels::load(&material)?;
        let res = Resources::new(ctx, scene, &texels, &mesh)?;
        let mean_texels_per_mm = mean_texels_per_mm(&mesh, scene.render.irradiance_size);
        Ok(Renderer {
            scene: scene.clone(),
            material,
            base_mesh,
            res,
            pool: TransientPool::new(),
            cache: GraphCache::new(),
            timer: GpuTimer::new(ctx, 64)?,
            last_graph: String::new(),
            mean_texels_per_mm,
            environment_sh,
        })
    }

    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    pub fn material(&self) -> &ResolvedMaterial {
        &self.material
    }

    /// Texel density of the irradiance texture averaged over the mesh (used when stretch is off).
    pub fn mean_texels_per_mm(&self) -> f32 {
        self.mean_texels_per_mm
    }

    /// Text dump of the last compiled frame graph (passes, resources, barriers).
    pub fn graph_dump(&self) -> &str {
        &self.last_graph
    }

    /// Renders animation frame `frame` and waits for it.
    pub fn render(
        &mut self,
        ctx: &Context,
        frame: u32,
        options: FrameOptions,
    ) -> Result<FrameOutput, RenderError> {
        if self.scene.animation.is_some() {
            let mesh = self.scene.mesh_for_frame(&self.base_mesh, frame)?;
            write_vertices(&mut self.res.vertices, &mesh);
        }
        let uniforms = self.uniforms();
        self.res
            .uniforms
            .mapped_slice_mut()
            .expect("uniform buffer is host-visible")
            .copy_from_slice(uniforms.as_bytes());

        let dump_targets = if options.dump_passes {
            let layout = dump::Layout {
                lights: self.scene.lights.len(),
                shadow_size: self.scene.render.shadow_size,
                irradiance_size: self.scene.render.irradiance_size,
                gaussians: self.material.gaussians.len(),
            };
            dump::create_targets(ctx, &layout)?
        } else {
            Vec::new()
        };

        let started = Instant::now();
        let mut rg = RenderGraph::new();
        self.res.declare_frame(
            &mut rg,
            &self.scene,
            &self.material,
            self.mean_texels_per_mm,
            &dump_targets,
        );
        // A compile error is a bug in declare_frame, not bad input; the context's finish() then also
        // reports the dump copies as leaked.
        let compiled = rg.compile_cached(&mut self.cache)?;
        let graph_cache_hit = self.cache.last_was_hit();
        if !graph_cache_hit || self.last_graph.is_empty() {
            self.last_graph = compiled.to_string();
        }
        let (pool, timer) = (&mut self.pool, &mut self.timer);
        let mut cpu_record_ms = 0.0;
        let mut submitted = Instant::now();
        let result = ctx.submit_and_wait(|cmd| {
            timer.reset(ctx, cmd);
            let r = execute(compiled, ctx, cmd, pool, Some(timer));
            cpu_record_ms = started.elapsed().as_secs_f64() * 1e3;
            submitted = Instant::now();
            r
        });
        let submit_wait_ms = submitted.elapsed().as_secs_f64() * 1e3;
        let outcome: Result<(), RenderError> = match result {
            Ok(Ok(())) => Ok(()),
            Ok(Err(e)) => Err(e.into()),
            Err(e) => Err(e.into()),
        };
        let mut out = FrameOutput {
            width: self.res.output.width(),
            height: self.res.output.height(),
            cpu_record_ms,
            submit_wait_ms,
            graph_cache_hit,
            ..Default::default()
        };
        // Read the dump copies back if the frame ran, and destroy them either way.
        let mut read_error = None;
        for (name, image) in dump_targets {
            if outcome.is_ok() && read_error.is_none() {
                match ctx.read_image_rgba_f32(&image, ImageState::TRANSFER_SRC) {
                    Ok(data) => out
                        .dumps
                        .push((name, image.desc.width, image.desc.height, data)),
                    Err(e) => read_error = Some(e),
                }
            }
            ctx.destroy_image(image);
        }
        outcome?;
        if let Some(e) = read_error {
            return Err(e.into());
        }
        out.pass_ms = self.timer.resolve(ctx)?;
        if options.readback || options.dump_passes {
            out.image = self.res.output.read(ctx)?;
            if options.dump_passes {
                out.dumps
                    .push(("final".into(), out.width, out.height, out.image.clone()));
            }
        }
        Ok(out)
    }

    /// Destroys every device object the renderer made.
    pub fn destroy(self, ctx: &Context) {
        self.pool.destroy(ctx);
        self.timer.destroy(ctx);
        self.res.destroy(ctx);
    }

    /// The frame's uniform block (frame.glsl).
    fn uniforms(&self) -> FrameUniforms {
        let scene = &self.scene;
        let bounds = self.base_mesh.bounds();
        let centre = Vec3::from(bounds.center());
        let radius = bounds.radius().max(1e-3);
        let cam = &scene.camera;
        let dist = (Vec3::from(cam.position) - centre).length();
        let near = (dist - radius * 1.05).max(dist * 1e-3).max(0.1);
        let far = dist + radius * 1.05;
        let view_proj = cam.proj(near, far) * cam.view();

        let mut u = FrameUniforms {
            view_proj: view_proj.to_cols_array_2d(),
            camera_pos: [cam.position[0], cam.position[1], cam.position[2], 1.0],
            ..Default::default()
        };
        let mean = self.environment_sh[0].map(|c| c * 0.282_094_8); // L_00 Y_00
        u.environment = [mean[0], mean[1], mean[2], 0.0];
        for (slot, c) in u.environment_sh.iter_mut().zip(&self.environment_sh) {
            *slot = [c[0], c[1], c[2], 0.0];
        }
        let m = &self.material;
        u.material = [m.rho_s, m.roughness, m.mix, SKIN_F0];
        let r = &scene.render;
        let on = |b: bool| if b { 1.0 } else { 0.0 };
        u.flags = [on(r.tsm), on(r.stretch), on(r.specular), on(r.seams)];
        u.counts = [
            scene.lights.len() as f32,
            m.gaussians.len() as f32,
            r.irradiance_size as f32,
            self.mean_texels_per_mm,
        ];
        for (slot, (v, w)) in u.gaussians.iter_mut().zip(&m.gaussians) {
            *slot = [*v, w[0], w[1], w[2]];
        }
        for (slot, light) in u.lights.iter_mut().zip(&scene.lights) {
            *slot = light_uniform(light, centre, radius, r.shadow_size);
        }
        u
    }
}

/// A light's uniforms and its shadow camera, framing the mesh's bounding sphere.
fn light_uniform(light: &Light, centre: Vec3, radius: f32, shadow_size: u32) -> LightUniform {
    let pick_up = |dir: Vec3| {
        if dir.normalize().y.abs() > 0.99 {
            Vec3::Z
        } else {
            Vec3::Y
        }
    };
    let (position_kind, radiance, view_proj, texel_mm) = match light {
        Light::Point {
            position,
            intensity,
        } => {
            let p = Vec3::from(*position);
            let d = (p - centre).length().max(radius * 1.01);
            let half_angle = (radius / d).clamp(1e-3, 0.99).asin() * 1.05;
            let view = Mat4::look_at_rh(p, centre, pick_up(centre - p));
            let proj = Mat4::perspective_rh(
                2.0 * half_angle,
                1.0,
                (d - radius * 1.05).max(d * 1e-3),
                d + radius * 1.05,
            );
            let texel_mm = 2.0 * d * half_angle.tan() / shadow_size as f32;
            ([p.x, p.y, p.z, 0.0], *intensity, proj * view, texel_mm)
        }
        Light::Directional {
            direction,
            irradiance,
        } => {
            let travel = Vec3::from(*direction).normalize();
            let to_light = -travel;
            let eye = centre + to_light * (2.0 * radius);
            let view = Mat4::look_at_rh(eye, centre, pick_up(travel));
            let r = radius * 1.05;
            let proj = Mat4::orthographic_rh(-r, r, -r, r, 0.0, 4.0 * radius);
            (
                [to_light.x, to_light.y, to_light.z, 1.0],
                *irradiance,
                proj * view,
                2.0 * r / shadow_size as f32,
            )
        }
    };
    LightUniform {
        position_kind,
        radiance: [radiance[0], radiance[1], radiance[2], 0.0],
        view_proj: view_proj.to_cols_array_2d(),
        // Bias: a couple of shadow-map texels plus a fixed 0.25 mm against acne on curved skin; the
        // shader also offsets the lookup along the normal by 1.5 texels (w).
        shadow: [
            2.0 * texel_mm + 0.25,
            1.0,
            1.0 / shadow_size as f32,
            texel_mm,
        ],
    }
}

/// Irradiance texels per mm of surface, averaged: size * sqrt(UV area / surface area).
fn mean_texels_per_mm(mesh: &Mesh, size: u32) -> f32 {
    let uv_area: f64 = mesh
        .indices
        .chunks_exact(3)
        .map(|t| {
            let [a, b, c] =
                [0, 1, 2].map(|k| glam::DVec2::from(mesh.uvs[t[k] as usize].map(f64::from)));
            0.5 * (b - a).perp_dot(c - a).abs()
        })
        .sum();
    let area = mesh.surface_area().max(1e-12);
    (size as f64 * (uv_area / area).sqrt()) as f32
}

fn write_vertices(buffer: &mut Buffer, mesh: &Mesh) {
    let bytes = Vertex::slice_as_bytes(&mesh.vertices());
    let mapped = buffer
        .mapped_slice_mut()
        .expect("vertex buffer is host-visible");
    mapped[..bytes.len()].copy_from_slice(&bytes);
}

/// Device objects that stay fixed while a frame is recorded (the graph's closures borrow them).
struct Resources {
    pipelines: Pipelines,
    linear: Sampler,
    nearest: Sampler,
    textures: Textures,
    vertices: Buffer,
    indices: Buffer,
    index_count: u32,
    uniforms: Buffer,
    output: TrackedImage,
}

impl Resources {
    fn new(
        ctx: &Context,
        scene: &Scene,
        texels: &TextureTexels,
        mesh: &Mesh,
    ) -> Result<Resources, RenderError> {
        let pipelines = Pipelines::new(ctx, scene.render.seams)?;
        let sampler = |name: &str, filter| SamplerDesc {
            name: name.into(),
            filter,
            address_mode: vk::SamplerAddressMode::CLAMP_TO_EDGE,
            compare: None,
        };
        let linear = ctx.create_sampler(&sampler("linear-clamp", vk::Filter::LINEAR))?;
        let nearest = ctx.create_sampler(&sampler("nearest-clamp", vk::Filter::NEAREST))?;
        let textures = Textures::new(ctx, texels)?;

        let mut vertices = ctx.create_buffer(&BufferDesc {
            name: "vertices".into(),
            size: (mesh.positions.len() * std::mem::size_of::<Vertex>()) as u64,
            usage: vk::BufferUsageFlags::VERTEX_BUFFER,
            location: MemoryLocation::CpuToGpu,
        })?;
        write_vertices(&mut vertices, mesh);
        let index_bytes: Vec<u8> = mesh.indices.iter().flat_map(|i| i.to_le_bytes()).collect();
        let indices =
            ctx.upload_buffer("indices", vk::BufferUsageFlags::INDEX_BUFFER, &index_bytes)?;
        let uniforms = ctx.create_buffer(&BufferDesc {
            name: "frame-uniforms".into(),
            size: std::mem::size_of::<FrameUniforms>() as u64,
            usage: vk::BufferUsageFlags::UNIFORM_BUFFER,
            location: MemoryLocation::CpuToGpu,
        })?;
        // Tracked: created in TRANSFER_SRC, the state every frame leaves it in, so even the second
        // frame's graph matches the first and comes from the cache.
        let output = TrackedImage::new(
            ctx,
            &ImageDesc::new(
                "final",
                scene.camera.width,
                scene.camera.height,
                RGBA16F,
                vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
            ),
        )?;
        Ok(Resources {
            pipelines,
            linear,
            nearest,
            textures,
            vertices,
            indices,
            index_count: mesh.indices.len() as u32,
            uniforms,
            output,
        })
    }

    fn destroy(self, ctx: &Context) {
        self.pipelines.destroy(ctx);
        ctx.destroy_sampler(self.linear);
        ctx.destroy_sampler(self.nearest);
        self.textures.destroy(ctx);
        self.output.destroy(ctx);
        for buffer in [self.vertices, self.indices, self.uniforms] {
            ctx.destroy_buffer(buffer);
        }
    }

    /// What the passes read besides graph resources.
    fn inputs(&self) -> FrameInputs<'_> {
        FrameInputs {
            pipelines: &self.pipelines,
            textures: &self.textures,
            linear: self.linear.raw,
            nearest: self.nearest.raw,
            uniforms: &self.uniforms,
            vertices: &self.vertices,
            indices: &self.indices,
            index_count: self.index_count,
        }
    }

    /// Declares one frame: the passes of the paper in order (see the module docs), then the
    /// copies for `--dump-passes`.
    fn declare_frame<'r>(
        &'r self,
        rg: &mut RenderGraph<'r>,
        scene: &Scene,
        material: &ResolvedMaterial,
        mean_texels_per_mm: f32,
        dumps: &'r [(String, Image)],
    ) {
        let f = self.inputs();
        let r = &scene.render;
        let n = r.irradiance_size;

        let tsm = shadow::declare(rg, f, scene.lights.len(), r.shadow_size);
        let stretch_map = stretch::declare(rg, f, n);
        let lit = irradiance::declare(rg, f, n, &tsm);
        let irradiance = if r.seams {
            seams::declare(rg, f, n, lit.irradiance)
        } else {
            lit.irradiance
        };
        let chain_settings = blur_chain::Settings {
            n,
            gaussians: &material.gaussians,
            stretch: r.stretch,
            seams: r.seams,
            mean_texels_per_mm,
        };
        let chain = blur_chain::declare(rg, f, &chain_settings, irradiance, stretch_map);
        let mut target = self.output.import(rg);
        let final_inputs = final_pass::Inputs {
            chain: &chain.textures,
            tsm: &tsm,
            tsm_term: lit.tsm_term,
            stretch: chain.stretch,
        };
        let size = (self.output.width(), self.output.height());
        let pipeline = &self.pipelines.final_;
        final_pass::declare(rg, f, pipeline, &final_inputs, &mut target, size);
        self.output.export(rg, target);

        // The intermediates by the names `--dump-passes` writes them under.
        let mut named: Vec<(String, Handle<GraphImage>)> = Vec::new();
        named.extend(tsm.iter().enumerate().map(|(i, h)| (format!("tsm{i}"), *h)));
        named.push(("stretch".into(), stretch_map));
        named.push(("irradiance".into(), irradiance));
        named.push(("tsm_term".into(), lit.tsm_term));
        named.extend(
            chain
                .textures
                .iter()
                .enumerate()
                .skip(1)
                .map(|(i, h)| (format!("blur{i}"), *h)),
        );
        dump::declare(rg, dumps, &named);
    }
}
