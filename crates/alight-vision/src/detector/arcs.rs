//! Elliptical arcs in contours that are not ellipses as a whole (candidate source 3 of
//! [`super::candidates`]), and pairs of partial arcs joined across two contours.
//!
//! A ring's edge joined to a shadow, the square's border or the cross is one contour with a long
//! elliptical run. Seeds (the whole contour's fit, and windows of a half, a quarter and an eighth
//! of its points) are fitted; the seed with the most inliers over the whole contour is refined on
//! its inliers and kept if they cover enough of the ellipse ([`ArcFit::Full`]).
//!
//! A structure's shadow edge crossing the ring joins the ring to the square's border on both
//! sides: the ring's outer edge is then split between two hole contours (the two parts of the
//! white gap), each holding about half of it. Two such halves ([`ArcFit::Partial`]) that agree
//! on the ellipse are joined, refitted and judged together.

use super::contours::Contour;
use super::ellipse::{fit_ellipse, Ellipse};
use super::DetectorConfig;
use imageproc::point::Point;

/// Bins of ellipse parameter angle for an arc's coverage.
const COVERAGE_BINS: usize = 36;
/// Seed windows tried per contour and window length at most.
const MAX_SEEDS: usize = 16;
/// A run of inliers along a contour bridges breaks of this many points.
const RUN_BREAK_POINTS: usize = 3;
/// The longest run of an arc's inliers along its contour holds at least this part of them.
const MIN_RUN_FRACTION: f64 = 0.35;
/// Seeds refined per contour, best first.
const TOP_SEEDS: usize = 3;
/// Smallest coverage of any accepted arc and of a partial arc worth joining, degrees.
const MIN_COVERAGE_DEG: f64 = 100.0;
/// A joined pair of partial arcs may leave no longer gap inside the image, degrees: the halves of
/// a ring split by a shadow's edge leave only the edge's width uncovered.
const PAIR_MAX_GAP_DEG: f64 = 40.0;
/// An arc's uncovered part (inside the image) is either small, or mostly one gap (where a shadow
/// or the border swallowed the ring's edge): an ellipse hugging the four sides of the square
/// leaves four gaps between them.
const SCATTERED_GAPS_FROM_DEG: f64 = 60.0;
const ONE_GAP_FRACTION: f64 = 0.6;

/// An arc's ellipse, by whether its inliers cover enough of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum ArcFit {
    /// Covers enough: a candidate (with the longest uncovered run inside the image, degrees).
    Full(Ellipse, f64),
    /// Covers too little, but [`MIN_COVERAGE_DEG`] in one unbroken run: worth joining.
    Partial(Ellipse),
}

/// Reusable buffers of the arc search.
#[derive(Debug, Default)]
pub(crate) struct ArcScratch {
    inliers: Vec<[f64; 2]>,
    near: Vec<[f64; 2]>,
}

impl ArcScratch {
    /// Buffers for the border points of a `w × h` frame's longest contours.
    pub(crate) fn for_frame(w: usize, h: usize) -> Self {
        let n = (w + h) * 8;
        ArcScratch {
            inliers: Vec::with_capacity(n),
            near: Vec::with_capacity(n),
        }
    }
}

fn as_f64(p: &Point<i32>) -> [f64; 2] {
    [f64::from(p.x), f64::from(p.y)]
}

/// The largest ring major axis a height allows, over the ring's diameter on the optical axis: a
/// ring seen off the axis is smaller (farther), or up to θ/sin θ wider across (the fisheye's
/// tangential stretch).
pub(crate) const MAX_RING_OVER_EXPECTED: f64 = 1.6;

/// Whether `e` is a usable ring (size, axis ratio, residual).
pub(crate) fn acceptable(
    cfg: &DetectorConfig,
    e: &Ellipse,
    rms_px: f64,
    w: usize,
    h: usize,
) -> bool {
    let [a, b] = e.semi_axes;
    b >= cfg.min_semi_minor_px
        && a <= w.max(h) as f64
        && b / a >= cfg.min_axis_ratio
        && rms_px <= cfg.max_fit_rms_px + cfg.max_fit_rms_rel * b
}

