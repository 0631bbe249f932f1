//! The `lsms` command line: outputs a machine can parse, and bad input that gives a one-line error
//! naming the element or value, with exit code 2.
mod common;
use common::{assert_bad, lsms};
use std::process::Command;

fn reference_text() -> String {
    std::fs::read_to_string(lsms_model::default_urdf_path()).unwrap()
}

fn write_tmp(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("lsms-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn transitions_json_has_the_table_iv_keys() {
    let (code, out, _) = lsms(&["transitions", "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let t1 = v["theta1_star_deg"].as_f64().unwrap();
    let t2 = v["theta2_star_deg"].as_f64().unwrap();
    let t3 = v["theta2_star2_deg"].as_f64().unwrap();
    assert!((t1 + 26.07).abs() < 0.01 && (t2 - 38.93).abs() < 0.01 && (t3 + 31.26).abs() < 0.01);
}

#[test]
fn sweep_csv_switches_configuration_at_the_transition() {
    let (code, out, err) = lsms(&[
        "sweep", "--joint", "elbow", "--from", "-45", "--to", "45", "--step", "1", "--format",
        "csv",
    ]);
    assert_eq!(code, 0, "{err}");
    let mut lines = out.lines();
    assert_eq!(
        lines.next().unwrap(),
        "theta1_deg,theta2_deg,l_a_m,l_b_m,config_a,config_b,twin_l_a_m,twin_l_b_m,contact_d,contact_h,contact_i"
    );
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    assert_eq!(rows.len(), 91);
    for r in &rows {
        let t2: f64 = r[1].parse().unwrap();
        let want = if t2 >= 38.93 {
            "a"
        } else if t2 >= -31.26 {
            "b"
        } else {
            "c"
        };
        assert_eq!(r[5], want, "row {r:?}");
    }
}

#[test]
fn geometry_json_parses() {
    let (code, out, _) = lsms(&["geometry", "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["d_ac_m"].as_f64().unwrap() > 0.9);
}

#[test]
fn urdf_without_a_point_is_refused() {
    let text = reference_text().replace("<link name=\"point_E\"/>", "").replace(
        "<joint name=\"fix_E\" type=\"fixed\">\n    <parent link=\"arm\"/><child link=\"point_E\"/>\n    <origin xyz=\"-0.450000 0.000000 0\" rpy=\"0 0 0\"/>\n  </joint>",
        "",
    );
    assert!(!text.contains("<link name=\"point_E\""));
    let p = write_tmp("no_point.urdf", &text);
    assert_bad(&["transitions", "--urdf", p.to_str().unwrap()], "point_E");
}

#[test]
fn urdf_without_a_joint_is_refused() {
    let text = reference_text().replace("name=\"elbow\"", "name=\"knee\"");
    let p = write_tmp("no_joint.urdf", &text);
    assert_bad(&["geometry", "--urdf", p.to_str().unwrap()], "elbow");
}

#[test]
fn urdf_with_a_non_finite_number_is_refused() {
    let text = reference_text().replace("xyz=\"0.280000 0.100000 0\"", "xyz=\"0.280000 NaN 0\"");
    let p = write_tmp("nan.urdf", &text);
    assert_bad(&["transitions", "--urdf", p.to_str().unwrap()], "fix_J");
}

#[test]
fn urdf_whose_geometry_has_no_transition_is_refused() {
    // A spreader H so long that F, H, I are colinear only with H outside the span F-I.
    let text = reference_text().replace("xyz=\"-0.254325 0.159118 0\"", "xyz=\"0.0 2.5 0\"");
    let p = write_tmp("no_transition.urdf", &text);
    assert_bad(
        &["transitions", "--urdf", p.to_str().unwrap()],
        "spreader H",
    );
}

#[test]
fn command_line_angle_outside_omega_s_is_refused() {
    assert_bad(
        &[
            "sweep", "--joint", "shoulder", "--from", "-60", "--to", "0", "--step", "1",
            "--format", "csv",
        ],
        "-60",
    );
    assert_bad(
        &[
            "sweep", "--joint", "shoulder", "--from", "-10", "--to", "0", "--step", "1",
            "--theta2", "50",
        ],
        "50",
    );
}

#[test]
fn calibrate_writes_a_urdf_that_hits_the_targets() {
    let out = std::env::temp_dir().join(format!("lsms-cal-{}.urdf", std::process::id()));
    let (code, _, err) = lsms(&[
        "calibrate",
        "--theta1-star",
        "-25",
        "--theta2-star",
        "37",
        "--theta2-star2",
        "-30",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, json, _) = lsms(&["transitions", "--json", "--urdf", out.to_str().unwrap()]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert!((v["theta1_star_deg"].as_f64().unwrap() + 25.0).abs() < 1e-6);
    assert!((v["theta2_star_deg"].as_f64().unwrap() - 37.0).abs() < 1e-6);
    assert!((v["theta2_star2_deg"].as_f64().unwrap() + 30.0).abs() < 1e-6);
}

fn run_file(name: &str, text: &str) -> (i32, String, String) {
    let p = write_tmp(name, text);
    lsms(&[
        "run",
        "--plant",
        "analytic",
        "--trajectory",
        p.to_str().unwrap(),
    ])
}

fn assert_run_bad(name: &str, text: &str, needle: &str) {
    let (code, _, err) = run_file(name, text);
    assert_eq!(code, 2, "{name}: {err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    assert!(
        err.contains(needle),
        "{name}: '{err}' should contain '{needle}'"
    );
    assert!(!err.contains("panicked"));
}

const HEADER: &str = "t,theta0_deg,theta1_deg,theta2_deg\n";

#[test]
fn trajectory_with_a_malformed_row_names_the_line() {
    assert_run_bad(
        "malformed.csv",
        &format!("{HEADER}0,0,0,0\n1,0,oops,0\n"),
        "line 3",
    );
    assert_run_bad(
        "columns.csv",
        &format!("{HEADER}0,0,0,0\n1,0,0\n"),
        "line 3",
    );
}

#[test]
fn trajectory_with_non_increasing_time_names_the_line() {
    assert_run_bad(
        "time.csv",
        &format!("{HEADER}0,0,0,0\n2,0,1,0\n# comment\n2,0,2,0\n"),
        "line 5",
    );
}

#[test]
fn trajectory_with_a_nan_names_the_line() {
    assert_run_bad(
        "nan.csv",
        &format!("{HEADER}0,0,0,0\n1,0,NaN,0\n"),
        "line 3",
    );
}

#[test]
fn trajectory_outside_omega_s_names_the_line_and_joint() {
    let (code, _, err) = run_file(
        "outside.csv",
        &format!("{HEADER}0,0,0,0\n10,0,0,10\n20,0,0,50\n"),
    );
    assert_eq!(code, 2);
    assert!(err.contains("line 4") && err.contains("elbow"), "{err}");
    let (code, _, err) = run_file(
        "outside_wp.csv",
        "theta0_deg,theta1_deg,theta2_deg\n0,0,0\n0,-45,0\n",
    );
    assert_eq!(code, 2);
    assert!(err.contains("line 3") && err.contains("shoulder"), "{err}");
}

#[test]
fn run_flies_a_waypoint_file_and_prints_json_statistics() {
    let p = write_tmp(
        "wp.csv",
        "theta0_deg,theta1_deg,theta2_deg\n0,0,0\n5,-30,20\n0,0,0\n",
    );
    let (code, out, err) = lsms(&[
        "run",
        "--plant",
        "analytic",
        "--profile",
        "ideal",
        "--json",
        "--trajectory",
        p.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for key in ["max_deg", "mean_deg", "std_deg"] {
        assert_eq!(v[key].as_array().unwrap().len(), 3);
    }
    assert!(v["max_deg"][1].as_f64().unwrap() < 0.05);
}

/// With point pulleys the twin's cable paths are the analytic lengths and its contacts the analytic
/// configurations (1 µm; contact emerges from the paths, not from the transition angles).
#[test]
fn sweep_twin_columns_agree_with_the_analytic_model_for_point_pulleys() {
    for (joint, held) in [("shoulder", "--theta2"), ("elbow", "--theta1")] {
        let (code, out, err) = lsms(&[
            "sweep",
            "--joint",
            joint,
            "--from",
            "-40",
            "--to",
            "40",
            "--step",
            "0.5",
            held,
            "5",
            "--pulley-radius",
            "0",
            "--format",
            "csv",
        ]);
        assert_eq!(code, 0, "{err}");
        for l in out.lines().skip(1) {
            let r: Vec<&str> = l.split(',').collect();
            let f = |i: usize| r[i].parse::<f64>().unwrap();
            assert!(
                (f(2) - f(6)).abs() < 1e-6 && (f(3) - f(7)).abs() < 1e-6,
                "{l}"
            );
            let cfg_b = match (r[9], r[10]) {
                ("0", "0") => "a",
                ("0", "1") => "b",
                _ => "c",
            };
            assert_eq!(r[4] == "b", r[8] == "1", "{l}");
            assert_eq!(r[5], cfg_b, "{l}");
        }
    }
}

/// With the URDF's 20 mm pulleys spreader D engages earlier than the point-pulley θ1* (the modelling
/// error of the point-pulley assumption): the twin's contact with D starts above θ1*.
#[test]
fn sweep_twin_columns_show_the_finite_pulley_shift() {
    let (code, out, err) = lsms(&[
        "sweep", "--joint", "shoulder", "--from", "-40", "--to", "0", "--step", "0.25", "--format",
        "csv",
    ]);
    assert_eq!(code, 0, "{err}");
    let first_free = out
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(String::from).collect::<Vec<_>>())
        .find(|r| r[8] == "0")
        .map(|r| r[0].parse::<f64>().unwrap())
        .unwrap();
    assert!(
        first_free > -26.07 + 1.0,
        "contact with D ends at {first_free} deg"
    );
}

#[test]
fn a_closed_output_pipe_ends_quietly_and_a_full_device_is_an_error() {
    use std::io::{BufRead, BufReader};
    use std::process::Stdio;
    // `lsms sweep … | head -1`: the reader goes away after one line.
    let mut child = Command::new(env!("CARGO_BIN_EXE_lsms"))
        .args([
            "sweep", "--joint", "elbow", "--from", "-45", "--to", "45", "--step", "0.01",
            "--format", "csv",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("runs");
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert!(first.starts_with("theta1_deg,"), "{first}");
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "stderr: {err}");
    assert!(err.is_empty(), "stderr: {err}");
    // Output to a full device (a private one, made with mknod: never the machine's /dev): exit
    // code 1 and one line naming the cause.
    let dir = std::env::temp_dir().join(format!("lsms-cli-full-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let node = dir.join("full");
    let made = Command::new("mknod")
        .arg(&node)
        .args(["c", "1", "7"])
        .status()
        .is_ok_and(|s| s.success());
    if made {
        let full = std::fs::OpenOptions::new().write(true).open(&node).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_lsms"))
            .args(["transitions"])
            .stdout(full)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "stderr: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains("No space left"), "{err}");
    } else {
        eprintln!("skipped the full-device case: mknod needs root");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_failed_run_leaves_an_existing_csv_untouched() {
    // A trajectory that the envelope check refuses never writes its log.
    let traj = write_tmp(
        "refused.csv",
        "t,theta0_deg,theta1_deg,theta2_deg\n0,0,0,0\n10,0,80,0\n",
    );
    let log = write_tmp("existing_log.csv", "precious\n");
    let (code, _, err) = lsms(&[
        "run",
        "--plant",
        "analytic",
        "--trajectory",
        traj.to_str().unwrap(),
        "--csv",
        log.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(std::fs::read_to_string(&log).unwrap(), "precious\n");
}

#[test]
fn work_of_unbounded_size_is_refused_before_it_starts() {
    // A run longer than the runner's tick limit (runner::MAX_TICKS).
    let long = write_tmp(
        "long.csv",
        "t,theta0_deg,theta1_deg,theta2_deg\n0,0,0,0\n10000000,0,0,0\n",
    );
    assert_bad(
        &[
            "run",
            "--plant",
            "analytic",
            "--trajectory",
            long.to_str().unwrap(),
        ],
        "control ticks",
    );
    // A sweep of 10^14 rows, a validation that never ends, a physics rate of 1 Hz.
    assert_bad(
        &[
            "sweep", "--joint", "elbow", "--from", "-45", "--to", "45", "--step", "1e-12",
        ],
        "--step",
    );
    assert_bad(&["validate", "--rate", "1e-9"], "--rate");
    assert_bad(&["validate", "--physics-hz", "1"], "--physics-hz");
    assert_bad(&["suite", "--payload", "1e308"], "--payload");
    assert_bad(&["suite", "--gravity", "jupiter"], "--gravity");
}

#[test]
fn only_regular_files_are_read_as_input() {
    let dir = std::env::temp_dir().join(format!("lsms-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fifo = dir.join("fifo.csv");
    let _ = std::fs::remove_file(&fifo);
    let made = Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .map(|s| s.success());
    if made.unwrap_or(false) {
        // Without the check, opening a FIFO with no writer blocks forever.
        assert_bad(
            &["run", "--trajectory", fifo.to_str().unwrap()],
            "not a regular file",
        );
        assert_bad(
            &["geometry", "--urdf", fifo.to_str().unwrap()],
            "not a regular file",
        );
    }
    assert_bad(
        &["geometry", "--urdf", dir.to_str().unwrap()],
        "not a regular file",
    );
    // A byte-order mark before the header is not an unknown header.
    let bom = write_tmp(
        "bom.csv",
        "\u{feff}t,theta0_deg,theta1_deg,theta2_deg\n0,0,0,0\n2,0,1,0\n",
    );
    let (code, _, err) = lsms(&[
        "run",
        "--plant",
        "analytic",
        "--trajectory",
        bom.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn transitions_of_the_sheave_model_have_the_same_keys_and_move_d_and_i() {
    let (code, point, err) = lsms(&["transitions", "--json"]);
    assert_eq!(code, 0, "{err}");
    let (code, sheave, err) = lsms(&["transitions", "--json", "--model", "sheave"]);
    assert_eq!(code, 0, "{err}");
    let p: serde_json::Value = serde_json::from_str(&point).unwrap();
    let s: serde_json::Value = serde_json::from_str(&sheave).unwrap();
    let keys = |v: &serde_json::Value| v.as_object().unwrap().keys().cloned().collect::<Vec<_>>();
    assert_eq!(keys(&p), keys(&s));
    let f = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap();
    // Finite pulleys shift D and I by degrees; H and I have equal radii, so θ2** stays.
    assert!(f(&s, "theta1_star_deg") - f(&p, "theta1_star_deg") > 1.0);
    assert!(f(&s, "theta2_star_deg") - f(&p, "theta2_star_deg") > 1.0);
    assert!((f(&s, "theta2_star2_deg") - f(&p, "theta2_star2_deg")).abs() < 1e-6);
}

#[test]
fn the_controller_believes_its_own_urdf_and_the_plant_keeps_the_other() {
    // A belief whose θ1* is −24°: the controller switches there, the plant's contact stays at the
    // plant's geometry (point pulleys in the ideal profile: −26.07°).
    let dir = std::env::temp_dir().join(format!("lsms-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let belief = dir.join("belief.urdf");
    let (code, _, err) = lsms(&[
        "calibrate",
        "--theta1-star",
        "-24",
        "--theta2-star",
        "38.93",
        "--theta2-star2",
        "-31.26",
        "--out",
        belief.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, out, err) = lsms(&[
        "suite",
        "--test",
        "shoulder",
        "--time-scale",
        "0.2",
        "--profile",
        "ideal",
        "--controller-urdf",
        belief.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let first = |believed: bool| {
        v["shoulder"]["switches"]
            .as_array()
            .unwrap()
            .iter()
            .find(|x| x["cable"] == "A" && x["believed"] == believed)
            .map(|x| x["theta1_deg"].as_f64().unwrap())
            .unwrap()
    };
    assert!(
        (first(true) - -24.0).abs() < 0.05,
        "believed at {}",
        first(true)
    );
    assert!(
        (first(false) - -26.07).abs() < 0.05,
        "contact at {}",
        first(false)
    );
}

#[test]
fn a_trajectory_the_motors_cannot_fly_is_refused_before_the_run() {
    // The shoulder test five times faster: inside Ω_s and within the (relaxed) joint-rate limits,
    // but motor A would need more than its 300 rad/s through the cable geometry.
    assert_bad(
        &["suite", "--test", "shoulder", "--time-scale", "0.2"],
        "motor A would need",
    );
    // The analytic plant has ideal motors: the same trajectory flies.
    let (code, _, err) = lsms(&[
        "suite",
        "--test",
        "shoulder",
        "--time-scale",
        "0.2",
        "--plant",
        "analytic",
    ]);
    assert_eq!(code, 0, "{err}");
}

/// `--fault`: a bad kind, target or time, a time outside the run, or a plant that cannot take faults
/// gives one line naming the flag and the value, exit 2.
#[test]
fn bad_faults_are_refused_naming_the_flag_and_value() {
    let p = write_tmp(
        "fault.csv",
        "t,theta0_deg,theta1_deg,theta2_deg\n0,0,0,0\n0.5,0,0,0\n8.5,12,10,14\n",
    );
    let traj = p.to_str().unwrap();
    for (value, says) in [
        ("cut:C@3", "cable"),
        ("stall:Q@3", "motor"),
        ("encoder-stuck:knee@3", "joint"),
        ("melt@3", "unknown fault"),
        ("cut:A", "@T"),
        ("cut:A@x", "not a number"),
        ("cut:A@inf", "finite"),
        ("cut:A@9", "outside the run"),
    ] {
        assert_bad(&["run", "--trajectory", traj, "--fault", value], value);
        assert_bad(&["run", "--trajectory", traj, "--fault", value], says);
    }
    assert_bad(
        &[
            "run",
            "--trajectory",
            traj,
            "--plant",
            "analytic",
            "--fault",
            "cut:A@3",
        ],
        "wrap cables",
    );
    assert_bad(
        &["suite", "--test", "waist", "--fault", "payload-drop@95"],
        "test waist",
    );
}

/// `lsms run --fault stall:A@3 --json`: the fault and the supervisor's detection are in the
/// output's events, in time order, and the run ends normally (exit 0).
#[test]
fn a_fault_and_its_detection_are_reported_in_the_json_events() {
    let p = write_tmp(
        "fault_run.csv",
        "t,theta0_deg,theta1_deg,theta2_deg\n0,0,0,0\n0.5,0,0,0\n8.5,12,10,14\n",
    );
    let (code, out, err) = lsms(&[
        "run",
        "--json",
        "--trajectory",
        p.to_str().unwrap(),
        "--fault",
        "stall:A@3",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let ev = v["events"].as_array().unwrap();
    assert_eq!(ev.len(), 2, "{ev:?}");
    assert_eq!(ev[0]["fault"], "stall:A");
    assert_eq!(ev[1]["detection"], "motor-stall");
    let (t0, t1) = (ev[0]["t"].as_f64().unwrap(), ev[1]["t"].as_f64().unwrap());
    assert!(t0 == 3.0 && (t0..t0 + 0.05).contains(&t1), "{t0} {t1}");
}

/// `lsms stability --json` per law: the paper's loop has the plant's 10 states, the L1
/// augmentation adds 6 per joint (5 with a first-order filter) and the integral term 1; each names
/// its law, and on the hardware
/// L35 each is stable along the all-joints test. The paper's worst pose is the one
/// docs/stability.md quotes.
#[test]
fn stability_json_names_the_law_and_its_states() {
    for (law, states) in [
        ("paper", 10),
        ("l1", 28),
        ("l1:order=1,cutoff_hz=0.1", 25),
        ("integral", 13),
    ] {
        let (code, out, err) = lsms(&["stability", "--law", law, "--json"]);
        assert_eq!(code, 0, "{law}: {err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(v["schema"], "lsms.stability/1");
        let kind = law.split(':').next().unwrap();
        assert!(v["law"].as_str().unwrap().starts_with(kind), "{v}");
        assert_eq!(v["states"], states, "{law}");
        assert_eq!(v["unstable"], 0, "{law}");
        assert!(v["worst"]["max_modulus"].as_f64().unwrap() < 1.0, "{law}");
        if law == "paper" {
            let th: Vec<f64> = v["worst"]["theta_deg"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            assert!(
                (th[1] + 34.0).abs() < 1e-9 && (th[2] - 42.0).abs() < 1e-9,
                "{th:?}"
            );
        }
    }
    assert_bad(&["stability", "--law", "pid"], "--law");
    assert_bad(&["stability", "--poses", "1"], "--poses 1");
    assert_bad(&["stability", "--grid", "61"], "--grid 61");
}

/// A law with parameters (`--law l1:order=1,cutoff_hz=0.3`): the analysis finds the first-order L1
/// filter at 0.3 Hz
/// unstable along the shoulder test, and `suite` and `montecarlo` refuse to fly it (exit 2, naming
/// the growing mode), unless forced; bad parameters are one-line errors naming them.
#[test]
fn a_law_with_parameters_is_analysed_and_refused_before_flight() {
    let (code, out, err) = lsms(&[
        "stability",
        "--law",
        "l1:order=1,cutoff_hz=0.3",
        "--test",
        "shoulder",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["law"].as_str().unwrap().contains("C(s) 0.3 Hz"), "{v}");
    assert!(v["unstable"].as_u64().unwrap() > 0, "{v}");
    assert!(v["worst"]["growth_per_s"].as_f64().unwrap() > 0.0, "{v}");
    let (code, _, err) = lsms(&[
        "suite",
        "--test",
        "shoulder",
        "--law",
        "l1:order=1,cutoff_hz=0.3",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("unstable") && err.contains("grows at"),
        "{err}"
    );
    let dir = std::env::temp_dir().join(format!("lsms-cli-law-{}", std::process::id()));
    let out_dir = dir.join("mc");
    let (code, _, err) = lsms(&[
        "montecarlo",
        "--runs",
        "1",
        "--test",
        "shoulder",
        "--law",
        "l1:order=1,cutoff_hz=0.3",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("unstable"), "{err}");
    assert!(!out_dir.exists(), "a refused study writes nothing");
    assert_bad(&["suite", "--law", "l1:cutoff_hz=0"], "cutoff_hz");
    assert_bad(&["suite", "--law", "l1:cutof=1"], "cutof");
    assert_bad(&["suite", "--law", "l1:order=3"], "order = 3");
    assert_bad(&["suite", "--law", "l1:order=1.5"], "order = 1.5");
    assert_bad(&["suite", "--law", "integral:ki_ratio=x"], "ki_ratio");
    assert_bad(&["suite", "--law", "paper:a_s=1"], "a_s");
}
