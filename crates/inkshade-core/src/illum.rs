//! The toon illumination model of the paper (Section III.A, Eq. 1-5) and its Phong baseline: the
//! one CPU source of truth for the formulas the GPU shaders implement.
//!
//! Symbols follow the paper:
//!
//! | symbol | field | meaning |
//! |---|---|---|
//! | `a_l` | [`ShadingParams::ambient_light`] | ambient coefficient of the light |
//! | `a_m` | [`ShadingParams::ambient_material`] | ambient coefficient of the material |
//! | `d_l` | [`ShadingParams::diffuse_light`] | diffuse coefficient of the light |
//! | `d_m` | [`ShadingParams::diffuse_material`] | diffuse coefficient of the material |
//! | `S_l` | [`ShadingParams::specular_light`] | specular colour of the light |
//! | `S_m` | [`ShadingParams::specular_material`] | specular colour of the material |
//! | `t_h` | [`ShadingParams::diffuse_threshold`] | diffuse threshold, `-1 <= t_h <= 1` |
//! | `t_s` | [`ShadingParams::specular_threshold`] | specular threshold, `-1 <= t_s < 1` |
//! | `n` (exponent) | [`ShadingParams::shininess`] | Phong shininess |
//! | `L` | `l` argument | unit vector from the surface TOWARD the light |
//! | `n` (vector) | `n` argument | unit surface normal |
//! | `v` | `v` argument | unit vector from the surface toward the eye |
//!
//! The two models:
//!
//! - Phong baseline (Eq. 1 plus the specular term of Eq. 4):
//!   `C = a_l*a_m + max(L·n, 0)*d_l*d_m + S_l*S_m*max(spec, 0)^n`.
//! - Toon (Eq. 3 plus the thresholded highlight of Eq. 5):
//!   `C = a_l*a_m + thresh(L·n, t_h)*d_l*d_m + thresh(spec, t_s)*S_l*S_m`,
//!   with `thresh(a, b) = 1 if a >= b else 0` (Eq. 2).
//!
//! `spec` is the raw specular dot product chosen by [`SpecularModel`]. In toon mode the highlight
//! thresholds that raw dot, so with [`SpecularModel::Phong`] the highlight is exactly the region
//! where `R·v >= t_s`; the shininess `n` only shapes the Phong baseline (a power is monotonic, so
//! thresholding `spec^n` against `t_s` would only rename the threshold). Except for
//! [`SpecularModel::Paper`], the highlight is zero where `L·n <= 0` (no highlight on the side facing
//! away from the light).
//!
//! Colours are linear RGB. [`shade`] does not clamp: the render target clamps to `[0, 1]`.

use glam::Vec3;
#[cfg(feature = "style")]
use serde::{Deserialize, Serialize};

use crate::params::ParamError;

/// Most extra tone bands a [`ShadingParams::bands`] ramp may have (the GPU uniform's size).
pub const MAX_BANDS: usize = 8;

/// Which illumination model to evaluate.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "style", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "style", serde(rename_all = "snake_case"))]
pub enum ShadingModel {
    /// The smooth Phong baseline (Eq. 1 plus Eq. 4), what the paper compares against.
    Phong,
    /// The paper's toon model (Eq. 3 plus Eq. 5): hard-edged tones and highlight. Default.
    #[default]
    Toon,
}

/// Which dot product the highlight uses (`spec` in the module formulas).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "style", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "style", serde(rename_all = "snake_case"))]
pub enum SpecularModel {
    /// `L·v`, literally the paper's Eq. 4/5. It does not depend on the normal, so the highlight is
    /// all-or-nothing over the whole surface (every pixel gets it or none does); kept as an option
    /// for fidelity to the text. It is not gated by `L·n > 0`.
    Paper,
    /// `R·v` with `R = reflect(-L, n) = 2(n·L)n - L`: the classic Phong specular term of the
    /// paper's reference \[24\]. Default, because it gives the localized highlight the paper's
    /// figures show, which the literal `L·v` cannot.
    #[default]
    Phong,
    /// `n·H` with the half vector `H = normalize(L + v)` (Blinn-Phong): a rounder highlight.
    Blinn,
}

