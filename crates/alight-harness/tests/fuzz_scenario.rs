//! Fuzzing the scenario parser and what it feeds (stable Rust, fixed seeds): random bytes,
//! truncated scenarios, and shipped scenarios with keys mutated (huge, negative, zero, tiny, NaN,
//! infinite, strings, arrays, tables, removal). Every input must give a scenario or an error
//! message, never a panic; every scenario accepted is set up as a trial (with the stand-in and
//! the rendered camera) and stepped a little, so a value that validation lets through and the
//! world or the stack cannot take is found too.
//!
//! A short run is part of the normal test suite. The long run:
//!
//! ```text
//! ALIGHT_FUZZ_CASES=10000 cargo test -p alight-harness --release --test fuzz_scenario -- --nocapture
//! ```
//!
//! (`ALIGHT_FUZZ_CASES` is the number of inputs of each random test; the sweep over every key
//! takes every extreme value when it is at least 10000, a rotating quarter of them otherwise.)
#![allow(clippy::unwrap_used, clippy::expect_used)]

use alight_harness::{Scenario, Trial};
use alight_sim::sensors::CameraSource;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Inputs per random test: `ALIGHT_FUZZ_CASES`, or a short run.
fn cases(default: usize) -> usize {
    std::env::var("ALIGHT_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Control periods stepped per accepted scenario.
const TICKS: usize = 30;

/// One step of a key's path.
#[derive(Debug, Clone)]
enum Seg {
    Key(String),
    Index(usize),
}

fn path_name(path: &[Seg]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) if s.is_empty() => s.push_str(k),
            Seg::Key(k) => {
                s.push('.');
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// Every leaf (and every array and table) of a TOML value, as paths.
fn paths(value: &toml::Value, prefix: &mut Vec<Seg>, out: &mut Vec<Vec<Seg>>) {
    if !prefix.is_empty() {
        out.push(prefix.clone());
    }
    match value {
        toml::Value::Table(t) => {
            for (k, v) in t {
                prefix.push(Seg::Key(k.clone()));
                paths(v, prefix, out);
                prefix.pop();
            }
        }
        toml::Value::Array(a) => {
            // A long list (a road's points) is swept at its first and last elements: every
            // element goes through the same checks.
            let ends = [0, 1, a.len().saturating_sub(1)];
            for (i, v) in a.iter().enumerate().filter(|(i, _)| ends.contains(i)) {
                prefix.push(Seg::Index(i));
                paths(v, prefix, out);
                prefix.pop();
            }
        }
        _ => {}
    }
}

fn get_mut<'a>(value: &'a mut toml::Value, path: &[Seg]) -> Option<&'a mut toml::Value> {
    let mut v = value;
    for seg in path {
        v = match (seg, v) {
            (Seg::Key(k), toml::Value::Table(t)) => t.get_mut(k)?,
            (Seg::Index(i), toml::Value::Array(a)) => a.get_mut(*i)?,
            _ => return None,
        };
    }
    Some(v)
}

/// Removes the key or element at `path`.
fn remove(value: &mut toml::Value, path: &[Seg]) {
    let Some((last, parent)) = path.split_last() else {
        return;
    };
    match (get_mut(value, parent), last) {
        (Some(toml::Value::Table(t)), Seg::Key(k)) => {
            t.remove(k);
        }
        (Some(toml::Value::Array(a)), Seg::Index(i)) if *i < a.len() => {
            a.remove(*i);
        }
        _ => {}
    }
}

fn parse_value(text: &str) -> toml::Value {
    let t: toml::Table = format!("v = {text}").parse().expect("a TOML value");
    t["v"].clone()
}

/// The values a key is set to.
fn extremes() -> Vec<toml::Value> {
    let f = toml::Value::Float;
    let i = toml::Value::Integer;
    vec![
        f(1e300),
        f(-1e300),
        f(1e18),
        f(-1e18),
        f(1e12),
        f(1e8),
        f(-1.0),
        f(0.0),
        f(5e-324),
        f(f64::NAN),
        f(f64::INFINITY),
        f(f64::NEG_INFINITY),
        i(i64::MAX),
        i(i64::MIN),
        i(1_000_000_000_000),
        i(100_000),
        i(-1),
        i(0),
        toml::Value::String("text".to_string()),
        toml::Value::Boolean(true),
        parse_value("[1.0, 2.0, 3.0, 4.0]"),
        parse_value("[]"),
        parse_value("{ x = 1 }"),
    ]
}

/// A shipped scenario's every key, with its empty lists filled so that their elements are
/// fuzzed too.
fn rich_base() -> toml::Value {
    let mut v = toml::Value::try_from(Scenario::default()).expect("serialisable");
    let fill = [
        (
            "estimator.predictor.prior.speed_profile",
            "[[0.0, 4.2], [300.0, 2.8]]",
        ),
        (
            "vision.render.exposure.keyframes",
            "[[0.0, 1.0], [60.0, 0.8]]",
        ),
        (
            "vision.render.distractors.items",
            "[{ kind = \"ring\", x_m = 3.0, y_m = -2.0, size_m = 1.0, line_width_m = 0.1, \
             yaw_deg = 10.0, albedo = 0.8 }]",
        ),
        (
            "vision.render.arena.structures",
            "[{ centre_m = [0.0, 0.0], size_m = [20.3, 0.4, 0.4], base_m = 6.0, yaw_deg = 0.0 }]",
        ),
        (
            "fc_odometry.resets",
            "[{ at_s = 5.0, jump_m = [1.0, 0.5, 0.0], yaw_deg = 3.0 }]",
        ),
        ("rangefinder.blocked", "[[3.0, 10.0]]"),
        ("rtk.outages", "[[8.0, 38.0]]"),
        (
            "pad",
            "{ height_m = 1.5, square_side_m = 1.5, ring_outer_diameter_m = 1.0, \
             ring_width_m = 0.1, bar_width_m = 0.1, cross_length_m = 0.76 }",
        ),
        (
            "airframe",
            "{ mass_kg = 3.0, max_thrust_n = 50.0, leg_length_m = 0.2 }",
        ),
        ("camera.intrinsics.max_theta_d_rad", "1.55"),
    ];
    for (key, value) in fill {
        let path: Vec<Seg> = key.split('.').map(|k| Seg::Key(k.to_string())).collect();
        let (last, parent) = path.split_last().expect("a key");
        let (Some(toml::Value::Table(t)), Seg::Key(k)) = (get_mut(&mut v, parent), last) else {
            panic!("{key}")
        };
        t.insert(k.clone(), parse_value(value));
    }
    v
}

/// The shipped scenarios resolved (every key written), and the rich base.
fn bases() -> Vec<(String, toml::Value)> {
    let mut out = vec![("rich".to_string(), rich_base())];
    for name in alight_harness::scenario::builtin_names() {
        let s = Scenario::load(name).expect("shipped");
        out.push((
            name.to_string(),
            toml::Value::try_from(&s).expect("serialisable"),
        ));
    }
    out
}

/// Parse `text`; when it is a scenario, set it up and step it with both cameras. `Err` is a
/// panic's message.
fn exercise(text: &str) -> Result<bool, String> {
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        let Ok(scenario) = Scenario::from_toml(text, "fuzz") else {
            return false;
        };
        for source in [CameraSource::StandIn, CameraSource::Rendered] {
            let mut s = scenario.clone();
            s.vision.source = source;
            if let Ok(mut trial) = Trial::new(&s, 7) {
                for _ in 0..TICKS {
                    if trial.is_done() {
                        break;
                    }
                    trial.step();
                }
            }
        }
        true
    }));
    outcome.map_err(|payload| {
        payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "(no message)".to_string())
    })
}

