//! Line sets: selections of lines, each drawn with its own style (after Blender Freestyle's
//! line sets).
//!
//! A style file holds any number of `[[lines.set]]` tables:
//!
//! ```toml
//! [[lines.set]]
//! name = "outline"
//! types = ["silhouette", "boundary"]   # LineKinds::NAMES, or "all"
//! visibility = "visible"               # "visible" | "hidden" | "all"
//! materials = ["metal*"]               # name globs (`*`, `?`); empty: every material
//! color = [0.0, 0.0, 0.0, 1.0]         # linear RGBA
//! width = [1.5, 4.0]                   # [min, max], or one number for a constant width
//! width_from = "darkness"              # "darkness" | "constant" | "depth"
//! taper = 6.0                          # pixels
//! dash = [4.0, 3.0]                    # [on, off] pixels; omit for solid lines
//! opacity = 1.0
//! order = 0                            # lower orders draw first (under the others)
//! ```
//!
//! # Selection
//!
//! An edge is in a set when one of its types is in `types`, when (with `materials` given) one
//! of its faces has a material whose name matches one of the globs, and when (with `objects`
//! given) one of the mesh's object names matches one of the globs. The meshes keep object
//! names but not which faces belong to which object, so `objects` selects or drops a whole
//! model. `visibility` keeps the visible pieces, the hidden ones (behind the surface), or both.
//! A line that several sets select is drawn by each of them, in `order` (ties in file order).
//!
//! # Widths
//!
//! Widths, tapers, dashes and the minimum stroke length are in pixels at a reference image
//! height of 1024 ([`WidthUnits::Reference`], the default): a 3072-pixel-high image draws them
//! three times as wide, so an image looks the same at every size. `units = "px"` in `[lines]`
//! keeps them in absolute pixels. ([`crate::style::LineStyle::width_scale`].)
//!
//! # Errors
//!
//! Every field is checked while it is read, so a bad value is refused with the line it is on,
//! the key and the values it may take; unknown keys are refused the same way.

use glam::Vec4;
#[cfg(feature = "style")]
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::lines::LineKinds;
use crate::params::ParamError;

/// Which pieces of a set's lines are drawn.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "style", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "style", serde(rename_all = "snake_case"))]
pub enum SetVisibility {
    /// The pieces in front of the surface. Default.
    #[default]
    Visible,
    /// The pieces behind the surface (hidden lines).
    Hidden,
    /// Both.
    All,
}

impl SetVisibility {
    /// The names a style file uses, in declaration order.
    pub const NAMES: [&'static str; 3] = ["visible", "hidden", "all"];

    /// The style file's name of this value.
    pub fn name(self) -> &'static str {
        match self {
            SetVisibility::Visible => "visible",
            SetVisibility::Hidden => "hidden",
            SetVisibility::All => "all",
        }
    }

    /// Whether a piece with quantitative invisibility `qi` (0: visible) is drawn.
    pub fn keeps(self, qi: u32) -> bool {
        match self {
            SetVisibility::Visible => qi == 0,
            SetVisibility::Hidden => qi > 0,
            SetVisibility::All => true,
        }
    }
}

/// What a set's stroke width follows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "style", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "style", serde(rename_all = "snake_case"))]
pub enum WidthFrom {
    /// The darkness of the shading under the line (`[lines] darkness`): thick where dark.
    /// Default.
    #[default]
    Darkness,
    /// Every point at the maximum width.
    Constant,
    /// Distance from the eye: the maximum width at the front of the model's bounding sphere,
    /// the minimum at its back.
    Depth,
}

impl WidthFrom {
    /// The names a style file uses.
    pub const NAMES: [&'static str; 3] = ["darkness", "constant", "depth"];

    /// The style file's name of this value.
    pub fn name(self) -> &'static str {
        match self {
            WidthFrom::Darkness => "darkness",
            WidthFrom::Constant => "constant",
            WidthFrom::Depth => "depth",
        }
    }
}

