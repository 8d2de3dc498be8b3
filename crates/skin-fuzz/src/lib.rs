//! skin-fuzz: proving that bad input gets an error, never a panic, beyond the inputs a person
//! thinks of. `cargo fuzz` needs a nightly toolchain, so this is a stable-Rust mutation fuzzer:
//! seeds are the files of the bad-input corpus (`tests/corpus`) plus small valid images made by
//! [`generate`]; each case mutates a seed ([`mutate`]) and feeds it to one [`Target`] under
//! `catch_unwind`. A target returning `Err` is a handled error (the point of most inputs); a panic
//! is a crash, reported with the input that caused it.
//!
//! * `tests/bounded.rs` runs a fixed number of cases on every `cargo test` (CI).
//! * `cargo run --release -p skin-fuzz -- --seconds 3600` is the long run (see the README).

pub mod generate;
pub mod mutate;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use skin_render::scene::MeshSource;
use skin_render::{Mesh, Scene};

/// A loader under test.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Target {
    /// `Scene::from_toml_str`, then the material, the mesh of a primitive and the geometry checks.
    Scene,
    /// `Mesh::from_obj_bytes`.
    Obj,
    /// `skin_io::decode_texture_rgba8` (PNG, JPEG).
    Texture,
    /// `skin_io::decode_exr_rgba` and the environment map's radiance check and SH projection.
    Exr,
    /// `skin_profile::layers::parse_layers_toml` and the slab stack it describes.
    Layers,
}

impl Target {
    pub const ALL: [Target; 5] = [
        Target::Scene,
        Target::Obj,
        Target::Texture,
        Target::Exr,
        Target::Layers,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Target::Scene => "scene",
            Target::Obj => "obj",
            Target::Texture => "texture",
            Target::Exr => "exr",
            Target::Layers => "layers",
        }
    }

    pub fn parse(name: &str) -> Option<Target> {
        Target::ALL.into_iter().find(|t| t.name() == name)
    }

    /// Which target a corpus file seeds: by extension, and the folder for TOML (`scenes/`,
    /// `layers/`; the manifests are not seeds).
    pub fn of_path(path: &Path) -> Option<Target> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        let folder = path.parent()?.file_name()?.to_str()?;
        match ext.as_str() {
            "toml" if folder == "layers" => Some(Target::Layers),
            "toml" if folder == "scenes" => Some(Target::Scene),
            "toml" => None,
            "obj" => Some(Target::Obj),
            "png" | "jpg" | "jpeg" => Some(Target::Texture),
            "exr" => Some(Target::Exr),
            _ => None,
        }
    }

    /// Runs the loader on `bytes`. `base` resolves a scene's relative paths. `Err` is a clean,
    /// handled error; a panic escapes (the fuzzer catches it).
    pub fn run(self, bytes: &[u8], base: &Path) -> Result<(), String> {
        let s = |e: &dyn std::fmt::Display| e.to_string();
        match self {
            Target::Scene => {
                let text = std::str::from_utf8(bytes).map_err(|e| s(&e))?;
                let scene = Scene::from_toml_str(text, base, "fuzz.toml").map_err(|e| s(&e))?;
                scene.resolve_material().map_err(|e| s(&e))?;
                if let Some(mesh) = primitive_mesh(&scene)? {
                    if mesh.triangle_count() <= 100_000 {
                        scene.geometry_warnings(&mesh);
                    }
                }
                Ok(())
            }
            Target::Obj => {
                let mesh =
                    Mesh::from_obj_bytes(bytes, Path::new("fuzz.obj"), 1.0).map_err(|e| s(&e))?;
                mesh.vertices();
                Ok(())
            }
            Target::Texture => skin_io::decode_texture_rgba8(bytes, Path::new("fuzz.png"), true)
                .map(|_| ())
                .map_err(|e| s(&e)),
            Target::Exr => {
                let label = Path::new("fuzz.exr");
                let (w, h, rgba) = skin_io::decode_exr_rgba(bytes, label).map_err(|e| s(&e))?;
                skin_io::check_radiance(label, w, h, &rgba).map_err(|e| s(&e))?;
                skin_render::environment::sh9_from_equirect(w, h, &rgba, 1.0);
                Ok(())
            }
            Target::Layers => {
                let text = std::str::from_utf8(bytes).map_err(|e| s(&e))?;
                let layers = skin_profile::layers::parse_layers_toml(text, "fuzz.toml")
                    .map_err(|e| s(&e))?;
                skin_profile::layers::build_slabs(&layers).map_err(|e| s(&e))?;
                Ok(())
            }
        }
    }
}

