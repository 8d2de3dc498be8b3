#version 460
// Seams (REFERENCE.md s. 3): fills texels outside every UV island (coverage 0) with the mean of the
// covered texels in a 5x5 window, keeping their coverage at 0, so bilinear lookups at island borders in
// the final pass do not fetch black. The lights' shadow visibility (irradiance.frag's out_visibility,
// read by the final pass's specular) is filled the same way, over the texels the irradiance covers.
//
// Both in place, and only over the 8x8 tiles gutter_tiles.comp listed once for the mesh (dispatched
// indirectly, one workgroup per listed tile; include/gutter.glsl): every other texel already holds
// what this pass would write (covered texels keep their values; an empty texel with nothing covered
// within 2 texels keeps the irradiance pass's clear values, colour 0 and visibility 1). The tile's
// window coverage comes with the list, so only covered texels are loaded and only empty ones
// stored: no texel is both read and written by different invocations (no race), and neither image
// needs a second copy.
//
// The covered texels of the tile and its 2-texel apron (12x12) are loaded once into shared memory,
// and every window is read from there. The apron clamps at the image's edges exactly as per-texel
// fetches would, and each window is summed in the same order (rows, then columns within a row), so
// the output is bit for bit what a pass over every texel writes (crates/skin-render/tests/dilate.rs).
// The visibility is not tiled: only empty texels need it, and only their covered neighbours', so an
// empty texel loads those from the image itself.
#include "gutter.glsl"
layout(local_size_x = GUTTER_TILE, local_size_y = GUTTER_TILE) in;
layout(set = 0, binding = 0, rgba16f) uniform image2D irradiance;
layout(set = 0, binding = 1, rgba8) uniform image2D visibility;
layout(set = 0, binding = 2, std430) readonly buffer Tiles { uint words[]; } tiles;

shared vec4 window[GUTTER_WINDOW * GUTTER_WINDOW];

void main() {
    ivec2 size = imageSize(irradiance);
    uint e = gutter_entry(gl_WorkGroupID.x);
    uint packed = tiles.words[e];
    ivec2 tile = ivec2(packed & 0xffffu, packed >> 16);
    uint mask[GUTTER_MASK_WORDS];
    for (uint w = 0u; w < GUTTER_MASK_WORDS; ++w) mask[w] = tiles.words[e + 1u + w];

    for (int i = int(gl_LocalInvocationIndex); i < GUTTER_WINDOW * GUTTER_WINDOW; i += GUTTER_TILE * GUTTER_TILE) {
        if ((mask[i / 32] & (1u << (i % 32))) != 0u) {
            ivec2 local = ivec2(i % GUTTER_WINDOW, i / GUTTER_WINDOW);
            window[i] = imageLoad(irradiance, gutter_texel(tile, local, size));
        }
    }
    barrier();

    ivec2 p = tile * GUTTER_TILE + ivec2(gl_LocalInvocationID.xy);
    if (any(greaterThanEqual(p, size))) return;
    ivec2 l = ivec2(gl_LocalInvocationID.xy) + GUTTER_APRON;
    int centre = l.y * GUTTER_WINDOW + l.x;
    if ((mask[centre / 32] & (1u << (centre % 32))) != 0u) return;   // covered: kept

    vec3 sum = vec3(0.0);
    vec4 vsum = vec4(0.0);
    float n = 0.0;
    for (int y = -GUTTER_APRON; y <= GUTTER_APRON; ++y)
        for (int x = -GUTTER_APRON; x <= GUTTER_APRON; ++x) {
            int i = centre + y * GUTTER_WINDOW + x;
            if ((mask[i / 32] & (1u << (i % 32))) != 0u) {
                sum += window[i].rgb;
                vsum += imageLoad(visibility, clamp(p + ivec2(x, y), ivec2(0), size - 1));
                n += 1.0;
            }
        }
    imageStore(irradiance, p, vec4(n > 0.0 ? sum / n : vec3(0.0), 0.0));
    // Nothing covered within 2 texels: no bilinear lookup of a covered point reads it.
    imageStore(visibility, p, n > 0.0 ? vsum / n : vec4(1.0));
}
