//! Lookup tables for the specular model (GPU Gems 3 ch. 14, "Specular Surface Reflectance"),
//! uploaded as `R16_SFLOAT` textures (16-bit floats: their linear filtering is required of every
//! Vulkan device, unlike 32-bit floats').
//!
//! Both tables put texels on both ends of their range: texel `(i, j)` holds the value at
//! `x = i / (width - 1)`, `m = j / (height - 1)`, row `j = 0` first in memory. A value x is read at
//! texture coordinate `(x (width - 1) + 0.5) / width` ([`table_coord`], `table_coord` in
//! `lighting.glsl`) with linear filtering, so the ends (the Beckmann peak at N.H = 1, normal
//! incidence) are looked up exactly, not clamped half a texel short. [`Table2D::lookup`] does what
//! the shaders do.
//!
//! * [`beckmann_table`]: `PH(N.H, m) = e^(-tan^2 a / m^2) / (m^2 cos^4 a)` (REFERENCE.md section 3),
//!   stored as the book does, `0.5 PH^0.1` ([`encode_beckmann`]; the shader undoes it,
//!   `PH = (2 t)^10`). The tenth root flattens the peak, so linear filtering keeps it: at
//!   [`BECKMANN_WIDTH`] x [`BECKMANN_HEIGHT`] texels and after f16 rounding the peak (N.H > 0.996)
//!   is within 1 % of PH for m >= 0.1 (tested). Like the book, PH has no 1/pi, so
//!   `int PH (N.H) dw_h = pi` (not 1).
//! * [`rho_dt_table`]: `rho_dt(N.L, m) = 1 - int f_r(L, V) (N.V) dw_V` with the Kelemen / Szirmay-Kalos
//!   `f_r = PH(N.H) F(H.V) / |L + V|^2`, Schlick F0 = 0.028, and rho_s = 1. The shader's diffuse
//!   transmission factor for a specular weight rho_s is `1 - rho_s (1 - rho_dt)`
//!   ([`diffuse_transmission`]). Because the book's PH has no 1/pi, the specular albedo with rho_s = 1
//!   reaches pi F at grazing angles, so this table spans [1 - pi, 1], not [0, 1]; with skin's
//!   rho_s = 0.18 the transmission factor stays within [0, 1] (tested).

use std::f64::consts::PI;

/// Schlick's F0 for skin (eta = 1.4), GPU Gems 3 ch. 14.
pub const SKIN_F0: f64 = 0.028;

#[derive(Debug, thiserror::Error)]
pub enum TableError {
    #[error("table {table}: {parameter} = {value} is out of range {range}")]
    OutOfRange {
        table: &'static str,
        parameter: &'static str,
        value: u32,
        range: &'static str,
    },
}

/// Beckmann table texels along N.H (the peak needs them: see the module docs).
pub const BECKMANN_WIDTH: u32 = 512;
/// Beckmann table texels along m.
pub const BECKMANN_HEIGHT: u32 = 128;
/// rho_dt table texels per side (it is smooth in both N.L and m).
pub const RHO_DT_SIZE: u32 = 32;

/// The value at texel `i` of `n` along a table axis: `i / (n - 1)` (both ends are texel centres).
pub fn texel_value(i: u32, n: u32) -> f64 {
    i as f64 / (n - 1) as f64
}

/// The texture coordinate at which a table axis of `n` texels holds `x` in [0, 1]:
/// `(x (n - 1) + 0.5) / n`.
pub fn table_coord(x: f32, n: u32) -> f32 {
    (x.clamp(0.0, 1.0) * (n - 1) as f32 + 0.5) / n as f32
}

/// A 2D `f32` table, row-major, `data[j * width + i]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Table2D {
    pub width: u32,
    pub height: u32,
    pub data: Vec<f32>,
}

impl Table2D {
    pub fn at(&self, i: u32, j: u32) -> f32 {
        self.data[(j * self.width + i) as usize]
    }

    /// The stored value at (x, m) in [0, 1]^2, as the shaders read it: bilinear at
    /// ([`table_coord`] x, [`table_coord`] m).
    pub fn lookup(&self, x: f32, m: f32) -> f32 {
        self.sample(table_coord(x, self.width), table_coord(m, self.height))
    }

    /// The table as the device holds it: every value rounded to a 16-bit float.
    pub fn rounded_to_f16(&self) -> Table2D {
        Table2D {
            data: self
                .data
                .iter()
                .map(|v| half::f16::from_f32(*v).to_f32())
                .collect(),
            ..self.clone()
        }
    }

