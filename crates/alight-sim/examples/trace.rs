//! Print the reference and the UAV state every half second: `cargo run --example trace -- SCENARIO [SEED]`.
use alight_sim::{Scenario, Trial};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map_or("step", String::as_str);
    let seed = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let scenario = match Scenario::load(name) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let mut trial = match Trial::new(&scenario, seed) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let mut k = 0u64;
    while !trial.is_done() {
        if k.is_multiple_of(50) {
            let (r, s) = (trial.reference(), trial.uav_state());
            println!(
                "t {:6.2}  ref p {:8.3} {:8.3} {:6.3} v {:6.3} {:6.3}  uav p {:8.3} {:8.3} {:6.3} v {:6.3} {:6.3}",
                trial.time().as_secs_f64(), r.p_w.x, r.p_w.y, r.p_w.z, r.v_w.x, r.v_w.y, s.p_w.x, s.p_w.y, s.p_w.z, s.v_w.x, s.v_w.y
            );
        }
        trial.step();
        k += 1;
    }
}
