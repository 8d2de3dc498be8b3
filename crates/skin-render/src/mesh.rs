//! Triangle meshes in millimetres: generators (sphere, plane, slab, procedural head), OBJ loading,
//! normals, tangents and analytic deformations.
//!
//! # UV convention
//!
//! Every mesh keeps the OBJ convention: `v = 0` at the bottom of the texture, `v = 1` at the top. Images
//! are stored top row first (Vulkan images, the `image` crate), so a texture is sampled at
//! `(u, 1 - v)`, and a rasteriser writing into texture space puts a vertex at clip position
//! `(2u - 1, 1 - 2v)` (Vulkan clip space has `y = -1` at the top row). The generators follow the
//! same convention, and so does [`crate::material::procedural_skin_albedo`].
//!
//! # Tangents
//!
//! [`Mesh::compute_tangents`] is MikkTSpace-*style*, not the reference MikkTSpace code: per triangle it
//! computes the UV-gradient tangent T = dP/du and bitangent B = dP/dv (Lengyel 2001), normalises them, and
//! accumulates them at each corner weighted by the corner angle; per vertex T is Gram-Schmidt
//! orthogonalised against the normal and `w = sign((N x T) . B)` records the handedness, so the
//! shader rebuilds `B = w (N x T)`. Normal maps are in the OpenGL convention (+Y = +V).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::{Mat3, Vec2, Vec3};

/// Largest coordinate magnitude a mesh may have, mm (1 km; OBJ positions after `scale`).
pub const MAX_COORDINATE_MM: f32 = 1.0e6;
/// Largest OBJ file [`Mesh::load_obj`] reads (1 GiB).
pub const MAX_OBJ_FILE_BYTES: u64 = 1 << 30;

/// Errors from loading, generating or deforming a mesh. Messages name the file or parameter.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    #[error("{}: cannot load OBJ: {message}", path.display())]
    Obj { path: PathBuf, message: String },
    #[error("{}:{line}: {message}", path.display())]
    ObjLine {
        path: PathBuf,
        line: usize,
        message: String,
    },
    /// The OBJ file cannot be read (boxed: image errors make `IoError` large).
    #[error(transparent)]
    File(Box<skin_io::IoError>),
    #[error("{}: {message}", path.display())]
    Invalid { path: PathBuf, message: String },
    #[error("mesh {generator}: parameter {parameter} = {value} is invalid ({message})")]
    Parameter {
        generator: &'static str,
        parameter: &'static str,
        value: String,
        message: &'static str,
    },
}

/// An indexed triangle mesh, lengths in millimetres. All attribute vectors have one entry per
/// vertex; `indices` has three entries per triangle, counter-clockwise seen from outside.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    /// OBJ convention: v up (see the module docs).
    pub uvs: Vec<[f32; 2]>,
    /// xyz = unit tangent along +u, w = handedness (+1 or -1): bitangent = w (N x T).
    pub tangents: Vec<[f32; 4]>,
    pub indices: Vec<u32>,
}

/// One interleaved vertex as the pipelines read it (`#[repr(C)]`, 48 bytes, all `f32`).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Vertex {
    pub pos: [f32; 3],
    pub normal: [f32; 3],
    pub uv: [f32; 2],
    pub tangent: [f32; 4],
}

/// One vertex attribute: shader `location`, byte `offset` in [`Vertex`], number of `f32` components.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct VertexAttribute {
    pub location: u32,
    pub offset: u32,
    pub components: u32,
}

impl Vertex {
    /// Byte stride of one vertex in a vertex buffer.
    pub const STRIDE: u32 = std::mem::size_of::<Vertex>() as u32;
    /// Attributes at locations 0..4: pos (vec3), normal (vec3), uv (vec2), tangent (vec4).
    pub const ATTRIBUTES: [VertexAttribute; 4] = [
        VertexAttribute {
            location: 0,
            offset: std::mem::offset_of!(Vertex, pos) as u32,
            components: 3,
        },
        VertexAttribute {
            location: 1,
            offset: std::mem::offset_of!(Vertex, normal) as u32,
            components: 3,
        },
        VertexAttribute {
            location: 2,
            offset: std::mem::offset_of!(Vertex, uv) as u32,
            components: 2,
        },
        VertexAttribute {
            location: 3,
            offset: std::mem::offset_of!(Vertex, tangent) as u32,
            components: 4,
        },
    ];

    /// The vertex as raw bytes for upload (little-endian `f32`s, no padding).
    pub fn slice_as_bytes(vertices: &[Vertex]) -> Vec<u8> {
        let mut out = Vec::with_capacity(vertices.len() * Self::STRIDE as usize);
        for v in vertices {
            for f in v.pos.iter().chain(&v.normal).chain(&v.uv).chain(&v.tangent) {
                out.extend_from_slice(&f.to_le_bytes());
            }
        }
        out
    }
}

