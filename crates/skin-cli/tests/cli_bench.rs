//! `skin bench --quick` end to end on the default device (lavapipe here), with sync validation on
//! (any validation message or leaked object makes the command fail).

mod common;

use serde_json::Value;

use common::{arg, fails, num as f, ok, ok_json, read_json, temp_dir};

/// Passes of one frame of the default scene (renderer.rs module docs): a TSM per light,
/// irradiance (with the stretch map), dilate (seams on), U/V blurs for Gaussians 2..6 of d'Eon's
/// six-Gaussian skin (the stretch map blurred along), each chain texture's `accumulate{i}`, final.
fn expected_passes(lights: usize) -> Vec<String> {
    let mut p: Vec<String> = (0..lights).map(|i| format!("tsm{i}")).collect();
    for s in ["irradiance", "dilate", "accumulate0"] {
        p.push(s.into());
    }
    // Each chain texture's share of the final sum is accumulated right after it is made
    // (skin-render passes/accumulate.rs; not folded into the next U pass, the default).
    for i in 1..=5 {
        p.push(format!("blur{i}_u"));
        p.push(format!("blur{i}_v"));
        p.push(format!("accumulate{i}"));
    }
    p.push("final".into());
    p
}

/// Passes of one screen-method frame (passes/screen.rs): a shadow map per light, the lit diffuse,
/// the x and y blurs, the final pass.
fn expected_screen_passes(lights: usize) -> Vec<String> {
    let mut p: Vec<String> = (0..lights).map(|i| format!("tsm{i}")).collect();
    for s in [
        "screen_lit",
        "screen_blur_x",
        "screen_blur_y",
        "screen_final",
    ] {
        p.push(s.into());
    }
    p
}

