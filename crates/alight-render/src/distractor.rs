//! Distractors painted on the ground, binned in a uniform grid so a pixel tests only the few
//! whose bounding circle overlaps its cell.

use super::config::{DistractorConfig, DistractorKind, PatternConfig};
use super::lane::Lane;
use super::occupancy::Occupancy;
use super::pattern::{coverage, sdf_box, sdf_ring, PatternDims};
use super::scene::DistractorPart;
use super::texture::MAX_BATCH;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Side of a bin, m.
const CELL: f32 = 2.0;
/// At most this many bins.
const MAX_BINS: usize = 1 << 22;
/// At most this many distinct shapes are painted shape by shape over a batch of points
/// ([`Distractors::shade_batch`]); more, and the points are shaded one by one.
const MAX_LISTED: usize = 32;
/// With at most this many shapes, those a batch needs are found by scanning them all.
const MAX_SCANNED: usize = 64;
// A mask of u64 holds them.
const _: () = assert!(MAX_SCANNED <= 64);

/// One compiled distractor.
#[derive(Debug, Clone, Copy)]
struct Shape {
    kind: DistractorKind,
    cx: f32,
    cy: f32,
    cos: f32,
    sin: f32,
    /// Half the size.
    half: f32,
    /// Half the stroke width.
    half_stroke: f32,
    albedo: f32,
    /// The scaled pattern for [`DistractorKind::Pattern`].
    pattern: PatternDims,
    /// The bins that list it: columns `bins[0]..=bins[1]`, rows `bins[2]..=bins[3]` (set when
    /// binned).
    bins: [i32; 4],
}

/// A bound on a batch of ground points: the box (m) that holds them and their largest
/// footprint.
#[derive(Debug, Clone, Copy)]
struct Extent {
    x0: f32,
    x1: f32,
    y0: f32,
    y1: f32,
    w_max: f32,
}

impl Extent {
    /// The extent of the points `x`, `y` with footprints `w` (one pass that vectorises).
    #[inline]
    fn of(x: &[f32], y: &[f32], w: &[f32]) -> Self {
        let n = x.len().min(y.len()).min(w.len());
        let mut e = Extent {
            x0: f32::MAX,
            x1: f32::MIN,
            y0: f32::MAX,
            y1: f32::MIN,
            w_max: 0.0,
        };
        for k in 0..n {
            e.x0 = e.x0.min(x[k]);
            e.x1 = e.x1.max(x[k]);
            e.y0 = e.y0.min(y[k]);
            e.y1 = e.y1.max(y[k]);
            e.w_max = e.w_max.max(w[k]);
        }
        e
    }
}

impl Shape {
    /// Whether the shape paints none of the points within `e`: each is so far from its centre
    /// that the coverage is exactly 0. Every kind's signed distance is at least the max-norm
    /// of (u, v) less the larger half-size, hence at least d / √2 − that at a distance d, and
    /// the coverage is 0 where the distance is at least w / 2; a millimetre covers rounding.
    #[inline]
    fn misses(&self, e: &Extent) -> bool {
        let dx = (e.x0 - self.cx).max(self.cx - e.x1).max(0.0);
        let dy = (e.y0 - self.cy).max(self.cy - e.y1).max(0.0);
        let reach = self.reach(e.w_max);
        dx * dx + dy * dy >= reach * reach
    }

    /// The distance from the centre beyond which the shape paints nothing on points of
    /// footprint at most `w_max` (see [`Shape::misses`]).
    #[inline]
    fn reach(&self, w_max: f32) -> f32 {
        std::f32::consts::SQRT_2 * (self.half.max(self.half_stroke) + 0.5 * w_max) + 1e-3
    }

    /// Whether a bin of columns `cols` and rows `rows` lists the shape.
    #[inline]
    fn listed_in(&self, cols: (i32, i32), rows: (i32, i32)) -> bool {
        let [i0, i1, j0, j1] = self.bins;
        i0 <= cols.1 && i1 >= cols.0 && j0 <= rows.1 && j1 >= rows.0
    }

    /// Radius of a circle around the centre that contains the shape.
    fn radius(&self) -> f32 {
        self.half * std::f32::consts::SQRT_2 + self.half_stroke
    }

