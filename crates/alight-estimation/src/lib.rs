//! # alight-estimation
//!
//! The UAV's knowledge of the car (§6):
//! - [`filters`]: generic, allocation-free linear and unscented Kalman filters;
//! - [`car_model`]: the car-like model (Eq. 3) and the linear constant-acceleration model (Eq. 1–2);
//! - [`car_estimator`]: LKF or UKF car estimator fed by pad detections (world frame), with height-
//!   scaled measurement noise, Mahalanobis gating of false positives, track confirmation and
//!   re-initialisation after a long loss; output at any time (100 Hz in the autopilot);
//! - [`predictor`]: the 8 s prediction (Eq. 4–5) with delay compensation and the track prior;
//! - [`regions`]: the five-region curvature state machine of Fig. 10.
//!
//! In: [`alight_msgs::PadDetection`]s (world ENU, m; time-stamped at exposure) and the UAV's
//! height. Out: [`alight_msgs::CarState`] estimates and a [`predictor::CarPrediction`].
//! Time enters as [`alight_msgs::Time`] arguments; nothing reads a clock or allocates after `new`.

pub mod car_estimator;
pub mod car_model;
pub mod filters;
pub mod predictor;
pub mod regions;
pub mod uav_state;
