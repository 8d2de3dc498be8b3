//! Gutter dilation: fills the texels of a map that no UV triangle covers with the colours of the
//! islands next to them, so that bilinear filtering and mip levels near an island's border read
//! the island's colour instead of the map's (often black) background.
//!
//! Many maps leave black (or another background) between their UV islands. The final pass samples
//! the maps bilinearly and through their mip chains, so a point just inside an island's border
//! mixes in up to half a texel of gutter at level 0 and ever more at coarser levels: dark lines
//! along the seams. Painting tools "bleed" the islands outwards for this reason (the head scan's
//! maps are padded so, apart from a few black patches of its specular map); this module does
//! the same at load time, using the mesh's own UV triangles as the coverage mask:
//!
//! 1. Coverage: a texel is inside an island when its centre lies in (or on the edge of) a UV
//!    triangle (the rasterisation rule of texture-space passes, [`uv_coverage`]).
//! 2. Rings: [`DILATION_RINGS`] times, every uncovered texel next to covered ones (8-neighbourhood)
//!    takes their mean, and counts as covered for the next ring (iterative dilation: sharp colour
//!    continuation where bilinear and the first mip levels read). A texel already within
//!    [`PAINTED_TOLERANCE`] of that mean is a painted padding and keeps its value.
//! 3. Push-pull (Gortler et al., "The Lumigraph", SIGGRAPH 1996, section 3.2 "pull-push"): the
//!    remaining gutter takes the coverage-weighted mean of the coarsest 2^k x 2^k block around it
//!    that holds covered texels, so that no texel keeps the background and every mip level is a
//!    mean of island colours.
//!
//! Means are taken in linear values (sRGB maps are decoded first), as the GPU averages its mips.
//! Covered texels, and kept padding, are never written: they stay bit-for-bit as loaded.

use skin_io::Texture;

use crate::mesh::Mesh;

/// Rings of iterative dilation before the push-pull fill: bilinear filtering reads one texel past
/// the border, mip level k reads 2^k; four rings keep levels 0 to 2 continuous with the island.
pub const DILATION_RINGS: usize = 4;

/// A ring texel within this (linear, every channel) of its covered neighbours' mean is a gutter
/// already painted as the island's continuation (the head scan's maps are padded so: the colour
/// map continues the skin past its seams) and is kept; a background (black, grey, anything else)
/// differs by more and is replaced.
pub const PAINTED_TOLERANCE: f32 = 0.1;

/// One level of the push-pull pyramid: width, height, (weighted sum, weight) per texel.
type PyramidLevel = (usize, usize, Vec<([f32; 4], f32)>);

/// What [`dilate_gutters`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GutterStats {
    /// Texels inside UV triangles (left unchanged).
    pub covered: usize,
    /// Gutter texels of the rings already within [`PAINTED_TOLERANCE`] of their covered
    /// neighbours' mean (a painted continuation of the island, kept as they are).
    pub kept: usize,
    /// Texels filled by the rings of dilation.
    pub dilated: usize,
    /// Texels filled by push-pull.
    pub pushed: usize,
}

/// Which texels of a `width` x `height` map (top row first) have their centre inside one of the
/// mesh's UV triangles (edges included). UVs follow the OBJ convention (see [`crate::mesh`]): the
/// texel (x, y) has its centre at uv = ((x + 0.5) / width, 1 - (y + 0.5) / height).
pub fn uv_coverage(mesh: &Mesh, width: u32, height: u32) -> Vec<bool> {
    let (w, h) = (width as usize, height as usize);
    let mut covered = vec![false; w * h];
    let to_texels = |i: u32| {
        let [u, v] = mesh.uvs[i as usize];
        [u * width as f32, (1.0 - v) * height as f32]
    };
    for tri in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [to_texels(tri[0]), to_texels(tri[1]), to_texels(tri[2])];
        // Twice the signed area; the edge functions below are divided by it, so both windings
        // give barycentrics in [0, 1] inside.
        let area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        if area.abs() <= f32::EPSILON || !area.is_finite() {
            continue;
        }
        let lo = |k: usize| a[k].min(b[k]).min(c[k]);
        let hi = |k: usize| a[k].max(b[k]).max(c[k]);
        // Texel x's centre is x + 0.5: the range of x whose centre lies in [lo, hi].
        let range = |k: usize, n: usize| {
            let first = (lo(k) - 0.5).ceil().max(0.0) as usize;
            let last = ((hi(k) - 0.5).floor()).min(n as f32 - 1.0);
            (first, last)
        };
        let ((x0, x1), (y0, y1)) = (range(0, w), range(1, h));
        if x1 < 0.0 || y1 < 0.0 {
            continue;
        }
        // Edge tolerance: a centre on a shared edge is covered by both triangles.
        let eps = 1e-5;
        for y in y0..=y1 as usize {
            let py = y as f32 + 0.5;
            for x in x0..=x1 as usize {
                let px = x as f32 + 0.5;
                let edge = |p: [f32; 2], q: [f32; 2]| {
                    ((q[0] - p[0]) * (py - p[1]) - (q[1] - p[1]) * (px - p[0])) / area
                };
                if edge(b, c) >= -eps && edge(c, a) >= -eps && edge(a, b) >= -eps {
                    covered[y * w + x] = true;
                }
            }
        }
    }
    covered
}

