//! Issue 9: "each row also gets an absolute bound that you measure and state". The rows of the
//! README's accuracy table (`skin bench --accuracy-only`) for the procedural head at 128², with
//! its own material and with skin1 fitted by 4, 6 and 8 Gaussians, each against the brute-force
//! reference of the same scene (reference quality 1): RMSE over the lit pixels (`skin compare
//! --mask lit`) at most the bound below.
//!
//! The errors are deterministic on one device (the real-time frames and the reference are), and
//! the reference's own noise at quality 1 is 0.013 % RMSE (skin-reference README). So a bound only
//! needs room for another driver's rounding and for small changes of the renderer; it is 1.15x
//! what was measured on lavapipe on 2026-12-24 (main 4ffb3ab), tight enough that a change which
//! makes a row 15 % worse fails here and has to say why. The head scan's rows are not bounded
//! here: its error is dominated by one grazing specular rim (README, "How wrong is each
//! approximation"), and its reference takes 90 s more.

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
/// the screen method. Measured 0.00964, 0.00983, 0.01015, 0.01047, 0.01184.
#[test]
fn procedural_head_rows_within_their_bounds() {
    let s = procedural_head();
    let r = rows("bounds procedural head", &s, &Variant::standard());
    check(
        "procedural head",
        &r,
        &[0.00964, 0.00983, 0.01015, 0.01047, 0.01184],
    );
}

/// skin1 (its Monte Carlo profile) fitted by 4, 6 and 8 Gaussians, against skin1's reference.
/// Measured 0.00924, 0.00917, 0.00912.
#[test]
fn procedural_head_skin1_rows_within_their_bounds() {
    let mut s = procedural_head();
    s.material.profile = ProfileSource::Preset {
        name: "skin1".into(),
        gaussian_count: 6,
    };
    s.label = format!("{} with preset skin1", s.label);
    let r = rows(
        "bounds procedural head skin1",
        &s,
        &Variant::gaussian_counts(),
    );
    check("procedural head, skin1", &r, &[0.00924, 0.00917, 0.00912]);
}
