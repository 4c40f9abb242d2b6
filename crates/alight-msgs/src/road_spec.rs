//! A road as a scenario describes it: which kind, and the parameters of a figure 8 of any size
//! or the points of a road from data. The same description serves the world (the road the car
//! drives) and the stack (the road its track prior knows), so both build one [`Track`].

use crate::road::{Figure8Geometry, Track, TrackKind};
use crate::road_spline::{RoadError, MAX_ROAD_LENGTH_M};
use serde::{Deserialize, Serialize};

/// Shortest loop radius of a figure 8, m (a car's turning circle).
pub const MIN_LOOP_RADIUS_M: f64 = 4.0;
/// Tightest turn a road from points may have, m of radius.
pub const MIN_ROAD_RADIUS_M: f64 = 3.0;

/// A figure 8 of two loops of radius R joined by two straights that cross at the origin and are
/// tangent to both loops. Two numbers fix it: R and the crossing angle 2α, or R and the length L
/// of each straight (tangent point to tangent point); the loops' centres lie at (±c, 0) with
/// c = R / sin α = √(R² + L²/4). Neither given: the MBZIRC 2017 rules' proportions (R = 16 m,
/// c = 23 m: 2α ≈ 88.2°, L ≈ 33.0 m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Figure8Config {
    /// Loop radius R, m.
    pub loop_radius_m: f64,
    /// Angle between the straights at the crossing, degrees (0, 180).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub crossing_angle_deg: Option<f64>,
    /// Length of each straight, tangent point to tangent point, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub straight_length_m: Option<f64>,
}

impl Default for Figure8Config {
    fn default() -> Self {
        Figure8Config {
            loop_radius_m: Figure8Geometry::MBZIRC2017.radius_m,
            crossing_angle_deg: None,
            straight_length_m: None,
        }
    }
}

impl Figure8Config {
    /// The figure 8's two numbers, or why there is none.
    pub fn geometry(&self) -> Result<Figure8Geometry, String> {
        let r = self.loop_radius_m;
        if !(MIN_LOOP_RADIUS_M..=1000.0).contains(&r) {
            return Err(format!(
                "loop_radius_m must be in [{MIN_LOOP_RADIUS_M}, 1000], got {r}"
            ));
        }
        let c =
            match (self.crossing_angle_deg, self.straight_length_m) {
                (Some(_), Some(_)) => return Err(
                    "give crossing_angle_deg or straight_length_m, not both (with the loop radius \
                     either fixes the other)"
                        .to_string(),
                ),
                (Some(angle), None) => {
                    if !(10.0..=170.0).contains(&angle) {
                        return Err(format!(
                            "crossing_angle_deg must be in [10, 170], got {angle}"
                        ));
                    }
                    r / (angle.to_radians() / 2.0).sin()
                }
                (None, Some(l)) => {
                    if !(1.0..=MAX_ROAD_LENGTH_M / 4.0).contains(&l) {
                        return Err(format!(
                            "straight_length_m must be in [1, {}], got {l}",
                            MAX_ROAD_LENGTH_M / 4.0
                        ));
                    }
                    (r * r + l * l / 4.0).sqrt()
                }
                (None, None) => {
                    r * Figure8Geometry::MBZIRC2017.centre_distance_m
                        / Figure8Geometry::MBZIRC2017.radius_m
                }
            };
        Ok(Figure8Geometry {
            radius_m: r,
            centre_distance_m: c,
        })
    }
}

/// A geodetic origin: the WGS 84 point that is (0, 0) of the local east-north frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeoOrigin {
    /// Latitude, degrees north.
    pub lat_deg: f64,
    /// Longitude, degrees east.
    pub lon_deg: f64,
}

/// A road through points (east, north, m), smoothed by a C² cubic spline through them.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PathConfig {
    /// A file of points, read when the scenario is loaded (relative to the scenario's directory):
    /// CSV of `x,y` in local metres (`.csv`), or a GeoJSON LineString in WGS 84 (`.geojson`,
    /// `.json`) mapped to local metres around `origin`. Once read, the points are `points_m` and
    /// this is empty: a resolved configuration carries the road itself.
    #[serde(skip_serializing_if = "String::is_empty")]
    pub file: String,
    /// The points, m.
    pub points_m: Vec<[f64; 2]>,
    /// A loop (the last point joins the first) or an open road.
    pub closed: bool,
    /// The local frame's origin for a GeoJSON file.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub origin: Option<GeoOrigin>,
}

/// A road: its kind and the kind's parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RoadSpec {
    /// Which road.
    pub track: TrackKind,
    /// Length of a straight road, m (used by `straight`).
    pub straight_length_m: f64,
    /// A figure 8 of any size (used by `figure8`).
    pub figure8: Figure8Config,
    /// A road through points (used by `path`).
    pub path: PathConfig,
}

impl Default for RoadSpec {
    fn default() -> Self {
        RoadSpec {
            track: TrackKind::Mbzirc2017,
            straight_length_m: 2000.0,
            figure8: Figure8Config::default(),
            path: PathConfig::default(),
        }
    }
}

impl RoadSpec {
    /// The road of one of the kinds that need no parameters beyond a straight's length.
    pub fn of_kind(track: TrackKind, straight_length_m: f64) -> Self {
        RoadSpec {
            track,
            straight_length_m,
            ..RoadSpec::default()
        }
    }

