//! What each program binds (set 0, pushed descriptors) and its push constants, as the Rust side uses
//! them. `tests/interface.rs` reflects the SPIR-V and checks every table here against it.

/// Kind of a descriptor, as the shaders declare it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DescriptorKind {
    /// `sampler2D` (combined image sampler).
    SampledImage,
    /// `image2D` (storage image).
    StorageImage,
    UniformBuffer,
    StorageBuffer,
}

/// One binding of set 0: `count` > 1 for arrays (`sampler2D tsm[4]`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Binding {
    pub binding: u32,
    pub kind: DescriptorKind,
    pub count: u32,
}

/// A pipeline's shader modules and the interface they share.
#[derive(Clone, Copy, Debug)]
pub struct Program {
    pub name: &'static str,
    /// Module names below `shaders/`: one compute module, or a vertex and a fragment module.
    pub modules: &'static [&'static str],
    pub bindings: &'static [Binding],
    pub push_constant_bytes: u32,
}

pub const MAX_LIGHTS: usize = 4;
pub const MAX_GAUSSIANS: usize = 8;

const fn b(binding: u32, kind: DescriptorKind, count: u32) -> Binding {
    Binding {
        binding,
        kind,
        count,
    }
}
use DescriptorKind::{
    SampledImage as S, StorageBuffer as B, StorageImage as I, UniformBuffer as U,
};

/// `first` then `then`, as one array of `N` = `A` + `B` bindings (a table that extends another).
const fn concat<const A: usize, const B: usize, const N: usize>(
    first: [Binding; A],
    then: [Binding; B],
) -> [Binding; N] {
    assert!(A + B == N, "concat: N must be A + B");
    let mut out = [b(0, U, 0); N];
    let mut i = 0;
    while i < N {
        out[i] = if i < A { first[i] } else { then[i - A] };
        i += 1;
    }
    out
}

/// Bindings 0 to 5 of the two passes that light the skin, `irradiance.frag` (texture space) and
/// `screen_lit.frag` (screen space), which call the same `lighting.glsl` functions on the same
/// inputs: the frame block, the lights' shadow maps, the albedo, normal and specular maps and the
/// rho_dt table. `skin_render::passes::irradiance::lighting_descriptors` fills them.
const LIT: [Binding; 6] = [
    b(0, U, 1),
    b(1, S, MAX_LIGHTS as u32),
    b(2, S, 1),
    b(3, S, 1),
    b(4, S, 1),
    b(5, S, 1),
];

/// Bindings 0 to 3 of every pass of the skin's blur chain: (irradiance, stretch and thickness) in,
/// the same blurred out.
const CHAIN: [Binding; 4] = [b(0, S, 1), b(1, S, 1), b(2, I, 1), b(3, I, 1)];

