//! The built-in crane: carried inside the binary (it works from any directory and from a copy of
//! the binary elsewhere), written out by `lsms export-urdf`, and a URDF 1.0 that ROS tools load:
//! `check_urdf` (Debian's liburdfdom-tools, which `.ci/run` installs) accepts it and every URDF the
//! project writes (`calibrate --out`, the family scaler).
mod common;
use common::lsms;
use std::path::{Path, PathBuf};
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("lsms-builtin-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `check_urdf FILE`: its exit status and output.
fn check_urdf(file: &Path) -> (bool, String) {
    let o = Command::new("check_urdf")
        .arg(file)
        .output()
        .unwrap_or_else(|e| panic!("check_urdf is needed (apt-get install liburdfdom-tools): {e}"));
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    (o.status.success(), text)
}

/// Puts the binary at `to`: a hard link when `to` is on the same filesystem (no file is ever open
/// for writing, so no exec can meet a writer), else a copy.
fn place_binary(from: &Path, to: &Path) {
    if std::fs::hard_link(from, to).is_err() {
        std::fs::copy(from, to).unwrap();
    }
}

/// Runs a command whose program was just copied. While the copy's descriptor was open for writing,
/// another test thread may have forked a child (it holds every descriptor until its own exec), and
/// exec then fails with ETXTBSY until that child has exec'd: a bounded retry waits it out.
fn spawn_placed(cmd: &mut Command) -> std::process::Output {
    for _ in 0..100 {
        match cmd.output() {
            Err(e) if e.kind() == std::io::ErrorKind::ExecutableFileBusy => {
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
            r => return r.unwrap(),
        }
    }
    panic!("the placed binary stayed busy (ETXTBSY) for 2 s");
}

#[test]
fn the_binary_carries_its_crane_and_exports_it() {
    let d = scratch("copy");
    // A copy of the binary in a directory with no assets/ above it.
    let bin = d.join("lsms");
    place_binary(Path::new(env!("CARGO_BIN_EXE_lsms")), &bin);
    let run = |args: &[&str]| {
        let o = spawn_placed(Command::new(&bin).current_dir(&d).args(args));
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stdout).into_owned(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let (code, far, err) = run(&["transitions", "--json"]);
    assert_eq!(code, Some(0), "{err}");
    let (_, here, _) = lsms(&["transitions", "--json"]);
    assert_eq!(far, here, "the same crane from anywhere");
    let (code, _, err) = run(&["export-urdf", "crane.urdf"]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(
        std::fs::read_to_string(d.join("crane.urdf")).unwrap(),
        lsms_model::BUILTIN_URDF
    );
    let (code, out, _) = run(&["export-urdf", "-"]);
    assert_eq!(code, Some(0));
    assert_eq!(out.trim_end(), lsms_model::BUILTIN_URDF.trim_end());
    // --urdf overrides it: the exported file, loaded back, is the same crane.
    let (code, again, err) = run(&["transitions", "--json", "--urdf", "crane.urdf"]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(again, here);
    // export-urdf into a directory or a missing one: refused (exit 2) naming the path.
    let (code, _, err) = run(&["export-urdf", "no/such/x.urdf"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("no/such/x.urdf"), "{err}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn check_urdf_accepts_the_builtin_crane_and_every_urdf_the_project_writes() {
    let d = scratch("check");
    let builtin = d.join("builtin.urdf");
    std::fs::write(&builtin, lsms_model::BUILTIN_URDF).unwrap();
    let (ok, text) = check_urdf(&builtin);
    assert!(ok, "{text}");
    assert!(text.contains("robot name is: lsms_l35"), "{text}");
    assert!(text.contains("root Link: base"), "{text}");
    for link in ["kingpost", "arm", "forearm", "point_K"] {
        assert!(text.contains(link), "{link}: {text}");
    }
    // calibrate --out, for each model.
    for model in ["point", "sheave"] {
        let out = d.join(format!("cal-{model}.urdf"));
        let (code, _, err) = lsms(&[
            "calibrate",
            "--theta1-star",
            "-25",
            "--theta2-star",
            "38",
            "--theta2-star2",
            "-30",
            "--model",
            model,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
        let (ok, text) = check_urdf(&out);
        assert!(ok, "calibrate --model {model}: {text}");
    }
    // The family scaler.
    let scaled = lsms_model::family::scale_urdf_text(lsms_model::BUILTIN_URDF, 3.0).unwrap();
    let p = d.join("scaled.urdf");
    std::fs::write(&p, &scaled).unwrap();
    let (ok, text) = check_urdf(&p);
    assert!(ok, "scaled: {text}");
    // A URDF 1.2 file (the form users may still write) is refused by check_urdf, loaded by lsms.
    let v12 = lsms_model::BUILTIN_URDF.replacen("version=\"1.0\">", "version=\"1.2\">", 1);
    let p = d.join("v12.urdf");
    std::fs::write(&p, &v12).unwrap();
    let (ok, text) = check_urdf(&p);
    assert!(!ok, "check_urdf reads only 1.0: {text}");
    let (code, _, err) = lsms(&["transitions", "--urdf", p.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    std::fs::remove_dir_all(&d).unwrap();
}

/// Exit codes: 2 for usage and bad input, documented in `--help` with 1 for a failure while working
/// (exit 1 itself is checked in tests/outputs.rs, on a private full device).
#[test]
fn usage_errors_exit_2_and_help_documents_the_codes() {
    let (code, _, err) = lsms(&["suite", "--no-such-flag"]);
    assert_eq!(code, 2, "{err}");
    let (code, _, err) = lsms(&["run", "--trajectory", "/nonexistent/t.csv"]);
    assert_eq!(code, 2, "{err}");
    let (code, out, _) = lsms(&["--help"]);
    assert_eq!(code, 0);
    assert!(
        out.contains("Exit codes: 0 success; 2 a usage error"),
        "{out}"
    );
    assert!(out.contains("1 a failure while working"), "{out}");
}
