//! What a frame shows, as the caller last set it: camera, lights, environment, material, render
//! toggles and the mesh's current vertices. The setters check their input (every error names the
//! value at fault) and change nothing on error; [`FrameState::uniforms`] turns the state into the
//! frame's uniform block. Everything derived from the mesh (bounds, tangents, texel density) is
//! recomputed from the current vertices, so the same state always renders the same frame.

use glam::{Mat4, Vec3};
use skin_shaders::interface::{FrameUniforms, LightUniform, MAX_LIGHTS};
use skin_vk::vk;

use crate::environment::{sh9_constant, sh9_from_equirect, sh9_from_exr, Sh9};
use crate::material::ResolvedMaterial;
use crate::mesh::{Bounds, Mesh};
use crate::renderer::RenderError;
use crate::scene::{Camera, Environment, EnvironmentSource, Light, Scene};

/// Fresnel reflectance at normal incidence for skin, eta = 1.4 (REFERENCE.md s. 3).
const SKIN_F0: f32 = 0.028;

/// The material's scalars that change no resource: specular intensity, Beckmann roughness and the
/// albedo split (albedo^mix before the blurs, albedo^(1-mix) after).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MaterialScalars {
    /// In [0, 1].
    pub rho_s: f32,
    /// Beckmann m, in [0.01, 1].
    pub roughness: f32,
    /// In [0, 1].
    pub mix: f32,
}

/// Which parts of the technique run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RenderToggles {
    /// Light through thin regions from the translucent shadow maps.
    pub tsm: bool,
    /// Stretch-corrected blurs.
    pub stretch: bool,
    /// Seam dilation and coverage-aware blurs.
    pub seams: bool,
    /// The specular lobe and its energy-conservation factors.
    pub specular: bool,
}

/// The renderer's current scene (see the module docs).
pub(crate) struct FrameState {
    /// Camera, lights, environment, material and render settings as last set.
    pub scene: Scene,
    pub material: ResolvedMaterial,
    /// The mesh with its current vertices (UVs and indices never change).
    pub mesh: Mesh,
    /// Bumped by every vertex change; a frame slot rewrites its vertex buffer when it differs.
    pub mesh_generation: u64,
    bounds: Bounds,
    mean_texels_per_mm: f32,
    max_texels_per_mm: f32,
    /// The environment radiance as order-2 SH at intensity 1 (constant or projected map).
    environment_unit_sh: Sh9,
    environment_sh: Sh9,
}

fn not_finite(what: String) -> RenderError {
    RenderError::NotFinite { what }
}

fn finite3(what: &str, v: [f32; 3]) -> Result<(), RenderError> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(not_finite(format!("{what} = {v:?}")))
    }
}

fn in_range(what: &'static str, value: f32, lo: f32, hi: f32) -> Result<(), RenderError> {
    if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(RenderError::OutOfRange {
            what,
            value,
            range: format!("{lo}..={hi}"),
        })
    }
}

/// The checks `[camera]` gets in a scene file: finite, a view direction, an up vector not along
/// it, a field of view in 1..=170 degrees and an image of 1..=16384 pixels per side.
pub(crate) fn check_camera(c: &Camera) -> Result<(), RenderError> {
    finite3("camera.position", c.position)?;
    finite3("camera.target", c.target)?;
    finite3("camera.up", c.up)?;
    let invalid = |reason: String| RenderError::InvalidCamera(reason);
    let dir = Vec3::from(c.target) - Vec3::from(c.position);
    if dir.length() < 1e-6 {
        return Err(invalid(format!(
            "target {:?} must differ from position {:?}",
            c.target, c.position
        )));
    }
    let up = Vec3::from(c.up);
    if up.length() < 1e-6 || dir.normalize().cross(up.normalize()).length() < 1e-4 {
        return Err(invalid(format!(
            "up {:?} is zero or parallel to the view direction",
            c.up
        )));
    }
    in_range("camera.fov_y_deg", c.fov_y_deg, 1.0, 170.0)?;
    for (what, v) in [("camera.width", c.width), ("camera.height", c.height)] {
        if !(1..=16384).contains(&v) {
            return Err(RenderError::OutOfRange {
                what,
                value: v as f32,
                range: "1..=16384".into(),
            });
        }
    }
    Ok(())
}