pub const SHADOW: Program = Program {
    name: "shadow",
    modules: &["shadow.vert", "shadow.frag"],
    bindings: &[b(0, U, 1)],
    push_constant_bytes: std::mem::size_of::<ShadowPush>() as u32,
};
pub const IRRADIANCE: Program = Program {
    name: "irradiance",
    modules: &["uv_space.vert", "irradiance.frag"],
    bindings: &LIT,
    push_constant_bytes: 0,
};
/// One pass of a plain separable blur (`src`, stretch map) -> `dst` (the proof frame, tools).
pub const BLUR: Program = Program {
    name: "blur",
    modules: &["blur.comp"],
    bindings: &[b(0, S, 1), b(1, S, 1), b(2, I, 1)],
    push_constant_bytes: std::mem::size_of::<BlurPush>() as u32,
};
/// One pass of the skin's blur chain: (irradiance, stretch and thickness) -> the same, blurred.
pub const BLUR_CHAIN: Program = Program {
    name: "blur-chain",
    modules: &["blur_chain.comp"],
    bindings: &CHAIN,
    push_constant_bytes: std::mem::size_of::<BlurPush>() as u32,
};
/// The same pass reading the stretch-and-thickness texture at three of the seven taps on the fixed
/// loop (`blur_chain_lean.comp`: `[render] lean_chain` with TSM on).
pub const BLUR_CHAIN_LEAN: Program = Program {
    name: "blur-chain-lean",
    modules: &["blur_chain_lean.comp"],
    bindings: &CHAIN,
    push_constant_bytes: std::mem::size_of::<BlurPush>() as u32,
};
/// The blur programs' (`BLUR`, `BLUR_CHAIN`, `BLUR_CHAIN_LEAN`, `BLUR_CHAIN_TILED`, `BLUR_CHAIN_ACC`) specialization
/// constant `constant_id = 0`: which kernels the pipeline's passes may need.
pub use crate::constants::BlurKernels;
/// The same pass with its taps read from a workgroup-shared tile (`blur_chain_tiled.comp`): one
/// workgroup per [`BLUR_TILE`] output texels along the pass's direction.
pub const BLUR_CHAIN_TILED: Program = Program {
    name: "blur-chain-tiled",
    modules: &["blur_chain_tiled.comp"],
    bindings: &CHAIN,
    push_constant_bytes: std::mem::size_of::<BlurPush>() as u32,
};
/// A blur chain U pass that also adds its input's share of the final pass's diffuse sum into the
/// accumulation image (`blur_chain_acc.comp`, `passes/accumulate.rs`): [`BLUR_CHAIN`]'s bindings,
/// then (acc, TSM term, transmission table); the rendered stretch is binding 1 (the first share is
/// texture 0's).
pub const BLUR_CHAIN_ACC: Program = Program {
    name: "blur-chain-acc",
    modules: &["blur_chain_acc.comp"],
    bindings: &concat::<4, 3, 7>(CHAIN, [b(4, I, 1), b(5, S, 1), b(6, S, 1)]),
    push_constant_bytes: std::mem::size_of::<BlurAccumulatePush>() as u32,
};
/// One chain texture's share of the final pass's diffuse sum added into the accumulation image
/// (`passes/accumulate.rs`): (B_i, S_i, acc, rendered stretch, TSM term, transmission table).
pub const ACCUMULATE: Program = Program {
    name: "accumulate",
    modules: &["accumulate.comp"],
    bindings: &[
        b(0, S, 1),
        b(1, S, 1),
        b(2, I, 1),
        b(3, S, 1),
        b(4, S, 1),
        b(5, S, 1),
    ],
    push_constant_bytes: std::mem::size_of::<AccumulatePush>() as u32,
};
/// Seams, once per mesh and irradiance size: (irradiance, the gutter tiles buffer it lists).
pub const GUTTER_TILES: Program = Program {
    name: "gutter_tiles",
    modules: &["gutter_tiles.comp"],
    bindings: &[b(0, S, 1), b(1, B, 1)],
    push_constant_bytes: 0,
};
/// Seams: (irradiance and shadow visibility, both dilated in place; the gutter tiles buffer).
pub const DILATE: Program = Program {
    name: "dilate",
    modules: &["dilate.comp"],
    bindings: &[b(0, I, 1), b(1, I, 1), b(2, B, 1)],
    push_constant_bytes: 0,
};
pub const COPY: Program = Program {
    name: "copy",
    modules: &["copy.comp"],
    bindings: &[b(0, S, 1), b(1, I, 1)],
    push_constant_bytes: 0,
};
pub const FINAL: Program = Program {
    name: "final",
    modules: &["camera.vert", "final.frag"],
    bindings: &[
        b(0, U, 1),
        b(1, S, MAX_GAUSSIANS as u32),
        b(2, S, 1),
        b(3, S, 1),
        b(4, S, 1),
        b(5, S, 1),
        b(6, S, 1),
        b(7, S, 1),
        b(8, S, MAX_LIGHTS as u32),
        b(9, S, MAX_GAUSSIANS as u32),
        b(10, S, 1),
        b(11, S, 1),
        b(12, S, 1),
    ],
    push_constant_bytes: 0,
};
/// The bench's raster floor of the final pass (`skin_render::bench`): the mesh from the camera,
/// one sampled texture.
pub const RASTER_FLOOR: Program = Program {
    name: "raster-floor",
    modules: &["camera.vert", "raster_floor.frag"],
    bindings: &[b(0, U, 1), b(1, S, 1)],
    push_constant_bytes: 0,
};
/// The viewer's display pass (`skin_render::display`): one image of the frame through exposure,
/// a tone curve and the sRGB encoding into the target.
pub const DISPLAY: Program = Program {
    name: "display",
    modules: &["display.vert", "display.frag"],
    bindings: &[b(0, S, 1)],
    push_constant_bytes: std::mem::size_of::<DisplayPush>() as u32,
};
pub const PROOF_MESH: Program = Program {
    name: "proof-mesh",
    modules: &["proof/mesh.vert", "proof/mesh.frag"],
    bindings: &[b(0, S, 1)],
    push_constant_bytes: std::mem::size_of::<ProofMeshPush>() as u32,
};
pub const PROOF_COMPOSITE: Program = Program {
    name: "proof-composite",
    modules: &["proof/composite.comp"],
    bindings: &[b(0, S, 1), b(1, S, 1), b(2, I, 1)],
    push_constant_bytes: 0,
};

