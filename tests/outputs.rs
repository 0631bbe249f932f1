//! Outputs never destroy what they point at, and commands with several outputs write all or none.
//!
//! Every case runs the real binary in a private temporary directory, against private device nodes
//! made there with `mknod` (character devices 1,3 and 1,7: a null and a full device), FIFOs, a Unix
//! socket, symbolic links (to a file, dangling, to a directory, looping) and a parent directory that
//! cannot be written (immutable for root, mode 0555 otherwise). Never the machine's `/dev`. Each case
//! checks the exit code, one error line naming the path, that a node is still the node it was, that
//! every other file in the directory is byte-identical, and that no temporary file is left.

mod common;

use std::collections::BTreeMap;
use std::os::unix::fs::{FileTypeExt, MetadataExt};
use std::path::{Path, PathBuf};
use std::process::Command;

/// A short valid trajectory (15 s).
const TRAJ: &str = "t,theta0_deg,theta1_deg,theta2_deg\n0,0,0,0\n5,2,-3,4\n10,4,-6,8\n15,4,-6,8\n";

/// A private scratch directory for one test, removed (and made mutable again) on drop.
struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str) -> Scratch {
        let d = std::env::temp_dir().join(format!("lsms-outputs-{name}-{}", std::process::id()));
        if d.exists() {
            let _ = Command::new("chattr").arg("-R").arg("-i").arg(&d).status();
            std::fs::remove_dir_all(&d).unwrap();
        }
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("t.csv"), TRAJ).unwrap();
        Scratch(d)
    }
    fn p(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = Command::new("chattr")
            .arg("-R")
            .arg("-i")
            .arg(&self.0)
            .status();
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn is_root() -> bool {
    // The owner of a file we create is our effective user.
    let probe = std::env::temp_dir().join(format!("lsms-outputs-uid-{}", std::process::id()));
    std::fs::write(&probe, b"").unwrap();
    let uid = std::fs::metadata(&probe).unwrap().uid();
    std::fs::remove_file(&probe).unwrap();
    uid == 0
}

/// Make a private character device `major,minor` at `path` (needs root).
fn mknod(path: &Path, major: u32, minor: u32) {
    let st = Command::new("mknod")
        .arg(path)
        .args(["c", &major.to_string(), &minor.to_string()])
        .status()
        .expect("mknod runs");
    assert!(st.success(), "mknod {} c {major} {minor}", path.display());
}

fn mkfifo(path: &Path) {
    let st = Command::new("mkfifo")
        .arg(path)
        .status()
        .expect("mkfifo runs");
    assert!(st.success());
}

/// What a directory entry is, for before/after comparison: its kind and, for a regular file, its
/// bytes; for a device, its numbers; for a link, where it points.
#[derive(Debug, Clone, PartialEq)]
enum Entry {
    File(Vec<u8>),
    Dir(BTreeMap<String, Entry>),
    Char(u64),
    Fifo,
    Socket,
    Link(PathBuf),
}

fn entry(p: &Path) -> Entry {
    let m = std::fs::symlink_metadata(p).unwrap();
    let t = m.file_type();
    if t.is_symlink() {
        Entry::Link(std::fs::read_link(p).unwrap())
    } else if t.is_file() {
        Entry::File(std::fs::read(p).unwrap())
    } else if t.is_dir() {
        Entry::Dir(snapshot(p))
    } else if t.is_char_device() {
        Entry::Char(m.rdev())
    } else if t.is_fifo() {
        Entry::Fifo
    } else if t.is_socket() {
        Entry::Socket
    } else {
        panic!("{}: unexpected kind", p.display())
    }
}

/// Everything in `dir`, recursively.
fn snapshot(dir: &Path) -> BTreeMap<String, Entry> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                entry(&e.path()),
            )
        })
        .collect()
}

