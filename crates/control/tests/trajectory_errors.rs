//! The messages of `TrajectoryError` are part of the program's output: they must stay byte for byte
//! what the hand-written `Display` gave before the error moved to `thiserror`.
//!
//! `data/trajectory_error_messages.txt` was rendered by that old implementation from exactly the
//! variants `variants()` builds here (joints were then indices 0, 1, 2 = waist, shoulder, elbow),
//! one message per line, in this order.
use lsms_control::trajectory::{TrajectoryError as E, ROWS_HEADER, WAYPOINTS_HEADER};
use lsms_control::Joint;

const GOLDEN: &str = include_str!("data/trajectory_error_messages.txt");

/// Every variant, with ordinary, signed-zero, tiny, huge and non-finite numbers, every joint, and
/// both sides (and the tie and NaN cases) of the envelope bound.
fn variants() -> Vec<E> {
    let floats = [
        0.0,
        -0.0,
        1.0,
        -2.5,
        0.1 + 0.2,
        1e-300,
        1.5e20,
        3.2,
        std::f64::consts::PI,
        -1e-7,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    let mut v: Vec<E> = vec![
        E::EmptyFile {
            expected: ROWS_HEADER,
        },
        E::EmptyFile {
            expected: WAYPOINTS_HEADER,
        },
        E::MissingHeader {
            line: 3,
            expected: ROWS_HEADER,
        },
        E::MissingHeader {
            line: 1,
            expected: WAYPOINTS_HEADER,
        },
        E::UnknownHeader {
            line: 1,
            found: "time,a,b,c".into(),
            expected: ROWS_HEADER,
        },
        E::UnknownHeader {
            line: 12,
            found: "".into(),
            expected: WAYPOINTS_HEADER,
        },
        E::NoData { line: 1 },
        E::NoData { line: 0 },
        E::ColumnCount {
            line: 5,
            found: 3,
            expected: 4,
        },
        E::ColumnCount {
            line: 2,
            found: 4,
            expected: 7,
        },
        E::BadNumber {
            line: 3,
            column: 3,
            name: "theta1_deg",
            text: "x3".into(),
        },
        E::BadNumber {
            line: 9,
            column: 1,
            name: "t",
            text: "".into(),
        },
        E::NonFinite {
            line: 3,
            column: 4,
            name: "theta2_deg",
            text: "-inf".into(),
        },
        E::NonFinite {
            line: 2,
            column: 7,
            name: "theta2_dot_deg_s",
            text: "NaN".into(),
        },
        E::TooFewPoints {
            found: 0,
            needed: 1,
        },
        E::TooFewPoints {
            found: 1,
            needed: 2,
        },
        E::NonFiniteInput { index: 0 },
        E::NonFiniteInput { index: 17 },
        E::MixedRates { index: 1 },
    ];
    for &a in &floats {
        for &b in &[0.0, 3.5, -1.0, f64::NAN] {
            v.push(E::NonIncreasingTime {
                line: 7,
                t: a,
                prev: b,
            });
            v.push(E::NotIncreasing {
                index: 4,
                t: a,
                prev: b,
            });
        }
    }
    for joint in Joint::ALL {
        for quantity in ["rate_max", "accel_max"] {
            for &value in &floats {
                v.push(E::InvalidLimits {
                    joint,
                    quantity,
                    value,
                });
            }
        }
        for &t in &[0.0, 1.0, 1.23456789, -3.00005, 1e9, f64::NAN] {
            for &(value, b) in &[
                (1.0, 0.5),
                (-0.3, -0.2),
                (0.5, 0.5),
                (f64::NAN, 0.1),
                (0.2, f64::NAN),
                (1.0471975511965976, 1.0471975511965976 - 1e-9),
                (f64::INFINITY, 1.0),
                (-1e-12, 0.0),
            ] {
                v.push(E::OutsideEnvelope {
                    t,
                    joint,
                    value,
                    bound: b,
                });
                v.push(E::RateLimit {
                    t,
                    joint,
                    value,
                    limit: b,
                });
                v.push(E::AccelLimit {
                    t,
                    joint,
                    value,
                    limit: b,
                });
            }
        }
    }
    v
}

#[test]
fn every_message_is_byte_identical_to_the_hand_written_display() {
    let v = variants();
    let golden: Vec<&str> = GOLDEN.lines().collect();
    assert_eq!(v.len(), golden.len());
    for (e, want) in v.iter().zip(golden) {
        assert_eq!(e.to_string(), want, "{e:?}");
    }
}

#[test]
fn one_message_per_variant_spelled_out() {
    let cases: [(E, &str); 16] = [
        (
            E::EmptyFile {
                expected: ROWS_HEADER,
            },
            "empty file: expected header `t,theta0_deg,theta1_deg,theta2_deg[,theta0_dot_deg_s,theta1_dot_deg_s,theta2_dot_deg_s]`",
        ),
        (
            E::MissingHeader {
                line: 1,
                expected: WAYPOINTS_HEADER,
            },
            "line 1: missing header: expected `[t,]theta0_deg,theta1_deg,theta2_deg` before the data",
        ),
        (
            E::UnknownHeader {
                line: 1,
                found: "time,a,b,c".into(),
                expected: WAYPOINTS_HEADER,
            },
            "line 1: unknown header `time,a,b,c`: expected `[t,]theta0_deg,theta1_deg,theta2_deg`",
        ),
        (E::NoData { line: 1 }, "line 1: header but no data rows"),
        (
            E::ColumnCount {
                line: 5,
                found: 3,
                expected: 4,
            },
            "line 5: malformed row: 3 columns, expected 4",
        ),
        (
            E::BadNumber {
                line: 3,
                column: 3,
                name: "theta1_deg",
                text: "x3".into(),
            },
            "line 3: malformed row: column 3 (theta1_deg) `x3` is not a number",
        ),
        (
            E::NonFinite {
                line: 3,
                column: 4,
                name: "theta2_deg",
                text: "-inf".into(),
            },
            "line 3: column 4 (theta2_deg) is not finite: `-inf`",
        ),
        (
            E::NonIncreasingTime {
                line: 7,
                t: 3.2,
                prev: 3.5,
            },
            "line 7: time 3.2 s is not after the previous row's 3.5 s",
        ),
        (
            E::TooFewPoints {
                found: 0,
                needed: 1,
            },
            "need at least 1 point(s) to build a trajectory, got 0",
        ),
        (
            E::NonFiniteInput { index: 2 },
            "point 2: time, angle or rate is not finite",
        ),
        (
            E::NotIncreasing {
                index: 1,
                t: 0.0,
                prev: 0.0,
            },
            "point 1: time 0 s is not after the previous point's 0 s",
        ),
        (
            E::MixedRates { index: 1 },
            "row 1: rates must be given for every row or for none",
        ),
        (
            E::InvalidLimits {
                joint: Joint::Shoulder,
                quantity: "rate_max",
                value: -1.0,
            },
            "invalid limits: shoulder rate_max = -1 must be finite and > 0",
        ),
        (
            E::OutsideEnvelope {
                t: 1.0,
                joint: Joint::Shoulder,
                value: 1.0,
                bound: 0.5,
            },
            "t = 1.0000 s: shoulder angle leaves the safe envelope, reaching 57.296° vs max 28.648°",
        ),
        (
            E::RateLimit {
                t: 0.5,
                joint: Joint::Waist,
                value: 0.9375,
                limit: 0.5,
            },
            "t = 0.5000 s: waist rate reaches 53.715°/s vs limit ±28.648°/s",
        ),
        (
            E::AccelLimit {
                t: 0.25,
                joint: Joint::Elbow,
                value: -1.5,
                limit: 1.0,
            },
            "t = 0.2500 s: elbow acceleration reaches -85.944°/s² vs limit ±57.296°/s²",
        ),
    ];
    for (e, want) in cases {
        assert_eq!(e.to_string(), want, "{e:?}");
    }
}
