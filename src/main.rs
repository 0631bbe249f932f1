//! `lsms`: the command line of the LSMS digital twin.

use clap::{Parser, Subcommand, ValueEnum};
use lsms_control::sheave::PulleyRadii;
use lsms_control::{AnalyticModel, Transitions};
use lsms_model::calibrate::calibrate_urdf_text;
use lsms_model::CraneModel;
use std::path::PathBuf;
use std::process::ExitCode;

/// `println!` for the command's output on stdout: a closed pipe (`lsms sweep … | head -1`) ends the
/// program quietly with exit code 0, any other write error (a full device) with one line on stderr
/// and exit code 1.
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::emit(format_args!($($arg)*))
    };
}

mod fly;
mod mission;
mod montecarlo;
mod progress;
mod stability;
mod validate;

/// Write one line of output to stdout; see [`out!`].
pub(crate) fn emit(line: std::fmt::Arguments) {
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    if let Err(e) = writeln!(stdout, "{line}").and_then(|()| stdout.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: writing the output: {e}");
        std::process::exit(i32::from(EXIT_RUNTIME));
    }
}

#[derive(Parser)]
#[command(
    name = "lsms",
    version,
    about = "Digital twin of the LSMS cable-driven cranes and their trajectory-tracking controller",
    after_help = "Exit codes: 0 success; 2 a usage error or bad input (a flag, a file, an output \
path refused before the work starts); 1 a failure while working (a run the twin stopped, an output \
that could not be written, e.g. no space on the device).\n\
Outputs: every output is checked before the work and all are put in place together at the end, or \
none; a regular file is replaced whole, a symbolic link is followed, a device or FIFO is written \
through and never replaced."
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

/// How a command prints its rows on stdout.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Format {
    /// Aligned columns for a person.
    Table,
    /// Comma-separated values with a header row.
    Csv,
}

