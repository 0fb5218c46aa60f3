//! CPU core of inkshade: meshes and their loaders, topology, toon illumination, lines, strokes
//! and SVG. Nothing here depends on a GPU.
#![warn(missing_docs)]

pub mod bands;
pub mod bvh;
pub mod camera;
pub mod color;
pub mod illum;
pub mod io;
pub mod lines;
pub mod linework;
pub mod mesh;
mod par;
pub mod params;
pub mod procedural;
pub mod rescale;
#[doc(hidden)]
pub mod spatial_sort;
pub mod stability;
pub mod stroke;
pub mod style;
pub mod svg;
pub mod topology;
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
