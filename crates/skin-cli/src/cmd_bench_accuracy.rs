//! The accuracy rows of `skin bench` (issue 9): for each benched scene, every real-time variant of
//! `skin accuracy` (the scene's settings; stretch, seams and TSM off in turn; the screen-space
//! method; a physical preset fitted with 4, 6 and 8 Gaussians) measured against the brute-force
//! reference at a small size, each with its frame time from this run, and the reference's own time
//! per frame (CPU, all cores) as the baseline column next to texture space and the screen method.
//!
//! The errors are `skin_accuracy::measure_timed`'s, the same as `skin accuracy` prints (over the lit
//! pixels, FLIP after Reinhard at exposure 0). Each reference is computed once per scene and
//! material (two per scene: the scene's material for the variants, the preset for the Gaussian
//! counts); nothing is cached between runs (`skin accuracy` caches nothing either). The frame
//! times are medians over the bench's counted frames after its warm-up frames, at the accuracy
//! size, not at the table's rows.

use std::path::PathBuf;

use anyhow::Context as _;
use serde::Serialize;
use skin_accuracy::{measure_timed, reference_run, Change, Row, Variant};
use skin_compare::LinearImage;
use skin_render::scene::RenderMethod;
use skin_render::Scene;
use skin_vk::Context;

/// What the accuracy rows measure.
pub struct AccuracyPlan {
    /// `(name, scene)`: the scenes, each already at the accuracy size.
    pub scenes: Vec<(String, Scene)>,
    pub size: u32,
    pub quality: f32,
    /// The physical preset of the Gaussian-count rows.
    pub gaussians: String,
    pub warmup: u32,
    pub frames: u32,
    /// Write each reference and variant image here (32-bit float EXR: `skin compare` on them gives
    /// the rows' numbers).
    pub images: Option<PathBuf>,
}

impl AccuracyPlan {
    /// `scenes` at `size` x `size`; `texture_sizes` overrides their irradiance and shadow-map
    /// sizes (`--quick`), otherwise they keep their own.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        scenes: &[(String, Scene)],
        size: u32,
        texture_sizes: Option<u32>,
        quality: f32,
        gaussians: &str,
        warmup: u32,
        frames: u32,
        images: Option<PathBuf>,
    ) -> anyhow::Result<AccuracyPlan> {
        if !(16..=4096).contains(&size) {
            anyhow::bail!("--accuracy-size {size} is out of range 16..=4096");
        }
        if !(quality.is_finite() && (0.05..=16.0).contains(&quality)) {
            anyhow::bail!("--accuracy-quality {quality} is out of range 0.05..=16");
        }
        // The preset is checked before anything is rendered.
        if let Some((_, scene)) = scenes.first() {
            crate::cmd_accuracy::with_preset(scene, gaussians)
                .with_context(|| format!("--accuracy-gaussians {gaussians}"))?;
        }
        let scenes = scenes
            .iter()
            .map(|(name, scene)| {
                let mut s = scene.clone();
                s.camera.width = size;
                s.camera.height = size;
                if let Some(n) = texture_sizes {
                    s.render.irradiance_size = n;
                    s.render.shadow_size = n;
                }
                s.render.method = RenderMethod::Texture;
                (name.clone(), s)
            })
            .collect();
        Ok(AccuracyPlan {
            scenes,
            size,
            quality,
            gaussians: gaussians.to_string(),
            warmup,
            frames,
            images,
        })
    }

    /// References and variants in all (for the progress lines).
    fn steps(&self) -> usize {
        let per_scene = 2 + Variant::standard().len() + Variant::gaussian_counts().len();
        self.scenes.len() * per_scene
    }
}

#[derive(Serialize)]
pub struct AccuracyReport {
    pub width: u32,
    pub height: u32,
    pub reference_quality: f32,
    /// Over which pixels and how the errors are measured.
    pub metrics: &'static str,
    pub warmup: u32,
    pub frames: u32,
    pub scenes: Vec<AccuracyScene>,
}

