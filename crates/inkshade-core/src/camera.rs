//! An orbit camera that frames a model, and its projections.
//!
//! Conventions: the model's up axis ([`UpAxis`], world `+Y` by default) is up in the picture.
//! Each up axis has a "front" direction, the side a model in that convention faces (`+Z` for
//! `+Y` up, as glTF specifies; `-Y` for `+Z` up, as Blender and CAD programs show a part's
//! front view), and a right direction `up × front`. With yaw 0 and pitch 0 the camera sits on
//! the front side looking at the model. Positive yaw turns the camera about the up axis toward
//! the right side (counter-clockwise seen from above); positive pitch raises it above the
//! model, looking down. Because yaw always turns about the up axis, a turntable spins a part
//! about its own vertical axis. View space is right-handed: `+X` right, `+Y` up, `+Z` toward
//! the viewer. Projections map depth to `[0, 1]` (the wgpu convention).
//!
//! Two framings place the eye: [`Camera::frame`] and [`Camera::frame_sphere`] fit a bounding
//! sphere (the view does not depend on the direction's extent, the library default), and
//! [`Camera::fit`] (in [`crate::framing`]) fits the projected points themselves, so that a long
//! model fills a wide image. [`CameraParams::pan`] is a lens shift in image fractions applied
//! after either framing.

use glam::{Mat4, UVec2, Vec2, Vec3, Vec4Swizzles};
#[cfg(feature = "style")]
use serde::{Deserialize, Serialize};

use crate::illum::{LightSpace, ShadingParams};
use crate::mesh::Aabb;
use crate::params::ParamError;

/// Pitch is clamped to ±90° (straight down or up). At the poles the picture's up is the
/// direction the camera faces horizontally, so the view never degenerates.
pub const PITCH_LIMIT_DEG: f32 = 90.0;

/// The largest pan, in image fractions, on each axis: the model is then far out of the picture.
pub const MAX_PAN: f32 = 10.0;

/// The world axis that is up in the picture (a model's convention: glTF is `+Y` up, most STL
/// files from CAD and 3D printing are `+Z` up).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "style", derive(Serialize, Deserialize))]
#[non_exhaustive]
pub enum UpAxis {
    /// `+Y` up, front toward `+Z` (glTF, most OBJ and PLY files). Default.
    #[default]
    #[cfg_attr(feature = "style", serde(rename = "y"))]
    Y,
    /// `+Z` up, front toward `-Y` (STL, CAD, Blender).
    #[cfg_attr(feature = "style", serde(rename = "z"))]
    Z,
    /// `-Y` up (an upside-down Y-up model), front toward `+Z`.
    #[cfg_attr(feature = "style", serde(rename = "-y"))]
    NegY,
    /// `-Z` up, front toward `+Y`.
    #[cfg_attr(feature = "style", serde(rename = "-z"))]
    NegZ,
    /// `+X` up, front toward `+Z`.
    #[cfg_attr(feature = "style", serde(rename = "x"))]
    X,
    /// `-X` up, front toward `+Z`.
    #[cfg_attr(feature = "style", serde(rename = "-x"))]
    NegX,
}

impl UpAxis {
    /// Every axis, in the order `--help` lists them.
    pub const ALL: [UpAxis; 6] = [
        UpAxis::Y,
        UpAxis::Z,
        UpAxis::NegY,
        UpAxis::NegZ,
        UpAxis::X,
        UpAxis::NegX,
    ];

