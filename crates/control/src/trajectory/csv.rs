//! Trajectory files: sampled tables ([`parse_csv`], [`Trajectory::from_csv`]) and waypoint lists
//! ([`parse_waypoints_csv`]). Angles are in degrees (rates in °/s) in the file and radians after
//! parsing; blank lines and `#` lines are ignored; errors name the 1-based line and column. The
//! `csv` crate splits the records (so quoted fields read too); this module checks and converts them.

use super::{Blend, Limits, Row, Trajectory, TrajectoryError, Waypoint, WaypointSet};
use crate::SafeEnvelope;

/// Header of a sampled-table CSV file (the three rate columns are optional).
pub const ROWS_HEADER: &str =
    "t,theta0_deg,theta1_deg,theta2_deg[,theta0_dot_deg_s,theta1_dot_deg_s,theta2_dot_deg_s]";

/// Header of a waypoint CSV file (the leading time column is optional).
pub const WAYPOINTS_HEADER: &str = "[t,]theta0_deg,theta1_deg,theta2_deg";

/// Largest |t| (s) a trajectory file may give: beyond it the control ticks, 2.5 ms apart, would
/// fall between representable times (the spacing of f64 near 10⁹ s is 1.2·10⁻⁷ s).
pub const MAX_ABS_TIME: f64 = 1e9;

/// Column names of a sampled table in file order: time, angles, rates.
const ROW_COLS: [&str; 7] = [
    "t",
    "theta0_deg",
    "theta1_deg",
    "theta2_deg",
    "theta0_dot_deg_s",
    "theta1_dot_deg_s",
    "theta2_dot_deg_s",
];

/// The column layouts a header may announce.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Columns {
    /// `t,theta0_deg,theta1_deg,theta2_deg`.
    Timed,
    /// `t,theta0_deg,theta1_deg,theta2_deg,theta0_dot_deg_s,theta1_dot_deg_s,theta2_dot_deg_s`.
    TimedWithRates,
    /// `theta0_deg,theta1_deg,theta2_deg`.
    Untimed,
}

impl Columns {
    /// The column names, in file order.
    fn names(self) -> &'static [&'static str] {
        match self {
            Columns::Timed => &ROW_COLS[..4],
            Columns::TimedWithRates => &ROW_COLS[..],
            Columns::Untimed => &ROW_COLS[1..4],
        }
    }
}

/// Non-blank, non-comment lines as (1-based line number, trimmed text).
fn content_lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    text.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| is_content(l))
}

/// Whether a line holds data or a header: neither blank nor a `#` comment once trimmed.
fn is_content(line: &str) -> bool {
    let l = line.trim();
    !l.is_empty() && !l.starts_with('#')
}

/// One record of a trajectory file: its 1-based line and its fields, trimmed.
type Record = (usize, csv::StringRecord);

/// The records of a file, split by the `csv` crate, each with its 1-based line in `text` (the last
/// line of a record a quoted line end spans). Blank and `#` lines are emptied first, their line ends
/// kept so that the reader counts the file's lines, and the reader skips empty lines. A bare CR
/// (classic Mac line ends) is refused, naming its line.
fn records(text: &str) -> Result<Vec<Record>, TrajectoryError> {
    let bytes = text.as_bytes();
    if let Some(i) =
        (0..bytes.len()).find(|&i| bytes[i] == b'\r' && bytes.get(i + 1) != Some(&b'\n'))
    {
        let line = 1 + bytes[..i].iter().filter(|&&b| b == b'\n').count();
        return Err(TrajectoryError::CrLineEnds { line });
    }
    let kept: String = text
        .split_inclusive('\n')
        .map(|l| if is_content(l) { l } else { "\n" })
        .collect();
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(kept.as_bytes());
    let mut out = Vec::new();
    let mut record = csv::StringRecord::new();
    loop {
        let read = reader.read_record(&mut record);
        // The reader's position is past the record's line end, and the line it counts there is
        // the next one; a record at the end of a file without a final line end is on the last.
        let end = reader.position();
        let past_line_end = (end.byte() as usize)
            .checked_sub(1)
            .is_some_and(|i| kept.as_bytes().get(i) == Some(&b'\n'));
        let line = end.line() as usize - usize::from(past_line_end);
        match read {
            Ok(false) => return Ok(out),
            Ok(true) => out.push((line, record.clone())),
            Err(e) => {
                return Err(TrajectoryError::Unreadable {
                    line,
                    reason: e.to_string(),
                })
            }
        }
    }
}

