//! The interactive orbit camera: yaw/pitch about the model's up axis, distance, look-at point
//! and pan as in [`CameraParams`] (so a view can be reproduced by `inkshade render --yaw
//! --pitch --distance --target --pan`), plus an orthographic zoom that only the viewer has.
//!
//! A model is framed once, when it arrives (and again on `F`), with [`Camera::fit`] on its
//! projected outline, as `inkshade render` frames it; the fitted look-at point and distance
//! are then kept, so orbiting turns about a fixed point without the model changing size, as
//! in Blender's viewport.

use glam::{Mat4, Vec2, Vec3};
use inkshade_core::camera::{Camera, CameraParams, PITCH_LIMIT_DEG, UpAxis};
use inkshade_core::mesh::Aabb;

/// Degrees of orbit per pixel of mouse drag.
const ORBIT_DEG_PER_PX: f32 = 0.35;
/// Zoom factor per wheel step (one notch).
const ZOOM_PER_STEP: f32 = 1.12;
/// Distance limits, as multiples of the bounding radius.
const MIN_DISTANCE: f32 = 0.05;
const MAX_DISTANCE: f32 = 200.0;
/// Orthographic zoom limits.
const MIN_ORTHO_ZOOM: f32 = 0.02;
const MAX_ORTHO_ZOOM: f32 = 100.0;
/// Pitch limit, the same as `Camera::frame`'s.
const PITCH_LIMIT: f32 = PITCH_LIMIT_DEG;

/// Camera state driven by the mouse.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Orbit {
    /// Yaw, pitch, up axis, distance and look-at point (`None`: not framed yet), field of
    /// view, projection and pan (image fractions).
    pub params: CameraParams,
    /// Orthographic magnification relative to the bounding sphere's framing.
    pub ortho_zoom: f32,
    /// The zoom that [`Orbit::fix_framing`] found (the one `inkshade render --ortho` gives).
    fitted_zoom: f32,
    home: CameraParams,
    home_zoom: f32,
}

impl Orbit {
    /// A camera at `home`, which `R` returns to.
    pub fn new(home: CameraParams) -> Self {
        Self {
            params: home,
            ortho_zoom: 1.0,
            fitted_zoom: 1.0,
            home,
            home_zoom: 1.0,
        }
    }

    /// Whether the view has an orthographic zoom that `inkshade render` flags cannot express.
    pub fn has_viewer_only_state(&self) -> bool {
        self.params.ortho && (self.ortho_zoom - self.fitted_zoom).abs() > 1e-4 * self.fitted_zoom
    }

    /// Sets the up axis (a model's, when it arrives) here and at home.
    pub fn set_up(&mut self, up: UpAxis) {
        self.params.up = up;
        self.home.up = up;
    }

    /// Frames `points` (the model's used vertices) in a `width` × `height` view with the
    /// current angles, as `inkshade render` does, and keeps the look-at point and distance it
    /// finds (a given one stays). With `home`, that view also becomes the one `R` returns to.
    pub fn fix_framing(
        &mut self,
        points: &[Vec3],
        bounds: Aabb,
        width: u32,
        height: u32,
        home: bool,
    ) {
        let fit = Camera::fit(points, &self.params, width, height);
        self.params.target = Some(fit.target);
        self.params.distance = Some(fit.eye.distance(fit.target));
        if self.params.ortho {
            // Magnify the sphere framing to the fitted scale (`proj` y scale is 1/half-height).
            let mut p = self.params;
            p.pan = Vec2::ZERO;
            let sphere =
                Camera::frame_sphere(bounds.center(), 0.5 * bounds.diagonal(), &p, width, height);
            let z = fit.proj.y_axis.y / sphere.proj.y_axis.y;
            self.fitted_zoom = if z.is_finite() && z > 0.0 {
                z.clamp(MIN_ORTHO_ZOOM, MAX_ORTHO_ZOOM)
            } else {
                1.0
            };
            self.ortho_zoom = self.fitted_zoom;
        }
        if home {
            self.home = self.params;
            self.home_zoom = self.ortho_zoom;
        }
    }

    /// The camera for a `width` × `height` view of `bounds`.
    pub fn camera(&self, bounds: Aabb, width: u32, height: u32) -> Camera {
        let mut cam = Camera::frame_sphere(
            bounds.center(),
            0.5 * bounds.diagonal(),
            &self.params,
            width,
            height,
        );
        if cam.ortho && self.ortho_zoom != 1.0 && self.ortho_zoom.is_finite() {
            // The zoom scales about the image centre, before the lens shift of the pan.
            let shift = Mat4::from_translation(Vec3::new(
                2.0 * self.params.pan.x,
                2.0 * self.params.pan.y,
                0.0,
            ));
            let unshifted = shift.inverse() * cam.proj;
            cam.proj = shift
                * Mat4::from_scale(Vec3::new(self.ortho_zoom, self.ortho_zoom, 1.0))
                * unshifted;
        }
        cam
    }

