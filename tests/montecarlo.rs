//! `lsms montecarlo`: a study's rows depend on (seed, run) only — not on the number of jobs, the
//! shards, or whether a run is flown alone again; merge refuses missing, truncated and foreign parts;
//! bad input is one line and exit 2. With `LSMS_SLURM_TEST=1` (set by `.ci/run`, which starts a
//! one-node Slurm cluster) a real `sbatch --array` job computes the same table.
mod common;
use common::{assert_bad, lsms};
use lsms_montecarlo::table::read_parquet;
use lsms_montecarlo::RunRow;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A fresh directory for one test.
fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("lsms-mc-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A short trajectory crossing θ1* (about 16 s once time-scaled to the URDF's limits).
fn trajectory(d: &Path) -> String {
    let p = d.join("short.csv");
    std::fs::write(
        &p,
        "theta0_deg,theta1_deg,theta2_deg\n0,0,0\n10,-30,25\n0,0,0\n",
    )
    .unwrap();
    p.display().to_string()
}

fn study(d: &Path, out: &Path, runs: u64, extra: &[&str]) -> (i32, String, String) {
    let traj = trajectory(d);
    let runs = runs.to_string();
    let mut args = vec![
        "montecarlo",
        "--runs",
        &runs,
        "--trajectory",
        &traj,
        "--seed",
        "11",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    lsms(&args)
}

fn rows(path: &Path) -> Vec<RunRow> {
    read_parquet(path).unwrap().1
}

#[test]
fn rows_do_not_depend_on_jobs_shards_or_rerun() {
    let d = dir("det");
    let (one, two, sh) = (d.join("one"), d.join("two"), d.join("sharded"));
    let (c, out, err) = study(&d, &one, 6, &["--jobs", "1"]);
    assert_eq!(c, 0, "{err}");
    assert!(out.contains("p99.73"), "{out}");
    let (c, _, err) = study(&d, &two, 6, &["--jobs", "2"]);
    assert_eq!(c, 0, "{err}");
    let a = rows(&one.join("runs.parquet"));
    assert_eq!(a.len(), 6);
    assert!(
        a.iter().all(|r| r.ok()),
        "{:?}",
        a.iter().map(|r| &r.error).collect::<Vec<_>>()
    );
    // Each run's loop was analysed before it flew: these dispersed L35s are stable, and the growth
    // is ln|z| at the control rate.
    for r in &a {
        let (z, g) = (
            r.values[lsms_montecarlo::run::col::STABILITY_MODULUS],
            r.values[lsms_montecarlo::run::col::STABILITY_GROWTH],
        );
        assert!(z > 0.9 && z < 1.0, "run {}: |z| {z}", r.run);
        assert!(
            (g - 400.0 * z.ln()).abs() < 1e-9 * g.abs().max(1.0),
            "run {}: {g}",
            r.run
        );
    }
    // Runs differ from each other (the dispersions are drawn), and are equal across job counts.
    assert!(a[0] != a[1]);
    assert_eq!(a, rows(&two.join("runs.parquet")));
    for i in 0..3 {
        let (c, out, err) = study(&d, &sh, 6, &["--shard", &format!("{i}/3"), "--jobs", "1"]);
        assert_eq!(c, 0, "{err}");
        assert!(out.trim().ends_with(&format!("part-{i}.parquet")), "{out}");
    }
    let (c, _, err) = lsms(&["montecarlo", "merge", sh.to_str().unwrap()]);
    assert_eq!(c, 0, "{err}");
    assert_eq!(a, rows(&sh.join("runs.parquet")));
    // The CSV holds the same table: every column but the wall time is equal text.
    let strip = |p: &Path| -> Vec<String> {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .map(|l| l.rsplit_once(',').unwrap().0.to_string())
            .collect()
    };
    assert_eq!(strip(&one.join("runs.csv")), strip(&sh.join("runs.csv")));
    for f in ["summary.json", "hist.png", "scatter.png"] {
        assert!(sh.join(f).metadata().unwrap().len() > 100, "{f}");
    }
    // The study names its table format, its law and the law's parameters.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(sh.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["study"]["format"], lsms_montecarlo::table::FORMAT);
    assert_eq!(summary["study"]["law"], "paper");
    assert_eq!(summary["study"]["law_parameters"], "paper");
    // A shard run again reproduces its part.
    let again = d.join("again");
    let (c, _, err) = study(&d, &again, 6, &["--shard", "1/3"]);
    assert_eq!(c, 0, "{err}");
    assert_eq!(
        rows(&again.join("part-1.parquet")),
        rows(&sh.join("part-1.parquet"))
    );
    // Run 4 flown alone, with its recording, gives its row bit for bit.
    let rrd = d.join("run4.rrd");
    let (c, out, err) = study(
        &d,
        &d.join("x"),
        6,
        &["--rerun", "4", "--json", "--rrd", rrd.to_str().unwrap()],
    );
    assert_eq!(c, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let names = lsms_montecarlo::table::columns();
    let r = &a[4];
    assert_eq!(v["run"], 4);
    assert_eq!(v["twin_seed"].as_u64().unwrap(), r.twin_seed);
    assert_eq!(v["slack_steps"].as_u64().unwrap(), r.slack_steps);
    assert_eq!(v["inside_bound"].as_bool().unwrap(), r.inside_bound);
    for (i, x) in r.values.iter().enumerate() {
        let name = &names[lsms_montecarlo::table::FIXED_COLUMNS.len() + i].0;
        if name == "wall_s" {
            continue;
        }
        assert_eq!(v[name].as_f64().unwrap().to_bits(), x.to_bits(), "{name}");
    }
    assert!(rrd.metadata().unwrap().len() > 1000);
}

#[test]
fn merge_names_missing_truncated_and_foreign_parts() {
    let d = dir("merge");
    let sh = d.join("s");
    for i in [0, 2] {
        let (c, _, err) = study(&d, &sh, 3, &["--shard", &format!("{i}/3")]);
        assert_eq!(c, 0, "{err}");
    }
    let s = sh.to_str().unwrap();
    assert_bad(&["montecarlo", "merge", s], "shards 1 of 3 are missing");
    let (_, _, err) = lsms(&["montecarlo", "merge", s]);
    assert!(
        err.contains("--shard 1/3"),
        "the command to run again: {err}"
    );
    assert!(!sh.join("runs.parquet").exists());
    // A truncated part is named.
    let (c, _, err) = study(&d, &sh, 3, &["--shard", "1/3"]);
    assert_eq!(c, 0, "{err}");
    let p2 = sh.join("part-2.parquet");
    let bytes = std::fs::read(&p2).unwrap();
    std::fs::write(&p2, &bytes[..bytes.len() / 2]).unwrap();
    assert_bad(&["montecarlo", "merge", s], "shards 2 of 3");
    assert!(!sh.join("runs.parquet").exists());
    // A part of another study (another seed) is refused.
    let other = d.join("o");
    let traj = trajectory(&d);
    let (c, _, err) = lsms(&[
        "montecarlo",
        "--runs",
        "3",
        "--trajectory",
        &traj,
        "--seed",
        "12",
        "--out",
        other.to_str().unwrap(),
        "--shard",
        "2/3",
    ]);
    assert_eq!(c, 0, "{err}");
    std::fs::copy(other.join("part-2.parquet"), &p2).unwrap();
    assert_bad(&["montecarlo", "merge", s], "another study");
    assert_bad(
        &["montecarlo", "merge", d.join("nothing").to_str().unwrap()],
        "nothing",
    );
}

#[test]
fn bad_input_is_one_line_and_nothing_is_left_half_written() {
    let d = dir("bad");
    let out = d.join("out");
    let o = out.to_str().unwrap();
    let toml = |name: &str, text: &str| {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p.display().to_string()
    };
    let unknown = toml(
        "u.toml",
        "[payload]\nkg = { uniform = [0.0, 35.0] }\nmass = { fixed = 1.0 }\n",
    );
    assert_bad(
        &[
            "montecarlo",
            "--runs",
            "2",
            "--dispersions",
            &unknown,
            "--out",
            o,
        ],
        "mass",
    );
    let neg = toml("n.toml", "[payload]\nkg = { uniform = [-3.0, 35.0] }\n");
    assert_bad(
        &[
            "montecarlo",
            "--runs",
            "2",
            "--dispersions",
            &neg,
            "--out",
            o,
        ],
        "payload.kg",
    );
    let nan = toml(
        "nan.toml",
        "[cables]\nea_scale = { uniform = [nan, 1.0] }\n",
    );
    assert_bad(
        &[
            "montecarlo",
            "--runs",
            "2",
            "--dispersions",
            &nan,
            "--out",
            o,
        ],
        "cables.ea_scale",
    );
    assert_bad(
        &["montecarlo", "--runs", "4", "--shard", "4/4", "--out", o],
        "--shard 4/4",
    );
    assert_bad(
        &["montecarlo", "--runs", "4", "--shard", "x", "--out", o],
        "--shard x",
    );
    assert_bad(&["montecarlo", "--runs", "0", "--out", o], "--runs 0");
    assert_bad(
        &["montecarlo", "--runs", "4", "--rerun", "4", "--out", o],
        "--rerun 4",
    );
    assert_bad(
        &["montecarlo", "--runs", "4", "--jobs", "0", "--out", o],
        "--jobs 0",
    );
    // An output "directory" that is a file.
    let file = toml("f", "");
    let traj = trajectory(&d);
    assert_bad(
        &[
            "montecarlo",
            "--runs",
            "1",
            "--trajectory",
            &traj,
            "--out",
            &file,
        ],
        &file,
    );
    assert!(!out.exists(), "nothing written for refused input");
    // A draw outside a parameter's physical range fails its run with the reason; the study goes on.
    let wide = toml(
        "w.toml",
        "[payload]\nkg = { normal = { mean = 0.0, std = 20.0 } }\n",
    );
    let (c, stdout, err) = lsms(&[
        "montecarlo",
        "--runs",
        "8",
        "--trajectory",
        &traj,
        "--dispersions",
        &wide,
        "--out",
        o,
    ]);
    assert_eq!(c, 0, "{err}");
    let r = rows(&out.join("runs.parquet"));
    let failed: Vec<&RunRow> = r.iter().filter(|r| !r.ok()).collect();
    let flown = r.len() - failed.len();
    assert!(!failed.is_empty() && flown > 0, "{stdout}");
    for f in failed {
        assert!(
            f.error.contains("payload.kg") && f.error.contains("physical range"),
            "{}",
            f.error
        );
        assert!(f.values[lsms_montecarlo::run::col::PAYLOAD].is_nan());
    }
    assert!(stdout.contains("failed run"), "{stdout}");
}

/// The study as a Slurm job array (`deploy/slurm/montecarlo.sbatch`, 4 tasks over 40 runs) and its
/// dependent merge job give the table a local study gives. Needs a Slurm cluster: `.ci/run` starts
/// one and sets LSMS_SLURM_TEST=1; elsewhere the test says it did not run.
#[test]
fn a_slurm_job_array_computes_the_local_table() {
    if std::env::var("LSMS_SLURM_TEST").as_deref() != Ok("1") {
        eprintln!("not run: set LSMS_SLURM_TEST=1 with a Slurm cluster up (.ci/run does)");
        return;
    }
    let d = dir("slurm");
    let (local, cluster) = (d.join("local"), d.join("cluster"));
    let traj = trajectory(&d);
    let (c, _, err) = study(&d, &local, 40, &[]);
    assert_eq!(c, 0, "{err}");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("deploy/slurm/submit.sh");
    let out = Command::new("bash")
        .arg(&script)
        .args([
            "--wait",
            "4",
            "40",
            cluster.to_str().unwrap(),
            "--trajectory",
            &traj,
            "--seed",
            "11",
        ])
        .env("LSMS", env!("CARGO_BIN_EXE_lsms"))
        .current_dir(&d)
        .output()
        .expect("bash runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "submit.sh: {text}");
    for i in 0..4 {
        assert!(
            cluster.join(format!("part-{i}.parquet")).exists(),
            "part {i}: {text}"
        );
    }
    assert_eq!(
        rows(&local.join("runs.parquet")),
        rows(&cluster.join("runs.parquet")),
        "{text}"
    );
}

#[test]
fn the_docs_name_every_column() {
    let doc =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/montecarlo.md"))
            .unwrap();
    for (name, _) in lsms_montecarlo::table::columns() {
        assert!(
            doc.contains(&format!("`{name}`")),
            "docs/montecarlo.md does not name `{name}`"
        );
    }
}

/// With the sheave belief the controller's switches follow the twin's contact (20 mm pulleys) far
/// more closely than with the paper's point pulleys (about 4.5° late at D), run for run.
#[test]
fn a_sheave_belief_switches_with_the_twin() {
    let d = dir("model");
    let lag = |model: &str| -> Vec<f64> {
        let out = d.join(model);
        let (c, _, err) = study(&d, &out, 3, &["--model", model]);
        assert_eq!(c, 0, "{err}");
        rows(&out.join("runs.parquet"))
            .iter()
            .map(|r| r.values[lsms_montecarlo::run::col::SWITCH_LAG])
            .collect()
    };
    let (point, sheave) = (lag("point"), lag("sheave"));
    for (p, s) in point.iter().zip(&sheave) {
        assert!(*p > 3.0 && *s < 1.0, "switch lag point {p}°, sheave {s}°");
    }
}
