//! Static moment balance of the arm and forearm with point pulleys: the cable tensions that hold a pose
//! (the check behind Assumption 1 that Ω_s keeps both cables in tension).

use crate::cables::{CableAConfig, CableBConfig};
use crate::geometry::{forward_kinematics, CranePoints, Vec3};
use crate::model::AnalyticModel;

/// A link's mass and centre of mass in its own frame ({1} for the arm, {2} for the forearm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkMass {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the link frame (m).
    pub com: Vec3,
}

/// Cable tensions (N) that balance gravity at a pose; negative means the cable would have to push.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaticTensions {
    /// Tension of cable A (N).
    pub t_a: f64,
    /// Tension of cable B (N).
    pub t_b: f64,
}

/// Moment about the joint axis through `o` (the plane normal e_{0y} = e_{1z}) of force `f` at `p`.
fn moment(o: &Vec3, p: &Vec3, f: &Vec3) -> f64 {
    (p - o).cross(f).y
}

/// Solve the moment balance of the forearm about G and of arm + forearm about C in gravity `g`
/// (m/s², along +z of {G}), with `payload` (kg) at K and each cable in the configuration the model
/// assigns at (θ1, θ2). Point pulleys: the cable's force on a link acts along its straight segments.
#[allow(
    clippy::too_many_arguments,
    reason = "the statics of Eq. (2) take the crane's parts and the pose as the paper names them"
)]
pub fn static_tensions(
    points: &CranePoints,
    model: &AnalyticModel,
    arm: &LinkMass,
    forearm: &LinkMass,
    payload: f64,
    g: f64,
    theta1: f64,
    theta2: f64,
) -> StaticTensions {
    let theta = [0.0, theta1, theta2];
    let q = forward_kinematics(points, &theta);
    let (ca, cb) = model.configs(theta1, theta2);
    let arm_com = forward_kinematics(
        &CranePoints {
            g: arm.com,
            ..*points
        },
        &theta,
    )
    .g;
    let fore_com = forward_kinematics(
        &CranePoints {
            k: forearm.com,
            ..*points
        },
        &theta,
    )
    .k;
    let down = Vec3::new(0.0, 0.0, g);
    let tau_fore =
        moment(&q.g, &fore_com, &(down * forearm.mass)) + moment(&q.g, &q.k, &(down * payload));
    let tau_all = moment(&q.c, &arm_com, &(down * arm.mass))
        + moment(&q.c, &fore_com, &(down * forearm.mass))
        + moment(&q.c, &q.k, &(down * payload));
    // Cable B on the forearm: the span from F pulls the first forearm point it touches toward F.
    let first_b = match cb {
        CableBConfig::A => q.j,
        CableBConfig::B => q.i,
        CableBConfig::C => q.h,
    };
    let u_bf = (q.f - first_b).normalize();
    let t_b = -tau_fore / moment(&q.g, &first_b, &u_bf);
    // Cable A on the arm: the span from A pulls the first arm point it touches toward A.
    let first_a = match ca {
        CableAConfig::A => q.e,
        CableAConfig::B => q.d,
    };
    let u_a = (q.a - first_a).normalize();
    // Cable B on arm + forearm: only the span F→B is external.
    let u_fb = (q.b - q.f).normalize();
    let tau_b = t_b * moment(&q.c, &q.f, &u_fb);
    let t_a = -(tau_all + tau_b) / moment(&q.c, &first_a, &u_a);
    StaticTensions { t_a, t_b }
}
