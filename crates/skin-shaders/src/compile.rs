//! GLSL -> SPIR-V with glslang through `shaderc`. Shared, via `#[path]`, by `build.rs` (build-time
//! embedding) and by the library (runtime recompilation from disk), so both take the same code path.

use std::path::{Path, PathBuf};

// The library's `constants` module, or build.rs's copy of the same file.
use crate::constants;

/// Shader stage, from the file extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    Vertex,
    Fragment,
    Compute,
}

impl Stage {
    /// `.vert`, `.frag` and `.comp` are entry points; anything else (`.glsl`) is an include.
    pub fn from_path(path: &Path) -> Option<Stage> {
        match path.extension()?.to_str()? {
            "vert" => Some(Stage::Vertex),
            "frag" => Some(Stage::Fragment),
            "comp" => Some(Stage::Compute),
            _ => None,
        }
    }

    fn kind(self) -> shaderc::ShaderKind {
        match self {
            Stage::Vertex => shaderc::ShaderKind::Vertex,
            Stage::Fragment => shaderc::ShaderKind::Fragment,
            Stage::Compute => shaderc::ShaderKind::Compute,
        }
    }
}

/// Compiles `root/name` (name relative to the shader root, e.g. `"blur.comp"`). `#include "x.glsl"`
/// resolves next to the including file first, then in `root/include/`. The macros of
/// `constants.rs` are defined. Errors carry glslang's
/// `file:line: message` text. Every included file is reported to `on_include` (for build dependencies).
pub fn compile_file(
    root: &Path,
    name: &str,
    mut on_include: impl FnMut(&Path),
) -> Result<Vec<u32>, String> {
    let path = root.join(name);
    let stage =
        Stage::from_path(&path).ok_or_else(|| format!("{name}: not a .vert/.frag/.comp file"))?;
    let source = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;

    let include_dir = root.join("include");
    let included: std::cell::RefCell<Vec<PathBuf>> = Default::default();
    let compiler = shaderc::Compiler::new().map_err(|e| format!("shaderc: {e}"))?;
    let mut options = shaderc::CompileOptions::new().map_err(|e| format!("shaderc: {e}"))?;
    options.set_target_env(
        shaderc::TargetEnv::Vulkan,
        shaderc::EnvVersion::Vulkan1_3 as u32,
    );
    options.set_target_spirv(shaderc::SpirvVersion::V1_6);
    options.set_source_language(shaderc::SourceLanguage::GLSL);
    options.set_generate_debug_info();
    options.set_warnings_as_errors();
    for (name, value) in constants::glsl_defines() {
        options.add_macro_definition(name, Some(&value));
    }
    options.set_include_callback(|requested, _kind, requester, _depth| {
        let requester_dir = root.join(requester).parent().map(Path::to_path_buf).unwrap_or_default();
        let candidates = [requester_dir.join(requested), include_dir.join(requested)];
        let found = candidates.iter().find(|p| p.is_file()).ok_or_else(|| {
            format!("#include \"{requested}\" from {requester}: not found next to it or in shaders/include/")
        })?;
        let content = std::fs::read_to_string(found).map_err(|e| format!("{}: {e}", found.display()))?;
        included.borrow_mut().push(found.clone());
        let resolved = found.strip_prefix(root).unwrap_or(found).to_string_lossy().into_owned();
        Ok(shaderc::ResolvedInclude { resolved_name: resolved, content })
    });

    let artifact = compiler
        .compile_into_spirv(&source, stage.kind(), name, "main", Some(&options))
        .map_err(|e| e.to_string())?;
    drop(options);
    included.borrow().iter().for_each(|p| on_include(p));
    Ok(artifact.as_binary().to_vec())
}

#[allow(dead_code)] // used by build.rs; the library lists embedded modules instead
/// Every entry-point shader below `root`, as names relative to it (forward slashes), sorted.
pub fn entry_points(root: &Path) -> std::io::Result<Vec<String>> {
    fn walk(dir: &Path, root: &Path, out: &mut Vec<String>) -> std::io::Result<()> {
        for entry in std::fs::read_dir(dir)? {
            let path = entry?.path();
            if path.is_dir() {
                walk(&path, root, out)?;
            } else if Stage::from_path(&path).is_some() {
                let rel = path.strip_prefix(root).expect("walked below root");
                out.push(rel.to_string_lossy().replace('\\', "/"));
            }
        }
        Ok(())
    }
    let mut names = Vec::new();
    walk(root, root, &mut names)?;
    names.sort();
    Ok(names)
}
