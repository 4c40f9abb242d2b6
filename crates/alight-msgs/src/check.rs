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

/// Every `(key, value, lo, hi)` whose value is not finite and in `[lo, hi]` adds a message
/// `{prefix}.{key} must be in [lo, hi]`.
pub fn in_range(prefix: &str, fields: &[(&str, f64, f64, f64)], out: &mut Vec<String>) {
    for (key, value, lo, hi) in fields {
        if !(value.is_finite() && value >= lo && value <= hi) {
            out.push(format!(
                "{prefix}.{key} must be in [{lo}, {hi}], got {value}"
            ));
        }
    }
}

/// Every `(key, value)` that is not finite and in `(0, max]` adds a message
/// `{prefix}.{key} must be in (0, max]`.
pub fn positive_at_most(prefix: &str, fields: &[(&str, f64)], max: f64, out: &mut Vec<String>) {
    for (key, value) in fields {
        if !(value.is_finite() && *value > 0.0 && *value <= max) {
            out.push(format!("{prefix}.{key} must be in (0, {max}], got {value}"));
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

/// The largest input file (scenario, stack configuration, camera calibration) read: 1 MiB.
pub const MAX_INPUT_FILE_BYTES: u64 = 1 << 20;

/// Reads a text file of at most `limit` bytes through [`std::io::Read::take`], so that a huge
/// file or a device such as `/dev/zero` fails fast instead of filling the memory. A longer file is
/// an [`std::io::ErrorKind::InvalidData`] error saying so; so is text that is not UTF-8.
pub fn read_text_limited(path: &std::path::Path, limit: u64) -> std::io::Result<String> {
    use std::io::Read as _;
    let file = std::fs::File::open(path)?;
    let mut bytes = Vec::new();
    file.take(limit.saturating_add(1)).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("larger than the {limit}-byte limit of an input file"),
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("not UTF-8 text: {e}"),
        )
    })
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

    #[test]
    fn input_files_are_read_up_to_their_limit() {
        let dir = std::env::temp_dir().join(format!("alight-check-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temporary directory");
        let small = dir.join("small.toml");
        std::fs::write(&small, "name = \"x\"\n").expect("write");
        assert_eq!(
            read_text_limited(&small, 64).expect("small"),
            "name = \"x\"\n"
        );
        let e = read_text_limited(&small, 4).expect_err("too large");
        assert!(e.to_string().contains("4-byte limit"), "{e}");
        let zero = std::path::Path::new("/dev/zero");
        if zero.exists() {
            let e = read_text_limited(zero, MAX_INPUT_FILE_BYTES).expect_err("endless");
            assert!(e.to_string().contains("limit"), "{e}");
        }
        std::fs::write(&small, [0xff, 0xfe]).expect("write");
        assert!(read_text_limited(&small, 64).is_err(), "not UTF-8");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
