//! Temporal stability of lines in an animation: how many line pixels change between two
//! consecutive frames, and how many of those changes the motion cannot explain (flicker).
//!
//! # The metric
//! Take the line pixels of frames `k` and `k + 1` (masks `A` and `B`, e.g. from lines-only
//! renders) and the largest distance `d` in pixels that any point of the model moves on screen
//! between the two cameras ([`max_motion_px`]). Then
//! - the **changed** pixels are `A xor B`: line pixels that appear or vanish;
//! - a changed pixel is **explained by motion** when the other frame has a line pixel within
//!   `d + 1` pixels of it (a line that moved, at most as far as the surface moved, plus one
//!   pixel of rasterization);
//! - the rest is **flicker**: a line that popped in or out where no line was nearby, such as a
//!   tiny silhouette loop on near-grazing faces, or a stroke that is present in one frame and
//!   gone in the next.
//!
//! Each count is reported as a share of `|A ∪ B|`. A perfectly stable animation has a flicker
//! share of 0 whatever its motion; the changed share grows with the speed of the turn. The
//! motion bound is the largest over the model, so the flicker share errs low, not high: what it
//! reports is certainly flicker.
//!
//! Distances come from an exact Euclidean distance transform (Felzenszwalb and Huttenlocher,
//! "Distance Transforms of Sampled Functions", 2012).

use glam::Vec3;

use crate::camera::Camera;

/// The line pixels of one frame.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LineMask {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height` flags, row-major from the top-left: `true` where a line is.
    pub pixels: Vec<bool>,
}

impl LineMask {
    /// The mask of an RGBA8 image of dark lines on a light background: a pixel is a line pixel
    /// when its mean of R, G and B is below half. Returns `None` when `rgba8` is not
    /// `width * height * 4` bytes.
    pub fn from_dark_lines(width: u32, height: u32, rgba8: &[u8]) -> Option<Self> {
        if rgba8.len() != width as usize * height as usize * 4 {
            return None;
        }
        let pixels = rgba8
            .chunks_exact(4)
            .map(|p| u32::from(p[0]) + u32::from(p[1]) + u32::from(p[2]) < 3 * 128)
            .collect();
        Some(Self {
            width,
            height,
            pixels,
        })
    }

    /// Number of line pixels.
    pub fn count(&self) -> usize {
        self.pixels.iter().filter(|&&p| p).count()
    }
}

/// How the lines changed between two frames (see the [module docs](self)).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameChange {
    /// Pixels that are line pixels in either frame (`|A ∪ B|`).
    pub union: usize,
    /// Pixels that are line pixels in exactly one frame (`|A xor B|`).
    pub changed: usize,
    /// Changed pixels with no line pixel of the other frame within the motion bound.
    pub flicker: usize,
    /// The motion bound used, in pixels.
    pub motion_px: f32,
}

impl FrameChange {
    /// `changed / union` (0 when there are no line pixels).
    pub fn changed_share(&self) -> f64 {
        share(self.changed, self.union)
    }

    /// `(changed - flicker) / union`: the change the motion explains.
    pub fn motion_share(&self) -> f64 {
        share(self.changed - self.flicker, self.union)
    }

    /// `flicker / union`.
    pub fn flicker_share(&self) -> f64 {
        share(self.flicker, self.union)
    }
}

fn share(n: usize, of: usize) -> f64 {
    if of == 0 { 0.0 } else { n as f64 / of as f64 }
}

/// Compares the line masks of two consecutive frames, `motion_px` being the largest on-screen
/// motion of the model between them ([`max_motion_px`]). Returns `None` when the masks differ
/// in size or `motion_px` is negative or not finite.
pub fn compare(a: &LineMask, b: &LineMask, motion_px: f32) -> Option<FrameChange> {
    if a.width != b.width
        || a.height != b.height
        || a.pixels.len() != b.pixels.len()
        || !(motion_px.is_finite() && motion_px >= 0.0)
    {
        return None;
    }
    let reach = motion_px + 1.0;
    let reach2 = reach * reach;
    let da = squared_distances(a);
    let db = squared_distances(b);
    let mut out = FrameChange {
        motion_px,
        ..FrameChange::default()
    };
    for (i, (&pa, &pb)) in a.pixels.iter().zip(&b.pixels).enumerate() {
        if pa || pb {
            out.union += 1;
        }
        if pa != pb {
            out.changed += 1;
            // The distance to the nearest line pixel of the frame that lacks this one.
            let d2 = if pa { db[i] } else { da[i] };
            if d2 > reach2 {
                out.flicker += 1;
            }
        }
    }
    Some(out)
}