// The screen-space method (`[render] method = "screen"`, Jimenez et al. 2015): the lit diffuse with
// its view depth, the separable blur along x then y, and the final pass. Each binds the screen
// block ([`ScreenUniforms`], `shaders/include/screen.glsl`) last.
pub const SCREEN_LIT: Program = Program {
    name: "screen-lit",
    modules: &["camera.vert", "screen_lit.frag"],
    // The lit inputs, then the screen block and the thin-region transmission table.
    bindings: &concat::<6, 2, 8>(LIT, [b(6, U, 1), b(7, S, 1)]),
    push_constant_bytes: 0,
};
pub const SCREEN_BLUR: Program = Program {
    name: "screen-blur",
    modules: &["screen_blur.comp"],
    bindings: &[b(0, S, 1), b(1, S, 1), b(2, I, 1), b(3, U, 1)],
    push_constant_bytes: std::mem::size_of::<ScreenBlurPush>() as u32,
};
pub const SCREEN_FINAL: Program = Program {
    name: "screen-final",
    modules: &["camera.vert", "screen_final.frag"],
    bindings: &[
        b(0, U, 1),
        b(1, S, 1),
        b(2, S, 1),
        b(3, S, 1),
        b(4, S, 1),
        b(5, S, 1),
        b(6, S, 1),
        b(7, S, MAX_LIGHTS as u32),
        b(8, U, 1),
    ],
    push_constant_bytes: 0,
};

/// Every program, for the interface test and for pipeline creation.
pub const PROGRAMS: &[Program] = &[
    SHADOW,
    IRRADIANCE,
    BLUR,
    BLUR_CHAIN,
    BLUR_CHAIN_LEAN,
    BLUR_CHAIN_TILED,
    BLUR_CHAIN_ACC,
    ACCUMULATE,
    GUTTER_TILES,
    DILATE,
    COPY,
    FINAL,
    RASTER_FLOOR,
    DISPLAY,
    PROOF_MESH,
    PROOF_COMPOSITE,
    SCREEN_LIT,
    SCREEN_BLUR,
    SCREEN_FINAL,
];

/// Plain-old-data values that go to the GPU byte for byte.
///
/// # Safety
/// Implementors are `#[repr(C)]`, contain only `f32`/`u32` fields and arrays of them, and have no padding.
pub unsafe trait Pod: Copy + 'static {
    fn as_bytes(&self) -> &[u8] {
        // SAFETY: the trait's contract: repr(C), no padding, every byte initialised.
        unsafe {
            std::slice::from_raw_parts(
                (self as *const Self).cast::<u8>(),
                std::mem::size_of::<Self>(),
            )
        }
    }
}

