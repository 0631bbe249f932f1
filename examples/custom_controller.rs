//! A user-written control law flying the physics twin: a joint-space PD law mapped to the motors
//! through the cable Jacobian, in place of the paper's switched law (Eq. 23, 24, 27).
//!
//! The law asks for joint rates u = θ̇_d − K_p e − K_d ė and turns them into motor speeds with the
//! Jacobian of the cable lengths of its (nominal) analytic model, ω_c = −(∂ℓ/∂θ · u) / (i r) per cable
//! (Eq. 13), and ω_0c = u_0 / i_0 (Eq. 18). It prints its Table III row beside the paper's law on
//! the same test, plant and profile.
//!
//! ```text
//! cargo run --release --example custom_controller [-- waist|shoulder|elbow|all] [--json]
//! ```
//!
//! With `--json` it prints both rows' statistics at full precision (the Python package's tests fly
//! the same law written in Python and compare).

use lsms_control::{AnalyticModel, ControlLaw, ControlOutput, Controller, Gains, Readings};
use lsms_model::belief::{nominal_model, HARDWARE_EPSILON};
use lsms_model::CraneModel;
use lsms_sim::reference::SuiteTest;
use lsms_sim::runner::{error_stats, ErrorStats, LoopOptions};
use lsms_sim::spec::{ReferenceSpec, RunSpec};
use std::sync::Arc;

/// Joint-space PD through the cable Jacobian of the analytic model.
struct JacobianPd {
    model: AnalyticModel,
    kp: [f64; 3],
    kd: [f64; 3],
    /// The previous error and its time step, for ė (None before the first tick).
    last_e: Option<[f64; 3]>,
    dt: f64,
}

impl JacobianPd {
    /// ∂ℓ_A/∂θ1 and (∂ℓ_B/∂θ1, ∂ℓ_B/∂θ2) by central differences of Eq. (2) (Tables I–II).
    fn jacobian(&self, theta1: f64, theta2: f64) -> (f64, [f64; 2]) {
        let h = 1e-6;
        let l = |a: f64, b: f64| {
            let c = self.model.cables(a, b);
            (c.a.length, c.b.length)
        };
        let (a_p, b_p1) = l(theta1 + h, theta2);
        let (a_m, b_m1) = l(theta1 - h, theta2);
        let (_, b_p2) = l(theta1, theta2 + h);
        let (_, b_m2) = l(theta1, theta2 - h);
        (
            (a_p - a_m) / (2.0 * h),
            [(b_p1 - b_m1) / (2.0 * h), (b_p2 - b_m2) / (2.0 * h)],
        )
    }
}

impl ControlLaw for JacobianPd {
    fn model(&self) -> &AnalyticModel {
        &self.model
    }

    fn command(
        &mut self,
        readings: &Readings,
        theta_d: &[f64; 3],
        theta_d_dot: &[f64; 3],
    ) -> ControlOutput {
        let theta = &readings.theta;
        let e = [0, 1, 2].map(|i| theta[i] - theta_d[i]);
        let e_dot = match self.last_e {
            Some(p) => [0, 1, 2].map(|i| (e[i] - p[i]) / self.dt),
            None => [0.0; 3],
        };
        self.last_e = Some(e);
        let u = [0, 1, 2].map(|i| theta_d_dot[i] - self.kp[i] * e[i] - self.kd[i] * e_dot[i]);
        let (ja, jb) = self.jacobian(theta[1], theta[2]);
        let act = &self.model.act;
        let omega_c = [
            u[0] / act.i0,
            -(ja * u[1]) / (act.i_a * act.r_a),
            -(jb[0] * u[1] + jb[1] * u[2]) / (act.i_b * act.r_b),
        ];
        let (config_a, config_b) = self.model.configs(theta[1], theta[2]);
        ControlOutput {
            omega_c,
            e,
            config_a,
            config_b,
        }
    }
}

fn row(name: &str, s: &ErrorStats) {
    println!(
        "{name:<22} {:>7.3} {:>7.3} {:>7.3}  {:>7.3} {:>7.3} {:>7.3}",
        s.max_deg[0], s.max_deg[1], s.max_deg[2], s.mean_deg[0], s.mean_deg[1], s.mean_deg[2]
    );
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let json = args.iter().any(|a| a == "--json");
    let test = match args.iter().find(|a| *a != "--json") {
        Some(k) => SuiteTest::from_key(k).ok_or(format!("unknown test '{k}'"))?,
        None => SuiteTest::Shoulder,
    };
    let crane = CraneModel::from_file(lsms_model::default_urdf_path())?;
    let nominal = nominal_model(&crane, HARDWARE_EPSILON)?;
    let loop_opts = LoopOptions::default();
    // One run specification (hardware profile, the twin with wrap cables, 35 kg, lunar gravity),
    // flown by each law.
    let spec = RunSpec::builder(
        Arc::new(crane),
        ReferenceSpec::Test {
            test,
            time_scale: 1.0,
        },
    )
    .build()?;
    let fly_with = |law: &mut dyn ControlLaw| -> Result<ErrorStats, Box<dyn std::error::Error>> {
        let run = spec.fly(law, &mut ())?.run;
        if let Some(e) = run.error {
            return Err(e.into());
        }
        Ok(error_stats(&run.ticks, spec.path().start_time()))
    };
    let mut pd = JacobianPd {
        model: nominal,
        kp: [1.25, 3.5, 3.5],
        kd: [0.0, 0.05, 0.05],
        last_e: None,
        dt: 1.0 / loop_opts.control_hz,
    };
    let custom = fly_with(&mut pd)?;
    let paper = fly_with(&mut Controller::new(nominal, Gains::PAPER))?;
    if json {
        let v = serde_json::json!({ "test": test.key(), "custom": custom, "paper": paper });
        println!("{v}");
        return Ok(());
    }
    println!(
        "{} test on the twin (hardware profile, wrap cables, 35 kg, lunar gravity)",
        test.title()
    );
    println!(
        "{:<22} {:>23}  {:>23}",
        "law", "max|e_i| [deg] i=0,1,2", "mean|e_i| [deg] i=0,1,2"
    );
    row("Jacobian PD (custom)", &custom);
    row("paper, Eq. 23/24/27", &paper);
    Ok(())
}
