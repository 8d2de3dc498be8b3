//! The blur chain (`blur_chain.comp`): texture i of the chain is texture i-1 blurred by a
//! separable Gaussian of variance v_(i+1) - v_i (Gaussians compose by adding variances), so that
//! texture i holds the irradiance convolved with G(v_(i+1) - v_1); texture 0 is the irradiance
//! itself (REFERENCE.md s. 2-3). Each step is a U pass then a V pass (`blur{i}_u`, `blur{i}_v`)
//! through a transient, with taps spaced by sigma mm times the stretch map's texels per mm.
//!
//! As the chapter does, the stretch map is blurred along with the irradiance, in the same passes
//! and with the same taps: step i reads its tap spacing from stretch texture i-1 (the stretch
//! blurred as far as the step's input) and writes stretch texture i. The stretch map carries the
//! thickness through the object in its other two channels, so each Gaussian also gets the
//! thickness averaged over its own footprint, for the light through thin regions.
//!
//! With `[render] reduced_blur`, the wide Gaussians run on reduced-resolution textures: texture i
//! is n / 2^L_i texels per side ([`texture_sizes`]), halving (at most once a step, at most
//! [`MAX_REDUCTION`] times) wherever its whole blur, sigma_i = sqrt(v_i - v_0) mm at the mesh's
//! mean texel density, still spans [`MIN_REDUCED_SIGMA_TEXELS`] of the smaller texels: a texture
//! blurred that far has no detail a finer grid would hold, and the final pass's bilinear lookup
//! of it is a smooth interpolation. A step that halves does so in its U pass along U and in its V
//! pass along V, each tap set still of variance exactly sigma^2 (`blur_pass.glsl`, phase 0.5), so
//! the chain's variances add as before; what changes is only the grid the result is kept on.
//!
//! Each pass runs `blur_chain.comp`, two sampler fetches per tap, or with
//! `Renderer::set_tiled_blur(true)` `blur_chain_tiled.comp`: a workgroup of [`si::BLUR_TILE`]
//! output texels along the pass's direction loads its stretch of the input line, and the apron
//! its taps reach, into workgroup memory once and sums its taps from there (`blur_tiled.glsl`).
//! Same kernels, same sums (`tests/render_tiled_blur.rs`); on lavapipe the tiled passes take
//! twice as long, so they are off by default.
//!
//! With the final sum accumulated ([`super::accumulate`]) and `Renderer::set_fold_accumulate`
//! (off by default), a U pass on the sum's grid whose input is chain texture i runs
//! `blur_chain_acc.comp` and adds texture i's share as well ([`declare`]); the tiled passes are
//! not folded.
//!
//! With `[render] lean_chain` the passes fetch the stretch-and-thickness texture at fewer taps:
//! with TSM off at none ([`declare_lean`]: the irradiance alone, its taps spaced by the rendered
//! stretch map; 0.07 % RMS of the lit head from the chapter's chain, 0.73x its texture-space time
//! on lavapipe), with TSM on at three of the seven on the fixed loop (`blur_chain_lean.comp`, the
//! three weighted to the same variance sigma^2).

use skin_graph::{Handle, Image as GraphImage, ImageInfo, ImageRead, ImageWrite, RenderGraph};
use skin_shaders::interface::{
    self as si, AccumulateVariant, BlurAccumulatePush, BlurKernels, BlurPush, Pod,
};
use skin_vk::{Context, Pipeline};

use super::accumulate::{Accumulator, Share};
use super::{FrameInputs, RGBA16F};
use crate::harness::{self, Descriptor, HarnessError};

/// A blur program's pipeline for passes that need at most `kernels`: `si::BLUR_CHAIN` (the
/// chapter's chain), `si::BLUR_CHAIN_TILED` (from workgroup-shared tiles), `si::BLUR` (the lean
/// chain without TSM, [`declare_lean`]) or `si::BLUR_CHAIN_LEAN` (the lean chain with TSM: the
/// stretch and the thickness from three of the seven taps).
pub(crate) fn pipeline(
    ctx: &Context,
    program: &si::Program,
    kernels: BlurKernels,
) -> Result<Pipeline, HarnessError> {
    harness::specialized_compute_pipeline(ctx, program, &kernels.constants())
}

