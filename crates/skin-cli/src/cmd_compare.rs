//! `skin compare reference.exr test.exr [--diff diff.png] [--json] [--mask lit|all]`: the metrics of
//! the `skin-compare` crate, a false-colour difference image, FLIP's error map.

use std::path::PathBuf;

use anyhow::bail;
use skin_compare::flip::{parse_tonemap, tonemap_name};
use skin_compare::{
    compare, write_rgb8_png, CompareOptions, Crop, FlipSettings, LinearImage, Mask,
};

#[derive(clap::Args)]
pub struct Args {
    /// The reference image (linear EXR).
    reference: PathBuf,
    /// The image to judge (linear EXR, same size).
    test: PathBuf,
    /// Write the false-colour difference image here (PNG): orange where the test is brighter, blue
    /// where darker, black where equal, grey outside the mask.
    #[arg(long)]
    diff: Option<PathBuf>,
    /// Luminance difference shown at full brightness in --diff (default: its 99th percentile).
    #[arg(long)]
    diff_scale: Option<f64>,
    /// Write FLIP's error map here (PNG, magma colour map).
    #[arg(long)]
    flip_map: Option<PathBuf>,
    /// Write reference | test | difference side by side here (PNG; the images through the same
    /// exposure and tone curve as FLIP, the difference as in --diff).
    #[arg(long)]
    montage: Option<PathBuf>,
    /// Show only this rectangle "X,Y,W,H" (pixels) of each image in --montage.
    #[arg(long, value_parser = Crop::parse)]
    crop: Option<Crop>,
    /// Enlarge each --montage panel by this whole factor (nearest neighbour: a speck stays a block).
    #[arg(long, default_value_t = 1)]
    zoom: u32,
    /// Print the metrics as JSON on stdout.
    #[arg(long)]
    json: bool,
    /// Pixels to measure: all, or lit (not black in the reference or the test).
    #[arg(long, default_value = "all")]
    mask: Mask,
    /// Exposure (stops) before the tone curve, for FLIP.
    #[arg(long, default_value_t = 0.0)]
    exposure: f32,
    /// Tone curve before FLIP's sRGB input: reinhard (as `skin render --png`), aces or clamp.
    #[arg(long, default_value = "reinhard", value_parser = parse_tonemap)]
    tonemap: skin_io::Tonemap,
    /// FLIP's viewing condition, pixels per degree of visual angle.
    #[arg(long, default_value_t = nv_flip_default_ppd())]
    pixels_per_degree: f32,
}

fn nv_flip_default_ppd() -> f32 {
    FlipSettings::default().pixels_per_degree
}

#[derive(serde::Serialize)]
struct Report<'a> {
    reference: &'a str,
    test: &'a str,
    width: u32,
    height: u32,
    mask: Mask,
    #[serde(flatten)]
    metrics: skin_compare::Metrics,
    flip_tonemap: &'static str,
    flip_exposure_stops: f32,
    flip_pixels_per_degree: f32,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if let Some(s) = args.diff_scale {
        if !(s.is_finite() && s > 0.0) {
            bail!("--diff-scale {s} must be finite and > 0");
        }
    }
    if !(args.pixels_per_degree.is_finite() && args.pixels_per_degree > 0.0) {
        bail!(
            "--pixels-per-degree {} must be finite and > 0",
            args.pixels_per_degree
        );
    }
    if args.zoom == 0 || args.zoom > 64 {
        bail!("--zoom {} must be 1 to 64", args.zoom);
    }
    if (args.crop.is_some() || args.zoom != 1) && args.montage.is_none() {
        bail!("--crop and --zoom shape the --montage picture: name it with --montage out.png");
    }
    if !args.exposure.is_finite() {
        bail!("--exposure {} must be finite", args.exposure);
    }
    let reference = LinearImage::load_exr(&args.reference)?;
    let test = LinearImage::load_exr(&args.test)?;
    let options = CompareOptions {
        mask: args.mask,
        flip: FlipSettings {
            exposure_stops: args.exposure,
            tonemap: args.tonemap,
            pixels_per_degree: args.pixels_per_degree,
        },
    };
    let c = compare(&reference, &test, &options)?;
    let m = &c.metrics;
    if args.json {
        let report = Report {
            reference: &reference.label,
            test: &test.label,
            width: c.width,
            height: c.height,
            mask: args.mask,
            metrics: *m,
            flip_tonemap: tonemap_name(args.tonemap),
            flip_exposure_stops: args.exposure,
            flip_pixels_per_degree: args.pixels_per_degree,
        };
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "reference {} vs test {} ({} x {})",
            reference.label, test.label, c.width, c.height
        );
        println!(
            "mask {}: {} of {} pixels",
            args.mask, m.pixels, m.total_pixels
        );
        println!("RMSE                  {:.6}", m.rmse);
        println!(
            "mean relative error   {:.4} %  (|t - r| / max(|r|, {:.3e}) per channel)",
            100.0 * m.mean_relative_error,
            m.relative_floor
        );
        println!(
            "max error             {:.6} at ({}, {})  (max over RGB of |t - r|)",
            m.max_error, m.max_error_at.0, m.max_error_at.1
        );
        println!("99th percentile error {:.6}", m.p99_error);
        println!(
            "FLIP mean {:.5}, 99th percentile {:.5}  ({})",
            m.flip_mean,
            m.flip_p99,
            options.flip.describe()
        );
    }
    // Pictures after the numbers: a failed write still leaves the metrics printed.
    if let Some(path) = &args.diff {
        let (rgb, scale) = c.difference_rgb8(args.diff_scale);
        write_rgb8_png(path, c.width, c.height, &rgb)?;
        eprintln!(
            "wrote {} (full brightness at |luminance difference| = {scale:.4e})",
            path.display()
        );
    }
    if let Some(path) = &args.montage {
        let m = c
            .montage(
                &reference,
                &test,
                &options.flip,
                args.diff_scale,
                args.crop,
                args.zoom,
            )
            .map_err(|e| anyhow::anyhow!("--crop: {e}"))?;
        write_rgb8_png(path, m.width, m.height, &m.rgb)?;
        eprintln!("wrote {} (reference | test | difference)", path.display());
    }
    if let Some(path) = &args.flip_map {
        write_rgb8_png(path, c.width, c.height, &c.flip_rgb8())?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}
