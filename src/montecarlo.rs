//! `lsms montecarlo`: Monte Carlo dispersion analysis of the closed loop on the hardware-profile twin
//! (lsms_montecarlo), locally on all cores, as one shard of a cluster job array, or merged.

use crate::fly::{finish, progress, read_trajectory, TestArg};
use crate::Failure;
use lsms_model::files::{Output, Outputs};
use lsms_model::CraneModel;
use lsms_montecarlo::run::col;
use lsms_montecarlo::table::{csv, parquet_bytes, StudyMeta};
use lsms_montecarlo::{
    merge, run_many, summarize, Dispersions, RunRow, Shard, Study, StudyReference,
};
use lsms_record::study_figures::{histograms_png, scatter_png, HistogramPanel};
use lsms_record::{RecordOptions, Session};
use lsms_sim::reference::SuiteTest;
use lsms_sim::runner::{Observer, Plant, Tick};
use std::path::{Path, PathBuf};

/// `lsms montecarlo` arguments.
#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct MonteCarloArgs {
    #[command(subcommand)]
    pub cmd: Option<MonteCarloCmd>,
    #[command(flatten)]
    pub study: StudyArgs,
}

/// `lsms montecarlo` subcommands.
#[derive(clap::Subcommand)]
pub enum MonteCarloCmd {
    /// Merge the parts DIR/part-I.parquet of a sharded study into DIR/runs.parquet, runs.csv,
    /// summary.json and the figures, exactly as one local study writes them.
    Merge {
        /// The study directory holding the parts.
        dir: PathBuf,
        /// Print the summary as JSON instead of tables.
        #[arg(long)]
        json: bool,
    },
    /// Summarize DIR/runs.parquet again: print the summary, rewrite summary.json and the figures.
    Summary {
        /// The study directory holding runs.parquet.
        dir: PathBuf,
        /// Print the summary as JSON instead of tables.
        #[arg(long)]
        json: bool,
    },
}

/// The flags of a study (and of `--rerun`).
#[derive(clap::Args)]
pub struct StudyArgs {
    /// Number of runs of the study (1 to 2,000,000).
    #[arg(long, default_value_t = 1000, allow_hyphen_values = true)]
    pub runs: u64,
    /// The paper's test every run flies (default: all joints, 180 s).
    #[arg(long, value_enum, conflicts_with = "trajectory")]
    pub test: Option<TestArg>,
    /// A trajectory file every run flies instead of a test (as `lsms run --trajectory`).
    #[arg(long, value_name = "FILE")]
    pub trajectory: Option<PathBuf>,
    /// The cable geometry of the controller's belief: point pulleys (the paper's model) or sheaves
    /// of the nominal URDF's radii.
    #[arg(long, value_enum, default_value = "point")]
    pub model: crate::fly::ModelArg,
    /// Compress the test's time by this factor (0.001 to 1; 1 = the paper's test; for short studies).
    #[arg(long = "time-scale", default_value_t = 1.0, allow_hyphen_values = true)]
    pub time_scale: f64,
    /// Dispersions (TOML; default: the built-in ones of docs/montecarlo.md).
    #[arg(long, value_name = "FILE.toml")]
    pub dispersions: Option<PathBuf>,
    /// Seed of the study: run k depends on (seed, k) only.
    #[arg(long, default_value_t = 1, allow_hyphen_values = true)]
    pub seed: u64,
    /// Output directory.
    #[arg(long, value_name = "DIR", default_value = "montecarlo")]
    pub out: PathBuf,
    /// Worker threads (1 to 1024; default: every core).
    #[arg(long, value_name = "J", allow_hyphen_values = true)]
    pub jobs: Option<usize>,
    /// Compute only shard I of N (a deterministic slice of the runs) into DIR/part-I.parquet.
    #[arg(
        long,
        value_name = "I/N",
        conflicts_with = "rerun",
        allow_hyphen_values = true
    )]
    pub shard: Option<String>,
    /// Fly run K alone again (bit-identical to its row in the study), and print its row.
    #[arg(long, value_name = "K", allow_hyphen_values = true)]
    pub rerun: Option<u64>,
    /// With --rerun: write a Rerun recording of the run to FILE (.rrd).
    #[arg(long, value_name = "FILE", requires = "rerun")]
    pub rrd: Option<PathBuf>,
    /// With --rerun: write the run's figure (as `lsms suite --plots`) to DIR.
    #[arg(long, value_name = "DIR", requires = "rerun")]
    pub plots: Option<PathBuf>,
    /// URDF of the nominal crane (default: the built-in LSMS-L35, as `lsms export-urdf` writes it).
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// Print the summary (or the rerun's row) as JSON instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Fly the study even when the stability analysis finds the nominal loop unstable.
    #[arg(long)]
    pub force: bool,
    /// The control law every run flies: paper, l1 or integral, optionally with parameters (as
    /// `lsms suite --law`).
    #[arg(long, value_name = "LAW", default_value = "paper")]
    pub law: String,
    #[command(flatten)]
    pub estimator: crate::fly::EstimatorArgs,
}

