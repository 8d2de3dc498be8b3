//! What `skin bench` measures besides the renderer itself: the benchmark's settings (resolution rows,
//! lighting configurations and how a scene is adapted to them), the device-side floors a frame is
//! compared against, and the statistics (median, power-law fit) its tables report.
//!
//! Floors, same device, same run:
//! - [`CopyFloor`]: `copy.comp` through a one-pass render graph, reading one RGBA16F texture of the
//!   irradiance size and writing one. A blur pass reads (at least) as much and writes as much, so
//!   this is the bandwidth floor of one blur pass.
//! - the raster floor ([`declare_raster_floor`], a frame of its own through
//!   `Renderer::set_raster_floor`): the mesh drawn from the camera into the frame's target with
//!   a depth test, one texture fetch per fragment. The final pass rasterises the same mesh into
//!   the same target, so this is its floor; what it costs above it is its shading.
//! - [`empty_frame_ms`]: `Context::submit_and_wait` of an empty command buffer (command pool,
//!   fence, submit, wait): the submission overhead every frame pays.

use std::time::Instant;

use skin_graph::{
    ColorLoad, DepthLoad, ImageInfo, ImageRead, ImageState, ImageWrite, RenderGraph, TransientPool,
};
use skin_shaders::interface::{COPY, RASTER_FLOOR};
use skin_vk::{vk, Context, GpuTimer, Image, ImageDesc, Pipeline, Sampler};

use crate::harness::{self, Descriptor, HarnessError};
use crate::passes::{camera_targets, FrameInputs, DEPTH};
use crate::renderer::FrameTarget;
use crate::scene::Scene;

const RGBA16F: vk::Format = vk::Format::R16G16B16A16_SFLOAT;

/// Errors of the benchmark helpers; messages name the parameter, scene or configuration.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    #[error(transparent)]
    Vk(#[from] skin_vk::VkError),
    #[error(transparent)]
    Harness(#[from] HarnessError),
    #[error("invalid parameter {param}: {reason}")]
    InvalidParameter { param: &'static str, reason: String },
    #[error("{scene}: configuration {config} needs a light, but the scene has none")]
    NoLights { scene: String, config: &'static str },
    #[error("unknown lighting configuration {0:?} (expected one of env, 1light, 1light-tsm, 2light-tsm)")]
    UnknownConfig(String),
}

// ---------------------------------------------------------------------------------------------
// Settings

/// One row of the bench table: output size and texture-space sizes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Resolution {
    pub name: &'static str,
    pub width: u32,
    pub height: u32,
    pub irradiance_size: u32,
    pub shadow_size: u32,
}

/// The paper's setting (d'Eon et al. 2007, REFERENCE.md s. 4): final 1024x1024, irradiance 1024,
/// shadow maps 1024.
pub const PAPER: Resolution = Resolution {
    name: "paper",
    width: 1024,
    height: 1024,
    irradiance_size: 1024,
    shadow_size: 1024,
};

/// Full HD output with 2048 texture-space maps.
pub const HIGH: Resolution = Resolution {
    name: "high",
    width: 1920,
    height: 1080,
    irradiance_size: 2048,
    shadow_size: 2048,
};

/// The `--quick` smoke row: small enough for validation on a software rasteriser.
pub const QUICK: Resolution = Resolution {
    name: "quick",
    width: 128,
    height: 128,
    irradiance_size: 128,
    shadow_size: 128,
};

/// A column of the bench table: which lights and whether translucent shadow maps are on. The
/// configurations of the paper's table (REFERENCE.md s. 4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LightConfig {
    /// Environment light only: no point/directional lights (so no shadow maps), no TSM.
    Env,
    /// The scene's first light with its shadow map, TSM term off.
    OneLight,
    /// The scene's first light with the TSM transmission term.
    OneLightTsm,
    /// The scene's first two lights (the first one twice when the scene has one) with TSM.
    TwoLightTsm,
}

impl LightConfig {
    pub const ALL: [LightConfig; 4] = [
        LightConfig::Env,
        LightConfig::OneLight,
        LightConfig::OneLightTsm,
        LightConfig::TwoLightTsm,
    ];

    pub fn name(self) -> &'static str {
        match self {
            LightConfig::Env => "env",
            LightConfig::OneLight => "1light",
            LightConfig::OneLightTsm => "1light-tsm",
            LightConfig::TwoLightTsm => "2light-tsm",
        }
    }

    pub fn parse(name: &str) -> Result<LightConfig, BenchError> {
        LightConfig::ALL
            .into_iter()
            .find(|c| c.name() == name)
            .ok_or_else(|| BenchError::UnknownConfig(name.to_owned()))
    }

    /// Number of lights rendered.
    pub fn light_count(self) -> usize {
        match self {
            LightConfig::Env => 0,
            LightConfig::OneLight | LightConfig::OneLightTsm => 1,
            LightConfig::TwoLightTsm => 2,
        }
    }

    pub fn tsm(self) -> bool {
        matches!(self, LightConfig::OneLightTsm | LightConfig::TwoLightTsm)
    }
}