    /// Turns the camera for a drag of `(dx, dy)` pixels: right turns the model right, down
    /// tilts it toward the viewer (the camera rises).
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        if !(dx.is_finite() && dy.is_finite()) {
            return;
        }
        let yaw = self.params.yaw_deg - dx * ORBIT_DEG_PER_PX;
        self.params.yaw_deg = wrap_degrees(yaw);
        self.params.pitch_deg =
            (self.params.pitch_deg + dy * ORBIT_DEG_PER_PX).clamp(-PITCH_LIMIT, PITCH_LIMIT);
    }

    /// Turns the camera by `deg` degrees about the up axis (the spin of smoke mode).
    pub fn spin(&mut self, deg: f32) {
        if deg.is_finite() {
            self.params.yaw_deg = wrap_degrees(self.params.yaw_deg + deg);
        }
    }

    /// Moves the picture so the model follows a drag of `(dx, dy)` pixels (`y` down) in a
    /// `width` × `height` view: a lens shift, in image fractions.
    pub fn pan_by(&mut self, dx: f32, dy: f32, width: u32, height: u32) {
        if !(dx.is_finite() && dy.is_finite()) {
            return;
        }
        let (w, h) = (width.max(1) as f32, height.max(1) as f32);
        let max = inkshade_core::camera::MAX_PAN;
        self.params.pan = (self.params.pan + Vec2::new(dx / w, -dy / h))
            .clamp(Vec2::splat(-max), Vec2::splat(max));
    }

    /// Zooms by `steps` wheel notches (positive: closer), keeping the distance within
    /// `[0.05, 200]` bounding radii (perspective) or the magnification within `[0.02, 100]`.
    pub fn zoom(&mut self, steps: f32, cam: &Camera) {
        if !steps.is_finite() || steps == 0.0 {
            return;
        }
        let factor = ZOOM_PER_STEP.powf(steps);
        if cam.ortho {
            self.ortho_zoom = (self.ortho_zoom * factor).clamp(MIN_ORTHO_ZOOM, MAX_ORTHO_ZOOM);
        } else {
            let d = (cam.eye - cam.target).length();
            let r = cam.radius;
            let new = (d / factor).clamp(MIN_DISTANCE * r, MAX_DISTANCE * r);
            if new.is_finite() && new > 0.0 {
                self.params.distance = Some(new);
            }
        }
    }

    /// Frames the whole model (`F`): no pan, the fitted look-at point, distance and zoom; the
    /// angles stay.
    pub fn frame_all(&mut self, points: &[Vec3], bounds: Aabb, width: u32, height: u32) {
        self.params.pan = Vec2::ZERO;
        self.params.target = None;
        self.params.distance = None;
        self.ortho_zoom = 1.0;
        self.fix_framing(points, bounds, width, height, false);
    }

    /// Back to the starting view (`R`).
    pub fn reset(&mut self) {
        self.params = self.home;
        self.ortho_zoom = self.home_zoom;
    }
}

