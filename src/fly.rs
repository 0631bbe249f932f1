//! `lsms suite` and `lsms run`: the paper's controller flying a plant, with Table III–IV shaped output.

use crate::Failure;
use lsms_control::trajectory::{
    parse_csv, parse_waypoints_csv, Blend, Trajectory, WaypointSet, JOINT_NAMES,
};
use lsms_control::{Controller, Gains};
use lsms_record::{RecordOptions, Session};
use lsms_twin::profile::{
    nominal_model, theorem_bounds, ProfileKind, HARDWARE_EPSILON, THEOREM_MU,
};
use lsms_twin::runner::{
    error_stats, fly, switches, ErrorStats, LoopOptions, Observer, Plant, Run, Tick,
};
use lsms_twin::suite::{held_joints, SuiteTest};
use lsms_twin::{default_urdf_path, CraneModel};
use serde_json::json;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

/// Profile names on the command line.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum ProfileArg {
    /// Exact geometry, point pulleys, stiff cables, ideal motors, exact sensing.
    Ideal,
    /// Pulley radii, elastic cables, motor lag and speed error, friction, noise, geometric tolerance.
    Hardware,
}

impl From<ProfileArg> for ProfileKind {
    fn from(p: ProfileArg) -> Self {
        match p {
            ProfileArg::Ideal => ProfileKind::Ideal,
            ProfileArg::Hardware => ProfileKind::Hardware,
        }
    }
}

/// Which plant the controller flies.
#[derive(Clone, Copy, clap::ValueEnum, PartialEq, Eq)]
pub enum PlantArg {
    /// The physics twin (contact physics).
    Twin,
    /// The analytic joint-rate model of Eq. (18)–(20) (the controller's own model of the world).
    Analytic,
}

/// Which of the paper's tests to run.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum TestArg {
    /// Fig. 5.
    Waist,
    /// Fig. 6.
    Shoulder,
    /// Fig. 7.
    Elbow,
    /// Fig. 8.
    All,
}

/// Options shared by `suite` and `run`.
#[derive(clap::Args)]
pub struct FlyArgs {
    /// Simulation profile.
    #[arg(long, value_enum, default_value = "hardware")]
    pub profile: ProfileArg,
    /// The plant to fly.
    #[arg(long, value_enum, default_value = "twin")]
    pub plant: PlantArg,
    /// Cable model of the twin plant: the wrap model, or bead chains over pulley colliders.
    #[arg(long, value_enum, default_value = "wrap")]
    pub cable: crate::validate::CableArg,
    /// URDF of the crane (default: the built-in assets/lsms.urdf).
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// Machine-readable JSON on stdout instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Write a Rerun recording of the run(s) to FILE (.rrd; open it with `rerun FILE`).
    #[arg(long, value_name = "FILE")]
    pub rrd: Option<PathBuf>,
    /// Start a Rerun viewer, if one is installed, and stream the run(s) to it live.
    #[arg(long)]
    pub spawn: bool,
    /// Stream the run(s) to a running Rerun viewer at ADDR (host:port or rerun+http://host:port/proxy).
    #[arg(long, value_name = "ADDR")]
    pub connect: Option<String>,
}

impl FlyArgs {
    /// The recording sinks these flags ask for.
    fn record_options(&self) -> RecordOptions {
        RecordOptions {
            rrd: self.rrd.clone(),
            spawn: self.spawn,
            connect: self.connect.clone(),
            ..RecordOptions::default()
        }
    }
}

/// `lsms suite` arguments.
#[derive(clap::Args)]
pub struct SuiteArgs {
    /// Run only this test (default: all four).
    #[arg(long, value_enum)]
    pub test: Option<TestArg>,
    /// Write each test's control-tick log to DIR/<test>.csv.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Write PNG figures shaped like Figs. 5–8 to DIR/fig<N>_<test>.png.
    #[arg(long, value_name = "DIR")]
    pub plots: Option<PathBuf>,
    /// Compress the tests' time by this factor (1 = the full tests of a few minutes each).
    #[arg(long, default_value_t = 1.0)]
    pub time_scale: f64,
    #[command(flatten)]
    pub fly: FlyArgs,
}

