//! The texture-space diffusion renderer (d'Eon, Luebke & Enderton 2007; GPU Gems 3 ch. 14), one frame
//! as a render graph:
//!
//! 1. `tsm{i}`: shadow / translucent shadow map per light (depth + (u, v, distance) of the light-facing
//!    surface);
//! 2. `stretch`: texels per mm along U and V, from derivatives in texture space (every frame);
//! 3. `irradiance`: lights with shadows, environment, normal map, rho_dt, albedo^mix; also the TSM term;
//! 4. `dilate` (seams on): fill empty texels next to the UV islands;
//! 5. `stretch_blur_u/v`, then for each Gaussian after the first `blur{i}_u` and `blur{i}_v` with
//!    variance v_i - v_(i-1), stretch-corrected;
//! 6. `final`: weighted sum, TSM transmission, albedo^(1-mix), specular; linear radiance.
//!
//! Every barrier comes from `skin_graph`; images are transients pooled across frames, except the
//! output (owned here) and, when asked, copies of each intermediate for `--dump-passes`.

use std::time::Instant;

use glam::{Mat4, Vec3};
use skin_graph::{
    execute, ColorLoad, DepthLoad, GraphCache, Handle, Image as GraphImage, ImageInfo, ImageRead,
    ImageState, ImageWrite, RenderGraph, TransientPool,
};
use skin_shaders::interface::{
    self as si, BlurPush, FrameUniforms, LightUniform, Pod, ShadowPush, MAX_GAUSSIANS, MAX_LIGHTS,
};
use skin_vk::{
    vk, Buffer, BufferDesc, Context, GpuTimer, Image, ImageDesc, MemoryLocation, Pipeline, Sampler,
    SamplerDesc,
};

use crate::environment::{sh9_constant, sh9_from_exr, Sh9};
use crate::harness::{self, Descriptor, GraphicsTargets, TrackedImage};
use crate::material::{AlbedoSource, ResolvedMaterial};
use crate::mesh::{Mesh, Vertex};
use crate::scene::{EnvironmentSource, Light, Scene};

const RGBA16F: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
const RGBA32F: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
const DEPTH: vk::Format = vk::Format::D32_SFLOAT;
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

struct Pipelines {
    shadow: Pipeline,
    stretch: Pipeline,
    irradiance: Pipeline,
    blur: Pipeline,
    dilate: Pipeline,
    final_: Pipeline,
}

