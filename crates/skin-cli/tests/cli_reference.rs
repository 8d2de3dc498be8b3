//! `skin render` with `[render] method = "reference"` (or `--method reference`): the CPU reference
//! writes the same EXR size and layout as the real-time path (alpha = coverage), a flat plane shows
//! Rd E / pi, `skin compare` of reference and real-time runs, and what does not apply to the
//! reference is an error naming the option.

use std::f64::consts::PI;
mod common;

use common::{arg, fails, ok, ok_json, temp_dir};

/// An 80 mm square skin1 plane filling a 24 x 16 image, directional E = 2, specular off.
fn plane_scene(method: &str) -> String {
    format!(
        r#"
        [camera]
        position = [0.0, 0.0, 120.0]
        target = [0.0, 0.0, 0.0]
        fov_y_deg = 20.0
        width = 24
        height = 16
        [[light]]
        kind = "directional"
        direction = [0.0, 0.0, -1.0]
        irradiance = [2.0, 2.0, 2.0]
        [environment]   # black: nothing inherited from the default scene's ambient
        constant = [0.0, 0.0, 0.0]
        [mesh]
        primitive = "plane"
        size = [80.0, 80.0]
        segments = 4
        [material]
        preset = "skin1"
        profile = "dipole"
        albedo = [1.0, 1.0, 1.0]
        [render]
        method = "{method}"
        irradiance_size = 128
        shadow_size = 128
        specular = false
        "#
    )
}

#[test]
fn reference_method_writes_the_real_time_layout_and_rd_e_over_pi() {
    let dir = temp_dir("reference-plane");
    let scene = dir.join("plane.toml");
    std::fs::write(&scene, plane_scene("reference")).unwrap();
    let (reference, texture) = (dir.join("reference.exr"), dir.join("texture.exr"));
    let png = dir.join("reference.png");
    let stdout = ok(&[
        "render",
        "--scene",
        arg(&scene),
        "--out",
        arg(&reference),
        "--png",
        arg(&png),
    ])
    .stdout;
    assert!(stdout.contains("reference"), "{stdout}");
    assert!(dir.join("reference.png").is_file());

    // The same scene through the GPU path (the flag overrides the file).
    ok(&[
        "render",
        "--scene",
        arg(&scene),
        "--method",
        "texture",
        "--out",
        arg(&texture),
    ]);

    let (w, h, r) = skin_io::read_exr_rgba(&reference).unwrap();
    let (tw, th, t) = skin_io::read_exr_rgba(&texture).unwrap();
    assert_eq!((w, h), (24, 16));
    assert_eq!((tw, th), (w, h), "same size as the real-time frame");
    let rd = skin_profile::dipole::total_reflectance(&{
        let (_, s, a, eta) = skin_profile::presets::JENSEN_MEASURED[0];
        skin_profile::Medium::new(a, s, eta).unwrap()
    });
    let centre = ((h / 2 * w + w / 2) * 4) as usize;
    for c in 0..3 {
        let want = rd[c] * 2.0 / PI;
        // 0.1 % beyond r_max, half-float rounding (< 0.05 %).
        let ratio = r[centre + c] as f64 / want;
        assert!(
            (ratio - 0.9995).abs() < 1e-3,
            "channel {c}: {} vs {want}",
            r[centre + c]
        );
    }
    // Alpha is coverage in both: the plane covers every pixel here.
    assert!(r
        .chunks(4)
        .zip(t.chunks(4))
        .all(|(a, b)| a[3] == 1.0 && b[3] == 1.0));

    // skin compare reads both; the flat plane agrees closely.
    let v = ok_json(&["compare", arg(&reference), arg(&texture), "--json"]);
    let rel = v["mean_relative_error"].as_f64().unwrap();
    eprintln!(
        "skin1 plane: texture space vs reference: mean relative error {:.3} %",
        100.0 * rel
    );
    // Measured 0.058 % (the 0.1 % beyond r_max in red, half-float rounding, the fit).
    assert!(rel < 1.5e-3, "{v}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn options_that_do_not_apply_to_the_reference_are_errors() {
    let dir = temp_dir("reference-bad");
    let scene = dir.join("plane.toml");
    std::fs::write(&scene, plane_scene("reference")).unwrap();
    let exr = dir.join("never.exr");
    let (s, e) = (arg(&scene), arg(&exr));
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, plane_scene("raytraced")).unwrap();
    let cases: [(Vec<&str>, Vec<&str>); 3] = [
        (
            vec![
                "render",
                "--scene",
                s,
                "--out",
                e,
                "--dump-passes",
                arg(&dir),
            ],
            vec!["--dump-passes", "reference"],
        ),
        (
            vec![
                "render",
                "--scene",
                s,
                "--out",
                e,
                "--reference-quality",
                "0",
            ],
            vec!["quality 0"],
        ),
        (
            vec!["render", "--scene", arg(&bad), "--out", e],
            vec!["bad.toml", "raytraced"],
        ),
    ];
    for (args, needles) in cases {
        let stderr = fails(&args);
        for needle in needles {
            assert!(
                stderr.contains(needle),
                "{args:?}: should name {needle:?}: {stderr}"
            );
        }
        assert!(!exr.exists(), "{args:?} left an output file");
    }
    std::fs::remove_dir_all(&dir).ok();
}
