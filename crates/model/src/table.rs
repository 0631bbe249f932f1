//! CSV output through the `csv` crate and serde, for every table the project writes (tick logs,
//! sweeps, Monte Carlo studies): rows are tuples of values and arrays of values, and [`Fixed`] and
//! [`Sci`] give a column its printed precision.

use serde::{Serialize, Serializer};

/// A value printed with a fixed number of decimals (`{:.N}`).
#[derive(Clone, Copy, Debug)]
pub struct Fixed(pub f64, pub usize);

impl Serialize for Fixed {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(&format_args!("{:.*}", self.1, self.0))
    }
}

/// A value printed in scientific notation with a fixed number of decimals (`{:.Ne}`).
#[derive(Clone, Copy, Debug)]
pub struct Sci(pub f64, pub usize);

impl Serialize for Sci {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(&format_args!("{:.*e}", self.1, self.0))
    }
}

/// The text of one CSV record (without its line end), for a command that streams a table line by
/// line: `row` is a tuple (or array) of scalars and arrays of scalars, each a field or a run of
/// fields.
pub fn csv_line(row: impl Serialize) -> String {
    let mut w = writer();
    // Writing into memory fails only on a row that is not a flat record: none of this program's.
    let _ = w.serialize(row);
    let mut text = into_text(w);
    text.truncate(text.trim_end_matches('\n').len());
    text
}

/// A CSV writer into memory: no header of its own, LF line ends.
fn writer() -> csv::Writer<Vec<u8>> {
    csv::WriterBuilder::new()
        .has_headers(false)
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new())
}

/// The text a writer into memory holds.
fn into_text(w: csv::Writer<Vec<u8>>) -> String {
    let bytes = w
        .into_inner()
        .unwrap_or_else(|e| e.into_inner().get_ref().clone());
    String::from_utf8_lossy(&bytes).into_owned()
}

/// A whole CSV table: the header `columns`, then one record per row.
pub fn csv_text<H, R>(columns: H, rows: impl IntoIterator<Item = R>) -> String
where
    H: IntoIterator,
    H::Item: AsRef<[u8]>,
    R: Serialize,
{
    let mut w = writer();
    // Writing into memory fails only on a row that is not a flat record: none of this program's.
    let _ = w.write_record(columns);
    for r in rows {
        let _ = w.serialize(r);
    }
    into_text(w)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_flatten_arrays_and_keep_their_precision() {
        let text = csv_text(
            ["t", "a0", "a1", "name", "s"],
            [(
                Fixed(0.12345, 2),
                [Fixed(1.0, 1), Fixed(-2.5, 3)],
                "x,y",
                Sci(0.00123, 2),
            )],
        );
        assert_eq!(text, "t,a0,a1,name,s\n0.12,1.0,-2.500,\"x,y\",1.23e-3\n");
        assert_eq!(csv_line(["t", "u"]), "t,u");
        assert_eq!(csv_line((Fixed(1.0, 3), 7u8)), "1.000,7");
    }
}
