//! skin-io round trips and encodings, each against an independently known value.

use std::path::PathBuf;

use half::f16;
use skin_io::*;

fn scratch_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("skin-io-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A deterministic test image spanning tiny, ordinary, large and negative values.
fn pattern(w: u32, h: u32) -> Vec<f32> {
    let mut v = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let t = (x * 7 + y * 13) as f32;
            v.extend_from_slice(&[
                t * 0.001_234_5,
                (t * 0.37).sin() * 100.0,
                1.0e-3 / (1.0 + t),
                (x as f32) / (w as f32),
            ]);
        }
    }
    v
}

fn files_in(dir: &std::path::Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn exr_float_round_trip_is_bit_exact() {
    let dir = scratch_dir("float");
    let path = dir.join("a.exr");
    let (w, h) = (37, 23);
    let data = pattern(w, h);
    write_exr_rgba(&path, w, h, &data, Precision::Float).unwrap();
    let (rw, rh, back) = read_exr_rgba(&path).unwrap();
    assert_eq!((rw, rh), (w, h));
    assert_eq!(back.len(), data.len());
    for (i, (a, b)) in data.iter().zip(&back).enumerate() {
        assert_eq!(a.to_bits(), b.to_bits(), "sample {i}: wrote {a}, read {b}");
    }
    // Only the final file remains: the temporary was renamed away.
    assert_eq!(files_in(&dir), vec!["a.exr".to_owned()]);
}

#[test]
fn exr_half_round_trip_is_exact_to_half_precision() {
    let dir = scratch_dir("half");
    let path = dir.join("b.exr");
    let (w, h) = (16, 9);
    let data = pattern(w, h);
    write_exr_rgba(&path, w, h, &data, Precision::Half).unwrap();
    let (rw, rh, back) = read_exr_rgba(&path).unwrap();
    assert_eq!((rw, rh), (w, h));
    for (i, (a, b)) in data.iter().zip(&back).enumerate() {
        // The file must hold exactly the nearest half (round-to-nearest-even), widened exactly.
        let expected = f16::from_f32(*a).to_f32();
        assert_eq!(
            expected.to_bits(),
            b.to_bits(),
            "sample {i}: wrote {a}, read {b}"
        );
        // And that is within half's relative precision 2^-11 of the input (normal range).
        if a.abs() > 1.0e-4 {
            assert!((b - a).abs() <= a.abs() * 2f32.powi(-11), "sample {i}");
        }
    }
}

#[test]
fn writing_into_a_missing_directory_errors_and_leaves_no_file() {
    let dir = scratch_dir("missing");
    let path = dir.join("no-such-folder").join("x.exr");
    let data = pattern(4, 4);
    let err = write_exr_rgba(&path, 4, 4, &data, Precision::Half).unwrap_err();
    assert!(
        err.to_string().contains("x.exr"),
        "error names the file: {err}"
    );
    assert!(!path.exists());
    let err =
        write_png_preview(dir.join("no-such-folder").join("x.png"), 4, 4, &data, 0.0).unwrap_err();
    assert!(
        err.to_string().contains("x.png"),
        "error names the file: {err}"
    );
    assert!(
        files_in(&dir).is_empty(),
        "nothing left behind: {:?}",
        files_in(&dir)
    );
}

#[test]
fn wrong_buffer_length_is_a_typed_error() {
    let dir = scratch_dir("len");
    let err = write_exr_rgba(dir.join("c.exr"), 4, 4, &[0.0; 15], Precision::Float).unwrap_err();
    assert!(
        matches!(
            err,
            IoError::SizeMismatch {
                expected: 64,
                got: 15,
                ..
            }
        ),
        "{err}"
    );
    assert!(files_in(&dir).is_empty());
}

#[test]
fn srgb_encoding_of_half_linear_is_188() {
    // IEC 61966-2-1: 1.055 * 0.5^(1/2.4) - 0.055 = 0.7354 -> 187.5 -> 188.
    assert_eq!(linear_to_srgb8(0.5), 188);
    assert_eq!(linear_to_srgb8(0.0), 0);
    assert_eq!(linear_to_srgb8(1.0), 255);
    // Linear segment: 12.92 * 0.002 * 255 = 6.59 -> 7.
    assert_eq!(linear_to_srgb8(0.002), 7);
    for code in 0..=255u8 {
        assert_eq!(linear_to_srgb8(srgb8_to_linear(code)), code);
    }
}

#[test]
fn png_preview_encodes_half_linear_as_188() {
    let dir = scratch_dir("png");
    let path = dir.join("p.png");
    // Clamp tonemap, exposure 0: the stored value is the pure sRGB encode of 0.5.
    let px = [0.5f32, 0.5, 0.5, 0.3].repeat(6);
    write_png_preview_with(&path, 3, 2, &px, 0.0, Tonemap::Clamp).unwrap();
    let tex = load_texture_rgba8(&path, true).unwrap();
    assert_eq!((tex.width, tex.height), (3, 2));
    assert!(
        tex.rgba8.chunks(4).all(|p| p == [188, 188, 188, 255]),
        "{:?}",
        &tex.rgba8[..4]
    );

    // Default preview: Reinhard x/(1+x) maps linear 1.0 to 0.5, and exposure -1 stop maps 2.0
    // to 1.0, so both read back as 188.
    let px = [1.0f32, 2.0, 0.0, 1.0].repeat(4);
    write_png_preview(&path, 2, 2, &px, 0.0).unwrap();
    let tex = load_texture_rgba8(&path, false).unwrap();
    assert_eq!(&tex.rgba8[..4], &[188, linear_to_srgb8(2.0 / 3.0), 0, 255]);
    write_png_preview(&path, 2, 2, &[2.0f32, 2.0, 2.0, 1.0].repeat(4), -1.0).unwrap();
    let tex = load_texture_rgba8(&path, false).unwrap();
    assert_eq!(&tex.rgba8[..4], &[188, 188, 188, 255]);
    assert_eq!(files_in(&dir), vec!["p.png".to_owned()]);
}

#[test]
fn aces_fit_matches_narkowicz_at_known_points() {
    // f(1) = 2.54 / 3.16; f(0) = 0; saturates to 1 for large inputs.
    assert!((Tonemap::AcesFitted.apply(1.0) - 2.54 / 3.16).abs() < 1e-6);
    assert_eq!(Tonemap::AcesFitted.apply(0.0), 0.0);
    assert_eq!(Tonemap::AcesFitted.apply(1.0e6), 1.0);
    assert_eq!(Tonemap::Reinhard.apply(3.0), 0.75);
}

#[test]
fn missing_or_unreadable_texture_names_the_file() {
    let dir = scratch_dir("tex");
    let missing = dir.join("nope.png");
    let err = load_texture_rgba8(&missing, true).unwrap_err();
    assert!(matches!(err, IoError::MissingFile { .. }));
    assert!(err.to_string().contains("nope.png"), "{err}");

    let garbage = dir.join("garbage.png");
    std::fs::write(&garbage, b"this is not a png").unwrap();
    let err = load_texture_rgba8(&garbage, true).unwrap_err();
    assert!(matches!(err, IoError::TextureRead { .. }));
    assert!(err.to_string().contains("garbage.png"), "{err}");
}

#[test]
fn missing_exr_names_the_file() {
    let err = read_exr_rgba("/definitely/not/here.exr").unwrap_err();
    assert!(err.to_string().contains("here.exr"), "{err}");
}

const OLD: &[u8] = b"the previous output, which a failed write must not touch";

#[test]
fn a_failed_write_leaves_the_existing_file_untouched_and_no_temporary() {
    let dir = scratch_dir("atomic-fail");
    let path = dir.join("out.json");
    std::fs::write(&path, OLD).unwrap();
    // The writer gets half way, then fails (a full disk, an encoder error).
    let err = write_atomic_with(&path, |tmp| {
        std::fs::write(tmp, b"{\"half\": ").unwrap();
        Err(IoError::Write {
            path: path.clone(),
            source: std::io::Error::other("injected failure"),
        })
    })
    .unwrap_err();
    assert!(err.to_string().contains("injected failure"), "{err}");
    assert_eq!(std::fs::read(&path).unwrap(), OLD);
    assert_eq!(files_in(&dir), vec!["out.json".to_owned()]);
    // And a write that succeeds replaces it whole.
    write_atomic(&path, b"{}").unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), b"{}");
    assert_eq!(files_in(&dir), vec!["out.json".to_owned()]);
}

