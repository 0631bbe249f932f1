//! The controller's belief about a crane: its nominal model (Assumption 4's ε-perturbed geometry of
//! the URDF) with point pulleys or the crane's sheaves.

use crate::urdf::CraneModel;
use lsms_control::{AnalyticModel, CranePoints, Geometry, TransitionError, Vec3};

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
