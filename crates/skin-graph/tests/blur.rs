//! A separable U/V blur chain over two ping-ponged transients, alternating fragment and compute
//! passes, on the device under synchronization validation; compared exactly with a CPU
//! reference (3-tap [1/4, 1/2, 1/4] on small integers: every intermediate is a dyadic rational
//! exact in f32).

mod common;

use skin_graph::*;
use skin_vk::testing::test_context;
use skin_vk::{
    DescriptorBinding, DescriptorKind, GraphicsPipelineDesc, ImageDesc, Pipeline, Sampler,
};

const W: u32 = 40; // not a multiple of the 8x8 work group
const H: u32 = 24;
const RGBA32F: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

/// CPU reference of blur.frag / blur.comp.
fn blur(img: &[[f32; 4]], dir: (i32, i32)) -> Vec<[f32; 4]> {
    let at = |x: i32, y: i32| {
        img[(y.clamp(0, H as i32 - 1) * W as i32 + x.clamp(0, W as i32 - 1)) as usize]
    };
    let mut out = vec![[0.0; 4]; img.len()];
    for y in 0..H as i32 {
        for x in 0..W as i32 {
            let (a, b, c) = (at(x - dir.0, y - dir.1), at(x, y), at(x + dir.0, y + dir.1));
            for k in 0..4 {
                out[(y * W as i32 + x) as usize][k] = 0.25 * a[k] + 0.5 * b[k] + 0.25 * c[k];
            }
        }
    }
    out
}

fn frag_blur(
    pc: &mut PassContext<'_>,
    pipe: &Pipeline,
    sampler: &Sampler,
    src: Handle<Image>,
    dir: (i32, i32),
) {
    pc.begin_rendering();
    let info = [vk::DescriptorImageInfo::default()
        .sampler(sampler.raw)
        .image_view(pc.image(src).view)
        .image_layout(pc.layout(src))];
    let writes = [vk::WriteDescriptorSet::default()
        .dst_binding(0)
        .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
        .image_info(&info)];
    common::bind(pc, pipe, &writes);
    let d = pc.ctx.device();
    // SAFETY: inside the pass's dynamic rendering with `pipe` bound; 8 push-constant bytes.
    unsafe {
        d.cmd_push_constants(
            pc.cmd,
            pipe.layout,
            pipe.push_constant_stages,
            0,
            &common::push_dir(dir),
        );
        d.cmd_draw(pc.cmd, 3, 1, 0, 0);
    }
    pc.end_rendering();
}

