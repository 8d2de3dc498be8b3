//! Mesh generators, OBJ loading, tangents and deformations against geometry known in closed form.

use glam::{Vec2, Vec3};
use skin_render::mesh::*;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

mod common;
use common::{lpshead_dir, ray_hits};

fn tri_uv_area(m: &Mesh, t: &[u32]) -> f64 {
    let [a, b, c] = [0, 1, 2].map(|k| Vec2::from(m.uvs[t[k] as usize]));
    0.5 * ((b - a).perp_dot(c - a)) as f64
}

fn geometric_normal(m: &Mesh, t: &[u32]) -> Vec3 {
    let [a, b, c] = [0, 1, 2].map(|k| Vec3::from(m.positions[t[k] as usize]));
    (b - a).cross(c - a).normalize_or_zero()
}

/// Every triangle's winding agrees with its vertex normals (counter-clockwise seen from outside).
fn assert_winding_matches_normals(m: &Mesh) {
    for t in m.indices.chunks_exact(3) {
        let g = geometric_normal(m, t);
        let n: Vec3 = t.iter().map(|&i| Vec3::from(m.normals[i as usize])).sum();
        assert!(
            g.dot(n) > 0.0,
            "triangle {t:?} is wound against its normals"
        );
    }
}

fn assert_tangent_frames(m: &Mesh) {
    for i in 0..m.positions.len() {
        let n = Vec3::from(m.normals[i]);
        let t = Vec3::from_slice(&m.tangents[i][..3]);
        assert!((n.length() - 1.0).abs() < 1e-4 && (t.length() - 1.0).abs() < 1e-4);
        assert!(
            t.dot(n).abs() < 1e-4,
            "vertex {i}: tangent not orthogonal to the normal"
        );
        assert!(m.tangents[i][3] == 1.0 || m.tangents[i][3] == -1.0);
    }
}

#[test]
fn vertex_layout() {
    // repr(C) of 3 + 3 + 2 + 4 f32: 48 bytes, offsets 0, 12, 24, 32.
    assert_eq!(Vertex::STRIDE, 48);
    let offsets: Vec<u32> = Vertex::ATTRIBUTES.iter().map(|a| a.offset).collect();
    assert_eq!(offsets, [0, 12, 24, 32]);
    let comps: Vec<u32> = Vertex::ATTRIBUTES.iter().map(|a| a.components).collect();
    assert_eq!(comps, [3, 3, 2, 4]);
    let m = Mesh::plane([10.0, 10.0], [1.0, 1.0], 1).unwrap();
    let bytes = Vertex::slice_as_bytes(&m.vertices());
    assert_eq!(bytes.len(), 4 * 48);
    assert_eq!(
        f32::from_le_bytes(bytes[0..4].try_into().unwrap()),
        m.positions[0][0]
    );
    assert_eq!(
        f32::from_le_bytes(bytes[24..28].try_into().unwrap()),
        m.uvs[0][0]
    );
}

#[test]
fn sphere_area_volume_and_frames() {
    let r = 40.0;
    let m = Mesh::sphere(r, 256, 128).unwrap();
    m.validate(Path::new("sphere")).unwrap();
    // Inscribed polyhedron: within 0.1 % of 4 pi r^2 and 4/3 pi r^3.
    assert!((m.surface_area() / (4.0 * PI * 1600.0) - 1.0).abs() < 1e-3);
    assert!((m.signed_volume() / (4.0 / 3.0 * PI * 64000.0) - 1.0).abs() < 1e-3);
    assert_winding_matches_normals(&m);
    assert_tangent_frames(&m);
    // The front point (0, 0, r): u = 0.5, v = 0.5, tangent +x (u grows to the right), w = +1.
    let i = m
        .positions
        .iter()
        .position(|p| (Vec3::from(*p) - Vec3::new(0.0, 0.0, r)).length() < 1e-3)
        .unwrap();
    assert!((Vec2::from(m.uvs[i]) - Vec2::splat(0.5)).length() < 1e-6);
    assert!((Vec3::from_slice(&m.tangents[i][..3]) - Vec3::X).length() < 1e-3);
    assert_eq!(m.tangents[i][3], 1.0);
    let b = m.bounds();
    assert!((b.size()[1] - 2.0 * r).abs() < 1e-3);
    assert!(Mesh::sphere(-1.0, 8, 8).is_err() && Mesh::sphere(f32::NAN, 8, 8).is_err());
}

