//! Scene files (TOML). Lengths in mm; every key is checked, and errors name the file, the section and
//! the key, e.g. `scene.toml: [render] irradiance_size = 100000 is out of range 16..=8192`. Paths
//! must name existing regular files when the scene is loaded.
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
//!                          # normal_map, specular_map, rho_s, roughness, mix,
//!                          # profile = "dipole" | "multipole" | "better-dipole" | "pbd" | "mc"
//! [render]                 # method = "texture" | "screen" | "reference"; irradiance_size, shadow_size
//!                          # (16..=8192), tsm, stretch, seams, specular, reduced_blur,
//!                          # lean_chain
//! [animation]              # optional: kind = "stretch" | "bend", amplitude, frames
//! ```
//!
//! # Partial scene files
//!
//! A scene file is read on top of the embedded default scene (`assets/default-scene.toml`, the Lee
//! Perry-Smith head scan). The unit of inheritance is the *section*:
//!
//! * A section the file gives (`[camera]`, `[environment]`, `[mesh]`, `[material]`, `[render]`,
//!   `[animation]`) replaces the default's section as a whole. Keys it leaves out take their
//!   documented per-key defaults (`up = [0, 1, 0]`, `rho_s = 0.18`, ...), not the default scene's
//!   values: `[material] albedo = [0.8, 0.6, 0.5]` is a white-profile constant-albedo material, not
//!   the head's maps plus an albedo.
//! * A section the file leaves out is the default scene's, unchanged.
//! * The lights are one section: any `[[light]]` in the file replaces all the default lights.
//!   `light = []` (before the first table of the file) gives a scene with no lights.
//! * The default scene has no `[animation]`, so leaving it out means no animation.
//! * Relative paths resolve against the folder of the file that gave their section: the user's
//!   file for its own sections, the default scene's folder (`assets/` of this source tree, see
//!   [`default_scene_dir`]) for inherited ones.
//! * Unknown sections and keys are errors, in the file and in every section.
//!
//! So a file with only `[material]` renders the default head in that material, and a file with only
//! a `[[light]]` relights it. A file that gives its own `[mesh]` but no `[material]` gets the head
//! scan's texture maps on its mesh: that is legal, and [`Scene::warnings`] says so.
//!
//! # Limits
//!
//! Lengths (positions, radii, sizes, thicknesses, OBJ coordinates after `scale`) must be within
//! [`MAX_LENGTH_MM`] (1 km), and sizes at least [`MIN_SIZE_MM`]: a sphere of radius 1e30 is an
//! error, not a black frame. Scene files larger than [`MAX_SCENE_FILE_BYTES`] are refused.

use std::f32::consts::TAU;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Mat4, Vec3};
use serde::Deserialize;

use skin_shaders::interface::MAX_LIGHTS;

use crate::material::{self, AlbedoSource, MapSource, MaterialDesc, ProfileSource};
use crate::mesh::{Deformation, Mesh, MeshError};
use crate::texels::TexelImage;

/// The default scene, embedded: the Lee Perry-Smith head scan with its colour, normal and specular
/// maps, a key light and a back light. Its paths resolve against [`default_scene_dir`].
pub const DEFAULT_SCENE_TOML: &str = include_str!("../../../assets/default-scene.toml");

/// The name of the default scene in messages (and [`Scene::label`] of [`Scene::default_scene`]).
pub const DEFAULT_SCENE_LABEL: &str = "default-scene.toml";

/// Largest length accepted anywhere in a scene, mm (1 km): positions, radii, sizes, OBJ coordinates.
pub const MAX_LENGTH_MM: f32 = 1.0e6;
/// Smallest size (radius, plane or slab size, thickness) accepted, mm (1 micrometre).
pub const MIN_SIZE_MM: f32 = 1.0e-3;
/// Largest Gaussian variance accepted in `[material] gaussians`, mm^2 (a 100 mm standard deviation).
pub const MAX_VARIANCE_MM2: f32 = 1.0e4;
/// Largest scene file [`Scene::load`] reads.
pub const MAX_SCENE_FILE_BYTES: u64 = 16 << 20;

/// The folder the default scene's relative paths resolve against: `assets/` of the source tree
/// this crate was built from (the head scan is in `assets/lpshead/`). A binary moved away from its
/// source tree reports the missing files by name when it loads the default scene.
pub fn default_scene_dir() -> PathBuf {
    // CARGO_MANIFEST_DIR is <repo>/crates/skin-render.
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest
        .parent()
        .and_then(Path::parent)
        .unwrap_or(manifest)
        .join("assets")
}

