//! `accumulate{i}` (issue 12): the final pass's diffuse sum built in texture space while the blur
//! chain runs (`accumulate.comp`). Right after chain texture i is made, one pass adds Gaussian i's
//! share of what the final pass would sum at each texel q of an n x n RGBA32F image `accumulated`:
//!
//! acc(q) += w_i B_i(q) + [tsm] T_i(S_i(q).z) fade_i(q) term.w(q) B_i(term.yz(q))
//!
//! (the weighted sum of ch. 14.4.4 and the translucent shadow maps' light of ch. 14.5, as
//! `final.frag`'s `chain_sum` has them). So texture i and its stretch-and-thickness texture die as
//! soon as the next step's U pass has read them, and the graph's aliasing reuses their memory; the
//! final pass samples `accumulated` alone. The first pass also stores in `accumulated.a` the
//! distance from q to its light-facing (u, v), which the fade of every later Gaussian needs, so the
//! rendered stretch map dies after the first step too.
//!
//! Folded (off by default, slower on lavapipe; `Renderer::set_fold_accumulate`): step i + 1's U pass already reads
//! texture i and its stretch around every texel, so where that pass's output grid is the sum's
//! (texture i and the step's output both n x n: full resolution, not halving; the untiled passes)
//! it adds Gaussian i's share at its own texel too (`blur_chain_acc.comp`, [`Accumulator::begin`]
//! and [`Accumulator::declare`] on the blur pass) instead of a pass `accumulate{i}` of its own.
//! Both run the same code (`include/accumulate.glsl`) on the same inputs in the same order, so
//! the sums are the same (`tests/render_accumulate.rs`: bit for bit on lavapipe). The last
//! texture (no U pass reads it), a texture whose next step halves (`[render] reduced_blur`) and
//! the tiled blur (`Renderer::set_tiled_blur`, not folded) keep the pass.
//!
//! What moves against summing in the final pass: the final pass interpolates the finished sum
//! bilinearly instead of each factor (the same for the weighted sum, which is linear in the
//! textures; for the TSM light a product of factors, which differ only where they change within a
//! texel), and the sum's rounding (`tests/render_accumulate.rs` measures it). The image is RGBA32F:
//! in RGBA16F, rounded once per pass, the head scan's frame moved 0.046 % RMS (RGBA32F: 0.0054 %)
//! and the plate's lit edge of `tests/render_screen.rs` came out 0.2 % darker, outside that test's
//! bound; RGBA32F costs 8 MiB more at the paper's row (16 MiB for the image instead of 8).

use skin_graph::{
    Handle, Image as GraphImage, ImageInfo, ImageRead, ImageWrite, PassDecl, RenderGraph,
};
use skin_shaders::interface::{self as si, AccumulatePush, AccumulateVariant, Pod};
use skin_vk::{Context, Pipeline};

use super::blur_chain::{self, BlurPipelines, BLUR_KERNELS};
use super::{FrameInputs, RGBA32F};
use crate::harness::{self, Descriptor, HarnessError};

/// `accumulate.comp`'s pipeline for one share `variant`.
fn pipeline(ctx: &Context, variant: AccumulateVariant) -> Result<Pipeline, HarnessError> {
    harness::specialized_compute_pipeline(ctx, &si::ACCUMULATE, &variant.constants())
}

/// What selects a frame's accumulation pipelines: the TSM setting and whether shares are folded
/// into the blur chain's U passes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct AccumulateKey {
    pub tsm: bool,
    pub folded: bool,
}

/// The accumulation's pipelines for one [`AccumulateKey`]: `accumulate.comp` for every share
/// (first or not, chain texture at full resolution or not) and, when folded,
/// `blur_chain_acc.comp` for the first share and the others (each with the blur's three
/// [`BlurPipelines`]; a folded share's chain texture is always at full resolution).
pub(crate) struct AccumulatePipelines {
    pub key: AccumulateKey,
    /// Index 2 init + full.
    passes: [Pipeline; 4],
    /// Index init.
    pub folded: Option<[BlurPipelines; 2]>,
}

impl AccumulatePipelines {
    /// Builds every pipeline of `key`; on failure destroys those already built.
    pub fn new(ctx: &Context, key: AccumulateKey) -> Result<AccumulatePipelines, HarnessError> {
        let variant = |init, full| AccumulateVariant {
            init,
            full,
            tsm: key.tsm,
        };
        let mut made = Vec::new();
        let mut build = || -> Result<(), HarnessError> {
            for i in 0..4 {
                made.push(pipeline(ctx, variant(i & 2 != 0, i & 1 != 0))?);
            }
            if key.folded {
                for init in [false, true] {
                    for kernels in BLUR_KERNELS {
                        let v = variant(init, true);
                        made.push(blur_chain::accumulate_pipeline(ctx, v, kernels)?);
                    }
                }
            }
            Ok(())
        };
        if let Err(e) = build() {
            for p in made {
                ctx.destroy_pipeline(p);
            }
            return Err(e);
        }
        let mut made = made.into_iter();
        let mut next = || made.next().expect("built above");
        let passes = [next(), next(), next(), next()];
        let folded = key
            .folded
            .then(|| [false, true].map(|_| BlurPipelines::from_built(&mut next)));
        Ok(AccumulatePipelines {
            key,
            passes,
            folded,
        })
    }

    /// `accumulate.comp`'s pipeline for a share (the key's TSM setting).
    pub fn pass(&self, init: bool, full: bool) -> &Pipeline {
        &self.passes[2 * usize::from(init) + usize::from(full)]
    }

