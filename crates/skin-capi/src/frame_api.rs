//! Frames: rendered and read back (`skin_renderer_render`), recorded into the engine's command
//! buffer and image (`skin_renderer_record`), or submitted on the library's queue with the
//! engine's semaphores (`skin_renderer_submit`); the GPU times of the last completed frame.

use ash::vk;
use skin_graph::ImageState;
use skin_render::renderer::FrameTarget;
use skin_render::renderer::{FrameOptions, RecordedFrame};

use crate::args;
use crate::error::CapiError;
use crate::renderer_api::with_renderer;
use crate::types::*;
use crate::{guard, SkinRenderer, SkinStatus};

fn state(func: &'static str, arg: &str, s: &SkinImageState) -> Result<ImageState, CapiError> {
    let layout = vk::ImageLayout::from_raw(s.layout);
    let known = [
        vk::ImageLayout::UNDEFINED,
        vk::ImageLayout::GENERAL,
        vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
        vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
        vk::ImageLayout::TRANSFER_DST_OPTIMAL,
        vk::ImageLayout::PRESENT_SRC_KHR,
        vk::ImageLayout::ATTACHMENT_OPTIMAL,
        vk::ImageLayout::READ_ONLY_OPTIMAL,
    ];
    if !known.contains(&layout) {
        return Err(CapiError::invalid(
            func,
            format!("{arg}.layout"),
            format!(
                "= {} is not a layout a colour target can be in (UNDEFINED, GENERAL, \
                 COLOR_ATTACHMENT_OPTIMAL, SHADER_READ_ONLY_OPTIMAL, TRANSFER_SRC/DST_OPTIMAL, \
                 PRESENT_SRC_KHR, ATTACHMENT_OPTIMAL, READ_ONLY_OPTIMAL)",
                s.layout
            ),
        ));
    }
    Ok(ImageState {
        layout,
        stage: vk::PipelineStageFlags2::from_raw(s.stage_mask),
        access: vk::AccessFlags2::from_raw(s.access_mask),
    })
}

/// The engine's `skin_frame_target` as a [`FrameTarget`], every field checked.
///
/// # Safety
/// `p` is NULL or a valid `skin_frame_target`.
unsafe fn frame_target(
    func: &'static str,
    p: *const SkinFrameTarget,
) -> Result<FrameTarget, CapiError> {
    // SAFETY: the caller's contract.
    let t = unsafe { args::read(func, "target", p) }?;
    if t.image == vk::Image::null() {
        return Err(CapiError::null(func, "target->image"));
    }
    if t.view == vk::ImageView::null() {
        return Err(CapiError::null(func, "target->view"));
    }
    let format = vk::Format::from_raw(t.format);
    if !FrameTarget::SUPPORTED_FORMATS.contains(&format) {
        return Err(CapiError::Unsupported {
            func,
            message: format!(
                "target->format = {} ({format:?}) is not a supported target format: use one of {:?}",
                t.format,
                FrameTarget::SUPPORTED_FORMATS
            ),
        });
    }
    for (name, side) in [("width", t.width), ("height", t.height)] {
        if !(1..=16384).contains(&side) {
            return Err(CapiError::invalid(
                func,
                format!("target->{name}"),
                format!("= {side} is out of range 1..=16384"),
            ));
        }
    }
    let usage = vk::ImageUsageFlags::from_raw(t.usage);
    if !usage.contains(vk::ImageUsageFlags::COLOR_ATTACHMENT) {
        return Err(CapiError::invalid(
            func,
            "target->usage",
            format!("= {usage:?} lacks VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT"),
        ));
    }
    let initial = state(func, "target->initial", &t.initial)?;
    let final_state = state(func, "target->final_state", &t.final_state)?;
    if final_state.layout == vk::ImageLayout::UNDEFINED {
        return Err(CapiError::invalid(
            func,
            "target->final_state.layout",
            "= VK_IMAGE_LAYOUT_UNDEFINED: a frame must leave the image in a real layout".into(),
        ));
    }
    let clear = match t.clear {
        0 => None,
        1 => Some(t.clear_color),
        v => {
            return Err(CapiError::invalid(
                func,
                "target->clear",
                format!("= {v} must be 0 or 1"),
            ))
        }
    };
    if clear.is_none() && initial.layout == vk::ImageLayout::UNDEFINED {
        return Err(CapiError::invalid(
            func,
            "target->clear",
            "= 0 with target->initial.layout UNDEFINED: the skin would be drawn over discarded \
             contents; clear, or give the layout the image is in"
                .into(),
        ));
    }
    Ok(FrameTarget {
        image: t.image,
        view: t.view,
        format,
        extent: vk::Extent2D {
            width: t.width,
            height: t.height,
        },
        usage,
        initial,
        final_state,
        clear,
    })
}

