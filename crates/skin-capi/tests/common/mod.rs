//! Helpers for calling the C ABI from Rust exactly as C would: raw pointers, NUL-terminated strings.
#![allow(dead_code)]

use std::ffi::{c_char, CStr, CString};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::ptr;

use skin_capi::*;

/// The Skin1 material of Jensen et al. 2001 (REFERENCE.md s. 1), 1/mm.
pub const SKIN1_SIGMA_A: [f64; 3] = [0.032, 0.17, 0.48];
pub const SKIN1_SIGMA_S_PRIME: [f64; 3] = [0.74, 0.88, 1.01];
pub const SKIN1_ETA: f64 = 1.3;

/// A 300 mm plane facing +z (the camera), a directional light travelling along -z (normal
/// incidence) with E = pi, Skin1, white albedo, specular and TSM off, so the radiance away from
/// the plane's edges is `Rd E / pi = Rd`.
pub const PLANE_SCENE: &str = r#"
[camera]
position = [0.0, 0.0, 500.0]
target = [0.0, 0.0, 0.0]
width = 64
height = 64

[[light]]
kind = "directional"
direction = [0.0, 0.0, -1.0]
irradiance = [3.14159265, 3.14159265, 3.14159265]

[environment]
constant = [0.0, 0.0, 0.0]

[mesh]
primitive = "plane"
size = [300.0, 300.0]

[material]
sigma_a = [0.032, 0.17, 0.48]
sigma_s_prime = [0.74, 0.88, 1.01]
eta = 1.3
profile = "dipole"
albedo = [1.0, 1.0, 1.0]

[render]
irradiance_size = 128
shadow_size = 128
tsm = false
specular = false
"#;

/// E of the plane scene's light (the radiance is Rd E / pi); the scene text writes it to 9 digits,
/// 1e-9 off, far below what f32 keeps.
pub const PLANE_E: f64 = std::f64::consts::PI;

/// Total diffuse reflectance of a semi-infinite medium, the dipole's closed form (Jensen et al.
/// 2001; REFERENCE.md s. 1): Rd = (a'/2)(1 + e^(-(4/3) A sqrt(3(1 - a')))) e^(-sqrt(3(1 - a'))),
/// A = (1 + Fdr)/(1 - Fdr), Fdr = -1.440/eta^2 + 0.710/eta + 0.668 + 0.0636 eta.
pub fn rd_closed_form(sigma_a: f64, sigma_s_prime: f64, eta: f64) -> f64 {
    let fdr = -1.440 / (eta * eta) + 0.710 / eta + 0.668 + 0.0636 * eta;
    let a = (1.0 + fdr) / (1.0 - fdr);
    let alpha = sigma_s_prime / (sigma_a + sigma_s_prime);
    let s = (3.0 * (1.0 - alpha)).sqrt();
    0.5 * alpha * (1.0 + (-4.0 / 3.0 * a * s).exp()) * (-s).exp()
}

/// Expected plane radiance per channel: Rd E / pi.
pub fn plane_expected() -> [f64; 3] {
    [0, 1, 2].map(|c| {
        rd_closed_form(SKIN1_SIGMA_A[c], SKIN1_SIGMA_S_PRIME[c], SKIN1_ETA) * PLANE_E
            / std::f64::consts::PI
    })
}

/// This thread's last error, read the way C would: length first, then a buffer of length + 1.
pub fn last_error() -> String {
    // SAFETY: NULL with len 0 is allowed and only returns the length.
    let n = unsafe { skin_last_error(ptr::null_mut(), 0) };
    let mut buf = vec![0x55 as c_char; n + 1];
    // SAFETY: buf has n + 1 writable bytes.
    let m = unsafe { skin_last_error(buf.as_mut_ptr(), buf.len()) };
    assert_eq!(m, n, "the length must not change between two reads");
    // SAFETY: skin_last_error wrote a NUL inside buf.
    let s = unsafe { CStr::from_ptr(buf.as_ptr()) };
    s.to_str().expect("last error is UTF-8").to_owned()
}

/// Asserts `status` is `want` and the last error names every needle; returns the message.
#[track_caller]
pub fn expect_error(status: SkinStatus, want: SkinStatus, needles: &[&str]) -> String {
    let msg = last_error();
    assert_eq!(
        status, want,
        "status {status} (want {want}); last error: {msg}"
    );
    for n in needles {
        assert!(msg.contains(n), "last error {msg:?} should name {n:?}");
    }
    msg
}

#[track_caller]
pub fn expect_ok(status: SkinStatus) {
    if status != SKIN_OK {
        panic!("status {status}: {}", last_error());
    }
}

/// `SKIN_VK_DEVICE` (index or name substring) picks the device, as in skin_vk::testing.
fn device_choice() -> (Option<CString>, i32) {
    match std::env::var("SKIN_VK_DEVICE") {
        Ok(s) if !s.is_empty() => match s.parse::<i32>() {
            Ok(i) => (None, i),
            Err(_) => (Some(CString::new(s).expect("no NUL in SKIN_VK_DEVICE")), -1),
        },
        _ => (None, -1),
    }
}