/// The largest distance in pixels that a point of `positions` moves on screen from camera `a`
/// to camera `b` (points outside either view volume are skipped). This bounds how far a line
/// on the model can move between the frames.
pub fn max_motion_px(positions: &[Vec3], a: &Camera, b: &Camera) -> f32 {
    positions
        .iter()
        .filter_map(|&p| {
            let (qa, qb) = (a.project(p), b.project(p));
            let inside = |q: Vec3| q.is_finite() && (0.0..=1.0).contains(&q.z);
            (inside(qa) && inside(qb)).then(|| qa.truncate().distance(qb.truncate()))
        })
        .fold(0.0, f32::max)
}

/// [`max_motion_px`] for a model that also deforms: point `i` is at `before[i]` under camera
/// `a` and at `after[i]` under camera `b` (an animation frame's vertices). Pairs beyond the
/// shorter list are ignored.
pub fn max_motion_px_deforming(before: &[Vec3], after: &[Vec3], a: &Camera, b: &Camera) -> f32 {
    before
        .iter()
        .zip(after)
        .filter_map(|(&p, &q)| {
            let (qa, qb) = (a.project(p), b.project(q));
            let inside = |q: Vec3| q.is_finite() && (0.0..=1.0).contains(&q.z);
            (inside(qa) && inside(qb)).then(|| qa.truncate().distance(qb.truncate()))
        })
        .fold(0.0, f32::max)
}

/// Squared Euclidean distance from every pixel to the nearest line pixel of `mask` (a large
/// value when the mask is empty).
fn squared_distances(mask: &LineMask) -> Vec<f32> {
    let (w, h) = (mask.width as usize, mask.height as usize);
    let far = ((w + h) * (w + h) + 1) as f32;
    let mut grid: Vec<f32> = mask
        .pixels
        .iter()
        .map(|&p| if p { 0.0 } else { far })
        .collect();
    let n = w.max(h);
    let mut f = vec![0.0f32; n];
    let mut d = vec![0.0f32; n];
    let mut v = vec![0usize; n];
    let mut z = vec![0.0f32; n + 1];
    // Columns, then rows: the 2D transform separates into 1D ones.
    for x in 0..w {
        for y in 0..h {
            f[y] = grid[y * w + x];
        }
        transform_1d(&f[..h], &mut d[..h], &mut v, &mut z);
        for y in 0..h {
            grid[y * w + x] = d[y];
        }
    }
    for y in 0..h {
        let row = &mut grid[y * w..(y + 1) * w];
        f[..w].copy_from_slice(row);
        transform_1d(&f[..w], &mut d[..w], &mut v, &mut z);
        row.copy_from_slice(&d[..w]);
    }
    grid
}

