//! The brute-force reference passes: every face and every edge tested by the plain rule of
//! the [`lines`](super) docs, sequentially. [`LineExtractor`](super::LineExtractor) must return
//! exactly what they return; the tests and benchmarks compare against them.

use glam::Vec3;

use super::{
    LineKinds, LineOptions, LinesError, Viewpoint, check_topology, face_centroid, face_plane,
    faces_of, facing_code, grazing_threshold, is_silhouette, plane_distance, view_vector,
};
use crate::mesh::Mesh;
use crate::topology::Topology;

/// The silhouette edges for `view` (sorted edge ids), by the plain rule: the facing of every
/// face, then every edge's faces compared (see the [`lines`](super) docs). Sequential and
/// allocating; [`LineExtractor::extract`](super::LineExtractor::extract) returns exactly these
/// edges (as [`LineKinds::SILHOUETTE`]) much faster. Meant as a reference for tests and benchmarks.
///
/// Face `f` with normal `N = topo.face_normals[f]` and first corner `p` has the plane
/// `(N, w)`, `w = -N·p` (`f32`, `N·p` summed x, y, z in order); it is "neither" when `N` is
/// zero or not finite, or `p` is not finite. For the view `(v, s)` — `(eye, 1)` or
/// `(dir_to_eye, 0)` — its facing value is `d = (N.x v.x + N.z v.z) + (N.y v.y + w s)`, rounded
/// in `f32` in exactly that order (that of glam's SSE2 `Vec4::dot`, which the extraction used
/// before it was clustered): front when `d > 0`, back when `d <= 0`, neither when NaN.
///
/// # Errors
/// [`LinesError::TopologyMismatch`] when `topo` was not built for `mesh`.
pub fn brute_force_silhouettes(
    mesh: &Mesh,
    topo: &Topology,
    view: &Viewpoint,
) -> Result<Vec<u32>, LinesError> {
    check_topology(mesh, topo)?;
    let q = view_vector(view);
    let codes: Vec<u64> = (0..mesh.indices.len())
        .map(|f| facing_code(face_plane(mesh, topo, f), q))
        .collect();
    Ok((0..topo.edges.len())
        .filter(|&e| is_silhouette(topo, &codes, e))
        .map(|e| e as u32)
        .collect())
}

/// [`brute_force_silhouettes`] with the facing hysteresis of
/// [`LineOptions::facing_hysteresis_deg`] (given as its sine, [`LineOptions::hysteresis_sin`]):
/// `history` holds each face's facing code from the previous call (1 front, 2 back, 0 none;
/// empty or of the wrong length means no previous frame) and is replaced by this call's codes.
///
/// A face is *grazing* when `|d| < sin_h |N| |eye - c|` (`c` the face centroid, the mean of its
/// corners in `f32`; `|dir_to_eye|` instead of `|eye - c|` for a parallel view); a grazing face
/// keeps its previous code when it had one, every other face takes the plain code. Sequential
/// and allocating; [`LineExtractor::extract`](super::LineExtractor::extract) with the same sequence
/// of views returns exactly these edges. Meant as a reference for tests.
///
/// # Errors
/// [`LinesError::TopologyMismatch`] when `topo` was not built for `mesh`.
pub fn brute_force_silhouettes_with_history(
    mesh: &Mesh,
    topo: &Topology,
    view: &Viewpoint,
    sin_h: f32,
    history: &mut Vec<u8>,
) -> Result<Vec<u32>, LinesError> {
    check_topology(mesh, topo)?;
    let q = view_vector(view);
    let nf = mesh.indices.len();
    let had = history.len() == nf && sin_h > 0.0;
    let codes: Vec<u64> = (0..nf)
        .map(|f| {
            let plane = face_plane(mesh, topo, f);
            let fresh = facing_code(plane, q);
            if !had {
                return fresh;
            }
            let c = face_centroid(mesh, f);
            let d = plane_distance(plane, q);
            let old = u64::from(history.get(f).copied().unwrap_or(0));
            if d.abs() < grazing_threshold(sin_h, plane.truncate().length(), c, q) && old != 0 {
                old
            } else {
                fresh
            }
        })
        .collect();
    history.clear();
    history.extend(codes.iter().map(|&c| c as u8));
    Ok((0..topo.edges.len())
        .filter(|&e| is_silhouette(topo, &codes, e))
        .map(|e| e as u32)
        .collect())
}

/// The view-independent kinds of edge `e` by the plain rule, every pair of its faces compared:
/// [`LineKinds::BOUNDARY`] for one face or more than two, [`LineKinds::CREASE`] when two
/// non-zero face normals have an `f32` dot product (glam's `Vec3::dot`) below the cosine of
/// [`LineOptions::crease_angle_deg`] (clamped to 0..=180), [`LineKinds::MATERIAL`] when two
/// [`Mesh::material_ids`] differ (a missing id differs from every present one). Not masked by
/// [`LineOptions::types`]; an edge out of range or with inconsistent offsets has no faces.
///
/// Quadratic in the faces of the edge; [`LineExtractor`](super::LineExtractor) finds exactly the
/// same kinds in `O(k log k)` (the proof is in `lines/creases.rs`). Meant as a reference for tests.
pub fn brute_force_static_kinds(
    mesh: &Mesh,
    topo: &Topology,
    e: usize,
    opts: &LineOptions,
) -> LineKinds {
    let cos_crease = crease_cos(opts);
    let (normal, material) = face_lookups(mesh, topo);
    pair_kinds(faces_of(topo, e), normal, material, cos_crease)
}

/// Face `a`'s normal (zero when missing) and material id (`None` when missing), as the static
/// kinds read them.
pub(super) fn face_lookups<'m>(
    mesh: &'m Mesh,
    topo: &'m Topology,
) -> (
    impl Fn(u32) -> Vec3 + 'm,
    impl Fn(u32) -> Option<&'m u32> + 'm,
) {
    let normal = move |a: u32| {
        topo.face_normals
            .get(a as usize)
            .copied()
            .unwrap_or(Vec3::ZERO)
    };
    let material = move |a: u32| mesh.material_ids.get(a as usize);
    (normal, material)
}

/// The cosine of the crease angle, as extraction compares it.
pub(super) fn crease_cos(opts: &LineOptions) -> f32 {
    opts.crease_angle_deg.clamp(0.0, 180.0).to_radians().cos()
}

/// The static kinds of the faces `f` by the pair loop.
pub(super) fn pair_kinds<'m>(
    f: &[u32],
    normal: impl Fn(u32) -> Vec3,
    material: impl Fn(u32) -> Option<&'m u32>,
    cos_crease: f32,
) -> LineKinds {
    let mut k = LineKinds::NONE;
    if f.len() == 1 || f.len() > 2 {
        k |= LineKinds::BOUNDARY;
    }
    for (i, &a) in f.iter().enumerate() {
        for &b in &f[i + 1..] {
            let (na, nb) = (normal(a), normal(b));
            if na != Vec3::ZERO && nb != Vec3::ZERO && na.dot(nb) < cos_crease {
                k |= LineKinds::CREASE;
            }
            if material(a) != material(b) {
                k |= LineKinds::MATERIAL;
            }
        }
    }
    k
}
