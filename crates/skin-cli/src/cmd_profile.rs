//! `skin profile`: a material's or layer stack's profile under one or more models (dipole,
//! multipole, better-dipole, pbd, mc), its sum-of-Gaussians fit, a table or JSON, a log-log SVG of
//! the models against each other; `--compare-presets` prints every model's error against Monte
//! Carlo per preset and boundary (the crate README's table); `--generate-mc-data` writes the
//! shipped Monte Carlo data.

mod compare;
mod svg;

use anyhow::{bail, Context, Result};
use skin_profile::fit::fit_gaussians_from;
use skin_profile::layers::parse_layers_toml;
use skin_profile::mc::Incidence;
use skin_profile::mc_data::{self, McSource};
use skin_profile::models::{self, ModelOptions, ModelProfile, ProfileModel};
use skin_profile::{material, GaussianFit, Layer, Material, Medium, Profile};
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Built-in material: skin1, skin2, marble, apple, potato, skin3, deon-skin.
    #[arg(long, conflicts_with_all = ["sigma_a", "layers"])]
    material: Option<String>,
    /// Absorption coefficient per channel r,g,b in 1/mm (with --sigma-s-prime and --eta).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, requires_all = ["sigma_s_prime", "eta"])]
    sigma_a: Option<Vec<f64>>,
    /// Reduced scattering coefficient per channel r,g,b in 1/mm.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        requires = "sigma_a"
    )]
    sigma_s_prime: Option<Vec<f64>>,
    /// Relative index of refraction of the medium.
    #[arg(long, allow_hyphen_values = true, requires = "sigma_a")]
    eta: Option<f64>,
    /// Slab thickness in mm (default: semi-infinite).
    #[arg(long, allow_hyphen_values = true, requires = "sigma_a")]
    thickness: Option<f64>,
    /// Beckmann roughness of the top surface (default: smooth).
    #[arg(long, allow_hyphen_values = true, requires = "sigma_a")]
    roughness: Option<f64>,
    /// A layers.toml file (format: crates/skin-profile/README.md).
    #[arg(long)]
    layers: Option<PathBuf>,
    /// Profile model(s), comma-separated: dipole, multipole, better-dipole, pbd, mc. The first is
    /// fitted; with several they are compared (against mc when it is among them) and plotted
    /// together. Default: the renderer's default for the material.
    #[arg(long, value_delimiter = ',')]
    model: Vec<String>,
    /// Incidence of pbd and mc: diffuse (what the renderer uses) or normal.
    #[arg(long, default_value = "diffuse")]
    incidence: String,
    /// Photons per channel when mc has to solve (default 2^20; results are cached).
    #[arg(long)]
    photons: Option<u64>,
    /// Number of Gaussians of the fit (1..=16).
    #[arg(long, default_value_t = 6)]
    gaussians: usize,
    /// Print one JSON object to stdout.
    #[arg(long)]
    json: bool,
    /// Write an SVG: R(r) of every model on log-log axes, with the first model's fit (dashed).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Print the time to compute each profile and the fit.
    #[arg(long)]
    time: bool,
    /// Print each model's error against Monte Carlo for every physical preset and boundary
    /// (index-matched, smooth, rough m = 0.3) as a Markdown table.
    #[arg(long, conflicts_with_all = ["material", "sigma_a", "layers", "generate_mc_data"])]
    compare_presets: bool,
    /// Solve every physical preset by Monte Carlo (diffuse incidence, --photons, default 2^22) and
    /// write the shipped data file (crates/skin-profile/data/mc-presets.json).
    #[arg(long, conflicts_with_all = ["material", "sigma_a", "layers"])]
    generate_mc_data: Option<PathBuf>,
}

fn rgb(v: &[f64], name: &str) -> Result<[f64; 3]> {
    match v {
        [r, g, b] => Ok([*r, *g, *b]),
        _ => bail!(
            "{name} needs 3 comma-separated values r,g,b (got {})",
            v.len()
        ),
    }
}