/// At most [`MAX_LIGHTS`], each finite, with non-negative radiance and a direction.
pub(crate) fn check_lights(lights: &[Light]) -> Result<(), RenderError> {
    if lights.len() > MAX_LIGHTS {
        return Err(RenderError::TooManyLights {
            count: lights.len(),
            max: MAX_LIGHTS,
        });
    }
    for (i, light) in lights.iter().enumerate() {
        let (place, radiance) = match light {
            Light::Point {
                position,
                intensity,
            } => (("position", *position), ("intensity", *intensity)),
            Light::Directional {
                direction,
                irradiance,
            } => (("direction", *direction), ("irradiance", *irradiance)),
        };
        for (key, v) in [place, radiance] {
            finite3(&format!("lights[{i}].{}", key), v)?;
        }
        let bad = |reason: String| RenderError::InvalidLight { index: i, reason };
        if radiance.1.iter().any(|&c| c < 0.0) {
            return Err(bad(format!("{} {:?} is negative", radiance.0, radiance.1)));
        }
        if matches!(light, Light::Directional { .. }) && Vec3::from(place.1).length() < 1e-9 {
            return Err(bad("direction is zero".into()));
        }
    }
    Ok(())
}

/// rho_s, roughness and mix in the ranges a scene file allows (NaN is out of every range).
pub(crate) fn check_scalars(s: &MaterialScalars) -> Result<(), RenderError> {
    in_range("rho_s", s.rho_s, 0.0, 1.0)?;
    in_range("roughness", s.roughness, 0.01, 1.0)?;
    in_range("mix", s.mix, 0.0, 1.0)
}

/// New vertices for the same topology: one position and one normal (and tangent, when given) per
/// vertex, all finite.
pub(crate) fn check_vertices(
    positions: &[[f32; 3]],
    normals: &[[f32; 3]],
    tangents: Option<&[[f32; 4]]>,
    expected: usize,
) -> Result<(), RenderError> {
    if positions.len() != expected || normals.len() != expected {
        return Err(RenderError::VertexCount {
            positions: positions.len(),
            normals: normals.len(),
            expected,
        });
    }
    for (name, values) in [("positions", positions), ("normals", normals)] {
        if let Some(i) = values.iter().position(|v| !v.iter().all(|c| c.is_finite())) {
            return Err(not_finite(format!("{name}[{i}] = {:?}", values[i])));
        }
    }
    if let Some(tangents) = tangents {
        if tangents.len() != expected {
            return Err(RenderError::VertexCount {
                positions: positions.len(),
                normals: tangents.len(),
                expected,
            });
        }
        if let Some(i) = tangents
            .iter()
            .position(|v| !v.iter().all(|c| c.is_finite()))
        {
            return Err(not_finite(format!("tangents[{i}] = {:?}", tangents[i])));
        }
    }
    Ok(())
}

/// The environment radiance as SH at intensity 1 (`intensity` applies on top).
fn environment_unit_sh(source: &EnvironmentSource) -> Result<Sh9, RenderError> {
    Ok(match source {
        EnvironmentSource::Constant(c) => sh9_constant(*c),
        EnvironmentSource::Map(path) => sh9_from_exr(path, 1.0)?,
        EnvironmentSource::Texels(t) => {
            sh9_from_equirect(t.width(), t.height(), &t.to_rgba_f32(), 1.0)
        }
    })
}

