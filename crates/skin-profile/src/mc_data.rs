//! Monte Carlo profiles without rerunning Monte Carlo: the presets' results shipped as data, and a
//! disk cache for everything else.
//!
//! * **Shipped:** `data/mc-presets.json` holds, for every physical preset (skin1, skin2, marble,
//!   apple, potato, skin3), the solver's result at diffuse incidence ([`RENDER_INCIDENCE`]) with
//!   [`SHIPPED_PHOTONS`] photons per channel and [`crate::mc::DEFAULT_SEED`], together with the
//!   layers it was solved for. It is written by `skin profile --generate-mc-data
//!   crates/skin-profile/data/mc-presets.json` ([`generate`], [`to_json`]); `tests/mc_data.rs`
//!   regenerates skin1 and skin3 with fewer photons and checks agreement within the error bars.
//!   Values are stored to 6 significant digits (the statistical errors are >= 1e-4 relative).
//! * **Cached:** [`solve_cached`] looks a stack up in the shipped data, then in
//!   `$SKIN_MC_CACHE` (default `$XDG_CACHE_HOME/skin/mc`, else `~/.cache/skin/mc`), keyed by an
//!   FNV-1a hash of the layers and the run's settings, and otherwise runs the solver and stores the
//!   result there (written to a temporary file in the same folder, then renamed).

use crate::mc::{self, Incidence, McConfig, McLayer, McProfile};
use crate::{material, Error, Material, Result};
use std::path::{Path, PathBuf};

/// The incidence whose profile feeds the renderer (crate README: "From a photon entering to
/// radiance leaving").
pub const RENDER_INCIDENCE: Incidence = Incidence::Diffuse;
/// Photons per channel of the shipped data.
pub const SHIPPED_PHOTONS: u64 = 1 << 22;
/// Photons per channel when a stack has to be solved (about 1.4e-3 relative error on skin1's Rd).
pub const DEFAULT_PHOTONS: u64 = 1 << 20;
/// Bumped whenever the solver's results for a given seed change.
pub const CACHE_VERSION: u32 = 1;

/// The shipped file's contents.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct McData {
    pub generated_by: String,
    pub cache_version: u32,
    pub batch: u64,
    pub presets: Vec<McPreset>,
}

/// One preset's result.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct McPreset {
    pub name: String,
    pub layers: Vec<McLayer>,
    pub profile: McProfile,
}

const SHIPPED_JSON: &str = include_str!("../data/mc-presets.json");

/// The shipped data (parsed on every call: ~10 ms; callers keep what they need).
pub fn shipped() -> Result<McData> {
    let mut data: McData = serde_json::from_str(SHIPPED_JSON).map_err(|e| Error::McData {
        what: "data/mc-presets.json".into(),
        message: e.to_string(),
    })?;
    for p in &mut data.presets {
        p.profile.restore();
    }
    Ok(data)
}

/// The shipped result for a stack, if it is one of the presets' (exact equality of the layers).
pub fn shipped_for(layers: &[McLayer], incidence: Incidence) -> Result<Option<McProfile>> {
    Ok(shipped()?
        .presets
        .into_iter()
        .find(|p| p.layers == layers && p.profile.incidence == incidence)
        .map(|p| p.profile))
}

/// The physical presets' layers as transport media (sigma_s = sigma_s', g = 0).
pub fn preset_layers() -> Vec<(String, Vec<McLayer>)> {
    crate::presets::NAMES
        .iter()
        .filter_map(|name| match material(name) {
            Ok(Material::Physical(layers)) => Some((
                name.to_string(),
                layers.iter().map(McLayer::from_layer).collect(),
            )),
            _ => None,
        })
        .collect()
}

/// Solves every physical preset at [`RENDER_INCIDENCE`] (what the shipped file holds).
pub fn generate(photons: u64, progress: bool) -> Result<McData> {
    let mut presets = Vec::new();
    for (name, layers) in preset_layers() {
        let mut cfg = McConfig::new(photons, RENDER_INCIDENCE);
        if progress {
            cfg = cfg.with_stderr_progress(&format!("mc {name}"));
        }
        let profile = mc::solve(&layers, &cfg)?;
        presets.push(McPreset {
            name,
            layers,
            profile: rounded(profile),
        });
    }
    Ok(McData {
        generated_by: format!(
            "skin profile --generate-mc-data crates/skin-profile/data/mc-presets.json --photons {photons}"
        ),
        cache_version: CACHE_VERSION,
        batch: mc::BATCH,
        presets,
    })
}

