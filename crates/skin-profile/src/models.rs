//! Profile models by name, and how far each is from the transport solution.
//!
//! | name | model | applies to |
//! |---|---|---|
//! | `dipole` | Jensen et al. 2001 (with a rough top's A where given) | one semi-infinite layer |
//! | `multipole` | Donner & Jensen 2005, layers in the frequency domain ([`crate::combine`]) | any stack (= dipole for one half-space) |
//! | `better-dipole` | d'Eon 2012 ([`crate::pbd::better_dipole`]) | one smooth half-space |
//! | `pbd` | photon beam diffusion on the better dipole ([`crate::pbd::pbd_profile`]), diffuse incidence | one smooth half-space |
//! | `mc` | the Monte Carlo transport solve ([`crate::mc`]), diffuse incidence: shipped for the presets, cached otherwise ([`crate::mc_data`]) | any stack |
//!
//! Errors against Monte Carlo ([`compare`]): the **total** error Rd / Rd_MC - 1, and the **shape**
//! error, half the L1 distance between the normalised radial distributions,
//! 1/2 int 2 pi r |R / Rd - R_MC / Rd_MC| dr: the fraction of the exiting light that the model
//! places at the wrong radius (0 = same shape, 1 = disjoint). [`shape_noise`] is that metric's
//! expected value from the Monte Carlo error bars alone.

use crate::mc::{Incidence, McConfig, McLayer, McProfile};
use crate::mc_data::{self, McSource};
use crate::{pbd, Error, Layer, Medium, Profile, Result, Rgb, Slab};

/// A profile model (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ProfileModel {
    Dipole,
    Multipole,
    BetterDipole,
    Pbd,
    Mc,
}

impl ProfileModel {
    pub const ALL: [ProfileModel; 5] = [
        ProfileModel::Dipole,
        ProfileModel::Multipole,
        ProfileModel::BetterDipole,
        ProfileModel::Pbd,
        ProfileModel::Mc,
    ];

    pub fn name(self) -> &'static str {
        match self {
            ProfileModel::Dipole => "dipole",
            ProfileModel::Multipole => "multipole",
            ProfileModel::BetterDipole => "better-dipole",
            ProfileModel::Pbd => "pbd",
            ProfileModel::Mc => "mc",
        }
    }

    /// Parses a model name (case-insensitive).
    pub fn parse(name: &str) -> Result<ProfileModel> {
        ProfileModel::ALL
            .into_iter()
            .find(|m| m.name().eq_ignore_ascii_case(name))
            .ok_or_else(|| Error::UnknownModel {
                name: name.to_string(),
                known: names(),
            })
    }

    /// Radius from which its profiles are fitted: transport solutions have a 1/r
    /// single-scattering core ([`crate::fit::FitSpec::r_min_mm`]).
    pub fn fit_r_min_mm(self) -> f64 {
        match self {
            ProfileModel::Pbd | ProfileModel::Mc => crate::fit::TRANSPORT_FIT_R_MIN_MM,
            _ => 0.0,
        }
    }
}

/// "dipole, multipole, ..." for messages.
pub fn names() -> String {
    ProfileModel::ALL.map(|m| m.name()).join(", ")
}

/// A model's profile, and for `mc` the full result and where it came from.
#[derive(Debug, Clone)]
pub struct ModelProfile {
    pub model: ProfileModel,
    pub profile: Profile,
    pub mc: Option<(McProfile, McSource)>,
}

/// Options of [`profile_with`].
#[derive(Debug, Clone, Copy)]
pub struct ModelOptions {
    /// Incidence of `pbd` and `mc` (the renderer's: [`mc_data::RENDER_INCIDENCE`]).
    pub incidence: Incidence,
    /// Photons per channel when `mc` has to solve.
    pub photons: u64,
    /// Progress line on stderr when `mc` solves.
    pub progress: bool,
}

impl Default for ModelOptions {
    fn default() -> Self {
        ModelOptions {
            incidence: mc_data::RENDER_INCIDENCE,
            photons: mc_data::DEFAULT_PHOTONS,
            progress: false,
        }
    }
}

/// The model used where none is named (the renderer's `[material] profile` default): the most
/// accurate one that starts fast. `mc` where the stack's Monte Carlo result is shipped (the
/// physical presets: loading it takes milliseconds); otherwise `pbd` for one smooth half-space
/// (about 0.2 s); `mc` where a boundary is rough (the single-bounce rough diffusion model
/// overstates Rd, crate README; the solve takes seconds once and is cached); otherwise
/// `multipole`.
pub fn default_model(layers: &[Layer]) -> Result<ProfileModel> {
    let stack: Vec<McLayer> = layers.iter().map(McLayer::from_layer).collect();
    if mc_data::shipped_for(&stack, mc_data::RENDER_INCIDENCE)?.is_some() {
        return Ok(ProfileModel::Mc);
    }
    Ok(match layers {
        [l] if l.thickness_mm.is_infinite() && l.roughness.is_none() => ProfileModel::Pbd,
        _ if layers.iter().any(|l| l.roughness.is_some()) => ProfileModel::Mc,
        _ => ProfileModel::Multipole,
    })
}

