#version 460
// The raster floor of the final pass for `skin bench`: the same mesh through camera.vert into the
// same target and depth test, but one texture fetch per fragment (the albedo) instead of the
// final pass's shading. What the final pass costs above it is its shading.
layout(location = 0) in vec3 world_pos;
layout(location = 1) in vec3 world_normal;
layout(location = 2) in vec4 world_tangent;
layout(location = 3) in vec2 tex;
layout(set = 0, binding = 1) uniform sampler2D albedo;
layout(location = 0) out vec4 out_color;

void main() {
    out_color = texture(albedo, tex);
}
