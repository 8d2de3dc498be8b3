//! Gutter dilation on a synthetic map: two UV islands of known colours (a red square made of two
//! triangles and a blue triangle, 3 texels apart) on a black background. Checked against numbers
//! known independently of the code: the coverage mask against the texel centres inside the
//! islands' analytic shapes, the covered texels bit-for-bit, and bilinear samples just inside every
//! border (and in coarser mip levels built by 2x2 means, as the GPU builds them) against the
//! island's own colour, which before dilation they miss by up to half the colour.

use skin_io::{linear_to_srgb8, srgb8_to_linear, Texture};
use skin_render::mesh::Mesh;
use skin_render::texture_gutter::{dilate_gutters, uv_coverage, DILATION_RINGS};

const SIZE: u32 = 64;
/// Island colours, sRGB codes.
const RED: [u8; 4] = [200, 60, 40, 255];
const BLUE: [u8; 4] = [30, 70, 210, 255];

/// The red square covers texel centres x, y in 8..24 (uv 0.125 to 0.375 in u, image rows 8..24);
/// the blue triangle has its right angle at the top left, texel centres with x in 27..50,
/// y in 8..31 and (x - 27) + (y - 8) <= 22 (legs 23.5 texels from texel-edge to texel-edge).
fn island(x: u32, y: u32) -> Option<[u8; 4]> {
    if (8..24).contains(&x) && (8..24).contains(&y) {
        Some(RED)
    } else if x >= 27 && y >= 8 && (x - 27) + (y - 8) <= 22 {
        Some(BLUE)
    } else {
        None
    }
}

/// Texel-space point (x, y) (top row first) to OBJ uv.
fn uv(x: f32, y: f32) -> [f32; 2] {
    [x / SIZE as f32, 1.0 - y / SIZE as f32]
}

fn mesh() -> Mesh {
    // Red square: texel-space corners at 8 and 24 (centres 8.5 .. 23.5 inside).
    // Blue triangle: corners at (27, 8), (50, 8) and (27, 31): the hypotenuse x + y = 58 passes
    // through the centres with (x - 27) + (y - 8) = 22 (on the edge: covered).
    let uvs = vec![
        uv(8.0, 8.0),
        uv(24.0, 8.0),
        uv(24.0, 24.0),
        uv(8.0, 24.0),
        uv(27.0, 8.0),
        uv(27.0, 31.0),
        uv(50.0, 8.0),
    ];
    let n = uvs.len();
    Mesh {
        positions: vec![[0.0; 3]; n],
        normals: vec![[0.0, 0.0, 1.0]; n],
        uvs,
        tangents: vec![[1.0, 0.0, 0.0, 1.0]; n],
        indices: vec![0, 1, 2, 0, 2, 3, 4, 5, 6],
    }
}

fn texture() -> Texture {
    let mut rgba8 = Vec::new();
    for y in 0..SIZE {
        for x in 0..SIZE {
            rgba8.extend(island(x, y).unwrap_or([0, 0, 0, 255]));
        }
    }
    Texture {
        width: SIZE,
        height: SIZE,
        rgba8,
        srgb: true,
    }
}

/// Linear values of a texture, top row first.
fn linear(t: &Texture) -> Vec<[f32; 4]> {
    t.rgba8
        .chunks_exact(4)
        .map(|p| {
            [0, 1, 2, 3].map(|c| {
                if c < 3 {
                    srgb8_to_linear(p[c])
                } else {
                    p[c] as f32 / 255.0
                }
            })
        })
        .collect()
}

/// A mip level: 2x2 means of the level below (what the GPU's blit chain computes).
fn halve(level: &[[f32; 4]], size: usize) -> Vec<[f32; 4]> {
    let half = size / 2;
    let mut out = vec![[0.0; 4]; half * half];
    for y in 0..half {
        for x in 0..half {
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let p = level[(2 * y + dy) * size + 2 * x + dx];
                (0..4).for_each(|c| out[y * half + x][c] += 0.25 * p[c]);
            }
        }
    }
    out
}

