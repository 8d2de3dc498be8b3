#version 460
// Mesh from the camera, for the final pass.
#include "frame.glsl"
#include "mesh_io.glsl"
MESH_INPUTS
layout(location = 0) out vec3 world_pos;
layout(location = 1) out vec3 world_normal;
layout(location = 2) out vec4 world_tangent;
layout(location = 3) out vec2 tex;

void main() {
    tex = tex_coord(in_uv);
    world_pos = in_position;
    world_normal = in_normal;
    world_tangent = in_tangent;
    gl_Position = frame.view_proj * vec4(in_position, 1.0);
}
