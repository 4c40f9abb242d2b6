//! Print the last seconds of a mission trial: `cargo run --release --example mission_trace -- SCENARIO SEED [SECONDS]`.
use alight_sim::mission::MissionTrial;
use alight_sim::Scenario;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map_or("mbzirc2017", String::as_str);
    let seed = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let last = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(4.0);
    let Ok(scenario) = Scenario::load(name) else {
        eprintln!("bad scenario");
        std::process::exit(2);
    };
    let Ok(trial) = MissionTrial::new(&scenario, seed, true) else {
        eprintln!("bad trial");
        std::process::exit(2);
    };
    let (report, log) = trial.run();
    println!("{report:?}");
    let Some(log) = log else { return };
    let t_end = log.rows.last().map_or(0.0, |r| r.t_s);
    for r in log
        .rows
        .iter()
        .filter(|r| r.t_s >= t_end - last)
        .step_by(10)
    {
        println!(
            "t {:6.2} {:<18} uav ({:7.2},{:7.2},{:5.2}) v ({:5.2},{:5.2},{:5.2}) car ({:7.2},{:7.2}) err {:.3} range {:?}",
            r.t_s, log.phase_names[r.phase as usize], r.uav_p[0], r.uav_p[1], r.uav_p[2], r.uav_v[0], r.uav_v[1], r.uav_v[2], r.car_p[0], r.car_p[1], r.tracking_error_m, r.range_m
        );
    }
}
