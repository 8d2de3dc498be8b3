//! skin-reference: the brute-force reference for the skin renderer (`[render] method = "reference"`):
//! the integral the real-time passes approximate, evaluated directly on the CPU.
//!
//! 1. The mesh surface becomes points with areas ([`points`]), each with the irradiance of the
//!    real-time irradiance pass evaluated exactly there ([`shading`]: same lights, exact ray-cast
//!    shadows ([`bvh`]), same environment SH, normal map, entry rho_dt, albedo^mix).
//! 2. At the surface point each camera ray hits, the exitance is the sum of R(|x_o - x_i|) E_i A_i
//!    over every point within the 99.9 % radius of the material's exact profile R(r) ([`profile`]),
//!    3D distances, the whole mesh (so UV seams do not exist), refined adaptively near x_o where
//!    the profile is sharply peaked ([`scatter`]). For a physical material, points on the far side
//!    of a thin region are weighted by the slab law T(rho; d) instead ([`transmission`]); a table of
//!    Gaussians keeps R at 3D distance there, its own thin-region model.
//! 3. That exitance goes through the real-time final pass's albedo^(1 - mix), exit rho_dt (over its
//!    cosine-weighted mean) and specular ([`shading::Shading::outgoing`]) to linear radiance.
//!
//! ```text
//! let reference = Reference::new(&scene, frame, &ReferenceSettings::default())?;
//! let frame = reference.render();            // width x height RGBA, alpha = coverage
//! let (m, _) = reference.exitance_at(&reference.surface.point(triangle, b1, b2));
//! ```
//!
//! All cores through rayon, with progress bars on stderr (hidden when it is not a terminal).

use std::collections::HashSet;
use std::time::Instant;

use glam::{IVec3, Vec2, Vec3};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use skin_render::scene::Camera;
use skin_render::Scene;

pub mod bvh;
pub mod points;
pub mod profile;
pub mod scatter;
pub mod shading;
pub mod transmission;

pub use points::SurfacePoints;
pub use profile::RadialProfile;
pub use scatter::{Receiver, Resolution, SumStats};
pub use shading::{Shading, Surface, SurfacePoint};
pub use transmission::SlabTransmission;