/// # Safety
/// `out` is NULL or a writable struct with its header set.
unsafe fn write_recorded(
    func: &'static str,
    out: *mut SkinRecordedFrame,
    r: RecordedFrame,
) -> Result<(), CapiError> {
    if out.is_null() {
        return Ok(());
    }
    let value = SkinRecordedFrame {
        frame: r.frame,
        slot: r.slot as u32,
        graph_cache_hit: r.graph_cache_hit as u32,
        cpu_record_ms: r.cpu_record_ms,
        ..Default::default()
    };
    // SAFETY: the caller's contract.
    unsafe { args::write(func, "out", out, value) }
}

/// Records frame `frame` into the engine's `cmd` (a primary command buffer in the recording
/// state, outside a render pass, of the context's queue family), rendering into `target`. The
/// engine submits `cmd`. Frame indices increase; before recording frame `f`, the GPU must have
/// finished frame `f - frames_in_flight` (wait for its fence): else `SKIN_ERROR_CALL_ORDER`.
///
/// # Safety
/// `renderer` is NULL or a handle; `cmd` a valid command buffer as above; `target` NULL or a
/// valid `skin_frame_target` whose image and view stay alive until the frame finished; `out`
/// NULL or a writable `skin_recorded_frame` with its header set.
#[no_mangle]
pub unsafe extern "C" fn skin_renderer_record(
    renderer: *mut SkinRenderer,
    cmd: vk::CommandBuffer,
    target: *const SkinFrameTarget,
    frame: u64,
    out: *mut SkinRecordedFrame,
) -> SkinStatus {
    const F: &str = "skin_renderer_record";
    guard(F, || {
        if cmd == vk::CommandBuffer::null() {
            return Err(CapiError::null(F, "cmd"));
        }
        // SAFETY: the caller's contract.
        let target = unsafe { frame_target(F, target) }?;
        // SAFETY: as above.
        unsafe { args::check_output(F, "out", out) }?;
        let recorded = with_renderer(F, renderer, |r, ctx| {
            r.record(ctx, cmd, &target, frame)
                .map_err(|source| CapiError::Render { func: F, source })
        })?;
        // SAFETY: checked above.
        unsafe { write_recorded(F, out, recorded) }
    })
}

