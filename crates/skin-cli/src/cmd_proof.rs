//! `skin proof`: render the proof frame (textured sphere → separable Gaussian blur → composite,
//! through the render graph), write the composite as EXR (and a PNG preview), print the compiled
//! graph and the median GPU time per pass.

use anyhow::{Context as _, Result};
use skin_render::harness::{median_timings, write_exr_png};
use skin_render::proof::ProofFrame;
use skin_vk::{Context, ContextDesc, DeviceSelector, Validation};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Composite image (OpenEXR, linear float RGBA).
    #[arg(long)]
    out: PathBuf,
    /// Tonemapped sRGB PNG preview of the composite.
    #[arg(long)]
    png: Option<PathBuf>,
    /// Width and height in pixels.
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(1..=4096))]
    size: u32,
    /// Blur standard deviation in texels.
    #[arg(long, default_value_t = 3.0, allow_hyphen_values = true)]
    sigma: f32,
    /// Write the compiled render graph as Graphviz DOT here.
    #[arg(long)]
    dot: Option<PathBuf>,
    /// Frames to render; GPU times are the per-pass median over them.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=1000))]
    frames: u32,
    /// Vulkan device: an index or a substring of its name (default: the first suitable one).
    #[arg(long)]
    device: Option<String>,
    /// Enable the validation layer with synchronization validation; any message is an error.
    #[arg(long)]
    validate: bool,
}

pub fn run(args: Args) -> Result<()> {
    if !(args.sigma.is_finite() && args.sigma >= 0.0) {
        anyhow::bail!("--sigma must be finite and >= 0 (got {})", args.sigma);
    }
    let device = match args.device.as_deref() {
        None | Some("") => DeviceSelector::Default,
        Some(s) => match s.parse::<usize>() {
            Ok(i) => DeviceSelector::Index(i),
            Err(_) => DeviceSelector::NameContains(s.to_owned()),
        },
    };
    skin_vk::testing::ensure_xdg_runtime_dir();
    let ctx = Context::new(&ContextDesc {
        app_name: "skin proof".into(),
        validation: if args.validate {
            Validation::Sync
        } else {
            Validation::Off
        },
        device,
    })
    .context("creating the Vulkan context")?;
    let result = render(&ctx, &args);
    // Tear down even when rendering failed, so the context reports leaks/messages once.
    let finished = ctx.finish().context("Vulkan teardown");
    result.and(finished)
}

fn render(ctx: &Context, args: &Args) -> Result<()> {
    let info = ctx.device_info();
    println!(
        "device: {} ({}, Vulkan {})",
        info.name,
        info.driver_name,
        info.api_version_string()
    );
    let mut frame = ProofFrame::new(ctx).context("creating the proof frame")?;
    let result = (|| -> Result<()> {
        let (n, sigma) = (args.size, args.sigma);
        let mut frames = Vec::with_capacity(args.frames as usize);
        for _ in 1..args.frames {
            frames.push(frame.draw(ctx, n, n, sigma)?.timings);
        }
        let out = frame.render(ctx, n, n, sigma)?;
        frames.push(out.timings.clone());

        println!("{}", out.dump.trim_end());
        println!(
            "GPU time per pass, median of {} frame(s), {n}x{n}, sigma {sigma} texels:",
            frames.len()
        );
        let medians = median_timings(&frames);
        for (name, ms) in &medians {
            println!("  {name:<12} {ms:9.3} ms");
        }
        println!(
            "  {:<12} {:9.3} ms",
            "total",
            medians.iter().map(|(_, t)| t).sum::<f64>()
        );

        write_exr_png(&args.out, args.png.as_deref(), n, n, &out.composite)?;
        println!("wrote {}", args.out.display());
        if let Some(png) = &args.png {
            println!("wrote {}", png.display());
        }
        if let Some(dot) = &args.dot {
            skin_io::write_atomic(dot, out.dot.as_bytes()).context("--dot")?;
            println!("wrote {}", dot.display());
        }
        Ok(())
    })();
    frame.destroy(ctx);
    result
}
