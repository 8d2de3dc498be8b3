//! The bad-input corpus (`tests/corpus`, format in its README): every input of `manifest.toml` and
//! `scene-keys.toml` is loaded by the library loader it is meant for and passed to the `skin`
//! binary, and each must end as the manifest says:
//!
//! * `error`: exit status 1 (or the case's `exit`), every `message` needle in the library's error
//!   and in stderr (they name the file, the key or the argument, and the cause), the existing
//!   output file byte for byte untouched, no PNG written, no temporary file left behind;
//! * `warning`: a frame written (EXR of the requested size, PNG), exit 0, every `warning` needle on
//!   a `warning:` line of stderr;
//! * `ok`: a frame written, exit 0, no `warning:` line at all.
//!
//! Inputs too large to commit (a million-vertex mesh, a 17 MiB scene) and those git cannot hold (a
//! FIFO, a dangling symbolic link) are generated into a copy of the corpus first.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use serde::Deserialize;
use skin_render::Scene;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    case: Vec<Case>,
}

#[derive(Deserialize, Clone, Copy, PartialEq, Eq, Debug)]
#[serde(rename_all = "lowercase")]
enum Expect {
    Error,
    Warning,
    Ok,
}

/// One corpus entry (see tests/corpus/README.md).
#[derive(Deserialize, Clone, Debug)]
#[serde(deny_unknown_fields)]
struct Case {
    name: String,
    /// An OBJ file: rendered as the `[mesh]` of a small scene, loaded with `Scene::load` + build.
    obj: Option<String>,
    /// An image, used as `use` (albedo_map, normal_map, specular_map or environment).
    image: Option<String>,
    #[serde(rename = "use")]
    image_use: Option<String>,
    /// A scene file: `skin render --scene`, and the library's scene, mesh, material and maps.
    scene: Option<String>,
    /// A layers file: `skin profile --layers`, and `parse_layers_toml`.
    layers: Option<String>,
    /// A command line (placeholders {corpus}, {out}, {png}, {dir}); no library check.
    args: Option<Vec<String>>,
    expect: Expect,
    #[serde(default)]
    message: Vec<String>,
    #[serde(default)]
    warning: Vec<String>,
    exit: Option<i32>,
    /// `false`: only the command line can see the problem (it needs a device, say).
    #[serde(default = "yes")]
    library: bool,
}

fn yes() -> bool {
    true
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Keys {
    key: Vec<KeyRow>,
}

/// A row of scene-keys.toml.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct KeyRow {
    section: String,
    key: String,
    #[serde(default)]
    context: String,
    wrong_type: String,
    nan: Option<String>,
    out_of_range: Option<String>,
    range_cause: Option<String>,
}

const SENTINEL: &[u8] =
    b"an existing output file: a failed run must leave these bytes as they are\n";
const SIZE: u32 = 32;

fn corpus_source() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/corpus")
}

/// Copies the corpus into `dst` (inputs are read-only in the repository; generated ones join them).
fn copy_tree(src: &Path, dst: &Path) {
    std::fs::create_dir_all(dst).unwrap();
    for entry in std::fs::read_dir(src).unwrap() {
        let path = entry.unwrap().path();
        let to = dst.join(path.file_name().unwrap());
        if path.is_dir() {
            copy_tree(&path, &to);
        } else {
            std::fs::copy(&path, &to).unwrap();
        }
    }
}

/// The inputs made at test time, in `corpus/generated`.
fn generate(corpus: &Path) {
    let gen = corpus.join("generated");
    std::fs::create_dir_all(&gen).unwrap();
    // 1,000,002 vertices in 333,334 triangles.
    let soup = skin_fuzz::generate::triangle_soup_obj(1_000_000);
    std::fs::write(gen.join("million-vertices.obj"), soup).unwrap();
    // A scene file over the 16 MiB limit (comments only: it would parse).
    let line =
        "# padding padding padding padding padding padding padding padding padding padding\n";
    std::fs::write(
        gen.join("huge-scene.toml"),
        line.repeat((17 << 20) / line.len()),
    )
    .unwrap();
    let status = Command::new("mkfifo")
        .arg(gen.join("fifo.obj"))
        .status()
        .expect("run mkfifo");
    assert!(status.success(), "mkfifo failed");
    std::os::unix::fs::symlink(gen.join("nowhere.obj"), gen.join("dangling.obj")).unwrap();
}

