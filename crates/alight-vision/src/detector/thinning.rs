//! Guo–Hall parallel thinning (Z. Guo, R. W. Hall, "Parallel thinning with two-subiteration
//! algorithms", Comm. ACM 32(3), 1989, algorithm A1), written from the paper's conditions.
//!
//! Neighbours of p, counter-clockwise from east: x1 = E, x2 = NE, x3 = N, x4 = NW, x5 = W,
//! x6 = SW, x7 = S, x8 = SE (x9 = x1). A foreground pixel is deleted in a subiteration when
//! - C(p) = 1, with C(p) = Σ_{i=1..4} [¬x_{2i−1} ∧ (x_{2i} ∨ x_{2i+1})] (8-connectivity number);
//! - 2 ≤ N(p) ≤ 3, with N(p) = min(N1, N2), N1 = Σ_k (x_{2k−1} ∨ x_{2k}),
//!   N2 = Σ_k (x_{2k} ∨ x_{2k+1});
//! - first subiteration: (x2 ∨ x3 ∨ ¬x8) ∧ x1 = 0; second: (x6 ∨ x7 ∨ ¬x4) ∧ x5 = 0.
//!
//! Deletions of a subiteration are decided on the image as it was before it (parallel).

/// Thin the binary image `img` (w × h, nonzero = foreground) in place to a one-pixel skeleton,
/// using `marks` (same size) as scratch. Pixels outside the image count as background. Stops after
/// `max_iterations` full iterations (each two subiterations) or when nothing changes; returns the
/// number of iterations run.
pub fn guo_hall(
    img: &mut [u8],
    w: usize,
    h: usize,
    marks: &mut [u8],
    max_iterations: usize,
) -> usize {
    if w == 0 || h == 0 || img.len() < w * h || marks.len() < w * h {
        return 0;
    }
    for v in img[..w * h].iter_mut() {
        *v = u8::from(*v != 0);
    }
    let mut iterations = 0;
    while iterations < max_iterations {
        iterations += 1;
        let mut changed = false;
        for sub in 0..2 {
            marks[..w * h].fill(0);
            let mut any = false;
            for y in 0..h {
                for x in 0..w {
                    if img[y * w + x] == 0 {
                        continue;
                    }
                    if deletable(img, w, h, x, y, sub) {
                        marks[y * w + x] = 1;
                        any = true;
                    }
                }
            }
            if any {
                changed = true;
                for (p, m) in img[..w * h].iter_mut().zip(marks[..w * h].iter()) {
                    if *m != 0 {
                        *p = 0;
                    }
                }
            }
        }
        if !changed {
            break;
        }
    }
    iterations
}

#[inline]
fn at(img: &[u8], w: usize, h: usize, x: isize, y: isize) -> bool {
    x >= 0
        && y >= 0
        && (x as usize) < w
        && (y as usize) < h
        && img[y as usize * w + x as usize] != 0
}

#[inline]
fn deletable(img: &[u8], w: usize, h: usize, x: usize, y: usize, sub: usize) -> bool {
    let (x, y) = (x as isize, y as isize);
    // Image v grows downwards: north is y − 1.
    let n = [
        at(img, w, h, x + 1, y),     // x1 E
        at(img, w, h, x + 1, y - 1), // x2 NE
        at(img, w, h, x, y - 1),     // x3 N
        at(img, w, h, x - 1, y - 1), // x4 NW
        at(img, w, h, x - 1, y),     // x5 W
        at(img, w, h, x - 1, y + 1), // x6 SW
        at(img, w, h, x, y + 1),     // x7 S
        at(img, w, h, x + 1, y + 1), // x8 SE
    ];
    // xi(k) = x_k for k = 1..9 (x9 = x1).
    let xi = |k: usize| n[(k - 1) % 8];
    let c: u32 = (1..=4)
        .map(|i| u32::from(!xi(2 * i - 1) && (xi(2 * i) || xi(2 * i + 1))))
        .sum();
    if c != 1 {
        return false;
    }
    let n1: u32 = (1..=4).map(|k| u32::from(xi(2 * k - 1) || xi(2 * k))).sum();
    let n2: u32 = (1..=4).map(|k| u32::from(xi(2 * k) || xi(2 * k + 1))).sum();
    let nn = n1.min(n2);
    if !(2..=3).contains(&nn) {
        return false;
    }
    let m = if sub == 0 {
        (xi(2) || xi(3) || !xi(8)) && xi(1)
    } else {
        (xi(6) || xi(7) || !xi(4)) && xi(5)
    };
    !m
}

#[cfg(test)]
mod tests {
    use super::*;

    fn count(img: &[u8]) -> usize {
        img.iter().filter(|&&v| v != 0).count()
    }

    #[test]
    fn thick_bar_becomes_a_thin_line() {
        let (w, h) = (40, 15);
        let mut img = vec![0u8; w * h];
        for y in 4..11 {
            for x in 5..35 {
                img[y * w + x] = 255;
            }
        }
        let mut marks = vec![0u8; w * h];
        guo_hall(&mut img, w, h, &mut marks, 100);
        // One pixel per column, roughly along the middle row.
        for x in 9..31 {
            let col: Vec<usize> = (0..h).filter(|&y| img[y * w + x] != 0).collect();
            assert_eq!(col.len(), 1, "column {x}: {col:?}");
            assert!((6..=8).contains(&col[0]));
        }
        assert!(count(&img) < 40);
    }

    #[test]
    fn cross_keeps_its_junction_and_connectivity() {
        let (w, h) = (41, 41);
        let mut img = vec![0u8; w * h];
        for y in 0..h {
            for x in 0..w {
                if (18..23).contains(&x) && (3..38).contains(&y)
                    || (18..23).contains(&y) && (3..38).contains(&x)
                {
                    img[y * w + x] = 1;
                }
            }
        }
        let mut marks = vec![0u8; w * h];
        guo_hall(&mut img, w, h, &mut marks, 100);
        assert!(img[20 * w + 20] != 0 || img[20 * w + 21] != 0 || img[21 * w + 20] != 0);
        assert!(count(&img) > 50 && count(&img) < 80, "{}", count(&img));
    }

    #[test]
    fn odd_input_does_not_panic() {
        let mut marks = vec![0u8; 4];
        assert_eq!(guo_hall(&mut [], 0, 0, &mut marks, 10), 0);
        let mut img = vec![1u8; 4];
        guo_hall(&mut img, 2, 2, &mut marks, 10);
        let mut img = vec![1u8; 3];
        assert_eq!(guo_hall(&mut img, 2, 2, &mut marks, 10), 0);
    }
}
