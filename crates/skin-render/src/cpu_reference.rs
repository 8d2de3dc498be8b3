//! CPU references for the GPU tests: Gaussian blurs of RGBA f32 images (plain and coverage-aware),
//! the GPU-style tap blur, the analytic edge response of a sum of Gaussians, translucent-shadow-map
//! transmittance, and the flat-plane radiance Rd E / pi.
//!
//! Gaussians follow REFERENCE.md section 2: `G(v, r) = e^(-r^2 / 2v) / (2 pi v)`, a profile is
//! `sum_i w_i G(v_i)` given as `(variance, [w_r, w_g, w_b])` pairs.

/// An RGBA `f32` image, row-major, top row first, `data[y * width + x]`.
#[derive(Debug, Clone, PartialEq)]
pub struct RgbaImage {
    pub width: usize,
    pub height: usize,
    pub data: Vec<[f32; 4]>,
}

impl RgbaImage {
    pub fn new(width: usize, height: usize, fill: [f32; 4]) -> Self {
        Self {
            width,
            height,
            data: vec![fill; width * height],
        }
    }
    pub fn from_fn(width: usize, height: usize, f: impl Fn(usize, usize) -> [f32; 4]) -> Self {
        let data = (0..height)
            .flat_map(|y| (0..width).map(move |x| (x, y)))
            .map(|(x, y)| f(x, y))
            .collect();
        Self {
            width,
            height,
            data,
        }
    }
    pub fn get(&self, x: usize, y: usize) -> [f32; 4] {
        self.data[y * self.width + x]
    }
    /// Clamp-to-edge fetch.
    fn fetch(&self, x: isize, y: isize) -> [f32; 4] {
        let x = x.clamp(0, self.width as isize - 1) as usize;
        let y = y.clamp(0, self.height as isize - 1) as usize;
        self.get(x, y)
    }
    /// Bilinear sample at continuous texel coordinates (texel centres at i + 0.5), clamp-to-edge:
    /// what a GPU linear sampler returns.
    pub fn sample_bilinear(&self, px: f32, py: f32) -> [f32; 4] {
        let (fx, fy) = (px - 0.5, py - 0.5);
        let (x0, y0) = (fx.floor(), fy.floor());
        let (tx, ty) = (fx - x0, fy - y0);
        let (x0, y0) = (x0 as isize, y0 as isize);
        let mut out = [0.0; 4];
        for (dx, dy, w) in [
            (0, 0, (1.0 - tx) * (1.0 - ty)),
            (1, 0, tx * (1.0 - ty)),
            (0, 1, (1.0 - tx) * ty),
            (1, 1, tx * ty),
        ] {
            let c = self.fetch(x0 + dx, y0 + dy);
            for k in 0..4 {
                out[k] += w * c[k];
            }
        }
        out
    }
}

/// Image axis for one separable pass.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// Along x (texture u).
    U,
    /// Along y (texture v).
    V,
}

/// Sampled, normalised 1D Gaussian kernel of `variance` texels^2, radius ceil(5 sigma) taps
/// (centre at index `radius`). Variance 0 gives the identity `[1]`. For sigma >= 1 texel the kernel's
/// own variance equals `variance` to about 2e-5 relative: truncation at 5 sigma removes
/// 10 phi(5) = 1.5e-5 of it, and the sampling error is ~e^(-2 pi^2 sigma^2).
pub fn gaussian_kernel(variance: f64) -> Vec<f64> {
    if variance <= 0.0 {
        return vec![1.0];
    }
    let radius = (5.0 * variance.sqrt()).ceil() as i64;
    let w: Vec<f64> = (-radius..=radius)
        .map(|k| (-(k * k) as f64 / (2.0 * variance)).exp())
        .collect();
    let sum: f64 = w.iter().sum();
    w.into_iter().map(|x| x / sum).collect()
}

/// Sum and variance (second moment about 0, in texels^2) of a symmetric tap kernel with taps at
/// `(k - center) * step` texels: e.g. the book's seven-tap kernel [`SEVEN_TAP`] has variance
/// `1.08 step^2` and sum 1.001.
pub fn tap_kernel_moments(weights: &[f64], step: f64) -> (f64, f64) {
    let c = (weights.len() as f64 - 1.0) / 2.0;
    let sum: f64 = weights.iter().sum();
    let var = weights
        .iter()
        .enumerate()
        .map(|(k, w)| w * ((k as f64 - c) * step).powi(2))
        .sum::<f64>()
        / sum;
    (sum, var)
}

/// The seven-tap kernel of GPU Gems 3 ch. 14 (REFERENCE.md section 2), taps at -3..+3 steps: the
/// weights `blur.comp` is compiled with (`skin_shaders::constants::SEVEN_TAP_WEIGHTS`).
pub const SEVEN_TAP: [f64; 7] = {
    let w = skin_shaders::constants::SEVEN_TAP_WEIGHTS;
    [
        w[3] as f64,
        w[2] as f64,
        w[1] as f64,
        w[0] as f64,
        w[1] as f64,
        w[2] as f64,
        w[3] as f64,
    ]
};