#[test]
fn staged_writes_are_all_or_nothing() {
    let dir = scratch_dir("staged");
    let (exr, png) = (dir.join("frame.exr"), dir.join("frame.png"));
    std::fs::write(&exr, OLD).unwrap();
    let rgba = pattern(4, 3);
    // The EXR is staged, then the PNG fails (its folder is missing): neither file changes.
    let mut files = StagedWrites::new();
    files.exr(&exr, 4, 3, &rgba, Precision::Half).unwrap();
    let err = files
        .png_preview(
            dir.join("missing/frame.png"),
            4,
            3,
            &rgba,
            0.0,
            Tonemap::Reinhard,
        )
        .unwrap_err();
    assert!(err.to_string().contains("frame.png"), "{err}");
    drop(files);
    assert_eq!(std::fs::read(&exr).unwrap(), OLD);
    assert_eq!(files_in(&dir), vec!["frame.exr".to_owned()]);

    // Both staged, then committed: both appear, no temporary remains.
    let mut files = StagedWrites::new();
    files.exr(&exr, 4, 3, &rgba, Precision::Half).unwrap();
    files
        .png_preview(&png, 4, 3, &rgba, 0.0, Tonemap::Reinhard)
        .unwrap();
    assert_eq!(
        std::fs::read(&exr).unwrap(),
        OLD,
        "nothing changes before commit"
    );
    files.commit().unwrap();
    assert_eq!(read_exr_rgba(&exr).unwrap().0, 4);
    assert_eq!(load_texture_rgba8(&png, true).unwrap().width, 4);
    assert_eq!(
        files_in(&dir),
        vec!["frame.exr".to_owned(), "frame.png".to_owned()]
    );
}