/// Where the per-pixel or per-vertex colour is evaluated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "style", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "style", serde(rename_all = "snake_case"))]
pub enum Evaluate {
    /// Per fragment, from the interpolated normal. Default.
    #[default]
    Pixel,
    /// Per vertex (the paper's vertex colour `C_i`), then interpolated across the triangle
    /// (Gouraud). Band edges follow the triangles; analytic anti-aliasing does not apply (MSAA
    /// still does).
    Vertex,
}

/// How band edges are anti-aliased.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "style", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "style", serde(rename_all = "snake_case"))]
pub enum AaMode {
    /// No anti-aliasing: the hard thresholds of Eq. 2, exactly, and no MSAA.
    None,
    /// Band and highlight edges are smoothed over about one pixel (a `smoothstep` whose width is
    /// the screen-space derivative of the dot product); geometry edges stay aliased.
    Analytic,
    /// 4x multisampling of geometry edges; band edges stay hard.
    Msaa,
    /// Both analytic band edges and 4x MSAA. Default.
    #[default]
    All,
}

impl AaMode {
    /// Whether band and highlight edges are smoothed analytically.
    pub fn analytic(self) -> bool {
        matches!(self, AaMode::Analytic | AaMode::All)
    }

    /// Whether geometry is multisampled.
    pub fn msaa(self) -> bool {
        matches!(self, AaMode::Msaa | AaMode::All)
    }
}

/// The space [`ShadingParams::light`] is given in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "style", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "style", serde(rename_all = "snake_case"))]
pub enum LightSpace {
    /// View space: `(0, 0, 1)` points at the viewer, `(1, 0, 0)` lights from the right of the
    /// image, `(0, 1, 0)` from the top. The light moves with the camera. Default.
    #[default]
    View,
    /// World space: the light stays fixed to the model when the camera turns.
    World,
}

/// One tone of an N-tone ramp (an extension beyond the paper's two tones).
///
/// A ramp replaces the diffuse term `thresh(L·n, t_h)*d_l*d_m` by `ramp(L·n)*d_l*d_m`, where
/// `ramp(x)` is the `color` of the band with the highest `threshold <= x`, or zero (pure ambient,
/// the shadow tone) when `x` is below every threshold. The paper's two tones are the one-band ramp
/// `[Band { threshold: t_h, color: (1, 1, 1) }]`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "style", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "style", serde(default, deny_unknown_fields))]
pub struct Band {
    /// Lower bound of `L·n` for this tone, in `[-1, 1]`. Thresholds must increase strictly
    /// from band to band. Default: 0.
    pub threshold: f32,
    /// Per-channel multiplier of `d_l*d_m` for this tone (linear; `(1,1,1)` is the fully lit
    /// tone). Default: `(1, 1, 1)`.
    pub color: Vec3,
}

impl Default for Band {
    fn default() -> Self {
        Self {
            threshold: 0.0,
            color: Vec3::ONE,
        }
    }
}

/// A thresholded rim light (an extension beyond the paper): adds `color` where
/// `1 - n·v >= threshold`, i.e. near the silhouette. Toon model only.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "style", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "style", serde(default, deny_unknown_fields))]
pub struct Rim {
    /// Linear colour added on the rim. Default: `(0.3, 0.3, 0.3)`.
    pub color: Vec3,
    /// Rim threshold on `1 - n·v`, in `[0, 1)`; larger means a thinner rim. Default: 0.6.
    pub threshold: f32,
    /// Only on the lit side (where the diffuse term is lit, `L·n >= t_h` or the ramp's first
    /// band); otherwise everywhere. Default: false.
    pub lit_only: bool,
}

impl Default for Rim {
    fn default() -> Self {
        Self {
            color: Vec3::splat(0.3),
            threshold: 0.6,
            lit_only: false,
        }
    }
}

