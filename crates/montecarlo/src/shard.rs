//! Shards of a study (a deterministic slice of its runs per cluster task) and the merge of their
//! parts into the table a single local study gives.

use crate::run::RunRow;
use crate::table::{read_parquet, StudyMeta};
use std::ops::Range;
use std::path::{Path, PathBuf};

/// Shard I of N: the runs [⌊I·R/N⌋, ⌊(I+1)·R/N⌋) of a study of R runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// I, from 0.
    pub index: u64,
    /// N ≥ 1.
    pub count: u64,
}

impl Shard {
    /// Parse `I/N` (0 ≤ I < N ≤ runs).
    pub fn parse(s: &str, runs: u64) -> Result<Shard, String> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| format!("--shard {s}: expected I/N, e.g. 0/4"))?;
        let parse = |x: &str| {
            x.trim()
                .parse::<u64>()
                .map_err(|_| format!("--shard {s}: '{x}' is not a whole number"))
        };
        let (index, count) = (parse(i)?, parse(n)?);
        if count == 0 || index >= count {
            return Err(format!(
                "--shard {s}: the index must be in [0, N) with N ≥ 1"
            ));
        }
        if count > runs {
            return Err(format!(
                "--shard {s}: {count} shards for {runs} runs would leave shards empty"
            ));
        }
        Ok(Shard { index, count })
    }

    /// The run ids of this shard.
    pub fn runs(&self, total: u64) -> Range<u64> {
        let at = |i: u64| ((i as u128 * total as u128) / self.count as u128) as u64;
        at(self.index)..at(self.index + 1)
    }
}

/// The file name of part I in a study directory.
pub fn part_name(index: u64) -> String {
    format!("part-{index}.parquet")
}

/// The file of part I in a study directory.
pub fn part_path(dir: &Path, index: u64) -> PathBuf {
    dir.join(part_name(index))
}

/// Why parts could not be merged.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct MergeError(pub String);

/// Merge the parts `part-*.parquet` of `dir`: every part of one study, each holding exactly its shard's
/// runs. A missing, truncated or foreign part is an error naming the shards to run again and the
/// command that does it.
pub fn merge(dir: &Path) -> Result<(StudyMeta, Vec<RunRow>), MergeError> {
    let entries =
        std::fs::read_dir(dir).map_err(|e| MergeError(format!("{}: {e}", dir.display())))?;
    let mut indices: Vec<u64> = Vec::new();
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        if let Some(i) = name
            .strip_prefix("part-")
            .and_then(|r| r.strip_suffix(".parquet"))
            .and_then(|i| i.parse::<u64>().ok())
        {
            indices.push(i);
        }
    }
    indices.sort_unstable();
    if indices.is_empty() {
        return Err(MergeError(format!(
            "{}: no part-I.parquet files to merge",
            dir.display()
        )));
    }
    let mut study: Option<StudyMeta> = None;
    let mut count = 0;
    let mut command = None;
    let mut bad: Vec<(u64, String)> = Vec::new();
    let mut parts: Vec<(u64, Vec<RunRow>)> = Vec::new();
    for &i in &indices {
        match read_parquet(&part_path(dir, i)) {
            Ok((meta, rows)) => {
                let Some([si, sn]) = meta.shard else {
                    bad.push((i, "it is not a shard's part".into()));
                    continue;
                };
                if si != i {
                    bad.push((i, format!("it holds shard {si}")));
                    continue;
                }
                match &study {
                    None => {
                        study = Some(meta.whole());
                        count = sn;
                        command = meta.shard_command.clone();
                    }
                    Some(s) if *s != meta.whole() || sn != count => {
                        return Err(MergeError(format!(
                            "{}: part {i} belongs to another study (seed, runs, reference, crane, dispersions or shard count differ from part {})",
                            dir.display(),
                            indices[0]
                        )));
                    }
                    Some(_) => {}
                }
                parts.push((i, rows));
            }
            Err(e) => bad.push((i, e.message)),
        }
    }
    let study = study.ok_or_else(|| {
        MergeError(format!(
            "{}: no readable part ({})",
            dir.display(),
            bad.iter()
                .map(|(i, m)| format!("part {i}: {m}"))
                .collect::<Vec<_>>()
                .join("; ")
        ))
    })?;
    for (i, rows) in &parts {
        let want = Shard { index: *i, count }.runs(study.runs);
        let ids: Vec<u64> = rows.iter().map(|r| r.run).collect();
        if ids != want.clone().collect::<Vec<_>>() {
            bad.push((
                *i,
                format!(
                    "it holds {} runs, not runs {}..{}",
                    ids.len(),
                    want.start,
                    want.end
                ),
            ));
        }
    }
    let mut missing: Vec<u64> = (0..count)
        .filter(|i| !parts.iter().any(|(p, _)| p == i))
        .collect();
    for (i, _) in &bad {
        if !missing.contains(i) {
            missing.push(*i);
        }
    }
    missing.sort_unstable();
    missing.dedup();
    if !missing.is_empty() {
        let list: Vec<String> = missing.iter().map(u64::to_string).collect();
        let why: Vec<String> = bad.iter().map(|(i, m)| format!("part {i}: {m}")).collect();
        let cmd = match &command {
            Some(c) => format!(
                "; run them again with: {}",
                missing
                    .iter()
                    .map(|i| c.replace("{I}", &i.to_string()))
                    .collect::<Vec<_>>()
                    .join(" && ")
            ),
            None => String::new(),
        };
        return Err(MergeError(format!(
            "{}: shards {} of {count} are missing or unreadable{}{cmd}",
            dir.display(),
            list.join(", "),
            if why.is_empty() {
                String::new()
            } else {
                format!(" ({})", why.join("; "))
            }
        )));
    }
    parts.sort_by_key(|(i, _)| *i);
    Ok((study, parts.into_iter().flat_map(|(_, r)| r).collect()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_runs() {
        for (runs, n) in [(40, 4), (41, 4), (7, 7), (1000, 3)] {
            let mut all = Vec::new();
            for i in 0..n {
                all.extend(Shard { index: i, count: n }.runs(runs));
            }
            assert_eq!(all, (0..runs).collect::<Vec<_>>());
        }
    }

    #[test]
    fn bad_shards_are_refused() {
        for s in ["4/4", "1", "a/4", "0/0", "-1/4", "0/50"] {
            assert!(Shard::parse(s, 40).is_err(), "{s}");
        }
        assert_eq!(
            Shard::parse("3/4", 40).unwrap(),
            Shard { index: 3, count: 4 }
        );
    }
}