#[derive(Serialize)]
pub struct AccuracyScene {
    pub name: String,
    pub label: String,
    pub irradiance_size: u32,
    pub shadow_size: u32,
    /// One group per reference: the scene's own material (the variants), then the preset fitted
    /// with 4, 6 and 8 Gaussians.
    pub groups: Vec<AccuracyGroup>,
}

#[derive(Serialize)]
pub struct AccuracyGroup {
    /// `scene material` or the preset's name.
    pub material: String,
    pub reference: ReferenceJson,
    pub rows: Vec<AccuracyRow>,
}

/// The baseline: what the reference costs per frame at the accuracy size.
#[derive(Serialize)]
pub struct ReferenceJson {
    /// Wall ms: BVH, surface points and their irradiance; the per-pixel sums; both (a frame).
    pub setup_ms: f64,
    pub render_ms: f64,
    pub frame_ms: f64,
    pub points: usize,
    /// CPU threads it ran on.
    pub threads: usize,
    /// File name in `--accuracy-images`, if written.
    pub image: Option<String>,
}

#[derive(Serialize)]
pub struct AccuracyRow {
    /// `texture` or `screen`.
    pub method: &'static str,
    /// Variant, metrics (`skin compare --mask lit` of the two images), frame times and passes.
    #[serde(flatten)]
    pub row: Row,
    /// The reference's frame ms over this variant's wall ms: how much faster real time is.
    pub reference_over_wall: f64,
    /// File name in `--accuracy-images`, if written.
    pub image: Option<String>,
}

/// Runs the plan on `ctx`: per scene and group the reference (once), then every variant.
pub fn run(ctx: &Context, plan: &AccuracyPlan) -> anyhow::Result<AccuracyReport> {
    if let Some(dir) = &plan.images {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let total = plan.steps();
    let mut done = 0;
    let mut step = |what: String| {
        done += 1;
        eprintln!("bench accuracy [{done:>2}/{total}] {what}");
    };
    let mut scenes = Vec::new();
    for (name, scene) in &plan.scenes {
        let groups_in = [
            (
                "scene material".to_string(),
                scene.clone(),
                Variant::standard(),
            ),
            (
                plan.gaussians.clone(),
                crate::cmd_accuracy::with_preset(scene, &plan.gaussians)?,
                Variant::gaussian_counts(),
            ),
        ];
        let mut groups = Vec::new();
        for (material, s, variants) in groups_in {
            step(format!(
                "scene {name}, {material}: the reference at {}x{}, quality {} (CPU, {} threads)",
                plan.size,
                plan.size,
                plan.quality,
                rayon::current_num_threads()
            ));
            let reference = reference_run(&s, plan.quality, true)?;
            let stem = format!("{}-{}", file_name(name), file_name(&material));
            let ref_image = write_image(plan, &format!("{stem}-reference"), &reference.image)?;
            let mut rows = Vec::new();
            for v in &variants {
                step(format!(
                    "scene {name}, {material}: {}: {} warm-up + {} counted frame(s)",
                    v.name, plan.warmup, plan.frames
                ));
                let row = measure_timed(
                    ctx,
                    &s,
                    v,
                    &reference.image,
                    plan.warmup as usize,
                    plan.frames as usize,
                )
                .with_context(|| format!("scene {name}, accuracy row {}", v.name))?;
                let image =
                    write_image(plan, &format!("{stem}-{}", file_name(v.name)), &row.image)?;
                rows.push(AccuracyRow {
                    method: match v.change {
                        Change::ScreenSpace => "screen",
                        _ => "texture",
                    },
                    reference_over_wall: reference.frame_ms() / row.wall_ms,
                    row,
                    image,
                });
            }
            groups.push(AccuracyGroup {
                material,
                reference: ReferenceJson {
                    setup_ms: 1e3 * reference.setup_seconds,
                    render_ms: 1e3 * reference.render_seconds,
                    frame_ms: reference.frame_ms(),
                    points: reference.points,
                    threads: reference.threads,
                    image: ref_image,
                },
                rows,
            });
        }
        scenes.push(AccuracyScene {
            name: name.clone(),
            label: scene.label.clone(),
            irradiance_size: scene.render.irradiance_size,
            shadow_size: scene.render.shadow_size,
            groups,
        });
    }
    Ok(AccuracyReport {
        width: plan.size,
        height: plan.size,
        reference_quality: plan.quality,
        metrics: "skin compare --mask lit: over the pixels lit in the reference or the variant; \
                  RMSE, mean relative error, max and 99th-percentile error on linear radiance; \
                  FLIP after the Reinhard tone curve at exposure 0",
        warmup: plan.warmup,
        frames: plan.frames,
        scenes,
    })
}

/// `image` as `<stem>.exr` in `--accuracy-images` (32-bit float: exactly the values compared);
/// its file name, or `None` without the option.
fn write_image(
    plan: &AccuracyPlan,
    stem: &str,
    image: &LinearImage,
) -> anyhow::Result<Option<String>> {
    let Some(dir) = &plan.images else {
        return Ok(None);
    };
    let file = format!("{stem}.exr");
    skin_io::write_exr_rgba(
        dir.join(&file),
        image.width,
        image.height,
        &image.rgba,
        skin_io::Precision::Float,
    )?;
    Ok(Some(file))
}

/// Lower-case letters and digits, anything else `-`.
fn file_name(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '-'
            }
        })
        .collect()
}

