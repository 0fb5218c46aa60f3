//! [`render_svg`]: strokes of one view to an SVG document, with exact hidden-line removal
//! ([`crate::visibility`]), optional toon bands ([`crate::bands`]) and strokes as filled
//! outlines or centre lines.

use glam::{Vec2, Vec3, Vec4};

use super::document::{SvgDocument, SvgFill, SvgShape, SvgStroke, write_svg};
use super::plotter::{PlotterStats, Polyline, plot_order};
use crate::bands::{BandError, BandOptions, BandSpec, band_polygons};
use crate::bvh::Bvh;
use crate::camera::Camera;
use crate::lines::StrokeSet;
use crate::linework::viewpoint;
use crate::mesh::Mesh;
use crate::stroke::{StrokeStyle, stroke_outline};
use crate::topology::Topology;
use crate::visibility::{Pieces, Visibility, VisibilityError, VisibilityOptions};

/// How hidden lines (pieces with `qi > 0`) are drawn.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum HiddenLines {
    /// Not drawn (default).
    #[default]
    None,
    /// Drawn as thin dashed lines in a lighter colour, under the visible lines.
    Dashed,
}

/// How visible lines are drawn.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LineMode {
    /// Strokes as in the raster output: variable width (thicker toward dark regions) as filled
    /// outlines; constant width ([`StrokeStyle::constant`]) as stroked centre lines. Default.
    #[default]
    Strokes,
    /// Pen plotter: constant-width centre lines only, merged where ends coincide and ordered to
    /// cut pen-up travel ([`plot_order`]).
    Plotter,
}

/// Toon bands to fill under the lines.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BandLayer<'a> {
    /// Scalar fields and thresholds.
    pub spec: BandSpec<'a>,
    /// Linear RGBA fill of band `b` on material `m`: `colors[m * spec.band_count() + b]`
    /// (missing entries: mid grey).
    pub colors: &'a [Vec4],
    /// Visibility and subdivision options.
    pub options: BandOptions,
}

/// Options of [`render_svg`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct SvgOptions<'a> {
    /// Canvas width in pixels (normally the camera's viewport width). Default: `1024`.
    pub width: u32,
    /// Canvas height in pixels. Default: `1024`.
    pub height: u32,
    /// Stroke widths, colour, taper. Default: [`StrokeStyle::default`].
    pub style: StrokeStyle,
    /// Strokes or plotter centre lines. Default: [`LineMode::Strokes`].
    pub mode: LineMode,
    /// Pen width in pixels in [`LineMode::Plotter`]. Default: `1.0`.
    pub pen_width_px: f32,
    /// Ends closer than this many pixels are joined in plotter mode. Default: `0.05`.
    pub plotter_merge_px: f32,
    /// Whether hidden lines are drawn. Default: [`HiddenLines::None`].
    pub hidden: HiddenLines,
    /// Colour of hidden lines; `None`: the stroke colour mixed 60% toward white. Default: `None`.
    pub hidden_color: Option<Vec4>,
    /// Width of hidden lines in pixels. Default: `0.75`.
    pub hidden_width_px: f32,
    /// Dash pattern of hidden lines `[on, off]` in pixels. Default: `[4, 3]`.
    pub hidden_dash: [f32; 2],
    /// Sampling and ray options. When hidden lines are not drawn, only any-hit tests are made
    /// whatever [`VisibilityOptions::exact_qi`] says. Default: [`VisibilityOptions::default`].
    pub visibility: VisibilityOptions,
    /// Background colour (linear RGBA), or transparent. Default: `None`.
    pub background: Option<Vec4>,
    /// PNG image embedded under the lines (e.g. the raster toon shading). Default: `None`.
    pub raster_png: Option<&'a [u8]>,
    /// Toon band polygons under the lines. Default: `None`.
    pub bands: Option<BandLayer<'a>>,
    /// Document title. Default: `None`.
    pub title: Option<&'a str>,
}

impl Default for SvgOptions<'_> {
    fn default() -> Self {
        Self {
            width: 1024,
            height: 1024,
            style: StrokeStyle::default(),
            mode: LineMode::Strokes,
            pen_width_px: 1.0,
            plotter_merge_px: 0.05,
            hidden: HiddenLines::None,
            hidden_color: None,
            hidden_width_px: 0.75,
            hidden_dash: [4.0, 3.0],
            visibility: VisibilityOptions::default(),
            background: None,
            raster_png: None,
            bands: None,
            title: None,
        }
    }
}