#[test]
fn a_failed_rename_removes_every_temporary() {
    let dir = scratch_dir("rename-fail");
    // The first target is a folder with a file in it: rename cannot replace it.
    std::fs::create_dir_all(dir.join("taken.exr")).unwrap();
    std::fs::write(dir.join("taken.exr/inside"), b"x").unwrap();
    let mut files = StagedWrites::new();
    files.bytes(dir.join("taken.exr"), b"new").unwrap();
    files.bytes(dir.join("second.bin"), b"new").unwrap();
    let err = files.commit().unwrap_err();
    assert!(err.to_string().contains("taken.exr"), "{err}");
    assert_eq!(files_in(&dir), vec!["taken.exr".to_owned()]);
}

#[test]
fn input_files_that_are_not_regular_files_are_refused_by_name() {
    let dir = scratch_dir("inputs");
    let msg = |p: &std::path::Path, limit| read_input_file(p, limit).unwrap_err().to_string();
    let e = msg(&dir, 1 << 20);
    assert!(e.contains("is a folder, not a file"), "{e}");
    let e = msg(std::path::Path::new("/dev/zero"), 1 << 20);
    assert!(e.contains("/dev/zero is a device, not a file"), "{e}");
    let fifo = dir.join("pipe");
    assert!(std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let e = msg(&fifo, 1 << 20);
    assert!(e.contains("pipe is a FIFO, not a file"), "{e}");
    let link = dir.join("link");
    std::os::unix::fs::symlink(dir.join("nowhere"), &link).unwrap();
    let e = msg(&link, 1 << 20);
    assert!(e.contains("link is a broken symbolic link"), "{e}");
    let e = msg(&dir.join("absent"), 1 << 20);
    assert!(e.contains("absent does not exist"), "{e}");
    std::fs::write(dir.join("big"), vec![b'x'; 2000]).unwrap();
    let e = msg(&dir.join("big"), 1000);
    assert!(e.contains("big is 2000 bytes; at most 1000"), "{e}");
    assert_eq!(read_input_file(dir.join("big"), 2000).unwrap().len(), 2000);
}

/// Header bombs from the corpus (tests/corpus/images, written by skin-fuzz's
/// write_corpus_images): refused from the header with the claimed size, before any decoding.
#[test]
fn decoders_refuse_header_bombs_before_decoding() {
    let corpus = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/corpus/images");
    for (file, claimed) in [
        ("bomb-100000.png", "100000x100000"),
        ("bomb-65535.jpg", "65535x65535"),
    ] {
        let started = std::time::Instant::now();
        let err = load_texture_rgba8(corpus.join(file), true).unwrap_err();
        assert!(
            matches!(err, IoError::ImageTooLarge { .. }),
            "{file}: {err}"
        );
        assert!(err.to_string().contains(claimed), "{err}");
        assert!(
            started.elapsed().as_secs_f64() < 1.0,
            "{file} took {:?}",
            started.elapsed()
        );
    }
    let err = read_exr_rgba(corpus.join("bomb-100000.exr")).unwrap_err();
    assert!(matches!(err, IoError::ImageTooLarge { .. }), "{err}");
    assert!(err.to_string().contains("100000x100000"), "{err}");
}

#[test]
fn radiance_check_names_the_first_bad_texel() {
    let mut rgba = vec![0.25f32; 3 * 2 * 4];
    check_radiance("env.exr", 3, 2, &rgba).unwrap();
    rgba[(3 + 2) * 4 + 1] = f32::NAN; // texel (2, 1), G
    let e = check_radiance("env.exr", 3, 2, &rgba)
        .unwrap_err()
        .to_string();
    assert!(e.contains("env.exr: texel (2, 1) channel G = NaN"), "{e}");
    rgba[(3 + 2) * 4 + 1] = 0.25;
    rgba[3] = f32::NAN; // alpha is not radiance
    check_radiance("env.exr", 3, 2, &rgba).unwrap();
    rgba[4] = -1.0; // texel (1, 0), R
    let e = check_radiance("env.exr", 3, 2, &rgba)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("texel (1, 0) channel R = -1") && e.contains("negative"),
        "{e}"
    );
}
