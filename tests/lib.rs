//! Shared helpers for the workspace-level integration tests: render a scene through the real
//! renderer under validation + synchronization validation (and fail on any message or leak), fetch
//! dumped intermediates as [`RgbaImage`]s, map camera pixels onto the z = 0 plane, write small
//! albedo maps, and compare images over an interior region.

use std::path::{Path, PathBuf};

use glam::{Mat4, Vec3, Vec4};
use skin_render::cpu_reference::{gaussian_kernel, RgbaImage};
use skin_render::renderer::{FrameOptions, FrameOutput, FrameTarget, ImageState, Renderer};
use skin_render::scene::Camera;
use skin_render::{ResolvedMaterial, Scene};
use skin_vk::{vk, Context};

/// What [`render`] returns: the resolved material and one output per requested frame.
pub struct Rendered {
    pub material: ResolvedMaterial,
    pub mean_texels_per_mm: f32,
    pub frames: Vec<FrameOutput>,
}

/// Parses scene TOML (relative paths against `base`), panicking with the parser's message.
pub fn scene(toml: &str, base: &Path, label: &str) -> Scene {
    Scene::from_toml_str(toml, base, label).unwrap_or_else(|e| panic!("{label}: {e}"))
}

/// A 40 x 40 mm slab `thickness_mm` thick, white albedo, lit from behind only by a directional light
/// of irradiance `e0` along +z and seen face-on from 60 mm (128², no environment): the back-lit slab
/// of the thin-region tests, as scene TOML. Its `[render]` has 256² shadow maps and no specular;
/// `render` is appended.
pub fn back_lit_slab_toml(preset: &str, thickness_mm: f32, e0: f64, render: &str) -> String {
    format!(
        r#"
        [camera]
        position = [0.0, 0.0, 60.0]
        target = [0.0, 0.0, 0.0]
        fov_y_deg = 30.0
        width = 128
        height = 128
        [[light]]
        kind = "directional"
        direction = [0.0, 0.0, 1.0]
        irradiance = [{e0}, {e0}, {e0}]
        [environment]
        constant = [0.0, 0.0, 0.0]
        [mesh]
        primitive = "slab"
        size = [40.0, 40.0]
        thickness = {thickness_mm}
        segments = 4
        [material]
        preset = "{preset}"
        albedo = [1.0, 1.0, 1.0]
        [render]
        shadow_size = 256
        specular = false
        {render}
        "#
    )
}

/// The two-light sphere: a skin1 sphere (radius 30 mm) seen from `distance_mm` along +z (20 mm
/// above its centre), a key light in front and a coloured back light, a dim constant environment,
/// `map_size`² irradiance and shadow maps. [`Default`] is the per-frame tests' scene
/// ([`two_light_sphere`]); the display test sees it closer, brighter, with 4 Gaussians and maps as
/// large as its target (so that every display texel is one map texel).
pub struct TwoLightSphere<'a> {
    /// The target's width and height.
    pub size: u32,
    pub distance_mm: f32,
    /// The key light's intensity (W/sr).
    pub key_intensity: [f32; 3],
    /// The irradiance and shadow maps' side.
    pub map_size: u32,
    /// Appended to the `[material]` table (for example `"gaussian_count = 4"`).
    pub material: &'a str,
    /// Appended to the `[render]` table (for example `"tsm = true"`).
    pub render: &'a str,
}

impl Default for TwoLightSphere<'_> {
    fn default() -> Self {
        TwoLightSphere {
            size: 96,
            distance_mm: 160.0,
            key_intensity: [40000.0; 3],
            map_size: 128,
            material: "",
            render: "",
        }
    }
}

impl TwoLightSphere<'_> {
    pub fn scene(&self, label: &str) -> Scene {
        let TwoLightSphere {
            size,
            distance_mm,
            key_intensity,
            map_size,
            material,
            render,
        } = self;
        let text = format!(
            r#"
            [camera]
            position = [0.0, 20.0, {distance_mm:?}]
            target = [0.0, 0.0, 0.0]
            width = {size}
            height = {size}
            [[light]]
            kind = "point"
            position = [150.0, 100.0, 200.0]
            intensity = {key_intensity:?}
            [[light]]
            kind = "point"
            position = [-100.0, 50.0, -250.0]
            intensity = [60000.0, 50000.0, 40000.0]
            [environment]
            constant = [0.05, 0.05, 0.06]
            [mesh]
            primitive = "sphere"
            radius = 30.0
            segments = 32
            [material]
            preset = "skin1"
            {material}
            [render]
            irradiance_size = {map_size}
            shadow_size = {map_size}
            {render}
            "#
        );
        scene(&text, Path::new("."), label)
    }
}

