//! The twin's step error and cost against its physics rate on the sweep of
//! [`lsms_sim::step_study`] (shoulder and elbow from rest across θ1* under the paper's controller,
//! point pulleys, ideal motors): each rate's largest joint-angle difference from the same run at
//! 32 kHz, at the control ticks (over the run and after its first second), and its wall time per
//! step, for the direct multibody step and for Rapier's whole pipeline.
//!
//! ```text
//! cargo run --release --example step_error [direct|rapier]
//! ```

use lsms_control::{Controller, Gains};
use lsms_model::CraneModel;
use lsms_sim::step_study::{largest_difference, sweep, CONTROL_HZ};
use lsms_twin::Stepper;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let crane = CraneModel::from_file(lsms_model::default_urdf_path())?;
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
            // The largest difference and the time of its tick; then past the start, where the
            // sweep's step in θ̇_d from rest rings the cables.
            let (err, at) = largest_difference(&ticks, &reference, 0);
            let at = at as f64 / CONTROL_HZ;
            let (settled, _) = largest_difference(&ticks, &reference, CONTROL_HZ as usize);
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
