#version 450
// Full-screen triangle from gl_VertexIndex at the push-constant depth.
layout(push_constant) uniform Push { float z; } pc;
void main() {
    vec2 uv = vec2((gl_VertexIndex << 1) & 2, gl_VertexIndex & 2);
    gl_Position = vec4(uv * 2.0 - 1.0, pc.z, 1.0);
}
