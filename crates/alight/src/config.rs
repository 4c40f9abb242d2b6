//! `alight config [--scenario S] [--stack]`: a scenario with every key, or its stack's part.

use alight_harness::Scenario;
use std::process::ExitCode;

/// Print the scenario `name` (every key) or, with `stack`, the stack's configuration; the
/// stack's beliefs the scenario sets against the world are listed first as comments.
pub fn print(name: &str, stack: bool) -> ExitCode {
    let scenario = match crate::load_scenario(name) {
        Ok(s) => s,
        Err(code) => return code,
    };
    print!("{}", text(&scenario, stack));
    ExitCode::SUCCESS
}

/// The text `print` writes.
pub fn text(scenario: &Scenario, stack: bool) -> String {
    let mut out = String::new();
    let overrides = scenario.belief_overrides();
    if overrides.is_empty() {
        out.push_str("# The stack's beliefs (pad, airframe) are copied from the world.\n");
    } else {
        out.push_str("# Stack beliefs set against the world (to test a wrong belief):\n");
        for o in &overrides {
            out.push_str(&format!(
                "#   {} = {} (world: {} = {})\n",
                o.key, o.value, o.world_key, o.world_value
            ));
        }
    }
    if stack {
        out.push_str(&format!(
            "# The stack's configuration of scenario `{}`: what a vehicle's stack reads.\n",
            scenario.name
        ));
        out.push_str(&scenario.stack().to_toml());
    } else {
        out.push_str(&format!(
            "# Scenario `{}`. Stack tables: mission, mpc, controller, estimator, pad, airframe, \
             vision.detector, vision.state_history_s; the stack's [pad] and [airframe] keys, when \
             absent, are copied from the world (car.pad_height_m, contact.pad_size_m, \
             contact.leg_length_m, vision.render.pattern, vehicle). World tables: \
             physics_rate_hz, vehicle, attitude, wind, car, contact, rangefinder, camera, \
             vision.render, vision.source, vision.parallel_render. Trial: name, task, arena, \
             hover, step, follow.\n",
            scenario.name
        ));
        out.push_str(&scenario.to_toml());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_is_the_mission_and_overrides_are_printed() {
        let s = Scenario::load("mbzirc2017").expect("built-in");
        let t = text(&s, false);
        assert!(t.contains("task = \"mission\""), "{t}");
        assert!(Scenario::from_toml(&t, "printed").expect("parses back") == s);
        let stack = text(&s, true);
        assert!(
            stack.contains("[pad]") && !stack.contains("[wind]"),
            "{stack}"
        );
        let wrong = Scenario::from_toml("[pad]\nheight_m = 1.3\n", "t").expect("valid");
        let t = text(&wrong, true);
        assert!(
            t.contains("#   pad.height_m = 1.3 (world: car.pad_height_m = 1.5)"),
            "{t}"
        );
    }
}