/// `blur_chain_acc.comp`'s pipeline for one share `variant` and passes that need at most
/// `kernels`.
pub(crate) fn accumulate_pipeline(
    ctx: &Context,
    variant: AccumulateVariant,
    kernels: BlurKernels,
) -> Result<Pipeline, HarnessError> {
    let constants = variant.with_blur_kernels(kernels);
    harness::specialized_compute_pipeline(ctx, &si::BLUR_CHAIN_ACC, &constants)
}

/// The kernels of [`BlurPipelines`], in the order its pipelines are built.
pub(crate) const BLUR_KERNELS: [BlurKernels; 3] =
    [BlurKernels::All, BlurKernels::Dense, BlurKernels::Fixed];

/// A blur program's pipelines, one per [`BlurKernels`] (`blur_pass.glsl` compiles out the
/// kernels a pipeline's passes cannot need): `fixed` (the fine and seven-tap kernels in a loop
/// of fixed length) for the passes without [`si::BLUR_DENSE`], which are all but the chain's
/// first step unless its texels may reach a sigma of one texel, `dense` for a first step whose
/// dense kernels all fit in `BLUR_MAX_DENSE_TAPS` taps a side, `all` for any pass
/// ([`first_step_kernels`]). On lavapipe a pass on `all` takes 1.4x-1.6x as long as on `fixed`
/// (BENCHMARKS.md, issue 12).
pub(crate) struct BlurPipelines {
    pub all: Pipeline,
    pub dense: Pipeline,
    pub fixed: Pipeline,
}

impl BlurPipelines {
    /// From pipelines built in [`BLUR_KERNELS`] order.
    pub fn from_built(mut next: impl FnMut() -> Pipeline) -> BlurPipelines {
        let (all, dense, fixed) = (next(), next(), next());
        BlurPipelines { all, dense, fixed }
    }

    /// The pipeline for passes that need at most `kernels`.
    pub fn get(&self, kernels: BlurKernels) -> &Pipeline {
        match kernels {
            BlurKernels::All => &self.all,
            BlurKernels::Dense => &self.dense,
            BlurKernels::Fixed => &self.fixed,
        }
    }

    pub fn destroy(self, ctx: &Context) {
        for p in [self.all, self.dense, self.fixed] {
            ctx.destroy_pipeline(p);
        }
    }
}

/// How the chain runs this frame.
pub(crate) struct Settings<'a> {
    /// Texture size (texels per side).
    pub n: u32,
    /// `(variance mm², weights)` ascending, as resolved by the material.
    pub gaussians: &'a [(f32, [f32; 3])],
    /// Stretch-corrected taps (else `mean_texels_per_mm` everywhere).
    pub stretch: bool,
    /// Coverage-aware taps (seams on).
    pub seams: bool,
    /// Texel density averaged over the mesh, used where stretch correction is off.
    pub mean_texels_per_mm: f32,
    /// The most texels per mm along U or V of any triangle, which bounds the stretch map.
    pub max_texels_per_mm: f32,
    /// The wide Gaussians on reduced-resolution textures ([`texture_sizes`]).
    pub reduced: bool,
    /// The lean chain: with TSM off [`declare_lean`] (the irradiance blurred alone, its taps
    /// spaced by the rendered stretch map), with TSM on the chapter's steps reading the
    /// stretch-and-thickness texture at three of the seven taps (`blur_chain_lean.comp`).
    pub lean: bool,
    /// Translucent shadow maps on: the chain also blurs the thickness per Gaussian.
    pub tsm: bool,
}

/// The most times the chain halves its resolution (n / 4 at the widest).
pub(crate) const MAX_REDUCTION: u32 = 2;
/// A chain texture is kept at half its predecessor's resolution only where its whole blur,
/// sigma_i = sqrt(v_i - v_0) mm, spans at least this many of the smaller texels (at the mesh's
/// mean texel density), and the step's own sigma at least one input texel.
pub(crate) const MIN_REDUCED_SIGMA_TEXELS: f32 = 1.5;