/// The text of line `line` (1-based) of `text`, trimmed.
fn line_text(text: &str, line: usize) -> &str {
    text.lines()
        .nth(line.saturating_sub(1))
        .unwrap_or("")
        .trim()
}

/// Reads the header, the first record: returns its line number and which of the `accepted` layouts
/// it announces.
fn read_header(
    text: &str,
    records: &mut impl Iterator<Item = Record>,
    accepted: &[Columns],
    expected: &'static str,
) -> Result<(usize, Columns), TrajectoryError> {
    let Some((line, record)) = records.next() else {
        return Err(TrajectoryError::EmptyFile { expected });
    };
    let fields: Vec<String> = record.iter().map(str::to_ascii_lowercase).collect();
    if let Some(&columns) = accepted.iter().find(|c| {
        let h = c.names();
        h.len() == fields.len() && h.iter().zip(&fields).all(|(a, b)| *a == b)
    }) {
        return Ok((line, columns));
    }
    if fields.iter().all(|f| f.parse::<f64>().is_ok()) {
        Err(TrajectoryError::MissingHeader { line, expected })
    } else {
        Err(TrajectoryError::UnknownHeader {
            line,
            found: crate::quote_input(line_text(text, line)),
            expected,
        })
    }
}

/// Parses one data row with the given column names into `out[..names.len()]`.
fn parse_fields(
    (line, record): &Record,
    names: &[&'static str],
    out: &mut [f64; 7],
) -> Result<(), TrajectoryError> {
    let line = *line;
    let found = record.len();
    if found != names.len() {
        return Err(TrajectoryError::ColumnCount {
            line,
            found,
            expected: names.len(),
        });
    }
    for (i, f) in record.iter().enumerate() {
        let v: f64 = f.parse().map_err(|_| TrajectoryError::BadNumber {
            line,
            column: i + 1,
            name: names[i],
            text: crate::quote_input(f),
        })?;
        if !v.is_finite() {
            return Err(TrajectoryError::NonFinite {
                line,
                column: i + 1,
                name: names[i],
                text: crate::quote_input(f),
            });
        }
        if names[i] == "t" && v.abs() > MAX_ABS_TIME {
            return Err(TrajectoryError::TimeOutOfRange { line, t: v });
        }
        out[i] = v;
    }
    Ok(())
}

/// Parses a sampled-table CSV: header `t,theta0_deg,theta1_deg,theta2_deg` optionally followed by
/// `,theta0_dot_deg_s,theta1_dot_deg_s,theta2_dot_deg_s`; t in s, angles in degrees and rates in
/// °/s, returned in radians. Blank lines and `#` lines are ignored; time must strictly increase.
pub fn parse_csv(text: &str) -> Result<Vec<Row>, TrajectoryError> {
    let mut lines = records(text)?.into_iter();
    let (header_line, columns) = read_header(
        text,
        &mut lines,
        &[Columns::Timed, Columns::TimedWithRates],
        ROWS_HEADER,
    )?;
    let names = columns.names();
    let mut rows: Vec<Row> = Vec::new();
    let mut buf = [0.0; 7];
    for record in lines {
        parse_fields(&record, names, &mut buf)?;
        if let Some(prev) = rows.last() {
            if buf[0] <= prev.t {
                return Err(TrajectoryError::NonIncreasingTime {
                    line: record.0,
                    t: buf[0],
                    prev: prev.t,
                });
            }
        }
        let theta = [
            buf[1].to_radians(),
            buf[2].to_radians(),
            buf[3].to_radians(),
        ];
        let theta_dot = (columns == Columns::TimedWithRates).then(|| {
            [
                buf[4].to_radians(),
                buf[5].to_radians(),
                buf[6].to_radians(),
            ]
        });
        rows.push(Row {
            t: buf[0],
            theta,
            theta_dot,
        });
    }
    if rows.is_empty() {
        return Err(TrajectoryError::NoData { line: header_line });
    }
    Ok(rows)
}

/// Header of a task-space waypoint file: the end effector K's position (m, in {G}) at each time.
pub const TASK_HEADER: &str = "t,x_m,y_m,z_m";

/// Whether `text` is a task-space waypoint file (its header is [`TASK_HEADER`]).
pub fn is_task_csv(text: &str) -> bool {
    content_lines(text).next().is_some_and(|(_, l)| {
        let f: Vec<String> = l
            .split(',')
            .map(|f| f.trim().to_ascii_lowercase())
            .collect();
        f == ["t", "x_m", "y_m", "z_m"]
    })
}

/// Parses a task-space waypoint CSV (header [`TASK_HEADER`]): (line, t, K in {G}) per row, times
/// strictly increasing. Blank lines and `#` lines are ignored.
pub fn parse_task_csv(text: &str) -> Result<Vec<(usize, f64, [f64; 3])>, TrajectoryError> {
    const NAMES: [&str; 4] = ["t", "x_m", "y_m", "z_m"];
    let mut lines = records(text)?.into_iter();
    let Some((header_line, header)) = lines.next() else {
        return Err(TrajectoryError::EmptyFile {
            expected: TASK_HEADER,
        });
    };
    if !header.iter().map(str::to_ascii_lowercase).eq(NAMES) {
        return Err(TrajectoryError::UnknownHeader {
            line: header_line,
            found: crate::quote_input(line_text(text, header_line)),
            expected: TASK_HEADER,
        });
    }
    let mut out: Vec<(usize, f64, [f64; 3])> = Vec::new();
    let mut buf = [0.0; 7];
    for record in lines {
        let line = record.0;
        parse_fields(&record, &NAMES, &mut buf)?;
        if let Some(&(_, prev, _)) = out.last() {
            if buf[0] <= prev {
                return Err(TrajectoryError::NonIncreasingTime {
                    line,
                    t: buf[0],
                    prev,
                });
            }
        }
        out.push((line, buf[0], [buf[1], buf[2], buf[3]]));
    }
    if out.is_empty() {
        return Err(TrajectoryError::NoData { line: header_line });
    }
    Ok(out)
}

/// Parses a waypoint CSV: header `theta0_deg,theta1_deg,theta2_deg` with an optional leading `t`
/// column (s); angles in degrees, returned in radians. Blank lines and `#` lines are ignored;
/// with a time column, time must strictly increase.
pub fn parse_waypoints_csv(text: &str) -> Result<WaypointSet, TrajectoryError> {
    let mut lines = records(text)?.into_iter();
    let (header_line, columns) = read_header(
        text,
        &mut lines,
        &[Columns::Untimed, Columns::Timed],
        WAYPOINTS_HEADER,
    )?;
    let timed = columns == Columns::Timed;
    let names = columns.names();
    let mut timed_out: Vec<Waypoint> = Vec::new();
    let mut untimed_out: Vec<[f64; 3]> = Vec::new();
    let mut buf = [0.0; 7];
    for record in lines {
        let line = record.0;
        parse_fields(&record, names, &mut buf)?;
        if timed {
            if let Some(prev) = timed_out.last() {
                if buf[0] <= prev.t {
                    return Err(TrajectoryError::NonIncreasingTime {
                        line,
                        t: buf[0],
                        prev: prev.t,
                    });
                }
            }
            let theta = [
                buf[1].to_radians(),
                buf[2].to_radians(),
                buf[3].to_radians(),
            ];
            timed_out.push(Waypoint { t: buf[0], theta });
        } else {
            untimed_out.push([
                buf[0].to_radians(),
                buf[1].to_radians(),
                buf[2].to_radians(),
            ]);
        }
    }
    if timed_out.is_empty() && untimed_out.is_empty() {
        return Err(TrajectoryError::NoData { line: header_line });
    }
    Ok(if timed {
        WaypointSet::Timed(timed_out)
    } else {
        WaypointSet::Untimed(untimed_out)
    })
}

impl Trajectory {
    /// Parses a sampled-table CSV (see [`parse_csv`]) and builds it with [`Trajectory::from_rows`].
    pub fn from_csv(text: &str) -> Result<Self, TrajectoryError> {
        Self::from_rows(&parse_csv(text)?)
    }
}

/// A trajectory file's text: a sampled table (first column `t`) or a waypoint list (time-scaled to
/// `limits` when untimed). Every row is checked against Ω_s first, so that an error names the
/// file's line; then the trajectory through the rows is checked against Ω_s and the limits.
pub fn load(
    text: &str,
    envelope: &SafeEnvelope,
    limits: &Limits,
) -> Result<Trajectory, TrajectoryError> {
    let header = content_lines(text).next().map_or("", |(_, l)| l);
    let in_envelope = |angles: &mut dyn Iterator<Item = [f64; 3]>| {
        let lines = content_lines(text).skip(1).map(|(n, _)| n);
        for (theta, line) in angles.zip(lines) {
            if let Some(j) = envelope.violation(&theta) {
                let i = j.index();
                return Err(TrajectoryError::RowOutsideEnvelope {
                    line,
                    joint: j,
                    value_deg: theta[i].to_degrees(),
                    min_deg: envelope.theta_min[i].to_degrees(),
                    max_deg: envelope.theta_max[i].to_degrees(),
                });
            }
        }
        Ok(())
    };
    let traj = if header.to_ascii_lowercase().starts_with("t,") {
        let rows = parse_csv(text)?;
        in_envelope(&mut rows.iter().map(|r| r.theta))?;
        Trajectory::from_rows(&rows)?
    } else {
        let set = parse_waypoints_csv(text)?;
        match &set {
            WaypointSet::Timed(w) => in_envelope(&mut w.iter().map(|w| w.theta))?,
            WaypointSet::Untimed(p) => in_envelope(&mut p.iter().copied())?,
        }
        set.build(limits, Blend::Stop, 0.0)?
    };
    traj.check(envelope, limits)?;
    Ok(traj)
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::*;
    use super::super::{Blend, Limits};
    use super::*;
    use crate::envelope::SafeEnvelope;
    use crate::ids::Joint;

    const CSV_OK: &str = "# LSMS test trajectory\n\
        t,theta0_deg,theta1_deg,theta2_deg\n\
        \n\
        0.0, 0, 10, -20\n\
        1.0, 5, 12, -18\n\
        # a comment in the middle\n\
        2.5, 10, 15, -10\n\
        4.0, 10, 15, -10\n";

    #[test]
    fn csv_parses_degrees_to_radians() {
        let rows = parse_csv(CSV_OK).unwrap();
        assert_eq!(rows.len(), 4);
        assert_eq!(rows[1].t, 1.0);
        assert!((rows[1].theta[0] - 5f64.to_radians()).abs() < 1e-15);
        assert!(rows[1].theta_dot.is_none());
        let with_rates = "t,theta0_deg,theta1_deg,theta2_deg,theta0_dot_deg_s,theta1_dot_deg_s,theta2_dot_deg_s\r\n\
            0,0,0,0,1,2,3\r\n1,1,2,3,1,2,3\r\n";
        let rows = parse_csv(with_rates).unwrap();
        assert_eq!(rows[1].theta_dot.unwrap()[2], 3f64.to_radians());
        let tr = Trajectory::from_csv(with_rates).unwrap();
        assert!((tr.sample(0.5).theta_dot[1] - 2f64.to_radians()).abs() < 1e-12);
    }

    #[test]
    fn quoted_fields_read_and_lines_keep_their_numbers() {
        let text = "# c\n\nt,\"theta0_deg\",theta1_deg,theta2_deg\n\n0,\"1.5\",0,0\n  # c\n1,0,0,0";
        let rows = parse_csv(text).unwrap();
        assert_eq!(rows[0].theta[0], 1.5f64.to_radians());
        let e = parse_csv(&format!("{text}\n\n# end\n1,0,0,0\n")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "line 10: time 1 s is not after the previous row's 1 s"
        );
        let e = parse_csv("t,theta0_deg,theta1_deg,theta2_deg\n0,\"1x\",0,0").unwrap_err();
        assert!(
            matches!(
                e,
                TrajectoryError::BadNumber {
                    line: 2,
                    column: 2,
                    ..
                }
            ),
            "{e:?}"
        );
    }

    #[test]
    fn csv_errors_name_the_line() {
        let e =
            parse_csv("t,theta0_deg,theta1_deg,theta2_deg\n0,0,0,0\n\n# c\n1,2,3\n").unwrap_err();
        assert_eq!(
            e,
            TrajectoryError::ColumnCount {
                line: 5,
                found: 3,
                expected: 4
            }
        );
        assert!(e.to_string().starts_with("line 5: malformed row"), "{e}");

        let e = parse_csv("t,theta0_deg,theta1_deg,theta2_deg\n0,0,0,0\n1,2,x3,4\n").unwrap_err();
        assert!(
            matches!(
                e,
                TrajectoryError::BadNumber {
                    line: 3,
                    column: 3,
                    name: "theta1_deg",
                    ..
                }
            ),
            "{e:?}"
        );
        assert!(e.to_string().starts_with("line 3: malformed row"));

        let text = "# header follows\nt,theta0_deg,theta1_deg,theta2_deg\n0,0,0,0\n1.0,0,0,0\n\n3.5,0,0,0\n3.2,0,0,0\n";
        let e = parse_csv(text).unwrap_err();
        assert_eq!(
            e.to_string(),
            "line 7: time 3.2 s is not after the previous row's 3.5 s"
        );

        let e = parse_csv("t,theta0_deg,theta1_deg,theta2_deg\n0,0,0,0\n1,0,NaN,0\n").unwrap_err();
        assert!(
            matches!(
                e,
                TrajectoryError::NonFinite {
                    line: 3,
                    column: 3,
                    ..
                }
            ),
            "{e:?}"
        );
        let e = parse_csv("t,theta0_deg,theta1_deg,theta2_deg\n0,0,0,0\n1,0,0,-inf\n").unwrap_err();
        assert!(
            matches!(
                e,
                TrajectoryError::NonFinite {
                    line: 3,
                    column: 4,
                    ..
                }
            ),
            "{e:?}"
        );

        let e = parse_csv("\n# only data\n0,0,0,0\n").unwrap_err();
        assert_eq!(
            e,
            TrajectoryError::MissingHeader {
                line: 3,
                expected: ROWS_HEADER
            }
        );
        let e = parse_csv("time,a,b,c\n0,0,0,0\n").unwrap_err();
        assert!(matches!(e, TrajectoryError::UnknownHeader { line: 1, .. }));
        assert!(e.to_string().contains("unknown header `time,a,b,c`"));
        assert!(matches!(
            parse_csv("# nothing\n\n"),
            Err(TrajectoryError::EmptyFile { .. })
        ));
        // Classic Mac line ends: named as such, and CRLF still reads.
        let cr = "t,theta0_deg,theta1_deg,theta2_deg\r0,0,0,-10\r10,0,-5,-10\r";
        let e = parse_csv(cr).unwrap_err();
        assert_eq!(e, TrajectoryError::CrLineEnds { line: 1 });
        assert!(e.to_string().contains("bare CR") && !e.to_string().contains('\r'));
        assert_eq!(parse_csv(&cr.replace('\r', "\r\n")).unwrap().len(), 2);
        assert_eq!(
            parse_csv("t,theta0_deg,theta1_deg,theta2_deg\n").unwrap_err(),
            TrajectoryError::NoData { line: 1 }
        );
        // Rate columns announced: a 4-column row is malformed.
        let e = parse_csv("t,theta0_deg,theta1_deg,theta2_deg,theta0_dot_deg_s,theta1_dot_deg_s,theta2_dot_deg_s\n0,0,0,0\n")
            .unwrap_err();
        assert_eq!(
            e,
            TrajectoryError::ColumnCount {
                line: 2,
                found: 4,
                expected: 7
            }
        );
        for e in [
            e,
            TrajectoryError::EmptyFile {
                expected: ROWS_HEADER,
            },
        ] {
            assert!(!e.to_string().contains('\n'));
        }
    }

    #[test]
    fn csv_angle_outside_envelope_is_refused_by_check() {
        // Shoulder reaches 80° in the row at t = 2 s; Ω_s allows at most 60°.
        let text = "t,theta0_deg,theta1_deg,theta2_deg\n0,0,10,0\n1,0,30,0\n2,0,80,0\n3,0,40,0\n4,0,20,0\n";
        let tr = Trajectory::from_csv(text).unwrap();
        let env = SafeEnvelope {
            theta_min: [-90f64.to_radians(); 3],
            theta_max: [90f64.to_radians(), 60f64.to_radians(), 90f64.to_radians()],
        };
        let lim = Limits {
            rate_max: [10.0; 3],
            accel_max: [10.0; 3],
        };
        let e = tr.check(&env, &lim).unwrap_err();
        match &e {
            TrajectoryError::OutsideEnvelope {
                t,
                joint,
                value,
                bound,
            } => {
                assert_eq!(*joint, Joint::Shoulder);
                assert!(*t > 1.0 && *t < 2.0, "{t}");
                assert!(value.to_degrees() >= 80.0 - 1e-9);
                assert_eq!(*bound, 60f64.to_radians());
            }
            other => panic!("{other:?}"),
        }
        assert!(
            e.to_string()
                .contains("shoulder angle leaves the safe envelope"),
            "{e}"
        );
        assert!(e.to_string().contains("vs max 60.000°"), "{e}");
    }

    #[test]
    fn waypoint_csv_timed_and_untimed() {
        let lim = limits();
        let untimed =
            "# untimed\ntheta0_deg,theta1_deg,theta2_deg\n0,10,-20\n20,15,-10\n\n25,5,0\n";
        let set = parse_waypoints_csv(untimed).unwrap();
        let WaypointSet::Untimed(p) = &set else {
            panic!("{set:?}")
        };
        assert_eq!(p.len(), 3);
        assert_eq!(p[1][0], 20f64.to_radians());
        let tr = set.build(&lim, Blend::Smooth, 0.0).unwrap();
        tr.check(&wide_envelope(), &lim).unwrap();
        assert!((tr.sample(tr.end_time()).theta[2]).abs() < 1e-12);

        let timed = "t,theta0_deg,theta1_deg,theta2_deg\n0,0,10,-20\n10,20,15,-10\n30,25,5,0\n";
        let set = parse_waypoints_csv(timed).unwrap();
        let WaypointSet::Timed(w) = &set else {
            panic!("{set:?}")
        };
        assert_eq!(w[2].t, 30.0);
        let tr = set.build(&lim, Blend::Stop, 0.0).unwrap();
        assert_eq!(tr.duration(), 30.0);
        assert!((tr.sample(10.0).theta[1] - 15f64.to_radians()).abs() < 1e-12);

        let e = parse_waypoints_csv("t,theta0_deg,theta1_deg,theta2_deg\n0,0,0,0\n0,1,1,1\n")
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "line 3: time 0 s is not after the previous row's 0 s"
        );
        let e = parse_waypoints_csv("theta0_deg,theta1_deg,theta2_deg\n0,0\n").unwrap_err();
        assert_eq!(
            e,
            TrajectoryError::ColumnCount {
                line: 2,
                found: 2,
                expected: 3
            }
        );
        let e = parse_waypoints_csv("theta0_deg,theta1_deg,theta2_deg\n0,0,inf\n").unwrap_err();
        assert!(matches!(
            e,
            TrajectoryError::NonFinite {
                line: 2,
                column: 3,
                name: "theta2_deg",
                ..
            }
        ));
        let e = parse_waypoints_csv("1,2,3\n").unwrap_err();
        assert_eq!(
            e,
            TrajectoryError::MissingHeader {
                line: 1,
                expected: WAYPOINTS_HEADER
            }
        );
    }
}
