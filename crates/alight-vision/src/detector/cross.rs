//! Cross confirmation inside a ring candidate, by regime of the ring's minor axis (§4):
//! small (< 30 px): closing + four closed areas of similar size; medium (30–150 px): Guo–Hall
//! skeleton, the two longest lines cross near the ellipse centre; large (> 150 px): the cross's
//! borders as two pairs of parallel lines (also without a complete ring, Fig. 7b).

use super::contours::Contours;
use super::ellipse::Ellipse;
use super::lines::{hough_lines, Lens, Line, View};
use super::spokes::confirm_spokes;
use super::thinning::guo_hall;
use super::DetectorConfig;
use imageproc::contours::BorderType;

/// Reusable buffers of the confirmation stages.
#[derive(Debug, Default)]
pub(crate) struct Scratch {
    pub roi: Vec<u8>,
    pub roi2: Vec<u8>,
    pub stack: Vec<u32>,
    pub points: Vec<[f64; 2]>,
    pub acc: Vec<u32>,
    pub lines: Vec<Line>,
}

impl Scratch {
    /// Buffers reserved for regions up to a whole `w × h` frame.
    pub(crate) fn for_frame(w: usize, h: usize) -> Self {
        let n = w * h;
        Scratch {
            roi: Vec::with_capacity(n),
            roi2: Vec::with_capacity(n),
            stack: Vec::with_capacity(n),
            points: Vec::with_capacity(n / 4),
            acc: Vec::with_capacity(super::lines::accumulator_len(w, h)),
            lines: Vec::with_capacity(256),
        }
    }
}

/// Result of a confirmation: the pattern centre (pixels) and a confidence in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Confirmed {
    pub centre: [f64; 2],
    pub confidence: f64,
}

/// Integer ROI `[u0, v0, u1, v1)` of an ellipse's bounding box, grown by `pad`, clipped.
fn roi_of(e: &Ellipse, pad: f64, w: usize, h: usize) -> Option<[usize; 4]> {
    let b = e.bounding_box();
    let u0 = (b[0] - pad).floor().max(0.0);
    let v0 = (b[1] - pad).floor().max(0.0);
    let u1 = (b[2] + pad).ceil().min(w as f64);
    let v1 = (b[3] + pad).ceil().min(h as f64);
    if !(u0.is_finite() && v0.is_finite() && u1.is_finite() && v1.is_finite()) {
        return None;
    }
    let r = [u0 as usize, v0 as usize, u1 as usize, v1 as usize];
    (r[2] > r[0] + 2 && r[3] > r[1] + 2).then_some(r)
}

/// How far (pixels) the cross's crossing may lie from the centre of the ring's ellipse `outer`
/// in a `w` × `h` image: `centre_tolerance` times the semi-minor axis, or times the mean of the
/// semi-axes when the ellipse reaches beyond the image border. A ring cut by the border is fitted
/// to part of its outline, and its centre is less sure (a rendered frame with the pattern's
/// centre 12 px beyond the border: the fitted centre 21 px from it, the crossing found 18 px from
/// the fitted centre, the semi-minor axis's tolerance 16 px; the semi-major axis's, 29 px, let in
/// crossings too far from the pattern's centre on other frames).
fn crossing_tolerance(outer: &Ellipse, w: usize, h: usize, cfg: &DetectorConfig) -> f64 {
    let [major, minor] = outer.semi_axes;
    cfg.centre_tolerance
        * if outer.leaves_image(w, h) {
            0.5 * (major + minor)
        } else {
            minor
        }
}

/// Small regime: 3 × 3 closing of the binary image in the ring's box, then the background
/// components inside the ring (normalised radius < `small_mask_radius`): exactly four large ones
/// of similar area. A strongly foreshortened ring (minor axis under
/// `small_no_closing_below_px`) leaves quadrants only a pixel or two wide, which the closing
/// fills: there the test is repeated without it. Failing both, the grey image's four spokes
/// ([`confirm_spokes`]): a shadow's edge across the pattern cuts the binary quadrants.
#[allow(clippy::too_many_arguments)]
pub(crate) fn confirm_small(
    bin: &[u8],
    gray: &[u8],
    w: usize,
    h: usize,
    outer: &Ellipse,
    cfg: &DetectorConfig,
    s: &mut Scratch,
) -> Option<Confirmed> {
    four_areas(bin, w, h, outer, cfg, s, true)
        .or_else(|| {
            (outer.minor_axis_px() < cfg.small_no_closing_below_px)
                .then(|| four_areas(bin, w, h, outer, cfg, s, false))
                .flatten()
        })
        .or_else(|| {
            confirm_spokes(gray, w, h, outer, cfg)
                .map(|(confidence, centre)| Confirmed { centre, confidence })
        })
}

