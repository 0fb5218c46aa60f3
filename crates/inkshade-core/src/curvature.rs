//! Per-vertex principal curvatures, their directions and the derivative of curvature, after
//! Rusinkiewicz, "Estimating Curvatures and Their Derivatives on Triangle Meshes" (3DPVT 2004).
//!
//! # Method
//!
//! Everything is computed on the welded mesh (the topology's welded vertices). The fit needs
//! vertex normals accurate to well below the facets' angle: the area-weighted normals that stroke
//! darkness uses ([`welded_vertex_normals`]) tilt by about 0.2° on a geodesic sphere of 20k
//! faces, which is a 7% curvature error. [`Curvature::compute`] therefore uses Max's weights
//! (Max 1999, as Rusinkiewicz's own code does): `n = Σ (e_a × e_b) / (|e_a|² |e_b|²)` over the
//! faces around the vertex, with `e_a`, `e_b` the face's two edges from the vertex, which is
//! exact for vertices on a sphere. Every family that uses the curvature (suggestive contours,
//! ridges) uses these normals too ([`Curvature::normals`]).
//!
//! 1. **Second fundamental form per face.** In an orthonormal frame `(t, b)` of face `f`
//!    (`t` along its first edge, `b = n × t`), the shape operator `II = [[e, f], [f, g]]` maps a
//!    tangent displacement to the change of normal: `II · (Δp·t, Δp·b) = (Δn·t, Δn·b)`. Each of
//!    the three edges `e_j = p_prev − p_next` with its normal difference `n_prev − n_next` gives
//!    two equations; the three unknowns `(e, f, g)` are their least-squares solution (a 3×3
//!    symmetric system, solved in `f64`).
//! 2. **Rotated to the vertices.** Every vertex has a tangent frame `(u, v)` perpendicular to
//!    its normal. A face's `II`, expressed in the vertex frame after rotating that frame into
//!    the face's plane (the smallest rotation taking one normal to the other), is added to the
//!    vertex with the weight `A_corner / A_vertex`: the Voronoi area of the face's corner at the
//!    vertex (Meyer et al.'s mixed areas, so obtuse triangles do not give negative weights) over
//!    the vertex's total.
//! 3. **Principal curvatures.** The vertex's `II` is diagonalised by one Jacobi rotation:
//!    eigenvalues `κ1 ≥ κ2` (ordered by value, so a convex surface with outward normals has
//!    `κ1 ≥ κ2 > 0`, a saddle `κ1 > 0 > κ2`) and unit directions `d1 ⟂ d2` in the tangent plane.
//! 4. **Derivative of curvature.** The same per-face fit one order up: the differences of the
//!    vertex `II`s (rotated into the face frame) along the three edges fit the symmetric cubic
//!    tensor `C = [a, b, c, d]` (`∂II/∂u = [[a, b], [b, c]]`, `∂II/∂v = [[b, c], [c, d]]`), 4
//!    unknowns from 6 equations; it is rotated to the vertex frames `(d1, d2)` and averaged with
//!    the same weights. The derivative of the normal curvature along a unit tangent `(x, y)`
//!    (in the `(d1, d2)` frame) in that same direction is then
//!    `a x³ + 3 b x² y + 3 c x y² + d y³`.
//!
//! # Degenerate input
//!
//! Faces with zero area, non-finite corners or a singular fit contribute nothing. A vertex is
//! [`Curvature::valid`] when it has a unit normal, a positive Voronoi area, every edge around it
//! has one or two faces (non-manifold fans are excluded: their normal means nothing), and every
//! result is finite. Invalid vertices get zero curvatures and derivatives and an arbitrary
//! orthonormal frame; line families skip faces that touch them. Nothing here can produce NaN.
//!
//! # Cost
//!
//! Linear and parallel: one pass over faces (frames, areas, fits), one over vertices (through a
//! vertex → corner table) to gather and diagonalise, and the same again for the derivatives.
//! The result depends only on the mesh, not on the thread count (each vertex sums its corners
//! in a fixed order).

use std::time::{Duration, Instant};

