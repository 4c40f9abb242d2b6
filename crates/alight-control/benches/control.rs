//! Benchmarks of alight-control (placeholder, filled below).
fn main() {}