/// `lsms run` arguments.
#[derive(clap::Args)]
pub struct RunArgs {
    /// Trajectory file: CSV `t,theta0_deg,theta1_deg,theta2_deg[,rates…]`, or waypoints
    /// `theta0_deg,theta1_deg,theta2_deg` (time-scaled to the URDF's limits) with an optional `t` column.
    #[arg(long)]
    pub trajectory: PathBuf,
    /// Write the control-tick log to FILE.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    #[command(flatten)]
    pub fly: FlyArgs,
}

/// The pieces of one flight: model, controller, plant.
struct Setup {
    model: CraneModel,
    controller: Controller,
    kind: ProfileKind,
    plant: PlantArg,
    cable: crate::validate::CableArg,
}

fn setup(a: &FlyArgs) -> Result<Setup, Failure> {
    let path = a.urdf.clone().unwrap_or_else(default_urdf_path);
    let model =
        CraneModel::from_file(&path).map_err(|e| Failure(format!("{}: {e}", path.display())))?;
    let kind: ProfileKind = a.profile.into();
    let eps = match kind {
        ProfileKind::Ideal => 0.0,
        ProfileKind::Hardware => HARDWARE_EPSILON,
    };
    let nominal = nominal_model(&model, eps)?;
    if a.plant == PlantArg::Twin && a.cable == crate::validate::CableArg::Beads {
        eprintln!(
            "warning: the bead-chain cable model is experimental: the controller does not hold the \
crane on it, and it runs at about 0.6x real time (docs/beads.md)"
        );
    }
    Ok(Setup {
        controller: Controller::new(nominal, Gains::PAPER),
        model,
        kind,
        plant: a.plant,
        cable: a.cable,
    })
}

fn make_plant(s: &Setup, theta0: [f64; 3]) -> Result<Box<dyn Plant>, Failure> {
    match s.plant {
        PlantArg::Analytic => Ok(Box::new(lsms_twin::runner::AnalyticPlant::new(
            s.model.analytic(),
            s.model.geometry.points,
            theta0,
            1.0 / 2000.0,
        ))),
        PlantArg::Twin if s.cable == crate::validate::CableArg::Beads => {
            let opts = lsms_twin::profile::twin_options(s.kind, theta0);
            let b = lsms_twin::beads::BeadTwin::new(
                &s.model,
                opts,
                lsms_twin::beads::BeadOptions::default(),
            )
            .map_err(|e| Failure(format!("bead twin: {e}")))?;
            Ok(Box::new(b))
        }
        PlantArg::Twin => crate::twin_plant(&s.model, s.kind, theta0),
    }
}

/// A progress line on stderr while a long run goes, only when stderr is a terminal.
struct Progress {
    label: String,
    t_end: f64,
    next: f64,
    on: bool,
}

impl Observer for Progress {
    fn tick(&mut self, tick: &Tick, _plant: &dyn Plant) {
        if self.on && tick.t >= self.next {
            self.next += self.t_end / 50.0;
            let pct = (100.0 * tick.t / self.t_end).min(100.0);
            eprint!(
                "\r{}: {:5.1}% of {:.0} s simulated",
                self.label, pct, self.t_end
            );
            let _ = std::io::stderr().flush();
        }
    }
}

fn progress(label: &str, t_end: f64) -> Progress {
    Progress {
        label: label.to_string(),
        t_end,
        next: 0.0,
        on: std::io::stderr().is_terminal(),
    }
}

fn finish(p: &Progress) {
    if p.on {
        eprintln!("\r{}: done{:40}", p.label, "");
    }
}

/// Write the control-tick log as CSV.
pub fn write_csv(path: &Path, ticks: &[Tick]) -> Result<(), Failure> {
    let f = std::fs::File::create(path).map_err(|e| Failure(format!("{}: {e}", path.display())))?;
    let mut w = std::io::BufWriter::new(f);
    let io = |e: std::io::Error| Failure(format!("{}: {e}", path.display()));
    writeln!(
        w,
        "t,theta0_deg,theta1_deg,theta2_deg,theta_d0_deg,theta_d1_deg,theta_d2_deg,\
theta_d_dot0_deg_s,theta_d_dot1_deg_s,theta_d_dot2_deg_s,e0_deg,e1_deg,e2_deg,\
omega_c0,omega_ca,omega_cb,omega0,omega_a,omega_b,tension_a_n,tension_b_n,\
config_a,config_b,contact_d,contact_h,contact_i"
    )
    .map_err(io)?;
    for t in ticks {
        let d = |x: [f64; 3]| x.map(f64::to_degrees);
        let (th, td, tdd, e) = (d(t.theta), d(t.theta_d), d(t.theta_d_dot), d(t.e));
        writeln!(
            w,
            "{:.4},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.4},{:.4},{},{},{},{},{}",
            t.t, th[0], th[1], th[2], td[0], td[1], td[2], tdd[0], tdd[1], tdd[2], e[0], e[1], e[2],
            t.omega_c[0], t.omega_c[1], t.omega_c[2], t.omega[0], t.omega[1], t.omega[2],
            t.tension[0], t.tension[1], t.config_a, t.config_b,
            t.contact[0] as u8, t.contact[1] as u8, t.contact[2] as u8
        )
        .map_err(io)?;
    }
    Ok(())
}