/// A context with its own device and synchronization validation, made through the C ABI.
pub fn sync_context(app: &str) -> *mut SkinContext {
    skin_vk::testing::ensure_xdg_runtime_dir();
    let app = CString::new(app).unwrap();
    let (name, index) = device_choice();
    let desc = SkinContextDesc {
        app_name: app.as_ptr(),
        device_name: name.as_ref().map_or(ptr::null(), |n| n.as_ptr()),
        device_index: index,
        validation: SKIN_VALIDATION_SYNC,
        ..Default::default()
    };
    let mut ctx = ptr::null_mut();
    // SAFETY: desc and its strings live across the call; ctx is a valid out slot.
    expect_ok(unsafe { skin_context_create(&desc, &mut ctx) });
    assert!(!ctx.is_null());
    ctx
}

/// A renderer for scene TOML text.
pub fn renderer_from_toml(ctx: *mut SkinContext, text: &str) -> *mut SkinRenderer {
    let text = CString::new(text).unwrap();
    let mut r = ptr::null_mut();
    // SAFETY: ctx is live, text is NUL-terminated, base_dir may be NULL, r is a valid out slot.
    expect_ok(unsafe { skin_renderer_create_from_toml(ctx, text.as_ptr(), ptr::null(), &mut r) });
    assert!(!r.is_null());
    r
}

/// Renders a frame into a fresh buffer of exactly the size the renderer reports.
pub fn render(r: *mut SkinRenderer, frame: u32) -> (u32, u32, Vec<f32>, SkinFrameInfo) {
    let (mut w, mut h) = (0u32, 0u32);
    // SAFETY: r is live; w and h are writable.
    expect_ok(unsafe { skin_renderer_size(r, &mut w, &mut h) });
    let mut rgba = vec![f32::NAN; (w * h * 4) as usize];
    let mut info = SkinFrameInfo::default();
    // SAFETY: rgba holds exactly the floats passed; info is writable.
    expect_ok(unsafe { skin_renderer_render(r, frame, rgba.as_mut_ptr(), rgba.len(), &mut info) });
    (w, h, rgba, info)
}

/// Largest relative error of a plane-scene pixel (the central 8 x 8) against Rd E / pi. Measured
/// on lavapipe: 0.15 % (the RGBA16F readback's rounding, 2^-11 = 0.05 %, plus the fit's and the
/// blur chain's residue), in Rust (`device.rs`) and in C (`c_example.rs`); the bound is 2.7x (it
/// was 2 %).
pub const PLANE_TOL: f64 = 4e-3;

/// Checks every pixel in the central `half x half` block against Rd E / pi within `rel`;
/// returns the centre pixel and the largest relative error.
#[track_caller]
pub fn check_plane(w: u32, h: u32, rgba: &[f32], rel: f64) -> ([f32; 3], f64) {
    let want = plane_expected();
    let mut worst = 0.0f64;
    let half = 8;
    for y in h / 2 - half / 2..h / 2 + half / 2 {
        for x in w / 2 - half / 2..w / 2 + half / 2 {
            let px = &rgba[((y * w + x) * 4) as usize..][..3];
            for c in 0..3 {
                let e = (px[c] as f64 - want[c]).abs() / want[c];
                assert!(
                    e <= rel,
                    "pixel ({x}, {y}) channel {c}: {} vs Rd E/pi = {:.5} ({:.2} % off)",
                    px[c],
                    want[c],
                    e * 100.0
                );
                worst = worst.max(e);
            }
        }
    }
    let c = &rgba[(((h / 2) * w + w / 2) * 4) as usize..][..3];
    ([c[0], c[1], c[2]], worst)
}

// ---- Building and running C programs against the library ----

pub const CRATE: &str = env!("CARGO_MANIFEST_DIR");

/// System libraries the static library needs (Rust std, and the C++ glslang that skin-shaders
/// links): what `rustc --print native-static-libs` reports, plus libstdc++.
pub const NATIVE_LIBS: &[&str] = &[
    "-lstdc++",
    "-lgcc_s",
    "-lutil",
    "-lrt",
    "-lpthread",
    "-lm",
    "-ldl",
    "-lc",
];

/// `target/<profile>`, where cargo puts `libskin_capi.a` (this test runs from `<profile>/deps`).
pub fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    exe.parent()
        .and_then(Path::parent)
        .expect("the test runs from <target>/<profile>/deps")
        .to_path_buf()
}

pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("skin-capi-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `cargo test` builds only the rlib, so build the static and shared libraries (same target dir
/// and profile; the dependencies are already built, so this compiles and links just this crate).
/// Returns the static library's path; the shared one is next to it (`with_extension("so")`).
pub fn build_static_lib() -> PathBuf {
    let profile = profile_dir();
    let target = profile.parent().expect("<target>/<profile>");
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(CRATE)
        .args([
            "build",
            "--quiet",
            "-p",
            "skin-capi",
            "--lib",
            "--target-dir",
        ])
        .arg(target);
    if profile.file_name().is_some_and(|n| n == "release") {
        cmd.arg("--release");
    }
    let out = cmd.output().expect("run cargo build");
    assert!(
        out.status.success(),
        "cargo build -p skin-capi --lib: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lib = profile.join("libskin_capi.a");
    assert!(
        lib.is_file(),
        "{} is missing after cargo build",
        lib.display()
    );
    lib
}
pub mod world;
