//! Caps over a mesh's holes, so that an open mesh can be back-face culled where that is exact.
//!
//! Culling back faces changes no pixel of a closed, outward surface seen from outside it: a ray
//! from the eye first meets a face turned toward it. An open mesh shows its inside through its
//! holes (the Stanford bunny has five in its base), so it is drawn without culling, and on a
//! software rasterizer the hidden half then costs about as much as the visible half.
//!
//! The argument extends to an open mesh whose holes are closed by patches. Take the capped
//! surface S (the mesh plus one patch per hole) to be embedded, closed and outward, so its
//! winding number is 0 outside and 1 inside. A ray from the eye starts at winding number 0, and
//! its first crossing of S raises it to 1, so it crosses a face of S turned toward the eye. If
//! that face belongs to the mesh, the ray's first hit on the mesh faces the eye and culling does
//! not change it. Otherwise it is a patch triangle facing the eye. So a culled frame can differ
//! from the full one only where a patch triangle facing the eye covers the pixel.
//!
//! [`HoleCaps::build`] makes the patches once: each loop, seen along its mean normal, triangulated
//! by ear clipping (scanned holes zigzag, so a fan from the centre would fold). It checks what
//! the argument needs and otherwise says why it refuses:
//! - the mesh is a consistently wound manifold, and no two holes touch at a vertex;
//! - each loop, seen along its mean normal, is a simple polygon (so its patch does not fold);
//! - no patch crosses a triangle of its own component, nor another patch of it (components may
//!   cross each other: each capped component has a winding number of 0 or 1, and those add up
//!   to no negative number);
//! - every component encloses a positive volume with its patches (it faces outward).
//!
//! Per frame, [`HoleCaps::facing_rects`] gives, per hole, the image rectangle of the patch
//! triangles that face the eye. A renderer culls back faces everywhere, then draws the back
//! faces again inside those rectangles only, so the frame equals the unculled one. From most
//! views of the bunny the rectangles are slivers along its base, or there are none.
//!
//! What the checks leave out: a mesh that already crosses itself, and faces exactly in the plane
//! of a patch triangle (parallel pairs are not tested). Either can make a capped surface that is
//! not embedded, as a self-crossing closed mesh is not, and culling such a mesh may drop a sliver.

use glam::{DVec2, DVec3, Vec3};

use crate::camera::Camera;

use crate::par::prelude::*;

use super::Prepared;

/// Components with more holes than this are not capped (checking the patches would cost more
/// than culling saves).
pub const MAX_HOLES_PER_COMPONENT: usize = 64;

/// Holes with more vertices than this are not capped (the triangulation is quadratic in it).
pub const MAX_HOLE_VERTICES: usize = 1024;

/// Pairs of a patch triangle and a nearby triangle tested for crossing, over all holes; a mesh
/// that needs more is not capped.
const MAX_PAIR_TESTS: usize = 20_000_000;

/// Point and segment tests of the triangulations (the simplicity check is quadratic in a
/// hole's vertices, ear clipping quadratic to cubic), over all holes: holes are bounded in
/// size, not in number across components, so a mesh that needs more is not capped.
const MAX_CLIP_TESTS: usize = 50_000_000;

/// Patches over the holes of an open mesh, which say per frame where back-face culling may
/// change the image. See the [module documentation](self).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HoleCaps {
    /// Corners of the patch triangles, wound outward (against the mesh's boundary edges),
    /// hole after hole.
    tris: Vec<[Vec3; 3]>,
    /// Where each hole's triangles end in `tris`.
    ends: Vec<usize>,
}

struct Hole {
    component: u32,
    /// The patch's triangles.
    tris: Vec<[DVec3; 3]>,
    /// Triangles of the same component, and patches of its other holes, near this hole.
    near: Vec<[DVec3; 3]>,
    lo: DVec3,
    hi: DVec3,
}