/// Device objects that stay fixed while a frame is recorded (the graph's closures borrow them).
struct Resources {
    pipelines: Pipelines,
    linear: Sampler,
    nearest: Sampler,
    albedo: Image,
    normal: Image,
    specular: Image,
    beckmann: Image,
    rho_dt: Image,
    /// 1x1 zero texture for unused array slots (no light, fewer Gaussians).
    black: Image,
    vertices: Buffer,
    indices: Buffer,
    index_count: u32,
    uniforms: Buffer,
    output: TrackedImage,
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
        let res = Resources::new(ctx, scene, &material, &mesh)?;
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
            self.res
                .create_dump_targets(ctx, &self.scene, &self.material)?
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
                match ctx.read_image_rgba_f32(&image, ImageState::TRANSFER_SRC.into()) {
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

/// A colour/normal/specular map with a full mip chain (the final pass minifies them).
fn texture_from_rgba8(
    ctx: &Context,
    name: &str,
    tex: &skin_io::Texture,
) -> Result<Image, RenderError> {
    let format = if tex.srgb {
        vk::Format::R8G8B8A8_SRGB
    } else {
        vk::Format::R8G8B8A8_UNORM
    };
    let mut desc = ImageDesc::new(
        name,
        tex.width,
        tex.height,
        format,
        vk::ImageUsageFlags::SAMPLED,
    );
    desc.mip_levels = 32 - tex.width.max(tex.height).leading_zeros();
    Ok(ctx.upload_image(&desc, &tex.rgba8)?)
}

fn constant_texture(ctx: &Context, name: &str, rgba: [f32; 4]) -> Result<Image, RenderError> {
    let bytes: Vec<u8> = rgba.iter().flat_map(|c| c.to_le_bytes()).collect();
    Ok(ctx.upload_image(
        &ImageDesc::new(name, 1, 1, RGBA32F, vk::ImageUsageFlags::SAMPLED),
        &bytes,
    )?)
}

fn table_texture(
    ctx: &Context,
    name: &str,
    table: &crate::tables::Table2D,
) -> Result<Image, RenderError> {
    let desc = ImageDesc::new(
        name,
        table.width,
        table.height,
        vk::Format::R32_SFLOAT,
        vk::ImageUsageFlags::SAMPLED,
    );
    Ok(ctx.upload_image(&desc, &table.to_bytes())?)
}

impl Resources {
    fn new(
        ctx: &Context,
        scene: &Scene,
        material: &ResolvedMaterial,
        mesh: &Mesh,
    ) -> Result<Resources, RenderError> {
        // Everything that reads user files runs before any device object exists, so a bad file
        // returns its error without leaking pipelines or images.
        enum AlbedoTexels {
            Constant([f32; 3]),
            Map(skin_io::Texture),
        }
        let albedo_texels = match &material.albedo {
            AlbedoSource::Constant(c) => AlbedoTexels::Constant(*c),
            AlbedoSource::Map(path) => AlbedoTexels::Map(skin_io::load_texture_rgba8(path, true)?),
            AlbedoSource::ProceduralSkin => {
                AlbedoTexels::Map(crate::material::procedural_skin_albedo(1024)?)
            }
        };
        let load_linear = |path: &Option<std::path::PathBuf>| {
            path.as_ref()
                .map(|p| skin_io::load_texture_rgba8(p, false))
                .transpose()
        };
        let normal_texels = load_linear(&material.normal_map)?;
        let specular_texels = load_linear(&material.specular_map)?;
        let beckmann_table = crate::tables::beckmann_table(128)?;
        let rho_dt_table = crate::tables::rho_dt_table(32)?;

        // UV-space passes: no culling (islands may be mirrored), conservative raster with seams on.
        let uv = |formats: &[vk::Format]| GraphicsTargets {
            conservative_raster: scene.render.seams,
            ..GraphicsTargets::color(formats)
        };
        let camera = |formats: &[vk::Format]| GraphicsTargets::color(formats).with_depth(DEPTH);
        let pipelines = Pipelines {
            shadow: harness::graphics_pipeline(ctx, &si::SHADOW, &camera(&[RGBA32F]))?,
            stretch: harness::graphics_pipeline(ctx, &si::STRETCH, &uv(&[RGBA16F]))?,
            irradiance: harness::graphics_pipeline(ctx, &si::IRRADIANCE, &uv(&[RGBA16F, RGBA16F]))?,
            blur: harness::compute_pipeline(ctx, &si::BLUR)?,
            dilate: harness::compute_pipeline(ctx, &si::DILATE)?,
            final_: harness::graphics_pipeline(ctx, &si::FINAL, &camera(&[RGBA16F]))?,
        };
        let sampler = |name: &str, filter| SamplerDesc {
            name: name.into(),
            filter,
            address_mode: vk::SamplerAddressMode::CLAMP_TO_EDGE,
            compare: None,
        };
        let linear = ctx.create_sampler(&sampler("linear-clamp", vk::Filter::LINEAR))?;
        let nearest = ctx.create_sampler(&sampler("nearest-clamp", vk::Filter::NEAREST))?;

        let albedo = match &albedo_texels {
            AlbedoTexels::Map(t) => texture_from_rgba8(ctx, "albedo", t)?,
            AlbedoTexels::Constant(c) => constant_texture(ctx, "albedo", [c[0], c[1], c[2], 1.0])?,
        };
        let normal = match &normal_texels {
            Some(t) => texture_from_rgba8(ctx, "normal-map", t)?,
            None => constant_texture(ctx, "normal-map", [0.5, 0.5, 1.0, 1.0])?,
        };
        let specular = match &specular_texels {
            Some(t) => texture_from_rgba8(ctx, "specular-map", t)?,
            None => constant_texture(ctx, "specular-map", [1.0; 4])?,
        };
        let beckmann = table_texture(ctx, "beckmann", &beckmann_table)?;
        let rho_dt = table_texture(ctx, "rho_dt", &rho_dt_table)?;
        let black = constant_texture(ctx, "black", [0.0; 4])?;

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
            albedo,
            normal,
            specular,
            beckmann,
            rho_dt,
            black,
            vertices,
            indices,
            index_count: mesh.indices.len() as u32,
            uniforms,
            output,
        })
    }

