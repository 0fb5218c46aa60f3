//! Turning a MODEL argument (a file path or a built-in name) into a prepared mesh, without ever
//! panicking: a broken file dropped on the window becomes a message.

use std::time::{Duration, Instant};

use inkshade_core::io::{LoadOptions, load_spec};
use inkshade_core::topology::{PrepareOptions, Prepared, prepare};

/// A model ready to show.
pub(crate) struct LoadedModel {
    /// What the user gave (path or built-in name).
    pub spec: String,
    /// The loader's format name (`"STL"`, `"glTF"`, `"built-in knot"`, ...).
    pub format: String,
    /// The mesh and its topology.
    pub prepared: Prepared,
    /// Loader warnings.
    pub warnings: Vec<String>,
    /// Reading, parsing and preparing together.
    pub load_time: Duration,
}

/// Loads `spec`: an existing file wins; otherwise a built-in such as `sphere` or `knot:96` (see
/// [`inkshade_core::io::load_spec`]).
///
/// # Errors
/// A message naming the file (or name), the place in it, and what to do.
pub(crate) fn load_model(spec: &str, options: &LoadOptions) -> Result<LoadedModel, String> {
    let start = Instant::now();
    let loaded = load_spec(&spec.into(), options).map_err(|e| e.to_string())?;
    let (mut mesh, mut warnings, format) = (loaded.mesh, loaded.warnings, loaded.format);
    if mesh.indices.is_empty() {
        return Err(format!(
            "{spec}: the model has no triangles, so there is nothing to show"
        ));
    }
    if let Some(r) = inkshade_core::rescale::fit_range(&mut mesh) {
        warnings.push(r.notice());
    }
    let prepared = catch_panic(spec, || prepare(mesh, &PrepareOptions::default()))?
        .map_err(|e| format!("{spec}: the mesh cannot be used: {e}"))?;
    if prepared.mesh.bounds().is_none() {
        return Err(format!(
            "{spec}: the model has no usable triangles after clean-up"
        ));
    }
    Ok(LoadedModel {
        spec: spec.to_owned(),
        format,
        prepared,
        warnings,
        load_time: start.elapsed(),
    })
}

/// Runs `f`, turning a panic (a bug in inkshade, never the user's fault) into a message that
/// names the input ([`inkshade_core::io::catch_panic`]), so one bad file cannot take the viewer
/// down.
pub(crate) fn catch_panic<T>(spec: &str, f: impl FnOnce() -> T) -> Result<T, String> {
    inkshade_core::io::catch_panic(spec, f).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtins_load_and_bad_inputs_are_messages() {
        let m = load_model("sphere:8", &LoadOptions::default()).unwrap();
        assert!(m.prepared.mesh.triangle_count() > 0);
        assert_eq!(
            m.prepared.topology.face_edges.len(),
            m.prepared.mesh.triangle_count()
        );
        let e = load_model("no-such-model-xyz", &LoadOptions::default())
            .err()
            .unwrap();
        assert!(
            e.contains("no-such-model-xyz") && e.contains("sphere"),
            "{e}"
        );
        let e = load_model("sphere:0", &LoadOptions::default())
            .err()
            .unwrap();
        assert!(e.contains("sphere"), "{e}");

        // A broken OBJ on disk: an error naming the file, never a panic.
        let dir = std::env::temp_dir().join(format!("inkshade-viewer-m-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let bad = dir.join("broken.obj");
        std::fs::write(&bad, "v 0 0 0\nv 1 0 0\nf 1 2 7\nf x y z\n").unwrap();
        let e = load_model(bad.to_str().unwrap(), &LoadOptions::default())
            .err()
            .unwrap();
        assert!(e.contains("broken.obj"), "{e}");
        let junk = dir.join("junk.ply");
        std::fs::write(&junk, [0xffu8, 0, 1, 2, 3]).unwrap();
        let e = load_model(junk.to_str().unwrap(), &LoadOptions::default())
            .err()
            .unwrap();
        assert!(e.contains("junk.ply"), "{e}");
    }
}
