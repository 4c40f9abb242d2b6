//! Conservative per-tile culling. The image is cut into [`TILE`] × [`TILE`] pixel tiles; each
//! tile's rays lie in a cone (its centre direction and half-angle, computed once at
//! construction). Per frame, that cone tells what the tile can possibly see: whether any ray can
//! hit the car's bounding sphere or miss the ground, and, when all of them hit the ground, a disc
//! that contains their ground points, which is tested against the road's blocks, the distractors'
//! bins and the shadows' reach. With the camera above the roof, a second disc on the roof's plane
//! tells more of the car ([`CarReach`]): a ray meets the box only on its way between the two
//! planes, so a tile whose discs' bounding rectangle (in the car's frame) misses the box's
//! footprint cannot see the car, and one whose roof disc lies inside the roof sees nothing else.
//! A tile that can only see the ground (or the car, else the ground) runs the ground shading
//! without the parts that cannot touch it, one that sees only the roof shades it without the
//! box test; the result is the same as the full per-pixel trace.

use super::frame::{CarFrame, Frame};
use super::pages::PageBuf;
use super::rays::Rays;
use super::scene::{GroundParts, Scene};

/// Tile side, pixels.
pub const TILE: usize = 16;

/// Extra half-angle (rad) added to each cone against rounding in the per-pixel tests.
const ANGLE_MARGIN: f32 = 1e-3;

/// One tile: its pixels and the cone of their rays (camera frame).
#[derive(Debug, Clone, Copy)]
pub struct Tile {
    /// Pixel columns [x0, x1) and rows [y0, y1).
    pub x0: usize,
    pub x1: usize,
    pub y0: usize,
    pub y1: usize,
    /// Index of its first ray in [`Tiles::rays`].
    pub start: usize,
    /// Whether every pixel is inside the valid image circle.
    pub all_valid: bool,
    /// Whether any pixel is.
    any_valid: bool,
    /// The cone of the valid pixels' rays, when narrower than 45°.
    cone: Option<Cone>,
}

/// A cone of directions.
#[derive(Debug, Clone, Copy)]
struct Cone {
    /// Unit centre direction.
    c: [f32; 3],
    /// cos and sin of the half-angle.
    cos_t: f32,
    sin_t: f32,
    /// The largest angular pixel size, rad.
    alpha_max: f32,
}

/// What a tile needs this frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TileWork {
    /// Every pixel is outside the image circle.
    Outside,
    /// Every ray hits the ground (not the car): only these parts of the ground shading.
    Ground(GroundParts),
    /// Every ray hits the car or else the ground, with only these parts of the ground shading.
    CarOrGround(GroundParts),
    /// Every ray (all inside the image circle) enters the car's box through the roof.
    Roof,
    /// Anything: the full per-pixel trace.
    Full,
}

/// The image's tiles.
#[derive(Debug, Clone)]
pub struct Tiles {
    /// Row-major.
    pub tiles: Vec<Tile>,
    /// The rays (x, y, z, angular size, as in [`Rays`]) in tile order: tile by tile, each
    /// row-major from its `start`, so a tile's rays are read from one contiguous range.
    pub rays: [PageBuf<f32>; 4],
    /// Tiles per row.
    pub across: usize,
}