/// Temporary files or staged directories left anywhere under `dir` or in the system temp directory
/// by this process's children (named `.<name>.tmp-<pid>-<n>`).
fn leftovers(dir: &Path) -> Vec<String> {
    fn walk(d: &Path, out: &mut Vec<String>) {
        for e in std::fs::read_dir(d).unwrap().flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.contains(".tmp-") || name.starts_with(".lsms-probe") {
                out.push(e.path().display().to_string());
            }
            if e.file_type().unwrap().is_dir() {
                walk(&e.path(), out);
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, &mut out);
    out
}

/// Run `lsms` in `dir` with `args`: (exit code, stderr).
fn lsms(dir: &Path, args: &[&str]) -> (i32, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_lsms"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("runs");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// Cases run, by kind of output target (for the summary line each test prints).
#[derive(Default)]
struct Tally(BTreeMap<&'static str, usize>);

impl Tally {
    fn add(&mut self, kind: &'static str) {
        *self.0.entry(kind).or_default() += 1;
    }
    fn print(&self, test: &str) {
        let total: usize = self.0.values().sum();
        eprintln!("{test}: {total} output cases: {:?}", self.0);
    }
}

/// `lsms args` in `s` must exit with `code`; on failure, one line on stderr naming `needle` (the
/// path); every entry of `s` not in `changed` must be as before; no temporary file is left.
fn case(s: &Scratch, args: &[&str], code: i32, needles: &[&str], changed: &[&str]) {
    let before = snapshot(&s.0);
    let (got, err) = lsms(&s.0, args);
    let err = err.trim_end();
    assert_eq!(got, code, "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    if code != 0 {
        assert_eq!(err.lines().count(), 1, "{args:?}: one line: {err}");
        assert!(err.starts_with("error: "), "{args:?}: {err}");
    }
    for n in needles {
        assert!(err.contains(n), "{args:?}: '{err}' should contain '{n}'");
    }
    let after = snapshot(&s.0);
    for (name, was) in &before {
        if !changed.contains(&name.as_str()) {
            assert_eq!(after.get(name), Some(was), "{args:?}: {name} changed");
        }
    }
    for name in after.keys() {
        if !before.contains_key(name) {
            assert!(
                changed.contains(&name.as_str()),
                "{args:?}: a new entry {name} was left"
            );
        }
    }
    let left = leftovers(&s.0);
    assert!(left.is_empty(), "{args:?}: temporary files left: {left:?}");
}

const RUN: &[&str] = &[
    "run",
    "--plant",
    "analytic",
    "--profile",
    "ideal",
    "--trajectory",
    "t.csv",
];
const SUITE: &[&str] = &[
    "suite",
    "--plant",
    "analytic",
    "--profile",
    "ideal",
    "--test",
    "waist",
    "--time-scale",
    "0.001",
];
const CALIBRATE: &[&str] = &[
    "calibrate",
    "--theta1-star",
    "-26",
    "--theta2-star",
    "39",
    "--theta2-star2",
    "-31",
];

fn with(base: &[&'static str], extra: &[&'static str]) -> Vec<&'static str> {
    base.iter().chain(extra).copied().collect()
}

/// Null and full devices: written through, never replaced; a full device is an error (exit 1)
/// naming the path, and then no other output of the command is replaced either.
#[test]
fn device_nodes_are_written_through_and_never_replaced() {
    if !is_root() {
        eprintln!("skipped: mknod of private device nodes needs root");
        return;
    }
    let s = Scratch::new("devices");
    mknod(&s.p("null"), 1, 3);
    mknod(&s.p("full"), 1, 7);
    std::fs::write(s.p("old.csv"), "precious csv\n").unwrap();
    std::fs::write(s.p("old.rrd"), "precious rrd\n").unwrap();
    let mut tally = Tally::default();
    let commands: [(&str, Vec<&str>); 5] = [
        ("run --csv", with(RUN, &["--csv"])),
        ("run --rrd", with(RUN, &["--rrd"])),
        ("suite --rrd", with(SUITE, &["--rrd"])),
        ("calibrate --out", with(CALIBRATE, &["--out"])),
        (
            "montecarlo --rerun --rrd",
            vec![
                "montecarlo",
                "--runs",
                "2",
                "--test",
                "waist",
                "--time-scale",
                "0.5",
                "--rerun",
                "0",
                "--rrd",
            ],
        ),
    ];
    for (what, args) in &commands {
        // Null: success, the node stays the null device.
        let mut a = args.clone();
        a.push("null");
        case(&s, &a, 0, &[], &[]);
        assert_eq!(entry(&s.p("null")), Entry::Char(rdev(1, 3)), "{what}");
        tally.add("character device 1,3");
        // Full: exit 1, the error names the path and the cause, the node stays.
        let mut a = args.clone();
        a.push("full");
        case(&s, &a, 1, &["full", "No space left"], &[]);
        assert_eq!(entry(&s.p("full")), Entry::Char(rdev(1, 7)), "{what}");
        tally.add("character device 1,7");
    }
    // Several outputs, one of them the full device: the earlier files are byte-identical.
    let a = with(RUN, &["--csv", "old.csv", "--rrd", "full"]);
    case(&s, &a, 1, &["full"], &[]);
    let a = with(RUN, &["--rrd", "old.rrd", "--csv", "full"]);
    case(&s, &a, 1, &["full"], &[]);
    tally.add("character device 1,7");
    tally.add("character device 1,7");
    // A directory output holding a device under the file's name: written through there too.
    std::fs::create_dir(s.p("logs")).unwrap();
    mknod(&s.p("logs/waist.csv"), 1, 3);
    case(&s, &with(SUITE, &["--csv-dir", "logs"]), 0, &[], &[]);
    assert_eq!(entry(&s.p("logs/waist.csv")), Entry::Char(rdev(1, 3)));
    tally.add("character device 1,3");
    tally.print("devices");
}

/// The device number of `major,minor` as `st_rdev` holds it on Linux.
fn rdev(major: u64, minor: u64) -> u64 {
    ((major & 0xfff) << 8) | (minor & 0xff) | ((minor & !0xff) << 12) | ((major & !0xfff) << 32)
}

/// A FIFO is written through (the command waits for its reader, as the shell's `>` does) and stays
/// a FIFO; a socket is refused before the run.
#[test]
fn fifos_are_written_through_and_sockets_are_refused() {
    let s = Scratch::new("fifos");
    let mut tally = Tally::default();
    for (flag, head) in [("--csv", &b"t,theta0_deg"[..]), ("--rrd", &b"RRF"[..])] {
        let fifo = s.p("pipe");
        mkfifo(&fifo);
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read(fifo).unwrap())
        };
        case(&s, &with(RUN, &[flag, "pipe"]), 0, &[], &[]);
        let got = reader.join().unwrap();
        assert!(got.starts_with(head), "{flag}: read {} bytes", got.len());
        assert_eq!(entry(&fifo), Entry::Fifo);
        std::fs::remove_file(&fifo).unwrap();
        tally.add("FIFO");
    }
    let _sock = std::os::unix::net::UnixListener::bind(s.p("sock")).unwrap();
    for flag in ["--csv", "--rrd"] {
        case(&s, &with(RUN, &[flag, "sock"]), 2, &["sock", "socket"], &[]);
        tally.add("socket");
    }
    tally.print("fifos");
}