#[test]
fn ping_pong_blur_fragment_and_compute_matches_cpu() {
    let ctx = test_context("graph_blur_chain");
    let input: Vec<[f32; 4]> = (0..H)
        .flat_map(|y| (0..W).map(move |x| [x as f32, y as f32, ((x * y) % 7) as f32, 1.0]))
        .collect();
    let bytes: Vec<u8> = input
        .iter()
        .flatten()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let input_img = ctx
        .upload_image(
            &ImageDesc::new(
                "input",
                W,
                H,
                RGBA32F,
                vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
            ),
            &bytes,
        )
        .unwrap();
    let readback = |name: &str| {
        ctx.create_image(&ImageDesc::new(
            name,
            W,
            H,
            RGBA32F,
            vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::TRANSFER_SRC,
        ))
        .unwrap()
    };
    let out_img = readback("out");
    let side_img = readback("side_out");
    let sampler = common::nearest_sampler(&ctx);
    let (vs, fs) = (
        common::spirv("fullscreen.vert.spv"),
        common::spirv("blur.frag.spv"),
    );
    let frag = ctx
        .create_graphics_pipeline(&GraphicsPipelineDesc {
            name: "blur.frag",
            vertex_spirv: &vs,
            fragment_spirv: &fs,
            bindings: &[DescriptorBinding {
                binding: 0,
                kind: DescriptorKind::SampledImage,
                count: 1,
                stages: vk::ShaderStageFlags::FRAGMENT,
            }],
            push_constant_bytes: 8,
            vertex_stride: 0,
            vertex_attributes: &[],
            color_formats: &[RGBA32F],
            depth_format: None,
            cull: vk::CullModeFlags::NONE,
            depth_test: false,
            depth_write: false,
            blend_additive: false,
            conservative_raster: false,
            specialization: &[],
        })
        .unwrap();
    let comp = common::blur_compute_pipeline(&ctx);
    let mut pool = TransientPool::new();

    let (fp, cp, s) = (&frag, &comp, &sampler);
    let mut rg = RenderGraph::new();
    let src = rg.import_image(&input_img, ImageState::SHADER_READ);
    let mut ping = rg.create_image(ImageInfo::new("ping", W, H, RGBA32F));
    let mut pong = rg.create_image(ImageInfo::new("pong", W, H, RGBA32F));
    let mut side = rg.create_image(ImageInfo::new("side", W, H, RGBA32F));
    let mut out = rg.import_image(&out_img, ImageState::UNDEFINED);
    let mut side_out = rg.import_image(&side_img, ImageState::UNDEFINED);

    let mut p = rg.add_pass("u0_frag");
    p.read(&src, ImageRead::SampledFragment)
        .color_attachment(&mut ping, ColorLoad::DontCare);
    p.record(move |pc| frag_blur(pc, fp, s, src, (1, 0)));

    let mut p = rg.add_pass("v0_comp");
    p.read(&ping, ImageRead::SampledCompute)
        .write(&mut pong, ImageWrite::StorageCompute);
    let (a, b) = (ping, pong);
    p.record(move |pc| common::blur_compute(pc, cp, s, a, b, (0, 1)));

    // Fragment read of `ping` after a compute read in the same layout (dir 0: a plain copy).
    let mut p = rg.add_pass("side_frag");
    p.read(&ping, ImageRead::SampledFragment)
        .color_attachment(&mut side, ColorLoad::DontCare);
    let a = ping;
    p.record(move |pc| frag_blur(pc, fp, s, a, (0, 0)));

    let mut p = rg.add_pass("side_copy");
    p.read(&side, ImageRead::TransferSrc)
        .write(&mut side_out, ImageWrite::TransferDst);
    let (a, b) = (side, side_out);
    p.record(move |pc| common::copy_color(pc, a, b));

    let mut p = rg.add_pass("u1_comp");
    p.read(&pong, ImageRead::SampledCompute)
        .write(&mut ping, ImageWrite::StorageCompute);
    let (a, b) = (pong, ping);
    p.record(move |pc| common::blur_compute(pc, cp, s, a, b, (1, 0)));

    let mut p = rg.add_pass("v1_frag");
    p.read(&ping, ImageRead::SampledFragment)
        .color_attachment(&mut pong, ColorLoad::DontCare);
    let a = ping;
    p.record(move |pc| frag_blur(pc, fp, s, a, (0, 1)));

    let mut p = rg.add_pass("copy");
    p.read(&pong, ImageRead::TransferSrc)
        .write(&mut out, ImageWrite::TransferDst);
    let (a, b) = (pong, out);
    p.record(move |pc| common::copy_color(pc, a, b));

    rg.export_image(out, ImageState::TRANSFER_SRC);
    rg.export_image(side_out, ImageState::TRANSFER_SRC);
    let compiled = rg.compile().unwrap();
    let plan = compiled.plan();
    type S = vk::PipelineStageFlags2;
    type A = vk::AccessFlags2;
    let side_bar = plan
        .pass("side_frag")
        .unwrap()
        .barriers
        .image(ping)
        .unwrap();
    assert_eq!(
        (
            side_bar.src_stage,
            side_bar.src_access,
            side_bar.dst_stage,
            side_bar.old_layout,
            side_bar.new_layout
        ),
        (
            S::COMPUTE_SHADER,
            A::NONE,
            S::FRAGMENT_SHADER,
            vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL
        )
    );
    let war = plan.pass("u1_comp").unwrap().barriers.image(ping).unwrap();
    assert_eq!(
        (war.src_stage, war.src_access, war.new_layout),
        (
            S::COMPUTE_SHADER | S::FRAGMENT_SHADER,
            A::NONE,
            vk::ImageLayout::GENERAL
        )
    );
    assert_eq!(
        plan.image_usage(ping),
        vk::ImageUsageFlags::COLOR_ATTACHMENT
            | vk::ImageUsageFlags::SAMPLED
            | vk::ImageUsageFlags::STORAGE
    );

    ctx.submit_and_wait(|cmd| execute(compiled, &ctx, cmd, &mut pool, None))
        .unwrap()
        .unwrap();

    let want_side = blur(&input, (1, 0));
    let want_out = blur(&blur(&blur(&want_side, (0, 1)), (1, 0)), (0, 1));
    for (img, want, name) in [
        (&out_img, &want_out, "out"),
        (&side_img, &want_side, "side_out"),
    ] {
        let got = ctx
            .read_image_rgba_f32(img, ImageState::TRANSFER_SRC)
            .unwrap();
        for (i, (g, w)) in got.chunks(4).zip(want.iter()).enumerate() {
            assert_eq!(g, w, "{name} texel ({}, {})", i as u32 % W, i as u32 / W);
        }
    }
    // The chain is not trivial: the result differs from the input somewhere.
    assert_ne!(want_out, input);

    pool.destroy(&ctx);
    ctx.destroy_pipeline(frag);
    ctx.destroy_pipeline(comp);
    ctx.destroy_sampler(sampler);
    for img in [input_img, out_img, side_img] {
        ctx.destroy_image(img);
    }
    ctx.finish().unwrap();
}
