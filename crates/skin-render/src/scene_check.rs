//! Checks for scenes that are legal but probably not what was meant. They need the mesh
//! ([`geometry_warnings`]) or the rendered frame ([`frame_warnings`]), so they run after the scene
//! file was read; tools print what they return as warnings and render anyway. Errors (what cannot
//! be rendered at all) are the scene parser's and the mesh loader's business, not this module's.

use std::collections::HashMap;

use glam::{DVec3, Vec3, Vec4};

use crate::mesh::Mesh;
use crate::scene::{Light, Scene};

/// Warnings about `mesh` as `scene` places it, each naming the scene file and the section:
///
/// * vertices with UVs outside [0, 1] (texture-space diffusion covers only the unit square);
/// * triangles of zero area;
/// * the camera, or a point light, inside a closed mesh (a mesh where every edge, with vertices
///   welded by position, has exactly two triangles), found by ray parity;
/// * a mesh entirely outside the camera's view.
pub fn geometry_warnings(scene: &Scene, mesh: &Mesh) -> Vec<String> {
    let file = &scene.label;
    let mut out = Vec::new();
    let outside_uv = mesh
        .uvs
        .iter()
        .filter(|uv| uv.iter().any(|c| !(0.0..=1.0).contains(c)))
        .count();
    if outside_uv > 0 {
        out.push(format!(
            "{file}: [mesh]: {outside_uv} of {} vertices have UVs outside [0, 1]; texture-space \
             diffusion covers only the unit square, so the triangles they span sample the \
             texture's edge instead of their own irradiance",
            mesh.positions.len()
        ));
    }
    let degenerate = zero_area_triangles(mesh);
    if degenerate > 0 {
        out.push(format!(
            "{file}: [mesh]: {degenerate} of {} triangles have zero area (they draw nothing)",
            mesh.triangle_count()
        ));
    }
    if is_closed(mesh) {
        let cam = Vec3::from(scene.camera.position);
        if is_inside(mesh, cam) {
            out.push(format!(
                "{file}: [camera] position = {:?} is inside the closed mesh: the view shows its \
                 inside (back faces), not the skin",
                scene.camera.position
            ));
        }
        for (i, light) in scene.lights.iter().enumerate() {
            if let Light::Point { position, .. } = light {
                if is_inside(mesh, Vec3::from(*position)) {
                    out.push(format!(
                        "{file}: [light] #{} position = {position:?} is inside the closed mesh: \
                         it lights the outside only through the skin",
                        i + 1
                    ));
                }
            }
        }
    }
    if !mesh.positions.is_empty() && outside_view(scene, mesh) {
        let b = mesh.bounds();
        out.push(format!(
            "{file}: [camera]: the mesh (bounds {:?} to {:?} mm) is entirely outside the view of \
             the camera at {:?} looking at {:?}",
            b.min, b.max, scene.camera.position, scene.camera.target
        ));
    }
    out
}

/// Largest finite half float: the frame is RGBA16F, so radiance at or above it is saturated.
const HALF_MAX: f32 = 65504.0;

/// Warnings about a rendered frame (linear RGBA): NaN or infinite pixels, pixels saturated at half
/// float's largest value (65504), or a frame that is black everywhere.
pub fn frame_warnings(label: &str, rgba: &[f32]) -> Vec<String> {
    let mut out = Vec::new();
    let pixels = rgba.len() / 4;
    let (mut nan, mut inf, mut saturated, mut lit) = (0usize, 0usize, 0usize, 0usize);
    for px in rgba.chunks_exact(4) {
        let rgb = &px[..3];
        if rgb.iter().any(|v| v.is_nan()) {
            nan += 1;
        } else if rgb.iter().any(|v| v.is_infinite()) {
            inf += 1;
        } else if rgb.iter().any(|v| *v >= HALF_MAX) {
            saturated += 1;
        } else if rgb.iter().any(|v| *v != 0.0) {
            lit += 1;
        }
    }
    if saturated > 0 {
        out.push(format!(
            "{label}: {saturated} of {pixels} pixels of the frame are saturated at half float's \
             largest value (65504): lower the light intensities"
        ));
    }
    if nan > 0 {
        out.push(format!(
            "{label}: {nan} of {pixels} pixels of the frame are NaN"
        ));
    }
    if inf > 0 {
        out.push(format!(
            "{label}: {inf} of {pixels} pixels of the frame are infinite (radiance beyond half \
             float's 65504): lower the light intensities"
        ));
    }
    if pixels > 0 && nan + inf + saturated + lit == 0 {
        out.push(format!(
            "{label}: the frame is black everywhere: no lit surface is in view (check the \
             camera, the lights and the environment)"
        ));
    }
    out
}