/// What the widths of a style are measured in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "style", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "style", serde(rename_all = "snake_case"))]
pub enum WidthUnits {
    /// Pixels at an image height of [`REFERENCE_HEIGHT`]; scaled with the image height.
    /// Default.
    #[default]
    Reference,
    /// Absolute pixels, whatever the image size.
    Px,
}

/// The image height at which [`WidthUnits::Reference`] widths are pixels.
pub const REFERENCE_HEIGHT: f32 = 1024.0;

/// The widest stroke accepted, in (reference) pixels.
pub const MAX_WIDTH: f32 = 256.0;

/// A set's stroke width: one constant, or a range that `width_from` picks from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SetWidth {
    /// The same width everywhere (`width = 2.0`).
    Constant(f32),
    /// From `min` to `max` (`width = [1.0, 3.0]`).
    Range {
        /// Width at darkness 0 (or the back, for `depth`).
        min: f32,
        /// Width at darkness 1 (or the front).
        max: f32,
    },
}

impl SetWidth {
    /// `(min, max)`; a constant is both.
    pub fn min_max(self) -> (f32, f32) {
        match self {
            SetWidth::Constant(w) => (w, w),
            SetWidth::Range { min, max } => (min, max),
        }
    }

    /// Checks the width(s): finite, `0 < min <= max <= MAX_WIDTH`.
    ///
    /// # Errors
    /// The rule that failed, as the end of a sentence.
    pub fn check(self) -> Result<(), String> {
        let (min, max) = self.min_max();
        let ok = |w: f32| w.is_finite() && w > 0.0 && w <= MAX_WIDTH;
        if !ok(min) || !ok(max) {
            return Err(format!(
                "it must be a width in pixels in (0, {MAX_WIDTH}], or [min, max] with both in \
                 that range"
            ));
        }
        if min > max {
            return Err(format!(
                "the first width (min, {min}) must not exceed the second (max, {max})"
            ));
        }
        Ok(())
    }
}

impl std::fmt::Display for SetWidth {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SetWidth::Constant(w) => write!(f, "{w}"),
            SetWidth::Range { min, max } => write!(f, "[{min}, {max}]"),
        }
    }
}

/// One line set: a selection and a style.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "style", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "style", serde(default, deny_unknown_fields))]
#[non_exhaustive]
pub struct LineSet {
    /// The set's name: its SVG group's `id` and `inkscape:label`, and how messages name it.
    /// Empty: `set N` (N counted from 1 in file order). Default: empty.
    #[cfg_attr(feature = "style", serde(skip_serializing_if = "String::is_empty"))]
    pub name: String,
    /// The line types it selects. Default: silhouettes and boundaries.
    #[cfg_attr(feature = "style", serde(with = "kind_names"))]
    pub types: LineKinds,
    /// Which pieces it draws. Default: [`SetVisibility::Visible`].
    pub visibility: SetVisibility,
    /// Object name globs (`*`, `?`); empty selects every object. Default: empty.
    #[cfg_attr(feature = "style", serde(skip_serializing_if = "Vec::is_empty"))]
    pub objects: Vec<String>,
    /// Material name globs (`*`, `?`); empty selects every material. Default: empty.
    #[cfg_attr(feature = "style", serde(skip_serializing_if = "Vec::is_empty"))]
    pub materials: Vec<String>,
    /// Linear RGBA colour. Default: opaque black.
    #[cfg_attr(feature = "style", serde(deserialize_with = "de_color"))]
    pub color: Vec4,
    /// Stroke width in (reference) pixels. Default: `[1.5, 4.0]`.
    pub width: SetWidth,
    /// What the width follows. Default: [`WidthFrom::Darkness`].
    pub width_from: WidthFrom,
    /// Length in (reference) pixels over which open stroke ends taper (`>= 0`; dashed sets are
    /// not tapered). Default: 6.
    #[cfg_attr(feature = "style", serde(deserialize_with = "de_taper"))]
    pub taper: f32,
    /// Dash pattern `[on, off]` in (reference) pixels; `None` draws solid lines. Default:
    /// `None`.
    #[cfg_attr(
        feature = "style",
        serde(skip_serializing_if = "Option::is_none", deserialize_with = "de_dash")
    )]
    pub dash: Option<[f32; 2]>,
    /// Opacity in `[0, 1]`, multiplied into the colour's alpha. Default: 1.
    #[cfg_attr(feature = "style", serde(deserialize_with = "de_opacity"))]
    pub opacity: f32,
    /// Drawing order: lower first, so higher orders draw over them (ties in file order).
    /// Default: 0.
    pub order: i32,
}