/// What to compute, from the arguments.
fn source(args: &Args) -> Result<(String, Material)> {
    if let Some(name) = &args.material {
        return Ok((name.clone(), material(name)?));
    }
    if let Some(path) = &args.layers {
        return Ok((
            path.display().to_string(),
            // skin_io reads it (a folder, a FIFO or /dev/zero is refused by name), the profile
            // crate parses it.
            Material::Physical(parse_layers_toml(
                &String::from_utf8_lossy(&skin_io::read_input_file(path, 1 << 20)?),
                &path.display().to_string(),
            )?),
        ));
    }
    if let Some(sa) = &args.sigma_a {
        let sa = rgb(sa, "sigma_a")?;
        let ss = rgb(
            args.sigma_s_prime.as_deref().unwrap_or_default(),
            "sigma_s_prime",
        )?;
        let eta = args.eta.context("--eta is required with --sigma-a")?;
        let medium = Medium::new(sa, ss, eta)?;
        let layer = Layer {
            medium,
            thickness_mm: args.thickness.unwrap_or(f64::INFINITY),
            roughness: args.roughness,
        };
        if let Some(t) = args.thickness {
            if !(t.is_finite() && t > 0.0) {
                bail!("thickness = {t} mm is invalid: must be finite and > 0");
            }
        }
        return Ok(("custom".into(), Material::Physical(vec![layer])));
    }
    bail!("give one of --material NAME, --sigma-a .. --sigma-s-prime .. --eta .., or --layers FILE")
}

fn incidence(name: &str) -> Result<Incidence> {
    match name {
        "diffuse" => Ok(Incidence::Diffuse),
        "normal" => Ok(Incidence::Normal),
        other => bail!("incidence = \"{other}\" is not one of \"diffuse\", \"normal\""),
    }
}

/// One computed model.
pub(crate) struct Computed {
    pub model: ModelProfile,
    pub seconds: f64,
}

pub fn run(args: Args) -> Result<()> {
    if !(1..=16).contains(&args.gaussians) {
        bail!(
            "gaussians = {} is invalid: must be in 1..=16",
            args.gaussians
        );
    }
    if args.photons == Some(0) {
        bail!("photons = 0 is invalid: must be > 0");
    }
    let inc = incidence(&args.incidence)?;
    if let Some(path) = &args.generate_mc_data {
        return generate(path, args.photons.unwrap_or(mc_data::SHIPPED_PHOTONS));
    }
    if args.compare_presets {
        let photons = args.photons.unwrap_or(mc_data::DEFAULT_PHOTONS);
        print!("{}", compare::preset_table(photons, inc)?);
        return Ok(());
    }
    let (name, mat) = source(&args)?;
    let layers = match mat {
        Material::Gaussians(g) => {
            if !args.model.is_empty() {
                bail!("{name} is a table of Gaussians: --model applies to physical materials");
            }
            let profile = Profile::from_gaussians(&g);
            let fit = fit_gaussians_from(&profile, args.gaussians, 0.0)?;
            return output(&args, &name, &[], &profile, "table", 0.0, &fit, 0.0);
        }
        Material::Physical(layers) => layers,
    };
    let chosen: Vec<ProfileModel> = if args.model.is_empty() {
        vec![models::default_model(&layers)?]
    } else {
        args.model
            .iter()
            .map(|m| ProfileModel::parse(m))
            .collect::<std::result::Result<_, _>>()?
    };
    let opts = ModelOptions {
        incidence: inc,
        photons: args.photons.unwrap_or(mc_data::DEFAULT_PHOTONS),
        progress: true,
    };
    let mut computed = Vec::new();
    for &m in &chosen {
        eprintln!("skin profile: {name}, model {}", m.name());
        let t0 = Instant::now();
        let model = models::profile_with(m, &layers, opts)?;
        if let Some((_, source)) = &model.mc {
            eprintln!("skin profile: Monte Carlo result {}", describe(source));
        }
        computed.push(Computed {
            model,
            seconds: t0.elapsed().as_secs_f64(),
        });
    }
    let first = &computed[0];
    eprintln!("skin profile: fitting {} Gaussians", args.gaussians);
    let t1 = Instant::now();
    let r_min = first.model.model.fit_r_min_mm();
    let fit = fit_gaussians_from(&first.model.profile, args.gaussians, r_min)?;
    let t_fit = t1.elapsed().as_secs_f64();
    output(
        &args,
        &name,
        &computed,
        &first.model.profile,
        first.model.model.name(),
        r_min,
        &fit,
        t_fit,
    )
}

fn describe(source: &McSource) -> String {
    match source {
        McSource::Shipped => "from the shipped data".into(),
        McSource::Cache(p) => format!("from the cache {}", p.display()),
        McSource::Solved(Ok(p)) => format!("solved, cached at {}", p.display()),
        McSource::Solved(Err(e)) => format!("solved (not cached: {e})"),
    }
}

