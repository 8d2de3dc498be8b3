//! `skin proof` end to end on the default device (lavapipe here), with sync validation on.

mod common;

use common::{arg, fails, ok, temp_dir};

/// Width and height from a PNG's IHDR chunk (bytes 16..24, big-endian).
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
    let be = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().unwrap());
    (be(16), be(20))
}

#[test]
fn proof_writes_exr_png_dot_and_prints_graph_and_timings() {
    let dir = temp_dir("proof");
    let (exr, png, dot) = (dir.join("p.exr"), dir.join("p.png"), dir.join("g.dot"));
    let stdout = ok(&[
        "proof",
        "--out",
        arg(&exr),
        "--png",
        arg(&png),
        "--dot",
        arg(&dot),
        "--size",
        "64",
        "--sigma",
        "2",
        "--frames",
        "3",
        "--validate",
    ])
    .stdout;
    for pass in ["mesh", "blur_u", "blur_v", "composite"] {
        assert!(stdout.contains(pass), "stdout lacks {pass}:\n{stdout}");
    }
    assert!(stdout.contains("barrier"), "no graph dump:\n{stdout}");
    assert!(stdout.contains("median of 3 frame(s)"), "{stdout}");
    assert!(stdout.contains(" ms"), "{stdout}");

    let (w, h, rgba) = skin_io::read_exr_rgba(&exr).expect("read the EXR back");
    assert_eq!((w, h), (64, 64));
    // The corner is background far from the sphere: blurred = clear colour, so the composite is
    // 1.5 x CLEAR there (within an f16 ulp).
    let clear = skin_render::proof::CLEAR;
    for c in 0..3 {
        let want = clear[c] * (1.0 + skin_render::proof::COMPOSITE_BLUR_WEIGHT);
        assert!((rgba[c] - want).abs() < 1e-4, "corner[{c}] = {}", rgba[c]);
    }
    // The sphere is in the middle and brighter than the background.
    let i = (32 * 64 + 32) * 4;
    assert!(
        rgba[i..i + 3].iter().any(|v| *v > 0.2),
        "{:?}",
        &rgba[i..i + 4]
    );

    assert_eq!(png_size(&std::fs::read(&png).unwrap()), (64, 64));
    let dot_text = std::fs::read_to_string(&dot).unwrap();
    assert!(dot_text.starts_with("digraph") && dot_text.contains("blur_v"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn proof_rejects_zero_size_and_negative_sigma_naming_them() {
    let err = fails(&["proof", "--out", "never.exr", "--size", "0"]);
    assert!(err.contains("--size"), "{err}");
    let err = fails(&["proof", "--out", "never.exr", "--sigma", "-1"]);
    assert!(err.contains("--sigma"), "{err}");
    assert!(!std::path::Path::new("never.exr").exists());
}