/// Expands the key table into cases, writing each variant's scene file.
fn key_cases(corpus: &Path) -> Vec<Case> {
    let text = std::fs::read_to_string(corpus.join("scene-keys.toml")).unwrap();
    let keys: Keys = toml::from_str(&text).unwrap();
    let mut cases = Vec::new();
    for row in keys.key {
        let header = if row.section == "light" {
            "[[light]]".to_string()
        } else {
            format!("[{}]", row.section)
        };
        let mut variants = vec![("wrong-type", row.wrong_type.clone(), "invalid".to_string())];
        if let Some(v) = &row.nan {
            variants.push(("nan", v.clone(), "finite|NaN".to_string()));
        }
        if let (Some(v), Some(cause)) = (&row.out_of_range, &row.range_cause) {
            variants.push(("out-of-range", v.clone(), cause.clone()));
        }
        for (variant, value, cause) in variants {
            let name = format!("key-{}-{}-{variant}", row.section, row.key);
            let file = format!("scenes/{name}.toml");
            let body = format!("{header}\n{}\n{} = {value}\n", row.context, row.key);
            std::fs::write(corpus.join(&file), body).unwrap();
            // Our messages say "[section] key ..."; the parser's (wrong types, unknown variants)
            // show the key's line instead.
            let key = format!("[{}] |{} = ", row.section, row.key);
            cases.push(Case {
                name: name.clone(),
                obj: None,
                image: None,
                image_use: None,
                scene: Some(file),
                layers: None,
                args: None,
                expect: Expect::Error,
                message: vec![format!("{name}.toml"), key, row.key.clone(), cause],
                warning: vec![],
                exit: None,
                library: true,
            });
        }
    }
    cases
}

/// A needle matches when any of its `|`-separated alternatives is in `text`.
fn has(text: &str, needle: &str) -> bool {
    needle.split('|').any(|n| text.contains(n))
}

/// The scene a non-scene case renders, written next to the corpus scenes.
fn scene_for(case: &Case, corpus: &Path) -> Option<String> {
    if let Some(scene) = &case.scene {
        return Some(scene.clone());
    }
    let body = if let Some(obj) = &case.obj {
        format!(
            "[camera]\nposition = [0.0, 0.0, 300.0]\ntarget = [0.0, 0.0, 0.0]\n[mesh]\nobj = \"../{obj}\"\n\
             [material]\nalbedo = [0.7, 0.5, 0.4]\n"
        )
    } else if let Some(image) = &case.image {
        match case.image_use.as_deref() {
            Some("environment") => format!("[environment]\nmap = \"../{image}\"\n"),
            Some(key @ ("albedo_map" | "normal_map" | "specular_map")) => {
                format!("[material]\n{key} = \"../{image}\"\n")
            }
            other => panic!("{}: use = {other:?}", case.name),
        }
    } else {
        return None;
    };
    let file = format!("scenes/case-{}.toml", case.name);
    std::fs::write(corpus.join(&file), body).unwrap();
    Some(file)
}

/// What the library makes of a case's input: its error, or its warnings.
fn library(case: &Case, corpus: &Path, scene: Option<&str>) -> Option<Result<Vec<String>, String>> {
    if !case.library || case.args.is_some() {
        return None;
    }
    if let Some(layers) = &case.layers {
        let path = corpus.join(layers);
        let text = skin_io::read_input_file(&path, 1 << 20).map_err(|e| e.to_string());
        return Some(text.and_then(|bytes| {
            skin_profile::layers::parse_layers_toml(
                &String::from_utf8_lossy(&bytes),
                &path.display().to_string(),
            )
            .map(|_| vec![])
            .map_err(|e| e.to_string())
        }));
    }
    let path = corpus.join(scene?);
    Some(load_like_the_renderer(&path))
}

