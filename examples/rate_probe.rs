//! Which part of the hardware profile sets the twin's step error: one suite test (default the
//! all-joints test; `waist`, `shoulder`, `elbow`, `all` as the first argument) under the paper's
//! controller on the hardware profile and on it with one feature removed (bearing friction,
//! sensor noise and quantization, motor speed error, motor lag), each at 400 and 800 Hz, against
//! the same run at 16 kHz: the largest difference of each joint's max |e| (deg).
//!
//! ```text
//! cargo run --release --example rate_probe [TEST]
//! ```

use lsms_control::Gains;
use lsms_model::belief::{nominal_controller, CableGeometry, HARDWARE_EPSILON};
use lsms_model::CraneModel;
use lsms_sim::profile::{twin_options, ProfileKind};
use lsms_sim::reference::SuiteTest;
use lsms_sim::runner::{error_stats, fly, LoopOptions, TwinPlant};
use lsms_twin::{MotorModel, SensorModel, SpeedError, TwinOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let crane = CraneModel::from_file(lsms_model::default_urdf_path())?;
    let test = match std::env::args().nth(1) {
        Some(key) => SuiteTest::from_key(&key).ok_or(format!("unknown test '{key}'"))?,
        None => SuiteTest::All,
    };
    let traj = test.trajectory(1.0, &crane.envelope, &crane.limits)?;
    let hardware = twin_options(ProfileKind::Hardware, traj.sample(0.0).theta);
    let lag_only = MotorModel::FirstOrder {
        tau: 0.015,
        speed_error: SpeedError::NONE,
    };
    let variants = [
        ("hardware", hardware),
        (
            "no bearing friction",
            TwinOptions {
                waist_friction: None,
                ..hardware
            },
        ),
        (
            "exact sensors",
            TwinOptions {
                sensors: SensorModel::EXACT,
                ..hardware
            },
        ),
        (
            "no speed error",
            TwinOptions {
                motors: lag_only,
                ..hardware
            },
        ),
        (
            "ideal motors",
            TwinOptions {
                motors: MotorModel::Ideal,
                ..hardware
            },
        ),
    ];
    println!("| profile | 400 Hz: e0, e1, e2 | 800 Hz: e0, e1, e2 |");
    println!("|---|---|---|");
    for (name, opts) in variants {
        let max_deg = |hz: f64| -> Result<[f64; 3], Box<dyn std::error::Error>> {
            let mut ctl =
                nominal_controller(&crane, HARDWARE_EPSILON, CableGeometry::Point, Gains::PAPER)?;
            let mut plant = TwinPlant::new(
                &crane,
                TwinOptions {
                    physics_hz: hz,
                    ..opts
                },
            )?;
            let run = fly(
                &mut plant,
                &mut ctl,
                &traj,
                &LoopOptions::default(),
                &mut (),
            );
            if let Some(e) = run.error {
                return Err(e.into());
            }
            Ok(error_stats(&run.ticks, 0.0).max_deg)
        };
        let reference = max_deg(16000.0)?;
        let diff = |a: [f64; 3]| {
            (0..3)
                .map(|j| format!("{:.2e}", (a[j] - reference[j]).abs()))
                .collect::<Vec<_>>()
                .join(", ")
        };
        println!(
            "| {name} | {} | {} |",
            diff(max_deg(400.0)?),
            diff(max_deg(800.0)?)
        );
    }
    Ok(())
}
