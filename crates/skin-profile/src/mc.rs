//! Monte Carlo radiative transfer in planar media: a half-space, a slab, or a stack of layers.
//!
//! The transport equation is solved by tracing photons (analog: every photon carries weight 1 except
//! where a rough interface's importance sampling gives it another), one colour channel at a time.
//!
//! **Media.** Each [`McLayer`] has sigma_a, sigma_s, a Henyey-Greenstein asymmetry g, an absolute
//! index of refraction and a thickness (`f64::INFINITY` for the last layer: a half-space). The
//! diffusion models' reduced coefficients are accepted too ([`McLayer::from_layer`]: sigma_s =
//! sigma_s', g = 0, the similarity relation). Air (index 1) lies above the stack and below a finite
//! one. Free paths are exponential in sigma_t = sigma_a + sigma_s; at a collision the photon is
//! absorbed with probability sigma_a / sigma_t, otherwise scattered by the HG phase function.
//!
//! **Interfaces.** Between two media of equal index and no roughness: nothing happens (index-matched).
//! A smooth interface of unequal indices reflects with the unpolarised Fresnel probability
//! ([`crate::boundary::fresnel`], total internal reflection included) and otherwise refracts the
//! direction by Snell's law. A rough interface (a layer's `roughness`: Beckmann RMS slope m, the same
//! distribution as [`crate::Boundary::Rough`]) is a random walk on the microsurface: a microfacet
//! normal h is drawn from D(h)(h.n) and the photon's weight is multiplied by
//! G1(o) (o.h) / ((o.n)(h.n)) (Smith's uncorrelated masking for Beckmann, so that the weights
//! average exactly to 1: the visible-normal distribution); the photon reflects off h with the
//! Fresnel probability F(o.h) or refracts through h; a direction that points back into the
//! interface hits the microsurface again (up to 64 times). This keeps every photon (energy is
//! conserved at the interface, unlike the single-bounce Cook-Torrance model of
//! [`crate::Boundary::Rough`], which loses the shadowed light); it is a height-free simplification
//! of Heitz et al. 2016's multiple-scattering random walk and does not model masking of the outgoing
//! direction.
//!
//! **Incidence.** Photons arrive at r = 0 from air, along the normal ([`Incidence::Normal`]) or
//! cosine-weighted over the hemisphere ([`Incidence::Diffuse`], a Lambertian source), and cross the
//! top interface. Those reflected there are the `specular` fraction, per incident photon. Every
//! other quantity is **per photon that entered the medium**: R(r), T(r) (1/mm^2) and the totals
//! Rd, Td and the absorbed fraction, so Rd + Td + absorbed = 1 in expectation. That is the
//! normalisation the renderer needs: its irradiance already carries the entry transmittance
//! (see the crate README, "From a photon entering to radiance leaving").
//!
//! **Tallies.** A photon that leaves through the top at radius r (of its exit point) is counted in
//! R(r); through the bottom, in T(r). Bins are centred on [`crate::radius_grid`]: bin 0 is the disk
//! [0, r_1 q^-1/2], bin k >= 1 the ring [r_k q^-1/2, r_k q^1/2] with q = 1.0746 the grid ratio; the
//! density is the bin's weight over its area. Photons beyond the last ring count in the totals only.
//! Error bars are one standard error of the ratio estimator sum(x) / sum(y) (x: the weight a photon
//! leaves in that bin, y: its weight on entering), var = sum (x - R y)^2 / (sum y)^2.
//!
//! **Determinism.** Photons run in batches of [`BATCH`], each with its own PCG64 stream selected by
//! (seed, channel, batch index); batches run in parallel with rayon and their tallies are summed in
//! batch order, so a seed gives bit-identical results on any number of threads.

use crate::boundary::fresnel;
use crate::{radius_grid, Error, Layer, Result, Rgb, CHANNELS, GRID_R_MAX, GRID_R_MIN};
use rand::Rng;
use rayon::prelude::*;
use std::sync::Arc;