#[derive(Clone, Copy, ValueEnum)]
enum Joint {
    Shoulder,
    Elbow,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run the paper's test suite (Section IV): Table III, the switch log, position-hold errors.
    Suite(fly::SuiteArgs),
    /// Fly one trajectory file and print its row of Table III.
    Run(fly::RunArgs),
    /// Stability before flight: the linearized sampled closed loop at poses along a trajectory or
    /// over Ω_s (largest |z|, growth rate, cable mode, gain and delay margins).
    Stability(stability::StabilityArgs),
    /// Drive shoulder and elbow across Ω_s in the dynamic twin; compare emerged spreader contact with the analytic transitions.
    Validate(validate::ValidateArgs),
    /// Monte Carlo dispersion analysis: many runs of a test on dispersed cranes against Theorems 1–2.
    Montecarlo(montecarlo::MonteCarloArgs),
    /// Print the derived parameters d_XY, θ_Z, i, r of Assumption 2 and Eq. (13).
    Geometry {
        /// URDF of the crane (default: the built-in LSMS-L35, as `lsms export-urdf` writes it).
        #[arg(long)]
        urdf: Option<PathBuf>,
        /// Machine-readable JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Print the transition angles θ1*, θ2*, θ2** (Eq. 4–12) in degrees.
    Transitions {
        /// URDF of the crane (default: the built-in LSMS-L35, as `lsms export-urdf` writes it).
        #[arg(long)]
        urdf: Option<PathBuf>,
        /// Machine-readable JSON instead of a table.
        #[arg(long)]
        json: bool,
        /// Cable geometry: point pulleys (the paper's Eq. 4–12) or sheaves of the URDF's radii.
        #[arg(long, value_enum, default_value = "point")]
        model: fly::ModelArg,
    },
    /// Sweep one joint and print the cable lengths and configurations (Eq. 2, Tables I–II).
    Sweep {
        /// The joint to sweep.
        #[arg(long, value_enum)]
        joint: Joint,
        /// First angle (deg).
        #[arg(long, allow_hyphen_values = true)]
        from: f64,
        /// Last angle (deg).
        #[arg(long, allow_hyphen_values = true)]
        to: f64,
        /// Step (deg, > 0; at most 10⁶ rows).
        #[arg(long, allow_hyphen_values = true)]
        step: f64,
        /// Shoulder angle held while the elbow is swept (deg).
        #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
        theta1: f64,
        /// Elbow angle held while the shoulder is swept (deg).
        #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
        theta2: f64,
        /// URDF of the crane (default: the built-in LSMS-L35, as `lsms export-urdf` writes it).
        #[arg(long)]
        urdf: Option<PathBuf>,
        /// Pulley radius (m) of the twin's columns instead of the URDF's (0 = point pulleys).
        #[arg(long = "pulley-radius", allow_hyphen_values = true)]
        pulley_radius: Option<f64>,
        /// Cable geometry of the analytic columns: point pulleys, or sheaves of the URDF's radii
        /// (of --pulley-radius when given).
        #[arg(long, value_enum, default_value = "point")]
        model: fly::ModelArg,
        /// Output format on stdout: a table, or CSV: theta1_deg,theta2_deg,l_a_m,l_b_m,config_a,
        /// config_b (analytic model), then twin_l_a_m,twin_l_b_m,contact_d,contact_h,contact_i (the
        /// twin's cable paths, contact as 0/1).
        #[arg(long, value_enum, default_value = "table")]
        format: Format,
    },
    /// The inverse kinematics of the end effector (K, or the hook the crane declares below K in
    /// `<lsms><end_effector>`): both solutions for a target in {G} (m), in degrees, each marked
    /// inside or outside Ω_s.
    Ik {
        /// Target x in {G} (m, north).
        #[arg(allow_hyphen_values = true)]
        x: f64,
        /// Target y in {G} (m, east).
        #[arg(allow_hyphen_values = true)]
        y: f64,
        /// Target z in {G} (m, down: a point below the base has z > 0).
        #[arg(allow_hyphen_values = true)]
        z: f64,
        /// URDF of the crane (default: the built-in LSMS-L35, as `lsms export-urdf` writes it).
        #[arg(long)]
        urdf: Option<PathBuf>,
        /// Machine-readable JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// The workspace of the end effector (K, or the crane's hook below K) inside Ω_s, in the arm's
    /// plane: a grid of poses with their inverse-kinematics branch, as a table of its extent, JSON,
    /// or a PNG figure.
    Workspace {
        /// Samples per joint (2 to 1000; the grid is N × N over θ1 and θ2).
        #[arg(long, default_value_t = 61)]
        n: usize,
        /// Write the figure to FILE (PNG).
        #[arg(long, value_name = "FILE")]
        png: Option<PathBuf>,
        /// URDF of the crane (default: the built-in LSMS-L35, as `lsms export-urdf` writes it).
        #[arg(long)]
        urdf: Option<PathBuf>,
        /// Machine-readable JSON (every sample) instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Fly a pick-and-place mission (TOML: K's start, pads, legs move/lower/pick/lift/carry/place/
    /// dwell) with the paper's law; report K's error per leg and the placement error per place.
    Mission(mission::MissionArgs),
    /// Write the built-in crane's URDF (the LSMS-L35 this program carries) to FILE.
    ExportUrdf {
        /// Where to write it (a file; `-` for stdout).
        file: PathBuf,
    },
    /// Turn spreader struts D, I, H so that the transitions of the controller's model hit measured
    /// angles (given, or from `lsms validate --json`); write a new URDF.
    Calibrate {
        /// Measured θ1* (deg).
        #[arg(
            long = "theta1-star",
            allow_hyphen_values = true,
            required_unless_present = "from_validate"
        )]
        theta1_star: Option<f64>,
        /// Measured θ2* (deg).
        #[arg(
            long = "theta2-star",
            allow_hyphen_values = true,
            required_unless_present = "from_validate"
        )]
        theta2_star: Option<f64>,
        /// Measured θ2** (deg).
        #[arg(
            long = "theta2-star2",
            allow_hyphen_values = true,
            required_unless_present = "from_validate"
        )]
        theta2_star2: Option<f64>,
        /// Take the measured transitions from a `lsms validate --json` report (the mean of the
        /// down and up crossings of D, I, H).
        #[arg(long = "from-validate", value_name = "REPORT.json", conflicts_with_all = ["theta1_star", "theta2_star", "theta2_star2"])]
        from_validate: Option<PathBuf>,
        /// The model whose transitions are fitted: point pulleys or sheaves of the URDF's radii.
        #[arg(long, value_enum, default_value = "point")]
        model: fly::ModelArg,
        /// Where to write the calibrated URDF.
        #[arg(long)]
        out: PathBuf,
        /// URDF to start from (default: the built-in LSMS-L35, as `lsms export-urdf` writes it).
        #[arg(long)]
        urdf: Option<PathBuf>,
    },
}

