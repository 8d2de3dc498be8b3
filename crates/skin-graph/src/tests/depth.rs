//! Depth and depth/stencil images (issue 13 items 6 and 7): layouts that need no
//! `separateDepthStencilLayouts` (synchronization2's ATTACHMENT_OPTIMAL / READ_ONLY_OPTIMAL,
//! which cover the depth and the stencil aspect alike), and barriers over every aspect the
//! format has (a combined format's depth and stencil share one layout, so a barrier must name
//! both: VUID-VkImageMemoryBarrier2-image-03320).

use super::*;

const DEPTH_FORMATS: [vk::Format; 4] = [
    vk::Format::D16_UNORM,
    vk::Format::D32_SFLOAT,
    vk::Format::D24_UNORM_S8_UINT,
    vk::Format::D32_SFLOAT_S8_UINT,
];

/// Layouts that are valid only with `separateDepthStencilLayouts` (Vulkan 1.3 spec, the
/// VUIDs on `oldLayout`/`newLayout` of VkImageMemoryBarrier2 and on
/// VkRenderingAttachmentInfo::imageLayout).
const SEPARATE_LAYOUTS: [L; 6] = [
    L::DEPTH_ATTACHMENT_OPTIMAL,
    L::DEPTH_READ_ONLY_OPTIMAL,
    L::STENCIL_ATTACHMENT_OPTIMAL,
    L::STENCIL_READ_ONLY_OPTIMAL,
    L::DEPTH_ATTACHMENT_STENCIL_READ_ONLY_OPTIMAL,
    L::DEPTH_READ_ONLY_STENCIL_ATTACHMENT_OPTIMAL,
];

/// shadow (depth write) -> test (read-only depth) -> sample (fragment sampling), per format.
#[test]
fn depth_layouts_need_no_separate_depth_stencil_layouts() {
    for format in DEPTH_FORMATS {
        let mut g = GraphDecl::new();
        let mut depth = g.create_image(ImageInfo::new("depth", 64, 64, format));
        let mut c1 = g.create_image(img("c1"));
        let mut c2 = g.create_image(img("c2"));
        g.add_pass("shadow")
            .depth_attachment(&mut depth, DepthLoad::Clear(1.0));
        g.add_pass("test")
            .depth_attachment_read_only(&depth)
            .color_attachment(&mut c1, ColorLoad::Clear([0.0; 4]));
        g.add_pass("sample")
            .read(&depth, ImageRead::SampledFragment)
            .color_attachment(&mut c2, ColorLoad::Clear([0.0; 4]));
        g.export_image(c1, ImageState::SHADER_READ);
        g.export_image(c2, ImageState::SHADER_READ);
        let plan = compile(&g).unwrap();
        for b in plan.passes.iter().flat_map(|p| &p.barriers.images) {
            for layout in [b.old_layout, b.new_layout] {
                assert!(!SEPARATE_LAYOUTS.contains(&layout), "{format:?}: {b:?}");
            }
        }
        assert_eq!(
            image_barrier(&plan, "shadow", depth),
            Some((
                S::NONE,
                A::NONE,
                DEPTH_TESTS,
                A::DEPTH_STENCIL_ATTACHMENT_READ | A::DEPTH_STENCIL_ATTACHMENT_WRITE,
                L::UNDEFINED,
                L::ATTACHMENT_OPTIMAL
            )),
            "{format:?}"
        );
        assert_eq!(
            image_barrier(&plan, "test", depth),
            Some((
                DEPTH_TESTS,
                A::DEPTH_STENCIL_ATTACHMENT_WRITE,
                DEPTH_TESTS,
                A::DEPTH_STENCIL_ATTACHMENT_READ,
                L::ATTACHMENT_OPTIMAL,
                L::READ_ONLY_OPTIMAL
            )),
            "{format:?}"
        );
        // Every read-only use of a depth image is in READ_ONLY_OPTIMAL: sampling after the
        // read-only test changes no layout, it only makes the write visible to the shader.
        assert_eq!(
            image_barrier(&plan, "sample", depth),
            Some((
                DEPTH_TESTS,
                A::NONE,
                S::FRAGMENT_SHADER,
                A::SHADER_SAMPLED_READ,
                L::READ_ONLY_OPTIMAL,
                L::READ_ONLY_OPTIMAL
            )),
            "{format:?}"
        );
    }
}

#[test]
fn barriers_cover_every_aspect_of_a_depth_stencil_format() {
    use vk::ImageAspectFlags as X;
    for (format, aspect) in [
        (vk::Format::D16_UNORM, X::DEPTH),
        (vk::Format::D32_SFLOAT, X::DEPTH),
        (vk::Format::D24_UNORM_S8_UINT, X::DEPTH | X::STENCIL),
        (vk::Format::D32_SFLOAT_S8_UINT, X::DEPTH | X::STENCIL),
    ] {
        let mut g = GraphDecl::new();
        let mut depth = g.create_image(ImageInfo::new("depth", 64, 64, format));
        g.add_pass("shadow")
            .depth_attachment(&mut depth, DepthLoad::Clear(1.0));
        g.export_image(depth, ImageState::TRANSFER_SRC);
        let plan = compile(&g).unwrap();
        let first = plan.pass("shadow").unwrap().barriers.image(depth).unwrap();
        let last = plan.final_barriers.image(depth).unwrap();
        assert_eq!((first.aspect, last.aspect), (aspect, aspect), "{format:?}");
        // The one definition, shared with skin-vk's uploads and readbacks.
        assert_eq!(skin_vk::image_aspects(format), aspect, "{format:?}");
    }
}
