//! Checks on a scenario's text that no single table can make: every float in the file is finite
//! (TOML allows `nan` and `inf`), and every array is exactly as long as its key holds (serde reads
//! the first three elements of a `[f64; 3]` and would drop a fourth silently). Each message names
//! the dotted key (`arena.start_m[1]`).

use super::Scenario;

/// No number in a scenario is larger than this in its unit (SI, degrees, pixels, counts): the
/// largest real ones are a road's points (100 km) and sample counts. Beyond it a value is a typo
/// or an attack (1e12 m of road, a 10¹² px image), refused before the tables read it.
pub const MAX_MAGNITUDE: f64 = 1e6;

/// Numbers of the text larger in magnitude than [`MAX_MAGNITUDE`], each naming its dotted key.
pub fn magnitude_problems(table: &toml::Table) -> Vec<String> {
    fn walk(path: &str, value: &toml::Value, out: &mut Vec<String>) {
        let x = match value {
            toml::Value::Float(x) => Some(*x),
            toml::Value::Integer(i) => Some(*i as f64),
            toml::Value::Table(t) => {
                for (k, v) in t {
                    walk(&format!("{path}.{k}"), v, out);
                }
                None
            }
            toml::Value::Array(items) => {
                for (i, v) in items.iter().enumerate() {
                    walk(&format!("{path}[{i}]"), v, out);
                }
                None
            }
            _ => None,
        };
        if let Some(x) = x.filter(|x| x.is_finite() && x.abs() > MAX_MAGNITUDE) {
            out.push(format!(
                "{path}: must be within ±{MAX_MAGNITUDE:e} (no quantity of a scenario is larger \
                 in its unit), got {x:e}"
            ));
        }
    }
    let mut out = Vec::new();
    for (key, value) in table {
        walk(key, value, &mut out);
    }
    out
}

/// Problems of the text's values, each naming its dotted key: `table` is the file as read,
/// `scenario` what it resolved to.
pub fn problems(table: &toml::Table, scenario: &Scenario) -> Vec<String> {
    let mut out = Vec::new();
    let resolved = toml::Value::try_from(scenario).ok();
    let resolved = resolved.as_ref().and_then(toml::Value::as_table);
    for (key, value) in table {
        walk(key, value, resolved.and_then(|t| t.get(key)), &mut out);
    }
    out
}

fn walk(path: &str, value: &toml::Value, resolved: Option<&toml::Value>, out: &mut Vec<String>) {
    match value {
        toml::Value::Float(x) if !x.is_finite() => {
            out.push(format!("{path}: must be a finite number, got {x}"));
        }
        toml::Value::Table(t) => {
            let r = resolved.and_then(toml::Value::as_table);
            for (k, v) in t {
                walk(&format!("{path}.{k}"), v, r.and_then(|r| r.get(k)), out);
            }
        }
        toml::Value::Array(items) => {
            let r = resolved.and_then(toml::Value::as_array);
            if let Some(r) = r {
                if r.len() != items.len() {
                    out.push(format!(
                        "{path}: must have {} elements, got {}",
                        r.len(),
                        items.len()
                    ));
                }
            }
            for (i, v) in items.iter().enumerate() {
                walk(&format!("{path}[{i}]"), v, r.and_then(|r| r.get(i)), out);
            }
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Scenario, ScenarioError};

    fn problems(text: &str) -> Vec<String> {
        match Scenario::from_toml(text, "t") {
            Err(ScenarioError::Invalid { problems, .. }) => problems,
            other => panic!("{text}: expected invalid values, got {other:?}"),
        }
    }

    #[test]
    fn non_finite_values_name_their_key() {
        let p = problems("[vision.detector]\nmin_ring_contrast = nan\nmax_fit_rms_px = inf\n");
        assert_eq!(
            p,
            vec![
                "vision.detector.max_fit_rms_px: must be a finite number, got inf",
                "vision.detector.min_ring_contrast: must be a finite number, got NaN",
            ]
        );
        let p = problems("[arena]\nstart_m = [0.0, -inf, 0.0]\n");
        assert_eq!(
            p,
            vec!["arena.start_m[1]: must be a finite number, got -inf"]
        );
        let p = problems("[[car.speed_profile]]\nfrom_s = 0.0\nspeed_kmh = nan\n");
        assert_eq!(
            p,
            vec!["car.speed_profile[0].speed_kmh: must be a finite number, got NaN"]
        );
    }

    #[test]
    fn numbers_beyond_any_quantity_are_refused_by_key() {
        let p = problems("[vision.render.distractors]\nrandom_count = 1000000000000\n");
        assert_eq!(p.len(), 1, "{p:?}");
        assert!(p[0].starts_with("vision.render.distractors.random_count: must be within"));
        let p = problems("[camera.intrinsics]\nD = [-1e12, 0.0, 0.0, 0.0]\n");
        assert!(
            p[0].starts_with("camera.intrinsics.D[0]: must be within"),
            "{p:?}"
        );
    }

    #[test]
    fn extra_array_elements_are_an_error() {
        let p = problems("[arena]\nstart_m = [0.0, -25.0, 0.0, 7.0]\n");
        assert_eq!(p, vec!["arena.start_m: must have 3 elements, got 4"]);
        // A vector of nalgebra's is the parser's error, with the line and the key.
        let e = Scenario::from_toml(
            "[camera.mount]\noffset_b = [0.0, 0.0, -0.1, 1.0, 2.0]\n",
            "t",
        )
        .expect_err("too long")
        .to_string();
        assert!(e.contains("line 2") && e.contains("offset_b"), "{e}");
        // Too few is the parser's error, which names the key too.
        let e = Scenario::from_toml("[arena]\nstart_m = [0.0, 1.0]\n", "t")
            .expect_err("too short")
            .to_string();
        assert!(e.contains("start_m"), "{e}");
        // Lists of any length stay lists.
        let s = Scenario::from_toml(
            "task = \"mission\"\n[[car.speed_profile]]\nfrom_s = 0.0\nspeed_kmh = 12.0\n",
            "t",
        )
        .expect("valid");
        assert_eq!(s.car.speed_profile.len(), 1);
    }
}
