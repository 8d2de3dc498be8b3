//! Bad scene input through `Renderer::new` is an error whose message names the cause, and a failed
//! `new` leaves nothing behind: the context still finishes with no validation message and no leak.

use std::path::Path;

use skin_render::renderer::Renderer;
use skin_tests::{scene, temp_dir};

const BASE: &str = r#"
    [camera]
    position = [0.0, 0.0, 150.0]
    target = [0.0, 0.0, 0.0]
    width = 64
    height = 64
    [mesh]
    primitive = "plane"
    size = [50.0, 50.0]
    segments = 2
    [render]
    irradiance_size = 64
    shadow_size = 64
"#;

fn light(i: usize) -> String {
    format!(
        "[[light]]\nkind = \"point\"\nposition = [{}.0, 0.0, 300.0]\nintensity = [1000.0, 1000.0, 1000.0]\n",
        10 * i
    )
}

#[test]
fn renderer_new_names_the_cause_and_leaks_nothing() {
    let dir = temp_dir("errors");
    std::fs::write(dir.join("not-an-image.png"), b"this is not a PNG").unwrap();
    std::fs::write(dir.join("not-an-exr.exr"), b"this is not an EXR").unwrap();
    // A scene file with five lights is refused by the parser; a scene built in code reaches
    // Renderer::new, which checks again.
    let mut five = scene(&format!("{BASE}{}", light(0)), &dir, "bad.toml");
    five.lights = vec![five.lights[0].clone(); 5];
    let mut cases: Vec<(String, skin_render::Scene, Vec<&str>)> =
        vec![("five lights".into(), five, vec!["5 lights", "at most 4"])];
    let texts: Vec<(String, String, Vec<&str>)> = vec![
        (
            "albedo map that is not an image".into(),
            format!(
                "{BASE}{}[material]\nalbedo_map = \"not-an-image.png\"\n",
                light(0)
            ),
            vec!["not-an-image.png"],
        ),
        (
            "normal map that is not an image".into(),
            format!(
                "{BASE}{}[material]\nnormal_map = \"not-an-image.png\"\n",
                light(0)
            ),
            vec!["not-an-image.png"],
        ),
        (
            "environment map that is not an EXR".into(),
            format!(
                "{BASE}{}[environment]\nmap = \"not-an-exr.exr\"\n",
                light(0)
            ),
            vec!["not-an-exr.exr"],
        ),
    ];
    for (what, text, needles) in texts {
        cases.push((what, scene(&text, &dir, "bad.toml"), needles));
    }
    let ctx = skin_vk::testing::test_context("render_errors");
    for (what, s, needles) in &cases {
        match Renderer::new(&ctx, s) {
            Ok(r) => {
                r.destroy(&ctx);
                panic!("{what}: Renderer::new accepted it");
            }
            Err(e) => {
                let msg = e.to_string();
                eprintln!("errors: {what}: {msg}");
                for n in needles {
                    assert!(
                        msg.contains(n),
                        "{what}: message {msg:?} does not name {n:?}"
                    );
                }
            }
        }
    }
    // And a good scene still renders on the same context afterwards.
    let good = scene(&format!("{BASE}{}", light(0)), Path::new("."), "good.toml");
    let r = Renderer::new(&ctx, &good).expect("good scene");
    r.destroy(&ctx);
    ctx.finish()
        .expect("failed Renderer::new calls leaked objects or raised validation messages");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Issue 13 item 3: creation that fails after device objects exist (a map one pixel wider than the
/// device's largest image, a bad option) destroys everything it made; so does a failed material
/// change on a live renderer, which keeps rendering what it rendered before.
#[test]
fn failed_creation_frees_every_object_it_made() {
    let dir = temp_dir("errors-leaks");
    let ctx = skin_vk::testing::test_context("render_errors_leaks");
    let max = ctx.device_info().max_image_dimension_2d;
    let wide = dir.join("wide.png");
    skin_tests::write_png(&wide, max + 1, 1, |_, _| [128, 128, 255]);
    let map = |key: &str| format!("{BASE}{}[material]\n{key} = \"wide.png\"\n", light(0));
    let live_before = ctx.live_object_count();
    // The loader now refuses a map over 16384 px per side from its header (skin-io), before any
    // device object exists, so on a device whose limit is 16384 this case no longer reaches the
    // device. Failures after device objects exist are render_faults.rs: every allocation, object
    // creation and submission of renderer creation fails in turn there.
    let too_wide = format!("{}x1", max + 1);
    let cases = [
        (
            "normal map one pixel too wide",
            map("normal_map"),
            too_wide.as_str(),
        ),
        (
            "specular map one pixel too wide",
            map("specular_map"),
            too_wide.as_str(),
        ),
        (
            "albedo map one pixel too wide",
            map("albedo_map"),
            too_wide.as_str(),
        ),
    ];
    for (what, text, needle) in &cases {
        let s = scene(text, &dir, "leaks.toml");
        for attempt in 0..3 {
            match Renderer::new(&ctx, &s) {
                Ok(r) => {
                    r.destroy(&ctx);
                    panic!("{what}: accepted");
                }
                Err(e) => {
                    let msg = e.to_string();
                    if attempt == 0 {
                        eprintln!("{what}: {msg}");
                    }
                    assert!(msg.contains(needle), "{what}: {msg:?} lacks {needle:?}");
                }
            }
            assert_eq!(
                ctx.live_object_count(),
                live_before,
                "{what}: attempt {attempt} left objects alive"
            );
        }
    }
    // Too many Gaussians (a table longer than the chain) and bad options fail before any object.
    let mut nine = scene(&format!("{BASE}{}", light(0)), &dir, "nine.toml");
    nine.material.profile = skin_render::material::ProfileSource::Table(
        (1..=9).map(|i| (0.1 * i as f32, [0.1; 3])).collect(),
    );
    let e = Renderer::new(&ctx, &nine)
        .err()
        .expect("nine Gaussians")
        .to_string();
    eprintln!("nine Gaussians: {e}");
    assert!(e.contains("9 Gaussians"), "{e}");
    let good = scene(&format!("{BASE}{}", light(0)), &dir, "good.toml");
    for n in [0, 4] {
        let options = skin_render::renderer::RendererOptions {
            frames_in_flight: n,
        };
        let e = Renderer::with_options(&ctx, &good, options)
            .err()
            .expect("frames in flight")
            .to_string();
        assert!(
            e.contains(&format!("frames_in_flight = {n}: must be 1..=3")),
            "{e}"
        );
    }
    assert_eq!(ctx.live_object_count(), live_before);

    // A live renderer refuses a material whose map is too wide, keeps its own, and leaks nothing.
    let mut r = Renderer::new(&ctx, &good).expect("good scene");
    let options = skin_render::renderer::FrameOptions {
        readback: true,
        dump_passes: false,
    };
    let before = r.render(&ctx, 0, options).expect("frame").image;
    let live = ctx.live_object_count();
    let mut bad = good.material.clone();
    bad.normal_map = Some(skin_render::material::MapSource::File(wide.clone()));
    let e = r
        .set_material(&ctx, &bad)
        .expect_err("too wide")
        .to_string();
    eprintln!("set_material with a too-wide normal map: {e}");
    assert!(e.contains(&too_wide));
    assert_eq!(ctx.live_object_count(), live, "set_material leaked");
    r.render(&ctx, 1, options).expect("frame");
    let after = r.render(&ctx, 2, options).expect("frame").image;
    assert_eq!(
        before, after,
        "the renderer changed after a refused material"
    );
    r.destroy(&ctx);
    ctx.finish()
        .expect("failed creations leaked objects or raised validation messages");
    let _ = std::fs::remove_dir_all(&dir);
}
