//! Scene files (TOML). Lengths in mm; every key is checked, and errors name the file, the section and
//! the key, e.g. `scene.toml: [render] irradiance_size = 100000 is out of range 16..=8192`. Paths
//! are relative to the scene file and must exist when the scene is loaded.
//!
//! ```toml
//! [camera]                 # position, target, up (mm), fov_y_deg, width, height (px)
//! position = [0, 0, 500]
//! target = [0, 0, 0]
//! [[light]]                # kind = "point": position (mm), intensity (W/sr, linear RGB)
//! kind = "point"           # kind = "directional": direction (of travel), irradiance (RGB at normal incidence)
//! position = [0, 0, 500]
//! intensity = [250000, 250000, 250000]   # W/sr with mm: E = I / d^2 = 1 at d = 500 mm
//! [environment]            # constant = [r, g, b] or map = "env.exr"; intensity (scale)
//! constant = [0.0, 0.0, 0.0]
//! [mesh]                   # obj = "x.obj" + scale (file units to mm), or primitive = "sphere" (radius),
//! primitive = "head"       # "plane" (size, uv_scale), "slab" (size, thickness), "head"; segments
//! [material]               # preset | sigma_a + sigma_s_prime + eta | gaussians = [[v, r, g, b], ...]
//! preset = "deon-skin"     # gaussian_count (2..=8), albedo | albedo_map | albedo_procedural,
//!                          # normal_map, specular_map, rho_s, roughness, mix
//! [render]                 # method = "texture" | "reference"; irradiance_size, shadow_size
//!                          # (16..=8192), tsm, stretch, seams, specular
//! [animation]              # optional: kind = "stretch" | "bend", amplitude, frames
//! ```

use std::f32::consts::TAU;
use std::path::{Path, PathBuf};

use glam::{Mat4, Vec3};
use serde::Deserialize;

use crate::material::{self, AlbedoSource, MaterialDesc, ProfileSource};
use crate::mesh::{Deformation, Mesh, MeshError};

/// The default scene, embedded: the procedural head, procedural albedo, two lights. Needs no files.
pub const DEFAULT_SCENE_TOML: &str = include_str!("../../../assets/default-scene.toml");

/// Errors while reading or validating a scene. Every message names the file and, where one is at
/// fault, the section and key.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("{}: cannot read the scene file: {source}", path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}: {message}")]
    Parse { file: String, message: String },
    #[error("{file}: [{section}] {key} {message}")]
    Invalid {
        file: String,
        section: &'static str,
        key: String,
        message: String,
    },
    #[error("{file}: [{section}] {key} = \"{value}\": file {} does not exist", path.display())]
    MissingFile {
        file: String,
        section: &'static str,
        key: &'static str,
        value: String,
        path: PathBuf,
    },
    #[error("{file}: [mesh]: {source}")]
    Mesh {
        file: String,
        #[source]
        source: MeshError,
    },
}

/// A perspective camera.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Camera {
    pub position: [f32; 3],
    pub target: [f32; 3],
    #[serde(default = "default_up")]
    pub up: [f32; 3],
    #[serde(default = "default_fov")]
    pub fov_y_deg: f32,
    #[serde(default = "default_px")]
    pub width: u32,
    #[serde(default = "default_px")]
    pub height: u32,
}

fn default_up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}
fn default_fov() -> f32 {
    30.0
}
fn default_px() -> u32 {
    512
}

impl Camera {
    /// World-to-view matrix (right-handed, looking down -z).
    pub fn view(&self) -> Mat4 {
        Mat4::look_at_rh(self.position.into(), self.target.into(), self.up.into())
    }

    /// Vulkan projection: depth 0..1 (near..far) and clip y pointing down, so the image's top row
    /// shows +up. Multiply as `proj * view * world`.
    pub fn proj(&self, near: f32, far: f32) -> Mat4 {
        let aspect = self.width as f32 / self.height as f32;
        let mut p = Mat4::perspective_rh(self.fov_y_deg.to_radians(), aspect, near, far);
        p.y_axis.y = -p.y_axis.y;
        p
    }
}

