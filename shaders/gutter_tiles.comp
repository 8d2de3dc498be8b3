#version 460
// Seams, once per mesh and irradiance size (passes/seams.rs; the layout in include/gutter.glsl):
// lists the 8x8 tiles of the irradiance texture where dilate.comp has work, those with an empty
// texel (coverage 0) of their own and a covered one within their 12x12 window, each with its
// window's coverage. A tile without both writes nothing in the dilation that a listed tile would
// not: its empty texels keep the irradiance pass's clear values, colour 0 and visibility 1, which
// is what the dilation stores where no covered texel lies within 2 texels.
//
// The header must be zero before (passes/seams.rs fills the buffer); the first workgroup sets
// the dispatch's y and z to 1 and every listed tile adds one to x.
#include "gutter.glsl"
layout(local_size_x = GUTTER_TILE, local_size_y = GUTTER_TILE) in;
layout(set = 0, binding = 0) uniform sampler2D irradiance;   // a: coverage
layout(set = 0, binding = 1, std430) buffer Tiles { uint words[]; } tiles;

shared uint window_mask[GUTTER_MASK_WORDS];
shared uint own_empty;

void main() {
    ivec2 size = textureSize(irradiance, 0);
    ivec2 tile = ivec2(gl_WorkGroupID.xy);
    uint li = gl_LocalInvocationIndex;
    if (li < GUTTER_MASK_WORDS) window_mask[li] = 0u;
    if (li == 0u) own_empty = 0u;
    barrier();

    for (int i = int(li); i < GUTTER_WINDOW * GUTTER_WINDOW; i += GUTTER_TILE * GUTTER_TILE) {
        ivec2 local = ivec2(i % GUTTER_WINDOW, i / GUTTER_WINDOW);
        bool covered = texelFetch(irradiance, gutter_texel(tile, local, size), 0).a > 0.0;
        if (covered) atomicOr(window_mask[i / 32], 1u << (i % 32));
        // The tile's own texels (inside the image: the last tiles of a size no multiple of 8
        // overhang it, and the clamp repeats the edge there).
        ivec2 own = tile * GUTTER_TILE + local - GUTTER_APRON;
        bool is_own = all(greaterThanEqual(local, ivec2(GUTTER_APRON)))
                   && all(lessThan(local, ivec2(GUTTER_APRON + GUTTER_TILE)))
                   && all(lessThan(own, size));
        if (is_own && !covered) atomicOr(own_empty, 1u);
    }
    barrier();

    if (li != 0u) return;
    uint any_covered = 0u;
    for (uint w = 0u; w < GUTTER_MASK_WORDS; ++w) any_covered |= window_mask[w];
    if (tile == ivec2(0)) {
        tiles.words[1] = 1u;
        tiles.words[2] = 1u;
    }
    if (own_empty == 0u || any_covered == 0u) return;
    uint e = gutter_entry(atomicAdd(tiles.words[0], 1u));
    tiles.words[e] = uint(tile.x) | (uint(tile.y) << 16);
    for (uint w = 0u; w < GUTTER_MASK_WORDS; ++w) tiles.words[e + 1u + w] = window_mask[w];
}
