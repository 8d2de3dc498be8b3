//! Known answers for every metric: identical images give exactly zero (FLIP too), a constant offset
//! gives its RMSE and relative error, a single outlier gives its max and the nearest-rank 99th
//! percentile, and bad input (size mismatch, NaN, unreadable file) is a clear error.

use skin_compare::{
    compare, percentile, write_rgb8_png, CompareError, CompareOptions, LinearImage, Mask,
};

fn constant(w: u32, h: u32, v: f32, label: &str) -> LinearImage {
    LinearImage::new(w, h, [v, v, v, 1.0].repeat((w * h) as usize), label).unwrap()
}

/// A smooth, non-trivial image (for FLIP, whose filters see structure).
fn pattern(w: u32, h: u32) -> LinearImage {
    let mut rgba = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let (u, v) = (x as f32 / w as f32, y as f32 / h as f32);
            rgba.extend_from_slice(&[
                0.5 + 0.4 * (6.0 * u).sin(),
                0.3 + 0.2 * (9.0 * v).cos(),
                0.1 + 0.1 * u * v,
                1.0,
            ]);
        }
    }
    LinearImage::new(w, h, rgba, "pattern").unwrap()
}

fn options(mask: Mask) -> CompareOptions {
    CompareOptions {
        mask,
        ..Default::default()
    }
}

#[test]
fn identical_images_give_exactly_zero() {
    let a = pattern(64, 48);
    for mask in [Mask::All, Mask::Lit] {
        let m = compare(&a, &a.clone(), &options(mask)).unwrap().metrics;
        assert_eq!(m.pixels, 64 * 48, "{mask:?}");
        assert_eq!(
            [
                m.rmse,
                m.mean_relative_error,
                m.max_error,
                m.p99_error,
                m.flip_mean,
                m.flip_p99
            ],
            [0.0; 6],
            "{mask:?}: {m:?}"
        );
    }
}