impl Default for LineSet {
    fn default() -> Self {
        Self {
            name: String::new(),
            types: LineKinds::SILHOUETTE | LineKinds::BOUNDARY,
            visibility: SetVisibility::Visible,
            objects: Vec::new(),
            materials: Vec::new(),
            color: Vec4::new(0.0, 0.0, 0.0, 1.0),
            width: SetWidth::Range { min: 1.5, max: 4.0 },
            width_from: WidthFrom::Darkness,
            taper: 6.0,
            dash: None,
            opacity: 1.0,
            order: 0,
        }
    }
}

/// The largest dash or gap, in (reference) pixels.
const MAX_DASH: f32 = 4096.0;

fn check_taper(t: f32) -> Result<(), String> {
    if t.is_finite() && (0.0..=MAX_DASH).contains(&t) {
        Ok(())
    } else {
        Err(format!("it must be a length in pixels in [0, {MAX_DASH}]"))
    }
}

fn check_dash([on, off]: [f32; 2]) -> Result<(), String> {
    let ok = |x: f32| x.is_finite() && x <= MAX_DASH;
    if ok(on) && ok(off) && on > 0.0 && off > 0.0 {
        Ok(())
    } else {
        Err(format!(
            "it must be [on, off] in pixels, both in (0, {MAX_DASH}], e.g. [4, 3] (leave it out \
             for solid lines)"
        ))
    }
}

fn check_opacity(o: f32) -> Result<(), String> {
    if (0.0..=1.0).contains(&o) {
        Ok(())
    } else {
        Err("it must be a number in [0, 1]".to_owned())
    }
}

fn check_color(c: Vec4) -> Result<(), String> {
    if c.is_finite() && c.min_element() >= 0.0 && c.w <= 1.0 {
        Ok(())
    } else {
        Err(
            "it must be linear RGBA [r, g, b, a], components finite and >= 0, alpha at most 1"
                .to_owned(),
        )
    }
}

impl LineSet {
    /// The name messages and SVG groups use: [`LineSet::name`], or `set N` for the set at
    /// `index` (from 0) when it has none.
    pub fn display_name(&self, index: usize) -> String {
        if self.name.trim().is_empty() {
            format!("set {}", index + 1)
        } else {
            self.name.clone()
        }
    }

    /// The colour with [`LineSet::opacity`] applied.
    pub fn effective_color(&self) -> Vec4 {
        let mut c = self.color;
        c.w *= self.opacity.clamp(0.0, 1.0);
        c
    }

    /// Checks every value (the parser does the same checks with the line of each).
    ///
    /// # Errors
    /// A [`ParamError`] naming the first bad field.
    pub fn validate(&self) -> Result<(), ParamError> {
        if self.types.is_empty() {
            return Err(ParamError::new(
                "types",
                "[]",
                format!(
                    "it must name at least one line type: {} (or \"all\")",
                    LineKinds::valid_names()
                ),
            ));
        }
        let checks: [(&str, String, Result<(), String>); 5] = [
            ("width", self.width.to_string(), self.width.check()),
            ("taper", self.taper.to_string(), check_taper(self.taper)),
            (
                "dash",
                format!("{:?}", self.dash),
                self.dash.map_or(Ok(()), check_dash),
            ),
            (
                "opacity",
                self.opacity.to_string(),
                check_opacity(self.opacity),
            ),
            ("color", format!("{}", self.color), check_color(self.color)),
        ];
        for (field, value, result) in checks {
            if let Err(rule) = result {
                return Err(ParamError::new(field, value, rule));
            }
        }
        for (field, globs) in [("objects", &self.objects), ("materials", &self.materials)] {
            if let Some(g) = globs.iter().find(|g| g.len() > 256) {
                return Err(ParamError::new(
                    field,
                    format!("a pattern of {} bytes", g.len()),
                    "each name pattern must be at most 256 bytes",
                ));
            }
        }
        Ok(())
    }

