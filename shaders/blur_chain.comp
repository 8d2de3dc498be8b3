#version 460
// One pass of the skin's blur chain (GPU Gems 3 ch. 14.4.3): the irradiance blurred along U or V by a
// Gaussian of variance exactly sigma^2, and with it the stretch-and-thickness texture, which this pass
// reads for its tap spacing (include/blur_pass.glsl).
#define BLUR_CHAIN 1
#include "blur_pass.glsl"