/// A light. Point: `intensity` in W/sr (linear RGB) at `position` mm, so E = I cos / d^2 with d in mm.
/// Directional: travels along `direction`; `irradiance` is E at normal incidence.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum Light {
    Point {
        position: [f32; 3],
        intensity: [f32; 3],
    },
    Directional {
        direction: [f32; 3],
        irradiance: [f32; 3],
    },
}

/// Where the environment light comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum EnvironmentSource {
    /// Uniform radiance (linear RGB).
    Constant([f32; 3]),
    /// A latitude-longitude EXR map.
    Map(PathBuf),
}

/// Environment lighting: `source` scaled by `intensity`.
#[derive(Debug, Clone, PartialEq)]
pub struct Environment {
    pub source: EnvironmentSource,
    pub intensity: f32,
}

/// The geometry to render.
#[derive(Debug, Clone, PartialEq)]
pub enum MeshSource {
    Obj {
        path: PathBuf,
        scale: f32,
    },
    Sphere {
        radius: f32,
        segments: u32,
    },
    Plane {
        size: [f32; 2],
        uv_scale: [f32; 2],
        segments: u32,
    },
    Slab {
        size: [f32; 2],
        thickness: f32,
        segments: u32,
    },
    Head,
}

impl MeshSource {
    /// Builds or loads the mesh.
    pub fn build(&self) -> Result<Mesh, MeshError> {
        match self {
            MeshSource::Obj { path, scale } => Mesh::load_obj(path, *scale),
            MeshSource::Sphere { radius, segments } => {
                Mesh::sphere(*radius, *segments, (*segments / 2).max(2))
            }
            MeshSource::Plane {
                size,
                uv_scale,
                segments,
            } => Mesh::plane(*size, *uv_scale, *segments),
            MeshSource::Slab {
                size,
                thickness,
                segments,
            } => Mesh::slab(*size, *thickness, *segments),
            MeshSource::Head => Ok(Mesh::procedural_head()),
        }
    }
}

/// How a frame is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RenderMethod {
    /// Texture-space diffusion on the GPU (the paper's method).
    #[default]
    Texture,
    /// The brute-force CPU reference of the `skin-reference` crate (the surface integral of the
    /// exact profile); the GPU renderer does not render it, `skin render` dispatches to that crate.
    Reference,
}

/// Pass switches and texture sizes.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RenderSettings {
    /// `method = "texture"` (default) or `"reference"`.
    pub method: RenderMethod,
    /// Irradiance (and blur chain) texture size, texels per side.
    pub irradiance_size: u32,
    /// Shadow / translucent shadow map size, texels per side.
    pub shadow_size: u32,
    /// Translucent shadow maps (transmission through thin regions).
    pub tsm: bool,
    /// Stretch-corrected blurs.
    pub stretch: bool,
    /// Coverage-aware blurs at UV seams and empty texture space.
    pub seams: bool,
    /// The specular term (and its energy-conservation factors).
    pub specular: bool,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            method: RenderMethod::Texture,
            irradiance_size: 1024,
            shadow_size: 1024,
            tsm: true,
            stretch: true,
            seams: true,
            specular: true,
        }
    }
}

/// A deforming mesh: frame f uses `deformation` at `t = (1 - cos(2 pi f / frames)) / 2`.
#[derive(Debug, Clone, PartialEq)]
pub struct Animation {
    pub deformation: Deformation,
    pub frames: u32,
}

impl Animation {
    /// Deformation parameter for a frame: 0 at frame 0, 1 at frame `frames / 2`.
    pub fn t(&self, frame: u32) -> f32 {
        let phase = (frame % self.frames) as f32 / self.frames as f32;
        0.5 - 0.5 * (std::f32::consts::TAU * phase).cos()
    }
}