impl FrameState {
    /// The state a scene describes, with `mesh` as the current vertices.
    pub fn new(
        scene: &Scene,
        material: ResolvedMaterial,
        mesh: Mesh,
    ) -> Result<FrameState, RenderError> {
        let environment_unit_sh = environment_unit_sh(&scene.environment.source)?;
        let mut state = FrameState {
            scene: scene.clone(),
            material,
            bounds: mesh.bounds(),
            mean_texels_per_mm: 0.0,
            max_texels_per_mm: 0.0,
            mesh,
            mesh_generation: 0,
            environment_unit_sh,
            environment_sh: [[0.0; 3]; 9],
        };
        state.mesh_changed();
        state.set_environment_intensity(scene.environment.intensity);
        Ok(state)
    }

    /// Texel density of the irradiance texture averaged over the mesh (used when stretch is off).
    pub fn mean_texels_per_mm(&self) -> f32 {
        self.mean_texels_per_mm
    }

    /// The most irradiance texels per mm along U or V of any triangle: no texel of the stretch
    /// map, blurred or not, holds more.
    pub fn max_texels_per_mm(&self) -> f32 {
        self.max_texels_per_mm
    }

    /// Scale the environment (checked by the caller: finite, >= 0).
    pub fn set_environment_intensity(&mut self, k: f32) {
        self.scene.environment.intensity = k;
        self.environment_sh = match &self.scene.environment.source {
            // As a scene file is read: the constant radiance scaled, then projected.
            EnvironmentSource::Constant(c) => sh9_constant(c.map(|v| v * k)),
            EnvironmentSource::Map(_) | EnvironmentSource::Texels(_) => {
                self.environment_unit_sh.map(|c| c.map(|v| v * k))
            }
        };
    }

    /// A new environment (intensity checked by the caller); a map is projected on the CPU.
    pub fn set_environment(&mut self, environment: &Environment) -> Result<(), RenderError> {
        self.environment_unit_sh = environment_unit_sh(&environment.source)?;
        self.scene.environment = environment.clone();
        self.set_environment_intensity(environment.intensity);
        Ok(())
    }

    /// Replace the whole mesh (same topology): an animation frame.
    pub fn set_mesh(&mut self, mesh: Mesh) {
        self.mesh = mesh;
        self.mesh_changed();
    }

    /// New positions and normals (checked by [`check_vertices`]); tangents as given, or
    /// recomputed from the UVs.
    pub fn set_vertices(
        &mut self,
        positions: &[[f32; 3]],
        normals: &[[f32; 3]],
        tangents: Option<&[[f32; 4]]>,
    ) {
        self.mesh.positions.copy_from_slice(positions);
        self.mesh.normals.copy_from_slice(normals);
        match tangents {
            Some(t) => self.mesh.tangents.copy_from_slice(t),
            None => self.mesh.compute_tangents(),
        }
        self.mesh_changed();
    }

    fn mesh_changed(&mut self) {
        self.mesh_generation += 1;
        self.bounds = self.mesh.bounds();
        let size = self.scene.render.irradiance_size;
        self.mean_texels_per_mm = mean_texels_per_mm(&self.mesh, size);
        self.max_texels_per_mm = max_texels_per_mm(&self.mesh, size);
    }

    /// The distances from light `index` (as a TSM stores them, `light_distance` in `frame.glsl`)
    /// of the near and the far side of the mesh's bounding box (at least 1e-3 mm apart); (0, 1)
    /// without that light. The shadow map stores its distances over this range.
    pub fn light_depth_range(&self, index: usize) -> (f32, f32) {
        let (lo, hi) = (Vec3::from(self.bounds.min), Vec3::from(self.bounds.max));
        let (near, far) = match self.scene.lights.get(index) {
            Some(Light::Point { position, .. }) => {
                let p = Vec3::from(*position);
                // The box's nearest point, and its farthest corner.
                let farthest = Vec3::select(p.cmpgt(0.5 * (lo + hi)), lo, hi);
                (p.distance(p.clamp(lo, hi)), p.distance(farthest))
            }
            Some(Light::Directional { direction, .. }) => {
                let travel = Vec3::from(*direction).normalize();
                let half = 0.5 * (hi - lo).dot(travel.abs());
                let centre = (0.5 * (lo + hi)).dot(travel);
                (centre - half, centre + half)
            }
            None => return (0.0, 1.0),
        };
        (near, far.max(near + 1e-3))
    }

