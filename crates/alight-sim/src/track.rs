//! Roads: see [`alight_msgs::road`] (the geometry is shared with the estimator's track prior).

pub use alight_msgs::road::{wrap_angle as wrap, Segment, Track, TrackKind, TrackPoint};