fn stats_json(s: &ErrorStats) -> serde_json::Value {
    json!({ "max_deg": s.max_deg, "mean_deg": s.mean_deg, "std_deg": s.std_deg })
}

fn stats_row(title: &str, s: &ErrorStats) -> String {
    format!(
        "{title:<14} {:>7.3} {:>7.3} {:>7.3}  {:>7.3} {:>7.3} {:>7.3}  {:>7.3} {:>7.3} {:>7.3}",
        s.max_deg[0],
        s.max_deg[1],
        s.max_deg[2],
        s.mean_deg[0],
        s.mean_deg[1],
        s.mean_deg[2],
        s.std_deg[0],
        s.std_deg[1],
        s.std_deg[2]
    )
}

const TABLE_HEADER: &str = "test           max|e_i| [deg]            mean|e_i| [deg]           std|e_i| [deg]\n               i=0     i=1     i=2      i=0     i=1     i=2      i=0     i=1     i=2";

/// Two observers fed the same ticks.
struct FanOut<'a>(&'a mut dyn Observer, &'a mut dyn Observer);

impl Observer for FanOut<'_> {
    fn tick(&mut self, tick: &Tick, plant: &dyn Plant) {
        self.0.tick(tick, plant);
        self.1.tick(tick, plant);
    }
}

fn fly_one(
    s: &Setup,
    traj: &Trajectory,
    label: &str,
    session: Option<&Session>,
) -> Result<Run, Failure> {
    let mut plant = make_plant(s, traj.sample(traj.start_time()).theta)?;
    let mut p = progress(label, traj.end_time());
    let mut recorder = match session {
        Some(ses) => Some(ses.recorder(label, &s.model)?),
        None => None,
    };
    let run = match recorder.as_mut() {
        Some(r) => fly(
            plant.as_mut(),
            &s.controller,
            traj,
            &LoopOptions::default(),
            &mut FanOut(&mut p, r),
        ),
        None => fly(
            plant.as_mut(),
            &s.controller,
            traj,
            &LoopOptions::default(),
            &mut p,
        ),
    };
    finish(&p);
    if let Some(r) = recorder {
        r.finish(Some(&run))?;
    }
    Ok(run)
}