/// Everything the illumination model needs, as read from a style file.
///
/// Defaults: a two-tone toon sphere where the lit tone is exactly the material colour
/// (`a_l + d_l = 1`), the shadow tone 30 % of it, and a small white highlight.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "style", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "style", serde(default, deny_unknown_fields))]
#[non_exhaustive]
pub struct ShadingParams {
    /// Toon or the Phong baseline. Default: [`ShadingModel::Toon`].
    pub shading: ShadingModel,
    /// `a_l`, linear RGB ambient coefficient of the light. Default: `(0.3, 0.3, 0.3)`.
    pub ambient_light: Vec3,
    /// `d_l`, linear RGB diffuse coefficient of the light. Default: `(0.7, 0.7, 0.7)`, so that the
    /// lit tone `a_l*a_m + d_l*d_m` equals the material colour.
    pub diffuse_light: Vec3,
    /// `S_l`, linear RGB specular colour of the light. Default: `(1, 1, 1)`.
    pub specular_light: Vec3,
    /// `S_m`, linear RGB specular colour of the material. Default: `(1, 1, 1)`.
    pub specular_material: Vec3,
    /// `a_m` override; `None` uses the model's colour (material colour × texture × vertex
    /// colour). Default: `None`.
    pub ambient_material: Option<Vec3>,
    /// `d_m` override; `None` uses the model's colour (material colour × texture × vertex
    /// colour). Default: `None`.
    pub diffuse_material: Option<Vec3>,
    /// `t_h`, the diffuse threshold of Eq. 3, in `[-1, 1]`. `-1` lights everything and `1` lights
    /// nothing (both give one flat colour, as the paper says). Ignored when `bands` is not empty.
    /// Default: 0.5 (lit within 60° of the light).
    pub diffuse_threshold: f32,
    /// `t_s`, the highlight threshold of Eq. 5 on the raw specular dot, in `[-1, 1)`.
    /// Default: 0.95.
    pub specular_threshold: f32,
    /// Phong shininess exponent `n` (> 0); only the Phong baseline uses it. Default: 32.
    pub shininess: f32,
    /// Which dot product the highlight uses. Default: [`SpecularModel::Phong`].
    pub specular: SpecularModel,
    /// Whether the highlight is drawn at all. Default: true.
    pub specular_enabled: bool,
    /// Optional N-tone ramp replacing the two tones (see [`Band`]); empty means the paper's two
    /// tones with `t_h`. At most [`MAX_BANDS`] bands, thresholds strictly increasing.
    /// Default: empty.
    pub bands: Vec<Band>,
    /// Optional rim light (toon model only). Default: `None`.
    pub rim: Option<Rim>,
    /// Per pixel or per vertex. Default: [`Evaluate::Pixel`].
    pub evaluate: Evaluate,
    /// Anti-aliasing. Default: [`AaMode::All`].
    pub aa: AaMode,
    /// Direction toward the light (need not be unit; it is normalized), in `light_space`.
    /// Default: `(1, 1, 2)` in view space: from the upper right, in front of the model.
    pub light: Vec3,
    /// The space `light` is given in. Default: [`LightSpace::View`].
    pub light_space: LightSpace,
    /// Shading-normal smoothing radius, as a fraction of the bounding-box diagonal, in
    /// `[0, 0.5]`: the shading uses normals smoothed with a Gaussian of this scale
    /// ([`crate::normal_smoothing`]), so that a noisy scan shows a few coherent highlights
    /// instead of flecks. 0 shades with the model's own normals (the paper's Eq. 3 and 5
    /// exactly). Applied to the mesh by the caller before upload. Default: 0.
    pub smooth_shading: f32,
    /// Highlight flecks smaller than a disc of this diameter in pixels are dropped from the
    /// picture ([`crate::highlight_size`]), `>= 0`; 0 keeps every highlight. Toon shading only.
    /// Applied by the caller after rendering. Default: 0.
    pub min_highlight_px: f32,
}

impl Default for ShadingParams {
    fn default() -> Self {
        Self {
            shading: ShadingModel::Toon,
            ambient_light: Vec3::splat(0.3),
            diffuse_light: Vec3::splat(0.7),
            specular_light: Vec3::ONE,
            specular_material: Vec3::ONE,
            ambient_material: None,
            diffuse_material: None,
            diffuse_threshold: 0.5,
            specular_threshold: 0.95,
            shininess: 32.0,
            specular: SpecularModel::Phong,
            specular_enabled: true,
            bands: Vec::new(),
            rim: None,
            evaluate: Evaluate::Pixel,
            aa: AaMode::All,
            light: Vec3::new(1.0, 1.0, 2.0),
            light_space: LightSpace::View,
            smooth_shading: 0.0,
            min_highlight_px: 0.0,
        }
    }
}

