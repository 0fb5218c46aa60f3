//! The window's picture composed on the CPU, for presenting through softbuffer (see
//! `software.rs`): egui's cached layers (read back from the window's device when they change)
//! and the 3D view's image, written into a window-sized buffer of `0x00RRGGBB` pixels.
//!
//! **Why.** On a software rasterizer the wgpu surface path copies every frame three times
//! before it is on screen: the view into the swapchain image (on the window device's queue
//! thread), the swapchain image into an X11 `PutImage` request (lavapipe's WSI in Mesa 22 sends
//! it over the socket, without MIT-SHM), and the request into the X server's framebuffer.
//! Measured with `perf` while the bunny spins in a 1280x720 window under Xvfb (2 cores), the
//! whole present path cost about 9 ms of CPU a frame, and skipping it took the viewer from 30 to
//! 37 fps. Here the view is converted once, straight into softbuffer's shared-memory buffer, and
//! only the rectangles that changed are redrawn and presented.
//!
//! Pixel formats: egui's layers are `Bgra8Unorm`, so a texel's bytes read as a little-endian
//! `u32` are `0xAARRGGBB` (premultiplied); the view is straight RGBA8 bytes; softbuffer wants
//! `0x00RRGGBB` (the top byte zero).

use inkshade_gpu::Image;

use super::rect::PixelRect;

/// Where the 3D view goes: its viewport in window pixels `[x, y, w, h]` (signed: it may reach
/// outside the window) and the rectangle it is clipped to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct ViewPlace {
    /// The viewport the image is scaled to fill.
    pub viewport: [i32; 4],
    /// The clip rectangle (already inside the window).
    pub clip: PixelRect,
}

impl ViewPlace {
    /// The window pixels the view covers: the viewport, clipped.
    pub fn visible(&self) -> Option<PixelRect> {
        let [vx, vy, vw, vh] = self.viewport.map(i64::from);
        let r = self.clip.clamp([vx, vy, vx + vw, vy + vh]);
        (!r.is_empty()).then_some(r)
    }
}

/// Whether `image` has pixels, and the bytes its size says (a malformed frame is never shown).
pub(crate) fn well_formed(image: &Image) -> bool {
    image.width > 0
        && image.height > 0
        && image.rgba8.len() == image.width as usize * image.height as usize * 4
}

/// What goes into the window: all of it window-sized except the view's image.
pub(crate) struct Sources<'a> {
    /// Window size in pixels.
    pub size: [u32; 2],
    /// egui's output beneath the view (opaque, `0xAARRGGBB`), `size[0] * size[1]` pixels; a
    /// shorter slice leaves the missing pixels black.
    pub under: &'a [u32],
    /// The view's image and where it goes.
    pub view: Option<(&'a Image, ViewPlace)>,
    /// egui's output above the view (premultiplied `0xAARRGGBB`, window-sized) and the
    /// disjoint rectangles where it has anything.
    pub above: Option<(&'a [u32], &'a [PixelRect])>,
}

