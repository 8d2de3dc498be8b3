#version 450
// The same uniform buffer (read in the fragment stage) plus the depth image the pass also
// tests against read-only: out = color + (stored depth, 0, 0, 0).
layout(set = 0, binding = 0) uniform Params { vec4 color; vec4 depth; } u;
layout(set = 0, binding = 1) uniform sampler2D depth_tex;
layout(location = 0) out vec4 out_color;
void main() {
    float d = texelFetch(depth_tex, ivec2(gl_FragCoord.xy), 0).r;
    out_color = u.color + vec4(d, 0.0, 0.0, 0.0);
}