/// `scene` at `res` with `config`'s lights: the scene's lights truncated to the count, or the
/// first light repeated when the scene has fewer; `[render] tsm` set by the configuration. Every
/// other setting (environment, stretch, seams, specular, material) stays as the scene has it.
pub fn configure(
    scene: &Scene,
    res: &Resolution,
    config: LightConfig,
) -> Result<Scene, BenchError> {
    for (param, v, max) in [
        ("width", res.width, 16384),
        ("height", res.height, 16384),
        ("irradiance_size", res.irradiance_size, 8192),
        ("shadow_size", res.shadow_size, 8192),
    ] {
        if !(16..=max).contains(&v) {
            return Err(BenchError::InvalidParameter {
                param,
                reason: format!("{v} is out of range 16..={max} (row {})", res.name),
            });
        }
    }
    let n = config.light_count();
    if n > 0 && scene.lights.is_empty() {
        return Err(BenchError::NoLights {
            scene: scene.label.clone(),
            config: config.name(),
        });
    }
    let mut out = scene.clone();
    out.lights = (0..n)
        .map(|i| scene.lights.get(i).unwrap_or(&scene.lights[0]).clone())
        .collect();
    out.render.tsm = config.tsm();
    out.render.irradiance_size = res.irradiance_size;
    out.render.shadow_size = res.shadow_size;
    out.camera.width = res.width;
    out.camera.height = res.height;
    Ok(out)
}

/// One side of `skin bench --compare A B`: render settings changed on top of the benched scene,
/// written `key=value[,key=value...]` (or `scene` for the scene as it is). Keys: the `[render]`
/// switches `tsm`, `stretch`, `seams`, `specular`, `reduced_blur`, `lean_chain` (`on`/`off`/`true`/`false`),
/// sizes `irradiance_size`, `shadow_size` (texels), the renderer's `aliasing` of the frame
/// graph's transients (`Renderer::set_transient_aliasing`; not a scene setting), its
/// `accumulate` of the final pass's sum during the chain (`Renderer::set_accumulated_final`),
/// its `tiled_blur`, the chain's passes from workgroup-shared tiles (`Renderer::set_tiled_blur`;
/// off unless a variant turns it on, as in the renderer), its `texture_shadows`, the final
/// pass's specular shadows from the texture-space visibility
/// (`Renderer::set_texture_space_shadows`) and its `fold_accumulate` of each share of that sum
/// into the next U pass (`Renderer::set_fold_accumulate`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Variant {
    /// The text it was parsed from (how it is named in the output).
    pub name: String,
    pub settings: Vec<(VariantKey, u32)>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VariantKey {
    Tsm,
    Stretch,
    Seams,
    Specular,
    ReducedBlur,
    LeanChain,
    IrradianceSize,
    ShadowSize,
    Aliasing,
    Accumulate,
    TiledBlur,
    TextureShadows,
    FoldAccumulate,
}

impl VariantKey {
    const ALL: [(&'static str, VariantKey); 13] = [
        ("tsm", VariantKey::Tsm),
        ("stretch", VariantKey::Stretch),
        ("seams", VariantKey::Seams),
        ("specular", VariantKey::Specular),
        ("reduced_blur", VariantKey::ReducedBlur),
        ("lean_chain", VariantKey::LeanChain),
        ("irradiance_size", VariantKey::IrradianceSize),
        ("shadow_size", VariantKey::ShadowSize),
        ("aliasing", VariantKey::Aliasing),
        ("accumulate", VariantKey::Accumulate),
        ("tiled_blur", VariantKey::TiledBlur),
        ("texture_shadows", VariantKey::TextureShadows),
        ("fold_accumulate", VariantKey::FoldAccumulate),
    ];

    fn is_switch(self) -> bool {
        !matches!(self, VariantKey::IrradianceSize | VariantKey::ShadowSize)
    }
}

impl Variant {
    pub fn parse(text: &str) -> Result<Variant, BenchError> {
        let bad = |reason: String| BenchError::InvalidParameter {
            param: "--compare",
            reason: format!("{text:?}: {reason}"),
        };
        let mut settings = Vec::new();
        if text.trim() != "scene" {
            for item in text.split(',') {
                let (k, v) = item
                    .split_once('=')
                    .ok_or_else(|| bad(format!("{item:?} is not key=value (or \"scene\")")))?;
                let (k, v) = (k.trim(), v.trim());
                let key = VariantKey::ALL
                    .iter()
                    .find(|(name, _)| *name == k)
                    .map(|(_, key)| *key)
                    .ok_or_else(|| {
                        let keys: Vec<&str> = VariantKey::ALL.iter().map(|(n, _)| *n).collect();
                        bad(format!(
                            "unknown key {k:?} (expected one of {})",
                            keys.join(", ")
                        ))
                    })?;
                let value = if key.is_switch() {
                    match v {
                        "on" | "true" => 1,
                        "off" | "false" => 0,
                        _ => {
                            return Err(bad(format!(
                                "{k} = {v:?}: expected on, off, true or false"
                            )))
                        }
                    }
                } else {
                    match v.parse::<u32>() {
                        Ok(n) if (16..=8192).contains(&n) => n,
                        _ => return Err(bad(format!("{k} = {v:?}: expected texels in 16..=8192"))),
                    }
                };
                if settings.iter().any(|(seen, _)| *seen == key) {
                    return Err(bad(format!("{k} is given twice")));
                }
                settings.push((key, value));
            }
        }
        Ok(Variant {
            name: text.trim().to_owned(),
            settings,
        })
    }

