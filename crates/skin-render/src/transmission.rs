//! Light through thin regions as the final pass reads it (issue 10, "Light through thin
//! regions"): for light that crossed d mm of the object, the weight w_i(d) (RGB) of blurred
//! texture i read at the light-facing (u, v), for each Gaussian i of the material. The final pass
//! stays a weighted sum of the blurred textures it already has.
//!
//! - A physical material (a profile preset, or `sigma_a`, `sigma_s_prime`, `eta`): the slab law.
//!   T(r; d) of a slab of the material d mm thick, the skin's layers on both faces
//!   (`skin_profile::transmission`), fitted per thickness onto the material's own variances with
//!   sum_i w_i(d) = T_total(d), at [`THICKNESSES_MM`]: from the multipole where it holds (every
//!   layer more than one transport mean free path thick), else from Monte Carlo at
//!   [`crate::material::TRANSMISSION_MC_PHOTONS`] (cached on disk, so once per machine). Between
//!   them `TransmissionTable::at` interpolates ln T_total and each Gaussian's share linearly in d;
//!   beyond the last, each channel keeps decaying as between the last two (the slab law's
//!   asymptote e^(-sigma_tr d)); below the first, the first's weights.
//! - A table of Gaussians (`deon-skin`, `gaussians = [...]`) has no slab to solve, so it keeps the
//!   translucent shadow map's own model (GPU Gems 3 ch. 14.5): the semi-infinite profile at a
//!   distance, R(sqrt(r^2 + d^2)) = sum_i w_i e^(-d^2 / 2 v_i) G(v_i, r), so
//!   w_i(d) = w_i e^(-d^2 / 2 v_i).
//!
//! The texture: one row per Gaussian ([`MAX_GAUSSIANS`] rows), [`TRANSMISSION_SAMPLES`] texels
//! along t = d / (d + d0) in [0, 1], d0 = [`TRANSMISSION_D0_MM`], texel j at t = j / (n - 1)
//! (t = 1 is d = infinity, weight 0). Texels crowd where thin regions are (0.016 mm apart at
//! d = 0, 0.14 mm at 8 mm) and the axis reaches every thickness. RGBA16F, read with linear
//! filtering along t at the row's centre (`transmission_weight` in `final.frag`).

use skin_profile::transmission::{self, TransmissionSource, TransmissionTable};
use skin_shaders::constants::TRANSMISSION_D0_MM;
use skin_shaders::interface::MAX_GAUSSIANS;

use crate::material::{self, MaterialDesc, MaterialError, ResolvedMaterial};

/// Texels along the thickness axis.
pub const TRANSMISSION_SAMPLES: u32 = 256;

/// Thicknesses at which the slab law is solved, mm.
pub const THICKNESSES_MM: [f64; 21] = [
    0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0, 12.0, 15.0,
    20.0, 25.0, 30.0,
];

/// Which law the texture holds (module docs).
#[derive(Debug, Clone, PartialEq)]
pub enum ThinRegionLaw {
    /// The slab law, with what each tabulated thickness was solved by.
    Slab {
        table: TransmissionTable,
        sources: Vec<TransmissionSource>,
    },
    /// sum_i w_i e^(-d^2 / 2 v_i): the semi-infinite profile at a distance.
    SemiInfinite,
}

/// The weights w_i(d) as uploaded (module docs): `data[i * width + j]`, rgb = Gaussian i's
/// weight at the thickness of texel j ([`TransmissionTexels::thickness_at`]), a = 1.
#[derive(Debug, Clone, PartialEq)]
pub struct TransmissionTexels {
    pub law: ThinRegionLaw,
    pub width: u32,
    pub height: u32,
    pub data: Vec<[f32; 4]>,
}

impl TransmissionTexels {
    /// The thickness of texel `j`, mm (infinite at the last).
    pub fn thickness_at(j: u32) -> f64 {
        let t = j as f64 / (TRANSMISSION_SAMPLES - 1) as f64;
        if t >= 1.0 {
            f64::INFINITY
        } else {
            TRANSMISSION_D0_MM as f64 * t / (1.0 - t)
        }
    }

    /// Gaussian `i`'s weight at thickness `d` as the final pass reads it: linear along
    /// t = d / (d + d0) between texels, from the f16 values the device holds.
    pub fn weight(&self, i: usize, d: f64) -> [f64; 3] {
        let t = d.max(0.0) / (d.max(0.0) + TRANSMISSION_D0_MM as f64);
        let x = t * (self.width - 1) as f64;
        let j = (x.floor() as u32).min(self.width - 2);
        let f = x - j as f64;
        let texel = |j: u32| self.data[i * self.width as usize + j as usize];
        let (a, b) = (texel(j), texel(j + 1));
        let h = |v: f32| half::f16::from_f32(v).to_f64();
        std::array::from_fn(|c| h(a[c]) * (1.0 - f) + h(b[c]) * f)
    }

