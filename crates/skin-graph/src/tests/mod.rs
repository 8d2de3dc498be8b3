//! CPU tests of the planner. Expected barriers are written out by hand from the Vulkan
//! synchronization rules (spec §7.1-7.6; Khronos "Synchronization Examples" for the
//! stage/access pairs), not copied from the planner's output.

use ash::vk;
use vk::AccessFlags2 as A;
use vk::ImageLayout as L;
use vk::PipelineStageFlags2 as S;

use crate::*;

const RGBA16F: vk::Format = vk::Format::R16G16B16A16_SFLOAT;

fn img(name: &str) -> ImageInfo {
    ImageInfo::new(name, 64, 64, RGBA16F)
}

/// (src stage, src access, dst stage, dst access, old layout, new layout)
type Expect = (S, A, S, A, L, L);

fn image_barrier(plan: &Plan, pass: &str, h: Handle<Image>) -> Option<Expect> {
    let p = plan
        .pass(pass)
        .unwrap_or_else(|| panic!("pass {pass} not live"));
    p.barriers.image(h).map(|b| {
        (
            b.src_stage,
            b.src_access,
            b.dst_stage,
            b.dst_access,
            b.old_layout,
            b.new_layout,
        )
    })
}

fn buffer_barrier(plan: &Plan, pass: &str, h: Handle<Buffer>) -> Option<(S, A, S, A)> {
    plan.pass(pass)
        .unwrap()
        .barriers
        .buffer(h)
        .map(|b| (b.src_stage, b.src_access, b.dst_stage, b.dst_access))
}

const COLOR_OUT: S = S::COLOR_ATTACHMENT_OUTPUT;
const DEPTH_TESTS: S =
    S::from_raw(S::EARLY_FRAGMENT_TESTS.as_raw() | S::LATE_FRAGMENT_TESTS.as_raw());

#[test]
fn raw_color_attachment_then_sampled_and_first_use_transition() {
    let mut g = GraphDecl::new();
    let mut a = g.create_image(img("A"));
    let mut b = g.create_image(img("B"));
    g.add_pass("draw")
        .color_attachment(&mut a, ColorLoad::Clear([0.0; 4]));
    g.add_pass("use")
        .read(&a, ImageRead::SampledFragment)
        .color_attachment(&mut b, ColorLoad::DontCare);
    g.export_image(b, ImageState::SHADER_READ);
    let plan = compile(&g).unwrap();

    // First use of a transient: from UNDEFINED, nothing to wait for.
    assert_eq!(
        image_barrier(&plan, "draw", a),
        Some((
            S::NONE,
            A::NONE,
            COLOR_OUT,
            A::COLOR_ATTACHMENT_WRITE,
            L::UNDEFINED,
            L::COLOR_ATTACHMENT_OPTIMAL
        ))
    );
    // RAW: colour write -> fragment sampling, with the layout change.
    assert_eq!(
        image_barrier(&plan, "use", a),
        Some((
            COLOR_OUT,
            A::COLOR_ATTACHMENT_WRITE,
            S::FRAGMENT_SHADER,
            A::SHADER_SAMPLED_READ,
            L::COLOR_ATTACHMENT_OPTIMAL,
            L::SHADER_READ_ONLY_OPTIMAL
        ))
    );
    // Both barriers of "use" are in one batch.
    assert_eq!(plan.pass("use").unwrap().barriers.images.len(), 2);
    assert_eq!(plan.pass("use").unwrap().depends_on, vec![0]);
    let bar = plan.pass("use").unwrap().barriers.image(a).unwrap();
    assert_eq!(bar.aspect, vk::ImageAspectFlags::COLOR);
}