    /// The frame's uniform block (`frame.glsl`) for a target of `extent` (its aspect ratio
    /// replaces the camera's).
    pub fn uniforms(&self, extent: vk::Extent2D) -> FrameUniforms {
        let scene = &self.scene;
        let centre = Vec3::from(self.bounds.center());
        let radius = self.bounds.radius().max(1e-3);
        let cam = Camera {
            width: extent.width,
            height: extent.height,
            ..scene.camera.clone()
        };
        let dist = (Vec3::from(cam.position) - centre).length();
        let near = (dist - radius * 1.05).max(dist * 1e-3).max(0.1);
        let far = dist + radius * 1.05;
        let view_proj = cam.proj(near, far) * cam.view();

        let mut u = FrameUniforms {
            view_proj: view_proj.to_cols_array_2d(),
            camera_pos: [cam.position[0], cam.position[1], cam.position[2], 1.0],
            ..Default::default()
        };
        let mean = self.environment_sh[0].map(|c| c * 0.282_094_8); // L_00 Y_00
        let m = &self.material;
        u.environment = [mean[0], mean[1], mean[2], m.exit_lobe_albedo()];
        for (slot, c) in u.environment_sh.iter_mut().zip(&self.environment_sh) {
            *slot = [c[0], c[1], c[2], 0.0];
        }
        u.material = [m.rho_s, m.roughness, m.mix, SKIN_F0];
        let r = &scene.render;
        let on = |b: bool| if b { 1.0 } else { 0.0 };
        u.flags = [on(r.tsm), on(r.stretch), on(r.specular), on(r.seams)];
        u.counts = [
            scene.lights.len() as f32,
            m.gaussians.len() as f32,
            r.irradiance_size as f32,
            self.mean_texels_per_mm,
        ];
        for (slot, (v, w)) in u.gaussians.iter_mut().zip(&m.gaussians) {
            *slot = [*v, w[0], w[1], w[2]];
        }
        for (i, (slot, light)) in u.lights.iter_mut().zip(&scene.lights).enumerate() {
            let (near, far) = self.light_depth_range(i);
            *slot = LightUniform {
                depth_range: [near, far - near, 0.0, 0.0],
                ..light_uniform(light, centre, radius, r.shadow_size)
            };
        }
        u
    }
}

/// A light's uniforms and its shadow camera, framing the mesh's bounding sphere.
fn light_uniform(light: &Light, centre: Vec3, radius: f32, shadow_size: u32) -> LightUniform {
    let pick_up = |dir: Vec3| {
        if dir.normalize().y.abs() > 0.99 {
            Vec3::Z
        } else {
            Vec3::Y
        }
    };
    let (position_kind, radiance, view_proj, texel_mm) = match light {
        Light::Point {
            position,
            intensity,
        } => {
            let p = Vec3::from(*position);
            let d = (p - centre).length().max(radius * 1.01);
            let half_angle = (radius / d).clamp(1e-3, 0.99).asin() * 1.05;
            let view = Mat4::look_at_rh(p, centre, pick_up(centre - p));
            let proj = Mat4::perspective_rh(
                2.0 * half_angle,
                1.0,
                (d - radius * 1.05).max(d * 1e-3),
                d + radius * 1.05,
            );
            let texel_mm = 2.0 * d * half_angle.tan() / shadow_size as f32;
            ([p.x, p.y, p.z, 0.0], *intensity, proj * view, texel_mm)
        }
        Light::Directional {
            direction,
            irradiance,
        } => {
            let travel = Vec3::from(*direction).normalize();
            let to_light = -travel;
            let eye = centre + to_light * (2.0 * radius);
            let view = Mat4::look_at_rh(eye, centre, pick_up(travel));
            let r = radius * 1.05;
            let proj = Mat4::orthographic_rh(-r, r, -r, r, 0.0, 4.0 * radius);
            (
                [to_light.x, to_light.y, to_light.z, 1.0],
                *irradiance,
                proj * view,
                2.0 * r / shadow_size as f32,
            )
        }
    };
    LightUniform {
        position_kind,
        radiance: [radiance[0], radiance[1], radiance[2], 0.0],
        view_proj: view_proj.to_cols_array_2d(),
        // Bias: a couple of shadow-map texels plus a fixed 0.25 mm against acne on curved skin; the
        // shader also offsets the lookup along the normal by 1.5 texels (w) and adds w tan(theta)
        // (lighting.glsl, shadow_factor).
        shadow: [
            2.0 * texel_mm + 0.25,
            1.0,
            1.0 / shadow_size as f32,
            texel_mm,
        ],
        depth_range: [0.0, 1.0, 0.0, 0.0],
    }
}

