//! What the stack believes about the world, in a scenario: the `[pad]` and `[airframe]` tables.
//!
//! Every physical fact is stated once, in the world's tables (`car.pad_height_m`,
//! `contact.pad_size_m`, `contact.leg_length_m`, `vision.render.pattern`, `vehicle`). The stack's
//! belief about it is copied from there, unless the scenario gives the stack's key explicitly —
//! to test a wrong belief. Such an override is printed by `alight config` and recorded in every
//! report (`belief_overrides`).

use serde::{Deserialize, Serialize};

/// `[pad]`: the stack's belief about the pad (each key: copied from the world when absent).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PadBelief {
    /// Height of the pad above the ground, m (world: `car.pad_height_m`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub height_m: Option<f64>,
    /// Side of the white square, m (world: `contact.pad_size_m`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub square_side_m: Option<f64>,
    /// Outer diameter of the ring, m (world: `vision.render.pattern.ring_outer_diameter_m`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ring_outer_diameter_m: Option<f64>,
    /// Width of the ring, m (world: `vision.render.pattern.ring_width_m`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ring_width_m: Option<f64>,
    /// Width of the cross's bars, m (world: `vision.render.pattern.cross_width_m`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bar_width_m: Option<f64>,
    /// Length of the cross's bars, m (world: `vision.render.pattern.cross_length_m`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cross_length_m: Option<f64>,
}

/// `[airframe]`: the stack's belief about its airframe (each key: copied from the world when
/// absent).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AirframeBelief {
    /// Take-off mass, kg (world: `vehicle.mass_kg`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mass_kg: Option<f64>,
    /// Total maximum thrust, N (world: `vehicle.thrust_to_weight` × weight).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_thrust_n: Option<f64>,
    /// Legs below the centre of mass, m (world: `contact.leg_length_m`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub leg_length_m: Option<f64>,
}

/// One belief the scenario sets against the world.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BeliefOverride {
    /// The stack's key (`pad.height_m`).
    pub key: &'static str,
    /// The value the stack believes.
    pub value: f64,
    /// The world's key (`car.pad_height_m`).
    pub world_key: &'static str,
    /// The world's value.
    pub world_value: f64,
}

/// A belief: the override if given, else the world's value; the override is recorded.
pub fn believe(
    given: Option<f64>,
    key: &'static str,
    world_key: &'static str,
    world_value: f64,
    overrides: &mut Vec<BeliefOverride>,
) -> f64 {
    match given {
        Some(value) => {
            overrides.push(BeliefOverride {
                key,
                value,
                world_key,
                world_value,
            });
            value
        }
        None => world_value,
    }
}
