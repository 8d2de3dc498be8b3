#version 460
// Seams (REFERENCE.md s. 3): fills texels outside every UV island (coverage 0) with the mean of the
// covered texels in a 5x5 window, keeping their coverage at 0, so bilinear lookups at island borders in
// the final pass do not fetch black.
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D src;
layout(set = 0, binding = 1, rgba16f) uniform writeonly image2D dst;

void main() {
    ivec2 size = imageSize(dst);
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, size))) return;
    vec4 c = texelFetch(src, p, 0);
    if (c.a <= 0.0) {
        vec3 sum = vec3(0.0);
        float n = 0.0;
        for (int y = -2; y <= 2; ++y)
            for (int x = -2; x <= 2; ++x) {
                vec4 s = texelFetch(src, clamp(p + ivec2(x, y), ivec2(0), size - 1), 0);
                if (s.a > 0.0) { sum += s.rgb; n += 1.0; }
            }
        c = vec4(n > 0.0 ? sum / n : vec3(0.0), 0.0);
    }
    imageStore(dst, p, c);
}
