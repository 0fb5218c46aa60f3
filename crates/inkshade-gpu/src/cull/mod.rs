//! Culling: which faces the GPU culls and which triangles a frame sends ([`DrawPlan`]).
//!
//! Back faces are culled only where that is exact: the whole mesh beyond the near plane, and
//! the mesh closed, or open with hole patches whose back faces are drawn again inside the
//! rectangles where a hole faces the eye ([`RasterTuning::hole_redraw`]). Under
//! [`RasterTuning::cpu_cull`] the CPU also leaves out, before the GPU sees them, the clusters
//! and triangles that the GPU would cull ([`bounds`]).

pub(crate) mod bounds;

use std::ops::Range;
use std::time::{Duration, Instant};

use glam::Vec3;
use inkshade_core::camera::Camera;

use crate::gpu_mesh::GpuMesh;
use crate::tuning::RasterTuning;
use bounds::{Cluster, Coverage, EyeSide, Facing};

/// Which faces a pipeline culls.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum Cull {
    Off,
    Back,
    /// Draws only back faces: the redraw inside the rectangle where a hole may show them.
    Front,
}

/// Per draw of a mesh ([`GpuMesh::draws`]), the index ranges to draw.
pub(crate) type Ranges = Vec<Vec<Range<u32>>>;

/// Triangles in `ranges`.
fn count(ranges: &Ranges) -> usize {
    ranges.iter().flatten().map(|r| r.len() / 3).sum()
}

/// The smallest pixel rectangle `[x0, y0, x1, y1)` around all of `rects`.
fn union(rects: &[[u32; 4]]) -> [u32; 4] {
    rects.iter().fold([u32::MAX, u32::MAX, 0, 0], |a, r| {
        [
            a[0].min(r[0]),
            a[1].min(r[1]),
            a[2].max(r[2]),
            a[3].max(r[3]),
        ]
    })
}

/// The buffers a [`DrawPlan`] fills, kept from frame to frame for their capacity.
#[derive(Debug, Default)]
pub(crate) struct Scratch {
    indices: Vec<u32>,
    coverage: Coverage,
}

/// A redraw of back faces inside one rectangle, where a hole may show them.
#[derive(Debug)]
pub(crate) struct Redraw {
    /// The pixel rectangle `[x0, y0, x1, y1)`, the draw's scissor.
    pub rect: [u32; 4],
    /// Per draw, the ranges that hold its back faces.
    pub ranges: Ranges,
}

/// What one frame of a mesh draws: which faces the GPU culls, the index ranges of the main
/// draw and of the redraws behind holes, and, when the CPU culls ([`RasterTuning::cpu_cull`]),
/// the copy of the indices those ranges point into (else they point into the mesh's own index
/// buffer).
#[derive(Debug)]
pub(crate) struct DrawPlan {
    /// The faces the main draw culls.
    pub cull: Cull,
    /// Per draw, the ranges of the main draw.
    pub main: Ranges,
    /// The redraws of back faces (empty unless `cull` is [`Cull::Back`]).
    pub redraw: Vec<Redraw>,
    /// Triangles sent to the GPU: in the main draw, and in the redraws.
    pub sent: [usize; 2],
    /// How long choosing the triangles took (the facing and coverage tests, the copy).
    pub time: Duration,
    /// Whether the ranges point into `scratch.indices` rather than the mesh's index buffer.
    copy: bool,
    scratch: Scratch,
}

/// The per-frame tests of a frame that culls on the CPU: how each cluster faces the eye, the
/// side of each triangle's plane, and (when on) which triangles cover a pixel centre.
struct Gather<'a> {
    mesh: &'a GpuMesh,
    camera: &'a Camera,
    /// Whether triangles are chosen on the CPU; if not, every range is a whole draw.
    cpu: bool,
    facing: Vec<Facing>,
    side: EyeSide,
    coverage: Option<&'a Coverage>,
}

