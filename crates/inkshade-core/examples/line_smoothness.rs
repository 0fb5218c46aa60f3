//! How smooth each line type is in pen-plotter SVG output: the turning of the visible centre
//! lines per length, and their mean length, for mesh-edge silhouettes and smooth contours.
//!
//! ```sh
//! cargo run --release -p inkshade-core --example line_smoothness -- MODEL...
//! ```
//!
//! Each model is framed as `inkshade render` frames it (its bounding sphere), at 1024x1024,
//! yaw 30, pitch 10, and drawn as `--svg-plotter` does: exact hidden-line removal, visible
//! pieces merged where their ends meet and ordered for the pen ([`plot_order`]). Turning is the
//! sum of the absolute turns at the interior points of every path (every point of a closed
//! one), in radians per 100 px of path length; mean length is the total length over the number
//! of paths. Prints a Markdown table.

use std::process::ExitCode;

use glam::Vec2;
use inkshade_core::bvh::Bvh;
use inkshade_core::io::{ModelSpec, load_spec};
use inkshade_core::lines::LineKinds;
use inkshade_core::linework::{Linework, viewpoint};
use inkshade_core::style::LineStyle;
use inkshade_core::svg::{Polyline, plot_order};
use inkshade_core::visibility::{Pieces, Visibility, VisibilityOptions};
use inkshade_core::{Camera, CameraParams, LoadOptions, PrepareOptions, ShadingParams, prepare};

fn main() -> ExitCode {
    let models: Vec<String> = std::env::args().skip(1).collect();
    if models.is_empty() {
        eprintln!("usage: line_smoothness MODEL...");
        return ExitCode::FAILURE;
    }
    println!("| model | type | paths | turning (rad / 100 px) | mean stroke length (px) |");
    println!("| --- | --- | --- | --- | --- |");
    for m in &models {
        if let Err(e) = run(m) {
            eprintln!("error: {m}: {e}");
            return ExitCode::FAILURE;
        }
    }
    ExitCode::SUCCESS
}

fn run(model: &str) -> Result<(), Box<dyn std::error::Error>> {
    let loaded = load_spec(&ModelSpec::new(model), &LoadOptions::default())?;
    let prepared = prepare(loaded.mesh, &PrepareOptions::default())?;
    let (mesh, topo) = (&prepared.mesh, &prepared.topology);
    let (centre, radius) = mesh.bounding_sphere().ok_or("no triangles")?;
    let mut params = CameraParams::default();
    params.yaw_deg = 30.0;
    params.pitch_deg = 10.0;
    let camera = Camera::frame_sphere(centre, radius, &params, 1024, 1024);
    let bvh = Bvh::build(mesh);
    for kind in [LineKinds::SILHOUETTE, LineKinds::CONTOUR] {
        let mut style = LineStyle::default();
        style.enabled = true;
        style.silhouette = kind == LineKinds::SILHOUETTE;
        style.boundary = false;
        style.contour = kind == LineKinds::CONTOUR;
        let mut lw = Linework::new();
        lw.frame(mesh, topo, &camera, &ShadingParams::default(), &style)?;
        let mut pieces = Pieces::default();
        let mut vopts = VisibilityOptions::default();
        vopts.exact_qi = false;
        Visibility::new().split(
            &bvh,
            topo,
            lw.strokes(),
            lw.widths(),
            |p| camera.project_visible(p),
            &viewpoint(&camera),
            &vopts,
            &mut pieces,
        )?;
        let mut lines = Vec::new();
        for i in 0..pieces.pieces.len() {
            let p = pieces.pieces[i];
            if p.qi > 0 {
                continue;
            }
            let mut run: Vec<Vec2> = Vec::new();
            let mut gap = false;
            for &q in pieces.piece_points(i) {
                match camera.project_visible(q).filter(|s| s.is_finite()) {
                    Some(s) => run.push(s.truncate()),
                    None => {
                        gap = true;
                        if run.len() >= 2 {
                            lines.push(Polyline {
                                points: std::mem::take(&mut run),
                                closed: false,
                            });
                        }
                        run.clear();
                    }
                }
            }
            if run.len() >= 2 {
                lines.push(Polyline {
                    points: run,
                    closed: p.closed && !gap,
                });
            }
        }
        let (paths, _) = plot_order(lines, 0.05);
        let (turn, mean) = measure(&paths);
        println!(
            "| {model} | {} | {} | {turn:.1} | {mean:.1} |",
            kind.name().unwrap_or("?"),
            paths.len()
        );
    }
    Ok(())
}

/// (turning in rad per 100 px, mean path length in px).
fn measure(paths: &[Polyline]) -> (f64, f64) {
    let (mut len, mut turn) = (0.0f64, 0.0f64);
    for p in paths {
        let mut pts = p.points.clone();
        if p.closed {
            pts.push(pts[0]);
        }
        let segs: Vec<Vec2> = pts
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(|s| s.length() > 1e-6)
            .collect();
        len += segs.iter().map(|s| f64::from(s.length())).sum::<f64>();
        let mut pairs: Vec<(Vec2, Vec2)> = segs.windows(2).map(|w| (w[0], w[1])).collect();
        if p.closed && segs.len() > 2 {
            pairs.push((segs[segs.len() - 1], segs[0]));
        }
        for (a, b) in pairs {
            turn += f64::from(a.perp_dot(b).atan2(a.dot(b)).abs());
        }
    }
    let per_100 = if len > 0.0 { 100.0 * turn / len } else { 0.0 };
    let mean = if paths.is_empty() {
        0.0
    } else {
        len / paths.len() as f64
    };
    (per_100, mean)
}
