//! Hostile input other than the URDF (tests/hostile_urdf.rs has that): trajectory files
//! (`lsms run --trajectory`, `lsms montecarlo --trajectory`), dispersion files
//! (`lsms montecarlo --dispersions`), mission files (`lsms mission`) and every numeric
//! command-line flag of every subcommand.
//! Cases are mutations of valid inputs, grouped in classes. Every hostile case must end within
//! [`TIMEOUT`] with exit code 2, exactly one line on stderr naming the input (the file and its line,
//! or the flag and its value), no panic, and leave every output file given to it (pre-existing, with
//! known bytes) as it was, with no new file beside them.
//!
//! Random choices come from one seed, printed (set `HOSTILE_CLI_SEED` to replay another); the
//! number of cases per class is printed at the end (`cargo test --test hostile_cli -- --nocapture`;
//! with `HOSTILE_CLI_VERBOSE=1` every case and its error line; `HOSTILE_CLI_BIN=PATH` runs the
//! cases against another build of `lsms`).

mod common;
use common::{run_bounded, Rng};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// Longest a case may run before it counts as a hang (a refusal takes milliseconds).
const TIMEOUT: Duration = Duration::from_secs(20);
/// The default seed of the random mutations.
const DEFAULT_SEED: u64 = 0x1157_C011;

// ---------------------------------------------------------------------------------------------
// Cases.
// ---------------------------------------------------------------------------------------------

