//! Pen-plotter output: centre lines merged where their ends meet and ordered to cut pen-up
//! travel ([`plot_order`]).

use std::collections::HashMap;

use glam::Vec2;

/// An open or closed polyline for [`plot_order`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Polyline {
    /// Points in pixels.
    pub points: Vec<Vec2>,
    /// Whether the last point joins the first.
    pub closed: bool,
}

impl Polyline {
    fn first(&self) -> Option<Vec2> {
        self.points.first().copied()
    }
    fn last(&self) -> Option<Vec2> {
        if self.closed {
            self.first()
        } else {
            self.points.last().copied()
        }
    }
}

/// Pen-up travel of a plot, from [`plot_order`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlotterStats {
    /// Paths given.
    pub paths_in: usize,
    /// Paths after merging.
    pub paths_out: usize,
    /// Pen-up travel in pixels drawing the input in its order and direction: the sum of the
    /// distances from each path's end to the next one's start.
    pub travel_before_px: f64,
    /// The same for the output.
    pub travel_after_px: f64,
}

/// Pen-up travel in pixels between consecutive paths (from each end to the next start).
pub fn pen_up_travel(paths: &[Polyline]) -> f64 {
    let mut total = 0.0f64;
    let mut prev: Option<Vec2> = None;
    for p in paths {
        if let (Some(e), Some(s)) = (prev, p.first()) {
            total += f64::from(e.distance(s));
        }
        if let Some(e) = p.last() {
            prev = Some(e);
        }
    }
    total
}

/// Orders paths for a pen plotter: merges open paths whose ends lie within `merge_px` of each
/// other (end to start, reversing one when needed), then orders them greedily, each time going
/// to the nearest start or end of a path not drawn yet (drawing it reversed when its end is
/// nearer), starting from the first path's start. When that gives more travel than the input
/// order (the heuristic can lose on an input that is already well ordered), the input is
/// returned unchanged, so the travel never grows. Returns the paths and the travel before and
/// after.
///
/// Non-finite points and empty paths are dropped. Runs in `O(n log n)`-ish time with a uniform
/// grid over path ends.
pub fn plot_order(paths: Vec<Polyline>, merge_px: f32) -> (Vec<Polyline>, PlotterStats) {
    let mut stats = PlotterStats {
        paths_in: paths.len(),
        travel_before_px: pen_up_travel(&paths),
        ..PlotterStats::default()
    };
    let paths: Vec<Polyline> = paths
        .into_iter()
        .map(|mut p| {
            p.points.retain(|q| q.is_finite());
            p
        })
        .filter(|p| !p.points.is_empty())
        .collect();
    let merge_px = if merge_px.is_finite() {
        merge_px.max(0.0)
    } else {
        0.0
    };
    let input_travel = pen_up_travel(&paths);
    let merged = merge_paths(paths.clone(), merge_px);
    let ordered = greedy_order(merged);
    let greedy_travel = pen_up_travel(&ordered);
    // Greedy is a heuristic: on an input already in a good order it can be worse; never return
    // more travel than the input's.
    let (ordered, travel) = if greedy_travel <= input_travel {
        (ordered, greedy_travel)
    } else {
        (paths, input_travel)
    };
    stats.paths_out = ordered.len();
    stats.travel_after_px = travel;
    (ordered, stats)
}

/// A uniform grid over path end points (`id = path * 2 + (0 start, 1 end)`), with lazy removal.
struct EndGrid {
    origin: Vec2,
    cell: f32,
    dims: (i64, i64),
    cells: HashMap<(i64, i64), Vec<u32>>,
}