fn report(failures: &[String], what: &str, total: usize) {
    assert!(
        failures.is_empty(),
        "{} of {total} {what} panicked:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// Every key of every shipped scenario (and of the rich base), set to every extreme value.
#[test]
fn every_key_takes_every_extreme_value_without_panic() {
    let mut failures = Vec::new();
    let (mut total, mut accepted) = (0usize, 0usize);
    // The sweep runs over the rich base whole, and over the other shipped scenarios' own keys
    // (the ones their files set, down to the leaf).
    for (name, base) in bases() {
        let own: Option<toml::Table> = (name != "rich").then(|| {
            alight_harness::scenario::builtin::text(&name)
                .expect("built-in")
                .parse()
                .expect("TOML")
        });
        let mut all = Vec::new();
        paths(&base, &mut Vec::new(), &mut all);
        for (key_index, path) in all.into_iter().enumerate() {
            if let Some(own) = &own {
                // Only the keys the file itself sets (the rich base sweeps every default).
                let mut node = Some(&toml::Value::Table(own.clone()));
                for seg in &path {
                    node = match (node, seg) {
                        (Some(toml::Value::Table(t)), Seg::Key(k)) => t.get(k),
                        (Some(toml::Value::Array(a)), Seg::Index(i)) => a.get(*i),
                        _ => None,
                    };
                }
                if node.is_none() {
                    continue;
                }
            }
            // The short run gives each key a quarter of the extremes, rotating so that every
            // extreme meets every kind of key; a long run (ALIGHT_FUZZ_CASES ≥ 10000) all.
            let every = if cases(300) >= 10_000 { 1 } else { 4 };
            let values = extremes()
                .into_iter()
                .enumerate()
                .filter(|(j, _)| (j + key_index) % every == 0)
                .map(|(_, v)| v);
            for value in values {
                let mut v = base.clone();
                if let Some(slot) = get_mut(&mut v, &path) {
                    *slot = value.clone();
                }
                let text = toml::to_string(&v).expect("TOML");
                total += 1;
                if std::env::var_os("ALIGHT_FUZZ_TRACE").is_some() {
                    eprintln!("sweep {total}: {name}: {} = {value}", path_name(&path));
                }
                match exercise(&text) {
                    Ok(ok) => accepted += usize::from(ok),
                    Err(msg) => {
                        failures.push(format!("{name}: {} = {value}: {msg}", path_name(&path)))
                    }
                }
            }
        }
    }
    eprintln!(
        "sweep: {total} inputs, {accepted} accepted, {} panics",
        failures.len()
    );
    report(&failures, "key sweeps", total);
}

/// Random mutations of shipped scenarios: a few keys at once set to random extremes, random
/// numbers, or removed.
#[test]
fn mutated_scenarios_never_panic() {
    let n = cases(300);
    let bases = bases();
    let values = extremes();
    let mut rng = ChaCha8Rng::seed_from_u64(18);
    let mut failures = Vec::new();
    let mut accepted = 0usize;
    for case in 0..n {
        let (name, base) = &bases[rng.random_range(0..bases.len())];
        let mut v = base.clone();
        let mut all = Vec::new();
        paths(&v, &mut Vec::new(), &mut all);
        let mut changed = Vec::new();
        for _ in 0..rng.random_range(1..=4) {
            let path = &all[rng.random_range(0..all.len())];
            let what = rng.random_range(0..10);
            if what == 0 {
                remove(&mut v, path);
                changed.push(format!("-{}", path_name(path)));
            } else if let Some(slot) = get_mut(&mut v, path) {
                let new = match what {
                    1..=4 => values[rng.random_range(0..values.len())].clone(),
                    5 => toml::Value::Float(
                        rng.random_range(-1.0..1.0) * 10f64.powi(rng.random_range(-6..20)),
                    ),
                    6 => toml::Value::Integer(rng.random::<i64>() >> rng.random_range(0..63)),
                    // Scale a number: near its valid range, where the edges are.
                    _ => match &*slot {
                        toml::Value::Float(x) => {
                            toml::Value::Float(*x * rng.random_range(-3.0..30.0))
                        }
                        toml::Value::Integer(i) => {
                            toml::Value::Integer(i.saturating_mul(rng.random_range(-2..1000)))
                        }
                        other => other.clone(),
                    },
                };
                changed.push(format!("{} = {new}", path_name(path)));
                *slot = new;
            }
        }
        let text = toml::to_string(&v).expect("TOML");
        if std::env::var_os("ALIGHT_FUZZ_TRACE").is_some() {
            eprintln!("mutation {case}: {name}: {changed:?}");
        }
        match exercise(&text) {
            Ok(ok) => accepted += usize::from(ok),
            Err(msg) => failures.push(format!("case {case} ({name}: {changed:?}): {msg}")),
        }
    }
    eprintln!(
        "mutations: {n} inputs, {accepted} accepted, {} panics",
        failures.len()
    );
    report(&failures, "mutated scenarios", n);
}

/// The characters of random TOML-like text.
const ALPHABET: &[u8] = b" =[]{}.,\"'#\n0123456789abcdefnaiEe+-_";

/// Random bytes, random printable text, and shipped scenarios cut at a random byte or with a
/// random byte changed: a scenario or an error, never a panic.
#[test]
fn random_and_truncated_text_never_panics() {
    let n = cases(300);
    let texts: Vec<&str> = alight_harness::scenario::builtin::BUILTIN
        .iter()
        .map(|(_, t)| *t)
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(1818);
    let mut failures = Vec::new();
    let mut accepted = 0usize;
    for case in 0..n {
        let base = texts[rng.random_range(0..texts.len())];
        let bytes: Vec<u8> = match case % 4 {
            0 => (0..rng.random_range(0..512))
                .map(|_| rng.random())
                .collect(),
            1 => (0..rng.random_range(0..512))
                .map(|_| ALPHABET[rng.random_range(0..ALPHABET.len())])
                .collect(),
            2 => base.as_bytes()[..rng.random_range(0..=base.len())].to_vec(),
            _ => {
                let mut b = base.as_bytes().to_vec();
                for _ in 0..rng.random_range(1..4) {
                    let i = rng.random_range(0..b.len());
                    b[i] = rng.random();
                }
                b
            }
        };
        let text = String::from_utf8_lossy(&bytes);
        match exercise(&text) {
            Ok(ok) => accepted += usize::from(ok),
            Err(msg) => failures.push(format!("case {case} ({text:?}): {msg}")),
        }
    }
    eprintln!(
        "texts: {n} inputs, {accepted} accepted, {} panics",
        failures.len()
    );
    report(&failures, "texts", n);
}

/// Every number of a scenario has a range: far outside it (±1e12) the scenario is rejected, and
/// the message names the key.
#[test]
fn every_number_has_a_range_and_a_rejection_names_its_key() {
    let base = rich_base();
    let mut all = Vec::new();
    paths(&base, &mut Vec::new(), &mut all);
    let mut gaps = Vec::new();
    let mut checked = 0usize;
    for path in all {
        let mut v = base.clone();
        let Some(slot) = get_mut(&mut v, &path) else {
            continue;
        };
        let extremes = match slot {
            toml::Value::Float(_) => [toml::Value::Float(1e12), toml::Value::Float(-1e12)],
            toml::Value::Integer(_) => [
                toml::Value::Integer(1_000_000_000_000),
                toml::Value::Integer(-1_000_000_000_000),
            ],
            _ => continue,
        };
        let key = path_name(&path);
        // The message names the key, or the array holding it.
        let named = key.split('[').next().unwrap_or(&key).to_string();
        for value in extremes {
            *get_mut(&mut v, &path).expect("the path") = value.clone();
            let text = toml::to_string(&v).expect("TOML");
            checked += 1;
            match Scenario::from_toml(&text, "range") {
                Ok(_) => gaps.push(format!("{key} = {value}: accepted")),
                Err(e) if !e.to_string().contains(&named) => {
                    gaps.push(format!(
                        "{key} = {value}: the message does not name it: {e}"
                    ));
                }
                Err(_) => {}
            }
        }
    }
    assert!(
        gaps.is_empty(),
        "{} of {checked} out-of-range values:\n{}",
        gaps.len(),
        gaps.join("\n")
    );
}
