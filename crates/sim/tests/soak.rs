//! Soak (issue 11, §5): random feasible trajectories (random waypoints inside Ω_s, timed within the
//! joint rate and acceleration limits, refused draws redrawn when the envelope check or the motor
//! check of `feasibility` rejects them, or either cable's static tension along it falls below
//! [`TENSION_MARGIN_N`]), a random payload of 0–35 kg, the hardware-profile twin
//! flown by the paper's law with the fault supervisor watching. Every run must end without an error
//! (no panic, no non-finite state), the supervisor must stay silent and Theorems 1–2's conditions
//! must hold. A run whose errors leave its Theorem 1–2 bounds is a finding, printed with its seed
//! and index so it can be flown again; the bounds are taken with the motor speed error δ = ω − ω_c
//! the run actually had (the motors' 15 ms lag adds to the profile's δ̄ of Assumption 5), and a run
//! beyond [`WORST_RATIO`] times its bound fails the test.

use lsms_control::bounds::{theorem1, theorem2_for, Theorem2Inputs};
use lsms_control::statics::{static_tensions, LinkMass};
use lsms_control::trajectory::{Blend, Trajectory, Waypoint};
use lsms_control::{Controller, Gains};
use lsms_model::belief::{nominal_model, HARDWARE_EPSILON};
use lsms_model::CraneModel;
use lsms_sim::faults::FaultSchedule;
use lsms_sim::feasibility::check_motor_limits;
use lsms_sim::profile::{theorem_bounds, twin_options, ProfileKind, THEOREM_MU};
use lsms_sim::runner::{fly_guarded, LoopOptions, TwinPlant};
use lsms_sim::spec::PLANT_HZ;
use lsms_sim::supervisor::{Supervisor, SupervisorConfig};
use lsms_twin::rng::Rng;
use lsms_twin::TwinOptions;

/// Runs of the soak (the issue asks for 200).
const SOAK_RUNS: usize = 200;
/// Seed of the draws.
const SEED: u64 = 0x50a6_2026_1217;
/// Moves (waypoints after the start) per trajectory.
const MOVES: usize = 2;
/// A run whose max error exceeds its Theorem 1–2 bound by more than this factor fails the soak (the
/// 200-run soak's worst is 1.14, and was 1.29 with the earlier generator's draws: the twin's
/// sheaves, elastic cables and sensor noise are outside the theorems' Assumptions 4–5, which know
/// only ε on the point geometry and δ̄).
const WORST_RATIO: f64 = 1.5;
/// Margin (rad) kept from the edges of Ω_s when drawing waypoints.
const EDGE: f64 = 0.01;

/// Smallest static tension (N) of either cable a drawn trajectory may ask for: five times the
/// supervisor's lost-tension threshold. A cable can only pull; at a pose where gravity leaves a cable
/// only a few newtons (cable B with the arm and forearm hanging and a light payload), the start-up
/// transient alone takes it below the threshold, and such a trajectory is not one the crane can fly.
const TENSION_MARGIN_N: f64 = 5.0 * lsms_sim::supervisor::TENSION_LOST_N;

/// The smallest static tension (N) of cables A and B along `traj` (sampled every 0.1 s and at its
/// end) with `payload_kg` at K in gravity `g`: the point-pulley moment balance of
/// `lsms_control::statics`.
fn min_static_tension(c: &CraneModel, traj: &Trajectory, payload_kg: f64, g: f64) -> f64 {
    let model = c.analytic();
    let mass = |b: usize| LinkMass {
        mass: c.links[b].mass,
        com: c.links[b].com,
    };
    let (arm, forearm) = (mass(1), mass(2));
    let (t0, t1) = (traj.start_time(), traj.end_time());
    let n = ((t1 - t0) / 0.1).ceil() as usize;
    (0..=n)
        .map(|i| {
            let th = traj.sample((t0 + 0.1 * i as f64).min(t1)).theta;
            let s = static_tensions(
                &c.geometry.points,
                &model,
                &arm,
                &forearm,
                payload_kg,
                g,
                th[1],
                th[2],
            );
            s.t_a.min(s.t_b)
        })
        .fold(f64::INFINITY, f64::min)
}

/// One drawn run: the trajectory and the payload.
struct Draw {
    traj: Trajectory,
    payload_kg: f64,
}

