//! The real-time shadow maps against exact visibility, texel by texel: reads the irradiance pass's
//! dump (`skin render --dump-passes DIR`: `DIR/irradiance.exr`) of a scene and evaluates the same
//! irradiance at every covered texel on the CPU (`Shading::irradiance`: the same lights, normal map,
//! entry rho_dt, environment and albedo^mix, with an exact ray cast instead of a shadow map). Where
//! the exact rays reach the texel from every light that faces it, any light the GPU lost is false
//! shadow (acne, dark creases); where some facing light is exactly occluded, any light the GPU adds
//! is a leak (peter-panning). Prints both, and writes a map in texture space (grey: the exact
//! irradiance; red: lost; blue: leaked; full colour at 50 % of the texel's direct light).
//!
//! ```text
//! skin render --scene s.toml --out f.exr --dump-passes DIR
//! cargo run --release -p skin-reference --example shadows -- [s.toml] DIR/irradiance.exr [--map m.png]
//! ```
//!
//! Without a scene file it uses the embedded default scene (the head scan). A texel counts as false
//! shadow or leak when the difference exceeds 10 % of its exactly lit (or exactly occluded) direct
//! light: below that are the two paths' ordinary differences (normal-map mip level, the 32² vs 64²
//! rho_dt table, the half-float dump).

use glam::{Vec2, Vec3};
use rayon::prelude::*;
use skin_reference::shading::{Shading, Surface};
use skin_render::Scene;

/// A texel's share of a difference before it counts (module docs).
const THRESHOLD: f32 = 0.1;

#[derive(Default, Clone, Copy)]
struct Texel {
    /// Exact irradiance (CPU), its luminance.
    exact: f32,
    /// The GPU's, its luminance.
    gpu: f32,
    /// Direct light E0 (N.L) albedo^mix (luminance; without the entry rho_dt, at most a few % at
    /// these cosines) from the lights that face the texel and reach it / are occluded.
    lit: f32,
    occluded: f32,
    /// Geometric cosine with the light that contributes most of `lit`.
    cos_geometric: f32,
    /// Whether some occluded light reaches the texel's triangle from behind its plane (the exact
    /// ray starts behind the surface: the polygonal terminator) rather than being cast by other
    /// geometry.
    behind: bool,
    covered: bool,
}

