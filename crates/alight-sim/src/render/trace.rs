//! Tracing one (sub-)frame into the radiance and class buffers: one sample per pixel centre,
//! tile by tile (each tile doing only the work its cone allows, see [`super::tiles`]), then a
//! 2 × 2 re-render of the pixels on silhouette edges. A band of tile rows, or an image row for
//! the edges, depends on nothing but the frame and the static data, so the passes run band by
//! band on this thread or on rayon's pool with bit-identical results.

use super::frame::Frame;
use super::rays::Rays;
use super::scene::{meets_ground, GroundParts, Scene, ID_GROUND, ID_OUTSIDE, ID_ROOF, ID_SKY};
use super::texture::BATCH;
use super::tiles::{Tile, TileWork, Tiles, TILE};

/// Pixels of a full tile: the most one ground batch takes.
const TILE_PIXELS: usize = TILE * TILE;
// A tile's row is traced as one batch.
const _: () = assert!(TILE <= BATCH);

/// Pixels per span of the silhouette-edge scan.
const EDGE_SPAN: usize = 32;

/// What the pixels of one (sub-)frame are traced against.
#[derive(Clone, Copy)]
pub struct Tracer<'a> {
    /// The static scene.
    pub scene: &'a Scene,
    /// The frame's geometry.
    pub frame: &'a Frame,
    /// Image width, pixels.
    pub width: usize,
}

impl Tracer<'_> {
    /// Trace one band of tiles (a row of them, `works` their work this frame) into the band's
    /// radiance and class rows (`rad` and `ids`, from the band's first image row).
    pub fn band(
        &self,
        tiles: &Tiles,
        band: &[Tile],
        works: &[TileWork],
        rad: &mut [f32],
        ids: &mut [u8],
    ) {
        trace_band(
            self.scene, self.frame, tiles, band, works, self.width, rad, ids,
        );
    }

    /// Re-render the silhouette-edge pixels of row `j` (see [`supersample_row`]); `ids` holds
    /// the whole image's classes. The first and last rows are left as they are (their
    /// neighbours are not all in the image).
    pub fn supersample_row(&self, rays: &Rays, ids: &[u8], j: usize, rad: &mut [f32]) {
        if j == 0 || j + 1 >= ids.len() / self.width {
            return;
        }
        supersample_row(self.scene, self.frame, rays, ids, self.width, j, rad);
    }
}

