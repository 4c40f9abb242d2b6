//! Ring candidates (§4: "detecting the outer circle and then the inner cross"), found three ways
//! and verified on the grey image.
//!
//! 1. Whole outer contours fitted by an ellipse: the ring alone, the common case.
//! 2. Whole hole contours: the ring's inner edge, when its outside has merged with something
//!    dark (the UAV's shadow, the square's border); scaled out to the outer edge by the ring's
//!    geometry.
//! 3. Arcs: a contour that is no ellipse as a whole (the ring's edge joined to a shadow, the
//!    border or the cross) may still hold a long elliptical run. Seed windows of consecutive
//!    points are fitted; the fit with the most inliers over the whole contour is refined on its
//!    inliers and kept if they cover enough of the ellipse. Whether the arc is the ring's outer
//!    or inner edge is left to the verification.
//!
//! Verification: along the ellipse, the median grey level of the ring's band must be darker than
//! the median inside the ring and the median outside it (the white square) by a margin. This
//! rejects the dark halos that the adaptive threshold draws around bright blobs (white
//! distractors on dark ground), which otherwise crowd out the ring. Candidates are ranked by that
//! contrast.

use super::arcs::{acceptable, arc_fit, paired_fit, ArcFit, ArcScratch};
use super::contours::{Contour, Contours};
use super::ellipse::{fit_ellipse, Ellipse};
use super::DetectorConfig;
use imageproc::contours::BorderType;

/// Angles sampled around a candidate by the verification.
const SAMPLES: usize = 32;
/// Partial arcs kept per frame for joining in pairs, at most.
const MAX_PARTIAL: usize = 8;

/// A ring candidate: the outer edge's ellipse, the inner edge's if fitted, and the verification's
/// contrast in (0, 1].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Candidate {
    pub outer: Ellipse,
    pub inner: Option<Ellipse>,
    pub contrast: f64,
}

/// Reusable buffers of the candidate search.
#[derive(Debug, Default)]
pub(crate) struct CandidateScratch {
    arcs: ArcScratch,
    order: Vec<(usize, usize)>,
    /// Each contour's whole-contour ellipse fit and whether it is acceptable, once per frame.
    fits: Vec<Option<(Ellipse, bool)>>,
    /// Partial arcs (ellipse, contour) awaiting joining.
    partial: Vec<(Ellipse, usize)>,
}

impl CandidateScratch {
    /// Buffers for a `w × h` frame with up to [`super::contours::RESERVED_BORDERS`] borders.
    pub(crate) fn for_frame(w: usize, h: usize) -> Self {
        let borders = super::contours::RESERVED_BORDERS;
        CandidateScratch {
            arcs: ArcScratch::for_frame(w, h),
            order: Vec::with_capacity(borders),
            fits: Vec::with_capacity(borders),
            partial: Vec::with_capacity(1024),
        }
    }
}

/// The grey image and the pattern's proportions the verification needs.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Verifier<'a> {
    pub gray: &'a [u8],
    pub width: usize,
    pub height: usize,
    /// Inner over outer radius of the ring.
    pub inner_ratio: f64,
    /// Normalised radius sampled outside the ring (middle of the white gap to the square's edge).
    pub outside_radius: f64,
    pub min_contrast: f64,
    pub min_contrast_dn: f64,
}

