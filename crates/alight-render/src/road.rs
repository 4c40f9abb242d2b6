//! The road's distance field: the distance from the track's centre line at the nodes of a sparse
//! grid (0.1 m spacing, allocated only in blocks near the road), built once from a dense polyline
//! of `Track::point`; a pixel reads it with one bilinear lookup instead of projecting onto the
//! track. Distances beyond the stamped radius read as "far".

use super::fastmath::{floor_small, small_int};
use super::lane::Lane;
use super::occupancy::Occupancy;
use super::texture::MAX_BATCH;
use alight_msgs::road::Track;

/// Bound on |field − distance to the polyline| anywhere the field is read: the bilinear blend
/// of node values, each within 0.5 mm (rounding) of the distance, at a mean distance of at most
/// H/√2 from the point (the distance is 1-Lipschitz), m.
pub const FIELD_ERROR_M: f32 = H * std::f32::consts::FRAC_1_SQRT_2 + 1e-3;
/// Diagonal of a grid cell, m: a point whose field reads far has a node beyond the stamped
/// radius this close.
pub const H_DIAGONAL: f32 = H * std::f32::consts::SQRT_2;
/// Grid spacing, m. The distance field is almost linear across a line, so bilinear
/// interpolation errs by ≈ h²/(8R) (0.08 mm on a 16 m radius).
const H: f32 = 0.1;
/// Nodes per block side, plus one shared with the next block so bilinear reads stay in a block.
const B: usize = 32;
const BN: usize = B + 1;
/// Stored value meaning "farther than the stamped radius".
const FAR: u16 = u16::MAX;
/// Polyline step along the track, m (chord sagitta 0.5 mm on a 16 m radius).
const STEP: f64 = 0.25;
/// The block of the empty cells: far everywhere.
const EMPTY: u32 = 0;
/// At most this many blocks (≈ 2 kB each): 64 MB.
const MAX_BLOCKS: usize = 32_768;

/// Sparse distance-to-centre-line grid.
#[derive(Debug, Clone)]
pub struct RoadField {
    x0: f32,
    y0: f32,
    blocks_x: usize,
    blocks_y: usize,
    /// Block index per block cell, [`EMPTY`] (the all-far block) when empty; rows
    /// `1 << row_bits` cells apart (a power of two, so that a cell's index needs no
    /// multiplication).
    index: Vec<u32>,
    /// log₂ of the index's row stride (≥ `blocks_x`).
    row_bits: u32,
    /// BN × BN distances in millimetres per block, block [`EMPTY`] all far, stored as pairs:
    /// entry `i` holds node `i`'s distance in its low 16 bits and node `i + 1`'s in its high
    /// bits, so that a bilinear read is two 4-byte reads, and a batch's reads two gathers.
    pairs: Vec<u32>,
    /// The non-empty blocks.
    occupancy: Occupancy,
    /// The stamped radius, m: beyond it the field reads as far.
    radius: f32,
}