/// `shadow.vert` push constants.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct ShadowPush {
    pub light: u32,
}

/// `blur.comp` / `blur_chain.comp` push constants.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct BlurPush {
    pub direction: [f32; 2],
    pub sigma_mm: f32,
    pub texels_per_mm: f32,
    /// [`BLUR_USE_STRETCH`], [`BLUR_COVERAGE`], [`BLUR_DENSE`].
    pub flags: u32,
}
pub use crate::constants::{BLUR_COVERAGE, BLUR_DENSE, BLUR_TILE, BLUR_USE_STRETCH};

/// `accumulate.comp` push constants.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct AccumulatePush {
    /// rgb: the Gaussian's weights w_i; a: its variance v_i (mm²).
    pub weight: [f32; 4],
    /// i: the transmission table's row.
    pub gaussian: u32,
    pub pad: u32,
}

/// `accumulate.glsl`'s specialization constants, fixed per pipeline: which share of the sum a pass
/// adds (`passes/accumulate.rs`). Constants and not flags, so that what a share does not do is
/// compiled out (llvmpipe runs both sides of a branch).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct AccumulateVariant {
    /// `ACC_INIT`: the first share, which starts the sum (loads none) and stores each texel's
    /// distance to its light-facing (u, v).
    pub init: bool,
    /// `ACC_FULL`: the chain texture has the sum's resolution (read at the texel; else
    /// bilinearly at its centre, `[render] reduced_blur`).
    pub full: bool,
    /// `ACC_TSM`: add the light through thin regions (translucent shadow maps on).
    pub tsm: bool,
}

impl AccumulateVariant {
    /// `accumulate.comp`'s constants (`constant_id` 0 to 2).
    pub fn constants(self) -> [u32; 3] {
        [self.init, self.full, self.tsm].map(u32::from)
    }

    /// `blur_chain_acc.comp`'s: the blur's [`BlurKernels`] (`constant_id` 0), then these (1
    /// to 3).
    pub fn with_blur_kernels(self, kernels: BlurKernels) -> [u32; 4] {
        let [init, full, tsm] = self.constants();
        [kernels as u32, init, full, tsm]
    }
}

/// `blur_chain_acc.comp` push constants: the blur pass's, then the accumulation's (std430: the
/// vec4 at offset 32, after two padding words).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct BlurAccumulatePush {
    pub blur: BlurPush,
    /// i: the transmission table's row.
    pub gaussian: u32,
    pub pad: [u32; 2],
    /// rgb: the Gaussian's weights w_i; a: its variance v_i (mm²).
    pub weight: [f32; 4],
}
const _: () = assert!(std::mem::offset_of!(BlurAccumulatePush, weight) == 32);

/// `final.frag`'s specialization constants, fixed per pipeline: which of its two ways each part of
/// the pass takes. Constants and not push constants so that the path not taken is compiled out: a
/// CPU device (llvmpipe) runs both sides of every branch under a lane mask, and there the unused
/// chain sum and per-pixel PCF cost 2.8x the rest of the pass (issue 12); a GPU keeps fewer
/// registers for it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FinalVariant {
    /// `constant_id = 0`, `ACCUMULATED`: the diffuse sum is read from the accumulation image
    /// (binding 11); false: summed from the chain's textures in the final pass.
    pub accumulated: bool,
    /// `constant_id = 1`, `TEXTURE_SHADOWS`: the specular's shadows are read from the irradiance
    /// pass's shadow visibility in texture space (binding 12); false: the 3x3 PCF of each light's
    /// shadow map (binding 8) per pixel.
    pub texture_shadows: bool,
    /// `constant_id = 2`, `LIGHTS`: the frame's light count (at most [`MAX_LIGHTS`]), so that the
    /// specular's loop over the lights has a fixed length: with the count from the uniform block
    /// the pass took 1.5x as long on lavapipe (issue 12).
    pub lights: u32,
}

