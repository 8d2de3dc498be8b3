#version 460
// Seams (REFERENCE.md s. 3): fills texels outside every UV island (coverage 0) with the mean of the
// covered texels in a 5x5 window, keeping their coverage at 0, so bilinear lookups at island borders in
// the final pass do not fetch black. The lights' shadow visibility (irradiance.frag's out_visibility,
// read by the final pass's specular) is filled the same way, over the texels the irradiance covers, in
// place: only covered texels are loaded and only empty ones stored, so no texel is both read and
// written by different invocations (no race), and the map needs no second image.
//
// The workgroup's 8x8 texels and the 2-texel apron around them (12x12) are fetched once into shared
// memory (2.25 fetches a texel), and every window is read from there: an empty texel used to fetch
// all 25 texels of its window itself. The apron clamps at the image's edges exactly as the per-texel
// fetches did, and each window is summed in the same order (rows, then columns within a row), so the
// output is bit for bit what the per-texel version wrote (crates/skin-render/tests/dilate.rs). The
// visibility is not tiled: only empty texels need it, and only their covered neighbours', so an empty
// texel loads those from the image itself (a second shared tile loaded it for every texel of every
// group and doubled the pass on lavapipe, BENCHMARKS.md).
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D src;
layout(set = 0, binding = 1, rgba16f) uniform writeonly image2D dst;
layout(set = 0, binding = 2, rgba8) uniform image2D visibility;

const int GROUP = 8, APRON = 2, TILE = GROUP + 2 * APRON;
shared vec4 tile[TILE * TILE];

void main() {
    ivec2 size = imageSize(dst);
    ivec2 origin = ivec2(gl_WorkGroupID.xy) * GROUP - APRON;
    // Every invocation, also those past the image's edge, helps fill the tile before the barrier.
    for (int i = int(gl_LocalInvocationIndex); i < TILE * TILE; i += GROUP * GROUP) {
        ivec2 q = clamp(origin + ivec2(i % TILE, i / TILE), ivec2(0), size - 1);
        tile[i] = texelFetch(src, q, 0);
    }
    barrier();

    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, size))) return;
    ivec2 l = ivec2(gl_LocalInvocationID.xy) + APRON;
    vec4 c = tile[l.y * TILE + l.x];
    if (c.a <= 0.0) {
        vec3 sum = vec3(0.0);
        vec4 vsum = vec4(0.0);
        float n = 0.0;
        for (int y = -2; y <= 2; ++y)
            for (int x = -2; x <= 2; ++x) {
                vec4 s = tile[(l.y + y) * TILE + l.x + x];
                if (s.a > 0.0) {
                    sum += s.rgb;
                    vsum += imageLoad(visibility, clamp(p + ivec2(x, y), ivec2(0), size - 1));
                    n += 1.0;
                }
            }
        c = vec4(n > 0.0 ? sum / n : vec3(0.0), 0.0);
        // Nothing covered within 2 texels: no bilinear lookup of a covered point reads it.
        imageStore(visibility, p, n > 0.0 ? vsum / n : vec4(1.0));
    }
    imageStore(dst, p, c);
}