/// The per-frame tests' two-light sphere ([`TwoLightSphere::default`]) at `size`², `render`
/// appended to its `[render]` table.
pub fn two_light_sphere(size: u32, render: &str, label: &str) -> Scene {
    TwoLightSphere {
        size,
        render,
        ..Default::default()
    }
    .scene(label)
}

/// A camera at `eye` looking at the origin (+y up): how the albedo-edge tests see the edge scene.
pub struct EdgeView {
    pub eye: [f32; 3],
    pub fov_y_deg: f32,
    pub width: u32,
    pub height: u32,
}

/// Writes `edge.png` into `dir`: `tex`² texels, black left of column `tex / 2` and white from it.
/// On the plane primitive (u = 0.5 + x / size) the edge is at x = 0.
pub fn write_edge_png(dir: &Path, tex: u32) {
    write_png(&dir.join("edge.png"), tex, tex, |x, _| {
        if x < tex / 2 {
            [0, 0, 0]
        } else {
            [255, 255, 255]
        }
    });
}

/// The albedo-edge scene as TOML: a `plane_mm` square plane facing +z under a directional light of
/// irradiance `e0` along its normal, no environment, `edge.png` ([`write_edge_png`]) as albedo with
/// mix = 1 (so the edge is in the irradiance, before the blurs), seen from `view`. `material` is the
/// profile's `[material]` keys, `render` is prepended to `[render]`, which has 256² shadow maps, no
/// specular and no translucent shadow maps.
pub fn albedo_edge_toml(
    view: &EdgeView,
    plane_mm: f32,
    e0: f64,
    material: &str,
    render: &str,
) -> String {
    let EdgeView {
        eye,
        fov_y_deg,
        width,
        height,
    } = view;
    format!(
        r#"
        [camera]
        position = {eye:?}
        target = [0.0, 0.0, 0.0]
        fov_y_deg = {fov_y_deg:?}
        width = {width}
        height = {height}
        [[light]]
        kind = "directional"
        direction = [0.0, 0.0, -1.0]
        irradiance = [{e0}, {e0}, {e0}]
        [environment]
        constant = [0.0, 0.0, 0.0]
        [mesh]
        primitive = "plane"
        size = [{plane_mm}, {plane_mm}]
        segments = 4
        [material]
        {material}
        albedo_map = "edge.png"
        mix = 1.0
        [render]
        {render}
        shadow_size = 256
        specular = false
        tsm = false
        "#
    )
}

/// The middle row of `img` across the edge: per pixel, the x (mm) on the plane z = 0 that its centre
/// sees, and its rgb.
pub fn middle_row_on_plane(img: &RgbaImage, cam: &Camera) -> Vec<(f64, [f64; 3])> {
    let row = img.height / 2;
    (0..img.width)
        .map(|px| {
            let x = pixel_on_plane_z0(cam, px, row)
                .expect("pixel sees the plane")
                .x;
            let c = img.get(px, row);
            (x as f64, [0, 1, 2].map(|k| c[k] as f64))
        })
        .collect()
}

/// The albedo map's bilinear ramp across the edge: the texel centres half a texel (`texel_mm`) on
/// either side of it read 0 and 1.
pub fn edge_ramp(x: f64, texel_mm: f64) -> f64 {
    (0.5 + x / texel_mm).clamp(0.0, 1.0)
}

/// Renders `frames` of `scene` with every intermediate dumped, on a fresh validated context, then
/// destroys everything and requires `ctx.finish()` to report no validation message and no leak.
pub fn render(label: &str, scene: &Scene, frames: &[u32]) -> Rendered {
    render_with(label, scene, frames, |_, _| {})
}

