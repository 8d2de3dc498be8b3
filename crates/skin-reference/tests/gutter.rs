//! The reference reads a map file's texels as the real-time path does: with its gutters (texels
//! outside every UV triangle) dilated from the islands next to them (`skin_render::texture_gutter`).
//!
//! The scene: a flat 20 mm quad whose UVs cover the middle half of an 8 x 8 albedo map, that
//! middle 4 x 4 block one skin colour and the rest black (the gutter), lit by a constant
//! environment only, mix = 1, specular off. The irradiance pass at 16² samples the albedo between
//! texel centres: irradiance texel 4 of a row lies at u = 4.5 / 16, a quarter of the way from the
//! island's first texel towards the gutter texel before it, so it reads 1/4 gutter. Every texel of
//! the quad has the same environment irradiance, so the GPU's irradiance there over the irradiance
//! at the quad's middle (pure island) is the real-time albedo lookup's ratio: 1 with the gutter
//! dilated, 3/4 with it black. The reference's lookup at the same point must give the same ratio.

use std::path::Path;

use glam::Vec2;
use skin_reference::{Reference, ReferenceSettings};
use skin_render::renderer::{FrameOptions, Renderer};
use skin_render::Scene;

/// The island's colour (sRGB bytes) and the map's side.
const SKIN: [u8; 3] = [180, 120, 100];
const MAP: u32 = 8;
const IRRADIANCE: u32 = 16;

fn write_scene(dir: &Path) -> Scene {
    // The quad: 20 x 20 mm in z = 0 facing +z, UVs [0.25, 0.75]^2 (texels 2..=5 of 8 covered).
    let obj = "v -10 -10 0\nv 10 -10 0\nv 10 10 0\nv -10 10 0\n\
               vt 0.25 0.25\nvt 0.75 0.25\nvt 0.75 0.75\nvt 0.25 0.75\nvn 0 0 1\n\
               f 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n";
    std::fs::write(dir.join("quad.obj"), obj).unwrap();
    let map = image::RgbaImage::from_fn(MAP, MAP, |x, y| {
        let island = (2..6).contains(&x) && (2..6).contains(&y);
        if island {
            image::Rgba([SKIN[0], SKIN[1], SKIN[2], 255])
        } else {
            image::Rgba([0, 0, 0, 255])
        }
    });
    map.save(dir.join("albedo.png")).unwrap();
    let text = r#"
        [camera]
        position = [0.0, 0.0, 120.0]
        target = [0.0, 0.0, 0.0]
        up = [0.0, 1.0, 0.0]
        fov_y_deg = 20.0
        width = 32
        height = 32
        [environment]
        constant = [0.5, 0.5, 0.5]
        intensity = 1.0
        [mesh]
        obj = "quad.obj"
        scale = 1.0
        [material]
        preset = "deon-skin"
        albedo_map = "albedo.png"
        mix = 1.0
        [render]
        irradiance_size = 16
        shadow_size = 64
        tsm = false
        stretch = false
        seams = false
        specular = false
    "#;
    let mut scene = Scene::from_toml_str(text, dir, "gutter quad").unwrap();
    scene.lights.clear();
    scene
}

/// Texture coordinate (top row first, as `Texture::sample` takes it) of irradiance texel (x, y).
fn texel_tex(x: u32, y: u32) -> Vec2 {
    Vec2::new(
        (x as f32 + 0.5) / IRRADIANCE as f32,
        (y as f32 + 0.5) / IRRADIANCE as f32,
    )
}

#[test]
fn reference_albedo_next_to_a_gutter_matches_the_real_time_lookup() {
    let dir = std::env::temp_dir().join(format!("skin-reference-gutter-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = write_scene(&dir);

    // Real time: the irradiance pass's texels (E albedo^mix, RGBA16F) on a validated context.
    let ctx = skin_vk::testing::test_context("reference gutter");
    let mut renderer = Renderer::new(&ctx, &scene).unwrap();
    let out = renderer
        .render(
            &ctx,
            0,
            FrameOptions {
                readback: false,
                dump_passes: true,
            },
        )
        .unwrap();
    renderer.destroy(&ctx);
    ctx.finish().unwrap();
    let (_, w, h, irradiance) = out
        .dumps
        .iter()
        .find(|(name, ..)| name == "irradiance")
        .expect("an irradiance dump");
    assert_eq!((*w, *h), (IRRADIANCE, IRRADIANCE));
    let gpu = |x: u32, y: u32| {
        let i = 4 * (y * IRRADIANCE + x) as usize;
        [irradiance[i], irradiance[i + 1], irradiance[i + 2]]
    };

    // The reference's albedo lookup, and the map as read without the dilation (what it used to
    // sample), to show the test tells them apart.
    let reference = Reference::new(
        &scene,
        0,
        &ReferenceSettings {
            quality: 0.25,
            ..Default::default()
        },
    )
    .unwrap();
    let raw = skin_reference::shading::Texture::from_rgba8(
        &skin_io::load_texture_rgba8(dir.join("albedo.png"), true).unwrap(),
    );

    // Row 8 is inside the island; column 8 is its middle, 4 and 11 read a quarter texel of the
    // gutter on either side.
    let (middle, y) = (8, 8);
    for x in [4, 11] {
        let at = texel_tex(x, y);
        let reference_albedo = reference.shading.albedo.sample(at);
        let reference_mid = reference.shading.albedo.sample(texel_tex(middle, y));
        let undilated = raw.sample(at);
        let raw_mid = raw.sample(texel_tex(middle, y));
        let (g, g_mid) = (gpu(x, y), gpu(middle, y));
        for c in 0..3 {
            let real_time = g[c] / g_mid[c];
            let reference_ratio = reference_albedo[c] / reference_mid[c];
            eprintln!(
                "texel ({x}, {y}) channel {c}: reference {reference_ratio}, real time {real_time}"
            );
            // Measured: exactly 1 in both (the island's colour continues into the gutter exactly,
            // so any filter weight gives the island's value); 2e-3 is the f16 storage (2^-11) and
            // the GPU's 8-bit filter weights, should a dilated texel differ by one sRGB code.
            assert!(
                (reference_ratio - real_time).abs() < 2e-3,
                "texel ({x}, {y}) channel {c}: reference {reference_ratio} vs real time {real_time}"
            );
            // The undilated map reads 1/4 black there (ratio 0.75): what the reference sampled
            // before it dilated its maps.
            let black = undilated[c] / raw_mid[c];
            assert!(
                (black - 0.75).abs() < 1e-3 && (real_time - black).abs() > 0.2,
                "texel ({x}, {y}) channel {c}: undilated {black}, real time {real_time}"
            );
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}
