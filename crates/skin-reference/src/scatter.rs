//! The scattering sum M(x_o) = sum_i K(x_o, x_i) E_i A_i (W/mm^2) over the whole mesh, every
//! point within the profile's 99.9 % radius, with K the half-space profile R(|x_o - x_i|) at 3D
//! Euclidean distance, or, for a physical material and a point on the far side of a thin region,
//! the slab law T(rho; d) ([`crate::transmission`]).
//!
//! The profile is sharply peaked (d'Eon's narrowest Gaussian has sigma 0.08 mm), far below any
//! affordable uniform spacing, so the sum is adaptive in the spirit of Jensen & Buhler 2002's
//! hierarchy, refining instead of clustering: a point's sub-triangle is used as it is when its
//! size (longest edge) is at most `ratio` x its distance from x_o (distance of the centroid less
//! the sub-triangle's radius, a lower bound); otherwise it is split into 4 (edge midpoints),
//! recursively, until every piece satisfies size <= max(min_cell, ratio x distance), and each piece
//! contributes mean(K) E(c) A with E evaluated exactly at its centroid c (the full irradiance,
//! shadow rays included) and mean(K) over the piece by the edge-midpoint rule (exact for
//! quadratics; the precomputed points use it too). The pieces tile the surface exactly, so the sum converges to the integral
//! int K(x_o, x) E(x) dA(x) as spacing, ratio and min_cell shrink; nothing is assumed about E
//! (edges in albedo and shadow are resolved down to min_cell). `tests/convergence.rs` shows it
//! converging to the plain brute-force sum on a very fine uniform point set.

use glam::Vec3;

use crate::points::{Point, SurfacePoints};
use crate::profile::RadialProfile;
use crate::shading::{corners, Shading, Surface};
use crate::transmission::SlabTransmission;

/// How finely the sum resolves the surface near x_o (lengths in mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resolution {
    /// The precomputed sub-triangles' area is at most spacing^2 / 2.
    pub spacing: f32,
    /// A piece is used when its size is at most `ratio` x its distance from x_o.
    pub ratio: f32,
    /// Smallest piece.
    pub min_cell: f32,
}

impl Resolution {
    /// Spacing 0.25 mm / q, ratio 0.5 / q, min_cell = core radius / (4 q) (0.011 mm for d'Eon's
    /// table at q = 1): every length shrinks with the quality q.
    pub fn for_profile(profile: &RadialProfile, quality: f32) -> Resolution {
        let q = quality.max(1e-3);
        Resolution {
            spacing: 0.25 / q,
            ratio: 0.5 / q,
            min_cell: (profile.core_radius as f32 / (4.0 * q)).min(0.25 / q),
        }
    }

    /// Only the precomputed points, no refinement: the plain brute-force sum at `spacing`.
    pub fn uniform(spacing: f32) -> Resolution {
        Resolution {
            spacing,
            ratio: f32::INFINITY,
            min_cell: spacing,
        }
    }
}

/// Counts of one sum, for reports.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SumStats {
    /// Precomputed points used as they are.
    pub points: u64,
    /// Pieces evaluated on the fly (each one irradiance evaluation).
    pub refined_pieces: u64,
}

impl std::ops::AddAssign for SumStats {
    fn add_assign(&mut self, o: SumStats) {
        self.points += o.points;
        self.refined_pieces += o.refined_pieces;
    }
}

/// The surface point a sum is taken at: position and unit normal (the interpolated one, whose
/// tangent plane splits far-side pairs into depth and lateral offset).
#[derive(Debug, Clone, Copy)]
pub struct Receiver {
    pub position: Vec3,
    pub normal: Vec3,
}

/// The weight of one pair as a function of the emitting position (module docs).
#[derive(Clone, Copy)]
enum Kernel<'a> {
    /// R(|x_o - x|), the half-space profile at 3D distance.
    Reflect(&'a RadialProfile),
    /// T(rho; d) of the slab tangent to x_o: d = -(x - x_o) . n_o, rho the rest.
    Transmit(&'a SlabTransmission),
}

impl Kernel<'_> {
    #[inline]
    fn eval(&self, x: Vec3, o: &Receiver) -> [f32; 3] {
        match self {
            Kernel::Reflect(profile) => profile.eval(x.distance(o.position)),
            Kernel::Transmit(slab) => {
                let v = x - o.position;
                let d = (-v.dot(o.normal)).max(0.0);
                let rho = (v + d * o.normal).length();
                slab.eval(rho, d)
            }
        }
    }

    /// The mean over a triangle by the edge-midpoint rule (exact for quadratics): the mean at
    /// the three edge midpoints `mid`.
    #[inline]
    fn mean(&self, mid: [Vec3; 3], o: &Receiver) -> [f32; 3] {
        let k = mid.map(|m| self.eval(m, o));
        std::array::from_fn(|c| (k[0][c] + k[1][c] + k[2][c]) / 3.0)
    }
}

