//! The real-time passes' shading, evaluated exactly at any point of the mesh: the irradiance of
//! `shaders/irradiance.frag` (lights, shadows, environment SH, normal map, entry rho_dt,
//! albedo^mix) and the output of `shaders/final.frag` (albedo^(1 - mix), exit rho_dt over its
//! cosine-weighted mean, the Kelemen / Szirmay-Kalos specular). The differences from the GPU, each on purpose:
//!
//! - shadows are exact ray casts against the mesh (no shadow map, bias or PCF); a shadow ray
//!   starts [`Shading::ray_offset`] off the triangle on the light's side of its plane;
//! - the irradiance samples the maps bilinearly at mip 0 at the exact point; the output (the final
//!   pass's albedo, normal and specular lookups) samples them trilinearly at the mip level the
//!   camera pixel's footprint selects, as the GPU's final pass does ([`MipChain`], issue 9: at a
//!   grazing silhouette that level is 4 to 5, and mip 0 there put the back light's specular rim
//!   1.4 (at 128²) to 3.3 (at 256²) off the real-time frame's); sRGB maps are decoded per texel
//!   before filtering, as the GPU's sampler does; map files have their gutters dilated over the
//!   mesh's UV triangles first, as the GPU's are;
//! - the Beckmann distribution and rho_dt are the exact functions of `skin_render::tables` (rho_dt
//!   from a 64 x 64 table, 4x finer than the GPU's, of the same quadrature);
//! - there are no translucent shadow maps: light through thin regions comes from the surface sum.
//!
//! Both functions take a [`SurfacePoint`]: position, geometric and interpolated normals, tangent and
//! texture coordinate of a point on a triangle, as the rasteriser interpolates them.

use std::f32::consts::PI;

use glam::{Vec2, Vec3, Vec4};
use skin_render::environment::{self, Sh9};
use skin_render::material::{AlbedoSource, MapSource, ResolvedMaterial, TexelImage};
use skin_render::scene::{EnvironmentSource, Light, Scene};
use skin_render::tables::{self, Table2D};
use skin_render::Mesh;

use crate::bvh::Bvh;
use crate::ReferenceError;

/// A texture as linear RGBA floats, sampled like a Vulkan `LINEAR` / `CLAMP_TO_EDGE` sampler at mip 0.
#[derive(Debug, Clone)]
pub struct Texture {
    width: u32,
    height: u32,
    texels: Vec<[f32; 4]>,
}

impl Texture {
    /// From RGBA8 texels; sRGB-encoded ones (`tex.srgb`) are decoded to linear per texel.
    pub fn from_rgba8(tex: &skin_io::Texture) -> Texture {
        let decode = |c: u8| {
            if tex.srgb {
                skin_io::srgb8_to_linear(c)
            } else {
                c as f32 / 255.0
            }
        };
        let texels = tex
            .rgba8
            .chunks_exact(4)
            .map(|p| {
                [
                    decode(p[0]),
                    decode(p[1]),
                    decode(p[2]),
                    p[3] as f32 / 255.0,
                ]
            })
            .collect();
        Texture {
            width: tex.width,
            height: tex.height,
            texels,
        }
    }

    /// From texels in memory (decoded to linear as the GPU's sampler decodes them).
    pub fn from_texels(t: &TexelImage) -> Texture {
        let texels = t
            .to_rgba_f32()
            .chunks_exact(4)
            .map(|p| [p[0], p[1], p[2], p[3]])
            .collect();
        Texture {
            width: t.width(),
            height: t.height(),
            texels,
        }
    }

    /// A 1 x 1 texture.
    pub fn constant(rgba: [f32; 4]) -> Texture {
        Texture {
            width: 1,
            height: 1,
            texels: vec![rgba],
        }
    }

