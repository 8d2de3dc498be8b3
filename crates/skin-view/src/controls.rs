//! What the mouse and the keys change (no window, no Vulkan; unit-tested): the camera orbits its
//! target and zooms, the key light (light 0) orbits the camera's target, the toggles, the
//! Gaussian count, the material preset, the exposure, the tone curve and the image shown. The
//! viewer applies [`Controls`] to the renderer before every frame ([`Controls::apply`]).

use glam::Vec3;
use skin_io::Tonemap;
use skin_render::material::{MaterialDesc, ProfileSource};
use skin_render::renderer::{Display, RenderError, RenderToggles, Renderer};
use skin_render::scene::{Camera, Light};
use skin_vk::Context;

/// Degrees of orbit per pixel of mouse drag.
pub const DEGREES_PER_PIXEL: f32 = 0.4;
/// Camera distance factor per wheel notch (towards the target for positive notches).
pub const ZOOM_PER_NOTCH: f32 = 0.9;
/// Zoom limits, as multiples of the scene camera's distance from its target.
pub const ZOOM_RANGE: (f32, f32) = (0.05, 20.0);
/// Degrees the key light moves per arrow-key press.
pub const LIGHT_STEP_DEG: f32 = 10.0;
/// Exposure step per key press, in stops.
pub const EXPOSURE_STEP: f32 = 0.5;
/// Pitch limit of an orbit (degrees from the plane orthogonal to `up`): the view never flips.
pub const MAX_PITCH_DEG: f32 = 89.0;

/// A point on a sphere around `centre`: yaw about `up`, pitch from the plane orthogonal to it,
/// distance. `dir = cos(pitch) (cos(yaw) e1 + sin(yaw) e2) + sin(pitch) up`, with (e1, e2, up)
/// orthonormal and right-handed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orbit {
    pub centre: Vec3,
    up: Vec3,
    e1: Vec3,
    e2: Vec3,
    pub yaw_deg: f32,
    pub pitch_deg: f32,
    pub distance: f32,
}

impl Orbit {
    /// The orbit through `point` (distinct from `centre`) with axis `up` (non-zero).
    pub fn through(centre: Vec3, point: Vec3, up: Vec3) -> Orbit {
        let up = up.normalize_or(Vec3::Y);
        let e1 = up.any_orthonormal_vector();
        let e2 = up.cross(e1);
        let offset = point - centre;
        let distance = offset.length().max(1e-6);
        let dir = offset / distance;
        let pitch = dir.dot(up).clamp(-1.0, 1.0).asin();
        let yaw = dir.dot(e2).atan2(dir.dot(e1));
        Orbit {
            centre,
            up,
            e1,
            e2,
            yaw_deg: yaw.to_degrees(),
            pitch_deg: pitch.to_degrees(),
            distance,
        }
    }

    /// The unit vector from the centre to the point.
    pub fn direction(&self) -> Vec3 {
        let (yaw, pitch) = (self.yaw_deg.to_radians(), self.pitch_deg.to_radians());
        pitch.cos() * (yaw.cos() * self.e1 + yaw.sin() * self.e2) + pitch.sin() * self.up
    }

    pub fn point(&self) -> Vec3 {
        self.centre + self.distance * self.direction()
    }

    /// Turn by `yaw` and `pitch` degrees; the pitch stays within ±[`MAX_PITCH_DEG`].
    pub fn rotate(&mut self, yaw_deg: f32, pitch_deg: f32) {
        self.yaw_deg = (self.yaw_deg + yaw_deg).rem_euclid(360.0);
        self.pitch_deg = (self.pitch_deg + pitch_deg).clamp(-MAX_PITCH_DEG, MAX_PITCH_DEG);
    }
}

/// One thing a key does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Action {
    ToggleTsm,
    ToggleStretch,
    ToggleSeams,
    ToggleSpecular,
    FewerGaussians,
    MoreGaussians,
    NextMaterial,
    ExposureDown,
    ExposureUp,
    NextCurve,
    NextView,
    PreviousView,
    FinalView,
    LightLeft,
    LightRight,
    LightUp,
    LightDown,
    Reset,
    Quit,
}