impl Gather<'_> {
    fn facing_of(&self, i: usize) -> Facing {
        self.facing.get(i).copied().unwrap_or(Facing::Mixed)
    }

    /// Every draw whole, from the mesh's index buffer.
    fn all(&self) -> Ranges {
        self.mesh
            .draws
            .iter()
            .map(|d| vec![d.indices.clone()])
            .collect()
    }

    /// Appends to `out` the triangles the GPU may draw, in their order: of the clusters that
    /// `keep` accepts, whole clusters that face the right way and the triangles of mixed
    /// clusters that may (see [`EyeSide`]). `front`: the main draw (back faces culled);
    /// otherwise the back faces, for the redraw behind holes. Per draw, its range in `out`.
    fn gather(
        &self,
        out: &mut Vec<u32>,
        front: bool,
        keep: &dyn Fn(usize, &Cluster) -> bool,
    ) -> Ranges {
        if !self.cpu {
            return self.all();
        }
        let mesh = self.mesh;
        mesh.draws
            .iter()
            .map(|d| {
                let start = out.len();
                for i in d.clusters.clone() {
                    let Some(c) = mesh.clusters.get(i) else {
                        continue;
                    };
                    if keep(i, c) {
                        self.side.append(
                            c,
                            self.facing_of(i),
                            front,
                            &mesh.cpu_indices,
                            &mesh.planes,
                            self.coverage,
                            out,
                        );
                    }
                }
                let r = start as u32..out.len() as u32;
                if r.is_empty() { Vec::new() } else { vec![r] }
            })
            .collect()
    }

    /// Per draw, the back faces of the clusters that may lie inside `rect`.
    fn behind(&self, out: &mut Vec<u32>, rect: [u32; 4]) -> Ranges {
        self.gather(out, false, &|i, c| {
            self.facing_of(i) != Facing::Front && c.may_cover(self.camera, rect)
        })
    }
}

impl DrawPlan {
    /// The plan for a `width` x `height` frame of `mesh` seen by `camera` with `samples` per
    /// pixel under `tuning`, filling `scratch` (get it back with [`DrawPlan::take_scratch`]).
    pub fn new(
        mesh: &GpuMesh,
        camera: &Camera,
        (width, height): (u32, u32),
        samples: u32,
        tuning: &RasterTuning,
        scratch: Scratch,
    ) -> DrawPlan {
        let (mut cull, mut rects) = faces(mesh, camera, (width, height), tuning.hole_redraw);
        let start = Instant::now();
        let Scratch {
            indices: mut out,
            mut coverage,
        } = scratch;
        out.clear();
        let cpu = cull == Cull::Back && tuning.cpu_cull;
        // Without MSAA, fragments come only from pixel centres: triangles that cover none are
        // left out as well (see `Coverage`).
        let pixels = cpu && samples == 1 && tuning.coverage_cull;
        if pixels {
            coverage.project(camera.view_proj(), &mesh.cpu_positions, (width, height));
        }
        let g = Gather {
            mesh,
            camera,
            cpu,
            // How each cluster faces the eye, once per frame (only needed when culling).
            facing: if cpu {
                mesh.clusters.iter().map(|c| c.facing(camera)).collect()
            } else {
                Vec::new()
            },
            side: EyeSide::new(camera),
            coverage: pixels.then_some(&coverage),
        };
        let mut main = match cull {
            Cull::Back => g.gather(&mut out, true, &|_, _| true),
            _ => g.all(),
        };
        let main_end = out.len();
        let mut behind: Vec<Ranges> = rects.iter().map(|&r| g.behind(&mut out, r)).collect();
        // A cluster behind several rectangles is sent once per rectangle: one rectangle around
        // them all may send less.
        if rects.len() > 1 {
            let around = union(&rects);
            let mut one_buf = Vec::new();
            let one = g.behind(&mut one_buf, around);
            if count(&one) < behind.iter().map(count).sum::<usize>() {
                out.truncate(main_end);
                let shift = main_end as u32;
                out.extend_from_slice(&one_buf);
                rects = vec![around];
                behind = vec![
                    one.into_iter()
                        .map(|rs| {
                            rs.into_iter()
                                .map(|r| r.start + shift..r.end + shift)
                                .collect()
                        })
                        .collect(),
                ];
            }
        }
        let mut sent = [count(&main), behind.iter().map(count).sum()];
        // The redraw's triangles mostly fall outside its scissor, where they cost only their
        // vertices and set-up, while culling saves rasterizing every back face: it pays unless
        // the redraw sends more than the whole mesh again. Otherwise draw it all once.
        if !rects.is_empty() && sent[0] + sent[1] > 2 * mesh.triangle_count() {
            cull = Cull::Off;
            rects.clear();
            behind.clear();
            main = g.all();
            sent = [count(&main), 0];
        }
        drop(g);
        DrawPlan {
            cull,
            main,
            redraw: rects
                .into_iter()
                .zip(behind)
                .map(|(rect, ranges)| Redraw { rect, ranges })
                .collect(),
            sent,
            time: start.elapsed(),
            copy: cpu && cull == Cull::Back,
            scratch: Scratch {
                indices: out,
                coverage,
            },
        }
    }

