//! A payload picked from a pad and lifted by the closed loop (`lsms_twin::twin::hook`): the
//! crane takes the load through the sling as K rises, not as a step; lifted and held, the sling
//! carries m g and the cables the same tensions as with the payload fixed at K; set down again,
//! the sling goes slack and the hook opens with no load on it.
use lsms_control::geometry::forward_kinematics;
use lsms_control::task::{straight_lines, TaskWaypoint};
use lsms_control::Vec3;
use lsms_model::CraneModel;
use lsms_sim::faults::{Fault, ScheduledFault};
use lsms_sim::runner::{Observer, Plant, Tick};
use lsms_sim::spec::{ReferenceSpec, RunSpec, Scenario};
use lsms_twin::twin::hook::{Pad, Terrain, SLING_LENGTH_M};
use std::sync::Arc;

const G: f64 = 1.62;
const KG: f64 = 20.0;
const POSE: [f64; 3] = [0.0, 0.1, -0.3];

/// Per tick: time, cable tensions, sling tension and pad force (NaN when the hook is empty); and
/// the crane's payload estimate from its readings, with the time of the lift-off.
struct Log(
    Vec<(f64, [f64; 2], f64, f64)>,
    lsms_control::payload::PayloadEstimator,
    Vec<(f64, f64)>,
    Option<f64>,
);

impl Observer for Log {
    fn tick(&mut self, tick: &Tick, plant: &dyn Plant) {
        let h = plant.hooked();
        let (s, p) = h.map_or((f64::NAN, f64::NAN), |h| (h.sling_tension, h.pad_force));
        self.0.push((tick.t, tick.tension, s, p));
        if let Some(m) = self.1.update(&plant.observe_tick().readings) {
            self.2.push((tick.t, m));
        }
        if self.3.is_none() && h.is_some_and(|h| h.lifted) {
            self.3 = Some(tick.t);
        }
    }
}

/// K at `POSE`, and the waypoints that hold it, lift it by `lift` m (z up is −z), hold, and set it
/// down again 5 mm lower.
fn mission(crane: &CraneModel, lift: f64) -> (Vec3, Vec<TaskWaypoint>) {
    let k0 = forward_kinematics(&crane.geometry.points, &POSE).k;
    let up = k0 - Vec3::new(0.0, 0.0, lift);
    // Set down 5 mm lower than the pick, so that the pad takes the whole weight (K tracks to a
    // few mm).
    let down = k0 + Vec3::new(0.0, 0.0, 0.005);
    let w = |t: f64, p: Vec3| TaskWaypoint { t, p };
    (
        k0,
        vec![
            w(0.0, k0),
            w(2.0, k0),
            w(6.0, up),
            w(12.0, up),
            w(16.0, down),
            w(19.0, down),
        ],
    )
}

fn fly(crane: &Arc<CraneModel>, payload_kg: f64, hooked: bool) -> Log {
    let (k0, waypoints) = mission(crane, 0.10);
    let (trajectory, _) =
        straight_lines(&crane.geometry.points, &crane.envelope, &waypoints, None).unwrap();
    // The pad's surface 1 mm below the sling's reach: the hook closes on a slack sling.
    let pad = Pad {
        centre: [k0.x, k0.y],
        half_side: 0.2,
        surface_z: k0.z + SLING_LENGTH_M - 0.001,
    };
    let scenario = Scenario::new(payload_kg, G, None)
        .unwrap()
        .with_terrain(Terrain::new(&[pad]).unwrap());
    let faults = if hooked {
        vec![
            ScheduledFault {
                fault: Fault::Pick {
                    kg: KG,
                    spill_kg_s: 0.0,
                },
                t: 1.0,
            },
            ScheduledFault {
                fault: Fault::Release,
                t: 18.5,
            },
        ]
    } else {
        Vec::new()
    };
    let spec = RunSpec::builder(
        Arc::clone(crane),
        ReferenceSpec::Trajectory {
            name: "lift".into(),
            trajectory: Arc::new(trajectory),
        },
    )
    .scenario(scenario)
    .faults(faults)
    .build()
    .unwrap();
    let mut log = Log(
        Vec::new(),
        crane.payload_estimator(G, 0.5).unwrap(),
        Vec::new(),
        None,
    );
    let mut law = *spec.belief().controller();
    let flight = spec.fly(&mut law, &mut log).unwrap();
    assert!(flight.run.error.is_none(), "{:?}", flight.run.error);
    log
}

