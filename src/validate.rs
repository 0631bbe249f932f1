//! `lsms validate`: drive shoulder and elbow slowly across Ω_s in the dynamic twin with the paper's
//! controller and compare where spreader contact emerged with the analytic transitions (issue §6);
//! with `--cable beads`, move the crane along the same sweep as prescribed motion and compare the
//! bead chains' narrow-phase contact with the wrap model's (issue 15).

use crate::fly::CableArg;
use lsms_control::Pulley;
use lsms_model::CraneModel;
use lsms_sim::report::{KinematicSummary, ValidateSummary};
use lsms_sim::validate::{
    run_kinematic_validation, run_validation, run_validation_beads, run_validation_believing,
    KinematicReport, ValidateOptions, ValidateReport, MAX_SPOOL_TENSION,
};
use lsms_twin::beads::BeadOptions;
use std::path::PathBuf;

/// Arguments of `lsms validate`.
#[derive(clap::Args, Debug, Clone)]
pub struct ValidateArgs {
    /// Override all pulley radii (m); 0 gives point pulleys (the paper's model). Default: the URDF's.
    #[arg(long = "pulley-radius", allow_hyphen_values = true)]
    pub pulley_radius: Option<f64>,
    /// Machine-readable JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// URDF of the crane (default: the built-in LSMS-L35, as `lsms export-urdf` writes it).
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// Multiplier of the URDF's cable EA (0.01 to 10000; 100 = the stiff-cable profile).
    #[arg(long = "ea-scale", default_value_t = 100.0, allow_hyphen_values = true)]
    pub ea_scale: f64,
    /// Multiplier of the URDF's cable damping (0 to 10000).
    #[arg(
        long = "damping-scale",
        default_value_t = 1.0,
        allow_hyphen_values = true
    )]
    pub damping_scale: f64,
    /// Mean joint rate of the slow ramp (deg/s, 0.01 to 100).
    #[arg(long, default_value_t = 2.0, allow_hyphen_values = true)]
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
    #[arg(long, allow_hyphen_values = true)]
    pub beads: Option<usize>,
    /// Spool tension (N) of both cables in the kinematic bead validation (default: each cable's
    /// static tension of the wrap model at the start pose).
    #[arg(long, allow_hyphen_values = true)]
    pub tension: Option<f64>,
    /// Bead model only: fly the paper's controller on the bead plant instead of the kinematic
    /// cross-check (experimental: the controller does not hold the crane on it, docs/beads.md).
    #[arg(long = "closed-loop")]
    pub closed_loop: bool,
    /// Kinematic chain validation only: linear damping (1/s) of the beads or rope particles
    /// (default lsms_twin::beads::KINEMATIC_DAMPING).
    #[arg(long = "bead-damping", allow_hyphen_values = true)]
    pub bead_damping: Option<f64>,
}

/// Smallest `--tension` (N) of the kinematic chain validation: a chain held by less hangs slack.
pub const MIN_SPOOL_TENSION: f64 = 1.0;

/// Most `--beads` of the longer cable (lsms_twin::beads refuses more).
pub const MAX_BEADS: usize = 10_000;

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

fn cable_name(c: CableArg) -> &'static str {
    match c {
        CableArg::Wrap => "wrap",
        CableArg::Beads => "beads",
        CableArg::Rope => "rope",
    }
}

fn print_kinematic(r: &KinematicReport, cable: CableArg) {
    let name = cable_name(cable);
    out!(
        "prescribed sweep: {:.1} s in {} steps at {} Hz; spool tension A {:.2} N, B {:.2} N; beads A {}, B {}",
        r.chain.sim_time_s,
        r.chain.steps,
        r.chain.physics_hz,
        r.tension_n[0],
        r.tension_n[1],
        r.beads[0],
        r.beads[1]
    );
    out!(
        "{:<10} {:>10} {:>10} {:>10} {:>10} {:>10} {:>12} {:>12}",
        "spreader",
        "analytic",
        "wrap down",
        "wrap up",
        format!("{name} down"),
        format!("{name} up"),
        "wrap chg",
        format!("{name} chg")
    );
    let o = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:>+10.3}"));
    for (w, c) in r.wrap.spreaders.iter().zip(&r.chain.spreaders) {
        let name = match w.spreader {
            Pulley::D => "D theta1*",
            Pulley::I => "I theta2*",
            _ => "H theta2**",
        };
        out!(
            "{:<10} {:>+10.3} {:>10} {:>10} {:>10} {:>10} {:>12} {:>12}",
            name,
            w.analytic_deg,
            o(w.emerged_down_deg),
            o(w.emerged_up_deg),
            o(c.emerged_down_deg),
            o(c.emerged_up_deg),
            format!("{}/{}", w.changes_down, w.changes_up),
            format!("{}/{}", c.changes_down, c.changes_up)
        );
    }
    let s = &r.stats;
    out!(
        "angles in deg; chain length - wrap path: max A {:.2} mm, B {:.2} mm; tension at the attachment: A {:.2}..{:.2} N (mean {:.2}), B {:.2}..{:.2} N (mean {:.2})",
        1e3 * s.max_length_err[0],
        1e3 * s.max_length_err[1],
        s.tension_range[0][0],
        s.tension_range[0][1],
        s.tension_mean[0],
        s.tension_range[1][0],
        s.tension_range[1][1],
        s.tension_mean[1]
    );
    out!(
        "spool span A {:.3}..{:.3} m, B {:.3}..{:.3} m; steps with B taut and F clear: {}; max |theta - theta_d|: shoulder {:.2e} deg, elbow {:.2e} deg; wall: wrap {:.1} s, {name} {:.1} s",
        s.span_range[0][0],
        s.span_range[0][1],
        s.span_range[1][0],
        s.span_range[1][1],
        s.f_lift_steps,
        r.chain.max_tracking_error_deg[0],
        r.chain.max_tracking_error_deg[1],
        r.wall_s[0],
        r.wall_s[1]
    );
}

