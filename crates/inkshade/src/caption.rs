//! Caption text for figures, rasterized with ab_glyph from an embedded open font (Ubuntu Light,
//! under the Ubuntu Font Licence, as shipped by the `epaint_default_fonts` crate).

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};

/// Draws `text` centred horizontally in the band `[0, width) x [top, top + height)` of an RGBA8
/// image, in `color` (sRGB bytes), blending by glyph coverage. Text wider than the band is
/// scaled down to fit.
pub fn draw_centered(
    rgba: &mut [u8],
    (img_w, img_h): (u32, u32),
    (x0, top, width, height): (u32, u32, u32, u32),
    text: &str,
    color: [u8; 3],
) {
    let Ok(font) = FontRef::try_from_slice(epaint_default_fonts::UBUNTU_LIGHT) else {
        return;
    };
    let mut px = height as f32 * 0.6;
    let measure = |px: f32| {
        let f = font.as_scaled(PxScale::from(px));
        let mut w = 0.0;
        let mut prev = None;
        for c in text.chars() {
            let id = f.glyph_id(c);
            if let Some(p) = prev {
                w += f.kern(p, id);
            }
            w += f.h_advance(id);
            prev = Some(id);
        }
        w
    };
    let max_w = width as f32 * 0.95;
    let w = measure(px);
    if w > max_w && w > 0.0 {
        px *= max_w / w;
    }
    let scaled = font.as_scaled(PxScale::from(px));
    let text_w = measure(px);
    let baseline = top as f32 + (height as f32 + scaled.ascent() + scaled.descent()) * 0.5;
    let mut x = x0 as f32 + (width as f32 - text_w) * 0.5;
    let mut prev = None;
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = prev {
            x += scaled.kern(p, id);
        }
        let glyph = id.with_scale_and_position(PxScale::from(px), point(x, baseline));
        x += scaled.h_advance(id);
        prev = Some(id);
        let Some(outline) = font.outline_glyph(glyph) else {
            continue;
        };
        let b = outline.px_bounds();
        outline.draw(|gx, gy, cov| {
            let (px_x, px_y) = (b.min.x as i64 + gx as i64, b.min.y as i64 + gy as i64);
            if px_x < 0 || px_y < 0 || px_x >= img_w as i64 || px_y >= img_h as i64 {
                return;
            }
            let i = ((px_y as usize) * img_w as usize + px_x as usize) * 4;
            let Some(p) = rgba.get_mut(i..i + 4) else {
                return;
            };
            let a = cov.clamp(0.0, 1.0);
            for (d, s) in p.iter_mut().zip(color) {
                *d = (*d as f32 * (1.0 - a) + s as f32 * a).round() as u8;
            }
            p[3] = p[3].max((a * 255.0) as u8);
        });
    }
}
