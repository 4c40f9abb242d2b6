//! The landing state machine (§5, Fig. 8) as a pure transition function.
//!
//! [`transition`] maps (phase, inputs, config) to the next phase; it reads no clock and keeps no
//! state, so every transition can be tested exhaustively. The [`crate::Autopilot`] computes the
//! inputs from the estimator, the prediction and the sensors at 100 Hz.

use crate::config::{MissionConfig, SearchStrategy};
use crate::phase::Phase;

/// What the state machine looks at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MachineInputs {
    /// Height of the UAV above the ground, m.
    pub height_m: f64,
    /// The UAV is within tolerance of the phase's target point (waiting point, safe height, …).
    pub at_target: bool,
    /// The car estimator has a confirmed track (and the predictor a prediction).
    pub car_tracked: bool,
    /// Time since the last accepted detection of the car, s (∞ if never).
    pub detection_age_s: f64,
    /// Horizontal distance between the UAV and the car's estimated pad centre now, m.
    pub horizontal_error_m: f64,
    /// Horizontal speed of the UAV relative to the car's estimate, m/s.
    pub relative_speed_mps: f64,
    /// The predicted road stays straight for the landing (always true when not required).
    pub straight_ahead: bool,
    /// The legs are on the roof (`touchdown.rs`).
    pub touchdown: bool,
    /// Tilt of the UAV from level, degrees.
    pub tilt_deg: f64,
    /// Magnitude of the car's estimated longitudinal acceleration, m/s² (the car changing speed).
    pub car_accel_mps2: f64,
    /// The fast-car plan flies on the prediction (`ambush.rs`): until the landing starts, a gap in
    /// the detections is not a loss (the car tracker still has to hold the track).
    pub coasting: bool,
}