/// The mesh of a primitive (OBJ meshes are the `Obj` target's business), unless it would have
/// more than a million vertices (legal, but a fuzz case should take milliseconds).
fn primitive_mesh(scene: &Scene) -> Result<Option<Mesh>, String> {
    let segments = match &scene.mesh {
        MeshSource::Obj { .. } => return Ok(None),
        MeshSource::Sphere { segments, .. } => segments * segments / 2,
        MeshSource::Plane { segments, .. } => segments * segments,
        MeshSource::Slab { segments, .. } => segments * segments * 2,
        MeshSource::Head => 0,
        MeshSource::Memory(m) => m.positions.len() as u32,
    };
    if segments > 1_000_000 {
        return Ok(None);
    }
    scene.mesh.build().map(Some).map_err(|e| e.to_string())
}

/// An input that made a target panic.
#[derive(Clone, Debug)]
pub struct Crash {
    pub target: Target,
    pub input: Vec<u8>,
    /// The panic message and where it was raised.
    pub message: String,
}

/// Counts of a run.
#[derive(Clone, Debug, Default)]
pub struct Stats {
    pub cases: u64,
    /// Cases that the target accepted (the mutation left a valid input).
    pub accepted: u64,
    /// Cases that the target refused with an error (the expected outcome of most mutations).
    pub refused: u64,
    pub crashes: u64,
    /// Cases that took more than [`SLOW_CASE`] (a hang would show here first).
    pub slow: u64,
    pub per_target: Vec<(Target, u64)>,
    pub elapsed: Duration,
}

/// A case slower than this is counted in [`Stats::slow`] and printed.
pub const SLOW_CASE: Duration = Duration::from_secs(2);

/// When a run stops.
#[derive(Clone, Copy, Debug)]
pub enum Limit {
    Cases(u64),
    Time(Duration),
}

/// The seeds and the random stream of a run.
pub struct Fuzzer {
    seeds: Vec<(Target, Vec<u8>)>,
    targets: Vec<Target>,
    base: PathBuf,
    rng: Pcg64Mcg,
}

impl Fuzzer {
    /// Seeds from every corpus file under `corpus` (see [`Target::of_path`]) plus
    /// [`seed_images`]; scenes resolve their paths against `corpus/scenes`. `targets` empty = all.
    pub fn new(corpus: &Path, seed: u64, targets: &[Target]) -> std::io::Result<Fuzzer> {
        let targets = if targets.is_empty() {
            Target::ALL.to_vec()
        } else {
            targets.to_vec()
        };
        let mut seeds = Vec::new();
        let mut stack = vec![corpus.to_path_buf()];
        let mut files = Vec::new();
        while let Some(dir) = stack.pop() {
            for entry in std::fs::read_dir(&dir)? {
                let path = entry?.path();
                if path.is_dir() {
                    stack.push(path);
                } else if path.is_file() {
                    files.push(path);
                }
            }
        }
        files.sort(); // the seed order, and so the run, must not depend on the file system
        for path in files {
            if let Some(t) = Target::of_path(&path) {
                seeds.push((t, std::fs::read(&path)?));
            }
        }
        seeds.extend(seed_images());
        seeds.push((
            Target::Scene,
            skin_render::scene::DEFAULT_SCENE_TOML.as_bytes().to_vec(),
        ));
        seeds.retain(|(t, _)| targets.contains(t));
        Ok(Fuzzer {
            seeds,
            targets,
            base: corpus.join("scenes"),
            rng: Pcg64Mcg::seed_from_u64(seed),
        })
    }

    /// Number of seeds per target.
    pub fn seed_counts(&self) -> Vec<(Target, usize)> {
        self.targets
            .iter()
            .map(|&t| (t, self.seeds.iter().filter(|(s, _)| *s == t).count()))
            .collect()
    }

    /// Runs cases until `limit`, round-robin over the targets; `progress` is called about once a
    /// second. Panics are caught (with a silent panic hook for the duration) and returned.
    pub fn run(&mut self, limit: Limit, progress: impl FnMut(&Stats)) -> (Stats, Vec<Crash>) {
        self.run_with(limit, Target::run, progress)
    }