    pub fn destroy(self, ctx: &Context) {
        for p in self.passes {
            ctx.destroy_pipeline(p);
        }
        for b in self.folded.into_iter().flatten() {
            b.destroy(ctx);
        }
    }
}

/// The accumulation of one frame: what every `accumulate{i}` pass reads besides its chain texture.
pub(crate) struct Accumulator<'a, 'r> {
    /// The frame's pipelines for it; their key says whether TSM is on (the light through thin
    /// regions added).
    pub pipelines: &'r AccumulatePipelines,
    /// Texels per side of the accumulation image (the irradiance's).
    pub n: u32,
    /// `(variance mm², weights)` of each Gaussian, as the final pass would weigh them.
    pub gaussians: &'a [(f32, [f32; 3])],
    /// The rendered stretch map (texels per mm), read by the first pass for the distance.
    pub stretch0: Handle<GraphImage>,
    /// The irradiance pass's TSM term.
    pub tsm_term: Handle<GraphImage>,
    /// The sum so far (`None` before the first pass).
    pub accumulated: Option<Handle<GraphImage>>,
}

/// Gaussian i's share of one frame's sum, as a pass declares and records it.
#[derive(Clone, Copy)]
pub(crate) struct Share {
    /// The sum (after [`Accumulator::declare`], at the version this pass writes).
    pub acc: Handle<GraphImage>,
    /// The first share: it starts the sum (and its distances).
    pub init: bool,
    /// The TSM term (`None` without TSM).
    pub term: Option<Handle<GraphImage>>,
    pub push: AccumulatePush,
}

impl<'r> Accumulator<'_, 'r> {
    /// Translucent shadow maps on: each share adds the light through thin regions.
    fn tsm(&self) -> bool {
        self.pipelines.key.tsm
    }

    /// Gaussian i's share: the sum's image (created at the first share) and its push constants.
    pub fn begin(&mut self, rg: &mut RenderGraph<'_>, i: usize) -> Share {
        let init = self.accumulated.is_none();
        let n = self.n;
        let acc = match self.accumulated {
            Some(h) => h,
            None => rg.create_image(ImageInfo::new("accumulated", n, n, RGBA32F)),
        };
        let (variance, w) = self.gaussians[i];
        Share {
            acc,
            init,
            term: self.tsm().then_some(self.tsm_term),
            push: AccumulatePush {
                weight: [w[0], w[1], w[2], variance],
                gaussian: i as u32,
                pad: 0,
            },
        }
    }

    /// Declares on `pass` what the share reads and writes besides its chain texture and that
    /// texture's stretch (the TSM term; the sum), and keeps the sum's new version.
    pub fn declare(&mut self, pass: &mut PassDecl<'_>, share: &mut Share) {
        if let Some(h) = &share.term {
            pass.read(h, ImageRead::SampledCompute);
        }
        let write = if share.init {
            ImageWrite::StorageCompute
        } else {
            ImageWrite::StorageReadWriteCompute
        };
        pass.write(&mut share.acc, write);
        self.accumulated = Some(share.acc);
    }

    /// Whether a U pass reading chain texture i's `stretch` may carry the first share
    /// (`blur_chain_acc.comp` reads the rendered stretch as that pass's own stretch binding).
    pub fn foldable_first(&self, stretch: Handle<GraphImage>) -> bool {
        self.accumulated.is_some() || !self.tsm() || stretch == self.stretch0
    }

    /// The pass `accumulate{i}`: Gaussian i's share from chain texture `blurred` (`full`: at
    /// the sum's resolution; else read at each full-resolution texel's centre) and its
    /// stretch-and-thickness texture `stretch`.
    pub fn add(
        &mut self,
        rg: &mut RenderGraph<'r>,
        f: FrameInputs<'r>,
        i: usize,
        blurred: Handle<GraphImage>,
        stretch: Handle<GraphImage>,
        full: bool,
    ) {
        let n = self.n;
        let mut share = self.begin(rg, i);
        // What the shader does not read is bound to an image the pass reads anyway (every binding
        // must hold a valid descriptor), so that the pass keeps nothing else alive.
        let stretch0 = (share.init && self.tsm()).then_some(self.stretch0);

        let mut pass = rg.add_pass(format!("accumulate{i}"));
        pass.read(&blurred, ImageRead::SampledCompute)
            .read(&stretch, ImageRead::SampledCompute);
        if let Some(h) = &stretch0 {
            pass.read(h, ImageRead::SampledCompute);
        }
        self.declare(&mut pass, &mut share);
        let (acc, term, push) = (share.acc, share.term, share.push);
        let pipeline = self.pipelines.pass(share.init, full);
        pass.record(move |pc| {
            let view = |h: Option<Handle<GraphImage>>, or: Handle<GraphImage>| {
                pc.image(h.unwrap_or(or)).view
            };
            let descriptors = [
                Descriptor::Sampled(pc.image(blurred).view, f.linear),
                Descriptor::Sampled(pc.image(stretch).view, f.linear),
                Descriptor::Storage(pc.image(acc).view),
                Descriptor::Sampled(view(stretch0, stretch), f.nearest),
                Descriptor::Sampled(view(term, blurred), f.nearest),
                Descriptor::Sampled(f.textures.transmission.view, f.linear),
            ];
            let push = Some(push.as_bytes());
            harness::record_compute(pc, pipeline, &descriptors, push, (n, n), 8);
        });
    }
}
