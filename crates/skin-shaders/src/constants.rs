//! Numbers that the GLSL and the Rust side both use, defined once here. `compile.rs` hands them to
//! glslang as macro definitions ([`glsl_defines`]), for the build and for runtime recompiles
//! alike, so the shaders never carry a copy that could drift from the Rust one. `build.rs`
//! includes this file too (`#[path]`).

/// GPU Gems 3 ch. 14's seven-tap Gaussian of unit standard deviation (REFERENCE.md s. 2): the
/// weights of the taps at 0, +-1, +-2 and +-3 steps (they sum to 1.001). GLSL: `SEVEN_TAP_WEIGHTS`.
pub const SEVEN_TAP_WEIGHTS: [f32; 4] = [0.383, 0.242, 0.061, 0.006];

/// `blur.comp` / `blur_chain.comp` flag: tap spacing from the stretch map (else
/// `texels_per_mm` everywhere). GLSL: `BLUR_USE_STRETCH`.
pub const BLUR_USE_STRETCH: u32 = 1;
/// Flag: coverage-aware taps (drop taps outside the UV islands, alpha = 0). GLSL: `BLUR_COVERAGE`.
pub const BLUR_COVERAGE: u32 = 2;
/// Flag: the input is sharp (the unblurred irradiance): no tap more than a texel from the next.
/// GLSL: `BLUR_DENSE`.
pub const BLUR_DENSE: u32 = 4;

/// Most taps on either side of the centre in the dense kernel. GLSL: `BLUR_MAX_DENSE_TAPS`.
pub const BLUR_MAX_DENSE_TAPS: u32 = 24;

/// The thickness scale of the thin-region table's axis, t = d / (d + d0) (mm): texels crowd
/// below it (`skin_render::transmission`). GLSL: `TRANSMISSION_D0_MM`.
pub const TRANSMISSION_D0_MM: f32 = 4.0;

/// `(name, value)` of every macro the shaders get, as GLSL source text.
pub fn glsl_defines() -> Vec<(&'static str, String)> {
    let w = SEVEN_TAP_WEIGHTS.map(|x| format!("{x:?}"));
    vec![
        ("SEVEN_TAP_WEIGHTS", format!("float[4]({})", w.join(", "))),
        ("BLUR_USE_STRETCH", format!("{BLUR_USE_STRETCH}u")),
        ("BLUR_COVERAGE", format!("{BLUR_COVERAGE}u")),
        ("BLUR_DENSE", format!("{BLUR_DENSE}u")),
        ("BLUR_MAX_DENSE_TAPS", format!("{BLUR_MAX_DENSE_TAPS}")),
        ("TRANSMISSION_D0_MM", format!("{TRANSMISSION_D0_MM:?}")),
    ]
}