/// Why [`HoleCaps::build`] cannot cap a mesh's holes.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum CapRefusal {
    /// The mesh has no boundary edge (nothing to cap: cull it as a closed mesh if it is one).
    #[error("the mesh has no holes")]
    NoHoles,
    /// An edge has more than two faces, or a component cannot be wound consistently.
    #[error("the mesh is not a consistently wound manifold")]
    NotManifold,
    /// Two boundary edges start at one vertex (two holes touch there).
    #[error("two holes touch at a vertex")]
    TouchingHoles,
    /// A component has more than [`MAX_HOLES_PER_COMPONENT`] holes, or a hole more than
    /// [`MAX_HOLE_VERTICES`] vertices.
    #[error(
        "a part has more than {MAX_HOLES_PER_COMPONENT} holes, or a hole more than \
         {MAX_HOLE_VERTICES} vertices"
    )]
    TooManyHoles,
    /// A hole's loop, seen along its mean normal, is degenerate or crosses itself.
    #[error("hole {0} is not a simple loop seen along its mean normal")]
    NotADisc(usize),
    /// A hole's patch crosses a triangle of its own component, or another patch of it.
    #[error("the patch over hole {0} crosses the mesh")]
    PatchCrossesMesh(usize),
    /// Checking the patches against the mesh would take too long.
    #[error("the holes are too large to check")]
    TooLarge,
    /// The check itself failed (a bug in inkshade; the caller caught a panic).
    #[error("checking the holes failed (a bug in inkshade)")]
    Failed,
    /// A component with its patches encloses no positive volume (it faces inward, or is flat).
    #[error("a part, closed by its patches, faces inward or encloses no volume")]
    NotOutward,
}