/// Photons per batch (one RNG stream each). Part of what a seed means: changing it changes results.
pub const BATCH: u64 = 4096;
/// Collisions after which a photon is abandoned and counted as `lost` (never reached by the presets).
pub const MAX_COLLISIONS: u32 = 2_000_000;
/// Microsurface bounces after which a rough-interface walk stops where it is.
const MAX_BOUNCES: usize = 64;

/// One layer for the Monte Carlo solver. `thickness_mm = f64::INFINITY` is a half-space (last
/// layer only). `roughness`: Beckmann slope of this layer's top interface (None: smooth).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct McLayer {
    pub sigma_a: Rgb,
    pub sigma_s: Rgb,
    /// Henyey-Greenstein asymmetry per channel, in (-1, 1).
    pub g: Rgb,
    /// Absolute index of refraction.
    pub eta: f64,
    /// mm; `f64::INFINITY` (stored as "inf") for a half-space.
    #[serde(with = "finite_or_inf")]
    pub thickness_mm: f64,
    pub roughness: Option<f64>,
}

/// JSON has no infinity: a thickness is a number or the string "inf".
mod finite_or_inf {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_infinite() && *v > 0.0 {
            s.serialize_str("inf")
        } else {
            s.serialize_f64(*v)
        }
    }

    #[derive(Deserialize)]
    #[serde(untagged)]
    enum NumberOrInf {
        Number(f64),
        Text(String),
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        match NumberOrInf::deserialize(d)? {
            NumberOrInf::Number(v) => Ok(v),
            NumberOrInf::Text(t) if t == "inf" => Ok(f64::INFINITY),
            NumberOrInf::Text(t) => Err(serde::de::Error::custom(format!(
                "thickness_mm = \"{t}\": a number or \"inf\""
            ))),
        }
    }
}

impl McLayer {
    /// The diffusion models' layer as a transport medium: sigma_s = sigma_s', g = 0 (isotropic
    /// scattering with the reduced coefficient, the similarity relation).
    pub fn from_layer(layer: &Layer) -> McLayer {
        McLayer {
            sigma_a: layer.medium.sigma_a,
            sigma_s: layer.medium.sigma_s_prime,
            g: [0.0; 3],
            eta: layer.medium.eta,
            thickness_mm: layer.thickness_mm,
            roughness: layer.roughness,
        }
    }

    /// Half-space of isotropic scatterers with sigma_t = 1/mm and single-scattering albedo `albedo`.
    pub fn isotropic_half_space(albedo: f64, eta: f64) -> McLayer {
        McLayer {
            sigma_a: [1.0 - albedo; 3],
            sigma_s: [albedo; 3],
            g: [0.0; 3],
            eta,
            thickness_mm: f64::INFINITY,
            roughness: None,
        }
    }
}

/// Where the light comes from (always the point r = 0 of the top surface, from air).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Incidence {
    /// Along the surface normal (a "searchlight").
    Normal,
    /// Cosine-weighted over the hemisphere (a Lambertian source, i.e. uniform irradiance).
    Diffuse,
}

impl Incidence {
    pub fn name(self) -> &'static str {
        match self {
            Incidence::Normal => "normal",
            Incidence::Diffuse => "diffuse",
        }
    }
}

/// Progress report: channel (0..3) and photons done of `total` in that channel.
#[derive(Debug, Clone, Copy)]
pub struct McProgress {
    pub channel: usize,
    pub done: u64,
    pub total: u64,
}

/// Called after every wave of batches.
pub type ProgressFn = Arc<dyn Fn(McProgress) + Send + Sync>;

/// What to run.
#[derive(Clone)]
pub struct McConfig {
    /// Photons per channel (rounded up to whole batches of [`BATCH`]).
    pub photons: u64,
    pub seed: u64,
    pub incidence: Incidence,
    pub progress: Option<ProgressFn>,
}

impl McConfig {
    pub fn new(photons: u64, incidence: Incidence) -> McConfig {
        McConfig {
            photons,
            seed: DEFAULT_SEED,
            incidence,
            progress: None,
        }
    }

