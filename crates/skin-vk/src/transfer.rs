//! One-shot submission, staging uploads and readback.
//!
//! Every copy is bracketed by exact synchronization2 barriers (a named source stage/access and a
//! named destination stage/access); the only "big" scope is the final HOST/HOST_READ barrier that
//! makes copied bytes visible to the host before the fence wait.

use ash::vk;
use gpu_allocator::MemoryLocation;

use crate::context::Context;
use crate::counters::BlockingWait;
use crate::error::{VkError, VkResultExt};
use crate::faults::FaultKind;
use crate::format::{
    copy_texel_bytes, decode_rgba_f32, format_texel_bytes, image_aspects, view_aspect,
};
use crate::resources::{Buffer, BufferDesc, Image, ImageDesc};
use crate::state::ImageState;

/// The stages and accesses that may read a buffer with this usage (used after uploads).
fn buffer_read_scope(usage: vk::BufferUsageFlags) -> (vk::PipelineStageFlags2, vk::AccessFlags2) {
    use vk::AccessFlags2 as A;
    use vk::BufferUsageFlags as U;
    use vk::PipelineStageFlags2 as S;
    let shaders = S::VERTEX_SHADER | S::FRAGMENT_SHADER | S::COMPUTE_SHADER;
    let mut stage = S::NONE;
    let mut access = A::NONE;
    if usage.contains(U::VERTEX_BUFFER) {
        stage |= S::VERTEX_ATTRIBUTE_INPUT;
        access |= A::VERTEX_ATTRIBUTE_READ;
    }
    if usage.contains(U::INDEX_BUFFER) {
        stage |= S::INDEX_INPUT;
        access |= A::INDEX_READ;
    }
    if usage.contains(U::UNIFORM_BUFFER) {
        stage |= shaders;
        access |= A::UNIFORM_READ;
    }
    if usage.contains(U::STORAGE_BUFFER) {
        stage |= shaders;
        access |= A::SHADER_STORAGE_READ | A::SHADER_STORAGE_WRITE;
    }
    if usage.contains(U::INDIRECT_BUFFER) {
        stage |= S::DRAW_INDIRECT;
        access |= A::INDIRECT_COMMAND_READ;
    }
    if usage.intersects(U::TRANSFER_SRC | U::TRANSFER_DST) {
        stage |= S::COPY;
        access |= A::TRANSFER_READ | A::TRANSFER_WRITE;
    }
    (stage, access)
}

fn image_barrier<'a>(
    image: &Image,
    from: ImageState,
    to: ImageState,
    range: vk::ImageSubresourceRange,
) -> vk::ImageMemoryBarrier2<'a> {
    vk::ImageMemoryBarrier2::default()
        .src_stage_mask(from.stage)
        .src_access_mask(from.access)
        .dst_stage_mask(to.stage)
        .dst_access_mask(to.access)
        .old_layout(from.layout)
        .new_layout(to.layout)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(image.raw)
        .subresource_range(range)
}

const COPY_WRITE_DST: ImageState = ImageState {
    layout: vk::ImageLayout::TRANSFER_DST_OPTIMAL,
    stage: vk::PipelineStageFlags2::COPY,
    access: vk::AccessFlags2::TRANSFER_WRITE,
};

impl Context {
    /// Record into a fresh primary command buffer, submit, wait on a fence, and return what the
    /// closure returned. The command pool and fence are created per call (no shared state, so
    /// the closure may itself use the context).
    pub fn submit_and_wait<R>(
        &self,
        record: impl FnOnce(vk::CommandBuffer) -> R,
    ) -> Result<R, VkError> {
        self.submit_and_wait_labelled("submit_and_wait", record)
    }

    /// [`Context::submit_and_wait`] whose command pool, command buffer, fence and errors are
    /// named after `label` (what the work is for: `"albedo upload"`).
    pub fn submit_and_wait_labelled<R>(
        &self,
        label: &str,
        record: impl FnOnce(vk::CommandBuffer) -> R,
    ) -> Result<R, VkError> {
        self.submit_and_wait_with(label, record, |d, fence| {
            // SAFETY: `fence` is ours and was just submitted.
            unsafe { d.wait_for_fences(&[fence], true, u64::MAX) }
        })
    }

