//! `dilate.comp` (seams on) fills, in place, only the 8x8 tiles that `gutter_tiles.comp` listed once
//! for the mesh (passes/seams.rs), each from a workgroup-shared tile of its covered texels and their
//! 2-texel apron, where every empty texel used to fetch its whole 5x5 window in a pass over every
//! texel. It must write bit for bit what that per-texel pass wrote: its source is kept here
//! ([`PER_TEXEL_DILATE`], the shader as of d7c082a), compiled at run time, and both run on the same
//! input on the GPU (lavapipe, sync validation): the head scan's UV layout as coverage (CPU raster,
//! `texture_gutter::uv_coverage`) with hashed colours in the islands, at the irradiance's 1024² and
//! at a size that is no multiple of the 8x8 workgroup (the tiles' apron clamps at the edges). The
//! list itself must be the tiles with an empty texel and a covered one within 2 texels, counted
//! here on the CPU from the same coverage.
//!
//! The same pass fills the lights' shadow visibility (RGBA8 UNORM, issue 12) over the texels the
//! irradiance covers: checked against the same window's mean computed here, covered texels kept
//! exactly, filled ones within one 8-bit step (the spec lets a float-to-UNORM conversion round to
//! either neighbour).

use half::f16;
use skin_graph::{BufferState, ImageRead, ImageState, ImageWrite, RenderGraph, TransientPool};
use skin_render::harness::{self, Descriptor, TrackedImage};
use skin_render::seams;
use skin_shaders::constants::{GUTTER_APRON, GUTTER_ENTRY_WORDS, GUTTER_HEADER_WORDS, GUTTER_TILE};
use skin_shaders::interface as si;
use skin_vk::{
    testing::test_context, vk, BufferDesc, ComputePipelineDesc, Context, ImageDesc, MemoryLocation,
    Pipeline,
};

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
    // A sampled source and a storage destination: the copy floor's interface.
    let bindings = harness::descriptor_bindings(&si::COPY).expect("bindings");
    ctx.create_compute_pipeline(&ComputePipelineDesc {
        name: "dilate_per_texel",
        spirv: &spirv,
        bindings: &bindings,
        push_constant_bytes: 0,
        specialization: &[],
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

/// The images one run of the dilation starts from: the w x h RGBA16F `texels` (alpha: coverage)
/// and RGBA8 UNORM `visibility`.
struct Input<'a> {
    size: (u32, u32),
    texels: &'a [u8],
    visibility: &'a [u8],
}

/// The per-texel dilation (`PER_TEXEL_DILATE`, over every texel, into a new image); returns its
/// output as f32 (exact from f16).
fn dilate_every_texel(ctx: &Context, pipeline: &Pipeline, input: &Input) -> Vec<f32> {
    let (w, h) = input.size;
    let sampler = harness::linear_clamp_sampler(ctx, "nearest").expect("sampler");
    let format = vk::Format::R16G16B16A16_SFLOAT;
    let sampled = vk::ImageUsageFlags::SAMPLED;
    let src = ctx
        .upload_image(
            &ImageDesc::new("irradiance", w, h, format, sampled),
            input.texels,
        )
        .expect("upload");
    let usage = vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC;
    let out = TrackedImage::new(ctx, &ImageDesc::new("dilated", w, h, format, usage)).unwrap();
    let mut pool = TransientPool::new();
    {
        let mut rg = RenderGraph::new();
        let s = rg.import_image(&src, ImageState::SHADER_READ);
        let mut d = out.import(&mut rg);
        let mut pass = rg.add_pass("dilate_every_texel");
        pass.read(&s, ImageRead::SampledCompute)
            .write(&mut d, ImageWrite::StorageCompute);
        let dst = d;
        let sampler = sampler.raw;
        pass.record(move |pc| {
            harness::bind(pc.ctx, pc.cmd, pipeline);
            let descriptors = [
                Descriptor::Sampled(pc.image(s).view, sampler),
                Descriptor::Storage(pc.image(dst).view),
            ];
            harness::push_descriptors(pc.ctx, pc.cmd, pipeline, &descriptors);
            harness::dispatch_2d(pc.ctx, pc.cmd, w, h, 8);
        });
        out.export(&mut rg, d);
        let compiled = rg.compile().expect("compile");
        harness::run_graph(ctx, compiled, &mut pool, None).expect("run");
    }
    let data = out.read(ctx).expect("read");
    pool.destroy(ctx);
    out.destroy(ctx);
    ctx.destroy_image(src);
    ctx.destroy_sampler(sampler);
    data
}

/// What the renderer's seams run, declared by the same functions (passes/seams.rs):
/// `gutter_tiles.comp` lists the tiles with work, then `dilate.comp` fills them in place by an
/// indirect dispatch. Returns the irradiance
/// and the visibility after it as f32 (exact from f16 and from 8 bits) and the listed tiles
/// (x, y), read back from the list.
fn dilate_listed(
    ctx: &Context,
    (list, dilate): (&Pipeline, &Pipeline),
    input: &Input,
) -> (Vec<f32>, Vec<f32>, Vec<(u32, u32)>) {
    let (w, h) = input.size;
    let sampler = harness::linear_clamp_sampler(ctx, "nearest").expect("sampler");
    let usage = vk::ImageUsageFlags::SAMPLED
        | vk::ImageUsageFlags::STORAGE
        | vk::ImageUsageFlags::TRANSFER_SRC;
    let upload = |name: &str, format, texels: &[u8]| {
        ctx.upload_image(&ImageDesc::new(name, w, h, format, usage), texels)
            .expect("upload")
    };
    let irr = upload("irradiance", vk::Format::R16G16B16A16_SFLOAT, input.texels);
    let vis = upload("visibility", vk::Format::R8G8B8A8_UNORM, input.visibility);
    assert_eq!(w, h, "the list covers a square irradiance");
    let tiles = ctx
        .create_buffer(&BufferDesc {
            name: "gutter_tiles".into(),
            size: seams::GutterTiles::bytes(w),
            usage: vk::BufferUsageFlags::STORAGE_BUFFER
                | vk::BufferUsageFlags::INDIRECT_BUFFER
                | vk::BufferUsageFlags::TRANSFER_DST,
            location: MemoryLocation::GpuToCpu,
        })
        .expect("buffer");
    let mut pool = TransientPool::new();
    {
        let mut rg = RenderGraph::new();
        let mut ih = rg.import_image(&irr, ImageState::SHADER_READ);
        let mut vh = rg.import_image(&vis, ImageState::SHADER_READ);
        let mut th = rg.import_buffer(&tiles, BufferState::NONE);
        seams::declare_listing(&mut rg, list, sampler.raw, ih, &mut th);
        seams::declare_dilate(&mut rg, dilate, th, &mut ih, &mut vh);
        rg.export_image(ih, ImageState::TRANSFER_SRC);
        rg.export_image(vh, ImageState::TRANSFER_SRC);
        let host = BufferState {
            stage: vk::PipelineStageFlags2::HOST,
            access: vk::AccessFlags2::HOST_READ,
        };
        rg.export_buffer(th, host);
        let compiled = rg.compile().expect("compile");
        harness::run_graph(ctx, compiled, &mut pool, None).expect("run");
    }
    let read = |image| {
        ctx.read_image_rgba_f32(image, ImageState::TRANSFER_SRC)
            .expect("read")
    };
    let (irradiance, visibility) = (read(&irr), read(&vis));
    let bytes = tiles.mapped_slice().expect("host-visible list");
    let word = |k: u32| {
        let k = 4 * k as usize;
        u32::from_le_bytes(bytes[k..k + 4].try_into().unwrap())
    };
    assert_eq!(
        (word(1), word(2)),
        (1, 1),
        "the indirect dispatch's y and z"
    );
    let listed = (0..word(0))
        .map(|k| {
            let t = word(GUTTER_HEADER_WORDS + GUTTER_ENTRY_WORDS * k);
            (t & 0xffff, t >> 16)
        })
        .collect();
    pool.destroy(ctx);
    ctx.destroy_buffer(tiles);
    ctx.destroy_image(irr);
    ctx.destroy_image(vis);
    ctx.destroy_sampler(sampler);
    (irradiance, visibility, listed)
}

/// The GUTTER_TILE² (8x8) tiles of an `n`² coverage with work for the dilation, as
/// gutter_tiles.comp decides: an empty texel of their own and a covered one in their window (the
/// tile and GUTTER_APRON = 2 texels around it, clamped to the image).
fn tiles_with_work(covered: &[bool], n: usize) -> Vec<(u32, u32)> {
    let at = |x: i64, y: i64| {
        let (x, y) = (x.clamp(0, n as i64 - 1), y.clamp(0, n as i64 - 1));
        covered[y as usize * n + x as usize]
    };
    let (tile, apron) = (i64::from(GUTTER_TILE), i64::from(GUTTER_APRON));
    let mut out = Vec::new();
    let side = n.div_ceil(tile as usize) as i64;
    for ty in 0..side {
        for tx in 0..side {
            let (x0, y0) = (tile * tx, tile * ty);
            let own_empty = (y0..(y0 + tile).min(n as i64))
                .any(|y| (x0..(x0 + tile).min(n as i64)).any(|x| !at(x, y)));
            let window = |o: i64| o - apron..o + tile + apron;
            let near_covered = window(y0).any(|y| window(x0).any(|x| at(x, y)));
            if own_empty && near_covered {
                out.push((tx as u32, ty as u32));
            }
        }
    }
    out
}

/// `dilate.comp`'s visibility, computed here: a covered texel's own value; an empty one the mean
/// of the covered texels of its 5x5 window (GUTTER_APRON = 2 either side) (coordinates clamped to the image, as the tiles do, so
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
                    let apron = i64::from(GUTTER_APRON);
                    for dy in -apron..=apron {
                        for dx in -apron..=apron {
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
fn listed_dilate_is_bit_identical_to_the_per_texel_one_on_the_head_scan() {
    let scene = skin_render::Scene::default_scene().expect("the default scene (the head scan)");
    let mesh = scene.mesh.build().expect("head.obj");
    let ctx = test_context("dilate");
    let list = harness::compute_pipeline(&ctx, &si::GUTTER_TILES).expect("gutter_tiles pipeline");
    let dilate = harness::compute_pipeline(&ctx, &si::DILATE).expect("dilate pipeline");
    let per_texel = per_texel_pipeline(&ctx);
    for n in [1024u32, 250] {
        let covered = skin_render::texture_gutter::uv_coverage(&mesh, n, n);
        // Hashed colours in the islands, 0 outside: the irradiance pass's clear value.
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
        // Hashed 8-bit visibility in the islands, 1 outside (the irradiance pass's clear value,
        // which the texels away from every island keep).
        let visibility: Vec<u8> = covered
            .iter()
            .enumerate()
            .flat_map(|(i, &c)| {
                let i = 4 * i as u64 + (1 << 40);
                [0, 1, 2, 3].map(|k| {
                    if c {
                        (hashed(i + k) * 63.75) as u8
                    } else {
                        255
                    }
                })
            })
            .collect();
        let input = Input {
            size: (n, n),
            texels: &texels,
            visibility: &visibility,
        };
        let a = dilate_every_texel(&ctx, &per_texel, &input);
        let (b, vis, mut listed) = dilate_listed(&ctx, (&list, &dilate), &input);
        listed.sort_unstable_by_key(|&(x, y)| (y, x));
        let want = tiles_with_work(&covered, n as usize);
        let all = n.div_ceil(GUTTER_TILE).pow(2);
        eprintln!("dilate {n}²: {} of {all} tiles listed", listed.len());
        assert_eq!(listed, want, "gutter_tiles.comp's list at {n}²");
        assert!(listed.len() < all as usize / 2, "most tiles have no gutter");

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
        assert_eq!(differ, 0, "listed and per-texel dilate differ at {n}²");
    }
    ctx.destroy_pipeline(per_texel);
    ctx.destroy_pipeline(dilate);
    ctx.destroy_pipeline(list);
    ctx.finish().expect("no validation messages, no leaks");
}
