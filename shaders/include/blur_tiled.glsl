// One pass of the blur chain (blur_pass.glsl: the same kernels, the same sums, the same outputs)
// evaluated from a workgroup-shared tile instead of two sampler fetches per tap (issue 12).
//
// A workgroup is BLUR_TILE consecutive output texels of one line along the pass's direction (a row
// segment for U, a column segment for V; gl_WorkGroupID.x counts segments, .y lines). It
//  1. loads the input texels under its outputs (the core: BLUR_TILE, or 2 BLUR_TILE in a pass that
//     halves the resolution) of both the input and its stretch-and-thickness texture into shared
//     memory, one texelFetch each, the eight RGBA16F channels of a texel in one uvec4 of half
//     pairs (exact: they are halves; and llvmpipe reads shared memory lane by lane, one loop per
//     load, so one load a texel instead of two);
//  2. each texel takes its stretch from the tile, chooses its kernel (choose_kernel, or fixed_kernel
//     with FIXED_TAPS, as blur_pass.glsl does) and the workgroup takes the least and greatest input
//     texel any of its taps touches;
//  3. loads only that apron beyond the core (at most BLUR_TILE_TEXELS in all);
//  4. each texel sums its taps from the tile, each tap the bilinear mix the sampler would make:
//     at input texel coordinate x = c + k h (c the output texel's centre in input texels, c = o, or
//     2 o + 0.5 when halving: blur_pass.glsl's uv = (o + 0.5) / size, whose texel coordinate is
//     uv * in_size - 0.5), value (1 - f) T[i] + f T[i + 1] with i = floor(x), f = x - i, and T[i] the
//     texel clamp(i, 0, in_size - 1) (clamp to edge), f in f32 where the sampler rounds it to its
//     subtexel precision (lavapipe: 8 bits).
// A tap whose two texels lie beyond the tile's BLUR_TILE_TEXELS slots falls back to texture(), as
// blur_pass.glsl samples it: correct and slower. The apron one side has room for is
// (BLUR_TILE_TEXELS - core) / 2 texels (constants.rs says where that leaves the widest Gaussian).
#ifndef BLUR_TILED_GLSL
#define BLUR_TILED_GLSL
#define BLUR_TILED 1
#include "blur_pass.glsl"

layout(local_size_x = BLUR_TILE) in;

// Slot j: input texel base + j (clamped to the line), src.rg, src.ba, stretch.xy, stretch.zw.
shared uvec4 tile[BLUR_TILE_TEXELS];
// The least and greatest input texel the workgroup's taps touch (step 2).
shared int tile_lo, tile_hi;

// Input texel i of the line (clamped to the edge) into slot `slot`.
void load_texel(int slot, int i, int line, bool along_v, int in_len) {
    int c = clamp(i, 0, in_len - 1);
    ivec2 q = along_v ? ivec2(line, c) : ivec2(c, line);
    vec4 s = texelFetch(src, q, 0), st = texelFetch(stretch, q, 0);
    tile[slot] = uvec4(packHalf2x16(s.rg), packHalf2x16(s.ba), packHalf2x16(st.xy), packHalf2x16(st.zw));
}

vec4 slot_src(uvec4 t) { return vec4(unpackHalf2x16(t.x), unpackHalf2x16(t.y)); }
vec4 slot_stretch(uvec4 t) { return vec4(unpackHalf2x16(t.z), unpackHalf2x16(t.w)); }

// Tap k (weight g) of the texel centred at input texel coordinate c: from the tile, or from the
// sampler at t where its two texels are beyond it.
void add_tile_tap(inout Taps a, float g, bool coverage, float c, int k, float h, int base, vec2 t) {
    float x = c + float(k) * h;
    float i = floor(x), f = x - i;
    int s = int(i) - base;
    vec4 v, st;
    if (s >= 0 && s + 1 < BLUR_TILE_TEXELS) {
        uvec4 t0 = tile[s], t1 = tile[s + 1];
        v = mix(slot_src(t0), slot_src(t1), f);
        st = mix(slot_stretch(t0), slot_stretch(t1), f);
    } else {
        v = texture(src, t);
        st = texture(stretch, t);
    }
    add_tap(a, g, coverage, v, st);
}

