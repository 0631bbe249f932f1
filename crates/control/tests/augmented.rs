//! The augmented laws of issue 27 ([`L1Augmented`], [`IntegralAugmented`]) on the LSMS-L35
//! reference crane (tests/common), against a simple plant θ̇ = joint_rates(θ, sat ω_c) + d
//! (Eq. 18–20 of the controller's own model plus a joint-rate disturbance d), commands held
//! between 400 Hz readings (ZOH) and integrated with RK4 substeps.
mod common;

use common::{geometry, model};
use lsms_control::{
    AnalyticModel, ControlLaw, Controller, Gains, IntegralAugmented, IntegralParams, L1Augmented,
    L1Params, PulleyRadii, Readings, SheaveModel,
};

const TS: f64 = 1.0 / 400.0;
const SUBSTEPS: usize = 10;

/// The moving trajectory of tests/section3.rs: every joint sweeps, through the switches.
fn moving(t: f64) -> ([f64; 3], [f64; 3]) {
    let r = f64::to_radians;
    (
        [
            r(30.0) * (0.5 * t).sin(),
            r(-10.0) - r(25.0) * (1.5 * t).sin(),
            r(41.0) * (1.2 * t).sin(),
        ],
        [
            r(30.0) * 0.5 * (0.5 * t).cos(),
            -r(25.0) * 1.5 * (1.5 * t).cos(),
            r(41.0) * 1.2 * (1.2 * t).cos(),
        ],
    )
}

/// A pose held still (position hold).
fn hold(_t: f64) -> ([f64; 3], [f64; 3]) {
    ([0.3, -0.2, 0.25], [0.0; 3])
}

/// The constant joint-rate disturbance of the step tests (rad/s).
const D: [f64; 3] = [0.02, 0.01, -0.015];

/// One closed-loop run.
struct Run {
    t: Vec<f64>,
    e: Vec<[f64; 3]>,
    omega_c: Vec<[f64; 3]>,
    theta: Vec<[f64; 3]>,
}

impl Run {
    /// max |e_i| over t ∈ [t0, t1] (rad).
    fn max_abs_e(&self, t0: f64, t1: f64) -> [f64; 3] {
        let mut m = [0.0f64; 3];
        for (t, e) in self.t.iter().zip(&self.e) {
            if *t >= t0 && *t <= t1 {
                for i in 0..3 {
                    m[i] = m[i].max(e[i].abs());
                }
            }
        }
        m
    }
}

/// Fly `law` for `t_end` s from θ_d(0) + e0 against θ̇ = joint_rates(θ, sat ω_c) + d(t), with the
/// plant's motor limits `plant_limits` and constant tension readings. `probe` sees the law after
/// each command.
#[allow(clippy::too_many_arguments)]
fn fly<L: ControlLaw>(
    law: &mut L,
    m: &AnalyticModel,
    traj: &dyn Fn(f64) -> ([f64; 3], [f64; 3]),
    d: &dyn Fn(f64) -> [f64; 3],
    e0: [f64; 3],
    plant_limits: Option<[f64; 3]>,
    t_end: f64,
    probe: &mut dyn FnMut(&L, f64, &[f64; 3]),
) -> Run {
    let plant = |t: f64, x: &[f64; 3], omega: &[f64; 3]| {
        let r = m.joint_rates(x, omega);
        let dd = d(t);
        [r[0] + dd[0], r[1] + dd[1], r[2] + dd[2]]
    };
    fly_plant(law, traj, &plant, e0, plant_limits, t_end, probe)
}

/// A plant θ̇ = plant(t, θ, ω) of the applied motor speeds ω.
type PlantRates<'a> = &'a dyn Fn(f64, &[f64; 3], &[f64; 3]) -> [f64; 3];

