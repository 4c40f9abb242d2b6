//! Adaptive (mean-box) threshold through an integral image (§4, Fig. 4).
//!
//! A pixel is foreground (dark, 255) when it is darker than the mean of the `box_px` × `box_px`
//! window around it by more than `offset`; windows are clipped at the image border. The integral
//! image and the output live in caller-owned buffers, so a frame allocates nothing.

/// Box size of the paper: `2·(w/12) + 1` with `w` the expected width of the white square in
/// pixels, clamped to `[min_px, max_px]` and kept odd.
pub fn box_size_px(square_width_px: f64, min_px: usize, max_px: usize) -> usize {
    let half = if square_width_px.is_finite() && square_width_px > 0.0 {
        (square_width_px / 12.0).round().min(1e6) as usize
    } else {
        0
    };
    let b = (2 * half + 1).clamp(min_px, max_px.max(min_px));
    if b % 2 == 0 {
        b + 1
    } else {
        b
    }
}

/// Fill `integral` ((w + 1) × (h + 1), row-major, first row and column zero) with the integral of
/// `image` (w × h). Sums fit in u32 for images up to 16.8 M pixels.
pub fn integral_image(image: &[u8], w: usize, h: usize, integral: &mut [u32]) {
    let stride = w + 1;
    integral[..stride].fill(0);
    for y in 0..h {
        let row = &image[y * w..(y + 1) * w];
        let (prev, cur) = integral[y * stride..(y + 2) * stride].split_at_mut(stride);
        cur[0] = 0;
        let mut run = 0u32;
        for x in 0..w {
            run = run.wrapping_add(u32::from(row[x]));
            cur[x + 1] = prev[x + 1].wrapping_add(run);
        }
    }
}

/// Adaptive threshold of `image` into `out` (255 = dark foreground, 0 = background), using an
/// integral image already computed by [`integral_image`].
pub fn adaptive_threshold(
    image: &[u8],
    w: usize,
    h: usize,
    integral: &[u32],
    box_px: usize,
    offset: u8,
    out: &mut [u8],
) {
    let stride = w + 1;
    let r = box_px / 2;
    let off = u32::from(offset);
    for y in 0..h {
        let y0 = y.saturating_sub(r);
        let y1 = (y + r + 1).min(h);
        let top = &integral[y0 * stride..(y0 + 1) * stride];
        let bot = &integral[y1 * stride..(y1 + 1) * stride];
        let rows = (y1 - y0) as u32;
        let src = &image[y * w..(y + 1) * w];
        let dst = &mut out[y * w..(y + 1) * w];
        let window = |x0: usize, x1: usize| -> (u32, u32) {
            let sum = bot[x1]
                .wrapping_sub(bot[x0])
                .wrapping_sub(top[x1])
                .wrapping_add(top[x0]);
            (sum, rows * (x1 - x0) as u32)
        };
        // Borders (clipped windows), then the interior with a constant window (vectorisable).
        let interior = if w > 2 * r { r..w - r } else { 0..0 };
        for x in (0..w).filter(|x| !interior.contains(x)) {
            let (sum, area) = window(x.saturating_sub(r), (x + r + 1).min(w));
            dst[x] = if (u32::from(src[x]) + off) * area < sum {
                255
            } else {
                0
            };
        }
        if !interior.is_empty() {
            let area = rows * (2 * r + 1) as u32;
            let n = interior.len();
            let (b0, b1) = (&bot[..n], &bot[2 * r + 1..2 * r + 1 + n]);
            let (t0, t1) = (&top[..n], &top[2 * r + 1..2 * r + 1 + n]);
            let s = &src[r..r + n];
            let d = &mut dst[r..r + n];
            for i in 0..n {
                let sum = b1[i]
                    .wrapping_sub(b0[i])
                    .wrapping_sub(t1[i])
                    .wrapping_add(t0[i]);
                d[i] = if (u32::from(s[i]) + off) * area < sum {
                    255
                } else {
                    0
                };
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_size_follows_the_paper() {
        assert_eq!(box_size_px(60.0, 5, 21), 11);
        assert_eq!(box_size_px(10.0, 5, 21), 5);
        assert_eq!(box_size_px(1000.0, 5, 21), 21);
        assert_eq!(box_size_px(f64::NAN, 5, 21), 5);
        assert_eq!(box_size_px(-3.0, 5, 21), 5);
    }

    #[test]
    fn dark_square_on_white() {
        let (w, h) = (20, 15);
        let mut img = vec![200u8; w * h];
        for y in 5..9 {
            for x in 6..10 {
                img[y * w + x] = 20;
            }
        }
        let mut ii = vec![0u32; (w + 1) * (h + 1)];
        integral_image(&img, w, h, &mut ii);
        assert_eq!(
            ii[(w + 1) * (h + 1) - 1],
            img.iter().map(|&v| v as u32).sum()
        );
        let mut out = vec![0u8; w * h];
        adaptive_threshold(&img, w, h, &ii, 7, 5, &mut out);
        for y in 0..h {
            for x in 0..w {
                let dark = (5..9).contains(&y) && (6..10).contains(&x);
                assert_eq!(out[y * w + x] == 255, dark, "({x}, {y})");
            }
        }
        // Uniform image: nothing.
        let img = vec![77u8; w * h];
        integral_image(&img, w, h, &mut ii);
        adaptive_threshold(&img, w, h, &ii, 7, 5, &mut out);
        assert!(out.iter().all(|&v| v == 0));
    }
}
