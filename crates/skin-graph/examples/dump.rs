//! Prints the compiled plan of a small shadow + irradiance + U/V blur graph, as text and DOT:
//! `cargo run -p skin-graph --example dump`.

use skin_graph::vk;
use skin_graph::*;

fn main() -> Result<(), GraphError> {
    let mut g = GraphDecl::new();
    let f16 = vk::Format::R16G16B16A16_SFLOAT;
    let mut shadow = g.create_image(ImageInfo::new("shadow", 256, 256, vk::Format::D32_SFLOAT));
    let mut irr = g.create_image(ImageInfo::new("irradiance", 256, 256, f16));
    let mut tmp = g.create_image(ImageInfo::new("tmp", 256, 256, f16));
    let mut blur = g.create_image(ImageInfo::new("blur", 256, 256, f16));
    g.add_pass("shadow")
        .depth_attachment(&mut shadow, DepthLoad::Clear(1.0));
    g.add_pass("irradiance")
        .read(&shadow, ImageRead::SampledFragment)
        .color_attachment(&mut irr, ColorLoad::Clear([0.0; 4]));
    g.add_pass("blur_u")
        .read(&irr, ImageRead::SampledCompute)
        .write(&mut tmp, ImageWrite::StorageCompute);
    g.add_pass("blur_v")
        .read(&tmp, ImageRead::SampledCompute)
        .write(&mut blur, ImageWrite::StorageCompute);
    g.export_image(blur, ImageState::SHADER_READ);
    let plan = compile(&g)?;
    println!("{plan}");
    println!("{}", plan.to_dot());
    Ok(())
}
