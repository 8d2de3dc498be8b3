//! `skin soak`: a long run of the per-frame API at one small setting, checking that nothing grows.
//!
//! Each frame moves the camera (a yaw swing about its target) and deforms the mesh (a stretch
//! along x, [`Deformation::Stretch`]), then records and submits it with `Renderer::submit` into
//! one of the soak's own images, with the renderer's frames in flight (it never waits for the
//! frame just submitted). Every `--every` frames it prints the host's resident memory (RSS), the
//! device's live allocations and their bytes, the allocator's blocks, the live Vulkan objects and
//! the median frame time of the interval. After the warm-up it fails (non-zero exit) if any of
//! the memory numbers grows by more than `--tolerance` per cent above its value at the end of
//! the warm-up, if the frame time of the last quarter of the frames after the warm-up is more
//! than `--frame-time-tolerance` per cent above that of the first quarter (both the wall time
//! between submissions and the process's CPU time per frame, which on lavapipe includes the
//! shaders and varies far less with the machine's load), or if a frame after the warm-up
//! allocated device memory.
//!
//! A command of its own rather than `skin bench --soak`: the bench measures speed over a table
//! of settings, the soak holds one setting for many frames and passes or fails on what grows.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context as _};
use serde::Serialize;
use skin_render::mesh::Deformation;
use skin_render::renderer::{ImageState, Renderer};
use skin_render::scene::Camera;
use skin_render::{Mesh, Scene};
use skin_vk::{format_bytes, Context};

use crate::cmd_bench::{frame_targets, load_average};
use crate::cmd_render::{load_scene, open_context};

#[derive(clap::Args)]
pub struct Args {
    /// Frames to render.
    #[arg(long, default_value_t = 10_000)]
    frames: u64,
    /// Frames before the baseline (default: a tenth of --frames, at least 8: the first frame of
    /// each slot creates its transients).
    #[arg(long)]
    warmup: Option<u64>,
    /// Print a sample every this many frames (default: a fortieth of --frames, at least 1).
    #[arg(long)]
    every: Option<u64>,
    /// Width and height of the image, px.
    #[arg(long, default_value_t = 64)]
    size: u32,
    /// Irradiance (texture-space) size, px.
    #[arg(long, default_value_t = 64)]
    irradiance_size: u32,
    /// Shadow map size, px.
    #[arg(long, default_value_t = 64)]
    shadow_size: u32,
    /// Growth of the memory numbers allowed after the warm-up, per cent.
    #[arg(long, default_value_t = 1.0)]
    tolerance: f64,
    /// Growth of the frame time allowed (wall and process CPU time per frame, last quarter of
    /// the frames against the first), per cent. The wall time of a shared machine varies with
    /// its load by far more than 1 %.
    #[arg(long, default_value_t = 1.0)]
    frame_time_tolerance: f64,
    /// Scene file (TOML, read on top of the default scene). Without it: the default scene (the
    /// Lee Perry-Smith head scan).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Vulkan device: index or part of its name.
    #[arg(long)]
    device: Option<String>,
    /// Run with the Khronos validation layer and synchronization validation (any message fails).
    #[arg(long)]
    validate: bool,
    /// Write the samples and checks here (JSON).
    #[arg(long)]
    json: Option<PathBuf>,
    /// Write an SVG chart of RSS, device allocations, device bytes and frame time over frames.
    #[arg(long)]
    chart: Option<PathBuf>,
    /// Test of the checks themselves: keep a 64 KiB device buffer made at every sample after
    /// the warm-up (a leak the soak must report).
    #[arg(long, hide = true)]
    inject_leak: bool,
}

/// One sample, taken after frame `frame` was submitted.
#[derive(Serialize, Clone, Debug)]
struct Sample {
    frame: u64,
    /// Host resident set size (`VmRSS` of /proc/self/status), bytes; 0 where unknown.
    rss_bytes: u64,
    /// Live device memory allocations (images and buffers).
    allocations: u64,
    allocated_bytes: u64,
    /// `vkDeviceMemory` blocks the allocator holds.
    block_bytes: u64,
    live_objects: u64,
    /// Median wall interval between submissions over the frames since the previous sample.
    frame_ms: f64,
    /// Process CPU time (user + system, every thread: on lavapipe also the shaders) per frame
    /// over the same frames.
    cpu_ms: f64,
    /// Median CPU time to record a frame over the same frames.
    record_ms: f64,
}