/// Errors while reading or validating a scene. Every message names the file and, where one is at
/// fault, the section and key.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The scene file itself cannot be read (the error names it).
    #[error("cannot read the scene file: {0}")]
    Read(Box<skin_io::IoError>),
    #[error("{file}: {message}")]
    Parse { file: String, message: String },
    #[error("{file}: [{section}] {key} {message}")]
    Invalid {
        file: String,
        section: &'static str,
        key: String,
        message: String,
    },
    /// A path key whose file is missing, or is a folder, a device, a FIFO...
    #[error("{file}: [{section}] {key} = \"{value}\": {problem}")]
    File {
        file: String,
        section: &'static str,
        key: &'static str,
        value: String,
        /// What is wrong with the resolved path, naming it.
        problem: String,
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
#[derive(Debug, Clone, PartialEq)]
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
    /// A latitude-longitude map in memory (linear radiance; laid out as
    /// [`crate::environment::sh9_from_equirect`] says).
    Texels(Arc<TexelImage>),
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
    /// A mesh given in memory (checked by [`Mesh::validate`] when built).
    Memory(Arc<Mesh>),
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
            MeshSource::Memory(mesh) => {
                mesh.validate(Path::new("mesh"))?;
                Ok(Mesh::clone(mesh))
            }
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
    /// Separable screen-space subsurface scattering on the GPU (Jimenez et al. 2015): the lit
    /// diffuse blurred in screen space by the same profile (`irradiance_size`, `stretch` and
    /// `seams` do not apply; `tsm` switches its thin-region transmission).
    Screen,
    /// The brute-force CPU reference of the `skin-reference` crate (the surface integral of the
    /// exact profile); the GPU renderer does not render it, `skin render` dispatches to that crate.
    Reference,
}

/// Pass switches and texture sizes.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RenderSettings {
    /// `method = "texture"` (default), `"screen"` or `"reference"`.
    pub method: RenderMethod,
    /// Irradiance (and blur chain) texture size, texels per side.
    pub irradiance_size: u32,
    /// Shadow / translucent shadow map size, texels per side.
    pub shadow_size: u32,
    /// Light through thin regions from the translucent shadow maps. Only that: shadows are drawn
    /// and applied either way (the shadow map is the TSM's depth; tests/render_tsm.rs
    /// `tsm_off_still_shadows_and_changes_only_transmission`).
    pub tsm: bool,
    /// Stretch-corrected blurs.
    pub stretch: bool,
    /// Coverage-aware blurs at UV seams and empty texture space.
    pub seams: bool,
    /// The specular term (and its energy-conservation factors).
    pub specular: bool,
    /// The wide Gaussians of the blur chain on reduced-resolution textures (n/2, n/4 where the
    /// Gaussian spans enough texels: `passes/blur_chain.rs`); off: every texture at n.
    pub reduced_blur: bool,
    /// The lean blur chain (`passes/blur_chain.rs`, issue 12): with TSM off the irradiance
    /// blurred alone, its taps spaced by the rendered stretch map; with TSM on the stretch and
    /// the thickness blurred from three of each pass's seven taps; off: the chapter's chain, the
    /// stretch and the thickness blurred along with the irradiance at every tap.
    pub lean_chain: bool,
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
            reduced_blur: false,
            lean_chain: false,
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
    /// What is legal but probably not meant, found while reading the file (each names the file and
    /// the section); tools print them. Checks that need the mesh: [`Scene::geometry_warnings`].
    pub warnings: Vec<String>,
}

/// A scene file as written: every section optional (a missing one comes from the default scene).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    camera: Option<Camera>,
    light: Option<Vec<RawLight>>,
    environment: Option<RawEnvironment>,
    mesh: Option<RawMesh>,
    material: Option<RawMaterial>,
    render: Option<RenderSettings>,
    animation: Option<RawAnimation>,
}

/// A `[[light]]` as written. Not a serde-tagged enum: serde buffers those, and the parser's error
/// for a bad value would then point at `[[light]]` instead of naming the key.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLight {
    kind: String,
    position: Option<[f32; 3]>,
    intensity: Option<[f32; 3]>,
    direction: Option<[f32; 3]>,
    irradiance: Option<[f32; 3]>,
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
    profile: Option<String>,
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

