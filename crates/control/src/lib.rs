//! Analytic model and trajectory-tracking control law of the LSMS cable-driven cranes.
//!
//! Section II of the paper (kinematics, cable lengths, transition angles) and Section III (the
//! switched control law and its performance bounds). Pure math, f64, SI units, no allocation in the
//! control step. Equation numbers in the docs are the paper's.

mod augment;
pub mod bounds;
pub mod cables;
pub mod envelope;
pub mod estimator;
pub mod geometry;
pub mod ids;
pub mod ik;
pub mod integral;
pub mod l1;
pub mod law;
pub mod model;
pub mod payload;
pub mod planar;
pub mod readings;
pub mod sampled;
pub mod sheave;
pub mod statics;
pub mod task;
pub mod transitions;

pub use cables::{CableA, CableAConfig, CableB, CableBConfig};
pub use envelope::SafeEnvelope;
pub use geometry::{Actuation, CranePoints, Geometry, StructuralParams, Vec3};
pub use ids::{Cable, Joint, Point, Pulley};
pub use integral::{IntegralAugmented, IntegralError, IntegralParams};
pub use l1::{L1Augmented, L1Error, L1Params};
pub use law::{Cables, ControlLaw, ControlOutput, Controller, Gains, Linearizable};
pub use model::{AnalyticModel, CableState};
pub use readings::Readings;
pub use sampled::SampledAugmentation;
pub use sheave::{PulleyRadii, SheaveError, SheaveModel};
pub use transitions::{Spreader, TransitionError, Transitions};
pub mod trajectory;

/// A number for an error message: as Rust prints it, or in exponent form when that is shorter
/// (`1e308`, not 309 digits).
pub fn short_num(x: f64) -> String {
    let plain = format!("{x}");
    let exp = format!("{x:e}");
    if exp.len() < plain.len() {
        exp
    } else {
        plain
    }
}

/// Input text quoted in an error message: control characters escaped, at most 40 characters
/// (longer text is cut, with its length), so that the message stays one readable line.
pub fn quote_input(text: &str) -> String {
    const MAX: usize = 40;
    let n = text.chars().count();
    let head: String = text
        .chars()
        .take(MAX)
        .collect::<String>()
        .escape_debug()
        .to_string();
    if n > MAX {
        format!("{head}… ({n} characters)")
    } else {
        head
    }
}