/// The keys (winit's logical key names: a character, case-sensitive, or a named key in lower
/// case), their action and what `--help` says about them. Scripts name keys the same way.
pub const KEYS: &[(&str, Action, &str)] = &[
    ("t", Action::ToggleTsm, "translucent shadow maps on / off"),
    ("s", Action::ToggleStretch, "stretch correction on / off"),
    ("e", Action::ToggleSeams, "seam (edge) dilation on / off"),
    ("p", Action::ToggleSpecular, "specular on / off"),
    (
        "[",
        Action::FewerGaussians,
        "one Gaussian fewer (refit; fitted materials only)",
    ),
    (
        "]",
        Action::MoreGaussians,
        "one Gaussian more (refit; fitted materials only)",
    ),
    (
        "m",
        Action::NextMaterial,
        "next material preset (deon-skin is the paper's fixed six)",
    ),
    ("-", Action::ExposureDown, "exposure down half a stop"),
    ("=", Action::ExposureUp, "exposure up half a stop"),
    ("+", Action::ExposureUp, "exposure up half a stop"),
    (
        "c",
        Action::NextCurve,
        "next tone curve: reinhard, aces, clamp",
    ),
    (
        "v",
        Action::NextView,
        "next image: irradiance, stretch, blur1.., stretch1.., tsm0.., tsm_term, final",
    ),
    ("V", Action::PreviousView, "previous image"),
    ("f", Action::FinalView, "the final image"),
    ("arrowleft", Action::LightLeft, "move the key light left"),
    ("arrowright", Action::LightRight, "move the key light right"),
    ("arrowup", Action::LightUp, "move the key light up"),
    ("arrowdown", Action::LightDown, "move the key light down"),
    ("r", Action::Reset, "reset camera, key light and exposure"),
    ("q", Action::Quit, "quit"),
    ("escape", Action::Quit, "quit"),
];

/// The key name's action (see [`KEYS`]).
pub fn action_for_key(name: &str) -> Option<Action> {
    KEYS.iter().find(|(k, ..)| *k == name).map(|&(_, a, _)| a)
}

/// The controls and keys as `--help` prints them.
pub fn help_text() -> String {
    let mut s = String::from(
        "Mouse: left drag orbits the camera about its target; the wheel zooms; right drag moves \
         the key light (light 0) about the target.\nKeys:\n",
    );
    for (key, _, what) in KEYS {
        s += &format!("  {key:<11} {what}\n");
    }
    s
}

/// The tone curves in the order `c` steps through them.
const CURVES: [Tonemap; 3] = [Tonemap::Reinhard, Tonemap::AcesFitted, Tonemap::Clamp];

pub fn curve_name(t: Tonemap) -> &'static str {
    match t {
        Tonemap::Reinhard => "reinhard",
        Tonemap::AcesFitted => "aces",
        Tonemap::Clamp => "clamp",
    }
}

/// What the user controls, applied to the renderer before each frame.
pub struct Controls {
    camera: Camera,
    orbit: Orbit,
    zoom_limits: (f32, f32),
    lights: Vec<Light>,
    /// The key light's orbit about the camera's target (a directional light's: of the unit
    /// vector towards it, about the origin).
    key_light: Option<Orbit>,
    toggles: RenderToggles,
    display: Display,
    /// The scene's values, for [`Action::Reset`].
    initial: (Camera, Vec<Light>),
    /// Refits waiting for the next [`Controls::apply`] (they cost a fit and texture uploads).
    pending_gaussians: Option<usize>,
    pending_material: Option<MaterialDesc>,
    /// The newest message for the user (a refused change, a refit done).
    pub status: Option<String>,
    pub quit: bool,
}

impl Controls {
    /// The controls for a renderer's scene as loaded.
    pub fn new(renderer: &Renderer) -> Controls {
        let scene = renderer.scene();
        let camera = scene.camera.clone();
        let lights = scene.lights.clone();
        let (orbit, zoom_limits) = camera_orbit(&camera);
        Controls {
            key_light: light_orbit(lights.first(), &camera),
            camera: camera.clone(),
            orbit,
            zoom_limits,
            lights: lights.clone(),
            toggles: renderer.toggles(),
            display: Display::default(),
            initial: (camera, lights),
            pending_gaussians: None,
            pending_material: None,
            status: None,
            quit: false,
        }
    }