/// Everything `Renderer::new` reads from files, without a device: the scene, its mesh, material,
/// texture maps and environment map; then the warnings `skin render` prints before rendering.
fn load_like_the_renderer(path: &Path) -> Result<Vec<String>, String> {
    use skin_render::material::AlbedoSource;
    use skin_render::scene::EnvironmentSource;
    let s = |e: &dyn std::fmt::Display| e.to_string();
    let scene = Scene::load(path).map_err(|e| s(&e))?;
    let mesh = scene.mesh.build().map_err(|e| s(&e))?;
    let material = scene.resolve_material().map_err(|e| s(&e))?;
    if let AlbedoSource::Map(p) = &material.albedo {
        skin_io::load_texture_rgba8(p, true).map_err(|e| s(&e))?;
    }
    let maps = material.normal_map.iter().chain(&material.specular_map);
    for p in maps.filter_map(|m| m.path()) {
        skin_io::load_texture_rgba8(p, false).map_err(|e| s(&e))?;
    }
    if let EnvironmentSource::Map(p) = &scene.environment.source {
        skin_render::environment::sh9_from_exr(p, 1.0).map_err(|e| s(&e))?;
    }
    let mut warnings = scene.warnings.clone();
    warnings.extend(scene.geometry_warnings(&mesh));
    Ok(warnings)
}

