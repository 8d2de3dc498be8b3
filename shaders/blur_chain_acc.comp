#version 460
// The U pass of a blur-chain step (blur_chain.comp) with chain texture i's share of the final pass's
// diffuse sum added at each of its output texels (issue 12; passes/accumulate.rs): where the U pass's
// output grid is the accumulation image's (full resolution, not halving), it already reads B_i and S_i
// around every texel q, so it also does acc(q) += w_i B_i(q) + [tsm] ... (include/accumulate.glsl)
// instead of a pass of its own. The rendered stretch (ACC_STRETCH0, read by the first share only) is
// binding 1: the first share is texture 0's, whose stretch is the rendered one.
#define BLUR_CHAIN 1
#define BLUR_ACCUMULATE 1
#include "blur_pass.glsl"
