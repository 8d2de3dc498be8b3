//! skin as an engine uses it: `examples/c/engine.c`, compiled as strict C99 against `skin.h` and
//! linked against the shared library `libskin_capi.so` (what the README recommends; the static
//! library is linked by `c_example.rs`), creates its own instance (with its own messenger: validation + synchronization
//! validation), device, two target images, command buffers and fences on lavapipe, and has skin
//! record 8 frames into them with 2 in flight while it moves the camera and deforms the mesh. It
//! checks the misuse an engine could make along the way (documented codes, no crash), that steady
//! frames allocate nothing and block on nothing, and that the last frame's GPU times come back;
//! it exits 0 only with zero validation messages. This test then renders the state of its last
//! frame through the Rust API (`skin_render::Renderer::render`, the tools' readback path) and
//! compares the two images.

mod common;

use std::path::Path;
use std::process::Command;

use common::{build_static_lib, scratch, CRATE};
use skin_render::material::{AlbedoSource, MaterialDesc, ProfileSource};
use skin_render::renderer::{FrameOptions, Renderer};
use skin_render::scene::{Camera, Environment, EnvironmentSource, Light, MeshSource};
use skin_render::{Mesh, Scene};

/// Largest difference between the engine's image and the Rust path's, relative to the image's
/// peak. The Rust path reads back an RGBA16F image (half floats: 2^-11 relative), the engine's
/// target is RGBA32F, everything else is the same pipeline. Measured on lavapipe: max 2.44e-4
/// (one half-float step at the peak, 0.44), 5.5e-4 of the peak, rms 8.8e-5; the limit is 2.7x.
const MAX_REL_DIFF: f64 = 1.5e-3;

struct Dump {
    width: u32,
    height: u32,
    mesh: Mesh,
    camera: Camera,
    image: Vec<f32>,
}

fn read_dump(bytes: &[u8]) -> Dump {
    let mut at = 0;
    let mut u32s = |n: usize| -> Vec<u32> {
        let v = bytes[at..at + 4 * n]
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes(c.try_into().unwrap()))
            .collect();
        at += 4 * n;
        v
    };
    let header = u32s(4);
    let (width, height, vc, ic) = (header[0], header[1], header[2] as usize, header[3] as usize);
    let floats = |v: Vec<u32>| -> Vec<f32> { v.into_iter().map(f32::from_bits).collect() };
    let positions = floats(u32s(3 * vc));
    let normals = floats(u32s(3 * vc));
    let uvs = floats(u32s(2 * vc));
    let indices = u32s(ic);
    let cam = floats(u32s(10));
    let image = floats(u32s((width * height * 4) as usize));
    assert_eq!(at, bytes.len(), "the dump has trailing bytes");
    let v3 = |f: &[f32]| {
        f.chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect::<Vec<_>>()
    };
    let mut mesh = Mesh {
        positions: v3(&positions),
        normals: v3(&normals),
        uvs: uvs.chunks_exact(2).map(|c| [c[0], c[1]]).collect(),
        tangents: Vec::new(),
        indices,
    };
    mesh.compute_tangents();
    Dump {
        width,
        height,
        mesh,
        camera: Camera {
            position: [cam[0], cam[1], cam[2]],
            target: [cam[3], cam[4], cam[5]],
            up: [cam[6], cam[7], cam[8]],
            fov_y_deg: cam[9],
            width,
            height,
        },
        image,
    }
}

/// The scene engine.c builds through `skin_renderer_create_with`, in Rust: the default scene
/// with every section replaced as the C create-info does.
fn reference_scene(d: &Dump) -> Scene {
    let mut scene = Scene::default_scene().expect("default scene");
    scene.mesh = MeshSource::Memory(std::sync::Arc::new(d.mesh.clone()));
    scene.animation = None;
    scene.camera = d.camera.clone();
    scene.material = MaterialDesc {
        profile: ProfileSource::Physical {
            sigma_a: [0.032, 0.17, 0.48],
            sigma_s_prime: [0.74, 0.88, 1.01],
            eta: 1.3,
            gaussian_count: 6,
        },
        albedo: AlbedoSource::Constant([1.0; 3]),
        normal_map: None,
        specular_map: None,
        rho_s: 0.18,
        roughness: 0.35,
        mix: 0.5,
        profile_model: None,
    };
    // The C ABI normalises directions in f64, as the scene parser does.
    let dir = glam::DVec3::new(-0.3f32 as f64, 0.0, -1.0)
        .normalize()
        .as_vec3();
    scene.lights = vec![Light::Directional {
        direction: dir.into(),
        // engine.c's 3.14159265f, the same f32.
        irradiance: [std::f32::consts::PI; 3],
    }];
    scene.environment = Environment {
        source: EnvironmentSource::Constant([0.02, 0.02, 0.03]),
        intensity: 1.0,
    };
    let r = &mut scene.render;
    (r.irradiance_size, r.shadow_size) = (128, 128);
    (r.tsm, r.stretch, r.seams, r.specular) = (false, true, true, false);
    scene
}

