//! Stacks of layers combined in the frequency domain (Donner & Jensen 2005; REFERENCE.md section 1).
//!
//! Each layer is a [`Slab`] (multipole). Its profiles are radially symmetric, so their 2D Fourier
//! transforms are Hankel transforms of order 0 and are known in closed form
//! ([`Slab::reflectance_k`]). For layer 1 over layer 2, per frequency k (never pointwise in r):
//!
//! ```text
//! den  = 1 - R2+ R1-
//! R12+ = R1+ + T1+ R2+ T1- / den        T12+ = T1+ T2+ / den
//! R12- = R2- + T2- R1- T2+ / den        T12- = T2- T1- / den
//! ```
//!
//! (+: light going down, entering from the top; -: going up, entering from the bottom, i.e. the
//! slab with its boundaries swapped.) The stack is folded from the top. The spatial result is
//! R(r) = R1+(r) (the top slab's multipole, exact) + H^-1[R+(k) - R1+(k)](r), and
//! T(r) = H^-1[T+(k)](r), by [`crate::hankel`] quadrature. Totals are the exact k = 0 values.
//! Where a profile falls below ten times the rounding of the quadrature's sum, its tail is noise
//! of either sign (about 1e-19 / mm^2): it is set to zero from there on, so profiles are
//! non-negative and decrease monotonically.
//!
//! Boundaries: layer i (index eta_i) has top eta_i / eta_(i-1) and bottom eta_i / eta_(i+1), with
//! air (1) above the first and below the last layer. A layer's optional `roughness` makes its top
//! boundary [`Boundary::Rough`]. Zero-thickness layers are the identity (R = 0, T = delta) and are
//! removed before boundaries are assigned. Only the last layer may be semi-infinite.

use crate::hankel::{self, Quadrature};
use crate::{radius_grid, Boundary, Error, Medium, Result, Rgb, Slab, GRID_R_MAX};
use std::path::Path;

/// One layer of a stack. `thickness_mm = f64::INFINITY` is semi-infinite (last layer only);
/// `medium.eta` is the layer's absolute index of refraction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layer {
    pub medium: Medium,
    pub thickness_mm: f64,
    /// Beckmann slope of this layer's top surface (None: smooth).
    pub roughness: Option<f64>,
}

impl Layer {
    pub fn new(medium: Medium, thickness_mm: f64) -> Layer {
        Layer {
            medium,
            thickness_mm,
            roughness: None,
        }
    }
}

/// Profiles sampled on [`radius_grid`]: `r[c][i]` = R_c(r_mm[i]), `t[c][i]` = T_c(r_mm[i]) in 1/mm^2;
/// `rd`, `td` are the exact totals.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    pub r_mm: Vec<f64>,
    pub r: [Vec<f64>; 3],
    pub t: [Vec<f64>; 3],
    pub rd: Rgb,
    pub td: Rgb,
}

impl Profile {
    /// Samples a sum of Gaussians as R(r) (T = 0); rd is the sum of the weights.
    pub fn from_gaussians(gaussians: &[crate::Gaussian]) -> Profile {
        let r_mm = radius_grid();
        let mut r: [Vec<f64>; 3] = Default::default();
        for &x in &r_mm {
            let v = crate::fit::eval_sum(gaussians, x);
            for c in 0..3 {
                r[c].push(v[c]);
            }
        }
        let t = std::array::from_fn(|_| vec![0.0; r_mm.len()]);
        Profile {
            r_mm,
            r,
            t,
            rd: crate::gauss_layers::total(gaussians),
            td: [0.0; 3],
        }
    }

    /// Samples one slab's multipole profiles directly (no transform).
    pub fn from_slab(slab: &Slab) -> Profile {
        let r_mm = radius_grid();
        let mut r: [Vec<f64>; 3] = Default::default();
        let mut t: [Vec<f64>; 3] = Default::default();
        for &x in &r_mm {
            let (rr, tt) = (slab.reflectance(x), slab.transmittance(x));
            for c in 0..3 {
                r[c].push(rr[c]);
                t[c].push(tt[c]);
            }
        }
        let (rd, td) = slab.totals();
        Profile { r_mm, r, t, rd, td }
    }
}

