//! `lsms validate`: drive shoulder and elbow slowly across Ω_s in the dynamic twin with the paper's
//! controller and compare where spreader contact emerged with the analytic transitions (issue §6).

use lsms_control::Pulley;
use lsms_twin::beads::BeadOptions;
use lsms_twin::validate::{
    run_validation, run_validation_beads, run_validation_believing, ValidateOptions, ValidateReport,
};
use lsms_twin::{default_urdf_path, CraneModel};
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `lsms validate`.
#[derive(clap::Args, Debug, Clone)]
pub struct ValidateArgs {
    /// Override all pulley radii (m); 0 gives point pulleys (the paper's model). Default: the URDF's.
    #[arg(long = "pulley-radius", allow_negative_numbers = true)]
    pub pulley_radius: Option<f64>,
    /// Machine-readable JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// URDF of the crane (default: the built-in assets/lsms.urdf).
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// Multiplier of the URDF's cable EA (100 = the stiff-cable profile).
    #[arg(long = "ea-scale", default_value_t = 100.0)]
    pub ea_scale: f64,
    /// Multiplier of the URDF's cable damping.
    #[arg(long = "damping-scale", default_value_t = 1.0)]
    pub damping_scale: f64,
    /// Mean joint rate of the slow ramp (deg/s).
    #[arg(long, default_value_t = 2.0)]
    pub rate: f64,
    #[command(flatten)]
    pub scenario: crate::fly::ScenarioArgs,
    /// The analytic model the controller uses and the twin is compared with.
    #[arg(long, value_enum, default_value = "point")]
    pub model: crate::fly::ModelArg,
    /// URDF of the crane the controller believes in (default: the plant's, --urdf).
    #[arg(long = "controller-urdf", value_name = "FILE")]
    pub controller_urdf: Option<PathBuf>,
    /// Cable model: the wrap model, or bead chains over pulley colliders (lsms_twin::beads).
    #[arg(long, value_enum, default_value = "wrap")]
    pub cable: CableArg,
    /// Beads of the longer cable (bead model only; default lsms_twin::beads::DEFAULT_BEADS).
    #[arg(long)]
    pub beads: Option<usize>,
}

/// The cable model of `--cable`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum CableArg {
    /// Massless elastic cables over the pulleys (the wrap model of lsms_twin::cable).
    Wrap,
    /// Chains of rigid beads linked by Rapier rope joints over the pulley colliders.
    Beads,
}

fn opt(v: Option<f64>) -> String {
    v.map_or("-".to_string(), |x| format!("{x:>+11.5}"))
}

fn opt_e(v: Option<f64>) -> String {
    v.map_or("-".to_string(), |x| {
        if x.abs() >= 1e-3 {
            format!("{x:>+11.5}")
        } else {
            format!("{x:>+11.2e}")
        }
    })
}

fn print_table(r: &ValidateReport, radius: &str) {
    out!(
        "pulley radius {radius}; sim {:.1} s in {} steps at {} Hz",
        r.sim_time_s,
        r.steps,
        r.physics_hz
    );
    out!(
        "{:<9} {:>11} {:>11} {:>11} {:>11} {:>11} {:>8} {:>13}",
        "spreader",
        "analytic",
        "down",
        "up",
        "down-an",
        "up-an",
        "changes",
        "max|dl| [m]"
    );
    for s in &r.spreaders {
        let name = match s.spreader {
            Pulley::D => "D theta1*",
            Pulley::I => "I theta2*",
            _ => "H theta2**",
        };
        out!(
            "{:<9} {:>+11.5} {:>11} {:>11} {:>11} {:>11} {:>8} {:>13.3e}",
            name,
            s.analytic_deg,
            opt(s.emerged_down_deg),
            opt(s.emerged_up_deg),
            opt_e(s.diff_down_deg()),
            opt_e(s.diff_up_deg()),
            format!("{}/{}", s.changes_down, s.changes_up),
            s.max_length_diff_m
        );
    }
    out!(
        "angles in deg; max |l_analytic - l_twin|: A {:.3e} m, B {:.3e} m\nmax tracking error: shoulder {:.4} deg, elbow {:.4} deg; min tension: A {:.2} N, B {:.2} N; slack steps: A {}, B {}",
        r.max_length_diff_m[0],
        r.max_length_diff_m[1],
        r.max_tracking_error_deg[0],
        r.max_tracking_error_deg[1],
        r.min_tension_n[0],
        r.min_tension_n[1],
        r.slack_steps[0],
        r.slack_steps[1]
    );
}

