//! Choosing a model's up axis: from its file format's convention, and for OBJ and PLY (which
//! have none) from its shape.
//!
//! - glTF is `+Y` up by its specification.
//! - STL carries no axes, but it comes from CAD and 3D printing, which are `+Z` up.
//! - Built-in models are `+Y` up.
//! - OBJ and PLY are read `+Y` up, as most scans and DCC exports are, unless the shape says it
//!   is a part lying on `Z`: a large **flat base** faces `-Z`, and either none faces `-Y` or
//!   the part lies flat (its `Z` extent is at most half of each of the other two). A
//!   flat base on a side `-a` is the area of triangles whose normal is within 10° of `-a` and
//!   whose vertices all lie within 1% of the box's size of the box's lowest `a`, divided by
//!   the box's footprint across `a`; it is large from 25% on. A part modelled on a CAD bed has
//!   its whole underside there (about 100%); a Y-up scan or character has feet, holes or a
//!   curved bottom (a few percent), and a Y-up part standing on its flat `-Y` side keeps `+Y`
//!   unless it is less than half as thick in `Z` as it is wide and tall.

use glam::Vec3;
#[cfg(feature = "style")]
use serde::{Deserialize, Serialize};

use crate::camera::UpAxis;
use crate::mesh::Mesh;

/// The share of a side's footprint a flat base must cover to count.
pub const FLAT_BASE_SHARE: f32 = 0.25;

/// `up` as a flag or style key: an axis, or `auto` (the file's convention; see the module
/// docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "style", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "style", serde(rename_all = "lowercase"))]
#[non_exhaustive]
pub enum UpChoice {
    /// From the file format's convention and, for OBJ and PLY, the shape. Default.
    #[default]
    Auto,
    /// This axis.
    #[cfg_attr(feature = "style", serde(untagged))]
    Axis(UpAxis),
}

impl UpChoice {
    /// Parses `auto` or an axis name (`y`, `z`, `-y`, `-z`, `x`, `-x`).
    ///
    /// # Errors
    /// A message listing the accepted values.
    pub fn parse(s: &str) -> Result<UpChoice, String> {
        if s.trim().eq_ignore_ascii_case("auto") {
            return Ok(UpChoice::Auto);
        }
        UpAxis::parse(s)
            .map(UpChoice::Axis)
            .ok_or_else(|| format!("`{s}` is not an up axis; choose auto, y, z, -y, -z, x or -x"))
    }
}

/// Where a model came from, as far as its axes go.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Source {
    /// glTF (`.gltf`, `.glb`).
    Gltf,
    /// STL.
    Stl,
    /// OBJ or PLY: no convention in the format.
    ObjOrPly,
    /// A built-in model (or anything else).
    Other,
}

impl Source {
    /// The source for a loader's format name (`"STL"`, `"PLY binary big-endian"`, `"glTF"`,
    /// `"built-in knot"`, ...).
    pub fn from_format_name(format: &str) -> Source {
        let f = format.to_ascii_lowercase();
        if f.starts_with("gltf") {
            Source::Gltf
        } else if f.starts_with("stl") {
            Source::Stl
        } else if f.starts_with("obj") || f.starts_with("ply") {
            Source::ObjOrPly
        } else {
            Source::Other
        }
    }
}

/// The chosen up axis and the reason, for `inkshade info` and logs.
#[derive(Clone, Debug, PartialEq)]
pub struct UpDecision {
    /// The axis.
    pub axis: UpAxis,
    /// Why, in a few words.
    pub reason: String,
}

/// Resolves `choice` for a model from `source`: an explicit axis as given, `auto` by the rules
/// in the module docs.
pub fn resolve(choice: UpChoice, source: Source, mesh: &Mesh) -> UpDecision {
    let (axis, reason) = match (choice, source) {
        (UpChoice::Axis(a), _) => (a, "as asked".to_owned()),
        (UpChoice::Auto, Source::Gltf) => (UpAxis::Y, "glTF is +Y up by its specification".into()),
        (UpChoice::Auto, Source::Stl) => (
            UpAxis::Z,
            "STL comes from CAD and 3D printing, which are +Z up".into(),
        ),
        (UpChoice::Auto, Source::Other) => (UpAxis::Y, "built-in models are +Y up".into()),
        (UpChoice::Auto, Source::ObjOrPly) => {
            let z = flat_base_share(mesh, 2);
            let y = flat_base_share(mesh, 1);
            let pct = |s: f32| (s * 100.0).round();
            let size = mesh.bounds().map_or(Vec3::ZERO, |b| b.max - b.min);
            let lies_flat = size.z <= 0.5 * size.x.min(size.y);
            if z >= FLAT_BASE_SHARE && (y < FLAT_BASE_SHARE || lies_flat) {
                (
                    UpAxis::Z,
                    format!(
                        "a part lying on Z: a flat base covers {}% of its footprint facing -Z \
                         ({}% facing -Y){}",
                        pct(z),
                        pct(y),
                        if lies_flat {
                            ", and Z is its thinnest side"
                        } else {
                            ""
                        }
                    ),
                )
            } else {
                (
                    UpAxis::Y,
                    format!(
                        "OBJ and PLY are read +Y up unless the part lies on a flat base facing \
                         -Z (flat base: {}% of the footprint facing -Y, {}% facing -Z)",
                        pct(y),
                        pct(z)
                    ),
                )
            }
        }
    };
    UpDecision { axis, reason }
}

