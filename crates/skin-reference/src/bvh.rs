//! A bounding volume hierarchy over the mesh's triangles for exact ray casts: closest hit (camera
//! rays) and any hit (shadow rays).
//!
//! Built top-down with the surface area heuristic over 12 centroid bins per axis (Wald 2007, "On fast
//! construction of SAH-based bounding volume hierarchies"), leaves of at most 4 triangles, nodes in
//! depth-first order (left child next to its parent). Triangles are tested with Möller & Trumbore
//! 1997. Hand-written rather than the `bvh` crate: that crate pulls in nalgebra and its traversal
//! yields candidate shapes without their distance, so a closest-hit query could not stop early.

use glam::Vec3;

/// Largest number of triangles in a leaf.
const LEAF_SIZE: usize = 4;
/// Centroid bins per axis for the SAH split.
const BINS: usize = 12;

#[derive(Debug, Clone, Copy)]
struct Aabb {
    min: Vec3,
    max: Vec3,
}

impl Aabb {
    const EMPTY: Aabb = Aabb {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };
    fn grow(&mut self, p: Vec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }
    fn merge(&mut self, b: &Aabb) {
        self.min = self.min.min(b.min);
        self.max = self.max.max(b.max);
    }
    fn half_area(&self) -> f32 {
        let d = (self.max - self.min).max(Vec3::ZERO);
        d.x * d.y + d.y * d.z + d.z * d.x
    }
    /// Entry distance of the ray into the box, if it enters before `t_max`.
    #[inline]
    fn entry(&self, origin: Vec3, inv_dir: Vec3, t_max: f32) -> Option<f32> {
        let t0 = (self.min - origin) * inv_dir;
        let t1 = (self.max - origin) * inv_dir;
        let near = t0.min(t1).max_element().max(0.0);
        let far = t0.max(t1).min_element().min(t_max);
        (near <= far).then_some(near)
    }
}

#[derive(Debug, Clone, Copy)]
struct Node {
    bounds: Aabb,
    /// Leaf: index of the first triangle in `order`; inner: index of the right child.
    index: u32,
    /// Triangles in the leaf; 0 for an inner node (its left child is the next node).
    count: u32,
}

/// A triangle prepared for Möller-Trumbore: v0 and the two edges.
#[derive(Debug, Clone, Copy)]
struct Prepared {
    v0: Vec3,
    e1: Vec3,
    e2: Vec3,
}

/// A ray's closest intersection: distance along the (unit or not) direction, the triangle, and the
/// barycentric coordinates of v1 and v2 (the point is v0 + b1 (v1 - v0) + b2 (v2 - v0)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    pub t: f32,
    pub triangle: u32,
    pub b1: f32,
    pub b2: f32,
}

/// The hierarchy. Triangle indices refer to the mesh's index buffer (triangle k = indices[3k..3k+3]).
pub struct Bvh {
    nodes: Vec<Node>,
    /// Mesh triangle index of each leaf slot.
    order: Vec<u32>,
    /// The triangles in leaf order.
    prepared: Vec<Prepared>,
}

impl Bvh {
    /// Builds the hierarchy over `indices.len() / 3` triangles.
    pub fn new(positions: &[[f32; 3]], indices: &[u32]) -> Bvh {
        let corners: Vec<[Vec3; 3]> = indices
            .chunks_exact(3)
            .map(|t| [0, 1, 2].map(|k| Vec3::from(positions[t[k] as usize])))
            .collect();
        let centroids: Vec<Vec3> = corners.iter().map(|c| (c[0] + c[1] + c[2]) / 3.0).collect();
        let boxes: Vec<Aabb> = corners
            .iter()
            .map(|c| {
                let mut b = Aabb::EMPTY;
                c.iter().for_each(|&p| b.grow(p));
                b
            })
            .collect();
        let mut order: Vec<u32> = (0..corners.len() as u32).collect();
        let mut nodes = Vec::with_capacity(2 * corners.len().max(1));
        build(&mut nodes, &mut order, 0, &boxes, &centroids);
        let prepared = order
            .iter()
            .map(|&t| {
                let [a, b, c] = corners[t as usize];
                Prepared {
                    v0: a,
                    e1: b - a,
                    e2: c - a,
                }
            })
            .collect();
        Bvh {
            nodes,
            order,
            prepared,
        }
    }

