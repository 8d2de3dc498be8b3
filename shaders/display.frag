#version 460
// Display (a tool of the viewer, not a pass of the paper): one image of the frame on the screen.
// Per channel v = scale * texel + offset (the exposure 2^stops folded into both; for data images such as
// texel densities or depths the map puts them into [0, 1]), then a tone curve, then the sRGB
// encoding when the target does not apply it itself (a UNORM target). The curves are skin_io::Tonemap's,
// its CPU replica: 1 clamp to [0, 1]; 2 Reinhard x / (1 + x) (Reinhard et al. 2002, eq. 3);
// 3 Narkowicz's ACES fit x(2.51x + 0.03) / (x(2.43x + 0.59) + 0.14), clamped. The image is drawn in
// `rect` (pixels: top-left, size), black around it.
layout(set = 0, binding = 0) uniform sampler2D src;
layout(push_constant) uniform Push {
    vec4 scale;
    vec4 offset;
    vec4 rect;
    uint tonemap;
    uint encode_srgb;
    uint pad0;
    uint pad1;
} push;
layout(location = 0) out vec4 out_color;

vec3 tone(vec3 x) {
    // Negative (and NaN) to 0; infinity stays finite through every curve.
    x = clamp(x, vec3(0.0), vec3(1e30));
    if (push.tonemap == 1u) return min(x, vec3(1.0));
    if (push.tonemap == 2u) return x / (1.0 + x);
    if (push.tonemap == 3u) return clamp(x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
    return x;
}

// IEC 61966-2-1, as skin_io::linear_to_srgb8 before its rounding.
vec3 srgb_encode(vec3 c) {
    c = clamp(c, 0.0, 1.0);
    vec3 curve = 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055;
    return mix(curve, 12.92 * c, lessThanEqual(c, vec3(0.0031308)));
}

void main() {
    vec2 p = (gl_FragCoord.xy - push.rect.xy) / push.rect.zw;
    vec3 c = vec3(0.0);
    if (all(greaterThanEqual(p, vec2(0.0))) && all(lessThan(p, vec2(1.0)))) {
        c = tone(texture(src, p).rgb * push.scale.rgb + push.offset.rgb);
    }
    if (push.encode_srgb != 0u) c = srgb_encode(c);
    out_color = vec4(c, 1.0);
}