    /// Width and height in texels.
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// The next level of a mip chain: each texel the mean of the 2 x 2 texels it covers (the
    /// GPU's linear 2:1 blits, `skin_vk` `upload_image`), max(1, size / 2) per side; an odd last
    /// row or column is dropped, as a 2:1 linear blit skips it.
    pub fn downsampled(&self) -> Texture {
        let (w, h) = ((self.width / 2).max(1), (self.height / 2).max(1));
        let at = |x: u32, y: u32| {
            self.texels[(y.min(self.height - 1) * self.width + x.min(self.width - 1)) as usize]
        };
        let texels = (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .map(|(x, y)| {
                let q = [
                    at(2 * x, 2 * y),
                    at(2 * x + 1, 2 * y),
                    at(2 * x, 2 * y + 1),
                    at(2 * x + 1, 2 * y + 1),
                ];
                std::array::from_fn(|k| 0.25 * (q[0][k] + q[1][k] + q[2][k] + q[3][k]))
            })
            .collect();
        Texture {
            width: w,
            height: h,
            texels,
        }
    }

    /// Bilinear lookup at texture coordinate `tex` (top row first; texel centres at (i + 0.5) / w).
    #[inline]
    pub fn sample(&self, tex: Vec2) -> [f32; 4] {
        if self.texels.len() == 1 {
            return self.texels[0];
        }
        let fx = (tex.x * self.width as f32 - 0.5).clamp(0.0, (self.width - 1) as f32);
        let fy = (tex.y * self.height as f32 - 0.5).clamp(0.0, (self.height - 1) as f32);
        let (x0, y0) = (fx.floor() as u32, fy.floor() as u32);
        let (x1, y1) = ((x0 + 1).min(self.width - 1), (y0 + 1).min(self.height - 1));
        let (sx, sy) = (fx - x0 as f32, fy - y0 as f32);
        let at = |x: u32, y: u32| self.texels[(y * self.width + x) as usize];
        let (a, b, c, d) = (at(x0, y0), at(x1, y0), at(x0, y1), at(x1, y1));
        std::array::from_fn(|k| {
            let top = a[k] + sx * (b[k] - a[k]);
            let bottom = c[k] + sx * (d[k] - c[k]);
            top + sy * (bottom - top)
        })
    }
}

/// A texture's mip chain (level 0 the texture, each next level [`Texture::downsampled`]), sampled
/// like a Vulkan `LINEAR` sampler with `LINEAR` mipmap mode and no anisotropy: the level is
/// lambda = log2 max(|d tex / dx|, |d tex / dy|) in texels of level 0 (the Vulkan spec's
/// isotropic scale factor rho = max(rho_x, rho_y), section "Scale Factor Operation"), clamped to
/// [0, levels - 1], and the two levels around it are blended.
#[derive(Debug, Clone)]
pub struct MipChain {
    levels: Vec<Texture>,
}

impl MipChain {
    pub fn new(texture: &Texture) -> MipChain {
        let mut levels = vec![texture.clone()];
        while levels.last().is_some_and(|t| t.size() != (1, 1)) {
            let next = levels[levels.len() - 1].downsampled();
            levels.push(next);
        }
        MipChain { levels }
    }

    /// Level 0.
    pub fn base(&self) -> &Texture {
        &self.levels[0]
    }

    /// The level of detail lambda for texture-coordinate derivatives `dx`, `dy` (per pixel),
    /// unclamped (-inf for a point).
    pub fn lambda(&self, dx: Vec2, dy: Vec2) -> f32 {
        let (w, h) = self.levels[0].size();
        let texels = Vec2::new(w as f32, h as f32);
        (dx * texels).length().max((dy * texels).length()).log2()
    }

    /// The trilinear lookup at `tex` for derivatives `dx`, `dy` (zero: level 0, bilinear).
    pub fn sample(&self, tex: Vec2, dx: Vec2, dy: Vec2) -> [f32; 4] {
        let top = (self.levels.len() - 1) as f32;
        let lambda = self.lambda(dx, dy);
        if lambda.is_nan() || lambda <= 0.0 {
            return self.levels[0].sample(tex);
        }
        let lambda = lambda.min(top);
        let lo = lambda.floor();
        let (a, f) = (self.levels[lo as usize].sample(tex), lambda - lo);
        if f == 0.0 {
            return a;
        }
        let b = self.levels[lo as usize + 1].sample(tex);
        std::array::from_fn(|k| a[k] + f * (b[k] - a[k]))
    }
}

/// A point on a triangle with the attributes the rasteriser interpolates.
#[derive(Debug, Clone, Copy)]
pub struct SurfacePoint {
    pub triangle: u32,
    pub position: Vec3,
    /// Unit normal of the triangle's plane (counter-clockwise winding).
    pub geometric_normal: Vec3,
    /// Interpolated vertex normal (not normalised, as the shader receives it).
    pub normal: Vec3,
    pub tangent: Vec4,
    /// Texture coordinate (u, 1 - v): images are stored top row first.
    pub tex: Vec2,
    /// How `tex` changes to the next pixel in x and in y, as the rasteriser's derivatives give it
    /// to the final pass's texture lookups ([`MipChain::sample`]); zero (mip 0) for every point
    /// but a camera hit (`Reference::camera_hit`).
    pub tex_dx: Vec2,
    pub tex_dy: Vec2,
}

/// The mesh with its BVH and attribute interpolation.
pub struct Surface {
    pub mesh: Mesh,
    pub bvh: Bvh,
    /// Area of each triangle, mm^2.
    pub triangle_area: Vec<f32>,
    /// Unit normal of each triangle's plane, on the side of its vertex normals (a mesh's winding
    /// need not be consistent; its normals are what the renderers shade with); zero if degenerate.
    pub triangle_normal: Vec<Vec3>,
}

impl Surface {
    pub fn new(mesh: Mesh) -> Surface {
        let bvh = Bvh::new(&mesh.positions, &mesh.indices);
        let (triangle_area, triangle_normal) = (0..mesh.triangle_count())
            .map(|t| {
                let [a, b, c] = corners(&mesh, t as u32);
                let cross = (b - a).cross(c - a);
                let i = &mesh.indices[3 * t..3 * t + 3];
                let shading: Vec3 = i
                    .iter()
                    .map(|&k| Vec3::from(mesh.normals[k as usize]))
                    .sum();
                let n = cross.normalize_or_zero();
                (
                    0.5 * cross.length(),
                    if n.dot(shading) < 0.0 { -n } else { n },
                )
            })
            .unzip();
        Surface {
            mesh,
            bvh,
            triangle_area,
            triangle_normal,
        }
    }