/// A number that must not grow, and what it did.
#[derive(Serialize, Debug)]
struct Check {
    name: &'static str,
    baseline: f64,
    /// The largest value after the warm-up (frame time: the last quarter's median).
    peak: f64,
    growth_pct: f64,
    ok: bool,
}

#[derive(Serialize)]
struct Report {
    device: String,
    driver: String,
    validation: bool,
    frames: u64,
    warmup: u64,
    every: u64,
    size: u32,
    irradiance_size: u32,
    shadow_size: u32,
    frames_in_flight: usize,
    tolerance_pct: f64,
    frame_time_tolerance_pct: f64,
    wall_s: f64,
    load_average_start: String,
    load_average_end: String,
    /// Device memory allocations made by frames after the warm-up (must be 0).
    allocations_after_warmup: u64,
    samples: Vec<Sample>,
    checks: Vec<Check>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if args.frames < 2 {
        bail!("--frames {} is too few (at least 2)", args.frames);
    }
    for (flag, v) in [
        ("--tolerance", args.tolerance),
        ("--frame-time-tolerance", args.frame_time_tolerance),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            bail!("{flag} {v} must be a percentage >= 0");
        }
    }
    let warmup = args.warmup.unwrap_or((args.frames / 10).max(8));
    if warmup >= args.frames {
        bail!(
            "--warmup {warmup} leaves no frame to check out of --frames {}",
            args.frames
        );
    }
    let every = args.every.unwrap_or(args.frames / 40).max(1);
    let mut scene = load_scene(
        &args.scene,
        Some(args.size),
        Some(args.size),
        Some(args.irradiance_size),
    )?;
    if !(16..=8192).contains(&args.shadow_size) {
        bail!(
            "--shadow-size {} is out of range 16..=8192",
            args.shadow_size
        );
    }
    scene.render.shadow_size = args.shadow_size;
    scene.animation = None;

    let ctx = open_context("skin soak", args.validate, &args.device)?;
    let result = soak(&ctx, &scene, &args, warmup, every);
    // Tear down even when a frame failed, so leaks and validation messages are reported once.
    let finished = ctx.finish().context("Vulkan teardown after the soak");
    let report = result?;
    finished?;

    let mut failed: Vec<String> = report
        .checks
        .iter()
        .filter(|c| !c.ok)
        .map(|c| {
            format!(
                "{} grew {:.2} % ({} -> {}) after the warm-up",
                c.name,
                c.growth_pct,
                number(c.baseline),
                number(c.peak)
            )
        })
        .collect();
    if report.allocations_after_warmup != 0 {
        failed.push(format!(
            "frames after the warm-up made {} device memory allocation(s)",
            report.allocations_after_warmup
        ));
    }
    if !failed.is_empty() {
        bail!("soak failed: {}", failed.join("; "));
    }
    println!(
        "soak passed: {} frames; after {} warm-up frames no memory number grew more than {} % \
         and the frame time not more than {} %",
        report.frames, report.warmup, args.tolerance, args.frame_time_tolerance
    );
    Ok(())
}

