/*
 * skin.h: C ABI of the skin renderer (texture-space diffusion after d'Eon, Luebke & Enderton 2007;
 * GPU Gems 3 ch. 14). Hand-written to match crates/skin-capi/src (lib.rs and its modules); tests
 * check that every exported function is declared here, that every constant has the same value, and
 * that every struct has the same size and field offsets as in Rust. It compiles as C99 and C++17
 * with -Wall -Wextra -Werror -pedantic, and needs no vulkan.h (include it before or after).
 *
 * Conventions (crates/skin-capi/README.md has the long form):
 *  - Every function that can fail returns a skin_status; SKIN_OK (0) is success. On failure
 *    skin_last_error() gives a message naming the function and the argument, field, file or key.
 *  - Handles are opaque registry keys, never dereferenced: a destroyed handle, or one that is not
 *    this library's, gives SKIN_ERROR_INVALID_HANDLE (a slot generation counter detects reuse).
 *    Output handles are set to NULL first, and to the new object only on success.
 *  - Structs whose first fields are struct_type / struct_size are tagged: set struct_type to its
 *    SKIN_STRUCT_* value and struct_size to sizeof(the struct); zero-initialise the rest, and zero
 *    means the documented default. A wrong tag or a smaller size is SKIN_ERROR_INVALID_ARGUMENT.
 *  - Every required pointer is checked: NULL gives SKIN_ERROR_NULL_POINTER naming the argument.
 *    Arguments documented "may be NULL" are optional. Nothing the caller passes is kept after a call.
 *  - Strings are NUL-terminated UTF-8; anything else gives SKIN_ERROR_INVALID_ARGUMENT.
 *  - No panic ever crosses this boundary: an internal panic becomes SKIN_ERROR_PANIC, and the
 *    renderer involved then takes only skin_renderer_destroy. No Vulkan function is called before
 *    it was checked to exist.
 *  - Threading: every function may be called from any thread. Calls on one renderer are serialised
 *    by the library (a second caller waits); skin_context_destroy waits for calls in progress on
 *    the context. Submissions to the VkQueue are made under a queue lock: one shared by every skin
 *    context on that VkQueue, or the engine's own (skin_external_handles.lock_queue). The last error
 *    is per thread.
 *  - Units: mm and 1/mm; images are linear radiance, RGBA, top row first.
 */
#ifndef SKIN_H
#define SKIN_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define SKIN_ABI_VERSION 2u

typedef int32_t skin_status;
#define SKIN_OK 0
#define SKIN_ERROR_NULL_POINTER 1     /* a required pointer argument is NULL */
#define SKIN_ERROR_INVALID_ARGUMENT 2 /* out of range, conflicting, misaligned, mistyped, not UTF-8,
                                         wrong struct_type / struct_size, wrong vertex count */
#define SKIN_ERROR_SCENE 3            /* scene file unreadable, bad TOML, bad key/value, missing file */
#define SKIN_ERROR_VULKAN 4           /* loader or device setup failed, or the engine's device lacks
                                         what skin needs (the message names every missing piece) */
#define SKIN_ERROR_RENDER 5           /* creating the renderer or recording/submitting a frame failed */
#define SKIN_ERROR_BUFFER_TOO_SMALL 6 /* the message says how big the buffer must be */
#define SKIN_ERROR_LIVE_RENDERERS 7   /* skin_context_destroy while renderers are alive (not destroyed) */
#define SKIN_ERROR_TEARDOWN 8         /* context destroyed, but objects leaked or validation messages */
#define SKIN_ERROR_PANIC 9            /* internal panic caught at the boundary */
#define SKIN_ERROR_INVALID_HANDLE 10  /* a destroyed handle, or not one of this library's */
#define SKIN_ERROR_CALL_ORDER 11      /* frame indices not increasing, a frame slot still in flight,
                                         destroy while an engine's frame is on the GPU */
#define SKIN_ERROR_UNSUPPORTED 12     /* valid, but not supported (a target format, a fixed setting) */

