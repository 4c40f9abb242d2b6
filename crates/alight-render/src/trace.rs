//! Tracing one (sub-)frame into the radiance and class buffers: one sample per pixel centre,
//! tile by tile (each tile doing only the work its cone allows, see [`super::tiles`]), then a
//! 2 × 2 re-render of the pixels on silhouette edges. A band of tile rows, or an image row for
//! the edges, depends on nothing but the frame and the static data, so the passes run band by
//! band on this thread or on rayon's pool with bit-identical results.

use super::frame::Frame;
use super::rays::Rays;
use super::scene::{
    meets_ground, GatherScratch, GroundParts, Scene, ID_GROUND, ID_OUTSIDE, ID_ROOF, ID_SKY,
};
use super::texture::{BATCH, MAX_BATCH};
use super::tiles::{Tile, TileWork, Tiles, TILE};

/// Pixels of a full tile: the most one ground batch takes.
const TILE_PIXELS: usize = TILE * TILE;
const _: () = assert!(TILE_PIXELS <= MAX_BATCH && EDGE_RAYS <= MAX_BATCH);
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
    /// radiance and class rows (`rad` and `ids`, from the band's first image row), working in
    /// `scratch`.
    #[allow(clippy::too_many_arguments)] // The band, its buffers and its scratch.
    #[inline(always)] // into the pass compiled for the CPU's instruction set (`isa`)
    pub fn band(
        &self,
        tiles: &Tiles,
        band: &[Tile],
        works: &[TileWork],
        rad: &mut [f32],
        ids: &mut [u8],
        scratch: &mut TraceScratch,
    ) {
        trace_band(
            self.scene, self.frame, tiles, band, works, self.width, rad, ids, scratch,
        );
    }

    /// Re-render the silhouette-edge pixels of the rows from `j0` (found by [`find_edges`])
    /// with 2 × 2 samples, `rad` their radiance (whole rows); `ids` holds the whole image's
    /// classes. The image's first and last rows are left as they are (their neighbours are not
    /// all in the image). Working in `scratch`, the rows' edge pixels are found first, then
    /// their sub-sample rays interpolated [`EDGE_CHUNK`] pixels at a time (a tight loop, so
    /// that the reads of the rays, which are rarely in cache, overlap), then traced in batches
    /// of [`EDGE_RAYS`].
    #[inline(always)] // into the pass compiled for the CPU's instruction set (`isa`)
    pub fn supersample_rows(
        &self,
        rays: &Rays,
        ids: &[u8],
        j0: usize,
        rad: &mut [f32],
        scratch: &mut TraceScratch,
    ) {
        let (w, height) = (self.width, ids.len() / self.width);
        let TraceScratch { edges, gather, .. } = scratch;
        edges.pixels.clear();
        for r in 0..rad.len() / w {
            let j = j0 + r;
            if j == 0 || j + 1 >= height {
                continue;
            }
            find_edges(ids, w, j, &mut edges.pixels);
        }
        let first = j0 * w;
        let EdgeScratch {
            pixels,
            lanes,
            at,
            out,
        } = edges;
        for chunk in pixels.chunks(EDGE_CHUNK) {
            let m = subsample_rays(rays, w, chunk, lanes, at);
            for b in (0..m).step_by(EDGE_PIXELS) {
                let q = (m - b).min(EDGE_PIXELS);
                let span = 4 * b..4 * (b + q);
                let batch = [0, 1, 2, 3].map(|a| &lanes[a][span.clone()]);
                self.scene
                    .trace_batch::<EDGE_RAYS>(self.frame, batch, &mut out[..4 * q], gather);
                for (p, &idx) in at[b..b + q].iter().enumerate() {
                    // The same sum, in the same order, as sample by sample.
                    let mut sum = 0.0;
                    for v in &out[4 * p..4 * p + 4] {
                        sum += v;
                    }
                    rad[idx as usize - first] = 0.25 * sum;
                }
            }
        }
    }
}

