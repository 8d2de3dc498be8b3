//! skin-accuracy: how wrong is each approximation of the real-time path?
//!
//! Each [`Variant`] is the scene rendered in real time with one approximation changed (fewer or more
//! Gaussians, stretch correction, seam handling, translucent shadow maps off), measured against the
//! brute-force reference of the same scene ([`skin_reference`]: the surface integral of the exact
//! profile the renderer fits, 3D distances over the whole mesh, the slab law across thin regions of
//! a physical material), and so is the screen-space
//! method, with the metrics of
//! [`skin_compare`] over the lit pixels, and timed on the device (median of the per-pass GPU times
//! over a few frames after a warm-up frame). A row is only as right as the reference: at the default
//! quality its image is within 0.013 % RMSE of one with 4x the points (skin-reference README), far
//! below the differences measured here.
//!
//! ```text
//! let reference = reference_image(&scene, 1.0)?;
//! for v in Variant::standard() {
//!     let row = measure(&ctx, &scene, &v, &reference, 3)?;
//! }
//! ```

use serde::Serialize;
use skin_compare::{compare, CompareOptions, Comparison, LinearImage, Mask, Metrics};
use skin_reference::{Reference, ReferenceSettings};
use skin_render::material::ProfileSource;
use skin_render::renderer::{FrameOptions, Renderer};
use skin_render::scene::Scene;
use skin_vk::Context;
use std::time::Instant;

/// Errors; each names the scene or the variant.
#[derive(Debug, thiserror::Error)]
pub enum AccuracyError {
    #[error("{scene}: reference: {source}")]
    Reference {
        scene: String,
        source: Box<skin_reference::ReferenceError>,
    },
    #[error("{scene}, variant {variant}: {source}")]
    Render {
        scene: String,
        variant: String,
        source: Box<skin_render::renderer::RenderError>,
    },
    #[error("{scene}, variant {variant}: {source}")]
    Compare {
        scene: String,
        variant: String,
        source: Box<skin_compare::CompareError>,
    },
    #[error(
        "{scene}, variant {variant}: the material is a fixed table of Gaussians; a Gaussian count \
         needs a physical material (a preset such as skin1, or sigma_a / sigma_s_prime / eta)"
    )]
    FixedGaussians { scene: String, variant: String },
}

/// What a variant changes in the scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Change {
    /// The scene as it is.
    None,
    /// Fit the physical profile with this many Gaussians.
    Gaussians(usize),
    Stretch(bool),
    Seams(bool),
    Tsm(bool),
    /// The screen-space method (`[render] method = "screen"`, Jimenez et al. 2015) instead.
    ScreenSpace,
}

/// One row of the accuracy table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Variant {
    pub name: &'static str,
    pub change: Change,
}

impl Variant {
    /// The scene's own settings, then each texture-space approximation turned off in turn, then the
    /// screen-space method with the scene's settings.
    pub fn standard() -> Vec<Variant> {
        vec![
            Variant {
                name: "texture space (scene settings)",
                change: Change::None,
            },
            Variant {
                name: "stretch off",
                change: Change::Stretch(false),
            },
            Variant {
                name: "seams off",
                change: Change::Seams(false),
            },
            Variant {
                name: "TSM off",
                change: Change::Tsm(false),
            },
            Variant {
                name: "screen space (Jimenez et al. 2015)",
                change: Change::ScreenSpace,
            },
        ]
    }

    /// 4, 6 and 8 Gaussians (needs a physical material).
    pub fn gaussian_counts() -> Vec<Variant> {
        [(4, "4 Gaussians"), (6, "6 Gaussians"), (8, "8 Gaussians")]
            .into_iter()
            .map(|(k, name)| Variant {
                name,
                change: Change::Gaussians(k),
            })
            .collect()
    }