/// Axis-aligned bounding box in mm. For an empty mesh `min` is +inf and `max` is -inf.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    pub min: [f32; 3],
    pub max: [f32; 3],
}

impl Bounds {
    pub fn center(&self) -> [f32; 3] {
        (0.5 * (Vec3::from(self.min) + Vec3::from(self.max))).into()
    }
    pub fn size(&self) -> [f32; 3] {
        (Vec3::from(self.max) - Vec3::from(self.min)).into()
    }
    /// Radius of the bounding sphere around [`Bounds::center`].
    pub fn radius(&self) -> f32 {
        0.5 * Vec3::from(self.size()).length()
    }
}

/// An analytic deformation for the "deforming mesh" tests of the stretch maps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Deformation {
    /// x -> cx + (x - cx) (1 + amplitude t) about the bounds centre: stretches texture space
    /// uniformly along x, so the stretch map along u must change by 1 / (1 + amplitude t).
    Stretch { amplitude: f32 },
    /// Bends the mesh around an axis parallel to y, away from +z: the x extent W is rolled onto a
    /// cylinder of radius R = W / (amplitude t), so the total bend angle is `amplitude * t` radians.
    /// The bend is isometric on the plane z = cz, so stretch maps of a flat plane must not change.
    Bend { amplitude: f32 },
}

impl Mesh {
    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// The interleaved vertex array ([`Vertex`]) for the vertex buffer.
    pub fn vertices(&self) -> Vec<Vertex> {
        (0..self.positions.len())
            .map(|i| Vertex {
                pos: self.positions[i],
                normal: self.normals[i],
                uv: self.uvs[i],
                tangent: self.tangents[i],
            })
            .collect()
    }

    /// Axis-aligned bounds of the positions.
    pub fn bounds(&self) -> Bounds {
        let mut min = Vec3::splat(f32::INFINITY);
        let mut max = Vec3::splat(f32::NEG_INFINITY);
        for p in &self.positions {
            min = min.min(Vec3::from(*p));
            max = max.max(Vec3::from(*p));
        }
        Bounds {
            min: min.into(),
            max: max.into(),
        }
    }

    /// Total surface area in mm^2.
    pub fn surface_area(&self) -> f64 {
        self.triangles()
            .map(|[a, b, c]| 0.5 * (b - a).cross(c - a).length() as f64)
            .sum()
    }

    /// Signed enclosed volume in mm^3 (divergence theorem; positive when the winding is
    /// counter-clockwise seen from outside).
    pub fn signed_volume(&self) -> f64 {
        self.triangles()
            .map(|[a, b, c]| a.as_dvec3().dot(b.as_dvec3().cross(c.as_dvec3())) / 6.0)
            .sum()
    }

