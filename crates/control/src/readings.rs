//! [`Readings`]: what a crane senses at one instant, the only input a control law
//! ([`crate::ControlLaw`]) and the fault supervisor get from the plant.

/// What a crane senses at one instant: its joint encoders, its motor speed readings and its cable
/// tension readings. It holds no true state, so a law or a supervisor that takes it cannot see one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Readings {
    /// Time of the readings (s).
    pub t: f64,
    /// Joint encoder readings θ (rad): the true angles through the sensors' noise, quantum and
    /// faults.
    pub theta: [f64; 3],
    /// Motor speed readings ω = (ω0, ω_A, ω_B) (rad/s).
    pub omega: [f64; 3],
    /// Tension readings of cables A and B (N); NaN where the crane has no load cell.
    pub tension: [f64; 2],
}