/// The paper's model as printed: two tones plus a thresholded highlight (Eq. 5), per pixel, no
/// ramp, no rim.
///
/// The highlight uses the Phong `R·v` term ([`SpecularModel::Phong`]) rather than the literal
/// `L·v`: the paper cites Phong \[24\] and its figures show a localized highlight, which `L·v`
/// (independent of the normal) cannot produce. Select [`SpecularModel::Paper`] for the literal
/// text. Thresholds: `t_h = 0.5`, `t_s = 0.95`.
pub fn paper_preset() -> ShadingParams {
    ShadingParams {
        shading: ShadingModel::Toon,
        bands: Vec::new(),
        rim: None,
        specular_enabled: true,
        specular: SpecularModel::Phong,
        evaluate: Evaluate::Pixel,
        ..ShadingParams::default()
    }
}

/// Eq. 2: `1` where `a >= b`, else `0`.
pub fn thresh(a: f32, b: f32) -> f32 {
    if a >= b { 1.0 } else { 0.0 }
}

/// The raw specular dot product of `model` (unit vectors in; see [`SpecularModel`]).
pub fn specular_dot(model: SpecularModel, n: Vec3, l: Vec3, v: Vec3) -> f32 {
    match model {
        SpecularModel::Paper => l.dot(v),
        SpecularModel::Phong => reflect(-l, n).dot(v),
        SpecularModel::Blinn => n.dot((l + v).normalize_or_zero()),
    }
}

/// Reflects the incident direction `i` about the unit normal `n` (GLSL/WGSL `reflect`).
pub fn reflect(i: Vec3, n: Vec3) -> Vec3 {
    i - 2.0 * n.dot(i) * n
}

fn check_unit_range(name: &str, x: f32, max_inclusive: bool) -> Result<(), ParamError> {
    let ok = x >= -1.0 && (x < 1.0 || (max_inclusive && x == 1.0));
    if ok {
        Ok(())
    } else {
        let range = if max_inclusive { "[-1, 1]" } else { "[-1, 1)" };
        Err(ParamError::new(
            name,
            x,
            format!("it must be a number in {range}"),
        ))
    }
}

fn check_color(name: &str, c: Vec3) -> Result<(), ParamError> {
    if !c.is_finite() {
        return Err(ParamError::new(
            name,
            c,
            "every component must be a finite number",
        ));
    }
    if c.min_element() < 0.0 {
        return Err(ParamError::new(name, c, "colours must not be negative"));
    }
    Ok(())
}

/// `v` scaled to unit length, computed in `f64` so that components far outside `f32`'s
/// comfortable range (`1e20`, whose square overflows `f32`, or `1e-25`, whose square
/// underflows) still give their direction. `None` when `v` is zero or not finite.
pub fn unit_direction(v: Vec3) -> Option<Vec3> {
    if !v.is_finite() {
        return None;
    }
    let d = v.as_dvec3();
    let len = d.length();
    (len > 0.0 && len.is_finite()).then(|| (d / len).as_vec3())
}

