//! Graphics (dynamic rendering) and compute pipelines over one push-descriptor set.

use std::ffi::CStr;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use ash::vk;

use crate::context::{Context, ObjectKind};
use crate::error::VkError;
use crate::faults::FaultKind;
use crate::format::has_stencil;

/// One binding of descriptor set 0; `count` > 1 for arrays (`sampler2D tsm[4]`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct DescriptorBinding {
    pub binding: u32,
    pub kind: DescriptorKind,
    /// Descriptor count (array length), at least 1.
    pub count: u32,
    pub stages: vk::ShaderStageFlags,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DescriptorKind {
    /// Combined image sampler.
    SampledImage,
    StorageImage,
    UniformBuffer,
    StorageBuffer,
}

impl DescriptorKind {
    pub fn vk_type(self) -> vk::DescriptorType {
        match self {
            DescriptorKind::SampledImage => vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
            DescriptorKind::StorageImage => vk::DescriptorType::STORAGE_IMAGE,
            DescriptorKind::UniformBuffer => vk::DescriptorType::UNIFORM_BUFFER,
            DescriptorKind::StorageBuffer => vk::DescriptorType::STORAGE_BUFFER,
        }
    }
}

/// A graphics pipeline for dynamic rendering: triangle lists, counter-clockwise front faces,
/// dynamic viewport and scissor, depth compare `LESS_OR_EQUAL`, vertex buffer binding 0.
#[derive(Clone, Copy, Debug)]
pub struct GraphicsPipelineDesc<'a> {
    pub name: &'a str,
    pub vertex_spirv: &'a [u32],
    pub fragment_spirv: &'a [u32],
    pub bindings: &'a [DescriptorBinding],
    /// Size of the push-constant block (0: none), visible to vertex and fragment stages.
    pub push_constant_bytes: u32,
    /// 0 with no attributes: no vertex input (e.g. a full-screen triangle from `gl_VertexIndex`).
    pub vertex_stride: u32,
    /// `(location, format, offset)` in binding 0.
    pub vertex_attributes: &'a [(u32, vk::Format, u32)],
    pub color_formats: &'a [vk::Format],
    pub depth_format: Option<vk::Format>,
    pub cull: vk::CullModeFlags,
    pub depth_test: bool,
    pub depth_write: bool,
    /// `ONE + ONE` colour and alpha blending on every attachment (accumulation passes).
    pub blend_additive: bool,
    /// Overestimating conservative rasterization; ignored when unsupported.
    pub conservative_raster: bool,
    /// Specialization constants of both stages: `constant_id = i` is `specialization[i]`.
    pub specialization: &'a [u32],
}

/// A compute pipeline (entry point `main`).
#[derive(Clone, Copy, Debug)]
pub struct ComputePipelineDesc<'a> {
    pub name: &'a str,
    pub spirv: &'a [u32],
    pub bindings: &'a [DescriptorBinding],
    pub push_constant_bytes: u32,
    /// Specialization constants: `constant_id = i` is `specialization[i]`.
    pub specialization: &'a [u32],
}

/// `values` as specialization constants `constant_id = i`, 4 bytes each (a 32-bit int, uint or
/// bool constant; a bool is false for 0): the map entries and the data they point into.
fn specialization(values: &[u32]) -> (Vec<vk::SpecializationMapEntry>, Vec<u8>) {
    let entries = (0..values.len() as u32)
        .map(|i| vk::SpecializationMapEntry {
            constant_id: i,
            offset: 4 * i,
            size: 4,
        })
        .collect();
    (
        entries,
        values.iter().flat_map(|v| v.to_ne_bytes()).collect(),
    )
}

/// A pipeline with its layout: set 0 is a push-descriptor set, plus one push-constant range
/// at offset 0 covering every stage the pipeline has.
#[derive(Debug)]
pub struct Pipeline {
    pub raw: vk::Pipeline,
    pub layout: vk::PipelineLayout,
    pub set_layout: vk::DescriptorSetLayout,
    pub bind_point: vk::PipelineBindPoint,
    /// Stages of the push-constant range (what `cmd_push_constants` must be given).
    pub push_constant_stages: vk::ShaderStageFlags,
}