    /// The name as flags and style files write it: `y`, `z`, `-y`, `-z`, `x`, `-x`.
    pub fn name(self) -> &'static str {
        match self {
            UpAxis::Y => "y",
            UpAxis::Z => "z",
            UpAxis::NegY => "-y",
            UpAxis::NegZ => "-z",
            UpAxis::X => "x",
            UpAxis::NegX => "-x",
        }
    }

    /// Parses a [`UpAxis::name`] (case-insensitive, `+y` also accepted).
    pub fn parse(s: &str) -> Option<UpAxis> {
        let t = s.trim().to_ascii_lowercase();
        let t = t.strip_prefix('+').unwrap_or(&t);
        UpAxis::ALL.into_iter().find(|a| a.name() == t)
    }

    /// The unit up vector.
    pub fn up(self) -> Vec3 {
        match self {
            UpAxis::Y => Vec3::Y,
            UpAxis::Z => Vec3::Z,
            UpAxis::NegY => Vec3::NEG_Y,
            UpAxis::NegZ => Vec3::NEG_Z,
            UpAxis::X => Vec3::X,
            UpAxis::NegX => Vec3::NEG_X,
        }
    }

    /// The unit direction the model's front faces (where the camera sits at yaw 0, pitch 0).
    pub fn front(self) -> Vec3 {
        match self {
            UpAxis::Y | UpAxis::NegY | UpAxis::X | UpAxis::NegX => Vec3::Z,
            UpAxis::Z => Vec3::NEG_Y,
            UpAxis::NegZ => Vec3::Y,
        }
    }

    /// The unit direction to the model's right seen from the front: `up × front`.
    pub fn right(self) -> Vec3 {
        self.up().cross(self.front())
    }
}

/// How to place the camera, as read from a style file or the command line.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "style", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "style", serde(default, deny_unknown_fields))]
#[non_exhaustive]
pub struct CameraParams {
    /// Turn about the up axis, in degrees, from the front toward the right. Default: 0.
    pub yaw_deg: f32,
    /// Elevation above the model, in degrees, clamped to `[-90, 90]`. Default: 0.
    pub pitch_deg: f32,
    /// Distance from the eye to the point looked at, in model units; `None` picks the
    /// distance that frames the model. Default: `None`.
    pub distance: Option<f32>,
    /// Vertical field of view of the perspective camera, in degrees, in `(0, 180)`. Default: 35.
    pub fov_deg: f32,
    /// Orthographic instead of perspective projection. Default: false.
    pub ortho: bool,
    /// Free space around the model: for the sphere framings a fraction of the sphere's radius,
    /// for [`Camera::fit`] a fraction of the image's smaller side on every side (`>= 0`, and
    /// below 0.45 for `fit`). Default: 0.05.
    pub margin: f32,
    /// The world axis that is up in the picture, which yaw turns about. Default: `+Y`.
    pub up: UpAxis,
    /// The point looked at, in model units; `None` centres the model. Default: `None`.
    pub target: Option<Vec3>,
    /// A lens shift after framing, in image fractions: `(0.1, 0)` moves the whole picture a
    /// tenth of its width to the right, `(0, 0.1)` a tenth of its height up. Each component in
    /// `[-10, 10]`. Default: `(0, 0)`.
    pub pan: Vec2,
}

impl Default for CameraParams {
    fn default() -> Self {
        Self {
            yaw_deg: 0.0,
            pitch_deg: 0.0,
            distance: None,
            fov_deg: 35.0,
            ortho: false,
            margin: 0.05,
            up: UpAxis::Y,
            target: None,
            pan: Vec2::ZERO,
        }
    }
}

