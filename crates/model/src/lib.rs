//! The LSMS crane as a model: its URDF read and checked once (with the `<lsms>` extension), the
//! family scaler, the calibration of the geometry to given transition angles, the controller's belief
//! (the ε-perturbed nominal model of Assumption 4), whole-file reads and writes, the one-line errors of TOML input files, and the stability
//! of the sampled closed loop at a pose (the law of Eq. 23–27 on the linearized elastic plant).
pub mod belief;
pub mod calibrate;
pub mod family;
pub mod files;
pub mod stability;
pub mod table;
pub mod tomlfile;
pub mod urdf;
pub use urdf::{default_urdf_path, CraneModel, EndEffector, ModelError, BUILTIN_URDF};
