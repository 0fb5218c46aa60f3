//! Clusters of consecutive triangles, culled on the CPU before they reach the GPU.
//!
//! The index buffer keeps each material's triangles in Morton order, so runs of
//! [`CLUSTER_TRIANGLES`] consecutive triangles are compact patches of surface. Each cluster keeps
//! a bounding sphere and a cone that holds the normals of its triangles. From the eye, a cluster
//! whose every triangle faces away needs no draw when back faces are culled; one whose every
//! triangle faces the eye needs none when only back faces are drawn (the redraw behind holes).
//!
//! A software rasterizer shades vertices and sets up triangles on one thread, so triangles that
//! the GPU would cull still cost that thread their share: skipping whole clusters saves it. The
//! tests are conservative: a cluster is skipped only when every point and normal in its bounds
//! agrees, with a margin, so no triangle that the GPU would draw is lost.
//!
//! On a bumpy scanned surface most clusters are [`Facing::Mixed`] (the bunny's 64-triangle
//! patches sent about 75% of its triangles). Their triangles are then tested one by one against
//! their planes ([`planes`], [`EyeSide`]), and the renderer sends a copy of the indices that
//! remain, in their order: the bunny sends about 39,000 of its 69,451 triangles, armadillo-loop1
//! 635,660 of 1,383,776 (975,904 with whole clusters only).
//!
//! A dense mesh seen small has many triangles that cover no pixel centre at all: they make no
//! fragment, yet cost their set-up. On a software rasterizer, single-sampled frames also drop
//! those ([`Coverage`]): armadillo-loop1 at 960x720 then sends about a tenth of its front
//! faces.

use std::ops::Range;

use glam::{Mat4, Vec2, Vec3, Vec4};
use inkshade_core::camera::Camera;
use rayon::prelude::*;

/// Triangles per cluster.
pub(crate) const CLUSTER_TRIANGLES: usize = 64;

/// A run of triangles with bounds on their positions and normals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Cluster {
    /// The run's indices in the index buffer.
    pub first: u32,
    pub count: u32,
    pub center: Vec3,
    pub radius: f32,
    /// The bounding box of the run's vertices.
    pub lo: Vec3,
    pub hi: Vec3,
    /// Axis of the normal cone, and the cosine and sine of its half-angle. A cone of
    /// 90° or more (`cos <= 0`) bounds nothing.
    pub axis: Vec3,
    pub cos: f32,
    pub sin: f32,
}

/// Which way all of a cluster's triangles face.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Facing {
    Front,
    Back,
    Mixed,
}

impl Cluster {
    /// How the cluster's triangles face `camera`'s eye.
    pub fn facing(&self, camera: &Camera) -> Facing {
        /// Slack on the cosines: about 0.06°.
        const MARGIN: f32 = 1e-3;
        if self.cos.is_nan() || self.cos <= 0.0 {
            return Facing::Mixed;
        }
        let (dir, slack) = if camera.ortho {
            ((camera.eye - camera.target).normalize_or_zero(), 0.0)
        } else {
            let d = camera.eye - self.center;
            let len = d.length();
            if len.is_nan() || len <= self.radius {
                return Facing::Mixed;
            }
            (d / len, self.radius / len)
        };
        if dir == Vec3::ZERO {
            return Facing::Mixed;
        }
        let cos_phi = self.axis.dot(dir).clamp(-1.0, 1.0);
        let sin_phi = (1.0 - cos_phi * cos_phi).max(0.0).sqrt();
        // n·dir over the cone: at most cos(max(φ - θ, 0)), at least cos(min(φ + θ, π)).
        let most = if cos_phi >= self.cos {
            1.0
        } else {
            cos_phi * self.cos + sin_phi * self.sin
        };
        let least = if cos_phi <= -self.cos {
            -1.0
        } else {
            cos_phi * self.cos - sin_phi * self.sin
        };
        // n·(eye - p) = |d| (n·dir) + n·(center - p), and |n·(center - p)| <= radius.
        if most < -slack - MARGIN {
            Facing::Back
        } else if least > slack + MARGIN {
            Facing::Front
        } else {
            Facing::Mixed
        }
    }

