//! Roads from data: the points of `car.path.file`, a CSV in local metres or a GeoJSON LineString
//! in WGS 84 mapped to local east-north metres around a declared origin.
//!
//! - **CSV** (`.csv`): one point per row, `x,y` in metres (east, north) in the first two columns;
//!   further columns are ignored, `#` starts a comment, and a first row that is not numeric is a
//!   header (it must then name the columns `x`/`east` and `y`/`north`, which may stand anywhere).
//! - **GeoJSON** (`.geojson`, `.json`): a `LineString` geometry, a `Feature` holding one, or a
//!   `FeatureCollection` with exactly one `LineString` feature; positions `[longitude, latitude]`
//!   (an altitude is ignored). `car.path.origin` (`lat_deg`, `lon_deg`) is the local frame's
//!   (0, 0); positions are mapped through the WGS 84 ellipsoid to east-north-up at the origin
//!   ([`geodetic_to_enu`]), exact at any distance, not a flat-earth scale.

use alight_msgs::road_spec::GeoOrigin;

/// WGS 84 semi-major axis, m.
const WGS84_A_M: f64 = 6_378_137.0;
/// WGS 84 flattening.
const WGS84_F: f64 = 1.0 / 298.257_223_563;
/// Farthest a GeoJSON point may lie from the origin, m (a road, not a continent).
const MAX_GEO_DISTANCE_M: f64 = 100_000.0;

/// The format of a road file, from its extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RoadFormat {
    /// `x,y` rows in local metres.
    Csv,
    /// A GeoJSON LineString in WGS 84.
    GeoJson,
}

impl RoadFormat {
    /// The format a file name's extension names.
    pub fn of_path(path: &str) -> Result<RoadFormat, String> {
        let ext = std::path::Path::new(path)
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("csv") => Ok(RoadFormat::Csv),
            Some("geojson" | "json") => Ok(RoadFormat::GeoJson),
            _ => Err(format!(
                "`{path}`: a road file is .csv (x,y in local metres) or .geojson (a LineString \
                 in WGS 84)"
            )),
        }
    }
}

/// The points of a road file's `text`.
pub fn read_points(
    text: &str,
    format: RoadFormat,
    origin: Option<GeoOrigin>,
) -> Result<Vec<[f64; 2]>, String> {
    match format {
        RoadFormat::Csv => read_csv(text),
        RoadFormat::GeoJson => {
            let origin = origin.ok_or(
                "a GeoJSON road needs car.path.origin = { lat_deg = …, lon_deg = … }: the point \
                 that is (0, 0) of the local frame",
            )?;
            read_geojson(text, origin)
        }
    }
}

fn read_csv(text: &str) -> Result<Vec<[f64; 2]>, String> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .comment(Some(b'#'))
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let mut columns = (0usize, 1usize);
    let mut points = Vec::new();
    for (row, record) in reader.records().enumerate() {
        let record = record.map_err(|e| format!("CSV: {e}"))?;
        let line = record.position().map_or(row as u64 + 1, |p| p.line());
        if record.iter().all(str::is_empty) {
            continue;
        }
        let field = |i: usize| record.get(i).unwrap_or("");
        let parsed = (
            field(columns.0).parse::<f64>(),
            field(columns.1).parse::<f64>(),
        );
        match parsed {
            (Ok(x), Ok(y)) => {
                if !(x.is_finite() && y.is_finite()) {
                    return Err(format!(
                        "CSV line {line}: the point ({x}, {y}) is not finite"
                    ));
                }
                points.push([x, y]);
            }
            _ if points.is_empty() && row == 0 => {
                let find = |names: &[&str]| {
                    record
                        .iter()
                        .position(|f| names.contains(&f.to_ascii_lowercase().as_str()))
                };
                match (
                    find(&["x", "east", "x_m", "east_m"]),
                    find(&["y", "north", "y_m", "north_m"]),
                ) {
                    (Some(x), Some(y)) => columns = (x, y),
                    _ => {
                        return Err(format!(
                            "CSV line {line}: a header must name the columns x (or east) and y \
                             (or north), got `{}`",
                            record.iter().collect::<Vec<_>>().join(",")
                        ))
                    }
                }
            }
            _ => {
                return Err(format!(
                    "CSV line {line}: expected two numbers (x, y in metres) in columns {} and {}, \
                     got `{}`",
                    columns.0 + 1,
                    columns.1 + 1,
                    record.iter().collect::<Vec<_>>().join(",")
                ))
            }
        }
    }
    Ok(points)
}