/// The slabs of a stack with their boundaries (see the module docs), zero-thickness layers removed.
pub fn build_slabs(layers: &[Layer]) -> Result<Vec<Slab>> {
    let wrap = |i: usize, e: Error| Error::BadLayers(format!("layer {i}: {e}"));
    for (i, l) in layers.iter().enumerate() {
        l.medium.validate().map_err(|e| wrap(i, e))?;
        if l.thickness_mm.is_nan() || l.thickness_mm < 0.0 {
            return Err(wrap(i, Error::BadThickness(l.thickness_mm)));
        }
        if l.thickness_mm.is_infinite() && i + 1 != layers.len() {
            return Err(wrap(
                i,
                Error::BadLayers("only the last layer may be semi-infinite".into()),
            ));
        }
    }
    let kept: Vec<(usize, &Layer)> = layers
        .iter()
        .enumerate()
        .filter(|(_, l)| l.thickness_mm > 0.0)
        .collect();
    if kept.is_empty() {
        return Err(Error::BadLayers("no layer with thickness > 0".into()));
    }
    let mut slabs = Vec::with_capacity(kept.len());
    for (j, &(i, l)) in kept.iter().enumerate() {
        let eta = l.medium.eta;
        let above = if j == 0 {
            1.0
        } else {
            kept[j - 1].1.medium.eta
        };
        let below = kept.get(j + 1).map_or(1.0, |n| n.1.medium.eta);
        let top = match l.roughness {
            Some(m) => Boundary::Rough {
                eta: eta / above,
                roughness: m,
            },
            None => Boundary::Smooth { eta: eta / above },
        };
        let bottom = Boundary::Smooth { eta: eta / below };
        slabs.push(Slab::new(l.medium, l.thickness_mm, top, bottom).map_err(|e| wrap(i, e))?);
    }
    Ok(slabs)
}

/// Frequency-domain (R+, T+, R-, T-) of a whole stack at k, per channel.
struct Stack {
    down: Vec<Slab>,
    up: Vec<Slab>,
}

impl Stack {
    fn new(slabs: Vec<Slab>) -> Result<Stack> {
        let up = slabs
            .iter()
            .map(Slab::flipped)
            .collect::<Result<Vec<_>>>()?;
        Ok(Stack { down: slabs, up })
    }

    /// (R+, T+) of the stack at frequency k.
    fn at(&self, k: f64) -> (Rgb, Rgb) {
        let mut rp = self.down[0].reflectance_k(k);
        let mut tp = self.down[0].transmittance_k(k);
        let mut rm = self.up[0].reflectance_k(k);
        let mut tm = self.up[0].transmittance_k(k);
        for (s2, u2) in self.down.iter().zip(&self.up).skip(1) {
            let (r2p, t2p) = (s2.reflectance_k(k), s2.transmittance_k(k));
            let (r2m, t2m) = (u2.reflectance_k(k), u2.transmittance_k(k));
            for c in 0..3 {
                let den = 1.0 - r2p[c] * rm[c];
                let r12p = rp[c] + tp[c] * r2p[c] * tm[c] / den;
                let t12p = tp[c] * t2p[c] / den;
                let r12m = r2m[c] + t2m[c] * rm[c] * t2p[c] / den;
                let t12m = t2m[c] * tm[c] / den;
                (rp[c], tp[c], rm[c], tm[c]) = (r12p, t12p, r12m, t12m);
            }
        }
        (rp, tp)
    }
}

/// Gauss-Legendre panel width for the inverse transform: J0(k r_max) turns at most 4 rad per
/// 8-point panel (quadrature error ~1e-9 relative for a pure oscillation), and F, which varies on
/// the scales sigma_tr and 1/(2d) of each layer, is resolved (floor 1e-4 rad/mm).
fn panel_width(slabs: &[Slab]) -> f64 {
    let mut h = 4.0 / GRID_R_MAX;
    for s in slabs {
        for c in 0..3 {
            h = h.min(s.medium.channel(c).sigma_tr.max(1e-4));
        }
        if s.thickness.is_finite() {
            h = h.min((1.0 / (2.0 * s.thickness)).max(1e-4));
        }
    }
    h
}

/// Largest |value| a tail of the transform may keep (see [`choose_k_max`]).
const K_TAIL: f64 = 1e-13;

/// K: first k on a geometric scan where g(k) k^2 < 1e-13 at three consecutive points, with g the
/// largest |F| over the transformed quantities.
fn choose_k_max(g: impl Fn(f64) -> f64) -> f64 {
    let mut k = 0.5;
    let mut below = 0;
    while k < 1e5 {
        if g(k) * k * k < K_TAIL {
            below += 1;
            if below == 3 {
                return k;
            }
        } else {
            below = 0;
        }
        k *= 1.2;
    }
    k
}