/* skin_context_desc.validation */
#define SKIN_VALIDATION_OFF 0u
#define SKIN_VALIDATION_ON 1u   /* VK_LAYER_KHRONOS_validation */
#define SKIN_VALIDATION_SYNC 2u /* the layer plus synchronization validation */

/* struct_type of the tagged structs */
#define SKIN_STRUCT_CONTEXT_DESC 0x534B0001u
#define SKIN_STRUCT_EXTERNAL_HANDLES 0x534B0002u
#define SKIN_STRUCT_RENDERER_CREATE_INFO 0x534B0003u
#define SKIN_STRUCT_MESH_DESC 0x534B0004u
#define SKIN_STRUCT_MATERIAL_DESC 0x534B0005u
#define SKIN_STRUCT_TEXTURE_DESC 0x534B0006u
#define SKIN_STRUCT_CAMERA 0x534B0007u
#define SKIN_STRUCT_LIGHT 0x534B0008u
#define SKIN_STRUCT_ENVIRONMENT_DESC 0x534B0009u
#define SKIN_STRUCT_RENDER_SETTINGS 0x534B000Au
#define SKIN_STRUCT_FRAME_TARGET 0x534B000Bu
#define SKIN_STRUCT_SUBMIT_INFO 0x534B000Cu
#define SKIN_STRUCT_FRAME_INFO 0x534B000Du
#define SKIN_STRUCT_RECORDED_FRAME 0x534B000Eu
#define SKIN_STRUCT_FRAME_TIMINGS 0x534B000Fu
#define SKIN_STRUCT_CONTEXT_COUNTERS 0x534B0010u

/* skin_material_desc.profile */
#define SKIN_PROFILE_DEON_SKIN 0u /* the published six-Gaussian skin table (default) */
#define SKIN_PROFILE_PRESET 1u    /* a named preset (skin1, skin2, ...), fitted */
#define SKIN_PROFILE_PHYSICAL 2u  /* sigma_a, sigma_s_prime, eta, fitted */
#define SKIN_PROFILE_GAUSSIANS 3u /* a table: gaussian_count rows of (variance mm^2, w_r, w_g, w_b) */

/* skin_texture_desc.format */
#define SKIN_TEXELS_RGBA8_SRGB 1u  /* colour (albedo only) */
#define SKIN_TEXELS_RGBA8_UNORM 2u /* linear data (normal, specular maps) */
#define SKIN_TEXELS_RGBA16F 3u     /* linear, IEEE half floats */
#define SKIN_TEXELS_RGBA32F 4u     /* linear, floats */

/* skin_light.kind */
#define SKIN_LIGHT_POINT 1u       /* position; radiance = intensity in W/sr (E = I cos / d^2, d in mm) */
#define SKIN_LIGHT_DIRECTIONAL 2u /* direction the light travels; radiance = irradiance */

#define SKIN_PASS_NAME_BYTES 48

/* Vulkan handles as vulkan_core.h declares them, so its functions and handles are assignable
 * without casts whether or not vulkan.h is included (before or after this header). */
#if defined(__LP64__) || defined(_WIN64) || (defined(__x86_64__) && !defined(__ILP32__)) ||      \
    defined(_M_X64) || defined(__ia64) || defined(_M_IA64) || defined(__aarch64__) ||             \
    defined(__powerpc64__) || (defined(__riscv) && __riscv_xlen == 64)
#define SKIN_VK_NON_DISPATCHABLE(name) struct name##_T *
#else
#define SKIN_VK_NON_DISPATCHABLE(name) uint64_t
#endif
#if defined(_WIN32)
#define SKIN_VKAPI_PTR __stdcall
#else
#define SKIN_VKAPI_PTR
#endif
struct VkInstance_T;
struct VkPhysicalDevice_T;
struct VkDevice_T;
struct VkQueue_T;
struct VkCommandBuffer_T;
struct VkImage_T;
struct VkImageView_T;
struct VkSemaphore_T;

/* PFN_vkVoidFunction and PFN_vkGetInstanceProcAddr. */
typedef void(SKIN_VKAPI_PTR *skin_vk_void_function)(void);
typedef skin_vk_void_function(SKIN_VKAPI_PTR *skin_get_instance_proc_addr_fn)(
    struct VkInstance_T *instance, const char *name);