/// Triangles whose area is zero to f32 precision (relative to their longest edge).
fn zero_area_triangles(mesh: &Mesh) -> usize {
    mesh.indices
        .chunks_exact(3)
        .filter(|t| {
            let [a, b, c] =
                [0, 1, 2].map(|k| DVec3::from(mesh.positions[t[k] as usize].map(f64::from)));
            let (e1, e2) = (b - a, c - a);
            let longest = e1
                .length_squared()
                .max(e2.length_squared())
                .max((c - b).length_squared());
            e1.cross(e2).length_squared() <= longest * longest * 1e-24
        })
        .count()
}

/// Whether every edge (vertices welded by exact position) belongs to exactly two triangles.
fn is_closed(mesh: &Mesh) -> bool {
    let mut weld: HashMap<[u32; 3], u32> = HashMap::new();
    let id: Vec<u32> = mesh
        .positions
        .iter()
        .map(|p| {
            let next = weld.len() as u32;
            *weld.entry(p.map(|c| (c + 0.0).to_bits())).or_insert(next)
        })
        .collect();
    let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
    for t in mesh.indices.chunks_exact(3) {
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            let (a, b) = (id[a as usize], id[b as usize]);
            if a != b {
                *edges.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            }
        }
    }
    !edges.is_empty() && edges.values().all(|&n| n == 2)
}

/// Ray parity, the majority of three rays in unrelated directions (a ray through an edge or a
/// vertex can miscount).
fn is_inside(mesh: &Mesh, p: Vec3) -> bool {
    const DIRS: [[f64; 3]; 3] = [
        [0.5377, 0.8153, 0.2131],
        [-0.6812, 0.1234, -0.7216],
        [0.1111, -0.6015, 0.7911],
    ];
    let p = DVec3::from(p.to_array().map(f64::from));
    let odd = DIRS
        .iter()
        .filter(|d| crossings(mesh, p, DVec3::from(**d).normalize()) % 2 == 1)
        .count();
    odd >= 2
}

/// Triangles the ray p + s d (s > 0) crosses (Moller-Trumbore, f64).
fn crossings(mesh: &Mesh, o: DVec3, d: DVec3) -> usize {
    mesh.indices
        .chunks_exact(3)
        .filter(|t| {
            let [a, b, c] =
                [0, 1, 2].map(|k| DVec3::from(mesh.positions[t[k] as usize].map(f64::from)));
            let (e1, e2) = (b - a, c - a);
            let q = d.cross(e2);
            let det = e1.dot(q);
            if det.abs() < 1e-300 {
                return false;
            }
            let s = o - a;
            let u = s.dot(q) / det;
            let r = s.cross(e1);
            let v = d.dot(r) / det;
            u >= 0.0 && v >= 0.0 && u + v <= 1.0 && e2.dot(r) / det > 0.0
        })
        .count()
}

/// Whether all eight corners of the mesh's bounds lie beyond one clip plane of the camera.
fn outside_view(scene: &Scene, mesh: &Mesh) -> bool {
    let b = mesh.bounds();
    let cam = &scene.camera;
    let vp = cam.proj(1e-3, 1e7) * cam.view();
    let corners: Vec<Vec4> = (0..8)
        .map(|i| {
            let pick = |k: usize| if i >> k & 1 == 0 { b.min[k] } else { b.max[k] };
            vp * Vec4::new(pick(0), pick(1), pick(2), 1.0)
        })
        .collect();
    let beyond = |f: &dyn Fn(&Vec4) -> bool| corners.iter().all(f);
    beyond(&|c| c.x > c.w)
        || beyond(&|c| c.x < -c.w)
        || beyond(&|c| c.y > c.w)
        || beyond(&|c| c.y < -c.w)
        || beyond(&|c| c.w <= 0.0)
}