use glam::Vec3;

use crate::lines::welded_vertex_normals;
use crate::mesh::Mesh;
use crate::par::prelude::*;
use crate::topology::{Generation, Topology};

/// Principal curvatures, directions and derivative of curvature of every welded vertex.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Curvature {
    /// Unit normal of each welded vertex (Max's weights, see the module docs; zero when it has
    /// none).
    pub normals: Vec<Vec3>,
    /// Largest principal curvature `κ1` (by value; positive where the surface bends away from
    /// its normal, as on a sphere with outward normals), in inverse model units.
    pub k1: Vec<f32>,
    /// Smallest principal curvature `κ2 <= κ1`.
    pub k2: Vec<f32>,
    /// Unit direction of `κ1`, perpendicular to the normal.
    pub dir1: Vec<Vec3>,
    /// Unit direction of `κ2`: `normal × dir1`.
    pub dir2: Vec<Vec3>,
    /// Derivative-of-curvature tensor `[a, b, c, d]` in the `(dir1, dir2)` frame (see the module
    /// docs): `a = ∂κ1/∂d1`, `d = ∂κ2/∂d2`.
    pub dcurv: Vec<[f32; 4]>,
    /// Whether the estimate at the vertex means anything (see the module docs).
    pub valid: Vec<bool>,
}

impl Curvature {
    /// Estimates the curvature of every welded vertex of `mesh` (see the module docs).
    ///
    /// `topo` must be the mesh's topology; a face or vertex it does not describe contributes
    /// nothing (no panic).
    pub fn compute(mesh: &Mesh, topo: &Topology) -> Curvature {
        let faces = welded_faces(mesh, topo);
        let nv = topo.welded_positions.len();
        let fans = Fans::build(&faces, nv);
        let pos = &topo.welded_positions;
        let mut normals: Vec<Vec3> = (0..nv)
            .into_par_iter()
            .with_min_len(2048)
            .map(|v| {
                let mut n = Vec3::ZERO;
                for &(f, c) in fans.of(v) {
                    let Some(p) = corners(&faces[f as usize], pos) else {
                        continue;
                    };
                    let c = c as usize;
                    let (a, b) = (p[(c + 1) % 3] - p[c], p[(c + 2) % 3] - p[c]);
                    let w = a.length_squared() * b.length_squared();
                    if w > 0.0 {
                        n += a.cross(b) / w;
                    }
                }
                n.try_normalize().unwrap_or(Vec3::ZERO)
            })
            .collect();
        // Where Max's weights fail (a vertex whose faces cancel), fall back to the area-weighted
        // normal.
        if normals.contains(&Vec3::ZERO) {
            let mut area = Vec::new();
            welded_vertex_normals(mesh, topo, &mut area);
            for (n, a) in normals.iter_mut().zip(area) {
                if *n == Vec3::ZERO {
                    *n = a;
                }
            }
        }
        Self::compute_with_normals(mesh, topo, normals)
    }