impl ShadingParams {
    /// Checks every value.
    ///
    /// # Errors
    /// A [`ParamError`] naming the first bad value: `t_h` outside `[-1, 1]`, `t_s` outside `[-1, 1)`, any
    /// NaN or infinity, a negative colour, `shininess <= 0`, a zero light direction, more than
    /// [`MAX_BANDS`] bands or band thresholds not strictly increasing, or a rim threshold outside
    /// `[0, 1)`.
    pub fn validate(&self) -> Result<(), ParamError> {
        check_color("ambient_light", self.ambient_light)?;
        check_color("diffuse_light", self.diffuse_light)?;
        check_color("specular_light", self.specular_light)?;
        check_color("specular_material", self.specular_material)?;
        if let Some(c) = self.ambient_material {
            check_color("ambient_material", c)?;
        }
        if let Some(c) = self.diffuse_material {
            check_color("diffuse_material", c)?;
        }
        check_unit_range("diffuse_threshold (t_h)", self.diffuse_threshold, true)?;
        if !(self.min_highlight_px >= 0.0 && self.min_highlight_px <= 1024.0) {
            return Err(ParamError::new(
                "min_highlight_px",
                self.min_highlight_px,
                "it must be a diameter in pixels in [0, 1024] (0 keeps every highlight)",
            ));
        }
        if !(self.smooth_shading >= 0.0 && self.smooth_shading <= 0.5) {
            return Err(ParamError::new(
                "smooth_shading",
                self.smooth_shading,
                "it must be a fraction of the model's size in [0, 0.5] (0 turns smoothing off; \
                 0.01 smooths a scan's noise)",
            ));
        }
        check_unit_range("specular_threshold (t_s)", self.specular_threshold, false)?;
        if !(self.shininess.is_finite() && self.shininess > 0.0) {
            return Err(ParamError::new(
                "shininess",
                self.shininess,
                "it must be a finite number > 0 (e.g. 32)",
            ));
        }
        if unit_direction(self.light).is_none() {
            return Err(ParamError::new(
                "light",
                self.light,
                "it must be a finite, non-zero direction toward the light",
            ));
        }
        if self.bands.len() > MAX_BANDS {
            return Err(ParamError::new(
                "bands",
                format!("a list of {}", self.bands.len()),
                format!("at most {MAX_BANDS} bands are supported"),
            ));
        }
        let mut previous = f32::NEG_INFINITY;
        for (i, band) in self.bands.iter().enumerate() {
            check_unit_range(&format!("bands[{i}].threshold"), band.threshold, true)?;
            check_color(&format!("bands[{i}].color"), band.color)?;
            if band.threshold <= previous {
                return Err(ParamError::new(
                    format!("bands[{i}].threshold"),
                    band.threshold,
                    format!(
                        "it must be above the band before's {previous}: thresholds increase \
                         strictly from band to band"
                    ),
                ));
            }
            previous = band.threshold;
        }
        if let Some(rim) = &self.rim {
            check_color("rim.color", rim.color)?;
            if !(rim.threshold >= 0.0 && rim.threshold < 1.0) {
                return Err(ParamError::new(
                    "rim.threshold",
                    rim.threshold,
                    "it must be a number in [0, 1)",
                ));
            }
        }
        Ok(())
    }

    /// The unit light direction in `light_space` (`light` normalized by [`unit_direction`],
    /// so `1e20,1e20,1e20` and `1e-20,1e-20,1e-20` are the same light as `1,1,1`; `+Z` if it
    /// is zero or not finite, which [`ShadingParams::validate`] refuses).
    pub fn light_dir(&self) -> Vec3 {
        unit_direction(self.light).unwrap_or(Vec3::Z)
    }

    /// The tone ramp actually used: `bands`, or the paper's single band at `t_h` when empty.
    pub fn effective_bands(&self) -> Vec<Band> {
        if self.bands.is_empty() {
            vec![Band {
                threshold: self.diffuse_threshold,
                color: Vec3::ONE,
            }]
        } else {
            self.bands.clone()
        }
    }
}

/// Whether a diffuse threshold passes, with the paper's flat-colour ends: `t >= 1` never lights,
/// `t <= -1` always lights (even a dot product rounded just below -1).
pub fn diffuse_step(x: f32, t: f32) -> f32 {
    if t >= 1.0 {
        0.0
    } else if t <= -1.0 {
        1.0
    } else {
        thresh(x, t)
    }
}

