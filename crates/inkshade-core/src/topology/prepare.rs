//! [`prepare`]: validation, clean-up, welding, adjacency, orientation and normals in one pass.

use std::fmt;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use crate::par::prelude::*;
use glam::Vec3;

use super::{MAX_TRIANGLES, Topology, adjacency, normals, orient, weld};
use crate::mesh::{Material, Mesh};

/// A triangle whose area is at most this times the squared bounding-box diagonal is degenerate:
/// its edges would be about `3e-8` diagonals, the f32 resolution of coordinates of the model's
/// size, so it has no representable shape. (Real scans have triangles of `1e-13` diagonals², so
/// a larger threshold would tear holes into them.)
const DEGENERATE_RELATIVE_AREA: f64 = 1e-15;

/// A triangle whose height is at most this fraction of its longest edge is degenerate (collinear
/// corners, up to the rounding of the area's f64 computation from f32 positions).
const DEGENERATE_RELATIVE_HEIGHT: f64 = 1e-10;

/// Options for [`prepare`].
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct PrepareOptions {
    /// Positions closer than this fraction of the bounding-box diagonal are welded for adjacency.
    ///
    /// Default `1e-6`: far above f32 rounding of exported coordinates (about `6e-8` relative)
    /// so seams written twice weld, far below any real feature. `0` (or a negative or NaN value)
    /// welds only identical positions; positive values are clamped to `[1e-9, 1e-3]`. The
    /// distance is also capped at half the mesh's shortest edge, so welding never collapses an
    /// edge the model has (scans have triangles smaller than `1e-6` diagonals).
    pub weld_tolerance: f32,
    /// Crease angle in degrees for generated vertex normals: faces around a vertex whose normals
    /// differ by more than this are shaded as separate sides of a hard edge.
    ///
    /// Default `60`: the dihedral angle of a smooth model's coarsest tessellation (a 12-segment
    /// cylinder has 30 degrees, a low-poly sphere under 40) stays smooth, while CAD edges (90
    /// degrees) and the edges of a cube stay sharp. Clamped to `[0, 180]`; `180` shades everything
    /// smooth.
    pub crease_angle_deg: f32,
    /// Make the winding consistent within each component and closed components face outward.
    /// Default `true`.
    pub fix_orientation: bool,
    /// Generate vertex normals when the mesh has none. Default `true`.
    pub generate_normals: bool,
}

impl Default for PrepareOptions {
    fn default() -> Self {
        Self {
            weld_tolerance: 1e-6,
            crease_angle_deg: 60.0,
            fix_orientation: true,
            generate_normals: true,
        }
    }
}

/// What [`prepare`] found and changed.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct PrepareReport {
    /// Triangles in the input mesh.
    pub input_triangles: usize,
    /// Triangles dropped because they referenced a vertex out of range or one with a non-finite
    /// coordinate.
    pub dropped_invalid: usize,
    /// Triangles dropped as degenerate: a repeated index, two corners welded together, or zero
    /// area.
    pub dropped_degenerate: usize,
    /// Triangles dropped as exact copies of an earlier one: the same three welded vertices in
    /// the same cyclic order (the opposite winding is another face and is kept; see
    /// [`prepare`]).
    pub dropped_duplicate: usize,
    /// Distinct welded positions that the remaining triangles reference.
    pub welded_vertices: usize,
    /// Mesh vertices that no remaining triangle references (kept, but not welded).
    pub unreferenced_vertices: usize,
    /// Unique undirected welded edges.
    pub edges: usize,
    /// Edges with exactly one triangle.
    pub boundary_edges: usize,
    /// Edges with more than two triangles.
    pub non_manifold_edges: usize,
    /// Connected components (see [`Topology::face_component`]).
    pub components: usize,
    /// Components whose winding cannot be made consistent (e.g. a Möbius strip).
    pub non_orientable_components: usize,
    /// Triangles whose winding was flipped.
    pub flipped_faces: usize,
    /// Whether vertex normals were generated.
    pub normals_generated: bool,
    /// Render vertices added by splitting vertices at creases while generating normals.
    pub split_vertices: usize,
    /// File normals that were not finite or had zero length, replaced by a face normal.
    pub repaired_normals: usize,
    /// Whether the orientation stage turned each closed component outward
    /// ([`PrepareOptions::fix_orientation`]).
    pub outward: bool,
}