/// Trace one band of tiles (a row of them, `works` their work this frame) into the band's
/// radiance and class rows (`rad` and `ids`, from the band's first image row, `width` a row).
#[allow(clippy::too_many_arguments)] // The private body of Tracer::band.
fn trace_band(
    scene: &Scene,
    f: &Frame,
    tiles: &Tiles,
    band: &[Tile],
    works: &[TileWork],
    width: usize,
    rad: &mut [f32],
    ids: &mut [u8],
) {
    let Some(y_band) = band.first().map(|t| t.y0) else {
        return;
    };
    for (tile, &work) in band.iter().zip(works) {
        let (tw, th) = (tile.x1 - tile.x0, tile.y1 - tile.y0);
        let count = tw * th;
        let all = tile.start..tile.start + count;
        let rays = tiles.rays.each_ref().map(|a| &a[all.clone()]);
        // Row `r` of the tile in the band's buffers, and in the tile's own (row-major).
        let row = |r: usize| {
            let j = tile.y0 + r - y_band;
            j * width + tile.x0..j * width + tile.x1
        };
        let own = |r: usize| r * tw..(r + 1) * tw;
        let parts = match work {
            TileWork::Ground(parts) | TileWork::CarOrGround(parts) => parts,
            _ => GroundParts::ALL,
        };
        match work {
            TileWork::Outside | TileWork::Roof => {
                for r in 0..th {
                    let row_rays = rays.map(|a| &a[own(r)]);
                    trace_span(scene, f, work, row_rays, &mut rad[row(r)], &mut ids[row(r)]);
                }
            }
            // A tile is at most TILE × TILE pixels (`Tiles::new`), a row at most one batch.
            TileWork::Ground(_) | TileWork::CarOrGround(_) | TileWork::Full => {
                let mut t_rad = [0.0f32; TILE_PIXELS];
                let mut t_ids = [ID_GROUND; TILE_PIXELS];
                if matches!(work, TileWork::Ground(_)) && tile.all_valid {
                    // Every ray hits the ground: one batch over the tile.
                    scene.ground_batch::<TILE_PIXELS>(f, parts, rays, &mut t_rad[..count]);
                } else {
                    // Row by row, the car (or the image circle's border) first (and for a tile
                    // that may see anything, the sky); the rays left for the ground gathered
                    // over the tile and shaded in one batch.
                    let mut ground = [0usize; TILE_PIXELS];
                    let mut m = 0;
                    for r in 0..th {
                        let span = own(r);
                        let row_rays = rays.map(|a| &a[span.clone()]);
                        let (rr, ri) = (&mut t_rad[span.clone()], &mut t_ids[span.clone()]);
                        let mut left = [0usize; BATCH];
                        let n = match work {
                            TileWork::Ground(_) => inside_circle(row_rays[3], rr, ri, &mut left),
                            _ if tile.all_valid => scene.car_batch(f, row_rays, rr, ri, &mut left),
                            _ => car_one_by_one(scene, f, row_rays, rr, ri, &mut left),
                        };
                        for &k in &left[..n] {
                            if work == TileWork::Full {
                                let d = f.rotate([row_rays[0][k], row_rays[1][k], row_rays[2][k]]);
                                if !meets_ground(f, d) {
                                    (rr[k], ri[k]) = (scene.sky(f, d), ID_SKY);
                                    continue;
                                }
                            }
                            ground[m] = span.start + k;
                            ri[k] = ID_GROUND;
                            m += 1;
                        }
                    }
                    scene.ground_gathered::<TILE_PIXELS>(f, parts, rays, &ground[..m], &mut t_rad);
                }
                for r in 0..th {
                    copy_row(&mut rad[row(r)], &t_rad[own(r)]);
                    copy_row(&mut ids[row(r)], &t_ids[own(r)]);
                }
            }
        }
    }
}

/// `dst` ← `src` (the same length): a full tile row as a fixed-size copy, inlined (a call to
/// `memcpy` per row cost more than the copy).
#[inline(always)]
fn copy_row<T: Copy>(dst: &mut [T], src: &[T]) {
    match (
        <&mut [T; TILE]>::try_from(&mut *dst),
        <&[T; TILE]>::try_from(src),
    ) {
        (Ok(d), Ok(s)) => *d = *s,
        _ => dst.copy_from_slice(src),
    }
}

/// The rays of a row inside the image circle (angular size `alpha` > 0): their indices into
/// `inside`, the others set to black outside (`rad`, `ids`). Returns how many are inside.
fn inside_circle(
    alpha: &[f32],
    rad: &mut [f32],
    ids: &mut [u8],
    inside: &mut [usize; BATCH],
) -> usize {
    let mut n = 0;
    for (k, (r, id)) in rad.iter_mut().zip(ids.iter_mut()).enumerate().take(BATCH) {
        if alpha[k] <= 0.0 {
            (*r, *id) = (0.0, ID_OUTSIDE);
        } else {
            inside[n] = k;
            n += 1;
        }
    }
    n
}

/// Trace the pixels of one row of a tile outside the image circle or that sees only the car's
/// roof: camera-frame rays `[x, y, z, alpha]`, the tile's `work`.
#[inline]
fn trace_span(
    scene: &Scene,
    f: &Frame,
    work: TileWork,
    [x, y, z, alpha]: [&[f32]; 4],
    rad: &mut [f32],
    ids: &mut [u8],
) {
    match work {
        TileWork::Roof => {
            for (c, r) in rad.chunks_mut(BATCH).enumerate() {
                let span = c * BATCH..c * BATCH + r.len();
                scene.roof_batch(f, [x, y, z, alpha].map(|a| &a[span.clone()]), r);
            }
            ids.fill(ID_ROOF);
        }
        _ => {
            rad.fill(0.0);
            ids.fill(ID_OUTSIDE);
        }
    }
}

