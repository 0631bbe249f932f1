//! The hostile-URDF corpus (`tests/corpus`) through the model crate itself: every hostile case is
//! refused by [`CraneModel::from_urdf_str`] with one line that names the fault, without a panic,
//! and every mutation the loader must accept loads. The command line's test (the workspace's
//! `tests/hostile_urdf.rs`) runs the same corpus through `lsms geometry --urdf FILE`.

mod corpus;
#[path = "corpus/rng.rs"]
mod rng;
use lsms_model::CraneModel;
use std::collections::BTreeMap;

/// The corpus's default seed (the same as the command line's test).
const DEFAULT_SEED: u64 = 0x1157_2011;

#[test]
fn hostile_urdfs_are_refused_by_the_model_crate_naming_the_fault() {
    let seed = rng::seed("HOSTILE_URDF_SEED", DEFAULT_SEED);
    println!("hostile URDF seed: {seed} (set HOSTILE_URDF_SEED to replay another)");
    let reference = std::fs::read_to_string(lsms_model::default_urdf_path()).unwrap();
    let (cases, accepted) = corpus::cases(&reference, seed);
    let mut failures = Vec::new();
    let mut per_class: BTreeMap<&str, usize> = BTreeMap::new();
    for case in &cases {
        *per_class.entry(case.class).or_default() += 1;
        let loaded = std::panic::catch_unwind(|| CraneModel::from_urdf_str(&case.text));
        match loaded {
            Err(_) => failures.push(format!("[{}] {}: panicked", case.class, case.label)),
            Ok(Ok(_)) => failures.push(format!("[{}] {}: accepted", case.class, case.label)),
            Ok(Err(e)) => {
                let msg = e.to_string();
                let missing: Vec<&String> = case
                    .needles
                    .iter()
                    .filter(|n| !msg.contains(n.as_str()))
                    .collect();
                if msg.lines().count() != 1 || !missing.is_empty() {
                    failures.push(format!(
                        "[{}] {}: missing {missing:?} or not one line: {msg}",
                        case.class, case.label
                    ));
                }
            }
        }
    }
    for case in &accepted {
        if let Err(e) = CraneModel::from_urdf_str(&case.text) {
            failures.push(format!("[{}] {}: should load: {e}", case.class, case.label));
        }
    }
    println!("hostile URDF cases by class, refused by the model crate: {per_class:?}");
    assert!(
        failures.is_empty(),
        "{} failure(s):\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert!(
        cases.len() >= 200,
        "at least 200 hostile cases (have {})",
        cases.len()
    );
}

/// The motor encoders and load cells of `<lsms>`: the L35's declarations load as the defaults a
/// URDF without them gets; an unknown motor or cable, a second declaration and an unknown element
/// are one-line errors naming them.
#[test]
fn motor_encoders_and_load_cells_are_read_and_bad_ones_refused() {
    let reference = std::fs::read_to_string(lsms_model::default_urdf_path()).unwrap();
    let crane = CraneModel::from_urdf_str(&reference).unwrap();
    assert_eq!(
        crane.motor_encoders,
        lsms_model::urdf::EncoderSpec::L35_MOTORS
    );
    assert_eq!(
        crane.load_cells,
        [lsms_model::urdf::EncoderSpec::L35_LOAD_CELL; 2]
    );
    let without: String = reference
        .lines()
        .filter(|l| !l.contains("<motor_encoder") && !l.contains("<load_cell"))
        .map(|l| format!("{l}\n"))
        .collect();
    let bare = CraneModel::from_urdf_str(&without).unwrap();
    assert_eq!(bare.motor_encoders, crane.motor_encoders);
    assert_eq!(bare.load_cells, crane.load_cells);
    let line = r#"<load_cell cable="B" noise="0" quantum="0" rate="400" latency="0"/>"#;
    assert!(reference.contains(line));
    let cases = [
        (
            reference.replace(r#"<motor_encoder motor="A""#, r#"<motor_encoder motor="C""#),
            vec!["motor_encoder", "'C'", "waist, A, B"],
        ),
        (
            reference.replace(line, &line.replace(r#"cable="B""#, r#"cable="D""#)),
            vec!["load_cell", "'D'", "A, B"],
        ),
        (
            reference.replace(line, &format!("{line}\n    {line}")),
            vec!["load_cell", "declared twice"],
        ),
        (
            reference.replace(line, &line.replace(r#"noise="0""#, r#"noise="-2""#)),
            vec![r#"<load_cell cable="B"> noise"#],
        ),
        (
            reference.replace(line, &line.replace(r#"noise="0""#, r#"noise="5000""#)),
            vec![r#"<load_cell cable="B"> noise"#, "N"],
        ),
        (
            reference.replace(line, &line.replace("load_cell", "strain_gauge")),
            vec!["strain_gauge", "<load_cell>"],
        ),
    ];
    for (text, needles) in cases {
        let err = CraneModel::from_urdf_str(&text).unwrap_err().to_string();
        assert_eq!(err.lines().count(), 1, "{err}");
        for n in needles {
            assert!(err.contains(n), "{err} lacks {n}");
        }
    }
}
