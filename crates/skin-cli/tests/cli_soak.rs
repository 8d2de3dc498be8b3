//! `skin soak` end to end on the default device (lavapipe here): the short version of the
//! 10,000-frame run in BENCHMARKS.md, under sync validation (any validation message or leaked
//! object makes the command fail), and the same checks shown to fail on an injected leak.

mod common;

use common::{arg, fails, ok, read_json, temp_dir};

/// 300 frames, 100 of them warm-up, a sample every 25, validation on. Memory is held to the
/// command's 1 %; the frame time only to 250 %: on this shared 2-core machine the wall time of
/// one quarter of a run against another's varied by up to 90 % and the process CPU time by up to
/// 22 % with the other processes' load (measured), so a tighter bound would test the load.
#[test]
fn a_short_soak_under_validation_holds_memory_and_objects_flat() {
    let dir = temp_dir("soak");
    let (json, svg) = (dir.join("soak.json"), dir.join("soak.svg"));
    let stdout = ok(&[
        "soak",
        "--frames",
        "300",
        "--warmup",
        "100",
        "--every",
        "25",
        "--validate",
        "--frame-time-tolerance",
        "250",
        "--json",
        arg(&json),
        "--chart",
        arg(&svg),
    ])
    .stdout;
    println!("{stdout}");
    assert!(stdout.contains("soak passed: 300 frames"), "{stdout}");

    let report = read_json(&json);
    assert_eq!(report["frames"], 300);
    assert_eq!(report["validation"], true);
    assert_eq!(report["allocations_after_warmup"], 0);
    // Samples at 25, 50, ..., 300 (the warm-up's end, 100, is one of them).
    let samples = report["samples"].as_array().unwrap();
    let frames: Vec<u64> = samples
        .iter()
        .map(|s| s["frame"].as_u64().unwrap())
        .collect();
    assert_eq!(frames, (1..=12).map(|i| 25 * i).collect::<Vec<u64>>());
    for s in samples {
        assert!(s["allocations"].as_u64().unwrap() > 0, "{s}");
        assert!(s["live_objects"].as_u64().unwrap() > 0, "{s}");
        assert!(s["frame_ms"].as_f64().unwrap() > 0.0, "{s}");
        assert!(s["rss_bytes"].as_u64().unwrap() > 0, "{s}");
    }
    let checks = report["checks"].as_array().unwrap();
    let names: Vec<&str> = checks.iter().map(|c| c["name"].as_str().unwrap()).collect();
    for name in [
        "host RSS (bytes)",
        "device allocations",
        "device bytes",
        "live Vulkan objects",
        "frame time (wall ms)",
        "frame CPU time (ms)",
    ] {
        assert!(names.contains(&name), "no check {name:?}: {names:?}");
    }
    for c in checks {
        assert_eq!(c["ok"], true, "{c}");
    }
    // The device numbers do not move at all in steady state.
    for name in ["device allocations", "device bytes", "live Vulkan objects"] {
        let c = checks.iter().find(|c| c["name"] == name).unwrap();
        assert_eq!(c["growth_pct"].as_f64(), Some(0.0), "{c}");
    }
    let chart = std::fs::read_to_string(&svg).unwrap();
    assert!(chart.starts_with("<svg") && chart.trim_end().ends_with("</svg>"));
    assert_eq!(chart.matches("<polyline").count(), 5, "one line per panel");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A 64 KiB buffer kept at each of the 4 samples after the warm-up: the soak fails and names
/// the device allocations (4 more than the renderer's 75 on the default scene: 5 %) and the
/// live objects.
#[test]
fn a_leak_fails_the_soak_with_a_message_naming_what_grew() {
    let stderr = fails(&[
        "soak",
        "--frames",
        "60",
        "--warmup",
        "20",
        "--every",
        "10",
        "--frame-time-tolerance",
        "1000",
        "--inject-leak",
    ]);
    for needle in [
        "error: soak failed: ",
        "device allocations grew",
        "live Vulkan objects grew",
        "frames after the warm-up made 4 device memory allocation(s)",
    ] {
        assert!(stderr.contains(needle), "{needle:?} not in {stderr}");
    }
    println!("{stderr}");
}