impl HoleCaps {
    /// Finds the holes of a prepared mesh, patches them and checks the patches (see the
    /// [module documentation](self)).
    ///
    /// # Errors
    /// A [`CapRefusal`] says which condition fails.
    pub fn build(prepared: &Prepared) -> Result<HoleCaps, CapRefusal> {
        let (mesh, topology, report) = (&prepared.mesh, &prepared.topology, &prepared.report);
        if report.non_manifold_edges > 0 || report.non_orientable_components > 0 {
            return Err(CapRefusal::NotManifold);
        }
        let pos = &topology.welded_positions;
        let nf = mesh.indices.len();
        if topology.face_edges.len() != nf || topology.face_component.len() != nf {
            return Err(CapRefusal::NotManifold);
        }
        let welded = |f: usize| {
            mesh.indices[f].map(|i| topology.weld.get(i as usize).copied().unwrap_or(u32::MAX))
        };
        let corner = |i: u32| {
            pos.get(i as usize)
                .copied()
                .unwrap_or(Vec3::ZERO)
                .as_dvec3()
        };
        // Each boundary edge, directed as its face runs it: next[u] = v.
        let mut next: Vec<u32> = vec![u32::MAX; pos.len()];
        let mut start_component: Vec<u32> = vec![u32::MAX; pos.len()];
        let mut boundary = 0usize;
        for e in 0..topology.edges.len() {
            let faces = topology.faces_of(e);
            match faces.len() {
                1 => {}
                2 => continue,
                _ => return Err(CapRefusal::NotManifold),
            }
            let f = faces[0] as usize;
            if f >= nf {
                return Err(CapRefusal::NotManifold);
            }
            let w = welded(f);
            let Some(k) = topology.face_edges[f].iter().position(|&x| x as usize == e) else {
                return Err(CapRefusal::NotManifold);
            };
            let (u, v) = (w[k], w[(k + 1) % 3]);
            if u as usize >= pos.len() || v as usize >= pos.len() || u == v {
                return Err(CapRefusal::NotManifold);
            }
            if next[u as usize] != u32::MAX {
                return Err(CapRefusal::TouchingHoles);
            }
            next[u as usize] = v;
            start_component[u as usize] = topology.face_component[f];
            boundary += 1;
        }
        if boundary == 0 {
            return Err(CapRefusal::NoHoles);
        }
        // Consistent winding: the two faces of each interior edge run it oppositely. The
        // orientation stage of `prepare` guarantees it for an orientable manifold.
        let consistent = report.outward
            || (0..topology.edges.len()).into_par_iter().all(|e| {
                let faces = topology.faces_of(e);
                if faces.len() != 2 {
                    return true;
                }
                if faces.iter().any(|&f| f as usize >= nf) {
                    return false;
                }
                let [a, b] = topology.edges[e];
                let runs = |f: u32| {
                    let w = welded(f as usize);
                    (0..3).find_map(|k| {
                        let (u, v) = (w[k], w[(k + 1) % 3]);
                        if u == a && v == b {
                            Some(true)
                        } else if u == b && v == a {
                            Some(false)
                        } else {
                            None
                        }
                    })
                };
                matches!((runs(faces[0]), runs(faces[1])), (Some(x), Some(y)) if x != y)
            });
        if !consistent {
            return Err(CapRefusal::NotManifold);
        }

        // Chain the loops.
        let components = topology.component_count;
        let mut holes: Vec<Hole> = Vec::new();
        let mut per_component = vec![0usize; components];
        let mut seen = vec![false; pos.len()];
        let mut budget = MAX_CLIP_TESTS;
        for s in 0..pos.len() {
            if next[s] == u32::MAX || seen[s] {
                continue;
            }
            let mut ring = Vec::new();
            let mut u = s;
            while !seen[u] {
                seen[u] = true;
                ring.push(corner(u as u32));
                u = next[u] as usize;
                if u >= pos.len() {
                    // Every boundary vertex of a manifold ends one edge and starts another.
                    return Err(CapRefusal::NotManifold);
                }
            }
            if u != s {
                return Err(CapRefusal::TouchingHoles);
            }
            if ring.len() > MAX_HOLE_VERTICES {
                return Err(CapRefusal::TooManyHoles);
            }
            let component = start_component[s];
            match per_component.get_mut(component as usize) {
                Some(n) if *n < MAX_HOLES_PER_COMPONENT => *n += 1,
                _ => return Err(CapRefusal::TooManyHoles),
            }
            // The patch runs the loop backwards, against the mesh's boundary edges.
            ring.reverse();
            let index = holes.len();
            let tris = patch(&ring, &mut budget);
            if budget == 0 {
                return Err(CapRefusal::TooLarge);
            }
            let tris = tris.ok_or(CapRefusal::NotADisc(index))?;
            let lo = ring.iter().fold(ring[0], |a, &p| a.min(p));
            let hi = ring.iter().fold(ring[0], |a, &p| a.max(p));
            holes.push(Hole {
                component,
                tris,
                near: Vec::new(),
                lo,
                hi,
            });
        }

        // The triangles near each hole: a patch lies in its loop's box.
        let bounds = mesh.bounds();
        let scale = bounds
            .map(|b| f64::from(b.diagonal()))
            .filter(|d| *d > 0.0 && d.is_finite())
            .unwrap_or(1.0);
        let pad = DVec3::splat(1e-6 * scale);
        let mut holes_of: Vec<Vec<usize>> = vec![Vec::new(); components];
        for (i, h) in holes.iter().enumerate() {
            holes_of[h.component as usize].push(i);
        }
        let origin = bounds.map(|b| b.center().as_dvec3()).unwrap_or(DVec3::ZERO);
        let component_of = |f: usize| topology.face_component[f] as usize;
        let mut volumes = (0..nf)
            .into_par_iter()
            .fold(
                || vec![0.0f64; components],
                |mut v, f| {
                    if let Some(x) = v.get_mut(component_of(f)) {
                        *x += det(welded(f).map(corner), origin);
                    }
                    v
                },
            )
            .reduce(
                || vec![0.0f64; components],
                |mut a, b| {
                    a.iter_mut().zip(b).for_each(|(x, y)| *x += y);
                    a
                },
            );
        let boxes: Vec<(DVec3, DVec3)> = holes.iter().map(|h| (h.lo - pad, h.hi + pad)).collect();
        let boxes = &boxes;
        let near: Vec<(usize, [DVec3; 3])> = (0..nf)
            .into_par_iter()
            .flat_map_iter(|f| {
                let list = holes_of.get(component_of(f)).map_or(&[][..], Vec::as_slice);
                let t = (!list.is_empty()).then(|| welded(f).map(corner));
                list.iter().filter_map(move |&i| {
                    let t = t?;
                    boxes_meet(boxes[i].0, boxes[i].1, &t).then_some((i, t))
                })
            })
            .collect();
        for (i, t) in near {
            holes[i].near.push(t);
        }
        for i in 0..holes.len() {
            let (component, lo, hi) = (holes[i].component, holes[i].lo, holes[i].hi);
            let others: Vec<[DVec3; 3]> = holes_of[component as usize]
                .iter()
                .filter(|&&o| o != i)
                .flat_map(|&o| holes[o].tris.iter().copied())
                .filter(|t| boxes_meet(lo - pad, hi + pad, t))
                .collect();
            holes[i].near.extend(others);
        }
        let work = holes
            .iter()
            .map(|h| h.near.len().saturating_mul(h.tris.len()))
            .fold(0usize, usize::saturating_add);
        if work > MAX_PAIR_TESTS {
            return Err(CapRefusal::TooLarge);
        }
        for (i, h) in holes.iter().enumerate() {
            for cap in &h.tris {
                let lo = cap[0].min(cap[1]).min(cap[2]) - pad;
                let hi = cap[0].max(cap[1]).max(cap[2]) + pad;
                let crossed = h
                    .near
                    .iter()
                    .any(|t| boxes_meet(lo, hi, t) && triangles_cross(cap, t));
                if crossed {
                    return Err(CapRefusal::PatchCrossesMesh(i));
                }
            }
            if let Some(v) = volumes.get_mut(h.component as usize) {
                *v += h.tris.iter().map(|&t| det(t, origin)).sum::<f64>();
            }
        }
        // Every component counts, closed ones too: culling applies to the whole mesh.
        let tiny = 1e-9 * scale * scale * scale;
        if volumes.iter().any(|&v| v.is_nan() || v <= tiny) {
            return Err(CapRefusal::NotOutward);
        }
        Ok(HoleCaps {
            tris: holes
                .iter()
                .flat_map(|h| h.tris.iter().map(|t| t.map(|p| p.as_vec3())))
                .collect(),
            ends: holes
                .iter()
                .scan(0, |end, h| {
                    *end += h.tris.len();
                    Some(*end)
                })
                .collect(),
        })
    }