#[test]
fn war_is_an_execution_dependency_only() {
    let mut g = GraphDecl::new();
    let mut buf = g.create_buffer(BufferInfo::new("buf", 256));
    let mut out = g.create_buffer(BufferInfo::new("out", 256));
    g.add_pass("fill").write(&mut buf, BufferWrite::TransferDst);
    // A side effect, or its write of `out` would be culled (read2 overwrites it unread).
    g.add_pass("read")
        .read(&buf, BufferRead::StorageCompute)
        .write(&mut out, BufferWrite::StorageCompute)
        .side_effect();
    g.add_pass("refill")
        .write(&mut buf, BufferWrite::TransferDst);
    g.add_pass("read2")
        .read(&buf, BufferRead::Vertex)
        .write(&mut out, BufferWrite::TransferDst);
    g.export_buffer(out, BufferState::NONE);
    g.export_buffer(buf, BufferState::NONE);
    let plan = compile(&g).unwrap();
    // A transient buffer's first use: no barrier at all.
    assert_eq!(buffer_barrier(&plan, "fill", buf), None);
    assert_eq!(
        buffer_barrier(&plan, "read", buf),
        Some((
            S::TRANSFER,
            A::TRANSFER_WRITE,
            S::COMPUTE_SHADER,
            A::SHADER_STORAGE_READ
        ))
    );
    // WAR: wait for the compute reader, no memory dependency.
    assert_eq!(
        buffer_barrier(&plan, "refill", buf),
        Some((S::COMPUTE_SHADER, A::NONE, S::TRANSFER, A::TRANSFER_WRITE))
    );
    assert_eq!(
        buffer_barrier(&plan, "read2", buf),
        Some((
            S::TRANSFER,
            A::TRANSFER_WRITE,
            S::VERTEX_ATTRIBUTE_INPUT,
            A::VERTEX_ATTRIBUTE_READ
        ))
    );
    // WAW on `out`: compute storage write -> transfer write.
    assert_eq!(
        buffer_barrier(&plan, "read2", out),
        Some((
            S::COMPUTE_SHADER,
            A::SHADER_STORAGE_WRITE,
            S::TRANSFER,
            A::TRANSFER_WRITE
        ))
    );
    assert_eq!(plan.pass("refill").unwrap().depends_on, vec![0, 1]);
}

#[test]
fn war_with_layout_transition() {
    let mut g = GraphDecl::new();
    let mut a = g.create_image(img("A"));
    let mut b = g.create_image(img("B"));
    g.add_pass("draw")
        .color_attachment(&mut a, ColorLoad::Clear([0.0; 4]));
    g.add_pass("sample")
        .read(&a, ImageRead::SampledFragment)
        .color_attachment(&mut b, ColorLoad::DontCare);
    g.add_pass("store")
        .write(&mut a, ImageWrite::StorageCompute);
    g.export_image(a, ImageState::SHADER_READ);
    g.export_image(b, ImageState::SHADER_READ);
    let plan = compile(&g).unwrap();
    assert_eq!(
        image_barrier(&plan, "store", a),
        Some((
            S::FRAGMENT_SHADER,
            A::NONE,
            S::COMPUTE_SHADER,
            A::SHADER_STORAGE_WRITE,
            L::SHADER_READ_ONLY_OPTIMAL,
            L::GENERAL
        ))
    );
}

#[test]
fn waw_colour_clear_then_blend() {
    let mut g = GraphDecl::new();
    let mut a = g.create_image(img("A"));
    g.add_pass("clear")
        .color_attachment(&mut a, ColorLoad::Clear([0.0; 4]));
    g.add_pass("blend")
        .color_attachment(&mut a, ColorLoad::Load);
    g.export_image(a, ImageState::SHADER_READ);
    let plan = compile(&g).unwrap();
    assert_eq!(
        image_barrier(&plan, "blend", a),
        Some((
            COLOR_OUT,
            A::COLOR_ATTACHMENT_WRITE,
            COLOR_OUT,
            A::COLOR_ATTACHMENT_READ | A::COLOR_ATTACHMENT_WRITE,
            L::COLOR_ATTACHMENT_OPTIMAL,
            L::COLOR_ATTACHMENT_OPTIMAL
        ))
    );
    // Load reads the previous version, so "clear" is kept.
    assert!(plan.culled.is_empty());
    // Final: colour write -> fragment+compute sampling.
    let f = plan.final_barriers.image(a).unwrap();
    assert_eq!(
        (f.src_stage, f.src_access, f.dst_stage, f.dst_access),
        (
            COLOR_OUT,
            A::COLOR_ATTACHMENT_WRITE,
            S::FRAGMENT_SHADER | S::COMPUTE_SHADER,
            A::SHADER_SAMPLED_READ
        )
    );
    assert_eq!(
        (f.old_layout, f.new_layout),
        (L::COLOR_ATTACHMENT_OPTIMAL, L::SHADER_READ_ONLY_OPTIMAL)
    );
}

