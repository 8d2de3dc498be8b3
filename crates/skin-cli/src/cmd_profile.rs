//! `skin profile`: compute a diffusion profile (dipole / multipole / layers), fit Gaussians,
//! print a table or JSON, optionally plot r^2 R(r) against log r as SVG.

use anyhow::{bail, Context, Result};
use skin_profile::layers::parse_layers_toml;
use skin_profile::{
    combine, fit_gaussians, material, GaussianFit, Layer, Material, Medium, Profile,
};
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
    /// Number of Gaussians of the fit (1..=16).
    #[arg(long, default_value_t = 6)]
    gaussians: usize,
    /// Print one JSON object to stdout.
    #[arg(long)]
    json: bool,
    /// Write an SVG plot of r^2 R(r) against log r with the fit.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Print the time to compute the profile and to fit it.
    #[arg(long)]
    time: bool,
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

pub fn run(args: Args) -> Result<()> {
    if !(1..=16).contains(&args.gaussians) {
        bail!(
            "gaussians = {} is invalid: must be in 1..=16",
            args.gaussians
        );
    }
    let (name, mat) = source(&args)?;
    eprintln!("skin profile: computing the profile of {name}");
    let t0 = Instant::now();
    let profile = match &mat {
        Material::Physical(layers) => combine(layers)?,
        Material::Gaussians(g) => Profile::from_gaussians(g),
    };
    let t_profile = t0.elapsed().as_secs_f64();
    eprintln!("skin profile: fitting {} Gaussians", args.gaussians);
    let t1 = Instant::now();
    let fit = fit_gaussians(&profile, args.gaussians)?;
    let t_fit = t1.elapsed().as_secs_f64();

    if let Some(path) = &args.plot {
        skin_io::write_atomic(path, svg_plot(&name, &profile, &fit).as_bytes())
            .context("--plot")?;
        eprintln!("skin profile: wrote {}", path.display());
    }
    if args.json {
        println!(
            "{}",
            json(
                &name,
                &profile,
                &fit,
                args.time.then_some((t_profile, t_fit))
            )
        );
    } else {
        print_table(&name, &profile, &fit);
    }
    if args.time {
        let msg = format!(
            "time: profile {:.1} ms, fit {:.1} ms",
            1e3 * t_profile,
            1e3 * t_fit
        );
        if args.json {
            eprintln!("{msg}");
        } else {
            println!("{msg}");
        }
    }
    Ok(())
}

fn json(name: &str, p: &Profile, fit: &GaussianFit, time: Option<(f64, f64)>) -> serde_json::Value {
    let mut v = serde_json::json!({
        "material": name,
        "rd": p.rd,
        "td": p.td,
        "r_mm": p.r_mm,
        "R": p.r,
        "T": p.t,
        "gaussians": fit.gaussians.iter().map(|g| serde_json::json!({
            "variance_mm2": g.variance_mm2,
            "weights": g.weights,
        })).collect::<Vec<_>>(),
        "fit_error": fit.rel_error,
    });
    if let Some((tp, tf)) = time {
        v["time_s"] = serde_json::json!({ "profile": tp, "fit": tf });
    }
    v
}

fn print_table(name: &str, p: &Profile, fit: &GaussianFit) {
    println!("material: {name}");
    println!("            R         G         B");
    let row =
        |label: &str, v: [f64; 3]| println!("{label:<9} {:>9.4} {:>9.4} {:>9.4}", v[0], v[1], v[2]);
    row("Rd", p.rd);
    row("Td", p.td);
    row("fit err", fit.rel_error);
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

/// Hand-written SVG: r^2 R(r) (dimensionless) against log10 r for 0.01 <= r <= 64 mm; solid lines
/// are the profile, dashed lines the Gaussian fit (cf. GPU Gems 3 fig. 14-13).
fn svg_plot(name: &str, p: &Profile, fit: &GaussianFit) -> String {
    let (w, h, m) = (720.0, 420.0, 60.0);
    let (lx0, lx1) = (-2.0f64, 64f64.log10());
    let pts: Vec<usize> = (0..p.r_mm.len()).filter(|&i| p.r_mm[i] >= 0.01).collect();
    let fitted: Vec<[f64; 3]> = pts
        .iter()
        .map(|&i| skin_profile::fit::eval_sum(&fit.gaussians, p.r_mm[i]))
        .collect();
    let mut ymax = 0.0f64;
    for (k, &i) in pts.iter().enumerate() {
        let r2 = p.r_mm[i] * p.r_mm[i];
        for (c, fit_c) in fitted[k].iter().enumerate() {
            ymax = ymax.max(r2 * p.r[c][i]).max(r2 * fit_c);
        }
    }
    let ymax = if ymax > 0.0 { ymax * 1.05 } else { 1.0 };
    let x = |r: f64| m + (r.log10() - lx0) / (lx1 - lx0) * (w - 2.0 * m);
    let y = |v: f64| h - m - v.max(0.0) / ymax * (h - 2.0 * m);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\n\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
         <text x=\"{m}\" y=\"20\">{name}: r^2 R(r) (solid) and {}-Gaussian fit (dashed); error R {:.2}% G {:.2}% B {:.2}%</text>\n",
        fit.gaussians.len(),
        100.0 * fit.rel_error[0],
        100.0 * fit.rel_error[1],
        100.0 * fit.rel_error[2]
    );
    s += &format!(
        "<line x1=\"{m}\" y1=\"{0}\" x2=\"{1}\" y2=\"{0}\" stroke=\"black\"/>\n<line x1=\"{m}\" y1=\"{m}\" x2=\"{m}\" y2=\"{0}\" stroke=\"black\"/>\n",
        h - m,
        w - m
    );
    for e in -2..=1 {
        let r = 10f64.powi(e);
        s += &format!(
            "<line x1=\"{0:.1}\" y1=\"{1}\" x2=\"{0:.1}\" y2=\"{2}\" stroke=\"#ccc\"/><text x=\"{0:.1}\" y=\"{3}\" text-anchor=\"middle\">{r} mm</text>\n",
            x(r), h - m, m, h - m + 18.0
        );
    }
    s += &format!(
        "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{:.3}</text><text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">0</text>\n",
        m - 4.0, m + 4.0, ymax, m - 4.0, h - m + 4.0
    );
    for (c, colour) in ["#d62728", "#2ca02c", "#1f77b4"].iter().enumerate() {
        let line = |vals: &dyn Fn(usize) -> f64| -> String {
            pts.iter()
                .enumerate()
                .map(|(k, &i)| format!("{:.2},{:.2}", x(p.r_mm[i]), y(vals(k))))
                .collect::<Vec<_>>()
                .join(" ")
        };
        let prof = line(&|k| p.r_mm[pts[k]].powi(2) * p.r[c][pts[k]]);
        let fitl = line(&|k| p.r_mm[pts[k]].powi(2) * fitted[k][c]);
        s += &format!(
            "<polyline fill=\"none\" stroke=\"{colour}\" stroke-width=\"2\" points=\"{prof}\"/>\n"
        );
        s += &format!(
            "<polyline fill=\"none\" stroke=\"{colour}\" stroke-width=\"1.5\" stroke-dasharray=\"6,4\" points=\"{fitl}\"/>\n"
        );
    }
    s += "</svg>\n";
    s
}
