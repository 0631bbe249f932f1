//! The twin's step error and cost against its physics rate: a 25 s sweep of shoulder and elbow
//! (0.6 → −0.6 rad each, crossing θ1*) under the paper's controller at 400 Hz with zero-order hold,
//! point pulleys, ideal motors, no friction, the URDF's cable EA and damping; each rate's largest
//! joint-angle difference from the same run at 32 kHz, at the control ticks (over the run and after
//! its first second), and its wall time per step, for the direct multibody step and for Rapier's whole pipeline.
//!
//! ```text
//! cargo run --release --example step_error [direct|rapier]
//! ```

use lsms_control::{Controller, Gains};
use lsms_twin::{CraneModel, Stepper, Twin, TwinOptions};
use std::time::Instant;

const DURATION: f64 = 25.0;
const CONTROL_HZ: f64 = 400.0;
/// Shoulder and elbow at the start and the end of the sweep (deg): across θ1* (D, −22.1°) and the
/// elbow's H transition (−31.3°).
const FROM: [f64; 2] = [0.0, -10.0];
const TO: [f64; 2] = [-35.0, -40.0];

/// θ at every control tick of the sweep at `hz`, and the wall time per physics step (s).
fn sweep(
    crane: &CraneModel,
    ctl: &Controller,
    hz: f64,
    stepper: Stepper,
) -> Result<(Vec<[f64; 3]>, f64), Box<dyn std::error::Error>> {
    let (from, to) = (FROM.map(f64::to_radians), TO.map(f64::to_radians));
    let mut twin = Twin::new(
        crane,
        TwinOptions {
            physics_hz: hz,
            pulley_radius: Some(0.0),
            initial_theta: [0.0, from[0], from[1]],
            stepper,
            ..TwinOptions::default()
        },
    )?;
    let sub = (hz / CONTROL_HZ).round() as usize;
    let n = (DURATION * hz).round() as usize;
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
            let t = k as f64 / hz;
            let th = [0.0, from[0] + rate[1] * t, from[1] + rate[2] * t];
            ticks.push(twin.state().theta);
            omega_c = ctl.command(&twin.state().theta_sensed, &th, &rate).omega_c;
        }
        twin.step(&omega_c)?;
    }
    Ok((ticks, start.elapsed().as_secs_f64() / n as f64))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let crane = CraneModel::from_file(lsms_twin::default_urdf_path())?;
    let ctl = Controller::new(crane.analytic(), Gains::PAPER);
    let steppers = match std::env::args().nth(1).as_deref() {
        None => vec![Stepper::Direct, Stepper::RapierPipeline],
        Some("direct") => vec![Stepper::Direct],
        Some("rapier") => vec![Stepper::RapierPipeline],
        Some(other) => return Err(format!("unknown stepper '{other}' (direct or rapier)").into()),
    };
    for stepper in steppers {
        let (reference, _) = sweep(&crane, &ctl, 32000.0, stepper)?;
        println!("\n{stepper:?}: error against the same run at 32 kHz");
        println!(
            "| physics rate | max |θ − θ_32kHz| (deg) | at t (s) | the same after t = 1 s (deg) | µs per step |"
        );
        println!("|---|---|---|---|---|");
        for hz in [400.0, 800.0, 1600.0, 3200.0, 6400.0] {
            let (ticks, per_step) = sweep(&crane, &ctl, hz, stepper)?;
            // The largest difference and the time of the tick where it occurs.
            let (err, at) = ticks
                .iter()
                .zip(&reference)
                .enumerate()
                .flat_map(|(i, (a, b))| {
                    (0..3).map(move |j| ((a[j] - b[j]).abs(), i as f64 / CONTROL_HZ))
                })
                .fold((0.0f64, 0.0), |x, y| if y.0 > x.0 { y } else { x });
            // Past the start, where the sweep's step in θ̇_d from rest rings the cables.
            let settled = ticks
                .iter()
                .zip(&reference)
                .skip(CONTROL_HZ as usize)
                .flat_map(|(a, b)| (0..3).map(move |j| (a[j] - b[j]).abs()))
                .fold(0.0f64, f64::max);
            println!(
                "| {hz} Hz | {:.3e} | {at:.3} | {:.3e} | {:.2} |",
                err.to_degrees(),
                settled.to_degrees(),
                per_step * 1e6
            );
        }
    }
    Ok(())
}
