//! [`CurveExtractor`]: the per-frame extraction of the face-crossing line families (contours,
//! suggestive contours, ridges, valleys, intersections), chained and appended to a
//! [`StrokeSet`] after the mesh-edge lines.
//!
//! Per mesh state ([`Topology::generation`]) it keeps the welded faces, the vertex normals, the
//! curvature (computed on first use by a family that needs it) and the view-independent
//! segments (ridges, valleys, intersections); per frame it computes only the view-dependent
//! fields and their zero sets.

use std::time::{Duration, Instant};

use glam::Vec3;

use super::chain::StrokeSet;
use super::contour::{CONTOUR_LIFT, contour_function, zero_set};
use super::curves::{CurveChainer, CurveSegment};
use super::intersection::intersection_segments;
use super::ridges::ridge_segments;
use super::suggestive::{RadialFields, suggestive_segments};
use super::{LineKinds, LineOptions, LinesError, Viewpoint, check_topology};
use crate::bvh::Bvh;
use crate::curvature::{Curvature, welded_faces};
use crate::lines::welded_vertex_normals;
use crate::mesh::Mesh;
use crate::topology::{Generation, Topology};
use crate::visibility::scene_diagonal;

/// What the cached data were built from.
type MeshKey = (Generation, usize, usize, usize);

fn mesh_key(mesh: &Mesh, topo: &Topology) -> MeshKey {
    (
        topo.generation,
        mesh.indices.len(),
        topo.welded_positions.len(),
        topo.edges.len(),
    )
}

/// What the last [`CurveExtractor::extract`] found.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CurveStats {
    /// Segments per family, in the order contour, suggestive, ridge, valley, intersection.
    pub segments: [usize; 5],
    /// Time of the last curvature computation (zero until one is needed).
    pub curvature_time: Duration,
    /// Time of the last intersection computation (zero until one is needed).
    pub intersection_time: Duration,
}

/// Reusable extractor of the face-crossing line families (see the module docs).
#[derive(Debug, Default)]
pub struct CurveExtractor {
    key: Option<MeshKey>,
    faces: Vec<[u32; 3]>,
    normals: Vec<Vec3>,
    diagonal: f32,
    curvature: Option<Curvature>,
    /// Ridge / valley segments and the (valley, threshold bits) they were made with.
    ridges: [Option<(u32, Vec<CurveSegment>)>; 2],
    intersections: Option<Vec<CurveSegment>>,
    g: Vec<f32>,
    fields: RadialFields,
    segs: Vec<CurveSegment>,
    chainer: CurveChainer,
    stats: CurveStats,
}

impl CurveExtractor {
    /// An empty extractor.
    pub fn new() -> Self {
        Self::default()
    }

    fn refresh(&mut self, mesh: &Mesh, topo: &Topology) -> Result<(), LinesError> {
        let key = mesh_key(mesh, topo);
        if self.key == Some(key) {
            return Ok(());
        }
        check_topology(mesh, topo)?;
        if topo.face_edges.len() != mesh.indices.len()
            || topo
                .edges
                .iter()
                .flatten()
                .any(|&v| v as usize >= topo.welded_positions.len())
        {
            return Err(LinesError::TopologyMismatch(format!(
                "{} face edge triples for {} triangles, or an edge names a missing vertex",
                topo.face_edges.len(),
                mesh.indices.len()
            )));
        }
        self.faces = welded_faces(mesh, topo);
        welded_vertex_normals(mesh, topo, &mut self.normals);
        self.diagonal = scene_diagonal(&topo.welded_positions);
        self.curvature = None;
        self.ridges = [None, None];
        self.intersections = None;
        self.stats = CurveStats::default();
        self.key = Some(key);
        Ok(())
    }

    /// The curvature of the mesh (computed on first use per mesh state).
    ///
    /// # Errors
    /// [`LinesError::TopologyMismatch`] when `topo` was not built for `mesh`.
    pub fn curvature(&mut self, mesh: &Mesh, topo: &Topology) -> Result<&Curvature, LinesError> {
        self.refresh(mesh, topo)?;
        Ok(self.curvature_cached(mesh, topo))
    }

