#version 460
// The final pass's diffuse sum, accumulated in texture space while the blur chain runs (issue 12;
// passes/accumulate.rs). One pass per chain texture i adds Gaussian i's share of final.frag's diffuse
// at every texel q of the full-resolution accumulation image:
//
//   acc(q) += w_i B_i(q) + [tsm] T_i(S_i(q).z) fade_i(dist(q)) term.w(q) B_i(term.yz(q))
//
// (GPU Gems 3 ch. 14.4.4 and 14.5: the weighted sum of the blurred irradiance textures B_i, and the
// light through thin regions, B_i read at the light-facing (u, v) term.yz and weighted by the slab law
// T_i of the thickness S_i.z blurred like B_i). Once a texture has been added it is no longer needed,
// so the chain's textures die one step after they are made and the final pass reads acc alone.
//
// A full-resolution B_i is read at q's own texel (texelFetch); a reduced-resolution one (`[render]
// reduced_blur`) bilinearly at q's centre, as the final pass would have read it there. The first pass
// (ACCUMULATE_INIT) starts acc and stores in acc.a the distance dist(q) in mm from q to its
// light-facing (u, v), from the rendered stretch map (texels per mm), so that later passes need not keep
// that map alive.
#include "transmission.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D blurred;      // B_i
layout(set = 0, binding = 1) uniform sampler2D stretch;      // S_i: z thickness mm, blurred like B_i
layout(set = 0, binding = 2, rgba32f) uniform image2D acc;   // rgb: the sum so far; a: dist(q) mm (RGBA32F: see accumulate.rs)
layout(set = 0, binding = 3) uniform sampler2D stretch0;     // the rendered stretch (xy texels per mm); read by the first pass only
layout(set = 0, binding = 4) uniform sampler2D tsm_term;     // yz: light-facing (u, v), w: weight (0 = none)
layout(set = 0, binding = 5) uniform sampler2D transmission; // row i: Gaussian i's weight over t = d / (d + d0)
layout(push_constant) uniform Push {
    vec4 weight;      // rgb: w_i, a: v_i mm^2
    uint gaussian;    // i (the transmission table's row)
    uint flags;       // ACCUMULATE_INIT | ACCUMULATE_TSM
} push;

void main() {
    ivec2 size = imageSize(acc);
    ivec2 q = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(q, size))) return;
    vec2 uv = (vec2(q) + 0.5) / vec2(size);
    bool full = textureSize(blurred, 0) == size;
    vec3 b = full ? texelFetch(blurred, q, 0).rgb : texture(blurred, uv).rgb;
    vec3 sum = push.weight.rgb * b;

    bool init = (push.flags & ACCUMULATE_INIT) != 0u;
    vec4 prev = init ? vec4(0.0) : imageLoad(acc, q);
    float dist_mm = prev.a;
    if ((push.flags & ACCUMULATE_TSM) != 0u) {
        vec4 term = texelFetch(tsm_term, q, 0);
        if (init) {
            vec2 tpm = max(texelFetch(stretch0, q, 0).xy, vec2(1e-3));
            dist_mm = length((term.yz - uv) * vec2(size) / tpm);
        }
        if (term.w > 0.0) {
            float d = full ? texelFetch(stretch, q, 0).z : texture(stretch, uv).z;
            float fade = transmission_fade(dist_mm, push.weight.a);
            sum += transmission_weight(transmission, int(push.gaussian), d) * (fade * term.w)
                 * texture(blurred, term.yz).rgb;
        }
    }
    imageStore(acc, q, vec4(prev.rgb + sum, dist_mm));
}