/// [`render`], calling `set(renderer, frame)` before each frame: one renderer rendering a scene
/// several ways (a switch on in one frame, off in the next).
pub fn render_with(
    label: &str,
    scene: &Scene,
    frames: &[u32],
    mut set: impl FnMut(&mut Renderer, u32),
) -> Rendered {
    let ctx = skin_vk::testing::test_context(label);
    let mut renderer =
        Renderer::new(&ctx, scene).unwrap_or_else(|e| panic!("{label}: Renderer::new: {e}"));
    let mut outputs = Vec::new();
    for &f in frames {
        set(&mut renderer, f);
        let out = renderer
            .render(
                &ctx,
                f,
                FrameOptions {
                    readback: true,
                    dump_passes: true,
                },
            )
            .unwrap_or_else(|e| panic!("{label}: frame {f}: {e}"));
        outputs.push(out);
    }
    let material = renderer.material().clone();
    let mean_texels_per_mm = renderer.mean_texels_per_mm();
    renderer.destroy(&ctx);
    ctx.finish()
        .unwrap_or_else(|e| panic!("{label}: validation messages or leaks: {e}"));
    Rendered {
        material,
        mean_texels_per_mm,
        frames: outputs,
    }
}

/// `s` at the paper's row (d'Eon et al. 2007's timings): 1024² irradiance, shadow maps and image,
/// with `reduced_blur` as given.
pub fn paper_row(mut s: Scene, reduced_blur: bool) -> Scene {
    s.render.irradiance_size = 1024;
    s.render.shadow_size = 1024;
    s.camera.width = 1024;
    s.camera.height = 1024;
    s.render.reduced_blur = reduced_blur;
    s
}

/// The default scene (the head scan: key and back light, translucent shadow maps, stretch, seams)
/// at [`paper_row`].
pub fn head_at_paper_row(reduced_blur: bool) -> Scene {
    let s = Scene::default_scene().expect("the default scene (the head scan)");
    let r = &s.render;
    assert!(
        r.tsm && r.stretch && r.seams && s.lights.len() == 2,
        "the default scene: key + back light, TSM, stretch, seams"
    );
    paper_row(s, reduced_blur)
}

/// The head scan seen from behind, `width` x `height`: its main UV seam runs down the back
/// midline, where the seams' dilation and coverage-aware blurs show (`render_head_scan.rs`).
pub fn head_scan_back_camera(width: u32, height: u32) -> Camera {
    Camera {
        position: [0.0, 20.0, -650.0],
        target: [0.0, -20.0, -80.0],
        up: [0.0, 1.0, 0.0],
        fov_y_deg: 30.0,
        width,
        height,
    }
}

/// `2 int_0^1 max(0, 1 - rho_s a(mu)) mu dmu`, a the Kelemen / Szirmay-Kalos lobe's albedo
/// (`skin_render::tables::specular_albedo`, F0 = 0.028): the cosine-weighted mean of the diffuse
/// transmission factor, by the midpoint rule at 1000 points of t = mu^2 (2 mu dmu = dt), finer
/// than the renderer's own (`skin_render::material::rho_dt_mean`, 64 points).
pub fn exit_factor_mean(rho_s: f64, m: f64) -> f64 {
    use skin_render::tables::{specular_albedo, SKIN_F0};
    const N: usize = 1000;
    (0..N)
        .map(|i| {
            let mu = ((i as f64 + 0.5) / N as f64).sqrt();
            (1.0 - rho_s * specular_albedo(mu, m, SKIN_F0, 96, 192)).max(0.0)
        })
        .sum::<f64>()
        / N as f64
}

/// A dumped intermediate (`"irradiance"`, `"blur3"`, `"stretch"`, `"final"`, ...) as an image.
pub fn dump(out: &FrameOutput, name: &str) -> RgbaImage {
    let (_, w, h, data) = out
        .dumps
        .iter()
        .find(|(n, ..)| n == name)
        .unwrap_or_else(|| {
            let names: Vec<_> = out.dumps.iter().map(|d| d.0.as_str()).collect();
            panic!("no dump named {name:?}; have {names:?}")
        });
    to_image(*w, *h, data)
}

/// The final frame (linear radiance).
pub fn final_image(out: &FrameOutput) -> RgbaImage {
    to_image(out.width, out.height, &out.image)
}

fn to_image(w: u32, h: u32, data: &[f32]) -> RgbaImage {
    assert_eq!(data.len(), (w * h * 4) as usize, "image size");
    RgbaImage {
        width: w as usize,
        height: h as usize,
        data: data
            .chunks_exact(4)
            .map(|c| [c[0], c[1], c[2], c[3]])
            .collect(),
    }
}