/// Texels per side of each chain texture: texture 0 (the irradiance) at `n`, texture i at
/// `n / 2^L_i`, L_i = 0 unless `reduced` (see the module docs).
pub(crate) fn texture_sizes(s: &Settings<'_>) -> Vec<u32> {
    let mut sizes = vec![s.n];
    let mut level = 0u32;
    let v0 = s.gaussians.first().map_or(0.0, |g| g.0);
    for i in 1..s.gaussians.len() {
        let halvable = (s.n >> level) % 2 == 0 && s.n >> (level + 1) >= 16;
        if s.reduced && level < MAX_REDUCTION && halvable {
            let tpm = s.mean_texels_per_mm / (1u32 << level) as f32;
            let whole = (s.gaussians[i].0 - v0).max(0.0).sqrt() * tpm / 2.0;
            let step = (s.gaussians[i].0 - s.gaussians[i - 1].0).max(0.0).sqrt() * tpm;
            if whole >= MIN_REDUCED_SIGMA_TEXELS && step >= 1.0 {
                level += 1;
            }
        }
        sizes.push(s.n >> level);
    }
    sizes
}

/// Whether the chain blurs the irradiance alone ([`declare_lean`]): lean, and TSM off.
fn runs_lean(s: &Settings<'_>) -> bool {
    s.lean && !s.tsm
}

/// The sides of the chain's stretch-and-thickness textures i >= 1 ([`BlurChain::stretch`])
/// as `--dump-passes` writes them (`stretch{i}`): [`texture_sizes`], none for the lean chain.
pub(crate) fn stretch_sizes(s: &Settings<'_>) -> Option<Vec<u32>> {
    (!runs_lean(s)).then(|| texture_sizes(s))
}

/// The kernels the first step (the unblurred irradiance's, `n` texels) may need at some texel.
/// `choose_kernel` (`blur_pass.glsl`) takes a dense kernel only where the step's sigma is at
/// least a texel and the step does not halve, and the wide one only where 3.5 sigma passes
/// `BLUR_MAX_DENSE_TAPS`. No texel's stretch exceeds the mesh's largest density (the chain only
/// averages the rendered stretch; 0.1 % covers its RGBA16F rounding), so that density bounds
/// sigma at every texel: below one texel the step runs on the fixed-taps pipeline and without
/// its dense flag, below 24 / 3.5 texels on the one without the wide kernel ([`BlurPipelines`]).
fn first_step_kernels(s: &Settings<'_>, sizes: &[u32]) -> BlurKernels {
    let (Some(a), Some(b)) = (s.gaussians.first(), s.gaussians.get(1)) else {
        return BlurKernels::Fixed;
    };
    let densest = match s.stretch {
        true => s.max_texels_per_mm.max(s.mean_texels_per_mm),
        false => s.mean_texels_per_mm,
    };
    let sigma_texels = (b.0 - a.0).max(0.0).sqrt() * densest * 1.001;
    if sizes[1] != sizes[0] || sigma_texels < 1.0 {
        BlurKernels::Fixed
    } else if 3.5 * sigma_texels <= skin_shaders::constants::BLUR_MAX_DENSE_TAPS as f32 {
        BlurKernels::Dense
    } else {
        BlurKernels::All
    }
}

/// Step i's kernels and its `BLUR_DENSE` flag: the first step reads the unblurred irradiance,
/// sharp at the texel level, on `first` ([`first_step_kernels`]); every later one on the fixed loop.
fn step_kernels(i: usize, first: BlurKernels) -> (BlurKernels, u32) {
    let kernels = if i == 0 { first } else { BlurKernels::Fixed };
    let dense = match kernels {
        BlurKernels::Fixed => 0,
        _ => si::BLUR_DENSE,
    };
    (kernels, dense)
}