impl PrepareReport {
    /// Whether the prepared mesh is a closed, consistently oriented, outward-facing surface:
    /// it has triangles, no boundary or non-manifold edge, no non-orientable component, and
    /// its components were turned outward. Back faces of such a mesh are never visible from
    /// outside it, so a renderer may cull them.
    pub fn is_closed(&self) -> bool {
        self.outward
            && self.input_triangles
                > self.dropped_invalid + self.dropped_degenerate + self.dropped_duplicate
            && self.boundary_edges == 0
            && self.non_manifold_edges == 0
            && self.non_orientable_components == 0
    }
}

impl fmt::Display for PrepareReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} triangles ({} invalid, {} degenerate and {} duplicate dropped), {} welded \
             vertices, {} edges ({} boundary, {} non-manifold), {} components, {} faces flipped",
            self.input_triangles
                - self.dropped_invalid
                - self.dropped_degenerate
                - self.dropped_duplicate,
            self.dropped_invalid,
            self.dropped_degenerate,
            self.dropped_duplicate,
            self.welded_vertices,
            self.edges,
            self.boundary_edges,
            self.non_manifold_edges,
            self.components,
            self.flipped_faces
        )?;
        if self.non_orientable_components > 0 {
            write!(
                f,
                ", {} non-orientable components",
                self.non_orientable_components
            )?;
        }
        if self.normals_generated {
            write!(
                f,
                ", normals generated ({} vertices split)",
                self.split_vertices
            )?;
        }
        if self.repaired_normals > 0 {
            write!(f, ", {} bad normals replaced", self.repaired_normals)?;
        }
        Ok(())
    }
}

/// A cleaned mesh, its topology, and what was done.
#[derive(Clone, Debug)]
pub struct Prepared {
    /// The mesh, with invalid, degenerate and duplicate triangles removed, winding fixed and normals present
    /// (unless disabled in [`PrepareOptions`]).
    pub mesh: Mesh,
    /// The topology of `mesh`.
    pub topology: Topology,
    /// What was found and changed.
    pub report: PrepareReport,
}

/// How long each stage of [`prepare`] took, from [`prepare_timed`]: what the per-stage
/// benchmarks and `inkshade bench` report.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct PrepareTimings {
    /// Validation, and dropping invalid and degenerate triangles.
    pub clean: Duration,
    /// Welding positions.
    pub weld: Duration,
    /// Renumbering welded ids and building the edge adjacency (twice when there are
    /// duplicates).
    pub adjacency: Duration,
    /// Finding and dropping exact duplicates.
    pub duplicates: Duration,
    /// Components, consistent winding and face normals.
    pub orient: Duration,
    /// Generating (or repairing) vertex normals.
    pub normals: Duration,
}

impl PrepareTimings {
    /// The sum of the stages.
    pub fn total(&self) -> Duration {
        self.clean + self.weld + self.adjacency + self.duplicates + self.orient + self.normals
    }
}

/// A mesh cannot be prepared.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum MeshError {
    /// The mesh has no triangles.
    #[error(
        "the mesh has no triangles; check that the file contains faces (a point cloud or a \
         file of lines cannot be rendered)"
    )]
    Empty,
    /// Every triangle referenced a vertex with a non-finite coordinate (the first such triangle
    /// decided the variant).
    #[error(
        "all {triangles} triangles were dropped: vertex {vertex} (used by triangle {triangle}) \
         has a NaN or infinite coordinate; re-export the model, its coordinates are corrupt"
    )]
    NonFinite {
        /// Triangles in the input.
        triangles: usize,
        /// The first triangle dropped.
        triangle: usize,
        /// Its vertex with a non-finite coordinate.
        vertex: usize,
    },
    /// Every triangle was invalid, the first one because of an index out of range.
    #[error(
        "all {triangles} triangles were dropped: triangle {triangle} uses vertex {index} but the \
         mesh has {vertices} vertices; the file's faces do not match its vertex list"
    )]
    IndexOutOfRange {
        /// Triangles in the input.
        triangles: usize,
        /// The first triangle dropped.
        triangle: usize,
        /// Its index out of range.
        index: u32,
        /// Number of vertices.
        vertices: usize,
    },
    /// Every remaining triangle was degenerate.
    #[error(
        "all {triangles} valid triangles are degenerate (repeated or coincident corners, or zero \
         area); the model is flat or collapsed: check its scale, or lower the weld tolerance"
    )]
    AllDegenerate {
        /// Valid triangles before the degenerate ones were dropped.
        triangles: usize,
    },
    /// A vertex attribute array does not have one entry per vertex.
    #[error(
        "the mesh's {attribute} has {len} entries for {vertices} vertices; this is a loader bug: \
         report it with the file"
    )]
    AttributeCount {
        /// `"normals"`, `"uvs"` or `"colors"`.
        attribute: &'static str,
        /// Its length.
        len: usize,
        /// Number of vertices.
        vertices: usize,
    },
    /// `material_ids` is neither empty nor one per triangle.
    #[error(
        "the mesh has {ids} material ids for {triangles} triangles; this is a loader bug: report \
         it with the file"
    )]
    MaterialCount {
        /// Length of `material_ids`.
        ids: usize,
        /// Number of triangles.
        triangles: usize,
    },
    /// A material id is out of range.
    #[error(
        "triangle {triangle} uses material {id} but the mesh has {materials} materials; this is a \
         loader bug: report it with the file"
    )]
    MaterialOutOfRange {
        /// The triangle.
        triangle: usize,
        /// Its material id.
        id: u32,
        /// Number of materials.
        materials: usize,
    },
    /// Too many triangles for 32-bit half-edge ids.
    #[error(
        "the mesh has {triangles} triangles, more than the supported {max}; decimate the model"
    )]
    TooLarge {
        /// Number of triangles.
        triangles: usize,
        /// [`MAX_TRIANGLES`].
        max: usize,
    },
}

