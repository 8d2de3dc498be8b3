/*
 * Minimal engine-side use of the skin C ABI: create a context (validation on), a renderer for a scene
 * (argv[1] = scene TOML file, or a small built-in plane scene), render one frame into a caller-owned
 * buffer, print its size and centre pixel, and tear everything down, checking every status.
 *
 * Build (cargo build -p skin-capi; the extra system libraries are what Rust's std and the bundled
 * glslang need, as `--print native-static-libs` lists them):
 *   cc -std=c99 -Wall -Wextra -I crates/skin-capi/include crates/skin-capi/examples/c/render.c \
 *      $CARGO_TARGET_DIR/debug/libskin_capi.a -lstdc++ -ldl -lgcc_s -lutil -lrt -lpthread -lm -ldl -lc
 * Run: ./render [scene.toml]   (exit status 0 on success)
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "skin.h"

/* A 300 mm white plane facing +z under a directional light travelling along -z (normal incidence),
 * E = 3.14159265 at normal incidence so the expected radiance is Rd (radiance = Rd E / pi). */
static const char *PLANE_SCENE =
    "[camera]\n"
    "position = [0.0, 0.0, 500.0]\n"
    "target = [0.0, 0.0, 0.0]\n"
    "width = 64\n"
    "height = 64\n"
    "[[light]]\n"
    "kind = \"directional\"\n"
    "direction = [0.0, 0.0, -1.0]\n"
    "irradiance = [3.14159265, 3.14159265, 3.14159265]\n"
    "[environment]\n"
    "constant = [0.0, 0.0, 0.0]\n"
    "[mesh]\n"
    "primitive = \"plane\"\n"
    "size = [300.0, 300.0]\n"
    "[material]\n"
    "sigma_a = [0.032, 0.17, 0.48]\n"
    "sigma_s_prime = [0.74, 0.88, 1.01]\n"
    "eta = 1.3\n"
    "profile = \"dipole\"\n"
    "albedo = [1.0, 1.0, 1.0]\n"
    "[render]\n"
    "irradiance_size = 128\n"
    "shadow_size = 128\n"
    "tsm = false\n"
    "specular = false\n";

static int check(skin_status s, const char *what) {
    if (s == SKIN_OK) return 0;
    size_t n = skin_last_error(NULL, 0);
    char *msg = malloc(n + 1);
    if (msg) skin_last_error(msg, n + 1);
    fprintf(stderr, "%s failed: %s\n  %s\n", what, skin_status_string(s), msg ? msg : "(no memory)");
    free(msg);
    return 1;
}

int main(int argc, char **argv) {
    if (skin_abi_version() != SKIN_ABI_VERSION) {
        fprintf(stderr, "skin.h is ABI %u but the library is %u\n", SKIN_ABI_VERSION, skin_abi_version());
        return 1;
    }
    skin_context_desc desc = {
        .struct_type = SKIN_STRUCT_CONTEXT_DESC,
        .struct_size = sizeof(skin_context_desc),
        .app_name = "render.c",
        .device_name = NULL,
        .device_index = -1,
        .validation = SKIN_VALIDATION_SYNC,
    };
    skin_context *ctx = NULL;
    if (check(skin_context_create(&desc, &ctx), "skin_context_create")) return 1;

    char device[256];
    if (check(skin_context_device_name(ctx, device, sizeof device), "skin_context_device_name")) return 1;
    printf("device %s\n", device);

    skin_renderer *renderer = NULL;
    skin_status s = argc > 1 ? skin_renderer_create(ctx, argv[1], &renderer)
                             : skin_renderer_create_from_toml(ctx, PLANE_SCENE, NULL, &renderer);
    if (check(s, "skin_renderer_create")) {
        skin_context_destroy(ctx);
        return 1;
    }

    uint32_t width = 0, height = 0;
    int failed = check(skin_renderer_size(renderer, &width, &height), "skin_renderer_size");
    size_t len = (size_t)width * height * 4;
    float *rgba = malloc(len * sizeof(float));
    skin_frame_info info;
    memset(&info, 0, sizeof info);
    info.struct_type = SKIN_STRUCT_FRAME_INFO;
    info.struct_size = sizeof info;

    /* A buffer one float short must be refused before anything is rendered. */
    if (!failed && skin_renderer_render(renderer, 0, rgba, len - 1, &info) != SKIN_ERROR_BUFFER_TOO_SMALL) {
        fprintf(stderr, "a short buffer was not refused\n");
        failed = 1;
    }
    if (!failed) failed = check(skin_renderer_render(renderer, 0, rgba, len, &info), "skin_renderer_render");
    if (!failed) {
        const float *px = rgba + ((size_t)(height / 2) * width + width / 2) * 4;
        printf("size %u %u\n", info.width, info.height);
        printf("passes %u gpu_ms %.3f\n", info.pass_count, info.gpu_ms);
        printf("center %.6f %.6f %.6f %.6f\n", px[0], px[1], px[2], px[3]);
    }
    free(rgba);

    /* Destroying the context first must be refused while the renderer lives. */
    if (skin_context_destroy(ctx) != SKIN_ERROR_LIVE_RENDERERS) {
        fprintf(stderr, "context destroyed under a live renderer\n");
        return 1;
    }
    failed |= check(skin_renderer_destroy(renderer), "skin_renderer_destroy");
    /* Leaks or validation messages over the context's life make this fail. */
    failed |= check(skin_context_destroy(ctx), "skin_context_destroy");
    return failed;
}
