//! Built-in procedural models: the defaults for the README's first command, and the fixtures
//! the analytic tests use.
//!
//! Every model is centred on the origin, wound counter-clockwise seen from outside, and has one
//! default material. Smooth models carry analytic vertex normals; the cube has none, so the
//! topology stage gives it crease-split normals like any flat-shaded export.

use std::f32::consts::{PI, TAU};

use glam::{Vec2, Vec3};

use crate::mesh::{Material, Mesh};

/// A built-in model, selected by name on the command line (`sphere`, `torus:96`, ...).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Builtin {
    /// A unit UV sphere with its poles on ±Z.
    Sphere,
    /// A ring torus around the Z axis (major radius 1, minor radius 0.35).
    Torus,
    /// The cube [-1,1]³, welded (8 vertices), no normals.
    Cube,
    /// The cube as 6 separate quads (24 vertices): an unwelded, flat-shaded export.
    CubeUnwelded,
    /// A (2,3) torus knot: a trefoil tube, the organic test shape.
    Knot,
    /// A sphere displaced by smooth low-frequency waves: a lumpy organic shape.
    Blob,
}

impl Builtin {
    /// All built-ins with their names, in the order `inkshade --help` lists them.
    pub const ALL: [(&'static str, Builtin); 6] = [
        ("sphere", Builtin::Sphere),
        ("torus", Builtin::Torus),
        ("cube", Builtin::Cube),
        ("cube-unwelded", Builtin::CubeUnwelded),
        ("knot", Builtin::Knot),
        ("blob", Builtin::Blob),
    ];

    /// The built-in's name.
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, b)| *b == self)
            .map_or("?", |(n, _)| n)
    }

    /// Parses `NAME` or `NAME:RESOLUTION` (for example `sphere:128`).
    ///
    /// Returns `None` when the name is not a built-in, and `Some(Err)` when the name is one but
    /// the resolution is not a number in `1..=4096`.
    pub fn parse(spec: &str) -> Option<Result<(Builtin, Option<u32>), String>> {
        let (name, res) = match spec.split_once(':') {
            Some((n, r)) => (n, Some(r)),
            None => (spec, None),
        };
        let builtin = Self::ALL
            .iter()
            .find(|(n, _)| n.eq_ignore_ascii_case(name))?
            .1;
        let res = match res {
            None => None,
            Some(r) => match r.parse::<u32>() {
                Ok(v) if (1..=4096).contains(&v) => Some(v),
                _ => {
                    return Some(Err(format!(
                        "resolution `{r}` of built-in `{name}` must be a whole number from 1 to \
                         4096, e.g. `{name}:64`"
                    )));
                }
            },
        };
        Some(Ok((builtin, res)))
    }

    /// The resolution used when none is given.
    pub fn default_resolution(self) -> u32 {
        match self {
            Builtin::Sphere | Builtin::Blob => 64,
            Builtin::Torus => 48,
            Builtin::Cube | Builtin::CubeUnwelded => 1,
            Builtin::Knot => 48,
        }
    }

    /// Builds the mesh. `resolution` scales the tessellation (see each generator); `None` uses
    /// [`Builtin::default_resolution`]. Values are clamped to a sane minimum.
    pub fn build(self, resolution: Option<u32>) -> Mesh {
        let r = resolution
            .unwrap_or(self.default_resolution())
            .clamp(1, 4096);
        match self {
            Builtin::Sphere => uv_sphere(r.max(2), (2 * r).max(3)),
            Builtin::Torus => torus(1.0, 0.35, (2 * r).max(3), r.max(3)),
            Builtin::Cube => cube(),
            Builtin::CubeUnwelded => cube_unwelded(),
            Builtin::Knot => torus_knot(2, 3, (8 * r).max(24), (r / 2).max(6)),
            Builtin::Blob => blob(r.max(4)),
        }
    }
}

