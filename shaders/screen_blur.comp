#version 460
// Screen-space method, passes 2 and 3: one pass of the separable subsurface-scattering blur (Jimenez et
// al. 2015) along x or y. The kernel (screen.glsl) is the 1D projection of the material's sum of Gaussians,
// a(x) = sum_i w_i g(v_i, x) / Rd, as 2 x 12 + 1 taps at offsets o_k mm along the surface with weights
// integrated over each tap's cell, so one pass along x and one along y give a unit step edge exactly the
// profile's response sum_i w_i Phi(x / sqrt v_i) / Rd at the cells' borders.
// - Depth-aware width (Jimenez et al. 2009): a tap o_k mm along the surface lies o_k f cos(theta) / z
//   pixels away, z the view depth, f the focal length in pixels and cos(theta) = 1 / sqrt(1 + g^2) with g
//   the surface's depth slope along the pass (mm of depth per mm across; the smaller one-sided difference,
//   0 where they disagree in sign), so the kernel keeps its width in mm at any distance and on slopes.
// - Follow the surface (Jimenez et al. 2015): where the tap's surface point lies dz off the centre's
//   tangent plane, its 3D distance is sqrt(o_k^2 + dz^2), and its weight is the kernel there instead:
//   a(sqrt(o^2 + dz^2)) / a(o) = sum_i s_ki e^(-dz^2 / 2 v_i), s_ki Gaussian i's share of tap k. The
//   weight taken away, and that of taps off the skin or off the image, goes to the centre sample (their
//   lerp towards the centre colour), so the kernel still sums to 1 and nothing leaks across silhouettes.
//   A tap between two pixels is their linear blend with each pixel's own depth in the follow term (not
//   one bilinear fetch under the nearer pixel's depth, which leaked light across depth steps).
// Input rgb is premultiplied by alpha = skin coverage (0 or 1, 0 has rgb 0); alpha out is the centre's.
layout(local_size_x = 8, local_size_y = 8) in;
#define SCREEN_BINDING 3
#include "screen.glsl"
layout(set = 0, binding = 0) uniform sampler2D src;     // read texel by texel (texelFetch)
layout(set = 0, binding = 1) uniform sampler2D depth;   // nearest: view depth mm, 0 off the skin
layout(set = 0, binding = 2, rgba16f) uniform writeonly image2D dst;
layout(push_constant) uniform Push { uint axis; } push;  // 0: x, 1: y

float depth_at(ivec2 p, ivec2 size) {
    return all(greaterThanEqual(p, ivec2(0))) && all(lessThan(p, size)) ? texelFetch(depth, p, 0).r : 0.0;
}

// The depth slope along the pass at p: the one-sided difference of smaller magnitude (min-mod), so that
// a silhouette on one side does not tilt the kernel; 0 where the two disagree in sign or none exists.
float depth_slope(ivec2 p, ivec2 step, float z0, float mm_per_px, ivec2 size) {
    float zl = depth_at(p - step, size), zr = depth_at(p + step, size);
    float gl = zl > 0.0 ? (z0 - zl) / mm_per_px : 0.0;
    float gr = zr > 0.0 ? (zr - z0) / mm_per_px : 0.0;
    if (zl <= 0.0) return gr;
    if (zr <= 0.0) return gl;
    return gl * gr <= 0.0 ? 0.0 : (abs(gl) < abs(gr) ? gl : gr);
}

void main() {
    ivec2 size = imageSize(dst);
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, size))) return;
    vec4 centre = texelFetch(src, p, 0);
    float z0 = texelFetch(depth, p, 0).r;
    if (centre.a <= 0.0 || z0 <= 0.0) {
        imageStore(dst, p, vec4(0.0));
        return;
    }
    ivec2 step = push.axis == 0u ? ivec2(1, 0) : ivec2(0, 1);
    float mm_per_px = z0 / screen.params.x;
    float g = depth_slope(p, step, z0, mm_per_px, size);
    float cos_t = inversesqrt(1.0 + g * g);
    float px_per_mm = cos_t / mm_per_px;
    int count = int(screen.params.y);

    vec3 sum = screen.taps[0].rgb * centre.rgb;
    vec3 to_centre = vec3(0.0);
    int axis = int(push.axis);
    float here = float(p[axis]) + 0.5;
    for (int k = 1; k <= SCREEN_SIDE_TAPS; ++k) {
        vec3 w = screen.taps[k].rgb;
        float o = screen.taps[k].a;
        for (int side = -1; side <= 1; side += 2) {
            // The tap at `at` (pixels along the pass) is the linear blend of the two texels around it,
            // each taken on its own depth: a blend across a depth step would carry the far surface's
            // colour in under the near one's depth (light through a silhouette, as seen beside a
            // plate above a ground: tests/render_screen.rs).
            float at = here + float(side) * o * px_per_mm - 0.5;
            int i0 = int(floor(at));
            float f = at - float(i0);
            vec3 follow_sum = vec3(0.0);
            for (int j = 0; j <= 1; ++j) {
                float b = j == 0 ? 1.0 - f : f;
                ivec2 t = p;
                t[axis] = i0 + j;
                float zq = depth_at(t, size);
                if (b <= 0.0 || zq <= 0.0) continue;  // off the skin or the image: to the centre
                // Off the centre's tangent plane by dz: the plane's depth there is z0 + g x (x in mm).
                float dz = (zq - z0) - g * (float(i0 + j) + 0.5 - here) * mm_per_px;
                vec3 follow = vec3(1.0);
                if (dz != 0.0) {
                    follow = vec3(0.0);
                    for (int i = 0; i < count; ++i) {
                        follow += screen.shares[k * MAX_GAUSSIANS + i].rgb * exp(-dz * dz * screen_inv_two_variance(i));
                    }
                }
                sum += w * (b * follow) * texelFetch(src, t, 0).rgb;
                follow_sum += b * follow;
            }
            to_centre += w * (1.0 - follow_sum);
        }
    }
    imageStore(dst, p, vec4(sum + to_centre * centre.rgb, centre.a));
}
