//! Framing on the projected points: the camera that makes a model fill the picture.
//!
//! [`Camera::frame_sphere`] fits a bounding sphere, which leaves a long model small in a wide
//! image and a flat one small in every image. [`Camera::fit`] instead keeps the viewing
//! direction of [`CameraParams`] and moves the eye so that the projections of the given points
//! touch the margin on the constraining axis and are centred on the other.
//!
//! Method (perspective). With the eye's axes `r` (right), `u` (up), `f` (forward) fixed, write
//! the eye as `e = c_r r + c_u u + c_f f` and a point's coordinates `p_r, p_u, p_f`. A point is
//! inside the horizontal half-angle `θ` (with `t = tan θ` reduced by the margin) when
//! `|p_r − c_r| ≤ t (p_f − c_f)`. Both sides are linear in the eye, so every point holds when
//! `c_r − t c_f ≥ A = max(p_r − t p_f)` and `c_r + t c_f ≤ B = min(p_r + t p_f)`; the nearest
//! eye that satisfies both is `c_r = (A + B) / 2`, `c_f = (B − A) / (2t)`, where the extreme
//! points touch both image edges. The vertical axis gives its own `c_f`; the smaller (farther
//! back) one wins, and along the looser axis the eye is then moved sideways until the extreme
//! projections are symmetric (a monotone function of `c_u`, solved by bisection). Orthographic:
//! the same with parallel rays, so the centre is the middle of the extents and the scale the
//! larger of the two ratios. A given look-at point or distance replaces the corresponding part.
//!
//! For a turntable, [`turntable_points`] replaces the model by the bounding cylinder about its
//! up axis: that cylinder looks the same from every yaw, so every frame gets the same distance
//! and the model spins about a fixed vertical axis without changing size.

use glam::{DVec3, Mat4, UVec2, Vec3};

use crate::camera::{Camera, CameraParams, UpAxis};

/// The largest margin [`Camera::fit`] accepts (a fraction of the smaller side, on each side).
pub const MAX_FIT_MARGIN: f32 = 0.45;

/// Vertices on each rim of [`turntable_points`]' cylinder.
const CYLINDER_SIDES: usize = 64;

