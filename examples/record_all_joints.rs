//! Record the paper's all-joints test (Fig. 8) on the analytic plant to an .rrd file and a PNG figure.
//!
//! `cargo run --release --example record_all_joints -- [OUT.rrd] [TIME_SCALE]`
//! (defaults: `target/all_joints.rrd`, 1.0); then `rerun target/all_joints.rrd`.
use lsms_control::{Controller, Gains};
use lsms_model::files::{Output, Outputs};
use lsms_model::CraneModel;
use lsms_record::figures::suite_figure;
use lsms_record::{RecordOptions, Session};
use lsms_sim::reference::SuiteTest;
use lsms_sim::runner::{fly, AnalyticPlant, LoopOptions};
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(
        args.next()
            .unwrap_or_else(|| "target/all_joints.rrd".into()),
    );
    let scale: f64 = args.next().map_or(Ok(1.0), |s| s.parse())?;
    let model = CraneModel::from_file(lsms_model::default_urdf_path())?;
    let analytic = model.analytic();
    let mut controller = Controller::new(analytic, Gains::PAPER);
    let traj = SuiteTest::All.trajectory(scale, &model.envelope, &model.limits)?;
    let mut plant = AnalyticPlant::new(
        analytic,
        model.geometry.points,
        traj.sample(traj.start_time()).theta,
        1.0 / 2000.0,
    );
    // Both outputs are checked before the run and put in place together at its end.
    let dir = out.parent().filter(|d| !d.as_os_str().is_empty());
    let figures = Output::dir(dir.unwrap_or(std::path::Path::new(".")))?;
    let opts = RecordOptions {
        rrd: Some(out.clone()),
        ..RecordOptions::default()
    };
    let session = Session::open(&opts)?.expect("--rrd opens a session");
    let mut recorder = session.recorder("all", &model)?;
    let run = fly(
        &mut plant,
        &mut controller,
        &traj,
        &LoopOptions::default(),
        &mut recorder,
    );
    let summary = recorder.finish(Some(&run))?;
    let mut outputs = Outputs::new();
    session.close_into(&mut outputs)?;
    let (name, png) = suite_figure(SuiteTest::All, &run.ticks)?;
    outputs.write_in(&figures, &name, &png)?;
    outputs.commit()?;
    let png = figures.path().join(name);
    println!(
        "{}: {} control ticks, {} 3D frames, {} events; figure {}",
        out.display(),
        summary.ticks,
        summary.scene_frames,
        summary.events,
        png.display()
    );
    if let Some(e) = run.error {
        return Err(e.into());
    }
    Ok(())
}