/// `e` refitted three times on the points of `source` within `tol` of it; `None` if a refit fails.
fn refine(
    mut e: Ellipse,
    source: &[[f64; 2]],
    tol: f64,
    inliers: &mut Vec<[f64; 2]>,
) -> Option<(Ellipse, f64)> {
    let mut rms = f64::INFINITY;
    for _ in 0..3 {
        let nz = e.normaliser();
        inliers.clear();
        inliers.extend(
            source
                .iter()
                .copied()
                .filter(|&p| nz.radial_distance(p).abs() <= tol),
        );
        let f = fit_ellipse(inliers.iter().copied())?;
        e = f.ellipse;
        rms = f.rms_px;
    }
    // The inliers of the final ellipse, for judging its coverage.
    let nz = e.normaliser();
    inliers.clear();
    inliers.extend(
        source
            .iter()
            .copied()
            .filter(|&p| nz.radial_distance(p).abs() <= tol),
    );
    Some((e, rms))
}

/// How the inliers of an ellipse cover it, degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Coverage {
    /// Covered by inliers (a bin counts with two, or one on an ellipse too small for two).
    covered: f64,
    /// The part of the ellipse inside the image.
    in_image: f64,
    /// Longest run of covered bins.
    longest_run: f64,
    /// Longest run of uncovered bins inside the image.
    longest_gap: f64,
}

fn coverage(e: &Ellipse, inliers: &[[f64; 2]], w: usize, h: usize) -> Coverage {
    let mut bins = [0u8; COVERAGE_BINS];
    for &p in inliers {
        let t = e.parameter_of(p) + std::f64::consts::PI;
        let b =
            ((t / std::f64::consts::TAU * COVERAGE_BINS as f64) as usize).min(COVERAGE_BINS - 1);
        bins[b] = bins[b].saturating_add(1);
    }
    // Contour points are about a pixel apart: a ring of 12 px radius has two per bin.
    let perimeter = std::f64::consts::PI * (e.semi_axes[0] + e.semi_axes[1]);
    let per_bin = if perimeter >= 4.0 * COVERAGE_BINS as f64 {
        2
    } else {
        1
    };
    let mut covered = [false; COVERAGE_BINS];
    let mut inside = [false; COVERAGE_BINS];
    for k in 0..COVERAGE_BINS {
        let t =
            (k as f64 + 0.5) / COVERAGE_BINS as f64 * std::f64::consts::TAU - std::f64::consts::PI;
        let q = e.point_at(t);
        inside[k] = q[0] >= 1.0 && q[1] >= 1.0 && q[0] <= w as f64 - 2.0 && q[1] <= h as f64 - 2.0;
        covered[k] = bins[k] >= per_bin;
    }
    // Longest cyclic run of bins for which `f` holds.
    let longest = |f: &dyn Fn(usize) -> bool| {
        let (mut best, mut run) = (0usize, 0usize);
        for k in 0..2 * COVERAGE_BINS {
            run = if f(k % COVERAGE_BINS) { run + 1 } else { 0 };
            best = best.max(run.min(COVERAGE_BINS));
        }
        best
    };
    let deg = |bins: usize| bins as f64 * 360.0 / COVERAGE_BINS as f64;
    Coverage {
        covered: deg(covered.iter().filter(|&&c| c).count()),
        in_image: deg(inside.iter().filter(|&&c| c).count()),
        longest_run: deg(longest(&|k| covered[k])),
        longest_gap: deg(longest(&|k| inside[k] && !covered[k])),
    }
}

