//! The profile chart: R(r) of every model on log-log axes (0.01 to 64 mm, eight decades down from
//! the highest value), one colour per channel, one dash pattern per model, the first model's
//! Gaussian fit dashed thin (cf. GPU Gems 3 fig. 14-13, which plots r^2 R on log r).

use super::Computed;
use skin_profile::{GaussianFit, Profile};

const COLOURS: [&str; 3] = ["#d62728", "#2ca02c", "#1f77b4"];
/// Dash patterns of the 1st, 2nd, ... model ("" = solid).
const DASHES: [&str; 6] = ["", "9,3", "3,3", "12,3,3,3", "1,4", "6,2,1,2"];

pub(crate) fn plot(
    name: &str,
    computed: &[Computed],
    primary: &Profile,
    model: &str,
    fit: &GaussianFit,
) -> String {
    let (w, h, m) = (760.0, 480.0, 64.0);
    let (lx0, lx1) = (-2.0f64, 64f64.log10());
    let r_mm = &primary.r_mm;
    let pts: Vec<usize> = (0..r_mm.len()).filter(|&i| r_mm[i] >= 0.01).collect();
    let mut curves: Vec<(String, &Profile)> = computed
        .iter()
        .map(|c| (c.model.model.name().to_string(), &c.model.profile))
        .collect();
    if curves.is_empty() {
        curves.push((model.to_string(), primary));
    }
    let fitted: Vec<[f64; 3]> = pts
        .iter()
        .map(|&i| skin_profile::fit::eval_sum(&fit.gaussians, r_mm[i]))
        .collect();
    let ymax = curves
        .iter()
        .flat_map(|(_, p)| {
            pts.iter()
                .flat_map(move |&i| (0..3).map(move |c| p.r[c][i]))
        })
        .fold(0.0f64, f64::max)
        .max(1e-300);
    let (ly1, ly0) = (ymax.log10().ceil(), ymax.log10().ceil() - 8.0);
    let x = |r: f64| m + (r.log10() - lx0) / (lx1 - lx0) * (w - 2.0 * m);
    let y = |v: f64| {
        let lv = if v > 0.0 { v.log10().max(ly0) } else { ly0 };
        h - m - (lv - ly0) / (ly1 - ly0) * (h - 2.0 * m)
    };
    let errs = fit.rel_error.map(|e| 100.0 * e);
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\n\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n\
         <text x=\"{m}\" y=\"18\">{name}: R(r) in 1/mm^2 (log-log); thin dashes: {}-Gaussian fit of {model} (error R {:.2}% G {:.2}% B {:.2}%)</text>\n",
        fit.gaussians.len(), errs[0], errs[1], errs[2]
    );
    // legend: one entry per model
    for (k, (label, _)) in curves.iter().enumerate() {
        let lx = m + 130.0 * k as f64;
        s += &format!(
            "<line x1=\"{lx}\" y1=\"34\" x2=\"{}\" y2=\"34\" stroke=\"black\" stroke-width=\"2\" stroke-dasharray=\"{}\"/><text x=\"{}\" y=\"38\">{label}</text>\n",
            lx + 30.0,
            DASHES[k % DASHES.len()],
            lx + 34.0
        );
    }
    let lx = m + 130.0 * curves.len() as f64;
    s += &format!(
        "<line x1=\"{lx}\" y1=\"34\" x2=\"{}\" y2=\"34\" stroke=\"black\" stroke-width=\"1\" stroke-dasharray=\"2,5\"/><text x=\"{}\" y=\"38\">fit of {model}</text>\n",
        lx + 30.0,
        lx + 34.0
    );
    s += &format!(
        "<line x1=\"{m}\" y1=\"{0}\" x2=\"{1}\" y2=\"{0}\" stroke=\"black\"/>\n<line x1=\"{m}\" y1=\"{m}\" x2=\"{m}\" y2=\"{0}\" stroke=\"black\"/>\n",
        h - m,
        w - m
    );
    for e in -2..=1 {
        let r = 10f64.powi(e);
        s += &format!(
            "<line x1=\"{0:.1}\" y1=\"{1}\" x2=\"{0:.1}\" y2=\"{2}\" stroke=\"#ddd\"/><text x=\"{0:.1}\" y=\"{3}\" text-anchor=\"middle\">{r} mm</text>\n",
            x(r), h - m, m, h - m + 18.0
        );
    }
    for d in 0..=8 {
        let lv = ly0 + d as f64;
        let yy = y(10f64.powf(lv));
        s += &format!(
            "<line x1=\"{m}\" y1=\"{yy:.1}\" x2=\"{}\" y2=\"{yy:.1}\" stroke=\"#eee\"/><text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">1e{lv}</text>\n",
            w - m, m - 4.0, yy + 4.0
        );
    }
    let line = |vals: &dyn Fn(usize) -> f64| -> String {
        pts.iter()
            .enumerate()
            .map(|(k, &i)| format!("{:.2},{:.2}", x(r_mm[i]), y(vals(k))))
            .collect::<Vec<_>>()
            .join(" ")
    };
    for (k, (_, p)) in curves.iter().enumerate() {
        for (c, colour) in COLOURS.iter().enumerate() {
            let pl = line(&|j| p.r[c][pts[j]]);
            s += &format!(
                "<polyline fill=\"none\" stroke=\"{colour}\" stroke-width=\"2\" stroke-dasharray=\"{}\" points=\"{pl}\"/>\n",
                DASHES[k % DASHES.len()]
            );
        }
    }
    for (c, colour) in COLOURS.iter().enumerate() {
        let fl = line(&|j| fitted[j][c]);
        s += &format!(
            "<polyline fill=\"none\" stroke=\"{colour}\" stroke-width=\"1\" stroke-dasharray=\"2,5\" points=\"{fl}\"/>\n"
        );
    }
    s += "</svg>\n";
    s
}