#[test]
fn read_after_read_merges_reader_stages() {
    let mut g = GraphDecl::new();
    let mut a = g.create_image(img("A"));
    let mut o1 = g.create_image(img("o1"));
    let mut o2 = g.create_buffer(BufferInfo::new("o2", 64));
    let mut o3 = g.create_image(img("o3"));
    g.add_pass("draw")
        .color_attachment(&mut a, ColorLoad::Clear([0.0; 4]));
    g.add_pass("r1")
        .read(&a, ImageRead::SampledFragment)
        .color_attachment(&mut o1, ColorLoad::DontCare);
    g.add_pass("r2")
        .read(&a, ImageRead::SampledCompute)
        .write(&mut o2, BufferWrite::StorageCompute);
    g.add_pass("r3")
        .read(&a, ImageRead::SampledFragment)
        .color_attachment(&mut o3, ColorLoad::DontCare);
    g.add_pass("overwrite")
        .write(&mut a, ImageWrite::TransferDst);
    g.export_image(a, ImageState::TRANSFER_SRC);
    g.export_image(o1, ImageState::SHADER_READ);
    g.export_image(o3, ImageState::SHADER_READ);
    g.export_buffer(o2, BufferState::NONE);
    let plan = compile(&g).unwrap();
    assert_eq!(
        image_barrier(&plan, "r1", a).map(|e| (e.0, e.1, e.2, e.3)),
        Some((
            COLOR_OUT,
            A::COLOR_ATTACHMENT_WRITE,
            S::FRAGMENT_SHADER,
            A::SHADER_SAMPLED_READ
        ))
    );
    // A compute read: the write was made available by r1's barrier; chain from the fragment
    // stage and make it visible to compute. Same layout.
    assert_eq!(
        image_barrier(&plan, "r2", a),
        Some((
            S::FRAGMENT_SHADER,
            A::NONE,
            S::COMPUTE_SHADER,
            A::SHADER_SAMPLED_READ,
            L::SHADER_READ_ONLY_OPTIMAL,
            L::SHADER_READ_ONLY_OPTIMAL
        ))
    );
    // Fragment sampling again, same layout: already visible, no barrier.
    assert_eq!(image_barrier(&plan, "r3", a), None);
    // The overwrite waits for every reader (fragment and compute), access NONE (WAR).
    assert_eq!(
        image_barrier(&plan, "overwrite", a),
        Some((
            S::FRAGMENT_SHADER | S::COMPUTE_SHADER,
            A::NONE,
            S::TRANSFER,
            A::TRANSFER_WRITE,
            L::SHADER_READ_ONLY_OPTIMAL,
            L::TRANSFER_DST_OPTIMAL
        ))
    );
    assert_eq!(plan.pass("overwrite").unwrap().depends_on, vec![0, 1, 2, 3]);
}

#[test]
fn imported_initial_state_and_exported_final_state() {
    let mut g = GraphDecl::new();
    let usage = vk::ImageUsageFlags::SAMPLED
        | vk::ImageUsageFlags::COLOR_ATTACHMENT
        | vk::ImageUsageFlags::TRANSFER_SRC
        | vk::ImageUsageFlags::TRANSFER_DST;
    // Left by an upload: sampled-ready for fragment and compute.
    let mut tex = g.import_image(img("tex"), usage, ImageState::SHADER_READ);
    // Left by another renderer mid-write.
    let drawn = ImageState {
        layout: L::COLOR_ATTACHMENT_OPTIMAL,
        stage: COLOR_OUT,
        access: A::COLOR_ATTACHMENT_WRITE,
    };
    let overlay = g.import_image(img("overlay"), usage, drawn);
    let mut out = g.import_image(img("out"), usage, ImageState::UNDEFINED);
    g.add_pass("paint")
        .color_attachment(&mut tex, ColorLoad::Load);
    g.add_pass("copy")
        .read(&overlay, ImageRead::SampledFragment)
        .write(&mut out, ImageWrite::TransferDst);
    g.export_image(tex, ImageState::SHADER_READ);
    g.export_image(out, ImageState::TRANSFER_SRC);
    let plan = compile(&g).unwrap();
    // WAR against the import's readers, with the layout change.
    assert_eq!(
        image_barrier(&plan, "paint", tex),
        Some((
            S::FRAGMENT_SHADER | S::COMPUTE_SHADER,
            A::NONE,
            COLOR_OUT,
            A::COLOR_ATTACHMENT_READ | A::COLOR_ATTACHMENT_WRITE,
            L::SHADER_READ_ONLY_OPTIMAL,
            L::COLOR_ATTACHMENT_OPTIMAL
        ))
    );
    // RAW against the import's pending write.
    assert_eq!(
        image_barrier(&plan, "copy", overlay),
        Some((
            COLOR_OUT,
            A::COLOR_ATTACHMENT_WRITE,
            S::FRAGMENT_SHADER,
            A::SHADER_SAMPLED_READ,
            L::COLOR_ATTACHMENT_OPTIMAL,
            L::SHADER_READ_ONLY_OPTIMAL
        ))
    );
    // Import in UNDEFINED with no prior access: like a transient's first use.
    assert_eq!(
        image_barrier(&plan, "copy", out),
        Some((
            S::NONE,
            A::NONE,
            S::TRANSFER,
            A::TRANSFER_WRITE,
            L::UNDEFINED,
            L::TRANSFER_DST_OPTIMAL
        ))
    );
    // Final batch: both exports, in their requested states.
    let f = &plan.final_barriers;
    assert_eq!(f.images.len(), 2);
    let o = f.image(out).unwrap();
    assert_eq!(
        (
            o.src_stage,
            o.src_access,
            o.dst_stage,
            o.dst_access,
            o.old_layout,
            o.new_layout
        ),
        (
            S::TRANSFER,
            A::TRANSFER_WRITE,
            S::TRANSFER,
            A::TRANSFER_READ,
            L::TRANSFER_DST_OPTIMAL,
            L::TRANSFER_SRC_OPTIMAL
        )
    );
    assert_eq!(
        plan.resource(out).unwrap().final_state,
        FinalState::Image(ImageState::TRANSFER_SRC)
    );
    // Not exported, imported: left where its last use put it.
    assert_eq!(
        plan.resource(overlay).unwrap().final_state,
        FinalState::Image(ImageState {
            layout: L::SHADER_READ_ONLY_OPTIMAL,
            stage: S::FRAGMENT_SHADER,
            access: A::SHADER_SAMPLED_READ
        })
    );
}

