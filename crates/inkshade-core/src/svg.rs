//! SVG output: a small document model and writer ([`SvgDocument`], [`write_svg`]), plotter
//! path ordering ([`plot_order`]), and the one-call entry point [`render_svg`] (exact hidden-line
//! removal, optional toon bands, strokes as filled outlines or centre lines).
//!
//! # Output
//!
//! A standalone SVG 1.1 file: `<?xml ...?>`, `xmlns="http://www.w3.org/2000/svg"`, `viewBox="0 0
//! W H"` in pixels (y down, as the raster output). Layers, bottom to top: background rect,
//! embedded raster (`<image href="data:image/png;base64,...">`), band polygons, hidden lines,
//! visible lines. Coordinates are written with at most [`DECIMALS`] decimals; non-finite points
//! are never written (they are dropped), text is XML-escaped. Colours are linear RGBA, written
//! as sRGB hex with a separate opacity when alpha is below 1.

use std::collections::HashMap;
use std::fmt::{self, Write};

use base64::Engine;
use glam::{Vec2, Vec3, Vec4};

use crate::bands::{BandError, BandOptions, BandSpec, band_polygons};
use crate::bvh::Bvh;
use crate::color::linear_to_srgb;
use crate::lines::{StrokeSet, Viewpoint};
use crate::mesh::Mesh;
use crate::stroke::{StrokeStyle, stroke_outline};
use crate::topology::Topology;
use crate::visibility::{Pieces, Visibility, VisibilityError, VisibilityOptions};

/// Decimals written for coordinates and widths (1/100 px).
pub const DECIMALS: usize = 2;

/// A filled region: closed rings (the last point joins the first), filled with
/// `fill-rule="nonzero"`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SvgFill {
    /// Rings in pixels; rings with fewer than 3 finite points are skipped.
    pub rings: Vec<Vec<Vec2>>,
    /// Linear RGBA fill colour.
    pub color: Vec4,
    /// Optional `class` attribute (escaped).
    pub class: Option<String>,
}

/// The geometry of one stroke path.
#[derive(Clone, Debug, PartialEq)]
pub enum SvgShape {
    /// A variable-width stroke's filled outline rings ([`stroke_outline`]), `fill-rule="nonzero"`.
    Outline(Vec<Vec<Vec2>>),
    /// A constant-width centre line, stroked with round caps and joins.
    Line {
        /// Points in pixels.
        points: Vec<Vec2>,
        /// Whether the last point joins the first.
        closed: bool,
        /// Line width in pixels.
        width: f32,
    },
}

/// One stroke path.
#[derive(Clone, Debug, PartialEq)]
pub struct SvgStroke {
    /// Its geometry.
    pub shape: SvgShape,
    /// Linear RGBA colour.
    pub color: Vec4,
    /// Dash pattern `[on, off]` in pixels (`stroke-dasharray`; lines only), or none.
    pub dash: Option<[f32; 2]>,
    /// Optional `class` attribute (escaped).
    pub class: Option<String>,
}

/// An SVG document (see the module docs for the layer order).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SvgDocument {
    /// Width in pixels (the viewBox is `0 0 width height`).
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Optional `<title>` (escaped).
    pub title: Option<String>,
    /// Optional background colour (linear RGBA) filling the whole canvas.
    pub background: Option<Vec4>,
    /// Optional PNG image embedded under the lines, stretched to the canvas.
    pub raster_png: Option<Vec<u8>>,
    /// Filled regions (toon bands), drawn first.
    pub fills: Vec<SvgFill>,
    /// Stroke paths, drawn in order after the fills.
    pub strokes: Vec<SvgStroke>,
}

