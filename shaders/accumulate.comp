#version 460
// The final pass's diffuse sum, accumulated in texture space while the blur chain runs (issue 12;
// passes/accumulate.rs): one pass adds chain texture i's share at every texel q of the full-resolution
// accumulation image (include/accumulate.glsl has the sum). Used for the chain's last texture, and for
// every texture whose next U pass does not run on acc's grid (`[render] reduced_blur`, the tiled blur,
// or `Renderer::set_fold_accumulate(false)`); the others are added by blur_chain_acc.comp.
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D blurred;      // B_i
layout(set = 0, binding = 1) uniform sampler2D stretch;      // S_i
layout(set = 0, binding = 2, rgba32f) uniform image2D acc;   // (RGBA32F: see accumulate.rs)
layout(set = 0, binding = 3) uniform sampler2D stretch0;     // the rendered stretch
layout(set = 0, binding = 4) uniform sampler2D tsm_term;
layout(set = 0, binding = 5) uniform sampler2D transmission;
layout(push_constant) uniform Push {
    vec4 weight;      // rgb: w_i, a: v_i mm^2
    uint gaussian;    // i (the transmission table's row)
    uint pad;
} push;

#define ACC_BLURRED blurred
#define ACC_STRETCH stretch
#define ACC_STRETCH0 stretch0
#define ACC_TSM_TERM tsm_term
#define ACC_TRANSMISSION transmission
#define ACC_IMAGE acc
#define ACC_WEIGHT push.weight
#define ACC_GAUSSIAN push.gaussian
#define ACC_CONSTANT_ID 0
#include "accumulate.glsl"

void main() {
    ivec2 q = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(q, imageSize(acc)))) return;
    accumulate_texel(q);
}
