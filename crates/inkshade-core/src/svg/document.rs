//! The SVG document model ([`SvgDocument`]) and its writer ([`write_svg`]): layers, paths,
//! number formatting, escaping and colours (see the [`svg`](super) docs for the output).

use std::fmt::{self, Write};

use base64::Engine;
use glam::{Vec2, Vec4};

use crate::color::linear_to_srgb;

/// Decimals written for coordinates and widths (1/100 px).
pub const DECIMALS: usize = 2;

/// A filled region: closed rings (the last point joins the first), filled with
/// `fill-rule="nonzero"`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SvgFill {
    /// Rings in pixels; rings with fewer than 3 finite points are skipped.
    pub rings: Vec<Vec<Vec2>>,
    /// Linear RGBA fill colour.
    pub color: Vec4,
    /// Optional `class` attribute (escaped).
    pub class: Option<String>,
}

/// The geometry of one stroke path.
#[derive(Clone, Debug, PartialEq)]
pub enum SvgShape {
    /// A variable-width stroke's filled outline rings
    /// ([`stroke_outline`](crate::stroke::stroke_outline)), `fill-rule="nonzero"`.
    Outline(Vec<Vec<Vec2>>),
    /// A constant-width centre line, stroked with round caps and joins.
    Line {
        /// Points in pixels.
        points: Vec<Vec2>,
        /// Whether the last point joins the first.
        closed: bool,
        /// Line width in pixels.
        width: f32,
    },
}

/// One stroke path.
#[derive(Clone, Debug, PartialEq)]
pub struct SvgStroke {
    /// Its geometry.
    pub shape: SvgShape,
    /// Linear RGBA colour.
    pub color: Vec4,
    /// Dash pattern `[on, off]` in pixels (`stroke-dasharray`; lines only), or none.
    pub dash: Option<[f32; 2]>,
    /// Optional `class` attribute (escaped).
    pub class: Option<String>,
}

/// A named group of strokes: one line set, written as an Inkscape layer
/// (`<g id=".." inkscape:label=".." inkscape:groupmode="layer">`) so that an illustrator can
/// select, hide and edit each set on its own.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SvgGroup {
    /// The `id` attribute: made XML-safe by [`svg_id`] when written.
    pub id: String,
    /// The `inkscape:label` (escaped).
    pub label: String,
    /// Its strokes, drawn in order.
    pub strokes: Vec<SvgStroke>,
}

/// `name` as an XML id: letters, digits, `-`, `_` and `.` kept, anything else `_`, and a
/// leading `_` added when it would not start with a letter or `_`.
pub fn svg_id(name: &str) -> String {
    let mut id: String = name
        .chars()
        .take(64)
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect();
    if !id.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_') {
        id.insert(0, '_');
    }
    id
}

/// An SVG document (see the module docs for the layer order).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SvgDocument {
    /// Width in pixels (the viewBox is `0 0 width height`).
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Optional `<title>` (escaped).
    pub title: Option<String>,
    /// Optional background colour (linear RGBA) filling the whole canvas.
    pub background: Option<Vec4>,
    /// Optional PNG image embedded under the lines, stretched to the canvas.
    pub raster_png: Option<Vec<u8>>,
    /// Filled regions (toon bands), drawn first.
    pub fills: Vec<SvgFill>,
    /// Stroke paths, drawn in order after the fills.
    pub strokes: Vec<SvgStroke>,
    /// Line sets, each its own group inside the lines group, drawn in order after `strokes`.
    pub groups: Vec<SvgGroup>,
}

