//! Distractors painted on the ground, binned in a uniform grid so a pixel tests only the few
//! whose bounding circle overlaps its cell.

use super::config::{DistractorConfig, DistractorKind, PatternConfig};
use super::occupancy::Occupancy;
use super::pattern::{coverage, sdf_box, sdf_ring, PatternDims};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Side of a bin, m.
const CELL: f32 = 2.0;
/// At most this many bins.
const MAX_BINS: usize = 1 << 22;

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
}

impl Shape {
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
    #[inline]
    fn shade_many(&self, x: &[f32], y: &[f32], w: &[f32], a: &mut [f32]) {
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
                    a[k] = paint(a[k], sdf_box(u, v, self.half, self.half), w[k]);
                }
            }
            DistractorKind::Circle => {
                for k in 0..n {
                    let (u, v) = local(k);
                    a[k] = paint(a[k], (u * u + v * v).sqrt() - self.half, w[k]);
                }
            }
            DistractorKind::Ring => {
                let (mid, hw) = (self.half - self.half_stroke, self.half_stroke);
                for k in 0..n {
                    let (u, v) = local(k);
                    a[k] = paint(a[k], sdf_ring(u, v, mid, hw), w[k]);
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
                    a[k] = paint(a[k], sdf, w[k]);
                }
            }
            DistractorKind::Line => {
                for k in 0..n {
                    let (u, v) = local(k);
                    a[k] = paint(a[k], sdf_box(u, v, self.half, self.half_stroke), w[k]);
                }
            }
            DistractorKind::Pattern => {
                for k in 0..n {
                    let (u, v) = local(k);
                    a[k] = self.pattern.albedo_blend(u, v, w[k], a[k]);
                }
            }
        }
    }
}

/// All distractors, binned.
#[derive(Debug, Clone)]
pub struct Distractors {
    shapes: Vec<Shape>,
    x0: f32,
    y0: f32,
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

    fn bin(shapes: Vec<Shape>) -> Self {
        if shapes.is_empty() {
            return Self::finish(shapes, 0.0, 0.0, 0, 0, vec![0], Vec::new());
        }
        let (mut x0, mut y0, mut x1, mut y1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
        for s in &shapes {
            let r = s.radius();
            x0 = x0.min(s.cx - r);
            y0 = y0.min(s.cy - r);
            x1 = x1.max(s.cx + r);
            y1 = y1.max(s.cy + r);
        }
        let nx = ((x1 - x0) / CELL).ceil() as usize + 1;
        let ny = ((y1 - y0) / CELL).ceil() as usize + 1;
        if nx.saturating_mul(ny) > MAX_BINS {
            // Too spread out for the grid: one bin per shape would be wasteful; keep them all
            // in a single bin covering everything (slow but correct).
            let list = (0..shapes.len() as u32).collect::<Vec<_>>();
            let starts = vec![0, list.len() as u32];
            return Self::finish(shapes, x0, y0, 1, 1, starts, list);
        }
        let range = |s: &Shape| {
            let r = s.radius();
            let i0 = ((s.cx - r - x0) / CELL).floor().max(0.0) as usize;
            let i1 = (((s.cx + r - x0) / CELL).floor() as usize).min(nx - 1);
            let j0 = ((s.cy - r - y0) / CELL).floor().max(0.0) as usize;
            let j1 = (((s.cy + r - y0) / CELL).floor() as usize).min(ny - 1);
            (i0, i1, j0, j1)
        };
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
        Self::finish(shapes, x0, y0, nx, ny, starts, list)
    }

    /// The binned set, with the occupancy of its bins.
    fn finish(
        shapes: Vec<Shape>,
        x0: f32,
        y0: f32,
        nx: usize,
        ny: usize,
        starts: Vec<u32>,
        list: Vec<u32>,
    ) -> Self {
        let occupancy = Occupancy::new(x0, y0, CELL, nx, ny, |i, j| {
            let b = j * nx + i;
            starts[b + 1] > starts[b]
        });
        Distractors {
            shapes,
            x0,
            y0,
            nx,
            ny,
            starts,
            list,
            occupancy,
        }
    }

    /// The bins that hold distractors: [`Distractors::shade`] returns the ground unchanged
    /// outside them.
    pub fn occupancy(&self) -> &Occupancy {
        &self.occupancy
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
            let g = (v - v0) / CELL;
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
    #[inline]
    pub fn shade_bin(&self, b: usize, x: &[f32], y: &[f32], w: &[f32], a: &mut [f32]) {
        let (Some(&s), Some(&e)) = (self.starts.get(b), self.starts.get(b + 1)) else {
            return;
        };
        for &k in self.list.get(s as usize..e as usize).unwrap_or_default() {
            if let Some(shape) = self.shapes.get(k as usize) {
                shape.shade_many(x, y, w, a);
            }
        }
    }

    /// Reflectance at (x, y) over a ground of reflectance `ground`, footprint `w`.
    #[inline]
    pub fn shade(&self, x: f32, y: f32, w: f32, ground: f32) -> f32 {
        if self.shapes.is_empty() {
            return ground;
        }
        let (gx, gy) = ((x - self.x0) / CELL, (y - self.y0) / CELL);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::config::Distractor;
    use crate::rng::{stream, Stream};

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
        let d = Distractors::new(
            &config,
            &PatternConfig::default(),
            &mut stream(1, Stream::Render),
        );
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
}
