//! A MODEL argument as the CLI and the viewer take it (a file path or a built-in name such as
//! `sphere` or `knot:96`, and an optional texture for every material) turned into one
//! [`Loaded`] model, without ever panicking.
//!
//! This is the one place that decides between a file and a built-in, words the messages for a
//! name that is neither, applies a user-given texture, and guards the loaders against panics
//! ([`catch_panic`]), so that one bad file in a batch, or one dropped on the viewer's window,
//! becomes an error naming it instead of taking the process down.

use std::path::{Path, PathBuf};

use super::{LoadError, LoadOptions, Loaded, Location, load_with};
use crate::procedural::Builtin;

/// What to load: a model file or a built-in name, and a texture for every material.
///
/// Build one from a `&str` (`"knot".into()`) or with [`ModelSpec::new`].
#[derive(Clone, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct ModelSpec {
    /// A model file (.obj, .ply, .stl, .gltf, .glb), or a built-in: `NAME` or `NAME:N` with a
    /// resolution (see [`Builtin::parse`]). An existing file wins over a built-in of the same
    /// name.
    pub model: String,
    /// A texture image (PNG or JPEG) for every material, e.g. for an OBJ without an `.mtl`
    /// file (the CLI's `--texture`). Default: none.
    pub texture: Option<PathBuf>,
}

impl ModelSpec {
    /// The model `model` with no texture.
    pub fn new(model: impl Into<String>) -> Self {
        Self {
            model: model.into(),
            texture: None,
        }
    }

    /// The same model with `texture` for every material (`None`: the model's own).
    #[must_use]
    pub fn with_texture(mut self, texture: Option<PathBuf>) -> Self {
        self.texture = texture;
        self
    }
}

impl From<&str> for ModelSpec {
    fn from(model: &str) -> Self {
        Self::new(model)
    }
}

/// The warning [`load_spec`] adds, first among the warnings, when a texture is given for a model
/// without texture coordinates.
pub const TEXTURE_WITHOUT_UVS: &str =
    "the model has no texture coordinates, so --texture has no effect";

