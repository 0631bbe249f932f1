//! Inverse kinematics of the end effector K in closed form, with its two solutions, and K's
//! Jacobian (the building blocks the paper's future work names for pick-and-place: "the inverse
//! kinematics of the LSMS, which have two possible solutions").
//!
//! By Eq. (1), K in {G} is R_0^G(θ0) (C + R_1^0(θ1) (G + R_2^1(θ2) K)), with C in {0}, G in {1} and
//! K in {2}. The shoulder and elbow turn about the z axes of {1} and {2}, both normal to the crane's
//! plane (the x–z plane of {0}), so:
//!
//! - the waist sees K at a fixed offset w = G_z + K_z out of the crane's plane: from the target's
//!   horizontal position it gives θ0 (K in front of the waist axis, the crane's reach);
//! - in the plane, the point q(θ2) = G + R_2^1(θ2) K of {1}, turned by θ1, must reach the target
//!   P = (x0 − C_x, C_z − z0) seen from C. |q(θ2)| = |P| is a cos θ2 + b sin θ2 = c with
//!   a = G·K, b = G_y K_x − G_x K_y, c = (|P|² − |G|² − |K|²)/2 (in-plane components), whose two
//!   roots θ2 = atan2(b, a) ± acos(c/√(a² + b²)) are the two solutions; each gives θ1 as the angle
//!   that turns q(θ2) onto P.

use crate::envelope::SafeEnvelope;
use crate::geometry::{forward_kinematics, link_frames, CranePoints, Vec3};
use nalgebra::Matrix3;
use std::f64::consts::{PI, TAU};

/// How far (rad) a solution may lie beyond Ω_s's boundary and still count as inside: the rounding
/// of the closed form, far below any encoder's resolution.
pub const BOUNDARY_RAD: f64 = 1e-9;

/// Which root of a cos θ2 + b sin θ2 = c a solution is: θ2 = atan2(b, a) + acos(…) or − acos(…).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Branch {
    /// θ2 = atan2(b, a) + acos(c/√(a² + b²)).
    Plus,
    /// θ2 = atan2(b, a) − acos(c/√(a² + b²)).
    Minus,
}

/// One solution of the inverse kinematics: the joint angles, whether they lie inside Ω_s (the
/// joint limits), and the forward-kinematics residual.
#[derive(Clone, Debug, PartialEq)]
pub struct IkSolution {
    /// The root it comes from.
    pub branch: Branch,
    /// θ = (θ0, θ1, θ2) (rad), each wrapped to (−π, π].
    pub theta: [f64; 3],
    /// Why the solution is outside Ω_s (the first joint out, its angle and its range), if it is.
    pub outside: Option<String>,
    /// |FK(θ) − target| (m).
    pub residual_m: f64,
}

impl IkSolution {
    /// Whether the solution lies inside Ω_s.
    pub fn feasible(&self) -> bool {
        self.outside.is_none()
    }
}

/// Why a target has no solution.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum IkError {
    /// A coordinate is not finite.
    #[error("the target ({0}, {1}, {2}) m is not a finite point")]
    NotFinite(f64, f64, f64),
    /// The target is closer to the waist axis than K's offset from the crane's plane.
    #[error("the target is {radius_m:.4} m from the waist axis, inside K's {offset_m:.4} m offset from the crane's plane")]
    InsideOffset {
        /// The target's distance from the waist axis (m).
        radius_m: f64,
        /// |w|, K's distance from the crane's plane (m).
        offset_m: f64,
    },
    /// The target is out of the arm's reach from the shoulder, or too close to it.
    #[error("the target is {distance_m:.4} m from the shoulder C; the arm reaches {min_m:.4} to {max_m:.4} m")]
    OutOfReach {
        /// |P|, the target's in-plane distance from C (m).
        distance_m: f64,
        /// The shortest reach (m).
        min_m: f64,
        /// The longest reach (m).
        max_m: f64,
    },
}

/// The position of the end effector K in {G} for θ (Eq. 1).
pub fn end_effector(p: &CranePoints, theta: &[f64; 3]) -> Vec3 {
    forward_kinematics(p, theta).k
}

