//! Parsers for the value syntaxes flags share: sizes, vectors and colours.

use glam::{Vec3, Vec4};
use inkshade_core::color::srgb_to_linear;

/// Parses `WxH` (e.g. `1024x768`), or one number `N` for a square `NxN`; each side 1..=16384.
pub fn size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = match s.split_once(['x', 'X']) {
        Some(wh) => wh,
        None if !s.trim().is_empty() && s.trim().bytes().all(|b| b.is_ascii_digit()) => (s, s),
        None => {
            return Err(format!(
                "`{s}` is not a size; write WIDTHxHEIGHT, e.g. 1024x768, or one number for a square"
            ));
        }
    };
    let side = |v: &str| -> Result<u32, String> {
        match v.trim().parse::<u32>() {
            Ok(n) if (1..=16384).contains(&n) => Ok(n),
            Ok(n) => Err(format!(
                "size side {n} is out of range; each side must be 1 to 16384 pixels"
            )),
            Err(_) => Err(format!(
                "`{v}` in size `{s}` is not a whole number of pixels"
            )),
        }
    };
    Ok((side(w)?, side(h)?))
}

fn floats(s: &str, what: &str) -> Result<Vec<f32>, String> {
    s.split(',')
        .map(|p| {
            let v: f32 = p
                .trim()
                .parse()
                .map_err(|_| format!("`{p}` in {what} `{s}` is not a number"))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(format!("{what} `{s}` must be finite numbers"))
            }
        })
        .collect()
}

/// Parses `X,Y,Z` into a finite vector.
pub fn vec3(s: &str) -> Result<Vec3, String> {
    match *floats(s, "vector")?.as_slice() {
        [x, y, z] => Ok(Vec3::new(x, y, z)),
        _ => Err(format!("`{s}` is not a vector; write X,Y,Z, e.g. 1,1,2")),
    }
}

/// Parses `X,Y` image fractions for `--pan`, each in `[-10, 10]`.
pub fn pan(s: &str) -> Result<glam::Vec2, String> {
    match *floats(s, "pan")?.as_slice() {
        [x, y] if x.abs() <= 10.0 && y.abs() <= 10.0 => Ok(glam::Vec2::new(x, y)),
        [_, _] => Err(format!(
            "pan `{s}` is out of range; each fraction must be in [-10, 10] (1 is a whole image)"
        )),
        _ => Err(format!(
            "`{s}` is not a pan; write X,Y in image fractions, e.g. 0.1,0"
        )),
    }
}

/// Parses `X,Y,Z` into a non-zero direction, kept as written. Whether it is zero is decided
/// in `f64` ([`inkshade_core::illum::unit_direction`]), so `1e20,1e20,1e20` and
/// `1e-25,1e-25,1e-25` are the direction `1,1,1`.
pub fn direction(s: &str) -> Result<Vec3, String> {
    let v = vec3(s)?;
    match inkshade_core::illum::unit_direction(v) {
        Some(_) => Ok(v),
        None => Err(format!(
            "direction `{s}` is zero; give a direction such as 0,0,1"
        )),
    }
}

/// Parses a colour: `R,G,B[,A]` as linear values in [0, 1] (alpha 1 if absent), or `#RRGGBB[AA]`
/// as sRGB hex (converted to linear).
pub fn color(s: &str) -> Result<Vec4, String> {
    if let Some(hex) = s.strip_prefix('#') {
        let byte = |i: usize| -> Result<f32, String> {
            hex.get(i..i + 2)
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .map(|b| b as f32 / 255.0)
                .ok_or_else(|| format!("`{s}` is not a hex colour; write #RRGGBB or #RRGGBBAA"))
        };
        if hex.len() != 6 && hex.len() != 8 {
            return Err(format!(
                "`{s}` is not a hex colour; write #RRGGBB or #RRGGBBAA"
            ));
        }
        let a = if hex.len() == 8 { byte(6)? } else { 1.0 };
        return Ok(Vec4::new(
            srgb_to_linear(byte(0)?),
            srgb_to_linear(byte(2)?),
            srgb_to_linear(byte(4)?),
            a,
        ));
    }
    let v = floats(s, "colour")?;
    let c = match *v.as_slice() {
        [r, g, b] => Vec4::new(r, g, b, 1.0),
        [r, g, b, a] => Vec4::new(r, g, b, a),
        _ => {
            return Err(format!(
                "`{s}` is not a colour; write R,G,B or R,G,B,A (linear, 0 to 1) or #RRGGBB"
            ));
        }
    };
    if c.min_element() < 0.0 || c.w > 1.0 {
        return Err(format!(
            "colour `{s}` has a component out of range; components are >= 0, alpha at most 1"
        ));
    }
    Ok(c)
}

