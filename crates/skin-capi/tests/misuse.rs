//! The C ABI's part of the bad-input corpus (issue 11; `tests/corpus/README.md` points here): every
//! entry point with NULL pointers, wrong struct tags and sizes, destroyed and foreign handles, bad
//! values and calls in the wrong order, each with the documented status and a message naming the
//! function and the argument. Then a bounded call-sequence fuzzer: random sequences of ABI calls
//! with random, partly invalid arguments; every call must return a status its documentation
//! allows (never SKIN_ERROR_PANIC), every failure must leave a message naming the function, and at
//! the end nothing is leaked and the engine's validation messenger has seen nothing.
//!
//! Longer fuzz run: `SKIN_CAPI_FUZZ_CALLS=20000 SKIN_CAPI_FUZZ_SEED=7 cargo test -p skin-capi
//! --release --test misuse -- --nocapture call_sequences`.

// The table's bodies are blocks inside the macro's `unsafe { }`.
#![allow(unused_braces)]

mod common;

use std::ffi::{c_char, CString};
use std::ptr;

use ash::vk;
use common::world::{World, TARGET_SIZE};
use common::*;
use rand::{Rng, SeedableRng};
use skin_capi::*;

const GARBAGE_RENDERER: *mut SkinRenderer = 0x0E00_0000_7777_0001usize as *mut SkinRenderer;
const GARBAGE_CONTEXT: *mut SkinContext = 0x0C00_0000_7777_0001usize as *mut SkinContext;

fn camera() -> SkinCamera {
    SkinCamera {
        position: [0.0, 0.0, 500.0],
        up: [0.0, 1.0, 0.0],
        fov_y_deg: 30.0,
        width: 32,
        height: 32,
        ..Default::default()
    }
}

fn light() -> SkinLight {
    SkinLight {
        kind: SKIN_LIGHT_DIRECTIONAL,
        direction: [0.0, 0.0, -1.0],
        radiance: [1.0; 3],
        ..Default::default()
    }
}

fn settings() -> SkinRenderSettings {
    SkinRenderSettings {
        stretch: 1,
        seams: 1,
        ..Default::default()
    }
}

fn environment() -> SkinEnvironmentDesc {
    SkinEnvironmentDesc {
        constant: [0.1; 3],
        intensity: 1.0,
        ..Default::default()
    }
}

fn recorded() -> SkinRecordedFrame {
    SkinRecordedFrame::default()
}

/// A case's call: the world, a live renderer and a destroyed one.
type CaseFn = Box<dyn Fn(&World, *mut SkinRenderer, *mut SkinRenderer) -> SkinStatus>;

/// One row of the table: what is called, the status it must return and what its message names.
struct Case {
    name: &'static str,
    want: SkinStatus,
    needles: &'static [&'static str],
    call: CaseFn,
}

macro_rules! case {
    ($name:expr, $want:expr, [$($n:expr),*], |$w:ident, $r:ident, $dead:ident| $body:expr) => {
        Case {
            name: $name,
            want: $want,
            needles: &[$($n),*],
            // SAFETY (every case): pointers are NULL, garbage handles (never dereferenced: looked
            // up), or valid locals; that is what the table tests.
            call: Box::new(move |$w: &World, $r: *mut SkinRenderer, $dead: *mut SkinRenderer| {
                #[allow(unused_unsafe, clippy::macro_metavars_in_unsafe)]
                unsafe { $body }
            }),
        }
    };
}