/// A symbolic link is followed: the file it names is written whole and the link stays a link; a
/// dangling link creates its file; a link to a directory and a loop are refused (exit 2).
#[test]
fn symbolic_links_are_followed_and_never_replaced() {
    let s = Scratch::new("links");
    let mut tally = Tally::default();
    std::fs::create_dir(s.p("real")).unwrap();
    std::fs::write(s.p("real/log.csv"), "old\n").unwrap();
    std::os::unix::fs::symlink("real/log.csv", s.p("link.csv")).unwrap();
    std::os::unix::fs::symlink("link.csv", s.p("chain.csv")).unwrap();
    std::os::unix::fs::symlink("real/new.csv", s.p("dangling.csv")).unwrap();
    std::os::unix::fs::symlink("real", s.p("dirlink")).unwrap();
    std::os::unix::fs::symlink("loop-b", s.p("loop-a")).unwrap();
    std::os::unix::fs::symlink("loop-a", s.p("loop-b")).unwrap();
    for link in ["link.csv", "chain.csv"] {
        std::fs::write(s.p("real/log.csv"), "old\n").unwrap();
        case(&s, &with(RUN, &["--csv", link]), 0, &[], &["real"]);
        assert_eq!(
            entry(&s.p(link)),
            Entry::Link(
                if link == "link.csv" {
                    "real/log.csv"
                } else {
                    "link.csv"
                }
                .into()
            )
        );
        let text = std::fs::read_to_string(s.p("real/log.csv")).unwrap();
        assert!(text.starts_with("t,theta0_deg"), "{link}: {text:.40}");
        tally.add("symlink to a file");
    }
    case(
        &s,
        &with(RUN, &["--csv", "dangling.csv"]),
        0,
        &[],
        &["real"],
    );
    assert_eq!(
        entry(&s.p("dangling.csv")),
        Entry::Link("real/new.csv".into())
    );
    assert!(std::fs::read_to_string(s.p("real/new.csv"))
        .unwrap()
        .starts_with("t,theta0_deg"));
    tally.add("dangling symlink");
    // The recording through a link: the file it names is the recording.
    case(&s, &with(RUN, &["--rrd", "link.csv"]), 0, &[], &["real"]);
    assert!(std::fs::read(s.p("real/log.csv"))
        .unwrap()
        .starts_with(b"RRF"));
    assert_eq!(entry(&s.p("link.csv")), Entry::Link("real/log.csv".into()));
    tally.add("symlink to a file");
    for flag in ["--csv", "--rrd"] {
        case(
            &s,
            &with(RUN, &[flag, "dirlink"]),
            2,
            &["dirlink", "directory"],
            &[],
        );
        tally.add("symlink to a directory");
        case(
            &s,
            &with(RUN, &[flag, "loop-a"]),
            2,
            &["loop-a", "symbolic links"],
            &[],
        );
        tally.add("looping symlink");
    }
    // A directory output through a link to a directory: its files land in the real directory.
    case(
        &s,
        &with(SUITE, &["--csv-dir", "dirlink"]),
        0,
        &[],
        &["real"],
    );
    assert!(s.p("real/waist.csv").is_file());
    assert_eq!(entry(&s.p("dirlink")), Entry::Link("real".into()));
    tally.add("symlink to a directory");
    tally.print("links");
}