/// Writes `doc` as SVG text to `out`.
///
/// # Errors
/// Only those of `out` (never for a `String`).
pub fn write_svg(out: &mut impl Write, doc: &SvgDocument) -> fmt::Result {
    let (w, h) = (doc.width, doc.height);
    writeln!(
        out,
        r#"<?xml version="1.0" encoding="UTF-8" standalone="no"?>"#
    )?;
    let inkscape = if doc.groups.is_empty() {
        ""
    } else {
        r#" xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape""#
    };
    writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink"{inkscape} version="1.1" width="{w}" height="{h}" viewBox="0 0 {w} {h}">"#
    )?;
    if let Some(t) = &doc.title {
        writeln!(out, "<title>{}</title>", Escaped(t))?;
    }
    if let Some(bg) = doc.background {
        writeln!(
            out,
            r#"<rect x="0" y="0" width="{w}" height="{h}"{}/>"#,
            Paint("fill", bg)
        )?;
    }
    if let Some(png) = &doc.raster_png {
        let b64 = base64::engine::general_purpose::STANDARD.encode(png);
        writeln!(
            out,
            r#"<image x="0" y="0" width="{w}" height="{h}" preserveAspectRatio="none" href="data:image/png;base64,{b64}" xlink:href="data:image/png;base64,{b64}"/>"#
        )?;
    }
    if !doc.fills.is_empty() {
        writeln!(out, r#"<g id="bands" stroke="none">"#)?;
        for f in &doc.fills {
            let mut d = String::new();
            for r in &f.rings {
                ring_path(&mut d, r);
            }
            if d.is_empty() {
                continue;
            }
            writeln!(
                out,
                r#"<path{} d="{d}"{} fill-rule="nonzero"/>"#,
                Class(&f.class),
                Paint("fill", f.color)
            )?;
        }
        writeln!(out, "</g>")?;
    }
    if !doc.strokes.is_empty() || !doc.groups.is_empty() {
        writeln!(out, r#"<g id="lines">"#)?;
        write_strokes(out, &doc.strokes)?;
        let mut used: Vec<String> = Vec::new();
        for g in &doc.groups {
            // Ids stay unique when two names make the same id.
            let base = svg_id(&g.id);
            let mut id = base.clone();
            let mut n = 2;
            while used.contains(&id) {
                id = format!("{base}-{n}");
                n += 1;
            }
            writeln!(
                out,
                r#"<g id="{}" inkscape:label="{}" inkscape:groupmode="layer">"#,
                Escaped(&id),
                Escaped(&g.label)
            )?;
            used.push(id);
            write_strokes(out, &g.strokes)?;
            writeln!(out, "</g>")?;
        }
        writeln!(out, "</g>")?;
    }
    writeln!(out, "</svg>")
}

/// Writes the paths of `strokes`.
fn write_strokes(out: &mut impl Write, strokes: &[SvgStroke]) -> fmt::Result {
    {
        for s in strokes {
            let mut d = String::new();
            match &s.shape {
                SvgShape::Outline(rings) => {
                    for r in rings {
                        ring_path(&mut d, r);
                    }
                    if d.is_empty() {
                        continue;
                    }
                    writeln!(
                        out,
                        r#"<path{} d="{d}"{} fill-rule="nonzero" stroke="none"/>"#,
                        Class(&s.class),
                        Paint("fill", s.color)
                    )?;
                }
                SvgShape::Line {
                    points,
                    closed,
                    width,
                } => {
                    line_path(&mut d, points, *closed);
                    if d.is_empty() {
                        continue;
                    }
                    let width = if width.is_finite() {
                        width.max(0.0)
                    } else {
                        1.0
                    };
                    write!(
                        out,
                        r#"<path{} d="{d}" fill="none"{} stroke-width="{}" stroke-linecap="round" stroke-linejoin="round""#,
                        Class(&s.class),
                        Paint("stroke", s.color),
                        Num(width)
                    )?;
                    if let Some([on, off]) = s.dash
                        && on.is_finite()
                        && off.is_finite()
                        && on > 0.0
                        && off >= 0.0
                    {
                        write!(out, r#" stroke-dasharray="{} {}""#, Num(on), Num(off))?;
                    }
                    writeln!(out, "/>")?;
                }
            }
        }
    }
    Ok(())
}

/// Appends `M x y L x y ... Z` for a closed ring (skipped when under 3 finite points).
fn ring_path(d: &mut String, ring: &[Vec2]) {
    if ring.iter().filter(|p| p.is_finite()).count() < 3 {
        return;
    }
    line_path(d, ring, true);
}

/// Appends `M x y L x y ...` (and `Z` when closed) for the finite points (nothing when none).
fn line_path(d: &mut String, points: &[Vec2], closed: bool) {
    let mut count = 0;
    for p in points.iter().filter(|p| p.is_finite()) {
        let cmd = match count {
            0 if d.is_empty() => "M",
            0 => " M",
            1 => " L",
            _ => " ",
        };
        // `write!` to a String cannot fail.
        let _ = write!(d, "{cmd}{} {}", Num(p.x), Num(p.y));
        count += 1;
    }
    if count == 1 {
        // A lone point: a zero-length segment so round caps draw a dot.
        if let Some(p) = points.iter().find(|p| p.is_finite()) {
            let _ = write!(d, " L{} {}", Num(p.x), Num(p.y));
        }
    } else if closed && count > 2 {
        d.push_str(" Z");
    }
}

/// A number with at most [`DECIMALS`] decimals, trailing zeros trimmed, `0` for `-0` and for
/// non-finite values (which writers filter out before).
struct Num(f32);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const SCALE: f64 = 100.0; // 10^DECIMALS
        let v = if self.0.is_finite() {
            f64::from(self.0)
        } else {
            0.0
        };
        if v.abs() >= 1e15 {
            // Beyond any canvas; no decimals (and i64 fixed point could overflow).
            return write!(f, "{v:.0}");
        }
        // Fixed point, without allocating.
        let n = (v * SCALE).round() as i64;
        if n == 0 {
            return f.write_str("0");
        }
        let a = n.unsigned_abs();
        let (ip, fp) = (a / 100, a % 100);
        if n < 0 {
            f.write_str("-")?;
        }
        write!(f, "{ip}")?;
        match fp {
            0 => Ok(()),
            fp if fp % 10 == 0 => write!(f, ".{}", fp / 10),
            fp => write!(f, ".{fp:02}"),
        }
    }
}