fn table() -> Vec<Case> {
    let n = SKIN_ERROR_NULL_POINTER;
    let inv = SKIN_ERROR_INVALID_ARGUMENT;
    let h = SKIN_ERROR_INVALID_HANDLE;
    let order = SKIN_ERROR_CALL_ORDER;
    let unsup = SKIN_ERROR_UNSUPPORTED;
    let small = SKIN_ERROR_BUFFER_TOO_SMALL;
    vec![
        // ---- contexts
        case!(
            "context_create(desc NULL)",
            n,
            ["skin_context_create", "`desc`"],
            |_w, _r, _d| {
                let mut c = ptr::null_mut();
                skin_context_create(ptr::null(), &mut c)
            }
        ),
        case!(
            "context_create(struct_size 4)",
            inv,
            ["desc->struct_size", "= 4"],
            |_w, _r, _d| {
                let desc = SkinContextDesc {
                    struct_size: 4,
                    device_index: -1,
                    ..Default::default()
                };
                let mut c = ptr::null_mut();
                skin_context_create(&desc, &mut c)
            }
        ),
        case!(
            "context_create(wrong struct_type)",
            inv,
            ["desc->struct_type", "SKIN_STRUCT_CONTEXT_DESC"],
            |_w, _r, _d| {
                let desc = SkinContextDesc {
                    struct_type: SKIN_STRUCT_CAMERA,
                    device_index: -1,
                    ..Default::default()
                };
                let mut c = ptr::null_mut();
                skin_context_create(&desc, &mut c)
            }
        ),
        case!(
            "context_create_external(out NULL)",
            n,
            ["`out`"],
            |_w, _r, _d| {
                skin_context_create_external(&SkinExternalHandles::default(), ptr::null_mut())
            }
        ),
        case!(
            "context_create_external(size 16)",
            inv,
            ["handles->struct_size"],
            |_w, _r, _d| {
                let hs = SkinExternalHandles {
                    struct_size: 16,
                    ..Default::default()
                };
                let mut c = ptr::null_mut();
                skin_context_create_external(&hs, &mut c)
            }
        ),
        case!(
            "context_create_external(enabled_features NULL)",
            n,
            ["handles->enabled_features"],
            |w, _r, _d| {
                let hs = SkinExternalHandles {
                    instance: w.owner.instance().handle(),
                    physical_device: w.owner.physical_device(),
                    device: w.owner.device().handle(),
                    queue: w.owner.queue(),
                    ..Default::default()
                };
                let mut c = ptr::null_mut();
                skin_context_create_external(&hs, &mut c)
            }
        ),
        case!(
            "context_device_name(garbage)",
            h,
            ["skin_context_device_name", "not a live skin_context"],
            |_w, _r, _d| {
                let mut buf = [0 as c_char; 8];
                skin_context_device_name(GARBAGE_CONTEXT, buf.as_mut_ptr(), buf.len())
            }
        ),
        case!(
            "context_device_name(buf NULL, len 8)",
            n,
            ["`buf`"],
            |w, _r, _d| { skin_context_device_name(w.ctx, ptr::null_mut(), 8) }
        ),
        case!(
            "context_get_counters(out NULL)",
            n,
            ["skin_context_get_counters", "`out`"],
            |w, _r, _d| { skin_context_get_counters(w.ctx, ptr::null_mut()) }
        ),
        case!(
            "context_get_counters(out untagged)",
            inv,
            ["out->struct_type"],
            |w, _r, _d| {
                let mut c = SkinContextCounters {
                    struct_type: 0,
                    ..Default::default()
                };
                skin_context_get_counters(w.ctx, &mut c)
            }
        ),
        case!(
            "context_get_counters(a renderer handle)",
            h,
            ["not a live skin_context"],
            |_w, r, _d| {
                let mut c = SkinContextCounters::default();
                skin_context_get_counters(r.cast(), &mut c)
            }
        ),
        case!(
            "context_destroy(live renderer)",
            SKIN_ERROR_LIVE_RENDERERS,
            ["still alive"],
            |w, _r, _d| { skin_context_destroy(w.ctx) }
        ),
        case!(
            "context_destroy(garbage)",
            h,
            ["skin_context_destroy", "`ctx`"],
            |_w, _r, _d| { skin_context_destroy(GARBAGE_CONTEXT) }
        ),
        // ---- renderer creation
        case!(
            "renderer_create(out NULL)",
            n,
            ["skin_renderer_create", "`out`"],
            |w, _r, _d| { skin_renderer_create(w.ctx, ptr::null(), ptr::null_mut()) }
        ),
        case!(
            "renderer_create(destroyed-looking ctx)",
            h,
            ["`ctx`", "not a live skin_context"],
            |_w, _r, _d| {
                let mut out = ptr::null_mut();
                skin_renderer_create(GARBAGE_CONTEXT, ptr::null(), &mut out)
            }
        ),
        case!(
            "renderer_create_from_toml(text NULL)",
            n,
            ["`toml_text`"],
            |w, _r, _d| {
                let mut out = ptr::null_mut();
                skin_renderer_create_from_toml(w.ctx, ptr::null(), ptr::null(), &mut out)
            }
        ),
        case!(
            "renderer_create_with(info NULL)",
            n,
            ["skin_renderer_create_with", "`info`"],
            |w, _r, _d| {
                let mut out = ptr::null_mut();
                skin_renderer_create_with(w.ctx, ptr::null(), &mut out)
            }
        ),
        case!(
            "renderer_create_with(info size 8)",
            inv,
            ["info->struct_size"],
            |w, _r, _d| {
                let info = SkinRendererCreateInfo {
                    struct_size: 8,
                    ..Default::default()
                };
                let mut out = ptr::null_mut();
                skin_renderer_create_with(w.ctx, &info, &mut out)
            }
        ),
        case!(
            "renderer_create_with(path and toml)",
            inv,
            ["info->scene_path", "both set"],
            |w, _r, _d| {
                let info = SkinRendererCreateInfo {
                    scene_path: c"a.toml".as_ptr(),
                    scene_toml: c"".as_ptr(),
                    light_count: -1,
                    ..Default::default()
                };
                let mut out = ptr::null_mut();
                skin_renderer_create_with(w.ctx, &info, &mut out)
            }
        ),
        case!(
            "renderer_create_with(frames_in_flight 4)",
            inv,
            ["info->frames_in_flight", "= 4"],
            |w, _r, _d| {
                let info = SkinRendererCreateInfo {
                    frames_in_flight: 4,
                    light_count: -1,
                    ..Default::default()
                };
                let mut out = ptr::null_mut();
                skin_renderer_create_with(w.ctx, &info, &mut out)
            }
        ),
        case!(
            "renderer_create_with(light_count 5)",
            inv,
            ["at most 4 lights"],
            |w, _r, _d| {
                let lights = [light(); 5];
                let info = SkinRendererCreateInfo {
                    lights: lights.as_ptr(),
                    light_count: 5,
                    ..Default::default()
                };
                let mut out = ptr::null_mut();
                skin_renderer_create_with(w.ctx, &info, &mut out)
            }
        ),
        case!(
            "renderer_create_with(mesh positions NULL)",
            n,
            ["info->mesh->positions"],
            |w, _r, _d| {
                let normals = [0.0f32, 0.0, 1.0].repeat(3);
                let uvs = [0.0f32; 6];
                let idx = [0u32, 1, 2];
                let mesh = SkinMeshDesc {
                    vertex_count: 3,
                    index_count: 3,
                    normals: normals.as_ptr(),
                    uvs: uvs.as_ptr(),
                    indices: idx.as_ptr(),
                    ..Default::default()
                };
                let info = SkinRendererCreateInfo {
                    mesh: &mesh,
                    light_count: -1,
                    ..Default::default()
                };
                let mut out = ptr::null_mut();
                skin_renderer_create_with(w.ctx, &info, &mut out)
            }
        ),
        case!(
            "renderer_create_with(index out of range)",
            inv,
            ["info->mesh->indices[2]", "= 7 is out of range"],
            |w, _r, _d| {
                let pos = [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
                let normals = [0.0f32, 0.0, 1.0].repeat(3);
                let uvs = [0.0f32, 0.0, 1.0, 0.0, 0.0, 1.0];
                let idx = [0u32, 1, 7];
                let mesh = SkinMeshDesc {
                    vertex_count: 3,
                    index_count: 3,
                    positions: pos.as_ptr(),
                    normals: normals.as_ptr(),
                    uvs: uvs.as_ptr(),
                    indices: idx.as_ptr(),
                    ..Default::default()
                };
                let info = SkinRendererCreateInfo {
                    mesh: &mesh,
                    light_count: -1,
                    ..Default::default()
                };
                let mut out = ptr::null_mut();
                skin_renderer_create_with(w.ctx, &info, &mut out)
            }
        ),
        case!(
            "renderer_create_with(texels_size short)",
            inv,
            ["albedo_map->texels_size", "exactly 64 bytes"],
            |w, _r, _d| {
                let texels = [255u8; 63];
                let tex = SkinTextureDesc {
                    texels: texels.as_ptr().cast(),
                    texels_size: 63,
                    format: SKIN_TEXELS_RGBA8_SRGB,
                    width: 4,
                    height: 4,
                    ..Default::default()
                };
                let m = SkinMaterialDesc {
                    albedo_map: &tex,
                    roughness: 0.3,
                    ..Default::default()
                };
                let info = SkinRendererCreateInfo {
                    material: &m,
                    light_count: -1,
                    ..Default::default()
                };
                let mut out = ptr::null_mut();
                skin_renderer_create_with(w.ctx, &info, &mut out)
            }
        ),
        case!(
            "renderer_create_with(sRGB normal map)",
            inv,
            ["normal_map->format", "linear"],
            |w, _r, _d| {
                let texels = [128u8; 64];
                let tex = SkinTextureDesc {
                    texels: texels.as_ptr().cast(),
                    texels_size: 64,
                    format: SKIN_TEXELS_RGBA8_SRGB,
                    width: 4,
                    height: 4,
                    ..Default::default()
                };
                let m = SkinMaterialDesc {
                    normal_map: &tex,
                    roughness: 0.3,
                    ..Default::default()
                };
                let info = SkinRendererCreateInfo {
                    material: &m,
                    light_count: -1,
                    ..Default::default()
                };
                let mut out = ptr::null_mut();
                skin_renderer_create_with(w.ctx, &info, &mut out)
            }
        ),
        case!(
            "renderer_create_with(unknown preset)",
            inv,
            ["info->material->preset", "not a known preset"],
            |w, _r, _d| {
                let m = SkinMaterialDesc {
                    profile: SKIN_PROFILE_PRESET,
                    preset: c"skin9".as_ptr(),
                    roughness: 0.3,
                    ..Default::default()
                };
                let info = SkinRendererCreateInfo {
                    material: &m,
                    light_count: -1,
                    ..Default::default()
                };
                let mut out = ptr::null_mut();
                skin_renderer_create_with(w.ctx, &info, &mut out)
            }
        ),
        // ---- per-frame setters
        case!(
            "renderer_size(same pointer twice)",
            SKIN_OK,
            [],
            |_w, r, _d| {
                let mut both = 0u32;
                let s = skin_renderer_size(r, &mut both, &mut both);
                assert_eq!(both, 32, "the height is written last");
                s
            }
        ),
        case!("renderer_size(width NULL)", n, ["`width`"], |_w, r, _d| {
            let mut h = 0;
            skin_renderer_size(r, ptr::null_mut(), &mut h)
        }),
        case!(
            "renderer_size(destroyed)",
            h,
            ["skin_renderer_size", "not a live skin_renderer"],
            |_w, _r, dead| {
                let (mut a, mut b) = (0, 0);
                skin_renderer_size(dead, &mut a, &mut b)
            }
        ),
        case!(
            "set_camera(NULL)",
            n,
            ["skin_renderer_set_camera", "`camera`"],
            |_w, r, _d| { skin_renderer_set_camera(r, ptr::null()) }
        ),
        case!(
            "set_camera(destroyed)",
            h,
            ["not a live skin_renderer"],
            |_w, _r, dead| { skin_renderer_set_camera(dead, &camera()) }
        ),
        case!(
            "set_camera(NaN fov)",
            inv,
            ["camera->fov_y_deg"],
            |_w, r, _d| {
                skin_renderer_set_camera(
                    r,
                    &SkinCamera {
                        fov_y_deg: f32::NAN,
                        ..camera()
                    },
                )
            }
        ),
        case!(
            "set_camera(size 12)",
            inv,
            ["camera->struct_size", "= 12"],
            |_w, r, _d| {
                skin_renderer_set_camera(
                    r,
                    &SkinCamera {
                        struct_size: 12,
                        ..camera()
                    },
                )
            }
        ),
        case!(
            "set_lights(NULL, 1)",
            n,
            ["skin_renderer_set_lights", "lights"],
            |_w, r, _d| { skin_renderer_set_lights(r, ptr::null(), 1) }
        ),
        case!("set_lights(5)", inv, ["at most 4"], |_w, r, _d| {
            let l = [light(); 5];
            skin_renderer_set_lights(r, l.as_ptr(), 5)
        }),
        case!(
            "set_lights(mixed sizes)",
            inv,
            ["lights[1].struct_size"],
            |_w, r, _d| {
                let l = [
                    light(),
                    SkinLight {
                        struct_size: 4000,
                        ..light()
                    },
                ];
                skin_renderer_set_lights(r, l.as_ptr(), 2)
            }
        ),
        case!(
            "set_lights(kind 9)",
            inv,
            ["lights[0].kind", "= 9"],
            |_w, r, _d| { skin_renderer_set_lights(r, &SkinLight { kind: 9, ..light() }, 1) }
        ),
        case!(
            "set_environment(NULL)",
            n,
            ["`environment`"],
            |_w, r, _d| { skin_renderer_set_environment(r, ptr::null()) }
        ),
        case!(
            "set_environment(negative)",
            inv,
            ["environment->constant"],
            |_w, r, _d| {
                skin_renderer_set_environment(
                    r,
                    &SkinEnvironmentDesc {
                        constant: [-1.0; 3],
                        ..environment()
                    },
                )
            }
        ),
        case!("set_material(NULL)", n, ["`material`"], |_w, r, _d| {
            skin_renderer_set_material(r, ptr::null())
        }),
        case!(
            "set_material(profile 7)",
            inv,
            ["material->profile", "= 7"],
            |_w, r, _d| {
                skin_renderer_set_material(
                    r,
                    &SkinMaterialDesc {
                        profile: 7,
                        roughness: 0.3,
                        ..Default::default()
                    },
                )
            }
        ),
        case!(
            "set_material_scalars(rho_s 2)",
            inv,
            ["rho_s"],
            |_w, r, _d| { skin_renderer_set_material_scalars(r, 2.0, 0.3, 0.5) }
        ),
        case!(
            "set_material_scalars(destroyed)",
            h,
            ["not a live skin_renderer"],
            |_w, _r, dead| { skin_renderer_set_material_scalars(dead, 0.2, 0.3, 0.5) }
        ),
        case!(
            "set_gaussian_count(9)",
            inv,
            ["Gaussian count"],
            |_w, r, _d| { skin_renderer_set_gaussian_count(r, 9) }
        ),
        case!(
            "set_settings(irradiance_size changed)",
            unsup,
            ["settings->irradiance_size", "fixed at creation"],
            |_w, r, _d| {
                skin_renderer_set_settings(
                    r,
                    &SkinRenderSettings {
                        irradiance_size: 256,
                        ..settings()
                    },
                )
            }
        ),
        case!(
            "set_settings(tsm 2)",
            inv,
            ["settings->tsm", "0 or 1"],
            |_w, r, _d| {
                skin_renderer_set_settings(
                    r,
                    &SkinRenderSettings {
                        tsm: 2,
                        ..settings()
                    },
                )
            }
        ),
        case!(
            "update_vertices(positions NULL)",
            n,
            ["`positions`"],
            |_w, r, _d| {
                let v = [0.0f32; 3];
                skin_renderer_update_vertices(r, ptr::null(), v.as_ptr(), ptr::null(), 1)
            }
        ),
        case!(
            "update_vertices(wrong count)",
            inv,
            ["vertex_count", "= 1", "the mesh has"],
            |_w, r, _d| {
                let v = [0.0f32; 3];
                skin_renderer_update_vertices(r, v.as_ptr(), v.as_ptr(), ptr::null(), 1)
            }
        ),
        // ---- frames
        case!(
            "record(cmd NULL)",
            n,
            ["skin_renderer_record", "`cmd`"],
            |w, r, _d| {
                skin_renderer_record(
                    r,
                    vk::CommandBuffer::null(),
                    &w.target(),
                    0,
                    ptr::null_mut(),
                )
            }
        ),
        case!("record(target NULL)", n, ["`target`"], |w, r, _d| {
            skin_renderer_record(r, w.cmd, ptr::null(), 0, ptr::null_mut())
        }),
        case!(
            "record(format D32)",
            unsup,
            ["target->format", "not a supported target format"],
            |w, r, _d| {
                let t = SkinFrameTarget {
                    format: vk::Format::D32_SFLOAT.as_raw(),
                    ..w.target()
                };
                skin_renderer_record(r, w.cmd, &t, 0, ptr::null_mut())
            }
        ),
        case!(
            "record(usage without colour attachment)",
            inv,
            ["target->usage"],
            |w, r, _d| {
                let t = SkinFrameTarget {
                    usage: vk::ImageUsageFlags::SAMPLED.as_raw(),
                    ..w.target()
                };
                skin_renderer_record(r, w.cmd, &t, 0, ptr::null_mut())
            }
        ),
        case!(
            "record(final layout UNDEFINED)",
            inv,
            ["target->final_state.layout"],
            |w, r, _d| {
                let mut t = w.target();
                t.final_state.layout = 0;
                skin_renderer_record(r, w.cmd, &t, 0, ptr::null_mut())
            }
        ),
        case!(
            "record(width 0)",
            inv,
            ["target->width", "= 0"],
            |w, r, _d| {
                let t = SkinFrameTarget {
                    width: 0,
                    ..w.target()
                };
                skin_renderer_record(r, w.cmd, &t, 0, ptr::null_mut())
            }
        ),
        case!(
            "record(out untagged)",
            inv,
            ["out->struct_type"],
            |w, r, _d| {
                let mut out = SkinRecordedFrame {
                    struct_type: 1,
                    ..recorded()
                };
                skin_renderer_record(r, w.cmd, &w.target(), 0, &mut out)
            }
        ),
        case!(
            "record(destroyed)",
            h,
            ["skin_renderer_record", "not a live skin_renderer"],
            |w, _r, dead| { skin_renderer_record(dead, w.cmd, &w.target(), 0, ptr::null_mut()) }
        ),
        case!(
            "submit(target NULL)",
            n,
            ["skin_renderer_submit", "`target`"],
            |_w, r, _d| { skin_renderer_submit(r, ptr::null(), 0, ptr::null(), ptr::null_mut()) }
        ),
        case!(
            "submit(waits NULL, wait_count 1)",
            n,
            ["submit->waits"],
            |w, r, _d| {
                let s = SkinSubmitInfo {
                    wait_count: 1,
                    ..Default::default()
                };
                skin_renderer_submit(r, &w.target(), 0, &s, ptr::null_mut())
            }
        ),
        case!(
            "submit(semaphore NULL)",
            n,
            ["submit->signals[0].semaphore"],
            |w, r, _d| {
                let sig = [SkinSemaphoreSubmit {
                    semaphore: vk::Semaphore::null(),
                    value: 0,
                    stage_mask: 0,
                }];
                let s = SkinSubmitInfo {
                    signal_count: 1,
                    signals: sig.as_ptr(),
                    ..Default::default()
                };
                skin_renderer_submit(r, &w.target(), 0, &s, ptr::null_mut())
            }
        ),
        case!(
            "submit(frame 5, then frame 3)",
            order,
            ["frame 3 after frame 5", "must increase"],
            |w, r, _d| {
                let t = w.target();
                let s = skin_renderer_submit(r, &t, 5, ptr::null(), ptr::null_mut());
                assert_eq!(s, SKIN_OK, "{}", last_error());
                skin_renderer_submit(r, &t, 3, ptr::null(), ptr::null_mut())
            }
        ),
        case!(
            "discard_frame(not pending)",
            order,
            [
                "skin_renderer_discard_frame",
                "not a recorded, pending frame"
            ],
            |_w, r, _d| { skin_renderer_discard_frame(r, 1234) }
        ),
        case!(
            "wait_submitted(destroyed)",
            h,
            ["skin_renderer_wait_submitted"],
            |_w, _r, dead| { skin_renderer_wait_submitted(dead) }
        ),
        case!(
            "frame_timings(out NULL)",
            n,
            ["skin_renderer_frame_timings", "`out`"],
            |_w, r, _d| { skin_renderer_frame_timings(r, ptr::null_mut(), ptr::null_mut(), 0) }
        ),
        case!(
            "frame_timings(passes NULL, capacity 4)",
            n,
            ["`passes`"],
            |_w, r, _d| {
                let mut t = SkinFrameTimings::default();
                skin_renderer_frame_timings(r, &mut t, ptr::null_mut(), 4)
            }
        ),
        case!(
            "render(out_rgba NULL)",
            n,
            ["skin_renderer_render", "`out_rgba`"],
            |_w, r, _d| { skin_renderer_render(r, 0, ptr::null_mut(), 0, ptr::null_mut()) }
        ),
        case!(
            "render(buffer short)",
            small,
            ["out_len_floats", "4096 floats are needed"],
            |_w, r, _d| {
                let mut buf = vec![0.0f32; 4095];
                skin_renderer_render(r, 0, buf.as_mut_ptr(), buf.len(), ptr::null_mut())
            }
        ),
        case!(
            "render(info size 8)",
            inv,
            ["info->struct_size"],
            |_w, r, _d| {
                let mut buf = vec![0.0f32; 4096];
                let mut info = SkinFrameInfo {
                    struct_size: 8,
                    ..Default::default()
                };
                skin_renderer_render(r, 0, buf.as_mut_ptr(), buf.len(), &mut info)
            }
        ),
        case!(
            "renderer_destroy(destroyed)",
            h,
            ["skin_renderer_destroy", "not a live skin_renderer"],
            |_w, _r, dead| { skin_renderer_destroy(dead) }
        ),
        case!(
            "renderer_destroy(garbage)",
            h,
            ["skin_renderer_destroy"],
            |_w, _r, _d| { skin_renderer_destroy(GARBAGE_RENDERER) }
        ),
        case!(
            "renderer_destroy(a context handle)",
            h,
            ["not a live skin_renderer"],
            |w, _r, _d| { skin_renderer_destroy(w.ctx.cast()) }
        ),
    ]
}

#[test]
fn every_entry_point_refuses_bad_arguments_with_its_documented_status() {
    let world = World::new("capi misuse table");
    let r = world.renderer();
    let dead = world.renderer();
    // SAFETY: a live renderer of the world's context.
    expect_ok(unsafe { skin_renderer_destroy(dead) });
    let cases = table();
    let mut names = std::collections::HashSet::new();
    for c in &cases {
        assert!(names.insert(c.name), "two cases named {}", c.name);
        let status = (c.call)(&world, r, dead);
        assert_eq!(
            status,
            c.want,
            "{}: got {status} ({}), want {}",
            c.name,
            last_error(),
            c.want
        );
        if c.want != SKIN_OK {
            let msg = last_error();
            for n in c.needles {
                assert!(msg.contains(n), "{}: {msg:?} lacks {n:?}", c.name);
            }
        }
    }
    // Entry points named by some case (each exported function has at least one).
    let covered: Vec<&str> = cases
        .iter()
        .map(|c| c.name.split('(').next().unwrap())
        .collect();
    for f in [
        "context_create",
        "context_create_external",
        "context_device_name",
        "context_get_counters",
        "context_destroy",
        "renderer_create",
        "renderer_create_from_toml",
        "renderer_create_with",
        "renderer_size",
        "set_camera",
        "set_lights",
        "set_environment",
        "set_material",
        "set_material_scalars",
        "set_gaussian_count",
        "set_settings",
        "update_vertices",
        "record",
        "submit",
        "discard_frame",
        "wait_submitted",
        "frame_timings",
        "render",
        "renderer_destroy",
    ] {
        assert!(covered.contains(&f), "no case for {f}");
    }
    println!(
        "{} misuse cases, each with its documented status",
        cases.len()
    );
    // SAFETY: live renderer.
    unsafe {
        expect_ok(skin_renderer_wait_submitted(r));
        expect_ok(skin_renderer_destroy(r));
        // None of the failed creates above (19 cases) left a device object behind (issue 13 item 3,
        // at the ABI; these fail before the device is used, the device-side paths are
        // tests/render_errors.rs's failed_creation_frees_every_object_it_made).
        let mut counters = SkinContextCounters::default();
        expect_ok(skin_context_get_counters(world.ctx, &mut counters));
        assert_eq!(counters.live_objects, 0, "objects left by failed creates");
    }
    world.finish();
}

/// A panic inside skin_renderer_destroy (injected) leaves the context destroyable: the live count
/// is updated before the renderer is freed (issue 13 item 4). The context then reports the leak.
/// (The injection is compiled into the library's unit tests only; this is the ABI-level check that
/// destroy after a failed destroy is clean.)
#[test]
fn a_destroyed_renderer_no_longer_holds_its_context() {
    let world = World::new("capi destroy count");
    let r = world.renderer();
    // SAFETY: live handles.
    unsafe {
        expect_ok(skin_renderer_destroy(r));
        let mut counters = SkinContextCounters::default();
        expect_ok(skin_context_get_counters(world.ctx, &mut counters));
        assert_eq!(
            counters.live_objects, 0,
            "the renderer freed everything it made"
        );
    }
    world.finish();
}

// ---------------------------------------------------------------------------------------------
// The call-sequence fuzzer

/// Statuses each call may return (its documentation); anything else, SKIN_ERROR_PANIC included,
/// fails the run.
fn allowed(call: &str) -> &'static [SkinStatus] {
    const SET: &[SkinStatus] = &[
        SKIN_OK,
        SKIN_ERROR_NULL_POINTER,
        SKIN_ERROR_INVALID_ARGUMENT,
        SKIN_ERROR_INVALID_HANDLE,
    ];
    const FRAME: &[SkinStatus] = &[
        SKIN_OK,
        SKIN_ERROR_NULL_POINTER,
        SKIN_ERROR_INVALID_ARGUMENT,
        SKIN_ERROR_INVALID_HANDLE,
        SKIN_ERROR_CALL_ORDER,
        SKIN_ERROR_UNSUPPORTED,
    ];
    const SETTINGS: &[SkinStatus] = &[
        SKIN_OK,
        SKIN_ERROR_NULL_POINTER,
        SKIN_ERROR_INVALID_ARGUMENT,
        SKIN_ERROR_INVALID_HANDLE,
        SKIN_ERROR_UNSUPPORTED,
    ];
    const RENDER: &[SkinStatus] = &[
        SKIN_OK,
        SKIN_ERROR_NULL_POINTER,
        SKIN_ERROR_INVALID_ARGUMENT,
        SKIN_ERROR_INVALID_HANDLE,
        SKIN_ERROR_BUFFER_TOO_SMALL,
    ];
    const DESTROY: &[SkinStatus] = &[SKIN_OK, SKIN_ERROR_INVALID_HANDLE, SKIN_ERROR_CALL_ORDER];
    match call {
        "submit" | "record" | "discard_frame" => FRAME,
        "set_settings" => SETTINGS,
        "render" => RENDER,
        "renderer_destroy" => DESTROY,
        "context_destroy" => &[SKIN_ERROR_INVALID_HANDLE, SKIN_ERROR_LIVE_RENDERERS],
        _ => SET,
    }
}