/// A validated scene. Paths inside are absolute or relative to the current directory (already
/// joined with the scene file's folder).
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    pub camera: Camera,
    pub lights: Vec<Light>,
    pub environment: Environment,
    pub mesh: MeshSource,
    pub material: MaterialDesc,
    pub render: RenderSettings,
    pub animation: Option<Animation>,
    /// The name used in error messages (the file name as given).
    pub label: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    camera: Camera,
    #[serde(default)]
    light: Vec<Light>,
    #[serde(default)]
    environment: RawEnvironment,
    mesh: RawMesh,
    #[serde(default)]
    material: RawMaterial,
    #[serde(default)]
    render: RenderSettings,
    animation: Option<RawAnimation>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawEnvironment {
    constant: Option<[f32; 3]>,
    map: Option<String>,
    intensity: Option<f32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMesh {
    obj: Option<String>,
    scale: Option<f32>,
    primitive: Option<String>,
    radius: Option<f32>,
    size: Option<[f32; 2]>,
    uv_scale: Option<[f32; 2]>,
    thickness: Option<f32>,
    segments: Option<u32>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawMaterial {
    preset: Option<String>,
    sigma_a: Option<[f32; 3]>,
    sigma_s_prime: Option<[f32; 3]>,
    eta: Option<f32>,
    gaussians: Option<Vec<[f32; 4]>>,
    gaussian_count: Option<u32>,
    albedo: Option<[f32; 3]>,
    albedo_map: Option<String>,
    albedo_procedural: Option<bool>,
    normal_map: Option<String>,
    specular_map: Option<String>,
    rho_s: Option<f32>,
    roughness: Option<f32>,
    mix: Option<f32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAnimation {
    kind: String,
    amplitude: f32,
    frames: Option<u32>,
}

/// Validation context: the file label and the folder paths are relative to.
struct Check<'a> {
    file: &'a str,
    base: &'a Path,
}

impl Check<'_> {
    fn invalid(&self, section: &'static str, key: &str, message: String) -> SceneError {
        SceneError::Invalid {
            file: self.file.to_string(),
            section,
            key: key.to_string(),
            message,
        }
    }

    fn finite(&self, section: &'static str, key: &str, v: &[f32]) -> Result<(), SceneError> {
        if v.iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err(self.invalid(section, key, format!("= {v:?} must be finite")))
        }
    }

    fn non_negative(&self, section: &'static str, key: &str, v: &[f32]) -> Result<(), SceneError> {
        self.finite(section, key, v)?;
        if v.iter().all(|x| *x >= 0.0) {
            Ok(())
        } else {
            Err(self.invalid(section, key, format!("= {v:?} must be >= 0")))
        }
    }

    fn positive(&self, section: &'static str, key: &str, v: &[f32]) -> Result<(), SceneError> {
        self.finite(section, key, v)?;
        if v.iter().all(|x| *x > 0.0) {
            Ok(())
        } else {
            Err(self.invalid(section, key, format!("= {v:?} must be > 0")))
        }
    }

    fn range_f(
        &self,
        section: &'static str,
        key: &str,
        v: f32,
        lo: f32,
        hi: f32,
    ) -> Result<(), SceneError> {
        if v.is_finite() && v >= lo && v <= hi {
            Ok(())
        } else {
            Err(self.invalid(section, key, format!("= {v} is out of range {lo}..={hi}")))
        }
    }

    fn range_u(
        &self,
        section: &'static str,
        key: &str,
        v: u32,
        lo: u32,
        hi: u32,
    ) -> Result<(), SceneError> {
        if (lo..=hi).contains(&v) {
            Ok(())
        } else {
            Err(self.invalid(section, key, format!("= {v} is out of range {lo}..={hi}")))
        }
    }

    fn nonzero(&self, section: &'static str, key: &str, v: [f32; 3]) -> Result<(), SceneError> {
        self.finite(section, key, &v)?;
        if Vec3::from(v).length() > 1e-12 {
            Ok(())
        } else {
            Err(self.invalid(section, key, format!("= {v:?} must not be the zero vector")))
        }
    }

    /// Joins `value` to the scene folder and checks that the file exists.
    fn file(
        &self,
        section: &'static str,
        key: &'static str,
        value: &str,
    ) -> Result<PathBuf, SceneError> {
        let path = self.base.join(value);
        if path.is_file() {
            Ok(path)
        } else {
            Err(SceneError::MissingFile {
                file: self.file.to_string(),
                section,
                key,
                value: value.to_string(),
                path,
            })
        }
    }

    /// Rejects keys that the chosen variant does not use.
    fn unused(
        &self,
        section: &'static str,
        what: &str,
        keys: &[(&str, bool)],
    ) -> Result<(), SceneError> {
        match keys.iter().find(|(_, present)| *present) {
            Some((key, _)) => Err(self.invalid(section, key, format!("is not used by {what}"))),
            None => Ok(()),
        }
    }
}