const ENTRY: &CStr = c"main";

/// Counts of [`Context::pipeline_creation`].
#[derive(Debug, Default)]
pub(crate) struct PipelineStats {
    created: AtomicU64,
    nanos: AtomicU64,
}

/// How many pipelines a context created and the wall time its `vkCreate*Pipelines` calls took
/// (on lavapipe a small part of the startup: `docs/skin-vk-api.md`, "Pipeline cache").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PipelineCreation {
    pub pipelines: u64,
    pub time: Duration,
}

/// The context's pipeline cache, empty; null if the driver cannot make one (creating pipelines
/// without a cache gives the same pipelines).
pub(crate) fn create_pipeline_cache(device: &ash::Device) -> vk::PipelineCache {
    let info = vk::PipelineCacheCreateInfo::default();
    // SAFETY: valid create info with no initial data; the device is live.
    unsafe { device.create_pipeline_cache(&info, None) }.unwrap_or(vk::PipelineCache::null())
}

impl Context {
    fn shader_module(&self, name: &str, spirv: &[u32]) -> Result<vk::ShaderModule, VkError> {
        if spirv.is_empty() || spirv[0] != 0x0723_0203 {
            return Err(VkError::InvalidParameter {
                param: "spirv",
                reason: format!("{name}: not SPIR-V (missing magic number 0x07230203)"),
            });
        }
        let info = vk::ShaderModuleCreateInfo::default().code(spirv);
        let m = self.create("vkCreateShaderModule", name, || {
            // SAFETY: `spirv` starts with the SPIR-V magic; the layer validates the rest.
            unsafe { self.device.create_shader_module(&info, None) }
        })?;
        self.set_name(m, name);
        Ok(m)
    }

