//! Scripts for runs without a person (`skin view --script run.toml`): what a user would do, at
//! which presented frame. Each `[[step]]` applies before its frame is recorded, through the
//! same code as the mouse and keys:
//!
//! ```toml
//! [[step]]
//! frame = 0
//! drag = [40.0, -10.0]       # left-button drag, pixels: orbit the camera
//! zoom = 2.0                 # wheel notches (positive: closer)
//! light_drag = [30.0, 0.0]   # right-button drag: move the key light
//! keys = ["t", "v", "]"]     # key presses, named as in `skin view --help`
//!
//! [[step]]
//! frame = 3
//! resize = [320, 240]        # ask the window system for a new size (the swapchain follows)
//! minimise = 4               # behave as a minimised window for 4 loop turns: present nothing
//!
//! [[step]]
//! frame = 5
//! camera = { position = [-200.0, 0.0, 400.0], target = [0.0, 0.0, 0.0] }  # up, fov_y_deg: the scene's
//! key_light = { position = [250.0, 350.0, 500.0] }   # or { direction = [...] } for a directional light
//! ```
//!
//! `resize_unannounced = [w, h]` resizes the same way but the viewer ignores the window system's
//! notice of it, so only the swapchain itself (out of date, or suboptimal) can tell: the path a
//! window system without resize events takes.

use std::path::Path;

use serde::Deserialize;

use crate::controls::{action_for_key, Action};

/// The largest window side a script may ask for.
pub const MAX_WINDOW_SIDE: u32 = 8192;

#[derive(Debug, thiserror::Error)]
#[error("{file}: {message}")]
pub struct ScriptError {
    pub file: String,
    pub message: String,
}

#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    pub position: [f32; 3],
    pub target: [f32; 3],
    pub up: Option<[f32; 3]>,
    pub fov_y_deg: Option<f32>,
}

#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightSpec {
    pub position: Option<[f32; 3]>,
    pub direction: Option<[f32; 3]>,
}

/// One step of a script (see the module docs).
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Step {
    pub frame: u64,
    pub drag: Option<[f32; 2]>,
    pub light_drag: Option<[f32; 2]>,
    pub zoom: Option<f32>,
    #[serde(default)]
    pub keys: Vec<String>,
    pub resize: Option<[u32; 2]>,
    pub resize_unannounced: Option<[u32; 2]>,
    pub minimise: Option<u32>,
    pub camera: Option<CameraSpec>,
    pub key_light: Option<LightSpec>,
    /// The keys' actions, resolved when the script is read.
    #[serde(skip)]
    pub actions: Vec<Action>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ScriptFile {
    #[serde(default)]
    step: Vec<Step>,
}

/// A script's steps, in frame order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Script {
    pub steps: Vec<Step>,
}

impl Script {
    pub fn load(path: &Path) -> Result<Script, ScriptError> {
        let file = path.display().to_string();
        let bytes = skin_io::read_input_file(path, 1 << 20).map_err(|e| ScriptError {
            file: file.clone(),
            message: e.to_string(),
        })?;
        let text = String::from_utf8(bytes).map_err(|_| ScriptError {
            file: file.clone(),
            message: "not UTF-8 text".into(),
        })?;
        Script::parse(&text, &file)
    }

