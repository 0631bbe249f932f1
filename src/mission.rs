//! `lsms mission`: fly a pick-and-place mission file ([`lsms_sim::mission`]).

use crate::fly::{fail, finish, progress, tick_csv, ProfileArg};
use crate::{load, runtime, Failure};
use lsms_model::files::{Output, Outputs};
use lsms_record::{RecordOptions, Session};
use lsms_sim::mission::{fly, Mission, MissionError, MissionReport};
use lsms_sim::profile::ProfileKind;
use lsms_sim::runner::{LoopEvent, Observer, Plant, Tick};
use std::path::PathBuf;
use std::sync::Arc;

/// `lsms mission` arguments.
#[derive(clap::Args)]
pub struct MissionArgs {
    /// Mission file (TOML): K's start, the pads, the legs (see examples/missions/).
    pub file: PathBuf,
    /// Controller/twin profile.
    #[arg(long, value_enum, default_value = "hardware")]
    pub profile: ProfileArg,
    /// URDF of the crane (default: the built-in LSMS-L35, as `lsms export-urdf` writes it).
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// Gravity: lunar, mars, earth, or a value in m/s² (0 to 30).
    #[arg(
        long,
        value_name = "G",
        default_value = "lunar",
        allow_hyphen_values = true
    )]
    pub gravity: String,
    /// Seed of the sensor noise and the motors' speed errors.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Fly without the fault supervisor.
    #[arg(long = "no-supervisor")]
    pub no_supervisor: bool,
    /// The control law on the converted joint trajectory: paper (Eq. 23, 24, 27), l1 (with an L1
    /// adaptive augmentation) or integral (with a nonlinear integral term), optionally with
    /// parameters as on `lsms suite --law`; docs/laws.md.
    #[arg(long, value_name = "LAW", default_value = "paper")]
    pub law: String,
    /// Machine-readable JSON report (schema lsms.mission/1) instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Write the control-tick log to FILE (CSV, as `lsms run --csv`).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Write the loads on the structure per control tick to FILE (CSV: the force and moment at the
    /// kingpost's base, the shoulder and the elbow in {G}, and the hook load).
    #[arg(long = "loads-csv", value_name = "FILE")]
    pub loads_csv: Option<PathBuf>,
    /// Write a Rerun recording to FILE (.rrd).
    #[arg(long, value_name = "FILE")]
    pub rrd: Option<PathBuf>,
}

/// The progress line and the recording of the flight.
struct Hooks {
    progress: crate::fly::Progress,
    recorder: Option<lsms_record::Recorder>,
}

impl Observer for Hooks {
    fn tick(&mut self, tick: &Tick, plant: &dyn Plant) {
        self.progress.tick(tick, plant);
        if let Some(r) = self.recorder.as_mut() {
            r.tick(tick, plant);
        }
    }
    fn event(&mut self, event: &LoopEvent, plant: &dyn Plant) {
        if let Some(r) = self.recorder.as_mut() {
            Observer::event(r, event, plant);
        }
    }
}

/// The one line of a refused mission: bad input (2), naming the file.
fn refused(file: &std::path::Path, e: MissionError) -> Failure {
    let f = format!("{}: {e}", file.display());
    match e {
        MissionError::Twin(_) => Failure::runtime(f),
        _ => Failure::usage(f),
    }
}