    /// Bilinear sample at texture coordinates (x, y) in [0,1]^2 with clamp-to-edge, as a GPU
    /// sampler does (see [`Table2D::lookup`] for values of N.H and m).
    pub fn sample(&self, x: f32, y: f32) -> f32 {
        let fx = (x * self.width as f32 - 0.5).clamp(0.0, (self.width - 1) as f32);
        let fy = (y * self.height as f32 - 0.5).clamp(0.0, (self.height - 1) as f32);
        let (i0, j0) = (fx.floor() as u32, fy.floor() as u32);
        let (i1, j1) = ((i0 + 1).min(self.width - 1), (j0 + 1).min(self.height - 1));
        let (tx, ty) = (fx - i0 as f32, fy - j0 as f32);
        let row = |j| self.at(i0, j) * (1.0 - tx) + self.at(i1, j) * tx;
        row(j0) * (1.0 - ty) + row(j1) * ty
    }

    /// Little-endian bytes for an `R16_SFLOAT` upload (each value rounded to the nearest f16).
    pub fn to_f16_bytes(&self) -> Vec<u8> {
        self.data
            .iter()
            .flat_map(|f| half::f16::from_f32(*f).to_le_bytes())
            .collect()
    }
}

/// The book's Beckmann distribution without 1/pi: `PH = e^(-tan^2 a / m^2) / (m^2 cos^4 a)` with
/// `cos a = ndoth`. Zero for `ndoth <= 0`.
pub fn beckmann_ph(ndoth: f64, m: f64) -> f64 {
    if ndoth <= 0.0 || m <= 0.0 {
        return 0.0;
    }
    let c2 = ndoth * ndoth;
    let tan2 = (1.0 - c2) / c2;
    (-tan2 / (m * m)).exp() / (m * m * c2 * c2)
}

/// The book's storage of PH: `0.5 PH^0.1` (GPU Gems 3 ch. 14.3.1).
pub fn encode_beckmann(ph: f64) -> f64 {
    0.5 * ph.max(0.0).powf(0.1)
}

/// PH from its stored value `t`: `(2 t)^10` (`beckmann()` in `lighting.glsl`).
pub fn decode_beckmann(t: f32) -> f32 {
    (2.0 * t.max(0.0)).powi(10)
}

/// Schlick's Fresnel approximation `F0 + (1 - F0)(1 - cos)^5`.
pub fn schlick(cos: f64, f0: f64) -> f64 {
    f0 + (1.0 - f0) * (1.0 - cos.clamp(0.0, 1.0)).powi(5)
}

/// The Kelemen / Szirmay-Kalos specular BRDF of REFERENCE.md section 3 with rho_s = 1:
/// `PH(N.H) F(H.V) / |L + V|^2` (N = +z; L, V unit vectors).
pub fn ks_specular_brdf(l: [f64; 3], v: [f64; 3], m: f64, f0: f64) -> f64 {
    if l[2] <= 0.0 || v[2] <= 0.0 {
        return 0.0;
    }
    let h = [l[0] + v[0], l[1] + v[1], l[2] + v[2]];
    let hh = h[0] * h[0] + h[1] * h[1] + h[2] * h[2];
    if hh <= 0.0 {
        return 0.0;
    }
    let inv = 1.0 / hh.sqrt();
    let ndoth = h[2] * inv;
    let hdotv = (h[0] * v[0] + h[1] * v[1] + h[2] * v[2]) * inv;
    beckmann_ph(ndoth, m) * schlick(hdotv, f0) / hh
}

/// `int f_r(L, V) (N.V) dw_V` for `N.L = ndotl` (rho_s = 1), by a deterministic midpoint grid of
/// `nu x nphi` points (half of them, by symmetry) in Beckmann-sampling coordinates: `tan^2 a = -m^2 ln(1 - u)`, `phi = 2 pi w` has
/// the solid-angle density `PH cos a / pi` over half vectors H, and `dw_V = 4 (V.H) dw_H` for the
/// mirrored `V = 2 (L.H) H - L`. With `|L + V|^2 = 4 (L.H)^2` the estimator of each point is
/// `pi F(L.H) (N.V) / ((L.H) cos a)`: smooth, so the grid converges fast even for small m.
pub fn specular_albedo(ndotl: f64, m: f64, f0: f64, nu: u32, nphi: u32) -> f64 {
    let x = ndotl.clamp(1e-6, 1.0);
    let l = [(1.0 - x * x).max(0.0).sqrt(), 0.0, x];
    let mut sum = 0.0;
    for iu in 0..nu {
        let u = (iu as f64 + 0.5) / nu as f64;
        let tan2 = -m * m * (1.0 - u).ln();
        let cos_a = 1.0 / (1.0 + tan2).sqrt();
        let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
        // L lies in the xz-plane, so the integrand is even in phi: integrate [0, pi] and double.
        for ip in 0..nphi.div_ceil(2) {
            let phi = PI * (ip as f64 + 0.5) / nphi.div_ceil(2) as f64;
            let h = [sin_a * phi.cos(), sin_a * phi.sin(), cos_a];
            let lh = l[0] * h[0] + l[1] * h[1] + l[2] * h[2];
            if lh <= 0.0 {
                continue;
            }
            let nv = 2.0 * lh * h[2] - l[2];
            if nv <= 0.0 {
                continue;
            }
            sum += PI * schlick(lh, f0) * nv / (lh * cos_a);
        }
    }
    sum / (nu as f64 * nphi.div_ceil(2) as f64)
}