/// Judge a refined ellipse: full when its inliers cover `arc_min_coverage_deg` of its in-image
/// part (a ring clipped by the image border can show no more) and at least
/// [`MIN_COVERAGE_DEG`] in all; partial when one unbroken run covers [`MIN_COVERAGE_DEG`].
fn judge(
    cfg: &DetectorConfig,
    e: Ellipse,
    inliers: &[[f64; 2]],
    w: usize,
    h: usize,
) -> Option<ArcFit> {
    let c = coverage(&e, inliers, w, h);
    let needed = (cfg.arc_min_coverage_deg * c.in_image / 360.0).max(MIN_COVERAGE_DEG);
    let uncovered = (c.in_image - c.covered).max(0.0);
    let one_gap =
        uncovered <= SCATTERED_GAPS_FROM_DEG || c.longest_gap >= ONE_GAP_FRACTION * uncovered;
    if c.covered >= needed && one_gap {
        Some(ArcFit::Full(e, c.longest_gap))
    } else if c.longest_run >= MIN_COVERAGE_DEG {
        Some(ArcFit::Partial(e))
    } else {
        None
    }
}

/// The ellipse of the longest elliptical run of `c`'s points. `whole` is the whole contour's fit
/// (whatever its residual), the first seed: a ring with a small bump is close to it.
/// `expected_ring_px` (the ring's diameter at the image centre from the height) bounds the seeds.
pub(crate) fn arc_fit(
    c: Contour<'_>,
    whole: Option<Ellipse>,
    expected_ring_px: Option<f64>,
    cfg: &DetectorConfig,
    w: usize,
    h: usize,
    s: &mut ArcScratch,
) -> Option<ArcFit> {
    let n = c.points.len();
    let at = |i: usize| as_f64(&c.points[i % n]);
    let tol = cfg.arc_inlier_px;
    // A seed's score: its longest run of inliers along the contour (breaks of up to
    // RUN_BREAK_POINTS points bridged), cyclically. An ellipse hugging the square's four sides
    // has as many inliers as the ring's arc, in four short runs.
    let count = |e: &Ellipse| {
        let nz = e.normaliser();
        let (mut best, mut run, mut since) = (0usize, 0usize, 0usize);
        // The run open at the start (joined to the one open at the end, cyclically).
        let mut first: Option<usize> = None;
        for p in c.points {
            if nz.radial_distance(as_f64(p)).abs() <= tol {
                run += since + 1;
                since = 0;
            } else {
                since += 1;
                if since > RUN_BREAK_POINTS {
                    first.get_or_insert(run);
                    best = best.max(run);
                    (run, since) = (0, 0);
                }
            }
        }
        match first {
            Some(f) => best.max(run + since + f),
            None => run,
        }
        .min(n)
    };
    // With a height, a seed's major axis is bounded by the ring's expected size
    // ([`MAX_RING_OVER_EXPECTED`]); its inner edge is 0.8 of it.
    let largest = expected_ring_px.map_or(4.0 * w.max(h) as f64, |d| MAX_RING_OVER_EXPECTED * d);
    let smallest = expected_ring_px.map_or(0.0, |d| 0.15 * d);
    let plausible = |e: &Ellipse, rms: f64| {
        let [a, b] = e.semi_axes;
        rms <= 1.0 && b >= cfg.min_semi_minor_px && (smallest..=largest).contains(&(2.0 * a))
    };
    // The best seeds, most first: the refined fit of the best may still be judged scattered.
    let mut best: [Option<(usize, Ellipse)>; TOP_SEEDS] = [None; TOP_SEEDS];
    let mut offer = |k: usize, e: Ellipse| {
        if best.iter().flatten().any(|(_, b)| similar(b, &e)) {
            return;
        }
        if let Some(slot) = best.iter().position(|b| b.is_none_or(|(bk, _)| k > bk)) {
            best[slot..].rotate_right(1);
            best[slot] = Some((k, e));
        }
    };
    if let Some(e) = whole.filter(|e| plausible(e, 0.0)) {
        offer(count(&e), e);
    }
    // Seeds of a half, a quarter and an eighth of the contour: short quantised arcs fit small
    // eccentric ellipses (worst on small rings), long seeds may straddle a junction.
    for div in [2, 4, 8] {
        let m = (n / div).clamp(12, 160).min(n);
        let step = (m / 2).max(n / MAX_SEEDS).max(1);
        for start in (0..n).step_by(step) {
            let Some(f) = fit_ellipse((start..start + m).map(at)) else {
                continue;
            };
            // Seeds are only loosely constrained (the refined fit must pass the tests).
            if !plausible(&f.ellipse, f.rms_px) {
                continue;
            }
            offer(count(&f.ellipse), f.ellipse);
        }
    }
    s.near.clear();
    s.near.extend(c.points.iter().map(as_f64));
    let mut partial = None;
    for &(_, seed) in best.iter().flatten() {
        let Some((e, rms)) = refine(seed, &s.near, tol, &mut s.inliers) else {
            continue;
        };
        // The ring's edge is one stretch of the contour (or two, around a junction); inliers
        // scattered along it are a wiggly contour crossing the ellipse again and again.
        let scattered = (count(&e) as f64) < MIN_RUN_FRACTION * s.inliers.len() as f64;
        if scattered || !acceptable(cfg, &e, rms, w, h) {
            continue;
        }
        match judge(cfg, e, &s.inliers, w, h) {
            Some(full @ ArcFit::Full(..)) => return Some(full),
            Some(p @ ArcFit::Partial(_)) => partial = partial.or(Some(p)),
            None => {}
        }
    }
    partial
}