    fn triangles(&self) -> impl Iterator<Item = [Vec3; 3]> + '_ {
        self.indices.chunks_exact(3).map(|t| {
            [
                Vec3::from(self.positions[t[0] as usize]),
                Vec3::from(self.positions[t[1] as usize]),
                Vec3::from(self.positions[t[2] as usize]),
            ]
        })
    }

    /// Checks attribute lengths, index range and finiteness; `label` names the mesh in the error.
    pub fn validate(&self, label: &Path) -> Result<(), MeshError> {
        let n = self.positions.len();
        let bad = |message: String| MeshError::Invalid {
            path: label.to_path_buf(),
            message,
        };
        if self.normals.len() != n || self.uvs.len() != n || self.tangents.len() != n {
            return Err(bad(format!(
                "attribute counts differ: {} positions, {} normals, {} uvs, {} tangents",
                n,
                self.normals.len(),
                self.uvs.len(),
                self.tangents.len()
            )));
        }
        if self.indices.is_empty() || self.indices.len() % 3 != 0 {
            return Err(bad(format!(
                "{} indices is not a positive multiple of 3",
                self.indices.len()
            )));
        }
        if let Some(i) = self.indices.iter().find(|&&i| i as usize >= n) {
            return Err(bad(format!("index {i} is out of range (vertex count {n})")));
        }
        let finite = |s: &[f32]| s.iter().all(|f| f.is_finite());
        for (i, p) in self.positions.iter().enumerate() {
            if !finite(p) || !finite(&self.uvs[i]) {
                return Err(bad(format!(
                    "vertex {i} has a non-finite position {p:?} or uv {:?}",
                    self.uvs[i]
                )));
            }
            if p.iter().any(|c| c.abs() > MAX_COORDINATE_MM) {
                return Err(bad(format!(
                    "vertex {i} at {p:?} mm is out of range: coordinates are at most \
                     {MAX_COORDINATE_MM:e} mm (1 km)"
                )));
            }
        }
        Ok(())
    }

    /// Area-weighted smooth normals. Vertices at the same position (UV seams, duplicated rims) share
    /// one normal, so no shading seam appears where the UVs are cut.
    pub fn compute_normals(&mut self) {
        let key = |p: &[f32; 3]| p.map(|c| (c + 0.0).to_bits()); // +0.0 folds -0.0 into 0.0
        let mut slot: HashMap<[u32; 3], usize> = HashMap::new();
        let vertex_slot: Vec<usize> = self
            .positions
            .iter()
            .map(|p| {
                let next = slot.len();
                *slot.entry(key(p)).or_insert(next)
            })
            .collect();
        let mut acc = vec![Vec3::ZERO; slot.len()];
        for t in self.indices.chunks_exact(3) {
            let [a, b, c] = [0, 1, 2].map(|k| Vec3::from(self.positions[t[k] as usize]));
            let n = (b - a).cross(c - a); // length = 2 x area: area weighting
            for &i in t {
                acc[vertex_slot[i as usize]] += n;
            }
        }
        self.normals = vertex_slot
            .iter()
            .map(|&s| acc[s].try_normalize().unwrap_or(Vec3::Z).into())
            .collect();
    }

    /// MikkTSpace-style tangents from the UVs (see the module docs for what exactly is computed).
    pub fn compute_tangents(&mut self) {
        let n = self.positions.len();
        let mut tan = vec![Vec3::ZERO; n];
        let mut bit = vec![Vec3::ZERO; n];
        for t in self.indices.chunks_exact(3) {
            let idx = [t[0] as usize, t[1] as usize, t[2] as usize];
            let p = idx.map(|i| Vec3::from(self.positions[i]));
            let w = idx.map(|i| Vec2::from(self.uvs[i]));
            let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
            let (d1, d2) = (w[1] - w[0], w[2] - w[0]);
            let r = d1.x * d2.y - d2.x * d1.y;
            if r.abs() < 1e-12 {
                continue; // degenerate UV triangle: contributes no direction
            }
            // dP/du and dP/dv from e = dP/du du + dP/dv dv (Lengyel 2001).
            let (Some(tu), Some(tv)) = (
                ((e1 * d2.y - e2 * d1.y) / r).try_normalize(),
                ((e2 * d1.x - e1 * d2.x) / r).try_normalize(),
            ) else {
                continue;
            };
            for k in 0..3 {
                let a = (p[(k + 1) % 3] - p[k]).normalize_or_zero();
                let b = (p[(k + 2) % 3] - p[k]).normalize_or_zero();
                let angle = a.dot(b).clamp(-1.0, 1.0).acos();
                tan[idx[k]] += tu * angle;
                bit[idx[k]] += tv * angle;
            }
        }
        self.tangents = (0..n)
            .map(|i| {
                let nrm = Vec3::from(self.normals[i]);
                let t = (tan[i] - nrm * nrm.dot(tan[i]))
                    .try_normalize()
                    .unwrap_or_else(|| nrm.any_orthonormal_vector());
                let w = if nrm.cross(t).dot(bit[i]) < 0.0 {
                    -1.0
                } else {
                    1.0
                };
                [t.x, t.y, t.z, w]
            })
            .collect();
    }

    /// Loads an OBJ with tobj (`GPU_LOAD_OPTIONS`: single index, triangulated), merges all its
    /// objects, scales positions by `scale` (file units to mm), computes normals if the file has
    /// none, and tangents from the UVs. UVs are kept as in the file (v up). A file without UVs is
    /// an error: texture-space diffusion needs them. Materials (`mtllib`) are ignored: the scene's
    /// `[material]` says which maps to use.
    pub fn load_obj(path: &Path, scale: f32) -> Result<Mesh, MeshError> {
        let bytes = skin_io::read_input_file(path, MAX_OBJ_FILE_BYTES)
            .map_err(|e| MeshError::File(Box::new(e)))?;
        Mesh::from_obj_bytes(&bytes, path, scale)
    }

    /// [`Mesh::load_obj`] from the bytes of an OBJ file; `label` names it in errors. Every line is
    /// checked first (UTF-8 text, numbers, finite coordinates within [`MAX_COORDINATE_MM`] after
    /// `scale`, face indices that refer to an element defined before them), so an error names the
    /// line, and tobj only ever sees well-formed input.
    pub fn from_obj_bytes(bytes: &[u8], label: &Path, scale: f32) -> Result<Mesh, MeshError> {
        if !(scale.is_finite() && scale > 0.0) {
            return Err(MeshError::Parameter {
                generator: "obj",
                parameter: "scale",
                value: scale.to_string(),
                message: "must be finite and > 0",
            });
        }
        check_obj_lines(bytes, label, scale)?;
        let err = |message: String| MeshError::Obj {
            path: label.to_path_buf(),
            message,
        };
        let (models, _materials) = tobj::load_obj_buf(
            &mut std::io::Cursor::new(bytes),
            &tobj::GPU_LOAD_OPTIONS,
            |_| Ok(Default::default()),
        )
        .map_err(|e| err(e.to_string()))?;
        let mut mesh = Mesh::default();
        let mut has_normals = true;
        for model in models.iter().filter(|m| !m.mesh.indices.is_empty()) {
            let m = &model.mesh;
            let base = mesh.positions.len() as u32;
            let count = m.positions.len() / 3;
            if m.texcoords.len() != count * 2 {
                return Err(err(format!(
                    "object '{}' has no texture coordinates (vt) on every vertex; \
                     texture-space diffusion needs UVs",
                    model.name
                )));
            }
            has_normals &= m.normals.len() == count * 3;
            mesh.positions.extend(
                m.positions
                    .chunks_exact(3)
                    .map(|p| [p[0] * scale, p[1] * scale, p[2] * scale]),
            );
            mesh.uvs
                .extend(m.texcoords.chunks_exact(2).map(|t| [t[0], t[1]]));
            if m.normals.len() == count * 3 {
                mesh.normals.extend(m.normals.chunks_exact(3).map(|n| {
                    Vec3::new(n[0], n[1], n[2])
                        .try_normalize()
                        .unwrap_or(Vec3::Z)
                        .to_array()
                }));
            }
            mesh.indices.extend(m.indices.iter().map(|&i| i + base));
        }
        if mesh.indices.is_empty() {
            return Err(err(
                "the file has no triangles (no face with 3 or more vertices)".into(),
            ));
        }
        mesh.tangents = vec![[1.0, 0.0, 0.0, 1.0]; mesh.positions.len()];
        if !has_normals {
            mesh.normals = vec![[0.0, 0.0, 1.0]; mesh.positions.len()];
        }
        mesh.validate(label)?;
        if !has_normals {
            mesh.compute_normals();
        }
        mesh.compute_tangents();
        Ok(mesh)
    }

    /// A UV sphere of `radius` mm centred at the origin, `segments` around y and `rings` from pole
    /// to pole. u = 0.5 + phi / 2pi with phi = 0 facing +z (seam at the back, -z), v = 1 at +y.
    pub fn sphere(radius: f32, segments: u32, rings: u32) -> Result<Mesh, MeshError> {
        check_positive("sphere", "radius", radius)?;
        check_count("sphere", "segments", segments, 3)?;
        check_count("sphere", "rings", rings, 2)?;
        let mut mesh = grid(segments, rings, true, |s, t| {
            let d = sphere_dir(s, t);
            let pos = d * radius;
            (pos, Vec2::new(s, 1.0 - t))
        });
        mesh.normals = mesh
            .positions
            .iter()
            .map(|p| Vec3::from(*p).normalize().into())
            .collect();
        mesh.compute_tangents();
        Ok(mesh)
    }

    /// A flat plane in z = 0 facing +z, `size = [w, h]` mm centred at the origin, subdivided into
    /// `segments` quads per side (so it can be deformed). UV: u = 0.5 + su x / w, v = 0.5 + sv y / h
    /// with `uv_scale = [su, sv]`: su = 2 maps u twice as fast along x as su = 1. With su, sv >= 1 the
    /// UV square [0,1]^2 lies on the plane, so texture space is fully used (no empty texels); with
    /// [1, 1] it covers the plane exactly.
    pub fn plane(size: [f32; 2], uv_scale: [f32; 2], segments: u32) -> Result<Mesh, MeshError> {
        check_positive("plane", "size[0]", size[0])?;
        check_positive("plane", "size[1]", size[1])?;
        check_positive("plane", "uv_scale[0]", uv_scale[0])?;
        check_positive("plane", "uv_scale[1]", uv_scale[1])?;
        check_count("plane", "segments", segments, 1)?;
        let [w, h] = size;
        let mut mesh = grid(segments, segments, false, |s, t| {
            let (x, y) = ((s - 0.5) * w, (0.5 - t) * h);
            let uv = Vec2::new(0.5 + uv_scale[0] * x / w, 0.5 + uv_scale[1] * y / h);
            (Vec3::new(x, y, 0.0), uv)
        });
        mesh.normals = vec![[0.0, 0.0, 1.0]; mesh.positions.len()];
        mesh.compute_tangents();
        Ok(mesh)
    }

    /// A box `size = [w, h]` mm in x, y and `thickness` mm in z, centred at the origin, with flat
    /// normals per face. UV layout (u right, v up):
    ///
    /// ```text
    ///  v 1.00 +------------------+  +------------------+
    ///         |  front (z = +T/2) |  |  back (z = -T/2)  |   front: u in [0, 0.48], v in [0.12, 1]
    ///         |  seen from +z     |  |  same (x, y) map  |   back:  u in [0.52, 1], v in [0.12, 1]
    ///  v 0.12 +------------------+  +------------------+
    ///  v 0.08 | top  | bottom | right (+x) | left (-x) |     sides: v in [0, 0.08], u quarters
    ///  v 0.00 +------+--------+------------+-----------+
    /// ```
    ///
    /// A front point at (x, y) has u_f = 0.48 (x / w + 0.5), v = 0.12 + 0.88 (y / h + 0.5); the back point
    /// behind it has the same v and u_b = u_f + 0.52, so light through the slab arrives from a known place.
    pub fn slab(size: [f32; 2], thickness: f32, segments: u32) -> Result<Mesh, MeshError> {
        check_positive("slab", "size[0]", size[0])?;
        check_positive("slab", "size[1]", size[1])?;
        check_positive("slab", "thickness", thickness)?;
        check_count("slab", "segments", segments, 1)?;
        let [w, h] = size;
        let ht = 0.5 * thickness;
        let face_v = |y: f32| 0.12 + 0.88 * (y / h + 0.5);
        let front_u = |x: f32| 0.48 * (x / w + 0.5);
        let side = |k: f32, a: f32, b: f32| Vec2::new(0.25 * k + 0.24 * a, 0.08 * b);
        let mut mesh = Mesh::default();
        let faces: [(Vec3, Mesh); 6] = [
            // (outward normal, grid): s runs "right", t "down" seen from outside (see `grid`).
            (
                Vec3::Z,
                grid(segments, segments, false, |s, t| {
                    let (x, y) = ((s - 0.5) * w, (0.5 - t) * h);
                    (Vec3::new(x, y, ht), Vec2::new(front_u(x), face_v(y)))
                }),
            ),
            (
                Vec3::NEG_Z,
                grid(segments, segments, false, |s, t| {
                    let (x, y) = ((0.5 - s) * w, (0.5 - t) * h);
                    (
                        Vec3::new(x, y, -ht),
                        Vec2::new(0.52 + front_u(x), face_v(y)),
                    )
                }),
            ),
            (
                Vec3::Y,
                grid(segments, 1, false, |s, t| {
                    let (x, z) = ((s - 0.5) * w, (t - 0.5) * thickness);
                    (Vec3::new(x, 0.5 * h, z), side(0.0, s, t))
                }),
            ),
            (
                Vec3::NEG_Y,
                grid(segments, 1, false, |s, t| {
                    let (x, z) = ((s - 0.5) * w, (0.5 - t) * thickness);
                    (Vec3::new(x, -0.5 * h, z), side(1.0, s, t))
                }),
            ),
            (
                Vec3::X,
                grid(1, segments, false, |s, t| {
                    let (y, z) = ((0.5 - t) * h, (0.5 - s) * thickness);
                    (Vec3::new(0.5 * w, y, z), side(2.0, t, s))
                }),
            ),
            (
                Vec3::NEG_X,
                grid(1, segments, false, |s, t| {
                    let (y, z) = ((0.5 - t) * h, (s - 0.5) * thickness);
                    (Vec3::new(-0.5 * w, y, z), side(3.0, t, s))
                }),
            ),
        ];
        for (normal, mut face) in faces {
            face.normals = vec![normal.into(); face.positions.len()];
            mesh.append(face);
        }
        mesh.compute_tangents();
        Ok(mesh)
    }

    /// The procedural default head: a deformed ellipsoid (150 x 200 x 180 mm: x width, y height,
    /// z depth) facing +z with a nose bump, and two thin ear-like flaps (3 mm thick, 50 mm tall,
    /// 30 mm wide, flattened ellipsoids) on the sides, tilted 30 degrees back from the head so light
    /// from behind passes through them. Every part is closed. UV islands: the head in
    /// v in [0, 0.72] (u = longitude, seam at the back), the right ear (+x) in u in [0.02, 0.48] and the
    /// left ear in u in [0.52, 0.98], both in v in [0.765, 0.985]; each ear island holds its two
    /// faces side by side (orthographic projection onto the flap plane, 0.0044 UV per mm).
    pub fn procedural_head() -> Mesh {
        const SEMI: Vec3 = Vec3::new(75.0, 100.0, 90.0);
        let mut mesh = grid(128, 64, true, |s, t| {
            let d = sphere_dir(s, t);
            let mut p = d * SEMI;
            // Nose: an anisotropic Gaussian bump on the front (d.z > 0), a little below the equator.
            if d.z > 0.0 {
                let g = (-(d.x * d.x) / (2.0 * 0.07 * 0.07)
                    - (d.y + 0.08) * (d.y + 0.08) / (2.0 * 0.14 * 0.14))
                    .exp();
                p.z += 22.0 * g * d.z;
            }
            (p, Vec2::new(s, 0.72 * (1.0 - t)))
        });
        for (side, u0) in [(1.0f32, 0.02f32), (-1.0, 0.52)] {
            mesh.append(ear_flap(side, u0));
        }
        mesh.compute_normals();
        mesh.compute_tangents();
        mesh
    }

    /// A copy deformed by `deformation` at parameter `t` (0 = undeformed), with normals transformed
    /// by the inverse transpose of the deformation's Jacobian (exact, and keeps hard edges hard) and
    /// tangents recomputed from the UVs.
    pub fn deformed(&self, deformation: &Deformation, t: f32) -> Result<Mesh, MeshError> {
        let b = self.bounds();
        let c = Vec3::from(b.center());
        let map: Box<dyn Fn(Vec3) -> (Vec3, Mat3)> = match *deformation {
            Deformation::Stretch { amplitude } => {
                let k = 1.0 + amplitude * t;
                if !(k.is_finite() && k > 0.0) {
                    return Err(MeshError::Parameter {
                        generator: "stretch deformation",
                        parameter: "amplitude * t",
                        value: (amplitude * t).to_string(),
                        message: "1 + amplitude t must be finite and > 0",
                    });
                }
                Box::new(move |p| {
                    let q = Vec3::new(c.x + (p.x - c.x) * k, p.y, p.z);
                    (q, Mat3::from_diagonal(Vec3::new(k, 1.0, 1.0)))
                })
            }
            Deformation::Bend { amplitude } => {
                let angle = amplitude * t;
                if !angle.is_finite() || angle.abs() > std::f32::consts::TAU {
                    return Err(MeshError::Parameter {
                        generator: "bend deformation",
                        parameter: "amplitude * t",
                        value: angle.to_string(),
                        message: "the bend angle must be finite and at most 2 pi radians",
                    });
                }
                if angle.abs() < 1e-6 {
                    Box::new(|p| (p, Mat3::IDENTITY))
                } else if !(b.size()[0].is_finite() && b.size()[0] > 0.0) {
                    return Err(MeshError::Parameter {
                        generator: "bend deformation",
                        parameter: "mesh x extent",
                        value: b.size()[0].to_string(),
                        message: "bending needs a mesh with a positive extent along x",
                    });
                } else {
                    let r = b.size()[0] / angle;
                    // (x, z) -> ((r + z) sin(x / r), (r + z) cos(x / r) - r), relative to the centre:
                    // arc length along z = 0 equals x, so the bend is isometric there.
                    Box::new(move |p| {
                        let (x, z) = (p.x - c.x, p.z - c.z);
                        let (s, co) = (x / r).sin_cos();
                        let q = Vec3::new(c.x + (r + z) * s, p.y, c.z + (r + z) * co - r);
                        let dx = Vec3::new((r + z) / r * co, 0.0, -(r + z) / r * s);
                        let dz = Vec3::new(s, 0.0, co);
                        (q, Mat3::from_cols(dx, Vec3::Y, dz))
                    })
                }
            }
        };
        let mut out = self.clone();
        for i in 0..out.positions.len() {
            let (q, jac) = map(Vec3::from(self.positions[i]));
            out.positions[i] = q.into();
            let n = jac.inverse().transpose() * Vec3::from(self.normals[i]);
            out.normals[i] = n.try_normalize().unwrap_or(Vec3::Z).into();
        }
        out.compute_tangents();
        Ok(out)
    }

    /// Appends another mesh (indices offset).
    pub fn append(&mut self, other: Mesh) {
        let base = self.positions.len() as u32;
        self.positions.extend(other.positions);
        self.normals.extend(other.normals);
        self.uvs.extend(other.uvs);
        self.tangents.extend(other.tangents);
        self.indices
            .extend(other.indices.into_iter().map(|i| i + base));
    }
}