impl CameraParams {
    /// Checks every value.
    ///
    /// # Errors
    /// A [`ParamError`] naming the first bad field: a non-finite angle, `fov_deg` outside `(0, 180)`, a
    /// distance that is not a finite number > 0, or a negative or non-finite margin.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (field, angle) in [("yaw_deg", self.yaw_deg), ("pitch_deg", self.pitch_deg)] {
            if !angle.is_finite() {
                return Err(ParamError::new(
                    field,
                    angle,
                    "camera angles must be finite numbers of degrees",
                ));
            }
        }
        if !(self.fov_deg > 0.0 && self.fov_deg < 180.0) {
            return Err(ParamError::new(
                "fov_deg",
                self.fov_deg,
                "it must be a number of degrees in (0, 180), e.g. 35",
            ));
        }
        if let Some(d) = self.distance
            && !(d.is_finite() && d > 0.0)
        {
            return Err(ParamError::new(
                "distance",
                d,
                "it must be a finite number > 0 (or left out to frame the model)",
            ));
        }
        if !(self.margin.is_finite() && self.margin >= 0.0) {
            return Err(ParamError::new(
                "margin",
                self.margin,
                "it must be a finite number >= 0 (a fraction of the model's size)",
            ));
        }
        if let Some(t) = self.target
            && !t.is_finite()
        {
            return Err(ParamError::new(
                "target",
                t,
                "the point looked at must have finite coordinates, e.g. 0,0,0",
            ));
        }
        if !(self.pan.is_finite() && self.pan.abs().max_element() <= MAX_PAN) {
            return Err(ParamError::new(
                "pan",
                self.pan,
                "it must be two finite image fractions in [-10, 10], e.g. 0.1,0",
            ));
        }
        Ok(())
    }

    /// The unit direction from the point looked at toward the eye, and the picture's up
    /// direction (perpendicular to it, also at the poles), for these angles and up axis.
    pub fn orientation(&self) -> (Vec3, Vec3) {
        let yaw = if self.yaw_deg.is_finite() {
            self.yaw_deg.to_radians()
        } else {
            0.0
        };
        let pitch = if self.pitch_deg.is_finite() {
            self.pitch_deg
                .clamp(-PITCH_LIMIT_DEG, PITCH_LIMIT_DEG)
                .to_radians()
        } else {
            0.0
        };
        let (r, u, f) = (self.up.right(), self.up.up(), self.up.front());
        let horizontal = r * yaw.sin() + f * yaw.cos();
        let dir = horizontal * pitch.cos() + u * pitch.sin();
        // The derivative of `dir` by pitch: up in the picture, defined at the poles too.
        let picture_up = u * pitch.cos() - horizontal * pitch.sin();
        (
            dir.try_normalize().unwrap_or(f),
            picture_up.try_normalize().unwrap_or(u),
        )
    }

    /// The lens shift as a clip-space translation (identity for no pan).
    pub(crate) fn shift(&self) -> Mat4 {
        let pan = if self.pan.is_finite() {
            self.pan.clamp(Vec2::splat(-MAX_PAN), Vec2::splat(MAX_PAN))
        } else {
            Vec2::ZERO
        };
        if pan == Vec2::ZERO {
            Mat4::IDENTITY
        } else {
            Mat4::from_translation(Vec3::new(2.0 * pan.x, 2.0 * pan.y, 0.0))
        }
    }
}

/// A placed camera: view and projection matrices for one viewport.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// World to view space.
    pub view: Mat4,
    /// View to clip space (depth in `[0, 1]`).
    pub proj: Mat4,
    /// Eye position in world space.
    pub eye: Vec3,
    /// The point looked at (the bounding sphere's centre), world space.
    pub target: Vec3,
    /// World-space up vector used to build the view.
    pub up: Vec3,
    /// Orthographic projection.
    pub ortho: bool,
    /// Viewport size in pixels.
    pub viewport: UVec2,
    /// Near plane distance, model units.
    pub near: f32,
    /// Far plane distance, model units.
    pub far: f32,
    /// Radius of the framed bounding sphere, model units.
    pub radius: f32,
}

impl Camera {
    /// Places a camera that shows the whole bounding sphere of `bounds` in a `width` × `height`
    /// viewport, with `params.margin` of its radius spare on the tighter side.
    ///
    /// Invalid values are made safe rather than refused (call [`CameraParams::validate`] to
    /// report them): a zero-size box frames a unit sphere, a bad distance means automatic, a bad
    /// field of view means 35°, a zero viewport side counts as 1. The near plane is kept a small
    /// positive fraction of the scene size, so a camera inside the model still gives finite
    /// matrices.
    pub fn frame(bounds: Aabb, params: &CameraParams, width: u32, height: u32) -> Camera {
        Self::frame_sphere(
            bounds.center(),
            0.5 * bounds.diagonal(),
            params,
            width,
            height,
        )
    }

