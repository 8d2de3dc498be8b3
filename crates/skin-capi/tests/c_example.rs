//! `examples/c/render.c` compiled by the system C compiler against `include/skin.h` and the
//! static library cargo built next to this test, then run: its centre pixel must be Rd E / pi.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{build_static_lib, plane_expected, scratch, CRATE, NATIVE_LIBS, PLANE_TOL};

#[test]
fn the_header_compiles_as_strict_c_and_cpp() {
    let include = Path::new(CRATE).join("include");
    let example = Path::new(CRATE).join("examples/c/render.c");
    let c = Command::new("cc")
        .args([
            "-std=c99",
            "-Wall",
            "-Wextra",
            "-pedantic",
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
            "-pedantic",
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

/// Strict flags of the header checks (issue 8: C99 and C++17, -Wall -Wextra -Werror -pedantic).
const STRICT: [&str; 4] = ["-Wall", "-Wextra", "-Werror", "-pedantic"];

fn compile_ok(compiler: &str, std: &str, src: &Path, extra: &[&str]) {
    let out = Command::new(compiler)
        .arg(std)
        .args(STRICT)
        .arg("-fsyntax-only")
        .arg("-I")
        .arg(Path::new(CRATE).join("include"))
        .args(extra)
        .arg(src)
        .output()
        .unwrap_or_else(|e| panic!("run {compiler}: {e}"));
    assert!(
        out.status.success(),
        "{compiler} {std} {}: {}",
        src.display(),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// With vulkan.h included before skin.h (and, in a second file, after), a real engine's handles
/// and `vkGetInstanceProcAddr` are assignable to skin's types without a cast, in C99 and C++17
/// (issue 13 item 4: the old `void *` instance parameter needed a cast, an error in C++).
#[test]
fn vulkan_types_are_assignable_without_casts_in_c99_and_cpp17() {
    let dir = scratch("vkassign");
    let body = |null: &str| {
        format!(
            "int main(void) {{\n\
             skin_external_handles h;\n\
             skin_frame_target t;\n\
             skin_semaphore_submit s;\n\
             VkCommandBuffer cmd = {null};\n\
             VkImage image = VK_NULL_HANDLE;\n\
             VkImageView view = VK_NULL_HANDLE;\n\
             VkSemaphore sem = VK_NULL_HANDLE;\n\
             h.get_instance_proc_addr = vkGetInstanceProcAddr;\n\
             h.instance = (VkInstance){null}; h.physical_device = (VkPhysicalDevice){null};\n\
             h.device = (VkDevice){null}; h.queue = (VkQueue){null};\n\
             t.image = image; t.view = view; t.format = VK_FORMAT_R8G8B8A8_SRGB;\n\
             t.initial.layout = VK_IMAGE_LAYOUT_UNDEFINED;\n\
             t.initial.stage_mask = VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT;\n\
             s.semaphore = sem;\n\
             (void)s; (void)h;\n\
             return (int)skin_renderer_record({null}, cmd, &t, 0, {null});\n}}\n"
        )
    };
    for (name, before, compiler, std, null) in [
        ("before.c", true, "cc", "-std=c99", "NULL"),
        ("after.c", false, "cc", "-std=c99", "NULL"),
        ("before.cpp", true, "c++", "-std=c++17", "nullptr"),
        ("after.cpp", false, "c++", "-std=c++17", "nullptr"),
    ] {
        let includes = if before {
            "#include <vulkan/vulkan.h>\n#include \"skin.h\"\n"
        } else {
            "#include \"skin.h\"\n#include <vulkan/vulkan.h>\n"
        };
        let src = dir.join(name);
        std::fs::write(
            &src,
            format!("#include <stddef.h>\n{includes}{}", body(null)),
        )
        .unwrap();
        compile_ok(compiler, std, &src, &[]);
    }
}

/// `sizeof` and `offsetof` of every struct and field of skin.h, as the C compiler lays them out,
/// equal Rust's (`skin_capi::LAYOUTS`).
#[test]
fn every_struct_has_the_c_compilers_layout() {
    let dir = scratch("layout");
    let mut src = String::from(
        "#include <stdio.h>\n#include <stddef.h>\n#include \"skin.h\"\nint main(void) {\n",
    );
    let mut expected = String::new();
    for l in skin_capi::LAYOUTS {
        src += &format!("printf(\"%s %zu\\n\", \"{0}\", sizeof({0}));\n", l.name);
        expected += &format!("{} {}\n", l.name, l.size);
        for (field, offset) in l.fields {
            src += &format!(
                "printf(\"%s.%s %zu\\n\", \"{0}\", \"{1}\", offsetof({0}, {1}));\n",
                l.name, field
            );
            expected += &format!("{}.{} {}\n", l.name, field, offset);
        }
    }
    src += "return 0;\n}\n";
    let c = dir.join("layout.c");
    std::fs::write(&c, src).unwrap();
    let exe = dir.join("layout");
    let cc = Command::new("cc")
        .arg("-std=c99")
        .args(STRICT)
        .arg("-I")
        .arg(Path::new(CRATE).join("include"))
        .arg(&c)
        .arg("-o")
        .arg(&exe)
        .output()
        .expect("run cc");
    assert!(
        cc.status.success(),
        "{}",
        String::from_utf8_lossy(&cc.stderr)
    );
    let out = Command::new(&exe).output().expect("run layout");
    let got = String::from_utf8_lossy(&out.stdout);
    for (g, e) in got.lines().zip(expected.lines()) {
        assert_eq!(g, e, "C (left) vs Rust (right)");
    }
    assert_eq!(got.lines().count(), expected.lines().count());
    println!(
        "{} structs, {} fields: C and Rust layouts agree",
        skin_capi::LAYOUTS.len(),
        skin_capi::LAYOUTS
            .iter()
            .map(|l| l.fields.len())
            .sum::<usize>()
    );
}

/// Compiles `examples/c/render.c` with the `extra` C sources into `exe`, linked against the static
/// library `lib`; the compiler's messages if that fails.
fn link_render_c(lib: &Path, extra: &[PathBuf], exe: &Path) -> Result<(), String> {
    let cc = Command::new("cc")
        .args(["-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror", "-I"])
        .arg(Path::new(CRATE).join("include"))
        .arg(Path::new(CRATE).join("examples/c/render.c"))
        .args(extra)
        .arg("-o")
        .arg(exe)
        .arg(lib)
        .args(NATIVE_LIBS)
        .output()
        .expect("run cc");
    if cc.status.success() {
        Ok(())
    } else {
        Err(String::from_utf8_lossy(&cc.stderr).into_owned())
    }
}

/// Runs a linked `render.c`: its centre pixel must be Rd E / pi.
fn run_render_c(exe: &Path) {
    let xdg = scratch("xdg");
    let run = Command::new(exe)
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
    let rel = [0, 1, 2].map(|c| (centre[c] - want[c]).abs() / want[c]);
    println!("C centre {centre:?} vs Rd E/pi {want:?}: relative {rel:?}");
    for r in rel {
        assert!(r <= PLANE_TOL, "C centre {centre:?} vs Rd E/pi {want:?}");
    }
}

#[test]
fn the_c_example_links_against_the_static_library_and_renders_the_plane() {
    let lib = build_static_lib();
    let dir = scratch("c");
    let exe = dir.join("render");
    link_render_c(&lib, &[], &exe).unwrap_or_else(|e| panic!("link: {e}"));
    run_render_c(&exe);
    let _ = std::fs::remove_dir_all(&dir);
}

/// `nm ARGS FILE`'s output.
fn nm(args: &[&str], file: &Path) -> String {
    let out = Command::new("nm")
        .args(args)
        .arg(file)
        .output()
        .expect("run nm (binutils)");
    assert!(
        out.status.success(),
        "nm {}: {}",
        file.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The (type, name) pairs `nm --defined-only` lists (its lines are `address type name`).
fn defined_symbols(nm_output: &str) -> Vec<(String, String)> {
    nm_output
        .lines()
        .filter_map(|l| {
            let mut fields = l.split_whitespace();
            let (_, kind, name) = (fields.next()?, fields.next()?, fields.next()?);
            Some((kind.to_string(), name.to_string()))
        })
        .collect()
}

/// The names of `nm --defined-only`'s symbols.
fn defined_names(nm_output: &str) -> Vec<String> {
    defined_symbols(nm_output)
        .into_iter()
        .map(|s| s.1)
        .collect()
}

/// Requires every name to be a function skin.h declares, and all of the sources' entry points to
/// be there (abi.rs checks that the header declares them all).
#[track_caller]
fn assert_exactly_the_c_abi(names: &[String], file: &str) {
    let header = std::fs::read_to_string(Path::new(CRATE).join("include/skin.h")).unwrap();
    for sym in names {
        assert!(
            sym.starts_with("skin_") && header.contains(&format!("{sym}(")),
            "{file} makes {sym} global, which skin.h does not declare"
        );
    }
    let declared: usize = [
        include_str!("../src/lib.rs"),
        include_str!("../src/context_api.rs"),
        include_str!("../src/renderer_api.rs"),
        include_str!("../src/frame_api.rs"),
    ]
    .iter()
    .map(|src| src.matches("extern \"C\" fn skin_").count())
    .sum();
    assert_eq!(names.len(), declared, "{file}: {names:?}");
}

/// The shared library, the default to link (issue 13 item 4), exports exactly the header's
/// functions: the glslang (and Rust std) symbols it contains are local (rustc links a cdylib with
/// a version script that exports only the `#[no_mangle]` functions), so they cannot clash with an
/// engine's own glslang. The static library keeps its members' globals (counted and printed);
/// `prelink.sh` makes one that does not (the next test).
#[test]
fn the_shared_library_exports_only_the_headers_functions() {
    let lib = build_static_lib();
    let so = lib.with_extension("so");
    let exported = defined_names(&nm(&["-D", "--defined-only"], &so));
    assert_exactly_the_c_abi(&exported, "libskin_capi.so");
    let glslang_in_archive = nm(&["-g", "--defined-only"], &lib)
        .lines()
        .filter(|l| l.to_ascii_lowercase().contains("glslang"))
        .count();
    println!(
        "libskin_capi.so exports {} symbols, all skin_*; libskin_capi.a defines {glslang_in_archive} \
         global glslang symbols",
        exported.len()
    );
}

/// An engine's own glslang, as far as the linker sees it: a definition of
/// `glslang::InitializeProcess()`, a function `libskin_capi.a`'s glslang defines too.
const ENGINE_GLSLANG: &str = "\
/* The engine's glslang::InitializeProcess() (its C++ name, from C). */
int engine_initialize_process(void) __asm__(\"_ZN7glslang17InitializeProcessEv\");
int engine_initialize_process(void) { return 42; }
";

/// `prelink.sh` turns the static library into one object whose only globals are the header's
/// functions: linked beside an engine that defines one of glslang's functions itself, the archive
/// as cargo builds it fails ("multiple definition"), the prelinked one links, and `render.c`
/// renders the plane through it.
#[test]
fn the_prelinked_static_library_defines_only_the_c_abi_and_links_beside_another_glslang() {
    let lib = build_static_lib();
    let dir = scratch("prelink");
    let prelinked = dir.join("libskin_capi_prelinked.a");
    let out = Command::new("sh")
        .arg(Path::new(CRATE).join("prelink.sh"))
        .arg(&lib)
        .arg(&prelinked)
        .output()
        .expect("run sh prelink.sh");
    assert!(
        out.status.success(),
        "prelink.sh: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    // objcopy cannot localise STB_GNU_UNIQUE symbols (nm type `u`): C++17 inline variables,
    // function-local statics of inline functions and their guard variables, which the linkers
    // merge by name, one copy each, instead of reporting a clash (measured: 35, from SPIRV-Tools
    // and libstdc++'s `std::piecewise_construct`).
    let (unique, globals): (Vec<_>, Vec<_>) =
        defined_symbols(&nm(&["-g", "--defined-only"], &prelinked))
            .into_iter()
            .partition(|(kind, _)| kind == "u");
    let globals: Vec<String> = globals.into_iter().map(|s| s.1).collect();
    assert_exactly_the_c_abi(&globals, "libskin_capi_prelinked.a");

    let engine = dir.join("engine_glslang.c");
    std::fs::write(&engine, ENGINE_GLSLANG).unwrap();
    let clash = link_render_c(
        &lib,
        std::slice::from_ref(&engine),
        &dir.join("render-archive"),
    )
    .expect_err("linking the archive beside another glslang::InitializeProcess succeeded");
    assert!(
        clash.contains("multiple definition"),
        "the archive's link failed, but not for the duplicate:\n{clash}"
    );
    let exe = dir.join("render-prelinked");
    link_render_c(&prelinked, &[engine], &exe)
        .unwrap_or_else(|e| panic!("the prelinked library beside another glslang: {e}"));
    run_render_c(&exe);
    println!(
        "prelinked: {} global functions, all skin_*, and {} GNU-unique C++ statics; \
         the archive beside an engine's glslang::InitializeProcess: multiple definition; the \
         prelinked library: links and renders",
        globals.len(),
        unique.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
}
