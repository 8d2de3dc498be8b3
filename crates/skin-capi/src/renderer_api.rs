//! Renderers: made from a scene file, TOML text, or a base scene with pieces given by calls
//! ([`crate::scene_desc`]); the per-frame setters; vertex updates; destroy.

use std::ffi::c_char;
use std::path::Path;
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};

use skin_render::renderer::{MaterialScalars, RenderToggles};
use skin_render::renderer::{Renderer, RendererOptions, MAX_FRAMES_IN_FLIGHT};
use skin_render::scene::MeshSource;
use skin_render::Scene;
use skin_vk::Context;

use crate::args;
use crate::context_api::with_context;
use crate::error::CapiError;
use crate::handles::{self, Kind};
use crate::scene_desc;
use crate::types::*;
use crate::{guard, RendererObj, SkinContext, SkinRenderer, SkinStatus, RENDERERS};

/// Runs `f` on the live renderer `handle` names and its context. Calls on one renderer are
/// serialised by its mutex; a renderer whose call panicked refuses every call but destroy.
pub(crate) fn with_renderer<R>(
    func: &'static str,
    handle: *const SkinRenderer,
    f: impl FnOnce(&mut Renderer, &Context) -> Result<R, CapiError>,
) -> Result<R, CapiError> {
    let obj = renderer_obj(func, handle)?;
    let mut inner = obj.inner.lock().map_err(|_| CapiError::Poisoned {
        func,
        kind: Kind::Renderer.c_name(),
    })?;
    let renderer = inner.as_mut().ok_or_else(|| invalid_handle(func, handle))?;
    let ctx_guard = obj.ctx.inner.read().unwrap_or_else(|e| e.into_inner());
    // A renderer keeps its context alive (destroy refuses while renderers live), so this holds.
    let ctx = ctx_guard.as_ref().ok_or_else(|| CapiError::Internal {
        func,
        message: "the renderer's context is gone".into(),
    })?;
    f(renderer, ctx)
}

fn invalid_handle(func: &'static str, handle: *const SkinRenderer) -> CapiError {
    CapiError::InvalidHandle {
        func,
        arg: "renderer",
        kind: Kind::Renderer.c_name(),
        handle: handle as usize,
    }
}

fn renderer_obj(
    func: &'static str,
    handle: *const SkinRenderer,
) -> Result<Arc<RendererObj>, CapiError> {
    if handle.is_null() {
        return Err(CapiError::null(func, "renderer"));
    }
    handles::lock(&RENDERERS)
        .get(handle as usize)
        .ok_or_else(|| invalid_handle(func, handle))
}

fn render_err(func: &'static str) -> impl FnOnce(skin_render::renderer::RenderError) -> CapiError {
    move |source| CapiError::Render { func, source }
}

fn make_renderer(
    func: &'static str,
    ctx: *mut SkinContext,
    scene: Scene,
    frames_in_flight: usize,
    out: &mut *mut SkinRenderer,
) -> Result<(), CapiError> {
    with_context(func, "ctx", ctx, |obj, context| {
        let options = RendererOptions { frames_in_flight };
        let renderer =
            Renderer::with_options(context, &scene, options).map_err(render_err(func))?;
        obj.live_renderers.fetch_add(1, Ordering::AcqRel);
        let robj = Arc::new(RendererObj {
            ctx: obj.clone(),
            inner: Mutex::new(Some(renderer)),
        });
        match handles::lock(&RENDERERS).insert(robj.clone()) {
            Some(h) => {
                *out = h as *mut SkinRenderer;
                Ok(())
            }
            None => {
                obj.live_renderers.fetch_sub(1, Ordering::AcqRel);
                if let Some(r) = robj.inner.lock().ok().and_then(|mut g| g.take()) {
                    r.destroy(context);
                }
                Err(CapiError::Internal {
                    func,
                    message: "every renderer handle is in use".into(),
                })
            }
        }
    })
}

fn scene_err(func: &'static str) -> impl FnOnce(skin_render::SceneError) -> CapiError {
    move |source| CapiError::Scene { func, source }
}

