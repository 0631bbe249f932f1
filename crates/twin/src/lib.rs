//! The physics twin of an LSMS crane: the [`TwinModel`] built once from a checked
//! [`lsms_model::CraneModel`], the [`TwinData`] a step advances by named stages, and the two cable
//! models (the massless wrap cable over the pulley colliders, [`cable`]; the bead chains, [`beads`]).
pub mod beads;
pub mod cable;
pub mod convert;
pub mod motor;
pub mod rng;
pub mod sensor;
pub mod snapshot;
pub mod twin;
pub use motor::{MotorModel, MotorStep, SpeedError};
pub use sensor::SensorModel;
pub use snapshot::{Observation, PulleyContact};
pub use twin::{
    step, twin_cable_lengths_at, CableSummary, PulleyState, StepPath, StepPathCounts, Stepper,
    Twin, TwinData, TwinError, TwinEvent, TwinModel, TwinOptions, TwinState, WaistFriction,
};