/// What the chain produced.
pub(crate) struct BlurChain {
    /// Texture 0 (the irradiance) followed by one texture per Gaussian after the first.
    pub textures: Vec<Handle<GraphImage>>,
    /// The stretch-and-thickness texture of each of `textures`: 0 as rendered, i blurred like
    /// texture i (the lean chain: the rendered one throughout).
    pub stretch: Vec<Handle<GraphImage>>,
    /// The stretch is blurred along (`stretch{i}` are the chain's own; not the lean chain).
    pub stretch_blurred: bool,
}

impl BlurChain {
    /// The chain's images by the names `--dump-passes` writes: `blur{i}` and `stretch{i}` for
    /// i >= 1 (texture 0 and stretch 0 are the irradiance pass's own).
    pub fn named(&self) -> Vec<(String, Handle<GraphImage>)> {
        let blurred = self.textures.iter().enumerate().skip(1);
        let stretch = self.stretch.iter().enumerate().skip(1);
        let stretch = stretch.filter(|_| self.stretch_blurred);
        blurred
            .map(|(i, h)| (format!("blur{i}"), *h))
            .chain(stretch.map(|(i, h)| (format!("stretch{i}"), *h)))
            .collect()
    }
}

/// The U then V direction of a separable step.
fn axis(d: usize) -> [f32; 2] {
    if d == 0 {
        [1.0, 0.0]
    } else {
        [0.0, 1.0]
    }
}

/// How a pass of the chapter's chain samples its taps: from a workgroup-shared tile
/// (`blur_chain_tiled.comp`, [`si::BLUR_TILE`] texels a workgroup) or with the sampler, on these
/// pipelines (`blur_chain.comp`, or the lean chain's `blur_chain_lean.comp`).
#[derive(Clone, Copy)]
enum Taps<'r> {
    Tiled,
    Sampled(&'r BlurPipelines),
}

/// An image and its stretch-and-thickness texture, which every pass reads and writes together.
#[derive(Clone, Copy)]
struct Pair {
    image: Handle<GraphImage>,
    stretch: Handle<GraphImage>,
}