    /// The point v0 + b1 (v1 - v0) + b2 (v2 - v0) of triangle `t` with its interpolated attributes.
    #[inline]
    pub fn point(&self, t: u32, b1: f32, b2: f32) -> SurfacePoint {
        let m = &self.mesh;
        let i = &m.indices[3 * t as usize..3 * t as usize + 3];
        let w = [1.0 - b1 - b2, b1, b2];
        let lerp3 = |a: &[[f32; 3]]| {
            (0..3).fold(Vec3::ZERO, |s, k| s + Vec3::from(a[i[k] as usize]) * w[k])
        };
        let [p0, p1, p2] = corners(m, t);
        let uv = (0..3).fold(Vec2::ZERO, |s, k| {
            s + Vec2::from(m.uvs[i[k] as usize]) * w[k]
        });
        let tangent = (0..3).fold(Vec4::ZERO, |s, k| {
            s + Vec4::from(m.tangents[i[k] as usize]) * w[k]
        });
        SurfacePoint {
            triangle: t,
            position: p0 * w[0] + p1 * w[1] + p2 * w[2],
            geometric_normal: (p1 - p0).cross(p2 - p0).normalize_or_zero(),
            normal: lerp3(&m.normals),
            tangent,
            tex: Vec2::new(uv.x, 1.0 - uv.y),
            tex_dx: Vec2::ZERO,
            tex_dy: Vec2::ZERO,
        }
    }
}

/// World positions of triangle `t`'s corners.
#[inline]
pub fn corners(mesh: &Mesh, t: u32) -> [Vec3; 3] {
    let i = &mesh.indices[3 * t as usize..3 * t as usize + 3];
    [0, 1, 2].map(|k| Vec3::from(mesh.positions[i[k] as usize]))
}

/// Everything the two shading functions need besides the surface.
pub struct Shading {
    pub lights: Vec<Light>,
    pub environment_sh: Sh9,
    /// Level 0 of each map (what the irradiance samples).
    pub albedo: Texture,
    pub normal_map: Texture,
    pub specular_map: Texture,
    /// Their mip chains (what the output samples, at the pixel's footprint).
    pub albedo_mips: MipChain,
    pub normal_mips: MipChain,
    pub specular_mips: MipChain,
    pub rho_dt: Table2D,
    pub rho_s: f32,
    /// `(1 - rho_dt_mean) / rho_s`: the exit factor's normalisation (`frame.environment.w`).
    pub exit_lobe_albedo: f32,
    /// Beckmann roughness m.
    pub roughness: f32,
    pub mix: f32,
    pub specular: bool,
    /// How far a shadow ray starts off its triangle's plane, mm.
    pub ray_offset: f32,
}

impl Shading {
    /// Loads the scene's maps and environment (the files the GPU renderer loads). Maps read from
    /// files have their gutters (texels outside every UV triangle of `mesh`) dilated from the
    /// islands next to them, as the real-time path does when it loads them
    /// (`skin_render::texture_gutter`), so both sample the same texels near an island's border;
    /// texels in memory and the procedural albedo are used as given, as in real time.
    pub fn new(
        scene: &Scene,
        material: &ResolvedMaterial,
        mesh: &Mesh,
        scene_radius: f32,
    ) -> Result<Shading, ReferenceError> {
        let map_file = |path: &std::path::Path, srgb: bool| -> Result<Texture, ReferenceError> {
            let mut texture = skin_io::load_texture_rgba8(path, srgb)?;
            skin_render::texture_gutter::dilate_gutters(&mut texture, mesh);
            Ok(Texture::from_rgba8(&texture))
        };
        let albedo = match &material.albedo {
            AlbedoSource::Constant(c) => Texture::constant([c[0], c[1], c[2], 1.0]),
            AlbedoSource::Map(path) => map_file(path, true)?,
            AlbedoSource::ProceduralSkin => {
                Texture::from_rgba8(&skin_render::material::procedural_skin_albedo(1024)?)
            }
            AlbedoSource::Memory(t) => Texture::from_texels(t),
        };
        let linear_map = |map: &Option<MapSource>, default: [f32; 4]| match map {
            None => Ok(Texture::constant(default)),
            Some(MapSource::File(p)) => map_file(p, false),
            Some(MapSource::Memory(t)) => Ok(Texture::from_texels(t)),
        };
        let k = scene.environment.intensity;
        let environment_sh = match &scene.environment.source {
            EnvironmentSource::Constant(c) => environment::sh9_constant(c.map(|v| v * k)),
            EnvironmentSource::Map(path) => environment::sh9_from_exr(path, k)?,
            EnvironmentSource::Texels(t) => {
                environment::sh9_from_equirect(t.width(), t.height(), &t.to_rgba_f32(), k)
            }
        };
        let normal_map = linear_map(&material.normal_map, [0.5, 0.5, 1.0, 1.0])?;
        let specular_map = linear_map(&material.specular_map, [1.0; 4])?;
        Ok(Shading {
            lights: scene.lights.clone(),
            environment_sh,
            albedo_mips: MipChain::new(&albedo),
            normal_mips: MipChain::new(&normal_map),
            specular_mips: MipChain::new(&specular_map),
            albedo,
            normal_map,
            specular_map,
            rho_dt: tables::rho_dt_table(64)?,
            rho_s: material.rho_s,
            exit_lobe_albedo: material.exit_lobe_albedo(),
            roughness: material.roughness,
            mix: material.mix,
            specular: scene.render.specular,
            ray_offset: (1e-5 * scene_radius).max(1e-3),
        })
    }