impl Camera {
    /// Places a camera that looks in the direction `params` gives and fits `points` (for a
    /// model: the vertices its triangles use) into a `width` × `height` viewport, with
    /// `params.margin` of the smaller side free on each side of the constraining axis.
    ///
    /// `params.target` fixes the point looked at (the distance is then the smallest that shows
    /// every point); `params.distance` fixes the eye's distance from it. `params.pan` shifts
    /// the picture afterwards. Non-finite points are ignored; with no usable point (or a single
    /// one) this is
    /// [`Camera::frame_sphere`] of a unit sphere. Never panics; the matrices are finite for
    /// coordinates in the range [`crate::rescale`] brings models into.
    pub fn fit(points: &[Vec3], params: &CameraParams, width: u32, height: u32) -> Camera {
        let pts: Vec<DVec3> = points
            .iter()
            .filter(|p| p.is_finite())
            .map(|p| p.as_dvec3())
            .collect();
        let Some((lo, hi)) = extent(&pts) else {
            return Camera::frame_sphere(Vec3::ZERO, 1.0, params, width, height);
        };
        let center = 0.5 * (lo + hi);
        let size = (hi - lo).length();
        // A point (or a box below f32's resolution at its place): frame a unit sphere there.
        if !(size.is_finite() && size > 1e-6 * (1.0 + center.abs().max_element())) {
            return Camera::frame_sphere(center.as_vec3(), 1.0, params, width, height);
        }
        let radius = 0.5 * size;
        let viewport = UVec2::new(width.max(1), height.max(1));
        let (w, h) = (f64::from(viewport.x), f64::from(viewport.y));
        let aspect = w / h;
        let margin = if params.margin.is_finite() {
            f64::from(params.margin.clamp(0.0, MAX_FIT_MARGIN))
        } else {
            0.05
        };
        // Allowed half-extent in normalized device coordinates on each axis.
        let margin_px = margin * w.min(h);
        let ax = (1.0 - 2.0 * margin_px / w).max(0.05);
        let ay = (1.0 - 2.0 * margin_px / h).max(0.05);
        let fov_deg = if params.fov_deg > 0.0 && params.fov_deg < 180.0 {
            params.fov_deg
        } else {
            35.0
        };
        let half_v = 0.5 * f64::from(fov_deg).to_radians();
        let (dir, up) = params.orientation();
        let f = -dir.as_dvec3();
        let u = up.as_dvec3();
        let r = f.cross(u).normalize();
        let coords: Vec<[f64; 3]> = pts.iter().map(|p| [p.dot(r), p.dot(u), p.dot(f)]).collect();
        let given_distance = params
            .distance
            .filter(|d| d.is_finite() && *d > 0.0)
            .map(f64::from);
        let given_target = params
            .target
            .filter(|t| t.is_finite())
            .map(|t| t.as_dvec3());

        let (target, distance) = if params.ortho {
            let (mut r0, mut r1, mut u0, mut u1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
            for c in &coords {
                (r0, r1) = (r0.min(c[0]), r1.max(c[0]));
                (u0, u1) = (u0.min(c[1]), u1.max(c[1]));
            }
            let target = given_target
                .unwrap_or(r * 0.5 * (r0 + r1) + u * 0.5 * (u0 + u1) + f * center.dot(f));
            let front = coords.iter().map(|c| c[2]).fold(f64::MAX, f64::min);
            let distance = given_distance.unwrap_or((target.dot(f) - front).max(0.0) + radius);
            (target, distance)
        } else {
            let ty = half_v.tan() * ay;
            let tx = half_v.tan() * aspect * ax;
            match given_target {
                Some(t) => {
                    let tc = [t.dot(r), t.dot(u), t.dot(f)];
                    let needed = coords
                        .iter()
                        .map(|c| {
                            let (x, y, z) = (c[0] - tc[0], c[1] - tc[1], c[2] - tc[2]);
                            (x.abs() / tx).max(y.abs() / ty) - z
                        })
                        .fold(f64::MIN, f64::max);
                    (t, given_distance.unwrap_or(needed.max(radius * 1e-3)))
                }
                None => {
                    let (cr, cf_x) = axis_fit(&coords, 0, tx);
                    let (cu, cf_y) = axis_fit(&coords, 1, ty);
                    let (cr, cu, cf) = if cf_x <= cf_y {
                        (cr, centre_at(&coords, 1, cf_x, cu), cf_x)
                    } else {
                        (centre_at(&coords, 0, cf_y, cr), cu, cf_y)
                    };
                    let eye = r * cr + u * cu + f * cf;
                    // Look at the point on the optical axis as deep as the model's centre.
                    let depth = (center - eye).dot(f).max(radius * 1e-3);
                    let target = eye + f * depth;
                    (target, given_distance.unwrap_or(depth))
                }
            }
        };
        let eye = target - f * distance;
        let (eye32, target32) = (eye.as_vec3(), target.as_vec3());
        let view = Mat4::look_at_rh(eye32, target32, up);
        // Near and far bracket the points (a small positive near for an eye inside them).
        let (mut z0, mut z1) = (f64::MAX, f64::MIN);
        for p in &pts {
            let z = (p - eye).dot(f);
            (z0, z1) = (z0.min(z), z1.max(z));
        }
        let pad = 0.01 * size;
        let near = ((z0 - pad) as f32).max((radius * 1e-3) as f32);
        let far = ((z1 + pad) as f32).max(near + radius as f32);
        let proj = if params.ortho {
            let hh = coords
                .iter()
                .map(|c| {
                    let (x, y) = (c[0] - target.dot(r), c[1] - target.dot(u));
                    (x.abs() / (ax * aspect)).max(y.abs() / ay)
                })
                .fold(0.0, f64::max)
                .max(radius * 1e-6);
            let (hw, hh) = ((hh * aspect) as f32, hh as f32);
            Mat4::orthographic_rh(-hw, hw, -hh, hh, near, far)
        } else {
            Mat4::perspective_rh(2.0 * half_v as f32, aspect as f32, near, far)
        };
        let camera = Camera {
            view,
            proj: params.shift() * proj,
            eye: eye32,
            target: target32,
            up,
            ortho: params.ortho,
            viewport,
            near,
            far,
            radius: radius as f32,
        };
        if camera.view.is_finite() && camera.proj.is_finite() {
            camera
        } else {
            Camera::frame_sphere(
                center.as_vec3(),
                (radius as f32).max(1e-3),
                params,
                width,
                height,
            )
        }
    }
}

/// The box around `pts`, or `None` when there are none.
fn extent(pts: &[DVec3]) -> Option<(DVec3, DVec3)> {
    let first = *pts.first()?;
    Some(
        pts.iter()
            .fold((first, first), |(lo, hi), &p| (lo.min(p), hi.max(p))),
    )
}

/// The tight eye along one image axis (`k`: 0 right, 1 up) for the reduced tangent `t`:
/// `(c_k, c_f)` from the module docs.
fn axis_fit(coords: &[[f64; 3]], k: usize, t: f64) -> (f64, f64) {
    let (mut a, mut b) = (f64::MIN, f64::MAX);
    for c in coords {
        a = a.max(c[k] - t * c[2]);
        b = b.min(c[k] + t * c[2]);
    }
    (0.5 * (a + b), (b - a) / (2.0 * t))
}

/// The sideways eye position along axis `k` that centres the projections for an eye at depth
/// `cf` (every point in front of it): the root of `U(c) + L(c)`, where `U` and `L` are the
/// largest and smallest `(p_k − c)/(p_f − c_f)`; `guess` when the points are not all in front.
///
/// Both are decreasing in `c` (every slope `−1/(p_f − c_f)` is negative), so bisection finds
/// the root. A point can only be on `U` somewhere in the bracket `[a, b]` if its value at `a`
/// reaches `U(b)`, and only on `L` if its value at `b` is at most `L(a)`; the others are
/// dropped as the bracket shrinks, so after the first steps only a few points are evaluated.
fn centre_at(coords: &[[f64; 3]], k: usize, cf: f64, guess: f64) -> f64 {
    if coords.iter().any(|c| c[2] - cf <= 0.0) {
        return guess;
    }
    let (mut a, mut b) = coords
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), c| (a.min(c[k]), b.max(c[k])));
    // (p_k, 1 / (p_f − c_f)) of the points still in play.
    let mut cand: Vec<(f64, f64)> = coords.iter().map(|c| (c[k], 1.0 / (c[2] - cf))).collect();
    let s = |&(p, inv): &(f64, f64), x: f64| (p - x) * inv;
    for _ in 0..64 {
        let m = 0.5 * (a + b);
        let (mut lo, mut hi) = (f64::MAX, f64::MIN);
        for c in &cand {
            let v = s(c, m);
            (lo, hi) = (lo.min(v), hi.max(v));
        }
        if lo + hi > 0.0 {
            a = m;
        } else {
            b = m;
        }
        let (mut u_b, mut l_a) = (f64::MIN, f64::MAX);
        for c in &cand {
            u_b = u_b.max(s(c, b));
            l_a = l_a.min(s(c, a));
        }
        cand.retain(|c| s(c, a) >= u_b || s(c, b) <= l_a);
        if b - a <= 1e-12 * (a.abs() + b.abs()) {
            break;
        }
    }
    0.5 * (a + b)
}