/// The outcome of one case: `Err` lists what did not match.
fn run_case(case: &Case, corpus: &Path, out_root: &Path) -> Result<String, String> {
    let mut problems = Vec::new();
    let dir = out_root.join(&case.name);
    std::fs::create_dir_all(&dir).unwrap();
    let (out, png) = (dir.join("frame.exr"), dir.join("preview.png"));
    std::fs::write(&out, SENTINEL).unwrap();
    let scene = scene_for(case, corpus);

    let lib = library(case, corpus, scene.as_deref());
    match (&lib, case.expect) {
        (Some(Err(e)), Expect::Error) => {
            for n in case.message.iter().filter(|n| !n.starts_with("--")) {
                if !has(e, n) {
                    problems.push(format!("library error lacks {n:?}: {e}"));
                }
            }
        }
        (Some(Ok(w)), Expect::Error) => problems.push(format!(
            "the library accepted it (warnings {w:?}); expected an error"
        )),
        (Some(Err(e)), _) => problems.push(format!("the library refused it: {e}")),
        (Some(Ok(w)), expect) => {
            if expect == Expect::Ok && !w.is_empty() {
                problems.push(format!("library warnings {w:?}; expected none"));
            }
        }
        (None, _) => {}
    }

    let fill = |a: &str| {
        a.replace("{corpus}", corpus.to_str().unwrap())
            .replace("{out}", out.to_str().unwrap())
            .replace("{png}", png.to_str().unwrap())
            .replace("{dir}", dir.to_str().unwrap())
    };
    let size = SIZE.to_string();
    let args: Vec<String> = if let Some(args) = &case.args {
        args.iter().map(|a| fill(a)).collect()
    } else if let Some(layers) = &case.layers {
        let plot = dir.join("plot.svg");
        vec![
            "profile".into(),
            "--layers".into(),
            corpus.join(layers).display().to_string(),
            "--plot".into(),
            plot.display().to_string(),
        ]
    } else {
        let scene = corpus.join(scene.as_ref().expect("a case has an input"));
        [
            "render",
            "--scene",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--png",
            png.to_str().unwrap(),
            "--width",
            &size,
            "--height",
            &size,
            "--irradiance-size",
            "64",
            "--shadow-size",
            "64",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    let started = Instant::now();
    let output = Command::new(env!("CARGO_BIN_EXE_skin"))
        .args(&args)
        .output()
        .expect("run skin");
    let took = started.elapsed().as_secs_f64();
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    let code = output.status.code();
    let warnings: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("warning: "))
        .collect();
    let want_exit = case
        .exit
        .unwrap_or(if case.expect == Expect::Error { 1 } else { 0 });
    if code != Some(want_exit) {
        problems.push(format!("exit status {code:?}, expected {want_exit}"));
    }
    match case.expect {
        Expect::Error => {
            for n in &case.message {
                if !has(&stderr, n) {
                    problems.push(format!("stderr lacks {n:?}"));
                }
            }
            if std::fs::read(&out).ok().as_deref() != Some(SENTINEL) {
                problems.push("the existing output file was changed".into());
            }
            if png.exists() || dir.join("plot.svg").exists() {
                problems.push("an output file was written".into());
            }
        }
        Expect::Warning | Expect::Ok if case.layers.is_some() => {
            if !dir.join("plot.svg").is_file() {
                problems.push("no plot written".into());
            }
        }
        Expect::Warning | Expect::Ok => {
            match skin_io::read_exr_rgba(&out) {
                Ok((w, h, _)) if case.args.is_none() && (w, h) != (SIZE, SIZE) => {
                    problems.push(format!("the frame is {w}x{h}"))
                }
                Ok(_) => {}
                Err(e) => problems.push(format!("no frame written: {e}")),
            }
            if case.args.is_none() && !png.exists() {
                problems.push("no PNG written".into());
            }
            for n in &case.warning {
                if !warnings.iter().any(|w| has(w, n)) {
                    problems.push(format!("no warning with {n:?}"));
                }
            }
            if case.expect == Expect::Ok && !warnings.is_empty() {
                problems.push(format!("unexpected warnings {warnings:?}"));
            }
        }
    }
    let leftovers: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-"))
        .collect();
    if !leftovers.is_empty() {
        problems.push(format!("temporary files left: {leftovers:?}"));
    }
    let summary = format!(
        "{:<48} {:?} exit {code:?} {took:5.2} s | {}",
        case.name,
        case.expect,
        stderr
            .lines()
            .filter(|l| !l.starts_with("device: "))
            .collect::<Vec<_>>()
            .join(" / ")
    );
    if problems.is_empty() {
        Ok(summary)
    } else {
        Err(format!("{summary}\n    {}", problems.join("\n    ")))
    }
}

#[test]
fn every_corpus_input_ends_as_its_manifest_says() {
    let tmp = std::env::temp_dir().join(format!("skin-corpus-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    let corpus = tmp.join("corpus");
    copy_tree(&corpus_source(), &corpus);
    generate(&corpus);
    let text = std::fs::read_to_string(corpus.join("manifest.toml")).unwrap();
    let manifest: Manifest = toml::from_str(&text).unwrap();
    let mut names = BTreeMap::new();
    for c in &manifest.case {
        let inputs = [&c.obj, &c.image, &c.scene, &c.layers]
            .iter()
            .filter(|i| i.is_some())
            .count()
            + c.args.is_some() as usize;
        assert_eq!(
            inputs, 1,
            "{}: give exactly one of obj, image, scene, layers, args",
            c.name
        );
        assert!(
            names.insert(c.name.clone(), ()).is_none(),
            "{}: duplicate name",
            c.name
        );
        if c.expect == Expect::Error {
            assert!(
                c.message.len() >= 2,
                "{}: name the input and the cause",
                c.name
            );
        }
    }
    let file_cases = manifest.case.len();
    let mut cases = manifest.case;
    cases.extend(key_cases(&corpus));
    assert!(file_cases >= 60, "{file_cases} file cases");

    let started = Instant::now();
    let next = AtomicUsize::new(0);
    let results = Mutex::new(Vec::new());
    let out_root = tmp.join("out");
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(case) = cases.get(i) else { break };
                let r = run_case(case, &corpus, &out_root);
                results.lock().unwrap().push((i, r));
            });
        }
    });
    let mut results = results.into_inner().unwrap();
    results.sort_by_key(|(i, _)| *i);
    let mut failures = Vec::new();
    for (_, r) in &results {
        match r {
            Ok(line) => {
                if std::env::var_os("SKIN_CORPUS_VERBOSE").is_some() {
                    eprintln!("ok   {line}");
                }
            }
            Err(e) => failures.push(e.clone()),
        }
    }
    let count = |e: Expect| cases.iter().filter(|c| c.expect == e).count();
    eprintln!(
        "corpus: {} inputs ({file_cases} in manifest.toml, {} from scene-keys.toml): {} errors, \
         {} warnings, {} ok; {} failed; {:.1} s",
        cases.len(),
        cases.len() - file_cases,
        count(Expect::Error),
        count(Expect::Warning),
        count(Expect::Ok),
        failures.len(),
        started.elapsed().as_secs_f64()
    );
    if failures.is_empty() {
        let _ = std::fs::remove_dir_all(&tmp);
    }
    assert!(
        failures.is_empty(),
        "{} cases failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