/// Triangles in welded ids; an index out of range maps to `phantom`.
pub(crate) fn welded_faces(indices: &[[u32; 3]], weld: &[u32], phantom: u32) -> Vec<[u32; 3]> {
    indices
        .par_iter()
        .map(|t| t.map(|i| weld.get(i as usize).copied().unwrap_or(phantom)))
        .collect()
}

/// Keeps the triangles (and their material ids) for which `keep` is true; returns how many were
/// dropped.
fn retain_triangles(mesh: &mut Mesh, keep: &[bool]) -> usize {
    let mut w = 0;
    for (t, &k) in keep.iter().enumerate() {
        if k {
            mesh.indices[w] = mesh.indices[t];
            mesh.material_ids[w] = mesh.material_ids[t];
            w += 1;
        }
    }
    let dropped = mesh.indices.len() - w;
    mesh.indices.truncate(w);
    mesh.material_ids.truncate(w);
    dropped
}

/// Which vertices the mesh's triangles reference (all indices must be in range).
fn referenced(mesh: &Mesh) -> Vec<bool> {
    let mut r = vec![false; mesh.positions.len()];
    for &i in mesh.indices.iter().flatten() {
        r[i as usize] = true;
    }
    r
}

/// Checks what [`prepare`] cannot repair, and fills in what it can: empty `material_ids` become
/// all zero, and an empty material list gets [`Material::default`].
fn check_structure(mesh: &mut Mesh) -> Result<(), MeshError> {
    let nt = mesh.indices.len();
    if nt == 0 {
        return Err(MeshError::Empty);
    }
    if nt > MAX_TRIANGLES {
        return Err(MeshError::TooLarge {
            triangles: nt,
            max: MAX_TRIANGLES,
        });
    }
    let n = mesh.positions.len();
    for (attribute, len) in [
        ("normals", mesh.normals.as_ref().map(Vec::len)),
        ("uvs", mesh.uvs.as_ref().map(Vec::len)),
        ("colors", mesh.colors.as_ref().map(Vec::len)),
    ] {
        if let Some(len) = len
            && len != n
        {
            return Err(MeshError::AttributeCount {
                attribute,
                len,
                vertices: n,
            });
        }
    }
    if mesh.materials.is_empty() {
        mesh.materials.push(Material::default());
    }
    if mesh.material_ids.is_empty() {
        mesh.material_ids = vec![0; nt];
    }
    if mesh.material_ids.len() != nt {
        return Err(MeshError::MaterialCount {
            ids: mesh.material_ids.len(),
            triangles: nt,
        });
    }
    if let Some((triangle, &id)) = mesh
        .material_ids
        .iter()
        .enumerate()
        .find(|&(_, &m)| m as usize >= mesh.materials.len())
    {
        return Err(MeshError::MaterialOutOfRange {
            triangle,
            id,
            materials: mesh.materials.len(),
        });
    }
    Ok(())
}

