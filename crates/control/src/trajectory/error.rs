//! [`TrajectoryError`]: everything that can go wrong building, checking or parsing a trajectory.
//! Every message is one line; file errors name the line (and column) at fault, check errors the
//! time, joint and value (in degrees) of the earliest violation.

use crate::ids::Joint;

/// Everything that can go wrong building, checking or parsing a trajectory.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TrajectoryError {
    /// A row of a trajectory file lies outside Ω_s (checked row by row, so that the error names the
    /// file's line, before the trajectory through the rows is checked).
    #[error("line {line}: {joint} angle {value_deg:.3} deg is outside the safe envelope [{min_deg:.2}, {max_deg:.2}] deg")]
    RowOutsideEnvelope {
        /// 1-based line number.
        line: usize,
        /// The joint.
        joint: crate::Joint,
        /// Its angle in the row (deg).
        value_deg: f64,
        /// Lower end of Ω_s (deg).
        min_deg: f64,
        /// Upper end of Ω_s (deg).
        max_deg: f64,
    },
    /// The file has no header line (empty, or only blank and comment lines).
    #[error("empty file: expected header `{expected}`")]
    EmptyFile {
        /// The expected header.
        expected: &'static str,
    },
    /// The file's lines end in a bare carriage return (classic Mac line ends), so it reads as one line.
    #[error("line {line}: the lines end in a bare CR (classic Mac line ends): save the file with LF or CRLF line ends")]
    CrLineEnds {
        /// 1-based line number of the line holding the CRs.
        line: usize,
    },
    /// The first content line is data, not a header.
    #[error("line {line}: missing header: expected `{expected}` before the data")]
    MissingHeader {
        /// 1-based line number.
        line: usize,
        /// The expected header.
        expected: &'static str,
    },
    /// The header line is not one of the accepted headers.
    #[error("line {line}: unknown header `{found}`: expected `{expected}`")]
    UnknownHeader {
        /// 1-based line number.
        line: usize,
        /// The header as found.
        found: String,
        /// The expected header.
        expected: &'static str,
    },
    /// The header is present but no data rows follow.
    #[error("line {line}: header but no data rows")]
    NoData {
        /// 1-based line number of the header.
        line: usize,
    },
    /// The CSV reader could not split the file into records (an unclosed quote, say).
    #[error("line {line}: malformed row: {reason}")]
    Unreadable {
        /// 1-based line number.
        line: usize,
        /// The reader's reason.
        reason: String,
    },
    /// A data row has the wrong number of columns.
    #[error("line {line}: malformed row: {found} columns, expected {expected}")]
    ColumnCount {
        /// 1-based line number.
        line: usize,
        /// Number of columns found.
        found: usize,
        /// Number of columns the header announces.
        expected: usize,
    },
    /// A field is not a number.
    #[error("line {line}: malformed row: column {column} ({name}) `{text}` is not a number")]
    BadNumber {
        /// 1-based line number.
        line: usize,
        /// 1-based column number.
        column: usize,
        /// Column name from the header.
        name: &'static str,
        /// The field text.
        text: String,
    },
    /// A field is NaN or infinite.
    #[error("line {line}: column {column} ({name}) is not finite: `{text}`")]
    NonFinite {
        /// 1-based line number.
        line: usize,
        /// 1-based column number.
        column: usize,
        /// Column name from the header.
        name: &'static str,
        /// The field text.
        text: String,
    },
    /// A row's time is beyond ±[`super::MAX_ABS_TIME`].
    #[error("line {line}: time {} s is outside [-1e9, 1e9] s", crate::short_num(*.t))]
    TimeOutOfRange {
        /// 1-based line number.
        line: usize,
        /// The time given (s).
        t: f64,
    },
    /// A row's time is not strictly after the previous row's.
    #[error("line {line}: time {t} s is not after the previous row's {prev} s")]
    NonIncreasingTime {
        /// 1-based line number.
        line: usize,
        /// This row's time (s).
        t: f64,
        /// The previous row's time (s).
        prev: f64,
    },
    /// Too few points were given to build a trajectory.
    #[error("need at least {needed} point(s) to build a trajectory, got {found}")]
    TooFewPoints {
        /// Points given.
        found: usize,
        /// Points needed.
        needed: usize,
    },
    /// A point given through the API has a non-finite time, angle or rate.
    #[error("point {index}: time, angle or rate is not finite")]
    NonFiniteInput {
        /// 0-based index of the point.
        index: usize,
    },
    /// A point given through the API is not strictly after the previous one.
    #[error("point {index}: time {t} s is not after the previous point's {prev} s")]
    NotIncreasing {
        /// 0-based index of the point.
        index: usize,
        /// Its time (s).
        t: f64,
        /// The previous point's time (s).
        prev: f64,
    },
    /// Some rows give rates and others do not.
    #[error("row {index}: rates must be given for every row or for none")]
    MixedRates {
        /// 0-based index of the first row that disagrees with row 0.
        index: usize,
    },
    /// A rate or acceleration limit is not finite and positive.
    #[error("invalid limits: {joint} {quantity} = {value} must be finite and > 0")]
    InvalidLimits {
        /// The joint whose limit is invalid.
        joint: Joint,
        /// `rate_max` or `accel_max`.
        quantity: &'static str,
        /// The offending value.
        value: f64,
    },
    /// The trajectory leaves Ω_s.
    #[error(
        "t = {t:.4} s: {joint} angle leaves the safe envelope, reaching {:.3}° vs {} {:.3}°",
        .value.to_degrees(),
        side(.value, .bound),
        .bound.to_degrees()
    )]
    OutsideEnvelope {
        /// First time (s) the joint leaves Ω_s.
        t: f64,
        /// The joint that leaves Ω_s.
        joint: Joint,
        /// Most extreme angle (rad) reached beyond the bound over the trajectory.
        value: f64,
        /// The bound of Ω_s that is crossed (rad).
        bound: f64,
    },
    /// The trajectory exceeds a rate limit.
    #[error(
        "t = {t:.4} s: {joint} rate reaches {:.3}°/s vs limit ±{:.3}°/s",
        .value.to_degrees(),
        .limit.to_degrees()
    )]
    RateLimit {
        /// First time (s) the limit is exceeded.
        t: f64,
        /// The joint whose rate limit is exceeded.
        joint: Joint,
        /// Most extreme signed rate (rad/s) on the violating side over the trajectory.
        value: f64,
        /// The limit (rad/s).
        limit: f64,
    },
    /// The trajectory exceeds an acceleration limit.
    #[error(
        "t = {t:.4} s: {joint} acceleration reaches {:.3}°/s² vs limit ±{:.3}°/s²",
        .value.to_degrees(),
        .limit.to_degrees()
    )]
    AccelLimit {
        /// First time (s) the limit is exceeded.
        t: f64,
        /// The joint whose acceleration limit is exceeded.
        joint: Joint,
        /// Most extreme signed acceleration (rad/s²) on the violating side over the trajectory.
        value: f64,
        /// The limit (rad/s²).
        limit: f64,
    },
}

/// The side of Ω_s named in [`TrajectoryError::OutsideEnvelope`]: `max` above the bound, else `min`.
fn side(value: &f64, bound: &f64) -> &'static str {
    if value > bound {
        "max"
    } else {
        "min"
    }
}