/// The Jacobian ∂K/∂θ of the end effector in {G} (m/rad): column i is the joint's axis in {G}
/// crossed with K's lever from a point of that axis (the waist axis through the base, the shoulder's
/// through C, the elbow's through G).
pub fn jacobian(p: &CranePoints, theta: &[f64; 3]) -> Matrix3<f64> {
    let [(r0, o0), (r1, c), (r2, g)] = link_frames(p, theta);
    let k = g + r2 * p.k;
    let z = Vec3::z();
    Matrix3::from_columns(&[
        (r0 * z).cross(&(k - o0)),
        (r1 * z).cross(&(k - c)),
        (r2 * z).cross(&(k - g)),
    ])
}

/// Wrap an angle to (−π, π].
fn wrap(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI {
        w + TAU
    } else {
        w
    }
}

/// The two inverse-kinematics solutions that put K at `target` (m, in {G}), each checked against
/// Ω_s (`envelope`). Both are returned whenever a real solution exists, feasible or not (at the
/// edge of the reach they coincide).
pub fn inverse_kinematics(
    p: &CranePoints,
    envelope: &SafeEnvelope,
    target: Vec3,
) -> Result<[IkSolution; 2], IkError> {
    if !target.iter().all(|v| v.is_finite()) {
        return Err(IkError::NotFinite(target.x, target.y, target.z));
    }
    // The waist: (x0, y0) of K in {0}, with y0 = C_y + w fixed by the out-of-plane offsets.
    let y0 = p.c.y + p.g.z + p.k.z;
    let rho = target.x.hypot(target.y);
    if rho < y0.abs() {
        return Err(IkError::InsideOffset {
            radius_m: rho,
            offset_m: y0.abs(),
        });
    }
    let x0 = (rho * rho - y0 * y0).sqrt();
    let theta0 = wrap(target.y.atan2(target.x) - y0.atan2(x0));
    // The plane: P seen from C, in the coordinates where R_1^0(θ1) is a turn by θ1.
    let px = x0 - p.c.x;
    let py = p.c.z - target.z;
    let (gx, gy, kx, ky) = (p.g.x, p.g.y, p.k.x, p.k.y);
    let a = gx * kx + gy * ky;
    let b = gy * kx - gx * ky;
    let r2 = px * px + py * py;
    let c = (r2 - (gx * gx + gy * gy) - (kx * kx + ky * ky)) / 2.0;
    let ab = a.hypot(b);
    // A target on the edge of the reach (the arm stretched out or folded) may come out a few ulps
    // beyond it: within 10⁻¹² it is on the edge.
    if ab == 0.0 || (c / ab).abs() > 1.0 + 1e-12 {
        let (lg, lk) = (gx.hypot(gy), kx.hypot(ky));
        return Err(IkError::OutOfReach {
            distance_m: r2.sqrt(),
            min_m: (lg - lk).abs(),
            max_m: lg + lk,
        });
    }
    let phi = b.atan2(a);
    let alpha = (c / ab).clamp(-1.0, 1.0).acos();
    let solve = |branch: Branch| {
        let theta2 = wrap(match branch {
            Branch::Plus => phi + alpha,
            Branch::Minus => phi - alpha,
        });
        let (s2, c2) = theta2.sin_cos();
        let (qx, qy) = (gx + c2 * kx - s2 * ky, gy + s2 * kx + c2 * ky);
        let theta1 = wrap(py.atan2(px) - qy.atan2(qx));
        let theta = [theta0, theta1, theta2];
        let residual_m = (end_effector(p, &theta) - target).norm();
        // Rounding of the closed form may put a pose on the boundary of Ω_s an ulp outside it.
        let outside = crate::Joint::ALL.into_iter().find(|j| {
            let i = j.index();
            !(theta[i] >= envelope.theta_min[i] - BOUNDARY_RAD
                && theta[i] <= envelope.theta_max[i] + BOUNDARY_RAD)
        });
        let outside = outside.map(|j| {
            let i = j.index();
            format!(
                "the {j} angle {:.3}° is outside Ω_s [{:.3}, {:.3}]°",
                theta[i].to_degrees(),
                envelope.theta_min[i].to_degrees(),
                envelope.theta_max[i].to_degrees()
            )
        });
        IkSolution {
            branch,
            theta,
            outside,
            residual_m,
        }
    };
    Ok([solve(Branch::Plus), solve(Branch::Minus)])
}