/// Creates a renderer for a scene file (NULL = the default scene), with 2 frames in flight.
///
/// # Safety
/// `ctx` is NULL or a handle; `scene_toml_path` is NULL or NUL-terminated; `out` is NULL or
/// valid for a pointer write.
#[no_mangle]
pub unsafe extern "C" fn skin_renderer_create(
    ctx: *mut SkinContext,
    scene_toml_path: *const c_char,
    out: *mut *mut SkinRenderer,
) -> SkinStatus {
    const F: &str = "skin_renderer_create";
    guard(F, || {
        // SAFETY: the caller's contract for `out`.
        let out = unsafe { args::out_slot(F, "out", out) }?;
        crate::context_api::context_obj(F, "ctx", ctx)?;
        // SAFETY: the caller guarantees NULL or a NUL-terminated string.
        let path = unsafe { args::optional_str(F, "scene_toml_path", scene_toml_path) }?;
        let scene = base_scene(F, "scene_toml_path", path, None, None)?;
        make_renderer(F, ctx, scene, 2, out)
    })
}

/// Creates a renderer for scene TOML text; relative paths in it resolve against `base_dir`
/// (NULL = the current directory). Error messages call the text `toml_text`.
///
/// # Safety
/// `ctx` is NULL or a handle; `toml_text` and `base_dir` are NULL or NUL-terminated; `out` is
/// NULL or valid for a pointer write.
#[no_mangle]
pub unsafe extern "C" fn skin_renderer_create_from_toml(
    ctx: *mut SkinContext,
    toml_text: *const c_char,
    base_dir: *const c_char,
    out: *mut *mut SkinRenderer,
) -> SkinStatus {
    const F: &str = "skin_renderer_create_from_toml";
    guard(F, || {
        // SAFETY: the caller's contract for `out`.
        let out = unsafe { args::out_slot(F, "out", out) }?;
        crate::context_api::context_obj(F, "ctx", ctx)?;
        // SAFETY: the caller guarantees NULL or NUL-terminated strings.
        let text = unsafe { args::required_str(F, "toml_text", toml_text) }?;
        // SAFETY: as above.
        let base = unsafe { args::optional_str(F, "base_dir", base_dir) }?;
        let scene = base_scene(F, "toml_text", None, Some(text), base)?;
        make_renderer(F, ctx, scene, 2, out)
    })
}

/// The scene a renderer starts from: a file, TOML text, or (neither) the default scene.
fn base_scene(
    func: &'static str,
    path_arg: &str,
    path: Option<&str>,
    toml: Option<&str>,
    base_dir: Option<&str>,
) -> Result<Scene, CapiError> {
    match (path, toml) {
        (Some(_), Some(_)) => Err(CapiError::invalid(
            func,
            path_arg,
            "and the TOML text are both set: give one (or neither, for the default scene)".into(),
        )),
        (Some(""), None) => Err(CapiError::invalid(
            func,
            path_arg,
            "is empty (pass NULL for the default scene)".into(),
        )),
        (Some(p), None) => Scene::load(p).map_err(scene_err(func)),
        (None, Some(text)) => {
            Scene::from_toml_str(text, Path::new(base_dir.unwrap_or(".")), "toml_text")
                .map_err(scene_err(func))
        }
        (None, None) => Scene::default_scene().map_err(scene_err(func)),
    }
}

