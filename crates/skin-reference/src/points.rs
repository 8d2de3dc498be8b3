//! The mesh surface as points with areas: every triangle is split uniformly into n^2 sub-triangles
//! (n = ceil(sqrt(2 area) / spacing), so each has an area of at most spacing^2 / 2, like a right
//! triangle with legs of the spacing), each a point at its centroid with its exact area and the
//! irradiance there, E_i A_i (W), and its edge midpoints. The sub-triangles tile the mesh exactly, so the areas sum to the
//! surface area. A uniform grid over the points answers "every point within r of x".

use glam::Vec3;
use rayon::prelude::*;

use crate::shading::{corners, Shading, Surface};

/// One sub-triangle of a mesh triangle: (i, j) on the n x n barycentric lattice, upward or downward.
/// Its corners in (b1, b2) are (i, j), (i + 1, j), (i, j + 1) for an upward one and (i + 1, j),
/// (i, j + 1), (i + 1, j + 1) for a downward one, all divided by n.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Cell {
    pub triangle: u32,
    pub n: u16,
    pub i: u16,
    pub j: u16,
    pub up: bool,
}

impl Cell {
    /// The corners' barycentric (b1, b2).
    pub fn barycentric_corners(&self) -> [[f32; 2]; 3] {
        let s = 1.0 / self.n as f32;
        let (i, j) = (self.i as f32, self.j as f32);
        if self.up {
            [
                [i * s, j * s],
                [(i + 1.0) * s, j * s],
                [i * s, (j + 1.0) * s],
            ]
        } else {
            [
                [(i + 1.0) * s, j * s],
                [i * s, (j + 1.0) * s],
                [(i + 1.0) * s, (j + 1.0) * s],
            ]
        }
    }

    /// Every cell of triangle `t` split `n` ways.
    fn all(t: u32, n: u16) -> impl Iterator<Item = Cell> {
        (0..n).flat_map(move |j| {
            (0..n - j).flat_map(move |i| {
                let up = Cell {
                    triangle: t,
                    n,
                    i,
                    j,
                    up: true,
                };
                let down = (i + j + 1 < n).then_some(Cell { up: false, ..up });
                std::iter::once(up).chain(down)
            })
        })
    }
}

/// One surface point.
#[derive(Debug, Clone, Copy)]
pub struct Point {
    pub position: Vec3,
    /// E_i A_i, W per channel.
    pub power: Vec3,
    /// Largest distance from the centroid to a corner, mm.
    pub radius: f32,
    /// Longest edge, mm.
    pub size: f32,
    /// Midpoints of edges 01 and 12 (the third is 3 x position - both: the midpoints' centroid is
    /// the triangle's), for the edge-midpoint rule.
    pub midpoints: [Vec3; 2],
    pub cell: Cell,
}

// 68 bytes a point (the memory figure in the README).
const _: () = assert!(std::mem::size_of::<Point>() == 68);

/// The point set and its grid.
pub struct SurfacePoints {
    /// Each sub-triangle's area is at most spacing^2 / 2, mm.
    pub spacing: f32,
    /// Points in grid order.
    pub points: Vec<Point>,
    /// The largest point radius (centroid to corner), mm.
    pub max_radius: f32,
    pub surface_area: f64,
    grid: Grid,
}

impl SurfacePoints {
    /// Splits every triangle (or those `keep` marks) and evaluates the irradiance at each centroid,
    /// in parallel over triangles; `tick(triangles_done)` reports progress.
    pub fn new(
        surface: &Surface,
        shading: &Shading,
        spacing: f32,
        grid_cell: f32,
        keep: Option<&[bool]>,
        tick: &(dyn Fn(u64) + Sync),
    ) -> SurfacePoints {
        let mesh = &surface.mesh;
        let triangles: Vec<u32> = (0..mesh.triangle_count() as u32)
            .filter(|&t| keep.is_none_or(|k| k[t as usize]))
            .collect();
        let points: Vec<Point> = triangles
            .into_par_iter()
            .with_min_len(64)
            .flat_map_iter(|t| {
                let [a, b, c] = corners(mesh, t);
                let longest = (b - a).length().max((c - b).length()).max((a - c).length());
                let n = (((2.0 * surface.triangle_area[t as usize]).sqrt() / spacing).ceil()
                    as u16)
                    .clamp(1, 1 << 14);
                let area = surface.triangle_area[t as usize] / (n as f32 * n as f32);
                tick(1);
                Cell::all(t, n).map(move |cell| {
                    let bc = cell.barycentric_corners();
                    let (b1, b2) = (
                        (bc[0][0] + bc[1][0] + bc[2][0]) / 3.0,
                        (bc[0][1] + bc[1][1] + bc[2][1]) / 3.0,
                    );
                    let p = surface.point(t, b1, b2);
                    let world = bc.map(|[u, v]| a + (b - a) * u + (c - a) * v);
                    let radius = world
                        .iter()
                        .map(|w| w.distance(p.position))
                        .fold(0.0, f32::max);
                    Point {
                        position: p.position,
                        power: shading.irradiance(surface, &p) * area,
                        radius,
                        size: longest / n as f32,
                        midpoints: [0.5 * (world[0] + world[1]), 0.5 * (world[1] + world[2])],
                        cell,
                    }
                })
            })
            .collect();
        let surface_area = surface.triangle_area.iter().map(|&a| a as f64).sum();
        let max_radius = points.iter().map(|p| p.radius).fold(0.0, f32::max);
        let (grid, points) = Grid::new(points, grid_cell);
        SurfacePoints {
            spacing,
            points,
            max_radius,
            surface_area,
            grid,
        }
    }

