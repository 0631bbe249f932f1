//! Analytic model and trajectory-tracking control law of the LSMS cable-driven cranes.
//!
//! Section II of the paper (kinematics, cable lengths, transition angles) and Section III (the
//! switched control law and its performance bounds). Pure math, f64, SI units, no allocation in the
//! control step. Equation numbers in the docs are the paper's.

pub mod bounds;
pub mod cables;
pub mod envelope;
pub mod geometry;
pub mod ids;
pub mod law;
pub mod model;
pub mod sheave;
pub mod statics;
pub mod transitions;

pub use cables::{CableA, CableAConfig, CableB, CableBConfig};
pub use envelope::SafeEnvelope;
pub use geometry::{Actuation, CranePoints, Geometry, StructuralParams, Vec3};
pub use ids::{Cable, Joint, Point, Pulley};
pub use law::{Cables, ControlLaw, ControlOutput, Controller, Gains};
pub use model::{AnalyticModel, CableState};
pub use sheave::{PulleyRadii, SheaveError, SheaveModel};
pub use transitions::{Spreader, TransitionError, Transitions};
pub mod trajectory;