/// Creates a renderer for a base scene (`info->scene_path`, `info->scene_toml`, or the default)
/// whose mesh, material, camera, lights, environment and settings are replaced by those `info`
/// gives.
///
/// # Safety
/// `ctx` is NULL or a handle; `info` is NULL or a valid `skin_renderer_create_info` whose
/// pointers are NULL or valid for the counts it states; `out` is NULL or valid for a pointer
/// write.
#[no_mangle]
pub unsafe extern "C" fn skin_renderer_create_with(
    ctx: *mut SkinContext,
    info: *const SkinRendererCreateInfo,
    out: *mut *mut SkinRenderer,
) -> SkinStatus {
    const F: &str = "skin_renderer_create_with";
    guard(F, || {
        // SAFETY: the caller's contract for `out`.
        let out = unsafe { args::out_slot(F, "out", out) }?;
        crate::context_api::context_obj(F, "ctx", ctx)?;
        // SAFETY: the caller's contract for `info`.
        let i = unsafe { args::read(F, "info", info) }?;
        // SAFETY: the strings are NULL or NUL-terminated (caller).
        let (path, toml, base_dir) = unsafe {
            (
                args::optional_str(F, "info->scene_path", i.scene_path)?,
                args::optional_str(F, "info->scene_toml", i.scene_toml)?,
                args::optional_str(F, "info->base_dir", i.base_dir)?,
            )
        };
        let frames_in_flight = match i.frames_in_flight {
            0 => 2,
            n if (n as usize) <= MAX_FRAMES_IN_FLIGHT => n as usize,
            n => {
                return Err(CapiError::invalid(
                    F,
                    "info->frames_in_flight",
                    format!("= {n} is out of range 0..={MAX_FRAMES_IN_FLIGHT} (0 = 2)"),
                ))
            }
        };
        let mut scene = base_scene(F, "info->scene_path", path, toml, base_dir)?;
        // SAFETY: every pointer of `info` is NULL or valid (caller's contract).
        unsafe {
            if let Some(m) = args::read_optional(F, "info->mesh", i.mesh)? {
                let mesh = scene_desc::mesh(F, "info->mesh", &m)?;
                scene.mesh = MeshSource::Memory(Arc::new(mesh));
                // A scene's [animation] deforms the scene's own mesh; one from memory is the
                // caller's to deform (skin_renderer_update_vertices).
                scene.animation = None;
            }
            if let Some(m) = args::read_optional(F, "info->material", i.material)? {
                scene.material = scene_desc::material(F, "info->material", &m)?;
            }
            if let Some(c) = args::read_optional(F, "info->camera", i.camera)? {
                scene.camera = scene_desc::camera(F, "info->camera", &c)?;
            }
            match i.light_count {
                -1 => {}
                n if n < -1 => {
                    return Err(CapiError::invalid(
                        F,
                        "info->light_count",
                        format!("= {n} must be -1 (the base scene's lights) or >= 0"),
                    ))
                }
                n => scene.lights = scene_desc::lights(F, "info->lights", i.lights, n as usize)?,
            }
            if let Some(e) = args::read_optional(F, "info->environment", i.environment)? {
                scene.environment = scene_desc::environment(F, "info->environment", &e)?;
            }
            if let Some(s) = args::read_optional(F, "info->settings", i.settings)? {
                scene.render = scene_desc::settings(F, "info->settings", &s, &scene.render)?;
            }
        }
        make_renderer(F, ctx, scene, frames_in_flight, out)
    })
}

/// The renderer's output size in pixels (the camera's width and height).
///
/// # Safety
/// `renderer` is NULL or a handle; `width` and `height` are NULL or valid for a write (they may
/// be the same pointer: the height is written last).
#[no_mangle]
pub unsafe extern "C" fn skin_renderer_size(
    renderer: *const SkinRenderer,
    width: *mut u32,
    height: *mut u32,
) -> SkinStatus {
    const F: &str = "skin_renderer_size";
    guard(F, || {
        args::check_value_ptr(F, "width", width)?;
        args::check_value_ptr(F, "height", height)?;
        let (w, h) = with_renderer(F, renderer, |r, _| {
            let c = &r.scene().camera;
            Ok((c.width, c.height))
        })?;
        // SAFETY: checked non-null and aligned; writable (caller). Raw writes: no `&mut` is
        // formed, so `width == height` is not undefined behaviour.
        unsafe {
            args::write_value(F, "width", width, w)?;
            args::write_value(F, "height", height, h)
        }
    })
}

