/*
 * skin.h: C ABI of the skin renderer (texture-space diffusion after d'Eon, Luebke & Enderton 2007;
 * GPU Gems 3 ch. 14). Hand-written to match crates/skin-capi/src/lib.rs; a test checks that every
 * exported function and status code below exists on both sides.
 *
 * Conventions (crates/skin-capi/README.md has the long form):
 *  - Every function that can fail returns a skin_status; SKIN_OK (0) is success. On failure
 *    skin_last_error() gives a message naming the function and the argument, file or key at fault.
 *  - Handles are opaque. Output handles (skin_context **out, ...) are set to NULL first, and to the
 *    new object only on success.
 *  - Every required pointer is checked: NULL gives SKIN_ERROR_NULL_POINTER naming the argument.
 *    Arguments documented as "may be NULL" are optional.
 *  - Strings are NUL-terminated UTF-8; anything else gives SKIN_ERROR_INVALID_ARGUMENT.
 *  - No panic/exception ever crosses this boundary: an internal panic becomes SKIN_ERROR_PANIC; the
 *    objects involved should then only be destroyed.
 *  - Threading: a context and its renderers may move between threads, but calls on one context or
 *    any of its renderers must not overlap (one context per thread, or external synchronisation).
 *    The last error is per thread.
 *  - Units: mm; output images are linear radiance, RGBA float, top row first.
 */
#ifndef SKIN_H
#define SKIN_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define SKIN_ABI_VERSION 1u

typedef int32_t skin_status;
#define SKIN_OK 0
#define SKIN_ERROR_NULL_POINTER 1     /* a required pointer argument is NULL */
#define SKIN_ERROR_INVALID_ARGUMENT 2 /* out of range, conflicting, misaligned or not UTF-8 */
#define SKIN_ERROR_SCENE 3            /* scene file unreadable, bad TOML, bad key/value, missing file */
#define SKIN_ERROR_VULKAN 4           /* loader, layer, instance or device setup failed */
#define SKIN_ERROR_RENDER 5           /* creating the renderer or recording/submitting a frame failed */
#define SKIN_ERROR_BUFFER_TOO_SMALL 6 /* the message says how big the buffer must be */
#define SKIN_ERROR_LIVE_RENDERERS 7   /* skin_context_destroy while renderers are alive (not destroyed) */
#define SKIN_ERROR_TEARDOWN 8         /* context destroyed, but objects leaked or validation messages */
#define SKIN_ERROR_PANIC 9            /* internal panic caught at the boundary */

/* skin_context_desc.validation */
#define SKIN_VALIDATION_OFF 0u
#define SKIN_VALIDATION_ON 1u   /* VK_LAYER_KHRONOS_validation */
#define SKIN_VALIDATION_SYNC 2u /* the layer plus synchronization validation */

typedef struct skin_context skin_context;
typedef struct skin_renderer skin_renderer;

typedef struct skin_context_desc {
    const char *app_name;    /* may be NULL: "skin" */
    const char *device_name; /* may be NULL or "": not chosen by name; else a case-insensitive
                                substring of VkPhysicalDeviceProperties::deviceName */
    int32_t device_index;    /* -1: not chosen by index; else an index into vkEnumeratePhysicalDevices.
                                With neither: the first suitable device, discrete first. */
    uint32_t validation;     /* SKIN_VALIDATION_*. With ON/SYNC every validation error or warning
                                is captured and reported by skin_context_destroy. */
} skin_context_desc;

/* Matches PFN_vkGetInstanceProcAddr (VKAPI_PTR is empty on the platforms this targets). */
typedef void (*skin_vk_void_function)(void);
typedef skin_vk_void_function (*skin_get_instance_proc_addr_fn)(void *instance, const char *name);

/*
 * An engine's Vulkan objects. The engine keeps ownership: skin never destroys them, and they must
 * outlive the context. Requirements: Vulkan 1.3 device with synchronization2 and dynamicRendering
 * enabled, the device extension VK_KHR_push_descriptor, and a queue family with graphics, compute,
 * transfer and timestamp support. Function pointers are loaded through get_instance_proc_addr (so a
 * layer chain the engine set up is honoured); NULL loads the system loader libvulkan.so.1 and uses its
 * vkGetInstanceProcAddr. skin installs no debug messenger on such a context: validation is the
 * engine's, and skin_context_destroy reports only leaked objects.
 */
