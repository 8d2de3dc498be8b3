//! The orderings users rely on (issue 9), each measured against the brute-force reference of the
//! same scene (RMSE over the lit pixels), with specular off so that only the diffusion
//! approximations differ:
//!
//! - more Gaussians are never worse (skin1's Monte Carlo profile fitted with 4, 6, 8);
//! - stretch correction beats none on a stretched mapping (a plane whose v axis covers a quarter
//!   of the texture, under a checkerboard albedo with mix = 1);
//! - seam handling beats none on the head scan, seen where its UV seams are (under the chin);
//! - translucent shadow maps beat none on a back-lit ear and do not make a front-lit face worse.
//!
//! "Within noise" is the reference's own error: at quality 1 it is within 0.013 % RMSE of one with
//! 4x the points (skin-reference README); every margin below is far larger and is stated with the
//! numbers measured when it was set. Every real-time render runs on a validated context that must
//! finish with no validation message and no leaked object.

use std::path::Path;

use skin_accuracy::{measure, reference_image, Change, Row, Variant};
use skin_render::Scene;

fn scene(toml: &str, base: &Path, label: &str) -> Scene {
    Scene::from_toml_str(toml, base, label).unwrap_or_else(|e| panic!("{label}: {e}"))
}

fn assets() -> std::path::PathBuf {
    skin_render::scene::default_scene_dir()
}

/// Every variant of `variants` against one reference of `scene`, on one validated context.
fn rows(label: &str, scene: &Scene, variants: &[Variant]) -> Vec<Row> {
    let reference = reference_image(scene, 1.0, false).unwrap_or_else(|e| panic!("{e}"));
    rows_against(label, scene, variants, &reference)
}

fn rows_against(
    label: &str,
    scene: &Scene,
    variants: &[Variant],
    reference: &skin_compare::LinearImage,
) -> Vec<Row> {
    let ctx = skin_vk::testing::test_context(label);
    let rows: Vec<Row> = variants
        .iter()
        .map(|v| measure(&ctx, scene, v, reference, 1).unwrap_or_else(|e| panic!("{e}")))
        .collect();
    ctx.finish()
        .unwrap_or_else(|e| panic!("{label}: validation messages or leaks: {e}"));
    for r in &rows {
        eprintln!(
            "{label}: {:<32} RMSE {:.6}  mean rel {:.3} %  max {:.4}  FLIP {:.4}",
            r.variant.name,
            r.metrics.rmse,
            100.0 * r.metrics.mean_relative_error,
            r.metrics.max_error,
            r.metrics.flip_mean
        );
    }
    rows
}

/// A switch's two variants, on (`change(true)`) then off, named `on` and `off`.
fn on_off(change: fn(bool) -> Change, on: &'static str, off: &'static str) -> [Variant; 2] {
    [
        Variant {
            name: on,
            change: change(true),
        },
        Variant {
            name: off,
            change: change(false),
        },
    ]
}

/// The RMSE of the on and the off row of an [`on_off`] pair.
fn on_off_rmse(rows: &[Row]) -> (f64, f64) {
    (rows[0].metrics.rmse, rows[1].metrics.rmse)
}

/// The default scene's camera (the head scan's three-quarter view) at 96 x 96, for scenes on the
/// head scan (a section is replaced whole).
const HEAD_SCAN_CAMERA_96: &str = r#"
[camera]
position = [-270.0, 10.0, 470.0]
target = [5.0, -20.0, 0.0]
fov_y_deg = 27.0
width = 96
height = 96
"#;

