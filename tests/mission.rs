//! `lsms mission`: the JSON report's keys for scripts, the CSV log, and refusals that exit 2 in one
//! line and write no output file.
mod common;
use common::{assert_bad, lsms};
use std::path::PathBuf;

fn example(name: &str) -> String {
    format!("{}/examples/missions/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("lsms-mission-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn the_json_report_gives_each_place_its_error_and_estimate() {
    let d = scratch("json");
    let csv = d.join("ticks.csv");
    let loads = d.join("loads.csv");
    let (code, out, err) = lsms(&[
        "mission",
        &example("pick_and_place.toml"),
        "--json",
        "--csv",
        csv.to_str().unwrap(),
        "--loads-csv",
        loads.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["schema"], "lsms.mission/1");
    assert_eq!(v["completed"], true);
    assert_eq!(v["law"], "paper");
    let places = v["places"].as_array().unwrap();
    assert_eq!(places.len(), 1);
    let p = &places[0];
    assert_eq!(p["payload_kg"], 20.0);
    let e = p["placement_error_mm"].as_f64().unwrap();
    assert!((0.0..=10.0).contains(&e), "{e}");
    let m = p["payload_estimate_kg"].as_f64().unwrap();
    assert!((m - 20.0).abs() <= 0.4, "{m}");
    assert_eq!(v["legs"].as_array().unwrap().len(), 11);
    // The log: a header and one row per control tick of the 160 s mission at 400 Hz.
    let log = std::fs::read_to_string(&csv).unwrap();
    let duration = v["duration_s"].as_f64().unwrap();
    let rows = log.lines().count() - 1;
    assert!(
        (rows as f64 - 400.0 * duration).abs() <= 2.0,
        "{rows} rows for {duration} s"
    );
    // The loads: a row per tick; held with the box in the air (the dwell), the kingpost's base
    // carries the whole crane and the box (z down: the base pushes up).
    let text = std::fs::read_to_string(&loads).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 20);
    let fz = header.iter().position(|c| *c == "base_fz_n").unwrap();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert!((rows.len() as f64 - 400.0 * duration).abs() <= 2.0);
    let dwell = v["legs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|l| l["kind"] == "dwell")
        .unwrap();
    let (t0, dt) = (
        dwell["t0_s"].as_f64().unwrap(),
        dwell["duration_s"].as_f64().unwrap(),
    );
    let held: Vec<f64> = rows
        .iter()
        .filter(|r| r[0] >= t0 + 0.5 && r[0] <= t0 + dt)
        .map(|r| r[fz])
        .collect();
    let mean = held.iter().sum::<f64>() / held.len() as f64;
    let crane = lsms_model::CraneModel::builtin();
    let weight = (crane.links.iter().map(|l| l.mass).sum::<f64>() + 20.0) * 1.62;
    assert!(
        (mean + weight).abs() <= 0.01 * weight,
        "base fz {mean} N, weight {weight} N"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_refused_mission_exits_2_in_one_line_and_writes_nothing() {
    let d = scratch("bad");
    let text = std::fs::read_to_string(example("pick_and_place.toml")).unwrap();
    let cases = [
        (
            text.replace("kg = 20.0", "kg = 50.0"),
            "rated load of 35 kg",
        ),
        (text.replace("kind = \"pick\"", "kind = \"grab\""), "grab"),
        (
            text.replace("half_side = 0.15", "half_side = 0.15\nheight = 1"),
            "height",
        ),
        (
            text.replace("kind = \"pick\"\nkg = 20.0", "kind = \"dwell\"\ns = 1.0"),
            "nothing on the hook",
        ),
        (text.replace("by = 0.25", "by = 3.0"), "K's path"),
    ];
    let csv = d.join("ticks.csv");
    let rrd = d.join("run.rrd");
    let loads = d.join("loads.csv");
    // An unknown law is a usage error before anything is flown.
    assert_bad(
        &[
            "mission",
            &example("pick_and_place.toml"),
            "--law",
            "pid",
            "--csv",
            csv.to_str().unwrap(),
        ],
        "--law",
    );
    assert!(!csv.exists());
    for (k, (mission, needle)) in cases.iter().enumerate() {
        let f = d.join(format!("m{k}.toml"));
        std::fs::write(&f, mission).unwrap();
        assert_bad(
            &[
                "mission",
                f.to_str().unwrap(),
                "--csv",
                csv.to_str().unwrap(),
                "--rrd",
                rrd.to_str().unwrap(),
                "--loads-csv",
                loads.to_str().unwrap(),
            ],
            needle,
        );
        assert!(
            !csv.exists() && !rrd.exists() && !loads.exists(),
            "case {k} wrote an output"
        );
    }
    assert_bad(
        &["mission", d.join("none.toml").to_str().unwrap()],
        "none.toml",
    );
    assert_bad(
        &["mission", &example("survey.toml"), "--gravity", "nan"],
        "--gravity",
    );
    std::fs::remove_dir_all(&d).unwrap();
}