    /// `scene` with this variant's settings.
    pub fn apply(&self, scene: &Scene) -> Scene {
        let mut out = scene.clone();
        let r = &mut out.render;
        for &(key, v) in &self.settings {
            match key {
                VariantKey::Tsm => r.tsm = v != 0,
                VariantKey::Stretch => r.stretch = v != 0,
                VariantKey::Seams => r.seams = v != 0,
                VariantKey::Specular => r.specular = v != 0,
                VariantKey::ReducedBlur => r.reduced_blur = v != 0,
                VariantKey::LeanChain => r.lean_chain = v != 0,
                VariantKey::IrradianceSize => r.irradiance_size = v,
                VariantKey::ShadowSize => r.shadow_size = v,
                VariantKey::Aliasing
                | VariantKey::Accumulate
                | VariantKey::TiledBlur
                | VariantKey::TextureShadows
                | VariantKey::FoldAccumulate => {}
            }
        }
        out
    }

    /// Whether the renderer aliases the frame graph's transients (default on).
    pub fn aliasing(&self) -> bool {
        self.renderer_switch(VariantKey::Aliasing)
    }

    /// Whether the renderer accumulates the final pass's sum during the chain (default on).
    pub fn accumulate(&self) -> bool {
        self.renderer_switch(VariantKey::Accumulate)
    }

    /// Whether the renderer folds each accumulation share into the next U pass (default off).
    pub fn fold_accumulate(&self) -> bool {
        self.settings
            .iter()
            .any(|&(k, v)| k == VariantKey::FoldAccumulate && v != 0)
    }

    /// Whether the renderer's blur chain reads its taps from workgroup-shared tiles (default off).
    pub fn tiled_blur(&self) -> bool {
        self.settings
            .iter()
            .any(|&(k, v)| k == VariantKey::TiledBlur && v != 0)
    }

    /// Whether the final pass's specular shadows come from the texture-space visibility
    /// (default on).
    pub fn texture_shadows(&self) -> bool {
        self.renderer_switch(VariantKey::TextureShadows)
    }