    /// Reports progress as one rewritten stderr line, `label: channel r 42 % (1.2e6 photons)`.
    pub fn with_stderr_progress(mut self, label: &str) -> McConfig {
        let label = label.to_string();
        self.progress = Some(Arc::new(move |p: McProgress| {
            let pct = 100.0 * p.done as f64 / p.total.max(1) as f64;
            eprint!(
                "\r{label}: channel {} {pct:5.1} % of {:.2e} photons   ",
                CHANNELS[p.channel], p.total as f64
            );
            if p.channel == 2 && p.done >= p.total {
                eprintln!();
            }
        }));
        self
    }
}

/// The seed used unless one is given.
pub const DEFAULT_SEED: u64 = 0x005e_ed0f_11c7_2015;

/// The solver's result. Profiles are per photon that entered the medium (module docs), sampled on
/// [`radius_grid`] with one standard error per bin.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct McProfile {
    pub incidence: Incidence,
    /// Photons traced per channel.
    pub photons: u64,
    pub seed: u64,
    /// Bin centres (= [`radius_grid`]), mm.
    pub r_mm: Vec<f64>,
    /// Bin edges, mm (`r_mm.len() + 1` values; not stored, see [`McProfile::restore`]).
    #[serde(skip)]
    pub edges_mm: Vec<f64>,
    /// R(r), 1/mm^2, and its standard error.
    pub r: [Vec<f64>; 3],
    pub r_err: [Vec<f64>; 3],
    /// T(r) at the bottom (zero for a half-space), 1/mm^2, and its standard error (not stored
    /// when zero).
    #[serde(default, skip_serializing_if = "all_zero")]
    pub t: [Vec<f64>; 3],
    #[serde(default, skip_serializing_if = "all_zero")]
    pub t_err: [Vec<f64>; 3],
    pub rd: Rgb,
    pub rd_err: Rgb,
    pub td: Rgb,
    pub td_err: Rgb,
    pub absorbed: Rgb,
    pub absorbed_err: Rgb,
    /// Rd + Td + absorbed photon by photon, with its own standard error: 1 in expectation (weights
    /// from rough interfaces average to 1), so |balance - 1| <~ 3 balance_err checks the weights.
    pub balance: Rgb,
    pub balance_err: Rgb,
    /// Fraction of the incident light reflected at the top interface (per incident photon).
    pub specular: Rgb,
    /// Photons abandoned after [`MAX_COLLISIONS`] collisions, per channel.
    pub lost: [u64; 3],
}

fn all_zero(c: &[Vec<f64>; 3]) -> bool {
    c.iter().all(|v| v.iter().all(|x| *x == 0.0))
}

impl McProfile {
    /// Fills in what is not stored (bin edges; zero T curves) after deserialising.
    pub fn restore(&mut self) {
        self.edges_mm = bin_edges(&self.r_mm);
        let n = self.r_mm.len();
        for curves in [&mut self.t, &mut self.t_err] {
            for c in curves.iter_mut() {
                if c.is_empty() {
                    *c = vec![0.0; n];
                }
            }
        }
    }

    /// As a [`crate::Profile`] (for the fit and comparisons): the bin densities and the MC totals.
    pub fn to_profile(&self) -> crate::Profile {
        crate::Profile {
            r_mm: self.r_mm.clone(),
            r: self.r.clone(),
            t: self.t.clone(),
            rd: self.rd,
            td: self.td,
        }
    }
}

/// Validates a stack for the Monte Carlo solver (messages name the layer and the parameter).
pub fn validate(layers: &[McLayer]) -> Result<()> {
    let bad = |i: usize, msg: String| Error::BadLayers(format!("layer {i}: {msg}"));
    if layers.is_empty() {
        return Err(Error::BadLayers("no layer".into()));
    }
    for (i, l) in layers.iter().enumerate() {
        for c in 0..3 {
            for (name, v) in [("sigma_a", l.sigma_a[c]), ("sigma_s", l.sigma_s[c])] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(bad(
                        i,
                        format!(
                            "{name}[{}] = {v} must be finite and >= 0 (1/mm)",
                            CHANNELS[c]
                        ),
                    ));
                }
            }
            if !(l.g[c].is_finite() && l.g[c].abs() < 1.0) {
                return Err(bad(
                    i,
                    format!("g[{}] = {} must be in (-1, 1)", CHANNELS[c], l.g[c]),
                ));
            }
            if l.thickness_mm.is_infinite() && l.sigma_a[c] + l.sigma_s[c] <= 0.0 {
                return Err(bad(
                    i,
                    format!("a half-space needs sigma_t > 0 (channel {})", CHANNELS[c]),
                ));
            }
        }
        if !(l.eta.is_finite() && l.eta > 0.0) {
            return Err(bad(i, format!("eta = {} must be finite and > 0", l.eta)));
        }
        if l.thickness_mm.is_nan() || l.thickness_mm <= 0.0 {
            return Err(bad(
                i,
                format!("thickness = {} mm must be > 0", l.thickness_mm),
            ));
        }
        if l.thickness_mm.is_infinite() && i + 1 != layers.len() {
            return Err(bad(i, "only the last layer may be semi-infinite".into()));
        }
        if let Some(m) = l.roughness {
            if !(m.is_finite() && m > 0.0) {
                return Err(bad(i, Error::BadRoughness(m).to_string()));
            }
        }
    }
    Ok(())
}