/// Drops triangles with an index out of range or a non-finite vertex; errors when none is left.
fn drop_invalid(mesh: &mut Mesh) -> Result<usize, MeshError> {
    let n = mesh.positions.len();
    let finite: Vec<bool> = mesh.positions.par_iter().map(|p| p.is_finite()).collect();
    let keep: Vec<bool> = mesh
        .indices
        .par_iter()
        .map(|t| t.iter().all(|&i| finite.get(i as usize) == Some(&true)))
        .collect();
    let nt = mesh.indices.len();
    if keep.iter().all(|&k| !k) {
        // Describe the first triangle: its first bad corner decides the error.
        let t = mesh.indices[0];
        for &i in &t {
            match finite.get(i as usize) {
                None => {
                    return Err(MeshError::IndexOutOfRange {
                        triangles: nt,
                        triangle: 0,
                        index: i,
                        vertices: n,
                    });
                }
                Some(false) => {
                    return Err(MeshError::NonFinite {
                        triangles: nt,
                        triangle: 0,
                        vertex: i as usize,
                    });
                }
                Some(true) => {}
            }
        }
    }
    Ok(retain_triangles(mesh, &keep))
}

/// Whether triangle `t` is degenerate: repeated indices, repeated welded vertices, twice its
/// area at most `min_double_area`, or collinear corners.
fn degenerate(mesh: &Mesh, weld: &[u32], t: &[u32; 3], min_double_area: f64) -> bool {
    let [a, b, c] = *t;
    if a == b || b == c || c == a {
        return true;
    }
    let [wa, wb, wc] = t.map(|i| weld[i as usize]);
    if wa == wb || wb == wc || wc == wa {
        return true;
    }
    let [pa, pb, pc] = t.map(|i| mesh.positions[i as usize].as_dvec3());
    let double_area = (pb - pa).cross(pc - pa).length();
    let longest2 = pa
        .distance_squared(pb)
        .max(pb.distance_squared(pc))
        .max(pc.distance_squared(pa));
    // Twice the area is height * longest edge.
    double_area <= min_double_area || double_area <= DEGENERATE_RELATIVE_HEIGHT * longest2
}

/// The triangles of `wf` (welded, non-degenerate, with adjacency `adj`) that repeat an
/// earlier one: the same three welded vertices in the same cyclic order. Of each group of
/// copies the lowest id is kept; the others are returned, sorted.
///
/// Copies share all three edges. Where a triangle's first edge has two faces, a copy can only
/// be the other face, running the edge the same way with the same third corner (one lookup in
/// `adj.opposite`). Otherwise the edge is non-manifold (a boundary edge has no second face),
/// and the faces of every such edge are sorted by direction and third corner, `O(k log k)` for
/// `k` faces: runs of equal keys are exactly the groups of copies, the same at each of their
/// edges, so every edge keeps the same lowest id.
fn duplicates(wf: &[[u32; 3]], adj: &adjacency::Adjacency) -> Vec<u32> {
    let mut out: Vec<u32> = (0..wf.len())
        .into_par_iter()
        .filter_map(|t| {
            let o = adj.opposite[3 * t].load(Ordering::Relaxed);
            if o == u32::MAX || o & 1 == 0 {
                return None;
            }
            let h = (o >> 1) as usize;
            let (g, k) = (h / 3, h % 3);
            (g < t && wf[g][(k + 2) % 3] == wf[t][2]).then_some(t as u32)
        })
        .collect();
    let non_manifold: Vec<u32> = adj
        .edge_face_start
        .par_windows(2)
        .enumerate()
        .filter(|(_, w)| w[1] - w[0] > 2)
        .flat_map_iter(|(e, w)| {
            let mut keyed: Vec<(bool, u32, u32)> = adj.edge_faces[w[0] as usize..w[1] as usize]
                .iter()
                .filter_map(|&f| {
                    let t = wf[f as usize];
                    let k = adj.face_edges[f as usize]
                        .iter()
                        .position(|&x| x as usize == e)?;
                    Some((t[k] < t[(k + 1) % 3], t[(k + 2) % 3], f))
                })
                .collect();
            keyed.sort_unstable();
            keyed
                .windows(2)
                .filter(|p| (p[0].0, p[0].1) == (p[1].0, p[1].1))
                .map(|p| p[1].2)
                .collect::<Vec<u32>>()
        })
        .collect();
    if !non_manifold.is_empty() {
        out.extend(non_manifold);
        out.sort_unstable();
        out.dedup();
    }
    out
}

