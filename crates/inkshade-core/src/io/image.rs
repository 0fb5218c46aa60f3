//! Texture decoding: PNG (`png` crate) and JPEG (`jpeg-decoder`) into RGBA8 [`Texture`]s.
//! The decoders are the `io` feature's (on by default); without it every texture is refused
//! with a warning that says so, and the budget checks stay.
//!
//! Loaders call these for OBJ `map_Kd` and glTF `baseColorTexture` images; a texture that fails
//! to decode, or that is refused, becomes a warning and the material keeps its colour.
//!
//! A compressed image is tiny next to its pixels: a 261 KB PNG can declare 16384x16384 texels,
//! a gigabyte once decoded. So the decoded size (`width * height * 4`) is read from the image's
//! header and checked against a budget *before* anything is decoded: per model, over all its
//! distinct images, [`LoadOptions::max_texture_bytes`](super::LoadOptions::max_texture_bytes)
//! (the loaders keep the running total), and never more than [`MAX_TEXTURE_SIZE`] texels in
//! either direction. The pixels are stored once in an [`Arc`] that every material using the
//! image shares.
//!
//! Messages name the texture but quote nothing of its content (not even its size in texels), so
//! that a model cannot use them to learn about files it names.

#[cfg(feature = "io")]
use std::io::Cursor;
use std::path::Path;
use std::sync::Arc;

use super::LoadOptions;
use crate::mesh::Texture;

/// Largest accepted width or height in texels; bigger images are refused (no GPU samples them).
pub const MAX_TEXTURE_SIZE: u32 = 16384;

/// Bytes the PNG decoder may allocate for its own buffers (rows, text and ICC chunks); the
/// pixels themselves are budgeted separately.
#[cfg(feature = "io")]
const PNG_DECODER_BYTES: usize = 64 << 20;

/// Reads and decodes the PNG or JPEG file at `path`, a file the user named directly (the CLI's
/// `--texture`), within the default texture budget.
///
/// # Errors
/// A message saying why the file could not be read or decoded.
pub fn load_texture_file(path: &Path) -> Result<Texture, String> {
    let bytes = super::read_side_file(path)
        .map_err(|e| format!("cannot read texture {}: {e}", path.display()))?;
    decode_texture(&bytes, &path.display().to_string())
}

/// Decodes PNG or JPEG bytes within the default budget,
/// [`LoadOptions::DEFAULT_MAX_TEXTURE_BYTES`]; see [`decode_texture_within`].
///
/// # Errors
/// As [`decode_texture_within`].
pub fn decode_texture(bytes: &[u8], source: &str) -> Result<Texture, String> {
    decode_texture_within(bytes, source, LoadOptions::DEFAULT_MAX_TEXTURE_BYTES)
}

/// Decodes PNG or JPEG bytes (recognised by their signature) into an RGBA8 texture; `source`
/// names it in messages and in [`Texture::source`]. An image whose decoded RGBA8 pixels
/// (`width * height * 4` bytes, read from its header) exceed `max_bytes` is refused before it
/// is decoded.
///
/// PNG palette, grey, grey+alpha and 16-bit images are expanded to 8-bit RGBA; JPEG grey, RGB
/// and CMYK are converted to RGBA with alpha 255.
///
/// # Errors
/// A message for an unknown image format, a corrupt image, one larger than
/// [`MAX_TEXTURE_SIZE`] in either direction, or one over `max_bytes`.
pub fn decode_texture_within(
    bytes: &[u8],
    source: &str,
    max_bytes: u64,
) -> Result<Texture, String> {
    decode_limited(bytes, source, max_bytes, max_bytes)
}

/// The decoded-texture budget of one model load: the per-load total, and what distinct images
/// have used so far.
pub(crate) struct TextureBudget {
    max: u64,
    used: u64,
}

impl TextureBudget {
    /// A fresh budget of `max` bytes.
    pub(crate) fn new(max: u64) -> Self {
        Self { max, used: 0 }
    }