/* Engine callbacks that lock and unlock its queue (callable from any thread). */
typedef void (*skin_queue_lock_fn)(void *user_data, struct VkQueue_T *queue);

typedef struct skin_context skin_context;
typedef struct skin_renderer skin_renderer;

typedef struct skin_context_desc {
    uint32_t struct_type; /* SKIN_STRUCT_CONTEXT_DESC */
    uint32_t struct_size; /* sizeof(skin_context_desc) */
    const char *app_name;    /* may be NULL: "skin" */
    const char *device_name; /* may be NULL or "": not chosen by name; else a case-insensitive
                                substring of VkPhysicalDeviceProperties::deviceName */
    int32_t device_index;    /* -1: not chosen by index; else an index into vkEnumeratePhysicalDevices.
                                With neither: the first suitable device, discrete first. */
    uint32_t validation;     /* SKIN_VALIDATION_*. With ON/SYNC every validation error or warning
                                is captured and reported by skin_context_destroy. */
} skin_context_desc;

/*
 * An engine's Vulkan objects and what it enabled on them; checked at creation (every missing
 * piece is named in one SKIN_ERROR_VULKAN): instance apiVersion >= 1.3, a 1.3 physical device,
 * VK_KHR_push_descriptor supported and enabled, synchronization2 and dynamicRendering enabled, a
 * queue family with graphics and compute and timestamps, and every entry point skin calls non-NULL.
 * The engine keeps ownership: skin never destroys them, never waits for the whole device or queue
 * except a queue wait idle under the queue lock when one of its own transfers needs it, and they
 * must outlive the context. skin installs no debug messenger here: validation is the engine's.
 */
typedef struct skin_external_handles {
    uint32_t struct_type; /* SKIN_STRUCT_EXTERNAL_HANDLES */
    uint32_t struct_size; /* sizeof(skin_external_handles) */
    skin_get_instance_proc_addr_fn get_instance_proc_addr; /* may be NULL: libvulkan.so.1's */
    struct VkInstance_T *instance;
    uint32_t instance_api_version; /* VkApplicationInfo::apiVersion the instance was created with */
    uint32_t queue_family;
    struct VkPhysicalDevice_T *physical_device;
    struct VkDevice_T *device;
    struct VkQueue_T *queue; /* a queue of queue_family */
    /* ppEnabledExtensionNames / enabledExtensionCount of vkCreateDevice. May be NULL / 0 when
     * enabled_features points to the VkDeviceCreateInfo itself (its extension list is read). */
    const char *const *enabled_device_extensions;
    uint32_t enabled_device_extension_count;
    uint32_t debug_utils_enabled; /* non-zero if the instance enabled VK_EXT_debug_utils */
    /* Required: the pNext chain of feature structs given to vkCreateDevice (a
     * VkPhysicalDeviceVulkan13Features, or VkPhysicalDeviceSynchronization2Features and
     * VkPhysicalDeviceDynamicRenderingFeatures), or the VkDeviceCreateInfo itself. */
    const void *enabled_features;
    /* Both NULL: skin locks the VkQueue with a lock shared by every skin context on it (the engine
     * must then not submit to that queue from another thread during skin's submit calls). Both set:
     * the engine's lock, taken around every vkQueueSubmit2 / vkQueueWaitIdle skin makes. */
    skin_queue_lock_fn lock_queue;
    skin_queue_lock_fn unlock_queue;
    void *queue_lock_user_data;
} skin_external_handles;

/* A texture from a file (path) or from texels in memory (path NULL). */
typedef struct skin_texture_desc {
    uint32_t struct_type; /* SKIN_STRUCT_TEXTURE_DESC */
    uint32_t struct_size;
    const char *path;   /* PNG/JPEG map, or EXR environment; NULL: the texels below */
    const void *texels; /* width * height texels, top row first, tightly packed */
    size_t texels_size; /* bytes at texels: exactly width * height * texel size */
    uint32_t format;    /* SKIN_TEXELS_* */
    uint32_t width, height;
} skin_texture_desc;

