//! Task-space moves of the end effector K: straight lines in {G} between timed waypoints, turned
//! into a joint-space θ_d(t), θ̇_d(t) through the inverse kinematics ([`crate::ik`]) and K's
//! Jacobian, on one branch of the two solutions. A move that would need the other branch, or that
//! passes through a singular pose, is refused naming the time, the point and the reason.
//!
//! On each segment K moves along the line p(τ) = p0 + s(τ)(p1 − p0) with the rest-to-rest
//! minimum-jerk law s = 10τ³ − 15τ⁴ + 6τ⁵ (τ = (t − t0)/T), so it stops at every waypoint. The
//! line is sampled every `dt`: θ by the inverse kinematics, θ̇ = J⁻¹ ṗ; the joint trajectory is
//! [`Trajectory::from_rows`] through these samples (quintic Hermite segments), which follows the
//! line to within the interpolation error of the sampling (tested).

use crate::envelope::SafeEnvelope;
use crate::geometry::{CranePoints, Vec3};
use crate::ik::{inverse_kinematics, jacobian, manipulability, Branch, IkError, IkSolution};
use crate::trajectory::{Row, Trajectory, TrajectoryError};
use std::f64::consts::TAU;

/// Sampling step (s) of a task-space move: K's line is solved for θ this often.
pub const TASK_DT: f64 = 0.02;

/// Smallest singular value of K's Jacobian (m/rad) a move may pass through: below it the pose is
/// too near the singular elbow-straight configuration for θ̇ = J⁻¹ ṗ to be meaningful.
pub const MIN_MANIPULABILITY: f64 = 0.02;

/// Most samples a task-space move may have (a longer move is refused before it is solved).
pub const MAX_TASK_SAMPLES: usize = 1_000_000;

/// A timed waypoint of K: its position (m, in {G}) at time t (s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskWaypoint {
    /// Time (s).
    pub t: f64,
    /// K in {G} (m).
    pub p: Vec3,
}

/// Why a task-space move was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TaskError {
    /// Fewer than two waypoints, or times not increasing.
    #[error("a task-space move needs at least two waypoints with increasing times")]
    TooFewPoints,
    /// The move has more samples than [`MAX_TASK_SAMPLES`].
    #[error("the move lasts {duration_s} s: more than {MAX_TASK_SAMPLES} samples of {TASK_DT} s")]
    TooLong {
        /// Its duration (s).
        duration_s: f64,
    },
    /// A point of the line has no inverse kinematics.
    #[error("at t = {t:.3} s, K at ({:.4}, {:.4}, {:.4}) m: {source}", point[0], point[1], point[2])]
    Unreachable {
        /// The time (s).
        t: f64,
        /// The point (m, in {G}).
        point: [f64; 3],
        /// Why.
        source: IkError,
    },
    /// The branch of the move is outside Ω_s there, and only the other branch is inside.
    #[error("at t = {t:.3} s, K at ({:.4}, {:.4}, {:.4}) m: the move needs a branch change ({reason})", point[0], point[1], point[2])]
    BranchChange {
        /// The time (s).
        t: f64,
        /// The point (m, in {G}).
        point: [f64; 3],
        /// Why the move's branch is out.
        reason: String,
    },
    /// Neither solution is inside Ω_s there.
    #[error("at t = {t:.3} s, K at ({:.4}, {:.4}, {:.4}) m: {reason}", point[0], point[1], point[2])]
    Outside {
        /// The time (s).
        t: f64,
        /// The point (m, in {G}).
        point: [f64; 3],
        /// Why the move's branch is out.
        reason: String,
    },
    /// The line passes (near) a singular pose.
    #[error("at t = {t:.3} s, K at ({:.4}, {:.4}, {:.4}) m: the move passes a singular pose (smallest singular value of K's Jacobian {sigma:.2e} m/rad < {MIN_MANIPULABILITY})", point[0], point[1], point[2])]
    Singular {
        /// The time (s).
        t: f64,
        /// The point (m, in {G}).
        point: [f64; 3],
        /// The smallest singular value there (m/rad).
        sigma: f64,
    },
    /// Neither branch flies the move.
    #[error("on neither branch: plus {plus}; minus {minus}")]
    NeitherBranch {
        /// Why the plus branch does not.
        plus: Box<TaskError>,
        /// Why the minus branch does not.
        minus: Box<TaskError>,
    },
    /// The joint trajectory through the samples was refused.
    #[error(transparent)]
    Trajectory(#[from] TrajectoryError),
}

