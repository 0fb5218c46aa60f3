//! Every WGSL file of the workspace (this crate's `src/shaders/` and the viewer's) parses and
//! validates with naga (no GPU needed). The folders are listed at run time, so a new shader is
//! covered without touching this test.

use std::path::Path;

#[test]
fn every_shader_validates() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dirs = [
        root.join("src/shaders"),
        root.join("../inkshade-viewer/src/shaders"),
    ];
    let mut entries: Vec<_> = dirs
        .iter()
        .flat_map(|dir| {
            std::fs::read_dir(dir)
                .unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()))
                .filter_map(Result::ok)
                .map(|e| e.path())
        })
        .filter(|p| p.extension().is_some_and(|x| x == "wgsl"))
        .collect();
    entries.sort();
    for name in ["mesh.wgsl", "view_blit.wgsl"] {
        assert!(
            entries.iter().any(|p| p.ends_with(name)),
            "{name} not found in {dirs:?}"
        );
    }
    let mut failures = Vec::new();
    for path in &entries {
        let source = std::fs::read_to_string(path)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
        let module = match naga::front::wgsl::parse_str(&source) {
            Ok(m) => m,
            Err(e) => {
                failures.push(e.emit_to_string_with_path(&source, &path.display().to_string()));
                continue;
            }
        };
        let mut validator = naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::all(),
        );
        if let Err(e) = validator.validate(&module) {
            failures.push(e.emit_to_string_with_path(&source, &path.display().to_string()));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn embedded_sources_are_the_files() {
    // lib.rs embeds the shaders it uses; they must be the files this test validates.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/shaders");
    for (name, source) in inkshade_gpu::SHADERS {
        let on_disk = std::fs::read_to_string(dir.join(name)).expect("shader file");
        assert_eq!(&on_disk, source, "{name}");
    }
}