/// Variance (texels^2) of the symmetric taps `weights` (at -c..c steps) placed `step` texels
/// apart and read through a bilinear filter: `sum w ((k h)^2 + f (1 - f)) / sum w`, where a tap at
/// k h texels reaches the texels floor(k h) and floor(k h) + 1, weighted 1 - f and f
/// (f = fract(k h)), whose second moment exceeds (k h)^2 by f (1 - f).
pub fn bilinear_taps_variance(weights: &[f64], step: f64) -> f64 {
    let c = (weights.len() as f64 - 1.0) / 2.0;
    let sum: f64 = weights.iter().sum();
    let m2: f64 = weights
        .iter()
        .enumerate()
        .map(|(k, w)| {
            let x = ((k as f64 - c) * step).abs();
            let f = x.fract();
            w * (x * x + f * (1.0 - f))
        })
        .sum();
    m2 / sum
}

/// The step (texels) at which [`bilinear_taps_variance`] is `sigma^2`, for `sigma >= 1` texel:
/// bisection over [0.5, sigma / sqrt(m2)] (m2 the taps' variance per unit step), where the
/// variance increases with the step (every tap is at least half a texel out) and brackets
/// sigma^2. This is the definition `blur.comp`'s seven taps solve for on the GPU (in closed form,
/// `blur_pass.glsl` `seven_tap_step`), so a replica built on it checks the shader against first
/// principles.
pub fn bilinear_taps_step(weights: &[f64], sigma: f64) -> f64 {
    let (_, m2) = tap_kernel_moments(weights, 1.0);
    let (mut lo, mut hi) = (0.5, (sigma / m2.sqrt()).max(0.5));
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if bilinear_taps_variance(weights, mid) < sigma * sigma {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

fn convolve_1d(img: &RgbaImage, axis: Axis, kernel: &[f64]) -> RgbaImage {
    let r = (kernel.len() / 2) as isize;
    RgbaImage::from_fn(img.width, img.height, |x, y| {
        let mut acc = [0.0f64; 4];
        for (k, w) in kernel.iter().enumerate() {
            let o = k as isize - r;
            let c = match axis {
                Axis::U => img.fetch(x as isize + o, y as isize),
                Axis::V => img.fetch(x as isize, y as isize + o),
            };
            for ch in 0..4 {
                acc[ch] += w * c[ch] as f64;
            }
        }
        acc.map(|a| a as f32)
    })
}

/// Separable Gaussian blur of all four channels with `variance` texels^2, clamp-to-edge.
pub fn gaussian_blur(img: &RgbaImage, variance: f64) -> RgbaImage {
    let k = gaussian_kernel(variance);
    convolve_1d(&convolve_1d(img, Axis::U, &k), Axis::V, &k)
}

/// Coverage-aware separable blur: alpha is the coverage (0 = empty texel). Each pass computes
/// `rgb' = sum w rgb a / sum w a` and `a' = sum w a`, i.e. it renormalises by the covered weight and
/// carries the blurred coverage on. Because the carried alpha is the blurred coverage, the U-then-V
/// result equals the 2D normalised convolution `G*(rgb a) / G*a` exactly, and chains compose like
/// Gaussians (blur v1 then v2 = blur v1 + v2). Texels whose blurred coverage is below 1e-6 get rgb = 0.
/// Empty texels therefore never bleed into covered ones (UV seams, texture borders).
pub fn coverage_blur(img: &RgbaImage, variance: f64) -> RgbaImage {
    let k = gaussian_kernel(variance);
    coverage_pass(&coverage_pass(img, Axis::U, &k), Axis::V, &k)
}

fn coverage_pass(img: &RgbaImage, axis: Axis, kernel: &[f64]) -> RgbaImage {
    let premultiplied = RgbaImage {
        width: img.width,
        height: img.height,
        data: img
            .data
            .iter()
            .map(|c| [c[0] * c[3], c[1] * c[3], c[2] * c[3], c[3]])
            .collect(),
    };
    let mut out = convolve_1d(&premultiplied, axis, kernel);
    for c in &mut out.data {
        if c[3] > 1e-6 {
            for ch in 0..3 {
                c[ch] /= c[3];
            }
        } else {
            *c = [0.0; 4];
        }
    }
    out
}

/// Coverage-aware blur with a separate mask (1 = covered): `coverage_blur` with alpha = mask.
pub fn masked_blur(img: &RgbaImage, mask: &[f32], variance: f64) -> RgbaImage {
    let mut with_mask = img.clone();
    for (c, m) in with_mask.data.iter_mut().zip(mask) {
        c[3] = *m;
    }
    coverage_blur(&with_mask, variance)
}

/// The GPU blur pass as a fragment shader does it: for each texel, taps `weights[k]` at offsets
/// `(k - center) * step(x, y)` texels along `axis`, bilinear samples, clamp-to-edge. `step` is the
/// per-texel step in texels (e.g. `sigma_mm * stretch * size`; a constant for a flat plane).
pub fn tap_blur(
    img: &RgbaImage,
    axis: Axis,
    weights: &[f64],
    step: impl Fn(usize, usize) -> f32,
) -> RgbaImage {
    let c = (weights.len() as f32 - 1.0) / 2.0;
    RgbaImage::from_fn(img.width, img.height, |x, y| {
        let s = step(x, y);
        let (cx, cy) = (x as f32 + 0.5, y as f32 + 0.5);
        let mut acc = [0.0f64; 4];
        for (k, w) in weights.iter().enumerate() {
            let o = (k as f32 - c) * s;
            let v = match axis {
                Axis::U => img.sample_bilinear(cx + o, cy),
                Axis::V => img.sample_bilinear(cx, cy + o),
            };
            for ch in 0..4 {
                acc[ch] += w * v[ch] as f64;
            }
        }
        acc.map(|a| a as f32)
    })
}

/// The error function (`libm::erf`, a port of FreeBSD's msun `s_erf.c`, max error < 1 ulp).
pub fn erf(x: f64) -> f64 {
    libm::erf(x)
}

/// Standard normal CDF `Phi(z) = (1 + erf(z / sqrt 2)) / 2`.
pub fn normal_cdf(z: f64) -> f64 {
    0.5 * (1.0 + erf(z / std::f64::consts::SQRT_2))
}

/// Response to a unit step edge (1 for x > 0) of the profile `sum_i w_i G(v_i)`, at signed distance
/// `x` across the edge: `E(x) = sum_i w_i Phi(x / sqrt v_i)` per channel. `x` and `v` in the same units
/// (mm and mm^2, or texels and texels^2). A zero variance is a sharp step.
pub fn edge_response(x: f64, gaussians: &[(f32, [f32; 3])]) -> [f64; 3] {
    let mut e = [0.0; 3];
    for &(v, w) in gaussians {
        let p = if v > 0.0 {
            normal_cdf(x / (v as f64).sqrt())
        } else if x > 0.0 {
            1.0
        } else if x < 0.0 {
            0.0
        } else {
            0.5
        };
        for ch in 0..3 {
            e[ch] += w[ch] as f64 * p;
        }
    }
    e
}

/// Translucent-shadow-map transmittance through thickness `d` mm (REFERENCE.md section 3):
/// `T(d) = sum_i w_i e^(-d^2 / 2 v_i)`, per channel (GPU Gems 3 ch. 14's factorisation
/// `R(sqrt(r^2 + d^2)) = sum_i w_i e^(-d^2 / 2 v_i) G(v_i, r)`).
pub fn tsm_transmittance(d: f64, gaussians: &[(f32, [f32; 3])]) -> [f64; 3] {
    let mut t = [0.0; 3];
    for &(v, w) in gaussians {
        let g = (-(d * d) / (2.0 * v as f64)).exp();
        for ch in 0..3 {
            t[ch] += w[ch] as f64 * g;
        }
    }
    t
}

/// Radiance leaving a flat, uniformly lit diffusing surface: `albedo rd E / pi` per channel. Valid
/// where E varies slowly over the profile's width (far from edges); with the specular term on,
/// multiply by the entry factor [`crate::tables::diffuse_transmission`] at N.L and the exit factor
/// [`crate::tables::exit_transmission`] at N.V (normalised: its cosine-weighted mean is 1).
pub fn plane_radiance(albedo: [f32; 3], rd: [f32; 3], irradiance: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|c| albedo[c] as f64 * rd[c] as f64 * irradiance[c] / std::f64::consts::PI)
}

/// Irradiance from a point light of `intensity` (W/sr, RGB) at `light` on a surface point `p` with
/// unit normal `n`: `E = I max(0, n.l) / |light - p|^2` (lengths in mm, so E is per mm^2).
pub fn point_irradiance(
    intensity: [f32; 3],
    light: [f32; 3],
    p: [f32; 3],
    n: [f32; 3],
) -> [f64; 3] {
    let d = [0, 1, 2].map(|k| light[k] as f64 - p[k] as f64);
    let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    let cos = (d[0] * n[0] as f64 + d[1] * n[1] as f64 + d[2] * n[2] as f64) / d2.sqrt();
    intensity.map(|i| i as f64 * cos.max(0.0) / d2)
}

/// Irradiance from a directional light travelling along `direction` with `irradiance` at normal
/// incidence, on a surface with unit normal `n`: `E = E0 max(0, -n.dir / |dir|)`.
pub fn directional_irradiance(irradiance: [f32; 3], direction: [f32; 3], n: [f32; 3]) -> [f64; 3] {
    let len = direction
        .iter()
        .map(|c| (*c as f64).powi(2))
        .sum::<f64>()
        .sqrt();
    let cos = -(0..3)
        .map(|k| direction[k] as f64 * n[k] as f64)
        .sum::<f64>()
        / len;
    irradiance.map(|e| e as f64 * cos.max(0.0))
}
