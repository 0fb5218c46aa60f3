//! Frame statistics: what the overlay shows and `--stats` prints once a second.

use std::time::{Duration, Instant};

/// What one delivered 3D frame cost and held.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct FrameInfo {
    /// Mesh triangles.
    pub triangles: usize,
    /// Triangles the renderer sent to the GPU (fewer when clusters facing away are culled; see
    /// `FrameReport::drawn_triangles`).
    pub triangles_sent: usize,
    /// Line edges extracted (all enabled line types).
    pub line_edges: usize,
    /// Strokes after chaining.
    pub strokes: usize,
    /// Triangles of stroke geometry.
    pub stroke_triangles: usize,
    /// Lines thread: extraction, chaining, widths, projection, tessellation.
    pub lines: Duration,
    /// Render thread: the GPU frame including upload of the strokes and the read-back.
    pub render: Duration,
    /// The read-back part of `render`.
    pub readback: Duration,
    /// Whether the frame was drawn with 4x MSAA (off at motion quality).
    pub msaa: bool,
}

/// Averages over the last second, and the time of the last report.
#[derive(Debug)]
pub(crate) struct Stats {
    window_start: Instant,
    frames: u32,
    lines: Duration,
    render: Duration,
    readback: Duration,
    ui: Duration,
    ui_frames: u32,
    dropped: u32,
    last: FrameInfo,
    /// Render workers taking frames in turn (their frames overlap, so `render` can exceed the
    /// time between frames).
    pub workers: u32,
    /// The last completed second's summary.
    pub summary: Summary,
    /// The last summary of a second in which frames were drawn (at least two, within
    /// [`ACTIVE_SPAN`]): what the overlay shows, so an idle view never reads "0.0 fps".
    pub active: Option<Summary>,
}

/// A window longer than this (the view sat idle inside it) gives no frame rate.
pub(crate) const ACTIVE_SPAN: Duration = Duration::from_millis(1500);

/// One second's averages.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Summary {
    /// Delivered 3D frames per second.
    pub fps: f64,
    /// Mean time between delivered 3D frames, ms.
    pub frame_ms: f64,
    /// Mean lines-thread time per frame, ms.
    pub lines_ms: f64,
    /// Mean render-thread time per frame, ms.
    pub render_ms: f64,
    /// Mean read-back time per frame (part of `render_ms`), ms.
    pub readback_ms: f64,
    /// Mean UI (egui + present) time per window frame, ms.
    pub ui_ms: f64,
    /// Window frames per second.
    pub ui_fps: f64,
    /// Render workers taking frames in turn.
    pub workers: u32,
    /// Frames per second that arrived after a newer one was shown (another worker was
    /// faster), and were dropped.
    pub dropped_fps: f64,
    /// The newest frame's counts.
    pub last: FrameInfo,
}

impl Stats {
    /// Empty statistics starting now.
    pub fn new() -> Self {
        Self {
            window_start: Instant::now(),
            frames: 0,
            lines: Duration::ZERO,
            render: Duration::ZERO,
            readback: Duration::ZERO,
            ui: Duration::ZERO,
            ui_frames: 0,
            dropped: 0,
            last: FrameInfo::default(),
            workers: 1,
            summary: Summary::default(),
            active: None,
        }
    }

    /// Records a delivered 3D frame.
    pub fn frame(&mut self, info: FrameInfo) {
        self.frames += 1;
        self.lines += info.lines;
        self.render += info.render;
        self.readback += info.readback;
        self.last = info;
    }

    /// Records a 3D frame that came after a newer one and was not shown.
    pub fn dropped(&mut self) {
        self.dropped += 1;
    }

    /// Records one UI frame's time.
    pub fn ui(&mut self, t: Duration) {
        self.ui += t;
        self.ui_frames += 1;
    }

    /// Closes the current one-second window when it is over, returning its summary.
    pub fn tick(&mut self, now: Instant) -> Option<Summary> {
        self.close(now, Duration::from_secs(1))
    }

    /// Closes the current window however short it is (at exit), if it saw a frame.
    pub fn finish(&mut self, now: Instant) -> Option<Summary> {
        if self.frames == 0 && self.ui_frames == 0 && self.dropped == 0 {
            return None;
        }
        self.close(now, Duration::from_nanos(1))
    }

    fn close(&mut self, now: Instant, min: Duration) -> Option<Summary> {
        let span = now.saturating_duration_since(self.window_start);
        if span < min {
            return None;
        }
        let secs = span.as_secs_f64();
        let per = |d: Duration, n: u32| {
            if n == 0 {
                0.0
            } else {
                d.as_secs_f64() * 1e3 / f64::from(n)
            }
        };
        let s = Summary {
            fps: f64::from(self.frames) / secs,
            frame_ms: if self.frames == 0 {
                0.0
            } else {
                secs * 1e3 / f64::from(self.frames)
            },
            lines_ms: per(self.lines, self.frames),
            render_ms: per(self.render, self.frames),
            readback_ms: per(self.readback, self.frames),
            ui_ms: per(self.ui, self.ui_frames),
            ui_fps: f64::from(self.ui_frames) / secs,
            workers: self.workers,
            dropped_fps: f64::from(self.dropped) / secs,
            last: self.last,
        };
        self.summary = s;
        if self.frames >= 2 && span <= ACTIVE_SPAN {
            self.active = Some(s);
        }
        self.window_start = now;
        self.frames = 0;
        self.ui_frames = 0;
        self.dropped = 0;
        self.lines = Duration::ZERO;
        self.render = Duration::ZERO;
        self.readback = Duration::ZERO;
        self.ui = Duration::ZERO;
        Some(s)
    }
}

