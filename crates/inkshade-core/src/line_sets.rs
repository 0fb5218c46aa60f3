//! One frame of line sets: the lines of every set ([`crate::style::LineSet`]) extracted once,
//! then selected, chained, sized and tessellated per set, with every buffer kept between frames.
//!
//! # Method
//!
//! 1. Extraction runs once, for the union of the sets' types ([`LineExtractor`], with the
//!    `[lines]` crease angle and hysteresis).
//! 2. Per set, the extracted edges are filtered by its selection: an edge stays when one of its
//!    types is in the set (its types are cut down to those, so chaining groups it by a type the
//!    set has), when one of its faces has a material matching the set's `materials` globs, and
//!    when one of the mesh's object names matches its `objects` globs. The survivors are
//!    chained ([`Chainer`]) on their own: a line two sets select is in both sets' strokes.
//! 3. Widths follow the set's `width_from` (darkness as [`crate::linework::darkness`], depth in
//!    the model's bounding sphere, or constant), in image pixels ([`LineStyle::width_scale`]).
//! 4. The strokes are projected and tessellated as [`crate::linework::Linework`] does; dashed
//!    sets are cut into dashes first ([`crate::dash::dash_strokes`]) and not tapered.
//!
//! The implicit set of a style without `[[lines.set]]` selects every extracted edge, so its
//! strokes, widths and triangles are exactly those of [`crate::linework::Linework::frame`].
//!
//! Which pieces a set draws (`visibility`) is up to the renderer: the raster tests each stroke
//! fragment against the scene depth (normal, inverted for hidden sets, none for `all`), and the
//! SVG splits strokes by exact quantitative invisibility ([`crate::svg::render_svg_sets`]).
//!
//! A set that selects no line warns once per pass, with its name ([`LineSetPass::take_warnings`]).

use std::time::Instant;

use glam::Vec3;

use crate::bvh::Bvh;
use crate::camera::Camera;
use crate::dash::dash_strokes;
use crate::illum::ShadingParams;
use crate::lines::{
    Chainer, CurveExtractor, LineEdge, LineExtractor, LineKinds, LineTypes, LinesError, StrokeSet,
    welded_vertex_normals,
};
use crate::linework::{DEPTH_OFFSET, LineStats, darkness, line_options, screen_length, viewpoint};
use crate::mesh::Mesh;
use crate::stroke::{
    ScreenStrokes, StrokeMesh, StrokeStyle, StrokeTessellator, blend_widths,
    project_strokes_lifted, stroke_widths,
};
use crate::style::{LineSet, LineStyle, SetVisibility, WidthFrom};
use crate::topology::{Generation, Topology};

/// One set's strokes for the last frame.
#[derive(Clone, Debug, Default)]
pub struct SetStrokes {
    /// Index of the set in [`LineStyle::sets`] (0 for the implicit set).
    pub index: usize,
    /// Its name ([`LineSet::display_name`]).
    pub name: String,
    /// Which pieces it draws.
    pub visibility: SetVisibility,
    /// Widths, colour (opacity applied) and taper in image pixels.
    pub style: StrokeStyle,
    /// Dash pattern in image pixels, if any.
    pub dash: Option<[f32; 2]>,
    /// Selected line edges.
    pub edges: usize,
    /// Chained strokes (welded vertex ids).
    pub strokes: StrokeSet,
    /// Width in image pixels per entry of `strokes.vertices`.
    pub widths: Vec<f32>,
    /// Triangles (empty unless tessellated by [`LineSetPass::frame`]).
    pub geometry: StrokeMesh,
}

/// The reusable per-frame pipeline of line sets.
#[derive(Debug, Default)]
pub struct LineSetPass {
    extractor: LineExtractor,
    chainer: Chainer,
    curves: CurveExtractor,
    bvh: Option<((Generation, usize), Bvh)>,
    normals: Vec<Vec3>,
    normals_for: Option<(Generation, usize, usize)>,
    selected: Vec<LineEdge>,
    material_ok: Vec<bool>,
    sets: Vec<SetStrokes>,
    screen: ScreenStrokes,
    dashed: ScreenStrokes,
    tess: StrokeTessellator,
    warned: Vec<String>,
    warnings: Vec<String>,
    stats: LineStats,
}

/// The [`StrokeStyle`] of `set` in image pixels (`scale` from [`LineStyle::width_scale`]).
pub fn set_stroke_style(set: &LineSet, scale: f32) -> StrokeStyle {
    let (min, max) = set.width.min_max();
    let constant = set.width_from == WidthFrom::Constant;
    StrokeStyle {
        width_min: if constant { max * scale } else { min * scale },
        width_max: max * scale,
        taper_px: if set.dash.is_some() {
            0.0
        } else {
            set.taper * scale
        },
        constant,
        color: set.effective_color(),
        ..StrokeStyle::default()
    }
}

impl LineSetPass {
    /// An empty pipeline; buffers grow on first use.
    pub fn new() -> Self {
        Self::default()
    }

