//! `skin bench`: frame rate of the skin renderer over resolution rows x lighting configurations
//! (the paper's table, REFERENCE.md s. 4), per-pass GPU times, floors (a copy pass and an empty
//! frame), the irradiance-size scaling exponent, CPU record time, device memory and a
//! zero-allocation check; or, with `--compare A B`, two variants of the render settings
//! interleaved frame by frame and their ratio B / A per pair.
//!
//! The copy floor runs inside every cell, after each of its frames, so each texture-space pass is
//! judged by the ratio to the floor measured right after it (median and spread over the frames:
//! `skin_render::bench::paired_ratio`), not by a floor measured at another time under other load.
//!
//! fps is from the wall time of `Renderer::render` (build, record, submit, wait, timestamp
//! readback: what a user sees); the GPU time is the sum of the frame's timestamp scopes. Both are
//! medians over the counted frames, after the warm-up frames (which allocate the transients).
//!
//! Then each cell runs the engine path: frames submitted with `Renderer::submit` and 2 frames in
//! flight into the bench's own images, never waiting for the frame just submitted. It reports the
//! CPU cost of recording a frame (median ms), the interval between submissions (pipelined fps),
//! and per steady-state frame the device memory allocations and blocking calls (both must be 0;
//! the waits for frame N - 2 before reusing its slot are the contract, counted apart).
//!
//! After the tables, unless `--no-accuracy`, the accuracy rows of issue 9 (`cmd_bench_accuracy`):
//! each real-time variant against the brute-force reference at a small size, with its frame time,
//! and the reference's own time per frame as the baseline column.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context as _};
use serde::Serialize;
use skin_render::bench::{
    self, configure, paired_ratio, power_law_fit, CopyFloor, LightConfig, PowerFit, Resolution,
    Spread, Variant,
};
use skin_render::harness::median_timings;
use skin_render::renderer::{FrameOptions, FrameTarget, ImageState, Renderer};
use skin_render::scene::RenderMethod;
use skin_render::Scene;
use skin_vk::{vk, BlockingWait, Context, ImageDesc};

use crate::cmd_bench_accuracy::{self as accuracy, AccuracyPlan, AccuracyReport};
use crate::cmd_render::{load_scene, open_context};

#[derive(clap::Args)]
pub struct Args {
    /// Scene file (TOML, read on top of the default scene). Without it: the default scene (the
    /// Lee Perry-Smith head scan in assets/lpshead).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Lighting configuration (repeatable): env, 1light, 1light-tsm, 2light-tsm. Default: all four.
    #[arg(long = "config", value_name = "NAME")]
    configs: Vec<String>,
    /// Rendering method (repeatable): texture (d'Eon et al. 2007), screen (Jimenez et al. 2015).
    /// Default: both, timed in the same run; the screen method's columns are named `screen CONFIG`.
    #[arg(long = "method", value_name = "NAME", value_enum)]
    methods: Vec<BenchMethod>,
    /// Counted frames per cell (default 5; 1 with --quick, 3 with --quick --compare).
    #[arg(long)]
    frames: Option<u32>,
    /// Warm-up frames per cell, not counted (default 2: frame 0 allocates the transients, frame 1
    /// is the first whose graph matches the steady state's, so frame 2 on reuse the cached plan).
    #[arg(long)]
    warmup: Option<u32>,
    /// Vulkan device: index or part of its name.
    #[arg(long)]
    device: Option<String>,
    /// Write every number of the tables here.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write an SVG bar chart of the per-pass GPU breakdown here.
    #[arg(long)]
    chart: Option<PathBuf>,
    /// Smoke run: one 128x128 row (irradiance and shadow 128), scaling 64..256, default scene only.
    #[arg(long)]
    quick: bool,
    /// Resolution row (repeatable): paper (1024x1024, irradiance and shadow maps 1024), high
    /// (1920x1080, 2048). Default: both (`--quick`: its own 128 row).
    #[arg(
        long = "row",
        value_name = "NAME",
        value_enum,
        conflicts_with = "quick"
    )]
    rows: Vec<BenchRow>,
    /// Instead of the table: two variants of the scene's render settings, rendered interleaved
    /// (A, B, B, A, ...) at the first row with the fullest configuration, and their ratio B / A per
    /// pair with its spread. Each is `key=value[,key=value...]` (keys tsm, stretch, seams,
    /// specular, reduced_blur, lean_chain: on/off; irradiance_size, shadow_size: texels; aliasing: on/off, the
    /// renderer's aliasing of the frame graph's transients; accumulate: on/off, the final pass's
    /// sum accumulated during the blur chain; tiled_blur: on/off, the blur chain's passes from
    /// workgroup-shared tiles, off by default; texture_shadows: on/off, the final pass's specular
    /// shadows from the irradiance pass's texture-space visibility; fold_accumulate: on/off, each
    /// share of the accumulated sum added by the next blur U pass, off by default) or `scene` for the scene as it
    /// is.
    #[arg(long, num_args = 2, value_names = ["A", "B"])]
    compare: Vec<String>,
    /// Run with the Khronos validation layer and synchronization validation (slow; timings are
    /// then not representative).
    #[arg(long)]
    validate: bool,
    /// Skip the accuracy rows (each variant against the brute-force reference; the references
    /// take most of their time: tens of seconds to minutes per scene on a 2-core CPU).
    #[arg(long, conflicts_with = "accuracy_only")]
    no_accuracy: bool,
    /// Only the accuracy rows, not the timing table: the README's accuracy table in one command.
    #[arg(long, conflicts_with_all = ["compare", "rows"])]
    accuracy_only: bool,
    /// Output size of the accuracy rows, square (default 128; 64 with --quick). The references'
    /// cost grows with the pixels.
    #[arg(long, value_name = "N")]
    accuracy_size: Option<u32>,
    /// Reference quality of the accuracy rows (default 1: within 0.013 % RMSE of 4x the points;
    /// 0.25 with --quick).
    #[arg(long, value_name = "Q")]
    accuracy_quality: Option<f32>,
    /// Physical preset of the Gaussian-count rows (4, 6 and 8 Gaussians, against the reference of
    /// that material).
    #[arg(long, value_name = "PRESET", default_value = "skin1")]
    accuracy_gaussians: String,
    /// Write each accuracy reference and variant image here (32-bit float EXR).
    #[arg(long, value_name = "DIR")]
    accuracy_images: Option<PathBuf>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum BenchRow {
    Paper,
    High,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum BenchMethod {
    Texture,
    Screen,
}

/// A column of the tables: a lighting configuration rendered with one method.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Column {
    config: LightConfig,
    method: BenchMethod,
}

impl Column {
    /// The configuration's name for texture space, `screen NAME` for the screen method.
    fn name(self) -> &'static str {
        match (self.method, self.config) {
            (BenchMethod::Texture, c) => c.name(),
            (BenchMethod::Screen, LightConfig::Env) => "screen env",
            (BenchMethod::Screen, LightConfig::OneLight) => "screen 1light",
            (BenchMethod::Screen, LightConfig::OneLightTsm) => "screen 1light-tsm",
            (BenchMethod::Screen, LightConfig::TwoLightTsm) => "screen 2light-tsm",
        }
    }

    fn render_method(self) -> RenderMethod {
        match self.method {
            BenchMethod::Texture => RenderMethod::Texture,
            BenchMethod::Screen => RenderMethod::Screen,
        }
    }
}

const RGBA16F: vk::Format = vk::Format::R16G16B16A16_SFLOAT;

/// Copy-floor runs after each frame of a cell (their median is that frame's floor sample): the
/// floor costs a few % of a frame, so several runs per frame make it as well measured as the
/// passes it judges.
const FLOOR_RUNS_PER_FRAME: usize = 5;

const MIB: f64 = 1024.0 * 1024.0;

/// The build this binary is (from build.rs): cargo's profile family and opt-level.
const BUILD_PROFILE: &str = env!("SKIN_BUILD_PROFILE");
const BUILD_OPT_LEVEL: &str = env!("SKIN_BUILD_OPT_LEVEL");

fn build_description() -> String {
    format!(
        "{} profile (skin crates at opt-level {BUILD_OPT_LEVEL}, debug assertions {}; see \
         [profile.*] in Cargo.toml for the dependencies)",
        if BUILD_PROFILE == "release" {
            "release"
        } else {
            "dev"
        },
        if cfg!(debug_assertions) { "on" } else { "off" }
    )
}

const FPS_SOURCE: &str = "fps = 1000 / median wall ms of Renderer::render (graph build + record + \
    submit + fence wait + timestamp readback); GPU ms = median of the sum of the frame's \
    timestamp scopes";

// ---------------------------------------------------------------------------------------------
// Report (serialised as --json; the printed tables are made from it)

