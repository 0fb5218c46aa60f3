//! Styles: every shading and line parameter in one TOML document, and the built-in presets.
//!
//! A style file has two tables, both optional, and every key in them is optional too (missing
//! keys take their defaults):
//!
//! ```toml
//! [shading]              # illum::ShadingParams
//! shading = "toon"
//! diffuse_threshold = 0.5
//! light = [1.0, 1.0, 2.0]
//!
//! [lines]                # LineStyle
//! enabled = true
//! width_min = 1.0
//! width_max = 3.0
//! contour = true         # face-crossing line types: contour, suggestive, ridge, valley,
//! ridge = true           # intersection (all off by default)
//! ```
//!
//! `[lines]` may also hold any number of `[[lines.set]]` tables, each a selection of lines with
//! its own style ([`LineSet`], `sets.rs`). Without sets, the `[lines]` keys are one implicit
//! set ([`LineStyle::effective_sets`]). Widths are pixels at an image height of 1024 unless
//! `units = "px"` ([`LineStyle::width_scale`]).
//!
//! Unknown keys are errors that name the key and the line, so a typo never passes silently.
//! Reading and writing TOML and the presets (`file.rs`) need the `style` feature (on by
//! default); the types and their checks are always there.

use glam::Vec4;
#[cfg(feature = "style")]
use serde::{Deserialize, Serialize};

use crate::illum::ShadingParams;
use crate::params::ParamError;

#[cfg(feature = "style")]
mod file;
mod sets;
#[cfg(feature = "style")]
pub use file::{MAX_STYLE_BYTES, PRESETS, StyleError, preset, preset_names};
pub use sets::{
    LineSet, MAX_WIDTH, REFERENCE_HEIGHT, SetVisibility, SetWidth, WidthFrom, WidthUnits,
    glob_match,
};

/// Where a stroke's darkness (which sets its width) comes from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "style", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "style", serde(rename_all = "snake_case"))]
pub enum LineDarkness {
    /// The toon band: 1 in the shadow tone, 0 in the lit tone (so strokes are thick exactly where
    /// the shading is dark). Default.
    #[default]
    Band,
    /// The continuous `1 - max(L·n, 0)`.
    Smooth,
}

/// How lines are drawn: the paper's Section III.B, plus the line types beyond silhouettes.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "style", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "style", serde(default, deny_unknown_fields))]
#[non_exhaustive]
pub struct LineStyle {
    /// Whether lines are drawn at all. Default: false (the `--lines` flag turns them on).
    pub enabled: bool,
    /// Silhouette edges (Eq. 6). Default: true.
    pub silhouette: bool,
    /// Boundary edges (edges with one face). Default: true.
    pub boundary: bool,
    /// Crease edges (dihedral angle above `crease_angle_deg`). Default: false.
    pub crease: bool,
    /// Borders between materials. Default: false.
    pub material: bool,
    /// Smooth (interpolated) contours, the zero set of `n·(eye − p)` across faces (see
    /// [`crate::lines::contour`]). Default: false.
    pub contour: bool,
    /// Suggestive contours (see [`crate::lines::suggestive`]). Default: false.
    pub suggestive: bool,
    /// Ridges (see [`crate::lines::ridges`]). Default: false.
    pub ridge: bool,
    /// Valleys (see [`crate::lines::ridges`]). Default: false.
    pub valley: bool,
    /// Intersections of surfaces (see [`crate::lines::intersection`]). Default: false.
    pub intersection: bool,
    /// Suggestive contours are kept where `Dw κr · D²` (the radial curvature's derivative
    /// toward the eye, times the squared bounding-box diagonal) exceeds this, `>= 0`.
    /// Default: [`crate::lines::suggestive::DEFAULT_THRESHOLD`] (1).
    pub suggestive_threshold: f32,
    /// Ridges and valleys are kept where `|κ| · D` (principal curvature times the
    /// bounding-box diagonal) exceeds this, `>= 0`. Default:
    /// [`crate::lines::ridges::DEFAULT_THRESHOLD`] (10).
    pub ridge_threshold: f32,
    /// Dihedral angle in degrees above which an edge is a crease, in `(0, 180)`. Default: 60.
    pub crease_angle_deg: f32,
    /// Stroke width in pixels (at the reference height, see [`LineStyle::units`]) where the
    /// surface is lit (darkness 0), `> 0`. Default: 1.5.
    pub width_min: f32,
    /// Stroke width in pixels where the surface is darkest (darkness 1), `>= width_min`.
    /// Default: 4.0.
    pub width_max: f32,
    /// Length in pixels over which open stroke ends taper to a point, `>= 0`. Default: 6.
    pub taper_px: f32,
    /// Linear RGBA line colour. Default: opaque black.
    pub color: Vec4,
    /// What darkness follows. Default: [`LineDarkness::Band`].
    pub darkness: LineDarkness,
    /// Whether width follows darkness (the paper's stylization); false draws every stroke at
    /// `width_min`. Default: true.
    pub stylized: bool,
    /// Strokes shorter than this on screen, in pixels, are dropped (`>= 0`; 0 keeps all).
    /// Tiny silhouette loops on near-grazing faces appear and vanish from one frame to the
    /// next; dropping them is the simplest cure for that flicker. Default: 0.
    pub min_length_px: f32,
    /// Hysteresis on the facing test in degrees, in `[0, 45]`: in an animation (turntable,
    /// viewer), a face seen within this angle of edge-on keeps last frame's facing, so
    /// silhouettes on near-grazing faces stop flickering. A single image is unaffected (it has
    /// no previous frame). Default: 0 (off).
    pub facing_hysteresis_deg: f32,
    /// Length in pixels, in `[0, 64]`, over which a stroke's width changes where it crosses a
    /// tone boundary (band darkness steps there): the width ramps smoothly along the stroke
    /// instead of stepping. 0 keeps the step. Default: 3.
    pub width_blend_px: f32,
    /// What widths, tapers, dashes and the minimum stroke length are measured in: pixels at an
    /// image height of [`REFERENCE_HEIGHT`] (1024), scaled with the image height
    /// ([`WidthUnits::Reference`]), or absolute pixels ([`WidthUnits::Px`]). Applies to the
    /// `[lines]` keys and to every set. Default: [`WidthUnits::Reference`].
    pub units: WidthUnits,
    /// Line sets (`[[lines.set]]`), each a selection drawn with its own style, in their
    /// [`LineSet::order`]. Empty (the default): the keys above are one implicit set.
    #[cfg_attr(
        feature = "style",
        serde(rename = "set", skip_serializing_if = "Vec::is_empty")
    )]
    pub sets: Vec<LineSet>,
}

