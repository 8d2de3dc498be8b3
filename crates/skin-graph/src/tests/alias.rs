//! CPU tests of the aliasing step (`crate::alias`): transients of one description whose lifetimes
//! do not overlap share a device image, overlapping ones never do, and the first use after a
//! takeover discards the contents (from `UNDEFINED`) and waits for the previous occupant's
//! readers (WAR: spec §7.1, an execution dependency with no access).

use ash::vk;
use vk::AccessFlags2 as A;
use vk::ImageLayout as L;
use vk::PipelineStageFlags2 as S;

use super::{image_barrier, img, RGBA16F};
use crate::*;

const TEXEL_BYTES: u64 = 8; // RGBA16F

/// `pass{i}` samples texture i and writes texture i + 1 (compute), the last one exported: the
/// shape of the blur chain's temporaries.
fn chain(n: usize) -> (GraphDecl, Vec<Handle<Image>>) {
    let mut g = GraphDecl::new();
    let mut t: Vec<Handle<Image>> = (0..=n)
        .map(|i| g.create_image(img(&format!("t{i}"))))
        .collect();
    let (first, _) = t.split_at_mut(1);
    g.add_pass("seed")
        .write(&mut first[0], ImageWrite::StorageCompute);
    for i in 0..n {
        let (a, b) = t.split_at_mut(i + 1);
        g.add_pass(format!("pass{i}"))
            .read(&a[i], ImageRead::SampledCompute)
            .write(&mut b[0], ImageWrite::StorageCompute);
    }
    g.export_image(t[n], ImageState::SHADER_READ);
    (g, t)
}

/// No two members of a device image are live at one pass, and they share one description.
fn assert_members_disjoint(plan: &Plan) {
    for p in &plan.images {
        let spans: Vec<(usize, usize)> = p
            .members
            .iter()
            .map(|&m| {
                let r = &plan.resources[m as usize];
                let end = if r.exported {
                    usize::MAX
                } else {
                    r.last_use.unwrap()
                };
                match &r.kind {
                    PlannedKind::Image { info, .. } => {
                        assert_eq!(
                            (info.width, info.height, info.format, info.mip_levels),
                            (
                                p.info.width,
                                p.info.height,
                                p.info.format,
                                p.info.mip_levels
                            )
                        );
                    }
                    PlannedKind::Buffer { .. } => panic!("a buffer in an image"),
                }
                (r.first_use.unwrap(), end)
            })
            .collect();
        for (i, a) in spans.iter().enumerate() {
            for b in &spans[i + 1..] {
                assert!(a.1 < b.0 || b.1 < a.0, "{a:?} and {b:?} overlap in {p:?}");
            }
        }
    }
}

#[test]
fn a_chain_of_five_temporaries_lives_in_two_images() {
    // seed writes t0 (pass 0); pass{i} (position i + 1) reads t_i and writes t_(i+1). t_i is
    // live at positions i..=i+1, so t_i and t_(i+2) never meet: even and odd textures alternate
    // between two images, t5 (exported) keeps the last one to the end.
    let (g, t) = chain(5);
    let plan = compile(&g).unwrap();
    assert_eq!(plan.images.len(), 2, "{plan}");
    let members: Vec<Vec<u32>> = plan.images.iter().map(|p| p.members.clone()).collect();
    let id = |i: usize| t[i].id;
    assert_eq!(
        members,
        [vec![id(0), id(2), id(4)], vec![id(1), id(3), id(5)]]
    );
    assert_eq!(plan.resource(t[2]).unwrap().alias_of, Some(id(0)));
    assert_eq!(plan.resource(t[0]).unwrap().alias_of, None);
    assert_members_disjoint(&plan);
    let one = 64 * 64 * TEXEL_BYTES;
    assert_eq!(plan.transient_image_bytes(), 2 * one);
    assert_eq!(plan.unaliased_transient_image_bytes(), 6 * one);
    // The image's usage is the union: sampled (read) and storage (written).
    assert_eq!(
        plan.images[0].usage,
        vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::STORAGE
    );

    // t2's first use (pass1 writes it) takes over t0 after pass0 sampled it: WAR on the same
    // memory, so wait for the compute stage that read, with no access to make available, and
    // start from UNDEFINED (t0's contents are not kept).
    assert_eq!(
        image_barrier(&plan, "pass1", t[2]),
        Some((
            S::COMPUTE_SHADER,
            A::NONE,
            S::COMPUTE_SHADER,
            A::SHADER_STORAGE_WRITE,
            L::UNDEFINED,
            L::GENERAL
        ))
    );
    // ...and pass1 waits for every pass that used t0 (seed and pass0).
    let pass1 = plan.passes.iter().position(|p| p.name == "pass1").unwrap();
    for before in ["seed", "pass0"] {
        let pos = plan.passes.iter().position(|p| p.name == before).unwrap();
        assert!(
            plan.passes[pass1].depends_on.contains(&pos),
            "pass1 does not wait for {before}: {plan}"
        );
    }
}

