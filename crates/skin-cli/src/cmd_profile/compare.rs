//! Errors of the models against Monte Carlo: for the models of one run, and the README's table
//! over every physical preset and boundary.

use super::Computed;
use anyhow::Result;
use skin_profile::mc::{Incidence, McConfig, McLayer};
use skin_profile::mc_data::{self, solve_cached};
use skin_profile::models::{self, compare, shape_noise, Comparison, ModelOptions, ProfileModel};
use skin_profile::{Error, Layer};
use std::fmt::Write;

/// Each non-Monte-Carlo model's error against the `mc` model among `computed` (empty if none).
pub(crate) fn against_mc(computed: &[Computed]) -> Vec<(&'static str, Comparison)> {
    let Some((mc, _)) = computed.iter().find_map(|c| c.model.mc.as_ref()) else {
        return Vec::new();
    };
    computed
        .iter()
        .filter(|c| c.model.mc.is_none())
        .map(|c| (c.model.model.name(), compare(&c.model.profile, mc)))
        .collect()
}

/// The boundaries of the table: index-matched, the preset's own smooth one, and a rough one.
fn boundaries(layers: &[Layer]) -> Vec<(&'static str, Vec<Layer>)> {
    let matched = layers
        .iter()
        .map(|l| {
            let mut l = *l;
            l.medium.eta = 1.0;
            l
        })
        .collect();
    let mut rough = layers.to_vec();
    rough[0].roughness = Some(ROUGHNESS);
    vec![
        ("index-matched", matched),
        ("smooth", layers.to_vec()),
        ("rough m = 0.3", rough),
    ]
}

/// Beckmann slope of the table's rough boundary.
const ROUGHNESS: f64 = 0.3;

fn pct(v: [f64; 3], sign: bool) -> String {
    v.map(|x| {
        if sign {
            format!("{:+.1}", 100.0 * x)
        } else {
            format!("{:.1}", 100.0 * x)
        }
    })
    .join(", ")
}

/// Markdown: per preset, boundary and model, the total and shape error against Monte Carlo at
/// `incidence` with `photons` per channel (cached between runs).
pub(crate) fn preset_table(photons: u64, incidence: Incidence) -> Result<String> {
    let mut out = String::new();
    writeln!(
        out,
        "Errors against Monte Carlo ({} incidence, {photons} photons per channel; %, R, G, B). \
         total = Rd / Rd_MC - 1; shape = light placed at the wrong radius; noise = the shape \
         error the Monte Carlo error bars alone give.\n",
        incidence.name()
    )?;
    writeln!(
        out,
        "| preset | boundary | MC Rd | model | total error | shape error |"
    )?;
    writeln!(out, "|---|---|---|---|---|---|")?;
    let opts = ModelOptions {
        incidence,
        photons,
        progress: false,
    };
    for (name, stack) in mc_data::preset_layers() {
        let Ok(skin_profile::Material::Physical(layers)) = skin_profile::material(&name) else {
            continue;
        };
        debug_assert_eq!(stack.len(), layers.len());
        for (boundary, layers) in boundaries(&layers) {
            let mc_layers: Vec<McLayer> = layers.iter().map(McLayer::from_layer).collect();
            let cfg = McConfig::new(photons, incidence)
                .with_stderr_progress(&format!("mc {name} {boundary}"));
            let (mc, _) = solve_cached(&mc_layers, &cfg)?;
            let noise = shape_noise(&mc);
            let rd = mc
                .rd
                .iter()
                .zip(&mc.rd_err)
                .map(|(r, e)| format!("{r:.4} ± {e:.4}"))
                .collect::<Vec<_>>()
                .join(", ");
            writeln!(
                out,
                "| {name} | {boundary} | {rd} | (MC noise) | | {} |",
                pct(noise, false)
            )?;
            for model in ProfileModel::ALL {
                if model == ProfileModel::Mc
                    || (model == ProfileModel::Dipole && layers.len() > 1)
                    || (model == ProfileModel::Multipole && layers.len() == 1)
                {
                    continue;
                }
                let p = match models::profile_with(model, &layers, opts) {
                    Ok(p) => p,
                    Err(Error::ModelScope { .. }) => continue,
                    Err(e) => return Err(e.into()),
                };
                let c = compare(&p.profile, &mc);
                writeln!(
                    out,
                    "| | | | {} | {} | {} |",
                    model.name(),
                    pct(c.total, true),
                    pct(c.shape, false)
                )?;
            }
        }
    }
    Ok(out)
}
