//! Simulator real-time factor: one `follow` trial (1 kHz physics + 100 Hz control, one thread).
//! Real-time factor = simulated seconds / wall seconds; criterion reports the wall time per lap.

use alight_harness::{Scenario, Trial};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn follow_trial(c: &mut Criterion) {
    let mut scenario = Scenario::load("follow").expect("built-in");
    scenario.follow.laps = 1.0;
    let mut group = c.benchmark_group("sim");
    group.sample_size(10);
    group.bench_function("follow_one_lap", |b| {
        b.iter(|| black_box(Trial::new(&scenario, 1).expect("valid").run()));
    });
    group.finish();
}

criterion_group!(benches, follow_trial);
criterion_main!(benches);