#[test]
fn export_without_passes_only_changes_layout() {
    let mut g = GraphDecl::new();
    let h = g.import_image(
        img("x"),
        vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_SRC,
        ImageState::SHADER_READ,
    );
    g.export_image(h, ImageState::TRANSFER_SRC);
    let plan = compile(&g).unwrap();
    let b = plan.final_barriers.image(h).unwrap();
    assert_eq!(
        (b.src_stage, b.src_access, b.old_layout, b.new_layout),
        (
            S::FRAGMENT_SHADER | S::COMPUTE_SHADER,
            A::NONE,
            L::SHADER_READ_ONLY_OPTIMAL,
            L::TRANSFER_SRC_OPTIMAL
        )
    );
    // Same state again: nothing to do.
    let mut g = GraphDecl::new();
    let h = g.import_image(
        img("x"),
        vk::ImageUsageFlags::SAMPLED,
        ImageState::SHADER_READ,
    );
    g.export_image(h, ImageState::SHADER_READ);
    assert!(compile(&g).unwrap().final_barriers.is_empty());
}

#[test]
fn depth_attachment_then_sampled_uses_depth_aspect() {
    let mut g = GraphDecl::new();
    let mut depth = g.create_image(ImageInfo::new("shadow", 128, 128, vk::Format::D32_SFLOAT));
    let mut irr = g.create_image(ImageInfo::new("irr", 128, 128, RGBA16F));
    g.add_pass("shadow")
        .depth_attachment(&mut depth, DepthLoad::Clear(1.0));
    g.add_pass("light")
        .read(&depth, ImageRead::SampledFragment)
        .color_attachment(&mut irr, ColorLoad::Clear([0.0; 4]));
    g.export_image(irr, ImageState::SHADER_READ);
    let plan = compile(&g).unwrap();
    let first = plan.pass("shadow").unwrap().barriers.image(depth).unwrap();
    assert_eq!(first.aspect, vk::ImageAspectFlags::DEPTH);
    assert_eq!(
        image_barrier(&plan, "shadow", depth),
        Some((
            S::NONE,
            A::NONE,
            DEPTH_TESTS,
            A::DEPTH_STENCIL_ATTACHMENT_READ | A::DEPTH_STENCIL_ATTACHMENT_WRITE,
            L::UNDEFINED,
            L::ATTACHMENT_OPTIMAL
        ))
    );
    // A sampled depth image is in the read-only layout all its read-only uses share.
    assert_eq!(
        image_barrier(&plan, "light", depth),
        Some((
            DEPTH_TESTS,
            A::DEPTH_STENCIL_ATTACHMENT_WRITE,
            S::FRAGMENT_SHADER,
            A::SHADER_SAMPLED_READ,
            L::ATTACHMENT_OPTIMAL,
            L::READ_ONLY_OPTIMAL
        ))
    );
    assert_eq!(
        plan.image_usage(depth),
        vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::SAMPLED
    );
}