/// Why an SVG could not be made.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SvgError {
    /// The canvas size is zero.
    #[error("SVG canvas {width}x{height} px is empty (use a width and height of at least 1)")]
    Size {
        /// Width given.
        width: u32,
        /// Height given.
        height: u32,
    },
    /// The topology does not belong to the mesh.
    #[error(
        "topology does not match the mesh: {0} (build it with Topology::build or prepare for this \
         mesh)"
    )]
    TopologyMismatch(String),
    /// Hidden-line removal failed.
    #[error(transparent)]
    Visibility(#[from] VisibilityError),
    /// Band computation failed.
    #[error(transparent)]
    Bands(#[from] BandError),
}

/// What [`render_svg`] made.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SvgRender {
    /// The SVG text.
    pub svg: String,
    /// Visible pieces written.
    pub visible_pieces: usize,
    /// Hidden pieces written (0 unless [`HiddenLines::Dashed`]).
    pub hidden_pieces: usize,
    /// Band polygons (rings) written.
    pub band_rings: usize,
    /// Pen-up travel statistics of the visible lines in plotter mode.
    pub plotter: Option<PlotterStats>,
}

/// Renders a line drawing as SVG with exact hidden-line removal, in one call.
///
/// - `mesh`, `topo`: the mesh and its [`Topology`] (from [`crate::topology::prepare`] or
///   [`Topology::build`]); `bvh`: [`Bvh::build`] of `mesh`, built once and reused for every
///   view of it (a turntable); `strokes`: chained lines of this view
///   ([`crate::lines::Chainer`]).
/// - `camera`: the view. Points project with [`Camera::project_visible`] (those outside the
///   depth range are dropped), and facing and rays use its eye ([`viewpoint`]), so the two
///   always agree. The canvas is `opts.width × opts.height`, normally `camera.viewport`.
/// - `widths`: per [`StrokeSet::vertices`] entry, from [`crate::stroke::stroke_widths`] (empty:
///   every point gets the style's width floor).
///
/// Splits strokes into pieces of constant quantitative invisibility ([`Visibility::split`]),
/// optionally computes band polygons ([`band_polygons`]), and writes the document
/// ([`build_document`], [`write_svg`]).
///
/// # Errors
/// [`SvgError::Size`] for an empty canvas, [`SvgError::TopologyMismatch`] when `topo` was not
/// built for `mesh`, and the errors of [`Visibility::split`] and [`band_polygons`].
pub fn render_svg(
    mesh: &Mesh,
    topo: &Topology,
    bvh: &Bvh,
    strokes: &StrokeSet,
    camera: &Camera,
    opts: &SvgOptions<'_>,
    widths: &[f32],
) -> Result<SvgRender, SvgError> {
    check_inputs(mesh, topo, opts)?;
    let project = |p| camera.project_visible(p);
    let view = &viewpoint(camera);
    let mut vopts = opts.visibility;
    if opts.hidden == HiddenLines::None {
        vopts.exact_qi = false;
    }
    let mut pieces = Pieces::default();
    Visibility::new().split(
        bvh,
        topo,
        strokes,
        widths,
        project,
        view,
        &vopts,
        &mut pieces,
    )?;
    let fills = band_fills(mesh, bvh, opts, &project, view)?;
    let (doc, mut result) = build_document(&pieces, &project, opts, fills);
    let mut svg = String::new();
    // Writing to a String cannot fail.
    let _ = write_svg(&mut svg, &doc);
    result.svg = svg;
    Ok(result)
}

/// The band polygons of `opts.bands` as fills (none without bands).
pub(super) fn band_fills(
    mesh: &Mesh,
    bvh: &Bvh,
    opts: &SvgOptions<'_>,
    project: &(impl Fn(Vec3) -> Option<Vec3> + Sync),
    view: &crate::lines::Viewpoint,
) -> Result<Vec<SvgFill>, SvgError> {
    let Some(layer) = &opts.bands else {
        return Ok(Vec::new());
    };
    let groups = band_polygons(mesh, bvh, &layer.spec, project, view, &layer.options)?;
    let nb = layer.spec.band_count();
    Ok(groups
        .into_iter()
        .map(|g| SvgFill {
            color: layer
                .colors
                .get(g.material as usize * nb + g.band as usize)
                .copied()
                .unwrap_or(Vec4::new(0.5, 0.5, 0.5, 1.0)),
            class: Some(format!("band{} material{}", g.band, g.material)),
            rings: g.rings,
        })
        .collect())
}

/// Checks the canvas size and that `topo` belongs to `mesh` (what [`render_svg`] refuses).
pub(super) fn check_inputs(
    mesh: &Mesh,
    topo: &Topology,
    opts: &SvgOptions<'_>,
) -> Result<(), SvgError> {
    if opts.width == 0 || opts.height == 0 {
        return Err(SvgError::Size {
            width: opts.width,
            height: opts.height,
        });
    }
    if topo.face_normals.len() != mesh.indices.len()
        || topo.edge_face_start.len() != topo.edges.len() + 1
    {
        return Err(SvgError::TopologyMismatch(format!(
            "{} face normals and {} edge offsets for {} triangles and {} edges",
            topo.face_normals.len(),
            topo.edge_face_start.len(),
            mesh.indices.len(),
            topo.edges.len()
        )));
    }
    Ok(())
}