/// Runs the solver: `cfg.photons` photons per channel (module docs).
pub fn solve(layers: &[McLayer], cfg: &McConfig) -> Result<McProfile> {
    validate(layers)?;
    if cfg.photons == 0 {
        return Err(Error::BadLayers("photons must be > 0".into()));
    }
    let grid = radius_grid();
    let edges = bin_edges(&grid);
    let batches = cfg.photons.div_ceil(BATCH);
    let photons = batches * BATCH;
    let mut channels = Vec::with_capacity(3);
    for c in 0..3 {
        let stack = ChannelStack::new(layers, c);
        let mut total = Tally::new(grid.len());
        let wave = 64u64;
        let mut start = 0u64;
        while start < batches {
            let end = (start + wave).min(batches);
            let tallies: Vec<Tally> = (start..end)
                .into_par_iter()
                .map(|b| {
                    let mut rng = batch_rng(cfg.seed, c, b);
                    let mut t = Tally::new(grid.len());
                    for _ in 0..BATCH {
                        stack.trace(&mut rng, cfg.incidence, &edges, &mut t);
                    }
                    t
                })
                .collect();
            for t in &tallies {
                total.add(t);
            }
            start = end;
            if let Some(p) = &cfg.progress {
                p(McProgress {
                    channel: c,
                    done: start * BATCH,
                    total: photons,
                });
            }
        }
        channels.push(total);
    }
    Ok(finish(cfg, photons, grid, edges, &channels))
}

fn finish(
    cfg: &McConfig,
    photons: u64,
    grid: Vec<f64>,
    edges: Vec<f64>,
    ch: &[Tally],
) -> McProfile {
    let n = grid.len();
    let areas: Vec<f64> = (0..n)
        .map(|k| std::f64::consts::PI * (edges[k + 1].powi(2) - edges[k].powi(2)))
        .collect();
    let mut out = McProfile {
        incidence: cfg.incidence,
        photons,
        seed: cfg.seed,
        r_mm: grid,
        edges_mm: edges,
        r: Default::default(),
        r_err: Default::default(),
        t: Default::default(),
        t_err: Default::default(),
        rd: [0.0; 3],
        rd_err: [0.0; 3],
        td: [0.0; 3],
        td_err: [0.0; 3],
        absorbed: [0.0; 3],
        absorbed_err: [0.0; 3],
        balance: [0.0; 3],
        balance_err: [0.0; 3],
        specular: [0.0; 3],
        lost: [0; 3],
    };
    for (c, t) in ch.iter().enumerate() {
        let ratio = |s: &Sums| -> (f64, f64) {
            if t.y <= 0.0 {
                return (0.0, 0.0);
            }
            let est = s.x / t.y;
            let var = (s.x2 - 2.0 * est * s.xy + est * est * t.y2).max(0.0) / (t.y * t.y);
            (est, var.sqrt())
        };
        let prof = |h: &Hist| -> (Vec<f64>, Vec<f64>) {
            (0..n)
                .map(|k| {
                    let (e, s) = ratio(&h.bins[k]);
                    (e / areas[k], s / areas[k])
                })
                .unzip()
        };
        (out.r[c], out.r_err[c]) = prof(&t.r);
        (out.t[c], out.t_err[c]) = prof(&t.t);
        (out.rd[c], out.rd_err[c]) = ratio(&t.r.total);
        (out.td[c], out.td_err[c]) = ratio(&t.t.total);
        (out.absorbed[c], out.absorbed_err[c]) = ratio(&t.absorbed);
        (out.balance[c], out.balance_err[c]) = ratio(&t.out);
        out.specular[c] = t.specular / t.photons.max(1) as f64;
        out.lost[c] = t.lost;
    }
    out
}