/// Writes `doc` as SVG text to `out`.
///
/// # Errors
/// Only those of `out` (never for a `String`).
pub fn write_svg(out: &mut impl Write, doc: &SvgDocument) -> fmt::Result {
    let (w, h) = (doc.width, doc.height);
    writeln!(
        out,
        r#"<?xml version="1.0" encoding="UTF-8" standalone="no"?>"#
    )?;
    writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" version="1.1" width="{w}" height="{h}" viewBox="0 0 {w} {h}">"#
    )?;
    if let Some(t) = &doc.title {
        writeln!(out, "<title>{}</title>", Escaped(t))?;
    }
    if let Some(bg) = doc.background {
        writeln!(
            out,
            r#"<rect x="0" y="0" width="{w}" height="{h}"{}/>"#,
            Paint("fill", bg)
        )?;
    }
    if let Some(png) = &doc.raster_png {
        let b64 = base64::engine::general_purpose::STANDARD.encode(png);
        writeln!(
            out,
            r#"<image x="0" y="0" width="{w}" height="{h}" preserveAspectRatio="none" href="data:image/png;base64,{b64}" xlink:href="data:image/png;base64,{b64}"/>"#
        )?;
    }
    if !doc.fills.is_empty() {
        writeln!(out, r#"<g id="bands" stroke="none">"#)?;
        for f in &doc.fills {
            let mut d = String::new();
            for r in &f.rings {
                ring_path(&mut d, r);
            }
            if d.is_empty() {
                continue;
            }
            writeln!(
                out,
                r#"<path{} d="{d}"{} fill-rule="nonzero"/>"#,
                Class(&f.class),
                Paint("fill", f.color)
            )?;
        }
        writeln!(out, "</g>")?;
    }
    if !doc.strokes.is_empty() {
        writeln!(out, r#"<g id="lines">"#)?;
        for s in &doc.strokes {
            let mut d = String::new();
            match &s.shape {
                SvgShape::Outline(rings) => {
                    for r in rings {
                        ring_path(&mut d, r);
                    }
                    if d.is_empty() {
                        continue;
                    }
                    writeln!(
                        out,
                        r#"<path{} d="{d}"{} fill-rule="nonzero" stroke="none"/>"#,
                        Class(&s.class),
                        Paint("fill", s.color)
                    )?;
                }
                SvgShape::Line {
                    points,
                    closed,
                    width,
                } => {
                    line_path(&mut d, points, *closed);
                    if d.is_empty() {
                        continue;
                    }
                    let width = if width.is_finite() {
                        width.max(0.0)
                    } else {
                        1.0
                    };
                    write!(
                        out,
                        r#"<path{} d="{d}" fill="none"{} stroke-width="{}" stroke-linecap="round" stroke-linejoin="round""#,
                        Class(&s.class),
                        Paint("stroke", s.color),
                        Num(width)
                    )?;
                    if let Some([on, off]) = s.dash
                        && on.is_finite()
                        && off.is_finite()
                        && on > 0.0
                        && off >= 0.0
                    {
                        write!(out, r#" stroke-dasharray="{} {}""#, Num(on), Num(off))?;
                    }
                    writeln!(out, "/>")?;
                }
            }
        }
        writeln!(out, "</g>")?;
    }
    writeln!(out, "</svg>")
}

/// Appends `M x y L x y ... Z` for a closed ring (skipped when under 3 finite points).
fn ring_path(d: &mut String, ring: &[Vec2]) {
    if ring.iter().filter(|p| p.is_finite()).count() < 3 {
        return;
    }
    line_path(d, ring, true);
}

/// Appends `M x y L x y ...` (and `Z` when closed) for the finite points (nothing when none).
fn line_path(d: &mut String, points: &[Vec2], closed: bool) {
    let mut count = 0;
    for p in points.iter().filter(|p| p.is_finite()) {
        let cmd = match count {
            0 if d.is_empty() => "M",
            0 => " M",
            1 => " L",
            _ => " ",
        };
        // `write!` to a String cannot fail.
        let _ = write!(d, "{cmd}{} {}", Num(p.x), Num(p.y));
        count += 1;
    }
    if count == 1 {
        // A lone point: a zero-length segment so round caps draw a dot.
        if let Some(p) = points.iter().find(|p| p.is_finite()) {
            let _ = write!(d, " L{} {}", Num(p.x), Num(p.y));
        }
    } else if closed && count > 2 {
        d.push_str(" Z");
    }
}

/// A number with at most [`DECIMALS`] decimals, trailing zeros trimmed, `0` for `-0` and for
/// non-finite values (which writers filter out before).
struct Num(f32);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const SCALE: f64 = 100.0; // 10^DECIMALS
        let v = if self.0.is_finite() {
            f64::from(self.0)
        } else {
            0.0
        };
        if v.abs() >= 1e15 {
            // Beyond any canvas; no decimals (and i64 fixed point could overflow).
            return write!(f, "{v:.0}");
        }
        // Fixed point, without allocating.
        let n = (v * SCALE).round() as i64;
        if n == 0 {
            return f.write_str("0");
        }
        let a = n.unsigned_abs();
        let (ip, fp) = (a / 100, a % 100);
        if n < 0 {
            f.write_str("-")?;
        }
        write!(f, "{ip}")?;
        match fp {
            0 => Ok(()),
            fp if fp % 10 == 0 => write!(f, ".{}", fp / 10),
            fp => write!(f, ".{fp:02}"),
        }
    }
}