    /// Whether the name `name` matches one of `globs` (an empty list matches every name).
    pub fn matches_any(globs: &[String], name: &str) -> bool {
        globs.is_empty() || globs.iter().any(|g| glob_match(g, name))
    }
}

/// Whether `name` matches the glob `pattern`: `*` matches any run of characters (also none),
/// `?` exactly one, anything else itself (case-sensitive).
///
/// Linear-time greedy matching with one backtrack point (the last `*`), so no pattern can take
/// exponential time.
pub fn glob_match(pattern: &str, name: &str) -> bool {
    let p: Vec<char> = pattern.chars().collect();
    let n: Vec<char> = name.chars().collect();
    let (mut i, mut j) = (0, 0);
    let mut star: Option<(usize, usize)> = None;
    while j < n.len() {
        if i < p.len() && (p[i] == '?' || (p[i] != '*' && p[i] == n[j])) {
            i += 1;
            j += 1;
        } else if i < p.len() && p[i] == '*' {
            star = Some((i, j));
            i += 1;
        } else if let Some((si, sj)) = star {
            // Let the last `*` swallow one more character.
            i = si + 1;
            j = sj + 1;
            star = Some((si, sj + 1));
        } else {
            return false;
        }
    }
    p[i..].iter().all(|&c| c == '*')
}

#[cfg(feature = "style")]
fn invalid<E: serde::de::Error>(key: &str, value: impl std::fmt::Display, rule: &str) -> E {
    E::custom(format!("`{key}` = {value}: {rule}"))
}

#[cfg(feature = "style")]
fn de_taper<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    let t = f32::deserialize(d)?;
    check_taper(t).map_err(|r| invalid("taper", t, &r))?;
    Ok(t)
}

#[cfg(feature = "style")]
fn de_opacity<'de, D: Deserializer<'de>>(d: D) -> Result<f32, D::Error> {
    let o = f32::deserialize(d)?;
    check_opacity(o).map_err(|r| invalid("opacity", o, &r))?;
    Ok(o)
}

#[cfg(feature = "style")]
fn de_dash<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f32; 2]>, D::Error> {
    let v = <[f32; 2]>::deserialize(d)?;
    check_dash(v).map_err(|r| invalid("dash", format!("[{}, {}]", v[0], v[1]), &r))?;
    Ok(Some(v))
}

#[cfg(feature = "style")]
fn de_color<'de, D: Deserializer<'de>>(d: D) -> Result<Vec4, D::Error> {
    let c = Vec4::deserialize(d)?;
    check_color(c).map_err(|r| invalid("color", c, &r))?;
    Ok(c)
}

#[cfg(feature = "style")]
impl Serialize for SetWidth {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match *self {
            SetWidth::Constant(w) => s.serialize_f32(w),
            SetWidth::Range { min, max } => [min, max].serialize(s),
        }
    }
}

