//! `dilate.comp` (seams on) reads each workgroup's texels and their 2-texel apron into shared memory
//! once, where every empty texel used to fetch its whole 5x5 window. It must write bit for bit
//! what the per-texel version wrote: that version's source is kept here ([`PER_TEXEL_DILATE`], the
//! shader as of d7c082a), compiled at run time, and both run on the same input on the GPU
//! (lavapipe, sync validation): the head scan's UV layout as coverage (CPU raster,
//! `texture_gutter::uv_coverage`) with hashed colours in the islands, at the irradiance's 1024² and
//! at a size that is no multiple of the 8x8 workgroup (the tiles' apron clamps at the edges).
//!
//! The same pass fills the lights' shadow visibility (RGBA8 UNORM, issue 12) over the texels the
//! irradiance covers: checked against the same window's mean computed here, covered texels kept
//! exactly, filled ones within one 8-bit step (the spec lets a float-to-UNORM conversion round to
//! either neighbour).

use half::f16;
use skin_graph::{ImageRead, ImageState, ImageWrite, RenderGraph, TransientPool};
use skin_render::harness::{self, Descriptor, TrackedImage};
use skin_shaders::interface as si;
use skin_vk::{testing::test_context, vk, ComputePipelineDesc, Context, ImageDesc, Pipeline};

/// `shaders/dilate.comp` before the shared-memory tiles: each empty texel fetches its own window.
const PER_TEXEL_DILATE: &str = r#"#version 460
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D src;
layout(set = 0, binding = 1, rgba16f) uniform writeonly image2D dst;

void main() {
    ivec2 size = imageSize(dst);
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, size))) return;
    vec4 c = texelFetch(src, p, 0);
    if (c.a <= 0.0) {
        vec3 sum = vec3(0.0);
        float n = 0.0;
        for (int y = -2; y <= 2; ++y)
            for (int x = -2; x <= 2; ++x) {
                vec4 s = texelFetch(src, clamp(p + ivec2(x, y), ivec2(0), size - 1), 0);
                if (s.a > 0.0) { sum += s.rgb; n += 1.0; }
            }
        c = vec4(n > 0.0 ? sum / n : vec3(0.0), 0.0);
    }
    imageStore(dst, p, c);
}
"#;