/* An indexed triangle mesh in memory (copied). */
typedef struct skin_mesh_desc {
    uint32_t struct_type; /* SKIN_STRUCT_MESH_DESC */
    uint32_t struct_size;
    uint32_t vertex_count; /* 3 ..= 2^24 */
    uint32_t index_count;  /* a multiple of 3 */
    const float *positions; /* 3 floats per vertex, mm */
    const float *normals;   /* 3 per vertex, not zero */
    const float *uvs;       /* 2 per vertex, OBJ convention (v up) */
    const float *tangents;  /* may be NULL (computed from the UVs); else 4 per vertex, w = +-1 */
    const uint32_t *indices;
} skin_mesh_desc;

typedef struct skin_material_desc {
    uint32_t struct_type; /* SKIN_STRUCT_MATERIAL_DESC */
    uint32_t struct_size;
    uint32_t profile;        /* SKIN_PROFILE_* */
    uint32_t gaussian_count; /* PRESET / PHYSICAL: 0 = 6, else 2..8; GAUSSIANS: rows in the table */
    const char *preset;      /* PRESET: its name */
    float sigma_a[3];        /* PHYSICAL: 1/mm, >= 0 */
    float sigma_s_prime[3];  /* PHYSICAL: 1/mm, > 0 */
    float eta;               /* PHYSICAL: 1..3 */
    float albedo[3];         /* used when albedo_map is NULL: 0..1 */
    const float *gaussians;  /* GAUSSIANS: gaussian_count * 4 floats */
    const skin_texture_desc *albedo_map;   /* may be NULL */
    const skin_texture_desc *normal_map;   /* may be NULL; linear formats only */
    const skin_texture_desc *specular_map; /* may be NULL; linear formats only */
    float rho_s;     /* 0..1 */
    float roughness; /* Beckmann m, 0.01..1 */
    float mix;       /* 0..1 */
    const char *profile_model; /* PRESET / PHYSICAL: "mc", "pbd", "better-dipole", "dipole",
                                  "multipole" (as [material] profile); NULL: the default model */
} skin_material_desc;

typedef struct skin_camera {
    uint32_t struct_type; /* SKIN_STRUCT_CAMERA */
    uint32_t struct_size;
    float position[3], target[3], up[3]; /* mm */
    float fov_y_deg;                     /* 1..170 */
    uint32_t width, height;              /* the image of skin_renderer_render; a recorded frame
                                            takes its aspect from its target */
} skin_camera;

typedef struct skin_light {
    uint32_t struct_type; /* SKIN_STRUCT_LIGHT */
    uint32_t struct_size; /* the same for every element of an array (it is the array's stride) */
    uint32_t kind;        /* SKIN_LIGHT_* */
    float position[3];    /* POINT */
    float direction[3];   /* DIRECTIONAL: the way the light travels */
    float radiance[3];    /* intensity (POINT, W/sr) or irradiance (DIRECTIONAL), >= 0 */
} skin_light;

typedef struct skin_environment_desc {
    uint32_t struct_type; /* SKIN_STRUCT_ENVIRONMENT_DESC */
    uint32_t struct_size;
    float constant[3]; /* uniform radiance when map is NULL */
    float intensity;   /* scale, >= 0 */
    const skin_texture_desc *map; /* may be NULL; an equirect map (file or linear texels) */
} skin_environment_desc;

typedef struct skin_render_settings {
    uint32_t struct_type; /* SKIN_STRUCT_RENDER_SETTINGS */
    uint32_t struct_size;
    uint32_t irradiance_size, shadow_size; /* 16..8192 (fixed after creation: 0 = unchanged) */
    uint32_t tsm, stretch, seams, specular; /* 0 or 1 */
} skin_render_settings;

/* A base scene (scene_path, scene_toml, or neither: the default scene) with its sections replaced
 * by the non-NULL pieces below. */