#[test]
fn quick_bench_writes_json_with_positive_consistent_numbers_and_no_steady_state_allocation() {
    let dir = temp_dir("bench");
    let (json, svg) = (dir.join("out.json"), dir.join("breakdown.svg"));
    let common::Ran { stdout, stderr } = ok(&[
        "bench",
        "--quick",
        "--validate",
        "--no-accuracy",
        "--json",
        arg(&json),
        "--chart",
        arg(&svg),
    ]);
    // Header, progress and the tables.
    assert!(
        stdout.contains("device: ") && stdout.contains("machine: "),
        "{stdout}"
    );
    assert!(stderr.contains("bench [ 1/"), "no progress line:\n{stderr}");
    for needle in [
        "fps (wall, primary)",
        "build: ",
        "copy floor GPU ms",
        "raster floor GPU ms",
        "final x raster floor",
        "graph images MiB",
        "texture-space time ~ texels^",
        "tex-space x copy floor",
        "device memory MiB",
        "GPU ms per pass",
        "x floor",
        "fitted exponent",
        "pipelined record CPU ms",
        "blocking calls / steady frame",
    ] {
        assert!(
            stdout.contains(needle),
            "stdout lacks {needle:?}:\n{stdout}"
        );
    }

    assert!(stdout.contains("accuracy: skipped"), "{stdout}");
    let v = read_json(&json);
    assert!(v["accuracy"].is_null(), "--no-accuracy: {}", v["accuracy"]);
    assert_eq!(
        v["allocation_growth_total"], 0,
        "steady-state frames allocated"
    );
    assert_eq!(v["frames"], 1);
    let scenes = v["scenes"].as_array().unwrap();
    assert_eq!(scenes.len(), 1, "--quick benches the default scene only");
    let cells = scenes[0]["cells"].as_array().unwrap();
    let configs: Vec<&str> = cells
        .iter()
        .map(|c| c["config"].as_str().unwrap())
        .collect();
    // Texture space, then the screen method in the same run.
    assert_eq!(
        configs,
        [
            "env",
            "1light",
            "1light-tsm",
            "2light-tsm",
            "screen env",
            "screen 1light",
            "screen 1light-tsm",
            "screen 2light-tsm"
        ]
    );

    let build = v["build"].as_str().unwrap();
    assert!(
        build.contains("profile") && build.contains("opt-level"),
        "{build}"
    );
    assert!(f(&v["floors"], "empty_frame_ms") > 0.0);

    let lighting = [(0, false), (1, false), (1, true), (2, true)];
    let columns = lighting
        .iter()
        .map(|&l| ("texture", l))
        .chain(lighting.iter().map(|&l| ("screen", l)));
    for (cell, (method, (lights, tsm))) in cells.iter().zip(columns) {
        assert_eq!(cell["method"].as_str(), Some(method), "{cell}");
        assert_eq!(
            (cell["lights"].as_u64(), cell["tsm"].as_bool()),
            (Some(lights), Some(tsm))
        );
        assert_eq!(
            (
                cell["width"].as_u64(),
                cell["irradiance_size"].as_u64(),
                cell["shadow_size"].as_u64()
            ),
            (Some(128), Some(128), Some(128))
        );
        assert_eq!(cell["allocation_growth"], 0, "{cell}");
        // The copy floor ran interleaved with the cell's frames: one counted frame, so one
        // sample (the median of the runs after it) and no spread.
        let floor = &cell["copy_floor"];
        assert_eq!(floor["size"], 128, "{cell}");
        let per_frame: Vec<f64> = floor["gpu_ms_per_frame"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(per_frame.len(), 1, "{cell}");
        let g = &floor["gpu_ms"];
        assert_eq!(g["samples"], 1, "{cell}");
        for q in ["median", "q1", "q3", "min", "max"] {
            assert_eq!(f(g, q), per_frame[0], "{q} in {cell}");
        }
        assert!(
            per_frame[0] > 0.0 && f(floor, "wall_ms") > per_frame[0],
            "{cell}"
        );
        let ts = &cell["texture_space_x_copy_floor"];
        if method == "texture" {
            assert!(
                (f(ts, "median") * per_frame[0] - f(cell, "texture_space_gpu_ms")).abs() < 1e-9,
                "{cell}"
            );
        } else {
            assert!(
                ts.is_null(),
                "the screen method has no texture space: {cell}"
            );
        }
        assert!(f(cell, "device_memory_bytes") > 0.0, "{cell}");
        // The graph's images: the target (128² RGBA16F) and the transients, aliased in texture
        // space (the blur temporaries of one description share images), never more than
        // unaliased.
        let (graph, unaliased) = (
            f(cell, "graph_image_bytes"),
            f(cell, "graph_image_unaliased_bytes"),
        );
        assert!(graph > 128.0 * 128.0 * 8.0 && graph <= unaliased, "{cell}");
        if method == "texture" {
            assert!(graph < unaliased, "{cell}");
        }
        // The raster floor ran after the counted frame: one sample, no spread.
        let raster = &cell["raster_floor"];
        let raster_per_frame = raster["gpu_ms_per_frame"].as_array().unwrap();
        assert_eq!(raster_per_frame.len(), 1, "{cell}");
        let raster_ms = raster_per_frame[0].as_f64().unwrap();
        assert!(raster_ms > 0.0, "{cell}");
        assert_eq!(f(&raster["gpu_ms"], "median"), raster_ms, "{cell}");
        // The engine path: frames in flight, no allocation and no blocking call per frame.
        let p = &cell["pipelined"];
        assert_eq!(p["frames_in_flight"], 2, "{cell}");
        assert_eq!(p["frames"], 1, "{cell}");
        assert_eq!(f(p, "allocations_per_frame"), 0.0, "{cell}");
        assert_eq!(f(p, "blocking_calls_per_frame"), 0.0, "{cell}");
        assert!(
            f(p, "record_cpu_ms") > 0.0 && f(p, "interval_ms") > 0.0,
            "{cell}"
        );
        assert!(
            (f(p, "fps") * f(p, "interval_ms") - 1e3).abs() < 1e-6,
            "{cell}"
        );
        assert_eq!(cell["allocations_before"], cell["allocations_after"]);
        // With two warm-up frames the counted frame reuses the compiled graph.
        assert_eq!(cell["graph_cache_hits"], 1, "{cell}");
        for key in [
            "wall_ms",
            "gpu_ms",
            "fps_wall",
            "fps_gpu",
            "cpu_record_ms",
            "submit_wait_ms",
        ] {
            assert!(f(cell, key) > 0.0, "{key} in {cell}");
        }
        // fps is 1000 / ms of its source; the GPU time lies inside the wall time.
        assert!((f(cell, "fps_wall") * f(cell, "wall_ms") - 1e3).abs() < 1e-6);
        assert!((f(cell, "fps_gpu") * f(cell, "gpu_ms") - 1e3).abs() < 1e-6);
        assert!(f(cell, "gpu_ms") < f(cell, "wall_ms"), "{cell}");
        let passes = cell["pass_ms"].as_array().unwrap();
        let names: Vec<String> = passes
            .iter()
            .map(|p| p["name"].as_str().unwrap().to_owned())
            .collect();
        if method == "texture" {
            assert_eq!(names, expected_passes(lights as usize));
        } else {
            assert_eq!(names, expected_screen_passes(lights as usize));
        }
        // One counted frame: the frame's GPU time is the sum of its passes.
        let sum: f64 = passes.iter().map(|p| f(p, "ms")).sum();
        assert!((sum - f(cell, "gpu_ms")).abs() < 1e-9, "{sum} vs {cell}");
        for p in passes {
            assert!(f(p, "ms") > 0.0, "{p}");
            let name = p["name"].as_str().unwrap();
            // Texture-space passes against the copy floor run right after the frame (the screen
            // method's passes run at the target's size: no copy-floor ratio).
            // The final pass (either method's) against the raster floor run after the frame:
            // x_raster_floor is what the JSON's ms say.
            if name == "final" || name == "screen_final" {
                let x = f(p, "x_raster_floor");
                assert!((x * raster_ms - f(p, "ms")).abs() < 1e-9, "{p} vs {raster}");
                assert_eq!(f(p, "x_raster_floor_spread"), 0.0, "{p}");
            } else {
                assert!(p["x_raster_floor"].is_null(), "{p}");
            }
            if name.starts_with("tsm") || name == "final" || method == "screen" {
                assert!(p["x_copy_floor"].is_null(), "{p}");
            } else {
                let x = f(p, "x_copy_floor");
                assert!((x * per_frame[0] - f(p, "ms")).abs() < 1e-9, "{p}");
                assert_eq!(f(p, "x_copy_floor_spread"), 0.0, "{p}");
            }
        }
    }

    // Scaling: 64, 128, 256 at the quick row, 2light-tsm; the exponent is the least-squares
    // slope of ln(ms) on ln(texels), recomputed here.
    let sc = &scenes[0]["scaling"];
    let pts = sc["points"].as_array().unwrap();
    let sizes: Vec<u64> = pts
        .iter()
        .map(|p| p["irradiance_size"].as_u64().unwrap())
        .collect();
    assert_eq!(sizes, [64, 128, 256]);
    let xy: Vec<(f64, f64)> = pts
        .iter()
        .map(|p| {
            let n = p["irradiance_size"].as_f64().unwrap();
            assert_eq!(p["texels"].as_f64().unwrap(), n * n);
            ((n * n).ln(), f(p, "gpu_ms").ln())
        })
        .collect();
    let k = xy.len() as f64;
    let (mx, my) = (
        xy.iter().map(|p| p.0).sum::<f64>() / k,
        xy.iter().map(|p| p.1).sum::<f64>() / k,
    );
    let slope = xy.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>()
        / xy.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>();
    assert!((f(&sc["gpu"], "exponent") - slope).abs() < 1e-9, "{sc}");
    // The 128 point is the 2light-tsm cell itself; the others were benched for the sweep.
    assert_eq!(f(&pts[1], "gpu_ms"), f(&cells[3], "gpu_ms"));
    let reused: Vec<bool> = pts
        .iter()
        .map(|p| p["from_table"].as_bool().unwrap())
        .collect();
    assert_eq!(reused, [false, true, false]);
    assert!(pts.iter().all(|p| p["allocation_growth"] == 0), "{sc}");

    let chart = std::fs::read_to_string(&svg).unwrap();
    assert!(chart.starts_with("<svg") && chart.contains("blur5_v") && chart.contains("copy floor"));
    std::fs::remove_dir_all(&dir).ok();
}

/// `--compare A B` on lavapipe under sync validation: both variants interleaved, B / A per pair
/// recomputed here from the samples in the JSON, the pass only A has (seams off drops dilate).
#[test]
fn quick_compare_interleaves_two_variants_and_reports_their_paired_ratio() {
    let dir = temp_dir("bench-compare");
    let json = dir.join("compare.json");
    let stdout = ok(&[
        "bench",
        "--quick",
        "--validate",
        "--compare",
        "scene",
        "seams=off",
        "--json",
        arg(&json),
    ])
    .stdout;
    for needle in [
        "B / A",
        "A = scene, B = seams=off",
        "dilate (A only",
        "build: ",
    ] {
        assert!(
            stdout.contains(needle),
            "stdout lacks {needle:?}:\n{stdout}"
        );
    }
    let v = read_json(&json);
    assert_eq!(v["pairs"], 3, "--quick --compare counts 3 pairs");
    let samples = |side: &str, key: &str| -> Vec<f64> {
        v[side][key]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let (a, b) = (
        samples("a", "gpu_ms_samples"),
        samples("b", "gpu_ms_samples"),
    );
    assert_eq!((a.len(), b.len()), (3, 3));
    let mut r: Vec<f64> = a.iter().zip(&b).map(|(x, y)| y / x).collect();
    r.sort_by(f64::total_cmp);
    let gpu = v["ratios"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["metric"] == "GPU (sum of passes)")
        .expect("GPU ratio");
    let q = &gpu["b_over_a"];
    // Three pairs: the median is the middle ratio, the quartiles halfway to the outer ones.
    assert!((f(q, "median") - r[1]).abs() < 1e-12, "{gpu}");
    assert!((f(q, "q1") - 0.5 * (r[0] + r[1])).abs() < 1e-12, "{gpu}");
    assert!((f(q, "q3") - 0.5 * (r[1] + r[2])).abs() < 1e-12, "{gpu}");
    let metrics: Vec<&str> = v["ratios"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["metric"].as_str().unwrap())
        .collect();
    assert!(
        metrics.contains(&"blur1_u") && !metrics.contains(&"dilate"),
        "{metrics:?}"
    );
    assert_eq!(v["a"]["allocation_growth"], 0);
    assert!(f(&v["a"], "device_memory_bytes") > 0.0 && f(&v["b"], "device_memory_bytes") > 0.0);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bench_rejects_bad_flags_naming_them() {
    let err = fails(&["bench", "--quick", "--compare", "seams=maybe", "scene"]);
    assert!(
        err.contains("--compare") && err.contains("seams=maybe"),
        "{err}"
    );
    let err = fails(&["bench", "--config", "3light", "--quick"]);
    assert!(
        err.contains("--config 3light") && err.contains("2light-tsm"),
        "{err}"
    );
    let err = fails(&["bench", "--quick", "--accuracy-size", "8"]);
    assert!(err.contains("--accuracy-size 8"), "{err}");
    let err = fails(&["bench", "--quick", "--accuracy-gaussians", "deon-skin"]);
    assert!(
        err.contains("--accuracy-gaussians deon-skin") && err.contains("not a physical preset"),
        "{err}"
    );
    let err = fails(&["bench", "--warmup", "0", "--quick"]);
    assert!(err.contains("--warmup 0"), "{err}");
    let err = fails(&["bench", "--frames", "0", "--quick"]);
    assert!(err.contains("--frames 0"), "{err}");
}

/// `skin compare REFERENCE TEST --mask lit --json` of two EXR files.
fn compare_json(reference: &std::path::Path, test: &std::path::Path) -> Value {
    ok_json(&[
        "compare",
        arg(reference),
        arg(test),
        "--mask",
        "lit",
        "--json",
    ])
}

/// The accuracy rows of `skin bench --quick` (64², reference quality 0.25, irradiance 128): each
/// row's errors are what `skin compare --mask lit` computes from the two images the bench wrote
/// (an independent path: files on disk, the compare command), its frame time comes from the same
/// accounting as a cell's (the sum of its passes, inside the wall time), and the reference's
/// frame time is its setup plus its sums. Sync validation on the real-time renders.
#[test]
fn quick_bench_accuracy_rows_match_skin_compare_of_their_images() {
    let dir = temp_dir("bench-acc");
    let images = dir.join("images");
    let json = dir.join("out.json");
    let common::Ran { stdout, stderr } = ok(&[
        "bench",
        "--quick",
        "--validate",
        "--config",
        "2light-tsm",
        "--accuracy-images",
        arg(&images),
        "--json",
        arg(&json),
    ]);
    assert!(stderr.contains("bench accuracy [ 1/10]"), "{stderr}");
    for needle in [
        "accuracy: then per scene (default) the brute-force reference at 64x64, quality 0.25",
        "== accuracy against the brute-force reference at 64x64",
        "| **reference**, scene material (CPU, ",
        "| | skin1, 8 Gaussians |",
        "frame time at 64x64: scene default (scene settings)",
    ] {
        assert!(
            stdout.contains(needle),
            "stdout lacks {needle:?}:\n{stdout}"
        );
    }
    let v = read_json(&json);
    let acc = &v["accuracy"];
    assert_eq!(
        (acc["width"].as_u64(), acc["height"].as_u64()),
        (Some(64), Some(64))
    );
    assert_eq!(acc["reference_quality"].as_f64(), Some(0.25));
    let scenes = acc["scenes"].as_array().unwrap();
    assert_eq!(scenes.len(), 1, "--quick: the default scene only");
    assert_eq!(
        (
            scenes[0]["irradiance_size"].as_u64(),
            scenes[0]["shadow_size"].as_u64()
        ),
        (Some(128), Some(128))
    );
    let groups = scenes[0]["groups"].as_array().unwrap();
    let layout: Vec<(String, Vec<String>)> = groups
        .iter()
        .map(|g| {
            let rows = g["rows"].as_array().unwrap();
            (
                g["material"].as_str().unwrap().to_owned(),
                rows.iter()
                    .map(|r| r["variant"]["name"].as_str().unwrap().to_owned())
                    .collect(),
            )
        })
        .collect();
    assert_eq!(
        layout,
        [
            (
                "scene material".to_string(),
                vec![
                    "texture space (scene settings)".to_string(),
                    "stretch off".into(),
                    "seams off".into(),
                    "TSM off".into(),
                    "screen space (Jimenez et al. 2015)".into()
                ]
            ),
            (
                "skin1".to_string(),
                vec![
                    "4 Gaussians".to_string(),
                    "6 Gaussians".into(),
                    "8 Gaussians".into()
                ]
            )
        ]
    );
    // The table's cells of the same method render the same passes (at 128² instead of 64²).
    let cells = v["scenes"][0]["cells"].as_array().unwrap();
    let names = |passes: &Value| -> Vec<String> {
        passes
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p["name"].as_str().unwrap().to_owned())
            .collect()
    };
    let cell_passes = |config: &str| {
        names(
            &cells
                .iter()
                .find(|c| c["config"] == config)
                .unwrap_or_else(|| panic!("no cell {config}"))["pass_ms"],
        )
    };
    for g in groups {
        let reference = &g["reference"];
        let (setup, render) = (f(reference, "setup_ms"), f(reference, "render_ms"));
        assert!(setup > 0.0 && render > 0.0, "{reference}");
        assert!(
            (f(reference, "frame_ms") - (setup + render)).abs() < 1e-9,
            "{reference}"
        );
        assert!(
            f(reference, "threads") >= 1.0 && f(reference, "points") > 0.0,
            "{reference}"
        );
        let reference_exr = images.join(reference["image"].as_str().unwrap());
        for row in g["rows"].as_array().unwrap() {
            // The errors: skin compare of the written images, to rounding of the sums.
            let c = compare_json(&reference_exr, &images.join(row["image"].as_str().unwrap()));
            let m = &row["metrics"];
            assert_eq!(m["pixels"], c["pixels"], "{row}");
            assert!(f(m, "rmse") > 0.0, "real time is not the reference: {row}");
            for key in common::COMPARE_METRICS {
                let (bench, compare) = (f(m, key), f(&c, key));
                assert!(
                    (bench - compare).abs() <= 1e-9 * compare.abs().max(1e-12),
                    "{key}: bench {bench} vs skin compare {compare}"
                );
            }
            // The frame time: one counted frame, the sum of its passes, inside its wall time.
            let gpu_samples = row["frame_ms_samples"].as_array().unwrap();
            let wall_samples = row["wall_ms_samples"].as_array().unwrap();
            assert_eq!((gpu_samples.len(), wall_samples.len()), (1, 1), "{row}");
            let (gpu, wall) = (f(row, "frame_ms"), f(row, "wall_ms"));
            assert_eq!(gpu, gpu_samples[0].as_f64().unwrap());
            assert_eq!(wall, wall_samples[0].as_f64().unwrap());
            let sum: f64 = row["pass_ms"]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| f(p, "ms"))
                .sum();
            assert!(gpu > 0.0 && (sum - gpu).abs() < 1e-9 && gpu < wall, "{row}");
            assert!(
                (f(row, "reference_over_wall") * wall - f(reference, "frame_ms")).abs() < 1e-6,
                "{row}"
            );
            let method = row["method"].as_str().unwrap();
            match row["variant"]["name"].as_str().unwrap() {
                "texture space (scene settings)" => {
                    assert_eq!(method, "texture");
                    assert_eq!(names(&row["pass_ms"]), cell_passes("2light-tsm"));
                }
                "screen space (Jimenez et al. 2015)" => {
                    assert_eq!(method, "screen");
                    assert_eq!(names(&row["pass_ms"]), cell_passes("screen 2light-tsm"));
                }
                _ => assert_eq!(method, "texture", "{row}"),
            }
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}