    /// Reflectance over a ground of reflectance `ground` at world (x, y), footprint `w`.
    #[inline]
    fn shade(&self, x: f32, y: f32, w: f32, ground: f32) -> f32 {
        let (dx, dy) = (x - self.cx, y - self.cy);
        let (u, v) = (
            dx * self.cos + dy * self.sin,
            -dx * self.sin + dy * self.cos,
        );
        let sdf = match self.kind {
            DistractorKind::Square => sdf_box(u, v, self.half, self.half),
            DistractorKind::Circle => (u * u + v * v).sqrt() - self.half,
            DistractorKind::Ring => sdf_ring(u, v, self.half - self.half_stroke, self.half_stroke),
            DistractorKind::Cross => sdf_box(u, v, self.half, self.half_stroke).min(sdf_box(
                u,
                v,
                self.half_stroke,
                self.half,
            )),
            DistractorKind::Line => sdf_box(u, v, self.half, self.half_stroke),
            DistractorKind::Pattern => return self.pattern.albedo(u, v, w, ground),
        };
        let c = coverage(sdf, w);
        ground + (self.albedo - ground) * c
    }
}

impl Shape {
    /// [`Shape::shade`] over points `x`, `y` with footprints `w`, updating the reflectances `a`
    /// in place: one loop per kind, so that each vectorises. The same values.
    #[inline(always)]
    fn shade_many(&self, x: &[f32], y: &[f32], w: &[f32], a: &mut [f32]) {
        self.shade_where(x, y, w, a, |_| true);
    }

    /// [`Shape::shade_many`] of the points whose bin (column `cells.0[k]`, row `cells.1[k]`)
    /// lists the shape; the others are left as they are.
    #[inline(always)]
    fn shade_listed(
        &self,
        x: &[f32],
        y: &[f32],
        w: &[f32],
        cells: (&[i32], &[i32]),
        a: &mut [f32],
    ) {
        let [i0, i1, j0, j1] = self.bins;
        let (ci, cj) = cells;
        let n = a.len().min(ci.len()).min(cj.len());
        let (ci, cj) = (&ci[..n], &cj[..n]);
        self.shade_where(x, y, w, &mut a[..n], |k| {
            (ci[k] >= i0) & (ci[k] <= i1) & (cj[k] >= j0) & (cj[k] <= j1)
        });
    }

    /// [`Shape::shade`] of the points `k` for which `keep(k)`, the others left as they are:
    /// every point computed and the result selected, so that the loops vectorise.
    #[inline(always)]
    fn shade_where(
        &self,
        x: &[f32],
        y: &[f32],
        w: &[f32],
        a: &mut [f32],
        keep: impl Fn(usize) -> bool,
    ) {
        let n = a.len().min(x.len()).min(y.len()).min(w.len());
        let (x, y, w, a) = (&x[..n], &y[..n], &w[..n], &mut a[..n]);
        let local = |k: usize| {
            let (dx, dy) = (x[k] - self.cx, y[k] - self.cy);
            (
                dx * self.cos + dy * self.sin,
                -dx * self.sin + dy * self.cos,
            )
        };
        let paint = |a: f32, sdf: f32, w: f32| a + (self.albedo - a) * coverage(sdf, w);
        match self.kind {
            DistractorKind::Square => {
                for k in 0..n {
                    let (u, v) = local(k);
                    let painted = paint(a[k], sdf_box(u, v, self.half, self.half), w[k]);
                    a[k] = if keep(k) { painted } else { a[k] };
                }
            }
            DistractorKind::Circle => {
                for k in 0..n {
                    let (u, v) = local(k);
                    let painted = paint(a[k], (u * u + v * v).sqrt() - self.half, w[k]);
                    a[k] = if keep(k) { painted } else { a[k] };
                }
            }
            DistractorKind::Ring => {
                let (mid, hw) = (self.half - self.half_stroke, self.half_stroke);
                for k in 0..n {
                    let (u, v) = local(k);
                    let painted = paint(a[k], sdf_ring(u, v, mid, hw), w[k]);
                    a[k] = if keep(k) { painted } else { a[k] };
                }
            }
            DistractorKind::Cross => {
                for k in 0..n {
                    let (u, v) = local(k);
                    let sdf = sdf_box(u, v, self.half, self.half_stroke).min(sdf_box(
                        u,
                        v,
                        self.half_stroke,
                        self.half,
                    ));
                    let painted = paint(a[k], sdf, w[k]);
                    a[k] = if keep(k) { painted } else { a[k] };
                }
            }
            DistractorKind::Line => {
                for k in 0..n {
                    let (u, v) = local(k);
                    let painted = paint(a[k], sdf_box(u, v, self.half, self.half_stroke), w[k]);
                    a[k] = if keep(k) { painted } else { a[k] };
                }
            }
            DistractorKind::Pattern => {
                for k in 0..n {
                    let (u, v) = local(k);
                    let painted = self.pattern.albedo_blend(u, v, w[k], a[k]);
                    a[k] = if keep(k) { painted } else { a[k] };
                }
            }
        }
    }
}

