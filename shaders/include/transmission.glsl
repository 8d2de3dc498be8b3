// The thin-region weights (skin_render::transmission), shared by final.frag and accumulate.comp.
#ifndef TRANSMISSION_GLSL
#define TRANSMISSION_GLSL

// Weight (RGB) of Gaussian i's blurred irradiance at the light-facing (u, v) for light through d mm of
// the object (skin_render::transmission): the slab law of the material's T(r; d) fitted onto its
// variances, or for a table of Gaussians the semi-infinite profile at a distance, w_i e^(-d^2 / 2 v_i).
// Texels at t = j / (n - 1) along t = d / (d + d0), read linearly; rows at their centres.
vec3 transmission_weight(sampler2D table, int i, float d) {
    vec2 n = vec2(textureSize(table, 0));
    float t = d / (d + TRANSMISSION_D0_MM);
    return texture(table, vec2((t * (n.x - 1.0) + 0.5) / n.x, (float(i) + 0.5) / n.y)).rgb;
}

// How much of the light through the object a Gaussian of variance v mm^2 takes when the light-facing
// (u, v) is dist_mm from this point: none within a sigma (the local sum already counts that light),
// all beyond three (ch. 14.5; final.frag).
float transmission_fade(float dist_mm, float v) {
    return smoothstep(1.0, 3.0, dist_mm * inversesqrt(v));
}

#endif