impl Scene {
    /// Reads and validates a scene file; relative paths inside are relative to its folder.
    pub fn load(path: impl AsRef<Path>) -> Result<Scene, SceneError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let base = path.parent().unwrap_or(Path::new("."));
        Scene::from_toml_str(&text, base, &path.display().to_string())
    }

    /// Parses and validates scene TOML. `base_dir` resolves relative paths; `file_label` names the
    /// scene in error messages.
    pub fn from_toml_str(
        text: &str,
        base_dir: &Path,
        file_label: &str,
    ) -> Result<Scene, SceneError> {
        let raw: RawScene = toml::from_str(text).map_err(|e| SceneError::Parse {
            file: file_label.to_string(),
            message: e.to_string().trim_end().to_string(),
        })?;
        let ck = Check {
            file: file_label,
            base: base_dir,
        };
        let scene = Scene {
            camera: validate_camera(&ck, raw.camera)?,
            lights: validate_lights(&ck, raw.light)?,
            environment: validate_environment(&ck, raw.environment)?,
            mesh: validate_mesh(&ck, raw.mesh)?,
            material: validate_material(&ck, raw.material)?,
            render: validate_render(&ck, raw.render)?,
            animation: raw
                .animation
                .map(|a| validate_animation(&ck, a))
                .transpose()?,
            label: file_label.to_string(),
        };
        Ok(scene)
    }

    /// The embedded default scene (`assets/default-scene.toml`): the procedural head with a thin
    /// ear flap, procedural skin albedo, a key light and a back light behind the ear, so the blurs,
    /// stretch correction, translucent shadow maps and specular all visibly matter.
    pub fn default_scene() -> Scene {
        Scene::from_toml_str(DEFAULT_SCENE_TOML, Path::new("."), "default-scene.toml")
            .expect("the embedded default scene is valid (checked by the tests)")
    }

    /// The Lee Perry-Smith head scan in `dir` (e.g. `shared/assets/lpshead`): `head.obj` scaled by
    /// 1000 to mm, `Map-COL.jpg` albedo (sRGB), `Infinite-Level_02_Tangent_SmoothUV.jpg` normal map
    /// (linear, OpenGL +Y), `Map-SPEC.jpg` specular; d'Eon's skin Gaussians; the camera frames the
    /// face (which looks toward +z, +y up); key light front-left, back light behind the right ear.
    pub fn head_scan(dir: impl AsRef<Path>) -> Result<Scene, SceneError> {
        let dir = dir.as_ref();
        let text = r#"
            [camera]
            position = [160.0, 10.0, 560.0]
            target = [0.0, -10.0, 0.0]
            fov_y_deg = 30.0
            width = 512
            height = 512

            [[light]]
            kind = "point"
            position = [-350.0, 250.0, 450.0]
            intensity = [300000.0, 290000.0, 280000.0]

            [[light]]
            kind = "point"
            position = [250.0, 60.0, -450.0]
            intensity = [250000.0, 250000.0, 250000.0]

            [environment]
            constant = [0.02, 0.02, 0.025]

            [mesh]
            obj = "head.obj"
            scale = 1000.0

            [material]
            preset = "deon-skin"
            albedo_map = "Map-COL.jpg"
            normal_map = "Infinite-Level_02_Tangent_SmoothUV.jpg"
            specular_map = "Map-SPEC.jpg"
            rho_s = 0.18
            roughness = 0.3
            mix = 0.5
        "#;
        let label = dir.join("(head_scan)").display().to_string();
        Scene::from_toml_str(text, dir, &label)
    }

    /// The mesh for an animation frame: the base mesh deformed by `[animation]`, or the base mesh
    /// itself when there is no animation.
    pub fn mesh_for_frame(&self, base: &Mesh, frame: u32) -> Result<Mesh, MeshError> {
        match &self.animation {
            Some(a) => base.deformed(&a.deformation, a.t(frame)),
            None => Ok(base.clone()),
        }
    }

    /// Resolves the material (Gaussians, rd, maps); see [`material::resolve`].
    pub fn resolve_material(&self) -> Result<material::ResolvedMaterial, material::MaterialError> {
        material::resolve(&self.material)
    }
}

