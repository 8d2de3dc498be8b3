//! Small bridges between `skin_shaders::interface` programs and `skin_vk` pipelines: pipeline creation
//! from a [`Program`], and pushing a pass's descriptors in one call.

use skin_shaders::interface::{DescriptorKind as Kind, Program};
use skin_vk::{
    vk, Buffer, ComputePipelineDesc, Context, DescriptorBinding, DescriptorKind,
    GraphicsPipelineDesc, Pipeline, VkError,
};

use crate::mesh::Vertex;

/// Render targets and fixed-function state of a graphics program.
#[derive(Clone, Copy, Debug)]
pub struct GraphicsTargets<'a> {
    pub color_formats: &'a [vk::Format],
    pub depth_format: Option<vk::Format>,
    pub cull: vk::CullModeFlags,
    pub conservative_raster: bool,
}

fn stage_of(module: &str) -> vk::ShaderStageFlags {
    match skin_shaders::shader(module).map(|s| s.stage) {
        Ok(skin_shaders::Stage::Vertex) => vk::ShaderStageFlags::VERTEX,
        Ok(skin_shaders::Stage::Fragment) => vk::ShaderStageFlags::FRAGMENT,
        _ => vk::ShaderStageFlags::COMPUTE,
    }
}

/// The program's bindings as `skin_vk` wants them, visible to every stage of the program.
fn bindings(program: &Program) -> Vec<DescriptorBinding> {
    let stages = program
        .modules
        .iter()
        .fold(vk::ShaderStageFlags::empty(), |s, m| s | stage_of(m));
    program
        .bindings
        .iter()
        .map(|b| DescriptorBinding {
            binding: b.binding,
            count: b.count,
            kind: match b.kind {
                Kind::SampledImage => DescriptorKind::SampledImage,
                Kind::StorageImage => DescriptorKind::StorageImage,
                Kind::UniformBuffer => DescriptorKind::UniformBuffer,
                Kind::StorageBuffer => DescriptorKind::StorageBuffer,
            },
            stages,
        })
        .collect()
}

fn spirv(module: &str) -> Result<&'static [u32], VkError> {
    skin_shaders::shader(module)
        .map(|s| s.spirv)
        .map_err(|e| VkError::InvalidParameter {
            param: "shader",
            reason: e.to_string(),
        })
}

/// A graphics pipeline for a vertex + fragment program that reads [`Vertex`] meshes.
pub fn graphics_pipeline(
    ctx: &Context,
    program: &Program,
    t: GraphicsTargets,
) -> Result<Pipeline, VkError> {
    let [vs, fs] = program.modules else {
        return Err(VkError::InvalidParameter {
            param: "program",
            reason: format!("{} is not vertex + fragment", program.name),
        });
    };
    let attributes: Vec<(u32, vk::Format, u32)> = Vertex::ATTRIBUTES
        .iter()
        .map(|a| {
            let format = match a.components {
                2 => vk::Format::R32G32_SFLOAT,
                3 => vk::Format::R32G32B32_SFLOAT,
                _ => vk::Format::R32G32B32A32_SFLOAT,
            };
            (a.location, format, a.offset)
        })
        .collect();
    let bindings = bindings(program);
    ctx.create_graphics_pipeline(&GraphicsPipelineDesc {
        name: program.name,
        vertex_spirv: spirv(vs)?,
        fragment_spirv: spirv(fs)?,
        bindings: &bindings,
        push_constant_bytes: program.push_constant_bytes,
        vertex_stride: Vertex::STRIDE,
        vertex_attributes: &attributes,
        color_formats: t.color_formats,
        depth_format: t.depth_format,
        cull: t.cull,
        depth_test: t.depth_format.is_some(),
        depth_write: t.depth_format.is_some(),
        blend_additive: false,
        conservative_raster: t.conservative_raster,
    })
}