/// A command-line failure: printed as one line on stderr, with its exit code.
///
/// Its own type rather than `anyhow::Error`: what the command line needs of an error is its class
/// (usage, exit 2, or runtime, exit 1) and one line whose wording the library's `thiserror` types
/// already give, sources included; `anyhow` would carry neither the class nor anything more.
pub(crate) struct Failure {
    /// The one line (without `error: `).
    pub(crate) msg: String,
    /// The exit code: [`EXIT_USAGE`] or [`EXIT_RUNTIME`].
    pub(crate) code: u8,
}

/// Exit code of a usage error or bad input (a flag, a file, an output path refused before work).
pub(crate) const EXIT_USAGE: u8 = 2;
/// Exit code of a failure while working (a run the twin stopped, an output that could not be
/// written).
pub(crate) const EXIT_RUNTIME: u8 = 1;

impl Failure {
    /// A usage error or bad input: exit code 2.
    pub(crate) fn usage(msg: String) -> Self {
        Failure {
            msg,
            code: EXIT_USAGE,
        }
    }
    /// A failure while working: exit code 1.
    pub(crate) fn runtime(msg: String) -> Self {
        Failure {
            msg,
            code: EXIT_RUNTIME,
        }
    }
    /// The same failure with `f` applied to its line.
    pub(crate) fn map(self, f: impl FnOnce(String) -> String) -> Self {
        Failure {
            msg: f(self.msg),
            code: self.code,
        }
    }
}

/// An output error: a path refused before the work is bad input (2), a failed write is a runtime
/// failure (1).
pub(crate) fn output_failure(e: lsms_model::files::OutputError) -> Failure {
    match e.fault {
        lsms_model::files::OutputFault::Argument => Failure::usage(e.to_string()),
        lsms_model::files::OutputFault::Write => Failure::runtime(e.to_string()),
    }
}

impl From<lsms_model::files::OutputError> for Failure {
    fn from(e: lsms_model::files::OutputError) -> Self {
        output_failure(e)
    }
}

/// A failure while working, of any error: exit code 1 (`.map_err(runtime)`).
pub(crate) fn runtime<E: std::fmt::Display>(e: E) -> Failure {
    Failure::runtime(e.to_string())
}

macro_rules! usage_from {
    ($($t:ty),*) => {$(
        impl From<$t> for Failure {
            fn from(e: $t) -> Self {
                Failure::usage(e.to_string())
            }
        }
    )*};
}
// Errors of the inputs (a URDF, a crane without transitions, a Monte Carlo table or study): bad input.
usage_from!(
    String,
    lsms_control::SheaveError,
    lsms_model::ModelError,
    lsms_twin::TwinError,
    lsms_montecarlo::table::TableError,
    lsms_montecarlo::MergeError,
    // A recording that cannot be opened (its --rrd path, --connect, --spawn); a recording that fails
    // while the command works is mapped with `runtime`.
    lsms_record::RecordError,
    lsms_montecarlo::run::StudyError
);

impl From<serde_json::Error> for Failure {
    /// A report that could not be serialized.
    fn from(e: serde_json::Error) -> Self {
        Failure::runtime(e.to_string())
    }
}

/// The crane of `--urdf FILE`, or the built-in crane ([`lsms_model::BUILTIN_URDF`]).
pub(crate) fn load(urdf: &Option<PathBuf>) -> Result<CraneModel, Failure> {
    match urdf {
        Some(path) => CraneModel::from_file(path)
            .map_err(|e| Failure::usage(format!("{}: {e}", path.display()))),
        None => Ok(CraneModel::builtin()),
    }
}

/// The text of `--urdf FILE`, or the built-in crane's, with the name error lines give it.
pub(crate) fn urdf_text(urdf: &Option<PathBuf>) -> Result<(String, String), Failure> {
    match urdf {
        Some(p) => lsms_model::files::read_input(p)
            .map(|t| (p.display().to_string(), t))
            .map_err(|e| Failure::usage(format!("{}: {e}", p.display()))),
        None => Ok((
            "the built-in crane".into(),
            lsms_model::BUILTIN_URDF.to_string(),
        )),
    }
}