    fn destroy(self, ctx: &Context) {
        let p = self.pipelines;
        for pipeline in [
            p.shadow,
            p.stretch,
            p.irradiance,
            p.blur,
            p.dilate,
            p.final_,
        ] {
            ctx.destroy_pipeline(pipeline);
        }
        ctx.destroy_sampler(self.linear);
        ctx.destroy_sampler(self.nearest);
        for image in [
            self.albedo,
            self.normal,
            self.specular,
            self.beckmann,
            self.rho_dt,
            self.black,
        ] {
            ctx.destroy_image(image);
        }
        self.output.destroy(ctx);
        for buffer in [self.vertices, self.indices, self.uniforms] {
            ctx.destroy_buffer(buffer);
        }
    }

    fn draw_mesh(&self, ctx: &Context, cmd: vk::CommandBuffer) {
        harness::draw_indexed(ctx, cmd, &self.vertices, &self.indices, self.index_count);
    }

    /// Images that receive a copy of each intermediate, in the order [`Self::declare_frame`] fills them.
    fn create_dump_targets(
        &self,
        ctx: &Context,
        scene: &Scene,
        material: &ResolvedMaterial,
    ) -> Result<Vec<(String, Image)>, RenderError> {
        let n = scene.render.irradiance_size;
        let s = scene.render.shadow_size;
        let mut names: Vec<(String, u32, vk::Format)> = Vec::new();
        for i in 0..scene.lights.len() {
            names.push((format!("tsm{i}"), s, RGBA32F));
        }
        names.push(("stretch".into(), n, RGBA16F));
        names.push(("irradiance".into(), n, RGBA16F));
        names.push(("tsm_term".into(), n, RGBA16F));
        for i in 1..material.gaussians.len() {
            names.push((format!("blur{i}"), n, RGBA16F));
        }
        let usage = vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::TRANSFER_SRC;
        let mut out = Vec::new();
        for (name, size, format) in names {
            match ctx.create_image(&ImageDesc::new(
                format!("dump {name}"),
                size,
                size,
                format,
                usage,
            )) {
                Ok(image) => out.push((name, image)),
                Err(e) => {
                    for (_, image) in out {
                        ctx.destroy_image(image);
                    }
                    return Err(e.into());
                }
            }
        }
        Ok(out)
    }