fn finish(mut mesh: Mesh, name: &str) -> Mesh {
    mesh.material_ids = vec![0; mesh.indices.len()];
    mesh.materials = vec![Material::default()];
    mesh.objects = vec![name.to_owned()];
    mesh
}

/// A grid of `(rows+1) x (cols+1)` vertices made by `f(u, v)` with `u, v` in `[0, 1]`, returning
/// position and normal; triangulated counter-clockwise when `f`'s `∂/∂u × ∂/∂v` points outward.
///
/// `f` must be periodic in both parameters (a closed surface). The seam row and column keep
/// their own vertices for the UVs, but take the exact positions and normals of the first row and
/// column, so welding joins them exactly whatever the rounding of `f` at `u, v = 1`.
fn param_grid(rows: u32, cols: u32, f: impl Fn(f32, f32) -> (Vec3, Vec3)) -> Mesh {
    let mut mesh = Mesh::default();
    let mut normals = Vec::new();
    let mut uvs = Vec::new();
    let w = cols + 1;
    for i in 0..=rows {
        for j in 0..=cols {
            let (u, v) = (j as f32 / cols as f32, i as f32 / rows as f32);
            let (p, n) = if j == cols {
                let k = (i * w) as usize;
                (mesh.positions[k], normals[k])
            } else if i == rows {
                (mesh.positions[j as usize], normals[j as usize])
            } else {
                f(u, v)
            };
            mesh.positions.push(p);
            normals.push(n);
            uvs.push(Vec2::new(u, v));
        }
    }
    for i in 0..rows {
        for j in 0..cols {
            let a = i * w + j;
            let (b, c, d) = (a + 1, a + w, a + w + 1);
            mesh.indices.push([a, b, d]);
            mesh.indices.push([a, d, c]);
        }
    }
    mesh.normals = Some(normals);
    mesh.uvs = Some(uvs);
    mesh
}

/// A unit UV sphere with poles on ±Z: `stacks` rings of latitude (at least 2; an even count puts
/// a ring of vertices on the equator z = 0) and `slices` of longitude (at least 3).
///
/// The pole rows are single triangles, so no triangle is degenerate. The seam at longitude 0
/// has duplicated vertices (for the UVs), which welding joins.
pub fn uv_sphere(stacks: u32, slices: u32) -> Mesh {
    let (stacks, slices) = (stacks.max(2), slices.max(3));
    let mut mesh = Mesh::default();
    let mut normals = Vec::new();
    let mut uvs = Vec::new();
    let point = |i: u32, j: u32| {
        let theta = PI * i as f32 / stacks as f32;
        let phi = TAU * j as f32 / slices as f32;
        Vec3::new(
            theta.sin() * phi.cos(),
            theta.sin() * phi.sin(),
            theta.cos(),
        )
    };
    // Rows 1..stacks-1 are rings of slices+1 vertices; each pole gets one vertex per slice so
    // its UVs stay sensible.
    let ring = |i: u32, j: u32| slices + (i - 1) * (slices + 1) + j;
    for j in 0..slices {
        mesh.positions.push(Vec3::Z);
        normals.push(Vec3::Z);
        uvs.push(Vec2::new((j as f32 + 0.5) / slices as f32, 0.0));
    }
    for i in 1..stacks {
        for j in 0..=slices {
            let p = point(i, j);
            mesh.positions.push(p);
            normals.push(p);
            uvs.push(Vec2::new(
                j as f32 / slices as f32,
                i as f32 / stacks as f32,
            ));
        }
    }
    let south = mesh.positions.len() as u32;
    for j in 0..slices {
        mesh.positions.push(-Vec3::Z);
        normals.push(-Vec3::Z);
        uvs.push(Vec2::new((j as f32 + 0.5) / slices as f32, 1.0));
    }
    for j in 0..slices {
        // North cap: the pole, then the first ring going around +Z counter-clockwise.
        mesh.indices.push([j, ring(1, j), ring(1, j + 1)]);
        for i in 1..stacks - 1 {
            let (a, b) = (ring(i, j), ring(i, j + 1));
            let (c, d) = (ring(i + 1, j), ring(i + 1, j + 1));
            mesh.indices.push([a, c, d]);
            mesh.indices.push([a, d, b]);
        }
        mesh.indices
            .push([ring(stacks - 1, j), south + j, ring(stacks - 1, j + 1)]);
    }
    mesh.normals = Some(normals);
    mesh.uvs = Some(uvs);
    finish(mesh, "sphere")
}