impl Tiles {
    /// The tiles of a `width` × `height` image with rays `rays`.
    pub fn new(rays: &Rays, width: usize, height: usize) -> Self {
        let mut tiles = Vec::new();
        let mut ordered: [Vec<f32>; 4] = Default::default();
        for y0 in (0..height).step_by(TILE) {
            for x0 in (0..width).step_by(TILE) {
                let (x1, y1) = ((x0 + TILE).min(width), (y0 + TILE).min(height));
                let pixels = || (y0..y1).flat_map(move |j| (x0..x1).map(move |i| j * width + i));
                let start = ordered[0].len();
                for idx in pixels() {
                    let ray = rays.get(idx);
                    for (o, v) in ordered.iter_mut().zip(ray) {
                        o.push(v);
                    }
                }
                let mut sum = [0.0f64; 3];
                let (mut any, mut all) = (false, true);
                for idx in pixels() {
                    let [x, y, z, alpha] = rays.get(idx);
                    if alpha > 0.0 {
                        any = true;
                        sum[0] += x as f64;
                        sum[1] += y as f64;
                        sum[2] += z as f64;
                    } else {
                        all = false;
                    }
                }
                let norm = (sum[0] * sum[0] + sum[1] * sum[1] + sum[2] * sum[2]).sqrt();
                let mut cone = None;
                if any && norm > 1e-9 {
                    let c = sum.map(|v| v / norm);
                    let mut cos_min = 1.0f64;
                    let mut alpha_max = 0.0f32;
                    for [x, y, z, alpha] in pixels().map(|idx| rays.get(idx)).filter(|r| r[3] > 0.0)
                    {
                        alpha_max = alpha_max.max(alpha);
                        let d = [x, y, z].map(f64::from);
                        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                        cos_min = cos_min.min((c[0] * d[0] + c[1] * d[1] + c[2] * d[2]) / n);
                    }
                    let theta = cos_min.clamp(-1.0, 1.0).acos() + ANGLE_MARGIN as f64;
                    // A wide cone (≥ 45°) is not worth bounding.
                    if theta < std::f64::consts::FRAC_PI_4 {
                        cone = Some(Cone {
                            c: c.map(|v| v as f32),
                            cos_t: theta.cos() as f32,
                            sin_t: theta.sin() as f32,
                            alpha_max,
                        });
                    }
                }
                tiles.push(Tile {
                    x0,
                    x1,
                    y0,
                    y1,
                    start,
                    all_valid: all,
                    any_valid: any,
                    cone,
                });
            }
        }
        Tiles {
            tiles,
            rays: ordered.each_ref().map(|lane| PageBuf::from(&lane[..])),
            across: width.div_ceil(TILE),
        }
    }
}

impl Tile {
    /// What the tile needs in frame `f` of `scene`.
    #[inline(always)]
    pub fn work(&self, f: &Frame, scene: &Scene) -> TileWork {
        if !self.any_valid {
            return TileWork::Outside;
        }
        let Some(cone) = &self.cone else {
            return TileWork::Full;
        };
        if f.o[2] <= 0.0 {
            return TileWork::Full;
        }
        let (cos_t, sin_t) = (cone.cos_t, cone.sin_t);
        let c = f.rotate(cone.c);
        let car = f.car.as_ref().is_some_and(|car| {
            // The rays within θ of c miss the sphere seen under the half-angle β from the camera
            // if the angle between c and its centre exceeds θ + β (< 180° here).
            if car.sc2 <= car.sr2 {
                return true;
            }
            let sin_b = (car.sr2 / car.sc2).sqrt();
            let cos_b = (1.0 - sin_b * sin_b).max(0.0).sqrt();
            let cos_tb = cos_t * cos_b - sin_t * sin_b;
            let dist = car.sc2.sqrt();
            let dot = c[0] * car.sc[0] + c[1] * car.sc[1] + c[2] * car.sc[2];
            dot >= dist * (cos_tb - 1e-4)
        });
        // The highest ray: sin(elevation of c + θ).
        let max_dz = c[2] * cos_t + (1.0 - c[2] * c[2]).max(0.0).sqrt() * sin_t;
        if max_dz >= -1e-5 {
            return TileWork::Full;
        }
        // Ground points: within `disc_radius` of the centre ray's.
        let oz = f.o[2];
        let tc = oz / -c[2];
        let (px, py) = (f.o[0] + tc * c[0], f.o[1] + tc * c[1]);
        let r = disc_radius(oz, c, sin_t, max_dz);
        let reach = match &f.car {
            Some(frame) if car => car_reach(frame, f, c, sin_t, max_dz, (px, py, r)),
            _ => CarReach::Missed,
        };
        if reach == CarReach::Roof && self.all_valid {
            return TileWork::Roof;
        }
        // Footprints: t · α · (½ − ½ / d_z) with t = o_z / −d_z and −d_z ≥ −max_dz.
        let w_max = oz / -max_dz * cone.alpha_max * (0.5 + 0.5 / -max_dz) * 1.01;
        let parts = GroundParts {
            road: scene.road_part(px, py, r, w_max),
            distractors: scene.distractors.part((px, py, r), w_max),
            uav_shadow: f.ground_shadow.is_some_and(|s| s.reaches(px, py, r)),
            car_shadow: f.car_shadow.is_some_and(|s| s.reaches(px, py, r)),
            arena_shadows: f.arena_shadows.reaching(px, py, r, w_max),
        };
        match reach {
            CarReach::Missed => TileWork::Ground(parts),
            _ => TileWork::CarOrGround(parts),
        }
    }
}