/// Direction on the unit sphere for grid parameters s (longitude, s = 0.5 faces +z) and t (t = 0
/// at +y): d = (sin th sin ph, cos th, sin th cos ph), ph = 2 pi (s - 0.5), th = pi t.
/// The line-by-line check of an OBJ before tobj assembles it (see [`Mesh::from_obj_bytes`]):
/// text, numbers, finite coordinates in range after `scale`, and face indices (1-based, or negative
/// = relative to the end) that refer to an element defined before them, as the OBJ format says.
fn check_obj_lines(bytes: &[u8], label: &Path, scale: f32) -> Result<(), MeshError> {
    let at = |line: usize, message: String| MeshError::ObjLine {
        path: label.to_path_buf(),
        line,
        message,
    };
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let line = 1 + bytes[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        at(
            line,
            "is not UTF-8 text (an OBJ file is text; is this a binary file?)".into(),
        )
    })?;
    let number = |word: &str, what: &str| -> Result<f32, String> {
        word.parse::<f32>()
            .map_err(|_| format!("{what} '{word}' is not a number"))
    };
    // Elements defined so far: positions, texture coordinates, normals.
    let mut counts = [0usize; 3];
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        let mut words = line.split_whitespace();
        let Some(key) = words.next() else { continue };
        let values: Vec<&str> = words.collect();
        let result = match key {
            "v" => check_obj_position(&values, scale, &number).map(|()| counts[0] += 1),
            "vt" => check_obj_numbers(&values, 2, "texture coordinate", &number)
                .map(|()| counts[1] += 1),
            "vn" => check_obj_numbers(&values, 3, "normal", &number).map(|()| counts[2] += 1),
            "f" | "l" => values
                .iter()
                .try_for_each(|corner| check_obj_corner(corner, counts)),
            _ => Ok(()),
        };
        result.map_err(|message| at(n, message))?;
    }
    Ok(())
}

