#version 460
// Proof frame: a textured mesh from a camera (render-graph / harness check, not the skin renderer).
#include "mesh_io.glsl"
MESH_INPUTS
layout(push_constant) uniform Push { mat4 view_proj; vec4 light_dir; } push;
layout(location = 0) out vec3 normal;
layout(location = 1) out vec2 tex;

void main() {
    normal = in_normal;
    tex = tex_coord(in_uv);
    gl_Position = push.view_proj * vec4(in_position, 1.0);
}