/// Records frame `frame` into the renderer's own command buffer and submits it on the context's
/// queue (under its queue lock), waiting on `submit->waits` and signalling `submit->signals`
/// (`submit` may be NULL: none). Never waits for the frame it submits.
///
/// # Safety
/// As [`skin_renderer_record`]; `submit` NULL or a valid `skin_submit_info` with arrays of the
/// counts it states.
#[no_mangle]
pub unsafe extern "C" fn skin_renderer_submit(
    renderer: *mut SkinRenderer,
    target: *const SkinFrameTarget,
    frame: u64,
    submit: *const SkinSubmitInfo,
    out: *mut SkinRecordedFrame,
) -> SkinStatus {
    const F: &str = "skin_renderer_submit";
    guard(F, || {
        // SAFETY: the caller's contract.
        let target = unsafe { frame_target(F, target) }?;
        // SAFETY: as above.
        let s = unsafe { args::read_optional(F, "submit", submit) }?;
        let semaphores =
            |arg: &str, p, n: u32| -> Result<Vec<vk::SemaphoreSubmitInfo<'static>>, CapiError> {
                // SAFETY: `n` elements at `p` (caller's contract).
                let list: &[SkinSemaphoreSubmit] = unsafe { args::slice(F, arg, p, n as usize) }?;
                list.iter()
                    .enumerate()
                    .map(|(i, s)| {
                        if s.semaphore == vk::Semaphore::null() {
                            return Err(CapiError::null(F, format!("{arg}[{i}].semaphore")));
                        }
                        Ok(vk::SemaphoreSubmitInfo::default()
                            .semaphore(s.semaphore)
                            .value(s.value)
                            .stage_mask(vk::PipelineStageFlags2::from_raw(s.stage_mask)))
                    })
                    .collect()
            };
        let (waits, signals) = match s {
            Some(s) => (
                semaphores("submit->waits", s.waits, s.wait_count)?,
                semaphores("submit->signals", s.signals, s.signal_count)?,
            ),
            None => (Vec::new(), Vec::new()),
        };
        // SAFETY: as above.
        unsafe { args::check_output(F, "out", out) }?;
        let recorded = with_renderer(F, renderer, |r, ctx| {
            r.submit(ctx, &target, frame, &waits, &signals)
                .map_err(|source| CapiError::Render { func: F, source })
        })?;
        // SAFETY: checked above.
        unsafe { write_recorded(F, out, recorded) }
    })
}

/// Forgets frame `frame`, recorded but never submitted, so its slot can be reused and the
/// renderer destroyed. `SKIN_ERROR_CALL_ORDER` if no such frame is pending.
///
/// # Safety
/// `renderer` is NULL or a handle.
#[no_mangle]
pub unsafe extern "C" fn skin_renderer_discard_frame(
    renderer: *mut SkinRenderer,
    frame: u64,
) -> SkinStatus {
    const F: &str = "skin_renderer_discard_frame";
    guard(F, || {
        with_renderer(F, renderer, |r, _| {
            if r.discard_frame(frame) {
                Ok(())
            } else {
                Err(CapiError::Order {
                    func: F,
                    message: format!("frame {frame} is not a recorded, pending frame"),
                })
            }
        })
    })
}

/// Waits for every frame the renderer submitted itself (`skin_renderer_submit`,
/// `skin_renderer_render`); frames recorded into the engine's command buffers are the engine's.
///
/// # Safety
/// `renderer` is NULL or a handle.
#[no_mangle]
pub unsafe extern "C" fn skin_renderer_wait_submitted(renderer: *mut SkinRenderer) -> SkinStatus {
    const F: &str = "skin_renderer_wait_submitted";
    guard(F, || {
        with_renderer(F, renderer, |r, ctx| {
            r.wait_submitted(ctx)
                .map_err(|source| CapiError::Render { func: F, source })
        })
    })
}