    /// `shading_normal()` of lighting.glsl: the normal map's tangent-space normal (OpenGL +Y = +V)
    /// in the frame of the interpolated normal and tangent, the map sampled at `p`'s footprint
    /// (mip 0 for a point without derivatives).
    #[inline]
    pub fn shading_normal(&self, p: &SurfacePoint) -> Vec3 {
        let n = p.normal.normalize_or_zero();
        let t3 = p.tangent.truncate();
        let t = (t3 - n * n.dot(t3)).normalize_or_zero();
        let b = n.cross(t) * if p.tangent.w < 0.0 { -1.0 } else { 1.0 };
        let m = Vec3::from_slice(&self.normal_mips.sample(p.tex, p.tex_dx, p.tex_dy)[..3]) * 2.0
            - Vec3::ONE;
        (t * m.x + b * m.y + n * m.z).normalize_or_zero()
    }

    /// The light's unshadowed irradiance at normal incidence at `p` and the unit vector towards it,
    /// and how far the light is (infinite for a directional light). `light_irradiance()`.
    #[inline]
    pub fn light_at(light: &Light, p: Vec3) -> (Vec3, Vec3, f32) {
        match light {
            Light::Directional {
                direction,
                irradiance,
            } => (
                Vec3::from(*irradiance),
                -Vec3::from(*direction).normalize(),
                f32::INFINITY,
            ),
            Light::Point {
                position,
                intensity,
            } => {
                let d = Vec3::from(*position) - p;
                let d2 = d.length_squared();
                (Vec3::from(*intensity) / d2, d / d2.sqrt(), d2.sqrt())
            }
        }
    }

    /// Whether the light at `to_light`, `distance` away, reaches `p` (exact ray cast).
    #[inline]
    pub fn visible(
        &self,
        surface: &Surface,
        p: &SurfacePoint,
        to_light: Vec3,
        distance: f32,
    ) -> bool {
        let side = if p.geometric_normal.dot(to_light) >= 0.0 {
            1.0
        } else {
            -1.0
        };
        let origin = p.position + p.geometric_normal * (side * self.ray_offset);
        !surface.bvh.occluded(origin, to_light, distance)
    }

    /// `1 - rho_s (1 - rho_dt(cos, m))`: the energy the specular leaves for the subsurface term.
    #[inline]
    fn transmission(&self, rho_s: f32, cos: f32) -> f32 {
        tables::diffuse_transmission(&self.rho_dt, cos.clamp(0.0, 1.0), self.roughness, rho_s)
    }