/// XML-escaped text.
struct Escaped<'a>(&'a str);

impl fmt::Display for Escaped<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for c in self.0.chars() {
            match c {
                '&' => f.write_str("&amp;")?,
                '<' => f.write_str("&lt;")?,
                '>' => f.write_str("&gt;")?,
                '"' => f.write_str("&quot;")?,
                '\'' => f.write_str("&apos;")?,
                // Characters XML 1.0 forbids are dropped.
                c if (c as u32) < 0x20 && !matches!(c, '\t' | '\n' | '\r') => {}
                c => f.write_char(c)?,
            }
        }
        Ok(())
    }
}

/// ` class="..."` or nothing.
struct Class<'a>(&'a Option<String>);

impl fmt::Display for Class<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(c) => write!(f, r#" class="{}""#, Escaped(c)),
            None => Ok(()),
        }
    }
}

/// ` fill="#rrggbb"` (or `stroke`), plus ` fill-opacity="a"` when alpha < 1.
struct Paint(&'static str, Vec4);

impl fmt::Display for Paint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = self.1;
        let byte = |x: f32| -> u8 {
            let x = if x.is_finite() {
                x.clamp(0.0, 1.0)
            } else {
                0.0
            };
            (linear_to_srgb(x) * 255.0).round().clamp(0.0, 255.0) as u8
        };
        write!(
            f,
            r##" {}="#{:02x}{:02x}{:02x}""##,
            self.0,
            byte(c.x),
            byte(c.y),
            byte(c.z)
        )?;
        let a = if c.w.is_finite() {
            c.w.clamp(0.0, 1.0)
        } else {
            1.0
        };
        if a < 1.0 {
            write!(f, r#" {}-opacity="{}""#, self.0, Num(a))?;
        }
        Ok(())
    }
}

/// An open or closed polyline for [`plot_order`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Polyline {
    /// Points in pixels.
    pub points: Vec<Vec2>,
    /// Whether the last point joins the first.
    pub closed: bool,
}

impl Polyline {
    fn first(&self) -> Option<Vec2> {
        self.points.first().copied()
    }
    fn last(&self) -> Option<Vec2> {
        if self.closed {
            self.first()
        } else {
            self.points.last().copied()
        }
    }
}

/// Pen-up travel of a plot, from [`plot_order`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlotterStats {
    /// Paths given.
    pub paths_in: usize,
    /// Paths after merging.
    pub paths_out: usize,
    /// Pen-up travel in pixels drawing the input in its order and direction: the sum of the
    /// distances from each path's end to the next one's start.
    pub travel_before_px: f64,
    /// The same for the output.
    pub travel_after_px: f64,
}

/// Pen-up travel in pixels between consecutive paths (from each end to the next start).
pub fn pen_up_travel(paths: &[Polyline]) -> f64 {
    let mut total = 0.0f64;
    let mut prev: Option<Vec2> = None;
    for p in paths {
        if let (Some(e), Some(s)) = (prev, p.first()) {
            total += f64::from(e.distance(s));
        }
        if let Some(e) = p.last() {
            prev = Some(e);
        }
    }
    total
}

