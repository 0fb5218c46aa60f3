//! The golden scenes: a name, a model, a camera and a style per case (see `golden.rs`, which
//! compares them with reference images, and `tuning.rs`, which renders them under both raster
//! tunings).

use inkshade_core::camera::CameraParams;
use inkshade_core::illum::{ShadingModel, ShadingParams};
use inkshade_core::procedural::Builtin;
use inkshade_core::style::LineStyle;
use inkshade_core::topology::Prepared;

/// Where a case's mesh comes from.
pub enum Model {
    /// A procedural built-in, as the CLI spells it (`"sphere"`, `"torus:32"`).
    Builtin(&'static str),
    /// A file under `INKSHADE_MODELS` (the test is skipped when it is missing).
    File(&'static str),
    /// A file and a texture for all its materials (Spot's OBJ has no .mtl).
    Textured(&'static str, &'static str),
}

pub struct Case {
    pub name: &'static str,
    pub model: Model,
    pub camera: CameraParams,
    pub style: ShadingParams,
    /// Stylized lines drawn over the shading (`None`: shading only).
    pub lines: Option<LineStyle>,
}

fn toon() -> ShadingParams {
    ShadingParams::default()
}

fn phong() -> ShadingParams {
    let mut o = ShadingParams::default();
    o.shading = ShadingModel::Phong;
    o
}

fn front() -> CameraParams {
    CameraParams::default()
}

fn above() -> CameraParams {
    let mut o = CameraParams::default();
    o.yaw_deg = 30.0;
    o.pitch_deg = 35.0;
    o
}

fn case(name: &'static str, model: Model, camera: CameraParams, style: ShadingParams) -> Case {
    Case {
        name,
        model,
        camera,
        style,
        lines: None,
    }
}

fn with_lines(mut c: Case) -> Case {
    c.lines = Some({
        let mut o = LineStyle::default();
        o.enabled = true;
        o
    });
    c
}

fn side() -> CameraParams {
    let mut o = CameraParams::default();
    o.yaw_deg = 120.0;
    o.pitch_deg = 10.0;
    o
}

/// The golden cases: one line each.
pub fn cases() -> Vec<Case> {
    use Model::*;
    vec![
        case("sphere_toon", Builtin("sphere"), front(), toon()),
        case("sphere_phong", Builtin("sphere"), front(), phong()),
        case("torus_toon", Builtin("torus"), above(), toon()),
        case("torus_phong", Builtin("torus"), above(), phong()),
        case("bunny_toon", File("bun_zipper.ply"), front(), toon()),
        case("bunny_phong", File("bun_zipper.ply"), front(), phong()),
        with_lines(case(
            "bunny_toon_lines",
            File("bun_zipper.ply"),
            front(),
            toon(),
        )),
        with_lines(case("knot_toon_lines", Builtin("knot"), above(), toon())),
        case(
            "spot_toon",
            Textured("spot/spot_triangulated.obj", "spot/spot_texture.png"),
            side(),
            toon(),
        ),
        case(
            "spot_phong",
            Textured("spot/spot_triangulated.obj", "spot/spot_texture.png"),
            side(),
            phong(),
        ),
    ]
}

/// The case's mesh and topology (files go through the topology stage), or `None` to skip.
pub fn load(model: &Model) -> Option<Prepared> {
    let mesh = match model {
        Model::Builtin(spec) => match Builtin::parse(spec) {
            Some(Ok((b, res))) => b.build(res),
            other => panic!("bad built-in spec {spec:?}: {other:?}"),
        },
        Model::File(rel) | Model::Textured(rel, _) => {
            let path = inkshade_testkit::model(rel)?;
            let mut mesh = inkshade_core::load(&path)
                .unwrap_or_else(|e| panic!("{e}"))
                .mesh;
            if let Model::Textured(_, tex) = model {
                let tex = inkshade_core::io::image::load_texture_file(
                    &inkshade_testkit::models_dir().join(tex),
                )
                .unwrap_or_else(|e| panic!("{tex}: {e}"));
                for m in &mut mesh.materials {
                    m.texture = Some(tex.clone());
                }
            }
            mesh
        }
    };
    Some(
        inkshade_core::prepare(mesh, &inkshade_core::PrepareOptions::default())
            .unwrap_or_else(|e| panic!("{e}")),
    )
}