/// Trace one band of tiles (a row of them, `works` their work this frame) into the band's
/// radiance and class rows (`rad` and `ids`, from the band's first image row, `width` a row).
#[allow(clippy::too_many_arguments)] // The private body of Tracer::band.
#[inline(always)]
fn trace_band(
    scene: &Scene,
    f: &Frame,
    tiles: &Tiles,
    band: &[Tile],
    works: &[TileWork],
    width: usize,
    rad: &mut [f32],
    ids: &mut [u8],
    scratch: &mut TraceScratch,
) {
    let TraceScratch {
        radiance: t_rad,
        ids: t_ids,
        which: ground,
        gather,
        ..
    } = scratch;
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
                // Every pixel's radiance is written below; the classes are, except in a
                // tile of ground only.
                if matches!(work, TileWork::Ground(_)) && tile.all_valid {
                    // Every ray hits the ground: one batch over the tile.
                    scene.ground_batch(f, parts, rays, &mut t_rad[..count], &mut gather.ground);
                    t_ids[..count].fill(ID_GROUND);
                } else {
                    // Row by row, the car (or the image circle's border) first (and for a tile
                    // that may see anything, the sky); the rays left for the ground gathered
                    // over the tile and shaded in one batch.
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
                    scene.ground_gathered(f, parts, rays, &ground[..m], &mut t_rad[..], gather);
                }
                for r in 0..th {
                    copy_row(&mut rad[row(r)], &t_rad[own(r)]);
                    copy_row(&mut ids[row(r)], &t_ids[own(r)]);
                }
            }
        }
    }
}

/// The working arrays of the tracing of one band (a tile's radiance, classes and ground rays,
/// and the ground batches' scratch), kept from band to band and frame to frame so that a tile
/// starts without clearing them.
#[derive(Debug, Clone)]
pub struct TraceScratch {
    radiance: [f32; TILE_PIXELS],
    ids: [u8; TILE_PIXELS],
    which: [usize; TILE_PIXELS],
    gather: GatherScratch,
    edges: EdgeScratch,
}