    /// [`Context::submit_and_wait_labelled`] with the fence wait given (tests inject a failing
    /// one).
    pub(crate) fn submit_and_wait_with<R>(
        &self,
        label: &str,
        record: impl FnOnce(vk::CommandBuffer) -> R,
        wait: impl FnOnce(&ash::Device, vk::Fence) -> Result<(), vk::Result>,
    ) -> Result<R, VkError> {
        let d = &self.device;
        let pool_info = vk::CommandPoolCreateInfo::default()
            .flags(vk::CommandPoolCreateFlags::TRANSIENT)
            .queue_family_index(self.queue_family);
        let pool_name = format!("{label} pool");
        let pool = self.create("vkCreateCommandPool", &pool_name, || {
            // SAFETY: valid create info for our queue family.
            unsafe { d.create_command_pool(&pool_info, None) }
        })?;
        let mut fence = vk::Fence::null();
        let mut submit_attempted = false;
        let result = (|| {
            self.set_name(pool, &pool_name);
            let alloc = vk::CommandBufferAllocateInfo::default()
                .command_pool(pool)
                .level(vk::CommandBufferLevel::PRIMARY)
                .command_buffer_count(1);
            let cmd_name = format!("{label} cmd");
            let cmd = self.create("vkAllocateCommandBuffers", &cmd_name, || {
                // SAFETY: `pool` is live and used only by this call.
                unsafe { d.allocate_command_buffers(&alloc) }
            })?[0];
            self.set_name(cmd, &cmd_name);
            let begin = vk::CommandBufferBeginInfo::default()
                .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
            // SAFETY: fresh command buffer in the initial state.
            unsafe { d.begin_command_buffer(cmd, &begin) }.call("vkBeginCommandBuffer")?;
            let value = record(cmd);
            // SAFETY: `cmd` is recording.
            unsafe { d.end_command_buffer(cmd) }.call("vkEndCommandBuffer")?;
            let fence_name = format!("{label} fence");
            fence = self.create("vkCreateFence", &fence_name, || {
                // SAFETY: default fence create info.
                unsafe { d.create_fence(&vk::FenceCreateInfo::default(), None) }
            })?;
            self.set_name(fence, &fence_name);
            let cmd_infos = [vk::CommandBufferSubmitInfo::default().command_buffer(cmd)];
            let submit = [vk::SubmitInfo2::default().command_buffer_infos(&cmd_infos)];
            submit_attempted = true;
            self.fault_point(FaultKind::Submit, "vkQueueSubmit2", label)
                .and_then(|()| {
                    let _queue = self.lock_queue();
                    // SAFETY: the queue is externally synchronised by `queue_lock`; `cmd` is
                    // executable; `fence` is unsignalled.
                    unsafe { d.queue_submit2(self.queue, &submit, fence) }
                })
                .for_object("vkQueueSubmit2", label)?;
            self.count_wait(BlockingWait::OneShotFence);
            wait(d, fence).call("vkWaitForFences")?;
            Ok(value)
        })();
        if result.is_err() && submit_attempted {
            // The work may still be pending (the fence wait failed, or a failed submit left
            // it so): wait for the queue before destroying the fence and the command buffer
            // it uses (VUID-vkDestroyFence-fence-01120, VUID-vkDestroyCommandPool-
            // commandPool-00041). vkQueueWaitIdle's queue is externally synchronised too.
            let _queue = self.lock_queue();
            // SAFETY: the queue is ours to wait on while we hold its lock. Its own failure
            // (device lost) leaves nothing to wait for.
            let _ = unsafe { d.queue_wait_idle(self.queue) };
            self.count_wait(BlockingWait::QueueWaitIdle);
        }
        // SAFETY: the work finished (fence waited or queue idle), or was never submitted.
        unsafe {
            if fence != vk::Fence::null() {
                d.destroy_fence(fence, None);
            }
            d.destroy_command_pool(pool, None);
        }
        result
    }

    /// A host-visible staging buffer holding `bytes`.
    fn staging(&self, name: &str, bytes: &[u8]) -> Result<Buffer, VkError> {
        let mut staging = self.create_buffer(&BufferDesc {
            name: format!("{name} staging"),
            size: bytes.len() as u64,
            usage: vk::BufferUsageFlags::TRANSFER_SRC,
            location: MemoryLocation::CpuToGpu,
        })?;
        match staging.mapped_slice_mut() {
            Some(dst) => dst.copy_from_slice(bytes),
            None => {
                self.destroy_buffer(staging);
                return Err(VkError::InvalidParameter {
                    param: "staging",
                    reason: format!("staging buffer for {name:?} is not host-mapped"),
                });
            }
        }
        Ok(staging)
    }