impl Default for LineStyle {
    fn default() -> Self {
        Self {
            enabled: false,
            silhouette: true,
            boundary: true,
            crease: false,
            material: false,
            contour: false,
            suggestive: false,
            ridge: false,
            valley: false,
            intersection: false,
            suggestive_threshold: crate::lines::suggestive::DEFAULT_THRESHOLD,
            ridge_threshold: crate::lines::ridges::DEFAULT_THRESHOLD,
            crease_angle_deg: 60.0,
            width_min: 1.5,
            width_max: 4.0,
            taper_px: 6.0,
            color: Vec4::new(0.0, 0.0, 0.0, 1.0),
            darkness: LineDarkness::Band,
            stylized: true,
            min_length_px: 0.0,
            facing_hysteresis_deg: 0.0,
            width_blend_px: 3.0,
            units: WidthUnits::Reference,
            sets: Vec::new(),
        }
    }
}

impl LineStyle {
    /// The factor from style pixels to image pixels for an image `height` pixels high:
    /// `height / 1024` with [`WidthUnits::Reference`] (1 for a zero height), 1 with
    /// [`WidthUnits::Px`].
    pub fn width_scale(&self, height: u32) -> f32 {
        match self.units {
            WidthUnits::Px => 1.0,
            WidthUnits::Reference if height == 0 => 1.0,
            WidthUnits::Reference => height as f32 / REFERENCE_HEIGHT,
        }
    }

    /// The line types of the `[lines]` keys (`silhouette`, `boundary`, ...).
    pub fn kinds(&self) -> crate::lines::LineKinds {
        self.types().mask()
    }

    /// The line types these keys turn on.
    pub fn types(&self) -> crate::lines::LineTypes {
        crate::lines::LineTypes {
            silhouette: self.silhouette,
            boundary: self.boundary,
            crease: self.crease,
            material: self.material,
            contour: self.contour,
            suggestive: self.suggestive,
            ridge: self.ridge,
            valley: self.valley,
            intersection: self.intersection,
        }
    }

    /// The set the `[lines]` keys make when there are no `[[lines.set]]` tables: their types,
    /// colour, widths (constant at `width_min` when not `stylized`) and taper, visible pieces
    /// only, named `lines`.
    pub fn implicit_set(&self) -> LineSet {
        LineSet {
            name: "lines".to_owned(),
            types: self.kinds(),
            color: self.color,
            width: if self.stylized {
                SetWidth::Range {
                    min: self.width_min,
                    max: self.width_max,
                }
            } else {
                SetWidth::Constant(self.width_min)
            },
            width_from: if self.stylized {
                WidthFrom::Darkness
            } else {
                WidthFrom::Constant
            },
            taper: self.taper_px,
            ..LineSet::default()
        }
    }