fn per_texel_pipeline(ctx: &Context) -> Pipeline {
    let dir = std::env::temp_dir().join(format!("skin-dilate-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    std::fs::write(dir.join("dilate_per_texel.comp"), PER_TEXEL_DILATE).expect("write shader");
    let spirv = skin_shaders::compile_from_disk(&dir, "dilate_per_texel.comp").expect("compile");
    std::fs::remove_dir_all(&dir).ok();
    let bindings = harness::descriptor_bindings(&si::DILATE).expect("bindings");
    ctx.create_compute_pipeline(&ComputePipelineDesc {
        name: "dilate_per_texel",
        spirv: &spirv,
        bindings: &bindings,
        push_constant_bytes: 0,
    })
    .expect("pipeline")
}

/// A hash of the texel index to [0, 4) (splitmix64's finaliser), so that every window's sum is
/// of distinct values and a change in the order or the set of texels summed shows.
fn hashed(i: u64) -> f32 {
    let mut z = i.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32 * 4.0
}

/// Runs `pipeline` over the `w` x `h` RGBA16F `texels` and RGBA8 UNORM `visibility`; returns
/// both outputs as f32 (exact from f16 and from 8 bits).
fn dilate(
    ctx: &Context,
    pipeline: &Pipeline,
    (w, h): (u32, u32),
    texels: &[u8],
    visibility: &[u8],
) -> (Vec<f32>, Vec<f32>) {
    let sampler = harness::linear_clamp_sampler(ctx, "nearest").expect("sampler");
    let format = vk::Format::R16G16B16A16_SFLOAT;
    let vformat = vk::Format::R8G8B8A8_UNORM;
    let sampled = vk::ImageUsageFlags::SAMPLED;
    let upload = |name: &str, format, texels: &[u8]| {
        ctx.upload_image(&ImageDesc::new(name, w, h, format, sampled), texels)
            .expect("upload")
    };
    let src = upload("irradiance", format, texels);
    let usage = vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC;
    let out = TrackedImage::new(ctx, &ImageDesc::new("dilated", w, h, format, usage)).unwrap();
    // The visibility is dilated in place: uploaded into the image the pass then reads back.
    let vis_desc = ImageDesc::new("visibility", w, h, vformat, usage | sampled);
    let vis = ctx.upload_image(&vis_desc, visibility).expect("upload");
    let mut pool = TransientPool::new();
    {
        let mut rg = RenderGraph::new();
        let s = rg.import_image(&src, ImageState::SHADER_READ);
        let mut d = out.import(&mut rg);
        let mut vd = rg.import_image(&vis, ImageState::SHADER_READ);
        let mut pass = rg.add_pass("dilate");
        pass.read(&s, ImageRead::SampledCompute)
            .write(&mut d, ImageWrite::StorageCompute)
            .write(&mut vd, ImageWrite::StorageReadWriteCompute);
        let (dst, vdst) = (d, vd);
        let sampler = sampler.raw;
        pass.record(move |pc| {
            harness::bind(pc.ctx, pc.cmd, pipeline);
            let descriptors = [
                Descriptor::Sampled(pc.image(s).view, sampler),
                Descriptor::Storage(pc.image(dst).view),
                Descriptor::Storage(pc.image(vdst).view),
            ];
            harness::push_descriptors(pc.ctx, pc.cmd, pipeline, &descriptors);
            harness::dispatch_2d(pc.ctx, pc.cmd, w, h, 8);
        });
        out.export(&mut rg, d);
        rg.export_image(vd, ImageState::TRANSFER_SRC);
        let compiled = rg.compile().expect("compile");
        harness::run_graph(ctx, compiled, &mut pool, None).expect("run");
    }
    let data = out.read(ctx).expect("read");
    let vdata = ctx
        .read_image_rgba_f32(&vis, ImageState::TRANSFER_SRC)
        .expect("read");
    pool.destroy(ctx);
    out.destroy(ctx);
    ctx.destroy_image(vis);
    ctx.destroy_image(src);
    ctx.destroy_sampler(sampler);
    (data, vdata)
}

/// `dilate.comp`'s visibility, computed here: a covered texel's own value; an empty one the mean
/// of the covered texels of its 5x5 window (coordinates clamped to the image, as the tiles do, so
/// an edge texel counts as often as the window reaches past it), 1 with none.
fn expected_visibility(covered: &[bool], visibility: &[u8], n: usize) -> Vec<f64> {
    let mut out = vec![0.0; 4 * n * n];
    for y in 0..n {
        for x in 0..n {
            let i = y * n + x;
            for c in 0..4 {
                out[4 * i + c] = if covered[i] {
                    f64::from(visibility[4 * i + c]) / 255.0
                } else {
                    let (mut sum, mut count) = (0.0, 0.0);
                    for dy in -2i64..=2 {
                        for dx in -2i64..=2 {
                            let qx = (x as i64 + dx).clamp(0, n as i64 - 1) as usize;
                            let qy = (y as i64 + dy).clamp(0, n as i64 - 1) as usize;
                            let q = qy * n + qx;
                            if covered[q] {
                                sum += f64::from(visibility[4 * q + c]) / 255.0;
                                count += 1.0;
                            }
                        }
                    }
                    if count > 0.0 {
                        sum / count
                    } else {
                        1.0
                    }
                };
            }
        }
    }
    out
}

#[test]
fn tiled_dilate_is_bit_identical_to_the_per_texel_one_on_the_head_scan() {
    let scene = skin_render::Scene::default_scene().expect("the default scene (the head scan)");
    let mesh = scene.mesh.build().expect("head.obj");
    let ctx = test_context("dilate");
    let tiled = harness::compute_pipeline(&ctx, &si::DILATE).expect("dilate pipeline");
    let per_texel = per_texel_pipeline(&ctx);
    for n in [1024u32, 250] {
        let covered = skin_render::texture_gutter::uv_coverage(&mesh, n, n);
        let texels: Vec<u8> = covered
            .iter()
            .enumerate()
            .flat_map(|(i, &c)| {
                let i = 4 * i as u64;
                let rgba = if c {
                    [hashed(i), hashed(i + 1), hashed(i + 2), 1.0]
                } else {
                    [0.0; 4]
                };
                rgba.map(|x| f16::from_f32(x).to_le_bytes())
            })
            .flatten()
            .collect();
        // Hashed 8-bit visibility in the islands, 0 outside (what the irradiance pass leaves
        // there does not matter: only covered texels are read).
        let visibility: Vec<u8> = covered
            .iter()
            .enumerate()
            .flat_map(|(i, &c)| {
                let i = 4 * i as u64 + (1 << 40);
                [0, 1, 2, 3].map(|k| if c { (hashed(i + k) * 63.75) as u8 } else { 0 })
            })
            .collect();
        let (a, _) = dilate(&ctx, &per_texel, (n, n), &texels, &visibility);
        let (b, vis) = dilate(&ctx, &tiled, (n, n), &texels, &visibility);
        let expected = expected_visibility(&covered, &visibility, n as usize);
        let (mut worst, mut kept_exactly) = (0.0f64, true);
        for (i, (&got, &want)) in vis.iter().zip(&expected).enumerate() {
            let d = (f64::from(got) - want).abs();
            worst = worst.max(d);
            // A covered texel's 8 bits unchanged (read back as f32 k / 255).
            kept_exactly &= !covered[i / 4] || (got * 255.0).round() as u8 == visibility[i];
        }
        eprintln!(
            "dilate {n}²: visibility within {:.3} of an 8-bit step of the window mean",
            worst * 255.0
        );
        assert!(kept_exactly, "covered visibility texels changed at {n}²");
        assert!(
            worst <= 1.0 / 255.0 + 1e-6,
            "dilated visibility {:.3} 8-bit steps from the window mean at {n}²",
            worst * 255.0
        );
        let differ = a
            .iter()
            .zip(&b)
            .filter(|(x, y)| x.to_bits() != y.to_bits())
            .count();
        // Texels the dilation filled (empty, with a covered texel in their window).
        let filled = a
            .chunks_exact(4)
            .zip(&covered)
            .filter(|(t, &c)| !c && t[..3].iter().any(|&x| x > 0.0))
            .count();
        let empty = covered.iter().filter(|&&c| !c).count();
        eprintln!(
            "dilate {n}²: {empty} empty texels, {filled} filled; {differ} of {} channels differ",
            a.len()
        );
        assert!(
            filled > 1000.min(empty / 4),
            "the input exercises the dilation"
        );
        assert_eq!(differ, 0, "tiled and per-texel dilate differ at {n}²");
    }
    ctx.destroy_pipeline(per_texel);
    ctx.destroy_pipeline(tiled);
    ctx.finish().expect("no validation messages, no leaks");
}