/// `deg` wrapped into `(-180, 180]`.
fn wrap_degrees(deg: f32) -> f32 {
    let w = (deg + 180.0).rem_euclid(360.0) - 180.0;
    if w == -180.0 { 180.0 } else { w }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_box() -> Aabb {
        Aabb {
            min: Vec3::splat(-1.0),
            max: Vec3::splat(1.0),
        }
    }

    fn corners() -> Vec<Vec3> {
        (0..8)
            .map(|i| Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, (i >> 2) as f32) * 2.0 - 1.0)
            .collect()
    }

    #[test]
    fn pan_moves_the_model_with_the_pointer() {
        for ortho in [false, true] {
            let mut o = Orbit::new({
                let mut o = CameraParams::default();
                o.ortho = ortho;
                o.yaw_deg = 30.0;
                o.pitch_deg = 20.0;
                o
            });
            o.fix_framing(&corners(), unit_box(), 400, 300, true);
            let cam = o.camera(unit_box(), 400, 300);
            let before = cam.project(Vec3::ZERO);
            o.pan_by(25.0, -10.0, 400, 300);
            let cam2 = o.camera(unit_box(), 400, 300);
            let after = cam2.project(Vec3::ZERO);
            assert!(
                (after.x - before.x - 25.0).abs() < 0.5,
                "ortho {ortho}: {before} {after}"
            );
            assert!(
                (after.y - before.y + 10.0).abs() < 0.5,
                "ortho {ortho}: {before} {after}"
            );
            // Depth is unchanged: a lens shift does not move the eye.
            assert!((after.z - before.z).abs() < 1e-4);
            assert!((o.params.pan - Vec2::new(25.0 / 400.0, 10.0 / 300.0)).length() < 1e-6);
            assert!(!o.has_viewer_only_state());
        }
    }

    #[test]
    fn fixed_framing_matches_the_fit_and_orbits_about_the_target() {
        let mut o = Orbit::new(CameraParams::default());
        o.fix_framing(&corners(), unit_box(), 320, 200, true);
        let fit = Camera::fit(&corners(), &CameraParams::default(), 320, 200);
        let cam = o.camera(unit_box(), 320, 200);
        assert!(cam.eye.distance(fit.eye) < 1e-4 && cam.target.distance(fit.target) < 1e-4);
        let t = cam.target;
        o.orbit(80.0, 30.0);
        let cam = o.camera(unit_box(), 320, 200);
        assert!(cam.target.distance(t) < 1e-5);
        assert!((cam.eye.distance(t) - fit.eye.distance(fit.target)).abs() < 1e-4);
        // With +Z up, yaw turns about Z: the eye's height does not change.
        let mut z = Orbit::new(CameraParams::default());
        z.set_up(UpAxis::Z);
        z.fix_framing(&corners(), unit_box(), 100, 100, true);
        let h0 = z.camera(unit_box(), 100, 100).eye.z;
        z.spin(73.0);
        assert!((z.camera(unit_box(), 100, 100).eye.z - h0).abs() < 1e-4);
    }

    #[test]
    fn orbit_wraps_and_clamps() {
        let mut o = Orbit::new(CameraParams::default());
        o.orbit(-1000.0, 1e6);
        assert!(o.params.yaw_deg > -180.0 && o.params.yaw_deg <= 180.0);
        assert_eq!(o.params.pitch_deg, PITCH_LIMIT);
        o.orbit(f32::NAN, 1.0);
        assert!(o.params.yaw_deg.is_finite());
        assert_eq!(wrap_degrees(540.0), 180.0);
        assert!((wrap_degrees(-190.0) - 170.0).abs() < 1e-4);
        // Dragging right turns the model right: the camera moves toward -X.
        let mut o = Orbit::new(CameraParams::default());
        o.orbit(50.0, 0.0);
        assert!(o.camera(unit_box(), 100, 100).eye.x < 0.0);
    }

    #[test]
    fn zoom_changes_distance_within_limits_and_frame_resets() {
        let mut o = Orbit::new(CameraParams::default());
        o.fix_framing(&corners(), unit_box(), 200, 200, true);
        let cam = o.camera(unit_box(), 200, 200);
        let d0 = (cam.eye - cam.target).length();
        o.zoom(1.0, &cam);
        let d1 = o.params.distance.unwrap();
        assert!((d1 - d0 / ZOOM_PER_STEP).abs() < 1e-3);
        for _ in 0..500 {
            let c = o.camera(unit_box(), 200, 200);
            o.zoom(5.0, &c);
        }
        let r = o.camera(unit_box(), 200, 200).radius;
        assert!(o.params.distance.unwrap() >= MIN_DISTANCE * r * 0.999);
        o.frame_all(&corners(), unit_box(), 200, 200);
        assert_eq!(o.camera(unit_box(), 200, 200), cam);
    }

    #[test]
    fn ortho_zoom_magnifies_and_reset_returns_home() {
        let home = {
            let mut o = CameraParams::default();
            o.ortho = true;
            o.yaw_deg = 10.0;
            o
        };
        let mut o = Orbit::new(home);
        o.fix_framing(&corners(), unit_box(), 200, 200, true);
        let start = o;
        let cam = o.camera(unit_box(), 200, 200);
        let a = cam.project(Vec3::X) - cam.project(Vec3::ZERO);
        o.zoom(2.0, &cam);
        assert!(o.has_viewer_only_state());
        let cam2 = o.camera(unit_box(), 200, 200);
        let b = cam2.project(Vec3::X) - cam2.project(Vec3::ZERO);
        let want = ZOOM_PER_STEP * ZOOM_PER_STEP;
        assert!((b.truncate().length() / a.truncate().length() - want).abs() < 1e-3);
        o.orbit(40.0, 40.0);
        o.reset();
        assert_eq!(o, start);
    }
}
