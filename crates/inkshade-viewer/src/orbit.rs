//! The interactive orbit camera: yaw/pitch/distance as in [`CameraParams`] (so a view can be
//! reproduced by `inkshade render --yaw --pitch --distance`), plus a screen-plane pan and an
//! orthographic zoom that only the viewer has.

use glam::{Mat4, Vec2, Vec3};
use inkshade_core::camera::{Camera, CameraParams};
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
const PITCH_LIMIT: f32 = 89.0;

/// Camera state driven by the mouse.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Orbit {
    /// Yaw, pitch, distance (`None`: auto-framed), field of view, projection.
    pub params: CameraParams,
    /// Offset of the look-at point in the screen plane, in bounding radii (`x` right, `y` up).
    pub pan: Vec2,
    /// Orthographic magnification (1 frames the model).
    pub ortho_zoom: f32,
    home: CameraParams,
}

impl Orbit {
    /// A camera at `home`, which `R` returns to.
    pub fn new(home: CameraParams) -> Self {
        Self {
            params: home,
            pan: Vec2::ZERO,
            ortho_zoom: 1.0,
            home,
        }
    }

    /// Whether the view has a pan or an orthographic zoom, which `inkshade render` flags cannot
    /// express.
    pub fn has_viewer_only_state(&self) -> bool {
        self.pan != Vec2::ZERO || (self.params.ortho && self.ortho_zoom != 1.0)
    }

    /// The camera for a `width` × `height` view of `bounds`.
    pub fn camera(&self, bounds: Aabb, width: u32, height: u32) -> Camera {
        let mut cam = Camera::frame(bounds, &self.params, width, height);
        if self.pan != Vec2::ZERO && self.pan.is_finite() {
            // Shift eye and target together in the screen plane: depths along the view axis
            // do not change, so the near and far planes still bracket the model.
            let (right, up) = screen_axes(&cam);
            let off = (right * self.pan.x + up * self.pan.y) * cam.radius;
            cam.eye += off;
            cam.target += off;
            cam.view = Mat4::look_at_rh(cam.eye, cam.target, cam.up);
        }
        if cam.ortho && self.ortho_zoom != 1.0 && self.ortho_zoom.is_finite() {
            cam.proj =
                Mat4::from_scale(Vec3::new(self.ortho_zoom, self.ortho_zoom, 1.0)) * cam.proj;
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

    /// Turns the camera by `deg` degrees about the vertical axis (the spin of smoke mode).
    pub fn spin(&mut self, deg: f32) {
        if deg.is_finite() {
            self.params.yaw_deg = wrap_degrees(self.params.yaw_deg + deg);
        }
    }

    /// Moves the view so the model follows a drag of `(dx, dy)` pixels (`y` down).
    pub fn pan_by(&mut self, dx: f32, dy: f32, cam: &Camera) {
        let ppu = cam.pixels_per_unit();
        if !(ppu.is_finite() && ppu > 0.0 && dx.is_finite() && dy.is_finite()) {
            return;
        }
        // The model moves with the pointer, so the look-at point moves the other way.
        let scale = 1.0 / (ppu * cam.radius);
        self.pan += Vec2::new(-dx, dy) * scale;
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

    /// Frames the whole model (`F`): no pan, automatic distance, no zoom; the angles stay.
    pub fn frame_all(&mut self) {
        self.pan = Vec2::ZERO;
        self.ortho_zoom = 1.0;
        self.params.distance = None;
    }

    /// Back to the starting view (`R`).
    pub fn reset(&mut self) {
        *self = Self::new(self.home);
    }
}

/// The camera's right and up unit vectors in world space.
fn screen_axes(cam: &Camera) -> (Vec3, Vec3) {
    let fwd = (cam.target - cam.eye)
        .try_normalize()
        .unwrap_or(Vec3::NEG_Z);
    let right = fwd.cross(cam.up).try_normalize().unwrap_or(Vec3::X);
    (right, right.cross(fwd))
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
            let cam = o.camera(unit_box(), 400, 300);
            let before = cam.project(Vec3::ZERO);
            o.pan_by(25.0, -10.0, &cam);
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
            // Depth along the view axis is unchanged, so near/far still bracket the model.
            assert!((after.z - before.z).abs() < 1e-4);
            assert!(o.has_viewer_only_state());
        }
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
        o.frame_all();
        assert_eq!(o.params.distance, None);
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
        let cam = o.camera(unit_box(), 200, 200);
        let a = cam.project(Vec3::X) - cam.project(Vec3::ZERO);
        o.zoom(2.0, &cam);
        let cam2 = o.camera(unit_box(), 200, 200);
        let b = cam2.project(Vec3::X) - cam2.project(Vec3::ZERO);
        let want = ZOOM_PER_STEP * ZOOM_PER_STEP;
        assert!((b.truncate().length() / a.truncate().length() - want).abs() < 1e-3);
        o.orbit(40.0, 40.0);
        o.reset();
        assert_eq!(o, Orbit::new(home));
    }
}
