//! Helpers shared by the reference's tests: scenes from TOML, surface points under a given (x, y),
//! 1D quadrature of closed-form profiles.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

use glam::Vec3;
use skin_reference::{Reference, ReferenceSettings, SurfacePoint};
use skin_render::Scene;

pub fn scene(toml: &str, base: &Path, label: &str) -> Scene {
    Scene::from_toml_str(toml, base, label).unwrap_or_else(|e| panic!("{label}: {e}"))
}

/// A prepared reference at `quality`, progress hidden.
pub fn reference(scene: &Scene, quality: f32) -> Reference {
    Reference::new(
        scene,
        0,
        &ReferenceSettings {
            quality,
            progress: false,
            view_only: false,
            ..Default::default()
        },
    )
    .unwrap_or_else(|e| panic!("{}: {e}", scene.label))
}

/// The surface point straight below (x, y, z_above) (the first hit of a ray along -z).
pub fn point_below(r: &Reference, x: f32, y: f32, z_above: f32) -> SurfacePoint {
    let hit = r
        .surface
        .bvh
        .closest_hit(Vec3::new(x, y, z_above), Vec3::NEG_Z, f32::INFINITY)
        .unwrap_or_else(|| panic!("nothing below ({x}, {y})"));
    r.surface.point(hit.triangle, hit.b1, hit.b2)
}

/// A fresh folder for files a test writes.
pub fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("skin-reference-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A black (u < 0.5) / white (u >= 0.5) albedo map, `width` x 4 texels.
pub fn write_edge_map(path: &Path, width: u32) {
    let img = image::RgbImage::from_fn(width, 4, |x, _| {
        image::Rgb(if x < width / 2 { [0; 3] } else { [255; 3] })
    });
    img.save(path).unwrap();
}

/// Composite Gauss-Legendre (8 points per panel) of `f` over [a, b] with `panels` panels.
pub fn integrate(f: impl Fn(f64) -> f64, a: f64, b: f64, panels: usize) -> f64 {
    const X: [f64; 4] = [
        0.183_434_642_495_649_8,
        0.525_532_409_916_329,
        0.796_666_477_413_626_7,
        0.960_289_856_497_536_3,
    ];
    const W: [f64; 4] = [
        0.362_683_783_378_362,
        0.313_706_645_877_887_3,
        0.222_381_034_453_374_5,
        0.101_228_536_290_376_3,
    ];
    let h = (b - a) / panels as f64;
    let mut s = 0.0;
    for p in 0..panels {
        let c = a + (p as f64 + 0.5) * h;
        for k in 0..4 {
            let d = 0.5 * h * X[k];
            s += W[k] * (f(c - d) + f(c + d));
        }
    }
    0.5 * h * s
}