    /// The road's geometry.
    pub fn track(&self) -> Result<Track, RoadError> {
        match self.track {
            TrackKind::Mbzirc2017 => Ok(Track::mbzirc2017()),
            TrackKind::SplineRoad => Ok(Track::spline_road()),
            TrackKind::Straight => {
                let l = self.straight_length_m;
                if !(1.0..=MAX_ROAD_LENGTH_M).contains(&l) {
                    return Err(RoadError(format!(
                        "straight_length_m must be in [1, {MAX_ROAD_LENGTH_M}], got {l}"
                    )));
                }
                Ok(Track::straight(l))
            }
            TrackKind::Figure8 => Ok(Track::figure8(
                self.figure8
                    .geometry()
                    .map_err(|e| RoadError(format!("figure8.{e}")))?,
            )),
            TrackKind::Path => {
                if !self.path.file.is_empty() {
                    return Err(RoadError(format!(
                        "path.file `{}` is not read here: load the scenario (which reads it into \
                         path.points_m), or give path.points_m",
                        self.path.file
                    )));
                }
                let track = Track::through_points(&self.path.points_m, self.path.closed)
                    .map_err(|e| RoadError(format!("path.points_m: {e}")))?;
                if track.length() > MAX_ROAD_LENGTH_M {
                    return Err(RoadError(format!(
                        "path: the road is {:.0} m long, at most {MAX_ROAD_LENGTH_M}",
                        track.length()
                    )));
                }
                if let Some((s, k)) = track.sharpest_turn() {
                    if k.abs() > 1.0 / MIN_ROAD_RADIUS_M {
                        let p = track.point(s);
                        return Err(RoadError(format!(
                            "path.points_m: the smoothed road turns with a radius of {:.2} m \
                             near ({:.1}, {:.1}), tighter than a car can ({MIN_ROAD_RADIUS_M} m): \
                             space the points out or round the corner with more of them",
                            1.0 / k.abs(),
                            p.x,
                            p.y
                        )));
                    }
                }
                Ok(track)
            }
        }
    }

    /// What is wrong with the road, each message naming its key under `prefix` (`car`, `road`).
    pub fn problems(&self, prefix: &str) -> Vec<String> {
        match self.track() {
            Ok(_) => Vec::new(),
            Err(e) => vec![format!("{prefix}.{e}")],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_figure8_is_the_rules_track() {
        let spec = RoadSpec {
            track: TrackKind::Figure8,
            ..RoadSpec::default()
        };
        assert_eq!(spec.track().unwrap(), Track::mbzirc2017());
        let g = Figure8Geometry::MBZIRC2017;
        assert!((g.crossing_angle().to_degrees() - 88.2).abs() < 0.05);
        assert!((g.straight_length_m() - 33.0).abs() < 0.05);
    }

    #[test]
    fn a_figure8_is_fixed_by_radius_and_angle_or_straight() {
        let by_angle = Figure8Config {
            loop_radius_m: 20.0,
            crossing_angle_deg: Some(60.0),
            straight_length_m: None,
        }
        .geometry()
        .unwrap();
        assert!((by_angle.centre_distance_m - 40.0).abs() < 1e-9);
        assert!((by_angle.crossing_angle().to_degrees() - 60.0).abs() < 1e-9);
        let by_straight = Figure8Config {
            loop_radius_m: 20.0,
            crossing_angle_deg: None,
            straight_length_m: Some(by_angle.straight_length_m()),
        }
        .geometry()
        .unwrap();
        assert!((by_straight.centre_distance_m - 40.0).abs() < 1e-9);
        // The track: two loops of 20 m and straights of 2√(40² − 20²) ≈ 69.3 m; a lap is the two
        // straights and two arcs of 360° − 2 acos(R/c).
        let t = Track::figure8(by_angle);
        let beta = (20.0f64 / 40.0).acos();
        let lap = 2.0 * 69.282 + 2.0 * (std::f64::consts::TAU - 2.0 * beta) * 20.0;
        assert!((t.length() - lap).abs() < 0.01, "{} vs {lap}", t.length());
        assert!(t.is_closed() && t.figure8_geometry() == Some(by_angle));
        let p = t.point(t.length() / 4.0);
        assert!((p.curvature.abs() - 1.0 / 20.0).abs() < 1e-6, "{p:?}");
    }

    #[test]
    fn bad_roads_are_refused_by_key() {
        let fig = |f: Figure8Config| RoadSpec {
            track: TrackKind::Figure8,
            figure8: f,
            ..RoadSpec::default()
        };
        let both = fig(Figure8Config {
            crossing_angle_deg: Some(90.0),
            straight_length_m: Some(30.0),
            ..Figure8Config::default()
        });
        assert!(both.problems("car")[0].starts_with("car.figure8.give crossing_angle_deg"));
        let tiny = fig(Figure8Config {
            loop_radius_m: 1.0,
            ..Figure8Config::default()
        });
        assert!(tiny.problems("car")[0].contains("car.figure8.loop_radius_m"));
        let long = RoadSpec::of_kind(TrackKind::Straight, 1e8);
        assert!(long.problems("car")[0].contains("car.straight_length_m"));
        let corner = RoadSpec {
            track: TrackKind::Path,
            path: PathConfig {
                // A zigzag of 1 m steps: the spline through it turns on a metre.
                points_m: vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [2.0, 1.0], [2.0, 2.0]],
                ..PathConfig::default()
            },
            ..RoadSpec::default()
        };
        let e = &corner.problems("car")[0];
        assert!(
            e.contains("car.path.points_m") && e.contains("tighter"),
            "{e}"
        );
        let unread = RoadSpec {
            track: TrackKind::Path,
            path: PathConfig {
                file: "road.csv".into(),
                ..PathConfig::default()
            },
            ..RoadSpec::default()
        };
        assert!(unread.problems("road")[0].contains("road.path.file `road.csv`"));
    }
}