    /// Decodes one distinct image within what is left of the budget, and charges it.
    pub(crate) fn decode(&mut self, bytes: &[u8], source: &str) -> Result<Texture, String> {
        let left = self.max.saturating_sub(self.used);
        let t = decode_limited(bytes, source, left, self.max)?;
        self.used = self.used.saturating_add(t.rgba8.len() as u64);
        Ok(t)
    }
}

/// `n` bytes, with MiB added for budgets of at least one MiB (the CLI counts in MiB).
fn show_bytes(n: u64) -> String {
    if n >= 1 << 20 {
        format!("{n} bytes ({} MiB)", n >> 20)
    } else {
        format!("{n} bytes")
    }
}

/// Decodes with `left` bytes of a `max`-byte budget available.
fn decode_limited(bytes: &[u8], source: &str, left: u64, max: u64) -> Result<Texture, String> {
    let check = |w: u32, h: u32| -> Result<(), String> {
        if w == 0 || h == 0 {
            return Err(format!(
                "texture {source} is empty (its header declares no texels); re-export it"
            ));
        }
        if w > MAX_TEXTURE_SIZE || h > MAX_TEXTURE_SIZE {
            return Err(format!(
                "texture {source} is larger than {MAX_TEXTURE_SIZE}x{MAX_TEXTURE_SIZE} texels; \
                 scale it down"
            ));
        }
        let need = u64::from(w) * u64::from(h) * 4;
        if need > left {
            let budget = if left == max {
                format!("the texture budget of {}", show_bytes(max))
            } else {
                format!(
                    "the {left} bytes left of the texture budget ({} for all of a model's \
                     textures)",
                    show_bytes(max)
                )
            };
            return Err(format!(
                "texture {source} refused: decoded, it would need more than {budget}; scale it \
                 down, or raise the budget with --max-texture-mb N"
            ));
        }
        Ok(())
    };
    let (width, height, rgba8) = decode_any(bytes, source, &check)?;
    Ok(Texture {
        width,
        height,
        rgba8: Arc::from(rgba8),
        source: source.to_owned(),
    })
}

/// The image's size and straight RGBA8 texels, PNG or JPEG by its signature.
#[cfg(feature = "io")]
fn decode_any(
    bytes: &[u8],
    source: &str,
    check: &SizeCheck,
) -> Result<(u32, u32, Vec<u8>), String> {
    if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        decode_png(bytes, check).map_err(|e| e.message(source, "PNG"))
    } else if bytes.starts_with(&[0xFF, 0xD8]) {
        decode_jpeg(bytes, check).map_err(|e| e.message(source, "JPEG"))
    } else {
        Err(format!(
            "texture {source} is neither PNG nor JPEG; convert it to PNG"
        ))
    }
}

/// Without the `io` feature there is no decoder: the material keeps its colour.
#[cfg(not(feature = "io"))]
fn decode_any(
    _bytes: &[u8],
    source: &str,
    _check: &SizeCheck,
) -> Result<(u32, u32, Vec<u8>), String> {
    Err(format!(
        "texture {source} not decoded: PNG and JPEG need inkshade-core's `io` feature, which \
         this build leaves out"
    ))
}

/// Why an image did not decode.
#[cfg(feature = "io")]
enum DecodeError {
    /// Refused by the size checks, with the full message.
    Refused(String),
    /// The data is corrupt; the decoder's own words are not quoted (they can hold the file's
    /// bytes).
    Corrupt,
    /// The pixels did not fit in memory.
    NoMemory,
}

#[cfg(feature = "io")]
impl DecodeError {
    fn message(self, source: &str, kind: &str) -> String {
        match self {
            DecodeError::Refused(m) => m,
            DecodeError::Corrupt => format!(
                "texture {source} is not a valid {kind} (corrupt or truncated); re-export it"
            ),
            DecodeError::NoMemory => {
                format!("texture {source} does not fit in memory once decoded; scale it down")
            }
        }
    }
}

/// A zeroed buffer of `len` bytes, or [`DecodeError::NoMemory`].
#[cfg(feature = "io")]
fn zeroed(len: usize) -> Result<Vec<u8>, DecodeError> {
    let mut v = Vec::new();
    v.try_reserve_exact(len)
        .map_err(|_| DecodeError::NoMemory)?;
    v.resize(len, 0);
    Ok(v)
}

