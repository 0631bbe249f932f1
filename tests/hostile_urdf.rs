//! Hostile URDFs: mutations of `assets/lsms.urdf`, one family per class of nonsense the loader must
//! refuse, each run through `lsms geometry --urdf FILE`. Every case must end within a few seconds
//! with exit code 2, one line on stderr naming the element or value at fault, and no panic.
//!
//! Random choices come from one seed, printed (set `HOSTILE_URDF_SEED` to replay another); the
//! number of cases per class is printed at the end (`cargo test --test hostile_urdf -- --nocapture`;
//! with `HOSTILE_URDF_VERBOSE=1` every case and its error line).

mod common;
use common::rng;
#[path = "../crates/model/tests/corpus/mod.rs"]
mod corpus;
use common::run_bounded;
use corpus::Case;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// Longest a case may run (the loader answers in milliseconds).
const TIMEOUT: Duration = Duration::from_secs(5);
/// The default seed of the random mutations.
const DEFAULT_SEED: u64 = 0x1157_2011;

#[derive(Default)]
struct Outcome {
    /// An error line of the class, for the summary.
    example: String,
    panics: usize,
    hangs: usize,
    accepted: usize,
    other: usize,
}

/// A case's exit code and stderr, or why it did not finish.
type RunResult = Result<(i32, String), String>;

fn run_case(bin: &Path, file: &Path, err_file: &Path) -> RunResult {
    let mut cmd = Command::new(bin);
    cmd.args(["geometry", "--urdf"]).arg(file);
    run_bounded(&mut cmd, err_file, TIMEOUT).map(|e| (e.code.unwrap_or(-1), e.stderr))
}

#[test]
fn hostile_urdfs_are_refused_with_one_line_naming_the_fault() {
    let seed = common::seed("HOSTILE_URDF_SEED", DEFAULT_SEED);
    println!("hostile URDF seed: {seed} (set HOSTILE_URDF_SEED to replay another)");
    let reference = std::fs::read_to_string(lsms_model::default_urdf_path()).unwrap();
    let (cases, accepted) = corpus::cases(&reference, seed);

    let dir: PathBuf =
        std::env::temp_dir().join(format!("lsms-hostile-urdf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bin = PathBuf::from(env!("CARGO_BIN_EXE_lsms"));
    let started = Instant::now();

    // Run every case (the hostile ones expecting exit 2, the accepted ones exit 0) on a few threads.
    let all: Vec<(bool, &Case)> = cases
        .iter()
        .map(|c| (true, c))
        .chain(accepted.iter().map(|c| (false, c)))
        .collect();
    let workers = std::thread::available_parallelism().map_or(4, |n| n.get().min(8));
    let results: Vec<(usize, RunResult)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..workers)
            .map(|w| {
                let all = &all;
                let dir = &dir;
                let bin = &bin;
                scope.spawn(move || {
                    let mut out = Vec::new();
                    for k in (w..all.len()).step_by(workers) {
                        let file = dir.join(format!("case{k:04}.urdf"));
                        std::fs::write(&file, &all[k].1.text).unwrap();
                        let err = dir.join(format!("case{k:04}.stderr"));
                        out.push((k, run_case(bin, &file, &err)));
                    }
                    out
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });

    let mut per_class: BTreeMap<&str, (usize, Outcome)> = BTreeMap::new();
    let mut failures = Vec::new();
    for (k, r) in results {
        let (hostile, case) = all[k];
        let entry = per_class.entry(case.class).or_default();
        if hostile {
            entry.0 += 1;
        }
        let o = &mut entry.1;
        match r {
            Err(e) => {
                o.hangs += 1;
                failures.push(format!("[{}] {}: {e}", case.class, case.label));
            }
            Ok((code, err)) => {
                if err.contains("panicked") {
                    o.panics += 1;
                    failures.push(format!("[{}] {}: panic: {err}", case.class, case.label));
                    continue;
                }
                if !hostile {
                    if code != 0 {
                        o.other += 1;
                        failures.push(format!(
                            "[{}] {}: should load, exit {code}: {err}",
                            case.class, case.label
                        ));
                    }
                    continue;
                }
                if code == 0 {
                    o.accepted += 1;
                    failures.push(format!(
                        "[{}] {}: silently accepted (exit 0)",
                        case.class, case.label
                    ));
                    continue;
                }
                if std::env::var_os("HOSTILE_URDF_VERBOSE").is_some() {
                    println!("[{}] {}\n    {}", case.class, case.label, err.trim_end());
                }
                if o.example.is_empty() {
                    o.example = err.trim_end().to_string();
                }
                let lines = err.trim_end().lines().count();
                let missing: Vec<&String> = case
                    .needles
                    .iter()
                    .filter(|n| !err.contains(n.as_str()))
                    .collect();
                if code != 2 || lines != 1 || !err.starts_with("error: ") || !missing.is_empty() {
                    o.other += 1;
                    failures.push(format!(
                        "[{}] {}: exit {code}, {lines} line(s), missing {missing:?}: {}",
                        case.class,
                        case.label,
                        err.trim_end()
                    ));
                }
            }
        }
    }
    let elapsed = started.elapsed();
    println!(
        "hostile URDF cases by class (refused as expected / panics / hangs / accepted / other):"
    );
    let mut total = 0;
    for (class, (n, o)) in &per_class {
        if *n == 0 {
            continue;
        }
        total += n;
        println!(
            "  {class:<14} {n:>4}   panics {} hangs {} accepted {} other {}",
            o.panics, o.hangs, o.accepted, o.other
        );
        println!("      e.g. {}", o.example);
    }
    println!(
        "  total          {total:>4} hostile cases, plus {} that must load; {:.1} s on {workers} threads",
        accepted.len(),
        elapsed.as_secs_f64()
    );
    if failures.is_empty() {
        let _ = std::fs::remove_dir_all(&dir);
    }
    assert!(
        failures.is_empty(),
        "{} failure(s) (files in {}):\n{}",
        failures.len(),
        dir.display(),
        failures.join("\n")
    );
    assert!(total >= 200, "at least 200 hostile cases (have {total})");
}

/// `calibrate` refuses targets outside Ω_s (the transitions it would write) and writes nothing.
#[test]
fn calibrate_refuses_transitions_outside_the_envelope() {
    let dir = std::env::temp_dir().join(format!("lsms-hostile-cal-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("cal.urdf");
    let bin = env!("CARGO_BIN_EXE_lsms");
    // Shoulder limits ±40°, elbow ±45° in the reference.
    for (targets, needle) in [
        (["60", "37", "-30"], "theta1*"),
        (["-40", "37", "-30"], "theta1*"),
        (["-25", "50", "-30"], "theta2*"),
        (["-25", "37", "-90"], "theta2**"),
        (["-25", "37", "1e300"], "theta2**"),
    ] {
        let o = Command::new(bin)
            .args(["calibrate", "--theta1-star", targets[0], "--theta2-star"])
            .args([targets[1], "--theta2-star2", targets[2], "--out"])
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{targets:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(
            err.contains(needle) && err.contains("outside"),
            "{targets:?}: {err}"
        );
        assert!(!err.contains("panicked"));
        assert!(!out.exists(), "nothing written for {targets:?}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