/// Bin edges around the radius grid (module docs).
pub fn bin_edges(grid: &[f64]) -> Vec<f64> {
    let n = grid.len();
    let q = (GRID_R_MAX / GRID_R_MIN).powf(1.0 / (n - 2) as f64);
    let mut e = Vec::with_capacity(n + 1);
    e.push(0.0);
    for &r in &grid[1..] {
        e.push(r / q.sqrt());
    }
    e.push(grid[n - 1] * q.sqrt());
    e
}

/// PCG64 stream for one batch of one channel.
fn batch_rng(seed: u64, channel: usize, batch: u64) -> rand_pcg::Pcg64 {
    let state = splitmix64(seed ^ splitmix64(channel as u64 + 1) ^ splitmix64(!batch));
    let stream = ((channel as u128) << 64) | batch as u128;
    let mut rng = rand_pcg::Pcg64::new(((state as u128) << 64) | splitmix64(state) as u128, stream);
    // decorrelate neighbouring streams' first outputs
    let _ = rng.gen::<u64>();
    rng
}

fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Running sums of a ratio estimator: x (weight in the bin), x^2, x y (y: entry weight).
#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    x: f64,
    x2: f64,
    xy: f64,
}

impl Sums {
    fn add(&mut self, x: f64, y: f64) {
        self.x += x;
        self.x2 += x * x;
        self.xy += x * y;
    }
    fn merge(&mut self, o: &Sums) {
        self.x += o.x;
        self.x2 += o.x2;
        self.xy += o.xy;
    }
}

#[derive(Debug, Clone)]
struct Hist {
    bins: Vec<Sums>,
    total: Sums,
}

impl Hist {
    fn new(n: usize) -> Hist {
        Hist {
            bins: vec![Sums::default(); n],
            total: Sums::default(),
        }
    }
    fn record(&mut self, edges: &[f64], r: f64, x: f64, y: f64) {
        self.total.add(x, y);
        // bins[k] spans edges[k]..edges[k+1]
        let k = edges.partition_point(|&e| e <= r);
        if k >= 1 && k < edges.len() {
            self.bins[k - 1].add(x, y);
        }
    }
    fn merge(&mut self, o: &Hist) {
        for (a, b) in self.bins.iter_mut().zip(&o.bins) {
            a.merge(b);
        }
        self.total.merge(&o.total);
    }
}

#[derive(Debug, Clone)]
struct Tally {
    r: Hist,
    t: Hist,
    absorbed: Sums,
    /// each entered photon's final weight, wherever it ended (R, T, absorbed or lost)
    out: Sums,
    /// sum of entry weights y and y^2
    y: f64,
    y2: f64,
    specular: f64,
    photons: u64,
    lost: u64,
}

impl Tally {
    fn new(n: usize) -> Tally {
        Tally {
            r: Hist::new(n),
            t: Hist::new(n),
            absorbed: Sums::default(),
            out: Sums::default(),
            y: 0.0,
            y2: 0.0,
            specular: 0.0,
            photons: 0,
            lost: 0,
        }
    }
    fn add(&mut self, o: &Tally) {
        self.r.merge(&o.r);
        self.t.merge(&o.t);
        self.absorbed.merge(&o.absorbed);
        self.out.merge(&o.out);
        self.y += o.y;
        self.y2 += o.y2;
        self.specular += o.specular;
        self.photons += o.photons;
        self.lost += o.lost;
    }
}

/// One layer's constants for one channel. Depth z grows downwards from the top surface (z = 0).
#[derive(Debug, Clone, Copy)]
struct ChLayer {
    sigma_t: f64,
    albedo: f64,
    g: f64,
    eta: f64,
    z0: f64,
    z1: f64,
    /// roughness of the top interface
    roughness: Option<f64>,
}