    /// [`Fuzzer::run`] with another function in place of [`Target::run`] (to test the harness).
    pub fn run_with(
        &mut self,
        limit: Limit,
        runner: impl Fn(Target, &[u8], &Path) -> Result<(), String>,
        mut progress: impl FnMut(&Stats),
    ) -> (Stats, Vec<Crash>) {
        // The panic hook is global: one run at a time per process.
        static ONE_RUN: Mutex<()> = Mutex::new(());
        let _one_run = ONE_RUN.lock().unwrap_or_else(|e| e.into_inner());
        let last_panic: Arc<Mutex<String>> = Arc::default();
        let previous_hook = std::panic::take_hook();
        {
            let last_panic = last_panic.clone();
            std::panic::set_hook(Box::new(move |info| {
                *last_panic.lock().unwrap_or_else(|e| e.into_inner()) = info.to_string();
            }));
        }
        let started = Instant::now();
        let mut last_report = started;
        let mut stats = Stats {
            per_target: self.targets.iter().map(|&t| (t, 0)).collect(),
            ..Stats::default()
        };
        let mut crashes = Vec::new();
        loop {
            let done = match limit {
                Limit::Cases(n) => stats.cases >= n,
                Limit::Time(d) => started.elapsed() >= d,
            };
            if done {
                break;
            }
            let k = (stats.cases % self.targets.len() as u64) as usize;
            let target = self.targets[k];
            let input = self.next_input(target);
            let t0 = Instant::now();
            let result = catch_unwind(AssertUnwindSafe(|| runner(target, &input, &self.base)));
            let took = t0.elapsed();
            stats.cases += 1;
            stats.per_target[k].1 += 1;
            match result {
                Ok(Ok(())) => stats.accepted += 1,
                Ok(Err(_)) => stats.refused += 1,
                Err(_) => {
                    stats.crashes += 1;
                    let message = last_panic.lock().unwrap_or_else(|e| e.into_inner()).clone();
                    crashes.push(Crash {
                        target,
                        input,
                        message,
                    });
                }
            }
            if took > SLOW_CASE {
                stats.slow += 1;
            }
            if last_report.elapsed() > Duration::from_secs(1) {
                last_report = Instant::now();
                stats.elapsed = started.elapsed();
                progress(&stats);
            }
        }
        std::panic::set_hook(previous_hook);
        stats.elapsed = started.elapsed();
        (stats, crashes)
    }

    /// A mutated seed of `target` (one case in 20 is an unmutated seed, so every seed itself runs).
    fn next_input(&mut self, target: Target) -> Vec<u8> {
        let pool: Vec<&[u8]> = self
            .seeds
            .iter()
            .filter(|(t, _)| *t == target)
            .map(|(_, b)| b.as_slice())
            .collect();
        if pool.is_empty() {
            return Vec::new();
        }
        let seed = pool[self.rng.gen_range(0..pool.len())];
        if self.rng.gen_range(0..20) == 0 {
            return seed.to_vec();
        }
        mutate::mutate(&mut self.rng, seed, &pool)
    }
}

/// Small valid images for the texture and EXR targets (the committed corpus has mostly bad ones).
pub fn seed_images() -> Vec<(Target, Vec<u8>)> {
    use generate::{small_exr, small_jpeg, small_png, PngKind};
    vec![
        (Target::Texture, small_png(7, 5, PngKind::Rgb8)),
        (Target::Texture, small_png(4, 4, PngKind::Rgb16)),
        (Target::Texture, small_png(5, 3, PngKind::Grey8)),
        (Target::Texture, small_png(3, 3, PngKind::GreyAlpha8)),
        (Target::Texture, small_jpeg(16, 8, false)),
        (Target::Texture, small_jpeg(8, 8, true)),
        (
            Target::Exr,
            small_exr(8, 4, |x, y| [x as f32 * 0.1, y as f32 * 0.2, 0.3, 1.0]),
        ),
    ]
}

/// Where crashing inputs are saved: `dir/<target>-<fnv hash>.bin`, with the message next to it
/// (`.txt`). Returns the paths written.
pub fn save_crashes(dir: &Path, crashes: &[Crash]) -> std::io::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let mut paths = Vec::new();
    for c in crashes {
        let hash = c.input.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
            (h ^ *b as u64).wrapping_mul(0x100_0000_01b3)
        });
        let path = dir.join(format!("{}-{hash:016x}.bin", c.target.name()));
        skin_io::write_atomic(&path, &c.input).map_err(std::io::Error::other)?;
        skin_io::write_atomic(path.with_extension("txt"), c.message.as_bytes())
            .map_err(std::io::Error::other)?;
        paths.push(path);
    }
    Ok(paths)
}

/// The corpus folder of this repository (`tests/corpus`).
pub fn corpus_dir() -> PathBuf {
    // CARGO_MANIFEST_DIR is <repo>/crates/skin-fuzz.
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest
        .parent()
        .and_then(Path::parent)
        .unwrap_or(manifest)
        .join("tests/corpus")
}