    /// `albedo_power()`: albedo^e, with albedo^0 = 1 even for a black texel.
    #[inline]
    fn albedo_power(albedo: [f32; 4], e: f32) -> Vec3 {
        if e > 0.0 {
            Vec3::new(albedo[0], albedo[1], albedo[2])
                .max(Vec3::ZERO)
                .powf(e)
        } else {
            Vec3::ONE
        }
    }

    /// irradiance.frag: sum over lights of E cos(theta) (entry rho_dt) times visibility, plus the
    /// environment's SH irradiance (entry rho_dt at cos = 2/3, unoccluded), times albedo^mix.
    /// W/mm^2, linear RGB.
    pub fn irradiance(&self, surface: &Surface, p: &SurfacePoint) -> Vec3 {
        // The irradiance pass rasterises texture space at about a texel per map texel: mip 0.
        let p = &SurfacePoint {
            tex_dx: Vec2::ZERO,
            tex_dy: Vec2::ZERO,
            ..*p
        };
        let n = self.shading_normal(p);
        let rho_s = self.rho_s * self.specular_map.sample(p.tex)[0];
        let mut e = Vec3::ZERO;
        for light in &self.lights {
            let (e0, to_light, distance) = Self::light_at(light, p.position);
            let ndotl = n.dot(to_light);
            if ndotl <= 0.0 || e0 == Vec3::ZERO {
                continue;
            }
            let energy = if self.specular {
                self.transmission(rho_s, ndotl)
            } else {
                1.0
            };
            if self.visible(surface, p, to_light, distance) {
                e += e0 * (ndotl * energy);
            }
        }
        let sh = environment::irradiance(&self.environment_sh, n.as_dvec3().to_array());
        let env = Vec3::new(sh[0] as f32, sh[1] as f32, sh[2] as f32).max(Vec3::ZERO);
        let env_energy = if self.specular {
            self.transmission(rho_s, 2.0 / 3.0)
        } else {
            1.0
        };
        (e + env * env_energy) * Self::albedo_power(self.albedo.sample(p.tex), self.mix)
    }

    /// final.frag: the scattered exitance (sum R E A, W/mm^2) times albedo^(1 - mix) / pi and the
    /// exit rho_dt over its cosine-weighted mean (the angular shape only: the exitance already
    /// counts only the light that got out), plus rho_s times the Kelemen / Szirmay-Kalos specular of every visible light.
    /// Linear radiance seen from `eye`.
    pub fn outgoing(
        &self,
        surface: &Surface,
        p: &SurfacePoint,
        scattered: Vec3,
        eye: Vec3,
    ) -> Vec3 {
        let (tex, dx, dy) = (p.tex, p.tex_dx, p.tex_dy);
        let albedo = self.albedo_mips.sample(tex, dx, dy);
        let diffuse = scattered * Self::albedo_power(albedo, 1.0 - self.mix);
        let mut radiance = diffuse / PI;
        if !self.specular {
            return radiance;
        }
        let n = self.shading_normal(p);
        let v = (eye - p.position).normalize_or_zero();
        let rho_s = self.rho_s * self.specular_mips.sample(tex, dx, dy)[0];
        radiance *= tables::exit_transmission(
            &self.rho_dt,
            n.dot(v).clamp(0.0, 1.0),
            self.roughness,
            rho_s,
            self.exit_lobe_albedo,
        );
        for light in &self.lights {
            let (e0, to_light, distance) = Self::light_at(light, p.position);
            let s = kelemen_specular(n, to_light, v, self.roughness);
            if s > 0.0 && self.visible(surface, p, to_light, distance) {
                radiance += e0 * (rho_s * s);
            }
        }
        radiance
    }
}

/// `kelemen_specular()` of lighting.glsl with the exact Beckmann PH (no 1/pi, as the book's table)
/// and Schlick's Fresnel, F0 = 0.028: N.L PH(N.H) F(H.V) / |L + V|^2, 0 where N.L <= 0.
#[inline]
pub fn kelemen_specular(n: Vec3, l: Vec3, v: Vec3, m: f32) -> f32 {
    let ndotl = n.dot(l);
    if ndotl <= 0.0 {
        return 0.0;
    }
    let h = l + v;
    let hh = h.length_squared();
    if hh <= 0.0 {
        return 0.0;
    }
    let hn = h / hh.sqrt();
    let ph = tables::beckmann_ph(n.dot(hn).clamp(0.0, 1.0) as f64, m as f64) as f32;
    let f = tables::schlick(hn.dot(v).clamp(0.0, 1.0) as f64, tables::SKIN_F0) as f32;
    ndotl * (ph * f / hh).max(0.0)
}
