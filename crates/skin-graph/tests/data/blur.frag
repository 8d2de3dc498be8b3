#version 450
// 3-tap [1/4, 1/2, 1/4] blur along push-constant `dir`, edges clamped; texelFetch (no filtering),
// so the test's CPU reference is exact for dyadic inputs.
layout(set = 0, binding = 0) uniform sampler2D src;
layout(push_constant) uniform Push { ivec2 dir; } pc;
layout(location = 0) out vec4 out_color;
void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    ivec2 hi = textureSize(src, 0) - 1;
    vec4 a = texelFetch(src, clamp(p - pc.dir, ivec2(0), hi), 0);
    vec4 b = texelFetch(src, p, 0);
    vec4 c = texelFetch(src, clamp(p + pc.dir, ivec2(0), hi), 0);
    out_color = 0.25 * a + 0.5 * b + 0.25 * c;
}