    /// [`Curvature::compute`] with given unit normals per welded vertex.
    pub fn compute_with_normals(mesh: &Mesh, topo: &Topology, mut normals: Vec<Vec3>) -> Curvature {
        let nv = topo.welded_positions.len();
        normals.resize(nv, Vec3::ZERO);
        let faces = welded_faces(mesh, topo);
        let pos = &topo.welded_positions;
        let fans = Fans::build(&faces, nv);

        // Vertices on a non-manifold edge are excluded.
        let mut manifold = vec![true; nv];
        for (e, w) in topo.edge_face_start.windows(2).enumerate() {
            if w[1] - w[0] > 2
                && let Some(&[a, b]) = topo.edges.get(e)
            {
                for v in [a, b] {
                    if let Some(m) = manifold.get_mut(v as usize) {
                        *m = false;
                    }
                }
            }
        }

        // 1. Per face: frame, corner areas and the second fundamental form.
        let face_data: Vec<FaceFit> = faces
            .par_iter()
            .with_min_len(1024)
            .map(|f| fit_face(f, pos, &normals))
            .collect();

        // Vertex frames.
        let frames: Vec<(Vec3, Vec3)> = normals
            .par_iter()
            .map(|n| {
                if n.is_normalized() {
                    // A right-handed frame: u × v = n.
                    let u = n.any_orthonormal_vector();
                    (u, n.cross(u))
                } else {
                    (Vec3::X, Vec3::Y)
                }
            })
            .collect();

        // 2.-3. Gather per vertex and diagonalise.
        let per_vertex: Vec<(f32, f32, Vec3, Vec3, bool)> = (0..nv)
            .into_par_iter()
            .with_min_len(1024)
            .map(|v| {
                let n = normals[v];
                let (u0, v0) = frames[v];
                let mut area = 0.0f32;
                let mut ii = [0.0f32; 3];
                for &(f, c) in fans.of(v) {
                    let fd = &face_data[f as usize];
                    let Some(m) = fd.ii else { continue };
                    let a = fd.corner_area[c as usize];
                    area += a;
                    let k = proj_curv(fd.t, fd.b, m, u0, v0);
                    for i in 0..3 {
                        ii[i] += a * k[i];
                    }
                }
                let ok = n.is_normalized() && area > 0.0 && manifold[v];
                if !ok {
                    return (0.0, 0.0, u0, v0, false);
                }
                let ii = ii.map(|x| x / area);
                let (k1, k2, d1, d2) = diagonalize(u0, v0, ii, n);
                let finite = k1.is_finite() && k2.is_finite() && d1.is_finite() && d2.is_finite();
                if finite {
                    (k1, k2, d1, d2, true)
                } else {
                    (0.0, 0.0, u0, v0, false)
                }
            })
            .collect();
        let mut k1 = Vec::with_capacity(nv);
        let mut k2 = Vec::with_capacity(nv);
        let mut dir1 = Vec::with_capacity(nv);
        let mut dir2 = Vec::with_capacity(nv);
        let mut valid = Vec::with_capacity(nv);
        for &(a, b, d1, d2, ok) in &per_vertex {
            k1.push(a);
            k2.push(b);
            dir1.push(d1);
            dir2.push(d2);
            valid.push(ok);
        }

        // 4. Derivatives: per-face cubic fit, then gathered per vertex.
        let face_dcurv: Vec<Option<[f32; 4]>> = faces
            .par_iter()
            .zip(face_data.par_iter())
            .with_min_len(1024)
            .map(|(f, fd)| fit_dcurv(f, fd, pos, &k1, &k2, &dir1, &dir2, &valid))
            .collect();
        let dcurv: Vec<[f32; 4]> = (0..nv)
            .into_par_iter()
            .with_min_len(1024)
            .map(|v| {
                if !valid[v] {
                    return [0.0; 4];
                }
                let mut acc = [0.0f32; 4];
                let mut area = 0.0f32;
                for &(f, c) in fans.of(v) {
                    let fd = &face_data[f as usize];
                    let Some(dc) = face_dcurv[f as usize] else {
                        continue;
                    };
                    let w = fd.corner_area[c as usize];
                    area += w;
                    let d = proj_dcurv(fd.t, fd.b, dc, dir1[v], dir2[v]);
                    for i in 0..4 {
                        acc[i] += w * d[i];
                    }
                }
                if area <= 0.0 {
                    return [0.0; 4];
                }
                let acc = acc.map(|x| x / area);
                if acc.iter().all(|x| x.is_finite()) {
                    acc
                } else {
                    [0.0; 4]
                }
            })
            .collect();

        Curvature {
            normals,
            k1,
            k2,
            dir1,
            dir2,
            dcurv,
            valid,
        }
    }

    /// The range `(min κ2, max κ1)` over the valid vertices, `None` when there are none.
    pub fn range(&self) -> Option<(f32, f32)> {
        let mut lo = f32::INFINITY;
        let mut hi = f32::NEG_INFINITY;
        for i in 0..self.valid.len() {
            if self.valid[i] {
                lo = lo.min(self.k2[i]);
                hi = hi.max(self.k1[i]);
            }
        }
        (lo <= hi).then_some((lo, hi))
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.valid.len()
    }