/// Most worker threads.
const MAX_JOBS: usize = 1024;

fn suite_test(t: TestArg) -> SuiteTest {
    match t {
        TestArg::Waist => SuiteTest::Waist,
        TestArg::Shoulder => SuiteTest::Shoulder,
        TestArg::Elbow => SuiteTest::Elbow,
        TestArg::All => SuiteTest::All,
    }
}

/// The study the flags describe, every input checked, and its metadata.
fn study(a: &StudyArgs) -> Result<(Study, StudyMeta), Failure> {
    crate::fly::time_scale(a.time_scale)?;
    let law = crate::fly::law_arg(&a.law)?;
    let estimation = a.estimator.spec()?;
    let (label, text) = crate::urdf_text(&a.urdf)?;
    let crane =
        CraneModel::from_urdf_str(&text).map_err(|e| Failure::usage(format!("{label}: {e}")))?;
    let dispersions = match &a.dispersions {
        Some(p) => {
            let t = lsms_model::files::read_input(p)
                .map_err(|e| Failure::usage(format!("{}: {e}", p.display())))?;
            Dispersions::from_toml(&t)
                .map_err(|e| Failure::usage(format!("{}: {e}", p.display())))?
        }
        None => Dispersions::default(),
    };
    let (trajectory, reference) = match (&a.trajectory, a.test) {
        (Some(p), _) => {
            if a.time_scale != 1.0 {
                return Err(Failure::usage("--time-scale applies to --test only".into()));
            }
            let name = p
                .file_name()
                .map(|n| n.to_string_lossy().to_string())
                .unwrap_or_default();
            (read_trajectory(p, &crane)?, StudyReference::File(name))
        }
        (None, t) => {
            let test = suite_test(t.unwrap_or(TestArg::All));
            let traj = test
                .trajectory(a.time_scale, &crane.envelope, &crane.limits)
                .map_err(|e| Failure::usage(format!("{}: {e}", test.key())))?;
            (
                traj,
                StudyReference::Test {
                    test,
                    time_scale: a.time_scale,
                },
            )
        }
    };
    let s = Study::new(
        crane,
        trajectory,
        reference,
        dispersions,
        a.seed,
        a.runs,
        a.model.into(),
        a.force,
    )?
    .with_loop(law, estimation)?;
    let meta = StudyMeta::of(&s, &text);
    Ok((s, meta))
}