#[test]
fn plane_uv_scale_and_coverage() {
    let m = Mesh::plane([200.0, 100.0], [2.0, 1.0], 16).unwrap();
    for (p, uv) in m.positions.iter().zip(&m.uvs) {
        // u grows 2 / 200 per mm: twice as fast as uv_scale 1 would map it.
        assert!((uv[0] - (0.5 + 2.0 * p[0] / 200.0)).abs() < 1e-6);
        assert!((uv[1] - (0.5 + p[1] / 100.0)).abs() < 1e-6);
    }
    // The UV square is fully on the plane.
    let (umin, umax) = m
        .uvs
        .iter()
        .fold((1e9f32, -1e9f32), |a, uv| (a.0.min(uv[0]), a.1.max(uv[0])));
    let (vmin, vmax) = m
        .uvs
        .iter()
        .fold((1e9f32, -1e9f32), |a, uv| (a.0.min(uv[1]), a.1.max(uv[1])));
    assert!(umin <= 0.0 && umax >= 1.0 && vmin <= 0.0 && vmax >= 1.0);
    assert!((m.surface_area() - 20000.0).abs() < 1e-2);
    assert_winding_matches_normals(&m);
    assert!(m.normals.iter().all(|n| *n == [0.0, 0.0, 1.0]));
    assert!(m
        .tangents
        .iter()
        .all(|t| (Vec3::from_slice(&t[..3]) - Vec3::X).length() < 1e-5 && t[3] == 1.0));
    let unit = Mesh::plane([50.0, 50.0], [1.0, 1.0], 4).unwrap();
    assert!(unit
        .uvs
        .iter()
        .all(|uv| (0.0..=1.0).contains(&uv[0]) && (0.0..=1.0).contains(&uv[1])));
}

#[test]
fn slab_geometry_and_uv_layout() {
    let (w, h, t) = (100.0f32, 80.0f32, 3.0f32);
    let m = Mesh::slab([w, h], t, 8).unwrap();
    m.validate(Path::new("slab")).unwrap();
    assert!(
        (m.signed_volume() - (w * h * t) as f64).abs() < 1e-2,
        "{}",
        m.signed_volume()
    );
    let area = 2.0 * (w * h + w * t + h * t) as f64;
    assert!((m.surface_area() - area).abs() < 1e-2);
    assert_winding_matches_normals(&m);
    assert_tangent_frames(&m);
    for i in 0..m.positions.len() {
        let (p, uv, n) = (m.positions[i], m.uvs[i], m.normals[i]);
        match n {
            [0.0, 0.0, 1.0] => {
                assert!(uv[0] <= 0.48 + 1e-6 && uv[1] >= 0.12 - 1e-6);
                assert!((uv[0] - 0.48 * (p[0] / w + 0.5)).abs() < 1e-6);
                assert_eq!(m.tangents[i][3], 1.0);
            }
            [0.0, 0.0, -1.0] => {
                // Directly behind the front point: same v, u + 0.52.
                assert!((uv[0] - (0.52 + 0.48 * (p[0] / w + 0.5))).abs() < 1e-6);
                assert!((uv[1] - (0.12 + 0.88 * (p[1] / h + 0.5))).abs() < 1e-6);
                // Seen from -z, u still runs along +x: a mirrored frame, so w = -1.
                assert_eq!(m.tangents[i][3], -1.0);
            }
            _ => assert!(
                uv[1] <= 0.08 + 1e-6,
                "side face uv {uv:?} outside the side strip"
            ),
        }
    }
    // No two faces overlap in UV: the absolute UV areas add up to the union's area.
    let total: f64 = m
        .indices
        .chunks_exact(3)
        .map(|t| tri_uv_area(&m, t).abs())
        .sum();
    let want = 2.0 * 0.48 * 0.88 + 4.0 * 0.24 * 0.08;
    assert!((total - want).abs() < 1e-5, "{total} vs {want}");
}

