//! Imported resources in a read state (issue 13 item 5). The import state says which
//! stages/accesses earlier writes are already visible to; every other read needs a barrier that
//! chains after the one that made them visible (source = those stages, access NONE).

use super::*;

/// What `upload_buffer` leaves a storage buffer in: visible to compute storage reads only.
const COMPUTE_READ: BufferState = BufferState {
    stage: S::COMPUTE_SHADER,
    access: A::SHADER_STORAGE_READ,
};

#[test]
fn imported_buffer_read_by_a_new_stage_gets_a_chained_barrier() {
    let mut g = GraphDecl::new();
    let usage = vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::VERTEX_BUFFER;
    let buf = g.import_buffer(BufferInfo::new("positions", 256), usage, COMPUTE_READ);
    let mut out = g.create_image(img("out"));
    let mut log = g.create_buffer(BufferInfo::new("log", 16));
    g.add_pass("simulate")
        .read(&buf, BufferRead::StorageCompute)
        .write(&mut log, BufferWrite::StorageCompute);
    g.add_pass("draw")
        .read(&buf, BufferRead::Vertex)
        .color_attachment(&mut out, ColorLoad::Clear([0.0; 4]));
    g.export_image(out, ImageState::SHADER_READ);
    g.export_buffer(log, BufferState::NONE);
    let plan = compile(&g).unwrap();
    // The import's own stage/access: already visible, nothing to wait for.
    assert_eq!(buffer_barrier(&plan, "simulate", buf), None);
    // Vertex input is not in the import's visibility: chain from the compute stage.
    assert_eq!(
        buffer_barrier(&plan, "draw", buf),
        Some((
            S::COMPUTE_SHADER,
            A::NONE,
            S::VERTEX_ATTRIBUTE_INPUT,
            A::VERTEX_ATTRIBUTE_READ
        ))
    );
}

#[test]
fn imported_image_sampled_by_a_new_stage_gets_a_chained_barrier() {
    let mut g = GraphDecl::new();
    let usage = vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST;
    // Left by `upload_image`: sampled-ready for fragment and compute shaders.
    let tex = g.import_image(img("displacement"), usage, ImageState::SHADER_READ);
    let mut out = g.create_image(img("out"));
    let mut out2 = g.create_image(img("out2"));
    g.add_pass("displace")
        .read(&tex, ImageRead::SampledVertex)
        .color_attachment(&mut out, ColorLoad::Clear([0.0; 4]));
    g.add_pass("shade")
        .read(&tex, ImageRead::SampledFragment)
        .color_attachment(&mut out2, ColorLoad::Clear([0.0; 4]));
    g.export_image(out, ImageState::SHADER_READ);
    g.export_image(out2, ImageState::SHADER_READ);
    let plan = compile(&g).unwrap();
    assert_eq!(
        image_barrier(&plan, "displace", tex),
        Some((
            S::FRAGMENT_SHADER | S::COMPUTE_SHADER,
            A::NONE,
            S::VERTEX_SHADER,
            A::SHADER_SAMPLED_READ,
            L::SHADER_READ_ONLY_OPTIMAL,
            L::SHADER_READ_ONLY_OPTIMAL
        ))
    );
    // Fragment sampling was in the import's visibility from the start.
    assert_eq!(image_barrier(&plan, "shade", tex), None);
    // Left where it was, now also read by the vertex stage (a later writer waits for it).
    assert_eq!(
        plan.resource(tex).unwrap().final_state,
        FinalState::Image(ImageState {
            layout: L::SHADER_READ_ONLY_OPTIMAL,
            stage: S::VERTEX_SHADER | S::FRAGMENT_SHADER | S::COMPUTE_SHADER,
            access: A::SHADER_SAMPLED_READ
        })
    );
}

/// A storage read covers neither a sampled read nor a different stage; an access the import
/// does not name (SAMPLED vs STORAGE) needs the barrier too.
#[test]
fn imported_read_state_covers_only_its_own_accesses() {
    let mut g = GraphDecl::new();
    let usage = vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::UNIFORM_BUFFER;
    let buf = g.import_buffer(BufferInfo::new("params", 64), usage, COMPUTE_READ);
    let mut log = g.create_buffer(BufferInfo::new("log", 16));
    g.add_pass("uniform_compute")
        .read(&buf, BufferRead::UniformCompute)
        .write(&mut log, BufferWrite::StorageCompute);
    g.export_buffer(log, BufferState::NONE);
    let plan = compile(&g).unwrap();
    assert_eq!(
        buffer_barrier(&plan, "uniform_compute", buf),
        Some((
            S::COMPUTE_SHADER,
            A::NONE,
            S::COMPUTE_SHADER,
            A::UNIFORM_READ
        ))
    );
}
