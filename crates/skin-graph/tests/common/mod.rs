//! Helpers shared by skin-graph's device tests.
#![allow(dead_code)]

use skin_graph::{vk, Handle, Image, PassContext};
use skin_vk::{
    ComputePipelineDesc, Context, DescriptorBinding, DescriptorKind, Pipeline, Sampler, SamplerDesc,
};

/// Load a SPIR-V file from `tests/data/` (generated from the GLSL next to it; see its README).
pub fn spirv(name: &str) -> Vec<u32> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name);
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(bytes.len() % 4, 0, "{name} is not whole words");
    bytes
        .chunks_exact(4)
        .map(|w| u32::from_le_bytes([w[0], w[1], w[2], w[3]]))
        .collect()
}

/// The whole colour aspect of a one-mip image.
pub fn color_range() -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        base_mip_level: 0,
        level_count: 1,
        base_array_layer: 0,
        layer_count: 1,
    }
}

/// A nearest, clamp-to-edge sampler (the test shaders use `texelFetch`).
pub fn nearest_sampler(ctx: &Context) -> Sampler {
    ctx.create_sampler(&SamplerDesc {
        name: "nearest".into(),
        filter: vk::Filter::NEAREST,
        address_mode: vk::SamplerAddressMode::CLAMP_TO_EDGE,
        compare: None,
    })
    .unwrap()
}

/// Copy all of `src` (colour, mip 0) to `dst` of the same size, in the TRANSFER_SRC / DST
/// layouts their declared uses put them in.
pub fn copy_color(pc: &PassContext<'_>, src: Handle<Image>, dst: Handle<Image>) {
    let layers = vk::ImageSubresourceLayers {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        mip_level: 0,
        base_array_layer: 0,
        layer_count: 1,
    };
    let e = pc.image(src).extent();
    let region = vk::ImageCopy {
        src_subresource: layers,
        src_offset: vk::Offset3D::default(),
        dst_subresource: layers,
        dst_offset: vk::Offset3D::default(),
        extent: vk::Extent3D {
            width: e.width,
            height: e.height,
            depth: 1,
        },
    };
    // SAFETY: recording outside a render pass; the graph put `src` in TRANSFER_SRC_OPTIMAL and
    // `dst` in TRANSFER_DST_OPTIMAL (their declared uses); both have `src`'s size and format.
    unsafe {
        pc.ctx.device().cmd_copy_image(
            pc.cmd,
            pc.image(src).raw,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            pc.image(dst).raw,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            &[region],
        )
    };
}

/// The compute variant of the 3-tap blur (`blur.comp`: sampled source, storage target).
pub fn blur_compute_pipeline(ctx: &Context) -> Pipeline {
    let cs = spirv("blur.comp.spv");
    ctx.create_compute_pipeline(&ComputePipelineDesc {
        name: "blur.comp",
        spirv: &cs,
        bindings: &[
            DescriptorBinding {
                binding: 0,
                kind: DescriptorKind::SampledImage,
                count: 1,
                stages: vk::ShaderStageFlags::COMPUTE,
            },
            DescriptorBinding {
                binding: 1,
                kind: DescriptorKind::StorageImage,
                count: 1,
                stages: vk::ShaderStageFlags::COMPUTE,
            },
        ],
        push_constant_bytes: 8,
        specialization: &[],
    })
    .unwrap()
}

/// Dispatch `blur.comp` from `src` (sampled) into `dst` (storage) along `dir` ((0, 0): a copy).
pub fn blur_compute(
    pc: &mut PassContext<'_>,
    pipe: &Pipeline,
    sampler: &Sampler,
    src: Handle<Image>,
    dst: Handle<Image>,
    dir: (i32, i32),
) {
    let src_info = [vk::DescriptorImageInfo::default()
        .sampler(sampler.raw)
        .image_view(pc.image(src).view)
        .image_layout(pc.layout(src))];
    let dst_info = [vk::DescriptorImageInfo::default()
        .image_view(pc.image(dst).view)
        .image_layout(pc.layout(dst))];
    let writes = [
        vk::WriteDescriptorSet::default()
            .dst_binding(0)
            .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
            .image_info(&src_info),
        vk::WriteDescriptorSet::default()
            .dst_binding(1)
            .descriptor_type(vk::DescriptorType::STORAGE_IMAGE)
            .image_info(&dst_info),
    ];
    bind(pc, pipe, &writes);
    let e = pc.image(dst).extent();
    let d = pc.ctx.device();
    // SAFETY: outside rendering, `pipe` bound with its descriptors; 8 push-constant bytes.
    unsafe {
        d.cmd_push_constants(
            pc.cmd,
            pipe.layout,
            pipe.push_constant_stages,
            0,
            &push_dir(dir),
        );
        d.cmd_dispatch(pc.cmd, e.width.div_ceil(8), e.height.div_ceil(8), 1);
    }
}

/// Bind `pipe` and push `writes` into its descriptor set 0.
pub fn bind(pc: &PassContext<'_>, pipe: &Pipeline, writes: &[vk::WriteDescriptorSet<'_>]) {
    // SAFETY: `pc.cmd` is recording; the pipeline is live and its set 0 is a push-descriptor
    // set matching `writes` (the caller's contract), whose resources are in the layouts of
    // the pass's declared uses.
    unsafe {
        pc.ctx
            .device()
            .cmd_bind_pipeline(pc.cmd, pipe.bind_point, pipe.raw);
        pc.ctx.push_descriptor().cmd_push_descriptor_set(
            pc.cmd,
            pipe.bind_point,
            pipe.layout,
            0,
            writes,
        );
    }
}

/// The blur shaders' push constants: `ivec2 dir`.
pub fn push_dir(dir: (i32, i32)) -> [u8; 8] {
    let mut b = [0u8; 8];
    b[..4].copy_from_slice(&dir.0.to_le_bytes());
    b[4..].copy_from_slice(&dir.1.to_le_bytes());
    b
}