/// A fresh, empty folder under the system temp dir for files a test writes, its own per call:
/// tests of one binary run in parallel, and several call the same helper (render_screen.rs's three
/// edge tests share `edge_dir`), so a folder named by the tag and process alone was emptied by one
/// test while another read its files ("edge.png does not exist", once in CI).
pub fn temp_dir(tag: &str) -> PathBuf {
    static CALLS: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let name = format!("skin-tests-{tag}-{}-{call}", std::process::id());
    let dir = std::env::temp_dir().join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create temp dir");
    dir
}

/// Writes an 8-bit RGB PNG, `f(x, y)` per texel, top row first (as the renderer samples it).
pub fn write_png(path: &Path, w: u32, h: u32, f: impl Fn(u32, u32) -> [u8; 3]) {
    let img = image::RgbImage::from_fn(w, h, |x, y| image::Rgb(f(x, y)));
    img.save(path)
        .unwrap_or_else(|e| panic!("write {}: {e}", path.display()));
}

/// Asserts that `test` is within `bound` relative RMS of `reference` over the head or whatever is
/// lit ([`relative_rms`], at least `min_pixels` of it), naming `what` is compared with what; on
/// failure first writes the pictures ([`write_comparison_pngs`]) under `tag`. `rel` and `pixels`
/// are what [`relative_rms`] measured.
pub fn assert_relative_rms_within(
    tag: &str,
    what: &str,
    (test, reference): (&RgbaImage, &RgbaImage),
    (rel, pixels): (f64, usize),
    (bound, min_pixels): (f64, usize),
) {
    assert!(pixels > min_pixels, "{tag}: only {pixels} pixels in view");
    if rel > bound {
        write_comparison_pngs(tag, test, reference);
    }
    assert!(
        rel <= bound,
        "{tag}: {what} is {:.4} % RMS (bound {:.2} %)",
        100.0 * rel,
        100.0 * bound
    );
}

/// A failed image comparison's pictures, in a new folder named by `tag`: `reference.png`,
/// `test.png` (both gamma 2.2) and `difference_x50.png` (the absolute RGB difference times 50).
pub fn write_comparison_pngs(tag: &str, test: &RgbaImage, reference: &RgbaImage) {
    let dir = temp_dir(tag);
    let (w, h) = (reference.width as u32, reference.height as u32);
    let byte = |v: f32| (v.clamp(0.0, 1.0).powf(1.0 / 2.2) * 255.0) as u8;
    let px = |img: &RgbaImage, x: u32, y: u32| img.get(x as usize, y as usize);
    let rgb = |c: [f32; 4]| [byte(c[0]), byte(c[1]), byte(c[2])];
    write_png(&dir.join("reference.png"), w, h, |x, y| {
        rgb(px(reference, x, y))
    });
    write_png(&dir.join("test.png"), w, h, |x, y| rgb(px(test, x, y)));
    write_png(&dir.join("difference_x50.png"), w, h, |x, y| {
        let (a, b) = (px(test, x, y), px(reference, x, y));
        [0, 1, 2].map(|c| byte(50.0 * (a[c] - b[c]).abs()))
    });
    eprintln!(
        "{tag}: reference, test and difference written to {}",
        dir.display()
    );
}

/// The point where the camera ray through the centre of pixel (px, py) meets the plane z = 0.
/// Vulkan NDC: y = -1 is the top row; [`Camera::proj`] flips y so that the top row shows +up.
pub fn pixel_on_plane_z0(cam: &Camera, px: usize, py: usize) -> Option<Vec3> {
    let inv = (cam.proj(1.0, 10_000.0) * cam.view()).inverse();
    let ndc_x = (px as f32 + 0.5) / cam.width as f32 * 2.0 - 1.0;
    let ndc_y = (py as f32 + 0.5) / cam.height as f32 * 2.0 - 1.0;
    let unproject = |z: f32| {
        let p: Vec4 = inv * Vec4::new(ndc_x, ndc_y, z, 1.0);
        p.truncate() / p.w
    };
    let (a, b) = (unproject(0.0), unproject(1.0));
    let d = b - a;
    if d.z.abs() < 1e-9 {
        return None;
    }
    let s = -a.z / d.z;
    (s > 0.0).then(|| a + d * s)
}

