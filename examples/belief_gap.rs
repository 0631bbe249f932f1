//! How far the controller's believed switches lie from the twin's contact changes, on the hardware
//! twin, for the four beliefs {point, sheave} × {nominal with the profile's ε, exact geometry}:
//! the part of the gap that the point-pulley model causes and the part that ε causes.
//!
//! ```text
//! cargo run --release --example belief_gap
//! ```

use lsms_control::{Cable, Gains};
use lsms_model::belief::{CableGeometry, HARDWARE_EPSILON};
use lsms_model::CraneModel;
use lsms_sim::reference::SuiteTest;
use lsms_sim::runner::switches;
use lsms_sim::spec::{Belief, ReferenceSpec, RunSpec};
use std::sync::Arc;

/// The largest |θ_believed − θ_contact| (deg) over the switches of `cable`, pairing each contact
/// change with the nearest believed change of the same kind.
fn gap(sw: &[lsms_sim::runner::Switch], cable: Cable) -> f64 {
    let j = if cable == Cable::A { 0 } else { 1 };
    sw.iter()
        .filter(|c| !c.believed && c.cable == cable)
        .filter_map(|c| {
            sw.iter()
                .filter(|b| b.believed && b.cable == cable && b.change == c.change)
                .min_by(|x, y| (x.t - c.t).abs().total_cmp(&(y.t - c.t).abs()))
                .map(|b| (b.theta_deg[j] - c.theta_deg[j]).abs())
        })
        .fold(0.0, f64::max)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let crane = Arc::new(CraneModel::from_file(lsms_model::default_urdf_path())?);
    println!("| belief | ε | max gap cable A (D) [deg] | max gap cable B (I, H) [deg] |");
    println!("|---|---|---|---|");
    for geometry in [CableGeometry::Point, CableGeometry::Sheave] {
        for eps in [HARDWARE_EPSILON, 0.0] {
            let belief = Belief::new(&crane, eps, geometry, Gains::PAPER)?;
            let (mut ga, mut gb) = (0.0f64, 0.0f64);
            for test in [SuiteTest::Shoulder, SuiteTest::Elbow, SuiteTest::All] {
                let reference = ReferenceSpec::Test {
                    test,
                    time_scale: 1.0,
                };
                let spec = RunSpec::builder(Arc::clone(&crane), reference)
                    .belief(belief.clone())
                    .build()?;
                let mut ctl = *belief.controller();
                let run = spec.fly(&mut ctl, &mut ())?.run;
                if let Some(e) = run.error {
                    return Err(e.into());
                }
                let sw = switches(&run.ticks);
                ga = ga.max(gap(&sw, Cable::A));
                gb = gb.max(gap(&sw, Cable::B));
            }
            println!("| {} | {eps} | {ga:.3} | {gb:.3} |", geometry.key());
        }
    }
    Ok(())
}