fn read_geojson(text: &str, origin: GeoOrigin) -> Result<Vec<[f64; 2]>, String> {
    if !((-90.0..=90.0).contains(&origin.lat_deg) && (-180.0..=180.0).contains(&origin.lon_deg)) {
        return Err(format!(
            "car.path.origin must be a latitude in [-90, 90] and a longitude in [-180, 180], got \
             ({}, {})",
            origin.lat_deg, origin.lon_deg
        ));
    }
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| format!("GeoJSON: {e}"))?;
    let line = line_string(&value)?;
    let coords = line
        .get("coordinates")
        .and_then(|c| c.as_array())
        .ok_or("GeoJSON: the LineString has no `coordinates` array")?;
    let mut points = Vec::with_capacity(coords.len());
    for (i, c) in coords.iter().enumerate() {
        let pos = c.as_array().filter(|p| p.len() >= 2).ok_or(format!(
            "GeoJSON: position {i} is not [longitude, latitude]"
        ))?;
        let (Some(lon), Some(lat)) = (pos[0].as_f64(), pos[1].as_f64()) else {
            return Err(format!("GeoJSON: position {i} is not two numbers"));
        };
        if !((-90.0..=90.0).contains(&lat) && (-180.0..=180.0).contains(&lon)) {
            return Err(format!(
                "GeoJSON: position {i} [{lon}, {lat}] is not a longitude and latitude (GeoJSON \
                 orders them longitude first)"
            ));
        }
        let [e, n, _] = geodetic_to_enu(lat, lon, 0.0, origin);
        if e.hypot(n) > MAX_GEO_DISTANCE_M {
            return Err(format!(
                "GeoJSON: position {i} lies {:.0} km from car.path.origin: at most {} km",
                e.hypot(n) / 1000.0,
                MAX_GEO_DISTANCE_M / 1000.0
            ));
        }
        points.push([e, n]);
    }
    Ok(points)
}

/// The one LineString of a GeoJSON document.
fn line_string(value: &serde_json::Value) -> Result<&serde_json::Value, String> {
    let kind = value.get("type").and_then(|t| t.as_str()).unwrap_or("");
    match kind {
        "LineString" => Ok(value),
        "Feature" => value
            .get("geometry")
            .ok_or_else(|| "GeoJSON: the Feature has no geometry".to_string())
            .and_then(line_string),
        "FeatureCollection" => {
            let features = value
                .get("features")
                .and_then(|f| f.as_array())
                .ok_or("GeoJSON: the FeatureCollection has no `features` array")?;
            let lines: Vec<&serde_json::Value> = features
                .iter()
                .filter_map(|f| f.get("geometry"))
                .filter(|g| g.get("type").and_then(|t| t.as_str()) == Some("LineString"))
                .collect();
            match lines.as_slice() {
                [one] => Ok(one),
                [] => Err("GeoJSON: the FeatureCollection holds no LineString".to_string()),
                many => Err(format!(
                    "GeoJSON: the FeatureCollection holds {} LineStrings: a road is one",
                    many.len()
                )),
            }
        }
        "" => Err("GeoJSON: no `type`".to_string()),
        other => Err(format!(
            "GeoJSON: a road is a LineString (or a Feature or FeatureCollection of one), got {other}"
        )),
    }
}

/// WGS 84 geodetic (latitude, longitude in degrees, height in m) to Earth-centred, Earth-fixed.
fn geodetic_to_ecef(lat_deg: f64, lon_deg: f64, h: f64) -> [f64; 3] {
    let e2 = WGS84_F * (2.0 - WGS84_F);
    let (sl, cl) = lat_deg.to_radians().sin_cos();
    let (so, co) = lon_deg.to_radians().sin_cos();
    let n = WGS84_A_M / (1.0 - e2 * sl * sl).sqrt();
    [
        (n + h) * cl * co,
        (n + h) * cl * so,
        (n * (1.0 - e2) + h) * sl,
    ]
}

