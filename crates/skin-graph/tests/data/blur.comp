#version 450
// Same blur as blur.frag, as a compute shader writing a storage image.
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D src;
layout(set = 0, binding = 1, rgba32f) uniform writeonly image2D dst;
layout(push_constant) uniform Push { ivec2 dir; } pc;
void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = imageSize(dst);
    if (p.x >= size.x || p.y >= size.y) return;
    ivec2 hi = textureSize(src, 0) - 1;
    vec4 a = texelFetch(src, clamp(p - pc.dir, ivec2(0), hi), 0);
    vec4 b = texelFetch(src, p, 0);
    vec4 c = texelFetch(src, clamp(p + pc.dir, ivec2(0), hi), 0);
    imageStore(dst, p, 0.25 * a + 0.5 * b + 0.25 * c);
}
