#version 460
// One pass of the skin's blur chain as blur_chain.comp computes it, its taps read from a
// workgroup-shared tile of the input line (include/blur_tiled.glsl; `Renderer::set_tiled_blur`).
#define BLUR_CHAIN 1
#include "blur_tiled.glsl"
