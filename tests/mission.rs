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
    let (code, out, err) = lsms(&[
        "mission",
        &example("pick_and_place.toml"),
        "--json",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["schema"], "lsms.mission/1");
    assert_eq!(v["completed"], true);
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
            ],
            needle,
        );
        assert!(!csv.exists() && !rrd.exists(), "case {k} wrote an output");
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
