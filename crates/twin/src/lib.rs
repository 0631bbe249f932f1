//! The LSMS crane from URDF, and its physics twin.
pub mod cable;
pub mod calibrate;
pub mod urdf;
pub use urdf::{default_urdf_path, CraneModel, ModelError};
pub mod runner;
pub mod suite;
pub mod profile;