#[test]
fn culling_keeps_only_what_exports_and_side_effects_need() {
    let mut g = GraphDecl::new();
    let mut a = g.create_image(img("A"));
    let mut b = g.create_image(img("B"));
    let mut unused = g.create_image(img("unused"));
    let mut scratch = g.create_image(img("scratch"));
    let mut log = g.create_buffer(BufferInfo::new("log", 16));
    g.add_pass("make_a").write(&mut a, ImageWrite::TransferDst);
    // Only feeds a pass that is itself culled: culled too.
    g.add_pass("make_scratch")
        .write(&mut scratch, ImageWrite::TransferDst);
    g.add_pass("use_scratch")
        .read(&scratch, ImageRead::TransferSrc)
        .write(&mut unused, ImageWrite::TransferDst);
    g.add_pass("a_to_b")
        .read(&a, ImageRead::TransferSrc)
        .write(&mut b, ImageWrite::TransferDst);
    g.add_pass("debug")
        .read(&a, ImageRead::SampledCompute)
        .write(&mut log, BufferWrite::StorageCompute)
        .side_effect();
    g.export_image(b, ImageState::TRANSFER_SRC);
    let plan = compile(&g).unwrap();
    let live: Vec<&str> = plan.passes.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(live, vec!["make_a", "a_to_b", "debug"]);
    let culled: Vec<&str> = plan.culled.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(culled, vec!["make_scratch", "use_scratch"]);
    assert!(!plan.resource(scratch).unwrap().needs_allocation());
    assert!(plan.resource(a).unwrap().needs_allocation());
    assert_eq!(plan.resource(a).unwrap().first_use, Some(0));
    assert_eq!(plan.resource(a).unwrap().last_use, Some(2));
}

#[test]
fn overwritten_version_culls_its_writer() {
    let mut g = GraphDecl::new();
    let mut b = g.create_image(img("B"));
    g.add_pass("first").write(&mut b, ImageWrite::TransferDst);
    g.add_pass("second").write(&mut b, ImageWrite::TransferDst);
    g.export_image(b, ImageState::TRANSFER_SRC);
    let plan = compile(&g).unwrap();
    assert!(plan.is_culled("first"));
    // "second" is now the first use: from UNDEFINED.
    assert_eq!(
        image_barrier(&plan, "second", b).map(|e| (e.0, e.4)),
        Some((S::NONE, L::UNDEFINED))
    );
}

#[test]
fn usage_is_inferred_from_live_uses_and_exports() {
    let mut g = GraphDecl::new();
    let mut a = g.create_image(img("A"));
    let mut b = g.create_image(img("B"));
    let mut c = g.create_image(img("C"));
    g.add_pass("draw")
        .color_attachment(&mut a, ColorLoad::Clear([0.0; 4]));
    g.add_pass("blur")
        .read(&a, ImageRead::SampledCompute)
        .write(&mut b, ImageWrite::StorageCompute);
    // Culled: its storage use of A must not show up in A's usage.
    g.add_pass("culled")
        .read(&a, ImageRead::StorageCompute)
        .write(&mut c, ImageWrite::TransferDst);
    g.export_image(b, ImageState::TRANSFER_SRC);
    let plan = compile(&g).unwrap();
    use vk::ImageUsageFlags as U;
    assert_eq!(plan.image_usage(a), U::COLOR_ATTACHMENT | U::SAMPLED);
    assert_eq!(plan.image_usage(b), U::STORAGE | U::TRANSFER_SRC);
    assert_eq!(plan.image_usage(c), U::empty());

    // An import lacking a needed usage is a typed error naming it.
    let mut g = GraphDecl::new();
    let mut x = g.import_image(img("target"), U::SAMPLED, ImageState::UNDEFINED);
    g.add_pass("draw")
        .color_attachment(&mut x, ColorLoad::Clear([0.0; 4]));
    g.export_image(x, ImageState::SHADER_READ);
    match compile(&g) {
        Err(GraphError::MissingUsage { resource, .. }) => assert_eq!(resource, "target"),
        other => panic!("expected MissingUsage, got {other:?}"),
    }
}