#[allow(clippy::too_many_arguments)]
fn four_areas(
    bin: &[u8],
    w: usize,
    h: usize,
    outer: &Ellipse,
    cfg: &DetectorConfig,
    s: &mut Scratch,
    close: bool,
) -> Option<Confirmed> {
    let [u0, v0, u1, v1] = roi_of(outer, 2.0, w, h)?;
    let (rw, rh) = (u1 - u0, v1 - v0);
    let n = rw * rh;
    s.roi.clear();
    s.roi.resize(n, 0);
    s.roi2.clear();
    s.roi2.resize(n, 0);
    for y in 0..rh {
        for x in 0..rw {
            s.roi[y * rw + x] = u8::from(bin[(v0 + y) * w + u0 + x] != 0);
        }
    }
    // Closing = dilation then erosion, 3 × 3 square (outside the ROI counts as background for
    // the dilation and as foreground for the erosion).
    if close {
        morph(&s.roi, &mut s.roi2, rw, rh, true);
        morph(&s.roi2, &mut s.roi, rw, rh, false);
    }
    // Label background inside the mask: 0 = bg in mask, 1 = fg or outside, 2 = visited.
    let norm = outer.normaliser();
    for y in 0..rh {
        for x in 0..rw {
            let p = [(u0 + x) as f64, (v0 + y) as f64];
            let i = y * rw + x;
            s.roi[i] = if s.roi[i] == 0 && norm.normalized_radius(p) < cfg.small_mask_radius {
                0
            } else {
                1
            };
        }
    }
    // The centre of the cross must be dark.
    let cu = outer.centre[0].round() as isize - u0 as isize;
    let cv = outer.centre[1].round() as isize - v0 as isize;
    if cu < 0 || cv < 0 || cu as usize >= rw || cv as usize >= rh {
        return None;
    }
    if s.roi[cv as usize * rw + cu as usize] == 0 {
        return None;
    }
    // The areas, largest first (at most 8 kept: more is never a cross).
    let mut areas = [0usize; 8];
    let mut n_big = 0usize;
    let min_area = cfg.small_min_area_px.max(1);
    for start in 0..n {
        if s.roi[start] != 0 {
            continue;
        }
        s.roi[start] = 2;
        s.stack.clear();
        s.stack.push(start as u32);
        let mut area = 0usize;
        while let Some(i) = s.stack.pop() {
            let i = i as usize;
            area += 1;
            let (x, y) = (i % rw, i / rw);
            let visit = |j: usize, st: &mut Vec<u32>, roi: &mut [u8]| {
                if roi[j] == 0 {
                    roi[j] = 2;
                    st.push(j as u32);
                }
            };
            if x > 0 {
                visit(i - 1, &mut s.stack, &mut s.roi);
            }
            if x + 1 < rw {
                visit(i + 1, &mut s.stack, &mut s.roi);
            }
            if y > 0 {
                visit(i - rw, &mut s.stack, &mut s.roi);
            }
            if y + 1 < rh {
                visit(i + rw, &mut s.stack, &mut s.roi);
            }
        }
        if area >= min_area {
            if n_big < areas.len() {
                // Insert keeping the order, largest first.
                let at = areas[..n_big].partition_point(|&a| a >= area);
                areas.copy_within(at..n_big, at + 1);
                areas[at] = area;
            }
            n_big += 1;
        }
    }
    // Exactly four (§4); or four similar ones plus slivers (at most two, each under a third of
    // the fourth): the edges of a shadow across the ring cut off such pieces.
    let slivers_ok = (5..=6).contains(&n_big) && areas[4..n_big].iter().all(|&a| 3 * a < areas[3]);
    if !(n_big == 4 || slivers_ok) {
        return None;
    }
    let big = &areas[..4];
    let (mn, mx) = big
        .iter()
        .fold((usize::MAX, 0), |(a, b), &v| (a.min(v), b.max(v)));
    let ratio = mx as f64 / mn.max(1) as f64;
    if ratio > cfg.small_max_area_ratio {
        return None;
    }
    Some(Confirmed {
        centre: outer.centre,
        confidence: (1.0 / ratio).clamp(0.0, 1.0),
    })
}