/// The branch whose root gives the elbow angle `theta2`: which side of the line of the arm the
/// forearm bends (θ2 − atan2(b, a) in (0, π] is [`Branch::Plus`]).
pub fn branch_of(p: &CranePoints, theta2: f64) -> Branch {
    let (a, b) = (p.g.x * p.k.x + p.g.y * p.k.y, p.g.y * p.k.x - p.g.x * p.k.y);
    if wrap(theta2 - b.atan2(a)) > 0.0 {
        Branch::Plus
    } else {
        Branch::Minus
    }
}

/// The elbow angle at which K is singular (the forearm in line with the arm: the two branches
/// meet), in (−π, π].
pub fn straight_elbow(p: &CranePoints) -> f64 {
    wrap(p.g.y.atan2(p.g.x) - p.k.y.atan2(p.k.x))
}

/// One sample of K's workspace in the arm's plane (θ0 = 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorkspacePoint {
    /// θ1, θ2 (rad), inside Ω_s.
    pub theta: [f64; 2],
    /// K's horizontal distance from the waist axis (m), in the arm's plane.
    pub reach_m: f64,
    /// K's height above the base (m; −z of {G}).
    pub height_m: f64,
    /// The inverse-kinematics branch this pose is.
    pub branch: Branch,
}

/// The set K reaches inside Ω_s, in the arm's plane: K at an n × n grid of (θ1, θ2) over Ω_s (n
/// between 2 and 1000), with the branch of each pose.
pub fn workspace(p: &CranePoints, envelope: &SafeEnvelope, n: usize) -> Vec<WorkspacePoint> {
    let n = n.clamp(2, 1000);
    let at = |i: usize, k: usize| {
        envelope.theta_min[i]
            + (envelope.theta_max[i] - envelope.theta_min[i]) * k as f64 / (n - 1) as f64
    };
    let mut out = Vec::with_capacity(n * n);
    for k1 in 0..n {
        for k2 in 0..n {
            let theta = [0.0, at(1, k1), at(2, k2)];
            let kp = end_effector(p, &theta);
            out.push(WorkspacePoint {
                theta: [theta[1], theta[2]],
                reach_m: kp.x.hypot(kp.y),
                height_m: -kp.z,
                branch: branch_of(p, theta[2]),
            });
        }
    }
    out
}

/// The smallest singular value of K's Jacobian at θ (m/rad): zero at a singular configuration,
/// where K cannot move in some direction (the arm stretched out or folded, K on the waist axis).
pub fn manipulability(p: &CranePoints, theta: &[f64; 3]) -> f64 {
    let s = jacobian(p, theta).singular_values();
    s.iter().copied().fold(f64::INFINITY, f64::min)
}

