#version 460
// One separable pass of the blur chain (GPU Gems 3 ch. 14.4.3): a 7-tap Gaussian of standard deviation
// sigma_mm along U or V, its step in texels corrected by the stretch map (texels per mm). Variances add,
// so blurring texture i-1 by v_i - v_(i-1) gives texture i. With coverage on, taps outside the mesh's UV
// islands (alpha = 0) are dropped and the rest renormalised, so empty texture space does not bleed in.
// Alpha out is the blurred coverage.
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D src;
layout(set = 0, binding = 1) uniform sampler2D stretch;
layout(set = 0, binding = 2, rgba16f) uniform writeonly image2D dst;
layout(push_constant) uniform Push {
    vec2 direction;          // (1, 0) for U, (0, 1) for V
    float sigma_mm;
    float texels_per_mm;     // used when the stretch map is off
    uint flags;              // bit 0: use stretch map, bit 1: coverage-aware, bit 2: dense (sharp input)
} push;

// Unit-sigma taps at -3..3 (REFERENCE.md s. 2). Their variance is sum w k^2 / sum w = 1.0789, so the
// step is sigma / sqrt(1.0789) to make each pass add exactly sigma^2.
const float W[4] = float[4](0.383, 0.242, 0.061, 0.006);
const float STEP_SCALE = 0.962746;

void main() {
    ivec2 size = imageSize(dst);
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, size))) return;
    vec2 uv = (vec2(p) + 0.5) / vec2(size);

    float tpm = push.texels_per_mm;
    if ((push.flags & 1u) != 0u) {
        vec2 s = texture(stretch, uv).xy;
        tpm = dot(s, push.direction);
        if (!(tpm > 0.0)) tpm = push.texels_per_mm;   // empty stretch texel: fall back to the mean
    }
    bool coverage = (push.flags & 2u) != 0u;
    float sigma_texels = push.sigma_mm * tpm;
    vec4 centre = texture(src, uv);
    vec3 sum = vec3(0.0);
    float wsum = 0.0;
    float coverage_sum = 0.0, plain_sum = 0.0;   // the blurred coverage, carried to the next pass
    if ((push.flags & 4u) != 0u && sigma_texels * STEP_SCALE > 1.0) {
        // Dense kernel for a sharp input (the first pass reads the unblurred irradiance): seven taps
        // more than a texel apart would sample its texel-sharp edges as a staircase. Sampled Gaussian
        // over +-3.5 sigma with taps at most a texel apart (at most 2 x 24 + 1), positions rescaled so
        // that the discrete kernel's variance is exactly sigma^2.
        int n = min(int(ceil(3.5 * sigma_texels)), 24);
        float h = 3.5 * sigma_texels / float(n);
        float m0 = 0.0, m2 = 0.0;
        for (int k = 1; k <= n; ++k) {
            float w = exp(-0.5 * float(k * k) * h * h / (sigma_texels * sigma_texels));
            m0 += w;
            m2 += w * float(k * k) * h * h;
        }
        h *= sigma_texels * inversesqrt(2.0 * m2 / (1.0 + 2.0 * m0));
        vec2 step_uv = push.direction * h / vec2(size);
        float inv2s2 = 0.5 / (sigma_texels * sigma_texels);
        float h0 = 3.5 * sigma_texels / float(n);
        for (int k = -n; k <= n; ++k) {
            vec4 s = k == 0 ? centre : texture(src, uv + float(k) * step_uv);
            // Same weights as above (a function of k), only the positions were stretched.
            float g = exp(-float(k * k) * h0 * h0 * inv2s2);
            float w = g * (coverage ? s.a : 1.0);
            sum += w * s.rgb;
            wsum += w;
            coverage_sum += g * s.a;
            plain_sum += g;
        }
    } else {
        vec2 step_uv = push.direction * (sigma_texels * STEP_SCALE) / vec2(size);
        for (int k = -3; k <= 3; ++k) {
            vec4 s = k == 0 ? centre : texture(src, uv + float(k) * step_uv);
            float w = W[abs(k)] * (coverage ? s.a : 1.0);
            sum += w * s.rgb;
            wsum += w;
            coverage_sum += W[abs(k)] * s.a;
            plain_sum += W[abs(k)];
        }
    }
    vec3 result = wsum > 0.0 ? sum / wsum : vec3(0.0);
    // Alpha out = the blurred coverage (not the centre's): the next pass then weights by it, so U then V
    // is the 2D normalised convolution G * (rgb a) / G * a (cpu_reference::coverage_blur), chains compose,
    // and texels just outside an island get the island's values instead of black, which the final
    // pass's bilinear lookups at UV seams would otherwise mix in (a dark line along every seam).
    imageStore(dst, p, vec4(result, coverage_sum / plain_sum));
}