/// One blur pass `src` -> `dst` (new versions of both images of the pair, `w` x `h`); with
/// `fold = Some((acc, i))` it also adds chain texture i's (`src`'s) share into the sum.
#[allow(clippy::too_many_arguments)] // each is one of the pass's inputs; a struct would only rename them
fn blur_pass<'r>(
    rg: &mut RenderGraph<'r>,
    f: FrameInputs<'r>,
    (w, h): (u32, u32),
    name: String,
    src: Pair,
    dst: &mut Pair,
    (push, kernels): (BlurPush, BlurKernels),
    fold: Option<(&mut Accumulator<'_, 'r>, usize)>,
    taps: Taps<'r>,
) {
    // A folded share: its sum image is created (first share) before the pass is declared, and
    // its pipelines are those of its variant (declare folds only where they exist).
    let mut share: Option<(Share, &'r BlurPipelines)> = None;
    let mut fold = fold;
    if let Some((acc, i)) = fold.as_mut() {
        let s = acc.begin(rg, *i);
        if let Some(folded) = &acc.pipelines.folded {
            share = Some((s, &folded[usize::from(s.init)]));
        }
    }
    let mut pass = rg.add_pass(name);
    pass.read(&src.image, ImageRead::SampledCompute)
        .read(&src.stretch, ImageRead::SampledCompute)
        .write(&mut dst.image, ImageWrite::StorageCompute)
        .write(&mut dst.stretch, ImageWrite::StorageCompute);
    if let (Some((acc, _)), Some((share, _))) = (fold, share.as_mut()) {
        acc.declare(&mut pass, share);
    }
    let dst = *dst;
    pass.record(move |pc| {
        let descriptors = [
            Descriptor::Sampled(pc.image(src.image).view, f.linear),
            Descriptor::Sampled(pc.image(src.stretch).view, f.linear),
            Descriptor::Storage(pc.image(dst.image).view),
            Descriptor::Storage(pc.image(dst.stretch).view),
        ];
        if let Some((share, pipelines)) = share {
            // blur_chain_acc.comp: the blur's bindings, then the sum, the TSM term (without TSM
            // the input, which the shader then does not read) and the transmission table.
            let term = pc.image(share.term.unwrap_or(src.image)).view;
            let descriptors = [
                descriptors[0],
                descriptors[1],
                descriptors[2],
                descriptors[3],
                Descriptor::Storage(pc.image(share.acc).view),
                Descriptor::Sampled(term, f.nearest),
                Descriptor::Sampled(f.textures.transmission.view, f.linear),
            ];
            let push = BlurAccumulatePush {
                blur: push,
                gaussian: share.push.gaussian,
                pad: [0; 2],
                weight: share.push.weight,
            };
            let bytes = Some(push.as_bytes());
            let pipeline = pipelines.get(kernels);
            harness::record_compute(pc, pipeline, &descriptors, bytes, (w, h), 8);
            return;
        }
        let bytes = Some(push.as_bytes());
        match taps {
            Taps::Tiled => {
                // One workgroup per BLUR_TILE texels along the direction (x), one line each (y).
                let (along, lines) = if push.direction[1] > 0.0 {
                    (h, w)
                } else {
                    (w, h)
                };
                let groups = (along.div_ceil(si::BLUR_TILE), lines);
                let pipeline = f.pipelines.blur_tiled.get(kernels);
                harness::record_compute_groups(pc, pipeline, &descriptors, bytes, groups);
            }
            Taps::Sampled(pipelines) => {
                let pipeline = pipelines.get(kernels);
                harness::record_compute(pc, pipeline, &descriptors, bytes, (w, h), 8);
            }
        }
    });
}

/// A pair of new `w` x `h` images named `{image}` and `{stretch}`.
fn new_pair(rg: &mut RenderGraph<'_>, (w, h): (u32, u32), image: String, stretch: String) -> Pair {
    Pair {
        image: rg.create_image(ImageInfo::new(image, w, h, RGBA16F)),
        stretch: rg.create_image(ImageInfo::new(stretch, w, h, RGBA16F)),
    }
}

/// One separable step per Gaussian after the first, each a U pass then a V pass through
/// transients; a step that halves the resolution ([`texture_sizes`]) halves U in its U pass and
/// V in its V pass.
///
/// With `acc`, each texture i's share of the final pass's sum is added into it
/// ([`super::accumulate`]): with `f.fold_accumulate` (and the untiled passes) by the next step's
/// U pass wherever that pass's output grid is the sum's (texture i and step i + 1's output both
/// n x n: `blur_chain_acc.comp`), else by a pass `accumulate{i}` of its own right after texture i
/// is declared (always for the last texture, which no U pass reads).
///
/// With `s.lean` and TSM off ([`declare_lean`]) the steps blur the irradiance alone; with
/// `s.lean` and TSM on they run `blur_chain_lean.comp` (the stretch and thickness from three of
/// the seven taps), neither folded nor tiled.
pub(crate) fn declare<'r>(
    rg: &mut RenderGraph<'r>,
    f: FrameInputs<'r>,
    s: &Settings<'_>,
    irradiance: Handle<GraphImage>,
    stretch: Handle<GraphImage>,
    mut acc: Option<&mut Accumulator<'_, 'r>>,
) -> BlurChain {
    if runs_lean(s) {
        return declare_lean(rg, f, s, irradiance, stretch, acc);
    }
    let sizes = texture_sizes(s);
    let first_kernels = first_step_kernels(s, &sizes);
    let steps = s.gaussians.len().saturating_sub(1);
    // Texture i's share goes into step i + 1's U pass (output sizes[i + 1] x sizes[i]).
    let can_fold = acc.as_ref().is_some_and(|a| a.pipelines.folded.is_some()) && !s.lean;
    // The chapter's passes, or with `lean` (TSM on here) the sparse ones, neither folded nor tiled.
    let taps = match (s.lean, f.tiled_blur) {
        (true, _) => Taps::Sampled(f.pipelines.blur_sparse),
        (false, true) => Taps::Tiled,
        (false, false) => Taps::Sampled(f.pipelines.blur),
    };
    let folded = |i: usize| {
        f.fold_accumulate
            && can_fold
            && !f.tiled_blur
            && i < steps
            && sizes[i] == s.n
            && sizes[i + 1] == s.n
    };
    let made =
        |rg: &mut RenderGraph<'r>, acc: &mut Option<&mut Accumulator<'_, 'r>>, i: usize, b, st| {
            if let Some(acc) = acc.as_mut() {
                if !(folded(i) && acc.foldable_first(st)) {
                    acc.add(rg, f, i, b, st, sizes[i] == s.n);
                }
            }
        };
    let coverage = if s.seams { si::BLUR_COVERAGE } else { 0 };
    let use_stretch = if s.stretch { si::BLUR_USE_STRETCH } else { 0 };
    let sigma = |i: usize| (s.gaussians[i + 1].0 - s.gaussians[i].0).max(0.0).sqrt();

    let mut last = Pair {
        image: irradiance,
        stretch,
    };
    let mut chain = BlurChain {
        textures: vec![irradiance],
        stretch: vec![stretch],
        stretch_blurred: true,
    };
    made(rg, &mut acc, 0, irradiance, stretch);
    for i in 0..steps {
        let (kernels, dense) = step_kernels(i, first_kernels);
        let k = i + 1;
        let (n_in, n_out) = (sizes[i], sizes[k]);
        // The mean density in the input's texels along the pass's direction: n_in for both (the
        // U pass reads n_in x n_in, the V pass its n_out x n_in output).
        let push = |d| {
            let push = BlurPush {
                direction: axis(d),
                sigma_mm: sigma(i),
                texels_per_mm: s.mean_texels_per_mm * n_in as f32 / s.n as f32,
                flags: use_stretch | coverage | dense,
            };
            (push, kernels)
        };
        let (tmp_size, out_size) = ((n_out, n_in), (n_out, n_out));
        let mut tmp = new_pair(
            rg,
            tmp_size,
            format!("blur{k}_tmp"),
            format!("stretch{k}_tmp"),
        );
        let mut out = new_pair(rg, out_size, format!("blur{k}"), format!("stretch{k}"));
        let fold = match acc.as_deref_mut() {
            Some(a) if folded(i) && a.foldable_first(last.stretch) => Some((a, i)),
            _ => None,
        };
        let u_name = format!("blur{k}_u");
        blur_pass(rg, f, tmp_size, u_name, last, &mut tmp, push(0), fold, taps);
        let v_name = format!("blur{k}_v");
        blur_pass(rg, f, out_size, v_name, tmp, &mut out, push(1), None, taps);
        chain.textures.push(out.image);
        chain.stretch.push(out.stretch);
        made(rg, &mut acc, k, out.image, out.stretch);
        last = out;
    }
    chain
}

