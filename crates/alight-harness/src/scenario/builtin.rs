//! The scenarios shipped with alight: the files in `scenarios/`, embedded at build time.

/// The scenarios shipped with alight (the files in `scenarios/`, embedded at build time).
pub const BUILTIN: &[(&str, &str)] = &[
    ("hover", include_str!("../../../../scenarios/hover.toml")),
    ("step", include_str!("../../../../scenarios/step.toml")),
    ("follow", include_str!("../../../../scenarios/follow.toml")),
    (
        "follow-wind",
        include_str!("../../../../scenarios/follow-wind.toml"),
    ),
    (
        "follow-estimated",
        include_str!("../../../../scenarios/follow-estimated.toml"),
    ),
    (
        "spline-road",
        include_str!("../../../../scenarios/spline-road.toml"),
    ),
    (
        "mbzirc2017",
        include_str!("../../../../scenarios/mbzirc2017.toml"),
    ),
    (
        "mbzirc2017-wind",
        include_str!("../../../../scenarios/mbzirc2017-wind.toml"),
    ),
    (
        "mbzirc2017-gantry",
        include_str!("../../../../scenarios/mbzirc2017-gantry.toml"),
    ),
    (
        "mbzirc2017-baseline",
        include_str!("../../../../scenarios/mbzirc2017-baseline.toml"),
    ),
    (
        "straight-road-50kmh",
        include_str!("../../../../scenarios/straight-road-50kmh.toml"),
    ),
    (
        "unknown-road",
        include_str!("../../../../scenarios/unknown-road.toml"),
    ),
    (
        "uav-rtk-outage",
        include_str!("../../../../scenarios/uav-rtk-outage.toml"),
    ),
    (
        "uav-rtk-float",
        include_str!("../../../../scenarios/uav-rtk-float.toml"),
    ),
    (
        "uav-baro-drift",
        include_str!("../../../../scenarios/uav-baro-drift.toml"),
    ),
    (
        "uav-fc-reset",
        include_str!("../../../../scenarios/uav-fc-reset.toml"),
    ),
    (
        "uav-rangefinder-blocked",
        include_str!("../../../../scenarios/uav-rangefinder-blocked.toml"),
    ),
    (
        "uav-vision-height-step",
        include_str!("../../../../scenarios/uav-vision-height-step.toml"),
    ),
    (
        "car-faster-than-rules",
        include_str!("../../../../scenarios/car-faster-than-rules.toml"),
    ),
    (
        "car-slower-than-rules",
        include_str!("../../../../scenarios/car-slower-than-rules.toml"),
    ),
    (
        "car-alternating-speed",
        include_str!("../../../../scenarios/car-alternating-speed.toml"),
    ),
    (
        "mbzirc2017-wind12-gusts",
        include_str!("../../../../scenarios/mbzirc2017-wind12-gusts.toml"),
    ),
    (
        "mbzirc2017-wind15-gusts",
        include_str!("../../../../scenarios/mbzirc2017-wind15-gusts.toml"),
    ),
    (
        "road-harbour-circuit",
        include_str!("../../../../scenarios/road-harbour-circuit.toml"),
    ),
    (
        "road-desert-geojson",
        include_str!("../../../../scenarios/road-desert-geojson.toml"),
    ),
    (
        "mbzirc2017-car25kmh",
        include_str!("../../../../scenarios/mbzirc2017-car25kmh.toml"),
    ),
    (
        "mbzirc2017-car30kmh",
        include_str!("../../../../scenarios/mbzirc2017-car30kmh.toml"),
    ),
];

/// Road files the built-in scenarios name (`car.path.file`), by their path under `scenarios/`.
pub const ROAD_FILES: &[(&str, &str)] = &[
    (
        "roads/harbour-circuit.csv",
        include_str!("../../../../scenarios/roads/harbour-circuit.csv"),
    ),
    (
        "roads/desert-road.geojson",
        include_str!("../../../../scenarios/roads/desert-road.geojson"),
    ),
];

/// The text of a road file a built-in scenario names.
pub fn road_file(path: &str) -> Option<&'static str> {
    ROAD_FILES.iter().find(|(n, _)| *n == path).map(|(_, t)| *t)
}

/// Names of the built-in scenarios.
pub fn names() -> Vec<&'static str> {
    BUILTIN.iter().map(|(n, _)| *n).collect()
}

/// The text of the built-in scenario `name`.
pub fn text(name: &str) -> Option<&'static str> {
    BUILTIN.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}
