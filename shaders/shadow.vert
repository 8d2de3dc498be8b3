#version 460
// Shadow / translucent shadow map from one light (GPU Gems 3 ch. 14.5.1).
#include "frame.glsl"
#include "mesh_io.glsl"
MESH_INPUTS
layout(push_constant) uniform Push { uint light; } push;
layout(location = 0) out vec2 tex;
layout(location = 1) out float dist_from_light;   // over the light's depth range (tsm_encode_distance)

void main() {
    Light l = frame.lights[push.light];
    tex = tex_coord(in_uv);
    dist_from_light = tsm_encode_distance(l, light_distance(l, in_position));
    gl_Position = l.view_proj * vec4(in_position, 1.0);
}