impl TraceScratch {
    /// Zeroed arrays, for bands of at most `band_pixels` pixels.
    pub fn new(band_pixels: usize) -> Self {
        TraceScratch {
            radiance: [0.0; TILE_PIXELS],
            ids: [ID_GROUND; TILE_PIXELS],
            which: [0; TILE_PIXELS],
            gather: GatherScratch::default(),
            edges: EdgeScratch::new(band_pixels),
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
#[inline(always)]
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
#[inline(always)]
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

/// Append to `found` the pixels (image indices) of row `j` (not the first or last) whose class
/// differs from a 4-neighbour's, for re-rendering with 2 × 2 samples; `ids` holds the whole
/// image's classes. The row is scanned in spans of [`EDGE_SPAN`] with a test that vectorises;
/// only the edge pixels of a span are visited.
#[inline(always)]
fn find_edges(ids: &[u8], w: usize, j: usize, found: &mut Vec<u32>) {
    let mut i0 = 1;
    while i0 < w - 1 {
        let i1 = (i0 + EDGE_SPAN).min(w - 1);
        let at_row = |dj: usize, di: isize| {
            let start = ((j + dj - 1) * w + i0).wrapping_add_signed(di);
            &ids[start..start + (i1 - i0)]
        };
        let (centre, left, right, up, down) = (
            at_row(1, 0),
            at_row(1, -1),
            at_row(1, 1),
            at_row(0, 0),
            at_row(2, 0),
        );
        let mut edges = span_edges(centre, [left, right, up, down]);
        while edges != 0 {
            let i = i0 + edges.trailing_zeros() as usize;
            edges &= edges - 1;
            // Within the capacity reserved (a band's pixels): no allocation.
            found.push((j * w + i) as u32);
        }
        i0 = i1;
    }
}

/// Which pixels of `centre` (classes, at most [`EDGE_SPAN`]) are on a silhouette edge, given
/// the classes of their left, right, upper and lower neighbours (slices as long as `centre`):
/// bit k for the k-th. A full span is tested with a fixed trip count, so that the test
/// vectorises over the whole span at once.
#[inline(always)]
fn span_edges(centre: &[u8], neighbours: [&[u8]; 4]) -> u32 {
    const _: () = assert!(EDGE_SPAN <= 32);
    let full = <&[u8; EDGE_SPAN]>::try_from(centre);
    let [l, r, u, d] = neighbours.map(<&[u8; EDGE_SPAN]>::try_from);
    let mut edges = 0u32;
    if let (Ok(c), Ok(l), Ok(r), Ok(u), Ok(d)) = (full, l, r, u, d) {
        for k in 0..EDGE_SPAN {
            edges |= u32::from(class_edge(c[k], [l[k], r[k], u[k], d[k]])) << k;
        }
        return edges;
    }
    let [l, r, u, d] = neighbours;
    for k in 0..centre.len().min(EDGE_SPAN) {
        edges |= u32::from(class_edge(centre[k], [l[k], r[k], u[k], d[k]])) << k;
    }
    edges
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

/// Sub-sample rays per batch: four per pixel.
const EDGE_RAYS: usize = 64;
/// Pixels per batch of sub-samples.
const EDGE_PIXELS: usize = EDGE_RAYS / 4;
/// Edge pixels whose sub-sample rays are interpolated in one pass.
const EDGE_CHUNK: usize = 256;

/// The edge pixels of a band of rows and their sub-sample rays (see
/// [`Tracer::supersample_rows`]).
#[derive(Debug)]
struct EdgeScratch {
    /// The band's edge pixels, image indices (capacity: the band's pixels).
    pixels: Vec<u32>,
    /// The sub-sample rays of a chunk of them, `[x, y, z, alpha]`, four per pixel.
    lanes: [[f32; 4 * EDGE_CHUNK]; 4],
    /// The pixels (image indices) whose rays are in `lanes`.
    at: [u32; EDGE_CHUNK],
    /// The traced sub-samples of one batch.
    out: [f32; EDGE_RAYS],
}

impl Clone for EdgeScratch {
    /// A copy with the same capacity (a derived clone would drop it, and the copy would then
    /// allocate while rendering).
    fn clone(&self) -> Self {
        let mut pixels = Vec::with_capacity(self.pixels.capacity());
        pixels.extend_from_slice(&self.pixels);
        EdgeScratch { pixels, ..*self }
    }
}

impl EdgeScratch {
    fn new(band_pixels: usize) -> Self {
        EdgeScratch {
            pixels: Vec::with_capacity(band_pixels),
            lanes: [[0.0; 4 * EDGE_CHUNK]; 4],
            at: [0; EDGE_CHUNK],
            out: [0.0; EDGE_RAYS],
        }
    }
}

/// The 2 × 2 sub-sample rays of the edge pixels `chunk` (image indices, at most
/// [`EDGE_CHUNK`], not on the image border) whose four neighbours are inside the image circle,
/// interpolated from the neighbours' rays, written to `lanes` (four per pixel) and their
/// pixels to `at`; returns how many pixels.
#[inline(always)]
fn subsample_rays(
    rays: &Rays,
    w: usize,
    chunk: &[u32],
    lanes: &mut [[f32; 4 * EDGE_CHUNK]; 4],
    at: &mut [u32; EDGE_CHUNK],
) -> usize {
    let mut m = 0;
    let table = rays.table();
    for &p in chunk.iter().take(EDGE_CHUNK) {
        let idx = p as usize;
        let (l, rr, u, dn) = (
            table[idx - 1],
            table[idx + 1],
            table[idx - w],
            table[idx + w],
        );
        if l[3] <= 0.0 || rr[3] <= 0.0 || u[3] <= 0.0 || dn[3] <= 0.0 {
            continue;
        }
        let c = table[idx];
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
        for (s, ray) in subsamples.iter().enumerate() {
            for (lane, &v) in lanes.iter_mut().zip(ray) {
                lane[4 * m + s] = v;
            }
        }
        at[m] = p;
        m += 1;
    }
    m
}