fn soak(
    ctx: &Context,
    scene: &Scene,
    args: &Args,
    warmup: u64,
    every: u64,
) -> anyhow::Result<Report> {
    let started = Instant::now();
    let load_average_start = load_average();
    let info = ctx.device_info();
    println!(
        "skin soak: {} frames at {}x{} (irradiance {}, shadow maps {}), {} light(s), {} on {} \
         ({}), validation {}",
        args.frames,
        args.size,
        args.size,
        args.irradiance_size,
        args.shadow_size,
        scene.lights.len(),
        if args.scene.is_some() {
            "the given scene"
        } else {
            "the default scene"
        },
        info.name,
        info.driver_info,
        if args.validate { "on (sync)" } else { "off" },
    );
    println!(
        "warm-up {warmup} frames; a sample every {every} frames; tolerance {} % (memory), {} % \
         (frame time)",
        args.tolerance, args.frame_time_tolerance
    );
    let mut renderer = Renderer::new(ctx, scene)?;
    let n = renderer.frames_in_flight();
    let (w, h) = (scene.camera.width, scene.camera.height);
    let (images, mut targets) = frame_targets(ctx, n, w, h)?;
    let base_mesh = renderer.mesh().clone();
    let mut leaked = Vec::new();
    let run = frames(
        ctx,
        &mut leaked,
        &mut renderer,
        &mut targets,
        &base_mesh,
        scene,
        args,
        warmup,
        every,
    );
    let drained = renderer.wait_submitted(ctx);
    images.into_iter().for_each(|i| ctx.destroy_image(i));
    leaked.into_iter().for_each(|b| ctx.destroy_buffer(b));
    renderer.destroy(ctx);
    let (samples, times, allocations_after_warmup) = run?;
    drained?;

    let checks = checks(&samples, &times, warmup, args);
    for c in &checks {
        println!(
            "{:<24} baseline {:>14.3}  peak {:>14.3}  growth {:>+7.3} %  {}",
            c.name,
            c.baseline,
            c.peak,
            c.growth_pct,
            if c.ok { "ok" } else { "FAIL" }
        );
    }
    println!("device memory allocations after the warm-up: {allocations_after_warmup}");
    let wall_s = started.elapsed().as_secs_f64();
    println!(
        "wall time {wall_s:.1} s; load average {load_average_start} at the start, {} at the end",
        load_average()
    );
    let report = Report {
        device: info.name.clone(),
        driver: info.driver_info.clone(),
        validation: args.validate,
        frames: args.frames,
        warmup,
        every,
        size: args.size,
        irradiance_size: args.irradiance_size,
        shadow_size: args.shadow_size,
        frames_in_flight: n,
        tolerance_pct: args.tolerance,
        frame_time_tolerance_pct: args.frame_time_tolerance,
        wall_s,
        load_average_start,
        load_average_end: load_average(),
        allocations_after_warmup,
        samples,
        checks,
    };
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&report)?;
        skin_io::write_atomic(path, text.as_bytes()).context("--json")?;
    }
    if let Some(path) = &args.chart {
        skin_io::write_atomic(path, chart_svg(&report).as_bytes()).context("--chart")?;
    }
    Ok(report)
}