    /// Number of holes.
    pub fn hole_count(&self) -> usize {
        self.ends.len()
    }

    /// Number of patch triangles.
    pub fn triangle_count(&self) -> usize {
        self.tris.len()
    }

    /// Per hole whose patch has a triangle facing `camera`'s eye, the pixel rectangle
    /// `[x0, y0, x1, y1)` (y down, clamped to the viewport) that holds those triangles; empty
    /// when every patch faces away. A frame that culls back faces differs from the full frame
    /// only inside these rectangles (see the [module documentation](self)), provided the whole
    /// mesh lies beyond the near plane. A triangle within about 0.06° of edge-on counts as
    /// facing the eye, and each rectangle has a margin of 2 pixels for rasterization and
    /// multisampling. A patch corner behind the eye gives the whole viewport.
    pub fn facing_rects(&self, camera: &Camera) -> Vec<[u32; 4]> {
        const MARGIN: f32 = 1e-3;
        let dir = (camera.target - camera.eye).normalize_or_zero();
        let vp = camera.view_proj();
        let size = camera.viewport.as_vec2();
        let whole = [0, 0, camera.viewport.x, camera.viewport.y];
        let mut rects = Vec::new();
        let mut start = 0;
        for &end in &self.ends {
            let mut lo = glam::Vec2::splat(f32::INFINITY);
            let mut hi = glam::Vec2::splat(f32::NEG_INFINITY);
            for t in self.tris.get(start..end).unwrap_or(&[]) {
                let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero();
                let to_eye = if camera.ortho {
                    -dir
                } else {
                    (camera.eye - t[0]).normalize_or_zero()
                };
                if n.dot(to_eye) < -MARGIN {
                    continue;
                }
                for &p in t {
                    let c = vp * p.extend(1.0);
                    if c.w.is_nan() || c.w <= 0.0 {
                        return vec![whole];
                    }
                    let ndc = glam::Vec2::new(c.x, c.y) / c.w;
                    let px = glam::Vec2::new(0.5 * (ndc.x + 1.0), 0.5 * (1.0 - ndc.y)) * size;
                    if !px.is_finite() {
                        return vec![whole];
                    }
                    lo = lo.min(px);
                    hi = hi.max(px);
                }
            }
            start = end;
            if lo.x <= hi.x && lo.y <= hi.y {
                let lo = (lo - 2.0).floor().clamp(glam::Vec2::ZERO, size);
                let hi = (hi + 2.0).ceil().clamp(glam::Vec2::ZERO, size);
                let r = [lo.x as u32, lo.y as u32, hi.x as u32, hi.y as u32];
                if r[0] < r[2] && r[1] < r[3] {
                    rects.push(r);
                }
            }
        }
        rects
    }
}

