//! Missions the rules' numbers do not describe (issue 18): a car faster or slower than the speed
//! profile the track prior holds, a car changing speed, strong gusty wind. A handful of seeds
//! each, with margins; the 500-seed figures are in docs/results.md. Before the prediction learned
//! the car's speed, a car 2 km/h off the profile landed in 0 of 100 trials.
#![allow(clippy::unwrap_used)]

use alight_harness::{Outcome, Scenario, Trial};

fn outcomes(name: &str, seeds: std::ops::Range<u64>) -> Vec<Outcome> {
    let scenario = Scenario::load(name).unwrap();
    seeds
        .map(|seed| Trial::new(&scenario, seed).unwrap().run().0.outcome)
        .collect()
}

#[test]
fn a_car_off_the_rules_speed_is_followed_and_landed_on() {
    for name in ["car-faster-than-rules", "car-slower-than-rules"] {
        let o = outcomes(name, 1..7);
        assert!(o.iter().all(|o| *o == Outcome::Landed), "{name}: {o:?}");
    }
    // Changing speed every 30 s: no landing starts or continues while it does; at most one of
    // eight may miss, none may fall off.
    let o = outcomes("car-alternating-speed", 1..9);
    let landed = o.iter().filter(|o| **o == Outcome::Landed).count();
    assert!(landed >= 7, "{o:?}");
    assert!(!o.contains(&Outcome::FellOff), "{o:?}");
}

#[test]
fn gusty_strong_wind_lands_without_falling_off() {
    // 12 m/s toward 60° with 3 m/s gusts: before the landing was supervised through the descent,
    // 12 of 100 trials fell off tilted 30–35°. Six seeds: at most one may miss, none may fall.
    let o = outcomes("mbzirc2017-wind12-gusts", 1..7);
    let landed = o.iter().filter(|o| **o == Outcome::Landed).count();
    assert!(landed >= 5, "{o:?}");
    assert!(!o.contains(&Outcome::FellOff), "{o:?}");
}

#[test]
fn in_the_last_metre_the_tilt_stays_within_the_roofs_limit() {
    // 15 m/s with 3 m/s gusts: seeds 17, 76, 85 and 104 fall off when the controller may tilt to
    // its 35° all the way down (checked below). With the tilt limited near the roof
    // (`touchdown_max_tilt_deg`) none of them falls: each lands, or aborts and lands later.
    let scenario = Scenario::load("mbzirc2017-wind15-gusts").unwrap();
    let seeds = [17, 76, 85, 104];
    let run = |s: &Scenario| -> Vec<Outcome> {
        seeds
            .iter()
            .map(|&seed| Trial::new(s, seed).unwrap().run().0.outcome)
            .collect()
    };
    let o = run(&scenario);
    assert!(!o.contains(&Outcome::FellOff), "{o:?}");
    assert!(
        o.iter().filter(|o| **o == Outcome::Landed).count() >= 3,
        "{o:?}"
    );
    // The same seeds with the limit lifted to the controller's own: the test can fail.
    let text = format!(
        "{}\n[mission]\ntouchdown_max_tilt_deg = 35.0\n",
        std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../scenarios/mbzirc2017-wind15-gusts.toml")
        )
        .unwrap()
    );
    let unlimited = Scenario::from_toml(&text, "wind15-unlimited-tilt").unwrap();
    let falls = run(&unlimited)
        .iter()
        .filter(|o| **o == Outcome::FellOff)
        .count();
    assert!(falls >= 3, "{falls} of 4 fell without the limit");
}

#[test]
fn roads_from_data_are_driven_and_landed_on() {
    // A closed circuit from surveyed points (CSV) and an open 2.1 km road from a map (GeoJSON in
    // WGS 84): the spline through the points is the road the car drives and the prior knows.
    let o = outcomes("road-harbour-circuit", 1..7);
    assert!(o.iter().all(|o| *o == Outcome::Landed), "{o:?}");
    // The open road passes the UAV once: at most one of six may miss, none may fall off.
    let o = outcomes("road-desert-geojson", 1..7);
    let landed = o.iter().filter(|o| **o == Outcome::Landed).count();
    assert!(landed >= 5, "{o:?}");
    assert!(!o.contains(&Outcome::FellOff), "{o:?}");
}

#[test]
fn a_figure8_of_another_size_is_landed_on() {
    // Loops of 25 m radius whose straights cross at 60° (the rules: 16 m, ≈ 88°): the curvature
    // machine and the regions follow the geometry the scenario gives.
    let text = "task = \"mission\"\n[car]\ntrack = \"figure8\"\n\
                [car.figure8]\nloop_radius_m = 25.0\ncrossing_angle_deg = 60.0\n";
    let scenario = Scenario::from_toml(text, "figure8-25m-60deg").unwrap();
    let track = scenario.car.track();
    let g = track.figure8_geometry().unwrap();
    assert!((g.radius_m - 25.0).abs() < 1e-9 && (g.centre_distance_m - 50.0).abs() < 1e-6);
    let landed = (1..7)
        .filter(|&seed| Trial::new(&scenario, seed).unwrap().run().0.outcome == Outcome::Landed)
        .count();
    assert!(landed >= 5, "{landed} of 6");
}