/// A torus around the Z axis with the given radii, `rings` segments around Z and `sides`
/// segments around the tube.
pub fn torus(major: f32, minor: f32, rings: u32, sides: u32) -> Mesh {
    let mesh = param_grid(sides.max(3), rings.max(3), |u, v| {
        let (phi, theta) = (TAU * u, TAU * v);
        let centre = Vec3::new(phi.cos(), phi.sin(), 0.0) * major;
        let n = Vec3::new(
            theta.cos() * phi.cos(),
            theta.cos() * phi.sin(),
            theta.sin(),
        );
        (centre + n * minor, n)
    });
    finish(mesh, "torus")
}

/// The cube `[-1,1]³` with 8 shared vertices and 12 triangles, and no normals.
pub fn cube() -> Mesh {
    let mut mesh = Mesh::default();
    for i in 0..8u32 {
        let bit = |b: u32| if i & (1 << b) != 0 { 1.0 } else { -1.0 };
        mesh.positions.push(Vec3::new(bit(0), bit(1), bit(2)));
    }
    // Each face as a quad, counter-clockwise seen from outside.
    const QUADS: [[u32; 4]; 6] = [
        [0, 4, 6, 2], // -X
        [1, 3, 7, 5], // +X
        [0, 1, 5, 4], // -Y
        [2, 6, 7, 3], // +Y
        [0, 2, 3, 1], // -Z
        [4, 5, 7, 6], // +Z
    ];
    for [a, b, c, d] in QUADS {
        mesh.indices.push([a, b, c]);
        mesh.indices.push([a, c, d]);
    }
    finish(mesh, "cube")
}

/// The cube `[-1,1]³` as 6 separate quads: 24 vertices, 12 triangles, flat face normals. The
/// same surface as [`cube`], as an unwelded flat-shaded export stores it.
pub fn cube_unwelded() -> Mesh {
    let welded = cube();
    let mut mesh = Mesh::default();
    let mut normals = Vec::new();
    for pair in welded.indices.chunks_exact(2) {
        let [a, b, c] = pair[0];
        let d = pair[1][2];
        let base = mesh.positions.len() as u32;
        let quad = [a, b, c, d].map(|i| welded.positions[i as usize]);
        let n = (quad[1] - quad[0]).cross(quad[2] - quad[0]).normalize();
        mesh.positions.extend(quad);
        normals.extend([n; 4]);
        mesh.indices.push([base, base + 1, base + 2]);
        mesh.indices.push([base, base + 2, base + 3]);
    }
    mesh.normals = Some(normals);
    finish(mesh, "cube-unwelded")
}

/// A `(p, q)` torus knot tube: `segments` along the curve, `sides` around the tube.
pub fn torus_knot(p: u32, q: u32, segments: u32, sides: u32) -> Mesh {
    let (p, q) = (p as f32, q as f32);
    let curve = |t: f32| {
        let r = 0.65 + 0.3 * (q * t).cos();
        Vec3::new(r * (p * t).cos(), r * (p * t).sin(), 0.3 * (q * t).sin())
    };
    let tube = 0.14;
    let mesh = param_grid(segments.max(8), sides.max(3), |u, v| {
        let t = TAU * v;
        let c = curve(t);
        let dt = 1e-3;
        let tangent = (curve(t + dt) - curve(t - dt)).normalize();
        // A frame from the curve's (non-vanishing) offset from the Z axis.
        let radial = Vec3::new(c.x, c.y, 0.0).normalize();
        let b = tangent.cross(radial).normalize();
        let nrm = b.cross(tangent).normalize();
        let a = TAU * u;
        let n = nrm * a.cos() + b * a.sin();
        (c + n * tube, n)
    });
    finish(mesh, "knot")
}