/// Triangulates the loop `pts` as seen along its mean (Newell) normal, wound the way the loop
/// runs; `None` when the loop's projection is degenerate or crosses itself, or when the tests
/// would exceed `budget` (which is then 0; see [`triangulate`]).
fn patch(pts: &[DVec3], budget: &mut usize) -> Option<Vec<[DVec3; 3]>> {
    let n = pts.len();
    let normal = (0..n)
        .map(|i| pts[i].cross(pts[(i + 1) % n]))
        .sum::<DVec3>()
        .normalize_or_zero();
    if normal == DVec3::ZERO {
        return None;
    }
    // A right-handed basis (e1, e2, normal): the loop is counter-clockwise in (e1, e2).
    let e1 = normal.any_orthonormal_vector();
    let e2 = normal.cross(e1);
    let q: Vec<DVec2> = pts
        .iter()
        .map(|p| DVec2::new(p.dot(e1), p.dot(e2)))
        .collect();
    let tris = triangulate(&q, budget)?;
    Some(tris.into_iter().map(|t| t.map(|i| pts[i])).collect())
}

/// Six times the signed volume of the tetrahedron from `o` to `t`.
fn det(t: [DVec3; 3], o: DVec3) -> f64 {
    (t[0] - o).dot((t[1] - o).cross(t[2] - o))
}

fn boxes_meet(lo: DVec3, hi: DVec3, t: &[DVec3; 3]) -> bool {
    let tlo = t[0].min(t[1]).min(t[2]);
    let thi = t[0].max(t[1]).max(t[2]);
    tlo.cmple(hi).all() && thi.cmpge(lo).all()
}

/// Triangulates the counter-clockwise polygon `q` by ear clipping: index triples, each wound
/// counter-clockwise. `None` when the polygon is degenerate, crosses itself or winds clockwise,
/// or when its tests would exceed `budget`: each test is taken from it, and it is left at 0.
fn triangulate(q: &[DVec2], budget: &mut usize) -> Option<Vec<[usize; 3]>> {
    let n = q.len();
    if n < 3 {
        return None;
    }
    let (lo, hi) = q
        .iter()
        .fold((q[0], q[0]), |(lo, hi), &p| (lo.min(p), hi.max(p)));
    let tiny = 1e-12 * (hi - lo).length_squared();
    let cross = |a: DVec2, b: DVec2, c: DVec2| (b - a).perp_dot(c - a);
    let area2: f64 = (0..n).map(|i| q[i].perp_dot(q[(i + 1) % n])).sum();
    if area2.is_nan() || area2 <= tiny {
        return None;
    }
    let mut spend = |tests: usize| match budget.checked_sub(tests) {
        Some(left) if left > 0 => {
            *budget = left;
            true
        }
        _ => {
            *budget = 0;
            false
        }
    };
    // Simple: no two edges that are not neighbours meet.
    for i in 0..n {
        if !spend(n) {
            return None;
        }
        let (a, b) = (q[i], q[(i + 1) % n]);
        for j in i + 2..n {
            if i == 0 && j == n - 1 {
                continue;
            }
            if segments_meet(a, b, q[j], q[(j + 1) % n]) {
                return None;
            }
        }
    }
    // Ear clipping: a convex corner whose triangle holds no other remaining vertex.
    let mut left: Vec<usize> = (0..n).collect();
    let mut tris = Vec::with_capacity(n - 2);
    let mut k = 0;
    let mut misses = 0;
    while left.len() > 3 {
        let m = left.len();
        k %= m;
        let (ia, ib, ic) = (left[(k + m - 1) % m], left[k], left[(k + 1) % m]);
        let (a, b, c) = (q[ia], q[ib], q[ic]);
        if !spend(m) {
            return None;
        }
        let ear = cross(a, b, c) > tiny
            && left.iter().all(|&j| {
                j == ia
                    || j == ib
                    || j == ic
                    || !(cross(a, b, q[j]) >= 0.0
                        && cross(b, c, q[j]) >= 0.0
                        && cross(c, a, q[j]) >= 0.0)
            });
        if ear {
            tris.push([ia, ib, ic]);
            left.remove(k);
            misses = 0;
        } else {
            k += 1;
            misses += 1;
            if misses > m {
                return None;
            }
        }
    }
    if cross(q[left[0]], q[left[1]], q[left[2]]) <= tiny {
        return None;
    }
    tris.push([left[0], left[1], left[2]]);
    Some(tris)
}