/// Errors; messages name the file, key or parameter at fault.
#[derive(Debug, thiserror::Error)]
pub enum ReferenceError {
    #[error(transparent)]
    Mesh(#[from] skin_render::MeshError),
    #[error(transparent)]
    Material(#[from] skin_render::MaterialError),
    #[error(transparent)]
    Io(#[from] skin_io::IoError),
    #[error(transparent)]
    Table(#[from] skin_render::TableError),
    #[error("[material] {what}: {source}")]
    Profile {
        what: String,
        #[source]
        source: skin_profile::Error,
    },
    #[error("reference quality {0} is invalid: must be finite and in 0.05..=16")]
    BadQuality(f32),
}

/// How to run the reference.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceSettings {
    /// Scales every resolution length by 1 / quality ([`Resolution::for_profile`]).
    pub quality: f32,
    /// Overrides the resolution the quality implies.
    pub resolution: Option<Resolution>,
    /// Progress bars on stderr.
    pub progress: bool,
    /// Build points only on triangles within r_max of a surface point the camera sees: exact for
    /// [`Reference::render`] (no other point can reach a pixel's sum); turn it off to query
    /// [`Reference::exitance_at`] anywhere.
    pub view_only: bool,
    /// The output's map lookups (albedo, normal and specular maps in `final.frag`'s part) at the
    /// mip level each camera pixel's footprint selects, as the GPU's final pass samples them
    /// ([`shading::MipChain`]); off, at mip 0 at the point. Issue 9: where the surface grazes the
    /// view the footprint spans 10 to 40 texels (mip 4 to 5), and the normal and specular maps at
    /// mip 0 there are not what real time shades with, so the comparison measured texture filtering
    /// at the silhouette rather than the diffusion approximations.
    pub footprint_mips: bool,
}

impl Default for ReferenceSettings {
    fn default() -> Self {
        ReferenceSettings {
            quality: 1.0,
            resolution: None,
            progress: true,
            view_only: true,
            footprint_mips: true,
        }
    }
}

/// A rendered reference frame and what it cost.
#[derive(Debug, Clone)]
pub struct ReferenceFrame {
    pub width: u32,
    pub height: u32,
    /// Linear radiance, RGBA, top row first; alpha 1 where the mesh covers the pixel centre, else 0
    /// (radiance 0), as the real-time path writes it.
    pub rgba: Vec<f32>,
    /// Pixels whose centre ray hits the mesh.
    pub covered_pixels: usize,
    /// The sums' counts over all pixels.
    pub stats: SumStats,
    /// Wall-clock seconds of the per-pixel sums.
    pub render_seconds: f64,
}

/// A scene prepared for reference renders: mesh, BVH, maps, profile and the surface points.
pub struct Reference {
    pub scene: Scene,
    pub surface: Surface,
    pub shading: Shading,
    pub profile: RadialProfile,
    /// Light through thin regions by the slab law, for a physical material (None for a table of
    /// Gaussians, whose thin-region model is R at 3D distance: [`transmission`]).
    pub transmission: Option<SlabTransmission>,
    pub resolution: Resolution,
    pub points: SurfacePoints,
    /// [`ReferenceSettings::footprint_mips`].
    pub footprint_mips: bool,
    /// Wall-clock seconds to build the BVH and evaluate the points' irradiance.
    pub setup_seconds: f64,
}

impl Reference {
    /// Builds the mesh for animation frame `frame`, its BVH and the surface points.
    pub fn new(
        scene: &Scene,
        frame: u32,
        settings: &ReferenceSettings,
    ) -> Result<Reference, ReferenceError> {
        if !(settings.quality.is_finite() && (0.05..=16.0).contains(&settings.quality)) {
            return Err(ReferenceError::BadQuality(settings.quality));
        }
        let started = Instant::now();
        let material = scene.resolve_material()?;
        let profile = RadialProfile::for_material(&scene.material)?;
        let transmission = SlabTransmission::for_material(&scene.material, profile.r_max)?;
        let base = scene.mesh.build()?;
        let mesh = scene.mesh_for_frame(&base, frame)?;
        // Attribute counts, index range, finiteness, at least one triangle.
        mesh.validate(std::path::Path::new(&scene.label))?;
        let radius = mesh.bounds().radius();
        let shading = Shading::new(scene, &material, &mesh, radius)?;
        let surface = Surface::new(mesh);
        let resolution = settings
            .resolution
            .unwrap_or_else(|| Resolution::for_profile(&profile, settings.quality));
        let keep = settings
            .view_only
            .then(|| triangles_near_view(&surface, &scene.camera, profile.r_max as f32));
        let kept = keep.as_ref().map_or(surface.mesh.triangle_count(), |k| {
            k.iter().filter(|&&b| b).count()
        });
        let bar = progress_bar(settings.progress, kept as u64, "surface points");
        let points = SurfacePoints::new(
            &surface,
            &shading,
            resolution.spacing,
            (profile.r_max as f32 / 2.0).max(resolution.spacing),
            keep.as_deref(),
            &|n| bar.inc(n),
        );
        bar.finish_and_clear();
        Ok(Reference {
            scene: scene.clone(),
            surface,
            shading,
            profile,
            transmission,
            resolution,
            points,
            footprint_mips: settings.footprint_mips,
            setup_seconds: started.elapsed().as_secs_f64(),
        })
    }

    /// The scattered exitance sum R E A at a surface point (W/mm^2), before the final pass.
    pub fn exitance_at(&self, p: &SurfacePoint) -> (Vec3, SumStats) {
        scatter::exitance(
            &self.surface,
            &self.shading,
            &self.points,
            &self.profile,
            self.transmission.as_ref(),
            &self.resolution,
            &Receiver {
                position: p.position,
                normal: p.normal.try_normalize().unwrap_or(p.geometric_normal),
            },
        )
    }

    /// Linear radiance towards the camera at a surface point.
    pub fn radiance_at(&self, p: &SurfacePoint) -> (Vec3, SumStats) {
        let (m, stats) = self.exitance_at(p);
        let eye = Vec3::from(self.scene.camera.position);
        (self.shading.outgoing(&self.surface, p, m, eye), stats)
    }

    /// The surface point the camera sees through pixel (px, py), if any, with its texture
    /// coordinate's derivatives (with [`ReferenceSettings::footprint_mips`]).
    pub fn camera_hit(&self, px: u32, py: u32) -> Option<SurfacePoint> {
        let (o, d) = camera_ray(&self.scene.camera, px, py);
        let hit = self.surface.bvh.closest_hit(o, d, f32::INFINITY)?;
        let mut p = self.surface.point(hit.triangle, hit.b1, hit.b2);
        if self.footprint_mips {
            (p.tex_dx, p.tex_dy) = self.tex_derivatives(hit.triangle, px, py);
        }
        Some(p)
    }

    /// The texture coordinate's derivatives at pixel (px, py) on triangle `t`, as the rasteriser
    /// gives them to a fragment shader: within the 2 x 2 quad holding the pixel, the difference
    /// between its two pixel centres in the pixel's own row (d/dx) and column (d/dy) (Vulkan's
    /// fine derivatives), the attribute taken where each centre's ray meets the triangle's plane
    /// (helper pixels off the triangle extrapolate it, as the rasteriser's plane equations do).
    pub fn tex_derivatives(&self, t: u32, px: u32, py: u32) -> (Vec2, Vec2) {
        let (x0, y0) = ((px & !1) as f32 + 0.5, (py & !1) as f32 + 0.5);
        let (x, y) = (px as f32 + 0.5, py as f32 + 0.5);
        let at = |x: f32, y: f32| self.plane_tex(t, x, y);
        match (at(x0, y), at(x0 + 1.0, y), at(x, y0), at(x, y0 + 1.0)) {
            (Some(a), Some(b), Some(c), Some(d)) => (b - a, d - c),
            _ => (Vec2::ZERO, Vec2::ZERO),
        }
    }

    /// The texture coordinate of the point where the camera ray through image point (x, y)
    /// (pixels, centres at i + 0.5) meets triangle `t`'s plane; None if the ray is parallel to it.
    fn plane_tex(&self, t: u32, x: f32, y: f32) -> Option<Vec2> {
        let [a, b, c] = shading::corners(&self.surface.mesh, t);
        let (o, d) = camera_ray_through(&self.scene.camera, x, y);
        let (e1, e2) = (b - a, c - a);
        let n = e1.cross(e2);
        let dn = d.dot(n);
        if dn.abs() <= f32::EPSILON * n.length() {
            return None;
        }
        // q - a = b1 e1 + b2 e2, solved by the normal equations of the plane's basis.
        let w = o + d * ((a - o).dot(n) / dn) - a;
        let (d11, d12, d22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
        let (w1, w2) = (w.dot(e1), w.dot(e2));
        let det = d11 * d22 - d12 * d12;
        if det <= 0.0 {
            return None;
        }
        let (b1, b2) = ((d22 * w1 - d12 * w2) / det, (d11 * w2 - d12 * w1) / det);
        Some(self.surface.point(t, b1, b2).tex)
    }

    /// Renders the camera's image, rows in parallel.
    pub fn render(&self, progress: bool) -> ReferenceFrame {
        let (w, h) = (self.scene.camera.width, self.scene.camera.height);
        let started = Instant::now();
        let bar = progress_bar(progress, h as u64, "reference rows");
        let rows: Vec<(Vec<f32>, usize, SumStats)> = (0..h)
            .into_par_iter()
            .map(|y| {
                let mut row = vec![0.0f32; 4 * w as usize];
                let (mut covered, mut stats) = (0, SumStats::default());
                for x in 0..w {
                    if let Some(p) = self.camera_hit(x, y) {
                        let (l, s) = self.radiance_at(&p);
                        row[4 * x as usize..4 * x as usize + 4]
                            .copy_from_slice(&[l.x, l.y, l.z, 1.0]);
                        covered += 1;
                        stats += s;
                    }
                }
                bar.inc(1);
                (row, covered, stats)
            })
            .collect();
        bar.finish_and_clear();
        let mut frame = ReferenceFrame {
            width: w,
            height: h,
            rgba: Vec::with_capacity(4 * (w * h) as usize),
            covered_pixels: 0,
            stats: SumStats::default(),
            render_seconds: 0.0,
        };
        for (row, covered, stats) in rows {
            frame.rgba.extend(row);
            frame.covered_pixels += covered;
            frame.stats += stats;
        }
        frame.render_seconds = started.elapsed().as_secs_f64();
        frame
    }

    /// A few lines on how the reference resolves the scene, for logs.
    pub fn describe(&self) -> String {
        let r = &self.resolution;
        let thin = self.transmission.as_ref().map_or(
            "thin regions: R at 3D distance (a table of Gaussians has no slab law)".to_string(),
            |t| format!("thin regions: {}", t.source),
        );
        format!(
            "profile: {}\n  {thin}\n  r_max {:.3} mm (99.9 % of the energy), core radius {:.4} mm\n  \
             {} surface points, spacing {:.4} mm, over {:.1} mm^2; refinement ratio {:.3}, finest \
             piece {:.4} mm",
            self.profile.source,
            self.profile.r_max,
            self.profile.core_radius,
            self.points.points.len(),
            r.spacing,
            self.points.surface_area,
            r.ratio,
            r.min_cell
        )
    }
}

/// The camera ray through the centre of pixel (px, py) (top row first): origin and unit direction,
/// matching `Camera::proj` and `Camera::view`.
pub fn camera_ray(cam: &Camera, px: u32, py: u32) -> (Vec3, Vec3) {
    camera_ray_through(cam, px as f32 + 0.5, py as f32 + 0.5)
}

/// The camera ray through image point (x, y), in pixels (pixel centres at i + 0.5).
pub fn camera_ray_through(cam: &Camera, x: f32, y: f32) -> (Vec3, Vec3) {
    let eye = Vec3::from(cam.position);
    let forward = (Vec3::from(cam.target) - eye).normalize();
    let right = forward.cross(Vec3::from(cam.up)).normalize();
    let up = right.cross(forward);
    let tan = (0.5 * cam.fov_y_deg.to_radians()).tan();
    let aspect = cam.width as f32 / cam.height as f32;
    let ndc = Vec2::new(
        x / cam.width as f32 * 2.0 - 1.0,
        y / cam.height as f32 * 2.0 - 1.0,
    );
    let dir = forward + right * (ndc.x * tan * aspect) - up * (ndc.y * tan);
    (eye, dir.normalize())
}

/// Which triangles can reach a pixel's sum: those whose bounding box, grown by `r_max`, touches a
/// grid cell (of size r_max) holding a camera hit. A superset of the exact set.
fn triangles_near_view(surface: &Surface, cam: &Camera, r_max: f32) -> Vec<bool> {
    let hits: Vec<Vec3> = (0..cam.height)
        .into_par_iter()
        .flat_map_iter(|y| {
            (0..cam.width).filter_map(move |x| {
                let (o, d) = camera_ray(cam, x, y);
                surface
                    .bvh
                    .closest_hit(o, d, f32::INFINITY)
                    .map(|h| o + d * h.t)
            })
        })
        .collect();
    let cell = |p: Vec3| (p / r_max).floor().as_ivec3();
    let occupied: HashSet<IVec3> = hits.iter().map(|&p| cell(p)).collect();
    (0..surface.mesh.triangle_count() as u32)
        .into_par_iter()
        .map(|t| {
            let c = shading::corners(&surface.mesh, t);
            let lo = cell(c[0].min(c[1]).min(c[2]) - Vec3::splat(r_max));
            let hi = cell(c[0].max(c[1]).max(c[2]) + Vec3::splat(r_max));
            (lo.z..=hi.z).any(|z| {
                (lo.y..=hi.y)
                    .any(|y| (lo.x..=hi.x).any(|x| occupied.contains(&IVec3::new(x, y, z))))
            })
        })
        .collect()
}

/// A progress bar on stderr, or a hidden one.
fn progress_bar(show: bool, len: u64, what: &'static str) -> ProgressBar {
    if !show {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template("{msg:>16} [{bar:40}] {pos}/{len} ({elapsed}, eta {eta})")
            .expect("the template is valid")
            .progress_chars("=> "),
    );
    bar.set_message(what);
    bar
}