/// A unit sphere displaced by smooth waves (amplitude about 0.12), with `res` stacks.
pub fn blob(res: u32) -> Mesh {
    let mut mesh = uv_sphere(res, 2 * res);
    let bump = |d: Vec3| {
        1.0 + 0.08 * (3.0 * d.x + 1.0).sin() * (2.0 * d.y).cos()
            + 0.05 * (4.0 * d.z + 2.0 * d.x).sin()
    };
    for p in &mut mesh.positions {
        *p *= bump(*p);
    }
    // The displaced surface's normals differ from the sphere's: let the topology stage compute
    // them from the geometry.
    mesh.normals = None;
    mesh.objects = vec!["blob".to_owned()];
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;

    fn signed_volume(m: &Mesh) -> f32 {
        m.indices
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| m.positions[i as usize]);
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    #[test]
    fn every_builtin_is_valid_and_outward() {
        for (name, b) in Builtin::ALL {
            let m = b.build(None);
            m.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(m.triangle_count() >= 12, "{name}");
            assert!(signed_volume(&m) > 0.0, "{name} is inside out");
            for t in 0..m.triangle_count() {
                let [a, b, c] = m.indices[t].map(|i| m.positions[i as usize]);
                assert!(
                    (b - a).cross(c - a).length() > 1e-9,
                    "{name}: degenerate {t}"
                );
            }
        }
    }

    #[test]
    fn sphere_volume_and_normals() {
        let m = uv_sphere(64, 128);
        let v = signed_volume(&m);
        let exact = 4.0 / 3.0 * PI;
        assert!((v - exact).abs() / exact < 0.01, "volume {v}");
        let normals = m.normals.as_ref().unwrap();
        for (p, n) in m.positions.iter().zip(normals) {
            assert!((p.length() - 1.0).abs() < 1e-5);
            assert!(p.dot(*n) > 0.9999);
        }
        // An even stack count puts a ring on the equator.
        assert!(m.positions.iter().any(|p| p.z.abs() < 1e-6));
    }

    #[test]
    fn torus_volume() {
        let m = torus(1.0, 0.35, 96, 48);
        let exact = 2.0 * PI * PI * 1.0 * 0.35 * 0.35;
        let v = signed_volume(&m);
        assert!((v - exact).abs() / exact < 0.01, "volume {v} vs {exact}");
    }

    #[test]
    fn cubes_are_the_same_surface() {
        let (a, b) = (cube(), cube_unwelded());
        assert_eq!((a.vertex_count(), b.vertex_count()), (8, 24));
        assert!((signed_volume(&a) - 8.0).abs() < 1e-5);
        assert!((signed_volume(&b) - 8.0).abs() < 1e-5);
        // Face normals of the unwelded cube point away from the centre.
        let n = b.normals.as_ref().unwrap();
        for (p, n) in b.positions.iter().zip(n) {
            assert!(p.dot(*n) > 0.0);
        }
    }

    #[test]
    fn parse_names_and_resolutions() {
        assert_eq!(Builtin::parse("sphere"), Some(Ok((Builtin::Sphere, None))));
        assert_eq!(
            Builtin::parse("Knot:12"),
            Some(Ok((Builtin::Knot, Some(12))))
        );
        assert!(matches!(Builtin::parse("sphere:0"), Some(Err(_))));
        assert!(matches!(Builtin::parse("torus:abc"), Some(Err(_))));
        assert_eq!(Builtin::parse("bunny.obj"), None);
        for (name, b) in Builtin::ALL {
            assert_eq!(b.name(), name);
        }
    }
}