/// The rows as one Markdown table (the README's), a reference row heading each group.
pub fn markdown(report: &AccuracyReport) -> String {
    let mut s = String::from(
        "| scene | variant | RMSE | mean rel. error | max error | 99th pct. | FLIP mean | GPU ms / frame | wall ms / frame |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for sc in &report.scenes {
        let mut scene_cell = format!(
            "{} (irradiance {}, shadow {}) ",
            sc.name, sc.irradiance_size, sc.shadow_size
        );
        for g in &sc.groups {
            let r = &g.reference;
            s += &format!(
                "| {scene_cell}| **reference**, {} (CPU, {} threads) | 0 | 0 | 0 | 0 | 0 | - | {:.0} |\n",
                g.material, r.threads, r.frame_ms
            );
            scene_cell.clear();
            for row in &g.rows {
                let m = &row.row.metrics;
                let name = match row.row.variant.change {
                    Change::Gaussians(_) => format!("{}, {}", g.material, row.row.variant.name),
                    _ => row.row.variant.name.to_string(),
                };
                s += &format!(
                    "| | {name} | {:.5} | {:.2} % | {:.4} | {:.4} | {:.4} | {:.1} | {:.1} |\n",
                    m.rmse,
                    100.0 * m.mean_relative_error,
                    m.max_error,
                    m.p99_error,
                    m.flip_mean,
                    row.row.frame_ms,
                    row.row.wall_ms
                );
            }
        }
    }
    s
}

/// Prints the table and, per scene, the baseline columns: the reference, texture space and the
/// screen method (scene settings), ms per frame.
pub fn print(report: &AccuracyReport) {
    println!();
    println!(
        "== accuracy against the brute-force reference at {}x{} (reference quality {}; {} warm-up \
         + {} counted frame(s) per row; {}) ==",
        report.width,
        report.height,
        report.reference_quality,
        report.warmup,
        report.frames,
        report.metrics
    );
    print!("{}", markdown(report));
    for sc in &report.scenes {
        let Some(g) = sc.groups.first() else { continue };
        let find = |method: &str| {
            g.rows.iter().find(|r| {
                r.method == method
                    && matches!(r.row.variant.change, Change::None | Change::ScreenSpace)
            })
        };
        println!();
        println!(
            "frame time at {}x{}: scene {} (scene settings), wall ms (GPU ms)",
            report.width, report.height, sc.name
        );
        println!(
            "  {:>28} {:>22} {:>22}",
            format!("reference (CPU, {} thr.)", g.reference.threads),
            "texture space",
            "screen space"
        );
        let cell = |r: Option<&AccuracyRow>| {
            r.map_or("-".to_string(), |r| {
                format!("{:.1} ({:.1})", r.row.wall_ms, r.row.frame_ms)
            })
        };
        println!(
            "  {:>28} {:>22} {:>22}",
            format!("{:.0}", g.reference.frame_ms),
            cell(find("texture")),
            cell(find("screen"))
        );
    }
}