    /// The sets drawn, in drawing order ([`LineSet::order`], ties in file order), each with its
    /// index in [`LineStyle::sets`] (0 for the implicit set): the `[[lines.set]]` tables, or
    /// [`LineStyle::implicit_set`] when there are none.
    pub fn effective_sets(&self) -> Vec<(usize, LineSet)> {
        if self.sets.is_empty() {
            return vec![(0, self.implicit_set())];
        }
        let mut sets: Vec<(usize, LineSet)> = self.sets.iter().cloned().enumerate().collect();
        sets.sort_by_key(|(i, s)| (s.order, *i));
        sets
    }

    /// Checks every value.
    ///
    /// # Errors
    /// A [`ParamError`] naming the first bad value.
    pub fn validate(&self) -> Result<(), ParamError> {
        if !(self.crease_angle_deg > 0.0 && self.crease_angle_deg < 180.0) {
            return Err(ParamError::new(
                "crease_angle_deg",
                self.crease_angle_deg,
                "it must be a number of degrees in (0, 180), e.g. 60",
            ));
        }
        if !(self.width_min.is_finite() && self.width_min > 0.0 && self.width_min <= 256.0) {
            return Err(ParamError::new(
                "width_min",
                self.width_min,
                "it must be a width in pixels in (0, 256]",
            ));
        }
        if !(self.width_max.is_finite()
            && self.width_max >= self.width_min
            && self.width_max <= 256.0)
        {
            return Err(ParamError::new(
                "width_max",
                self.width_max,
                format!(
                    "it must be a width in pixels from width_min ({}) to 256",
                    self.width_min
                ),
            ));
        }
        if !(self.taper_px.is_finite() && self.taper_px >= 0.0) {
            return Err(ParamError::new(
                "taper_px",
                self.taper_px,
                "it must be a length in pixels >= 0",
            ));
        }
        if !(self.min_length_px.is_finite() && self.min_length_px >= 0.0) {
            return Err(ParamError::new(
                "min_length_px",
                self.min_length_px,
                "it must be a length in pixels >= 0 (0 keeps every stroke)",
            ));
        }
        if !(self.facing_hysteresis_deg >= 0.0 && self.facing_hysteresis_deg <= 45.0) {
            return Err(ParamError::new(
                "facing_hysteresis_deg",
                self.facing_hysteresis_deg,
                "it must be an angle in degrees in [0, 45] (0 turns it off; 2 to 5 removes most silhouette flicker)",
            ));
        }
        if !(self.suggestive_threshold.is_finite() && self.suggestive_threshold >= 0.0) {
            return Err(ParamError::new(
                "suggestive_threshold",
                self.suggestive_threshold,
                "it must be a number >= 0 (the scale-free Dw kr threshold; 1 is the default)",
            ));
        }
        if !(self.ridge_threshold.is_finite() && self.ridge_threshold >= 0.0) {
            return Err(ParamError::new(
                "ridge_threshold",
                self.ridge_threshold,
                "it must be a number >= 0 (curvature times the model's diagonal; 10 is the default)",
            ));
        }
        if !(self.width_blend_px >= 0.0 && self.width_blend_px <= 64.0) {
            return Err(ParamError::new(
                "width_blend_px",
                self.width_blend_px,
                "it must be a length in pixels in [0, 64] (0 keeps the width's steps)",
            ));
        }
        if !self.color.is_finite() || self.color.min_element() < 0.0 || self.color.w > 1.0 {
            return Err(ParamError::new(
                "color",
                self.color,
                "components must be finite and >= 0, alpha at most 1",
            ));
        }
        for (i, set) in self.sets.iter().enumerate() {
            set.validate()
                .map_err(|e| e.in_section(&format!("set[{}] ({})", i + 1, set.display_name(i))))?;
        }
        Ok(())
    }
}

/// A complete style: the model's up axis, shading and lines.
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(feature = "style", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "style", serde(default, deny_unknown_fields))]
#[non_exhaustive]
pub struct Style {
    /// The model's up axis (`up = "z"`), or `"auto"` for the file's convention (see
    /// [`crate::up_axis`]). Default: auto.
    pub up: crate::up_axis::UpChoice,
    /// The illumination model's parameters.
    pub shading: ShadingParams,
    /// The line parameters.
    pub lines: LineStyle,
}

impl Style {
    /// Checks the shading and line values.
    ///
    /// # Errors
    /// A [`ParamError`] naming the first bad value (line fields as `lines.FIELD`).
    pub fn validate(&self) -> Result<(), ParamError> {
        self.shading.validate()?;
        self.lines.validate().map_err(|e| e.in_section("lines"))
    }
}