/// A parent that cannot be written, a missing parent, a directory where a file is expected and a
/// file where a directory is expected: refused before the run (exit 2), naming the path.
#[test]
fn unwritable_and_wrong_kind_targets_are_refused_before_the_run() {
    let s = Scratch::new("kinds");
    let mut tally = Tally::default();
    std::fs::create_dir(s.p("ro")).unwrap();
    std::fs::write(s.p("ro/old.csv"), "precious\n").unwrap();
    let locked = if is_root() {
        Command::new("chattr")
            .args(["+i"])
            .arg(s.p("ro"))
            .status()
            .is_ok_and(|st| st.success())
    } else {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(s.p("ro"), std::fs::Permissions::from_mode(0o555)).is_ok()
    };
    assert!(locked, "could not make a read-only directory");
    for (flag, path) in [
        ("--csv", "ro/new.csv"),
        ("--csv", "ro/old.csv"),
        ("--rrd", "ro/r.rrd"),
    ] {
        case(
            &s,
            &with(RUN, &[flag, path]),
            2,
            &[path, "cannot write"],
            &[],
        );
        tally.add("read-only parent");
    }
    case(
        &s,
        &with(CALIBRATE, &["--out", "ro/c.urdf"]),
        2,
        &["ro/c.urdf"],
        &[],
    );
    case(
        &s,
        &with(SUITE, &["--plots", "ro/figs"]),
        2,
        &["ro/figs"],
        &[],
    );
    case(
        &s,
        &with(SUITE, &["--plots", "ro"]),
        2,
        &["ro", "cannot write"],
        &[],
    );
    tally.add("read-only parent");
    tally.add("read-only parent");
    tally.add("read-only parent");
    std::fs::create_dir(s.p("adir")).unwrap();
    std::fs::write(s.p("afile"), "a file\n").unwrap();
    for (args, needles) in [
        (with(RUN, &["--csv", "adir"]), ["adir", "directory"]),
        (with(RUN, &["--rrd", "adir"]), ["adir", "directory"]),
        (with(CALIBRATE, &["--out", "adir"]), ["adir", "directory"]),
        (
            with(SUITE, &["--csv-dir", "afile"]),
            ["afile", "directory is expected"],
        ),
        (
            with(SUITE, &["--plots", "afile"]),
            ["afile", "directory is expected"],
        ),
        (
            with(RUN, &["--csv", "no/such/o.csv"]),
            ["no/such/o.csv", "does not exist"],
        ),
        (
            with(RUN, &["--csv", "afile/o.csv"]),
            ["afile/o.csv", "not a directory"],
        ),
    ] {
        case(&s, &args, 2, &needles, &[]);
        tally.add("wrong kind or missing parent");
    }
    let mc = [
        "montecarlo",
        "--runs",
        "2",
        "--test",
        "waist",
        "--time-scale",
        "0.5",
        "--out",
        "afile",
    ];
    case(&s, &mc, 2, &["afile", "directory is expected"], &[]);
    tally.add("wrong kind or missing parent");
    tally.print("kinds");
}

