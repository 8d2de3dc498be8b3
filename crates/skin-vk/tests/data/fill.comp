#version 450
// Fills a storage image with a pattern the test recomputes on the CPU:
// rgba = (x * scale + OFFSET, y * scale, CHECKER ? (x + y) % 2 : 1, scale), OFFSET and CHECKER
// specialization constants (0 and true unless the pipeline sets them).
layout(local_size_x = 8, local_size_y = 8) in;
layout(constant_id = 0) const int OFFSET = 0;
layout(constant_id = 1) const bool CHECKER = true;
layout(set = 0, binding = 0, rgba32f) uniform writeonly image2D dst;
layout(push_constant) uniform Push { float scale; } pc;
void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = imageSize(dst);
    if (p.x >= size.x || p.y >= size.y) return;
    float checker = CHECKER ? float((p.x + p.y) % 2) : 1.0;
    imageStore(dst, p, vec4(float(p.x) * pc.scale + float(OFFSET), float(p.y) * pc.scale, checker, pc.scale));
}