impl Summary {
    /// The one-line report `--stats` prints.
    pub fn line(&self) -> String {
        let dropped = if self.dropped_fps > 0.0 {
            format!(", {:.1}/s late and dropped", self.dropped_fps)
        } else {
            String::new()
        };
        format!(
            "fps {:5.1}  frame {:6.1} ms  (lines {:5.1} ms, render {:5.1} ms incl. read-back \
             {:4.1} ms on {} worker{}{dropped}, ui {:5.1} ms at {:4.1} fps)  msaa {}  \
             triangles {} ({} sent)  line edges {}  strokes {}  stroke triangles {}",
            self.fps,
            self.frame_ms,
            self.lines_ms,
            self.render_ms,
            self.readback_ms,
            self.workers,
            if self.workers == 1 { "" } else { "s" },
            self.ui_ms,
            self.ui_fps,
            if self.last.msaa { "on" } else { "off" },
            self.last.triangles,
            self.last.triangles_sent,
            self.last.line_edges,
            self.last.strokes,
            self.last.stroke_triangles
        )
    }
}

impl Summary {
    /// The overlay's first line: the last active second's figures (see [`Stats::active`]),
    /// marked `idle` when the latest second drew no frames, or `idle` alone before any.
    pub fn overlay_line(stats: &Stats) -> String {
        let (current, active) = (&stats.summary, stats.active.as_ref());
        let figures = |s: &Summary| {
            format!(
                "{:.1} fps   {:.1} ms/frame   lines {:.1} ms   render {:.1} ms   ui {:.1} ms",
                s.fps, s.frame_ms, s.lines_ms, s.render_ms, s.ui_ms
            )
        };
        match active {
            Some(a) if a == current => figures(a),
            Some(a) => format!("idle (last active: {})", figures(a)),
            None => "idle".to_owned(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_idle_view_shows_the_last_active_figures() {
        let mut s = Stats::new();
        let t0 = s.window_start;
        assert_eq!(Summary::overlay_line(&s), "idle");
        for _ in 0..10 {
            s.frame(FrameInfo::default());
        }
        s.tick(t0 + Duration::from_secs(1)).unwrap();
        let line = Summary::overlay_line(&s);
        assert!(line.starts_with("10.0 fps"), "{line}");
        // A minute with one frame: never "0.0 fps" nor thousands of ms per frame.
        s.frame(FrameInfo::default());
        s.tick(t0 + Duration::from_secs(61)).unwrap();
        let line = Summary::overlay_line(&s);
        assert!(line.starts_with("idle (last active: 10.0 fps"), "{line}");
        assert!(
            !line.contains("0.0 fps   ") || line.contains("10.0 fps"),
            "{line}"
        );
        assert!(!line.contains("60000"), "{line}");
    }

    #[test]
    fn one_second_windows_average_frames() {
        let mut s = Stats::new();
        let t0 = s.window_start;
        for _ in 0..20 {
            s.frame(FrameInfo {
                triangles: 7,
                lines: Duration::from_millis(2),
                render: Duration::from_millis(10),
                readback: Duration::from_millis(3),
                ..FrameInfo::default()
            });
            s.ui(Duration::from_millis(4));
        }
        assert!(s.tick(t0 + Duration::from_millis(500)).is_none());
        let sum = s.tick(t0 + Duration::from_secs(2)).unwrap();
        assert!((sum.fps - 10.0).abs() < 1e-9);
        assert!((sum.frame_ms - 100.0).abs() < 1e-9);
        assert!((sum.lines_ms - 2.0).abs() < 1e-9);
        assert!((sum.render_ms - 10.0).abs() < 1e-9);
        assert!((sum.readback_ms - 3.0).abs() < 1e-9);
        assert!((sum.ui_ms - 4.0).abs() < 1e-9);
        assert_eq!(sum.last.triangles, 7);
        assert!(sum.line().contains("triangles 7"));
        assert!(sum.line().contains("on 1 worker,"), "{}", sum.line());
        assert!(!sum.line().contains("dropped"), "{}", sum.line());
        // The next window starts empty.
        let next = s.tick(t0 + Duration::from_secs(4)).unwrap();
        assert_eq!(next.fps, 0.0);
        assert_eq!(next.frame_ms, 0.0);
        // At exit a short window still reports, but only if it saw frames.
        assert!(s.finish(t0 + Duration::from_secs(5)).is_none());
        s.frame(FrameInfo::default());
        let last = s.finish(t0 + Duration::from_millis(4500)).unwrap();
        assert!((last.fps - 2.0).abs() < 1e-9);
    }

    #[test]
    fn dropped_frames_are_counted_apart() {
        let mut s = Stats::new();
        let t0 = s.window_start;
        s.frame(FrameInfo::default());
        s.dropped();
        s.dropped();
        let sum = s.tick(t0 + Duration::from_secs(2)).unwrap();
        assert!((sum.fps - 0.5).abs() < 1e-9);
        assert!((sum.dropped_fps - 1.0).abs() < 1e-9);
        assert!(
            sum.line().contains("1.0/s late and dropped"),
            "{}",
            sum.line()
        );
        // A window with only a dropped frame still reports at exit.
        s.dropped();
        assert!(s.finish(t0 + Duration::from_secs(3)).is_some());
    }
}
