//! `dilate` (seams on): fills the texels outside every UV island with the mean of the covered
//! texels in a 5x5 window, keeping their coverage at 0 (`dilate.comp`), so that bilinear lookups
//! at island borders do not fetch black and the coverage-aware blurs see no dark rim
//! (REFERENCE.md s. 3, "Seams"). The lights' shadow visibility is filled the same way in the
//! same pass, over the texels the irradiance covers, for the final pass's bilinear lookup: in
//! place (covered texels are only read, empty ones only written), so it costs no second image.

use skin_graph::{Handle, Image as GraphImage, ImageInfo, ImageRead, ImageWrite, RenderGraph};
use skin_shaders::interface as si;
use skin_vk::{Context, Pipeline};

use super::{FrameInputs, RGBA16F};
use crate::harness::{self, Descriptor, HarnessError};

pub(crate) fn pipeline(ctx: &Context) -> Result<Pipeline, HarnessError> {
    harness::compute_pipeline(ctx, &si::DILATE)
}

/// The `dilate` pass over the `n`² `irradiance` (into a new image) and the shadow `visibility`
/// (in place); returns the dilated irradiance and the visibility's new version.
pub(crate) fn declare<'r>(
    rg: &mut RenderGraph<'r>,
    f: FrameInputs<'r>,
    n: u32,
    irradiance: Handle<GraphImage>,
    mut visibility: Handle<GraphImage>,
) -> (Handle<GraphImage>, Handle<GraphImage>) {
    let mut dilated = rg.create_image(ImageInfo::new("irradiance_dilated", n, n, RGBA16F));
    let mut pass = rg.add_pass("dilate");
    pass.read(&irradiance, ImageRead::SampledCompute)
        .write(&mut dilated, ImageWrite::StorageCompute)
        .write(&mut visibility, ImageWrite::StorageReadWriteCompute);
    pass.record(move |pc| {
        let pipeline = f.pipelines.dilate;
        let (src, dst) = (pc.image(irradiance).view, pc.image(dilated).view);
        let descriptors = [
            Descriptor::Sampled(src, f.nearest),
            Descriptor::Storage(dst),
            Descriptor::Storage(pc.image(visibility).view),
        ];
        harness::record_compute(pc, pipeline, &descriptors, None, (n, n), 8);
    });
    (dilated, visibility)
}