/// The minimum-jerk law s(τ) and its derivative ds/dτ.
fn min_jerk(tau: f64) -> (f64, f64) {
    let t = tau.clamp(0.0, 1.0);
    let (t2, t3) = (t * t, t * t * t);
    (
        t3 * (10.0 - 15.0 * t + 6.0 * t2),
        30.0 * t2 * (1.0 - 2.0 * t + t2),
    )
}

/// The joint trajectory that moves K along straight lines through `waypoints` (m, in {G}), on
/// `branch`; with `None`, on the first branch (plus, then minus) that flies the whole move inside
/// Ω_s (the error then says why neither does).
pub fn straight_lines(
    p: &CranePoints,
    envelope: &SafeEnvelope,
    waypoints: &[TaskWaypoint],
    branch: Option<Branch>,
) -> Result<(Trajectory, Branch), TaskError> {
    moves(p, envelope, waypoints, &[], branch)
}

/// [`straight_lines`], except that the segments `k` with `joint[k]` (missing entries are false)
/// are joint-interpolated: from the pose the last segment ended at to the inverse kinematics of the
/// next waypoint, every joint on the same minimum-jerk law. Ω_s is a box, so a joint move between
/// two poses inside it stays inside it, through any pose on the way (a singular one included); it
/// may also change the branch (to the other one, when the current branch is outside Ω_s at its end
/// and `branch` does not fix it). A waist turn at a fixed arm pose moves K along a circle about the
/// waist axis. The branch returned is the one the move starts on.
pub fn moves(
    p: &CranePoints,
    envelope: &SafeEnvelope,
    waypoints: &[TaskWaypoint],
    joint: &[bool],
    branch: Option<Branch>,
) -> Result<(Trajectory, Branch), TaskError> {
    if waypoints.len() < 2 || waypoints.windows(2).any(|w| !(w[1].t > w[0].t)) {
        return Err(TaskError::TooFewPoints);
    }
    let duration_s = waypoints[waypoints.len() - 1].t - waypoints[0].t;
    if !(duration_s / TASK_DT <= MAX_TASK_SAMPLES as f64) {
        return Err(TaskError::TooLong { duration_s });
    }
    if let Some(b) = branch {
        return on_branch(p, envelope, waypoints, joint, b, true);
    }
    let plus = match on_branch(p, envelope, waypoints, joint, Branch::Plus, false) {
        Ok(done) => return Ok(done),
        Err(e) => e,
    };
    match on_branch(p, envelope, waypoints, joint, Branch::Minus, false) {
        Ok(done) => Ok(done),
        Err(minus) => Err(TaskError::NeitherBranch {
            plus: Box::new(plus),
            minus: Box::new(minus),
        }),
    }
}

/// [`moves`] starting on `start`; joint moves may change the branch unless it is `fixed`.
fn on_branch(
    p: &CranePoints,
    envelope: &SafeEnvelope,
    waypoints: &[TaskWaypoint],
    joint: &[bool],
    start: Branch,
    fixed: bool,
) -> Result<(Trajectory, Branch), TaskError> {
    let solve = |t: f64, x: Vec3| {
        inverse_kinematics(p, envelope, x).map_err(|source| TaskError::Unreachable {
            t,
            point: x.into(),
            source,
        })
    };
    let mut branch = start;
    let mut rows: Vec<Row> = Vec::new();
    let mut last_theta0: Option<f64> = None;
    for (k, w) in waypoints.windows(2).enumerate() {
        let (a, b) = (w[0], w[1]);
        let span = b.t - a.t;
        let n = ((span / TASK_DT).ceil() as usize).max(4);
        if joint.get(k).copied().unwrap_or(false) {
            let from = match rows.last() {
                Some(r) => r.theta,
                None => pick(&solve(a.t, a.p)?, branch, a.t, a.p)?,
            };
            let sols = solve(b.t, b.p)?;
            if !fixed && pick(&sols, branch, b.t, b.p).is_err() {
                branch = match branch {
                    Branch::Plus => Branch::Minus,
                    Branch::Minus => Branch::Plus,
                };
            }
            let mut to = pick(&sols, branch, b.t, b.p)?;
            // The waist turns the short way round.
            to[0] += ((from[0] - to[0]) / TAU).round() * TAU;
            for j in usize::from(k > 0)..=n {
                let tau = j as f64 / n as f64;
                let (s, ds) = min_jerk(tau);
                let theta: [f64; 3] = std::array::from_fn(|i| from[i] + s * (to[i] - from[i]));
                let rate: [f64; 3] = std::array::from_fn(|i| ds / span * (to[i] - from[i]));
                rows.push(Row {
                    t: a.t + tau * span,
                    theta,
                    theta_dot: Some(rate),
                });
            }
            last_theta0 = Some(to[0]);
            continue;
        }
        // Every segment's samples, its first one only on the first segment (shared knots).
        for j in usize::from(k > 0)..=n {
            let tau = j as f64 / n as f64;
            let (s, ds) = min_jerk(tau);
            let t = a.t + tau * span;
            let x = a.p + (b.p - a.p) * s;
            let v = (b.p - a.p) * (ds / span);
            let sols = solve(t, x)?;
            let theta = pick(&sols, branch, t, x)?;
            let sigma = manipulability(p, &theta);
            if sigma < MIN_MANIPULABILITY {
                return Err(TaskError::Singular {
                    t,
                    point: x.into(),
                    sigma,
                });
            }
            let mut theta = theta;
            // The waist angle continues through ±π instead of jumping by 2π.
            if let Some(prev) = last_theta0 {
                theta[0] += ((prev - theta[0]) / TAU).round() * TAU;
            }
            last_theta0 = Some(theta[0]);
            let rate = jacobian(p, &theta)
                .lu()
                .solve(&v)
                .expect("K's Jacobian is regular away from the singular poses");
            rows.push(Row {
                t,
                theta,
                theta_dot: Some([rate.x, rate.y, rate.z]),
            });
        }
    }
    Ok((Trajectory::from_rows(&rows)?, start))
}