#[test]
fn without_aliasing_every_transient_has_its_own_image_and_starts_from_nothing() {
    let (mut g, t) = chain(5);
    g.set_aliasing(false);
    let plan = compile(&g).unwrap();
    assert_eq!(plan.images.len(), 6);
    assert!(plan.resources.iter().all(|r| r.alias_of.is_none()));
    assert_eq!(
        plan.transient_image_bytes(),
        plan.unaliased_transient_image_bytes()
    );
    assert_eq!(
        image_barrier(&plan, "pass1", t[2]),
        Some((
            S::NONE,
            A::NONE,
            S::COMPUTE_SHADER,
            A::SHADER_STORAGE_WRITE,
            L::UNDEFINED,
            L::GENERAL
        ))
    );
    // The switch is part of the structure: the cache never hands one plan out for the other.
    let (aliased, _) = chain(5);
    assert_ne!(aliased.structural_hash(), g.structural_hash());
}

#[test]
fn overlapping_exported_or_differently_described_transients_never_share() {
    let mut g = GraphDecl::new();
    let mut a = g.create_image(img("a"));
    let mut wide = g.create_image(ImageInfo::new("wide", 128, 64, RGBA16F));
    let mut other_format = g.create_image(ImageInfo::new("r32f", 64, 64, vk::Format::R32_SFLOAT));
    let mut kept = g.create_image(img("kept"));
    let mut late = g.create_image(img("late"));
    let mut out = g.create_image(img("out"));
    g.add_pass("p0").write(&mut a, ImageWrite::StorageCompute);
    g.add_pass("p1")
        .read(&a, ImageRead::SampledCompute)
        .write(&mut kept, ImageWrite::StorageCompute);
    // a is dead from here on; only images of another size or format are declared next.
    g.add_pass("p2")
        .read(&kept, ImageRead::SampledCompute)
        .write(&mut wide, ImageWrite::StorageCompute)
        .write(&mut other_format, ImageWrite::StorageCompute);
    g.add_pass("p3")
        .read(&wide, ImageRead::SampledCompute)
        .read(&other_format, ImageRead::SampledCompute)
        .write(&mut late, ImageWrite::StorageCompute);
    g.add_pass("p4")
        .read(&late, ImageRead::SampledCompute)
        .write(&mut out, ImageWrite::StorageCompute);
    g.export_image(kept, ImageState::SHADER_READ);
    g.export_image(out, ImageState::SHADER_READ);
    let plan = compile(&g).unwrap();
    assert_members_disjoint(&plan);
    let image_of = |h: Handle<Image>| plan.resource(h).unwrap().physical.unwrap();
    // `late` takes over `a` (dead since p1); `kept` is exported, so nothing takes it over;
    // `out` overlaps `late` at p4 and every other same-size image is live or exported: its own.
    assert_eq!(image_of(late), image_of(a));
    assert_eq!(plan.resource(late).unwrap().alias_of, Some(a.id));
    let distinct = [a, wide, other_format, kept, out].map(image_of);
    for (i, x) in distinct.iter().enumerate() {
        for y in &distinct[i + 1..] {
            assert_ne!(x, y, "{plan}");
        }
    }
    assert_eq!(plan.images.len(), 5);
}

/// A graph of 40 passes over 12 transients of two descriptions with pseudo-random lifetimes:
/// the members of each image are disjoint, and per description the number of images is the
/// most lifetimes that overlap at one pass (the least any assignment can use).
#[test]
fn random_lifetimes_use_the_fewest_images_with_disjoint_members() {
    let mut seed = 0x2545_f491_u64;
    let mut next = move |n: u64| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed % n
    };
    for _trial in 0..20 {
        let mut g = GraphDecl::new();
        let passes = 40usize;
        // (first, last) position of each transient's uses, written at first, read until last.
        let spans: Vec<(usize, usize, bool)> = (0..12)
            .map(|_| {
                let first = next(passes as u64 - 1) as usize;
                let last = first + 1 + next(6) as usize;
                (first, last.min(passes - 1), next(2) == 0)
            })
            .collect();
        let mut handles: Vec<Handle<Image>> = spans
            .iter()
            .enumerate()
            .map(|(i, &(_, _, small))| {
                let size = if small { 32 } else { 64 };
                g.create_image(ImageInfo::new(format!("t{i}"), size, size, RGBA16F))
            })
            .collect();
        for pos in 0..passes {
            let mut pass = g.add_pass(format!("p{pos}"));
            pass.side_effect();
            for (i, &(first, last, _)) in spans.iter().enumerate() {
                if pos == first {
                    pass.write(&mut handles[i], ImageWrite::StorageCompute);
                } else if pos > first && pos <= last {
                    pass.read(&handles[i], ImageRead::SampledCompute);
                }
            }
        }
        let plan = compile(&g).unwrap();
        assert_members_disjoint(&plan);
        for small in [true, false] {
            let most_at_once = (0..passes)
                .map(|pos| {
                    spans
                        .iter()
                        .filter(|s| s.2 == small && s.0 <= pos && pos <= s.1)
                        .count()
                })
                .max()
                .unwrap();
            let size = if small { 32 } else { 64 };
            let images = plan.images.iter().filter(|p| p.info.width == size).count();
            assert_eq!(images, most_at_once, "spans {spans:?}\n{plan}");
        }
    }
}
