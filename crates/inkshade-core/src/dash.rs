//! Dashes: screen-space strokes cut into `[on, off]` pieces before tessellation, for the raster
//! (and for variable-width SVG outlines, where `stroke-dasharray` cannot apply).
//!
//! The pattern restarts at the start of every stroke and runs on across its vertices (and over
//! the closing segment of a closed stroke), so a dash bends with the line. Each dash is an open
//! stroke whose end points are interpolated (position, depth and width linearly along the
//! segment they fall on).
//!
//! A segment longer than [`MAX_DASHED_SEGMENT_PX`] (far beyond any canvas: only a point
//! projected near infinity makes one) is kept solid, so the number of dashes is bounded by the
//! canvas, whatever the input.

use crate::stroke::{ScreenPoint, ScreenStroke, ScreenStrokes};

/// Segments longer than this (pixels) are not cut into dashes.
pub const MAX_DASHED_SEGMENT_PX: f32 = 16384.0;

/// Cuts every stroke of `input` into dashes of `on` pixels separated by gaps of `off` pixels,
/// into `out` (replacing its contents). A pattern with a non-finite or non-positive entry
/// copies the strokes unchanged.
pub fn dash_strokes(input: &ScreenStrokes, [on, off]: [f32; 2], out: &mut ScreenStrokes) {
    out.points.clear();
    out.strokes.clear();
    let valid = on.is_finite() && off.is_finite() && on > 0.0 && off > 0.0;
    for (si, s) in input.strokes.iter().enumerate() {
        let pts = input.stroke_points(si);
        if !valid || pts.len() < 2 {
            let start = out.points.len() as u32;
            out.points.extend_from_slice(pts);
            out.strokes.push(ScreenStroke { start, ..*s });
            continue;
        }
        let closing = (s.closed && pts.len() > 2).then(|| (pts[pts.len() - 1], pts[0]));
        let segments = pts.windows(2).map(|w| (w[0], w[1])).chain(closing);
        let mut dash = Dasher {
            out,
            stroke: s.stroke,
            open: None,
        };
        // Position within the period [0, on + off): drawing while below `on`.
        let mut t = 0.0f32;
        for (a, b) in segments {
            let len = a.pos.distance(b.pos);
            if !len.is_finite() || len > MAX_DASHED_SEGMENT_PX {
                // Solid: draw it as one piece, and the pattern restarts after it.
                dash.finish();
                dash.point(a);
                dash.point(b);
                dash.finish();
                t = 0.0;
                continue;
            }
            if len == 0.0 {
                continue;
            }
            let mut at = 0.0f32;
            while at < len {
                if t < on {
                    if dash.open.is_none() {
                        dash.point(lerp(a, b, at / len));
                    }
                    let step = on - t;
                    if step >= len - at {
                        t += len - at;
                        at = len;
                        dash.point(b);
                    } else {
                        at += step;
                        t = on;
                        dash.point(lerp(a, b, at / len));
                        dash.finish();
                    }
                } else {
                    let step = on + off - t;
                    if step >= len - at {
                        t += len - at;
                        at = len;
                    } else {
                        at += step;
                        t = 0.0;
                    }
                }
            }
        }
        dash.finish();
    }
}

/// The open dash being written.
struct Dasher<'a> {
    out: &'a mut ScreenStrokes,
    stroke: u32,
    /// Index of the open dash's first point.
    open: Option<u32>,
}

impl Dasher<'_> {
    fn point(&mut self, p: ScreenPoint) {
        if self.open.is_none() {
            self.open = Some(self.out.points.len() as u32);
        }
        self.out.points.push(p);
    }

    fn finish(&mut self) {
        if let Some(start) = self.open.take() {
            let len = self.out.points.len() as u32 - start;
            if len >= 2 {
                self.out.strokes.push(ScreenStroke {
                    start,
                    len,
                    closed: false,
                    stroke: self.stroke,
                });
            } else {
                self.out.points.truncate(start as usize);
            }
        }
    }
}

fn lerp(a: ScreenPoint, b: ScreenPoint, f: f32) -> ScreenPoint {
    ScreenPoint {
        pos: a.pos.lerp(b.pos, f),
        depth: a.depth + (b.depth - a.depth) * f,
        width: a.width + (b.width - a.width) * f,
        source: if f < 0.5 { a.source } else { b.source },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec2;

    fn line(points: &[Vec2], closed: bool) -> ScreenStrokes {
        let mut s = ScreenStrokes::default();
        for (i, &pos) in points.iter().enumerate() {
            s.points.push(ScreenPoint {
                pos,
                depth: 0.5,
                width: 2.0,
                source: i as u32,
            });
        }
        s.strokes.push(ScreenStroke {
            start: 0,
            len: points.len() as u32,
            closed,
            stroke: 0,
        });
        s
    }

    fn lengths(s: &ScreenStrokes) -> Vec<f32> {
        (0..s.strokes.len())
            .map(|i| {
                s.stroke_points(i)
                    .windows(2)
                    .map(|w| w[0].pos.distance(w[1].pos))
                    .sum()
            })
            .collect()
    }

    #[test]
    fn a_straight_line_gets_whole_dashes_and_a_last_partial_one() {
        let input = line(&[Vec2::ZERO, Vec2::new(30.0, 0.0)], false);
        let mut out = ScreenStrokes::default();
        dash_strokes(&input, [4.0, 3.0], &mut out);
        // 0-4, 7-11, 14-18, 21-25, 28-30.
        let l = lengths(&out);
        assert_eq!(l.len(), 5, "{l:?}");
        for &x in &l[..4] {
            assert!((x - 4.0).abs() < 1e-4, "{l:?}");
        }
        assert!((l[4] - 2.0).abs() < 1e-4, "{l:?}");
        assert!((out.stroke_points(1)[0].pos.x - 7.0).abs() < 1e-4);
        assert!(out.strokes.iter().all(|s| !s.closed));
    }

    #[test]
    fn dashes_run_on_across_corners_and_the_closing_segment() {
        // A 10x10 square, closed: perimeter 40, period 10, so 4 dashes of 6.
        let sq = [
            Vec2::ZERO,
            Vec2::new(10.0, 0.0),
            Vec2::new(10.0, 10.0),
            Vec2::new(0.0, 10.0),
        ];
        let mut out = ScreenStrokes::default();
        dash_strokes(&line(&sq, true), [6.0, 4.0], &mut out);
        let l = lengths(&out);
        assert_eq!(l.len(), 4, "{l:?}");
        assert!(l.iter().all(|x| (x - 6.0).abs() < 1e-4), "{l:?}");
        // The second dash starts 10 along the perimeter, at the corner (10, 0).
        let p = out.stroke_points(1);
        assert!((p[0].pos - Vec2::new(10.0, 0.0)).length() < 1e-4, "{p:?}");
    }

    #[test]
    fn a_far_away_point_keeps_the_dash_count_bounded() {
        let input = line(
            &[Vec2::ZERO, Vec2::new(1e30, 0.0), Vec2::new(1e30, 5.0)],
            false,
        );
        let mut out = ScreenStrokes::default();
        dash_strokes(&input, [1.0, 1.0], &mut out);
        assert!(out.strokes.len() <= 4, "{}", out.strokes.len());
    }

    #[test]
    fn a_bad_pattern_copies_the_strokes() {
        let input = line(&[Vec2::ZERO, Vec2::new(30.0, 0.0)], false);
        let mut out = ScreenStrokes::default();
        dash_strokes(&input, [0.0, 3.0], &mut out);
        assert_eq!(out.strokes.len(), 1);
        assert_eq!(out.points.len(), 2);
    }
}