fn finite_arg(name: &str, v: f64) -> Result<f64, Failure> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(Failure::usage(format!(
            "--{name} {} is not a finite number",
            lsms_control::short_num(v)
        )))
    }
}

/// Check a command-line angle (deg) against Ω_s.
fn in_envelope(model: &CraneModel, joint: usize, name: &str, deg: f64) -> Result<f64, Failure> {
    finite_arg(name, deg)?;
    let (lo, hi) = (
        model.envelope.theta_min[joint].to_degrees(),
        model.envelope.theta_max[joint].to_degrees(),
    );
    let joint_name = ["waist", "shoulder", "elbow"][joint];
    if deg < lo - 1e-9 || deg > hi + 1e-9 {
        return Err(Failure::usage(format!(
            "--{name} {} deg: the {joint_name} angle is outside the safe envelope [{lo:.2}, {hi:.2}] deg",
            lsms_control::short_num(deg)
        )));
    }
    Ok(deg.to_radians())
}

fn geometry(urdf: &Option<PathBuf>, as_json: bool) -> Result<(), Failure> {
    let model = load(urdf)?;
    let m = model.analytic();
    let s = &m.s;
    let a = &m.act;
    let d = [
        ("d_ac", s.d_ac),
        ("d_bc", s.d_bc),
        ("d_cd", s.d_cd),
        ("d_ce", s.d_ce),
        ("d_cf", s.d_cf),
        ("d_fg", s.d_fg),
        ("d_gh", s.d_gh),
        ("d_gi", s.d_gi),
        ("d_gj", s.d_gj),
        ("d_de", s.d_de),
        ("d_hi", s.d_hi),
        ("d_ij", s.d_ij),
    ];
    let th = [
        ("theta_a", s.theta_a),
        ("theta_b", s.theta_b),
        ("theta_d", s.theta_d),
        ("theta_e", s.theta_e),
        ("theta_f1", s.theta_f1),
        ("theta_f2", s.theta_f2),
        ("theta_h", s.theta_h),
        ("theta_i", s.theta_i),
        ("theta_j", s.theta_j),
    ];
    let act = [
        ("i0", a.i0),
        ("i_a", a.i_a),
        ("i_b", a.i_b),
        ("r_a_m", a.r_a),
        ("r_b_m", a.r_b),
    ];
    if as_json {
        let o = lsms_sim::report::GeometrySummary::of(&model.name, &m);
        out!("{}", serde_json::to_string_pretty(&o)?);
    } else {
        out!("model {}", model.name);
        out!("distances (Assumption 2), m:");
        for (k, v) in d {
            out!("  {k:<10} {v:>10.6}");
        }
        out!("structural angles (Eq. 3), deg:");
        for (k, v) in th {
            out!("  {k:<10} {:>10.4}", v.to_degrees());
        }
        out!("actuation (Eq. 13, 18):");
        for (k, v) in act {
            out!("  {k:<10} {v:>10.6}");
        }
    }
    Ok(())
}

fn transitions(urdf: &Option<PathBuf>, as_json: bool, model: fly::ModelArg) -> Result<(), Failure> {
    let crane = load(urdf)?;
    let t = &match model {
        fly::ModelArg::Point => crane.analytic().tr,
        fly::ModelArg::Sheave => crane.sheave(None)?.tr,
    };
    if as_json {
        let o = lsms_sim::report::TransitionsSummary::of(t);
        out!("{}", serde_json::to_string_pretty(&o)?);
    } else {
        out!("cable  transition  value [deg]  spreader contact");
        out!("A      theta1*     {:>10.4}  D", t.theta1_star.to_degrees());
        out!("B      theta2*     {:>10.4}  I", t.theta2_star.to_degrees());
        out!(
            "B      theta2**    {:>10.4}  H",
            t.theta2_star2.to_degrees()
        );
    }
    Ok(())
}

/// Most rows `lsms sweep` prints.
const MAX_SWEEP_ROWS: f64 = 1e6;