    /// The closest triangle the ray `origin + t dir`, 0 < t < t_max, hits.
    pub fn closest_hit(&self, origin: Vec3, dir: Vec3, t_max: f32) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        let mut t_best = t_max;
        self.traverse(origin, dir, t_max, |slot, t_limit| {
            if let Some((t, b1, b2)) = intersect(&self.prepared[slot], origin, dir, t_limit) {
                t_best = t;
                best = Some(Hit {
                    t,
                    triangle: self.order[slot],
                    b1,
                    b2,
                });
            }
            (t_best, false)
        });
        best
    }

    /// Whether any triangle lies on the ray `origin + t dir`, 0 < t < t_max.
    pub fn occluded(&self, origin: Vec3, dir: Vec3, t_max: f32) -> bool {
        let mut hit = false;
        self.traverse(origin, dir, t_max, |slot, _| {
            hit = intersect(&self.prepared[slot], origin, dir, t_max).is_some();
            (t_max, hit)
        });
        hit
    }

    /// Visits the leaf triangles whose boxes the ray enters before the current limit (at first
    /// `t_max`), nearer child first. `visit(slot, t_limit)` returns the new limit and whether to stop.
    fn traverse(
        &self,
        origin: Vec3,
        dir: Vec3,
        t_max: f32,
        mut visit: impl FnMut(usize, f32) -> (f32, bool),
    ) {
        if self.nodes.is_empty() {
            return;
        }
        // A zero component gives a huge finite inverse, not infinity: 0 * inf would be NaN for a ray
        // running exactly along a box face, and NaN slabs reject the box.
        let inv_dir = Vec3::from_array(dir.to_array().map(|d| {
            if d.abs() < 1e-30 {
                1e30f32.copysign(d)
            } else {
                1.0 / d
            }
        }));
        let mut t_limit = t_max;
        let mut stack = [0u32; 64];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            if node.bounds.entry(origin, inv_dir, t_limit).is_none() {
                continue;
            }
            if node.count > 0 {
                let first = node.index as usize;
                for slot in first..first + node.count as usize {
                    let (limit, stop) = visit(slot, t_limit);
                    t_limit = limit;
                    if stop {
                        return;
                    }
                }
                continue;
            }
            let (left, right) = (stack[top] + 1, node.index);
            let tl = self.nodes[left as usize]
                .bounds
                .entry(origin, inv_dir, t_limit);
            let tr = self.nodes[right as usize]
                .bounds
                .entry(origin, inv_dir, t_limit);
            // Push the farther child first so the nearer one is visited next.
            let (first, second) = match (tl, tr) {
                (Some(a), Some(b)) if b < a => (Some(right), Some(left)),
                (Some(_), Some(_)) => (Some(left), Some(right)),
                (Some(_), None) => (Some(left), None),
                (None, Some(_)) => (Some(right), None),
                (None, None) => (None, None),
            };
            for child in [second, first].into_iter().flatten() {
                stack[top] = child;
                top += 1;
            }
        }
    }
}

/// Builds the subtree over `order[..]` (offset `first` into the full order) and returns its index.
fn build(
    nodes: &mut Vec<Node>,
    order: &mut [u32],
    first: usize,
    boxes: &[Aabb],
    centroids: &[Vec3],
) -> usize {
    let mut bounds = Aabb::EMPTY;
    let mut centre_bounds = Aabb::EMPTY;
    for &t in order.iter() {
        bounds.merge(&boxes[t as usize]);
        centre_bounds.grow(centroids[t as usize]);
    }
    let me = nodes.len();
    nodes.push(Node {
        bounds,
        index: first as u32,
        count: order.len() as u32,
    });
    if order.len() <= LEAF_SIZE {
        return me;
    }
    let Some(split) = sah_split(order, boxes, centroids, &centre_bounds) else {
        return me;
    };
    let (left, right) = order.split_at_mut(split);
    build(nodes, left, first, boxes, centroids);
    let right_index = build(nodes, right, first + split, boxes, centroids);
    nodes[me].index = right_index as u32;
    nodes[me].count = 0;
    me
}

/// Partitions `order` at the cheapest of the binned SAH planes; `None` when a leaf is cheaper or all
/// centroids coincide. Returns the size of the left part.
fn sah_split(
    order: &mut [u32],
    boxes: &[Aabb],
    centroids: &[Vec3],
    centre_bounds: &Aabb,
) -> Option<usize> {
    let extent = centre_bounds.max - centre_bounds.min;
    let bin_of = |axis: usize, c: Vec3| {
        let f = (c[axis] - centre_bounds.min[axis]) / extent[axis];
        ((f * BINS as f32) as usize).min(BINS - 1)
    };
    let mut best: Option<(f32, usize, usize)> = None; // (cost, axis, bins on the left)
    for axis in 0..3 {
        if extent[axis] <= 0.0 {
            continue;
        }
        let mut bin_boxes = [Aabb::EMPTY; BINS];
        let mut bin_counts = [0usize; BINS];
        for &t in order.iter() {
            let b = bin_of(axis, centroids[t as usize]);
            bin_boxes[b].merge(&boxes[t as usize]);
            bin_counts[b] += 1;
        }
        // Sweep from the right to get the right-hand areas, then from the left.
        let mut right_area = [0.0f32; BINS];
        let mut right_count = [0usize; BINS];
        let (mut acc, mut n) = (Aabb::EMPTY, 0);
        for b in (1..BINS).rev() {
            acc.merge(&bin_boxes[b]);
            n += bin_counts[b];
            right_area[b] = acc.half_area();
            right_count[b] = n;
        }
        let (mut acc, mut n) = (Aabb::EMPTY, 0);
        for b in 0..BINS - 1 {
            acc.merge(&bin_boxes[b]);
            n += bin_counts[b];
            if n == 0 || right_count[b + 1] == 0 {
                continue;
            }
            let cost = acc.half_area() * n as f32 + right_area[b + 1] * right_count[b + 1] as f32;
            if best.is_none_or(|(c, ..)| cost < c) {
                best = Some((cost, axis, b + 1));
            }
        }
    }
    let (cost, axis, left_bins) = best?;
    let mut all = Aabb::EMPTY;
    order.iter().for_each(|&t| all.merge(&boxes[t as usize]));
    // Leaf cost: intersecting every triangle; a split costs one more box test on each side (~1).
    if order.len() <= 2 * LEAF_SIZE && cost >= all.half_area() * order.len() as f32 {
        return None;
    }
    let mut split = 0;
    for i in 0..order.len() {
        if bin_of(axis, centroids[order[i] as usize]) < left_bins {
            order.swap(i, split);
            split += 1;
        }
    }
    (split > 0 && split < order.len()).then_some(split)
}

