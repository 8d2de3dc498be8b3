//! `skin compare` end to end: identical files give exactly zero, a constant offset gives its known
//! RMSE and relative error in the JSON, the difference image is written (and only on success), and
//! bad input (size mismatch, NaN, a file that is not an EXR, a bad --mask) fails naming the cause.

mod common;

use std::path::Path;

use common::{arg, fails, ok, ok_json, temp_dir};

fn write_exr(path: &Path, w: u32, h: u32, f: impl Fn(u32, u32) -> [f32; 4]) {
    let mut rgba = Vec::new();
    for y in 0..h {
        for x in 0..w {
            rgba.extend(f(x, y));
        }
    }
    skin_io::write_exr_rgba(path, w, h, &rgba, skin_io::Precision::Half).unwrap();
}

#[test]
fn identical_files_give_zero_and_an_offset_gives_its_rmse() {
    let dir = temp_dir("compare-ok");
    let (a, b, c) = (dir.join("a.exr"), dir.join("b.exr"), dir.join("c.exr"));
    write_exr(&a, 48, 32, |x, y| {
        [0.1 + 0.01 * x as f32, 0.05 * (y % 7) as f32, 0.2, 1.0]
    });
    std::fs::copy(&a, &b).unwrap();
    let diff = dir.join("diff.png");
    let v = ok_json(&["compare", arg(&a), arg(&b), "--json", "--diff", arg(&diff)]);
    for key in common::COMPARE_METRICS {
        assert_eq!(v[key].as_f64(), Some(0.0), "{key}: {v}");
    }
    assert_eq!(v["pixels"].as_u64(), Some(48 * 32));
    let png = image::open(&diff).unwrap().into_rgb8();
    assert_eq!(png.dimensions(), (48, 32));
    assert!(
        png.pixels().all(|p| p.0 == [0, 0, 0]),
        "no difference is black"
    );

    // 0.25 -> 0.3125 in every channel (both exact in half floats).
    write_exr(&a, 16, 16, |_, _| [0.25, 0.25, 0.25, 1.0]);
    write_exr(&c, 16, 16, |_, _| [0.3125, 0.3125, 0.3125, 1.0]);
    let v = ok_json(&["compare", arg(&a), arg(&c), "--json", "--mask", "lit"]);
    assert_eq!(v["rmse"].as_f64(), Some(0.0625), "{v}");
    assert_eq!(v["mean_relative_error"].as_f64(), Some(0.25));
    assert_eq!(v["max_error"].as_f64(), Some(0.0625));
    assert_eq!(v["mask"].as_str(), Some("lit"));
    assert_eq!(v["flip_tonemap"].as_str(), Some("reinhard"));
    assert!(v["flip_mean"].as_f64().unwrap() > 0.0);

    // The text report names every metric.
    let text = ok(&["compare", arg(&a), arg(&c)]).stdout;
    for needle in [
        "RMSE",
        "mean relative error",
        "max error",
        "99th percentile",
        "FLIP mean",
    ] {
        assert!(text.contains(needle), "{needle} missing: {text}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_input_names_the_cause_and_writes_no_picture() {
    let dir = temp_dir("compare-bad");
    let (a, small, nan, junk) = (
        dir.join("a.exr"),
        dir.join("small.exr"),
        dir.join("nan.exr"),
        dir.join("junk.exr"),
    );
    write_exr(&a, 8, 8, |_, _| [0.5, 0.5, 0.5, 1.0]);
    write_exr(&small, 8, 4, |_, _| [0.5, 0.5, 0.5, 1.0]);
    write_exr(&nan, 8, 8, |x, y| {
        if (x, y) == (3, 5) {
            [0.5, f32::NAN, 0.5, 1.0]
        } else {
            [0.5; 4]
        }
    });
    std::fs::write(&junk, b"not an exr").unwrap();
    let missing = dir.join("missing.exr");
    let diff = dir.join("diff.png");
    let d = arg(&diff);
    let cases: [(Vec<&str>, Vec<&str>); 5] = [
        (
            vec![arg(&a), arg(&small)],
            vec!["size mismatch", "a.exr is 8 x 8", "small.exr is 8 x 4"],
        ),
        (
            vec![arg(&a), arg(&nan)],
            vec!["nan.exr", "pixel (3, 5) channel G is NaN"],
        ),
        (vec![arg(&junk), arg(&a)], vec!["junk.exr"]),
        (vec![arg(&a), arg(&missing)], vec!["missing.exr"]),
        (
            vec![arg(&a), arg(&a), "--mask", "some"],
            vec!["mask", "some"],
        ),
    ];
    for (files, needles) in cases {
        let mut args = vec!["compare"];
        args.extend(&files);
        args.extend(["--diff", d]);
        let stderr = fails(&args);
        for needle in needles {
            assert!(
                stderr.contains(needle),
                "{args:?}: the error should name {needle:?}: {stderr}"
            );
        }
        assert!(!diff.exists(), "{args:?} wrote a difference image");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// --montage: reference | test | difference with 4-pixel gaps; --crop and --zoom pick and enlarge a
/// rectangle (nearest neighbour); the test's one bright pixel is a zoom x zoom block in the test
/// panel and a coloured block in the difference panel; a crop outside the image is an error.
#[test]
fn montage_places_reference_test_and_difference() {
    let dir = temp_dir("compare-montage");
    let (a, b) = (dir.join("a.exr"), dir.join("b.exr"));
    write_exr(&a, 20, 10, |_, _| [0.2, 0.2, 0.2, 1.0]);
    write_exr(&b, 20, 10, |x, y| {
        if (x, y) == (5, 4) {
            [4.0, 4.0, 4.0, 1.0]
        } else {
            [0.2, 0.2, 0.2, 1.0]
        }
    });
    let m = dir.join("m.png");
    let (a_s, b_s, m_s) = (arg(&a), arg(&b), arg(&m));
    ok(&["compare", a_s, b_s, "--montage", m_s]);
    let png = image::open(&m).unwrap().into_rgb8();
    assert_eq!(png.dimensions(), (3 * 20 + 2 * 4, 10));
    assert_eq!(
        png.get_pixel(20, 0).0,
        [48, 48, 48],
        "gap after the reference"
    );
    assert_eq!(
        png.get_pixel(5, 4),
        png.get_pixel(0, 0),
        "reference is flat"
    );
    assert!(
        png.get_pixel(24 + 5, 4).0[0] > png.get_pixel(24, 0).0[0] + 50,
        "test's speck"
    );
    assert_ne!(
        png.get_pixel(48 + 5, 4).0,
        [0, 0, 0],
        "difference shows the speck"
    );
    assert_eq!(png.get_pixel(48, 0).0, [0, 0, 0], "no difference elsewhere");

    ok(&[
        "compare",
        a_s,
        b_s,
        "--montage",
        m_s,
        "--crop",
        "4,3,3,2",
        "--zoom",
        "5",
    ]);
    let png = image::open(&m).unwrap().into_rgb8();
    assert_eq!(png.dimensions(), (3 * 15 + 2 * 4, 10));
    // Pixel (5, 4) is crop pixel (1, 1): the block [5, 10) x [5, 10) of the test panel (at x 19).
    let speck = png.get_pixel(19 + 5, 5).0;
    assert_eq!(png.get_pixel(19 + 9, 9).0, speck);
    assert_ne!(png.get_pixel(19 + 4, 5).0, speck);

    let err = fails(&["compare", a_s, b_s, "--montage", m_s, "--crop", "18,0,4,4"]);
    assert!(err.contains("leaves the 20 x 10 image"), "{err}");
    let err = fails(&["compare", a_s, b_s, "--crop", "0,0,4,4"]);
    assert!(err.contains("--montage"), "{err}");
}