/// Orders paths for a pen plotter: merges open paths whose ends lie within `merge_px` of each
/// other (end to start, reversing one when needed), then orders them greedily, each time going
/// to the nearest start or end of a path not drawn yet (drawing it reversed when its end is
/// nearer), starting from the first path's start. When that gives more travel than the input
/// order (the heuristic can lose on an input that is already well ordered), the input is
/// returned unchanged, so the travel never grows. Returns the paths and the travel before and
/// after.
///
/// Non-finite points and empty paths are dropped. Runs in `O(n log n)`-ish time with a uniform
/// grid over path ends.
pub fn plot_order(paths: Vec<Polyline>, merge_px: f32) -> (Vec<Polyline>, PlotterStats) {
    let mut stats = PlotterStats {
        paths_in: paths.len(),
        travel_before_px: pen_up_travel(&paths),
        ..PlotterStats::default()
    };
    let paths: Vec<Polyline> = paths
        .into_iter()
        .map(|mut p| {
            p.points.retain(|q| q.is_finite());
            p
        })
        .filter(|p| !p.points.is_empty())
        .collect();
    let merge_px = if merge_px.is_finite() {
        merge_px.max(0.0)
    } else {
        0.0
    };
    let input_travel = pen_up_travel(&paths);
    let merged = merge_paths(paths.clone(), merge_px);
    let ordered = greedy_order(merged);
    let greedy_travel = pen_up_travel(&ordered);
    // Greedy is a heuristic: on an input already in a good order it can be worse; never return
    // more travel than the input's.
    let (ordered, travel) = if greedy_travel <= input_travel {
        (ordered, greedy_travel)
    } else {
        (paths, input_travel)
    };
    stats.paths_out = ordered.len();
    stats.travel_after_px = travel;
    (ordered, stats)
}

/// A uniform grid over path end points (`id = path * 2 + (0 start, 1 end)`), with lazy removal.
struct EndGrid {
    origin: Vec2,
    cell: f32,
    dims: (i64, i64),
    cells: HashMap<(i64, i64), Vec<u32>>,
}

impl EndGrid {
    fn new(paths: &[Polyline], cell: Option<f32>) -> EndGrid {
        let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
        for p in paths {
            for q in [p.first(), p.last()].into_iter().flatten() {
                lo = lo.min(q);
                hi = hi.max(q);
            }
        }
        if !lo.is_finite() {
            lo = Vec2::ZERO;
            hi = Vec2::ONE;
        }
        let ext = (hi - lo).max(Vec2::splat(1e-3));
        let cell = cell
            .filter(|c| *c > 0.0)
            .unwrap_or_else(|| (ext.x * ext.y / (paths.len().max(1) as f32)).sqrt())
            .max(ext.max_element() / 4096.0)
            .max(1e-3);
        let dims = ((ext.x / cell) as i64 + 1, (ext.y / cell) as i64 + 1);
        let mut g = EndGrid {
            origin: lo,
            cell,
            dims,
            cells: HashMap::new(),
        };
        for (i, p) in paths.iter().enumerate() {
            if let Some(s) = p.first() {
                g.insert(s, (i * 2) as u32);
            }
            if !p.closed
                && let Some(e) = p.last()
            {
                g.insert(e, (i * 2 + 1) as u32);
            }
        }
        g
    }
    fn key(&self, p: Vec2) -> (i64, i64) {
        let k = ((p - self.origin) / self.cell).floor();
        (k.x as i64, k.y as i64)
    }
    fn insert(&mut self, p: Vec2, id: u32) {
        let k = self.key(p);
        self.cells.entry(k).or_default().push(id);
    }
    /// The nearest live end to `p` (within `max_dist` when given), by squared distance.
    fn nearest(
        &mut self,
        p: Vec2,
        paths: &[Polyline],
        used: &[bool],
        max_dist: Option<f32>,
    ) -> Option<u32> {
        let (cx, cy) = self.key(p);
        let end_of = |id: u32| {
            let path = &paths[(id / 2) as usize];
            if id.is_multiple_of(2) {
                path.first()
            } else {
                path.last()
            }
        };
        let mut best: Option<(f32, u32)> = None;
        let max_r = match max_dist {
            Some(d) => (d / self.cell).ceil() as i64 + 1,
            None => self.dims.0.max(self.dims.1) + cx.abs().max(cy.abs()) + 1,
        };
        for r in 0..=max_r {
            for dx in -r..=r {
                for dy in -r..=r {
                    if dx.abs() != r && dy.abs() != r {
                        continue;
                    }
                    let Some(ids) = self.cells.get_mut(&(cx + dx, cy + dy)) else {
                        continue;
                    };
                    ids.retain(|&id| !used[(id / 2) as usize]);
                    for &id in ids.iter() {
                        if let Some(q) = end_of(id) {
                            let d = q.distance_squared(p);
                            if best.is_none_or(|(bd, bid)| d < bd || (d == bd && id < bid)) {
                                best = Some((d, id));
                            }
                        }
                    }
                }
            }
            // Ends in ring r+1 or beyond are at least r * cell away.
            if let Some((bd, _)) = best {
                let reach = r as f32 * self.cell;
                if bd <= reach * reach {
                    break;
                }
            }
        }
        match (best, max_dist) {
            (Some((d, id)), Some(m)) if d <= m * m => Some(id),
            (Some((_, id)), None) => Some(id),
            _ => None,
        }
    }
}

