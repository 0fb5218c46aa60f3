//! Skins and linear-blend skinning.
//!
//! A skin lists joint nodes and their inverse bind matrices. At a pose, joint `j` moves the
//! bind-space geometry by `J_j = world(joint_j) * inverse_bind_j`, and a vertex with joints
//! `j_0..j_3` and weights `w_0..w_3` (summing to 1) moves by the blend
//! `M = Σ w_i J_{j_i}`: `p' = M p`, `n' ∝ M n` (glTF's linear-blend skinning; the mesh node's
//! own transform is ignored, as the glTF specification requires).
//!
//! Weights are checked and renormalised once, when the skin data is built
//! ([`SkinWeights::new`]), so evaluation never divides by zero or reads past the joints.

use glam::Mat4;

/// A skin: joints and inverse bind matrices.
#[derive(Clone, Debug, PartialEq)]
pub struct Skin {
    /// The file's name, or `skin N`.
    pub name: String,
    /// The joints' node indices.
    pub joints: Vec<usize>,
    /// One inverse bind matrix per joint.
    pub inverse_bind: Vec<Mat4>,
}

impl Skin {
    /// The joint matrices `world(joint) * inverse_bind` at a pose with node worlds `world`
    /// (a joint index out of range counts as the identity).
    pub fn joint_matrices(&self, world: &[Mat4]) -> Vec<Mat4> {
        self.joints
            .iter()
            .zip(&self.inverse_bind)
            .map(|(&j, ib)| world.get(j).copied().unwrap_or(Mat4::IDENTITY) * *ib)
            .collect()
    }
}

/// Why per-vertex joints or weights were refused (the loader adds which accessor held them).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum WeightError {
    /// Joints and weights have different counts.
    #[error("{joints} joint sets for {weights} weight sets")]
    Count {
        /// Joint sets.
        joints: usize,
        /// Weight sets.
        weights: usize,
    },
    /// A weight is NaN, infinite or negative.
    #[error("vertex {0} has a weight that is NaN, infinite or negative")]
    BadWeight(usize),
    /// A joint with a non-zero weight is beyond the skin's joints.
    #[error("vertex {vertex} names a joint beyond the skin's {joints} joints")]
    JointOutOfRange {
        /// The vertex.
        vertex: usize,
        /// The skin's joint count.
        joints: usize,
    },
}

/// Four joints and four weights per vertex, the weights summing to 1.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SkinWeights {
    pub(crate) joints: Vec<[u16; 4]>,
    pub(crate) weights: Vec<[f32; 4]>,
    /// Vertices whose weights were all zero, bound to the first joint listed.
    pub unweighted: usize,
}

impl SkinWeights {
    /// Joints and weights per vertex, checked against a skin of `joint_count` joints, with
    /// each vertex's weights divided by their sum. A joint beyond the skin is refused unless
    /// its weight is zero (then it is ignored); a vertex whose weights are all zero is bound
    /// fully to its first joint and counted in [`SkinWeights::unweighted`].
    ///
    /// # Errors
    /// [`WeightError`] for unequal counts, a weight that is NaN, infinite or negative, or a
    /// weighted joint beyond the skin.
    pub fn new(
        joints: Vec<[u32; 4]>,
        mut weights: Vec<[f32; 4]>,
        joint_count: usize,
    ) -> Result<Self, WeightError> {
        if joints.len() != weights.len() {
            return Err(WeightError::Count {
                joints: joints.len(),
                weights: weights.len(),
            });
        }
        let mut out = Vec::with_capacity(joints.len());
        let mut unweighted = 0;
        for (v, (j, w)) in joints.iter().zip(weights.iter_mut()).enumerate() {
            if w.iter().any(|x| !x.is_finite() || *x < 0.0) {
                return Err(WeightError::BadWeight(v));
            }
            let mut jj = [0u16; 4];
            for ((slot, &jk), wk) in jj.iter_mut().zip(j).zip(w.iter_mut()) {
                if (jk as usize) < joint_count.min(u16::MAX as usize + 1) {
                    *slot = jk as u16;
                } else if *wk > 0.0 {
                    return Err(WeightError::JointOutOfRange {
                        vertex: v,
                        joints: joint_count,
                    });
                } else {
                    *wk = 0.0;
                }
            }
            let sum: f32 = w.iter().sum();
            if sum > 0.0 && sum.is_finite() {
                for x in w.iter_mut() {
                    *x /= sum;
                }
            } else {
                unweighted += 1;
                *w = [1.0, 0.0, 0.0, 0.0];
                if (j[0] as usize) >= joint_count {
                    jj[0] = 0;
                }
            }
            out.push(jj);
        }
        Ok(Self {
            joints: out,
            weights,
            unweighted,
        })
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// The renormalised weights of vertex `v`.
    pub fn weights(&self, v: usize) -> [f32; 4] {
        self.weights[v]
    }

    /// The blended matrix of vertex `v` over the joint matrices `mats` (a joint beyond them
    /// counts as the identity).
    pub fn blend(&self, v: usize, mats: &[Mat4]) -> Mat4 {
        let (j, w) = (self.joints[v], self.weights[v]);
        let mut m = Mat4::ZERO;
        for (&jk, &wk) in j.iter().zip(&w) {
            if wk != 0.0 {
                m += mats.get(jk as usize).copied().unwrap_or(Mat4::IDENTITY) * wk;
            }
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn weights_are_renormalised_and_checked() {
        let w = SkinWeights::new(
            vec![[0, 1, 0, 0], [1, 0, 0, 0], [5, 0, 0, 0]],
            vec![[1.0, 3.0, 0.0, 0.0], [0.0; 4], [0.0, 1.0, 0.0, 0.0]],
            2,
        )
        .unwrap();
        assert_eq!(w.weights(0), [0.25, 0.75, 0.0, 0.0]);
        assert_eq!(w.unweighted, 1);
        assert_eq!(w.weights(1), [1.0, 0.0, 0.0, 0.0]);
        // Joint 5 has weight 0: ignored.
        assert_eq!(w.weights(2), [0.0, 1.0, 0.0, 0.0]);
        assert_eq!(
            SkinWeights::new(vec![[2, 0, 0, 0]], vec![[1.0, 0.0, 0.0, 0.0]], 2),
            Err(WeightError::JointOutOfRange {
                vertex: 0,
                joints: 2
            })
        );
        assert_eq!(
            SkinWeights::new(vec![[0; 4]], vec![[f32::NAN, 0.0, 0.0, 0.0]], 2),
            Err(WeightError::BadWeight(0))
        );
    }

    #[test]
    fn blending_two_translations_moves_by_their_average() {
        let w = SkinWeights::new(vec![[0, 1, 0, 0]], vec![[0.5, 0.5, 0.0, 0.0]], 2).unwrap();
        let mats = [
            Mat4::from_translation(Vec3::X * 2.0),
            Mat4::from_translation(Vec3::Y * 4.0),
        ];
        let p = w.blend(0, &mats).transform_point3(Vec3::ZERO);
        assert!((p - Vec3::new(1.0, 2.0, 0.0)).length() < 1e-6);
    }
}