struct Fuzz<'a> {
    world: &'a World,
    rng: rand_pcg::Pcg64,
    live: Vec<*mut SkinRenderer>,
    dead: Vec<*mut SkinRenderer>,
    /// The next frame index per live renderer (a wrong one is chosen on purpose sometimes).
    next_frame: Vec<u64>,
    creates: usize,
}

impl Fuzz<'_> {
    /// A renderer handle: live, destroyed, garbage or NULL.
    fn renderer(&mut self) -> (Option<usize>, *mut SkinRenderer) {
        let roll = self.rng.gen_range(0..20);
        if roll < 15 && !self.live.is_empty() {
            let i = self.rng.gen_range(0..self.live.len());
            return (Some(i), self.live[i]);
        }
        match roll % 3 {
            0 if !self.dead.is_empty() => (None, self.dead[self.rng.gen_range(0..self.dead.len())]),
            1 => (None, GARBAGE_RENDERER),
            _ => (None, ptr::null_mut()),
        }
    }

    fn float(&mut self) -> f32 {
        match self.rng.gen_range(0..8) {
            0 => f32::NAN,
            1 => -1.0,
            2 => 1e30,
            _ => self.rng.gen_range(0.0..1.0),
        }
    }

    /// One random call; returns its name and status.
    fn step(&mut self) -> (&'static str, SkinStatus) {
        let w = self.world;
        let op = self.rng.gen_range(0..16);
        // SAFETY: every pointer below is NULL, a garbage handle (looked up, never dereferenced)
        // or a valid local; counts match the arrays passed.
        unsafe {
            match op {
                0 if self.live.len() < 2 && self.creates < 8 => {
                    self.creates += 1;
                    let text = CString::new(common::world::SMALL_SCENE.as_str()).unwrap();
                    let mut out = ptr::null_mut();
                    let s =
                        skin_renderer_create_from_toml(w.ctx, text.as_ptr(), ptr::null(), &mut out);
                    if s == SKIN_OK {
                        self.live.push(out);
                        self.next_frame.push(0);
                    }
                    ("renderer_create_from_toml", s)
                }
                1 if self.rng.gen_bool(0.3) => {
                    let (i, r) = self.renderer();
                    let s = skin_renderer_destroy(r);
                    if s == SKIN_OK {
                        if let Some(i) = i {
                            self.dead.push(self.live.swap_remove(i));
                            self.next_frame.swap_remove(i);
                        }
                    }
                    ("renderer_destroy", s)
                }
                2 => {
                    let (_, r) = self.renderer();
                    let fov = self.float() * 100.0;
                    let c = SkinCamera {
                        fov_y_deg: fov,
                        ..camera()
                    };
                    let p = if self.rng.gen_bool(0.1) {
                        ptr::null()
                    } else {
                        &c as *const _
                    };
                    ("set_camera", skin_renderer_set_camera(r, p))
                }
                3 => {
                    let (_, r) = self.renderer();
                    let n = self.rng.gen_range(0..6u32);
                    let mut lights = vec![light(); n as usize];
                    for l in &mut lights {
                        l.radiance = [self.float(); 3];
                        if self.rng.gen_bool(0.1) {
                            l.kind = 7;
                        }
                    }
                    let p = if n > 0 && self.rng.gen_bool(0.1) {
                        ptr::null()
                    } else {
                        lights.as_ptr()
                    };
                    ("set_lights", skin_renderer_set_lights(r, p, n))
                }
                4 => {
                    let (_, r) = self.renderer();
                    let (a, b, c) = (self.float(), self.float(), self.float());
                    (
                        "set_material_scalars",
                        skin_renderer_set_material_scalars(r, a, b, c),
                    )
                }
                5 => {
                    let (_, r) = self.renderer();
                    let s = SkinRenderSettings {
                        irradiance_size: [0, 64, 128][self.rng.gen_range(0..3)],
                        tsm: self.rng.gen_range(0..3),
                        specular: self.rng.gen_range(0..2),
                        ..settings()
                    };
                    ("set_settings", skin_renderer_set_settings(r, &s))
                }
                6 => {
                    let (_, r) = self.renderer();
                    // The small scene's plane: count it from the renderer (or a wrong count).
                    let n = if self.rng.gen_bool(0.7) {
                        plane_vertices()
                    } else {
                        self.rng.gen_range(0..300)
                    };
                    let z = self.float();
                    let pos: Vec<f32> = (0..n * 3)
                        .map(|i| if i % 3 == 2 { z } else { i as f32 })
                        .collect();
                    let nrm: Vec<f32> = (0..n * 3)
                        .map(|i| if i % 3 == 2 { 1.0 } else { 0.0 })
                        .collect();
                    (
                        "update_vertices",
                        skin_renderer_update_vertices(
                            r,
                            pos.as_ptr(),
                            nrm.as_ptr(),
                            ptr::null(),
                            n,
                        ),
                    )
                }
                7 | 8 => {
                    let (i, r) = self.renderer();
                    let mut t = w.target();
                    match self.rng.gen_range(0..10) {
                        0 => t.format = vk::Format::R8G8B8_UNORM.as_raw(),
                        1 => t.struct_size = 4,
                        2 => t.clear = 0,
                        _ => {}
                    }
                    let frame = match (i, self.rng.gen_range(0..6)) {
                        (Some(i), 0) => self.next_frame[i].saturating_sub(1),
                        (Some(i), _) => self.next_frame[i],
                        (None, _) => 0,
                    };
                    if op == 7 {
                        let s = skin_renderer_submit(r, &t, frame, ptr::null(), ptr::null_mut());
                        if let (SKIN_OK, Some(i)) = (s, i) {
                            self.next_frame[i] = frame + 1;
                        }
                        ("submit", s)
                    } else {
                        w.begin();
                        let s = skin_renderer_record(r, w.cmd, &t, frame, ptr::null_mut());
                        if let (SKIN_OK, Some(i)) = (s, i) {
                            self.next_frame[i] = frame + 1;
                            // Never submitted: discard it, as the header asks.
                            expect_ok(skin_renderer_discard_frame(r, frame));
                        }
                        w.abandon();
                        ("record", s)
                    }
                }
                9 => {
                    let (_, r) = self.renderer();
                    let mut t = SkinFrameTimings::default();
                    let mut passes = [SkinPassTime {
                        name: [0; SKIN_PASS_NAME_BYTES],
                        ms: 0.0,
                    }; 4];
                    let cap = self.rng.gen_range(0..5);
                    (
                        "frame_timings",
                        skin_renderer_frame_timings(r, &mut t, passes.as_mut_ptr(), cap),
                    )
                }
                10 if self.rng.gen_bool(0.3) => {
                    let (i, r) = self.renderer();
                    let n = [4096usize, 100, 0][self.rng.gen_range(0..3)];
                    let mut buf = vec![0.0f32; n.max(1)];
                    let s = skin_renderer_render(r, 0, buf.as_mut_ptr(), n, ptr::null_mut());
                    if let (SKIN_OK, Some(i)) = (s, i) {
                        // render takes the next frame index itself.
                        self.next_frame[i] += 1;
                    }
                    ("render", s)
                }
                11 => {
                    let (_, r) = self.renderer();
                    let mut x = 0u32;
                    ("renderer_size", skin_renderer_size(r, &mut x, &mut x))
                }
                12 => {
                    let (_, r) = self.renderer();
                    let e = SkinEnvironmentDesc {
                        constant: [self.float(); 3],
                        intensity: self.float(),
                        ..environment()
                    };
                    ("set_environment", skin_renderer_set_environment(r, &e))
                }
                13 => {
                    let (_, r) = self.renderer();
                    ("wait_submitted", skin_renderer_wait_submitted(r))
                }
                14 => {
                    let (_, r) = self.renderer();
                    let f = self.rng.gen_range(0..20);
                    ("discard_frame", skin_renderer_discard_frame(r, f))
                }
                _ => {
                    let c = [GARBAGE_CONTEXT, w.ctx][self.rng.gen_range(0..2)];
                    if c == w.ctx && self.live.is_empty() {
                        let mut counters = SkinContextCounters::default();
                        return (
                            "context_get_counters",
                            skin_context_get_counters(c, &mut counters),
                        );
                    }
                    ("context_destroy", skin_context_destroy(c))
                }
            }
        }
    }
}