#[test]
fn an_engine_records_skin_frames_into_its_own_images_with_two_in_flight() {
    let lib = build_static_lib();
    let lib_dir = lib.parent().expect("the library's folder");
    assert!(
        lib.with_extension("so").is_file(),
        "no libskin_capi.so next to {}",
        lib.display()
    );
    let dir = scratch("engine");
    let exe = dir.join("engine");
    let cc = Command::new("cc")
        .args([
            "-std=c99",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-O1",
            "-I",
        ])
        .arg(Path::new(CRATE).join("include"))
        .arg(Path::new(CRATE).join("examples/c/engine.c"))
        .arg("-o")
        .arg(&exe)
        // The shared library: `-lskin_capi` finds libskin_capi.so before the .a next to it (ld's
        // default -Bdynamic), the rpath finds it at run time; it needs no system libraries of
        // its own on the command line (the .a does: c_example.rs).
        .arg("-L")
        .arg(lib_dir)
        .arg("-lskin_capi")
        .arg(format!("-Wl,-rpath,{}", lib_dir.display()))
        .arg("-lvulkan")
        .arg("-lm") // engine.c's own sinf / cosf
        .output()
        .expect("run cc");
    assert!(
        cc.status.success(),
        "compile engine.c: {}",
        String::from_utf8_lossy(&cc.stderr)
    );
    // It really is dynamically linked to skin.
    let dynamic = Command::new("readelf")
        .args(["-d"])
        .arg(&exe)
        .output()
        .expect("run readelf (binutils)");
    let dynamic = String::from_utf8_lossy(&dynamic.stdout);
    assert!(
        dynamic.contains("Shared library: [libskin_capi.so]"),
        "engine is not linked against libskin_capi.so:\n{dynamic}"
    );
    let dump_path = dir.join("engine.bin");
    skin_vk::testing::ensure_xdg_runtime_dir();
    let run = Command::new(&exe)
        .arg(&dump_path)
        .output()
        .expect("run engine.c");
    let stdout = String::from_utf8_lossy(&run.stdout);
    let stderr = String::from_utf8_lossy(&run.stderr);
    println!("{stdout}");
    assert!(run.status.success(), "engine.c failed:\n{stdout}\n{stderr}");
    assert!(stdout.contains("validation_messages 0"), "{stdout}");
    assert!(stdout.contains("misuse_failures 0"), "{stdout}");
    assert_eq!(
        stdout.lines().filter(|l| l.starts_with("misuse ")).count(),
        9,
        "every misuse case ran:\n{stdout}"
    );
    assert_eq!(
        stdout.lines().filter(|l| l.starts_with("frame ")).count(),
        8
    );

    let d = read_dump(&std::fs::read(&dump_path).expect("the dump engine.c wrote"));
    let ctx = skin_vk::testing::test_context("capi engine reference");
    let mut r = Renderer::new(&ctx, &reference_scene(&d)).expect("reference renderer");
    let out = r
        .render(
            &ctx,
            0,
            FrameOptions {
                readback: true,
                dump_passes: false,
            },
        )
        .expect("reference frame");
    r.destroy(&ctx);
    ctx.finish().expect("no leak, no validation message");
    assert_eq!((out.width, out.height), (d.width, d.height));

    let peak = d
        .image
        .chunks_exact(4)
        .flat_map(|p| p[..3].iter())
        .map(|v| *v as f64)
        .fold(0.0, f64::max);
    assert!(
        d.image.iter().all(|v| v.is_finite()),
        "engine image not finite"
    );
    // Lit skin: the plane fills the centre.
    let c = ((d.height / 2 * d.width + d.width / 2) * 4) as usize;
    assert!(
        d.image[c] > 0.05,
        "the centre is not lit: {:?}",
        &d.image[c..c + 4]
    );
    let (mut max, mut sum2, mut n) = (0.0f64, 0.0f64, 0usize);
    for (a, b) in d.image.chunks_exact(4).zip(out.image.chunks_exact(4)) {
        for ch in 0..3 {
            let diff = (a[ch] as f64 - b[ch] as f64).abs();
            max = max.max(diff);
            sum2 += diff * diff;
            n += 1;
        }
    }
    let rms = (sum2 / n as f64).sqrt();
    println!(
        "engine vs Rust path: peak {peak:.4}, max |diff| {max:.3e} ({:.3e} of peak), rms {rms:.3e} \
         (limit {MAX_REL_DIFF:e} of peak)",
        max / peak
    );
    assert!(
        max / peak <= MAX_REL_DIFF,
        "engine image differs from the Rust path's by {max} ({} of peak {peak})",
        max / peak
    );
}
