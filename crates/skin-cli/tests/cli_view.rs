//! `skin view` as a user runs it: the `skin` binary in a window on a virtual X server (Xvfb,
//! Debian's `xvfb`, installed by `tools/setup.sh`), on lavapipe with validation and
//! synchronization validation on.
//!
//! - A scripted run of 9 frames that orbits, zooms, moves the key light, steps through the
//!   intermediates, resizes the window (once announced by the window system, once only through the
//!   swapchain going suboptimal or out of date) and minimises it for 3 loop turns, then sets an
//!   explicit camera and key light: the screenshot of its last presented frame matches the
//!   headless `skin render` of the same view, tonemapped on the CPU (Reinhard, exposure 0, sRGB:
//!   `skin_io`'s functions, the display pass's CPU replica) within 1 sRGB code per channel, a
//!   mean of 0.08 codes, and only where the exact value lies within 0.35 codes of a rounding
//!   boundary; the run reports no validation message and no leaked object.
//! - Bad input is refused before a window opens, with a message naming the problem.
//!
//! Without Xvfb the window tests print `SKIPPED: ...` (and fail under CI, which installs it).

mod common;

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::sync::mpsc;
use std::time::Duration;

use common::temp_dir;

/// A private X server for one test, stopped when dropped.
struct Xvfb {
    child: Child,
    display: String,
}

impl Xvfb {
    /// Starts `Xvfb -displayfd 1` (it picks a free display and prints its number when ready).
    fn start() -> Result<Xvfb, String> {
        let mut child = Command::new("Xvfb")
            .args([
                "-displayfd",
                "1",
                "-screen",
                "0",
                "1024x768x24",
                "-nolisten",
                "tcp",
            ])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .map_err(|e| format!("cannot run Xvfb ({e}); tools/setup.sh installs Debian's xvfb"))?;
        let stdout = child.stdout.take().expect("piped stdout");
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            let mut line = String::new();
            let _ = BufReader::new(stdout).read_line(&mut line);
            let _ = tx.send(line);
        });
        match rx.recv_timeout(Duration::from_secs(20)) {
            Ok(line) if !line.trim().is_empty() => Ok(Xvfb {
                child,
                display: format!(":{}", line.trim()),
            }),
            _ => {
                let _ = child.kill();
                let _ = child.wait();
                Err("Xvfb started but reported no display within 20 s".into())
            }
        }
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// An X server, or `None` after printing why the test is skipped (a failure under CI).
fn display_or_skip(test: &str) -> Option<Xvfb> {
    match Xvfb::start() {
        Ok(x) => Some(x),
        Err(why) if std::env::var_os("CI").is_some() => {
            panic!("{test}: no X server under CI, which installs xvfb: {why}")
        }
        Err(why) => {
            println!("SKIPPED: {test}: {why}");
            None
        }
    }
}

fn skin(args: &[&str], display: Option<&str>) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_skin"));
    cmd.args(args);
    match display {
        Some(d) => cmd.env("DISPLAY", d),
        None => cmd.env_remove("DISPLAY"),
    };
    cmd.env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("run skin")
}