/// Whether two seed ellipses are nearly the same (one of them is enough to refine).
fn similar(a: &Ellipse, b: &Ellipse) -> bool {
    let d = (a.centre[0] - b.centre[0]).hypot(a.centre[1] - b.centre[1]);
    d < 0.1 * a.semi_axes[1].min(b.semi_axes[1]) + 0.5
        && (a.semi_axes[0] / b.semi_axes[0] - 1.0).abs() < 0.1
        && (a.semi_axes[1] / b.semi_axes[1] - 1.0).abs() < 0.1
}

/// Two partial arcs of one ring (its edge split between two contours) joined: `e` refitted on
/// the points of both contours; `None` unless the joined arc is acceptable, covers enough and
/// leaves no gap longer than [`PAIR_MAX_GAP_DEG`] inside the image.
pub(crate) fn paired_fit(
    a: Contour<'_>,
    b: Contour<'_>,
    e: &Ellipse,
    cfg: &DetectorConfig,
    w: usize,
    h: usize,
    s: &mut ArcScratch,
) -> Option<Ellipse> {
    s.near.clear();
    s.near.extend(a.points.iter().chain(b.points).map(as_f64));
    let (e, rms) = refine(*e, &s.near, cfg.arc_inlier_px, &mut s.inliers)?;
    if !acceptable(cfg, &e, rms, w, h) {
        return None;
    }
    match judge(cfg, e, &s.inliers, w, h)? {
        ArcFit::Full(e, gap) if gap <= PAIR_MAX_GAP_DEG => Some(e),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use imageproc::contours::BorderType;

    const W: usize = 200;
    const H: usize = 200;

    fn contour(points: &[Point<i32>]) -> Contour<'_> {
        Contour {
            points,
            border_type: BorderType::Hole,
            parent: None,
        }
    }

    /// Pixel points of the circle of radius `r` about (100, 100) from `from` to `to` degrees.
    fn arc(r: f64, from: f64, to: f64) -> Vec<Point<i32>> {
        let n = ((to - from).to_radians() * r).ceil() as usize;
        (0..=n)
            .map(|k| {
                let t = (from + (to - from) * k as f64 / n as f64).to_radians();
                Point::new(
                    (100.0 + r * t.cos()).round() as i32,
                    (100.0 + r * t.sin()).round() as i32,
                )
            })
            .collect()
    }

    /// Pixel points of the straight segment from `a` to `b`.
    fn segment(a: [f64; 2], b: [f64; 2]) -> Vec<Point<i32>> {
        let n = (b[0] - a[0]).hypot(b[1] - a[1]).ceil() as usize;
        (0..=n)
            .map(|k| {
                let f = k as f64 / n as f64;
                Point::new(
                    (a[0] + f * (b[0] - a[0])).round() as i32,
                    (a[1] + f * (b[1] - a[1])).round() as i32,
                )
            })
            .collect()
    }

    /// [`arc_fit`] of `points` without a whole-contour seed, default configuration.
    fn fit(points: &[Point<i32>], expected_ring_px: f64, s: &mut ArcScratch) -> Option<ArcFit> {
        let cfg = DetectorConfig::default();
        arc_fit(contour(points), None, Some(expected_ring_px), &cfg, W, H, s)
    }

    fn assert_circle(e: &Ellipse, r: f64) {
        assert!(
            (e.centre[0] - 100.0).abs() < 0.7 && (e.centre[1] - 100.0).abs() < 0.7,
            "{e:?}"
        );
        assert!(
            (e.semi_axes[0] - r).abs() < 0.7 && (e.semi_axes[1] - r).abs() < 0.7,
            "{e:?}"
        );
    }

    #[test]
    fn a_small_whole_ring_is_a_full_arc() {
        // 11 px radius: about two contour points per coverage bin.
        let points = arc(11.0, 0.0, 359.0);
        let fit = fit(&points, 22.0, &mut ArcScratch::default());
        let Some(ArcFit::Full(e, _)) = fit else {
            panic!("{fit:?}")
        };
        assert_circle(&e, 11.0);
    }

    #[test]
    fn a_ring_split_by_a_shadow_edge_joins_from_its_halves() {
        // Each hole contour of the white gap: half of the ring's outer edge, then the shadow's
        // edge out to the square's border and around it.
        let r = 14.0;
        let mut upper = arc(r, 185.0, 355.0);
        upper.extend(segment([114.0, 98.0], [125.0, 98.0]));
        upper.extend(segment([125.0, 98.0], [125.0, 75.0]));
        upper.extend(segment([125.0, 75.0], [75.0, 75.0]));
        upper.extend(segment([75.0, 75.0], [75.0, 98.0]));
        let mut lower = arc(r, 5.0, 175.0);
        lower.extend(segment([86.0, 102.0], [75.0, 102.0]));
        lower.extend(segment([75.0, 102.0], [75.0, 125.0]));
        lower.extend(segment([75.0, 125.0], [125.0, 125.0]));
        lower.extend(segment([125.0, 125.0], [125.0, 102.0]));
        let cfg = DetectorConfig::default();
        let mut s = ArcScratch::default();
        let halves = [&upper, &lower].map(|p| fit(p, 28.0, &mut s));
        let [Some(ArcFit::Partial(a)), Some(ArcFit::Partial(_))] = halves else {
            panic!("{halves:?}")
        };
        let e = paired_fit(contour(&upper), contour(&lower), &a, &cfg, W, H, &mut s).unwrap();
        assert_circle(&e, r);
    }

    #[test]
    fn the_square_is_no_ring() {
        // An ellipse hugging the square's four sides has inliers in four short runs.
        let mut points = segment([70.0, 70.0], [130.0, 70.0]);
        points.extend(segment([130.0, 70.0], [130.0, 130.0]));
        points.extend(segment([130.0, 130.0], [70.0, 130.0]));
        points.extend(segment([70.0, 130.0], [70.0, 70.0]));
        let cfg = DetectorConfig::default();
        let fit = fit(&points, 50.0, &mut ArcScratch::default());
        assert!(!matches!(fit, Some(ArcFit::Full(..))), "{fit:?}");
        // Nor do two such squares' partial arcs join.
        if let Some(ArcFit::Partial(e)) = fit {
            let s = &mut ArcScratch::default();
            assert!(paired_fit(contour(&points), contour(&points), &e, &cfg, W, H, s).is_none());
        }
    }
}