#[derive(Serialize)]
struct Report {
    device: DeviceJson,
    build: String,
    machine: Machine,
    frames: u32,
    warmup: u32,
    quick: bool,
    validation: bool,
    fps_source: &'static str,
    configs: Vec<ConfigJson>,
    rows: Vec<RowJson>,
    scenes: Vec<SceneReport>,
    skipped: Vec<String>,
    floors: Floors,
    /// The accuracy rows (`cmd_bench_accuracy`); absent with `--no-accuracy`.
    accuracy: Option<AccuracyReport>,
    /// Sum over all cells of the allocations made during counted frames (must be 0).
    allocation_growth_total: u64,
    allocation_count_at_end: u64,
    elapsed_s: f64,
}

#[derive(Serialize)]
struct DeviceJson {
    name: String,
    driver_name: String,
    driver_info: String,
    api_version: String,
    device_type: String,
}

#[derive(Serialize)]
struct Machine {
    cpus: usize,
    cpu_model: String,
    /// `/proc/loadavg` when the bench started and ended (other load skews a CPU device's times).
    load_average_start: String,
    load_average_end: String,
}

#[derive(Serialize)]
struct ConfigJson {
    name: &'static str,
    lights: usize,
    tsm: bool,
}

#[derive(Serialize)]
struct RowJson {
    name: &'static str,
    width: u32,
    height: u32,
    irradiance_size: u32,
    shadow_size: u32,
}

#[derive(Serialize)]
struct SceneReport {
    name: String,
    label: String,
    scene_lights: usize,
    cells: Vec<Cell>,
    scaling: Option<Scaling>,
}

#[derive(Serialize, Clone)]
struct Cell {
    row: &'static str,
    /// The column: the configuration's name, `screen NAME` for the screen method.
    config: &'static str,
    /// `texture` or `screen`.
    method: &'static str,
    width: u32,
    height: u32,
    irradiance_size: u32,
    shadow_size: u32,
    lights: usize,
    tsm: bool,
    frames: usize,
    wall_ms: f64,
    fps_wall: f64,
    gpu_ms: f64,
    fps_gpu: f64,
    cpu_record_ms: f64,
    submit_wait_ms: f64,
    /// Sum of the passes at irradiance size (irradiance with the stretch map, dilate, blurs), ms.
    texture_space_gpu_ms: f64,
    /// Texture-space passes over the interleaved copy floor (per-frame ratio, median and spread);
    /// `None` for the screen method, which has no texture-space pass.
    texture_space_x_copy_floor: Option<Spread>,
    /// The copy floor at this cell's irradiance size, run interleaved with its frames.
    copy_floor: CellFloor,
    /// The raster floor, run interleaved with the cell's frames.
    raster_floor: RasterFloor,
    pass_ms: Vec<PassMs>,
    /// Device memory the renderer holds after its warm-up frames (its own resources and the frame
    /// graph's pooled transients): allocated bytes, and the memory blocks they occupy.
    device_memory_bytes: u64,
    device_memory_reserved_bytes: u64,
    /// Texel bytes of the frame graph's images (`Renderer::graph_memory`): transients as
    /// allocated (aliased where lifetimes allow) plus the imported target.
    graph_image_bytes: u64,
    /// The graph's transients with one device image each, plus the target.
    graph_image_unaliased_bytes: u64,
    allocations_before: u64,
    allocations_after: u64,
    allocation_growth: u64,
    graph_cache_hits: usize,
    wall_ms_samples: Vec<f64>,
    gpu_ms_samples: Vec<f64>,
    /// The engine path: frames in flight through `Renderer::submit`.
    pipelined: Pipelined,
}

#[derive(Serialize, Clone)]
struct Pipelined {
    frames_in_flight: usize,
    /// Counted frames (after one warm-up frame per slot).
    frames: usize,
    /// CPU time to record a frame (`RecordedFrame::cpu_record_ms`: checks, slot update, graph
    /// build, cached compile, recording; not the wait for the slot), median ms.
    record_cpu_ms: f64,
    record_cpu_ms_samples: Vec<f64>,
    /// Wall time between consecutive submissions, median ms (the frame rate a loop that never
    /// waits for its own frame gets), and its fps.
    interval_ms: f64,
    fps: f64,
    allocations_per_frame: f64,
    blocking_calls_per_frame: f64,
    /// Waits for frame N - frames_in_flight before reusing its slot (when the CPU ran ahead).
    slot_reuse_waits_per_frame: f64,
    /// `Counters` of the counted frames, as text.
    counters: String,
}

#[derive(Serialize, Clone)]
struct PassMs {
    name: String,
    ms: f64,
    /// Texture-space passes: median over the counted frames of this pass's GPU ms over the copy
    /// floor's GPU ms run right after it (same irradiance size).
    x_copy_floor: Option<f64>,
    /// Half the interquartile range of those per-frame ratios over their median.
    x_copy_floor_spread: Option<f64>,
    /// The camera-space mesh passes (`final`, `screen_final`): median over the counted frames of
    /// this pass's GPU ms over the raster floor's run right after that frame.
    x_raster_floor: Option<f64>,
    x_raster_floor_spread: Option<f64>,
}

/// The raster floor of a cell (`Renderer::set_raster_floor`): one floor frame after every frame
/// of the cell, its `raster_floor` pass timed.
#[derive(Serialize, Clone)]
struct RasterFloor {
    /// GPU ms of the pass, one sample per counted frame, and their spread.
    gpu_ms: Spread,
    gpu_ms_per_frame: Vec<f64>,
}

/// Runs the raster floor frame after a frame of `renderer`; its pass's GPU ms.
fn raster_floor_ms(ctx: &Context, renderer: &mut Renderer, frame: u32) -> anyhow::Result<f64> {
    renderer.set_raster_floor(true);
    let out = renderer.render(ctx, frame, FrameOptions::default());
    renderer.set_raster_floor(false);
    let out = out.context("the raster floor frame")?;
    out.pass_ms
        .iter()
        .find(|(name, _)| name == "raster_floor")
        .map(|(_, ms)| *ms)
        .context("no timestamp scope named raster_floor")
}

/// The passes that rasterise the mesh from the camera into the target (judged against the
/// raster floor).
fn is_camera_mesh_pass(pass: &str) -> bool {
    pass == "final" || pass == "screen_final"
}

#[derive(Serialize, Clone)]
struct CellFloor {
    size: u32,
    /// GPU ms of `copy.comp` at `size`: one sample per counted frame (the median of
    /// `FLOOR_RUNS_PER_FRAME` runs right after that frame), and their spread.
    gpu_ms: Spread,
    gpu_ms_per_frame: Vec<f64>,
    wall_ms: f64,
}

#[derive(Serialize)]
struct Scaling {
    row: &'static str,
    config: &'static str,
    points: Vec<ScalePoint>,
    wall: FitJson,
    gpu: FitJson,
    texture_space_gpu: FitJson,
}

#[derive(Serialize)]
struct ScalePoint {
    irradiance_size: u32,
    texels: u64,
    wall_ms: f64,
    gpu_ms: f64,
    texture_space_gpu_ms: f64,
    /// Whether this point is a table cell (reused) or was benched for the sweep.
    from_table: bool,
    allocation_growth: u64,
}

#[derive(Serialize)]
struct FitJson {
    exponent: f64,
    coefficient: f64,
    r_squared: f64,
}

impl From<PowerFit> for FitJson {
    fn from(f: PowerFit) -> Self {
        FitJson {
            exponent: f.exponent,
            coefficient: f.coefficient,
            r_squared: f.r_squared,
        }
    }
}

/// Floors measured once per run; the copy floor is measured per cell (`Cell::copy_floor`).
#[derive(Serialize)]
struct Floors {
    empty_frame_ms: f64,
    empty_frame_samples: Vec<f64>,
}

// ---------------------------------------------------------------------------------------------
// Plan

struct Plan {
    scenes: Vec<(String, Scene)>,
    skipped: Vec<String>,
    rows: Vec<Resolution>,
    configs: Vec<LightConfig>,
    methods: Vec<BenchMethod>,
    /// Irradiance sizes of the scaling sweep (at the first row, the last config).
    scaling: Vec<u32>,
    frames: u32,
    warmup: u32,
    /// `--compare A B`.
    compare: Option<(Variant, Variant)>,
    /// The accuracy rows, unless `--no-accuracy` (or `--compare`).
    accuracy: Option<AccuracyPlan>,
    /// `--accuracy-only`: no timing table.
    accuracy_only: bool,
}

