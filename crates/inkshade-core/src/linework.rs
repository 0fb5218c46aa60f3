//! One frame of lines, end to end: extraction, chaining, darkness-driven widths, projection and
//! tessellation, with every buffer kept between frames.
//!
//! This is the glue the renderer, the turntable and the viewer share, so a still image and
//! frame `k` of an animation make the same strokes.

use std::time::{Duration, Instant};

use glam::Vec3;

use crate::bvh::Bvh;
use crate::camera::Camera;
use crate::illum::ShadingParams;
use crate::lines::welded_vertex_normals;
use crate::lines::{
    Chainer, CurveExtractor, LineExtractor, LineOptions, LinesError, StrokeSet, Viewpoint,
};
use crate::mesh::Mesh;
use crate::stroke::{
    ScreenStrokes, StrokeMesh, StrokeStyle, StrokeTessellator, blend_widths,
    project_strokes_lifted, stroke_widths,
};
use crate::style::{LineDarkness, LineStyle};
use crate::topology::{Generation, Topology};

/// How far stroke points move toward the eye before projection, as a fraction of the model's
/// bounding radius, so lines on the surface win the depth test against their own faces.
pub const DEPTH_OFFSET: f32 = 0.004;

/// What one frame of lines produced and what each stage took.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LineStats {
    /// Line edges extracted (the mesh-edge types).
    pub edges: usize,
    /// Curve segments extracted (the face-crossing types: contours, ridges, ...).
    pub curve_segments: usize,
    /// Strokes after chaining.
    pub strokes: usize,
    /// Triangles of stroke geometry.
    pub triangles: usize,
    /// Facing and edge classification.
    pub extract: Duration,
    /// Chaining into strokes.
    pub chain: Duration,
    /// Widths, projection and tessellation.
    pub tessellate: Duration,
}

/// The reusable per-frame line pipeline.
#[derive(Debug, Default)]
pub struct Linework {
    extractor: LineExtractor,
    curves: CurveExtractor,
    /// The BVH for intersection lines, built on first use per mesh state.
    bvh: Option<((Generation, usize), Bvh)>,
    chainer: Chainer,
    set: StrokeSet,
    normals: Vec<Vec3>,
    normals_for: Option<(Generation, usize, usize)>,
    widths: Vec<f32>,
    screen: ScreenStrokes,
    tess: StrokeTessellator,
    mesh: StrokeMesh,
    stats: LineStats,
}

/// The [`LineOptions`] for a [`LineStyle`].
pub fn line_options(style: &LineStyle) -> LineOptions {
    LineOptions {
        types: style.types(),
        crease_angle_deg: style.crease_angle_deg,
        facing_hysteresis_deg: style.facing_hysteresis_deg,
        suggestive_threshold: style.suggestive_threshold,
        ridge_threshold: style.ridge_threshold,
    }
}

/// The [`StrokeStyle`] for a [`LineStyle`]: `stylized = false` draws every stroke at
/// `width_min`.
pub fn stroke_style(style: &LineStyle) -> StrokeStyle {
    StrokeStyle {
        width_min: style.width_min,
        width_max: if style.stylized {
            style.width_max
        } else {
            style.width_min
        },
        taper_px: style.taper_px,
        constant: !style.stylized,
        color: style.color,
        width_blend_px: style.width_blend_px,
        ..StrokeStyle::default()
    }
}

/// Where the camera looks from, for facing tests.
pub fn viewpoint(camera: &Camera) -> Viewpoint {
    if camera.ortho {
        Viewpoint::Orthographic {
            dir_to_eye: camera.forward_to_eye(),
        }
    } else {
        Viewpoint::Perspective { eye: camera.eye }
    }
}

/// The darkness of a surface with unit normal `n` under world-space light `l`: the paper's
/// "thickness increases toward dark regions". `Band` follows the toon tones (the ramp's tone
/// index when there are several bands); `Smooth` is `1 - max(L·n, 0)`.
pub fn darkness(mode: LineDarkness, shading: &ShadingParams, l: Vec3, n: Vec3) -> f32 {
    let ln = l.dot(n);
    match mode {
        LineDarkness::Smooth => 1.0 - ln.max(0.0),
        LineDarkness::Band => {
            let bands = shading.effective_bands();
            let lit = bands
                .iter()
                .filter(|b| crate::illum::diffuse_step(ln, b.threshold) > 0.0)
                .count();
            1.0 - lit as f32 / bands.len().max(1) as f32
        }
    }
}

/// The length of stroke `r` on `camera`'s screen in pixels, over the segments whose both ends
/// project (in front of the eye, between the near and far planes).
pub(crate) fn screen_length(
    set: &StrokeSet,
    r: &crate::lines::StrokeRange,
    positions: &[Vec3],
    camera: &Camera,
) -> f32 {
    let start = r.start as usize;
    let Some(ids) = set.vertices.get(start..start + r.len as usize) else {
        return 0.0;
    };
    let project = |v: u32| {
        let q = camera.project(set.position(v, positions)?);
        (q.is_finite() && (0.0..=1.0).contains(&q.z)).then_some(q.truncate())
    };
    let segments = ids.windows(2).map(|w| (w[0], w[1]));
    let closing = match (r.closed, ids.first(), ids.last()) {
        (true, Some(&a), Some(&b)) if ids.len() > 2 => Some((b, a)),
        _ => None,
    };
    segments
        .chain(closing)
        .filter_map(|(a, b)| Some(project(a)?.distance(project(b)?)))
        .sum()
}