/// The lean chain (`[render] lean_chain` with TSM off, issue 12): each step's U and V passes
/// blur the irradiance alone (`blur.comp`: one sampler fetch a tap instead of two, one image
/// written instead of two), their taps spaced by the rendered stretch map at the output texel
/// instead of by the stretch blurred as far as the step's input, which the chapter keeps. The
/// stretch changes little within a Gaussian's footprint, so the spacing barely moves:
/// `tests/render_lean_chain.rs` measures the lit head within 0.07 % RMS of the chapter's chain.
/// Each pass reads the rendered map in texels per mm of the full grid, so its sigma is given in
/// mm times its input's side over n (the same sigma in input texels). Not folded into the
/// accumulation nor tiled (`f.fold_accumulate` and `f.tiled_blur` do not apply).
///
/// With TSM the chain must blur the thickness per Gaussian (ch. 14.5.1), and [`declare`] runs
/// the chapter's steps on `blur_chain_lean.comp` instead, which reads the stretch-and-thickness
/// texture at three of its seven taps. A thickness chain of its own beside this one cost as much
/// as the irradiance's (1.18x the frame on lavapipe), and kept at n/2 and n/4 for the two widest
/// Gaussians it moved the head's diffuse 0.9 % RMS through the ear (BENCHMARKS.md, "Issue 12,
/// 2026-12-25 afternoon").
fn declare_lean<'r>(
    rg: &mut RenderGraph<'r>,
    f: FrameInputs<'r>,
    s: &Settings<'_>,
    irradiance: Handle<GraphImage>,
    stretch: Handle<GraphImage>,
    mut acc: Option<&mut Accumulator<'_, 'r>>,
) -> BlurChain {
    let sizes = texture_sizes(s);
    let first_kernels = first_step_kernels(s, &sizes);
    let coverage = if s.seams { si::BLUR_COVERAGE } else { 0 };
    let use_stretch = if s.stretch { si::BLUR_USE_STRETCH } else { 0 };
    let sigma = |i: usize| (s.gaussians[i + 1].0 - s.gaussians[i].0).max(0.0).sqrt();
    let mut add_share = |rg: &mut RenderGraph<'r>, i: usize, b| {
        if let Some(acc) = acc.as_mut() {
            acc.add(rg, f, i, b, stretch, sizes[i] == s.n);
        }
    };

    let mut chain = BlurChain {
        textures: vec![irradiance],
        stretch: vec![stretch],
        stretch_blurred: false,
    };
    add_share(rg, 0, irradiance);
    for i in 0..s.gaussians.len().saturating_sub(1) {
        let (k, n_in, n_out) = (i + 1, sizes[i], sizes[i + 1]);
        let (kernels, dense) = step_kernels(i, first_kernels);
        let push = |d| BlurPush {
            direction: axis(d),
            sigma_mm: sigma(i) * n_in as f32 / s.n as f32,
            texels_per_mm: s.mean_texels_per_mm,
            flags: use_stretch | coverage | dense,
        };
        // U into `blur{k}_tmp` (n_out x n_in), then V into `blur{k}` (n_out x n_out).
        let mut out = chain.textures[i];
        for (d, (suffix, h)) in [("_tmp", n_in), ("", n_out)].into_iter().enumerate() {
            let info = ImageInfo::new(format!("blur{k}{suffix}"), n_out, h, RGBA16F);
            let dst = (rg.create_image(info), (n_out, h));
            let name = format!("blur{k}_{}", ["u", "v"][d]);
            out = lean_pass(rg, f, name, (out, stretch), dst, push(d), kernels);
        }
        chain.textures.push(out);
        chain.stretch.push(stretch);
        add_share(rg, k, out);
    }
    chain
}