impl FinalVariant {
    /// The constants in `constant_id` order.
    pub fn constants(self) -> [u32; 3] {
        [
            u32::from(self.accumulated),
            u32::from(self.texture_shadows),
            self.lights,
        ]
    }
}

/// `display.frag` push constants.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DisplayPush {
    /// rgb: per-channel multiplier (exposure included).
    pub scale: [f32; 4],
    /// rgb: added after the scale (exposure included).
    pub offset: [f32; 4],
    /// Where the image goes, in target pixels: x, y of its top-left corner, width, height.
    pub rect: [f32; 4],
    /// [`DISPLAY_TONEMAP_NONE`], `_CLAMP`, `_REINHARD` or `_ACES`.
    pub tonemap: u32,
    /// 1: the shader applies the sRGB encoding (UNORM targets).
    pub encode_srgb: u32,
    pub pad: [u32; 2],
}
pub const DISPLAY_TONEMAP_NONE: u32 = 0;
pub const DISPLAY_TONEMAP_CLAMP: u32 = 1;
pub const DISPLAY_TONEMAP_REINHARD: u32 = 2;
pub const DISPLAY_TONEMAP_ACES: u32 = 3;

/// `proof/mesh.*` push constants.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct ProofMeshPush {
    pub view_proj: [[f32; 4]; 4],
    pub light_dir: [f32; 4],
}

/// One light in [`FrameUniforms`] (std140, mirrors `struct Light` in `shaders/include/frame.glsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct LightUniform {
    /// xyz: position (mm, point) or unit direction towards the light (directional); w: 0 point, 1 directional.
    pub position_kind: [f32; 4],
    /// rgb: intensity W/sr (point) or irradiance at normal incidence (directional).
    pub radiance: [f32; 4],
    pub view_proj: [[f32; 4]; 4],
    /// x: depth bias (mm), y: 1 if the light has a shadow map, z: 1 / shadow map size, w: shadow texel (mm).
    pub shadow: [f32; 4],
    /// x: nearest distance from the light the shadow map stores (mm), y: the span above it (mm):
    /// the map stores (distance - x) / y (the mesh's bounding box: `FrameState::light_depth_range`).
    pub depth_range: [f32; 4],
}

/// The per-frame uniform block (`frame.glsl`, binding 0 of the skin passes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct FrameUniforms {
    pub view_proj: [[f32; 4]; 4],
    pub camera_pos: [f32; 4],
    /// rgb: mean environment radiance; w: `(1 - rho_dt_mean) / rho_s`, the exit factor's
    /// normalisation (`ResolvedMaterial::exit_lobe_albedo`, `final.frag`).
    pub environment: [f32; 4],
    /// x: rho_s, y: Beckmann roughness m, z: mix, w: Fresnel F0.
    pub material: [f32; 4],
    /// x: tsm, y: stretch, z: specular, w: seams (1 = on).
    pub flags: [f32; 4],
    /// x: lights, y: gaussians, z: irradiance size (texels), w: mean texels per mm.
    pub counts: [f32; 4],
    /// x: variance mm^2, yzw: weights r, g, b.
    pub gaussians: [[f32; 4]; MAX_GAUSSIANS],
    pub lights: [LightUniform; MAX_LIGHTS],
    /// rgb: order-2 spherical-harmonic coefficients of the environment radiance (9).
    pub environment_sh: [[f32; 4]; 9],
}