    /// The scene with this variant's change.
    pub fn apply(&self, scene: &Scene) -> Result<Scene, AccuracyError> {
        let mut s = scene.clone();
        match self.change {
            Change::None => {}
            Change::Stretch(on) => s.render.stretch = on,
            Change::Seams(on) => s.render.seams = on,
            Change::Tsm(on) => s.render.tsm = on,
            Change::ScreenSpace => s.render.method = skin_render::scene::RenderMethod::Screen,
            Change::Gaussians(k) => match &mut s.material.profile {
                ProfileSource::Preset {
                    name,
                    gaussian_count,
                } if is_physical_preset(name) => *gaussian_count = k,
                ProfileSource::Physical { gaussian_count, .. } => *gaussian_count = k,
                _ => {
                    return Err(AccuracyError::FixedGaussians {
                        scene: scene.label.clone(),
                        variant: self.name.into(),
                    })
                }
            },
        }
        Ok(s)
    }
}

/// A preset with a physical layer stack (not a published table of Gaussians).
fn is_physical_preset(name: &str) -> bool {
    matches!(
        skin_profile::presets::material(name),
        Ok(skin_profile::presets::Material::Physical(_))
    )
}

/// The reference image of `scene` (animation frame 0) at `quality`, with a progress bar when
/// `progress`.
pub fn reference_image(
    scene: &Scene,
    quality: f32,
    progress: bool,
) -> Result<LinearImage, AccuracyError> {
    reference_run(scene, quality, progress).map(|r| r.image)
}

/// A reference image and what it cost: the baseline column of `skin bench`.
#[derive(Debug, Clone)]
pub struct ReferenceRun {
    pub image: LinearImage,
    /// Wall-clock seconds to build the BVH, sample the surface points and evaluate their
    /// irradiance (`Reference::setup_seconds`).
    pub setup_seconds: f64,
    /// Wall-clock seconds of the per-pixel sums (`ReferenceFrame::render_seconds`).
    pub render_seconds: f64,
    /// Surface points after view culling.
    pub points: usize,
    /// Threads of rayon's pool the reference ran on (all cores unless `RAYON_NUM_THREADS`).
    pub threads: usize,
}

impl ReferenceRun {
    /// What one reference frame costs, setup included (a new frame of a moving scene needs both).
    pub fn frame_ms(&self) -> f64 {
        1e3 * (self.setup_seconds + self.render_seconds)
    }
}

/// [`reference_image`] with its cost.
pub fn reference_run(
    scene: &Scene,
    quality: f32,
    progress: bool,
) -> Result<ReferenceRun, AccuracyError> {
    let err = |source| AccuracyError::Reference {
        scene: scene.label.clone(),
        source: Box::new(source),
    };
    let settings = ReferenceSettings {
        quality,
        progress,
        ..Default::default()
    };
    let reference = Reference::new(scene, 0, &settings).map_err(err)?;
    let frame = reference.render(progress);
    let image = LinearImage::new(
        frame.width,
        frame.height,
        frame.rgba,
        format!("{} (reference)", scene.label),
    )
    .map_err(|source| AccuracyError::Compare {
        scene: scene.label.clone(),
        variant: "reference".into(),
        source: Box::new(source),
    })?;
    Ok(ReferenceRun {
        image,
        setup_seconds: reference.setup_seconds,
        render_seconds: frame.render_seconds,
        points: reference.points.points.len(),
        threads: rayon::current_num_threads(),
    })
}

/// A variant measured against the reference.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub variant: Variant,
    /// Over the lit pixels ([`Mask::Lit`]); FLIP after the Reinhard tone curve at exposure 0.
    pub metrics: Metrics,
    /// Median over the timed frames of the sum of the passes' GPU times, ms.
    pub frame_ms: f64,
    /// Median over the timed frames of the wall time of `Renderer::render` (build, record,
    /// submit, wait, timestamp readback), ms.
    pub wall_ms: f64,
    /// Per timed frame: the sum of the passes' GPU times, and the wall time, ms.
    pub frame_ms_samples: Vec<f64>,
    pub wall_ms_samples: Vec<f64>,
    /// Per pass, the median over the timed frames of its GPU time, ms (the frame's order).
    pub pass_ms: Vec<PassTime>,
    /// The real-time image itself, for pictures.
    #[serde(skip)]
    pub image: LinearImage,
    /// The per-pixel comparison the metrics came from (for [`Comparison::montage`]).
    #[serde(skip)]
    pub comparison: Comparison,
}

