//! Helpers shared by the integration tests.

use std::path::{Path, PathBuf};

/// The shared asset folder: `$SKIN_SHARED_DIR`, `<repo>/shared` or `<repo>/../shared`.
pub fn shared_dir() -> PathBuf {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let candidates = [
        std::env::var_os("SKIN_SHARED_DIR").map(PathBuf::from),
        Some(repo.join("shared")),
        Some(repo.join("../shared")),
    ];
    candidates
        .into_iter()
        .flatten()
        .find(|d| d.join("assets/lpshead/head.obj").is_file())
        .expect("shared/assets/lpshead/head.obj not found (set SKIN_SHARED_DIR)")
}