/// `v x y z [w | r g b]`: finite, and within [`MAX_COORDINATE_MM`] after `/ w` and `* scale`.
fn check_obj_position(
    values: &[&str],
    scale: f32,
    number: &dyn Fn(&str, &str) -> Result<f32, String>,
) -> Result<(), String> {
    if !matches!(values.len(), 3 | 4 | 6) {
        return Err(format!(
            "a position has 3 numbers (4 with w, 6 with a colour), found {}",
            values.len()
        ));
    }
    let mut p = [0.0f32; 3];
    for (c, word) in p.iter_mut().zip(values) {
        *c = number(word, "coordinate")?;
    }
    if values.len() == 4 {
        let w = number(values[3], "w")?;
        if !(w.is_finite() && w != 0.0) {
            return Err(format!("position w = {w} must be finite and non-zero"));
        }
        p = p.map(|c| c / w);
    }
    if !p.iter().all(|c| c.is_finite()) {
        return Err(format!("position {p:?} is not finite (NaN or infinite)"));
    }
    let mm = p.map(|c| c as f64 * scale as f64);
    if mm.iter().any(|c| c.abs() > MAX_COORDINATE_MM as f64) {
        return Err(format!(
            "position {p:?} (times scale {scale}: {mm:?} mm) is out of range: coordinates are at \
             most {MAX_COORDINATE_MM:e} mm (1 km)"
        ));
    }
    Ok(())
}

