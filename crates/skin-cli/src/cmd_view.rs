//! `skin view`: the renderer in a window (`crates/skin-view`).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _};
use skin_render::material::{AlbedoSource, MapSource};
use skin_render::scene::MeshSource;
use skin_render::Scene;
use skin_view::{DeviceOptions, Script, ViewOptions};
use skin_vk::{vk, Validation};

use crate::cmd_render::{device_selector, load_scene, print_warnings};

#[derive(clap::Args)]
#[command(after_help = skin_view_help())]
pub struct Args {
    /// Scene file (TOML), read on top of the default scene (the head scan in assets/lpshead).
    #[arg(long, conflicts_with = "head_scan")]
    scene: Option<PathBuf>,
    /// A head-scan folder laid out as assets/lpshead: head.obj (metres) and, where present,
    /// Map-COL.jpg (colour), Infinite-Level_02_Tangent_SmoothUV.jpg (normals), Map-SPEC.jpg
    /// (specular), lit and framed as the default scene.
    #[arg(long)]
    head_scan: Option<PathBuf>,
    /// The window's first size (default: the scene camera's width and height).
    #[arg(long)]
    width: Option<u32>,
    #[arg(long)]
    height: Option<u32>,
    /// Override [render] irradiance_size (texels per side).
    #[arg(long)]
    irradiance_size: Option<u32>,
    /// Override [render] shadow_size.
    #[arg(long)]
    shadow_size: Option<u32>,
    /// Present N frames, then exit (a scripted run); without it, until the window closes.
    #[arg(long)]
    frames: Option<u64>,
    /// Write the last presented frame (.exr: linear display values; .png: its sRGB codes).
    #[arg(long)]
    screenshot: Option<PathBuf>,
    /// A script of mouse, key, camera, light and window steps (crates/skin-view/README.md).
    #[arg(long)]
    script: Option<PathBuf>,
    /// Vulkan device: index or part of its name.
    #[arg(long)]
    device: Option<String>,
    /// Run with the Khronos validation layer and synchronization validation; any message (or a
    /// leaked object at exit) fails the run.
    #[arg(long)]
    validate: bool,
    /// Present without waiting for the display's refresh (mailbox or immediate, where the
    /// surface has them).
    #[arg(long)]
    no_vsync: bool,
}

fn skin_view_help() -> String {
    skin_view::controls::help_text()
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if args.frames == Some(0) || args.frames.is_some_and(|n| n > 1_000_000) {
        bail!(
            "--frames {} is out of range 1..=1000000",
            args.frames.unwrap_or(0)
        );
    }
    let script = args.script.as_deref().map(Script::load).transpose()?;
    let mut scene = match &args.head_scan {
        Some(dir) => {
            let mut s = load_scene(&None, args.width, args.height, args.irradiance_size)?;
            use_head_scan(&mut s, dir)?;
            s
        }
        None => load_scene(&args.scene, args.width, args.height, args.irradiance_size)?,
    };
    if let Some(n) = args.shadow_size {
        if !(16..=8192).contains(&n) {
            bail!("--shadow-size {n} is out of range 16..=8192");
        }
        scene.render.shadow_size = n;
    }
    print_warnings(&scene.warnings);
    let present_modes = if args.no_vsync {
        vec![vk::PresentModeKHR::MAILBOX, vk::PresentModeKHR::IMMEDIATE]
    } else {
        vec![vk::PresentModeKHR::FIFO]
    };
    let report = skin_view::run(ViewOptions {
        scene,
        device: DeviceOptions {
            validation: if args.validate {
                Validation::Sync
            } else {
                Validation::Off
            },
            device: device_selector(&args.device),
            present_modes,
        },
        frames: args.frames,
        screenshot: args.screenshot,
        script,
    })?;
    let s = report.swapchain;
    println!(
        "presented {} frames{}; swapchain created {}, recreated {} (asked for by: resize notice {}, \
         out of date {}, suboptimal {}); {} frames skipped (out of date); {} loop turns without \
         presenting (minimised)",
        report.presented,
        report
            .final_extent
            .map(|(w, h)| format!(", the last at {w}x{h}"))
            .unwrap_or_default(),
        s.created,
        s.recreated,
        s.resized,
        s.out_of_date,
        s.suboptimal,
        report.skipped,
        report.paused_turns,
    );
    if args.validate {
        println!("validation: no messages, no leaked objects");
    }
    Ok(())
}

/// The default scene with a head scan from `dir` (files named as in assets/lpshead).
fn use_head_scan(scene: &mut Scene, dir: &Path) -> anyhow::Result<()> {
    if !dir.is_dir() {
        bail!("--head-scan {}: not a folder", dir.display());
    }
    let obj = dir.join("head.obj");
    if !obj.is_file() {
        bail!(
            "--head-scan {}: no head.obj in it (the folder is laid out as assets/lpshead)",
            dir.display()
        );
    }
    scene.mesh = MeshSource::Obj {
        path: obj,
        scale: 1000.0,
    };
    let map = |name: &str| {
        let p = dir.join(name);
        if p.is_file() {
            Some(p)
        } else {
            eprintln!(
                "warning: --head-scan {}: no {name}; not used",
                dir.display()
            );
            None
        }
    };
    let m = &mut scene.material;
    m.albedo = match map("Map-COL.jpg") {
        Some(p) => AlbedoSource::Map(p),
        None => AlbedoSource::Constant([0.8, 0.6, 0.5]),
    };
    m.normal_map = map("Infinite-Level_02_Tangent_SmoothUV.jpg").map(MapSource::File);
    m.specular_map = map("Map-SPEC.jpg").map(MapSource::File);
    if m.specular_map.is_none() {
        // The default's rho_s is the chapter's 0.18 over the map's mean; without the map, 0.18.
        m.rho_s = 0.18;
    }
    // The file must load before a window opens.
    scene
        .mesh
        .build()
        .with_context(|| format!("--head-scan {}", dir.display()))?;
    Ok(())
}