type SizeCheck<'a> = dyn Fn(u32, u32) -> Result<(), String> + 'a;

#[cfg(feature = "io")]
fn decode_png(bytes: &[u8], check: &SizeCheck) -> Result<(u32, u32, Vec<u8>), DecodeError> {
    let mut decoder = png::Decoder::new_with_limits(
        Cursor::new(bytes),
        png::Limits {
            bytes: PNG_DECODER_BYTES,
        },
    );
    let (hw, hh) = {
        let info = decoder
            .read_header_info()
            .map_err(|_| DecodeError::Corrupt)?;
        (info.width, info.height)
    };
    // The header alone decides: nothing is inflated before this check.
    check(hw, hh).map_err(DecodeError::Refused)?;
    // EXPAND turns palette and low-bit grey into 8-bit and tRNS into alpha; STRIP_16 drops the
    // low byte of 16-bit samples.
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = decoder.read_info().map_err(|_| DecodeError::Corrupt)?;
    let size = reader.output_buffer_size().ok_or(DecodeError::NoMemory)?;
    // At most 4 bytes per texel after EXPAND and STRIP_16; anything else is not an image this
    // header describes.
    if size as u64 > u64::from(hw) * u64::from(hh) * 4 {
        return Err(DecodeError::Corrupt);
    }
    let mut buf = zeroed(size)?;
    let frame = reader
        .next_frame(&mut buf)
        .map_err(|_| DecodeError::Corrupt)?;
    let (w, h) = (frame.width, frame.height);
    if w == 0 || h == 0 || w > hw || h > hh {
        return Err(DecodeError::Corrupt);
    }
    let px = (w as usize) * (h as usize);
    let channels = match frame.color_type {
        png::ColorType::Grayscale => 1,
        png::ColorType::GrayscaleAlpha => 2,
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        png::ColorType::Indexed => return Err(DecodeError::Corrupt),
    };
    if frame.bit_depth != png::BitDepth::Eight {
        return Err(DecodeError::Corrupt);
    }
    // Rows may be padded (line_size); copy texel by texel from each row.
    let line = frame.line_size;
    let data_len = frame.buffer_size().min(buf.len());
    if line < (w as usize) * channels
        || data_len < line * (h as usize - 1) + (w as usize) * channels
    {
        return Err(DecodeError::Corrupt);
    }
    if channels == 4 && line == (w as usize) * 4 {
        buf.truncate(px * 4);
        return Ok((w, h, buf));
    }
    let mut out = Vec::new();
    out.try_reserve_exact(px * 4)
        .map_err(|_| DecodeError::NoMemory)?;
    for row in buf[..data_len].chunks(line).take(h as usize) {
        for t in row.chunks_exact(channels).take(w as usize) {
            let rgba = match *t {
                [g] => [g, g, g, 255],
                [g, a] => [g, g, g, a],
                [r, g, b] => [r, g, b, 255],
                [r, g, b, a] => [r, g, b, a],
                _ => [0, 0, 0, 255],
            };
            out.extend_from_slice(&rgba);
        }
    }
    if out.len() != px * 4 {
        return Err(DecodeError::Corrupt);
    }
    Ok((w, h, out))
}