/// East, north, up (m) of a WGS 84 point in the local tangent frame at `origin` (height 0).
pub fn geodetic_to_enu(lat_deg: f64, lon_deg: f64, h: f64, origin: GeoOrigin) -> [f64; 3] {
    let p = geodetic_to_ecef(lat_deg, lon_deg, h);
    let o = geodetic_to_ecef(origin.lat_deg, origin.lon_deg, 0.0);
    let d = [p[0] - o[0], p[1] - o[1], p[2] - o[2]];
    let (sl, cl) = origin.lat_deg.to_radians().sin_cos();
    let (so, co) = origin.lon_deg.to_radians().sin_cos();
    [
        -so * d[0] + co * d[1],
        -sl * co * d[0] - sl * so * d[1] + cl * d[2],
        cl * co * d[0] + cl * so * d[1] + sl * d[2],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_rows_with_or_without_a_header() {
        let plain = "# a road\n0,0\n10.5, 2\n\n20,4,extra\n";
        assert_eq!(
            read_points(plain, RoadFormat::Csv, None).unwrap(),
            vec![[0.0, 0.0], [10.5, 2.0], [20.0, 4.0]]
        );
        let header = "id,north,east\n1,2,3\n2,5,7\n";
        assert_eq!(
            read_points(header, RoadFormat::Csv, None).unwrap(),
            vec![[3.0, 2.0], [7.0, 5.0]]
        );
        let e = read_points("x,y\n1,2\n3,oops\n", RoadFormat::Csv, None).unwrap_err();
        assert!(e.contains("CSV line 3") && e.contains("3,oops"), "{e}");
        let e = read_points("a,b\n1,2\n", RoadFormat::Csv, None).unwrap_err();
        assert!(e.contains("header must name"), "{e}");
        let e = read_points("1,2\nnan,3\n", RoadFormat::Csv, None).unwrap_err();
        assert!(e.contains("line 2") && e.contains("not finite"), "{e}");
    }

    #[test]
    fn enu_agrees_with_the_ellipsoid() {
        // At the equator, a degree of latitude is the meridian arc's 110 574.4 m at first order
        // (M = a (1 − e²) / (1 − e² sin² φ)^{3/2} · π/180), a degree of longitude
        // a · π/180 = 111 319.5 m; over 0.001° the chord equals the arc to a millimetre.
        let o = GeoOrigin {
            lat_deg: 0.0,
            lon_deg: 0.0,
        };
        let [e, n, _] = geodetic_to_enu(0.001, 0.0, 0.0, o);
        assert!(e.abs() < 1e-6 && (n - 110.5743).abs() < 2e-3, "{e} {n}");
        let [e, n, _] = geodetic_to_enu(0.0, 0.001, 0.0, o);
        assert!((e - 111.3195).abs() < 2e-3 && n.abs() < 1e-6, "{e} {n}");
        // At 60° N a degree of longitude shrinks to N cos φ: 55 800.9 m.
        let o = GeoOrigin {
            lat_deg: 60.0,
            lon_deg: 10.0,
        };
        let [e, _, _] = geodetic_to_enu(60.0, 10.001, 0.0, o);
        assert!((e - 55.8009).abs() < 2e-3, "{e}");
        assert_eq!(geodetic_to_enu(60.0, 10.0, 0.0, o), [0.0, 0.0, 0.0]);
    }

    #[test]
    fn geojson_line_strings_in_any_wrapper() {
        let o = Some(GeoOrigin {
            lat_deg: 24.0,
            lon_deg: 54.0,
        });
        let line = r#"{"type":"LineString","coordinates":[[54.0,24.0],[54.001,24.0,3.0],[54.001,24.001]]}"#;
        let p = read_points(line, RoadFormat::GeoJson, o).unwrap();
        assert_eq!(p.len(), 3);
        assert!(p[0][0].abs() < 1e-9 && p[0][1].abs() < 1e-9);
        assert!(
            p[1][0] > 100.0 && p[1][0] < 103.0 && p[1][1].abs() < 0.01,
            "{p:?}"
        );
        assert!(p[2][1] > 110.0 && p[2][1] < 111.5, "{p:?}");
        let feature = format!(r#"{{"type":"Feature","properties":{{}},"geometry":{line}}}"#);
        assert_eq!(read_points(&feature, RoadFormat::GeoJson, o).unwrap(), p);
        let coll = format!(r#"{{"type":"FeatureCollection","features":[{feature}]}}"#);
        assert_eq!(read_points(&coll, RoadFormat::GeoJson, o).unwrap(), p);
        let two = format!(r#"{{"type":"FeatureCollection","features":[{feature},{feature}]}}"#);
        assert!(read_points(&two, RoadFormat::GeoJson, o)
            .unwrap_err()
            .contains("2 LineStrings"));
        let e = read_points(line, RoadFormat::GeoJson, None).unwrap_err();
        assert!(e.contains("car.path.origin"), "{e}");
        let swapped = r#"{"type":"LineString","coordinates":[[24.0,154.0]]}"#;
        assert!(read_points(swapped, RoadFormat::GeoJson, o)
            .unwrap_err()
            .contains("longitude first"));
        let far = r#"{"type":"LineString","coordinates":[[56.0,24.0]]}"#;
        assert!(read_points(far, RoadFormat::GeoJson, o)
            .unwrap_err()
            .contains("km from car.path.origin"));
        assert!(read_points("{", RoadFormat::GeoJson, o)
            .unwrap_err()
            .starts_with("GeoJSON:"));
        let poly = r#"{"type":"Polygon","coordinates":[]}"#;
        assert!(read_points(poly, RoadFormat::GeoJson, o)
            .unwrap_err()
            .contains("got Polygon"));
        assert!(RoadFormat::of_path("road.kml").is_err());
    }
}