/// 3 × 3 dilation (`dilate`) or erosion of a 0/1 image.
fn morph(src: &[u8], dst: &mut [u8], w: usize, h: usize, dilate: bool) {
    for y in 0..h {
        for x in 0..w {
            let mut any = false;
            let mut all = true;
            for dy in -1isize..=1 {
                for dx in -1isize..=1 {
                    let (xx, yy) = (x as isize + dx, y as isize + dy);
                    let v = if xx < 0 || yy < 0 || xx as usize >= w || yy as usize >= h {
                        !dilate
                    } else {
                        src[yy as usize * w + xx as usize] != 0
                    };
                    any |= v;
                    all &= v;
                }
            }
            dst[y * w + x] = u8::from(if dilate { any } else { all });
        }
    }
}

/// Medium regime: Guo–Hall skeleton of the dark pixels inside the ring (normalised radius <
/// `cross_mask_radius`); the two strongest lines of the skeleton (found in the undistorted image)
/// must cross near the ellipse centre.
#[allow(clippy::too_many_arguments)]
pub(crate) fn confirm_medium(
    bin: &[u8],
    w: usize,
    h: usize,
    outer: &Ellipse,
    lens: &Lens<'_>,
    cfg: &DetectorConfig,
    s: &mut Scratch,
) -> Option<Confirmed> {
    let mask = outer.scaled(cfg.cross_mask_radius);
    let norm = mask.normaliser();
    let [u0, v0, u1, v1] = roi_of(&mask, 1.0, w, h)?;
    let (rw, rh) = (u1 - u0, v1 - v0);
    let n = rw * rh;
    s.roi.clear();
    s.roi.resize(n, 0);
    s.roi2.clear();
    s.roi2.resize(n, 0);
    for y in 0..rh {
        for x in 0..rw {
            let p = [(u0 + x) as f64, (v0 + y) as f64];
            s.roi[y * rw + x] =
                u8::from(bin[(v0 + y) * w + u0 + x] != 0 && norm.normalized_radius(p) < 1.0);
        }
    }
    guo_hall(&mut s.roi, rw, rh, &mut s.roi2, 64);
    let view = View::local(lens.camera, outer.centre)?;
    s.points.clear();
    for y in 0..rh {
        for x in 0..rw {
            if s.roi[y * rw + x] != 0 {
                if let Some(q) = view.pixel_to_view(lens, (u0 + x) as u32, (v0 + y) as u32) {
                    s.points.push(q);
                }
            }
        }
    }
    let bar_px = 0.76 * outer.minor_axis_px();
    let min_votes = ((cfg.medium_min_line_fraction * bar_px) as usize).max(6);
    // The paper takes the two longest lines. Shadows of the UAV's arms across the ring add
    // lines of their own, so the strongest pair among the four strongest lines that crosses at
    // the ellipse centre at a cross-like angle is taken instead.
    hough_lines(&mut s.points, &mut s.acc, 1.0, min_votes, 4, &mut s.lines);
    let tol = crossing_tolerance(outer, w, h, cfg);
    let mut best: Option<(usize, [f64; 2], f64)> = None;
    for i in 0..s.lines.len() {
        for j in i + 1..s.lines.len() {
            let (a, b) = (s.lines[i], s.lines[j]);
            if a.angle_to(&b) < cfg.min_cross_angle_deg.to_radians() {
                continue;
            }
            let Some(x) = a.intersect(&b).and_then(|q| view.to_image(lens.camera, q)) else {
                continue;
            };
            let off = (x[0] - outer.centre[0]).hypot(x[1] - outer.centre[1]);
            let votes = a.votes + b.votes;
            if off <= tol && best.is_none_or(|(v, _, _)| votes > v) {
                best = Some((votes, x, off));
            }
        }
    }
    let (votes, x, off) = best?;
    let fill = (votes as f64 / (2.0 * bar_px)).min(1.0);
    Some(Confirmed {
        centre: x,
        confidence: (fill * (1.0 - off / tol.max(1e-9))).clamp(0.05, 1.0),
    })
}