/// Run `lsms validate`.
pub fn run_validate(args: &ValidateArgs) -> Result<(), String> {
    let path = args.urdf.clone().unwrap_or_else(default_urdf_path);
    let model = CraneModel::from_file(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let scenario = args.scenario.scenario().map_err(|e| e.0)?;
    for (name, v) in [
        ("ea-scale", args.ea_scale),
        ("damping-scale", args.damping_scale),
        ("rate", args.rate),
    ]
    .into_iter()
    .chain(args.scenario.physics_hz.map(|hz| ("physics-hz", hz)))
    {
        if !v.is_finite() {
            return Err(format!("--{name} {v} is not a finite number"));
        }
    }
    // Bounds that keep the run's size finite and its physics meaningful.
    if !(0.01..=100.0).contains(&args.rate) {
        return Err(format!("--rate {} must be in [0.01, 100] deg/s", args.rate));
    }

    if !(args.ea_scale > 0.0 && args.ea_scale <= 1e4) {
        return Err(format!(
            "--ea-scale {} must be in (0, 10000]",
            args.ea_scale
        ));
    }
    if !(0.0..=1e4).contains(&args.damping_scale) {
        return Err(format!(
            "--damping-scale {} must be in [0, 10000]",
            args.damping_scale
        ));
    }
    if let Some(r) = args.pulley_radius {
        if !(r.is_finite() && (0.0..=0.2).contains(&r)) {
            return Err(format!(
                "--pulley-radius {r} must be a length in [0, 0.2] m"
            ));
        }
    }
    let opts = ValidateOptions {
        pulley_radius: args.pulley_radius,
        ea_scale: args.ea_scale,
        damping_scale: args.damping_scale,
        rate_deg_s: args.rate,
        payload_kg: scenario.payload_kg,
        gravity: scenario.gravity,
        // Validation's own default (lsms_twin::validate::QUASI_STATIC_HZ for the wrap model, the
        // twin's 2 kHz for the bead chains) unless --physics-hz is given.
        physics_hz: args.scenario.physics_hz,
        model: args.model.into(),
        ..ValidateOptions::default()
    };
    let start = Instant::now();
    let mut shown = false;
    let mut last = 0.0;
    let mut progress = |f: f64| {
        if start.elapsed().as_secs_f64() > 2.0 && f - last >= 0.1 - 1e-9 {
            eprint!("\rvalidate: {:3.0} %", 100.0 * f);
            last = f;
            shown = true;
        }
    };
    let r = match args.cable {
        CableArg::Wrap => match &args.controller_urdf {
            Some(p) => {
                let belief =
                    CraneModel::from_file(p).map_err(|e| format!("{}: {e}", p.display()))?;
                run_validation_believing(&model, &belief, &opts, &mut progress)
            }
            None => run_validation(&model, &opts, &mut progress),
        },
        CableArg::Beads => {
            let mut b = BeadOptions::default();
            if let Some(n) = args.beads {
                b.beads = n;
            }
            run_validation_beads(&model, &opts, b, &mut progress)
        }
    }
    .map_err(|e| e.to_string())?;
    if shown {
        eprintln!("\rvalidate: done in {:.1} s", start.elapsed().as_secs_f64());
    }
    let radius = match args.pulley_radius {
        Some(x) => format!("{x} m (override)"),
        None => {
            let radii: Vec<String> = model
                .cables
                .iter()
                .flat_map(|c| {
                    c.pulleys
                        .iter()
                        .map(|p| format!("{}={}", p.point, p.radius))
                })
                .collect();
            format!("from the URDF ({} m)", radii.join(", "))
        }
    };
    if args.json {
        let mut o = serde_json::Map::new();
        for s in &r.spreaders {
            o.insert(
                s.spreader.to_string(),
                json!({
                    "analytic_deg": s.analytic_deg,
                    "emerged_down_deg": s.emerged_down_deg,
                    "emerged_up_deg": s.emerged_up_deg,
                    "diff_down_deg": s.diff_down_deg(),
                    "diff_up_deg": s.diff_up_deg(),
                    "changes_down": s.changes_down,
                    "changes_up": s.changes_up,
                    "max_length_diff_m": s.max_length_diff_m,
                }),
            );
        }
        o.insert("pulley_radius_m".into(), json!(args.pulley_radius));
        o.insert(
            "cable".into(),
            json!(match args.cable {
                CableArg::Wrap => "wrap",
                CableArg::Beads => "beads",
            }),
        );
        o.insert("max_length_diff_a_m".into(), json!(r.max_length_diff_m[0]));
        o.insert("max_length_diff_b_m".into(), json!(r.max_length_diff_m[1]));
        o.insert(
            "max_tracking_error_deg".into(),
            json!(r.max_tracking_error_deg),
        );
        o.insert("min_tension_n".into(), json!(r.min_tension_n));
        o.insert("slack_steps".into(), json!(r.slack_steps));
        o.insert("sim_time_s".into(), json!(r.sim_time_s));
        o.insert("steps".into(), json!(r.steps));
        o.insert("physics_hz".into(), json!(r.physics_hz));
        o.insert("ea_scale".into(), json!(args.ea_scale));
        o.insert("damping_scale".into(), json!(args.damping_scale));
        out!(
            "{}",
            serde_json::to_string_pretty(&o).map_err(|e| e.to_string())?
        );
    } else {
        print_table(&r, &radius);
    }
    Ok(())
}