typedef struct skin_renderer_create_info {
    uint32_t struct_type; /* SKIN_STRUCT_RENDERER_CREATE_INFO */
    uint32_t struct_size;
    const char *scene_path; /* may be NULL */
    const char *scene_toml; /* may be NULL (not with scene_path) */
    const char *base_dir;   /* may be NULL: "."; where scene_toml's relative paths resolve */
    const skin_mesh_desc *mesh;         /* may be NULL */
    const skin_material_desc *material; /* may be NULL */
    const skin_camera *camera;          /* may be NULL */
    const skin_light *lights;           /* light_count of them */
    int32_t light_count;                /* -1: the base scene's lights; 0..4 */
    uint32_t frames_in_flight;          /* 0 = 2; 1..3 */
    const skin_environment_desc *environment; /* may be NULL */
    const skin_render_settings *settings;     /* may be NULL */
} skin_renderer_create_info;

/* An image state in synchronization2 terms. */
typedef struct skin_image_state {
    int32_t layout;       /* VkImageLayout */
    uint32_t reserved;    /* 0 */
    uint64_t stage_mask;  /* VkPipelineStageFlags2 of the last (initial) or next (final) use */
    uint64_t access_mask; /* VkAccessFlags2 */
} skin_image_state;

/* The engine's image a frame renders into (a 2D colour image, mip 0, layer 0). */
typedef struct skin_frame_target {
    uint32_t struct_type; /* SKIN_STRUCT_FRAME_TARGET */
    uint32_t struct_size;
    SKIN_VK_NON_DISPATCHABLE(VkImage) image;
    SKIN_VK_NON_DISPATCHABLE(VkImageView) view;
    int32_t format; /* VkFormat: R16G16B16A16_SFLOAT, R32G32B32A32_SFLOAT, R8G8B8A8_UNORM/SRGB,
                       B8G8R8A8_UNORM/SRGB; another is SKIN_ERROR_UNSUPPORTED */
    uint32_t usage; /* VkImageUsageFlags it was created with; must include COLOR_ATTACHMENT */
    uint32_t width, height;
    skin_image_state initial;     /* the state the image is in when the frame's commands run */
    skin_image_state final_state; /* the state to leave it in */
    uint32_t clear;               /* 1: clear to clear_color first; 0: draw over (initial not
                                     UNDEFINED) */
    float clear_color[4];
} skin_frame_target;

typedef struct skin_semaphore_submit {
    SKIN_VK_NON_DISPATCHABLE(VkSemaphore) semaphore;
    uint64_t value;      /* timeline value (ignored for binary semaphores) */
    uint64_t stage_mask; /* VkPipelineStageFlags2 */
} skin_semaphore_submit;

typedef struct skin_submit_info {
    uint32_t struct_type; /* SKIN_STRUCT_SUBMIT_INFO */
    uint32_t struct_size;
    uint32_t wait_count, signal_count;
    const skin_semaphore_submit *waits;
    const skin_semaphore_submit *signals;
} skin_submit_info;

/* Output structs: set struct_type and struct_size; the library writes the rest. */
typedef struct skin_frame_info {
    uint32_t struct_type; /* SKIN_STRUCT_FRAME_INFO */
    uint32_t struct_size;
    uint32_t width, height;
    double gpu_ms;         /* sum of the per-pass GPU times (timestamp queries) */
    double cpu_record_ms;  /* building, compiling (cached) and recording the frame graph */
    double submit_wait_ms; /* submit to fence */
    uint32_t pass_count;   /* timed passes */
    uint32_t graph_cache_hit; /* 1 if the compiled frame graph came from the cache */
} skin_frame_info;

typedef struct skin_recorded_frame {
    uint32_t struct_type; /* SKIN_STRUCT_RECORDED_FRAME */
    uint32_t struct_size;
    uint64_t frame;
    uint32_t slot; /* frame % frames_in_flight */
    uint32_t graph_cache_hit;
    double cpu_record_ms;
} skin_recorded_frame;

typedef struct skin_frame_timings {
    uint32_t struct_type; /* SKIN_STRUCT_FRAME_TIMINGS */
    uint32_t struct_size;
    uint32_t available;  /* 0 until a frame has finished */
    uint32_t pass_count; /* passes of that frame (all of them, even if fewer were written) */
    uint64_t frame;
    double gpu_ms; /* first command to last */
} skin_frame_timings;