impl Plan {
    fn from_args(args: &Args) -> anyhow::Result<Plan> {
        let frames = args
            .frames
            .unwrap_or(match (args.quick, args.compare.is_empty()) {
                (true, true) => 1,
                (true, false) => 3,
                (false, _) => 5,
            });
        if !(1..=10_000).contains(&frames) {
            bail!("--frames {frames} is out of range 1..=10000");
        }
        let warmup = args.warmup.unwrap_or(2);
        if !(1..=1000).contains(&warmup) {
            bail!(
                "--warmup {warmup} is out of range 1..=1000 (the first frame of a configuration \
                 allocates its transients, so at least one frame must not be counted)"
            );
        }
        let mut configs = Vec::new();
        for name in &args.configs {
            let c = LightConfig::parse(name).with_context(|| format!("--config {name}"))?;
            if !configs.contains(&c) {
                configs.push(c);
            }
        }
        if configs.is_empty() {
            configs = LightConfig::ALL.to_vec();
        }
        let mut methods = Vec::new();
        for &m in &args.methods {
            if !methods.contains(&m) {
                methods.push(m);
            }
        }
        if methods.is_empty() {
            methods = vec![BenchMethod::Texture, BenchMethod::Screen];
        }
        let skipped = Vec::new();
        let compare = match args.compare.as_slice() {
            [] => None,
            [a, b] => Some((Variant::parse(a)?, Variant::parse(b)?)),
            more => bail!(
                "--compare takes two variants, A and B, once; got {}",
                more.len()
            ),
        };
        let scenes = match &args.scene {
            Some(path) => vec![(
                path.display().to_string(),
                load_scene(&args.scene, None, None, None)?,
            )],
            None => vec![("default".to_string(), Scene::default_scene()?)],
        };
        let (rows, scaling) = if args.quick {
            (vec![bench::QUICK], vec![64, 128, 256])
        } else {
            let mut rows = Vec::new();
            for r in &args.rows {
                let row = match r {
                    BenchRow::Paper => bench::PAPER,
                    BenchRow::High => bench::HIGH,
                };
                if !rows.contains(&row) {
                    rows.push(row);
                }
            }
            if rows.is_empty() {
                rows = vec![bench::PAPER, bench::HIGH];
            }
            // Issue 12's target range for texture-space time ~ texels^b.
            (rows, vec![512, 1024, 2048])
        };
        let accuracy = if args.no_accuracy || compare.is_some() {
            None
        } else {
            // The benched scene; without --scene also the procedural head, whose UV islands and
            // ear flaps are built to show seams, stretch and TSM (--quick: the default scene).
            let mut acc_scenes = scenes.clone();
            if args.scene.is_none() && !args.quick {
                let path = skin_render::scene::default_scene_dir().join("procedural-head.toml");
                acc_scenes.push(("procedural head".to_string(), Scene::load(&path)?));
            }
            Some(AccuracyPlan::new(
                &acc_scenes,
                args.accuracy_size
                    .unwrap_or(if args.quick { 64 } else { 128 }),
                args.quick.then_some(128),
                args.accuracy_quality
                    .unwrap_or(if args.quick { 0.25 } else { 1.0 }),
                &args.accuracy_gaussians,
                warmup,
                frames,
                args.accuracy_images.clone(),
            )?)
        };
        Ok(Plan {
            scenes,
            skipped,
            rows,
            configs,
            methods,
            scaling,
            frames,
            warmup,
            compare,
            accuracy,
            accuracy_only: args.accuracy_only,
        })
    }

    /// The config the scaling sweep and the x-floor column use: the fullest one benched.
    fn full_config(&self) -> LightConfig {
        *self.configs.last().expect("at least one config")
    }

    /// The table's columns: every configuration with each method, texture space first.
    fn columns(&self) -> Vec<Column> {
        self.methods
            .iter()
            .flat_map(|&method| {
                self.configs
                    .iter()
                    .map(move |&config| Column { config, method })
            })
            .collect()
    }

    fn cell_count(&self) -> usize {
        let extra = self
            .scaling
            .iter()
            .filter(|&&s| s != self.rows[0].irradiance_size)
            .count();
        self.scenes.len() * (self.rows.len() * self.columns().len() + extra)
    }
}

// ---------------------------------------------------------------------------------------------
// Running

pub fn run(args: Args) -> anyhow::Result<()> {
    let plan = Plan::from_args(&args)?;
    let ctx = open_context("skin bench", args.validate, &args.device)?;
    if !args.compare.is_empty() {
        let result = compare(&ctx, &plan, &args);
        let finished = ctx.finish().context("Vulkan teardown");
        result?;
        return finished;
    }
    let result = bench_all(&ctx, &plan, &args);
    // Tear down even when a frame failed, so leaks and validation messages are reported once.
    let finished = ctx.finish().context("Vulkan teardown");
    let report = result?;
    finished?;
    let stalls: Vec<String> = report
        .scenes
        .iter()
        .flat_map(|s| s.cells.iter().map(move |c| (s, c)))
        .filter(|(_, c)| {
            c.pipelined.allocations_per_frame != 0.0 || c.pipelined.blocking_calls_per_frame != 0.0
        })
        .map(|(s, c)| {
            format!(
                "{}/{}/{}: {}",
                s.name, c.row, c.config, c.pipelined.counters
            )
        })
        .collect();
    if !stalls.is_empty() {
        bail!(
            "steady-state pipelined frames allocated or blocked: {}",
            stalls.join("; ")
        );
    }
    if report.allocation_growth_total != 0 {
        bail!(
            "steady-state frames allocated GPU memory: {} allocation(s) during counted frames \
             (see the cells marked FAIL above)",
            report.allocation_growth_total
        );
    }
    Ok(())
}

struct Progress {
    done: usize,
    total: usize,
}

impl Progress {
    fn step(&mut self, what: &str, plan: &Plan) {
        self.done += 1;
        eprintln!(
            "bench [{:>2}/{}] {what}: {} warm-up + {} counted frame(s)",
            self.done, self.total, plan.warmup, plan.frames
        );
    }
}

fn bench_all(ctx: &Context, plan: &Plan, args: &Args) -> anyhow::Result<Report> {
    let started = Instant::now();
    let info = ctx.device_info();
    let report_device = DeviceJson {
        name: info.name.clone(),
        driver_name: info.driver_name.clone(),
        driver_info: info.driver_info.clone(),
        api_version: info.api_version_string(),
        device_type: format!("{:?}", info.device_type),
    };
    let machine = Machine {
        cpus: std::thread::available_parallelism().map_or(0, |n| n.get()),
        cpu_model: cpu_model(),
        load_average_start: load_average(),
        load_average_end: String::new(),
    };
    print_header(&report_device, &machine, plan, args);
    for s in &plan.skipped {
        eprintln!("!!!!!!!! {s}");
        println!("!!!!!!!! {s}");
    }

    // The copy floor runs inside every cell, interleaved with its frames; the empty frame here.
    let mut empty = Vec::new();
    let empty_frames = if plan.accuracy_only {
        0
    } else {
        eprintln!("bench floor: empty frame");
        plan.warmup + plan.frames
    };
    for i in 0..empty_frames {
        let ms = bench::empty_frame_ms(ctx)?;
        if i >= plan.warmup {
            empty.push(ms);
        }
    }
    let floors = Floors {
        empty_frame_ms: bench::median(&empty).unwrap_or(f64::NAN),
        empty_frame_samples: empty,
    };

    let mut progress = Progress {
        done: 0,
        total: plan.cell_count(),
    };
    let mut scenes = Vec::new();
    let table_scenes = if plan.accuracy_only {
        &[][..]
    } else {
        &plan.scenes[..]
    };
    for (name, scene) in table_scenes {
        let mut cells = Vec::new();
        for row in &plan.rows {
            for column in plan.columns() {
                progress.step(
                    &format!(
                        "scene {name}, row {} ({}x{}, irradiance {}, shadow {}), config {}",
                        row.name,
                        row.width,
                        row.height,
                        row.irradiance_size,
                        row.shadow_size,
                        column.name()
                    ),
                    plan,
                );
                let cell = bench_cell(ctx, scene, row, column, plan).with_context(|| {
                    format!("scene {name}, row {}, {}", row.name, column.name())
                })?;
                cells.push(cell);
            }
        }
        let scaling = scaling(ctx, name, scene, &cells, plan, &mut progress)?;
        let report = SceneReport {
            name: name.clone(),
            label: scene.label.clone(),
            scene_lights: scene.lights.len(),
            cells,
            scaling,
        };
        print_scene(&report, plan);
        scenes.push(report);
    }
    if !plan.accuracy_only {
        print_floors(&floors, &scenes);
    }
    let accuracy = match &plan.accuracy {
        Some(a) => {
            let report = accuracy::run(ctx, a)?;
            accuracy::print(&report);
            Some(report)
        }
        None => None,
    };

    // Table cells plus the sweep's own cells (reused points are already counted).
    let growth: u64 = scenes
        .iter()
        .map(|s| {
            let sweep = s.scaling.iter().flat_map(|sc| &sc.points);
            s.cells.iter().map(|c| c.allocation_growth).sum::<u64>()
                + sweep
                    .filter(|p| !p.from_table)
                    .map(|p| p.allocation_growth)
                    .sum::<u64>()
        })
        .sum();
    let mut machine = machine;
    machine.load_average_end = load_average();
    println!("load average at the end: {}", machine.load_average_end);
    let report = Report {
        device: report_device,
        build: build_description(),
        machine,
        frames: plan.frames,
        warmup: plan.warmup,
        quick: args.quick,
        validation: args.validate,
        fps_source: FPS_SOURCE,
        configs: plan
            .configs
            .iter()
            .map(|c| ConfigJson {
                name: c.name(),
                lights: c.light_count(),
                tsm: c.tsm(),
            })
            .collect(),
        rows: plan
            .rows
            .iter()
            .map(|r| RowJson {
                name: r.name,
                width: r.width,
                height: r.height,
                irradiance_size: r.irradiance_size,
                shadow_size: r.shadow_size,
            })
            .collect(),
        scenes,
        skipped: plan.skipped.clone(),
        floors,
        accuracy,
        allocation_growth_total: growth,
        allocation_count_at_end: ctx.allocation_count(),
        elapsed_s: started.elapsed().as_secs_f64(),
    };
    if !plan.accuracy_only {
        print_allocations(&report);
    }
    println!("bench took {:.0} s", report.elapsed_s);
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&report)?;
        skin_io::write_atomic(path, text.as_bytes()).context("--json")?;
        println!("wrote {}", path.display());
    }
    if let Some(path) = &args.chart {
        skin_io::write_atomic(path, chart_svg(&report).as_bytes()).context("--chart")?;
        println!("wrote {}", path.display());
    }
    Ok(report)
}

