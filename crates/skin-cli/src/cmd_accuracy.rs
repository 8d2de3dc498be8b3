//! `skin accuracy`: the accuracy table of issue 9 for one scene. Each real-time variant (the scene's
//! own settings, then stretch, seams and TSM off in turn, then the screen-space method; with `--gaussians PRESET`, that physical
//! material fitted with 4, 6 and 8 Gaussians) against the brute-force reference, with its GPU time
//! per frame. Prints a Markdown table (or JSON), and with `--pictures DIR` writes
//! reference | variant | difference for each row.

use std::path::PathBuf;

use anyhow::{bail, Context as _};
use skin_accuracy::{markdown_table, measure, reference_image, Row, Variant};
use skin_compare::write_rgb8_png;
use skin_render::material::ProfileSource;
use skin_render::Scene;
use skin_vk::{Context, ContextDesc, Validation};

#[derive(clap::Args)]
pub struct Args {
    /// Scene file read on top of the default scene (default: the default scene).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Output width (default 128: the reference's cost grows with the pixels).
    #[arg(long, default_value_t = 128)]
    width: u32,
    /// Output height.
    #[arg(long, default_value_t = 128)]
    height: u32,
    /// Irradiance size of the real-time variants (default: the scene's).
    #[arg(long)]
    irradiance_size: Option<u32>,
    /// Reference quality (1: within 0.013 % RMSE of 4x the points).
    #[arg(long, default_value_t = 1.0)]
    reference_quality: f32,
    /// Also the Gaussian-count rows: this physical preset (e.g. skin1) fitted with 4, 6 and 8
    /// Gaussians, each against the reference of the same material.
    #[arg(long)]
    gaussians: Option<String>,
    /// Timed frames per variant (after one warm-up frame).
    #[arg(long, default_value_t = 3)]
    frames: usize,
    /// Print JSON instead of the Markdown table.
    #[arg(long)]
    json: bool,
    /// Write `<row>.png` (reference | variant | difference) for each row into this folder.
    #[arg(long)]
    pictures: Option<PathBuf>,
    /// Khronos validation (with synchronization validation) on the real-time renders.
    #[arg(long)]
    validate: bool,
}

#[derive(serde::Serialize)]
struct Report<'a> {
    scene: &'a str,
    device: &'a str,
    width: u32,
    height: u32,
    reference_quality: f32,
    rows: &'a [Row],
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if !(1..=100).contains(&args.frames) {
        bail!("--frames {} is out of range 1..=100", args.frames);
    }
    let mut scene = crate::cmd_render::load_scene(
        &args.scene,
        Some(args.width),
        Some(args.height),
        args.irradiance_size,
    )?;
    crate::cmd_render::print_warnings(&scene.warnings);
    scene.render.method = skin_render::scene::RenderMethod::Texture;
    let gaussian_scene = match &args.gaussians {
        Some(name) => Some(with_preset(&scene, name)?),
        None => None,
    };
    let ctx = Context::new(&ContextDesc {
        app_name: "skin accuracy".into(),
        validation: if args.validate {
            Validation::Sync
        } else {
            Validation::Off
        },
        device: skin_vk::DeviceSelector::Default,
    })?;
    let device = ctx.device_info().name.clone();
    let result = (|| -> anyhow::Result<Vec<Row>> {
        let mut rows = Vec::new();
        let mut groups = vec![(scene.clone(), Variant::standard())];
        if let Some(s) = gaussian_scene {
            groups.push((s, Variant::gaussian_counts()));
        }
        for (s, variants) in groups {
            eprintln!(
                "{}: reference at quality {}",
                s.label, args.reference_quality
            );
            let reference = reference_image(&s, args.reference_quality, true)?;
            for v in &variants {
                eprintln!("{}: {}", s.label, v.name);
                let row = measure(&ctx, &s, v, &reference, args.frames)?;
                if let Some(dir) = &args.pictures {
                    write_picture(dir, &reference, &row)?;
                }
                rows.push(row);
            }
        }
        Ok(rows)
    })();
    ctx.finish().context("Vulkan teardown")?;
    let rows = result?;
    if args.json {
        let report = Report {
            scene: &scene.label,
            device: &device,
            width: args.width,
            height: args.height,
            reference_quality: args.reference_quality,
            rows: &rows,
        };
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "{} at {} x {}, reference quality {}, device {device} (lit pixels; FLIP after Reinhard)\n",
            scene.label, args.width, args.height, args.reference_quality
        );
        print!("{}", markdown_table(&rows));
    }
    Ok(())
}

/// `scene` with its material's profile replaced by the physical preset `name` (6 Gaussians; the
/// rows change the count).
pub(crate) fn with_preset(scene: &Scene, name: &str) -> anyhow::Result<Scene> {
    if !matches!(
        skin_profile::presets::material(name),
        Ok(skin_profile::presets::Material::Physical(_))
    ) {
        bail!("--gaussians {name}: not a physical preset (try skin1, skin2, skin3)");
    }
    let mut s = scene.clone();
    s.material.profile = ProfileSource::Preset {
        name: name.to_string(),
        gaussian_count: 6,
    };
    s.label = format!("{} with preset {name}", scene.label);
    Ok(s)
}

/// reference | variant | difference, as `skin compare --montage` writes it.
fn write_picture(
    dir: &std::path::Path,
    reference: &skin_compare::LinearImage,
    row: &Row,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let flip = skin_compare::FlipSettings::default();
    let m = row
        .comparison
        .montage(reference, &row.image, &flip, None, None, 1)
        .map_err(anyhow::Error::msg)?;
    let file: String = row
        .variant
        .name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '-'
            }
        })
        .collect();
    let path = dir.join(format!("{file}.png"));
    write_rgb8_png(&path, m.width, m.height, &m.rgb)?;
    eprintln!("wrote {}", path.display());
    Ok(())
}
