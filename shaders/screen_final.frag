#version 460
// Screen-space method, pass 4: the skin as the camera sees it, as the texture-space final pass
// (final.frag) does it but with the scattered light read from the blurred screen-space diffuse at this
// pixel: Rd times the normalised blur, albedo^(1-mix), rho_dt on the way out (normalised, as final.frag), and the Kelemen /
// Szirmay-Kalos specular. Output: linear radiance.
#include "frame.glsl"
#include "lighting.glsl"
#define SCREEN_BINDING 8
#include "screen.glsl"
layout(set = 0, binding = 1) uniform sampler2D blurred;   // screen_blurred, read at this pixel
layout(set = 0, binding = 2) uniform sampler2D albedo_map;
layout(set = 0, binding = 3) uniform sampler2D normal_map;
layout(set = 0, binding = 4) uniform sampler2D specular_map;
layout(set = 0, binding = 5) uniform sampler2D beckmann_table;
layout(set = 0, binding = 6) uniform sampler2D rho_dt_table;
layout(set = 0, binding = 7) uniform sampler2D tsm[MAX_LIGHTS];

// The frame's light count (frame.counts.x) as a specialization constant, so that the loop over the
// lights has a fixed length (skin-render passes/screen.rs; as irradiance.frag, issue 12).
layout(constant_id = 0) const int LIGHTS = MAX_LIGHTS;

layout(location = 0) in vec3 world_pos;
layout(location = 1) in vec3 world_normal;
layout(location = 2) in vec4 world_tangent;
layout(location = 3) in vec2 tex;
layout(location = 0) out vec4 out_radiance;

void main() {
    vec3 diffuse = screen.rd.rgb * texelFetch(blurred, ivec2(gl_FragCoord.xy), 0).rgb;
    vec3 albedo = texture(albedo_map, tex).rgb;
    diffuse *= albedo_power(albedo, 1.0 - frame.material.z);

    vec3 n = shading_normal(normal_map, tex, world_normal, world_tangent);
    vec3 v = normalize(frame.camera_pos.xyz - world_pos);
    float m = frame.material.y;
    float rho_s = frame.material.x * texture(specular_map, tex).r;
    vec3 radiance = diffuse / PI;
    if (frame.flags.z > 0.5) {
        // Exit factor normalised by its cosine-weighted mean, as in final.frag (which has the
        // argument): the profile's Rd already counts only the light that left.
        float exit_mean = max(1.0 - rho_s * frame.environment.w, 1e-3);
        radiance *= rho_dt(rho_dt_table, dot(n, v), m, rho_s) / exit_mean;
        for (int i = 0; i < LIGHTS; ++i) {
            Light l = frame.lights[i];
            vec3 to_light;
            vec3 e = light_irradiance(l, world_pos, to_light);
            float s = kelemen_specular(beckmann_table, n, to_light, v, m, frame.material.w);
            radiance += e * (rho_s * s * shadow_factor(l, tsm[i], world_pos, world_normal));
        }
    }
    out_radiance = vec4(radiance, 1.0);
}
