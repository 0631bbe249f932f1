//! Helpers shared by the command-line tests: run the `lsms` binary, and check a refusal.
use std::process::Command;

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