/// One pass's GPU time.
#[derive(Debug, Clone, Serialize)]
pub struct PassTime {
    pub name: String,
    pub ms: f64,
}

/// Renders `variant` of `scene` on `ctx` (one warm-up frame, then `timed_frames`, then one frame
/// read back) and measures it against `reference`. Everything the renderer made is destroyed before it
/// returns, on success or error.
pub fn measure(
    ctx: &Context,
    scene: &Scene,
    variant: &Variant,
    reference: &LinearImage,
    timed_frames: usize,
) -> Result<Row, AccuracyError> {
    measure_timed(ctx, scene, variant, reference, 1, timed_frames)
}

/// [`measure`] with `warmup` untimed frames (at least 1: the first frame allocates the
/// transients, the second is the first to reuse the compiled graph) before the timed ones; the
/// image is that of one more frame, read back after them (so no timed frame pays the readback).
pub fn measure_timed(
    ctx: &Context,
    scene: &Scene,
    variant: &Variant,
    reference: &LinearImage,
    warmup: usize,
    timed_frames: usize,
) -> Result<Row, AccuracyError> {
    let scene_v = variant.apply(scene)?;
    let render_err = |source| AccuracyError::Render {
        scene: scene.label.clone(),
        variant: variant.name.into(),
        source: Box::new(source),
    };
    let mut renderer = Renderer::new(ctx, &scene_v).map_err(render_err)?;
    let (warmup, frames) = (warmup.max(1), timed_frames.max(1));
    let (mut totals, mut walls, mut passes) = (Vec::new(), Vec::new(), Vec::new());
    let mut last = None;
    let result = (|| {
        // The timed frames, then one more read back (untimed: the readback is not the frame's).
        for i in 0..=warmup + frames {
            let readback = i == warmup + frames;
            let started = Instant::now();
            let out = renderer.render(
                ctx,
                0,
                FrameOptions {
                    readback,
                    dump_passes: false,
                },
            )?;
            let wall = started.elapsed().as_secs_f64() * 1e3;
            if i >= warmup && !readback {
                totals.push(out.pass_ms.iter().map(|(_, ms)| ms).sum::<f64>());
                walls.push(wall);
                passes.push(out.pass_ms.clone());
            }
            if readback {
                last = Some(out);
            }
        }
        Ok(())
    })();
    renderer.destroy(ctx);
    result.map_err(render_err)?;
    let out = last.expect("the last frame is read back");
    let compare_err = |source| AccuracyError::Compare {
        scene: scene.label.clone(),
        variant: variant.name.into(),
        source: Box::new(source),
    };
    let image =
        LinearImage::new(out.width, out.height, out.image, variant.name).map_err(compare_err)?;
    let options = CompareOptions {
        mask: Mask::Lit,
        ..Default::default()
    };
    let c = compare(reference, &image, &options).map_err(compare_err)?;
    let median = |v: &[f64]| skin_render::bench::median(v).unwrap_or(f64::NAN);
    Ok(Row {
        variant: *variant,
        metrics: c.metrics,
        frame_ms: median(&totals),
        wall_ms: median(&walls),
        frame_ms_samples: totals,
        wall_ms_samples: walls,
        pass_ms: skin_render::harness::median_timings(&passes)
            .into_iter()
            .map(|(name, ms)| PassTime { name, ms })
            .collect(),
        image,
        comparison: c,
    })
}

/// The rows as a Markdown table (RMSE, mean relative error, max, 99th percentile, FLIP mean and
/// 99th percentile, GPU and wall ms per frame).
pub fn markdown_table(rows: &[Row]) -> String {
    let mut s = String::from(
        "| variant | RMSE | mean rel. error | max error | 99th pct. | FLIP mean | FLIP 99th pct. | GPU ms / frame | wall ms / frame |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let m = &r.metrics;
        s += &format!(
            "| {} | {:.5} | {:.2} % | {:.4} | {:.4} | {:.4} | {:.4} | {:.1} | {:.1} |\n",
            r.variant.name,
            m.rmse,
            100.0 * m.mean_relative_error,
            m.max_error,
            m.p99_error,
            m.flip_mean,
            m.flip_p99,
            r.frame_ms,
            r.wall_ms
        );
    }
    s
}
