//! Telling a CAD part from a smooth or scanned surface by its dihedral angles, to decide
//! whether creases are drawn by default.
//!
//! A CAD part is tessellated from a few analytic faces: its planes are split into coplanar
//! triangles (dihedral angle 0 across the split) and its features meet at sharp edges, each
//! made of few triangles. A scan or a subdivided character has neither: its edges bend a
//! little everywhere, and almost none is sharp. So, over the manifold edges (two faces):
//!
//! - `sharp`: the share of edges whose dihedral angle is at least the crease angle;
//! - `flat`: the share of edges whose two faces are coplanar (within 1°).
//!
//! The model is **CAD-like** when `sharp >= 2%` and `flat >= 20%`, or `sharp >= 10%` (a
//! low-poly part, such as a box, whose flat faces are single quads). On such a model the
//! creases are features; on the others, sharp edges are scanning noise or a few folds that the
//! silhouette already shows, and creases stay off unless asked for.

use crate::topology::Topology;

/// The least share of sharp edges of a CAD-like model (with enough flat edges).
pub const MIN_SHARP_SHARE: f32 = 0.02;
/// The least share of flat (coplanar) edges of a CAD-like model.
pub const MIN_FLAT_SHARE: f32 = 0.2;
/// A share of sharp edges that alone makes a model CAD-like.
pub const SHARP_ONLY_SHARE: f32 = 0.1;

/// The measures of the rule in the module docs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShapeKind {
    /// Share of manifold edges at least as sharp as the crease angle.
    pub sharp_share: f32,
    /// Share of manifold edges between coplanar faces (within 1°).
    pub flat_share: f32,
    /// The verdict.
    pub cad_like: bool,
}

impl ShapeKind {
    /// Measures `topo` with creases from `crease_angle_deg` (clamped to `(0, 180)`).
    pub fn measure(topo: &Topology, crease_angle_deg: f32) -> ShapeKind {
        let angle = if crease_angle_deg.is_finite() {
            crease_angle_deg.clamp(0.01, 179.99)
        } else {
            60.0
        };
        let cos_crease = angle.to_radians().cos();
        let cos_flat = 1f32.to_radians().cos();
        let (mut edges, mut sharp, mut flat) = (0usize, 0usize, 0usize);
        for e in 0..topo.edges.len() {
            let (Some(&a), Some(&b)) =
                (topo.edge_face_start.get(e), topo.edge_face_start.get(e + 1))
            else {
                continue;
            };
            if b.saturating_sub(a) != 2 {
                continue;
            }
            let (Some(&f0), Some(&f1)) = (
                topo.edge_faces.get(a as usize),
                topo.edge_faces.get(a as usize + 1),
            ) else {
                continue;
            };
            let (Some(n0), Some(n1)) = (
                topo.face_normals.get(f0 as usize),
                topo.face_normals.get(f1 as usize),
            ) else {
                continue;
            };
            if n0.length_squared() == 0.0 || n1.length_squared() == 0.0 {
                continue;
            }
            let c = n0.dot(*n1);
            edges += 1;
            if c <= cos_crease {
                sharp += 1;
            } else if c >= cos_flat {
                flat += 1;
            }
        }
        if edges == 0 {
            return ShapeKind::default();
        }
        let sharp_share = sharp as f32 / edges as f32;
        let flat_share = flat as f32 / edges as f32;
        ShapeKind {
            sharp_share,
            flat_share,
            cad_like: (sharp_share >= MIN_SHARP_SHARE && flat_share >= MIN_FLAT_SHARE)
                || sharp_share >= SHARP_ONLY_SHARE,
        }
    }

    /// One line for logs: the shares and the verdict.
    pub fn describe(&self) -> String {
        format!(
            "{:.1}% of edges sharp, {:.1}% flat: {}",
            self.sharp_share * 100.0,
            self.flat_share * 100.0,
            if self.cad_like {
                "CAD-like, creases on"
            } else {
                "smooth, creases off"
            }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::procedural;
    use crate::topology::{PrepareOptions, prepare};

    fn kind(mesh: crate::mesh::Mesh) -> ShapeKind {
        let p = prepare(mesh, &PrepareOptions::default()).unwrap();
        ShapeKind::measure(&p.topology, 60.0)
    }

    #[test]
    fn a_box_is_cad_like_and_round_shapes_are_not() {
        let cube = kind(procedural::cube());
        // 12 sharp edges and 6 face diagonals.
        assert!((cube.sharp_share - 12.0 / 18.0).abs() < 1e-6, "{cube:?}");
        assert!((cube.flat_share - 6.0 / 18.0).abs() < 1e-6, "{cube:?}");
        assert!(cube.cad_like);
        for smooth in [
            procedural::uv_sphere(24, 48),
            procedural::torus(1.0, 0.3, 48, 24),
            procedural::blob(24),
        ] {
            let k = kind(smooth);
            assert!(!k.cad_like, "{k:?}");
        }
    }
}