fn validate_camera(ck: &Check, c: Camera) -> Result<Camera, SceneError> {
    const S: &str = "camera";
    ck.finite(S, "position", &c.position)?;
    ck.finite(S, "target", &c.target)?;
    ck.nonzero(S, "up", c.up)?;
    let dir = Vec3::from(c.target) - Vec3::from(c.position);
    if dir.length() < 1e-6 {
        return Err(ck.invalid(S, "target", "must differ from position".into()));
    }
    if dir.normalize().cross(Vec3::from(c.up).normalize()).length() < 1e-4 {
        return Err(ck.invalid(
            S,
            "up",
            format!("= {:?} is parallel to the view direction", c.up),
        ));
    }
    ck.range_f(S, "fov_y_deg", c.fov_y_deg, 1.0, 170.0)?;
    ck.range_u(S, "width", c.width, 1, 16384)?;
    ck.range_u(S, "height", c.height, 1, 16384)?;
    Ok(c)
}

fn validate_lights(ck: &Check, lights: Vec<Light>) -> Result<Vec<Light>, SceneError> {
    const S: &str = "light";
    for (i, l) in lights.iter().enumerate() {
        match l {
            Light::Point {
                position,
                intensity,
            } => {
                ck.finite(S, &format!("#{} position", i + 1), position)?;
                ck.non_negative(S, &format!("#{} intensity", i + 1), intensity)?;
            }
            Light::Directional {
                direction,
                irradiance,
            } => {
                ck.nonzero(S, &format!("#{} direction", i + 1), *direction)?;
                ck.non_negative(S, &format!("#{} irradiance", i + 1), irradiance)?;
            }
        }
    }
    Ok(lights)
}

fn validate_environment(ck: &Check, e: RawEnvironment) -> Result<Environment, SceneError> {
    const S: &str = "environment";
    let intensity = e.intensity.unwrap_or(1.0);
    ck.non_negative(S, "intensity", &[intensity])?;
    let source = match (e.constant, e.map) {
        (Some(_), Some(_)) => {
            return Err(ck.invalid(S, "map", "cannot be combined with constant".into()))
        }
        (Some(c), None) => {
            ck.non_negative(S, "constant", &c)?;
            EnvironmentSource::Constant(c)
        }
        (None, Some(m)) => EnvironmentSource::Map(ck.file(S, "map", &m)?),
        (None, None) => EnvironmentSource::Constant([0.0; 3]),
    };
    Ok(Environment { source, intensity })
}