    /// The indices to send in place of the mesh's index buffer, when the CPU chose them.
    pub fn indices(&self) -> Option<&[u32]> {
        self.copy.then_some(self.scratch.indices.as_slice())
    }

    /// The rectangles where back faces are drawn again.
    pub fn rects(&self) -> Vec<[u32; 4]> {
        self.redraw.iter().map(|r| r.rect).collect()
    }

    /// The buffers, for the next frame's plan, once [`DrawPlan::indices`] has been sent.
    pub fn take_scratch(&mut self) -> Scratch {
        self.copy = false;
        std::mem::take(&mut self.scratch)
    }
}

/// Which faces a frame of `mesh` culls, and the rectangles where it draws back faces again
/// (only with `hole_redraw`; without it, open meshes are not culled).
fn faces(
    mesh: &GpuMesh,
    camera: &Camera,
    (width, height): (u32, u32),
    hole_redraw: bool,
) -> (Cull, Vec<[u32; 4]>) {
    /// More rectangles than this are merged into their bounding rectangle.
    const MAX_RECTS: usize = 8;
    if !wholly_beyond_near(mesh, camera) {
        return (Cull::Off, Vec::new());
    }
    if mesh.is_closed() {
        return (Cull::Back, Vec::new());
    }
    let Some(caps) = mesh.hole_caps().filter(|_| hole_redraw) else {
        return (Cull::Off, Vec::new());
    };
    let mut rects: Vec<[u32; 4]> = caps
        .facing_rects(camera)
        .into_iter()
        .map(|[x0, y0, x1, y1]| [x0, y0, x1.min(width), y1.min(height)])
        .filter(|r| r[0] < r[2] && r[1] < r[3])
        .collect();
    if rects.len() > MAX_RECTS {
        rects = vec![union(&rects)];
    }
    let area: u64 = rects
        .iter()
        .map(|r| u64::from(r[2] - r[0]) * u64::from(r[3] - r[1]))
        .sum();
    // Redrawing most of the image would cost more than culling saves.
    if 4 * area > u64::from(width) * u64::from(height) {
        (Cull::Off, Vec::new())
    } else {
        (Cull::Back, rects)
    }
}

/// Whether all of `mesh` lies beyond `camera`'s near plane (and so in front of the eye): then
/// back-face culling of a closed mesh is exact. Either bound may prove it: the tight sphere
/// around the vertices (what the CLI frames, so the near plane sits just inside the box's own
/// sphere) or the eight corners of the bounding box.
fn wholly_beyond_near(mesh: &GpuMesh, camera: &Camera) -> bool {
    let Some(b) = mesh.bounds() else {
        return false;
    };
    // View space looks down -Z: depth is -z.
    let depth = |p: Vec3| -camera.view.transform_point3(p).z;
    let beyond = |d: f32| d.is_finite() && d > camera.near;
    let (center, radius) = mesh
        .bounding_sphere()
        .unwrap_or((b.center(), 0.5 * b.diagonal()));
    if beyond(depth(center) - radius) {
        return true;
    }
    (0..8).all(|i| {
        let pick = |bit: u32, lo: f32, hi: f32| if i & bit == 0 { lo } else { hi };
        beyond(depth(Vec3::new(
            pick(1, b.min.x, b.max.x),
            pick(2, b.min.y, b.max.y),
            pick(4, b.min.z, b.max.z),
        )))
    })
}
