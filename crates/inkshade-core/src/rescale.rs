//! Bringing models of extreme size into the range where `f32` geometry works.
//!
//! Every later stage computes in `f32`: squared distances for framing and welding, cross
//! products for areas and normals. A model whose coordinates reach `1e19` overflows those
//! squares (`1e38` is `f32`'s limit), and one of size `1e-25` underflows them to zero, so
//! without care the first gives a blank image and the second one flat zero normals, with no
//! warning. [`fit_range`] detects both (and a model far from the origin for its size, whose
//! coordinates have lost their precision) from bounds computed in `f64`, and moves the model
//! into a safe range:
//!
//! - the scale is a power of two, `2^k`, so scaling is exact in binary floating point: every
//!   relative quantity (normals, angles, welding by a tolerance relative to the box) is the same
//!   as in the file;
//! - the offset (a translation to the box's centre) is applied only when the centre lies more
//!   than [`MAX_OFFSET_RATIO`] box sizes from the origin, where `f32` keeps fewer than about 7
//!   bits below the model's size.
//!
//! The returned [`Rescale`] maps back to the file's units, for reports (`inkshade info`) and
//! for camera values given in model units (a distance).

use glam::{DVec3, Vec3};

use crate::mesh::Mesh;

/// The largest box size left as it is (model units).
pub const MAX_EXTENT: f64 = 1e9;
/// The smallest non-zero box size left as it is (model units).
pub const MIN_EXTENT: f64 = 1e-9;
/// The centre's distance from the origin, in box sizes, above which the model is recentred.
pub const MAX_OFFSET_RATIO: f64 = 1e5;

/// A change of units applied to a mesh: `rendered = (file - offset) * scale`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rescale {
    /// Subtracted from every file position first.
    pub offset: DVec3,
    /// Then multiplied; always a power of two.
    pub scale: f64,
}

impl Rescale {
    /// The identity.
    pub const IDENTITY: Rescale = Rescale {
        offset: DVec3::ZERO,
        scale: 1.0,
    };

    /// A point in rendered units back in the file's units.
    pub fn to_file(&self, p: Vec3) -> DVec3 {
        p.as_dvec3() / self.scale + self.offset
    }

    /// A length in the file's units in rendered units.
    pub fn length_to_rendered(&self, len: f64) -> f64 {
        len * self.scale
    }

    /// Whether this changes nothing.
    pub fn is_identity(&self) -> bool {
        *self == Self::IDENTITY
    }

    /// The notice printed when a model is rescaled, for every front end alike.
    pub fn notice(&self) -> String {
        format!(
            "the model's size or position is outside what 32-bit geometry handles; it is \
             rendered with its {}, and `inkshade info` reports the file's units",
            self.describe()
        )
    }

    /// A one-line description for messages, e.g. `"scaled by 2^-83 and moved by (…)"`.
    pub fn describe(&self) -> String {
        let k = self.scale.log2().round() as i32;
        let mut s = format!("coordinates scaled by 2^{k}");
        if self.offset != DVec3::ZERO {
            s.push_str(&format!(
                " after moving the centre ({:e}, {:e}, {:e}) to the origin",
                self.offset.x, self.offset.y, self.offset.z
            ));
        }
        s
    }
}

/// The bounds of the vertices that triangles use ([`Mesh::bounds`]: minima and maxima are
/// exact in `f32`), widened to `f64` for the arithmetic on them.
fn used_bounds(mesh: &Mesh) -> Option<(DVec3, DVec3)> {
    let b = mesh.bounds()?;
    Some((b.min.as_dvec3(), b.max.as_dvec3()))
}

