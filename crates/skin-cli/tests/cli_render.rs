//! `skin render` end to end on the default device (lavapipe here), with sync validation on: the
//! embedded default scene renders, `--dump-passes` writes every documented intermediate, bad input
//! fails with a message naming the cause and leaves no output file behind, and the same input gives
//! the same bytes. (The bad-input corpus is `corpus.rs`.)

mod common;

use std::path::Path;

use common::{arg, fails, ok, temp_dir};

#[test]
fn default_scene_renders_and_dumps_every_pass() {
    let dir = temp_dir("render-ok");
    let (exr, passes) = (dir.join("frame.exr"), dir.join("passes"));
    let stderr = ok(&[
        "render",
        "--out",
        arg(&exr),
        "--dump-passes",
        arg(&passes),
        "--width",
        "96",
        "--height",
        "64",
        "--irradiance-size",
        "128",
        "--shadow-size",
        "256",
        "--validate",
    ])
    .stderr;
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
    // stretch map stretch1..stretch5), the final pass's sum accumulated during the chain, the
    // lights' shadow visibility for the specular.
    let mut names = vec!["irradiance", "stretch", "tsm_term", "final", "tsm0", "tsm1"];
    names.extend(["accumulated", "shadow_visibility"]);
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
    accumulated_is_the_weighted_sum_plus_tsm_light(&passes);
    std::fs::remove_dir_all(&dir).ok();
}

/// d'Eon's published six-Gaussian skin weights (GPU Gems 3 table 14-1; the default scene's
/// `preset = "deon-skin"`), Gaussian i's (r, g, b).
const DEON_WEIGHTS: [[f32; 3]; 6] = [
    [0.233, 0.455, 0.649],
    [0.100, 0.336, 0.344],
    [0.118, 0.198, 0.0],
    [0.113, 0.007, 0.007],
    [0.358, 0.004, 0.0],
    [0.078, 0.0, 0.0],
];

/// `accumulated.exr` against the dumped chain (skin-render passes/accumulate.rs):
/// acc(q) = sum_i w_i B_i(q) + [tsm] sum_i T_i fade_i term.w(q) B_i(term.yz(q)), B_0 the (dilated)
/// irradiance and B_i = blur{i}, all at the irradiance's size here (no reduced chain), so every
/// B_i is read at q's own texel. Where the TSM term's weight term.w is 0 no light comes through
/// and acc.rgb is the weighted sum alone, to within float rounding (six products and sums in
/// f32: 8 * 6 ulp of the sum of |w_i B_i|); elsewhere the light through adds, never takes away.
fn accumulated_is_the_weighted_sum_plus_tsm_light(passes: &Path) {
    let read = |name: &str| {
        let (_, _, rgba) = skin_io::read_exr_rgba(passes.join(format!("{name}.exr")))
            .unwrap_or_else(|e| panic!("{name}.exr: {e}"));
        rgba
    };
    let acc = read("accumulated");
    let term = read("tsm_term");
    let b: Vec<Vec<f32>> = std::iter::once(read("irradiance"))
        .chain((1..6).map(|i| read(&format!("blur{i}"))))
        .collect();
    let (mut unlit_texels, mut lit_through, mut worst) = (0, 0, 0.0f32);
    for q in 0..acc.len() / 4 {
        for c in 0..3 {
            let terms = (0..6).map(|i| DEON_WEIGHTS[i][c] * b[i][q * 4 + c]);
            let sum: f32 = terms.clone().sum();
            let tol = 8.0 * 6.0 * f32::EPSILON * terms.map(f32::abs).sum::<f32>();
            let got = acc[q * 4 + c];
            assert!(got.is_finite(), "accumulated texel {q} channel {c}: {got}");
            if term[q * 4 + 3] == 0.0 {
                assert!(
                    (got - sum).abs() <= tol,
                    "texel {q} channel {c} (no TSM light): accumulated {got}, sum w_i B_i {sum}"
                );
                worst = worst.max((got - sum).abs() / sum.abs().max(f32::MIN_POSITIVE));
            } else {
                assert!(
                    got >= sum - tol,
                    "texel {q} channel {c}: accumulated {got} < sum w_i B_i {sum}"
                );
                if got > sum + tol {
                    lit_through += 1;
                }
            }
        }
        unlit_texels += usize::from(term[q * 4 + 3] == 0.0);
    }
    eprintln!(
        "accumulated: {unlit_texels} texels without TSM light (worst relative difference \
         {worst:e}), {lit_through} channels lit through"
    );
    // Both cases occur, so both checks above ran: measured 2416 of the 16384 texels without TSM
    // light (equal to the sum to the bit), 455 channels lit through.
    assert!(
        unlit_texels >= 1000,
        "{unlit_texels} texels without TSM light"
    );
    assert!(lit_through > 0, "no texel gets TSM light");
}

#[test]
fn bad_input_names_the_cause_and_writes_nothing() {
    let dir = temp_dir("render-bad");
    let exr = dir.join("never.exr");
    let exr_arg = arg(&exr);
    let missing = dir.join("missing.toml");
    let cases: [(Vec<&str>, &str); 3] = [
        (
            vec!["render", "--scene", arg(&missing), "--out", exr_arg],
            "missing.toml",
        ),
        (vec!["render", "--width", "0", "--out", exr_arg], "--width"),
        (
            vec!["render", "--frames", "0", "--out", exr_arg],
            "--frames",
        ),
    ];
    for (args, needle) in cases {
        let stderr = fails(&args);
        assert!(
            stderr.contains(needle),
            "{args:?}: error should name {needle}: {stderr}"
        );
        assert!(!exr.exists(), "{args:?} left an output file");
    }
    // An output folder that does not exist: the render runs, the write fails cleanly, no file appears.
    let nowhere = dir.join("no/such/dir/frame.exr");
    let stderr = fails(&[
        "render",
        "--width",
        "32",
        "--height",
        "32",
        "--irradiance-size",
        "64",
        "--out",
        arg(&nowhere),
        "--validate",
    ]);
    assert!(stderr.contains("frame.exr"), "{stderr}");
    assert!(!Path::new(&nowhere).exists());
    std::fs::remove_dir_all(&dir).ok();
}

/// Identical input gives identical output: two runs of `skin render` on the default scene (the head
/// scan at a small size, every pass on) write byte-identical EXR and PNG files, and the frame is
/// not trivially constant.
#[test]
fn identical_input_gives_identical_bytes() {
    let dir = temp_dir("render-determinism");
    let run = |name: &str| {
        let (exr, png) = (
            dir.join(format!("{name}.exr")),
            dir.join(format!("{name}.png")),
        );
        ok(&[
            "render",
            "--out",
            arg(&exr),
            "--png",
            arg(&png),
            "--width",
            "64",
            "--height",
            "64",
            "--irradiance-size",
            "128",
            "--shadow-size",
            "128",
        ]);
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
