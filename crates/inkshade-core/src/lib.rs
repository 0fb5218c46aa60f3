//! CPU core of inkshade: meshes and their loaders, topology, toon illumination, lines, strokes
//! and SVG. Nothing here depends on a GPU.
#![warn(missing_docs)]

pub mod io;
pub mod mesh;
pub mod topology;

pub use io::{Format, LoadError, Loaded, Location, load, load_bytes};
pub use mesh::{Aabb, Material, Mesh, Texture};
pub use topology::{MeshError, PrepareOptions, PrepareReport, Prepared, Topology, prepare};
