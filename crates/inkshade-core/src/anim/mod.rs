//! Moving models: glTF animation clips, skins and morph targets, evaluated at a time.
//!
//! One stage per file, in the order a frame runs them:
//! - [`clip`]: clips, channels and samplers, checked when built;
//! - [`sample`]: a sampler's value at a time (`STEP`, `LINEAR`, `CUBICSPLINE`);
//! - [`pose`]: every node's transforms and weights at a time, composed down the hierarchy;
//! - [`morph`] and [`skin`]: morph deltas and linear-blend skinning of one vertex;
//! - [`vertices`]: every vertex of the model at a pose, in parallel;
//! - [`deform`]: those vertices written into a prepared mesh and its topology: positions,
//!   normals, face normals and welded positions, and a new [`Topology::generation`] so that
//!   every cache keyed by it (line extraction, linework) rebuilds.
//!
//! # Why the topology is built once
//!
//! Welding, adjacency, orientation and crease splitting come from the rest pose (the mesh as
//! the loader places it). Deformation moves vertices but never changes which triangles share
//! an edge, so the topology's connectivity stays valid for every frame; only what depends on
//! positions is recomputed: face planes, vertex normals and welded positions, each a parallel
//! pass over faces or vertices. Silhouettes and every other view-dependent line are then
//! extracted from the deformed geometry as from any mesh.
//!
//! [`Topology::generation`]: crate::topology::Topology::generation

pub mod clip;
pub mod deform;
pub mod morph;
pub mod pose;
pub mod sample;
pub mod skin;
pub mod vertices;

use std::sync::Arc;

use glam::Vec3;

pub use clip::{Channel, Clip, Interpolation, Property, Sampler, SamplerError};
pub use deform::Deformer;
pub use morph::MorphTarget;
pub use pose::{Node, Nodes, Pose, Transform};
pub use skin::{Skin, SkinWeights, WeightError};

/// One primitive placement of the loaded mesh: the vertices
/// `first_vertex..first_vertex + positions.len()` of [`crate::io::Loaded::mesh`], in the bind
/// space of its node or skin.
#[derive(Clone, Debug, PartialEq)]
pub struct Part {
    /// The node that places it.
    pub node: usize,
    /// The glTF mesh index.
    pub mesh: usize,
    /// The first of its vertices in the loaded mesh.
    pub first_vertex: usize,
    /// Bind-space positions.
    pub positions: Arc<Vec<Vec3>>,
    /// Bind-space normals, when the file has them.
    pub normals: Option<Arc<Vec<Vec3>>>,
    /// The skin index and the vertices' joints and weights, for a skinned part.
    pub skin: Option<(usize, Arc<SkinWeights>)>,
    /// Morph targets (empty for none).
    pub targets: Arc<Vec<MorphTarget>>,
}

/// A loaded model's animation data: its node hierarchy, clips, skins, and how its vertices
/// follow them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Rig {
    /// The node hierarchy.
    pub nodes: Nodes,
    /// The animations.
    pub clips: Vec<Clip>,
    /// The skins.
    pub skins: Vec<Skin>,
    /// The placed primitives.
    pub parts: Vec<Part>,
    /// Vertices of the loaded mesh.
    pub vertex_count: usize,
    /// Morph targets per glTF mesh (0 for a mesh without targets).
    pub mesh_targets: Vec<usize>,
}

impl Rig {
    /// Whether anything can move: a clip, or a skin or morph target (which a pose can set).
    pub fn is_animated(&self) -> bool {
        !self.clips.is_empty()
    }

    /// The clip named `sel`, or numbered `sel` (from 0).
    ///
    /// # Errors
    /// A message listing the clips when none matches, or saying there are none.
    pub fn find_clip(&self, sel: &str) -> Result<usize, String> {
        if self.clips.is_empty() {
            return Err("the model has no animations".to_owned());
        }
        if let Some(i) = self.clips.iter().position(|c| c.name == sel) {
            return Ok(i);
        }
        if let Ok(i) = sel.trim().parse::<usize>()
            && i < self.clips.len()
        {
            return Ok(i);
        }
        let names: Vec<String> = self
            .clips
            .iter()
            .enumerate()
            .map(|(i, c)| format!("{i}: {}", crate::io::display_name(&c.name)))
            .collect();
        Err(format!(
            "no animation '{}'; the model has {} (give a name or an index): {}",
            crate::io::display_name(sel),
            self.clips.len(),
            names.join(", ")
        ))
    }

    /// The pose at time `t` of clip `clip` (`None`: the rest pose).
    pub fn pose(&self, clip: Option<usize>, t: f32) -> Pose {
        Pose::at(&self.nodes, clip.and_then(|c| self.clips.get(c)), t)
    }

    /// Total morph targets over the placed primitives' meshes (each mesh counted once).
    pub fn morph_target_count(&self) -> usize {
        self.mesh_targets.iter().sum()
    }
}