/// Draw run `k`'s trajectory and payload (redrawing infeasible trajectories), deterministic in
/// (`SEED`, `k`); `None` if 100 draws in a row were refused.
fn draw(c: &CraneModel, ctl: &Controller, k: usize) -> Option<Draw> {
    let mut rng = Rng::stream(SEED, k as u64);
    let env = &c.envelope;
    let lim = &c.limits;
    let payload_kg = 35.0 * rng.uniform();
    let gravity = twin_options(ProfileKind::Hardware, [0.0; 3]).gravity;
    for _ in 0..100 {
        let point = |rng: &mut Rng| {
            [0, 1, 2].map(|j| {
                let (lo, hi) = (env.theta_min[j] + EDGE, env.theta_max[j] - EDGE);
                lo + (hi - lo) * rng.uniform()
            })
        };
        let mut w = vec![Waypoint {
            t: 0.0,
            theta: point(&mut rng),
        }];
        // Hold 0.5 s, then each move timed from the quintic's peaks (rate 1.875 Δ/T, acceleration
        // 5.77 Δ/T²) at a random fraction of the limits, and a short hold.
        w.push(Waypoint {
            t: 0.5,
            theta: w[0].theta,
        });
        for _ in 0..MOVES {
            let from = w.last().unwrap().theta;
            let to = point(&mut rng);
            let use_of_limits = 0.4 + 0.55 * rng.uniform();
            let mut dur: f64 = 1.0;
            for j in 0..3 {
                let d = (to[j] - from[j]).abs();
                dur = dur
                    .max(1.875 * d / (lim.rate_max[j] * use_of_limits))
                    .max((5.77 * d / (lim.accel_max[j] * use_of_limits)).sqrt());
            }
            let t = w.last().unwrap().t + dur;
            w.push(Waypoint { t, theta: to });
            w.push(Waypoint {
                t: t + 0.5,
                theta: to,
            });
        }
        let Ok(traj) = Trajectory::through_waypoints(&w, Blend::Stop) else {
            continue;
        };
        if traj.check(env, lim).is_err()
            || check_motor_limits(c, ctl, &traj).is_err()
            || min_static_tension(c, &traj, payload_kg, gravity) < TENSION_MARGIN_N
        {
            continue;
        }
        return Some(Draw { traj, payload_kg });
    }
    None
}

/// The outcome of the soak: runs flown, simulated seconds, and the findings.
struct Soak {
    runs: usize,
    simulated_s: f64,
    findings: Vec<String>,
    /// What fails the soak: errors beyond [`WORST_RATIO`] times the bounds, the supervisor acting,
    /// the theorems' conditions not met.
    failures: Vec<String>,
    /// The largest ratio of a run's max error to its bound.
    worst_ratio: f64,
    /// Largest ‖(δ_A, δ_B)‖ = ‖ω − ω_c‖ of spools A and B over all runs (rad/s).
    delta_max: f64,
    /// Runs beyond a bound evaluated with the profile's δ̄ (Assumption 5's sines alone).
    beyond_profile_bound: usize,
}

