// One separable pass of a Gaussian blur along U or V (GPU Gems 3 ch. 14.4.3) whose variance is exactly
// sigma^2 texel^2, so that variances add along the chain: blurring texture i-1 by v_i - v_(i-1) gives
// texture i. sigma_mm is turned into texels by the stretch map (texels per mm) at this texel.
//
// Tap placement, by the width in texels (each kernel is normalised and its variance is sigma^2):
// - sigma < 1: five taps at whole-texel offsets, weights q^(k^2) with q solved for the variance. Taps
//   at fractional offsets would each add the bilinear filter's own spread f (1 - f) texel^2, which
//   below a texel outweighs sigma^2 itself (2.45 sigma^2 at sigma = 0.3 with seven taps).
// - dense (a sharp input, the unblurred irradiance) and 3.5 sigma <= BLUR_MAX_DENSE_TAPS: taps at
//   every texel out to 3.5 sigma, a sampled Gaussian whose width is solved (Newton) so that the
//   truncated kernel's variance is sigma^2 (cut at 3.5 sigma, it would lose 0.6 %).
// - otherwise taps k h apart: the book's seven taps (SEVEN_TAP_WEIGHTS), or for a wide dense pass
//   BLUR_MAX_DENSE_TAPS taps each side, with the step h solved so that the taps' variance, the
//   bilinear spread of each included, is sigma^2 (seven_tap_step, in closed form; exact_step iterates
//   for the wide dense kernel).
//
// Reduced resolution (blur_chain.rs, `[render] reduced_blur`): a pass whose output is half its input's
// size along its direction takes its taps around the output texel's centre, which falls halfway between
// two input texels (phase 0.5 of an input texel): every tap, the centre one included, is then a bilinear
// mix that adds f (1 - f) texel^2 at its own fraction f, and seven_tap_step counts that spread too, so the
// pass is still a Gaussian of variance exactly sigma^2 (input texels) sampled at the output's texels.
// Such a pass writes the stretch in texels per mm of its output (halved along the direction), so every
// texture of the chain carries the stretch of its own resolution.
//
// With BLUR_COVERAGE, taps outside the mesh's UV islands (alpha = 0) are dropped and the rest
// renormalised, so empty texture space does not bleed in. Alpha out is the blurred coverage.
//
// With BLUR_CHAIN (blur_chain.comp), binding 1 is the chain's stretch-and-thickness texture (x, y:
// texels per mm along U and V; z: thickness mm; w: thickness weight, 0 where no light crosses the
// object) and it is blurred with the same taps into binding 3. Stretch is averaged over the islands
// (coverage), thickness over the texels that have one (its weight). The chapter blurs the stretch
// map along with the irradiance, so each step's taps follow the stretch blurred as far as the
// step's input; and it filters the thickness ("high-frequency changes in depth can cause
// artifacts"), so each Gaussian's light through the object uses the thickness averaged over that
// Gaussian's own footprint.
//
// With BLUR_CHAIN_SPARSE as well (blur_chain_lean.comp: `[render] lean_chain` with TSM on, issue 12), a
// pass on the fixed seven-tap loop reads the stretch-and-thickness texture at three of its seven taps,
// k = 0 and k = +-m (m = 2, or 3 in a halving pass), weighted 1 - 2 w, w, w so that that kernel's
// variance, the bilinear spread of each tap included, is exactly sigma^2 too (sparse_weight): the
// stretch's and the thickness's variances still add along the chain, and a texel fetches 10 texels
// instead of 14.
//
// With BLUR_ACCUMULATE (blur_chain_acc.comp, a U pass on the accumulation image's grid) the pass also adds
// its input's share of the final pass's sum at its own texel (accumulate.glsl), bindings 4 to 6.
//
// With BLUR_TILED (blur_tiled.glsl, `Renderer::set_tiled_blur(true)`) the same kernels and the same
// sums are evaluated from a workgroup-shared tile of the input line instead of a sampler fetch per
// tap; this file's main() is the untiled pass (blur.comp, and the chain by default).
#ifndef BLUR_PASS_GLSL
#define BLUR_PASS_GLSL