/// A planar test crane with an out-of-plane offset (points in metres, in their link frames), for
/// the tests of this module and of [`crate::task`].
#[cfg(test)]
pub(crate) fn test_crane() -> CranePoints {
    let v = Vec3::new;
    CranePoints {
        a: v(-0.1, 0.0, -0.2),
        b: v(-0.1, 0.0, -0.3),
        c: v(0.1, 0.02, -1.2),
        d: v(0.4, 0.1, 0.0),
        e: v(1.0, 0.05, 0.0),
        f: v(1.2, -0.05, 0.0),
        g: v(1.6, 0.0, 0.0),
        h: v(0.3, 0.1, 0.0),
        i: v(0.5, -0.1, 0.0),
        j: v(1.2, 0.0, 0.0),
        k: v(1.7, -0.05, 0.01),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn crane() -> CranePoints {
        test_crane()
    }

    fn envelope() -> SafeEnvelope {
        SafeEnvelope {
            theta_min: [-PI, -0.7, -0.8],
            theta_max: [PI, 0.7, 0.8],
        }
    }

    /// FK∘IK is the identity to 10⁻⁹ m over a grid of joint angles, and one of the two solutions is
    /// the θ the target came from.
    #[test]
    fn both_solutions_reach_the_target_and_one_is_the_original_pose() {
        let p = crane();
        let mut worst = 0.0f64;
        for i0 in -4..=4 {
            for i1 in -6..=6 {
                for i2 in -6..=6 {
                    let theta = [0.7 * i0 as f64, 0.1 * i1 as f64, 0.12 * i2 as f64];
                    let target = end_effector(&p, &theta);
                    let sols = inverse_kinematics(&p, &envelope(), target).unwrap();
                    for s in &sols {
                        worst = worst.max(s.residual_m);
                        assert!(s.residual_m < 1e-9, "{theta:?}: {s:?}");
                    }
                    let back = sols
                        .iter()
                        .any(|s| (0..3).all(|j| wrap(s.theta[j] - theta[j]).abs() < 1e-7));
                    assert!(back, "{theta:?} is not among {sols:?}");
                    let inside = envelope().contains(&theta);
                    assert!(sols.iter().any(|s| s.feasible()) || !inside);
                }
            }
        }
        assert!(worst < 1e-9, "{worst}");
    }

    /// `branch_of` names the root that gives the pose back.
    #[test]
    fn branch_of_names_the_root_of_the_pose() {
        let p = crane();
        for t2 in [-0.7, -0.3, 0.2, 0.6] {
            let theta = [0.1, 0.2, t2];
            let sols = inverse_kinematics(&p, &envelope(), end_effector(&p, &theta)).unwrap();
            let own = sols
                .iter()
                .find(|s| (s.theta[2] - t2).abs() < 1e-9)
                .unwrap();
            assert_eq!(own.branch, branch_of(&p, t2), "{t2}");
        }
        assert!(manipulability(&p, &[0.0, 0.1, straight_elbow(&p)]) < 1e-9);
    }

    /// The analytic Jacobian agrees with central differences of the forward kinematics.
    #[test]
    fn the_jacobian_is_the_derivative_of_the_forward_kinematics() {
        let p = crane();
        for theta in [[0.3, -0.2, 0.4], [-2.0, 0.5, -0.6], [0.0, 0.0, 0.0]] {
            let j = jacobian(&p, &theta);
            let h = 1e-6;
            for i in 0..3 {
                let (mut up, mut dn) = (theta, theta);
                up[i] += h;
                dn[i] -= h;
                let d = (end_effector(&p, &up) - end_effector(&p, &dn)) / (2.0 * h);
                assert!(
                    (d - j.column(i)).norm() < 1e-8,
                    "{theta:?} joint {i}: {d} vs {}",
                    j.column(i)
                );
            }
        }
    }

    /// Out of reach and inside the offset are errors; a solution outside Ω_s says which joint.
    #[test]
    fn unreachable_targets_are_errors_and_infeasible_solutions_say_why() {
        let p = crane();
        let far = Vec3::new(10.0, 0.0, -1.0);
        assert!(matches!(
            inverse_kinematics(&p, &envelope(), far),
            Err(IkError::OutOfReach { .. })
        ));
        let on_axis = Vec3::new(0.0, 0.0, -1.0);
        assert!(matches!(
            inverse_kinematics(&p, &envelope(), on_axis),
            Err(IkError::InsideOffset { .. })
        ));
        let target = end_effector(&p, &[0.2, 0.3, 0.5]);
        // An elbow range of [0, 0.8] rad: the other solution bends the elbow the other way.
        let elbow_up = SafeEnvelope {
            theta_min: [-PI, -0.7, 0.0],
            theta_max: [PI, 0.7, 0.8],
        };
        let sols = inverse_kinematics(&p, &elbow_up, target).unwrap();
        let out: Vec<_> = sols.iter().filter(|s| !s.feasible()).collect();
        assert_eq!(out.len(), 1, "{sols:?}");
        let why = out[0].outside.as_deref().unwrap();
        assert!(
            why.contains(" angle ") && why.contains("outside Ω_s"),
            "{why}"
        );
        // Stretched out straight, the arm is singular: the two solutions coincide.
        let s = manipulability(
            &p,
            &[0.0, 0.0, (-p.k.y).atan2(p.k.x) + (p.g.y).atan2(p.g.x)],
        );
        assert!(s < 1e-3, "{s}");
        assert!(manipulability(&p, &[0.0, 0.2, 0.5]) > 0.05);
    }
}