typedef struct skin_pass_time {
    char name[SKIN_PASS_NAME_BYTES]; /* NUL-terminated, truncated */
    double ms;
} skin_pass_time;

typedef struct skin_context_counters {
    uint32_t struct_type; /* SKIN_STRUCT_CONTEXT_COUNTERS */
    uint32_t struct_size;
    uint64_t live_objects;      /* device objects made through the context and alive now */
    uint64_t allocations;       /* device memory allocations made so far */
    uint64_t blocking_calls;    /* calls that waited for the GPU (slot reuse waits not included) */
    uint64_t slot_reuse_waits;  /* waits for a frame slot's previous frame before reusing it */
    uint64_t device_wait_idles; /* vkDeviceWaitIdle calls */
    uint64_t queue_wait_idles;  /* vkQueueWaitIdle calls */
} skin_context_counters;

/* SKIN_ABI_VERSION of the library; compare with the header's at start-up. */
uint32_t skin_abi_version(void);

/* ---- Contexts ---- */

/* A context with its own instance and device. */
skin_status skin_context_create(const skin_context_desc *desc, skin_context **out);

/* A context on an engine's instance/device/queue (see skin_external_handles). */
skin_status skin_context_create_external(const skin_external_handles *handles, skin_context **out);

/* The device name, NUL-terminated, into buf[0..len). If it does not fit it is truncated and
 * SKIN_ERROR_BUFFER_TOO_SMALL says how many bytes are needed. buf may be NULL only if len is 0. */
skin_status skin_context_device_name(const skin_context *ctx, char *buf, size_t len);

/* Live device objects, allocations and blocking calls so far. */
skin_status skin_context_get_counters(const skin_context *ctx, skin_context_counters *out);

/*
 * Destroys the context. NULL is a no-op (SKIN_OK). While renderers made on it are alive it returns
 * SKIN_ERROR_LIVE_RENDERERS and destroys nothing. SKIN_ERROR_TEARDOWN: the context IS destroyed,
 * but objects leaked or validation messages were captured (listed in the message). An engine's
 * device is not waited idle. A destroyed handle gives SKIN_ERROR_INVALID_HANDLE.
 */
skin_status skin_context_destroy(skin_context *ctx);

/* ---- Renderers ---- */

/* A renderer for the scene file at scene_toml_path (relative paths inside resolve against the file's
 * folder; sections it leaves out come from the default scene); scene_toml_path may be NULL: the
 * default scene (the Lee Perry-Smith head scan). 2 frames in flight. */
skin_status skin_renderer_create(skin_context *ctx, const char *scene_toml_path, skin_renderer **out);

/* A renderer for scene TOML text. base_dir may be NULL (the current directory): relative paths in
 * the text resolve against it. Error messages call the text "toml_text". 2 frames in flight. */
skin_status skin_renderer_create_from_toml(skin_context *ctx, const char *toml_text,
                                           const char *base_dir, skin_renderer **out);

/* A renderer for a scene given by calls (see skin_renderer_create_info). */
skin_status skin_renderer_create_with(skin_context *ctx, const skin_renderer_create_info *info,
                                      skin_renderer **out);

/* Output size of skin_renderer_render in pixels: the camera's width and height. */
skin_status skin_renderer_size(const skin_renderer *renderer, uint32_t *width, uint32_t *height);

/* Per-frame state: each call checks its input and changes nothing on error; a change reaches the
 * GPU with the next frame. */
skin_status skin_renderer_set_camera(skin_renderer *renderer, const skin_camera *camera);
/* lights may be NULL when count is 0; at most 4. */
skin_status skin_renderer_set_lights(skin_renderer *renderer, const skin_light *lights,
                                     uint32_t count);
skin_status skin_renderer_set_environment(skin_renderer *renderer,
                                          const skin_environment_desc *environment);