#ifndef BLUR_TILED
layout(local_size_x = 8, local_size_y = 8) in;
#endif
layout(set = 0, binding = 0) uniform sampler2D src;
layout(set = 0, binding = 1) uniform sampler2D stretch;
layout(set = 0, binding = 2, rgba16f) uniform writeonly image2D dst;
#ifdef BLUR_CHAIN
layout(set = 0, binding = 3, rgba16f) uniform writeonly image2D stretch_dst;
#endif
#ifdef BLUR_ACCUMULATE
layout(set = 0, binding = 4, rgba32f) uniform image2D acc;   // the final pass's sum so far (accumulate.glsl)
layout(set = 0, binding = 5) uniform sampler2D tsm_term;
layout(set = 0, binding = 6) uniform sampler2D transmission;
#endif
layout(push_constant) uniform Push {
    vec2 direction;          // (1, 0) for U, (0, 1) for V
    float sigma_mm;
    float texels_per_mm;     // used when the stretch map is off
    uint flags;              // BLUR_USE_STRETCH | BLUR_COVERAGE | BLUR_DENSE
#ifdef BLUR_ACCUMULATE
    uint acc_gaussian;       // i (the transmission table's row)
    uint acc_pad0, acc_pad1;
    vec4 acc_weight;         // rgb: w_i, a: v_i mm^2 (offset 32)
#endif
} push;

#ifdef BLUR_ACCUMULATE
// Chain texture i = this pass's input (blur_chain_acc.comp).
#define ACC_BLURRED src
#define ACC_STRETCH stretch
#define ACC_STRETCH0 stretch
#define ACC_TSM_TERM tsm_term
#define ACC_TRANSMISSION transmission
#define ACC_IMAGE acc
#define ACC_WEIGHT push.acc_weight
#define ACC_GAUSSIAN push.acc_gaussian
#define ACC_CONSTANT_ID 1   // after BLUR_KERNELS
#include "accumulate.glsl"
#endif

const float SEVEN_TAP[4] = SEVEN_TAP_WEIGHTS;

// Specialization constant (skin_shaders::interface::BlurKernels): which kernels the pipeline's passes
// may need, so that the others are compiled out. llvmpipe runs both sides of a branch, and a loop as
// long as its longest lane (issue 12, BENCHMARKS.md):
// - BLUR_KERNELS_FIXED: no dense kernel (BLUR_DENSE unset), so every texel's kernel is the fine or the
//   seven-tap one, summed in a loop of seven taps of fixed length with constant indices (fixed_kernel;
//   main() here and in blur_tiled.glsl). The general loop (choose_kernel's dense paths,
//   kernel_weight's table lookup and exp per tap) made the chain's passes 1.4x-1.6x slower.
// - BLUR_KERNELS_DENSE: the general loop, but no texel's dense kernel reaches past
//   BLUR_MAX_DENSE_TAPS (3.5 sigma <= 24 texels), so the wide one's exact_step (six iterations over
//   its 24 taps) is compiled out: it cost the head scan's first step about 25 ms a pass of 145.
// - BLUR_KERNELS_ALL: every kernel.
layout(constant_id = 0) const uint BLUR_KERNELS = BLUR_KERNELS_ALL;
#define FIXED_TAPS (BLUR_KERNELS == BLUR_KERNELS_FIXED)

// Taps at k h texels for k = -n..n; weight SEVEN_TAP[|k|], or e^(-a k^2).
struct Kernel {
    int n;
    float h;
    float a;
    bool seven;
};

float kernel_weight(Kernel K, int k) {
    if (K.seven) return SEVEN_TAP[abs(k)];
    return k == 0 ? 1.0 : exp(-K.a * float(k * k));
}

// The variance a bilinear tap at x texels adds beyond x^2: its two texels at floor(x) and floor(x) + 1,
// weighted 1 - f and f, have second moment x^2 + f (1 - f).
float bilinear_spread(float x) {
    float f = fract(x);
    return f * (1.0 - f);
}