/// The copy floor at one size, run `FLOOR_RUNS_PER_FRAME` times after each frame of a cell.
struct InterleavedFloor {
    floor: CopyFloor,
    gpu_per_frame: Vec<f64>,
    wall: Vec<f64>,
}

impl InterleavedFloor {
    fn new(ctx: &Context, size: u32) -> anyhow::Result<InterleavedFloor> {
        Ok(InterleavedFloor {
            floor: CopyFloor::new(ctx, size)?,
            gpu_per_frame: Vec::new(),
            wall: Vec::new(),
        })
    }

    /// Runs the floor after a frame; `counted` keeps the median of the runs as its sample.
    fn after_frame(&mut self, ctx: &Context, counted: bool) -> anyhow::Result<()> {
        let mut gpu = Vec::with_capacity(FLOOR_RUNS_PER_FRAME);
        for _ in 0..FLOOR_RUNS_PER_FRAME {
            let s = self.floor.run(ctx)?;
            gpu.push(s.gpu_ms);
            if counted {
                self.wall.push(s.wall_ms);
            }
        }
        if counted {
            self.gpu_per_frame
                .push(bench::median(&gpu).unwrap_or(f64::NAN));
        }
        Ok(())
    }

    fn report(&self) -> anyhow::Result<CellFloor> {
        Ok(CellFloor {
            size: self.floor.size(),
            gpu_ms: Spread::of(&self.gpu_per_frame).context("no copy-floor samples")?,
            gpu_ms_per_frame: self.gpu_per_frame.clone(),
            wall_ms: bench::median(&self.wall).unwrap_or(f64::NAN),
        })
    }

    fn destroy(self, ctx: &Context) {
        self.floor.destroy(ctx);
    }
}

fn is_texture_space(pass: &str) -> bool {
    !(pass.starts_with("tsm") || pass == "final" || pass.starts_with("screen"))
}

/// The texture-space blur passes (compared with the copy floor at the irradiance size; the
/// screen method's blurs run at the target's size).
fn is_blur(pass: &str) -> bool {
    pass.contains("blur") && !pass.starts_with("screen")
}

fn bench_cell(
    ctx: &Context,
    scene: &Scene,
    row: &Resolution,
    column: Column,
    plan: &Plan,
) -> anyhow::Result<Cell> {
    let mut configured = configure(scene, row, column.config)?;
    configured.render.method = column.render_method();
    let mut floor = InterleavedFloor::new(ctx, row.irradiance_size)?;
    let memory_before = ctx.device_memory();
    let mut renderer = match Renderer::new(ctx, &configured) {
        Ok(r) => r,
        Err(e) => {
            floor.destroy(ctx);
            return Err(e.into());
        }
    };
    let result = (|| -> anyhow::Result<Cell> {
        let options = FrameOptions::default();
        let mut graph = renderer.graph_memory();
        for f in 0..plan.warmup {
            renderer.render(ctx, f, options)?;
            graph = renderer.graph_memory();
            floor.after_frame(ctx, false)?;
            raster_floor_ms(ctx, &mut renderer, f)?;
        }
        let memory = ctx.device_memory();
        let allocations_before = ctx.allocation_count();
        let mut raster = Vec::new();
        let (mut wall, mut gpu, mut record, mut submit, mut passes) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut hits = 0;
        for f in 0..plan.frames {
            let t = Instant::now();
            let out = renderer.render(ctx, plan.warmup + f, options)?;
            wall.push(t.elapsed().as_secs_f64() * 1e3);
            floor.after_frame(ctx, true)?;
            raster.push(raster_floor_ms(ctx, &mut renderer, plan.warmup + f)?);
            gpu.push(out.pass_ms.iter().map(|(_, ms)| ms).sum::<f64>());
            record.push(out.cpu_record_ms);
            submit.push(out.submit_wait_ms);
            hits += usize::from(out.graph_cache_hit);
            passes.push(out.pass_ms);
        }
        let allocations_after = ctx.allocation_count();
        let pipelined = pipelined_frames(ctx, &mut renderer, &configured, plan)?;
        let median = |v: &[f64]| bench::median(v).unwrap_or(f64::NAN);
        let copy_floor = floor.report()?;
        let per_frame = |name: &str| -> Vec<f64> {
            passes
                .iter()
                .map(|p| p.iter().filter(|(n, _)| n == name).map(|(_, ms)| ms).sum())
                .collect()
        };
        let mut pass_ms = Vec::new();
        for (name, ms) in median_timings(&passes) {
            let x = if is_texture_space(&name) {
                Some(paired_ratio(
                    &per_frame(&name),
                    &copy_floor.gpu_ms_per_frame,
                )?)
            } else {
                None
            };
            let xr = if is_camera_mesh_pass(&name) {
                Some(paired_ratio(&per_frame(&name), &raster)?)
            } else {
                None
            };
            pass_ms.push(PassMs {
                x_copy_floor: x.map(|x| x.median),
                x_copy_floor_spread: x.map(|x| x.relative_half_iqr()),
                x_raster_floor: xr.map(|x| x.median),
                x_raster_floor_spread: xr.map(|x| x.relative_half_iqr()),
                name,
                ms,
            });
        }
        let texture_space: Vec<f64> = passes
            .iter()
            .map(|p| {
                p.iter()
                    .filter(|(n, _)| is_texture_space(n))
                    .map(|(_, ms)| ms)
                    .sum()
            })
            .collect();
        let (wall_ms, gpu_ms) = (median(&wall), median(&gpu));
        Ok(Cell {
            row: row.name,
            config: column.name(),
            method: match column.method {
                BenchMethod::Texture => "texture",
                BenchMethod::Screen => "screen",
            },
            width: row.width,
            height: row.height,
            irradiance_size: row.irradiance_size,
            shadow_size: row.shadow_size,
            lights: configured.lights.len(),
            tsm: configured.render.tsm,
            frames: wall.len(),
            wall_ms,
            fps_wall: 1e3 / wall_ms,
            gpu_ms,
            fps_gpu: 1e3 / gpu_ms,
            cpu_record_ms: median(&record),
            submit_wait_ms: median(&submit),
            texture_space_gpu_ms: median(&texture_space),
            texture_space_x_copy_floor: match column.method {
                BenchMethod::Texture => {
                    Some(paired_ratio(&texture_space, &copy_floor.gpu_ms_per_frame)?)
                }
                BenchMethod::Screen => None,
            },
            copy_floor,
            raster_floor: RasterFloor {
                gpu_ms: Spread::of(&raster).context("no raster-floor samples")?,
                gpu_ms_per_frame: raster,
            },
            pass_ms,
            device_memory_bytes: memory
                .allocated_bytes
                .saturating_sub(memory_before.allocated_bytes),
            graph_image_bytes: graph.transient_bytes + graph.imported_bytes,
            graph_image_unaliased_bytes: graph.unaliased_transient_bytes + graph.imported_bytes,
            device_memory_reserved_bytes: memory
                .reserved_bytes
                .saturating_sub(memory_before.reserved_bytes),
            allocations_before,
            allocations_after,
            allocation_growth: allocations_after - allocations_before,
            graph_cache_hits: hits,
            wall_ms_samples: wall,
            gpu_ms_samples: gpu,
            pipelined,
        })
    })();
    renderer.destroy(ctx);
    floor.destroy(ctx);
    let cell = result?;
    let p = &cell.pipelined;
    if p.allocations_per_frame != 0.0 || p.blocking_calls_per_frame != 0.0 {
        eprintln!(
            "!!!!!!!! FAIL: {} / {}: steady-state pipelined frames made {} allocation(s) and {} \
             blocking call(s) per frame ({})",
            row.name, cell.config, p.allocations_per_frame, p.blocking_calls_per_frame, p.counters
        );
    }
    if cell.allocation_growth != 0 {
        eprintln!(
            "!!!!!!!! FAIL: {} / {}: allocation_count grew {} -> {} during counted frames",
            row.name, cell.config, cell.allocations_before, cell.allocations_after
        );
    }
    Ok(cell)
}