/// Radius of a disc that holds the points, on a plane `h` below the camera, of the rays within
/// the cone of centre `c` (world frame, pointing down) and sin of the half-angle `sin_t`, the
/// highest of them with d.z = `max_dz`: h sin θ / (cos γ_c · cos γ_max) (law of sines in the
/// triangle camera, centre point, other point; γ the nadir angles), with a margin.
#[inline]
fn disc_radius(h: f32, c: [f32; 3], sin_t: f32, max_dz: f32) -> f32 {
    h * sin_t / (-c[2] * -max_dz) * 1.001 + BOX_MARGIN
}

/// What of the car a tile's rays can meet.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum CarReach {
    /// Nothing.
    Missed,
    /// Only the roof: every ray enters the box through it.
    Roof,
    /// Anything.
    Maybe,
}

/// Margin (m) of the box tests against rounding in the per-pixel slab test.
const BOX_MARGIN: f32 = 1e-3;

/// What of the car `car` the rays within the cone (centre `c`, world frame, sin of the half-angle
/// `sin_t`, all pointing down, the highest with d.z = `max_dz`) can meet, given the disc
/// `ground` = (x, y, radius) that holds their ground points. With the camera above the roof, a
/// ray crosses the heights of the box (0 to the roof) between its roof-plane point and its ground
/// point, inside the convex hull of the two discs; the box's footprint is a rectangle in the
/// car's frame.
#[inline]
fn car_reach(
    car: &CarFrame,
    f: &Frame,
    c: [f32; 3],
    sin_t: f32,
    max_dz: f32,
    ground: (f32, f32, f32),
) -> CarReach {
    let h = f.o[2] - car.top;
    if h <= BOX_MARGIN {
        return CarReach::Maybe;
    }
    // The roof-plane disc, as the ground disc in `Tile::work` at height h.
    let tc = h / -c[2];
    let (tx, ty) = (f.o[0] + tc * c[0], f.o[1] + tc * c[1]);
    let rt = disc_radius(h, c, sin_t, max_dz);
    let to_car = |x: f32, y: f32| {
        let (dx, dy) = (x - f.o[0], y - f.o[1]);
        (
            car.lo[0] + dx * car.cos + dy * car.sin,
            car.lo[1] - dx * car.sin + dy * car.cos,
        )
    };
    let (ut, vt) = to_car(tx, ty);
    let (gx, gy, rg) = ground;
    let (ug, vg) = to_car(gx, gy);
    let (hl, hw) = (car.hl + BOX_MARGIN, car.hw + BOX_MARGIN);
    let outside = (ut - rt).min(ug - rg) > hl
        || (ut + rt).max(ug + rg) < -hl
        || (vt - rt).min(vg - rg) > hw
        || (vt + rt).max(vg + rg) < -hw;
    if outside {
        CarReach::Missed
    } else if ut.abs() + rt <= car.hl - BOX_MARGIN && vt.abs() + rt <= car.hw - BOX_MARGIN {
        CarReach::Roof
    } else {
        CarReach::Maybe
    }
}