/// Renumbers welded ids after triangles were dropped so that ids `0..k` are exactly the welded
/// vertices the remaining triangles reference, in first-seen order, and every other vertex has an
/// id of its own after them. Returns `k` and the new welded positions.
fn renumber(
    weld: &mut [u32],
    used: &[bool],
    positions: &[Vec3],
    old_count: usize,
) -> (usize, Vec<Vec3>) {
    let mut map = vec![u32::MAX; old_count];
    let mut out = Vec::new();
    for v in 0..weld.len() {
        if used[v] {
            let o = weld[v] as usize;
            if map[o] == u32::MAX {
                map[o] = out.len() as u32;
                out.push(positions[v]);
            }
            weld[v] = map[o];
        }
    }
    let k = out.len();
    for v in 0..weld.len() {
        if !used[v] {
            weld[v] = out.len() as u32;
            out.push(positions[v]);
        }
    }
    (k, out)
}

/// Prepares a loaded mesh for rendering and line extraction.
///
/// Steps, in order:
/// 1. Validate: triangles that reference a vertex out of range or one with a non-finite
///    coordinate are dropped (`dropped_invalid`). Non-finite positions left unreferenced are moved
///    to the bounding box's minimum corner so the mesh validates. Empty `material_ids` become all
///    zero and an empty material list gets [`Material::default`].
/// 2. Weld positions within [`PrepareOptions::weld_tolerance`] (for adjacency only: the render
///    mesh keeps its own vertices), and drop degenerate triangles: repeated indices, two corners
///    welded together, an area of at most `1e-15` times the squared bounding-box diagonal, or a
///    height of at most `1e-10` times the longest edge
///    (`dropped_degenerate`).
/// 3. Build the edge adjacency over welded vertices, and drop exact duplicates
///    (`dropped_duplicate`): a triangle with the same three welded vertices in the same cyclic
///    order as an earlier one, which only hides under it (and would put one more face on each
///    of its edges: 100,000 copies of one triangle make three edges of 100,000 faces). The
///    first copy is kept, with its own material and render vertices. The opposite winding of
///    a triangle is not a duplicate: a two-sided sheet written as a front and a back face is a
///    modelling idiom, each side with its own material and normals, and its back faces keep
///    the sheet's back visible where back faces are culled. Found through the adjacency in
///    `O(n)`, plus `O(k log k)` per non-manifold edge of `k` faces; the adjacency is rebuilt
///    only when there are duplicates.
/// 4. Find the connected components.
/// 5. If [`PrepareOptions::fix_orientation`]: flip triangles so each component is consistently
///    wound (a closed component outward, an open one as the majority of its faces were), then
///    compute unit face normals.
/// 6. If the mesh has no normals and [`PrepareOptions::generate_normals`]: generate
///    angle-weighted normals around welded vertices, split at
///    [`PrepareOptions::crease_angle_deg`]; vertices whose corners get different normals are
///    duplicated. File normals are kept as they are (normalised; non-finite or zero ones are
///    replaced by a face normal), even where faces were flipped.
///
/// # Errors
/// [`MeshError::Empty`] for a mesh without triangles; [`MeshError::NonFinite`] or
/// [`MeshError::IndexOutOfRange`] when every triangle is invalid; [`MeshError::AllDegenerate`]
/// when every valid triangle is degenerate; [`MeshError::AttributeCount`],
/// [`MeshError::MaterialCount`] or [`MeshError::MaterialOutOfRange`] for a mesh that breaks
/// [`Mesh`]'s invariants in a way that cannot be repaired; [`MeshError::TooLarge`] for more than
/// [`MAX_TRIANGLES`] triangles.
pub fn prepare(mesh: Mesh, opts: &PrepareOptions) -> Result<Prepared, MeshError> {
    prepare_timed(mesh, opts).map(|(prepared, _)| prepared)
}