/// The profile of `layers` under `model` with default options.
pub fn profile(model: ProfileModel, layers: &[Layer]) -> Result<ModelProfile> {
    profile_with(model, layers, ModelOptions::default())
}

/// One smooth semi-infinite layer, or why the model does not apply.
fn half_space(model: ProfileModel, layers: &[Layer], rough_ok: bool) -> Result<Medium> {
    let scope = |message: String| Error::ModelScope {
        model: model.name(),
        message,
    };
    match layers {
        [l] if l.thickness_mm.is_infinite() => {
            if l.roughness.is_some() && !rough_ok {
                return Err(scope(
                    "models a smooth boundary only; use multipole or mc for a rough one".into(),
                ));
            }
            l.medium.validate()?;
            Ok(l.medium)
        }
        [_] => Err(scope(
            "models a semi-infinite medium only; use multipole or mc for a slab".into(),
        )),
        _ => Err(scope(format!(
            "models one homogeneous half-space, not a stack of {} layers; use multipole or mc",
            layers.len()
        ))),
    }
}

/// The profile of `layers` under `model` (module docs).
pub fn profile_with(
    model: ProfileModel,
    layers: &[Layer],
    opts: ModelOptions,
) -> Result<ModelProfile> {
    let profile = match model {
        ProfileModel::Dipole => {
            let m = half_space(model, layers, true)?;
            let top = match layers[0].roughness {
                Some(roughness) => crate::Boundary::Rough {
                    eta: m.eta,
                    roughness,
                },
                None => crate::Boundary::Smooth { eta: m.eta },
            };
            Profile::from_slab(&Slab::semi_infinite(m, top)?)
        }
        ProfileModel::Multipole => crate::combine(layers)?,
        ProfileModel::BetterDipole => {
            let m = half_space(model, layers, false)?;
            sampled(|r| pbd::better_dipole(&m, r), pbd::better_dipole_total(&m))
        }
        ProfileModel::Pbd => pbd::pbd_profile(&half_space(model, layers, false)?, opts.incidence),
        ProfileModel::Mc => {
            let stack: Vec<McLayer> = layers.iter().map(McLayer::from_layer).collect();
            let mut cfg = McConfig::new(opts.photons, opts.incidence);
            if opts.progress {
                cfg = cfg.with_stderr_progress("skin-profile mc");
            }
            let (p, source) = mc_data::solve_cached(&stack, &cfg)?;
            return Ok(ModelProfile {
                model,
                profile: p.to_profile(),
                mc: Some((p, source)),
            });
        }
    };
    Ok(ModelProfile {
        model,
        profile,
        mc: None,
    })
}

/// R(r) = f(r) on the radius grid with total `rd`.
fn sampled(f: impl Fn(f64) -> Rgb, rd: Rgb) -> Profile {
    let r_mm = crate::radius_grid();
    let mut r: [Vec<f64>; 3] = Default::default();
    for &x in &r_mm {
        let v = f(x);
        for c in 0..3 {
            r[c].push(v[c]);
        }
    }
    let t = std::array::from_fn(|_| vec![0.0; r_mm.len()]);
    Profile {
        r_mm,
        r,
        t,
        rd,
        td: [0.0; 3],
    }
}

/// A model's error against Monte Carlo (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Comparison {
    /// Rd / Rd_MC - 1 per channel.
    pub total: Rgb,
    /// 1/2 int 2 pi r |R/Rd - R_MC/Rd_MC| dr per channel.
    pub shape: Rgb,
}

/// Compares a profile on the radius grid with a Monte Carlo result (module docs).
pub fn compare(p: &Profile, mc: &McProfile) -> Comparison {
    let e = &mc.edges_mm;
    let mut shape = [0.0; 3];
    for c in 0..3 {
        for k in 0..mc.r_mm.len() {
            let area = std::f64::consts::PI * (e[k + 1] * e[k + 1] - e[k] * e[k]);
            shape[c] += area * (p.r[c][k] / p.rd[c] - mc.r[c][k] / mc.rd[c]).abs();
        }
        shape[c] *= 0.5;
    }
    Comparison {
        total: std::array::from_fn(|c| p.rd[c] / mc.rd[c] - 1.0),
        shape,
    }
}

/// The expected shape error of the exact profile against this Monte Carlo result: the error bars'
/// mean absolute deviation sqrt(2/pi) sigma, summed like [`compare`].
pub fn shape_noise(mc: &McProfile) -> Rgb {
    let e = &mc.edges_mm;
    std::array::from_fn(|c| {
        let mut s = 0.0;
        for k in 0..mc.r_mm.len() {
            let area = std::f64::consts::PI * (e[k + 1] * e[k + 1] - e[k] * e[k]);
            s += area * mc.r_err[c][k] / mc.rd[c];
        }
        0.5 * (2.0 / std::f64::consts::PI).sqrt() * s
    })
}