/// The engine path: one warm-up frame per slot, then `plan.frames` frames submitted with frames
/// in flight into two images of the bench's, never waiting for the frame just submitted.
fn pipelined_frames(
    ctx: &Context,
    renderer: &mut Renderer,
    scene: &Scene,
    plan: &Plan,
) -> anyhow::Result<Pipelined> {
    let n = renderer.frames_in_flight();
    let (images, mut targets) = frame_targets(ctx, n, scene.camera.width, scene.camera.height)?;
    let result = (|| -> anyhow::Result<Pipelined> {
        let (mut record, mut interval) = (Vec::new(), Vec::new());
        let mut before = ctx.counters();
        let mut last_submit = Instant::now();
        let frames = n + plan.frames as usize;
        for i in 0..frames {
            if i == n {
                before = ctx.counters();
            }
            let frame = renderer.next_frame_index();
            let slot = renderer.frames_in_flight();
            let target = &mut targets[(frame % slot as u64) as usize];
            let rec = renderer.submit(ctx, target, frame, &[], &[])?;
            let now = Instant::now();
            target.initial = ImageState::TRANSFER_SRC;
            if i >= n {
                record.push(rec.cpu_record_ms);
                interval.push((now - last_submit).as_secs_f64() * 1e3);
            }
            last_submit = now;
        }
        let d = ctx.counters().since(&before);
        let counted = plan.frames as f64;
        let median = |v: &[f64]| bench::median(v).unwrap_or(f64::NAN);
        let interval_ms = median(&interval);
        Ok(Pipelined {
            frames_in_flight: n,
            frames: plan.frames as usize,
            record_cpu_ms: median(&record),
            record_cpu_ms_samples: record,
            interval_ms,
            fps: 1e3 / interval_ms,
            allocations_per_frame: d.allocations as f64 / counted,
            blocking_calls_per_frame: d.blocking_calls() as f64 / counted,
            slot_reuse_waits_per_frame: d.waits(BlockingWait::SlotReuseFence) as f64 / counted,
            counters: d.to_string(),
        })
    })();
    let drained = renderer.wait_submitted(ctx);
    images.into_iter().for_each(|i| ctx.destroy_image(i));
    let p = result?;
    drained?;
    Ok(p)
}

/// `n` RGBA16F images of `w` x `h` to render into (colour attachment, transfer source) and
/// their frame targets, starting undefined and left in `TRANSFER_SRC`.
pub(crate) fn frame_targets(
    ctx: &Context,
    n: usize,
    w: u32,
    h: u32,
) -> anyhow::Result<(Vec<skin_vk::Image>, Vec<FrameTarget>)> {
    let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
    let mut images = Vec::new();
    for i in 0..n {
        let desc = ImageDesc::new(format!("bench target {i}"), w, h, RGBA16F, usage);
        match ctx.create_image(&desc) {
            Ok(img) => images.push(img),
            Err(e) => {
                images.into_iter().for_each(|i| ctx.destroy_image(i));
                return Err(e.into());
            }
        }
    }
    let targets = images
        .iter()
        .map(|img| {
            FrameTarget::new(
                img.raw,
                img.view,
                RGBA16F,
                img.extent(),
                usage,
                ImageState::UNDEFINED,
                ImageState::TRANSFER_SRC,
            )
        })
        .collect();
    Ok((images, targets))
}

fn scaling(
    ctx: &Context,
    name: &str,
    scene: &Scene,
    cells: &[Cell],
    plan: &Plan,
    progress: &mut Progress,
) -> anyhow::Result<Option<Scaling>> {
    // The sweep varies the irradiance size, which only texture space has.
    if !plan.methods.contains(&BenchMethod::Texture) {
        return Ok(None);
    }
    let base = plan.rows[0];
    let config = plan.full_config();
    let mut points = Vec::new();
    for &size in &plan.scaling {
        let reuse = cells
            .iter()
            .find(|c| c.row == base.name && c.config == config.name() && c.irradiance_size == size)
            .cloned();
        let from_table = reuse.is_some();
        let cell = match reuse {
            Some(c) => c,
            None => {
                let row = Resolution {
                    irradiance_size: size,
                    ..base
                };
                progress.step(
                    &format!(
                        "scene {name}, scaling: row {} with irradiance {size}, config {}",
                        base.name,
                        config.name()
                    ),
                    plan,
                );
                let column = Column {
                    config,
                    method: BenchMethod::Texture,
                };
                bench_cell(ctx, scene, &row, column, plan)
                    .with_context(|| format!("scene {name}, scaling at irradiance {size}"))?
            }
        };
        points.push(ScalePoint {
            irradiance_size: size,
            texels: u64::from(size) * u64::from(size),
            wall_ms: cell.wall_ms,
            gpu_ms: cell.gpu_ms,
            texture_space_gpu_ms: cell.texture_space_gpu_ms,
            from_table,
            allocation_growth: cell.allocation_growth,
        });
    }
    let fit = |f: fn(&ScalePoint) -> f64| -> anyhow::Result<FitJson> {
        let pts: Vec<(f64, f64)> = points.iter().map(|p| (p.texels as f64, f(p))).collect();
        Ok(power_law_fit(&pts)?.into())
    };
    Ok(Some(Scaling {
        row: base.name,
        config: config.name(),
        wall: fit(|p| p.wall_ms)?,
        gpu: fit(|p| p.gpu_ms)?,
        texture_space_gpu: fit(|p| p.texture_space_gpu_ms)?,
        points,
    }))
}

// ---------------------------------------------------------------------------------------------
// --compare A B

#[derive(Serialize)]
struct CompareReport {
    device: DeviceJson,
    build: String,
    machine: Machine,
    scene: String,
    row: &'static str,
    config: &'static str,
    /// Counted pairs (A and B one frame each, in the order A B, B A, A B, ...) after the warm-up.
    pairs: u32,
    warmup: u32,
    validation: bool,
    a: VariantReport,
    b: VariantReport,
    /// B / A per pair: median and spread, for the frame and each pass both variants have.
    ratios: Vec<CompareRatio>,
}

#[derive(Serialize)]
struct VariantReport {
    name: String,
    wall_ms: Spread,
    gpu_ms: Spread,
    texture_space_gpu_ms: Spread,
    pass_ms: Vec<PassMs>,
    device_memory_bytes: u64,
    allocation_growth: u64,
    wall_ms_samples: Vec<f64>,
    gpu_ms_samples: Vec<f64>,
}

#[derive(Serialize)]
struct CompareRatio {
    metric: String,
    a_ms: f64,
    b_ms: f64,
    b_over_a: Spread,
}

/// Per-frame samples of one side of a comparison.
#[derive(Default)]
struct Samples {
    wall: Vec<f64>,
    gpu: Vec<f64>,
    texture_space: Vec<f64>,
    passes: Vec<Vec<(String, f64)>>,
}

impl Samples {
    fn frame(&mut self, ctx: &Context, renderer: &mut Renderer, index: u32) -> anyhow::Result<()> {
        let t = Instant::now();
        let out = renderer.render(ctx, index, FrameOptions::default())?;
        self.wall.push(t.elapsed().as_secs_f64() * 1e3);
        self.gpu.push(out.pass_ms.iter().map(|(_, ms)| ms).sum());
        self.texture_space.push(
            out.pass_ms
                .iter()
                .filter(|(n, _)| is_texture_space(n))
                .map(|(_, ms)| ms)
                .sum(),
        );
        self.passes.push(out.pass_ms);
        Ok(())
    }

    fn pass(&self, name: &str) -> Vec<f64> {
        self.passes
            .iter()
            .map(|p| p.iter().filter(|(n, _)| n == name).map(|(_, ms)| ms).sum())
            .collect()
    }
}

