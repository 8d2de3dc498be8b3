#version 460
layout(set = 0, binding = 0) uniform sampler2D albedo;
layout(push_constant) uniform Push { mat4 view_proj; vec4 light_dir; } push;
layout(location = 0) in vec3 normal;
layout(location = 1) in vec2 tex;
layout(location = 0) out vec4 colour;

void main() {
    float lambert = max(dot(normalize(normal), normalize(push.light_dir.xyz)), 0.0);
    colour = vec4(texture(albedo, tex).rgb * (0.1 + 0.9 * lambert), 1.0);
}