/// The command that computes shard `{I}` of `count` of this study (printed by merge for missing parts).
fn shard_command(a: &StudyArgs, count: u64) -> String {
    let q = |p: &Path| format!("'{}'", p.display().to_string().replace('\'', "'\\''"));
    let mut c = format!(
        "lsms montecarlo --runs {} --seed {} --model {}",
        a.runs,
        a.seed,
        lsms_model::belief::CableGeometry::from(a.model).key()
    );
    match (&a.trajectory, a.test) {
        (Some(p), _) => c += &format!(" --trajectory {}", q(p)),
        (None, t) => {
            c += &format!(" --test {}", suite_test(t.unwrap_or(TestArg::All)).key());
            if a.time_scale != 1.0 {
                c += &format!(" --time-scale {}", a.time_scale);
            }
        }
    }
    if let Some(p) = &a.dispersions {
        c += &format!(" --dispersions {}", q(p));
    }
    if let Some(p) = &a.urdf {
        c += &format!(" --urdf {}", q(p));
    }
    if a.law != "paper" {
        c += &format!(" --law {}", a.law);
    }
    if a.force {
        c += " --force";
    }
    c += &a.estimator.flags();
    c + &format!(" --out {} --shard {{I}}/{count}", q(&a.out))
}

/// `lsms montecarlo`.
pub fn montecarlo(a: &MonteCarloArgs) -> Result<(), Failure> {
    if let Some(MonteCarloCmd::Merge { dir, json }) = &a.cmd {
        let out = Output::dir(dir)?;
        let (meta, rows) = merge(dir)?;
        return finish_study(&out, &meta, &rows, *json);
    }
    if let Some(MonteCarloCmd::Summary { dir, json }) = &a.cmd {
        let (meta, rows) = lsms_montecarlo::table::read_parquet(&dir.join("runs.parquet"))?;
        if meta.shard.is_some() {
            return Err(Failure::usage(format!(
                "{}: runs.parquet is a shard's part; merge the parts first",
                dir.display()
            )));
        }
        return finish_study(&Output::dir(dir)?, &meta, &rows, *json);
    }
    let a = &a.study;
    let jobs = a.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    if jobs == 0 || jobs > MAX_JOBS {
        return Err(Failure::usage(format!(
            "--jobs {jobs} must be in [1, {MAX_JOBS}]"
        )));
    }
    let shard = a
        .shard
        .as_deref()
        .map(|s| Shard::parse(s, a.runs))
        .transpose()?;
    let max_runs = lsms_montecarlo::run::MAX_RUNS;
    if a.runs == 0 || a.runs > max_runs {
        return Err(Failure::usage(format!(
            "--runs {} must be in [1, {max_runs}]",
            a.runs
        )));
    }
    if let Some(k) = a.rerun {
        if k >= a.runs {
            return Err(Failure::usage(format!(
                "--rerun {k}: the study has runs 0 to {}",
                a.runs - 1
            )));
        }
    }
    // The outputs are checked before any work: the study's directory, or --rerun's figure
    // directory (its recording when its session opens).
    let out = match a.rerun {
        None => Some(Output::dir(&a.out)?),
        Some(_) => None,
    };
    let plots = match (&a.plots, &a.trajectory) {
        (None, _) => None,
        (Some(dir), None) => Some(Output::dir(dir)?),
        (Some(_), Some(_)) => {
            return Err(Failure::usage(
                "--plots draws the figure of a --test only".into(),
            ))
        }
    };
    let (study, mut meta) = study(a)?;
    let Some(out) = out else {
        let k = a.rerun.unwrap_or_default();
        return rerun(a, &study, k, plots.as_ref());
    };
    let ids = match shard {
        Some(s) => s.runs(a.runs),
        None => 0..a.runs,
    };
    let label = match shard {
        Some(s) => format!("shard {}/{}", s.index, s.count),
        None => "montecarlo".into(),
    };
    let pb = crate::progress::bar(ids.end - ids.start, &label, "runs");
    let start = std::time::Instant::now();
    let rows = run_many(&study, ids.clone(), jobs, &|done| pb.set_position(done))?;
    pb.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    let sim: f64 = rows.iter().filter(|r| r.ok()).count() as f64
        * (study.trajectory().end_time() - study.trajectory().start_time());
    eprintln!(
        "{label}: {} runs in {wall:.1} s on {jobs} jobs ({:.1} runs/min, {:.1} simulated s per wall s)",
        rows.len(),
        rows.len() as f64 / wall * 60.0,
        sim / wall
    );
    match shard {
        Some(s) => {
            meta.shard = Some([s.index, s.count]);
            meta.shard_command = Some(shard_command(a, s.count));
            let name = lsms_montecarlo::shard::part_name(s.index);
            let bytes = parquet_bytes(&rows, &meta).map_err(Failure::runtime)?;
            let mut outputs = Outputs::new();
            outputs.write_in(&out, &name, &bytes)?;
            outputs.commit()?;
            out!("{}", a.out.join(name).display());
            Ok(())
        }
        None => finish_study(&out, &meta, &rows, a.json),
    }
}

