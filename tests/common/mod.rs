//! Helpers shared by the command-line tests: run the `lsms` binary, check a refusal, run it with a
//! time limit, and a small deterministic generator for the hostile-input suites.
// Each test crate that includes this module uses only some of its helpers.
#![allow(dead_code)]
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Run `lsms` with `args`: (exit code, stdout, stderr).
pub fn lsms(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_lsms"))
        .args(args)
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// `lsms args` is refused: exit 2, one line on stderr naming `needle`, no panic.
pub fn assert_bad(args: &[&str], needle: &str) {
    let (code, _, err) = lsms(args);
    assert_eq!(code, 2, "{args:?}: {err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    assert!(
        err.contains(needle),
        "{args:?}: '{err}' should name '{needle}'"
    );
    assert!(!err.contains("panicked"));
}

/// How a time-limited run ended: its exit code (`None` when a signal ended it) and its stderr.
pub struct Ended {
    /// The exit code, or `None` if the process was ended by a signal.
    pub code: Option<i32>,
    /// Everything the process wrote on stderr.
    pub stderr: String,
}

/// Run `cmd` with stdin closed, stdout discarded and stderr captured in `err_file` (a file, so that
/// a chatty child never blocks on a full pipe); kill it after `timeout` (then `Err` says so).
pub fn run_bounded(cmd: &mut Command, err_file: &Path, timeout: Duration) -> Result<Ended, String> {
    let err = std::fs::File::create(err_file).map_err(|e| e.to_string())?;
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::from(err))
        .spawn()
        .map_err(|e| e.to_string())?;
    let start = Instant::now();
    loop {
        match child.try_wait().map_err(|e| e.to_string())? {
            Some(status) => {
                let stderr = String::from_utf8_lossy(&std::fs::read(err_file).unwrap_or_default())
                    .into_owned();
                return Ok(Ended {
                    code: status.code(),
                    stderr,
                });
            }
            None if start.elapsed() > timeout => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(format!("hung: killed after {timeout:?}"));
            }
            None => std::thread::sleep(Duration::from_millis(2)),
        }
    }
}

#[path = "../../crates/model/tests/corpus/rng.rs"]
pub mod rng;
#[allow(unused_imports)]
pub use rng::{seed, Rng};