struct ChannelStack {
    layers: Vec<ChLayer>,
}

type V3 = [f64; 3];

impl ChannelStack {
    fn new(layers: &[McLayer], c: usize) -> ChannelStack {
        let mut z = 0.0;
        let layers = layers
            .iter()
            .map(|l| {
                let sigma_t = l.sigma_a[c] + l.sigma_s[c];
                let out = ChLayer {
                    sigma_t,
                    albedo: if sigma_t > 0.0 {
                        l.sigma_s[c] / sigma_t
                    } else {
                        0.0
                    },
                    g: l.g[c],
                    eta: l.eta,
                    z0: z,
                    z1: z + l.thickness_mm,
                    roughness: l.roughness,
                };
                z += l.thickness_mm;
                out
            })
            .collect();
        ChannelStack { layers }
    }

    /// Index above layer i's top (air above the first) and below layer i's bottom (air below).
    fn eta_above(&self, i: usize) -> f64 {
        if i == 0 {
            1.0
        } else {
            self.layers[i - 1].eta
        }
    }
    fn eta_below(&self, i: usize) -> f64 {
        self.layers.get(i + 1).map_or(1.0, |l| l.eta)
    }
    /// Roughness of the interface below layer i (the next layer's top; the bottom surface is smooth).
    fn roughness_below(&self, i: usize) -> Option<f64> {
        self.layers.get(i + 1).and_then(|l| l.roughness)
    }

    fn trace(&self, rng: &mut impl Rng, incidence: Incidence, edges: &[f64], t: &mut Tally) {
        t.photons += 1;
        let dir0 = match incidence {
            Incidence::Normal => [0.0, 0.0, 1.0],
            Incidence::Diffuse => {
                let mu = rng.gen::<f64>().sqrt();
                let phi = std::f64::consts::TAU * rng.gen::<f64>();
                let s = (1.0 - mu * mu).max(0.0).sqrt();
                [s * phi.cos(), s * phi.sin(), mu]
            }
        };
        let top = self.layers[0];
        let (dir, entered, w) = cross(dir0, 1.0, top.eta, top.roughness, rng);
        if !entered {
            t.specular += w;
            return;
        }
        let y = w;
        t.y += y;
        t.y2 += y * y;
        let end = self.walk(rng, dir, w, y, edges, t);
        t.out.add(end, y);
    }

    /// Follows an entered photon; returns its final weight (0 if lost).
    fn walk(
        &self,
        rng: &mut impl Rng,
        mut dir: V3,
        mut w: f64,
        y: f64,
        edges: &[f64],
        t: &mut Tally,
    ) -> f64 {
        if w == 0.0 {
            return 0.0;
        }
        let mut pos = [0.0f64; 3];
        let mut li = 0usize;
        let mut collisions = 0u32;
        loop {
            let l = &self.layers[li];
            let dist = if dir[2] > 0.0 {
                (l.z1 - pos[2]) / dir[2]
            } else if dir[2] < 0.0 {
                (l.z0 - pos[2]) / dir[2]
            } else {
                f64::INFINITY
            };
            let s = if l.sigma_t > 0.0 {
                -(1.0 - rng.gen::<f64>()).ln() / l.sigma_t
            } else {
                f64::INFINITY
            };
            if s < dist {
                for k in 0..3 {
                    pos[k] += s * dir[k];
                }
                collisions += 1;
                if rng.gen::<f64>() >= l.albedo {
                    t.absorbed.add(w, y);
                    return w;
                }
                if collisions >= MAX_COLLISIONS {
                    t.lost += 1;
                    return 0.0;
                }
                dir = scatter_hg(dir, l.g, rng);
                continue;
            }
            if !dist.is_finite() {
                t.lost += 1;
                return 0.0;
            }
            pos[0] += dist * dir[0];
            pos[1] += dist * dir[1];
            let down = dir[2] > 0.0;
            pos[2] = if down { l.z1 } else { l.z0 };
            let (n_other, rough) = if down {
                (self.eta_below(li), self.roughness_below(li))
            } else {
                (self.eta_above(li), l.roughness)
            };
            let (nd, through, fw) = cross(dir, l.eta, n_other, rough, rng);
            w *= fw;
            if w == 0.0 {
                return 0.0;
            }
            dir = nd;
            if through {
                let r = (pos[0] * pos[0] + pos[1] * pos[1]).sqrt();
                if down {
                    if li + 1 == self.layers.len() {
                        t.t.record(edges, r, w, y);
                        return w;
                    }
                    li += 1;
                } else {
                    if li == 0 {
                        t.r.record(edges, r, w, y);
                        return w;
                    }
                    li -= 1;
                }
            }
        }
    }
}