/// `lsms sweep`: Eq. (2) and Tables I–II along one joint, beside the twin's cable paths at each pose.
fn sweep(
    joint: Joint,
    [from, to, step]: [f64; 3],
    [theta1, theta2]: [f64; 2],
    urdf: &Option<PathBuf>,
    pulley_radius: Option<f64>,
    model_arg: fly::ModelArg,
    csv: bool,
) -> Result<(), Failure> {
    let model = load(urdf)?;
    let j = match joint {
        Joint::Shoulder => 1,
        Joint::Elbow => 2,
    };
    in_envelope(&model, j, "from", from)?;
    in_envelope(&model, j, "to", to)?;
    let t1 = in_envelope(&model, 1, "theta1", theta1)?;
    let t2 = in_envelope(&model, 2, "theta2", theta2)?;
    finite_arg("step", step)?;
    let n = lsms_control::short_num;
    if step <= 0.0 {
        return Err(Failure::usage(format!(
            "--step {} must be positive",
            n(step)
        )));
    }
    if (to - from).abs() / step > MAX_SWEEP_ROWS {
        return Err(Failure::usage(format!(
            "--step {}: {} rows; a sweep prints at most {MAX_SWEEP_ROWS} (use a larger step)",
            n(step),
            n(((to - from).abs() / step).round())
        )));
    }
    // `+ 0.0`: a radius of -0 is 0.
    let pulley_radius = pulley_radius.map(|r| r + 0.0);
    if let Some(r) = pulley_radius {
        lsms_sim::validate::check_pulley_radius(r).map_err(|e| Failure::usage(format!("--{e}")))?;
    }
    let m: AnalyticModel = model.analytic();
    let sheave = match model_arg {
        fly::ModelArg::Point => None,
        fly::ModelArg::Sheave => Some(model.sheave(pulley_radius.map(PulleyRadii::uniform))?),
    };
    let mut twin = lsms_twin::Twin::new(
        &model,
        lsms_twin::TwinOptions {
            pulley_radius,
            ..Default::default()
        },
    )
    .map_err(|e| match pulley_radius {
        Some(r) => Failure::usage(format!("--pulley-radius {} m: {e}", n(r))),
        None => Failure::usage(e.to_string()),
    })?;
    let n = ((to - from).abs() / step + 1e-9).floor() as usize;
    let dir = if to >= from { 1.0 } else { -1.0 };
    if csv {
        out!(
            "{}",
            lsms_model::table::csv_line([
                "theta1_deg",
                "theta2_deg",
                "l_a_m",
                "l_b_m",
                "config_a",
                "config_b",
                "twin_l_a_m",
                "twin_l_b_m",
                "contact_d",
                "contact_h",
                "contact_i"
            ])
        );
    } else {
        out!(
            "{:>10} {:>10} {:>10} {:>10} {:>4} {:>4} {:>12} {:>12} {:>3} {:>3} {:>3}",
            "theta1",
            "theta2",
            "l_a [m]",
            "l_b [m]",
            "A",
            "B",
            "twin l_a",
            "twin l_b",
            "D",
            "H",
            "I"
        );
    }
    for k in 0..=n {
        let x = (from + dir * step * k as f64).to_radians();
        let (a1, a2) = if j == 1 { (x, t2) } else { (t1, x) };
        let c = match &sheave {
            Some(sm) => sm.cables(a1, a2),
            None => m.cables(a1, a2),
        };
        twin.set_pose([0.0, a1, a2])?;
        let cs = twin.cable_summary();
        let [la, lb] = cs.length;
        let [cd, ch, ci] = cs.contact.map(u8::from);
        if csv {
            use lsms_model::table::Fixed;
            out!(
                "{}",
                lsms_model::table::csv_line((
                    [Fixed(a1.to_degrees(), 6), Fixed(a2.to_degrees(), 6)],
                    [Fixed(c.a.length, 9), Fixed(c.b.length, 9)],
                    (c.a.config.to_string(), c.b.config.to_string()),
                    [Fixed(la, 9), Fixed(lb, 9)],
                    [cd, ch, ci],
                ))
            );
        } else {
            out!(
                "{:>10.4} {:>10.4} {:>10.6} {:>10.6} {:>4} {:>4} {la:>12.6} {lb:>12.6} {cd:>3} {ch:>3} {ci:>3}",
                a1.to_degrees(),
                a2.to_degrees(),
                c.a.length,
                c.b.length,
                c.a.config,
                c.b.config
            );
        }
    }
    Ok(())
}

