//! Environment lighting as order-2 spherical harmonics (9 coefficients per channel): the irradiance
//! of Ramamoorthi & Hanrahan 2001, "An Efficient Representation for Irradiance Environment Maps".
//! E(n) = sum_lm A_l L_lm Y_lm(n), A_0 = pi, A_1 = 2 pi / 3, A_2 = pi / 4. Exact for environments of
//! order <= 2 and within ~3 % of the true irradiance for any environment (their paper, section 3).

use std::f64::consts::PI;
use std::path::Path;

/// SH coefficients L_lm (RGB) in the order (0,0), (1,-1), (1,0), (1,1), (2,-2), (2,-1), (2,0), (2,1), (2,2).
pub type Sh9 = [[f32; 3]; 9];

/// Real SH basis Y_lm at unit direction (x, y, z).
pub fn sh9_basis(d: [f64; 3]) -> [f64; 9] {
    let [x, y, z] = d;
    [
        0.282_094_791_773_878_1,
        0.488_602_511_902_919_9 * y,
        0.488_602_511_902_919_9 * z,
        0.488_602_511_902_919_9 * x,
        1.092_548_430_592_079_2 * x * y,
        1.092_548_430_592_079_2 * y * z,
        0.315_391_565_252_520_05 * (3.0 * z * z - 1.0),
        1.092_548_430_592_079_2 * x * z,
        0.546_274_215_296_039_6 * (x * x - y * y),
    ]
}

/// The convolution with max(cos, 0) per band (A_l).
pub const BAND_FACTORS: [f64; 9] = [
    PI,
    2.0 * PI / 3.0,
    2.0 * PI / 3.0,
    2.0 * PI / 3.0,
    PI / 4.0,
    PI / 4.0,
    PI / 4.0,
    PI / 4.0,
    PI / 4.0,
];

/// A constant radiance L in every direction: only L_00 = 2 sqrt(pi) L, so E = pi L.
pub fn sh9_constant(radiance: [f32; 3]) -> Sh9 {
    let mut sh = [[0.0; 3]; 9];
    let k = (4.0 * PI).sqrt() as f32;
    sh[0] = radiance.map(|c| c * k);
    sh
}

/// Projects an equirectangular (latitude-longitude) RGBA map onto SH. Row 0 is the +Y pole (up),
/// u = 0 points along -Z and increases towards +X (the common "lat-long" convention); each texel is
/// weighted by its solid angle.
pub fn sh9_from_equirect(width: u32, height: u32, rgba: &[f32], scale: f32) -> Sh9 {
    let mut acc = [[0.0f64; 3]; 9];
    for row in 0..height {
        let theta = PI * (row as f64 + 0.5) / height as f64; // from +Y
        let d_omega = (2.0 * PI / width as f64) * (PI / height as f64) * theta.sin();
        for col in 0..width {
            let phi = 2.0 * PI * (col as f64 + 0.5) / width as f64;
            let dir = [
                theta.sin() * phi.sin(),
                theta.cos(),
                -theta.sin() * phi.cos(),
            ];
            let basis = sh9_basis(dir);
            let texel = &rgba[((row * width + col) * 4) as usize..][..3];
            for (a, b) in acc.iter_mut().zip(basis) {
                for c in 0..3 {
                    a[c] += texel[c] as f64 * b * d_omega;
                }
            }
        }
    }
    acc.map(|a| a.map(|v| (v * scale as f64) as f32))
}

/// Loads an equirectangular EXR and projects it (see [`sh9_from_equirect`]). Every RGB texel must
/// be finite and non-negative radiance (`skin_io::check_radiance`): a NaN would turn every pixel
/// of the frame into NaN.
pub fn sh9_from_exr(path: &Path, scale: f32) -> Result<Sh9, skin_io::IoError> {
    let (w, h, rgba) = skin_io::read_exr_rgba(path)?;
    skin_io::check_radiance(path, w, h, &rgba)?;
    Ok(sh9_from_equirect(w, h, &rgba, scale))
}

