//! A line drawing of a model as SVG, on the CPU alone: load, prepare the topology, extract and
//! chain the lines (silhouettes by Eq. 6, creases, boundaries), give them widths from the light,
//! and write them with exact hidden-line removal.
//!
//! ```sh
//! cargo run -p inkshade-core --example lines_to_svg -- [MODEL] [OUT.svg]
//! ```
//!
//! `MODEL` is a file (OBJ, PLY, STL, glTF) or a built-in name such as `knot` or `sphere:64`
//! (default `knot`); `OUT.svg` defaults to `lines.svg`.

use std::process::ExitCode;

use inkshade_core::bvh::Bvh;
use inkshade_core::io::{ModelSpec, load_spec, output};
use inkshade_core::linework::{Linework, stroke_style};
use inkshade_core::style::LineStyle;
use inkshade_core::svg::{SvgOptions, render_svg};
use inkshade_core::{Camera, CameraParams, LoadOptions, PrepareOptions, ShadingParams, prepare};

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let model = args.next().unwrap_or_else(|| "knot".to_owned());
    let out = args.next().unwrap_or_else(|| "lines.svg".to_owned());
    match run(&model, &out) {
        Ok(summary) => {
            println!("{summary}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(model: &str, out: &str) -> Result<String, Box<dyn std::error::Error>> {
    // Load (a file or a built-in) and weld, orient and clean it for adjacency.
    let loaded = load_spec(&ModelSpec::new(model), &LoadOptions::default())?;
    for w in &loaded.warnings {
        eprintln!("warning: {w}");
    }
    let prepared = prepare(loaded.mesh, &PrepareOptions::default())?;
    let (mesh, topo) = (&prepared.mesh, &prepared.topology);

    // A camera that frames the model, 800 x 800 pixels.
    let bounds = mesh.bounds().ok_or("the model has no vertices")?;
    let camera = Camera::frame(bounds, &CameraParams::default(), 800, 800);

    // Lines for this view: extract, chain, and widths from the default light.
    let style = LineStyle::default();
    let mut linework = Linework::new();
    linework.frame(mesh, topo, &camera, &ShadingParams::default(), &style)?;

    // Exact hidden-line removal against a BVH of the mesh (built once per mesh).
    let bvh = Bvh::build(mesh);
    let opts = {
        let mut o = SvgOptions::default();
        o.width = camera.viewport.x;
        o.height = camera.viewport.y;
        o.style = stroke_style(&style);
        o
    };
    let svg = render_svg(
        mesh,
        topo,
        &bvh,
        linework.strokes(),
        &camera,
        &opts,
        linework.widths(),
    )?;
    output::write_atomic(std::path::Path::new(out), |w| {
        w.write_all(svg.svg.as_bytes())?;
        Ok(())
    })?;
    Ok(format!(
        "{out}: {} strokes, {} visible pieces, {} triangles",
        linework.strokes().strokes.len(),
        svg.visible_pieces,
        mesh.indices.len()
    ))
}