fn text(out: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The number after `label` in `s` (e.g. `"recreated "` in `"... recreated 2 (..."`).
fn number_after(s: &str, label: &str) -> u64 {
    let at = s
        .find(label)
        .unwrap_or_else(|| panic!("no {label:?} in:\n{s}"));
    s[at + label.len()..]
        .chars()
        .take_while(|c| c.is_ascii_digit())
        .collect::<String>()
        .parse()
        .unwrap_or_else(|_| panic!("no number after {label:?} in:\n{s}"))
}

const FINAL_SIZE: (u32, u32) = (288, 216);
/// The script's last camera: (key, value) pairs of TOML.
const CAMERA: [(&str, &str); 4] = [
    ("position", "[-240.0, 30.0, 430.0]"),
    ("target", "[5.0, -10.0, 0.0]"),
    ("up", "[0.0, 1.0, 0.0]"),
    ("fov_y_deg", "27.0"),
];
const KEY_LIGHT: [f32; 3] = [300.0, 250.0, 450.0];

fn script() -> String {
    let [x, y, z] = KEY_LIGHT;
    let camera: Vec<String> = CAMERA.iter().map(|(k, v)| format!("{k} = {v}")).collect();
    let camera = camera.join(", ");
    format!(
        r#"
        [[step]]
        frame = 1
        drag = [60.0, 12.0]
        zoom = 1.5
        light_drag = [40.0, -8.0]
        keys = ["v"]            # irradiance
        [[step]]
        frame = 2
        resize = [320, 240]
        keys = ["v", "t", "t", "]"] # stretch; TSM off and on; deon-skin refuses a 7th Gaussian
        [[step]]
        frame = 4
        minimise = 3
        [[step]]
        frame = 5
        resize_unannounced = [{w}, {h}]
        keys = ["f"]
        camera = {{ {camera} }}
        key_light = {{ position = [{x}, {y}, {z}] }}
        "#,
        w = FINAL_SIZE.0,
        h = FINAL_SIZE.1,
    )
}

/// The headless scene of the script's last view: its camera and key light, the default scene's
/// back light (light 1).
fn reference_scene() -> String {
    let default = skin_render::Scene::default_scene().expect("default scene");
    let intensity = |i: usize| match &default.lights[i] {
        skin_render::scene::Light::Point { intensity, .. } => *intensity,
        other => panic!("the default scene's light {i} is {other:?}"),
    };
    let back = match &default.lights[1] {
        skin_render::scene::Light::Point { position, .. } => *position,
        other => panic!("{other:?}"),
    };
    let f = |v: [f32; 3]| format!("[{:?}, {:?}, {:?}]", v[0], v[1], v[2]);
    let camera: Vec<String> = CAMERA.iter().map(|(k, v)| format!("{k} = {v}")).collect();
    format!(
        "[camera]\n{}\nwidth = {}\nheight = {}\n\n\
         [[light]]\nkind = \"point\"\nposition = {}\nintensity = {}\n\n\
         [[light]]\nkind = \"point\"\nposition = {}\nintensity = {}\n",
        camera.join("\n"),
        FINAL_SIZE.0,
        FINAL_SIZE.1,
        f(KEY_LIGHT),
        f(intensity(0)),
        f(back),
        f(intensity(1)),
    )
}

#[test]
fn scripted_run_with_resizes_matches_the_headless_render() {
    let test = "scripted_run_with_resizes_matches_the_headless_render";
    let Some(x) = display_or_skip(test) else {
        return;
    };
    let dir = temp_dir("view-script");
    let (script_path, shot) = (dir.join("run.toml"), dir.join("shot.exr"));
    std::fs::write(&script_path, script()).unwrap();
    let common = [
        "--irradiance-size",
        "256",
        "--shadow-size",
        "256",
        "--validate",
    ];
    let mut args = vec![
        "view",
        "--frames",
        "9",
        "--width",
        "256",
        "--height",
        "192",
        "--script",
        script_path.to_str().unwrap(),
        "--screenshot",
        shot.to_str().unwrap(),
    ];
    args.extend(common);
    let out = skin(&args, Some(&x.display));
    let (stdout, stderr) = text(&out);
    println!("{stdout}{stderr}");
    assert!(
        out.status.success(),
        "skin view failed:\n{stdout}\n{stderr}"
    );
    assert!(
        !stderr.contains("[vulkan"),
        "validation messages:\n{stderr}"
    );
    assert!(stdout.contains("validation: no messages, no leaked objects"));

    // The keys reached the view: frame 1 shows the irradiance, frame 2 the stretch map, the
    // last frames the final image.
    for (frame, source) in [(1, "irradiance"), (2, "stretch"), (8, "final")] {
        let line = stdout
            .lines()
            .find(|l| l.starts_with(&format!("frame {frame}: ")))
            .unwrap_or_else(|| panic!("no line for frame {frame}"));
        assert!(line.contains(&format!(" {source};")), "{line}");
    }
    assert!(
        stdout.contains("refused: the material's profile is a fixed table (deon-skin)"),
        "the 7th Gaussian was not refused"
    );
    // Two recreations (one per resize), the second found by the swapchain alone; three loop
    // turns without presenting; the last frame at the size asked for.
    let summary = stdout
        .lines()
        .find(|l| l.starts_with("presented "))
        .expect("the run's summary line");
    assert_eq!(number_after(summary, "presented "), 9);
    assert_eq!(number_after(summary, "swapchain created "), 1);
    let recreated = number_after(summary, "recreated ");
    let swapchain_said =
        number_after(summary, "out of date ") + number_after(summary, "suboptimal ");
    assert!(recreated >= 2, "{recreated} recreations for 2 resizes");
    assert!(
        swapchain_said >= 1,
        "no out-of-date or suboptimal swapchain seen"
    );
    assert_eq!(
        number_after(summary, "frames skipped (out of date); "),
        3,
        "loop turns minimised"
    );
    let last = format!("the last at {}x{}", FINAL_SIZE.0, FINAL_SIZE.1);
    assert!(summary.contains(&last), "{summary}");

    // The same view, headless.
    let scene_path = dir.join("reference.toml");
    std::fs::write(&scene_path, reference_scene()).unwrap();
    let reference = dir.join("reference.exr");
    let mut args = vec![
        "render",
        "--scene",
        scene_path.to_str().unwrap(),
        "--out",
        reference.to_str().unwrap(),
    ];
    args.extend(common);
    let out = skin(&args, None);
    let (stdout, stderr) = text(&out);
    assert!(
        out.status.success(),
        "skin render failed:\n{stdout}\n{stderr}"
    );

    let (w, h, shot_rgba) = skin_io::read_exr_rgba(&shot).unwrap();
    let (rw, rh, radiance) = skin_io::read_exr_rgba(&reference).unwrap();
    assert_eq!((w, h), FINAL_SIZE, "screenshot size");
    assert_eq!((rw, rh), FINAL_SIZE, "reference size");
    let diff = code_difference(&shot_rgba, &radiance);
    println!(
        "screenshot vs headless render (Reinhard, sRGB codes, {w}x{h}): max {} codes, mean {:.4}, \
         {:.3} % of channels differ, each within {:.3} codes of a rounding boundary; {:.1} % of \
         pixels lit",
        diff.max,
        diff.mean,
        100.0 * diff.differing,
        diff.max_boundary_distance,
        100.0 * diff.lit
    );
    assert!(diff.lit > 0.2, "the head should fill the view");
    // Measured on lavapipe (Mesa 22.3.6): max 1 code, mean 0.034, 3.4 % of channels, each
    // within 0.152 codes of a rounding boundary (the GPU's sRGB encode on write against
    // skin_io's exact curve). Tolerances: 1 code, about 2.5x the rest; a real difference in the
    // picture puts differing channels anywhere up to 0.5 codes from a boundary.
    assert!(
        diff.max <= 1,
        "max difference {} codes (tolerance 1)",
        diff.max
    );
    assert!(
        diff.mean < 0.08,
        "mean difference {:.4} codes (tolerance 0.08)",
        diff.mean
    );
    assert!(
        diff.max_boundary_distance < 0.35,
        "a channel {:.3} codes from a rounding boundary differs (tolerance 0.35)",
        diff.max_boundary_distance
    );
    std::fs::remove_dir_all(&dir).ok();
    drop(x);
}

struct CodeDifference {
    max: u32,
    mean: f64,
    differing: f64,
    /// Over the channels that differ: how far the exact (unrounded) code of the CPU replica is
    /// from the nearest rounding boundary (x.5), in codes. Small: the two sides round a value
    /// on the boundary differently (the GPU's sRGB encode on write, f16 vs f32 arithmetic);
    /// large: the pictures differ.
    max_boundary_distance: f64,
    lit: f64,
}

/// The sRGB code of a linear display value before rounding (IEC 61966-2-1, as
/// `skin_io::linear_to_srgb8`).
fn exact_code(linear: f32) -> f64 {
    let c = f64::from(linear.clamp(0.0, 1.0));
    let encoded = if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    encoded * 255.0
}

/// Screenshot (linear display values) against radiance through the display's CPU replica.
fn code_difference(shot: &[f32], radiance: &[f32]) -> CodeDifference {
    let code = skin_io::linear_to_srgb8;
    let (mut max, mut sum, mut differing, mut lit, mut n) = (0u32, 0u64, 0usize, 0usize, 0usize);
    let mut max_boundary_distance = 0.0f64;
    for (s, r) in shot.chunks_exact(4).zip(radiance.chunks_exact(4)) {
        lit += usize::from(r[..3].iter().any(|&v| v > 0.0));
        for c in 0..3 {
            let display = skin_io::Tonemap::Reinhard.apply(r[c]);
            let expected = code(display);
            let got = code(s[c]);
            let d = (i32::from(got) - i32::from(expected)).unsigned_abs();
            max = max.max(d);
            sum += u64::from(d);
            if d > 0 {
                differing += 1;
                let exact = exact_code(display);
                let to_boundary = (exact - exact.floor() - 0.5).abs();
                max_boundary_distance = max_boundary_distance.max(to_boundary);
            }
            n += 1;
        }
    }
    CodeDifference {
        max,
        mean: sum as f64 / n as f64,
        differing: differing as f64 / n as f64,
        max_boundary_distance,
        lit: lit as f64 / (n / 3) as f64,
    }
}

#[test]
fn bad_input_is_refused_before_a_window_opens() {
    let dir = temp_dir("view-bad");
    let bad_key = dir.join("bad-key.toml");
    std::fs::write(&bad_key, "[[step]]\nframe = 0\nkeys = [\"x\"]\n").unwrap();
    let late = dir.join("late.toml");
    std::fs::write(&late, "[[step]]\nframe = 5\nkeys = [\"t\"]\n").unwrap();
    let shot = dir.join("shot.exr");
    let (bad_key, late, shot) = (
        bad_key.to_str().unwrap(),
        late.to_str().unwrap(),
        shot.to_str().unwrap(),
    );
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["view", "--screenshot", shot],
            "--screenshot needs --frames N",
        ),
        (
            vec!["view", "--script", bad_key],
            "key \"x\" is not a viewer key",
        ),
        (
            vec!["view", "--frames", "3", "--script", late],
            "a step at frame 5 never runs",
        ),
        (
            vec!["view", "--frames", "2", "--screenshot", "shot.jpg"],
            "a screenshot is .exr or .png",
        ),
        (vec!["view", "--head-scan", "/no/such/scan"], "not a folder"),
        (vec!["view", "--frames", "0"], "out of range"),
        (vec!["view", "--frames", "2"], "DISPLAY is not set"),
    ];
    for (args, want) in cases {
        let out = skin(&args, None);
        let (stdout, stderr) = text(&out);
        assert!(!out.status.success(), "{args:?} succeeded:\n{stdout}");
        assert!(
            stderr.contains(want),
            "{args:?}: want {want:?} in:\n{stderr}"
        );
        assert!(!stderr.contains("panicked"), "{args:?} panicked:\n{stderr}");
    }
    let both = skin(&["view", "--scene", "a.toml", "--head-scan", "dir"], None);
    assert!(!both.status.success());
    assert!(String::from_utf8_lossy(&both.stderr).contains("cannot be used with"));
    assert!(!Path::new(shot).exists());
    std::fs::remove_dir_all(&dir).ok();
}
