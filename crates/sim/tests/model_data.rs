//! The model/data split of the twin: one immutable `TwinModel`, many cheap `TwinData`; a snapshot
//! restored mid-run continues bit-identically; data from one shared model run on several threads.

use lsms_model::{default_urdf_path, CraneModel};
use lsms_sim::profile::{twin_options, ProfileKind};
use lsms_twin::twin::{step, TwinData, TwinModel, TwinState};
use lsms_twin::Twin;
use std::sync::Arc;

fn crane() -> CraneModel {
    CraneModel::from_file(default_urdf_path()).expect("assets/lsms.urdf loads")
}

/// The hardware profile (motor lag and speed error, friction, sensor noise: every source of state)
/// at a pose off the design pose.
fn model() -> TwinModel {
    let opts = twin_options(ProfileKind::Hardware, [0.2, -0.3, 0.4]);
    TwinModel::new(&crane(), opts).unwrap()
}

/// Motor commands that change with time, so that motors, spools and contacts all move.
fn command(k: usize) -> [f64; 3] {
    let t = k as f64 * 1e-3;
    [
        2.0 * t.sin(),
        40.0 * (0.7 * t).cos(),
        -30.0 * (1.3 * t).sin(),
    ]
}

fn run(m: &TwinModel, d: &mut TwinData, from: usize, n: usize) -> Vec<TwinState> {
    (from..from + n)
        .map(|k| {
            step(m, d, &command(k)).unwrap();
            *d.state()
        })
        .collect()
}

#[test]
fn a_snapshot_restored_mid_run_continues_bit_identically() {
    let m = model();
    let mut d = m.make_data();
    run(&m, &mut d, 0, 1500);
    let snapshot = d.clone();
    let first = run(&m, &mut d, 1500, 1500);
    let mut restored = snapshot.clone();
    let second = run(&m, &mut restored, 1500, 1500);
    assert_eq!(first.len(), second.len());
    for (k, (a, b)) in first.iter().zip(&second).enumerate() {
        assert_eq!(a, b, "step {k} after the restore differs");
    }
    // The run really moved: the joints and rest lengths changed, the motors turned.
    let (s0, s1) = (snapshot.state(), d.state());
    let moved = (0..3)
        .map(|j| (s1.theta[j] - s0.theta[j]).abs())
        .fold(0.0, f64::max);
    assert!(moved > 1e-4, "joints moved {moved} rad");
    assert!((s1.rest_length[0] - s0.rest_length[0]).abs() > 1e-5);
    assert!(s1.omega != s0.omega && s1.theta_sensed != s0.theta_sensed);
}

#[test]
fn fresh_data_of_a_model_equals_a_newly_built_twin() {
    let c = crane();
    let opts = twin_options(ProfileKind::Hardware, [0.0, 0.1, -0.2]);
    let model = Arc::new(TwinModel::new(&c, opts).unwrap());
    let mut shared = Twin::from_model(model.clone());
    let mut built = Twin::new(&c, opts).unwrap();
    // A data used for a while does not disturb the next fresh one.
    let mut used = model.make_data();
    run(&model, &mut used, 0, 300);
    let mut fresh = Twin::from_model(model);
    for k in 0..800 {
        let w = command(k);
        shared.step(&w).unwrap();
        built.step(&w).unwrap();
        fresh.step(&w).unwrap();
        assert_eq!(shared.state(), built.state(), "step {k}");
        assert_eq!(fresh.state(), built.state(), "step {k}");
    }
}

#[test]
fn data_of_one_shared_model_run_on_several_threads() {
    let model = Arc::new(model());
    let reference = {
        let mut d = model.make_data();
        run(&model, &mut d, 0, 600)
    };
    let handles: Vec<_> = (0..2)
        .map(|_| {
            let m = Arc::clone(&model);
            std::thread::spawn(move || {
                let mut d = m.make_data();
                run(&m, &mut d, 0, 600)
            })
        })
        .collect();
    for h in handles {
        assert_eq!(h.join().unwrap(), reference);
    }
}