void main() {
    ivec2 size = imageSize(dst);
    ivec2 in_size = textureSize(src, 0);
    bool along_v = push.direction.y > 0.0;
    int len = along_v ? size.y : size.x;
    int in_len = along_v ? in_size.y : in_size.x;
    int ratio = in_len / len;                  // input texels per output texel: 1, or 2 when halving
    int lid = int(gl_LocalInvocationID.x);
    int line = int(gl_WorkGroupID.y);
    int o = int(gl_WorkGroupID.x) * BLUR_TILE + lid;   // this texel along the direction
    bool inside = o < len;
    ivec2 p = along_v ? ivec2(line, o) : ivec2(o, line);
    int core = BLUR_TILE * ratio;
    int core0 = int(gl_WorkGroupID.x) * core;          // the core's first input texel
    int base = core0 - (BLUR_TILE_TEXELS - core) / 2;  // the input texel in slot 0

    // 1. The core (every invocation takes part: the barriers below are in uniform control flow).
    if (lid == 0) {
        tile_lo = core0;
        tile_hi = core0 + core - 1;
    }
    for (int j = lid; j < core; j += BLUR_TILE) load_texel(core0 - base + j, core0 + j, line, along_v, in_len);
    barrier();

    // 2. The kernel, from the stretch at the output texel's centre: the core texel o, or halfway
    // between 2 o and 2 o + 1 (the sampler's bilinear mix at f = 0.5).
    vec2 scale = vec2(size) / vec2(in_size);
    float phase = ratio > 1 ? 0.5 : 0.0;
    float c = float(o * ratio) + phase;
    bool coverage = (push.flags & BLUR_COVERAGE) != 0u;
    Kernel K = Kernel(0, 0.0, 0.0, true);
    vec4 w = vec4(0.0);   // with FIXED_TAPS: the weights at |k| = 0..3 (fixed_kernel)
    if (inside) {
        int s = o * ratio - base;
        vec4 centre = slot_stretch(tile[s]);
        if (ratio > 1) centre = 0.5 * (centre + slot_stretch(tile[s + 1]));
        float tpm = push.texels_per_mm;
        if ((push.flags & BLUR_USE_STRETCH) != 0u) {
            float st = dot(centre.xy, push.direction);
            if (st > 0.0) tpm = st;   // empty stretch texel: fall back to the mean
        }
        if (FIXED_TAPS) {
            float h;
            w = fixed_kernel(push.sigma_mm * tpm, phase, h);
            K = Kernel(3, h, 0.0, true);
        } else {
            K = choose_kernel(push.sigma_mm * tpm, (push.flags & BLUR_DENSE) != 0u, phase);
        }
        float reach = float(K.n) * K.h;
        atomicMin(tile_lo, int(floor(c - reach)));
        atomicMax(tile_hi, int(floor(c + reach)) + 1);
    }
    barrier();

    // 3. The apron: [lo, core0) and [core0 + core, hi], within the slots.
    int lo = max(tile_lo, base);
    int hi = min(tile_hi, base + BLUR_TILE_TEXELS - 1);
    int left = core0 - lo;
    int right = hi - (core0 + core - 1);
    for (int j = lid; j < left + right; j += BLUR_TILE) {
        int i = j < left ? lo + j : core0 + core + (j - left);
        load_texel(i - base, i, line, along_v, in_len);
    }
    barrier();

    // 4. The taps (blur_pass.glsl's loops, the sampler's bilinear mix done by hand).
    if (!inside) return;
    vec2 uv = (vec2(p) + 0.5) / vec2(size);
    vec2 step_uv = push.direction * K.h / vec2(in_size);
    Taps a = no_taps();
    if (FIXED_TAPS) {
        for (int k = -3; k <= 3; ++k) add_tile_tap(a, w[abs(k)], coverage, c, k, K.h, base, uv + float(k) * step_uv);
    } else {
        for (int k = -K.n; k <= K.n; ++k) add_tile_tap(a, kernel_weight(K, k), coverage, c, k, K.h, base, uv + float(k) * step_uv);
    }
    store_taps(p, a, scale);
}
#endif