fn validate_mesh(ck: &Check, m: RawMesh) -> Result<MeshSource, SceneError> {
    const S: &str = "mesh";
    if let Some(seg) = m.segments {
        ck.range_u(S, "segments", seg, 1, 1024)?;
    }
    match (&m.obj, &m.primitive) {
        (Some(_), Some(_)) => Err(ck.invalid(S, "primitive", "cannot be combined with obj".into())),
        (None, None) => Err(ck.invalid(S, "obj", "or primitive is required".into())),
        (Some(obj), None) => {
            ck.unused(
                S,
                "obj",
                &[
                    ("radius", m.radius.is_some()),
                    ("size", m.size.is_some()),
                    ("uv_scale", m.uv_scale.is_some()),
                    ("thickness", m.thickness.is_some()),
                    ("segments", m.segments.is_some()),
                ],
            )?;
            let scale = m.scale.unwrap_or(1.0);
            ck.positive(S, "scale", &[scale])?;
            Ok(MeshSource::Obj {
                path: ck.file(S, "obj", obj)?,
                scale,
            })
        }
        (None, Some(p)) => {
            ck.unused(S, "primitive", &[("scale", m.scale.is_some())])?;
            let what = format!("primitive = \"{p}\"");
            match p.as_str() {
                "sphere" => {
                    ck.unused(
                        S,
                        &what,
                        &[
                            ("size", m.size.is_some()),
                            ("uv_scale", m.uv_scale.is_some()),
                            ("thickness", m.thickness.is_some()),
                        ],
                    )?;
                    let radius = m.radius.unwrap_or(50.0);
                    ck.positive(S, "radius", &[radius])?;
                    Ok(MeshSource::Sphere {
                        radius,
                        segments: m.segments.unwrap_or(96).max(3),
                    })
                }
                "plane" => {
                    ck.unused(
                        S,
                        &what,
                        &[
                            ("radius", m.radius.is_some()),
                            ("thickness", m.thickness.is_some()),
                        ],
                    )?;
                    let size = m.size.unwrap_or([100.0, 100.0]);
                    let uv_scale = m.uv_scale.unwrap_or([1.0, 1.0]);
                    ck.positive(S, "size", &size)?;
                    ck.positive(S, "uv_scale", &uv_scale)?;
                    Ok(MeshSource::Plane {
                        size,
                        uv_scale,
                        segments: m.segments.unwrap_or(32),
                    })
                }
                "slab" => {
                    ck.unused(
                        S,
                        &what,
                        &[
                            ("radius", m.radius.is_some()),
                            ("uv_scale", m.uv_scale.is_some()),
                        ],
                    )?;
                    let size = m.size.unwrap_or([100.0, 100.0]);
                    let thickness = m.thickness.unwrap_or(3.0);
                    ck.positive(S, "size", &size)?;
                    ck.positive(S, "thickness", &[thickness])?;
                    Ok(MeshSource::Slab {
                        size,
                        thickness,
                        segments: m.segments.unwrap_or(32),
                    })
                }
                "head" => {
                    ck.unused(
                        S,
                        &what,
                        &[
                            ("radius", m.radius.is_some()),
                            ("size", m.size.is_some()),
                            ("uv_scale", m.uv_scale.is_some()),
                            ("thickness", m.thickness.is_some()),
                            ("segments", m.segments.is_some()),
                        ],
                    )?;
                    Ok(MeshSource::Head)
                }
                other => Err(ck.invalid(
                    S,
                    "primitive",
                    format!(
                        "= \"{other}\" is not one of \"sphere\", \"plane\", \"slab\", \"head\""
                    ),
                )),
            }
        }
    }
}

