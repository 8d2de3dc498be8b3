//! The stretch map (GPU Gems 3 ch. 14.4.2) against the metric of the surface it is drawn from
//! (issue 13 item 21). Texel (u, v) must hold N / |dp/du| and N / |dp/dv| texels per mm: N the
//! texture size, p(u, v) the surface point, so that a blur step of sigma mm covers sigma mm of
//! surface in every direction. The length of the derivative, not one of its components: U and V
//! need not follow the world axes, as an axis-aligned plane (every other test) lets them.
//!
//! - A plane whose UVs are an affine map of (x, y), rotated by 35 degrees and sheared by 0.5: the
//!   metric is the columns of the inverse map, the same at every texel.
//! - A sphere of radius R with u the longitude and v the latitude: |dp/du| = 2 pi R sin(theta),
//!   |dp/dv| = pi R. The mesh is faceted, so each texel is compared with the exact metric of the
//!   triangle its centre lies in (from the triangle's corners and UVs); the facets' metric is
//!   compared with the sphere's within the faceting error.
//!
//! Seams off: without conservative rasterisation each texel is drawn by the triangle that holds
//! its centre, so it sees that triangle's derivatives exactly.

use glam::{DVec2, DVec3};
use skin_render::cpu_reference::RgbaImage;
use skin_render::Mesh;
use skin_tests::{dump, render, scene, temp_dir};

const N: u32 = 512;

fn scene_toml(mesh: &str) -> String {
    format!(
        r#"
        [camera]
        position = [0.0, 0.0, 300.0]
        target = [0.0, 0.0, 0.0]
        width = 64
        height = 64
        [[light]]
        kind = "directional"
        direction = [0.0, 0.0, -1.0]
        irradiance = [1.0, 1.0, 1.0]
        [environment]
        constant = [0.0, 0.0, 0.0]
        [mesh]
        {mesh}
        [material]
        preset = "deon-skin"
        albedo = [1.0, 1.0, 1.0]
        [render]
        irradiance_size = {N}
        shadow_size = 256
        tsm = false
        seams = false
        specular = false
        "#
    )
}

/// The exact metric (|dp/du|, |dp/dv| in mm per unit of uv) of the triangle holding each texel
/// centre, or `None` where no triangle does (texel row 0 at the top: uv = (x, 1 - y)).
fn triangle_metric(mesh: &Mesh) -> Vec<Option<[f64; 2]>> {
    let mut out = vec![None; (N * N) as usize];
    for t in mesh.indices.chunks_exact(3) {
        let t = [t[0], t[1], t[2]];
        let p = t.map(|i| DVec3::from(mesh.positions[i as usize].map(f64::from)));
        let q = t.map(|i| DVec2::from(mesh.uvs[i as usize].map(f64::from)));
        // [p1 - p0, p2 - p0] = J [q1 - q0, q2 - q0]: J = dP dQ^-1, columns dp/du and dp/dv.
        let (e1, e2) = (q[1] - q[0], q[2] - q[0]);
        let det = e1.perp_dot(e2);
        if det.abs() < 1e-14 {
            continue;
        }
        let (f1, f2) = (p[1] - p[0], p[2] - p[0]);
        let du = (f1 * e2.y - f2 * e1.y) / det;
        let dv = (f2 * e1.x - f1 * e2.x) / det;
        let metric = [du.length(), dv.length()];
        let lo = q[0].min(q[1]).min(q[2]);
        let hi = q[0].max(q[1]).max(q[2]);
        let (x0, x1) = ((lo.x * N as f64) as i64, (hi.x * N as f64).ceil() as i64);
        let (y0, y1) = (
            ((1.0 - hi.y) * N as f64) as i64,
            ((1.0 - lo.y) * N as f64).ceil() as i64,
        );
        for y in y0.max(0)..y1.min(N as i64) {
            for x in x0.max(0)..x1.min(N as i64) {
                let c = DVec2::new(
                    (x as f64 + 0.5) / N as f64,
                    1.0 - (y as f64 + 0.5) / N as f64,
                );
                let (a, b) = ((c - q[0]).perp_dot(e2) / det, e1.perp_dot(c - q[0]) / det);
                if a >= 0.0 && b >= 0.0 && a + b <= 1.0 {
                    out[(y * N as i64 + x) as usize] = Some(metric);
                }
            }
        }
    }
    out
}

/// Worst relative error of the dumped stretch map against N / metric over the covered texels
/// accepted by `keep(x, y)`, and how many were compared.
fn worst_error(
    stretch: &RgbaImage,
    metric: &[Option<[f64; 2]>],
    keep: impl Fn(usize, usize) -> bool,
) -> ([f64; 2], usize) {
    let (mut worst, mut n) = ([0.0f64; 2], 0);
    for y in 0..N as usize {
        for x in 0..N as usize {
            let Some(m) = metric[y * N as usize + x] else {
                continue;
            };
            if !keep(x, y) {
                continue;
            }
            let s = stretch.get(x, y);
            for k in 0..2 {
                let want = N as f64 / m[k];
                worst[k] = worst[k].max((s[k] as f64 / want - 1.0).abs());
            }
            n += 1;
        }
    }
    (worst, n)
}