/// Whether x_i (with its triangle's normal n_i, `Surface::triangle_normal`) lies on the far side
/// of a thin region from x_o (crate::transmission's module docs): the normals point apart and each
/// point lies behind the other's tangent plane.
#[inline]
pub fn far_side(o: &Receiver, x_i: Vec3, n_i: Vec3) -> bool {
    let v = x_i - o.position;
    n_i.dot(o.normal) < 0.0 && v.dot(o.normal) < 0.0 && v.dot(n_i) > 0.0
}

/// The sum at the receiver; see the module docs. `transmission`: the material's slab law (None for
/// a table of Gaussians: every pair by R at 3D distance).
pub fn exitance(
    surface: &Surface,
    shading: &Shading,
    points: &SurfacePoints,
    profile: &RadialProfile,
    transmission: Option<&SlabTransmission>,
    res: &Resolution,
    o: &Receiver,
) -> (Vec3, SumStats) {
    let x_o = o.position;
    let r_max = profile.r_max as f32;
    let mut sum = [0.0f64; 3];
    let mut stats = SumStats::default();
    let mut add = |k: [f32; 3], power: Vec3| {
        sum[0] += (k[0] * power.x) as f64;
        sum[1] += (k[1] * power.y) as f64;
        sum[2] += (k[2] * power.z) as f64;
    };
    points.for_each_near(x_o, r_max + points.max_radius, |p: &Point| {
        let d = p.position.distance(x_o);
        let lower = d - p.radius;
        if lower >= r_max {
            return;
        }
        let kernel = match transmission {
            Some(slab)
                if far_side(
                    o,
                    p.position,
                    surface.triangle_normal[p.cell.triangle as usize],
                ) =>
            {
                Kernel::Transmit(slab)
            }
            _ => Kernel::Reflect(profile),
        };
        if p.size <= res.min_cell || p.size <= res.ratio * lower {
            stats.points += 1;
            let [m01, m12] = p.midpoints;
            let m20 = 3.0 * p.position - m01 - m12;
            add(kernel.mean([m01, m12, m20], o), p.power);
            return;
        }
        let [a, b, c] = corners(&surface.mesh, p.cell.triangle);
        let to_world = |[u, v]: [f32; 2]| a + (b - a) * u + (c - a) * v;
        refine(
            &mut |bary, world, area| {
                let mid = [(0, 1), (1, 2), (2, 0)].map(|(i, j)| 0.5 * (world[i] + world[j]));
                let k_mean = kernel.mean(mid, o);
                if k_mean == [0.0; 3] {
                    return;
                }
                let (b1, b2) = (
                    (bary[0][0] + bary[1][0] + bary[2][0]) / 3.0,
                    (bary[0][1] + bary[1][1] + bary[2][1]) / 3.0,
                );
                let q = surface.point(p.cell.triangle, b1, b2);
                stats.refined_pieces += 1;
                add(k_mean, shading.irradiance(surface, &q) * area);
            },
            p.cell.barycentric_corners(),
            &to_world,
            x_o,
            res,
            r_max,
        );
    });
    (
        Vec3::new(sum[0] as f32, sum[1] as f32, sum[2] as f32),
        stats,
    )
}

/// Splits the sub-triangle with barycentric corners `bary` until each piece satisfies
/// size <= max(min_cell, ratio x distance) and hands the leaves to `leaf(bary, world, area)`.
fn refine(
    leaf: &mut dyn FnMut([[f32; 2]; 3], [Vec3; 3], f32),
    bary: [[f32; 2]; 3],
    to_world: &dyn Fn([f32; 2]) -> Vec3,
    x_o: Vec3,
    res: &Resolution,
    r_max: f32,
) {
    let world = bary.map(to_world);
    let centre = (world[0] + world[1] + world[2]) / 3.0;
    let radius = world.iter().map(|w| w.distance(centre)).fold(0.0, f32::max);
    let lower = centre.distance(x_o) - radius;
    if lower >= r_max {
        return;
    }
    let size = (world[1] - world[0])
        .length()
        .max((world[2] - world[1]).length())
        .max((world[0] - world[2]).length());
    if size <= res.min_cell || size <= res.ratio * lower {
        let area = 0.5 * (world[1] - world[0]).cross(world[2] - world[0]).length();
        leaf(bary, world, area);
        return;
    }
    let mid = |p: [f32; 2], q: [f32; 2]| [0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1])];
    let [p0, p1, p2] = bary;
    let (m01, m12, m20) = (mid(p0, p1), mid(p1, p2), mid(p2, p0));
    for piece in [
        [p0, m01, m20],
        [m01, p1, m12],
        [m20, m12, p2],
        [m01, m12, m20],
    ] {
        refine(leaf, piece, to_world, x_o, res, r_max);
    }
}
