//! The closed loop of crates/twin/src/runner.rs with the paper's suite trajectories.
use lsms_control::{Controller, Gains};
use lsms_model::CraneModel;
use lsms_sim::reference::SuiteTest;
use lsms_sim::runner::{error_stats, fly, switches, AnalyticPlant, LoopOptions};

fn crane() -> CraneModel {
    CraneModel::from_file(lsms_model::default_urdf_path()).unwrap()
}

#[test]
fn suite_trajectories_respect_omega_s_and_visit_their_configurations() {
    let c = crane();
    let m = c.analytic();
    for test in SuiteTest::ALL {
        let traj = test
            .trajectory(1.0, &c.envelope, &c.limits)
            .expect("suite trajectory is feasible");
        let mut seen = std::collections::HashSet::new();
        let mut n_a = 0;
        let mut n_b = 0;
        let mut last = None;
        let mut t = traj.start_time();
        while t <= traj.end_time() {
            let d = traj.sample(t).theta;
            let cfg = m.configs(d[1], d[2]);
            if let Some((a, b)) = last {
                n_a += (a != cfg.0) as usize;
                n_b += (b != cfg.1) as usize;
            }
            last = Some(cfg);
            seen.insert(cfg);
            t += 0.01;
        }
        match test {
            SuiteTest::Waist => assert_eq!((n_a, n_b), (0, 0)),
            SuiteTest::Shoulder => assert_eq!((n_a, n_b), (2, 0)),
            SuiteTest::Elbow => assert_eq!((n_a, n_b), (0, 6)),
            SuiteTest::All => assert_eq!(seen.len(), 6, "{seen:?}"),
        }
    }
}

#[test]
fn analytic_plant_tracks_the_suite_with_zero_order_hold() {
    let c = crane();
    let m = c.analytic();
    let mut ctl = Controller::new(m, Gains::PAPER);
    for test in SuiteTest::ALL {
        let traj = test.trajectory(0.2, &c.envelope, &c.limits).unwrap();
        let mut plant =
            AnalyticPlant::new(m, c.geometry.points, traj.sample(0.0).theta, 1.0 / 2000.0);
        let run = fly(
            &mut plant,
            &mut ctl,
            &traj,
            &LoopOptions::default(),
            &mut (),
        );
        assert!(run.error.is_none());
        let s = error_stats(&run.ticks, 0.0);
        eprintln!(
            "{}: max {:?} deg, switches {}",
            test.key(),
            s.max_deg,
            switches(&run.ticks).len()
        );
        // Zero-order hold over T = 2.5 ms lags a trajectory accelerating at θ̈_d by about T θ̈_d / (2κ);
        // the elbow also sees the shoulder's lag through the coupling of Eq. (20), at most
        // d_BC |sin ν_B| / (d_FG sin ν_F) times the shoulder's rate change.
        let peaks = traj.peaks();
        let k = Gains::PAPER.as_array();
        let nu = lsms_control::bounds::nu_ranges(&m, &c.envelope, 181);
        let coupling = m.s.d_bc * nu.sin_nu_b[1] / (m.s.d_fg * nu.sin_nu_f[0]);
        let drive = [
            peaks.accel[0],
            peaks.accel[1],
            peaks.accel[2] + coupling * (peaks.accel[1] + k[1] * peaks.rate[1]),
        ];
        for j in 0..3 {
            let bound = (1.25 * drive[j] / 400.0 / (2.0 * k[j]) + 1e-9).to_degrees();
            assert!(
                s.max_deg[j] <= bound,
                "{} joint {j}: {} > {bound}",
                test.key(),
                s.max_deg[j]
            );
        }
    }
}