/// GPU times of the newest frame known to have finished (collected without waiting). `passes`
/// may be NULL when `pass_capacity` is 0; at most `pass_capacity` entries are written, and
/// `out->pass_count` is the frame's full count. `out->available` is 0 until a frame finished.
///
/// # Safety
/// `renderer` is NULL or a handle; `out` NULL or a writable `skin_frame_timings` with its header
/// set; `passes` NULL or valid for `pass_capacity` writes.
#[no_mangle]
pub unsafe extern "C" fn skin_renderer_frame_timings(
    renderer: *mut SkinRenderer,
    out: *mut SkinFrameTimings,
    passes: *mut SkinPassTime,
    pass_capacity: u32,
) -> SkinStatus {
    const F: &str = "skin_renderer_frame_timings";
    guard(F, || {
        if out.is_null() {
            return Err(CapiError::null(F, "out"));
        }
        // SAFETY: the caller's contract.
        unsafe { args::check_output(F, "out", out) }?;
        if pass_capacity > 0 {
            args::check_value_ptr(F, "passes", passes)?;
        }
        let (value, names) = with_renderer(F, renderer, |r, ctx| {
            r.poll(ctx)
                .map_err(|source| CapiError::Render { func: F, source })?;
            Ok(match r.last_completed_timings() {
                Some(t) => (
                    SkinFrameTimings {
                        available: 1,
                        pass_count: t.passes.len() as u32,
                        frame: t.frame,
                        gpu_ms: t.gpu_ms,
                        ..Default::default()
                    },
                    t.passes.clone(),
                ),
                None => (SkinFrameTimings::default(), Vec::new()),
            })
        })?;
        for (i, (name, ms)) in names.iter().take(pass_capacity as usize).enumerate() {
            let mut entry = SkinPassTime {
                name: [0; SKIN_PASS_NAME_BYTES],
                ms: *ms,
            };
            // SAFETY: the array holds SKIN_PASS_NAME_BYTES bytes.
            unsafe { args::write_c_string(name, entry.name.as_mut_ptr(), SKIN_PASS_NAME_BYTES) };
            // SAFETY: i < pass_capacity entries are writable (caller's contract); raw write.
            unsafe { passes.add(i).write(entry) };
        }
        // SAFETY: checked above.
        unsafe { args::write(F, "out", out, value) }
    })
}

/// Renders animation frame `frame` into the renderer's own image, waits for it, and copies the
/// final linear radiance into `out_rgba` (RGBA f32, top row first, `width * height * 4` floats).
/// `info` may be NULL.
///
/// # Safety
/// `renderer` is NULL or a handle; `out_rgba` NULL or valid for `out_len_floats` float writes;
/// `info` NULL or a writable `skin_frame_info` with its header set.
#[no_mangle]
pub unsafe extern "C" fn skin_renderer_render(
    renderer: *mut SkinRenderer,
    frame: u32,
    out_rgba: *mut f32,
    out_len_floats: usize,
    info: *mut SkinFrameInfo,
) -> SkinStatus {
    const F: &str = "skin_renderer_render";
    guard(F, || {
        args::check_value_ptr(F, "out_rgba", out_rgba)?;
        // SAFETY: the caller's contract.
        unsafe { args::check_output(F, "info", info) }?;
        let out = with_renderer(F, renderer, |r, ctx| {
            let (w, h) = (r.scene().camera.width, r.scene().camera.height);
            let needed = w as usize * h as usize * 4;
            if out_len_floats < needed {
                return Err(CapiError::BufferTooSmall {
                    func: F,
                    arg: "out_len_floats",
                    given: out_len_floats,
                    needed,
                    unit: "floats",
                    what: format!("{w} x {h} pixels x 4 channels"),
                });
            }
            let options = FrameOptions {
                readback: true,
                dump_passes: false,
            };
            let out = r
                .render(ctx, frame, options)
                .map_err(|source| CapiError::Render { func: F, source })?;
            if out.image.len() != needed {
                return Err(CapiError::Internal {
                    func: F,
                    message: format!(
                        "the renderer returned {} floats for a {w} x {h} frame, expected {needed}",
                        out.image.len()
                    ),
                });
            }
            Ok(out)
        })?;
        // SAFETY: non-null, aligned, and `out_len_floats >= image.len()` floats are writable
        // (caller's contract); the source is a fresh Vec.
        unsafe { std::ptr::copy_nonoverlapping(out.image.as_ptr(), out_rgba, out.image.len()) };
        let value = SkinFrameInfo {
            width: out.width,
            height: out.height,
            gpu_ms: out.pass_ms.iter().map(|(_, ms)| ms).sum(),
            cpu_record_ms: out.cpu_record_ms,
            submit_wait_ms: out.submit_wait_ms,
            pass_count: out.pass_ms.len() as u32,
            graph_cache_hit: out.graph_cache_hit as u32,
            ..Default::default()
        };
        if !info.is_null() {
            // SAFETY: checked above.
            unsafe { args::write(F, "info", info, value) }?;
        }
        Ok(())
    })
}