/// The camera of frame `i`: the scene's camera swung about its target and up axis by up to
/// 0.35 rad (20 degrees), one swing every 600 frames.
fn camera_at(base: &Camera, i: u64) -> Camera {
    let angle = 0.35 * (std::f32::consts::TAU * i as f32 / 600.0).sin();
    let sub = |a: [f32; 3], b: [f32; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let dot = |a: [f32; 3], b: [f32; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let cross = |a: [f32; 3], b: [f32; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let len = dot(base.up, base.up).sqrt();
    let k = base.up.map(|c| c / len);
    let v = sub(base.position, base.target);
    // Rodrigues: v cos a + (k x v) sin a + k (k . v) (1 - cos a).
    let (s, c) = angle.sin_cos();
    let kxv = cross(k, v);
    let kv = dot(k, v);
    let mut camera = base.clone();
    for j in 0..3 {
        camera.position[j] = base.target[j] + v[j] * c + kxv[j] * s + k[j] * kv * (1.0 - c);
    }
    camera
}

/// The mesh of frame `i`: stretched along x by 1 + 0.08 sin(2 pi i / 240).
fn mesh_at(base: &Mesh, i: u64) -> anyhow::Result<Mesh> {
    let t = (std::f32::consts::TAU * i as f32 / 240.0).sin();
    Ok(base.deformed(&Deformation::Stretch { amplitude: 0.08 }, t)?)
}

/// After each frame's submission: wall seconds and process CPU seconds since the start.
#[derive(Default)]
struct FrameTimes {
    wall_s: Vec<f64>,
    cpu_s: Vec<f64>,
}

impl FrameTimes {
    /// Wall ms between submissions for frames `from..to` (intervals ending at them).
    fn intervals_ms(&self, from: usize, to: usize) -> Vec<f64> {
        (from.max(1)..to)
            .map(|i| (self.wall_s[i] - self.wall_s[i - 1]) * 1e3)
            .collect()
    }

    /// Mean process CPU ms per frame over frames `from..to`.
    fn cpu_ms_per_frame(&self, from: usize, to: usize) -> f64 {
        let from = from.max(1);
        if to <= from {
            return f64::NAN;
        }
        (self.cpu_s[to - 1] - self.cpu_s[from - 1]) * 1e3 / (to - from) as f64
    }
}

type FramesResult = (Vec<Sample>, FrameTimes, u64);

#[allow(clippy::too_many_arguments)]
fn frames(
    ctx: &Context,
    leaked: &mut Vec<skin_vk::Buffer>,
    renderer: &mut Renderer,
    targets: &mut [skin_render::renderer::FrameTarget],
    base_mesh: &Mesh,
    scene: &Scene,
    args: &Args,
    warmup: u64,
    every: u64,
) -> anyhow::Result<FramesResult> {
    let n = targets.len() as u64;
    let mut samples = Vec::new();
    let mut times = FrameTimes::default();
    let mut record_window = Vec::new();
    let mut window_start = 0;
    let started = Instant::now();
    let cpu_start = process_cpu_s().unwrap_or(0.0);
    let mut after_warmup = None;
    for i in 0..args.frames {
        if i == warmup {
            after_warmup = Some(ctx.counters());
        }
        renderer.set_camera(&camera_at(&scene.camera, i))?;
        let mesh = mesh_at(base_mesh, i)?;
        renderer.update_vertices(&mesh.positions, &mesh.normals)?;
        let frame = renderer.next_frame_index();
        let target = &mut targets[(frame % n) as usize];
        let recorded = renderer
            .submit(ctx, target, frame, &[], &[])
            .with_context(|| format!("soak frame {i}"))?;
        target.initial = ImageState::TRANSFER_SRC;
        times.wall_s.push(started.elapsed().as_secs_f64());
        times
            .cpu_s
            .push(process_cpu_s().map_or(f64::NAN, |c| c - cpu_start));
        record_window.push(recorded.cpu_record_ms);
        let done = (i + 1) as usize;
        if (i + 1) % every == 0 || i + 1 == warmup || i + 1 == args.frames {
            if args.inject_leak && i + 1 > warmup {
                leaked.push(ctx.create_buffer(&skin_vk::BufferDesc {
                    name: format!("leak {}", leaked.len()),
                    size: 64 << 10,
                    usage: skin_vk::vk::BufferUsageFlags::STORAGE_BUFFER,
                    location: skin_vk::MemoryLocation::GpuOnly,
                })?);
            }
            let usage = ctx.memory_usage();
            let median = |v: &[f64]| skin_render::bench::median(v).unwrap_or(f64::NAN);
            let s = Sample {
                frame: i + 1,
                rss_bytes: host_rss_bytes().unwrap_or(0),
                allocations: usage.allocations,
                allocated_bytes: usage.allocated_bytes,
                block_bytes: usage.block_bytes,
                live_objects: ctx.live_object_count() as u64,
                frame_ms: median(&times.intervals_ms(window_start, done)),
                cpu_ms: times.cpu_ms_per_frame(window_start, done),
                record_ms: median(&record_window),
            };
            print_sample(&s, args.frames);
            samples.push(s);
            window_start = done;
            record_window.clear();
        }
    }
    let allocations = after_warmup.map_or(0, |c| ctx.counters().since(&c).allocations);
    Ok((samples, times, allocations))
}

fn print_sample(s: &Sample, total: u64) {
    let rss = if s.rss_bytes > 0 {
        format_bytes(s.rss_bytes)
    } else {
        "unknown".into()
    };
    println!(
        "soak frame {:>6}/{total}: RSS {rss}, device {} allocations {} (blocks {}), {} live \
         objects, frame {:.2} ms (CPU {:.2} ms), record {:.3} ms",
        s.frame,
        s.allocations,
        format_bytes(s.allocated_bytes),
        format_bytes(s.block_bytes),
        s.live_objects,
        s.frame_ms,
        s.cpu_ms,
        s.record_ms
    );
}

/// User + system CPU time of the process, all threads (/proc/self/stat fields 14 and 15, in
/// Linux's fixed USER_HZ = 100 ticks per second), seconds.
fn process_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (which is in parentheses and may hold spaces): the 3rd
    // field of the file is the first here.
    let rest = &stat[stat.rfind(')')? + 2..];
    let mut fields = rest.split_whitespace().skip(11);
    let utime: f64 = fields.next()?.parse().ok()?;
    let stime: f64 = fields.next()?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

/// `VmRSS` of /proc/self/status (Linux), bytes.
fn host_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// The memory numbers against their value at the end of the warm-up (the sample at frame
/// `warmup`), and the frame time of the last quarter of the frames after the warm-up against
/// the first quarter's (median wall interval; mean process CPU time).
fn checks(samples: &[Sample], times: &FrameTimes, warmup: u64, args: &Args) -> Vec<Check> {
    let Some(base) = samples.iter().find(|s| s.frame == warmup) else {
        return Vec::new();
    };
    let after: Vec<&Sample> = samples.iter().filter(|s| s.frame > warmup).collect();
    let check = |name, baseline: f64, peak: f64, tolerance: f64| {
        let growth_pct = if baseline > 0.0 {
            (peak - baseline) / baseline * 100.0
        } else if peak > 0.0 {
            f64::INFINITY
        } else {
            0.0
        };
        Check {
            name,
            baseline,
            peak,
            growth_pct,
            ok: growth_pct <= tolerance,
        }
    };
    let peak = |f: fn(&Sample) -> u64| after.iter().map(|s| f(s)).max().unwrap_or(f(base)) as f64;
    let mut out = Vec::new();
    type Metric = (&'static str, fn(&Sample) -> u64);
    let memory: [Metric; 5] = [
        ("host RSS (bytes)", |s| s.rss_bytes),
        ("device allocations", |s| s.allocations),
        ("device bytes", |s| s.allocated_bytes),
        ("device blocks (bytes)", |s| s.block_bytes),
        ("live Vulkan objects", |s| s.live_objects),
    ];
    for (name, f) in memory {
        if name.starts_with("host") && f(base) == 0 {
            continue; // RSS unknown on this system
        }
        out.push(check(name, f(base) as f64, peak(f), args.tolerance));
    }
    let (from, to) = (warmup as usize, times.wall_s.len());
    let quarter = (to - from.min(to)) / 4;
    if quarter > 0 {
        let median = |v: &[f64]| skin_render::bench::median(v).unwrap_or(f64::NAN);
        let (first, last) = ((from, from + quarter), (to - quarter, to));
        out.push(check(
            "frame time (wall ms)",
            median(&times.intervals_ms(first.0, first.1)),
            median(&times.intervals_ms(last.0, last.1)),
            args.frame_time_tolerance,
        ));
        let cpu = (
            times.cpu_ms_per_frame(first.0, first.1),
            times.cpu_ms_per_frame(last.0, last.1),
        );
        if cpu.0.is_finite() && cpu.1.is_finite() {
            out.push(check(
                "frame CPU time (ms)",
                cpu.0,
                cpu.1,
                args.frame_time_tolerance,
            ));
        }
    }
    out
}

// ---------------------------------------------------------------------------------------------
// Chart

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Five panels over the frame index: host RSS (MiB), live device allocations, device MiB, frame
/// time (median per sample interval) and process CPU time per frame, each with the warm-up shaded and, for the memory
/// panels, the band the check allows (baseline + tolerance) drawn behind the line.
fn chart_svg(r: &Report) -> String {
    const MIB: f64 = 1024.0 * 1024.0;
    type Series = (&'static str, fn(&Sample) -> f64, bool);
    let series: [Series; 5] = [
        ("host RSS, MiB", |s| s.rss_bytes as f64 / MIB, true),
        ("live device allocations", |s| s.allocations as f64, true),
        (
            "device memory allocated, MiB",
            |s| s.allocated_bytes as f64 / MIB,
            true,
        ),
        (
            "frame time, ms (median per interval)",
            |s| s.frame_ms,
            false,
        ),
        ("process CPU time per frame, ms", |s| s.cpu_ms, false),
    ];
    let (left, width, panel_h, gap, top) = (70.0, 600.0, 110.0, 40.0, 80.0);
    let height = top + series.len() as f64 * (panel_h + gap) + 10.0;
    let frames = r.frames.max(1) as f64;
    let x_of = |f: f64| left + f / frames * width;
    let mut svg = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{height}\" \
         font-family=\"sans-serif\" font-size=\"11\">\n\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
         <text x=\"10\" y=\"20\" font-size=\"14\">skin soak: {} frames at {}x{} (irradiance {}, \
         shadow {}), {} frames in flight</text>\n\
         <text x=\"10\" y=\"36\">{}</text>\n\
         <text x=\"10\" y=\"52\">{}</text>\n",
        left + width + 40.0,
        r.frames,
        r.size,
        r.size,
        r.irradiance_size,
        r.shadow_size,
        r.frames_in_flight,
        xml_escape(&format!(
            "{} ({}); validation {}",
            r.device,
            r.driver,
            if r.validation { "on" } else { "off" },
        )),
        xml_escape(&format!(
            "grey: warm-up ({} frames); green: what the check allows (baseline + {} %)",
            r.warmup, r.tolerance_pct
        ))
    );
    let base = r.samples.iter().find(|s| s.frame == r.warmup);
    for (p, (title, value, banded)) in series.iter().enumerate() {
        let y0 = top + p as f64 * (panel_h + gap);
        let values: Vec<(f64, f64)> = r
            .samples
            .iter()
            .map(|s| (s.frame as f64, value(s)))
            .filter(|(_, v)| v.is_finite())
            .collect();
        let baseline = base.map(value).filter(|v| v.is_finite());
        let band_top = baseline.map(|b| b * (1.0 + r.tolerance_pct / 100.0));
        let lo = values.iter().map(|v| v.1).fold(f64::INFINITY, f64::min);
        let hi = values
            .iter()
            .map(|v| v.1)
            .chain(band_top.filter(|_| *banded))
            .fold(f64::NEG_INFINITY, f64::max);
        let (lo, hi) = if lo.is_finite() && hi.is_finite() {
            let pad = ((hi - lo) * 0.1).max(hi.abs() * 0.005).max(1e-9);
            ((lo - pad).max(0.0), hi + pad)
        } else {
            (0.0, 1.0)
        };
        let y_of = |v: f64| y0 + panel_h - (v - lo) / (hi - lo) * panel_h;
        svg += &format!(
            "<text x=\"{left}\" y=\"{}\">{}</text>\n\
             <rect x=\"{left}\" y=\"{y0}\" width=\"{width}\" height=\"{panel_h}\" fill=\"none\" \
             stroke=\"#999\"/>\n\
             <rect x=\"{left}\" y=\"{y0}\" width=\"{:.2}\" height=\"{panel_h}\" fill=\"#eee\"/>\n",
            y0 - 5.0,
            xml_escape(title),
            x_of(r.warmup as f64) - left
        );
        if let (true, Some(b), Some(t)) = (*banded, baseline, band_top) {
            let (yb, yt) = (y_of(b), y_of(t));
            svg += &format!(
                "<rect x=\"{:.2}\" y=\"{yt:.2}\" width=\"{:.2}\" height=\"{:.2}\" \
                 fill=\"#d8f0d8\"/>\n",
                x_of(r.warmup as f64),
                x_of(frames) - x_of(r.warmup as f64),
                (yb - yt).max(0.5)
            );
        }
        for v in [lo, hi] {
            svg += &format!(
                "<text x=\"{}\" y=\"{:.2}\" text-anchor=\"end\">{}</text>\n",
                left - 4.0,
                y_of(v) + 4.0,
                short(v)
            );
        }
        let points: Vec<String> = values
            .iter()
            .map(|(f, v)| format!("{:.2},{:.2}", x_of(*f), y_of(*v)))
            .collect();
        svg += &format!(
            "<polyline points=\"{}\" fill=\"none\" stroke=\"#1f5fa8\" stroke-width=\"1.5\"/>\n",
            points.join(" ")
        );
        if p + 1 == series.len() {
            for f in [0.0, frames / 2.0, frames] {
                svg += &format!(
                    "<text x=\"{:.2}\" y=\"{}\" text-anchor=\"middle\">frame {}</text>\n",
                    x_of(f),
                    y0 + panel_h + 14.0,
                    f as u64
                );
            }
        }
    }
    svg += "</svg>\n";
    svg
}

/// A check's value in a message: integers as integers, times to the microsecond.
fn number(v: f64) -> String {
    if v.fract() == 0.0 {
        format!("{v:.0}")
    } else {
        format!("{v:.3}")
    }
}

/// An axis label: 3 significant figures.
fn short(v: f64) -> String {
    if v.abs() >= 100.0 {
        format!("{v:.0}")
    } else if v.abs() >= 10.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}
