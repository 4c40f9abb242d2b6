//! Checks shared by the configuration structs of every crate: each problem is a message that
//! names the key (`vehicle.mass_kg must be > 0, got -3`), collected rather than stopping at the
//! first, so a scenario file can be fixed in one go.

/// Every `(key, value)` that is not finite and > 0 adds a message `{prefix}.{key} must be > 0`.
pub fn positive(prefix: &str, fields: &[(&str, f64)], out: &mut Vec<String>) {
    for (key, value) in fields {
        if !(*value > 0.0 && value.is_finite()) {
            out.push(format!("{prefix}.{key} must be > 0, got {value}"));
        }
    }
}

/// Every `(key, value)` that is not finite and ≥ 0 adds a message `{prefix}.{key} must be ≥ 0`.
pub fn non_negative(prefix: &str, fields: &[(&str, f64)], out: &mut Vec<String>) {
    for (key, value) in fields {
        if !(*value >= 0.0 && value.is_finite()) {
            out.push(format!("{prefix}.{key} must be ≥ 0, got {value}"));
        }
    }
}

/// Every time window `[start_s, end_s]` of `key` that does not start at ≥ 0 and end after its
/// start adds a message naming `key[i]`.
pub fn windows(key: &str, windows: &[[f64; 2]], out: &mut Vec<String>) {
    for (i, [a, b]) in windows.iter().enumerate() {
        if !(a.is_finite() && b.is_finite() && *a >= 0.0 && b > a) {
            out.push(format!(
                "{key}[{i}] = [{a}, {b}]: start ≥ 0 and end after start"
            ));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_key() {
        let mut out = Vec::new();
        positive(
            "vehicle",
            &[("mass_kg", -3.0), ("arm_length_m", 0.3), ("x", f64::NAN)],
            &mut out,
        );
        non_negative("wind", &[("gust_std_mps", -1.0), ("y", 0.0)], &mut out);
        assert_eq!(out.len(), 3);
        assert_eq!(out[0], "vehicle.mass_kg must be > 0, got -3");
        assert!(out[1].starts_with("vehicle.x") && out[2].starts_with("wind.gust_std_mps"));
    }
}