/// The diffuse transmission factor the shaders apply for specular weight `rho_s`:
/// `1 - rho_s int f_r cos = 1 - rho_s (1 - rho_dt)`, read from [`rho_dt_table`], and clamped at 0
/// (`rho_dt()` in `lighting.glsl`): the lobe's albedo reaches pi F at grazing angles, more than
/// 1 / rho_s once rho_s > 1 / pi.
pub fn diffuse_transmission(rho_dt: &Table2D, n_dot: f32, m: f32, rho_s: f32) -> f32 {
    (1.0 - rho_s * (1.0 - rho_dt.lookup(n_dot, m))).max(0.0)
}

/// The final pass's exit factor (`shaders/final.frag`): [`diffuse_transmission`] at N.V divided by
/// its cosine-weighted hemispherical mean `1 - rho_s * lobe_mean_albedo`
/// ([`crate::material::ResolvedMaterial::exit_lobe_albedo`]), so that it shapes the exitance over
/// directions and sends all of it out: the profile's Rd already counts only the light that left.
pub fn exit_transmission(
    rho_dt: &Table2D,
    n_dot_v: f32,
    m: f32,
    rho_s: f32,
    lobe_mean_albedo: f32,
) -> f32 {
    diffuse_transmission(rho_dt, n_dot_v, m, rho_s) / (1.0 - rho_s * lobe_mean_albedo).max(1e-3)
}

fn check_size(table: &'static str, size: u32) -> Result<(), TableError> {
    if (2..=4096).contains(&size) {
        Ok(())
    } else {
        Err(TableError::OutOfRange {
            table,
            parameter: "size",
            value: size,
            range: "2..=4096",
        })
    }
}

/// Fills a `width x height` table with `f(x, m)` at the texels' values ([`texel_value`]), rows
/// split across threads.
fn fill(width: u32, height: u32, f: impl Fn(f64, f64) -> f64 + Sync) -> Table2D {
    let mut data = vec![0.0f32; (width * height) as usize];
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let rows_per = (height as usize).div_ceil(threads);
    std::thread::scope(|s| {
        for (chunk_index, chunk) in data.chunks_mut(rows_per * width as usize).enumerate() {
            let f = &f;
            s.spawn(move || {
                for (k, v) in chunk.iter_mut().enumerate() {
                    let j = chunk_index * rows_per + k / width as usize;
                    let i = k % width as usize;
                    let x = texel_value(i as u32, width);
                    let m = texel_value(j as u32, height);
                    *v = f(x, m) as f32;
                }
            });
        }
    });
    Table2D {
        width,
        height,
        data,
    }
}

/// Beckmann table, `width x height` texels over N.H in [0,1] (x) and m in [0,1] (y), holding
/// [`encode_beckmann`]`(PH)`. Row m = 0, where PH is a delta, holds the values at half a row's
/// step (scenes keep m >= 0.01, above the first row).
pub fn beckmann_table(width: u32, height: u32) -> Result<Table2D, TableError> {
    check_size("beckmann", width)?;
    check_size("beckmann", height)?;
    let m_floor = 0.5 * texel_value(1, height);
    Ok(fill(width, height, |x, m| {
        encode_beckmann(beckmann_ph(x, m.max(m_floor)))
    }))
}

/// `rho_dt(N.L, m)` table, `size x size` texels over N.L in [0,1] (x) and m in [0,1] (y), with
/// F0 = 0.028, rho_s = 1, and a 64 x 128 quadrature grid per texel ([`specular_albedo`]).
pub fn rho_dt_table(size: u32) -> Result<Table2D, TableError> {
    check_size("rho_dt", size)?;
    Ok(fill(size, size, |x, m| {
        1.0 - specular_albedo(x, m, SKIN_F0, 64, 128)
    }))
}
