//! The LSMS crane from URDF, and its physics twin.
pub mod cable;
pub mod calibrate;
pub mod urdf;
pub use urdf::{default_urdf_path, CraneModel, ModelError};
pub mod beads;
pub mod convert;
pub mod family;
pub mod faults;
pub mod feasibility;
pub mod files;
pub mod motor;
pub mod profile;
pub mod runner;
pub mod sensor;
pub mod step_study;
pub mod suite;
pub mod supervisor;
pub mod twin;
pub mod validate;
pub use motor::{MotorModel, MotorStep, SpeedError};
pub use sensor::SensorModel;
pub use twin::{
    step, twin_cable_lengths_at, CableSummary, PulleyState, Stepper, Twin, TwinData, TwinError,
    TwinEvent, TwinModel, TwinOptions, TwinState, WaistFriction,
};
