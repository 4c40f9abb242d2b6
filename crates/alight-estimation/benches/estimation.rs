//! Benchmarks of the estimation crate.
fn main() {}