/// Write the study's outputs (table, CSV, summary, figures) into `out`, all or none, and print the
/// summary.
fn finish_study(
    out: &Output,
    meta: &StudyMeta,
    rows: &[RunRow],
    json: bool,
) -> Result<(), Failure> {
    let dir = out.path();
    let summary = summarize(rows);
    let mut outputs = Outputs::new();
    let parquet = parquet_bytes(rows, meta).map_err(Failure::runtime)?;
    outputs.write_in(out, "runs.parquet", &parquet)?;
    outputs.write_in(out, "runs.csv", csv(rows).as_bytes())?;
    let doc = lsms_montecarlo::summary::StudyReport::new(meta, &summary);
    outputs.write_in(
        out,
        "summary.json",
        serde_json::to_string_pretty(&doc)?.as_bytes(),
    )?;
    for (name, png) in figures(meta, rows, &summary)? {
        outputs.write_in(out, name, &png)?;
    }
    outputs.commit()?;
    if json {
        out!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        out!(
            "Monte Carlo study: {} runs of '{}' on the hardware twin, seed {}, {} belief",
            meta.runs,
            meta.reference,
            meta.seed,
            meta.model
        );
        out!("{}", summary.text());
        out!(
            "wrote {0}/runs.parquet, {0}/runs.csv, {0}/summary.json, {0}/hist.png, {0}/scatter.png",
            dir.display()
        );
    }
    Ok(())
}