    /// Like [`Camera::frame`], for the sphere of `radius` around `center` (e.g. the tight
    /// bounding sphere of a model's vertices, which frames a round model more closely than its
    /// box's sphere does).
    pub fn frame_sphere(
        center: Vec3,
        radius: f32,
        params: &CameraParams,
        width: u32,
        height: u32,
    ) -> Camera {
        let viewport = UVec2::new(width.max(1), height.max(1));
        let aspect = viewport.x as f32 / viewport.y as f32;
        let target = if center.is_finite() {
            center
        } else {
            Vec3::ZERO
        };
        let r = radius;
        let radius = if r.is_finite() && r > 0.0 { r } else { 1.0 };
        let margin = if params.margin.is_finite() {
            params.margin.max(0.0)
        } else {
            0.05
        };
        let fit = radius * (1.0 + margin);
        let fov_deg = if params.fov_deg > 0.0 && params.fov_deg < 180.0 {
            params.fov_deg
        } else {
            35.0
        };
        let half_v = 0.5 * fov_deg.to_radians();
        // The tighter of the two half-angles decides the distance.
        let half_h = (half_v.tan() * aspect).atan();
        let half_min = half_v.min(half_h);
        let auto_distance = if params.ortho {
            // Any distance works for ortho; keep the eye well outside the sphere.
            3.0 * fit
        } else {
            fit / half_min.sin()
        };
        let distance = match params.distance {
            Some(d) if d.is_finite() && d > 0.0 => d,
            _ => auto_distance,
        };

        let (dir, up) = params.orientation();
        // A look-at point away from the centre: keep the whole sphere in front of the eye.
        let (target, distance) = match params.target {
            Some(t) if t.is_finite() => {
                let d = match params.distance {
                    Some(d) if d.is_finite() && d > 0.0 => d,
                    _ => auto_distance + t.distance(target),
                };
                (t, d)
            }
            _ => (target, distance),
        };
        let eye = target + dir * distance;
        let view = Mat4::look_at_rh(eye, target, up);
        // Near and far bracket the sphere, with the near plane never closer than a small
        // fraction of its radius (inside the model the part behind the near plane is clipped).
        let min_near = radius * 1e-3;
        let reach = 1.01 * fit + (target - center_or_zero(center)).length();
        let near = (distance - reach).max(min_near);
        let far = (distance + reach).max(near + radius);
        let proj = if params.ortho {
            let (hw, hh) = if aspect >= 1.0 {
                (fit * aspect, fit)
            } else {
                (fit, fit / aspect)
            };
            Mat4::orthographic_rh(-hw, hw, -hh, hh, near, far)
        } else {
            Mat4::perspective_rh(2.0 * half_v, aspect, near, far)
        };
        let proj = params.shift() * proj;
        Camera {
            view,
            proj,
            eye,
            target,
            up,
            ortho: params.ortho,
            viewport,
            near,
            far,
            radius,
        }
    }

    /// The picture's right and up unit vectors in world space.
    pub fn screen_axes(&self) -> (Vec3, Vec3) {
        let fwd = (self.target - self.eye)
            .try_normalize()
            .unwrap_or(Vec3::NEG_Z);
        let right = fwd.cross(self.up).try_normalize().unwrap_or(Vec3::X);
        (right, right.cross(fwd))
    }

    /// World to clip space (`proj * view`).
    pub fn view_proj(&self) -> Mat4 {
        self.proj * self.view
    }

    /// Projects a world point to pixel coordinates: `x` right and `y` down in pixels (pixel
    /// `(i, j)` covers `[i, i+1) × [j, j+1)`, so its centre is at `(i + 0.5, j + 0.5)`), and `z`
    /// the depth in `[0, 1]` (0 at the near plane). Points behind a perspective eye give
    /// non-finite or mirrored values; check the depth range.
    pub fn project(&self, p: Vec3) -> Vec3 {
        let clip = self.view_proj() * p.extend(1.0);
        let ndc = clip.xyz() / clip.w;
        Vec3::new(
            (ndc.x * 0.5 + 0.5) * self.viewport.x as f32,
            (0.5 - ndc.y * 0.5) * self.viewport.y as f32,
            ndc.z,
        )
    }