// The step h at which the kernel's variance, bilinear spread included, is sigma^2:
// sum_k w_k ((k h)^2 + f(phase + k h) (1 - f(phase + k h))) / sum_k w_k = sigma^2, the taps centred
// `phase` of a texel past a texel centre (0, or 0.5 in a pass that halves the resolution; f (1 - f)
// is the same at phase +- k h, so the sum runs over k >= 0 with the k > 0 terms doubled). Fixed-point
// iteration h <- sqrt((sigma^2 - spread(h)) / m2), with m2 = sum w k^2 / sum w. For h >= 0.5 its
// derivative is below spread'(h) / (2 h m2) < 0.4 for the seven taps, so six steps leave < 1e-4 of
// the first correction. Only the wide dense kernel iterates (its 24 taps' variance has ~180 pieces
// per texel of h); the seven taps take the closed form below.
float exact_step(Kernel K, float sigma, float phase) {
    float wsum = kernel_weight(K, 0), m2 = 0.0;
    for (int k = 1; k <= K.n; ++k) {
        float w = kernel_weight(K, k);
        wsum += 2.0 * w;
        m2 += 2.0 * w * float(k * k);
    }
    m2 /= wsum;
    float h = sigma * inversesqrt(m2);
    for (int it = 0; it < 6; ++it) {
        float spread = kernel_weight(K, 0) * bilinear_spread(phase);
        for (int k = 1; k <= K.n; ++k) spread += 2.0 * kernel_weight(K, k) * bilinear_spread(phase + float(k) * h);
        h = sqrt(max(sigma * sigma - spread / wsum, 0.0) / m2);
    }
    return h;
}

// exact_step for the seven taps, in closed form (skin_shaders::constants::seven_tap_step_pieces, and
// its f32 replica seven_tap_step, which the tests check against sigma^2). A bilinear tap at x = j + f
// adds (1 - f) j^2 + f (j + 1)^2 = x^2 + f (1 - f): linear in x between texel centres, so the
// variance is linear in h wherever no tap crosses a texel centre, and those crossings fall at the
// same fractions t of every whole J of h. On piece p of [0, 1), var(J + t) = m2 J^2 + c_p +
// (2 m2 J + b_p) t (piece = (t_p, b_p, c_p)): J is the largest whole h with var(J) <= sigma^2, the
// piece the last whose start is <= sigma^2, and h one division; exact up to f32 rounding where the
// six fixed-point steps left up to 2.7e-5 of sigma^2 at phase 0 and 1.3e-3 at phase 0.5 (h < 0.5).
// Below the taps' least variance (0.25 at phase 0.5: all taps between the same two texels) h = 0.
float seven_tap_step(float sigma, float phase) {
    const vec3 PHASE0[SEVEN_STEP_PIECES] = SEVEN_STEP_PHASE0;
    const vec3 PHASE_HALF[SEVEN_STEP_PIECES] = SEVEN_STEP_PHASE_HALF;
    const float m2 = SEVEN_TAP_M2;
    bool halving = phase > 0.0;
    float v = sigma * sigma;
    vec3 piece = halving ? PHASE_HALF[0] : PHASE0[0];
    float J = floor(sqrt(max(v - piece.z, 0.0) / m2));
    for (int p = 1; p < SEVEN_STEP_PIECES; ++p) {
        vec3 q = halving ? PHASE_HALF[p] : PHASE0[p];
        if (m2 * J * J + q.z + (2.0 * m2 * J + q.y) * q.x <= v) piece = q;
    }
    float slope = 2.0 * m2 * J + piece.y;
    float t = slope > 0.0 ? (v - m2 * J * J - piece.z) / slope : piece.x;
    return J + max(t, piece.x);
}

// e^(-a) = q for the five whole-texel taps q^4, q, 1, q, q^4 of variance sigma^2 < 1:
// 2 (q + 4 q^4) / (1 + 2 q + 2 q^4) = v, i.e. g(q) = (8 - 2 v) q^4 + (2 - 2 v) q - v = 0, which has
// one root in (0, 1). g is convex on q >= 0 and negative at 0, so Newton from any q above the root
// falls monotonically onto it; both v / (2 - 2 v) and (v / (8 - 2 v))^(1/4) are above it (at each,
// one of g's two positive terms alone reaches v). From the smaller, four steps leave 5.6e-9 of v
// (checked in f64 for sigma in (0, 1); the 24 bisection steps this replaces left 6e-8 of q).
float fine_a(float sigma) {
    float v = sigma * sigma;
    float q = min(v / max(2.0 - 2.0 * v, 1e-30), sqrt(sqrt(v / (8.0 - 2.0 * v))));
    for (int it = 0; it < 4; ++it) {
        float q3 = q * q * q;
        q -= ((8.0 - 2.0 * v) * q3 * q + (2.0 - 2.0 * v) * q - v) / (4.0 * (8.0 - 2.0 * v) * q3 + 2.0 - 2.0 * v);
    }
    return -log(max(q, 1e-30));
}

