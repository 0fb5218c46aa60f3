//! Dropping highlight flecks smaller than a size in pixels from a rendered image.
//!
//! The thresholded highlight (Eq. 5) of a bumpy surface breaks into specks of a few pixels
//! that read as noise, and smoothing the normals ([`crate::normal_smoothing`]) removes most
//! but not all of them. Given the image and a mask of its highlight pixels (the renderer draws
//! the mask as the same frame with only the specular term), every 4-connected highlight region
//! with an area below that of a disc of the minimum diameter is painted over with the mean
//! colour of the pixels around it: the tone the highlight sits on. The region is first grown
//! by one pixel, so its anti-aliased rim goes too. Regions at least that large are left as
//! they are, so the picture keeps its coherent highlights.

/// Replaces the highlight regions of `mask` (one flag per pixel, row-major) smaller than a disc
/// of diameter `min_px` in `rgba` (RGBA8, `width` × `height`) by the mean colour around them.
/// Returns how many regions were dropped. A size mismatch or `min_px <= 0` changes nothing.
pub fn drop_small_highlights(
    rgba: &mut [u8],
    width: u32,
    height: u32,
    mask: &[bool],
    min_px: f32,
) -> usize {
    let (w, h) = (width as usize, height as usize);
    if !(min_px.is_finite() && min_px > 0.0) || mask.len() != w * h || rgba.len() != w * h * 4 {
        return 0;
    }
    let min_area = (std::f32::consts::PI * 0.25 * min_px * min_px).max(1.0) as usize;
    let neighbours = |i: usize| {
        let (x, y) = (i % w, i / w);
        [
            (x > 0).then(|| i - 1),
            (x + 1 < w).then(|| i + 1),
            (y > 0).then(|| i - w),
            (y + 1 < h).then(|| i + w),
        ]
        .into_iter()
        .flatten()
    };
    let mut label = vec![u32::MAX; w * h];
    let mut dropped = 0;
    let mut region = Vec::new();
    let mut grown = Vec::new();
    let mut in_grown = vec![false; w * h];
    for start in 0..w * h {
        if !mask[start] || label[start] != u32::MAX {
            continue;
        }
        // Flood the region (its label is its start pixel).
        region.clear();
        region.push(start);
        label[start] = start as u32;
        let mut k = 0;
        while k < region.len() {
            let i = region[k];
            k += 1;
            for j in neighbours(i) {
                if mask[j] && label[j] == u32::MAX {
                    label[j] = start as u32;
                    region.push(j);
                }
            }
        }
        if region.len() >= min_area {
            continue;
        }
        // Grow by one pixel, then average the ring around the grown region.
        grown.clear();
        for &i in &region {
            if !in_grown[i] {
                in_grown[i] = true;
                grown.push(i);
            }
            for j in neighbours(i) {
                if !in_grown[j] {
                    in_grown[j] = true;
                    grown.push(j);
                }
            }
        }
        let mut sum = [0u64; 3];
        let mut n = 0u64;
        for &i in &grown {
            for j in neighbours(i) {
                if !in_grown[j] && !mask[j] && rgba[j * 4 + 3] == 255 {
                    for (s, c) in sum.iter_mut().zip(&rgba[j * 4..j * 4 + 3]) {
                        *s += u64::from(*c);
                    }
                    n += 1;
                }
            }
        }
        if n > 0 {
            let mean = sum.map(|s| ((s + n / 2) / n) as u8);
            for &i in &grown {
                if rgba[i * 4 + 3] > 0 {
                    rgba[i * 4..i * 4 + 3].copy_from_slice(&mean);
                }
            }
            dropped += 1;
        }
        for &i in &grown {
            in_grown[i] = false;
        }
    }
    dropped
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_specks_go_and_large_highlights_stay() {
        let (w, h) = (40usize, 20usize);
        let mut img = vec![0u8; w * h * 4];
        for p in img.chunks_exact_mut(4) {
            p.copy_from_slice(&[100, 110, 120, 255]);
        }
        let mut mask = vec![false; w * h];
        let mut paint = |x0: usize, y0: usize, s: usize, img: &mut Vec<u8>| {
            for y in y0..y0 + s {
                for x in x0..x0 + s {
                    mask[y * w + x] = true;
                    img[(y * w + x) * 4..(y * w + x) * 4 + 3].copy_from_slice(&[255, 255, 255]);
                }
            }
        };
        paint(3, 3, 2, &mut img); // 4 px: a speck
        paint(20, 5, 8, &mut img); // 64 px: a highlight
        let n = drop_small_highlights(&mut img, w as u32, h as u32, &mask, 4.0);
        assert_eq!(n, 1);
        // The speck took the surrounding tone; the highlight is untouched.
        assert_eq!(
            &img[(3 * w + 3) * 4..(3 * w + 3) * 4 + 4],
            &[100, 110, 120, 255]
        );
        assert_eq!(
            &img[(8 * w + 24) * 4..(8 * w + 24) * 4 + 3],
            &[255, 255, 255]
        );
        // Off, or a wrong mask size: nothing changes.
        let before = img.clone();
        assert_eq!(
            drop_small_highlights(&mut img, w as u32, h as u32, &mask, 0.0),
            0
        );
        assert_eq!(
            drop_small_highlights(&mut img, w as u32, h as u32, &mask[1..], 9.0),
            0
        );
        assert_eq!(img, before);
    }
}
