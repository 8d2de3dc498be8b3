#version 450
// Writes the push-constant colour.
layout(push_constant) uniform Push { vec4 color; } pc;
layout(location = 0) out vec4 out_color;
void main() { out_color = pc.color; }