/// The measured transitions (deg) of `lsms calibrate`: the three flags, or a validate report's mean
/// crossings of D, I, H.
fn calibrate_targets(
    flags: [Option<f64>; 3],
    report: Option<&std::path::Path>,
) -> Result<[f64; 3], Failure> {
    let Some(path) = report else {
        let mut t = [0.0; 3];
        for ((name, v), slot) in ["theta1-star", "theta2-star", "theta2-star2"]
            .iter()
            .zip(flags)
            .zip(&mut t)
        {
            let v = v.ok_or_else(|| Failure::usage(format!("--{name} is required")))?;
            *slot = finite_arg(name, v)?;
        }
        return Ok(t);
    };
    let at = |m: String| Failure::usage(format!("{}: {m}", path.display()));
    let text = lsms_model::files::read_input(path).map_err(|e| at(e.to_string()))?;
    let report: lsms_sim::report::ValidateSummary =
        serde_json::from_str(&text).map_err(|e| at(format!("not a validate report: {e}")))?;
    let means = report.emerged_transitions().map_err(at)?;
    let mut t = [0.0; 3];
    for ((slot, key), v) in t.iter_mut().zip(["D", "I", "H"]).zip(means) {
        *slot = finite_arg(key, v)?;
    }
    Ok(t)
}

fn calibrate(
    targets_deg: [f64; 3],
    from_flags: bool,
    model: fly::ModelArg,
    out: &std::path::Path,
    urdf: &Option<PathBuf>,
) -> Result<(), Failure> {
    let (label, text) = urdf_text(urdf)?;
    if from_flags {
        let crane = CraneModel::from_urdf_str(&text)
            .map_err(|e| Failure::usage(format!("{label}: {e}")))?;
        let targets = [
            ("theta1-star", "theta1*", 1),
            ("theta2-star", "theta2*", 2),
            ("theta2-star2", "theta2**", 2),
        ];
        for (k, (flag, symbol, joint)) in targets.into_iter().enumerate() {
            let (lo, hi) = (
                crane.envelope.theta_min[joint].to_degrees(),
                crane.envelope.theta_max[joint].to_degrees(),
            );
            let v = targets_deg[k];
            if !(v >= lo - 1e-9 && v <= hi + 1e-9) {
                return Err(Failure::usage(format!(
                    "--{flag} {} deg: the target {symbol} is outside the {} angle's safe envelope [{lo:.2}, {hi:.2}] deg",
                    lsms_control::short_num(v),
                    ["waist", "shoulder", "elbow"][joint]
                )));
            }
        }
    }
    let targets = Transitions {
        theta1_star: targets_deg[0].to_radians(),
        theta2_star: targets_deg[1].to_radians(),
        theta2_star2: targets_deg[2].to_radians(),
    };
    let (new_text, cal) = calibrate_urdf_text(&text, &targets, model.into())?;
    // Read the result back: the file we write must load and hit the targets.
    let crane = CraneModel::from_urdf_str(&new_text)?;
    let check = match model {
        fly::ModelArg::Point => crane.analytic().tr,
        fly::ModelArg::Sheave => crane.sheave(None)?.tr,
    };
    lsms_model::files::write_whole(out, new_text.as_bytes())?;
    out!(
        "turned strut D by {:+.4} deg, I by {:+.4} deg, H by {:+.4} deg; wrote {}",
        cal.phi_d.to_degrees(),
        cal.phi_i.to_degrees(),
        cal.phi_h.to_degrees(),
        out.display()
    );
    out!(
        "transitions now theta1* = {:.4}, theta2* = {:.4}, theta2** = {:.4} deg ({} model)",
        check.theta1_star.to_degrees(),
        check.theta2_star.to_degrees(),
        check.theta2_star2.to_degrees(),
        crate::fly::model_key(model)
    );
    Ok(())
}

