//! # alight-harness
//!
//! The experiment harness: the only library crate that links both the world (`alight-sim`) and
//! the stack (`alight-mission` and what it builds on).
//!
//! - [`scenario`]: the TOML scenario, split into the stack's configuration, the world's and the
//!   task's; built-in scenarios; the stack's beliefs and their overrides;
//! - [`trial`]: one trial loop for every task, over the stack's [`alight_mission::Pilot`];
//! - [`perceived`]: rendered images through the stack's perception, as a detection source;
//! - [`monitor`]: the tasks' metrics;
//! - [`oracle`]: a lower bound on the landing time;
//! - [`report`], [`log`]: what a trial yields;
//! - [`eval_estimation`], [`eval_vision`]: evaluations of components against ground truth;
//! - [`eval_tick`]: the cost of the stack's tick, call by call.
//!
//! A trial is a pure function of scenario and seed ([`trial::run_trial`]).

pub mod eval_estimation;
pub mod eval_images;
pub mod eval_precland;
pub mod eval_tick;
pub mod eval_uav_estimation;
pub mod eval_vision;
pub mod field_record;
pub mod image_blur;
pub mod log;
pub mod mavlink_loop;
pub mod mavlink_vehicle;
pub mod monitor;
pub mod operator;
pub mod oracle;
pub mod perceived;
pub mod record;
pub mod replay;
pub mod report;
pub mod scenario;
pub mod trial;

pub use record::RecordOptions;
pub use report::{Outcome, TrialReport, SCHEMA_VERSION};
pub use scenario::{Scenario, ScenarioError, Task};
pub use trial::{run_trial, run_trial_recorded, Trial, TrialError, TrialOptions};
