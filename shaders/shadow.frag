#version 460
// Translucent shadow map texel: (u, v) of the light-facing surface and its distance from the light
// over the light's depth range (frame.glsl: tsm_encode_distance; read back with tsm_distance).
layout(location = 0) in vec2 tex;
layout(location = 1) in float dist_from_light;
layout(location = 0) out vec4 out_tsm;

void main() { out_tsm = vec4(tex, dist_from_light, 1.0); }
