//! The window title: what is shown, fps, GPU ms in total and per pass (the last completed
//! frame's timestamps), exposure and curve, material, toggles, and the latest message.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use skin_render::renderer::{FrameTimings, Renderer};

use crate::controls::{curve_name, profile_name, Controls};

/// Frames per second over the last second of presented frames.
#[derive(Default)]
pub struct FpsCounter {
    presented: VecDeque<Instant>,
}

impl FpsCounter {
    pub fn presented(&mut self, at: Instant) {
        self.presented.push_back(at);
        while self
            .presented
            .front()
            .is_some_and(|t| at.duration_since(*t) > Duration::from_secs(1))
        {
            self.presented.pop_front();
        }
    }

    /// Frames per second over the frames of the last second (0 with fewer than two).
    pub fn fps(&self) -> f64 {
        match (self.presented.front(), self.presented.back()) {
            (Some(a), Some(b)) if self.presented.len() > 1 => {
                let s = b.duration_since(*a).as_secs_f64();
                if s > 0.0 {
                    (self.presented.len() - 1) as f64 / s
                } else {
                    0.0
                }
            }
            _ => 0.0,
        }
    }
}

/// Per-pass GPU times with each separable blur's `_u` and `_v` halves summed
/// (`blur3_u` + `blur3_v` -> `blur3`), in execution order.
pub fn pass_summary(passes: &[(String, f64)]) -> Vec<(String, f64)> {
    let mut out: Vec<(String, f64)> = Vec::new();
    for (name, ms) in passes {
        let base = name
            .strip_suffix("_u")
            .or_else(|| name.strip_suffix("_v"))
            .unwrap_or(name);
        match out.iter_mut().find(|(n, _)| n == base) {
            Some((_, total)) => *total += ms,
            None => out.push((base.to_string(), *ms)),
        }
    }
    out
}

/// `"GPU 312.4 ms (frame 7): tsm0 8.1, irradiance 38.6, ..."` for a completed frame.
pub fn timings_text(t: &FrameTimings) -> String {
    let parts: Vec<String> = pass_summary(&t.passes)
        .iter()
        .map(|(n, ms)| format!("{n} {ms:.1}"))
        .collect();
    format!(
        "GPU {:.1} ms (frame {}): {}",
        t.gpu_ms,
        t.frame,
        parts.join(", ")
    )
}

/// The whole title.
pub fn title(controls: &Controls, renderer: &Renderer, fps: f64) -> String {
    let d = controls.display();
    let t = controls.toggles();
    let on = |b: bool, name: &str| {
        if b {
            name.to_string()
        } else {
            format!("no {name}")
        }
    };
    let material = profile_name(&renderer.scene().material.profile);
    let mut s = format!("skin view: {} | {fps:.1} fps | ", d.source,);
    match renderer.last_completed_timings() {
        Some(timings) => s += &timings_text(timings),
        None => s += "GPU ... ms",
    }
    s += &format!(
        " | exposure {:+.1} {} | {material}, {} Gaussians | {}, {}, {}, {}",
        d.exposure_stops,
        curve_name(d.tonemap),
        renderer.material().gaussians.len(),
        on(t.tsm, "TSM"),
        on(t.stretch, "stretch"),
        on(t.seams, "seams"),
        on(t.specular, "specular"),
    );
    if let Some(status) = &controls.status {
        s += &format!(" | {status}");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blur_halves_are_summed_in_order() {
        let passes: Vec<(String, f64)> = [
            ("tsm0", 1.0),
            ("stretch_blur_u", 2.0),
            ("stretch_blur_v", 3.0),
            ("blur1_u", 4.0),
            ("blur1_v", 5.0),
            ("final", 6.0),
        ]
        .iter()
        .map(|(n, ms)| (n.to_string(), *ms))
        .collect();
        let s = pass_summary(&passes);
        let names: Vec<&str> = s.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, ["tsm0", "stretch_blur", "blur1", "final"]);
        assert_eq!(s[1].1, 5.0);
        assert_eq!(s[2].1, 9.0);
    }

    #[test]
    fn fps_counts_frames_over_the_last_second() {
        let mut c = FpsCounter::default();
        let t0 = Instant::now();
        for i in 0..11 {
            c.presented(t0 + Duration::from_millis(100 * i));
        }
        // 11 frames 100 ms apart: 10 intervals in 1 s.
        assert!((c.fps() - 10.0).abs() < 1e-9, "{}", c.fps());
        c.presented(t0 + Duration::from_millis(5000));
        assert_eq!(c.fps(), 0.0);
    }
}