/// Combines the layers (top first) and samples R(r), T(r) on [`radius_grid`] (module docs).
pub fn combine(layers: &[Layer]) -> Result<Profile> {
    let slabs = build_slabs(layers)?;
    if slabs.len() == 1 {
        return Ok(Profile::from_slab(&slabs[0]));
    }
    let top = slabs[0].clone();
    let has_t = slabs.last().is_some_and(|s| !s.is_semi_infinite());
    let h = panel_width(&slabs);
    let stack = Stack::new(slabs)?;
    let delta = |k: f64| -> (Rgb, Rgb) {
        let (r, t) = stack.at(k);
        let r1 = top.reflectance_k(k);
        (std::array::from_fn(|c| r[c] - r1[c]), t)
    };
    let k_max = choose_k_max(|k| {
        let (r, t) = delta(k);
        r.iter().chain(&t).fold(0.0f64, |m, v| m.max(v.abs()))
    });
    let quad = Quadrature::new(k_max, h);
    let mut values = vec![Vec::with_capacity(quad.len()); if has_t { 6 } else { 3 }];
    for &k in &quad.k {
        let (r, t) = delta(k);
        for c in 0..3 {
            values[c].push(r[c]);
            if has_t {
                values[3 + c].push(t[c]);
            }
        }
    }
    let r_mm = radius_grid();
    let inv = hankel::inverse(&quad, &values, &r_mm);
    let floor: Vec<f64> = values.iter().map(|v| rounding_floor(&quad, v)).collect();
    let mut r: [Vec<f64>; 3] = Default::default();
    let mut t: [Vec<f64>; 3] = Default::default();
    for c in 0..3 {
        r[c] = r_mm
            .iter()
            .zip(&inv[c])
            .map(|(&x, d)| top.reflectance(x)[c] + d)
            .collect();
        clamp_tail(&mut r[c], floor[c]);
        t[c] = if has_t {
            let mut t = inv[3 + c].clone();
            clamp_tail(&mut t, floor[3 + c]);
            t
        } else {
            vec![0.0; r_mm.len()]
        };
    }
    let (rd, td) = stack.at(0.0);
    Ok(Profile {
        r_mm,
        r,
        t,
        rd,
        td: if has_t { td } else { [0.0; 3] },
    })
}

/// Ten times the double-precision rounding of the inverse transform's sum at any radius:
/// 10 eps (1/2pi) sum_j w_j k_j |F(k_j)| (|J0| <= 1). Below it a value is quadrature noise.
fn rounding_floor(quad: &Quadrature, values: &[f64]) -> f64 {
    let s: f64 = quad
        .k
        .iter()
        .zip(&quad.w)
        .zip(values)
        .map(|((k, w), v)| k * w * v.abs())
        .sum();
    10.0 * f64::EPSILON * s / (2.0 * std::f64::consts::PI)
}

/// From the first radius where the profile falls below `floor`, its tail is quadrature noise
/// (about 1e-19 per mm^2, either sign, beyond ~11 mm in skin3's blue): set it to zero.
fn clamp_tail(curve: &mut [f64], floor: f64) {
    if let Some(i) = curve.iter().position(|v| *v < floor) {
        curve[i..].iter_mut().for_each(|v| *v = 0.0);
    }
}

/// One `[[layer]]` table of a layers.toml file (format: crates/skin-profile/README.md).
#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct LayerSpec {
    thickness_mm: Option<f64>,
    sigma_a: [f64; 3],
    sigma_s_prime: [f64; 3],
    eta: f64,
    roughness: Option<f64>,
}

#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct LayersFile {
    layer: Vec<LayerSpec>,
}

/// Parses a layers.toml text; `file` names the source in error messages.
pub fn parse_layers_toml(text: &str, file: &str) -> Result<Vec<Layer>> {
    let err = |message: String| Error::LayersFile {
        file: file.to_string(),
        message,
    };
    let parsed: LayersFile = toml::from_str(text).map_err(|e| err(e.to_string()))?;
    let mut out = Vec::new();
    for (i, s) in parsed.layer.into_iter().enumerate() {
        let medium = Medium::new(s.sigma_a, s.sigma_s_prime, s.eta)
            .map_err(|e| err(format!("layer {i}: {e}")))?;
        if let Some(m) = s.roughness {
            Boundary::Rough {
                eta: s.eta,
                roughness: m,
            }
            .validate()
            .map_err(|e| err(format!("layer {i}: {e}")))?;
        }
        let thickness_mm = s.thickness_mm.unwrap_or(f64::INFINITY);
        if thickness_mm.is_nan() || thickness_mm < 0.0 {
            return Err(err(format!(
                "layer {i}: {}",
                Error::BadThickness(thickness_mm)
            )));
        }
        out.push(Layer {
            medium,
            thickness_mm,
            roughness: s.roughness,
        });
    }
    if out.is_empty() {
        return Err(err("no [[layer]] table".into()));
    }
    Ok(out)
}

/// Reads and parses a layers.toml file.
pub fn load_layers_toml(path: &Path) -> Result<Vec<Layer>> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| Error::LayersFile {
        file: file.clone(),
        message: e.to_string(),
    })?;
    parse_layers_toml(&text, &file)
}