    /// A renderer setting that is on unless this variant turns it off.
    fn renderer_switch(&self, key: VariantKey) -> bool {
        self.settings
            .iter()
            .find(|(k, _)| *k == key)
            .is_none_or(|&(_, v)| v != 0)
    }
}

// ---------------------------------------------------------------------------------------------
// Statistics

/// Median (mean of the middle two for an even count); `None` when empty or any value is NaN.
pub fn median(values: &[f64]) -> Option<f64> {
    if values.is_empty() || values.iter().any(|v| v.is_nan()) {
        return None;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

/// Median and quartiles of a set of samples: how a timing is reported (the median) and how far
/// it is to be trusted (the interquartile range).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Spread {
    pub median: f64,
    /// First and third quartiles (linear interpolation between order statistics, the common
    /// "type 7" definition: position `q (n - 1)` in the sorted samples).
    pub q1: f64,
    pub q3: f64,
    pub min: f64,
    pub max: f64,
    pub samples: usize,
}

impl Spread {
    /// `None` when empty or any value is NaN.
    pub fn of(values: &[f64]) -> Option<Spread> {
        let median = median(values)?;
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let at = |q: f64| {
            let pos = q * (v.len() - 1) as f64;
            let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
            v[lo] + (pos - lo as f64) * (v[hi] - v[lo])
        };
        Some(Spread {
            median,
            q1: at(0.25),
            q3: at(0.75),
            min: v[0],
            max: v[v.len() - 1],
            samples: v.len(),
        })
    }

    /// Half the interquartile range over the median (0.02 = the middle half of the samples lies
    /// within about +-2 % of the median); NaN for a zero median.
    pub fn relative_half_iqr(&self) -> f64 {
        0.5 * (self.q3 - self.q1) / self.median
    }

    /// `median ±P %` (P = [`Spread::relative_half_iqr`] in percent), `prec` decimals.
    pub fn display(&self, prec: usize) -> String {
        format!(
            "{:.prec$} ±{:.1}%",
            self.median,
            100.0 * self.relative_half_iqr()
        )
    }
}

/// The ratio of two interleaved measurements: `a[i] / b[i]` for each pair measured back to back
/// (a pass and the floor run right after it, variant B and variant A of the same frame), and their
/// [`Spread`]. Pairing cancels what drifts between pairs (other load on a shared CPU, clocks),
/// which a ratio of two separate medians would not. Errors name the problem: unequal lengths, no
/// pairs, a non-positive or non-finite sample.
pub fn paired_ratio(a: &[f64], b: &[f64]) -> Result<Spread, BenchError> {
    let bad = |reason: String| BenchError::InvalidParameter {
        param: "paired samples",
        reason,
    };
    if a.len() != b.len() || a.is_empty() {
        return Err(bad(format!(
            "a ratio of interleaved samples needs equally many (>= 1) of each, got {} and {}",
            a.len(),
            b.len()
        )));
    }
    if let Some(x) = a.iter().chain(b).find(|x| !(x.is_finite() && **x > 0.0)) {
        return Err(bad(format!("sample {x} is not a positive finite time")));
    }
    let ratios: Vec<f64> = a.iter().zip(b).map(|(x, y)| x / y).collect();
    Ok(Spread::of(&ratios).expect("non-empty, no NaN"))
}

/// `y = coefficient * x^exponent`, fitted by least squares on `(ln x, ln y)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PowerFit {
    pub exponent: f64,
    pub coefficient: f64,
    /// Coefficient of determination of the log-log line (1 = exact power law).
    pub r_squared: f64,
}

/// Least-squares line through `(ln x, ln y)`. Needs at least two distinct positive `x` and
/// positive `y`.
pub fn power_law_fit(points: &[(f64, f64)]) -> Result<PowerFit, BenchError> {
    if points.len() < 2
        || points
            .iter()
            .any(|&(x, y)| !(x > 0.0 && y > 0.0 && x.is_finite() && y.is_finite()))
    {
        return Err(BenchError::InvalidParameter {
            param: "points",
            reason: format!("a power-law fit needs >= 2 positive finite points, got {points:?}"),
        });
    }
    let n = points.len() as f64;
    let logs: Vec<(f64, f64)> = points.iter().map(|&(x, y)| (x.ln(), y.ln())).collect();
    let (mx, my) = logs
        .iter()
        .fold((0.0, 0.0), |(a, b), &(x, y)| (a + x / n, b + y / n));
    let sxx: f64 = logs.iter().map(|&(x, _)| (x - mx).powi(2)).sum();
    let sxy: f64 = logs.iter().map(|&(x, y)| (x - mx) * (y - my)).sum();
    let syy: f64 = logs.iter().map(|&(_, y)| (y - my).powi(2)).sum();
    if sxx <= 0.0 {
        return Err(BenchError::InvalidParameter {
            param: "points",
            reason: "all x are equal: the exponent is undetermined".into(),
        });
    }
    let exponent = sxy / sxx;
    let r_squared = if syy > 0.0 {
        (sxy * sxy) / (sxx * syy)
    } else {
        1.0
    };
    Ok(PowerFit {
        exponent,
        coefficient: (my - exponent * mx).exp(),
        r_squared,
    })
}

// ---------------------------------------------------------------------------------------------
// Floors

/// Wall time of one empty submission: a fresh command pool and buffer, begin/end, submit, wait on
/// a fence (exactly what every `Renderer::render` frame pays around its commands), ms.
pub fn empty_frame_ms(ctx: &Context) -> Result<f64, BenchError> {
    let t = Instant::now();
    ctx.submit_and_wait(|_cmd| ())?;
    Ok(t.elapsed().as_secs_f64() * 1e3)
}

/// The raster floor's pipeline for a colour target of `format` (`camera.vert` +
/// `raster_floor.frag`, the final pass's raster state).
pub(crate) fn raster_floor_pipeline(
    ctx: &Context,
    format: vk::Format,
) -> Result<Pipeline, HarnessError> {
    harness::graphics_pipeline(ctx, &RASTER_FLOOR, &camera_targets(&[format]))
}

/// The raster floor as a whole frame: the pass `raster_floor` draws the mesh from the camera into
/// `target` (cleared) with a depth test against a transient depth image, like the final pass,
/// and samples one texture (the albedo map) per fragment.
pub(crate) fn declare_raster_floor<'r>(
    rg: &mut RenderGraph<'r>,
    f: FrameInputs<'r>,
    pipeline: &'r Pipeline,
    target_image: &'r Image,
    target: &FrameTarget,
) {
    let (w, h) = (target.extent.width, target.extent.height);
    let mut out = rg.import_image(target_image, target.initial);
    let mut depth = rg.create_image(ImageInfo::new("raster_floor_depth", w, h, DEPTH));
    let mut pass = rg.add_pass("raster_floor");
    pass.color_attachment(&mut out, ColorLoad::Clear([0.0; 4]))
        .depth_attachment(&mut depth, DepthLoad::Clear(1.0));
    pass.record(move |pc| {
        pc.begin_rendering();
        harness::bind(pc.ctx, pc.cmd, pipeline);
        harness::push_descriptors(
            pc.ctx,
            pc.cmd,
            pipeline,
            &[
                Descriptor::Uniform(f.uniforms),
                Descriptor::Sampled(f.textures.albedo.view, f.linear),
            ],
        );
        f.draw_mesh(pc.ctx, pc.cmd);
        pc.end_rendering();
    });
    rg.export_image(out, target.final_state);
}

