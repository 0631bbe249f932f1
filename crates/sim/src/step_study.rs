//! The step-error study of the twin: a fast 25 s sweep of shoulder and elbow (0° → −35° and
//! −10° → −40°, crossing θ1* at D and the elbow's H transition) from rest, under the paper's
//! controller at 400 Hz with zero-order hold, point pulleys, ideal motors, no friction and exact
//! sensors, the URDF's cable EA and damping. Flown at two physics rates, the joint angles at the
//! control ticks measure the step's truncation error (`examples/step_error.rs`, the physics-rate
//! tests).

use lsms_control::Controller;
use lsms_model::CraneModel;
use lsms_twin::{Stepper, Twin, TwinError, TwinOptions};
use std::time::Instant;

/// Length of the sweep (s).
pub const DURATION: f64 = 25.0;
/// Control rate of the sweep (Hz), zero-order hold.
pub const CONTROL_HZ: f64 = 400.0;
/// Shoulder and elbow at the start of the sweep (deg).
pub const FROM_DEG: [f64; 2] = [0.0, -10.0];
/// Shoulder and elbow at the end of the sweep (deg).
pub const TO_DEG: [f64; 2] = [-35.0, -40.0];

/// θ (rad) at every control tick of the sweep flown by `ctl` with the twin at `physics_hz` and
/// `stepper`, and the wall time per physics step (s). `physics_hz` is rounded to a whole number of
/// steps per control tick.
pub fn sweep(
    crane: &CraneModel,
    ctl: &Controller,
    physics_hz: f64,
    stepper: Stepper,
) -> Result<(Vec<[f64; 3]>, f64), TwinError> {
    let (from, to) = (FROM_DEG.map(f64::to_radians), TO_DEG.map(f64::to_radians));
    let mut twin = Twin::new(
        crane,
        TwinOptions {
            physics_hz,
            pulley_radius: Some(0.0),
            initial_theta: [0.0, from[0], from[1]],
            stepper,
            ..TwinOptions::default()
        },
    )?;
    let sub = ((physics_hz / CONTROL_HZ).round() as usize).max(1);
    let n = (DURATION * physics_hz).round() as usize;
    let rate = [
        0.0,
        (to[0] - from[0]) / DURATION,
        (to[1] - from[1]) / DURATION,
    ];
    let mut ticks = Vec::with_capacity(n / sub + 1);
    let mut omega_c = [0.0; 3];
    let start = Instant::now();
    for k in 0..n {
        if k % sub == 0 {
            let t = k as f64 / physics_hz;
            let th = [0.0, from[0] + rate[1] * t, from[1] + rate[2] * t];
            ticks.push(twin.state().theta);
            omega_c = ctl.command(&twin.state().theta_sensed, &th, &rate).omega_c;
        }
        twin.step(&omega_c)?;
    }
    Ok((ticks, start.elapsed().as_secs_f64() / n.max(1) as f64))
}

/// The largest |θ_j − θ_ref,j| (rad) over the ticks from `skip` on, and the index of its tick.
pub fn largest_difference(ticks: &[[f64; 3]], reference: &[[f64; 3]], skip: usize) -> (f64, usize) {
    ticks
        .iter()
        .zip(reference)
        .enumerate()
        .skip(skip)
        .flat_map(|(i, (a, b))| (0..3).map(move |j| ((a[j] - b[j]).abs(), i)))
        .fold((0.0f64, 0), |x, y| if y.0 > x.0 { y } else { x })
}
