//! Builds and runs the unit tests of `src/campaign/` while `main.rs` does not declare the module
//! yet. Once `main.rs` has `mod campaign;`, these tests also run as the binary's unit tests and this
//! file can go.
#![allow(dead_code, unused_imports)]

#[path = "../src/campaign/mod.rs"]
mod campaign;