/// One run of the copy floor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FloorSample {
    /// GPU time of the `copy` pass (timestamp scope, including its barrier batch), ms.
    pub gpu_ms: f64,
    /// Wall time of building, recording, submitting and waiting for the one-pass frame, ms.
    pub wall_ms: f64,
}

/// The bandwidth floor of one blur pass: `copy.comp` reads an RGBA16F `size x size` texture
/// (texelFetch) and writes another (imageStore), as the only pass of a render graph, timed by
/// timestamp queries like the renderer's passes.
pub struct CopyFloor {
    size: u32,
    pipeline: Pipeline,
    sampler: Sampler,
    src: Image,
    dst: Image,
    dst_state: ImageState,
    pool: TransientPool,
    timer: GpuTimer,
}

impl CopyFloor {
    /// Uploads [`CopyFloor::source_texel`]'s pattern into the source; builds the pipeline.
    pub fn new(ctx: &Context, size: u32) -> Result<CopyFloor, BenchError> {
        if !(1..=16384).contains(&size) {
            return Err(BenchError::InvalidParameter {
                param: "size",
                reason: format!("copy floor size {size} is out of range 1..=16384"),
            });
        }
        let bytes: Vec<u8> = (0..size * size)
            .flat_map(|i| Self::source_texel(i % size, i / size))
            .flat_map(|c| half::f16::from_f32(c).to_le_bytes())
            .collect();
        let src = ctx.upload_image(
            &ImageDesc::new(
                format!("copy floor src {size}"),
                size,
                size,
                RGBA16F,
                vk::ImageUsageFlags::SAMPLED,
            ),
            &bytes,
        )?;
        let made = (|| -> Result<_, BenchError> {
            let dst = ctx.create_image(&ImageDesc::new(
                format!("copy floor dst {size}"),
                size,
                size,
                RGBA16F,
                vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC,
            ))?;
            let rest = (|| -> Result<_, BenchError> {
                let pipeline = harness::compute_pipeline(ctx, &COPY)?;
                let sampler = match harness::linear_clamp_sampler(ctx, "copy floor") {
                    Ok(s) => s,
                    Err(e) => {
                        ctx.destroy_pipeline(pipeline);
                        return Err(e.into());
                    }
                };
                match GpuTimer::new(ctx, 4) {
                    Ok(t) => Ok((pipeline, sampler, t)),
                    Err(e) => {
                        ctx.destroy_pipeline(pipeline);
                        ctx.destroy_sampler(sampler);
                        Err(e.into())
                    }
                }
            })();
            match rest {
                Ok(r) => Ok((dst, r)),
                Err(e) => {
                    ctx.destroy_image(dst);
                    Err(e)
                }
            }
        })();
        let (dst, (pipeline, sampler, timer)) = match made {
            Ok(m) => m,
            Err(e) => {
                ctx.destroy_image(src);
                return Err(e);
            }
        };
        Ok(CopyFloor {
            size,
            pipeline,
            sampler,
            src,
            dst,
            dst_state: ImageState::UNDEFINED,
            pool: TransientPool::new(),
            timer,
        })
    }

    /// Texel `(x, y)` of the source: small multiples of 1/8, exact in f16, distinct per channel.
    pub fn source_texel(x: u32, y: u32) -> [f32; 4] {
        let v = |k: u32| ((x * 7 + y * 13 + k * 5) % 64) as f32 / 8.0;
        [v(0), v(1), v(2), 1.0 + v(3)]
    }

    pub fn size(&self) -> u32 {
        self.size
    }