/// Irradiance at a surface with unit normal `n` (what `irradiance.frag` evaluates).
pub fn irradiance(sh: &Sh9, n: [f64; 3]) -> [f64; 3] {
    let basis = sh9_basis(n);
    let mut e = [0.0; 3];
    for i in 0..9 {
        for c in 0..3 {
            e[c] += BAND_FACTORS[i] * sh[i][c] as f64 * basis[i];
        }
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute-force E(n) = int L(w) max(n.w, 0) dw over a fine lat-long grid.
    fn brute_force(l: impl Fn([f64; 3]) -> f64, n: [f64; 3]) -> f64 {
        let (nt, np) = (400, 800);
        let mut e = 0.0;
        for i in 0..nt {
            let theta = PI * (i as f64 + 0.5) / nt as f64;
            for j in 0..np {
                let phi = 2.0 * PI * (j as f64 + 0.5) / np as f64;
                let w = [
                    theta.sin() * phi.sin(),
                    theta.cos(),
                    -theta.sin() * phi.cos(),
                ];
                let cos = n[0] * w[0] + n[1] * w[1] + n[2] * w[2];
                e += l(w) * cos.max(0.0) * theta.sin() * (PI / nt as f64) * (2.0 * PI / np as f64);
            }
        }
        e
    }

    fn equirect(l: impl Fn([f64; 3]) -> f64, w: u32, h: u32) -> Vec<f32> {
        let mut rgba = Vec::new();
        for row in 0..h {
            let theta = PI * (row as f64 + 0.5) / h as f64;
            for col in 0..w {
                let phi = 2.0 * PI * (col as f64 + 0.5) / w as f64;
                let v = l([
                    theta.sin() * phi.sin(),
                    theta.cos(),
                    -theta.sin() * phi.cos(),
                ]) as f32;
                rgba.extend_from_slice(&[v, v, v, 1.0]);
            }
        }
        rgba
    }

    #[test]
    fn constant_environment_gives_pi_l() {
        let sh = sh9_constant([0.5, 1.0, 2.0]);
        for n in [[0.0, 1.0, 0.0], [0.6, 0.0, 0.8], [0.0, 0.0, -1.0]] {
            let e = irradiance(&sh, n);
            for (c, l) in [0.5, 1.0, 2.0].iter().enumerate() {
                assert!((e[c] - PI * l).abs() < 1e-5, "{e:?}");
            }
        }
        let rgba = equirect(|_| 1.0, 64, 32);
        let sh = sh9_from_equirect(64, 32, &rgba, 1.0);
        assert!((irradiance(&sh, [0.0, 0.0, 1.0])[0] - PI).abs() < 2e-3);
    }

    #[test]
    fn order_two_environment_is_exact_and_a_sky_is_close() {
        // L = 1 + 0.5 y + 0.3 x z is of order <= 2: SH irradiance is exact (to the grid's accuracy).
        let l = |w: [f64; 3]| 1.0 + 0.5 * w[1] + 0.3 * w[0] * w[2];
        let sh = sh9_from_equirect(256, 128, &equirect(l, 256, 128), 1.0);
        for n in [[0.0, 1.0, 0.0], [0.6, 0.0, 0.8], [-0.48, 0.6, -0.64]] {
            let (got, want) = (irradiance(&sh, n)[0], brute_force(l, n));
            assert!(
                (got - want).abs() / want < 2e-3,
                "n {n:?}: SH {got} vs {want}"
            );
        }
        // A bright upper hemisphere (not band-limited): within the paper's few-percent bound where lit.
        let sky = |w: [f64; 3]| if w[1] > 0.0 { 1.0 } else { 0.1 };
        let sh = sh9_from_equirect(256, 128, &equirect(sky, 256, 128), 1.0);
        for n in [[0.0, 1.0, 0.0], [0.8, 0.6, 0.0], [1.0, 0.0, 0.0]] {
            let (got, want) = (irradiance(&sh, n)[0], brute_force(sky, n));
            assert!(
                (got - want).abs() / want < 0.05,
                "n {n:?}: SH {got} vs {want}"
            );
        }
    }
}
