//! Small-regime fallback: the cross as four dark spokes on the grey image.
//!
//! The paper's small-regime test (closing, then four similar background areas inside the ring;
//! [`super::cross::confirm_small`]) works on the binary image. Where the edge of a structure's
//! shadow crosses the pattern, the adaptive threshold marks a dark line along the edge's dark
//! side: it cuts the quadrants into more pieces of any size, and the count fails. The grey image
//! still shows the cross: sampled around the ellipse inside the ring, the bars are four narrow
//! dips, while a shadow's edge is a step (dark on one side, not on both).
//!
//! Test: the profile around the ellipse (mean over three normalised radii inside the ring, 72
//! angles of the ellipse parameter, which is uniform in the pattern's plane under the affine
//! approximation of a small ring) → each angle's dip depth, the lower of the brightest levels
//! 20°–50° to either side minus its own level → the four deepest local dips must be deep (by
//! grey levels and relative to the local white), a fifth much shallower, and they must form two
//! lines through the centre (opposite dips 180° ± 15° apart, the lines ≥ `min_cross_angle_deg`
//! apart), with the centre dark.

use super::candidates::bilinear as sample;
use super::ellipse::Ellipse;
use super::DetectorConfig;

/// Angles sampled around the ellipse.
const ANGLES: usize = 72;
/// Normalised radii sampled (the bars reach 0.76, the ring's inner edge is at 0.8).
const RADII: [f64; 3] = [0.3, 0.45, 0.6];
/// The white beside a dip is sought this far to either side, in samples (20°–50°).
const SIDE: std::ops::RangeInclusive<usize> = 4..=10;
/// A dip must be this deep relative to the white beside it.
const MIN_RELATIVE_DEPTH: f64 = 0.25;
/// The fifth-deepest dip must be shallower than this part of the fourth.
const MAX_FIFTH: f64 = 0.5;
/// Opposite dips are 180° apart within this, degrees.
const OPPOSITE_TOLERANCE_DEG: f64 = 15.0;

/// Centre and confidence if the ring `outer` holds four dark spokes of a cross.
pub(crate) fn confirm_spokes(
    gray: &[u8],
    w: usize,
    h: usize,
    outer: &Ellipse,
    cfg: &DetectorConfig,
) -> Option<(f64, [f64; 2])> {
    let (s, c) = outer.angle.sin_cos();
    let [a, b] = outer.semi_axes;
    let at = |t: f64, r: f64| {
        let (x, y) = (a * r * t.cos(), b * r * t.sin());
        [
            outer.centre[0] + c * x - s * y,
            outer.centre[1] + s * x + c * y,
        ]
    };
    let mut profile = [0.0; ANGLES];
    for (k, p) in profile.iter_mut().enumerate() {
        let t = std::f64::consts::TAU * k as f64 / ANGLES as f64;
        let mut sum = 0.0;
        for r in RADII {
            sum += sample(gray, w, h, at(t, r))?;
        }
        *p = sum / RADII.len() as f64;
    }
    let centre = sample(gray, w, h, outer.centre)?;
    // Dip depth of each angle, relative and in grey levels.
    let mut depth = [0.0; ANGLES];
    let mut white = [0.0; ANGLES];
    for k in 0..ANGLES {
        let side = |sign: isize| {
            SIDE.map(|d| {
                profile[(k as isize + sign * d as isize).rem_euclid(ANGLES as isize) as usize]
            })
            .fold(f64::MIN, f64::max)
        };
        white[k] = side(-1).min(side(1));
        depth[k] = white[k] - profile[k];
    }
    // Local dips (deepest within ±2 samples), deepest first: the four and the fifth.
    let mut dips = [(0.0f64, 0usize); 5];
    let mut found = 0usize;
    for k in 0..ANGLES {
        let d = depth[k];
        let local =
            (1..=2).all(|o| d >= depth[(k + o) % ANGLES] && d > depth[(k + ANGLES - o) % ANGLES]);
        if !(local && d > 0.0) {
            continue;
        }
        let at = dips[..found.min(5)].partition_point(|&(e, _)| e >= d);
        if at < 5 {
            dips.copy_within(at..4, at + 1);
            dips[at] = (d, k);
            found = (found + 1).min(5);
        }
    }
    if found < 4 {
        return None;
    }
    let fourth = dips[3];
    let deep =
        |(d, k): (f64, usize)| d >= cfg.min_ring_contrast_dn && d >= MIN_RELATIVE_DEPTH * white[k];
    if !dips[..4].iter().all(|&dip| deep(dip)) {
        return None;
    }
    if found == 5 && dips[4].0 >= MAX_FIFTH * fourth.0 {
        return None;
    }
    // Two lines through the centre.
    let mut angles = [0.0f64; 4];
    for (a, &(_, k)) in angles.iter_mut().zip(&dips[..4]) {
        *a = 360.0 * k as f64 / ANGLES as f64;
    }
    angles.sort_by(f64::total_cmp);
    let off = |x: f64, y: f64| ((y - x) - 180.0).abs();
    let e1 = off(angles[0], angles[2]);
    let e2 = off(angles[1], angles[3]);
    let between = angles[1] - angles[0];
    let min_angle = cfg.min_cross_angle_deg;
    if e1 > OPPOSITE_TOLERANCE_DEG
        || e2 > OPPOSITE_TOLERANCE_DEG
        || !(min_angle..=180.0 - min_angle).contains(&between)
    {
        return None;
    }
    // The bars cross at the centre: no brighter than the dips.
    let dip_level = dips[..4].iter().map(|&(_, k)| profile[k]).sum::<f64>() / 4.0;
    let mean_depth = dips[..4].iter().map(|&(d, _)| d).sum::<f64>() / 4.0;
    if centre > dip_level + 0.5 * mean_depth {
        return None;
    }
    let confidence = (1.0 - e1.max(e2) / (2.0 * OPPOSITE_TOLERANCE_DEG)) * (fourth.0 / dips[0].0);
    Some((confidence.clamp(0.0, 1.0), outer.centre))
}