/// The input file a case gives the program.
#[derive(Clone)]
enum Input {
    /// No input file.
    None,
    /// A regular file with these bytes, called `name`.
    Bytes(&'static str, Vec<u8>),
    /// A directory where the file should be.
    Dir,
    /// A FIFO with no writer (opening it for reading would block).
    Fifo,
    /// A path that does not exist.
    Missing,
    /// A sparse regular file of this many bytes (larger than the input limit).
    Sparse(u64),
}

struct Case {
    class: &'static str,
    label: String,
    /// Arguments; `{in}` is replaced by the input's path and `{out}` by the case's output directory.
    args: Vec<String>,
    input: Input,
    /// Strings the error line must all contain.
    needles: Vec<String>,
    /// Strings of which the error line must contain at least one (when not empty).
    any: Vec<String>,
    /// The refused recording `out.failed.rrd` may be left (a trajectory refused by `run --rrd` is
    /// recorded by design, README "Recordings and figures").
    failed_rrd_ok: bool,
}

impl Case {
    fn new(class: &'static str, label: String, args: Vec<String>, input: Input) -> Case {
        Case {
            class,
            label,
            args,
            input,
            needles: vec![],
            any: vec![],
            failed_rrd_ok: false,
        }
    }
    fn needle(mut self, n: impl Into<String>) -> Case {
        self.needles.push(n.into());
        self
    }
}

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

// ---------------------------------------------------------------------------------------------
// Trajectory files.
// ---------------------------------------------------------------------------------------------

/// A valid sampled table (lines 3–6 are data).
const TRAJ: &str = "# hostile-input base trajectory\n\
t,theta0_deg,theta1_deg,theta2_deg\n\
0,0,0,0\n\
5,2,-3,4\n\
10,4,-6,8\n\
15,4,-6,8\n";

/// A valid untimed waypoint list (lines 2–4 are data).
const WAYPOINTS: &str = "theta0_deg,theta1_deg,theta2_deg\n0,0,0\n2,-3,4\n4,-6,8\n";

/// Tokens that no number parser may accept (Rust's f64 accepts `inf`, `nan`, `+1`, `.5`, `5.`, `1e5`;
/// the CSV reader unquotes a field, so `"1"` is the number 1 and a quoted token is junk by its content).
const JUNK: &[&str] = &[
    "abc", "1.2.3", "0x10", "1e", "e5", "--1", "+-1", "1_000", "½", "∞", "١", "1 2", "0,5x", "- 1",
    "1e+", "NaNa", "\u{0}", "\"1x\"", "1;2", "#1",
];

/// The command that reads trajectory case `k` (alternating plants, some as a Monte Carlo study).
fn traj_args(k: usize) -> Vec<String> {
    match k % 4 {
        0 | 2 => strings(&[
            "run",
            "--plant",
            "analytic",
            "--profile",
            "ideal",
            "--trajectory",
            "{in}",
            "--csv",
            "{out}/out.csv",
            "--rrd",
            "{out}/out.rrd",
        ]),
        1 => strings(&[
            "run",
            "--trajectory",
            "{in}",
            "--csv",
            "{out}/out.csv",
            "--rrd",
            "{out}/out.rrd",
        ]),
        _ => strings(&[
            "montecarlo",
            "--trajectory",
            "{in}",
            "--runs",
            "1",
            "--jobs",
            "1",
            "--out",
            "{out}/mc",
        ]),
    }
}

fn traj_case(class: &'static str, label: String, text: Vec<u8>, out: &mut Vec<Case>) -> usize {
    let k = out.len();
    let args = traj_args(k);
    let mut c = Case::new(class, label, args, Input::Bytes("traj.csv", text)).needle("traj.csv");
    c.failed_rrd_ok = true;
    out.push(c);
    out.len() - 1
}

/// Split a CSV text into lines of tokens.
fn rows(text: &str) -> Vec<Vec<String>> {
    text.lines()
        .map(|l| l.split(',').map(String::from).collect())
        .collect()
}

fn join(rows: &[Vec<String>]) -> String {
    rows.iter().map(|r| r.join(",") + "\n").collect()
}

/// Data lines (0-based index into `rows`) of a base text: not the header, not comments.
fn data_lines(base: &str) -> Vec<usize> {
    let header = base
        .lines()
        .position(|l| !l.starts_with('#'))
        .expect("a header");
    (header + 1..base.lines().count()).collect()
}

fn trajectories(rng: &mut Rng, out: &mut Vec<Case>) {
    for (name, base, timed) in [("table", TRAJ, true), ("waypoints", WAYPOINTS, false)] {
        let r = rows(base);
        let data = data_lines(base);
        let header = data[0] - 1;
        // Tokens: delete, duplicate or insert one; the row has the wrong number of columns.
        for _ in 0..14 {
            let line = *rng.pick(&data);
            let mut m = r.clone();
            let at = rng.below(m[line].len());
            let what = match rng.below(3) {
                0 => {
                    m[line].remove(at);
                    "deleted"
                }
                1 => {
                    let t = m[line][at].clone();
                    m[line].insert(at, t);
                    "duplicated"
                }
                _ => {
                    m[line].insert(at, format!("{}", rng.below(90)));
                    "inserted"
                }
            };
            let k = traj_case(
                "traj-token",
                format!("{name}: token {at} of line {} {what}", line + 1),
                join(&m).into_bytes(),
                out,
            );
            out[k].needles.push(format!("line {}", line + 1));
        }
        // Tokens swapped between the header and a data row: the header is unknown.
        for _ in 0..4 {
            let line = *rng.pick(&data);
            let mut m = r.clone();
            let at = rng.below(m[header].len());
            let tmp = m[header][at].clone();
            m[header][at] = m[line][at].clone();
            m[line][at] = tmp;
            let k = traj_case(
                "traj-token",
                format!(
                    "{name}: token {at} swapped between the header and line {}",
                    line + 1
                ),
                join(&m).into_bytes(),
                out,
            );
            out[k].needles.push(format!("line {}", header + 1));
        }
        // The header deleted or duplicated.
        let mut m = r.clone();
        m.remove(header);
        let k = traj_case(
            "traj-token",
            format!("{name}: header deleted"),
            join(&m).into_bytes(),
            out,
        );
        out[k].needles.push("header".into());
        let mut m = r.clone();
        m.insert(header, r[header].clone());
        let k = traj_case(
            "traj-token",
            format!("{name}: header duplicated"),
            join(&m).into_bytes(),
            out,
        );
        out[k].needles.push(format!("line {}", header + 2));
        if timed {
            // Two rows' times swapped, a row duplicated: time does not increase.
            for (a, b) in [(0, 1), (1, 3), (0, 3), (2, 3)] {
                let mut m = r.clone();
                let (la, lb) = (data[a], data[b]);
                let tmp = m[la][0].clone();
                m[la][0] = m[lb][0].clone();
                m[lb][0] = tmp;
                let k = traj_case(
                    "traj-time",
                    format!("{name}: times of lines {} and {} swapped", la + 1, lb + 1),
                    join(&m).into_bytes(),
                    out,
                );
                out[k].any.extend(strings(&["line "]));
            }
            for &line in &data {
                let mut m = r.clone();
                m.insert(line, r[line].clone());
                let k = traj_case(
                    "traj-time",
                    format!("{name}: line {} duplicated", line + 1),
                    join(&m).into_bytes(),
                    out,
                );
                out[k].needles.push(format!("line {}", line + 2));
            }
        }
        // Junk in a number.
        for _ in 0..16 {
            let line = *rng.pick(&data);
            let mut m = r.clone();
            let at = rng.below(m[line].len());
            let j = rng.pick(JUNK).to_string();
            // Glued to the number or in its place (glued only where that makes no number: "0e5").
            let glued = format!("{}{j}", m[line][at]);
            m[line][at] = if rng.below(2) == 0 || glued.trim().parse::<f64>().is_ok() {
                j.clone()
            } else {
                glued
            };
            let k = traj_case(
                "traj-junk",
                format!("{name}: line {} token {at} = {j:?}", line + 1),
                join(&m).into_bytes(),
                out,
            );
            out[k].needles.push(format!("line {}", line + 1));
        }
        // Non-finite and extreme angles.
        let angles = [
            "NaN", "nan", "inf", "-inf", "infinity", "1e308", "-1e308", "1e400", "1e9", "-1e9",
            "180.5", "-181", "720",
        ];
        for v in angles {
            let line = *rng.pick(&data);
            let mut m = r.clone();
            let first_angle = if timed { 1 } else { 0 };
            let at = first_angle + rng.below(3);
            m[line][at] = v.to_string();
            let k = traj_case(
                "traj-value",
                format!("{name}: line {} angle {at} = {v}", line + 1),
                join(&m).into_bytes(),
                out,
            );
            out[k].needles.push(format!("line {}", line + 1));
        }
        if timed {
            // Times: non-finite, huge, going back.
            for v in [
                "NaN", "inf", "-inf", "1e308", "-1e308", "1e20", "1e7", "-0", "-5",
            ] {
                let line = data[1 + rng.below(data.len() - 1)];
                let mut m = r.clone();
                m[line][0] = v.to_string();
                let k = traj_case(
                    "traj-time",
                    format!("{name}: line {} time = {v}", line + 1),
                    join(&m).into_bytes(),
                    out,
                );
                out[k].any.extend(strings(&["line ", "lasts", "t = "]));
            }
            // Durations beyond the runner's limit (5000 s of control ticks).
            for (t0, t1) in [
                ("0", "1e7"),
                ("0", "1e20"),
                ("0", "5000.5"),
                ("0", "6000"),
                ("-1e7", "0"),
                ("1e15", "1.00000001e15"),
                ("-1e300", "1e300"),
            ] {
                let text = format!("t,theta0_deg,theta1_deg,theta2_deg\n{t0},0,0,0\n{t1},0,0,0\n");
                let k = traj_case(
                    "traj-duration",
                    format!("hold from t = {t0} to {t1} s"),
                    text.into_bytes(),
                    out,
                );
                out[k].any.extend(strings(&["lasts", "line "]));
            }
        }
    }
    // Rates: a table with rate columns whose rates break the limits or are not numbers.
    let rates =
        "t,theta0_deg,theta1_deg,theta2_deg,theta0_dot_deg_s,theta1_dot_deg_s,theta2_dot_deg_s\n";
    for v in ["1e308", "nan", "1e9", "-1e9", "inf"] {
        let text = format!("{rates}0,0,0,0,0,0,0\n5,1,1,1,{v},0,0\n10,1,1,1,0,0,0\n");
        let k = traj_case(
            "traj-value",
            format!("rate column = {v}"),
            text.into_bytes(),
            out,
        );
        out[k].any.extend(strings(&["line ", "t = "]));
    }
    // Encodings and sizes.
    let bom = |s: &str| [b"\xef\xbb\xbf".as_slice(), s.as_bytes()].concat();
    let mut garbage = vec![0u8; 4096];
    for b in garbage.iter_mut() {
        *b = rng.next() as u8;
    }
    garbage[0] = 0xff; // never valid UTF-8
    let utf16: Vec<u8> = [0xff, 0xfe]
        .into_iter()
        .chain(TRAJ.encode_utf16().flat_map(|u| u.to_le_bytes()))
        .collect();
    let long_junk = format!(
        "{}0,0,0,0\n5,{},0,0\n",
        "t,theta0_deg,theta1_deg,theta2_deg\n",
        "x".repeat(1 << 20)
    );
    let long_number = format!(
        "t,theta0_deg,theta1_deg,theta2_deg\n0,0,0,0\n5,1{},0,0\n",
        "0".repeat(400_000)
    );
    let commas = format!(
        "t,theta0_deg,theta1_deg,theta2_deg\n0,0,0,0\n{}\n",
        ",".repeat(100_000)
    );
    let encodings: Vec<(&str, Vec<u8>, &[&str])> = vec![
        ("empty file", vec![], &["empty"]),
        ("only a byte-order mark", bom(""), &["empty"]),
        (
            "only comments and blank lines",
            b"# a\n\n# b\n\n".to_vec(),
            &["empty"],
        ),
        (
            "header only",
            b"t,theta0_deg,theta1_deg,theta2_deg\n".to_vec(),
            &["line 1"],
        ),
        (
            "header only, CRLF",
            b"t,theta0_deg,theta1_deg,theta2_deg\r\n".to_vec(),
            &["line 1"],
        ),
        ("binary garbage", garbage, &[]),
        ("UTF-16", utf16, &[]),
        (
            "CR-only line ends",
            TRAJ.replace('\n', "\r").into_bytes(),
            &[],
        ),
        ("a 1 MB junk field", long_junk.into_bytes(), &["line 3"]),
        (
            "a 400,000-digit number",
            long_number.into_bytes(),
            &["line 3"],
        ),
        ("a line of 100,000 commas", commas.into_bytes(), &["line 3"]),
        (
            "a NUL inside a number",
            TRAJ.replace("5,2", "5,\u{0}2").into_bytes(),
            &["line 4"],
        ),
        (
            "two byte-order marks",
            bom(&format!("\u{feff}{TRAJ}")),
            &["line 1"],
        ),
        (
            "data before the header",
            format!("0,0,0,0\n{TRAJ}").into_bytes(),
            &["line 1"],
        ),
    ];
    for (label, bytes, needles) in encodings {
        let k = traj_case("traj-encoding", label.to_string(), bytes, out);
        out[k].needles.extend(strings(needles));
    }
    // What is not a regular file, or is too large.
    for (label, input, needle) in [
        ("a directory", Input::Dir, "not a regular file"),
        ("a FIFO without a writer", Input::Fifo, "not a regular file"),
        ("a missing file", Input::Missing, "No such file"),
        ("a sparse 65 MB file", Input::Sparse(65 << 20), "limit"),
    ] {
        let k = out.len();
        let mut c = Case::new("traj-kind", label.to_string(), traj_args(k), input)
            .needle("traj.csv")
            .needle(needle);
        c.failed_rrd_ok = true;
        out.push(c);
    }
}

// ---------------------------------------------------------------------------------------------
// Dispersion files.
// ---------------------------------------------------------------------------------------------

/// The documented dispersion file (docs/montecarlo.md, crates/montecarlo/src/dispersion.rs).
const TOML: &str = "[points]\n\
shift = { uniform = [0.0, 0.005] }\n\
[pulleys]\n\
radius_offset_m = { uniform = [-0.0005, 0.0005] }\n\
[cables]\n\
ea_scale = { uniform = [0.9, 1.1] }\n\
damping_scale = { uniform = [0.7, 1.3] }\n\
[payload]\n\
kg = { uniform = [0.0, 35.0] }\n\
[motors]\n\
lag_s = { uniform = [0.010, 0.020] }\n\
speed_error_fraction = { uniform = [0.0, 1.0] }\n\
[initial]\n\
offset_deg = { truncated_normal = { mean = 0.0, std = 0.05, min = -0.2, max = 0.2 } }\n";

/// The study that reads dispersion case files (cheap if it were wrongly accepted).
fn toml_args() -> Vec<String> {
    strings(&[
        "montecarlo",
        "--dispersions",
        "{in}",
        "--runs",
        "1",
        "--jobs",
        "1",
        "--test",
        "waist",
        "--time-scale",
        "0.3",
        "--out",
        "{out}/mc",
    ])
}

fn toml_case(class: &'static str, label: String, text: Vec<u8>, out: &mut Vec<Case>) -> usize {
    out.push(
        Case::new(class, label, toml_args(), Input::Bytes("disp.toml", text)).needle("disp.toml"),
    );
    out.len() - 1
}

/// The numbers of the dispersion file: (byte range, 1-based line, the key they belong to).
fn toml_numbers(text: &str) -> Vec<(std::ops::Range<usize>, usize, String)> {
    let mut out = Vec::new();
    let mut table = String::new();
    let mut offset = 0;
    for (i, line) in text.lines().enumerate() {
        if let Some(t) = line.strip_prefix('[') {
            table = t.trim_end_matches(']').to_string();
        } else if let Some((key, _)) = line.split_once('=') {
            let b = line.as_bytes();
            let mut j = 0;
            while j < b.len() {
                let starts = (b[j].is_ascii_digit() || b[j] == b'-')
                    && (j == 0 || !b[j - 1].is_ascii_alphanumeric() && b[j - 1] != b'_');
                if starts {
                    let e = j + line[j..]
                        .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-'))
                        .unwrap_or(line.len() - j);
                    out.push((
                        offset + j..offset + e,
                        i + 1,
                        format!("{table}.{}", key.trim()),
                    ));
                    j = e;
                } else {
                    j += 1;
                }
            }
        }
        offset += line.len() + 1;
    }
    out
}

/// The valid mission the mission cases mutate (the surface-sample example).
const MISSION: &str = include_str!("../examples/missions/surface_sample.toml");

fn mission_case(class: &'static str, label: String, text: Vec<u8>, out: &mut Vec<Case>) -> usize {
    let args = strings(&[
        "mission",
        "{in}",
        "--csv",
        "{out}/ticks.csv",
        "--loads-csv",
        "{out}/loads.csv",
    ]);
    out.push(
        Case::new(class, label, args, Input::Bytes("mission.toml", text)).needle("mission.toml"),
    );
    out.len() - 1
}

/// Mission files: any number made non-finite or of the wrong type, tables and lines deleted or
/// duplicated, keys and leg kinds misspelt, delimiters deleted, and missions that cannot be flown
/// (over the rated load, a place before a pick, a pick from too high).
fn missions(rng: &mut Rng, out: &mut Vec<Case>) {
    let nums = toml_numbers(MISSION);
    assert!(nums.len() > 20, "the scanner finds the mission's numbers");
    for v in [
        "nan", "inf", "-inf", "+inf", "1e400", "\"0.5\"", "true", "[]", "{}", "0x", "1e", "1..2",
        "--1", "0.5.5", "1_",
    ] {
        for _ in 0..2 {
            let (range, line, key) = rng.pick(&nums).clone();
            let mut text = MISSION.to_string();
            text.replace_range(range.clone(), v);
            let k = mission_case(
                "mission-value",
                format!("line {line} ({key}): {} -> {v}", &MISSION[range]),
                text.into_bytes(),
                out,
            );
            out[k].needles.push("line".into());
        }
    }
    let lines: Vec<&str> = MISSION.lines().collect();
    let with = |f: &dyn Fn(&mut Vec<String>)| {
        let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        f(&mut l);
        l.join("\n") + "\n"
    };
    for (i, l) in lines.iter().enumerate() {
        if l.trim().is_empty() || l.starts_with('#') {
            continue;
        }
        if l.starts_with('[') {
            let t = with(&|v| {
                v.remove(i);
            });
            mission_case(
                "mission-structure",
                format!("table header {l} deleted"),
                t.into_bytes(),
                out,
            );
        }
        let t = with(&|v| v.insert(i, lines[i].to_string()));
        mission_case(
            "mission-structure",
            format!("line {} duplicated", i + 1),
            t.into_bytes(),
            out,
        );
    }
    for (from, to) in [
        ("kind", "kinds"),
        ("kg =", "mass ="),
        ("\"lift\"", "\"hoist\""),
        ("start =", "begin ="),
        ("surface_z", "surface"),
        ("to =", "at ="),
        ("by =", "up ="),
        ("[[leg]]", "[[legs]]"),
        ("[[pad]]", "[pad]"),
        ("kg = 8.0", "kg = 80.0"),
        ("kind = \"pick\"\nkg = 8.0", "kind = \"place\""),
        ("kind = \"lower\"", "kind = \"dwell\"\ns = 1.0"),
        ("speed_m_s = 0.04", "speed_m_s = 0"),
        ("name = \"regolith\"", "name = \"sample box\""),
    ] {
        assert!(MISSION.contains(from), "{from}");
        mission_case(
            "mission-structure",
            format!("{from} -> {to}"),
            MISSION.replacen(from, to, 1).into_bytes(),
            out,
        );
    }
    for delim in ["[", "]", "=", ",", "\""] {
        for _ in 0..2 {
            let at: Vec<usize> = MISSION.match_indices(delim).map(|(i, _)| i).collect();
            let i = *rng.pick(&at);
            let mut t = MISSION.to_string();
            t.replace_range(i..i + 1, "");
            let line = MISSION[..i].matches('\n').count() + 1;
            mission_case(
                "mission-structure",
                format!("'{delim}' deleted on line {line}"),
                t.into_bytes(),
                out,
            );
        }
    }
}

fn dispersions(rng: &mut Rng, out: &mut Vec<Case>) {
    let nums = toml_numbers(TOML);
    assert_eq!(
        nums.len(),
        18,
        "the scanner finds the numbers of the dispersion file"
    );
    // Any number replaced by one no parameter can take: every range is finite and narrow, so
    // ±1e9 and beyond are refused wherever they stand (as a bound, a mean or a σ).
    let values = [
        "nan",
        "inf",
        "-inf",
        "+inf",
        "1e308",
        "-1e308",
        "1e9",
        "-1e9",
        "1e400",
        "99999999999999999999",
        "\"0.5\"",
        "true",
        "[]",
        "{}",
        "0x",
        "1e",
        "1..2",
        "--1",
        "0.5.5",
        "1_",
    ];
    for v in values {
        for _ in 0..3 {
            let (range, line, key) = rng.pick(&nums).clone();
            let mut text = TOML.to_string();
            text.replace_range(range.clone(), v);
            let k = toml_case(
                "toml-value",
                format!("line {line} ({key}): {} -> {v}", &TOML[range]),
                text.into_bytes(),
                out,
            );
            out[k].any.extend([format!("line {line}"), key]);
        }
    }
    // Structure: table headers deleted (keys then land in another table), lines duplicated, keys
    // misspelt or moved, distributions unknown or of the wrong shape, delimiters deleted.
    let lines: Vec<&str> = TOML.lines().collect();
    let with = |f: &dyn Fn(&mut Vec<String>)| {
        let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        f(&mut l);
        l.join("\n") + "\n"
    };
    for (i, l) in lines.iter().enumerate() {
        if l.starts_with('[') {
            let t = with(&|v| {
                v.remove(i);
            });
            toml_case(
                "toml-structure",
                format!("table header {l} deleted"),
                t.into_bytes(),
                out,
            );
        }
        let t = with(&|v| v.insert(i, lines[i].to_string()));
        let k = toml_case(
            "toml-structure",
            format!("line {} duplicated", i + 1),
            t.into_bytes(),
            out,
        );
        out[k].needles.push("line".into());
    }
    for (from, to) in [
        ("shift", "shfit"),
        ("kg", "mass"),
        ("uniform", "uniformly"),
        ("truncated_normal", "lognormal"),
        ("uniform", "fixed"),
        ("truncated_normal", "uniform"),
        ("mean", "mu"),
        ("[payload]", "[payloads]"),
        ("ea_scale", "damping_scale"),
        ("lag_s", "shift"),
    ] {
        let t = TOML.replacen(from, to, 1);
        toml_case(
            "toml-structure",
            format!("{from} -> {to}"),
            t.into_bytes(),
            out,
        );
    }
    for delim in ["{", "}", "[", "]", "=", ","] {
        for _ in 0..2 {
            let at: Vec<usize> = TOML.match_indices(delim).map(|(i, _)| i).collect();
            let i = *rng.pick(&at);
            let mut t = TOML.to_string();
            t.replace_range(i..i + 1, "");
            let line = TOML[..i].matches('\n').count() + 1;
            toml_case(
                "toml-structure",
                format!("'{delim}' deleted on line {line}"),
                t.into_bytes(),
                out,
            );
        }
    }
    // Encodings and sizes.
    let mut garbage = vec![0u8; 2048];
    for b in garbage.iter_mut() {
        *b = rng.next() as u8;
    }
    garbage[0] = 0xfe;
    let deep = format!(
        "[payload]\nkg = {}0.0{}\n",
        "[".repeat(10_000),
        "]".repeat(10_000)
    );
    let deep_table = format!(
        "[payload]\nkg = {}{}\n",
        "{ a = ".repeat(5_000),
        "}".repeat(5_000)
    );
    let encodings: Vec<(&str, Vec<u8>)> = vec![
        ("binary garbage", garbage),
        ("10,000 nested arrays", deep.into_bytes()),
        ("5,000 nested inline tables", deep_table.into_bytes()),
        (
            "a 1 MB number",
            format!("[payload]\nkg = {{ fixed = 1{} }}\n", "0".repeat(1 << 20)).into_bytes(),
        ),
        (
            "a 1 MB key",
            format!("[payload]\n{} = 1\n", "k".repeat(1 << 20)).into_bytes(),
        ),
        ("a NUL byte", TOML.replace("kg", "k\u{0}g").into_bytes()),
        (
            "JSON instead of TOML",
            b"{\"payload\": {\"kg\": 1}}\n".to_vec(),
        ),
        ("a CR-only file", TOML.replace('\n', "\r").into_bytes()),
    ];
    for (label, bytes) in encodings {
        toml_case("toml-encoding", label.to_string(), bytes, out);
    }
    for (label, input, needle) in [
        ("a directory", Input::Dir, "not a regular file"),
        ("a FIFO without a writer", Input::Fifo, "not a regular file"),
        ("a missing file", Input::Missing, "No such file"),
        ("a sparse 65 MB file", Input::Sparse(65 << 20), "limit"),
    ] {
        out.push(
            Case::new("toml-kind", label.to_string(), toml_args(), input)
                .needle("disp.toml")
                .needle(needle),
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Numeric flags.
// ---------------------------------------------------------------------------------------------

/// What a flag's value must be.
#[derive(Clone, Copy)]
enum Valid {
    /// A finite number in [lo, hi].
    Real(f64, f64),
    /// A whole number (u64) in [lo, hi].
    Whole(u64, u64),
    /// No value is valid here (the flag does not apply to the command, or every valid value would
    /// start a long run, so only invalid ones are tried).
    Never,
    /// The flag is checked against values given in `edges` only.
    Listed,
}

impl Valid {
    fn accepts(self, v: &str) -> bool {
        match self {
            Valid::Real(lo, hi) => v
                .parse::<f64>()
                .is_ok_and(|x| x.is_finite() && x >= lo && x <= hi),
            Valid::Whole(lo, hi) => v.parse::<u64>().is_ok_and(|x| x >= lo && x <= hi),
            Valid::Never | Valid::Listed => false,
        }
    }
}

struct Flag {
    /// The command and the arguments that make it otherwise valid (and cheap if it ran).
    base: &'static [&'static str],
    flag: &'static str,
    valid: Valid,
    /// Values just outside the range (and other values particular to the flag).
    edges: &'static [&'static str],
    /// The command's input file, if it reads one.
    input: Option<&'static str>,
}

/// Values tried on every flag (those the flag accepts are skipped).
const VALUES: &[&str] = &[
    "0",
    "-0",
    "-1",
    "-1e-12",
    "1e-12",
    "5e-324",
    "1e9",
    "-1e9",
    "1e308",
    "-1e308",
    "1e400",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "infinity",
    "junk",
    "",
    " ",
    "1e",
    "0x10",
    "1,5",
    "1_000",
    "½",
    "18446744073709551616",
    "1.5",
    "--",
];

const SUITE: &[&str] = &[
    "suite",
    "--test",
    "waist",
    "--plant",
    "analytic",
    "--csv-dir",
    "{out}/csvdir",
    "--plots",
    "{out}/plots",
    "--rrd",
    "{out}/out.rrd",
];
const RUN: &[&str] = &[
    "run",
    "--plant",
    "analytic",
    "--profile",
    "ideal",
    "--trajectory",
    "{in}",
    "--csv",
    "{out}/out.csv",
    "--rrd",
    "{out}/out.rrd",
];
const VALIDATE: &[&str] = &["validate", "--rate", "50"];
const VALIDATE_NO_RATE: &[&str] = &["validate"];
const BEADS: &[&str] = &["validate", "--cable", "beads", "--rate", "50"];
const MC: &[&str] = &[
    "montecarlo",
    "--runs",
    "1",
    "--jobs",
    "1",
    "--test",
    "waist",
    "--time-scale",
    "0.3",
    "--out",
    "{out}/mc",
];
const MC_NO_RUNS: &[&str] = &[
    "montecarlo",
    "--jobs",
    "1",
    "--test",
    "waist",
    "--time-scale",
    "0.3",
    "--out",
    "{out}/mc",
];
const MC_NO_JOBS: &[&str] = &[
    "montecarlo",
    "--runs",
    "1",
    "--test",
    "waist",
    "--time-scale",
    "0.3",
    "--out",
    "{out}/mc",
];
const MC_NO_SCALE: &[&str] = &[
    "montecarlo",
    "--runs",
    "1",
    "--jobs",
    "1",
    "--test",
    "waist",
    "--out",
    "{out}/mc",
];
const MC_RERUN: &[&str] = &[
    "montecarlo",
    "--runs",
    "1",
    "--test",
    "waist",
    "--time-scale",
    "0.3",
    "--out",
    "{out}/mc",
    "--rrd",
    "{out}/out.rrd",
    "--plots",
    "{out}/plots",
];
const SWEEP: &[&str] = &[
    "sweep", "--joint", "elbow", "--from", "-10", "--to", "10", "--step", "5",
];
const SWEEP_NO_FROM: &[&str] = &["sweep", "--joint", "elbow", "--to", "10", "--step", "5"];
const SWEEP_NO_TO: &[&str] = &["sweep", "--joint", "elbow", "--from", "-10", "--step", "5"];
const SWEEP_NO_STEP: &[&str] = &["sweep", "--joint", "elbow", "--from", "-10", "--to", "10"];
const CAL1: &[&str] = &[
    "calibrate",
    "--theta2-star",
    "37",
    "--theta2-star2",
    "-30",
    "--out",
    "{out}/out.urdf",
];
const CAL2: &[&str] = &[
    "calibrate",
    "--theta1-star",
    "-25",
    "--theta2-star2",
    "-30",
    "--out",
    "{out}/out.urdf",
];
const CAL3: &[&str] = &[
    "calibrate",
    "--theta1-star",
    "-25",
    "--theta2-star",
    "37",
    "--out",
    "{out}/out.urdf",
];

/// Envelope of the reference crane (deg): shoulder ±40, elbow ±45.
const SHOULDER: Valid = Valid::Real(-40.0, 40.0);
const ELBOW: Valid = Valid::Real(-45.0, 45.0);

fn flags() -> Vec<Flag> {
    let f = |base, flag, valid, edges, input| Flag {
        base,
        flag,
        valid,
        edges,
        input,
    };
    let traj = Some(TRAJ);
    vec![
        // suite
        f(
            SUITE,
            "--time-scale",
            Valid::Real(1e-3, 1.0),
            &["1.0001", "0.0009", "2"],
            None,
        ),
        f(
            SUITE,
            "--payload",
            Valid::Real(0.0, 1000.0),
            &["1000.001", "-0.001", "1e4"],
            None,
        ),
        f(
            SUITE,
            "--gravity",
            Valid::Real(0.0, 30.0),
            &["30.01", "-9.81", "jupiter", "lunarx"],
            None,
        ),
        f(
            SUITE,
            "--physics-hz",
            Valid::Real(400.0, 1e5),
            &["399", "100001", "1", "1e6"],
            None,
        ),
        // run
        f(
            RUN,
            "--payload",
            Valid::Real(0.0, 1000.0),
            &["1000.001", "-0.001"],
            traj,
        ),
        f(
            RUN,
            "--gravity",
            Valid::Real(0.0, 30.0),
            &["30.01", "-1.62", "pluto"],
            traj,
        ),
        f(
            RUN,
            "--physics-hz",
            Valid::Real(400.0, 1e5),
            &["399.9", "100000.1"],
            traj,
        ),
        // validate (the wrap model)
        f(
            VALIDATE,
            "--pulley-radius",
            Valid::Real(0.0, 0.2),
            &["0.2001", "-0.001", "1", "10"],
            None,
        ),
        f(
            VALIDATE,
            "--ea-scale",
            Valid::Real(0.01, 1e4),
            &["0.0099", "10001", "1e-300"],
            None,
        ),
        f(
            VALIDATE,
            "--damping-scale",
            Valid::Real(0.0, 1e4),
            &["10001", "-0.001"],
            None,
        ),
        f(
            VALIDATE_NO_RATE,
            "--rate",
            Valid::Real(0.01, 100.0),
            &["0.0099", "100.01", "1e-9"],
            None,
        ),
        f(
            VALIDATE,
            "--payload",
            Valid::Real(0.0, 1000.0),
            &["1000.001"],
            None,
        ),
        f(
            VALIDATE,
            "--gravity",
            Valid::Real(0.0, 30.0),
            &["30.01"],
            None,
        ),
        f(
            VALIDATE,
            "--physics-hz",
            Valid::Real(400.0, 1e5),
            &["399", "1", "1e6"],
            None,
        ),
        // options of the bead validation: refused on the wrap model whatever their value
        f(
            VALIDATE,
            "--beads",
            Valid::Never,
            &["40", "1", "10000"],
            None,
        ),
        f(VALIDATE, "--tension", Valid::Never, &["192", "1"], None),
        f(VALIDATE, "--bead-damping", Valid::Never, &["5"], None),
        // and on the bead model, every invalid value (a valid one starts a 5-minute validation)
        f(
            BEADS,
            "--beads",
            Valid::Whole(1, 10_000),
            &["10001", "100000000"],
            None,
        ),
        f(
            BEADS,
            "--tension",
            Valid::Real(1.0, 1e5),
            &["100001", "0.5"],
            None,
        ),
        f(
            BEADS,
            "--bead-damping",
            Valid::Real(0.0, 1000.0),
            &["1000.1", "-0.001"],
            None,
        ),
        // montecarlo
        f(
            MC_NO_RUNS,
            "--runs",
            Valid::Whole(1, 2_000_000),
            &["2000001", "100000000"],
            None,
        ),
        f(
            MC_NO_SCALE,
            "--time-scale",
            Valid::Real(1e-3, 1.0),
            &["1.0001", "0.0009"],
            None,
        ),
        f(
            MC,
            "--seed",
            Valid::Whole(0, u64::MAX),
            &["-5", "1e3", "0.5"],
            None,
        ),
        f(
            MC_NO_JOBS,
            "--jobs",
            Valid::Whole(1, 1024),
            &["1025", "100000"],
            None,
        ),
        f(
            MC,
            "--shard",
            Valid::Listed,
            &[
                "0/0",
                "1/1",
                "-1/2",
                "a/b",
                "1",
                "0/2/3",
                "2/1",
                "0/18446744073709551616",
                "0/2",
                "0/-1",
                " / ",
                "/",
            ],
            None,
        ),
        f(
            MC_RERUN,
            "--rerun",
            Valid::Whole(0, 0),
            &["1", "2", "18446744073709551615"],
            None,
        ),
        // sweep
        f(
            SWEEP_NO_FROM,
            "--from",
            ELBOW,
            &["45.001", "-45.001", "90"],
            None,
        ),
        f(SWEEP_NO_TO, "--to", ELBOW, &["45.001", "-45.001"], None),
        f(SWEEP, "--theta1", SHOULDER, &["40.001", "-40.001"], None),
        f(SWEEP, "--theta2", ELBOW, &["45.001", "-45.001"], None),
        f(
            SWEEP_NO_STEP,
            "--step",
            Valid::Real(2e-5, f64::MAX),
            &["1e-5"],
            None,
        ),
        f(
            SWEEP,
            "--pulley-radius",
            Valid::Real(0.0, 0.2),
            &["0.2001", "-0.001", "1", "10"],
            None,
        ),
        // calibrate: only values outside the envelope (inside it, whether the struts can reach the
        // target is the calibration's own question)
        f(
            CAL1,
            "--theta1-star",
            Valid::Real(-40.0, 40.0),
            &["40.001", "-40.001", "180"],
            None,
        ),
        f(
            CAL2,
            "--theta2-star",
            Valid::Real(-45.0, 45.0),
            &["45.001", "-45.001"],
            None,
        ),
        f(
            CAL3,
            "--theta2-star2",
            Valid::Real(-45.0, 45.0),
            &["45.001", "-45.001"],
            None,
        ),
    ]
}

/// The value as the error may print it: as typed, or as Rust prints the number it parses to.
fn value_forms(v: &str) -> Vec<String> {
    let mut forms = vec![v.trim().to_string()];
    if let Ok(x) = v.trim().parse::<f64>() {
        forms.push(format!("{x}"));
        forms.push(format!("{x:e}"));
    }
    forms
}

fn flag_cases(out: &mut Vec<Case>) {
    for fl in flags() {
        let candidates: Vec<&str> = match fl.valid {
            Valid::Listed => fl.edges.to_vec(),
            _ => VALUES.iter().chain(fl.edges).copied().collect(),
        };
        for v in candidates {
            if fl.valid.accepts(v) {
                continue;
            }
            let input = match fl.input {
                Some(t) => Input::Bytes("traj.csv", t.as_bytes().to_vec()),
                None => Input::None,
            };
            let mut forms = vec![vec![format!("{}={v}", fl.flag)]];
            if v.starts_with('-') && v != "--" {
                forms.push(vec![fl.flag.to_string(), v.to_string()]);
            }
            for form in forms {
                let mut args = strings(fl.base);
                args.extend(form.iter().cloned());
                let mut c = Case::new(
                    "flag",
                    format!("{} {}", fl.base[0], form.join(" ")),
                    args,
                    input.clone(),
                )
                .needle(fl.flag);
                if !v.trim().is_empty() && v != "--" {
                    c.any = value_forms(v);
                }
                out.push(c);
            }
        }
    }
    // Combinations whose parts are valid alone.
    for (args, needles) in [
        (
            &[
                "montecarlo",
                "--runs",
                "0",
                "--rerun",
                "0",
                "--out",
                "{out}/mc",
            ][..],
            &["--runs"][..],
        ),
        (
            &[
                "montecarlo",
                "--runs",
                "3",
                "--shard",
                "0/4",
                "--out",
                "{out}/mc",
            ],
            &["--shard", "0/4"],
        ),
        (
            &[
                "montecarlo",
                "--runs",
                "1",
                "--rerun",
                "1",
                "--rrd",
                "{out}/out.rrd",
                "--out",
                "{out}/mc",
            ],
            &["--rerun", "1"],
        ),
        (&["validate", "--closed-loop"], &["--closed-loop"]),
        (
            &["validate", "--cable", "rope", "--closed-loop"],
            &["--closed-loop"],
        ),
        (
            &[
                "sweep", "--joint", "elbow", "--from", "-45", "--to", "45", "--step", "2e-5",
            ],
            &["--step"],
        ),
    ] {
        let mut c = Case::new("flag", args.join(" "), strings(args), Input::None);
        c.needles.extend(strings(needles));
        out.push(c);
    }
    // Viewer addresses that cannot be streamed to (a refusal, never a wait).
    for addr in [
        "",
        "junk",
        "127.0.0.1:",
        "127.0.0.1:99999",
        "127.0.0.1:-1",
        "[::1",
        "rerun+http://",
        "ftp://127.0.0.1:9/proxy",
        "127.0.0.1:0",
        "a b:1",
        "127.0.0.1:1",
    ] {
        let mut args = strings(RUN);
        args.push(format!("--connect={addr}"));
        out.push(
            Case::new(
                "connect",
                format!("run --connect={addr}"),
                args,
                Input::Bytes("traj.csv", TRAJ.as_bytes().to_vec()),
            )
            .needle("--connect"),
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Running the cases.
// ---------------------------------------------------------------------------------------------

/// Pre-existing outputs of every case, with known bytes.
const PRECIOUS: &[(&str, &str)] = &[
    ("out.csv", "precious csv\n"),
    ("out.rrd", "precious rrd\n"),
    ("out.urdf", "<robot name=\"precious\"/>\n"),
    ("csvdir/waist.csv", "precious waist log\n"),
    ("plots/fig5_waist.png", "precious figure\n"),
    ("mc/summary.json", "{\"precious\": true}\n"),
    ("mc/runs.csv", "precious,table\n"),
    ("mc/runs.parquet", "precious parquet\n"),
];

/// Every regular file under `dir` with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            let t = e.file_type().unwrap();
            if t.is_dir() {
                stack.push(p);
            } else {
                out.insert(
                    p.strip_prefix(dir).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap_or_default(),
                );
            }
        }
    }
    out
}

/// Set up case `k` in `root`: its input and its outputs; returns the arguments and the output dir.
fn prepare(root: &Path, k: usize, case: &Case) -> (Vec<String>, PathBuf) {
    let dir = root.join(format!("case{k:04}"));
    let _ = std::fs::remove_dir_all(&dir);
    let (ind, outd) = (dir.join("in"), dir.join("out"));
    std::fs::create_dir_all(&ind).unwrap();
    for (name, text) in PRECIOUS {
        let p = outd.join(name);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    }
    let name = match &case.input {
        Input::Bytes(n, _) => *n,
        _ if case.class.starts_with("toml") => "disp.toml",
        _ => "traj.csv",
    };
    let input = ind.join(name);
    match &case.input {
        Input::None | Input::Missing => {}
        Input::Bytes(_, b) => std::fs::write(&input, b).unwrap(),
        Input::Dir => std::fs::create_dir_all(&input).unwrap(),
        Input::Fifo => {
            let ok = Command::new("mkfifo")
                .arg(&input)
                .status()
                .is_ok_and(|s| s.success());
            assert!(ok, "mkfifo {}", input.display());
        }
        Input::Sparse(n) => std::fs::File::create(&input).unwrap().set_len(*n).unwrap(),
    }
    let args = case
        .args
        .iter()
        .map(|a| {
            a.replace("{in}", &input.display().to_string())
                .replace("{out}", &outd.display().to_string())
        })
        .collect();
    (args, outd)
}

#[derive(Default)]
struct Tally {
    cases: usize,
    panics: usize,
    hangs: usize,
    accepted: usize,
    clobbered: usize,
    other: usize,
    example: String,
}

/// The verdict on one hostile case: its description, or what went wrong (which tally, message).
type Verdict = Result<String, (&'static str, String)>;

/// What went wrong with one hostile case, if anything: (which tally, message).
fn judge(
    case: &Case,
    r: Result<common::Ended, String>,
    before: &BTreeMap<PathBuf, Vec<u8>>,
    after: &BTreeMap<PathBuf, Vec<u8>>,
) -> Result<String, (&'static str, String)> {
    let ended = r.map_err(|e| ("hang", e))?;
    let err = ended.stderr.trim_end().to_string();
    if err.contains("panicked") {
        return Err(("panic", err));
    }
    let Some(code) = ended.code else {
        return Err(("panic", format!("ended by a signal; stderr: {err}")));
    };
    let mut changed: Vec<String> = before
        .iter()
        .filter(|(p, b)| after.get(*p) != Some(*b))
        .map(|(p, _)| format!("{} changed or removed", p.display()))
        .collect();
    changed.extend(
        after
            .keys()
            .filter(|p| !before.contains_key(*p))
            .filter(|p| !(case.failed_rrd_ok && p.as_os_str() == "out.failed.rrd"))
            .map(|p| format!("{} created", p.display())),
    );
    if !changed.is_empty() {
        return Err((
            "clobbered",
            format!("exit {code}: {}; stderr: {err}", changed.join(", ")),
        ));
    }
    if code == 0 {
        return Err(("accepted", "exit 0".into()));
    }
    let lines = err.lines().count();
    let missing: Vec<&String> = case
        .needles
        .iter()
        .filter(|n| !err.contains(n.as_str()))
        .collect();
    let lower = err.to_lowercase();
    let any_ok = case.any.is_empty() || case.any.iter().any(|n| lower.contains(&n.to_lowercase()));
    // One readable line: a quoted input is cut short, not printed whole.
    let short = err.len() <= 1000;
    if code != 2
        || lines != 1
        || !short
        || !err.starts_with("error: ")
        || !missing.is_empty()
        || !any_ok
    {
        return Err((
            "other",
            format!(
                "exit {code}, {lines} line(s) of {} bytes, missing {missing:?}{}: {}",
                err.len(),
                if any_ok {
                    String::new()
                } else {
                    format!(" and any of {:?}", case.any)
                },
                err.chars().take(600).collect::<String>()
            ),
        ));
    }
    Ok(err)
}

#[test]
fn hostile_files_and_flags_are_refused_with_one_line_and_leave_outputs_alone() {
    let seed = common::seed("HOSTILE_CLI_SEED", DEFAULT_SEED);
    println!("hostile CLI seed: {seed} (set HOSTILE_CLI_SEED to replay another)");
    let mut rng = Rng::new(seed);
    let mut cases = Vec::new();
    trajectories(&mut rng, &mut cases);
    dispersions(&mut rng, &mut cases);
    missions(&mut rng, &mut cases);
    flag_cases(&mut cases);

    let root = std::env::temp_dir().join(format!("lsms-hostile-cli-{}", std::process::id()));
    std::fs::create_dir_all(&root).unwrap();
    // HOSTILE_CLI_BIN tries another build of the program (an older one, to see what it did).
    let bin = std::env::var_os("HOSTILE_CLI_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_lsms")));
    println!("program: {}", bin.display());
    let started = Instant::now();
    let workers = std::thread::available_parallelism().map_or(2, |n| n.get().clamp(2, 8));
    let results: Vec<(usize, Verdict)> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..workers)
            .map(|w| {
                let (cases, root, bin) = (&cases, &root, &bin);
                s.spawn(move || {
                    let mut out = Vec::new();
                    for k in (w..cases.len()).step_by(workers) {
                        let case = &cases[k];
                        let (args, outd) = prepare(root, k, case);
                        let before = snapshot(&outd);
                        let mut cmd = Command::new(bin);
                        cmd.args(&args).env("PATH", "/nonexistent");
                        let r = run_bounded(
                            &mut cmd,
                            &root.join(format!("case{k:04}/stderr")),
                            TIMEOUT,
                        );
                        let after = snapshot(&outd);
                        let verdict = judge(case, r, &before, &after);
                        if verdict.is_ok() {
                            let _ = std::fs::remove_dir_all(root.join(format!("case{k:04}")));
                        }
                        out.push((k, verdict));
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
    let elapsed = started.elapsed();

    let mut per_class: BTreeMap<&str, Tally> = BTreeMap::new();
    let mut failures = Vec::new();
    for (k, verdict) in results {
        let case = &cases[k];
        let t = per_class.entry(case.class).or_default();
        t.cases += 1;
        match verdict {
            Ok(err) => {
                if std::env::var_os("HOSTILE_CLI_VERBOSE").is_some() {
                    println!("[{}] {}\n    {err}", case.class, case.label);
                }
                if t.example.is_empty() || err.len() < t.example.len() {
                    t.example = err;
                }
            }
            Err((kind, msg)) => {
                match kind {
                    "hang" => t.hangs += 1,
                    "panic" => t.panics += 1,
                    "accepted" => t.accepted += 1,
                    "clobbered" => t.clobbered += 1,
                    _ => t.other += 1,
                }
                failures.push(format!(
                    "[{}] case {k} (seed {seed}) {}: {kind}: {msg}\n    args: {:?}",
                    case.class, case.label, case.args
                ));
            }
        }
    }
    println!("hostile CLI cases by class (cases / panics / hangs / accepted / clobbered / other):");
    let mut total = 0;
    for (class, t) in &per_class {
        total += t.cases;
        println!(
            "  {class:<14} {:>4}   panics {} hangs {} accepted {} clobbered {} other {}",
            t.cases, t.panics, t.hangs, t.accepted, t.clobbered, t.other
        );
        println!(
            "      e.g. {}",
            t.example.chars().take(200).collect::<String>()
        );
    }
    println!(
        "  total          {total:>4} hostile cases; {:.1} s on {workers} threads",
        elapsed.as_secs_f64()
    );
    if failures.is_empty() {
        let _ = std::fs::remove_dir_all(&root);
    }
    assert!(
        failures.is_empty(),
        "{} failure(s) (case files in {}):\n{}",
        failures.len(),
        root.display(),
        failures.join("\n")
    );
    assert!(total >= 500, "at least 500 hostile cases (have {total})");
}

/// The inputs the mutations start from, and their harmless variants, are accepted: the suite's
/// refusals come from the mutations, not from a harness that refuses everything.
#[test]
fn the_unmutated_inputs_are_accepted() {
    let dir = std::env::temp_dir().join(format!("lsms-hostile-ok-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bin = env!("CARGO_BIN_EXE_lsms");
    let write = |name: &str, bytes: &[u8]| {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p.display().to_string()
    };
    let bom = [b"\xef\xbb\xbf".as_slice(), TRAJ.as_bytes()].concat();
    let mut runs: Vec<Vec<String>> = Vec::new();
    for (name, bytes) in [
        ("traj.csv", TRAJ.as_bytes().to_vec()),
        ("wp.csv", WAYPOINTS.as_bytes().to_vec()),
        ("bom.csv", bom),
        ("crlf.csv", TRAJ.replace('\n', "\r\n").into_bytes()),
    ] {
        let p = write(name, &bytes);
        runs.push(strings(&[
            "run",
            "--plant",
            "analytic",
            "--profile",
            "ideal",
            "--trajectory",
            &p,
        ]));
    }
    let csv = write("t.csv", TRAJ.as_bytes());
    runs.push(strings(&[
        "run",
        "--trajectory",
        &csv,
        "--csv",
        &format!("{}/log.csv", dir.display()),
    ]));
    for (name, text) in [
        ("disp.toml", TOML.to_string()),
        ("empty.toml", String::new()),
        ("crlf.toml", TOML.replace('\n', "\r\n")),
    ] {
        let p = write(name, text.as_bytes());
        runs.push(strings(&[
            "montecarlo",
            "--dispersions",
            &p,
            "--runs",
            "1",
            "--jobs",
            "1",
            "--test",
            "waist",
            "--time-scale",
            "0.3",
            "--out",
            &format!("{}/mc-{name}", dir.display()),
        ]));
    }
    let mission = write("mission.toml", MISSION.as_bytes());
    runs.push(strings(&["mission", &mission]));
    runs.push(strings(&[
        "mission",
        &write(
            "crlf-mission.toml",
            MISSION.replace('\n', "\r\n").as_bytes(),
        ),
    ]));
    // Boundary values of flags: -0 is 0.
    runs.push(strings(&[
        "sweep",
        "--joint",
        "elbow",
        "--from",
        "-45",
        "--to",
        "45",
        "--step",
        "45",
        "--pulley-radius=-0",
    ]));
    runs.push(strings(&[
        "sweep",
        "--joint",
        "elbow",
        "--from=-0",
        "--to",
        "45",
        "--step",
        "45",
        "--pulley-radius",
        "0.1",
    ]));
    runs.push(strings(&[
        "suite",
        "--test",
        "waist",
        "--plant",
        "analytic",
        "--time-scale",
        "0.001",
        "--gravity=-0",
        "--payload=-0",
    ]));
    for args in runs {
        let o = Command::new(bin)
            .args(&args)
            .env("PATH", "/nonexistent")
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    assert!(std::fs::read_to_string(dir.join("log.csv"))
        .unwrap()
        .starts_with("t,theta0_deg"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A viewer that does not answer: `--connect` to a listener that accepts and never speaks, or to an
/// address that drops packets, and `--spawn` with a `rerun` on PATH that never opens its port, each
/// end within its documented limit (lsms_record::session::CONNECT_TIMEOUT, SPAWN_TIMEOUT) with
/// exit code 2 and one line naming the flag; the `.rrd` target is left alone, no file is created,
/// and the `rerun` that was started is stopped.
#[test]
fn viewers_that_do_not_answer_time_out() {
    use lsms_record::{CONNECT_TIMEOUT, SPAWN_TIMEOUT};
    use std::net::TcpListener;
    use std::sync::atomic::{AtomicBool, Ordering};
    let dir = std::env::temp_dir().join(format!("lsms-hostile-viewer-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let traj = dir.join("t.csv");
    std::fs::write(&traj, TRAJ).unwrap();
    let rrd = dir.join("out.rrd");
    std::fs::write(&rrd, "precious rrd\n").unwrap();
    let bin = env!("CARGO_BIN_EXE_lsms");
    // Run `lsms run … extra` with `path` as PATH; check the refusal, its time and the files.
    let refused = |extra: &[String], path: &str, needles: &[&str], min: Duration, max: Duration| {
        let mut cmd = Command::new(bin);
        cmd.args([
            "run",
            "--plant",
            "analytic",
            "--profile",
            "ideal",
            "--trajectory",
        ])
        .arg(&traj)
        .arg("--rrd")
        .arg(&rrd)
        .args(extra)
        .env("PATH", path);
        let start = Instant::now();
        let ended = run_bounded(&mut cmd, &dir.join("stderr"), TIMEOUT).expect("ends");
        let took = start.elapsed();
        let err = ended.stderr.trim_end();
        assert_eq!(ended.code, Some(2), "{extra:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{extra:?}: {err}");
        for n in needles {
            assert!(err.contains(n), "{extra:?}: '{err}' should contain '{n}'");
        }
        assert!(
            took >= min && took <= max,
            "{extra:?}: took {took:?}, expected {min:?} to {max:?}"
        );
        assert_eq!(std::fs::read(&rrd).unwrap(), b"precious rrd\n");
        let mut names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(
            names,
            ["bin", "out.rrd", "stderr", "t.csv"],
            "{extra:?}: files left"
        );
        println!("{extra:?}: refused in {:.1} s: {err}", took.as_secs_f64());
    };
    let bin_dir = dir.join("bin");
    std::fs::create_dir_all(&bin_dir).unwrap();

    // A listener that accepts every connection and never writes a byte.
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port();
    listener.set_nonblocking(true).unwrap();
    let stop = AtomicBool::new(false);
    std::thread::scope(|s| {
        s.spawn(|| {
            let mut held = Vec::new();
            while !stop.load(Ordering::Relaxed) {
                if let Ok((c, _)) = listener.accept() {
                    held.push(c);
                }
                std::thread::sleep(Duration::from_millis(10));
            }
        });
        let limit = CONNECT_TIMEOUT;
        refused(
            &[format!("--connect=127.0.0.1:{port}")],
            "/nonexistent",
            &["--connect", &format!("127.0.0.1:{port}"), "did not answer"],
            limit - Duration::from_millis(200),
            limit + Duration::from_secs(5),
        );
        stop.store(true, Ordering::Relaxed);
    });
    // An address that is never routed (TEST-NET-1): dropped packets or an unreachable network.
    refused(
        &["--connect=192.0.2.1:9876".to_string()],
        "/nonexistent",
        &["--connect", "192.0.2.1:9876"],
        Duration::ZERO,
        CONNECT_TIMEOUT + Duration::from_secs(5),
    );

    // A `rerun` on PATH that never opens its port (it records its pid, then sleeps).
    let pid_file = dir.join("bin/pid");
    let script = bin_dir.join("rerun");
    std::fs::write(
        &script,
        format!(
            "#!/bin/sh\necho $$ > '{}'\nexec sleep 120\n",
            pid_file.display()
        ),
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&script, std::fs::Permissions::from_mode(0o755)).unwrap();
    if TcpListener::bind("127.0.0.1:9876").is_err() {
        println!("port 9876 is taken on this machine: the --spawn time-out is not tried");
    } else {
        let path = format!("{}:/usr/bin:/bin", bin_dir.display());
        refused(
            &["--spawn".to_string()],
            &path,
            &["--spawn", "did not open port 9876", "stopped it"],
            SPAWN_TIMEOUT - Duration::from_millis(200),
            SPAWN_TIMEOUT + Duration::from_secs(5),
        );
        let pid = std::fs::read_to_string(&pid_file).unwrap();
        let proc = PathBuf::from(format!("/proc/{}", pid.trim()));
        assert!(
            !proc.exists(),
            "the `rerun` started (pid {}) was stopped",
            pid.trim()
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