#[test]
fn identical_files_give_exactly_zero() {
    let dir = std::env::temp_dir().join(format!("skin-compare-files-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("a.exr");
    let a = pattern(40, 30);
    skin_io::write_exr_rgba(&path, 40, 30, &a.rgba, skin_io::Precision::Half).unwrap();
    let (r, t) = (
        LinearImage::load_exr(&path).unwrap(),
        LinearImage::load_exr(&path).unwrap(),
    );
    let m = compare(&r, &t, &CompareOptions::default()).unwrap().metrics;
    assert_eq!([m.rmse, m.max_error, m.flip_mean], [0.0; 3]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn constant_offset_gives_its_rmse_and_relative_error() {
    // 0.25 and 0.3125 are exact in f32, so every metric is exact: the offset 0.0625 and 0.0625/0.25.
    let (r, t) = (constant(32, 32, 0.25, "r"), constant(32, 32, 0.3125, "t"));
    let m = compare(&r, &t, &options(Mask::All)).unwrap().metrics;
    eprintln!("offset: {m:?}");
    assert_eq!(m.rmse, 0.0625);
    assert_eq!(m.mean_relative_error, 0.25);
    assert_eq!(m.max_error, 0.0625);
    assert_eq!(m.p99_error, 0.0625);
    assert_eq!(m.relative_floor, 0.01 * 0.25);
    // A larger offset is seen as a larger FLIP error; FLIP stays within [0, 1].
    let t2 = constant(32, 32, 0.5, "t2");
    let f2 = compare(&r, &t2, &options(Mask::All)).unwrap().metrics;
    assert!(
        0.0 < m.flip_mean && m.flip_mean < f2.flip_mean && f2.flip_p99 <= 1.0,
        "FLIP {} then {}",
        m.flip_mean,
        f2.flip_mean
    );
}

#[test]
fn single_outlier_gives_known_max_and_p99() {
    // 400 pixels: the outlier is 1 of 400, above the 99th percentile (rank ceil(0.99 * 400) = 396).
    let r = constant(20, 20, 0.5, "r");
    let mut t = r.clone();
    let (x, y) = (7u32, 13u32);
    t.rgba[((y * 20 + x) * 4 + 1) as usize] += 1.0; // G of pixel (7, 13): 0.5 -> 1.5
    let m = compare(&r, &t, &options(Mask::All)).unwrap().metrics;
    assert_eq!(m.max_error, 1.0);
    assert_eq!(m.max_error_at, (x, y));
    assert_eq!(m.p99_error, 0.0);
    assert!(
        (m.rmse - (1.0f64 / 1200.0).sqrt()).abs() < 1e-15,
        "{}",
        m.rmse
    );
    assert!((m.mean_relative_error - 2.0 / 1200.0).abs() < 1e-15);
    // 25 pixels: rank ceil(0.99 * 25) = 25, the outlier itself.
    let r = constant(5, 5, 0.5, "r");
    let mut t = r.clone();
    t.rgba[4 * 12] = 0.25;
    let m = compare(&r, &t, &options(Mask::All)).unwrap().metrics;
    assert_eq!((m.max_error, m.p99_error), (0.25, 0.25));
}

#[test]
fn nearest_rank_percentile() {
    let mut v: Vec<f64> = (1..=200).map(f64::from).collect();
    assert_eq!(percentile(&mut v, 0.99), 198.0);
    assert_eq!(percentile(&mut v, 0.5), 100.0);
    assert_eq!(percentile(&mut v, 1.0), 200.0);
    assert_eq!(percentile(&mut [], 0.99), 0.0);
}

#[test]
fn lit_mask_drops_black_background_but_keeps_light_added_by_the_test() {
    // Left half lit (0.2), right half black in the reference; the test adds a speck in the black.
    let (w, h) = (16u32, 8u32);
    let mut r = constant(w, h, 0.0, "r");
    for y in 0..h {
        for x in 0..w / 2 {
            r.rgba[((y * w + x) * 4) as usize..][..3].copy_from_slice(&[0.2; 3]);
        }
    }
    let mut t = r.clone();
    let speck = (3 * w + 12) as usize;
    t.rgba[4 * speck..4 * speck + 3].copy_from_slice(&[0.05; 3]);
    let c = compare(&r, &t, &options(Mask::Lit)).unwrap();
    assert_eq!(c.metrics.pixels, (w * h / 2 + 1) as usize);
    assert!(c.mask[speck] && !c.mask[speck + 1] && c.mask[0]);
    assert_eq!(c.metrics.max_error, 0.05f32 as f64);
}

#[test]
fn bad_input_is_a_clear_error() {
    let e = compare(
        &constant(4, 4, 0.1, "ref.exr"),
        &constant(4, 3, 0.1, "test.exr"),
        &CompareOptions::default(),
    )
    .unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, CompareError::SizeMismatch { .. }));
    assert!(
        msg.contains("ref.exr is 4 x 4") && msg.contains("test.exr is 4 x 3"),
        "{msg}"
    );

    let mut rgba = [0.5f32; 4 * 6].to_vec();
    rgba[4 * 4 + 2] = f32::NAN; // pixel 4 = (1, 1) in a 3 x 2 image, channel B
    rgba[0] = f32::INFINITY;
    let msg = LinearImage::new(3, 2, rgba, "nan.exr")
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("nan.exr")
            && msg.contains("(0, 0) channel R is inf")
            && msg.contains("2 non-finite"),
        "{msg}"
    );

    let msg = LinearImage::load_exr("/nonexistent/missing.exr")
        .unwrap_err()
        .to_string();
    assert!(msg.contains("/nonexistent/missing.exr"), "{msg}");
}

#[test]
fn difference_image_colours_and_exact_png_codes() {
    // Orange where brighter, blue where darker, black where equal, grey outside the mask.
    let d = [0.1, -0.05, 0.0, 0.3];
    let (rgb, scale) =
        skin_compare::false_colour::difference_rgb8(&d, &[true, true, true, false], Some(0.1));
    assert_eq!(scale, 0.1);
    assert_eq!(&rgb[0..3], &[255, 115, 26]);
    assert_eq!(&rgb[3..6], &[19, 70, 128]);
    assert_eq!(&rgb[6..9], &[0, 0, 0]);
    assert_eq!(&rgb[9..12], &[48, 48, 48]);

    // Every 8-bit code survives the PNG writer (sRGB decode, clamp curve, sRGB encode).
    let codes: Vec<u8> = (0..=255u8).flat_map(|c| [c, 255 - c, c / 2]).collect();
    let dir = std::env::temp_dir().join(format!("skin-compare-png-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("codes.png");
    write_rgb8_png(&path, 256, 1, &codes).unwrap();
    let back = image::open(&path).unwrap().into_rgb8().into_raw();
    assert_eq!(back, codes);
    let _ = std::fs::remove_dir_all(&dir);
}
