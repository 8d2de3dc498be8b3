//! What the reference sees at one pixel: the surface point, its normals, and for every light the
//! cosines with the shading and the geometric normal, the exact ray cast's visibility, the Kelemen /
//! Szirmay-Kalos specular and the radiance it adds; then the pixel's diffuse and total radiance. For
//! finding out why a pixel differs between the reference and the real-time path.
//!
//! ```text
//! cargo run -p skin-reference --example pixel -- [scene.toml] [--size N] PX PY
//! ```
//!
//! Without a scene file it uses the embedded default scene (the head scan), at 256 x 256.

use skin_reference::shading::{kelemen_specular, Shading};
use skin_reference::{Reference, ReferenceSettings};
use skin_render::Scene;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (mut path, mut size, mut pixel) = (None, 256u32, Vec::new());
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a == "--size" {
            size = args.next().ok_or("--size needs a value")?.parse()?;
        } else if let Ok(v) = a.parse::<u32>() {
            pixel.push(v);
        } else {
            path = Some(a);
        }
    }
    let [px, py] = pixel[..] else {
        return Err("usage: pixel [scene.toml] [--size N] PX PY".into());
    };
    let mut scene = match &path {
        Some(p) => Scene::load(p)?,
        None => Scene::default_scene()?,
    };
    scene.camera.width = size;
    scene.camera.height = size;
    let settings = ReferenceSettings {
        progress: false,
        ..Default::default()
    };
    let r = Reference::new(&scene, 0, &settings)?;
    let p = r.camera_hit(px, py).ok_or("the pixel sees no surface")?;
    let eye = glam::Vec3::from(scene.camera.position);
    let n = r.shading.shading_normal(&p);
    let v = (eye - p.position).normalize();
    println!(
        "pixel ({px}, {py}) at {size}^2: triangle {}, position {:.3}\n  geometric normal {:.4}, \
         interpolated normal {:.4}, shading normal {:.4}; N.V {:.4} (geometric {:.4})",
        p.triangle,
        p.position,
        p.geometric_normal,
        p.normal.normalize_or_zero(),
        n,
        n.dot(v),
        p.geometric_normal.dot(v)
    );
    let rho_s = r.shading.rho_s * r.shading.specular_map.sample(p.tex)[0];
    for (i, light) in r.shading.lights.iter().enumerate() {
        let (e0, l, distance) = Shading::light_at(light, p.position);
        let s = kelemen_specular(n, l, v, r.shading.roughness);
        let visible = r.shading.visible(&r.surface, &p, l, distance);
        println!(
            "  light {i}: E0 {:.3}, N.L {:.4} (geometric {:.4}), |L + V| {:.4}, visible {visible}, \
             Kelemen {s:.4}, rho_s {rho_s:.3}: specular radiance {:.4}",
            e0,
            n.dot(l),
            p.geometric_normal.dot(l),
            (l + v).length(),
            e0 * (rho_s * s) * if visible { 1.0 } else { 0.0 }
        );
    }
    let (m, _) = r.exitance_at(&p);
    let (total, _) = r.radiance_at(&p);
    println!("  exitance {m:.5} W/mm^2; radiance {total:.4}");
    Ok(())
}