/// XML-escaped text.
struct Escaped<'a>(&'a str);

impl fmt::Display for Escaped<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for c in self.0.chars() {
            match c {
                '&' => f.write_str("&amp;")?,
                '<' => f.write_str("&lt;")?,
                '>' => f.write_str("&gt;")?,
                '"' => f.write_str("&quot;")?,
                '\'' => f.write_str("&apos;")?,
                // Characters XML 1.0 forbids are dropped.
                c if (c as u32) < 0x20 && !matches!(c, '\t' | '\n' | '\r') => {}
                c => f.write_char(c)?,
            }
        }
        Ok(())
    }
}

/// ` class="..."` or nothing.
struct Class<'a>(&'a Option<String>);

impl fmt::Display for Class<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(c) => write!(f, r#" class="{}""#, Escaped(c)),
            None => Ok(()),
        }
    }
}

/// ` fill="#rrggbb"` (or `stroke`), plus ` fill-opacity="a"` when alpha < 1.
struct Paint(&'static str, Vec4);

impl fmt::Display for Paint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = self.1;
        let byte = |x: f32| -> u8 {
            let x = if x.is_finite() {
                x.clamp(0.0, 1.0)
            } else {
                0.0
            };
            (linear_to_srgb(x) * 255.0).round().clamp(0.0, 255.0) as u8
        };
        write!(
            f,
            r##" {}="#{:02x}{:02x}{:02x}""##,
            self.0,
            byte(c.x),
            byte(c.y),
            byte(c.z)
        )?;
        let a = if c.w.is_finite() {
            c.w.clamp(0.0, 1.0)
        } else {
            1.0
        };
        if a < 1.0 {
            write!(f, r#" {}-opacity="{}""#, self.0, Num(a))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers() {
        assert_eq!(Num(1.0).to_string(), "1");
        assert_eq!(Num(1.256).to_string(), "1.26");
        assert_eq!(Num(-0.001).to_string(), "0");
        assert_eq!(Num(f32::NAN).to_string(), "0");
        assert_eq!(Num(12.5).to_string(), "12.5");
        assert_eq!(Num(-3.04).to_string(), "-3.04");
        assert_eq!(Num(0.999).to_string(), "1");
        assert_eq!(Num(f32::MAX).to_string().len(), 39);
    }

    #[test]
    fn escaping_and_paths() {
        assert_eq!(
            Escaped("a<b&\"c'\u{1}").to_string(),
            "a&lt;b&amp;&quot;c&apos;"
        );
        let mut d = String::new();
        line_path(
            &mut d,
            &[Vec2::ZERO, Vec2::new(f32::NAN, 1.0), Vec2::X, Vec2::ONE],
            true,
        );
        assert_eq!(d, "M0 0 L1 0 1 1 Z");
    }
}