/// Camera-space projection of a world point to pixel coordinates (continuous, x right, y down).
pub fn project(cam: &Camera, p: Vec3) -> Option<[f32; 2]> {
    let vp: Mat4 = cam.proj(1.0, 10_000.0) * cam.view();
    let c = vp * p.extend(1.0);
    if c.w <= 0.0 {
        return None;
    }
    let (x, y) = (c.x / c.w, c.y / c.w);
    Some([
        (x + 1.0) * 0.5 * cam.width as f32,
        (y + 1.0) * 0.5 * cam.height as f32,
    ])
}

/// Separable Gaussian blur with different variances along x (U) and y (V), in texels^2,
/// clamp-to-edge: the reference for the stretch-corrected blur chain.
pub fn blur_aniso(img: &RgbaImage, var_u: f64, var_v: f64) -> RgbaImage {
    let pass = |src: &RgbaImage, k: &[f64], along_x: bool| {
        let r = (k.len() / 2) as isize;
        RgbaImage::from_fn(src.width, src.height, |x, y| {
            let mut acc = [0.0f64; 4];
            for (i, w) in k.iter().enumerate() {
                let o = i as isize - r;
                let (sx, sy) = if along_x {
                    (
                        (x as isize + o).clamp(0, src.width as isize - 1),
                        y as isize,
                    )
                } else {
                    (
                        x as isize,
                        (y as isize + o).clamp(0, src.height as isize - 1),
                    )
                };
                let c = src.get(sx as usize, sy as usize);
                for ch in 0..4 {
                    acc[ch] += w * c[ch] as f64;
                }
            }
            acc.map(|a| a as f32)
        })
    };
    let u = pass(img, &gaussian_kernel(var_u), true);
    pass(&u, &gaussian_kernel(var_v), false)
}

/// Comparison of two images over the texels `margin` or more from every border, RGB only.
#[derive(Debug, Clone, Copy)]
pub struct Diff {
    /// RMS of (test - reference) over the region and channels.
    pub rms: f64,
    /// Mean of the reference over the region and channels.
    pub mean: f64,
    /// Standard deviation of the reference (its contrast).
    pub std: f64,
    pub max_abs: f64,
}

impl Diff {
    /// RMS error relative to the reference's mean.
    pub fn rel_mean(&self) -> f64 {
        self.rms / self.mean
    }
    /// RMS error relative to the reference's contrast (standard deviation).
    pub fn rel_contrast(&self) -> f64 {
        self.rms / self.std
    }
}

pub fn diff_interior(test: &RgbaImage, reference: &RgbaImage, margin: usize) -> Diff {
    assert_eq!(
        (test.width, test.height),
        (reference.width, reference.height)
    );
    let (mut se, mut sum, mut sum2, mut max_abs, mut n) = (0.0, 0.0, 0.0, 0.0f64, 0.0);
    for y in margin..reference.height - margin {
        for x in margin..reference.width - margin {
            let (a, b) = (test.get(x, y), reference.get(x, y));
            for ch in 0..3 {
                let e = a[ch] as f64 - b[ch] as f64;
                se += e * e;
                sum += b[ch] as f64;
                sum2 += (b[ch] as f64).powi(2);
                max_abs = max_abs.max(e.abs());
                n += 1.0;
            }
        }
    }
    let mean = sum / n;
    Diff {
        rms: (se / n).sqrt(),
        mean,
        std: (sum2 / n - mean * mean).max(0.0).sqrt(),
        max_abs,
    }
}

/// Rec. 709 luminance of a linear RGB pixel.
pub fn luminance(c: [f32; 4]) -> f64 {
    0.2126 * c[0] as f64 + 0.7152 * c[1] as f64 + 0.0722 * c[2] as f64
}

/// RMS of the RGB difference over the RMS of `reference`, over the pixels whose reference
/// luminance exceeds 1e-3, and how many pixels that is.
pub fn relative_rms(test: &RgbaImage, reference: &RgbaImage) -> (f64, usize) {
    let (mut se, mut s2, mut count) = (0.0, 0.0, 0);
    for (a, b) in test.data.iter().zip(&reference.data) {
        if luminance(*b) <= 1e-3 {
            continue;
        }
        count += 1;
        for ch in 0..3 {
            se += (f64::from(a[ch]) - f64::from(b[ch])).powi(2);
            s2 += f64::from(b[ch]).powi(2);
        }
    }
    ((se / s2).sqrt(), count)
}