fn mean_between(log: &Log, t0: f64, t1: f64, f: impl Fn(&(f64, [f64; 2], f64, f64)) -> f64) -> f64 {
    let v: Vec<f64> = log
        .0
        .iter()
        .filter(|r| r.0 >= t0 && r.0 <= t1)
        .map(f)
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn the_cables_take_the_load_as_k_rises_and_give_it_back_at_the_set_down() {
    let crane = Arc::new(CraneModel::builtin());
    let hooked = fly(&crane, 0.0, true);
    let bare = fly(&crane, 0.0, false);
    let fixed = fly(&crane, KG, false);
    let weight = KG * G;
    // Before the lift the pad carries the payload: the cables pull as for the bare arm.
    for c in 0..2 {
        let (h, b) = (
            mean_between(&hooked, 1.2, 2.0, |r| r.1[c]),
            mean_between(&bare, 1.2, 2.0, |r| r.1[c]),
        );
        assert!(
            (h - b).abs() <= 0.01 * b,
            "cable {c}: {h} N hooked, {b} N bare"
        );
    }
    // The load is taken over the lift, not in a step: no tick raises the sling by more than a
    // tenth of the weight, and it takes ≥ 20 ticks (50 ms) from the first pull to the full weight.
    let rows: Vec<_> = hooked
        .0
        .iter()
        .filter(|r| r.0 >= 1.0 && r.0 <= 7.0)
        .collect();
    let jump = rows
        .windows(2)
        .map(|w| w[1].2 - w[0].2)
        .fold(0.0f64, f64::max);
    assert!(
        jump <= 0.1 * weight,
        "the sling rose by {jump} N in one tick"
    );
    let first = rows.iter().find(|r| r.2 > 0.0).unwrap().0;
    let full = rows.iter().find(|r| r.2 >= 0.99 * weight).unwrap().0;
    assert!(
        full - first >= 0.05,
        "full load {:.3} s after the first pull",
        full - first
    );
    // Lifted and held: the sling carries m g and the pad nothing; the cables pull as with the
    // payload fixed at K (to 1 %).
    let sling = mean_between(&hooked, 9.0, 12.0, |r| r.2);
    assert!(
        (sling - weight).abs() <= 0.01 * weight,
        "sling {sling} N, weight {weight} N"
    );
    assert_eq!(mean_between(&hooked, 9.0, 12.0, |r| r.3), 0.0);
    for c in 0..2 {
        let (h, f) = (
            mean_between(&hooked, 9.0, 12.0, |r| r.1[c]),
            mean_between(&fixed, 9.0, 12.0, |r| r.1[c]),
        );
        assert!(
            (h - f).abs() <= 0.01 * f,
            "cable {c}: {h} N hooked, {f} N fixed"
        );
    }
    // Set down: the pad takes the payload back and the sling goes slack before the release.
    let slack = mean_between(&hooked, 17.5, 18.4, |r| r.2);
    assert!(slack <= 0.01 * weight, "sling {slack} N at the set-down");
    assert!(mean_between(&hooked, 17.5, 18.4, |r| r.3) >= 0.99 * weight);
    // After the release the hook is empty and the cables are the bare arm's again.
    assert!(hooked.0.last().unwrap().2.is_nan());
    for c in 0..2 {
        let (h, b) = (
            mean_between(&hooked, 18.7, 19.0, |r| r.1[c]),
            mean_between(&bare, 18.7, 19.0, |r| r.1[c]),
        );
        assert!(
            (h - b).abs() <= 0.01 * b,
            "cable {c}: {h} N hooked, {b} N bare"
        );
    }
    // What the crane can tell of its load: held after the lift (which ends at 6 s), from 2 s on,
    // its estimate from the tension readings and encoders is within 2 % of the mass.
    let lift_off = hooked.3.expect("lifted");
    let worst = hooked
        .2
        .iter()
        .filter(|(t, _)| *t >= 8.0 && *t <= 12.0)
        .map(|(_, m)| (m - KG).abs() / KG)
        .fold(0.0f64, f64::max);
    assert!(
        worst <= 0.02,
        "the estimate strays {:.2} % from {KG} kg",
        100.0 * worst
    );
    eprintln!(
        "first pull at {first:.3} s, full load at {full:.3} s, lift-off at {lift_off:.3} s; held: \
         sling {sling:.3} N of {weight:.3} N; estimate within {:.2} % from 2 s after the lift",
        100.0 * worst
    );
}