    /// One frame with the single `copy` pass; the destination ends in `TRANSFER_SRC`.
    pub fn run(&mut self, ctx: &Context) -> Result<FloorSample, BenchError> {
        let started = Instant::now();
        let CopyFloor {
            size,
            pipeline,
            sampler,
            src,
            dst,
            dst_state,
            pool,
            timer,
        } = self;
        let (n, sampler) = (*size, sampler.raw);
        let mut rg = RenderGraph::new();
        // `upload_image` leaves the source in SHADER_READ; the copy only reads it.
        let src_h = rg.import_image(src, ImageState::SHADER_READ);
        let mut dst_h = rg.import_image(dst, *dst_state);
        let mut pass = rg.add_pass("copy");
        pass.read(&src_h, ImageRead::SampledCompute)
            .write(&mut dst_h, ImageWrite::StorageCompute);
        let (s, d, pipeline) = (src_h, dst_h, &*pipeline);
        pass.record(move |pc| {
            let descriptors = [
                Descriptor::Sampled(pc.image(s).view, sampler),
                Descriptor::Storage(pc.image(d).view),
            ];
            harness::record_compute(pc, pipeline, &descriptors, None, (n, n), 8);
        });
        rg.export_image(dst_h, ImageState::TRANSFER_SRC);
        let compiled = rg.compile().map_err(HarnessError::from)?;
        let times = harness::run_graph(ctx, compiled, pool, Some(timer))?;
        *dst_state = ImageState::TRANSFER_SRC;
        let wall_ms = started.elapsed().as_secs_f64() * 1e3;
        let gpu_ms = times
            .iter()
            .find(|(name, _)| name == "copy")
            .map(|(_, ms)| *ms)
            .ok_or_else(|| BenchError::InvalidParameter {
                param: "timer",
                reason: format!("no timestamp scope named \"copy\" in {times:?}"),
            })?;
        Ok(FloorSample { gpu_ms, wall_ms })
    }

    /// The destination read back as RGBA f32 (after at least one [`CopyFloor::run`]).
    pub fn read_destination(&self, ctx: &Context) -> Result<Vec<f32>, BenchError> {
        if self.dst_state == ImageState::UNDEFINED {
            return Err(BenchError::InvalidParameter {
                param: "CopyFloor",
                reason: "read_destination before the first run".into(),
            });
        }
        Ok(ctx.read_image_rgba_f32(&self.dst, self.dst_state)?)
    }