/// Run `lsms validate`.
pub fn run_validate(args: &ValidateArgs) -> Result<(), String> {
    let model = crate::load(&args.urdf).map_err(|e| e.msg)?;
    let scenario = args.scenario.scenario().map_err(|e| e.msg)?;
    let n = lsms_control::short_num;
    // The options of the kinematic chain validation apply to it only, whatever their value.
    let chain = args.cable != CableArg::Wrap && !args.closed_loop;
    let shown = |v: Option<f64>| v.map(lsms_control::short_num);
    for (name, given, applies) in [
        (
            "beads",
            args.beads.map(|b| b.to_string()),
            args.cable != CableArg::Wrap,
        ),
        ("tension", shown(args.tension), chain),
        ("bead-damping", shown(args.bead_damping), chain),
    ] {
        if let (Some(v), false) = (given, applies) {
            return Err(format!(
                "--{name} {v}: only the bead or rope validation (--cable beads|rope{}) takes --{name}",
                if name == "beads" { "" } else { ", without --closed-loop" }
            ));
        }
    }
    if let Some(b) = args.beads {
        if !(1..=MAX_BEADS).contains(&b) {
            return Err(format!("--beads {b} must be in [1, {MAX_BEADS}]"));
        }
    }
    if let Some(t) = args.tension {
        if !(t.is_finite() && (MIN_SPOOL_TENSION..=MAX_SPOOL_TENSION).contains(&t)) {
            return Err(format!(
                "--tension {} must be a force in [{MIN_SPOOL_TENSION}, {MAX_SPOOL_TENSION}] N",
                n(t)
            ));
        }
    }
    if let Some(c) = args.bead_damping {
        if !(c.is_finite() && (0.0..=1000.0).contains(&c)) {
            return Err(format!("--bead-damping {} must be in [0, 1000] 1/s", n(c)));
        }
    }
    if args.closed_loop && args.cable != CableArg::Beads {
        return Err("--closed-loop applies to --cable beads only (the wrap model's validation is closed-loop)".into());
    }
    // `+ 0.0`: a radius of -0 is 0.
    let pulley_radius = args.pulley_radius.map(|r| r + 0.0);
    let opts = ValidateOptions {
        pulley_radius,
        ea_scale: args.ea_scale,
        damping_scale: args.damping_scale,
        rate_deg_s: args.rate,
        payload_kg: scenario.payload_kg(),
        gravity: scenario.gravity(),
        // Validation's own default (lsms_sim::validate::QUASI_STATIC_HZ for the wrap model, the
        // twin's 2 kHz for the bead chains) unless --physics-hz is given.
        physics_hz: args.scenario.physics_hz,
        model: args.model.into(),
        ..ValidateOptions::default()
    };
    opts.check().map_err(|e| format!("--{e}"))?;
    let bar = crate::progress::fraction_bar("validate");
    let mut progress = |f: f64| bar.set_position((1000.0 * f.clamp(0.0, 1.0)) as u64);
    if args.cable != CableArg::Wrap && !args.closed_loop {
        let mut b = if args.cable == CableArg::Rope {
            BeadOptions::rope()
        } else {
            BeadOptions::kinematic()
        };
        if let Some(n) = args.beads {
            b.beads = n;
        }
        if let Some(c) = args.bead_damping {
            b.linear_damping = c;
        }
        let r = run_kinematic_validation(
            &model,
            &opts,
            b,
            args.tension.map(|t| [t, t]),
            &mut progress,
        )
        .map_err(|e| e.to_string())?;
        bar.finish_and_clear();
        if args.json {
            out!(
                "{}",
                serde_json::to_string_pretty(&KinematicSummary::of(&r, cable_name(args.cable)))
                    .map_err(|e| e.to_string())?
            );
        } else {
            print_kinematic(&r, args.cable);
        }
        return Ok(());
    }
    let r = match args.cable {
        CableArg::Wrap => match &args.controller_urdf {
            Some(p) => {
                let belief =
                    CraneModel::from_file(p).map_err(|e| format!("{}: {e}", p.display()))?;
                run_validation_believing(&model, &belief, &opts, &mut progress)
            }
            None => run_validation(&model, &opts, &mut progress),
        },
        CableArg::Beads | CableArg::Rope => {
            if args.cable == CableArg::Rope {
                return Err(
                    "--closed-loop: the rope chain runs the kinematic validation only".into(),
                );
            }
            let mut b = BeadOptions::default();
            if let Some(n) = args.beads {
                b.beads = n;
            }
            run_validation_beads(&model, &opts, b, &mut progress)
        }
    }
    .map_err(|e| e.to_string())?;
    bar.finish_and_clear();
    let radius = match pulley_radius {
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
        let o = ValidateSummary::of(
            &r,
            cable_name(args.cable),
            args.ea_scale,
            args.damping_scale,
        );
        out!(
            "{}",
            serde_json::to_string_pretty(&o).map_err(|e| e.to_string())?
        );
    } else {
        print_table(&r, &radius);
    }
    Ok(())
}
