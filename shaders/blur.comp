#version 460
// One pass of a separable Gaussian blur of variance exactly sigma^2 along U or V, stretch-corrected
// and coverage-aware on request (the proof frame and tools; include/blur_pass.glsl has the kernels).
#include "blur_pass.glsl"