/// Barycentric slack of the triangle test, so a ray through a shared edge or vertex hits at least
/// one of the triangles there (plain Möller-Trumbore can miss all of them to rounding).
const EDGE_SLACK: f32 = 1e-6;

/// Möller-Trumbore: `(t, b1, b2)` when the ray hits the triangle at 0 < t < t_max (b1, b2 clamped
/// into the triangle).
#[inline]
fn intersect(tri: &Prepared, origin: Vec3, dir: Vec3, t_max: f32) -> Option<(f32, f32, f32)> {
    let p = dir.cross(tri.e2);
    let det = tri.e1.dot(p);
    if det.abs() < 1e-20 {
        return None;
    }
    let inv = 1.0 / det;
    let s = origin - tri.v0;
    let b1 = s.dot(p) * inv;
    if !(-EDGE_SLACK..=1.0 + EDGE_SLACK).contains(&b1) {
        return None;
    }
    let q = s.cross(tri.e1);
    let b2 = dir.dot(q) * inv;
    if b2 < -EDGE_SLACK || b1 + b2 > 1.0 + EDGE_SLACK {
        return None;
    }
    let t = tri.e2.dot(q) * inv;
    if !(t > 0.0 && t < t_max) {
        return None;
    }
    let (b1, b2) = (b1.clamp(0.0, 1.0), b2.clamp(0.0, 1.0));
    let excess = (b1 + b2 - 1.0).max(0.0);
    Some((t, b1 - 0.5 * excess, b2 - 0.5 * excess))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Every closest hit and occlusion answer equals a loop over all triangles, for random rays
    /// through a random triangle soup and through a closed sphere.
    #[test]
    fn matches_brute_force() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        let mut positions = Vec::new();
        let mut indices = Vec::new();
        for t in 0..500u32 {
            let c = Vec3::new(rng.gen(), rng.gen(), rng.gen()) * 10.0;
            for _ in 0..3 {
                let p = c + Vec3::new(rng.gen(), rng.gen(), rng.gen()) - Vec3::splat(0.5);
                positions.push(p.to_array());
            }
            indices.extend([3 * t, 3 * t + 1, 3 * t + 2]);
        }
        let sphere = skin_render::Mesh::sphere(3.0, 24, 12).unwrap();
        let base = positions.len() as u32;
        positions.extend(
            sphere
                .positions
                .iter()
                .map(|p| [p[0] + 5.0, p[1] + 5.0, p[2] + 5.0]),
        );
        indices.extend(sphere.indices.iter().map(|i| i + base));
        let bvh = Bvh::new(&positions, &indices);
        let prepared: Vec<Prepared> = indices
            .chunks_exact(3)
            .map(|t| {
                let [a, b, c] = [0, 1, 2].map(|k| Vec3::from(positions[t[k] as usize]));
                Prepared {
                    v0: a,
                    e1: b - a,
                    e2: c - a,
                }
            })
            .collect();
        let (mut hits, mut occluded) = (0, 0);
        for _ in 0..2000 {
            let o = Vec3::new(rng.gen(), rng.gen(), rng.gen()) * 14.0 - Vec3::splat(2.0);
            let d = (Vec3::new(rng.gen(), rng.gen(), rng.gen()) - Vec3::splat(0.5)).normalize();
            let t_max = rng.gen_range(1.0..20.0);
            let brute = prepared
                .iter()
                .enumerate()
                .filter_map(|(k, p)| intersect(p, o, d, t_max).map(|h| (h.0, k)))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let got = bvh.closest_hit(o, d, t_max);
            assert_eq!(got.map(|h| h.t), brute.map(|b| b.0), "ray {o} {d}");
            assert_eq!(got.map(|h| h.triangle as usize), brute.map(|b| b.1));
            assert_eq!(bvh.occluded(o, d, t_max), brute.is_some());
            hits += brute.is_some() as u32;
            occluded += bvh.occluded(o, d, t_max) as u32;
        }
        assert!(hits > 200 && occluded == hits, "{hits} hits");
    }
}