    fn curvature_cached(&mut self, mesh: &Mesh, topo: &Topology) -> &Curvature {
        if self.curvature.is_none() {
            let t = Instant::now();
            self.curvature = Some(Curvature::compute(mesh, topo));
            self.stats.curvature_time = t.elapsed();
        }
        self.curvature.get_or_insert_with(Curvature::default)
    }

    /// The statistics of the last extraction.
    pub fn stats(&self) -> CurveStats {
        self.stats
    }

    /// Extracts the enabled face-crossing families of `opts.types` for `view`, chains each and
    /// appends the strokes to `out` (after whatever it holds). `bvh` is needed only for
    /// intersections (without it they are skipped).
    ///
    /// # Errors
    /// [`LinesError::TopologyMismatch`] when `topo` was not built for `mesh`.
    pub fn extract(
        &mut self,
        mesh: &Mesh,
        topo: &Topology,
        bvh: Option<&Bvh>,
        view: &Viewpoint,
        opts: &LineOptions,
        out: &mut StrokeSet,
    ) -> Result<(), LinesError> {
        let mask = opts.types.mask().intersection(LineKinds::CURVE_TYPES);
        self.stats.segments = [0; 5];
        if mask.is_empty() {
            return Ok(());
        }
        self.refresh(mesh, topo)?;
        let d = if self.diagonal > 0.0 {
            self.diagonal
        } else {
            1.0
        };
        if opts.types.contour {
            contour_function(topo, &self.normals, view, &mut self.g);
            self.segs.clear();
            zero_set(
                &self.faces,
                topo,
                &self.normals,
                &self.g,
                CONTOUR_LIFT,
                |_, _| true,
                &mut self.segs,
            );
            self.stats.segments[0] = self.segs.len();
            self.chainer.chain(&self.segs, LineKinds::CONTOUR, out);
        }
        if opts.types.suggestive {
            self.curvature_cached(mesh, topo);
            let curv = self.curvature.as_ref().expect("computed above");
            let tau = finite_or(
                opts.suggestive_threshold,
                super::suggestive::DEFAULT_THRESHOLD,
            );
            self.segs.clear();
            suggestive_segments(
                &self.faces,
                topo,
                curv,
                view,
                tau / (d * d),
                &mut self.fields,
                &mut self.segs,
            );
            self.stats.segments[1] = self.segs.len();
            self.chainer.chain(&self.segs, LineKinds::SUGGESTIVE, out);
        }
        for (slot, on, kind) in [
            (0usize, opts.types.ridge, LineKinds::RIDGE),
            (1, opts.types.valley, LineKinds::VALLEY),
        ] {
            if !on {
                continue;
            }
            let tau = finite_or(opts.ridge_threshold, super::ridges::DEFAULT_THRESHOLD);
            let bits = tau.to_bits();
            if self.ridges[slot].as_ref().is_none_or(|(b, _)| *b != bits) {
                self.curvature_cached(mesh, topo);
                let curv = self.curvature.as_ref().expect("computed above");
                let mut segs = Vec::new();
                ridge_segments(&self.faces, topo, curv, slot == 1, tau / d, &mut segs);
                self.ridges[slot] = Some((bits, segs));
            }
            if let Some((_, segs)) = &self.ridges[slot] {
                self.stats.segments[2 + slot] = segs.len();
                self.chainer.chain(segs, kind, out);
            }
        }
        if opts.types.intersection
            && let Some(bvh) = bvh
        {
            if self.intersections.is_none() {
                let t = Instant::now();
                let mut segs = Vec::new();
                intersection_segments(mesh, topo, bvh, &self.normals, &mut segs);
                self.intersections = Some(segs);
                self.stats.intersection_time = t.elapsed();
            }
            if let Some(segs) = &self.intersections {
                self.stats.segments[4] = segs.len();
                self.chainer.chain(segs, LineKinds::INTERSECTION, out);
            }
        }
        Ok(())
    }
}

fn finite_or(x: f32, default: f32) -> f32 {
    if x.is_finite() && x >= 0.0 {
        x
    } else {
        default
    }
}