/// Joins open paths whose ends coincide (within `tol`).
fn merge_paths(paths: Vec<Polyline>, tol: f32) -> Vec<Polyline> {
    let mut grid = EndGrid::new(&paths, Some(tol.max(1e-3) * 4.0));
    let mut used = vec![false; paths.len()];
    let mut out = Vec::with_capacity(paths.len());
    for i in 0..paths.len() {
        if used[i] {
            continue;
        }
        used[i] = true;
        let mut chain = paths[i].clone();
        if !chain.closed {
            // Extend at the end, then (reversed) at the other end.
            for _ in 0..2 {
                while let Some(end) = chain.last() {
                    let Some(id) = grid.nearest(end, &paths, &used, Some(tol)) else {
                        break;
                    };
                    let j = (id / 2) as usize;
                    used[j] = true;
                    let pts = &paths[j].points;
                    if id.is_multiple_of(2) {
                        chain.points.extend_from_slice(&pts[1..]);
                    } else {
                        chain.points.extend(pts.iter().rev().skip(1));
                    }
                }
                chain.points.reverse();
            }
            if chain.points.len() > 3
                && let (Some(a), Some(b)) = (chain.points.first(), chain.points.last())
                && a.distance(*b) <= tol
            {
                chain.points.pop();
                chain.closed = true;
            }
        }
        out.push(chain);
    }
    out
}