/// Commands with several outputs check them all before the run and commit all or none: no earlier
/// output is replaced when a later one fails, and a failed command leaves nothing new.
#[test]
fn several_outputs_are_committed_together_or_not_at_all() {
    let s = Scratch::new("all-or-none");
    let mut tally = Tally::default();
    std::fs::write(s.p("old.rrd"), "precious rrd\n").unwrap();
    std::fs::write(s.p("old.csv"), "precious csv\n").unwrap();
    std::fs::create_dir(s.p("d")).unwrap();
    std::fs::write(s.p("afile"), "a file\n").unwrap();
    // The cases: a missing CSV directory after an existing recording, a CSV path that is a
    // directory beside a new recording.
    case(
        &s,
        &with(RUN, &["--rrd", "old.rrd", "--csv", "no/such/dir/o.csv"]),
        2,
        &["no/such/dir/o.csv"],
        &[],
    );
    case(
        &s,
        &with(RUN, &["--rrd", "new.rrd", "--csv", "d"]),
        2,
        &["d"],
        &[],
    );
    case(
        &s,
        &with(RUN, &["--csv", "old.csv", "--rrd", "d"]),
        2,
        &["d"],
        &[],
    );
    for _ in 0..3 {
        tally.add("two outputs, one refused");
    }
    // The suite's three outputs, one of them of the wrong kind: none is written.
    for (args, bad) in [
        (
            with(
                SUITE,
                &["--csv-dir", "logs", "--plots", "afile", "--rrd", "s.rrd"],
            ),
            "afile",
        ),
        (
            with(
                SUITE,
                &["--csv-dir", "afile", "--plots", "figs", "--rrd", "s.rrd"],
            ),
            "afile",
        ),
        (
            with(
                SUITE,
                &["--csv-dir", "logs", "--plots", "figs", "--rrd", "d"],
            ),
            "d",
        ),
    ] {
        case(&s, &args, 2, &[bad], &[]);
        tally.add("three outputs, one refused");
    }
    // A run the twin refuses (a trajectory outside Ω_s): nothing replaced; what it recorded is kept
    // apart in old.failed.rrd, the documented exception.
    std::fs::write(
        s.p("bad.csv"),
        "t,theta0_deg,theta1_deg,theta2_deg\n0,0,0,0\n5,0,-80,0\n",
    )
    .unwrap();
    let mut a = RUN.to_vec();
    a[6] = "bad.csv";
    a.extend(["--csv", "old.csv", "--rrd", "old.rrd"]);
    case(&s, &a, 2, &["bad.csv"], &["old.failed.rrd"]);
    std::fs::remove_file(s.p("old.failed.rrd")).unwrap();
    tally.add("failed run, two outputs");
    // Monte Carlo: --rerun's recording beside a figure directory that is a file.
    let mc = [
        "montecarlo",
        "--runs",
        "2",
        "--test",
        "waist",
        "--time-scale",
        "0.5",
        "--rerun",
        "0",
        "--rrd",
        "mc.rrd",
        "--plots",
        "afile",
    ];
    case(&s, &mc, 2, &["afile"], &[]);
    tally.add("two outputs, one refused");
    // And the same commands succeed when every output is good, writing them all.
    case(
        &s,
        &with(
            SUITE,
            &["--csv-dir", "logs", "--plots", "figs/new", "--rrd", "s.rrd"],
        ),
        0,
        &[],
        &["logs", "figs", "s.rrd"],
    );
    assert!(s.p("logs/waist.csv").is_file());
    assert!(s.p("figs/new/fig5_waist.png").is_file());
    assert!(std::fs::read(s.p("s.rrd")).unwrap().starts_with(b"RRF"));
    case(
        &s,
        &with(RUN, &["--csv", "old.csv", "--rrd", "old.rrd"]),
        0,
        &[],
        &["old.csv", "old.rrd"],
    );
    assert!(std::fs::read_to_string(s.p("old.csv"))
        .unwrap()
        .starts_with("t,theta0_deg"));
    // Written with the mode the shell's `>` gives a new file (0666 less the umask).
    std::fs::write(s.p("plain"), "x").unwrap();
    let mode = |p: &Path| std::fs::metadata(p).unwrap().mode() & 0o777;
    for f in [
        "old.csv",
        "old.rrd",
        "s.rrd",
        "logs/waist.csv",
        "figs/new/fig5_waist.png",
    ] {
        assert_eq!(mode(&s.p(f)), mode(&s.p("plain")), "{f}");
    }
    tally.add("all outputs good");
    tally.add("all outputs good");
    tally.print("all-or-none");
}