// SAFETY: all five are repr(C) aggregates of f32/u32 with sizes that are multiples of 4 and no padding
/// Taps on each side of the centre of the screen-space kernel (`SCREEN_SIDE_TAPS` in
/// `screen.glsl`): 2 x 12 + 1 = 25 taps per pass, Jimenez et al.'s highest quality.
pub const SCREEN_SIDE_TAPS: usize = 12;

/// `screen_blur.comp` push constants.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct ScreenBlurPush {
    /// 0: along x (the first pass), 1: along y.
    pub axis: u32,
}

/// The screen-space method's block (`screen.glsl`, std140): the separable kernel of the frame's
/// material and what turns millimetres into pixels.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct ScreenUniforms {
    /// x: focal length in pixels, target height / (2 tan(fov_y / 2)) (pixels per mm at a view
    /// depth of 1 mm); y: Gaussians in the kernel; z: 1 if thin-region transmission is on.
    pub params: [f32; 4],
    /// rgb: the profile's total diffuse reflectance Rd (sum of the Gaussians' weights).
    pub rd: [f32; 4],
    /// 1 / (2 v_i) of Gaussian i (mm^-2), four per vec4.
    pub inv_two_variance: [[f32; 4]; MAX_GAUSSIANS / 4],
    /// Tap k: rgb its weight (normalised: the centre plus both sides sum to 1 per channel), a its
    /// offset in mm along the surface (tap 0 is the centre; taps k >= 1 are at +-offset).
    pub taps: [[f32; 4]; SCREEN_SIDE_TAPS + 1],
    /// `[k * MAX_GAUSSIANS + i]`: rgb the share of Gaussian i in tap k's weight (sums to 1 over i).
    pub shares: [[f32; 4]; (SCREEN_SIDE_TAPS + 1) * MAX_GAUSSIANS],
}

impl Default for ScreenUniforms {
    fn default() -> Self {
        ScreenUniforms {
            params: [0.0; 4],
            rd: [0.0; 4],
            inv_two_variance: [[0.0; 4]; MAX_GAUSSIANS / 4],
            taps: [[0.0; 4]; SCREEN_SIDE_TAPS + 1],
            shares: [[0.0; 4]; (SCREEN_SIDE_TAPS + 1) * MAX_GAUSSIANS],
        }
    }
}

/// Size of `Screen` in std140, which [`ScreenUniforms`] must match.
pub const SCREEN_UNIFORMS_STD140_BYTES: usize =
    16 * (2 + MAX_GAUSSIANS / 4 + (SCREEN_SIDE_TAPS + 1) + (SCREEN_SIDE_TAPS + 1) * MAX_GAUSSIANS);
const _: () = assert!(std::mem::size_of::<ScreenUniforms>() == SCREEN_UNIFORMS_STD140_BYTES);
const _: () = assert!(MAX_GAUSSIANS % 4 == 0);

// SAFETY: both are repr(C) aggregates of f32/u32 with no padding (4-byte fields, 4-byte aligned).
unsafe impl Pod for ScreenBlurPush {}
unsafe impl Pod for ScreenUniforms {}

// SAFETY: all of these are repr(C) aggregates of f32/u32 with sizes that are multiples of 4 and no padding
// (every field is 4-byte aligned and the structs end on a 4-byte boundary).
unsafe impl Pod for ShadowPush {}
unsafe impl Pod for BlurPush {}
unsafe impl Pod for AccumulatePush {}
unsafe impl Pod for BlurAccumulatePush {}
unsafe impl Pod for ProofMeshPush {}
unsafe impl Pod for DisplayPush {}
unsafe impl Pod for FrameUniforms {}

/// Size of `Frame` in std140, which [`FrameUniforms`] must match.
pub const FRAME_UNIFORMS_STD140_BYTES: usize =
    64 + 5 * 16 + MAX_GAUSSIANS * 16 + MAX_LIGHTS * (4 * 16 + 64) + 9 * 16;
const _: () = assert!(std::mem::size_of::<FrameUniforms>() == FRAME_UNIFORMS_STD140_BYTES);