/// `--compare A B`: both variants' renderers side by side, warmed up, then frames interleaved
/// A B, B A, A B, ... (so neither side always runs first) and B / A per pair.
fn compare(ctx: &Context, plan: &Plan, args: &Args) -> anyhow::Result<()> {
    let (va, vb) = plan.compare.as_ref().expect("--compare given");
    let (name, scene) = &plan.scenes[0];
    let (row, config) = (plan.rows[0], plan.full_config());
    let base = configure(scene, &row, config)?;
    let info = ctx.device_info();
    let device = DeviceJson {
        name: info.name.clone(),
        driver_name: info.driver_name.clone(),
        driver_info: info.driver_info.clone(),
        api_version: info.api_version_string(),
        device_type: format!("{:?}", info.device_type),
    };
    let mut machine = Machine {
        cpus: std::thread::available_parallelism().map_or(0, |n| n.get()),
        cpu_model: cpu_model(),
        load_average_start: load_average(),
        load_average_end: String::new(),
    };
    println!("skin bench --compare");
    println!(
        "device: {} ({}, {}; Vulkan {}; {})",
        device.name, device.driver_name, device.driver_info, device.api_version, device.device_type
    );
    println!(
        "machine: {} CPUs, {}; load average at the start: {}",
        machine.cpus, machine.cpu_model, machine.load_average_start
    );
    println!("build: {}", build_description());
    if args.validate {
        println!("!!!!!!!! validation layer + sync validation ON: timings are not representative");
    }
    println!(
        "scene {name}, row {} (final {}x{}, irradiance {}, shadow {}), config {}; A = {}, B = {}",
        row.name,
        row.width,
        row.height,
        row.irradiance_size,
        row.shadow_size,
        config.name(),
        va.name,
        vb.name
    );
    println!(
        "frames: {} warm-up each, then {} pairs interleaved A B, B A, ...; ratio = median over \
         the pairs of B / A, ±half the interquartile range of the per-pair ratios",
        plan.warmup, plan.frames
    );

    let mut renderers: Vec<(Renderer, u64)> = Vec::new();
    let made = (|| -> anyhow::Result<()> {
        for v in [va, vb] {
            let before = ctx.device_memory();
            let mut r = Renderer::new(ctx, &v.apply(&base))
                .with_context(|| format!("variant {}", v.name))?;
            r.set_transient_aliasing(v.aliasing());
            r.set_accumulated_final(v.accumulate());
            r.set_tiled_blur(v.tiled_blur());
            r.set_texture_space_shadows(v.texture_shadows());
            r.set_fold_accumulate(v.fold_accumulate());
            let warm = (0..plan.warmup)
                .try_for_each(|f| r.render(ctx, f, FrameOptions::default()).map(|_| ()));
            let bytes = ctx
                .device_memory()
                .allocated_bytes
                .saturating_sub(before.allocated_bytes);
            renderers.push((r, bytes));
            warm.with_context(|| format!("variant {}", v.name))?;
        }
        Ok(())
    })();
    let result = made.and_then(|()| {
        let (mut a, mut b) = (Samples::default(), Samples::default());
        let before = ctx.allocation_count();
        for i in 0..plan.frames {
            let index = plan.warmup + i;
            eprintln!("bench --compare [{:>2}/{}]", i + 1, plan.frames);
            let (first, second) = renderers.split_at_mut(1);
            let (ra, rb) = (&mut first[0].0, &mut second[0].0);
            if i % 2 == 0 {
                a.frame(ctx, ra, index)?;
                b.frame(ctx, rb, index)?;
            } else {
                b.frame(ctx, rb, index)?;
                a.frame(ctx, ra, index)?;
            }
        }
        Ok((a, b, ctx.allocation_count() - before))
    });
    let memory: Vec<u64> = renderers.iter().map(|(_, m)| *m).collect();
    for (r, _) in renderers {
        r.destroy(ctx);
    }
    let (a, b, growth) = result?;

    let mut ratios = Vec::new();
    let mut push = |metric: String, xa: &[f64], xb: &[f64]| -> anyhow::Result<()> {
        ratios.push(CompareRatio {
            a_ms: bench::median(xa).unwrap_or(f64::NAN),
            b_ms: bench::median(xb).unwrap_or(f64::NAN),
            b_over_a: paired_ratio(xb, xa).with_context(|| metric.clone())?,
            metric,
        });
        Ok(())
    };
    push("wall".into(), &a.wall, &b.wall)?;
    push("GPU (sum of passes)".into(), &a.gpu, &b.gpu)?;
    push("texture space".into(), &a.texture_space, &b.texture_space)?;
    let names: Vec<String> = a.passes[0].iter().map(|(n, _)| n.clone()).collect();
    for n in &names {
        if b.passes[0].iter().any(|(m, _)| m == n) {
            push(n.clone(), &a.pass(n), &b.pass(n))?;
        }
    }
    println!(
        "  {:<22} {:>12} {:>12} {:>16}",
        "metric", "A ms", "B ms", "B / A"
    );
    for r in &ratios {
        println!(
            "  {:<22} {:>12.3} {:>12.3} {:>16}",
            r.metric,
            r.a_ms,
            r.b_ms,
            r.b_over_a.display(3)
        );
    }
    let only: Vec<String> = [(&a, &b, "A"), (&b, &a, "B")]
        .iter()
        .flat_map(|(x, y, side)| {
            x.passes[0]
                .iter()
                .filter(|(n, _)| !y.passes[0].iter().any(|(m, _)| m == n))
                .map(move |(n, ms)| format!("{n} ({side} only, {ms:.3} ms)"))
        })
        .collect();
    if !only.is_empty() {
        println!("  passes in one variant only: {}", only.join(", "));
    }
    println!(
        "  {:<22} {:>12.1} {:>12.1} {:>16.3}",
        "device memory MiB",
        memory[0] as f64 / MIB,
        memory[1] as f64 / MIB,
        memory[1] as f64 / memory[0] as f64
    );
    machine.load_average_end = load_average();
    println!("load average at the end: {}", machine.load_average_end);
    let side = |v: &Variant, s: Samples, bytes: u64| -> anyhow::Result<VariantReport> {
        let spread = |x: &[f64]| Spread::of(x).context("no samples");
        Ok(VariantReport {
            name: v.name.clone(),
            wall_ms: spread(&s.wall)?,
            gpu_ms: spread(&s.gpu)?,
            texture_space_gpu_ms: spread(&s.texture_space)?,
            pass_ms: median_timings(&s.passes)
                .into_iter()
                .map(|(name, ms)| PassMs {
                    name,
                    ms,
                    x_copy_floor: None,
                    x_copy_floor_spread: None,
                    x_raster_floor: None,
                    x_raster_floor_spread: None,
                })
                .collect(),
            device_memory_bytes: bytes,
            allocation_growth: growth,
            wall_ms_samples: s.wall,
            gpu_ms_samples: s.gpu,
        })
    };
    let report = CompareReport {
        device,
        build: build_description(),
        machine,
        scene: name.clone(),
        row: row.name,
        config: config.name(),
        pairs: plan.frames,
        warmup: plan.warmup,
        validation: args.validate,
        a: side(va, a, memory[0])?,
        b: side(vb, b, memory[1])?,
        ratios,
    };
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&report)?;
        skin_io::write_atomic(path, text.as_bytes()).context("--json")?;
        println!("wrote {}", path.display());
    }
    if growth != 0 {
        bail!("steady-state frames allocated GPU memory: {growth} allocation(s) during the counted pairs");
    }
    Ok(())
}

pub(crate) fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into())
}

// ---------------------------------------------------------------------------------------------
// Printing

fn print_header(device: &DeviceJson, machine: &Machine, plan: &Plan, args: &Args) {
    println!("skin bench");
    println!(
        "device: {} ({}, {}; Vulkan {}; {})",
        device.name, device.driver_name, device.driver_info, device.api_version, device.device_type
    );
    println!(
        "machine: {} CPUs, {}; load average at the start: {}",
        machine.cpus, machine.cpu_model, machine.load_average_start
    );
    println!("build: {}", build_description());
    if BUILD_PROFILE != "release" {
        println!(
            "!!!!!!!! not a release build: the renderer's CPU side (recording) is slower than \
             it ships; `cargo build --release -p skin-cli` for numbers to publish"
        );
    }
    if args.validate {
        println!("!!!!!!!! validation layer + sync validation ON: timings are not representative");
    }
    for r in &plan.rows {
        println!(
            "row {:<6} final {}x{}, irradiance {}x{}, shadow maps {}x{}",
            r.name,
            r.width,
            r.height,
            r.irradiance_size,
            r.irradiance_size,
            r.shadow_size,
            r.shadow_size
        );
    }
    println!(
        "configs: env = environment only (no lights, no shadow maps, TSM off); 1light = the \
         scene's first light with its shadow map, TSM off; 1light-tsm = first light, TSM on; \
         2light-tsm = the first two lights (the first one twice if the scene has one), TSM on"
    );
    println!(
        "frames: {} counted after {} warm-up per cell; {FPS_SOURCE}",
        plan.frames, plan.warmup
    );
    println!(
        "floors: after every frame of a cell (warm-up included), {FLOOR_RUNS_PER_FRAME} runs of \
         copy.comp at the cell's irradiance size (their median is that frame's floor); x floor = \
         median over the frames of pass ms / that frame's floor, ±half the interquartile range \
         of those ratios; raster floor: after every frame, one frame of the raster floor (the \
         mesh from the camera into the same target with a depth test, one texture fetch per \
         fragment), the floor of final / screen_final, judged the same way"
    );
    println!(
        "pipelined: then per cell 2 warm-up + {} counted frames through Renderer::submit with 2 \
         frames in flight (no wait for the frame just submitted); record CPU ms = median CPU time \
         to record a frame; allocations and blocking calls per steady-state frame must be 0",
        plan.frames
    );
    match &plan.accuracy {
        Some(a) => println!(
            "accuracy: then per scene ({}) the brute-force reference at {}x{}, quality {} (CPU, {} \
             threads), once for the scene's material and once for {}; every variant of `skin \
             accuracy` against it, with its frame time ({} warm-up + {} counted frames, same size){}",
            a.scenes
                .iter()
                .map(|(n, _)| n.as_str())
                .collect::<Vec<_>>()
                .join(", "),
            a.size,
            a.size,
            a.quality,
            rayon::current_num_threads(),
            a.gaussians,
            a.warmup,
            a.frames,
            if plan.accuracy_only {
                "; --accuracy-only: no timing table"
            } else {
                ""
            }
        ),
        None => println!("accuracy: skipped (--no-accuracy or --compare)"),
    }
}

