//! Simulation profiles: what differs between the controller's nominal model and the crane it flies.

use lsms_model::belief::HARDWARE_EPSILON;
use lsms_model::CraneModel;

/// The two profiles of the closed loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProfileKind {
    /// Controller and twin share the exact geometry; point pulleys, stiff cables, ideal motors, exact sensing.
    Ideal,
    /// URDF pulley radii, elastic cables, motor lag and speed error, waist friction, sensor noise, and
    /// a geometric tolerance ε between the controller's nominal model and the twin.
    Hardware,
}

impl ProfileKind {
    /// The tolerance ε of Assumption 4 between the crane and the law's belief in it: 0 on the ideal
    /// profile, [`HARDWARE_EPSILON`] on the hardware one.
    pub fn epsilon(self) -> f64 {
        match self {
            ProfileKind::Ideal => 0.0,
            ProfileKind::Hardware => HARDWARE_EPSILON,
        }
    }

    /// The profile's name on the command line.
    pub fn key(self) -> &'static str {
        match self {
            ProfileKind::Ideal => "ideal",
            ProfileKind::Hardware => "hardware",
        }
    }
}

/// Motor speed-error bounds δ̄ of the hardware profile (rad/s at the motor; Assumption 5): 1 % of the
/// motors' top speed (30 rad/s waist, 300 rad/s A and B), the ripple a velocity loop on a geared
/// brushless motor leaves from cogging and encoder-differentiation noise.
pub const HARDWARE_SPEED_ERROR: [f64; 3] = [0.3, 3.0, 3.0];

/// The twin's options for a profile, starting at rest at `theta0`.
///
/// Hardware: URDF pulley radii (0.02 m) and cable rigidity (the URDF's, EA 2·10⁶ N and 3·10⁴ N s on the L35); motors with a 15 ms
/// first-order lag (a velocity loop of ~10 Hz bandwidth) within the URDF's speed and acceleration
/// limits, plus the speed error [`HARDWARE_SPEED_ERROR`] as sines of 4 s period and faster; waist
/// slewing-bearing friction of 3 N m Coulomb and 2 N m s/rad viscous; joint sensing with 16-bit
/// absolute encoders (quantum 2π/65536 ≈ 0.0055°) and 0.005° of noise left by the state estimator.
/// Ideal: point pulleys, 100× stiffer cables with 100× their damping (the same damping time constant,
/// so a cable never rings slack), ideal motors, no friction, exact sensing.
pub fn twin_options(kind: ProfileKind, theta0: [f64; 3]) -> lsms_twin::TwinOptions {
    use lsms_twin::{MotorModel, SensorModel, SpeedError, TwinOptions, WaistFriction};
    match kind {
        ProfileKind::Ideal => TwinOptions {
            pulley_radius: Some(0.0),
            ea_scale: 100.0,
            damping_scale: 100.0,
            initial_theta: theta0,
            ..TwinOptions::default()
        },
        ProfileKind::Hardware => TwinOptions {
            motors: MotorModel::FirstOrder {
                tau: 0.015,
                speed_error: SpeedError {
                    bound: HARDWARE_SPEED_ERROR,
                    period: 4.0,
                },
            },
            waist_friction: Some(WaistFriction {
                coulomb: 3.0,
                viscous: 2.0,
            }),
            sensors: SensorModel {
                noise_std: [0.005f64.to_radians(); 3],
                quantization: [std::f64::consts::TAU / 65536.0; 3],
            },
            initial_theta: theta0,
            ..TwinOptions::default()
        },
    }
}

/// The choices μ0 = μ = ξ = 0.9 with which the project evaluates Theorems 1–2: the tightest ultimate
/// bounds (they shrink as μ grows) that still leave a transient rate of (1 − μ)λ.
pub const THEOREM_MU: f64 = 0.9;

/// Theorems 1 and 2 (Eq. 38, 41) for a profile's disturbances and the controller `ctl` (its nominal
/// model, gains and cable geometry): δ̄ of [`HARDWARE_SPEED_ERROR`] and ε of [`HARDWARE_EPSILON`] for
/// the hardware profile, zero for the ideal one; `theta_d_bar` ≥ ‖θ̇_d‖ of shoulder and elbow over the
/// trajectory; the initial errors are zero (the suite starts on θ_d).
pub fn theorem_bounds(
    model: &CraneModel,
    ctl: &lsms_control::Controller,
    kind: ProfileKind,
    theta_d_bar: f64,
) -> (
    lsms_control::bounds::Theorem1,
    lsms_control::bounds::Theorem2,
) {
    use lsms_control::bounds::{theorem1, theorem2_for, Theorem2Inputs};
    let (delta, eps) = match kind {
        ProfileKind::Ideal => ([0.0; 3], 0.0),
        ProfileKind::Hardware => (HARDWARE_SPEED_ERROR, HARDWARE_EPSILON),
    };
    let t1 = theorem1(
        ctl.model.act.i0,
        ctl.gains.kappa0,
        delta[0],
        THEOREM_MU,
        0.0,
    );
    let t2 = theorem2_for(
        ctl,
        &model.envelope,
        &Theorem2Inputs {
            epsilon: eps,
            xi: THEOREM_MU,
            mu: THEOREM_MU,
            delta_bar: delta[1].hypot(delta[2]),
            theta_d_bar,
            e_initial: 0.0,
        },
    );
    (t1, t2)
}
