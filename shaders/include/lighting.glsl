// Lights, shadows and the Kelemen / Szirmay-Kalos specular (GPU Gems 3 ch. 14.3, REFERENCE.md s. 3).
#ifndef LIGHTING_GLSL
#define LIGHTING_GLSL
#include "frame.glsl"

// Unshadowed irradiance at normal incidence from light l at p, and the unit vector towards it.
vec3 light_irradiance(Light l, vec3 p, out vec3 to_light) {
    if (l.position_kind.w > 0.5) {
        to_light = normalize(l.position_kind.xyz);
        return l.radiance.rgb;                       // E = E0 cos(theta), cos applied by the caller
    }
    vec3 d = l.position_kind.xyz - p;
    float d2 = dot(d, d);
    to_light = d * inversesqrt(d2);
    return l.radiance.rgb / d2;                      // E = I cos(theta) / d^2
}

// Where p falls in light l's (translucent) shadow map: texture coordinate, and whether it is inside.
vec2 shadow_coord(Light l, vec3 p, out bool inside) {
    vec4 clip = l.view_proj * vec4(p, 1.0);
    vec3 ndc = clip.xyz / clip.w;
    inside = clip.w > 0.0 && all(lessThanEqual(abs(ndc.xy), vec2(1.0))) && ndc.z >= 0.0 && ndc.z <= 1.0;
    return ndc.xy * 0.5 + 0.5;
}

// Slope-scaled shadow bias (issue 9). Across the 3x3 taps, one shadow texel w apart, a surface at
// incidence theta to the light changes its distance from the light by w tan(theta) per texel, which
// at grazing incidence outgrows any constant bias (shadow acne: dark bands where the light grazes,
// along the terminators and the contours of the eyelids, nose and lips). So the bias grows by
// SHADOW_SLOPE_TEXELS w tan(theta), tan clamped at SHADOW_MAX_SLOPE (84 degrees) so that the bias
// stays bounded where N.L -> 0. Measured against exact ray casts on the head scan's irradiance
// (crates/skin-reference/examples/shadows.rs, both lights, 2048² maps): texels falsely shadowed
// (losing > 10 % of their direct light) 2258 -> 1264, at geometric cos < 0.1 1083 -> 303; texels
// that should be in shadow but gain light 5594 -> 5641. A slope factor of 2 (key light alone: 937
// falsely shadowed against 1016 at 1, from 2115) lets 243 more texels leak instead of 51.
const float SHADOW_SLOPE_TEXELS = 1.0;
const float SHADOW_MAX_SLOPE = 10.0;

// 3x3 percentage-closer filter on the TSM's stored distance (z, tsm_distance). 1 = lit. The lookup point is pushed
// off the surface along the geometric normal by 1.5 shadow texels (normal-offset shadows: on a plane
// a bias of 1.5 w / cos(theta) along the light), with the constant bias (shadow.x) plus the slope-scaled
// one above against acne, without detaching contact shadows.
float shadow_factor(Light l, sampler2D tsm, vec3 p, vec3 geometric_normal) {
    if (l.shadow.y < 0.5) return 1.0;
    vec3 ng = normalize(geometric_normal);
    vec3 to_light = l.position_kind.w > 0.5 ? normalize(l.position_kind.xyz) : normalize(l.position_kind.xyz - p);
    float c = abs(dot(ng, to_light));
    float tan_theta = min(sqrt(max(1.0 - c * c, 0.0)) / max(c, 1e-4), SHADOW_MAX_SLOPE);
    vec3 q = p + ng * (1.5 * l.shadow.w);
    bool inside;
    vec2 sc = shadow_coord(l, q, inside);
    if (!inside) return 1.0;
    float own = light_distance(l, q);
    float bias = l.shadow.x + SHADOW_SLOPE_TEXELS * tan_theta * l.shadow.w;
    // The 3x3 texels (i - 1 .. i + 1, j - 1 .. j + 1) around texel (i, j), the one sc falls in, as
    // four gathers of their stored distance (z): a gather at texel corner (a, b) returns texels
    // (a - 1, b), (a, b), (a, b - 1), (a - 1, b - 1) in x, y, z, w, so corners (i, j), (i + 2, j),
    // (i, j + 2) and (i + 2, j + 2) cover i - 1 .. i + 2 and the masks drop column and row i + 2
    // (9 of the 16). Where the map holds no surface it holds the far side of the depth range (the
    // shadow pass's clear), which lights every point in range. Four fetches a light instead of 9.
    vec2 n = vec2(textureSize(tsm, 0));
    vec2 corner = floor(sc * n);
    const vec4 MASK[4] = vec4[4](vec4(1.0), vec4(1.0, 0.0, 0.0, 1.0), vec4(0.0, 0.0, 1.0, 1.0), vec4(0.0, 0.0, 0.0, 1.0));
    float lit = 0.0;
    for (int c = 0; c < 4; ++c) {
        vec4 z = textureGather(tsm, (corner + 2.0 * vec2(c & 1, c >> 1)) / n, 2);
        vec4 d = l.depth_range.x + z * l.depth_range.y;   // tsm_distance of each
        lit += dot(MASK[c], vec4(lessThanEqual(vec4(own), d + bias)));
    }
    return lit / 9.0;
}