    pub fn camera(&self) -> &Camera {
        &self.camera
    }
    pub fn lights(&self) -> &[Light] {
        &self.lights
    }
    pub fn toggles(&self) -> RenderToggles {
        self.toggles
    }
    pub fn display(&self) -> &Display {
        &self.display
    }

    /// A left-button drag of `dx`, `dy` pixels: orbit the camera.
    pub fn drag_camera(&mut self, dx: f32, dy: f32) {
        self.orbit
            .rotate(-dx * DEGREES_PER_PIXEL, dy * DEGREES_PER_PIXEL);
        self.camera.position = self.orbit.point().into();
    }

    /// A right-button drag: orbit the key light.
    pub fn drag_light(&mut self, dx: f32, dy: f32) {
        self.move_light(dx * DEGREES_PER_PIXEL, -dy * DEGREES_PER_PIXEL);
    }

    /// `notches` of the wheel (positive: closer).
    pub fn zoom(&mut self, notches: f32) {
        let (lo, hi) = self.zoom_limits;
        self.orbit.distance = (self.orbit.distance * ZOOM_PER_NOTCH.powf(notches)).clamp(lo, hi);
        self.camera.position = self.orbit.point().into();
    }

    /// Set the camera (a script's explicit view); later drags orbit from it.
    pub fn set_camera(&mut self, camera: Camera) {
        let limits = self.zoom_limits;
        (self.orbit, _) = camera_orbit(&camera);
        self.zoom_limits = limits;
        self.key_light = light_orbit(self.lights.first(), &camera);
        self.camera = camera;
    }

    /// Replace the key light (a script's explicit light); it keeps its kind's orbit.
    pub fn set_key_light(&mut self, light: Light) {
        if self.lights.is_empty() {
            self.lights.push(light);
        } else {
            self.lights[0] = light;
        }
        self.key_light = light_orbit(self.lights.first(), &self.camera);
    }

    fn move_light(&mut self, yaw_deg: f32, pitch_deg: f32) {
        let (Some(orbit), Some(light)) = (self.key_light.as_mut(), self.lights.first_mut()) else {
            self.status = Some("the scene has no light to move".into());
            return;
        };
        orbit.rotate(yaw_deg, pitch_deg);
        match light {
            Light::Point { position, .. } => *position = orbit.point().into(),
            // The orbit holds the unit vector towards the light; the light travels against it.
            Light::Directional { direction, .. } => *direction = (-orbit.direction()).into(),
        }
    }