/// Parses a background: a colour, or `transparent`.
pub fn background(s: &str) -> Result<Vec4, String> {
    if s.eq_ignore_ascii_case("transparent") || s.eq_ignore_ascii_case("none") {
        return Ok(Vec4::ZERO);
    }
    color(s)
}

/// Parses a threshold in `[-1, 1]` (`allow_one`) or `[-1, 1)`.
pub fn threshold(s: &str, allow_one: bool) -> Result<f32, String> {
    let v: f32 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number"))?;
    let ok = v >= -1.0 && (v < 1.0 || (allow_one && v == 1.0));
    if !ok {
        let range = if allow_one { "[-1, 1]" } else { "[-1, 1)" };
        return Err(format!(
            "{v} is outside {range} (thresholds compare with a dot product)"
        ));
    }
    Ok(v)
}

/// Parses `MIN[,MAX]` line widths in pixels.
pub fn widths(s: &str) -> Result<(f32, Option<f32>), String> {
    let v = floats(s, "line width")?;
    let check = |w: f32| {
        if w > 0.0 && w <= 256.0 {
            Ok(w)
        } else {
            Err(format!("line width {w} must be in (0, 256] pixels"))
        }
    };
    match *v.as_slice() {
        [a] => Ok((check(a)?, None)),
        [a, b] if b >= a => Ok((check(a)?, Some(check(b)?))),
        [a, b] => Err(format!(
            "line width MAX {b} is below MIN {a}; write MIN,MAX"
        )),
        _ => Err(format!(
            "`{s}` is not a width; write MIN or MIN,MAX, e.g. 1.5,4"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes() {
        assert_eq!(size("1024x768"), Ok((1024, 768)));
        assert!(size("0x10").is_err());
        assert_eq!(size("512"), Ok((512, 512)));
        assert!(size("0").is_err());
        assert!(size("ten").is_err());
        assert!(size("").is_err());
        assert!(size("20000x10").is_err());
    }

    #[test]
    fn colours() {
        assert_eq!(color("1,0,0"), Ok(Vec4::new(1.0, 0.0, 0.0, 1.0)));
        let c = color("#ff8000").unwrap();
        assert!((c.x - 1.0).abs() < 1e-6 && (c.y - 0.2158).abs() < 1e-3 && c.z == 0.0);
        assert!(color("#ff80").is_err());
        assert!(color("1,2").is_err());
        assert!(color("nan,0,0").is_err());
        assert_eq!(background("transparent"), Ok(Vec4::ZERO));
    }

    #[test]
    fn thresholds_and_vectors() {
        assert!(threshold("1", false).is_err());
        assert_eq!(threshold("1", true), Ok(1.0));
        assert!(threshold("NaN", true).is_err());
        assert!(threshold("-1.01", true).is_err());
        assert!(direction("0,0,0").is_err());
        assert!(direction("1e20,1e20,1e20").is_ok());
        assert!(direction("1e-25,0,0").is_ok());
        assert_eq!(vec3("1, 2,3"), Ok(Vec3::new(1.0, 2.0, 3.0)));
        assert_eq!(widths("1.5,4"), Ok((1.5, Some(4.0))));
        assert!(widths("4,1").is_err());
    }
}