/// `vt u v [w]` (`count` = 2) or `vn x y z` (`count` = 3): that many finite numbers first.
fn check_obj_numbers(
    values: &[&str],
    count: usize,
    what: &str,
    number: &dyn Fn(&str, &str) -> Result<f32, String>,
) -> Result<(), String> {
    if values.len() < count {
        return Err(format!(
            "a {what} has {count} numbers, found {}",
            values.len()
        ));
    }
    for word in &values[..count] {
        let v = number(word, what)?;
        if !v.is_finite() {
            return Err(format!("{what} value {v} is not finite"));
        }
    }
    Ok(())
}

/// One face corner `v`, `v/vt`, `v//vn` or `v/vt/vn`: each index refers to an element defined
/// before this line (`counts` = positions, texture coordinates, normals so far).
fn check_obj_corner(corner: &str, counts: [usize; 3]) -> Result<(), String> {
    const WHAT: [&str; 3] = ["vertex", "texture coordinate", "normal"];
    const PLURAL: [&str; 3] = ["vertices", "texture coordinates", "normals"];
    let parts: Vec<&str> = corner.split('/').collect();
    if parts.len() > 3 {
        return Err(format!(
            "face corner '{corner}' has more than 3 indices (v/vt/vn)"
        ));
    }
    if parts[0].is_empty() {
        return Err(format!("face corner '{corner}' has no vertex index"));
    }
    for (k, part) in parts.iter().enumerate().filter(|(_, p)| !p.is_empty()) {
        let (what, count) = (WHAT[k], counts[k]);
        let index: i64 = part.parse().map_err(|_| {
            format!("face corner '{corner}': {what} index '{part}' is not an integer in range")
        })?;
        let ok = match index {
            0 => {
                return Err(format!(
                    "face corner '{corner}': {what} index 0 (OBJ indices start at 1)"
                ))
            }
            i if i > 0 => i as u64 <= count as u64,
            i => i.unsigned_abs() <= count as u64,
        };
        if !ok {
            let defined = if count == 1 {
                format!("1 {what} is")
            } else {
                format!("{count} {} are", PLURAL[k])
            };
            return Err(format!(
                "face corner '{corner}': {what} index {index} is out of range: {defined} defined \
                 before this line"
            ));
        }
    }
    Ok(())
}

