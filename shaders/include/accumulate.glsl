// The share of Gaussian i in the final pass's diffuse sum at one full-resolution texel q, added into the
// accumulation image (issue 12; skin-render passes/accumulate.rs):
//
//   acc(q) += w_i B_i(q) + [tsm] T_i(S_i(q).z) fade_i(dist(q)) term.w(q) B_i(term.yz(q))
//
// (GPU Gems 3 ch. 14.4.4 and 14.5: the weighted sum of the blurred irradiance textures B_i, and the
// light through thin regions, B_i read at the light-facing (u, v) term.yz and weighted by the slab law
// T_i of the thickness S_i.z blurred like B_i). Shared by accumulate.comp (a pass of its own) and
// blur_chain_acc.comp (the same sum in the next step's U pass, whose output grid is acc's).
//
// A full-resolution B_i is read at q's own texel (texelFetch); a reduced-resolution one (`[render]
// reduced_blur`) bilinearly at q's centre, as the final pass would have read it there. The first share
// (ACC_INIT) starts acc and stores in acc.a the distance dist(q) in mm from q to its light-facing
// (u, v), from the rendered stretch map (texels per mm), so that later shares need not keep that map.
//
// The includer declares, under these names: the sampler2Ds ACC_BLURRED (B_i), ACC_STRETCH (S_i: z
// thickness mm, blurred like B_i), ACC_STRETCH0 (the rendered stretch, xy texels per mm; read by the
// first share only), ACC_TSM_TERM (yz: light-facing (u, v), w: weight, 0 = none), ACC_TRANSMISSION (row
// i: Gaussian i's weight over t = d / (d + d0)); the rgba32f image2D ACC_IMAGE (rgb: the sum so far, a:
// dist(q) mm); and ACC_WEIGHT (vec4; rgb: w_i, a: v_i mm^2) and ACC_GAUSSIAN (uint i); and
// ACC_CONSTANT_ID, the first of the three constant_ids below.
#ifndef ACCUMULATE_GLSL
#define ACCUMULATE_GLSL
#include "transmission.glsl"

// Which share a pipeline adds, as specialization constants (skin_shaders::interface::AccumulateVariant)
// and not push constants: llvmpipe runs both sides of every branch and select, so with flags each pass
// paid for the first share's distance, the load the first share skips and both ways of reading B_i
// (issue 12: 54 to 38 ms a pass at 1024² on lavapipe, BENCHMARKS.md).
layout(constant_id = ACC_CONSTANT_ID) const bool ACC_INIT = false;      // the first share
layout(constant_id = ACC_CONSTANT_ID + 1) const bool ACC_FULL = true;   // B_i at acc's resolution
layout(constant_id = ACC_CONSTANT_ID + 2) const bool ACC_TSM = false;   // the light through thin regions

// Adds the share at q (inside ACC_IMAGE).
void accumulate_texel(ivec2 q) {
    ivec2 size = imageSize(ACC_IMAGE);
    vec2 uv = (vec2(q) + 0.5) / vec2(size);
    vec3 b = ACC_FULL ? texelFetch(ACC_BLURRED, q, 0).rgb : texture(ACC_BLURRED, uv).rgb;
    vec3 sum = ACC_WEIGHT.rgb * b;

    vec4 prev = ACC_INIT ? vec4(0.0) : imageLoad(ACC_IMAGE, q);
    float dist_mm = prev.a;
    if (ACC_TSM) {
        vec4 term = texelFetch(ACC_TSM_TERM, q, 0);
        if (ACC_INIT) {
            vec2 tpm = max(texelFetch(ACC_STRETCH0, q, 0).xy, vec2(1e-3));
            dist_mm = length((term.yz - uv) * vec2(size) / tpm);
        }
        if (term.w > 0.0) {
            float d = ACC_FULL ? texelFetch(ACC_STRETCH, q, 0).z : texture(ACC_STRETCH, uv).z;
            float fade = transmission_fade(dist_mm, ACC_WEIGHT.a);
            sum += transmission_weight(ACC_TRANSMISSION, int(ACC_GAUSSIAN), d) * (fade * term.w)
                 * texture(ACC_BLURRED, term.yz).rgb;
        }
    }
    imageStore(ACC_IMAGE, q, vec4(prev.rgb + sum, dist_mm));
}
#endif