/// Two pairs of parallel lines among `lines` (bar borders): returns the crossing of the two
/// mid-lines (view coordinates), the mean pair separation and a score. With `through`, each
/// mid-line's support must extend past the crossing on both sides (an X, not the L of the
/// square's border corner: both are two bars of the same width at right angles).
fn two_parallel_pairs(
    lines: &[Line],
    cfg: &DetectorConfig,
    through: bool,
) -> Option<([f64; 2], f64, f64)> {
    let par = cfg.parallel_tolerance_deg.to_radians();
    let mut best: Option<([f64; 2], f64, f64)> = None;
    let n = lines.len();
    let mid = |a: &Line, b: &Line| -> Option<(Line, f64)> {
        if a.angle_to(b) > par {
            return None;
        }
        let sep = a.signed_distance(b.p).abs();
        if sep < 2.0 {
            return None;
        }
        let mut d = b.d;
        if d[0] * a.d[0] + d[1] * a.d[1] < 0.0 {
            d = [-d[0], -d[1]];
        }
        let dd = [a.d[0] + d[0], a.d[1] + d[1]];
        let nd = dd[0].hypot(dd[1]);
        let m = Line {
            p: [0.5 * (a.p[0] + b.p[0]), 0.5 * (a.p[1] + b.p[1])],
            d: [dd[0] / nd, dd[1] / nd],
            votes: a.votes + b.votes,
            extent: a.extent.max(b.extent),
        };
        // Bars are long and thin: the borders must be several widths long.
        (m.extent >= cfg.large_min_length_to_width * sep).then_some((m, sep))
    };
    for i in 0..n {
        for j in i + 1..n {
            let Some((m1, s1)) = mid(&lines[i], &lines[j]) else {
                continue;
            };
            for k in 0..n {
                for l in k + 1..n {
                    if k == i || k == j || l == i || l == j || k < i {
                        continue;
                    }
                    let Some((m2, s2)) = mid(&lines[k], &lines[l]) else {
                        continue;
                    };
                    if m1.angle_to(&m2) < cfg.min_cross_angle_deg.to_radians() {
                        continue;
                    }
                    let r = s1.max(s2) / s1.min(s2);
                    if r > cfg.large_max_width_ratio {
                        continue;
                    }
                    let Some(x) = m1.intersect(&m2) else {
                        continue;
                    };
                    let inside = |m: &Line| {
                        let along = (x[0] - m.p[0]) * m.d[0] + (x[1] - m.p[1]) * m.d[1];
                        along.abs() <= CROSSING_WITHIN * m.extent
                    };
                    if through && !(inside(&m1) && inside(&m2)) {
                        continue;
                    }
                    let score = (m1.votes + m2.votes) as f64 / r;
                    if best.is_none_or(|b| score > b.2) {
                        best = Some((x, 0.5 * (s1 + s2), score));
                    }
                }
            }
        }
    }
    best
}

/// With the ring-less test, the crossing lies within this fraction of a mid-line's extent from
/// the centre of its support (0.5 would be its end).
const CROSSING_WITHIN: f64 = 0.3;

/// Collect the points of contours (not on the image border) accepted by `keep` (contour index,
/// border type, pixel), mapped into `view`.
fn collect_points<F: Fn(usize, BorderType, [f64; 2]) -> bool>(
    contours: &Contours,
    w: usize,
    h: usize,
    lens: &Lens<'_>,
    view: &View,
    keep: F,
    out: &mut Vec<[f64; 2]>,
) {
    out.clear();
    for (ci, c) in contours.iter().enumerate() {
        for p in c.points {
            if p.x <= 0 || p.y <= 0 || p.x as usize >= w - 1 || p.y as usize >= h - 1 {
                continue;
            }
            let px = [f64::from(p.x), f64::from(p.y)];
            if keep(ci, c.border_type, px) {
                if let Some(q) = view.pixel_to_view(lens, p.x as u32, p.y as u32) {
                    out.push(q);
                }
            }
        }
    }
}

/// Large regime with a ring: the borders of the cross inside it (outer contours within
/// `cross_mask_radius`) as two pairs of parallel lines crossing near the ellipse centre.
#[allow(clippy::too_many_arguments)]
pub(crate) fn confirm_large(
    contours: &Contours,
    w: usize,
    h: usize,
    outer: &Ellipse,
    lens: &Lens<'_>,
    cfg: &DetectorConfig,
    s: &mut Scratch,
) -> Option<Confirmed> {
    let mask = outer.scaled(cfg.cross_mask_radius);
    let norm = mask.normaliser();
    let view = View::local(lens.camera, outer.centre)?;
    collect_points(
        contours,
        w,
        h,
        lens,
        &view,
        // Holes too: when the cross touches the ring its outline is on the quadrants' holes.
        |_, _, p| norm.normalized_radius(p) < 1.0,
        &mut s.points,
    );
    let min_votes = ((0.1 * outer.minor_axis_px()) as usize).max(8);
    hough_lines(&mut s.points, &mut s.acc, 1.5, min_votes, 6, &mut s.lines);
    let (x, _sep, _) = two_parallel_pairs(&s.lines, cfg, false)?;
    let x = view.to_image(lens.camera, x)?;
    let off = (x[0] - outer.centre[0]).hypot(x[1] - outer.centre[1]);
    let tol = crossing_tolerance(outer, w, h, cfg);
    (off <= tol).then(|| Confirmed {
        centre: x,
        confidence: (1.0 - off / tol.max(1e-9)).clamp(0.05, 1.0),
    })
}

