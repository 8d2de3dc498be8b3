//! Numbers that the GLSL and the Rust side both use, defined once here. `compile.rs` hands them to
//! glslang as macro definitions ([`glsl_defines`]), for the build and for runtime recompiles
//! alike, so the shaders never carry a copy that could drift from the Rust one. `build.rs`
//! includes this file too (`#[path]`).

/// GPU Gems 3 ch. 14's seven-tap Gaussian of unit standard deviation (REFERENCE.md s. 2): the
/// weights of the taps at 0, +-1, +-2 and +-3 steps (they sum to 1.001). GLSL: `SEVEN_TAP_WEIGHTS`.
pub const SEVEN_TAP_WEIGHTS: [f32; 4] = [0.383, 0.242, 0.061, 0.006];

/// `blur.comp` / `blur_chain.comp` flag: tap spacing from the stretch map (else
/// `texels_per_mm` everywhere). GLSL: `BLUR_USE_STRETCH`.
pub const BLUR_USE_STRETCH: u32 = 1;
/// Flag: coverage-aware taps (drop taps outside the UV islands, alpha = 0). GLSL: `BLUR_COVERAGE`.
pub const BLUR_COVERAGE: u32 = 2;
/// Flag: the input is sharp (the unblurred irradiance): no tap more than a texel from the next.
/// GLSL: `BLUR_DENSE`.
pub const BLUR_DENSE: u32 = 4;

/// Which kernels a blur pipeline may need: its `constant_id = 0`, `BLUR_KERNELS`
/// (`blur_pass.glsl`, which says what each compiles out). GLSL: `BLUR_KERNELS_ALL`, `_DENSE`,
/// `_FIXED`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BlurKernels {
    /// Every kernel, the wide dense one included (a first step whose sigma may pass
    /// `BLUR_MAX_DENSE_TAPS` / 3.5 texels).
    All = 0,
    /// The dense kernels up to `BLUR_MAX_DENSE_TAPS` taps a side, not the wide one.
    Dense = 1,
    /// No dense kernel (`BLUR_DENSE` unset): the fine and seven-tap kernels in a loop of fixed
    /// length.
    Fixed = 2,
}

impl BlurKernels {
    /// The pipeline's specialization constants (`constant_id = 0`).
    pub fn constants(self) -> [u32; 1] {
        [self as u32]
    }
}

/// Most taps on either side of the centre in the dense kernel. GLSL: `BLUR_MAX_DENSE_TAPS`.
pub const BLUR_MAX_DENSE_TAPS: u32 = 24;

/// `blur_chain_tiled.comp`: output texels per workgroup, consecutive along the pass's direction
/// (`blur_tiled.glsl`). GLSL: `BLUR_TILE`.
pub const BLUR_TILE: u32 = 128;
/// `blur_chain_tiled.comp`: input texels the workgroup's shared tile holds, its core (BLUR_TILE, or
/// 2 BLUR_TILE where the pass halves the resolution) and the aprons either side: 436 texels each at
/// full resolution, 372 when halving. At 16 bytes a texel (both textures' channels as halves) the
/// tile is 16000 bytes, within the 16 KiB of workgroup memory every Vulkan device has. A tap
/// reaches at most 3.5 sigma texels (the dense kernel; the seven taps 3 h = 2.9 sigma), so at 1024²
/// d'Eon's widest step (sigma = sqrt(7.41 - 1.99) mm) stays in the tile wherever the stretch along
/// the direction is below 436 / 2.9 / 2.33 = 65 texels per mm; beyond, the tap falls back to the
/// sampler. GLSL: `BLUR_TILE_TEXELS`.
pub const BLUR_TILE_TEXELS: u32 = 1000;

/// `gutter_tiles.comp` / `dilate.comp` (seams): side of the tiles the gutter is listed in and
/// dilated by, one workgroup each (`include/gutter.glsl`). GLSL: `GUTTER_TILE`.
pub const GUTTER_TILE: u32 = 8;
/// The dilation's reach in texels: an empty texel takes the mean of the covered ones in its
/// (2 GUTTER_APRON + 1)² window, so a tile's window is its own texels and this apron around them.
/// GLSL: `GUTTER_APRON`.
pub const GUTTER_APRON: u32 = 2;
/// Side of a listed tile's window: the tile and the apron either side (12).
pub const GUTTER_WINDOW: u32 = GUTTER_TILE + 2 * GUTTER_APRON;
/// `gutter_tiles.comp` / `dilate.comp` (seams): words (u32) before the tile list in the gutter
/// tiles buffer, the `VkDispatchIndirectCommand` dilate runs by (x = listed tiles, y = z = 1) and
/// one word of padding. GLSL: `GUTTER_HEADER_WORDS`.
pub const GUTTER_HEADER_WORDS: u32 = 4;
/// Words per listed tile: its position (x | y << 16, in tiles) and the coverage of its window
/// (clamped at the edges) as one bit per texel, bit i of word 1 + i / 32 for window texel
/// i = GUTTER_WINDOW y + x: 1 + 144 / 32 rounded up = 6. GLSL: `GUTTER_ENTRY_WORDS`.
pub const GUTTER_ENTRY_WORDS: u32 = 1 + (GUTTER_WINDOW * GUTTER_WINDOW).div_ceil(32);