/// The solution of `branch` among `sols`, if it is inside Ω_s; else why not.
fn pick(sols: &[IkSolution; 2], branch: Branch, t: f64, x: Vec3) -> Result<[f64; 3], TaskError> {
    let own = sols
        .iter()
        .find(|s| s.branch == branch)
        .expect("both branches");
    let other = sols
        .iter()
        .find(|s| s.branch != branch)
        .expect("both branches");
    match &own.outside {
        None => Ok(own.theta),
        Some(reason) if other.feasible() => Err(TaskError::BranchChange {
            t,
            point: x.into(),
            reason: reason.clone(),
        }),
        Some(reason) => Err(TaskError::Outside {
            t,
            point: x.into(),
            reason: reason.clone(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ik::end_effector;

    fn crane() -> CranePoints {
        crate::ik::test_crane()
    }

    fn envelope() -> SafeEnvelope {
        SafeEnvelope {
            theta_min: [-3.0, -0.7, -1.2],
            theta_max: [3.0, 0.7, -0.05],
        }
    }

    /// K follows the straight line between the waypoints (sampled between the knots too), starts
    /// and ends at rest, and θ̇_d is the derivative of θ_d.
    #[test]
    fn k_follows_the_line_and_the_rates_are_the_derivative() {
        let p = crane();
        let a = end_effector(&p, &[0.2, -0.3, -0.6]);
        let b = end_effector(&p, &[0.6, 0.2, -0.4]);
        let wps = [TaskWaypoint { t: 1.0, p: a }, TaskWaypoint { t: 6.0, p: b }];
        let (traj, _) = straight_lines(&p, &envelope(), &wps, None).unwrap();
        let dir = (b - a).normalize();
        let mut worst = 0.0f64;
        for k in 0..=997 {
            let t = 1.0 + 5.0 * k as f64 / 997.0;
            let x = end_effector(&p, &traj.sample(t).theta);
            let off = (x - a) - dir * (x - a).dot(&dir);
            worst = worst.max(off.norm());
            // θ̇_d against a central difference of θ_d.
            let h = 1e-5;
            let (up, dn) = (traj.sample(t + h).theta, traj.sample(t - h).theta);
            let rate = traj.sample(t).theta_dot;
            for j in 0..3 {
                let d = (up[j] - dn[j]) / (2.0 * h);
                assert!(
                    (d - rate[j]).abs() < 1e-6,
                    "t {t} joint {j}: {d} vs {}",
                    rate[j]
                );
            }
        }
        assert!(worst < 1e-6, "K leaves the line by {worst} m");
        let end = end_effector(&p, &traj.sample(6.0).theta);
        assert!((end - b).norm() < 1e-9);
        assert!(traj.sample(1.0).theta_dot.iter().all(|r| r.abs() < 1e-12));
    }

    /// A joint move reaches a point the start's branch cannot, changing the branch: it ends on the
    /// inverse kinematics of its target, stays inside Ω_s all the way (a box), and starts and ends
    /// at rest; with the branch fixed it is refused.
    #[test]
    fn a_joint_move_changes_branch_inside_omega_s() {
        let p = crane();
        let wide = SafeEnvelope {
            theta_min: [-3.0, -0.7, -1.2],
            theta_max: [3.0, 0.7, 1.2],
        };
        let a = end_effector(&p, &[0.0, 0.3, -0.5]);
        // The branch the move starts on unfixed: plus, if it is inside Ω_s at the start.
        let sols_a = inverse_kinematics(&p, &wide, a).unwrap();
        let branch_a = if sols_a
            .iter()
            .any(|s| s.branch == Branch::Plus && s.feasible())
        {
            Branch::Plus
        } else {
            Branch::Minus
        };
        let b = (0..50)
            .flat_map(|i| {
                (0..50).map(move |j| [0.4, -0.7 + 1.4 * i as f64 / 49.0, 1.2 * j as f64 / 49.0])
            })
            .map(|th| end_effector(&p, &th))
            .find(|b| {
                inverse_kinematics(&p, &wide, *b).is_ok_and(|s| {
                    let own = s.iter().find(|x| x.branch == branch_a).unwrap();
                    let other = s.iter().find(|x| x.branch != branch_a).unwrap();
                    !own.feasible() && other.feasible()
                })
            })
            .expect("a point only the other branch reaches");
        let wps = [
            TaskWaypoint { t: 0.0, p: a },
            TaskWaypoint { t: 5.0, p: b },
            TaskWaypoint { t: 6.0, p: b },
        ];
        let (traj, start) =
            moves(&p, &wide, &wps, &[true], Some(branch_a).filter(|_| false)).unwrap();
        assert_eq!(start, branch_a);
        for k in 0..=600 {
            let s = traj.sample(k as f64 * 0.01);
            // Inside Ω_s, to the closed form's rounding at its boundary (ik::BOUNDARY_RAD).
            assert!(
                wide.margin(&s.theta) >= -crate::ik::BOUNDARY_RAD,
                "{:?} leaves Ω_s",
                s.theta
            );
        }
        assert!((end_effector(&p, &traj.sample(5.0).theta) - b).norm() < 1e-9);
        assert!((end_effector(&p, &traj.sample(0.0).theta) - a).norm() < 1e-9);
        for t in [0.0, 5.0] {
            assert!(traj.sample(t).theta_dot.iter().all(|r| r.abs() < 1e-9));
        }
        let e = moves(&p, &wide, &wps, &[true], Some(branch_a)).unwrap_err();
        assert!(matches!(e, TaskError::BranchChange { .. }), "{e}");
    }

    /// A line that crosses to the other branch (through the elbow-straight pose) is refused, naming
    /// the time and the point; so is a line out of reach.
    #[test]
    fn branch_changes_singularities_and_unreachable_points_are_refused() {
        let p = crane();
        let wide = SafeEnvelope {
            theta_min: [-3.0, -0.7, -1.2],
            theta_max: [3.0, 0.7, 1.2],
        };
        // From a pose on one branch to a point that only the other branch reaches inside Ω_s:
        // the move, held on its branch, is refused.
        let a = end_effector(&p, &[0.0, 0.3, -0.5]);
        let start = inverse_kinematics(&p, &wide, a).unwrap();
        let branch = start.iter().find(|s| s.theta[2] < 0.0).unwrap().branch;
        let b = (0..50)
            .flat_map(|i| {
                (0..50).map(move |j| [0.0, -0.7 + 1.4 * i as f64 / 49.0, 1.2 * j as f64 / 49.0])
            })
            .map(|th| end_effector(&p, &th))
            .find(|b| {
                inverse_kinematics(&p, &wide, *b).is_ok_and(|s| {
                    let own = s.iter().find(|x| x.branch == branch).unwrap();
                    let other = s.iter().find(|x| x.branch != branch).unwrap();
                    !own.feasible() && other.feasible()
                })
            })
            .expect("a point only the other branch reaches");
        let wps = [TaskWaypoint { t: 0.0, p: a }, TaskWaypoint { t: 4.0, p: b }];
        let e = straight_lines(&p, &wide, &wps, Some(branch)).unwrap_err();
        assert!(
            matches!(
                e,
                TaskError::BranchChange { .. }
                    | TaskError::Singular { .. }
                    | TaskError::Unreachable { .. }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("at t = "), "{e}");
        let far = [
            TaskWaypoint { t: 0.0, p: a },
            TaskWaypoint {
                t: 4.0,
                p: Vec3::new(9.0, 0.0, -1.0),
            },
        ];
        let e = straight_lines(&p, &wide, &far, None).unwrap_err();
        assert!(
            matches!(&e, TaskError::NeitherBranch { plus, minus }
                if matches!(**plus, TaskError::Unreachable { .. })
                    && matches!(**minus, TaskError::Unreachable { .. })),
            "{e}"
        );
        let e = straight_lines(&p, &wide, &far, Some(Branch::Plus)).unwrap_err();
        assert!(matches!(e, TaskError::Unreachable { .. }), "{e}");
        assert!(matches!(
            straight_lines(&p, &wide, &wps[..1], None),
            Err(TaskError::TooFewPoints)
        ));
    }
}
