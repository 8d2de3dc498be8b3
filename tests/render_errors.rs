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
    let cases: Vec<(String, String, Vec<&str>)> = vec![
        (
            "five lights".into(),
            format!("{BASE}{}", (0..5).map(light).collect::<String>()),
            vec!["5 lights", "at most 4"],
        ),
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
    let ctx = skin_vk::testing::test_context("render_errors");
    for (what, text, needles) in &cases {
        let s = scene(text, &dir, "bad.toml");
        match Renderer::new(&ctx, &s) {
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