/// A photon travelling along `dir` in a medium of index `n1` meets an interface (normal along z)
/// to index `n2`. Returns the new direction, whether it went through, and the weight factor.
fn cross(dir: V3, n1: f64, n2: f64, roughness: Option<f64>, rng: &mut impl Rng) -> (V3, bool, f64) {
    match roughness {
        None if n1 == n2 => (dir, true, 1.0),
        None => {
            let cos_i = dir[2].abs();
            if rng.gen::<f64>() < fresnel(cos_i, n2 / n1) {
                ([dir[0], dir[1], -dir[2]], false, 1.0)
            } else {
                let eta = n1 / n2;
                let sin_t2 = eta * eta * (1.0 - cos_i * cos_i);
                let cos_t = (1.0 - sin_t2).max(0.0).sqrt();
                (
                    [eta * dir[0], eta * dir[1], cos_t.copysign(dir[2])],
                    true,
                    1.0,
                )
            }
        }
        Some(m) => rough_walk(dir, n1, n2, m, rng),
    }
}

/// The rough-interface random walk of the module docs.
fn rough_walk(dir: V3, n1: f64, n2: f64, m: f64, rng: &mut impl Rng) -> (V3, bool, f64) {
    // sz: z component of the macro normal pointing into the medium the photon is in.
    let mut sz = if dir[2] > 0.0 { -1.0 } else { 1.0 };
    let (mut na, mut nb) = (n1, n2);
    let mut through = false;
    let mut d = dir;
    let mut w = 1.0;
    for _ in 0..MAX_BOUNCES {
        let o = [-d[0], -d[1], -d[2]];
        let on = o[2] * sz;
        if on <= 0.0 {
            return (d, through, 0.0);
        }
        let (hx, hy, hz) = sample_beckmann(m, rng);
        let h = [hx, hy, hz * sz];
        let oh = o[0] * h[0] + o[1] * h[1] + o[2] * h[2];
        if oh <= 0.0 {
            return (d, through, 0.0);
        }
        w *= smith_g1_beckmann(on, m) * oh / (on * hz);
        if rng.gen::<f64>() < fresnel(oh, nb / na) {
            d = [
                -o[0] + 2.0 * oh * h[0],
                -o[1] + 2.0 * oh * h[1],
                -o[2] + 2.0 * oh * h[2],
            ];
        } else {
            let eta = na / nb;
            let cos_t = (1.0 - eta * eta * (1.0 - oh * oh)).max(0.0).sqrt();
            let k = eta * oh - cos_t;
            d = [
                -eta * o[0] + k * h[0],
                -eta * o[1] + k * h[1],
                -eta * o[2] + k * h[2],
            ];
            std::mem::swap(&mut na, &mut nb);
            sz = -sz;
            through = !through;
        }
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        d = [d[0] / len, d[1] / len, d[2] / len];
        if d[2] * sz > 0.0 {
            return (d, through, w);
        }
    }
    // Still heading into the interface: leave it on the side it is on, pointing away.
    let d = [d[0], d[1], d[2].abs() * sz];
    (d, through, w)
}

/// Microfacet normal from D(h)(h.n) for Beckmann slope m: tan^2 theta = -m^2 ln(1 - u).
fn sample_beckmann(m: f64, rng: &mut impl Rng) -> (f64, f64, f64) {
    let tan2 = -m * m * (1.0 - rng.gen::<f64>()).ln();
    let cos_h = 1.0 / (1.0 + tan2).sqrt();
    let sin_h = (1.0 - cos_h * cos_h).max(0.0).sqrt();
    let phi = std::f64::consts::TAU * rng.gen::<f64>();
    (sin_h * phi.cos(), sin_h * phi.sin(), cos_h)
}

