//! Issue 9: "each row also gets an absolute bound that you measure and state". The rows of the
//! README's accuracy table (`skin bench --accuracy-only`) for the procedural head and the head scan
//! (the default scene) at 128², each with its own material and with skin1 fitted by 4, 6 and 8
//! Gaussians, each against the brute-force reference of the same scene (reference quality 1):
//! RMSE over the lit pixels (`skin compare --mask lit`) at most the bound below.
//!
//! The errors are deterministic on one device (the real-time frames and the reference are), and
//! the reference's own noise at quality 1 is 0.013 % RMSE (skin-reference README). So a bound only
//! needs room for another driver's rounding and for small changes of the renderer; it is 1.15x
//! what was measured on lavapipe on 2026-12-24 (main b218181: the reference reading the final
//! pass's maps at the pixel's footprint, the specular's shadows from texture space; the README's
//! table is that run), tight enough that a change which makes a row 15 % worse fails here and has
//! to say why. The head scan's rows are bounded too since its reference reads the final pass's
//! maps at the pixel's footprint, as the GPU does (issue 9): before, one grazing specular rim
//! dominated every row (RMSE 0.057 in all of them, max error 1.38) and bounded nothing but the
//! rim. Its references cost about 21 s (scene material) and 36 s (skin1) at 128² on an idle
//! 2-core machine; the four tests took 372 s of wall time together on 2026-12-24 beside four other
//! builds (load average 6), about half that idle.

use skin_accuracy::{measure, reference_image, Row, Variant};
use skin_render::material::ProfileSource;
use skin_render::Scene;

/// The procedural head as the bench's accuracy rows take it: 128² camera, its own texture sizes.
fn procedural_head() -> Scene {
    let path = skin_render::scene::default_scene_dir().join("procedural-head.toml");
    let mut s = Scene::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    s.camera.width = 128;
    s.camera.height = 128;
    s
}

/// The default scene (the head scan) as the bench's accuracy rows take it: 128² camera, its own
/// irradiance (1024²) and shadow (2048²) sizes.
fn head_scan() -> Scene {
    let mut s = Scene::default_scene().unwrap_or_else(|e| panic!("default scene: {e}"));
    s.camera.width = 128;
    s.camera.height = 128;
    s
}

/// `s` with skin1's material (its Monte Carlo profile, fitted by 6 Gaussians unless a variant
/// says otherwise), labelled so.
fn with_skin1(mut s: Scene) -> Scene {
    s.material.profile = ProfileSource::Preset {
        name: "skin1".into(),
        gaussian_count: 6,
    };
    s.label = format!("{} with preset skin1", s.label);
    s
}

/// Every variant of `variants` against one reference of `scene`, on one validated context.
fn rows(label: &str, scene: &Scene, variants: &[Variant]) -> Vec<Row> {
    let reference = reference_image(scene, 1.0, false).unwrap_or_else(|e| panic!("{e}"));
    let ctx = skin_vk::testing::test_context(label);
    let rows: Vec<Row> = variants
        .iter()
        .map(|v| measure(&ctx, scene, v, &reference, 1).unwrap_or_else(|e| panic!("{e}")))
        .collect();
    ctx.finish()
        .unwrap_or_else(|e| panic!("{label}: validation messages or leaks: {e}"));
    rows
}

/// Each row's RMSE against 1.15x its measured value (`measured`, in the variants' order).
fn check(label: &str, rows: &[Row], measured: &[f64]) {
    assert_eq!(rows.len(), measured.len(), "{label}");
    let mut failures = Vec::new();
    for (r, &m) in rows.iter().zip(measured) {
        let bound = 1.15 * m;
        eprintln!(
            "{label}: {:<36} RMSE {:.5} (measured {m:.5}, bound {bound:.5})",
            r.variant.name, r.metrics.rmse
        );
        if r.metrics.rmse.is_nan() || r.metrics.rmse > bound {
            failures.push(format!(
                "{}: {:.5} > {bound:.5}",
                r.variant.name, r.metrics.rmse
            ));
        }
    }
    assert!(failures.is_empty(), "{label}: {failures:?}");
}

/// The scene's own material (d'Eon's Gaussians): scene settings, stretch off, seams off, TSM off,
/// the screen method (`measured`: the README table's rows).
#[test]
fn procedural_head_rows_within_their_bounds() {
    let s = procedural_head();
    let r = rows("bounds procedural head", &s, &Variant::standard());
    check(
        "procedural head",
        &r,
        &[0.00857, 0.00870, 0.00913, 0.00946, 0.00997],
    );
}

/// skin1 (its Monte Carlo profile) fitted by 4, 6 and 8 Gaussians, against skin1's reference.
#[test]
fn procedural_head_skin1_rows_within_their_bounds() {
    let s = with_skin1(procedural_head());
    let r = rows(
        "bounds procedural head skin1",
        &s,
        &Variant::gaussian_counts(),
    );
    check("procedural head, skin1", &r, &[0.00888, 0.00880, 0.00874]);
}

/// The head scan with its own material: scene settings, stretch off, seams off, TSM off, the
/// screen method.
#[test]
fn head_scan_rows_within_their_bounds() {
    let s = head_scan();
    let r = rows("bounds head scan", &s, &Variant::standard());
    check(
        "head scan",
        &r,
        &[0.02588, 0.02595, 0.02588, 0.02594, 0.02774],
    );
}

/// The head scan with skin1 fitted by 4, 6 and 8 Gaussians, against skin1's reference.
#[test]
fn head_scan_skin1_rows_within_their_bounds() {
    let s = with_skin1(head_scan());
    let r = rows("bounds head scan skin1", &s, &Variant::gaussian_counts());
    check("head scan, skin1", &r, &[0.02720, 0.02715, 0.02720]);
}
