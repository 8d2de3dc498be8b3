#version 460
// Irradiance in texture space (GPU Gems 3 ch. 14.4.1): every light with its shadow, the constant
// environment, the normal map, energy left after specular (rho_dt), and albedo^mix before scattering.
// Also writes, for the final pass, the translucent-shadow-map term: thickness through the object from the
// nearest light-facing surface and that surface's (u, v) (ch. 14.5.1).
#include "frame.glsl"
#include "lighting.glsl"
layout(set = 0, binding = 1) uniform sampler2D tsm[MAX_LIGHTS];
layout(set = 0, binding = 2) uniform sampler2D albedo_map;
layout(set = 0, binding = 3) uniform sampler2D normal_map;
layout(set = 0, binding = 4) uniform sampler2D specular_map;
layout(set = 0, binding = 5) uniform sampler2D rho_dt_table;

layout(location = 0) in vec3 world_pos;
layout(location = 1) in vec3 world_normal;
layout(location = 2) in vec4 world_tangent;
layout(location = 3) in vec2 tex;
layout(location = 0) out vec4 out_irradiance;   // rgb: E * albedo^mix; a: coverage
layout(location = 1) out vec4 out_tsm_term;     // x: thickness mm, yz: light-facing (u, v), w: weight (0 = none)

void main() {
    vec3 n = shading_normal(normal_map, tex, world_normal, world_tangent);
    float m = frame.material.y;
    float rho_s = frame.material.x * texture(specular_map, tex).r;
    bool specular = frame.flags.z > 0.5;

    vec3 irradiance = vec3(0.0);
    float thickness = 1e30;
    vec2 far_uv = vec2(0.0);
    float facing = 0.0;
    for (int i = 0; i < int(frame.counts.x); ++i) {
        Light l = frame.lights[i];
        vec3 to_light;
        vec3 e = light_irradiance(l, world_pos, to_light);
        float ndotl = max(dot(n, to_light), 0.0);
        float energy = specular ? rho_dt(rho_dt_table, ndotl, m, rho_s) : 1.0;
        irradiance += e * ndotl * energy * shadow_factor(l, tsm[i], world_pos, world_normal);

        // Only a surface that faces away from the light receives light through the object: where it
        // faces the light, it is itself the light-facing surface and the local blur already counts
        // all of it (otherwise the TSM's quantised (u, v) and depth add a noisy second copy, and a
        // directly lit point's zero thickness would hide another light's transmission).
        float away = smoothstep(0.0, 0.1, -dot(normalize(world_normal), to_light));
        if (frame.flags.x > 0.5 && l.shadow.y > 0.5 && away > 0.0) {
            bool inside;
            vec2 sc = shadow_coord(l, world_pos, inside);
            vec4 t = texture(tsm[i], sc);
            float d = max(light_distance(l, world_pos) - t.z, 0.0);
            if (inside && t.w > 0.5 && d < thickness) { thickness = d; far_uv = t.xy; facing = away; }
        }
    }
    // Environment as order-2 SH (a constant radiance L gives E = pi L), unoccluded. The specular loss
    // is taken at the cosine-weighted mean incidence, cos = 2/3.
    float env_energy = specular ? rho_dt(rho_dt_table, 2.0 / 3.0, m, rho_s) : 1.0;
    irradiance += environment_irradiance(n) * env_energy;

    vec3 albedo = texture(albedo_map, tex).rgb;
    out_irradiance = vec4(irradiance * albedo_power(albedo, frame.material.z), 1.0);
    out_tsm_term = thickness < 1e29 ? vec4(thickness, far_uv, facing) : vec4(0.0);
}