/// Smith's masking G1 = 1 / (1 + Lambda) for the Beckmann distribution (Walter et al. 2007, eq. 27
/// in its exact erf form): a = 1/(m tan theta), Lambda = (erf(a) - 1)/2 + e^(-a^2) / (2 a sqrt(pi)).
pub fn smith_g1_beckmann(cos_theta: f64, m: f64) -> f64 {
    if cos_theta >= 1.0 {
        return 1.0;
    }
    let sin = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    let a = cos_theta / (m * sin);
    let lambda =
        0.5 * (libm::erf(a) - 1.0) + (-a * a).exp() / (2.0 * a * std::f64::consts::PI.sqrt());
    1.0 / (1.0 + lambda)
}

/// Henyey-Greenstein scattering of direction `d` (unit) with asymmetry g.
fn scatter_hg(d: V3, g: f64, rng: &mut impl Rng) -> V3 {
    let u = rng.gen::<f64>();
    let phi = std::f64::consts::TAU * rng.gen::<f64>();
    if g.abs() < 1e-6 {
        let z = 1.0 - 2.0 * u;
        let s = (1.0 - z * z).max(0.0).sqrt();
        return [s * phi.cos(), s * phi.sin(), z];
    }
    let f = (1.0 - g * g) / (1.0 - g + 2.0 * g * u);
    let cos = ((1.0 + g * g - f * f) / (2.0 * g)).clamp(-1.0, 1.0);
    let sin = (1.0 - cos * cos).max(0.0).sqrt();
    let (sp, cp) = phi.sin_cos();
    if d[2].abs() > 0.99999 {
        return [sin * cp, sin * sp, cos * d[2].signum()];
    }
    let tmp = (1.0 - d[2] * d[2]).sqrt();
    [
        sin * (d[0] * d[2] * cp - d[1] * sp) / tmp + d[0] * cos,
        sin * (d[1] * d[2] * cp + d[0] * sp) / tmp + d[1] * cos,
        -sin * cp * tmp + d[2] * cos,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn smith_g1_normalises_the_visible_normals() {
        // int G1(o) (o.h)+ D(h) dh = o.n (Smith's normalisation): the mean rough-interface weight
        // G1 (o.h)+ / ((o.n)(h.n)) over h drawn from D(h)(h.n) is 1.
        assert_eq!(smith_g1_beckmann(1.0, 0.3), 1.0);
        let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
        for m in [0.2, 0.5, 1.0] {
            for on in [0.1f64, 0.5, 0.9] {
                let o = [(1.0 - on * on).sqrt(), 0.0, on];
                let n = 200_000;
                let (mut s, mut s2) = (0.0, 0.0);
                for _ in 0..n {
                    let (hx, hy, hz) = sample_beckmann(m, &mut rng);
                    let oh = o[0] * hx + o[1] * hy + o[2] * hz;
                    let w = smith_g1_beckmann(on, m) * oh.max(0.0) / (on * hz);
                    s += w;
                    s2 += w * w;
                }
                let mean = s / n as f64;
                let se = ((s2 / n as f64 - mean * mean) / n as f64).sqrt();
                assert!(
                    (mean - 1.0).abs() < 4.0 * se,
                    "m {m} cos {on}: {mean} +- {se}"
                );
            }
        }
    }

    #[test]
    fn hg_mean_cosine_is_g() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        for g in [-0.5, 0.0, 0.3, 0.9] {
            let n = 200_000;
            let d = [0.6, 0.0, 0.8];
            let mean: f64 = (0..n)
                .map(|_| {
                    let e = scatter_hg(d, g, &mut rng);
                    e[0] * d[0] + e[1] * d[1] + e[2] * d[2]
                })
                .sum::<f64>()
                / n as f64;
            // standard error of the mean cosine < 1/sqrt(3n) = 1.3e-3
            assert!((mean - g).abs() < 4e-3, "g {g}: mean cosine {mean}");
        }
    }
}