/// `lsms mission FILE`.
pub fn mission(a: &MissionArgs) -> Result<(), Failure> {
    let gravity = crate::fly::gravity_of(&a.gravity);
    if !(gravity.is_finite() && (0.0..=lsms_sim::spec::MAX_GRAVITY).contains(&gravity)) {
        return Err(Failure::usage(format!(
            "--gravity {}: expected lunar, mars, earth or m/s² in [0, {}]",
            a.gravity,
            lsms_sim::spec::MAX_GRAVITY
        )));
    }
    let law = crate::fly::law_arg(&a.law)?;
    let text = lsms_model::files::read_input(&a.file)
        .map_err(|e| Failure::usage(format!("{}: {e}", a.file.display())))?;
    let crane = Arc::new(load(&a.urdf)?);
    let mission = Mission::from_toml(&text).map_err(|e| refused(&a.file, e))?;
    let profile = ProfileKind::from(a.profile);
    let plan = mission
        .plan(
            &crane,
            gravity,
            lsms_sim::runner::LoopOptions::default().control_hz,
        )
        .map_err(|e| refused(&a.file, e))?;
    let (spec, branch) = plan
        .spec(&crane, profile, a.seed, !a.no_supervisor, law)
        .map_err(|e| refused(&a.file, e))?;
    // Every output is checked before the flight and all are put in place together at the end.
    let csv = a.csv.as_deref().map(Output::file).transpose()?;
    let loads_csv = a.loads_csv.as_deref().map(Output::file).transpose()?;
    let session = Session::open(&RecordOptions {
        rrd: a.rrd.clone(),
        ..RecordOptions::default()
    })?;
    let mut hooks = Hooks {
        progress: progress("mission", spec.path().end_time()),
        recorder: None,
    };
    if let Some(ses) = &session {
        match ses
            .recorder("mission", &crane)
            .and_then(|r| r.log_pads(&plan.terrain).map(|()| r))
        {
            Ok(r) => hooks.recorder = Some(r),
            Err(e) => return Err(fail(session, runtime(e))),
        }
    }
    let log = csv.is_some() || loads_csv.is_some();
    let lsms_sim::mission::MissionRun {
        report,
        flight,
        loads,
    } = match fly(&plan, &spec, branch, &mut hooks, log) {
        Ok(r) => r,
        Err(e) => return Err(fail(session, refused(&a.file, e))),
    };
    finish(&hooks.progress);
    if let Some(r) = hooks.recorder.take() {
        if let Err(e) = r.finish(Some(&flight.run)) {
            return Err(fail(session, runtime(e)));
        }
    }
    if let Some(e) = report.error.as_ref().or(report.held.as_ref()) {
        let f = Failure::runtime(format!("{}: {e}", a.file.display()));
        return Err(fail(session, f));
    }
    let mut outputs = Outputs::new();
    if let Some(out) = &csv {
        outputs.write(out, tick_csv(&flight.run.ticks).as_bytes())?;
    }
    if let Some(out) = &loads_csv {
        outputs.write(out, lsms_sim::mission::loads_csv(&loads).as_bytes())?;
    }
    if let Some(ses) = session {
        ses.close_into(&mut outputs).map_err(runtime)?;
    }
    outputs.commit()?;
    if a.json {
        out!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_report(&report);
    }
    Ok(())
}

/// The report as tables.
fn print_report(r: &MissionReport) {
    out!(
        "mission {:?} on the {} profile, {} branch, law {}: {:.1} s simulated in {:.1} s",
        r.mission,
        r.profile,
        r.branch,
        r.law,
        r.duration_s,
        r.wall_s
    );
    out!(
        "{:>3} {:<6} {:>5} {:>8} {:>8} {:>10} {:>11} {:>10} {:>10} {:>8} {:>10}",
        "leg",
        "kind",
        "line",
        "t0 s",
        "dur s",
        "K max mm",
        "K mean mm",
        "T min N",
        "Ω_s min °",
        "hook N",
        "base N m"
    );
    for (i, l) in r.legs.iter().enumerate() {
        out!(
            "{:>3} {:<6} {:>5} {:>8.2} {:>8.2} {:>10.3} {:>11.3} {:>10.2} {:>10.3} {:>8.2} {:>10.2}",
            i + 1,
            l.kind,
            l.line,
            l.t0_s,
            l.duration_s,
            l.k_error_max_mm,
            l.k_error_mean_mm,
            l.tension_min_n,
            l.omega_s_margin_min_deg,
            l.hook_load_max_n,
            l.base_moment_max_n_m
        );
    }
    out!(
        "largest K error {:.3} mm; largest moment at the kingpost's base {:.2} N m",
        r.k_error_max_mm,
        r.base_moment_max_n_m
    );
    if !r.places.is_empty() {
        out!("\nplaces:");
        for p in &r.places {
            let err = p
                .placement_error_mm
                .map_or("not released".to_string(), |e| {
                    format!(
                        "{e:.2} mm from the target (Theorems 1–2 allow {:.2} mm there)",
                        p.theorem_bound_mm
                    )
                });
            let est = p
                .payload_estimate_kg
                .map_or("no estimate".to_string(), |m| {
                    format!("estimated {m:.2} kg")
                });
            out!(
                "  leg {:>3} on {:<12} {:>6.1} kg ({est}): {err}",
                p.leg,
                format!("{:?}", p.pad),
                p.payload_kg
            );
        }
    }
}
