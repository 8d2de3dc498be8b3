//! Helpers shared by the integration tests.
#![allow(dead_code)] // each test binary uses a subset

use glam::Vec3;
use skin_render::Mesh;
use std::path::PathBuf;

/// The head-scan folder in this repository: `assets/lpshead` (always present).
pub fn lpshead_dir() -> PathBuf {
    skin_render::scene::default_scene_dir().join("lpshead")
}

/// Distances along the ray o + s d to every triangle it hits (Moller-Trumbore), sorted.
pub fn ray_hits(m: &Mesh, o: Vec3, d: Vec3) -> Vec<f32> {
    let mut hits = vec![];
    for t in m.indices.chunks_exact(3) {
        let [a, b, c] = [0, 1, 2].map(|k| Vec3::from(m.positions[t[k] as usize]));
        let (e1, e2) = (b - a, c - a);
        let p = d.cross(e2);
        let det = e1.dot(p);
        if det.abs() < 1e-12 {
            continue;
        }
        let s = o - a;
        let u = s.dot(p) / det;
        let q = s.cross(e1);
        let v = d.dot(q) / det;
        if u < 0.0 || v < 0.0 || u + v > 1.0 {
            continue;
        }
        hits.push(e2.dot(q) / det);
    }
    hits.sort_by(f32::total_cmp);
    hits
}