/// Sets the camera (applies from the next frame).
///
/// # Safety
/// `renderer` is NULL or a handle; `camera` is NULL or a valid `skin_camera`.
#[no_mangle]
pub unsafe extern "C" fn skin_renderer_set_camera(
    renderer: *mut SkinRenderer,
    camera: *const SkinCamera,
) -> SkinStatus {
    const F: &str = "skin_renderer_set_camera";
    guard(F, || {
        // SAFETY: the caller's contract.
        let c = unsafe { args::read(F, "camera", camera) }?;
        let camera = scene_desc::camera(F, "camera", &c)?;
        with_renderer(F, renderer, |r, _| {
            r.set_camera(&camera).map_err(render_err(F))
        })
    })
}

/// Sets the lights (`count` of them, 0..=4; `lights` may be NULL when `count` is 0).
///
/// # Safety
/// `renderer` is NULL or a handle; `lights` is NULL or `count` valid `skin_light`s.
#[no_mangle]
pub unsafe extern "C" fn skin_renderer_set_lights(
    renderer: *mut SkinRenderer,
    lights: *const SkinLight,
    count: u32,
) -> SkinStatus {
    const F: &str = "skin_renderer_set_lights";
    guard(F, || {
        // SAFETY: the caller's contract.
        let lights = unsafe { scene_desc::lights(F, "lights", lights, count as usize) }?;
        with_renderer(F, renderer, |r, _| {
            r.set_lights(&lights).map_err(render_err(F))
        })
    })
}

/// Sets the environment (a constant or an equirect map, and its intensity).
///
/// # Safety
/// `renderer` is NULL or a handle; `environment` is NULL or a valid `skin_environment_desc`.
#[no_mangle]
pub unsafe extern "C" fn skin_renderer_set_environment(
    renderer: *mut SkinRenderer,
    environment: *const SkinEnvironmentDesc,
) -> SkinStatus {
    const F: &str = "skin_renderer_set_environment";
    guard(F, || {
        // SAFETY: the caller's contract.
        let e = unsafe { args::read(F, "environment", environment) }?;
        // SAFETY: as above (its map pointer).
        let env = unsafe { scene_desc::environment(F, "environment", &e) }?;
        with_renderer(F, renderer, |r, _| {
            r.set_environment(&env).map_err(render_err(F))
        })
    })
}

/// Sets the material: the profile is refitted and only changed maps are reloaded.
///
/// # Safety
/// `renderer` is NULL or a handle; `material` is NULL or a valid `skin_material_desc`.
#[no_mangle]
pub unsafe extern "C" fn skin_renderer_set_material(
    renderer: *mut SkinRenderer,
    material: *const SkinMaterialDesc,
) -> SkinStatus {
    const F: &str = "skin_renderer_set_material";
    guard(F, || {
        // SAFETY: the caller's contract.
        let m = unsafe { args::read(F, "material", material) }?;
        // SAFETY: as above (its pointers).
        let desc = unsafe { scene_desc::material(F, "material", &m) }?;
        with_renderer(F, renderer, |r, ctx| {
            r.set_material(ctx, &desc).map_err(render_err(F))
        })
    })
}

/// Sets rho_s, roughness and mix only (uniforms: no refit, no upload).
///
/// # Safety
/// `renderer` is NULL or a handle.
#[no_mangle]
pub unsafe extern "C" fn skin_renderer_set_material_scalars(
    renderer: *mut SkinRenderer,
    rho_s: f32,
    roughness: f32,
    mix: f32,
) -> SkinStatus {
    const F: &str = "skin_renderer_set_material_scalars";
    guard(F, || {
        with_renderer(F, renderer, |r, _| {
            r.set_material_scalars(MaterialScalars {
                rho_s,
                roughness,
                mix,
            })
            .map_err(render_err(F))
        })
    })
}

/// Refits the profile with `count` Gaussians (2..=8; presets and physical parameters only).
///
/// # Safety
/// `renderer` is NULL or a handle.
#[no_mangle]
pub unsafe extern "C" fn skin_renderer_set_gaussian_count(
    renderer: *mut SkinRenderer,
    count: u32,
) -> SkinStatus {
    const F: &str = "skin_renderer_set_gaussian_count";
    guard(F, || {
        with_renderer(F, renderer, |r, ctx| {
            r.set_gaussian_count(ctx, count as usize)
                .map_err(render_err(F))
        })
    })
}

