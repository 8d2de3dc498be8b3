#version 450
// Full-screen triangle at the depth a uniform buffer gives (read in the vertex stage).
layout(set = 0, binding = 0) uniform Params { vec4 color; vec4 depth; } u;
void main() {
    vec2 uv = vec2((gl_VertexIndex << 1) & 2, gl_VertexIndex & 2);
    gl_Position = vec4(uv * 2.0 - 1.0, u.depth.x, 1.0);
}