    /// The light through thickness `d` in total, sum_i w_i(d), per channel (as read).
    pub fn total(&self, d: f64) -> [f64; 3] {
        let mut t = [0.0; 3];
        for i in 0..self.height as usize {
            let w = self.weight(i, d);
            for c in 0..3 {
                t[c] += w[c];
            }
        }
        t
    }

    /// Little-endian bytes for an RGBA16F upload.
    pub fn to_f16_bytes(&self) -> Vec<u8> {
        self.data
            .iter()
            .flatten()
            .flat_map(|v| half::f16::from_f32(*v).to_le_bytes())
            .collect()
    }
}

/// The weights for `desc` resolved as `resolved` (module docs).
pub fn transmission_texels(
    desc: &MaterialDesc,
    resolved: &ResolvedMaterial,
) -> Result<TransmissionTexels, MaterialError> {
    let law = match material::slab_law_layers(desc)? {
        Some((what, layers)) => slab_law(&what, &layers, resolved)?,
        None => ThinRegionLaw::SemiInfinite,
    };
    let (width, height) = (TRANSMISSION_SAMPLES, MAX_GAUSSIANS as u32);
    let mut data = vec![[0.0f32, 0.0, 0.0, 1.0]; (width * height) as usize];
    for j in 0..width {
        let d = TransmissionTexels::thickness_at(j);
        let weights = weights_at(&law, &resolved.gaussians, d);
        for (i, w) in weights.iter().enumerate() {
            let texel = &mut data[i * width as usize + j as usize];
            texel[..3].copy_from_slice(&w.map(|v| v as f32));
        }
    }
    Ok(TransmissionTexels {
        law,
        width,
        height,
        data,
    })
}

/// The slab law at [`THICKNESSES_MM`]: multipole where it holds, Monte Carlo below one
/// transport mean free path; thicknesses a layer stack cannot fill are left out.
fn slab_law(
    what: &str,
    layers: &[skin_profile::Layer],
    resolved: &ResolvedMaterial,
) -> Result<ThinRegionLaw, MaterialError> {
    let err = |source| MaterialError::Profile {
        what: what.to_string(),
        source,
    };
    let variances: Vec<f64> = resolved.gaussians.iter().map(|g| g.0 as f64).collect();
    let mut merged: Option<TransmissionTable> = None;
    let mut sources = Vec::new();
    for d in THICKNESSES_MM {
        let solve = |source| transmission::transmission_table(layers, &variances, &[d], source);
        let (one, source) = match solve(TransmissionSource::Multipole) {
            Ok(t) => (t, TransmissionSource::Multipole),
            Err(skin_profile::Error::ThinSlab { .. }) => {
                let mc = TransmissionSource::Mc {
                    photons: material::TRANSMISSION_MC_PHOTONS,
                };
                (solve(mc).map_err(err)?, mc)
            }
            // A stack thinner than twice its outer layers has no slab of this thickness.
            Err(skin_profile::Error::BadLayers(_)) => continue,
            Err(e) => return Err(err(e)),
        };
        sources.push(source);
        match &mut merged {
            None => merged = Some(one),
            Some(m) => {
                m.thickness_mm.extend(one.thickness_mm);
                m.weights.extend(one.weights);
                m.total.extend(one.total);
                m.fit_error.extend(one.fit_error);
            }
        }
    }
    let table = merged.ok_or_else(|| MaterialError::Invalid {
        key: "preset",
        message: format!(
            "{what}: no slab of up to {} mm to solve",
            THICKNESSES_MM[20]
        ),
    })?;
    Ok(ThinRegionLaw::Slab { table, sources })
}

/// w_i(d) per Gaussian (module docs); zero at infinite thickness.
fn weights_at(law: &ThinRegionLaw, gaussians: &[(f32, [f32; 3])], d: f64) -> Vec<[f64; 3]> {
    if !d.is_finite() {
        return vec![[0.0; 3]; gaussians.len()];
    }
    match law {
        ThinRegionLaw::SemiInfinite => gaussians
            .iter()
            .map(|&(v, w)| {
                let g = (-(d * d) / (2.0 * v as f64)).exp();
                w.map(|w| w as f64 * g)
            })
            .collect(),
        ThinRegionLaw::Slab { table, .. } => {
            let n = table.thickness_mm.len();
            let last = table.thickness_mm[n - 1];
            if d <= last || n < 2 {
                return table.at(d).0;
            }
            // Beyond the table: each channel decays at the rate of its last interval.
            let prev = table.thickness_mm[n - 2];
            let (t0, t1) = (table.total[n - 2], table.total[n - 1]);
            let (w_last, _) = table.at(last);
            let decay: [f64; 3] = std::array::from_fn(|c| {
                if t0[c] > 0.0 && t1[c] > 0.0 {
                    (t1[c] / t0[c]).powf((d - last) / (last - prev)).min(1.0)
                } else {
                    0.0
                }
            });
            w_last
                .iter()
                .map(|w| std::array::from_fn(|c| w[c] * decay[c]))
                .collect()
        }
    }
}