    /// Forgets the previous frame's facing (see [`LineStyle::facing_hysteresis_deg`]).
    pub fn reset_history(&mut self) {
        self.extractor.reset_history();
    }

    /// The last frame's statistics (edges and strokes summed over the sets).
    pub fn stats(&self) -> LineStats {
        self.stats
    }

    /// The last frame's sets, in drawing order.
    pub fn sets(&self) -> &[SetStrokes] {
        &self.sets
    }

    /// The warnings not yet taken (a set that selected nothing, once per set name).
    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.warnings)
    }

    /// Extracts, selects, chains and sizes the lines of every set of `style` for `camera`
    /// (no projection or tessellation: what the SVG needs).
    ///
    /// # Errors
    /// [`LinesError`] when `topo` does not belong to `mesh`.
    pub fn strokes(
        &mut self,
        mesh: &Mesh,
        topo: &Topology,
        camera: &Camera,
        shading: &ShadingParams,
        style: &LineStyle,
    ) -> Result<&[SetStrokes], LinesError> {
        self.run(mesh, topo, camera, shading, style, false)?;
        Ok(&self.sets)
    }

    /// [`LineSetPass::strokes`], then each set's stroke triangles in pixels of `camera`'s
    /// viewport ([`SetStrokes::geometry`]).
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
    ) -> Result<&[SetStrokes], LinesError> {
        self.run(mesh, topo, camera, shading, style, true)?;
        Ok(&self.sets)
    }

    fn run(
        &mut self,
        mesh: &Mesh,
        topo: &Topology,
        camera: &Camera,
        shading: &ShadingParams,
        style: &LineStyle,
        tessellate: bool,
    ) -> Result<(), LinesError> {
        let t0 = Instant::now();
        let sets = style.effective_sets();
        let union = sets.iter().fold(LineKinds::NONE, |a, (_, s)| a | s.types);
        let mut opts = line_options(style);
        opts.types = LineTypes::from_mask(union);
        let view = viewpoint(camera);
        let edges = self.extractor.extract(mesh, topo, &view, &opts)?.len();
        if opts.types.intersection {
            let key = (topo.generation, mesh.indices.len());
            if self.bvh.as_ref().is_none_or(|(k, _)| *k != key) {
                self.bvh = Some((key, Bvh::build(mesh)));
            }
        }
        let t1 = Instant::now();
        self.sets.resize_with(sets.len(), SetStrokes::default);
        let scale = style.width_scale(camera.viewport.y);
        let mut stats = LineStats {
            edges,
            extract: t1 - t0,
            ..LineStats::default()
        };
        let mut tess_time = std::time::Duration::ZERO;
        for (k, (index, set)) in sets.iter().enumerate() {
            let tc = Instant::now();
            self.select(mesh, topo, set);
            let name = set.display_name(*index);
            let out = &mut self.sets[k];
            out.index = *index;
            out.name = name.clone();
            out.visibility = set.visibility;
            out.style = set_stroke_style(set, scale);
            out.dash = set.dash.map(|[on, off]| [on * scale, off * scale]);
            out.edges = self.selected.len();
            self.chainer.chain(&self.selected, topo, &mut out.strokes)?;
            // The face-crossing types of the set, chained after its mesh-edge lines. They are
            // selected by type and object; `materials` globs select mesh edges only.
            let curve_types = set.types.intersection(LineKinds::CURVE_TYPES);
            if !curve_types.is_empty() && set.materials.is_empty() && Self::objects_match(mesh, set)
            {
                let mut copts = opts;
                copts.types = LineTypes::from_mask(curve_types);
                let bvh = self.bvh.as_ref().map(|(_, b)| b);
                self.curves
                    .extract(mesh, topo, bvh, &view, &copts, &mut out.strokes)?;
                out.edges += self.curves.stats().segments.iter().sum::<usize>();
            }
            if out.edges == 0 && !self.warned.contains(&name) {
                self.warnings.push(format!(
                    "line set `{}` selected no lines (types {}{}{}); check its selection",
                    crate::io::display_name(&name),
                    set.types.names().collect::<Vec<_>>().join(", "),
                    globs_note("materials", &set.materials),
                    globs_note("objects", &set.objects),
                ));
                self.warned.push(name);
            }
            if style.min_length_px > 0.0 {
                let min = style.min_length_px * scale;
                let positions = &topo.welded_positions;
                let set_strokes = &out.strokes;
                let keep: Vec<bool> = set_strokes
                    .strokes
                    .iter()
                    .map(|r| screen_length(set_strokes, r, positions, camera) >= min)
                    .collect();
                let mut k = keep.iter();
                out.strokes.strokes.retain(|_| *k.next().unwrap_or(&true));
            }
            stats.strokes += out.strokes.strokes.len();
            let chain_time = tc.elapsed();
            stats.chain += chain_time;
            let tt = Instant::now();
            Self::widths(
                &mut self.normals,
                &mut self.normals_for,
                mesh,
                topo,
                camera,
                shading,
                style,
                set,
                out,
            );
            out.geometry.clear();
            if tessellate {
                let offset = camera.radius * DEPTH_OFFSET;
                project_strokes_lifted(
                    &out.strokes,
                    &topo.welded_positions,
                    &out.widths,
                    |p, lift| {
                        let q = camera.project(p + camera.view_dir_at(p) * (offset + lift));
                        (q.z >= 0.0 && q.z <= 1.0).then_some(q)
                    },
                    &mut self.screen,
                );
                blend_widths(&mut self.screen, style.width_blend_px * scale);
                let screen = match out.dash {
                    Some(pattern) => {
                        dash_strokes(&self.screen, pattern, &mut self.dashed);
                        &self.dashed
                    }
                    None => &self.screen,
                };
                self.tess
                    .tessellate_all(screen, &out.style, &mut out.geometry);
                stats.triangles += out.geometry.indices.len() / 3;
            }
            tess_time += tt.elapsed();
        }
        stats.tessellate = tess_time;
        self.stats = stats;
        Ok(())
    }

    /// Whether `set`'s `objects` globs (none: every object) match one of `mesh`'s objects.
    fn objects_match(mesh: &Mesh, set: &LineSet) -> bool {
        set.objects.is_empty()
            || mesh
                .objects
                .iter()
                .any(|o| LineSet::matches_any(&set.objects, o))
    }

    /// Fills `self.selected` with the extracted edges `set` selects, their types cut down to
    /// the set's.
    fn select(&mut self, mesh: &Mesh, topo: &Topology, set: &LineSet) {
        self.selected.clear();
        if !Self::objects_match(mesh, set) {
            return;
        }
        let by_material = !set.materials.is_empty();
        if by_material {
            self.material_ok.clear();
            self.material_ok.extend(
                mesh.materials
                    .iter()
                    .map(|m| LineSet::matches_any(&set.materials, &m.name)),
            );
        }
        for e in self.extractor.lines() {
            let kinds = e.kinds.intersection(set.types);
            if kinds.is_empty() {
                continue;
            }
            if by_material {
                let s = topo
                    .edge_face_start
                    .get(e.edge as usize)
                    .copied()
                    .unwrap_or(0);
                let t = topo
                    .edge_face_start
                    .get(e.edge as usize + 1)
                    .copied()
                    .unwrap_or(0);
                let faces = topo.edge_faces.get(s as usize..t as usize).unwrap_or(&[]);
                let hit = faces.iter().any(|&f| {
                    mesh.material_ids
                        .get(f as usize)
                        .and_then(|&m| self.material_ok.get(m as usize))
                        .copied()
                        .unwrap_or(false)
                });
                if !hit {
                    continue;
                }
            }
            self.selected.push(LineEdge {
                edge: e.edge,
                kinds,
            });
        }
    }

    /// Per-point widths of `out.strokes` for `set`.
    #[allow(clippy::too_many_arguments, reason = "split borrows of the pass")]
    fn widths(
        normals: &mut Vec<Vec3>,
        normals_for: &mut Option<(Generation, usize, usize)>,
        mesh: &Mesh,
        topo: &Topology,
        camera: &Camera,
        shading: &ShadingParams,
        style: &LineStyle,
        set: &LineSet,
        out: &mut SetStrokes,
    ) {
        let stroke = out.style;
        match set.width_from {
            WidthFrom::Darkness | WidthFrom::Constant => {
                let key = (
                    topo.generation,
                    mesh.indices.len(),
                    topo.welded_positions.len(),
                );
                if *normals_for != Some(key) {
                    welded_vertex_normals(mesh, topo, normals);
                    *normals_for = Some(key);
                }
                let l = camera.light_world(shading);
                let mode = style.darkness;
                stroke_widths(
                    &out.strokes,
                    normals,
                    |n| darkness(mode, shading, l, n),
                    &stroke,
                    &mut out.widths,
                );
            }
            WidthFrom::Depth => {
                // 0 at the front of the bounding sphere, 1 at its back.
                let forward = (camera.target - camera.eye).normalize_or_zero();
                let centre = (camera.target - camera.eye).dot(forward);
                let r = camera.radius.max(f32::MIN_POSITIVE);
                let positions = &topo.welded_positions;
                let strokes = &out.strokes;
                out.widths.clear();
                out.widths.extend(strokes.vertices.iter().map(|&v| {
                    let p = strokes.position(v, positions).unwrap_or(camera.target);
                    let t = ((p - camera.eye).dot(forward) - (centre - r)) / (2.0 * r);
                    stroke.width(1.0 - t)
                }));
            }
        }
    }
}

fn globs_note(key: &str, globs: &[String]) -> String {
    if globs.is_empty() {
        String::new()
    } else {
        let list: Vec<String> = globs
            .iter()
            .map(|g| format!("`{}`", crate::io::display_name(g)))
            .collect();
        format!("; {key} {}", list.join(", "))
    }
}
