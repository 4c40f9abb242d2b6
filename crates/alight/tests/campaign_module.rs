//! Builds and runs the unit tests of `src/campaign/` while `main.rs` does not declare the module
//! yet. Once `main.rs` has `mod campaign;`, those tests run as the binary's unit tests and this file
//! can go.
// The entry points (`run_campaign_cli`, `run_merge_cli`) are main.rs's to call.
#![allow(dead_code)]

#[path = "../src/campaign/mod.rs"]
mod campaign;