    /// Whether there are no vertices.
    pub fn is_empty(&self) -> bool {
        self.valid.is_empty()
    }

    /// The normal curvature at vertex `v` along the unit tangent `w`: `κ1 cos²φ + κ2 sin²φ`
    /// with `cos φ = w·dir1` (0 for an invalid vertex).
    pub fn normal_curvature(&self, v: usize, w: Vec3) -> f32 {
        if !self.valid.get(v).copied().unwrap_or(false) {
            return 0.0;
        }
        let x = w.dot(self.dir1[v]);
        let y = w.dot(self.dir2[v]);
        let s = x * x + y * y;
        if s <= 0.0 {
            return 0.0;
        }
        (self.k1[v] * x * x + self.k2[v] * y * y) / s
    }
}

/// The curvature of a mesh, computed once per mesh state ([`Topology::generation`]) and kept.
#[derive(Debug, Default)]
pub struct CurvatureCache {
    key: Option<(Generation, usize, usize)>,
    curvature: Curvature,
    time: Duration,
}

impl CurvatureCache {
    /// An empty cache.
    pub fn new() -> Self {
        Self::default()
    }

    /// The curvature of `mesh`, computed when the topology's generation (or the buffer sizes)
    /// differ from the last call's.
    pub fn get(&mut self, mesh: &Mesh, topo: &Topology) -> &Curvature {
        let key = (
            topo.generation,
            mesh.indices.len(),
            topo.welded_positions.len(),
        );
        if self.key != Some(key) {
            let t = Instant::now();
            self.curvature = Curvature::compute(mesh, topo);
            self.time = t.elapsed();
            self.key = Some(key);
        }
        &self.curvature
    }

    /// How long the last computation took.
    pub fn time(&self) -> Duration {
        self.time
    }
}

/// The welded corners of every face (`u32::MAX` for a corner the weld does not map).
pub(crate) fn welded_faces(mesh: &Mesh, topo: &Topology) -> Vec<[u32; 3]> {
    let nv = topo.welded_positions.len() as u32;
    mesh.indices
        .par_iter()
        .with_min_len(4096)
        .map(|tri| {
            tri.map(|i| {
                topo.weld
                    .get(i as usize)
                    .copied()
                    .filter(|&w| w < nv)
                    .unwrap_or(u32::MAX)
            })
        })
        .collect()
}

/// Vertex → (face, corner) table in CSR form, corners in face order.
struct Fans {
    start: Vec<u32>,
    items: Vec<(u32, u8)>,
}

impl Fans {
    fn build(faces: &[[u32; 3]], nv: usize) -> Fans {
        let mut start = vec![0u32; nv + 1];
        for f in faces {
            for &v in f {
                if (v as usize) < nv {
                    start[v as usize + 1] += 1;
                }
            }
        }
        for i in 0..nv {
            start[i + 1] += start[i];
        }
        let mut cursor = start.clone();
        let mut items = vec![(0u32, 0u8); start[nv] as usize];
        for (fi, f) in faces.iter().enumerate() {
            for (c, &v) in f.iter().enumerate() {
                if (v as usize) < nv {
                    let k = &mut cursor[v as usize];
                    items[*k as usize] = (fi as u32, c as u8);
                    *k += 1;
                }
            }
        }
        Fans { start, items }
    }

    fn of(&self, v: usize) -> &[(u32, u8)] {
        &self.items[self.start[v] as usize..self.start[v + 1] as usize]
    }
}

/// A face's frame, corner areas and second fundamental form `(e, f, g)` (None: degenerate).
#[derive(Clone, Copy, Debug)]
struct FaceFit {
    t: Vec3,
    b: Vec3,
    corner_area: [f32; 3],
    ii: Option<[f32; 3]>,
}

const NO_FIT: FaceFit = FaceFit {
    t: Vec3::X,
    b: Vec3::Y,
    corner_area: [0.0; 3],
    ii: None,
};