/// The vertices of the bounding cylinder of `points` about the `up` axis through the centre of
/// their box: two circumscribed 64-gons. Framing these with [`Camera::fit`] gives the same
/// distance at every yaw, which is what a turntable needs.
pub fn turntable_points(points: &[Vec3], up: UpAxis) -> Vec<Vec3> {
    let pts: Vec<Vec3> = points.iter().copied().filter(|p| p.is_finite()).collect();
    let Some((lo, hi)) = extent(&pts.iter().map(|p| p.as_dvec3()).collect::<Vec<_>>()) else {
        return Vec::new();
    };
    let c = (0.5 * (lo + hi)).as_vec3();
    let (u, f, r) = (up.up(), up.front(), up.right());
    let (mut h0, mut h1, mut rad) = (f32::MAX, f32::MIN, 0.0f32);
    for p in &pts {
        let d = *p - c;
        let h = d.dot(u);
        (h0, h1) = (h0.min(h), h1.max(h));
        rad = rad.max((d - u * h).length());
    }
    // Circumscribe, so the polygon holds the circle.
    let step = std::f32::consts::TAU / CYLINDER_SIDES as f32;
    let rad = rad / (0.5 * step).cos();
    let mut out = Vec::with_capacity(2 * CYLINDER_SIDES);
    for k in 0..CYLINDER_SIDES {
        let a = k as f32 * step;
        let ring = c + (r * a.cos() + f * a.sin()) * rad;
        out.push(ring + u * h0);
        out.push(ring + u * h1);
    }
    out
}

