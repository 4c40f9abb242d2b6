//! Signed distance functions (negative inside, metres) of the painted shapes, and their
//! analytic antialiasing: a pixel whose footprint on the surface is `w` metres wide is covered by
//! a shape to the fraction clamp(½ − sdf / w, 0, 1) (a box filter across a straight edge).

use super::config::PatternConfig;

/// 1/√2.
const FRAC_1_SQRT_2: f32 = std::f32::consts::FRAC_1_SQRT_2;

/// Coverage of a shape with signed distance `sdf` for a footprint `w` (> 0) metres wide.
#[inline]
pub fn coverage(sdf: f32, w: f32) -> f32 {
    (0.5 - sdf / w).clamp(0.0, 1.0)
}

/// [`coverage`] for a footprint given by its reciprocal `inv_w` (one division shared by several
/// shapes).
#[inline(always)]
pub fn coverage_inv(sdf: f32, inv_w: f32) -> f32 {
    (0.5 - sdf * inv_w).clamp(0.0, 1.0)
}

/// An axis-aligned box of half-sizes (hu, hv) centred at the origin (exact inside and along the
/// edges, the max-norm approximation beyond the corners).
#[inline]
pub fn sdf_box(u: f32, v: f32, hu: f32, hv: f32) -> f32 {
    (u.abs() - hu).max(v.abs() - hv)
}

/// A ring of centre-line radius `r_mid` and half-width `hw`.
#[inline]
pub fn sdf_ring(u: f32, v: f32, r_mid: f32, hw: f32) -> f32 {
    ((u * u + v * v).sqrt() - r_mid).abs() - hw
}

/// The landing pattern's dimensions as the shading code uses them (half sizes), m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatternDims {
    /// Half the side of the white square.
    pub half_square: f32,
    /// Half the side of the square inside the black border.
    pub half_inner: f32,
    /// Radius of the ring's centre line.
    pub ring_mid: f32,
    /// Half the ring's width.
    pub ring_half_width: f32,
    /// Half the length of a bar of the "X".
    pub bar_half_length: f32,
    /// Half the width of a bar.
    pub bar_half_width: f32,
    /// Reflectance of the white.
    pub white: f32,
    /// Reflectance of the black.
    pub black: f32,
}

impl PatternDims {
    /// From the configuration, scaled by `scale` (1: as configured).
    pub fn new(c: &PatternConfig, scale: f64) -> Self {
        let s = scale as f32;
        PatternDims {
            half_square: 0.5 * c.square_m as f32 * s,
            half_inner: (0.5 * c.square_m - c.border_m) as f32 * s,
            ring_mid: 0.5 * (c.ring_outer_diameter_m - c.ring_width_m) as f32 * s,
            ring_half_width: 0.5 * c.ring_width_m as f32 * s,
            bar_half_length: 0.5 * c.cross_length_m as f32 * s,
            bar_half_width: 0.5 * c.cross_width_m as f32 * s,
            white: c.white_albedo as f32,
            black: c.black_albedo as f32,
        }
    }

    /// Signed distance to the union of the black marks (border, ring, X along the diagonals).
    #[inline(always)]
    pub fn sdf_black(&self, u: f32, v: f32) -> f32 {
        let m = u.abs().max(v.abs());
        let border = self.half_inner - m;
        let ring = sdf_ring(u, v, self.ring_mid, self.ring_half_width);
        let (a, b) = ((u + v) * FRAC_1_SQRT_2, (u - v) * FRAC_1_SQRT_2);
        let bar1 = sdf_box(a, b, self.bar_half_length, self.bar_half_width);
        let bar2 = sdf_box(b, a, self.bar_half_length, self.bar_half_width);
        border.min(ring).min(bar1).min(bar2)
    }

    /// Reflectance at pattern coordinates (u, v) (m, from its centre, along its sides) over a
    /// background of reflectance `background`, for a footprint `w` m.
    #[inline]
    pub fn albedo(&self, u: f32, v: f32, w: f32, background: f32) -> f32 {
        let square = coverage(sdf_box(u, v, self.half_square, self.half_square), w);
        if square <= 0.0 {
            return background;
        }
        let ink = coverage(self.sdf_black(u, v), w);
        let face = self.white + (self.black - self.white) * ink;
        background + (face - background) * square
    }

    /// [`PatternDims::albedo`] without the early exit outside the square (the same value), so a
    /// batch of them vectorises.
    #[inline(always)]
    pub fn albedo_blend(&self, u: f32, v: f32, w: f32, background: f32) -> f32 {
        let square = coverage(sdf_box(u, v, self.half_square, self.half_square), w);
        let ink = coverage(self.sdf_black(u, v), w);
        let face = self.white + (self.black - self.white) * ink;
        let blended = background + (face - background) * square;
        if square <= 0.0 {
            background
        } else {
            blended
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mbzirc_pattern_is_black_and_white_where_it_should_be() {
        let d = PatternDims::new(&PatternConfig::default(), 1.0);
        let w = 1e-4;
        let at = |u: f32, v: f32| (d.albedo(u, v, w, 0.3) * 1e4).round() / 1e4;
        let (white, black) = (0.85, 0.05);
        assert_eq!(at(0.0, 0.0), black); // crossing of the X
        assert_eq!(at(0.2, 0.2), black); // on a diagonal bar
        assert_eq!(at(0.2, -0.2), black); // on the other
        assert_eq!(at(0.2, 0.0), white); // between the bars, inside the ring
        assert_eq!(at(0.45, 0.0), black); // on the ring
        assert_eq!(at(0.6, 0.0), white); // between ring and border
        assert_eq!(at(0.7, 0.0), black); // border
        assert_eq!(at(0.0, -0.7), black);
        assert_eq!(at(0.8, 0.0), 0.3); // roof
                                       // Tip of a bar: 0.38 m from the centre along the diagonal, inside the ring (0.40).
        let t = 0.37 * FRAC_1_SQRT_2;
        assert_eq!(at(t, t), black);
        let t = 0.39 * FRAC_1_SQRT_2;
        assert_eq!(at(t, t), white);
        // Edges are blended over the footprint.
        let half = d.albedo(0.65, 0.0, 0.02, 0.3);
        assert!((half - 0.5 * (white + black)).abs() < 1e-3, "{half}");
    }
}