impl EndGrid {
    fn new(paths: &[Polyline], cell: Option<f32>) -> EndGrid {
        let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
        for p in paths {
            for q in [p.first(), p.last()].into_iter().flatten() {
                lo = lo.min(q);
                hi = hi.max(q);
            }
        }
        if !lo.is_finite() {
            lo = Vec2::ZERO;
            hi = Vec2::ONE;
        }
        let ext = (hi - lo).max(Vec2::splat(1e-3));
        let cell = cell
            .filter(|c| *c > 0.0)
            .unwrap_or_else(|| (ext.x * ext.y / (paths.len().max(1) as f32)).sqrt())
            .max(ext.max_element() / 4096.0)
            .max(1e-3);
        let dims = ((ext.x / cell) as i64 + 1, (ext.y / cell) as i64 + 1);
        let mut g = EndGrid {
            origin: lo,
            cell,
            dims,
            cells: HashMap::new(),
        };
        for (i, p) in paths.iter().enumerate() {
            if let Some(s) = p.first() {
                g.insert(s, (i * 2) as u32);
            }
            if !p.closed
                && let Some(e) = p.last()
            {
                g.insert(e, (i * 2 + 1) as u32);
            }
        }
        g
    }
    fn key(&self, p: Vec2) -> (i64, i64) {
        let k = ((p - self.origin) / self.cell).floor();
        (k.x as i64, k.y as i64)
    }
    fn insert(&mut self, p: Vec2, id: u32) {
        let k = self.key(p);
        self.cells.entry(k).or_default().push(id);
    }
    /// The nearest live end to `p` (within `max_dist` when given), by squared distance.
    fn nearest(
        &mut self,
        p: Vec2,
        paths: &[Polyline],
        used: &[bool],
        max_dist: Option<f32>,
    ) -> Option<u32> {
        let (cx, cy) = self.key(p);
        let end_of = |id: u32| {
            let path = &paths[(id / 2) as usize];
            if id.is_multiple_of(2) {
                path.first()
            } else {
                path.last()
            }
        };
        let mut best: Option<(f32, u32)> = None;
        let max_r = match max_dist {
            Some(d) => (d / self.cell).ceil() as i64 + 1,
            None => self.dims.0.max(self.dims.1) + cx.abs().max(cy.abs()) + 1,
        };
        for r in 0..=max_r {
            for dx in -r..=r {
                for dy in -r..=r {
                    if dx.abs() != r && dy.abs() != r {
                        continue;
                    }
                    let Some(ids) = self.cells.get_mut(&(cx + dx, cy + dy)) else {
                        continue;
                    };
                    ids.retain(|&id| !used[(id / 2) as usize]);
                    for &id in ids.iter() {
                        if let Some(q) = end_of(id) {
                            let d = q.distance_squared(p);
                            if best.is_none_or(|(bd, bid)| d < bd || (d == bd && id < bid)) {
                                best = Some((d, id));
                            }
                        }
                    }
                }
            }
            // Ends in ring r+1 or beyond are at least r * cell away.
            if let Some((bd, _)) = best {
                let reach = r as f32 * self.cell;
                if bd <= reach * reach {
                    break;
                }
            }
        }
        match (best, max_dist) {
            (Some((d, id)), Some(m)) if d <= m * m => Some(id),
            (Some((_, id)), None) => Some(id),
            _ => None,
        }
    }
}

/// Joins open paths whose ends coincide (within `tol`).
fn merge_paths(paths: Vec<Polyline>, tol: f32) -> Vec<Polyline> {
    let mut grid = EndGrid::new(&paths, Some(tol.max(1e-3) * 4.0));
    let mut used = vec![false; paths.len()];
    let mut out = Vec::with_capacity(paths.len());
    for i in 0..paths.len() {
        if used[i] {
            continue;
        }
        used[i] = true;
        let mut chain = paths[i].clone();
        if !chain.closed {
            // Extend at the end, then (reversed) at the other end.
            for _ in 0..2 {
                while let Some(end) = chain.last() {
                    let Some(id) = grid.nearest(end, &paths, &used, Some(tol)) else {
                        break;
                    };
                    let j = (id / 2) as usize;
                    used[j] = true;
                    let pts = &paths[j].points;
                    if id.is_multiple_of(2) {
                        chain.points.extend_from_slice(&pts[1..]);
                    } else {
                        chain.points.extend(pts.iter().rev().skip(1));
                    }
                }
                chain.points.reverse();
            }
            if chain.points.len() > 3
                && let (Some(a), Some(b)) = (chain.points.first(), chain.points.last())
                && a.distance(*b) <= tol
            {
                chain.points.pop();
                chain.closed = true;
            }
        }
        out.push(chain);
    }
    out
}

/// Greedy nearest-neighbour ordering (see [`plot_order`]).
fn greedy_order(mut paths: Vec<Polyline>) -> Vec<Polyline> {
    let mut grid = EndGrid::new(&paths, None);
    let mut used = vec![false; paths.len()];
    let mut order = Vec::with_capacity(paths.len());
    let mut pen = paths
        .first()
        .and_then(Polyline::first)
        .unwrap_or(Vec2::ZERO);
    while order.len() < paths.len() {
        let Some(id) = grid.nearest(pen, &paths, &used, None) else {
            break;
        };
        let j = (id / 2) as usize;
        used[j] = true;
        if id % 2 == 1 {
            paths[j].points.reverse();
        }
        pen = paths[j].last().unwrap_or(pen);
        order.push(j);
    }
    // Anything the grid missed (cannot happen for finite points) keeps its place at the end.
    for (j, u) in used.iter().enumerate() {
        if !u {
            order.push(j);
        }
    }
    let mut slots: Vec<Option<Polyline>> = paths.into_iter().map(Some).collect();
    order.into_iter().filter_map(|j| slots[j].take()).collect()
}
