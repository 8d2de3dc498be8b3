#version 460
// Irradiance in texture space (GPU Gems 3 ch. 14.4.1): every light with its shadow, the constant
// environment, the normal map, energy left after specular (rho_dt), and albedo^mix before scattering.
// Also writes what the blur chain and the final pass need from the same raster:
// - the stretch map (ch. 14.4.2): texels per mm along U and V, from the derivatives of the world
//   position across texels, with the thickness through the object beside it, so that the chain
//   blurs both along with the irradiance;
// - the translucent-shadow-map term (ch. 14.5.1): thickness from the nearest light-facing surface
//   (along this surface's normal: the light's path through the object times -N.L), that surface's
//   (u, v), and how far this surface faces away from the light;
// - each light's shadow visibility (shadow_factor, the 3x3 PCF), for the final pass's specular
//   (issue 12: one bilinear fetch there instead of 9 shadow-map fetches per light per pixel).
#include "frame.glsl"
#include "lighting.glsl"
layout(set = 0, binding = 1) uniform sampler2D tsm[MAX_LIGHTS];
layout(set = 0, binding = 2) uniform sampler2D albedo_map;
layout(set = 0, binding = 3) uniform sampler2D normal_map;
layout(set = 0, binding = 4) uniform sampler2D specular_map;
layout(set = 0, binding = 5) uniform sampler2D rho_dt_table;

// The frame's light count (frame.counts.x) as a specialization constant, so that the loop over the
// lights has a fixed length (skin-render passes/irradiance.rs; issue 12).
layout(constant_id = 0) const int LIGHTS = MAX_LIGHTS;

layout(location = 0) in vec3 world_pos;
layout(location = 1) in vec3 world_normal;
layout(location = 2) in vec4 world_tangent;
layout(location = 3) in vec2 tex;
layout(location = 0) out vec4 out_irradiance;   // rgb: E * albedo^mix; a: coverage
layout(location = 1) out vec4 out_stretch;      // xy: texels per mm along U, V; z: thickness mm; w: its weight
layout(location = 2) out vec4 out_tsm_term;     // x: thickness / range, yz: light-facing (u, v), w: weight (0 = none)
layout(location = 3) out vec4 out_visibility;   // component i: light i's shadow_factor (1 past the frame's lights)
// RGBA16 UNORM (or RGBA32F where unsupported): the thickness over this range, clamped to 1
// (skin_render::formats::TSM_TERM_THICKNESS_RANGE_MM; the final pass reads only (u, v) and w).
const float TSM_TERM_THICKNESS_RANGE_MM = 100.0;

void main() {
    // Texels per mm: s / |d(world position) / d(texel)| (REFERENCE.md s. 3; s = 1 texel), taken in
    // uniform control flow. The length, not one component: U and V need not follow world axes.
    vec2 texels_per_mm = 1.0 / max(vec2(length(dFdx(world_pos)), length(dFdy(world_pos))), vec2(1e-6));
    vec3 n = shading_normal(normal_map, tex, world_normal, world_tangent);
    float m = frame.material.y;
    float rho_s = frame.material.x * texture(specular_map, tex).r;
    bool specular = frame.flags.z > 0.5;

    vec3 irradiance = vec3(0.0);
    float thickness = 1e30;
    vec2 far_uv = vec2(0.0);
    float facing = 0.0;
    // RGBA8 UNORM (MAX_LIGHTS = 4): a 9-tap PCF value k / 9 is stored to within 1/510.
    vec4 visibility = vec4(1.0);
    for (int i = 0; i < LIGHTS; ++i) {
        Light l = frame.lights[i];
        vec3 to_light;
        vec3 e = light_irradiance(l, world_pos, to_light);
        float ndotl = max(dot(n, to_light), 0.0);
        float energy = specular ? rho_dt(rho_dt_table, ndotl, m, rho_s) : 1.0;
        float shadow = shadow_factor(l, tsm[i], world_pos, world_normal);
        visibility[i] = shadow;
        irradiance += e * ndotl * energy * shadow;

        // Only a surface that faces away from the light receives light through the object: where it
        // faces the light, it is itself the light-facing surface and the local blur already counts
        // all of it (otherwise the TSM's quantised (u, v) and depth add a noisy second copy, and a
        // directly lit point's zero thickness would hide another light's transmission).
        float exit_cos = -dot(normalize(world_normal), to_light);
        float away = smoothstep(0.0, 0.1, exit_cos);
        if (frame.flags.x > 0.5 && l.shadow.y > 0.5 && away > 0.0) {
            bool inside;
            vec2 sc = shadow_coord(l, world_pos, inside);
            vec4 t = texture(tsm[i], sc);
            // d <= 0: the nearest TSM texel holds a surface no nearer the light than this point (a
            // depth jump in light space, such as the cheek seen past the nose or the eyeball past
            // the eyelid, or this surface itself at a grazing angle). No light crossed the object to
            // get here. Clamped to 0 instead, it gave every Gaussian a weight of 1 at a far (u, v):
            // the whole diffuse light of another surface, as specks along the terminators.
            // The slab law T(rho; d) wants the thickness along the normal, the TSM gives the length
            // of the light's path through the object: for a slab whose faces are parallel, the path
            // times the cosine at this (exit) face, d = path (-N.L) (the reference's depth along the
            // receiving point's normal, skin-reference README "Light through thin regions"). Where
            // this face grazes the light (-N.L < 0.1) the path is a sliver past a silhouette, not a
            // slab (the reference's far-side test fails there: the two normals do not point apart,
            // and it sums R at the 3D distance, the path), so the path is kept, blended to the
            // slab's thickness by -N.L = 0.3 (without it, path (-N.L) -> 0 at the terminator made
            // 861 pixels of the head scan over 2x brighter, tests/render_head_tsm.rs).
            float slab = mix(1.0, exit_cos, smoothstep(0.1, 0.3, exit_cos));
            float d = (light_distance(l, world_pos) - tsm_distance(l, t)) * slab;
            if (inside && t.w > 0.5 && d > 0.0 && d < thickness) { thickness = d; far_uv = t.xy; facing = away; }
        }
    }
    // Environment as order-2 SH (a constant radiance L gives E = pi L), unoccluded. The specular loss
    // is taken at the cosine-weighted mean incidence, cos = 2/3.
    float env_energy = specular ? rho_dt(rho_dt_table, 2.0 / 3.0, m, rho_s) : 1.0;
    irradiance += environment_irradiance(n) * env_energy;

    vec3 albedo = texture(albedo_map, tex).rgb;
    out_irradiance = vec4(irradiance * albedo_power(albedo, frame.material.z), 1.0);
    bool through = thickness < 1e29;
    out_tsm_term = through ? vec4(min(thickness / TSM_TERM_THICKNESS_RANGE_MM, 1.0), far_uv, facing) : vec4(0.0);
    out_stretch = vec4(texels_per_mm, through ? thickness : 0.0, through ? facing : 0.0);
    out_visibility = visibility;
}