fn sphere_dir(s: f32, t: f32) -> Vec3 {
    let (sp, cp) = (std::f32::consts::TAU * (s - 0.5)).sin_cos();
    // Exact poles, so every pole vertex has bit-identical coordinates (normal welding, culling).
    let (st, ct) = match t {
        0.0 => (0.0, 1.0),
        1.0 => (0.0, -1.0),
        _ => (std::f32::consts::PI * t).sin_cos(),
    };
    Vec3::new(st * sp, ct, st * cp)
}

/// One ear-like flap: a flattened ellipsoid (semi-axes 15 mm across, 25 mm tall, 1.5 mm thick) on
/// the `side` (+1 = +x) of the head, whose two faces map orthographically into a UV island at u0.
fn ear_flap(side: f32, u0: f32) -> Mesh {
    let tilt = 30f32.to_radians();
    // Across-flap axis points outward and back; the thin axis is the flap's outward normal.
    let across = Vec3::new(side * tilt.sin(), 0.0, -tilt.cos());
    let thin = Vec3::new(side * tilt.cos(), 0.0, tilt.sin());
    let center = Vec3::new(side * 72.0, -5.0, -10.0) + across * 13.0;
    let (a, b, c) = (15.0, 25.0, 1.5);
    const UV_PER_MM: f32 = 0.0044;
    let mut mesh = Mesh::default();
    for (face, offset) in [(1.0f32, 0.115f32), (-1.0, 0.345)] {
        // Hemisphere around +thin (face = 1) or -thin: polar angle from the pole to the rim. Both
        // halves use the same azimuth and an exact rim (cos = 0), so rim vertices coincide bit for
        // bit and `compute_normals` welds them.
        let mut part = grid(48, 12, true, |s, t| {
            let (st, ct) = if t == 1.0 {
                (1.0, 0.0)
            } else {
                (std::f32::consts::FRAC_PI_2 * t).sin_cos()
            };
            let (sp, cp) = (std::f32::consts::TAU * s).sin_cos();
            let (x, y, z) = (st * cp, st * sp, ct * face);
            let p = center + across * (a * x) + Vec3::Y * (b * y) + thin * (c * z);
            // Mirror the inner face so that each face reads unmirrored from its own side.
            let uv = Vec2::new(
                u0 + offset + UV_PER_MM * a * x * side * face,
                0.875 + UV_PER_MM * b * y,
            );
            (p, uv)
        });
        if face < 0.0 {
            // Same parameterisation seen from the other side: reverse the winding.
            for t in part.indices.chunks_exact_mut(3) {
                t.swap(1, 2);
            }
        }
        mesh.append(part);
    }
    orient_outward(&mut mesh);
    mesh
}

