//! Morph targets: per-vertex position and normal deltas blended by weights.
//!
//! A vertex's bind-space position is `p = p_0 + Σ_k w_k Δp_k` and its normal
//! `n = n_0 + Σ_k w_k Δn_k` (renormalised after skinning), applied before skinning as glTF
//! specifies. Targets without a weight, and weights without a target, contribute nothing.

use glam::Vec3;

/// One morph target of a primitive.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MorphTarget {
    /// Position deltas, one per vertex, or `None`.
    pub positions: Option<Vec<Vec3>>,
    /// Normal deltas, one per vertex, or `None`.
    pub normals: Option<Vec<Vec3>>,
}

/// Adds the weighted deltas of `targets` for vertex `v` to `p` and, when given, `n`.
pub fn apply(
    targets: &[MorphTarget],
    weights: &[f32],
    v: usize,
    p: &mut Vec3,
    n: Option<&mut Vec3>,
) {
    let mut dn = Vec3::ZERO;
    for (t, &w) in targets.iter().zip(weights) {
        if w == 0.0 || !w.is_finite() {
            continue;
        }
        if let Some(d) = t.positions.as_ref().and_then(|d| d.get(v)) {
            *p += *d * w;
        }
        if let Some(d) = t.normals.as_ref().and_then(|d| d.get(v)) {
            dn += *d * w;
        }
    }
    if let Some(n) = n {
        *n += dn;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deltas_add_by_weight() {
        let targets = [
            MorphTarget {
                positions: Some(vec![Vec3::X]),
                normals: Some(vec![Vec3::Y]),
            },
            MorphTarget {
                positions: Some(vec![Vec3::Z]),
                normals: None,
            },
        ];
        let (mut p, mut n) = (Vec3::ZERO, Vec3::Z);
        apply(&targets, &[0.5, 2.0], 0, &mut p, Some(&mut n));
        assert_eq!(p, Vec3::new(0.5, 0.0, 2.0));
        assert_eq!(n, Vec3::new(0.0, 0.5, 1.0));
        // A missing weight is zero.
        let mut q = Vec3::ZERO;
        apply(&targets, &[1.0], 0, &mut q, None);
        assert_eq!(q, Vec3::X);
    }
}