#[test]
fn stale_handles_and_misuse_are_typed_errors() {
    // Reading a copy taken before a write.
    let mut g = GraphDecl::new();
    let mut a = g.create_image(img("A"));
    let mut b = g.create_image(img("B"));
    g.add_pass("w1").write(&mut a, ImageWrite::TransferDst);
    let old = a;
    g.add_pass("w2").write(&mut a, ImageWrite::TransferDst);
    g.add_pass("r")
        .read(&old, ImageRead::TransferSrc)
        .write(&mut b, ImageWrite::TransferDst);
    g.export_image(b, ImageState::TRANSFER_SRC);
    assert_eq!(
        compile(&g).unwrap_err(),
        GraphError::StaleRead {
            pass: "r".into(),
            resource: "A".into(),
            version: 1,
            current: 2
        }
    );

    // Writing through a stale copy.
    let mut g = GraphDecl::new();
    let mut a = g.create_image(img("A"));
    let mut copy = a;
    g.add_pass("w1").write(&mut a, ImageWrite::TransferDst);
    g.add_pass("w2").write(&mut copy, ImageWrite::TransferDst);
    assert!(matches!(
        compile(&g),
        Err(GraphError::StaleWrite {
            version: 0,
            current: 1,
            ..
        })
    ));

    // Exporting a stale version.
    let mut g = GraphDecl::new();
    let mut a = g.create_image(img("A"));
    g.add_pass("w1").write(&mut a, ImageWrite::TransferDst);
    let v1 = a;
    g.add_pass("w2").write(&mut a, ImageWrite::TransferDst);
    g.export_image(v1, ImageState::TRANSFER_SRC);
    assert!(matches!(
        compile(&g),
        Err(GraphError::StaleExport {
            version: 1,
            current: 2,
            ..
        })
    ));

    // Reading a transient nobody wrote.
    let mut g = GraphDecl::new();
    let a = g.create_image(img("A"));
    let mut b = g.create_image(img("B"));
    g.add_pass("r")
        .read(&a, ImageRead::SampledFragment)
        .color_attachment(&mut b, ColorLoad::DontCare);
    assert_eq!(
        compile(&g).unwrap_err(),
        GraphError::ReadBeforeWrite {
            pass: "r".into(),
            resource: "A".into()
        }
    );

    // Two uses of one resource in a pass.
    let mut g = GraphDecl::new();
    let mut a = g.create_image(img("A"));
    g.add_pass("w").write(&mut a, ImageWrite::TransferDst);
    let mut a2 = a;
    g.add_pass("rw")
        .read(&a, ImageRead::SampledFragment)
        .write(&mut a2, ImageWrite::ColorAttachment);
    assert!(matches!(compile(&g), Err(GraphError::DuplicateUse { .. })));

    // Attachments of different sizes.
    let mut g = GraphDecl::new();
    let mut a = g.create_image(img("A"));
    let mut d = g.create_image(ImageInfo::new("D", 32, 32, vk::Format::D32_SFLOAT));
    g.add_pass("p")
        .color_attachment(&mut a, ColorLoad::Clear([0.0; 4]))
        .depth_attachment(&mut d, DepthLoad::Clear(1.0));
    g.export_image(a, ImageState::SHADER_READ);
    assert!(matches!(
        compile(&g),
        Err(GraphError::AttachmentSizeMismatch {
            width: 32,
            expected_width: 64,
            ..
        })
    ));

    // A handle from another graph.
    let mut other = GraphDecl::new();
    for i in 0..3 {
        other.create_image(img(&format!("o{i}")));
    }
    let mut foreign = other.create_image(img("foreign"));
    let mut g = GraphDecl::new();
    g.add_pass("p").write(&mut foreign, ImageWrite::TransferDst);
    assert!(matches!(
        compile(&g),
        Err(GraphError::UnknownResource { resource: 3, .. })
    ));
}

/// A U/V separable blur chain over two ping-ponged images: every hand-off is a RAW barrier
/// (colour write -> fragment sampling) on one image and a WAR barrier (fragment sampling ->
/// colour write) on the other.
#[test]
fn ping_pong_blur_chain() {
    let mut g = GraphDecl::new();
    let mut ping = g.create_image(img("ping"));
    let mut pong = g.create_image(img("pong"));
    g.add_pass("irradiance")
        .color_attachment(&mut ping, ColorLoad::Clear([0.0; 4]));
    for k in 0..2 {
        g.add_pass(format!("blur{k}_u"))
            .read(&ping, ImageRead::SampledFragment)
            .color_attachment(&mut pong, ColorLoad::DontCare);
        g.add_pass(format!("blur{k}_v"))
            .read(&pong, ImageRead::SampledFragment)
            .color_attachment(&mut ping, ColorLoad::DontCare);
    }
    g.export_image(ping, ImageState::SHADER_READ);
    let plan = compile(&g).unwrap();
    assert_eq!(plan.passes.len(), 5);
    let raw = |old| {
        Some((
            COLOR_OUT,
            A::COLOR_ATTACHMENT_WRITE,
            S::FRAGMENT_SHADER,
            A::SHADER_SAMPLED_READ,
            old,
            L::SHADER_READ_ONLY_OPTIMAL,
        ))
    };
    let war = Some((
        S::FRAGMENT_SHADER,
        A::NONE,
        COLOR_OUT,
        A::COLOR_ATTACHMENT_WRITE,
        L::SHADER_READ_ONLY_OPTIMAL,
        L::COLOR_ATTACHMENT_OPTIMAL,
    ));
    let first = Some((
        S::NONE,
        A::NONE,
        COLOR_OUT,
        A::COLOR_ATTACHMENT_WRITE,
        L::UNDEFINED,
        L::COLOR_ATTACHMENT_OPTIMAL,
    ));
    assert_eq!(
        image_barrier(&plan, "blur0_u", ping),
        raw(L::COLOR_ATTACHMENT_OPTIMAL)
    );
    assert_eq!(image_barrier(&plan, "blur0_u", pong), first);
    assert_eq!(
        image_barrier(&plan, "blur0_v", pong),
        raw(L::COLOR_ATTACHMENT_OPTIMAL)
    );
    assert_eq!(image_barrier(&plan, "blur0_v", ping), war);
    assert_eq!(
        image_barrier(&plan, "blur1_u", ping),
        raw(L::COLOR_ATTACHMENT_OPTIMAL)
    );
    assert_eq!(image_barrier(&plan, "blur1_u", pong), war);
    assert_eq!(
        image_barrier(&plan, "blur1_v", pong),
        raw(L::COLOR_ATTACHMENT_OPTIMAL)
    );
    assert_eq!(image_barrier(&plan, "blur1_v", ping), war);
    // Versions: ping written by irradiance, blur0_v, blur1_v.
    assert_eq!(plan.resource(ping).unwrap().last_version, 3);
    assert_eq!(ping.version(), 3);
    // blur1_u waits for blur0_v (wrote ping v2) and blur0_v (read pong, WAR) and blur0_u.
    assert_eq!(plan.pass("blur1_u").unwrap().depends_on, vec![1, 2]);
}