impl RoadField {
    /// Stamp every node within `radius_m` of the track. `None` if the road is too large for the
    /// block budget.
    pub fn new(track: &Track, radius_m: f64) -> Option<Self> {
        let n = ((track.length() / STEP).ceil() as usize).max(1);
        let pts: Vec<(f64, f64)> = (0..=n)
            .map(|i| {
                let p = track.point(track.length() * i as f64 / n as f64);
                (p.x, p.y)
            })
            .collect();
        let (mut xmin, mut ymin, mut xmax, mut ymax) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for &(x, y) in &pts {
            if !(x.is_finite() && y.is_finite()) {
                return None;
            }
            xmin = xmin.min(x);
            ymin = ymin.min(y);
            xmax = xmax.max(x);
            ymax = ymax.max(y);
        }
        let r = radius_m;
        let (x0, y0) = (xmin - r - 1.0, ymin - r - 1.0);
        let bsize = H as f64 * B as f64;
        let blocks_x = ((xmax + r + 1.0 - x0) / bsize).ceil() as usize + 1;
        let blocks_y = ((ymax + r + 1.0 - y0) / bsize).ceil() as usize + 1;
        if blocks_x.saturating_mul(blocks_y) > 64 * MAX_BLOCKS {
            return None;
        }
        let mut index = vec![u32::MAX; blocks_x * blocks_y];
        let mut dist: Vec<f32> = Vec::new();
        for w in pts.windows(2) {
            let ((ax, ay), (bx, by)) = (w[0], w[1]);
            let lo_x = ((ax.min(bx) - r - x0) / bsize).floor().max(0.0) as usize;
            let hi_x = (((ax.max(bx) + r - x0) / bsize).floor() as usize).min(blocks_x - 1);
            let lo_y = ((ay.min(by) - r - y0) / bsize).floor().max(0.0) as usize;
            let hi_y = (((ay.max(by) + r - y0) / bsize).floor() as usize).min(blocks_y - 1);
            let (dx, dy) = (bx - ax, by - ay);
            let len2 = (dx * dx + dy * dy).max(1e-18);
            for byi in lo_y..=hi_y {
                for bxi in lo_x..=hi_x {
                    let cell = byi * blocks_x + bxi;
                    if index[cell] == u32::MAX {
                        if dist.len() / (BN * BN) >= MAX_BLOCKS {
                            return None;
                        }
                        index[cell] = (dist.len() / (BN * BN)) as u32;
                        dist.resize(dist.len() + BN * BN, f32::INFINITY);
                    }
                    let base = index[cell] as usize * BN * BN;
                    let (ox, oy) = (x0 + bxi as f64 * bsize, y0 + byi as f64 * bsize);
                    for j in 0..BN {
                        let py = oy + j as f64 * H as f64;
                        if py < ay.min(by) - r || py > ay.max(by) + r {
                            continue;
                        }
                        for i in 0..BN {
                            let px = ox + i as f64 * H as f64;
                            let u = (((px - ax) * dx + (py - ay) * dy) / len2).clamp(0.0, 1.0);
                            let (ex, ey) = (px - ax - u * dx, py - ay - u * dy);
                            let d = (ex * ex + ey * ey).sqrt() as f32;
                            let slot = &mut dist[base + j * BN + i];
                            if d < *slot {
                                *slot = d;
                            }
                        }
                    }
                }
            }
        }
        // Block 0 reads far everywhere: the empty cells point to it, so a read needs no test.
        let mut data = vec![FAR; BN * BN];
        data.extend(dist.iter().map(|&d| {
            if d as f64 <= r {
                (d * 1000.0).round() as u16
            } else {
                FAR
            }
        }));
        let pairs = data
            .iter()
            .zip(data.iter().skip(1).chain([&FAR]))
            .map(|(&lo, &hi)| u32::from(lo) | u32::from(hi) << 16)
            .collect();
        let occupancy = Occupancy::new(
            x0 as f32,
            y0 as f32,
            H * B as f32,
            blocks_x,
            blocks_y,
            |i, j| index[j * blocks_x + i] != u32::MAX,
        );
        let row_bits = blocks_x.next_power_of_two().trailing_zeros();
        let mut strided = vec![EMPTY; blocks_y << row_bits];
        for (row, cells) in strided
            .chunks_mut(1 << row_bits)
            .zip(index.chunks(blocks_x))
        {
            for (slot, &b) in row.iter_mut().zip(cells) {
                *slot = if b == u32::MAX { EMPTY } else { b + 1 };
            }
        }
        Some(RoadField {
            x0: x0 as f32,
            y0: y0 as f32,
            blocks_x,
            blocks_y,
            index: strided,
            row_bits,
            pairs,
            occupancy,
            radius: r as f32,
        })
    }

    /// The blocks that hold distances: [`RoadField::distance`] is `None` outside them.
    pub fn occupancy(&self) -> &Occupancy {
        &self.occupancy
    }

    /// The stamped radius, m: [`RoadField::distance`] is `None` where the centre line is farther.
    pub fn radius(&self) -> f32 {
        self.radius
    }

