// The seams' gutter tiles (passes/seams.rs): which GUTTER_TILE² (8x8) tiles of the irradiance
// texture dilate.comp fills, built once per mesh and irradiance size by gutter_tiles.comp, since
// the UV islands' coverage (the UV-space raster) does not change while the mesh deforms.
//
// The buffer, in u32 words: GUTTER_HEADER_WORDS of header, the VkDispatchIndirectCommand dilate
// runs by (x = the number of listed tiles, y = z = 1) and a pad word; then per listed tile
// GUTTER_ENTRY_WORDS words: the tile (x | y << 16, in tiles) and the coverage of its window (the
// tile and the dilation's GUTTER_APRON = 2 texel apron, GUTTER_WINDOW² = 12x12 texels, each
// clamped to the image's edge as the dilation reads it), bit i % 32 of word i / 32 for window
// texel i = GUTTER_WINDOW y + x. The sizes are skin_shaders::constants' defines.
#ifndef GUTTER_GLSL
#define GUTTER_GLSL

const int GUTTER_WINDOW = GUTTER_TILE + 2 * GUTTER_APRON;
const uint GUTTER_MASK_WORDS = GUTTER_ENTRY_WORDS - 1u;

// The first word of listed tile `index`.
uint gutter_entry(uint index) {
    return GUTTER_HEADER_WORDS + GUTTER_ENTRY_WORDS * index;
}

// The window's texel `local` (0..GUTTER_WINDOW on each axis) of the tile at `tile`, clamped to the image.
ivec2 gutter_texel(ivec2 tile, ivec2 local, ivec2 size) {
    return clamp(tile * GUTTER_TILE - GUTTER_APRON + local, ivec2(0), size - 1);
}
#endif