#[test]
fn cache_hits_on_identical_structure_and_misses_on_change() {
    fn build(size: u32, clear: f32, access: ImageRead) -> GraphDecl {
        let mut g = GraphDecl::new();
        let mut a = g.create_image(ImageInfo::new("A", size, size, RGBA16F));
        let mut b = g.create_image(ImageInfo::new("B", size, size, RGBA16F));
        g.add_pass("draw")
            .color_attachment(&mut a, ColorLoad::Clear([clear; 4]));
        g.add_pass("blur")
            .read(&a, access)
            .write(&mut b, ImageWrite::StorageCompute);
        g.export_image(b, ImageState::SHADER_READ);
        g
    }
    let mut cache = GraphCache::new();
    let p1 = cache
        .compile(&build(64, 0.0, ImageRead::SampledCompute))
        .unwrap();
    assert!(!cache.last_was_hit());
    let p2 = cache
        .compile(&build(64, 0.0, ImageRead::SampledCompute))
        .unwrap();
    assert!(cache.last_was_hit());
    assert!(std::sync::Arc::ptr_eq(&p1, &p2));
    // A different clear colour is not structural.
    cache
        .compile(&build(64, 0.5, ImageRead::SampledCompute))
        .unwrap();
    assert!(cache.last_was_hit());
    // A different size or access is.
    let p3 = cache
        .compile(&build(128, 0.0, ImageRead::SampledCompute))
        .unwrap();
    assert!(!cache.last_was_hit());
    assert_ne!(p3.hash, p1.hash);
    cache
        .compile(&build(64, 0.0, ImageRead::StorageCompute))
        .unwrap();
    assert!(!cache.last_was_hit());
    assert_eq!((cache.hits(), cache.misses()), (2, 3));
    // The cached plan is the plan a fresh compile gives.
    assert_eq!(
        *p1,
        compile(&build(64, 0.0, ImageRead::SampledCompute)).unwrap()
    );
}

#[test]
fn text_and_dot_dumps_name_passes_versions_and_barriers() {
    let mut g = GraphDecl::new();
    let mut a = g.create_image(img("A"));
    let mut b = g.create_image(img("B"));
    let mut c = g.create_image(img("C"));
    g.add_pass("clear_a").write(&mut a, ImageWrite::TransferDst);
    g.add_pass("copy")
        .read(&a, ImageRead::TransferSrc)
        .write(&mut b, ImageWrite::TransferDst);
    g.add_pass("extra").write(&mut c, ImageWrite::TransferDst);
    g.export_image(b, ImageState::TRANSFER_SRC);
    let plan = compile(&g).unwrap();
    let text = plan.to_string();
    assert!(text.contains("2 passes, 1 culled, 4 barriers"), "{text}");
    assert!(text.contains("write TransferDst A v0 -> v1"), "{text}");
    assert!(text.contains("read TransferSrc A v1"), "{text}");
    assert!(
        text.contains("barrier A: TRANSFER_DST_OPTIMAL -> TRANSFER_SRC_OPTIMAL"),
        "{text}"
    );
    assert!(text.contains("culled: extra"), "{text}");
    let dot = plan.to_dot();
    assert!(dot.starts_with("digraph render_graph {"), "{dot}");
    assert!(dot.contains("p0 -> r0v1"), "{dot}");
    assert!(dot.contains("r0v1 -> p1"), "{dot}");
    assert!(dot.contains("p2 [shape=box, style=dashed"), "{dot}");
    assert!(dot.contains("r1v1 -> export1"), "{dot}");
}