    /// Distance from the centre line at (x, y), m; `None` when farther than the stamped radius.
    #[inline(always)]
    pub fn distance(&self, x: f32, y: f32) -> Option<f32> {
        let gx = (x - self.x0) * (1.0 / H);
        let gy = (y - self.y0) * (1.0 / H);
        if !(gx >= 0.0 && gy >= 0.0) {
            return None;
        }
        let (ix, iy) = (gx as usize, gy as usize);
        let (bxi, byi) = (ix / B, iy / B);
        if bxi >= self.blocks_x || byi >= self.blocks_y {
            return None;
        }
        let b = self.index[(byi << self.row_bits) + bxi];
        if b == EMPTY {
            return None;
        }
        let (i, j) = (ix - bxi * B, iy - byi * B);
        let base = b as usize * BN * BN + j * BN + i;
        let ([d00, d10], [d01, d11]) = (split(self.pairs[base]), split(self.pairs[base + BN]));
        if d00 == FAR || d10 == FAR || d01 == FAR || d11 == FAR {
            return None;
        }
        let (fx, fy) = (gx - ix as f32, gy - iy as f32);
        let top = d00 as f32 + fx * (d10 as f32 - d00 as f32);
        let bottom = d01 as f32 + fx * (d11 as f32 - d01 as f32);
        Some((top + fy * (bottom - top)) * 1e-3)
    }

    /// [`RoadField::distance`] for up to [`MAX_BATCH`] points (`dist.len()` of them), working
    /// in `s`: `ok[k]` tells whether `dist[k]` holds a distance. The same values, computed in
    /// passes that vectorise (grid positions, far tests, interpolation) around the block and
    /// node reads.
    #[inline(always)]
    pub fn distance_batch(
        &self,
        x: &[f32],
        y: &[f32],
        dist: &mut [f32],
        ok: &mut [bool],
        s: &mut RoadScratch,
    ) {
        let n = dist.len().min(ok.len()).min(MAX_BATCH);
        let (x, y, dist, ok) = (&x[..n], &y[..n], &mut dist[..n], &mut ok[..n]);
        let (nx, ny) = ((self.blocks_x * B) as f32, (self.blocks_y * B) as f32);
        if !(nx < (1 << 22) as f32 && ny < (1 << 22) as f32) {
            // Beyond the range of the vectorising floor: one point at a time.
            for k in 0..n {
                let d = self.distance(x[k], y[k]);
                (dist[k], ok[k]) = (d.unwrap_or(0.0), d.is_some());
            }
            return;
        }
        let (inside, cell, node) = (&mut s.inside[..n], &mut s.cell[..n], &mut s.node[..n]);
        let (fx, fy) = (&mut s.fx[..n], &mut s.fy[..n]);
        for k in 0..n {
            let gx = (x[k] - self.x0) * (1.0 / H);
            let gy = (y[k] - self.y0) * (1.0 / H);
            // In the grid: the integer parts below blocks · B (NaN fails too).
            inside[k] = gx >= 0.0 && gy >= 0.0 && gx < nx && gy < ny;
            let (gx, gy) = if inside[k] { (gx, gy) } else { (0.0, 0.0) };
            let (ixf, iyf) = (floor_small(gx), floor_small(gy));
            (fx[k], fy[k]) = (gx - ixf, gy - iyf);
            let (ix, iy) = (small_int(ixf) as u32, small_int(iyf) as u32);
            let (bxi, byi) = (ix / B as u32, iy / B as u32);
            cell[k] = (byi << self.row_bits) + bxi;
            node[k] = (iy - byi * B as u32) * BN as u32 + (ix - bxi * B as u32);
        }
        // Branch-free reads: a point outside the grid or in an empty cell reads the all-far
        // block. The indices are valid by construction; clamping them to the tables (which
        // never changes one) lets the reads go without bounds checks, as gathers.
        let (Some(last_cell), Some(last_pair)) = (
            self.index.len().checked_sub(1),
            self.pairs.len().checked_sub(1),
        ) else {
            ok.fill(false);
            dist.fill(0.0);
            return;
        };
        let base = &mut s.base[..n];
        for k in 0..n {
            let b = self.index[(cell[k] as usize).min(last_cell)];
            let b = if inside[k] { b } else { EMPTY };
            base[k] = b * (BN * BN) as u32 + node[k];
        }
        let (top_pair, bottom_pair) = (&mut s.top_pair[..n], &mut s.bottom_pair[..n]);
        for k in 0..n {
            top_pair[k] = self.pairs[(base[k] as usize).min(last_pair)];
            bottom_pair[k] = self.pairs[(base[k] as usize + BN).min(last_pair)];
        }
        for k in 0..n {
            let ([d00, d10], [d01, d11]) = (split(top_pair[k]), split(bottom_pair[k]));
            ok[k] = d00 != FAR && d10 != FAR && d01 != FAR && d11 != FAR;
            let top = d00 as f32 + fx[k] * (d10 as f32 - d00 as f32);
            let bottom = d01 as f32 + fx[k] * (d11 as f32 - d01 as f32);
            dist[k] = (top + fy[k] * (bottom - top)) * 1e-3;
        }
    }
}