    /// [`Camera::project`] for a point that shows: `None` unless the result is finite and its
    /// depth is in `[0, 1]` (between the near and far planes, in front of the eye).
    pub fn project_visible(&self, p: Vec3) -> Option<Vec3> {
        let q = self.project(p);
        (q.is_finite() && (0.0..=1.0).contains(&q.z)).then_some(q)
    }

    /// Unit vector from world point `p` toward the eye (`v` of the illumination model); the same
    /// everywhere for an orthographic camera.
    pub fn view_dir_at(&self, p: Vec3) -> Vec3 {
        if self.ortho {
            self.forward_to_eye()
        } else {
            (self.eye - p)
                .try_normalize()
                .unwrap_or(self.forward_to_eye())
        }
    }

    /// Unit vector from the target toward the eye.
    pub fn forward_to_eye(&self) -> Vec3 {
        (self.eye - self.target).try_normalize().unwrap_or(Vec3::Z)
    }

    /// The unit direction toward the light in world space, from `params.light` in its space.
    pub fn light_world(&self, params: &ShadingParams) -> Vec3 {
        let l = params.light_dir();
        match params.light_space {
            LightSpace::World => l,
            LightSpace::View => self
                .view
                .inverse()
                .transform_vector3(l)
                .try_normalize()
                .unwrap_or(Vec3::Z),
        }
    }

    /// The unit direction toward the light in view space.
    pub fn light_view(&self, params: &ShadingParams) -> Vec3 {
        let l = params.light_dir();
        match params.light_space {
            LightSpace::View => l,
            LightSpace::World => self
                .view
                .transform_vector3(l)
                .try_normalize()
                .unwrap_or(Vec3::Z),
        }
    }

    /// Size of one model unit in pixels at the target's depth (exact for ortho).
    pub fn pixels_per_unit(&self) -> f32 {
        let right = self.view.inverse().transform_vector3(Vec3::X);
        let a = self.project(self.target);
        let b = self.project(self.target + right);
        (b - a).truncate().length()
    }
}