    /// What a key press does to the view of `renderer`'s frame.
    pub fn act(&mut self, action: Action, renderer: &Renderer) {
        let sources = &renderer.display_sources();
        let t = &mut self.toggles;
        let on = |b: bool| if b { "on" } else { "off" };
        match action {
            Action::ToggleTsm => {
                t.tsm = !t.tsm;
                self.status = Some(format!("TSM {}", on(t.tsm)));
            }
            Action::ToggleStretch => {
                t.stretch = !t.stretch;
                self.status = Some(format!("stretch correction {}", on(t.stretch)));
            }
            Action::ToggleSeams => {
                t.seams = !t.seams;
                self.status = Some(format!("seams {}", on(t.seams)));
            }
            Action::ToggleSpecular => {
                t.specular = !t.specular;
                self.status = Some(format!("specular {}", on(t.specular)));
            }
            Action::FewerGaussians | Action::MoreGaussians => {
                let now = self.pending_gaussians.unwrap_or(gaussians_in(sources));
                let next = if action == Action::MoreGaussians {
                    now + 1
                } else {
                    now.saturating_sub(1)
                };
                self.pending_gaussians = Some(next);
            }
            Action::NextMaterial => {
                let current = self
                    .pending_material
                    .clone()
                    .unwrap_or_else(|| renderer.scene().material.clone());
                self.next_material(&current);
            }
            Action::ExposureDown => self.display.exposure_stops -= EXPOSURE_STEP,
            Action::ExposureUp => self.display.exposure_stops += EXPOSURE_STEP,
            Action::NextCurve => {
                let i = CURVES.iter().position(|c| *c == self.display.tonemap);
                self.display.tonemap = CURVES[i.map_or(0, |i| (i + 1) % CURVES.len())];
            }
            Action::NextView | Action::PreviousView => {
                let n = sources.len().max(1);
                let i = sources.iter().position(|s| *s == self.display.source);
                let next = match (i, action) {
                    (None, _) => 0,
                    (Some(i), Action::NextView) => (i + 1) % n,
                    (Some(i), _) => (i + n - 1) % n,
                };
                if let Some(s) = sources.get(next) {
                    self.display.source = s.clone();
                }
            }
            Action::FinalView => self.display.source = "final".into(),
            Action::LightLeft => self.move_light(-LIGHT_STEP_DEG, 0.0),
            Action::LightRight => self.move_light(LIGHT_STEP_DEG, 0.0),
            Action::LightUp => self.move_light(0.0, LIGHT_STEP_DEG),
            Action::LightDown => self.move_light(0.0, -LIGHT_STEP_DEG),
            Action::Reset => {
                let (camera, lights) = self.initial.clone();
                self.lights = lights;
                self.set_camera(camera);
                self.display.exposure_stops = 0.0;
            }
            Action::Quit => self.quit = true,
        }
    }

    /// Ask for the next material preset after `current` (applied by [`Controls::apply`]).
    fn next_material(&mut self, current: &MaterialDesc) {
        let names = skin_render::material::preset_names();
        let now = match &current.profile {
            ProfileSource::DeonSkin => "deon-skin".to_string(),
            ProfileSource::Preset { name, .. } => name.to_lowercase(),
            _ => String::new(),
        };
        let i = names.iter().position(|n| *n == now);
        let next = names[i.map_or(0, |i| (i + 1) % names.len())];
        let count = match &current.profile {
            ProfileSource::Preset { gaussian_count, .. }
            | ProfileSource::Physical { gaussian_count, .. } => *gaussian_count,
            _ => 6,
        };
        let mut desc = current.clone();
        desc.profile = if next == "deon-skin" {
            ProfileSource::DeonSkin
        } else {
            ProfileSource::Preset {
                name: next.to_string(),
                gaussian_count: count,
            }
        };
        self.pending_material = Some(desc);
    }

    /// Set everything on the renderer for the next frame: camera, lights, toggles, display,
    /// and any refit asked for. A refused change leaves the renderer as it was and says why in
    /// [`Controls::status`]; only device errors are returned.
    pub fn apply(&mut self, ctx: &Context, renderer: &mut Renderer) -> Result<(), RenderError> {
        if let Some(desc) = self.pending_material.take() {
            let name = profile_name(&desc.profile);
            match renderer.set_material(ctx, &desc) {
                Ok(()) => {
                    let g = renderer.material().gaussians.len();
                    self.status = Some(format!("material {name} ({g} Gaussians)"));
                }
                Err(e) => self.refused(e)?,
            }
        }
        if let Some(count) = self.pending_gaussians.take() {
            match renderer.set_gaussian_count(ctx, count) {
                Ok(()) => self.status = Some(format!("{count} Gaussians")),
                Err(e) => self.refused(e)?,
            }
        }
        renderer.set_camera(&self.camera)?;
        renderer.set_lights(&self.lights)?;
        renderer.set_toggles(self.toggles)?;
        let sources = renderer.display_sources();
        if !sources.contains(&self.display.source) {
            self.display.source = "final".into();
        }
        self.display.exposure_stops = self.display.exposure_stops.clamp(-64.0, 64.0);
        renderer.set_display(Some(self.display.clone()))?;
        Ok(())
    }

