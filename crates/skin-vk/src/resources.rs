//! Images, buffers and samplers created from descriptor values.

use ash::vk;
use gpu_allocator::vulkan::Allocation;
use gpu_allocator::MemoryLocation;

use crate::context::{Context, ObjectKind};
use crate::error::{VkError, VkResultExt};
use crate::format::{image_aspects, view_aspect};

/// A 2D image (one layer, one sample).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct ImageDesc {
    pub name: String,
    pub width: u32,
    pub height: u32,
    pub format: vk::Format,
    pub usage: vk::ImageUsageFlags,
    pub mip_levels: u32,
}

impl ImageDesc {
    /// A one-mip image.
    pub fn new(
        name: impl Into<String>,
        width: u32,
        height: u32,
        format: vk::Format,
        usage: vk::ImageUsageFlags,
    ) -> ImageDesc {
        ImageDesc {
            name: name.into(),
            width,
            height,
            format,
            usage,
            mip_levels: 1,
        }
    }
}

/// An image, its full view (all mips; [`view_aspect`]: depth for depth/stencil formats) and
/// its memory.
/// `view` is null for images whose usage allows no view (transfer-only).
#[derive(Debug)]
pub struct Image {
    pub raw: vk::Image,
    pub view: vk::ImageView,
    pub desc: ImageDesc,
    pub(crate) allocation: Option<Allocation>,
    /// Made by [`Image::borrowed`]: owned by the caller, never destroyed here.
    pub(crate) borrowed: bool,
}

impl Image {
    /// An image the caller owns (an engine's render target or swapchain image), wrapped so that
    /// it can be imported into a render graph. It has no memory of ours, is not tracked, and
    /// [`Context::destroy_image`] only forgets it: the caller keeps and destroys the image and
    /// its view.
    pub fn borrowed(raw: vk::Image, view: vk::ImageView, desc: ImageDesc) -> Image {
        Image {
            raw,
            view,
            desc,
            allocation: None,
            borrowed: true,
        }
    }

    /// Whether this wraps a caller's image ([`Image::borrowed`]).
    pub fn is_borrowed(&self) -> bool {
        self.borrowed
    }