#[cfg(feature = "style")]
impl<'de> Deserialize<'de> for SetWidth {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        const EXPECTED: &str = "`width`: a width in pixels (one number, or [min, max])";
        fn checked<E: serde::de::Error>(w: SetWidth) -> Result<SetWidth, E> {
            w.check().map_err(|r| invalid("width", w, &r))?;
            Ok(w)
        }
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = SetWidth;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(EXPECTED)
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<SetWidth, E> {
                checked(SetWidth::Constant(v as f32))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<SetWidth, E> {
                checked(SetWidth::Constant(v as f32))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<SetWidth, E> {
                checked(SetWidth::Constant(v as f32))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut a: A,
            ) -> Result<SetWidth, A::Error> {
                use serde::de::Error;
                let min: f32 = a
                    .next_element()?
                    .ok_or_else(|| A::Error::custom(format!("{EXPECTED}; got []")))?;
                let w = match a.next_element::<f32>()? {
                    Some(max) => SetWidth::Range { min, max },
                    None => SetWidth::Constant(min),
                };
                if a.next_element::<f32>()?.is_some() {
                    return Err(A::Error::custom(format!(
                        "{EXPECTED}; got more than two numbers"
                    )));
                }
                checked(w)
            }
        }
        d.deserialize_any(V)
    }
}

/// Serde for a [`LineKinds`] as a list of type names ([`LineKinds::NAMES`], or `"all"`).
#[cfg(feature = "style")]
mod kind_names {
    use super::*;

    pub fn serialize<S: Serializer>(k: &LineKinds, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(k.names())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<LineKinds, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = LineKinds;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(
                    f,
                    "`types`: a list of line types, any of {} (or \"all\")",
                    LineKinds::valid_names()
                )
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<LineKinds, E> {
                name::<E>(v)
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut a: A,
            ) -> Result<LineKinds, A::Error> {
                let mut k = LineKinds::NONE;
                while let Some(n) = a.next_element::<String>()? {
                    k |= name::<A::Error>(&n)?;
                }
                if k.is_empty() {
                    return Err(serde::de::Error::custom(format!(
                        "`types` = []: it must name at least one line type: {} (or \"all\")",
                        LineKinds::valid_names()
                    )));
                }
                Ok(k)
            }
        }
        fn name<E: serde::de::Error>(n: &str) -> Result<LineKinds, E> {
            LineKinds::from_name(n).ok_or_else(|| {
                E::custom(format!(
                    "`types`: unknown line type `{}`; valid types: {} (or \"all\")",
                    crate::io::display_name(n),
                    LineKinds::valid_names()
                ))
            })
        }
        d.deserialize_any(V)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn globs() {
        assert!(glob_match("*", ""));
        assert!(glob_match("metal*", "metal_dark"));
        assert!(!glob_match("metal*", "dark_metal"));
        assert!(glob_match("*metal*", "dark_metal_2"));
        assert!(glob_match("a?c", "abc"));
        assert!(!glob_match("a?c", "ac"));
        assert!(glob_match("a*b*c", "aXXbYYc"));
        assert!(!glob_match("a*b*c", "aXXbYY"));
        assert!(glob_match("", ""));
        assert!(!glob_match("", "x"));
        assert!(glob_match("ü*", "über"));
        // A pathological pattern stays linear.
        let name = "a".repeat(5000);
        assert!(!glob_match(&format!("{}b", "*a".repeat(100)), &name));
    }

    #[test]
    fn defaults_validate_and_bad_values_name_the_field() {
        LineSet::default().validate().unwrap();
        let s = LineSet {
            width: SetWidth::Range { min: 3.0, max: 1.0 },
            ..LineSet::default()
        };
        assert_eq!(s.validate().unwrap_err().field, "width");
        let s = LineSet {
            types: LineKinds::NONE,
            ..LineSet::default()
        };
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("types") && e.contains("silhouette"), "{e}");
        let s = LineSet {
            dash: Some([0.0, 1.0]),
            ..LineSet::default()
        };
        assert_eq!(s.validate().unwrap_err().field, "dash");
    }

    #[test]
    fn visibility_keeps() {
        assert!(SetVisibility::Visible.keeps(0) && !SetVisibility::Visible.keeps(1));
        assert!(!SetVisibility::Hidden.keeps(0) && SetVisibility::Hidden.keeps(2));
        assert!(SetVisibility::All.keeps(0) && SetVisibility::All.keeps(3));
    }
}