/// Writes the window's pixels inside `dirty` and inside the `above` rectangles into `out`
/// (`size[0] * size[1]` pixels, `0x00RRGGBB`): the layer beneath, the view over it, the layer
/// above blended on top. Pixels elsewhere are left as they are. Overlapping `dirty`
/// rectangles are fine (each pixel is rebuilt from its sources, never blended twice).
pub(crate) fn compose(out: &mut [u32], src: &Sources, dirty: &[PixelRect]) {
    let [w, h] = src.size;
    let window = PixelRect::of_size(src.size);
    if out.len() < w as usize * h as usize {
        return;
    }
    let view = src.view.and_then(|(image, place)| {
        let ok = well_formed(image) && place.viewport[2] > 0 && place.viewport[3] > 0;
        let visible = place.visible()?.intersect(window)?;
        ok.then_some((image, place, visible))
    });
    let above_rects = src.above.map_or(&[][..], |(_, r)| r);
    for &r in dirty.iter().chain(above_rects) {
        let Some(r) = r.intersect(window) else {
            continue;
        };
        for row in r.y0()..r.y1() {
            let (x0, x1) = (r.x0(), r.x1());
            let line = row as usize * w as usize;
            // The view's span on this row, if any.
            let span = view.and_then(|(_, _, v)| {
                (row >= v.y0() && row < v.y1()).then(|| (x0.max(v.x0()), x1.min(v.x1())))
            });
            match span {
                Some((s0, s1)) if s1 > s0 => {
                    copy_under(out, src.under, line, x0, s0);
                    if let Some((image, place, _)) = view {
                        view_row(
                            &mut out[line + s0 as usize..line + s1 as usize],
                            image,
                            place,
                            s0,
                            row,
                        );
                    }
                    copy_under(out, src.under, line, s1, x1);
                }
                _ => copy_under(out, src.under, line, x0, x1),
            }
        }
    }
    if let Some((pixels, rects)) = src.above {
        for &r in rects {
            let Some(r) = r.intersect(window) else {
                continue;
            };
            for row in r.y0()..r.y1() {
                let a = row as usize * w as usize + r.x0() as usize;
                let b = a + r.width() as usize;
                if let (Some(d), Some(s)) = (out.get_mut(a..b), pixels.get(a..b)) {
                    blend_over(d, s);
                }
            }
        }
    }
}

/// Copies the beneath layer's pixels `x0..x1` of the row starting at `line`, with the top
/// byte cleared.
fn copy_under(out: &mut [u32], under: &[u32], line: usize, x0: u32, x1: u32) {
    if x1 <= x0 {
        return;
    }
    let (a, b) = (line + x0 as usize, line + x1 as usize);
    let dst = &mut out[a..b];
    match under.get(a..b) {
        Some(src) => {
            for (d, s) in dst.iter_mut().zip(src) {
                *d = s & 0x00ff_ffff;
            }
        }
        None => dst.fill(0),
    }
}

/// The view's pixels for window columns `x0..x0 + dst.len()` of window row `row`: the image
/// scaled to the viewport, taking the texel under each pixel's centre as
/// `shaders/view_blit.wgsl` does (exactly one texel per pixel when the sizes agree, which is
/// the usual case; they differ only while a resize is in flight).
fn view_row(dst: &mut [u32], image: &Image, place: ViewPlace, x0: u32, row: u32) {
    let [vx, vy, vw, vh] = place.viewport.map(i64::from);
    let (iw, ih) = (i64::from(image.width), i64::from(image.height));
    // floor((p + 0.5 - v) * texels / pixels), in integers.
    let texel = |p: i64, v: i64, pixels: i64, texels: i64| {
        ((2 * (p - v) + 1) * texels)
            .div_euclid(2 * pixels)
            .clamp(0, texels - 1) as usize
    };
    let sy = texel(i64::from(row), vy, vh, ih);
    let line = &image.rgba8[sy * iw as usize * 4..(sy + 1) * iw as usize * 4];
    if iw == vw {
        let sx0 = (i64::from(x0) - vx).clamp(0, iw) as usize;
        let src = &line[sx0 * 4..];
        rgba_to_xrgb(src, dst);
    } else {
        for (i, d) in dst.iter_mut().enumerate() {
            let sx = texel(i64::from(x0) + i as i64, vx, vw, iw);
            let p = &line[sx * 4..sx * 4 + 4];
            *d = xrgb(p[0], p[1], p[2]);
        }
    }
}

/// One `0x00RRGGBB` pixel.
fn xrgb(r: u8, g: u8, b: u8) -> u32 {
    (u32::from(r) << 16) | (u32::from(g) << 8) | u32::from(b)
}

