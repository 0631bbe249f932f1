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
