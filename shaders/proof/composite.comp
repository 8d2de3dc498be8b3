#version 460
// Proof frame composite: the sharp frame plus half its blur (a bloom-like mix).
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D sharp;
layout(set = 0, binding = 1) uniform sampler2D blurred;
layout(set = 0, binding = 2, rgba16f) uniform writeonly image2D dst;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, imageSize(dst)))) return;
    imageStore(dst, p, texelFetch(sharp, p, 0) + 0.5 * texelFetch(blurred, p, 0));
}