/// Sets the technique's toggles. `irradiance_size` and `shadow_size` are fixed at creation: 0 or
/// the current value is accepted, another is `SKIN_ERROR_UNSUPPORTED`.
///
/// # Safety
/// `renderer` is NULL or a handle; `settings` is NULL or a valid `skin_render_settings`.
#[no_mangle]
pub unsafe extern "C" fn skin_renderer_set_settings(
    renderer: *mut SkinRenderer,
    settings: *const SkinRenderSettings,
) -> SkinStatus {
    const F: &str = "skin_renderer_set_settings";
    guard(F, || {
        // SAFETY: the caller's contract.
        let mut s = unsafe { args::read(F, "settings", settings) }?;
        with_renderer(F, renderer, |r, _| {
            let current = &r.scene().render;
            for (name, given, now) in [
                (
                    "irradiance_size",
                    &mut s.irradiance_size,
                    current.irradiance_size,
                ),
                ("shadow_size", &mut s.shadow_size, current.shadow_size),
            ] {
                if *given == 0 {
                    *given = now;
                } else if *given != now {
                    return Err(CapiError::Unsupported {
                        func: F,
                        message: format!(
                            "settings->{name} = {given}, but it is {now} and fixed at creation \
                             (pass 0 or {now}; create a new renderer to change it)"
                        ),
                    });
                }
            }
            let new = scene_desc::settings(F, "settings", &s, current)?;
            r.set_toggles(RenderToggles {
                tsm: new.tsm,
                stretch: new.stretch,
                seams: new.seams,
                specular: new.specular,
            })
            .map_err(render_err(F))
        })
    })
}

/// New positions and normals (and optionally tangents, xyzw) for the mesh's `vertex_count`
/// vertices: same count and order as the mesh (another count is `SKIN_ERROR_INVALID_ARGUMENT`,
/// naming both). Tangents NULL: recomputed from the UVs.
///
/// # Safety
/// `renderer` is NULL or a handle; `positions` and `normals` are NULL or `3 * vertex_count`
/// floats, `tangents` NULL or `4 * vertex_count` floats.
#[no_mangle]
pub unsafe extern "C" fn skin_renderer_update_vertices(
    renderer: *mut SkinRenderer,
    positions: *const f32,
    normals: *const f32,
    tangents: *const f32,
    vertex_count: u32,
) -> SkinStatus {
    const F: &str = "skin_renderer_update_vertices";
    guard(F, || {
        let n = vertex_count as usize;
        for (arg, p) in [("positions", positions), ("normals", normals)] {
            if p.is_null() {
                return Err(CapiError::null(F, arg));
            }
        }
        with_renderer(F, renderer, |r, _| {
            let expected = r.mesh().positions.len();
            if n != expected {
                return Err(CapiError::invalid(
                    F,
                    "vertex_count",
                    format!(
                        "= {n}, but the mesh has {expected} vertices (updates keep the topology)"
                    ),
                ));
            }
            // SAFETY: the arrays hold vertex_count vectors (caller's contract).
            let (p, nrm) = unsafe {
                (
                    args::vectors::<3>(F, "positions", positions, n)?,
                    args::vectors::<3>(F, "normals", normals, n)?,
                )
            };
            if tangents.is_null() {
                r.update_vertices(p, nrm).map_err(render_err(F))
            } else {
                // SAFETY: as above.
                let t = unsafe { args::vectors::<4>(F, "tangents", tangents, n) }?;
                r.update_vertices_with_tangents(p, nrm, t)
                    .map_err(render_err(F))
            }
        })
    })
}