/// The skin renderer's frame (d'Eon et al. 2007): per light a TSM pass (depth + colour), stretch,
/// irradiance, 6 U/V blur pairs each kept for the final pass, final. No barrier may use the
/// ALL_COMMANDS / MEMORY_* shortcuts, and every barrier's source is either a real earlier use or
/// a first-use transition from UNDEFINED.
#[test]
fn skin_frame_plan_uses_exact_flags() {
    let mut g = GraphDecl::new();
    let n = 256;
    let mut tsm = Vec::new();
    for l in 0..2 {
        let mut depth = g.create_image(ImageInfo::new(
            format!("tsm{l}_depth"),
            n,
            n,
            vk::Format::D32_SFLOAT,
        ));
        let mut dist = g.create_image(ImageInfo::new(
            format!("tsm{l}"),
            n,
            n,
            vk::Format::R32G32_SFLOAT,
        ));
        g.add_pass(format!("tsm{l}"))
            .depth_attachment(&mut depth, DepthLoad::Clear(1.0))
            .color_attachment(&mut dist, ColorLoad::Clear([0.0; 4]));
        tsm.push(dist);
    }
    let mut stretch = g.create_image(ImageInfo::new("stretch", n, n, RGBA16F));
    g.add_pass("stretch")
        .color_attachment(&mut stretch, ColorLoad::Clear([0.0; 4]));
    let mut irr = g.create_image(ImageInfo::new("irradiance", n, n, RGBA16F));
    let mut pass = g.add_pass("irradiance");
    pass.color_attachment(&mut irr, ColorLoad::Clear([0.0; 4]));
    for t in &tsm {
        pass.read(t, ImageRead::SampledFragment);
    }
    let mut blurred = vec![irr];
    let mut tmp = g.create_image(ImageInfo::new("blur_tmp", n, n, RGBA16F));
    for k in 0..6 {
        let mut out = g.create_image(ImageInfo::new(format!("blur{k}"), n, n, RGBA16F));
        let src = *blurred.last().unwrap_or(&irr);
        g.add_pass(format!("blur{k}_u"))
            .read(&src, ImageRead::SampledFragment)
            .read(&stretch, ImageRead::SampledFragment)
            .color_attachment(&mut tmp, ColorLoad::DontCare);
        g.add_pass(format!("blur{k}_v"))
            .read(&tmp, ImageRead::SampledFragment)
            .read(&stretch, ImageRead::SampledFragment)
            .color_attachment(&mut out, ColorLoad::DontCare);
        blurred.push(out);
    }
    let mut target = g.import_image(
        img("target"),
        vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
        ImageState::UNDEFINED,
    );
    let mut final_pass = g.add_pass("final");
    final_pass.color_attachment(&mut target, ColorLoad::Clear([0.0; 4]));
    for b in &blurred {
        final_pass.read(b, ImageRead::SampledFragment);
    }
    for t in &tsm {
        final_pass.read(t, ImageRead::SampledFragment);
    }
    g.export_image(target, ImageState::TRANSFER_SRC);
    let plan = compile(&g).unwrap();
    assert_eq!(plan.passes.len(), 2 + 2 + 12 + 1);
    assert!(plan.culled.is_empty());
    let batches = plan
        .passes
        .iter()
        .map(|p| &p.barriers)
        .chain(std::iter::once(&plan.final_barriers));
    let mut count = 0;
    for batch in batches {
        for b in &batch.images {
            count += 1;
            for st in [b.src_stage, b.dst_stage] {
                assert!(!st.intersects(S::ALL_COMMANDS | S::ALL_GRAPHICS), "{b:?}");
            }
            for ac in [b.src_access, b.dst_access] {
                assert!(!ac.intersects(A::MEMORY_READ | A::MEMORY_WRITE), "{b:?}");
            }
            assert!(
                !b.src_stage.is_empty() || b.old_layout == L::UNDEFINED,
                "{b:?}"
            );
            let depth = plan.resources[b.resource as usize].name.ends_with("_depth");
            let aspect = if depth {
                vk::ImageAspectFlags::DEPTH
            } else {
                vk::ImageAspectFlags::COLOR
            };
            assert_eq!(b.aspect, aspect);
        }
    }
    assert_eq!(count, plan.barrier_count());
    // `stretch` is read by all 12 blur passes in the same layout and stage: one barrier only.
    let stretch_barriers = plan
        .passes
        .iter()
        .filter(|p| p.barriers.image(stretch).is_some())
        .count();
    assert_eq!(stretch_barriers, 2); // its first-use transition + the RAW before blur0_u
}

mod alias;
mod depth;
mod imported;
mod multi_stage;