/// `lsms ik X Y Z`: both solutions of the end effector's inverse kinematics.
fn ik(target: [f64; 3], urdf: &Option<PathBuf>, as_json: bool) -> Result<(), Failure> {
    for (name, v) in ["x", "y", "z"].into_iter().zip(target) {
        if !v.is_finite() {
            return Err(Failure::usage(format!(
                "{name} = {} is not a finite number",
                lsms_control::short_num(v)
            )));
        }
    }
    let crane = load(urdf)?;
    let ee = crane.end_effector;
    // The end effector at the target is K there less the hook's drop (it hangs plumb below K).
    let p = ee.k_for(nalgebra::Vector3::from(target));
    let sols = lsms_control::ik::inverse_kinematics(&crane.geometry.points, &crane.envelope, p)
        .map_err(|e| {
            Failure::usage(format!(
                "target ({}, {}, {}) m: {e}",
                target[0], target[1], target[2]
            ))
        })?;
    if as_json {
        let o = lsms_sim::report::IkSummary::of(&ee, target, &sols);
        out!("{}", serde_json::to_string_pretty(&o)?);
    } else {
        out!(
            "end effector {} at ({}, {}, {}) m in {{G}}:",
            ee.describe(),
            target[0],
            target[1],
            target[2]
        );
        out!(
            "{:<7} {:>10} {:>10} {:>10}  {:>11}  inside Ω_s",
            "branch",
            "theta0",
            "theta1",
            "theta2",
            "residual"
        );
        for s in &sols {
            let d = s.theta.map(f64::to_degrees);
            out!(
                "{:<7} {:>10.4} {:>10.4} {:>10.4}  {:>9.1e} m  {}",
                format!("{:?}", s.branch).to_lowercase(),
                d[0],
                d[1],
                d[2],
                s.residual_m,
                s.outside
                    .as_deref()
                    .map_or("yes".to_string(), |w| format!("no: {w}"))
            );
        }
    }
    Ok(())
}

/// `lsms workspace`: the set the end effector (K, or the crane's hook below K) reaches inside Ω_s,
/// with its branches.
fn workspace(
    n: usize,
    png: Option<&std::path::Path>,
    urdf: &Option<PathBuf>,
    as_json: bool,
) -> Result<(), Failure> {
    use lsms_control::ik;
    if !(2..=1000).contains(&n) {
        return Err(Failure::usage(format!("--n {n} must be in [2, 1000]")));
    }
    let png = png.map(lsms_model::files::Output::file).transpose()?;
    let crane = load(urdf)?;
    let (p, env) = (&crane.geometry.points, &crane.envelope);
    // K's workspace, lowered by the hook's drop when the end effector hangs below K.
    let drop = crane.end_effector.below_k_m();
    let mut pts = ik::workspace(p, env, n);
    for q in &mut pts {
        q.height_m -= drop;
    }
    let straight = ik::straight_elbow(p);
    let summary = lsms_sim::report::WorkspaceSummary::of(n, straight, &pts);
    if let Some(out) = &png {
        // The image of Ω_s's boundary, and the singular curve where it crosses Ω_s.
        let k = |t1: f64, t2: f64| {
            let q = ik::end_effector(p, &[0.0, t1, t2]);
            (q.x.hypot(q.y), -q.z - drop)
        };
        let (lo, hi) = (
            [env.theta_min[1], env.theta_min[2]],
            [env.theta_max[1], env.theta_max[2]],
        );
        let m = 200;
        let s = |a: f64, b: f64, j: usize| a + (b - a) * j as f64 / m as f64;
        let mut boundary = Vec::new();
        boundary.extend((0..=m).map(|j| k(s(lo[0], hi[0], j), lo[1])));
        boundary.extend((0..=m).map(|j| k(hi[0], s(lo[1], hi[1], j))));
        boundary.extend((0..=m).map(|j| k(s(hi[0], lo[0], j), hi[1])));
        boundary.extend((0..=m).map(|j| k(lo[0], s(hi[1], lo[1], j))));
        let singular: Vec<(f64, f64)> = if (lo[1]..=hi[1]).contains(&straight) {
            (0..=m).map(|j| k(s(lo[0], hi[0], j), straight)).collect()
        } else {
            Vec::new()
        };
        let xy: Vec<(f64, f64)> = pts.iter().map(|q| (q.reach_m, q.height_m)).collect();
        let plus: Vec<bool> = pts.iter().map(|q| q.branch == ik::Branch::Plus).collect();
        let title = format!(
            "{}: where {} reaches inside Ω_s (θ0 = 0)",
            crane.name,
            crane.end_effector.describe()
        );
        let bytes =
            lsms_record::study_figures::workspace_png(&title, &xy, &plus, &boundary, &singular)
                .map_err(runtime)?;
        let mut outputs = lsms_model::files::Outputs::new();
        outputs.write(out, &bytes)?;
        outputs.commit()?;
    }
    if as_json {
        out!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        out!(
            "{} end effector {} inside Ω_s (arm plane, {n} × {n} poses):",
            crane.name,
            crane.end_effector.describe()
        );
        out!(
            "  reach  {:.4} to {:.4} m from the waist axis",
            summary.reach_range_m[0],
            summary.reach_range_m[1]
        );
        out!(
            "  height {:.4} to {:.4} m above the base",
            summary.height_range_m[0],
            summary.height_range_m[1]
        );
        let plus = pts.iter().filter(|q| q.branch == ik::Branch::Plus).count();
        out!(
            "  branches: plus {plus}, minus {} poses; singular (forearm in line with the arm) at theta2 = {:.4} deg",
            pts.len() - plus,
            straight.to_degrees()
        );
        if let Some(out) = &png {
            out!("  figure: {}", out.path().display());
        }
    }
    Ok(())
}