/// The next phase (Fig. 8). Order of the checks in each phase: success first, then loss, then
/// progress.
pub fn transition(phase: Phase, i: &MachineInputs, c: &MissionConfig) -> Phase {
    use Phase::*;
    let lost = !i.car_tracked
        || (i.detection_age_s > c.lost_after_s && !(i.coasting && phase != Phase::Land));
    let seen = i.car_tracked && i.detection_age_s <= c.reacquired_within_s;
    let intercept = c.strategy == SearchStrategy::Intercept;
    let at_approach = i.height_m <= c.approach_height_m + c.approach_height_tolerance_m;
    match phase {
        Takeoff => {
            if i.height_m >= c.takeoff_height_m {
                FlyToWaitingPoint
            } else {
                Takeoff
            }
        }
        FlyToWaitingPoint => {
            if intercept && seen {
                AlignHorizontally
            } else if i.at_target {
                Wait
            } else {
                FlyToWaitingPoint
            }
        }
        Wait => {
            if seen {
                AlignHorizontally
            } else {
                Wait
            }
        }
        AlignHorizontally => {
            if lost {
                AscendAndRepeat
            } else if intercept || i.horizontal_error_m <= c.descend_within_m {
                Descend
            } else {
                AlignHorizontally
            }
        }
        Descend => {
            if lost {
                AscendAndRepeat
            } else if at_approach {
                AlignForLanding
            } else {
                Descend
            }
        }
        AlignForLanding => {
            if lost {
                AscendAndRepeat
            } else if i.horizontal_error_m <= c.land_within_m
                && i.relative_speed_mps <= c.land_max_relative_speed_mps
                && i.tilt_deg <= c.land_max_tilt_deg
                && i.car_accel_mps2 <= c.land_max_car_accel_mps2
                && i.straight_ahead
            {
                Land
            } else {
                AlignForLanding
            }
        }
        Land => {
            if i.touchdown {
                Landed
            } else if lost
                || i.height_m < c.abort_height_m
                || i.horizontal_error_m > c.abort_error_m
                || i.relative_speed_mps > c.abort_relative_speed_mps
                || i.tilt_deg > c.abort_tilt_deg
                || i.car_accel_mps2 > c.abort_car_accel_mps2
            {
                // Supervised at every step of the descent: off the pad, too fast across it, too
                // tilted for the roof, or the car changing speed under the UAV.
                AscendAndRepeat
            } else {
                Land
            }
        }
        AscendAndRepeat => {
            if i.touchdown {
                // The legs reached the roof before the climb began: the magnets hold them.
                Landed
            } else if !i.car_tracked {
                if i.height_m < c.approach_height_m {
                    Failsafe
                } else {
                    FlyToWaitingPoint
                }
            } else if seen && i.height_m >= c.approach_height_m {
                AlignHorizontally
            } else {
                AscendAndRepeat
            }
        }
        Failsafe => {
            if i.touchdown {
                Landed
            } else if i.at_target {
                FlyToWaitingPoint
            } else {
                Failsafe
            }
        }
        Landed => Landed,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every combination of the inputs' meaningful values.
    fn all_inputs() -> Vec<MachineInputs> {
        let mut out = Vec::new();
        for &height_m in &[0.0, 0.5, 1.2, 2.5, 4.1, 6.0, 9.0] {
            for at_target in [false, true] {
                for car_tracked in [false, true] {
                    for &detection_age_s in &[0.0, 0.5, 3.0, f64::INFINITY] {
                        for &horizontal_error_m in &[0.1, 0.5, 1.0, 3.0] {
                            for &relative_speed_mps in &[0.1, 2.0] {
                                for straight_ahead in [false, true] {
                                    for touchdown in [false, true] {
                                        for &tilt_deg in &[5.0, 25.0, 35.0] {
                                            for &car_accel_mps2 in &[0.0, 0.45, 1.0] {
                                                out.push(MachineInputs {
                                                    height_m,
                                                    at_target,
                                                    car_tracked,
                                                    detection_age_s,
                                                    horizontal_error_m,
                                                    relative_speed_mps,
                                                    straight_ahead,
                                                    touchdown,
                                                    tilt_deg,
                                                    car_accel_mps2,
                                                    coasting: false,
                                                });
                                            }
                                        }
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
        out
    }

    #[test]
    fn exhaustive_transitions_keep_the_invariants() {
        use Phase::*;
        let inputs = all_inputs();
        let mut reached = std::collections::BTreeSet::new();
        for config in [MissionConfig::default(), MissionConfig::baseline()] {
            for &phase in &Phase::ALL {
                for i in &inputs {
                    let next = transition(phase, i, &config);
                    reached.insert(next);
                    let lost = !i.car_tracked || i.detection_age_s > config.lost_after_s;
                    // Landed is absorbing and reached only on touchdown from Land (or from an
                    // aborted landing, ascend-and-repeat or failsafe, whose legs still reached
                    // the roof).
                    if phase == Landed {
                        assert_eq!(next, Landed);
                    }
                    if next == Landed {
                        assert!(
                            phase == Landed
                                || (matches!(phase, Land | AscendAndRepeat | Failsafe)
                                    && i.touchdown),
                            "{phase:?} {i:?}"
                        );
                    }
                    // The landing starts only aligned, slow, over a straight, with the car seen.
                    if next == Land && phase != Land {
                        assert_eq!(phase, AlignForLanding);
                        assert!(
                            !lost
                                && i.horizontal_error_m <= config.land_within_m
                                && i.straight_ahead
                        );
                        assert!(i.relative_speed_mps <= config.land_max_relative_speed_mps);
                        assert!(i.tilt_deg <= config.land_max_tilt_deg);
                        assert!(i.car_accel_mps2 <= config.land_max_car_accel_mps2);
                    }
                    // The descent stays supervised: a landing going wrong is aborted unless the
                    // legs are already on the roof.
                    if phase == Land
                        && !i.touchdown
                        && (i.relative_speed_mps > config.abort_relative_speed_mps
                            || i.tilt_deg > config.abort_tilt_deg
                            || i.car_accel_mps2 > config.abort_car_accel_mps2
                            || i.horizontal_error_m > config.abort_error_m)
                    {
                        assert_eq!(next, AscendAndRepeat, "{i:?}");
                    }
                    // Losing the car while following always leads to ascend-and-repeat.
                    if phase.follows_car()
                        && phase != AscendAndRepeat
                        && lost
                        && !(phase == Land && i.touchdown)
                    {
                        assert_eq!(next, AscendAndRepeat, "{phase:?} {i:?}");
                    }
                    // Below the abort height the landing is aborted unless it touched down.
                    if phase == Land && i.height_m < config.abort_height_m && !i.touchdown {
                        assert_eq!(next, AscendAndRepeat);
                    }
                    // Following starts only with a recent detection of a tracked car.
                    if next == AlignHorizontally && phase != AlignHorizontally {
                        assert!(i.car_tracked && i.detection_age_s <= config.reacquired_within_s);
                    }
                    // The baseline never reacts to the car before it waits at the waiting point.
                    if config.strategy == SearchStrategy::Baseline && phase == FlyToWaitingPoint {
                        assert!(matches!(next, FlyToWaitingPoint | Wait));
                    }
                    // A stale track while low leads to the failsafe climb, never straight to flying
                    // across the arena at low height.
                    if phase == AscendAndRepeat
                        && !i.car_tracked
                        && !i.touchdown
                        && i.height_m < config.approach_height_m
                    {
                        assert_eq!(next, Failsafe);
                    }
                }
            }
        }
        for &phase in &Phase::ALL {
            assert!(
                reached.contains(&phase) || phase == Phase::Takeoff,
                "{phase:?} unreachable"
            );
        }
    }

    #[test]
    fn nominal_sequence_of_the_baseline() {
        use Phase::*;
        let c = MissionConfig::baseline();
        let base = MachineInputs {
            height_m: 0.0,
            at_target: false,
            car_tracked: false,
            detection_age_s: f64::INFINITY,
            horizontal_error_m: 10.0,
            relative_speed_mps: 3.0,
            straight_ahead: false,
            touchdown: false,
            tilt_deg: 3.0,
            car_accel_mps2: 0.0,
            coasting: false,
        };
        let mut p = Takeoff;
        let steps = [
            (
                MachineInputs {
                    height_m: 3.1,
                    ..base
                },
                FlyToWaitingPoint,
            ),
            (
                MachineInputs {
                    height_m: 8.0,
                    at_target: true,
                    ..base
                },
                Wait,
            ),
            (
                MachineInputs {
                    height_m: 8.0,
                    car_tracked: true,
                    detection_age_s: 0.0,
                    ..base
                },
                AlignHorizontally,
            ),
            (
                MachineInputs {
                    height_m: 8.0,
                    car_tracked: true,
                    detection_age_s: 0.0,
                    horizontal_error_m: 1.0,
                    ..base
                },
                Descend,
            ),
            (
                MachineInputs {
                    height_m: 4.1,
                    car_tracked: true,
                    detection_age_s: 0.0,
                    horizontal_error_m: 0.5,
                    ..base
                },
                AlignForLanding,
            ),
            (
                MachineInputs {
                    height_m: 4.0,
                    car_tracked: true,
                    detection_age_s: 0.0,
                    horizontal_error_m: 0.2,
                    relative_speed_mps: 0.2,
                    straight_ahead: true,
                    ..base
                },
                Land,
            ),
            (
                MachineInputs {
                    height_m: 1.8,
                    car_tracked: true,
                    detection_age_s: 0.0,
                    horizontal_error_m: 0.1,
                    touchdown: true,
                    ..base
                },
                Landed,
            ),
        ];
        for (i, expected) in steps {
            p = transition(p, &i, &c);
            assert_eq!(p, expected);
        }
    }

    #[test]
    fn coasting_on_the_prediction_is_no_loss_until_the_landing() {
        use Phase::*;
        let c = MissionConfig::default();
        let i = MachineInputs {
            height_m: 4.0,
            at_target: false,
            car_tracked: true,
            detection_age_s: 3.0,
            horizontal_error_m: 5.0,
            relative_speed_mps: 3.0,
            straight_ahead: false,
            touchdown: false,
            tilt_deg: 3.0,
            car_accel_mps2: 0.0,
            coasting: true,
        };
        assert_eq!(transition(AlignForLanding, &i, &c), AlignForLanding);
        assert_eq!(transition(Descend, &i, &c), AlignForLanding);
        assert_eq!(transition(Land, &i, &c), AscendAndRepeat);
        let untracked = MachineInputs {
            car_tracked: false,
            ..i
        };
        assert_eq!(transition(AlignForLanding, &untracked, &c), AscendAndRepeat);
        let plain = MachineInputs {
            coasting: false,
            ..i
        };
        assert_eq!(transition(AlignForLanding, &plain, &c), AscendAndRepeat);
    }
}