/// Bilinear sample, clamp to edge, at texel-space point (x, y) of a `size`-wide level.
fn bilinear(level: &[[f32; 4]], size: usize, x: f32, y: f32) -> [f32; 4] {
    let (fx, fy) = (x - 0.5, y - 0.5);
    let (x0, y0) = (fx.floor(), fy.floor());
    let (tx, ty) = (fx - x0, fy - y0);
    let at = |x: f32, y: f32| {
        let c = |v: f32| (v.max(0.0) as usize).min(size - 1);
        level[c(y) * size + c(x)]
    };
    let mut out = [0.0; 4];
    for (dx, dy, w) in [
        (0.0, 0.0, (1.0 - tx) * (1.0 - ty)),
        (1.0, 0.0, tx * (1.0 - ty)),
        (0.0, 1.0, (1.0 - tx) * ty),
        (1.0, 1.0, tx * ty),
    ] {
        let p = at(x0 + dx, y0 + dy);
        (0..4).for_each(|c| out[c] += w * p[c]);
    }
    out
}

/// A point a quarter texel inside an island's border (texel space, level 0), the island's colour,
/// and whether it is within 4 texels of the 3-texel gap between the islands (x 24 to 26, rows
/// 8 to 23), where a 4 x 4 block (mip 2) can hold both.
struct BorderPoint {
    at: [f32; 2],
    colour: [u8; 4],
    facing: bool,
}

fn border_points() -> Vec<BorderPoint> {
    let mut points = Vec::new();
    let mut push = |at: [f32; 2], colour| {
        let facing = (20.0..31.0).contains(&at[0]) && at[1] < 28.0;
        points.push(BorderPoint { at, colour, facing })
    };
    for k in 0..=32 {
        let t = 8.25 + 15.5 * k as f32 / 32.0;
        for p in [[t, 8.25], [t, 23.75], [8.25, t], [23.75, t]] {
            push(p, RED);
        }
    }
    for k in 0..=40 {
        let s = k as f32 / 40.0;
        // Legs (top edge y = 8, left edge x = 27) and the hypotenuse x + y = 58, inset 0.25.
        push([27.5 + 22.0 * s, 8.25], BLUE);
        push([27.25, 8.5 + 22.0 * s], BLUE);
        let (x, y) = (27.5 + 22.0 * s, 30.5 - 22.0 * s);
        push([x - 0.18, y - 0.18], BLUE);
    }
    points
}

/// Largest |sample - island colour| over the border points at mip `level` (those facing the
/// other island only if `facing`), relative to the island colour's largest channel (linear).
fn worst_border_error(texture: &Texture, level: usize, facing: bool) -> f32 {
    let mut img = linear(texture);
    let mut size = SIZE as usize;
    for _ in 0..level {
        img = halve(&img, size);
        size /= 2;
    }
    let scale = 1.0 / (1u32 << level) as f32;
    let mut worst = 0.0f32;
    for BorderPoint {
        at: [x, y], colour, ..
    } in border_points().into_iter().filter(|p| facing || !p.facing)
    {
        let want = [0, 1, 2].map(|c| srgb8_to_linear(colour[c]));
        let got = bilinear(&img, size, x * scale, y * scale);
        let peak = want.iter().fold(0.0f32, |a, b| a.max(*b));
        for c in 0..3 {
            worst = worst.max((got[c] - want[c]).abs() / peak);
        }
    }
    worst
}

#[test]
fn coverage_is_the_texel_centres_inside_the_uv_triangles() {
    let covered = uv_coverage(&mesh(), SIZE, SIZE);
    for y in 0..SIZE {
        for x in 0..SIZE {
            assert_eq!(
                covered[(y * SIZE + x) as usize],
                island(x, y).is_some(),
                "texel ({x}, {y})"
            );
        }
    }
}