// a of the whole-texel sampled Gaussian e^(-a k^2), |k| <= n, of variance sigma^2 (sigma >= 1):
// Newton from the untruncated 1 / (2 sigma^2); dvar/da = -(m4 - var^2).
float dense_a(int n, float sigma) {
    float a = 0.5 / (sigma * sigma);
    for (int it = 0; it < 3; ++it) {
        float m0 = 1.0, m2 = 0.0, m4 = 0.0;
        for (int k = 1; k <= n; ++k) {
            float k2 = float(k * k), w = 2.0 * exp(-a * k2);
            m0 += w;
            m2 += w * k2;
            m4 += w * k2 * k2;
        }
        float var = m2 / m0;
        a += (var - sigma * sigma) / max(m4 / m0 - var * var, 1e-12);
    }
    return a;
}

// A halving pass (phase 0.5) always takes the seven taps: its whole-texel kernels would each add the
// centre's bilinear spread, which they do not count (blur_chain.rs halves only where sigma >= 1).
Kernel choose_kernel(float sigma, bool dense, float phase) {
    if (phase > 0.0) {
        return Kernel(3, seven_tap_step(sigma, phase), 0.0, true);
    }
    if (sigma < 1.0) return Kernel(2, 1.0, fine_a(sigma), false);
    float reach = 3.5 * sigma;
    // Without the wide kernel (BLUR_KERNELS_DENSE) the renderer has bounded 3.5 sigma by
    // BLUR_MAX_DENSE_TAPS at every texel; were that bound wrong, a texel would take more whole-texel
    // taps, its variance still exact. n is not clamped: with a bound on its trip count the loops
    // below are unrolled to it and every lane runs all of it (blur1 145 -> 168 ms on lavapipe).
    bool all = BLUR_KERNELS == BLUR_KERNELS_ALL;
    if (dense && (reach <= float(BLUR_MAX_DENSE_TAPS) || !all)) {
        int n = int(ceil(reach));
        return Kernel(n, 1.0, dense_a(n, sigma), false);
    }
    if (!dense || !all) return Kernel(3, seven_tap_step(sigma, 0.0), 0.0, true);
    float h0 = reach / float(BLUR_MAX_DENSE_TAPS);
    Kernel K = Kernel(BLUR_MAX_DENSE_TAPS, h0, 0.5 * h0 * h0 / (sigma * sigma), false);
    K.h = exact_step(K, sigma, 0.0);
    return K;
}

// choose_kernel for a pass without dense kernels, as seven taps k = -3..3 at k h texels with weights
// w[|k|] (w.x the centre's): the seven-tap kernel's own, or the fine kernel's 1, q, q^4 and 0 at +-3
// (q = e^(-a), fine_a; a zero-weight tap adds exactly 0 to every sum), so that the tap loop has a
// fixed length and constant indices (FIXED_TAPS).
vec4 fixed_kernel(float sigma, float phase, out float h) {
    if (phase == 0.0 && sigma < 1.0) {
        // kernel_weight's e^(-a k^2), to the bit: the same sums as choose_kernel's loop.
        float a = fine_a(sigma);
        h = 1.0;
        return vec4(1.0, exp(-a), exp(-a * 4.0), 0.0);
    }
    h = seven_tap_step(sigma, phase);
    return vec4(SEVEN_TAP[0], SEVEN_TAP[1], SEVEN_TAP[2], SEVEN_TAP[3]);
}