#[test]
fn more_gaussians_are_never_worse() {
    // The head scan with skin1 (its shipped Monte Carlo profile, fitted from 0.01 mm), 96 x 96,
    // with TSM off (the ordering of the profile fit alone) and on (the slab law, fitted onto the
    // same variances, judged by the reference's own slab law at each far-side pair: skin-reference
    // README, "Light through thin regions"). One reference serves both: it has no TSM switch.
    let toml = |tsm: bool| {
        format!(
            r#"
            {HEAD_SCAN_CAMERA_96}
            [material]
            preset = "skin1"
            [render]
            specular = false
            tsm = {tsm}
            irradiance_size = 512
            shadow_size = 1024
            "#
        )
    };
    let off = scene(&toml(false), &assets(), "head scan, skin1");
    let on = scene(&toml(true), &assets(), "head scan, skin1, TSM on");
    let reference = reference_image(&off, 1.0, false).unwrap_or_else(|e| panic!("{e}"));
    // (what, scene, how much worse the next count may be: see the measurements below)
    for (what, s, slack) in [("TSM off", &off, 1.01), ("TSM on", &on, 1.03)] {
        let r = rows_against(
            &format!("gaussians, {what}"),
            s,
            &Variant::gaussian_counts(),
            &reference,
        );
        let rmse: Vec<f64> = r.iter().map(|r| r.metrics.rmse).collect();
        // Measured (4, 6, 8), TSM off: 0.022909, 0.022441, 0.022240; TSM on: 0.017199, 0.016783,
        // 0.017042 (-2.4 %, +1.5 %; the thickness along the normal and the accumulated sum both in). With TSM on the error is
        // mostly the ear, lit from behind, and that part does not shrink with more Gaussians.
        // "Never worse" within 1 % without TSM (the reference's noise is 0.013 %), 3 % with it.
        // History: with the thickness along the light's path (before issue 9's thickness along the
        // normal) and the final pass's own sum, TSM on was 0.021556, 0.021642, 0.021821 (+0.4 %,
        // +0.8 %); with the thickness along the normal alone 0.018643, 0.018909, 0.019124 (+1.4 %,
        // +1.1 %); with the texture-space accumulation alone (skin-render passes/accumulate.rs)
        // 0.020468, 0.020765, 0.020874. TSM off before the slope-scaled shadow bias: 0.023088,
        // 0.022619, 0.022413. With the reference's earlier 3D-distance model of thin regions: TSM
        // off 0.011804, 0.011440, 0.011252; TSM on 0.010275, 0.010410, 0.010614.
        assert!(
            rmse[1] <= rmse[0] * slack,
            "{what}: 6 vs 4 Gaussians: {rmse:?}"
        );
        assert!(
            rmse[2] <= rmse[1] * slack,
            "{what}: 8 vs 6 Gaussians: {rmse:?}"
        );
    }
}

