//! [`render_svg_sets`]: line sets as SVG, one Inkscape layer (`<g>` with `id` and
//! `inkscape:label`) per set, in drawing order.
//!
//! Each set's strokes are split by exact quantitative invisibility ([`Visibility::split`], the
//! same ray casts as [`super::render_svg`]'s hidden lines), and the set keeps the pieces its
//! `visibility` asks for: `qi = 0` (visible), `qi > 0` (hidden) or all. A piece is then drawn
//! as [`super::render_svg`] draws it: a constant-width or dashed set as stroked centre lines
//! (`stroke-dasharray` for the dashes), any other set as filled outlines; a set with both a
//! variable width and a dash is cut into dashes first ([`crate::dash::dash_strokes`]) and each
//! dash outlined. With the same style, a hidden set therefore writes exactly the paths of
//! [`super::HiddenLines::Dashed`].

use glam::Vec2;

use super::document::{SvgDocument, SvgGroup, SvgShape, SvgStroke, write_svg};
use super::plotter::{Polyline, plot_order};
use super::render::{SvgError, SvgOptions, SvgRender, band_fills, check_inputs, piece_runs};
use crate::bvh::Bvh;
use crate::camera::Camera;
use crate::dash::dash_strokes;
use crate::line_sets::SetStrokes;
use crate::linework::viewpoint;
use crate::mesh::Mesh;
use crate::stroke::{ScreenPoint, ScreenStroke, ScreenStrokes, stroke_outline};
use crate::style::SetVisibility;
use crate::topology::Topology;
use crate::visibility::{Pieces, Visibility};

/// Renders line sets as SVG: `sets` from [`crate::line_sets::LineSetPass::strokes`] for
/// `camera`, everything else as [`super::render_svg`] (whose `opts.style` and `opts.hidden*`
/// are not used: each set has its own style and visibility).
///
/// # Errors
/// As [`super::render_svg`].
pub fn render_svg_sets(
    mesh: &Mesh,
    topo: &Topology,
    bvh: &Bvh,
    sets: &[SetStrokes],
    camera: &Camera,
    opts: &SvgOptions<'_>,
) -> Result<SvgRender, SvgError> {
    check_inputs(mesh, topo, opts)?;
    let project = |p| camera.project_visible(p);
    let view = &viewpoint(camera);
    let fills = band_fills(mesh, bvh, opts, &project, view)?;
    let mut result = SvgRender {
        band_rings: fills.iter().map(|f| f.rings.len()).sum(),
        ..SvgRender::default()
    };
    let mut pieces = Pieces::default();
    let mut visibility = Visibility::new();
    let mut groups = Vec::with_capacity(sets.len());
    for set in sets {
        let mut vopts = opts.visibility;
        vopts.exact_qi = set.visibility != SetVisibility::Visible;
        visibility.split(
            bvh,
            topo,
            &set.strokes,
            &set.widths,
            project,
            view,
            &vopts,
            &mut pieces,
        )?;
        let mut lines: Vec<(Polyline, Vec<f32>, bool)> = Vec::new();
        for i in 0..pieces.pieces.len() {
            let qi = pieces.pieces[i].qi;
            if !set.visibility.keeps(qi) {
                continue;
            }
            for (line, widths) in piece_runs(&pieces, i, &project) {
                if qi > 0 {
                    result.hidden_pieces += 1;
                } else {
                    result.visible_pieces += 1;
                }
                lines.push((line, widths, qi > 0));
            }
        }
        let strokes = match opts.mode {
            super::LineMode::Plotter => {
                let (ordered, stats) = plot_order(
                    lines.into_iter().map(|(l, ..)| l).collect(),
                    opts.plotter_merge_px,
                );
                let plotter = result.plotter.get_or_insert_with(Default::default);
                plotter.paths_in += stats.paths_in;
                plotter.paths_out += stats.paths_out;
                plotter.travel_before_px += stats.travel_before_px;
                plotter.travel_after_px += stats.travel_after_px;
                ordered
                    .into_iter()
                    .map(|l| SvgStroke {
                        shape: SvgShape::Line {
                            points: l.points,
                            closed: l.closed,
                            width: opts.pen_width_px,
                        },
                        color: set.style.color,
                        dash: set.dash,
                        class: None,
                    })
                    .collect()
            }
            super::LineMode::Strokes => set_strokes(set, lines),
        };
        groups.push(SvgGroup {
            id: set.name.clone(),
            label: set.name.clone(),
            strokes,
        });
    }
    let doc = SvgDocument {
        width: opts.width,
        height: opts.height,
        title: opts.title.map(str::to_owned),
        background: opts.background,
        raster_png: opts.raster_png.map(<[u8]>::to_vec),
        fills,
        strokes: Vec::new(),
        groups,
    };
    let mut svg = String::new();
    // Writing to a String cannot fail.
    let _ = write_svg(&mut svg, &doc);
    result.svg = svg;
    Ok(result)
}

/// The paths of one set's pieces (`hidden` marks the pieces behind the surface).
fn set_strokes(set: &SetStrokes, lines: Vec<(Polyline, Vec<f32>, bool)>) -> Vec<SvgStroke> {
    let style = &set.style;
    let class = |hidden: bool| Some(if hidden { "hidden" } else { "visible" }.to_owned());
    let mut out = Vec::with_capacity(lines.len());
    let mut rings = Vec::new();
    let mut screen = ScreenStrokes::default();
    let mut dashed = ScreenStrokes::default();
    for (line, widths, hidden) in lines {
        match (style.constant, set.dash) {
            (true, dash) => out.push(SvgStroke {
                shape: SvgShape::Line {
                    points: line.points,
                    closed: line.closed,
                    width: style.width_max,
                },
                color: style.color,
                dash,
                class: class(hidden),
            }),
            (false, None) => {
                stroke_outline(&line.points, &widths, line.closed, style, &mut rings);
                out.push(SvgStroke {
                    shape: SvgShape::Outline(std::mem::take(&mut rings)),
                    color: style.color,
                    dash: None,
                    class: class(hidden),
                });
            }
            (false, Some(pattern)) => {
                screen.points.clear();
                screen.strokes.clear();
                screen
                    .points
                    .extend(
                        line.points
                            .iter()
                            .zip(&widths)
                            .map(|(&pos, &width)| ScreenPoint {
                                pos,
                                depth: 0.0,
                                width,
                                source: 0,
                            }),
                    );
                screen.strokes.push(ScreenStroke {
                    start: 0,
                    len: screen.points.len() as u32,
                    closed: line.closed,
                    stroke: 0,
                });
                dash_strokes(&screen, pattern, &mut dashed);
                for d in 0..dashed.strokes.len() {
                    let pts = dashed.stroke_points(d);
                    let p: Vec<Vec2> = pts.iter().map(|q| q.pos).collect();
                    let w: Vec<f32> = pts.iter().map(|q| q.width).collect();
                    stroke_outline(&p, &w, false, style, &mut rings);
                    out.push(SvgStroke {
                        shape: SvgShape::Outline(std::mem::take(&mut rings)),
                        color: style.color,
                        dash: None,
                        class: class(hidden),
                    });
                }
            }
        }
    }
    out
}