fn print_scene(s: &SceneReport, plan: &Plan) {
    println!();
    println!(
        "== scene {} ({}, {} light(s)) ==",
        s.name, s.label, s.scene_lights
    );
    let w = 18;
    let mut head = format!("{:<30}", "row / metric");
    for c in plan.columns() {
        head += &format!("{:>w$}", c.name());
    }
    println!("{head}");
    type Metric = (&'static str, fn(&Cell) -> f64, usize);
    let metrics: [Metric; 18] = [
        ("fps (wall, primary)", |c| c.fps_wall, 2),
        ("wall ms / frame", |c| c.wall_ms, 1),
        ("GPU ms / frame (timestamps)", |c| c.gpu_ms, 1),
        ("fps (GPU)", |c| c.fps_gpu, 2),
        ("CPU build+record ms", |c| c.cpu_record_ms, 3),
        ("submit+wait ms", |c| c.submit_wait_ms, 1),
        ("copy floor GPU ms", |c| c.copy_floor.gpu_ms.median, 3),
        ("raster floor GPU ms", |c| c.raster_floor.gpu_ms.median, 3),
        (
            "final x raster floor",
            |c| {
                c.pass_ms
                    .iter()
                    .find_map(|p| p.x_raster_floor)
                    .unwrap_or(f64::NAN)
            },
            2,
        ),
        (
            "tex-space x copy floor",
            |c| c.texture_space_x_copy_floor.map_or(f64::NAN, |x| x.median),
            1,
        ),
        (
            "device memory MiB",
            |c| c.device_memory_bytes as f64 / MIB,
            1,
        ),
        ("graph images MiB", |c| c.graph_image_bytes as f64 / MIB, 1),
        (
            "graph images unaliased MiB",
            |c| c.graph_image_unaliased_bytes as f64 / MIB,
            1,
        ),
        ("pipelined fps (2 in flight)", |c| c.pipelined.fps, 2),
        ("pipelined record CPU ms", |c| c.pipelined.record_cpu_ms, 3),
        (
            "allocations / steady frame",
            |c| c.pipelined.allocations_per_frame,
            1,
        ),
        (
            "blocking calls / steady frame",
            |c| c.pipelined.blocking_calls_per_frame,
            1,
        ),
        (
            "slot-reuse waits / frame",
            |c| c.pipelined.slot_reuse_waits_per_frame,
            2,
        ),
    ];
    for row in &plan.rows {
        println!(
            "{} ({}x{}, irr {}, shadow {})",
            row.name, row.width, row.height, row.irradiance_size, row.shadow_size
        );
        for (label, f, prec) in metrics {
            let mut line = format!("  {label:<28}");
            for c in plan.columns() {
                match s
                    .cells
                    .iter()
                    .find(|x| x.row == row.name && x.config == c.name())
                {
                    Some(cell) if f(cell).is_nan() => line += &format!("{:>w$}", "-"),
                    Some(cell) => line += &format!("{:>w$.prec$}", f(cell)),
                    None => line += &format!("{:>w$}", "-"),
                }
            }
            println!("{line}");
        }
    }

    for row in &plan.rows {
        let cells: Vec<&Cell> = plan
            .columns()
            .into_iter()
            .filter_map(|c| {
                s.cells
                    .iter()
                    .find(|x| x.row == row.name && x.config == c.name())
            })
            .collect();
        // The fullest texture-space configuration (the copy floor's ratios are of its passes).
        let Some(full) = cells
            .iter()
            .rev()
            .find(|c| c.method == "texture")
            .or(cells.last())
        else {
            continue;
        };
        println!();
        println!(
            "GPU ms per pass, median of {} frame(s): scene {}, row {}; x floor = {} pass / the \
             copy floor run after it ({}x{}: {} ms), final / the raster floor run after it ({} ms)",
            plan.frames,
            s.name,
            row.name,
            full.config,
            full.copy_floor.size,
            full.copy_floor.size,
            full.copy_floor.gpu_ms.display(3),
            full.raster_floor.gpu_ms.display(3)
        );
        let mut head = format!("  {:<18}", "pass");
        for c in &cells {
            head += &format!("{:>w$}", c.config);
        }
        head += &format!("{:>18}", "x floor");
        println!("{head}");
        // Pass order of the fullest configuration, then any pass only others have.
        let mut names: Vec<&str> = full.pass_ms.iter().map(|p| p.name.as_str()).collect();
        for c in &cells {
            for p in &c.pass_ms {
                if !names.contains(&p.name.as_str()) {
                    names.push(&p.name);
                }
            }
        }
        for name in names {
            let mut line = format!("  {name:<18}");
            for c in &cells {
                match c.pass_ms.iter().find(|p| p.name == name) {
                    Some(p) => line += &format!("{:>w$.3}", p.ms),
                    None => line += &format!("{:>w$}", "-"),
                }
            }
            if let Some(p) = full.pass_ms.iter().find(|p| p.name == name) {
                if let (Some(x), Some(spread)) = (p.x_copy_floor, p.x_copy_floor_spread) {
                    line += &format!("{:>10.2}x ±{:>4.1}%", x, 100.0 * spread);
                }
                if let (Some(x), Some(spread)) = (p.x_raster_floor, p.x_raster_floor_spread) {
                    line += &format!("{:>10.2}x ±{:>4.1}% (raster)", x, 100.0 * spread);
                }
            }
            println!("{line}");
        }
        let mut line = format!("  {:<18}", "texture space");
        for c in &cells {
            match c.texture_space_x_copy_floor {
                Some(_) => line += &format!("{:>w$.3}", c.texture_space_gpu_ms),
                None => line += &format!("{:>w$}", "-"),
            }
        }
        if let Some(x) = &full.texture_space_x_copy_floor {
            line += &format!(
                "{:>10.2}x ±{:>4.1}%",
                x.median,
                100.0 * x.relative_half_iqr()
            );
        }
        println!("{line}");
        let mut line = format!("  {:<18}", "total");
        for c in &cells {
            line += &format!("{:>w$.3}", c.gpu_ms);
        }
        println!("{line}");
    }

    if let Some(sc) = &s.scaling {
        println!();
        println!(
            "scaling: scene {}, row {} with the irradiance size varied, config {}",
            s.name, sc.row, sc.config
        );
        println!(
            "  {:>10} {:>10} {:>12} {:>12} {:>16}",
            "irradiance", "texels", "wall ms", "GPU ms", "tex-space GPU ms"
        );
        for p in &sc.points {
            println!(
                "  {:>10} {:>10} {:>12.1} {:>12.1} {:>16.1}",
                p.irradiance_size, p.texels, p.wall_ms, p.gpu_ms, p.texture_space_gpu_ms
            );
        }
        println!(
            "  fitted exponent b of time ~ texels^b (least squares on log-log): wall {:.3} \
             (r^2 {:.3}), GPU {:.3} (r^2 {:.3}), texture-space passes {:.3} (r^2 {:.3})",
            sc.wall.exponent,
            sc.wall.r_squared,
            sc.gpu.exponent,
            sc.gpu.r_squared,
            sc.texture_space_gpu.exponent,
            sc.texture_space_gpu.r_squared
        );
        if let (Some(lo), Some(hi)) = (sc.points.first(), sc.points.last()) {
            println!(
                "  texture-space time ~ texels^{:.3} between {}² and {}² (issue 12's target: b >= 0.95)",
                sc.texture_space_gpu.exponent, lo.irradiance_size, hi.irradiance_size
            );
        }
    }
}

fn print_floors(floors: &Floors, scenes: &[SceneReport]) {
    println!();
    println!("floors (same device, same run; copy floor: median ±half the IQR over the frames):");
    println!(
        "  empty frame (submit + fence of an empty command buffer): wall {:.3} ms",
        floors.empty_frame_ms
    );
    for s in scenes {
        let sweep = s
            .scaling
            .iter()
            .flat_map(|sc| &sc.points)
            .filter(|p| !p.from_table)
            .count();
        for c in &s.cells {
            let f = &c.copy_floor;
            let xs: Vec<f64> = c
                .pass_ms
                .iter()
                .filter(|p| is_blur(&p.name))
                .filter_map(|p| p.x_copy_floor)
                .collect();
            let blurs = match (
                xs.iter().copied().reduce(f64::min),
                xs.iter().copied().reduce(f64::max),
            ) {
                (Some(lo), Some(hi)) => {
                    format!("; {} blur passes at {lo:.2}x..{hi:.2}x", xs.len())
                }
                _ => String::new(),
            };
            println!(
                "  scene {}, row {}, {}: copy.comp {}x{} GPU {} ms (wall {:.3} ms, {} frame samples \
                 of {FLOOR_RUNS_PER_FRAME} runs){blurs}; texture space {}x the floor",
                s.name,
                c.row,
                c.config,
                f.size,
                f.size,
                f.gpu_ms.display(3),
                f.wall_ms,
                f.gpu_ms.samples,
                c.texture_space_x_copy_floor
                    .map_or("-".into(), |x| x.display(2)),
            );
            let final_x = c
                .pass_ms
                .iter()
                .find(|p| is_camera_mesh_pass(&p.name))
                .and_then(|p| Some((p.name.as_str(), p.x_raster_floor?, p.x_raster_floor_spread?)));
            if let Some((name, x, spread)) = final_x {
                println!(
                    "  scene {}, row {}, {}: raster floor {}x{} GPU {} ms; {name} {x:.2}x ±{:.1}% \
                     the floor",
                    s.name,
                    c.row,
                    c.config,
                    c.width,
                    c.height,
                    c.raster_floor.gpu_ms.display(3),
                    100.0 * spread
                );
            }
        }
        if sweep > 0 {
            println!(
                "  scene {}: the {sweep} scaling cell(s) measure their own floors (in the JSON)",
                s.name
            );
        }
    }
}

fn print_allocations(report: &Report) {
    let cells: Vec<&Cell> = report.scenes.iter().flat_map(|s| &s.cells).collect();
    let sweep: Vec<&ScalePoint> = report
        .scenes
        .iter()
        .flat_map(|s| s.scaling.iter().flat_map(|sc| &sc.points))
        .filter(|p| !p.from_table)
        .collect();
    let mut bad: Vec<String> = sweep
        .iter()
        .filter(|p| p.allocation_growth != 0)
        .map(|p| {
            format!(
                "scaling/irr {}: +{}",
                p.irradiance_size, p.allocation_growth
            )
        })
        .collect();
    bad.extend(cells.iter().filter(|c| c.allocation_growth != 0).map(|c| {
        format!(
            "{}/{}/irr {}: +{}",
            c.row, c.config, c.irradiance_size, c.allocation_growth
        )
    }));
    println!();
    if bad.is_empty() {
        println!(
            "allocations: ctx.allocation_count() unchanged across the counted frames of all {} cells \
             ({} table + {} scaling; growth 0; {} allocations in total at the end, all made at \
             setup and warm-up)",
            cells.len() + sweep.len(),
            cells.len(),
            sweep.len(),
            report.allocation_count_at_end
        );
    } else {
        println!(
            "!!!!!!!! FAIL allocations: steady-state frames allocated GPU memory in {} cell(s): {}",
            bad.len(),
            bad.join(", ")
        );
    }
    let pipelined: Vec<&Pipelined> = cells.iter().map(|c| &c.pipelined).collect();
    let (allocs, blocks, reuse): (f64, f64, f64) =
        pipelined.iter().fold((0.0, 0.0, 0.0), |a, p| {
            (
                a.0 + p.allocations_per_frame * p.frames as f64,
                a.1 + p.blocking_calls_per_frame * p.frames as f64,
                a.2 + p.slot_reuse_waits_per_frame * p.frames as f64,
            )
        });
    let frames_total: usize = pipelined.iter().map(|p| p.frames).sum();
    println!(
        "pipelined frames ({} in flight, Renderer::submit): {frames_total} counted over {} cells: \
         {allocs} allocation(s), {blocks} blocking call(s){}; {reuse} wait(s) for frame N - {} \
         before reusing its slot (the CPU ran ahead of the GPU)",
        pipelined.first().map_or(0, |p| p.frames_in_flight),
        pipelined.len(),
        if allocs == 0.0 && blocks == 0.0 {
            ""
        } else {
            " !!!!!!!! FAIL"
        },
        pipelined.first().map_or(0, |p| p.frames_in_flight),
    );
    let hits: usize = cells.iter().map(|c| c.graph_cache_hits).sum();
    let frames: usize = cells.iter().map(|c| c.frames).sum();
    println!("graph cache: {hits} of {frames} counted table frames reused the compiled plan");
}

// ---------------------------------------------------------------------------------------------
// Chart

/// Colour of a pass in the chart: shadow maps, irradiance, dilate, blurs (shaded by index),
/// final.
fn pass_colour(name: &str) -> String {
    if name.starts_with("tsm") {
        return "#6b6b6b".into();
    }
    match name {
        "irradiance" => "#e67e22".into(),
        "dilate" => "#af7ac5".into(),
        "final" => "#27ae60".into(),
        _ if name.starts_with("blur") => {
            // blur{i}_u / blur{i}_v: reds, lighter with i.
            let i: u32 = name
                .trim_start_matches("blur")
                .split('_')
                .next()
                .and_then(|s| s.parse().ok())
                .unwrap_or(1);
            let l = 35 + 8 * i.min(6);
            format!("hsl(0, 65%, {l}%)")
        }
        _ => "#cccccc".into(),
    }
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Horizontal stacked bars, one per cell, each pass a segment (widths: median GPU ms), plus a
/// bar per row for the copy-floor equivalent of that row's blur passes.
fn chart_svg(report: &Report) -> String {
    struct Bar {
        label: String,
        segments: Vec<(String, f64)>,
        note: String,
    }
    let mut bars = Vec::new();
    for s in &report.scenes {
        for c in &s.cells {
            bars.push(Bar {
                label: format!("{} / {} / {}", s.name, c.row, c.config),
                segments: c.pass_ms.iter().map(|p| (p.name.clone(), p.ms)).collect(),
                note: format!("{:.1} ms GPU, {:.1} ms wall", c.gpu_ms, c.wall_ms),
            });
        }
    }
    let full = report.configs.last().map_or("", |c| c.name);
    for row in &report.rows {
        if let Some(c) = report
            .scenes
            .iter()
            .flat_map(|s| &s.cells)
            .find(|c| c.row == row.name && c.config == full)
        {
            let f = &c.copy_floor;
            let (size, floor_ms) = (f.size, f.gpu_ms.median);
            let n = c.pass_ms.iter().filter(|p| is_blur(&p.name)).count();
            bars.push(Bar {
                label: format!("floor: {n} x copy {size}x{size}"),
                segments: vec![("copy floor".into(), n as f64 * floor_ms)],
                note: format!("{:.1} ms = {n} x {floor_ms:.2} ms", n as f64 * floor_ms),
            });
        }
    }
    let max = bars
        .iter()
        .map(|b| b.segments.iter().map(|s| s.1).sum::<f64>())
        .fold(0.0, f64::max)
        .max(1e-9);
    let (left, bar_w, bar_h, gap, top) = (250.0, 560.0, 18.0, 8.0, 60.0);
    let mut legend: Vec<(String, String)> = Vec::new();
    for b in &bars {
        for (name, _) in &b.segments {
            let key = if name.starts_with("tsm") {
                "tsm*".to_string()
            } else {
                name.clone()
            };
            if !legend.iter().any(|(k, _)| *k == key) {
                let colour = if name == "copy floor" {
                    "#000000".into()
                } else {
                    pass_colour(name)
                };
                legend.push((key, colour));
            }
        }
    }
    let legend_rows = legend.len().div_ceil(6);
    let height = top + bars.len() as f64 * (bar_h + gap) + 40.0 + legend_rows as f64 * 18.0;
    let width = left + bar_w + 200.0;
    let mut svg = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" \
         font-family=\"sans-serif\" font-size=\"11\">\n\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
         <text x=\"10\" y=\"20\" font-size=\"14\">skin bench: GPU time per pass (median, timestamps)</text>\n\
         <text x=\"10\" y=\"38\">{}</text>\n",
        xml_escape(&format!(
            "{} ({}); {} frames after {} warm-up",
            report.device.name, report.device.driver_info, report.frames, report.warmup
        ))
    );
    for (i, b) in bars.iter().enumerate() {
        let y = top + i as f64 * (bar_h + gap);
        svg += &format!(
            "<text x=\"{}\" y=\"{}\" text-anchor=\"end\">{}</text>\n",
            left - 6.0,
            y + bar_h * 0.7,
            xml_escape(&b.label)
        );
        let mut x = left;
        for (name, ms) in &b.segments {
            let w = ms / max * bar_w;
            let colour = if name == "copy floor" {
                "#000000".into()
            } else {
                pass_colour(name)
            };
            svg += &format!(
                "<rect x=\"{x:.2}\" y=\"{y:.2}\" width=\"{w:.2}\" height=\"{bar_h}\" fill=\"{colour}\" \
                 stroke=\"white\" stroke-width=\"0.5\"><title>{}: {ms:.3} ms</title></rect>\n",
                xml_escape(name)
            );
            x += w;
        }
        svg += &format!(
            "<text x=\"{:.2}\" y=\"{}\">{}</text>\n",
            x + 4.0,
            y + bar_h * 0.7,
            xml_escape(&b.note)
        );
    }
    let ly = top + bars.len() as f64 * (bar_h + gap) + 16.0;
    for (i, (name, colour)) in legend.iter().enumerate() {
        let (col, row) = (i % 6, i / 6);
        let (x, y) = (10.0 + col as f64 * 160.0, ly + row as f64 * 18.0);
        svg += &format!(
            "<rect x=\"{x}\" y=\"{y}\" width=\"12\" height=\"12\" fill=\"{colour}\"/>\
             <text x=\"{}\" y=\"{}\">{}</text>\n",
            x + 16.0,
            y + 10.0,
            xml_escape(name)
        );
    }
    svg += "</svg>\n";
    svg
}
