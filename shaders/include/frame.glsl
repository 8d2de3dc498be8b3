// Per-frame uniforms shared by every skin pass (std140; mirrored by skin_shaders::interface::FrameUniforms).
#ifndef FRAME_GLSL
#define FRAME_GLSL

#define MAX_LIGHTS 4
#define MAX_GAUSSIANS 8
const float PI = 3.14159265358979;

struct Light {
    vec4 position_kind;   // xyz: position (mm, point) or unit direction towards the light (directional); w: 0 point, 1 directional
    vec4 radiance;        // rgb: intensity W/sr (point) or irradiance at normal incidence (directional)
    mat4 view_proj;       // light camera for the shadow / translucent shadow map
    vec4 shadow;          // x: depth bias (mm), y: 1 if this light has a shadow map, z: 1/shadow_size, w: shadow texel (mm)
    vec4 depth_range;     // x: nearest distance the shadow map stores (mm), y: span above it (mm); it stores (d - x) / y
};

layout(std140, set = 0, binding = 0) uniform Frame {
    mat4 view_proj;       // camera
    vec4 camera_pos;      // xyz mm
    vec4 environment;     // rgb: mean environment radiance; w: the specular lobe's share of diffuse light per unit rho_s, (1 - <rho_dt>) / rho_s (final.frag)
    vec4 material;        // x: rho_s, y: Beckmann roughness m, z: mix, w: Fresnel F0
    vec4 flags;           // x: tsm, y: stretch, z: specular, w: seams (1 = on)
    vec4 counts;          // x: lights, y: gaussians, z: irradiance size (texels), w: mean texels per mm (stretch off)
    vec4 gaussians[MAX_GAUSSIANS]; // x: variance mm^2, yzw: weights r, g, b
    Light lights[MAX_LIGHTS];
    vec4 environment_sh[9]; // rgb: order-2 SH of the environment radiance (Ramamoorthi & Hanrahan 2001)
} frame;

// Distance of p from light l along its axis (mm): radial for a point light, planar for a directional
// one (relative to the origin plane; only differences matter). Shadow and irradiance passes agree on it.
float light_distance(Light l, vec3 p) {
    return l.position_kind.w > 0.5 ? -dot(p, l.position_kind.xyz) : distance(p, l.position_kind.xyz);
}

// Irradiance from the environment at unit normal n: sum_lm A_l L_lm Y_lm(n) (Ramamoorthi & Hanrahan
// 2001; skin_render::environment evaluates the same on the CPU).
vec3 environment_irradiance(vec3 n) {
    const float A0 = 3.14159265, A1 = 2.0943951, A2 = 0.78539816;
    vec3 e = A0 * 0.28209479 * frame.environment_sh[0].rgb;
    e += A1 * 0.48860251 * (n.y * frame.environment_sh[1].rgb + n.z * frame.environment_sh[2].rgb + n.x * frame.environment_sh[3].rgb);
    e += A2 * (1.09254843 * (n.x * n.y * frame.environment_sh[4].rgb + n.y * n.z * frame.environment_sh[5].rgb
                            + n.x * n.z * frame.environment_sh[7].rgb)
               + 0.31539157 * (3.0 * n.z * n.z - 1.0) * frame.environment_sh[6].rgb
               + 0.54627422 * (n.x * n.x - n.y * n.y) * frame.environment_sh[8].rgb);
    return max(e, vec3(0.0));
}

// A distance from light l (mm) as its shadow map stores it, in [0, 1] over the mesh's bounding
// box (RGBA16 UNORM: 2^-16 of the span, about 0.004 mm for a head), and back.
float tsm_encode_distance(Light l, float d) { return (d - l.depth_range.x) / l.depth_range.y; }
float tsm_distance(Light l, vec4 texel) { return l.depth_range.x + texel.z * l.depth_range.y; }

#endif
