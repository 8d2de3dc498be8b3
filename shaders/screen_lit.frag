#version 460
// Screen-space method, pass 1 (Jimenez et al. 2009, 2015): the lit diffuse as the camera sees it, before
// scattering, with the same lighting as the texture-space irradiance pass (irradiance.frag): every light
// with its shadow, the environment (order-2 SH), the normal map, the energy the specular lobe leaves
// (rho_dt) and albedo^mix. Plus light through thin regions (Jimenez et al. 2010): the thickness d between
// this point and the light-facing surface from the light's shadow map, and the fraction T(d) of the
// profile's energy that crosses it. Also writes the view depth (mm) the blur scales its kernel by.
#include "frame.glsl"
#include "lighting.glsl"
#define SCREEN_BINDING 6
#include "screen.glsl"
layout(set = 0, binding = 1) uniform sampler2D tsm[MAX_LIGHTS];
layout(set = 0, binding = 2) uniform sampler2D albedo_map;
layout(set = 0, binding = 3) uniform sampler2D normal_map;
layout(set = 0, binding = 4) uniform sampler2D specular_map;
layout(set = 0, binding = 5) uniform sampler2D rho_dt_table;

layout(location = 0) in vec3 world_pos;
layout(location = 1) in vec3 world_normal;
layout(location = 2) in vec4 world_tangent;
layout(location = 3) in vec2 tex;
layout(location = 0) out vec4 out_diffuse;   // rgb: (E + E_thin T(d) / Rd) albedo^mix; a: 1 (skin)
layout(location = 1) out float out_depth;    // view depth, mm (0 where no skin was drawn)

layout(set = 0, binding = 7) uniform sampler2D transmission; // row i: Gaussian i's weight over t = d / (d + d0)

// The frame's light count (frame.counts.x) as a specialization constant, so that the loop over the
// lights has a fixed length (skin-render passes/screen.rs; as irradiance.frag, issue 12).
layout(constant_id = 0) const int LIGHTS = MAX_LIGHTS;

// Fraction of the light entering one side of a region of thickness d that leaves the other, per channel,
// with the texture-space path's thin-region model (skin_render::transmission, read as final.frag reads
// it): T(d) = sum_i w_i(d), the slab law of the material's T(r; d) for a physical material, the
// semi-infinite profile at the 3D distance, sum_i w_i e^(-d^2 / 2 v_i), for a table of Gaussians.
// (Jimenez et al. 2010 write e^(-d^2 / v_i) with their own variance convention.) The screen method blurs
// the total with its one kernel, where texture space spreads each w_i(d) by Gaussian i.
vec3 thin_region_transmittance(float d) {
    vec2 n = vec2(textureSize(transmission, 0));
    float x = (d / (d + TRANSMISSION_D0_MM) * (n.x - 1.0) + 0.5) / n.x;
    vec3 t = vec3(0.0);
    for (int i = 0; i < int(frame.counts.y); ++i) {
        t += texture(transmission, vec2(x, (float(i) + 0.5) / n.y)).rgb;
    }
    return t;
}

void main() {
    vec3 n = shading_normal(normal_map, tex, world_normal, world_tangent);
    vec3 ng = normalize(world_normal);
    float m = frame.material.y;
    float rho_s = frame.material.x * texture(specular_map, tex).r;
    bool specular = frame.flags.z > 0.5;

    vec3 irradiance = vec3(0.0);
    vec3 through = vec3(0.0);   // sum over lights of E_in T(d)
    for (int i = 0; i < LIGHTS; ++i) {
        Light l = frame.lights[i];
        vec3 to_light;
        vec3 e = light_irradiance(l, world_pos, to_light);
        float ndotl = max(dot(n, to_light), 0.0);
        float energy = specular ? rho_dt(rho_dt_table, ndotl, m, rho_s) : 1.0;
        irradiance += e * ndotl * energy * shadow_factor(l, tsm[i], world_pos, world_normal);

        // Thin regions: only a surface facing away from the light receives light through the object.
        // The light enters the light-facing surface at cos = -N.L (the two faces of a slab are
        // parallel), and crosses a path of (distance of this point from the light) - (the shadow map's
        // distance of the light-facing surface), looked up 1.5 shadow texels inside the surface so
        // that a grazing lookup does not find this surface itself. d <= 0 means the nearest surface
        // to the light is no nearer than this point: no light crossed the object to get here.
        float entry = -dot(ng, to_light);
        if (screen.params.z > 0.5 && l.shadow.y > 0.5 && entry > 0.0) {
            bool inside;
            vec2 sc = shadow_coord(l, world_pos - ng * (1.5 * l.shadow.w), inside);
            vec4 t = texture(tsm[i], sc);
            // Along the normal, as the slab law wants it: the light's path times the exit cosine,
            // the path kept where this face grazes the light (irradiance.frag).
            float d = (light_distance(l, world_pos) - tsm_distance(l, t)) * mix(1.0, entry, smoothstep(0.1, 0.3, entry));
            if (inside && t.w > 0.5 && d > 0.0) {
                float entry_energy = specular ? rho_dt(rho_dt_table, entry, m, rho_s) : 1.0;
                through += e * (entry * entry_energy) * thin_region_transmittance(d);
            }
        }
    }
    // Environment as order-2 SH (a constant radiance L gives E = pi L), unoccluded. The specular loss
    // is taken at the cosine-weighted mean incidence, cos = 2/3 (as irradiance.frag).
    float env_energy = specular ? rho_dt(rho_dt_table, 2.0 / 3.0, m, rho_s) : 1.0;
    irradiance += environment_irradiance(n) * env_energy;

    // The blur's kernel is normalised and the final pass multiplies by Rd, so the light through the
    // object goes in as E T(d) / Rd: after the final pass it is E T(d), spread by the kernel.
    vec3 rd = max(screen.rd.rgb, vec3(1e-20));
    vec3 albedo = texture(albedo_map, tex).rgb;
    out_diffuse = vec4((irradiance + through / rd) * albedo_power(albedo, frame.material.z), 1.0);
    // 1 / gl_FragCoord.w is the clip w, which a perspective projection makes the view depth.
    out_depth = 1.0 / gl_FragCoord.w;
}