#[test]
fn a_car_too_fast_to_follow_through_the_loops_is_met_at_a_straight() {
    // 25 km/h with the paper team's limits and 30 km/h with 10 m/s, 3 m/s²: the loops would need
    // 3.0 and 4.3 m/s². Before the fast-car plan both landed in 0 of 50 trials (all timeouts).
    // Eight seeds each (all land today); at most two may miss.
    for name in ["mbzirc2017-car25kmh", "mbzirc2017-car30kmh"] {
        let o = outcomes(name, 1..9);
        let landed = o.iter().filter(|o| **o == Outcome::Landed).count();
        assert!(landed >= 6, "{name}: {o:?}");
    }
    // With the plan off the same car is never landed on in these seeds.
    let text = alight_harness::scenario::builtin::text("mbzirc2017-car25kmh").unwrap();
    let off = format!("{text}\nfast_car_plan = false\n");
    let scenario = Scenario::from_toml(&off, "car25-no-plan").unwrap();
    assert!(!scenario.mission.fast_car_plan);
    let landed = (1..4)
        .filter(|&seed| Trial::new(&scenario, seed).unwrap().run().0.outcome == Outcome::Landed)
        .count();
    assert_eq!(landed, 0);
}

#[test]
fn no_landing_starts_where_the_uav_cannot_follow_the_car() {
    // 20 km/h on the rules' figure 8: its 16 m loops need v²/R = 1.93 m/s², the MPC allows 1.65.
    // The UAV follows through them cutting inside; landings there ended beside the pad. Every
    // landing must start where the car's lateral acceleration (from its true heading rate) stays
    // within the limit for the next second, and the trials still land. (With
    // `land_max_lateral_accel_ratio = 5` seeds 3 and 4 start their landings at 17.02 s and 15.86 s
    // in a loop, the car at 1.96 and 1.81 m/s².)
    let text = "task = \"mission\"\n[car]\nspeed_profile = [{ from_s = 0.0, speed_kmh = 20.0 }]\n";
    let scenario = Scenario::from_toml(text, "figure8-20kmh").unwrap();
    let limit = scenario.stack().mpc.horizontal_max_accel_mps2;
    let options = alight_harness::TrialOptions {
        log: true,
        ..Default::default()
    };
    let mut starts = 0;
    for seed in 1..5 {
        let (report, log) = Trial::with_options(&scenario, seed, &options)
            .unwrap()
            .run();
        assert_eq!(report.outcome, Outcome::Landed, "seed {seed}");
        let log = log.unwrap();
        let land = log.phase_names.iter().position(|n| *n == "land").unwrap() as u8;
        let rows = &log.rows;
        for k in 1..rows.len() {
            if rows[k].phase != land || rows[k - 1].phase == land {
                continue;
            }
            starts += 1;
            // 1 s ahead at 100 Hz: v · dφ/dt over each 0.1 s.
            for j in (k..(k + 100).min(rows.len() - 10)).step_by(10) {
                let (a, b) = (&rows[j], &rows[j + 10]);
                let v = (b.car_p[0] - a.car_p[0]).hypot(b.car_p[1] - a.car_p[1]) / (b.t_s - a.t_s);
                let dphi = (b.car_heading - a.car_heading + std::f64::consts::PI)
                    .rem_euclid(std::f64::consts::TAU)
                    - std::f64::consts::PI;
                let lateral = v * dphi.abs() / (b.t_s - a.t_s);
                assert!(
                    lateral <= limit + 0.1,
                    "seed {seed}: landing at {:.2} s, car at {lateral:.2} m/s² at {:.2} s",
                    rows[k].t_s,
                    a.t_s
                );
            }
        }
    }
    assert!(starts >= 4);
}

#[test]
fn a_fast_car_is_landed_on_near_the_pads_centre() {
    // 25 km/h: a landing begun as the car leaves a loop used to drift ahead of it while the MPC's
    // 8 s horizon already cut the next loop (seed 2 touched down 0.78 m off the centre, the pad's
    // edge; median 0.82 m over 500 seeds). The landing's set point now holds its course beyond
    // the landing's look-ahead: every landed seed within 0.45 m.
    let scenario = Scenario::load("mbzirc2017-car25kmh").unwrap();
    let mut landed = 0;
    for seed in 1..7 {
        let report = Trial::new(&scenario, seed).unwrap().run().0;
        if report.outcome == Outcome::Landed {
            landed += 1;
            let e = report.touchdown_error_m.unwrap();
            assert!(e < 0.45, "seed {seed}: {e:.2} m off the centre");
        }
    }
    assert!(landed >= 5, "{landed} of 6");
}