/// hist.png (max |e_i| per joint with the bounds) and scatter.png (max ‖(e1, e2)‖ against the most
/// influential dispersed parameter): their file names and PNG bytes.
fn figures(
    meta: &StudyMeta,
    rows: &[RunRow],
    s: &lsms_montecarlo::Summary,
) -> Result<[(&'static str, Vec<u8>); 2], Failure> {
    let flown: Vec<&RunRow> = rows.iter().filter(|r| r.ok()).collect();
    let column = |i: usize| -> Vec<f64> { flown.iter().map(|r| r.values[i]).collect() };
    let e: Vec<Vec<f64>> = (0..3).map(|j| column(col::MAX_E + j)).collect();
    let bounds = |sp: &lsms_montecarlo::summary::Spread, which: &str| {
        vec![
            (
                sp.percentiles[0],
                format!("{which}, median {:.3}°", sp.percentiles[0]),
            ),
            (
                flown
                    .iter()
                    .map(|r| {
                        r.values[if which == "Theorem 1" {
                            col::BOUND_E0
                        } else {
                            col::BOUND_E12
                        }]
                    })
                    .fold(f64::INFINITY, f64::min),
                format!("{which}, smallest"),
            ),
        ]
    };
    let panels = [
        HistogramPanel {
            title: "max |e0| [deg]".into(),
            values: &e[0],
            bounds: bounds(&s.bound_e0_deg, "Theorem 1"),
        },
        HistogramPanel {
            title: "max |e1| [deg]".into(),
            values: &e[1],
            bounds: bounds(&s.bound_e12_deg, "Theorem 2"),
        },
        HistogramPanel {
            title: "max |e2| [deg]".into(),
            values: &e[2],
            bounds: bounds(&s.bound_e12_deg, "Theorem 2"),
        },
    ];
    let title = format!(
        "Monte Carlo: {} runs of '{}' (seed {}), {} flew",
        meta.runs, meta.reference, meta.seed, s.flown
    );
    let hist = histograms_png(&title, &panels)?;
    let names = lsms_montecarlo::run::value_columns();
    let top = s
        .influence
        .first()
        .and_then(|i| names.iter().position(|n| n.0 == i.parameter))
        .unwrap_or(col::PAYLOAD);
    let rho = s.influence.first().map(|i| i.rho_e12).unwrap_or(0.0);
    let scatter = scatter_png(
        &format!(
            "max ‖(e1, e2)‖ against {} (Spearman ρ = {rho:+.3})",
            names[top].0
        ),
        &names[top].0,
        "max ‖(e1, e2)‖ [deg]",
        &column(top),
        &column(col::MEASURED_E12),
        Some(&column(col::BOUND_E12)),
    )?;
    Ok([("hist.png", hist), ("scatter.png", scatter)])
}

/// The run's progress line and recording, fed the same ticks.
struct RerunObserver {
    progress: crate::fly::Progress,
    recorder: Option<lsms_record::Recorder>,
}

impl Observer for RerunObserver {
    fn tick(&mut self, tick: &Tick, plant: &dyn Plant) {
        self.progress.tick(tick, plant);
        if let Some(r) = self.recorder.as_mut() {
            r.tick(tick, plant);
        }
    }
}

/// `--rerun K`: fly run k alone with its recording and its figure in `plots` (checked), print its
/// row. Both outputs are put in place together after the run, or neither.
fn rerun(a: &StudyArgs, study: &Study, k: u64, plots: Option<&Output>) -> Result<(), Failure> {
    let plots = match &study.reference {
        StudyReference::Test { test, .. } => plots.map(|d| (d, *test)),
        StudyReference::File(_) => None,
    };
    let session = Session::open(&RecordOptions {
        rrd: a.rrd.clone(),
        ..RecordOptions::default()
    })?;
    let label = format!("run {k}");
    let crane = study.crane_of(k);
    let mut obs = RerunObserver {
        progress: progress(&label, study.trajectory().end_time()),
        recorder: None,
    };
    if let (Some(ses), Ok(c)) = (&session, &crane) {
        obs.recorder = Some(ses.recorder(&label, c).map_err(crate::runtime)?);
    }
    let flight = study.fly(k, &mut obs);
    finish(&obs.progress);
    if let Some(r) = obs.recorder.take() {
        if let Err(e) = r.finish(flight.run.as_ref()) {
            return Err(crate::fly::fail(session, crate::runtime(e)));
        }
    }
    // A failed run writes no figure and replaces no recording (what it recorded is kept apart).
    let failed = if flight.row.error.is_empty() {
        let mut outputs = Outputs::new();
        if let (Some((dir, test)), Some(run)) = (&plots, &flight.run) {
            let (name, png) = lsms_record::figures::suite_figure(*test, &run.ticks)?;
            outputs.write_in(dir, &name, &png)?;
        }
        if let Some(ses) = session {
            ses.close_into(&mut outputs).map_err(crate::runtime)?;
        }
        outputs.commit()?;
        None
    } else {
        Some(crate::fly::fail(
            session,
            Failure::runtime(format!("run {k} failed: {}", flight.row.error)),
        ))
    };
    let row = &flight.row;
    if a.json {
        out!("{}", serde_json::to_string_pretty(row)?);
    } else {
        for (name, v) in row.named_values() {
            out!("{name:<20} {v}");
        }
    }
    match failed {
        Some(e) => Err(e),
        None => Ok(()),
    }
}
