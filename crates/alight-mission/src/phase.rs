//! The phases of the landing state machine (§5, Fig. 8).

use serde::{Deserialize, Serialize};

/// A phase of the mission.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// Climb from the ground.
    Takeoff,
    /// Fly to the waiting (search) point.
    FlyToWaitingPoint,
    /// Hover at the waiting point until the car is tracked.
    Wait,
    /// Align horizontally with the car through the meeting point M (Fig. 9).
    AlignHorizontally,
    /// Descend to the approach height while following the car.
    Descend,
    /// Follow at the approach height until aligned within the landing tolerance over a straight.
    AlignForLanding,
    /// Fast descent onto the roof; motors off on the rangefinder's touchdown signal.
    Land,
    /// The car was lost: climb while following its prediction, then look again.
    AscendAndRepeat,
    /// The car estimate went stale while low: climb straight up to a safe height.
    Failsafe,
    /// Motors off on the pad.
    Landed,
}

impl Phase {
    /// Every phase, in the order of Fig. 8.
    pub const ALL: [Phase; 10] = [
        Phase::Takeoff,
        Phase::FlyToWaitingPoint,
        Phase::Wait,
        Phase::AlignHorizontally,
        Phase::Descend,
        Phase::AlignForLanding,
        Phase::Land,
        Phase::AscendAndRepeat,
        Phase::Failsafe,
        Phase::Landed,
    ];

    /// The name used in reports and logs.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Takeoff => "takeoff",
            Phase::FlyToWaitingPoint => "fly_to_waiting_point",
            Phase::Wait => "wait",
            Phase::AlignHorizontally => "align_horizontally",
            Phase::Descend => "descend",
            Phase::AlignForLanding => "align_for_landing",
            Phase::Land => "land",
            Phase::AscendAndRepeat => "ascend_and_repeat",
            Phase::Failsafe => "failsafe",
            Phase::Landed => "landed",
        }
    }

    /// Index in [`Phase::ALL`].
    pub fn index(self) -> usize {
        Phase::ALL.iter().position(|p| *p == self).unwrap_or(0)
    }

    /// Whether the MPC follows the car in this phase.
    pub fn follows_car(self) -> bool {
        matches!(
            self,
            Phase::AlignHorizontally
                | Phase::Descend
                | Phase::AlignForLanding
                | Phase::Land
                | Phase::AscendAndRepeat
        )
    }
}