typedef struct skin_external_handles {
    skin_get_instance_proc_addr_fn get_instance_proc_addr; /* may be NULL (see above) */
    void *instance;        /* VkInstance */
    void *physical_device; /* VkPhysicalDevice */
    void *device;          /* VkDevice */
    void *queue;           /* VkQueue of queue_family */
    uint32_t queue_family;
    uint32_t debug_utils_enabled; /* non-zero if the instance enabled VK_EXT_debug_utils */
} skin_external_handles;

typedef struct skin_frame_info {
    uint32_t width, height;
    double gpu_ms;         /* sum of the per-pass GPU times (timestamp queries) */
    double cpu_record_ms;  /* building, compiling (cached) and recording the frame graph */
    double submit_wait_ms; /* submit to fence */
    uint32_t pass_count;   /* timed passes */
    uint32_t graph_cache_hit; /* 1 if the compiled frame graph came from the cache */
} skin_frame_info;

/* SKIN_ABI_VERSION of the library; compare with the header's at start-up. */
uint32_t skin_abi_version(void);

/* A context with its own instance and device. */
skin_status skin_context_create(const skin_context_desc *desc, skin_context **out);

/* A context on an engine's instance/device/queue (see skin_external_handles). */
skin_status skin_context_create_external(const skin_external_handles *handles, skin_context **out);

/* The device name, NUL-terminated, into buf[0..len). If it does not fit it is truncated and
 * SKIN_ERROR_BUFFER_TOO_SMALL says how many bytes are needed. buf may be NULL only if len is 0. */
skin_status skin_context_device_name(const skin_context *ctx, char *buf, size_t len);

/*
 * Waits idle and destroys the context. NULL is a no-op (SKIN_OK). While renderers made on it are
 * alive it returns SKIN_ERROR_LIVE_RENDERERS and destroys nothing. SKIN_ERROR_TEARDOWN: the context
 * IS destroyed, but objects leaked or validation messages were captured (listed in the message).
 * Destroying the same context twice is the caller's bug (like free).
 */
skin_status skin_context_destroy(skin_context *ctx);

/* A renderer for the scene file at scene_toml_path (relative paths inside resolve against the file's
 * folder; sections it leaves out come from the default scene); scene_toml_path may be NULL: the default
 * scene (the Lee Perry-Smith head scan, 512 x 512, read from assets/ of the library's source tree). */
skin_status skin_renderer_create(skin_context *ctx, const char *scene_toml_path, skin_renderer **out);

/* A renderer for scene TOML text. base_dir may be NULL (the current directory): relative paths in
 * the text resolve against it. Error messages call the text "toml_text". */
skin_status skin_renderer_create_from_toml(skin_context *ctx, const char *toml_text,
                                           const char *base_dir, skin_renderer **out);

/* Output size in pixels: the scene camera's width and height. */
skin_status skin_renderer_size(const skin_renderer *renderer, uint32_t *width, uint32_t *height);

/*
 * Renders animation frame `frame`, waits for the GPU, and copies the final linear radiance into
 * out_rgba: width * height * 4 floats, RGBA, top row first. If out_len_floats is smaller, nothing is
 * rendered and SKIN_ERROR_BUFFER_TOO_SMALL says how many floats are needed. info may be NULL; it is
 * written only on SKIN_OK.
 */
skin_status skin_renderer_render(skin_renderer *renderer, uint32_t frame, float *out_rgba,
                                 size_t out_len_floats, skin_frame_info *info);

/* Destroys the renderer's device objects. NULL is a no-op. Destroying twice is the caller's bug. */
skin_status skin_renderer_destroy(skin_renderer *renderer);

/*
 * This thread's last error message (from the last call that did not return SKIN_OK; "" if none):
 * copied NUL-terminated into buf[0..len), truncated if needed. Returns the full length in bytes
 * without the NUL, so a buffer of (return value + 1) bytes always fits. buf may be NULL if len is 0.
 */
size_t skin_last_error(char *buf, size_t len);

/* A static description of a status code ("unknown skin_status" for other values). Never NULL. */
const char *skin_status_string(skin_status status);

#ifdef __cplusplus
}
#endif

#endif /* SKIN_H */
