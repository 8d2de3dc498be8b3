//! `skin render`: renders a scene (the embedded default, or a scene file read on top of it) to EXR.

use std::path::PathBuf;

use anyhow::{bail, Context as _};
use skin_render::renderer::{FrameOptions, Renderer, RendererOptions};
use skin_render::scene::RenderMethod;
use skin_render::Scene;
use skin_vk::{Context, ContextDesc, DeviceSelector, Validation};

#[derive(clap::Args)]
pub struct Args {
    /// Scene file (TOML), read on top of the default scene: the sections it leaves out are the
    /// default's. Without it, the default scene (the head scan in assets/lpshead).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Output EXR (linear radiance, half float RGBA).
    #[arg(long, default_value = "frame.exr")]
    out: PathBuf,
    /// Also write a tonemapped sRGB PNG preview here.
    #[arg(long)]
    png: Option<PathBuf>,
    /// Write every intermediate (irradiance, stretch, blur1..N, stretch1..N, tsm0.., tsm_term, shadow_visibility, final) as EXR into this folder
    /// (and as PNG previews too when --png is given).
    #[arg(long)]
    dump_passes: Option<PathBuf>,
    /// Override the camera's image width / height (pixels).
    #[arg(long)]
    width: Option<u32>,
    #[arg(long)]
    height: Option<u32>,
    /// Override [render] irradiance_size (texels per side).
    #[arg(long)]
    irradiance_size: Option<u32>,
    /// Override [render] shadow_size (texels per side of each light's shadow / translucent map).
    #[arg(long)]
    shadow_size: Option<u32>,
    /// Frames to render (an animated scene deforms over them); the last one is written.
    #[arg(long, default_value_t = 1)]
    frames: u32,
    /// Vulkan device: index or part of its name.
    #[arg(long)]
    device: Option<String>,
    /// Run with the Khronos validation layer and synchronization validation.
    #[arg(long)]
    validate: bool,
    /// Print the compiled frame graph (passes, resources, barriers).
    #[arg(long)]
    print_graph: bool,
    /// Exposure of the PNG preview, in stops.
    #[arg(long, default_value_t = 0.0)]
    exposure: f32,
    /// Override [render] method: texture-space diffusion on the GPU, separable screen-space
    /// scattering on the GPU (Jimenez et al. 2015), or the brute-force CPU reference.
    #[arg(long, value_enum)]
    method: Option<Method>,
    /// Reference only: every resolution length is divided by this (1 = default; 2 = ~4x the points).
    #[arg(long, default_value_t = 1.0)]
    reference_quality: f32,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Method {
    Texture,
    Screen,
    Reference,
}

pub fn device_selector(device: &Option<String>) -> DeviceSelector {
    match device {
        None => DeviceSelector::Default,
        Some(s) => s.parse().map_or_else(
            |_| DeviceSelector::NameContains(s.clone()),
            DeviceSelector::Index,
        ),
    }
}

/// The Vulkan context of a command: the device `--device` selects, with the Khronos validation
/// layer and synchronization validation when `validate`.
pub fn open_context(
    app_name: &str,
    validate: bool,
    device: &Option<String>,
) -> anyhow::Result<Context> {
    skin_vk::testing::ensure_xdg_runtime_dir();
    Context::new(&ContextDesc {
        app_name: app_name.into(),
        validation: if validate {
            Validation::Sync
        } else {
            Validation::Off
        },
        device: device_selector(device),
    })
    .context("creating the Vulkan context")
}

/// The scene the common flags describe, with size overrides applied and checked.
pub fn load_scene(
    scene: &Option<PathBuf>,
    width: Option<u32>,
    height: Option<u32>,
    irradiance_size: Option<u32>,
) -> anyhow::Result<Scene> {
    let mut scene = match scene {
        Some(path) => Scene::load(path)?,
        None => Scene::default_scene()?,
    };
    let check = |name: &str, v: u32, max: u32| -> anyhow::Result<u32> {
        if !(16..=max).contains(&v) {
            bail!("--{name} {v} is out of range 16..={max}");
        }
        Ok(v)
    };
    if let Some(w) = width {
        scene.camera.width = check("width", w, 16384)?;
    }
    if let Some(h) = height {
        scene.camera.height = check("height", h, 16384)?;
    }
    if let Some(n) = irradiance_size {
        scene.render.irradiance_size = check("irradiance-size", n, 8192)?;
    }
    Ok(scene)
}

/// Prints each warning on stderr as `warning: ...`.
pub fn print_warnings(warnings: &[String]) {
    for w in warnings {
        eprintln!("warning: {w}");
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if args.frames == 0 || args.frames > 100_000 {
        bail!("--frames {} is out of range 1..=100000", args.frames);
    }
    if !(args.exposure.is_finite() && args.exposure.abs() <= 64.0) {
        bail!(
            "--exposure {} is out of range -64..=64 (stops)",
            args.exposure
        );
    }
    check_output_paths(&args)?;
    let mut scene = load_scene(&args.scene, args.width, args.height, args.irradiance_size)?;
    if let Some(n) = args.shadow_size {
        if !(16..=8192).contains(&n) {
            bail!("--shadow-size {n} is out of range 16..=8192");
        }
        scene.render.shadow_size = n;
    }
    print_warnings(&scene.warnings);
    print_warnings(&scene.geometry_warnings(&scene.mesh.build()?));
    match args.method {
        Some(Method::Texture) => scene.render.method = RenderMethod::Texture,
        Some(Method::Screen) => scene.render.method = RenderMethod::Screen,
        Some(Method::Reference) => scene.render.method = RenderMethod::Reference,
        None => {}
    }
    if scene.render.method == RenderMethod::Reference {
        if args.dump_passes.is_some() || args.print_graph {
            bail!("--dump-passes and --print-graph need method = \"texture\" or \"screen\": the reference has no passes");
        }
        let out = crate::render_reference::Output {
            exr: &args.out,
            png: args.png.as_deref(),
            exposure: args.exposure,
        };
        return crate::render_reference::run(&scene, args.frames - 1, args.reference_quality, &out);
    }
    let ctx = open_context("skin render", args.validate, &args.device)?;
    eprintln!(
        "device: {} ({})",
        ctx.device_info().name,
        ctx.device_info().driver_info
    );
    let result = render(&ctx, &scene, &args);
    ctx.finish().context("Vulkan teardown")?;
    result
}

fn render(ctx: &Context, scene: &Scene, args: &Args) -> anyhow::Result<()> {
    // Every frame is waited for and read back, so one slot of per-frame resources is enough
    // (frames in flight would only double the transient images).
    let options = RendererOptions {
        frames_in_flight: 1,
    };
    let mut renderer = Renderer::with_options(ctx, scene, options)?;
    let mut result = Ok(());
    for frame in 0..args.frames {
        let last = frame + 1 == args.frames;
        let options = FrameOptions {
            readback: last,
            dump_passes: last && args.dump_passes.is_some(),
        };
        let out = match renderer.render(ctx, frame, options) {
            Ok(out) => out,
            Err(e) => {
                result = Err(e.into());
                break;
            }
        };
        if !last {
            continue;
        }
        if args.print_graph {
            println!("{}", renderer.graph_dump());
        }
        let total: f64 = out.pass_ms.iter().map(|(_, ms)| ms).sum();
        println!(
            "{} x {}, irradiance {}: GPU {total:.2} ms",
            out.width, out.height, scene.render.irradiance_size
        );
        for (name, ms) in &out.pass_ms {
            println!("  {name:<20} {ms:8.3} ms");
        }
        result = write_frame(&out, args);
    }
    renderer.destroy(ctx);
    result
}

/// Output paths that cannot work are refused before any rendering: a folder, or a path whose
/// folder does not exist (clap already refuses an empty one).
fn check_output_paths(args: &Args) -> anyhow::Result<()> {
    let outputs = [("--out", Some(&args.out)), ("--png", args.png.as_ref())];
    for (flag, path) in outputs {
        let Some(path) = path else { continue };
        if path.is_dir() {
            bail!("{flag} {} is a folder: give a file path", path.display());
        }
        let parent = path.parent().filter(|p| !p.as_os_str().is_empty());
        if let Some(parent) = parent {
            if !parent.is_dir() {
                bail!(
                    "{flag} {}: folder {} does not exist",
                    path.display(),
                    parent.display()
                );
            }
        }
    }
    Ok(())
}

/// Writes the EXR, the PNG and the dumps all or nothing: every file is staged to a temporary
/// sibling first and renamed only when all were written (`skin_io::StagedWrites`).
fn write_frame(out: &skin_render::renderer::FrameOutput, args: &Args) -> anyhow::Result<()> {
    print_warnings(&skin_render::scene_check::frame_warnings(
        &args.out.display().to_string(),
        &out.image,
    ));
    let mut files = skin_io::StagedWrites::new();
    let mut written = vec![args.out.display().to_string()];
    files.exr(
        &args.out,
        out.width,
        out.height,
        &out.image,
        skin_io::Precision::Half,
    )?;
    if let Some(png) = &args.png {
        files.png_preview(
            png,
            out.width,
            out.height,
            &out.image,
            args.exposure,
            skin_io::Tonemap::Reinhard,
        )?;
        written.push(png.display().to_string());
    }
    if let Some(dir) = &args.dump_passes {
        std::fs::create_dir_all(dir).with_context(|| format!("--dump-passes {}", dir.display()))?;
        for (name, w, h, rgba) in &out.dumps {
            let path = dir.join(format!("{name}.exr"));
            files.exr(&path, *w, *h, rgba, skin_io::Precision::Float)?;
            if args.png.is_some() {
                files.png_preview(
                    path.with_extension("png"),
                    *w,
                    *h,
                    rgba,
                    args.exposure,
                    skin_io::Tonemap::Reinhard,
                )?;
            }
        }
        written.push(format!("{} passes to {}", out.dumps.len(), dir.display()));
    }
    files.commit()?;
    for w in written {
        println!("wrote {w}");
    }
    Ok(())
}