    /// Device-local buffer filled through a staging buffer (`TRANSFER_DST` is added to `usage`).
    /// On return the data is visible to every read its usage allows (vertex/index input,
    /// uniform/storage reads in vertex, fragment and compute shaders, copies).
    pub fn upload_buffer(
        &self,
        name: &str,
        usage: vk::BufferUsageFlags,
        bytes: &[u8],
    ) -> Result<Buffer, VkError> {
        let usage = usage | vk::BufferUsageFlags::TRANSFER_DST;
        let buffer = self.create_buffer(&BufferDesc {
            name: name.to_owned(),
            size: bytes.len() as u64,
            usage,
            location: MemoryLocation::GpuOnly,
        })?;
        let staging = match self.staging(name, bytes) {
            Ok(s) => s,
            Err(e) => {
                self.destroy_buffer(buffer);
                return Err(e);
            }
        };
        let (dst_stage, dst_access) = buffer_read_scope(usage);
        let r = self.submit_and_wait_labelled(&format!("{name} upload"), |cmd| {
            let region = [vk::BufferCopy::default().size(bytes.len() as u64)];
            let barrier = [vk::BufferMemoryBarrier2::default()
                .src_stage_mask(vk::PipelineStageFlags2::COPY)
                .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
                .dst_stage_mask(dst_stage)
                .dst_access_mask(dst_access)
                .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .buffer(buffer.raw)
                .size(vk::WHOLE_SIZE)];
            // SAFETY: both buffers are live with TRANSFER_SRC/DST usage; region is in bounds.
            unsafe {
                self.device
                    .cmd_copy_buffer(cmd, staging.raw, buffer.raw, &region);
                self.device.cmd_pipeline_barrier2(
                    cmd,
                    &vk::DependencyInfo::default().buffer_memory_barriers(&barrier),
                );
            }
        });
        self.destroy_buffer(staging);
        match r {
            Ok(()) => Ok(buffer),
            Err(e) => {
                self.destroy_buffer(buffer);
                Err(e)
            }
        }
    }

    /// Copy a buffer's first `buffer.desc.size` bytes back to the host. `stage`/`access` are the
    /// last GPU writes (or reads) of the buffer. `GpuOnly` buffers need `TRANSFER_SRC` usage and
    /// are copied through a host buffer; host-visible ones are read from their mapping after a
    /// barrier to HOST/HOST_READ.
    pub fn read_buffer(
        &self,
        buffer: &Buffer,
        stage: vk::PipelineStageFlags2,
        access: vk::AccessFlags2,
    ) -> Result<Vec<u8>, VkError> {
        let size = buffer.desc.size;
        // Host-visible by request: read the mapping. (GpuOnly memory may be mapped too on
        // unified-memory devices, but is read through a copy like on any other device.)
        if buffer.desc.location != MemoryLocation::GpuOnly && buffer.mapped_slice().is_some() {
            // Make the device writes visible to the host, then read the mapping.
            self.submit_and_wait_labelled(&format!("{} readback", buffer.desc.name), |cmd| {
                let barrier = [vk::MemoryBarrier2::default()
                    .src_stage_mask(stage)
                    .src_access_mask(access)
                    .dst_stage_mask(vk::PipelineStageFlags2::HOST)
                    .dst_access_mask(vk::AccessFlags2::HOST_READ)];
                // SAFETY: `cmd` is recording.
                unsafe {
                    self.device.cmd_pipeline_barrier2(
                        cmd,
                        &vk::DependencyInfo::default().memory_barriers(&barrier),
                    )
                }
            })?;
            return Ok(buffer.mapped_slice().unwrap_or_default().to_vec());
        }
        if !buffer
            .desc
            .usage
            .contains(vk::BufferUsageFlags::TRANSFER_SRC)
        {
            return Err(VkError::InvalidParameter {
                param: "buffer.desc.usage",
                reason: format!(
                    "buffer {:?} lacks TRANSFER_SRC for readback",
                    buffer.desc.name
                ),
            });
        }
        let host = self.create_buffer(&BufferDesc {
            name: format!("{} readback", buffer.desc.name),
            size,
            usage: vk::BufferUsageFlags::TRANSFER_DST,
            location: MemoryLocation::GpuToCpu,
        })?;
        let r = self.submit_and_wait_labelled(&format!("{} readback", buffer.desc.name), |cmd| {
            let before = [vk::BufferMemoryBarrier2::default()
                .src_stage_mask(stage)
                .src_access_mask(access)
                .dst_stage_mask(vk::PipelineStageFlags2::COPY)
                .dst_access_mask(vk::AccessFlags2::TRANSFER_READ)
                .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .buffer(buffer.raw)
                .size(vk::WHOLE_SIZE)];
            let after = [vk::BufferMemoryBarrier2::default()
                .src_stage_mask(vk::PipelineStageFlags2::COPY)
                .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
                .dst_stage_mask(vk::PipelineStageFlags2::HOST)
                .dst_access_mask(vk::AccessFlags2::HOST_READ)
                .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .buffer(host.raw)
                .size(vk::WHOLE_SIZE)];
            let region = [vk::BufferCopy::default().size(size)];
            // SAFETY: live buffers with the right usages; region within both.
            unsafe {
                self.device.cmd_pipeline_barrier2(
                    cmd,
                    &vk::DependencyInfo::default().buffer_memory_barriers(&before),
                );
                self.device
                    .cmd_copy_buffer(cmd, buffer.raw, host.raw, &region);
                self.device.cmd_pipeline_barrier2(
                    cmd,
                    &vk::DependencyInfo::default().buffer_memory_barriers(&after),
                );
            }
        });
        let bytes = r.map(|()| host.mapped_slice().unwrap_or_default().to_vec());
        self.destroy_buffer(host);
        bytes
    }