#[test]
fn dilation_keeps_island_texels_and_continues_their_colour_across_the_border() {
    let before = texture();
    let mut after = before.clone();
    let stats = dilate_gutters(&mut after, &mesh());
    let n_island = (0..SIZE * SIZE)
        .filter(|i| island(i % SIZE, i / SIZE).is_some())
        .count();
    assert_eq!(stats.covered, n_island);
    assert_eq!(
        stats.covered + stats.kept + stats.dilated + stats.pushed,
        (SIZE * SIZE) as usize,
        "every gutter texel is filled: {stats:?}"
    );
    assert!(
        stats.dilated > 0 && stats.pushed > 0 && stats.kept == 0,
        "{stats:?}"
    );

    // Island texels bit-for-bit.
    for i in 0..(SIZE * SIZE) as usize {
        if island(i as u32 % SIZE, i as u32 / SIZE).is_some() {
            assert_eq!(
                after.rgba8[4 * i..4 * i + 4],
                before.rgba8[4 * i..4 * i + 4],
                "texel {i}"
            );
        }
    }
    // No gutter texel keeps the black background.
    assert!(
        after.rgba8.chunks_exact(4).all(|p| p[..3] != [0, 0, 0]),
        "black texels left"
    );

    // Bilinear samples a quarter texel inside the borders, at level 0 and through the mips that
    // read the rings of dilation (level k reads 2^k texels past the border).
    for level in 0..=2 {
        let (b, a) = (
            worst_border_error(&before, level, false),
            worst_border_error(&after, level, false),
        );
        let a_facing = worst_border_error(&after, level, true);
        eprintln!(
            "mip {level}: worst |border sample - island colour| / colour: before {b:.4}, after \
             {a:.4} (with the borders facing the other island: {a_facing:.4})"
        );
        // The measurement sees the gutter: before dilation a border sample mixes in black
        // (level 0, a quarter texel inside: 1 - 0.75 * 0.75 = 0.44 of it at a corner).
        assert!(b > 0.4, "mip {level}: before {b}");
        // After, measured: 0 (1e-7, f32 arithmetic) at levels 0 and 1, whose bilinear taps
        // read only island texels and rings of the island's own colour (a mean of equal values);
        // 0.055 at level 2, where a 4 x 4 block at the blue triangle's left leg, 4 rows below
        // the red square's corner, takes in rings that met the red ones. Bounds: 1e-5 and about
        // 2x the measured. Near the 3-texel gap a 2^k block holds both islands whatever fills
        // the gutter (0.11 of the other colour at level 1, 0.34 at level 2): those points are
        // held to the island's colour at level 0 only.
        let bound = [1e-5, 1e-5, 0.12][level];
        assert!(a < bound, "mip {level}: after {a} (bound {bound})");
        if level == 0 {
            assert!(a_facing < bound, "mip 0, next to the gap: {a_facing}");
        }
    }
    assert_eq!(DILATION_RINGS, 4);
    // sRGB round trip of the island colours (what makes level 0 exact).
    for c in RED.iter().chain(&BLUE) {
        assert_eq!(linear_to_srgb8(srgb8_to_linear(*c)), *c);
    }
}

#[test]
fn a_mesh_that_covers_the_whole_map_leaves_it_unchanged() {
    // Two triangles over the full uv square: every texel centre is inside.
    let uvs = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    let m = Mesh {
        positions: vec![[0.0; 3]; 4],
        normals: vec![[0.0, 0.0, 1.0]; 4],
        uvs,
        tangents: vec![[1.0, 0.0, 0.0, 1.0]; 4],
        indices: vec![0, 1, 2, 0, 2, 3],
    };
    let before = texture();
    let mut after = before.clone();
    let stats = dilate_gutters(&mut after, &m);
    assert_eq!(stats.covered, (SIZE * SIZE) as usize);
    assert_eq!(after.rgba8, before.rgba8);
}

/// A gutter already painted as the island's continuation (here: two texels around the red square
/// in a slightly different red, black beyond) is kept bit-for-bit; the black beyond is filled.
#[test]
fn a_painted_padding_is_kept() {
    let padding = [210, 66, 44, 255];
    let padded = |x: u32, y: u32| (6..26).contains(&x) && (6..26).contains(&y);
    let mut before = texture();
    for y in 0..SIZE {
        for x in 0..SIZE {
            if island(x, y).is_none() && padded(x, y) && x < 25 {
                let i = 4 * (y * SIZE + x) as usize;
                before.rgba8[i..i + 4].copy_from_slice(&padding);
            }
        }
    }
    let mut after = before.clone();
    let stats = dilate_gutters(&mut after, &mesh());
    eprintln!("painted padding: {stats:?}");
    let mut kept = 0;
    for y in 0..SIZE {
        for x in 0..SIZE {
            let i = 4 * (y * SIZE + x) as usize;
            if island(x, y).is_none() && padded(x, y) && x < 25 {
                assert_eq!(after.rgba8[i..i + 4], padding, "padding texel ({x}, {y})");
                kept += 1;
            } else if island(x, y).is_none() {
                assert_ne!(
                    after.rgba8[i..i + 3],
                    [0, 0, 0],
                    "black texel ({x}, {y}) left"
                );
            }
        }
    }
    assert_eq!(stats.kept, kept, "{stats:?}");
}
