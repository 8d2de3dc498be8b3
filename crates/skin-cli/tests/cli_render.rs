//! `skin render` end to end on the default device (lavapipe here), with sync validation on: the
//! embedded default scene renders, `--dump-passes` writes every documented intermediate, bad input
//! fails with a message naming the cause and leaves no output file behind, and the same input gives
//! the same bytes. (The bad-input corpus is `corpus.rs`.)

use std::path::Path;
use std::process::Command;

fn skin(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_skin"))
        .args(args)
        .output()
        .expect("run skin")
}

fn temp_dir(tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("skin-cli-render-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn default_scene_renders_and_dumps_every_pass() {
    let dir = temp_dir("ok");
    let (exr, passes) = (dir.join("frame.exr"), dir.join("passes"));
    let out = skin(&[
        "render",
        "--out",
        exr.to_str().unwrap(),
        "--dump-passes",
        passes.to_str().unwrap(),
        "--width",
        "96",
        "--height",
        "64",
        "--irradiance-size",
        "128",
        "--shadow-size",
        "256",
        "--validate",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "skin render failed: {stderr}");
    assert!(
        !stderr.contains("warning:"),
        "the default scene warns: {stderr}"
    );

    let (w, h, rgba) = skin_io::read_exr_rgba(&exr).unwrap();
    assert_eq!((w, h), (96, 64));
    assert!(
        rgba.iter().all(|v| v.is_finite() && *v >= 0.0),
        "radiance must be finite, >= 0"
    );
    let centre = &rgba[((h / 2 * w + w / 2) * 4) as usize..][..4];
    assert!(
        centre[0] > 0.0 && centre[3] == 1.0,
        "the head covers the centre: {centre:?}"
    );

    // The default scene: two lights, d'Eon's six Gaussians (blur1..blur5, each with its blurred
    // stretch map stretch1..stretch5).
    let mut names = vec!["irradiance", "stretch", "tsm_term", "final", "tsm0", "tsm1"];
    names.extend(["blur1", "blur2", "blur3", "blur4", "blur5"]);
    names.extend(["stretch1", "stretch2", "stretch3", "stretch4", "stretch5"]);
    for name in names {
        let path = passes.join(format!("{name}.exr"));
        let (pw, ph, _) =
            skin_io::read_exr_rgba(&path).unwrap_or_else(|e| panic!("{name}.exr: {e}"));
        let expected = match name {
            "final" => (96, 64),
            "tsm0" | "tsm1" => (256, 256),
            _ => (128, 128),
        };
        assert_eq!((pw, ph), expected, "{name}.exr size");
    }
    assert!(
        !passes.join("blur6.exr").exists(),
        "six Gaussians give five blur textures"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_input_names_the_cause_and_writes_nothing() {
    let dir = temp_dir("bad");
    let exr = dir.join("never.exr");
    let exr_arg = exr.to_str().unwrap();
    let missing = dir.join("missing.toml");
    let cases: [(Vec<&str>, &str); 3] = [
        (
            vec![
                "render",
                "--scene",
                missing.to_str().unwrap(),
                "--out",
                exr_arg,
            ],
            "missing.toml",
        ),
        (vec!["render", "--width", "0", "--out", exr_arg], "--width"),
        (
            vec!["render", "--frames", "0", "--out", exr_arg],
            "--frames",
        ),
    ];
    for (args, needle) in cases {
        let out = skin(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} should fail");
        assert!(
            stderr.contains(needle),
            "{args:?}: error should name {needle}: {stderr}"
        );
        assert!(!exr.exists(), "{args:?} left an output file");
    }
    // An output folder that does not exist: the render runs, the write fails cleanly, no file appears.
    let nowhere = dir.join("no/such/dir/frame.exr");
    let out = skin(&[
        "render",
        "--width",
        "32",
        "--height",
        "32",
        "--irradiance-size",
        "64",
        "--out",
        nowhere.to_str().unwrap(),
        "--validate",
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("frame.exr"));
    assert!(!Path::new(&nowhere).exists());
    std::fs::remove_dir_all(&dir).ok();
}

/// Identical input gives identical output: two runs of `skin render` on the default scene (the head
/// scan at a small size, every pass on) write byte-identical EXR and PNG files, and the frame is
/// not trivially constant.
#[test]
fn identical_input_gives_identical_bytes() {
    let dir = temp_dir("determinism");
    let run = |name: &str| {
        let (exr, png) = (
            dir.join(format!("{name}.exr")),
            dir.join(format!("{name}.png")),
        );
        let out = skin(&[
            "render",
            "--out",
            exr.to_str().unwrap(),
            "--png",
            png.to_str().unwrap(),
            "--width",
            "64",
            "--height",
            "64",
            "--irradiance-size",
            "128",
            "--shadow-size",
            "128",
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        (std::fs::read(&exr).unwrap(), std::fs::read(&png).unwrap())
    };
    let (exr_a, png_a) = run("a");
    let (exr_b, png_b) = run("b");
    assert!(exr_a == exr_b, "the two EXR files differ");
    assert!(png_a == png_b, "the two PNG files differ");
    let (_, _, rgba) = skin_io::read_exr_rgba(dir.join("a.exr")).unwrap();
    let lit = rgba.chunks_exact(4).filter(|p| p[0] > 0.0).count();
    let distinct: std::collections::BTreeSet<u32> = rgba.iter().map(|v| v.to_bits()).collect();
    eprintln!(
        "determinism: {} EXR bytes and {} PNG bytes identical over two runs; {lit} of 4096 pixels lit, \
         {} distinct sample values",
        exr_a.len(),
        png_a.len(),
        distinct.len()
    );
    assert!(lit > 1000 && distinct.len() > 500);
    std::fs::remove_dir_all(&dir).ok();
}
