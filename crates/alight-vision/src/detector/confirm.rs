//! Trying ring candidates in order: each one's regime by its minor axis (§4) and that regime's
//! cross confirmation ([`super::cross`]).

use super::arcs::MAX_RING_OVER_EXPECTED;
use super::candidates::Candidate;
use super::contours::Contours;
use super::cross::{self, Confirmed, Scratch};
use super::lines::Lens;
use super::{Attempt, Detection, DetectorConfig, Regime};

/// What the confirmations read of one frame.
pub(crate) struct Frame<'a> {
    pub bin: &'a [u8],
    pub gray: &'a [u8],
    pub width: usize,
    pub height: usize,
    pub contours: &'a Contours,
    pub lens: Lens<'a>,
    pub cfg: &'a DetectorConfig,
    /// The ring's diameter on the optical axis from the height, px, if known.
    pub expected_ring_px: Option<f64>,
}

/// Try `candidates` in order (at most `max_candidates` per call), recording each in `attempts`:
/// the first confident confirmation, if any. A weak large-regime one (a ring fitted to part of
/// itself) goes to `weak_large` instead, if that is empty: it stands only if nothing more
/// convincing is found.
pub(crate) fn first_confirmed(
    f: &Frame<'_>,
    candidates: &[Candidate],
    s: &mut Scratch,
    attempts: &mut Vec<Attempt>,
    weak_large: &mut Option<Detection>,
) -> Option<Detection> {
    let cfg = f.cfg;
    for cand in candidates.iter().take(cfg.max_candidates) {
        let (regime, confirmed) = confirm(f, cand, s);
        attempts.push(Attempt {
            ellipse: cand.outer,
            has_hole: cand.inner.is_some(),
            regime,
            confirmed: confirmed.is_some(),
        });
        let Some(c) = confirmed else {
            continue;
        };
        let clipped = cand.outer.leaves_image(f.width, f.height);
        let centre = match (regime, cand.inner) {
            (Regime::Small, Some(inner)) => [
                0.5 * (cand.outer.centre[0] + inner.centre[0]),
                0.5 * (cand.outer.centre[1] + inner.centre[1]),
            ],
            _ => c.centre,
        };
        let found = Detection {
            centre_px: centre,
            ellipse: cand.outer,
            regime,
            confidence: c.confidence,
        };
        // A large ring clipped by the border, fitted to part of itself, is confirmed only
        // weakly: it stands if no whole ring is.
        if regime == Regime::Large && (c.confidence < cfg.large_min_confidence || clipped) {
            weak_large.get_or_insert(found);
            continue;
        }
        return Some(found);
    }
    None
}

/// The regime of `cand` and its confirmation.
fn confirm(f: &Frame<'_>, cand: &Candidate, s: &mut Scratch) -> (Regime, Option<Confirmed>) {
    let (cfg, w, h) = (f.cfg, f.width, f.height);
    let outer = &cand.outer;
    let minor = outer.minor_axis_px();
    if minor < cfg.small_max_minor_px {
        if let Some(c) = cross::confirm_small(f.bin, f.gray, w, h, outer, cfg, s) {
            return (Regime::Small, Some(c));
        }
        // A ring squeezed by the fisheye near the image border (minor axis small, major not)
        // holds a cross as large as its major axis: the medium regime's local pinhole view
        // straightens it.
        if outer.major_axis_px() >= cfg.small_max_minor_px {
            if let Some(c) = cross::confirm_medium(f.bin, w, h, outer, &f.lens, cfg, s) {
                return (Regime::Medium, Some(c));
            }
        }
        (Regime::Small, None)
    } else if minor <= cfg.large_min_minor_px {
        (
            Regime::Medium,
            cross::confirm_medium(f.bin, w, h, outer, &f.lens, cfg, s),
        )
    } else {
        // A clipped ring larger than the height allows (the arcs' bound) is a fit to something
        // else.
        if outer.leaves_image(w, h)
            && f.expected_ring_px
                .is_some_and(|d| outer.major_axis_px() > MAX_RING_OVER_EXPECTED * d)
        {
            return (Regime::Large, None);
        }
        // A large ring clipped by the image border is fitted to the part in view; its cross is
        // held to the looser tolerance of a clipped ring (`crossing_tolerance`). Until issue 17
        // such rings were left to the ring-less search (Fig. 7b), which needs the crossing in the
        // middle of both bars and misses a cross cut by the border below its centre: on the
        // public real subset 5 of the 33 cut views with the centre in view were missed so, and
        // 4 of them are found this way.
        (
            Regime::Large,
            cross::confirm_large(f.contours, w, h, outer, &f.lens, cfg, s),
        )
    }
}