fn luminance(c: Vec3) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (mut scene_path, mut exr, mut map) = (None, None, None);
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a == "--map" {
            map = Some(args.next().ok_or("--map needs a path")?);
        } else if a.ends_with(".exr") {
            exr = Some(a);
        } else {
            scene_path = Some(a);
        }
    }
    let exr = exr.ok_or("usage: shadows [scene.toml] irradiance.exr [--map m.png]")?;
    let scene = match &scene_path {
        Some(p) => Scene::load(p)?,
        None => Scene::default_scene()?,
    };
    let material = scene.resolve_material()?;
    let base = scene.mesh.build()?;
    let mesh = scene.mesh_for_frame(&base, 0)?;
    let radius = mesh.bounds().radius();
    let shading = Shading::new(&scene, &material, &mesh, radius)?;
    let surface = Surface::new(mesh);
    let (w, h, gpu) = skin_io::read_exr_rgba(&exr)?;
    if w != h {
        return Err(format!("{exr}: {w} x {h} is not a square irradiance texture").into());
    }
    let n = w as usize;

    // Which triangle covers each texel centre, by its barycentrics in texture space.
    let mut owner = vec![(u32::MAX, 0.0f32, 0.0f32); n * n];
    let m = &surface.mesh;
    for t in 0..m.triangle_count() {
        let i = &m.indices[3 * t..3 * t + 3];
        let c = [0, 1, 2].map(|k| {
            let uv = m.uvs[i[k] as usize];
            Vec2::new(uv[0], 1.0 - uv[1]) * n as f32
        });
        let (e1, e2) = (c[1] - c[0], c[2] - c[0]);
        let det = e1.perp_dot(e2);
        if det.abs() < 1e-12 {
            continue;
        }
        let lo = c[0].min(c[1]).min(c[2]).floor().max(Vec2::ZERO);
        let hi = c[0].max(c[1]).max(c[2]).ceil().min(Vec2::splat(n as f32));
        for y in lo.y as usize..hi.y as usize {
            for x in lo.x as usize..hi.x as usize {
                let d = Vec2::new(x as f32 + 0.5, y as f32 + 0.5) - c[0];
                let b1 = d.perp_dot(e2) / det;
                let b2 = e1.perp_dot(d) / det;
                if b1 >= 0.0 && b2 >= 0.0 && b1 + b2 <= 1.0 {
                    owner[y * n + x] = (t as u32, b1, b2);
                }
            }
        }
    }

    let texels: Vec<Texel> = owner
        .par_iter()
        .enumerate()
        .map(|(k, &(t, b1, b2))| {
            if t == u32::MAX {
                return Texel::default();
            }
            let p = surface.point(t, b1, b2);
            let exact = shading.irradiance(&surface, &p);
            let sn = shading.shading_normal(&p);
            let albedo = shading.albedo.sample(p.tex);
            let a = if shading.mix > 0.0 {
                luminance(
                    Vec3::new(albedo[0], albedo[1], albedo[2])
                        .max(Vec3::ZERO)
                        .powf(shading.mix),
                )
            } else {
                1.0
            };
            let (mut lit, mut occluded, mut best, mut cos_geometric) = (0.0, 0.0, 0.0, 0.0);
            let mut behind = false;
            for light in &shading.lights {
                let (e0, l, distance) = Shading::light_at(light, p.position);
                let e = a * luminance(e0) * sn.dot(l).max(0.0);
                if e <= 0.0 {
                    continue;
                }
                if shading.visible(&surface, &p, l, distance) {
                    lit += e;
                    if e > best {
                        best = e;
                        cos_geometric = p.geometric_normal.dot(l);
                    }
                } else {
                    occluded += e;
                    behind |= p.geometric_normal.dot(l) < 0.0;
                }
            }
            let g = &gpu[4 * k..4 * k + 3];
            Texel {
                exact: luminance(exact),
                gpu: luminance(Vec3::new(g[0], g[1], g[2])),
                lit,
                occluded,
                cos_geometric,
                behind,
                covered: true,
            }
        })
        .collect();

    let (mut covered, mut lit_sum, mut lost_sum, mut occ_sum, mut leak_sum) =
        (0usize, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let (mut acne, mut leaks, mut leaks_behind) = (0usize, 0usize, 0usize);
    let bins = [0.0f32, 0.1, 0.2, 0.3, 0.5, 0.7, 1.01];
    let mut by_cos = vec![(0usize, 0usize); bins.len() - 1];
    let mut rgba = vec![0.0f32; 4 * n * n];
    let peak = texels
        .iter()
        .map(|t| t.exact)
        .fold(0.0f32, f32::max)
        .max(1e-9);
    for (k, t) in texels.iter().enumerate() {
        if !t.covered {
            continue;
        }
        covered += 1;
        let diff = t.gpu - t.exact;
        let grey = (t.exact / peak).sqrt();
        let mut px = [grey * 0.6; 3];
        if t.occluded == 0.0 && t.lit > 0.0 {
            // Every facing light reaches the texel: a deficit is false shadow.
            lit_sum += t.lit as f64;
            let lost = (-diff).max(0.0);
            lost_sum += lost as f64;
            let b = bins
                .windows(2)
                .position(|b| t.cos_geometric.abs() >= b[0] && t.cos_geometric.abs() < b[1])
                .unwrap_or(bins.len() - 2);
            by_cos[b].0 += 1;
            if lost > THRESHOLD * t.lit {
                acne += 1;
                by_cos[b].1 += 1;
                let f = (lost / (0.5 * t.lit)).min(1.0);
                px = [
                    0.6 * grey + 0.4 + 0.6 * f,
                    0.6 * grey * (1.0 - f),
                    0.6 * grey * (1.0 - f),
                ];
            }
        } else if t.occluded > 0.0 {
            // Some facing light is exactly occluded: a surplus is a leak.
            let occ = t.occluded;
            occ_sum += occ as f64;
            let leak = diff.max(0.0);
            leak_sum += leak as f64;
            if leak > THRESHOLD * occ && t.lit == 0.0 {
                leaks += 1;
                leaks_behind += t.behind as usize;
                let f = (leak / (0.5 * occ)).min(1.0);
                px = [
                    0.6 * grey * (1.0 - f),
                    0.6 * grey * (1.0 - f),
                    0.6 * grey + 0.4 + 0.6 * f,
                ];
            }
        }
        rgba[4 * k..4 * k + 4].copy_from_slice(&[px[0], px[1], px[2], 1.0]);
    }
    println!("{exr}: {n}² irradiance, {covered} covered texels");
    println!(
        "false shadow: {acne} texels lost more than {:.0} % of their direct light where every facing \
         light reaches them ({:.3} % of all light there lost)",
        100.0 * THRESHOLD,
        100.0 * lost_sum / lit_sum.max(1e-30)
    );
    for (b, (all, bad)) in bins.windows(2).zip(&by_cos) {
        println!(
            "  geometric cos {:.1}..{:.1}: {bad} of {all} texels ({:.2} %)",
            b[0],
            b[1].min(1.0),
            100.0 * *bad as f64 / (*all).max(1) as f64
        );
    }
    println!(
        "leaks: {leaks} fully occluded texels gained more than {:.0} % of the light the exact rays \
         stop ({:.3} % of that light gained over all partly occluded texels)",
        100.0 * THRESHOLD,
        100.0 * leak_sum / occ_sum.max(1e-30)
    );
    println!(
        "  of which {leaks_behind} behind their triangle's plane (the polygonal terminator), {} in \
         shadows cast by other geometry",
        leaks - leaks_behind
    );
    if let Some(path) = map {
        let rgba: Vec<f32> = rgba
            .chunks_exact(4)
            .flat_map(|c| [c[0].powf(2.2), c[1].powf(2.2), c[2].powf(2.2), 1.0])
            .collect();
        skin_io::write_png_preview_with(&path, w, w, &rgba, 0.0, skin_io::Tonemap::Clamp)?;
        println!("map: {path}");
    }
    Ok(())
}
