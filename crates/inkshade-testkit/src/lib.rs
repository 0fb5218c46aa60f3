//! Helpers shared by the tests and benchmarks of every inkshade crate (a dev-dependency only).
//!
//! Tests that need the shared real models (the Stanford bunny, the Armadillo, ...) find them
//! with [`model`]; when a model is missing they skip visibly instead of failing, so the suite
//! runs on a checkout without the models.
#![warn(missing_docs)]

use std::path::{Path, PathBuf};

/// Where the shared models are: `$INKSHADE_MODELS`, else `shared/models` beside the
/// repository (`../shared/models` from the workspace root).
pub fn models_dir() -> PathBuf {
    std::env::var_os("INKSHADE_MODELS").map_or_else(
        || Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/models"),
        PathBuf::from,
    )
}

/// The shared model `name` (a file name under [`models_dir`], such as `"stanford-bunny.obj"`),
/// or `None` after printing `skipping: model NAME not found in DIR (set INKSHADE_MODELS)` on
/// stderr when it is not there.
pub fn model(name: &str) -> Option<PathBuf> {
    let dir = models_dir();
    let path = dir.join(name);
    if path.is_file() {
        Some(path)
    } else {
        eprintln!(
            "skipping: model {name} not found in {} (set INKSHADE_MODELS)",
            dir.display()
        );
        None
    }
}

pub mod gltf;