/// Destroys a renderer and its device objects (NULL is a no-op). Frames it submitted itself are
/// waited for. A frame recorded into the engine's command buffer that has not finished (or was
/// never submitted and not discarded) makes it return `SKIN_ERROR_CALL_ORDER` and destroy
/// nothing: wait for the engine's fence first.
///
/// # Safety
/// `renderer` is NULL or a handle.
#[no_mangle]
pub unsafe extern "C" fn skin_renderer_destroy(renderer: *mut SkinRenderer) -> SkinStatus {
    const F: &str = "skin_renderer_destroy";
    guard(F, || {
        if renderer.is_null() {
            return Ok(());
        }
        let obj = renderer_obj(F, renderer)?;
        // A renderer poisoned by a panic can still be destroyed.
        let mut inner = obj.inner.lock().unwrap_or_else(|e| e.into_inner());
        let ctx_guard = obj.ctx.inner.read().unwrap_or_else(|e| e.into_inner());
        let ctx = ctx_guard.as_ref().ok_or_else(|| CapiError::Internal {
            func: F,
            message: "the renderer's context is gone".into(),
        })?;
        let r = inner.as_mut().ok_or_else(|| invalid_handle(F, renderer))?;
        r.wait_submitted(ctx).map_err(render_err(F))?;
        if let Some(frame) = r.oldest_unfinished_frame(ctx).map_err(render_err(F))? {
            return Err(CapiError::Order {
                func: F,
                message: format!(
                    "frame {frame} recorded into the engine's command buffer has not finished \
                     on the GPU (or was never submitted): wait for its fence, or call \
                     skin_renderer_discard_frame({frame}) if it was never submitted; nothing \
                     was destroyed"
                ),
            });
        }
        let r = inner.take().ok_or_else(|| invalid_handle(F, renderer))?;
        handles::lock(&RENDERERS).remove(renderer as usize);
        // The count first: if freeing panics, the context can still be destroyed (and reports
        // what leaked).
        obj.ctx.live_renderers.fetch_sub(1, Ordering::AcqRel);
        crate::fault_point(F);
        r.destroy(ctx);
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{skin_context_create, skin_context_destroy, SkinContextDesc, PANIC_AT};

    const SCENE: &str = r#"
[camera]
position = [0.0, 0.0, 500.0]
target = [0.0, 0.0, 0.0]
width = 16
height = 16
[mesh]
primitive = "plane"
size = [300.0, 300.0]
[render]
irradiance_size = 32
shadow_size = 32
"#;

    /// Issue 13 item 4: a panic while freeing a renderer (injected) must not leave its context
    /// undestroyable. The live count is updated first, so the context destroys, reporting the
    /// objects the half-destroyed renderer leaked (SKIN_ERROR_TEARDOWN), not
    /// SKIN_ERROR_LIVE_RENDERERS forever.
    #[test]
    fn a_panic_in_renderer_destroy_leaves_the_context_destroyable() {
        skin_vk::testing::ensure_xdg_runtime_dir();
        let desc = SkinContextDesc {
            device_index: -1,
            ..Default::default()
        };
        let mut ctx = std::ptr::null_mut();
        let mut r = std::ptr::null_mut();
        let text = std::ffi::CString::new(SCENE).unwrap();
        // SAFETY: valid descriptors and out slots; the handles are used as documented.
        unsafe {
            assert_eq!(skin_context_create(&desc, &mut ctx), crate::SKIN_OK);
            let s = skin_renderer_create_from_toml(ctx, text.as_ptr(), std::ptr::null(), &mut r);
            assert_eq!(s, crate::SKIN_OK, "{}", crate::tests::last_error());
            PANIC_AT.with(|p| *p.borrow_mut() = Some("skin_renderer_destroy"));
            assert_eq!(skin_renderer_destroy(r), crate::SKIN_ERROR_PANIC);
            PANIC_AT.with(|p| *p.borrow_mut() = None);
            assert!(crate::tests::last_error().contains("injected panic"));
            // The handle is gone either way.
            assert_eq!(skin_renderer_destroy(r), crate::SKIN_ERROR_INVALID_HANDLE);
            let s = skin_context_destroy(ctx);
            assert_eq!(
                s,
                crate::SKIN_ERROR_TEARDOWN,
                "{}",
                crate::tests::last_error()
            );
            assert!(
                crate::tests::last_error().contains("leak"),
                "{}",
                crate::tests::last_error()
            );
        }
    }
}