/// RGBA8 bytes to `0x00RRGGBB` pixels (alpha dropped), as many as both hold.
pub(crate) fn rgba_to_xrgb(src: &[u8], dst: &mut [u32]) {
    // Whole pixels as `u32`s, shifted and masked, which the compiler vectorizes (byte by
    // byte, this loop was most of the UI thread's time). Images come from `Vec<u8>`s, whose
    // rows start 4-aligned; any other slice takes the byte loop.
    let swap = |v: u32| ((v & 0xff) << 16) | (v & 0xff00) | ((v >> 16) & 0xff);
    let whole = src.len() / 4 * 4;
    match bytemuck::try_cast_slice::<u8, u32>(&src[..whole]) {
        Ok(pixels) => {
            for (d, &v) in dst.iter_mut().zip(pixels) {
                *d = swap(u32::from_le(v));
            }
        }
        Err(_) => {
            for (d, p) in dst.iter_mut().zip(src.chunks_exact(4)) {
                *d = swap(u32::from_le_bytes([p[0], p[1], p[2], p[3]]));
            }
        }
    }
}

/// Premultiplied "over": `dst = src + dst * (1 - src.a)` per channel, rounded to nearest, as
/// a GPU's blender does on 8-bit targets. `src` is `0xAARRGGBB`, `dst` `0x00RRGGBB`.
pub(crate) fn blend_over(dst: &mut [u32], src: &[u32]) {
    for (d, &s) in dst.iter_mut().zip(src) {
        let a = s >> 24;
        if a == 0 && s & 0x00ff_ffff == 0 {
            continue;
        }
        let inv = 255 - a;
        let mut out = 0;
        for shift in [0, 8, 16] {
            let sc = (s >> shift) & 0xff;
            let dc = (*d >> shift) & 0xff;
            let c = (sc + (dc * inv + 127) / 255).min(255);
            out |= c << shift;
        }
        *d = out;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(x: u32, y: u32, w: u32, h: u32) -> PixelRect {
        PixelRect::from_origin_size(x, y, w, h)
    }

    fn image(w: u32, h: u32) -> Image {
        let mut rgba8 = Vec::new();
        for y in 0..h {
            for x in 0..w {
                rgba8.extend_from_slice(&[x as u8, y as u8, (x + y) as u8, 255]);
            }
        }
        Image {
            width: w,
            height: h,
            rgba8,
        }
    }

    #[test]
    fn the_view_lands_in_its_viewport_and_the_layer_around_it() {
        let (w, h) = (12u32, 8u32);
        let under: Vec<u32> = (0..w * h).map(|i| 0xff00_0000 | (i * 7)).collect();
        let img = image(5, 4);
        let place = ViewPlace {
            viewport: [3, 2, 5, 4],
            clip: r(0, 0, w, h),
        };
        let mut out = vec![0xdead_beef; (w * h) as usize];
        let src = Sources {
            size: [w, h],
            under: &under,
            view: Some((&img, place)),
            above: None,
        };
        compose(&mut out, &src, &[r(0, 0, w, h)]);
        for y in 0..h {
            for x in 0..w {
                let got = out[(y * w + x) as usize];
                let inside = (3..8).contains(&x) && (2..6).contains(&y);
                let want = if inside {
                    let (ix, iy) = (x - 3, y - 2);
                    xrgb(ix as u8, iy as u8, (ix + iy) as u8)
                } else {
                    under[(y * w + x) as usize] & 0x00ff_ffff
                };
                assert_eq!(got, want, "pixel {x},{y}");
            }
        }
    }

    #[test]
    fn only_dirty_and_overlay_rectangles_are_written() {
        let (w, h) = (10u32, 10u32);
        let under = vec![0xff11_2233; (w * h) as usize];
        let mut above = vec![0u32; (w * h) as usize];
        above[(7 * w + 7) as usize] = 0xff00_00ff;
        let mut out = vec![0x0012_3456; (w * h) as usize];
        let src = Sources {
            size: [w, h],
            under: &under,
            view: None,
            above: Some((&above, &[r(6, 6, 2, 2)])),
        };
        compose(&mut out, &src, &[r(0, 0, 2, 1)]);
        let written: Vec<usize> = (0..out.len()).filter(|&i| out[i] != 0x0012_3456).collect();
        let mut want = vec![0, 1, 66, 67, 76, 77];
        want.sort();
        assert_eq!(written, want);
        assert_eq!(out[77], 0x0000_00ff, "an opaque overlay pixel replaces");
        assert_eq!(
            out[66], 0x0011_2233,
            "a clear overlay pixel shows the layer beneath"
        );
    }

    #[test]
    fn composing_twice_blends_once() {
        let (w, h) = (4u32, 4u32);
        let under = vec![0xff80_8080; 16];
        let above = vec![0x8000_0000; 16];
        let mut once = vec![0; 16];
        let src = Sources {
            size: [w, h],
            under: &under,
            view: None,
            above: Some((&above, &[r(0, 0, 4, 4)])),
        };
        compose(&mut once, &src, &[r(0, 0, 4, 4), r(1, 1, 2, 2)]);
        let mut twice = once.clone();
        compose(&mut twice, &src, &[r(0, 0, 4, 4)]);
        assert_eq!(once, twice);
        // Half-transparent black over 0x80 grey: 0x80 * 127 / 255, rounded.
        assert_eq!(once[5], 0x0040_4040);
    }

    #[test]
    fn blending_matches_the_formula_for_every_alpha() {
        for a in 0..=255u32 {
            for d in [0u32, 1, 100, 254, 255] {
                let s = (a * 3 / 4).min(a); // premultiplied: colour <= alpha
                let mut px = [d << 8];
                blend_over(&mut px, &[(a << 24) | (s << 8)]);
                let want = (f64::from(s) + f64::from(d) * (1.0 - f64::from(a) / 255.0)).round();
                let got = f64::from((px[0] >> 8) & 0xff);
                assert!(
                    (got - want).abs() <= 0.5,
                    "a {a} s {s} d {d}: {got} vs {want}"
                );
            }
        }
    }

    #[test]
    fn a_view_of_another_size_is_scaled_to_the_viewport() {
        let img = image(2, 2);
        let place = ViewPlace {
            viewport: [0, 0, 4, 4],
            clip: r(0, 0, 4, 4),
        };
        let mut out = vec![0; 16];
        let src = Sources {
            size: [4, 4],
            under: &[],
            view: Some((&img, place)),
            above: None,
        };
        compose(&mut out, &src, &[r(0, 0, 4, 4)]);
        for y in 0..4u32 {
            for x in 0..4u32 {
                let (ix, iy) = (x / 2, y / 2);
                assert_eq!(
                    out[(y * 4 + x) as usize],
                    xrgb(ix as u8, iy as u8, (ix + iy) as u8)
                );
            }
        }
    }

    #[test]
    fn a_clipped_or_malformed_view_never_writes_outside_its_clip() {
        let img = image(6, 6);
        let broken = Image {
            width: 6,
            height: 6,
            rgba8: vec![1; 10],
        };
        for (image, viewport) in [
            (&img, [-3, -3, 6, 6]),
            (&img, [2, 2, 6, 6]),
            (&broken, [0, 0, 6, 6]),
        ] {
            let place = ViewPlace {
                viewport,
                clip: r(1, 1, 3, 3),
            };
            let mut out = vec![7; 25];
            let src = Sources {
                size: [5, 5],
                under: &[],
                view: Some((image, place)),
                above: None,
            };
            compose(&mut out, &src, &[r(0, 0, 5, 5)]);
            for y in 0..5 {
                for x in 0..5 {
                    let inside_clip = (1..4).contains(&x) && (1..4).contains(&y);
                    let v = out[y * 5 + x];
                    if !inside_clip {
                        assert_eq!(v, 0, "{viewport:?}: pixel {x},{y} outside the clip");
                    }
                }
            }
        }
        // A too-small output buffer is left alone.
        let mut small = vec![9; 3];
        let src = Sources {
            size: [5, 5],
            under: &[],
            view: None,
            above: None,
        };
        compose(&mut small, &src, &[r(0, 0, 5, 5)]);
        assert_eq!(small, vec![9; 3]);
    }
}