/// The flat base on the low side of axis `k` (0 X, 1 Y, 2 Z) as a share of the box's
/// footprint across it (see the module docs); 0 for an empty or flat box.
pub fn flat_base_share(mesh: &Mesh, k: usize) -> f32 {
    let Some(b) = mesh.bounds() else {
        return 0.0;
    };
    let size = b.max - b.min;
    let (i, j) = ((k + 1) % 3, (k + 2) % 3);
    let footprint = f64::from(size[i]) * f64::from(size[j]);
    let tol = 0.01 * size.length();
    if !(footprint > 0.0 && footprint.is_finite() && tol.is_finite()) {
        return 0.0;
    }
    let mut down = Vec3::ZERO;
    down[k] = -1.0;
    let cos10 = 10f32.to_radians().cos();
    let low = b.min[k] + tol;
    let mut area = 0.0f64;
    for t in &mesh.indices {
        let [a, bb, c] = t.map(|v| mesh.positions[v as usize]);
        if a[k] > low || bb[k] > low || c[k] > low {
            continue;
        }
        let n = (bb - a).cross(c - a);
        let twice = n.length();
        if twice > 0.0 && n.dot(down) >= cos10 * twice {
            area += 0.5 * f64::from(twice);
        }
    }
    ((area / footprint) as f32).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::procedural;

    /// A `w × d` plate of thickness `t` lying on z = 0, as 12 triangles, outward-facing.
    fn plate(w: f32, d: f32, t: f32) -> Mesh {
        let mut m = procedural::cube();
        for p in &mut m.positions {
            *p = (*p * 0.5 + 0.5) * Vec3::new(w, d, t);
        }
        m
    }

    #[test]
    fn conventions_and_the_flat_base_rule() {
        let flat = plate(4.0, 3.0, 0.3);
        assert!(flat_base_share(&flat, 2) > 0.99);
        // Thin in Z with a base on -Z: lying flat, Z up.
        let d = resolve(UpChoice::Auto, Source::ObjOrPly, &flat);
        assert_eq!(d.axis, UpAxis::Z, "{}", d.reason);
        // A box standing on -Y, as deep as wide: stays +Y up.
        let tower = plate(1.0, 3.0, 1.0);
        let d = resolve(UpChoice::Auto, Source::ObjOrPly, &tower);
        assert_eq!(d.axis, UpAxis::Y, "{}", d.reason);
        // A box with no -Y face and a base on -Z: Z up.
        let mut open = tower.clone();
        open.indices
            .retain(|t| !t.iter().all(|&v| open.positions[v as usize].y < 1e-6));
        let d = resolve(UpChoice::Auto, Source::ObjOrPly, &open);
        assert_eq!(d.axis, UpAxis::Z, "{}", d.reason);
        assert!(d.reason.contains("flat base"));
        assert_eq!(resolve(UpChoice::Auto, Source::Stl, &flat).axis, UpAxis::Z);
        assert_eq!(resolve(UpChoice::Auto, Source::Gltf, &open).axis, UpAxis::Y);
        let s = procedural::uv_sphere(16, 32);
        assert!(flat_base_share(&s, 1) < FLAT_BASE_SHARE);
        assert_eq!(
            resolve(UpChoice::Axis(UpAxis::NegX), Source::Stl, &s).axis,
            UpAxis::NegX
        );
        assert_eq!(
            Source::from_format_name("PLY binary big-endian"),
            Source::ObjOrPly
        );
        assert_eq!(Source::from_format_name("glTF binary (.glb)"), Source::Gltf);
        assert_eq!(Source::from_format_name("built-in knot"), Source::Other);
    }

    #[test]
    fn parse_choices() {
        assert_eq!(UpChoice::parse("AUTO"), Ok(UpChoice::Auto));
        assert_eq!(UpChoice::parse("-z"), Ok(UpChoice::Axis(UpAxis::NegZ)));
        assert_eq!(UpChoice::parse("+y"), Ok(UpChoice::Axis(UpAxis::Y)));
        assert!(UpChoice::parse("up").is_err());
    }
}
