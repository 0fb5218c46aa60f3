//! [`PixelRect`]: a rectangle of window pixels, the one form every part of the present path
//! passes rectangles in (damage, the overlay's bands, copies, scissors, the view's place).
//!
//! It is stored as half-open corners `[x0, x1) x [y0, y1)` with `x0 <= x1` and `y0 <= y1`, so
//! no operation on it can overflow. The libraries at its edges take other forms, converted where
//! they are called: wgpu's copies and scissors and softbuffer's damage take origin and size
//! ([`PixelRect::x0`], [`PixelRect::y0`], [`PixelRect::width`], [`PixelRect::height`]), and
//! `inkshade_gpu` returns rectangles (its hole-redraw rectangles) as `[x0, y0, x1, y1]` arrays,
//! which [`PixelRect::from_corners`] takes.

/// A rectangle of pixels: columns `x0..x1`, rows `y0..y1` (half-open; empty when either range
/// is).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct PixelRect {
    x0: u32,
    y0: u32,
    x1: u32,
    y1: u32,
}

impl PixelRect {
    /// The rectangle with corners `(x0, y0)` (inside) and `(x1, y1)` (just outside); an end
    /// before its start gives an empty range at the start.
    pub fn from_corners(x0: u32, y0: u32, x1: u32, y1: u32) -> PixelRect {
        PixelRect {
            x0,
            y0,
            x1: x1.max(x0),
            y1: y1.max(y0),
        }
    }

    /// The `w` by `h` rectangle whose top left pixel is `(x, y)` (cut at `u32::MAX`).
    pub fn from_origin_size(x: u32, y: u32, w: u32, h: u32) -> PixelRect {
        PixelRect::from_corners(x, y, x.saturating_add(w), y.saturating_add(h))
    }

    /// The whole of a `size` window (`[width, height]`).
    pub fn of_size(size: [u32; 2]) -> PixelRect {
        PixelRect::from_corners(0, 0, size[0], size[1])
    }

    /// The first column.
    pub fn x0(self) -> u32 {
        self.x0
    }

    /// The first row.
    pub fn y0(self) -> u32 {
        self.y0
    }

    /// The column just right of the last.
    pub fn x1(self) -> u32 {
        self.x1
    }

    /// The row just below the last.
    pub fn y1(self) -> u32 {
        self.y1
    }

    /// Columns.
    pub fn width(self) -> u32 {
        self.x1 - self.x0
    }

    /// Rows.
    pub fn height(self) -> u32 {
        self.y1 - self.y0
    }

    /// Whether it holds no pixel.
    pub fn is_empty(self) -> bool {
        self.x1 <= self.x0 || self.y1 <= self.y0
    }

    /// The part of the signed half-open rectangle `[x0, y0, x1, y1]` that lies inside `self`:
    /// each corner clamped to `self`, so that an empty result still lies at the clamped start.
    pub fn clamp(self, [x0, y0, x1, y1]: [i64; 4]) -> PixelRect {
        let cx = |v: i64| v.clamp(i64::from(self.x0), i64::from(self.x1)) as u32;
        let cy = |v: i64| v.clamp(i64::from(self.y0), i64::from(self.y1)) as u32;
        PixelRect::from_corners(cx(x0), cy(y0), cx(x1), cy(y1))
    }

    /// The pixels in both, or `None` when there are none.
    pub fn intersect(self, other: PixelRect) -> Option<PixelRect> {
        let r = PixelRect::from_corners(
            self.x0.max(other.x0),
            self.y0.max(other.y0),
            self.x1.min(other.x1),
            self.y1.min(other.y1),
        );
        (!r.is_empty()).then_some(r)
    }