    /// Whether the cluster's bounding box may cover part of the pixel rectangle
    /// `[x0, y0, x1, y1)` of `camera`'s viewport.
    pub fn may_cover(&self, camera: &Camera, rect: [u32; 4]) -> bool {
        let vp = camera.view_proj();
        let size = camera.viewport.as_vec2();
        let (mut lo, mut hi) = (glam::Vec2::INFINITY, glam::Vec2::NEG_INFINITY);
        for i in 0..8 {
            let pick = |bit: u32, lo: f32, hi: f32| if i & bit == 0 { lo } else { hi };
            let p = Vec3::new(
                pick(1, self.lo.x, self.hi.x),
                pick(2, self.lo.y, self.hi.y),
                pick(4, self.lo.z, self.hi.z),
            );
            let c = vp * p.extend(1.0);
            if c.w.is_nan() || c.w <= 0.0 {
                return true;
            }
            let px = glam::Vec2::new(0.5 * (c.x / c.w + 1.0), 0.5 * (1.0 - c.y / c.w)) * size;
            lo = lo.min(px);
            hi = hi.max(px);
        }
        let [x0, y0, x1, y1] = rect.map(|v| v as f32);
        !(hi.x < x0 - 1.0 || lo.x > x1 + 1.0 || hi.y < y0 - 1.0 || lo.y > y1 + 1.0)
    }
}

/// Splits `range` of `indices` (whole triangles) into clusters with their bounds.
pub(crate) fn build(positions: &[Vec3], indices: &[u32], range: Range<u32>) -> Vec<Cluster> {
    let (start, end) = (
        range.start as usize,
        (range.end as usize).min(indices.len()),
    );
    if start >= end {
        return Vec::new();
    }
    let step = 3 * CLUSTER_TRIANGLES;
    indices[start..end]
        .par_chunks(step)
        .enumerate()
        .map(|(k, chunk)| {
            let first = (start + k * step) as u32;
            let corner = |i: u32| positions.get(i as usize).copied().unwrap_or(Vec3::ZERO);
            let (mut lo, mut hi) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
            let mut normals = Vec::with_capacity(chunk.len() / 3);
            let mut degenerate = false;
            for t in chunk.chunks_exact(3) {
                let [a, b, c] = [corner(t[0]), corner(t[1]), corner(t[2])];
                lo = lo.min(a).min(b).min(c);
                hi = hi.max(a).max(b).max(c);
                let n = (b - a).cross(c - a).normalize_or_zero();
                degenerate |= n == Vec3::ZERO;
                normals.push(n);
            }
            let center = 0.5 * (lo + hi);
            let mut radius = 0.0f32;
            for &i in chunk {
                radius = radius.max(corner(i).distance(center));
            }
            // Room for rounding in the GPU's transform.
            radius = radius * (1.0 + 1e-5) + 1e-7 * center.abs().max_element();
            let axis = normals.iter().copied().sum::<Vec3>().normalize_or_zero();
            let cos = if degenerate || axis == Vec3::ZERO {
                -1.0
            } else {
                normals.iter().map(|n| n.dot(axis)).fold(1.0f32, f32::min)
            };
            let cos = if center.is_finite() && radius.is_finite() {
                cos
            } else {
                -1.0
            };
            Cluster {
                first,
                count: chunk.len() as u32,
                center,
                radius,
                lo,
                hi,
                axis,
                cos,
                sin: (1.0 - cos * cos).max(0.0).sqrt(),
            }
        })
        .collect()
}

/// Each triangle's plane, in index-buffer order: the unit normal `n` of `(b - a) × (c - a)`
/// and `n·a` (the eye sees the front of a counter-clockwise triangle where `n·eye > n·a`).
/// Degenerate triangles get NaN, which [`EyeSide`] never drops.
pub(crate) fn planes(positions: &[Vec3], indices: &[u32]) -> Vec<Vec4> {
    indices
        .par_chunks_exact(3)
        .map(|t| {
            let corner = |i: u32| positions.get(i as usize).copied().unwrap_or(Vec3::NAN);
            let [a, b, c] = [corner(t[0]), corner(t[1]), corner(t[2])];
            let n = (b - a).cross(c - a);
            let len = n.length();
            if len > 0.0 && len.is_finite() {
                let n = n / len;
                n.extend(n.dot(a))
            } else {
                Vec4::NAN
            }
        })
        .collect()
}