/// The corners of a face, when all three exist and are finite and distinct.
fn corners(f: &[u32; 3], pos: &[Vec3]) -> Option<[Vec3; 3]> {
    let p = f.map(|v| pos.get(v as usize).copied());
    match p {
        [Some(a), Some(b), Some(c)]
            if a.is_finite()
                && b.is_finite()
                && c.is_finite()
                && f[0] != f[1]
                && f[1] != f[2]
                && f[0] != f[2] =>
        {
            Some([a, b, c])
        }
        _ => None,
    }
}

/// The edges `e_j = p_{j+2} - p_{j+1}` (opposite corner `j`).
fn edges_of(p: &[Vec3; 3]) -> [Vec3; 3] {
    [p[2] - p[1], p[0] - p[2], p[1] - p[0]]
}

fn fit_face(f: &[u32; 3], pos: &[Vec3], normals: &[Vec3]) -> FaceFit {
    let Some(p) = corners(f, pos) else {
        return NO_FIT;
    };
    let e = edges_of(&p);
    let cr = e[0].cross(e[1]);
    let area2 = cr.length();
    if !(area2 > 0.0 && area2.is_finite()) {
        return NO_FIT;
    }
    let n = cr / area2;
    let Some(t) = e[0].try_normalize() else {
        return NO_FIT;
    };
    let b = n.cross(t).normalize();
    let corner_area = corner_areas(&e, 0.5 * area2);
    let nrm = f.map(|v| normals.get(v as usize).copied().unwrap_or(Vec3::ZERO));
    if nrm.iter().any(|n| !n.is_normalized()) {
        return FaceFit {
            t,
            b,
            corner_area,
            ii: None,
        };
    }
    let mut w = [[0.0f64; 3]; 3];
    let mut m = [0.0f64; 3];
    for j in 0..3 {
        let u = f64::from(e[j].dot(t));
        let v = f64::from(e[j].dot(b));
        w[0][0] += u * u;
        w[0][1] += u * v;
        w[2][2] += v * v;
        let dn = nrm[(j + 2) % 3] - nrm[(j + 1) % 3];
        let dnu = f64::from(dn.dot(t));
        let dnv = f64::from(dn.dot(b));
        m[0] += dnu * u;
        m[1] += dnu * v + dnv * u;
        m[2] += dnv * v;
    }
    w[1][1] = w[0][0] + w[2][2];
    w[1][2] = w[0][1];
    let ii = solve::<3>(w, m).map(|x| x.map(|v| v as f32));
    FaceFit {
        t,
        b,
        corner_area,
        ii: ii.filter(|x| x.iter().all(|v| v.is_finite())),
    }
}

/// Meyer et al.'s mixed Voronoi areas of the three corners of a face with edges `e` and area
/// `area` (as in Rusinkiewicz's code): the circumcentre split for non-obtuse triangles, and
/// half / quarter splits for obtuse ones.
fn corner_areas(e: &[Vec3; 3], area: f32) -> [f32; 3] {
    let l2 = [
        e[0].length_squared(),
        e[1].length_squared(),
        e[2].length_squared(),
    ];
    let ew = [
        l2[0] * (l2[1] + l2[2] - l2[0]),
        l2[1] * (l2[2] + l2[0] - l2[1]),
        l2[2] * (l2[0] + l2[1] - l2[2]),
    ];
    let mut c = if ew[0] <= 0.0 {
        let c1 = -0.25 * l2[2] * area / e[0].dot(e[2]);
        let c2 = -0.25 * l2[1] * area / e[0].dot(e[1]);
        [area - c1 - c2, c1, c2]
    } else if ew[1] <= 0.0 {
        let c2 = -0.25 * l2[0] * area / e[1].dot(e[0]);
        let c0 = -0.25 * l2[2] * area / e[1].dot(e[2]);
        [c0, area - c2 - c0, c2]
    } else if ew[2] <= 0.0 {
        let c0 = -0.25 * l2[1] * area / e[2].dot(e[1]);
        let c1 = -0.25 * l2[0] * area / e[2].dot(e[0]);
        [c0, c1, area - c0 - c1]
    } else {
        let s = 0.5 * area / (ew[0] + ew[1] + ew[2]);
        [
            s * (ew[1] + ew[2]),
            s * (ew[2] + ew[0]),
            s * (ew[0] + ew[1]),
        ]
    };
    for x in &mut c {
        if !(x.is_finite() && *x > 0.0) {
            *x = area / 3.0;
        }
    }
    c
}

