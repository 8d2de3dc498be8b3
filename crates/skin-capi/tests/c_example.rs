//! `examples/c/render.c` compiled by the system C compiler against `include/skin.h` and the
//! static library cargo built next to this test, then run: its centre pixel must be Rd E / pi.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::plane_expected;

const CRATE: &str = env!("CARGO_MANIFEST_DIR");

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
fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    exe.parent()
        .and_then(Path::parent)
        .expect("the test runs from <target>/<profile>/deps")
        .to_path_buf()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("skin-capi-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn the_header_compiles_as_strict_c_and_cpp() {
    let include = Path::new(CRATE).join("include");
    let example = Path::new(CRATE).join("examples/c/render.c");
    let c = Command::new("cc")
        .args([
            "-std=c11",
            "-Wall",
            "-Wextra",
            "-Wpedantic",
            "-Werror",
            "-fsyntax-only",
            "-I",
        ])
        .arg(&include)
        .arg(&example)
        .output()
        .expect("run cc");
    assert!(
        c.status.success(),
        "cc: {}",
        String::from_utf8_lossy(&c.stderr)
    );
    // The header alone, as C++ (extern "C" block).
    let dir = scratch("cpp");
    let src = dir.join("use.cpp");
    std::fs::write(
        &src,
        "#include \"skin.h\"\nint main() { skin_context *c = nullptr; return skin_context_destroy(c); }\n",
    )
    .unwrap();
    let cpp = Command::new("c++")
        .args([
            "-std=c++17",
            "-Wall",
            "-Wextra",
            "-Wpedantic",
            "-Werror",
            "-fsyntax-only",
            "-I",
        ])
        .arg(&include)
        .arg(&src)
        .output()
        .expect("run c++");
    assert!(
        cpp.status.success(),
        "c++: {}",
        String::from_utf8_lossy(&cpp.stderr)
    );
}

/// `cargo test` builds only the rlib, so build the static library (same target dir and profile;
/// the dependencies are already built, so this compiles and archives just this crate).
fn build_static_lib() -> PathBuf {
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

#[test]
fn the_c_example_links_against_the_static_library_and_renders_the_plane() {
    let lib = build_static_lib();
    let dir = scratch("c");
    let exe = dir.join("render");
    let cc = Command::new("cc")
        .args(["-std=c11", "-Wall", "-Wextra", "-Werror", "-I"])
        .arg(Path::new(CRATE).join("include"))
        .arg(Path::new(CRATE).join("examples/c/render.c"))
        .arg("-o")
        .arg(&exe)
        .arg(&lib)
        .args(NATIVE_LIBS)
        .output()
        .expect("run cc");
    assert!(
        cc.status.success(),
        "link: {}",
        String::from_utf8_lossy(&cc.stderr)
    );

    let xdg = scratch("xdg");
    let run = Command::new(&exe)
        .env("XDG_RUNTIME_DIR", &xdg)
        .output()
        .expect("run the C example");
    let stdout = String::from_utf8_lossy(&run.stdout);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "render.c failed:\n{stdout}\n{stderr}");
    let line = |key: &str| -> Vec<f64> {
        let l = stdout
            .lines()
            .find_map(|l| l.strip_prefix(key))
            .unwrap_or_else(|| panic!("no {key:?} line in:\n{stdout}"));
        l.split_whitespace().map(|v| v.parse().unwrap()).collect()
    };
    assert_eq!(line("size "), vec![64.0, 64.0]);
    let centre = line("center ");
    let want = plane_expected();
    for c in 0..3 {
        let rel = (centre[c] - want[c]).abs() / want[c];
        assert!(rel <= 0.02, "C centre {centre:?} vs Rd E/pi {want:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
