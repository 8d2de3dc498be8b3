// Vertex layout of skin_render::mesh::Vertex (stride 48 bytes).
#ifndef MESH_IO_GLSL
#define MESH_IO_GLSL
#define MESH_INPUTS \
    layout(location = 0) in vec3 in_position; \
    layout(location = 1) in vec3 in_normal;   \
    layout(location = 2) in vec2 in_uv;       \
    layout(location = 3) in vec4 in_tangent;

// Texture coordinate for an OBJ-style uv (v = 0 at the bottom) in an image stored top row first.
vec2 tex_coord(vec2 uv) { return vec2(uv.x, 1.0 - uv.y); }
#endif
