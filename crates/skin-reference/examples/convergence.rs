//! Convergence of the reference with its point density: renders a scene at qualities 0.35 ... 1.41
//! and compares each with quality 2 (every resolution length halved from quality 1, 4x the points),
//! printing a table (points, refined pieces per pixel, time, RMSE, mean relative error, FLIP).
//!
//! ```text
//! cargo run --release -p skin-reference --example convergence -- [scene.toml] [--size N]
//! ```
//!
//! Without a scene file it renders the embedded default scene at 96 x 96.

use skin_compare::{compare, CompareOptions, LinearImage, Mask};
use skin_reference::{Reference, ReferenceSettings};
use skin_render::Scene;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let (mut path, mut size) = (None, 96u32);
    while let Some(a) = args.next() {
        if a == "--size" {
            size = args.next().ok_or("--size needs a value")?.parse()?;
        } else {
            path = Some(a);
        }
    }
    let mut scene = match &path {
        Some(p) => Scene::load(p)?,
        // The procedural head of the README's table (a complete scene file in assets/).
        None => Scene::load(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../assets/procedural-head.toml"
        ))?,
    };
    scene.camera.width = size;
    scene.camera.height = size;
    let render = |q: f32| -> Result<(LinearImage, String), Box<dyn std::error::Error>> {
        let settings = ReferenceSettings {
            quality: q,
            progress: false,
            ..Default::default()
        };
        let r = Reference::new(&scene, 0, &settings)?;
        let f = r.render(false);
        let line = format!(
            "| {q:.2} | {:.3} | {:.3} | {} | {:.0} | {:.0} | {:.1} + {:.1} |",
            r.resolution.spacing,
            r.resolution.ratio,
            r.points.points.len(),
            f.stats.points as f64 / f.covered_pixels.max(1) as f64,
            f.stats.refined_pieces as f64 / f.covered_pixels.max(1) as f64,
            r.setup_seconds,
            f.render_seconds
        );
        Ok((
            LinearImage::new(f.width, f.height, f.rgba, format!("quality {q}"))?,
            line,
        ))
    };
    let (finest, finest_line) = render(2.0)?;
    println!(
        "{} at {size} x {size}, each quality against quality 2 (mask lit, threads: {})",
        path.as_deref().unwrap_or("default scene"),
        rayon::current_num_threads()
    );
    println!("| quality | spacing mm | ratio | points | far points / px | refined pieces / px | setup + sums s | RMSE | RMSE / mean | mean rel. error | max error | FLIP mean |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for q in [0.35f32, 0.5, 0.71, 1.0, 1.41] {
        let (img, line) = render(q)?;
        let c = compare(
            &finest,
            &img,
            &CompareOptions {
                mask: Mask::Lit,
                ..Default::default()
            },
        )?;
        let m = c.metrics;
        let mean = (0..finest.pixel_count())
            .filter(|&i| c.mask[i])
            .map(|i| finest.rgb(i).iter().map(|&v| v as f64).sum::<f64>() / 3.0)
            .sum::<f64>()
            / m.pixels.max(1) as f64;
        println!(
            "{line} {:.2e} | {:.4} % | {:.4} % | {:.2e} | {:.5} |",
            m.rmse,
            100.0 * m.rmse / mean,
            100.0 * m.mean_relative_error,
            m.max_error,
            m.flip_mean
        );
    }
    println!("{finest_line} (quality 2 itself) |");
    Ok(())
}