/// Whether every RGB value is finite.
pub fn all_finite(img: &RgbaImage) -> bool {
    img.data
        .iter()
        .all(|c| c[..3].iter().all(|v| v.is_finite()))
}

/// What an engine owns for frames in flight, made with raw Vulkan calls on the context's device:
/// per slot a command buffer, a fence (the engine's own: waiting on it is the engine's business,
/// not a call the renderer makes) and a target image, which the renderer records into through
/// [`Renderer::record`] as a [`FrameTarget`] in the state the slot's previous frame left it in.
pub struct EngineFrames {
    pool: vk::CommandPool,
    cmds: Vec<vk::CommandBuffer>,
    fences: Vec<vk::Fence>,
    pub targets: Vec<skin_vk::Image>,
    states: Vec<ImageState>,
}

impl EngineFrames {
    /// `slots` targets of `width` x `height` in `format` (colour attachment + transfer source).
    pub fn new(ctx: &Context, slots: usize, width: u32, height: u32, format: vk::Format) -> Self {
        let d = ctx.device();
        let info = vk::CommandPoolCreateInfo::default()
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER)
            .queue_family_index(ctx.queue_family());
        // SAFETY: valid create infos on the context's live device.
        let (pool, cmds, fences) = unsafe {
            let pool = d.create_command_pool(&info, None).expect("command pool");
            let alloc = vk::CommandBufferAllocateInfo::default()
                .command_pool(pool)
                .level(vk::CommandBufferLevel::PRIMARY)
                .command_buffer_count(slots as u32);
            let cmds = d.allocate_command_buffers(&alloc).expect("command buffers");
            let signalled = vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED);
            let fences = (0..slots)
                .map(|_| d.create_fence(&signalled, None).expect("fence"))
                .collect();
            (pool, cmds, fences)
        };
        let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
        let targets = (0..slots)
            .map(|i| {
                let desc = skin_vk::ImageDesc::new(
                    format!("engine target {i}"),
                    width,
                    height,
                    format,
                    usage,
                );
                ctx.create_image(&desc).expect("engine target")
            })
            .collect();
        EngineFrames {
            pool,
            cmds,
            fences,
            targets,
            states: vec![ImageState::UNDEFINED; slots],
        }
    }

    /// The engine's wait for the slot's previous frame, then a fresh command buffer for it.
    pub fn begin(&mut self, ctx: &Context, slot: usize) -> vk::CommandBuffer {
        let d = ctx.device();
        let cmd = self.cmds[slot];
        // SAFETY: the fence and command buffer are this object's; after the wait the command
        // buffer is not pending.
        unsafe {
            d.wait_for_fences(&[self.fences[slot]], true, u64::MAX)
                .expect("wait");
            d.reset_fences(&[self.fences[slot]]).expect("reset fence");
            d.reset_command_buffer(cmd, vk::CommandBufferResetFlags::empty())
                .expect("reset cmd");
            let begin = vk::CommandBufferBeginInfo::default()
                .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
            d.begin_command_buffer(cmd, &begin).expect("begin");
        }
        cmd
    }

    /// The slot's image as a frame target, left in `TRANSFER_SRC` for readback.
    pub fn target(&self, slot: usize) -> FrameTarget {
        let t = &self.targets[slot];
        FrameTarget::new(
            t.raw,
            t.view,
            t.desc.format,
            t.extent(),
            t.desc.usage,
            self.states[slot],
            ImageState::TRANSFER_SRC,
        )
    }

    /// End and submit the slot's command buffer, signalling its fence.
    pub fn submit(&mut self, ctx: &Context, slot: usize) {
        let d = ctx.device();
        let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(self.cmds[slot])];
        let submit = [vk::SubmitInfo2::default().command_buffer_infos(&cmds)];
        // SAFETY: the command buffer is recording; the fence was reset in `begin`; the queue is
        // used by this thread only.
        unsafe {
            d.end_command_buffer(self.cmds[slot]).expect("end");
            d.queue_submit2(ctx.queue(), &submit, self.fences[slot])
                .expect("submit");
        }
        self.states[slot] = ImageState::TRANSFER_SRC;
    }

    /// End the slot's command buffer without submitting it (a frame the engine drops).
    pub fn end_unsubmitted(&mut self, ctx: &Context, slot: usize) {
        // SAFETY: the command buffer is recording; it is reset before its next use.
        unsafe {
            ctx.device()
                .end_command_buffer(self.cmds[slot])
                .expect("end")
        };
        // Nothing will signal the fence: signal it with an empty submission.
        // SAFETY: the fence is unsignalled and not in use.
        unsafe {
            ctx.device()
                .queue_submit2(ctx.queue(), &[], self.fences[slot])
                .expect("empty submit")
        };
    }

    /// Wait for every slot's last frame.
    pub fn wait_all(&self, ctx: &Context) {
        // SAFETY: the fences are this object's and live.
        unsafe { ctx.device().wait_for_fences(&self.fences, true, u64::MAX) }.expect("wait");
    }

    /// The slot's image as RGBA f32 (after `wait_all`).
    pub fn read(&self, ctx: &Context, slot: usize) -> Vec<f32> {
        ctx.read_image_rgba_f32(&self.targets[slot], self.states[slot])
            .expect("read engine target")
    }

    pub fn destroy(self, ctx: &Context) {
        self.wait_all(ctx);
        let d = ctx.device();
        // SAFETY: every submission finished (waited above).
        unsafe {
            for f in &self.fences {
                d.destroy_fence(*f, None);
            }
            d.destroy_command_pool(self.pool, None);
        }
        for t in self.targets {
            ctx.destroy_image(t);
        }
    }
}

