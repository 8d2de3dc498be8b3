//! `skin render` for `[render] method = "reference"`: the brute-force CPU reference of the
//! `skin-reference` crate, written as the same half-float RGBA EXR (and PNG preview) the real-time
//! path writes.

use std::path::Path;

use skin_reference::{Reference, ReferenceSettings};
use skin_render::Scene;

/// Where the frame goes.
pub struct Output<'a> {
    pub exr: &'a Path,
    pub png: Option<&'a Path>,
    pub exposure: f32,
}

/// Renders animation frame `frame` of `scene` at `quality` and writes it.
pub fn run(scene: &Scene, frame: u32, quality: f32, out: &Output) -> anyhow::Result<()> {
    let settings = ReferenceSettings {
        quality,
        ..Default::default()
    };
    eprintln!(
        "reference: {} threads, {} x {} pixels",
        rayon::current_num_threads(),
        scene.camera.width,
        scene.camera.height
    );
    let reference = Reference::new(scene, frame, &settings)?;
    eprintln!("{}", reference.describe());
    let image = reference.render(true);
    let pieces = image.stats.refined_pieces as f64 / image.covered_pixels.max(1) as f64;
    let points = image.stats.points as f64 / image.covered_pixels.max(1) as f64;
    println!(
        "{} x {} reference: setup {:.2} s, sums {:.2} s ({} covered pixels; per pixel {:.0} points + {:.0} refined pieces)",
        image.width,
        image.height,
        reference.setup_seconds,
        image.render_seconds,
        image.covered_pixels,
        points,
        pieces
    );
    skin_io::write_exr_rgba(
        out.exr,
        image.width,
        image.height,
        &image.rgba,
        skin_io::Precision::Half,
    )?;
    println!("wrote {}", out.exr.display());
    if let Some(png) = out.png {
        skin_io::write_png_preview(png, image.width, image.height, &image.rgba, out.exposure)?;
        println!("wrote {}", png.display());
    }
    Ok(())
}