    /// Parse and check a script; errors name the step and the value.
    pub fn parse(text: &str, file: &str) -> Result<Script, ScriptError> {
        let err = |message: String| ScriptError {
            file: file.to_string(),
            message,
        };
        let parsed: ScriptFile = toml::from_str(text).map_err(|e| err(e.to_string()))?;
        let mut steps = parsed.step;
        for (i, s) in steps.iter_mut().enumerate() {
            let at = format!("step {} (frame {})", i + 1, s.frame);
            for key in &s.keys {
                let action = action_for_key(key).ok_or_else(|| {
                    err(format!(
                        "{at}: key {key:?} is not a viewer key (see `skin view --help`)"
                    ))
                })?;
                s.actions.push(action);
            }
            for (name, v) in [("drag", s.drag), ("light_drag", s.light_drag)] {
                if let Some(v) = v {
                    finite(&at, name, &v).map_err(err)?;
                }
            }
            if let Some(z) = s.zoom {
                finite(&at, "zoom", &[z]).map_err(err)?;
            }
            for (name, size) in [
                ("resize", s.resize),
                ("resize_unannounced", s.resize_unannounced),
            ] {
                if let Some([w, h]) = size {
                    if !(16..=MAX_WINDOW_SIDE).contains(&w) || !(16..=MAX_WINDOW_SIDE).contains(&h)
                    {
                        return Err(err(format!(
                            "{at}: {name} = [{w}, {h}]: each side must be 16..={MAX_WINDOW_SIDE}"
                        )));
                    }
                }
            }
            if s.resize.is_some() && s.resize_unannounced.is_some() {
                return Err(err(format!(
                    "{at}: resize and resize_unannounced in one step"
                )));
            }
            if let Some(c) = &s.camera {
                finite(&at, "camera.position", &c.position).map_err(err)?;
                finite(&at, "camera.target", &c.target).map_err(err)?;
            }
            if let Some(l) = &s.key_light {
                match (l.position, l.direction) {
                    (Some(p), None) => finite(&at, "key_light.position", &p).map_err(err)?,
                    (None, Some(d)) => finite(&at, "key_light.direction", &d).map_err(err)?,
                    _ => {
                        return Err(err(format!(
                            "{at}: key_light needs exactly one of position (a point light) \
                             and direction (a directional light)"
                        )))
                    }
                }
            }
        }
        steps.sort_by_key(|s| s.frame);
        Ok(Script { steps })
    }

    /// The last frame a step applies at.
    pub fn last_frame(&self) -> Option<u64> {
        self.steps.last().map(|s| s.frame)
    }

    /// The steps of frame `frame`.
    pub fn at(&self, frame: u64) -> impl Iterator<Item = &Step> {
        self.steps.iter().filter(move |s| s.frame == frame)
    }
}

fn finite(at: &str, name: &str, v: &[f32]) -> Result<(), String> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(format!("{at}: {name} = {v:?} is not finite"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_script_reads_its_steps_in_frame_order() {
        let s = Script::parse(
            r#"
            [[step]]
            frame = 4
            resize = [320, 240]
            [[step]]
            frame = 1
            keys = ["t", "V"]
            drag = [10.0, -3.0]
            "#,
            "s.toml",
        )
        .unwrap();
        assert_eq!(s.steps.len(), 2);
        assert_eq!(s.steps[0].frame, 1);
        assert_eq!(
            s.steps[0].actions,
            [Action::ToggleTsm, Action::PreviousView]
        );
        assert_eq!(s.steps[1].resize, Some([320, 240]));
        assert_eq!(s.last_frame(), Some(4));
        assert_eq!(s.at(1).count(), 1);
    }

    #[test]
    fn bad_steps_are_errors_that_name_the_step_and_value() {
        let cases = [
            ("[[step]]\nframe = 0\nkeys = [\"x\"]", "key \"x\""),
            ("[[step]]\nframe = 2\nresize = [10, 240]", "step 1 (frame 2): resize"),
            ("[[step]]\nframe = 0\nzoom = nan", "zoom"),
            ("[[step]]\nframe = 0\nspin = 3", "unknown field"),
            ("[[step]]\nframe = 0\nkey_light = {}", "exactly one of"),
            (
                "[[step]]\nframe = 0\ncamera = { position = [0.0, 0.0, inf], target = [0.0, 0.0, 0.0] }",
                "camera.position",
            ),
        ];
        for (text, want) in cases {
            let e = Script::parse(text, "bad.toml").unwrap_err().to_string();
            assert!(
                e.starts_with("bad.toml: ") && e.contains(want),
                "{text}: {e}"
            );
        }
    }
}