#[test]
fn stretch_follows_a_rotated_and_sheared_uv_map() {
    // uv = 0.5 + A (x, y), A = 0.0035 R(35 deg) [[1, 0.5], [0, 1]], on a 100 mm plane.
    let (s, r) = (0.0035f64, 35f64.to_radians());
    let a = [
        [s * r.cos(), s * (0.5 * r.cos() - r.sin())],
        [s * r.sin(), s * (0.5 * r.sin() + r.cos())],
    ];
    let dir = temp_dir("stretch_sheared");
    let mut obj = String::new();
    let k = 8;
    for j in 0..=k {
        for i in 0..=k {
            let (x, y) = (
                -50.0 + 100.0 * i as f64 / k as f64,
                -50.0 + 100.0 * j as f64 / k as f64,
            );
            let (u, v) = (
                0.5 + a[0][0] * x + a[0][1] * y,
                0.5 + a[1][0] * x + a[1][1] * y,
            );
            obj += &format!("v {x} {y} 0\nvt {u} {v}\nvn 0 0 1\n");
        }
    }
    for j in 0..k {
        for i in 0..k {
            let c = |i: usize, j: usize| j * (k + 1) + i + 1;
            let (p, q, r, t) = (c(i, j), c(i + 1, j), c(i + 1, j + 1), c(i, j + 1));
            obj += &format!("f {p}/{p}/{p} {q}/{q}/{q} {r}/{r}/{r}\n");
            obj += &format!("f {p}/{p}/{p} {r}/{r}/{r} {t}/{t}/{t}\n");
        }
    }
    std::fs::write(dir.join("sheared.obj"), obj).unwrap();
    let s_ = scene(
        &scene_toml("obj = \"sheared.obj\"\nscale = 1.0"),
        &dir,
        "stretch_sheared",
    );
    let r = render("stretch_sheared", &s_, &[0]);
    let stretch = dump(&r.frames[0], "stretch");

    // The metric of p = A^-1 (uv - 0.5): the columns of A^-1.
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    let du = DVec2::new(a[1][1], -a[1][0]).length() / det;
    let dv = DVec2::new(-a[0][1], a[0][0]).length() / det;
    // One component alone (what a stretch from dFdx(p).x would give) is far from it.
    assert!((a[1][1] / det) / du < 0.9 && (-a[0][1] / det).abs() / dv < 0.2);
    let metric = triangle_metric(&s_.mesh.build().unwrap());
    for m in metric.iter().flatten() {
        // The OBJ's UVs are f32.
        assert!((m[0] / du - 1.0).abs() < 1e-5 && (m[1] / dv - 1.0).abs() < 1e-5);
    }
    let (worst, n) = worst_error(&stretch, &metric, |_, _| true);
    eprintln!(
        "stretch, sheared plane: analytic {:.4} / {:.4} texels/mm along U / V; worst relative \
         error over {n} texels {:.3e} / {:.3e}",
        N as f64 / du,
        N as f64 / dv,
        worst[0],
        worst[1]
    );
    assert!(n > 20_000, "only {n} texels covered");
    // f16 storage: lavapipe rounds towards zero (2.56827 is stored as 2.56641), so up to one ulp,
    // 2^-10 relative at worst (9.8e-4).
    for (axis, e) in ["U", "V"].iter().zip(worst) {
        assert!(e < 1e-3, "{axis}: {e}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn stretch_follows_the_metric_of_a_sphere() {
    let radius = 40.0f64;
    let text = scene_toml(&format!(
        "primitive = \"sphere\"\nradius = {radius}\nsegments = 96"
    ));
    let s = scene(&text, std::path::Path::new("."), "stretch_sphere");
    let r = render("stretch_sphere", &s, &[0]);
    let stretch = dump(&r.frames[0], "stretch");
    let mesh = s.mesh.build().unwrap();
    let metric = triangle_metric(&mesh);
    // Away from the poles (sin theta > 0.2) and the u seam (one texel each side).
    let theta = |y: usize| std::f64::consts::PI * (y as f64 + 0.5) / N as f64;
    let keep = |x: usize, y: usize| theta(y).sin() > 0.2 && (1..N as usize - 1).contains(&x);
    let (worst, n) = worst_error(&stretch, &metric, keep);
    // The facets against the sphere: |dp/du| = 2 pi R sin(theta), |dp/dv| = pi R, up to the
    // faceting error: a facet's metric is that of its corner ring, up to d(theta) / tan(theta)
    // across a ring (and 1 - sin(x)/x of a chord, x = half the step).
    let rings = (96 / 2) as f64;
    let dtheta = std::f64::consts::PI / rings;
    let (mut facet_worst, mut facet_bound) = ([0.0f64; 2], [0.0f64; 2]);
    for y in 0..N as usize {
        for x in 1..N as usize - 1 {
            let Some(m) = metric[y * N as usize + x] else {
                continue;
            };
            let t = theta(y);
            if t.sin() <= 0.2 {
                continue;
            }
            let smooth = [
                std::f64::consts::TAU * radius * t.sin(),
                std::f64::consts::PI * radius,
            ];
            let bound = [dtheta / t.tan().abs() + dtheta * dtheta, dtheta * dtheta];
            for k in 0..2 {
                let e = (m[k] / smooth[k] - 1.0).abs();
                facet_worst[k] = facet_worst[k].max(e);
                facet_bound[k] = facet_bound[k].max(bound[k]);
                assert!(
                    e <= bound[k],
                    "facet metric {k} at row {y}: {e} > {}",
                    bound[k]
                );
            }
        }
    }
    eprintln!(
        "stretch, sphere R = {radius} mm: worst relative error against the facets' metric over \
         {n} texels {:.3e} / {:.3e} (U / V); facets against the sphere {:.3e} / {:.3e} (bound \
         {:.3e} / {:.3e})",
        worst[0], worst[1], facet_worst[0], facet_worst[1], facet_bound[0], facet_bound[1]
    );
    assert!(n > 100_000, "only {n} texels compared");
    // Up to one f16 ulp, as above.
    for (axis, e) in ["U", "V"].iter().zip(worst) {
        assert!(e < 1e-3, "{axis}: {e}");
    }
}