/// The 1D squared distance transform of sampled function `f` into `d` (lower envelope of
/// parabolas). `v` and `z` are scratch space of at least `f.len()` and `f.len() + 1`.
fn transform_1d(f: &[f32], d: &mut [f32], v: &mut [usize], z: &mut [f32]) {
    let n = f.len();
    if n == 0 {
        return;
    }
    let mut k = 0usize;
    v[0] = 0;
    z[0] = f32::NEG_INFINITY;
    z[1] = f32::INFINITY;
    for q in 1..n {
        let intersect = |p: usize| {
            let (qf, pf) = (q as f32, p as f32);
            ((f[q] + qf * qf) - (f[p] + pf * pf)) / (2.0 * (qf - pf))
        };
        let mut s = intersect(v[k]);
        while k > 0 && s <= z[k] {
            k -= 1;
            s = intersect(v[k]);
        }
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f32::INFINITY;
    }
    k = 0;
    for (q, dq) in d.iter_mut().enumerate().take(n) {
        while z[k + 1] < q as f32 {
            k += 1;
        }
        let dx = q as f32 - v[k] as f32;
        *dq = dx * dx + f[v[k]];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mask(w: u32, h: u32, on: impl Fn(u32, u32) -> bool) -> LineMask {
        LineMask {
            width: w,
            height: h,
            pixels: (0..h)
                .flat_map(|y| (0..w).map(move |x| (x, y)))
                .map(|(x, y)| on(x, y))
                .collect(),
        }
    }

    #[test]
    fn distance_transform_is_exact() {
        let m = mask(37, 23, |x, y| (x, y) == (5, 7) || (x, y) == (30, 20));
        let d = squared_distances(&m);
        for y in 0..23u32 {
            for x in 0..37u32 {
                let to = |px: u32, py: u32| {
                    let (dx, dy) = (x as f32 - px as f32, y as f32 - py as f32);
                    dx * dx + dy * dy
                };
                let want = to(5, 7).min(to(30, 20));
                assert_eq!(d[(y * 37 + x) as usize], want, "at ({x}, {y})");
            }
        }
    }

    #[test]
    fn a_moved_line_is_motion_and_a_new_dot_is_flicker() {
        let a = mask(64, 64, |x, _| x == 20);
        let moved = mask(64, 64, |x, _| x == 22);
        let c = compare(&a, &moved, 2.0).expect("same size");
        assert_eq!((c.union, c.changed, c.flicker), (128, 128, 0));
        assert!((c.motion_share() - 1.0).abs() < 1e-12);
        // The same shift with a motion bound of zero is beyond reach (2 > 0 + 1).
        let c = compare(&a, &moved, 0.0).expect("same size");
        assert_eq!(c.flicker, 128);
        // A line that stays plus a 3x3 dot far from it: the dot is all flicker.
        let dotted = mask(64, 64, |x, y| {
            x == 20 || ((40..43).contains(&x) && (5..8).contains(&y))
        });
        let c = compare(&a, &dotted, 3.0).expect("same size");
        assert_eq!((c.changed, c.flicker), (9, 9));
        assert!((c.flicker_share() - 9.0 / 73.0).abs() < 1e-12);
        // No change at all.
        let c = compare(&a, &a, 5.0).expect("same size");
        assert_eq!((c.changed, c.flicker, c.changed_share()), (0, 0, 0.0));
    }

    #[test]
    fn bad_inputs_are_refused() {
        let a = mask(4, 4, |_, _| false);
        let b = mask(5, 4, |_, _| false);
        assert!(compare(&a, &b, 1.0).is_none());
        assert!(compare(&a, &a, f32::NAN).is_none());
        assert!(compare(&a, &a, -1.0).is_none());
        assert!(LineMask::from_dark_lines(2, 2, &[0; 15]).is_none());
        let e = compare(&a, &a, 1.0).expect("same size");
        assert_eq!(e.flicker_share(), 0.0);
    }

    #[test]
    fn dark_pixels_are_lines() {
        let m = LineMask::from_dark_lines(2, 1, &[0, 0, 0, 255, 250, 250, 250, 255]).expect("size");
        assert_eq!(m.pixels, vec![true, false]);
        assert_eq!(m.count(), 1);
    }

    #[test]
    fn motion_of_a_turn_is_measured() {
        use crate::camera::CameraParams;
        use crate::mesh::Aabb;
        let bounds = Aabb {
            min: Vec3::splat(-1.0),
            max: Vec3::splat(1.0),
        };
        let cam = |yaw: f32| {
            let p = CameraParams {
                ortho: true,
                yaw_deg: yaw,
                ..CameraParams::default()
            };
            Camera::frame(bounds, &p, 512, 512)
        };
        let (a, b) = (cam(0.0), cam(1.0));
        // The point nearest the eye swings sideways by sin(1 degree) of its radius; the
        // centre stays.
        let p = [Vec3::Z, Vec3::ZERO];
        let ppu = a.project(Vec3::X).x - a.project(Vec3::ZERO).x;
        let m = max_motion_px(&p, &a, &b);
        let expect = ppu * 1f32.to_radians().sin();
        assert!((m - expect).abs() < 0.05 * expect, "{m} vs {expect}");
        assert_eq!(max_motion_px(&[Vec3::ZERO], &a, &b), 0.0);
    }
}
