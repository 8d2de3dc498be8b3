#version 460
// One pass of the lean blur chain with translucent shadow maps (`[render] lean_chain`, issue 12;
// passes/blur_chain.rs): blur_chain.comp, but on the fixed seven-tap loop the stretch-and-thickness
// texture is read at three of the seven taps, with weights that keep its variance sigma^2
// (include/blur_pass.glsl, BLUR_CHAIN_SPARSE).
#define BLUR_CHAIN 1
#define BLUR_CHAIN_SPARSE 1
#include "blur_pass.glsl"