// Texture coordinate of (x, m) in [0, 1]^2 in a lookup table whose texels sit on both ends of each
// axis, texel i at i / (n - 1) (skin_render::tables::table_coord).
vec2 table_coord(sampler2D table, vec2 xm) {
    vec2 n = vec2(textureSize(table, 0));
    return (clamp(xm, 0.0, 1.0) * (n - 1.0) + 0.5) / n;
}

// Beckmann distribution PH(N.H, m), tabulated over (N.H, m) in [0, 1]^2 as the book stores it,
// t = 0.5 PH^0.1 (R16F; skin_render::tables::beckmann_table): PH = (2 t)^10.
float beckmann(sampler2D table, float ndoth, float m) {
    float x = 2.0 * texture(table, table_coord(table, vec2(ndoth, m))).r;
    float x2 = x * x, x8 = (x2 * x2) * (x2 * x2);
    return x8 * x2;
}

// Schlick's Fresnel with F0 = 0.028 for skin (eta 1.4).
float fresnel_schlick(float f0, float hdotv) { return f0 + (1.0 - f0) * pow(1.0 - hdotv, 5.0); }

// Kelemen / Szirmay-Kalos BRDF times cos: f = PH F / dot(h, h), h = L + V unnormalised; returns N.L f.
float kelemen_specular(sampler2D table, vec3 n, vec3 l, vec3 v, float m, float f0) {
    float ndotl = dot(n, l);
    if (ndotl <= 0.0) return 0.0;
    vec3 h = l + v;
    vec3 hn = normalize(h);
    float ph = beckmann(table, clamp(dot(n, hn), 0.0, 1.0), m);
    float f = fresnel_schlick(f0, clamp(dot(hn, v), 0.0, 1.0));
    return ndotl * max(ph * f / dot(h, h), 0.0);
}

// Energy left for the subsurface term after specular reflection (GPU Gems 3 ch. 14.3.2):
// 1 - rho_s * int f_r cos dw. `table` holds rho_dt(cos, m) = 1 - int f_r cos dw for rho_s = 1
// (skin_render::tables::rho_dt_table), so the factor is 1 - rho_s (1 - table).
// Clamped at 0: the book's PH has no 1/pi, so at grazing angles the lobe's albedo reaches pi F, more
// than 1 / rho_s once rho_s > 1 / pi (the head scan's 0.72 under its specular map).
float rho_dt(sampler2D table, float cos_theta, float m, float rho_s) {
    return max(1.0 - rho_s * (1.0 - texture(table, table_coord(table, vec2(cos_theta, m))).r), 0.0);
}

// albedo^e for the mix split (GPU Gems 3 ch. 14.5.2). GLSL leaves pow(0, 0) undefined (lavapipe
// returns 0), which would make a black texel swallow all the light scattered into it when e = 0.
vec3 albedo_power(vec3 albedo, float e) {
    return e > 0.0 ? pow(max(albedo, vec3(0.0)), vec3(e)) : vec3(1.0);
}

// Shading normal from a tangent-space normal map (OpenGL convention, +Y = +V), tangent.w = handedness.
vec3 shading_normal(sampler2D normal_map, vec2 tex, vec3 n, vec4 t) {
    vec3 N = normalize(n);
    vec3 T = normalize(t.xyz - N * dot(N, t.xyz));
    vec3 B = cross(N, T) * (t.w < 0.0 ? -1.0 : 1.0);
    vec3 m = texture(normal_map, tex).xyz * 2.0 - 1.0;
    return normalize(T * m.x + B * m.y + N * m.z);
}
#endif
