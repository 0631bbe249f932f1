//! Simulation profiles: what differs between the controller's nominal model and the crane it flies.

use crate::urdf::CraneModel;
use lsms_control::{AnalyticModel, CranePoints, Geometry, TransitionError, Vec3};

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
    /// The profile's name on the command line.
    pub fn key(self) -> &'static str {
        match self {
            ProfileKind::Ideal => "ideal",
            ProfileKind::Hardware => "hardware",
        }
    }
}

/// The cable geometry of the controller's (or a comparison's) analytic model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CableGeometry {
    /// Point pulleys: the paper's model (Tables I–II, Eq. 4–12).
    Point,
    /// Sheaves with the URDF's pulley radii ([`lsms_control::sheave`]).
    Sheave,
}

impl CableGeometry {
    /// The name on the command line and in reports.
    pub fn key(self) -> &'static str {
        match self {
            CableGeometry::Point => "point",
            CableGeometry::Sheave => "sheave",
        }
    }
}

/// The paper's controller for a profile's belief: the ε-perturbed nominal model, evaluated with
/// point pulleys or with the nominal sheaves ([`nominal_sheave`]).
pub fn nominal_controller(
    model: &CraneModel,
    epsilon: f64,
    cables: CableGeometry,
    gains: lsms_control::Gains,
) -> Result<lsms_control::Controller, crate::urdf::ModelError> {
    let nominal = nominal_model(model, epsilon)?;
    Ok(match cables {
        CableGeometry::Point => lsms_control::Controller::new(nominal, gains),
        CableGeometry::Sheave => lsms_control::Controller::with_sheaves(
            nominal,
            nominal_sheave(model, epsilon).map_err(|e| crate::urdf::ModelError::Invalid {
                element: "sheave model".into(),
                message: e.to_string(),
            })?,
            gains,
        ),
    })
}

/// Geometric tolerance ε of Assumption 4 in the hardware profile: 0.5 %, i.e. ±5 mm on the 1 m
/// distances, what a tape-and-CAD survey of a lab crane gets.
pub const HARDWARE_EPSILON: f64 = 0.005;

/// Move every point A–K by ε |p| along a fixed in-plane direction of its own (a deterministic pattern,
/// golden-angle spaced), so that distances and angles of the nominal model differ from the real ones
/// by about ε (Assumption 4). Point C and G are joint origins and stay where they are.
pub fn perturb_points(p: &CranePoints, epsilon: f64) -> CranePoints {
    let shift = |q: Vec3, k: usize, in_xz: bool| {
        let a = 2.399_963_229_728_653 * k as f64; // golden angle
        let dir = if in_xz {
            Vec3::new(a.cos(), 0.0, a.sin())
        } else {
            Vec3::new(a.cos(), a.sin(), 0.0)
        };
        q + dir * (epsilon * q.norm())
    };
    CranePoints {
        a: p.c + shift(p.a - p.c, 1, true),
        b: p.c + shift(p.b - p.c, 2, true),
        c: p.c,
        d: shift(p.d, 3, false),
        e: shift(p.e, 4, false),
        f: shift(p.f, 5, false),
        g: p.g,
        h: shift(p.h, 6, false),
        i: shift(p.i, 7, false),
        j: shift(p.j, 8, false),
        k: p.k,
    }
}

/// The controller's nominal model for a profile: exact for `Ideal`, perturbed by ε for `Hardware`.
pub fn nominal_model(model: &CraneModel, epsilon: f64) -> Result<AnalyticModel, TransitionError> {
    AnalyticModel::new(&Geometry {
        points: perturb_points(&model.geometry.points, epsilon),
        actuation: model.geometry.actuation,
    })
}

/// The controller's nominal sheave model for a profile: the ε-perturbed points of
/// [`nominal_model`] with the URDF's pulley radii (the belief's sheaves), checked over Ω_s (every
/// transition inside it, every tangent span existing).
pub fn nominal_sheave(
    model: &CraneModel,
    epsilon: f64,
) -> Result<lsms_control::SheaveModel, lsms_control::SheaveError> {
    lsms_control::SheaveModel::new_in(
        &Geometry {
            points: perturb_points(&model.geometry.points, epsilon),
            actuation: model.geometry.actuation,
        },
        model.pulley_radii(),
        &model.envelope,
    )
}

/// Motor speed-error bounds δ̄ of the hardware profile (rad/s at the motor; Assumption 5): 1 % of the
/// motors' top speed (30 rad/s waist, 300 rad/s A and B), the ripple a velocity loop on a geared
/// brushless motor leaves from cogging and encoder-differentiation noise.
pub const HARDWARE_SPEED_ERROR: [f64; 3] = [0.3, 3.0, 3.0];

/// The twin's options for a profile, starting at rest at `theta0`.
///
/// Hardware: URDF pulley radii (0.02 m) and cable rigidity (EA 5·10⁵ N); motors with a 15 ms
/// first-order lag (a velocity loop of ~10 Hz bandwidth) within the URDF's speed and acceleration
/// limits, plus the speed error [`HARDWARE_SPEED_ERROR`] as sines of 4 s period and faster; waist
/// slewing-bearing friction of 3 N m Coulomb and 2 N m s/rad viscous; joint sensing with 16-bit
/// absolute encoders (quantum 2π/65536 ≈ 0.0055°) and 0.005° of noise left by the state estimator.
/// Ideal: point pulleys, 100× stiffer cables with 100× their damping (the same damping time constant,
/// so a cable never rings slack), ideal motors, no friction, exact sensing.
pub fn twin_options(kind: ProfileKind, theta0: [f64; 3]) -> crate::TwinOptions {
    use crate::{MotorModel, SensorModel, SpeedError, TwinOptions, WaistFriction};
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