/// The points' bins (columns `i`, rows `j`) of [`Distractors::shade_batch`] and
/// [`Distractors::shade_shapes`].
#[derive(Debug, Clone, Default)]
pub struct CellScratch {
    i: Lane<i32>,
    j: Lane<i32>,
}

/// The points of a batch: as many as all of `x`, `y`, `w` and `a` hold, at most
/// [`MAX_BATCH`].
#[inline(always)]
fn batch_len(x: &[f32], y: &[f32], w: &[f32], a: &[f32]) -> usize {
    a.len()
        .min(MAX_BATCH)
        .min(x.len())
        .min(y.len())
        .min(w.len())
}

/// All distractors, binned.
#[derive(Debug, Clone)]
pub struct Distractors {
    shapes: Vec<Shape>,
    x0: f32,
    y0: f32,
    /// 1 / the side of a bin, 1/m: the side is [`CELL`], or that times a power of two when the
    /// shapes spread too far (so the reciprocal is exact).
    inv_cell: f32,
    nx: usize,
    ny: usize,
    /// CSR: bin b holds `list[starts[b]..starts[b + 1]]`.
    starts: Vec<u32>,
    list: Vec<u32>,
    /// The non-empty bins.
    occupancy: Occupancy,
}

impl Distractors {
    /// The configured distractors plus the random ones drawn from `rng`.
    pub fn new(config: &DistractorConfig, pattern: &PatternConfig, rng: &mut ChaCha8Rng) -> Self {
        let mut shapes = Vec::new();
        let mut push = |kind, x: f64, y: f64, size: f64, stroke: f64, yaw: f64, albedo: f64| {
            shapes.push(Shape {
                kind,
                cx: x as f32,
                cy: y as f32,
                cos: yaw.cos() as f32,
                sin: yaw.sin() as f32,
                half: 0.5 * size as f32,
                half_stroke: 0.5 * stroke as f32,
                albedo: albedo as f32,
                pattern: PatternDims::new(pattern, size / pattern.square_m),
                bins: [0; 4],
            });
        };
        for d in &config.items {
            push(
                d.kind,
                d.x_m,
                d.y_m,
                d.size_m,
                d.line_width_m,
                d.yaw_deg.to_radians(),
                d.albedo,
            );
        }
        const KINDS: [DistractorKind; 5] = [
            DistractorKind::Square,
            DistractorKind::Circle,
            DistractorKind::Ring,
            DistractorKind::Cross,
            DistractorKind::Line,
        ];
        for _ in 0..config.random_count {
            let kind = KINDS[rng.random_range(0..KINDS.len())];
            let r = config.random_radius_m * rng.random::<f64>().sqrt();
            let a = rng.random_range(0.0..std::f64::consts::TAU);
            let size = rng.random_range(0.3..1.5);
            let stroke = rng.random_range(0.05..0.15);
            let yaw = rng.random_range(0.0..std::f64::consts::PI);
            let albedo = rng.random_range(0.7..0.9);
            push(
                kind,
                config.random_centre_x_m + r * a.cos(),
                config.random_centre_y_m + r * a.sin(),
                size,
                stroke,
                yaw,
                albedo,
            );
        }
        Self::bin(shapes)
    }