/* Refits the profile; reloads only the maps whose source changed. */
skin_status skin_renderer_set_material(skin_renderer *renderer, const skin_material_desc *material);
/* rho_s 0..1, roughness 0.01..1, mix 0..1: uniforms only. */
skin_status skin_renderer_set_material_scalars(skin_renderer *renderer, float rho_s,
                                               float roughness, float mix);
/* 2..8; presets and physical materials only (a table is fixed: SKIN_ERROR_INVALID_ARGUMENT). */
skin_status skin_renderer_set_gaussian_count(skin_renderer *renderer, uint32_t count);
/* The toggles; irradiance_size / shadow_size must be 0 or unchanged (else SKIN_ERROR_UNSUPPORTED). */
skin_status skin_renderer_set_settings(skin_renderer *renderer, const skin_render_settings *settings);
/*
 * A deforming mesh: new positions and normals (3 floats each per vertex) and optionally tangents
 * (4 per vertex; NULL: recomputed from the UVs) for all vertex_count vertices, in the mesh's order.
 * vertex_count must equal the mesh's: another is SKIN_ERROR_INVALID_ARGUMENT naming both.
 */
skin_status skin_renderer_update_vertices(skin_renderer *renderer, const float *positions,
                                          const float *normals, const float *tangents,
                                          uint32_t vertex_count);

/* ---- Frames ----
 * Frame f uses slot f % frames_in_flight of per-frame resources. Frame indices increase. Before
 * recording frame f the GPU must have finished the frame last recorded into its slot (frame
 * f - frames_in_flight: wait for its fence), else SKIN_ERROR_CALL_ORDER (checked without waiting).
 * Every recorded frame must be submitted, in order, on the context's queue, or discarded. */

/*
 * Records frame `frame` into the engine's cmd (a primary command buffer of the context's queue
 * family, recording, outside a render pass), rendering into target. The render graph places the
 * barriers from target->initial to target->final_state. out may be NULL. On error cmd's contents
 * are undefined (reset it).
 */
skin_status skin_renderer_record(skin_renderer *renderer, struct VkCommandBuffer_T *cmd,
                                 const skin_frame_target *target, uint64_t frame,
                                 skin_recorded_frame *out);

/* Records frame `frame` into the renderer's own command buffer and submits it on the context's
 * queue (under the queue lock) with submit's waits and signals (submit may be NULL). Never waits
 * for the frame it submits; waits for the slot's previous one if still running. out may be NULL. */
skin_status skin_renderer_submit(skin_renderer *renderer, const skin_frame_target *target,
                                 uint64_t frame, const skin_submit_info *submit,
                                 skin_recorded_frame *out);

/* Forgets a recorded frame that will never be submitted. */
skin_status skin_renderer_discard_frame(skin_renderer *renderer, uint64_t frame);

/* Waits for the frames skin_renderer_submit / skin_renderer_render submitted. */
skin_status skin_renderer_wait_submitted(skin_renderer *renderer);

/* GPU times of the newest finished frame (collected without waiting): up to pass_capacity entries
 * into passes (may be NULL if pass_capacity is 0); out->pass_count is the full count. */
skin_status skin_renderer_frame_timings(skin_renderer *renderer, skin_frame_timings *out,
                                        skin_pass_time *passes, uint32_t pass_capacity);

/*
 * Tools and tests: renders animation frame `frame` into the renderer's own image, waits for the
 * GPU, and copies the final linear radiance into out_rgba: width * height * 4 floats, RGBA, top row
 * first. If out_len_floats is smaller, nothing is rendered and SKIN_ERROR_BUFFER_TOO_SMALL says how
 * many floats are needed. info may be NULL; it is written only on SKIN_OK.
 */
skin_status skin_renderer_render(skin_renderer *renderer, uint32_t frame, float *out_rgba,
                                 size_t out_len_floats, skin_frame_info *info);

/* Destroys the renderer's device objects (waiting for frames it submitted itself). NULL is a
 * no-op. While a frame recorded into an engine's command buffer has not finished on the GPU it
 * returns SKIN_ERROR_CALL_ORDER and destroys nothing. */
skin_status skin_renderer_destroy(skin_renderer *renderer);

/* ---- Errors ---- */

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