/// `lsms suite`.
pub fn suite(a: &SuiteArgs) -> Result<(), Failure> {
    if !(a.time_scale.is_finite() && a.time_scale > 0.0 && a.time_scale <= 1.0) {
        return Err(Failure(format!(
            "--time-scale {} must be in (0, 1]",
            a.time_scale
        )));
    }
    let s = setup(&a.fly)?;
    let session = Session::open(&a.fly.record_options())?;
    let tests: Vec<SuiteTest> = match a.test {
        None => SuiteTest::ALL.to_vec(),
        Some(t) => vec![match t {
            TestArg::Waist => SuiteTest::Waist,
            TestArg::Shoulder => SuiteTest::Shoulder,
            TestArg::Elbow => SuiteTest::Elbow,
            TestArg::All => SuiteTest::All,
        }],
    };
    if let Some(dir) = &a.csv {
        std::fs::create_dir_all(dir).map_err(|e| Failure(format!("{}: {e}", dir.display())))?;
    }
    let mut json_out = serde_json::Map::new();
    let mut rows = Vec::new();
    let mut logs = Vec::new();
    let mut holds = Vec::new();
    let mut bounds = Vec::new();
    for test in tests {
        let traj = match test.trajectory(a.time_scale, &s.model.envelope, &s.model.limits) {
            Ok(t) => t,
            Err(e) => {
                if let Some(ses) = &session {
                    ses.refused(test.key(), &s.model, &e.to_string())?;
                }
                return Err(e.into());
            }
        };
        let run = fly_one(&s, &traj, test.key(), session.as_ref())?;
        if let Some(dir) = &a.plots {
            lsms_record::figures::write_suite_figure(dir, test, &run.ticks)?;
        }
        if let Some(e) = &run.error {
            return Err(Failure(format!("{}: {e}", test.key())));
        }
        let st = error_stats(&run.ticks, traj.start_time());
        if let Some(dir) = &a.csv {
            write_csv(&dir.join(format!("{}.csv", test.key())), &run.ticks)?;
        }
        let sw = switches(&run.ticks);
        let held = held_joints(test);
        let hold: Vec<(usize, f64)> = (0..3)
            .filter(|&j| held[j])
            .map(|j| (j, st.max_deg[j]))
            .collect();
        let mut o = stats_json(&st);
        o["switches"] = json!(sw
            .iter()
            .map(|x| json!({"t": x.t, "cable": x.cable.to_string(), "change": x.change, "believed": x.believed,
                            "theta1_deg": x.theta_deg[0], "theta2_deg": x.theta_deg[1]}))
            .collect::<Vec<_>>());
        o["position_hold_max_deg"] = json!(hold
            .iter()
            .map(|(j, v)| (JOINT_NAMES[*j].to_string(), json!(v)))
            .collect::<serde_json::Map<_, _>>());
        let theta_d_bar = run
            .ticks
            .iter()
            .map(|t| t.theta_d_dot[1].hypot(t.theta_d_dot[2]))
            .fold(0.0, f64::max);
        let (t1, t2) = theorem_bounds(&s.model, &s.controller.model, s.kind, theta_d_bar);
        let measured = [
            run.ticks.iter().map(|t| t.e[0].abs()).fold(0.0, f64::max),
            run.ticks
                .iter()
                .map(|t| t.e[1].hypot(t.e[2]))
                .fold(0.0, f64::max),
        ];
        o["theorems"] = json!({
            "waist_bound_deg": t1.ultimate_bound.to_degrees(),
            "waist_measured_deg": measured[0].to_degrees(),
            "shoulder_elbow_bound_deg": t2.ultimate_bound.to_degrees(),
            "shoulder_elbow_measured_deg": measured[1].to_degrees(),
            "conditions_met": t1.conditions_met && t2.conditions_met && t2.gain_ratio_ok,
        });
        bounds.push((
            test,
            t1.ultimate_bound,
            measured[0],
            t2.ultimate_bound,
            measured[1],
            t2.gain_ratio_ok && t2.conditions_met,
        ));
        json_out.insert(test.key().into(), o);
        rows.push(stats_row(test.title(), &st));
        logs.push((test, sw));
        holds.push((test, hold));
    }
    if let Some(ses) = session {
        ses.close()?;
    }
    if a.fly.json {
        json_out.insert("profile".into(), json!(s.kind.key()));
        println!("{}", serde_json::to_string_pretty(&json_out)?);
        return Ok(());
    }
    println!(
        "LSMS suite, profile {}, plant {}, control at 400 Hz, gains kappa = (1.25, 3.50, 3.50)",
        s.kind.key(),
        match (s.plant, s.cable) {
            (PlantArg::Twin, crate::validate::CableArg::Beads) => "twin (bead-chain cables)",
            (PlantArg::Twin, _) => "twin (wrap cables)",
            _ => "analytic",
        }
    );
    println!("\nTable III: tracking errors |theta_i - theta_di|\n{TABLE_HEADER}");
    for r in rows {
        println!("{r}");
    }
    println!("\nPosition-hold errors (joints whose desired rate is zero), max |e| [deg]:");
    for (test, hold) in &holds {
        let parts: Vec<String> = hold
            .iter()
            .map(|(j, v)| format!("{} {v:.4}", JOINT_NAMES[*j]))
            .collect();
        if !parts.is_empty() {
            println!("  {:<14} {}", test.title(), parts.join(", "));
        }
    }
    println!(
        "\nTheorems 1-2 (Eq. 38, 41; mu = xi = {THEOREM_MU}): ultimate bound vs measured max, deg"
    );
    println!(
        "  {:<14} {:>10} {:>10}   {:>12} {:>12}  conditions",
        "test", "|e0| bound", "measured", "||e|| bound", "measured"
    );
    for (test, b0, m0, b, m, ok) in &bounds {
        println!(
            "  {:<14} {:>10.4} {:>10.4}   {:>12.4} {:>12.4}  {}",
            test.title(),
            b0.to_degrees(),
            m0.to_degrees(),
            b.to_degrees(),
            m.to_degrees(),
            if *ok { "met" } else { "NOT met" }
        );
    }
    println!(
        "\nSwitch log (Table IV in time): believed by the controller vs. contact in the plant"
    );
    for (test, sw) in &logs {
        println!("  {}:", test.title());
        println!(
            "    {:>9}  {:<5} {:<6} {:<10} {:>10} {:>10}",
            "t [s]", "cable", "change", "source", "theta1", "theta2"
        );
        for x in sw {
            println!(
                "    {:>9.3}  {:<5} {:<6} {:<10} {:>10.3} {:>10.3}",
                x.t,
                x.cable,
                x.change,
                if x.believed { "believed" } else { "contact" },
                x.theta_deg[0],
                x.theta_deg[1]
            );
        }
    }
    Ok(())
}