/// [`prepare`], with how long each of its stages took.
///
/// # Errors
/// As [`prepare`].
pub fn prepare_timed(
    mut mesh: Mesh,
    opts: &PrepareOptions,
) -> Result<(Prepared, PrepareTimings), MeshError> {
    let mut timings = PrepareTimings::default();
    let mut clock = Instant::now();
    // Adds the time since the last lap to `slot`.
    let mut lap = |slot: &mut Duration| {
        let now = Instant::now();
        *slot += now - clock;
        clock = now;
    };
    let mut report = PrepareReport {
        input_triangles: mesh.indices.len(),
        ..PrepareReport::default()
    };
    check_structure(&mut mesh)?;
    report.dropped_invalid = drop_invalid(&mut mesh)?;
    let valid_triangles = mesh.indices.len();

    // Every index is now in range and every referenced position finite.
    let used = referenced(&mesh);
    lap(&mut timings.clean);
    let welded = weld::weld(&mesh.positions, &used, opts.weld_tolerance, &mesh.indices);
    let mut weld = welded.weld;
    lap(&mut timings.weld);
    let Some((bmin, bmax)) = mesh
        .positions
        .par_iter()
        .zip(used.par_iter())
        .filter(|(_, u)| **u)
        .map(|(p, _)| (*p, *p))
        .reduce_with(|a, b| (a.0.min(b.0), a.1.max(b.1)))
    else {
        return Err(MeshError::Empty);
    };
    let diag = (bmax.as_dvec3() - bmin.as_dvec3()).length();
    let min_double_area = 2.0 * DEGENERATE_RELATIVE_AREA * diag * diag;
    let keep: Vec<bool> = mesh
        .indices
        .par_iter()
        .map(|t| !degenerate(&mesh, &weld, t, min_double_area))
        .collect();
    report.dropped_degenerate = retain_triangles(&mut mesh, &keep);
    if mesh.indices.is_empty() {
        return Err(MeshError::AllDegenerate {
            triangles: valid_triangles,
        });
    }
    let mut used = if report.dropped_degenerate > 0 {
        referenced(&mesh)
    } else {
        used
    };
    lap(&mut timings.clean);
    let (mut nw_used, mut welded_positions) =
        renumber(&mut weld, &used, &mesh.positions, welded.positions.len());
    drop(welded.positions);
    let mut wf = welded_faces(&mesh.indices, &weld, 0);
    let mut adj = adjacency::build(&wf, welded_positions.len());
    lap(&mut timings.adjacency);

    let duplicates = duplicates(&wf, &adj);
    lap(&mut timings.duplicates);
    if !duplicates.is_empty() {
        let mut keep = vec![true; mesh.indices.len()];
        for &t in &duplicates {
            keep[t as usize] = false;
        }
        report.dropped_duplicate = retain_triangles(&mut mesh, &keep);
        // A copy may have had render vertices of its own, now unreferenced.
        used = referenced(&mesh);
        (nw_used, welded_positions) =
            renumber(&mut weld, &used, &mesh.positions, welded_positions.len());
        lap(&mut timings.duplicates);
        drop(adj);
        wf = welded_faces(&mesh.indices, &weld, 0);
        adj = adjacency::build(&wf, welded_positions.len());
        lap(&mut timings.adjacency);
    }
    report.welded_vertices = nw_used;
    report.unreferenced_vertices = used.iter().filter(|&&u| !u).count();
    for (p, _) in mesh
        .positions
        .iter_mut()
        .zip(&used)
        .filter(|(p, u)| !**u && !p.is_finite())
    {
        *p = bmin;
    }

    let orientation = orient::orient(&wf, &adj, &welded_positions, opts.fix_orientation);
    if orientation.flipped > 0 {
        (
            &mut mesh.indices,
            &mut wf,
            &mut adj.face_edges,
            &orientation.flip,
        )
            .into_par_iter()
            .filter(|(_, _, _, flip)| **flip)
            .for_each(|(t, w, fe, _)| {
                t.swap(1, 2);
                w.swap(1, 2);
                // [a, c, b] has edges (a,c), (c,b), (b,a): the old third, second and first.
                fe.swap(0, 2);
            });
    }
    let face_normals = normals::face_normals(&mesh.positions, &mesh.indices);
    lap(&mut timings.orient);
    report.flipped_faces = orientation.flipped;
    report.non_orientable_components = orientation.non_orientable;
    report.outward = opts.fix_orientation;

    if mesh.normals.is_some() {
        report.repaired_normals = normals::repair(&mut mesh, &face_normals);
    } else if opts.generate_normals {
        report.split_vertices = normals::generate(
            &mut mesh,
            &mut weld,
            &wf,
            welded_positions.len(),
            &face_normals,
            opts.crease_angle_deg,
        );
        report.normals_generated = true;
    }

    drop(wf);
    let topology = Topology::from_parts(weld, welded_positions, adj, face_normals, orientation);
    report.edges = topology.edges.len();
    report.boundary_edges = topology.boundary_edge_count();
    report.non_manifold_edges = topology.non_manifold_edge_count();
    report.components = topology.component_count;
    lap(&mut timings.normals);
    Ok((
        Prepared {
            mesh,
            topology,
            report,
        },
        timings,
    ))
}