// The sums of one output texel over its taps: tap k (kernel weight g, the input's value s and its
// stretch-and-thickness st at the tap) adds to each as below.
struct Taps {
    vec3 sum;
    float wsum;
    float coverage_sum;   // the blurred coverage, carried to the next pass
    float plain_sum;
#ifdef BLUR_CHAIN
    vec2 stretch_sum;
    float stretch_w, thickness_sum, thickness_w;
    float chain_sum;      // the stretch-and-thickness kernel's weights (plain_sum's unless sparse)
#endif
};

Taps no_taps() {
#ifdef BLUR_CHAIN
    return Taps(vec3(0.0), 0.0, 0.0, 0.0, vec2(0.0), 0.0, 0.0, 0.0, 0.0);
#else
    return Taps(vec3(0.0), 0.0, 0.0, 0.0);
#endif
}

// The input image's share of tap k: weight g, the image's value s there.
void add_image_tap(inout Taps a, float g, bool coverage, vec4 s) {
    float w = g * (coverage ? s.a : 1.0);
    a.sum += w * s.rgb;
    a.wsum += w;
    a.coverage_sum += g * s.a;
    a.plain_sum += g;
}

// The stretch-and-thickness texture's share of a tap: weight g, the image's value s and the
// texture's st there (the stretch averaged over the islands, the thickness over its weight).
void add_chain_tap(inout Taps a, float g, vec4 s, vec4 st) {
#ifdef BLUR_CHAIN
    a.stretch_sum += (g * s.a) * st.xy;
    a.stretch_w += g * s.a;
    a.thickness_sum += (g * st.w) * st.z;
    a.thickness_w += g * st.w;
    a.chain_sum += g;
#endif
}

void add_tap(inout Taps a, float g, bool coverage, vec4 s, vec4 st) {
    add_image_tap(a, g, coverage, s);
    add_chain_tap(a, g, s, st);
}

// BLUR_CHAIN_SPARSE's outer taps, k = +-m: 2, or 3 in a halving pass (phase 0.5), where the seven taps'
// variance can pass the quarter texel^2 that every tap between the two texels around the centre has
// (h < 1/4) only through the taps at +-3 h.
int sparse_outer(float phase) {
    return phase > 0.0 ? 3 : 2;
}

// BLUR_CHAIN_SPARSE's weight w of the taps at k = +-m (h texels apart, centred `phase` past a texel
// centre): (1 - 2 w) f0 + 2 w ((m h)^2 + fm) = sigma^2 with f0, fm the bilinear spreads f (1 - f) at
// the centre and at phase + m h, so w = (sigma^2 - f0) / (2 ((m h)^2 + fm - f0)); 0 where sigma^2 is
// below the centre's own spread (a halving pass's quarter texel^2, as the seven taps at h = 0).
// The seven taps lie within +-m h but for the ones at +-3 h of a pass that does not halve, whose
// weight is small enough that w stays below 1/2 (skin_shaders::constants::sparse_weight, tested).
float sparse_weight(float sigma, float h, float phase) {
    float x = float(sparse_outer(phase)) * h;
    float f0 = bilinear_spread(phase), fm = bilinear_spread(phase + x);
    return clamp((sigma * sigma - f0) / max(2.0 * (x * x + fm - f0), 1e-12), 0.0, 0.5);
}

// Alpha out = the blurred coverage (not the centre's): the next pass then weights by it, so U then V
// is the 2D normalised convolution G * (rgb a) / G * a (cpu_reference::coverage_blur), chains compose,
// and texels just outside an island get the island's values instead of black, which the final
// pass's bilinear lookups at UV seams would otherwise mix in (a dark line along every seam). The
// stretch and the thickness weight compose the same way. `scale`: output texels per input texel.
void store_taps(ivec2 p, Taps a, vec2 scale) {
    imageStore(dst, p, vec4(a.wsum > 0.0 ? a.sum / a.wsum : vec3(0.0), a.coverage_sum / a.plain_sum));
#ifdef BLUR_CHAIN
    imageStore(stretch_dst, p, vec4(a.stretch_w > 0.0 ? scale * a.stretch_sum / a.stretch_w : vec2(0.0),
                                    a.thickness_w > 0.0 ? a.thickness_sum / a.thickness_w : 0.0,
                                    a.thickness_w / a.chain_sum));
#endif
}