/// A value as written: a scalar bare, an array in brackets.
fn show(v: &[f32]) -> String {
    match v {
        [x] => format!("{x}"),
        _ => format!("{v:?}"),
    }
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
            Err(self.invalid(section, key, format!("= {} must be finite", show(v))))
        }
    }

    fn non_negative(&self, section: &'static str, key: &str, v: &[f32]) -> Result<(), SceneError> {
        self.finite(section, key, v)?;
        if v.iter().all(|x| *x >= 0.0) {
            Ok(())
        } else {
            Err(self.invalid(section, key, format!("= {} must be >= 0", show(v))))
        }
    }

    fn positive(&self, section: &'static str, key: &str, v: &[f32]) -> Result<(), SceneError> {
        self.finite(section, key, v)?;
        if v.iter().all(|x| *x > 0.0) {
            Ok(())
        } else {
            Err(self.invalid(section, key, format!("= {} must be > 0", show(v))))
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

    /// A direction: finite, not the zero vector; returned normalised (in f64, so components
    /// near f32's range cannot overflow the length).
    fn direction(
        &self,
        section: &'static str,
        key: &str,
        v: [f32; 3],
    ) -> Result<[f32; 3], SceneError> {
        self.finite(section, key, &v)?;
        let d = glam::DVec3::from(v.map(f64::from));
        if d.length() > 1e-12 {
            Ok(d.normalize().as_vec3().into())
        } else {
            Err(self.invalid(section, key, format!("= {v:?} must not be the zero vector")))
        }
    }

    /// Lengths: finite and within [`MAX_LENGTH_MM`].
    fn length(&self, section: &'static str, key: &str, v: &[f32]) -> Result<(), SceneError> {
        self.finite(section, key, v)?;
        if v.iter().all(|x| x.abs() <= MAX_LENGTH_MM) {
            Ok(())
        } else {
            Err(self.invalid(
                section,
                key,
                format!(
                    "= {} is out of range: lengths are at most {MAX_LENGTH_MM:e} mm (1 km)",
                    show(v)
                ),
            ))
        }
    }

    /// Sizes: within [`MIN_SIZE_MM`]..=[`MAX_LENGTH_MM`].
    fn size(&self, section: &'static str, key: &str, v: &[f32]) -> Result<(), SceneError> {
        self.positive(section, key, v)?;
        if v.iter().all(|x| (MIN_SIZE_MM..=MAX_LENGTH_MM).contains(x)) {
            Ok(())
        } else {
            Err(self.invalid(
                section,
                key,
                format!(
                    "= {} is out of range {MIN_SIZE_MM}..={MAX_LENGTH_MM:e} mm",
                    show(v)
                ),
            ))
        }
    }

    /// Joins `value` to the scene folder and checks that it names an existing regular file.
    fn file(
        &self,
        section: &'static str,
        key: &'static str,
        value: &str,
    ) -> Result<PathBuf, SceneError> {
        let path = self.base.join(value);
        let problem = match std::fs::metadata(&path) {
            Ok(meta) if meta.is_file() => return Ok(path),
            Ok(meta) => format!(
                "{} is {}, not a file",
                path.display(),
                skin_io::file_kind(&meta.file_type())
            ),
            Err(_) => format!("file {} does not exist", path.display()),
        };
        Err(SceneError::File {
            file: self.file.to_string(),
            section,
            key,
            value: value.to_string(),
            problem,
        })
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
    /// Reads and validates a scene file (on top of the default scene: see the module docs);
    /// relative paths inside are relative to its folder.
    pub fn load(path: impl AsRef<Path>) -> Result<Scene, SceneError> {
        let path = path.as_ref();
        let label = path.display().to_string();
        let bytes = skin_io::read_input_file(path, MAX_SCENE_FILE_BYTES)
            .map_err(|e| SceneError::Read(Box::new(e)))?;
        let text = String::from_utf8(bytes).map_err(|e| SceneError::Parse {
            file: label.clone(),
            message: format!(
                "is not UTF-8 text (invalid byte at offset {}): a scene file is TOML",
                e.utf8_error().valid_up_to()
            ),
        })?;
        let base = path.parent().unwrap_or(Path::new("."));
        Scene::from_toml_str(&text, base, &label)
    }

    /// Parses and validates scene TOML on top of the default scene (see the module docs).
    /// `base_dir` resolves the text's relative paths; `file_label` names it in error messages.
    pub fn from_toml_str(
        text: &str,
        base_dir: &Path,
        file_label: &str,
    ) -> Result<Scene, SceneError> {
        let user = parse_raw(text, file_label)?;
        let default = parse_raw(DEFAULT_SCENE_TOML, DEFAULT_SCENE_LABEL)?;
        let default_dir = default_scene_dir();
        let user_ck = Check {
            file: file_label,
            base: base_dir,
        };
        let default_ck = Check {
            file: DEFAULT_SCENE_LABEL,
            base: &default_dir,
        };
        // Each section from the user's file if it gives it, else from the default scene, and
        // checked (paths resolved) against the file it came from.
        fn pick<'a, T>(
            user: Option<T>,
            default: Option<T>,
            user_ck: &'a Check<'a>,
            default_ck: &'a Check<'a>,
        ) -> (Option<T>, &'a Check<'a>) {
            match user {
                Some(v) => (Some(v), user_ck),
                None => (default, default_ck),
            }
        }
        let own_mesh = user.mesh.is_some();
        let own_material = user.material.is_some();
        let (camera, camera_ck) = pick(user.camera, default.camera, &user_ck, &default_ck);
        let (lights, lights_ck) = pick(user.light, default.light, &user_ck, &default_ck);
        let (environment, env_ck) =
            pick(user.environment, default.environment, &user_ck, &default_ck);
        let (mesh, mesh_ck) = pick(user.mesh, default.mesh, &user_ck, &default_ck);
        let (material, material_ck) = pick(user.material, default.material, &user_ck, &default_ck);
        let (render, render_ck) = pick(user.render, default.render, &user_ck, &default_ck);
        let (animation, animation_ck) =
            pick(user.animation, default.animation, &user_ck, &default_ck);

        // The default scene has both, so these are errors only if it lost them.
        let required = |section: &str| SceneError::Parse {
            file: DEFAULT_SCENE_LABEL.to_string(),
            message: format!("[{section}] is required"),
        };
        let camera = camera.ok_or_else(|| required("camera"))?;
        let mesh = mesh.ok_or_else(|| required("mesh"))?;
        let material = validate_material(material_ck, material.unwrap_or_default())?;
        let mut warnings = Vec::new();
        let inherited_maps = [
            (
                "albedo_map",
                matches!(material.albedo, AlbedoSource::Map(_)),
            ),
            ("normal_map", material.normal_map.is_some()),
            ("specular_map", material.specular_map.is_some()),
        ];
        if own_mesh && !own_material && inherited_maps.iter().any(|(_, on)| *on) {
            let maps: Vec<&str> = inherited_maps
                .iter()
                .filter(|(_, on)| *on)
                .map(|(k, _)| *k)
                .collect();
            warnings.push(format!(
                "{file_label}: [mesh] is this file's but [material] is the default scene's, whose \
                 {} are laid out for the head scan's UVs; give a [material] section to replace them",
                maps.join(", ")
            ));
        }
        Ok(Scene {
            camera: validate_camera(camera_ck, camera)?,
            lights: validate_lights(lights_ck, lights.unwrap_or_default())?,
            environment: validate_environment(env_ck, environment.unwrap_or_default())?,
            mesh: validate_mesh(mesh_ck, mesh)?,
            material,
            render: validate_render(render_ck, render.unwrap_or_default())?,
            animation: animation
                .map(|a| validate_animation(animation_ck, a))
                .transpose()?,
            label: file_label.to_string(),
            warnings,
        })
    }

    /// The embedded default scene (`assets/default-scene.toml`): the Lee Perry-Smith head scan
    /// (`assets/lpshead`, CC BY 3.0) with its colour, normal and specular maps, d'Eon's six
    /// Gaussians, a key light whose terminator crosses the face and a back light behind the ear,
    /// so the blurs, stretch correction, translucent shadow maps and specular all visibly matter.
    /// An error only when the asset files are missing (the binary was moved from its source tree):
    /// the message names the file.
    pub fn default_scene() -> Result<Scene, SceneError> {
        Scene::from_toml_str(
            DEFAULT_SCENE_TOML,
            &default_scene_dir(),
            DEFAULT_SCENE_LABEL,
        )
    }

    /// Warnings that need the mesh (see [`crate::scene_check`]): UVs outside [0, 1], degenerate
    /// triangles, a camera or point light inside a closed mesh, a mesh outside the view.
    pub fn geometry_warnings(&self, mesh: &Mesh) -> Vec<String> {
        crate::scene_check::geometry_warnings(self, mesh)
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

/// Parses scene TOML into its sections (no validation yet); errors carry the parser's line and
/// column.
fn parse_raw(text: &str, file_label: &str) -> Result<RawScene, SceneError> {
    toml::from_str(text).map_err(|e| SceneError::Parse {
        file: file_label.to_string(),
        message: e.to_string().trim_end().to_string(),
    })
}

fn validate_camera(ck: &Check, mut c: Camera) -> Result<Camera, SceneError> {
    const S: &str = "camera";
    ck.length(S, "position", &c.position)?;
    ck.length(S, "target", &c.target)?;
    c.up = ck.direction(S, "up", c.up)?;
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

fn validate_lights(ck: &Check, lights: Vec<RawLight>) -> Result<Vec<Light>, SceneError> {
    const S: &str = "light";
    if lights.len() > MAX_LIGHTS {
        return Err(ck.invalid(
            S,
            "count",
            format!(
                "= {}: at most {MAX_LIGHTS} lights are supported",
                lights.len()
            ),
        ));
    }
    let mut out = Vec::with_capacity(lights.len());
    for (i, l) in lights.into_iter().enumerate() {
        let key = |k: &str| format!("#{} {k}", i + 1);
        let required = |k: &str, v: Option<[f32; 3]>| {
            v.ok_or_else(|| {
                ck.invalid(
                    S,
                    &key(k),
                    format!("is required with kind = \"{}\"", l.kind),
                )
            })
        };
        let what = format!("kind = \"{}\"", l.kind);
        match l.kind.as_str() {
            "point" => {
                ck.unused(
                    S,
                    &what,
                    &[
                        (key("direction").as_str(), l.direction.is_some()),
                        (key("irradiance").as_str(), l.irradiance.is_some()),
                    ],
                )?;
                let position = required("position", l.position)?;
                let intensity = required("intensity", l.intensity)?;
                ck.length(S, &key("position"), &position)?;
                ck.non_negative(S, &key("intensity"), &intensity)?;
                out.push(Light::Point {
                    position,
                    intensity,
                });
            }
            "directional" => {
                ck.unused(
                    S,
                    &what,
                    &[
                        (key("position").as_str(), l.position.is_some()),
                        (key("intensity").as_str(), l.intensity.is_some()),
                    ],
                )?;
                let direction = required("direction", l.direction)?;
                let irradiance = required("irradiance", l.irradiance)?;
                let direction = ck.direction(S, &key("direction"), direction)?;
                ck.non_negative(S, &key("irradiance"), &irradiance)?;
                out.push(Light::Directional {
                    direction,
                    irradiance,
                });
            }
            other => {
                return Err(ck.invalid(
                    S,
                    &key("kind"),
                    format!("= \"{other}\" is not one of \"point\", \"directional\""),
                ))
            }
        }
    }
    Ok(out)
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
            ck.range_f(S, "scale", scale, 1e-6, 1e6)?;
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
                    ck.size(S, "radius", &[radius])?;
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
                    ck.size(S, "size", &size)?;
                    for (i, c) in uv_scale.iter().enumerate() {
                        ck.range_f(S, &format!("uv_scale[{i}]"), *c, 1e-3, 1e3)?;
                    }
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
                    ck.size(S, "size", &size)?;
                    ck.size(S, "thickness", &[thickness])?;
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
    let profile_model = match &m.profile {
        None => None,
        Some(name) => {
            let fitted = physical || m.preset.as_deref().is_some_and(|p| p != "deon-skin");
            if !fitted {
                return Err(ck.invalid(
                    S,
                    "profile",
                    "only applies to physical profiles (a profile preset or sigma_a, \
                     sigma_s_prime, eta)"
                        .into(),
                ));
            }
            Some(
                skin_profile::models::ProfileModel::parse(name)
                    .map_err(|e| ck.invalid(S, "profile", format!("= \"{name}\": {e}")))?,
            )
        }
    };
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
            if row[0] <= 0.0 || row[0] > MAX_VARIANCE_MM2 {
                return Err(ck.invalid(
                    S,
                    &key,
                    format!("= {row:?}: variance must be in (0, {MAX_VARIANCE_MM2:e}] mm^2"),
                ));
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
        for (i, c) in a.iter().enumerate() {
            ck.range_f(S, &format!("albedo[{i}]"), *c, 0.0, 1.0)?;
        }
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
        .map(|p| ck.file(S, "normal_map", &p).map(MapSource::File))
        .transpose()?;
    let specular_map = m
        .specular_map
        .map(|p| ck.file(S, "specular_map", &p).map(MapSource::File))
        .transpose()?;
    let rho_s = m.rho_s.unwrap_or(0.18);
    ck.range_f(S, "rho_s", rho_s, 0.0, 1.0)?;
    let roughness = m.roughness.unwrap_or(0.3);
    ck.range_f(S, "roughness", roughness, 0.01, 1.0)?;
    let mix = m.mix.unwrap_or(0.5);
    ck.range_f(S, "mix", mix, 0.0, 1.0)?;
    Ok(MaterialDesc {
        profile,
        profile_model,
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