    /// Calls `f` for every point whose centroid lies within `r` of `x` (and maybe a few more: the
    /// caller tests the distance).
    #[inline]
    pub fn for_each_near(&self, x: Vec3, r: f32, mut f: impl FnMut(&Point)) {
        self.grid.for_each_cell(x, r, |range| {
            self.points[range].iter().for_each(&mut f);
        });
    }
}

/// A uniform grid over the points, which are sorted by cell (counting sort).
struct Grid {
    origin: Vec3,
    cell: f32,
    dims: [u32; 3],
    /// Points of cell k: `start[k]..start[k + 1]`.
    start: Vec<u32>,
}

impl Grid {
    /// At most this many cells; the cell size grows to stay under it.
    const MAX_CELLS: f64 = 4.0e6;

    fn new(mut points: Vec<Point>, cell: f32) -> (Grid, Vec<Point>) {
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for p in &points {
            lo = lo.min(p.position);
            hi = hi.max(p.position);
        }
        if points.is_empty() {
            (lo, hi) = (Vec3::ZERO, Vec3::ZERO);
        }
        let extent = (hi - lo).max(Vec3::splat(1e-3));
        let mut cell = cell.max(1e-3);
        while (extent / cell)
            .ceil()
            .to_array()
            .iter()
            .map(|&d| d as f64 + 1.0)
            .product::<f64>()
            > Self::MAX_CELLS
        {
            cell *= 1.25;
        }
        let dims = ((extent / cell).floor() + Vec3::ONE)
            .to_array()
            .map(|d| d as u32);
        let mut grid = Grid {
            origin: lo,
            cell,
            dims,
            start: vec![0; (dims[0] * dims[1] * dims[2] + 1) as usize],
        };
        points.sort_unstable_by_key(|p| grid.key(grid.coords(p.position)));
        for p in &points {
            let k = grid.key(grid.coords(p.position)) as usize;
            grid.start[k + 1] += 1;
        }
        for k in 1..grid.start.len() {
            grid.start[k] += grid.start[k - 1];
        }
        (grid, points)
    }

    #[inline]
    fn coords(&self, p: Vec3) -> [u32; 3] {
        let c = ((p - self.origin) / self.cell).floor();
        [0, 1, 2].map(|a| (c[a].max(0.0) as u32).min(self.dims[a] - 1))
    }

    #[inline]
    fn key(&self, c: [u32; 3]) -> u32 {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    /// The point ranges of every cell the cube of half-size `r` around `x` touches.
    #[inline]
    fn for_each_cell(&self, x: Vec3, r: f32, mut f: impl FnMut(std::ops::Range<usize>)) {
        let (lo, hi) = (
            self.coords(x - Vec3::splat(r)),
            self.coords(x + Vec3::splat(r)),
        );
        for z in lo[2]..=hi[2] {
            for y in lo[1]..=hi[1] {
                let row = self.key([0, y, z]) as usize;
                let (a, b) = (row + lo[0] as usize, row + hi[0] as usize + 1);
                let range = self.start[a] as usize..self.start[b] as usize;
                if !range.is_empty() {
                    f(range);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cells of a triangle tile it: n^2 of them, equal areas, centroids inside.
    #[test]
    fn cells_tile_the_triangle() {
        for n in [1u16, 2, 5] {
            let cells: Vec<Cell> = Cell::all(0, n).collect();
            assert_eq!(cells.len(), n as usize * n as usize);
            for c in &cells {
                let [p, q, r] = c.barycentric_corners();
                let area =
                    0.5 * ((q[0] - p[0]) * (r[1] - p[1]) - (r[0] - p[0]) * (q[1] - p[1])).abs();
                assert!((area - 0.5 / (n as f32 * n as f32)).abs() < 1e-6);
                let (u, v) = ((p[0] + q[0] + r[0]) / 3.0, (p[1] + q[1] + r[1]) / 3.0);
                assert!(u > 0.0 && v > 0.0 && u + v < 1.0);
            }
        }
    }
}