/// `c` if finite, else the origin (what the framings look at for a broken centre).
fn center_or_zero(c: Vec3) -> Vec3 {
    if c.is_finite() { c } else { Vec3::ZERO }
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
    fn ortho_front_looks_down_minus_z() {
        let p = CameraParams {
            ortho: true,
            ..Default::default()
        };
        let c = Camera::frame(unit_box(), &p, 200, 100);
        assert!(c.eye.z > 0.0 && c.eye.x.abs() < 1e-5 && c.eye.y.abs() < 1e-5);
        assert!((c.view_dir_at(Vec3::new(0.7, -0.3, 0.1)) - Vec3::Z).length() < 1e-5);
        // Centre projects to the image centre; +X to the right, +Y up (smaller pixel y).
        let m = c.project(Vec3::ZERO);
        assert!((m.x - 100.0).abs() < 1e-3 && (m.y - 50.0).abs() < 1e-3);
        let right = c.project(Vec3::X);
        let up = c.project(Vec3::Y);
        assert!(right.x > m.x && (right.y - m.y).abs() < 1e-3);
        assert!(up.y < m.y);
        // Nearer points have smaller depth.
        assert!(c.project(Vec3::Z).z < m.z);
    }

    #[test]
    fn framing_fits_the_sphere_with_margin() {
        let b = unit_box();
        let r = 3f32.sqrt();
        for ortho in [false, true] {
            for (w, h) in [(512, 512), (800, 400), (300, 900)] {
                for yaw in [0.0, 37.0, 180.0] {
                    for pitch in [0.0, 45.0, -89.9, 90.0] {
                        let p = CameraParams {
                            ortho,
                            yaw_deg: yaw,
                            pitch_deg: pitch,
                            margin: 0.1,
                            ..Default::default()
                        };
                        let c = Camera::frame(b, &p, w, h);
                        assert!(c.view.is_finite() && c.proj.is_finite());
                        // Silhouette points of the bounding sphere, seen from the eye.
                        let fwd = (c.target - c.eye).normalize();
                        let right = fwd.cross(c.up).normalize();
                        let up = right.cross(fwd);
                        let mut max_frac: f32 = 0.0;
                        for k in 0..64 {
                            let a = k as f32 / 64.0 * std::f32::consts::TAU;
                            let dir = right * a.cos() + up * a.sin();
                            // For perspective, the tangent point is slightly nearer to the eye;
                            // the sphere's apparent radius is asin(r/d).
                            let d = (c.eye - c.target).length();
                            let pt = if ortho {
                                c.target + dir * r
                            } else {
                                let ang = (r / d).asin();
                                c.eye + (fwd * ang.cos() + dir * ang.sin()) * d
                            };
                            let s = c.project(pt);
                            assert!(s.is_finite());
                            let fx = (s.x - w as f32 / 2.0).abs() / (w as f32 / 2.0);
                            let fy = (s.y - h as f32 / 2.0).abs() / (h as f32 / 2.0);
                            max_frac = max_frac.max(fx.max(fy));
                        }
                        let want = 1.0 / 1.1;
                        assert!(
                            (max_frac - want).abs() < 0.01,
                            "ortho {ortho} {w}x{h} yaw {yaw} pitch {pitch}: {max_frac}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn yaw_and_pitch_move_the_eye() {
        let b = unit_box();
        let c = Camera::frame(
            b,
            &CameraParams {
                yaw_deg: 90.0,
                ..Default::default()
            },
            100,
            100,
        );
        assert!(c.eye.x > 0.0 && c.eye.z.abs() < 1e-4);
        let c = Camera::frame(
            b,
            &CameraParams {
                pitch_deg: 30.0,
                ..Default::default()
            },
            100,
            100,
        );
        assert!(c.eye.y > 0.0);
        // Pitch is clamped short of the pole.
        let c = Camera::frame(
            b,
            &CameraParams {
                pitch_deg: 90.0,
                ..Default::default()
            },
            100,
            100,
        );
        assert!(c.view.is_finite());
        let dir = c.forward_to_eye();
        assert!((dir.y.asin().to_degrees() - PITCH_LIMIT_DEG).abs() < 1e-3);
    }

    #[test]
    fn inside_the_mesh_is_finite() {
        let p = CameraParams {
            distance: Some(0.01),
            ..Default::default()
        };
        let c = Camera::frame(unit_box(), &p, 64, 64);
        assert!(c.near > 0.0 && c.far > c.near);
        assert!(c.view.is_finite() && c.proj.is_finite());
        let s = c.project(c.target);
        assert!(s.is_finite());
        // Degenerate bounds: a single point still gives a usable camera.
        let point = Aabb {
            min: Vec3::ONE,
            max: Vec3::ONE,
        };
        let c = Camera::frame(point, &CameraParams::default(), 0, 0);
        assert!(c.view.is_finite() && c.proj.is_finite() && c.viewport == UVec2::ONE);
    }

    #[test]
    fn light_spaces() {
        let b = unit_box();
        let c = Camera::frame(
            b,
            &CameraParams {
                yaw_deg: 90.0,
                ..Default::default()
            },
            10,
            10,
        );
        let view_light = ShadingParams {
            light: Vec3::Z,
            ..Default::default()
        };
        // A view-space head-on light points at the eye, which is on +X.
        assert!((c.light_world(&view_light) - Vec3::X).length() < 1e-4);
        assert!((c.light_view(&view_light) - Vec3::Z).length() < 1e-6);
        let world_light = ShadingParams {
            light: Vec3::X,
            light_space: LightSpace::World,
            ..Default::default()
        };
        assert!((c.light_view(&world_light) - Vec3::Z).length() < 1e-4);
    }

    #[test]
    fn validate_params() {
        assert!(CameraParams::default().validate().is_ok());
        for bad in [
            CameraParams {
                fov_deg: 0.0,
                ..Default::default()
            },
            CameraParams {
                distance: Some(-1.0),
                ..Default::default()
            },
            CameraParams {
                yaw_deg: f32::NAN,
                ..Default::default()
            },
            CameraParams {
                margin: -0.1,
                ..Default::default()
            },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
    }
}
