/*
 * skin in an engine's frame loop, in C99: the engine owns the instance (with its own validation
 * messenger: validation + synchronization validation), the device, two target images, the command
 * buffers and the fences. skin records each frame into the engine's command buffer, with 2 frames
 * in flight, while the engine moves the camera and deforms the mesh every frame. At the end the
 * engine reads its own image back and writes the final state and image to argv[1] for the test
 * (tests/engine.rs), which renders the same state through the Rust API and compares.
 *
 * Build: cc -std=c99 -Wall -Wextra -Werror -pedantic -I crates/skin-capi/include engine.c \
 *          libskin_capi.a -lvulkan -lstdc++ -lgcc_s -lutil -lrt -lpthread -lm -ldl -lc
 * Run:   ./engine out.bin      (exit status 0: every check passed, zero validation messages)
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <vulkan/vulkan.h>

#include "skin.h"

#define FRAMES 8
#define IN_FLIGHT 2
#define SIZE 64
#define GRID 33 /* vertices per side of the plane */
#define PLANE_MM 300.0f
#define WAVE_MM 12.0f

static int validation_messages = 0;

static VKAPI_ATTR VkBool32 VKAPI_CALL on_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                 VkDebugUtilsMessageTypeFlagsEXT types,
                                                 const VkDebugUtilsMessengerCallbackDataEXT *data,
                                                 void *user) {
    (void)types;
    (void)user;
    if (severity & (VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT |
                    VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT)) {
        validation_messages++;
        fprintf(stderr, "validation: %s\n", data->pMessage);
    }
    return VK_FALSE;
}