/// Evaluates the illumination model with hard thresholds (no anti-aliasing): the CPU mirror of
/// the shaders.
///
/// `n` is the surface normal, `l` the direction toward the light and `v` toward the eye, all in
/// the same space (they are normalized here); `base` is the model's linear colour (material colour
/// × texture × vertex colour), used for `a_m` and `d_m` unless overridden. Returns linear RGB,
/// not clamped.
pub fn shade(params: &ShadingParams, n: Vec3, l: Vec3, v: Vec3, base: Vec3) -> Vec3 {
    let n = n.normalize_or_zero();
    let l = l.normalize_or_zero();
    let v = v.normalize_or_zero();
    let a_m = params.ambient_material.unwrap_or(base);
    let d_m = params.diffuse_material.unwrap_or(base);
    let s = params.specular_light * params.specular_material;
    let ln = l.dot(n);
    let spec = specular_dot(params.specular, n, l, v);
    // The highlight needs the light in front of the surface, except for the literal paper term,
    // which has no normal in it.
    let spec_allowed =
        params.specular_enabled && (params.specular == SpecularModel::Paper || ln > 0.0);
    let ambient = params.ambient_light * a_m;
    match params.shading {
        ShadingModel::Phong => {
            let mut c = ambient + ln.max(0.0) * params.diffuse_light * d_m;
            if spec_allowed {
                c += s * spec.max(0.0).powf(params.shininess);
            }
            c
        }
        ShadingModel::Toon => {
            let mut tone = Vec3::ZERO;
            let mut lit = false;
            for band in params.effective_bands() {
                if diffuse_step(ln, band.threshold) > 0.0 {
                    tone = band.color;
                    lit = true;
                }
            }
            let mut c = ambient + tone * params.diffuse_light * d_m;
            if spec_allowed {
                c += thresh(spec, params.specular_threshold) * s;
            }
            if let Some(rim) = &params.rim
                && (!rim.lit_only || lit)
            {
                c += thresh(1.0 - n.dot(v), rim.threshold) * rim.color;
            }
            c
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn no_spec() -> ShadingParams {
        ShadingParams {
            specular_enabled: false,
            ..ShadingParams::default()
        }
    }

    /// A unit normal at angle `deg` from `+Z`, in the XZ plane.
    fn normal_at(deg: f32) -> Vec3 {
        let r = deg.to_radians();
        Vec3::new(r.sin(), 0.0, r.cos())
    }

    #[test]
    fn toon_two_tones_switch_at_t_h() {
        let p = ShadingParams {
            diffuse_threshold: 0.5,
            ..no_spec()
        };
        let base = Vec3::new(0.8, 0.4, 0.2);
        let lit = p.ambient_light * base + p.diffuse_light * base;
        let dark = p.ambient_light * base;
        // L·n = cos(angle); 0.5 at 60 degrees.
        for deg in [0.0, 30.0, 59.0] {
            let c = shade(&p, normal_at(deg), Vec3::Z, Vec3::Z, base);
            assert!((c - lit).abs().max_element() < 1e-6, "{deg}: {c}");
        }
        for deg in [61.0, 90.0, 150.0] {
            let c = shade(&p, normal_at(deg), Vec3::Z, Vec3::Z, base);
            assert!((c - dark).abs().max_element() < 1e-6, "{deg}: {c}");
        }
        // Eq. 2 is `>=`: exactly at the threshold it is lit.
        let c = shade(&p, Vec3::new(0.0, 0.0, 1.0), Vec3::Z, Vec3::Z, base);
        assert_eq!(c, lit);
        let q = ShadingParams {
            diffuse_threshold: 1.0,
            ..no_spec()
        };
        assert_eq!(shade(&q, Vec3::Z, Vec3::Z, Vec3::Z, base), dark);
    }

    #[test]
    fn flat_at_both_ends() {
        let base = Vec3::splat(0.5);
        for t in [-1.0, 1.0] {
            let p = ShadingParams {
                diffuse_threshold: t,
                ..no_spec()
            };
            let first = shade(&p, normal_at(0.0), Vec3::Z, Vec3::Z, base);
            for deg in (0..=180).step_by(5) {
                let c = shade(&p, normal_at(deg as f32), Vec3::Z, Vec3::Z, base);
                assert_eq!(c, first, "t_h {t} at {deg} deg");
            }
        }
    }

    #[test]
    fn phong_baseline_matches_eq1_and_eq4() {
        let p = ShadingParams {
            shading: ShadingModel::Phong,
            shininess: 8.0,
            ..ShadingParams::default()
        };
        let base = Vec3::splat(0.5);
        let l = Vec3::Z;
        let v = Vec3::Z;
        for deg in [0.0f32, 20.0, 45.0, 80.0] {
            let n = normal_at(deg);
            let ln = deg.to_radians().cos();
            // Head-on: R·v = 2 cos² - 1 = cos(2 angle).
            let rv = (2.0 * deg.to_radians()).cos().max(0.0);
            let want = 0.3 * 0.5 + ln * 0.7 * 0.5 + rv.powf(8.0);
            let c = shade(&p, n, l, v, base);
            assert!((c.x - want).abs() < 1e-5, "{deg}: {} vs {want}", c.x);
        }
        // Behind the light: ambient only, no highlight even though R·v could be positive.
        let c = shade(&p, Vec3::NEG_Z, l, v, base);
        assert!((c - Vec3::splat(0.15)).abs().max_element() < 1e-6);
    }

    #[test]
    fn phong_highlight_is_where_rv_passes_t_s() {
        let p = ShadingParams {
            specular_threshold: 0.5,
            diffuse_threshold: -1.0,
            ..ShadingParams::default()
        };
        let base = Vec3::ZERO;
        // Head-on: R·v = cos(2a) >= 0.5 <=> a <= 30 degrees.
        assert_eq!(
            shade(&p, normal_at(29.0), Vec3::Z, Vec3::Z, base),
            Vec3::ONE
        );
        assert_eq!(
            shade(&p, normal_at(31.0), Vec3::Z, Vec3::Z, base),
            Vec3::ZERO
        );
    }

    #[test]
    fn blinn_and_paper_terms() {
        let l = Vec3::new(1.0, 0.0, 1.0).normalize();
        let v = Vec3::Z;
        let h = (l + v).normalize();
        assert!((specular_dot(SpecularModel::Blinn, h, l, v) - 1.0).abs() < 1e-6);
        // The paper's term does not depend on the normal.
        for deg in [0.0, 45.0, 120.0] {
            let d = specular_dot(SpecularModel::Paper, normal_at(deg), l, v);
            assert!((d - l.dot(v)).abs() < 1e-6);
        }
        // ...so its highlight is all-or-nothing, even where L·n <= 0.
        let p = ShadingParams {
            specular: SpecularModel::Paper,
            specular_threshold: 0.5,
            ..ShadingParams::default()
        };
        let a = shade(&p, normal_at(0.0), l, v, Vec3::ZERO);
        let b = shade(&p, normal_at(170.0), l, v, Vec3::ZERO);
        assert_eq!(a, Vec3::ONE);
        assert_eq!(b, Vec3::ONE);
    }

    #[test]
    fn bands_pick_the_highest_passed_threshold() {
        let p = ShadingParams {
            bands: vec![
                Band {
                    threshold: 0.0,
                    color: Vec3::splat(0.5),
                },
                Band {
                    threshold: 0.8,
                    color: Vec3::ONE,
                },
            ],
            ambient_light: Vec3::ZERO,
            diffuse_light: Vec3::ONE,
            ..no_spec()
        };
        let base = Vec3::ONE;
        assert_eq!(
            shade(&p, normal_at(100.0), Vec3::Z, Vec3::Z, base),
            Vec3::ZERO
        );
        assert_eq!(
            shade(&p, normal_at(60.0), Vec3::Z, Vec3::Z, base),
            Vec3::splat(0.5)
        );
        assert_eq!(
            shade(&p, normal_at(10.0), Vec3::Z, Vec3::Z, base),
            Vec3::ONE
        );
        // An empty ramp is the paper's single band at t_h.
        let q = no_spec();
        assert_eq!(q.effective_bands().len(), 1);
        assert_eq!(q.effective_bands()[0].threshold, q.diffuse_threshold);
    }

    #[test]
    fn rim_and_overrides() {
        let p = ShadingParams {
            rim: Some(Rim {
                color: Vec3::new(0.0, 0.0, 1.0),
                threshold: 0.5,
                lit_only: true,
            }),
            ambient_material: Some(Vec3::new(1.0, 0.0, 0.0)),
            diffuse_material: Some(Vec3::ZERO),
            ..no_spec()
        };
        // 1 - n·v = 1 - cos(70°) = 0.66 >= 0.5 but unlit (cos 70 < t_h): no rim with lit_only.
        let c = shade(&p, normal_at(70.0), Vec3::Z, Vec3::Z, Vec3::ONE);
        assert_eq!(c, Vec3::new(0.3, 0.0, 0.0));
        let l = normal_at(70.0);
        let c = shade(&p, normal_at(70.0), l, Vec3::Z, Vec3::ONE);
        assert_eq!(c, Vec3::new(0.3, 0.0, 1.0));
        // Rim off in the centre.
        let c = shade(&p, Vec3::Z, Vec3::Z, Vec3::Z, Vec3::ONE);
        assert_eq!(c, Vec3::new(0.3, 0.0, 0.0));
    }

    #[test]
    fn light_directions_of_any_finite_scale_keep_their_direction() {
        let want = Vec3::ONE.normalize();
        for k in [1e-30f32, 1e-20, 1.0, 1e20, 3e38] {
            let p = ShadingParams {
                light: Vec3::splat(k),
                ..ShadingParams::default()
            };
            p.validate().unwrap_or_else(|e| panic!("{k}: {e}"));
            assert!(
                p.light_dir().distance(want) < 1e-6,
                "{k}: {}",
                p.light_dir()
            );
        }
        assert_eq!(unit_direction(Vec3::ZERO), None);
        assert_eq!(unit_direction(Vec3::new(f32::INFINITY, 0.0, 0.0)), None);
        assert_eq!(unit_direction(Vec3::new(0.0, 1e-45, 0.0)), Some(Vec3::Y));
    }

    #[test]
    fn validate_refuses_bad_values() {
        assert!(ShadingParams::default().validate().is_ok());
        assert!(paper_preset().validate().is_ok());
        let bad = [
            ShadingParams {
                diffuse_threshold: 1.5,
                ..Default::default()
            },
            ShadingParams {
                diffuse_threshold: -1.01,
                ..Default::default()
            },
            ShadingParams {
                specular_threshold: 1.0,
                ..Default::default()
            },
            ShadingParams {
                diffuse_threshold: f32::NAN,
                ..Default::default()
            },
            ShadingParams {
                ambient_light: Vec3::new(f32::NAN, 0.0, 0.0),
                ..Default::default()
            },
            ShadingParams {
                shininess: 0.0,
                ..Default::default()
            },
            ShadingParams {
                light: Vec3::ZERO,
                ..Default::default()
            },
            ShadingParams {
                bands: vec![
                    Band {
                        threshold: 0.5,
                        color: Vec3::ONE,
                    },
                    Band {
                        threshold: 0.5,
                        color: Vec3::ONE,
                    },
                ],
                ..Default::default()
            },
            ShadingParams {
                rim: Some(Rim {
                    threshold: 1.0,
                    ..Rim::default()
                }),
                ..Default::default()
            },
        ];
        for p in bad {
            assert!(p.validate().is_err(), "accepted {p:?}");
        }
        let err = ShadingParams {
            diffuse_threshold: 2.0,
            ..Default::default()
        }
        .validate()
        .unwrap_err();
        assert_eq!(err.field, "diffuse_threshold (t_h)");
        assert_eq!(err.value, "2");
        assert!(err.to_string().contains("[-1, 1]"), "{err}");
        // t_h = 1 is allowed: the paper's flat colour.
        assert!(
            ShadingParams {
                diffuse_threshold: 1.0,
                ..Default::default()
            }
            .validate()
            .is_ok()
        );
    }

    #[test]
    #[cfg(feature = "style")]
    fn toml_round_trip_and_unknown_fields() {
        let text = r#"
            shading = "toon"
            diffuse_threshold = 0.25
            specular = "blinn"
            aa = "none"
            light = [0.0, 0.0, 1.0]
            light_space = "world"
            [[bands]]
            threshold = 0.1
            color = [0.5, 0.5, 0.5]
        "#;
        let p: ShadingParams = toml::from_str(text).unwrap();
        assert_eq!(p.diffuse_threshold, 0.25);
        assert_eq!(p.specular, SpecularModel::Blinn);
        assert_eq!(p.aa, AaMode::None);
        assert_eq!(p.light_space, LightSpace::World);
        assert_eq!(p.bands.len(), 1);
        assert_eq!(p.shininess, 32.0);
        assert!(toml::from_str::<ShadingParams>("diffuse_treshold = 0.2").is_err());
        let back: ShadingParams = toml::from_str(&toml::to_string(&p).unwrap()).unwrap();
        assert_eq!(back, p);
    }
}