/// One pass of the lean chain (`blur.comp`): `src` blurred into `dst` along the push's
/// direction, its taps spaced by the rendered stretch map `spacing`; returns `dst`'s new version.
fn lean_pass<'r>(
    rg: &mut RenderGraph<'r>,
    f: FrameInputs<'r>,
    name: String,
    (src, spacing): (Handle<GraphImage>, Handle<GraphImage>),
    (mut dst, size): (Handle<GraphImage>, (u32, u32)),
    push: BlurPush,
    kernels: BlurKernels,
) -> Handle<GraphImage> {
    let mut pass = rg.add_pass(name);
    pass.read(&src, ImageRead::SampledCompute)
        .read(&spacing, ImageRead::SampledCompute)
        .write(&mut dst, ImageWrite::StorageCompute);
    let out = dst;
    pass.record(move |pc| {
        let descriptors = [
            Descriptor::Sampled(pc.image(src).view, f.linear),
            Descriptor::Sampled(pc.image(spacing).view, f.linear),
            Descriptor::Storage(pc.image(out).view),
        ];
        let pipeline = f.pipelines.blur_lean.get(kernels);
        harness::record_compute(pc, pipeline, &descriptors, Some(push.as_bytes()), size, 8);
    });
    dst
}

#[cfg(test)]
mod tests {
    use super::*;

    /// d'Eon's six Gaussians (variances mm², GPU Gems 3 table 14-1); the weights do not matter here.
    const DEON: [(f32, [f32; 3]); 6] = [
        (0.0064, [0.0; 3]),
        (0.0484, [0.0; 3]),
        (0.187, [0.0; 3]),
        (0.567, [0.0; 3]),
        (1.99, [0.0; 3]),
        (7.41, [0.0; 3]),
    ];