/// Large regime without a complete ring (Fig. 7b): each large outer contour is tried as the
/// cross; two pairs of parallel borders whose width matches `expected_bar_px` (if known), and part
/// of the ring (points of other long contours, not holes of the cross, at 3.9–5.3 bar widths
/// from the crossing) covering at least
/// `ringless_min_arc_deg` of arc. Returns (centre px, bar width in undistorted px, confidence).
#[allow(clippy::too_many_arguments)]
pub(crate) fn find_large_without_ring(
    contours: &Contours,
    w: usize,
    h: usize,
    lens: &Lens<'_>,
    expected_bar_px: Option<f64>,
    cfg: &DetectorConfig,
    s: &mut Scratch,
) -> Option<(Confirmed, f64)> {
    let mut best: Option<(Confirmed, f64)> = None;
    let view = View::global(lens.camera);
    for (ci, c) in contours.iter().enumerate() {
        if c.border_type != BorderType::Outer || c.points.len() < cfg.ringless_min_points {
            continue;
        }
        collect_points(
            contours,
            w,
            h,
            lens,
            &view,
            |k, t, _| k == ci && t == BorderType::Outer,
            &mut s.points,
        );
        if s.points.len() < cfg.ringless_min_points / 2 {
            continue;
        }
        hough_lines(&mut s.points, &mut s.acc, 1.5, 12, 6, &mut s.lines);
        let Some((x, sep, _)) = two_parallel_pairs(&s.lines, cfg, true) else {
            continue;
        };
        if let Some(e) = expected_bar_px {
            let r = sep / e;
            if !(0.5..=2.0).contains(&r) {
                continue;
            }
        }
        // Ring evidence: angular coverage of other contours' points in the ring's radius band
        // whose border runs around the crossing (tangent within ~20° of perpendicular to the
        // radius): a straight line through the band, such as a road's edge, does not count.
        let mut bins = [false; 36];
        let in_image = |p: &imageproc::point::Point<i32>| {
            p.x > 0 && p.y > 0 && (p.x as usize) < w - 1 && (p.y as usize) < h - 1
        };
        for (k, o) in contours.iter().enumerate() {
            // Only long contours (an arc of the ring), not noise blobs.
            let n = o.points.len();
            if k == ci || o.parent == Some(ci) || n < cfg.ringless_min_points / 2 {
                continue;
            }
            for i in (0..n).step_by(2) {
                let (p, pa, pb) = (
                    o.points[i],
                    o.points[(i + n - 3) % n],
                    o.points[(i + 3) % n],
                );
                if !(in_image(&p) && in_image(&pa) && in_image(&pb)) {
                    continue;
                }
                let to_view = |p: imageproc::point::Point<i32>| {
                    view.pixel_to_view(lens, p.x as u32, p.y as u32)
                };
                let (Some(q), Some(qa), Some(qb)) = (to_view(p), to_view(pa), to_view(pb)) else {
                    continue;
                };
                let (dx, dy) = (q[0] - x[0], q[1] - x[1]);
                let rr = dx.hypot(dy);
                let r = rr / sep;
                if !(3.9..=5.3).contains(&r) {
                    continue;
                }
                let (tx, ty) = (qb[0] - qa[0], qb[1] - qa[1]);
                let t = tx.hypot(ty);
                if t <= 0.0 || (tx * dx + ty * dy).abs() > 0.35 * t * rr {
                    continue;
                }
                let a = dy.atan2(dx) + std::f64::consts::PI;
                let b = ((a / std::f64::consts::TAU * 36.0) as usize).min(35);
                bins[b] = true;
            }
        }
        let arc = bins.iter().filter(|&&b| b).count() as f64 * 10.0;
        if arc < cfg.ringless_min_arc_deg {
            continue;
        }
        let Some(centre) = view.to_image(lens.camera, x) else {
            continue;
        };
        let conf = Confirmed {
            centre,
            confidence: (0.5 * arc / 360.0 + 0.25).clamp(0.05, 0.75),
        };
        if best.is_none_or(|b| conf.confidence > b.0.confidence) {
            best = Some((conf, sep));
        }
    }
    best
}