/// The working arrays of [`RoadField::distance_batch`], one entry per point.
#[derive(Debug, Clone, Default)]
pub struct RoadScratch {
    inside: Lane<bool>,
    cell: Lane<u32>,
    node: Lane<u32>,
    fx: Lane<f32>,
    fy: Lane<f32>,
    base: Lane<u32>,
    top_pair: Lane<u32>,
    bottom_pair: Lane<u32>,
}

/// The two node distances of a pair entry: (low, high).
#[inline(always)]
fn split(pair: u32) -> [u16; 2] {
    [(pair & 0xffff) as u16, (pair >> 16) as u16]
}

#[cfg(test)]
mod tests {
    use super::super::texture::BATCH;
    use super::*;

    #[test]
    fn distance_matches_the_track_projection() {
        let track = Track::mbzirc2017();
        let field = RoadField::new(&track, 3.0).expect("fits");
        let mut checked = 0;
        for k in 0..400 {
            let s = track.length() * k as f64 / 400.0;
            let p = track.point(s);
            let off = -2.4 + 4.8 * ((k * 37) % 100) as f64 / 100.0;
            // The field has a kink on the centre line, where bilinear reads round it off.
            if off.abs() < 0.2 {
                continue;
            }
            let (x, y) = (p.x - off * p.heading.sin(), p.y + off * p.heading.cos());
            // Skip the crossing at the origin, where the other straight is nearer.
            if x.hypot(y) < 5.0 {
                continue;
            }
            let d = field.distance(x as f32, y as f32).expect("near the road");
            assert!(
                (d as f64 - off.abs()).abs() < 0.005,
                "s {s} off {off} d {d}"
            );
            checked += 1;
        }
        assert!(checked > 250);
        assert!(field.distance(0.0, 10.0).is_none());
        assert!(field.distance(-1e4, 1e4).is_none());
        assert!(field.distance(f32::NAN, 0.0).is_none());
        // The batch reads the same, near the road, off it, outside the grid, at NaN.
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for k in 0..3000 {
            let p = track.point(track.length() * k as f64 / 3000.0);
            let off = -4.0 + 8.0 * ((k * 37) % 100) as f64 / 100.0;
            x.push((p.x - off * p.heading.sin()) as f32);
            y.push((p.y + off * p.heading.cos()) as f32);
        }
        x.extend([f32::NAN, -1e4, 1e9, 0.0]);
        y.extend([0.0, 1e4, 3.0, f32::INFINITY]);
        let (mut some, mut none) = (0, 0);
        for (xs, ys) in x.chunks(BATCH).zip(y.chunks(BATCH)) {
            let (mut dist, mut ok) = ([0.0; BATCH], [false; BATCH]);
            field.distance_batch(
                xs,
                ys,
                &mut dist[..xs.len()],
                &mut ok[..xs.len()],
                &mut RoadScratch::default(),
            );
            for k in 0..xs.len() {
                let expected = field.distance(xs[k], ys[k]);
                assert_eq!(expected, ok[k].then_some(dist[k]), "{} {}", xs[k], ys[k]);
                if ok[k] {
                    some += 1;
                } else {
                    none += 1;
                }
            }
        }
        assert!(some > 1000 && none > 100, "{some} {none}");
    }
}
