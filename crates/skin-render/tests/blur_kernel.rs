//! `blur.comp`'s kernels against their own definition: a pass of standard deviation sigma adds
//! exactly sigma^2 of variance (GPU Gems 3 ch. 14.4.3: variances add along the chain, so any error
//! here shifts every later Gaussian). Measured on the GPU (lavapipe, sync validation): a line
//! impulse is blurred along U, and the variance of the result, sum x^2 v(x) / sum v(x), is
//! compared with sigma^2.
//!
//! Below a texel, every bilinearly filtered tap adds f (1 - f) texel^2 of spread. Before the fix,
//! seven taps at 0.29-texel offsets (sigma 0.3 texels) came out at 2.45 sigma^2 (issue 13 item
//! 17). The kernels now place their taps at whole-texel offsets where sigma is small, and they
//! count the bilinear spread where the taps are spaced. So every path must give sigma^2 up to f16
//! rounding, on the chain's fixed-length pipeline as on the general one.

use half::f16;
use skin_graph::{ImageRead, ImageState, ImageWrite, RenderGraph, TransientPool};
use skin_render::harness::{self, Descriptor, TrackedImage};
use skin_shaders::interface::{self as si, BlurPush};
use skin_vk::{testing::test_context, vk, Context, ImageDesc};

const W: u32 = 96;
const H: u32 = 8;
const LINE: u32 = 48;

/// Blurs a one-texel-wide vertical line at x = LINE along U with `sigma` texels and `flags`;
/// returns (weight sum, variance in texel^2) of the response along row 4. `specialization`:
/// the pipeline's constants (`[]`, or a [`si::BlurKernels`]'s).
fn line_response(ctx: &Context, sigma: f32, flags: u32, specialization: &[u32]) -> (f64, f64) {
    let pipeline = harness::specialized_compute_pipeline(ctx, &si::BLUR, specialization)
        .expect("blur pipeline");
    let sampler = harness::linear_clamp_sampler(ctx, "linear").expect("sampler");
    let texels: Vec<u8> = (0..H)
        .flat_map(|_| 0..W)
        .flat_map(|x| {
            let v = if x == LINE { 1.0f32 } else { 0.0 };
            [v, v, v, 1.0].map(|c| f16::from_f32(c).to_le_bytes())
        })
        .flatten()
        .collect();
    let format = vk::Format::R16G16B16A16_SFLOAT;
    let src = ctx
        .upload_image(
            &ImageDesc::new("line", W, H, format, vk::ImageUsageFlags::SAMPLED),
            &texels,
        )
        .expect("upload");
    let usage = vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC;
    let out = TrackedImage::new(ctx, &ImageDesc::new("blurred", W, H, format, usage)).unwrap();
    let mut pool = TransientPool::new();
    {
        let mut rg = RenderGraph::new();
        let s = rg.import_image(&src, ImageState::SHADER_READ);
        let mut d = out.import(&mut rg);
        let mut pass = rg.add_pass("blur_u");
        pass.read(&s, ImageRead::SampledCompute)
            .write(&mut d, ImageWrite::StorageCompute);
        let dst = d;
        let push = BlurPush {
            direction: [1.0, 0.0],
            sigma_mm: sigma,
            texels_per_mm: 1.0,
            flags,
        };
        let (pipeline, sampler) = (&pipeline, sampler.raw);
        pass.record(move |pc| {
            harness::bind(pc.ctx, pc.cmd, pipeline);
            let view = pc.image(s).view;
            harness::push_descriptors(
                pc.ctx,
                pc.cmd,
                pipeline,
                &[
                    Descriptor::Sampled(view, sampler),
                    Descriptor::Sampled(view, sampler),
                    Descriptor::Storage(pc.image(dst).view),
                ],
            );
            harness::push_constants(pc.ctx, pc.cmd, pipeline, &push);
            harness::dispatch_2d(pc.ctx, pc.cmd, W, H, 8);
        });
        out.export(&mut rg, d);
        let compiled = rg.compile().expect("compile");
        harness::run_graph(ctx, compiled, &mut pool, None).expect("run");
    }
    let data = out.read(ctx).expect("read");
    let (mut sum, mut m2) = (0.0f64, 0.0f64);
    for x in 0..W {
        let v = data[((4 * W + x) * 4) as usize] as f64;
        let dx = x as f64 - LINE as f64;
        sum += v;
        m2 += v * dx * dx;
    }
    pool.destroy(ctx);
    out.destroy(ctx);
    ctx.destroy_image(src);
    ctx.destroy_sampler(sampler);
    ctx.destroy_pipeline(pipeline);
    (sum, m2 / sum)
}

#[test]
fn every_kernel_adds_exactly_sigma_squared() {
    let ctx = test_context("blur_kernel");
    let mut worst = 0.0f64;
    let mut failures = Vec::new();
    // "fixed": the pipeline the chain runs its passes without dense kernels on (BlurKernels::Fixed:
    // the fine and seven-tap kernels in a loop of seven taps); "narrow": the dense kernels without
    // the wide one (BlurKernels::Dense), up to 24 / 3.5 = 6.9 texels.
    let fixed = si::BlurKernels::Fixed.constants();
    let narrow = si::BlurKernels::Dense.constants();
    let every: &[f32] = &[0.3, 0.5, 0.7, 1.0, 1.5, 2.5, 4.0, 8.0];
    let paths: [(u32, &[u32], &str, &[f32]); 4] = [
        (0, &[], "7-tap", every),
        (si::BLUR_DENSE, &[], "dense", every),
        (0, &fixed, "fixed", every),
        (si::BLUR_DENSE, &narrow, "narrow", &every[..7]),
    ];
    for (flags, specialization, path, sigmas) in paths {
        for &sigma in sigmas {
            let (sum, var) = line_response(&ctx, sigma, flags, specialization);
            let want = (sigma * sigma) as f64;
            let rel = var / want - 1.0;
            eprintln!(
                "blur kernel {path:>5}, sigma {sigma:.1} texels: sum {sum:.5}, variance {var:.5} \
                 vs {want:.5} ({:+.3} %)",
                100.0 * rel
            );
            worst = worst.max(rel.abs());
            // Measured: variance within 2.5e-4 (the f16 rounding of the output), sum within
            // 4.7e-4 of 1.
            if rel.abs() > 6e-4 || (sum - 1.0).abs() > 1e-3 {
                failures.push(format!(
                    "{path} sigma {sigma}: variance {var} vs {want}, sum {sum}"
                ));
            }
        }
    }
    eprintln!(
        "blur kernel: worst relative variance error {:.3} %",
        100.0 * worst
    );
    ctx.finish().expect("no validation messages, no leaks");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