    fn bin(mut shapes: Vec<Shape>) -> Self {
        if shapes.is_empty() {
            return Self::finish(shapes, (0.0, 0.0, CELL), 0, 0, vec![0], Vec::new());
        }
        let (mut x0, mut y0, mut x1, mut y1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
        for s in &shapes {
            let r = s.radius();
            x0 = x0.min(s.cx - r);
            y0 = y0.min(s.cy - r);
            x1 = x1.max(s.cx + r);
            y1 = y1.max(s.cy + r);
        }
        // Bins of CELL, or (shapes spread too far for MAX_BINS of them) of CELL times a power
        // of two: the grid always covers every shape. (Doubling ends: at worst the cell
        // overflows to infinity and the grid is one bin.)
        let bins_of = |cell: f32| {
            let n = |span: f32| (span / cell).ceil() as usize + 1;
            (n(x1 - x0), n(y1 - y0))
        };
        let mut cell = CELL;
        while bins_of(cell).0.saturating_mul(bins_of(cell).1) > MAX_BINS {
            cell *= 2.0;
        }
        let (nx, ny) = bins_of(cell);
        let range = |s: &Shape| {
            let r = s.radius();
            let i0 = ((s.cx - r - x0) / cell).floor().max(0.0) as usize;
            let i1 = (((s.cx + r - x0) / cell).floor() as usize).min(nx - 1);
            let j0 = ((s.cy - r - y0) / cell).floor().max(0.0) as usize;
            let j1 = (((s.cy + r - y0) / cell).floor() as usize).min(ny - 1);
            (i0, i1, j0, j1)
        };
        for s in &mut shapes {
            let (i0, i1, j0, j1) = range(s);
            // The grid has at most MAX_BINS bins: its indices fit in i32.
            s.bins = [i0, i1, j0, j1].map(|b| b as i32);
        }
        let mut counts = vec![0u32; nx * ny + 1];
        for s in &shapes {
            let (i0, i1, j0, j1) = range(s);
            for j in j0..=j1 {
                for i in i0..=i1 {
                    counts[j * nx + i + 1] += 1;
                }
            }
        }
        for b in 1..counts.len() {
            counts[b] += counts[b - 1];
        }
        let starts = counts;
        let mut fill = starts.clone();
        let mut list = vec![0u32; starts[nx * ny] as usize];
        for (k, s) in shapes.iter().enumerate() {
            let (i0, i1, j0, j1) = range(s);
            for j in j0..=j1 {
                for i in i0..=i1 {
                    let b = j * nx + i;
                    list[fill[b] as usize] = k as u32;
                    fill[b] += 1;
                }
            }
        }
        Self::finish(shapes, (x0, y0, cell), nx, ny, starts, list)
    }

    /// The binned set (the grid from (x0, y0) in bins of `cell`), with the occupancy of its
    /// bins.
    fn finish(
        shapes: Vec<Shape>,
        (x0, y0, cell): (f32, f32, f32),
        nx: usize,
        ny: usize,
        starts: Vec<u32>,
        list: Vec<u32>,
    ) -> Self {
        let occupancy = Occupancy::new(x0, y0, cell, nx, ny, |i, j| {
            let b = j * nx + i;
            starts[b + 1] > starts[b]
        });
        Distractors {
            shapes,
            x0,
            y0,
            inv_cell: 1.0 / cell,
            nx,
            ny,
            starts,
            list,
            occupancy,
        }
    }

    #[cfg(test)]
    /// Number of distractors.
    pub fn len(&self) -> usize {
        self.shapes.len()
    }

    /// The bin that holds every point of the rectangle [xmin, xmax] × [ymin, ymax] (m), if one
    /// does (`None` when it spans bins or lies off the grid).
    pub fn single_bin(&self, xmin: f32, xmax: f32, ymin: f32, ymax: f32) -> Option<usize> {
        let cell = |v: f32, v0: f32, n: usize| {
            let g = (v - v0) * self.inv_cell;
            (g >= 0.0 && g < n as f32).then_some(g as usize)
        };
        let (i0, i1) = (cell(xmin, self.x0, self.nx)?, cell(xmax, self.x0, self.nx)?);
        let (j0, j1) = (cell(ymin, self.y0, self.ny)?, cell(ymax, self.y0, self.ny)?);
        (i0 == i1 && j0 == j1).then_some(j0 * self.nx + i0)
    }

    /// Whether bin `b` holds any distractor.
    pub fn bin_is_empty(&self, b: usize) -> bool {
        match (self.starts.get(b), self.starts.get(b + 1)) {
            (Some(s), Some(e)) => s >= e,
            _ => true,
        }
    }

    /// [`Distractors::shade`] for points that all lie in bin `b` (see
    /// [`Distractors::single_bin`]), updating the reflectances `a` in place: the bin's shapes in
    /// its order, each over all the points. The same values.
    #[inline(always)]
    pub fn shade_bin(&self, b: usize, x: &[f32], y: &[f32], w: &[f32], a: &mut [f32]) {
        let (Some(&s), Some(&e)) = (self.starts.get(b), self.starts.get(b + 1)) else {
            return;
        };
        let extent = Extent::of(x, y, w);
        for &k in self.list.get(s as usize..e as usize).unwrap_or_default() {
            match self.shapes.get(k as usize) {
                Some(shape) if !shape.misses(&extent) => shape.shade_many(x, y, w, a),
                _ => {}
            }
        }
    }

    /// How the ground points within the disc `(x, y, radius)` (m), of footprints at most
    /// `w_max`, need the distractors. With at most [`MAX_SCANNED`] shapes, the ones that can
    /// paint any of them, by a test of each against the disc (and against the bins the disc's
    /// box spans); otherwise from the bins alone.
    pub fn part(&self, (x, y, r): (f32, f32, f32), w_max: f32) -> DistractorPart {
        let (xmin, xmax, ymin, ymax) = (x - r, x + r, y - r, y + r);
        let one_bin = self.single_bin(xmin, xmax, ymin, ymax);
        if self.shapes.len() > MAX_SCANNED {
            return match one_bin {
                Some(b) if self.bin_is_empty(b) => DistractorPart::Clear,
                Some(b) => DistractorPart::Bin(b),
                None if self.occupancy.any_in(xmin, xmax, ymin, ymax) => DistractorPart::Lookup,
                None => DistractorPart::Clear,
            };
        }
        let Some((cols, rows)) = self.cells_spanned(xmin, xmax, ymin, ymax) else {
            return DistractorPart::Clear;
        };
        let mut mask = 0u64;
        for (k, shape) in self.shapes.iter().enumerate() {
            let (dx, dy) = (shape.cx - x, shape.cy - y);
            let reach = r + shape.reach(w_max);
            if shape.listed_in(cols, rows) && dx * dx + dy * dy < reach * reach {
                mask |= 1 << k;
            }
        }
        match mask {
            0 => DistractorPart::Clear,
            _ => DistractorPart::Shapes {
                mask,
                one_bin: one_bin.is_some(),
            },
        }
    }

    /// The columns and rows (first, last) of the bins that the box [xmin, xmax] × [ymin, ymax]
    /// touches, clamped to the grid; `None` when it misses the grid.
    fn cells_spanned(
        &self,
        xmin: f32,
        xmax: f32,
        ymin: f32,
        ymax: f32,
    ) -> Option<((i32, i32), (i32, i32))> {
        let span = |a: f32, b: f32, v0: f32, n: usize| {
            let (ga, gb) = ((a - v0) * self.inv_cell, (b - v0) * self.inv_cell);
            if !(n > 0 && gb >= 0.0 && ga < n as f32) {
                return None;
            }
            Some((ga.max(0.0) as i32, gb.min(n as f32 - 0.5) as i32))
        };
        Some((
            span(xmin, xmax, self.x0, self.nx)?,
            span(ymin, ymax, self.y0, self.ny)?,
        ))
    }

    /// [`Distractors::shade`] of up to [`MAX_BATCH`] points (`a.len()` of them) with only the
    /// shapes of `mask` (bit k for the k-th, from [`Distractors::part`]: the others paint none
    /// of them), updating the reflectances `a` in place, each shape over the whole batch. When
    /// `one_bin`, the points share a bin, which lists every shape of the mask; otherwise each
    /// shape is painted on the points whose bin lists it (found in `cells`). The same values.
    #[allow(clippy::too_many_arguments)] // A batch's lanes and their scratch.
    #[inline(always)]
    pub fn shade_shapes(
        &self,
        mask: u64,
        one_bin: bool,
        x: &[f32],
        y: &[f32],
        w: &[f32],
        a: &mut [f32],
        cells: &mut CellScratch,
    ) {
        let n = batch_len(x, y, w, a);
        let (x, y, w, a) = (&x[..n], &y[..n], &w[..n], &mut a[..n]);
        let shapes = self.shapes.iter().enumerate();
        let masked = shapes.filter(|(k, _)| *k < 64 && mask & (1 << k) != 0);
        if one_bin {
            for (_, shape) in masked {
                shape.shade_many(x, y, w, a);
            }
            return;
        }
        self.cells(x, y, cells);
        for (_, shape) in masked {
            shape.shade_listed(x, y, w, (&cells.i[..n], &cells.j[..n]), a);
        }
    }

    /// The bins (column, row; −1 off the grid, as in [`Distractors::shade`]) of up to
    /// [`MAX_BATCH`] points, written to `cells`, and the columns and rows (first, last) they
    /// span (`None` if none is on the grid).
    #[inline]
    fn cells(
        &self,
        x: &[f32],
        y: &[f32],
        cells: &mut CellScratch,
    ) -> Option<((i32, i32), (i32, i32))> {
        let n = x.len().min(y.len()).min(MAX_BATCH);
        let (ci, cj) = (&mut cells.i[..n], &mut cells.j[..n]);
        let (nx, ny) = (self.nx as f32, self.ny as f32);
        let (mut i_lo, mut i_hi, mut j_lo, mut j_hi) = (i32::MAX, -1, i32::MAX, -1);
        for k in 0..n {
            let (gx, gy) = (
                (x[k] - self.x0) * self.inv_cell,
                (y[k] - self.y0) * self.inv_cell,
            );
            let on_grid = gx >= 0.0 && gy >= 0.0 && gx < nx && gy < ny;
            ci[k] = if on_grid { gx as i32 } else { -1 };
            cj[k] = if on_grid { gy as i32 } else { -1 };
            i_lo = i_lo.min(if on_grid { ci[k] } else { i32::MAX });
            j_lo = j_lo.min(if on_grid { cj[k] } else { i32::MAX });
            i_hi = i_hi.max(ci[k]);
            j_hi = j_hi.max(cj[k]);
        }
        (i_hi >= 0).then_some(((i_lo, i_hi), (j_lo, j_hi)))
    }

    /// [`Distractors::shade`] of up to [`MAX_BATCH`] points (`a.len()` of them), updating the
    /// reflectances `a` in place. The points' bins (in `cells`) and extent are found in one
    /// pass; then each shape that a bin of theirs lists and that can reach them is painted over
    /// the whole batch (on the points whose bin lists it), in the bins' order. The shapes are
    /// found by a scan when there are at most [`MAX_SCANNED`], from the bins the points span
    /// otherwise; when those list more than [`MAX_LISTED`], the points are shaded one by one.
    /// The same values on every path.
    #[inline(always)]
    pub fn shade_batch(
        &self,
        x: &[f32],
        y: &[f32],
        w: &[f32],
        a: &mut [f32],
        cells: &mut CellScratch,
    ) {
        let n = batch_len(x, y, w, a);
        if self.shapes.is_empty() || n == 0 {
            return;
        }
        let (x, y, w, a) = (&x[..n], &y[..n], &w[..n], &mut a[..n]);
        let Some((cols, rows)) = self.cells(x, y, cells) else {
            return;
        };
        let cells = (&cells.i[..n], &cells.j[..n]);
        let extent = Extent::of(x, y, w);
        let batch = Batch {
            x,
            y,
            w,
            cells,
            cols,
            rows,
            extent: &extent,
        };
        if self.shapes.len() <= MAX_SCANNED {
            for shape in &self.shapes {
                batch.paint(shape, a);
            }
            return;
        }
        match self.listed_shapes(cols, rows) {
            Some((shapes, count)) => {
                for &s in &shapes[..count] {
                    if let Some(shape) = self.shapes.get(s as usize) {
                        batch.paint(shape, a);
                    }
                }
            }
            None => {
                for k in 0..n {
                    a[k] = self.shade(x[k], y[k], w[k], a[k]);
                }
            }
        }
    }

    /// The shapes listed by the bins of columns `cols` and rows `rows` (first, last; in the grid), in
    /// ascending order without repeats, with their count; `None` when more than
    /// [`MAX_LISTED`].
    #[inline(always)]
    fn listed_shapes(
        &self,
        cols: (i32, i32),
        rows: (i32, i32),
    ) -> Option<([u32; 4 * MAX_LISTED], usize)> {
        let mut found = [0u32; 4 * MAX_LISTED];
        let mut m = 0;
        for j in rows.0..=rows.1 {
            for i in cols.0..=cols.1 {
                let b = j as usize * self.nx + i as usize;
                let (s, e) = (*self.starts.get(b)?, *self.starts.get(b + 1)?);
                let list = self.list.get(s as usize..e as usize)?;
                found.get_mut(m..m + list.len())?.copy_from_slice(list);
                m += list.len();
            }
        }
        found[..m].sort_unstable();
        let mut count = 0;
        for k in 0..m {
            if count == 0 || found[k] != found[count - 1] {
                found[count] = found[k];
                count += 1;
            }
        }
        (count <= MAX_LISTED).then_some((found, count))
    }

    /// Reflectance at (x, y) over a ground of reflectance `ground`, footprint `w`.
    #[inline(always)]
    pub fn shade(&self, x: f32, y: f32, w: f32, ground: f32) -> f32 {
        if self.shapes.is_empty() {
            return ground;
        }
        let (gx, gy) = ((x - self.x0) * self.inv_cell, (y - self.y0) * self.inv_cell);
        if !(gx >= 0.0 && gy >= 0.0) {
            return ground;
        }
        let (i, j) = (gx as usize, gy as usize);
        if i >= self.nx || j >= self.ny {
            return ground;
        }
        let b = j * self.nx + i;
        let mut a = ground;
        for &k in &self.list[self.starts[b] as usize..self.starts[b + 1] as usize] {
            a = self.shapes[k as usize].shade(x, y, w, a);
        }
        a
    }
}

/// A batch of ground points being painted by [`Distractors::shade_batch`].
struct Batch<'a> {
    x: &'a [f32],
    y: &'a [f32],
    w: &'a [f32],
    cells: (&'a [i32], &'a [i32]),
    cols: (i32, i32),
    rows: (i32, i32),
    extent: &'a Extent,
}