    /// Whether every pixel of the non-empty `other` lies in `self` (false for an empty `other`).
    pub fn contains(self, other: PixelRect) -> bool {
        self.intersect(other) == Some(other)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(x: u32, y: u32, w: u32, h: u32) -> PixelRect {
        PixelRect::from_origin_size(x, y, w, h)
    }

    #[test]
    fn constructors_and_accessors_agree() {
        let a = PixelRect::from_corners(2, 3, 6, 8);
        assert_eq!(a, r(2, 3, 4, 5));
        assert_eq!(
            [a.x0(), a.y0(), a.x1(), a.y1(), a.width(), a.height()],
            [2, 3, 6, 8, 4, 5]
        );
        assert_eq!(PixelRect::of_size([7, 9]), r(0, 0, 7, 9));
        // An end before its start is an empty range at the start.
        let back = PixelRect::from_corners(5, 5, 1, 9);
        assert!(back.is_empty());
        assert_eq!((back.x0(), back.width(), back.height()), (5, 0, 4));
        // Sizes past the end of u32 are cut.
        let far = r(u32::MAX - 1, 0, u32::MAX, 4);
        assert_eq!((far.x1(), far.width()), (u32::MAX, 1));
    }

    #[test]
    fn rectangles_intersect_or_not() {
        assert_eq!(
            r(0, 0, 10, 10).intersect(r(5, 5, 10, 10)),
            Some(r(5, 5, 5, 5))
        );
        assert_eq!(r(0, 0, 10, 10).intersect(r(10, 0, 5, 5)), None);
        assert_eq!(
            r(2, 3, 4, 5).intersect(r(0, 0, 100, 100)),
            Some(r(2, 3, 4, 5))
        );
        assert_eq!(
            r(u32::MAX - 1, 0, u32::MAX, 4).intersect(r(0, 0, 9, 9)),
            None
        );
        assert_eq!(r(3, 3, 0, 4).intersect(r(0, 0, 9, 9)), None, "empty");
    }

    #[test]
    fn intersection_matches_a_pixel_by_pixel_oracle() {
        let rects = [
            r(0, 0, 6, 6),
            r(2, 1, 3, 4),
            r(5, 5, 1, 1),
            r(6, 0, 2, 2),
            r(1, 4, 0, 2),
        ];
        let pixels = |a: PixelRect| {
            (0..10u32)
                .flat_map(|y| (0..10u32).map(move |x| (x, y)))
                .filter(move |&(x, y)| x >= a.x0() && x < a.x1() && y >= a.y0() && y < a.y1())
                .collect::<Vec<_>>()
        };
        for a in rects {
            for b in rects {
                let both: Vec<_> = pixels(a)
                    .into_iter()
                    .filter(|p| pixels(b).contains(p))
                    .collect();
                let got = a.intersect(b).map(pixels).unwrap_or_default();
                assert_eq!(got, both, "{a:?} and {b:?}");
                assert_eq!(a.contains(b), !pixels(b).is_empty() && both == pixels(b));
            }
        }
    }

    #[test]
    fn signed_rectangles_are_clamped_inside() {
        let window = PixelRect::of_size([40, 30]);
        assert_eq!(window.clamp([-5, -5, 10, 10]), r(0, 0, 10, 10));
        assert_eq!(window.clamp([30, 20, 100, 100]), r(30, 20, 10, 10));
        assert_eq!(window.clamp([2, 3, 4, 5]), r(2, 3, 2, 2));
        // Outside: empty, at the clamped start.
        let right = window.clamp([50, 5, 60, 9]);
        assert!(right.is_empty());
        assert_eq!((right.x0(), right.y0(), right.height()), (40, 5, 4));
        // Inside a rectangle that is not at the origin.
        assert_eq!(r(5, 5, 10, 10).clamp([0, 8, 9, 100]), r(5, 8, 4, 7));
        assert_eq!(
            window.clamp([i64::MIN, i64::MIN, i64::MAX, i64::MAX]),
            window
        );
    }

    #[test]
    fn containment() {
        assert!(r(0, 0, 10, 10).contains(r(2, 2, 3, 3)));
        assert!(r(0, 0, 10, 10).contains(r(0, 0, 10, 10)));
        assert!(!r(0, 0, 10, 10).contains(r(8, 8, 3, 3)));
        assert!(
            !r(0, 0, 10, 10).contains(r(2, 2, 0, 3)),
            "an empty rectangle"
        );
    }
}