/// The positions of the vertices `mesh`'s triangles use, each once, in index order: what
/// framing fits, so vertices no face uses do not shrink the model.
pub fn used_positions(mesh: &crate::mesh::Mesh) -> Vec<Vec3> {
    let mut used = vec![false; mesh.positions.len()];
    for &i in mesh.indices.iter().flatten() {
        if let Some(u) = used.get_mut(i as usize) {
            *u = true;
        }
    }
    mesh.positions
        .iter()
        .zip(&used)
        .filter(|(_, u)| **u)
        .map(|(p, _)| *p)
        .collect()
}
#[cfg(test)]
mod tests {
    use super::*;

    /// A box `2 × 0.4 × 0.6` away from the origin: its eight corners.
    fn corners() -> Vec<Vec3> {
        let (lo, hi) = (Vec3::new(3.0, -1.0, 0.5), Vec3::new(5.0, -0.6, 1.1));
        (0..8)
            .map(|i| {
                Vec3::new(
                    if i & 1 == 0 { lo.x } else { hi.x },
                    if i & 2 == 0 { lo.y } else { hi.y },
                    if i & 4 == 0 { lo.z } else { hi.z },
                )
            })
            .collect()
    }

    /// The projected bounds in pixels: (min x, max x, min y, max y).
    fn bounds(c: &Camera, pts: &[Vec3]) -> (f32, f32, f32, f32) {
        pts.iter().fold(
            (f32::MAX, f32::MIN, f32::MAX, f32::MIN),
            |(x0, x1, y0, y1), p| {
                let s = c.project(*p);
                assert!(s.is_finite() && (0.0..=1.0).contains(&s.z), "{s}");
                (x0.min(s.x), x1.max(s.x), y0.min(s.y), y1.max(s.y))
            },
        )
    }

    #[test]
    fn fit_touches_the_margin_on_the_constraining_axis() {
        let pts = corners();
        for ortho in [false, true] {
            for (w, h) in [(1920, 1080), (1080, 1920), (300, 300)] {
                for (yaw, pitch) in [(0.0, 0.0), (45.0, 26.0), (-120.0, -40.0), (10.0, 90.0)] {
                    let mut p = CameraParams::default();
                    (p.yaw_deg, p.pitch_deg, p.ortho, p.margin) = (yaw, pitch, ortho, 0.05);
                    p.up = UpAxis::Z;
                    let c = Camera::fit(&pts, &p, w, h);
                    let (x0, x1, y0, y1) = bounds(&c, &pts);
                    let m = 0.05 * w.min(h) as f32;
                    let (w, h) = (w as f32, h as f32);
                    // Inside the margin everywhere, touching it on one axis, centred on both.
                    let tol = 0.5;
                    assert!(
                        x0 >= m - tol && x1 <= w - m + tol,
                        "{ortho} {w}x{h}: {x0} {x1}"
                    );
                    assert!(
                        y0 >= m - tol && y1 <= h - m + tol,
                        "{ortho} {w}x{h}: {y0} {y1}"
                    );
                    let touch_x = (x0 - m).abs() < tol && (w - m - x1).abs() < tol;
                    let touch_y = (y0 - m).abs() < tol && (h - m - y1).abs() < tol;
                    assert!(
                        touch_x || touch_y,
                        "{ortho} {w}x{h} {yaw} {pitch}: {x0} {x1} {y0} {y1}"
                    );
                    assert!(((x0 + x1) / 2.0 - w / 2.0).abs() < tol);
                    assert!(((y0 + y1) / 2.0 - h / 2.0).abs() < tol);
                }
            }
        }
    }