/// Which side of each triangle's plane the eye is on, for the triangles of a
/// [`Facing::Mixed`] cluster: the per-triangle refinement of [`Cluster::facing`].
///
/// The GPU culls by the sign of a triangle's area on screen, which for a triangle beyond the
/// near plane is the sign of `n·(eye - a)`. The test keeps a margin of
/// [`EyeSide::MARGIN`] radians (times the distance) on the side that keeps triangles, so
/// rounding in the GPU's transform and its sub-pixel snapping cannot turn a dropped triangle
/// into one it would have drawn.
pub(crate) struct EyeSide {
    eye: Vec3,
    /// Unit direction toward the eye, for an orthographic camera.
    ortho: Option<Vec3>,
}

impl EyeSide {
    /// Slack, as a fraction of the eye's distance: about 0.6°.
    const MARGIN: f32 = 1e-2;

    pub fn new(camera: &Camera) -> EyeSide {
        EyeSide {
            eye: camera.eye,
            ortho: camera
                .ortho
                .then(|| (camera.eye - camera.target).normalize_or_zero()),
        }
    }

    /// `(side, slack)` for the triangles of `cluster`: a triangle with plane `p` certainly
    /// faces away when `side(p) < -slack` and certainly faces the eye when `side(p) > slack`.
    fn bounds(&self, cluster: &Cluster) -> (Vec4, f32) {
        match self.ortho {
            Some(dir) => (dir.extend(0.0), Self::MARGIN),
            None => {
                let far = self.eye.distance(cluster.center) + cluster.radius;
                (self.eye.extend(-1.0), Self::MARGIN * far)
            }
        }
    }

    /// Appends to `out` the indices of `cluster`'s triangles that the GPU may draw when it
    /// culls back faces (`front`) or front faces (`!front`), in their order. With `coverage`,
    /// triangles that cover no pixel centre are left out too.
    #[allow(
        clippy::too_many_arguments,
        reason = "the renderer's one call site passes the mesh's parts"
    )]
    pub fn append(
        &self,
        cluster: &Cluster,
        facing: Facing,
        front: bool,
        indices: &[u32],
        planes: &[Vec4],
        coverage: Option<&Coverage>,
        out: &mut Vec<u32>,
    ) {
        let first = cluster.first as usize;
        let end = (first + cluster.count as usize).min(indices.len());
        let Some(tris) = indices.get(first..end) else {
            return;
        };
        let covers = |t: &[u32]| coverage.is_none_or(|c| c.may_cover(t));
        match (facing, front) {
            (Facing::Back, true) | (Facing::Front, false) => {}
            (Facing::Front, true) | (Facing::Back, false) => match coverage {
                None => out.extend_from_slice(tris),
                Some(_) => {
                    for t in tris.chunks_exact(3).filter(|t| covers(t)) {
                        out.extend_from_slice(t);
                    }
                }
            },
            (Facing::Mixed, _) => {
                let (v, slack) = self.bounds(cluster);
                let t0 = first / 3;
                for (k, t) in tris.chunks_exact(3).enumerate() {
                    // NaN (a degenerate triangle, or no plane) compares false: kept.
                    let side = planes.get(t0 + k).map_or(f32::NAN, |p| p.dot(v));
                    let drop = if front { side < -slack } else { side > slack };
                    if !drop && covers(t) {
                        out.extend_from_slice(t);
                    }
                }
            }
        }
    }
}

/// Which triangles may cover a pixel centre of a single-sampled frame: the only points where a
/// rasterizer makes fragments without MSAA. A triangle that covers none makes no fragment and
/// writes no depth, so leaving it out changes no pixel; on a software rasterizer it saves the
/// triangle's vertex work and set-up, which for sub-pixel triangles is nearly all of its cost.
///
/// The vertices are projected once per frame as the GPU does (`view_proj`, the perspective
/// divide, the viewport transform). The GPU snaps them to a sub-pixel grid (1/256 pixel on
/// lavapipe) and rounds differently, so every test keeps [`Coverage::MARGIN`] of slack on the
/// side that keeps triangles: a centre closer than that to a triangle counts as covered.
/// Vertices behind the eye or not finite make their triangles kept.
#[derive(Debug, Default)]
pub(crate) struct Coverage {
    /// Each vertex in framebuffer pixels (`x` right, `y` down), NaN where unknown.
    screen: Vec<Vec2>,
    /// The frame's size in pixels.
    size: Vec2,
}