#[allow(clippy::too_many_arguments)]
fn output(
    args: &Args,
    name: &str,
    computed: &[Computed],
    profile: &Profile,
    model: &str,
    r_min: f64,
    fit: &GaussianFit,
    t_fit: f64,
) -> Result<()> {
    let comparisons = compare::against_mc(computed);
    if let Some(path) = &args.plot {
        let text = svg::plot(name, computed, profile, model, fit);
        skin_io::write_atomic(path, text.as_bytes())
            .with_context(|| format!("writing plot {}", path.display()))?;
        eprintln!("skin profile: wrote {}", path.display());
    }
    if args.json {
        let mut v = serde_json::json!({
            "material": name,
            "model": model,
            "rd": profile.rd,
            "td": profile.td,
            "r_mm": profile.r_mm,
            "R": profile.r,
            "T": profile.t,
            "gaussians": fit.gaussians.iter().map(|g| serde_json::json!({
                "variance_mm2": g.variance_mm2,
                "weights": g.weights,
            })).collect::<Vec<_>>(),
            "fit_error": fit.rel_error,
            "fit_r_min_mm": r_min,
        });
        if let Some(mc) = computed.iter().find_map(|c| c.model.mc.as_ref()) {
            v["mc"] = serde_json::json!({
                "rd": mc.0.rd, "rd_err": mc.0.rd_err, "photons": mc.0.photons,
                "incidence": mc.0.incidence.name(), "source": describe(&mc.1),
            });
        }
        if !comparisons.is_empty() {
            v["errors_vs_mc"] = comparisons
                .iter()
                .map(|(m, c)| {
                    (
                        m.to_string(),
                        serde_json::json!({"total": c.total, "shape": c.shape}),
                    )
                })
                .collect::<serde_json::Map<_, _>>()
                .into();
        }
        if args.time {
            v["time_s"] = serde_json::json!({
                "profiles": computed.iter().map(|c| (c.model.model.name().to_string(), c.seconds.into()))
                    .collect::<serde_json::Map<_, _>>(),
                "fit": t_fit,
            });
        }
        println!("{v}");
    } else {
        print_table(name, model, profile, fit, r_min);
        if !comparisons.is_empty() {
            println!(
                "\nerror against mc (%): total Rd/Rd_mc - 1, shape = light at the wrong radius"
            );
            println!(
                "  {:<14} {:>24}   {:>22}",
                "model", "total R G B", "shape R G B"
            );
            for (m, c) in &comparisons {
                let f = |v: [f64; 3], sign: bool| {
                    v.map(|x| {
                        if sign {
                            format!("{:+7.2}", 100.0 * x)
                        } else {
                            format!("{:7.2}", 100.0 * x)
                        }
                    })
                    .join(" ")
                };
                println!(
                    "  {m:<14} {:>24}   {:>22}",
                    f(c.total, true),
                    f(c.shape, false)
                );
            }
        }
        if args.time {
            for c in computed {
                println!(
                    "time: profile {} {:.1} ms",
                    c.model.model.name(),
                    1e3 * c.seconds
                );
            }
            println!("time: fit {:.1} ms", 1e3 * t_fit);
        }
    }
    if args.time && args.json {
        eprintln!("time: fit {:.1} ms", 1e3 * t_fit);
    }
    if args.time && !args.json && computed.is_empty() {
        println!("time: profile 0.0 ms, fit {:.1} ms", 1e3 * t_fit);
    }
    Ok(())
}

fn print_table(name: &str, model: &str, p: &Profile, fit: &GaussianFit, r_min: f64) {
    println!("material: {name}");
    println!("model: {model}");
    println!("            R         G         B");
    let row =
        |label: &str, v: [f64; 3]| println!("{label:<9} {:>9.4} {:>9.4} {:>9.4}", v[0], v[1], v[2]);
    row("Rd", p.rd);
    row("Td", p.td);
    row("fit err", fit.rel_error);
    if r_min > 0.0 {
        println!("(fit error over r >= {r_min} mm; the weights still sum to Rd)");
    }
    println!(
        "\n{} Gaussians (variance mm^2: weights R G B)",
        fit.gaussians.len()
    );
    for g in &fit.gaussians {
        println!(
            "  {:>10.5}: {:>8.4} {:>8.4} {:>8.4}",
            g.variance_mm2, g.weights[0], g.weights[1], g.weights[2]
        );
    }
}

fn generate(path: &std::path::Path, photons: u64) -> Result<()> {
    let t0 = Instant::now();
    let data = mc_data::generate(photons, true)?;
    skin_io::write_atomic(path, mc_data::to_json(&data).as_bytes())
        .with_context(|| format!("writing {}", path.display()))?;
    println!(
        "wrote {} ({} presets, {photons} photons per channel, {:.1} s)",
        path.display(),
        data.presets.len(),
        t0.elapsed().as_secs_f64()
    );
    for p in &data.presets {
        println!(
            "  {:<8} Rd {:.5?} +- {:.5?}",
            p.name, p.profile.rd, p.profile.rd_err
        );
    }
    Ok(())
}