    /// Device-local 2D image filled from tightly packed texels of mip 0 (`TRANSFER_DST` and
    /// `SAMPLED`, and
    /// `TRANSFER_SRC` when `mip_levels > 1`, are added to the usage). Further mips are made by
    /// linear blits. The image is left in `SHADER_READ_ONLY_OPTIMAL`, visible to fragment and
    /// compute shader reads ([`ImageState::SHADER_READ`]).
    pub fn upload_image(&self, desc: &ImageDesc, texels: &[u8]) -> Result<Image, VkError> {
        let texel = format_texel_bytes(desc.format).ok_or_else(|| VkError::UnsupportedFormat {
            what: "upload_image",
            name: desc.name.clone(),
            format: desc.format,
            reason: "no known texel size".into(),
        })?;
        let expected = desc.width as u64 * desc.height as u64 * texel as u64;
        if texels.len() as u64 != expected {
            return Err(VkError::InvalidParameter {
                param: "texels",
                reason: format!(
                    "image {:?}: {} bytes given, {}x{}x{texel} = {expected} expected",
                    desc.name,
                    texels.len(),
                    desc.width,
                    desc.height
                ),
            });
        }
        let mut desc = desc.clone();
        // SAMPLED: SHADER_READ_ONLY_OPTIMAL requires it.
        desc.usage |= vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::SAMPLED;
        if desc.mip_levels > 1 {
            desc.usage |= vk::ImageUsageFlags::TRANSFER_SRC;
            // SAFETY: format query on our physical device.
            let props = unsafe {
                self.instance
                    .get_physical_device_format_properties(self.physical_device, desc.format)
            };
            let need = vk::FormatFeatureFlags::BLIT_SRC
                | vk::FormatFeatureFlags::BLIT_DST
                | vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR;
            if !props.optimal_tiling_features.contains(need) {
                return Err(VkError::UnsupportedFormat {
                    what: "upload_image (mip generation)",
                    name: desc.name.clone(),
                    format: desc.format,
                    reason: "no linear blit support".into(),
                });
            }
        }
        let image = self.create_image(&desc)?;
        let staging = match self.staging(&desc.name, texels) {
            Ok(s) => s,
            Err(e) => {
                self.destroy_image(image);
                return Err(e);
            }
        };
        // Barriers name every aspect; the copy and the blits the viewed one.
        let aspect = view_aspect(desc.format);
        let mip = |level: u32| vk::ImageSubresourceRange {
            aspect_mask: image_aspects(desc.format),
            base_mip_level: level,
            level_count: 1,
            base_array_layer: 0,
            layer_count: 1,
        };
        let r = self.submit_and_wait_labelled(&format!("{} upload", desc.name), |cmd| {
            let d = &self.device;
            let barrier = |b: &[vk::ImageMemoryBarrier2]| {
                // SAFETY: `cmd` is recording; barriers reference our live image.
                unsafe {
                    d.cmd_pipeline_barrier2(
                        cmd,
                        &vk::DependencyInfo::default().image_memory_barriers(b),
                    )
                }
            };
            // Mips >= 1 are written by blits: the transition must also happen-before BLIT.
            let initial_dst = ImageState {
                stage: if desc.mip_levels > 1 {
                    vk::PipelineStageFlags2::COPY | vk::PipelineStageFlags2::BLIT
                } else {
                    vk::PipelineStageFlags2::COPY
                },
                ..COPY_WRITE_DST
            };
            barrier(&[image_barrier(
                &image,
                ImageState::UNDEFINED,
                initial_dst,
                image.full_range(),
            )]);
            let region = [mip0_copy_region(aspect, desc.width, desc.height)];
            // SAFETY: staging holds exactly the mip-0 texels; the image is in TRANSFER_DST.
            unsafe {
                d.cmd_copy_buffer_to_image(
                    cmd,
                    staging.raw,
                    image.raw,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    &region,
                )
            };
            // Mip chain: level i-1 (TRANSFER_SRC) is blitted into level i (TRANSFER_DST).
            let blit_src = ImageState {
                layout: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                stage: vk::PipelineStageFlags2::BLIT,
                access: vk::AccessFlags2::TRANSFER_READ,
            };
            let blit_dst = ImageState {
                stage: vk::PipelineStageFlags2::BLIT,
                ..COPY_WRITE_DST
            };
            let (mut w, mut h) = (desc.width as i32, desc.height as i32);
            for level in 1..desc.mip_levels {
                let written = if level == 1 { COPY_WRITE_DST } else { blit_dst };
                barrier(&[image_barrier(&image, written, blit_src, mip(level - 1))]);
                let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
                let layers = |m| vk::ImageSubresourceLayers {
                    aspect_mask: aspect,
                    mip_level: m,
                    base_array_layer: 0,
                    layer_count: 1,
                };
                let blit = [vk::ImageBlit2::default()
                    .src_subresource(layers(level - 1))
                    .src_offsets([vk::Offset3D::default(), vk::Offset3D { x: w, y: h, z: 1 }])
                    .dst_subresource(layers(level))
                    .dst_offsets([vk::Offset3D::default(), vk::Offset3D { x: nw, y: nh, z: 1 }])];
                let info = vk::BlitImageInfo2::default()
                    .src_image(image.raw)
                    .src_image_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
                    .dst_image(image.raw)
                    .dst_image_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
                    .regions(&blit)
                    .filter(vk::Filter::LINEAR);
                // SAFETY: distinct mips in the layouts named; the format supports linear blits.
                unsafe { d.cmd_blit_image2(cmd, &info) };
                (w, h) = (nw, nh);
            }
            // Final transition of every mip to shader-read.
            let mut finals = Vec::new();
            if desc.mip_levels > 1 {
                let below = vk::ImageSubresourceRange {
                    level_count: desc.mip_levels - 1,
                    ..mip(0)
                };
                finals.push(image_barrier(
                    &image,
                    ImageState {
                        // Only read since their transition: no writes to make available.
                        access: vk::AccessFlags2::NONE,
                        ..blit_src
                    },
                    ImageState::SHADER_READ,
                    below,
                ));
            }
            let last = desc.mip_levels - 1;
            let last_written = if last == 0 { COPY_WRITE_DST } else { blit_dst };
            finals.push(image_barrier(
                &image,
                last_written,
                ImageState::SHADER_READ,
                mip(last),
            ));
            barrier(&finals);
        });
        self.destroy_buffer(staging);
        match r {
            Ok(()) => Ok(image),
            Err(e) => {
                self.destroy_image(image);
                Err(e)
            }
        }
    }

