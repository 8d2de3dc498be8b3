// The screen-space method's uniform block (std140; mirrored by skin_shaders::interface::ScreenUniforms,
// filled by skin_render::screen_kernel): the separable kernel of Jimenez et al. 2015, built from the
// material's sum of Gaussians, and the camera's focal length in pixels. Define SCREEN_BINDING first.
#ifndef SCREEN_GLSL
#define SCREEN_GLSL

#ifndef MAX_GAUSSIANS
#define MAX_GAUSSIANS 8
#endif
#define SCREEN_SIDE_TAPS 12

layout(std140, set = 0, binding = SCREEN_BINDING) uniform Screen {
    vec4 params;                 // x: focal length px (pixels per mm at a view depth of 1 mm), y: Gaussians, z: transmission on
    vec4 rd;                     // rgb: total diffuse reflectance Rd = sum of the weights
    vec4 inv_two_variance[MAX_GAUSSIANS / 4]; // 1 / (2 v_i), four per vec4
    vec4 taps[SCREEN_SIDE_TAPS + 1];          // rgb: normalised weight, a: offset mm (0: the centre)
    vec4 shares[(SCREEN_SIDE_TAPS + 1) * MAX_GAUSSIANS]; // [k * MAX_GAUSSIANS + i].rgb: Gaussian i's share of tap k
} screen;

float screen_inv_two_variance(int i) { return screen.inv_two_variance[i / 4][i % 4]; }

#endif
