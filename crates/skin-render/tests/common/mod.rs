//! Helpers shared by the integration tests.
#![allow(dead_code)] // each test binary uses a subset

use glam::Vec3;
use skin_render::Mesh;
use std::path::{Path, PathBuf};

/// The shared asset folder: `$SKIN_SHARED_DIR`, `<repo>/shared` or `<repo>/../shared`; `None` (with a
/// loud SKIPPED line naming the test) when the head scan is in none of them.
pub fn shared_dir(test: &str) -> Option<PathBuf> {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let candidates = [
        std::env::var_os("SKIN_SHARED_DIR").map(PathBuf::from),
        Some(repo.join("shared")),
        Some(repo.join("../shared")),
    ];
    candidates
        .into_iter()
        .flatten()
        .find(|d| d.join("assets/lpshead/head.obj").is_file())
        .or_else(|| {
            eprintln!(
                "SKIPPED: {test}: shared/assets/lpshead/head.obj not found next to the repo \
                 (set SKIN_SHARED_DIR to the folder holding assets/lpshead)"
            );
            None
        })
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