/// [`Scene::car_batch`] for rays some of which may be outside the image circle: one by one,
/// those outside set to black.
fn car_one_by_one(
    scene: &Scene,
    f: &Frame,
    [x, y, z, alpha]: [&[f32]; 4],
    rad: &mut [f32],
    ids: &mut [u8],
    miss: &mut [usize; BATCH],
) -> usize {
    let mut inside = [0usize; BATCH];
    let n_inside = inside_circle(alpha, rad, ids, &mut inside);
    let mut n = 0;
    for &k in &inside[..n_inside] {
        match scene.car(f, f.rotate([x[k], y[k], z[k]]), alpha[k]) {
            Some(hit) => (rad[k], ids[k]) = hit,
            None => {
                miss[n] = k;
                n += 1;
            }
        }
    }
    n
}

/// Re-render with 2 × 2 samples the pixels of row `j` (not the first or last) whose class differs
/// from a 4-neighbour's; `rad` is the row's radiance, `ids` the whole image's classes. The row is
/// scanned in spans of [`EDGE_SPAN`] with a test that vectorises; only spans with an edge are
/// visited pixel by pixel.
fn supersample_row(
    scene: &Scene,
    f: &Frame,
    rays: &Rays,
    ids: &[u8],
    width: usize,
    j: usize,
    rad: &mut [f32],
) {
    let w = width;
    let mut batch = EdgeBatch::new(scene, f);
    let mut i0 = 1;
    while i0 < w - 1 {
        let i1 = (i0 + EDGE_SPAN).min(w - 1);
        let at = |dj: usize, di: isize| {
            let start = ((j + dj - 1) * w + i0).wrapping_add_signed(di);
            &ids[start..start + (i1 - i0)]
        };
        let (centre, left, right, up, down) = (at(1, 0), at(1, -1), at(1, 1), at(0, 0), at(2, 0));
        if span_has_edge(centre, [left, right, up, down]) {
            supersample_span(&mut batch, rays, ids, w, j, i0..i1, rad);
        }
        i0 = i1;
    }
    batch.flush(rad);
}

/// Whether any pixel of `centre` (classes) is on a silhouette edge, given the classes of its
/// left, right, upper and lower neighbours (slices as long as `centre`). A full span is tested
/// with a fixed trip count, so that the test vectorises over the whole span at once.
#[inline]
fn span_has_edge(centre: &[u8], neighbours: [&[u8]; 4]) -> bool {
    let full = <&[u8; EDGE_SPAN]>::try_from(centre);
    let [l, r, u, d] = neighbours.map(<&[u8; EDGE_SPAN]>::try_from);
    if let (Ok(c), Ok(l), Ok(r), Ok(u), Ok(d)) = (full, l, r, u, d) {
        let mut any = false;
        for k in 0..EDGE_SPAN {
            any |= class_edge(c[k], [l[k], r[k], u[k], d[k]]);
        }
        return any;
    }
    let [l, r, u, d] = neighbours;
    let mut any = false;
    for k in 0..centre.len() {
        any |= class_edge(centre[k], [l[k], r[k], u[k], d[k]]);
    }
    any
}

/// Whether a pixel of class `id` is on a silhouette edge: inside the image circle, with a
/// 4-neighbour of another class that is inside too.
#[inline(always)]
fn class_edge(id: u8, neighbours: [u8; 4]) -> bool {
    let mut edge = false;
    for n in neighbours {
        edge |= (n != id) & (n != ID_OUTSIDE);
    }
    edge & (id != ID_OUTSIDE)
}

