//! Texture decoding: PNG (`png` crate) and JPEG (`jpeg-decoder`) into RGBA8 [`Texture`]s.
//!
//! Loaders call these for OBJ `map_Kd` and glTF `baseColorTexture` images; a texture that fails
//! to decode becomes a warning and the material keeps its colour.

use std::io::Cursor;
use std::path::Path;

use crate::mesh::Texture;

/// Largest accepted width or height in texels; bigger images are refused (they would need
/// gigabytes of memory and no GPU samples them anyway).
pub const MAX_TEXTURE_SIZE: u32 = 16384;

/// Reads and decodes the PNG or JPEG file at `path`.
///
/// # Errors
/// A message saying why the file could not be read or decoded.
pub fn load_texture_file(path: &Path) -> Result<Texture, String> {
    let bytes = super::read_side_file(path)
        .map_err(|e| format!("cannot read texture {}: {e}", path.display()))?;
    decode_texture(&bytes, &path.display().to_string())
}

/// Decodes PNG or JPEG bytes (recognised by their signature) into an RGBA8 texture; `source`
/// names it in messages and in [`Texture::source`].
///
/// PNG palette, grey, grey+alpha and 16-bit images are expanded to 8-bit RGBA; JPEG grey, RGB
/// and CMYK are converted to RGBA with alpha 255.
///
/// # Errors
/// A message for an unknown image format, a corrupt image, or one larger than
/// [`MAX_TEXTURE_SIZE`] in either direction.
pub fn decode_texture(bytes: &[u8], source: &str) -> Result<Texture, String> {
    let (width, height, rgba8) = if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        decode_png(bytes).map_err(|e| format!("texture {source}: {e}"))?
    } else if bytes.starts_with(&[0xFF, 0xD8]) {
        decode_jpeg(bytes).map_err(|e| format!("texture {source}: {e}"))?
    } else {
        return Err(format!(
            "texture {source} is neither PNG nor JPEG; convert it to PNG"
        ));
    };
    Ok(Texture {
        width,
        height,
        rgba8,
        source: source.to_owned(),
    })
}

fn check_size(width: u32, height: u32) -> Result<(), String> {
    if width == 0 || height == 0 {
        return Err(format!("the image is empty ({width}x{height})"));
    }
    if width > MAX_TEXTURE_SIZE || height > MAX_TEXTURE_SIZE {
        return Err(format!(
            "the image is {width}x{height}, larger than {MAX_TEXTURE_SIZE}x{MAX_TEXTURE_SIZE}; \
             scale it down"
        ));
    }
    Ok(())
}

fn decode_png(bytes: &[u8]) -> Result<(u32, u32, Vec<u8>), String> {
    let mut decoder = png::Decoder::new_with_limits(
        Cursor::new(bytes),
        png::Limits {
            bytes: (MAX_TEXTURE_SIZE as usize) * (MAX_TEXTURE_SIZE as usize) * 8,
        },
    );
    {
        let info = decoder
            .read_header_info()
            .map_err(|e| format!("corrupt PNG: {e}"))?;
        check_size(info.width, info.height)?;
    }
    // EXPAND turns palette and low-bit grey into 8-bit and tRNS into alpha; STRIP_16 drops the
    // low byte of 16-bit samples.
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = decoder
        .read_info()
        .map_err(|e| format!("corrupt PNG: {e}"))?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| "the PNG is too large to decode".to_owned())?;
    let mut buf = vec![0u8; size];
    let frame = reader
        .next_frame(&mut buf)
        .map_err(|e| format!("corrupt PNG: {e}"))?;
    let (w, h) = (frame.width, frame.height);
    check_size(w, h)?;
    let px = (w as usize) * (h as usize);
    let data = buf.get(..frame.buffer_size()).unwrap_or(&buf);
    let channels = match frame.color_type {
        png::ColorType::Grayscale => 1,
        png::ColorType::GrayscaleAlpha => 2,
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        png::ColorType::Indexed => return Err("the PNG palette could not be expanded".into()),
    };
    if frame.bit_depth != png::BitDepth::Eight {
        return Err(format!(
            "unsupported PNG bit depth {:?} after expansion",
            frame.bit_depth
        ));
    }
    // Rows may be padded (line_size); copy texel by texel from each row.
    let line = frame.line_size;
    if line < (w as usize) * channels
        || data.len() < line * (h as usize - 1) + (w as usize) * channels
    {
        return Err("the PNG data is shorter than its size says".into());
    }
    let mut out = Vec::with_capacity(px * 4);
    for row in data.chunks(line).take(h as usize) {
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
        return Err("the PNG data is shorter than its size says".into());
    }
    Ok((w, h, out))
}

fn decode_jpeg(bytes: &[u8]) -> Result<(u32, u32, Vec<u8>), String> {
    let mut decoder = jpeg_decoder::Decoder::new(Cursor::new(bytes));
    decoder
        .read_info()
        .map_err(|e| format!("corrupt JPEG: {e}"))?;
    let info = decoder
        .info()
        .ok_or_else(|| "corrupt JPEG: no image header".to_owned())?;
    let (w, h) = (u32::from(info.width), u32::from(info.height));
    check_size(w, h)?;
    let pixels = decoder.decode().map_err(|e| format!("corrupt JPEG: {e}"))?;
    let px = (w as usize) * (h as usize);
    let mut out = Vec::with_capacity(px * 4);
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
        return Err("the JPEG data is shorter than its size says".into());
    }
    Ok((w, h, out))
}

#[cfg(test)]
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
        assert_eq!(t.rgba8, vec![10, 10, 10, 255, 200, 200, 200, 255]);
        let rgb16 = encode(
            1,
            1,
            png::ColorType::Rgb,
            png::BitDepth::Sixteen,
            &[1, 2, 3, 4, 5, 6],
        );
        assert_eq!(
            decode_texture(&rgb16, "c.png").unwrap().rgba8,
            vec![1, 3, 5, 255]
        );
        let ga = encode(
            1,
            1,
            png::ColorType::GrayscaleAlpha,
            png::BitDepth::Eight,
            &[7, 9],
        );
        assert_eq!(
            decode_texture(&ga, "ga.png").unwrap().rgba8,
            vec![7, 7, 7, 9]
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
        assert_eq!(t.rgba8, vec![255, 0, 0, 128, 0, 0, 0, 255]);
    }

    #[test]
    fn rejects_unknown_and_corrupt_images() {
        assert!(decode_texture(b"GIF89a....", "x.gif").is_err());
        assert!(decode_texture(b"\x89PNG\r\n\x1a\nrubbish", "x.png").is_err());
        assert!(decode_texture(&[0xFF, 0xD8, 0xFF, 0x00, 1, 2], "x.jpg").is_err());
    }
}
