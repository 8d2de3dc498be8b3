//! Built-in materials.
//!
//! - `skin1`, `skin2`, `marble`, `apple`, `potato`: Jensen et al. 2001, table of measured
//!   sigma_s', sigma_a (1/mm) and eta (REFERENCE.md section 1); semi-infinite, smooth surface.
//! - `skin3`: a three-layer skin after the geometry of Donner & Jensen 2005 / Donner et al. 2008
//!   (epidermis 0.25 mm over dermis, eta 1.4). The per-layer coefficients are ASSUMED (see
//!   [`skin3_layers`] and the crate README): they come from published tissue formulas evaluated
//!   at 650 / 550 / 450 nm, not from d'Eon's (unpublished) parameters.
//! - `deon-skin`: the published six-Gaussian fit of d'Eon, Luebke & Enderton 2007
//!   (REFERENCE.md section 2).

use crate::{Error, Gaussian, Layer, Medium, Result, Rgb};

/// A built-in material: physical layers, or a Gaussian table given directly.
#[derive(Debug, Clone, PartialEq)]
pub enum Material {
    Physical(Vec<Layer>),
    Gaussians(Vec<Gaussian>),
}

/// Jensen et al. 2001 measured parameters: (name, sigma_s', sigma_a, eta).
pub const JENSEN_MEASURED: [(&str, Rgb, Rgb, f64); 5] = [
    ("skin1", [0.74, 0.88, 1.01], [0.032, 0.17, 0.48], 1.3),
    ("skin2", [1.09, 1.59, 1.79], [0.013, 0.070, 0.145], 1.3),
    ("marble", [2.19, 2.62, 3.00], [0.0021, 0.0041, 0.0071], 1.5),
    ("apple", [2.29, 2.39, 1.97], [0.0030, 0.0034, 0.046], 1.3),
    ("potato", [0.68, 0.70, 0.55], [0.0024, 0.0090, 0.12], 1.3),
];

/// Names accepted by [`material`].
pub const NAMES: [&str; 7] = [
    "skin1",
    "skin2",
    "marble",
    "apple",
    "potato",
    "skin3",
    "deon-skin",
];

/// d'Eon et al. 2007 six-Gaussian skin table (variance mm^2; weights R, G, B).
pub const DEON_SKIN: [(f64, Rgb); 6] = [
    (0.0064, [0.233, 0.455, 0.649]),
    (0.0484, [0.100, 0.336, 0.344]),
    (0.187, [0.118, 0.198, 0.0]),
    (0.567, [0.113, 0.007, 0.007]),
    (1.99, [0.358, 0.004, 0.0]),
    (7.41, [0.078, 0.0, 0.0]),
];

/// Looks up a built-in material by name (case-insensitive).
pub fn material(name: &str) -> Result<Material> {
    let lower = name.to_ascii_lowercase();
    if let Some((_, s, a, eta)) = JENSEN_MEASURED.iter().find(|m| m.0 == lower) {
        let m = Medium::new(*a, *s, *eta)?;
        return Ok(Material::Physical(vec![Layer::new(m, f64::INFINITY)]));
    }
    match lower.as_str() {
        "skin3" => Ok(Material::Physical(skin3_layers())),
        "deon-skin" => Ok(Material::Gaussians(deon_skin())),
        _ => Err(Error::UnknownMaterial(name.to_string())),
    }
}

/// The d'Eon six-Gaussian table as [`Gaussian`]s.
pub fn deon_skin() -> Vec<Gaussian> {
    DEON_SKIN
        .iter()
        .map(|&(variance_mm2, weights)| Gaussian {
            variance_mm2,
            weights,
        })
        .collect()
}

/// Wavelengths (nm) that stand for the R, G, B channels in [`skin3_layers`].
pub const SKIN3_WAVELENGTHS_NM: Rgb = [650.0, 550.0, 450.0];

/// Reduced scattering a' (lambda / 500 nm)^(-b) in 1/mm, with a' in 1/mm.
fn power_law(a: f64, b: f64) -> Rgb {
    SKIN3_WAVELENGTHS_NM.map(|l| a * (l / 500.0).powf(-b))
}

/// Jacques (1998, "Skin optics", OMLC News) melanosome absorption 6.6e11 lambda^-3.33 1/cm, in 1/mm.
fn melanin() -> Rgb {
    SKIN3_WAVELENGTHS_NM.map(|l| 0.1 * 6.6e11 * l.powf(-3.33))
}

/// Jacques (1998) skin baseline absorption 0.244 + 85.3 e^(-(lambda - 154)/66.2) 1/cm, in 1/mm.
fn baseline() -> Rgb {
    SKIN3_WAVELENGTHS_NM.map(|l| 0.1 * (0.244 + 85.3 * (-(l - 154.0) / 66.2).exp()))
}

/// Whole blood (150 g/L haemoglobin, 64 500 g/mol, fully oxygenated) absorption in 1/mm:
/// 2.303 eps C with eps(HbO2) = 368, 43 016, 62 816 1/(cm M) at 650, 550, 450 nm (Prahl's table).
fn blood() -> Rgb {
    let c = 150.0 / 64_500.0;
    [368.0, 43_016.0, 62_816.0].map(|eps| 0.1 * 2.303 * eps * c)
}

fn mix(f: f64, a: Rgb, base: Rgb) -> Rgb {
    std::array::from_fn(|c| f * a[c] + (1.0 - f) * base[c])
}

/// Three-layer skin. Geometry after Donner & Jensen 2005 / Donner et al. 2008: epidermis 0.25 mm,
/// eta 1.4 everywhere (index-matched inside). Everything else is ASSUMED:
///
/// | layer | thickness | sigma_s' (a' at 500 nm, b) | sigma_a |
/// |---|---|---|---|
/// | epidermis | 0.25 mm | 6.67/mm, 0.69 | 2 % melanin + 98 % baseline |
/// | papillary dermis | 0.5 mm | 4.36/mm, 1.35 | 0.5 % blood + 99.5 % baseline |
/// | reticular dermis | semi-infinite | 4.36/mm, 1.35 | 2 % blood + 98 % baseline |
///
/// (scattering power laws as in Jacques 2013's review; absorption formulas in the helpers above.)
pub fn skin3_layers() -> Vec<Layer> {
    let eta = 1.4;
    let epi_s = power_law(6.67, 0.69);
    let derm_s = power_law(4.36, 1.35);
    let epi_a = mix(0.02, melanin(), baseline());
    let pap_a = mix(0.005, blood(), baseline());
    let ret_a = mix(0.02, blood(), baseline());
    let m = |a: Rgb, s: Rgb| Medium {
        sigma_a: a,
        sigma_s_prime: s,
        eta,
    };
    vec![
        Layer::new(m(epi_a, epi_s), 0.25),
        Layer::new(m(pap_a, derm_s), 0.5),
        Layer::new(m(ret_a, derm_s), f64::INFINITY),
    ]
}