/// The names of the built-in models, comma-separated, for messages.
fn builtin_names() -> String {
    Builtin::ALL
        .iter()
        .map(|(n, _)| *n)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Loads `spec`: an existing file with [`load_with`] and `opts`, otherwise a built-in such as
/// `sphere` or `knot:96`; then applies [`ModelSpec::texture`] to every material. A built-in's
/// [`Loaded::format`] is `built-in NAME`.
///
/// Loading runs under [`catch_panic`]: a panic (a bug in inkshade, never the user's fault)
/// becomes an error that names the model.
///
/// # Errors
/// [`LoadError`] for a name that is neither a file nor a built-in (the message lists the
/// built-ins), a built-in with a bad resolution, whatever [`load_with`] refuses, a texture
/// that cannot be read or decoded, and a panic while loading.
pub fn load_spec(spec: &ModelSpec, opts: &LoadOptions) -> Result<Loaded, LoadError> {
    load_spec_inner(spec, opts, false).map(|(l, _)| l)
}

/// [`load_spec`], with the model's animation data (see
/// [`load_animated_with`](super::load_animated_with)); a built-in has none.
///
/// # Errors
/// As [`load_spec`], and for corrupt animation data.
pub fn load_spec_animated(
    spec: &ModelSpec,
    opts: &LoadOptions,
) -> Result<(Loaded, crate::anim::Rig), LoadError> {
    load_spec_inner(spec, opts, true)
}

fn load_spec_inner(
    spec: &ModelSpec,
    opts: &LoadOptions,
    animated: bool,
) -> Result<(Loaded, crate::anim::Rig), LoadError> {
    let name = spec.model.as_str();
    let path = Path::new(name);
    let mut rig = crate::anim::Rig::default();
    let mut loaded = if path.exists() {
        if animated {
            let (l, r) = catch_panic(name, || super::load_animated_with(path, opts))??;
            rig = r;
            l
        } else {
            catch_panic(name, || load_with(path, opts))??
        }
    } else if let Some(parsed) = Builtin::parse(name) {
        let (builtin, resolution) =
            parsed.map_err(|message| LoadError::new(name, Location::None, message))?;
        Loaded {
            mesh: catch_panic(name, || builtin.build(resolution))?,
            format: format!("built-in {}", builtin.name()),
            warnings: Vec::new(),
        }
    } else {
        return Err(LoadError::new(
            name,
            Location::None,
            format!(
                "no such file, and not a built-in model (built-ins: {}; add `:N` for the \
                 resolution, e.g. `sphere:128`)",
                builtin_names()
            ),
        ));
    };
    if let Some(texture) = &spec.texture {
        let tex = super::image::load_texture_file(texture)
            .map_err(|message| LoadError::new(texture, Location::None, message))?;
        if loaded.mesh.uvs.is_none() {
            loaded.warnings.insert(0, TEXTURE_WITHOUT_UVS.to_owned());
        }
        for m in &mut loaded.mesh.materials {
            m.texture = Some(tex.clone());
        }
    }
    Ok((loaded, rig))
}

/// Runs `f`, turning a panic (a bug in inkshade, never the user's fault) into a [`LoadError`]
/// that names `spec`, the model being read, so that one bad file cannot take the process down.
/// Callers also run later stages on the model (such as [`prepare`](crate::topology::prepare))
/// under it.
///
/// # Errors
/// When `f` panics: `SPEC: internal error while reading this model (PANIC MESSAGE); ...`.
pub fn catch_panic<T>(spec: &str, f: impl FnOnce() -> T) -> Result<T, LoadError> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).map_err(|payload| {
        let what = payload
            .downcast_ref::<&str>()
            .map(|s| (*s).to_owned())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".to_owned());
        LoadError::new(
            spec,
            Location::None,
            format!(
                "internal error while reading this model ({what}); this is a bug in inkshade, \
                 please report it with the file"
            ),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir() -> PathBuf {
        let d = std::env::temp_dir().join(format!("inkshade-spec-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn builtins_load_by_name_and_resolution() {
        let opts = LoadOptions::default();
        let knot = load_spec(&"knot".into(), &opts).unwrap();
        assert_eq!(knot.format, "built-in knot");
        assert!(knot.warnings.is_empty());
        let coarse = load_spec(&"sphere:8".into(), &opts).unwrap();
        let fine = load_spec(&"sphere:32".into(), &opts).unwrap();
        assert!(coarse.mesh.triangle_count() > 0);
        assert!(fine.mesh.triangle_count() > coarse.mesh.triangle_count());
        for (name, _) in Builtin::ALL {
            assert!(load_spec(&name.into(), &opts).is_ok(), "{name}");
        }
        let e = load_spec(&"sphere:0".into(), &opts)
            .unwrap_err()
            .to_string();
        assert!(e.contains("sphere") && e.contains("4096"), "{e}");
    }

    #[test]
    fn a_name_that_is_neither_lists_the_builtins() {
        let e = load_spec(&"no-such-model-xyz.obj".into(), &LoadOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("no-such-model-xyz.obj: no such file"), "{e}");
        for (name, _) in Builtin::ALL {
            assert!(e.contains(name), "{e}");
        }
    }

    #[test]
    fn a_file_wins_and_its_errors_name_it() {
        let d = dir();
        let good = d.join("tri.obj");
        std::fs::write(&good, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
        let l = load_spec(&good.to_str().unwrap().into(), &LoadOptions::default()).unwrap();
        assert_eq!(l.mesh.triangle_count(), 1);
        assert_eq!(l.format, "OBJ");
        let junk = d.join("junk.ply");
        std::fs::write(&junk, [0xffu8, 0, 1, 2, 3]).unwrap();
        let e = load_spec(&junk.to_str().unwrap().into(), &LoadOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("junk.ply"), "{e}");
    }

    #[test]
    #[cfg(feature = "io")]
    fn a_texture_reaches_every_material_and_warns_without_uvs() {
        let d = dir();
        let png = d.join("red.png");
        let mut bytes = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut bytes, 1, 1);
            enc.set_color(png::ColorType::Rgba);
            enc.set_depth(png::BitDepth::Eight);
            let mut w = enc.write_header().unwrap();
            w.write_image_data(&[255, 0, 0, 255]).unwrap();
        }
        std::fs::write(&png, bytes).unwrap();
        let spec = ModelSpec::new("cube").with_texture(Some(png.clone()));
        let l = load_spec(&spec, &LoadOptions::default()).unwrap();
        assert!(l.mesh.materials.iter().all(|m| m.texture.is_some()));
        assert_eq!(
            l.mesh.uvs.is_none(),
            l.warnings.first().map(String::as_str) == Some(TEXTURE_WITHOUT_UVS)
        );
        let missing = ModelSpec::new("cube").with_texture(Some(d.join("none.png")));
        let e = load_spec(&missing, &LoadOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("none.png"), "{e}");
    }

    #[test]
    fn a_panic_becomes_an_error_naming_the_model() {
        let e = catch_panic("bad.obj", || -> u32 { panic!("index out of range") }).unwrap_err();
        let msg = e.to_string();
        assert!(msg.starts_with("bad.obj: internal error"), "{msg}");
        assert!(
            msg.contains("index out of range") && msg.contains("bug"),
            "{msg}"
        );
        let owned = catch_panic("x", || -> u32 { panic!("{}", String::from("owned")) });
        assert!(owned.unwrap_err().to_string().contains("owned"));
        assert_eq!(catch_panic("x", || 7).unwrap(), 7);
    }
}