/// Flips the winding of a closed mesh whose signed volume is negative.
fn orient_outward(mesh: &mut Mesh) {
    if mesh.signed_volume() < 0.0 {
        for t in mesh.indices.chunks_exact_mut(3) {
            t.swap(1, 2);
        }
    }
}

/// A (nu x nv)-quad grid over (s, t) in [0,1]^2. `f(s, t)` gives position and uv; s must run
/// "right" and t "down" as seen from outside, so that (a, d, c), (a, c, b) is counter-clockwise.
/// With `wrap_s` the last column reuses the positions of the first (bit-identical seam). Triangles
/// with two coincident corners (poles) are dropped. Normals and tangents are left zero.
fn grid(nu: u32, nv: u32, wrap_s: bool, f: impl Fn(f32, f32) -> (Vec3, Vec2)) -> Mesh {
    let mut mesh = Mesh::default();
    for j in 0..=nv {
        for i in 0..=nu {
            let (s, t) = (i as f32 / nu as f32, j as f32 / nv as f32);
            let (mut p, uv) = f(s, t);
            if wrap_s && i == nu {
                p = f(0.0, t).0;
            }
            mesh.positions.push(p.into());
            mesh.uvs.push(uv.into());
        }
    }
    let n = mesh.positions.len();
    mesh.normals = vec![[0.0; 3]; n];
    mesh.tangents = vec![[0.0; 4]; n];
    let id = |i: u32, j: u32| j * (nu + 1) + i;
    for j in 0..nv {
        for i in 0..nu {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            for tri in [[a, d, c], [a, c, b]] {
                let p = tri.map(|k| mesh.positions[k as usize]);
                if p[0] != p[1] && p[1] != p[2] && p[0] != p[2] {
                    mesh.indices.extend(tri);
                }
            }
        }
    }
    mesh
}

fn check_positive(
    generator: &'static str,
    parameter: &'static str,
    v: f32,
) -> Result<(), MeshError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(MeshError::Parameter {
            generator,
            parameter,
            value: v.to_string(),
            message: "must be finite and > 0",
        })
    }
}

fn check_count(
    generator: &'static str,
    parameter: &'static str,
    v: u32,
    min: u32,
) -> Result<(), MeshError> {
    if (min..=4096).contains(&v) {
        Ok(())
    } else {
        Err(MeshError::Parameter {
            generator,
            parameter,
            value: v.to_string(),
            message: "segment count out of range",
        })
    }
}