impl Batch<'_> {
    /// Paint `shape` over the batch's points whose bins list it, if it can reach them.
    #[inline(always)]
    fn paint(&self, shape: &Shape, a: &mut [f32]) {
        if shape.listed_in(self.cols, self.rows) && !shape.misses(self.extent) {
            shape.shade_listed(self.x, self.y, self.w, self.cells, a);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Distractor;
    use crate::rng::render_stream;

    #[test]
    fn shapes_are_painted_where_placed() {
        let config = DistractorConfig {
            items: vec![
                Distractor {
                    kind: DistractorKind::Circle,
                    x_m: 10.0,
                    y_m: -3.0,
                    size_m: 1.0,
                    ..Distractor::default()
                },
                Distractor {
                    kind: DistractorKind::Cross,
                    x_m: -20.0,
                    y_m: 5.0,
                    size_m: 2.0,
                    line_width_m: 0.2,
                    ..Distractor::default()
                },
            ],
            random_count: 50,
            random_centre_x_m: 500.0,
            ..DistractorConfig::default()
        };
        let d = Distractors::new(&config, &PatternConfig::default(), &mut render_stream(1));
        assert_eq!(d.len(), 52);
        let w = 0.001;
        assert!((d.shade(10.0, -3.0, w, 0.3) - 0.85).abs() < 1e-6);
        assert!((d.shade(10.45, -3.0, w, 0.3) - 0.85).abs() < 1e-6);
        assert_eq!(d.shade(10.55, -3.0, w, 0.3), 0.3);
        assert!((d.shade(-19.1, 5.05, w, 0.3) - 0.85).abs() < 1e-6);
        assert_eq!(d.shade(-19.5, 5.5, w, 0.3), 0.3);
        assert_eq!(d.shade(f32::NAN, 0.0, w, 0.3), 0.3);
        assert_eq!(d.shade(1e9, -1e9, w, 0.3), 0.3);
    }

    /// The batched paths give [`Distractors::shade`]'s values point by point: over batches
    /// that span bins or share one, near the shapes and off the grid, with footprints up to
    /// 2 m (where the coverage reaches past the shapes' bins), through the shape scan (few
    /// shapes), the bins' lists (many) and the point-by-point fallback (more than the lists
    /// take).
    #[test]
    fn batches_shade_as_point_by_point() {
        use rand::Rng;
        const N: usize = 256;
        let mut checked = [0usize; 3];
        let mut paths = (0, 0);
        for (count, radius) in [(25, 12.0), (150, 30.0), (400, 6.0)] {
            let config = DistractorConfig {
                random_count: count,
                random_radius_m: radius,
                items: vec![Distractor {
                    kind: DistractorKind::Pattern,
                    x_m: 1.0,
                    y_m: -2.0,
                    size_m: 1.2,
                    ..Distractor::default()
                }],
                ..DistractorConfig::default()
            };
            let d = Distractors::new(&config, &PatternConfig::default(), &mut render_stream(3));
            let mut rng = render_stream(4);
            for b in 0..400 {
                // A batch around a random centre, of a random size and footprint.
                let (cx, cy) = (
                    rng.random_range(-1.3 * radius..1.3 * radius) as f32,
                    rng.random_range(-1.3 * radius..1.3 * radius) as f32,
                );
                let size: f32 = [0.3, 1.5, 6.0][b % 3];
                let w_top: f32 = [0.005, 0.1, 2.0][(b / 3) % 3];
                let (mut x, mut y, mut w) = ([0.0f32; N], [0.0f32; N], [0.0f32; N]);
                for k in 0..N {
                    x[k] = cx + size * rng.random_range(-0.5..0.5);
                    y[k] = cy + size * rng.random_range(-0.5..0.5);
                    w[k] = w_top * rng.random_range(0.1..1.0);
                }
                let ground: Vec<f32> = (0..N).map(|k| 0.2 + 0.001 * k as f32).collect();
                let expected: Vec<f32> = (0..N)
                    .map(|k| d.shade(x[k], y[k], w[k], ground[k]))
                    .collect();
                let mut batch = ground.clone();
                let cells = &mut CellScratch::default();
                d.shade_batch(&x, &y, &w, &mut batch, cells);
                let differs = |got: &[f32]| got.iter().zip(&expected).position(|(g, e)| g != e);
                assert_eq!(
                    differs(&batch),
                    None,
                    "{count} shapes, batch {b}: first bad point"
                );
                // Through the tile's part: a disc around the batch's points.
                let r = size * std::f32::consts::FRAC_1_SQRT_2 * 1.01;
                let mut parted = ground.clone();
                match d.part((cx, cy, r), w_top) {
                    DistractorPart::Clear => {}
                    DistractorPart::Bin(bin) => d.shade_bin(bin, &x, &y, &w, &mut parted),
                    DistractorPart::Lookup => d.shade_batch(&x, &y, &w, &mut parted, cells),
                    DistractorPart::Shapes { mask, one_bin } => {
                        d.shade_shapes(mask, one_bin, &x, &y, &w, &mut parted, cells)
                    }
                }
                assert_eq!(differs(&parted), None, "{count} shapes, batch {b}, by part");
                let painted = expected.iter().zip(&ground).filter(|(e, g)| e != g).count();
                checked[usize::from(count > 25) + usize::from(count > 150)] += painted;
                // Which path the many shapes took: the bins' lists, or point by point.
                if let (true, Some((cols, rows))) = (count > 64, d.cells(&x, &y, cells)) {
                    match d.listed_shapes(cols, rows) {
                        Some(_) => paths.0 += 1,
                        None => paths.1 += 1,
                    }
                }
            }
        }
        // Every configuration painted points, and both paths for many shapes were taken.
        assert!(checked.iter().all(|&c| c > 1000), "{checked:?}");
        assert!(paths.0 > 50 && paths.1 > 50, "{paths:?}");
    }

    /// Shapes too far apart for a grid of [`CELL`] bins are binned in larger ones, and each is
    /// still painted where it lies (a single 2 m bin at the corner had dropped all but it).
    #[test]
    fn far_apart_shapes_are_all_painted() {
        let at = |x_m: f64, y_m: f64| Distractor {
            kind: DistractorKind::Circle,
            x_m,
            y_m,
            size_m: 1.0,
            ..Distractor::default()
        };
        let config = DistractorConfig {
            items: vec![at(-6000.0, -6000.0), at(6000.0, 6000.0), at(0.0, 0.0)],
            ..DistractorConfig::default()
        };
        let d = Distractors::new(&config, &PatternConfig::default(), &mut render_stream(1));
        assert!(d.inv_cell < 1.0 / CELL, "larger bins");
        let w = 0.001;
        for (x, y) in [(-6000.0, -6000.0), (6000.0, 6000.0), (0.0, 0.0)] {
            assert!((d.shade(x, y, w, 0.3) - 0.85).abs() < 1e-6, "{x} {y}");
            assert_eq!(d.shade(x + 0.7, y, w, 0.3), 0.3);
        }
    }
}