/// Largest absolute difference of two equally long RGBA buffers, and where (pixel index).
pub fn max_abs_diff(a: &[f32], b: &[f32]) -> (f64, usize) {
    assert_eq!(a.len(), b.len(), "image sizes differ");
    a.iter()
        .zip(b)
        .enumerate()
        .map(|(i, (x, y))| ((*x as f64 - *y as f64).abs(), i / 4))
        .fold((0.0, 0), |m, d| if d.0 > m.0 { d } else { m })
}

/// Writes `plate.obj` into `dir`: an 80 mm square ground at z = 0 and a 20 mm square plate 20 mm
/// above its centre, both facing +z (counter-clockwise seen from +z), one shared normal, UV islands
/// apart (ground [0, 0.45]^2, plate [0.55, 0.95]^2). For shadow and depth-step tests.
pub fn write_plate_over_ground(dir: &Path) {
    let obj = "\
v -40 -40 0\nv 40 -40 0\nv 40 40 0\nv -40 40 0\n\
v -10 -10 20\nv 10 -10 20\nv 10 10 20\nv -10 10 20\n\
vt 0 0\nvt 0.45 0\nvt 0.45 0.45\nvt 0 0.45\n\
vt 0.55 0.55\nvt 0.95 0.55\nvt 0.95 0.95\nvt 0.55 0.95\n\
vn 0 0 1\n\
f 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n\
f 5/5/1 6/6/1 7/7/1\nf 5/5/1 7/7/1 8/8/1\n";
    let path = dir.join("plate.obj");
    std::fs::write(&path, obj).unwrap_or_else(|e| panic!("write {}: {e}", path.display()));
}

/// The plate of [`write_plate_over_ground`] seen from 160 mm straight above (`size`² pixels, 28
/// degrees), lit by a directional light of irradiance `e0` from 45 degrees (travelling +x and down),
/// no environment, d'Eon's preset, 512² irradiance and 1024² shadow maps, as scene TOML. `material`
/// and `render` are appended to those sections.
pub fn plate_over_ground_toml(size: u32, e0: f64, material: &str, render: &str) -> String {
    format!(
        r#"
        [camera]
        position = [0.0, 0.0, 160.0]
        target = [0.0, 0.0, 0.0]
        up = [0.0, 1.0, 0.0]
        fov_y_deg = 28.0
        width = {size}
        height = {size}
        [[light]]
        kind = "directional"
        direction = [0.70710678, 0.0, -0.70710678]
        irradiance = [{e0}, {e0}, {e0}]
        [environment]
        constant = [0.0, 0.0, 0.0]
        [mesh]
        obj = "plate.obj"
        scale = 1.0
        [material]
        preset = "deon-skin"
        {material}
        [render]
        irradiance_size = 512
        shadow_size = 1024
        {render}
        "#
    )
}
