//! Which cells of a uniform grid over the ground hold something (road blocks, distractor bins), as
//! a summed-area table, so "is anything in this rectangle?" costs four reads whatever its size.
//! The renderer asks it once per pixel tile with a bound on the tile's ground footprint.

/// Occupied cells of an `nx` × `ny` grid of square cells from (x0, y0).
#[derive(Debug, Clone)]
pub struct Occupancy {
    x0: f32,
    y0: f32,
    inv_cell: f32,
    nx: usize,
    ny: usize,
    /// (nx + 1) × (ny + 1), row-major: entry (i, j) counts the occupied cells with column < i
    /// and row < j.
    sat: Vec<u32>,
}

impl Occupancy {
    /// The grid of `nx` × `ny` cells of side `cell` from (x0, y0); `occupied(i, j)` tells whether
    /// cell (column i, row j) holds anything.
    pub fn new(
        x0: f32,
        y0: f32,
        cell: f32,
        nx: usize,
        ny: usize,
        occupied: impl Fn(usize, usize) -> bool,
    ) -> Self {
        let mut sat = vec![0u32; (nx + 1) * (ny + 1)];
        for j in 0..ny {
            let mut row = 0u32;
            for i in 0..nx {
                row += u32::from(occupied(i, j));
                sat[(j + 1) * (nx + 1) + i + 1] = sat[j * (nx + 1) + i + 1] + row;
            }
        }
        Occupancy {
            x0,
            y0,
            inv_cell: 1.0 / cell,
            nx,
            ny,
            sat,
        }
    }

    /// The cells [lo, hi) along one axis that the interval [a, b] (relative to the grid's
    /// origin, m) touches; `None` when it misses the grid or is not a finite interval.
    #[inline]
    fn span(&self, a: f32, b: f32, n: usize) -> Option<(usize, usize)> {
        let (a, b) = (a * self.inv_cell, b * self.inv_cell);
        if !(n > 0 && b >= 0.0 && a < n as f32) {
            return None;
        }
        // In range now: a < n and b ≥ 0, so the clamped values convert exactly.
        let lo = a.max(0.0) as usize;
        let hi = b.min(n as f32 - 0.5) as usize + 1;
        (lo < hi).then_some((lo, hi))
    }

    /// Whether any occupied cell meets the rectangle [xmin, xmax] × [ymin, ymax] (m).
    #[inline]
    pub fn any_in(&self, xmin: f32, xmax: f32, ymin: f32, ymax: f32) -> bool {
        let Some((i0, i1)) = self.span(xmin - self.x0, xmax - self.x0, self.nx) else {
            return false;
        };
        let Some((j0, j1)) = self.span(ymin - self.y0, ymax - self.y0, self.ny) else {
            return false;
        };
        let w = self.nx + 1;
        let count = self.sat[j1 * w + i1] + self.sat[j0 * w + i0]
            - self.sat[j0 * w + i1]
            - self.sat[j1 * w + i0];
        count > 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rectangles_find_exactly_the_occupied_cells() {
        // 10 × 6 cells of 2 m from (−4, 1); occupied: (3, 2) and (9, 5).
        let occ = Occupancy::new(-4.0, 1.0, 2.0, 10, 6, |i, j| {
            (i, j) == (3, 2) || (i, j) == (9, 5)
        });
        // Cell (3, 2) spans x ∈ [2, 4), y ∈ [5, 7).
        assert!(occ.any_in(2.5, 2.6, 5.5, 5.6));
        assert!(occ.any_in(-100.0, 100.0, -100.0, 100.0));
        assert!(occ.any_in(3.9, 10.0, 6.9, 8.0));
        assert!(!occ.any_in(4.1, 10.0, 5.0, 6.0));
        assert!(!occ.any_in(-4.0, 1.9, 1.0, 12.0));
        // Cell (9, 5): x ∈ [14, 16), y ∈ [11, 13); beyond the grid nothing.
        assert!(occ.any_in(15.0, 1e9, 12.0, 1e9));
        assert!(!occ.any_in(16.5, 1e9, 12.0, 1e9));
        assert!(!occ.any_in(f32::NAN, 1.0, 0.0, 1.0));
        assert!(!occ.any_in(-10.0, -5.0, 0.0, 100.0));
        let empty = Occupancy::new(0.0, 0.0, 1.0, 0, 0, |_, _| true);
        assert!(!empty.any_in(-1.0, 1.0, -1.0, 1.0));
    }
}