impl Linework {
    /// An empty pipeline; buffers grow on first use.
    pub fn new() -> Self {
        Self::default()
    }

    /// Forgets the previous frame's facing (see
    /// [`LineStyle::facing_hysteresis_deg`]): call it when the camera jumps.
    pub fn reset_history(&mut self) {
        self.extractor.reset_history();
    }

    /// The last frame's statistics.
    pub fn stats(&self) -> LineStats {
        self.stats
    }

    /// The curvature of `mesh` (computed once per mesh state, see [`crate::curvature`]), and how
    /// long its last computation took.
    ///
    /// # Errors
    /// [`LinesError`] when `topo` does not belong to `mesh`.
    pub fn curvature(
        &mut self,
        mesh: &Mesh,
        topo: &Topology,
    ) -> Result<(&crate::curvature::Curvature, Duration), LinesError> {
        self.curves.curvature(mesh, topo)?;
        let t = self.curves.stats().curvature_time;
        Ok((self.curves.curvature(mesh, topo)?, t))
    }

    /// The last frame's chained strokes (welded vertex ids and curve points), e.g. for SVG
    /// output.
    pub fn strokes(&self) -> &StrokeSet {
        &self.set
    }

    /// The last frame's per-point widths in pixels, parallel to `strokes().vertices`.
    pub fn widths(&self) -> &[f32] {
        &self.widths
    }

    /// The last frame's stroke geometry.
    pub fn geometry(&self) -> &StrokeMesh {
        &self.mesh
    }

    /// Area-weighted normals per welded vertex (where stroke darkness is sampled), computed
    /// once per mesh.
    pub fn welded_normals(&mut self, mesh: &Mesh, topo: &Topology) -> &[Vec3] {
        let key = (
            topo.generation,
            mesh.indices.len(),
            topo.welded_positions.len(),
        );
        if self.normals_for != Some(key) {
            welded_vertex_normals(mesh, topo, &mut self.normals);
            self.normals_for = Some(key);
        }
        &self.normals
    }

    /// Extracts and chains the lines of `mesh` for `camera` (no projection or tessellation).
    ///
    /// # Errors
    /// [`LinesError`] when `topo` does not belong to `mesh`.
    pub fn extract_and_chain(
        &mut self,
        mesh: &Mesh,
        topo: &Topology,
        camera: &Camera,
        style: &LineStyle,
    ) -> Result<&StrokeSet, LinesError> {
        let t0 = Instant::now();
        let opts = line_options(style);
        let edges = self
            .extractor
            .extract(mesh, topo, &viewpoint(camera), &opts)?;
        self.stats.edges = edges.len();
        let t1 = Instant::now();
        self.chainer
            .chain(self.extractor.lines(), topo, &mut self.set)?;
        if opts.types.intersection {
            let key = (topo.generation, mesh.indices.len());
            if self.bvh.as_ref().is_none_or(|(k, _)| *k != key) {
                self.bvh = Some((key, Bvh::build(mesh)));
            }
        }
        let bvh = self.bvh.as_ref().map(|(_, b)| b);
        self.curves
            .extract(mesh, topo, bvh, &viewpoint(camera), &opts, &mut self.set)?;
        self.stats.curve_segments = self.curves.stats().segments.iter().sum();
        if style.min_length_px > 0.0 {
            let positions = &topo.welded_positions;
            let min = style.min_length_px;
            let keep: Vec<bool> = self
                .set
                .strokes
                .iter()
                .map(|r| screen_length(&self.set, r, positions, camera) >= min)
                .collect();
            let mut k = keep.iter();
            self.set.strokes.retain(|_| *k.next().unwrap_or(&true));
        }
        self.stats.strokes = self.set.strokes.len();
        self.stats.extract = t1 - t0;
        self.stats.chain = t1.elapsed();
        Ok(&self.set)
    }

    /// Computes one frame of stroke geometry for `camera`, in pixels of its viewport.
    ///
    /// # Errors
    /// [`LinesError`] when `topo` does not belong to `mesh`.
    pub fn frame(
        &mut self,
        mesh: &Mesh,
        topo: &Topology,
        camera: &Camera,
        shading: &ShadingParams,
        style: &LineStyle,
    ) -> Result<&StrokeMesh, LinesError> {
        self.extract_and_chain(mesh, topo, camera, style)?;
        let t0 = Instant::now();
        self.welded_normals(mesh, topo);
        let l = camera.light_world(shading);
        let stroke = stroke_style(style);
        let mode = style.darkness;
        stroke_widths(
            &self.set,
            &self.normals,
            |n| darkness(mode, shading, l, n),
            &stroke,
            &mut self.widths,
        );
        let offset = camera.radius * DEPTH_OFFSET;
        project_strokes_lifted(
            &self.set,
            &topo.welded_positions,
            &self.widths,
            |p, lift| {
                let q = camera.project(p + camera.view_dir_at(p) * (offset + lift));
                (q.z >= 0.0 && q.z <= 1.0).then_some(q)
            },
            &mut self.screen,
        );
        blend_widths(&mut self.screen, stroke.width_blend_px);
        self.mesh.clear();
        self.tess
            .tessellate_all(&self.screen, &stroke, &mut self.mesh);
        self.stats.triangles = self.mesh.indices.len() / 3;
        self.stats.tessellate = t0.elapsed();
        Ok(&self.mesh)
    }
}