/// Greedy nearest-neighbour ordering (see [`plot_order`]).
fn greedy_order(mut paths: Vec<Polyline>) -> Vec<Polyline> {
    let mut grid = EndGrid::new(&paths, None);
    let mut used = vec![false; paths.len()];
    let mut order = Vec::with_capacity(paths.len());
    let mut pen = paths
        .first()
        .and_then(Polyline::first)
        .unwrap_or(Vec2::ZERO);
    while order.len() < paths.len() {
        let Some(id) = grid.nearest(pen, &paths, &used, None) else {
            break;
        };
        let j = (id / 2) as usize;
        used[j] = true;
        if id % 2 == 1 {
            paths[j].points.reverse();
        }
        pen = paths[j].last().unwrap_or(pen);
        order.push(j);
    }
    // Anything the grid missed (cannot happen for finite points) keeps its place at the end.
    for (j, u) in used.iter().enumerate() {
        if !u {
            order.push(j);
        }
    }
    let mut slots: Vec<Option<Polyline>> = paths.into_iter().map(Some).collect();
    order.into_iter().filter_map(|j| slots[j].take()).collect()
}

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
pub struct SvgOptions<'a> {
    /// Canvas width in pixels (must match the projection). Default: `1024`.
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
///   [`Topology::build`]); `strokes`: chained lines of this view ([`crate::lines::Chainer`]).
/// - `project`: world point to `(x px, y px down, depth)` on the `opts.width × opts.height`
///   canvas, `None` behind the camera (e.g. `|p| Some(camera.project(p))` with a depth check).
/// - `view`: the same eye as the projection (perspective eye or orthographic direction).
/// - `widths`: per [`StrokeSet::vertices`] entry, from [`crate::stroke::stroke_widths`] (empty:
///   every point gets the style's width floor).
///
/// Builds a [`Bvh`] of the mesh, splits strokes into pieces of constant quantitative
/// invisibility ([`Visibility::split`]), optionally computes band polygons
/// ([`band_polygons`]), and writes the document ([`build_document`], [`write_svg`]).
///
/// # Errors
/// [`SvgError::Size`] for an empty canvas, [`SvgError::TopologyMismatch`] when `topo` was not
/// built for `mesh`, and the errors of [`Visibility::split`] and [`band_polygons`].
#[allow(clippy::too_many_arguments)]
pub fn render_svg(
    mesh: &Mesh,
    topo: &Topology,
    strokes: &StrokeSet,
    project: impl Fn(Vec3) -> Option<Vec3> + Sync,
    view: &Viewpoint,
    opts: &SvgOptions<'_>,
    widths: &[f32],
) -> Result<SvgRender, SvgError> {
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
    let bvh = Bvh::build(mesh);
    let mut vopts = opts.visibility;
    if opts.hidden == HiddenLines::None {
        vopts.exact_qi = false;
    }
    let mut pieces = Pieces::default();
    Visibility::new().split(
        &bvh,
        topo,
        strokes,
        widths,
        &project,
        view,
        &vopts,
        &mut pieces,
    )?;
    let fills = match &opts.bands {
        Some(layer) => {
            let groups = band_polygons(mesh, &bvh, &layer.spec, &project, view, &layer.options)?;
            let nb = layer.spec.band_count();
            groups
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
                .collect()
        }
        None => Vec::new(),
    };
    let (doc, mut result) = build_document(&pieces, &project, opts, fills);
    let mut svg = String::new();
    // Writing to a String cannot fail.
    let _ = write_svg(&mut svg, &doc);
    result.svg = svg;
    Ok(result)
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
    let mut pts: Vec<Vec2> = Vec::new();
    let mut ws: Vec<f32> = Vec::new();
    for i in 0..pieces.pieces.len() {
        let p = pieces.pieces[i];
        if p.qi > 0 && opts.hidden == HiddenLines::None {
            continue;
        }
        let (p3, w3) = (pieces.piece_points(i), pieces.piece_widths(i));
        // Runs of points that project; a gap splits the piece (and opens a closed one).
        let mut runs: Vec<(Vec<Vec2>, Vec<f32>)> = Vec::new();
        pts.clear();
        ws.clear();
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
                        runs.push((pts.clone(), ws.clone()));
                    }
                    pts.clear();
                    ws.clear();
                }
            }
        }
        if pts.len() >= 2 {
            runs.push((pts.clone(), ws.clone()));
        }
        let closed = p.closed && !gap;
        for (points, widths) in runs {
            let line = Polyline { points, closed };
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
    };
    (doc, result)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers() {
        assert_eq!(Num(1.0).to_string(), "1");
        assert_eq!(Num(1.256).to_string(), "1.26");
        assert_eq!(Num(-0.001).to_string(), "0");
        assert_eq!(Num(f32::NAN).to_string(), "0");
        assert_eq!(Num(12.5).to_string(), "12.5");
        assert_eq!(Num(-3.04).to_string(), "-3.04");
        assert_eq!(Num(0.999).to_string(), "1");
        assert_eq!(Num(f32::MAX).to_string().len(), 39);
    }

    #[test]
    fn escaping_and_paths() {
        assert_eq!(
            Escaped("a<b&\"c'\u{1}").to_string(),
            "a&lt;b&amp;&quot;c&apos;"
        );
        let mut d = String::new();
        line_path(
            &mut d,
            &[Vec2::ZERO, Vec2::new(f32::NAN, 1.0), Vec2::X, Vec2::ONE],
            true,
        );
        assert_eq!(d, "M0 0 L1 0 1 1 Z");
    }
}