/// Read a trajectory file: a sampled CSV (`t` first) or an untimed waypoint file.
fn read_trajectory(path: &Path, model: &CraneModel) -> Result<Trajectory, Failure> {
    let text =
        std::fs::read_to_string(path).map_err(|e| Failure(format!("{}: {e}", path.display())))?;
    let at =
        |e: lsms_control::trajectory::TrajectoryError| Failure(format!("{}: {e}", path.display()));
    let header = text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))
        .unwrap_or("");
    // Ω_s row by row first, so that an error names the file's line.
    let in_envelope = |angles: &mut dyn Iterator<Item = [f64; 3]>| -> Result<(), Failure> {
        let lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty() && !l.trim().starts_with('#'))
            .skip(1)
            .map(|(n, _)| n + 1);
        for (theta, line) in angles.zip(lines) {
            if let Some(j) = model.envelope.violation(&theta) {
                return Err(Failure(format!(
                    "{}: line {line}: {} angle {:.3} deg is outside the safe envelope [{:.2}, {:.2}] deg",
                    path.display(),
                    JOINT_NAMES[j],
                    theta[j].to_degrees(),
                    model.envelope.theta_min[j].to_degrees(),
                    model.envelope.theta_max[j].to_degrees()
                )));
            }
        }
        Ok(())
    };
    // A file whose first column is time is a sampled trajectory; one of angles only is waypoints.
    let traj = if header.to_ascii_lowercase().starts_with("t,") {
        let rows = parse_csv(&text).map_err(at)?;
        in_envelope(&mut rows.iter().map(|r| r.theta))?;
        Trajectory::from_rows(&rows).map_err(at)?
    } else {
        let set = parse_waypoints_csv(&text).map_err(at)?;
        match &set {
            WaypointSet::Timed(w) => in_envelope(&mut w.iter().map(|w| w.theta))?,
            WaypointSet::Untimed(p) => in_envelope(&mut p.iter().copied())?,
        }
        set.build(&model.limits, Blend::Stop, 0.0).map_err(at)?
    };
    traj.check(&model.envelope, &model.limits).map_err(at)?;
    Ok(traj)
}

/// `lsms run`.
pub fn run(a: &RunArgs) -> Result<(), Failure> {
    let s = setup(&a.fly)?;
    let session = Session::open(&a.fly.record_options())?;
    let traj = match read_trajectory(&a.trajectory, &s.model) {
        Ok(t) => t,
        Err(e) => {
            if let Some(ses) = &session {
                ses.refused("run", &s.model, &e.0)?;
            }
            return Err(e);
        }
    };
    let run = fly_one(&s, &traj, "run", session.as_ref())?;
    if let Some(ses) = session {
        ses.close()?;
    }
    if let Some(path) = &a.csv {
        write_csv(path, &run.ticks)?;
    }
    if let Some(e) = &run.error {
        return Err(Failure(e.clone()));
    }
    let st = error_stats(&run.ticks, traj.start_time());
    if a.fly.json {
        println!("{}", serde_json::to_string_pretty(&stats_json(&st))?);
    } else {
        println!("{TABLE_HEADER}");
        println!("{}", stats_row("run", &st));
    }
    Ok(())
}