fn validate_material(ck: &Check, m: RawMaterial) -> Result<MaterialDesc, SceneError> {
    const S: &str = "material";
    let physical = m.sigma_a.is_some() || m.sigma_s_prime.is_some() || m.eta.is_some();
    let sources = [
        ("preset", m.preset.is_some()),
        ("sigma_a", physical),
        ("gaussians", m.gaussians.is_some()),
    ];
    if sources.iter().filter(|(_, p)| *p).count() > 1 {
        return Err(ck.invalid(
            S,
            "preset",
            "/ sigma_a, sigma_s_prime, eta / gaussians: give only one of these".into(),
        ));
    }
    if let Some(n) = m.gaussian_count {
        ck.range_u(S, "gaussian_count", n, 2, 8)?;
        let fitted = physical || m.preset.as_deref().is_some_and(|p| p != "deon-skin");
        if !fitted {
            return Err(ck.invalid(
                S,
                "gaussian_count",
                "only applies to fitted profiles (a profile preset or sigma_a, sigma_s_prime, eta)"
                    .into(),
            ));
        }
    }
    let count = m.gaussian_count.unwrap_or(6) as usize;
    let profile = if let Some(name) = m.preset {
        if name == "deon-skin" {
            ProfileSource::DeonSkin
        } else if material::is_known_preset(&name) {
            ProfileSource::Preset {
                name,
                gaussian_count: count,
            }
        } else {
            return Err(ck.invalid(
                S,
                "preset",
                format!(
                    "= \"{name}\" is not a known preset (known: {})",
                    material::preset_names().join(", ")
                ),
            ));
        }
    } else if physical {
        let (Some(sigma_a), Some(sigma_s_prime)) = (m.sigma_a, m.sigma_s_prime) else {
            let key = if m.sigma_a.is_none() {
                "sigma_a"
            } else {
                "sigma_s_prime"
            };
            return Err(ck.invalid(
                S,
                key,
                "is required with sigma_a / sigma_s_prime / eta".into(),
            ));
        };
        ck.non_negative(S, "sigma_a", &sigma_a)?;
        ck.positive(S, "sigma_s_prime", &sigma_s_prime)?;
        let eta = m.eta.unwrap_or(1.4);
        ck.range_f(S, "eta", eta, 1.0, 3.0)?;
        ProfileSource::Physical {
            sigma_a,
            sigma_s_prime,
            eta,
            gaussian_count: count,
        }
    } else if let Some(table) = m.gaussians {
        ck.range_u(S, "gaussians (count)", table.len() as u32, 2, 8)?;
        let mut g = Vec::with_capacity(table.len());
        for (i, row) in table.iter().enumerate() {
            let key = format!("gaussians[{i}]");
            ck.non_negative(S, &key, row)?;
            if row[0] <= 0.0 {
                return Err(ck.invalid(S, &key, format!("= {row:?}: variance must be > 0 mm^2")));
            }
            g.push((row[0], [row[1], row[2], row[3]]));
        }
        ProfileSource::Table(g)
    } else {
        ProfileSource::DeonSkin
    };

    let albedo_keys = [
        ("albedo", m.albedo.is_some()),
        ("albedo_map", m.albedo_map.is_some()),
        ("albedo_procedural", m.albedo_procedural == Some(true)),
    ];
    if albedo_keys.iter().filter(|(_, p)| *p).count() > 1 {
        return Err(ck.invalid(
            S,
            "albedo",
            "/ albedo_map / albedo_procedural: give only one of these".into(),
        ));
    }
    let albedo = if let Some(a) = m.albedo {
        ck.range_f(S, "albedo", a[0], 0.0, 1.0)?;
        ck.range_f(S, "albedo", a[1], 0.0, 1.0)?;
        ck.range_f(S, "albedo", a[2], 0.0, 1.0)?;
        AlbedoSource::Constant(a)
    } else if let Some(p) = m.albedo_map {
        AlbedoSource::Map(ck.file(S, "albedo_map", &p)?)
    } else if m.albedo_procedural == Some(true) {
        AlbedoSource::ProceduralSkin
    } else {
        AlbedoSource::Constant([1.0; 3])
    };
    let normal_map = m
        .normal_map
        .map(|p| ck.file(S, "normal_map", &p))
        .transpose()?;
    let specular_map = m
        .specular_map
        .map(|p| ck.file(S, "specular_map", &p))
        .transpose()?;
    let rho_s = m.rho_s.unwrap_or(0.18);
    ck.range_f(S, "rho_s", rho_s, 0.0, 1.0)?;
    let roughness = m.roughness.unwrap_or(0.3);
    ck.range_f(S, "roughness", roughness, 0.01, 1.0)?;
    let mix = m.mix.unwrap_or(0.5);
    ck.range_f(S, "mix", mix, 0.0, 1.0)?;
    Ok(MaterialDesc {
        profile,
        albedo,
        normal_map,
        specular_map,
        rho_s,
        roughness,
        mix,
    })
}

fn validate_render(ck: &Check, r: RenderSettings) -> Result<RenderSettings, SceneError> {
    const S: &str = "render";
    ck.range_u(S, "irradiance_size", r.irradiance_size, 16, 8192)?;
    ck.range_u(S, "shadow_size", r.shadow_size, 16, 8192)?;
    Ok(r)
}

fn validate_animation(ck: &Check, a: RawAnimation) -> Result<Animation, SceneError> {
    const S: &str = "animation";
    let frames = a.frames.unwrap_or(60);
    ck.range_u(S, "frames", frames, 2, 100_000)?;
    let deformation = match a.kind.as_str() {
        "stretch" => {
            ck.range_f(S, "amplitude", a.amplitude, -0.9, 10.0)?;
            Deformation::Stretch {
                amplitude: a.amplitude,
            }
        }
        "bend" => {
            ck.range_f(S, "amplitude", a.amplitude, -TAU, TAU)?;
            Deformation::Bend {
                amplitude: a.amplitude,
            }
        }
        other => {
            return Err(ck.invalid(
                S,
                "kind",
                format!("= \"{other}\" is not one of \"stretch\", \"bend\""),
            ))
        }
    };
    Ok(Animation {
        deformation,
        frames,
    })
}