/// [`fly`] against any plant θ̇ = plant(t, θ, ω) of the applied motor speeds ω.
fn fly_plant<L: ControlLaw>(
    law: &mut L,
    traj: &dyn Fn(f64) -> ([f64; 3], [f64; 3]),
    plant: PlantRates,
    e0: [f64; 3],
    plant_limits: Option<[f64; 3]>,
    t_end: f64,
    probe: &mut dyn FnMut(&L, f64, &[f64; 3]),
) -> Run {
    let (d0, _) = traj(0.0);
    let mut th = [d0[0] + e0[0], d0[1] + e0[1], d0[2] + e0[2]];
    let mut omega = [0.0; 3];
    let n = (t_end / TS).round() as usize;
    let mut run = Run {
        t: Vec::with_capacity(n),
        e: Vec::with_capacity(n),
        omega_c: Vec::with_capacity(n),
        theta: Vec::with_capacity(n),
    };
    for k in 0..n {
        let t = k as f64 * TS;
        let (td, tdd) = traj(t);
        let r = Readings {
            t,
            theta: th,
            omega,
            tension: [f64::NAN; 2],
        };
        let out = law.command(&r, &td, &tdd);
        probe(law, t, &th);
        run.t.push(t);
        run.e.push(out.e);
        run.omega_c.push(out.omega_c);
        run.theta.push(th);
        omega = out.omega_c;
        if let Some(l) = plant_limits {
            for j in 0..3 {
                omega[j] = omega[j].clamp(-l[j], l[j]);
            }
        }
        let h = TS / SUBSTEPS as f64;
        let f = |tt: f64, x: &[f64; 3]| plant(tt, x, &omega);
        let add = |x: &[f64; 3], v: &[f64; 3], s: f64| {
            [x[0] + s * v[0], x[1] + s * v[1], x[2] + s * v[2]]
        };
        let mut tt = t;
        for _ in 0..SUBSTEPS {
            let k1 = f(tt, &th);
            let k2 = f(tt + h / 2.0, &add(&th, &k1, h / 2.0));
            let k3 = f(tt + h / 2.0, &add(&th, &k2, h / 2.0));
            let k4 = f(tt + h, &add(&th, &k3, h));
            for j in 0..3 {
                th[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
            tt += h;
        }
    }
    run
}

/// d = D from t = 1 s on (a step).
fn step_d(t: f64) -> [f64; 3] {
    if t >= 1.0 {
        D
    } else {
        [0.0; 3]
    }
}

fn no_d(_t: f64) -> [f64; 3] {
    [0.0; 3]
}

fn paper() -> Controller {
    Controller::new(model(), Gains::PAPER)
}

/// The L1 law at a 5 Hz bandwidth: these tests fly an ideal sampled plant (no motor lag, no cable
/// compliance), where the wide bandwidth is stable and its rejection is quick to measure; the
/// default (second order at 0.3 Hz) is the twin's. First order, as the bounds of §2 were first
/// written for.
fn l1() -> L1Augmented {
    L1Augmented::new(
        paper(),
        L1Params {
            cutoff_hz: 5.0,
            order: 1,
            ..L1Params::default()
        },
    )
    .unwrap()
}

/// The integral term at r = 0.25 (a double pole at −κ/2 of the linearized loop): the critically
/// damped choice these ideal-plant tests measure; the default r = 0.1 is the twin's.
fn critical() -> IntegralParams {
    IntegralParams {
        ki_ratio: 0.25,
        ..IntegralParams::default()
    }
}

fn integral() -> IntegralAugmented {
    IntegralAugmented::new(paper(), critical()).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// On the ideal sampled plant θ[k+1] = θ[k] + Ts·joint_rates(θ[k], ω_c) (the motor map inverted
/// exactly, so θ advances by Ts·u), with zero disturbance and zero initial error, L1Augmented's
/// commands equal the paper law's to round-off along the moving trajectory, through the switches
/// of both cables, and σ̂ stays at round-off.
#[test]
fn l1_commands_equal_the_paper_law_without_disturbance() {
    let m = model();
    let ctl = paper();
    let mut law = l1();
    let (mut th, _) = moving(0.0);
    let (mut worst_rel, mut worst_sigma) = (0.0f64, 0.0f64);
    let (mut ca, mut cb) = m.configs(th[1], th[2]);
    let (mut switches_a, mut switches_b) = (0, 0);
    for k in 0..(8.0 / TS) as usize {
        let t = k as f64 * TS;
        let (td, tdd) = moving(t);
        let r = Readings {
            t,
            theta: th,
            omega: [0.0; 3],
            tension: [f64::NAN; 2],
        };
        let a = law.command(&r, &td, &tdd);
        let p = ctl.command(&th, &td, &tdd);
        assert_eq!((a.config_a, a.config_b), (p.config_a, p.config_b));
        assert_eq!(a.e, p.e);
        for j in 0..3 {
            worst_rel =
                worst_rel.max((a.omega_c[j] - p.omega_c[j]).abs() / p.omega_c[j].abs().max(1e-3));
            worst_sigma = worst_sigma.max(law.sigma_hat()[j].abs());
        }
        let rate = m.joint_rates(&th, &a.omega_c);
        for j in 0..3 {
            th[j] += TS * rate[j];
        }
        let (na, nb) = m.configs(th[1], th[2]);
        switches_a += (na != ca) as usize;
        switches_b += (nb != cb) as usize;
        (ca, cb) = (na, nb);
    }
    eprintln!("ideal plant: worst relative command difference {worst_rel:e}, worst |sigma_hat| {worst_sigma:e} rad/s, switches A {switches_a} B {switches_b}");
    assert!(
        switches_a >= 2 && switches_b >= 2,
        "{switches_a} {switches_b}"
    );
    assert!(worst_rel < 1e-10, "{worst_rel:e}");
    assert!(worst_sigma < 1e-10, "{worst_sigma:e}");
}

/// On a held pose with zero error and no disturbance the L1 command is the paper's bit for bit
/// (σ̂ is exactly 0), with point pulleys and with sheaves.
#[test]
fn l1_and_integral_are_the_paper_law_bit_for_bit_at_rest() {
    let sheave = SheaveModel::new(&geometry(), PulleyRadii::uniform(0.02)).unwrap();
    for ctl in [
        paper(),
        Controller::with_sheaves(model(), sheave, Gains::PAPER),
    ] {
        let mut a = L1Augmented::new(ctl, L1Params::default()).unwrap();
        let mut b = IntegralAugmented::new(ctl, critical()).unwrap();
        assert_eq!(ControlLaw::gains(&a), Some(Gains::PAPER));
        assert_eq!(ControlLaw::cables(&a), ctl.cables);
        assert_eq!(ControlLaw::model(&a), &ctl.model);
        assert_eq!(ControlLaw::gains(&b), Some(Gains::PAPER));
        assert_eq!(ControlLaw::cables(&b), ctl.cables);
        assert_eq!(ControlLaw::model(&b), &ctl.model);
        let (td, tdd) = hold(0.0);
        for k in 0..400 {
            let r = Readings {
                t: k as f64 * TS,
                theta: td,
                omega: [0.0; 3],
                tension: [100.0; 2],
            };
            let p = ctl.command(&td, &td, &tdd);
            assert_eq!(a.command(&r, &td, &tdd), p);
            assert_eq!(b.command(&r, &td, &tdd), p);
            assert_eq!(a.sigma_hat(), [0.0; 3]);
        }
        // Off the pose too, at the first reading (no adaptation, no integration yet).
        let th = [td[0] + 0.01, td[1] - 0.02, td[2] + 0.03];
        let r = Readings {
            t: 0.0,
            theta: th,
            omega: [0.0; 3],
            tension: [100.0; 2],
        };
        a.reset();
        b.reset();
        let p = ctl.command(&th, &td, &[0.1, -0.2, 0.3]);
        assert_eq!(a.command(&r, &td, &[0.1, -0.2, 0.3]), p);
        assert_eq!(b.command(&r, &td, &[0.1, -0.2, 0.3]), p);
    }
}

/// The predictor and the piecewise-constant law match their equations: on a held pose under a
/// constant d the loop settles to the fixed point the equations give, σ̂ = β d with
/// β = a_s Ts/(e^{a_s Ts} − 1), ẽ = −Ts d, u_ad = −σ̂ and e = (1 − β) d/κ (the paper law's d/κ
/// times 1 − β).
#[test]
fn l1_sigma_hat_settles_to_the_disturbance() {
    let m = model();
    let mut law = l1();
    let run = fly(
        &mut law,
        &m,
        &hold,
        &|_| D,
        [0.0; 3],
        None,
        15.0,
        &mut |_, _, _| {},
    );
    let beta = law.params().settled_ratio(TS);
    let k = Gains::PAPER.as_array();
    let e = run.e.last().unwrap();
    for i in 0..3 {
        let s = law.sigma_hat()[i];
        eprintln!(
            "joint {i}: sigma_hat {s:e} vs beta d {:e} (beta {beta}); u_ad {:e}; e {:e} vs (1-beta) d/kappa {:e}; paper d/kappa {:e}",
            beta * D[i],
            law.u_ad()[i],
            e[i],
            (1.0 - beta) * D[i] / k[i],
            D[i] / k[i]
        );
        assert!(
            rel(s, beta * D[i]) < 1e-9,
            "joint {i}: {s} vs {}",
            beta * D[i]
        );
        assert!(rel(law.prediction_error()[i], -TS * D[i]) < 1e-9);
        assert!(rel(law.u_ad()[i], -s) < 1e-9);
        assert!(
            rel(e[i], (1.0 - beta) * D[i] / k[i]) < 1e-6,
            "joint {i}: {}",
            e[i]
        );
    }
}

/// max |e_a,i − e_b,i| over t ∈ [t0, t1] of two runs of the same length: the error a disturbance
/// adds to a law's own tracking error (the ZOH error of the moving trajectory, Ts θ̈_d/(2κ) ≈
/// 3·10⁻⁴ rad on the shoulder, is in both).
fn max_abs_diff(a: &Run, b: &Run, t0: f64, t1: f64) -> [f64; 3] {
    let mut m = [0.0f64; 3];
    for k in 0..a.t.len() {
        if a.t[k] >= t0 && a.t[k] <= t1 {
            for i in 0..3 {
                m[i] = m[i].max((a.e[k][i] - b.e[k][i]).abs());
            }
        }
    }
    m
}

/// Under a step disturbance d (at t = 1 s) along the moving trajectory the paper law settles at
/// e = d/κ above its own tracking error (Lemma 1's loop plus d), while L1 keeps the added error
/// within a small fraction of it: its transient peak is near the filtered bound |d|/ω_f and its
/// steady state near (1 − β)|d|/κ, and σ̂ tracks d. The integral term also removes the steady
/// state, more slowly (its double pole at −κ/2).
#[test]
fn l1_and_integral_reject_a_step_disturbance_the_paper_law_does_not() {
    let m = model();
    let k = Gains::PAPER.as_array();
    let mut p = paper();
    let rp = fly(
        &mut p,
        &m,
        &moving,
        &step_d,
        [0.0; 3],
        None,
        30.0,
        &mut |_, _, _| {},
    );
    let mut p = paper();
    let rp0 = fly(
        &mut p,
        &m,
        &moving,
        &no_d,
        [0.0; 3],
        None,
        30.0,
        &mut |_, _, _| {},
    );
    let mut a = l1();
    let mut sigma_err = [0.0f64; 3];
    let ra = fly(
        &mut a,
        &m,
        &moving,
        &step_d,
        [0.0; 3],
        None,
        30.0,
        &mut |law, t, _| {
            if t >= 2.0 {
                for i in 0..3 {
                    sigma_err[i] = sigma_err[i].max((law.sigma_hat()[i] - D[i]).abs());
                }
            }
        },
    );
    let mut a = l1();
    let ra0 = fly(
        &mut a,
        &m,
        &moving,
        &no_d,
        [0.0; 3],
        None,
        30.0,
        &mut |_, _, _| {},
    );
    let mut z = integral();
    let ri = fly(
        &mut z,
        &m,
        &moving,
        &step_d,
        [0.0; 3],
        None,
        30.0,
        &mut |_, _, _| {},
    );
    let mut z = integral();
    let ri0 = fly(
        &mut z,
        &m,
        &moving,
        &no_d,
        [0.0; 3],
        None,
        30.0,
        &mut |_, _, _| {},
    );
    let wf = a.params().omega_f();
    let beta = a.params().settled_ratio(TS);
    let (ss0, ss1) = (25.0, 30.0);
    let own = [
        rp0.max_abs_e(ss0, ss1),
        ra0.max_abs_e(ss0, ss1),
        ri0.max_abs_e(ss0, ss1),
    ];
    let abs_ss = [
        rp.max_abs_e(ss0, ss1),
        ra.max_abs_e(ss0, ss1),
        ri.max_abs_e(ss0, ss1),
    ];
    let paper_ss = max_abs_diff(&rp, &rp0, ss0, ss1);
    let l1_peak = max_abs_diff(&ra, &ra0, 1.0, ss1);
    let l1_ss = max_abs_diff(&ra, &ra0, ss0, ss1);
    let int_peak = max_abs_diff(&ri, &ri0, 1.0, ss1);
    let int_ss = max_abs_diff(&ri, &ri0, ss0, ss1);
    for i in 0..3 {
        let dk = D[i].abs() / k[i];
        eprintln!(
            "joint {i}: d/kappa {dk:.3e} | added by d, t in [25, 30] s: paper {:.3e}, L1 {:.3e} ((1-beta) d/kappa {:.3e}), integral {:.3e} | peak after the step: L1 {:.3e} (d/omega_f {:.3e}), integral {:.3e} | max |e| in [25, 30] s without d: paper {:.2e} L1 {:.2e} integral {:.2e}; with d: paper {:.2e} L1 {:.2e} integral {:.2e} | max |sigma_hat - d| after 2 s {:.2e}",
            paper_ss[i],
            l1_ss[i],
            (1.0 - beta) * dk,
            int_ss[i],
            l1_peak[i],
            D[i].abs() / wf,
            int_peak[i],
            own[0][i],
            own[1][i],
            own[2][i],
            abs_ss[0][i],
            abs_ss[1][i],
            abs_ss[2][i],
            sigma_err[i]
        );
        // The paper law: d adds d/κ.
        assert!(
            rel(paper_ss[i], dk) < 0.05,
            "joint {i}: {} vs {dk}",
            paper_ss[i]
        );
        // L1: transient bounded near |d|/ω_f, steady state a few percent of d/κ.
        assert!(
            l1_peak[i] < 1.5 * D[i].abs() / wf,
            "joint {i}: {}",
            l1_peak[i]
        );
        assert!(l1_ss[i] < 0.05 * dk, "joint {i}: {} vs {dk}", l1_ss[i]);
        assert!(
            sigma_err[i] < 0.05 * D[i].abs(),
            "joint {i}: {}",
            sigma_err[i]
        );
        // The integral term: the steady-state error removed too, its peak below d/κ.
        assert!(int_ss[i] < 0.05 * dk, "joint {i}: {} vs {dk}", int_ss[i]);
        assert!(int_peak[i] < dk, "joint {i}: {} vs {dk}", int_peak[i]);
    }
}

/// With motor limits the L1 augmentation never pushes a command beyond them: along the moving
/// trajectory a waist disturbance d0 = −0.1 rad/s needs |ω_0c| up to 18 rad/s, the limit is
/// 15 rad/s (the plant's too), over 14 s (two waist-rate peaks). Every command stays within
/// max(ω̄, |paper part|) (the paper part alone exceeds ω̄ when the saturated plant lets the error
/// grow), the limit is reached, and σ̂ keeps estimating d while clipped (adaptation is not
/// frozen).
#[test]
fn l1_augmentation_stays_within_motor_limits() {
    let m = model();
    let ctl = paper();
    let lim = [15.0, f64::INFINITY, 300.0];
    let d = |_t: f64| [-0.1, 0.0, 0.0];
    let mut free = l1();
    let rf = fly(
        &mut free,
        &m,
        &moving,
        &d,
        [0.0; 3],
        None,
        14.0,
        &mut |_, _, _| {},
    );
    let free_max = rf.omega_c.iter().map(|w| w[0].abs()).fold(0.0, f64::max);
    let params = L1Params {
        motor_limits: Some(lim),
        ..L1Params::default()
    };
    let mut law = L1Augmented::new(ctl, params).unwrap();
    let mut sigma0 = Vec::new();
    let rl = fly(
        &mut law,
        &m,
        &moving,
        &d,
        [0.0; 3],
        Some(lim),
        14.0,
        &mut |law, _, _| {
            sigma0.push(law.sigma_hat()[0]);
        },
    );
    let (mut at_limit, mut worst_excess, mut paper_out) = (0usize, f64::NEG_INFINITY, 0usize);
    let (mut sigma_err_clipped, mut clipped) = (0.0f64, 0usize);
    for k in 0..rl.t.len() {
        let (td, tdd) = moving(rl.t[k]);
        let p = ctl.command(&rl.theta[k], &td, &tdd);
        for j in 0..3 {
            let w = rl.omega_c[k][j];
            worst_excess = worst_excess.max(w.abs() - lim[j].max(p.omega_c[j].abs()));
        }
        paper_out += (p.omega_c[0].abs() > lim[0]) as usize;
        if (rl.omega_c[k][0].abs() - lim[0]).abs() < 1e-9 {
            at_limit += 1;
            if rl.t[k] > 0.2 {
                clipped += 1;
                sigma_err_clipped = sigma_err_clipped.max((sigma0[k] + 0.1).abs());
            }
        }
    }
    let limited_max = rl.omega_c.iter().map(|w| w[0].abs()).fold(0.0, f64::max);
    let e_max = rl.max_abs_e(2.0, 14.0);
    eprintln!("waist: max |omega_0c| unlimited {free_max:.3} rad/s, limited {limited_max:.3} rad/s (limit {}); {at_limit} ticks at the limit, {paper_out} with the paper part alone beyond it; worst excess {worst_excess:e}; max |sigma_hat - d| while clipped {sigma_err_clipped:.2e} over {clipped} ticks; max |e0| after 2 s {:.3e} rad (paper d/kappa {:.3e})", lim[0], e_max[0], 0.1 / Gains::PAPER.kappa0);
    assert!(free_max > 17.0, "{free_max}");
    assert!(worst_excess <= 1e-9, "{worst_excess}");
    assert!(at_limit > 100, "{at_limit}");
    assert!(
        clipped > 100 && sigma_err_clipped < 0.05 * 0.1,
        "{clipped} {sigma_err_clipped}"
    );
}

/// Overshoot after saturation: a 10° waist error with the waist motor limited to 2 rad/s (0.04
/// rad/s at the joint) and d0 = 0.01 rad/s keeps the command saturated for seconds. With the
/// limits the integrator is frozen while saturated (conditional integration); without them (the
/// law unaware of the limit) it charges. The overshoot past 0 is the measure.
#[test]
fn integral_anti_windup_bounds_the_overshoot_after_saturation() {
    let m = model();
    let lim = [2.0, 300.0, 300.0];
    let d = |_t: f64| [0.01, 0.0, 0.0];
    let e0 = [10f64.to_radians(), 0.0, 0.0];
    let overshoot = |r: &Run| r.e.iter().map(|e| -e[0]).fold(0.0, f64::max);
    let mut frozen_ticks = 0usize;
    let mut aw = IntegralAugmented::new(
        paper(),
        IntegralParams {
            motor_limits: Some(lim),
            ..critical()
        },
    )
    .unwrap();
    let ra = fly(
        &mut aw,
        &m,
        &hold,
        &d,
        e0,
        Some(lim),
        40.0,
        &mut |law, _, _| {
            frozen_ticks += law.frozen()[0] as usize;
        },
    );
    let mut wu = integral();
    let mut z_max_wu = 0.0f64;
    let rw = fly(
        &mut wu,
        &m,
        &hold,
        &d,
        e0,
        Some(lim),
        40.0,
        &mut |law, _, _| {
            z_max_wu = z_max_wu.max(law.z()[0]);
        },
    );
    let mut p = paper();
    let rp = fly(
        &mut p,
        &m,
        &hold,
        &d,
        e0,
        Some(lim),
        40.0,
        &mut |_, _, _| {},
    );
    let saturated = ra.omega_c.iter().filter(|w| w[0].abs() >= lim[0]).count();
    let (oa, ow, op) = (overshoot(&ra), overshoot(&rw), overshoot(&rp));
    let end = [
        ra.max_abs_e(35.0, 40.0)[0],
        rw.max_abs_e(35.0, 40.0)[0],
        rp.max_abs_e(35.0, 40.0)[0],
    ];
    eprintln!(
        "waist: saturated {:.2} s, integrator frozen {:.2} s; overshoot with anti-windup {:.4} deg, without {:.4} deg, paper law {:.4} deg; |e0| at 35-40 s: {:.2e} / {:.2e} / {:.2e} rad (d/kappa {:.2e}); z max without anti-windup {z_max_wu:.4}",
        saturated as f64 * TS,
        frozen_ticks as f64 * TS,
        oa.to_degrees(),
        ow.to_degrees(),
        op.to_degrees(),
        end[0],
        end[1],
        end[2],
        0.01 / Gains::PAPER.kappa0
    );
    assert!(saturated as f64 * TS > 2.0);
    assert!(frozen_ticks as f64 * TS > 2.0);
    assert!(oa < 0.5 * ow, "{oa} vs {ow}");
    assert!(oa < 0.1 * e0[0], "{oa}");
    // Both still remove the steady-state error.
    assert!(end[0] < 1e-4 && end[1] < 1e-4, "{end:?}");
}

/// Readings at a fixed pose with a constant error, each 1/400 s apart.
fn readings_at(k: usize, theta: [f64; 3], tension: [f64; 2]) -> Readings {
    Readings {
        t: k as f64 * TS,
        theta,
        omega: [0.0; 3],
        tension,
    }
}

/// A slack tension reading freezes the integrators of the joints the cable drives (A: shoulder
/// and elbow; B: elbow), a taut or missing (NaN) one freezes nothing.
#[test]
fn integral_freezes_on_a_slack_cable() {
    let (td, tdd) = hold(0.0);
    let th = [td[0] + 0.005, td[1] + 0.005, td[2] + 0.005];
    let cases: [([f64; 2], [bool; 3]); 5] = [
        ([100.0, 100.0], [false; 3]),
        ([f64::NAN, f64::NAN], [false; 3]),
        ([1.0, 100.0], [false, true, true]),
        ([100.0, 1.0], [false, false, true]),
        ([-3.0, f64::NAN], [false, true, true]),
    ];
    for (tension, frozen) in cases {
        let mut law = integral();
        for k in 0..400 {
            law.command(&readings_at(k, th, tension), &td, &tdd);
        }
        let z = law.z();
        eprintln!("tension {tension:?}: z {z:?}, frozen {:?}", law.frozen());
        assert_eq!(law.frozen(), frozen, "{tension:?}");
        let phi = law.params().phi(0.005);
        for i in 0..3 {
            // 399 steps of Ts φ(e) when integrating, none when frozen.
            let expect = if frozen[i] { 0.0 } else { 399.0 * TS * phi };
            assert!(
                (z[i] - expect).abs() < 1e-12,
                "{tension:?} joint {i}: {} vs {expect}",
                z[i]
            );
        }
    }
}

/// Timing: the first reading initialises (the paper's command), a repeated, earlier or NaN time
/// holds every state (σ̂, ẽ, z) and re-evaluates the command only; the next advancing reading
/// adapts over the time since the last accepted one.
#[test]
fn first_reading_and_repeated_times_hold_the_states() {
    let (td, tdd) = hold(0.0);
    let th = [td[0] + 0.01, td[1], td[2] - 0.01];
    let mut a = l1();
    let mut b = integral();
    // A NaN time before any reading initialises nothing: the paper's command.
    let mut r = readings_at(0, th, [f64::NAN; 2]);
    r.t = f64::NAN;
    let p = paper().command(&th, &td, &tdd);
    assert_eq!(a.command(&r, &td, &tdd), p);
    assert_eq!(b.command(&r, &td, &tdd), p);
    for k in 0..40 {
        a.command(&readings_at(k, th, [f64::NAN; 2]), &td, &tdd);
        b.command(&readings_at(k, th, [f64::NAN; 2]), &td, &tdd);
    }
    let (s, et, ua, z) = (a.sigma_hat(), a.prediction_error(), a.u_ad(), b.z());
    assert!(s[0] != 0.0 && z[0] != 0.0);
    let out_a = a.command(&readings_at(39, th, [f64::NAN; 2]), &td, &tdd);
    let out_b = b.command(&readings_at(39, th, [f64::NAN; 2]), &td, &tdd);
    for t in [39.0 * TS, 10.0 * TS, f64::NAN, f64::INFINITY] {
        let mut r = readings_at(0, th, [f64::NAN; 2]);
        r.t = t;
        assert_eq!(a.command(&r, &td, &tdd), out_a, "t = {t}");
        assert_eq!(b.command(&r, &td, &tdd), out_b, "t = {t}");
        assert_eq!(
            (a.sigma_hat(), a.prediction_error(), a.u_ad(), b.z()),
            (s, et, ua, z)
        );
    }
    // A non-finite θ holds the states too.
    let bad = readings_at(40, [f64::NAN, th[1], th[2]], [f64::NAN; 2]);
    a.command(&bad, &td, &tdd);
    b.command(&bad, &td, &tdd);
    assert_eq!((a.sigma_hat(), a.prediction_error(), b.z()), (s, et, z));
    // The next reading integrates once, over Ts.
    b.command(&readings_at(40, th, [f64::NAN; 2]), &td, &tdd);
    let phi = b.params().phi(0.01);
    assert!((b.z()[0] - z[0] - TS * phi).abs() < 1e-15);
    a.command(&readings_at(40, th, [f64::NAN; 2]), &td, &tdd);
    assert!(a.sigma_hat().iter().all(|x| x.is_finite()));
}

/// The constructors refuse what check() refuses.
#[test]
fn constructors_refuse_bad_parameters() {
    let p = L1Params {
        cutoff_hz: -1.0,
        ..L1Params::default()
    };
    assert_eq!(
        L1Augmented::new(paper(), p).unwrap_err(),
        p.check().unwrap_err()
    );
    let q = IntegralParams {
        motor_limits: Some([30.0, 0.0, 300.0]),
        ..critical()
    };
    let err = IntegralAugmented::new(paper(), q).unwrap_err();
    assert_eq!(err, q.check().unwrap_err());
    assert_eq!(
        err.to_string(),
        "integral motor limit omega_A = 0 rad/s is not a number > 0"
    );
}

/// The integral term: κ_I = r κ², ≈ κ_I z near 0, bounded by ū; under a long constant error z
/// stops at ±2 z̄ (v at 96 % of ū) instead of winding up without end.
#[test]
fn integral_term_is_bounded_and_its_state_clamped() {
    let p = critical();
    let mut law = integral();
    let ki = law.kappa_i();
    let k = Gains::PAPER.as_array();
    for i in 0..3 {
        assert!((ki[i] - 0.25 * k[i] * k[i]).abs() < 1e-15);
    }
    let (td, _) = hold(0.0);
    let th = [td[0] + 0.2, td[1] + 0.2, td[2] - 0.2];
    let r = |k: usize| readings_at(k, th, [f64::NAN; 2]);
    law.command(&r(0), &td, &[0.0; 3]);
    law.command(&r(1), &td, &[0.0; 3]);
    // One step: z = Ts φ(e), v ≈ κ_I z.
    for i in 0..3 {
        let z = law.z()[i];
        assert!((z - TS * p.phi(th[i] - td[i])).abs() < 1e-15);
        assert!((law.integral_term()[i] - ki[i] * z).abs() < 1e-6 * (ki[i] * z).abs());
    }
    for k in 2..40_000 {
        law.command(&r(k), &td, &[0.0; 3]);
    }
    for i in 0..3 {
        let zmax = 2.0 * p.authority / ki[i];
        let s = (th[i] - td[i]).signum();
        assert!(
            (law.z()[i] - s * zmax).abs() < 1e-12,
            "joint {i}: {} vs {zmax}",
            law.z()[i]
        );
        let v = law.integral_term()[i].abs();
        assert!(v < p.authority && v > 0.96 * p.authority, "joint {i}: {v}");
    }
}

/// The L1 reference system of docs/laws.md §2 on one joint, e_ref = H(s)(1 − C(s)) σ with
/// H = 1/(s + κ) and C = (ω_f/(s + ω_f))^n, for the input σ(t), integrated with RK4 at a step far
/// below Ts. Returns e_ref at the times `t` (increasing).
fn reference(
    kappa: f64,
    omega_f: f64,
    order: u8,
    sigma: &dyn Fn(f64) -> f64,
    t: &[f64],
) -> Vec<f64> {
    // States (e, x_1, x_2): x_1 = ω_f/(s + ω_f) σ, x_2 = ω_f/(s + ω_f) x_1, C σ = x_n.
    let f = |x: [f64; 3], dd: f64| {
        let cd = if order == 2 { x[2] } else { x[1] };
        [
            -kappa * x[0] + dd - cd,
            omega_f * (dd - x[1]),
            omega_f * (x[1] - x[2]),
        ]
    };
    let h = TS / 50.0;
    let mut x = [0.0; 3];
    let mut now = 0.0;
    let mut out = Vec::with_capacity(t.len());
    let add =
        |a: [f64; 3], b: [f64; 3], s: f64| [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]];
    for &tk in t {
        while now < tk - h / 2.0 {
            // The input at the step's midpoint: the jumps of a piecewise input fall between steps.
            let dd = sigma(now + h / 2.0);
            let k1 = f(x, dd);
            let k2 = f(add(x, k1, h / 2.0), dd);
            let k3 = f(add(x, k2, h / 2.0), dd);
            let k4 = f(add(x, k3, h), dd);
            for j in 0..3 {
                x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
            now += h;
        }
        out.push(x[0]);
    }
    out
}

/// [`reference`] for a step d at t = 1 s.
fn reference_step(kappa: f64, omega_f: f64, order: u8, d: f64, t: &[f64]) -> Vec<f64> {
    reference(
        kappa,
        omega_f,
        order,
        &|t| if t >= 1.0 { d } else { 0.0 },
        t,
    )
}

/// Both filter orders follow their reference system e_ref = H(1 − C) d (docs/laws.md §2, the
/// transient bound ‖e − e_ref‖∞ ≤ γ(Ts)/κ) under a step d on a held pose, on every joint: the
/// measured error stays within γ(Ts)/κ of e_ref over the whole response (the waist's filter is
/// first order under both). The
/// second order's peak is the larger at the same bandwidth (its 1 − C falls off as s·2/ω_f, not
/// s/ω_f), and both settle at the sampled law's (1 − β) d/κ.
#[test]
fn both_filter_orders_follow_their_l1_reference_system_under_a_step() {
    let m = model();
    let k = Gains::PAPER.as_array();
    let mut peaks = [[0.0; 3]; 2];
    for (n, order) in [1u8, 2].into_iter().enumerate() {
        let mut law = L1Augmented::new(
            paper(),
            L1Params {
                cutoff_hz: 1.0,
                order,
                ..L1Params::default()
            },
        )
        .unwrap();
        let run = fly(
            &mut law,
            &m,
            &hold,
            &step_d,
            [0.0; 3],
            None,
            12.0,
            &mut |_, _, _| {},
        );
        let wf = law.params().omega_f();
        let beta = law.params().settled_ratio(TS);
        for i in 0..3 {
            // The waist's filter is first order whatever the order (crate::l1's module docs).
            let n_i = if i == 0 { 1 } else { order };
            let r = reference_step(k[i], wf, n_i, D[i], &run.t);
            let peak = r.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            let dev = run
                .e
                .iter()
                .zip(&r)
                .fold(0.0f64, |a, (e, x)| a.max((e[i] - x).abs()));
            let last = run.e.last().unwrap()[i];
            eprintln!(
                "order {n_i}, joint {i}: reference peak {peak:.3e} rad, max |e - e_ref| {dev:.3e} ({:.1} % of the peak), settled e {last:.3e} vs (1-beta) d/kappa {:.3e}",
                100.0 * dev / peak,
                (1.0 - beta) * D[i] / k[i]
            );
            // γ(Ts)/κ of §2 for a step: the settled bias (1 − β)|d|, the held u_ad's Ts ω_f |d|,
            // and the first period's pulse of area Ts |d| (σ̂ is 0 until the first adaptation).
            let gamma = ((1.0 - beta) + TS * wf) * D[i].abs() / k[i] + TS * D[i].abs();
            assert!(
                dev <= gamma,
                "order {order}, joint {i}: {dev} vs gamma/kappa {gamma} (peak {peak})"
            );
            assert!(
                rel(last, (1.0 - beta) * D[i] / k[i]) < 0.05,
                "order {order}, joint {i}: settled {last}"
            );
            peaks[n][i] = peak;
        }
    }
    assert_eq!(
        peaks[1][0], peaks[0][0],
        "the waist is first order under both"
    );
    for i in 1..3 {
        assert!(peaks[1][i] > peaks[0][i], "joint {i}: {:?}", peaks);
    }
}

/// One joint's worst case for a bounded σ (docs/laws.md §2): the unit step response of the
/// reference system on a grid of `dt` to `t_end`, its impulse response's sign per grid step, and
/// ‖H(1 − C)‖_L1 (the step response's total variation).
fn worst_case(kappa: f64, omega_f: f64, order: u8, dt: f64, t_end: f64) -> (Vec<f64>, f64) {
    let n = (t_end / dt).round() as usize;
    let grid: Vec<f64> = (0..=n).map(|k| k as f64 * dt).collect();
    let step = reference(kappa, omega_f, order, &|_| 1.0, &grid);
    let dh: Vec<f64> = step.windows(2).map(|w| w[1] - w[0]).collect();
    let norm = dh.iter().map(|x| x.abs()).sum();
    (dh.iter().map(|x| x.signum()).collect(), norm)
}

/// The ideal-case bound of docs/laws.md §2, ‖e‖∞ ≤ ‖H(1 − C)‖_L1 σ̄ + γ(Ts)/κ, checked with the
/// input that attains it: σ_i(t) = σ̄_i sign h_i(T − t) (h the reference system's impulse
/// response) drives e_i(T) to the bound. For both filter orders at the twin's 0.3 Hz, the L1 law on
/// the ideal sampled plant reaches within 3 % of ‖H(1 − C)‖_L1 σ̄ at T and never exceeds it by
/// more than γ/κ. At this bandwidth (ω_f < κ on the shoulder and elbow) the first order's norm is
/// only 3 % below the paper law's ‖H‖_L1 = 1/κ and the second order's is above it: the
/// augmentation hardly lowers, or raises, the worst case of an arbitrary bounded σ. What it
/// lowers is a slowly varying σ's error, checked below with a 0.02 Hz sine: σ̄ ω/(κ ω_f) for the
/// first order and 2 σ̄ ω/(κ ω_f) for the second (1 − C ≈ s/ω_f, 2s/ω_f), against the paper
/// law's σ̄/κ.
#[test]
fn the_l1_norm_bound_is_attained_and_kept_and_slow_disturbances_are_rejected() {
    let m = model();
    let k = Gains::PAPER.as_array();
    let t_end = 20.0;
    let dt = TS / 10.0;
    for order in [1u8, 2] {
        let params = L1Params {
            order,
            ..L1Params::default()
        };
        let wf = params.omega_f();
        let beta = params.settled_ratio(TS);
        let orders = [1, order, order];
        let cases: Vec<(Vec<f64>, f64)> = (0..3)
            .map(|i| worst_case(k[i], wf, orders[i], dt, t_end))
            .collect();
        let sigma = |t: f64| -> [f64; 3] {
            let mut d = [0.0; 3];
            if t < t_end {
                let idx = (((t_end - t) / dt) as usize).min(cases[0].0.len() - 1);
                for i in 0..3 {
                    d[i] = D[i].abs() * cases[i].0[idx];
                }
            }
            d
        };
        let mut law = L1Augmented::new(paper(), params).unwrap();
        let run = fly(
            &mut law,
            &m,
            &hold,
            &sigma,
            [0.0; 3],
            None,
            t_end + 5.0,
            &mut |_, _, _| {},
        );
        let at_t = run.t.iter().position(|t| *t >= t_end - 1e-9).unwrap();
        for i in 0..3 {
            let dbar = D[i].abs();
            let bound = cases[i].1 * dbar;
            let jumps = cases[i].0.windows(2).filter(|w| w[0] != w[1]).count();
            // γ(Ts)/κ of §2: the sampled law's bias (1 − β)σ̄, the held u_ad's Ts ω_f σ̄, and a
            // period's pulse of area Ts σ̄ at the start and at each jump of σ.
            let gamma = ((1.0 - beta) + TS * wf) * dbar / k[i] + (jumps + 1) as f64 * TS * dbar;
            let reached = run.e[at_t][i].abs();
            let max = run.max_abs_e(0.0, t_end + 5.0)[i];
            eprintln!(
                "order {}, joint {i}: ||H(1-C)||_L1 {:.4} (paper's 1/kappa {:.4}); bound {bound:.3e} rad, e(T) {reached:.3e} ({:.1} %), max |e| {max:.3e}, gamma/kappa {gamma:.1e}, {jumps} sign changes",
                orders[i],
                cases[i].1,
                1.0 / k[i],
                100.0 * reached / bound
            );
            assert!(
                reached >= 0.97 * bound,
                "order {order}, joint {i}: {reached} vs {bound}"
            );
            assert!(
                max <= bound + gamma,
                "order {order}, joint {i}: {max} vs {bound} + {gamma}"
            );
            if orders[i] == 2 {
                assert!(
                    cases[i].1 > 1.0 / k[i],
                    "the second order's norm exceeds the paper's"
                );
            }
        }
        // A slowly varying σ: σ̄ sin ωt at 0.02 Hz, over its fourth period.
        let w = std::f64::consts::TAU * 0.02;
        let slow = |t: f64| D.map(|d| d * (w * t).sin());
        let mut law = L1Augmented::new(paper(), params).unwrap();
        let run = fly(
            &mut law,
            &m,
            &hold,
            &slow,
            [0.0; 3],
            None,
            200.0,
            &mut |_, _, _| {},
        );
        let got = run.max_abs_e(150.0, 200.0);
        for i in 0..3 {
            let n_i = orders[i] as f64;
            let predicted = n_i * D[i].abs() * w / (k[i] * wf);
            eprintln!(
                "order {}, joint {i}: 0.02 Hz sine: max |e| {:.3e} rad, predicted n sigma w/(kappa w_f) {predicted:.3e}, paper law's sigma/kappa {:.3e}",
                orders[i],
                got[i],
                D[i].abs() / k[i]
            );
            assert!(
                rel(got[i], predicted) < 0.05,
                "order {order}, joint {i}: {} vs {predicted}",
                got[i]
            );
        }
    }
}

/// The combination of docs/laws.md §4 checked on a crane that is not the law's: the L1 law (the
/// default, second order at 0.3 Hz) on the nominal LSMS-L35 flies a plant whose pulleys D, F, H
/// and I sit 3–5 mm away from where the law believes (Assumption 4's ε), with motor speed errors
/// δ of 3 rad/s on every motor (Assumption 5), along a slow trajectory through the switches.
///
/// The bound, per joint in ∞-norms and with η taken over the poses the crane visits
/// ([`lsms_control::bounds::perturbation_terms`]): the exogenous parts
/// B_1 = |η_1A| δ̄ + |η_11| θ̄_d1 and B_2 = |η_2A| δ̄ + |η_2B| δ̄ + |η_21| θ̄_d1 + |η_22| θ̄_d2, the
/// state's share L_1 = |η_11| κ_1, L_2 = |η_21| κ_1 + |η_22| κ_2, and N_j = ‖H(1 − C)‖_L1 at the
/// filter's bandwidth lowered by the input gain, (1 − max|η_jj|) ω_f. Then after the transient
/// max |e_j| ≤ (N_j B_j + γ_j)/(1 − max_j N_j L_j) + the ZOH error Ts θ̈̄_d/(2κ_j). The waist has
/// B_0 = i_0 δ̄, L_0 = 0 (Theorem 1's loop). The paper law's errors on the same crane are printed
/// beside it.
#[test]
fn the_l1_law_keeps_the_combined_bound_on_a_perturbed_crane_with_motor_speed_errors() {
    use lsms_control::bounds::perturbation_terms;
    let nominal = model();
    let mut g = geometry();
    g.points.d += lsms_control::Vec3::new(0.004, -0.003, 0.0);
    g.points.f += lsms_control::Vec3::new(-0.003, 0.004, 0.0);
    g.points.h += lsms_control::Vec3::new(0.003, 0.003, 0.0);
    g.points.i += lsms_control::Vec3::new(-0.004, 0.002, 0.0);
    let real = AnalyticModel::new(&g).expect("the perturbed crane has its transitions");
    // A slow trajectory through the switches of both cables.
    let (a, w) = ([0.3, 0.4, 0.6], [0.2, 0.3, 0.25]);
    let slow = move |t: f64| {
        (
            [
                a[0] * (w[0] * t).sin(),
                -0.17 - a[1] * (w[1] * t).sin(),
                a[2] * (w[2] * t).sin(),
            ],
            [
                a[0] * w[0] * (w[0] * t).cos(),
                -a[1] * w[1] * (w[1] * t).cos(),
                a[2] * w[2] * (w[2] * t).cos(),
            ],
        )
    };
    let delta_bar = 3.0;
    let delta = |t: f64| {
        [
            delta_bar * (0.7 * t).sin(),
            delta_bar * (1.3 * t + 1.0).sin(),
            delta_bar * (0.4 * t + 2.0).cos(),
        ]
    };
    let plant = |t: f64, x: &[f64; 3], omega: &[f64; 3]| {
        let d = delta(t);
        real.joint_rates(x, &[omega[0] + d[0], omega[1] + d[1], omega[2] + d[2]])
    };
    let t_end = 60.0;
    let params = L1Params::default();
    let mut law = L1Augmented::new(paper(), params).unwrap();
    let run = fly_plant(
        &mut law,
        &slow,
        &plant,
        [0.0; 3],
        None,
        t_end,
        &mut |_, _, _| {},
    );
    let mut pl = Controller::new(nominal, Gains::PAPER);
    let run_paper = fly_plant(
        &mut pl,
        &slow,
        &plant,
        [0.0; 3],
        None,
        t_end,
        &mut |_, _, _| {},
    );

    // η over the visited poses, and the trajectory's rate and acceleration bounds.
    let mut eta = [0.0f64; 6]; // |η_1A|, |η_2A|, |η_2B|, |η_11|, |η_22|, |η_21|
    for th in &run.theta {
        let p = perturbation_terms(&real, &nominal, th[1], th[2]);
        for (m, v) in eta
            .iter_mut()
            .zip([p.eta_1a, p.eta_2a, p.eta_2b, p.eta_11, p.eta_22, p.eta_21])
        {
            *m = m.max(v.abs());
        }
    }
    let [e1a, e2a, e2b, e11, e22, e21] = eta;
    let rate = [0, 1, 2].map(|j| a[j] * w[j]);
    let accel = [0, 1, 2].map(|j| a[j] * w[j] * w[j]);
    let k = Gains::PAPER.as_array();
    let i0 = nominal.act.i0;
    let b = [
        i0 * delta_bar,
        e1a * delta_bar + e11 * rate[1],
        (e2a + e2b) * delta_bar + e21 * rate[1] + e22 * rate[2],
    ];
    let l = [0.0, e11 * k[1], e21 * k[1] + e22 * k[2]];
    let beta = params.settled_ratio(TS);
    let orders = [1, params.order, params.order];
    let wf_eff = [0.0, e11, e22].map(|x| (1.0 - x) * params.omega_f());
    let n = [0, 1, 2].map(|j| worst_case(k[j], wf_eff[j], orders[j], TS / 10.0, 40.0).1);
    let small_gain = (0..3).map(|j| n[j] * l[j]).fold(0.0, f64::max);
    assert!(
        small_gain < 1.0,
        "the small-gain condition fails: {small_gain}"
    );
    let got = run.max_abs_e(10.0, t_end);
    let got_paper = run_paper.max_abs_e(10.0, t_end);
    for j in 0..3 {
        // γ(Ts)/κ for σ̄ = B_j (+ L_j times the bound, taken at B_j's scale), and the rate term
        // 2 Ts σ̄' with σ̇ bounded by the δ's and trajectory's frequencies (≤ 1.3 rad/s).
        let sigma_bar = b[j] / (1.0 - small_gain);
        let gamma = ((1.0 - beta) + TS * params.omega_f()) * sigma_bar / k[j]
            + 2.0 * TS * 1.3 * sigma_bar / k[j];
        let zoh = TS * accel[j] / (2.0 * k[j]);
        let bound = (n[j] * b[j] + gamma) / (1.0 - small_gain) + zoh;
        eprintln!(
            "joint {j}: N {:.3} B {:.3e} L {:.3e} (small gain {small_gain:.3}); L1 max |e| {:.3e} rad <= bound {bound:.3e} ({:.0} %); paper law's {:.3e} rad",
            n[j],
            b[j],
            l[j],
            got[j],
            100.0 * got[j] / bound,
            got_paper[j]
        );
        assert!(got[j] <= bound, "joint {j}: {} > {bound}", got[j]);
    }
}