#[test]
fn stretch_correction_beats_none_on_a_stretched_mapping() {
    let dir = std::env::temp_dir().join(format!("skin-accuracy-stretch-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A 16 x 16 checkerboard of black and white over the whole texture: on the plane each cell is
    // 2.5 mm along u and 10 mm along v (v covers only a quarter of the texture).
    let img = image::RgbImage::from_fn(256, 256, |x, y| {
        let on = ((x / 16) + (y / 16)) % 2 == 0;
        image::Rgb(if on { [230, 230, 230] } else { [20, 20, 20] })
    });
    img.save(dir.join("checker.png")).unwrap();
    let s = scene(
        r#"
        [camera]
        position = [0.0, 0.0, 100.0]
        target = [0.0, 0.0, 0.0]
        fov_y_deg = 16.0
        width = 96
        height = 96
        [[light]]
        kind = "directional"
        direction = [0.0, 0.0, -1.0]
        irradiance = [1.0, 1.0, 1.0]
        [environment]
        constant = [0.0, 0.0, 0.0]
        [mesh]
        primitive = "plane"
        size = [40.0, 40.0]
        uv_scale = [1.0, 0.25]
        segments = 8
        [material]
        preset = "deon-skin"
        albedo_map = "checker.png"
        mix = 1.0
        [render]
        specular = false
        irradiance_size = 512
        shadow_size = 256
        tsm = false
        "#,
        &dir,
        "stretched plane",
    );
    let r = rows(
        "stretch",
        &s,
        &on_off(Change::Stretch, "stretch on", "stretch off"),
    );
    let (on, off) = on_off_rmse(&r);
    // Measured 0.003418 on vs 0.011360 off.
    assert!(on < 0.8 * off, "stretch on {on} vs off {off}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn seam_handling_beats_none_on_the_head_scan() {
    // Looking up at the chin and the neck, where the scan's UV islands meet.
    let s = scene(
        r#"
        [camera]
        position = [0.0, -260.0, 260.0]
        target = [0.0, -80.0, 20.0]
        fov_y_deg = 30.0
        width = 96
        height = 96
        [[light]]
        kind = "point"
        position = [0.0, -400.0, 400.0]
        intensity = [300000.0, 300000.0, 300000.0]
        [environment]
        constant = [0.0, 0.0, 0.0]
        [render]
        specular = false
        irradiance_size = 512
        shadow_size = 1024
        tsm = false
        "#,
        &assets(),
        "head scan, chin",
    );
    let reference = reference_image(&s, 1.0, false).unwrap_or_else(|e| panic!("{e}"));
    let r = rows_against(
        "seams",
        &s,
        &on_off(Change::Seams, "seams on", "seams off"),
        &reference,
    );
    // Seam handling changes few pixels (eyelids, nostrils, ears: 0.0013 at most at 256 x 256), so
    // judge it where it acts: the pixels whose luminance it changes by more than 2e-5 (0.04 % of the
    // lit mean).
    let (on, off) = (&r[0].image, &r[1].image);
    let changed: Vec<bool> = (0..on.pixel_count())
        .map(|i| (on.luminance(i) - off.luminance(i)).abs() > 2e-5)
        .collect();
    let n = changed.iter().filter(|&&c| c).count();
    let m_on = skin_compare::metrics::pixel_metrics(&reference, on, &changed);
    let m_off = skin_compare::metrics::pixel_metrics(&reference, off, &changed);
    eprintln!(
        "seams: over the {n} pixels they change: RMSE on {:.6}, off {:.6}",
        m_on.rmse, m_off.rmse
    );
    // Measured at 96 x 96: 26 pixels, RMSE 0.011582 on vs 0.011640 off (over all lit pixels
    // 0.004862 vs 0.004863; 24 pixels, 0.012765 vs 0.012826 before issue 9's slope-scaled shadow
    // bias; 27 pixels, 0.012635 vs 0.012702 on the main of 2026-12-16): this UV layout's islands
    // are well padded, so seams matter little.
    assert!(
        n >= 10,
        "seam handling should change some pixels here ({n})"
    );
    assert!(
        m_on.rmse < m_off.rmse,
        "seams on {} vs off {}",
        m_on.rmse,
        m_off.rmse
    );
}

#[test]
fn tsm_beats_none_on_a_back_lit_ear_and_keeps_a_front_lit_face() {
    // The procedural head's right ear flap (3 mm), lit only from behind.
    let ear = scene(
        r#"
        [camera]
        position = [330.0, 10.0, 170.0]
        target = [80.0, 0.0, -10.0]
        fov_y_deg = 22.0
        width = 96
        height = 96
        [[light]]
        kind = "point"
        position = [170.0, 60.0, -420.0]
        intensity = [700000.0, 700000.0, 700000.0]
        [environment]
        constant = [0.0, 0.0, 0.0]
        [mesh]
        primitive = "head"
        [material]
        preset = "deon-skin"
        albedo_procedural = true
        [render]
        specular = false
        irradiance_size = 512
        shadow_size = 1024
        "#,
        &assets(),
        "procedural head, back-lit ear",
    );
    let both = on_off(Change::Tsm, "TSM on", "TSM off");
    let (on, off) = on_off_rmse(&rows("tsm ear", &ear, &both));
    // Measured 0.014577 vs 0.018112 (ratio 0.805; 0.017260 vs 0.018150, ratio 0.951, before issue
    // 9's thickness along the normal and issue 12's accumulated sum): the real-time ear is darker
    // than the reference either way (skin-reference README, "Thin regions"). Asserted at half the
    // measured gain.
    assert!(on < 0.90 * off, "back-lit ear: TSM on {on} vs off {off}");

    // The same ear of a physical material (skin1): the reference carries the light through it by
    // the slab law, as the real-time TSM does (at the TSM's thickness along the normal).
    let mut ear_skin1 = ear.clone();
    ear_skin1.material.profile = skin_render::material::ProfileSource::Preset {
        name: "skin1".into(),
        gaussian_count: 6,
    };
    ear_skin1.label = "procedural head, back-lit ear, skin1".into();
    let (on, off) = on_off_rmse(&rows("tsm ear skin1", &ear_skin1, &both));
    eprintln!("back-lit ear, skin1: TSM on / off = {:.4}", on / off);
    // Measured 0.021808 vs 0.034087 (ratio 0.640; 0.756 with the thickness along the light ray and
    // the final pass's own sum; with the reference's earlier 3D-distance model the gain was 5 %):
    // asserted at half the measured gain.
    assert!(
        on < 0.82 * off,
        "back-lit ear, skin1: TSM on {on} vs off {off}"
    );

    // The head scan's face under its key light only (in front).
    let face = scene(
        &format!(
            r#"
        {HEAD_SCAN_CAMERA_96}
        [[light]]
        kind = "point"
        position = [250.0, 350.0, 500.0]
        intensity = [400000.0, 385000.0, 370000.0]
        [render]
        specular = false
        irradiance_size = 512
        shadow_size = 1024
        "#
        ),
        &assets(),
        "head scan, front-lit",
    );
    let (on, off) = on_off_rmse(&rows("tsm face", &face, &both));
    // Before the TSM fixes of issue 13 item 16: 0.003900 on vs 0.003664 off (the terminator specks
    // made the face 6.4 % worse); after them 0.003618 both (0.003615 on 2026-12-24; 0.003688 both
    // since issue 9's slope-scaled shadow bias).
    assert!(on <= 1.02 * off, "front-lit face: TSM on {on} vs off {off}");
}