    /// Set layout (push descriptors) and pipeline layout, both tracked and named.
    fn layouts(
        &self,
        name: &str,
        bindings: &[DescriptorBinding],
        push_constant_bytes: u32,
        stages: vk::ShaderStageFlags,
    ) -> Result<(vk::DescriptorSetLayout, vk::PipelineLayout), VkError> {
        if push_constant_bytes % 4 != 0 || push_constant_bytes > self.info.max_push_constants_size {
            return Err(VkError::InvalidParameter {
                param: "push_constant_bytes",
                reason: format!(
                    "{name}: {push_constant_bytes} must be a multiple of 4 and <= {}",
                    self.info.max_push_constants_size
                ),
            });
        }
        if bindings.len() as u32 > self.info.max_push_descriptors {
            return Err(VkError::InvalidParameter {
                param: "bindings",
                reason: format!(
                    "{name}: {} bindings exceed maxPushDescriptors {}",
                    bindings.len(),
                    self.info.max_push_descriptors
                ),
            });
        }
        let vk_bindings: Vec<_> = bindings
            .iter()
            .map(|b| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(b.binding)
                    .descriptor_type(b.kind.vk_type())
                    .descriptor_count(b.count.max(1))
                    .stage_flags(b.stages)
            })
            .collect();
        let set_info = vk::DescriptorSetLayoutCreateInfo::default()
            .flags(vk::DescriptorSetLayoutCreateFlags::PUSH_DESCRIPTOR_KHR)
            .bindings(&vk_bindings);
        let set_layout_name = format!("{name} set layout");
        let set_layout = self.create("vkCreateDescriptorSetLayout", &set_layout_name, || {
            // SAFETY: valid create info; push descriptors are enabled on this device.
            unsafe { self.device.create_descriptor_set_layout(&set_info, None) }
        })?;
        let set_layouts = [set_layout];
        let ranges = [vk::PushConstantRange {
            stage_flags: stages,
            offset: 0,
            size: push_constant_bytes,
        }];
        let mut layout_info = vk::PipelineLayoutCreateInfo::default().set_layouts(&set_layouts);
        if push_constant_bytes > 0 {
            layout_info = layout_info.push_constant_ranges(&ranges);
        }
        let layout_name = format!("{name} layout");
        let layout = self.create("vkCreatePipelineLayout", &layout_name, || {
            // SAFETY: valid create info referencing the live set layout.
            unsafe { self.device.create_pipeline_layout(&layout_info, None) }
        });
        match layout {
            Ok(layout) => {
                self.track(
                    ObjectKind::DescriptorSetLayout,
                    set_layout,
                    &set_layout_name,
                );
                self.track(ObjectKind::PipelineLayout, layout, &layout_name);
                Ok((set_layout, layout))
            }
            Err(e) => {
                // SAFETY: unused set layout.
                unsafe { self.device.destroy_descriptor_set_layout(set_layout, None) };
                Err(e)
            }
        }
    }

    fn destroy_layouts(&self, set_layout: vk::DescriptorSetLayout, layout: vk::PipelineLayout) {
        self.untrack(ObjectKind::PipelineLayout, layout);
        self.untrack(ObjectKind::DescriptorSetLayout, set_layout);
        // SAFETY: no pipeline using them is pending (caller's contract).
        unsafe {
            self.device.destroy_pipeline_layout(layout, None);
            self.device.destroy_descriptor_set_layout(set_layout, None);
        }
    }

    /// Tracks a freshly created pipeline, or frees its layouts when creation failed.
    #[allow(clippy::too_many_arguments)]
    fn pipeline_created(
        &self,
        created: Result<Vec<vk::Pipeline>, (Vec<vk::Pipeline>, vk::Result)>,
        name: &str,
        layout: vk::PipelineLayout,
        set_layout: vk::DescriptorSetLayout,
        bind_point: vk::PipelineBindPoint,
        stages: vk::ShaderStageFlags,
        call: &'static str,
    ) -> Result<Pipeline, VkError> {
        match created {
            Ok(p) => {
                self.track(ObjectKind::Pipeline, p[0], name);
                Ok(Pipeline {
                    raw: p[0],
                    layout,
                    set_layout,
                    bind_point,
                    push_constant_stages: stages,
                })
            }
            Err((_, result)) => {
                self.destroy_layouts(set_layout, layout);
                Err(VkError::Call {
                    call,
                    object: name.to_owned(),
                    result,
                })
            }
        }
    }

    pub fn create_compute_pipeline(&self, d: &ComputePipelineDesc) -> Result<Pipeline, VkError> {
        let stages = vk::ShaderStageFlags::COMPUTE;
        let module = self.shader_module(&format!("{} cs", d.name), d.spirv)?;
        let layouts = self.layouts(d.name, d.bindings, d.push_constant_bytes, stages);
        let (set_layout, layout) = match layouts {
            Ok(l) => l,
            Err(e) => {
                // SAFETY: unused module.
                unsafe { self.device.destroy_shader_module(module, None) };
                return Err(e);
            }
        };
        let (entries, data) = specialization(d.specialization);
        let specialization = vk::SpecializationInfo::default()
            .map_entries(&entries)
            .data(&data);
        let info = [vk::ComputePipelineCreateInfo::default()
            .stage(
                vk::PipelineShaderStageCreateInfo::default()
                    .stage(vk::ShaderStageFlags::COMPUTE)
                    .module(module)
                    .name(ENTRY)
                    .specialization_info(&specialization),
            )
            .layout(layout)];
        let call = "vkCreateComputePipelines";
        let r = match self.fault_point(FaultKind::Object, call, d.name) {
            Err(e) => Err((Vec::new(), e)),
            // SAFETY: valid create info; module and layout are live; the context's cache is
            // null or live until teardown (and internally synchronised).
            Ok(()) => self.timed_creation(|| unsafe {
                self.device
                    .create_compute_pipelines(self.pipeline_cache, &info, None)
            }),
        };
        // SAFETY: modules are not needed after pipeline creation.
        unsafe { self.device.destroy_shader_module(module, None) };
        self.pipeline_created(
            r,
            d.name,
            layout,
            set_layout,
            vk::PipelineBindPoint::COMPUTE,
            stages,
            call,
        )
    }

    pub fn create_graphics_pipeline(&self, d: &GraphicsPipelineDesc) -> Result<Pipeline, VkError> {
        let stages = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
        let vs = self.shader_module(&format!("{} vs", d.name), d.vertex_spirv)?;
        let fs = match self.shader_module(&format!("{} fs", d.name), d.fragment_spirv) {
            Ok(m) => m,
            Err(e) => {
                // SAFETY: unused module.
                unsafe { self.device.destroy_shader_module(vs, None) };
                return Err(e);
            }
        };
        let destroy_modules = || {
            // SAFETY: modules are not needed after pipeline creation (or on failure).
            unsafe {
                self.device.destroy_shader_module(vs, None);
                self.device.destroy_shader_module(fs, None);
            }
        };
        let (set_layout, layout) =
            match self.layouts(d.name, d.bindings, d.push_constant_bytes, stages) {
                Ok(l) => l,
                Err(e) => {
                    destroy_modules();
                    return Err(e);
                }
            };
        let (entries, data) = specialization(d.specialization);
        let specialization = vk::SpecializationInfo::default()
            .map_entries(&entries)
            .data(&data);
        let shader_stages = [
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::VERTEX)
                .module(vs)
                .name(ENTRY)
                .specialization_info(&specialization),
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::FRAGMENT)
                .module(fs)
                .name(ENTRY)
                .specialization_info(&specialization),
        ];
        let vb = [vk::VertexInputBindingDescription {
            binding: 0,
            stride: d.vertex_stride,
            input_rate: vk::VertexInputRate::VERTEX,
        }];
        let attrs: Vec<_> = d
            .vertex_attributes
            .iter()
            .map(
                |&(location, format, offset)| vk::VertexInputAttributeDescription {
                    location,
                    binding: 0,
                    format,
                    offset,
                },
            )
            .collect();
        let mut vertex_input = vk::PipelineVertexInputStateCreateInfo::default();
        if d.vertex_stride > 0 || !attrs.is_empty() {
            vertex_input = vertex_input
                .vertex_binding_descriptions(&vb)
                .vertex_attribute_descriptions(&attrs);
        }
        let input_assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
            .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
        let viewport = vk::PipelineViewportStateCreateInfo::default()
            .viewport_count(1)
            .scissor_count(1);
        let mut conservative = vk::PipelineRasterizationConservativeStateCreateInfoEXT::default()
            .conservative_rasterization_mode(vk::ConservativeRasterizationModeEXT::OVERESTIMATE);
        let mut raster = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            .cull_mode(d.cull)
            .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
            .line_width(1.0);
        if d.conservative_raster && self.info.conservative_raster {
            raster = raster.push_next(&mut conservative);
        }
        let multisample = vk::PipelineMultisampleStateCreateInfo::default()
            .rasterization_samples(vk::SampleCountFlags::TYPE_1);
        let depth = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(d.depth_test)
            .depth_write_enable(d.depth_write)
            .depth_compare_op(vk::CompareOp::LESS_OR_EQUAL);
        let attachment = if d.blend_additive {
            vk::PipelineColorBlendAttachmentState::default()
                .blend_enable(true)
                .src_color_blend_factor(vk::BlendFactor::ONE)
                .dst_color_blend_factor(vk::BlendFactor::ONE)
                .color_blend_op(vk::BlendOp::ADD)
                .src_alpha_blend_factor(vk::BlendFactor::ONE)
                .dst_alpha_blend_factor(vk::BlendFactor::ONE)
                .alpha_blend_op(vk::BlendOp::ADD)
        } else {
            vk::PipelineColorBlendAttachmentState::default()
        }
        .color_write_mask(vk::ColorComponentFlags::RGBA);
        let attachments = vec![attachment; d.color_formats.len()];
        let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&attachments);
        let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
        let depth_format = d.depth_format.unwrap_or(vk::Format::UNDEFINED);
        let stencil_format = match d.depth_format {
            Some(f) if has_stencil(f) => f,
            _ => vk::Format::UNDEFINED,
        };
        let mut rendering = vk::PipelineRenderingCreateInfo::default()
            .color_attachment_formats(d.color_formats)
            .depth_attachment_format(depth_format)
            .stencil_attachment_format(stencil_format);
        let info = [vk::GraphicsPipelineCreateInfo::default()
            .stages(&shader_stages)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&input_assembly)
            .viewport_state(&viewport)
            .rasterization_state(&raster)
            .multisample_state(&multisample)
            .depth_stencil_state(&depth)
            .color_blend_state(&blend)
            .dynamic_state(&dynamic)
            .layout(layout)
            .push_next(&mut rendering)];
        let call = "vkCreateGraphicsPipelines";
        let r = match self.fault_point(FaultKind::Object, call, d.name) {
            Err(e) => Err((Vec::new(), e)),
            // SAFETY: every pointer in `info` references locals alive across the call; dynamic
            // rendering is enabled so no render pass is needed; the context's cache is null or
            // live until teardown (and internally synchronised).
            Ok(()) => self.timed_creation(|| unsafe {
                self.device
                    .create_graphics_pipelines(self.pipeline_cache, &info, None)
            }),
        };
        destroy_modules();
        self.pipeline_created(
            r,
            d.name,
            layout,
            set_layout,
            vk::PipelineBindPoint::GRAPHICS,
            stages,
            call,
        )
    }

    /// Runs one `vkCreate*Pipelines` call and adds its wall time to [`Context::pipeline_creation`].
    fn timed_creation<T>(&self, create: impl FnOnce() -> T) -> T {
        let start = Instant::now();
        let r = create();
        let nanos = u64::try_from(start.elapsed().as_nanos()).unwrap_or(u64::MAX);
        self.pipeline_stats.created.fetch_add(1, Ordering::Relaxed);
        self.pipeline_stats
            .nanos
            .fetch_add(nanos, Ordering::Relaxed);
        r
    }

    /// Pipelines this context has created so far and the wall time their creation calls took.
    pub fn pipeline_creation(&self) -> PipelineCreation {
        PipelineCreation {
            pipelines: self.pipeline_stats.created.load(Ordering::Relaxed),
            time: Duration::from_nanos(self.pipeline_stats.nanos.load(Ordering::Relaxed)),
        }
    }

    /// The context's pipeline cache as `vkGetPipelineCacheData` returns it: the
    /// `VkPipelineCacheHeaderVersionOne` header (size, version, vendor, device, cache UUID), then
    /// what the driver keeps. Empty when the context has no cache.
    pub fn pipeline_cache_data(&self) -> Result<Vec<u8>, VkError> {
        if self.pipeline_cache == vk::PipelineCache::null() {
            return Ok(Vec::new());
        }
        // SAFETY: the cache belongs to this device and is live until teardown; it was created
        // without EXTERNALLY_SYNCHRONIZED, so the driver orders this read against pipeline
        // creation on other threads.
        unsafe { self.device.get_pipeline_cache_data(self.pipeline_cache) }.map_err(|result| {
            VkError::Call {
                call: "vkGetPipelineCacheData",
                object: "pipeline cache".into(),
                result,
            }
        })
    }

    pub fn destroy_pipeline(&self, p: Pipeline) {
        self.untrack(ObjectKind::Pipeline, p.raw);
        // SAFETY: no pending GPU use (caller's contract).
        unsafe { self.device.destroy_pipeline(p.raw, None) };
        self.destroy_layouts(p.set_layout, p.layout);
    }
}
