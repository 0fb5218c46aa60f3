//! The sRGB transfer functions (IEC 61966-2-1), the one definition the whole workspace uses:
//! the loaders decode vertex colours with it, the CLI its `#RRGGBB` arguments, the SVG writer
//! encodes its colours with it, and the GPU crate re-exports it as
//! `inkshade_gpu::{linear_to_srgb, srgb_to_linear}` (what the hardware applies to sRGB
//! textures). WGSL twins of the formula (the viewer's `linear_from_srgb`) are checked against
//! these constants by `tests/color_wgsl.rs`.
//!
//! Decoding: `x / 12.92` for `x <= 0.04045`, else `((x + 0.055) / 1.055)^2.4`. Encoding:
//! `12.92 x` for `x <= 0.0031308`, else `1.055 x^(1/2.4) - 0.055`.

/// Slope of the linear segment near black, in both directions.
pub const SRGB_LINEAR_SLOPE: f32 = 12.92;
/// Encoded values at or below this are on the linear segment when decoding.
pub const SRGB_DECODE_THRESHOLD: f32 = 0.040_45;
/// Linear values at or below this are on the linear segment when encoding.
pub const SRGB_ENCODE_THRESHOLD: f32 = 0.003_130_8;
/// Offset `a` of the power segment, `(x + a) / (1 + a)`.
pub const SRGB_OFFSET: f32 = 0.055;
/// Scale `1 + a` of the power segment.
pub const SRGB_SCALE: f32 = 1.055;
/// Exponent of the power segment.
pub const SRGB_GAMMA: f32 = 2.4;

/// Encodes a linear value in `[0, 1]` (clamped; NaN stays NaN) to sRGB in `[0, 1]`.
pub fn linear_to_srgb(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    if x <= SRGB_ENCODE_THRESHOLD {
        SRGB_LINEAR_SLOPE * x
    } else {
        SRGB_SCALE * x.powf(1.0 / SRGB_GAMMA) - SRGB_OFFSET
    }
}

/// Decodes an sRGB value in `[0, 1]` (clamped; NaN stays NaN) to linear.
pub fn srgb_to_linear(x: f32) -> f32 {
    srgb_to_linear_extended(x.clamp(0.0, 1.0))
}

/// The decoding curve without clamping: values below 0 continue the linear segment, values
/// above 1 the power segment (equal to [`srgb_to_linear`] on `[0, 1]`). The OBJ loader decodes
/// vertex colours with it, so that colours written out of range keep their ratio.
pub fn srgb_to_linear_extended(x: f32) -> f32 {
    if x <= SRGB_DECODE_THRESHOLD {
        x / SRGB_LINEAR_SLOPE
    } else {
        ((x + SRGB_OFFSET) / SRGB_SCALE).powf(SRGB_GAMMA)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_known_values() {
        for i in 0..=255 {
            let s = i as f32 / 255.0;
            assert!((linear_to_srgb(srgb_to_linear(s)) - s).abs() < 1e-5);
        }
        // Linear 0.5 is sRGB 188/255 (0.7354).
        assert!((linear_to_srgb(0.5) - 0.735_357).abs() < 1e-4);
        assert!((srgb_to_linear(188.0 / 255.0) - 0.502_886).abs() < 1e-5);
        assert!((linear_to_srgb(2.0) - 1.0).abs() < 1e-6);
        assert_eq!(linear_to_srgb(-1.0), 0.0);
        assert_eq!(srgb_to_linear(-1.0), 0.0);
        assert_eq!(srgb_to_linear(1.0), 1.0);
        assert!(linear_to_srgb(f32::NAN).is_nan());
        assert!(srgb_to_linear(f32::NAN).is_nan());
    }

    #[test]
    fn exact_constants() {
        assert_eq!(SRGB_LINEAR_SLOPE, 12.92);
        assert_eq!(SRGB_DECODE_THRESHOLD, 0.04045);
        assert_eq!(SRGB_ENCODE_THRESHOLD, 0.0031308);
        assert_eq!(SRGB_OFFSET, 0.055);
        assert_eq!(SRGB_SCALE, 1.0 + SRGB_OFFSET);
        assert_eq!(SRGB_GAMMA, 2.4);
        // The two segments meet at the thresholds (to f32 rounding).
        let t = SRGB_DECODE_THRESHOLD;
        assert!(
            (t / SRGB_LINEAR_SLOPE - ((t + SRGB_OFFSET) / SRGB_SCALE).powf(SRGB_GAMMA)).abs()
                < 1e-6
        );
        let t = SRGB_ENCODE_THRESHOLD;
        assert!(
            (SRGB_LINEAR_SLOPE * t - (SRGB_SCALE * t.powf(1.0 / SRGB_GAMMA) - SRGB_OFFSET)).abs()
                < 1e-6
        );
    }

    #[test]
    fn monotonic() {
        let (mut dec, mut enc) = (srgb_to_linear(0.0), linear_to_srgb(0.0));
        for i in 1..=4096 {
            let x = i as f32 / 4096.0;
            let (d, e) = (srgb_to_linear(x), linear_to_srgb(x));
            assert!(d > dec && e > enc, "at {x}: {d} <= {dec} or {e} <= {enc}");
            (dec, enc) = (d, e);
        }
    }

    #[test]
    fn extended_matches_on_the_unit_interval() {
        for i in 0..=1000 {
            let x = i as f32 / 1000.0;
            assert_eq!(
                srgb_to_linear_extended(x).to_bits(),
                srgb_to_linear(x).to_bits()
            );
        }
        assert!(srgb_to_linear_extended(2.0) > 1.0);
        assert!(srgb_to_linear_extended(-0.5) < 0.0);
    }
}