#[cfg(test)]
mod tests {
    use super::*;

    const W: usize = 64;
    const H: usize = 64;
    const R: f64 = 12.0;

    /// A small pattern (ring of outer radius `R` px about (32, 32), and a cross if `cross`),
    /// antialiased by 4 × 4 supersampling, with everything at x < `shadow_x` at 40 % brightness.
    fn pattern(cross: bool, shadow_x: f64) -> Vec<u8> {
        let mut img = vec![0u8; W * H];
        for (i, px) in img.iter_mut().enumerate() {
            let mut sum = 0.0;
            for sy in 0..4 {
                for sx in 0..4 {
                    let x = (i % W) as f64 + (sx as f64 + 0.5) / 4.0 - 32.5;
                    let y = (i / W) as f64 + (sy as f64 + 0.5) / 4.0 - 32.5;
                    let r = x.hypot(y) / R;
                    // Bars along the diagonals, 0.2 of the radius wide, to 0.76.
                    let (u, v) = ((x + y) / 2f64.sqrt(), (x - y) / 2f64.sqrt());
                    let bar = cross && r < 0.76 && (u.abs() < 0.1 * R || v.abs() < 0.1 * R);
                    let dark = (0.8..1.0).contains(&r) || bar;
                    let level = if dark { 25.0 } else { 220.0 };
                    sum += if x + 32.5 < shadow_x {
                        0.4 * level
                    } else {
                        level
                    };
                }
            }
            *px = (sum / 16.0) as u8;
        }
        img
    }

    const RING: Ellipse = Ellipse {
        centre: [32.0, 32.0],
        semi_axes: [R, R],
        angle: 0.0,
    };

    #[test]
    fn four_spokes_are_found_across_a_shadow_edge() {
        let cfg = DetectorConfig::default();
        for shadow_x in [0.0, 27.0, 35.0] {
            let (conf, centre) = confirm_spokes(&pattern(true, shadow_x), W, H, &RING, &cfg)
                .unwrap_or_else(|| panic!("shadow edge at x = {shadow_x}"));
            assert!(conf > 0.3, "{conf}");
            assert_eq!(centre, RING.centre);
        }
    }

    #[test]
    fn a_ring_without_a_cross_has_no_spokes() {
        let cfg = DetectorConfig::default();
        for shadow_x in [0.0, 27.0, 35.0] {
            assert!(confirm_spokes(&pattern(false, shadow_x), W, H, &RING, &cfg).is_none());
        }
        // Nor has a ring clipped by the image border.
        let off = Ellipse {
            centre: [5.0, 32.0],
            ..RING
        };
        assert!(confirm_spokes(&pattern(true, 0.0), W, H, &off, &cfg).is_none());
    }
}