    /// A setter's error: the user's change is refused (status) unless the device failed.
    fn refused(&mut self, e: RenderError) -> Result<(), RenderError> {
        match e {
            RenderError::Vk(_) | RenderError::Graph(_) | RenderError::Exec(_) => Err(e),
            other => {
                self.status = Some(format!("refused: {other}"));
                Ok(())
            }
        }
    }
}

/// A material profile by the name the title and messages use.
pub(crate) fn profile_name(p: &ProfileSource) -> String {
    match p {
        ProfileSource::DeonSkin => "deon-skin".into(),
        ProfileSource::Preset { name, .. } => name.clone(),
        ProfileSource::Physical { .. } => "physical".into(),
        ProfileSource::Table(_) => "table".into(),
    }
}

/// The Gaussian count of a frame whose sources are `sources` (`blur1` .. `blur{n-1}`).
fn gaussians_in(sources: &[String]) -> usize {
    1 + sources.iter().filter(|s| s.starts_with("blur")).count()
}

/// The camera's orbit and its zoom limits ([`ZOOM_RANGE`] of its distance).
fn camera_orbit(camera: &Camera) -> (Orbit, (f32, f32)) {
    let orbit = Orbit::through(
        Vec3::from(camera.target),
        Vec3::from(camera.position),
        Vec3::from(camera.up),
    );
    let d = orbit.distance;
    (orbit, (d * ZOOM_RANGE.0, d * ZOOM_RANGE.1))
}

/// The key light's orbit about the camera's target (see [`Controls`]).
fn light_orbit(light: Option<&Light>, camera: &Camera) -> Option<Orbit> {
    let up = Vec3::from(camera.up);
    match light? {
        Light::Point { position, .. } => Some(Orbit::through(
            Vec3::from(camera.target),
            Vec3::from(*position),
            up,
        )),
        Light::Directional { direction, .. } => Some(Orbit::through(
            Vec3::ZERO,
            -Vec3::from(*direction).normalize_or(Vec3::Y),
            up,
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
        (a - b).length() <= tol
    }

    #[test]
    fn an_orbit_passes_through_its_point_and_keeps_its_distance() {
        let centre = Vec3::new(5.0, -20.0, 0.0);
        let point = Vec3::new(-270.0, 10.0, 470.0);
        let mut o = Orbit::through(centre, point, Vec3::Y);
        assert!(close(o.point(), point, 1e-3), "{:?}", o.point());
        // A quarter turn about +Y keeps the height and the distance, and turns the horizontal
        // offset by 90 degrees (right-handed about +Y: (x, z) -> (z, -x)).
        o.rotate(90.0, 0.0);
        let p = o.point();
        assert!((p.y - point.y).abs() < 1e-3);
        assert!(((p - centre).length() - (point - centre).length()).abs() < 1e-3);
        let (h0, h1) = (point - centre, p - centre);
        let turned = Vec3::new(h0.z, h1.y, -h0.x);
        assert!(close(h1, turned, 1e-2), "{h1:?} vs {turned:?}");
    }

    #[test]
    fn the_pitch_stops_short_of_the_pole() {
        let mut o = Orbit::through(Vec3::ZERO, Vec3::new(0.0, 0.0, 100.0), Vec3::Y);
        o.rotate(0.0, 200.0);
        assert_eq!(o.pitch_deg, MAX_PITCH_DEG);
        let d = o.direction();
        assert!((d.y - MAX_PITCH_DEG.to_radians().sin()).abs() < 1e-6);
        o.rotate(0.0, -400.0);
        assert_eq!(o.pitch_deg, -MAX_PITCH_DEG);
    }

    #[test]
    fn every_key_is_unique_and_named_in_the_help() {
        let help = help_text();
        for (i, (k, a, _)) in KEYS.iter().enumerate() {
            assert!(KEYS[..i].iter().all(|(k2, ..)| k2 != k), "{k} twice");
            assert_eq!(action_for_key(k), Some(*a));
            assert!(help.contains(k), "{k}");
        }
        assert_eq!(action_for_key("x"), None);
    }

    #[test]
    fn gaussian_count_follows_the_blur_sources() {
        let sources = skin_render::renderer::display_sources(2, 6);
        assert_eq!(gaussians_in(&sources), 6);
    }
}