#define VK_CHECK(call)                                                                             \
    do {                                                                                           \
        VkResult r_ = (call);                                                                      \
        if (r_ != VK_SUCCESS) {                                                                    \
            fprintf(stderr, "%s:%d: %s = %d\n", __FILE__, __LINE__, #call, (int)r_);               \
            exit(1);                                                                               \
        }                                                                                          \
    } while (0)

static void skin_check(skin_status s, const char *what) {
    if (s == SKIN_OK) return;
    {
        char msg[2048];
        skin_last_error(msg, sizeof msg);
        fprintf(stderr, "%s failed: %s\n  %s\n", what, skin_status_string(s), msg);
    }
    exit(1);
}

static int failures = 0;

/* A call that must fail with `want`, and say why. */
static void expect_status(skin_status got, skin_status want, const char *what) {
    char msg[2048];
    skin_last_error(msg, sizeof msg);
    if (got != want) {
        fprintf(stderr, "misuse %s: got %s, want %s (%s)\n", what, skin_status_string(got),
                skin_status_string(want), msg);
        failures++;
    } else {
        printf("misuse %s -> %d: %s\n", what, (int)got, msg);
    }
}

static uint32_t memory_type(VkPhysicalDevice pd, uint32_t bits, VkMemoryPropertyFlags want) {
    VkPhysicalDeviceMemoryProperties mp;
    uint32_t i;
    vkGetPhysicalDeviceMemoryProperties(pd, &mp);
    for (i = 0; i < mp.memoryTypeCount; i++)
        if ((bits & (1u << i)) && (mp.memoryTypes[i].propertyFlags & want) == want) return i;
    fprintf(stderr, "no memory type for bits %x flags %x\n", bits, (unsigned)want);
    exit(1);
}

/* The deformed plane of frame f: z = A sin(2 pi x / L + phase), normals from the slope. */
static void deform(int f, float *pos, float *nrm) {
    const float two_pi = 6.28318531f;
    float phase = 0.7f * (float)f;
    int i, j;
    for (j = 0; j < GRID; j++)
        for (i = 0; i < GRID; i++) {
            int v = j * GRID + i;
            float x = PLANE_MM * ((float)i / (GRID - 1) - 0.5f);
            float y = PLANE_MM * ((float)j / (GRID - 1) - 0.5f);
            float k = two_pi / PLANE_MM;
            float z = WAVE_MM * sinf(k * x + phase);
            float slope = WAVE_MM * k * cosf(k * x + phase);
            float len = sqrtf(slope * slope + 1.0f);
            pos[3 * v] = x;
            pos[3 * v + 1] = y;
            pos[3 * v + 2] = z;
            nrm[3 * v] = -slope / len;
            nrm[3 * v + 1] = 0.0f;
            nrm[3 * v + 2] = 1.0f / len;
        }
}

static skin_camera camera_of(int f) {
    skin_camera c;
    float a = 0.06f * (float)f;
    memset(&c, 0, sizeof c);
    c.struct_type = SKIN_STRUCT_CAMERA;
    c.struct_size = sizeof c;
    c.position[0] = 600.0f * sinf(a);
    c.position[1] = 40.0f;
    c.position[2] = 600.0f * cosf(a);
    c.up[1] = 1.0f;
    c.fov_y_deg = 30.0f;
    c.width = SIZE;
    c.height = SIZE;
    return c;
}

int main(int argc, char **argv) {
    const char *layer = "VK_LAYER_KHRONOS_validation";
    const char *instance_exts[] = {VK_EXT_DEBUG_UTILS_EXTENSION_NAME};
    const char *device_exts[] = {VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME};
    VkValidationFeatureEnableEXT sync_validation =
        VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT;
    VkDebugUtilsMessengerCreateInfoEXT mci;
    VkValidationFeaturesEXT vf;
    VkApplicationInfo app;
    VkInstanceCreateInfo ici;
    VkInstance instance;
    PFN_vkCreateDebugUtilsMessengerEXT create_messenger;
    PFN_vkDestroyDebugUtilsMessengerEXT destroy_messenger;
    VkDebugUtilsMessengerEXT messenger;
    VkPhysicalDevice pds[8], pd = VK_NULL_HANDLE;
    uint32_t pd_count = 8, family = 0, i;
    float priority = 1.0f;
    VkDeviceQueueCreateInfo qci;
    VkPhysicalDeviceVulkan13Features f13;
    VkDeviceCreateInfo dci;
    VkDevice device;
    VkQueue queue;
    VkImage images[IN_FLIGHT];
    VkImageView views[IN_FLIGHT];
    VkDeviceMemory image_memory[IN_FLIGHT];
    VkBuffer readback;
    VkDeviceMemory readback_memory;
    VkCommandPool pool;
    VkCommandBuffer cmds[IN_FLIGHT + 1];
    VkFence fences[IN_FLIGHT + 1];
    int submitted[IN_FLIGHT] = {0, 0};
    skin_context *ctx = NULL;
    skin_renderer *renderer = NULL;
    static float positions[GRID * GRID * 3], normals[GRID * GRID * 3], uvs[GRID * GRID * 2];
    static uint32_t indices[(GRID - 1) * (GRID - 1) * 6];
    uint32_t index_count = 0;
    int f, k;
    skin_context_counters steady_start, steady_end;

    memset(&steady_start, 0, sizeof steady_start);
    steady_start.struct_type = SKIN_STRUCT_CONTEXT_COUNTERS;
    steady_start.struct_size = sizeof steady_start;
    steady_end = steady_start;
    if (argc < 2) {
        fprintf(stderr, "usage: engine OUT.bin\n");
        return 2;
    }
    if (skin_abi_version() != SKIN_ABI_VERSION) {
        fprintf(stderr, "skin.h is ABI %u, the library %u\n", SKIN_ABI_VERSION, skin_abi_version());
        return 1;
    }

    /* ---- The engine's instance, with its own messenger ---- */
    memset(&mci, 0, sizeof mci);
    mci.sType = VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT;
    mci.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT |
                          VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
    mci.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                      VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                      VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
    mci.pfnUserCallback = on_message;
    memset(&vf, 0, sizeof vf);
    vf.sType = VK_STRUCTURE_TYPE_VALIDATION_FEATURES_EXT;
    vf.pNext = &mci;
    vf.enabledValidationFeatureCount = 1;
    vf.pEnabledValidationFeatures = &sync_validation;
    memset(&app, 0, sizeof app);
    app.sType = VK_STRUCTURE_TYPE_APPLICATION_INFO;
    app.pApplicationName = "engine.c";
    app.apiVersion = VK_API_VERSION_1_3;
    memset(&ici, 0, sizeof ici);
    ici.sType = VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO;
    ici.pNext = &vf;
    ici.pApplicationInfo = &app;
    ici.enabledLayerCount = 1;
    ici.ppEnabledLayerNames = &layer;
    ici.enabledExtensionCount = 1;
    ici.ppEnabledExtensionNames = instance_exts;
    VK_CHECK(vkCreateInstance(&ici, NULL, &instance));
    create_messenger = (PFN_vkCreateDebugUtilsMessengerEXT)vkGetInstanceProcAddr(
        instance, "vkCreateDebugUtilsMessengerEXT");
    destroy_messenger = (PFN_vkDestroyDebugUtilsMessengerEXT)vkGetInstanceProcAddr(
        instance, "vkDestroyDebugUtilsMessengerEXT");
    if (!create_messenger || !destroy_messenger) {
        fprintf(stderr, "no VK_EXT_debug_utils\n");
        return 1;
    }
    VK_CHECK(create_messenger(instance, &mci, NULL, &messenger));

    /* ---- A 1.3 device with a graphics + compute queue that has timestamps ---- */
    VK_CHECK(vkEnumeratePhysicalDevices(instance, &pd_count, pds));
    for (i = 0; i < pd_count && pd == VK_NULL_HANDLE; i++) {
        VkPhysicalDeviceProperties props;
        VkQueueFamilyProperties families[16];
        uint32_t n = 16, q;
        vkGetPhysicalDeviceProperties(pds[i], &props);
        if (props.apiVersion < VK_API_VERSION_1_3) continue;
        vkGetPhysicalDeviceQueueFamilyProperties(pds[i], &n, families);
        for (q = 0; q < n; q++)
            if ((families[q].queueFlags & (VK_QUEUE_GRAPHICS_BIT | VK_QUEUE_COMPUTE_BIT)) ==
                    (VK_QUEUE_GRAPHICS_BIT | VK_QUEUE_COMPUTE_BIT) &&
                families[q].timestampValidBits > 0) {
                pd = pds[i];
                family = q;
                printf("device %s\n", props.deviceName);
                break;
            }
    }
    if (pd == VK_NULL_HANDLE) {
        fprintf(stderr, "no Vulkan 1.3 device with a graphics+compute queue\n");
        return 1;
    }
    memset(&qci, 0, sizeof qci);
    qci.sType = VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO;
    qci.queueFamilyIndex = family;
    qci.queueCount = 1;
    qci.pQueuePriorities = &priority;
    memset(&f13, 0, sizeof f13);
    f13.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES;
    f13.synchronization2 = VK_TRUE;
    f13.dynamicRendering = VK_TRUE;
    memset(&dci, 0, sizeof dci);
    dci.sType = VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO;
    dci.pNext = &f13;
    dci.queueCreateInfoCount = 1;
    dci.pQueueCreateInfos = &qci;
    dci.enabledExtensionCount = 1;
    dci.ppEnabledExtensionNames = device_exts;
    VK_CHECK(vkCreateDevice(pd, &dci, NULL, &device));
    vkGetDeviceQueue(device, family, 0, &queue);

    /* ---- The engine's targets (one per frame in flight), readback buffer, commands ---- */
    for (k = 0; k < IN_FLIGHT; k++) {
        VkImageCreateInfo ii;
        VkMemoryRequirements req;
        VkMemoryAllocateInfo mai;
        VkImageViewCreateInfo vi;
        memset(&ii, 0, sizeof ii);
        ii.sType = VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO;
        ii.imageType = VK_IMAGE_TYPE_2D;
        ii.format = VK_FORMAT_R32G32B32A32_SFLOAT;
        ii.extent.width = SIZE;
        ii.extent.height = SIZE;
        ii.extent.depth = 1;
        ii.mipLevels = 1;
        ii.arrayLayers = 1;
        ii.samples = VK_SAMPLE_COUNT_1_BIT;
        ii.tiling = VK_IMAGE_TILING_OPTIMAL;
        ii.usage = VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT;
        VK_CHECK(vkCreateImage(device, &ii, NULL, &images[k]));
        vkGetImageMemoryRequirements(device, images[k], &req);
        memset(&mai, 0, sizeof mai);
        mai.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO;
        mai.allocationSize = req.size;
        mai.memoryTypeIndex = memory_type(pd, req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
        VK_CHECK(vkAllocateMemory(device, &mai, NULL, &image_memory[k]));
        VK_CHECK(vkBindImageMemory(device, images[k], image_memory[k], 0));
        memset(&vi, 0, sizeof vi);
        vi.sType = VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO;
        vi.image = images[k];
        vi.viewType = VK_IMAGE_VIEW_TYPE_2D;
        vi.format = ii.format;
        vi.subresourceRange.aspectMask = VK_IMAGE_ASPECT_COLOR_BIT;
        vi.subresourceRange.levelCount = 1;
        vi.subresourceRange.layerCount = 1;
        VK_CHECK(vkCreateImageView(device, &vi, NULL, &views[k]));
    }
    {
        VkBufferCreateInfo bi;
        VkMemoryRequirements req;
        VkMemoryAllocateInfo mai;
        memset(&bi, 0, sizeof bi);
        bi.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO;
        bi.size = SIZE * SIZE * 16;
        bi.usage = VK_BUFFER_USAGE_TRANSFER_DST_BIT;
        VK_CHECK(vkCreateBuffer(device, &bi, NULL, &readback));
        vkGetBufferMemoryRequirements(device, readback, &req);
        memset(&mai, 0, sizeof mai);
        mai.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO;
        mai.allocationSize = req.size;
        mai.memoryTypeIndex = memory_type(pd, req.memoryTypeBits,
                                          VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT |
                                              VK_MEMORY_PROPERTY_HOST_COHERENT_BIT);
        VK_CHECK(vkAllocateMemory(device, &mai, NULL, &readback_memory));
        VK_CHECK(vkBindBufferMemory(device, readback, readback_memory, 0));
    }
    {
        VkCommandPoolCreateInfo pi;
        VkCommandBufferAllocateInfo ai;
        VkFenceCreateInfo fi;
        memset(&pi, 0, sizeof pi);
        pi.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO;
        pi.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
        pi.queueFamilyIndex = family;
        VK_CHECK(vkCreateCommandPool(device, &pi, NULL, &pool));
        memset(&ai, 0, sizeof ai);
        ai.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO;
        ai.commandPool = pool;
        ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
        ai.commandBufferCount = IN_FLIGHT + 1;
        VK_CHECK(vkAllocateCommandBuffers(device, &ai, cmds));
        memset(&fi, 0, sizeof fi);
        fi.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO;
        for (k = 0; k < IN_FLIGHT + 1; k++) VK_CHECK(vkCreateFence(device, &fi, NULL, &fences[k]));
    }

    /* ---- skin on the engine's objects ---- */
    {
        skin_external_handles h;
        memset(&h, 0, sizeof h);
        h.struct_type = SKIN_STRUCT_EXTERNAL_HANDLES;
        h.struct_size = sizeof h;
        h.get_instance_proc_addr = vkGetInstanceProcAddr; /* no cast needed */
        h.instance = instance;
        h.instance_api_version = app.apiVersion;
        h.physical_device = pd;
        h.device = device;
        h.queue = queue;
        h.queue_family = family;
        h.enabled_device_extensions = device_exts;
        h.enabled_device_extension_count = 1;
        h.debug_utils_enabled = 1;
        h.enabled_features = &f13;
        skin_check(skin_context_create_external(&h, &ctx), "skin_context_create_external");
    }
    {
        /* The plane as a mesh in memory, Skin1 as physical parameters, one directional light. */
        skin_mesh_desc mesh;
        skin_material_desc material;
        skin_camera camera = camera_of(0);
        skin_light light;
        skin_environment_desc env;
        skin_render_settings settings;
        skin_renderer_create_info info;
        int x, y;
        deform(0, positions, normals);
        for (y = 0; y < GRID; y++)
            for (x = 0; x < GRID; x++) {
                uvs[2 * (y * GRID + x)] = (float)x / (GRID - 1);
                uvs[2 * (y * GRID + x) + 1] = (float)y / (GRID - 1);
            }
        for (y = 0; y < GRID - 1; y++)
            for (x = 0; x < GRID - 1; x++) {
                uint32_t a = (uint32_t)(y * GRID + x), b = a + 1, c = a + GRID, d = c + 1;
                uint32_t quad[6];
                quad[0] = a; quad[1] = b; quad[2] = d; quad[3] = a; quad[4] = d; quad[5] = c;
                memcpy(indices + index_count, quad, sizeof quad);
                index_count += 6;
            }
        memset(&mesh, 0, sizeof mesh);
        mesh.struct_type = SKIN_STRUCT_MESH_DESC;
        mesh.struct_size = sizeof mesh;
        mesh.vertex_count = GRID * GRID;
        mesh.index_count = index_count;
        mesh.positions = positions;
        mesh.normals = normals;
        mesh.uvs = uvs;
        mesh.indices = indices;
        memset(&material, 0, sizeof material);
        material.struct_type = SKIN_STRUCT_MATERIAL_DESC;
        material.struct_size = sizeof material;
        material.profile = SKIN_PROFILE_PHYSICAL;
        material.sigma_a[0] = 0.032f; material.sigma_a[1] = 0.17f; material.sigma_a[2] = 0.48f;
        material.sigma_s_prime[0] = 0.74f; material.sigma_s_prime[1] = 0.88f;
        material.sigma_s_prime[2] = 1.01f;
        material.eta = 1.3f;
        material.albedo[0] = material.albedo[1] = material.albedo[2] = 1.0f;
        material.rho_s = 0.18f;
        material.roughness = 0.35f;
        material.mix = 0.5f;
        memset(&light, 0, sizeof light);
        light.struct_type = SKIN_STRUCT_LIGHT;
        light.struct_size = sizeof light;
        light.kind = SKIN_LIGHT_DIRECTIONAL;
        light.direction[0] = -0.3f; light.direction[2] = -1.0f;
        light.radiance[0] = light.radiance[1] = light.radiance[2] = 3.14159265f;
        memset(&env, 0, sizeof env);
        env.struct_type = SKIN_STRUCT_ENVIRONMENT_DESC;
        env.struct_size = sizeof env;
        env.constant[0] = 0.02f; env.constant[1] = 0.02f; env.constant[2] = 0.03f;
        env.intensity = 1.0f;
        memset(&settings, 0, sizeof settings);
        settings.struct_type = SKIN_STRUCT_RENDER_SETTINGS;
        settings.struct_size = sizeof settings;
        settings.irradiance_size = 128;
        settings.shadow_size = 128;
        settings.stretch = 1;
        settings.seams = 1;
        memset(&info, 0, sizeof info);
        info.struct_type = SKIN_STRUCT_RENDERER_CREATE_INFO;
        info.struct_size = sizeof info;
        info.mesh = &mesh;
        info.material = &material;
        info.camera = &camera;
        info.lights = &light;
        info.light_count = 1;
        info.frames_in_flight = IN_FLIGHT;
        info.environment = &env;
        info.settings = &settings;
        skin_check(skin_renderer_create_with(ctx, &info, &renderer), "skin_renderer_create_with");
    }

    /* ---- The frame loop: 2 in flight, camera and mesh change every frame ---- */
    for (f = 0; f < FRAMES; f++) {
        int slot = f % IN_FLIGHT;
        VkCommandBuffer cmd = cmds[slot];
        VkCommandBufferBeginInfo begin;
        skin_frame_target target;
        skin_recorded_frame recorded;
        skin_camera camera = camera_of(f);
        VkCommandBufferSubmitInfo cbsi;
        VkSubmitInfo2 si;
        if (submitted[slot]) { /* the engine's own wait for frame f - 2 */
            VK_CHECK(vkWaitForFences(device, 1, &fences[slot], VK_TRUE, UINT64_MAX));
            VK_CHECK(vkResetFences(device, 1, &fences[slot]));
        }
        if (f == 2) skin_check(skin_context_get_counters(ctx, &steady_start), "counters");
        skin_check(skin_renderer_set_camera(renderer, &camera), "skin_renderer_set_camera");
        deform(f, positions, normals);
        if (f == 3) /* misuse: a deforming mesh update with the wrong vertex count */
            expect_status(skin_renderer_update_vertices(renderer, positions, normals, NULL,
                                                        GRID * GRID - 1),
                          SKIN_ERROR_INVALID_ARGUMENT, "update_vertices(wrong vertex count)");
        skin_check(skin_renderer_update_vertices(renderer, positions, normals, NULL, GRID * GRID),
                   "skin_renderer_update_vertices");

        memset(&begin, 0, sizeof begin);
        begin.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
        begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
        VK_CHECK(vkResetCommandBuffer(cmd, 0));
        VK_CHECK(vkBeginCommandBuffer(cmd, &begin));

        memset(&target, 0, sizeof target);
        target.struct_type = SKIN_STRUCT_FRAME_TARGET;
        target.struct_size = sizeof target;
        target.image = images[slot];
        target.view = views[slot];
        target.format = VK_FORMAT_R32G32B32A32_SFLOAT;
        target.usage = VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT;
        target.width = SIZE;
        target.height = SIZE;
        /* Contents discarded; the last use (frame f - 2) was the copy stage its final state named. */
        target.initial.layout = VK_IMAGE_LAYOUT_UNDEFINED;
        target.initial.stage_mask = f < IN_FLIGHT ? VK_PIPELINE_STAGE_2_NONE : VK_PIPELINE_STAGE_2_COPY_BIT;
        target.final_state.layout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
        target.final_state.stage_mask = VK_PIPELINE_STAGE_2_COPY_BIT;
        target.final_state.access_mask = VK_ACCESS_2_TRANSFER_READ_BIT;
        target.clear = 1;

        if (f == 3) {
            /* misuse: an unsupported format, and a frame index that goes backwards */
            skin_frame_target bad = target;
            memset(&recorded, 0, sizeof recorded);
            recorded.struct_type = SKIN_STRUCT_RECORDED_FRAME;
            recorded.struct_size = sizeof recorded;
            bad.format = VK_FORMAT_R8G8B8_UNORM;
            expect_status(skin_renderer_record(renderer, cmd, &bad, (uint64_t)f, &recorded),
                          SKIN_ERROR_UNSUPPORTED, "record(R8G8B8_UNORM target)");
            bad = target;
            bad.struct_size = 8;
            expect_status(skin_renderer_record(renderer, cmd, &bad, (uint64_t)f, &recorded),
                          SKIN_ERROR_INVALID_ARGUMENT, "record(target->struct_size = 8)");
            expect_status(skin_renderer_record(renderer, cmd, &target, 1, &recorded),
                          SKIN_ERROR_CALL_ORDER, "record(frame 1 after frame 2)");
            VK_CHECK(vkResetCommandBuffer(cmd, 0)); /* its contents are undefined after an error */
            VK_CHECK(vkBeginCommandBuffer(cmd, &begin));
        }
        memset(&recorded, 0, sizeof recorded);
        recorded.struct_type = SKIN_STRUCT_RECORDED_FRAME;
        recorded.struct_size = sizeof recorded;
        skin_check(skin_renderer_record(renderer, cmd, &target, (uint64_t)f, &recorded),
                   "skin_renderer_record");
        VK_CHECK(vkEndCommandBuffer(cmd));

        memset(&cbsi, 0, sizeof cbsi);
        cbsi.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_SUBMIT_INFO;
        cbsi.commandBuffer = cmd;
        memset(&si, 0, sizeof si);
        si.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO_2;
        si.commandBufferInfoCount = 1;
        si.pCommandBufferInfos = &cbsi;
        VK_CHECK(vkQueueSubmit2(queue, 1, &si, fences[slot]));
        submitted[slot] = 1;
        printf("frame %d slot %u cpu_record_ms %.3f cache_hit %u\n", f, recorded.slot,
               recorded.cpu_record_ms, recorded.graph_cache_hit);
    }
    skin_check(skin_context_get_counters(ctx, &steady_end), "counters");
    printf("steady frames 2..%d: allocations +%llu blocking_calls +%llu\n", FRAMES - 1,
           (unsigned long long)(steady_end.allocations - steady_start.allocations),
           (unsigned long long)(steady_end.blocking_calls - steady_start.blocking_calls));
    if (steady_end.allocations != steady_start.allocations ||
        steady_end.blocking_calls != steady_start.blocking_calls) {
        fprintf(stderr, "steady-state frames allocated or blocked\n");
        failures++;
    }
    for (k = 0; k < IN_FLIGHT; k++)
        if (submitted[k]) VK_CHECK(vkWaitForFences(device, 1, &fences[k], VK_TRUE, UINT64_MAX));

    /* ---- GPU times of the last completed frame ---- */
    {
        skin_frame_timings t;
        skin_pass_time passes[32];
        memset(&t, 0, sizeof t);
        t.struct_type = SKIN_STRUCT_FRAME_TIMINGS;
        t.struct_size = sizeof t;
        skin_check(skin_renderer_frame_timings(renderer, &t, passes, 32), "frame_timings");
        printf("timings available %u frame %llu gpu_ms %.3f passes %u\n", t.available,
               (unsigned long long)t.frame, t.gpu_ms, t.pass_count);
        for (i = 0; i < t.pass_count && i < 32; i++) printf("  pass %s %.3f\n", passes[i].name, passes[i].ms);
        if (!t.available || t.frame != FRAMES - 1 || t.pass_count == 0) {
            fprintf(stderr, "no timings of the last frame\n");
            failures++;
        }
    }

    /* ---- The engine reads back its own image of the last frame ---- */
    {
        int last = (FRAMES - 1) % IN_FLIGHT;
        VkCommandBuffer cmd = cmds[IN_FLIGHT];
        VkCommandBufferBeginInfo begin;
        VkBufferImageCopy region;
        VkMemoryBarrier2 mb;
        VkDependencyInfo dep;
        VkSubmitInfo si;
        void *mapped;
        FILE *out;
        uint32_t header[4];
        skin_camera camera = camera_of(FRAMES - 1);
        memset(&begin, 0, sizeof begin);
        begin.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
        VK_CHECK(vkBeginCommandBuffer(cmd, &begin));
        memset(&region, 0, sizeof region);
        region.imageSubresource.aspectMask = VK_IMAGE_ASPECT_COLOR_BIT;
        region.imageSubresource.layerCount = 1;
        region.imageExtent.width = SIZE;
        region.imageExtent.height = SIZE;
        region.imageExtent.depth = 1;
        vkCmdCopyImageToBuffer(cmd, images[last], VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, readback, 1,
                               &region);
        memset(&mb, 0, sizeof mb);
        mb.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER_2;
        mb.srcStageMask = VK_PIPELINE_STAGE_2_COPY_BIT;
        mb.srcAccessMask = VK_ACCESS_2_TRANSFER_WRITE_BIT;
        mb.dstStageMask = VK_PIPELINE_STAGE_2_HOST_BIT;
        mb.dstAccessMask = VK_ACCESS_2_HOST_READ_BIT;
        memset(&dep, 0, sizeof dep);
        dep.sType = VK_STRUCTURE_TYPE_DEPENDENCY_INFO;
        dep.memoryBarrierCount = 1;
        dep.pMemoryBarriers = &mb;
        vkCmdPipelineBarrier2(cmd, &dep);
        VK_CHECK(vkEndCommandBuffer(cmd));
        memset(&si, 0, sizeof si);
        si.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
        si.commandBufferCount = 1;
        si.pCommandBuffers = &cmd;
        VK_CHECK(vkQueueSubmit(queue, 1, &si, fences[IN_FLIGHT]));
        VK_CHECK(vkWaitForFences(device, 1, &fences[IN_FLIGHT], VK_TRUE, UINT64_MAX));
        VK_CHECK(vkMapMemory(device, readback_memory, 0, SIZE * SIZE * 16, 0, &mapped));
        out = fopen(argv[1], "wb");
        if (!out) {
            fprintf(stderr, "cannot write %s\n", argv[1]);
            return 1;
        }
        header[0] = SIZE;
        header[1] = SIZE;
        header[2] = GRID * GRID;
        header[3] = index_count;
        fwrite(header, sizeof header, 1, out);
        fwrite(positions, sizeof positions, 1, out);
        fwrite(normals, sizeof normals, 1, out);
        fwrite(uvs, sizeof uvs, 1, out);
        fwrite(indices, sizeof(uint32_t), index_count, out);
        fwrite(camera.position, sizeof(float), 3, out);
        fwrite(camera.target, sizeof(float), 3, out);
        fwrite(camera.up, sizeof(float), 3, out);
        fwrite(&camera.fov_y_deg, sizeof(float), 1, out);
        fwrite(mapped, SIZE * SIZE * 16, 1, out);
        fclose(out);
        vkUnmapMemory(device, readback_memory);
    }

    /* ---- Teardown, with the misuse an engine could make on the way ---- */
    {
        VkCommandBufferBeginInfo begin;
        skin_frame_target target;
        skin_camera camera = camera_of(0);
        memset(&begin, 0, sizeof begin);
        begin.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
        memset(&target, 0, sizeof target);
        target.struct_type = SKIN_STRUCT_FRAME_TARGET;
        target.struct_size = sizeof target;
        target.image = images[0];
        target.view = views[0];
        target.format = VK_FORMAT_R32G32B32A32_SFLOAT;
        target.usage = VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT;
        target.width = SIZE;
        target.height = SIZE;
        target.initial.stage_mask = VK_PIPELINE_STAGE_2_COPY_BIT;
        target.final_state.layout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
        target.final_state.stage_mask = VK_PIPELINE_STAGE_2_COPY_BIT;
        target.final_state.access_mask = VK_ACCESS_2_TRANSFER_READ_BIT;
        target.clear = 1;
        /* A frame recorded but never submitted: destroy refuses until it is discarded. */
        VK_CHECK(vkBeginCommandBuffer(cmds[0], &begin));
        skin_check(skin_renderer_record(renderer, cmds[0], &target, FRAMES, NULL), "record");
        VK_CHECK(vkEndCommandBuffer(cmds[0]));
        expect_status(skin_renderer_destroy(renderer), SKIN_ERROR_CALL_ORDER,
                      "renderer_destroy(frame recorded, not submitted)");
        expect_status(skin_context_destroy(ctx), SKIN_ERROR_LIVE_RENDERERS,
                      "context_destroy(live renderer)");
        skin_check(skin_renderer_discard_frame(renderer, FRAMES), "discard_frame");
        VK_CHECK(vkResetCommandBuffer(cmds[0], 0));
        skin_check(skin_renderer_destroy(renderer), "skin_renderer_destroy");
        expect_status(skin_renderer_set_camera(renderer, &camera), SKIN_ERROR_INVALID_HANDLE,
                      "set_camera(destroyed renderer)");
        expect_status(skin_renderer_destroy(renderer), SKIN_ERROR_INVALID_HANDLE,
                      "renderer_destroy(twice)");
        skin_check(skin_context_destroy(ctx), "skin_context_destroy");
        expect_status(skin_context_destroy(ctx), SKIN_ERROR_INVALID_HANDLE,
                      "context_destroy(twice)");
    }
    /* The engine's device still works after skin is gone, and skin left nothing behind. */
    VK_CHECK(vkDeviceWaitIdle(device));
    for (k = 0; k < IN_FLIGHT + 1; k++) vkDestroyFence(device, fences[k], NULL);
    vkDestroyCommandPool(device, pool, NULL);
    vkDestroyBuffer(device, readback, NULL);
    vkFreeMemory(device, readback_memory, NULL);
    for (k = 0; k < IN_FLIGHT; k++) {
        vkDestroyImageView(device, views[k], NULL);
        vkDestroyImage(device, images[k], NULL);
        vkFreeMemory(device, image_memory[k], NULL);
    }
    vkDestroyDevice(device, NULL); /* the layer reports any object skin leaked on it */
    destroy_messenger(instance, messenger, NULL);
    vkDestroyInstance(instance, NULL);
    printf("validation_messages %d\n", validation_messages);
    printf("misuse_failures %d\n", failures);
    return validation_messages == 0 && failures == 0 ? 0 : 1;
}
