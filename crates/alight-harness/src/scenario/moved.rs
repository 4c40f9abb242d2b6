//! Keys that stated a fact a second time and are gone: each fact is now stated once, in the
//! world's tables, and the stack's belief about it in `[pad]` or `[airframe]`. A scenario that
//! still uses one gets an error that says where the fact lives now.

/// (old key, where the fact is stated now).
pub const MOVED_KEYS: &[(&str, &str)] = &[
    (
        "camera.pad_height_m",
        "the pad's height is stated once, as `car.pad_height_m`; the stack's belief is \
         `pad.height_m` (copied from it unless given)",
    ),
    (
        "camera.pad_size_m",
        "the pad's size is stated once, as `contact.pad_size_m`; the stack's belief is \
         `pad.square_side_m`",
    ),
    (
        "camera.ring_diameter_m",
        "the ring is stated once, as `vision.render.pattern.ring_outer_diameter_m`; the stack's \
         belief is `pad.ring_outer_diameter_m`",
    ),
    (
        "mission.pad_height_m",
        "the pad's height is stated once, as `car.pad_height_m`; the stack's belief is \
         `pad.height_m`",
    ),
    (
        "estimator.pad_height_m",
        "the pad's height is stated once, as `car.pad_height_m`; the stack's belief is \
         `pad.height_m`",
    ),
    (
        "mission.leg_length_m",
        "the landing gear is stated once, as `contact.leg_length_m`; the stack's belief is \
         `airframe.leg_length_m`",
    ),
    (
        "vision.render.pattern.square_m",
        "the pad's size is stated once, as `contact.pad_size_m`",
    ),
    (
        "vision.render.car.length_m",
        "the car's size is stated once, as `contact.car_length_m`",
    ),
    (
        "vision.render.car.width_m",
        "the car's size is stated once, as `contact.car_width_m`",
    ),
    (
        "vision.detector.pattern",
        "the stack's belief about the pattern is the `[pad]` table (square_side_m, \
         ring_outer_diameter_m, ring_width_m, bar_width_m, cross_length_m), copied from the \
         world's `vision.render.pattern` unless given",
    ),
];

/// The first moved key the table holds, with its message.
pub fn find_moved_key(table: &toml::Table) -> Option<(&'static str, &'static str)> {
    MOVED_KEYS
        .iter()
        .find(|(key, _)| holds(table, key))
        .copied()
}

fn holds(table: &toml::Table, dotted: &str) -> bool {
    let mut parts = dotted.split('.').peekable();
    let mut current = table;
    while let Some(part) = parts.next() {
        match current.get(part) {
            None => return false,
            Some(_) if parts.peek().is_none() => return true,
            Some(toml::Value::Table(t)) => current = t,
            Some(_) => return false,
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_nested_keys_only_where_they_are() {
        let t: toml::Table = "[mission]\npad_height_m = 1.2\n".parse().unwrap();
        assert_eq!(
            find_moved_key(&t).map(|m| m.0),
            Some("mission.pad_height_m")
        );
        let t: toml::Table = "[vision.render.pattern]\nsquare_m = 1.0\n".parse().unwrap();
        assert_eq!(
            find_moved_key(&t).map(|m| m.0),
            Some("vision.render.pattern.square_m")
        );
        let t: toml::Table = "[vision.detector.pattern]\nring_width_m = 0.1\n"
            .parse()
            .unwrap();
        assert_eq!(
            find_moved_key(&t).map(|m| m.0),
            Some("vision.detector.pattern")
        );
        let t: toml::Table = "[car]\npad_height_m = 1.2\n[pad]\nheight_m = 1.0\n"
            .parse()
            .unwrap();
        assert_eq!(find_moved_key(&t), None);
    }
}