/// The runs of piece `i` whose points project, as screen polylines with their widths: a point
/// that does not project splits the piece (and opens a closed one).
pub(super) fn piece_runs(
    pieces: &Pieces,
    i: usize,
    project: &(impl Fn(Vec3) -> Option<Vec3> + Sync),
) -> Vec<(Polyline, Vec<f32>)> {
    let Some(p) = pieces.pieces.get(i) else {
        return Vec::new();
    };
    let (p3, w3) = (pieces.piece_points(i), pieces.piece_widths(i));
    let mut runs: Vec<(Vec<Vec2>, Vec<f32>)> = Vec::new();
    let mut pts: Vec<Vec2> = Vec::new();
    let mut ws: Vec<f32> = Vec::new();
    let mut gap = false;
    for (k, &q) in p3.iter().enumerate() {
        match project(q).filter(|s| s.is_finite()) {
            Some(s) => {
                pts.push(s.truncate());
                ws.push(w3.get(k).copied().unwrap_or(0.0));
            }
            None => {
                gap = true;
                if pts.len() >= 2 {
                    runs.push((std::mem::take(&mut pts), std::mem::take(&mut ws)));
                }
                pts.clear();
                ws.clear();
            }
        }
    }
    if pts.len() >= 2 {
        runs.push((pts, ws));
    }
    let closed = p.closed && !gap;
    runs.into_iter()
        .map(|(points, widths)| (Polyline { points, closed }, widths))
        .collect()
}

/// Builds the document from visibility pieces and band fills (see [`render_svg`]); the returned
/// [`SvgRender`] has everything but the text.
pub fn build_document(
    pieces: &Pieces,
    project: &(impl Fn(Vec3) -> Option<Vec3> + Sync),
    opts: &SvgOptions<'_>,
    fills: Vec<SvgFill>,
) -> (SvgDocument, SvgRender) {
    let mut result = SvgRender {
        band_rings: fills.iter().map(|f| f.rings.len()).sum(),
        ..SvgRender::default()
    };
    let style = &opts.style;
    let hidden_color = opts.hidden_color.unwrap_or_else(|| {
        let c = style.color;
        (c.truncate() + (Vec3::ONE - c.truncate()) * 0.6).extend(c.w)
    });
    let mut visible: Vec<(Polyline, Vec<f32>)> = Vec::new();
    let mut hidden: Vec<Polyline> = Vec::new();
    for i in 0..pieces.pieces.len() {
        let p = pieces.pieces[i];
        if p.qi > 0 && opts.hidden == HiddenLines::None {
            continue;
        }
        for (line, widths) in piece_runs(pieces, i, project) {
            if p.qi > 0 {
                hidden.push(line);
            } else {
                visible.push((line, widths));
            }
        }
    }
    let mut strokes = Vec::new();
    let dashed = |line: Polyline| SvgStroke {
        shape: SvgShape::Line {
            points: line.points,
            closed: line.closed,
            width: opts.hidden_width_px,
        },
        color: hidden_color,
        dash: Some(opts.hidden_dash),
        class: Some("hidden".to_owned()),
    };
    result.hidden_pieces = hidden.len();
    result.visible_pieces = visible.len();
    match opts.mode {
        LineMode::Plotter => {
            let (hidden, _) = plot_order(hidden, opts.plotter_merge_px);
            strokes.extend(hidden.into_iter().map(dashed));
            let (lines, stats) = plot_order(
                visible.into_iter().map(|(l, _)| l).collect(),
                opts.plotter_merge_px,
            );
            result.plotter = Some(stats);
            strokes.extend(lines.into_iter().map(|l| SvgStroke {
                shape: SvgShape::Line {
                    points: l.points,
                    closed: l.closed,
                    width: opts.pen_width_px,
                },
                color: style.color,
                dash: None,
                class: Some("visible".to_owned()),
            }));
        }
        LineMode::Strokes => {
            strokes.extend(hidden.into_iter().map(dashed));
            let mut rings = Vec::new();
            for (line, widths) in visible {
                let shape = if style.constant {
                    SvgShape::Line {
                        points: line.points,
                        closed: line.closed,
                        width: style.width_max,
                    }
                } else {
                    stroke_outline(&line.points, &widths, line.closed, style, &mut rings);
                    SvgShape::Outline(std::mem::take(&mut rings))
                };
                strokes.push(SvgStroke {
                    shape,
                    color: style.color,
                    dash: None,
                    class: Some("visible".to_owned()),
                });
            }
        }
    }
    let doc = SvgDocument {
        width: opts.width,
        height: opts.height,
        title: opts.title.map(str::to_owned),
        background: opts.background,
        raster_png: opts.raster_png.map(<[u8]>::to_vec),
        fills,
        strokes,
        groups: Vec::new(),
    };
    (doc, result)
}
