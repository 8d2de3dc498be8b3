#version 460
// Rasterises the mesh into its own texture space: the position is the uv, the world position rides
// along for the stretch and irradiance passes (GPU Gems 3 ch. 14.4.1).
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
    gl_Position = vec4(tex * 2.0 - 1.0, 0.0, 1.0);
}