/// Rescales `mesh` in place when its size or position is outside what `f32` geometry handles
/// (see the module docs), and returns the change, or `None` when the mesh is left as it is.
/// A mesh of zero size (one point) is only recentred when needed.
pub fn fit_range(mesh: &mut Mesh) -> Option<Rescale> {
    let (lo, hi) = used_bounds(mesh)?;
    let extent = (hi - lo).max_element();
    let center = (lo + hi) * 0.5;
    let far = center.abs().max_element();
    let too_big = extent > MAX_EXTENT;
    let too_small = extent > 0.0 && extent < MIN_EXTENT;
    let off_centre = far > MAX_OFFSET_RATIO * extent.max(f64::MIN_POSITIVE) && far > MIN_EXTENT;
    if !(too_big || too_small || off_centre) {
        return None;
    }
    // Aim for a box of size about 1: 2^k with k = -round(log2(extent)).
    let scale = if extent > 0.0 && (too_big || too_small) {
        (-(extent.log2().round())).exp2()
    } else {
        1.0
    };
    let offset = if off_centre || too_big {
        center
    } else {
        DVec3::ZERO
    };
    let r = Rescale { offset, scale };
    for p in &mut mesh.positions {
        *p = ((p.as_dvec3() - offset) * scale).as_vec3();
    }
    // Normals are directions: a uniform scale and a translation leave them as they are.
    Some(r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::procedural::Builtin;

    fn sphere() -> Mesh {
        Builtin::parse("sphere:24")
            .unwrap()
            .map(|(b, r)| b.build(r))
            .unwrap()
    }

    #[test]
    fn ordinary_models_are_left_alone() {
        let mut m = sphere();
        let before = m.clone();
        assert_eq!(fit_range(&mut m), None);
        assert_eq!(m, before);
        for p in &mut m.positions {
            *p = *p * 1000.0 + Vec3::new(5e3, 0.0, 0.0);
        }
        let before = m.clone();
        assert_eq!(fit_range(&mut m), None);
        assert_eq!(m, before);
    }

    #[test]
    fn extreme_scales_come_back_to_unit_size_exactly() {
        for k in [1e30f32, 1e20, 1e-20, 1e-30] {
            let mut m = sphere();
            let unit = m.clone();
            for p in &mut m.positions {
                *p *= k;
            }
            let r = fit_range(&mut m).unwrap_or_else(|| panic!("{k}: not rescaled"));
            assert!(r.scale.log2().fract() == 0.0, "{k}: {r:?}");
            let (lo, hi) = used_bounds(&m).unwrap();
            let extent = (hi - lo).max_element();
            assert!((0.5..=2.0).contains(&extent), "{k}: extent {extent}");
            // Relative geometry is unchanged: positions are the unit sphere's times one factor.
            let f = f64::from(m.positions[0].length()) / f64::from(unit.positions[0].length());
            for (a, b) in m.positions.iter().zip(&unit.positions) {
                let want = b.as_dvec3() * f;
                assert!(
                    (a.as_dvec3() - want).length() <= 1e-6 * f,
                    "{k}: {a} vs {want}"
                );
            }
            // And maps back to the file's units.
            let back = r.to_file(m.positions[0]);
            let orig = (unit.positions[0] * k).as_dvec3();
            assert!(
                (back - orig).length() <= 1e-6 * orig.length(),
                "{k}: {back} vs {orig}"
            );
        }
    }

    #[test]
    fn far_from_the_origin_is_recentred() {
        let mut m = sphere();
        for p in &mut m.positions {
            *p += Vec3::new(1e7, -3e6, 0.0);
        }
        let r = fit_range(&mut m).unwrap();
        assert_eq!(r.scale, 1.0);
        let (lo, hi) = used_bounds(&m).unwrap();
        assert!(((lo + hi) * 0.5).length() < 1.0, "{lo} {hi}");
        assert!(
            (r.offset - DVec3::new(1e7, -3e6, 0.0)).length() < 1.0,
            "{r:?}"
        );
    }

    #[test]
    fn mixed_scales_and_unused_vertices() {
        // A huge stray vertex no triangle uses must not decide the scale.
        let mut m = sphere();
        m.positions.push(Vec3::splat(1e30));
        assert_eq!(fit_range(&mut m), None);
        // One axis huge, the others tiny: sized by the largest extent, nothing overflows.
        let mut m = sphere();
        for p in &mut m.positions {
            *p = Vec3::new(p.x * 1e25, p.y * 1e-25, p.z);
        }
        let r = fit_range(&mut m).unwrap();
        assert!(m.positions.iter().all(|p| p.is_finite()), "{r:?}");
        let (lo, hi) = used_bounds(&m).unwrap();
        assert!((hi - lo).max_element() <= 2.0);
    }
}
