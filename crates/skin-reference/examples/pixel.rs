//! What the reference sees at one pixel: the surface point, its normals, and for every light the
//! cosines with the shading and the geometric normal, the exact ray cast's visibility, the Kelemen /
//! Szirmay-Kalos specular and the radiance it adds; the mip level the pixel's footprint selects in
//! the normal and specular maps and the specular with the normal map at mip 0, at that level (what
//! the reference and the GPU's final pass use) and without it, each checked against the BRDF written
//! out in f64; then the pixel's diffuse and total radiance, and with `--realtime frame.exr` the
//! real-time frame's pixel. For finding out why a pixel differs between the reference and the
//! real-time path.
//!
//! ```text
//! cargo run -p skin-reference --example pixel -- [scene.toml] [--size N] [--realtime frame.exr] PX PY
//! ```
//!
//! Without a scene file it uses the embedded default scene (the head scan), at 256 x 256.

use glam::{DVec3, Vec2, Vec3};
use skin_reference::shading::{kelemen_specular, Shading};
use skin_reference::{Reference, ReferenceSettings};
use skin_render::Scene;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (mut path, mut size, mut pixel, mut realtime) = (None, 256u32, Vec::new(), None);
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a == "--size" {
            size = args.next().ok_or("--size needs a value")?.parse()?;
        } else if a == "--realtime" {
            realtime = Some(args.next().ok_or("--realtime needs an EXR")?);
        } else if let Ok(v) = a.parse::<u32>() {
            pixel.push(v);
        } else {
            path = Some(a);
        }
    }
    let [px, py] = pixel[..] else {
        return Err("usage: pixel [scene.toml] [--size N] [--realtime frame.exr] PX PY".into());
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
    let point = skin_reference::SurfacePoint {
        tex_dx: Vec2::ZERO,
        tex_dy: Vec2::ZERO,
        ..p
    };
    let eye = Vec3::from(scene.camera.position);
    let n = r.shading.shading_normal(&p);
    let v = (eye - p.position).normalize();
    println!(
        "pixel ({px}, {py}) at {size}^2: triangle {}, position {:.3}, tex {:.5}\n  geometric normal \
         {:.4}, interpolated normal {:.4}, shading normal {:.4}; N.V {:.4} (geometric {:.4})",
        p.triangle,
        p.position,
        p.tex,
        p.geometric_normal,
        p.normal.normalize_or_zero(),
        n,
        n.dot(v),
        p.geometric_normal.dot(v)
    );
    let (nm, sm) = (&r.shading.normal_mips, &r.shading.specular_mips);
    let (w, h) = nm.base().size();
    println!(
        "  footprint: d tex / dx {:.5}, d tex / dy {:.5}: mip level {:.2} of the {w} x {h} normal \
         map, {:.2} of the {} x {} specular map",
        p.tex_dx,
        p.tex_dy,
        nm.lambda(p.tex_dx, p.tex_dy).max(0.0),
        sm.lambda(p.tex_dx, p.tex_dy).max(0.0),
        sm.base().size().0,
        sm.base().size().1
    );
    let texel = |t: &[f32; 4]| Vec3::new(t[0], t[1], t[2]) * 2.0 - Vec3::ONE;
    let (m0, mf) = (
        texel(&nm.sample(p.tex, Vec2::ZERO, Vec2::ZERO)),
        texel(&nm.sample(p.tex, p.tex_dx, p.tex_dy)),
    );
    println!(
        "  normal map (x 2 - 1): at mip 0 {m0:.4} (|m| {:.3}), at the footprint {mf:.4} (|m| {:.3})",
        m0.length(),
        mf.length()
    );
    let rho_s0 = r.shading.rho_s * sm.sample(p.tex, Vec2::ZERO, Vec2::ZERO)[0];
    let rho_s = r.shading.rho_s * sm.sample(p.tex, p.tex_dx, p.tex_dy)[0];
    println!("  rho_s: at mip 0 {rho_s0:.4}, at the footprint {rho_s:.4}");
    let flat = p.normal.normalize_or_zero();
    let cases = [
        ("at the footprint", n, rho_s),
        ("mip 0", r.shading.shading_normal(&point), rho_s0),
        ("no normal map", flat, rho_s),
    ];
    for (i, light) in r.shading.lights.iter().enumerate() {
        let (e0, l, distance) = Shading::light_at(light, p.position);
        let visible = r.shading.visible(&r.surface, &p, l, distance);
        println!(
            "  light {i}: E0 {:.3}, N.L {:.4} (geometric {:.4}), |L + V| {:.4}, visible {visible}",
            e0,
            n.dot(l),
            p.geometric_normal.dot(l),
            (l + v).length(),
        );
        if !visible {
            continue;
        }
        for (what, n, rho) in cases {
            let s = kelemen_specular(n, l, v, r.shading.roughness);
            let s64 = kelemen_f64(
                n.as_dvec3(),
                l.as_dvec3(),
                v.as_dvec3(),
                r.shading.roughness as f64,
            );
            println!(
                "    {what:<16}: N {n:.4}, N.L {:.4}, N.V {:.4}, N.H {:.4}: Kelemen {s:.4} (in f64 \
                 {s64:.4}), rho_s {rho:.4}: specular radiance {:.4}",
                n.dot(l),
                n.dot(v),
                n.dot((l + v).normalize()),
                e0.x * rho * s
            );
        }
    }
    let (m, _) = r.exitance_at(&p);
    let (total, _) = r.radiance_at(&p);
    println!("  exitance {m:.5} W/mm^2; radiance {total:.4}");
    if let Some(file) = &realtime {
        let (w, h, rgba) = skin_io::read_exr_rgba(file)?;
        if (w, h) != (size, size) {
            return Err(format!("{file} is {w} x {h}, not {size}^2").into());
        }
        let i = 4 * (py * w + px) as usize;
        println!(
            "  real time ({file}): radiance {:.4}",
            Vec3::from_slice(&rgba[i..i + 3])
        );
    }
    Ok(())
}

/// The Kelemen / Szirmay-Kalos specular times N.L written out in f64 from GPU Gems 3 ch. 14.3
/// (independent of `skin_render::tables`): N.L PH(N.H) F(H.V) / |L + V|^2 with Beckmann's
/// PH = exp(-tan^2 / m^2) / (m^2 cos^4) (no 1 / pi, the book's table) and Schlick's F, F0 0.028.
fn kelemen_f64(n: DVec3, l: DVec3, v: DVec3, m: f64) -> f64 {
    let ndotl = n.dot(l);
    let h = l + v;
    let c = n.dot(h.normalize());
    if ndotl <= 0.0 || c <= 0.0 {
        return 0.0;
    }
    let ph = (-(1.0 - c * c) / (c * c * m * m)).exp() / (m * m * c.powi(4));
    let f = 0.028 + (1.0 - 0.028) * (1.0 - h.normalize().dot(v).clamp(0.0, 1.0)).powi(5);
    ndotl * ph * f / h.length_squared()
}
