//! One frame of lines, end to end: extraction, chaining, darkness-driven widths, projection and
//! tessellation, with every buffer kept between frames.
//!
//! This is the glue the renderer, the turntable and the viewer share, so a still image and
//! frame `k` of an animation make the same strokes.

use std::time::{Duration, Instant};

use glam::Vec3;

use crate::camera::Camera;
use crate::illum::ShadingParams;
use crate::lines::welded_vertex_normals;
use crate::lines::{
    Chainer, LineExtractor, LineOptions, LineTypes, LinesError, StrokeSet, Viewpoint,
};
use crate::mesh::Mesh;
use crate::stroke::{
    ScreenStrokes, StrokeMesh, StrokeStyle, StrokeTessellator, project_strokes, stroke_widths,
};
use crate::style::{LineDarkness, LineStyle};
use crate::topology::{Generation, Topology};

/// How far stroke points move toward the eye before projection, as a fraction of the model's
/// bounding radius, so lines on the surface win the depth test against their own faces.
pub const DEPTH_OFFSET: f32 = 0.004;

/// What one frame of lines produced and what each stage took.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LineStats {
    /// Line edges extracted (all enabled types).
    pub edges: usize,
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
        types: LineTypes {
            silhouette: style.silhouette,
            boundary: style.boundary,
            crease: style.crease,
            material: style.material,
        },
        crease_angle_deg: style.crease_angle_deg,
        facing_hysteresis_deg: style.facing_hysteresis_deg,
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
    vertices: &[u32],
    r: &crate::lines::StrokeRange,
    positions: &[Vec3],
    camera: &Camera,
) -> f32 {
    let start = r.start as usize;
    let Some(ids) = vertices.get(start..start + r.len as usize) else {
        return 0.0;
    };
    let project = |v: u32| {
        let q = camera.project(*positions.get(v as usize)?);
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

    /// The last frame's chained strokes (welded vertex ids), e.g. for SVG output.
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
        if style.min_length_px > 0.0 {
            let (set, positions) = (&mut self.set, &topo.welded_positions);
            let min = style.min_length_px;
            let vertices = &set.vertices;
            set.strokes
                .retain(|r| screen_length(vertices, r, positions, camera) >= min);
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
        project_strokes(
            &self.set,
            &topo.welded_positions,
            &self.widths,
            |p| {
                let q = camera.project(p + camera.view_dir_at(p) * offset);
                (q.z >= 0.0 && q.z <= 1.0).then_some(q)
            },
            &mut self.screen,
        );
        self.mesh.clear();
        self.tess
            .tessellate_all(&self.screen, &stroke, &mut self.mesh);
        self.stats.triangles = self.mesh.indices.len() / 3;
        self.stats.tessellate = t0.elapsed();
        Ok(&self.mesh)
    }
}
