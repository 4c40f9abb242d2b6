//! The ring's outer edge to sub-pixel accuracy on the grey image.
//!
//! The contour a ring candidate is fitted to runs through the centres of the outermost pixels the
//! adaptive threshold marks dark, and on a blurred edge the threshold (`offset` below the local
//! mean) marks dark only the darker part of the ramp: the fitted ellipse lies 1–1.5 px inside the
//! ring's edge, its axes 2–3 px short. On a 20 px ring that is over 10 % (the public MBZIRC set's
//! annotations are the edge itself), and the ring's size is the localizer's range cross-check.
//! Along normals of the fitted ellipse the grey profile crosses half-way between the ring's dark
//! band and the white gap outside it at the edge; an ellipse fitted to those crossings replaces
//! the contour's when it agrees with it.

use super::candidates::bilinear;
use super::ellipse::{fit_ellipse, Ellipse};

/// Normals sampled around the ellipse.
const NORMALS: usize = 64;
/// Step along a normal, px.
const STEP_PX: f64 = 0.25;
/// Samples along a normal at most (±4 px).
const MAX_SAMPLES: usize = 33;

/// The pattern's radial layout around the ring's outer edge, as fractions of its radius.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RingLayout {
    /// Inner over outer ring radius.
    pub inner_ratio: f64,
    /// Half the square's side over the ring's outer radius (where the white gap ends).
    pub square_ratio: f64,
}

/// The outer edge of the ring `outer` (an ellipse near it, from a contour) refined on `gray`:
/// `None` when too few normals show the dark-to-white step of at least `min_contrast_dn` grey
/// levels, or when the refit moves the centre by more than a pixel plus a tenth of the
/// semi-minor axis or changes an axis by more than 15 % (then the contour's ellipse stands).
pub(crate) fn refine_outer_edge(
    gray: &[u8],
    w: usize,
    h: usize,
    outer: &Ellipse,
    layout: RingLayout,
    min_contrast_dn: f64,
) -> Option<Ellipse> {
    let [a, b] = outer.semi_axes;
    if !(a.is_finite() && b.is_finite() && b > 1.0) {
        return None;
    }
    let (sin, cos) = outer.angle.sin_cos();
    let mut edge = [[0.0f64; 2]; NORMALS];
    let (mut found, mut in_image) = (0usize, 0usize);
    let mut profile = [0.0f64; MAX_SAMPLES];
    for k in 0..NORMALS {
        let t = std::f64::consts::TAU * k as f64 / NORMALS as f64;
        let p = outer.point_at(t);
        // The outward normal: the gradient of (x/a)² + (y/b)² in the ellipse's frame, rotated.
        let (nx, ny) = (t.cos() / a, t.sin() / b);
        let norm = nx.hypot(ny);
        let n = [(cos * nx - sin * ny) / norm, (sin * nx + cos * ny) / norm];
        // The ring's band inside the edge and the white gap outside it, along this normal.
        let r = (p[0] - outer.centre[0]).hypot(p[1] - outer.centre[1]);
        let inside = ((1.0 - layout.inner_ratio) * r).clamp(1.0, 4.0);
        let outside = (0.8 * (layout.square_ratio - 1.0) * r).clamp(1.5, 4.0);
        let first = -(inside / STEP_PX).floor() as i32;
        let last = (outside / STEP_PX).floor() as i32;
        let mut len = 0usize;
        let mut whole = true;
        for i in first..=last {
            let s = f64::from(i) * STEP_PX;
            match bilinear(gray, w, h, [p[0] + s * n[0], p[1] + s * n[1]]) {
                Some(g) if len < MAX_SAMPLES => {
                    profile[len] = g;
                    len += 1;
                }
                _ => {
                    whole = false;
                    break;
                }
            }
        }
        if !whole {
            continue;
        }
        in_image += 1;
        let samples = &profile[..len];
        let zero = (-first) as usize;
        // Darkest point in the ring's band (up to half a pixel past the contour), brightest out.
        let band_end = (zero + 2).min(len);
        let Some((dark_at, dark)) = samples[..band_end]
            .iter()
            .copied()
            .enumerate()
            .min_by(|x, y| x.1.total_cmp(&y.1))
        else {
            continue;
        };
        let bright = samples[zero..].iter().copied().fold(f64::MIN, f64::max);
        if bright - dark < min_contrast_dn {
            continue;
        }
        let half = 0.5 * (dark + bright);
        let Some(j) = (dark_at + 1..len).find(|&j| samples[j] >= half) else {
            continue;
        };
        let (g0, g1) = (samples[j - 1], samples[j]);
        let frac = if g1 > g0 {
            (half - g0) / (g1 - g0)
        } else {
            0.0
        };
        let s = (f64::from(first) + (j - 1) as f64 + frac) * STEP_PX;
        edge[found] = [p[0] + s * n[0], p[1] + s * n[1]];
        found += 1;
    }
    if found < 24 || 4 * found < 3 * in_image {
        return None;
    }
    let fit = fit_ellipse(edge[..found].iter().copied())?.ellipse;
    let moved = (fit.centre[0] - outer.centre[0]).hypot(fit.centre[1] - outer.centre[1]);
    let ratio = |i: usize| fit.semi_axes[i] / outer.semi_axes[i];
    let agrees = moved <= 1.0 + 0.1 * b && (0.85..=1.15).contains(&ratio(0)) && {
        (0.85..=1.15).contains(&ratio(1))
    };
    agrees.then_some(fit)
}