#ifndef BLUR_TILED
// The stretch-and-thickness texture at a tap (the chain blurs it with the same taps).
vec4 chain_stretch(vec2 t) {
#ifdef BLUR_CHAIN
    return texture(stretch, t);
#else
    return vec4(0.0);
#endif
}

// chain_stretch at the output texel's own uv, already fetched as `centre`.
vec4 chain_centre(vec4 centre) {
#ifdef BLUR_CHAIN
    return centre;
#else
    return vec4(0.0);
#endif
}

void main() {
    ivec2 size = imageSize(dst);
    ivec2 in_size = textureSize(src, 0);
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, size))) return;
    vec2 uv = (vec2(p) + 0.5) / vec2(size);
    // Output texels per input texel along each axis: 1, or 0.5 along the direction of a halving pass.
    vec2 scale = vec2(size) / vec2(in_size);
    float phase = dot(scale, push.direction) < 1.0 ? 0.5 : 0.0;

    // The stretch texel here, which the chain's centre tap (k = 0, at uv itself) also reads.
    vec4 centre = texture(stretch, uv);
    float tpm = push.texels_per_mm;
    if ((push.flags & BLUR_USE_STRETCH) != 0u) {
        float s = dot(centre.xy, push.direction);
        if (s > 0.0) tpm = s;   // empty stretch texel: fall back to the mean
    }
    bool coverage = (push.flags & BLUR_COVERAGE) != 0u;
    Taps a = no_taps();
    if (FIXED_TAPS) {
        float h;
        float sigma = push.sigma_mm * tpm;
        vec4 w = fixed_kernel(sigma, phase, h);
        vec2 step_uv = push.direction * h / vec2(in_size);
#ifdef BLUR_CHAIN_SPARSE
        // Straight-line, so that which taps also fetch the second texture is fixed when compiled.
        float ws = sparse_weight(sigma, h, phase);
        bool outer3 = sparse_outer(phase) == 3;
        vec4 s_m3, s_m2, s_0, s_p2, s_p3;
        add_image_tap(a, w.w, coverage, s_m3 = texture(src, uv - 3.0 * step_uv));
        add_image_tap(a, w.z, coverage, s_m2 = texture(src, uv - 2.0 * step_uv));
        add_image_tap(a, w.y, coverage, texture(src, uv - step_uv));
        add_image_tap(a, w.x, coverage, s_0 = texture(src, uv));
        add_image_tap(a, w.y, coverage, texture(src, uv + step_uv));
        add_image_tap(a, w.z, coverage, s_p2 = texture(src, uv + 2.0 * step_uv));
        add_image_tap(a, w.w, coverage, s_p3 = texture(src, uv + 3.0 * step_uv));
        vec2 outer_uv = float(sparse_outer(phase)) * step_uv;
        add_chain_tap(a, ws, outer3 ? s_m3 : s_m2, texture(stretch, uv - outer_uv));
        add_chain_tap(a, 1.0 - 2.0 * ws, s_0, centre);
        add_chain_tap(a, ws, outer3 ? s_p3 : s_p2, texture(stretch, uv + outer_uv));
        store_taps(p, a, scale);
        return;
#endif
        // Unrolled (a fixed trip count), so k == 0 is known per tap: the centre tap reuses the
        // texel fetched above, 14 fetches a texel instead of 15 (same sums, same order).
        for (int k = -3; k <= 3; ++k) {
            vec2 t = uv + float(k) * step_uv;
            add_tap(a, w[abs(k)], coverage, texture(src, t), k == 0 ? chain_centre(centre) : chain_stretch(t));
        }
    } else {
        Kernel K = choose_kernel(push.sigma_mm * tpm, (push.flags & BLUR_DENSE) != 0u, phase);
        vec2 step_uv = push.direction * K.h / vec2(in_size);
        for (int k = -K.n; k <= K.n; ++k) {
            vec2 t = uv + float(k) * step_uv;
            add_tap(a, kernel_weight(K, k), coverage, texture(src, t), chain_stretch(t));
        }
    }
    store_taps(p, a, scale);
#ifdef BLUR_ACCUMULATE
    accumulate_texel(p);   // blur_chain.rs folds only where size == imageSize(acc)
#endif
}
#endif
#endif