#[test]
fn procedural_head_shape_islands_and_ear_thickness() {
    let m = Mesh::procedural_head();
    m.validate(Path::new("head")).unwrap();
    assert_winding_matches_normals(&m);
    assert_tangent_frames(&m);
    let b = m.bounds();
    // 200 mm tall; 180 mm deep plus the nose; the ears widen the 150 mm ellipsoid.
    assert!((b.size()[1] - 200.0).abs() < 0.5, "{:?}", b);
    assert!(b.size()[2] > 190.0 && b.size()[2] < 215.0, "{:?}", b);
    assert!(b.size()[0] > 160.0 && b.size()[0] < 190.0, "{:?}", b);
    // Closed and outward: volume a bit above the ellipsoid's 4/3 pi 75 100 90.
    let ellipsoid = 4.0 / 3.0 * PI * 75.0 * 100.0 * 90.0;
    assert!(m.signed_volume() > ellipsoid * 0.99 && m.signed_volume() < ellipsoid * 1.05);

    // UV islands: head in v <= 0.72, ears in v >= 0.765; the absolute UV areas add up to the
    // head rectangle plus four ear faces (inscribed 48-gons of the ellipses), so nothing overlaps.
    let (mut head, mut ears) = (0.0, 0.0);
    for t in m.indices.chunks_exact(3) {
        let vs: Vec<f32> = t.iter().map(|&i| m.uvs[i as usize][1]).collect();
        let a = tri_uv_area(&m, t).abs();
        if vs.iter().all(|v| *v <= 0.72 + 1e-6) {
            head += a;
        } else {
            assert!(vs.iter().all(|v| *v >= 0.765 - 1e-6 && *v <= 0.985 + 1e-6));
            ears += a;
        }
    }
    // 128 x 64 quads over [0, 1] x [0, 0.72]; at each pole one triangle per quad collapses (and is
    // dropped), which removes half a row: 0.72 (1 - 1/64).
    assert!(
        (head - 0.72 * (1.0 - 1.0 / 64.0)).abs() < 1e-5,
        "head island area {head}"
    );
    let ellipse = PI * (0.0044 * 15.0) * (0.0044 * 25.0);
    let polygon = ellipse * 48.0 / (2.0 * PI) * (2.0 * PI / 48.0).sin();
    assert!(
        (ears - 4.0 * polygon).abs() < 1e-5,
        "ear islands {ears} vs {}",
        4.0 * polygon
    );
    assert!(m
        .uvs
        .iter()
        .all(|uv| (0.0..=1.0).contains(&uv[0]) && (0.0..=1.0).contains(&uv[1])));

    // The right ear flap is 3 mm thick through its centre, along its thin axis.
    let tilt = 30f32.to_radians();
    let thin = Vec3::new(tilt.cos(), 0.0, tilt.sin());
    let across = Vec3::new(tilt.sin(), 0.0, -tilt.cos());
    let centre = Vec3::new(72.0, -5.0, -10.0) + across * 13.0;
    // (Slightly off the exact centre, which is a vertex shared by a whole fan of triangles.)
    let start = centre + across * 0.21 + Vec3::Y * 0.37 + thin * 20.0;
    let hits = ray_hits(&m, start, -thin);
    assert!(hits.len() >= 2, "{hits:?}");
    assert!(
        (hits[1] - hits[0] - 3.0).abs() < 0.05,
        "ear thickness {}",
        hits[1] - hits[0]
    );
    // The flap is 50 mm tall.
    let ear_y: Vec<f32> = (0..m.positions.len())
        .filter(|&i| m.uvs[i][1] > 0.74 && m.uvs[i][0] < 0.5)
        .map(|i| m.positions[i][1])
        .collect();
    let (lo, hi) = ear_y
        .iter()
        .fold((1e9f32, -1e9f32), |a, y| (a.0.min(*y), a.1.max(*y)));
    assert!((hi - lo - 50.0).abs() < 0.01, "ear height {}", hi - lo);

    // Welded normals: coincident vertices (UV seams, ear rims) share one normal.
    let mut seen = std::collections::HashMap::new();
    for (p, n) in m.positions.iter().zip(&m.normals) {
        let k = p.map(|c| (c + 0.0).to_bits());
        let prev = seen.entry(k).or_insert(*n);
        assert_eq!(prev, n, "vertices at {p:?} have different normals");
    }
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("skin-render-mesh-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn obj_loading_scale_normals_tangents_and_errors() {
    let d = temp_dir("obj");
    let quad = d.join("quad.obj");
    std::fs::write(
        &quad,
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3 4/4\n",
    )
    .unwrap();
    let m = Mesh::load_obj(&quad, 10.0).unwrap();
    assert_eq!((m.positions.len(), m.triangle_count()), (4, 2));
    assert_eq!(m.bounds().max, [10.0, 10.0, 0.0]);
    assert!(m
        .normals
        .iter()
        .all(|n| (Vec3::from(*n) - Vec3::Z).length() < 1e-6));
    assert!(m
        .tangents
        .iter()
        .all(|t| (Vec3::from_slice(&t[..3]) - Vec3::X).length() < 1e-6));

    let missing = d.join("nope.obj");
    let e = Mesh::load_obj(&missing, 1.0).unwrap_err().to_string();
    assert!(e.contains("nope.obj"), "{e}");
    let bad = d.join("bad.obj");
    std::fs::write(&bad, "v 0 0 0\nv 1 0 0\nvt 0 0\nf 1/1 2/1 7/1\n").unwrap();
    let e = Mesh::load_obj(&bad, 1.0).unwrap_err().to_string();
    assert!(e.contains("bad.obj"), "{e}");
    let no_uv = d.join("nouv.obj");
    std::fs::write(&no_uv, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let e = Mesh::load_obj(&no_uv, 1.0).unwrap_err().to_string();
    assert!(
        e.contains("nouv.obj") && e.contains("texture coordinates"),
        "{e}"
    );
    assert!(Mesh::load_obj(&quad, 0.0)
        .unwrap_err()
        .to_string()
        .contains("scale"));
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn lps_head_scan_loads_with_the_documented_counts() {
    let path = lpshead_dir().join("head.obj");
    let m = Mesh::load_obj(&path, 1000.0).unwrap();
    // SOURCE.md: tobj GPU_LOAD_OPTIONS gives 9223 vertices and 17684 triangles; the bounding box
    // in file units is x -0.2212 .. 0.2321, y -0.3050 .. 0.1160, z -0.2211 .. 0.0535.
    assert_eq!((m.positions.len(), m.triangle_count()), (9223, 17684));
    let b = m.bounds();
    for (got, want) in b
        .min
        .iter()
        .zip([-221.2, -305.0, -221.1])
        .chain(b.max.iter().zip([232.1, 116.0, 53.5]))
    {
        assert!((got - want).abs() < 0.1, "bounds {b:?}");
    }
    // Closed, counter-clockwise from outside: positive volume.
    assert!(m.signed_volume() > 0.0);
    assert_tangent_frames(&m);
}

#[test]
fn stretch_deformation_scales_x() {
    let m = Mesh::plane([100.0, 60.0], [1.0, 1.0], 8).unwrap();
    let d = m
        .deformed(&Deformation::Stretch { amplitude: 0.5 }, 1.0)
        .unwrap();
    assert!((d.bounds().size()[0] - 150.0).abs() < 1e-3);
    assert!((d.surface_area() - 1.5 * 6000.0).abs() < 1e-2);
    assert_eq!(d.uvs, m.uvs);
    assert!(d
        .normals
        .iter()
        .all(|n| (Vec3::from(*n) - Vec3::Z).length() < 1e-6));
    // t = 0 is the identity.
    assert_eq!(
        m.deformed(&Deformation::Stretch { amplitude: 0.5 }, 0.0)
            .unwrap()
            .positions,
        m.positions
    );
    // Slab: volume scales by 1 + a t, flat faces stay flat.
    let s = Mesh::slab([100.0, 80.0], 3.0, 4).unwrap();
    let ds = s
        .deformed(&Deformation::Stretch { amplitude: 0.25 }, 0.8)
        .unwrap();
    assert!((ds.signed_volume() / s.signed_volume() - 1.2).abs() < 1e-5);
    assert!(Mesh::plane([1.0, 1.0], [1.0, 1.0], 1)
        .unwrap()
        .deformed(&Deformation::Stretch { amplitude: -2.0 }, 1.0)
        .is_err());
}

#[test]
fn bend_deformation_is_isometric_with_radial_normals() {
    let m = Mesh::plane([100.0, 60.0], [1.0, 1.0], 32).unwrap();
    let angle = std::f32::consts::FRAC_PI_2;
    let d = m
        .deformed(&Deformation::Bend { amplitude: angle }, 1.0)
        .unwrap();
    let r = 100.0 / angle;
    // Chord of the bent width: 2 R sin(angle / 2) = 90.03 mm.
    assert!((d.bounds().size()[0] - 2.0 * r * (angle / 2.0).sin()).abs() < 1e-3);
    // Vertices lie on the arc, edge lengths are kept (isometry), normals point away from the axis.
    for i in 0..m.positions.len() {
        let x = m.positions[i][0];
        let p = Vec3::from(d.positions[i]);
        let radial = Vec3::new(p.x, 0.0, p.z + r);
        assert!((radial.length() - r).abs() < 1e-3);
        let n = Vec3::from(d.normals[i]);
        assert!((n - Vec3::new((x / r).sin(), 0.0, (x / r).cos())).length() < 1e-4);
    }
    for t in m.indices.chunks_exact(3) {
        for k in 0..3 {
            let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
            let l0 = (Vec3::from(m.positions[a]) - Vec3::from(m.positions[b])).length();
            let l1 = (Vec3::from(d.positions[a]) - Vec3::from(d.positions[b])).length();
            assert!((l1 / l0 - 1.0).abs() < 1e-3, "edge {l0} -> {l1}");
        }
    }
    // A slab bent about its mid-plane keeps its volume: (R + z) / R integrates to 1 over symmetric z.
    let s = Mesh::slab([100.0, 80.0], 4.0, 32).unwrap();
    let ds = s
        .deformed(&Deformation::Bend { amplitude: 1.0 }, 1.0)
        .unwrap();
    assert!((ds.signed_volume() / s.signed_volume() - 1.0).abs() < 1e-3);
    assert_tangent_frames(&ds);
    // A mesh without x extent cannot be bent: an error, not NaNs.
    let mut flat = Mesh::plane([10.0, 10.0], [1.0, 1.0], 1).unwrap();
    for p in &mut flat.positions {
        p[0] = 0.0;
    }
    let e = flat
        .deformed(&Deformation::Bend { amplitude: 1.0 }, 1.0)
        .unwrap_err();
    assert!(e.to_string().contains("x extent"), "{e}");
}