/// Solves the symmetric system `w x = m` (upper triangle of `w` given) by Gaussian elimination
/// with partial pivoting; `None` when it is singular.
#[allow(clippy::needless_range_loop)] // index-heavy elimination reads clearest with indices
fn solve<const N: usize>(mut w: [[f64; N]; N], mut m: [f64; N]) -> Option<[f64; N]> {
    for i in 0..N {
        for j in 0..i {
            w[i][j] = w[j][i];
        }
    }
    let scale = (0..N).map(|i| w[i][i].abs()).fold(0.0, f64::max);
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    for col in 0..N {
        let piv = (col..N).max_by(|&a, &b| w[a][col].abs().total_cmp(&w[b][col].abs()))?;
        if w[piv][col].abs() <= scale * 1e-12 {
            return None;
        }
        w.swap(col, piv);
        m.swap(col, piv);
        for r in col + 1..N {
            let k = w[r][col] / w[col][col];
            for c in col..N {
                w[r][c] -= k * w[col][c];
            }
            m[r] -= k * m[col];
        }
    }
    let mut x = [0.0; N];
    for i in (0..N).rev() {
        let mut s = m[i];
        for j in i + 1..N {
            s -= w[i][j] * x[j];
        }
        x[i] = s / w[i][i];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Rotates the frame `(u, v)` so that its normal `u × v` becomes `new_norm` (the smallest
/// rotation; an exactly opposite normal flips the frame).
fn rot_coord_sys(u: Vec3, v: Vec3, new_norm: Vec3) -> (Vec3, Vec3) {
    let old_norm = u.cross(v);
    let ndot = old_norm.dot(new_norm);
    if ndot <= -1.0 {
        return (-u, -v);
    }
    let perp_old = new_norm - ndot * old_norm;
    let dperp = (old_norm + new_norm) / (1.0 + ndot);
    (u - dperp * perp_old.dot(u), v - dperp * perp_old.dot(v))
}

/// The second fundamental form `m` given in frame `(ou, ov)`, expressed in frame `(nu, nv)`
/// (rotated into the old frame's plane first).
fn proj_curv(ou: Vec3, ov: Vec3, m: [f32; 3], nu: Vec3, nv: Vec3) -> [f32; 3] {
    let (ru, rv) = rot_coord_sys(nu, nv, ou.cross(ov));
    let (u1, v1) = (ru.dot(ou), ru.dot(ov));
    let (u2, v2) = (rv.dot(ou), rv.dot(ov));
    [
        m[0] * u1 * u1 + m[1] * (2.0 * u1 * v1) + m[2] * v1 * v1,
        m[0] * u1 * u2 + m[1] * (u1 * v2 + u2 * v1) + m[2] * v1 * v2,
        m[0] * u2 * u2 + m[1] * (2.0 * u2 * v2) + m[2] * v2 * v2,
    ]
}

/// The derivative tensor `d` given in frame `(ou, ov)`, expressed in frame `(nu, nv)`.
fn proj_dcurv(ou: Vec3, ov: Vec3, d: [f32; 4], nu: Vec3, nv: Vec3) -> [f32; 4] {
    let (ru, rv) = rot_coord_sys(nu, nv, ou.cross(ov));
    let (u1, v1) = (ru.dot(ou), ru.dot(ov));
    let (u2, v2) = (rv.dot(ou), rv.dot(ov));
    [
        d[0] * u1 * u1 * u1
            + d[1] * 3.0 * u1 * u1 * v1
            + d[2] * 3.0 * u1 * v1 * v1
            + d[3] * v1 * v1 * v1,
        d[0] * u1 * u1 * u2
            + d[1] * (u1 * u1 * v2 + 2.0 * u2 * u1 * v1)
            + d[2] * (u2 * v1 * v1 + 2.0 * u1 * v1 * v2)
            + d[3] * v1 * v1 * v2,
        d[0] * u1 * u2 * u2
            + d[1] * (u2 * u2 * v1 + 2.0 * u1 * u2 * v2)
            + d[2] * (u1 * v2 * v2 + 2.0 * u2 * v1 * v2)
            + d[3] * v1 * v2 * v2,
        d[0] * u2 * u2 * u2
            + d[1] * 3.0 * u2 * u2 * v2
            + d[2] * 3.0 * u2 * v2 * v2
            + d[3] * v2 * v2 * v2,
    ]
}

/// Diagonalises the second fundamental form `m` given in frame `(u, v)` at a vertex with normal
/// `n`: `(κ1, κ2, d1, d2)` with `κ1 >= κ2` and `d2 = n × d1`.
fn diagonalize(u: Vec3, v: Vec3, m: [f32; 3], n: Vec3) -> (f32, f32, Vec3, Vec3) {
    let (ru, rv) = rot_coord_sys(u, v, n);
    let (ku, kuv, kv) = (f64::from(m[0]), f64::from(m[1]), f64::from(m[2]));
    let (mut c, mut s, mut tt) = (1.0f64, 0.0f64, 0.0f64);
    if kuv != 0.0 {
        // Jacobi rotation to kill kuv.
        let h = 0.5 * (kv - ku) / kuv;
        tt = if h < 0.0 {
            1.0 / (h - (1.0 + h * h).sqrt())
        } else {
            1.0 / (h + (1.0 + h * h).sqrt())
        };
        c = 1.0 / (1.0 + tt * tt).sqrt();
        s = tt * c;
    }
    let k1 = (ku - tt * kuv) as f32;
    let k2 = (kv + tt * kuv) as f32;
    let (c, s) = (c as f32, s as f32);
    let (k1, k2, d1) = if k1 >= k2 {
        (k1, k2, c * ru - s * rv)
    } else {
        (k2, k1, s * ru + c * rv)
    };
    let d1 = d1.normalize_or(ru);
    let d2 = n.cross(d1).normalize_or(rv);
    (k1, k2, d1, d2)
}

#[allow(clippy::too_many_arguments)]
fn fit_dcurv(
    f: &[u32; 3],
    fd: &FaceFit,
    pos: &[Vec3],
    k1: &[f32],
    k2: &[f32],
    dir1: &[Vec3],
    dir2: &[Vec3],
    valid: &[bool],
) -> Option<[f32; 4]> {
    fd.ii?;
    let p = corners(f, pos)?;
    if f.iter().any(|&v| !valid[v as usize]) {
        return None;
    }
    let e = edges_of(&p);
    let (t, b) = (fd.t, fd.b);
    let fcurv = f.map(|v| {
        let v = v as usize;
        proj_curv(dir1[v], dir2[v], [k1[v], 0.0, k2[v]], t, b).map(f64::from)
    });
    let mut w = [[0.0f64; 4]; 4];
    let mut m = [0.0f64; 4];
    for j in 0..3 {
        let (prev, next) = (fcurv[(j + 2) % 3], fcurv[(j + 1) % 3]);
        let d = [prev[0] - next[0], prev[1] - next[1], prev[2] - next[2]];
        let u = f64::from(e[j].dot(t));
        let v = f64::from(e[j].dot(b));
        w[0][0] += u * u;
        w[0][1] += u * v;
        w[3][3] += v * v;
        m[0] += u * d[0];
        m[1] += v * d[0] + 2.0 * u * d[1];
        m[2] += 2.0 * v * d[1] + u * d[2];
        m[3] += v * d[2];
    }
    w[1][1] = 2.0 * w[0][0] + w[3][3];
    w[1][2] = 2.0 * w[0][1];
    w[2][2] = w[0][0] + 2.0 * w[3][3];
    w[2][3] = w[0][1];
    let x = solve::<4>(w, m)?.map(|v| v as f32);
    x.iter().all(|v| v.is_finite()).then_some(x)
}