#[cfg(test)]
mod tests {
    use super::*;

    const LAYOUT: RingLayout = RingLayout {
        inner_ratio: 0.8,
        square_ratio: 1.5,
    };

    /// A ring (dark 40 between the radii) on white 220, blurred by averaging `blur` × `blur`
    /// sub-samples per pixel over a box of `blur_px`.
    fn ring_image(w: usize, h: usize, e: &Ellipse, blur_px: f64) -> Vec<u8> {
        let inner = e.scaled(LAYOUT.inner_ratio);
        let mut img = vec![0u8; w * h];
        let n = 8;
        for v in 0..h {
            for u in 0..w {
                let mut sum = 0.0;
                for i in 0..n {
                    for j in 0..n {
                        let du = (i as f64 + 0.5) / n as f64 - 0.5;
                        let dv = (j as f64 + 0.5) / n as f64 - 0.5;
                        let p = [u as f64 + du * blur_px, v as f64 + dv * blur_px];
                        let in_ring =
                            e.normalized_radius(p) <= 1.0 && inner.normalized_radius(p) > 1.0;
                        sum += if in_ring { 40.0 } else { 220.0 };
                    }
                }
                img[v * w + u] = (sum / (n * n) as f64).round() as u8;
            }
        }
        img
    }

    #[test]
    fn a_contour_ellipse_inside_the_edge_moves_out_to_it() {
        let truth = Ellipse {
            centre: [60.3, 48.7],
            semi_axes: [18.0, 11.0],
            angle: 0.4,
        };
        for blur in [1.0, 2.5] {
            let img = ring_image(120, 100, &truth, blur);
            let contour = Ellipse {
                semi_axes: [16.8, 9.8],
                ..truth
            };
            let r = refine_outer_edge(&img, 120, 100, &contour, LAYOUT, 20.0).unwrap();
            for i in 0..2 {
                assert!(
                    (r.semi_axes[i] - truth.semi_axes[i]).abs() < 0.25,
                    "blur {blur}: {:?} vs {:?}",
                    r.semi_axes,
                    truth.semi_axes
                );
                assert!(
                    (r.centre[i] - truth.centre[i]).abs() < 0.15,
                    "{:?}",
                    r.centre
                );
            }
        }
    }

    #[test]
    fn no_edge_or_a_disagreeing_one_leaves_the_contour() {
        let e = Ellipse {
            centre: [50.0, 50.0],
            semi_axes: [20.0, 14.0],
            angle: 0.0,
        };
        let flat = vec![128u8; 100 * 100];
        assert!(refine_outer_edge(&flat, 100, 100, &e, LAYOUT, 20.0).is_none());
        // A ring half again as large: the step found along the normals is not this ellipse's.
        let img = ring_image(100, 100, &e.scaled(1.3), 1.0);
        assert!(refine_outer_edge(&img, 100, 100, &e, LAYOUT, 20.0).is_none());
        // Degenerate input.
        let bad = Ellipse {
            semi_axes: [f64::NAN, 3.0],
            ..e
        };
        assert!(refine_outer_edge(&img, 100, 100, &bad, LAYOUT, 20.0).is_none());
    }
}