/// Pretty JSON of the data (one preset per block).
pub fn to_json(data: &McData) -> String {
    serde_json::to_string(data).expect("plain data serialises") + "\n"
}

/// Rounds every float of the result to 6 significant digits (module docs).
fn rounded(mut p: McProfile) -> McProfile {
    let r6 = |x: f64| -> f64 {
        if x == 0.0 || !x.is_finite() {
            return x;
        }
        let e = x.abs().log10().floor() as i32 - 5;
        let s = 10f64.powi(-e);
        (x * s).round() / s
    };
    for curves in [&mut p.r, &mut p.r_err, &mut p.t, &mut p.t_err] {
        for c in curves.iter_mut() {
            c.iter_mut().for_each(|x| *x = r6(*x));
        }
    }
    for v in [
        &mut p.rd,
        &mut p.rd_err,
        &mut p.td,
        &mut p.td_err,
        &mut p.absorbed,
        &mut p.absorbed_err,
        &mut p.balance,
        &mut p.balance_err,
        &mut p.specular,
    ] {
        v.iter_mut().for_each(|x| *x = r6(*x));
    }
    p.r_mm.iter_mut().for_each(|x| *x = r6(*x));
    p
}

/// Where [`solve_cached`] keeps results (module docs); None if no folder can be named.
pub fn cache_dir() -> Option<PathBuf> {
    if let Some(d) = std::env::var_os("SKIN_MC_CACHE") {
        return Some(PathBuf::from(d));
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME") {
        return Some(PathBuf::from(d).join("skin").join("mc"));
    }
    std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache").join("skin").join("mc"))
}

/// Where a result came from.
#[derive(Debug, Clone, PartialEq)]
pub enum McSource {
    Shipped,
    Cache(PathBuf),
    /// Solved now; stored at the path, or the reason it could not be.
    Solved(std::result::Result<PathBuf, String>),
}

/// The result for `layers` under `cfg` (incidence, photons, seed): shipped, cached or solved
/// (module docs). The shipped data is used only when it matches the photons and seed too.
pub fn solve_cached(layers: &[McLayer], cfg: &McConfig) -> Result<(McProfile, McSource)> {
    mc::validate(layers)?;
    if let Some(p) = shipped_for(layers, cfg.incidence)? {
        if p.photons >= cfg.photons.div_ceil(mc::BATCH) * mc::BATCH && p.seed == cfg.seed {
            return Ok((p, McSource::Shipped));
        }
    }
    let dir = cache_dir();
    let key = cache_key(layers, cfg);
    if let Some(path) = dir.as_ref().map(|d| d.join(format!("{key:016x}.json"))) {
        if let Ok(text) = std::fs::read_to_string(&path) {
            if let Ok(entry) = serde_json::from_str::<CacheEntry>(&text) {
                if entry.layers == layers && entry.key == key {
                    let mut p = entry.profile;
                    p.restore();
                    return Ok((p, McSource::Cache(path)));
                }
            }
        }
    }
    let profile = mc::solve(layers, cfg)?;
    let stored = match dir {
        None => Err("no cache folder (set SKIN_MC_CACHE or HOME)".to_string()),
        Some(d) => store(&d, key, layers, &profile),
    };
    Ok((profile, McSource::Solved(stored)))
}

#[derive(serde::Serialize, serde::Deserialize)]
struct CacheEntry {
    key: u64,
    layers: Vec<McLayer>,
    profile: McProfile,
}

fn store(
    dir: &Path,
    key: u64,
    layers: &[McLayer],
    profile: &McProfile,
) -> std::result::Result<PathBuf, String> {
    let entry = CacheEntry {
        key,
        layers: layers.to_vec(),
        profile: profile.clone(),
    };
    let text = serde_json::to_string(&entry).map_err(|e| e.to_string())?;
    let path = dir.join(format!("{key:016x}.json"));
    write_atomically(&path, text.as_bytes()).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(path)
}

/// Writes `bytes` to a temporary file next to `path`, then renames it over `path`.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// FNV-1a 64 of the layers and the settings that determine the result.
fn cache_key(layers: &[McLayer], cfg: &McConfig) -> u64 {
    let text = serde_json::to_string(&(
        layers,
        cfg.incidence,
        cfg.photons.div_ceil(mc::BATCH) * mc::BATCH,
        cfg.seed,
        mc::BATCH,
        CACHE_VERSION,
    ))
    .expect("plain data serialises");
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}