    /// Read mip 0 of a colour or depth image back as RGBA f32, row-major, top row first.
    /// Supported: R8/RG8/RGBA8 UNORM, RGBA8/BGRA8 SRGB (decoded to linear), R16/RG16/RGBA16
    /// UNORM and SFLOAT, R32/RG32/RGBA32 SFLOAT, D16_UNORM, X8_D24_UNORM_PACK32, D32_SFLOAT
    /// and the depth aspect of D24_UNORM_S8_UINT / D32_SFLOAT_S8_UINT (depth in R). Missing
    /// channels read as G = B = 0, A = 1. The image needs `TRANSFER_SRC` usage. `state` is what
    /// the image is in now; it is returned to that state (layout, and visible to `state`'s
    /// stage/access again).
    pub fn read_image_rgba_f32(
        &self,
        image: &Image,
        state: ImageState,
    ) -> Result<Vec<f32>, VkError> {
        let desc = &image.desc;
        let texel = copy_texel_bytes(desc.format).ok_or_else(|| VkError::UnsupportedFormat {
            what: "read_image_rgba_f32",
            name: desc.name.clone(),
            format: desc.format,
            reason: "no CPU decoder for this format".into(),
        })?;
        if !desc.usage.contains(vk::ImageUsageFlags::TRANSFER_SRC) {
            return Err(VkError::InvalidParameter {
                param: "image.desc.usage",
                reason: format!("image {:?} lacks TRANSFER_SRC for readback", desc.name),
            });
        }
        if state.layout == vk::ImageLayout::UNDEFINED {
            return Err(VkError::InvalidParameter {
                param: "state.layout",
                reason: format!("image {:?} is UNDEFINED: nothing to read", desc.name),
            });
        }
        let size = desc.width as u64 * desc.height as u64 * texel as u64;
        let host = self.create_buffer(&BufferDesc {
            name: format!("{} readback", desc.name),
            size,
            usage: vk::BufferUsageFlags::TRANSFER_DST,
            location: MemoryLocation::GpuToCpu,
        })?;
        // The barriers name every aspect (a depth/stencil image changes layout as a whole);
        // the copy reads the depth (or colour) aspect.
        let aspect = view_aspect(desc.format);
        let range = vk::ImageSubresourceRange {
            aspect_mask: image_aspects(desc.format),
            base_mip_level: 0,
            level_count: 1,
            base_array_layer: 0,
            layer_count: 1,
        };
        let copy_src = ImageState {
            layout: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            stage: vk::PipelineStageFlags2::COPY,
            access: vk::AccessFlags2::TRANSFER_READ,
        };
        let r = self.submit_and_wait_labelled(&format!("{} readback", desc.name), |cmd| {
            let d = &self.device;
            let to_copy = [image_barrier(image, state, copy_src, range)];
            // The copy only read the image: returning needs an execution dependency (and the
            // layout transition), not an availability operation.
            let back = [image_barrier(
                image,
                ImageState {
                    access: vk::AccessFlags2::NONE,
                    ..copy_src
                },
                state,
                range,
            )];
            let host_visible = [vk::BufferMemoryBarrier2::default()
                .src_stage_mask(vk::PipelineStageFlags2::COPY)
                .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
                .dst_stage_mask(vk::PipelineStageFlags2::HOST)
                .dst_access_mask(vk::AccessFlags2::HOST_READ)
                .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .buffer(host.raw)
                .size(vk::WHOLE_SIZE)];
            let region = [mip0_copy_region(aspect, desc.width, desc.height)];
            // SAFETY: live image/buffer; the image is transitioned to TRANSFER_SRC before the
            // copy and back after; the buffer holds exactly mip 0.
            unsafe {
                d.cmd_pipeline_barrier2(
                    cmd,
                    &vk::DependencyInfo::default().image_memory_barriers(&to_copy),
                );
                d.cmd_copy_image_to_buffer(
                    cmd,
                    image.raw,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    host.raw,
                    &region,
                );
                d.cmd_pipeline_barrier2(
                    cmd,
                    &vk::DependencyInfo::default()
                        .image_memory_barriers(&back)
                        .buffer_memory_barriers(&host_visible),
                );
            }
        });
        let out = r.and_then(|()| {
            let bytes = host.mapped_slice().unwrap_or_default();
            decode_rgba_f32(desc.format, bytes).ok_or_else(|| VkError::UnsupportedFormat {
                what: "read_image_rgba_f32",
                name: desc.name.clone(),
                format: desc.format,
                reason: "no CPU decoder for this format".into(),
            })
        });
        self.destroy_buffer(host);
        out
    }
}

/// The whole of mip 0 of a 2D image, tightly packed in a buffer at offset 0.
pub fn mip0_copy_region(
    aspect: vk::ImageAspectFlags,
    width: u32,
    height: u32,
) -> vk::BufferImageCopy {
    vk::BufferImageCopy::default()
        .image_subresource(vk::ImageSubresourceLayers {
            aspect_mask: aspect,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        })
        .image_extent(vk::Extent3D {
            width,
            height,
            depth: 1,
        })
}
