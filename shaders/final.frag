#version 460
// Final pass (GPU Gems 3 ch. 14.4.4 and 14.5): the weighted sum of the Gaussian-blurred irradiance
// textures per channel, light through thin regions from the translucent shadow maps, albedo^(1-mix),
// rho_dt on the way out (normalised: see main()), and the Kelemen / Szirmay-Kalos specular. Output:
// linear radiance.
#include "frame.glsl"
#include "lighting.glsl"
#include "transmission.glsl"
layout(set = 0, binding = 1) uniform sampler2D blurred[MAX_GAUSSIANS]; // [0] irradiance, [i] after Gaussian i+1
layout(set = 0, binding = 2) uniform sampler2D tsm_term;
layout(set = 0, binding = 3) uniform sampler2D albedo_map;
layout(set = 0, binding = 4) uniform sampler2D normal_map;
layout(set = 0, binding = 5) uniform sampler2D specular_map;
layout(set = 0, binding = 6) uniform sampler2D beckmann_table;
layout(set = 0, binding = 7) uniform sampler2D rho_dt_table;
layout(set = 0, binding = 8) uniform sampler2D tsm[MAX_LIGHTS];
layout(set = 0, binding = 9) uniform sampler2D stretch[MAX_GAUSSIANS]; // xy: texels per mm, z: thickness mm; [i] blurred like blurred[i]
layout(set = 0, binding = 10) uniform sampler2D transmission; // row i: Gaussian i's weight over t = d / (d + d0)
layout(set = 0, binding = 11) uniform sampler2D accumulated; // rgb: the diffuse sum accumulate.comp built during the chain
layout(set = 0, binding = 12) uniform sampler2D shadow_visibility; // component i: light i's shadow_factor in texture space
// Fixed per pipeline (skin_shaders::interface::FinalVariant), so that the path not taken is
// compiled out: llvmpipe runs both sides of a branch under a lane mask (issue 12).
// true: `diffuse` is read from `accumulated` (bindings 1, 2, 9 unused); false: summed here.
layout(constant_id = 0) const bool ACCUMULATED = true;
// true: the specular's shadows from `shadow_visibility` (binding 8 unused); false: PCF here.
layout(constant_id = 1) const bool TEXTURE_SHADOWS = true;
// The frame's light count (frame.counts.x), so that the specular's loops have a fixed length.
layout(constant_id = 2) const int LIGHTS = MAX_LIGHTS;

layout(location = 0) in vec3 world_pos;
layout(location = 1) in vec3 world_normal;
layout(location = 2) in vec4 world_tangent;
layout(location = 3) in vec2 tex;
layout(location = 0) out vec4 out_radiance;

// The weighted sum of the chain and the light through thin regions, from the chain's textures (the
// frame without accumulation; with it, accumulate.comp has added the same terms per texel).
vec3 chain_sum() {
    int count = int(frame.counts.y);
    vec3 diffuse = vec3(0.0);
    for (int i = 0; i < count; ++i) diffuse += frame.gaussians[i].yzw * texture(blurred[i], tex).rgb;

    // Translucent shadow maps (ch. 14.5): light through a region of thickness d is blurred texture i at
    // the light-facing (u, v), weighted by w_i(d): the slab law, T(r; d) = sum_i w_i(d) G(v_i, r)
    // (transmission_weight). Faded out where that (u, v) is within a few sigma of this point, which the
    // local sum already counts. Each Gaussian takes the thickness blurred over its own footprint
    // (stretch[i].z; ch. 14.5.1: "high-frequency changes in depth can cause artifacts").
    vec4 term = texture(tsm_term, tex);
    if (frame.flags.x > 0.5 && term.w > 0.0) {
        vec2 tpm = max(texture(stretch[0], tex).xy, vec2(1e-3));
        float dist_mm = length((term.yz - tex) * frame.counts.z / tpm);
        for (int i = 0; i < count; ++i) {
            float v = frame.gaussians[i].x;
            float d = texture(stretch[i], tex).z;
            float fade = transmission_fade(dist_mm, v);
            diffuse += transmission_weight(transmission, i, d) * (fade * term.w) * texture(blurred[i], term.yz).rgb;
        }
    }
    return diffuse;
}

void main() {
    vec3 diffuse = ACCUMULATED ? texture(accumulated, tex).rgb : chain_sum();
    vec3 albedo = texture(albedo_map, tex).rgb;
    diffuse *= albedo_power(albedo, 1.0 - frame.material.z);

    vec3 n = shading_normal(normal_map, tex, world_normal, world_tangent);
    vec3 v = normalize(frame.camera_pos.xyz - world_pos);
    float m = frame.material.y;
    float rho_s = frame.material.x * texture(specular_map, tex).r;
    vec3 radiance = diffuse / PI;
    if (frame.flags.z > 0.5) {
        // Exit (ch. 14.3.2; the seed's S_d = (1/pi) rho_dt(x_i, w_i) R(r) rho_dt(x_o, w_o), Donner &
        // Jensen 2005). `diffuse` is already the exitance M: the profile's Rd = sum_i w_i counts the
        // flux that LEFT through the boundary per unit flux that entered (the dipole's and
        // multipole's boundary condition A, the Monte Carlo's photons counted as they cross out,
        // skin-profile README "From a photon entering to radiance leaving"), so the exit loss is
        // integrated over directions in it already; what the lobe turns back on the way out stays
        // in the skin and is part of that internal reflection. rho_dt(N.V) as it stands would
        // send M 2 int rho_dt(mu) mu dmu out, not M (0.973 M for rho_s 0.18, m 0.3): the boundary
        // twice. So rho_dt(N.V) is kept as the angular shape only, divided by its cosine-weighted
        // mean <rho_dt> = 2 int rho_dt(mu) mu dmu = 1 - rho_s (1 - <table>), so that
        // int L cos dw = M exactly (a plane under uniform light sends Rd E_in out, E_in the light
        // the entry factor let in). frame.environment.w is (1 - <rho_dt>) / rho_s of the
        // material's rho_s (exact for this texel's rho_s wherever rho_dt is not clamped).
        float exit_mean = max(1.0 - rho_s * frame.environment.w, 1e-3);
        radiance *= rho_dt(rho_dt_table, dot(n, v), m, rho_s) / exit_mean;
        // Each light's shadow: the irradiance pass's shadow_factor at the texels around this
        // pixel's (u, v), bilinearly (dilated into the gutters with seams on), one fetch for all
        // lights (issue 12); or the same 3x3 PCF at this pixel's own position, 9 fetches a light.
        // Two loops, one per TEXTURE_SHADOWS variant, so that the texture-space one holds no
        // shadow-map code at all.
        if (TEXTURE_SHADOWS) {
            vec4 visibility = texture(shadow_visibility, tex);
            for (int i = 0; i < LIGHTS; ++i) {
                Light l = frame.lights[i];
                vec3 to_light;
                vec3 e = light_irradiance(l, world_pos, to_light);
                float s = kelemen_specular(beckmann_table, n, to_light, v, m, frame.material.w);
                radiance += e * (rho_s * s * visibility[i]);
            }
        } else {
            for (int i = 0; i < LIGHTS; ++i) {
                Light l = frame.lights[i];
                vec3 to_light;
                vec3 e = light_irradiance(l, world_pos, to_light);
                float s = kelemen_specular(beckmann_table, n, to_light, v, m, frame.material.w);
                radiance += e * (rho_s * s * shadow_factor(l, tsm[i], world_pos, world_normal));
            }
        }
    }
    out_radiance = vec4(radiance, 1.0);
}