    fn settings(n: u32, texels_per_mm: f32, reduced: bool) -> Settings<'static> {
        Settings {
            n,
            gaussians: &DEON,
            stretch: true,
            seams: true,
            mean_texels_per_mm: texels_per_mm,
            max_texels_per_mm: 2.0 * texels_per_mm,
            reduced,
            lean: false,
            tsm: true,
        }
    }

    #[test]
    fn full_resolution_unless_reduced() {
        assert_eq!(texture_sizes(&settings(1024, 4.0, false)), [1024; 6]);
    }

    /// At 4 texels/mm the whole blurs sqrt(v_i - v_0) are 0.20, 0.42, 0.75, 1.41 and 2.72 mm: 0.41,
    /// 0.85, 1.50 (just under 1.5) and 2.82 texels of a half-size texture for i = 1..4, so i = 4
    /// halves (its step sqrt(1.42) mm = 4.8 texels); then i = 5, 2.72 mm at 2 texels/mm over 2 =
    /// 2.72 texels of a quarter-size texture (step 2.33 mm = 4.7 input texels), halves again.
    #[test]
    fn the_two_widest_gaussians_halve_at_four_texels_per_mm() {
        assert_eq!(
            texture_sizes(&settings(1024, 4.0, true)),
            [1024, 1024, 1024, 1024, 512, 256]
        );
    }

    /// At 2 texels/mm only the widest halves (2.72 mm x 2 / 2 = 2.72 texels at half size; the
    /// fourth has 1.41); at 16 texels/mm the first already halves (0.20 mm x 16 / 2 = 1.64 texels)
    /// and the second halves again (0.42 mm x 8 / 2 = 1.70), the most it may (MAX_REDUCTION).
    #[test]
    fn halvings_follow_the_texel_density() {
        let sizes = |tpm| texture_sizes(&settings(1024, tpm, true));
        assert_eq!(sizes(2.0), [1024, 1024, 1024, 1024, 1024, 512]);
        assert_eq!(sizes(16.0), [1024, 512, 256, 256, 256, 256]);
    }

    /// d'Eon's first step, sqrt(0.0484 - 0.0064) = 0.205 mm, at most 2 x 4 texels/mm: 1.64 texels,
    /// dense kernels possible; at most 2 x 2: 0.82 texels, only fine ones; where the step halves
    /// (16 texels/mm with reduced_blur), the seven taps whatever its width; the wide dense kernel
    /// only past 24 / 3.5 = 6.86 texels.
    #[test]
    fn the_first_steps_kernels_follow_the_largest_texel_density() {
        let kernels = |tpm, reduced| {
            let s = settings(1024, tpm, reduced);
            first_step_kernels(&s, &texture_sizes(&s))
        };
        assert_eq!(kernels(4.0, false), BlurKernels::Dense);
        assert_eq!(kernels(2.0, false), BlurKernels::Fixed);
        assert_eq!(kernels(16.0, true), BlurKernels::Fixed);
        // At most 2 x 17: 0.205 mm x 34 = 6.97 texels, 3.5 sigma = 24.4 > 24 taps: the wide one.
        assert_eq!(kernels(17.0, false), BlurKernels::All);
        assert_eq!(kernels(16.0, false), BlurKernels::Dense);
        let off = Settings {
            stretch: false,
            ..settings(1024, 4.0, false)
        };
        let kernels = first_step_kernels(&off, &texture_sizes(&off));
        assert_eq!(kernels, BlurKernels::Fixed, "the mean: 0.82 texels");
    }

    /// An odd side cannot halve exactly (each output texel would not sit between two input
    /// texels), nor a side that would fall below 16 texels.
    #[test]
    fn only_even_sides_of_at_least_32_halve() {
        assert_eq!(
            texture_sizes(&settings(1002, 4.0, true)),
            [1002, 1002, 1002, 1002, 501, 501]
        );
        assert_eq!(texture_sizes(&settings(24, 64.0, true)), [24; 6]);
    }
}
