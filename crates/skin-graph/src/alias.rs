//! Step 7 of `compile()`: transient images whose lifetimes do not overlap share one device image.
//! Pure logic, no Vulkan calls.
//!
//! Two transients can share an image when they have the same description (size, format, mip
//! levels) and the last live pass using one comes strictly before the first live pass using the
//! other. The shared image is created with the union of their usages. Within one description this
//! is interval-graph colouring: taking the transients in order of first use and giving each a
//! free image (else a new one) uses the fewest images possible, the largest number of those
//! lifetimes that overlap at one pass.
//!
//! What the barrier planner does with it (step 8): the first use of a transient that takes over an
//! image starts from `UNDEFINED` (the previous occupant's contents are discarded) and waits for
//! the previous occupant's last accesses: its readers (WAR, an execution dependency) or its
//! unread write (WAW). An exported transient keeps its image to the end of the graph.

use ash::vk;
use skin_vk::format_texel_bytes;

use crate::compile::{PlannedKind, PlannedResource};
use crate::decl::ImageInfo;

/// One device image of a compiled graph, behind one or more transients (`members`, in order of
/// first use; each takes the image over from the one before it). With aliasing on, its usage is
/// the union over every transient of its description in the graph (so the pool's keys do not
/// depend on how members are grouped).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct PhysicalImage {
    /// The description; its name is the first member's.
    pub info: ImageInfo,
    /// At least the union of the members' inferred usages (see above).
    pub usage: vk::ImageUsageFlags,
    /// Resource ids of the transients it holds.
    pub members: Vec<u32>,
}

impl PhysicalImage {
    /// Bytes of its texels (all mip levels), without the driver's alignment and padding.
    pub fn bytes(&self) -> u64 {
        image_bytes(&self.info)
    }
}

/// Texel bytes of an image of `info` over all its mip levels (a depth/stencil format counts
/// its packed texel size; 0 for a format without a known size).
pub fn image_bytes(info: &ImageInfo) -> u64 {
    let texel = u64::from(
        format_texel_bytes(info.format).unwrap_or(match info.format {
            vk::Format::D24_UNORM_S8_UINT => 4,
            vk::Format::D32_SFLOAT_S8_UINT => 5,
            _ => 0,
        }),
    );
    (0..info.mip_levels)
        .map(|m| {
            let (w, h) = ((info.width >> m).max(1), (info.height >> m).max(1));
            u64::from(w) * u64::from(h) * texel
        })
        .sum()
}

/// The description two transients must share to share an image.
fn key(info: &ImageInfo) -> (u32, u32, vk::Format, u32) {
    (info.width, info.height, info.format, info.mip_levels)
}

/// Assigns every allocated transient image a [`PhysicalImage`] (sets `physical` and `alias_of`
/// on the resources). With `share` false each transient gets its own image.
pub(crate) fn alias_transients(
    resources: &mut [PlannedResource],
    share: bool,
) -> Vec<PhysicalImage> {
    let mut transients: Vec<usize> = (0..resources.len())
        .filter(|&r| {
            let res = &resources[r];
            res.needs_allocation() && matches!(res.kind, PlannedKind::Image { .. })
        })
        .collect();
    transients.sort_by_key(|&r| (resources[r].first_use, r));
    let mut images: Vec<PhysicalImage> = Vec::new();
    // Per image: the last pass its current occupant is used in (exported: to the end).
    let mut busy_until: Vec<usize> = Vec::new();
    for r in transients {
        let res = &resources[r];
        let PlannedKind::Image { info, usage, .. } = &res.kind else {
            continue;
        };
        let first = res.first_use.expect("allocated transients are used");
        let last = if res.exported {
            usize::MAX
        } else {
            res.last_use.expect("allocated transients are used")
        };
        let free = (0..images.len())
            .filter(|&i| share && key(&images[i].info) == key(info) && busy_until[i] < first)
            .min_by_key(|&i| busy_until[i]);
        let (info, usage) = (info.clone(), *usage);
        let slot = match free {
            Some(i) => {
                let previous = *images[i].members.last().expect("an image has members");
                resources[r].alias_of = Some(previous);
                images[i].usage |= usage;
                images[i].members.push(r as u32);
                busy_until[i] = last;
                i
            }
            None => {
                images.push(PhysicalImage {
                    info,
                    usage,
                    members: vec![r as u32],
                });
                busy_until.push(last);
                images.len() - 1
            }
        };
        resources[r].physical = Some(slot as u32);
    }
    if share {
        // One usage per description: the union over every transient of it. A graph whose shape
        // changes (a Gaussian fewer, seams off) then asks the pool for the images it already
        // holds, instead of new ones for each new grouping of members' usages.
        let union_of = |k| {
            images
                .iter()
                .filter(|p| key(&p.info) == k)
                .fold(vk::ImageUsageFlags::empty(), |u, p| u | p.usage)
        };
        let unions: Vec<vk::ImageUsageFlags> =
            images.iter().map(|p| union_of(key(&p.info))).collect();
        for (p, u) in images.iter_mut().zip(unions) {
            p.usage = u;
        }
    }
    images
}