    #[test]
    fn target_distance_and_pan() {
        let pts = corners();
        let mut p = CameraParams {
            target: Some(Vec3::new(4.0, -0.8, 0.8)),
            ..CameraParams::default()
        };
        let c = Camera::fit(&pts, &p, 400, 200);
        // The target is at the image centre, and every point is inside.
        let s = c.project(p.target.unwrap());
        assert!((s.x - 200.0).abs() < 1e-2 && (s.y - 100.0).abs() < 1e-2);
        let (x0, x1, y0, y1) = bounds(&c, &pts);
        assert!(x0 >= -0.5 && x1 <= 400.5 && y0 >= -0.5 && y1 <= 200.5);
        p.distance = Some(20.0);
        let c = Camera::fit(&pts, &p, 400, 200);
        assert!((c.eye.distance(c.target) - 20.0).abs() < 1e-3);
        // A pan of (0.25, 0.1) moves every point by a quarter width right, a tenth height up.
        let before = Camera::fit(&pts, &CameraParams::default(), 400, 200);
        let q = CameraParams {
            pan: glam::Vec2::new(0.25, 0.1),
            ..CameraParams::default()
        };
        let after = Camera::fit(&pts, &q, 400, 200);
        for pt in &pts {
            let (a, b) = (before.project(*pt), after.project(*pt));
            assert!((b.x - a.x - 100.0).abs() < 1e-2 && (b.y - a.y + 20.0).abs() < 1e-2);
        }
    }

    #[test]
    fn degenerate_input_is_safe() {
        let p = CameraParams::default();
        for pts in [
            vec![],
            vec![Vec3::NAN],
            vec![Vec3::ONE],
            vec![Vec3::ONE, Vec3::ONE],
            vec![Vec3::ZERO, Vec3::splat(1e9)],
        ] {
            let c = Camera::fit(&pts, &p, 0, 0);
            assert!(c.view.is_finite() && c.proj.is_finite(), "{pts:?}");
        }
    }

    #[test]
    fn turntable_cylinder_gives_the_same_distance_at_every_yaw() {
        let pts = turntable_points(&corners(), UpAxis::Z);
        let axis = glam::Vec2::new(4.0, -0.8);
        let mut d = Vec::new();
        for k in 0..12 {
            let mut p = CameraParams::default();
            (p.up, p.yaw_deg, p.pitch_deg) = (UpAxis::Z, k as f32 * 30.0, 20.0);
            let c = Camera::fit(&pts, &p, 320, 240);
            // The eye circles the vertical axis through the box centre at a fixed height, and
            // that axis stays in the middle of the picture.
            d.push((c.eye.truncate() - axis).length());
            d.push(c.eye.z);
            let s = c.project(Vec3::new(4.0, -0.8, 0.8));
            assert!((s.x - 160.0).abs() < 0.1, "{s}");
        }
        let (lo, hi) = d
            .chunks(2)
            .fold((f32::MAX, 0.0f32), |(a, b), x| (a.min(x[0]), b.max(x[0])));
        assert!(hi - lo < 2e-3 * hi, "{d:?}");
        let (lo, hi) = d
            .chunks(2)
            .fold((f32::MAX, f32::MIN), |(a, b), x| (a.min(x[1]), b.max(x[1])));
        assert!(hi - lo < 2e-3 * hi.abs().max(1.0), "{d:?}");
    }
}