    /// The subresource range of the whole image, every aspect ([`image_aspects`]: depth and
    /// stencil for a depth/stencil format): what a barrier on the whole image names.
    pub fn full_range(&self) -> vk::ImageSubresourceRange {
        vk::ImageSubresourceRange {
            aspect_mask: image_aspects(self.desc.format),
            ..self.view_range()
        }
    }
    /// The subresource range of [`Image::view`]: all mips, the one [`view_aspect`].
    pub fn view_range(&self) -> vk::ImageSubresourceRange {
        vk::ImageSubresourceRange {
            aspect_mask: view_aspect(self.desc.format),
            base_mip_level: 0,
            level_count: self.desc.mip_levels,
            base_array_layer: 0,
            layer_count: 1,
        }
    }
    pub fn extent(&self) -> vk::Extent2D {
        vk::Extent2D {
            width: self.desc.width,
            height: self.desc.height,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct BufferDesc {
    pub name: String,
    pub size: u64,
    pub usage: vk::BufferUsageFlags,
    pub location: MemoryLocation,
}

#[derive(Debug)]
pub struct Buffer {
    pub raw: vk::Buffer,
    pub desc: BufferDesc,
    pub(crate) allocation: Option<Allocation>,
}

impl Buffer {
    /// The mapped bytes (`desc.size` of them) of a host-visible buffer; `None` for GPU-only.
    pub fn mapped_slice(&self) -> Option<&[u8]> {
        let s = self.allocation.as_ref()?.mapped_slice()?;
        Some(&s[..self.desc.size as usize])
    }
    pub fn mapped_slice_mut(&mut self) -> Option<&mut [u8]> {
        let size = self.desc.size as usize;
        let s = self.allocation.as_mut()?.mapped_slice_mut()?;
        Some(&mut s[..size])
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct SamplerDesc {
    pub name: String,
    pub filter: vk::Filter,
    pub address_mode: vk::SamplerAddressMode,
    /// Depth comparison (shadow sampler) when set.
    pub compare: Option<vk::CompareOp>,
}

#[derive(Debug)]
pub struct Sampler {
    pub raw: vk::Sampler,
}

fn invalid(param: &'static str, reason: impl Into<String>) -> VkError {
    VkError::InvalidParameter {
        param,
        reason: reason.into(),
    }
}

impl Context {
    /// Create a 2D optimal-tiling image, bind memory and create its full view (both named;
    /// no view for transfer-only usage).
    pub fn create_image(&self, desc: &ImageDesc) -> Result<Image, VkError> {
        if desc.width == 0 || desc.height == 0 {
            return Err(invalid(
                "ImageDesc.width/height",
                format!("image {:?} is {}x{}", desc.name, desc.width, desc.height),
            ));
        }
        let max_mips = 32 - desc.width.max(desc.height).leading_zeros();
        if desc.mip_levels == 0 || desc.mip_levels > max_mips {
            return Err(invalid(
                "ImageDesc.mip_levels",
                format!(
                    "image {:?}: {} not in 1..={max_mips}",
                    desc.name, desc.mip_levels
                ),
            ));
        }
        if desc.usage.is_empty() {
            return Err(invalid(
                "ImageDesc.usage",
                format!("image {:?} has no usage", desc.name),
            ));
        }
        // SAFETY: format query on our physical device.
        let props = unsafe {
            self.instance.get_physical_device_image_format_properties(
                self.physical_device,
                desc.format,
                vk::ImageType::TYPE_2D,
                vk::ImageTiling::OPTIMAL,
                desc.usage,
                vk::ImageCreateFlags::empty(),
            )
        };
        match props {
            Ok(p) if p.max_extent.width >= desc.width && p.max_extent.height >= desc.height => {}
            Ok(p) => {
                return Err(VkError::UnsupportedFormat {
                    what: "image",
                    name: desc.name.clone(),
                    format: desc.format,
                    reason: format!(
                        "{}x{} exceeds the maximum {}x{}",
                        desc.width, desc.height, p.max_extent.width, p.max_extent.height
                    ),
                })
            }
            Err(_) => {
                return Err(VkError::UnsupportedFormat {
                    what: "image",
                    name: desc.name.clone(),
                    format: desc.format,
                    reason: format!("not usable with usage {:?}", desc.usage),
                })
            }
        }
        let info = image_create_info(desc);
        let raw = self.create("vkCreateImage", &desc.name, || {
            // SAFETY: `info` is valid (checked against the format properties above).
            unsafe { self.device.create_image(&info, None) }
        })?;
        // SAFETY: `raw` is a live image of this device.
        let req = unsafe { self.device.get_image_memory_requirements(raw) };
        let allocation = match self.allocate(&desc.name, req, MemoryLocation::GpuOnly, false) {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: unbound, unused image.
                unsafe { self.device.destroy_image(raw, None) };
                return Err(e);
            }
        };
        let mut image = Image {
            raw,
            view: vk::ImageView::null(),
            desc: desc.clone(),
            allocation: Some(allocation),
            borrowed: false,
        };
        let bind = {
            let a = image.allocation.as_ref().expect("just allocated");
            // SAFETY: the allocation satisfies `req` and is not bound to anything else.
            unsafe { self.device.bind_image_memory(raw, a.memory(), a.offset()) }
                .call("vkBindImageMemory")
        };
        // Views need a view-compatible usage (VUID-VkImageViewCreateInfo-image-04441);
        // transfer-only images get none (`view` stays null).
        let viewable = desc.usage.intersects(
            vk::ImageUsageFlags::SAMPLED
                | vk::ImageUsageFlags::STORAGE
                | vk::ImageUsageFlags::COLOR_ATTACHMENT
                | vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT
                | vk::ImageUsageFlags::INPUT_ATTACHMENT
                | vk::ImageUsageFlags::TRANSIENT_ATTACHMENT,
        );
        let view = bind.and_then(|()| {
            if !viewable {
                return Ok(vk::ImageView::null());
            }
            let view_info = vk::ImageViewCreateInfo::default()
                .image(raw)
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(desc.format)
                .subresource_range(image.view_range());
            self.create("vkCreateImageView", &format!("{} view", desc.name), || {
                // SAFETY: `raw` is bound; the range is within the image.
                unsafe { self.device.create_image_view(&view_info, None) }
            })
        });
        match view {
            Ok(v) => image.view = v,
            Err(e) => {
                // SAFETY: the image is unused; its allocation is returned to the allocator.
                unsafe { self.device.destroy_image(raw, None) };
                self.free(image.allocation.take());
                return Err(e);
            }
        }
        self.track(ObjectKind::Image, image.raw, &desc.name);
        if viewable {
            self.track(
                ObjectKind::ImageView,
                image.view,
                &format!("{} view", desc.name),
            );
        }
        Ok(image)
    }

    /// Destroy an image and its view and free its memory. The GPU must be done with it.
    pub fn destroy_image(&self, mut image: Image) {
        if image.borrowed {
            return;
        }
        self.untrack(ObjectKind::ImageView, image.view);
        self.untrack(ObjectKind::Image, image.raw);
        // SAFETY: caller guarantees no pending GPU use; handles came from `create_image`
        // (destroying a null view is a no-op).
        unsafe {
            self.device.destroy_image_view(image.view, None);
            self.device.destroy_image(image.raw, None);
        }
        self.free(image.allocation.take());
    }

    /// Create a buffer and bind memory; host-visible locations are persistently mapped.
    pub fn create_buffer(&self, desc: &BufferDesc) -> Result<Buffer, VkError> {
        if desc.size == 0 {
            return Err(invalid(
                "BufferDesc.size",
                format!("buffer {:?} has size 0", desc.name),
            ));
        }
        if desc.usage.is_empty() {
            return Err(invalid(
                "BufferDesc.usage",
                format!("buffer {:?} has no usage", desc.name),
            ));
        }
        let info = vk::BufferCreateInfo::default()
            .size(desc.size)
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        let raw = self.create("vkCreateBuffer", &desc.name, || {
            // SAFETY: `info` is valid (non-zero size and usage).
            unsafe { self.device.create_buffer(&info, None) }
        })?;
        // SAFETY: live buffer of this device.
        let req = unsafe { self.device.get_buffer_memory_requirements(raw) };
        let allocation = match self.allocate(&desc.name, req, desc.location, true) {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: unbound, unused buffer.
                unsafe { self.device.destroy_buffer(raw, None) };
                return Err(e);
            }
        };
        // SAFETY: the allocation satisfies `req` and is bound once.
        let bind = unsafe {
            self.device
                .bind_buffer_memory(raw, allocation.memory(), allocation.offset())
        }
        .call("vkBindBufferMemory");
        if let Err(e) = bind {
            // SAFETY: unused buffer.
            unsafe { self.device.destroy_buffer(raw, None) };
            self.free(Some(allocation));
            return Err(e);
        }
        self.track(ObjectKind::Buffer, raw, &desc.name);
        Ok(Buffer {
            raw,
            desc: desc.clone(),
            allocation: Some(allocation),
        })
    }

    /// Destroy a buffer and free its memory. The GPU must be done with it.
    pub fn destroy_buffer(&self, mut buffer: Buffer) {
        self.untrack(ObjectKind::Buffer, buffer.raw);
        // SAFETY: caller guarantees no pending GPU use.
        unsafe { self.device.destroy_buffer(buffer.raw, None) };
        self.free(buffer.allocation.take());
    }

    /// Create a sampler (all mips, no anisotropy; comparison when `compare` is set).
    pub fn create_sampler(&self, desc: &SamplerDesc) -> Result<Sampler, VkError> {
        let mipmap = if desc.filter == vk::Filter::LINEAR {
            vk::SamplerMipmapMode::LINEAR
        } else {
            vk::SamplerMipmapMode::NEAREST
        };
        let mut info = vk::SamplerCreateInfo::default()
            .mag_filter(desc.filter)
            .min_filter(desc.filter)
            .mipmap_mode(mipmap)
            .address_mode_u(desc.address_mode)
            .address_mode_v(desc.address_mode)
            .address_mode_w(desc.address_mode)
            .min_lod(0.0)
            .max_lod(vk::LOD_CLAMP_NONE)
            .border_color(vk::BorderColor::FLOAT_OPAQUE_WHITE);
        if let Some(op) = desc.compare {
            info = info.compare_enable(true).compare_op(op);
        }
        let raw = self.create("vkCreateSampler", &desc.name, || {
            // SAFETY: `info` is a valid sampler description.
            unsafe { self.device.create_sampler(&info, None) }
        })?;
        self.track(ObjectKind::Sampler, raw, &desc.name);
        Ok(Sampler { raw })
    }

    pub fn destroy_sampler(&self, s: Sampler) {
        self.untrack(ObjectKind::Sampler, s.raw);
        // SAFETY: caller guarantees no pending GPU use.
        unsafe { self.device.destroy_sampler(s.raw, None) };
    }
}

/// The create info of a [`Context::create_image`] image: 2D, one layer, one sample, optimal
/// tiling, exclusive, starting UNDEFINED.
pub(crate) fn image_create_info(desc: &ImageDesc) -> vk::ImageCreateInfo<'static> {
    vk::ImageCreateInfo::default()
        .image_type(vk::ImageType::TYPE_2D)
        .format(desc.format)
        .extent(vk::Extent3D {
            width: desc.width,
            height: desc.height,
            depth: 1,
        })
        .mip_levels(desc.mip_levels)
        .array_layers(1)
        .samples(vk::SampleCountFlags::TYPE_1)
        .tiling(vk::ImageTiling::OPTIMAL)
        .usage(desc.usage)
        .sharing_mode(vk::SharingMode::EXCLUSIVE)
        .initial_layout(vk::ImageLayout::UNDEFINED)
}