/// Whether the closed segments `a`..`b` and `c`..`d` share a point.
fn segments_meet(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let cross = |p: DVec2, q: DVec2, r: DVec2| (q - p).perp_dot(r - p);
    // On the segment p..q, given that r is on its line.
    let within = |p: DVec2, q: DVec2, r: DVec2| r.cmpge(p.min(q)).all() && r.cmple(p.max(q)).all();
    let (d1, d2) = (cross(c, d, a), cross(c, d, b));
    let (d3, d4) = (cross(a, b, c), cross(a, b, d));
    if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
        return true;
    }
    (d1 == 0.0 && within(c, d, a))
        || (d2 == 0.0 && within(c, d, b))
        || (d3 == 0.0 && within(a, b, c))
        || (d4 == 0.0 && within(a, b, d))
}

/// Whether two triangles cross: an edge of one passes through the inside of the other, away from
/// its ends. Triangles that share only a vertex or an edge, or that are coplanar, do not count.
fn triangles_cross(a: &[DVec3; 3], b: &[DVec3; 3]) -> bool {
    (0..3).any(|k| segment_crosses(a[k], a[(k + 1) % 3], b))
        || (0..3).any(|k| segment_crosses(b[k], b[(k + 1) % 3], a))
}

/// Whether the segment `p`..`q` passes through triangle `t`, with both ends of the segment
/// excluded and the triangle's edges included (a near miss counts as a crossing).
fn segment_crosses(p: DVec3, q: DVec3, t: &[DVec3; 3]) -> bool {
    let d = q - p;
    let e1 = t[1] - t[0];
    let e2 = t[2] - t[0];
    let h = d.cross(e2);
    let det = e1.dot(h);
    if det.abs() <= 1e-12 * d.length() * e1.length() * e2.length() {
        return false;
    }
    let inv = 1.0 / det;
    let s = p - t[0];
    let u = s.dot(h) * inv;
    let qv = s.cross(e1);
    let v = d.dot(qv) * inv;
    let w = e2.dot(qv) * inv;
    const END: f64 = 1e-6;
    const EDGE: f64 = 1e-9;
    w > END && w < 1.0 - END && u >= -EDGE && v >= -EDGE && u + v <= 1.0 + EDGE
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Mesh;
    use crate::topology::{PrepareOptions, prepare};

    /// An open box (its top at y = 1 is the hole) with a chimney of height `h` rising from an
    /// opening in its floor; the chimney's inside is outside the solid. Every face is wound
    /// outward, or all inward when `inward`.
    fn chimney_box(h: f32, inward: bool) -> Mesh {
        let sq =
            |r: f32, y: f32| [(-r, -r), (r, -r), (r, r), (-r, r)].map(|(x, z)| Vec3::new(x, y, z));
        let (o, t, i, r) = (sq(2.0, 0.0), sq(2.0, 1.0), sq(0.5, 0.0), sq(0.5, h));
        let mut mesh = Mesh::default();
        let mut quad = |q: [Vec3; 4], out: Vec3| {
            let n = (q[1] - q[0]).cross(q[2] - q[0]);
            let q = if (n.dot(out) < 0.0) != inward {
                [q[0], q[3], q[2], q[1]]
            } else {
                q
            };
            let base = mesh.positions.len() as u32;
            mesh.positions.extend(q);
            mesh.indices
                .extend([[base, base + 1, base + 2], [base, base + 2, base + 3]]);
        };
        for k in 0..4 {
            let j = (k + 1) % 4;
            let mid = 0.5 * (o[k] + o[j]);
            let side = Vec3::new(mid.x, 0.0, mid.z);
            quad([o[k], o[j], t[j], t[k]], side);
            quad([o[k], o[j], i[j], i[k]], -Vec3::Y);
            quad([i[k], i[j], r[j], r[k]], -side);
        }
        quad(r, -Vec3::Y);
        mesh.material_ids = vec![0; mesh.indices.len()];
        mesh.materials = vec![Default::default()];
        mesh
    }

    fn caps_of(mesh: Mesh) -> Result<HoleCaps, CapRefusal> {
        // As built: the winding check runs instead of trusting the orientation stage.
        let opts = PrepareOptions {
            fix_orientation: false,
            ..PrepareOptions::default()
        };
        let p = prepare(mesh, &opts).expect("prepare");
        HoleCaps::build(&p)
    }

    #[test]
    fn an_open_box_gets_one_patch() {
        let caps = caps_of(chimney_box(0.8, false)).expect("patched");
        assert_eq!(caps.hole_count(), 1);
        assert_eq!(caps.triangle_count(), 2, "a square hole, two triangles");
    }

    #[test]
    fn a_chimney_through_the_hole_stops_the_patch() {
        assert_eq!(
            caps_of(chimney_box(2.0, false)),
            Err(CapRefusal::PatchCrossesMesh(0))
        );
    }

    #[test]
    fn an_inward_open_box_is_refused() {
        assert_eq!(caps_of(chimney_box(0.8, true)), Err(CapRefusal::NotOutward));
    }

    #[test]
    fn the_patch_faces_the_eye_only_from_above() {
        use crate::camera::{Camera, CameraParams};
        let caps = caps_of(chimney_box(0.8, false)).expect("patched");
        let b = crate::mesh::Aabb {
            min: Vec3::new(-2.0, 0.0, -2.0),
            max: Vec3::new(2.0, 1.0, 2.0),
        };
        for (pitch, ortho, facing) in [
            (60.0, false, true),
            (60.0, true, true),
            (-60.0, false, false),
            (-60.0, true, false),
        ] {
            let p = CameraParams {
                pitch_deg: pitch,
                ortho,
                ..Default::default()
            };
            let cam = Camera::frame(b, &p, 100, 100);
            let rects = caps.facing_rects(&cam);
            assert_eq!(!rects.is_empty(), facing, "pitch {pitch} ortho {ortho}");
            // From above, the rectangle holds the projected opening and stays in the viewport.
            for r in rects {
                assert!(
                    r[0] < r[2] && r[1] < r[3] && r[2] <= 100 && r[3] <= 100,
                    "{r:?}"
                );
                assert!((r[2] - r[0]) > 30, "{r:?}");
            }
        }
    }

    #[test]
    fn ear_clipping_covers_simple_polygons_and_refuses_others() {
        let area = |q: &[DVec2], t: &[usize; 3]| (q[t[1]] - q[t[0]]).perp_dot(q[t[2]] - q[t[0]]);
        // A "C": its centre lies outside it, so a fan from the centre would fold.
        let c: Vec<DVec2> = [
            (0.0, 0.0),
            (3.0, 0.0),
            (3.0, 1.0),
            (1.0, 1.0),
            (1.0, 2.0),
            (3.0, 2.0),
            (3.0, 3.0),
            (0.0, 3.0),
        ]
        .map(|(x, y)| DVec2::new(x, y))
        .to_vec();
        let tris = triangulate(&c, &mut { MAX_CLIP_TESTS }).expect("a simple polygon");
        assert_eq!(tris.len(), c.len() - 2);
        assert!(tris.iter().all(|t| area(&c, t) > 0.0));
        let total: f64 = tris.iter().map(|t| 0.5 * area(&c, t)).sum();
        assert!((total - 7.0).abs() < 1e-9, "{total}");
        // Clockwise, or crossing itself: refused.
        let cw: Vec<DVec2> = c.iter().rev().copied().collect();
        assert!(triangulate(&cw, &mut { MAX_CLIP_TESTS }).is_none());
        let bowtie =
            [(0.0, 0.0), (1.0, 1.0), (1.0, 0.0), (0.0, 1.0)].map(|(x, y)| DVec2::new(x, y));
        assert!(triangulate(&bowtie, &mut { MAX_CLIP_TESTS }).is_none());
        // Collinear edges that do not overlap are fine; a vertex on another edge is not.
        assert!(!segments_meet(
            DVec2::ZERO,
            DVec2::X,
            DVec2::new(2.0, 0.0),
            DVec2::new(3.0, 0.0)
        ));
        assert!(segments_meet(
            DVec2::ZERO,
            DVec2::new(2.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0)
        ));
    }

    #[test]
    fn crossing_needs_an_edge_through_the_inside() {
        let t = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let through = [
            DVec3::new(0.2, 0.2, -1.0),
            DVec3::new(0.2, 0.2, 1.0),
            DVec3::new(0.3, 0.3, 1.0),
        ];
        assert!(triangles_cross(&t, &through));
        // Sharing an edge (a neighbour folded up) is no crossing.
        let hinge = [DVec3::ZERO, DVec3::X, DVec3::new(0.5, 0.0, 1.0)];
        assert!(!triangles_cross(&t, &hinge));
        // Touching at a corner only.
        let corner = [
            DVec3::X,
            DVec3::new(2.0, 0.0, 1.0),
            DVec3::new(2.0, 1.0, -1.0),
        ];
        assert!(!triangles_cross(&t, &corner));
    }
}
