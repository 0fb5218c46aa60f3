//! SVG output: a small document model and writer ([`SvgDocument`], [`write_svg`]), plotter
//! path ordering ([`plot_order`]), and the one-call entry point [`render_svg`] (exact hidden-line
//! removal, optional toon bands, strokes as filled outlines or centre lines).
//!
//! - `document.rs`: the document model and the writer;
//! - `plotter.rs`: merging and ordering centre lines for a pen plotter;
//! - `render.rs`: [`render_svg`] and [`build_document`], from strokes and a camera to a
//!   document (hidden-line removal, bands, stroke outlines);
//! - `sets.rs`: [`render_svg_sets`], line sets as one Inkscape layer (`<g>` with `id` and
//!   `inkscape:label`) each.
//!
//! # Output
//!
//! A standalone SVG 1.1 file: `<?xml ...?>`, `xmlns="http://www.w3.org/2000/svg"`, `viewBox="0 0
//! W H"` in pixels (y down, as the raster output). Layers, bottom to top: background rect,
//! embedded raster (`<image href="data:image/png;base64,...">`), band polygons, hidden lines,
//! visible lines; with line sets, one group per set inside the lines group, in drawing order. Coordinates are written with at most [`DECIMALS`] decimals; non-finite points
//! are never written (they are dropped), text is XML-escaped. Colours are linear RGBA, written
//! as sRGB hex with a separate opacity when alpha is below 1.

mod document;
mod plotter;
mod render;
mod sets;

pub use document::{
    DECIMALS, SvgDocument, SvgFill, SvgGroup, SvgShape, SvgStroke, svg_id, write_svg,
};
pub use plotter::{PlotterStats, Polyline, pen_up_travel, plot_order};
pub use render::{
    BandLayer, HiddenLines, LineMode, SvgError, SvgOptions, SvgRender, build_document, render_svg,
};
pub use sets::render_svg_sets;
