//! The CPU half of inkshade, a cartoon renderer: meshes and their loaders, welded topology,
//! the toon illumination model of Al-Rousan et al., object-space silhouettes and the other
//! lines, stroke stylization, and SVG output with exact hidden-line removal. Nothing here needs
//! a GPU; `inkshade-gpu` rasterizes the same model and strokes.
//!
//! # From a model to a line drawing
//!
//! ```
//! use inkshade_core::bvh::Bvh;
//! use inkshade_core::io::{ModelSpec, load_spec};
//! use inkshade_core::lines::{Chainer, LineExtractor, LineOptions, StrokeSet};
//! use inkshade_core::linework::{stroke_style, viewpoint};
//! use inkshade_core::style::LineStyle;
//! use inkshade_core::svg::{SvgOptions, render_svg};
//! use inkshade_core::{Camera, CameraParams, LoadOptions, PrepareOptions, prepare};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! // Load: a file path (OBJ, PLY, STL, glTF) or a built-in model.
//! let loaded = load_spec(&ModelSpec::new("torus:24"), &LoadOptions::default())?;
//! // Topology: weld, drop degenerate faces, orient, normals.
//! let prepared = prepare(loaded.mesh, &PrepareOptions::default())?;
//! let (mesh, topo) = (&prepared.mesh, &prepared.topology);
//! assert!(prepared.report.is_closed());
//!
//! // A camera framing the model, and the lines this view sees: silhouettes by
//! // (N1·E)(N2·E) <= 0 (the paper's Eq. 6), creases and boundaries.
//! let camera = Camera::frame(mesh.bounds().unwrap(), &CameraParams::default(), 400, 300);
//! let mut extractor = LineExtractor::new();
//! let lines = extractor.extract(mesh, topo, &viewpoint(&camera), &LineOptions::default())?;
//! assert!(!lines.is_empty());
//!
//! // Chain the line edges into strokes (long polylines, loops closed).
//! let mut strokes = StrokeSet::default();
//! Chainer::new().chain(lines, topo, &mut strokes)?;
//! assert!(!strokes.strokes.is_empty());
//!
//! // SVG with exact hidden-line removal: ray casts against a BVH of the mesh.
//! let bvh = Bvh::build(mesh);
//! let mut opts = SvgOptions::default();
//! (opts.width, opts.height) = (400, 300);
//! opts.style = stroke_style(&LineStyle::default());
//! let svg = render_svg(mesh, topo, &bvh, &strokes, &camera, &opts, &[])?;
//! assert!(svg.svg.starts_with("<?xml") && svg.visible_pieces > 0);
//! # Ok(())
//! # }
//! ```
//!
//! [`linework::Linework`] does the per-frame steps in one call (extraction, chaining, widths
//! from the light, projection and tessellation into screen-space triangles for a rasterizer),
//! as the command-line tool and the viewer use it.
//!
//! # Features
//!
//! - `io` (default): glTF, PNG and JPEG textures, PNG writing.
//! - `style` (default): TOML styles and presets, serde on the option structs.
//! - `parallel` (default): rayon; without it the same code runs on one thread with the same
//!   results.
#![warn(missing_docs)]

pub mod anim;
pub mod bands;
pub mod bvh;
pub mod camera;
pub mod color;
pub mod curvature;
pub mod dash;
pub mod framing;
pub mod highlight_size;
pub mod illum;
pub mod io;
pub mod line_sets;
pub mod lines;
pub mod linework;
pub mod mesh;
pub mod normal_smoothing;
mod par;
pub mod params;
pub mod procedural;
pub mod rescale;
pub mod shape_kind;
#[doc(hidden)]
pub mod spatial_sort;
pub mod stability;
pub mod stroke;
pub mod style;
pub mod svg;
pub mod topology;
pub mod up_axis;
pub mod visibility;

pub use camera::{Camera, CameraParams};
pub use illum::{ShadingParams, paper_preset, shade};
pub use io::{
    Format, LoadError, LoadOptions, Loaded, Location, load, load_bytes, load_bytes_with, load_with,
};
pub use mesh::{Aabb, Material, Mesh, Texture};
pub use params::ParamError;
pub use procedural::Builtin;
pub use topology::{MeshError, PrepareOptions, PrepareReport, Prepared, Topology, prepare};
