//! Linear motion blur of a grey image, for `alight eval vision`: what a moving camera's exposure
//! does to the pattern (a translation of `length_px` pixels along `angle_rad` while the shutter is
//! open). Each output pixel is the mean of the input along a segment of that length centred on
//! it, sampled every pixel or closer (nearest pixel, clamped at the border). A length under half
//! a pixel copies the image.

/// Blur `src` (row-major, `width` × `height`) into `dst`. Buffers smaller than the image, or a
/// length that is not a finite number of at least half a pixel, copy what fits and blur nothing.
pub fn motion_blur(
    src: &[u8],
    dst: &mut [u8],
    width: usize,
    height: usize,
    length_px: f64,
    angle_rad: f64,
) {
    let n = width * height;
    let blurs = length_px.is_finite() && length_px >= 0.5;
    if src.len() < n || dst.len() < n || !blurs {
        let m = src.len().min(dst.len());
        dst[..m].copy_from_slice(&src[..m]);
        return;
    }
    let samples = length_px.ceil() as usize + 1;
    let (dx, dy) = (angle_rad.cos(), angle_rad.sin());
    let step = length_px / (samples - 1) as f64;
    let offsets = (0..samples).map(|i| -0.5 * length_px + step * i as f64);
    // Integer offsets of the samples (a segment is the same for every pixel).
    let taps: Vec<(isize, isize)> = offsets
        .map(|t| ((t * dx).round() as isize, (t * dy).round() as isize))
        .collect();
    let (w, h) = (width as isize, height as isize);
    for y in 0..h {
        for x in 0..w {
            let mut sum = 0u32;
            for (ox, oy) in &taps {
                let sx = (x + ox).clamp(0, w - 1);
                let sy = (y + oy).clamp(0, h - 1);
                sum += u32::from(src[(sy * w + sx) as usize]);
            }
            let mean = (sum + taps.len() as u32 / 2) / taps.len() as u32;
            dst[(y * w + x) as usize] = mean as u8;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flat_image_stays_flat_and_a_short_blur_copies() {
        let src = vec![137u8; 40 * 30];
        let mut dst = vec![0u8; src.len()];
        motion_blur(&src, &mut dst, 40, 30, 9.0, 0.7);
        assert!(dst.iter().all(|&v| v == 137));
        let ramp: Vec<u8> = (0..40 * 30).map(|i| (i % 251) as u8).collect();
        motion_blur(&ramp, &mut dst, 40, 30, 0.2, 0.0);
        assert_eq!(dst, ramp);
        // Bad sizes or lengths: a copy, no panic.
        let mut short = vec![0u8; 10];
        motion_blur(&ramp, &mut short, 40, 30, 5.0, 0.0);
        assert_eq!(short[..], ramp[..10]);
        motion_blur(&ramp, &mut dst, 40, 30, f64::NAN, 0.0);
        assert_eq!(dst, ramp);
    }

    #[test]
    fn a_point_becomes_a_line_along_the_motion() {
        let (w, h) = (41usize, 41usize);
        let mut src = vec![0u8; w * h];
        src[20 * w + 20] = 250;
        let mut dst = vec![0u8; w * h];
        // Horizontal, 10 px: the point spreads over x = 15..=25 on row 20 and nowhere else.
        motion_blur(&src, &mut dst, w, h, 10.0, 0.0);
        for y in 0..h {
            for x in 0..w {
                let v = dst[y * w + x];
                if y == 20 && (15..=25).contains(&x) {
                    assert!(v > 0, "({x}, {y})");
                } else {
                    assert_eq!(v, 0, "({x}, {y})");
                }
            }
        }
        // Vertical: the same along the column.
        motion_blur(&src, &mut dst, w, h, 10.0, std::f64::consts::FRAC_PI_2);
        assert!(dst[15 * w + 20] > 0 && dst[25 * w + 20] > 0 && dst[20 * w + 25] == 0);
    }
}