    pub fn destroy(self, ctx: &Context) {
        self.pool.destroy(ctx);
        self.timer.destroy(ctx);
        ctx.destroy_pipeline(self.pipeline);
        ctx.destroy_sampler(self.sampler);
        ctx.destroy_image(self.src);
        ctx.destroy_image(self.dst);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_even_empty_and_nan() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&[4.0, 1.0]), Some(2.5));
        assert_eq!(median(&[]), None);
        assert_eq!(median(&[1.0, f64::NAN]), None);
    }

    #[test]
    fn spread_quartiles_match_the_type_7_definition() {
        // numpy.percentile([1, 2, 3, 4, 5], [25, 75]) = [2, 4]; of [1, 2, 3, 4]: [1.75, 3.25].
        let s = Spread::of(&[5.0, 1.0, 4.0, 2.0, 3.0]).unwrap();
        assert_eq!(
            (s.median, s.q1, s.q3, s.min, s.max, s.samples),
            (3.0, 2.0, 4.0, 1.0, 5.0, 5)
        );
        assert!((s.relative_half_iqr() - 1.0 / 3.0).abs() < 1e-15);
        let s = Spread::of(&[4.0, 3.0, 2.0, 1.0]).unwrap();
        assert_eq!((s.median, s.q1, s.q3), (2.5, 1.75, 3.25));
        let one = Spread::of(&[7.0]).unwrap();
        assert_eq!((one.q1, one.q3, one.relative_half_iqr()), (7.0, 7.0, 0.0));
        assert!(Spread::of(&[]).is_none() && Spread::of(&[1.0, f64::NAN]).is_none());
        assert_eq!(
            Spread::of(&[1.0, 2.0, 3.0, 4.0, 5.0]).unwrap().display(2),
            "3.00 ±33.3%"
        );
    }

    #[test]
    fn paired_ratio_cancels_a_drift_that_separate_medians_do_not() {
        // A load that drifts 1x..4x over the run scales both members of each pair: the pass takes
        // 5.5 units of floor whatever the load. Measured in separate halves of the run (the pass
        // under the first half's load, the floor under the second's), the ratio of medians is off
        // by the drift; the interleaved pairs give 5.5 exactly, with no spread.
        let load: Vec<f64> = (0..8).map(|i| 1.0 + 3.0 * i as f64 / 7.0).collect();
        let floor: Vec<f64> = load.iter().map(|l| 2.0 * l).collect();
        let pass: Vec<f64> = floor.iter().map(|f| 5.5 * f).collect();
        let r = paired_ratio(&pass, &floor).unwrap();
        assert!(
            (r.median - 5.5).abs() < 1e-12 && r.relative_half_iqr().abs() < 1e-12,
            "{r:?}"
        );
        let separate = median(&pass[..4]).unwrap() / median(&floor[4..]).unwrap();
        assert!((separate - 5.5).abs() > 1.0, "{separate}");
        // Independent pairs: the ratio's quartiles are those of the per-pair ratios (1, 2, 3, 4).
        let r = paired_ratio(&[1.0, 4.0, 9.0, 16.0], &[1.0, 2.0, 3.0, 4.0]).unwrap();
        assert_eq!((r.median, r.q1, r.q3), (2.5, 1.75, 3.25));
    }

    #[test]
    fn paired_ratio_rejects_unpaired_or_bad_samples_naming_them() {
        for (a, b) in [
            (vec![1.0, 2.0], vec![1.0]),
            (vec![], vec![]),
            (vec![1.0], vec![0.0]),
            (vec![f64::NAN], vec![1.0]),
        ] {
            let e = paired_ratio(&a, &b).unwrap_err().to_string();
            assert!(e.contains("paired samples"), "{e}");
        }
    }

    #[test]
    fn variants_parse_apply_and_reject_bad_text_naming_it() {
        let scene = Scene::default_scene().unwrap();
        assert!(scene.render.seams && scene.render.stretch);
        let v = Variant::parse("seams=off, stretch=false,irradiance_size=512").unwrap();
        let s = v.apply(&scene);
        assert!(!s.render.seams && !s.render.stretch && s.render.irradiance_size == 512);
        assert_eq!(s.render.tsm, scene.render.tsm);
        assert_eq!(s.lights, scene.lights);
        assert_eq!(Variant::parse("scene").unwrap().apply(&scene), scene);
        // aliasing is the renderer's, not the scene's.
        let off = Variant::parse("aliasing=off").unwrap();
        assert!(!off.aliasing() && Variant::parse("scene").unwrap().aliasing());
        assert_eq!(off.apply(&scene), scene);
        // So is accumulate.
        let off = Variant::parse("accumulate=off").unwrap();
        assert!(!off.accumulate() && off.aliasing() && off.apply(&scene) == scene);
        assert!(Variant::parse("scene").unwrap().accumulate());
        // And tiled_blur, which is off unless turned on.
        let on = Variant::parse("tiled_blur=on").unwrap();
        assert!(on.tiled_blur() && on.accumulate() && on.apply(&scene) == scene);
        assert!(!Variant::parse("scene").unwrap().tiled_blur());
        assert!(!Variant::parse("tiled_blur=off").unwrap().tiled_blur());
        // And texture_shadows.
        let off = Variant::parse("texture_shadows=off").unwrap();
        assert!(!off.texture_shadows() && off.accumulate() && off.apply(&scene) == scene);
        assert!(Variant::parse("scene").unwrap().texture_shadows());
        // And fold_accumulate, off unless turned on.
        let on = Variant::parse("fold_accumulate=on").unwrap();
        assert!(on.fold_accumulate() && on.accumulate() && on.apply(&scene) == scene);
        assert!(!Variant::parse("scene").unwrap().fold_accumulate());
        for (text, needle) in [
            ("seams", "key=value"),
            ("blur=on", "unknown key \"blur\""),
            ("seams=maybe", "on, off"),
            ("irradiance_size=8", "16..=8192"),
            ("tsm=on,tsm=off", "twice"),
        ] {
            let e = Variant::parse(text).unwrap_err().to_string();
            assert!(e.contains("--compare") && e.contains(needle), "{text}: {e}");
        }
    }

    #[test]
    fn power_fit_recovers_an_exact_power_law() {
        // t = 0.003 * N^0.8 at N = 256^2 .. 2048^2 (the bench's irradiance sweep).
        let pts: Vec<(f64, f64)> = [256.0f64, 512.0, 1024.0, 2048.0]
            .iter()
            .map(|s| (s * s, 0.003 * (s * s).powf(0.8)))
            .collect();
        let fit = power_law_fit(&pts).unwrap();
        assert!((fit.exponent - 0.8).abs() < 1e-12, "{fit:?}");
        assert!((fit.coefficient / 0.003 - 1.0).abs() < 1e-9, "{fit:?}");
        assert!((fit.r_squared - 1.0).abs() < 1e-12);
    }

    #[test]
    fn power_fit_of_a_constant_plus_linear_term_lies_between_zero_and_one() {
        // t = 10 + N / 1000: fixed cost dominates at small N; the log-log slope through the four
        // points is the least-squares slope computed independently below.
        let xs = [65536.0f64, 262144.0, 1048576.0, 4194304.0];
        let pts: Vec<(f64, f64)> = xs.iter().map(|&x| (x, 10.0 + x / 1000.0)).collect();
        let fit = power_law_fit(&pts).unwrap();
        // Independent check: ln x is equally spaced (step ln 4), so the least-squares slope is
        // sum (k - 1.5) ln y_k / (5 ln 4) = (-3, -1, 1, 3) . ln y / (10 ln 4).
        let ly: Vec<f64> = pts.iter().map(|p| p.1.ln()).collect();
        let slope = (-3.0 * ly[0] - ly[1] + ly[2] + 3.0 * ly[3]) / (10.0 * 4f64.ln());
        assert!((fit.exponent - slope).abs() < 1e-12, "{fit:?} vs {slope}");
        assert!(fit.exponent > 0.0 && fit.exponent < 1.0);
        assert!(fit.r_squared < 1.0);
    }

    #[test]
    fn power_fit_rejects_bad_points_naming_them() {
        for pts in [
            vec![(1.0, 1.0)],
            vec![(1.0, 1.0), (1.0, 2.0)],
            vec![(0.0, 1.0), (2.0, 1.0)],
        ] {
            let e = power_law_fit(&pts).unwrap_err().to_string();
            assert!(e.contains("points"), "{e}");
        }
    }

    #[test]
    fn configs_parse_and_name_round_trip() {
        for c in LightConfig::ALL {
            assert_eq!(LightConfig::parse(c.name()).unwrap(), c);
        }
        let e = LightConfig::parse("3light").unwrap_err().to_string();
        assert!(e.contains("3light") && e.contains("2light-tsm"), "{e}");
    }

    #[test]
    fn configure_truncates_and_duplicates_lights_and_sets_sizes() {
        let scene = Scene::default_scene().unwrap();
        assert_eq!(
            scene.lights.len(),
            2,
            "the default scene has a key and a back light"
        );
        let env = configure(&scene, &PAPER, LightConfig::Env).unwrap();
        assert!(env.lights.is_empty() && !env.render.tsm);
        let one = configure(&scene, &HIGH, LightConfig::OneLight).unwrap();
        assert_eq!(one.lights, scene.lights[..1]);
        assert!(!one.render.tsm);
        assert_eq!(
            (
                one.camera.width,
                one.camera.height,
                one.render.irradiance_size,
                one.render.shadow_size
            ),
            (1920, 1080, 2048, 2048)
        );
        let two = configure(&scene, &PAPER, LightConfig::TwoLightTsm).unwrap();
        assert_eq!(two.lights, scene.lights);
        assert!(two.render.tsm);
        // Everything else is the scene's.
        assert_eq!(two.material, scene.material);
        assert_eq!(two.render.stretch, scene.render.stretch);
        assert_eq!(two.environment, scene.environment);

        let mut single = scene.clone();
        single.lights.truncate(1);
        let two = configure(&single, &PAPER, LightConfig::TwoLightTsm).unwrap();
        assert_eq!(
            two.lights,
            vec![scene.lights[0].clone(), scene.lights[0].clone()]
        );

        let mut dark = scene.clone();
        dark.lights.clear();
        assert!(configure(&dark, &PAPER, LightConfig::Env).is_ok());
        let e = configure(&dark, &PAPER, LightConfig::OneLightTsm)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("1light-tsm") && e.contains("default-scene.toml"),
            "{e}"
        );
    }

    /// The floor pass copies exactly (f16 pattern read back unchanged), is timed, and its steady
    /// state allocates nothing; the empty frame takes positive time. Sync validation on.
    #[test]
    fn copy_floor_copies_exactly_and_steady_state_allocates_nothing() {
        let ctx = skin_vk::testing::test_context("bench copy floor");
        let n = 40; // not a multiple of the 8x8 work group: the bounds check matters
        let mut floor = CopyFloor::new(&ctx, n).unwrap();
        let first = floor.run(&ctx).unwrap();
        let before = ctx.allocation_count();
        let again = [floor.run(&ctx).unwrap(), floor.run(&ctx).unwrap()];
        assert_eq!(
            ctx.allocation_count(),
            before,
            "steady-state copy frames allocated"
        );
        for s in std::iter::once(first).chain(again) {
            // The timed pass lies inside the submission the wall clock spans.
            assert!(s.gpu_ms > 0.0 && s.wall_ms > s.gpu_ms, "{s:?}");
        }
        let got = floor.read_destination(&ctx).unwrap();
        for y in 0..n {
            for x in 0..n {
                let i = ((y * n + x) * 4) as usize;
                assert_eq!(
                    got[i..i + 4],
                    CopyFloor::source_texel(x, y),
                    "texel ({x}, {y})"
                );
            }
        }
        assert!(empty_frame_ms(&ctx).unwrap() > 0.0);
        floor.destroy(&ctx);
        ctx.finish().unwrap();
    }

    #[test]
    fn copy_floor_rejects_size_zero() {
        let ctx = skin_vk::testing::test_context("bench copy floor size");
        let e = CopyFloor::new(&ctx, 0).err().unwrap().to_string();
        assert!(e.contains("size"), "{e}");
        ctx.finish().unwrap();
    }

    #[test]
    fn configure_rejects_out_of_range_sizes_naming_them() {
        let mut r = QUICK;
        r.irradiance_size = 8;
        let e = configure(&Scene::default_scene().unwrap(), &r, LightConfig::Env)
            .unwrap_err()
            .to_string();
        assert!(e.contains("irradiance_size") && e.contains('8'), "{e}");
    }
}