#[cfg(feature = "io")]
fn decode_jpeg(bytes: &[u8], check: &SizeCheck) -> Result<(u32, u32, Vec<u8>), DecodeError> {
    let mut decoder = jpeg_decoder::Decoder::new(Cursor::new(bytes));
    decoder.read_info().map_err(|_| DecodeError::Corrupt)?;
    let info = decoder.info().ok_or(DecodeError::Corrupt)?;
    let (w, h) = (u32::from(info.width), u32::from(info.height));
    check(w, h).map_err(DecodeError::Refused)?;
    let px = (w as usize) * (h as usize);
    // The decoder's output is at most 4 bytes per texel (CMYK); refuse anything larger.
    decoder.set_max_decoding_buffer_size(px * 4);
    let pixels = decoder.decode().map_err(|_| DecodeError::Corrupt)?;
    let mut out = Vec::new();
    out.try_reserve_exact(px * 4)
        .map_err(|_| DecodeError::NoMemory)?;
    match info.pixel_format {
        jpeg_decoder::PixelFormat::L8 => {
            for &g in pixels.iter().take(px) {
                out.extend_from_slice(&[g, g, g, 255]);
            }
        }
        jpeg_decoder::PixelFormat::L16 => {
            // Big-endian 16-bit grey: keep the high byte.
            for g in pixels.chunks_exact(2).take(px) {
                out.extend_from_slice(&[g[0], g[0], g[0], 255]);
            }
        }
        jpeg_decoder::PixelFormat::RGB24 => {
            for t in pixels.chunks_exact(3).take(px) {
                out.extend_from_slice(&[t[0], t[1], t[2], 255]);
            }
        }
        jpeg_decoder::PixelFormat::CMYK32 => {
            for t in pixels.chunks_exact(4).take(px) {
                let k = 255 - u32::from(t[3]);
                let ch = |c: u8| ((255 - u32::from(c)) * k / 255) as u8;
                out.extend_from_slice(&[ch(t[0]), ch(t[1]), ch(t[2]), 255]);
            }
        }
    }
    if out.len() != px * 4 {
        return Err(DecodeError::Corrupt);
    }
    Ok((w, h, out))
}

#[cfg(all(test, feature = "io"))]
mod tests {
    use super::*;

    fn encode(w: u32, h: u32, color: png::ColorType, depth: png::BitDepth, data: &[u8]) -> Vec<u8> {
        encode_with(w, h, color, depth, data, |_| {})
    }

    fn encode_with(
        w: u32,
        h: u32,
        color: png::ColorType,
        depth: png::BitDepth,
        data: &[u8],
        extra: impl FnOnce(&mut png::Encoder<&mut Vec<u8>>),
    ) -> Vec<u8> {
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, w, h);
            enc.set_color(color);
            enc.set_depth(depth);
            extra(&mut enc);
            let mut writer = enc.write_header().unwrap();
            writer.write_image_data(data).unwrap();
            writer.finish().unwrap();
        }
        out
    }

    #[test]
    fn png_grey_16bit_and_palette_expand_to_rgba8() {
        let grey = encode(
            2,
            1,
            png::ColorType::Grayscale,
            png::BitDepth::Eight,
            &[10, 200],
        );
        let t = decode_texture(&grey, "g.png").unwrap();
        assert_eq!(&t.rgba8[..], [10, 10, 10, 255, 200, 200, 200, 255]);
        let rgb16 = encode(
            1,
            1,
            png::ColorType::Rgb,
            png::BitDepth::Sixteen,
            &[1, 2, 3, 4, 5, 6],
        );
        assert_eq!(
            &decode_texture(&rgb16, "c.png").unwrap().rgba8[..],
            [1, 3, 5, 255]
        );
        let ga = encode(
            1,
            1,
            png::ColorType::GrayscaleAlpha,
            png::BitDepth::Eight,
            &[7, 9],
        );
        assert_eq!(
            &decode_texture(&ga, "ga.png").unwrap().rgba8[..],
            [7, 7, 7, 9]
        );
        let pal = encode_with(
            2,
            1,
            png::ColorType::Indexed,
            png::BitDepth::Eight,
            &[1, 0],
            |e| {
                e.set_palette(vec![0, 0, 0, 255, 0, 0]);
                e.set_trns(vec![255, 128]);
            },
        );
        let t = decode_texture(&pal, "p.png").unwrap();
        assert_eq!((t.width, t.height), (2, 1));
        assert_eq!(&t.rgba8[..], [255, 0, 0, 128, 0, 0, 0, 255]);
    }

    #[test]
    fn rejects_unknown_and_corrupt_images() {
        assert!(decode_texture(b"GIF89a....", "x.gif").is_err());
        assert!(decode_texture(b"\x89PNG\r\n\x1a\nrubbish", "x.png").is_err());
        assert!(decode_texture(&[0xFF, 0xD8, 0xFF, 0x00, 1, 2], "x.jpg").is_err());
    }
}