    /// Declares one frame's passes (see the module docs).
    #[allow(clippy::too_many_arguments)]
    fn declare_frame<'r>(
        &'r self,
        rg: &mut RenderGraph<'r>,
        scene: &Scene,
        material: &ResolvedMaterial,
        mean_tpm: f32,
        dumps: &'r [(String, Image)],
    ) {
        let n = scene.render.irradiance_size;
        let s = scene.render.shadow_size;
        let r = &scene.render;
        let mut dumped: Vec<(String, Handle<GraphImage>)> = Vec::new();

        // 1. Shadow / translucent shadow maps.
        let mut tsm = Vec::new();
        for i in 0..scene.lights.len() {
            let mut map = rg.create_image(ImageInfo::new(format!("tsm{i}"), s, s, RGBA32F));
            let mut depth = rg.create_image(ImageInfo::new(format!("tsm{i}_depth"), s, s, DEPTH));
            let mut pass = rg.add_pass(format!("tsm{i}"));
            pass.color_attachment(&mut map, ColorLoad::Clear([0.0; 4]))
                .depth_attachment(&mut depth, DepthLoad::Clear(1.0));
            pass.record(move |pc| {
                pc.begin_rendering();
                harness::bind(pc.ctx, pc.cmd, &self.pipelines.shadow);
                harness::push_descriptors(
                    pc.ctx,
                    pc.cmd,
                    &self.pipelines.shadow,
                    &[Descriptor::Uniform(&self.uniforms)],
                );
                harness::push_constants(
                    pc.ctx,
                    pc.cmd,
                    &self.pipelines.shadow,
                    &ShadowPush { light: i as u32 },
                );
                self.draw_mesh(pc.ctx, pc.cmd);
                pc.end_rendering();
            });
            tsm.push(map);
        }
        dumped.extend(tsm.iter().enumerate().map(|(i, h)| (format!("tsm{i}"), *h)));

        // 2. Stretch map.
        let mut stretch = rg.create_image(ImageInfo::new("stretch", n, n, RGBA16F));
        let mut pass = rg.add_pass("stretch");
        pass.color_attachment(&mut stretch, ColorLoad::Clear([0.0; 4]));
        pass.record(move |pc| {
            pc.begin_rendering();
            harness::bind(pc.ctx, pc.cmd, &self.pipelines.stretch);
            self.draw_mesh(pc.ctx, pc.cmd);
            pc.end_rendering();
        });
        dumped.push(("stretch".into(), stretch));

        // 3. Irradiance and the TSM term.
        let mut irradiance = rg.create_image(ImageInfo::new("irradiance", n, n, RGBA16F));
        let mut tsm_term = rg.create_image(ImageInfo::new("tsm_term", n, n, RGBA16F));
        let mut pass = rg.add_pass("irradiance");
        for map in &tsm {
            pass.read(map, ImageRead::SampledFragment);
        }
        pass.color_attachment(&mut irradiance, ColorLoad::Clear([0.0; 4]))
            .color_attachment(&mut tsm_term, ColorLoad::Clear([0.0; 4]));
        let tsm_handles = tsm.clone();
        pass.record(move |pc| {
            pc.begin_rendering();
            let tsm_views = self.padded_views(
                &tsm_handles
                    .iter()
                    .map(|h| pc.image(*h).view)
                    .collect::<Vec<_>>(),
                MAX_LIGHTS,
                self.nearest.raw,
            );
            harness::bind(pc.ctx, pc.cmd, &self.pipelines.irradiance);
            harness::push_descriptors(
                pc.ctx,
                pc.cmd,
                &self.pipelines.irradiance,
                &[
                    Descriptor::Uniform(&self.uniforms),
                    Descriptor::SampledArray(&tsm_views),
                    Descriptor::Sampled(self.albedo.view, self.linear.raw),
                    Descriptor::Sampled(self.normal.view, self.linear.raw),
                    Descriptor::Sampled(self.specular.view, self.linear.raw),
                    Descriptor::Sampled(self.rho_dt.view, self.linear.raw),
                ],
            );
            self.draw_mesh(pc.ctx, pc.cmd);
            pc.end_rendering();
        });

        // 4. Seams: dilate the irradiance into the empty texels around each UV island.
        if r.seams {
            let mut dilated = rg.create_image(ImageInfo::new("irradiance_dilated", n, n, RGBA16F));
            let mut pass = rg.add_pass("dilate");
            pass.read(&irradiance, ImageRead::SampledCompute)
                .write(&mut dilated, ImageWrite::StorageCompute);
            pass.record(move |pc| {
                let (src, dst) = (pc.image(irradiance).view, pc.image(dilated).view);
                harness::bind(pc.ctx, pc.cmd, &self.pipelines.dilate);
                harness::push_descriptors(
                    pc.ctx,
                    pc.cmd,
                    &self.pipelines.dilate,
                    &[
                        Descriptor::Sampled(src, self.nearest.raw),
                        Descriptor::Storage(dst),
                    ],
                );
                harness::dispatch_2d(pc.ctx, pc.cmd, n, n, 8);
            });
            irradiance = dilated;
        }
        dumped.push(("irradiance".into(), irradiance));
        dumped.push(("tsm_term".into(), tsm_term));

        // 5. Blur chain. The stretch map is blurred once (coverage-aware, at the second Gaussian's
        // width) and that blurred map corrects every blur pass.
        let coverage = if r.seams { si::BLUR_COVERAGE } else { 0 };
        let stretch_flags = if r.stretch { si::BLUR_USE_STRETCH } else { 0 } | coverage;
        let blur_pass = |rg: &mut RenderGraph<'r>,
                         name: String,
                         src: Handle<GraphImage>,
                         stretch: Option<Handle<GraphImage>>,
                         dst: &mut Handle<GraphImage>,
                         push: BlurPush| {
            let mut pass = rg.add_pass(name);
            pass.read(&src, ImageRead::SampledCompute);
            if let Some(st) = &stretch {
                pass.read(st, ImageRead::SampledCompute);
            }
            pass.write(dst, ImageWrite::StorageCompute);
            let dst = *dst;
            pass.record(move |pc| {
                let st_view = stretch.map_or(self.black.view, |h| pc.image(h).view);
                harness::bind(pc.ctx, pc.cmd, &self.pipelines.blur);
                harness::push_descriptors(
                    pc.ctx,
                    pc.cmd,
                    &self.pipelines.blur,
                    &[
                        Descriptor::Sampled(pc.image(src).view, self.linear.raw),
                        Descriptor::Sampled(st_view, self.linear.raw),
                        Descriptor::Storage(pc.image(dst).view),
                    ],
                );
                harness::push_constants(pc.ctx, pc.cmd, &self.pipelines.blur, &push);
                harness::dispatch_2d(pc.ctx, pc.cmd, n, n, 8);
            });
        };
        let axis = |d: usize| if d == 0 { [1.0, 0.0] } else { [0.0, 1.0] };
        let mut blurred_stretch = stretch;
        if r.stretch && material.gaussians.len() > 1 {
            let sigma = (material.gaussians[1].0 - material.gaussians[0].0)
                .max(0.0)
                .sqrt();
            let mut tmp = rg.create_image(ImageInfo::new("stretch_tmp", n, n, RGBA16F));
            let mut out = rg.create_image(ImageInfo::new("stretch_blurred", n, n, RGBA16F));
            let push = |d| BlurPush {
                direction: axis(d),
                sigma_mm: sigma,
                texels_per_mm: mean_tpm,
                flags: coverage,
            };
            blur_pass(
                rg,
                "stretch_blur_u".into(),
                stretch,
                None,
                &mut tmp,
                push(0),
            );
            blur_pass(rg, "stretch_blur_v".into(), tmp, None, &mut out, push(1));
            blurred_stretch = out;
        }
        let mut chain = vec![irradiance];
        let mut prev = irradiance;
        for (i, pair) in material.gaussians.windows(2).enumerate() {
            let sigma = (pair[1].0 - pair[0].0).max(0.0).sqrt();
            let mut tmp =
                rg.create_image(ImageInfo::new(format!("blur{}_tmp", i + 1), n, n, RGBA16F));
            let mut out = rg.create_image(ImageInfo::new(format!("blur{}", i + 1), n, n, RGBA16F));
            // The first step reads the unblurred irradiance, sharp at the texel level (BLUR_DENSE).
            let dense = if i == 0 { si::BLUR_DENSE } else { 0 };
            let push = |d| BlurPush {
                direction: axis(d),
                sigma_mm: sigma,
                texels_per_mm: mean_tpm,
                flags: stretch_flags | dense,
            };
            blur_pass(
                rg,
                format!("blur{}_u", i + 1),
                prev,
                Some(blurred_stretch),
                &mut tmp,
                push(0),
            );
            blur_pass(
                rg,
                format!("blur{}_v", i + 1),
                tmp,
                Some(blurred_stretch),
                &mut out,
                push(1),
            );
            chain.push(out);
            prev = out;
        }
        dumped.extend(
            chain
                .iter()
                .enumerate()
                .skip(1)
                .map(|(i, h)| (format!("blur{i}"), *h)),
        );

        // 6. Final pass.
        let mut target = self.output.import(rg);
        let mut depth = rg.create_image(ImageInfo::new(
            "final_depth",
            self.output.width(),
            self.output.height(),
            DEPTH,
        ));
        let mut pass = rg.add_pass("final");
        for h in &chain {
            pass.read(h, ImageRead::SampledFragment);
        }
        for h in &tsm {
            pass.read(h, ImageRead::SampledFragment);
        }
        pass.read(&tsm_term, ImageRead::SampledFragment)
            .read(&blurred_stretch, ImageRead::SampledFragment);
        pass.color_attachment(&mut target, ColorLoad::Clear([0.0; 4]))
            .depth_attachment(&mut depth, DepthLoad::Clear(1.0));
        pass.record(move |pc| {
            pc.begin_rendering();
            let chain_views = self.padded_views(
                &chain.iter().map(|h| pc.image(*h).view).collect::<Vec<_>>(),
                MAX_GAUSSIANS,
                self.linear.raw,
            );
            let tsm_views = self.padded_views(
                &tsm.iter().map(|h| pc.image(*h).view).collect::<Vec<_>>(),
                MAX_LIGHTS,
                self.nearest.raw,
            );
            harness::bind(pc.ctx, pc.cmd, &self.pipelines.final_);
            harness::push_descriptors(
                pc.ctx,
                pc.cmd,
                &self.pipelines.final_,
                &[
                    Descriptor::Uniform(&self.uniforms),
                    Descriptor::SampledArray(&chain_views),
                    Descriptor::Sampled(pc.image(tsm_term).view, self.nearest.raw),
                    Descriptor::Sampled(self.albedo.view, self.linear.raw),
                    Descriptor::Sampled(self.normal.view, self.linear.raw),
                    Descriptor::Sampled(self.specular.view, self.linear.raw),
                    Descriptor::Sampled(self.beckmann.view, self.linear.raw),
                    Descriptor::Sampled(self.rho_dt.view, self.linear.raw),
                    Descriptor::SampledArray(&tsm_views),
                    Descriptor::Sampled(pc.image(blurred_stretch).view, self.linear.raw),
                ],
            );
            self.draw_mesh(pc.ctx, pc.cmd);
            pc.end_rendering();
        });
        self.output.export(rg, target);

        // Copies for --dump-passes, matched by name with `create_dump_targets`.
        for (name, image) in dumps {
            let Some(&(_, src)) = dumped.iter().find(|(n, _)| n == name) else {
                continue;
            };
            let mut dst = rg.import_image(image, ImageState::UNDEFINED);
            let mut pass = rg.add_pass(format!("dump {name}"));
            pass.read(&src, ImageRead::TransferSrc)
                .write(&mut dst, ImageWrite::TransferDst);
            pass.record(move |pc| {
                let (from, to) = (pc.image(src), pc.image(dst));
                let layers = vk::ImageSubresourceLayers {
                    aspect_mask: vk::ImageAspectFlags::COLOR,
                    mip_level: 0,
                    base_array_layer: 0,
                    layer_count: 1,
                };
                let region = vk::ImageCopy {
                    src_subresource: layers,
                    dst_subresource: layers,
                    extent: vk::Extent3D {
                        width: from.desc.width,
                        height: from.desc.height,
                        depth: 1,
                    },
                    ..Default::default()
                };
                // SAFETY: both images are live, of the same size and format, and in the layouts the
                // graph's barrier batch just put them in (TRANSFER_SRC / TRANSFER_DST).
                unsafe {
                    pc.ctx.device().cmd_copy_image(
                        pc.cmd,
                        from.raw,
                        vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                        to.raw,
                        vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                        &[region],
                    );
                }
            });
            rg.export_image(dst, ImageState::TRANSFER_SRC);
        }
    }

    /// `views` followed by the black texture up to `len` entries (unused array slots), all sampled
    /// with `sampler`.
    fn padded_views(
        &self,
        views: &[vk::ImageView],
        len: usize,
        sampler: vk::Sampler,
    ) -> Vec<(vk::ImageView, vk::Sampler)> {
        let mut v: Vec<_> = views.iter().map(|&view| (view, sampler)).collect();
        v.resize(len, (self.black.view, sampler));
        v
    }
}