/// Pixels per batch of sub-samples: four rays each.
const EDGE_PIXELS: usize = BATCH / 4;

/// The edge pixels of one row waiting for their sub-samples to be traced, [`EDGE_PIXELS`] at a
/// time (the batch carries over from span to span, so that it is traced full).
struct EdgeBatch<'a> {
    scene: &'a Scene,
    frame: &'a Frame,
    /// The sub-sample rays, `[x, y, z, alpha]`, four per pixel.
    lanes: [[f32; BATCH]; 4],
    /// Their pixels' columns.
    pixels: [usize; EDGE_PIXELS],
    /// How many are waiting.
    n: usize,
}

impl<'a> EdgeBatch<'a> {
    fn new(scene: &'a Scene, frame: &'a Frame) -> Self {
        EdgeBatch {
            scene,
            frame,
            lanes: [[0.0; BATCH]; 4],
            pixels: [0; EDGE_PIXELS],
            n: 0,
        }
    }

    /// Queue pixel column `i` with its sub-sample rays; trace the batch into `rad` (the row's
    /// radiance) when full.
    fn push(&mut self, i: usize, subsamples: [[f32; 4]; 4], rad: &mut [f32]) {
        for (s, ray) in subsamples.iter().enumerate() {
            for (lane, &v) in self.lanes.iter_mut().zip(ray) {
                lane[4 * self.n + s] = v;
            }
        }
        self.pixels[self.n] = i;
        self.n += 1;
        if self.n == EDGE_PIXELS {
            self.flush(rad);
        }
    }

    /// Trace the waiting pixels' sub-samples and write their means to `rad`.
    fn flush(&mut self, rad: &mut [f32]) {
        let m = 4 * self.n;
        if m == 0 {
            return;
        }
        let mut out = [0.0f32; BATCH];
        let lanes = &self.lanes;
        let rays = [0, 1, 2, 3].map(|a| &lanes[a][..m]);
        self.scene.trace_batch(self.frame, rays, &mut out[..m]);
        for (q, &i) in self.pixels[..self.n].iter().enumerate() {
            // The same sum, in the same order, as sample by sample.
            let mut sum = 0.0;
            for v in &out[4 * q..4 * q + 4] {
                sum += v;
            }
            rad[i] = 0.25 * sum;
        }
        self.n = 0;
    }
}

/// Queue the pixels `span` of row `j` (not on the image border) that are on a class edge and
/// whose neighbours are all inside the image circle into `batch`: their sub-sample rays,
/// interpolated from the neighbours' rays.
fn supersample_span(
    batch: &mut EdgeBatch,
    rays: &Rays,
    ids: &[u8],
    w: usize,
    j: usize,
    span: std::ops::Range<usize>,
    rad: &mut [f32],
) {
    for i in span {
        let idx = j * w + i;
        let neighbours = [ids[idx - 1], ids[idx + 1], ids[idx - w], ids[idx + w]];
        if !class_edge(ids[idx], neighbours) {
            continue;
        }
        let (l, rr, u, dn) = (
            rays.get(idx - 1),
            rays.get(idx + 1),
            rays.get(idx - w),
            rays.get(idx + w),
        );
        if l[3] <= 0.0 || rr[3] <= 0.0 || u[3] <= 0.0 || dn[3] <= 0.0 {
            continue;
        }
        let c = rays.get(idx);
        let subsample = |su: f32, sv: f32| {
            let mut ray = [0.0f32; 4];
            for k in 0..3 {
                ray[k] = c[k] + 0.5 * su * (rr[k] - l[k]) + 0.5 * sv * (dn[k] - u[k]);
            }
            ray[3] = 0.5 * c[3];
            ray
        };
        let subsamples = [
            subsample(-0.25, -0.25),
            subsample(0.25, -0.25),
            subsample(-0.25, 0.25),
            subsample(0.25, 0.25),
        ];
        batch.push(i, subsamples, rad);
    }
}