/// Fills `texture`'s texels outside the mesh's UV triangles (module docs); texels inside are left
/// as they are. A mesh whose triangles cover no texel centre leaves the texture unchanged.
pub fn dilate_gutters(texture: &mut Texture, mesh: &Mesh) -> GutterStats {
    let (w, h) = (texture.width as usize, texture.height as usize);
    let mut covered = uv_coverage(mesh, texture.width, texture.height);
    let n_covered = covered.iter().filter(|c| **c).count();
    let mut stats = GutterStats {
        covered: n_covered,
        kept: 0,
        dilated: 0,
        pushed: 0,
    };
    if n_covered == 0 || n_covered == w * h {
        return stats;
    }
    let srgb = texture.srgb;
    let decode = |b: u8, c: usize| {
        if srgb && c < 3 {
            skin_io::srgb8_to_linear(b)
        } else {
            b as f32 / 255.0
        }
    };
    let encode = |v: f32, c: usize| {
        if srgb && c < 3 {
            skin_io::linear_to_srgb8(v)
        } else {
            (v.clamp(0.0, 1.0) * 255.0).round() as u8
        }
    };
    let mut linear: Vec<[f32; 4]> = texture
        .rgba8
        .chunks_exact(4)
        .map(|p| std::array::from_fn(|c| decode(p[c], c)))
        .collect();
    // Texels written back at the end: the rings' replaced texels and everything push-pull fills.
    let mut filled = vec![false; w * h];

    // Rings of iterative dilation.
    for _ in 0..DILATION_RINGS {
        let mut ring = Vec::new();
        for y in 0..h {
            for x in 0..w {
                if covered[y * w + x] {
                    continue;
                }
                let (mut sum, mut n) = ([0.0f32; 4], 0);
                for ny in y.saturating_sub(1)..=(y + 1).min(h - 1) {
                    for nx in x.saturating_sub(1)..=(x + 1).min(w - 1) {
                        if covered[ny * w + nx] {
                            let p = linear[ny * w + nx];
                            (0..4).for_each(|c| sum[c] += p[c]);
                            n += 1;
                        }
                    }
                }
                if n > 0 {
                    let mean = sum.map(|s| s / n as f32);
                    let own = linear[y * w + x];
                    // A gutter already painted as the island's continuation is kept.
                    let painted = (0..4).all(|c| (own[c] - mean[c]).abs() <= PAINTED_TOLERANCE);
                    ring.push((y * w + x, if painted { own } else { mean }, painted));
                }
            }
        }
        if ring.is_empty() {
            break;
        }
        for (i, value, painted) in ring {
            if painted {
                stats.kept += 1;
            } else {
                stats.dilated += 1;
                linear[i] = value;
                filled[i] = true;
            }
            covered[i] = true;
        }
    }

    // Push-pull for the rest: pull coverage-weighted sums up a pyramid of 2x2 blocks, then give
    // each uncovered texel the mean of its block at the finest level that has any coverage.
    let mut levels: Vec<PyramidLevel> = vec![(
        w,
        h,
        linear
            .iter()
            .zip(&covered)
            .map(|(p, c)| if *c { (*p, 1.0) } else { ([0.0; 4], 0.0) })
            .collect(),
    )];
    while levels.last().is_some_and(|(lw, lh, _)| *lw > 1 || *lh > 1) {
        let (lw, lh, fine) = levels.last().unwrap();
        let (cw, ch) = (lw.div_ceil(2), lh.div_ceil(2));
        let mut coarse = vec![([0.0f32; 4], 0.0f32); cw * ch];
        for y in 0..*lh {
            for x in 0..*lw {
                let (p, wgt) = fine[y * lw + x];
                let o = &mut coarse[(y / 2) * cw + x / 2];
                (0..4).for_each(|c| o.0[c] += p[c]);
                o.1 += wgt;
            }
        }
        levels.push((cw, ch, coarse));
    }
    for i in 0..w * h {
        if covered[i] {
            continue;
        }
        let (x, y) = (i % w, i / w);
        let fill = levels
            .iter()
            .enumerate()
            .skip(1)
            .find_map(|(k, (lw, _, l))| {
                let (sum, wgt) = l[(y >> k) * lw + (x >> k)];
                (wgt > 0.0).then(|| sum.map(|s| s / wgt))
            });
        if let Some(value) = fill {
            linear[i] = value;
            filled[i] = true;
            stats.pushed += 1;
        }
    }

    for ((p, out), _) in linear
        .iter()
        .zip(texture.rgba8.chunks_exact_mut(4))
        .zip(&filled)
        .filter(|(_, f)| **f)
    {
        for (c, o) in out.iter_mut().enumerate() {
            *o = encode(p[c], c);
        }
    }
    stats
}
