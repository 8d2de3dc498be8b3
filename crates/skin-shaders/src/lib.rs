//! The project's GLSL (top-level `shaders/`), compiled to SPIR-V by glslang through `shaderc` at build
//! time and embedded here, with the descriptor interface each program expects from the Rust side.
//!
//! - [`shader`] looks a module up by its path below `shaders/` (e.g. `"blur.comp"`).
//! - [`constants`] holds the numbers the GLSL shares with the Rust side (tap weights, flags), which
//!   the compiler defines as macros, so each has one definition.
//! - [`interface`] declares, per program, the bindings and push-constant bytes the renderer binds; a
//!   test reflects every module and checks the two agree.
//! - [`compile_from_disk`] recompiles a module from a shader folder at run time (for a viewer's hot
//!   reload) through the same code path as the build.

mod compile;
pub mod constants;
pub mod interface;

pub use compile::Stage;
use std::path::Path;

mod embedded {
    include!(concat!(env!("OUT_DIR"), "/embedded.rs"));
}

/// A compiled, embedded shader module.
#[derive(Clone, Copy, Debug)]
pub struct Shader {
    /// Path below `shaders/`, forward slashes.
    pub name: &'static str,
    pub stage: Stage,
    pub spirv: &'static [u32],
}

#[derive(Debug, thiserror::Error)]
pub enum ShaderError {
    #[error("no shader named {0:?} in shaders/ (known: {1})")]
    Unknown(String, String),
    #[error("shader compile failed:\n{0}")]
    Compile(String),
}

/// Every embedded module, sorted by name.
pub fn all() -> impl Iterator<Item = Shader> {
    embedded::EMBEDDED.iter().map(|&(name, spirv)| Shader {
        name,
        stage: Stage::from_path(Path::new(name)).expect("build.rs embeds entry points only"),
        spirv,
    })
}

/// The embedded module at `name` (its path below `shaders/`).
pub fn shader(name: &str) -> Result<Shader, ShaderError> {
    all().find(|s| s.name == name).ok_or_else(|| {
        let known: Vec<_> = all().map(|s| s.name).collect();
        ShaderError::Unknown(name.to_owned(), known.join(", "))
    })
}

/// Folder the embedded modules were compiled from (for hot reload during development).
pub fn source_dir() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../shaders"))
}

/// Recompiles `name` from `root` (usually [`source_dir`]) at run time, exactly as the build does.
pub fn compile_from_disk(root: &Path, name: &str) -> Result<Vec<u32>, ShaderError> {
    compile::compile_file(root, name, |_| {}).map_err(ShaderError::Compile)
}