/// A compute pipeline for a one-module program.
pub fn compute_pipeline(ctx: &Context, program: &Program) -> Result<Pipeline, VkError> {
    let [cs] = program.modules else {
        return Err(VkError::InvalidParameter {
            param: "program",
            reason: format!("{} is not one compute module", program.name),
        });
    };
    let bindings = bindings(program);
    ctx.create_compute_pipeline(&ComputePipelineDesc {
        name: program.name,
        spirv: spirv(cs)?,
        bindings: &bindings,
        push_constant_bytes: program.push_constant_bytes,
    })
}

/// One descriptor of a pass.
pub enum Bind<'a> {
    Uniform(&'a Buffer),
    /// Image views sampled through `sampler`, in SHADER_READ_ONLY_OPTIMAL (one per array element).
    Sampled(&'a [vk::ImageView], vk::Sampler),
    /// A storage image in GENERAL layout.
    Storage(vk::ImageView),
}

/// Binds `pipeline` and pushes its set-0 descriptors: `binds[i]` goes to binding `i` (all bindings of
/// the program, in order).
pub fn bind(ctx: &Context, cmd: vk::CommandBuffer, pipeline: &Pipeline, binds: &[Bind]) {
    let image_infos: Vec<Vec<vk::DescriptorImageInfo>> = binds
        .iter()
        .map(|b| match b {
            Bind::Sampled(views, sampler) => views
                .iter()
                .map(|&v| vk::DescriptorImageInfo {
                    sampler: *sampler,
                    image_view: v,
                    image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                })
                .collect(),
            Bind::Storage(view) => vec![vk::DescriptorImageInfo {
                sampler: vk::Sampler::null(),
                image_view: *view,
                image_layout: vk::ImageLayout::GENERAL,
            }],
            Bind::Uniform(_) => Vec::new(),
        })
        .collect();
    let buffer_infos: Vec<[vk::DescriptorBufferInfo; 1]> = binds
        .iter()
        .map(|b| match b {
            Bind::Uniform(buf) => [vk::DescriptorBufferInfo {
                buffer: buf.raw,
                offset: 0,
                range: vk::WHOLE_SIZE,
            }],
            _ => [vk::DescriptorBufferInfo::default()],
        })
        .collect();
    let writes: Vec<vk::WriteDescriptorSet> = binds
        .iter()
        .enumerate()
        .map(|(i, b)| {
            let w = vk::WriteDescriptorSet::default().dst_binding(i as u32);
            match b {
                Bind::Uniform(_) => w
                    .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                    .buffer_info(&buffer_infos[i]),
                Bind::Sampled(..) => w
                    .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                    .image_info(&image_infos[i]),
                Bind::Storage(_) => w
                    .descriptor_type(vk::DescriptorType::STORAGE_IMAGE)
                    .image_info(&image_infos[i]),
            }
        })
        .collect();
    // SAFETY: `cmd` is recording; the pipeline and every view/buffer/sampler are live objects of this
    // device that outlive the command buffer's execution (the caller waits on the frame fence).
    unsafe {
        ctx.device()
            .cmd_bind_pipeline(cmd, pipeline.bind_point, pipeline.raw);
        if !writes.is_empty() {
            ctx.push_descriptor().cmd_push_descriptor_set(
                cmd,
                pipeline.bind_point,
                pipeline.layout,
                0,
                &writes,
            );
        }
    }
}

/// Pushes `bytes` as the pipeline's push constants.
pub fn push_constants(ctx: &Context, cmd: vk::CommandBuffer, pipeline: &Pipeline, bytes: &[u8]) {
    // SAFETY: `cmd` is recording with `pipeline` bound; `bytes` fits the pipeline's push range
    // (sizes come from the same `Program` the reflection test checks).
    unsafe {
        ctx.device().cmd_push_constants(
            cmd,
            pipeline.layout,
            pipeline.push_constant_stages,
            0,
            bytes,
        )
    };
}

/// Dispatches 8x8 workgroups over a `width x height` image.
pub fn dispatch_2d(ctx: &Context, cmd: vk::CommandBuffer, width: u32, height: u32) {
    // SAFETY: `cmd` is recording with a compute pipeline bound and its descriptors pushed.
    unsafe {
        ctx.device()
            .cmd_dispatch(cmd, width.div_ceil(8), height.div_ceil(8), 1)
    };
}
