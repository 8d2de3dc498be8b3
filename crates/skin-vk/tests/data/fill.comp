#version 450
// Fills a storage image with a pattern the test recomputes on the CPU:
// rgba = (x * scale, y * scale, (x + y) % 2, scale).
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0, rgba32f) uniform writeonly image2D dst;
layout(push_constant) uniform Push { float scale; } pc;
void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = imageSize(dst);
    if (p.x >= size.x || p.y >= size.y) return;
    imageStore(dst, p, vec4(float(p.x) * pc.scale, float(p.y) * pc.scale, float((p.x + p.y) % 2), pc.scale));
}
