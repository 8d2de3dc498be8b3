//! A pass using one resource in several ways (issue 13 item 10): a uniform buffer read by the
//! vertex and the fragment stage, a depth image tested read-only and sampled in the same pass.
//! The declared reads are kept as declared (dumps, `PlannedUse`); the planner merges them into
//! one use whose stage and access masks are their union, so one barrier covers them all.

use super::*;

#[test]
fn a_uniform_read_by_two_stages_gets_one_barrier_for_both() {
    let mut g = GraphDecl::new();
    let mut ubo = g.create_buffer(BufferInfo::new("params", 256));
    let mut out = g.create_image(img("out"));
    let mut log = g.create_buffer(BufferInfo::new("log", 16));
    g.add_pass("params")
        .write(&mut ubo, BufferWrite::TransferDst);
    g.add_pass("draw")
        .read(&ubo, BufferRead::UniformVertex)
        .read(&ubo, BufferRead::UniformFragment)
        .color_attachment(&mut out, ColorLoad::Clear([0.0; 4]));
    g.add_pass("reduce")
        .read(&ubo, BufferRead::UniformCompute)
        .write(&mut log, BufferWrite::StorageCompute);
    g.add_pass("refill")
        .write(&mut ubo, BufferWrite::TransferDst);
    g.export_image(out, ImageState::SHADER_READ);
    g.export_buffer(log, BufferState::NONE);
    g.export_buffer(ubo, BufferState::NONE);
    let plan = compile(&g).unwrap();
    let draw = plan.pass("draw").unwrap();
    assert_eq!(draw.barriers.buffers.len(), 1);
    assert_eq!(
        buffer_barrier(&plan, "draw", ubo),
        Some((
            S::TRANSFER,
            A::TRANSFER_WRITE,
            S::VERTEX_SHADER | S::FRAGMENT_SHADER,
            A::UNIFORM_READ
        ))
    );
    // Both declared reads stay visible in the plan.
    assert_eq!(
        draw.uses.iter().filter(|u| u.resource == ubo.id()).count(),
        2
    );
    // Visible to vertex and fragment already; the compute read chains after them.
    assert_eq!(
        buffer_barrier(&plan, "reduce", ubo),
        Some((
            S::VERTEX_SHADER | S::FRAGMENT_SHADER,
            A::NONE,
            S::COMPUTE_SHADER,
            A::UNIFORM_READ
        ))
    );
    // The overwrite waits for all three readers.
    assert_eq!(
        buffer_barrier(&plan, "refill", ubo),
        Some((
            S::VERTEX_SHADER | S::FRAGMENT_SHADER | S::COMPUTE_SHADER,
            A::NONE,
            S::TRANSFER,
            A::TRANSFER_WRITE
        ))
    );
    assert_eq!(
        plan.buffer_usage(ubo),
        vk::BufferUsageFlags::UNIFORM_BUFFER | vk::BufferUsageFlags::TRANSFER_DST
    );
}

#[test]
fn a_depth_image_tested_read_only_and_sampled_in_one_pass() {
    let mut g = GraphDecl::new();
    let mut depth = g.create_image(ImageInfo::new("depth", 64, 64, vk::Format::D32_SFLOAT));
    let mut out = g.create_image(img("out"));
    g.add_pass("prepass")
        .depth_attachment(&mut depth, DepthLoad::Clear(1.0));
    g.add_pass("decals")
        .depth_attachment_read_only(&depth)
        .read(&depth, ImageRead::SampledFragment)
        .color_attachment(&mut out, ColorLoad::Clear([0.0; 4]));
    g.export_image(out, ImageState::SHADER_READ);
    let plan = compile(&g).unwrap();
    let decals = plan.pass("decals").unwrap();
    assert_eq!(
        decals
            .barriers
            .images
            .iter()
            .filter(|b| b.resource == depth.id())
            .count(),
        1
    );
    assert_eq!(
        image_barrier(&plan, "decals", depth),
        Some((
            DEPTH_TESTS,
            A::DEPTH_STENCIL_ATTACHMENT_WRITE,
            DEPTH_TESTS | S::FRAGMENT_SHADER,
            A::DEPTH_STENCIL_ATTACHMENT_READ | A::SHADER_SAMPLED_READ,
            L::ATTACHMENT_OPTIMAL,
            L::READ_ONLY_OPTIMAL
        ))
    );
    assert_eq!(
        decals.depth_attachment,
        Some((depth.id(), LoadKind::ReadOnly))
    );
    assert_eq!(
        plan.image_usage(depth),
        vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::SAMPLED
    );
}

#[test]
fn several_uses_in_one_pass_must_be_reads_in_one_layout() {
    // A write and another use of the same resource: a feedback loop, not a merge.
    let mut g = GraphDecl::new();
    let mut a = g.create_image(img("A"));
    g.add_pass("w").write(&mut a, ImageWrite::TransferDst);
    let before = a;
    g.add_pass("rw")
        .read(&before, ImageRead::SampledFragment)
        .color_attachment(&mut a, ColorLoad::DontCare);
    g.export_image(a, ImageState::SHADER_READ);
    assert!(matches!(
        compile(&g),
        Err(GraphError::DuplicateUse { ref pass, ref resource }) if pass == "rw" && resource == "A"
    ));

    // Two reads that need different layouts cannot be one use.
    let mut g = GraphDecl::new();
    let mut a = g.create_image(img("A"));
    let mut b = g.create_image(img("B"));
    g.add_pass("w").write(&mut a, ImageWrite::TransferDst);
    g.add_pass("r")
        .read(&a, ImageRead::SampledFragment)
        .read(&a, ImageRead::TransferSrc)
        .write(&mut b, ImageWrite::TransferDst);
    g.export_image(b, ImageState::TRANSFER_SRC);
    match compile(&g) {
        Err(GraphError::ConflictingLayouts {
            pass,
            resource,
            first,
            second,
        }) => {
            assert_eq!((pass.as_str(), resource.as_str()), ("r", "A"));
            assert_eq!(
                (first, second),
                (L::SHADER_READ_ONLY_OPTIMAL, L::TRANSFER_SRC_OPTIMAL)
            );
        }
        other => panic!("expected ConflictingLayouts, got {other:?}"),
    }

    // The same read declared twice is just that read.
    let mut g = GraphDecl::new();
    let mut a = g.create_image(img("A"));
    let mut b = g.create_image(img("B"));
    g.add_pass("w").write(&mut a, ImageWrite::TransferDst);
    g.add_pass("r")
        .read(&a, ImageRead::TransferSrc)
        .read(&a, ImageRead::TransferSrc)
        .write(&mut b, ImageWrite::TransferDst);
    g.export_image(b, ImageState::TRANSFER_SRC);
    let plan = compile(&g).unwrap();
    assert_eq!(
        image_barrier(&plan, "r", a),
        Some((
            S::TRANSFER,
            A::TRANSFER_WRITE,
            S::TRANSFER,
            A::TRANSFER_READ,
            L::TRANSFER_DST_OPTIMAL,
            L::TRANSFER_SRC_OPTIMAL
        ))
    );
}