/// Vertices of the small scene's plane mesh.
fn plane_vertices() -> u32 {
    use std::sync::OnceLock;
    static N: OnceLock<u32> = OnceLock::new();
    *N.get_or_init(|| {
        let scene = skin_render::Scene::from_toml_str(
            &common::world::SMALL_SCENE,
            std::path::Path::new("."),
            "small",
        )
        .unwrap();
        scene.mesh.build().unwrap().positions.len() as u32
    })
}

#[test]
fn call_sequences() {
    let calls: usize = std::env::var("SKIN_CAPI_FUZZ_CALLS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(300);
    let seed: u64 = std::env::var("SKIN_CAPI_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(11);
    let world = World::new("capi call fuzz");
    let started = std::time::Instant::now();
    let mut fuzz = Fuzz {
        world: &world,
        rng: rand_pcg::Pcg64::seed_from_u64(seed),
        live: Vec::new(),
        dead: Vec::new(),
        next_frame: Vec::new(),
        creates: 0,
    };
    let mut by_status = [0usize; 13];
    for i in 0..calls {
        let (name, status) = fuzz.step();
        assert!(
            allowed(name).contains(&status),
            "seed {seed}, call {i}: {name} returned {status} ({}), not a status it documents",
            last_error()
        );
        if status != SKIN_OK {
            let msg = last_error();
            assert!(
                msg.starts_with("skin_"),
                "seed {seed}, call {i}: {name}: the message names no function: {msg:?}"
            );
        }
        by_status[status as usize] += 1;
        if (i + 1) % 100 == 0 {
            println!("{} calls, {:.1} s", i + 1, started.elapsed().as_secs_f64());
        }
    }
    // Teardown: every live renderer destroys cleanly, then the world checks leaks and messages.
    for r in std::mem::take(&mut fuzz.live) {
        // SAFETY: live handles.
        unsafe {
            expect_ok(skin_renderer_wait_submitted(r));
            expect_ok(skin_renderer_destroy(r));
        }
    }
    println!(
        "seed {seed}: {calls} calls in {:.1} s, {} renderers made; statuses {:?}",
        started.elapsed().as_secs_f64(),
        fuzz.creates,
        by_status
            .iter()
            .enumerate()
            .filter(|(_, n)| **n > 0)
            .collect::<Vec<_>>()
    );
    let _ = TARGET_SIZE;
    world.finish();
}

/// `skin_renderer_submit` with the engine's semaphores: frame 0 signals a binary semaphore that
/// frame 1 waits on, frame 1 signals a second one that frame 2 waits on. Validation reports a wait
/// on a binary semaphore with no signal pending, so the signals really were submitted. (Timeline
/// values: the next test.)
#[test]
fn submit_waits_on_and_signals_the_engines_semaphores() {
    let world = World::new("capi submit semaphores");
    let d = world.owner.device();
    // SAFETY: plain object creation on the engine's device.
    let (binary, second) = unsafe {
        (
            d.create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
                .unwrap(),
            d.create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
                .unwrap(),
        )
    };
    let r = world.renderer();
    let t = world.target();
    let all = vk::PipelineStageFlags2::ALL_COMMANDS.as_raw();
    let signal_binary = [SkinSemaphoreSubmit {
        semaphore: binary,
        value: 0,
        stage_mask: all,
    }];
    let wait_binary = [SkinSemaphoreSubmit {
        semaphore: binary,
        value: 0,
        stage_mask: vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT.as_raw(),
    }];
    let signal_second = [SkinSemaphoreSubmit {
        semaphore: second,
        value: 0,
        stage_mask: all,
    }];
    let wait_second = [SkinSemaphoreSubmit {
        semaphore: second,
        value: 0,
        stage_mask: vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT.as_raw(),
    }];
    let mut out = SkinRecordedFrame::default();
    // SAFETY: live handles and locals.
    unsafe {
        let s0 = SkinSubmitInfo {
            signal_count: 1,
            signals: signal_binary.as_ptr(),
            ..Default::default()
        };
        expect_ok(skin_renderer_submit(r, &t, 0, &s0, &mut out));
        assert_eq!((out.frame, out.slot), (0, 0));
        let s1 = SkinSubmitInfo {
            wait_count: 1,
            waits: wait_binary.as_ptr(),
            signal_count: 1,
            signals: signal_second.as_ptr(),
            ..Default::default()
        };
        expect_ok(skin_renderer_submit(r, &t, 1, &s1, &mut out));
        assert_eq!((out.frame, out.slot), (1, 1));
        let s2 = SkinSubmitInfo {
            wait_count: 1,
            waits: wait_second.as_ptr(),
            ..Default::default()
        };
        expect_ok(skin_renderer_submit(r, &t, 2, &s2, &mut out));
        expect_ok(skin_renderer_wait_submitted(r));
        let mut timings = SkinFrameTimings::default();
        expect_ok(skin_renderer_frame_timings(
            r,
            &mut timings,
            ptr::null_mut(),
            0,
        ));
        assert_eq!((timings.available, timings.frame), (1, 2), "{timings:?}");
        expect_ok(skin_renderer_destroy(r));
        d.destroy_semaphore(binary, None);
        d.destroy_semaphore(second, None);
    }
    world.finish();
}

/// `skin_renderer_submit` with an engine's timeline semaphore (the owner's device enables
/// timelineSemaphore where supported): frame 0 waits for value 1, which the host signals only after
/// checking that the frame has not run (the counter stays 0: it would be 2 had the wait been
/// dropped), and signals value 2, which the host then waits for; frame 1 waits for 2 (already
/// reached) and signals 5. The counter values read back are exactly the signalled ones, and the
/// engine's messenger (sync validation) sees nothing.
#[test]
fn submit_honours_timeline_wait_and_signal_values() {
    let world = World::new("capi submit timeline");
    let (instance, pd) = (world.owner.instance(), world.owner.physical_device());
    // SAFETY: a feature query on the owner's physical device.
    let supported = unsafe {
        let mut f12 = vk::PhysicalDeviceVulkan12Features::default();
        let mut f2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut f12);
        instance.get_physical_device_features2(pd, &mut f2);
        f12.timeline_semaphore == vk::TRUE
    };
    if !supported {
        println!("SKIPPED: submit_honours_timeline_wait_and_signal_values: the device has no timelineSemaphore");
        world.finish();
        return;
    }
    let d = world.owner.device();
    let mut type_info = vk::SemaphoreTypeCreateInfo::default()
        .semaphore_type(vk::SemaphoreType::TIMELINE)
        .initial_value(0);
    // SAFETY: plain object creation on the engine's device.
    let timeline = unsafe {
        d.create_semaphore(
            &vk::SemaphoreCreateInfo::default().push_next(&mut type_info),
            None,
        )
        .unwrap()
    };
    // SAFETY: a live timeline semaphore of the engine's device.
    let counter = || unsafe { d.get_semaphore_counter_value(timeline).unwrap() };
    let wait_host = |value: u64, timeout_ns: u64| {
        let (semaphores, values) = ([timeline], [value]);
        let info = vk::SemaphoreWaitInfo::default()
            .semaphores(&semaphores)
            .values(&values);
        // SAFETY: as above.
        unsafe { d.wait_semaphores(&info, timeout_ns) }
    };
    let r = world.renderer();
    let t = world.target();
    let point = |value: u64, stage: vk::PipelineStageFlags2| SkinSemaphoreSubmit {
        semaphore: timeline,
        value,
        stage_mask: stage.as_raw(),
    };
    let (top, all) = (
        vk::PipelineStageFlags2::TOP_OF_PIPE,
        vk::PipelineStageFlags2::ALL_COMMANDS,
    );
    // Submits `frame` waiting for `wait` and signalling `signal` on the timeline.
    let submit = |frame: u64, wait: u64, signal: u64| {
        let (waits, signals) = ([point(wait, top)], [point(signal, all)]);
        let info = SkinSubmitInfo {
            wait_count: 1,
            waits: waits.as_ptr(),
            signal_count: 1,
            signals: signals.as_ptr(),
            ..Default::default()
        };
        let mut out = SkinRecordedFrame::default();
        // SAFETY: live handles; the arrays outlive the call.
        expect_ok(unsafe { skin_renderer_submit(r, &t, frame, &info, &mut out) });
    };
    submit(0, 1, 2);
    // The frame is blocked on value 1, so 200 ms later (ample for a 32 x 32 frame on lavapipe,
    // which signals 2 in about 0.1 s once value 1 is set below) the counter still reads 0. A sleep,
    // not a host wait that times out: the validation layer (1.3.239) records a host wait before
    // the driver returns and keeps a timed-out one in its timeline, and its host-side timeline
    // tracking had races of its own until 2024 (Vulkan-ValidationLayers #4968, #8519).
    std::thread::sleep(std::time::Duration::from_millis(200));
    assert_eq!(
        counter(),
        0,
        "frame 0 ran before its wait value was signalled"
    );
    // SAFETY: a live timeline semaphore; 1 is above its current value.
    unsafe {
        d.signal_semaphore(
            &vk::SemaphoreSignalInfo::default()
                .semaphore(timeline)
                .value(1),
        )
    }
    .unwrap();
    // The waits below are bounded (a lost wake-up fails the test rather than hanging CI) but far
    // above the 0.1 s they take: a loaded CI machine once failed this test without its message
    // reaching the log, so each failure now names the step, the time it waited and the counter.
    let awaited = |value: u64, step: &str| {
        let start = std::time::Instant::now();
        let result = wait_host(value, 120_000_000_000);
        let waited = start.elapsed();
        assert_eq!(
            result,
            Ok(()),
            "{step}: value {value} did not come within {waited:?} (counter {})",
            counter()
        );
        println!("{step}: value {value} came {waited:?} after the host started waiting");
    };
    awaited(2, "frame 0, once the host signalled value 1");
    assert_eq!(counter(), 2, "frame 0 signals exactly the value asked for");
    submit(1, 2, 5);
    awaited(5, "frame 1, whose wait value 2 was already reached");
    // SAFETY: live handles.
    unsafe {
        expect_ok(skin_renderer_wait_submitted(r));
        assert_eq!(counter(), 5, "frame 1 signals exactly the value asked for");
        expect_ok(skin_renderer_destroy(r));
        d.destroy_semaphore(timeline, None);
    }
    world.finish();
}