impl Coverage {
    /// Slack in pixels: 4 of lavapipe's 1/256-pixel snapping steps.
    pub const MARGIN: f32 = 1.0 / 64.0;
    /// Triangles with more candidate centres in their bounding box than this are kept
    /// without testing (they almost always cover one, and the test would cost more).
    const MAX_CANDIDATES: i64 = 16;
    /// Triangles larger than this, in square pixels, are kept without testing.
    const KEEP_AREA: f32 = 1.5;

    /// Projects `positions` for a `width` x `height` frame seen through `view_proj`, reusing
    /// the buffer.
    pub fn project(&mut self, view_proj: Mat4, positions: &[Vec3], (width, height): (u32, u32)) {
        let size = Vec2::new(width as f32, height as f32);
        self.size = size;
        self.screen.clear();
        positions
            .par_iter()
            .map(|p| {
                let clip = view_proj * p.extend(1.0);
                if clip.w > 0.0 && clip.is_finite() {
                    let ndc = clip.truncate().truncate() / clip.w;
                    Vec2::new((ndc.x + 1.0) * 0.5 * size.x, (1.0 - ndc.y) * 0.5 * size.y)
                } else {
                    Vec2::NAN
                }
            })
            .collect_into_vec(&mut self.screen);
    }

    /// Whether triangle `t` (three vertex indices) may cover a pixel centre inside the frame.
    /// False only when it certainly covers none.
    pub fn may_cover(&self, t: &[u32]) -> bool {
        let corner = |k: usize| {
            t.get(k)
                .and_then(|&i| self.screen.get(i as usize))
                .copied()
                .unwrap_or(Vec2::NAN)
        };
        let [a, b, c] = [corner(0), corner(1), corner(2)];
        if !(a.is_finite() && b.is_finite() && c.is_finite()) {
            return true;
        }
        let m = Self::MARGIN;
        let area = (b - a).perp_dot(c - a);
        // Twice the area in square pixels. Keeping is always safe: a triangle of more than
        // KEEP_AREA nearly always covers a centre, so it is kept untested.
        if area.abs() > 2.0 * Self::KEEP_AREA {
            return true;
        }
        // Pixel centres k + 0.5 in the bounding box (grown by the margin), inside the frame:
        // columns lo.x..=hi.x, rows lo.y..=hi.y. Integer conversions instead of ceil and floor
        // (library calls without SSE 4.1), valid because the range is clamped to the frame.
        let first = |v: f32| {
            if v > 0.0 {
                let t = v as i64;
                t + i64::from((t as f32) < v)
            } else {
                0
            }
        };
        let last = |v: f32, size: f32| {
            if v >= 0.0 {
                (v as i64).min(size as i64 - 1)
            } else {
                -1
            }
        };
        let (lo, hi) = (a.min(b).min(c) - m - 0.5, a.max(b).max(c) + m - 0.5);
        let (x0, y0) = (first(lo.x), first(lo.y));
        let (nx, ny) = (
            last(hi.x, self.size.x) - x0 + 1,
            last(hi.y, self.size.y) - y0 + 1,
        );
        if nx < 1 || ny < 1 {
            return false;
        }
        if nx * ny > Self::MAX_CANDIDATES || area == 0.0 {
            // Many centres to try; or degenerate here, but snapping may give it an area.
            return true;
        }
        // A centre p is outside edge (o, d) by more than the margin where the edge function
        // e = d × (p - o), positive inside, has e < 0 and e² > m² |d|² (no square roots).
        let s = area.signum();
        let edges = [(a, b), (b, c), (c, a)].map(|(o, q)| {
            let d = (q - o) * s;
            (o, d, m * m * d.length_squared())
        });
        let outside = |p: Vec2| {
            edges.iter().any(|&(o, d, limit)| {
                let e = d.perp_dot(p - o);
                e < 0.0 && e * e > limit
            })
        };
        for y in y0..y0 + ny {
            for x in x0..x0 + nx {
                if !outside(Vec2::new(x as f32 + 0.5, y as f32 + 0.5)) {
                    return true;
                }
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use inkshade_core::camera::CameraParams;
    use inkshade_core::mesh::Aabb;

    fn camera(ortho: bool, yaw: f32) -> Camera {
        let b = Aabb {
            min: Vec3::splat(-1.0),
            max: Vec3::splat(1.0),
        };
        let p = {
            let mut o = CameraParams::default();
            o.ortho = ortho;
            o.yaw_deg = yaw;
            o
        };
        Camera::frame(b, &p, 64, 64)
    }

    /// A small flat square of two triangles at `z`, facing `+z` (toward a yaw-0 eye).
    fn square(z: f32, flip: bool) -> (Vec<Vec3>, Vec<u32>) {
        let p = vec![
            Vec3::new(-0.1, -0.1, z),
            Vec3::new(0.1, -0.1, z),
            Vec3::new(0.1, 0.1, z),
            Vec3::new(-0.1, 0.1, z),
        ];
        let i = if flip {
            vec![0, 2, 1, 0, 3, 2]
        } else {
            vec![0, 1, 2, 0, 2, 3]
        };
        (p, i)
    }

    #[test]
    fn flat_patches_face_the_way_their_winding_says() {
        for ortho in [false, true] {
            let (p, i) = square(0.5, false);
            let c = build(&p, &i, 0..6)[0];
            assert_eq!(c.facing(&camera(ortho, 0.0)), Facing::Front);
            assert_eq!(c.facing(&camera(ortho, 180.0)), Facing::Back);
            // From the side, the eye is behind the plane z = 0.5 (perspective), or it is seen
            // exactly edge-on (orthographic: undecided).
            let side = if ortho { Facing::Mixed } else { Facing::Back };
            assert_eq!(c.facing(&camera(ortho, 90.0)), side);
            // In the plane z = 0 with the eye: edge-on either way.
            let (p0, i0) = square(0.0, false);
            let c0 = build(&p0, &i0, 0..6)[0];
            assert_eq!(c0.facing(&camera(ortho, 90.0)), Facing::Mixed);
            let (p, i) = square(0.5, true);
            let c = build(&p, &i, 0..6)[0];
            assert_eq!(c.facing(&camera(ortho, 0.0)), Facing::Back);
        }
    }

    #[test]
    fn a_sharply_folded_cluster_faces_no_one_way() {
        // Two triangles folded nearly flat onto each other: normals about 177° apart.
        let p = vec![
            Vec3::new(0.0, -0.1, 0.0),
            Vec3::new(0.0, 0.1, 0.0),
            Vec3::new(0.2, 0.0, 0.0),
            Vec3::new(0.2, 0.0, -0.01),
        ];
        let i = vec![0, 2, 1, 0, 1, 3];
        let c = build(&p, &i, 0..6)[0];
        for yaw in [0.0, 90.0, 180.0, 270.0] {
            assert_eq!(c.facing(&camera(false, yaw)), Facing::Mixed, "{yaw}");
        }
    }

    /// Twice the signed area in NDC of triangle `t` as `camera` projects it: positive for a
    /// triangle the GPU (counter-clockwise front faces) draws with back faces culled.
    fn ndc_area(camera: &Camera, p: &[Vec3], t: &[u32]) -> f32 {
        let vp = camera.view_proj();
        let q: Vec<glam::Vec2> = t
            .iter()
            .map(|&i| {
                let c = vp * p[i as usize].extend(1.0);
                glam::Vec2::new(c.x / c.w, c.y / c.w)
            })
            .collect();
        (q[1] - q[0]).perp_dot(q[2] - q[0])
    }

    /// A [`Coverage`] over a 4x4-pixel frame with these vertices (in pixels).
    fn coverage(screen: &[[f32; 2]]) -> Coverage {
        Coverage {
            screen: screen.iter().map(|&p| Vec2::from(p)).collect(),
            size: Vec2::splat(4.0),
        }
    }

    #[test]
    fn only_triangles_clear_of_every_pixel_centre_are_dropped() {
        let m = Coverage::MARGIN;
        let cases: [(&str, [[f32; 2]; 3], bool); 9] = [
            (
                "between centres",
                [[1.6, 1.6], [2.4, 1.6], [1.6, 2.4]],
                false,
            ),
            (
                "around a centre",
                [[1.2, 1.2], [2.0, 1.3], [1.3, 2.0]],
                true,
            ),
            (
                "clockwise around it",
                [[1.2, 1.2], [1.3, 2.0], [2.0, 1.3]],
                true,
            ),
            // The bounding box holds the centre (1.5, 1.5), the triangle does not.
            ("box only", [[1.0, 1.0], [1.9, 1.0], [1.0, 1.9]], false),
            (
                "edge just short",
                [[1.5 + 2.0 * m, 1.0], [1.5 + 2.0 * m, 2.0], [2.2, 1.5]],
                false,
            ),
            (
                "edge within the margin",
                [[1.5 + 0.5 * m, 1.0], [1.5 + 0.5 * m, 2.0], [2.2, 1.5]],
                true,
            ),
            (
                "outside the frame",
                [[4.6, 1.0], [5.0, 1.0], [4.6, 3.0]],
                false,
            ),
            ("a sliver", [[0.0, 0.5], [4.0, 0.5], [2.0, 0.5]], true),
            ("big", [[-10.0, -10.0], [30.0, -10.0], [-10.0, 30.0]], true),
        ];
        for (what, tri, want) in cases {
            let c = coverage(&tri);
            assert_eq!(c.may_cover(&[0, 1, 2]), want, "{what}");
        }
        // Unknown corners (behind the eye, or a bad index) keep the triangle.
        let c = coverage(&[[1.6, 1.6], [2.4, 1.6], [f32::NAN, 2.4]]);
        assert!(c.may_cover(&[0, 1, 2]));
        let c = coverage(&[[1.6, 1.6], [2.4, 1.6], [1.6, 2.4]]);
        assert!(c.may_cover(&[0, 1, 7]));
    }

    #[test]
    fn the_eye_test_keeps_every_triangle_the_gpu_draws() {
        // A bumpy closed blob of many small triangles, in clusters; from many sides, for
        // both cameras, nothing the GPU would draw may be dropped, and most back faces go.
        let mesh = inkshade_core::procedural::blob(24);
        let p: Vec<Vec3> = mesh.positions.clone();
        let idx: Vec<u32> = mesh.indices.iter().flatten().copied().collect();
        let planes = planes(&p, &idx);
        let clusters = build(&p, &idx, 0..idx.len() as u32);
        for ortho in [false, true] {
            for k in 0..12 {
                let params = {
                    let mut o = CameraParams::default();
                    o.ortho = ortho;
                    o.yaw_deg = k as f32 * 31.0;
                    o.pitch_deg = (k as f32 * 47.0) % 170.0 - 85.0;
                    o
                };
                let b = mesh.bounds().expect("bounds");
                let cam = Camera::frame(b, &params, 256, 256);
                let side = EyeSide::new(&cam);
                for front in [true, false] {
                    let mut kept = Vec::new();
                    let (mut sent, mut wanted) = (0, 0);
                    for c in &clusters {
                        let before = kept.len();
                        side.append(c, c.facing(&cam), front, &idx, &planes, None, &mut kept);
                        sent += (kept.len() - before) / 3;
                        let tris = &idx[c.first as usize..(c.first + c.count) as usize];
                        for t in tris.chunks_exact(3) {
                            let area = ndc_area(&cam, &p, t);
                            let drawn = if front { area > 0.0 } else { area < 0.0 };
                            wanted += usize::from(drawn);
                            if drawn {
                                assert!(
                                    kept.chunks_exact(3).skip(before / 3).any(|k| k == t),
                                    "ortho {ortho} view {k} front {front}: dropped {t:?} \
                                     (area {area})"
                                );
                            }
                        }
                    }
                    // Only a thin band around the outline is sent needlessly.
                    assert!(
                        sent as f32 <= 1.15 * wanted as f32,
                        "ortho {ortho} view {k} front {front}: sent {sent}, wanted {wanted}"
                    );
                }
            }
        }
    }
}
