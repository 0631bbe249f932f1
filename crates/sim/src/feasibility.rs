//! Feasibility of a trajectory in actuator space: the motor speeds and accelerations the desired
//! motion needs through the cable geometry, against the URDF's motor limits. The envelope check
//! (Ω_s, joint rates and accelerations) cannot see them: a crane scaled up in length with the same
//! motors keeps its transitions and joint limits but needs faster motors for the same joint rates.

use lsms_control::trajectory::Trajectory;
use lsms_control::Controller;
use lsms_model::CraneModel;

/// Sampling step (s) of the check.
const CHECK_DT: f64 = 0.01;

/// A trajectory the motors cannot fly: which motor, when, and the figures.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error(
    "at t = {t:.2} s motor {motor} would need {required:.1} {unit}, beyond its limit of {limit:.1} {unit} (URDF <lsms>)"
)]
pub struct MotorLimitError {
    /// Time (s).
    pub t: f64,
    /// The motor: `0` (waist), `A` or `B`.
    pub motor: &'static str,
    /// The speed or acceleration the trajectory needs (rad/s or rad/s²).
    pub required: f64,
    /// The URDF's limit.
    pub limit: f64,
    /// `rad/s` for speed, `rad/s²` for acceleration.
    pub unit: &'static str,
}

/// Check, before a run, that `traj` stays within the motor speed and acceleration limits of
/// `crane` through the cable geometry `ctl` believes in: along the desired path the paper's law at
/// zero error commands exactly the speeds the motion needs, ω = −(∂ℓ/∂θ · θ̇_d)/(i r) per cable
/// (Eq. 13, 24, 27) and ω_0 = θ̇_d0/i_0 (Eq. 18); accelerations by differences over 10 ms.
pub fn check_motor_limits(
    crane: &CraneModel,
    ctl: &Controller,
    traj: &Trajectory,
) -> Result<(), MotorLimitError> {
    let names = ["0", "A", "B"];
    let speed = crane.motor_max_speeds();
    let accel = crane.motor_max_accels();
    let (t0, t1) = (traj.start_time(), traj.end_time());
    let n = ((t1 - t0) / CHECK_DT).ceil().max(1.0) as usize;
    let mut prev: Option<[f64; 3]> = None;
    for k in 0..=n {
        let t = (t0 + k as f64 * CHECK_DT).min(t1);
        let d = traj.sample(t);
        let w = ctl.command(&d.theta, &d.theta, &d.theta_dot).omega_c;
        for m in 0..3 {
            if !(w[m].abs() <= speed[m]) {
                return Err(MotorLimitError {
                    t,
                    motor: names[m],
                    required: w[m].abs(),
                    limit: speed[m],
                    unit: "rad/s",
                });
            }
            if let Some(p) = prev {
                let a = (w[m] - p[m]).abs() / CHECK_DT;
                if !(a <= accel[m]) {
                    return Err(MotorLimitError {
                        t,
                        motor: names[m],
                        required: a,
                        limit: accel[m],
                        unit: "rad/s²",
                    });
                }
            }
        }
        prev = Some(w);
    }
    Ok(())
}