/// The thickness scale of the thin-region table's axis, t = d / (d + d0) (mm): texels crowd
/// below it (`skin_render::transmission`). GLSL: `TRANSMISSION_D0_MM`.
pub const TRANSMISSION_D0_MM: f32 = 4.0;

/// Pieces of the seven-tap step table per phase (`SEVEN_STEP_PIECES` in GLSL): 4 at phase 0, 6 at
/// phase 0.5, the shorter list padded by repeating its last line from t = 1 on.
pub const SEVEN_STEP_PIECES: usize = 6;

/// The seven taps' second moment in steps, sum w k^2 / sum w (GLSL: `SEVEN_TAP_M2`).
pub fn seven_tap_m2() -> f64 {
    let w = SEVEN_TAP_WEIGHTS.map(f64::from);
    let wsum = w[0] + 2.0 * (w[1] + w[2] + w[3]);
    2.0 * (1..4).map(|k| w[k] * (k * k) as f64).sum::<f64>() / wsum
}

/// The variance (texel^2) of the seven taps k h apart, centred `phase` of a texel past a texel
/// centre, each a bilinear mix of two texels (blur_pass.glsl): sum_k w_k ((k h)^2 + f_k (1 - f_k)) /
/// sum_k w_k with f_k = fract(phase + k h). The definition the step table is built from and
/// checked against.
pub fn seven_tap_variance(h: f64, phase: f64) -> f64 {
    let w = SEVEN_TAP_WEIGHTS.map(f64::from);
    let wsum = w[0] + 2.0 * (w[1] + w[2] + w[3]);
    let spread = |x: f64| {
        let f = x - x.floor();
        f * (1.0 - f)
    };
    let mut m = w[0] * spread(phase);
    for (k, wk) in w.iter().enumerate().skip(1) {
        let x = k as f64 * h;
        m += 2.0 * wk * (x * x + spread(phase + x));
    }
    m / wsum
}

/// The closed form of the seven taps' step h(sigma) (blur_pass.glsl `seven_tap_step`), one
/// `[t_p, b_p, c_p]` per piece of [0, 1) in h's fraction t = h - J. Each texel pair a tap mixes
/// adds (1 - f) j^2 + f (j + 1)^2 = x^2 + f (1 - f) to the second moment, linear in the tap's
/// position x = j + f between two texel centres; so while no tap crosses a texel centre the
/// variance is linear in h. A tap at k h crosses one where phase + k t is whole, at the same t in
/// every [J, J + 1) (k is whole), which cuts [0, 1) into pieces. On piece p, writing
/// P(t) = var(J + t) - m2 (J + t)^2 (periodic in t), P(t) = b_p t + c_p - m2 t^2, so
/// var(J + t) = m2 J^2 + c_p + (2 m2 J + b_p) t: with J known, h is one division.
pub fn seven_tap_step_pieces(phase: f64) -> Vec<[f64; 3]> {
    let w = SEVEN_TAP_WEIGHTS.map(f64::from);
    let wsum = w[0] + 2.0 * (w[1] + w[2] + w[3]);
    let mut starts = vec![0.0f64];
    for k in 1..4 {
        for j in 0..=k + 1 {
            let t = (j as f64 - phase) / k as f64;
            if (0.0..1.0).contains(&t) && !starts.iter().any(|&s| (s - t).abs() < 1e-12) {
                starts.push(t);
            }
        }
    }
    starts.sort_by(f64::total_cmp);
    let mut pieces: Vec<[f64; 3]> = (0..starts.len())
        .map(|p| {
            let end = starts.get(p + 1).copied().unwrap_or(1.0);
            let mid = 0.5 * (starts[p] + end);
            // Tap k mixes the texels floor(phase + k t) and the next, at fraction f = c_k + k t
            // with c_k = phase - floor(phase + k t): f (1 - f) = c (1 - c) + k (1 - 2 c) t - k^2 t^2.
            let (mut b, mut c) = (0.0, 0.0);
            for (k, wk) in w.iter().enumerate() {
                let weight = if k == 0 { *wk } else { 2.0 * wk } / wsum;
                let ck = phase - (phase + k as f64 * mid).floor();
                b += weight * k as f64 * (1.0 - 2.0 * ck);
                c += weight * ck * (1.0 - ck);
            }
            [starts[p], b, c]
        })
        .collect();
    let last = *pieces.last().expect("piece 0 starts at t = 0");
    pieces.resize(SEVEN_STEP_PIECES, [1.0, last[1], last[2]]);
    pieces
}