/// `lsms export-urdf FILE`: the built-in crane's URDF, whole (or on stdout for `-`).
fn export_urdf(file: &std::path::Path) -> Result<(), Failure> {
    if file == std::path::Path::new("-") {
        out!("{}", lsms_model::BUILTIN_URDF.trim_end());
        return Ok(());
    }
    lsms_model::files::write_whole(file, lsms_model::BUILTIN_URDF.as_bytes())?;
    eprintln!("wrote the built-in crane to {}", file.display());
    Ok(())
}

/// Parse the command line; a usage error is one line on stderr and exit code 2 (help and version
/// are printed as clap prints them).
fn parse_cli() -> Result<Cli, ExitCode> {
    use clap::error::ErrorKind;
    match Cli::try_parse() {
        Ok(cli) => Ok(cli),
        Err(e) => match e.kind() {
            ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => e.exit(),
            _ => {
                // clap's first paragraph says what is wrong; usage and tips follow a blank line.
                let text = e.render().to_string();
                let first: Vec<&str> = text
                    .lines()
                    .take_while(|l| !l.trim().is_empty())
                    .map(str::trim)
                    .collect();
                let msg = first.join(" ");
                eprintln!(
                    "error: {} (see lsms --help)",
                    msg.strip_prefix("error: ").unwrap_or(&msg)
                );
                Err(ExitCode::from(2))
            }
        },
    }
}

fn main() -> ExitCode {
    let cli = match parse_cli() {
        Ok(c) => c,
        Err(code) => return code,
    };
    let result = match &cli.cmd {
        Cmd::Suite(a) => fly::suite(a),
        Cmd::Run(a) => fly::run(a),
        Cmd::Stability(a) => stability::stability(a),
        Cmd::Validate(a) => validate::run_validate(a).map_err(Failure::usage),
        Cmd::Montecarlo(a) => montecarlo::montecarlo(a),
        Cmd::Mission(a) => mission::mission(a),
        Cmd::Geometry { urdf, json } => geometry(urdf, *json),
        Cmd::ExportUrdf { file } => export_urdf(file),
        Cmd::Workspace { n, png, urdf, json } => workspace(*n, png.as_deref(), urdf, *json),
        Cmd::Ik {
            x,
            y,
            z,
            urdf,
            json,
        } => ik([*x, *y, *z], urdf, *json),
        Cmd::Transitions { urdf, json, model } => transitions(urdf, *json, *model),
        Cmd::Sweep {
            joint,
            from,
            to,
            step,
            theta1,
            theta2,
            urdf,
            pulley_radius,
            model,
            format,
        } => sweep(
            *joint,
            [*from, *to, *step],
            [*theta1, *theta2],
            urdf,
            *pulley_radius,
            *model,
            *format == Format::Csv,
        ),
        Cmd::Calibrate {
            theta1_star,
            theta2_star,
            theta2_star2,
            from_validate,
            model,
            out,
            urdf,
        } => calibrate_targets(
            [*theta1_star, *theta2_star, *theta2_star2],
            from_validate.as_deref(),
        )
        .and_then(|t| calibrate(t, from_validate.is_none(), *model, out, urdf)),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure { msg, code }) => {
            eprintln!("error: {msg}");
            ExitCode::from(code)
        }
    }
}