impl Verifier<'_> {
    /// Bilinear grey level at `p`, `None` outside the image.
    fn sample(&self, p: [f64; 2]) -> Option<f64> {
        bilinear(self.gray, self.width, self.height, p)
    }

    /// Contrast of `outer` as the ring's outer edge: (min(inside, outside) − band) / max(inside,
    /// outside) from medians over the angles whose samples are all in the image; `None` when it
    /// fails the margins or too few angles are in view.
    pub fn contrast(&self, outer: &Ellipse) -> Option<f64> {
        let k = self.inner_ratio;
        let band_r = [k + 0.25 * (1.0 - k), 0.5 * (1.0 + k), k + 0.75 * (1.0 - k)];
        let inside_r = 0.75 * k;
        let (mut band, mut inside, mut outside) = ([0.0; SAMPLES], [0.0; SAMPLES], [0.0; SAMPLES]);
        let mut n = 0usize;
        let (s, c) = outer.angle.sin_cos();
        let [a, b] = outer.semi_axes;
        let at = |(ct, st): (f64, f64), r: f64| {
            let (x, y) = (a * r * ct, b * r * st);
            [
                outer.centre[0] + c * x - s * y,
                outer.centre[1] + s * x + c * y,
            ]
        };
        for j in 0..SAMPLES {
            let t = std::f64::consts::TAU * (j as f64 + 0.5) / SAMPLES as f64;
            let t = (t.cos(), t.sin());
            let (Some(b0), Some(b1), Some(b2), Some(i), Some(o)) = (
                self.sample(at(t, band_r[0])),
                self.sample(at(t, band_r[1])),
                self.sample(at(t, band_r[2])),
                self.sample(at(t, inside_r)),
                self.sample(at(t, self.outside_radius)),
            ) else {
                continue;
            };
            band[n] = b0.min(b1).min(b2);
            inside[n] = i;
            outside[n] = o;
            n += 1;
        }
        if n < SAMPLES / 4 {
            return None;
        }
        let (ring, inside, outside) = (
            median(&mut band[..n]),
            median(&mut inside[..n]),
            median(&mut outside[..n]),
        );
        let white = inside.min(outside);
        let margin = white - ring;
        let contrast = margin / inside.max(outside).max(1.0);
        (margin >= self.min_contrast_dn && contrast >= self.min_contrast).then_some(contrast)
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_unstable_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Bilinear grey level of `gray` (`w` × `h`) at `p`, `None` outside the image.
pub(crate) fn bilinear(gray: &[u8], w: usize, h: usize, p: [f64; 2]) -> Option<f64> {
    let (x, y) = (p[0], p[1]);
    if !(x >= 0.0 && y >= 0.0) {
        return None;
    }
    let (x0, y0) = (x as usize, y as usize);
    if x0 + 1 >= w || y0 + 1 >= h {
        return None;
    }
    let (fx, fy) = (x - x0 as f64, y - y0 as f64);
    let i = y0 * w + x0;
    let g = |k: usize| f64::from(gray[k]);
    let top = g(i) + fx * (g(i + 1) - g(i));
    let bottom = g(i + w) + fx * (g(i + w + 1) - g(i + w));
    Some(top + fy * (bottom - top))
}

/// Whether two ellipses describe the same ring.
fn same_ring(a: &Ellipse, b: &Ellipse) -> bool {
    let d = (a.centre[0] - b.centre[0]).hypot(a.centre[1] - b.centre[1]);
    let r = a.semi_axes[0] / b.semi_axes[0];
    d < 0.3 * a.semi_axes[1].min(b.semi_axes[1]) + 1.0 && (0.8..=1.25).contains(&r)
}

/// The larger side of a contour's bounding box, px.
fn span(c: Contour<'_>) -> i32 {
    let (mut x0, mut y0, mut x1, mut y1) = (i32::MAX, i32::MAX, i32::MIN, i32::MIN);
    for p in c.points {
        (x0, y0, x1, y1) = (x0.min(p.x), y0.min(p.y), x1.max(p.x), y1.max(p.y));
    }
    (x1 - x0).max(y1 - y0)
}

/// The whole contour's ellipse fit, and whether it passes the size, axis-ratio and residual tests.
fn whole_fit(cfg: &DetectorConfig, c: Contour<'_>, w: usize, h: usize) -> Option<(Ellipse, bool)> {
    if c.points.len() < cfg.min_contour_points {
        return None;
    }
    let f = fit_ellipse(c.points.iter().map(|p| [f64::from(p.x), f64::from(p.y)]))?;
    Some((f.ellipse, acceptable(cfg, &f.ellipse, f.rms_px, w, h)))
}

/// `outer` (with its inner edge if fitted) into `out` unless a candidate of the same ring is
/// there already or it fails the verification.
fn push(verifier: &Verifier<'_>, out: &mut Vec<Candidate>, outer: Ellipse, inner: Option<Ellipse>) {
    if out.iter().any(|c| same_ring(&c.outer, &outer)) {
        return;
    }
    if let Some(contrast) = verifier.contrast(&outer) {
        out.push(Candidate {
            outer,
            inner,
            contrast,
        });
    }
}

/// The candidates of whole contours (sources 1 and 2), best first, into `out`; also notes the
/// contours for [`collect_arcs`]. `expected_ring_px` (the ring's diameter at the image centre
/// from the height, if known) bounds which contours are fitted.
pub(crate) fn collect_whole(
    contours: &Contours,
    verifier: &Verifier<'_>,
    cfg: &DetectorConfig,
    expected_ring_px: Option<f64>,
    s: &mut CandidateScratch,
    out: &mut Vec<Candidate>,
) {
    let (w, h) = (verifier.width, verifier.height);
    out.clear();
    s.order.clear();
    s.fits.clear();
    // With a height, contours much smaller than the ring could be (a fifth of its size at the
    // image centre: far off the axis, or its inner edge, it is still a quarter) are not fitted.
    let smallest = expected_ring_px.map_or(0, |d| (0.2 * d) as i32);
    s.fits.extend(contours.iter().map(|c| {
        if smallest > 0 && c.points.len() >= cfg.min_contour_points && span(c) < smallest {
            return None;
        }
        whole_fit(cfg, c, w, h)
    }));
    for (i, c) in contours.iter().enumerate() {
        let Some((e, true)) = s.fits[i] else {
            if c.points.len() >= cfg.arc_min_points {
                s.order.push((c.points.len(), i));
            }
            continue;
        };
        if c.border_type == BorderType::Outer {
            // The ring's hole: a child hole contour concentric with it (children follow their
            // parent in the tracing order).
            let inner = (i + 1..contours.len())
                .filter(|&k| {
                    let hc = contours.get(k);
                    hc.parent == Some(i) && hc.border_type == BorderType::Hole
                })
                .filter_map(|k| s.fits[k].filter(|f| f.1).map(|f| f.0))
                .find(|e2| {
                    let d = (e2.centre[0] - e.centre[0]).hypot(e2.centre[1] - e.centre[1]);
                    let r = e2.semi_axes[0] / e.semi_axes[0];
                    d < 0.15 * e.semi_axes[1] + 1.0 && (0.6..=0.97).contains(&r)
                });
            push(verifier, out, e, inner);
        } else {
            push(verifier, out, e.scaled(1.0 / verifier.inner_ratio), Some(e));
        }
    }
    out.sort_by(|a, b| b.contrast.total_cmp(&a.contrast));
}

/// The candidates of arcs (source 3) and of joined pairs of arcs, appended to `out` (after
/// [`collect_whole`] of the same frame), best first among themselves; none that `out` has.
pub(crate) fn collect_arcs(
    contours: &Contours,
    verifier: &Verifier<'_>,
    cfg: &DetectorConfig,
    expected_ring_px: Option<f64>,
    s: &mut CandidateScratch,
    out: &mut Vec<Candidate>,
) {
    let (w, h) = (verifier.width, verifier.height);
    let start = out.len();
    // Longest contours first, bounded in number and (with a height) in size.
    s.order.sort_unstable_by(|a, b| b.cmp(a));
    s.partial.clear();
    let mut tried = 0usize;
    for k in 0..s.order.len() {
        if tried >= cfg.max_arc_contours {
            break;
        }
        let i = s.order[k].1;
        let c = contours.get(i);
        if let Some(d) = expected_ring_px {
            // A ring's edge with whatever joined it: not much longer than a few circumferences,
            // and not much smaller than the ring seen far off the axis (a quarter of its size at
            // the image centre).
            if c.points.len() as f64 > 4.0 * std::f64::consts::PI * d {
                continue;
            }
            if f64::from(span(c)) < 0.25 * d {
                continue;
            }
        }
        tried += 1;
        let whole = s.fits[i].map(|f| f.0);
        match arc_fit(c, whole, expected_ring_px, cfg, w, h, &mut s.arcs) {
            Some(ArcFit::Full(e, _)) => {
                push(verifier, out, e, None);
                push(verifier, out, e.scaled(1.0 / verifier.inner_ratio), Some(e));
            }
            Some(ArcFit::Partial(e)) if s.partial.len() < MAX_PARTIAL => {
                s.partial.push((e, i));
            }
            _ => {}
        }
    }
    // Partial arcs of one ring split between two contours, joined in pairs.
    for j in 0..s.partial.len() {
        for k in j + 1..s.partial.len() {
            let ((ej, cj), (ek, ck)) = (s.partial[j], s.partial[k]);
            if !same_ring(&ej, &ek) {
                continue;
            }
            let (a, b) = (contours.get(cj), contours.get(ck));
            if let Some(e) = paired_fit(a, b, &ej, cfg, w, h, &mut s.arcs) {
                push(verifier, out, e, None);
                push(verifier, out, e.scaled(1.0 / verifier.inner_ratio), Some(e));
            }
        }
    }
    out[start..].sort_by(|a, b| b.contrast.total_cmp(&a.contrast));
}

#[cfg(test)]
mod tests {
    use super::*;

    const W: usize = 200;
    const H: usize = 200;

    /// An image of `shade(r)` by the distance r (px) from (100, 100).
    fn radial(shade: impl Fn(f64) -> u8) -> Vec<u8> {
        (0..W * H)
            .map(|i| shade(((i % W) as f64 - 100.0).hypot((i / W) as f64 - 100.0)))
            .collect()
    }

    fn verifier(gray: &[u8]) -> Verifier<'_> {
        Verifier {
            gray,
            width: W,
            height: H,
            inner_ratio: 0.8,
            outside_radius: 1.25,
            min_contrast: 0.2,
            min_contrast_dn: 10.0,
        }
    }

    const RING: Ellipse = Ellipse {
        centre: [100.0, 100.0],
        semi_axes: [40.0, 40.0],
        angle: 0.0,
    };

    #[test]
    fn a_black_ring_on_white_passes() {
        let img = radial(|r| if (32.0..=40.0).contains(&r) { 20 } else { 220 });
        let c = verifier(&img).contrast(&RING).unwrap();
        assert!(c > 0.8, "{c}");
        // The same ring taken for its inner edge (scaled out) fails.
        assert!(verifier(&img).contrast(&RING.scaled(1.25)).is_none());
    }

    #[test]
    fn the_dark_halo_around_a_bright_disc_fails() {
        // A white disc of radius 32 px on dark ground: the adaptive threshold marks a dark halo
        // around it, which fits an ellipse; on the grey image the "band" is no darker than outside.
        let img = radial(|r| if r <= 32.0 { 230 } else { 60 });
        assert!(verifier(&img).contrast(&RING).is_none());
        // Nor is a uniform image a ring.
        assert!(verifier(&[128u8; W * H]).contrast(&RING).is_none());
    }

    #[test]
    fn mostly_out_of_the_image_is_rejected() {
        let img = radial(|r| if (32.0..=40.0).contains(&r) { 20 } else { 220 });
        let off = Ellipse {
            centre: [-35.0, 100.0],
            ..RING
        };
        assert!(verifier(&img).contrast(&off).is_none());
    }

    #[test]
    fn arc_fit_finds_the_circle_in_a_contour_joined_to_a_bar() {
        use imageproc::point::Point;
        // 270° of a circle of radius 40 px, then a straight bar out and back (a shadow joined to
        // the ring): no ellipse as a whole, one as an arc.
        let mut points = Vec::new();
        for k in 0..=250 {
            let t = (45.0 + 270.0 * k as f64 / 250.0).to_radians();
            points.push(Point::new(
                (100.0 + 40.0 * t.cos()).round() as i32,
                (100.0 + 40.0 * t.sin()).round() as i32,
            ));
        }
        for k in 0..60 {
            points.push(Point::new(128 + k, 72 - k / 3));
        }
        for k in (0..60).rev() {
            points.push(Point::new(128 + k, 75 - k / 3));
        }
        let contour = Contour {
            points: &points,
            border_type: BorderType::Outer,
            parent: None,
        };
        let cfg = DetectorConfig::default();
        let whole = whole_fit(&cfg, contour, W, H);
        assert!(!matches!(whole, Some((_, true))));
        let fit = arc_fit(
            contour,
            whole.map(|f| f.0),
            None,
            &cfg,
            W,
            H,
            &mut ArcScratch::default(),
        );
        let Some(ArcFit::Full(e, _)) = fit else {
            panic!("{fit:?}")
        };
        assert!(
            (e.centre[0] - 100.0).abs() < 1.0 && (e.centre[1] - 100.0).abs() < 1.0,
            "{e:?}"
        );
        assert!((e.semi_axes[0] - 40.0).abs() < 1.0 && (e.semi_axes[1] - 40.0).abs() < 1.0);
    }
}