/// The step h (texels) at which the seven taps' variance is sigma^2, from the pieces exactly as
/// blur_pass.glsl's `seven_tap_step` computes it, in f32: J = the largest whole h with
/// var(J) <= sigma^2, the last piece whose start is <= sigma^2, one division. h = 0 where sigma^2
/// is below the taps' least variance (0.25 texel^2 at phase 0.5: every tap between the same two
/// texels).
pub fn seven_tap_step(sigma: f32, phase: f32) -> f32 {
    let pieces = seven_tap_step_pieces_f32(phase as f64);
    let m2 = seven_tap_m2() as f32;
    let v = sigma * sigma;
    let j = ((v - pieces[0][2]).max(0.0) / m2).sqrt().floor();
    let mut piece = pieces[0];
    for q in &pieces[1..] {
        if m2 * j * j + q[2] + (2.0 * m2 * j + q[1]) * q[0] <= v {
            piece = *q;
        }
    }
    let slope = 2.0 * m2 * j + piece[1];
    let t = if slope > 0.0 {
        (v - m2 * j * j - piece[2]) / slope
    } else {
        piece[0]
    };
    j + t.max(piece[0])
}

/// blur_pass.glsl's `sparse_outer`: the index m of BLUR_CHAIN_SPARSE's outer taps, 2, or 3 in a
/// halving pass (phase 0.5), where the seven taps' variance passes a quarter texel² (h < 1/4) only
/// through their taps at +-3 h.
pub fn sparse_outer(phase: f32) -> u32 {
    if phase > 0.0 {
        3
    } else {
        2
    }
}

/// blur_pass.glsl's `sparse_weight` in f32: the weight w of the taps at k = +-m
/// ([`sparse_outer`]; h texels apart, centred `phase` past a texel centre) at which the three
/// taps 1 - 2 w, w, w at 0, +-m h have variance sigma^2, the bilinear spread f (1 - f) of each
/// included (BLUR_CHAIN_SPARSE: the lean chain's stretch and thickness with TSM); 0 where
/// sigma^2 is below the centre's own spread.
pub fn sparse_weight(sigma: f32, h: f32, phase: f32) -> f32 {
    let spread = |x: f32| {
        let f = x - x.floor();
        f * (1.0 - f)
    };
    let x = sparse_outer(phase) as f32 * h;
    let (f0, fm) = (spread(phase), spread(phase + x));
    ((sigma * sigma - f0) / (2.0 * (x * x + fm - f0)).max(1e-12)).clamp(0.0, 0.5)
}

/// One phase's pieces rounded to f32, as the GLSL gets them.
fn seven_tap_step_pieces_f32(phase: f64) -> Vec<[f32; 3]> {
    let pieces = seven_tap_step_pieces(phase);
    pieces.iter().map(|p| p.map(|x| x as f32)).collect()
}

/// `vec3[N](vec3(t, b, c), ...)` of one phase's pieces.
fn glsl_pieces(phase: f64) -> String {
    let pieces = seven_tap_step_pieces_f32(phase);
    let v: Vec<String> = pieces
        .iter()
        .map(|p| format!("vec3({:?}, {:?}, {:?})", p[0], p[1], p[2]))
        .collect();
    format!("vec3[{}]({})", pieces.len(), v.join(", "))
}

/// `(name, value)` of every macro the shaders get, as GLSL source text.
pub fn glsl_defines() -> Vec<(&'static str, String)> {
    let w = SEVEN_TAP_WEIGHTS.map(|x| format!("{x:?}"));
    vec![
        ("SEVEN_TAP_WEIGHTS", format!("float[4]({})", w.join(", "))),
        ("SEVEN_TAP_M2", format!("{:?}", seven_tap_m2() as f32)),
        ("SEVEN_STEP_PIECES", format!("{SEVEN_STEP_PIECES}")),
        ("SEVEN_STEP_PHASE0", glsl_pieces(0.0)),
        ("SEVEN_STEP_PHASE_HALF", glsl_pieces(0.5)),
        ("BLUR_USE_STRETCH", format!("{BLUR_USE_STRETCH}u")),
        ("BLUR_COVERAGE", format!("{BLUR_COVERAGE}u")),
        ("BLUR_DENSE", format!("{BLUR_DENSE}u")),
        ("BLUR_MAX_DENSE_TAPS", format!("{BLUR_MAX_DENSE_TAPS}")),
        ("BLUR_KERNELS_ALL", format!("{}u", BlurKernels::All as u32)),
        (
            "BLUR_KERNELS_DENSE",
            format!("{}u", BlurKernels::Dense as u32),
        ),
        (
            "BLUR_KERNELS_FIXED",
            format!("{}u", BlurKernels::Fixed as u32),
        ),
        ("BLUR_TILE", format!("{BLUR_TILE}")),
        ("BLUR_TILE_TEXELS", format!("{BLUR_TILE_TEXELS}")),
        ("GUTTER_TILE", format!("{GUTTER_TILE}")),
        ("GUTTER_APRON", format!("{GUTTER_APRON}")),
        ("GUTTER_HEADER_WORDS", format!("{GUTTER_HEADER_WORDS}u")),
        ("GUTTER_ENTRY_WORDS", format!("{GUTTER_ENTRY_WORDS}u")),
        ("TRANSMISSION_D0_MM", format!("{TRANSMISSION_D0_MM:?}")),
    ]
}
