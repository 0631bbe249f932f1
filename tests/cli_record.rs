//! The recording and figure options of the `lsms` command line (crates/record through the CLI).
use lsms_record::inspect::read_rrd;
use std::path::PathBuf;
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("lsms-record-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn lsms_suite_writes_rrd_and_figures_and_run_records_refusals() {
    let d = scratch("cli");
    let rrd = d.join("suite.rrd");
    let plots = d.join("plots");
    let out = Command::new(env!("CARGO_BIN_EXE_lsms"))
        .args([
            "suite",
            "--test",
            "shoulder",
            "--time-scale",
            "0.02",
            "--plant",
            "analytic",
        ])
        .arg("--rrd")
        .arg(&rrd)
        .arg("--plots")
        .arg(&plots)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(plots.join("fig6_shoulder.png").is_file());
    let recs = read_rrd(&rrd).unwrap();
    assert_eq!(recs.len(), 1);
    assert!(recs[0].entities["plots/angles"].rows > 100);

    // A refused trajectory is logged as an event in `<stem>.failed.rrd`, the command still fails,
    // and an existing file at the target is left as it was.
    let bad = d.join("bad.csv");
    std::fs::write(&bad, "theta0_deg,theta1_deg,theta2_deg\n0,0,0\n0,80,0\n").unwrap();
    let rrd2 = d.join("refused.rrd");
    std::fs::write(&rrd2, b"an older file").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_lsms"))
        .args(["run", "--plant", "analytic", "--trajectory"])
        .arg(&bad)
        .arg("--rrd")
        .arg(&rrd2)
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert_eq!(std::fs::read(&rrd2).unwrap(), b"an older file");
    let leftovers: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    let recs = read_rrd(&d.join("refused.failed.rrd")).unwrap();
    let ev = &recs[0].entities["events"].texts;
    assert!(
        ev.iter().any(|t| t.contains("refused trajectory")),
        "{ev:?}"
    );

    // No sink, no recording: --spawn without a viewer says so in one line and goes on.
    let out = Command::new(env!("CARGO_BIN_EXE_lsms"))
        .args([
            "suite",
            "--test",
            "waist",
            "--time-scale",
            "0.02",
            "--plant",
            "analytic",
            "--spawn",
        ])
        .env("PATH", "/nonexistent")
        .output()
        .unwrap();
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--spawn: no Rerun viewer"), "{err}");
}
