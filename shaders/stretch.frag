#version 460
// Stretch map (GPU Gems 3 ch. 14.4.2): texels per millimetre along U and V, from the screen-space
// derivatives of the world position while rasterising in texture space. Recomputed every frame, so a
// deforming mesh needs no precomputation. Alpha is coverage.
layout(location = 0) in vec3 world_pos;
layout(location = 1) in vec3 world_normal;
layout(location = 2) in vec4 world_tangent;
layout(location = 3) in vec2 tex;
layout(location = 0) out vec4 out_stretch;

void main() {
    float mm_per_texel_u = length(dFdx(world_pos));
    float mm_per_texel_v = length(dFdy(world_pos));
    out_stretch = vec4(1.0 / max(mm_per_texel_u, 1e-6), 1.0 / max(mm_per_texel_v, 1e-6), 0.0, 1.0);
}