/// Irradiance texels per mm of surface, averaged: size * sqrt(UV area / surface area).
fn mean_texels_per_mm(mesh: &Mesh, size: u32) -> f32 {
    let uv_area: f64 = mesh
        .indices
        .chunks_exact(3)
        .map(|t| {
            let [a, b, c] =
                [0, 1, 2].map(|k| glam::DVec2::from(mesh.uvs[t[k] as usize].map(f64::from)));
            0.5 * (b - a).perp_dot(c - a).abs()
        })
        .sum();
    let area = mesh.surface_area().max(1e-12);
    (size as f64 * (uv_area / area).sqrt()) as f32
}

/// The most irradiance texels per mm along U or V over the mesh's triangles with a UV area. A
/// triangle's position is affine in (u, v), P = P_a + J (uv - uv_a) with J = [e1 e2] [d1 d2]^-1
/// (e: its world edges, d: its UV edges), so the stretch map's texels per mm there are
/// size / |J column|: what `irradiance.frag` takes from the derivatives of the world position.
fn max_texels_per_mm(mesh: &Mesh, size: u32) -> f32 {
    let mut most = 0.0f64;
    for t in mesh.indices.chunks_exact(3) {
        let p = [0, 1, 2].map(|k| glam::DVec3::from(mesh.positions[t[k] as usize].map(f64::from)));
        let uv = [0, 1, 2].map(|k| glam::DVec2::from(mesh.uvs[t[k] as usize].map(f64::from)));
        let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
        let (d1, d2) = (uv[1] - uv[0], uv[2] - uv[0]);
        let det = d1.perp_dot(d2);
        if det.abs() < 1e-18 {
            continue; // no UV area: the triangle covers no texel
        }
        // [d1 d2]^-1 = [d2.y -d2.x; -d1.y d1.x] / det.
        let du = (e1 * d2.y - e2 * d1.y) / det;
        let dv = (e2 * d1.x - e1 * d2.x) / det;
        for d in [du, dv] {
            most = most.max(size as f64 / d.length().max(1e-12));
        }
    }
    most as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 100 x 50 mm plane with u = 0.5 + x / 100 mm and v = 0.5 + 2 y / 50 mm: one UV unit is 100
    /// mm along U and 25 mm along V, so at 1000 texels 10 and 40 texels per mm; the mean over the
    /// area is their geometric mean, 1000 sqrt(UV area 2 / 5000 mm²) = 20.
    #[test]
    fn texel_density_of_a_stretched_plane() {
        let mesh = Mesh::plane([100.0, 50.0], [1.0, 2.0], 4).unwrap();
        let close = |a: f32, b: f32| (a - b).abs() < 1e-3 * b;
        assert!(close(max_texels_per_mm(&mesh, 1000), 40.0));
        assert!(close(mean_texels_per_mm(&mesh, 1000), 20.0));
    }
}