/// Fly `n` drawn runs; panics on a run that stops on an error or logs a non-finite value.
fn soak(n: usize) -> Soak {
    let c = CraneModel::from_file(lsms_model::default_urdf_path()).unwrap();
    let nominal = nominal_model(&c, HARDWARE_EPSILON).unwrap();
    let ctl = Controller::new(nominal, Gains::PAPER);
    let mut out = Soak {
        runs: 0,
        simulated_s: 0.0,
        findings: Vec::new(),
        failures: Vec::new(),
        worst_ratio: 0.0,
        delta_max: 0.0,
        beyond_profile_bound: 0,
    };
    for k in 0..n {
        let d = draw(&c, &ctl, k).unwrap_or_else(|| panic!("run {k}: no feasible draw"));
        let opts = TwinOptions {
            physics_hz: PLANT_HZ,
            payload_kg: d.payload_kg,
            ..twin_options(ProfileKind::Hardware, d.traj.sample(0.0).theta)
        };
        let mut plant = TwinPlant::new(&c, opts).unwrap();
        let mut law = ctl;
        let mut sup = Supervisor::new(SupervisorConfig::for_profile(
            &c,
            nominal,
            ProfileKind::Hardware,
            400.0,
        ));
        let run = fly_guarded(
            &mut plant,
            &mut law,
            &d.traj,
            &LoopOptions::default(),
            &mut (),
            &mut FaultSchedule::none(),
            Some(&mut sup),
        );
        assert!(
            run.error.is_none(),
            "run {k} (seed {SEED:#x}, payload {:.2} kg): {:?}",
            d.payload_kg,
            run.error
        );
        for t in &run.ticks {
            let vals = t.theta.iter().chain(&t.e).chain(&t.omega).chain(&t.omega_c);
            assert!(
                vals.chain(&t.tension).all(|x| x.is_finite()),
                "run {k}: non-finite tick at t = {}",
                t.t
            );
        }
        out.runs += 1;
        out.simulated_s += d.traj.end_time();
        let theta_d_bar = run
            .ticks
            .iter()
            .map(|t| t.theta_d_dot[1].hypot(t.theta_d_dot[2]))
            .fold(0.0, f64::max);
        let (t1, t2) = theorem_bounds(&c, &ctl, ProfileKind::Hardware, theta_d_bar);
        let e0 = run.ticks.iter().map(|t| t.e[0].abs()).fold(0.0, f64::max);
        let e12 = run
            .ticks
            .iter()
            .map(|t| t.e[1].hypot(t.e[2]))
            .fold(0.0, f64::max);
        let tag = format!(
            "run {k} (seed {SEED:#x}, payload {:.2} kg, {:.1} s)",
            d.payload_kg,
            d.traj.end_time()
        );
        // The motor speed errors the run actually had, δ = ω − ω_c (the speed at a tick answers the
        // command held since the tick before): the lag adds to the profile's bounded error δ(t).
        let mut delta = [0.0f64; 2];
        for w in run.ticks.windows(2) {
            let dw = [0, 1, 2].map(|i| w[1].omega[i] - w[0].omega_c[i]);
            delta[0] = delta[0].max(dw[0].abs());
            delta[1] = delta[1].max(dw[1].hypot(dw[2]));
        }
        let measured1 = theorem1(
            ctl.model.act.i0,
            ctl.gains.kappa0,
            delta[0],
            THEOREM_MU,
            0.0,
        );
        let measured2 = theorem2_for(
            &ctl,
            &c.envelope,
            &Theorem2Inputs {
                epsilon: HARDWARE_EPSILON,
                xi: THEOREM_MU,
                mu: THEOREM_MU,
                delta_bar: delta[1],
                theta_d_bar,
                e_initial: 0.0,
            },
        );
        if std::env::var("SOAK_VERBOSE").is_ok() {
            eprintln!(
                "{tag}: |e0| {:.4} deg (bounds {:.4} / {:.4}), ||e|| {:.4} deg (bounds {:.4} / {:.4}) for delta_bar profile / measured {:.3} rad/s",
                e0.to_degrees(), t1.ultimate_bound.to_degrees(), measured1.ultimate_bound.to_degrees(),
                e12.to_degrees(), t2.ultimate_bound.to_degrees(), measured2.ultimate_bound.to_degrees(), delta[1]
            );
        }
        if let Some((t, det)) = run.detection() {
            out.failures.push(format!(
                "{tag}: the supervisor acted at t = {t:.4} s: {det}"
            ));
            continue;
        }
        if !(t2.conditions_met && t2.gain_ratio_ok && t1.conditions_met) {
            out.failures.push(format!(
                "{tag}: Theorem 1-2 conditions not met (theta_d_bar {theta_d_bar:.4} rad/s)"
            ));
        }
        if e0 > t1.ultimate_bound || e12 > t2.ultimate_bound {
            out.beyond_profile_bound += 1;
        }
        if e0 > measured1.ultimate_bound {
            out.findings.push(format!(
                "{tag}: max |e0| {:.4} deg beyond Theorem 1's bound {:.4} deg for the run's delta_0 {:.3} rad/s",
                e0.to_degrees(),
                measured1.ultimate_bound.to_degrees(),
                delta[0]
            ));
        }
        if e12 > measured2.ultimate_bound {
            out.findings.push(format!(
                "{tag}: max ||(e1, e2)|| {:.4} deg beyond Theorem 2's bound {:.4} deg for the run's delta {:.3} rad/s",
                e12.to_degrees(),
                measured2.ultimate_bound.to_degrees(),
                delta[1]
            ));
        }
        out.delta_max = out.delta_max.max(delta[1]);
        let ratio = (e0 / measured1.ultimate_bound).max(e12 / measured2.ultimate_bound);
        out.worst_ratio = out.worst_ratio.max(ratio);
        if ratio > WORST_RATIO {
            out.failures.push(format!(
                "{tag}: errors {ratio:.2} times the Theorem 1-2 bounds"
            ));
        }
    }
    out
}

/// Print the soak's outcome and return its findings.
fn report(s: &Soak, wall: std::time::Duration) -> &[String] {
    eprintln!(
        "soak: {} runs, {:.0} simulated s in {:.1} s of wall time, {} findings (worst: {:.2} times its bound), {} failures; the runs' largest ||(delta_A, delta_B)|| {:.3} rad/s against the profile's {:.3}; {} runs beyond a Theorem 1-2 bound taken with the profile's delta_bar",
        s.runs,
        s.simulated_s,
        wall.as_secs_f64(),
        s.findings.len(),
        s.worst_ratio,
        s.failures.len(),
        s.delta_max,
        lsms_sim::profile::HARDWARE_SPEED_ERROR[1].hypot(lsms_sim::profile::HARDWARE_SPEED_ERROR[2]),
        s.beyond_profile_bound
    );
    for f in &s.findings {
        eprintln!("  finding: {f}");
    }
    for f in &s.failures {
        eprintln!("  FAILURE: {f}");
    }
    &s.failures
}

/// The soak of [`SOAK_RUNS`] runs (about 20 s of wall time in the test profile and 10.5 s in
/// release on the 2-core machine, so the default test command runs all of them): no error, no
/// non-finite value, the supervisor silent, the theorems' conditions met and every run within
/// [`WORST_RATIO`] times its bounds; findings (runs beyond their bounds) are printed. Alone:
/// `cargo test --release -p lsms-twin --test soak -- --nocapture`.
#[test]
fn soak_random_trajectories() {
    let start = std::time::Instant::now();
    let s = soak(SOAK_RUNS);
    assert_eq!(s.runs, SOAK_RUNS);
    let failures = report(&s, start.elapsed());
    assert!(failures.is_empty(), "{failures:#?}");
}
